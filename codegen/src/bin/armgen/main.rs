//! `armgen`: the command line of arm-codegen. See README.md for the contract.
//!
//! This file is the shell: the clap schema of the subcommands, `main` (exit status, panics,
//! stdout) and the dispatcher. Each subcommand is a module of `commands` (its arguments and
//! an `exec` over library calls); what they share is in `common` and `flags`; `hil` runs the
//! firmware-in-the-loop runner.
//!
//! Exit status: 0 on success, 2 for bad input (model file, arguments, a state outside a
//! function's domain), 1 for an internal error.

mod commands;
mod common;
mod flags;
mod hil;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use commands::{
    check, derive, emit, eval, excite, fk, identify, ik, import, lqr, report, simulate, stats, tune,
};
use common::{Failure, Outcome};

#[derive(Parser)]
#[command(
    name = "armgen",
    version,
    about = "Verified robot-arm dynamics from a RON or URDF model"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Treat the model's warnings (e.g. a URDF inertia that breaks the triangle inequality)
    /// as errors: exit status 2.
    #[arg(long, global = true)]
    strict: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Import a URDF file as a RON model: fixed joints merged, unsupported features refused.
    Import(import::Args),
    /// Validate a model and print a summary.
    Check(check::Args),
    /// Print the derived L, M, C·q̇ and G as readable formulas.
    Derive(derive::Args),
    /// Operation counts per function, and how long derivation took.
    Stats(stats::Args),
    /// Write the generated Rust module and/or C header.
    Emit(emit::Args),
    /// LQR design at an operating point: A, B, K, P, u*, closed-loop eigenvalues, residual.
    Lqr(lqr::Args),
    /// Inverse kinematics of a tool position.
    Ik(ik::Args),
    /// Search diagonal Q and R that meet a spec, judged by the nonlinear step and waypoint
    /// experiments (see README, Tuning).
    Tune(tune::Args),
    /// Run one of the paper's experiments on the nonlinear model.
    Simulate(simulate::Args),
    /// The main job: derivation, LQR, experiments and plots into DIR/report.md and SVGs.
    Report(report::Args),
    /// End-effector position at a joint state.
    Fk(fk::Args),
    /// Evaluate M, C·q̇, G, energies (and inverse/forward dynamics) at a state.
    Eval(eval::Args),
    /// An excitation trajectory for identification, inside the limits, as CSV.
    Excite(excite::Args),
    /// Fit the base parameters (and a physically consistent model) to a logged motion.
    Identify(identify::Args),
}

/// The subcommand's module.
fn run(command: Command) -> Outcome {
    match command {
        Command::Import(args) => import::exec(args),
        Command::Check(args) => check::exec(args),
        Command::Derive(args) => derive::exec(args),
        Command::Stats(args) => stats::exec(args),
        Command::Emit(args) => emit::exec(args),
        Command::Lqr(args) => lqr::exec(args),
        Command::Ik(args) => ik::exec(args),
        Command::Tune(args) => tune::exec(args),
        Command::Simulate(args) => simulate::exec(args),
        Command::Report(args) => report::exec(args),
        Command::Fk(args) => fk::exec(args),
        Command::Eval(args) => eval::exec(args),
        Command::Excite(args) => excite::exec(args),
        Command::Identify(args) => identify::exec(args),
    }
}

fn main() -> ExitCode {
    use std::io::Write as _;
    // A panic is a bug: one line on stderr and status 1 (never Rust's 101), whatever stderr is.
    std::panic::set_hook(Box::new(|info| {
        let _ = writeln!(
            std::io::stderr(),
            "internal error (a bug in armgen; please report it with the model): {info}"
        );
    }));
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // Usage errors exit 2, --help and --version 0 (clap's codes); a closed or full
            // stream does not matter here.
            let _ = e.print();
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
        }
    };
    common::set_strict(cli.strict);
    let outcome = std::panic::catch_unwind(|| run(cli.command))
        .unwrap_or_else(|_| Err(Failure::internal(String::new())));
    match outcome {
        Ok(text) => {
            let mut stdout = std::io::stdout().lock();
            match stdout
                .write_all(text.as_bytes())
                .and_then(|()| stdout.flush())
            {
                Ok(()) => ExitCode::SUCCESS,
                // The reader went away (`armgen derive … | head`): nothing more to say.
                Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
                Err(e) => {
                    let _ = writeln!(std::io::stderr(), "error: writing to stdout: {e}");
                    ExitCode::from(2)
                }
            }
        }
        Err(f) => {
            if !f.message.is_empty() {
                let _ = writeln!(std::io::stderr(), "{}", f.message);
            }
            ExitCode::from(f.status)
        }
    }
}
