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
    let a = analyze(args.form.load(&args.model)?);
    Ok(if args.program {
        a.functions.to_text()
    } else {
        report::derivation_text(&a)
    })
}
