//! The report's section (`armgen-hil MODEL --report`, which `armgen report` embeds): the
//! waypoint test nominal and disturbed and the step test, each with the firmware in the loop
//! beside the host simulation, and the CPU load per tick, as Markdown.

use std::fmt::Write as _;
use std::path::Path;

use arm_codegen::control::experiments::WaypointRow;

use super::table::{Column, Row, Table};
use super::{run, Kind, Options, Outcome};
use crate::Error;

/// The runs a section shows, made by [`section_runs`] and written by [`render_section`].
/// (One per section: the size of the variants does not matter.)
#[allow(clippy::large_enum_variant)]
pub enum SectionRuns {
    /// The firmware does not fit the chip: the section says so with the figures.
    OverBudget(String),
    /// The experiments ran.
    Ran {
        /// The waypoint test, nominal and disturbed, or why the model has none.
        waypoints: Result<(Outcome, Outcome), String>,
        /// The step test.
        step: Outcome,
    },
}

/// The section. Deterministic (no wall times), like the rest of the report. The step test
/// runs on any model; the waypoint runs where the model has a waypoint test (else the
/// section says why not); a firmware that does not fit the chip gets a section saying so
/// with the figures.
pub fn report_section(path: &Path, keep: Option<&Path>) -> Result<String, Error> {
    Ok(render_section(&section_runs(path, keep)?))
}

/// The experiments of the section: the waypoint test nominal and disturbed, and the step
/// test.
pub fn section_runs(path: &Path, keep: Option<&Path>) -> Result<SectionRuns, Error> {
    let opts = |kind, disturbed| Options {
        kind,
        weights: None,
        disturbed,
        sketch: None,
        keep: keep.map(|k| k.join(if disturbed { "disturbed" } else { "nominal" })),
        step_duration: None,
    };
    let waypoints = match run(path, &opts(Kind::Waypoints, false)) {
        Ok((nominal, _)) => Ok((nominal, run(path, &opts(Kind::Waypoints, true))?.0)),
        Err(e) if e.over_budget => return Ok(SectionRuns::OverBudget(over_budget(&e))),
        // The model has no waypoint test (no IK, or fewer than two waypoints).
        Err(e) if e.status == 2 => Err(e.message),
        Err(e) => return Err(e),
    };
    match run(path, &opts(Kind::Step, false)) {
        Ok((step, _)) => Ok(SectionRuns::Ran { waypoints, step }),
        Err(e) if e.over_budget => Ok(SectionRuns::OverBudget(over_budget(&e))),
        Err(e) => Err(e),
    }
}

/// The section's Markdown.
pub fn render_section(runs: &SectionRuns) -> String {
    let (waypoint_runs, step) = match runs {
        SectionRuns::OverBudget(why) => return why.clone(),
        SectionRuns::Ran { waypoints, step } => (waypoints, step),
    };
    let mut md = String::new();
    let period_ms = step.period * 1e3;
    let sized = waypoint_runs.as_ref().map_or(step, |(n, _)| n);
    let _ = writeln!(
        md,
        "The example sketch (generated/c/sofyan3dof/, its loop in armgen_loop.h) with this model's float header, built for the ATmega328P at 16 MHz with the Uno's flags and run in simavr; the simulator's I/O replaces the board's (angles in, torques out, through a mailbox in RAM), and the arm is the double-precision model on the host, in lockstep on simulated AVR time. Torques apply from the cycle the firmware writes them. Host: the same experiment in `armgen simulate`'s double-precision controller, velocities by differencing as the sketch does. Firmware: {} B of flash, {} B of static RAM.\n",
        sized.flash_bytes, sized.ram_bytes
    );
    match waypoint_runs {
        Ok((nominal, disturbed)) => waypoint_part(&mut md, nominal, disturbed),
        Err(why) => {
            let _ = writeln!(
                md,
                "No waypoint test with the firmware in the loop: {}.\n",
                why.trim_start_matches("error: ")
            );
        }
    }
    let _ = write!(
        md,
        "Step test at the firmware's {period_ms} ms period, weights `{}`, firmware [host]:\n\n{}",
        step.weights,
        step.step_table().markdown()
    );
    if !step.failed.is_empty() {
        let _ = writeln!(
            md,
            "\nNot met in the step test: {}.",
            step.failed.join("; ")
        );
    }
    match waypoint_runs {
        Ok((nominal, disturbed)) => {
            cpu_table(
                &mut md,
                period_ms,
                &[
                    ("waypoints, nominal", nominal),
                    ("waypoints, disturbed", disturbed),
                    ("step", step),
                ],
            );
            conclusion(&mut md, nominal, disturbed);
        }
        Err(_) => {
            cpu_table(&mut md, period_ms, &[("step", step)]);
            step_conclusion(&mut md, step);
        }
    }
    md
}

/// The waypoint runs: the worst errors, nominal and disturbed, and the distance from the
/// host run.
fn waypoint_part(md: &mut String, nominal: &Outcome, disturbed: &Outcome) {
    let _ = writeln!(
        md,
        "Waypoint errors (cm, largest axis), firmware [host]:\n\n{}",
        worst_errors(nominal, disturbed).markdown()
    );
    let _ = writeln!(
        md,
        "Largest distance of the tool from the host run: {:.3} mm nominal, {:.3} mm disturbed.\n",
        nominal.gap() * 1e3,
        disturbed.gap() * 1e3
    );
}

/// The section of a firmware that does not fit the chip: what was measured, and what would
/// fit.
fn over_budget(e: &Error) -> String {
    format!("Not run: {}.\n", e.message.trim_start_matches("error: "))
}

/// The largest axis error at each waypoint (cm), nominal and disturbed, firmware beside host.
fn worst_errors(nominal: &Outcome, disturbed: &Outcome) -> Table {
    let worst = |r: &WaypointRow| Some(r.error().iter().fold(0.0f64, |m, e| m.max(*e)) * 100.0);
    Table {
        label: "waypoint",
        columns: vec![
            Column::centimetres("nominal"),
            Column::centimetres("disturbed"),
        ],
        rows: nominal
            .rows
            .iter()
            .zip(&disturbed.rows)
            .map(|((f, h), (fd, hd))| Row {
                label: f.name.clone(),
                cells: vec![[worst(f), worst(h)], [worst(fd), worst(hd)]],
            })
            .collect(),
    }
}

/// CPU per tick of each run: the load, the control computation and the rest, deadline
/// misses.
fn cpu_table(md: &mut String, period_ms: f64, runs: &[(&str, &Outcome)]) {
    let _ = writeln!(md, "\nCPU per tick (from the tick's interrupt to its torques out), share of the {period_ms} ms period:\n\n| run | median | max | control computation (median cycles) | I/O and scheduling (cycles) | deadline misses |\n|---|---|---|---|---|---|");
    for (label, o) in runs {
        let (median, max) = o.cpu_load();
        let (c, k) = (o.cycles_per_tick(), o.control_cycles());
        let _ = writeln!(
            md,
            "| {label} | {:.1} % ({} cycles) | {:.1} % ({} cycles) | {} | {} | {} |",
            median * 100.0,
            c.median,
            max * 100.0,
            c.max,
            k.median,
            o.io_cycles().median,
            o.deadline_misses()
        );
    }
}

/// What the step runs show (a model without a waypoint test).
fn step_conclusion(md: &mut String, step: &Outcome) {
    let _ = writeln!(
        md,
        "\n{} What this does not cover: sensor noise, motor and driver dynamics, and the time an ADC or encoder read takes (the mailbox answers at once).\n",
        if step.failed.is_empty() {
            format!("What this shows: the binary built from the sketch's source, with the AVR's float library and its {:.0} Hz schedule, settles every joint's step as the host simulation does, with no deadline miss.", 1.0 / step.period)
        } else {
            format!("The step test with the firmware in the loop is not met: {}.", step.failed.join("; "))
        }
    );
}

/// What the waypoint runs show, and what they do not cover.
fn conclusion(md: &mut String, nominal: &Outcome, disturbed: &Outcome) {
    let waypoints_met = nominal.failed.is_empty() && disturbed.failed.is_empty();
    let _ = writeln!(
        md,
        "\n{} What this does not cover: sensor noise, motor and driver dynamics, and the time an ADC or encoder read takes (the mailbox answers at once).\n",
        if waypoints_met {
            format!("What this shows: the binary built from the sketch's source, with the AVR's float library and its {:.0} Hz schedule, holds the arm and meets every waypoint within 1 cm, nominal and disturbed, with no deadline miss.", 1.0 / nominal.period)
        } else {
            format!("The waypoint test with the firmware in the loop is not met: {}.", nominal.failed.iter().chain(&disturbed.failed).cloned().collect::<Vec<_>>().join("; "))
        }
    );
}
