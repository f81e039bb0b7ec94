#!/usr/bin/python3
"""Run 1: elastic Brazilian disc, continuous P1 (CST), plane stress, dolfinx 0.5.

Problem (czfem's ``insert = "none"`` elastic reference):
  mesh  validation/meshes/disc_h2.msh (meshes/brazilian_disc.geo at h = 2 mm)
  E = 5e9 Pa, nu = 0.25, plane stress, thickness t = 0.025 m
  every node of ``top_jaw``: u_y = -1e-5 m (u_x free)   [czfem: rigid platen, prescribed]
  every node of ``bottom_jaw``: u_y = 0;  node ``left``: u_x = 0
Outputs (validation/reference/):
  disc_p1_nodes.csv    node_tag, x, y, ux, uy                         (m)
  disc_p1_cells.csv    element_tag, cx, cy, sigma_xx, sigma_yy, sigma_xy (m, Pa)
  disc_p1_summary.json reaction on the top jaw (N, force the platen applies on the disc
                       in y: negative = compressive), strain energy (J), dofs, residuals.
Usage: /usr/bin/python3 validation/fenicsx/disc_p1.py [--mesh FILE] [--out DIR]
"""

import argparse
import os
import time

import numpy as np

import fxcommon as fx
import ufl
from dolfinx import fem
import dolfinx.fem.petsc as fpetsc
from petsc4py import PETSc

E, NU, T = 5e9, 0.25, 0.025
UY_TOP = -1e-5


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mesh", default=os.path.join(fx.REPO, "validation/meshes/disc_h2.msh"))
    ap.add_argument("--out", default=os.path.join(fx.REPO, "validation/reference"))
    args = ap.parse_args()

    data = fx.read_msh41(args.mesh)
    t0 = time.perf_counter()
    fm = fx.build_mesh(data)
    m = fm.mesh
    V = fem.VectorFunctionSpace(m, ("Lagrange", 1))
    dofs = fx.dof_rows(fm, V)  # (ncell, 3, 2)
    ncell = len(fm.tri_of_cell)

    # node row -> (dof x, dof y): P1 is continuous, so every copy is the same dof
    node_dof = {}
    for c in range(ncell):
        for i in range(3):
            n = int(fm.cell_nodes[c, i])
            d = (int(dofs[c, i, 0]), int(dofs[c, i, 1]))
            if node_dof.setdefault(n, d) != d:
                raise RuntimeError(f"P1 node {n} has two dofs")

    top = fx.group_nodes(data, "top_jaw")
    bot = fx.group_nodes(data, "bottom_jaw")
    left = fx.group_nodes(data, "left")
    top_y = np.array([node_dof[n][1] for n in top], dtype=np.int32)
    bot_y = np.array([node_dof[n][1] for n in bot], dtype=np.int32)
    left_x = np.array([node_dof[n][0] for n in left], dtype=np.int32)
    bcs = [
        fem.dirichletbc(PETSc.ScalarType(UY_TOP), top_y, V.sub(1)),
        fem.dirichletbc(PETSc.ScalarType(0.0), bot_y, V.sub(1)),
        fem.dirichletbc(PETSc.ScalarType(0.0), left_x, V.sub(0)),
    ]

    u, v = ufl.TrialFunction(V), ufl.TestFunction(V)

    def eps(w):
        return ufl.sym(ufl.grad(w))

    def sigma(w):
        return fx.plane_stress_sigma(eps(w), E, NU)

    a_form = fem.form(T * ufl.inner(sigma(u), eps(v)) * ufl.dx)
    zero = fem.Constant(m, PETSc.ScalarType((0.0, 0.0)))
    L_form = fem.form(ufl.inner(zero, v) * ufl.dx)

    A = fpetsc.assemble_matrix(a_form, bcs=bcs)
    A.assemble()
    b = fpetsc.assemble_vector(L_form)
    fpetsc.apply_lifting(b, [a_form], [bcs])
    b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
    fpetsc.set_bc(b, bcs)
    t_asm = time.perf_counter() - t0

    t1 = time.perf_counter()
    x, res, bnorm = fx.lu_solve(A, b, "mumps")
    t_solve = time.perf_counter() - t1
    x2, _, _ = fx.lu_solve(A, b, "petsc")
    uarr = x.getArray().copy()
    diff_solvers = float(np.max(np.abs(uarr - x2.getArray())) / np.max(np.abs(uarr)))

    # reactions: unconstrained stiffness times u (no body or surface loads)
    A0 = fpetsc.assemble_matrix(a_form)
    A0.assemble()
    r = A0.createVecLeft()
    A0.mult(x, r)
    rarr = r.getArray()
    constrained = np.unique(np.concatenate([top_y, bot_y, left_x]))
    free = np.setdiff1d(np.arange(len(rarr)), constrained)
    reac_top = float(np.sum(rarr[top_y]))
    reac_bot = float(np.sum(rarr[bot_y]))
    reac_left = float(np.sum(rarr[left_x]))
    free_res = float(np.max(np.abs(rarr[free])))
    energy_uKu = 0.5 * float(x.dot(r))

    uh = fem.Function(V)
    uh.x.array[:] = uarr
    energy_form = float(fem.assemble_scalar(fem.form(0.5 * T * ufl.inner(sigma(uh), eps(uh)) * ufl.dx)))

    # cell stresses at the centroid (constant in a CST)
    s = sigma(uh)
    expr = fem.Expression(ufl.as_vector([s[0, 0], s[1, 1], s[0, 1]]), np.array([[1.0 / 3.0, 1.0 / 3.0]]))
    sig = expr.eval(np.arange(ncell, dtype=np.int32)).reshape(ncell, 3)

    if res > 1e-12 * bnorm:
        raise RuntimeError(f"linear residual {res} too large (||b|| = {bnorm})")
    if abs(energy_uKu - energy_form) > 1e-10 * energy_form:
        raise RuntimeError(f"energy mismatch {energy_uKu} vs {energy_form}")
    # with only prescribed displacements, the strain energy is half the work of the reactions
    energy_reac = 0.5 * reac_top * UY_TOP
    if abs(energy_reac - energy_form) > 1e-10 * energy_form:
        raise RuntimeError(f"energy {energy_form} differs from 1/2 R u = {energy_reac}")

    params = {"E_Pa": E, "nu": NU, "thickness_m": T, "analysis": "plane_stress", "element": "P1 (CST)",
              "top_jaw_uy_m": UY_TOP, "bottom_jaw_uy_m": 0.0, "left_ux_m": 0.0,
              "bc": "on every node of the group", "solver": "PETSc LU (MUMPS)"}
    prov = fx.provenance(__file__, args.mesh, params)
    os.makedirs(args.out, exist_ok=True)

    # nodes in file order (only nodes used by triangles)
    rows = []
    for n in sorted(node_dof):
        dx_, dy_ = node_dof[n]
        rows.append((int(data.node_tags[n]), data.coords[n, 0], data.coords[n, 1], uarr[dx_], uarr[dy_]))
    fx.write_csv(os.path.join(args.out, "disc_p1_nodes.csv"), prov,
                 ["node_tag = Gmsh node tag; x, y node coordinates (m); ux, uy displacement (m)"],
                 ["node_tag", "x", "y", "ux", "uy"], rows)

    order = np.argsort(data.tri_tags[fm.tri_of_cell], kind="stable")
    rows = []
    for c in order:
        tri = fm.tri_of_cell[c]
        cen = data.coords[data.tri_nodes[tri], :2].mean(axis=0)
        rows.append((int(data.tri_tags[tri]), cen[0], cen[1], sig[c, 0], sig[c, 1], sig[c, 2]))
    fx.write_csv(os.path.join(args.out, "disc_p1_cells.csv"), prov,
                 ["element_tag = Gmsh element tag of the triangle; cx, cy centroid (m);",
                  "sigma_* Cauchy stress (Pa), tension positive, constant per CST cell"],
                 ["element_tag", "cx", "cy", "sigma_xx", "sigma_yy", "sigma_xy"], rows)

    summary = dict(prov)
    summary.update({
        "run": "disc_p1",
        "nodes": len(node_dof),
        "triangles": ncell,
        "dofs": int(len(uarr)),
        "constrained_dofs": int(len(constrained)),
        "top_jaw_nodes": int(len(top)),
        "bottom_jaw_nodes": int(len(bot)),
        "reaction_top_jaw_N": reac_top,
        "reaction_top_jaw_note": "sum over top_jaw nodes of the y force the platen applies on the disc; "
                                 "negative = compressive (pushes the disc down)",
        "reaction_bottom_jaw_N": reac_bot,
        "reaction_left_x_N": reac_left,
        "strain_energy_J": energy_form,
        "strain_energy_half_uKu_J": energy_uKu,
        "effective_stiffness_N_per_m": reac_top / UY_TOP,
        "linear_residual_norm": res,
        "rhs_norm": bnorm,
        "relative_residual": res / bnorm,
        "max_abs_free_dof_force_N": free_res,
        "max_rel_diff_mumps_vs_petsc_lu": diff_solvers,
        "assembly_s": t_asm,
        "solve_s": t_solve,
        "max_abs_uy_m": float(np.max(np.abs(uarr[1::2]))),
    })
    fx.write_json(os.path.join(args.out, "disc_p1_summary.json"), summary)
    fx.log(f"disc_p1: dofs {len(uarr)}, reaction top {reac_top:.10g} N, energy {energy_form:.10g} J, "
           f"residual {res:.3e} (rel {res / bnorm:.3e}), mumps vs petsc LU {diff_solvers:.2e}")


if __name__ == "__main__":
    main()
