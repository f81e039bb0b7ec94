//! Closed-form solutions shared by tests, benches and validation.
