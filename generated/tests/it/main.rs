//! arm-generated's integration tests, one binary (each file a module).

mod hostile_text;
mod macro_matches_build;
mod stub;
