//! Bad input: every broken case in `tests/data/cases/bad/` (each is `tests/data/cases/good.toml` with one
//! mistake, named in its first line) is refused by the library with its specific message, and
//! `czfem check` prints that message on stderr and exits non-zero. The valid original passes `check`.

use czfem::case::Case;
use std::path::{Path, PathBuf};
use std::process::Command;

fn cases_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/cases")
}

/// `(file in bad/, fragments the message must contain)`.
const EXPECTED: &[(&str, &[&str])] = &[
    (
        "unknown_key",
        &[
            "line 12",
            "unknown field `youngs`",
            "expected one of `young`",
        ],
    ),
    ("unknown_table", &["unknown field `solver`"]),
    (
        "young_zero",
        &["`materials.rock.young`", "must be a positive number, got 0"],
    ),
    (
        "young_negative",
        &["`materials.rock.young`", "got -5000000000"],
    ),
    (
        "poisson_half",
        &["`materials.rock.poisson`", "must lie in (−1, 0.5), got 0.5"],
    ),
    ("poisson_minus_one", &["`materials.rock.poisson`", "got -1"]),
    (
        "thickness_zero",
        &["`analysis.thickness`", "must be a positive number"],
    ),
    (
        "unknown_group",
        &[
            "`supports[1].group`",
            "no physical group `bottom_edge`",
            "\"origin\"",
        ],
    ),
    (
        "unknown_load_group",
        &["`loads[0].group`", "no physical group `right_side`"],
    ),
    (
        "unknown_region",
        &[
            "`regions.middle_block`",
            "no physical surface `middle_block`",
            "\"left_block\"",
        ],
    ),
    (
        "region_without_material",
        &["region `right_block` of the mesh has no material"],
    ),
    (
        "unknown_material",
        &[
            "`regions.right_block`",
            "unknown material `granite`",
            "[\"rock\"]",
        ],
    ),
    (
        "floating_mode",
        &[
            "rigid body",
            "region `left_block`, `right_block`",
            "1 rigid-body mode(s) not held",
        ],
    ),
    (
        "floating_part",
        &[
            "rigid body",
            "the part of 4 nodes (region `loose`)",
            "x ∈ [2.0000, 3.0000]",
            "3 rigid-body mode(s)",
        ],
    ),
    (
        "missing_mesh",
        &["`mesh.file`", "nowhere.msh does not exist"],
    ),
    (
        "malformed_mesh",
        &[
            "truncated.msh:86",
            "file ends inside `$Elements` (opened at line 64)",
        ],
    ),
    (
        "zero_area_mesh",
        &["zero_area.msh:85", "triangle 10 has zero area"],
    ),
    ("not_msh", &["not_msh.msh:1", "not a Gmsh MSH file"]),
    (
        "wrong_extension",
        &["`mesh.file`", "expected a .msh or .geo file"],
    ),
    ("size_on_msh", &["`mesh.size`", "apply to .geo files only"]),
    (
        "cohesive_friction_angle",
        &["`materials.rock.cohesive`", "`phi_deg`", "(0°, 70°)"],
    ),
    (
        "cohesive_negative_energy",
        &["`materials.rock.cohesive`", "`GfI` = -2e1"],
    ),
    (
        "cohesive_snap_back",
        &[
            "`materials.rock.cohesive`",
            "snap-back guard",
            "`kn` = 1e9 Pa/m",
        ],
    ),
    (
        "cohesive_plastic_fraction",
        &["`plastic_fraction` = 1.5e0", "β must lie in [0, 1]"],
    ),
    (
        "cohesive_alpha_zero",
        &["`materials.rock.cohesive`", "`alpha` = 0e0"],
    ),
    (
        "cohesive_half_stiffness",
        &["`kn` and `ks` must be given together"],
    ),
    (
        "cohesive_missing",
        &["`materials.rock`", "no [materials.rock.cohesive] table"],
    ),
    (
        "conflicting_supports",
        &[
            "`supports[1]`",
            "fixed to 0 m by supports[0] and to 0.001 m here",
        ],
    ),
    (
        "support_and_platen",
        &["`platens[0]`", "already constrained by supports[0]"],
    ),
    (
        "pressure_without_value",
        &["`loads[0]`", "needs `pressure = p` (Pa)"],
    ),
    (
        "point_load_on_curve",
        &[
            "`loads[0]`",
            "a point load needs a point group",
            "`right_face` is a curve",
        ],
    ),
    (
        "unknown_control_platen",
        &["`control.platen`", "no platen `ram`"],
    ),
    (
        "fixed_platen_force",
        &["`platens[0]`", "a fixed platen cannot carry a force"],
    ),
    (
        "targets_in_load_mode",
        &["`control.targets`", "targets need mode"],
    ),
    (
        "indirect_without_monitor",
        &["`control.monitor`", "indirect control needs a monitor"],
    ),
    (
        "young_heterogeneity_negative",
        &[
            "`materials.rock.young_heterogeneity.cov`",
            "must lie in [0, 2], got -0.2",
        ],
    ),
    (
        "crack_span_above_one",
        &["`stop.crack_span`", "must lie in (0, 1], got 1.5"],
    ),
    (
        "crack_span_without_platen",
        &["`stop.crack_span`", "set control.platen"],
    ),
    (
        "rescue_removed",
        &[
            "`control.rescue`",
            "rescue (IMPL-EX) steps were removed",
            "relaxation = true",
        ],
    ),
    (
        "toml_syntax",
        &["TOML parse error at line 39", "invalid array"],
    ),
    (
        "bad_insert",
        &[
            "line 24",
            "`insert` must be \"all\", \"none\"",
            "got \"everywhere\"",
        ],
    ),
];

/// The library's message for a case file: parsing, validation, mesh and model.
fn library_error(path: &Path) -> String {
    match Case::load(path) {
        Err(e) => e.to_string(),
        Ok(case) => match czfem::run::prepare(&case, None, None) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("{} was accepted", path.display()),
        },
    }
}

#[test]
fn every_broken_case_is_refused_with_its_message() {
    for (name, fragments) in EXPECTED {
        let path = cases_dir().join("bad").join(format!("{name}.toml"));
        assert!(path.exists(), "{} is missing", path.display());
        let message = library_error(&path);
        for f in *fragments {
            assert!(
                message.contains(f),
                "{name}: message lacks `{f}`:\n{message}"
            );
        }
        // Case-file errors name the file (mesh-file errors name the mesh file and line instead).
        assert!(
            message.contains(&format!("{name}.toml")) || message.contains(".msh:"),
            "{name}: the message names no file:\n{message}"
        );
    }
}

#[test]
fn every_broken_case_file_is_listed() {
    let mut on_disk: Vec<String> = std::fs::read_dir(cases_dir().join("bad"))
        .expect("tests/data/cases/bad")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .map(|n| n.trim_end_matches(".toml").to_string())
        .collect();
    on_disk.sort();
    let mut listed: Vec<String> = EXPECTED.iter().map(|(n, _)| n.to_string()).collect();
    listed.sort();
    assert_eq!(on_disk, listed);
}

fn czfem_check(path: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_czfem"))
        .arg("check")
        .arg(path)
        .output()
        .unwrap_or_else(|e| panic!("cannot run czfem: {e}"))
}

#[test]
fn czfem_check_prints_the_message_and_fails() {
    for (name, fragments) in EXPECTED {
        let path = cases_dir().join("bad").join(format!("{name}.toml"));
        let out = czfem_check(&path);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{name}: `czfem check` succeeded");
        assert!(stderr.starts_with("error: "), "{name}: stderr = {stderr}");
        for f in *fragments {
            assert!(stderr.contains(f), "{name}: stderr lacks `{f}`:\n{stderr}");
        }
        assert!(
            out.stdout.is_empty(),
            "{name}: stdout = {:?}",
            String::from_utf8_lossy(&out.stdout)
        );
    }
}

#[test]
fn the_valid_original_passes_check() {
    let out = czfem_check(&cases_dir().join("good.toml"));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("ok — 4 triangles, 1 interfaces, 13 equations"),
        "{stdout}"
    );
}
