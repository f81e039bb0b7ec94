//! Statistics of a study's rows: per size (or per value of an axis) the mean, range and scatter of the
//! strength and the dissipated energy over the other axes (the seeds), and the Markdown table of them.

use super::record::StudyRow;
use std::collections::BTreeMap;

/// Statistics over the seeds at one size.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SizeStats {
    /// Element size (m).
    pub size: f64,
    /// Runs at this size, and those that count for each quantity.
    pub runs: usize,
    pub strength_runs: usize,
    pub dissipation_runs: usize,
    /// Strength (Pa) or peak load (N): mean, min, max and the sample standard deviation over the seeds.
    pub strength: Option<Spread>,
    /// Dissipated energy (J).
    pub dissipation: Option<Spread>,
    /// Mean triangle count.
    pub triangles: Option<f64>,
}

/// Mean, extremes and sample standard deviation (0 for a single value) of a set of values.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Spread {
    pub mean: f64,
    pub min: f64,
    pub max: f64,
    pub std: f64,
}

impl Spread {
    /// `None` for an empty set.
    pub fn of(values: &[f64]) -> Option<Spread> {
        if values.is_empty() {
            return None;
        }
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let min = values.iter().copied().fold(f64::INFINITY, f64::min);
        let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let std = if values.len() > 1 {
            (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
        } else {
            0.0
        };
        // The rounded mean of equal values may lie an ulp outside them.
        Some(Spread {
            mean: mean.clamp(min, max),
            min,
            max,
            std,
        })
    }

    /// Half the range relative to the mean, `(max − min) / (2 |mean|)`.
    pub fn half_range_rel(&self) -> f64 {
        0.5 * (self.max - self.min) / self.mean.abs().max(f64::MIN_POSITIVE)
    }
}

/// Groups `rows` by size (decreasing) and summarises each size over its seeds; rows without a size are
/// left out.
pub fn size_stats(rows: &[StudyRow]) -> Vec<SizeStats> {
    let points: Vec<(f64, &StudyRow)> =
        rows.iter().filter_map(|r| r.size.map(|h| (h, r))).collect();
    group_stats(&points)
}

/// Groups `(x, row)` points by x (decreasing) and summarises each group (`SizeStats::size` is the x).
pub fn group_stats(points: &[(f64, &StudyRow)]) -> Vec<SizeStats> {
    let mut by_x: BTreeMap<u64, Vec<(f64, &StudyRow)>> = BTreeMap::new();
    for &(x, r) in points {
        by_x.entry(x.to_bits()).or_default().push((x, r));
    }
    let mut stats: Vec<SizeStats> = by_x
        .into_values()
        .filter_map(|group| {
            let size = group.first()?.0;
            let strengths: Vec<f64> = group
                .iter()
                .filter_map(|(_, r)| r.strength_or_peak())
                .collect();
            let energies: Vec<f64> = group
                .iter()
                .filter_map(|(_, r)| r.final_dissipation())
                .collect();
            let tris: Vec<f64> = group
                .iter()
                .filter_map(|(_, r)| r.triangles.map(|t| t as f64))
                .collect();
            Some(SizeStats {
                size,
                runs: group.len(),
                strength_runs: strengths.len(),
                dissipation_runs: energies.len(),
                strength: Spread::of(&strengths),
                dissipation: Spread::of(&energies),
                triangles: Spread::of(&tris).map(|s| s.mean),
            })
        })
        .collect();
    stats.sort_by(|a, b| b.size.total_cmp(&a.size));
    stats
}

/// A Markdown table of [`size_stats`]: per size the runs, mean triangles, strength (or peak load) and
/// dissipated energy with their seed scatter, and the change of the mean from the next coarser size.
pub fn summary_table(rows: &[StudyRow]) -> String {
    let stats = size_stats(rows);
    let has_strength = rows.iter().any(|r| r.strength_pa.is_some());
    let (name, scale, unit) = if has_strength {
        ("strength", 1e-6, "MPa")
    } else {
        ("peak load", 1.0, "N")
    };
    let mut out = format!(
        "| h (mm) | runs (peak / completed) | triangles | {name} ({unit}) | seed scatter ± | change | \
         dissipated (mJ) | seed scatter ± | change |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n"
    );
    let cell = |s: Option<Spread>, prev: Option<Spread>, scale: f64| -> [String; 3] {
        match s {
            Some(s) => [
                format!("{:.4}", s.mean * scale),
                format!("{:.2} %", 100.0 * s.half_range_rel()),
                prev.map_or_else(String::new, |p| {
                    format!("{:+.2} %", 100.0 * (s.mean / p.mean - 1.0))
                }),
            ],
            None => [String::from("–"), String::new(), String::new()],
        }
    };
    let mut prev: Option<&SizeStats> = None;
    for s in &stats {
        let a = cell(s.strength, prev.and_then(|p| p.strength), scale);
        let b = cell(s.dissipation, prev.and_then(|p| p.dissipation), 1e3);
        out.push_str(&format!(
            "| {} | {} ({} / {}) | {} | {} | {} | {} | {} | {} | {} |\n",
            format!("{:.4}", s.size * 1e3)
                .trim_end_matches('0')
                .trim_end_matches('.'),
            s.runs,
            s.strength_runs,
            s.dissipation_runs,
            s.triangles.map_or_else(String::new, |t| format!("{t:.0}")),
            a[0],
            a[1],
            a[2],
            b[0],
            b[1],
            b[2]
        ));
        prev = Some(s);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn row(size: f64, seed: u64, peak: Option<f64>, fin: Option<f64>, status: &str) -> StudyRow {
        StudyRow {
            peak_load_n: peak,
            final_load_n: fin,
            strength_pa: peak.map(|p| p * 10.0),
            dissipated_j: peak.map(|p| p / 100.0),
            ..StudyRow::empty(Some(size), Some(seed), PathBuf::from("x"), status.into())
        }
    }

    #[test]
    fn statistics_per_size() {
        let rows = vec![
            row(1e-3, 1, Some(100.0), Some(1.0), "completed"),
            row(1e-3, 2, Some(104.0), Some(1.0), "completed"),
            row(1e-3, 3, None, None, "failed: x"),
            row(2e-3, 1, Some(110.0), Some(1.0), "stopped: y"),
        ];
        let s = size_stats(&rows);
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].size, 2e-3, "coarsest first");
        assert_eq!(
            (s[0].runs, s[0].strength_runs, s[0].dissipation_runs),
            (1, 1, 0)
        );
        assert!(s[0].dissipation.is_none());
        let st = s[1].strength.unwrap();
        assert_eq!((s[1].runs, s[1].strength_runs), (3, 2));
        assert!((st.mean - 1020.0).abs() < 1e-9 && st.min == 1000.0 && st.max == 1040.0);
        assert!((st.std - 40.0 / 2f64.sqrt()).abs() < 1e-9);
        assert!((st.half_range_rel() - 20.0 / 1020.0).abs() < 1e-12);
        let table = summary_table(&rows);
        assert!(table.contains("| 2 | 1 (1 / 0) |"), "{table}");
        assert!(table.contains("| 1 | 3 (2 / 2) |"), "{table}");
        assert!(
            table.contains("-7.27 %"),
            "change from 1.1e3 to 1.02e3: {table}"
        );
    }

    #[test]
    fn spread_of_equal_values_is_ordered() {
        let v = [0.1 + 0.2; 3];
        let s = Spread::of(&v).unwrap();
        assert!(s.min <= s.mean && s.mean <= s.max);
        assert_eq!(s.std, 0.0);
        assert!(Spread::of(&[]).is_none());
    }
}
