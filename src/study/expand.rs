//! Expanding a study into its runs: the combinations of the axes' values, each a resolved case text.
//!
//! A resolved case is the base case's TOML with the `[set]` keys and the run's axis values written in at
//! their paths (missing tables are created), its `mesh.file` made an absolute path (the resolved cases live in
//! the study folder, not beside the base case), and `output.dir` removed (the study gives every run its own
//! folder). When the run sets `mesh.size` or `mesh.seed` and its mesh is a `.msh`, the `.geo` of the same
//! name beside it is meshed instead, as `czfem run --size` does. Every resolved case is validated
//! ([`Case::parse`]) here, so a misspelt axis key or an invalid value stops the study before anything runs.

use super::spec::{key_name, type_name, Combine, StudySpec};
use super::StudyError;
use crate::case::Case;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One parameter of a run: the axis key and the value it takes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Param {
    pub key: String,
    pub value: toml::Value,
}

/// One run of a study before anything is written.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedRun {
    pub index: usize,
    /// Readable label from the parameters, e.g. `h2.5mm_seed1_c06e6` (not unique; the index is).
    pub label: String,
    pub params: Vec<Param>,
    /// The resolved case file's text.
    pub case_text: String,
}

impl PlannedRun {
    /// The folder name of this run's case and outputs: `NNNN_<label>`, unique through the index.
    pub fn stem(&self) -> String {
        format!("{:04}_{}", self.index, self.label)
    }
}

/// The expanded study.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// The base case file (absolute).
    pub base_case: PathBuf,
    pub runs: Vec<PlannedRun>,
}

/// Expands `spec` into its runs (see the module documentation).
pub fn plan(spec: &StudySpec) -> Result<Plan, StudyError> {
    let count = spec.run_count()?;
    let base_case = std::fs::canonicalize(&spec.case).map_err(|e| StudyError::Case {
        case: spec.case.clone(),
        message: format!("cannot read the base case: {e}"),
    })?;
    let text = super::read_bounded(&base_case)?;
    Case::parse(&text, &base_case).map_err(|e| StudyError::Case {
        case: spec.case.clone(),
        message: format!("the base case is invalid: {e}"),
    })?;
    let base: toml::Table = toml::from_str(&text).map_err(|e| StudyError::Case {
        case: spec.case.clone(),
        message: e.to_string(),
    })?;
    let base_dir = base_case.parent().unwrap_or(Path::new("/")).to_path_buf();
    let mut runs = Vec::with_capacity(count);
    for index in 0..count {
        let picks = value_indices(spec, index);
        let params: Vec<Param> = spec
            .axes
            .iter()
            .zip(&picks)
            .map(|(a, &i)| Param {
                key: key_name(&a.key),
                value: a.values[i].clone(),
            })
            .collect();
        let label = label(spec, &picks);
        let mut table = toml::Value::Table(base.clone());
        let mut created = Vec::new();
        let settings = spec.set.iter().map(|s| (&s.key, &s.value));
        let values = spec
            .axes
            .iter()
            .zip(&picks)
            .map(|(a, &i)| (&a.key, &a.values[i]));
        for (key, value) in settings.chain(values) {
            set_path(&mut table, key, value.clone(), &mut created).map_err(|message| {
                StudyError::Spec {
                    file: spec.file.clone(),
                    message: format!("`{}`: {message}", key_name(key)),
                }
            })?;
        }
        let described = describe(&params);
        let run_err = |message: String| StudyError::Spec {
            file: spec.file.clone(),
            message: format!("run {index} ({described}): {message}"),
        };
        resolve_paths(&mut table, &base_dir).map_err(run_err)?;
        let case_text = toml::to_string(&table).map_err(|e| run_err(e.to_string()))?;
        let planned = PlannedRun {
            index,
            label,
            params,
            case_text,
        };
        let path = Path::new("cases").join(format!("{}.toml", planned.stem()));
        if let Err(e) = Case::parse(&planned.case_text, &path) {
            let mut message = format!("the resolved case is invalid: {e}");
            if !created.is_empty() {
                message.push_str(&format!(
                    " (the study created {}, which the base case does not have: a misspelt key?)",
                    created.join(", ")
                ));
            }
            return Err(run_err(message));
        }
        runs.push(planned);
    }
    Ok(Plan { base_case, runs })
}

/// The value index of every axis in run `index`: zipped, all the same; in a product, mixed radix with the
/// last axis fastest.
fn value_indices(spec: &StudySpec, index: usize) -> Vec<usize> {
    match spec.combine {
        Combine::Zip => vec![index; spec.axes.len()],
        Combine::Product => {
            let mut rest = index;
            let mut picks = vec![0; spec.axes.len()];
            for (slot, axis) in picks.iter_mut().zip(&spec.axes).rev() {
                *slot = rest % axis.values.len();
                rest /= axis.values.len();
            }
            picks
        }
    }
}

/// `key = value, …` of a run, for messages.
pub fn describe(params: &[Param]) -> String {
    params
        .iter()
        .map(|p| format!("{} = {}", p.key, p.value))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The run's label: one part per axis (`h<mm>mm` for `mesh.size`, `seed<n>` for a key ending in `seed`, else
/// the key's last component and the value), limited to file-name characters and 60 characters.
fn label(spec: &StudySpec, picks: &[usize]) -> String {
    let parts: Vec<String> = spec
        .axes
        .iter()
        .zip(picks)
        .map(|(axis, &i)| {
            let value = &axis.values[i];
            let last = axis.key.last().map(String::as_str).unwrap_or("");
            let is_size = axis.key == ["mesh", "size"];
            match (is_size, value_as_f64(value)) {
                (true, Some(h)) => {
                    let mm = format!("{:.6}", h * 1e3);
                    format!("h{}mm", mm.trim_end_matches('0').trim_end_matches('.'))
                }
                _ => match value {
                    toml::Value::Integer(n) => format!("{last}{n}"),
                    toml::Value::Float(x) => format!("{last}{}", short_float(*x)),
                    toml::Value::String(s) => format!("{last}-{s}"),
                    toml::Value::Boolean(b) => format!("{last}-{b}"),
                    _ => format!("{last}-v{i}"),
                },
            }
        })
        .collect();
    let clean: String = parts
        .join("_")
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._+-".contains(c) {
                c
            } else {
                '_'
            }
        })
        .take(60)
        .collect();
    if clean.is_empty() {
        "run".into()
    } else {
        clean
    }
}

fn short_float(x: f64) -> String {
    if x != 0.0 && !(1e-3..1e4).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// A number value as f64.
pub fn value_as_f64(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Integer(n) => Some(*n as f64),
        toml::Value::Float(x) => Some(*x),
        _ => None,
    }
}

/// Writes `value` at `key` into `root`, creating missing tables (their paths are pushed to `created`).
fn set_path(
    root: &mut toml::Value,
    key: &[String],
    value: toml::Value,
    created: &mut Vec<String>,
) -> Result<(), String> {
    let mut current = root;
    for (depth, component) in key.iter().enumerate() {
        let last = depth + 1 == key.len();
        let here = key_name(&key[..depth]);
        current = match current {
            toml::Value::Table(t) => {
                if last {
                    t.insert(component.clone(), value);
                    return Ok(());
                }
                if !t.contains_key(component) {
                    created.push(format!("`{}`", key_name(&key[..=depth])));
                }
                t.entry(component.clone())
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            }
            toml::Value::Array(items) => {
                let n = items.len();
                let i: usize = component.parse().map_err(|_| {
                    format!("`{here}` is a list: index it with a number, not `{component}`")
                })?;
                let slot = items
                    .get_mut(i)
                    .ok_or_else(|| format!("`{here}` has {n} entries, no index {i}"))?;
                if last {
                    *slot = value;
                    return Ok(());
                }
                slot
            }
            other => return Err(format!("`{here}` is a {}, not a table", type_name(other))),
        };
    }
    Err("an empty key".into())
}

/// Makes the mesh path absolute (the `.geo` beside a `.msh` when the run remeshes) and drops `output.dir`.
fn resolve_paths(case: &mut toml::Value, base_dir: &Path) -> Result<(), String> {
    let toml::Value::Table(root) = case else {
        return Err("the case is not a table".into());
    };
    if let Some(toml::Value::Table(output)) = root.get_mut("output") {
        output.remove("dir");
    }
    let Some(toml::Value::Table(mesh)) = root.get_mut("mesh") else {
        return Err("the case has no [mesh] table".into());
    };
    let file = match mesh.get("file") {
        Some(toml::Value::String(f)) => PathBuf::from(f),
        _ => return Err("`mesh.file` must be a string".into()),
    };
    let mut path = base_dir.join(file);
    let remeshed = mesh.contains_key("size") || mesh.contains_key("seed");
    if remeshed && path.extension().is_some_and(|e| e == "msh") {
        path.set_extension("geo");
    }
    let path = std::fs::canonicalize(&path).map_err(|e| {
        if remeshed {
            format!(
                "a run at its own mesh size or seed remeshes the geometry, but {} cannot be read: {e}",
                path.display()
            )
        } else {
            format!("the mesh {} cannot be read: {e}", path.display())
        }
    })?;
    mesh.insert(
        "file".into(),
        toml::Value::String(path.to_string_lossy().into_owned()),
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(text: &str) -> StudySpec {
        StudySpec::parse(text, Path::new("s.toml")).unwrap()
    }

    #[test]
    fn product_runs_last_axis_fastest_and_zip_pairs() {
        let s = spec("case = \"b\"\n[axes]\na = [1, 2]\nb = [\"x\", \"y\", \"z\"]\n");
        let picks: Vec<Vec<usize>> = (0..6).map(|i| value_indices(&s, i)).collect();
        assert_eq!(picks, [[0, 0], [0, 1], [0, 2], [1, 0], [1, 1], [1, 2]]);
        assert_eq!(label(&s, &picks[5]), "a2_b-z");
        let z = spec("case = \"b\"\ncombine = \"zip\"\n[axes]\na = [1, 2]\nb = [3, 4]\n");
        assert_eq!(value_indices(&z, 1), [1, 1]);
    }

    #[test]
    fn labels_are_readable_file_names() {
        let s = spec(
            "case = \"b\"\n[axes]\nmesh.size = [2.5e-3, 7e-4]\nmesh.seed = [1]\n\
             materials.sr1.cohesive.c0 = [4e6]\ninterfaces.heterogeneity.seed = [3]\nname = [\"a/b c\"]\n",
        );
        assert_eq!(
            label(&s, &[0, 0, 0, 0, 0]),
            "h2.5mm_seed1_c04e6_seed3_name-a_b_c"
        );
        assert_eq!(label(&s, &[1, 0, 0, 0, 0])[..6], *"h0.7mm");
    }

    #[test]
    fn values_are_set_at_their_paths() {
        let mut v: toml::Value = toml::from_str(
            "[materials.r.cohesive]\nc0 = 1.0\n[[platens]]\nforce = 1.0\n[[platens]]\nforce = 2.0\n",
        )
        .unwrap();
        let k = |s: &str| s.split('.').map(String::from).collect::<Vec<_>>();
        let mut created = Vec::new();
        set_path(
            &mut v,
            &k("materials.r.cohesive.c0"),
            toml::Value::Float(4e6),
            &mut created,
        )
        .unwrap();
        set_path(
            &mut v,
            &k("platens.1.force"),
            toml::Value::Float(9.0),
            &mut created,
        )
        .unwrap();
        assert!(created.is_empty());
        set_path(
            &mut v,
            &k("mesh.size"),
            toml::Value::Float(1e-3),
            &mut created,
        )
        .unwrap();
        assert_eq!(created, ["`mesh`"]);
        assert_eq!(v["materials"]["r"]["cohesive"]["c0"].as_float(), Some(4e6));
        assert_eq!(v["platens"][1]["force"].as_float(), Some(9.0));
        assert_eq!(v["mesh"]["size"].as_float(), Some(1e-3));
        for (key, word) in [
            ("platens.2.force", "no index 2"),
            ("platens.x.force", "index it with a number"),
            ("materials.r.cohesive.c0.deeper", "is a float"),
        ] {
            let e = set_path(&mut v, &k(key), toml::Value::Integer(1), &mut created).unwrap_err();
            assert!(e.contains(word), "{key}: {e}");
        }
    }
}
