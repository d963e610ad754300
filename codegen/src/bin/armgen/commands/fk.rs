//! `armgen fk`: the end effector's position at a joint state.

use std::path::PathBuf;

use arm_codegen::analyze;
use arm_codegen::program::Inputs;

use crate::common::{load, run_program, vector, vector_line, Outcome};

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

/// The position x y z (m), by the model's `forward_kinematics` program (`--json`:
/// `{"position":[x,y,z]}`).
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
    vector_line(args.json, "position", &p[0])
}
