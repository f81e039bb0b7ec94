//! Law-point driver: runs one GBK integration point along a prescribed path (CSV in, CSV out).
//!
//! Input CSV: a header naming, per component, what each row prescribes — normal `u_n` (m) **or** `sigma`
//! (Pa), shear `u_s` (m) **or** `tau` (Pa) — and optionally `substeps` (default [`DEFAULT_SUBSTEPS`]). Each
//! row is a target reached from the end of the previous row by linear subdivision; a prescribed stress starts
//! from the traction reached so far. Components with a prescribed stress are solved for by a local Newton on
//! the free jump components with the law tangent (bracketed in 1-D), or the run stops with
//! [`LawError::Unreachable`]. Blank lines and lines starting with `#` are ignored.
//!
//! ```text
//! sigma,u_s,substeps
//! -2e6,0,10          # compress to σ = −2 MPa at zero slip
//! -2e6,2e-4,400      # shear at held σ
//! ```
//!
//! Output CSV columns: `step,u_n,u_s,sigma,tau,kappa,damage,u_pn,u_ps,u_fc,D,dissipated,stored,regime`,
//! one row per converged substep, step 0 being the virgin state.

use std::path::Path;

use nalgebra::{Matrix2, Vector2};

use super::gbk::{
    gbk_damage, gbk_elastic, gbk_stored_energy, gbk_update, GbkParams, GbkResponse, GbkState,
    Regime,
};
use super::LawError;

/// Substeps per row when the `substeps` column is absent.
pub const DEFAULT_SUBSTEPS: usize = 20;
const MAX_NEWTON: usize = 50;
const MAX_EXPAND: usize = 200;

/// What one component of a row prescribes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Control {
    /// Jump component (m).
    Jump(f64),
    /// Traction component (Pa).
    Traction(f64),
}

impl Control {
    fn value(self) -> f64 {
        match self {
            Control::Jump(v) | Control::Traction(v) => v,
        }
    }
}

/// One row of a path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathTarget {
    /// Normal component: `u_n` or `sigma`.
    pub normal: Control,
    /// Shear component: `u_s` or `tau`.
    pub shear: Control,
    /// Linear subdivisions of the row (≥ 1).
    pub substeps: usize,
    /// Line in the CSV (0 when built in code).
    pub line: usize,
}

impl PathTarget {
    /// A row built in code.
    pub fn new(normal: Control, shear: Control, substeps: usize) -> Self {
        PathTarget {
            normal,
            shear,
            substeps,
            line: 0,
        }
    }
}

/// One converged point of a path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathPoint {
    /// 0 for the virgin state, then 1, 2, … per substep.
    pub step: usize,
    /// Row of the path this point belongs to (`None` for step 0).
    pub row: Option<usize>,
    /// Jump (u_n, u_s) (m).
    pub jump: Vector2<f64>,
    /// Traction (σ, τ) (Pa).
    pub traction: Vector2<f64>,
    /// Committed state after the step.
    pub state: GbkState,
    /// [`gbk_damage`] of the state.
    pub damage: f64,
    /// Dissipation increment of the step (J/m²).
    pub dissipation: f64,
    /// Σ ΔD so far (J/m²).
    pub dissipated: f64,
    /// ψ(u; q) (J/m²).
    pub stored: f64,
    /// ∫ t·du so far, trapezoid rule (J/m²).
    pub work: f64,
    /// Regime of the step.
    pub regime: Regime,
    /// Consistent tangent of the step (Pa/m).
    pub tangent: Matrix2<f64>,
}

/// Read a path CSV (see the module documentation).
pub fn read_path_csv(path: impl AsRef<Path>) -> Result<Vec<PathTarget>, LawError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|source| LawError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_path_csv(&text, path)
}

/// Parse the text of a path CSV; `path` only names the source in error messages.
pub fn parse_path_csv(text: &str, path: &Path) -> Result<Vec<PathTarget>, LawError> {
    let err = |line: usize, message: String| LawError::PathCsv {
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.split('#').next().unwrap_or("").trim()))
        .filter(|(_, l)| !l.is_empty());
    let Some((hline, header)) = lines.next() else {
        return Err(err(
            0,
            "empty path file: expected a header such as `u_n,u_s,substeps`".into(),
        ));
    };
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    let (mut normal, mut shear, mut sub) = (None, None, None);
    for (i, c) in cols.iter().enumerate() {
        let slot = match *c {
            "u_n" | "sigma" => &mut normal,
            "u_s" | "tau" => &mut shear,
            "substeps" => &mut sub,
            other => {
                return Err(err(
                    hline,
                    format!(
                    "unknown column `{other}`: allowed are u_n or sigma, u_s or tau, and substeps"
                ),
                ))
            }
        };
        if slot.is_some() {
            return Err(err(
                hline,
                format!("column `{c}` conflicts with an earlier column for the same component"),
            ));
        }
        *slot = Some((i, *c));
    }
    let (Some((ni, nname)), Some((si, sname))) = (normal, shear) else {
        return Err(err(hline, "the header must name one normal column (u_n or sigma) and one shear column (u_s or tau)".into()));
    };
    let mut out = Vec::new();
    for (line, l) in lines {
        let fields: Vec<&str> = l.split(',').map(str::trim).collect();
        if fields.len() != cols.len() {
            return Err(err(
                line,
                format!("expected {} fields, found {}", cols.len(), fields.len()),
            ));
        }
        let num = |i: usize, name: &str| -> Result<f64, LawError> {
            let f = fields.get(i).copied().unwrap_or("");
            match f.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(err(
                    line,
                    format!("column `{name}`: `{f}` is not a finite number"),
                )),
            }
        };
        let nv = num(ni, nname)?;
        let sv = num(si, sname)?;
        let substeps = match sub {
            Some((i, _)) => {
                let f = fields.get(i).copied().unwrap_or("");
                match f.parse::<usize>() {
                    Ok(n) if n >= 1 => n,
                    _ => {
                        return Err(err(
                            line,
                            format!("column `substeps`: `{f}` is not an integer ≥ 1"),
                        ))
                    }
                }
            }
            None => DEFAULT_SUBSTEPS,
        };
        let normal = if nname == "u_n" {
            Control::Jump(nv)
        } else {
            Control::Traction(nv)
        };
        let shear = if sname == "u_s" {
            Control::Jump(sv)
        } else {
            Control::Traction(sv)
        };
        out.push(PathTarget {
            normal,
            shear,
            substeps,
            line,
        });
    }
    if out.is_empty() {
        return Err(err(hline, "the path has a header but no rows".into()));
    }
    Ok(out)
}

fn point0(p: &GbkParams) -> PathPoint {
    let state = GbkState::default();
    PathPoint {
        step: 0,
        row: None,
        jump: Vector2::zeros(),
        traction: Vector2::zeros(),
        state,
        damage: 0.0,
        dissipation: 0.0,
        dissipated: 0.0,
        stored: 0.0,
        work: 0.0,
        regime: Regime::Elastic,
        tangent: Matrix2::new(p.kn(), 0.0, 0.0, p.ks()),
    }
}

/// Run one point along `targets` from the virgin state; returns step 0 and one point per substep.
pub fn run_law_path(p: &GbkParams, targets: &[PathTarget]) -> Result<Vec<PathPoint>, LawError> {
    let mut points = vec![point0(p)];
    let mut last = points[0];
    for (row, target) in targets.iter().enumerate() {
        let start_u = last.jump;
        let start_t = last.traction;
        let ctl = [target.normal, target.shear];
        let n = target.substeps.max(1);
        for k in 1..=n {
            let frac = k as f64 / n as f64;
            let mut goal = [0.0; 2];
            let mut free = [false; 2];
            for i in 0..2 {
                let (start, is_free) = match ctl[i] {
                    Control::Jump(_) => (start_u[i], false),
                    Control::Traction(_) => (start_t[i], true),
                };
                goal[i] = start + frac * (ctl[i].value() - start);
                free[i] = is_free;
            }
            let unreachable = |message: String| LawError::Unreachable {
                row,
                line: target.line,
                substep: k,
                message,
            };
            let (u, resp) = solve_substep(p, &last, goal, free).map_err(unreachable)?;
            let work = last.work + 0.5 * (last.traction + resp.traction).dot(&(u - last.jump));
            let pt = PathPoint {
                step: last.step + 1,
                row: Some(row),
                jump: u,
                traction: resp.traction,
                state: resp.state,
                damage: gbk_damage(p, &resp.state),
                dissipation: resp.dissipation,
                dissipated: last.dissipated + resp.dissipation,
                stored: gbk_stored_energy(p, &resp.state, u),
                work,
                regime: resp.regime,
                tangent: resp.tangent,
            };
            points.push(pt);
            last = pt;
        }
    }
    Ok(points)
}

/// Find the jump that meets `goal` (jump where `!free[i]`, traction where `free[i]`) from the committed point.
fn solve_substep(
    p: &GbkParams,
    last: &PathPoint,
    goal: [f64; 2],
    free: [bool; 2],
) -> Result<(Vector2<f64>, GbkResponse), String> {
    let s = Substep {
        p,
        last,
        goal,
        free,
    };
    // predictor from the last tangent
    let mut u = last.jump;
    let mut du_p = Vector2::zeros();
    for i in 0..2 {
        if !free[i] {
            u[i] = goal[i];
            du_p[i] = goal[i] - last.jump[i];
        }
    }
    let nfree = free.iter().filter(|&&f| f).count();
    if nfree == 0 {
        return Ok((u, s.eval(u)?));
    }
    // Predictors from the last consistent tangent (continued loading) and from the elastic tangent at the
    // committed state (unloading); Newton starts from the one with the smaller residual.
    let elastic = gbk_elastic(p, &last.state, last.jump).1;
    let predict = |c: &Matrix2<f64>| -> Vector2<f64> {
        let mut v = u;
        let rhs = Vector2::new(goal[0] - last.traction.x, goal[1] - last.traction.y) - c * du_p;
        if nfree == 1 {
            let i = if free[0] { 0 } else { 1 };
            if c[(i, i)] > 0.0 {
                v[i] += rhs[i] / c[(i, i)];
            }
        } else if let Some(inv) = c.try_inverse() {
            v += inv * rhs;
        }
        v
    };
    let mut start: Option<(f64, Vector2<f64>, GbkResponse)> = None;
    for c in [last.tangent, elastic] {
        let v = predict(&c);
        let r = s.eval(v)?;
        let n = s.residual(&r).norm();
        if start.as_ref().is_none_or(|(b, _, _)| n < *b) {
            start = Some((n, v, r));
        }
    }
    if let Some((_, v, _)) = start {
        u = v;
    }
    if nfree == 1 {
        s.one_free(u, if free[0] { 0 } else { 1 })
    } else {
        s.both_free(u)
    }
}

/// One substep of the law-point driver: reach `goal` (jump where `!free[i]`, traction where `free[i]`) from
/// the committed point `last`.
struct Substep<'a> {
    p: &'a GbkParams,
    last: &'a PathPoint,
    goal: [f64; 2],
    free: [bool; 2],
}

impl Substep<'_> {
    /// The law's response to jump `u` from the committed state.
    fn eval(&self, u: Vector2<f64>) -> Result<GbkResponse, String> {
        gbk_update(self.p, &self.last.state, u).map_err(|e| e.to_string())
    }

    /// Traction tolerance (Pa) at jump `u`.
    fn tol(&self, u: &Vector2<f64>) -> f64 {
        let (p, goal) = (self.p, self.goal);
        let scale = p.c0().max(goal[0].abs()).max(goal[1].abs());
        (1e-12 * scale).max(64.0 * f64::EPSILON * (p.kn() * u.x.abs() + p.ks() * u.y.abs()))
    }

    /// Traction residual on the free components.
    fn residual(&self, r: &GbkResponse) -> Vector2<f64> {
        let (free, goal) = (self.free, self.goal);
        Vector2::new(
            if free[0] { r.traction.x - goal[0] } else { 0.0 },
            if free[1] { r.traction.y - goal[1] } else { 0.0 },
        )
    }

    /// Only component `i` free: Newton from `u`, then a bracketed search from the best Newton iterate.
    fn one_free(
        &self,
        mut u: Vector2<f64>,
        i: usize,
    ) -> Result<(Vector2<f64>, GbkResponse), String> {
        // Newton on the free component
        let mut best: Option<(Vector2<f64>, GbkResponse)> = None;
        for _ in 0..MAX_NEWTON {
            let r = self.eval(u)?;
            let res = self.residual(&r)[i];
            if res.abs() <= self.tol(&u) {
                return Ok((u, r));
            }
            let better = best.is_none_or(|(_, b)| res.abs() < self.residual(&b)[i].abs());
            if better {
                best = Some((u, r));
            }
            let d = r.tangent[(i, i)];
            if d.is_nan() || d <= 0.0 {
                break;
            }
            u[i] -= res / d;
        }
        let (u0, r0) = match best {
            Some(b) => b,
            None => (u, self.eval(u)?),
        };
        self.bracketed(u0, r0, i)
    }

    /// Bracketed fallback on the free component `i` from `(u0, r0)`: expand until the residual changes sign,
    /// then find the root.
    fn bracketed(
        &self,
        u0: Vector2<f64>,
        r0: GbkResponse,
        i: usize,
    ) -> Result<(Vector2<f64>, GbkResponse), String> {
        let (p, goal) = (self.p, self.goal);
        let kdiag = [p.kn(), p.ks()];
        let f0 = self.residual(&r0)[i];
        let dir = if f0 > 0.0 { -1.0 } else { 1.0 };
        let mut h = (f0.abs() / kdiag[i]).max(1e-6 * (u0[i].abs() + p.sigma_t0() / kdiag[i]));
        let mut ub = u0;
        let mut fb = f0;
        let mut reached = r0.traction[i];
        for _ in 0..MAX_EXPAND {
            let mut v = u0;
            v[i] = u0[i] + dir * h;
            // a jump the law refuses as too large ends the search: the target is out of reach
            let Ok(rb) = self.eval(v) else { break };
            ub = v;
            fb = self.residual(&rb)[i];
            reached = if dir > 0.0 {
                reached.max(rb.traction[i])
            } else {
                reached.min(rb.traction[i])
            };
            if (fb > 0.0) != (f0 > 0.0) || fb == 0.0 {
                break;
            }
            h *= 2.0;
        }
        let name = if i == 0 { "sigma" } else { "tau" };
        if (fb > 0.0) == (f0 > 0.0) && fb != 0.0 {
            return Err(format!(
                "prescribed {name} = {:e} Pa cannot be reached: the point gives at most {reached:e} Pa \
                 along the free jump component (strength exceeded or exhausted)",
                goal[i]
            ));
        }
        let mut evals_ok = true;
        let f = |x: f64| {
            let mut v = u0;
            v[i] = x;
            match self.eval(v) {
                Ok(r) => self.residual(&r)[i],
                Err(_) => {
                    evals_ok = false;
                    0.0
                }
            }
        };
        let x = crate::law::gbk::find_root_bracketed(
            f,
            u0[i],
            ub[i],
            f0,
            fb,
            4.0 * f64::EPSILON * ub[i].abs().max(u0[i].abs()),
        );
        if !evals_ok {
            return Err("the law failed while bracketing the free jump component".to_string());
        }
        let mut v = u0;
        v[i] = x;
        let r = self.eval(v)?;
        let res = self.residual(&r)[i];
        if res.abs() <= self.tol(&v).max(1e-9 * p.c0()) {
            return Ok((v, r));
        }
        Err(format!(
            "prescribed {name} = {:e} Pa lies in a jump of the response (closest {:e} Pa at {name}-jump {x:e} m)",
            goal[i],
            r.traction[i]
        ))
    }

    /// Both components free: damped Newton from `u`.
    fn both_free(&self, mut u: Vector2<f64>) -> Result<(Vector2<f64>, GbkResponse), String> {
        let mut r = self.eval(u)?;
        for _ in 0..MAX_NEWTON {
            let res = self.residual(&r);
            if res.amax() <= self.tol(&u) {
                return Ok((u, r));
            }
            let Some(inv) = r.tangent.try_inverse() else {
                break;
            };
            let step = inv * res;
            let mut alpha = 1.0;
            let mut improved = false;
            for _ in 0..30 {
                let v = u - step * alpha;
                let rv = self.eval(v)?;
                if self.residual(&rv).norm() < res.norm() {
                    u = v;
                    r = rv;
                    improved = true;
                    break;
                }
                alpha *= 0.5;
            }
            if !improved {
                break;
            }
        }
        let goal = self.goal;
        Err(format!(
            "prescribed traction ({:e}, {:e}) Pa cannot be reached (last ({:e}, {:e}) Pa): strength exceeded",
            goal[0], goal[1], r.traction.x, r.traction.y
        ))
    }
}

/// Write the points as CSV atomically ([`crate::fsio::write_atomic`]: temporary file beside the target,
/// renamed over it when complete; regular files only).
pub fn write_path_csv(path: impl AsRef<Path>, points: &[PathPoint]) -> Result<(), LawError> {
    let path = path.as_ref();
    crate::fsio::write_atomic(path, |w| {
        writeln!(
            w,
            "step,u_n,u_s,sigma,tau,kappa,damage,u_pn,u_ps,u_fc,D,dissipated,stored,regime"
        )?;
        for pt in points {
            let s = &pt.state;
            writeln!(
                w,
                "{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{}",
                pt.step,
                pt.jump.x,
                pt.jump.y,
                pt.traction.x,
                pt.traction.y,
                s.kappa,
                pt.damage,
                s.u_pn,
                s.u_ps,
                s.u_fc,
                s.d,
                pt.dissipated,
                pt.stored,
                pt.regime.name()
            )?;
        }
        Ok(())
    })
    .map_err(|e| LawError::Io {
        path: path.to_path_buf(),
        source: e.into_io(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::law::spec::CohesiveSpec;

    fn p() -> GbkParams {
        GbkParams::new(&CohesiveSpec::sr1(), 1e13, 4e12).unwrap()
    }

    #[test]
    fn parse_and_errors() {
        let path = Path::new("x.csv");
        let t = parse_path_csv(
            "# comment\nsigma, u_s ,substeps\n-1e6,0,5\n\n-1e6,1e-5,10 # shear\n",
            path,
        )
        .unwrap();
        assert_eq!(t.len(), 2);
        assert_eq!(t[0].normal, Control::Traction(-1e6));
        assert_eq!(t[1].shear, Control::Jump(1e-5));
        assert_eq!((t[1].substeps, t[1].line), (10, 5));
        let t = parse_path_csv("u_n,tau\n1e-6,0\n", path).unwrap();
        assert_eq!(t[0].substeps, DEFAULT_SUBSTEPS);
        for (text, needle) in [
            ("", "empty"),
            ("u_n,sigma\n1,2\n", "conflicts"),
            ("u_n,u_x\n1,2\n", "unknown column `u_x`"),
            ("u_n\n1\n", "one shear column"),
            ("u_n,u_s\n1,abc\n", "x.csv:2: column `u_s`"),
            ("u_n,u_s\n1\n", "expected 2 fields"),
            ("u_n,u_s,substeps\n1,2,0\n", "substeps"),
            ("u_n,u_s\n", "no rows"),
            ("u_n,u_s\n1,inf\n", "finite"),
        ] {
            let e = parse_path_csv(text, path).unwrap_err().to_string();
            assert!(e.contains(needle), "{text:?}: {e}");
        }
    }

    #[test]
    fn held_stress_is_held_and_unreachable_is_reported() {
        let p = p();
        let t = [
            PathTarget::new(Control::Traction(-2e6), Control::Jump(0.0), 4),
            PathTarget::new(Control::Traction(-2e6), Control::Jump(5e-5), 50),
        ];
        let pts = run_law_path(&p, &t).unwrap();
        assert_eq!(pts.len(), 55);
        for pt in &pts[1..] {
            let goal = if pt.step <= 4 {
                -2e6 * pt.step as f64 / 4.0
            } else {
                -2e6
            };
            assert!((pt.traction.x - goal).abs() < 1e-5, "{pt:?}");
        }
        assert!(pts.iter().any(|pt| pt.regime == Regime::CompressionShear));
        // a tensile stress above the strength cannot be held
        let t = [PathTarget::new(
            Control::Traction(2.5e6),
            Control::Jump(0.0),
            5,
        )];
        let e = run_law_path(&p, &t).unwrap_err().to_string();
        assert!(
            e.contains("cannot be reached") && e.contains("substep 5"),
            "{e}"
        );
        let t = [PathTarget::new(
            Control::Traction(1e6),
            Control::Traction(5e6),
            5,
        )];
        let e = run_law_path(&p, &t).unwrap_err().to_string();
        assert!(e.contains("cannot be reached"), "{e}");
    }

    #[test]
    fn csv_round_trip() {
        let p = p();
        let t = [PathTarget::new(Control::Jump(1e-5), Control::Jump(0.0), 10)];
        let pts = run_law_path(&p, &t).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("out.csv");
        write_path_csv(&f, &pts).unwrap();
        let text = std::fs::read_to_string(&f).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 12);
        assert_eq!(
            lines[0],
            "step,u_n,u_s,sigma,tau,kappa,damage,u_pn,u_ps,u_fc,D,dissipated,stored,regime"
        );
        assert!(lines[11].starts_with("10,1e-5,0e0,"), "{}", lines[11]);
        assert!(lines[11].ends_with(",tension"));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
