//! czfem: implicit finite elements with zero-thickness cohesive interfaces on every inter-element edge,
//! for quasi-static fracture of soft rock and other quasi-brittle solids.
//!
//! Units are SI throughout: m, Pa, N, J/m² (fracture energies), Pa/m (interface stiffnesses).
//! Tension is positive.

// Index loops over small fixed ranges (nodes, components) read like the equations they implement.
#![allow(clippy::needless_range_loop)]

pub mod analytical;
pub mod assembly;
pub mod bench;
pub mod blocks;
pub mod case;
pub mod cracks;
pub mod element;
pub mod law;
pub mod law_path_cli;
pub mod linsolve;
pub mod mesh;
pub mod model;
pub mod output;
pub mod run;
pub mod solver;
pub mod study;
