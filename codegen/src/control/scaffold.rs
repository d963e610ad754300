//! The controller section `armgen import` writes for a robot that has none, computed from the
//! joint limits and the lowered programs, with a sentence for every rule it follows (the
//! model layer's `ron_writer` writes it):
//!
//! - the operating point q*: each joint at 0 where 0 lies at least two position deviations
//!   Δq inside both limits, else the middle of its range (two deviations inside the limit of a
//!   joint limited on one side only);
//! - weights by Bryson's rule, Q = diag(1/Δq², 1/Δq̇²), R = diag(1/τ_max²), from the largest
//!   acceptable deviations: Δq a fraction of the joint's range, Δq̇ its velocity limit, τ_max
//!   its effort limit (defaults for joints without them, [`deviations`]);
//! - the feedforward law at the sample period [`SAMPLE_PERIOD`];
//! - waypoints reachable by construction: the tool positions FK(q) at corners of the box
//!   q* ± Δq (inside the limits) not below `home` = FK(q*), each chosen farthest from the ones
//!   before it.
//!
//! It never fails: every number comes from a validated model, and the closed-loop summary in
//! the comment is left out if the design does not exist.

use nalgebra::DMatrix;

use super::design::{self, Law};
use super::modes;
use crate::model::ron_writer::SectionComments;
use crate::model::schema::{Controller, ControllerForm, OperatingPoint, Weight, WeightSet};
use crate::model::urdf::UrdfImport;
use crate::model::{JointKind, JointSpec, Waypoint};
use crate::program::Lowered;

/// Δq is this fraction of a joint's range …
pub const RANGE_FRACTION: f64 = 0.1;
/// … at most this many radians (revolute joints, and those without position limits) …
pub const MAX_ANGLE_DEVIATION: f64 = 0.3;
/// … or metres (prismatic joints).
pub const MAX_TRAVEL_DEVIATION: f64 = 0.05;
/// Δq̇ of a revolute joint without a velocity limit (rad/s).
pub const DEFAULT_ANGULAR_SPEED: f64 = 2.0;
/// Δq̇ of a prismatic joint without a velocity limit (m/s).
pub const DEFAULT_LINEAR_SPEED: f64 = 0.5;
/// The smallest τ_max given to a joint without an effort limit (N·m or N).
pub const MIN_EFFORT: f64 = 1.0;
/// The control period (s): 100 Hz, the rate of the paper's controller.
pub const SAMPLE_PERIOD: f64 = 0.01;
/// How many waypoints follow `home`.
pub const WAYPOINTS: usize = 4;
/// The name of the weight set (the default and the waypoint set).
pub const WEIGHT_SET: &str = "bryson";
/// Weights are rounded to this many significant digits (readable, and Bryson's rule is a
/// starting point, not a precise quantity).
pub const DIGITS: usize = 4;
/// At most 2^this corners of the box are candidates (joints past it repeat the pattern).
const CORNER_BITS: usize = 8;

/// The largest acceptable deviation of each joint, Bryson's rule's inputs.
#[derive(Clone, Debug, PartialEq)]
pub struct Deviations {
    /// Δq (rad or m).
    pub position: Vec<f64>,
    /// Δq̇ (rad/s or m/s).
    pub velocity: Vec<f64>,
    /// τ_max (N·m or N).
    pub effort: Vec<f64>,
}

/// A scaffolded controller section and waypoints, with the reasons for them.
#[derive(Clone, Debug)]
pub struct Scaffold {
    /// The controller section.
    pub controller: Controller,
    /// `home`, then [`WAYPOINTS`] more.
    pub waypoints: Vec<Waypoint>,
    /// The configuration whose FK each waypoint is.
    pub configurations: Vec<Vec<f64>>,
    /// Bryson's rule's inputs.
    pub deviations: Deviations,
    /// The comments written with the section.
    pub comments: SectionComments,
}

/// The scaffold of the model `a` lowers (its own controller section, if any, is ignored).
pub fn scaffold(a: &Lowered) -> Scaffold {
    let joints = &a.model.joints;
    let position: Vec<f64> = joints.iter().map(position_deviation).collect();
    let q_star: Vec<f64> = joints
        .iter()
        .zip(&position)
        .map(|(j, &d)| operating_position(j, d))
        .collect();
    let u_star = design::gravity(a, &q_star);
    let deviations = Deviations {
        velocity: joints.iter().map(velocity_deviation).collect(),
        effort: efforts(joints, &u_star),
        position,
    };
    let (q_diag, r_diag) = bryson(&deviations);
    let configurations = waypoint_configurations(a, &q_star, &deviations.position);
    let waypoints: Vec<Waypoint> = configurations
        .iter()
        .enumerate()
        .map(|(k, q)| Waypoint {
            name: if k == 0 {
                "home".into()
            } else {
                format!("w{k}")
            },
            xyz: design::tool_position(a, q),
        })
        .collect();
    let controller = Controller {
        operating_point: Some(OperatingPoint {
            q: Some(q_star.clone()),
        }),
        form: ControllerForm::Feedforward,
        sample_period: SAMPLE_PERIOD,
        default_weights: Some(WEIGHT_SET.into()),
        weights: Some(vec![WeightSet {
            name: Some(WEIGHT_SET.into()),
            q: Some(Weight::Diagonal(q_diag.clone())),
            r: Some(Weight::Diagonal(r_diag.clone())),
        }]),
        waypoint_weights: Some(WEIGHT_SET.into()),
        reference_gain: None,
    };
    let summary = loop_summary(a, &q_star, &q_diag, &r_diag, &u_star, &deviations);
    let comments = comments(
        a,
        &q_star,
        &deviations,
        &configurations,
        &waypoints,
        summary,
    );
    Scaffold {
        controller,
        waypoints,
        configurations,
        deviations,
        comments,
    }
}

/// The RON text of an import with the scaffold's controller section and waypoints, and its
/// comments (what `armgen import` writes).
pub fn to_ron(imported: &UrdfImport, s: &Scaffold) -> String {
    let mut with = imported.clone();
    with.file.controller = Some(s.controller.clone());
    with.file.waypoints = s.waypoints.clone();
    with.to_ron_with_comments(&s.comments)
}

/// The joint's position limits (±∞ where absent).
fn range(j: &JointSpec) -> (f64, f64) {
    (j.limits.0, j.limits.1)
}

/// Δq: [`RANGE_FRACTION`] of the range, at most [`MAX_ANGLE_DEVIATION`] rad or
/// [`MAX_TRAVEL_DEVIATION`] m (the cap alone without both limits).
pub fn position_deviation(j: &JointSpec) -> f64 {
    let cap = match j.kind {
        JointKind::Revolute => MAX_ANGLE_DEVIATION,
        JointKind::Prismatic => MAX_TRAVEL_DEVIATION,
    };
    let (lo, hi) = range(j);
    let span = hi - lo;
    if span.is_finite() {
        (RANGE_FRACTION * span).min(cap)
    } else {
        cap
    }
}

/// q*: 0 where it lies at least 2Δq inside both limits, else the middle of the range, or 2Δq
/// inside the one limit of a joint limited on one side.
pub fn operating_position(j: &JointSpec, deviation: f64) -> f64 {
    let (lo, hi) = range(j);
    let margin = 2.0 * deviation;
    if lo + margin <= 0.0 && 0.0 <= hi - margin {
        0.0
    } else if lo.is_finite() && hi.is_finite() {
        0.5 * (lo + hi)
    } else if lo.is_finite() {
        lo + margin
    } else {
        hi - margin
    }
}

/// Δq̇: the velocity limit, or [`DEFAULT_ANGULAR_SPEED`] / [`DEFAULT_LINEAR_SPEED`].
pub fn velocity_deviation(j: &JointSpec) -> f64 {
    if j.velocity_limit.is_finite() {
        j.velocity_limit
    } else {
        match j.kind {
            JointKind::Revolute => DEFAULT_ANGULAR_SPEED,
            JointKind::Prismatic => DEFAULT_LINEAR_SPEED,
        }
    }
}

/// τ_max: the effort limit; without one, the largest effort limit of the other joints, or
/// when no joint has one, twice the largest holding torque |G(q*)|, at least [`MIN_EFFORT`].
pub fn efforts(joints: &[JointSpec], u_star: &[f64]) -> Vec<f64> {
    let limited = joints
        .iter()
        .map(|j| j.limits.2)
        .filter(|e| e.is_finite())
        .fold(None, |m: Option<f64>, e| Some(m.map_or(e, |m| m.max(e))));
    let holding = u_star.iter().fold(0.0_f64, |m, u| m.max(u.abs()));
    let fallback = limited.unwrap_or((2.0 * holding).max(MIN_EFFORT));
    joints
        .iter()
        .map(|j| {
            if j.limits.2.is_finite() {
                j.limits.2
            } else {
                fallback
            }
        })
        .collect()
}

/// The diagonals of Q (positions, then velocities) and R by Bryson's rule, rounded to
/// [`DIGITS`] significant digits.
pub fn bryson(d: &Deviations) -> (Vec<f64>, Vec<f64>) {
    let inverse_square = |v: &f64| round(1.0 / (v * v));
    let q = d
        .position
        .iter()
        .chain(&d.velocity)
        .map(inverse_square)
        .collect();
    let r = d.effort.iter().map(inverse_square).collect();
    (q, r)
}

/// `v` to [`DIGITS`] significant digits (by the decimal text, so the written number is
/// short).
fn round(v: f64) -> f64 {
    format!("{v:.prec$e}", prec = DIGITS - 1)
        .parse()
        .expect("a formatted float parses")
}

/// q*, then [`WAYPOINTS`] corners of the box q* ± Δq whose tool is not below FK(q*) (all
/// corners when too few are that high): each the candidate whose tool position is farthest
/// from those chosen before (the first of the farthest on a tie).
pub fn waypoint_configurations(a: &Lowered, q_star: &[f64], deviation: &[f64]) -> Vec<Vec<f64>> {
    let n = q_star.len();
    let bits = n.min(CORNER_BITS);
    let corners: Vec<Vec<f64>> = (0..1usize << bits)
        .map(|pattern| {
            (0..n)
                .map(|j| {
                    let sign = if pattern >> (j % bits) & 1 == 1 {
                        1.0
                    } else {
                        -1.0
                    };
                    q_star[j] + sign * deviation[j]
                })
                .collect()
        })
        .collect();
    let tool: Vec<[f64; 3]> = corners
        .iter()
        .map(|q| design::tool_position(a, q))
        .collect();
    let home = design::tool_position(a, q_star);
    // Not below home (against gravity), so that no waypoint goes under the surface a
    // table-mounted arm stands on; every corner when too few are that high.
    let g = a.model.gravity;
    let height = |p: &[f64; 3]| -(g[0] * p[0] + g[1] * p[1] + g[2] * p[2]);
    let high: Vec<usize> = (0..corners.len())
        .filter(|&k| height(&tool[k]) >= height(&home))
        .collect();
    let candidates: Vec<usize> = if high.len() >= WAYPOINTS {
        high
    } else {
        (0..corners.len()).collect()
    };
    let mut chosen = vec![home];
    let mut out = vec![q_star.to_vec()];
    for _ in 0..WAYPOINTS.min(candidates.len()) {
        let gap = |p: &[f64; 3]| {
            chosen
                .iter()
                .map(|c| distance(c, p))
                .fold(f64::INFINITY, f64::min)
        };
        let mut best = candidates[0];
        for &k in &candidates[1..] {
            if gap(&tool[k]) > gap(&tool[best]) {
                best = k;
            }
        }
        chosen.push(tool[best]);
        out.push(corners[best].clone());
    }
    out
}

/// The Euclidean distance (m).
pub fn distance(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt()
}

/// The sentence on the discrete closed loop at q*, when the design exists.
fn loop_summary(
    a: &Lowered,
    q_star: &[f64],
    q_diag: &[f64],
    r_diag: &[f64],
    u_star: &[f64],
    d: &Deviations,
) -> Option<String> {
    let q = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(q_diag));
    let r = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(r_diag));
    let design = design::design(a, Law::Feedforward, q_star, &q, &r, Some(SAMPLE_PERIOD)).ok()?;
    let solution = design.discrete.as_ref()?;
    let m = modes::modes(&solution.closed_loop_eigenvalues, Some(SAMPLE_PERIOD));
    let slow = m.first()?.natural_frequency;
    let fast = m.last()?.natural_frequency;
    let zeta = m.iter().map(|m| m.damping).fold(f64::INFINITY, f64::min);
    let radius = solution
        .closed_loop_eigenvalues
        .iter()
        .map(|z| z.norm())
        .fold(0.0_f64, f64::max);
    let holding = u_star
        .iter()
        .zip(&d.effort)
        .map(|(u, e)| u.abs() / e)
        .fold(0.0_f64, f64::max);
    let fast_note = if fast * SAMPLE_PERIOD > 1.0 {
        format!("; modes faster than 1/T (up to {fast:.0} rad/s here, from the velocity weights on light links) settle within a sample or two")
    } else {
        format!(", the fastest {fast:.3} rad/s")
    };
    Some(format!(
        "At the operating point the discrete loop (LQR on the zero-order-hold model at T = {} ms) is {}: every |z| ≤ {radius:.3}; mapped by s = ln(z)/T, the slowest mode is {slow:.3} rad/s, the damping ratio at least {zeta:.2}{fast_note}. The holding torque u* = G(q*) is at most {:.0} % of a joint's τ_max.",
        SAMPLE_PERIOD * 1e3,
        if solution.stabilising { "stable" } else { "NOT stable" },
        100.0 * holding
    ))
}

/// A joint's quantities in its units: (position, speed, effort).
fn units(j: &JointSpec) -> (&'static str, &'static str, &'static str) {
    match j.kind {
        JointKind::Revolute => ("rad", "rad/s", "N·m"),
        JointKind::Prismatic => ("m", "m/s", "N"),
    }
}

/// `(a, b, …)` to 4 decimals.
fn short(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:.4}")).collect();
    format!("({})", items.join(", "))
}

/// The comments of the section: one paragraph per rule, the joint-by-joint inputs.
fn comments(
    a: &Lowered,
    q_star: &[f64],
    d: &Deviations,
    configurations: &[Vec<f64>],
    waypoints: &[Waypoint],
    summary: Option<String>,
) -> SectionComments {
    let joints = &a.model.joints;
    let mut controller = vec![
        "Scaffolded by `armgen import` from the joint limits (`--no-controller` leaves it out): a starting point to design and tune from (`armgen lqr`, `armgen tune`), not a tuned controller.".to_string(),
    ];
    controller.extend(summary);
    let moved: Vec<&str> = joints
        .iter()
        .zip(q_star)
        .filter(|(_, &q)| q != 0.0)
        .map(|(j, _)| j.name.as_str())
        .collect();
    let operating_point = vec![format!(
        "x* = (q*, 0): each joint at 0 where 0 lies at least 2Δq (the position deviation below) inside both limits, else at the middle of its range (2Δq inside the limit of a joint limited on one side only){}.",
        if moved.is_empty() {
            ": every joint is at 0".to_string()
        } else {
            format!("; not at 0: {}", moved.join(", "))
        }
    )];
    let form = vec!["u = G(q_ref) − K (x − x_ref): gravity feedforward at the reference, K the LQR gain designed on the linearisation at x* (`GravityCompensation` applies G(q) instead).".to_string()];
    let sample_period = vec![format!(
        "T = {} ms (100 Hz, the paper's rate): the discrete gain is designed on the zero-order-hold model at T.",
        SAMPLE_PERIOD * 1e3
    )];
    let mut weights = vec![format!(
        "Bryson's rule: Q = diag(1/Δq², 1/Δq̇²), R = diag(1/τ_max²), rounded to {DIGITS} significant digits, from the largest acceptable deviations: Δq = {:.0} % of the joint's range, at most {MAX_ANGLE_DEVIATION} rad or {MAX_TRAVEL_DEVIATION} m (that much without position limits); Δq̇ = the velocity limit ({DEFAULT_ANGULAR_SPEED} rad/s or {DEFAULT_LINEAR_SPEED} m/s without one); τ_max = the effort limit (without one: the largest effort limit of the other joints, or when none has one twice the largest holding torque |G(q*)|, at least {MIN_EFFORT} N·m).",
        RANGE_FRACTION * 100.0
    )];
    for (k, j) in joints.iter().enumerate() {
        let (p, v, e) = units(j);
        weights.push(format!(
            "{}: Δq = {} {p}, Δq̇ = {} {v}, τ_max = {} {e}",
            j.name,
            trim(d.position[k]),
            trim(d.velocity[k]),
            trim(d.effort[k])
        ));
    }
    let gaps: Vec<f64> = pairs(waypoints.len())
        .map(|(i, k)| distance(&waypoints[i].xyz, &waypoints[k].xyz))
        .collect();
    let closest = gaps.iter().copied().fold(f64::INFINITY, f64::min);
    let waypoints_note = vec![format!(
        "Reachable by construction: each is the tool position FK(q) at the joint configuration q in the comment above it (rad or m), inside the joint limits: `home` at q*, then corners of the box q* ± Δq whose tool is not below home, each the one farthest from the waypoints before it. The closest two are {:.1} cm apart.",
        closest * 100.0
    )];
    SectionComments {
        controller,
        operating_point,
        form,
        sample_period,
        weights,
        weight_sets: vec![vec![
            "Bryson's rule from the joint limits (armgen import's scaffold).".to_string(),
        ]],
        waypoints: waypoints_note,
        each_waypoint: configurations
            .iter()
            .map(|q| vec![format!("q = {}", short(q))])
            .collect(),
    }
}

/// Every pair (i, k), i < k, of `n` items.
fn pairs(n: usize) -> impl Iterator<Item = (usize, usize)> {
    (0..n).flat_map(move |i| (i + 1..n).map(move |k| (i, k)))
}

/// A number as short as it reads (at most 4 significant digits).
fn trim(v: f64) -> String {
    let r = format!("{v:.3e}").parse::<f64>().unwrap_or(v);
    format!("{r}")
}
