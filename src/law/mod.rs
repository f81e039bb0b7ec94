//! Constitutive laws: bulk elasticity and the GBK mixed-mode cohesive law.

pub mod elastic;
pub mod gbk;
pub mod path;
pub mod softening;
pub mod spec;
