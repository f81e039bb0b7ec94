#!/usr/bin/env python3
"""Regenerates the small test meshes in tests/data/ (run from this directory; needs gmsh on PATH).

- single_interface_h0.25.msh: meshes/single_interface.geo with h = 0.25 (4 x 4 cells per block), MSH 4.1.
- single_interface_msh22.msh: meshes/single_interface.geo with h = 0.5, MSH 2.2, and the same in 4.1
  (single_interface_h0.5.msh), so the two readers can be compared.
- malformed/*.msh: each a copy of meshes/single_interface.msh (h = 1) with one defect; the Rust test
  tests/mesh_reader.rs states the error and line number expected for each.
"""
import os
import subprocess

GEO = os.path.join("..", "..", "meshes", "single_interface.geo")
BASE = os.path.join("..", "..", "meshes", "single_interface.msh")


def gmsh(out, h, fmt):
    subprocess.run(["gmsh", "-nt", "1", GEO, "-2", "-format", fmt, "-setnumber", "h", str(h), "-o", out],
                   check=True, stdout=subprocess.DEVNULL)


gmsh("single_interface_h0.25.msh", 0.25, "msh41")
gmsh("single_interface_h0.5.msh", 0.5, "msh41")
gmsh("single_interface_msh22.msh", 0.5, "msh22")

with open(BASE) as f:
    base = f.read().split("\n")  # base[i] is line i + 1


def write(name, lines):
    with open(os.path.join("malformed", name), "w") as f:
        f.write("\n".join(lines))


def edit(name, changes):
    """changes: {line number (1-based): new text or None to delete}"""
    out = []
    for i, line in enumerate(base, start=1):
        new = changes.get(i, line)
        if new is not None:
            out.append(new)
    write(name, out)


def check(line, text):
    assert base[line - 1].strip() == text, (line, base[line - 1])


check(35, "15 6 1 6")
check(64, "$Elements")
check(84, "2 1 2 2")
check(87, "2 2 2 2")
check(90, "$EndElements")

write("truncated.msh", base[:86])
edit("node_total.msh", {35: "15 7 1 6"})
edit("element_count.msh", {87: "2 2 2 3"})
edit("non_numeric.msh", {41: "1 0x 0"})
edit("missing_node.msh", {89: "13 5 3 42"})
edit("duplicate_node.msh", {43: "2"})
edit("version40.msh", {2: "4 0 8"})
edit("zero_area.msh", {53: "0.5 0 0"})
edit("nonzero_z.msh", {47: "2 1 0.001"})
edit("unknown_entity.msh", {84: "2 9 2 2"})
edit("unassigned.msh", {32: "2 1 0 0 2 1 0 0 4 2 3 4 -7"})
edit("ambiguous.msh", {31: "1 0 0 0 1 1 0 2 1 2 4 1 7 5 6"})
edit("quad.msh", {84: "2 1 3 2", 85: "10 1 2 5 6", 86: "11 1 2 5 6"})
edit("second_order.msh", {84: "2 1 9 2"})
edit("missing_end.msh", {63: None})
edit("bad_fields.msh", {86: "11 6 2"})
edit("no_triangles.msh", {65: "9 9 1 9", 84: None, 85: None, 86: None, 87: None, 88: None, 89: None})
edit("no_nodes_section.msh", {i: None for i in range(34, 64)})
# All physical tags removed from the entities: gmsh then writes every element (no physical groups).
no_phys = {}
for i in range(18, 33):
    f = base[i - 1].split()
    if i <= 23:  # points: tag x y z nphys phys..
        f = f[:4] + ["0"]
    else:  # tag bbox(6) nphys phys.. nbound bound..
        n = int(f[7])
        f = f[:7] + ["0"] + f[8 + n:]
    no_phys[i] = " ".join(f)
no_phys.update({i: None for i in range(4, 16)})
edit("no_physical.msh", no_phys)
# A node that belongs to no triangle, carrying the physical point "origin".
orphan = list(base)
orphan[34] = "15 7 1 7"  # line 35
orphan[35] = "0 1 0 2"  # line 36: block of point entity 1 now holds 2 nodes
orphan[36:38] = ["1", "7", "0 0 0", "5 5 0"]  # tags then coordinates
orphan = "\n".join(orphan).replace("\n1 1 \n", "\n1 7 \n", 1).split("\n")
write("orphan_node.msh", orphan)
with open(os.path.join("malformed", "binary.msh"), "wb") as f:
    f.write(b"$MeshFormat\n4.1 1 8\n\x01\x00\x00\x00\n$EndMeshFormat\n$Nodes\n\x00\xff\x13$\x00\n$EndNodes\n")
with open(os.path.join("malformed", "not_msh.msh"), "w") as f:
    f.write("solid ascii\nfacet normal 0 0 1\n")
# MSH 2.2 with every triangle's physical tag set to 0.
with open("single_interface_msh22.msh") as f:
    lines = f.read().split("\n")
start = lines.index("$Elements")
for i in range(start + 2, lines.index("$EndElements")):
    f = lines[i].split()
    if f[1] == "2":
        f[3] = "0"
        lines[i] = " ".join(f)
write("msh22_no_physical.msh", lines)
