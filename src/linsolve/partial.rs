//! Partial refactorisation: which supernodes of the multifrontal LU must be eliminated again.
//!
//! A front depends only on its own original entries and on its children's contribution blocks. When a
//! matrix differs from the last one factorised in a few entries only (a cohesive tangent whose inelastic
//! points lie in a process zone, the bulk and the elastic interfaces unchanged to the bit), every supernode
//! none of whose own entries changed and none of whose descendants is re-eliminated would come out the
//! same to the bit: its factor and its contribution block are kept from the last factorisation. Only the
//! *dirty* supernodes, those with a changed entry and their ancestors, are eliminated again. The factor is
//! then the same to the bit as a full factorisation's; only the work differs.

/// The values of the last successful factorisation and the dirty marks of the next one.
#[derive(Debug)]
pub(super) struct Refactor {
    /// The supernode every value is assembled into.
    owner: Vec<u32>,
    /// Values of the last successful factorisation (empty: none, everything is dirty).
    last: Vec<f64>,
    /// Per supernode: eliminate it again.
    dirty: Vec<bool>,
    /// Flops of the supernodes kept and of all supernodes, summed over the factorisations.
    kept_flops: f64,
    all_flops: f64,
}

impl Refactor {
    /// For a matrix whose value `v` is assembled into supernode `owner[v]` (nothing factorised yet).
    pub(super) fn new(owner: Vec<u32>) -> Self {
        Refactor {
            owner,
            last: Vec::new(),
            dirty: Vec::new(),
            kept_flops: 0.0,
            all_flops: 0.0,
        }
    }

    /// Marks the supernodes to eliminate for `vals`: the owners of the values whose bits differ from the
    /// last factorisation's, and every ancestor of those, found through `postorder` (children before
    /// parents) and `children(s)`. `flops(s)` is the work of eliminating `s`.
    pub(super) fn mark<'p>(
        &mut self,
        vals: &[f64],
        postorder: &[u32],
        children: impl Fn(usize) -> &'p [u32],
        flops: impl Fn(usize) -> f64,
    ) -> &[bool] {
        let ns = postorder.len();
        self.dirty.clear();
        let first = self.last.len() != vals.len();
        self.dirty.resize(ns, first);
        if !first {
            for ((v, l), &s) in vals.iter().zip(&self.last).zip(&self.owner) {
                if v.to_bits() != l.to_bits() {
                    self.dirty[s as usize] = true;
                }
            }
        }
        for &s in postorder {
            let s = s as usize;
            let dirty = self.dirty[s] || children(s).iter().any(|&c| self.dirty[c as usize]);
            self.dirty[s] = dirty;
            let f = flops(s);
            self.all_flops += f;
            if !dirty {
                self.kept_flops += f;
            }
        }
        &self.dirty
    }

    /// The factorisation of `vals` succeeded: the next one compares against them.
    pub(super) fn commit(&mut self, vals: &[f64]) {
        self.last.clear();
        self.last.extend_from_slice(vals);
    }

    /// The factorisation failed part-way (some fronts hold the new values' factor, some the old): the next
    /// one eliminates everything.
    pub(super) fn invalidate(&mut self) {
        self.last.clear();
    }

    /// Share of the elimination work kept from earlier factorisations, over all factorisations so far.
    pub(super) fn kept_share(&self) -> f64 {
        if self.all_flops > 0.0 {
            self.kept_flops / self.all_flops
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tree 0 → 2, 1 → 2, 2 → 3 (children before parents) with value `s` in supernode `s`.
    fn mark(r: &mut Refactor, vals: &[f64]) -> Vec<bool> {
        let children: Vec<Vec<u32>> = vec![vec![], vec![], vec![0, 1], vec![2]];
        r.mark(vals, &[0, 1, 2, 3], |s| children[s].as_slice(), |_| 1.0)
            .to_vec()
    }

    #[test]
    fn a_changed_entry_marks_its_supernode_and_the_ancestors_only() {
        let mut r = Refactor::new(vec![0, 1, 2, 3]);
        let a = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(mark(&mut r, &a), [true; 4], "nothing factorised yet");
        r.commit(&a);
        assert_eq!(mark(&mut r, &a), [false; 4]);
        let b = [1.0, 2.5, 3.0, 4.0];
        assert_eq!(mark(&mut r, &b), [false, true, true, true]);
        // the sign of a zero is a change of bits
        r.commit(&[0.0, 2.0, 3.0, 4.0]);
        assert_eq!(
            mark(&mut r, &[-0.0, 2.0, 3.0, 4.0]),
            [true, false, true, true]
        );
        // kept: 0 + 4 + 1 + 1 of 16
        assert!(
            (r.kept_share() - 6.0 / 16.0).abs() < 1e-15,
            "{}",
            r.kept_share()
        );
        r.invalidate();
        assert_eq!(mark(&mut r, &a), [true; 4], "after a failure");
    }
}
