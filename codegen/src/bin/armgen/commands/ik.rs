//! `armgen ik`: the joint positions that put the tool at a point (and optionally in an
//! orientation), within the joint limits, with the residual, the iterations and the seed.

use std::path::PathBuf;

use arm_codegen::analyze;
use arm_codegen::control::ik::{self, IkSolution, IkTarget, Method, Seeds};

use crate::common::{json_line, load, vector, Failure, Outcome};

/// Inverse kinematics of a tool position, optionally with an orientation.
#[derive(clap::Args)]
pub struct Args {
    /// The model file (RON, or URDF when it ends in .urdf).
    model: PathBuf,
    /// Target X Y Z (m); or give --xyz.
    #[arg(allow_negative_numbers = true, num_args = 0..=3, required_unless_present = "xyz", conflicts_with = "xyz")]
    position: Vec<String>,
    /// Target x,y,z (m), comma-separated (the same as X Y Z).
    #[arg(long, allow_hyphen_values = true, value_delimiter = ',', action = clap::ArgAction::Set)]
    xyz: Vec<String>,
    /// The tool's orientation as roll, pitch, yaw (rad): R = Rz(yaw)·Ry(pitch)·Rx(roll), the
    /// tool link's axes in the base frame; arms with at least 6 joints.
    #[arg(long, allow_negative_numbers = true, num_args = 1..=3, value_delimiter = ',', value_names = ["R", "P", "Y"])]
    rpy: Vec<String>,
    /// The tool's orientation as a rotation matrix, 9 numbers row by row, comma-separated.
    #[arg(long, allow_hyphen_values = true, value_delimiter = ',', conflicts_with = "rpy", action = clap::ArgAction::Set)]
    rotation: Vec<String>,
    /// How many quasi-random (Halton) seeds to try after the operating point, mid-range and
    /// zero seeds.
    #[arg(long, default_value_t = ik::QUASI_RANDOM)]
    seeds: usize,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// The solution, its residual, iterations and seed; or why there is none (out of reach,
/// only outside the limits: bad input, exit 2). `--json`: `{"q":[…],"position_residual":…,…}`.
pub fn exec(args: Args) -> Outcome {
    let a = analyze(load(&args.model)?);
    let p = if args.xyz.is_empty() {
        vector("xyz", &args.position, 3).map_err(|f| rename(f, "--xyz", "X Y Z"))?
    } else {
        vector("xyz", &args.xyz, 3)?
    };
    let mut target = IkTarget::position([p[0], p[1], p[2]]);
    if !args.rpy.is_empty() {
        let r = vector("rpy", &args.rpy, 3)?;
        target = IkTarget::with_rpy(target.position, [r[0], r[1], r[2]]);
    } else if !args.rotation.is_empty() {
        let r = vector("rotation", &args.rotation, 9)?;
        target.rotation = Some([0, 1, 2].map(|i| [0, 1, 2].map(|j| r[3 * i + j])));
    }
    let flag = if args.xyz.is_empty() {
        "X Y Z"
    } else {
        "--xyz"
    };
    let seeds = Seeds {
        quasi_random: args.seeds,
        ..Seeds::default()
    };
    let s = ik::solve_target(&a, &target, &seeds)
        .map_err(|e| Failure::input(format!("error: {}: {flag}: {e}", a.model.source)))?;
    if args.json {
        json(&s)
    } else {
        Ok(text(&s))
    }
}

/// A message about `--xyz` as one about the positional X Y Z.
fn rename(f: Failure, from: &str, to: &str) -> Failure {
    Failure::input(
        f.message
            .replace(from, to)
            .replace("comma-separated numbers (one per joint)", "numbers"),
    )
}

fn method(s: &IkSolution) -> &'static str {
    match s.method {
        Method::ClosedForm => "closed form",
        Method::LevenbergMarquardt => "levenberg-marquardt",
    }
}

/// `q: …`, the residuals, the iterations and the seed, one per line.
fn text(s: &IkSolution) -> String {
    let q: Vec<String> = s.q.iter().map(f64::to_string).collect();
    let mut out = format!("q: {} (rad or m, joint order)\n", q.join(" "));
    out += &format!("position residual: {:.3e} m\n", s.position_error);
    if let Some(r) = s.orientation_error {
        out += &format!("orientation residual: {r:.3e} rad\n");
    }
    out += &match s.method {
        Method::ClosedForm => "iterations: 0 (closed form)\n".to_string(),
        Method::LevenbergMarquardt => format!(
            "iterations: {} (levenberg-marquardt within the joint limits)\nseed: {} ({} tried)\n",
            s.iterations, s.seed, s.seeds_tried
        ),
    };
    out
}

fn json(s: &IkSolution) -> Outcome {
    json_line(&serde_json::json!({
        "q": s.q,
        "position_residual": s.position_error,
        "orientation_residual": s.orientation_error,
        "iterations": s.iterations,
        "seed": s.seed.to_string(),
        "seeds_tried": s.seeds_tried,
        "method": method(s),
    }))
}
