//! The `build.rs` API, in the style of `prost-build`.
//!
//! ```no_run
//! // build.rs of a crate that wants the paper's arm, in its `fn main()`:
//! arm_codegen::Build::new()
//!     .model("models/sofyan3dof.ron")
//!     .compile()
//!     .unwrap(); // the error's Debug is the rendered diagnostic (file:line:column)
//! // src/lib.rs:
//! // pub mod sofyan3dof { include!(concat!(env!("OUT_DIR"), "/sofyan3dof.rs")); }
//! ```
//!
//! Paths are relative to the crate (Cargo runs build scripts in the crate directory). Every
//! model gets a `cargo:rerun-if-changed` line, and so does the URDF file a RON model names
//! (`(urdf: "robot.urdf", root: …, tip: …, lock: …)`: a part of a URDF tree, see
//! [`crate::model::urdf`]); output goes to `OUT_DIR` (or
//! [`Build::out_dir`]) as `<model name>.rs`, written only when its content changed.

use std::fmt;
use std::path::{Path, PathBuf};

use crate::emit::c::{self, COptions};
use crate::emit::rust::{self, RustOptions};
use crate::emit::{EmitError, Precision};
use crate::model::{Model, ModelError};
use crate::{analyze, write_if_changed};

/// Why a build failed.
pub enum BuildError {
    /// A model file is missing or invalid.
    Model(ModelError),
    /// A model's code cannot be emitted in the chosen precision (a constant out of range).
    Emit {
        /// The model file.
        path: PathBuf,
        /// The reason.
        error: EmitError,
    },
    /// Neither `out_dir` nor the `OUT_DIR` environment variable is set.
    NoOutDir,
    /// Writing an output failed.
    Io {
        /// The file.
        path: PathBuf,
        /// The reason.
        message: String,
    },
}

impl fmt::Display for BuildError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BuildError::Model(e) => write!(f, "{e}"),
            BuildError::Emit { path, error } => write!(f, "error: {}: {error}", path.display()),
            BuildError::NoOutDir => write!(f, "error: no output directory: call `out_dir(..)` or run from a build script (OUT_DIR)"),
            BuildError::Io { path, message } => write!(f, "error: {}: {message}", path.display()),
        }
    }
}

/// `Debug` shows the rendered message, so `.compile().unwrap()` in a build script prints
/// the diagnostic with its file, line and column rather than a struct dump.
impl fmt::Debug for BuildError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "\n{self}")
    }
}

impl std::error::Error for BuildError {}

/// Configures code generation from a build script. See the module documentation.
#[derive(Clone, Debug, Default)]
pub struct Build {
    models: Vec<PathBuf>,
    watch_dirs: Vec<PathBuf>,
    out_dir: Option<PathBuf>,
    rust: RustOptions,
    c_header: Option<COptions>,
    quiet: bool,
    strict: bool,
    identification: bool,
}

impl Build {
    /// Also emit the identification functions: `regressor` (Y, τ = Y π in the standard
    /// parameters) and `base_regressor` (Y_b, τ = Y_b β), as `armgen emit --identification`
    /// does; `armgen derive` lists the base parameters β.
    pub fn identification(mut self, yes: bool) -> Self {
        self.identification = yes;
        self
    }

    /// A build with no models, f64 Rust output and no C header.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a model file.
    pub fn model(mut self, path: impl AsRef<Path>) -> Self {
        self.models.push(path.as_ref().to_path_buf());
        self
    }

    /// Adds every `*.ron` file directly in a directory (sorted by name), and reruns the build
    /// when files are added or removed there.
    pub fn models_in(mut self, dir: impl AsRef<Path>) -> Result<Self, BuildError> {
        let dir = dir.as_ref();
        let entries = std::fs::read_dir(dir).map_err(|e| BuildError::Io {
            path: dir.to_path_buf(),
            message: e.to_string(),
        })?;
        let mut found: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "ron"))
            .collect();
        found.sort();
        self.models.extend(found);
        self.watch_dirs.push(dir.to_path_buf());
        Ok(self)
    }

    /// Where to write (default: `$OUT_DIR`).
    pub fn out_dir(mut self, dir: impl AsRef<Path>) -> Self {
        self.out_dir = Some(dir.as_ref().to_path_buf());
        self
    }

    /// f64 (default) or f32 for the Rust output.
    pub fn precision(mut self, precision: Precision) -> Self {
        self.rust.precision = precision;
        self
    }

    /// Use `libm` for math (for `#![no_std]` crates that depend on `libm`).
    pub fn libm(mut self, yes: bool) -> Self {
        self.rust.libm = yes;
        self
    }

    /// Also write a C header `<model name>.h` of the given precision.
    pub fn c_header(mut self, precision: Precision) -> Self {
        self.c_header = Some(COptions { precision });
        self
    }

    /// Refuse a model with warnings (e.g. a URDF inertia that breaks the triangle
    /// inequality), as `armgen --strict` does; by default each warning is printed as a
    /// `cargo:warning=` line (unless [`Build::quiet`]) and the model is used as written.
    pub fn strict(mut self, yes: bool) -> Self {
        self.strict = yes;
        self
    }

    /// Do not print `cargo:` lines (for use outside build scripts).
    pub fn quiet(mut self) -> Self {
        self.quiet = true;
        self
    }

    /// Generates every model; returns the files it wrote or found up to date.
    pub fn compile(self) -> Result<Vec<PathBuf>, BuildError> {
        let out_dir = match &self.out_dir {
            Some(d) => d.clone(),
            None => std::env::var_os("OUT_DIR")
                .map(PathBuf::from)
                .ok_or(BuildError::NoOutDir)?,
        };
        if !self.quiet {
            for dir in &self.watch_dirs {
                println!("cargo:rerun-if-changed={}", dir.display());
            }
        }
        let mut outputs = Vec::new();
        for path in &self.models {
            if !self.quiet {
                println!("cargo:rerun-if-changed={}", path.display());
                if let Some(urdf) = referenced_urdf(path) {
                    println!("cargo:rerun-if-changed={}", urdf.display());
                }
            }
            let mut model = Model::load(path).map_err(BuildError::Model)?;
            if self.strict {
                model = model.deny_warnings().map_err(BuildError::Model)?;
            } else if !self.quiet {
                for w in &model.warnings {
                    // Cargo shows one line per `cargo:warning=`: the first line of each.
                    let first = w.to_string();
                    let first = first.lines().next().unwrap_or_default();
                    println!("cargo:warning={}", first.trim_start_matches("warning: "));
                }
            }
            let name = model.name.clone();
            let mut analysis = analyze(model);
            if self.identification {
                analysis.add_identification();
            }
            if let (Some(Err(why)), false) = (&analysis.control, self.quiet) {
                println!(
                    "cargo:warning={}: no controller emitted: {why}",
                    path.display()
                );
            }
            let mut write = |file: PathBuf, text: String| -> Result<(), BuildError> {
                write_if_changed(&file, &text).map_err(|e| BuildError::Io {
                    path: file.clone(),
                    message: e.to_string(),
                })?;
                outputs.push(file);
                Ok(())
            };
            let emitted = |result: Result<String, EmitError>| {
                result.map_err(|error| BuildError::Emit {
                    path: path.clone(),
                    error,
                })
            };
            // Both texts first, so that a model that cannot be emitted writes nothing.
            let rust_text = emitted(rust::emit(&analysis, &self.rust))?;
            let c_text = match &self.c_header {
                Some(options) => Some(emitted(c::emit(&analysis, options))?),
                None => None,
            };
            write(out_dir.join(format!("{name}.rs")), rust_text)?;
            if let Some(text) = c_text {
                write(out_dir.join(format!("{name}.h")), text)?;
            }
        }
        Ok(outputs)
    }
}

/// The URDF file a RON model names (`(urdf: "…", …)`), which the build reads too.
fn referenced_urdf(model: &Path) -> Option<PathBuf> {
    let text = std::fs::read_to_string(model).ok()?;
    crate::model::urdf::referenced_urdf(&text, &model.display().to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_constant_beyond_the_precision_is_an_error_and_nothing_is_written() {
        // A 1e-40 kg bob: valid, and fine in double, but 1/M ≈ 6e40 is beyond f32.
        let text = include_str!("../../models/pendulum.ron").replace("mass: 0.5", "mass: 1e-40");
        let dir_tmp = tempfile::tempdir().unwrap();
        let dir = dir_tmp.path().join("armgen-build-f32");
        std::fs::create_dir_all(&dir).unwrap();
        let model = dir.join("tiny.ron");
        std::fs::write(&model, text).unwrap();
        let build = || Build::new().model(&model).out_dir(&dir).quiet();
        let error = build()
            .precision(Precision::F32)
            .compile()
            .expect_err("f32 cannot hold the model's constants");
        assert!(matches!(error, BuildError::Emit { .. }), "{error}");
        let message = error.to_string();
        assert!(
            message.starts_with(&format!(
                "error: {}: model `pendulum`: function `forward_dynamics` has the constant 6.2",
                model.display()
            )) && message.ends_with(
                "which float (f32) cannot represent; emit in double precision or rescale the model"
            ),
            "{message}"
        );
        assert!(!dir.join("pendulum.rs").exists());
        // A float header alone fails the same way; double Rust and a double header are fine.
        assert!(build().c_header(Precision::F32).compile().is_err());
        assert!(!dir.join("pendulum.rs").exists(), "both texts or neither");
        let written = build().c_header(Precision::F64).compile().unwrap();
        assert_eq!(written, [dir.join("pendulum.rs"), dir.join("pendulum.h")]);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
