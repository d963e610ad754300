//! Rules of the links: unique names, a finite non-negative mass, a finite centre of mass, and
//! an inertia tensor that a rigid body can have.

use std::collections::BTreeMap;

use nalgebra::Matrix3;

use super::checker::{Checker, Item};
use crate::model::schema::{self, Link};
use crate::model::{LinkSpec, MAX_MAGNITUDE};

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
    if let Some(problem) = inertia_problem(link, &m) {
        c.report(at, problem);
    }
    m
}

/// Why the finite symmetric tensor `m` of link `link` is not the inertia of a rigid body about
/// its centre of mass, if it is not: it must be positive semi-definite and its principal
/// moments must satisfy the triangle inequality (1e-9 relative tolerance for both).
pub(in crate::model) fn inertia_problem(link: &str, m: &[[f64; 3]; 3]) -> Option<String> {
    let eig = Matrix3::from_fn(|i, j| m[i][j]).symmetric_eigenvalues();
    let mut p = [eig[0], eig[1], eig[2]];
    p.sort_by(f64::total_cmp);
    let scale = p[2].abs().max(1e-300);
    let tol = 1e-9 * scale;
    if p[0] < -tol {
        Some(format!(
            "link `{link}`: inertia tensor must be positive semi-definite, its principal moments are {}, {}, {}; check the signs of the moments and the size of the products",
            p[0], p[1], p[2]
        ))
    } else if p[0] + p[1] < p[2] - tol {
        Some(format!(
            "link `{link}`: principal moments {}, {}, {} violate the triangle inequality (no rigid body has them): the two smaller must add up to at least the largest",
            p[0], p[1], p[2]
        ))
    } else {
        None
    }
}
