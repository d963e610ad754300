//! The code armgen generates for every model in `models/`, compiled as a crate: one module
//! per model, produced by `build.rs` through `arm_codegen::Build` (the prost-build style
//! API), exactly as a downstream crate would get it.
//!
//! `c/` holds the checked-in C header for the Arduino (float) and an example sketch; a test
//! in `arm-tests` fails, with the command that regenerates them, when they are stale.

include!(concat!(env!("OUT_DIR"), "/models.rs"));

/// The paper's arm once more, expanded by the `arm_model!` proc macro instead of `build.rs`.
/// Both paths print the same emitter text (the identification functions too, as build.rs
/// asks for them), so `via_macro::sofyan3dof` and [`sofyan3dof`] are
/// the same code; `tests/macro_matches_build.rs` checks that they compute the same bits.
pub mod via_macro {
    arm_macros::arm_model!("../models/sofyan3dof.ron", identification = true);
}

/// The pendulum expanded by `arm_model!` with a setting: `f32` code (what
/// `Build::precision(Precision::F32)` gives a build script).
pub mod via_macro_f32 {
    arm_macros::arm_model!("../models/pendulum.ron", precision = f32);
}
