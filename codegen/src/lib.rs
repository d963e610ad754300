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

mod build;
pub mod control;
pub mod emit;
pub mod expr;
pub mod mechanics;
pub mod model;
mod names;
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
    let written = write_all_or_nothing(&[(path, text)]).map_err(|(_, e)| e)?;
    Ok(written[0])
}

/// Writes a set of files all or nothing: each text goes to a temporary file beside its target
/// (files that already hold their text are left alone); only when every temporary file is
/// complete are they renamed over their targets. On any failure the temporary files are
/// removed and no target has changed; the error names the path that failed. Returns, per
/// file, whether it was written.
pub fn write_all_or_nothing(
    files: &[(&std::path::Path, &str)],
) -> Result<Vec<bool>, (std::path::PathBuf, std::io::Error)> {
    use std::path::PathBuf;
    let mut pending: Vec<(PathBuf, &std::path::Path)> = Vec::new();
    let mut written = Vec::with_capacity(files.len());
    let cleanup = |pending: &[(PathBuf, &std::path::Path)]| {
        for (tmp, _) in pending {
            let _ = std::fs::remove_file(tmp);
        }
    };
    for (path, text) in files {
        if std::fs::read(path).is_ok_and(|old| old == text.as_bytes()) {
            written.push(false);
            continue;
        }
        if path.is_dir() {
            cleanup(&pending);
            return Err((
                path.to_path_buf(),
                std::io::Error::other("is a directory, not a file"),
            ));
        }
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let tmp = path.with_file_name(format!(".{name}.tmp{}", std::process::id()));
        if let Err(e) = std::fs::write(&tmp, text) {
            let _ = std::fs::remove_file(&tmp);
            cleanup(&pending);
            return Err((path.to_path_buf(), e));
        }
        pending.push((tmp, path));
        written.push(true);
    }
    for (k, (tmp, path)) in pending.iter().enumerate() {
        if let Err(e) = std::fs::rename(tmp, path) {
            cleanup(&pending[k..]);
            return Err((path.to_path_buf(), e));
        }
    }
    Ok(written)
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
