//! The study file (TOML): a base case and the axes it is run over. docs/studies.md lists every key.
//!
//! ```toml
//! name = "disc_c0"                 # optional; default: the file stem
//! case = "../cases/brazilian.toml" # the base case, relative to the study file
//! combine = "product"              # or "zip"; default "product"
//! [set]                            # optional: keys set in every run
//! output.vtu_every = 0
//! [axes]                           # every list is an axis: the values its runs take, in order
//! mesh.size = [2.5e-3, 1.5e-3]
//! mesh.seed = [1, 2, 3]
//! materials.sr1.cohesive.c0 = [4e6, 6e6, 8e6]
//! ```
//!
//! An axis is any list under `[axes]`, reached through tables: its path is the case key it sets (a number
//! component such as `platens.0.force` indexes an array of tables). Axes keep the order of the file; in a
//! product the last axis varies fastest. Under `[set]` every value that is not a table is one setting.

use super::{StudyError, MAX_RUNS};
use std::path::{Path, PathBuf};

/// How the axes are combined into runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Combine {
    /// Every combination of the axes' values (their lengths multiply).
    Product,
    /// The i-th values of all axes together (all axes have the same length).
    Zip,
}

impl Combine {
    pub fn as_str(self) -> &'static str {
        match self {
            Combine::Product => "product",
            Combine::Zip => "zip",
        }
    }
}

/// One axis: a case key (its path components) and the values the runs give it.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    pub key: Vec<String>,
    pub values: Vec<toml::Value>,
}

/// A key set to one value in every run.
#[derive(Clone, Debug, PartialEq)]
pub struct Setting {
    pub key: Vec<String>,
    pub value: toml::Value,
}

/// A parsed study file.
#[derive(Clone, Debug, PartialEq)]
pub struct StudySpec {
    /// The study file (names it in errors).
    pub file: PathBuf,
    pub name: String,
    /// The base case, resolved against the study file's folder.
    pub case: PathBuf,
    pub combine: Combine,
    pub axes: Vec<Axis>,
    pub set: Vec<Setting>,
}

/// A dotted key for messages and CSV headers: `materials.sr1.cohesive.c0`.
pub fn key_name(key: &[String]) -> String {
    key.iter()
        .map(|c| quote_key(c))
        .collect::<Vec<_>>()
        .join(".")
}

/// A TOML key component, quoted unless it is a bare key.
fn quote_key(component: &str) -> String {
    let bare = !component.is_empty()
        && component
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if bare {
        component.to_string()
    } else {
        toml::Value::String(component.to_string()).to_string()
    }
}

/// The TOML type name of a value, for messages.
pub fn type_name(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::String(_) => "string",
        toml::Value::Integer(_) => "integer",
        toml::Value::Float(_) => "float",
        toml::Value::Boolean(_) => "boolean",
        toml::Value::Datetime(_) => "datetime",
        toml::Value::Array(_) => "list",
        toml::Value::Table(_) => "table",
    }
}

impl StudySpec {
    /// Reads a study file; returns the spec and the file's text.
    pub fn load(path: &Path) -> Result<(StudySpec, String), StudyError> {
        let text = super::read_bounded(path)?;
        let spec = StudySpec::parse(&text, path)?;
        Ok((spec, text))
    }

    /// Parses study text; `path` locates the base case and names the file in errors.
    pub fn parse(text: &str, path: &Path) -> Result<StudySpec, StudyError> {
        let err = |message: String| StudyError::Spec {
            file: path.to_path_buf(),
            message,
        };
        let table: toml::Table = toml::from_str(text).map_err(|e| err(one_line(&e.to_string())))?;
        for key in table.keys() {
            if !["name", "case", "combine", "set", "axes"].contains(&key.as_str()) {
                return Err(err(format!(
                    "unknown key `{key}` (a study file has name, case, combine, [set] and [axes])"
                )));
            }
        }
        let string = |key: &str| -> Result<Option<&str>, StudyError> {
            match table.get(key) {
                None => Ok(None),
                Some(toml::Value::String(s)) => Ok(Some(s)),
                Some(v) => Err(err(format!(
                    "`{key}` must be a string, got a {}",
                    type_name(v)
                ))),
            }
        };
        let name = match string("name")? {
            Some(n) => n.to_string(),
            None => path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "study".into()),
        };
        if name.is_empty() || name.chars().any(|c| c.is_control()) {
            return Err(err(format!(
                "`name` must be a non-empty line of text, got {name:?}"
            )));
        }
        let case =
            string("case")?.ok_or_else(|| err("`case` (the base case file) is missing".into()))?;
        let dir = path.parent().unwrap_or(Path::new(""));
        let case = dir.join(case);
        let combine = match string("combine")? {
            None | Some("product") => Combine::Product,
            Some("zip") => Combine::Zip,
            Some(other) => {
                return Err(err(format!(
                    "`combine` is \"product\" or \"zip\", got \"{other}\""
                )))
            }
        };
        let mut axes = Vec::new();
        match table.get("axes") {
            Some(toml::Value::Table(t)) => flatten_axes(t, &mut Vec::new(), &mut axes, &err)?,
            Some(v) => {
                return Err(err(format!(
                    "`axes` must be a table, got a {}",
                    type_name(v)
                )))
            }
            None => {
                return Err(err(
                    "`[axes]` is missing: a study needs at least one axis".into()
                ))
            }
        }
        if axes.is_empty() {
            return Err(err(
                "`[axes]` is empty: a study needs at least one axis".into()
            ));
        }
        let mut set = Vec::new();
        match table.get("set") {
            Some(toml::Value::Table(t)) => flatten_set(t, &mut Vec::new(), &mut set),
            Some(v) => {
                return Err(err(format!(
                    "`set` must be a table, got a {}",
                    type_name(v)
                )))
            }
            None => {}
        }
        for s in &set {
            if let Some(a) = axes.iter().find(|a| a.key == s.key) {
                return Err(err(format!(
                    "`{}` is both an axis and a [set] key",
                    key_name(&a.key)
                )));
            }
        }
        let spec = StudySpec {
            file: path.to_path_buf(),
            name,
            case,
            combine,
            axes,
            set,
        };
        spec.run_count()?;
        Ok(spec)
    }

    /// The number of runs, checked against [`MAX_RUNS`] (and, zipped, the axes' equal lengths).
    pub fn run_count(&self) -> Result<usize, StudyError> {
        let err = |message: String| StudyError::Spec {
            file: self.file.clone(),
            message,
        };
        let lengths: Vec<(String, usize)> = self
            .axes
            .iter()
            .map(|a| (key_name(&a.key), a.values.len()))
            .collect();
        let count = match self.combine {
            Combine::Product => lengths
                .iter()
                .try_fold(1usize, |n, (_, len)| n.checked_mul(*len)),
            Combine::Zip => {
                let first = lengths.first().map_or(0, |l| l.1);
                if let Some((key, len)) = lengths.iter().find(|l| l.1 != first) {
                    return Err(err(format!(
                        "combine = \"zip\" needs axes of equal length: `{}` has {first} values, `{key}` has {len}",
                        lengths[0].0
                    )));
                }
                Some(first)
            }
        };
        match count {
            Some(n) if n <= MAX_RUNS => Ok(n),
            Some(n) => Err(err(format!(
                "the axes make {n} runs, more than the limit of {MAX_RUNS} runs per study (split the study)"
            ))),
            None => Err(err(format!(
                "the axes make more runs than a machine word counts, far more than the limit of {MAX_RUNS}"
            ))),
        }
    }

    /// The study as a study file (for a study made on the command line, e.g. by `czfem converge`).
    pub fn to_toml(&self) -> String {
        let mut out = format!(
            "name = {}\ncase = {}\ncombine = \"{}\"\n",
            toml::Value::String(self.name.clone()),
            toml::Value::String(self.case.display().to_string()),
            self.combine.as_str()
        );
        if !self.set.is_empty() {
            out.push_str("\n[set]\n");
            for s in &self.set {
                out.push_str(&format!("{} = {}\n", key_name(&s.key), s.value));
            }
        }
        out.push_str("\n[axes]\n");
        for a in &self.axes {
            out.push_str(&format!(
                "{} = {}\n",
                key_name(&a.key),
                toml::Value::Array(a.values.clone())
            ));
        }
        out
    }
}

fn flatten_axes(
    table: &toml::Table,
    prefix: &mut Vec<String>,
    out: &mut Vec<Axis>,
    err: &dyn Fn(String) -> StudyError,
) -> Result<(), StudyError> {
    for (k, v) in table {
        prefix.push(k.clone());
        match v {
            toml::Value::Table(t) => flatten_axes(t, prefix, out, err)?,
            toml::Value::Array(values) => {
                let name = key_name(prefix);
                if values.is_empty() {
                    return Err(err(format!("axis `{name}` has no values")));
                }
                for (i, x) in values.iter().enumerate() {
                    if values[..i].contains(x) {
                        return Err(err(format!("axis `{name}`: the value {x} is given twice")));
                    }
                }
                out.push(Axis {
                    key: prefix.clone(),
                    values: values.clone(),
                });
            }
            other => {
                return Err(err(format!(
                    "axis `{}` must be a list of the values its runs take, got a {} ({other}); \
                     put a key every run shares under [set]",
                    key_name(prefix),
                    type_name(other)
                )))
            }
        }
        prefix.pop();
    }
    Ok(())
}

fn flatten_set(table: &toml::Table, prefix: &mut Vec<String>, out: &mut Vec<Setting>) {
    for (k, v) in table {
        prefix.push(k.clone());
        match v {
            toml::Value::Table(t) => flatten_set(t, prefix, out),
            value => out.push(Setting {
                key: prefix.clone(),
                value: value.clone(),
            }),
        }
        prefix.pop();
    }
}

pub(crate) fn one_line(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<StudySpec, StudyError> {
        StudySpec::parse(text, Path::new("studies/s.toml"))
    }

    #[test]
    fn axes_keep_file_order_and_paths() {
        let s = parse(
            "case = \"../cases/b.toml\"\n[set]\noutput.vtu_every = 0\n[axes]\nmesh.size = [2e-3, 1e-3]\n\
             materials.sr1.cohesive.c0 = [4e6, 6e6, 8e6]\nmesh.seed = [1, 2]\n",
        )
        .unwrap();
        assert_eq!(s.name, "s");
        assert_eq!(s.case, Path::new("studies/../cases/b.toml"));
        let keys: Vec<String> = s.axes.iter().map(|a| key_name(&a.key)).collect();
        // A table's keys stay together, in the order the table first appears.
        assert_eq!(
            keys,
            ["mesh.size", "mesh.seed", "materials.sr1.cohesive.c0"]
        );
        assert_eq!(s.run_count().unwrap(), 12);
        assert_eq!(key_name(&s.set[0].key), "output.vtu_every");
        // The generated study file reads back as the same study.
        let again = StudySpec::parse(&s.to_toml(), Path::new("x.toml")).unwrap();
        assert_eq!((again.axes, again.set), (s.axes.clone(), s.set.clone()));
    }

    #[test]
    fn file_order_is_kept() {
        let s = parse("case = \"b.toml\"\n[axes]\nz = [1]\na = [1, 2]\nm.k = [3]\n").unwrap();
        let keys: Vec<String> = s.axes.iter().map(|a| key_name(&a.key)).collect();
        assert_eq!(keys, ["z", "a", "m.k"]);
    }

    #[test]
    fn bad_study_files_are_refused_with_the_key() {
        for (text, word) in [
            ("[axes]\na = [1]", "`case`"),
            ("case = 1\n[axes]\na = [1]", "`case` must be a string"),
            ("case = \"b\"", "[axes]"),
            ("case = \"b\"\n[axes]\n", "empty"),
            ("case = \"b\"\n[axes]\na = []", "no values"),
            ("case = \"b\"\n[axes]\na = 3", "must be a list"),
            ("case = \"b\"\n[axes]\na = [1, 1]", "twice"),
            (
                "case = \"b\"\ncombine = \"cross\"\n[axes]\na = [1]",
                "combine",
            ),
            (
                "case = \"b\"\ncombine = \"zip\"\n[axes]\na = [1]\nb = [1, 2]",
                "equal length",
            ),
            (
                "case = \"b\"\nseeds = 3\n[axes]\na = [1]",
                "unknown key `seeds`",
            ),
            ("case = \"b\"\n[set]\na = 1\n[axes]\na = [1]", "both"),
            ("case = \"b\"\n[axes", "s.toml"),
        ] {
            let e = parse(text).expect_err(text).to_string();
            assert!(e.contains(word), "{text}: {e}");
            assert!(e.contains("s.toml"), "{e}");
        }
    }

    #[test]
    fn run_counts_are_bounded() {
        let values: Vec<String> = (0..101).map(|i| i.to_string()).collect();
        let list = format!("[{}]", values.join(","));
        let e = parse(&format!("case = \"b\"\n[axes]\na = {list}\nb = {list}\n"))
            .expect_err("10201 runs");
        assert!(e.to_string().contains("10201 runs"), "{e}");
        let ok = parse(&format!(
            "case = \"b\"\ncombine = \"zip\"\n[axes]\na = {list}\nb = {list}\n"
        ));
        assert_eq!(ok.unwrap().run_count().unwrap(), 101);
    }
}
