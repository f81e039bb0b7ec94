"""Shared helpers of the FEniCSx (dolfinx 0.5) reference runs of czfem.

Run with Debian's interpreter, ``/usr/bin/python3`` (python3-dolfinx 0.5.2).
Everything is SI: m, Pa, N, J. Plane stress with thickness ``t``: every force
and energy is the total for the thickness ``t``.

Contents:
  * ``read_msh41``        a strict Gmsh MSH 4.1 ASCII reader that keeps node and
                          element tags and physical groups (what czfem reads);
  * ``build_mesh``        a dolfinx mesh from the triangles, with the maps back to
                          the file's nodes and elements;
  * ``TRAPEZOID``         the 2-point Newton-Cotes (end point / trapezoid) rule of
                          czfem's interface elements as FFCx quadrature metadata,
                          and ``check_trapezoid_rule`` that proves it;
  * ``lu_solve``          a PETSc direct solve (MUMPS or PETSc's own LU);
  * CSV/JSON writers with the provenance header the reference files carry.
"""

from __future__ import annotations

import datetime
import hashlib
import json
import logging
import os
import platform
import sys
from dataclasses import dataclass, field

import numpy as np

# FFCx/dolfinx log every JIT compilation at INFO level; keep the output readable.
logging.getLogger().setLevel(logging.WARNING)
logging.getLogger("UFL").setLevel(logging.ERROR)
logging.getLogger("FFCX").setLevel(logging.WARNING)

import ufl  # noqa: E402
import dolfinx  # noqa: E402
import dolfinx.fem.petsc  # noqa: E402,F401
from dolfinx import fem, mesh as dmesh  # noqa: E402
from mpi4py import MPI  # noqa: E402
from petsc4py import PETSc  # noqa: E402

# the JIT build (setuptools) logs INFO lines through the root logger and resets its level:
# drop them with a filter on the root logger
logging.getLogger().addFilter(lambda record: record.levelno >= logging.WARNING)

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


class MshError(Exception):
    """A malformed or unsupported .msh file (message names file and line)."""


@dataclass
class MshData:
    """The parts of an MSH 4.1 file that the reference runs need.

    ``coords`` (N, 3) in m, row i is the node with tag ``node_tags[i]`` (file order).
    ``tri_tags`` (M,) element tags of the 3-node triangles, ``tri_nodes`` (M, 3)
    their nodes as row indices into ``coords`` (file order of the nodes kept),
    ``tri_group`` (M,) name of the physical surface of each triangle.
    ``groups`` maps a physical name to ``(dim, set of node row indices)`` of all
    elements of that group; ``group_elements`` maps it to the element node rows.
    """

    path: str
    node_tags: np.ndarray
    coords: np.ndarray
    tri_tags: np.ndarray
    tri_nodes: np.ndarray
    tri_group: list
    groups: dict = field(default_factory=dict)
    group_elements: dict = field(default_factory=dict)


def _tokens(path):
    """Yield (line number, list of tokens) of the non-empty lines of ``path``."""
    with open(path, "r", encoding="utf-8") as fh:
        for no, line in enumerate(fh, start=1):
            tok = line.split()
            if tok:
                yield no, tok


def read_msh41(path: str) -> MshData:
    """Read a Gmsh MSH 4.1 ASCII file (points, 2-node lines, 3-node triangles).

    Raises ``MshError`` with the file and line number for anything else.
    """
    lines = list(_tokens(path))
    pos = 0

    def err(msg, no=None):
        where = f"{path}:{no}" if no is not None else path
        return MshError(f"{where}: {msg}")

    def nxt():
        nonlocal pos
        if pos >= len(lines):
            raise err("unexpected end of file")
        item = lines[pos]
        pos += 1
        return item

    def ints(tok, no):
        try:
            return [int(v) for v in tok]
        except ValueError as exc:
            raise err(f"expected integers, got {' '.join(tok)!r}", no) from exc

    phys_names = {}
    entity_phys = {}  # (dim, entity tag) -> list of physical tags
    node_rows = {}  # node tag -> row
    node_tags, coords = [], []
    elements = []  # (elem tag, type, entity dim, entity tag, [node tags], line no)
    seen_format = False
    while pos < len(lines):
        no, tok = nxt()
        head = tok[0]
        if head == "$MeshFormat":
            no, tok = nxt()
            if tok[0] != "4.1" or len(tok) < 2 or tok[1] != "0":
                raise err(f"only MSH 4.1 ASCII is supported, found {' '.join(tok)!r}", no)
            seen_format = True
            nxt()  # $EndMeshFormat
        elif head == "$PhysicalNames":
            no, tok = nxt()
            (count,) = ints(tok[:1], no)
            for _ in range(count):
                no, tok = nxt()
                dim, tag = ints(tok[:2], no)
                name = " ".join(tok[2:]).strip('"')
                phys_names[(dim, tag)] = name
            nxt()
        elif head == "$Entities":
            no, tok = nxt()
            counts = ints(tok[:4], no)
            for dim, count in enumerate(counts):
                for _ in range(count):
                    no, tok = nxt()
                    if dim == 0:
                        nphys_at = 4
                    else:
                        nphys_at = 7
                    vals = tok
                    tag = ints(vals[:1], no)[0]
                    nphys = ints(vals[nphys_at:nphys_at + 1], no)[0]
                    phys = ints(vals[nphys_at + 1:nphys_at + 1 + nphys], no)
                    entity_phys[(dim, tag)] = phys
            nxt()
        elif head == "$Nodes":
            no, tok = nxt()
            nblocks, nnodes = ints(tok[:2], no)
            for _ in range(nblocks):
                no, tok = nxt()
                _edim, _etag, parametric, nin = ints(tok[:4], no)
                if parametric != 0:
                    raise err("parametric node coordinates are not supported", no)
                tags = []
                for _ in range(nin):
                    no, tok = nxt()
                    tags.extend(ints(tok[:1], no))
                for tag in tags:
                    no, tok = nxt()
                    try:
                        xyz = [float(v) for v in tok[:3]]
                    except ValueError as exc:
                        raise err(f"bad coordinates {' '.join(tok)!r}", no) from exc
                    if tag in node_rows:
                        raise err(f"node tag {tag} defined twice", no)
                    node_rows[tag] = len(node_tags)
                    node_tags.append(tag)
                    coords.append(xyz)
            if len(node_tags) != nnodes:
                raise err(f"$Nodes announces {nnodes} nodes, read {len(node_tags)}")
            nxt()
        elif head == "$Elements":
            no, tok = nxt()
            nblocks, nelem = ints(tok[:2], no)
            nodes_per_type = {15: 1, 1: 2, 2: 3}
            for _ in range(nblocks):
                no, tok = nxt()
                edim, etag, etype, nin = ints(tok[:4], no)
                if etype not in nodes_per_type:
                    raise err(f"element type {etype} is not supported (points, lines, triangles only)", no)
                for _ in range(nin):
                    no, tok = nxt()
                    vals = ints(tok, no)
                    if len(vals) != 1 + nodes_per_type[etype]:
                        raise err(f"element of type {etype} needs {nodes_per_type[etype]} nodes", no)
                    elements.append((vals[0], etype, edim, etag, vals[1:], no))
            if len(elements) != nelem:
                raise err(f"$Elements announces {nelem} elements, read {len(elements)}")
            nxt()
        elif head.startswith("$"):
            # skip an unknown section
            end = "$End" + head[1:]
            while True:
                _no, tok = nxt()
                if tok[0] == end:
                    break
    if not seen_format:
        raise err("no $MeshFormat section")

    def rows_of(tags, no):
        out = []
        for t in tags:
            if t not in node_rows:
                raise err(f"element refers to unknown node tag {t}", no)
            out.append(node_rows[t])
        return out

    groups, group_elements = {}, {}
    tri_tags, tri_nodes, tri_group = [], [], []
    for tag, etype, edim, etag, ntags, no in elements:
        rows = rows_of(ntags, no)
        names = [phys_names.get((edim, p), f"{edim}:{p}") for p in entity_phys.get((edim, etag), [])]
        for name in names:
            dim_nodes = groups.setdefault(name, (edim, set()))
            if dim_nodes[0] != edim:
                raise err(f"physical name {name!r} used for dimensions {dim_nodes[0]} and {edim}", no)
            dim_nodes[1].update(rows)
            group_elements.setdefault(name, []).append(rows)
        if etype == 2:
            if len(names) != 1:
                raise err(f"triangle {tag} must belong to exactly one physical surface, has {names}", no)
            tri_tags.append(tag)
            tri_nodes.append(rows)
            tri_group.append(names[0])
    if not tri_tags:
        raise err("no triangles")
    return MshData(
        path=path,
        node_tags=np.asarray(node_tags, dtype=np.int64),
        coords=np.asarray(coords, dtype=np.float64),
        tri_tags=np.asarray(tri_tags, dtype=np.int64),
        tri_nodes=np.asarray(tri_nodes, dtype=np.int64),
        tri_group=tri_group,
        groups=groups,
        group_elements=group_elements,
    )


def group_nodes(msh: MshData, name: str) -> np.ndarray:
    """Sorted node rows of physical group ``name`` (error names the groups there are)."""
    if name not in msh.groups:
        raise KeyError(f"{msh.path}: no physical group {name!r}; groups: {sorted(msh.groups)}")
    return np.array(sorted(msh.groups[name][1]), dtype=np.int64)


@dataclass
class FxMesh:
    """A dolfinx mesh with the maps back to the .msh data.

    ``node_of_geom[g]`` row in ``MshData.coords`` of dolfinx geometry node g;
    ``tri_of_cell[c]`` row in ``MshData.tri_tags`` of dolfinx cell c;
    ``cell_nodes[c]`` (3,) the .msh node rows of cell c in dolfinx's local vertex order
    (which is the order of the dofs of P1 and DG1 on that cell).
    """

    mesh: object
    node_of_geom: np.ndarray
    tri_of_cell: np.ndarray
    cell_nodes: np.ndarray


def build_mesh(data: MshData, tri_rows: np.ndarray | None = None) -> FxMesh:
    """A serial dolfinx mesh of the triangles ``tri_rows`` (default: all) of ``data``.

    Only nodes used by those triangles enter the mesh; coordinates are copied
    bit for bit from the file (z dropped).
    """
    if MPI.COMM_WORLD.size != 1:
        raise RuntimeError("the reference runs are serial: run without mpirun")
    if tri_rows is None:
        tri_rows = np.arange(len(data.tri_tags))
    tri = data.tri_nodes[tri_rows]
    used = np.unique(tri)
    local = -np.ones(len(data.coords), dtype=np.int64)
    local[used] = np.arange(len(used))
    cells = local[tri]
    x = data.coords[used, :2].copy()
    domain = ufl.Mesh(ufl.VectorElement("Lagrange", "triangle", 1))
    m = dmesh.create_mesh(MPI.COMM_WORLD, cells, x, domain)
    node_of_geom = used[np.asarray(m.geometry.input_global_indices, dtype=np.int64)]
    tri_of_cell = tri_rows[np.asarray(m.topology.original_cell_index, dtype=np.int64)]
    ncell = m.topology.index_map(2).size_local
    gdm = m.geometry.dofmap
    cell_nodes = np.array([node_of_geom[gdm.links(c)] for c in range(ncell)], dtype=np.int64)
    # every dolfinx cell must be the same triangle as the file's (same node set)
    if not np.array_equal(np.sort(cell_nodes, axis=1), np.sort(data.tri_nodes[tri_of_cell], axis=1)):
        raise RuntimeError("dolfinx cell to .msh triangle map is inconsistent")
    if not np.array_equal(m.geometry.x[:, :2], data.coords[node_of_geom, :2]):
        raise RuntimeError("dolfinx geometry differs from the .msh coordinates")
    return FxMesh(mesh=m, node_of_geom=node_of_geom, tri_of_cell=tri_of_cell, cell_nodes=cell_nodes)


def dof_rows(fx: FxMesh, V) -> list:
    """For a vector P1 or DG1 space V: per cell, the unrolled dof indices of (ux, uy)
    of its 3 local vertices, shape (ncell, 3, 2). Checks that dof i sits at vertex i."""
    ncell = fx.mesh.topology.index_map(2).size_local
    Vx, Vy = V.sub(0), V.sub(1)
    dofx = np.array([Vx.dofmap.cell_dofs(c) for c in range(ncell)], dtype=np.int32)
    dofy = np.array([Vy.dofmap.cell_dofs(c) for c in range(ncell)], dtype=np.int32)
    out = np.stack([dofx, dofy], axis=2)
    bs = V.dofmap.index_map_bs
    xdof = V.tabulate_dof_coordinates()[:, :2]
    # dof coordinates are pushed forward through the coordinate map: equal to round-off
    tol = 1e-12 * float(np.max(np.abs(fx.mesh.geometry.x)))
    for c in range(ncell):
        for i in range(3):
            node = fx.cell_nodes[c, i]
            gap = np.abs(xdof[out[c, i, 0] // bs] - fx.mesh.geometry.x[fx.mesh.geometry.dofmap.links(c)[i], :2])
            if np.max(gap) > tol:
                raise RuntimeError(f"dof {out[c, i, 0]} of cell {c} is not at its vertex {node}")
    return out


# 2-point Newton-Cotes (trapezoid) rule on a facet, in FFCx's reference interval [0, 1]:
# points at the two end points, weights 1/2 each; FFCx multiplies by the facet length h_f,
# so each end point gets h_f / 2, exactly czfem's interface element rule.
# (FFCx 0.5's built-in "vertex" scheme cannot be used on facets: it returns the
#  triangle's vertices for a facet integral and fails; see check_trapezoid_rule.)
TRAPEZOID = {
    "quadrature_rule": "custom",
    "quadrature_degree": 1,
    "quadrature_points": [[0.0], [1.0]],
    "quadrature_weights": [0.5, 0.5],
}


def facet_vertices(m) -> tuple:
    """(facet to vertex-geometry coordinates (nf, 2, 2), facet to cells list) of mesh m."""
    m.topology.create_connectivity(1, 0)
    m.topology.create_connectivity(1, 2)
    m.topology.create_connectivity(2, 0)
    f2v = m.topology.connectivity(1, 0)
    f2c = m.topology.connectivity(1, 2)
    nf = m.topology.index_map(1).size_local
    # topology vertex -> geometry node, via cells
    c2v = m.topology.connectivity(2, 0)
    gdm = m.geometry.dofmap
    ncell = m.topology.index_map(2).size_local
    v2g = np.zeros(m.topology.index_map(0).size_local, dtype=np.int64)
    for c in range(ncell):
        v2g[c2v.links(c)] = gdm.links(c)
    xy = np.zeros((nf, 2, 2))
    cells = []
    for f in range(nf):
        xy[f] = m.geometry.x[v2g[f2v.links(f)], :2]
        cells.append(f2c.links(f))
    return xy, cells, v2g


def check_trapezoid_rule(m) -> dict:
    """Prove that ``TRAPEZOID`` on ``dS`` is the end-point rule: integrate the quadratic
    x^2 + 3 x y - y^2 over all interior facets and compare with (a) a NumPy sum of
    h_f/2 (f(p1) + f(p2)) (must agree to 1e-13 relative) and (b) the exact integral
    (Simpson, must differ: the rule is not exact for quadratics). Also checks the sum of
    the facet lengths. Also records that
    FFCx 0.5's "vertex" scheme is rejected on dS. Raises on failure."""
    x = ufl.SpatialCoordinate(m)

    def f_ufl(x):
        return x[0] ** 2 + 3.0 * x[0] * x[1] - x[1] ** 2

    def f_np(p):
        return p[..., 0] ** 2 + 3.0 * p[..., 0] * p[..., 1] - p[..., 1] ** 2

    dS = ufl.Measure("dS", domain=m, metadata=TRAPEZOID)
    val = fem.assemble_scalar(fem.form(f_ufl(x) * dS))
    hsum = fem.assemble_scalar(fem.form(ufl.FacetArea(m)("+") / ufl.FacetArea(m)("+") * dS))
    xy, cells, _ = facet_vertices(m)
    interior = np.array([len(c) == 2 for c in cells])
    p = xy[interior]
    h = np.linalg.norm(p[:, 1] - p[:, 0], axis=1)
    trap = float(np.sum(0.5 * h * (f_np(p[:, 0]) + f_np(p[:, 1]))))
    mid = 0.5 * (p[:, 0] + p[:, 1])
    exact = float(np.sum(h / 6.0 * (f_np(p[:, 0]) + 4.0 * f_np(mid) + f_np(p[:, 1]))))
    scale = float(np.sum(0.5 * h * (np.abs(f_np(p[:, 0])) + np.abs(f_np(p[:, 1])))))
    rel_trap = abs(val - trap) / scale  # relative to the sum of |terms| (the sum cancels)
    rel_exact = abs(val - exact) / abs(exact)
    if rel_trap > 1e-13:
        raise RuntimeError(f"facet rule is not the trapezoid rule: {val} vs {trap}")
    if rel_exact < 1e3 * rel_trap or rel_exact < 1e-9:
        raise RuntimeError(f"facet rule integrates the quadratic exactly ({val} vs {exact}): not trapezoid")
    if abs(hsum - h.sum()) > 1e-13 * h.sum():
        raise RuntimeError(f"sum of facet lengths {hsum} vs {h.sum()}")
    vertex_msg = "accepted"
    try:
        dSv = ufl.Measure("dS", domain=m, metadata={"quadrature_rule": "vertex", "quadrature_degree": 1})
        fem.assemble_scalar(fem.form(f_ufl(x) * dSv))
    except Exception as exc:  # FFCx 0.5 asserts in map_integral_points
        vertex_msg = f"rejected by FFCx ({type(exc).__name__})"
    return {
        "rule": "custom: points [0],[1] of the reference interval, weights 1/2, 1/2 (x facet length)",
        "interior_facets": int(interior.sum()),
        "test_function": "x^2 + 3xy - y^2",
        "dolfinx_value": val,
        "numpy_trapezoid": trap,
        "exact_simpson": exact,
        "rel_diff_to_trapezoid": rel_trap,
        "rel_diff_to_exact": rel_exact,
        "ffcx_vertex_scheme_on_dS": vertex_msg,
    }


def lu_solve(A, b, solver: str = "mumps"):
    """Solve A x = b with a PETSc direct LU (``solver`` = "mumps" or "petsc").

    Returns (x, ||b - A x||_2, ||b||_2)."""
    ksp = PETSc.KSP().create(MPI.COMM_WORLD)
    ksp.setOperators(A)
    ksp.setType("preonly")
    pc = ksp.getPC()
    pc.setType("lu")
    pc.setFactorSolverType(solver)
    ksp.setFromOptions()
    x = A.createVecRight()
    ksp.solve(b, x)
    reason = ksp.getConvergedReason()
    if reason < 0:
        raise RuntimeError(f"LU solve ({solver}) failed, PETSc reason {reason}")
    r = b.copy()
    A.mult(x, r)
    r.aypx(-1.0, b)
    res, bn = r.norm(), b.norm()
    ksp.destroy()
    return x, res, bn


def versions() -> dict:
    """Versions of the software stack used (for the provenance header)."""
    import basix
    import ffcx
    return {
        "dolfinx": dolfinx.__version__,
        "dolfinx_git": getattr(dolfinx, "git_commit_hash", "?"),
        "ffcx": ffcx.__version__,
        "basix": basix.__version__,
        "ufl": getattr(ufl, "__version__", "2022.2.0"),
        "petsc": ".".join(str(v) for v in PETSc.Sys.getVersion()),
        "python": platform.python_version(),
        "numpy": np.__version__,
    }


def sha256(path: str) -> str:
    """SHA-256 hex digest of a file."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 16), b""):
            h.update(chunk)
    return h.hexdigest()


def rel(path: str) -> str:
    """Path relative to the repository root."""
    return os.path.relpath(os.path.abspath(path), REPO)


def provenance(script: str, mesh_path: str, params: dict) -> dict:
    """Provenance record: script, versions, mesh file + sha256, parameters, UTC date."""
    return {
        "script": rel(script),
        "versions": versions(),
        "mesh_file": rel(mesh_path),
        "mesh_sha256": sha256(mesh_path),
        "parameters": params,
        "date_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }


def write_csv(path: str, prov: dict, notes: list, header: list, rows) -> None:
    """CSV with '#' provenance lines, a header row, then ``rows`` (floats as %.17g).

    Written to a temporary file and renamed, so a half-written file never looks complete."""
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(f"# generated by {prov['script']} (FEniCSx reference run for czfem)\n")
        fh.write("# " + ", ".join(f"{k} {v}" for k, v in prov["versions"].items()) + "\n")
        fh.write(f"# mesh {prov['mesh_file']} sha256 {prov['mesh_sha256']}\n")
        fh.write("# parameters " + json.dumps(prov["parameters"], sort_keys=True) + "\n")
        fh.write(f"# date {prov['date_utc']}\n")
        for n in notes:
            fh.write(f"# {n}\n")
        fh.write(",".join(header) + "\n")
        for row in rows:
            fh.write(",".join(_fmt(v) for v in row) + "\n")
    os.replace(tmp, path)


def _fmt(v) -> str:
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, str):
        return v
    return "%.17g" % float(v)


def write_json(path: str, obj: dict) -> None:
    """Pretty JSON (floats with repr precision), temp file + rename."""
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as fh:
        json.dump(_jsonable(obj), fh, indent=2, sort_keys=False)
        fh.write("\n")
    os.replace(tmp, path)


def _jsonable(o):
    if isinstance(o, dict):
        return {str(k): _jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_jsonable(v) for v in o]
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, np.ndarray):
        return _jsonable(o.tolist())
    return o


def plane_stress_sigma(eps, E: float, nu: float):
    """Plane-stress Cauchy stress (Pa) of the UFL strain tensor ``eps``."""
    lam_ps = E * nu / (1.0 - nu * nu)  # plane-stress Lame lambda
    mu = E / (2.0 * (1.0 + nu))
    return lam_ps * ufl.tr(eps) * ufl.Identity(2) + 2.0 * mu * eps


def log(msg: str) -> None:
    """Progress line on stderr."""
    print(msg, file=sys.stderr, flush=True)
