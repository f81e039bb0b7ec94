//! czfem: implicit finite elements with zero-thickness cohesive interfaces on every inter-element edge,
//! for quasi-static fracture of soft rock and other quasi-brittle solids.
//!
//! Units are SI throughout: m, Pa, N, J/m² (fracture energies), Pa/m (interface stiffnesses).
//! Tension is positive.

pub mod analytical;
pub mod element;
pub mod law;
pub mod mesh;
pub mod output;
