//! Multifrontal LU of a matrix with a symmetric pattern and unsymmetric values, planned on the symmetric
//! structure (AMD ordering, the supernodes of the Cholesky factor), pivoting only within a supernode.
//!
//! Why: faer 0.24's sparse LU plans its fill on `AᵀA` (COLAMD, column elimination tree), which for a
//! structurally symmetric FE matrix is several times the fill of `A` itself (docs/benchmark.md). The
//! cohesive tangent after softening is unsymmetric in its values only, and close to a symmetric positive
//! definite matrix (bulk and interface stiffnesses dominate; softening slopes are ~1e-3 of `k_n`): the LU
//! with the Cholesky factor's structure (`L` has the pattern of the Cholesky factor, `U` its transpose) is
//! stable there. Every supernode is eliminated from a dense frontal matrix, its rows permuted only among
//! the supernode's own columns (partial pivoting inside the block, no delayed pivots). A zero or non-finite
//! pivot is refused ([`FrontalError::ZeroPivot`]); stability is checked where it matters, on every solve,
//! by [`super::LuSolver`] (backward error, iterative refinement, else faer's LU with partial pivoting).
//!
//! Parallel elimination: the fronts of disjoint subtrees of the elimination tree depend on nothing but
//! their own descendants. The symbolic analysis cuts the tree below its top into whole subtrees and deals
//! them to as many *lanes* as rayon has threads, balancing the work (flops) of the lanes; each lane
//! eliminates its subtrees in postorder with its own frontal workspace and stack of contribution blocks,
//! the lanes side by side, then a last lane eliminates the supernodes above them (the top separators, 13 %
//! of the work and 6 % of the factor's entries on the default disc). Each front still adds its children's
//! contributions in the same order, so the factor is the same to the bit with any number of lanes. The
//! solves run in lanes too: the forward solve of each lane's subtrees on a copy of the right-hand side,
//! its updates of the top rows kept and subtracted afterwards in the one-lane postorder; the backward
//! solve of the top first, then of the lanes side by side. Every entry sees the same operations in the
//! same order, so the solution is the same to the bit as well.
//!
//! Partial refactorisation ([`super::partial`]): where the memory allows, every contribution block keeps
//! its own place, so that a refactorisation eliminates again only the supernodes whose entries, or whose
//! descendants' entries, changed, and keeps the rest of the factor (the same to the bit).
//!
//! Unknowns and equations keep the pattern's numbering outside this module; inside, everything is in the
//! fill-reducing order `new = perm_inv[old]`.

mod solve;

use super::ordering::{faer_ordering, Order};
use super::partial::Refactor;
use super::{Pattern, SolveError};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::lu::partial_pivoting::factor::{lu_in_place, lu_in_place_scratch};
use faer::linalg::matmul::matmul;
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_unit_lower_triangular_in_place,
};
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, SymbolicCholeskyRaw,
};
use faer::sparse::linalg::{SupernodalThreshold, SymbolicSupernodalParams};
use faer::{Accum, MatMut, MatRef, Par, Side};
use rayon::prelude::*;
use std::ops::Range;

/// Fronts whose Schur update has fewer multiply-adds than this use plain loops; larger ones faer's matmul.
const DENSE_KERNEL_MIN_FLOPS: usize = 4096;

/// Why a numeric factorisation was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrontalError {
    /// Every pivot candidate of elimination step `column` (fill-reducing order) inside its supernode is
    /// zero (or one is not finite): a singular matrix, or one that needs a pivot from a later supernode.
    ZeroPivot { column: usize },
}

/// Symbolic analysis (done once per pattern), factor values and workspace of the multifrontal LU.
pub struct FrontalLu {
    plan: Plan,
    /// Factor of supernode `s` at `values[plan.factor_ptr[s]..]`: the `m × k` panel `[L11\U11; L21]`, then
    /// `U12` (`k × p`).
    values: Vec<f64>,
    /// Row permutation inside every supernode: row `i` of the factored block of `s` is row
    /// `row_perm[plan.perm_ptr[s] + i]` (block-local) of the assembled one.
    row_perm: Vec<u32>,
    /// The lanes of the numeric factorisation: all but the last eliminate whole subtrees side by side, the
    /// last the supernodes above them afterwards (one lane only when a split does not pay).
    lanes: Vec<Lane>,
    factorised: bool,
    /// Partial refactorisation ([`super::partial`]): present when every contribution block is kept.
    refactor: Option<Refactor>,
}

/// Parameters of the symbolic analysis ([`FrontalLu::with_options`]).
#[derive(Clone, Copy, Debug)]
struct Options<'a> {
    /// faer's supernode relaxation (`relax: None` keeps the fundamental supernodes, which the tests use
    /// to control where a pivot lies).
    supernodal_params: SymbolicSupernodalParams<'a>,
    /// Parallel lanes wanted, and the least work (flops) for which they are used.
    max_lanes: usize,
    min_parallel_flops: f64,
    /// Every contribution block is kept between factorisations (partial refactorisation) when all of
    /// them together take at most this share of the factor's entries; else they share a stack.
    keep_blocks_max_share: f64,
}

impl Default for Options<'_> {
    fn default() -> Self {
        Options {
            supernodal_params: SymbolicSupernodalParams::default(),
            max_lanes: rayon::current_num_threads(),
            min_parallel_flops: PARALLEL_ELIMINATION_MIN_FLOPS,
            keep_blocks_max_share: KEEP_BLOCKS_MAX_SHARE,
        }
    }
}

/// Partial refactorisation keeps every contribution block when they take at most this share of the
/// factor's entries and at most [`KEEP_BLOCKS_MAX_ENTRIES`] (more memory for less work; on the default disc
/// the blocks are 1.5 times the factor, 35 MB, at h = 0.5 mm 2.3 times, 216 MB: docs/benchmark.md).
pub const KEEP_BLOCKS_MAX_SHARE: f64 = 3.0;
/// Entries (8 bytes each) the kept contribution blocks may take at most: 1 GiB.
pub const KEEP_BLOCKS_MAX_ENTRIES: usize = 1 << 27;

/// What the symbolic analysis fixes: ordering, supernodes, tree, assembly maps, storage layout.
struct Plan {
    n: usize,
    /// `perm_fwd[new] = old` (fill-reducing order).
    perm_fwd: Vec<u32>,
    /// Supernodes in the order of elimination: lane after lane, each lane's subtrees in postorder and the
    /// last lane's supernodes (the ancestors of the others') in postorder too; children always come before
    /// their parent.
    order: Vec<u32>,
    /// Supernodes in a postorder of the supernodal elimination tree (children before parents, every
    /// subtree contiguous): the order of the forward solve, reversed for the backward solve. It is the
    /// elimination order of one lane, so that the solution does not depend on the lanes by a rounding.
    postorder: Vec<u32>,
    /// First column and past-the-end column of every supernode (fill-reducing order).
    begin: Vec<u32>,
    end: Vec<u32>,
    /// Rows below the diagonal block of supernode `s`: `pattern[pattern_ptr[s]..pattern_ptr[s + 1]]`.
    pattern_ptr: Vec<u32>,
    pattern: Vec<u32>,
    /// Position of every `pattern` entry in the frontal matrix of the supernode's parent (increasing).
    parent_slot: Vec<u32>,
    /// How many of a supernode's `pattern` entries fall in its parent's diagonal block (they come first).
    in_parent_block: Vec<u32>,
    /// Children of supernode `s` in postorder, `children[children_ptr[s]..children_ptr[s + 1]]`: their
    /// contribution blocks are added to the front of `s` in this order, whatever lane computed them.
    children_ptr: Vec<u32>,
    children: Vec<u32>,
    /// `(value index in the pattern, column-major offset in the front)` of every original entry.
    assembly_ptr: Vec<u32>,
    assembly: Vec<(u32, u32)>,
    /// Offsets of supernode `s`'s factor in `values` and of its row permutation in `row_perm` (both laid
    /// out in `order`, so that every lane owns one contiguous part of each).
    factor_ptr: Vec<usize>,
    perm_ptr: Vec<u32>,
    /// Lane that eliminates supernode `s`, and where in that lane's stack its contribution block lies.
    lane_of: Vec<u32>,
    /// Lane of every column (fill-reducing order): that of its supernode.
    column_lane: Vec<u32>,
    block_at: Vec<usize>,
    /// Largest number of rows below a supernode's block, and of columns in a block.
    front_rows: usize,
    k_max: usize,
    /// Flops of one numeric factorisation ([`front_flops`] summed).
    flops: f64,
    /// Every contribution block has a place of its own (`block_at`), kept between factorisations.
    blocks_kept: bool,
}

/// One lane of the numeric factorisation: a run of `Plan::order`, eliminated on one thread with its own
/// workspace.
struct Lane {
    /// The lane's supernodes, `order[nodes]`, and its parts of the factor, `values[values]`, and of the row
    /// permutations, `row_perm[perms]`.
    nodes: Range<usize>,
    values: Range<usize>,
    perms: Range<usize>,
    /// Workspace for a front's trailing block F22 (`p²` of the lane's largest front; empty when the blocks
    /// are kept, each written in its own place).
    front: Vec<f64>,
    dense: DenseScratch,
    /// Contribution blocks of the lane's supernodes, each at its `Plan::block_at` (a stack: a block is
    /// overwritten once its parent, in the same lane, has consumed it).
    stack: Vec<f64>,
}

/// Factorisations of less work than this (flops, [`FrontalLu::flops`]) run on one lane: below it, starting
/// the lanes costs more than eliminating side by side saves (`czfem bench` shows both; docs/benchmark.md).
pub const PARALLEL_ELIMINATION_MIN_FLOPS: f64 = 2e8;

/// A split into lanes is kept only if its critical path (the heaviest lane plus the supernodes above the
/// lanes) is at most this share of the whole work.
const PARALLEL_MAX_CRITICAL_SHARE: f64 = 0.8;

/// Subtrees cut from the top of the tree at most while looking for a balanced split.
const MAX_CUTS: usize = 64;

impl FrontalLu {
    /// Symbolic analysis of a pattern that is symmetric, `transpose[k]` being the position of entry
    /// `(c, r)` for the entry `(r, c)` at position `k`. The work is split into as many lanes as rayon has
    /// threads (at the time of the call) where that pays; the factor is the same to the bit in any case.
    /// `order`: the fill-reducing ordering (`None`: AMD).
    pub fn new(
        pattern: &Pattern,
        transpose: &[u32],
        order: Option<&Order>,
    ) -> Result<Self, SolveError> {
        Self::with_options(pattern, transpose, order, Options::default())
    }

    /// [`Self::new`] with the [`Options`] of the analysis.
    fn with_options(
        pattern: &Pattern,
        transpose: &[u32],
        order: Option<&Order>,
        options: Options<'_>,
    ) -> Result<Self, SolveError> {
        let Options {
            supernodal_params,
            max_lanes,
            min_parallel_flops,
            keep_blocks_max_share,
        } = options;
        let n = pattern.n;
        if transpose.len() != pattern.nnz() {
            return Err(SolveError::Pattern(
                "the multifrontal LU needs a symmetric pattern".into(),
            ));
        }
        let sn = supernodes(pattern, order, supernodal_params)?;
        let ns = sn.len();

        let mut super_of = vec![0u32; n];
        for s in 0..ns {
            super_of[sn.begin[s] as usize..sn.end[s] as usize].fill(s as u32);
        }
        let parent: Vec<Option<usize>> = (0..ns)
            .map(|s| {
                sn.rows(s)
                    .iter()
                    .min()
                    .map(|&r| super_of[r as usize] as usize)
            })
            .collect();
        let postorder = postorder(&parent);
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); ns];
        for &s in &postorder {
            if let Some(p) = parent[s as usize] {
                children[p].push(s as usize);
            }
        }
        let flops: Vec<f64> = (0..ns)
            .map(|s| front_flops((sn.end[s] - sn.begin[s]) as usize, sn.rows(s).len()))
            .collect();
        let groups = split_subtrees(&postorder, &children, &flops, max_lanes, min_parallel_flops);
        let (order, lane_of, lane_nodes) = elimination_order(&postorder, &children, &groups);

        let n_lanes = lane_nodes.len();
        let Layout {
            parent_slot,
            in_parent_block,
            assembly_ptr,
            assembly,
            factor_ptr,
            perm_ptr,
            block_at,
            kept_at,
            kept_len,
            k_max,
            stack_peak,
            lane_rows,
            lane_values,
            lane_perms,
            total,
            total_perm,
        } = layout(
            pattern, transpose, &sn, &children, &order, &lane_of, n_lanes,
        )?;
        // Every contribution block kept for partial refactorisations, if they fit in the share allowed.
        let kept = kept_len.iter().sum::<usize>();
        let keep =
            kept as f64 <= keep_blocks_max_share * total as f64 && kept <= KEEP_BLOCKS_MAX_ENTRIES;
        let (block_at, stack_len) = if keep {
            (kept_at, kept_len)
        } else {
            (block_at, stack_peak)
        };
        let mut children_ptr = Vec::with_capacity(ns + 1);
        let mut children_flat = Vec::with_capacity(ns);
        children_ptr.push(0u32);
        for kids in &children {
            children_flat.extend(kids.iter().map(|&c| c as u32));
            children_ptr.push(children_flat.len() as u32);
        }
        let front_rows = lane_rows.iter().copied().max().unwrap_or(0);
        let mut lanes = Vec::with_capacity(n_lanes);
        let (mut value_at, mut perm_at) = (0, 0);
        for (l, nodes) in lane_nodes.into_iter().enumerate() {
            let values = value_at..value_at + lane_values[l];
            let perms = perm_at..perm_at + lane_perms[l];
            (value_at, perm_at) = (values.end, perms.end);
            lanes.push(Lane {
                nodes,
                values,
                perms,
                // (unused when the blocks are kept: each is its own front's F22)
                front: vec![0.0; if keep { 0 } else { lane_rows[l] * lane_rows[l] }],
                dense: DenseScratch::new(k_max)?,
                stack: vec![0.0; stack_len[l]],
            });
        }
        let mut values = Vec::new();
        values
            .try_reserve_exact(total)
            .map_err(|_| SolveError::Symbolic("out of memory for the LU factors".into()))?;
        values.resize(total, 0.0);
        let refactor = keep.then(|| Refactor::new(owners(pattern.nnz(), &assembly_ptr, &assembly)));
        Ok(FrontalLu {
            plan: Plan {
                n,
                perm_fwd: sn.perm_fwd,
                order,
                begin: sn.begin,
                end: sn.end,
                pattern_ptr: sn.pattern_ptr,
                pattern: sn.below,
                parent_slot,
                in_parent_block,
                children_ptr,
                children: children_flat,
                assembly_ptr,
                assembly,
                factor_ptr,
                perm_ptr,
                column_lane: (0..n).map(|j| lane_of[super_of[j] as usize]).collect(),
                lane_of,
                block_at,
                postorder,
                front_rows,
                k_max,
                flops: flops.iter().sum(),
                blocks_kept: keep,
            },
            values,
            row_perm: vec![0; total_perm],
            lanes,
            factorised: false,
            refactor,
        })
    }

    /// Stored entries of `L` and `U` together (the diagonal once).
    pub fn factor_entries(&self) -> usize {
        self.values.len()
    }

    /// Flops of one numeric factorisation (dense kernels' count: panel LU, `U12`, Schur updates).
    pub fn flops(&self) -> f64 {
        self.plan.flops
    }

    /// Number of lanes the numeric factorisation runs in (1: one thread; else all but one run side by side).
    pub fn lanes(&self) -> usize {
        self.lanes.len()
    }

    /// Numeric factorisation of the values `vals` (in the order of the pattern's entries): the lanes of
    /// whole subtrees side by side on rayon's threads, then the last lane.
    pub fn factorize(&mut self, vals: &[f64]) -> Result<(), FrontalError> {
        self.factorised = false;
        let FrontalLu {
            plan,
            values,
            row_perm,
            lanes,
            refactor,
            ..
        } = self;
        let plan = &*plan;
        // With partial refactorisation only the dirty supernodes are eliminated (none skipped: empty).
        let dirty: &[bool] = match refactor.as_mut() {
            Some(r) => r.mark(
                vals,
                &plan.postorder,
                |s| {
                    &plan.children[plan.children_ptr[s] as usize..plan.children_ptr[s + 1] as usize]
                },
                |s| front_flops((plan.end[s] - plan.begin[s]) as usize, plan.n_rows(s)),
            ),
            None => &[],
        };
        let result = Self::eliminate_lanes(plan, values, row_perm, lanes, vals, dirty);
        if let Some(r) = refactor.as_mut() {
            match result {
                Ok(()) => r.commit(vals),
                Err(_) => r.invalidate(),
            }
        }
        result?;
        self.factorised = true;
        Ok(())
    }

    /// The next factorisation eliminates every supernode, keeping nothing of the last one.
    pub fn forget(&mut self) {
        if let Some(r) = self.refactor.as_mut() {
            r.invalidate();
        }
    }

    /// Share of the elimination work that partial refactorisation kept from earlier factorisations, over
    /// all factorisations so far (`None`: the contribution blocks are not kept, everything is eliminated).
    pub fn kept_share(&self) -> Option<f64> {
        self.refactor.as_ref().map(Refactor::kept_share)
    }

    /// The lanes of whole subtrees side by side on rayon's threads, then the last lane; only the supernodes
    /// marked in `dirty` (all if it is empty).
    fn eliminate_lanes(
        plan: &Plan,
        values: &mut [f64],
        row_perm: &mut [u32],
        lanes: &mut [Lane],
        vals: &[f64],
        dirty: &[bool],
    ) -> Result<(), FrontalError> {
        let input = Input { vals, dirty };
        let last = lanes.len() - 1;
        let (subtrees, top) = lanes.split_at_mut(last);
        let mut parts = Vec::with_capacity(subtrees.len());
        let (mut values_rest, mut perms_rest) = (&mut values[..], &mut row_perm[..]);
        for lane in subtrees.iter() {
            let (v, vr) = std::mem::take(&mut values_rest).split_at_mut(lane.values.len());
            let (p, pr) = std::mem::take(&mut perms_rest).split_at_mut(lane.perms.len());
            (values_rest, perms_rest) = (vr, pr);
            parts.push((v, p));
        }
        subtrees
            .par_iter_mut()
            .zip(parts)
            .enumerate()
            .map(|(id, (lane, (v, p)))| eliminate_lane(plan, id, lane, v, p, input, &[]))
            .collect::<Result<Vec<()>, FrontalError>>()?;
        eliminate_lane(
            plan,
            subtrees.len(),
            &mut top[0],
            values_rest,
            perms_rest,
            input,
            subtrees,
        )
    }
}

impl Plan {
    fn rows(&self, s: usize) -> &[u32] {
        &self.pattern[self.pattern_ptr[s] as usize..self.pattern_ptr[s + 1] as usize]
    }

    fn n_rows(&self, s: usize) -> usize {
        (self.pattern_ptr[s + 1] - self.pattern_ptr[s]) as usize
    }
}

/// The supernode each of `n_values` values is assembled into (`assembly_ptr`, `assembly` of the plan).
fn owners(n_values: usize, assembly_ptr: &[u32], assembly: &[(u32, u32)]) -> Vec<u32> {
    let mut owner = vec![0u32; n_values];
    for s in 0..assembly_ptr.len() - 1 {
        for &(v, _) in &assembly[assembly_ptr[s] as usize..assembly_ptr[s + 1] as usize] {
            owner[v as usize] = s as u32;
        }
    }
    owner
}

/// The matrix a factorisation eliminates: its values (in the order of the pattern's entries) and the
/// supernodes to eliminate ([`super::partial`]; empty: all).
#[derive(Clone, Copy)]
struct Input<'a> {
    vals: &'a [f64],
    dirty: &'a [bool],
}

/// Eliminates the supernodes of lane `id` in elimination order. Each front is assembled from the original
/// entries and its children's contribution blocks (from this lane's stack, or from a lane of `done` for the
/// roots of their subtrees), factorised where its factor is stored (`values` and `row_perm` being this
/// lane's parts of them), and its own contribution block is left on the lane's stack.
fn eliminate_lane(
    plan: &Plan,
    id: usize,
    lane: &mut Lane,
    values: &mut [f64],
    row_perm: &mut [u32],
    input: Input<'_>,
    done: &[Lane],
) -> Result<(), FrontalError> {
    let Input { vals, dirty } = input;
    let Lane {
        nodes,
        values: value_range,
        perms: perm_range,
        front,
        dense,
        stack,
    } = lane;
    for &s in &plan.order[nodes.clone()] {
        let s = s as usize;
        if !dirty.is_empty() && !dirty[s] {
            continue; // its factor and contribution block are those of the last factorisation
        }
        let (b, e) = (plan.begin[s] as usize, plan.end[s] as usize);
        let k = e - b;
        let p = plan.n_rows(s);
        let m = k + p;
        // The front is factorised where its factor is stored: the panel [F11; F21] (m × k) and F12 (k × p)
        // in `values`; F22 (p × p) in `front`, written by the Schur product.
        let at = plan.factor_ptr[s] - value_range.start;
        let factor = &mut values[at..at + m * k + k * p];
        factor.fill(0.0);
        for &(v, off) in
            &plan.assembly[plan.assembly_ptr[s] as usize..plan.assembly_ptr[s + 1] as usize]
        {
            factor[off as usize] += vals[v as usize];
        }
        let (panel, u12) = factor.split_at_mut(m * k);
        // With the blocks kept, every block has a place of its own, after its descendants' in the lane's
        // stack: the Schur product is written there directly (a stack's top is still being read).
        let start = plan.block_at[s];
        let (lane_blocks, own): (&mut [f64], &mut [f64]) = if plan.blocks_kept {
            stack.split_at_mut(start)
        } else {
            (&mut stack[..], &mut [])
        };
        let kids = &plan.children[plan.children_ptr[s] as usize..plan.children_ptr[s + 1] as usize];
        // Each child's (slots in this front, how many fall in this block, contribution block, size).
        let child_blocks = || {
            kids.iter().map(|&c| {
                let c = c as usize;
                let pc = plan.n_rows(c);
                let lane_c = plan.lane_of[c] as usize;
                let home: &[f64] = if lane_c == id {
                    lane_blocks
                } else {
                    &done[lane_c].stack
                };
                let start = plan.block_at[c];
                (
                    &plan.parent_slot
                        [plan.pattern_ptr[c] as usize..plan.pattern_ptr[c + 1] as usize],
                    plan.in_parent_block[c] as usize,
                    &home[start..start + pc * pc],
                    pc,
                )
            })
        };
        // Their columns and rows in this block go into the panel and F12 now, the rest into F22 after the
        // elimination.
        for (slots, nb, block, pc) in child_blocks() {
            for (bcol, &sc) in slots.iter().enumerate() {
                let src = &block[bcol * pc..(bcol + 1) * pc];
                let sc = sc as usize;
                if sc < k {
                    let dst = &mut panel[sc * m..(sc + 1) * m];
                    for (&sr, &v) in slots.iter().zip(src) {
                        dst[sr as usize] += v;
                    }
                } else {
                    let dst = &mut u12[(sc - k) * k..(sc - k + 1) * k];
                    for (&sr, &v) in slots[..nb].iter().zip(&src[..nb]) {
                        dst[sr as usize] += v;
                    }
                }
            }
        }

        let f22 = if plan.blocks_kept {
            &mut own[..p * p]
        } else {
            &mut front[..p * p]
        };
        let perm_at = plan.perm_ptr[s] as usize - perm_range.start;
        eliminate(
            panel,
            u12,
            f22,
            m,
            k,
            &mut row_perm[perm_at..perm_at + k],
            dense,
        )
        .map_err(|j| FrontalError::ZeroPivot { column: b + j })?;

        for (slots, nb, block, pc) in child_blocks() {
            for (bcol, &sc) in slots.iter().enumerate().skip(nb) {
                let src = &block[bcol * pc + nb..(bcol + 1) * pc];
                let dst = &mut f22[(sc as usize - k) * p..(sc as usize - k + 1) * p];
                for (&sr, &v) in slots[nb..].iter().zip(src) {
                    dst[sr as usize - k] += v;
                }
            }
        }
        if !plan.blocks_kept {
            lane_blocks[start..start + p * p].copy_from_slice(f22);
        }
    }
    Ok(())
}

/// Supernodes of the Cholesky structure of the pattern in faer's fill-reducing (AMD) order, with the rows
/// below each supernode's diagonal block.
struct Supernodes {
    /// The fill-reducing permutation and its inverse.
    perm_fwd: Vec<u32>,
    perm_inv: Vec<u32>,
    /// Columns `begin[s]..end[s]` form supernode `s`.
    begin: Vec<u32>,
    end: Vec<u32>,
    /// Rows below supernode `s`: `below[pattern_ptr[s]..pattern_ptr[s + 1]]`, sorted.
    pattern_ptr: Vec<u32>,
    below: Vec<u32>,
}

impl Supernodes {
    fn len(&self) -> usize {
        self.begin.len()
    }

    /// Rows below supernode `s`.
    fn rows(&self, s: usize) -> &[u32] {
        &self.below[self.pattern_ptr[s] as usize..self.pattern_ptr[s + 1] as usize]
    }
}

/// faer's symbolic Cholesky analysis of `pattern` as [`Supernodes`].
fn supernodes(
    pattern: &Pattern,
    order: Option<&Order>,
    supernodal_params: SymbolicSupernodalParams<'_>,
) -> Result<Supernodes, SolveError> {
    let n = pattern.n;
    let params = CholeskySymbolicParams {
        supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
        supernodal_params,
        ..Default::default()
    };
    let symbolic = factorize_symbolic_cholesky(
        pattern.symbolic(),
        Side::Lower,
        faer_ordering(order),
        params,
    )
    .map_err(|e| SolveError::Symbolic(format!("{e:?}")))?;
    let (perm_fwd, perm_inv) = match symbolic.perm() {
        Some(p) => {
            let (f, i) = p.arrays();
            (f.to_vec(), i.to_vec())
        }
        None => ((0..n as u32).collect(), (0..n as u32).collect()),
    };
    // Supernodes: faer's, or one per column where faer chose the simplicial structure (it does when
    // elimination costs no flops, e.g. a diagonal or tiny matrix).
    let mut begin = Vec::new();
    let mut end = Vec::new();
    let mut pattern_ptr = vec![0u32];
    let mut below: Vec<u32> = Vec::new();
    match symbolic.raw() {
        SymbolicCholeskyRaw::Supernodal(sn) => {
            begin.extend_from_slice(sn.supernode_begin());
            end.extend_from_slice(sn.supernode_end());
            for s in 0..sn.n_supernodes() {
                below.extend_from_slice(sn.supernode(s).pattern());
                pattern_ptr.push(below.len() as u32);
            }
        }
        SymbolicCholeskyRaw::Simplicial(sc) => {
            for j in 0..n {
                begin.push(j as u32);
                end.push(j as u32 + 1);
                let col = &sc.row_idx()[sc.col_ptr()[j] as usize..sc.col_ptr()[j + 1] as usize];
                below.extend(col.iter().filter(|&&r| r as usize > j));
                pattern_ptr.push(below.len() as u32);
            }
        }
    }
    let ns = begin.len();
    // Sorted, so that a child's rows map to increasing positions of its parent's front.
    for s in 0..ns {
        below[pattern_ptr[s] as usize..pattern_ptr[s + 1] as usize].sort_unstable();
    }
    Ok(Supernodes {
        perm_fwd,
        perm_inv,
        begin,
        end,
        pattern_ptr,
        below,
    })
}

/// Where everything of the numeric factorisation goes, in elimination order: front positions, assembly maps,
/// the parents' slots and the storage layout of the factor and of every lane's stack.
struct Layout {
    parent_slot: Vec<u32>,
    in_parent_block: Vec<u32>,
    assembly_ptr: Vec<u32>,
    assembly: Vec<(u32, u32)>,
    factor_ptr: Vec<usize>,
    perm_ptr: Vec<u32>,
    block_at: Vec<usize>,
    /// Where every supernode's contribution block lies when all are kept (none overwritten), and the
    /// length of each lane's blocks then.
    kept_at: Vec<usize>,
    kept_len: Vec<usize>,
    k_max: usize,
    /// Per lane: peak stack length, largest rows below a block, length of the factor and of the row
    /// permutations.
    stack_peak: Vec<usize>,
    lane_rows: Vec<usize>,
    lane_values: Vec<usize>,
    lane_perms: Vec<usize>,
    /// Length of the factor and of the row permutations.
    total: usize,
    total_perm: usize,
}

/// Lays the factorisation out for supernodes `sn` eliminated in `order` by lanes `lane_of` (of `n_lanes`).
fn layout(
    pattern: &Pattern,
    transpose: &[u32],
    sn: &Supernodes,
    children: &[Vec<usize>],
    order: &[u32],
    lane_of: &[u32],
    n_lanes: usize,
) -> Result<Layout, SolveError> {
    let (n, ns) = (pattern.n, sn.len());
    let mut slot = vec![u32::MAX; n];
    let mut parent_slot = vec![0u32; sn.below.len()];
    let mut in_parent_block = vec![0u32; ns];
    let mut assembly_ptr = Vec::with_capacity(ns + 1);
    let mut assembly = Vec::with_capacity(2 * pattern.nnz());
    assembly_ptr.push(0u32);
    let mut factor_ptr = vec![0usize; ns];
    let mut perm_ptr = vec![0u32; ns];
    let mut block_at = vec![0usize; ns];
    let mut kept_at = vec![0usize; ns];
    let mut kept_len = vec![0usize; n_lanes];
    let mut k_max = 0usize;
    let mut stack_len = vec![0usize; n_lanes];
    let mut stack_peak = vec![0usize; n_lanes];
    let mut lane_rows = vec![0usize; n_lanes];
    // Each lane's length of the factor and of the row permutations (the lanes are laid out in order).
    let mut lane_values = vec![0usize; n_lanes];
    let mut lane_perms = vec![0usize; n_lanes];
    let mut assembly_by_super: Vec<Vec<(u32, u32)>> = vec![Vec::new(); ns];
    let (mut total, mut total_perm) = (0usize, 0usize);
    for &s in order {
        let s = s as usize;
        let lane = lane_of[s] as usize;
        let (b, e) = (sn.begin[s] as usize, sn.end[s] as usize);
        let k = e - b;
        let m = k + sn.rows(s).len();
        for (j, col) in (b..e).enumerate() {
            slot[col] = j as u32;
        }
        for (a, &r) in sn.rows(s).iter().enumerate() {
            slot[r as usize] = (k + a) as u32;
        }
        for &c in &children[s] {
            let range = sn.pattern_ptr[c] as usize..sn.pattern_ptr[c + 1] as usize;
            for q in range {
                let r = sn.below[q] as usize;
                if slot[r] == u32::MAX {
                    return Err(SolveError::Symbolic(
                        "a child's rows are not in its parent's front".into(),
                    ));
                }
                parent_slot[q] = slot[r];
                if (slot[r] as usize) < k {
                    in_parent_block[c] += 1;
                }
            }
            // A child's block leaves its lane's stack here if it lies in this lane's; the blocks of
            // the other lanes' subtree roots stay where they are until the next factorisation.
            if lane_of[c] as usize == lane {
                stack_len[lane] -= sn.rows(c).len().pow(2);
            }
        }
        let map = &mut assembly_by_super[s];
        for (j, new_col) in (b..e).enumerate() {
            let old_col = sn.perm_fwd[new_col] as usize;
            for q in pattern.col_ptr[old_col] as usize..pattern.col_ptr[old_col + 1] as usize {
                let new_row = sn.perm_inv[pattern.row_idx[q] as usize] as usize;
                if new_row < b {
                    continue;
                }
                let i = slot[new_row] as usize;
                if i == u32::MAX as usize {
                    return Err(SolveError::Symbolic(
                        "an entry lies outside the Cholesky structure".into(),
                    ));
                }
                // Column part (L11, U11, L21) into the panel, row part into U12 (k × p).
                map.push((q as u32, (i + j * m) as u32));
                if new_row >= e {
                    map.push((transpose[q], (m * k + j + (i - k) * k) as u32));
                }
            }
        }
        if m * k + k * (m - k) > u32::MAX as usize {
            return Err(SolveError::Symbolic("a front exceeds the u32 range".into()));
        }
        for col in b..e {
            slot[col] = u32::MAX;
        }
        for &r in sn.rows(s) {
            slot[r as usize] = u32::MAX;
        }
        factor_ptr[s] = total;
        total += m * k + k * (m - k);
        lane_values[lane] += m * k + k * (m - k);
        perm_ptr[s] = total_perm as u32;
        total_perm += k;
        lane_perms[lane] += k;
        k_max = k_max.max(k);
        lane_rows[lane] = lane_rows[lane].max(m - k);
        block_at[s] = stack_len[lane];
        kept_at[s] = kept_len[lane];
        kept_len[lane] += (m - k).pow(2);
        stack_len[lane] += (m - k).pow(2);
        stack_peak[lane] = stack_peak[lane].max(stack_len[lane]);
    }
    for s in 0..ns {
        assembly.extend_from_slice(&assembly_by_super[s]);
        assembly_ptr.push(assembly.len() as u32);
    }
    Ok(Layout {
        parent_slot,
        in_parent_block,
        assembly_ptr,
        assembly,
        factor_ptr,
        perm_ptr,
        block_at,
        kept_at,
        kept_len,
        k_max,
        stack_peak,
        lane_rows,
        lane_values,
        lane_perms,
        total,
        total_perm,
    })
}

/// Flops of eliminating a supernode of `k` columns with `p` rows below it: the panel's LU, `U12` and the
/// Schur update `L21 U12` (two per multiply-add).
fn front_flops(k: usize, p: usize) -> f64 {
    let (k, p) = (k as f64, p as f64);
    2.0 / 3.0 * k * k * k + 2.0 * k * k * p + 2.0 * k * p * p
}

/// Groups of whole subtrees of the elimination forest (`children` lists, `postorder`) for `lanes` threads,
/// with the work (`flops` per supernode) balanced: starting from the roots, the heaviest subtree is cut off
/// its children (its root left for after the groups) as long as that shortens the critical path, the
/// heaviest group plus the supernodes left above; subtrees are dealt to groups heaviest first, each to the
/// lightest group. Empty when a split does not pay (one lane, work below `min_flops`, or a critical path
/// above [`PARALLEL_MAX_CRITICAL_SHARE`] of the work). Every group lists its roots in postorder.
fn split_subtrees(
    postorder: &[u32],
    children: &[Vec<usize>],
    flops: &[f64],
    lanes: usize,
    min_flops: f64,
) -> Vec<Vec<usize>> {
    let ns = flops.len();
    let total: f64 = flops.iter().sum();
    if lanes < 2 || total < min_flops || ns < 2 {
        return Vec::new();
    }
    let mut work = flops.to_vec();
    let mut position = vec![0usize; ns];
    let mut is_child = vec![false; ns];
    for (i, &s) in postorder.iter().enumerate() {
        let s = s as usize;
        position[s] = i;
        for &c in &children[s] {
            work[s] += work[c];
            is_child[c] = true;
        }
    }
    let deal = |roots: &[usize]| {
        let mut sorted = roots.to_vec();
        sorted.sort_by(|&a, &b| work[b].total_cmp(&work[a]).then(a.cmp(&b)));
        let mut groups = vec![(0.0f64, Vec::new()); lanes];
        for r in sorted {
            let lightest = (0..lanes)
                .min_by(|&a, &b| groups[a].0.total_cmp(&groups[b].0))
                .expect("two lanes or more");
            groups[lightest].0 += work[r];
            groups[lightest].1.push(r);
        }
        groups
    };
    let mut roots: Vec<usize> = (0..ns).filter(|&s| !is_child[s]).collect();
    let mut above = 0.0;
    // (critical path, groups with their work) of the best split so far
    let mut best = (f64::INFINITY, Vec::new());
    for _ in 0..=MAX_CUTS {
        let groups = deal(&roots);
        let critical = above + groups.iter().map(|g| g.0).fold(0.0, f64::max);
        if critical < best.0 {
            best = (critical, groups);
        }
        let Some((i, &heaviest)) = roots
            .iter()
            .enumerate()
            .max_by(|a, b| work[*a.1].total_cmp(&work[*b.1]).then(b.1.cmp(a.1)))
        else {
            break;
        };
        if children[heaviest].is_empty() {
            break;
        }
        above += flops[heaviest];
        roots.swap_remove(i);
        roots.extend_from_slice(&children[heaviest]);
    }
    let (critical, groups) = best;
    if critical > PARALLEL_MAX_CRITICAL_SHARE * total {
        return Vec::new();
    }
    groups
        .into_iter()
        .map(|(_, mut g)| {
            g.sort_by_key(|&r| position[r]);
            g
        })
        .filter(|g| !g.is_empty())
        .collect()
}

/// The elimination order for subtree `groups` (see [`split_subtrees`]): every group's subtrees in
/// postorder, group after group, then the supernodes of no group in postorder. Returns it, the lane of every
/// supernode (its group, or `groups.len()` for the last lane) and every lane's range of the order.
fn elimination_order(
    postorder: &[u32],
    children: &[Vec<usize>],
    groups: &[Vec<usize>],
) -> (Vec<u32>, Vec<u32>, Vec<Range<usize>>) {
    let ns = postorder.len();
    let last = groups.len() as u32;
    // A subtree is contiguous in a postorder and ends at its root.
    let mut size = vec![1usize; ns];
    let mut position = vec![0usize; ns];
    for (i, &s) in postorder.iter().enumerate() {
        let s = s as usize;
        position[s] = i;
        size[s] += children[s].iter().map(|&c| size[c]).sum::<usize>();
    }
    let mut order = Vec::with_capacity(ns);
    let mut lane_of = vec![last; ns];
    let mut ranges = Vec::with_capacity(groups.len() + 1);
    for (l, roots) in groups.iter().enumerate() {
        let start = order.len();
        for &r in roots {
            for &s in &postorder[position[r] + 1 - size[r]..=position[r]] {
                order.push(s);
                lane_of[s as usize] = l as u32;
            }
        }
        ranges.push(start..order.len());
    }
    let start = order.len();
    order.extend(postorder.iter().filter(|&&s| lane_of[s as usize] == last));
    ranges.push(start..order.len());
    (order, lane_of, ranges)
}

/// Supernodes with more columns than this are eliminated by faer's dense (blocked) LU of the diagonal
/// block and triangular solves; smaller ones by the unblocked loop (less overhead per call).
const BLOCKED_MIN_COLUMNS: usize = 24;

/// Workspace of [`eliminate`] for blocks of up to `k_max` columns.
struct DenseScratch {
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    row: Vec<f64>,
    stack: MemBuffer,
}

impl DenseScratch {
    fn new(k_max: usize) -> Result<Self, SolveError> {
        let req = lu_in_place_scratch::<usize, f64>(k_max, k_max, Par::Seq, Default::default());
        let stack = MemBuffer::try_new(req)
            .map_err(|_| SolveError::Symbolic("out of memory for the dense LU workspace".into()))?;
        Ok(DenseScratch {
            perm: vec![0; k_max],
            perm_inv: vec![0; k_max],
            row: vec![0.0; k_max],
            stack,
        })
    }
}

/// Eliminates the `k` unknowns of a supernode from its front `[F11 F12; F21 F22]` (`m = k + p` unknowns):
/// the panel `[F11; F21]` (`m × k`, column-major) becomes `[L11\U11; L21]` (unit `L11`), `F12` (`k × p`)
/// becomes `U12`, and `f22` (`p × p`) is overwritten by `−L21 U12` (the caller adds `F22`). Rows are permuted
/// only among the first `k`, by partial pivoting inside the block: row `i` of the factored block is row
/// `perm[i]` of the assembled one. Errors with the elimination step whose best pivot inside the block is
/// zero or not finite.
fn eliminate(
    panel: &mut [f64],
    u12: &mut [f64],
    f22: &mut [f64],
    m: usize,
    k: usize,
    perm: &mut [u32],
    scratch: &mut DenseScratch,
) -> Result<(), usize> {
    let p = m - k;
    if k > BLOCKED_MIN_COLUMNS {
        factor_panel_blocked(panel, m, k, scratch)?;
        for (i, &src) in scratch.perm[..k].iter().enumerate() {
            perm[i] = src as u32;
        }
        // The same row permutation for F12, one column at a time.
        for c in 0..p {
            let col = &mut u12[c * k..(c + 1) * k];
            scratch.row[..k].copy_from_slice(col);
            for (dst, &src) in col.iter_mut().zip(&scratch.perm[..k]) {
                *dst = scratch.row[src];
            }
        }
    } else {
        factor_panel_unblocked(panel, u12, m, k, perm)?;
    }
    if p == 0 {
        return Ok(());
    }
    if k * p * p < DENSE_KERNEL_MIN_FLOPS {
        // U12 = L11⁻¹ F12 and f22 = −L21 U12, one column at a time.
        f22.fill(0.0);
        for c in 0..p {
            let col = &mut u12[c * k..(c + 1) * k];
            let out = &mut f22[c * p..(c + 1) * p];
            for j in 0..k {
                let u = col[j];
                if u != 0.0 {
                    let lcol = &panel[j * m..(j + 1) * m];
                    for i in j + 1..k {
                        col[i] -= lcol[i] * u;
                    }
                    for (o, &l) in out.iter_mut().zip(&lcol[k..]) {
                        *o -= l * u;
                    }
                }
            }
        }
        return Ok(());
    }
    let l = MatRef::from_column_major_slice_with_stride(panel, m, k, m);
    let mut u = MatMut::from_column_major_slice_mut(u12, k, p);
    // One thread: within a front faer's parallel kernels cost more than they save (docs/benchmark.md).
    solve_unit_lower_triangular_in_place(l.get(..k, ..), u.as_mut(), Par::Seq);
    matmul(
        MatMut::from_column_major_slice_mut(f22, p, p),
        Accum::Replace,
        l.get(k.., ..),
        u.as_ref(),
        -1.0,
        Par::Seq,
    );
    Ok(())
}

/// Partial pivoting LU of the panel, row swaps applied to `u12` as well (small blocks).
fn factor_panel_unblocked(
    panel: &mut [f64],
    u12: &mut [f64],
    m: usize,
    k: usize,
    perm: &mut [u32],
) -> Result<(), usize> {
    for (i, p) in perm.iter_mut().enumerate() {
        *p = i as u32;
    }
    let p = m - k;
    for j in 0..k {
        let col = &panel[j * m..(j + 1) * m];
        let (mut piv, mut best) = (j, 0.0f64);
        for (i, v) in col.iter().enumerate().take(k).skip(j) {
            if v.abs() > best {
                best = v.abs();
                piv = i;
            }
        }
        if !(best > 0.0 && best.is_finite()) {
            return Err(j);
        }
        if piv != j {
            perm.swap(j, piv);
            for c in 0..k {
                panel.swap(c * m + j, c * m + piv);
            }
            for c in 0..p {
                u12.swap(c * k + j, c * k + piv);
            }
        }
        let inv = 1.0 / panel[j * m + j];
        for v in &mut panel[j * m + j + 1..(j + 1) * m] {
            *v *= inv;
        }
        // Rank-1 update of the rest of the panel (columns j+1..k).
        let (left, right) = panel.split_at_mut((j + 1) * m);
        let lcol = &left[j * m..];
        for c in 0..k - j - 1 {
            let dst = &mut right[c * m..(c + 1) * m];
            let u = dst[j];
            if u != 0.0 {
                for i in j + 1..m {
                    dst[i] -= lcol[i] * u;
                }
            }
        }
    }
    Ok(())
}

/// faer's dense partial pivoting LU of `F11`, then `L21 = F21 U11⁻¹`; the permutation is left in `scratch`.
fn factor_panel_blocked(
    panel: &mut [f64],
    m: usize,
    k: usize,
    scratch: &mut DenseScratch,
) -> Result<(), usize> {
    {
        let a = MatMut::from_column_major_slice_with_stride_mut(&mut *panel, m, k, m);
        let (f11, _) = a.split_at_row_mut(k);
        let stack = MemStack::new(&mut scratch.stack);
        let (perm_k, perm_inv_k) = (&mut scratch.perm[..k], &mut scratch.perm_inv[..k]);
        lu_in_place(f11, perm_k, perm_inv_k, Par::Seq, stack, Default::default());
    }
    for j in 0..k {
        let d = panel[j * m + j];
        if !(d != 0.0 && d.is_finite()) {
            return Err(j);
        }
    }
    // L21 = F21 U11⁻¹, i.e. U11ᵀ L21ᵀ = F21ᵀ.
    let a = MatMut::from_column_major_slice_with_stride_mut(panel, m, k, m);
    let (f11, f21) = a.split_at_row_mut(k);
    solve_lower_triangular_in_place(f11.as_ref().transpose(), f21.transpose_mut(), Par::Seq);
    Ok(())
}

/// A postorder of the forest given by `parent` (children before their parent, every subtree contiguous).
fn postorder(parent: &[Option<usize>]) -> Vec<u32> {
    let n = parent.len();
    let mut first_child = vec![usize::MAX; n];
    let mut next_sibling = vec![usize::MAX; n];
    for s in (0..n).rev() {
        if let Some(p) = parent[s] {
            next_sibling[s] = first_child[p];
            first_child[p] = s;
        }
    }
    let mut order = Vec::with_capacity(n);
    let mut stack = Vec::new();
    for root in (0..n).filter(|&s| parent[s].is_none()) {
        stack.push((root, false));
        while let Some((s, expanded)) = stack.pop() {
            if expanded {
                order.push(s as u32);
                continue;
            }
            stack.push((s, true));
            let mut kids = Vec::new();
            let mut c = first_child[s];
            while c != usize::MAX {
                kids.push(c);
                c = next_sibling[c];
            }
            for &c in kids.iter().rev() {
                stack.push((c, false));
            }
        }
    }
    order
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linsolve::{LuSolver, Method};

    /// A grid of `m × m` nodes with two unknowns each, every node coupled (full 2 × 2 blocks) to itself and
    /// its four neighbours, like a mesh's stiffness: symmetric pattern, unsymmetric values. `diag0` scales
    /// the first unknown's own diagonal entry of every node (0 asks for pivoting inside the node's block).
    fn grid(m: usize, diag0: f64) -> (Pattern, Vec<f64>, Vec<u32>) {
        let node = |i: usize, j: usize| j * m + i;
        let mut e = Vec::new();
        for j in 0..m {
            for i in 0..m {
                let mut nbrs = vec![node(i, j)];
                if i + 1 < m {
                    nbrs.push(node(i + 1, j));
                }
                if j + 1 < m {
                    nbrs.push(node(i, j + 1));
                }
                for &b in &nbrs {
                    for (da, db) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
                        let (r, c) = ((2 * node(i, j) + da) as u32, (2 * b + db) as u32);
                        e.push((r, c));
                        e.push((c, r));
                    }
                }
            }
        }
        let n = 2 * m * m;
        let p = Pattern::from_entries(n, e).unwrap();
        let mut v = vec![0.0; p.nnz()];
        for c in 0..n {
            for k in p.col_ptr[c] as usize..p.col_ptr[c + 1] as usize {
                let r = p.row_idx[k] as usize;
                // Deterministic, unsymmetric: depends on (r, c), not on {r, c}.
                v[k] = -0.3 - 0.6 * (((r * 13 + c * 7) % 11) as f64 / 11.0);
            }
        }
        for c in 0..n {
            let (lo, hi) = (p.col_ptr[c] as usize, p.col_ptr[c + 1] as usize);
            let sum: f64 = v[lo..hi].iter().map(|x| x.abs()).sum();
            let d = p.position(c as u32, c as u32).unwrap() as usize;
            v[d] = if c % 2 == 0 {
                diag0 * (sum + 0.5)
            } else {
                sum + 0.5
            };
        }
        let t = transpose_positions(&p);
        (p, v, t)
    }

    /// Position of entry `(c, r)` for every entry `(r, c)` of a symmetric pattern, in entry order.
    fn transpose_positions(p: &Pattern) -> Vec<u32> {
        (0..p.n)
            .flat_map(|c| {
                (p.col_ptr[c]..p.col_ptr[c + 1])
                    .map(move |k| p.position(c as u32, p.row_idx[k as usize]).unwrap())
            })
            .collect()
    }

    fn relative_residual(p: &Pattern, v: &[f64], x: &[f64], b: &[f64]) -> f64 {
        let mut ax = vec![0.0; p.n];
        p.mul_vec(v, x, &mut ax);
        let r = ax
            .iter()
            .zip(b)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        r / b.iter().map(|b| b.abs()).fold(0.0, f64::max)
    }

    fn rhs(n: usize, ncols: usize) -> Vec<f64> {
        (0..n * ncols)
            .map(|i| ((i * 7) % 13) as f64 - 6.0)
            .collect()
    }

    #[test]
    fn solves_an_unsymmetric_matrix_and_agrees_with_faer_lu() {
        let (p, v, t) = grid(14, 1.0);
        let mut f = FrontalLu::new(&p, &t, None).unwrap();
        f.factorize(&v).unwrap();
        let b = rhs(p.n, 3);
        let mut x = b.clone();
        f.solve_in_place(&mut x, 3);
        let mut reference = b.clone();
        let mut lu = LuSolver::with_method(p.clone(), Method::Lu).unwrap();
        lu.factorize(&v).unwrap();
        lu.solve_in_place(&mut reference, 3).unwrap();
        let scale = reference.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        for c in 0..3 {
            let cols = c * p.n..(c + 1) * p.n;
            let r = relative_residual(&p, &v, &x[cols.clone()], &b[cols]);
            assert!(r < 1e-13, "column {c}: relative residual {r:e}");
        }
        let diff = x
            .iter()
            .zip(&reference)
            .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
        assert!(
            diff < 1e-12 * scale,
            "frontal and faer LU differ by {diff:e}"
        );
        // Refactorising new values on the same analysis gives that matrix's solution.
        let w: Vec<f64> = v.iter().map(|a| 3.0 * a).collect();
        f.factorize(&w).unwrap();
        let mut y = b[..p.n].to_vec();
        f.solve_in_place(&mut y, 1);
        assert!(relative_residual(&p, &w, &y, &b[..p.n]) < 1e-13);
        // L and U of the Cholesky structure: at most twice its entries, and well below a dense factor.
        assert!(
            f.factor_entries() < p.n * p.n / 4,
            "{} entries",
            f.factor_entries()
        );
    }

    #[test]
    fn pivots_inside_a_node_block_with_a_zero_diagonal() {
        // Every node's first unknown has a zero diagonal entry: without row swaps the first elimination step
        // of each node would divide by zero; the node's two unknowns share a supernode, so the swap is
        // inside the block.
        let (p, v, t) = grid(10, 0.0);
        let mut f = FrontalLu::new(&p, &t, None).unwrap();
        f.factorize(&v).unwrap();
        let swapped = (0..f.plan.begin.len()).any(|s| {
            let k = (f.plan.end[s] - f.plan.begin[s]) as usize;
            let at = f.plan.perm_ptr[s] as usize;
            (0..k).any(|i| f.row_perm[at + i] as usize != i)
        });
        assert!(swapped, "no row was swapped");
        let b = rhs(p.n, 1);
        let mut x = b.clone();
        f.solve_in_place(&mut x, 1);
        let r = relative_residual(&p, &v, &x, &b);
        assert!(r < 1e-12, "relative residual {r:e}");
    }

    /// Eliminates the first `k` of the `m × m` column-major front `f` through [`eliminate`] and returns
    /// the front as one matrix again (`[L11\U11 U12; L21 F22 − L21 U12]`) and the row permutation.
    fn eliminate_front(
        f: &[f64],
        m: usize,
        k: usize,
        blocked: bool,
    ) -> Result<(Vec<f64>, Vec<u32>), usize> {
        let p = m - k;
        let mut panel = f[..m * k].to_vec();
        let mut u12: Vec<f64> = (0..p)
            .flat_map(|c| f[(k + c) * m..(k + c) * m + k].to_vec())
            .collect();
        let mut f22 = vec![f64::NAN; p * p];
        let mut perm = vec![0u32; k];
        let mut dense = DenseScratch::new(k).unwrap();
        if blocked {
            factor_panel_blocked(&mut panel, m, k, &mut dense)?;
            for (i, &src) in dense.perm[..k].iter().enumerate() {
                perm[i] = src as u32;
            }
            for c in 0..p {
                let col: Vec<f64> = u12[c * k..(c + 1) * k].to_vec();
                for i in 0..k {
                    u12[c * k + i] = col[perm[i] as usize];
                }
            }
            let l = MatRef::from_column_major_slice_with_stride(&panel, m, k, m);
            let mut u = MatMut::from_column_major_slice_mut(&mut u12, k, p);
            solve_unit_lower_triangular_in_place(l.get(..k, ..), u.as_mut(), Par::Seq);
            matmul(
                MatMut::from_column_major_slice_mut(&mut f22, p, p),
                Accum::Replace,
                l.get(k.., ..),
                u.as_ref(),
                -1.0,
                Par::Seq,
            );
        } else {
            eliminate(&mut panel, &mut u12, &mut f22, m, k, &mut perm, &mut dense)?;
        }
        let mut out = f.to_vec();
        out[..m * k].copy_from_slice(&panel);
        for c in 0..p {
            out[(k + c) * m..(k + c) * m + k].copy_from_slice(&u12[c * k..(c + 1) * k]);
            for i in 0..p {
                out[(k + c) * m + k + i] += f22[c * p + i];
            }
        }
        Ok((out, perm))
    }

    #[test]
    fn eliminates_a_front_and_refuses_a_zero_block() {
        // Three unknowns, one eliminated: the block's only candidate is 0, the column's 1 lies in a row of a
        // later supernode.
        let f = [0.0, 1.0, 0.5, 1.0, 2.0, 0.0, 1.0, 0.0, 2.0];
        assert_eq!(eliminate_front(&f, 3, 1, false), Err(0));
        // A sound pivot: L21 = column / pivot, Schur complement F22 − L21 U12.
        let f = [4.0, 1.0, 2.0, 1.0, 2.0, 0.0, 1.0, 0.0, 2.0];
        let (out, _) = eliminate_front(&f, 3, 1, false).unwrap();
        let expected = [4.0, 0.25, 0.5, 1.0, 1.75, -0.5, 1.0, -0.25, 1.5];
        for (a, b) in out.iter().zip(expected) {
            assert!((a - b).abs() < 1e-15, "{out:?}");
        }
    }

    #[test]
    fn blocked_and_unblocked_elimination_agree() {
        // A front of 70 unknowns, 40 eliminated (above BLOCKED_MIN_COLUMNS), with pivoting needed; the
        // blocked kernel is what `eliminate` takes for this size.
        let (m, k) = (70, 40);
        assert!(k > BLOCKED_MIN_COLUMNS);
        let front: Vec<f64> = (0..m * m)
            .map(|i| {
                let (r, c) = (i % m, i / m);
                let v = (((r * 37 + c * 11) % 19) as f64 - 9.0) / 9.0;
                if r == c && r % 3 != 0 {
                    v + 6.0
                } else {
                    v
                }
            })
            .collect();
        let (a, pa) = eliminate_front(&front, m, k, true).unwrap();
        let (b, pb) = eliminate_front(&front, m, k, false).unwrap();
        assert_eq!(pa, pb);
        assert!(pa.iter().enumerate().any(|(i, &p)| p as usize != i));
        let diff = a
            .iter()
            .zip(&b)
            .fold(0.0f64, |d, (x, y)| d.max((x - y).abs()));
        assert!(
            diff < 1e-12,
            "blocked and unblocked fronts differ by {diff:e}"
        );
    }

    /// A scalar `m × m` grid Laplacian (unsymmetric off-diagonal entries) whose four corner unknowns have
    /// the diagonal entry `corner`; and a multifrontal LU of it on the fundamental (unrelaxed) supernodes,
    /// where a corner is a supernode of its own, eliminated early, with its good pivots in later rows.
    fn grid_with_weak_corners(m: usize, corner: f64) -> (Pattern, Vec<f64>, FrontalLu) {
        let n = m * m;
        let id = |i: usize, j: usize| (j * m + i) as u32;
        let corners = [id(0, 0), id(m - 1, 0), id(0, m - 1), id(m - 1, m - 1)];
        let mut e = Vec::new();
        for j in 0..m {
            for i in 0..m {
                if i + 1 < m {
                    e.extend([(id(i, j), id(i + 1, j)), (id(i + 1, j), id(i, j))]);
                }
                if j + 1 < m {
                    e.extend([(id(i, j), id(i, j + 1)), (id(i, j + 1), id(i, j))]);
                }
            }
        }
        let p = Pattern::from_entries(n, e).unwrap();
        let mut v = vec![0.0; p.nnz()];
        for c in 0..n {
            for k in p.col_ptr[c] as usize..p.col_ptr[c + 1] as usize {
                let r = p.row_idx[k] as usize;
                v[k] = match (r == c, corners.contains(&(c as u32))) {
                    (true, true) => corner,
                    (true, false) => 4.5,
                    _ => -1.0 - 0.1 * ((r * 3 + c) % 4) as f64,
                };
            }
        }
        let t = transpose_positions(&p);
        let unrelaxed = SymbolicSupernodalParams { relax: None };
        let f =
            FrontalLu::with_options(&p, &t, None, options(unrelaxed, 1, f64::INFINITY)).unwrap();
        (p, v, f)
    }

    #[test]
    fn a_refused_matrix_is_factorised_by_faer_lu() {
        let (p, v, mut f) = grid_with_weak_corners(12, 0.0);
        assert!(matches!(
            f.factorize(&v),
            Err(FrontalError::ZeroPivot { .. })
        ));
        let mut s = LuSolver::new(p.clone()).unwrap();
        s.set_frontal(f);
        s.factorize(&v).unwrap();
        assert_eq!(s.factorisation().map(|f| f.name()), Some("lu"));
        assert_eq!(s.frontal_refusals(), 1);
        let b = rhs(p.n, 1);
        let mut x = b.clone();
        s.solve_in_place(&mut x, 1).unwrap();
        assert!(relative_residual(&p, &v, &x, &b) < 1e-13);
    }

    #[test]
    fn an_inaccurate_solution_is_refined_or_handed_to_faer_lu() {
        // Tiny corner pivots against off-diagonal entries of 1: the multifrontal LU factorises, with
        // multipliers of 1e7 and 1e16; refinement recovers the first (measured: 2 steps), not the second
        // (its backward error stays above the limit), which faer's LU then solves.
        for (corner, refined_only) in [(1e-7, true), (1e-16, false)] {
            let (p, v, f) = grid_with_weak_corners(12, corner);
            let mut s = LuSolver::new(p.clone()).unwrap();
            s.set_frontal(f);
            s.factorize(&v).unwrap();
            assert_eq!(s.factorisation().map(|f| f.name()), Some("frontal_lu"));
            let b = rhs(p.n, 2);
            let mut x = b.clone();
            s.solve_in_place(&mut x, 2).unwrap();
            let worst = (0..2)
                .map(|c| {
                    let cols = c * p.n..(c + 1) * p.n;
                    relative_residual(&p, &v, &x[cols.clone()], &b[cols])
                })
                .fold(0.0, f64::max);
            eprintln!(
                "corner {corner:e}: refinements {}, refusals {}, residual {worst:e}",
                s.refinements(),
                s.frontal_refusals()
            );
            assert!(s.refinements() > 0, "no refinement");
            assert_eq!(s.frontal_refusals(), usize::from(!refined_only));
            assert!(worst < 1e-11, "residual {worst:e}");
        }
    }

    #[test]
    fn a_structure_faer_keeps_simplicial_gets_one_supernode_per_column() {
        // Elimination without flops (a diagonal matrix): faer returns its simplicial structure even when
        // asked for supernodes (the single-interface verification models met this).
        let n = 5;
        let p = Pattern::from_entries(n, (0..n as u32).map(|i| (i, i)).collect()).unwrap();
        let v: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
        let t: Vec<u32> = (0..n as u32).collect();
        let mut f = FrontalLu::new(&p, &t, None).unwrap();
        assert_eq!(f.plan.begin.len(), n);
        f.factorize(&v).unwrap();
        let mut x = vec![1.0; n];
        f.solve_in_place(&mut x, 1);
        for (i, x) in x.iter().enumerate() {
            assert!((x * (1.0 + i as f64) - 1.0).abs() < 1e-15);
        }
    }

    /// The analysis options of the tests: supernodes, lanes, least work for lanes; contribution blocks kept.
    fn options(
        supernodal_params: SymbolicSupernodalParams<'_>,
        max_lanes: usize,
        min_parallel_flops: f64,
    ) -> Options<'_> {
        Options {
            supernodal_params,
            max_lanes,
            min_parallel_flops,
            keep_blocks_max_share: f64::INFINITY,
        }
    }

    /// `v` with the entries of columns `cols` scaled by 1.5 (a local change of the tangent, as a softening
    /// interface makes).
    fn changed_in(p: &Pattern, v: &[f64], cols: Range<usize>) -> Vec<f64> {
        let mut w = v.to_vec();
        for col in cols {
            for q in p.col_ptr[col] as usize..p.col_ptr[col + 1] as usize {
                w[q] *= 1.5;
            }
        }
        w
    }

    #[test]
    fn a_partial_refactorisation_gives_the_full_factorisation_to_the_bit() {
        // One lane and three; each factorises A, then B (A changed at a corner: only the supernodes on the
        // corner's path to the root are eliminated again), and is compared with a fresh factorisation of B,
        // and with one whose blocks share a stack (nothing kept, everything eliminated).
        let (p, v, t) = grid(40, 1.0);
        let w = changed_in(&p, &v, 0..2); // node (0, 0)
        for lanes in [1, 2] {
            let opts = options(Default::default(), lanes, 0.0);
            let mut partial = FrontalLu::with_options(&p, &t, None, opts).unwrap();
            partial.factorize(&v).unwrap();
            assert_eq!(
                partial.kept_share(),
                Some(0.0),
                "the first elimination keeps nothing"
            );
            partial.factorize(&w).unwrap();
            let kept = partial.kept_share().unwrap();
            assert!(kept > 0.1 && kept < 0.5, "kept share {kept} over the two");
            let mut fresh = FrontalLu::with_options(&p, &t, None, opts).unwrap();
            fresh.factorize(&w).unwrap();
            let stack_opts = Options {
                keep_blocks_max_share: 0.0,
                ..opts
            };
            let mut stacked = FrontalLu::with_options(&p, &t, None, stack_opts).unwrap();
            assert_eq!(stacked.kept_share(), None);
            stacked.factorize(&w).unwrap();
            assert!(partial.values == fresh.values && partial.row_perm == fresh.row_perm);
            assert!(partial.values == stacked.values && partial.row_perm == stacked.row_perm);
            let b = rhs(p.n, 2);
            let (mut x, mut y) = (b.clone(), b.clone());
            partial.solve_in_place(&mut x, 2);
            stacked.solve_in_place(&mut y, 2);
            assert!(x == y, "{lanes} lanes");
            assert!(relative_residual(&p, &w, &x[..p.n], &b[..p.n]) < 1e-12);
            // the same values again: nothing to eliminate
            partial.factorize(&w).unwrap();
            assert!(partial.kept_share().unwrap() > kept);
            assert!(partial.values == fresh.values);
        }
    }

    #[test]
    fn a_refused_factorisation_leaves_the_next_one_complete() {
        // A refused matrix stops the elimination part-way, at a corner, leaving that front with its values:
        // the next factorisation (changed at the centre only, not at that corner) must not keep it.
        let (p, good, mut f) = grid_with_weak_corners(12, 4.5);
        let (_, refused, mut fresh) = grid_with_weak_corners(12, 0.0);
        f.factorize(&good).unwrap();
        assert!(f.factorize(&refused).is_err());
        let centre = 6 * 12 + 6;
        let w = changed_in(&p, &good, centre..centre + 1);
        f.factorize(&w).unwrap();
        fresh.factorize(&w).unwrap();
        assert!(f.values == fresh.values && f.row_perm == fresh.row_perm);
    }

    /// The multifrontal LU of `grid(m, 1.0)` with at most `lanes` lanes, split at any amount of work.
    fn grid_in_lanes(m: usize, lanes: usize) -> (Pattern, Vec<f64>, FrontalLu) {
        let (p, v, t) = grid(m, 1.0);
        let f =
            FrontalLu::with_options(&p, &t, None, options(Default::default(), lanes, 0.0)).unwrap();
        (p, v, f)
    }

    #[test]
    fn lanes_give_the_factor_of_one_lane_to_the_bit() {
        // The lanes change which thread eliminates a front and where the contribution blocks wait, not the
        // arithmetic: every front adds its children's blocks in the same order. So the factor, and the
        // solution, are those of one lane exactly, in a pool of two threads or of one.
        let (p, v, mut one) = grid_in_lanes(120, 1);
        assert_eq!(one.lanes(), 1);
        one.factorize(&v).unwrap();
        let b = rhs(p.n, 2);
        let mut x_one = b.clone();
        one.solve_in_place(&mut x_one, 2);
        assert!(relative_residual(&p, &v, &x_one[..p.n], &b[..p.n]) < 1e-12);
        for (lanes, threads) in [(2, 2), (3, 2), (2, 1)] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let (_, _, mut f) = grid_in_lanes(120, lanes);
            assert_eq!(f.lanes(), lanes + 1, "{lanes} lanes asked");
            pool.install(|| f.factorize(&v)).unwrap();
            // Laid out in another order: compare supernode by supernode.
            for s in 0..one.plan.begin.len() {
                let len = f.plan.rows(s).len();
                let k = (f.plan.end[s] - f.plan.begin[s]) as usize;
                let size = (k + len) * k + k * len;
                let (a, b) = (one.plan.factor_ptr[s], f.plan.factor_ptr[s]);
                assert!(
                    one.values[a..a + size] == f.values[b..b + size],
                    "supernode {s} differs with {lanes} lanes"
                );
                let (a, b) = (one.plan.perm_ptr[s] as usize, f.plan.perm_ptr[s] as usize);
                assert_eq!(one.row_perm[a..a + k], f.row_perm[b..b + k]);
            }
            let mut x = b.clone();
            f.solve_in_place(&mut x, 2);
            assert!(x == x_one, "solution differs with {lanes} lanes");
        }
    }

    #[test]
    fn every_lane_eliminates_whole_subtrees_before_the_supernodes_above_them() {
        let (_, _, f) = grid_in_lanes(40, 2);
        let plan = &f.plan;
        let ns = plan.begin.len();
        let mut seen = vec![false; ns];
        let last = (f.lanes() - 1) as u32;
        for (l, lane) in f.lanes.iter().enumerate() {
            assert!(!lane.nodes.is_empty(), "lane {l} is empty");
            for &s in &plan.order[lane.nodes.clone()] {
                let s = s as usize;
                assert_eq!(plan.lane_of[s] as usize, l);
                let kids = &plan.children
                    [plan.children_ptr[s] as usize..plan.children_ptr[s + 1] as usize];
                for &c in kids {
                    assert!(seen[c as usize], "child {c} after its parent {s}");
                    // Below the last lane, a child is in its parent's lane.
                    if plan.lane_of[s] != last {
                        assert_eq!(plan.lane_of[c as usize], plan.lane_of[s]);
                    }
                }
                seen[s] = true;
            }
        }
        assert!(seen.iter().all(|&v| v), "a supernode in no lane");
        // The lanes' parts of the factor tile it.
        let mut at = 0;
        for lane in &f.lanes {
            assert_eq!(lane.values.start, at);
            at = lane.values.end;
        }
        assert_eq!(at, f.values.len());
    }

    #[test]
    fn subtrees_are_dealt_to_balance_the_critical_path() {
        // Root 6 (work 1) over 4 (work 2) and 5 (work 1); 4 over 0, 1 (work 3 each); 5 over 2, 3 (work 2
        // each); 14 in all. Cutting 6 off leaves the subtrees 4 (8) and 5 (5): critical path 1 + 8 = 9.
        // Cutting 4 too deals 5 | 0 + 1: 3 + 6 = 9, and cutting 5 then 0 + 2 | 1 + 3: 4 + 5 = 9; no
        // shorter, so the first cut is kept.
        let children = vec![
            vec![],
            vec![],
            vec![],
            vec![],
            vec![0, 1],
            vec![2, 3],
            vec![4, 5],
        ];
        let flops = [3.0, 3.0, 2.0, 2.0, 2.0, 1.0, 1.0];
        let tree = postorder(&[Some(4), Some(4), Some(5), Some(5), Some(6), Some(6), None]);
        let groups = split_subtrees(&tree, &children, &flops, 2, 0.0);
        assert_eq!(groups, vec![vec![4], vec![5]]);
        let (order, lane_of, ranges) = elimination_order(&tree, &children, &groups);
        assert_eq!(order, vec![0, 1, 4, 2, 3, 5, 6]);
        assert_eq!(lane_of, vec![0, 0, 1, 1, 0, 1, 2]);
        assert_eq!(ranges, vec![0..3, 3..6, 6..7]);
        // A chain cannot be split; nor is work below the threshold.
        let chain = vec![vec![], vec![0], vec![1]];
        let po = postorder(&[Some(1), Some(2), None]);
        assert!(split_subtrees(&po, &chain, &[1.0, 1.0, 1.0], 2, 0.0).is_empty());
        assert!(split_subtrees(&tree, &children, &flops, 2, 100.0).is_empty());
        assert!(split_subtrees(&tree, &children, &flops, 1, 0.0).is_empty());
    }

    #[test]
    fn a_zero_pivot_in_a_lane_is_refused_as_in_one_lane() {
        // The weak corners are supernodes of their own, in the lanes' subtrees: with lanes as without, the
        // factorisation is refused at a corner (which one comes first depends on the order).
        let m = 24;
        let (p, v, mut serial) = grid_with_weak_corners(m, 0.0);
        let t = transpose_positions(&p);
        let unrelaxed = SymbolicSupernodalParams { relax: None };
        let mut split = FrontalLu::with_options(&p, &t, None, options(unrelaxed, 2, 0.0)).unwrap();
        assert_eq!(split.lanes(), 3);
        let corners = [0, m - 1, m * (m - 1), m * m - 1];
        for f in [&mut serial, &mut split] {
            match f.factorize(&v) {
                Err(FrontalError::ZeroPivot { column }) => {
                    let old = f.plan.perm_fwd[column] as usize;
                    assert!(corners.contains(&old), "refused at unknown {old}");
                }
                other => panic!("{other:?}"),
            }
        }
    }

    #[test]
    fn postorder_lists_children_before_parents_and_subtrees_contiguously() {
        // 0 → 2, 1 → 2, 2 → 4, 3 → 4, 5 alone.
        let parent = [Some(2), Some(2), Some(4), Some(4), None, None];
        let order = postorder(&parent);
        assert_eq!(order, vec![0, 1, 2, 3, 4, 5]);
        let parent = [Some(3), None, Some(3), Some(1)];
        assert_eq!(postorder(&parent), vec![0, 2, 3, 1]);
    }
}
