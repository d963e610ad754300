//! `armgen check`: validate a model and print a summary of its joints, links and controller.

use std::path::PathBuf;

use arm_codegen::analyze;

use crate::common::{load, Failure, Outcome};

/// Validate a model and print a summary.
#[derive(clap::Args)]
pub struct Args {
    /// The model file (RON, or URDF when it ends in .urdf).
    model: PathBuf,
}

/// The summary; a controller section without a stabilising design is bad input.
pub fn exec(args: Args) -> Outcome {
    let m = load(&args.model)?;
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
    for j in &m.mimics {
        let Some(c) = j.mimic else { continue };
        out += &format!(
            "  =  {:<12} {:?} {} -> {}, mimics `{}`: q = {:?} · q{} + {:?}\n",
            j.name,
            j.kind,
            m.links[j.parent].name,
            m.links[j.child].name,
            m.joints[c.leader].name,
            c.multiplier,
            c.leader + 1,
            c.offset
        );
    }
    let mass: f64 = m.links.iter().map(|l| l.mass).sum();
    out += &format!("  total mass {mass} kg, {} links\n", m.links.len());
    for note in m.snapped_rotations() {
        out += &format!("{note}\n");
    }
    for w in &m.warnings {
        out += &format!("{w}\n");
    }
    if let Some(c) = &m.controller {
        let names: Vec<&str> = c.weights.iter().map(|w| w.name.as_str()).collect();
        out += &format!(
            "  controller {:?}, weight sets: {}\n",
            c.form,
            names.join(", ")
        );
        if let Some(Err(why)) = analyze(m.clone()).control {
            return Err(Failure::input(format!("error: {}: {why}", m.source)));
        }
    }
    Ok(out)
}
