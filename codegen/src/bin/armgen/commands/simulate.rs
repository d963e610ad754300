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

use crate::common::{controller, errata_path, json_line, load, weight_set, Failure, Outcome};
use crate::flags::{law, LawFlag};

/// Run one of the paper's experiments on the nonlinear model.
#[derive(clap::Args)]
pub struct Args {
    /// The model file (RON, or URDF when it ends in .urdf).
    model: PathBuf,
    /// `step` (section 3.1), `waypoints` (section 3.2), or `excitation` (a trajectory of
    /// `armgen excite` followed and logged for `armgen identify`).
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
    #[command(flatten)]
    excitation: super::excitation::ExcitationArgs,
}

/// `--experiment`.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Experiment {
    // A step of every joint from the operating point (section 3.1).
    Step,
    // The pick-and-place path through the model's waypoints (section 3.2).
    Waypoints,
    // An excitation trajectory followed by computed torque, logged for `armgen identify`.
    Excitation,
}

/// Runs the experiment the flags name.
pub fn exec(args: Args) -> Outcome {
    if let Experiment::Excitation = args.experiment {
        return super::excitation::exec(load(&args.model)?, &args.excitation);
    }
    let a = analyze(load(&args.model)?);
    let law = law(args.law, &a.model);
    match args.experiment {
        Experiment::Step => step(&a, law, &args),
        Experiment::Waypoints => waypoints(&a, law, &args),
        Experiment::Excitation => unreachable!("handled above"),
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
    let settings = ReportSettings::for_model(&a.model, errata_path(&args.model).is_file());
    let cfg = arm_codegen::control::simulate::SimConfig::step_test(settings.step);
    let bar = progress_bar(args.json, "step test");
    let e = experiments::step_test_with_progress(a, w, law, &cfg, &mut |share| {
        bar.set_position((share * 1000.0) as u64)
    })
    .map_err(|e| {
        Failure::input(format!(
            "error: {}: step experiment, weights `{}`: {e}",
            a.model.source, w.name
        ))
    });
    bar.finish_and_clear();
    let e = e?;
    if args.json {
        return step_json(&e, law, &w.name);
    }
    Ok(step_text(a, &e, law, &w.name, &cfg))
}

/// A bar of the share done on stderr, only when stderr is a terminal and the output is not
/// JSON.
fn progress_bar(json: bool, what: &str) -> indicatif::ProgressBar {
    use std::io::IsTerminal as _;
    if json || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(1000);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg} {bar:40} {percent:>3} % {elapsed}")
            .expect("a valid template"),
    );
    bar.set_message(what.to_string());
    bar
}

/// `--json` of the step test: each joint's metrics, its start and target and what it met of
/// the limits.
fn step_json(e: &experiments::StepExperiment, law: Law, weights: &str) -> Outcome {
    // A response that never rises or settles within the run has no such time: the key
    // is left out and `rises` / `settles` say so (no `null`, no NaN).
    let internal = |e: serde_json::Error| Failure::internal(format!("error: JSON output: {e}"));
    let mut joints = Vec::new();
    for (j, m) in e.metrics.iter().enumerate() {
        let mut row = serde_json::to_value(m).map_err(internal)?;
        row["joint"] = Value::from(j + 1);
        row["start"] = Value::from(e.starts[j][j]);
        row["target"] = Value::from(e.targets[j][j]);
        row["limits"] = serde_json::to_value(&e.runs[j].notes).map_err(internal)?;
        joints.push(row);
    }
    json_line(&StepJson {
        experiment: "step",
        joints,
        law: law.label(),
        weights,
    })
}

/// The step test as a table, a row per stepping joint, then the limits each run met.
fn step_text(
    a: &Analysis,
    e: &experiments::StepExperiment,
    law: Law,
    weights: &str,
    cfg: &arm_codegen::control::simulate::SimConfig,
) -> String {
    let names: Vec<String> = (0..a.model.dof()).map(|j| joint_label(a, j)).collect();
    let width = names
        .iter()
        .map(|n| n.chars().count())
        .max()
        .unwrap_or(5)
        .max(5);
    let mut out = format!(
        "step test, weights `{weights}`, {}: each joint steps from rest, the others at q*; controller every {} s, RK4 {} s steps, {} s per run\n",
        law.label(),
        cfg.period,
        cfg.step,
        cfg.duration
    );
    out += &format!(
        "{:<width$}  {:>20}  {:>8}  {:>10}  {:>13}  {:>9}  {:>9}  {:>11}\n",
        "joint", "step", "rise (s)", "settle (s)", "overshoot (%)", "sse", "peak |u|", "∫u² dt"
    );
    let time = |t: Option<f64>| t.map_or_else(|| "—".to_string(), |t| format!("{t:.3}"));
    for (j, m) in e.metrics.iter().enumerate() {
        let (q, u) = units(a, j);
        out += &format!(
            "{:<width$}  {:>20}  {:>8}  {:>10}  {:>13.1}  {:>9}  {:>9}  {:>11}\n",
            names[j],
            format!("{:.3} → {:.3} {q}", e.starts[j][j], e.targets[j][j]),
            time(m.rise_time),
            time(m.settling_time),
            m.overshoot,
            format!("{:.4} {q}", m.steady_state_error),
            format!("{:.2} {u}", m.peak_torque),
            format!("{:.4}", m.effort),
        );
    }
    out += &format!(
        "∫u² dt in N²·m²·s (N²·s for a prismatic joint); sse: |target − q| at {} s\n",
        cfg.duration
    );
    if e.metrics
        .iter()
        .any(|m| m.rise_time.is_none() || m.settling_time.is_none())
    {
        out += &format!("—: not within the {} s run (the response never reaches 90 % of the step, or is still outside 2 % of it at the end)\n", cfg.duration);
    }
    out += &limit_notes(
        a,
        &e.runs.iter().map(|r| &r.notes).collect::<Vec<_>>(),
        |j| format!("{}'s step", names[j]),
    );
    out
}

/// `q3 panda_joint3`: the joint's coordinate and name.
fn joint_label(a: &Analysis, j: usize) -> String {
    format!("q{} {}", j + 1, a.model.joints[j].name)
}

/// The units of joint `j`'s position and effort.
fn units(a: &Analysis, j: usize) -> (&'static str, &'static str) {
    a.model.joints[j].kind.units()
}

/// The saturation and position-limit lines of some runs (`run(k)` names run k), or a line
/// saying none was met.
fn limit_notes(
    a: &Analysis,
    notes: &[&arm_codegen::control::simulate::RunNotes],
    run: impl Fn(usize) -> String,
) -> String {
    let mut out = String::new();
    for (k, n) in notes.iter().enumerate() {
        for line in n.lines(&a.model, &run(k)) {
            out += &line;
            out.push('\n');
        }
    }
    if out.is_empty() && a.model.has_limits() {
        out += "limits: no effort saturated and no joint passed a position limit\n";
    }
    out
}

/// `--json` of the waypoint test.
#[derive(Serialize)]
struct WaypointsJson<'a> {
    disturbed: bool,
    experiment: &'static str,
    /// Effort saturation and position-limit crossings of the run.
    limits: &'a arm_codegen::control::simulate::RunNotes,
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
            limits: &e.trajectory.notes,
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
    out += &limit_notes(a, &[&e.trajectory.notes], |_| "the run".to_string());
    Ok(out)
}
