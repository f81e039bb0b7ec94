//! A prismatic bar in uniaxial tension in series with one cohesive crack (and optionally `m` elastic
//! interfaces): the closed-form load–displacement curve, its snap-back, and a distance to it.
//!
//! Bar: length `L` (m), cross-section `A` (m²), Young's modulus `E` (Pa), uniform stress `σ` (Pa).
//! Crack (Mode I envelope of the GBK law, docs/cohesive_law.md): normal stiffness `k_n` (Pa/m), strength `σt0` (Pa), fracture energy
//! `GfI` (J/m²), softening `σt(κ)` linear / bilinear / exponential (docs/cohesive_law.md, "Equations in brief"). Before the peak the
//! crack opens elastically, `g = σ/k_n`; after it `σ = σt(κ)` and `g = σ/k_n + κ` with `κ` the inelastic
//! opening. The `m` extra interfaces of stiffness `k_e` (Pa/m) stay elastic (artificial compliance).
//!
//! End displacement `u = σ L/E + m σ/k_e + g = C σ + κ` with the series compliance
//! `C = L/E + m/k_e + 1/k_n` (m/Pa); end force `F = σ A` (N).
//!
//! **Snap-back.** On the softening branch `du/dκ = 1 + C σt′(κ)`, so the curve turns back (u decreases) iff
//! `C·s > 1` with `s = max |σt′|` the steepest softening slope: `s = σt0²/(2GfI)` (linear),
//! `(5/3)·σt0²/(2GfI)` (bilinear, first segment), `2·σt0²/(2GfI)` (exponential, at the peak). For linear
//! softening this reads `L/E + m/k_e > 2GfI/σt0² − 1/k_n`.

use crate::case::Case;
use crate::law::softening::Softening;
use crate::law::spec::StiffnessSpec;
use crate::model::Model;
use thiserror::Error;

/// Stress `σ/σt0` at which the traced exponential curve stops (the law reaches zero only asymptotically).
pub const EXPONENTIAL_TAIL: f64 = 1e-6;

/// Shape of the tensile softening curve `σt(κ)` (area `GfI`), as in [`crate::law::softening`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SofteningShape {
    /// `σt0 (1 − κ/w)`, `w = 2 GfI/σt0`.
    Linear,
    /// Petersson: `(0, σt0)` → `(0.8 GfI/σt0, σt0/3)` → `(3.6 GfI/σt0, 0)`.
    Bilinear,
    /// `σt0 exp(−σt0 κ/GfI)`.
    Exponential,
}

impl From<Softening> for SofteningShape {
    fn from(s: Softening) -> Self {
        match s {
            Softening::Linear => Self::Linear,
            Softening::Bilinear => Self::Bilinear,
            Softening::Exponential => Self::Exponential,
        }
    }
}

impl SofteningShape {
    /// Softening value `f(κ)` (Pa) of a curve with initial value `f0` (Pa) and area `g` (J/m²).
    fn value(self, f0: f64, g: f64, kappa: f64) -> f64 {
        let kappa = kappa.max(0.0);
        match self {
            Self::Linear => (f0 * (1.0 - kappa * f0 / (2.0 * g))).max(0.0),
            Self::Bilinear => {
                let (k1, k2) = (0.8 * g / f0, 3.6 * g / f0);
                if kappa <= k1 {
                    f0 - (2.0 * f0 / 3.0) * kappa / k1
                } else if kappa < k2 {
                    (f0 / 3.0) * (k2 - kappa) / (k2 - k1)
                } else {
                    0.0
                }
            }
            Self::Exponential => f0 * (-f0 * kappa / g).exp(),
        }
    }

    /// Slope `f′(κ)` (Pa/m), the right derivative at kinks.
    fn slope(self, f0: f64, g: f64, kappa: f64) -> f64 {
        let kappa = kappa.max(0.0);
        match self {
            Self::Linear => {
                if kappa < 2.0 * g / f0 {
                    -f0 * f0 / (2.0 * g)
                } else {
                    0.0
                }
            }
            Self::Bilinear => {
                let (k1, k2) = (0.8 * g / f0, 3.6 * g / f0);
                if kappa < k1 {
                    -(2.0 * f0 / 3.0) / k1
                } else if kappa < k2 {
                    -(f0 / 3.0) / (k2 - k1)
                } else {
                    0.0
                }
            }
            Self::Exponential => -f0 * f0 / g * (-f0 * kappa / g).exp(),
        }
    }

    /// Steepest slope `max |f′|` in units of `f0²/(2g)`: 1, 5/3, 2.
    fn steepest(self) -> f64 {
        match self {
            Self::Linear => 1.0,
            Self::Bilinear => 5.0 / 3.0,
            Self::Exponential => 2.0,
        }
    }

    /// Opening `κ` at which the curve reaches zero (None: only asymptotically).
    fn end(self, f0: f64, g: f64) -> Option<f64> {
        match self {
            Self::Linear => Some(2.0 * g / f0),
            Self::Bilinear => Some(3.6 * g / f0),
            Self::Exponential => None,
        }
    }

    /// Kinks and end of a piecewise linear curve, in increasing `κ` (empty for the exponential).
    fn vertices(self, f0: f64, g: f64) -> Vec<f64> {
        match self {
            Self::Linear => vec![2.0 * g / f0],
            Self::Bilinear => vec![0.8 * g / f0, 3.6 * g / f0],
            Self::Exponential => Vec::new(),
        }
    }
}

/// Invalid bar parameters.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum BarError {
    /// A parameter is not finite or outside its admissible range.
    #[error("cohesive bar: parameter `{name}` = {value} is invalid: {reason}")]
    InvalidParameter {
        name: &'static str,
        value: f64,
        reason: &'static str,
    },
    /// The case is not a bar case ([`CohesiveBar::of_case`]).
    #[error("not a bar case: {0}")]
    NotABar(&'static str),
}

/// Input of [`CohesiveBar::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BarParams {
    /// Bar length `L` (m).
    pub length: f64,
    /// Cross-section area `A` (m²).
    pub area: f64,
    /// Young's modulus `E` (Pa).
    pub youngs_modulus: f64,
    /// Normal stiffness `k_n` of the cohesive crack (Pa/m).
    pub normal_stiffness: f64,
    /// Tensile strength `σt0` (Pa).
    pub tensile_strength: f64,
    /// Mode-I fracture energy `GfI` (J/m²).
    pub fracture_energy: f64,
    /// Shape of `σt(κ)`.
    pub softening: SofteningShape,
    /// Number `m` of further elastic interfaces in series.
    pub elastic_interfaces: usize,
    /// Their normal stiffness `k_e` (Pa/m); ignored when `elastic_interfaces == 0`.
    pub elastic_stiffness: f64,
}

/// The bar with one cohesive crack; see the module documentation for the equations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CohesiveBar {
    p: BarParams,
}

fn positive(name: &'static str, value: f64) -> Result<(), BarError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(BarError::InvalidParameter {
            name,
            value,
            reason: "must be finite and > 0",
        })
    }
}

/// Euclidean distance from `p` to the segment `a`–`b`.
fn segment_distance(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let s = if len2 > 0.0 {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p.0 - a.0 - s * dx).hypot(p.1 - a.1 - s * dy)
}

impl CohesiveBar {
    /// Validates the parameters: all lengths, moduli, stiffnesses, strength and energy finite and > 0
    /// (`k_e` only when `m > 0`).
    /// The closed-form bar of a bar case (`cases/bar_snapback.toml`, `cases/bar_no_snapback.toml`): length
    /// and height from the bounding box of the mesh, area = height × thickness, and E, σt0, GfI, the explicit
    /// k_n and the softening of the material `rock`. Errors if the case is not such a bar: no `rock` with a
    /// cohesive law, k_n not given explicitly, or ν ≠ 0 (uniaxial stress needs ν = 0).
    pub fn of_case(case: &Case, model: &Model) -> Result<Self, BarError> {
        let rock = case
            .materials
            .get("rock")
            .ok_or(BarError::NotABar("no material `rock`"))?;
        let law = rock
            .cohesive
            .as_ref()
            .ok_or(BarError::NotABar("`rock` has no cohesive law"))?;
        let StiffnessSpec::Explicit { kn, .. } = law.stiffness else {
            return Err(BarError::NotABar(
                "the interface stiffness k_n is not given explicitly",
            ));
        };
        if rock.poisson != 0.0 {
            return Err(BarError::NotABar("uniaxial stress needs ν = 0"));
        }
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for x in &model.mesh.coords {
            for c in 0..2 {
                lo[c] = lo[c].min(x[c]);
                hi[c] = hi[c].max(x[c]);
            }
        }
        Self::new(BarParams {
            length: hi[0] - lo[0],
            area: (hi[1] - lo[1]) * case.analysis.thickness,
            youngs_modulus: rock.young,
            normal_stiffness: kn,
            tensile_strength: law.sigma_t0,
            fracture_energy: law.gf_i,
            softening: law.softening.into(),
            elastic_interfaces: 0,
            elastic_stiffness: 0.0,
        })
    }

    pub fn new(p: BarParams) -> Result<Self, BarError> {
        positive("length", p.length)?;
        positive("area", p.area)?;
        positive("youngs_modulus", p.youngs_modulus)?;
        positive("normal_stiffness", p.normal_stiffness)?;
        positive("tensile_strength", p.tensile_strength)?;
        positive("fracture_energy", p.fracture_energy)?;
        if p.elastic_interfaces > 0 {
            positive("elastic_stiffness", p.elastic_stiffness)?;
        }
        Ok(Self { p })
    }

    /// The parameters.
    pub fn params(&self) -> &BarParams {
        &self.p
    }

    /// Series compliance `C = L/E + m/k_e + 1/k_n` (m/Pa): `u = C σ + κ`.
    pub fn compliance(&self) -> f64 {
        let p = &self.p;
        let extra = if p.elastic_interfaces > 0 {
            p.elastic_interfaces as f64 / p.elastic_stiffness
        } else {
            0.0
        };
        p.length / p.youngs_modulus + extra + 1.0 / p.normal_stiffness
    }

    /// Current tensile strength `σt(κ)` (Pa) at inelastic opening `κ` (m).
    pub fn strength(&self, kappa: f64) -> f64 {
        let p = &self.p;
        p.softening
            .value(p.tensile_strength, p.fracture_energy, kappa)
    }

    /// End displacement `u = C σ + κ` (m) at stress `σ` (Pa) and inelastic opening `κ` (m): pre-peak
    /// `κ = 0`, post-peak `σ = σt(κ)`.
    pub fn displacement_at(&self, sigma: f64, kappa: f64) -> f64 {
        self.compliance() * sigma + kappa
    }

    /// `(u, F)` (m, N) on the softening branch at inelastic opening `κ` (m).
    pub fn point_at(&self, kappa: f64) -> (f64, f64) {
        let s = self.strength(kappa);
        (self.displacement_at(s, kappa), s * self.p.area)
    }

    /// The peak `(u, F) = (C σt0, σt0 A)` (m, N).
    pub fn peak(&self) -> (f64, f64) {
        let s = self.p.tensile_strength;
        (self.compliance() * s, s * self.p.area)
    }

    /// Inelastic opening `κ` (m) at full separation, `None` for exponential softening.
    pub fn softening_end(&self) -> Option<f64> {
        self.p
            .softening
            .end(self.p.tensile_strength, self.p.fracture_energy)
    }

    /// Inelastic opening (m) where the traced curve of [`Self::curve`] stops: full separation, or
    /// `σ = EXPONENTIAL_TAIL σt0` for exponential softening.
    pub fn traced_end(&self) -> f64 {
        let (f0, g) = (self.p.tensile_strength, self.p.fracture_energy);
        self.softening_end()
            .unwrap_or_else(|| g / f0 * (1.0 / EXPONENTIAL_TAIL).ln())
    }

    /// Steepest softening slope `max |σt′|` (Pa/m).
    pub fn steepest_slope(&self) -> f64 {
        let (f0, g) = (self.p.tensile_strength, self.p.fracture_energy);
        self.p.softening.steepest() * f0 * f0 / (2.0 * g)
    }

    /// Smallest `du/dκ` on the softening branch, `1 − C max|σt′|`.
    pub fn min_du_dkappa(&self) -> f64 {
        1.0 - self.compliance() * self.steepest_slope()
    }

    /// True when `du/dκ < 0` somewhere on the softening branch (the curve turns back in `u`).
    pub fn snaps_back(&self) -> bool {
        self.min_du_dkappa() < 0.0
    }

    /// Bar length (m) above which the curve snaps back, all else fixed:
    /// `E (1/max|σt′| − m/k_e − 1/k_n)`; negative when even a vanishing bar snaps back.
    pub fn critical_length(&self) -> f64 {
        let p = &self.p;
        let rest = self.compliance() - p.length / p.youngs_modulus;
        p.youngs_modulus * (1.0 / self.steepest_slope() - rest)
    }

    /// Energy dissipated to full separation, `GfI A` (J).
    pub fn dissipated_energy(&self) -> f64 {
        self.p.fracture_energy * self.p.area
    }

    /// Points `(u, F)` (m, N) along the whole curve in path order: the elastic branch from the origin to the
    /// peak, then the softening branch (sampled in `κ`, kinks included) to [`Self::traced_end`]. Through a
    /// snap-back `u` decreases. `n` is the number of points, at least 8.
    pub fn curve(&self, n: usize) -> Vec<(f64, f64)> {
        let n = n.max(8);
        let n_pre = (n / 10).max(2);
        let n_soft = n - n_pre; // softening points, the peak included
        let (f0, g) = (self.p.tensile_strength, self.p.fracture_energy);
        let mut out = Vec::with_capacity(n);
        for i in 0..n_pre {
            let s = f0 * i as f64 / n_pre as f64;
            out.push((self.displacement_at(s, 0.0), s * self.p.area));
        }
        let end = self.traced_end();
        // Break points of the softening branch in κ; intervals shared in proportion to their length.
        let mut breaks = vec![0.0];
        breaks.extend(self.p.softening.vertices(f0, g));
        if breaks.len() == 1 {
            breaks.push(end);
        }
        let intervals = n_soft - 1;
        let pieces = breaks.len() - 1;
        let mut used = 0;
        for (k, w) in breaks.windows(2).enumerate() {
            let (a, b) = (w[0], w[1]);
            let share = if k + 1 == pieces {
                intervals - used
            } else {
                let ideal = ((b - a) / end * intervals as f64).round() as usize;
                ideal.clamp(1, intervals - used - (pieces - k - 1))
            };
            let first = if k == 0 { 0 } else { 1 };
            for j in first..=share {
                out.push(self.point_at(a + (b - a) * j as f64 / share as f64));
            }
            used += share;
        }
        out
    }

    /// Distance of a computed point `(u, F)` (m, N) from the analytic curve, in units of the peak: the least
    /// Euclidean distance between `(u/u_peak, F/F_peak)` and the scaled curve, the curve continuing after full
    /// separation along `F = 0`. Exact projection on the straight pieces; for exponential softening the
    /// stationary points are bracketed on a fine `κ` grid and bisected. NaN for non-finite input.
    pub fn distance(&self, u: f64, f: f64) -> f64 {
        if !(u.is_finite() && f.is_finite()) {
            return f64::NAN;
        }
        let (up, fp) = self.peak();
        let q = (u / up, f / fp);
        let scaled = |kappa: f64| {
            let (cu, cf) = self.point_at(kappa);
            (cu / up, cf / fp)
        };
        // Elastic branch.
        let mut best = segment_distance(q, (0.0, 0.0), (1.0, 1.0));
        let (f0, g) = (self.p.tensile_strength, self.p.fracture_energy);
        let vertices = self.p.softening.vertices(f0, g);
        if vertices.is_empty() {
            best = best.min(self.exponential_distance(q, best, &scaled));
        } else {
            let mut a = (1.0, 1.0);
            for &k in &vertices {
                let b = scaled(k);
                best = best.min(segment_distance(q, a, b));
                a = b;
            }
            // After full separation: the ray F = 0, u ≥ u_end (u = κ there).
            let tail = if q.0 >= a.0 {
                q.1.abs()
            } else {
                (q.0 - a.0).hypot(q.1)
            };
            best = best.min(tail);
        }
        best
    }

    /// Least distance from the scaled point `q` to the scaled exponential softening branch, given an upper
    /// bound `bound` on it.
    fn exponential_distance(
        &self,
        q: (f64, f64),
        bound: f64,
        scaled: &dyn Fn(f64) -> (f64, f64),
    ) -> f64 {
        let (up, _) = self.peak();
        let scale = self.p.fracture_energy / self.p.tensile_strength; // decay length of σt(κ), m
        let (f0, g) = (self.p.tensile_strength, self.p.fracture_energy);
        // Any κ beyond hi has u ≥ κ > q.u + bound·u_peak, farther than the bound.
        let hi = (q.0 * up + bound * up).max(0.0);
        if hi == 0.0 {
            return bound;
        }
        let dist = |k: f64| {
            let c = scaled(k);
            (q.0 - c.0).hypot(q.1 - c.1)
        };
        // (q − c)·c′: positive where the distance decreases with κ.
        let descent = |k: f64| {
            let c = scaled(k);
            let s = self.p.softening.slope(f0, g, k);
            let dc = (
                (self.compliance() * s + 1.0) / up,
                s * self.p.area / self.peak().1,
            );
            (q.0 - c.0) * dc.0 + (q.1 - c.1) * dc.1
        };
        let near = hi.min(40.0 * scale);
        let n_near = ((near / (0.01 * scale)).ceil() as usize).max(1);
        let mut grid: Vec<f64> = (0..=n_near)
            .map(|i| near * i as f64 / n_near as f64)
            .collect();
        if hi > near {
            grid.extend((1..=256).map(|i| near + (hi - near) * i as f64 / 256.0));
        }
        let mut best = bound.min(dist(0.0));
        let mut prev = (0.0, descent(0.0));
        for &k in grid.iter().skip(1) {
            let cur = (k, descent(k));
            best = best.min(dist(k));
            if prev.1 > 0.0 && cur.1 <= 0.0 {
                // A local minimum of the distance in (prev, cur]: bisect the stationarity condition.
                let (mut a, mut b) = (prev.0, cur.0);
                for _ in 0..200 {
                    let m = 0.5 * (a + b);
                    if m <= a || m >= b {
                        break;
                    }
                    if descent(m) > 0.0 {
                        a = m;
                    } else {
                        b = m;
                    }
                }
                best = best.min(dist(0.5 * (a + b)));
            }
            prev = cur;
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SHAPES: [SofteningShape; 3] = [
        SofteningShape::Linear,
        SofteningShape::Bilinear,
        SofteningShape::Exponential,
    ];

    /// SR1-like interface on a bar of 50 mm × 50 mm section; `k_n` meets the local snap-back guard ([`crate::law::guard`]). With
    /// three extra interfaces the bar snaps back beyond 45 mm (linear), 25 mm (bilinear), 20 mm (exp.).
    fn params(shape: SofteningShape, length: f64) -> BarParams {
        BarParams {
            length,
            area: 2.5e-3,
            youngs_modulus: 5e9,
            normal_stiffness: 2.5e12,
            tensile_strength: 2e6,
            fracture_energy: 20.0,
            softening: shape,
            elastic_interfaces: 3,
            elastic_stiffness: 5e12,
        }
    }

    fn bar(shape: SofteningShape, length: f64) -> CohesiveBar {
        CohesiveBar::new(params(shape, length)).unwrap()
    }

    /// Signed work `∫F du` along the polyline (trapezoid, path order).
    fn work(curve: &[(f64, f64)]) -> f64 {
        curve
            .windows(2)
            .map(|w| 0.5 * (w[0].1 + w[1].1) * (w[1].0 - w[0].0))
            .sum()
    }

    #[test]
    fn rejects_bad_parameters() {
        let mut p = params(SofteningShape::Linear, 0.1);
        p.fracture_energy = 0.0;
        assert!(matches!(
            CohesiveBar::new(p),
            Err(BarError::InvalidParameter {
                name: "fracture_energy",
                ..
            })
        ));
        let mut p = params(SofteningShape::Linear, 0.1);
        p.elastic_stiffness = f64::NAN;
        assert!(matches!(
            CohesiveBar::new(p),
            Err(BarError::InvalidParameter {
                name: "elastic_stiffness",
                ..
            })
        ));
        p.elastic_interfaces = 0; // then k_e is not used
        assert!(CohesiveBar::new(p).is_ok());
        let b = bar(SofteningShape::Linear, 0.1);
        assert!(b.distance(f64::NAN, 1.0).is_nan());
    }

    #[test]
    fn softening_shapes_have_the_stated_areas_and_slopes() {
        let (f0, g) = (2e6, 20.0);
        for shape in SHAPES {
            let end = shape.end(f0, g).unwrap_or(60.0 * g / f0);
            let n = 200_000;
            let h = end / n as f64;
            // Midpoint rule (exact on the linear pieces, O(h²) on the exponential one).
            let area: f64 = (0..n)
                .map(|i| shape.value(f0, g, (i as f64 + 0.5) * h) * h)
                .sum();
            assert!((area - g).abs() < 1e-6 * g, "{shape:?}: area {area}");
            assert!((shape.value(f0, g, 0.0) - f0).abs() < 1e-9 * f0);
            let steepest = (0..n)
                .map(|i| -shape.slope(f0, g, i as f64 * h))
                .fold(0.0, f64::max);
            let want = shape.steepest() * f0 * f0 / (2.0 * g);
            assert!((steepest - want).abs() < 1e-9 * want, "{shape:?}: slope");
            // Slope against central differences away from kinks.
            for &k in &[0.1, 0.5, 1.7, 3.0] {
                let kappa = k * g / f0;
                let d = 1e-6 * g / f0;
                let fd =
                    (shape.value(f0, g, kappa + d) - shape.value(f0, g, kappa - d)) / (2.0 * d);
                let an = shape.slope(f0, g, kappa);
                assert!((fd - an).abs() < 1e-5 * f0 * f0 / g, "{shape:?} at {k}");
            }
        }
        // Bilinear kink value.
        let b = SofteningShape::Bilinear;
        assert!((b.value(f0, g, 0.8 * g / f0) - f0 / 3.0).abs() < 1e-6);
    }

    #[test]
    fn work_under_the_curve_is_the_fracture_energy() {
        for shape in SHAPES {
            for &length in &[0.01, 2.0] {
                let b = bar(shape, length);
                let c = b.curve(20_001);
                assert_eq!(c.len(), 20_001);
                let w = work(&c);
                let (_, f_end) = c[c.len() - 1];
                // Linear and bilinear: F and u are piecewise linear in κ, so the trapezoid is exact.
                // Exponential: truncated at σ = 1e-6 σt0, dissipation GfI A (1 − 1e-6) plus a negligible
                // stored energy.
                let tol = match shape {
                    SofteningShape::Exponential => 2e-6,
                    _ => 1e-10,
                };
                let gf = b.dissipated_energy();
                assert!(
                    (w - gf).abs() < tol * gf,
                    "{shape:?} L={length}: {w} vs {gf}"
                );
                assert!(f_end <= EXPONENTIAL_TAIL * b.peak().1 * (1.0 + 1e-9));
                // Energy balance at an intermediate point: work = dissipated + stored.
                let kappa = 0.4 * b.params().fracture_energy / b.params().tensile_strength;
                let (uk, _) = b.point_at(kappa);
                let upto: Vec<(f64, f64)> = {
                    let mut v: Vec<(f64, f64)> = c[..c.len() / 10].to_vec();
                    let n = 20_000;
                    v.extend((0..=n).map(|i| b.point_at(kappa * i as f64 / n as f64)));
                    v
                };
                assert!((upto[upto.len() - 1].0 - uk).abs() < 1e-15);
                let n = 100_000;
                let h = kappa / n as f64;
                let dissipated: f64 = (0..n)
                    .map(|i| b.strength((i as f64 + 0.5) * h) * h)
                    .sum::<f64>()
                    * b.params().area;
                let s = b.strength(kappa);
                let stored = 0.5 * b.compliance() * s * s * b.params().area;
                let w = work(&upto);
                assert!(
                    (w - dissipated - stored).abs() < 1e-7 * gf,
                    "{shape:?} L={length}: {w} vs {} + {stored}",
                    dissipated
                );
            }
        }
    }

    #[test]
    fn curve_runs_in_path_order_through_the_peak() {
        for shape in SHAPES {
            let b = bar(shape, 3.0);
            assert!(b.snaps_back(), "{shape:?}: 3 m of bar must snap back");
            let c = b.curve(500);
            let (up, fp) = b.peak();
            assert_eq!(c[0], (0.0, 0.0));
            let ipk = c
                .iter()
                .position(|&(u, f)| u == up && f == fp)
                .expect("the peak is a curve point");
            // Force rises to the peak, then never increases; u decreases somewhere after it.
            assert!(c[..=ipk].windows(2).all(|w| w[1].1 > w[0].1));
            assert!(c[ipk..].windows(2).all(|w| w[1].1 <= w[0].1));
            assert!(c[ipk..].windows(2).any(|w| w[1].0 < w[0].0));
            if shape == SofteningShape::Bilinear {
                let kink = b.point_at(0.8 * 20.0 / 2e6);
                assert!(c.contains(&kink), "bilinear kink sampled");
            }
        }
    }

    #[test]
    fn snap_back_criterion_matches_numerical_slope() {
        for shape in SHAPES {
            let crit = bar(shape, 1.0).critical_length();
            assert!(crit > 0.0);
            for &factor in &[0.5, 0.99, 1.01, 2.0] {
                let b = bar(shape, factor * crit);
                let end = b.traced_end();
                let n = 20_000;
                let h = 1e-4 * end / n as f64;
                let min_slope = (1..n)
                    .map(|i| {
                        let k = end * i as f64 / n as f64;
                        let (u1, _) = b.point_at(k - h);
                        let (u2, _) = b.point_at(k + h);
                        (u2 - u1) / (2.0 * h)
                    })
                    .chain(std::iter::once({
                        // Right derivative at the peak (steepest point of the exponential law).
                        let (u1, _) = b.point_at(0.0);
                        let (u2, _) = b.point_at(h);
                        (u2 - u1) / h
                    }))
                    .fold(f64::INFINITY, f64::min);
                assert_eq!(
                    min_slope < 0.0,
                    b.snaps_back(),
                    "{shape:?} L = {factor} L_crit: numerical min du/dκ {min_slope}"
                );
                assert!((min_slope - b.min_du_dkappa()).abs() < 1e-3, "{shape:?}");
            }
        }
        // The linear criterion as stated: L/E + m/k_e > 2GfI/σt0² − 1/k_n.
        for &length in &[0.01, 0.02, 0.024, 0.026, 0.5] {
            let b = bar(SofteningShape::Linear, length);
            let p = b.params();
            let lhs =
                p.length / p.youngs_modulus + p.elastic_interfaces as f64 / p.elastic_stiffness;
            let rhs =
                2.0 * p.fracture_energy / p.tensile_strength.powi(2) - 1.0 / p.normal_stiffness;
            assert_eq!(b.snaps_back(), lhs > rhs, "L = {length}");
        }
    }

    #[test]
    fn distance_is_zero_on_the_curve() {
        for shape in SHAPES {
            for &length in &[0.01, 3.0] {
                let b = bar(shape, length);
                for &(u, f) in b.curve(400).iter() {
                    let d = b.distance(u, f);
                    assert!(d < 1e-9, "{shape:?} L={length}: d = {d} at ({u}, {f})");
                }
                // Off-grid parameters, and after full separation.
                for &k in &[0.013, 0.77, 2.31, 5.5] {
                    let (u, f) = b.point_at(k * 20.0 / 2e6);
                    assert!(b.distance(u, f) < 1e-9, "{shape:?} κ = {k} GfI/σt0");
                }
                let far = b.traced_end() * 3.0;
                assert!(b.distance(far, 0.0) < 1e-9);
            }
        }
    }

    /// Brute-force distance over a very dense sampling of the scaled curve (an upper bound).
    fn brute(b: &CohesiveBar, u: f64, f: f64) -> f64 {
        let (up, fp) = b.peak();
        let mut pts = b.curve(400_000);
        let last = pts[pts.len() - 1];
        // After the traced end: the ray F = 0 (exact for linear/bilinear, within 1e-6 F_peak for exponential).
        pts.push((last.0 + 100.0 * (up + u.abs()), 0.0));
        pts.windows(2)
            .map(|w| {
                segment_distance(
                    (u / up, f / fp),
                    (w[0].0 / up, w[0].1 / fp),
                    (w[1].0 / up, w[1].1 / fp),
                )
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn distance_of_offset_points() {
        for shape in SHAPES {
            for &length in &[0.01, 3.0] {
                let b = bar(shape, length);
                let (up, fp) = b.peak();
                let (f0, g) = (2e6, 20.0);
                // Move points off the softening branch along the scaled normal by δ, small against the gap
                // to the elastic line (≈ 2e-3 at κ = 0.3 GfI/σt0 for the 3 m bar).
                for &k in &[0.3, 1.5, 2.5] {
                    let kappa = k * g / f0;
                    let (u, f) = b.point_at(kappa);
                    let s = shape.slope(f0, g, kappa);
                    let t = ((b.compliance() * s + 1.0) / up, s * b.params().area / fp);
                    let norm = t.0.hypot(t.1);
                    let nrm = (-t.1 / norm, t.0 / norm);
                    for &delta in &[1e-5, -1e-5] {
                        let (qu, qf) = (u + delta * nrm.0 * up, f + delta * nrm.1 * fp);
                        let d = b.distance(qu, qf);
                        assert!(
                            (d - 1e-5).abs() < 1e-8,
                            "{shape:?} L={length} κ={k}: d = {d}"
                        );
                    }
                }
                // Arbitrary points against a dense polyline: exact for the piecewise linear shapes; for the
                // exponential within its chord sag and its tail (the ray F = 0 after σ = 1e-6 σt0).
                let tol = match shape {
                    SofteningShape::Exponential => 2e-6,
                    _ => 1e-12,
                };
                for &(xu, xf) in &[
                    (0.5, 0.2),
                    (2.0, 0.5),
                    (-0.3, 0.4),
                    (0.9, 1.3),
                    (30.0, 0.1),
                    (1.0, -0.5),
                ] {
                    let (qu, qf) = (xu * up, xf * fp);
                    let d = b.distance(qu, qf);
                    let bf = brute(&b, qu, qf);
                    assert!(
                        (d - bf).abs() < tol,
                        "{shape:?} L={length} ({xu},{xf}): {d} vs {bf}"
                    );
                }
                // Above the elastic line (the softening branch lies below it, u = Cσ + κ ≥ Cσ): exact.
                let d = b.distance(0.3 * up, 0.5 * fp);
                assert!((d - 0.2 / 2f64.sqrt()).abs() < 1e-12);
            }
        }
    }
}
