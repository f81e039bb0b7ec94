//! Errors of the cohesive law, its parameters and the law-point driver.

use std::path::PathBuf;

/// Everything that can go wrong in `law::spec`, `law::gbk` and `law::path`.
#[derive(Debug, thiserror::Error)]
pub enum LawError {
    /// A parameter is out of its admissible range.
    #[error("invalid cohesive parameter `{name}` = {value:e}: {requirement}")]
    InvalidParameter {
        /// Case-file key of the parameter.
        name: &'static str,
        /// The value given (or derived).
        value: f64,
        /// What it must satisfy.
        requirement: String,
    },
    /// The interface stiffness is below the local snap-back guard ([`crate::law::guard`]).
    #[error(
        "local snap-back guard: `{name}` = {value:e} Pa/m is below {required:e} Pa/m \
         (= 1.15·s·f0²/(2G) with s = {s} for {softening} softening, f0 = {f0:e} Pa, G = {g} J/m²{extra}); \
         a single interface point would snap back under its own jump. Raise the stiffness \
         (larger alpha, smaller eta, larger kn/ks) or the fracture energy"
    )]
    SnapBack {
        /// `kn` or `ks`.
        name: &'static str,
        /// Stiffness given (Pa/m).
        value: f64,
        /// Smallest admissible stiffness (Pa/m).
        required: f64,
        /// Steepest-slope factor of the softening shape.
        s: f64,
        /// Softening shape name.
        softening: &'static str,
        /// Strength of the governing curve (Pa).
        f0: f64,
        /// Fracture energy of the governing curve (J/m²).
        g: f64,
        /// Extra context (e.g. the tension cap).
        extra: &'static str,
    },
    /// The `stiffness` table is malformed or cannot be resolved.
    #[error("invalid cohesive stiffness: {0}")]
    Stiffness(String),
    /// `GbkParams` was requested for a material whose cohesive law is not "gbk".
    #[error("cohesive law is `{0}`, not `gbk`: no GBK parameters to build")]
    NotGbk(&'static str),
    /// A jump or committed state that cannot be evaluated.
    #[error("GBK update refused: {reason} (jump u = ({un:e}, {us:e}) m, committed state {state})")]
    BadInput {
        /// What is wrong.
        reason: &'static str,
        /// Normal jump (m).
        un: f64,
        /// Shear jump (m).
        us: f64,
        /// Debug print of the committed state.
        state: String,
    },
    /// The local return mapping did not converge (should not happen; reported with full context).
    #[error("GBK return mapping failed: {reason} (jump u = ({un:e}, {us:e}) m, trial traction ({st:e}, {tt:e}) Pa, committed state {state})")]
    ReturnFailed {
        /// What failed.
        reason: String,
        /// Normal jump (m).
        un: f64,
        /// Shear jump (m).
        us: f64,
        /// Trial normal traction (Pa).
        st: f64,
        /// Trial shear traction (Pa).
        tt: f64,
        /// Debug print of the committed state.
        state: String,
    },
    /// Reading or writing a path CSV failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// File concerned.
        path: PathBuf,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A path CSV is malformed.
    #[error("{}:{line}: {message}", path.display())]
    PathCsv {
        /// File concerned.
        path: PathBuf,
        /// 1-based line number (0 for the file as a whole).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The law-point driver could not reach a prescribed target.
    #[error("law path: row {row} (input line {line}), substep {substep}: {message}")]
    Unreachable {
        /// 0-based target row.
        row: usize,
        /// Line of the row in its CSV (0 when built in code).
        line: usize,
        /// 1-based substep within the row.
        substep: usize,
        /// What could not be reached.
        message: String,
    },
}
