//! Closed-form solutions shared by tests, benches and validation.

pub mod bar;
pub mod hondros;
pub mod single_interface;
