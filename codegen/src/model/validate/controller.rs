//! Rules of the controller: an operating point with one finite position per joint, a sample
//! period within armgen's limit, named weight sets (the default and the waypoint set among
//! them) whose Q and R have the right sizes and are symmetric and (semi-)definite, and a
//! reference gain of the right shape. The required fields a section lacks are listed
//! together, each with its meaning and an example ([`fields`]).

use std::collections::BTreeMap;

use nalgebra::DMatrix;

use super::checker::{listing, Checker};
use super::controller_fields as fields;
use crate::model::schema::{Controller, Weight, WeightSet};
use crate::model::{
    ControllerSpec, NamedWeights, MAX_MAGNITUDE, MAX_SAMPLE_PERIOD, MAX_WEIGHT, MAX_WEIGHT_SETS,
};

/// The checked controller of a model with `dof` joints; `None` when any of its rules fails.
/// Missing required fields are one problem at `controller` that lists them all
/// ([`fields::missing`]); the rules of the fields that are there run as well.
pub(super) fn check(c: &mut Checker, ctl: &Controller, dof: usize) -> Option<ControllerSpec> {
    let before = c.problems.len();
    if let Some(message) = fields::missing(ctl, dof) {
        c.report("controller", message);
    }
    let operating_q = ctl.operating_point.as_ref().and_then(|p| p.q.clone());
    if let Some(q) = &operating_q {
        check_operating_point(c, q, dof);
    }
    check_sample_period(c, ctl);
    let sets = ctl.weights.as_deref().unwrap_or_default();
    let (default_weights, waypoint_weights) = check_weight_names(c, ctl, sets);
    let weights = sets
        .iter()
        .enumerate()
        .map(|(i, w)| {
            let at = format!("controller.weights[{i}]");
            let name = w.name.clone().unwrap_or_default();
            let matrix = |c: &mut Checker, field: &str, what: &str, m: &Option<Weight>, n, pd| {
                m.as_ref().map_or_else(
                    || vec![vec![0.0; n]; n],
                    |m| weight_matrix(c, &format!("{at}.{field}"), &name, what, m, n, pd),
                )
            };
            let q = matrix(c, "q", "Q", &w.q, 2 * dof, false);
            let r = matrix(c, "r", "R", &w.r, dof, true);
            NamedWeights {
                name: name.clone(),
                q,
                r,
                source: String::new(),
            }
        })
        .collect();
    check_reference_gain(c, ctl, dof);
    (c.problems.len() == before).then(|| ControllerSpec {
        operating_q: operating_q.unwrap_or_default(),
        form: ctl.form,
        sample_period: ctl.sample_period,
        default_weights,
        waypoint_weights,
        weights,
        reference_gain: ctl.reference_gain.clone(),
    })
}

/// One finite position per joint.
fn check_operating_point(c: &mut Checker, q: &[f64], dof: usize) {
    if q.len() != dof {
        c.report(
            "controller.operating_point.q",
            format!("operating point has {} entries, the model has {dof} joints; give one position per joint", q.len()),
        );
    }
    c.within(
        "controller.operating_point.q",
        "operating point",
        q,
        MAX_MAGNITUDE,
    );
}

/// A positive sample period of at most [`MAX_SAMPLE_PERIOD`].
fn check_sample_period(c: &mut Checker, ctl: &Controller) {
    if !(ctl.sample_period.is_finite()
        && ctl.sample_period > 0.0
        && ctl.sample_period <= MAX_SAMPLE_PERIOD)
    {
        c.report(
            "controller.sample_period",
            format!(
                "sample period must be a positive number of seconds, at most {:?}, got {:?}",
                MAX_SAMPLE_PERIOD, ctl.sample_period
            ),
        );
    }
}

/// At most [`MAX_WEIGHT_SETS`] weight sets with unique names; the indices of the default set
/// and of the waypoint set (the default one unless named), 0 for a name that is no set's.
/// A name is looked up only when there are sets to look it up in: without any, the missing
/// `weights` is the problem, already reported.
fn check_weight_names(c: &mut Checker, ctl: &Controller, sets: &[WeightSet]) -> (usize, usize) {
    c.count_within(
        "controller.weights",
        sets.len(),
        MAX_WEIGHT_SETS,
        "weight sets",
        "",
    );
    let names = c.names_at(
        "controller.weights",
        "weight set",
        sets.iter()
            .enumerate()
            .filter_map(|(i, w)| Some((i, w.name.as_deref()?))),
    );
    if sets.is_empty() {
        return (0, 0);
    }
    let default_weights = ctl.default_weights.as_deref().map_or(0, |name| {
        weight_set(c, &names, "controller.default_weights", name)
    });
    let waypoint_weights = match &ctl.waypoint_weights {
        None => default_weights,
        Some(name) => weight_set(c, &names, "controller.waypoint_weights", name),
    };
    (default_weights, waypoint_weights)
}

/// The index of the weight set `name`; 0 when there is none (reported at `field`).
fn weight_set(c: &mut Checker, names: &BTreeMap<String, usize>, field: &str, name: &str) -> usize {
    match names.get(name) {
        Some(&k) => k,
        None => {
            c.report(
                field,
                format!(
                    "weight set `{name}` is not defined (weight sets are: {})",
                    listing(names)
                ),
            );
            0
        }
    }
}

/// `dof` rows of `2·dof` finite entries.
fn check_reference_gain(c: &mut Checker, ctl: &Controller, dof: usize) {
    let Some(k) = &ctl.reference_gain else {
        return;
    };
    if k.len() != dof || k.iter().any(|row| row.len() != 2 * dof) {
        c.report(
            "controller.reference_gain",
            format!("gain must be {dof} rows of {} entries", 2 * dof),
        );
    }
    for row in k {
        c.within(
            "controller.reference_gain",
            "reference gain",
            row,
            MAX_MAGNITUDE,
        );
    }
}

/// The `n`×`n` matrix `what` (Q or R) of weight set `set`: finite, bounded, symmetric, and
/// positive definite (`definite`) or semi-definite. Zeros when its size is wrong.
fn weight_matrix(
    c: &mut Checker,
    at: &str,
    set: &str,
    what: &str,
    w: &Weight,
    n: usize,
    definite: bool,
) -> Vec<Vec<f64>> {
    let m: Vec<Vec<f64>> = match w {
        Weight::Diagonal(d) => {
            if d.len() != n {
                c.report(
                    at,
                    format!(
                        "weight set `{set}`: {what} diagonal has {} entries, expected {n} ({})",
                        d.len(),
                        sizes(what, n)
                    ),
                );
                return vec![vec![0.0; n]; n];
            }
            (0..n)
                .map(|i| (0..n).map(|j| if i == j { d[i] } else { 0.0 }).collect())
                .collect()
        }
        Weight::Full(rows) => {
            if rows.len() != n || rows.iter().any(|r| r.len() != n) {
                c.report(
                    at,
                    format!(
                        "weight set `{set}`: {what} must be {n}×{n} ({})",
                        sizes(what, n)
                    ),
                );
                return vec![vec![0.0; n]; n];
            }
            rows.clone()
        }
    };
    let flat: Vec<f64> = m.iter().flatten().copied().collect();
    if !c.within(
        at,
        &format!("weight set `{set}`: {what}"),
        &flat,
        MAX_WEIGHT,
    ) {
        return m;
    }
    let scale = flat.iter().fold(0.0_f64, |a, v| a.max(v.abs())).max(1e-300);
    for i in 0..n {
        for j in 0..i {
            if (m[i][j] - m[j][i]).abs() > 1e-12 * scale {
                c.report(at, format!("weight set `{set}`: {what} must be symmetric, entry ({i}, {j}) = {} but ({j}, {i}) = {}", m[i][j], m[j][i]));
                return m;
            }
        }
    }
    let eig = DMatrix::from_fn(n, n, |i, j| m[i][j]).symmetric_eigenvalues();
    let smallest = eig.iter().copied().fold(f64::INFINITY, f64::min);
    if definite && smallest <= 1e-12 * scale {
        c.report(at, format!("weight set `{set}`: {what} must be positive definite, its smallest eigenvalue is {smallest}"));
    } else if !definite && smallest < -1e-12 * scale {
        c.report(at, format!("weight set `{set}`: {what} must be positive semi-definite, its smallest eigenvalue is {smallest}"));
    }
    m
}

/// Why a weight matrix has `n` rows, for size messages.
fn sizes(what: &str, n: usize) -> String {
    if what == "Q" {
        format!(
            "one per state: {} joint positions, then {} velocities",
            n / 2,
            n / 2
        )
    } else {
        format!("one per joint: {n} joints")
    }
}
