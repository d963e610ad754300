//! `armgen derive`: the derived equations as readable formulas, or the lowered programs.

use std::path::PathBuf;

use arm_codegen::{analyze, report};

use crate::common::Outcome;
use crate::flags::FormArg;

/// Print the derived L, M, C·q̇ and G as readable formulas.
#[derive(clap::Args)]
pub struct Args {
    /// The model file (RON, or URDF when it ends in .urdf).
    model: PathBuf,
    /// Print the lowered straight-line programs instead.
    #[arg(long)]
    program: bool,
    #[command(flatten)]
    form: FormArg,
}

/// The derivation text (or the programs' listing).
pub fn exec(args: Args) -> Outcome {
    let mut a = analyze(args.form.load(&args.model)?);
    Ok(if args.program {
        a.functions.to_text()
    } else {
        let base = a.identification().parameters;
        report::derivation_text(&a) + &base_parameters_text(&base)
    })
}

/// The base parameters as combinations of the standard ones, and the standard parameters
/// that no torque depends on.
fn base_parameters_text(p: &arm_codegen::program::regressor::BaseParameters) -> String {
    let mut out = format!(
        "\nBase parameters ({} of {} standard parameters; τ = Y_b(q, q̇, q̈) β, Gautier's numerical method):\n",
        p.kept.len(),
        p.standard_names.len()
    );
    for k in 0..p.kept.len() {
        out += &format!("  β{:<3} {:<16} = {}\n", k + 1, p.name(k), p.expression(k));
    }
    if !p.unidentifiable.is_empty() {
        let names: Vec<&str> = p
            .unidentifiable
            .iter()
            .map(|&i| p.standard_names[i].as_str())
            .collect();
        out += &format!("no effect on any joint torque: {}\n", names.join(", "));
    }
    out
}
