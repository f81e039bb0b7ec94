//! Meshing a Gmsh `.geo` file with the `gmsh` command-line program.
//!
//! The command is
//! `gmsh -nt 1 -setnumber General.AbortOnError 4 GEO -2 -format msh41 [-setnumber h H]
//! [-setnumber Mesh.RandomSeed S -setnumber Mesh.MeshSizeFactor F] -o OUT`.
//!
//! `h` is the element size parameter of our `.geo` files (m). `AbortOnError 4` makes gmsh exit with a
//! non-zero status on any error (without it a syntax error still "succeeds" with an empty mesh).
//!
//! **Seeds.** With Gmsh 4.15 `Mesh.RandomSeed` (and `Mesh.RandomFactor`) does not change the 2-D
//! Frontal-Delaunay, Delaunay or MeshAdapt meshes of our geometries at all: the output is byte-identical
//! for every seed. What does change the triangulation is the size: the frontal algorithm is chaotic, so a
//! size factor of 1 + δ with δ ~ 1e-4 already gives a different, equally valid mesh. A seed is therefore
//! mapped to `Mesh.MeshSizeFactor = 1 + δ(seed)` with δ ∈ [1e-4, 2e-3) drawn from a hash of the seed
//! ([`seed_size_factor`]): distinct seeds give distinct meshes, the same seed the same mesh, and the
//! nominal size changes by at most 0.2 %. δ is positive so that a curve whose length is an exact multiple
//! of h (the usual case) keeps its number of segments; a curve just above such a multiple may lose one.
//! `Mesh.RandomSeed` is passed as well, in case a later Gmsh uses it. Structured (transfinite) meshes,
//! such as `single_interface.geo`, do not depend on the seed. A `.geo` file that sets
//! `Mesh.MeshSizeFactor` itself overrides the seed.
//!
//! **Bounded work.** Before meshing, [`mesh_geo_limited`] checks that `h`, when given, is a parameter the
//! `.geo` uses (else `--size` would be silently ignored), has gmsh unroll the geometry (`-0`) and estimates
//! the triangle count as the bounding-box area over the area `√3/4 lc²` of an equilateral triangle of the
//! points' median characteristic length `lc` (the requested `h` when the points give none): an upper
//! estimate for convex shapes (the disc: 4/π of its count). Beyond [`GmshLimits::max_triangles`] the mesh is
//! refused before gmsh starts meshing. Every gmsh run is killed after [`GmshLimits::timeout_s`]; its
//! temporary folder is removed on every return (and by unwinding).

use super::msh::parse_msh;
use super::{Mesh, MeshError};
use std::io::Read;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Default bound on the estimated triangle count of a gmsh mesh (`[mesh] max_triangles`).
pub const DEFAULT_MAX_TRIANGLES: u64 = 4_000_000;
/// Default time limit of one gmsh run (s, `[mesh] gmsh_timeout`).
pub const DEFAULT_TIMEOUT_S: f64 = 600.0;
/// Largest gmsh log kept (bytes); the rest is read and dropped.
const MAX_LOG_BYTES: u64 = 1 << 20;

/// Bounds of one meshing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GmshLimits {
    /// Largest estimated triangle count.
    pub max_triangles: u64,
    /// Time limit of each gmsh process (s).
    pub timeout_s: f64,
}

impl Default for GmshLimits {
    fn default() -> Self {
        GmshLimits {
            max_triangles: DEFAULT_MAX_TRIANGLES,
            timeout_s: DEFAULT_TIMEOUT_S,
        }
    }
}

/// Name of the gmsh program looked up on `PATH`.
pub const GMSH: &str = "gmsh";

/// Number of trailing output lines quoted in [`MeshError::GmshFailed`].
const TAIL_LINES: usize = 15;

/// What a successful gmsh run reports.
#[derive(Clone, Debug)]
pub struct GmshRun {
    /// Standard output followed by standard error of gmsh.
    pub log: String,
    /// Wall-clock time of the gmsh process (s).
    pub seconds: f64,
}

impl GmshRun {
    /// The last `N nodes M elements` counts gmsh printed (all entities, physical or not), if any.
    pub fn reported_counts(&self) -> Option<(usize, usize)> {
        self.log.lines().rev().find_map(|line| {
            let f: Vec<&str> = line.split_whitespace().collect();
            match f[..] {
                ["Info", ":", n, "nodes", e, "elements"] => {
                    Some((n.parse().ok()?, e.parse().ok()?))
                }
                _ => None,
            }
        })
    }
}

/// The `Mesh.MeshSizeFactor` used for `seed`: 1 + δ with δ ∈ [1e-4, 2e-3) (see the module documentation).
pub fn seed_size_factor(seed: u64) -> f64 {
    // SplitMix64: a fixed, platform-independent hash.
    let mut z = seed.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^= z >> 31;
    let u = (z >> 11) as f64 / (1u64 << 53) as f64;
    1.0 + 1e-4 + 1.9e-3 * u
}

/// The version string printed by `gmsh --version` (e.g. `"4.15.2"`).
pub fn gmsh_version() -> Result<String, MeshError> {
    gmsh_version_with(GMSH)
}

/// [`gmsh_version`] for another program name or path.
pub fn gmsh_version_with(program: &str) -> Result<String, MeshError> {
    let out = Command::new(program)
        .arg("--version")
        .output()
        .map_err(|source| MeshError::GmshNotFound {
            program: program.to_string(),
            source,
        })?;
    let text = String::from_utf8_lossy(&out.stdout).trim().to_string();
    let text = if text.is_empty() {
        String::from_utf8_lossy(&out.stderr).trim().to_string()
    } else {
        text
    };
    if !out.status.success() || text.is_empty() {
        return Err(MeshError::GmshFailed {
            geo: "--version".into(),
            status: out.status.to_string(),
            output: tail(&text),
        });
    }
    Ok(text)
}

/// Meshes `geo` in 2-D into `out_msh` (MSH 4.1 ASCII). `size` sets the `.geo` parameter `h` (m); `seed`
/// selects a different but reproducible triangulation of the same nominal size.
pub fn run_gmsh(
    geo: &Path,
    size: Option<f64>,
    seed: Option<u64>,
    out_msh: &Path,
) -> Result<GmshRun, MeshError> {
    run_gmsh_with(GMSH, geo, size, seed, out_msh)
}

/// [`run_gmsh`] with another gmsh program name or path.
pub fn run_gmsh_with(
    program: &str,
    geo: &Path,
    size: Option<f64>,
    seed: Option<u64>,
    out_msh: &Path,
) -> Result<GmshRun, MeshError> {
    let limits = GmshLimits::default();
    run_gmsh_stage(program, geo, size, seed, out_msh, "-2", limits.timeout_s)
}

/// One gmsh run: `stage` is `-2` (mesh) or `-0` (unroll the geometry into `out`).
fn run_gmsh_stage(
    program: &str,
    geo: &Path,
    size: Option<f64>,
    seed: Option<u64>,
    out_msh: &Path,
    stage: &str,
    timeout_s: f64,
) -> Result<GmshRun, MeshError> {
    if let Some(h) = size {
        if !(h.is_finite() && h > 0.0) {
            return Err(MeshError::InvalidParameter {
                parameter: "mesh size h",
                value: h.to_string(),
                reason: "must be a positive length in m".to_string(),
            });
        }
    }
    if let Err(e) = crate::fsio::regular_input(geo) {
        return Err(MeshError::Io {
            path: geo.to_path_buf(),
            source: e.into_io(),
        });
    }
    let mut cmd = Command::new(program);
    cmd.args(["-nt", "1", "-setnumber", "General.AbortOnError", "4"])
        .arg(geo)
        .arg(stage);
    if stage == "-2" {
        cmd.args(["-format", "msh41"]);
    }
    if let Some(h) = size {
        cmd.args(["-setnumber", "h", &h.to_string()]);
    }
    if let Some(s) = seed {
        cmd.args([
            "-setnumber",
            "Mesh.RandomSeed",
            &(s % (1 << 31)).to_string(),
        ]);
        cmd.args([
            "-setnumber",
            "Mesh.MeshSizeFactor",
            &seed_size_factor(s).to_string(),
        ]);
    }
    cmd.arg("-o").arg(out_msh);
    let start = Instant::now();
    let (status, log) =
        run_bounded(&mut cmd, timeout_s).map_err(|source| MeshError::GmshNotFound {
            program: program.to_string(),
            source,
        })?;
    let seconds = start.elapsed().as_secs_f64();
    let failed = |status: String| MeshError::GmshFailed {
        geo: geo.to_path_buf(),
        status,
        output: tail(&log),
    };
    let Some(status) = status else {
        return Err(failed(format!(
            "killed after the time limit of {timeout_s} s; `[mesh] gmsh_timeout` sets it"
        )));
    };
    if !status.success() {
        return Err(failed(status.to_string()));
    }
    if log.lines().any(|l| l.starts_with("Error")) {
        return Err(failed("exit status 0, but it reported errors".to_string()));
    }
    if !out_msh.is_file() {
        return Err(failed(format!(
            "exit status 0, but {} was not written",
            out_msh.display()
        )));
    }
    Ok(GmshRun { log, seconds })
}

/// Runs `cmd` with its output captured (at most [`MAX_LOG_BYTES`] of each stream kept) and kills it after
/// `timeout_s`: the exit status (`None` when killed) and stdout followed by stderr. `Err` only when the
/// program cannot be started.
fn run_bounded(
    cmd: &mut Command,
    timeout_s: f64,
) -> std::io::Result<(Option<std::process::ExitStatus>, String)> {
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()?;
    let drain = |stream: Option<Box<dyn Read + Send>>| {
        std::thread::spawn(move || {
            let mut kept = Vec::new();
            if let Some(mut s) = stream {
                let _ = s.by_ref().take(MAX_LOG_BYTES).read_to_end(&mut kept);
                let _ = std::io::copy(&mut s, &mut std::io::sink());
            }
            String::from_utf8_lossy(&kept).into_owned()
        })
    };
    let out = drain(
        child
            .stdout
            .take()
            .map(|s| Box::new(s) as Box<dyn Read + Send>),
    );
    let err = drain(
        child
            .stderr
            .take()
            .map(|s| Box::new(s) as Box<dyn Read + Send>),
    );
    let deadline = Instant::now() + Duration::from_secs_f64(timeout_s.clamp(0.0, 1e9));
    let status = loop {
        if let Some(status) = child.try_wait()? {
            break Some(status);
        }
        if Instant::now() >= deadline {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut log = out.join().unwrap_or_default();
    log.push_str(&err.join().unwrap_or_default());
    Ok((status, log))
}

/// Meshes `geo` (see [`run_gmsh`]) in a temporary directory and reads the result, with the default
/// [`GmshLimits`].
pub fn mesh_geo(geo: &Path, size: Option<f64>, seed: Option<u64>) -> Result<Mesh, MeshError> {
    mesh_geo_limited(geo, size, seed, &GmshLimits::default())
}

/// [`mesh_geo`] within `limits` (see the module documentation).
pub fn mesh_geo_limited(
    geo: &Path,
    size: Option<f64>,
    seed: Option<u64>,
    limits: &GmshLimits,
) -> Result<Mesh, MeshError> {
    mesh_geo_in(GMSH, geo, size, seed, limits).map(|(mesh, _)| mesh)
}

/// [`mesh_geo`] with another gmsh program; also returns the run's log and time.
pub fn mesh_geo_with(
    program: &str,
    geo: &Path,
    size: Option<f64>,
    seed: Option<u64>,
) -> Result<(Mesh, GmshRun), MeshError> {
    mesh_geo_in(program, geo, size, seed, &GmshLimits::default())
}

fn mesh_geo_in(
    program: &str,
    geo: &Path,
    size: Option<f64>,
    seed: Option<u64>,
    limits: &GmshLimits,
) -> Result<(Mesh, GmshRun), MeshError> {
    let io = |e: crate::fsio::FileError| MeshError::Io {
        path: geo.to_path_buf(),
        source: e.into_io(),
    };
    let text = crate::fsio::read_text_bounded(geo, crate::fsio::MAX_TEXT_BYTES, "a .geo file")
        .map_err(io)?;
    if let Some(h) = size {
        if !uses_parameter(&text, "h") {
            return Err(MeshError::InvalidParameter {
                parameter: "mesh size h",
                value: h.to_string(),
                reason: format!(
                    "{} never uses a parameter `h`, so the size would be ignored; define the element \
                     size through `h` in the .geo (e.g. `If (!Exists(h)) h = 1e-3; EndIf`)",
                    geo.display()
                ),
            });
        }
    }
    // removed when it goes out of scope, on every return path
    let dir = tempfile::Builder::new()
        .prefix("czfem-gmsh-")
        .tempdir()
        .map_err(|source| MeshError::Io {
            path: std::env::temp_dir(),
            source,
        })?;
    // gmsh's log names the temporary folder, which is gone when the error is read
    let hide = |e: MeshError| match e {
        MeshError::GmshFailed {
            geo,
            status,
            output,
        } => MeshError::GmshFailed {
            geo,
            status,
            output: output.replace(
                &dir.path().display().to_string(),
                "<czfem's temporary folder>",
            ),
        },
        e => e,
    };
    let unrolled = dir.path().join("geometry.geo_unrolled");
    run_gmsh_stage(program, geo, size, seed, &unrolled, "-0", limits.timeout_s).map_err(hide)?;
    let geometry =
        crate::fsio::read_text_bounded(&unrolled, crate::fsio::MAX_MESH_BYTES, "a geometry")
            .unwrap_or_default();
    if let Some(n) = estimate_triangles(&geometry, size) {
        if n > limits.max_triangles as f64 {
            return Err(MeshError::InvalidParameter {
                parameter: "mesh size",
                value: size.map_or_else(|| "the .geo default".into(), |h| format!("{h:e} m")),
                reason: format!(
                    "{} would give about {n:.2e} triangles, more than the limit of {}; choose a larger \
                     size, or raise the limit with `--max-triangles N` (`[mesh] max_triangles`)",
                    geo.display(),
                    limits.max_triangles
                ),
            });
        }
    }
    let out = dir.path().join("mesh.msh");
    let run =
        run_gmsh_stage(program, geo, size, seed, &out, "-2", limits.timeout_s).map_err(hide)?;
    let origin = format!("the mesh gmsh made of {}", geo.display());
    let text =
        crate::fsio::read_bounded(&out, crate::fsio::MAX_MESH_BYTES, "a mesh file").map_err(io)?;
    match parse_msh(&String::from_utf8_lossy(&text), &origin) {
        Ok(mesh) => Ok((mesh, run)),
        // No physical group at all, or physical groups but none for the surfaces (then gmsh saves no
        // triangle): either way the fix is a `Physical Surface`.
        Err(MeshError::NoPhysicalSurface { .. } | MeshError::NoTriangles { .. }) => {
            Err(MeshError::GmshNoPhysicalGroups {
                geo: geo.to_path_buf(),
            })
        }
        Err(e) => Err(e),
    }
}

/// Whether the `.geo` text uses the identifier `name` outside comments and strings (an `Include`d file
/// cannot be checked: then it is assumed to).
pub fn uses_parameter(text: &str, name: &str) -> bool {
    let mut code = String::with_capacity(text.len());
    let mut rest = text;
    while !rest.is_empty() {
        if let Some(r) = rest.strip_prefix("//") {
            rest = r.find('\n').map_or("", |i| &r[i..]);
        } else if let Some(r) = rest.strip_prefix("/*") {
            rest = r.find("*/").map_or("", |i| &r[i + 2..]);
        } else if let Some(r) = rest.strip_prefix('"') {
            code.push_str(" \"\" ");
            rest = r.find('"').map_or("", |i| &r[i + 1..]);
        } else {
            let c = rest.chars().next().unwrap_or(' ');
            code.push(c);
            rest = &rest[c.len_utf8()..];
        }
    }
    let mut words = code.split(|c: char| !(c.is_alphanumeric() || c == '_'));
    words.any(|w| w == name || w == "Include")
}

/// Estimated triangle count of an unrolled geometry (`gmsh -0`): bounding-box area over `√3/4 lc²`, `lc`
/// the median point size (or `size`). `None` when no size is known or the box is degenerate.
pub fn estimate_triangles(unrolled: &str, size: Option<f64>) -> Option<f64> {
    let mut vars = std::collections::HashMap::new();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    let mut sizes = Vec::new();
    for line in unrolled.lines() {
        let line = line.trim().trim_end_matches(';');
        if let Some(body) = line.strip_prefix("Point(") {
            let Some(inner) = body.split_once('{').and_then(|(_, b)| b.split_once('}')) else {
                continue;
            };
            let f: Vec<&str> = inner.0.split(',').map(str::trim).collect();
            let num = |t: &str| t.parse::<f64>().ok().or_else(|| vars.get(t).copied());
            let (Some(x), Some(y)) = (
                f.first().and_then(|t| num(t)),
                f.get(1).and_then(|t| num(t)),
            ) else {
                continue;
            };
            for (c, v) in [x, y].into_iter().enumerate() {
                lo[c] = lo[c].min(v);
                hi[c] = hi[c].max(v);
            }
            if let Some(lc) = f.get(3).and_then(|t| num(t)).filter(|v| *v > 0.0) {
                sizes.push(lc);
            }
        } else if let Some((k, v)) = line.split_once('=') {
            if let Ok(v) = v.trim().parse::<f64>() {
                vars.insert(k.trim().to_string(), v);
            }
        }
    }
    // a point without a size gets gmsh's 1e22: sizes beyond the geometry's extent are none
    let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]);
    sizes.retain(|&lc| lc <= extent);
    sizes.sort_by(f64::total_cmp);
    let lc = sizes.get(sizes.len() / 2).copied().or(size)?;
    let area = (hi[0] - lo[0]) * (hi[1] - lo[1]);
    (area.is_finite() && area > 0.0 && lc > 0.0).then(|| area / (3f64.sqrt() / 4.0 * lc * lc))
}

/// The last [`TAIL_LINES`] non-empty lines of `log`.
fn tail(log: &str) -> String {
    let lines: Vec<&str> = log.lines().filter(|l| !l.trim().is_empty()).collect();
    let from = lines.len().saturating_sub(TAIL_LINES);
    lines.get(from..).unwrap_or(&[]).join("\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_factor_is_in_range_and_distinct() {
        let f: Vec<f64> = (0..1000).map(seed_size_factor).collect();
        for &x in &f {
            assert!((1.0 + 1e-4..1.0 + 2e-3).contains(&x), "{x}");
        }
        let mut sorted = f.clone();
        sorted.sort_by(f64::total_cmp);
        sorted.dedup();
        assert_eq!(sorted.len(), f.len());
        assert_eq!(seed_size_factor(7), seed_size_factor(7));
    }

    #[test]
    fn tail_keeps_last_lines() {
        let log: String = (1..=40).map(|i| format!("line {i}\n\n")).collect();
        let t = tail(&log);
        assert_eq!(t.lines().count(), TAIL_LINES);
        assert!(t.starts_with("line 26"));
        assert!(t.ends_with("line 40"));
    }

    #[test]
    fn parameter_use_ignores_comments_and_strings() {
        assert!(uses_parameter("Point(1) = {0, 0, 0, h};", "h"));
        assert!(!uses_parameter(
            "// h\n/* h */ Printf(\"h\"); hh = 1; Point(1) = {0,0,0,lc};",
            "h"
        ));
        assert!(uses_parameter("Include \"other.geo\";", "h"));
    }

    #[test]
    fn triangle_estimate_of_a_square() {
        let g = "cl__1 = 0.1;\nPoint(1) = {0, 0, 0, cl__1};\nPoint(2) = {1, 1, 0, cl__1};\n";
        let n = estimate_triangles(g, None).unwrap();
        assert!(
            (n - 1.0 / (3f64.sqrt() / 4.0 * 0.01)).abs() < 1e-9 * n,
            "{n}"
        );
        let bare = "cl__1 = 1e+22;\nPoint(1) = {0, 0, 0, cl__1};\nPoint(2) = {2, 1, 0};\n";
        assert_eq!(estimate_triangles(bare, None), None);
        assert!(estimate_triangles(bare, Some(0.5)).unwrap() > 18.0);
    }

    #[test]
    fn reported_counts_parse_gmsh_log() {
        let run = GmshRun {
            log: "Info    : 120 nodes 127 elements\nInfo    : 996 nodes 1997 elements\nInfo    : Done\n".into(),
            seconds: 0.0,
        };
        assert_eq!(run.reported_counts(), Some((996, 1997)));
    }
}
