//! `armgen eval`: the dynamics at a state (M, C·q̇, G, energies, and inverse or forward
//! dynamics when accelerations or efforts are given), by the model's programs.

use std::path::PathBuf;

use arm_codegen::program::Inputs;
use arm_codegen::{analyze, Analysis};
use serde::Serialize;

use crate::common::{json_line, load, run_program, vector, Failure, Outcome};

/// Evaluate M, C·q̇, G, energies (and inverse/forward dynamics) at a state.
#[derive(clap::Args)]
pub struct Args {
    /// The model file (RON, or URDF when it ends in .urdf).
    model: PathBuf,
    /// Joint positions, comma-separated.
    #[arg(long, allow_hyphen_values = true, value_delimiter = ',', action = clap::ArgAction::Set, required = true)]
    q: Vec<String>,
    /// Joint velocities (zero when absent).
    #[arg(long, allow_hyphen_values = true, value_delimiter = ',', action = clap::ArgAction::Set)]
    qd: Option<Vec<String>>,
    /// Joint accelerations: adds `inverse_dynamics`.
    #[arg(long, allow_hyphen_values = true, value_delimiter = ',', action = clap::ArgAction::Set)]
    qdd: Option<Vec<String>>,
    /// Joint efforts: adds `forward_dynamics`.
    #[arg(long, allow_hyphen_values = true, value_delimiter = ',', action = clap::ArgAction::Set)]
    tau: Option<Vec<String>>,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// The values, keys in alphabetical order (as the output always had them); the optional
/// ones are left out when their inputs were not given.
#[derive(Serialize)]
struct Values {
    coriolis: Vec<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    forward_dynamics: Option<Vec<f64>>,
    gravity: Vec<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    inverse_dynamics: Option<Vec<f64>>,
    kinetic_energy: f64,
    /// Row by row.
    mass_matrix: Vec<Vec<f64>>,
    potential_energy: f64,
}

/// The values as one JSON line (`--json`) or pretty-printed JSON.
pub fn exec(args: Args) -> Outcome {
    let a = analyze(load(&args.model)?);
    let n = a.model.dof();
    let q = vector("q", &args.q, n)?;
    let qd = match &args.qd {
        Some(t) => vector("qd", t, n)?,
        None => vec![0.0; n],
    };
    let qdd = args.qdd.map(|t| vector("qdd", &t, n)).transpose()?;
    let tau = args.tau.map(|t| vector("tau", &t, n)).transpose()?;
    let inputs = Inputs {
        q: &q,
        qd: &qd,
        qdd: qdd.as_deref().unwrap_or(&[]),
        tau: tau.as_deref().unwrap_or(&[]),
        ..Default::default()
    };
    let values = evaluate(&a, &inputs, qdd.is_some(), tau.is_some())?;
    if args.json {
        return json_line(&values);
    }
    serde_json::to_string_pretty(&values)
        .map(|s| s + "\n")
        .map_err(|e| Failure::internal(e.to_string()))
}

/// Runs the programs, in the order the output always had them computed (a failing guard
/// of the first one is the one reported).
fn evaluate(
    a: &Analysis,
    inputs: &Inputs<'_>,
    inverse: bool,
    forward: bool,
) -> Result<Values, Failure> {
    let n = a.model.dof();
    let first = |name: &str| run_program(a, name, inputs).map(|mut out| out.swap_remove(0));
    let mass_matrix = first("mass_matrix")?
        .chunks(n)
        .map(<[f64]>::to_vec)
        .collect();
    let coriolis = first("coriolis")?;
    let gravity = first("gravity")?;
    let kinetic_energy = first("kinetic_energy")?[0];
    let potential_energy = first("potential_energy")?[0];
    let inverse_dynamics = inverse.then(|| first("inverse_dynamics")).transpose()?;
    let forward_dynamics = forward.then(|| first("forward_dynamics")).transpose()?;
    Ok(Values {
        coriolis,
        forward_dynamics,
        gravity,
        inverse_dynamics,
        kinetic_energy,
        mass_matrix,
        potential_energy,
    })
}
