//! `armgen ik`: the joint positions that put the tool at a point.

use std::path::PathBuf;

use arm_codegen::analyze;

use crate::common::{load, vector, vector_line, Failure, Outcome};

/// Inverse kinematics of a tool position.
#[derive(clap::Args)]
pub struct Args {
    /// The model file (RON, or URDF when it ends in .urdf).
    model: PathBuf,
    /// Target x,y,z (m).
    #[arg(long, allow_hyphen_values = true, value_delimiter = ',', action = clap::ArgAction::Set, required = true)]
    xyz: Vec<String>,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// The solution, or why there is none (out of reach: bad input); `--json`: `{"q":[…]}`.
pub fn exec(args: Args) -> Outcome {
    let a = analyze(load(&args.model)?);
    let p = vector("xyz", &args.xyz, 3)?;
    let q = arm_codegen::control::ik::solve(&a, [p[0], p[1], p[2]])
        .map_err(|e| Failure::input(format!("error: {}: --xyz: {e}", a.model.source)))?;
    vector_line(args.json, "q", &q)
}
