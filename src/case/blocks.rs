//! The `[blocks]` table of a case: the block structure's type, mean block diameter, seed, regularity and the
//! per-block heterogeneity, with its validation.

use super::HeterogeneitySpec;
use serde::{Deserialize, Serialize};

/// Kind of block structure.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum BlockKind {
    /// Voronoi cells of seeded points (Poisson-disk, then Lloyd-relaxed towards a centroidal tessellation).
    Voronoi,
    /// Delaunay triangles of the block size (UDEC's Trigon layout), from gmsh's triangulation of the specimen,
    /// their vertices moved by a seeded jitter.
    Trigon,
}

/// `type = "voronoi" | "trigon"`, with a message naming both on anything else.
impl<'de> Deserialize<'de> for BlockKind {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let s = String::deserialize(deserializer)?;
        match s.as_str() {
            "voronoi" => Ok(BlockKind::Voronoi),
            "trigon" => Ok(BlockKind::Trigon),
            other => Err(serde::de::Error::custom(format!(
                "unknown block type \"{other}\": expected \"voronoi\" or \"trigon\""
            ))),
        }
    }
}

/// `[blocks]`: a block structure independent of the finite element mesh. Interfaces go on block boundaries
/// (the physical curve [`BLOCK_CURVE`]); each block is meshed with triangles of size h ≤ `size`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BlocksSpec {
    #[serde(rename = "type")]
    pub kind: BlockKind,
    /// Mean block diameter d (m): the diameter of the circle of the mean block area, `π d² / 4`.
    pub size: f64,
    /// Seed of the block structure (independent of the mesh seed `--seed`).
    #[serde(default)]
    pub seed: u64,
    /// Voronoi only: Lloyd iterations applied to the Poisson-disk seeds (the regularity: 0 keeps the
    /// Poisson-disk cells, 10–30 give a nearly centroidal tessellation).
    #[serde(default = "default_lloyd")]
    pub lloyd_iterations: usize,
    /// Voronoi: block edges shorter than `min_edge · size` are collapsed to their midpoint, and block
    /// vertices closer than that to the specimen boundary are moved out of it (so no block edge, and no
    /// interface segment, is shorter than about this length). Trigon: the jitter keeps no move that leaves a
    /// block triangle with an altitude below `min_edge · size`.
    #[serde(default = "default_min_edge")]
    pub min_edge: f64,
    /// Trigon only: the seeded jitter of the triangulation's vertices, as a fraction of `size` (the radius
    /// of the disc an interior vertex moves in; vertices on straight stretches of the outline slide along
    /// it by up to as much). Absent: [`DEFAULT_JITTER`]; 0 keeps gmsh's triangulation as it is. Voronoi:
    /// absent or 0 only.
    #[serde(default)]
    pub jitter: Option<f64>,
    /// E of every block multiplied by one seeded lognormal factor of mean 1 (all triangles of a block share
    /// it).
    #[serde(default)]
    pub young_heterogeneity: Option<HeterogeneitySpec>,
    /// σt0 and c0 of every block-boundary segment (a block edge between two junctions) multiplied by one
    /// seeded lognormal factor of mean 1 (all interfaces of a segment share it).
    #[serde(default)]
    pub strength_heterogeneity: Option<HeterogeneitySpec>,
}

/// Name of the physical curve of the block boundaries in a block mesh.
pub const BLOCK_CURVE: &str = "block_boundaries";

fn default_lloyd() -> usize {
    20
}

fn default_min_edge() -> f64 {
    0.15
}

/// The Trigon jitter when `jitter` is not given (a fraction of `size`).
pub const DEFAULT_JITTER: f64 = 0.3;

/// Largest accepted `jitter`: half the block size, under half the altitude (≈ 1.17 d) of an equilateral
/// triangle of the mean block area, so a vertex moves less than half way to the opposite side of its block.
pub const MAX_JITTER: f64 = 0.5;

/// Largest accepted `min_edge`: beyond it collapsing edges would merge whole blocks.
pub const MAX_MIN_EDGE: f64 = 0.4;

impl BlocksSpec {
    /// The jitter of the Trigon vertices as a fraction of `size` (0 for Voronoi).
    pub fn trigon_jitter(&self) -> f64 {
        match self.kind {
            BlockKind::Trigon => self.jitter.unwrap_or(DEFAULT_JITTER),
            BlockKind::Voronoi => 0.0,
        }
    }

    /// Checks the values that do not need the specimen; `Err((key, message))` names the offending key.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let err = |k: &str, m: String| Err((format!("blocks.{k}"), m));
        if !(self.size.is_finite() && self.size > 0.0) {
            return err(
                "size",
                format!("must be a positive block diameter (m), got {}", self.size),
            );
        }
        if !(self.min_edge.is_finite() && (0.0..=MAX_MIN_EDGE).contains(&self.min_edge)) {
            return err(
                "min_edge",
                format!(
                    "must lie in [0, {MAX_MIN_EDGE}] (a fraction of `size`), got {}",
                    self.min_edge
                ),
            );
        }
        if let Some(j) = self.jitter {
            if !(j.is_finite() && (0.0..=MAX_JITTER).contains(&j)) {
                return err(
                    "jitter",
                    format!("must lie in [0, {MAX_JITTER}] (a fraction of `size`), got {j}"),
                );
            }
            if self.kind == BlockKind::Voronoi && j != 0.0 {
                return err(
                    "jitter",
                    format!(
                        "applies to type = \"trigon\" only (Voronoi: 0 or absent), got {j}; the \
                         Voronoi regularity is `lloyd_iterations`"
                    ),
                );
            }
        }
        if self.lloyd_iterations > 1000 {
            return err(
                "lloyd_iterations",
                format!("at most 1000, got {}", self.lloyd_iterations),
            );
        }
        if self.kind == BlockKind::Trigon && (self.lloyd_iterations != default_lloyd()) {
            return err(
                "lloyd_iterations",
                "applies to type = \"voronoi\" only".to_string(),
            );
        }
        for (k, h) in [
            ("young_heterogeneity", self.young_heterogeneity),
            ("strength_heterogeneity", self.strength_heterogeneity),
        ] {
            if let Some(h) = h {
                if !(h.cov.is_finite() && (0.0..=2.0).contains(&h.cov)) {
                    return err(
                        &format!("{k}.cov"),
                        format!("must lie in [0, 2], got {}", h.cov),
                    );
                }
            }
        }
        Ok(())
    }
}
