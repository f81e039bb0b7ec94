//! czfem: implicit finite elements with zero-thickness cohesive interfaces on every inter-element edge,
//! for quasi-static fracture of soft rock and other quasi-brittle solids.
//!
//! Units are SI throughout: m, Pa, N, J/m² (fracture energies), Pa/m (interface stiffnesses).
//! Tension is positive.
//!
//! # Crate map
//!
//! A run goes case → mesh → laced mesh → model → path following → outputs; dependencies point down this list
//! (tests/architecture.rs checks that no module depends on another in a cycle).
//!
//! - [`case`]: the TOML case file, its schema and its validation.
//! - [`mesh`]: Gmsh meshes read and generated, and the interfaces inserted on their edges (the laced mesh).
//! - [`law`]: constitutive laws: bulk elasticity, the GBK cohesive law, its parameters and the law-point driver.
//! - [`element`]: element kernels: the constant-strain triangle and the zero-thickness interface.
//! - [`model`]: the discrete model: DOF map, platens, loads, monitors and the law of every interface.
//! - [`assembly`]: the tangent stiffness, internal force and energies of a model.
//! - [`linsolve`]: sparse direct solvers: faer's Cholesky and LU, and the multifrontal LU (its solves in
//!   `frontal::solve`, partial refactorisation in `partial`), the fill-reducing orderings.
//! - [`solver`]: Newton iterations, path-following constraints and the step loop.
//! - [`cracks`]: crack classification of interface states.
//! - [`output`]: VTU/PVD, CSV, figures, summary and report writers.
//! - [`run`]: one case from file to outputs.
//! - [`study`]: mesh-convergence studies over element sizes and seeds.
//! - [`law_path_cli`]: `czfem law-path`, one cohesive point driven along a prescribed path.
//! - [`bench`](mod@bench): the performance benchmark of assembly and factorisation.
//! - [`analytical`]: closed forms the tests and validations compare against.

// Index loops over small fixed ranges (nodes, components) read like the equations they implement.
#![allow(clippy::needless_range_loop)]
// No function over 150 lines (clippy.toml): enforced by CI's `-D warnings`.
#![warn(clippy::too_many_lines)]

pub mod analytical;
pub mod assembly;
pub mod bench;
pub mod blocks;
pub mod case;
pub mod cracks;
pub mod element;
pub mod fsio;
pub mod law;
pub mod law_path_cli;
pub mod linsolve;
pub mod mesh;
pub mod model;
pub mod output;
pub mod run;
pub mod solver;
pub mod study;
