//! `armgen`: the command line of arm-codegen. See README.md for the contract.
//!
//! Exit status: 0 on success, 2 for bad input (model file, arguments, a state outside a
//! function's domain), 1 for an internal error.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use arm_codegen::model::Model;
use arm_codegen::program::{Inputs, OpCounts};
use arm_codegen::{analyze, report, Analysis};
use clap::{Parser, Subcommand};
use serde_json::{json, Value};

#[derive(Parser)]
#[command(name = "armgen", version, about = "Verified robot-arm dynamics from a RON model")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Validate a model and print a summary.
    Check {
        /// The model file (RON).
        model: PathBuf,
    },
    /// Print the derived L, M, C·q̇ and G as readable formulas.
    Derive {
        /// The model file (RON).
        model: PathBuf,
        /// Print the lowered straight-line programs instead.
        #[arg(long)]
        program: bool,
    },
    /// Operation counts per function, and how long derivation took.
    Stats {
        /// The model file (RON).
        model: PathBuf,
        /// One JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Write the generated Rust module and/or C header.
    Emit {
        /// The model file (RON).
        model: PathBuf,
        /// Where to write the Rust items (for `include!`).
        #[arg(long)]
        rust: Option<PathBuf>,
        /// Where to write the C header.
        #[arg(long)]
        c: Option<PathBuf>,
        /// Floating-point type: f64 (default) or f32.
        #[arg(long, default_value = "f64")]
        real: String,
        /// Rust only: call `libm` instead of std float methods (for `#![no_std]`).
        #[arg(long)]
        libm: bool,
    },
    /// End-effector position at a joint state.
    Fk {
        /// The model file (RON).
        model: PathBuf,
        /// Joint positions, comma-separated (rad or m).
        #[arg(long, allow_hyphen_values = true)]
        q: String,
        /// One JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Evaluate M, C·q̇, G, energies (and inverse/forward dynamics) at a state.
    Eval {
        /// The model file (RON).
        model: PathBuf,
        /// Joint positions, comma-separated.
        #[arg(long, allow_hyphen_values = true)]
        q: String,
        /// Joint velocities (zero when absent).
        #[arg(long, allow_hyphen_values = true)]
        qd: Option<String>,
        /// Joint accelerations: adds `inverse_dynamics`.
        #[arg(long, allow_hyphen_values = true)]
        qdd: Option<String>,
        /// Joint efforts: adds `forward_dynamics`.
        #[arg(long, allow_hyphen_values = true)]
        tau: Option<String>,
        /// One JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
}

/// An error for the user, with its exit status.
struct Failure {
    message: String,
    status: u8,
}

impl Failure {
    fn input(message: impl Into<String>) -> Self {
        Failure { message: message.into(), status: 2 }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli.command) {
        Ok(text) => {
            print!("{text}");
            ExitCode::SUCCESS
        }
        Err(f) => {
            eprintln!("{}", f.message);
            ExitCode::from(f.status)
        }
    }
}

fn load(path: &PathBuf) -> Result<Model, Failure> {
    Model::load(path).map_err(|e| Failure::input(e.to_string()))
}

fn vector(flag: &str, text: &str, n: usize) -> Result<Vec<f64>, Failure> {
    let values: Result<Vec<f64>, _> = text.split(',').map(|s| s.trim().parse::<f64>()).collect();
    let values = values.map_err(|_| {
        Failure::input(format!("error: --{flag}: expected {n} comma-separated numbers, got `{text}`"))
    })?;
    if values.len() != n {
        return Err(Failure::input(format!(
            "error: --{flag}: expected {n} comma-separated numbers (one per joint), got {}",
            values.len()
        )));
    }
    if let Some(v) = values.iter().find(|v| !v.is_finite()) {
        return Err(Failure::input(format!("error: --{flag}: every value must be finite, got {v}")));
    }
    Ok(values)
}

fn rows(flat: &[f64], cols: usize) -> Value {
    Value::Array(flat.chunks(cols).map(|r| json!(r)).collect())
}

fn run(command: Command) -> Result<String, Failure> {
    match command {
        Command::Check { model } => {
            let m = load(&model)?;
            let mut out = format!("{}: ok — {} ({} DOF)\n", m.source, m.name, m.dof());
            for (i, j) in m.joints.iter().enumerate() {
                out += &format!(
                    "  q{} {:<12} {:?} {} -> {}\n",
                    i + 1,
                    j.name,
                    j.kind,
                    m.links[j.parent].name,
                    m.links[j.child].name
                );
            }
            let mass: f64 = m.links.iter().map(|l| l.mass).sum();
            out += &format!("  total mass {mass} kg, {} links\n", m.links.len());
            if let Some(c) = &m.controller {
                let names: Vec<&str> = c.weights.iter().map(|w| w.name.as_str()).collect();
                out += &format!("  controller {:?}, weight sets: {}\n", c.form, names.join(", "));
            }
            Ok(out)
        }
        Command::Derive { model, program } => {
            let a = analyze(load(&model)?);
            Ok(if program { a.functions.to_text() } else { report::derivation_text(&a) })
        }
        Command::Stats { model, json } => {
            let m = load(&model)?;
            let start = Instant::now();
            let mut derivation = arm_codegen::mechanics::derive(&m);
            let derived = start.elapsed();
            let functions = arm_codegen::program::build_functions(&m, &mut derivation);
            let lowered = start.elapsed() - derived;
            let counts: Vec<(String, OpCounts)> =
                functions.programs.iter().map(|p| (p.name.clone(), p.op_counts())).collect();
            if json {
                let mut f = serde_json::Map::new();
                for (name, c) in &counts {
                    f.insert(
                        name.clone(),
                        json!({"adds": c.adds, "muls": c.muls, "divs": c.divs, "negs": c.negs,
                               "trig": c.trig, "sqrt": c.sqrts, "other_calls": c.other_calls, "total": c.total()}),
                    );
                }
                let v = json!({"model": m.name, "derive_seconds": derived.as_secs_f64(),
                               "lower_seconds": lowered.as_secs_f64(), "expression_nodes": derivation.pool.len(),
                               "functions": f});
                return Ok(format!("{v}\n"));
            }
            let mut out = format!(
                "{}: derived in {:.2} ms, lowered in {:.2} ms, {} expression nodes\n",
                m.name,
                derived.as_secs_f64() * 1e3,
                lowered.as_secs_f64() * 1e3,
                derivation.pool.len()
            );
            out += &format!(
                "{:<22}{:>6}{:>6}{:>6}{:>6}{:>6}{:>6}{:>7}{:>7}\n",
                "function", "adds", "muls", "divs", "negs", "trig", "sqrt", "calls", "total"
            );
            for (name, c) in counts {
                out += &format!(
                    "{:<22}{:>6}{:>6}{:>6}{:>6}{:>6}{:>6}{:>7}{:>7}\n",
                    name, c.adds, c.muls, c.divs, c.negs, c.trig, c.sqrts, c.other_calls, c.total()
                );
            }
            Ok(out)
        }
        Command::Emit { model, rust, c, real, libm } => {
            let precision = arm_codegen::emit::Precision::parse(&real)
                .ok_or_else(|| Failure::input(format!("error: --real: expected f32 or f64, got `{real}`")))?;
            if rust.is_none() && c.is_none() {
                return Err(Failure::input("error: nothing to emit: give --rust FILE and/or --c FILE"));
            }
            let a = analyze(load(&model)?);
            let mut written = String::new();
            if let Some(path) = rust {
                let text = arm_codegen::emit::rust::emit(&a, &arm_codegen::emit::rust::RustOptions { precision, libm });
                arm_codegen::write_if_changed(&path, &text).map_err(|e| Failure { message: format!("error: {}: {e}", path.display()), status: 1 })?;
                written += &format!("wrote {}\n", path.display());
            }
            if let Some(path) = c {
                let text = arm_codegen::emit::c::emit(&a, &arm_codegen::emit::c::COptions { precision });
                arm_codegen::write_if_changed(&path, &text).map_err(|e| Failure { message: format!("error: {}: {e}", path.display()), status: 1 })?;
                written += &format!("wrote {}\n", path.display());
            }
            eprint!("{written}");
            Ok(String::new())
        }
        Command::Fk { model, q, json } => {
            let a = analyze(load(&model)?);
            let q = vector("q", &q, a.model.dof())?;
            let p = run_program(&a, "forward_kinematics", &Inputs { q: &q, ..Default::default() })?;
            Ok(if json {
                format!("{}\n", json!({"position": p[0]}))
            } else {
                format!("{} {} {}\n", p[0][0], p[0][1], p[0][2])
            })
        }
        Command::Eval { model, q, qd, qdd, tau, json } => {
            let a = analyze(load(&model)?);
            let n = a.model.dof();
            let q = vector("q", &q, n)?;
            let qd = match qd {
                Some(t) => vector("qd", &t, n)?,
                None => vec![0.0; n],
            };
            let qdd = qdd.map(|t| vector("qdd", &t, n)).transpose()?;
            let tau = tau.map(|t| vector("tau", &t, n)).transpose()?;
            let inputs = Inputs { q: &q, qd: &qd, qdd: qdd.as_deref().unwrap_or(&[]), tau: tau.as_deref().unwrap_or(&[]), ..Default::default() };
            let mut out = serde_json::Map::new();
            out.insert("mass_matrix".into(), rows(&run_program(&a, "mass_matrix", &inputs)?[0], n));
            out.insert("coriolis".into(), json!(run_program(&a, "coriolis", &inputs)?[0]));
            out.insert("gravity".into(), json!(run_program(&a, "gravity", &inputs)?[0]));
            out.insert("kinetic_energy".into(), json!(run_program(&a, "kinetic_energy", &inputs)?[0][0]));
            out.insert("potential_energy".into(), json!(run_program(&a, "potential_energy", &inputs)?[0][0]));
            if qdd.is_some() {
                out.insert("inverse_dynamics".into(), json!(run_program(&a, "inverse_dynamics", &inputs)?[0]));
            }
            if tau.is_some() {
                out.insert("forward_dynamics".into(), json!(run_program(&a, "forward_dynamics", &inputs)?[0]));
            }
            let v = Value::Object(out);
            Ok(if json {
                format!("{v}\n")
            } else {
                serde_json::to_string_pretty(&v).map(|s| s + "\n").map_err(|e| Failure { message: e.to_string(), status: 1 })?
            })
        }
    }
}

fn run_program(a: &Analysis, name: &str, inputs: &Inputs<'_>) -> Result<Vec<Vec<f64>>, Failure> {
    a.functions.get(name).run(inputs).map_err(|g| {
        Failure::input(format!(
            "error: {name} at q = {:?}: {} (value {:e}, needs > {:e})",
            inputs.q, g.meaning, g.value, g.threshold
        ))
    })
}
