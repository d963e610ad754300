//! `armgen ik`: the joint positions that put the tool at a point.

use std::path::PathBuf;

use arm_codegen::analyze;
use serde::Serialize;

use crate::common::{json_line, load, vector, Failure, Outcome};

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

/// `--json`: the solution.
#[derive(Serialize)]
struct Json<'a> {
    q: &'a [f64],
}

/// The solution, or why there is none (out of reach: bad input).
pub fn exec(args: Args) -> Outcome {
    let a = analyze(load(&args.model)?);
    let p = vector("xyz", &args.xyz, 3)?;
    let q = arm_codegen::control::ik::solve(&a, [p[0], p[1], p[2]])
        .map_err(|e| Failure::input(format!("error: {}: --xyz: {e}", a.model.source)))?;
    if args.json {
        return json_line(&Json { q: &q });
    }
    Ok(format!(
        "{}\n",
        q.iter().map(f64::to_string).collect::<Vec<_>>().join(" ")
    ))
}
