//! The nonlinear solver: bordered Newton iterations (`newton`), path-following constraints (`control`) and
//! the stepping strategy with automatic switching, cut-back and stop rules (`path`), the release of held
//! points that overshoot (`held`), the reuse of a factorisation by chord corrections (`chord`), the run's
//! solver counters (`stats`), and the diagnosis of singular and ill-conditioned systems (`singular`).

pub mod chord;
pub mod control;
pub mod held;
pub mod newton;
pub mod path;
pub mod secant;
pub mod singular;
pub mod stats;
