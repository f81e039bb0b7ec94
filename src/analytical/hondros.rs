//! Hondros' (1959) elastic solution for the Brazilian disc under two diametrically opposite arc loads.
//!
//! A disc of radius `R` (m) and thickness `t` (m) carries a uniform **radial** pressure `p` (Pa, positive
//! pressing inwards) on two arcs of half-angle `α0` (rad) centred on the poles `(0, ±R)` of the y axis; the
//! rest of the rim is traction free. The in-plane stresses do not depend on the elastic constants nor on
//! plane stress / plane strain.
//!
//! Stresses are returned in Pa, **tension positive**, in the Cartesian frame of the disc (origin at the centre,
//! y along the loaded diameter).
//!
//! ## Load conventions
//! Hondros' formulas are written with the load `P = 2 α0 R t p` ([`HondrosDisc::load_hondros`]): the
//! pressure times the loaded arc length times the thickness. The resultant of the radial pressure on one arc
//! (its component along y) is `P_res = 2 p R t sin α0` ([`HondrosDisc::load_resultant`]), smaller by the
//! factor `sin α0 / α0`. In terms of `P` the centre stress is `σ_xx = 2P/(πDt)·(sin 2α0 − α0)/α0` with
//! `D = 2R`; a machine that measures the resultant must convert with the factor above.
//!
//! ## Closed forms along the diameters (ρ = distance from the centre / R, q = 2p/π)
//! Loaded diameter (x = 0):
//! `σ_xx = q [(1−ρ²) sin 2α0 / (1 − 2ρ² cos 2α0 + ρ⁴) − atan((1+ρ²)/(1−ρ²) tan α0)]`,
//! `σ_yy = −q [(1−ρ²) sin 2α0 / (1 − 2ρ² cos 2α0 + ρ⁴) + atan((1+ρ²)/(1−ρ²) tan α0)]`.
//! Unloaded diameter (y = 0):
//! `σ_xx = q [(1−ρ²) sin 2α0 / (1 + 2ρ² cos 2α0 + ρ⁴) − atan((1−ρ²)/(1+ρ²) tan α0)]`,
//! `σ_yy = −q [(1−ρ²) sin 2α0 / (1 + 2ρ² cos 2α0 + ρ⁴) + atan((1−ρ²)/(1+ρ²) tan α0)]`.
//!
//! ## Full field (Fourier series in polar coordinates)
//! With `φ` the polar angle measured from the +y axis and `A_n = −(2p/π) sin(2nα0)/n`:
//! `σ_rr = −2pα0/π + Σ A_n [n ρ^(2n−2) − (n−1) ρ^(2n)] cos 2nφ`,
//! `σ_φφ = −2pα0/π + Σ A_n [−n ρ^(2n−2) + (n+1) ρ^(2n)] cos 2nφ`,
//! `σ_rφ = Σ A_n n [ρ^(2n) − ρ^(2n−2)] sin 2nφ` (Michell's regular solution matching `σ_rr(R) = −p` on the arcs,
//! `0` elsewhere, `σ_rφ(R) = 0`). The series converges geometrically inside the disc and only conditionally on
//! the rim (it is the Fourier series of the step load there).

use std::f64::consts::PI;

use thiserror::Error;

/// Invalid input to the Hondros solution.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum HondrosError {
    /// A parameter is not finite or outside its admissible range.
    #[error("Hondros disc: parameter `{name}` = {value} is invalid: {reason}")]
    InvalidParameter {
        name: &'static str,
        value: f64,
        reason: &'static str,
    },
    /// A sampling position is not finite or lies outside the disc.
    #[error("Hondros disc: point ({x}, {y}) m is not inside the disc of radius {radius} m")]
    OutsideDisc { x: f64, y: f64, radius: f64 },
}

/// Relative tolerance by which a point may lie beyond the rim (round-off of mesh coordinates) and still be
/// evaluated on the rim.
const RIM_TOLERANCE: f64 = 1e-9;

/// Truncation target of the series, relative to `|p|`.
const SERIES_TOLERANCE: f64 = 1e-15;

/// Largest number of series terms [`HondrosDisc::field`] sums (reached only within about `1e-5 R` of the rim).
pub const MAX_SERIES_TERMS: usize = 4_000_000;

/// The Brazilian disc loaded by two opposite arcs of uniform radial pressure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HondrosDisc {
    /// Radius `R` (m).
    radius: f64,
    /// Thickness `t` (m).
    thickness: f64,
    /// Half-angle `α0` of each loaded arc (rad), in `(0, π/2)`.
    half_angle: f64,
    /// Radial pressure `p` on the arcs (Pa, positive pressing inwards).
    pressure: f64,
}

fn check(
    name: &'static str,
    value: f64,
    ok: bool,
    reason: &'static str,
) -> Result<(), HondrosError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(HondrosError::InvalidParameter {
            name,
            value,
            reason,
        })
    }
}

impl HondrosDisc {
    /// A disc of radius `radius` (m), thickness `thickness` (m), arcs of half-angle `half_angle` (rad, in
    /// `(0, π/2)`), loaded by the radial pressure `pressure` (Pa, positive inwards; any finite value).
    pub fn new(
        radius: f64,
        thickness: f64,
        half_angle: f64,
        pressure: f64,
    ) -> Result<Self, HondrosError> {
        check("radius", radius, radius > 0.0, "must be finite and > 0")?;
        check(
            "thickness",
            thickness,
            thickness > 0.0,
            "must be finite and > 0",
        )?;
        check(
            "half_angle",
            half_angle,
            half_angle > 0.0 && half_angle < 0.5 * PI,
            "must lie in (0, π/2) rad",
        )?;
        check("pressure", pressure, true, "must be finite")?;
        Ok(Self {
            radius,
            thickness,
            half_angle,
            pressure,
        })
    }

    /// The disc whose Hondros load `P = 2 α0 R t p` (N) is `load`.
    pub fn from_load_hondros(
        radius: f64,
        thickness: f64,
        half_angle: f64,
        load: f64,
    ) -> Result<Self, HondrosError> {
        let mut disc = Self::new(radius, thickness, half_angle, 0.0)?;
        check("load", load, true, "must be finite")?;
        disc.pressure = load / (2.0 * half_angle * radius * thickness);
        Ok(disc)
    }

    /// The disc whose load resultant `P_res = 2 p R t sin α0` (N) is `load`.
    pub fn from_load_resultant(
        radius: f64,
        thickness: f64,
        half_angle: f64,
        load: f64,
    ) -> Result<Self, HondrosError> {
        let mut disc = Self::new(radius, thickness, half_angle, 0.0)?;
        check("load", load, true, "must be finite")?;
        disc.pressure = load / (2.0 * half_angle.sin() * radius * thickness);
        Ok(disc)
    }

    /// Radius `R` (m).
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Thickness `t` (m).
    pub fn thickness(&self) -> f64 {
        self.thickness
    }

    /// Half-angle `α0` of each loaded arc (rad).
    pub fn half_angle(&self) -> f64 {
        self.half_angle
    }

    /// Radial pressure `p` on the arcs (Pa, positive inwards).
    pub fn pressure(&self) -> f64 {
        self.pressure
    }

    /// Hondros' load `P = 2 α0 R t p` (N): pressure × arc length × thickness. The closed forms use this `P`.
    pub fn load_hondros(&self) -> f64 {
        2.0 * self.half_angle * self.radius * self.thickness * self.pressure
    }

    /// Resultant of the pressure on one arc, `P_res = 2 p R t sin α0` (N): what a load cell measures.
    pub fn load_resultant(&self) -> f64 {
        2.0 * self.half_angle.sin() * self.radius * self.thickness * self.pressure
    }

    /// `σ_xx` at the centre (Pa): `2P/(πDt)·(sin 2α0 − α0)/α0` with `P` = [`Self::load_hondros`].
    pub fn centre_sigma_xx(&self) -> f64 {
        let a = self.half_angle;
        2.0 * self.load_hondros() / (PI * 2.0 * self.radius * self.thickness)
            * ((2.0 * a).sin() - a)
            / a
    }

    /// `ρ = |s|/R` for a coordinate `s` on a diameter, accepting round-off beyond the rim.
    fn diameter_rho(&self, s: f64, x: f64, y: f64) -> Result<f64, HondrosError> {
        let rho = s.abs() / self.radius;
        if !rho.is_finite() || rho > 1.0 + RIM_TOLERANCE {
            return Err(HondrosError::OutsideDisc {
                x,
                y,
                radius: self.radius,
            });
        }
        Ok(rho.min(1.0))
    }

    /// `(σ_xx, σ_yy)` (Pa) at `(0, y)` on the loaded diameter, `|y| ≤ R`.
    pub fn vertical_diameter(&self, y: f64) -> Result<(f64, f64), HondrosError> {
        let rho2 = self.diameter_rho(y, 0.0, y)?.powi(2);
        let a = self.half_angle;
        let q = 2.0 * self.pressure / PI;
        let den = 1.0 - 2.0 * rho2 * (2.0 * a).cos() + rho2 * rho2;
        let t1 = (1.0 - rho2) * (2.0 * a).sin() / den;
        // atan2 keeps the pole (ρ = 1, where the argument is infinite) exact: the angle is π/2 there.
        let t2 = ((1.0 + rho2) * a.tan()).atan2(1.0 - rho2);
        Ok((q * (t1 - t2), -q * (t1 + t2)))
    }

    /// `(σ_xx, σ_yy)` (Pa) at `(x, 0)` on the unloaded diameter, `|x| ≤ R`.
    pub fn horizontal_diameter(&self, x: f64) -> Result<(f64, f64), HondrosError> {
        let rho2 = self.diameter_rho(x, x, 0.0)?.powi(2);
        let a = self.half_angle;
        let q = 2.0 * self.pressure / PI;
        let den = 1.0 + 2.0 * rho2 * (2.0 * a).cos() + rho2 * rho2;
        let h1 = (1.0 - rho2) * (2.0 * a).sin() / den;
        let h2 = ((1.0 - rho2) * a.tan()).atan2(1.0 + rho2);
        Ok((q * (h1 - h2), -q * (h1 + h2)))
    }

    /// Number of series terms that bound the truncation error by `1e-15 |p|` at `ρ = r/R < 1`, capped at
    /// [`MAX_SERIES_TERMS`].
    ///
    /// Each term of `σ_rr`, `σ_φφ`, `σ_rφ` is bounded by `(6|p|/π) ρ^(2n−2)`, so the tail after `N` terms is at
    /// most `(6|p|/π) ρ^(2N)/(1 − ρ²)`.
    pub fn series_terms(rho: f64) -> usize {
        if rho <= 0.0 {
            return 1;
        }
        if rho >= 1.0 {
            return MAX_SERIES_TERMS;
        }
        let rho2 = rho * rho;
        let target = SERIES_TOLERANCE * (1.0 - rho2) * PI / 6.0;
        let n = (target.ln() / rho2.ln()).ceil();
        if n.is_finite() && n < MAX_SERIES_TERMS as f64 {
            (n as usize).max(1)
        } else {
            MAX_SERIES_TERMS
        }
    }

    /// `(σ_xx, σ_yy, σ_xy)` (Pa) at `(x, y)` from Hondros' Fourier series, truncated by
    /// [`Self::series_terms`]: truncation error below `1e-15 |p|` for `r < R (1 − 1e-5)` (round-off of the
    /// long sums near the rim is larger, ~1e-12 |p|); on the rim the partial sum of [`MAX_SERIES_TERMS`]
    /// terms, whose Gibbs error decays like `1/(N δ)` at an angle `δ` from an arc end. Cost: one pass over
    /// the terms (about 2·10⁶ within `1e-5 R` of the rim, a few hundred at `r < 0.9 R`).
    pub fn field(&self, x: f64, y: f64) -> Result<(f64, f64, f64), HondrosError> {
        let rho = self.point_rho(x, y)?;
        self.field_terms(x, y, Self::series_terms(rho))
    }

    /// As [`Self::field`] with exactly `terms` (≥ 1) terms of the series.
    pub fn field_terms(
        &self,
        x: f64,
        y: f64,
        terms: usize,
    ) -> Result<(f64, f64, f64), HondrosError> {
        let rho = self.point_rho(x, y)?;
        let terms = terms.max(1);
        let p = self.pressure;
        let a = self.half_angle;
        let a0 = -2.0 * p * a / PI;
        let r = x.hypot(y);
        if r == 0.0 {
            // Only the n = 1 term survives and it is a uniform Cartesian state.
            let a1 = -2.0 * p / PI * (2.0 * a).sin();
            return Ok((a0 - a1, a0 + a1, 0.0));
        }
        // e^{2iφ} with φ measured from +y: cos 2φ = (y² − x²)/r², sin 2φ = −2xy/r² (x = −r sin φ, y = r cos φ).
        let (c2, s2) = ((y * y - x * x) / (r * r), -2.0 * x * y / (r * r));
        let (sa, ca) = (2.0 * a).sin_cos();
        let rho2 = rho * rho;
        let phi = (-x).atan2(y);

        let (mut srr, mut sff, mut srf) = (0.0, 0.0, 0.0);
        // Running values for term n: cos/sin 2nφ, sin/cos 2nα, ρ^(2n−2).
        let (mut cn, mut sn) = (c2, s2);
        let (mut san, mut can) = (sa, ca);
        let mut pw = 1.0;
        for n in 1..=terms {
            if n % 512 == 0 {
                // Re-anchor the rotations to keep round-off from accumulating over many terms.
                let nf = n as f64;
                (sn, cn) = (2.0 * nf * phi).sin_cos();
                (san, can) = (2.0 * nf * a).sin_cos();
                pw = rho2.powi(n as i32 - 1);
            }
            let nf = n as f64;
            let coef = san / nf;
            let pw_next = pw * rho2;
            srr += coef * (nf * pw - (nf - 1.0) * pw_next) * cn;
            sff += coef * (-nf * pw + (nf + 1.0) * pw_next) * cn;
            srf += coef * nf * (pw_next - pw) * sn;
            if pw_next == 0.0 {
                break;
            }
            pw = pw_next;
            (cn, sn) = (cn * c2 - sn * s2, sn * c2 + cn * s2);
            (san, can) = (san * ca + can * sa, can * ca - san * sa);
        }
        let scale = -2.0 * p / PI;
        let (srr, sff, srf) = (a0 + scale * srr, a0 + scale * sff, scale * srf);
        // Polar (r, θ) → Cartesian with θ from +x; e_r and e_θ are those of φ = θ − π/2.
        let (c, s) = (x / r, y / r);
        let sxx = srr * c * c + sff * s * s - 2.0 * srf * s * c;
        let syy = srr * s * s + sff * c * c + 2.0 * srf * s * c;
        let sxy = (srr - sff) * s * c + srf * (c * c - s * s);
        Ok((sxx, syy, sxy))
    }

    fn point_rho(&self, x: f64, y: f64) -> Result<f64, HondrosError> {
        let rho = x.hypot(y) / self.radius;
        if !rho.is_finite() || rho > 1.0 + RIM_TOLERANCE {
            return Err(HondrosError::OutsideDisc {
                x,
                y,
                radius: self.radius,
            });
        }
        Ok(rho.min(1.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Concentrated diametral load `P` (N) on a disc of radius `r`, thickness `t`: two Flamant fields from the
    /// poles plus the uniform biaxial tension `2P/(πDt)` that frees the rim (Frocht's solution).
    fn concentrated(load: f64, r: f64, t: f64, x: f64, y: f64) -> (f64, f64, f64) {
        let k = 2.0 * load / (PI * t);
        let (dt, db) = (r - y, r + y);
        let r1 = (x * x + dt * dt).powi(2);
        let r2 = (x * x + db * db).powi(2);
        let uniform = load / (PI * r * t);
        let sxx = -k * (dt * x * x / r1 + db * x * x / r2) + uniform;
        let syy = -k * (dt.powi(3) / r1 + db.powi(3) / r2) + uniform;
        let sxy = k * (x * dt * dt / r1 - x * db * db / r2);
        (sxx, syy, sxy)
    }

    /// Hertz/Frocht along the loaded diameter: `σ_xx = 2P/(πDt)`, `σ_yy = −(2P/πt)(2/(D−2y) + 2/(D+2y) − 1/D)`.
    fn frocht_vertical(load: f64, d: f64, t: f64, y: f64) -> (f64, f64) {
        let k = 2.0 * load / (PI * t);
        (
            k / d,
            -k * (2.0 / (d - 2.0 * y) + 2.0 / (d + 2.0 * y) - 1.0 / d),
        )
    }

    /// Hertz/Frocht along the unloaded diameter.
    fn frocht_horizontal(load: f64, d: f64, t: f64, x: f64) -> (f64, f64) {
        let k = 2.0 * load / (PI * d * t);
        let s = d * d + 4.0 * x * x;
        (
            k * ((d * d - 4.0 * x * x) / s).powi(2),
            -k * (4.0 * d.powi(4) / (s * s) - 1.0),
        )
    }

    /// Adaptive Simpson quadrature of `f` over `[a, b]` to absolute tolerance `tol`.
    fn integrate(f: &dyn Fn(f64) -> f64, a: f64, b: f64, tol: f64) -> f64 {
        /// One Simpson panel: its ends and midpoint as `(x, f(x))`, its estimate `whole`.
        fn step(
            f: &dyn Fn(f64) -> f64,
            (a, fa): (f64, f64),
            (m, fm): (f64, f64),
            (b, fb): (f64, f64),
            whole: f64,
            tol: f64,
            depth: u32,
        ) -> f64 {
            let (lm, rm) = (0.5 * (a + m), 0.5 * (m + b));
            let (flm, frm) = (f(lm), f(rm));
            let left = (m - a) / 6.0 * (fa + 4.0 * flm + fm);
            let right = (b - m) / 6.0 * (fm + 4.0 * frm + fb);
            let delta = left + right - whole;
            if depth == 0 || delta.abs() <= 15.0 * tol {
                left + right + delta / 15.0
            } else {
                step(f, (a, fa), (lm, flm), (m, fm), left, 0.5 * tol, depth - 1)
                    + step(f, (m, fm), (rm, frm), (b, fb), right, 0.5 * tol, depth - 1)
            }
        }
        let m = 0.5 * (a + b);
        let (fa, fm, fb) = (f(a), f(m), f(b));
        let whole = (b - a) / 6.0 * (fa + 4.0 * fm + fb);
        step(f, (a, fa), (m, fm), (b, fb), whole, tol, 40)
    }

    fn disc(alpha: f64) -> HondrosDisc {
        // 50 mm radius, 25 mm thick, 10 MPa on the arcs.
        HondrosDisc::new(0.05, 0.025, alpha, 10e6).unwrap()
    }

    #[test]
    fn rejects_bad_parameters_and_points() {
        let bad = [
            (HondrosDisc::new(0.0, 0.01, 0.1, 1.0), "radius"),
            (HondrosDisc::new(0.05, f64::NAN, 0.1, 1.0), "thickness"),
            (HondrosDisc::new(0.05, 0.01, 0.0, 1.0), "half_angle"),
            (HondrosDisc::new(0.05, 0.01, 0.5 * PI, 1.0), "half_angle"),
            (HondrosDisc::new(0.05, 0.01, 0.1, f64::INFINITY), "pressure"),
            (
                HondrosDisc::from_load_hondros(0.05, 0.01, 0.1, f64::NAN),
                "load",
            ),
        ];
        for (result, expected) in bad {
            match result {
                Err(HondrosError::InvalidParameter { name, .. }) => assert_eq!(name, expected),
                other => panic!("expected an invalid `{expected}`, got {other:?}"),
            }
        }
        let d = disc(0.1);
        assert!(matches!(
            d.vertical_diameter(0.051),
            Err(HondrosError::OutsideDisc { .. })
        ));
        assert!(matches!(
            d.horizontal_diameter(f64::NAN),
            Err(HondrosError::OutsideDisc { .. })
        ));
        assert!(matches!(
            d.field(0.04, 0.04),
            Err(HondrosError::OutsideDisc { .. })
        ));
        // Round-off beyond the rim is accepted and evaluated on the rim.
        assert!(d.vertical_diameter(0.05 * (1.0 + 1e-12)).is_ok());
    }

    #[test]
    fn load_conventions() {
        let (r, t, a, p) = (0.05, 0.025, 0.2, 7e6);
        let d = HondrosDisc::new(r, t, a, p).unwrap();
        assert!((d.load_hondros() - 2.0 * a * r * t * p).abs() <= 1e-12 * d.load_hondros());
        assert!((d.load_resultant() / d.load_hondros() - a.sin() / a).abs() < 1e-15);
        let h = HondrosDisc::from_load_hondros(r, t, a, d.load_hondros()).unwrap();
        let s = HondrosDisc::from_load_resultant(r, t, a, d.load_resultant()).unwrap();
        assert!((h.pressure() - p).abs() < 1e-8 && (s.pressure() - p).abs() < 1e-8);
        // Centre: both diameters and the series meet the stated closed form.
        let c = d.centre_sigma_xx();
        let expected = 2.0 * p / PI * ((2.0 * a).sin() - a);
        assert!((c - expected).abs() < 1e-9 * expected);
        assert!(c > 0.0, "tension in the middle of the loaded diameter");
        let (v, h0, f) = (
            d.vertical_diameter(0.0).unwrap(),
            d.horizontal_diameter(0.0).unwrap(),
            d.field(0.0, 0.0).unwrap(),
        );
        for got in [v.0, h0.0, f.0] {
            assert!((got - c).abs() < 1e-9 * c);
        }
        assert!((v.1 - h0.1).abs() < 1e-9 * v.1.abs() && (f.1 - v.1).abs() < 1e-9 * v.1.abs());
        assert!(v.1 < 0.0, "compression across the loaded diameter");
    }

    /// Largest relative deviation of the closed forms from Hertz/Frocht at the same Hondros load.
    fn concentrated_deviation(alpha: f64) -> f64 {
        let d = disc(alpha);
        let (p, dd, t) = (d.load_hondros(), 2.0 * d.radius(), d.thickness());
        let mut worst: f64 = 0.0;
        for i in -9..=9 {
            let s = 0.1 * i as f64 * d.radius();
            let (a, b) = (
                d.vertical_diameter(s).unwrap(),
                frocht_vertical(p, dd, t, s),
            );
            let (c, e) = (
                d.horizontal_diameter(s).unwrap(),
                frocht_horizontal(p, dd, t, s),
            );
            for (got, want) in [(a.0, b.0), (a.1, b.1), (c.0, e.0), (c.1, e.1)] {
                worst = worst.max((got - want).abs() / want.abs().max(1e-3 * p / (dd * t)));
            }
        }
        worst
    }

    #[test]
    fn small_arcs_recover_the_concentrated_load() {
        let e1 = concentrated_deviation(0.004);
        let e2 = concentrated_deviation(0.002);
        let e3 = concentrated_deviation(1e-5);
        // The arc spreads the load: the deviation is O(α0²) (ratio 4 on halving α0).
        assert!((e1 / e2 - 4.0).abs() < 0.05, "ratio {}", e1 / e2);
        assert!(e3 < 1e-7, "deviation {e3} at α0 = 1e-5");
        // Off the diameters the series field tends to the two-Flamant field as well.
        let d = disc(1e-3);
        let p = d.load_hondros();
        let scale = p / (PI * d.radius() * d.thickness());
        for &(x, y) in &[(0.01, 0.02), (-0.03, 0.01), (0.02, -0.035), (0.035, 0.0)] {
            let got = d.field(x, y).unwrap();
            let want = concentrated(p, d.radius(), d.thickness(), x, y);
            for (g, w) in [(got.0, want.0), (got.1, want.1), (got.2, want.2)] {
                assert!((g - w).abs() < 1e-4 * scale, "({x}, {y}): {g} vs {w}");
            }
        }
    }

    #[test]
    fn series_field_matches_the_diameter_closed_forms() {
        for &alpha in &[0.05, 0.2, 0.6] {
            let d = disc(alpha);
            let mut worst: f64 = 0.0;
            for i in -98..=98 {
                let s = 0.01 * i as f64 * d.radius();
                let v = d.vertical_diameter(s).unwrap();
                let fv = d.field(0.0, s).unwrap();
                let h = d.horizontal_diameter(s).unwrap();
                let fh = d.field(s, 0.0).unwrap();
                for (g, w) in [(fv.0, v.0), (fv.1, v.1), (fh.0, h.0), (fh.1, h.1)] {
                    worst = worst.max((g - w).abs() / w.abs());
                }
                // Symmetry: no shear on either diameter.
                assert!(fv.2.abs() < 1e-12 * d.pressure() && fh.2.abs() < 1e-12 * d.pressure());
            }
            assert!(
                worst < 1e-9,
                "α0 = {alpha}: worst relative deviation {worst}"
            );
        }
    }

    #[test]
    fn rim_traction_is_the_applied_load() {
        let alpha = 0.25;
        let d = disc(alpha);
        let p = d.pressure();
        let mut worst_rim: f64 = 0.0;
        let mut worst_inside: f64 = 0.0;
        for i in 0..72 {
            // Polar angle from +x, offset to avoid landing on the arc ends.
            let theta = (i as f64 + 0.37) * 2.0 * PI / 72.0;
            let phi_pole = (theta - 0.5 * PI).sin().asin().abs(); // angular distance from the nearest pole
            if (phi_pole - alpha).abs() < 0.05 {
                continue;
            }
            let loaded = phi_pole < alpha;
            let (c, s) = (theta.cos(), theta.sin());
            for (rho, worst) in [(1.0, &mut worst_rim), (1.0 - 1e-4, &mut worst_inside)] {
                let (x, y) = (rho * d.radius() * c, rho * d.radius() * s);
                let (sxx, syy, sxy) = d.field(x, y).unwrap();
                let (tx, ty) = (sxx * c + sxy * s, sxy * c + syy * s);
                let (wx, wy) = if loaded { (-p * c, -p * s) } else { (0.0, 0.0) };
                *worst = worst.max((tx - wx).hypot(ty - wy) / p);
            }
        }
        assert!(worst_rim < 5e-6, "rim traction error {worst_rim} p");
        assert!(
            worst_inside < 5e-6,
            "traction error {worst_inside} p at r = R(1 − 1e-4)"
        );
    }

    #[test]
    fn diameters_carry_the_load() {
        for &alpha in &[0.05, 0.3] {
            let d = disc(alpha);
            let (r, t, p) = (d.radius(), d.thickness(), d.pressure());
            let syy = |x: f64| d.horizontal_diameter(x).map(|s| s.1).unwrap_or(f64::NAN);
            let sxx = |y: f64| d.vertical_diameter(y).map(|s| s.0).unwrap_or(f64::NAN);
            let fy = t * integrate(&syy, -r, r, 1e-12 * p * r);
            let fx = integrate(&sxx, -r, r, 1e-12 * p * r);
            // Vertical balance of the upper half: the cut carries the load resultant (not Hondros' P).
            assert!(
                (fy + d.load_resultant()).abs() < 1e-9 * d.load_resultant(),
                "α0 = {alpha}: {fy} vs −{}",
                d.load_resultant()
            );
            // Horizontal balance of the left half: the radial pressure pushes each half of each arc
            // sideways by p R t (1 − cos α0), so the cut carries −2 p R (1 − cos α0) per unit thickness,
            // O(α0²) and tending to zero for a concentrated load.
            let want = -2.0 * p * r * (1.0 - alpha.cos());
            assert!(
                (fx - want).abs() < 1e-9 * want.abs(),
                "α0 = {alpha}: {fx} vs {want}"
            );
        }
    }
}
