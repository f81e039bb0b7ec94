//! Constitutive laws: bulk elasticity and the GBK mixed-mode cohesive law.
