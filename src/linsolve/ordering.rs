//! The fill-reducing ordering of the tangent's symmetric structure: METIS's nested dissection
//! (`METIS_NodeND`) of the graph of the pattern, through the raw bindings of `metis-sys`.
//!
//! On the meshes czfem solves (planar, a few dozen neighbours per unknown) nested dissection gives fewer
//! factor entries and flops than AMD and a balanced elimination tree, whose subtrees the multifrontal LU
//! factorises side by side (docs/benchmark.md has the measured comparison). METIS is deterministic: the
//! same pattern gives the same ordering on every machine.

use super::{Pattern, SolveError};

/// Systems with at least this many equations are ordered by nested dissection, smaller ones by AMD: on the
/// all-edge disc nested dissection halves the factorisation flops at 118 k equations and gains 10–15 % in
/// time, while at 29 k equations it has 28 % fewer flops but no faster factorisation (its top separators,
/// which one thread factorises, carry a larger share of the work; docs/benchmark.md).
pub const NESTED_DISSECTION_MIN_EQUATIONS: usize = 50_000;

/// Which fill-reducing ordering the symbolic analyses use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ordering {
    /// faer's approximate minimum degree.
    Amd,
    /// METIS's nested dissection.
    NestedDissection,
}

impl Ordering {
    /// The ordering for a system of `n` equations ([`NESTED_DISSECTION_MIN_EQUATIONS`]).
    pub fn for_size(n: usize) -> Self {
        if n >= NESTED_DISSECTION_MIN_EQUATIONS {
            Ordering::NestedDissection
        } else {
            Ordering::Amd
        }
    }
}

/// A permutation of the equations: `forward[new] = old`, `inverse[old] = new`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Order {
    pub forward: Vec<u32>,
    pub inverse: Vec<u32>,
}

impl Order {
    /// `ordering` of `pattern`: `None` for AMD (faer computes it inside its analysis).
    pub fn of(pattern: &Pattern, ordering: Ordering) -> Result<Option<Order>, SolveError> {
        match ordering {
            Ordering::Amd => Ok(None),
            Ordering::NestedDissection => nested_dissection(pattern).map(Some),
        }
    }
}

/// faer's ordering argument for `order` (AMD where there is none).
pub fn faer_ordering(
    order: Option<&Order>,
) -> faer::sparse::linalg::cholesky::SymmetricOrdering<'_, u32> {
    use faer::sparse::linalg::cholesky::SymmetricOrdering;
    match order {
        Some(o) => SymmetricOrdering::Custom(faer::perm::PermRef::new_checked(
            &o.forward,
            &o.inverse,
            o.forward.len(),
        )),
        None => SymmetricOrdering::Amd,
    }
}

/// The nested-dissection ordering of `pattern`.
pub fn nested_dissection(pattern: &Pattern) -> Result<Order, SolveError> {
    let n = pattern.n;
    let too_large = || SolveError::Symbolic(format!("{n} equations exceed METIS's index range"));
    // the adjacency of the symmetrised pattern, without the diagonal
    let mut pairs: Vec<(u32, u32)> = Vec::with_capacity(2 * pattern.row_idx.len());
    for c in 0..n {
        for &r in &pattern.row_idx[pattern.col_ptr[c] as usize..pattern.col_ptr[c + 1] as usize] {
            if r as usize != c {
                pairs.push((r, c as u32));
                pairs.push((c as u32, r));
            }
        }
    }
    pairs.sort_unstable();
    pairs.dedup();
    if pairs.is_empty() {
        // no couplings: every ordering is as good
        let identity: Vec<u32> = (0..n as u32).collect();
        return Ok(Order {
            forward: identity.clone(),
            inverse: identity,
        });
    }
    let mut xadj: Vec<metis_sys::idx_t> = vec![0; n + 1];
    for &(r, _) in &pairs {
        xadj[r as usize + 1] += 1;
    }
    for v in 0..n {
        xadj[v + 1] += xadj[v];
    }
    let mut adjncy: Vec<metis_sys::idx_t> = pairs
        .iter()
        .map(|&(_, c)| metis_sys::idx_t::try_from(c).map_err(|_| too_large()))
        .collect::<Result<_, _>>()?;
    let mut nvtxs = metis_sys::idx_t::try_from(n).map_err(|_| too_large())?;
    let mut options = [0 as metis_sys::idx_t; metis_sys::METIS_NOPTIONS as usize];
    let mut perm: Vec<metis_sys::idx_t> = vec![0; n];
    let mut iperm: Vec<metis_sys::idx_t> = vec![0; n];
    // SAFETY: every pointer is to a live buffer of the length METIS reads or writes (`xadj`: n + 1,
    // `adjncy`: xadj[n], `options`: METIS_NOPTIONS, `perm` and `iperm`: n), `vwgt` may be null, and METIS
    // keeps none of them after the call; the graph is symmetric with in-range indices and no self-loops.
    let status = unsafe {
        metis_sys::METIS_SetDefaultOptions(options.as_mut_ptr());
        metis_sys::METIS_NodeND(
            &mut nvtxs,
            xadj.as_mut_ptr(),
            adjncy.as_mut_ptr(),
            std::ptr::null_mut(),
            options.as_mut_ptr(),
            perm.as_mut_ptr(),
            iperm.as_mut_ptr(),
        )
    };
    if status != metis_sys::rstatus_et_METIS_OK {
        return Err(SolveError::Symbolic(format!(
            "METIS_NodeND failed (status {status})"
        )));
    }
    let forward: Vec<u32> = perm.iter().map(|&p| p as u32).collect();
    let inverse: Vec<u32> = iperm.iter().map(|&p| p as u32).collect();
    // METIS's arrays must be a permutation and its inverse
    let valid = forward.iter().all(|&p| (p as usize) < n)
        && forward
            .iter()
            .enumerate()
            .all(|(new, &old)| inverse[old as usize] as usize == new);
    if !valid {
        return Err(SolveError::Symbolic(
            "METIS_NodeND returned no permutation".into(),
        ));
    }
    Ok(Order { forward, inverse })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linsolve::tests::symmetric;

    #[test]
    fn nested_dissection_is_a_permutation_and_the_same_every_time() {
        let (p, _) = symmetric(30, 0.0);
        let order = nested_dissection(&p).unwrap();
        let mut sorted = order.forward.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..900).collect::<Vec<u32>>());
        for (new, &old) in order.forward.iter().enumerate() {
            assert_eq!(order.inverse[old as usize] as usize, new);
        }
        assert_eq!(nested_dissection(&p).unwrap(), order);
    }

    #[test]
    fn a_pattern_without_couplings_keeps_its_order() {
        let p = Pattern::from_entries(4, Vec::new()).unwrap();
        assert_eq!(nested_dissection(&p).unwrap().forward, vec![0, 1, 2, 3]);
    }
}
