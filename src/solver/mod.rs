//! The nonlinear solver: bordered Newton iterations (`newton`), path-following constraints (`control`) and
//! the stepping strategy with automatic switching, cut-back and stop rules (`path`).

pub mod control;
pub mod newton;
pub mod path;
