//! Softening curves `f(κ)` of the cohesive law (docs/cohesive_law.md, "Equations in brief").
//!
//! Each curve starts at the strength `f0` (Pa) at `κ = 0`, decreases monotonically, encloses the area `g`
//! (J/m² = Pa·m) and is zero beyond its end. `κ` (m) is the path length of inelastic displacement. The same
//! shape is applied to `(σt0, GfI)` and to `(c0, GfII)`.
//!
//! Derivatives are **right-sided** (the slope met when κ increases, which is the only direction κ moves):
//! at the bilinear knee the slope of the second segment, at the end of a finite curve 0.

use serde::{Deserialize, Serialize};

/// Knee of the bilinear curve: `κ1 = 0.8 g/f0`, where `f = f0/3` (Petersson).
const BILINEAR_KNEE: f64 = 0.8;
/// End of the bilinear curve: `κ2 = 3.6 g/f0`.
const BILINEAR_END: f64 = 3.6;

/// Shape of the softening curves.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Softening {
    /// `f = f0 (1 − κ/w)`, `w = 2g/f0`.
    Linear,
    /// Petersson's shape: `(0, f0)` → `(0.8 g/f0, f0/3)` → `(3.6 g/f0, 0)`.
    #[default]
    Bilinear,
    /// `f = f0 exp(−f0 κ/g)`; reaches zero only asymptotically.
    Exponential,
}

impl Softening {
    /// All shapes, for tests and loops.
    pub const ALL: [Softening; 3] = [
        Softening::Linear,
        Softening::Bilinear,
        Softening::Exponential,
    ];

    /// Lower-case name as used in case files (`"linear"`, `"bilinear"`, `"exponential"`).
    pub fn name(self) -> &'static str {
        match self {
            Softening::Linear => "linear",
            Softening::Bilinear => "bilinear",
            Softening::Exponential => "exponential",
        }
    }

    /// `f(κ)` (same unit as `f0`), `f0 > 0`, `g > 0`; `f0` for `κ ≤ 0`, zero beyond the end.
    pub fn value(self, f0: f64, g: f64, kappa: f64) -> f64 {
        if kappa <= 0.0 {
            return f0;
        }
        match self {
            Softening::Linear => {
                let w = 2.0 * g / f0;
                if kappa >= w {
                    0.0
                } else {
                    f0 * (1.0 - kappa / w)
                }
            }
            Softening::Bilinear => {
                let k1 = BILINEAR_KNEE * g / f0;
                let k2 = BILINEAR_END * g / f0;
                if kappa < k1 {
                    f0 * (1.0 - (2.0 / 3.0) * (kappa / k1))
                } else if kappa < k2 {
                    (f0 / 3.0) * ((k2 - kappa) / (k2 - k1))
                } else {
                    0.0
                }
            }
            Softening::Exponential => f0 * (-f0 * kappa / g).exp(),
        }
    }

    /// Right-sided slope `df/dκ` (unit of `f0` per m), ≤ 0; the initial slope for `κ ≤ 0`.
    pub fn slope(self, f0: f64, g: f64, kappa: f64) -> f64 {
        let kappa = kappa.max(0.0);
        match self {
            Softening::Linear => {
                let w = 2.0 * g / f0;
                if kappa >= w {
                    0.0
                } else {
                    -f0 / w
                }
            }
            Softening::Bilinear => {
                let k1 = BILINEAR_KNEE * g / f0;
                let k2 = BILINEAR_END * g / f0;
                if kappa < k1 {
                    -(2.0 / 3.0) * f0 / k1
                } else if kappa < k2 {
                    -(f0 / 3.0) / (k2 - k1)
                } else {
                    0.0
                }
            }
            Softening::Exponential => -(f0 * f0 / g) * (-f0 * kappa / g).exp(),
        }
    }

    /// κ (m) where the curve reaches zero: `2g/f0`, `3.6 g/f0`, or `f64::INFINITY` for the exponential.
    pub fn end(self, f0: f64, g: f64) -> f64 {
        match self {
            Softening::Linear => 2.0 * g / f0,
            Softening::Bilinear => BILINEAR_END * g / f0,
            Softening::Exponential => f64::INFINITY,
        }
    }

    /// Points where the slope jumps (m), in increasing order; `f64::INFINITY` pads unused entries.
    pub fn kinks(self, f0: f64, g: f64) -> [f64; 2] {
        match self {
            Softening::Linear => [2.0 * g / f0, f64::INFINITY],
            Softening::Bilinear => [BILINEAR_KNEE * g / f0, BILINEAR_END * g / f0],
            Softening::Exponential => [f64::INFINITY, f64::INFINITY],
        }
    }

    /// Index of the smooth piece that contains κ (0, 1, 2, right-continuous at kinks).
    pub fn segment(self, f0: f64, g: f64, kappa: f64) -> usize {
        self.kinks(f0, g).iter().filter(|&&k| kappa >= k).count()
    }

    /// Steepest slope in units of `f0²/(2g)` (the `s` of the snap-back guard): 1, 5/3, 2.
    pub fn steepest_slope_factor(self) -> f64 {
        match self {
            Softening::Linear => 1.0,
            Softening::Bilinear => 5.0 / 3.0,
            Softening::Exponential => 2.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const F0: f64 = 2.0e6;
    const G: f64 = 20.0;

    /// Composite Gauss–Legendre (3 points) on [a, b] with n panels.
    fn integrate(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
        let x = [-(0.6f64).sqrt(), 0.0, (0.6f64).sqrt()];
        let w = [5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0];
        let h = (b - a) / n as f64;
        (0..n)
            .map(|i| {
                let m = a + (i as f64 + 0.5) * h;
                (0..3).map(|j| w[j] * f(m + 0.5 * h * x[j])).sum::<f64>() * 0.5 * h
            })
            .sum()
    }

    #[test]
    fn area_is_the_fracture_energy() {
        for s in Softening::ALL {
            let end = if s == Softening::Exponential {
                60.0 * G / F0
            } else {
                s.end(F0, G)
            };
            // panels aligned with the kinks so the rule is exact on each linear piece
            let mut pts = vec![0.0];
            pts.extend(s.kinks(F0, G).iter().copied().filter(|k| k.is_finite()));
            if s == Softening::Exponential {
                pts.push(end);
            }
            let area: f64 = pts
                .windows(2)
                .map(|w| integrate(|k| s.value(F0, G, k), w[0], w[1], 400))
                .sum();
            assert!((area - G).abs() < 1e-9 * G, "{s:?}: area {area}");
        }
    }

    #[test]
    fn continuity_slopes_and_factor() {
        for s in Softening::ALL {
            assert_eq!(s.value(F0, G, 0.0), F0);
            assert_eq!(s.value(F0, G, -1.0), F0);
            // the steepest slope is the initial one, in units of f0²/(2g)
            let s0 = -s.slope(F0, G, 0.0) / (F0 * F0 / (2.0 * G));
            assert!((s0 - s.steepest_slope_factor()).abs() < 1e-12, "{s:?}");
            // right-sided slope agrees with a forward difference everywhere, values continuous at kinks
            let end = if s.end(F0, G).is_finite() {
                s.end(F0, G)
            } else {
                10.0 * G / F0
            };
            for i in 0..200 {
                let k = end * (i as f64 + 0.37) / 190.0;
                let h = 1e-9 * end;
                let fd = (s.value(F0, G, k + h) - s.value(F0, G, k)) / h;
                let sl = s.slope(F0, G, k);
                assert!(
                    (fd - sl).abs() <= 1e-4 * F0 * F0 / G,
                    "{s:?} at {k}: {fd} vs {sl}"
                );
                assert!(s.value(F0, G, k) >= 0.0);
            }
            for k in s.kinks(F0, G).iter().filter(|k| k.is_finite()) {
                let left = s.value(F0, G, k * (1.0 - 1e-12));
                let right = s.value(F0, G, *k);
                assert!((left - right).abs() < 1e-6 * F0, "{s:?} jump at kink {k}");
            }
        }
        assert_eq!(Softening::Linear.value(F0, G, 2.0 * G / F0), 0.0);
        assert_eq!(Softening::Bilinear.value(F0, G, 3.6 * G / F0 * 1.0001), 0.0);
        assert!((Softening::Bilinear.value(F0, G, 0.8 * G / F0) - F0 / 3.0).abs() < 1e-6);
        assert_eq!(Softening::Exponential.end(F0, G), f64::INFINITY);
        assert_eq!(Softening::Bilinear.slope(F0, G, 4.0 * G / F0), 0.0);
        assert_eq!(Softening::Bilinear.segment(F0, G, 0.8 * G / F0), 1);
        assert_eq!(Softening::Bilinear.segment(F0, G, 0.0), 0);
        assert_eq!(Softening::Linear.segment(F0, G, 5.0 * G / F0), 1);
    }

    #[test]
    fn serde_names() {
        #[derive(Deserialize)]
        struct W {
            s: Softening,
        }
        let w: W = toml::from_str("s = \"exponential\"").unwrap();
        assert_eq!(w.s, Softening::Exponential);
        assert!(toml::from_str::<W>("s = \"cubic\"").is_err());
        assert_eq!(Softening::default(), Softening::Bilinear);
    }
}
