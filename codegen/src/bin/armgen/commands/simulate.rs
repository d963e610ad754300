//! `armgen simulate`: one of the paper's experiments (the step test of section 3.1 or the
//! waypoint test of section 3.2) on the nonlinear model, as a table or JSON.

use std::path::PathBuf;

use arm_codegen::control::design::Law;
use arm_codegen::control::experiments;
use arm_codegen::report::paper::{run_waypoints, ReportSettings};
use arm_codegen::{analyze, Analysis};
use clap::ValueEnum;
use serde::Serialize;
use serde_json::Value;

use crate::common::{controller, json_line, load, weight_set, Failure, Outcome};
use crate::flags::{law, LawFlag};

/// Run one of the paper's experiments on the nonlinear model.
#[derive(clap::Args)]
pub struct Args {
    /// The model file (RON, or URDF when it ends in .urdf).
    model: PathBuf,
    /// `step` (section 3.1) or `waypoints` (section 3.2).
    #[arg(long, value_enum, hide_possible_values = true)]
    experiment: Experiment,
    /// Weight set (default: the model's default for step, its waypoint set for waypoints).
    #[arg(long)]
    weights: Option<String>,
    /// Control law: feedforward, gravity-compensation or paper.
    #[arg(long, value_enum, hide_possible_values = true)]
    law: Option<LawFlag>,
    /// Waypoints only: add the disturbance case (50 g payload, 12-bit encoders, ±1.5 N·m).
    #[arg(long)]
    disturbed: bool,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// `--experiment`.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Experiment {
    // A step of every joint from the operating point (section 3.1).
    Step,
    // The pick-and-place path through the model's waypoints (section 3.2).
    Waypoints,
}

/// Runs the experiment the flags name.
pub fn exec(args: Args) -> Outcome {
    let a = analyze(load(&args.model)?);
    let law = law(args.law, &a.model);
    match args.experiment {
        Experiment::Step => step(&a, law, &args),
        Experiment::Waypoints => waypoints(&a, law, &args),
    }
}

/// `--json` of the step test: keys in alphabetical order (as the output always had them).
#[derive(Serialize)]
struct StepJson<'a> {
    experiment: &'static str,
    /// Each joint's metrics (the library's JSON of them) with its number added: a JSON
    /// object keeps the keys in order.
    joints: Vec<Value>,
    law: &'a str,
    weights: &'a str,
}

/// The step test with the weight set `--weights` (default: the model's default set).
fn step(a: &Analysis, law: Law, args: &Args) -> Outcome {
    let ctl = controller(&a.model, Some("the step experiment needs one"))?;
    let w = weight_set(&a.model, args.weights.as_deref(), ctl.default_weights)?;
    let settings = ReportSettings::default();
    let cfg = arm_codegen::control::simulate::SimConfig::step_test(settings.step);
    let e = experiments::step_test(a, w, law, &cfg).map_err(|e| {
        Failure::input(format!(
            "error: {}: step experiment, weights `{}`: {e}",
            a.model.source, w.name
        ))
    })?;
    if args.json {
        // A response that never rises or settles within the run has no such time: the key
        // is left out and `rises` / `settles` say so (no `null`, no NaN).
        let mut joints = Vec::new();
        for (j, m) in e.metrics.iter().enumerate() {
            let mut row = serde_json::to_value(m)
                .map_err(|e| Failure::internal(format!("error: JSON output: {e}")))?;
            row["joint"] = Value::from(j + 1);
            joints.push(row);
        }
        return json_line(&StepJson {
            experiment: "step",
            joints,
            law: law.label(),
            weights: &w.name,
        });
    }
    let mut out = format!("step test, weights `{}`, {}\njoint  rise(s)  settle(s)  overshoot(%)  sse(rad)  peak(N·m)  effort\n", w.name, law.label());
    let time = |t: Option<f64>| t.map_or_else(|| "—".to_string(), |t| format!("{t:.3}"));
    for (j, m) in e.metrics.iter().enumerate() {
        out += &format!(
            "θ{}  {:>8} {:>10} {:>13.1} {:>9.4} {:>10.3} {:>7.4}\n",
            j + 1,
            time(m.rise_time),
            time(m.settling_time),
            m.overshoot,
            m.steady_state_error,
            m.peak_torque,
            m.effort
        );
    }
    if e.metrics
        .iter()
        .any(|m| m.rise_time.is_none() || m.settling_time.is_none())
    {
        out += &format!("—: not within the {} s run (the response never reaches 90 % of the step, or is still outside 2 % of it at the end)\n", cfg.duration);
    }
    Ok(out)
}

/// `--json` of the waypoint test.
#[derive(Serialize)]
struct WaypointsJson<'a> {
    disturbed: bool,
    experiment: &'static str,
    rows: Vec<WaypointJson<'a>>,
}

/// One waypoint: where the tool should be, where it got, the difference (m).
#[derive(Serialize)]
struct WaypointJson<'a> {
    error: [f64; 3],
    reached: &'a [f64; 3],
    reference: &'a [f64; 3],
    waypoint: &'a str,
}

/// The waypoint test with the model's waypoint weights and controller form, nominal or
/// `--disturbed`.
fn waypoints(a: &Analysis, law: Law, args: &Args) -> Outcome {
    if args.weights.is_some() || law != self::law(None, &a.model) {
        return Err(Failure::input("error: the waypoint experiment uses the model's waypoint weights and controller form; edit the model to change them"));
    }
    let settings = ReportSettings::default();
    let (nominal, dist) = run_waypoints(a, &settings, &mut |_: &str| {}).map_err(|e| {
        Failure::input(format!(
            "error: {}: waypoint experiment: {e}",
            a.model.source
        ))
    })?;
    let e = if args.disturbed { dist } else { nominal };
    if args.json {
        let rows = e
            .rows
            .iter()
            .map(|r| WaypointJson {
                error: r.error(),
                reached: &r.reached,
                reference: &r.reference,
                waypoint: &r.name,
            })
            .collect();
        return json_line(&WaypointsJson {
            disturbed: args.disturbed,
            experiment: "waypoints",
            rows,
        });
    }
    let mut out = format!(
        "waypoint test{}\nwaypoint      error x (cm)  error y (cm)  error z (cm)\n",
        if args.disturbed {
            ", disturbed (50 g payload, 12-bit encoders, ±1.5 N·m)"
        } else {
            ", nominal"
        }
    );
    for r in &e.rows {
        let err = r.error();
        out += &format!(
            "{:<12} {:>12.3} {:>13.3} {:>13.3}\n",
            r.name,
            err[0] * 100.0,
            err[1] * 100.0,
            err[2] * 100.0
        );
    }
    Ok(out)
}
