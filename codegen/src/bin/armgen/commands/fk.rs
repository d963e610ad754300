//! `armgen fk`: the end effector's position at a joint state.

use std::path::PathBuf;

use arm_codegen::analyze;
use arm_codegen::program::Inputs;
use serde::Serialize;

use crate::common::{json_line, load, run_program, vector, Outcome};

/// End-effector position at a joint state.
#[derive(clap::Args)]
pub struct Args {
    /// The model file (RON, or URDF when it ends in .urdf).
    model: PathBuf,
    /// Joint positions, comma-separated (rad or m).
    #[arg(long, allow_hyphen_values = true, value_delimiter = ',', action = clap::ArgAction::Set, required = true)]
    q: Vec<String>,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// `--json`: the position.
#[derive(Serialize)]
struct Json<'a> {
    position: &'a [f64],
}

/// The position x y z (m), by the model's `forward_kinematics` program.
pub fn exec(args: Args) -> Outcome {
    let a = analyze(load(&args.model)?);
    let q = vector("q", &args.q, a.model.dof())?;
    let p = run_program(
        &a,
        "forward_kinematics",
        &Inputs {
            q: &q,
            ..Default::default()
        },
    )?;
    if args.json {
        return json_line(&Json { position: &p[0] });
    }
    Ok(format!("{} {} {}\n", p[0][0], p[0][1], p[0][2]))
}
