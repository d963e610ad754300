//! What every subcommand shares: the [`Failure`] a command returns (exit status 2 for bad
//! input, 1 for a bug), loading a model with its located error, the checks on a vector flag
//! that clap cannot make (its length, finite values), running one of the model's programs
//! with its domain errors, weight-set lookup, and the refusal of two outputs with one path.
//! It prints nothing to stdout; commands return their stdout text to `main`.

use std::path::{Path, PathBuf};

use arm_codegen::model::{ControllerSpec, Model, NamedWeights};
use arm_codegen::program::{Inputs, RunError};
use arm_codegen::Analysis;

/// An error for the user, with its exit status.
pub struct Failure {
    /// The whole message (it starts with `error:`), or empty for a panic already reported.
    pub message: String,
    /// 2 for bad input, 1 for an internal error.
    pub status: u8,
}

impl Failure {
    /// Bad input: the model, the arguments, an output path, a target out of reach (status 2).
    pub fn input(message: impl Into<String>) -> Self {
        Failure {
            message: message.into(),
            status: 2,
        }
    }

    /// An internal error, a bug in armgen (status 1).
    pub fn internal(message: impl Into<String>) -> Self {
        Failure {
            message: message.into(),
            status: 1,
        }
    }
}

/// What a command returns: its stdout text, or why it failed.
pub type Outcome = Result<String, Failure>;

/// An output path that cannot be written: the user's to fix (status 2).
pub fn output_error(path: &Path, e: &std::io::Error) -> Failure {
    Failure::input(format!("error: {}: cannot write: {e}", path.display()))
}

/// Prints to stderr, ignoring a closed or full stream (progress and notes only).
pub fn note(text: &str) {
    use std::io::Write as _;
    let _ = std::io::stderr().write_all(text.as_bytes());
}

/// `--strict`: the model's warnings are errors. Set once by `main` before a command runs
/// (every command loads its model through [`load`]).
static STRICT: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Sets `--strict` for [`load`] and `import`.
pub fn set_strict(strict: bool) {
    STRICT.store(strict, std::sync::atomic::Ordering::Relaxed);
}

/// Whether `--strict` was given.
pub fn strict() -> bool {
    STRICT.load(std::sync::atomic::Ordering::Relaxed)
}

/// Loads and validates a model (RON, or URDF by extension); the error is located in the file.
/// Its warnings are printed on stderr, or refuse it under `--strict`.
pub fn load(path: &Path) -> Result<Model, Failure> {
    let model = Model::load(path).map_err(|e| Failure::input(e.to_string()))?;
    if strict() {
        return model
            .deny_warnings()
            .map_err(|e| Failure::input(e.to_string()));
    }
    print_warnings(&model.warnings);
    Ok(model)
}

/// Where the paper's errata of a model file would be: MODEL.errata.md beside it. A model with
/// that file is the paper's arm (the report's verdict, the paper's step test).
pub fn errata_path(model: &Path) -> PathBuf {
    model.with_extension("errata.md")
}

/// Prints warnings on stderr, a blank line after each.
pub fn print_warnings(warnings: &[arm_codegen::model::Warning]) {
    for w in warnings {
        note(&format!("{w}\n\n"));
    }
}

/// The model's controller section, or the error that it has none; `why` is appended to the
/// message in parentheses (what needs it), when given.
pub fn controller<'m>(model: &'m Model, why: Option<&str>) -> Result<&'m ControllerSpec, Failure> {
    model.controller.as_ref().ok_or_else(|| {
        let why = why.map_or(String::new(), |w| format!(" ({w})"));
        Failure::input(format!(
            "error: {}: the model has no controller section{why}; {}",
            model.source,
            model.no_controller_help()
        ))
    })
}

/// The weight set called `name` (`--weights`), or the controller's set number `default`.
pub fn weight_set<'m>(
    model: &'m Model,
    name: Option<&str>,
    default: usize,
) -> Result<&'m NamedWeights, Failure> {
    let ctl = controller(model, None)?;
    match name {
        None => Ok(&ctl.weights[default]),
        Some(n) => ctl
            .weight_index(n)
            .map(|i| &ctl.weights[i])
            .map_err(|e| Failure::input(format!("error: --weights: {e}"))),
    }
}

/// The numbers of a comma-separated flag (`--q 0.1,0.2,0.3`; clap splits at the commas):
/// exactly `n` of them, each finite, or an input error naming the flag.
pub fn vector(flag: &str, parts: &[String], n: usize) -> Result<Vec<f64>, Failure> {
    let values: Result<Vec<f64>, _> = parts.iter().map(|s| s.trim().parse::<f64>()).collect();
    let values = values.map_err(|_| {
        Failure::input(format!(
            "error: --{flag}: expected {n} comma-separated numbers, got `{}`",
            parts.join(",")
        ))
    })?;
    if values.len() != n {
        return Err(Failure::input(format!(
            "error: --{flag}: expected {n} comma-separated numbers (one per joint), got {}",
            values.len()
        )));
    }
    if let Some(v) = values.iter().find(|v| !v.is_finite()) {
        return Err(Failure::input(format!(
            "error: --{flag}: every value must be finite, got {v}"
        )));
    }
    Ok(values)
}

/// Refuses two outputs that name one file (`--rust x --c ./x`) before anything is written:
/// the second would replace the first. Paths are compared by [`arm_codegen::same_file`], so
/// the files need not exist yet.
pub fn distinct_outputs(outputs: &[(&str, &Path)]) -> Result<(), Failure> {
    for (k, (flag, path)) in outputs.iter().enumerate() {
        for (other, other_path) in &outputs[..k] {
            if arm_codegen::same_file(path, other_path) {
                return Err(Failure::input(format!(
                    "error: --{other} {} and --{flag} {} are the same file; give each output its own path",
                    other_path.display(),
                    path.display()
                )));
            }
        }
    }
    Ok(())
}

/// Runs one function of the model; a guard that fails, or a result that overflows (inputs
/// too large for the arithmetic, e.g. q̇ = 1e200), is an input error naming the inputs.
pub fn run_program(
    a: &Analysis,
    name: &str,
    inputs: &Inputs<'_>,
) -> Result<Vec<Vec<f64>>, Failure> {
    let program = a
        .functions
        .get(name)
        .ok_or_else(|| Failure::internal(format!("error: the model has no function `{name}`")))?;
    let out = program.run(inputs).map_err(|e| match e {
        RunError::Guard(g) => Failure::input(format!(
            "error: {name} at q = {:?}: {} (value {:e}, needs {} {:e})",
            inputs.q,
            g.meaning,
            g.value,
            g.side.operator(),
            g.threshold
        )),
        // The flags are checked against the joint count first, so this is a bug.
        other => Failure::internal(format!("error: {name}: {other}")),
    })?;
    if out.iter().flatten().any(|v| !v.is_finite()) {
        let mut given = Vec::new();
        for (flag, v) in [
            ("q", inputs.q),
            ("qd", inputs.qd),
            ("qdd", inputs.qdd),
            ("tau", inputs.tau),
            ("xyz", inputs.point),
        ] {
            if !v.is_empty() {
                given.push(format!("--{flag} {:?}", v));
            }
        }
        return Err(Failure::input(format!(
            "error: {name}: the result overflows (is not finite) at {}; the inputs are too large for double-precision arithmetic",
            given.join(" ")
        )));
    }
    // A zero's sign depends on the order of the program's additions, not on the model:
    // printed as 0.0, never -0.0.
    Ok(out
        .into_iter()
        .map(|v| v.into_iter().map(|x| x + 0.0).collect())
        .collect())
}

/// A value as one line of JSON (`--json`), or an internal error if it cannot be serialised.
pub fn json_line<T: serde::Serialize>(value: &T) -> Outcome {
    serde_json::to_string(value)
        .map(|s| s + "\n")
        .map_err(|e| Failure::internal(format!("error: JSON output: {e}")))
}

/// A vector result: `{"<key>":[…]}` as one line of JSON with `--json`, else its numbers on
/// one line, separated by spaces.
pub fn vector_line(json: bool, key: &str, values: &[f64]) -> Outcome {
    if json {
        return json_line(&std::collections::BTreeMap::from([(key, values)]));
    }
    Ok(format!(
        "{}\n",
        values
            .iter()
            .map(f64::to_string)
            .collect::<Vec<_>>()
            .join(" ")
    ))
}
