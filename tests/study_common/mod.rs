//! Shared helpers of the `czfem study` tests: the bar of `meshes/bar.geo` in tension with one cohesive crack
//! across its mid-length (GBK, linear softening; peak load σt0·H·t in closed form, H = 0.02 m, t = 0.01 m),
//! a study file over it, the `czfem` binary and a CSV reader.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Height × thickness of the bar's crack (m²): the peak load is σt0 times this.
pub const CRACK_AREA: f64 = 0.02 * 0.01;

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn require_gmsh() {
    if let Err(e) = czfem::mesh::gmsh_version() {
        panic!(
            "these tests need the gmsh command on PATH (Debian/Ubuntu: apt-get install gmsh; or \
             pip install gmsh): {e}"
        );
    }
}

/// Writes `dir/bar.toml`: the bar with interface stiffness k = 1e13 Pa/m, σt0 = 1 MPa, GfI = 400 J/m² (full
/// separation at 0.8 mm of opening). Displacement control lands on the peak displacement of σt0 = 1 and
/// 0.5 MPa, then goes on in steps of 20 µm to 1 mm or until the load is below 5 % of the peak.
pub fn write_bar_case(dir: &Path) -> PathBuf {
    let peak = |s: f64| s * (0.2 / 1e9 + 1e-13);
    let mut targets: Vec<f64> = (1..=50).map(|k| k as f64 * 2e-5).collect();
    targets.extend([peak(1e6), peak(0.5e6)]);
    targets.sort_by(f64::total_cmp);
    let targets: Vec<String> = targets.iter().map(|u| format!("{u:e}")).collect();
    let text = format!(
        r#"name = "bar"
[mesh]
file = "{geo}"
[analysis]
type = "plane_stress"
thickness = 0.01
[materials.rock]
young = 1e9
poisson = 0.25
[materials.rock.cohesive]
sigma_t0 = 1e6
c0 = 3e6
phi_deg = 30
GfI = 400
GfII = 40000
softening = "linear"
stiffness = {{ kn = 1e13, ks = 1e13 }}
[regions]
left_part = "rock"
right_part = "rock"
[interfaces]
insert = {{ curves = ["crack"] }}
[[supports]]
group = "left_end"
x = 0.0
[[supports]]
group = "origin"
y = 0.0
[[platens]]
name = "pull"
group = "right_end"
direction = "x"
force = 1.0
[control]
mode = "displacement"
platen = "pull"
initial_increment = 2e-5
targets = [{targets}]
optimal_iterations = 2
tolerance = 1e-9
[stop]
load_fraction = 0.05
max_steps = 500
[output]
figures = false
"#,
        geo = root().join("meshes/bar.geo").display(),
        targets = targets.join(", ")
    );
    let path = dir.join("bar.toml");
    std::fs::write(&path, text).expect("write the case");
    path
}

/// Writes `dir/NAME.toml`, a study of `dir/bar.toml` with the given `[axes]` body (and `extra` top keys).
pub fn write_study(dir: &Path, name: &str, extra: &str, axes: &str) -> PathBuf {
    let path = dir.join(format!("{name}.toml"));
    let text = format!("name = \"{name}\"\ncase = \"bar.toml\"\n{extra}\n[set]\noutput.vtu_every = 0\n[axes]\n{axes}\n");
    std::fs::write(&path, text).expect("write the study");
    path
}

/// Runs the czfem binary in `dir`.
pub fn czfem(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_czfem"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("run czfem")
}

/// Runs czfem and panics (with its output) unless it succeeds; returns stdout.
pub fn czfem_ok(dir: &Path, args: &[&str]) -> String {
    let o = czfem(dir, args);
    let text = format!(
        "czfem {args:?}: {}\nstdout:\n{}\nstderr:\n{}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(o.status.success(), "{text}");
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A CSV file as header fields + rows of fields (RFC 4180 quotes understood).
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let split = |l: &str| {
        let mut fields = vec![String::new()];
        let mut quoted = false;
        let mut chars = l.chars().peekable();
        while let Some(c) = chars.next() {
            match (c, quoted) {
                ('"', true) if chars.peek() == Some(&'"') => {
                    chars.next();
                    fields.last_mut().expect("field").push('"');
                }
                ('"', _) => quoted = !quoted,
                (',', false) => fields.push(String::new()),
                _ => fields.last_mut().expect("field").push(c),
            }
        }
        fields
    };
    let mut lines = text.lines();
    let header = split(lines.next().expect("header"));
    (header, lines.map(split).collect())
}

/// The value of column `name` in `row`.
pub fn cell<'a>(header: &[String], row: &'a [String], name: &str) -> &'a str {
    let i = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    &row[i]
}
