//! Human-readable renderings of a derivation (plain text for `armgen derive`).

pub mod paper;
pub mod plots;

use std::fmt::Write as _;

use crate::Analysis;

/// The derived equations as readable formulas: L, M, C q̇, G and the end effector.
pub fn derivation_text(a: &Analysis) -> String {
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
