//! arm-codegen: from a RON robot-arm model to verified dynamics code.
//!
//! The pipeline runs one way:
//!
//! 1. [`model`] parses and validates a RON file (the only stage that can fail on user input);
//! 2. [`mechanics`] derives, in the symbolic engine [`expr`], the mass matrix M(q), the
//!    Coriolis terms C(q,q̇)q̇, gravity G(q), the energies and the Lagrangian;
//! 3. [`program`] lowers a set of named outputs to straight-line programs (shared
//!    temporaries = CSE) that an interpreter runs and emitters print.
//!
//! ```
//! use arm_codegen::{analyze, program::Inputs};
//!
//! let text = r#"(
//!     name: "pendulum",
//!     gravity: (0.0, -9.81, 0.0),
//!     links: [(name: "base"), (name: "bob", mass: 2.0, com: (0.5, 0.0, 0.0))],
//!     joints: [(name: "pivot", parent: "base", child: "bob", axis: (0.0, 0.0, 1.0))],
//!     end_effector: (link: "bob", point: (0.5, 0.0, 0.0)),
//! )"#;
//! let analysis = analyze(arm_codegen::model::Model::parse(text, "pendulum.ron").unwrap());
//! let m = analysis.functions.get("mass_matrix").unwrap().run(&Inputs { q: &[0.3], ..Default::default() }).unwrap();
//! assert!((m[0][0] - 2.0 * 0.5 * 0.5).abs() < 1e-15); // m l²
//! ```
#![warn(missing_docs)]

mod analysis;
mod build;
pub mod control;
pub mod emit;
pub mod expr;
pub mod identify;
mod io;
#[cfg(test)]
mod layering;
pub mod mechanics;
pub mod model;
mod names;
pub mod program;
#[cfg(feature = "report")]
pub mod report;
mod text;

pub use analysis::{analyze, analyze_with, Analysis};
pub use build::{Build, BuildError};
pub use emit::Precision;
pub use io::{same_file, write_all_or_nothing, write_if_changed};
