//! How a run ends: completed by a stop rule, or stopped for a reason. The text of an [`Outcome`] is the
//! `status` of summary.json and the report (`"completed"` or `"stopped: <reason>"`).

use super::Mode;
use std::fmt;

/// How a run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// A stop rule or the last control target ended the run.
    Completed(StopRule),
    /// The run could not go on; its results so far are written.
    Stopped(StopReason),
}

impl Outcome {
    pub fn completed(&self) -> bool {
        matches!(self, Outcome::Completed(_))
    }
}

impl fmt::Display for Outcome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Outcome::Completed(_) => f.write_str("completed"),
            Outcome::Stopped(reason) => write!(f, "stopped: {reason}"),
        }
    }
}

/// The rule that completed a run (`[stop]`, `control.targets`, `control.target_load_factor`).
#[derive(Clone, Debug, PartialEq)]
pub enum StopRule {
    /// The last of `control.targets`.
    LastTarget,
    /// The load factor of load control (`control.target_load_factor`, or 1 for an elastic model).
    TargetLoadFactor(f64),
    /// `stop.load_fraction`: the load fell below this fraction of the peak after it.
    LoadFraction(f64),
    /// `stop.monitor_limit` (m).
    MonitorLimit(f64),
    /// `stop.displacement_limit` (m).
    DisplacementLimit(f64),
    /// `stop.crack_span`: the main crack's span along `axis` as a fraction of the specimen, and the limit.
    CrackSpan {
        span: f64,
        axis: &'static str,
        limit: f64,
    },
}

impl fmt::Display for StopRule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StopRule::LastTarget => f.write_str("last control target reached"),
            StopRule::TargetLoadFactor(t) => write!(f, "target load factor {t} reached"),
            StopRule::LoadFraction(x) => {
                write!(f, "load fell below {:.0} % of the peak", 100.0 * x)
            }
            StopRule::MonitorLimit(l) => write!(f, "monitor reached {l:e} m"),
            StopRule::DisplacementLimit(l) => write!(f, "platen displacement reached {l:e} m"),
            StopRule::CrackSpan { span, axis, limit } => write!(
                f,
                "the main crack spans {:.0} % of the specimen along {axis} (limit {:.0} %)",
                100.0 * span,
                100.0 * limit
            ),
        }
    }
}

/// Why a run stopped before a stop rule completed it. Loads in N, λ the load factor.
#[derive(Clone, Debug, PartialEq)]
pub enum StopReason {
    /// `stop.max_steps` reached.
    StepLimit(usize),
    /// No control mode completed the step in `attempts` attempts; `diagnosis`: the initial tangent's
    /// conditioning when it is suspect.
    NoControlMode {
        step: usize,
        attempts: usize,
        lambda: f64,
        load: f64,
        diagnosis: Option<String>,
    },
    /// A step failed after `control.max_cutbacks` halvings; `hint` says what to change.
    CutBacks {
        step: usize,
        max_cutbacks: usize,
        mode: Mode,
        lambda: f64,
        load: f64,
        failure: String,
        hint: String,
    },
    /// The energy accuracy control rejected every attempt at a step (imbalance and allowance in J).
    AccuracyRejected {
        step: usize,
        mode: Mode,
        size: f64,
        error: f64,
        allowed: f64,
        retries: usize,
        lambda: f64,
        load: f64,
    },
    /// The last `window` steps changed nothing ([`super::stop::STALL_STEPS`]).
    Stalled {
        window: usize,
        step: usize,
        load: f64,
        increment: f64,
    },
    /// A relaxation step failed at the largest damping `max_gamma` ([`super::RELAX_GAMMA_MAX`]).
    RelaxationFailed {
        max_gamma: f64,
        step: usize,
        lambda: f64,
        load: f64,
        failure: String,
    },
    /// `count` relaxations in a row ended where they started ([`super::RELAX_MAX_IN_A_ROW`]).
    RelaxationsInARow {
        count: usize,
        step: usize,
        lambda: f64,
        load: f64,
        failure: String,
    },
    /// A relaxation's out-of-balance force stopped falling for `window` relaxation steps
    /// ([`super::RELAX_STALL_STEPS`]): its first step, its smallest relative out-of-balance and the
    /// relaxation step of it, and the loose tolerance.
    RelaxationStalled {
        window: usize,
        from: usize,
        best: f64,
        best_step: usize,
        load: f64,
        relaxation_end: f64,
    },
    /// `steps` relaxation steps from step `from` found no equilibrium ([`super::RELAX_MAX_STEPS`]).
    RelaxationTooLong {
        steps: usize,
        from: usize,
        load: f64,
    },
}

impl fmt::Display for StopReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StopReason::StepLimit(n) => write!(f, "step limit of {n} reached"),
            StopReason::NoControlMode {
                step,
                attempts,
                lambda,
                load,
                diagnosis,
            } => {
                let why = diagnosis.as_ref().map_or(String::new(), |d| format!("; {d}"));
                write!(
                    f,
                    "step {step} could not be completed by any control mode after {attempts} attempts \
                     (λ = {lambda:.6e}, load {load:.6e} N){why}"
                )
            }
            StopReason::CutBacks {
                step,
                max_cutbacks,
                mode,
                lambda,
                load,
                failure,
                hint,
            } => write!(
                f,
                "step {step} did not converge after {max_cutbacks} cut-backs under {} control at \
                 λ = {lambda:.6e} (load {load:.6e} N); last failure: {failure}{hint}",
                mode.name()
            ),
            StopReason::AccuracyRejected {
                step,
                mode,
                size,
                error,
                allowed,
                retries,
                lambda,
                load,
            } => write!(
                f,
                "step {step}: the energy accuracy control rejected every attempt: \
                 the last one ({} control, increment {size:.3e}) converged with an energy \
                 imbalance of {error:.3e} J against the {allowed:.3e} J allowed, after \
                 {retries} smaller retries (λ = {lambda:.6e}, load {load:.6e} N)",
                mode.name()
            ),
            StopReason::Stalled {
                window,
                step,
                load,
                increment,
            } => write!(
                f,
                "stalled: the last {window} steps changed neither load, displacement, monitor nor \
                 dissipation by 1e-9 (step {step}, load {load:.6e} N, last increment {increment:.3e})"
            ),
            StopReason::RelaxationFailed {
                max_gamma,
                step,
                lambda,
                load,
                failure,
            } => write!(
                f,
                "step {step}: a relaxation step failed with the largest damping \
                 ({max_gamma:.0e}) at λ = {lambda:.6e} (load {load:.6e} N): {failure}"
            ),
            StopReason::RelaxationsInARow {
                count,
                step,
                lambda,
                load,
                failure,
            } => write!(
                f,
                "step {step}: {count} relaxations in a row ended where they \
                 started (an equilibrium no step beyond converges from) at λ = {lambda:.6e} \
                 (load {load:.6e} N); last failure: {failure}"
            ),
            StopReason::RelaxationStalled {
                window,
                from,
                best,
                best_step,
                load,
                relaxation_end,
            } => write!(
                f,
                "the relaxation from step {from} found no equilibrium: its \
                 out-of-balance force has not fallen below its smallest value \
                 ({best:.3e} of the load, relaxation step {best_step}) in the last \
                 {window} relaxation steps (load {load:.6e} N; an \
                 equilibrium ends a relaxation at {relaxation_end:.0e})"
            ),
            StopReason::RelaxationTooLong { steps, from, load } => write!(
                f,
                "{steps} relaxation steps from step {from} found no \
                 equilibrium at the held control value (load {load:.6e} N)"
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The status texts are part of summary.json: each variant's text, written out in full.
    #[test]
    fn outcomes_read_as_the_status_lines_of_summary_json() {
        let cases: Vec<(Outcome, &str)> = vec![
            (
                Outcome::Completed(StopRule::LoadFraction(0.2)),
                "completed",
            ),
            (
                Outcome::Stopped(StopReason::StepLimit(7)),
                "stopped: step limit of 7 reached",
            ),
            (
                Outcome::Stopped(StopReason::NoControlMode {
                    step: 12,
                    attempts: 56,
                    lambda: 0.5,
                    load: 1234.5,
                    diagnosis: Some("the tangent is singular".into()),
                }),
                "stopped: step 12 could not be completed by any control mode after 56 attempts \
                 (λ = 5.000000e-1, load 1.234500e3 N); the tangent is singular",
            ),
            (
                Outcome::Stopped(StopReason::CutBacks {
                    step: 3,
                    max_cutbacks: 10,
                    mode: Mode::Load,
                    lambda: 1.0,
                    load: 2.0,
                    failure: "diverging".into(),
                    hint: "; try auto".into(),
                }),
                "stopped: step 3 did not converge after 10 cut-backs under load control at \
                 λ = 1.000000e0 (load 2.000000e0 N); last failure: diverging; try auto",
            ),
            (
                Outcome::Stopped(StopReason::AccuracyRejected {
                    step: 4,
                    mode: Mode::Indirect,
                    size: 1e-6,
                    error: 2e-3,
                    allowed: 1e-3,
                    retries: 12,
                    lambda: 0.25,
                    load: 10.0,
                }),
                "stopped: step 4: the energy accuracy control rejected every attempt: the last one \
                 (indirect control, increment 1.000e-6) converged with an energy imbalance of 2.000e-3 J \
                 against the 1.000e-3 J allowed, after 12 smaller retries (λ = 2.500000e-1, load \
                 1.000000e1 N)",
            ),
            (
                Outcome::Stopped(StopReason::Stalled {
                    window: 50,
                    step: 99,
                    load: 3.0,
                    increment: 1e-40,
                }),
                "stopped: stalled: the last 50 steps changed neither load, displacement, monitor nor \
                 dissipation by 1e-9 (step 99, load 3.000000e0 N, last increment 1.000e-40)",
            ),
            (
                Outcome::Stopped(StopReason::RelaxationFailed {
                    max_gamma: 1e6,
                    step: 5,
                    lambda: 1.0,
                    load: 1.0,
                    failure: "x".into(),
                }),
                "stopped: step 5: a relaxation step failed with the largest damping (1e6) at \
                 λ = 1.000000e0 (load 1.000000e0 N): x",
            ),
            (
                Outcome::Stopped(StopReason::RelaxationsInARow {
                    count: 3,
                    step: 5,
                    lambda: 1.0,
                    load: 1.0,
                    failure: "x".into(),
                }),
                "stopped: step 5: 3 relaxations in a row ended where they started (an equilibrium no \
                 step beyond converges from) at λ = 1.000000e0 (load 1.000000e0 N); last failure: x",
            ),
            (
                Outcome::Stopped(StopReason::RelaxationStalled {
                    window: 200,
                    from: 40,
                    best: 2e-3,
                    best_step: 17,
                    load: 1.0,
                    relaxation_end: 1e-4,
                }),
                "stopped: the relaxation from step 40 found no equilibrium: its out-of-balance force \
                 has not fallen below its smallest value (2.000e-3 of the load, relaxation step 17) in \
                 the last 200 relaxation steps (load 1.000000e0 N; an equilibrium ends a relaxation at \
                 1e-4)",
            ),
            (
                Outcome::Stopped(StopReason::RelaxationTooLong {
                    steps: 2000,
                    from: 8,
                    load: 1.0,
                }),
                "stopped: 2000 relaxation steps from step 8 found no equilibrium at the held control \
                 value (load 1.000000e0 N)",
            ),
        ];
        for (outcome, text) in cases {
            assert_eq!(outcome.to_string(), text);
            assert_eq!(outcome.completed(), text == "completed");
        }
    }

    #[test]
    fn stop_rules_say_which_limit_ended_the_run() {
        assert_eq!(
            StopRule::LastTarget.to_string(),
            "last control target reached"
        );
        assert_eq!(
            StopRule::TargetLoadFactor(1.0).to_string(),
            "target load factor 1 reached"
        );
        assert_eq!(
            StopRule::LoadFraction(0.2).to_string(),
            "load fell below 20 % of the peak"
        );
        assert_eq!(
            StopRule::MonitorLimit(1e-4).to_string(),
            "monitor reached 1e-4 m"
        );
        assert_eq!(
            StopRule::DisplacementLimit(2.5e-4).to_string(),
            "platen displacement reached 2.5e-4 m"
        );
        let span = StopRule::CrackSpan {
            span: 0.861,
            axis: "y",
            limit: 0.8,
        };
        assert_eq!(
            span.to_string(),
            "the main crack spans 86 % of the specimen along y (limit 80 %)"
        );
    }
}
