//! Rules of the links: unique names, a finite non-negative mass, a finite centre of mass, and
//! an inertia tensor that a rigid body can have.

use std::collections::BTreeMap;

use nalgebra::Matrix3;

use super::checker::{Checker, Item};
use crate::model::schema::{self, Link};
use crate::model::{LinkSpec, INERTIA_FLOOR, INERTIA_RELATIVE, MAX_MAGNITUDE};

/// The checked links.
pub(super) struct Links {
    /// One per link, no parent joint yet.
    pub(super) specs: Vec<LinkSpec>,
    /// Link name → first index.
    pub(super) names: BTreeMap<String, usize>,
    /// Every link name is non-empty and unique.
    pub(super) names_unique: bool,
}

/// Checks every link; the specs are built even where a value is wrong.
pub(super) fn check(c: &mut Checker, links: &[Link]) -> Links {
    let before_names = c.problems.len();
    let names = c.names("links", "link", links.iter().map(|l| l.name.as_str()));
    let names_unique = c.problems.len() == before_names;
    let mut specs = Vec::with_capacity(links.len());
    for (i, l) in links.iter().enumerate() {
        let item = Item::new("links", i, "link", &l.name);
        item.non_negative(c, "mass", "mass", l.mass);
        item.within(c, "com", "centre of mass", &l.com);
        let inertia = match &l.inertia {
            None => [[0.0; 3]; 3],
            Some(t) => check_inertia(c, &format!("{}.inertia", item.at), &l.name, t),
        };
        specs.push(LinkSpec {
            name: l.name.clone(),
            mass: l.mass,
            com: l.com,
            inertia,
            parent_joint: None,
        });
    }
    Links {
        specs,
        names,
        names_unique,
    }
}

/// The tensor of `t`, reported unless finite, bounded and physical.
fn check_inertia(c: &mut Checker, at: &str, link: &str, t: &schema::Inertia) -> [[f64; 3]; 3] {
    let m = [
        [t.ixx, t.ixy, t.ixz],
        [t.ixy, t.iyy, t.iyz],
        [t.ixz, t.iyz, t.izz],
    ];
    if !c.within(
        at,
        &format!("link `{link}`: inertia"),
        &[t.ixx, t.iyy, t.izz, t.ixy, t.ixz, t.iyz],
        MAX_MAGNITUDE,
    ) {
        return m;
    }
    match inertia_defect(link, &m) {
        Some(InertiaDefect::Refused(problem)) => c.report(at, problem),
        Some(InertiaDefect::Warning(problem)) => c.warn(at, problem),
        None => {}
    }
    m
}

/// A principal moment for a message: as a decimal from 1e-3 to 1e4 (`0.002`, `3`) and `0`,
/// else in scientific notation (`-2.2e-22`).
fn short(v: f64) -> String {
    if v == 0.0 || (1e-3..1e4).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// What is wrong with a finite symmetric inertia tensor.
#[derive(Clone, Debug, PartialEq)]
pub(in crate::model) enum InertiaDefect {
    /// Not positive semi-definite beyond the tolerance: the dynamics may be undefined.
    Refused(String),
    /// Not positive semi-definite within the tolerance, or breaking the triangle inequality:
    /// no rigid body has it, but the dynamics is defined; used as written.
    Warning(String),
}

/// Why the finite symmetric tensor `m` of link `link` is not the inertia of a rigid body about
/// its centre of mass, if it is not. It must be positive semi-definite: a smallest principal
/// moment below −max([`INERTIA_RELATIVE`]·largest, [`INERTIA_FLOOR`]) is refused, one below
/// −[`INERTIA_RELATIVE`]·largest (but within that) is a warning. Its principal moments must
/// satisfy the triangle inequality (within [`INERTIA_RELATIVE`]·largest): a warning.
pub(in crate::model) fn inertia_defect(link: &str, m: &[[f64; 3]; 3]) -> Option<InertiaDefect> {
    let eig = Matrix3::from_fn(|i, j| m[i][j]).symmetric_eigenvalues();
    let mut p = [eig[0], eig[1], eig[2]];
    p.sort_by(f64::total_cmp);
    let scale = p[0].abs().max(p[2].abs());
    let rounding = INERTIA_RELATIVE * scale;
    let refused = rounding.max(INERTIA_FLOOR);
    let moments = p.map(short).join(", ");
    let triangle = p[0] + p[1] < p[2] - rounding;
    if p[0] < -refused {
        return Some(InertiaDefect::Refused(format!(
            "link `{link}`: inertia tensor is not positive semi-definite: its principal moments are {moments}, the smallest below −{refused:e} kg·m² (the larger of {INERTIA_RELATIVE:e} of the largest and {INERTIA_FLOOR:e}); check the signs of the moments and the size of the products"
        )));
    }
    // A negative moment breaks the triangle inequality too; it is the one named.
    let broken = if p[0] < -rounding {
        format!("it is not positive semi-definite (the smallest moment is negative, within the tolerance of −{refused:e} kg·m²)")
    } else if triangle {
        "the moments break the triangle inequality (the two smaller must add up to at least the largest)".to_string()
    } else {
        return None;
    };
    Some(InertiaDefect::Warning(format!(
        "link `{link}`: no rigid body has this inertia tensor (principal moments {moments}): {broken}; it is used as written, correct it to silence this"
    )))
}
