//! The study tables: `convergence.csv` ([`CSV_HEADER`], one row per run) and `study.csv` (the same columns
//! after the run's index, label and one column per axis). Units are in the names; a missing value is an
//! empty cell; `run_dir` is relative to the study folder. Written atomically.

use super::manifest::ManifestRun;
use super::record::StudyRow;
use super::StudyError;
use crate::output::atomic::write_atomic;
use std::path::Path;

/// The header row of `convergence.csv`.
pub const CSV_HEADER: &str =
    "size_m,seed,block_seed,triangles,interfaces,dofs,peak_load_N,strength_Pa,dissipated_J,\
steps,newton_iterations,wall_s,status,final_load_N,cutbacks,external_work_J,stored_J,energy_imbalance_rel,run_dir";

/// A CSV field: quoted (RFC 4180) when it holds a comma, a quote or a line break.
pub fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

fn opt<T: std::fmt::Display>(v: Option<T>) -> String {
    v.map(|v| v.to_string()).unwrap_or_default()
}

fn opt_e(v: Option<f64>) -> String {
    v.map(|v| format!("{v:.12e}")).unwrap_or_default()
}

/// The CSV line of `row` (without the line break).
pub fn csv_line(row: &StudyRow) -> String {
    [
        row.size.map(|h| format!("{h:.6e}")).unwrap_or_default(),
        opt(row.seed),
        opt(row.block_seed),
        opt(row.triangles),
        opt(row.interfaces),
        opt(row.dofs),
        opt_e(row.peak_load_n),
        opt_e(row.strength_pa),
        opt_e(row.dissipated_j),
        opt(row.steps),
        opt(row.newton_iterations),
        format!("{:.3}", row.wall_s),
        csv_field(&row.status),
        opt_e(row.final_load_n),
        opt(row.cutbacks),
        opt_e(row.external_work_j),
        opt_e(row.stored_j),
        opt_e(row.energy_imbalance_rel),
        csv_field(&row.run_dir.display().to_string()),
    ]
    .join(",")
}

/// Writes `convergence.csv`.
pub fn write_csv(path: &Path, rows: &[StudyRow]) -> Result<(), StudyError> {
    write_atomic(path, |w| {
        writeln!(w, "{CSV_HEADER}")?;
        for r in rows {
            writeln!(w, "{}", csv_line(r))?;
        }
        Ok(())
    })?;
    Ok(())
}

/// A parameter value as a cell: strings bare, numbers and others as TOML writes them.
fn value_cell(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => csv_field(s),
        other => csv_field(&other.to_string()),
    }
}

/// Writes `study.csv`: `index,label,<axes…>,` then [`CSV_HEADER`], one row per run in manifest order.
pub fn write_study_csv(
    path: &Path,
    axes: &[String],
    rows: &[(&ManifestRun, &StudyRow)],
) -> Result<(), StudyError> {
    write_atomic(path, |w| {
        let names: Vec<String> = axes.iter().map(|a| csv_field(a)).collect();
        writeln!(w, "index,label,{},{CSV_HEADER}", names.join(","))?;
        for (run, row) in rows {
            let values: Vec<String> = run.params.iter().map(|p| value_cell(&p.value)).collect();
            writeln!(
                w,
                "{},{},{},{}",
                run.index,
                csv_field(&run.label),
                values.join(","),
                csv_line(row)
            )?;
        }
        Ok(())
    })?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    #[test]
    fn csv_fields_are_quoted_when_needed() {
        assert_eq!(csv_field("completed"), "completed");
        assert_eq!(csv_field("stopped: a, b"), "\"stopped: a, b\"");
        assert_eq!(csv_field("say \"x\""), "\"say \"\"x\"\"\"");
        let r = StudyRow {
            wall_s: 1.0,
            ..StudyRow::empty(
                Some(1e-3),
                Some(2),
                PathBuf::from("runs/0001_x"),
                "failed: no mesh, sorry".into(),
            )
        };
        let line = csv_line(&r);
        assert!(
            line.starts_with(
                "1.000000e-3,2,,,,,,,,,,1.000,\"failed: no mesh, sorry\",,,,,,runs/0001_x"
            ),
            "{line}"
        );
        assert_eq!(
            line.matches(',').count(),
            CSV_HEADER.matches(',').count() + 1
        );
        let none = csv_line(&StudyRow::empty(
            None,
            None,
            PathBuf::new(),
            "missing".into(),
        ));
        assert!(none.starts_with(",,,"), "{none}");
    }
}
