//! `armgen emit`: the generated Rust module and/or C header written (both or neither), or
//! the table of the generated functions.

use std::path::{Path, PathBuf};

use arm_codegen::emit::{c, rust, Precision};
use arm_codegen::{analyze, Analysis};
use clap::ValueEnum;

use crate::common::{distinct_outputs, note, output_error, Failure, Outcome};
use crate::flags::FormArg;

/// Write the generated Rust module and/or C header.
#[derive(clap::Args)]
pub struct Args {
    /// The model file (RON, or URDF when it ends in .urdf).
    model: PathBuf,
    /// Where to write the Rust items (for `include!`).
    #[arg(long)]
    rust: Option<PathBuf>,
    /// Where to write the C header.
    #[arg(long)]
    c: Option<PathBuf>,
    #[command(flatten)]
    form: FormArg,

    /// Floating-point type: f64 (default) or f32.
    #[arg(long, value_enum, hide_possible_values = true, default_value = "f64")]
    real: Real,
    /// Rust only: call `libm` instead of std float methods (for `#![no_std]`).
    #[arg(long)]
    libm: bool,
    /// C only: emit just these functions, comma-separated (e.g. for a microcontroller).
    #[arg(long, value_delimiter = ',', action = clap::ArgAction::Set)]
    functions: Option<Vec<String>>,
    /// Print the table of the generated functions (Rust and C signatures, units) instead.
    #[arg(long, conflicts_with_all = ["rust", "c"])]
    list: bool,
    /// Also emit the identification functions: the regressor Y (`<model>_regressor`) and
    /// the base regressor Y_b (`<model>_base_regressor`; `armgen derive` lists β).
    #[arg(long)]
    identification: bool,
}

/// `--real`: the emitted floating-point type (`float` and `double` are accepted too).
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Real {
    // f32 / float.
    #[value(alias = "float")]
    F32,
    // f64 / double.
    #[value(alias = "double")]
    F64,
}

impl From<Real> for Precision {
    fn from(real: Real) -> Self {
        match real {
            Real::F32 => Precision::F32,
            Real::F64 => Precision::F64,
        }
    }
}

/// Writes the files (nothing on stdout; what was written, on stderr).
pub fn exec(args: Args) -> Outcome {
    if args.list {
        let mut a = analyze(args.form.load(&args.model)?);
        if args.identification {
            a.add_identification();
        }
        return Ok(arm_codegen::emit::function_table(&a));
    }
    let paths: Vec<(&str, &Path)> = [("rust", &args.rust), ("c", &args.c)]
        .into_iter()
        .filter_map(|(flag, p)| Some((flag, p.as_deref()?)))
        .collect();
    if paths.is_empty() {
        return Err(Failure::input(
            "error: nothing to emit: give --rust FILE and/or --c FILE, or --list",
        ));
    }
    distinct_outputs(&paths)?;
    let mut a = analyze(args.form.load(&args.model)?);
    if args.identification {
        a.add_identification();
    }
    let mut written = String::new();
    if let Some(Err(why)) = &a.control {
        written += &format!(
            "warning: {}: no controller emitted: {why}\n",
            a.model.source
        );
    }
    let outputs = texts(&a, &args)?;
    // Both files or neither: a bad second path leaves the first untouched.
    let files: Vec<(&Path, &str)> = outputs.iter().map(|(p, t)| (*p, t.as_str())).collect();
    arm_codegen::write_all_or_nothing(&files).map_err(|(p, e)| output_error(&p, &e))?;
    for (path, _) in &outputs {
        written += &format!("wrote {}\n", path.display());
    }
    note(&written);
    Ok(String::new())
}

/// The text of each requested output, with its path (Rust first).
fn texts<'a>(a: &Analysis, args: &'a Args) -> Result<Vec<(&'a Path, String)>, Failure> {
    let precision = args.real.into();
    let emit_error =
        |e: arm_codegen::emit::EmitError| Failure::input(format!("error: {}: {e}", a.model.source));
    let mut outputs = Vec::new();
    if let Some(path) = &args.rust {
        let options = rust::RustOptions {
            precision,
            libm: args.libm,
        };
        outputs.push((path.as_path(), rust::emit(a, &options).map_err(emit_error)?));
    }
    if let Some(path) = &args.c {
        let selection: Option<Vec<String>> = args
            .functions
            .as_ref()
            .map(|f| f.iter().map(|s| s.trim().to_string()).collect());
        if let Some(names) = &selection {
            known_functions(a, names)?;
        }
        let text = c::emit_functions(a, &c::COptions { precision }, selection.as_deref())
            .map_err(emit_error)?;
        outputs.push((path.as_path(), text));
    }
    Ok(outputs)
}

/// `--functions`: every name must be one of the model's functions.
fn known_functions(a: &Analysis, names: &[String]) -> Result<(), Failure> {
    let known: Vec<&str> = a
        .functions
        .programs
        .iter()
        .map(|p| p.name.as_str())
        .collect();
    match names.iter().find(|n| !known.contains(&n.as_str())) {
        Some(bad) => Err(Failure::input(format!(
            "error: --functions: `{bad}` is not a function of {} (functions are: {})",
            a.model.name,
            known.join(", ")
        ))),
        None => Ok(()),
    }
}
