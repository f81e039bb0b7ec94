//! Closed-form solutions shared by tests, benches and validation.
pub mod single_interface;
