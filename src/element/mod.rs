//! Element kernels: the constant-strain triangle and the zero-thickness interface.

pub mod interface;
pub mod triangle;
