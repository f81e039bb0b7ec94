//! Constitutive laws: bulk elasticity and the GBK mixed-mode cohesive law.

pub mod elastic;
pub mod error;
pub mod gbk;
pub mod guard;
pub mod path;
pub mod softening;
pub mod spec;

pub use error::LawError;
