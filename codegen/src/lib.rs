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
//! let m = analysis.functions.get("mass_matrix").run(&Inputs { q: &[0.3], ..Default::default() }).unwrap();
//! assert!((m[0][0] - 2.0 * 0.5 * 0.5).abs() < 1e-15); // m l²
//! ```
#![warn(missing_docs)]

mod build;
pub mod control;
pub mod emit;
pub mod expr;
pub mod mechanics;
pub mod model;
pub mod program;
#[cfg(feature = "report")]
pub mod report;
mod text;

pub use build::{Build, BuildError};
pub use emit::Precision;
use mechanics::Derivation;
use model::Model;
use program::FunctionSet;

/// Writes `text` to `path` unless the file already holds exactly that text (so build
/// scripts do not touch timestamps needlessly). The text goes to a temporary file beside the
/// target first and is renamed over it, so a reader never sees a half-written file.
pub fn write_if_changed(path: &std::path::Path, text: &str) -> std::io::Result<bool> {
    if std::fs::read(path).is_ok_and(|old| old == text.as_bytes()) {
        return Ok(false);
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp{}", std::process::id()));
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })?;
    Ok(true)
}

/// A model with its derivation and lowered functions.
pub struct Analysis {
    /// The validated model.
    pub model: Model,
    /// The symbolic derivation (owns the expression pool).
    pub derivation: Derivation,
    /// The lowered functions.
    pub functions: FunctionSet,
    /// The controller baked into the generated code, for models with a controller section;
    /// `Err` when no stabilising design exists (then no control functions are emitted).
    pub control: Option<Result<control::emitted::ControlConstants, String>>,
}

/// Derives and lowers a validated model. Infallible: every input problem was caught by
/// validation.
pub fn analyze(model: Model) -> Analysis {
    let form = model.derivation.into();
    analyze_with(model, form)
}

/// [`analyze`] with the derivation forms chosen explicitly (see [`mechanics::FormChoice`]).
pub fn analyze_with(model: Model, form: mechanics::FormChoice) -> Analysis {
    let mut derivation = mechanics::derive_with(&model, form);
    let functions = program::build_functions(&model, &mut derivation);
    let mut analysis = Analysis {
        model,
        derivation,
        functions,
        control: None,
    };
    analysis.control = control::emitted::design_constants(&analysis);
    if let Some(Ok(c)) = analysis.control.clone() {
        control::emitted::append_programs(&mut analysis, &c);
    }
    analysis
}
