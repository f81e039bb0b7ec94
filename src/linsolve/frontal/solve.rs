//! Solves with the multifrontal LU's factor: forward elimination and backward substitution supernode by
//! supernode, in lanes as the factorisation (see the parent module), two right-hand sides at a time.

use super::{FrontalLu, Lane};
use faer::linalg::matmul::matmul;
use faer::linalg::triangular_solve::{
    solve_unit_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{Accum, MatMut, MatRef, Par};
use rayon::prelude::*;

/// Supernodes whose panel has fewer entries than this are solved with plain loops; larger ones with faer's
/// triangular solves and matmul (vectorised for the machine it runs on).
const SOLVE_KERNEL_MIN_ENTRIES: usize = 512;

impl FrontalLu {
    /// Solves `A X = B` in place for `ncols` column-major right-hand sides (after a successful
    /// [`Self::factorize`]). Columns are solved two at a time: the factor is read once per pair.
    pub fn solve_in_place(&self, rhs: &mut [f64], ncols: usize) {
        debug_assert!(self.factorised);
        let n = self.plan.n;
        let mut col = 0;
        while col + 2 <= ncols {
            self.solve_columns::<2>(&mut rhs[col * n..(col + 2) * n]);
            col += 2;
        }
        if col < ncols {
            self.solve_columns::<1>(&mut rhs[col * n..(col + 1) * n]);
        }
    }

    /// Solves for `NC` column-major right-hand sides, interleaved while in the fill-reducing order. With
    /// lanes, each lane's subtrees are solved side by side on a copy of `x` (see [`Self::forward_in_lanes`],
    /// [`Self::backward_in_lanes`]); every entry gets the same operations in the same order as in the
    /// one-lane postorder, so the solution is the same to the bit. With one lane the same two functions run
    /// the postorder.
    fn solve_columns<const NC: usize>(&self, rhs: &mut [f64]) {
        let plan = &self.plan;
        let n = plan.n;
        let mut x = vec![[0.0; NC]; n];
        for (new, &old) in plan.perm_fwd.iter().enumerate() {
            for c in 0..NC {
                x[new][c] = rhs[c * n + old as usize];
            }
        }
        // With one lane there are no subtree lanes: the last lane is the whole postorder.
        self.forward_in_lanes(&mut x);
        self.backward_in_lanes(&mut x);
        for (new, &old) in plan.perm_fwd.iter().enumerate() {
            for c in 0..NC {
                rhs[c * n + old as usize] = x[new][c];
            }
        }
    }

    /// `x ← L⁻¹ P x` by lanes: every subtree lane on its own copy of `x`, side by side, updating the rows of
    /// its own subtrees at once and keeping its updates of the last lane's rows; then, in the one-lane
    /// postorder, the kept updates are subtracted and the last lane's supernodes eliminated.
    fn forward_in_lanes<const NC: usize>(&self, x: &mut [[f64; NC]]) {
        let plan = &self.plan;
        let last = (self.lanes.len() - 1) as u32;
        let x0: &[[f64; NC]] = x;
        // Every lane's copy of x and the updates it kept for the last lane's rows.
        let parts = self.lanes[..last as usize]
            .par_iter()
            .enumerate()
            .map(|(l, lane)| {
                let mut xl = x0.to_vec();
                let mut kept = Vec::new();
                let mut scratch = vec![[0.0; NC]; plan.k_max];
                let mut below = vec![[0.0; NC]; plan.front_rows];
                for &s in &plan.order[lane.nodes.clone()] {
                    let s = s as usize;
                    let t = self.forward_node(s, &mut xl, &mut scratch, &mut below);
                    for (t, &r) in t.iter().zip(plan.rows(s)) {
                        if plan.column_lane[r as usize] as usize == l {
                            subtract(&mut xl[r as usize], t);
                        } else {
                            kept.push(*t);
                        }
                    }
                }
                (xl, kept)
            })
            .collect::<Vec<_>>();
        for (lane, (xl, _)) in self.lanes.iter().zip(&parts) {
            self.copy_lane_blocks(lane, xl, x);
        }
        let mut cursor = vec![0usize; parts.len()];
        let mut scratch = vec![[0.0; NC]; plan.k_max];
        let mut below = vec![[0.0; NC]; plan.front_rows];
        for &s in &plan.postorder {
            let s = s as usize;
            let l = plan.lane_of[s];
            if l == last {
                let t = self.forward_node(s, x, &mut scratch, &mut below);
                for (t, &r) in t.iter().zip(plan.rows(s)) {
                    subtract(&mut x[r as usize], t);
                }
            } else {
                let (l, kept) = (l as usize, &parts[l as usize].1);
                for &r in plan.rows(s) {
                    if plan.column_lane[r as usize] == last {
                        subtract(&mut x[r as usize], &kept[cursor[l]]);
                        cursor[l] += 1;
                    }
                }
            }
        }
    }

    /// `x ← U⁻¹ x` by lanes: the last lane's supernodes first (reverse postorder; they need only each
    /// other), then every subtree lane side by side on its own copy of `x`, its blocks copied back.
    fn backward_in_lanes<const NC: usize>(&self, x: &mut [[f64; NC]]) {
        let plan = &self.plan;
        let last = self.lanes.len() - 1;
        let mut below = vec![[0.0; NC]; plan.front_rows];
        for &s in plan.order[self.lanes[last].nodes.clone()].iter().rev() {
            self.backward_node(s as usize, x, &mut below);
        }
        let x0: &[[f64; NC]] = x;
        let parts: Vec<Vec<[f64; NC]>> = self.lanes[..last]
            .par_iter()
            .map(|lane| {
                let mut xl = x0.to_vec();
                let mut below = vec![[0.0; NC]; plan.front_rows];
                for &s in plan.order[lane.nodes.clone()].iter().rev() {
                    self.backward_node(s as usize, &mut xl, &mut below);
                }
                xl
            })
            .collect();
        for (lane, xl) in self.lanes.iter().zip(&parts) {
            self.copy_lane_blocks(lane, xl, x);
        }
    }

    /// Copies the blocks of `lane`'s supernodes from the lane's copy `from` of the solution into `to`.
    fn copy_lane_blocks<const NC: usize>(
        &self,
        lane: &Lane,
        from: &[[f64; NC]],
        to: &mut [[f64; NC]],
    ) {
        let plan = &self.plan;
        for &s in &plan.order[lane.nodes.clone()] {
            let (b, e) = (
                plan.begin[s as usize] as usize,
                plan.end[s as usize] as usize,
            );
            to[b..e].copy_from_slice(&from[b..e]);
        }
    }

    /// Forward elimination of supernode `s` (fill-reducing order): its block of `x` permuted and solved
    /// with the unit `L11`; returns `L21 x_block`, the updates of the rows below it (`Plan::rows(s)`, in
    /// that order), held in `below`. `scratch` holds a block.
    fn forward_node<'b, const NC: usize>(
        &self,
        s: usize,
        x: &mut [[f64; NC]],
        scratch: &mut [[f64; NC]],
        below: &'b mut [[f64; NC]],
    ) -> &'b [[f64; NC]] {
        let plan = &self.plan;
        let (b, e) = (plan.begin[s] as usize, plan.end[s] as usize);
        let k = e - b;
        let p = plan.n_rows(s);
        let m = k + p;
        let panel = &self.values[plan.factor_ptr[s]..plan.factor_ptr[s] + m * k];
        let perm = &self.row_perm[plan.perm_ptr[s] as usize..plan.perm_ptr[s] as usize + k];
        let block = &mut scratch[..k];
        for (dst, &src) in block.iter_mut().zip(perm) {
            *dst = x[b + src as usize];
        }
        x[b..e].copy_from_slice(block);
        let below = &mut below[..p];
        if m * k >= SOLVE_KERNEL_MIN_ENTRIES {
            // faer's dense kernels: x_b ← L11⁻¹ x_b, below = L21 x_b
            let l = MatRef::from_column_major_slice_with_stride(panel, m, k, m);
            let mut xb = MatMut::from_row_major_slice_mut(x[b..e].as_flattened_mut(), k, NC);
            solve_unit_lower_triangular_in_place(l.get(..k, ..), xb.as_mut(), Par::Seq);
            matmul(
                MatMut::from_row_major_slice_mut(below.as_flattened_mut(), p, NC),
                Accum::Replace,
                l.get(k.., ..),
                xb.as_ref(),
                1.0,
                Par::Seq,
            );
            return below;
        }
        for j in 0..k {
            let xj = x[b + j];
            if xj.iter().all(|&v| v == 0.0) {
                continue;
            }
            let col = &panel[j * m..(j + 1) * m];
            for i in j + 1..k {
                for c in 0..NC {
                    x[b + i][c] -= col[i] * xj[c];
                }
            }
        }
        below.fill([0.0; NC]);
        for j in 0..k {
            let xj = x[b + j];
            for (t, &l) in below.iter_mut().zip(&panel[j * m + k..(j + 1) * m]) {
                for c in 0..NC {
                    t[c] += l * xj[c];
                }
            }
        }
        below
    }

    /// Backward substitution of supernode `s` (fill-reducing order): its block of `x` from the rows below it
    /// (gathered into `below`) through `U12`, then `U11`.
    fn backward_node<const NC: usize>(
        &self,
        s: usize,
        x: &mut [[f64; NC]],
        below: &mut [[f64; NC]],
    ) {
        let plan = &self.plan;
        let (b, e) = (plan.begin[s] as usize, plan.end[s] as usize);
        let k = e - b;
        let rows = plan.rows(s);
        let m = k + rows.len();
        let off = plan.factor_ptr[s];
        let panel = &self.values[off..off + m * k];
        let u12 = &self.values[off + m * k..off + m * k + k * rows.len()];
        let below = &mut below[..rows.len()];
        for (t, &r) in below.iter_mut().zip(rows) {
            *t = x[r as usize];
        }
        if m * k >= SOLVE_KERNEL_MIN_ENTRIES {
            // faer's dense kernels: x_b ← U11⁻¹ (x_b − U12 below)
            let mut xb = MatMut::from_row_major_slice_mut(x[b..e].as_flattened_mut(), k, NC);
            matmul(
                xb.as_mut(),
                Accum::Add,
                MatRef::from_column_major_slice(u12, k, rows.len()),
                MatRef::from_row_major_slice(below.as_flattened(), rows.len(), NC),
                -1.0,
                Par::Seq,
            );
            let u = MatRef::from_column_major_slice_with_stride(panel, m, k, m);
            solve_upper_triangular_in_place(u.get(..k, ..), xb, Par::Seq);
            return;
        }
        let block = &mut x[b..e];
        for (a, xr) in below.iter().enumerate() {
            for (xi, &u) in block.iter_mut().zip(&u12[a * k..(a + 1) * k]) {
                for c in 0..NC {
                    xi[c] -= u * xr[c];
                }
            }
        }
        for j in (0..k).rev() {
            let d = panel[j * m + j];
            let mut xj = x[b + j];
            for v in &mut xj {
                *v /= d;
            }
            x[b + j] = xj;
            for i in 0..j {
                for c in 0..NC {
                    x[b + i][c] -= panel[j * m + i] * xj[c];
                }
            }
        }
    }
}

/// `x ← x − t`, component by component.
fn subtract<const NC: usize>(x: &mut [f64; NC], t: &[f64; NC]) {
    for c in 0..NC {
        x[c] -= t[c];
    }
}
