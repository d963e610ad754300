//! Human-readable renderings of a derivation (plain text for `armgen derive`).

pub mod paper;
pub mod plots;
pub mod printed;

use std::fmt::Write as _;

use crate::Analysis;

/// Above this many printed nodes (about 100 kB of text), `derive` and the report show the
/// structure of the derivation instead of formulas.
pub const MAX_PRINTED_NODES: usize = 20_000;

/// Whether the Lagrangian formulas of an analysis are small enough to print.
pub fn formulas_printable(a: &Analysis) -> bool {
    let d = &a.derivation.dynamics;
    if d.form != crate::mechanics::Form::Lagrangian {
        return false;
    }
    let mut roots = vec![d.kinetic_energy, d.potential_energy];
    roots.extend(d.mass_matrix.iter().flatten());
    roots.extend(&d.coriolis);
    roots.extend(&d.gravity);
    roots.extend(d.end_effector);
    a.derivation.pool.printed_size(&roots) <= MAX_PRINTED_NODES
}

/// How the model was derived, for a model whose formulas are too big to print: the forms,
/// the operation counts of both per function and the choice, and how to see more.
pub fn structure_text(a: &Analysis) -> String {
    let mut out = String::new();
    let d = &a.derivation;
    let _ = writeln!(
        out,
        "# {} ({} DOF), from {}: formulas not printed",
        a.model.name,
        a.model.dof(),
        a.model.source
    );
    match &d.stopped {
        Some(why) => {
            let _ = writeln!(out, "# {why}.");
        }
        None if d.dynamics.form == crate::mechanics::Form::Lagrangian => {
            let _ = writeln!(
                out,
                "# the expanded Lagrangian formulas would print more than {MAX_PRINTED_NODES} terms."
            );
        }
        None => {
            let _ = writeln!(out, "# only the recursive form was derived.");
        }
    }
    let _ = writeln!(
        out,
        "# recursive form: Newton-Euler (inverse dynamics, C(q,qd) qd, G) and composite rigid bodies (M), in joint frames with each axis on z and the inertial parameters regrouped; nothing is expanded. `armgen derive --program` prints the straight-line programs.
"
    );
    let _ = writeln!(
        out,
        "{:<24} {:>12} {:>12}  emitted",
        "function", "lagrangian", "recursive"
    );
    for c in &a.functions.choices {
        let count = |form| {
            c.candidates
                .iter()
                .find(|(f, _)| *f == form)
                .map_or("-".to_string(), |(_, o)| o.total().to_string())
        };
        let _ = writeln!(
            out,
            "{:<24} {:>12} {:>12}  {}",
            c.function,
            count(crate::mechanics::Form::Lagrangian),
            count(crate::mechanics::Form::Recursive),
            c.chosen.name()
        );
    }
    out
}

/// The derived equations as readable formulas: L, M, C q̇, G and the end effector; for a
/// model whose formulas would not be readable, [`structure_text`].
pub fn derivation_text(a: &Analysis) -> String {
    if !formulas_printable(a) {
        return structure_text(a);
    }
    let pool = &a.derivation.pool;
    let d = &a.derivation.dynamics;
    let n = d.dof;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# {} ({} DOF), from {}",
        a.model.name, n, a.model.source
    );
    let _ = writeln!(
        out,
        "# joints: {}",
        a.model
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| format!("q{} = {}", i + 1, j.name))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(out, "\nT = {}", pool.to_text(d.kinetic_energy));
    let _ = writeln!(out, "V = {}", pool.to_text(d.potential_energy));
    let _ = writeln!(out, "L = T - V");
    let _ = writeln!(out, "\n# mass matrix M(q) (symmetric; upper triangle)");
    for i in 0..n {
        for j in i..n {
            let _ = writeln!(
                out,
                "M{}{} = {}",
                i + 1,
                j + 1,
                pool.to_text(d.mass_matrix[i][j])
            );
        }
    }
    let _ = writeln!(out, "\n# Coriolis and centrifugal forces C(q, qd) qd");
    for i in 0..n {
        let _ = writeln!(out, "c{} = {}", i + 1, pool.to_text(d.coriolis[i]));
    }
    let _ = writeln!(out, "\n# gravity G(q) = dV/dq");
    for i in 0..n {
        let _ = writeln!(out, "G{} = {}", i + 1, pool.to_text(d.gravity[i]));
    }
    if d.friction.iter().any(|&f| !pool.is_zero(f)) {
        let _ = writeln!(out, "\n# viscous friction");
        for i in 0..n {
            let _ = writeln!(out, "F{} = {}", i + 1, pool.to_text(d.friction[i]));
        }
    }
    let _ = writeln!(out, "\n# end effector position (m)");
    for (axis, e) in ["x", "y", "z"].iter().zip(d.end_effector) {
        let _ = writeln!(out, "{axis} = {}", pool.to_text(e));
    }
    out
}
