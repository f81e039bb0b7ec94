//! Hostile and careless inputs (issue classes: unbounded reads, absurd sizes, gmsh without a time limit,
//! unchecked names, writes over special files, meaningless values, misleading messages). Each test fails on
//! a czfem that lacks the bound or check it names; none needs more than a few seconds.

use czfem::case::Case;
use czfem::mesh::gmsh::{mesh_geo_limited, GmshLimits};
use czfem::mesh::MeshError;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn czfem(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_czfem"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run czfem")
}

/// The `error:` line of a failed command (asserts the failure).
fn error_of(out: &Output) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "expected a failure, got {stderr}");
    assert!(stderr.starts_with("error: "), "{stderr}");
    stderr
}

/// The mode-I verification case, its mesh path made absolute, with `edit` applied to the text.
fn mode_i(edit: impl Fn(String) -> String) -> String {
    let text = std::fs::read_to_string(root().join("cases/verification/mode_i.toml")).unwrap();
    let text = text.replace(
        "\"../../meshes/",
        &format!("\"{}/meshes/", root().display()),
    );
    edit(text)
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn mkfifo(path: &Path) {
    let ok = Command::new("mkfifo").arg(path).status().unwrap();
    assert!(ok.success(), "mkfifo is needed for this test");
}

#[test]
fn special_and_oversized_inputs_are_refused_not_read() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let e = error_of(&czfem(&["check", "/dev/zero"], d));
    assert!(e.contains("a character device, not a regular file"), "{e}");
    // a FIFO would block a reader forever
    mkfifo(&d.join("fifo.toml"));
    let e = error_of(&czfem(&["check", "fifo.toml"], d));
    assert!(e.contains("a FIFO"), "{e}");
    // a .msh that is a symlink to /dev/zero
    std::os::unix::fs::symlink("/dev/zero", d.join("zero.msh")).unwrap();
    write(
        d,
        "z.toml",
        &mode_i(|t| t.replace("file = \"", "file = \"zero.msh\" #")),
    );
    let e = error_of(&czfem(&["check", "z.toml"], d));
    assert!(e.contains("zero.msh is a character device"), "{e}");
    // sparse files larger than the bounds: refused from their size, not read
    let big = std::fs::File::create(d.join("big.toml")).unwrap();
    big.set_len(czfem::fsio::MAX_TEXT_BYTES + 1).unwrap();
    let e = error_of(&czfem(&["check", "big.toml"], d));
    assert!(e.contains("bytes accepted for a case file"), "{e}");
    let big = std::fs::File::create(d.join("big.msh")).unwrap();
    big.set_len(czfem::fsio::MAX_MESH_BYTES + 1).unwrap();
    let e = czfem::mesh::read_msh(&d.join("big.msh")).unwrap_err();
    assert!(
        e.to_string().contains("bytes accepted for a mesh file"),
        "{e}"
    );
}

#[test]
fn a_symlink_loop_is_not_reported_missing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::os::unix::fs::symlink("b.msh", d.join("a.msh")).unwrap();
    std::os::unix::fs::symlink("a.msh", d.join("b.msh")).unwrap();
    write(
        d,
        "l.toml",
        &mode_i(|t| t.replace("file = \"", "file = \"a.msh\" #")),
    );
    let e = error_of(&czfem(&["check", "l.toml"], d));
    assert!(
        e.contains("symbolic links") && !e.contains("does not exist"),
        "{e}"
    );
    let e = error_of(&czfem(&["check", "missing.toml"], d));
    assert_eq!(
        e.matches("o such file").count(),
        1,
        "OS error printed once: {e}"
    );
}

#[test]
fn a_case_name_must_be_a_plain_file_name() {
    // an absolute name, built at run time: this machine's temporary folder
    let absolute = std::env::temp_dir().join("abs").display().to_string();
    for bad in [
        "../../escaped_out",
        absolute.as_str(),
        "..",
        ".",
        "a/b",
        "",
        "a\\\\b",
    ] {
        let text = mode_i(|t| {
            t.replace(
                "name = \"verification_mode_i\"",
                &format!("name = \"{bad}\""),
            )
        });
        let e = Case::parse(&text, Path::new("c.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("`name`"), "{bad}: {e}");
    }
    // the file stem is the default name: `..toml` has the stem `.`
    let text = mode_i(|t| t.replace("name = \"verification_mode_i\"", ""));
    let e = Case::parse(&text, Path::new("dir/..toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("`name`"), "{e}");
    assert!(Case::parse(&text, Path::new("dir/ok.toml")).is_ok());
}

#[test]
fn meaningless_values_are_refused() {
    let cases: &[(&str, &str, &str)] = &[
        (
            "[report]\nspecimen_width = 0.0\n",
            "report.specimen_width",
            "",
        ),
        (
            "[report]\nspecimen_width = -1.0\n",
            "report.specimen_width",
            "",
        ),
        (
            "[report]\nspecimen_width = nan\n",
            "report.specimen_width",
            "",
        ),
        (
            "[report]\nspecimen_height = inf\n",
            "report.specimen_height",
            "",
        ),
        ("", "phi_deg", "phi_deg = 1e-9"),
        ("", "phi_deg", "phi_deg = 1e-6"),
    ];
    // `relaxed_equilibria` marks the end of a relaxation: refused without relaxation steps, taken with them
    let control =
        |extra: &str| mode_i(|t| t.replace("[control]\n", &format!("[control]\n{extra}\n")));
    let e = Case::parse(&control("relaxed_equilibria = true"), Path::new("c.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("control.relaxed_equilibria") && e.contains("relaxation = true"),
        "{e}"
    );
    let e = Case::parse(
        &control("relaxation = true\nrelaxation_tolerance = 1e-3"),
        Path::new("c.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("control.relaxation_tolerance"), "{e}");
    // chord corrections: a contraction in [0, 1)
    for bad in ["-0.1", "1.0", "nan"] {
        let e = Case::parse(
            &control(&format!("chord_contraction = {bad}")),
            Path::new("c.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("control.chord_contraction"), "{bad}: {e}");
    }
    Case::parse(&control("chord_contraction = 0.5"), Path::new("c.toml")).unwrap();
    Case::parse(
        &control("relaxed_equilibria = true\nrelaxation = true\nrelease_held = true\nrelaxation_tolerance = 1e-6"),
        Path::new("c.toml"),
    )
    .unwrap();
    for (append, key, phi) in cases {
        let text = mode_i(|t| {
            let t = if phi.is_empty() {
                t
            } else {
                t.replace("phi_deg = 35", phi)
            };
            format!("{t}\n{append}")
        });
        let e = Case::parse(&text, Path::new("c.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains(key), "{append}{phi}: {e}");
    }
    // just above the bound of docs/case_reference.md (tan φ ≥ 1e-10 · c0 / (1e-3 σt0) = 3e-7)
    let text = mode_i(|t| t.replace("phi_deg = 35", "phi_deg = 2e-5"));
    Case::parse(&text, Path::new("c.toml")).unwrap();
}

#[test]
fn absurd_mesh_sizes_are_refused_before_meshing() {
    let disc = root().join("meshes/brazilian_disc.geo");
    let e = mesh_geo_limited(&disc, Some(1e-7), None, &GmshLimits::default()).unwrap_err();
    assert!(matches!(e, MeshError::InvalidParameter { .. }), "{e}");
    assert!(e.to_string().contains("--max-triangles"), "{e}");
    // the limit is the user's: a small one refuses a small mesh, the default accepts it
    let square = root().join("meshes/single_interface.geo");
    let tight = GmshLimits {
        max_triangles: 10,
        ..GmshLimits::default()
    };
    let e = mesh_geo_limited(&square, Some(0.25), None, &tight).unwrap_err();
    assert!(e.to_string().contains("triangles"), "{e}");
    let m = mesh_geo_limited(&square, Some(0.25), None, &GmshLimits::default()).unwrap();
    assert_eq!(m.triangles.len(), 64);
}

#[test]
fn size_for_a_geo_without_h_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root().join("meshes/single_interface.geo")).unwrap();
    let renamed = text
        .replace("Exists(h)", "Exists(hh)")
        .replace("h = 1;", "hh = 1;")
        .replace("1 / h", "1 / hh");
    let geo = write(dir.path(), "noh.geo", &renamed);
    let e = mesh_geo_limited(&geo, Some(0.5), None, &GmshLimits::default()).unwrap_err();
    assert!(e.to_string().contains("never uses a parameter `h`"), "{e}");
    mesh_geo_limited(&geo, None, None, &GmshLimits::default()).unwrap();
}

#[test]
fn an_endless_geo_is_stopped_and_its_temporary_folder_removed() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let tmp = d.join("tmp");
    std::fs::create_dir(&tmp).unwrap();
    write(
        d,
        "loop.geo",
        "x = 0;\nFor i In {1:1e15}\n  x = x + 1;\nEndFor\n",
    );
    let case = "[mesh]\nfile = \"loop.geo\"\ngmsh_timeout = 1.0\n[materials.r]\nyoung = 1e9\n\
                poisson = 0.2\n[regions]\nrock = \"r\"\n";
    write(d, "loop.toml", case);
    let out = Command::new(env!("CARGO_BIN_EXE_czfem"))
        .args(["check", "loop.toml"])
        .current_dir(d)
        .env("TMPDIR", &tmp)
        .output()
        .unwrap();
    let e = error_of(&out);
    assert!(e.contains("time limit of 1 s"), "{e}");
    assert!(
        !e.contains("czfem-gmsh-"),
        "names a deleted temporary folder: {e}"
    );
    let left: Vec<_> = std::fs::read_dir(&tmp).unwrap().collect();
    assert!(left.is_empty(), "temporary folder left: {left:?}");
}

#[test]
fn law_path_never_replaces_a_special_file_or_its_input() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write(d, "c.toml", &mode_i(|t| t));
    write(d, "p.csv", "u_n,u_s,substeps\n1e-6,0,10\n");
    mkfifo(&d.join("fifo.csv"));
    let e = error_of(&czfem(
        &["law-path", "c.toml", "p.csv", "--out", "fifo.csv"],
        d,
    ));
    assert!(e.contains("a FIFO"), "{e}");
    let meta = std::fs::symlink_metadata(d.join("fifo.csv")).unwrap();
    assert!(std::os::unix::fs::FileTypeExt::is_fifo(&meta.file_type()));
    let e = error_of(&czfem(
        &["law-path", "c.toml", "p.csv", "--out", "p.csv"],
        d,
    ));
    assert!(e.contains("would overwrite the path CSV"), "{e}");
    assert_eq!(
        std::fs::read_to_string(d.join("p.csv")).unwrap(),
        "u_n,u_s,substeps\n1e-6,0,10\n"
    );
    // a count that cannot be allocated is refused from the file, before any work
    write(d, "huge.csv", "u_n,u_s,substeps\n1e-6,0,1000000000000\n");
    let e = error_of(&czfem(
        &["law-path", "c.toml", "huge.csv", "--out", "o.csv"],
        d,
    ));
    assert!(e.contains("huge.csv:2: the path reaches"), "{e}");
    let out = czfem(&["law-path", "c.toml", "p.csv", "--out", "o.csv"], d);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn messages_name_the_command_and_no_debug_dump() {
    let dir = tempfile::tempdir().unwrap();
    let e = error_of(&czfem(&["bench", "--sizes", "x"], dir.path()));
    assert!(
        e.starts_with("error: bench:") && !e.contains("converge"),
        "{e}"
    );
}
