#!/usr/bin/python3
"""Run 2: the elastic Brazilian disc with an elastic interface on EVERY interior facet.

The discrete problem of czfem's ``insert = "all"`` with elastic interfaces, in dolfinx 0.5:
  displacement space DG1 (vector): every triangle owns its three nodes;
  bulk: plane-stress CST, E = 5e9 Pa, nu = 0.25, thickness t = 0.025 m;
  on every interior facet F (length h_F) the interface energy
      1/2 int_F t (k_n ([[u]].n)^2 + k_s ([[u]].s)^2) dS,
      k_n = alpha E / h_F,  k_s = alpha G / h_F,  G = E / (2 (1 + nu)),
  integrated with the 2-point Newton-Cotes (end point, trapezoid) rule: weight h_F/2 at each end;
  BCs on every DOF at a node copy of the group: top_jaw u_y = -1e-5 m, bottom_jaw u_y = 0,
  left u_x = 0.
Outputs (validation/reference/), for each alpha:
  disc_dg_alpha{A}_dofs.csv     node_tag, element_tag, x, y, cx, cy, ux, uy  (per node copy)
  disc_dg_alpha{A}_summary.json reaction (N), energies (J), dofs, residual, checks
Usage: /usr/bin/python3 validation/fenicsx/disc_dg.py [--alpha 50 1000] [--mesh FILE] [--out DIR]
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
G = E / (2.0 * (1.0 + NU))
UY_TOP = -1e-5


def interface_energy_numpy(fm, dofs, uarr, alpha):
    """Independent interface energy (J) of the DG field ``uarr``: loop over interior facets,
    jump of the two copies at each end point, trapezoid weight h_F/2, k = alpha E/h_F etc."""
    m = fm.mesh
    xy, cells, v2g = fx.facet_vertices(m)
    f2v = m.topology.connectivity(1, 0)
    energy = 0.0
    hmin, hmax, count = np.inf, 0.0, 0
    for f, cc in enumerate(cells):
        if len(cc) != 2:
            continue
        count += 1
        p = xy[f]
        tvec = p[1] - p[0]
        h = float(np.hypot(tvec[0], tvec[1]))
        hmin, hmax = min(hmin, h), max(hmax, h)
        s = tvec / h
        n = np.array([-s[1], s[0]])
        kn, ks = alpha * E / h, alpha * G / h
        nodes = fm.node_of_geom[v2g[f2v.links(f)]]
        for node in nodes:
            ua, ub = [], []
            for c, store in ((cc[0], ua), (cc[1], ub)):
                i = int(np.nonzero(fm.cell_nodes[c] == node)[0][0])
                store.extend([uarr[dofs[c, i, 0]], uarr[dofs[c, i, 1]]])
            jump = np.array(ub) - np.array(ua)
            energy += 0.5 * h * T * 0.5 * (kn * jump.dot(n) ** 2 + ks * jump.dot(s) ** 2)
    return energy, hmin, hmax, count


def solve_alpha(data, fm, alpha, out_dir, mesh_path, trap_check):
    m = fm.mesh
    t0 = time.perf_counter()
    V = fem.VectorFunctionSpace(m, ("DG", 1))
    dofs = fx.dof_rows(fm, V)
    ncell = len(fm.tri_of_cell)

    top = set(fx.group_nodes(data, "top_jaw").tolist())
    bot = set(fx.group_nodes(data, "bottom_jaw").tolist())
    left = set(fx.group_nodes(data, "left").tolist())
    top_y, bot_y, left_x = [], [], []
    for c in range(ncell):
        for i in range(3):
            n = int(fm.cell_nodes[c, i])
            if n in top:
                top_y.append(dofs[c, i, 1])
            if n in bot:
                bot_y.append(dofs[c, i, 1])
            if n in left:
                left_x.append(dofs[c, i, 0])
    top_y = np.array(sorted(top_y), dtype=np.int32)
    bot_y = np.array(sorted(bot_y), dtype=np.int32)
    left_x = np.array(sorted(left_x), dtype=np.int32)
    bcs = [
        fem.dirichletbc(PETSc.ScalarType(UY_TOP), top_y, V.sub(1)),
        fem.dirichletbc(PETSc.ScalarType(0.0), bot_y, V.sub(1)),
        fem.dirichletbc(PETSc.ScalarType(0.0), left_x, V.sub(0)),
    ]

    def eps(w):
        return ufl.sym(ufl.grad(w))

    def sigma(w):
        return fx.plane_stress_sigma(eps(w), E, NU)

    n = ufl.FacetNormal(m)("+")
    s = ufl.as_vector((n[1], -n[0]))  # n rotated by -90 degrees
    hF = ufl.FacetArea(m)("+")
    alpha_c = fem.Constant(m, PETSc.ScalarType(alpha))
    kn = alpha_c * E / hF
    ks = alpha_c * G / hF
    dS = ufl.Measure("dS", domain=m, metadata=fx.TRAPEZOID)

    def a_bulk(w, v):
        return T * ufl.inner(sigma(w), eps(v)) * ufl.dx

    def a_int(w, v):
        jw, jv = ufl.jump(w), ufl.jump(v)
        return T * (kn * ufl.dot(jw, n) * ufl.dot(jv, n) + ks * ufl.dot(jw, s) * ufl.dot(jv, s)) * dS

    u, v = ufl.TrialFunction(V), ufl.TestFunction(V)
    a_form = fem.form(a_bulk(u, v) + a_int(u, v))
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

    uh = fem.Function(V)
    uh.x.array[:] = uarr
    e_bulk = float(fem.assemble_scalar(fem.form(0.5 * a_bulk(uh, uh))))
    e_int = float(fem.assemble_scalar(fem.form(0.5 * a_int(uh, uh))))
    e_uKu = 0.5 * float(x.dot(r))
    e_np, hmin, hmax, nint = interface_energy_numpy(fm, dofs, uarr, alpha)
    # the rule (incl. the matching of the two sides' points) on a rough random DG field
    rng = np.random.default_rng(12345)
    urand = fem.Function(V)
    urand.x.array[:] = rng.standard_normal(len(uarr)) * 1e-6
    e_rand_fx = float(fem.assemble_scalar(fem.form(0.5 * a_int(urand, urand))))
    e_rand_np, _, _, _ = interface_energy_numpy(fm, dofs, urand.x.array, alpha)

    checks = {
        "relative_residual": res / bnorm,
        "energy_bulk_plus_interface_vs_half_uKu": abs(e_bulk + e_int - e_uKu) / e_uKu,
        "energy_vs_half_reaction_work": abs(0.5 * reac_top * UY_TOP - e_uKu) / e_uKu,
        "interface_energy_dolfinx_vs_numpy": abs(e_int - e_np) / e_int,
        "random_field_interface_energy_dolfinx_vs_numpy": abs(e_rand_fx - e_rand_np) / e_rand_np,
    }
    for k, val in checks.items():
        if not val < 1e-10:
            raise RuntimeError(f"alpha {alpha}: check {k} failed: {val}")

    tag = f"disc_dg_alpha{alpha:g}"
    params = {"E_Pa": E, "nu": NU, "G_Pa": G, "thickness_m": T, "analysis": "plane_stress",
              "element": "DG1 vector (CST per cell, each cell owns its nodes = czfem insert=all)",
              "interface": "elastic on every interior facet, kn = alpha E / h_F, ks = alpha G / h_F",
              "alpha": alpha, "interface_quadrature": "2-point Newton-Cotes (end points, h_F/2 each)",
              "top_jaw_uy_m": UY_TOP, "bottom_jaw_uy_m": 0.0, "left_ux_m": 0.0,
              "bc": "on every DOF at a copy of a node of the group", "solver": "PETSc LU (MUMPS)"}
    prov = fx.provenance(__file__, mesh_path, params)

    rows = []
    order = np.argsort(data.tri_tags[fm.tri_of_cell], kind="stable")
    for c in order:
        tri = fm.tri_of_cell[c]
        file_nodes = data.tri_nodes[tri]
        cen = data.coords[file_nodes, :2].mean(axis=0)
        for node in file_nodes:  # the triangle's node order in the .msh file
            i = int(np.nonzero(fm.cell_nodes[c] == node)[0][0])
            rows.append((int(data.node_tags[node]), int(data.tri_tags[tri]), data.coords[node, 0],
                         data.coords[node, 1], cen[0], cen[1], uarr[dofs[c, i, 0]], uarr[dofs[c, i, 1]]))
    fx.write_csv(os.path.join(out_dir, f"{tag}_dofs.csv"), prov,
                 [("one row per node copy (DG1 dof pair): node_tag = Gmsh node tag, element_tag = Gmsh tag of "
                   "the owning triangle,"),
                  "x, y node (m); cx, cy centroid of the owning triangle (m); ux, uy displacement of that copy (m);",
                  "rows sorted by element_tag, then the triangle's node order in the .msh file"],
                 ["node_tag", "element_tag", "x", "y", "cx", "cy", "ux", "uy"], rows)

    summary = dict(prov)
    summary.update({
        "run": tag,
        "triangles": ncell,
        "node_copies": 3 * ncell,
        "interfaces": nint,
        "dofs": int(len(uarr)),
        "constrained_dofs": int(len(constrained)),
        "top_jaw_copies": int(len(top_y)),
        "bottom_jaw_copies": int(len(bot_y)),
        "left_copies": int(len(left_x)),
        "facet_length_min_m": hmin,
        "facet_length_max_m": hmax,
        "kn_min_Pa_per_m": alpha * E / hmax,
        "kn_max_Pa_per_m": alpha * E / hmin,
        "kn_h_over_E": alpha,
        "reaction_top_jaw_N": reac_top,
        "reaction_top_jaw_note": "sum over all top_jaw copies of the y force the platen applies on the disc; "
                                 "negative = compressive",
        "reaction_bottom_jaw_N": reac_bot,
        "reaction_left_x_N": reac_left,
        "energy_J": e_bulk + e_int,
        "energy_bulk_J": e_bulk,
        "energy_interface_J": e_int,
        "energy_interface_numpy_J": e_np,
        "effective_stiffness_N_per_m": reac_top / UY_TOP,
        "linear_residual_norm": res,
        "rhs_norm": bnorm,
        "relative_residual": res / bnorm,
        "max_abs_free_dof_force_N": float(np.max(np.abs(rarr[free]))),
        "max_rel_diff_mumps_vs_petsc_lu": diff_solvers,
        "checks_relative": checks,
        "trapezoid_rule_check": trap_check,
        "assembly_s": t_asm,
        "solve_s": t_solve,
    })
    fx.write_json(os.path.join(out_dir, f"{tag}_summary.json"), summary)
    fx.log(f"{tag}: dofs {len(uarr)}, interfaces {nint}, reaction top {reac_top:.10g} N, energy "
           f"{e_bulk + e_int:.10g} J (interface {e_int:.4g}), residual {res:.3e} (rel {res / bnorm:.2e}), "
           f"mumps vs petsc LU {diff_solvers:.2e}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--alpha", type=float, nargs="+", default=[50.0, 1000.0])
    ap.add_argument("--mesh", default=os.path.join(fx.REPO, "validation/meshes/disc_h2.msh"))
    ap.add_argument("--out", default=os.path.join(fx.REPO, "validation/reference"))
    args = ap.parse_args()
    data = fx.read_msh41(args.mesh)
    fm = fx.build_mesh(data)
    trap = fx.check_trapezoid_rule(fm.mesh)
    fx.log(f"trapezoid rule on dS: dolfinx {trap['dolfinx_value']:.17g} vs numpy {trap['numpy_trapezoid']:.17g} "
           f"(rel {trap['rel_diff_to_trapezoid']:.1e}); exact {trap['exact_simpson']:.17g} "
           f"(rel {trap['rel_diff_to_exact']:.1e}); FFCx 'vertex' on dS: {trap['ffcx_vertex_scheme_on_dS']}")
    os.makedirs(args.out, exist_ok=True)
    for alpha in args.alpha:
        solve_alpha(data, fm, alpha, args.out, args.mesh, trap)


if __name__ == "__main__":
    main()
