//! The norms of the backward-error check of [`super::LuSolver::solve_in_place`], in one parallel pass
//! over the rows of a matrix with a symmetric pattern.
//!
//! Row `i` of `A` is read through column `i` of the pattern and the position of every entry's transpose:
//! its entries come in increasing column order, the order in which a column-by-column product
//! ([`super::Pattern::mul_vec`]) adds them to `y_i`, so every row's sum is the same to the bit as there,
//! and every maximum is exact. The rows are independent, so the result does not depend on the thread count.

use super::Pattern;
use rayon::prelude::*;

/// Rows per parallel task.
const ROWS_PER_TASK: usize = 2048;

/// Largest absolute value of a slice (`max` ignores a NaN, as the check always has).
#[cfg(test)]
fn max_abs(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(0.0f64, |a, v| a.max(v.abs()))
}

/// `‖A‖∞`, the largest absolute row sum of the values `vals` of `pattern` (`transpose[k]`: the position of
/// the transpose of entry `k`); the same to the bit as [`Pattern::row_sum_max`].
pub(super) fn row_sum_max(pattern: &Pattern, transpose: &[u32], vals: &[f64]) -> f64 {
    (0..pattern.n)
        .into_par_iter()
        .with_min_len(ROWS_PER_TASK)
        .map(|i| {
            let mut s = 0.0f64;
            for &t in &transpose[pattern.col_ptr[i] as usize..pattern.col_ptr[i + 1] as usize] {
                s += vals[t as usize].abs();
            }
            s
        })
        .reduce(|| 0.0, f64::max)
}

/// For every column `c` of the column-major blocks `b` and `x` (`ncols` columns of `pattern.n`):
/// `[‖b_c − A x_c‖∞, ‖x_c‖∞, ‖b_c‖∞]`, reading `A` once for all columns.
pub(super) fn residual_norms(
    pattern: &Pattern,
    transpose: &[u32],
    vals: &[f64],
    b: &[f64],
    x: &[f64],
    ncols: usize,
) -> Vec<[f64; 3]> {
    let n = pattern.n;
    let zero = || vec![[0.0f64; 3]; ncols];
    (0..n.div_ceil(ROWS_PER_TASK))
        .into_par_iter()
        .map(|task| {
            let mut out = zero();
            let rows = task * ROWS_PER_TASK..((task + 1) * ROWS_PER_TASK).min(n);
            for i in rows {
                let (lo, hi) = (pattern.col_ptr[i] as usize, pattern.col_ptr[i + 1] as usize);
                for (c, o) in out.iter_mut().enumerate() {
                    let xc = &x[c * n..(c + 1) * n];
                    let mut y = 0.0f64;
                    for k in lo..hi {
                        y += vals[transpose[k] as usize] * xc[pattern.row_idx[k] as usize];
                    }
                    let bi = b[c * n + i];
                    o[0] = o[0].max((bi - y).abs());
                    o[1] = o[1].max(xc[i].abs());
                    o[2] = o[2].max(bi.abs());
                }
            }
            out
        })
        .reduce(zero, |mut a, b| {
            for (a, b) in a.iter_mut().zip(&b) {
                for m in 0..3 {
                    a[m] = a[m].max(b[m]);
                }
            }
            a
        })
}

/// The column-by-column reference of [`residual_norms`] (tests).
#[cfg(test)]
fn residual_norms_by_columns(
    pattern: &Pattern,
    vals: &[f64],
    b: &[f64],
    x: &[f64],
    ncols: usize,
) -> Vec<[f64; 3]> {
    let n = pattern.n;
    (0..ncols)
        .map(|c| {
            let (bc, xc) = (&b[c * n..(c + 1) * n], &x[c * n..(c + 1) * n]);
            let mut r = vec![0.0; n];
            pattern.mul_vec(vals, xc, &mut r);
            r.iter_mut().zip(bc).for_each(|(r, b)| *r = b - *r);
            [
                max_abs(r.iter().copied()),
                max_abs(xc.iter().copied()),
                max_abs(bc.iter().copied()),
            ]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An unsymmetric matrix on a symmetric pattern (a 2-D grid with its diagonals), its transpose map,
    /// and values of mixed magnitude.
    fn grid(m: usize) -> (Pattern, Vec<u32>, Vec<f64>) {
        let n = m * m;
        let mut entries = Vec::new();
        for i in 0..m {
            for j in 0..m {
                for (di, dj) in [(0i64, 0i64), (0, 1), (1, 0), (1, 1), (1, -1)] {
                    let (a, bb) = (i as i64 + di, j as i64 + dj);
                    if a < m as i64 && bb >= 0 && bb < m as i64 {
                        let (p, q) = ((i * m + j) as u32, (a as usize * m + bb as usize) as u32);
                        entries.push((p, q));
                        entries.push((q, p));
                    }
                }
            }
        }
        let pattern = Pattern::from_entries(n, entries).unwrap();
        let mut transpose = Vec::new();
        for c in 0..n {
            for k in pattern.col_ptr[c] as usize..pattern.col_ptr[c + 1] as usize {
                transpose.push(pattern.position(c as u32, pattern.row_idx[k]).unwrap());
            }
        }
        let vals: Vec<f64> = (0..pattern.nnz())
            .map(|k| ((k as f64 * 0.618_033_988_75).fract() - 0.3) * 10f64.powi((k % 7) as i32 - 3))
            .collect();
        (pattern, transpose, vals)
    }

    #[test]
    fn the_row_pass_gives_the_column_products_norms_to_the_bit_on_any_thread_count() {
        // 75² rows: several tasks, the last one partial
        let (pattern, transpose, vals) = grid(75);
        let n = pattern.n;
        let x: Vec<f64> = (0..2 * n)
            .map(|i| ((i * 37 % 101) as f64 - 50.0) * 1e-3)
            .collect();
        let b: Vec<f64> = (0..2 * n)
            .map(|i| ((i * 13 % 29) as f64 - 14.0) * 1e2)
            .collect();
        let reference = residual_norms_by_columns(&pattern, &vals, &b, &x, 2);
        let norm = pattern.row_sum_max(&vals);
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let (got, got_norm) = pool.install(|| {
                (
                    residual_norms(&pattern, &transpose, &vals, &b, &x, 2),
                    row_sum_max(&pattern, &transpose, &vals),
                )
            });
            assert_eq!(got_norm.to_bits(), norm.to_bits(), "{threads} threads");
            for (g, r) in got.iter().zip(&reference) {
                for m in 0..3 {
                    assert_eq!(
                        g[m].to_bits(),
                        r[m].to_bits(),
                        "{threads} threads, norm {m}"
                    );
                }
            }
        }
        assert!(reference[0][0] > 0.0 && reference[1][0] > 0.0 && norm > 0.0);
    }
}
