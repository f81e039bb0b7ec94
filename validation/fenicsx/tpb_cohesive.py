#!/usr/bin/python3
"""Run 3: Mode-I cohesive crack along the ligament of an unnotched three-point-bend beam.

Full beam (meshes/tpb_beam.geo, validation/meshes/tpb_h2p5.msh): span S = 0.2 m, length 0.22 m,
depth D = 0.05 m, thickness t = 0.05 m, plane stress, E = 5e9 Pa, nu = 0.25, CST elements.
czfem's model: interface elements only on the ligament x = 0.11 m (jump g = opening).

Here: the HALF beam x <= 0.11 m (the left-half triangles of the same full mesh, nodes and
coordinates bit for bit), solved in dolfinx 0.5 with
  * symmetry: the ligament is a boundary on which the cohesive traction sigma(g) acts in +x on
    the left half, with the full-beam opening g = u_x(right) - u_x(left) = -2 u_x(left half);
    no shear traction (the symmetric solution has no tangential jump);
  * the cohesive law = the GBK law of docs/cohesive_law.md in pure Mode I with LINEAR softening, for
    monotonic opening:  sigma = kn g (g <= g0 = st0/kn, and contact for g < 0),
    sigma = st0 (w - g)/(w - g0) for g0 < g < w (w = 2 GfI/st0), sigma = 0 for g >= w;
  * the ligament integral with the trapezoid (2-point Newton-Cotes) rule: points at the ligament
    nodes, weight h/2 per segment end, as czfem's interface elements;
  * supports: u_y = 0 at support_left; load: prescribed u_y at load_point (on the ligament);
  * Newton (full tangent, PETSc LU/MUMPS) under load-point displacement control, small steps
    through the peak into the tail (down to 5 % of the peak); g_max tracked per ligament point
    and the monotonic-opening assumption checked a posteriori at every point and every step.
GfI: the brief's 50 J/m^2 snaps back right after the peak on this unnotched beam (displacement
control cannot pass it); the script first probes GfI = 50 and 100 and records what happened,
then runs the reference with GfI = 200 J/m^2 (gentle softening: the steepest descending slope
is about the elastic stiffness), GfII = 10 GfI.
Full-beam quantities: load = 2 x half-model reaction; energies of the bulk = 2 x half; the
ligament (one interface in the full beam) integrals are taken once.

Outputs (validation/reference/): tpb_curve.csv (one row per converged step), tpb_ligament.csv
(g and sigma per ligament point per step), tpb_params.json (parameters, czfem-equivalent case,
peak, energies, checks).
Usage: /usr/bin/python3 validation/fenicsx/tpb_cohesive.py [--mesh FILE] [--out DIR] [--gf1 200]
       [--probe 50 100] [--stop 0.05] [--figure PNG]
"""

import argparse
import math
import os
import time

import numpy as np

import fxcommon as fx
import ufl
from dolfinx import fem, mesh as dmesh
import dolfinx.fem.petsc as fpetsc
from mpi4py import MPI
from petsc4py import PETSc

# geometry (m)
L_BEAM, SPAN, DEPTH, THK = 0.22, 0.2, 0.05, 0.05
XM = L_BEAM / 2.0
# bulk
E, NU = 5e9, 0.25
# cohesive law, Mode I, linear softening
ST0 = 2e6  # Pa
GF1_BRIEF = 50.0  # J/m^2, the brief's value (snaps back on this beam, see the module docstring)
KN = 1e13  # Pa/m
G0 = ST0 / KN  # m, opening at the peak
BETA = 0.5  # czfem plastic_fraction used for the dissipated-energy column
# GBK parameters of the czfem-equivalent case (shear never matters here)
C0 = 3.0 * ST0
PHI_DEG = 30.0
KS = 1e13
GF1 = W_END = GF2 = float("nan")  # set by set_fracture_energy


def set_fracture_energy(gf1):
    """Set GfI (J/m^2) and what follows from it: w = 2 GfI/st0 (m), GfII = 10 GfI."""
    global GF1, W_END, GF2
    GF1 = float(gf1)
    W_END = 2.0 * GF1 / ST0
    GF2 = 10.0 * GF1


def sigma_np(g):
    """Cohesive traction (Pa) of the monotonic envelope at opening g (m)."""
    g = np.asarray(g, dtype=float)
    return np.where(g <= G0, KN * g, np.where(g < W_END, ST0 * (W_END - g) / (W_END - G0), 0.0))


def work_np(g):
    """Work density int_0^g sigma dg' (J/m^2) along the monotonic envelope."""
    g = np.asarray(g, dtype=float)
    elastic = 0.5 * KN * g * g
    soft = 0.5 * ST0 * G0 + 0.5 * (ST0 + sigma_np(g)) * (g - G0)
    return np.where(g <= G0, elastic, np.where(g < W_END, soft, GF1))


def stored_np(g, beta):
    """Stored energy density psi (J/m^2) of the law's elastic rule at the state reached by
    monotonic opening to g: psi = 1/2 sigma (g - u_pn), u_pn = beta (g - sigma/kn)."""
    g = np.asarray(g, dtype=float)
    s = sigma_np(g)
    return np.where(g <= G0, 0.5 * KN * g * g, 0.5 * s * (g - beta * (g - s / KN)))


def check_mesh(data):
    """Full mesh checks: every triangle counter-clockwise, the right half the mirror image of
    the left half about x = XM (nodes and triangles), ligament on x = XM. Returns a dict."""
    X = data.coords[:, :2]
    t = data.tri_nodes
    area = 0.5 * ((X[t[:, 1], 0] - X[t[:, 0], 0]) * (X[t[:, 2], 1] - X[t[:, 0], 1])
                  - (X[t[:, 2], 0] - X[t[:, 0], 0]) * (X[t[:, 1], 1] - X[t[:, 0], 1]))
    if np.any(area <= 0):
        raise RuntimeError(f"{data.path}: {int(np.sum(area <= 0))} triangles are not counter-clockwise")
    cen = X[t].mean(axis=1)
    left = cen[:, 0] < XM
    groups_left = np.array([g == "left_half" for g in data.tri_group])
    if not np.array_equal(left, groups_left):
        raise RuntimeError(f"{data.path}: physical surface left_half is not the set of triangles x < {XM}")
    # mirror: node map by nearest mirrored coordinate
    mirrored = np.column_stack([2 * XM - X[:, 0], X[:, 1]])
    # sort both point sets lexicographically after rounding to 1e-9 m
    key = np.round(X / 1e-9).astype(np.int64)
    key_m = np.round(mirrored / 1e-9).astype(np.int64)
    order = np.lexsort((key[:, 1], key[:, 0]))
    order_m = np.lexsort((key_m[:, 1], key_m[:, 0]))
    if not np.array_equal(key[order], key_m[order_m]):
        raise RuntimeError(f"{data.path}: node set is not mirror-symmetric about x = {XM}")
    mirror_of = np.empty(len(X), dtype=np.int64)
    mirror_of[order_m] = order
    node_err = float(np.max(np.abs(X[mirror_of] - mirrored)))
    tri_set = {frozenset(r) for r in t.tolist()}
    missing = sum(1 for r in t.tolist() if frozenset(mirror_of[r].tolist()) not in tri_set)
    if missing or node_err > 1e-12:
        raise RuntimeError(f"{data.path}: mesh not mirror-symmetric ({missing} triangles, node error {node_err})")
    lig = fx.group_nodes(data, "ligament")
    lig_err = float(np.max(np.abs(X[lig, 0] - XM)))
    if lig_err > 1e-15:
        raise RuntimeError(f"{data.path}: ligament nodes off x = {XM} by {lig_err}")
    return {"triangles_full": int(len(t)), "nodes_full": int(len(X)), "counter_clockwise": True,
            "mirror_symmetric": True, "mirror_node_error_m": node_err, "ligament_nodes": int(len(lig))}


def elastic_stiffness(data, tri_rows, fixed):
    """Load-point stiffness (N/m, force per unit downward deflection) of a continuous P1 model made
    of the triangles ``tri_rows``; ``fixed`` lists (node row, component) held at 0, the load
    point's u_y is prescribed. Used to prove the symmetry reduction on the discrete problem."""
    fm = fx.build_mesh(data, tri_rows)
    V = fem.VectorFunctionSpace(fm.mesh, ("Lagrange", 1))
    dofs = fx.dof_rows(fm, V)
    node_dof = {}
    for c in range(len(fm.tri_of_cell)):
        for i in range(3):
            node_dof[int(fm.cell_nodes[c, i])] = (int(dofs[c, i, 0]), int(dofs[c, i, 1]))
    (load_node,) = fx.group_nodes(data, "load_point")
    load_y = node_dof[int(load_node)][1]
    u, v = ufl.TrialFunction(V), ufl.TestFunction(V)

    def eps(w):
        return ufl.sym(ufl.grad(w))

    a = fem.form(THK * ufl.inner(fx.plane_stress_sigma(eps(u), E, NU), eps(v)) * ufl.dx)
    zero = fem.Constant(fm.mesh, PETSc.ScalarType((0.0, 0.0)))
    Lf = fem.form(ufl.inner(zero, v) * ufl.dx)
    bcs = [fem.dirichletbc(PETSc.ScalarType(-1e-6), np.array([load_y], dtype=np.int32), V.sub(1))]
    for comp in (0, 1):
        d = np.array(sorted(node_dof[n][comp] for n, c in fixed if c == comp), dtype=np.int32)
        if len(d):
            bcs.append(fem.dirichletbc(PETSc.ScalarType(0.0), d, V.sub(comp)))
    A = fpetsc.assemble_matrix(a, bcs=bcs)
    A.assemble()
    b = fpetsc.assemble_vector(Lf)
    fpetsc.apply_lifting(b, [a], [bcs])
    b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
    fpetsc.set_bc(b, bcs)
    x, _, _ = fx.lu_solve(A, b, "mumps")
    A0 = fpetsc.assemble_matrix(a)
    A0.assemble()
    r = A0.createVecLeft()
    A0.mult(x, r)
    return -float(r.getArray()[load_y]) / 1e-6, node_dof, x.getArray().copy()


def symmetry_check(data):
    """Continuous elastic beam: the full mesh (pin at support_left, roller at support_right) has
    exactly twice the load-point stiffness of the left half with u_x = 0 on the ligament, and its
    ligament u_x is a rigid translation; proves the factor 2 and the half model's supports."""
    sl = int(fx.group_nodes(data, "support_left")[0])
    sr = int(fx.group_nodes(data, "support_right")[0])
    lig = fx.group_nodes(data, "ligament")
    k_full, nd_full, x_full = elastic_stiffness(data, np.arange(len(data.tri_tags)), [(sl, 0), (sl, 1), (sr, 1)])
    left_rows = np.nonzero(np.array([g == "left_half" for g in data.tri_group]))[0]
    k_half, _, _ = elastic_stiffness(data, left_rows, [(sl, 1)] + [(int(n), 0) for n in lig])
    ux_lig = x_full[[nd_full[int(n)][0] for n in lig]]
    spread = float(np.max(ux_lig) - np.min(ux_lig))
    rel = abs(k_full - 2.0 * k_half) / k_full
    if rel > 1e-9 or spread > 1e-9 * 1e-6:
        raise RuntimeError(f"symmetry check failed: full {k_full} vs 2 x half {2 * k_half} (rel {rel}), "
                           f"ligament u_x spread {spread}")
    return {"full_beam_stiffness_N_per_m": k_full, "two_x_half_stiffness_N_per_m": 2.0 * k_half,
            "relative_difference": rel, "full_beam_ligament_ux_spread_m_per_um": spread,
            "note": "continuous P1 elastic beam (no interface), 1 um load-point deflection"}


class SnapBack(Exception):
    """Displacement control cannot pass a point of the path (snap-back or non-convergence)."""

    def __init__(self, msg, info):
        super().__init__(msg)
        self.info = info


class HalfBeam:
    """The half beam x <= XM of the full mesh in dolfinx: spaces, dof maps, ligament data."""

    def __init__(self, data):
        self.data = data
        self.left_rows = np.nonzero(np.array([g == "left_half" for g in data.tri_group]))[0]
        fm = fx.build_mesh(data, self.left_rows)
        self.fm = fm
        m = fm.mesh
        self.V = fem.VectorFunctionSpace(m, ("Lagrange", 1))
        dofs = fx.dof_rows(fm, self.V)
        node_dof = {}
        for c in range(len(fm.tri_of_cell)):
            for i in range(3):
                node_dof[int(fm.cell_nodes[c, i])] = (int(dofs[c, i, 0]), int(dofs[c, i, 1]))
        self.node_dof = node_dof
        self.ndof = 2 * len(node_dof)

        lig = fx.group_nodes(data, "ligament")
        self.lig_nodes = lig[np.argsort(data.coords[lig, 1])]  # bottom to top
        self.lig_y = data.coords[self.lig_nodes, 1]
        self.lig_xdof = np.array([node_dof[n][0] for n in self.lig_nodes], dtype=np.int32)
        seg = np.diff(self.lig_y)
        w = np.zeros(len(self.lig_nodes))  # trapezoid weight (m) of each ligament node
        w[:-1] += 0.5 * seg
        w[1:] += 0.5 * seg
        if abs(w.sum() - DEPTH) > 1e-15:
            raise RuntimeError(f"ligament length {w.sum()} != D = {DEPTH}")
        self.lig_w = w
        (load_node,) = fx.group_nodes(data, "load_point")
        (sup_node,) = fx.group_nodes(data, "support_left")
        if load_node != self.lig_nodes[-1]:
            raise RuntimeError("load_point is not the top node of the ligament")
        self.load_y = node_dof[int(load_node)][1]
        self.sup_y = node_dof[int(sup_node)][1]

        # ligament facets: exterior facets whose two vertices are ligament nodes
        lig_set = set(self.lig_nodes.tolist())
        _, f_cells, v2g = fx.facet_vertices(m)
        f2v = m.topology.connectivity(1, 0)
        facets = [f for f, cc in enumerate(f_cells)
                  if len(cc) == 1 and all(int(fm.node_of_geom[v2g[v]]) in lig_set for v in f2v.links(f))]
        if len(facets) != len(self.lig_nodes) - 1:
            raise RuntimeError(f"found {len(facets)} ligament facets, expected {len(self.lig_nodes) - 1}")
        mt = dmesh.meshtags(m, 1, np.array(facets, dtype=np.int32), np.ones(len(facets), dtype=np.int32))
        self.ds_lig = ufl.Measure("ds", domain=m, subdomain_data=mt, metadata=fx.TRAPEZOID)(1)
        length = fem.assemble_scalar(fem.form(1.0 * self.ds_lig))
        if abs(length - DEPTH) > 1e-15:
            raise RuntimeError(f"ligament measure {length} != D")
        bc_dofs = np.array([self.sup_y, self.load_y], dtype=np.int32)
        self.bcs0 = [fem.dirichletbc(PETSc.ScalarType(0.0), bc_dofs, self.V.sub(1))]
        self.free = np.setdiff1d(np.arange(self.ndof), bc_dofs)

    def run(self, stop, max_steps):
        """Load-point displacement control until P < stop * P_peak after the peak.

        Uses the module's current GfI. Returns a dict (rows, ligament rows, numbers); raises
        SnapBack when a step cannot be completed even at 1e-3 of the fine step."""
        t_start = time.perf_counter()
        V, ds_lig = self.V, self.ds_lig
        u = fem.Function(V)
        v = ufl.TestFunction(V)
        du = ufl.TrialFunction(V)

        def eps(w):
            return ufl.sym(ufl.grad(w))

        def sigma(w):
            return fx.plane_stress_sigma(eps(w), E, NU)

        g_ufl = -2.0 * u[0]
        sig_c = ufl.conditional(ufl.le(g_ufl, G0), KN * g_ufl,
                                ufl.conditional(ufl.lt(g_ufl, W_END), ST0 * (W_END - g_ufl) / (W_END - G0), 0.0))
        work_c = ufl.conditional(
            ufl.le(g_ufl, G0), 0.5 * KN * g_ufl ** 2,
            ufl.conditional(ufl.lt(g_ufl, W_END), 0.5 * ST0 * G0 + 0.5 * (ST0 + sig_c) * (g_ufl - G0), GF1))
        # residual of the half beam: bulk internal force minus the cohesive traction sigma e_x
        F = THK * ufl.inner(sigma(u), eps(v)) * ufl.dx - THK * sig_c * v[0] * ds_lig
        J = ufl.derivative(F, u, du)
        F_form, J_form = fem.form(F), fem.form(J)
        bulk_form = fem.form(0.5 * THK * ufl.inner(sigma(u), eps(u)) * ufl.dx)
        wcoh_form = fem.form(THK * work_c * ds_lig)  # full-beam cohesive work (ligament once)

        ksp = PETSc.KSP().create(MPI.COMM_WORLD)
        ksp.setType("preonly")
        ksp.getPC().setType("lu")
        ksp.getPC().setFactorSolverType("mumps")
        load_y, sup_y, free, bcs0 = self.load_y, self.sup_y, self.free, self.bcs0

        def residual():
            b = fpetsc.assemble_vector(F_form)
            b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
            return b

        def newton(max_it=25):
            """Newton at the prescribed values already set in u: (iterations, residual) or (-1, r)."""
            rnorm = float("inf")
            for it in range(1, max_it + 1):
                b = residual()
                barr = b.getArray()
                rnorm = float(np.linalg.norm(barr[free]))
                if it > 1 and rnorm <= 1e-10 * max(abs(float(barr[load_y])), 1.0):
                    return it - 1, rnorm
                A = fpetsc.assemble_matrix(J_form, bcs=bcs0)
                A.assemble()
                b.scale(-1.0)
                fpetsc.set_bc(b, bcs0)
                ksp.setOperators(A)
                dx = A.createVecRight()
                ksp.solve(b, dx)
                ok = ksp.getConvergedReason() >= 0
                if ok:
                    u.x.array[:] += dx.getArray()
                A.destroy()
                if not ok:
                    return -1, rnorm
            return -1, rnorm

        # elastic predictor: the load-point displacement at which the bottom point reaches g0
        u.x.array[:] = 0.0
        u.x.array[load_y] = -1e-6
        if newton()[0] < 0:
            raise RuntimeError("elastic solve failed")
        delta_first = 1e-6 * G0 / (-2.0 * u.x.array[self.lig_xdof[0]])
        u.x.array[:] = 0.0

        n_lig = len(self.lig_nodes)
        rows = [(0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0, 0, 0, 0)]
        lig_rows = [(0, k, self.lig_y[k], 0.0, 0.0, 0.0) for k in range(n_lig)]
        g_max = np.full(n_lig, -np.inf)
        g_prev = np.zeros(n_lig)
        violations, worst_decrease = 0, 0.0
        peak_P, peak_step, peak_delta = 0.0, 0, 0.0
        w_ext, prev_Fy, prev_uy, uy = 0.0, 0.0, 0.0, 0.0
        # step sizes: coarse in the elastic part, fine from just before the first cracking through
        # the peak down to half the peak, then growing by 3 % a step (at most 4x) in the tail
        d_fine = delta_first / 50.0
        d = delta_first / 10.0
        step = total_it = cut_backs = 0
        u_conv = u.x.array.copy()
        stop_reason = "max steps reached"
        while step < max_steps:
            target = uy - d
            u.x.array[load_y] = target
            u.x.array[sup_y] = 0.0
            its, rnorm = newton()
            if its < 0:
                u.x.array[:] = u_conv
                d *= 0.5
                cut_backs += 1
                if d < 1e-3 * d_fine:
                    info = {"GfI_J_per_m2": GF1, "failed_after_step": step, "delta_m": -uy,
                            "load_N": rows[-1][3], "peak_load_N": peak_P, "peak_step": peak_step,
                            "load_drop_from_peak_N": peak_P - rows[-1][3],
                            "cut_backs": cut_backs}
                    raise SnapBack(f"GfI = {GF1:g} J/m^2: no converged step beyond delta = {-uy:.6e} m "
                                   f"(P = {rows[-1][3]:.6g} N, peak {peak_P:.6g} N at step {peak_step}) even at "
                                   f"1e-3 of the fine step: snap-back under load-point displacement control", info)
                continue
            step += 1
            total_it += its
            uy = target
            u_conv = u.x.array.copy()
            Fy = 2.0 * float(residual().getArray()[load_y])
            P = -Fy
            g = -2.0 * u.x.array[self.lig_xdof]
            # monotonic opening: once a point has passed g0 it must not close again
            dec = np.where(g_max > G0, g_prev - g, 0.0)
            violations += int(np.sum(dec > 1e-12 * W_END))
            worst_decrease = max(worst_decrease, float(np.max(dec)))
            g_max = np.maximum(g_max, g)
            g_prev = g
            u_bulk = 2.0 * float(fem.assemble_scalar(bulk_form))
            wc = THK * float(np.sum(self.lig_w * work_np(g)))
            wc_form = float(fem.assemble_scalar(wcoh_form))
            if abs(wc - wc_form) > 1e-12 * abs(wc):
                raise RuntimeError(f"step {step}: cohesive work by points {wc} vs by the form {wc_form}")
            stored_b = THK * float(np.sum(self.lig_w * stored_np(g, BETA)))
            diss_0 = wc - THK * float(np.sum(self.lig_w * stored_np(g, 0.0)))
            diss_1 = wc - THK * float(np.sum(self.lig_w * stored_np(g, 1.0)))
            w_ext += 0.5 * (Fy + prev_Fy) * (uy - prev_uy)
            prev_Fy, prev_uy = Fy, uy
            n_soft = int(np.sum((g > G0) & (g < W_END)))
            n_open = int(np.sum(g >= W_END))
            n_contact = int(np.sum(g < 0.0))
            rows.append((step, uy, Fy, P, g[0], wc - stored_b, w_ext, u_bulk, stored_b, wc, diss_0, diss_1,
                         rnorm, its, n_soft, n_open, n_contact))
            s = sigma_np(g)
            lig_rows.extend((step, k, self.lig_y[k], g[k], s[k], g_max[k]) for k in range(n_lig))
            if P > peak_P:
                peak_P, peak_step, peak_delta = P, step, -uy
            if step % 100 == 0:
                fx.log(f"  step {step}: delta {-uy:.4e} m, P {P:.6g} N, CMOD {g[0]:.4e} m, softening {n_soft}, "
                       f"open {n_open}, contact {n_contact}")
            if -uy + d > 0.9 * delta_first:
                d = d_fine if (step <= peak_step or P > 0.5 * peak_P) else min(d * 1.03, 4.0 * d_fine)
            if step > peak_step and P < stop * peak_P:
                stop_reason = f"load below {stop:g} of the peak"
                break
        else:
            raise SnapBack(f"GfI = {GF1:g}: {max_steps} steps without reaching {stop:g} of the peak",
                           {"steps": step})
        ksp.destroy()
        if violations:
            raise RuntimeError(f"opening not monotonic at {violations} point-steps (worst decrease "
                               f"{worst_decrease:.3e} m): the envelope law is not the GBK law here")
        arr = np.array(rows)
        slopes = np.diff(arr[:, 3]) / np.diff(-arr[:, 1])
        return {"rows": rows, "lig_rows": lig_rows, "arr": arr, "delta_first": delta_first, "d_fine": d_fine,
                "steps": step, "newton_iterations": total_it, "cut_backs": cut_backs, "stop_reason": stop_reason,
                "peak_P": peak_P, "peak_step": peak_step, "peak_delta": peak_delta,
                "monotonic_violations": violations, "worst_decrease": worst_decrease,
                "elastic_stiffness": float(slopes[0]), "steepest_slope": float(np.min(slopes)),
                "g_last": g, "wall_s": time.perf_counter() - t_start}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mesh", default=os.path.join(fx.REPO, "validation/meshes/tpb_h2p5.msh"))
    ap.add_argument("--out", default=os.path.join(fx.REPO, "validation/reference"))
    ap.add_argument("--stop", type=float, default=0.05,
                    help="stop once the load has fallen below this fraction of the peak (default 0.05)")
    ap.add_argument("--max-steps", type=int, default=3000)
    ap.add_argument("--gf1", type=float, default=200.0,
                    help="Mode-I fracture energy GfI (J/m^2) of the reference run (default 200)")
    ap.add_argument("--probe", type=float, nargs="*", default=[GF1_BRIEF, 100.0],
                    help="GfI values tried first and recorded (snap-back or not); default: 50 (the brief's) 100")
    ap.add_argument("--figure", default=os.path.join(fx.REPO, "validation/figures/fenicsx_tpb_curve.png"))
    args = ap.parse_args()
    t_start = time.perf_counter()

    data = fx.read_msh41(args.mesh)
    mesh_check = check_mesh(data)
    sym_check = symmetry_check(data)
    fx.log(f"symmetry: full-beam stiffness {sym_check['full_beam_stiffness_N_per_m']:.12g} N/m, 2 x half "
           f"{sym_check['two_x_half_stiffness_N_per_m']:.12g} N/m (rel {sym_check['relative_difference']:.1e})")
    hb = HalfBeam(data)

    probes = []
    for gf in args.probe:
        set_fracture_energy(gf)
        fx.log(f"probe GfI = {gf:g} J/m^2")
        try:
            r = hb.run(args.stop, args.max_steps)
            probes.append({"GfI_J_per_m2": gf, "snap_back": False, "peak_load_N": r["peak_P"],
                           "peak_displacement_m": r["peak_delta"], "steps": r["steps"],
                           "steepest_slope_N_per_m": r["steepest_slope"],
                           "steepest_slope_over_elastic": r["steepest_slope"] / r["elastic_stiffness"]})
            fx.log(f"  completed: peak {r['peak_P']:.6g} N, steepest slope / elastic "
                   f"{r['steepest_slope'] / r['elastic_stiffness']:.3f}")
        except SnapBack as exc:
            probes.append(dict(exc.info, snap_back=True, message=str(exc)))
            fx.log(f"  {exc}")

    set_fracture_energy(args.gf1)
    fx.log(f"reference run GfI = {args.gf1:g} J/m^2")
    r = hb.run(args.stop, args.max_steps)
    arr = r["arr"]
    P_col, diss_col, wext_col = arr[:, 3], arr[:, 5], arr[:, 6]
    imbalance = float(np.max(np.abs(wext_col - arr[:, 7] - arr[:, 9])) / np.max(np.abs(wext_col)))
    full_sep = GF1 * DEPTH * THK
    peak_P, peak_step = r["peak_P"], r["peak_step"]

    def fraction_at(level):
        """Dissipated energy / (GfI D t) at the first post-peak step with P < level * P_peak."""
        idx = np.nonzero((np.arange(len(P_col)) > peak_step) & (P_col < level * peak_P))[0]
        return None if len(idx) == 0 else float(diss_col[idx[0]] / full_sep)

    final_frac = float(diss_col[-1] / full_sep)
    if final_frac > 1.0 + 1e-12:
        raise RuntimeError(f"dissipated more than GfI D t: {final_frac}")
    g_last, w = r["g_last"], hb.lig_w
    open_len = float(np.sum(w[g_last >= W_END]))
    soft_len = float(np.sum(w[(g_last > G0) & (g_last < W_END)]))
    # fully separated points have dissipated GfI each: bounds on the total
    lower, upper = GF1 * open_len * THK, GF1 * (open_len + soft_len) * THK
    if not lower - 1e-12 <= diss_col[-1] <= upper + 1e-12:
        raise RuntimeError(f"dissipation {diss_col[-1]} outside [{lower}, {upper}]")

    params = {
        "geometry": {"length_m": L_BEAM, "span_m": SPAN, "depth_m": DEPTH, "thickness_m": THK,
                     "supports_at_x_m": [0.01, 0.21], "load_at": [XM, DEPTH], "ligament_x_m": XM, "notch": "none"},
        "bulk": {"E_Pa": E, "nu": NU, "analysis": "plane_stress", "element": "P1 (CST)"},
        "cohesive_mode_I": {"sigma_t0_Pa": ST0, "GfI_J_per_m2": GF1, "kn_Pa_per_m": KN, "softening": "linear",
                            "g0_m": G0, "w_m": W_END},
        "load": "prescribed u_y (negative = down) at load_point; u_y = 0 at the supports",
        "dissipated_energy_beta": BETA,
    }
    prov = fx.provenance(__file__, args.mesh, params)
    os.makedirs(args.out, exist_ok=True)
    header = ["step", "uy_load_m", "Fy_full_N", "P_full_N", "cmod_m", "dissipated_J", "external_work_J",
              "bulk_energy_J", "interface_stored_J", "cohesive_work_J", "dissipated_beta0_J", "dissipated_beta1_J",
              "residual_N", "newton_iterations", "points_softening", "points_open", "points_contact"]
    notes = [
        "FULL-beam quantities from the half model x <= 0.11 m (bulk x 2; the ligament, one interface, once).",
        "uy_load_m: prescribed load-point displacement (negative = down); Fy_full_N: y force the actuator applies",
        "on the beam = 2 x half-model reaction (negative = down); P_full_N = -Fy_full_N (load, positive);",
        "cmod_m: opening g = u_x(right) - u_x(left) at the ligament bottom (0.11, 0);",
        f"dissipated_J: int_ligament (W(g) - psi(g)) t with czfem's plastic_fraction beta = {BETA}, W = int sigma dg,",
        "psi = 1/2 sigma (g - beta (g - sigma/kn)) (the law's stored energy after monotonic opening);",
        "dissipated_beta0_J / _beta1_J: the same for beta = 0 / 1 (all equal GfI per area at full separation);",
        "external_work_J: trapezoid sum of Fy du_y; bulk_energy_J: strain energy; interface_stored_J: int psi t;",
        "cohesive_work_J: int W(g) t; residual_N: 2-norm of the half model's free-dof residual at convergence;",
        (f"points_*: ligament points (of {len(hb.lig_nodes)}) with g0 < g < w (softening), g >= w (open), "
         "g < 0 (contact)"),
    ]
    fx.write_csv(os.path.join(args.out, "tpb_curve.csv"), prov, notes, header, r["rows"])
    fx.write_csv(os.path.join(args.out, "tpb_ligament.csv"), prov,
                 ["per step and ligament point k (bottom to top; k = 0 is the CMOD point, the last the load",
                  "point): y (m), opening g (m), traction sigma (Pa, tension positive), g_max (m) so far"],
                 ["step", "k", "y", "g", "sigma", "g_max"], r["lig_rows"])

    mu = math.tan(math.radians(PHI_DEG))
    out = dict(prov)
    out.update({
        "run": "tpb_cohesive",
        "mesh_checks": mesh_check,
        "symmetry_check": sym_check,
        "half_model": {"selection": "triangles of physical surface left_half (= centroid x < 0.11) of the full mesh",
                       "triangles": int(len(hb.left_rows)), "nodes": len(hb.node_dof), "dofs": hb.ndof,
                       "ligament_nodes": int(len(hb.lig_nodes)), "ligament_node_weights_m": hb.lig_w.tolist(),
                       "bcs": "u_y = 0 at support_left; u_y prescribed at load_point; no u_x constraint (the "
                              "ligament springs carry it)",
                       "symmetry": "ligament traction sigma(g) e_x on the left half, g = -2 u_x, no shear traction",
                       "quadrature": "ligament: 2-point Newton-Cotes at the nodes (weight h/2 per segment end)",
                       "newton": "full tangent, PETSc LU (MUMPS), converged when ||r_free||_2 <= 1e-10 max(|R|, 1 N)"},
        "czfem_equivalent": {
            "mesh": prov["mesh_file"],
            "analysis": "plane_stress", "thickness_m": THK, "E_Pa": E, "nu": NU,
            "interfaces": "only on the physical curve 'ligament' (between left_half and right_half); every "
                          "ligament node, both end points included, split into a left and a right copy",
            "stiffness": {"kn": KN, "ks": KS},
            "gbk": {"sigma_t0_Pa": ST0, "c0_Pa": C0, "phi_deg": PHI_DEG, "GfI_J_per_m2": GF1, "GfII_J_per_m2": GF2,
                    "softening": "linear", "plastic_fraction": BETA},
            "no_cap_condition": {"mu_sigma_t0_le_c0": mu * ST0 <= C0,
                                 "GfI_over_st0_le_GfII_over_c0": GF1 / ST0 <= GF2 / C0, "mu": mu},
            "snap_back_guard": {"kn_min_Pa_per_m": 1.15 * ST0 ** 2 / (2 * GF1),
                                "ks_min_Pa_per_m": 1.15 * C0 ** 2 / (2 * GF2)},
            "bcs": {"support_left": "u_x = 0, u_y = 0", "support_right": "u_y = 0",
                    "load_point": "u_y prescribed (downward) on both copies (e.g. a rigid platen on the group); "
                                  "load = the group's y reaction"},
            "note": "the pin at support_left only adds a rigid x translation to the symmetric solution: loads, "
                    "jumps and energies are those of the symmetric half model",
        },
        "gf1_choice": {"brief_GfI_J_per_m2": GF1_BRIEF, "used_GfI_J_per_m2": GF1, "probes": probes},
        "hillerborg_length_m": E * GF1 / ST0 ** 2,
        "delta_first_crack_m": r["delta_first"],
        "step_fine_m": r["d_fine"],
        "steps": r["steps"],
        "newton_iterations": r["newton_iterations"],
        "cut_backs": r["cut_backs"],
        "stop_reason": r["stop_reason"],
        "elastic_stiffness_N_per_m": r["elastic_stiffness"],
        "steepest_softening_slope_N_per_m": r["steepest_slope"],
        "peak_load_N": peak_P,
        "peak_step": peak_step,
        "peak_displacement_m": r["peak_delta"],
        "peak_cmod_m": float(arr[peak_step, 4]),
        "final_load_N": float(P_col[-1]),
        "final_displacement_m": float(-arr[-1, 1]),
        "final_cmod_m": float(arr[-1, 4]),
        "dissipated_J": float(diss_col[-1]),
        "dissipated_beta0_J": float(arr[-1, 10]),
        "dissipated_beta1_J": float(arr[-1, 11]),
        "external_work_J": float(wext_col[-1]),
        "bulk_energy_J": float(arr[-1, 7]),
        "GfI_D_t_J": full_sep,
        "dissipated_fraction_of_GfI_D_t": final_frac,
        "dissipated_fraction_at_P_below": {f"{lv:g}": fraction_at(lv) for lv in (0.5, 0.3, 0.2, 0.1, 0.05)},
        "final_ligament": {"open_length_m": open_len, "softening_length_m": soft_len,
                           "open_fraction_of_D": open_len / DEPTH, "dissipation_bounds_J": [lower, upper],
                           "note": "fully separated points have dissipated GfI each; the total tends to GfI D t "
                                   "only as the whole ligament separates (deflection -> infinity)"},
        "energy_balance_max_rel": imbalance,
        "energy_balance_note": "max over steps of |W_ext - U_bulk - int W(g) t| / max W_ext; W_ext by trapezoid",
        "monotonic_opening": {"violations": r["monotonic_violations"], "worst_decrease_m": r["worst_decrease"],
                              "rule": "every point with g_max > g0 never closes (tolerance 1e-12 w)"},
        "wall_s": time.perf_counter() - t_start,
        "reference_run_wall_s": r["wall_s"],
    })
    fx.write_json(os.path.join(args.out, "tpb_params.json"), out)
    fx.log(f"tpb: GfI {GF1:g}, {r['steps']} steps ({r['stop_reason']}), peak {peak_P:.8g} N at delta "
           f"{r['peak_delta']:.5e} m (step {peak_step}), dissipated {diss_col[-1]:.6g} J = {final_frac:.4f} GfI D t, "
           f"energy imbalance {imbalance:.2e}, monotonic violations {r['monotonic_violations']}, "
           f"reference run {r['wall_s']:.1f} s")

    if args.figure:
        plot(arr, args.figure)


def plot(arr, path):
    """Quick-look figure: load vs deflection and vs CMOD."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        fx.log("matplotlib not available: no figure")
        return
    os.makedirs(os.path.dirname(path), exist_ok=True)
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    ax[0].plot(-arr[:, 1] * 1e3, arr[:, 3], "-")
    ax[0].set_xlabel("load-point deflection (mm)")
    ax[1].plot(arr[:, 4] * 1e3, arr[:, 3], "-")
    ax[1].set_xlabel("CMOD (mm)")
    for a_ in ax:
        a_.set_ylabel("load P, full beam (N)")
        a_.grid(True, alpha=0.3)
    fig.suptitle(f"FEniCSx reference: TPB beam, Mode-I cohesive ligament, linear softening, GfI = {GF1:g} J/m²")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
