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

use super::{read_msh, Mesh, MeshError};
use std::path::Path;
use std::process::Command;
use std::time::Instant;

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
    if let Some(h) = size {
        if !(h.is_finite() && h > 0.0) {
            return Err(MeshError::InvalidParameter {
                parameter: "mesh size h",
                value: h.to_string(),
                reason: "must be a positive length in m".to_string(),
            });
        }
    }
    if let Err(source) = std::fs::metadata(geo) {
        return Err(MeshError::Io {
            path: geo.to_path_buf(),
            source,
        });
    }
    let mut cmd = Command::new(program);
    cmd.args(["-nt", "1", "-setnumber", "General.AbortOnError", "4"])
        .arg(geo)
        .args(["-2", "-format", "msh41"]);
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
    let out = cmd.output().map_err(|source| MeshError::GmshNotFound {
        program: program.to_string(),
        source,
    })?;
    let seconds = start.elapsed().as_secs_f64();
    let mut log = String::from_utf8_lossy(&out.stdout).into_owned();
    log.push_str(&String::from_utf8_lossy(&out.stderr));
    let failed = |status: String| MeshError::GmshFailed {
        geo: geo.to_path_buf(),
        status,
        output: tail(&log),
    };
    if !out.status.success() {
        return Err(failed(out.status.to_string()));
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

/// Meshes `geo` (see [`run_gmsh`]) in a temporary directory and reads the result.
pub fn mesh_geo(geo: &Path, size: Option<f64>, seed: Option<u64>) -> Result<Mesh, MeshError> {
    mesh_geo_with(GMSH, geo, size, seed).map(|(mesh, _)| mesh)
}

/// [`mesh_geo`] with another gmsh program; also returns the run's log and time.
pub fn mesh_geo_with(
    program: &str,
    geo: &Path,
    size: Option<f64>,
    seed: Option<u64>,
) -> Result<(Mesh, GmshRun), MeshError> {
    let dir = tempfile::Builder::new()
        .prefix("czfem-gmsh-")
        .tempdir()
        .map_err(|source| MeshError::Io {
            path: std::env::temp_dir(),
            source,
        })?;
    let out = dir.path().join("mesh.msh");
    let run = run_gmsh_with(program, geo, size, seed, &out)?;
    match read_msh(&out) {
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
    fn reported_counts_parse_gmsh_log() {
        let run = GmshRun {
            log: "Info    : 120 nodes 127 elements\nInfo    : 996 nodes 1997 elements\nInfo    : Done\n".into(),
            seconds: 0.0,
        };
        assert_eq!(run.reported_counts(), Some((996, 1997)));
    }
}
