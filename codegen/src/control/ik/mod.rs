//! Inverse kinematics of any serial arm: the joint positions that put the tool at a point, and
//! optionally in an orientation, within the joint limits.
//!
//! A position target on a model that declares a closed form (the paper's yaw–pitch–pitch arm)
//! is solved by the emitted `inverse_kinematics` program; its solution is checked against
//! the limits (a revolute joint may move by whole turns into them) and, when it is outside,
//! the general search looks for another branch within them. Every other target is searched
//! for by Levenberg–Marquardt ([`search`]) from several deterministic seeds ([`seeds`]),
//! every iterate inside the limits (projection with an active set), the first seed that
//! converges winning. When none converges within the limits the same seeds are searched
//! without them, to tell a target reachable only outside the limits ([`IkError::OutsideLimits`])
//! from one the arm cannot reach at all ([`IkError::NoConvergence`]). Nothing here returns
//! a solution outside the limits.

mod chain;
mod error;
mod search;
mod seeds;

use nalgebra::{Matrix3, Vector3};

pub use error::{IkError, LimitViolation};
pub use search::{MAX_ITERATIONS, ORIENTATION_TOLERANCE, POSITION_TOLERANCE};
pub use seeds::{Seed, Seeds, QUASI_RANDOM};

use crate::model::{JointKind, Model};
use crate::program::{Inputs, Lowered};
use search::{Found, Problem};

/// What the tool should reach.
#[derive(Clone, Debug, PartialEq)]
pub struct IkTarget {
    /// The tool point in the base frame (m).
    pub position: [f64; 3],
    /// The tool link's orientation, base axes from its axes (`[row][column]`), or `None` for a
    /// position target. Needs an arm with at least six joints.
    pub rotation: Option<[[f64; 3]; 3]>,
}

impl IkTarget {
    /// A position target.
    pub fn position(position: [f64; 3]) -> Self {
        IkTarget {
            position,
            rotation: None,
        }
    }

    /// A position and the orientation R = Rz(yaw)·Ry(pitch)·Rx(roll) (URDF's roll-pitch-yaw,
    /// rad).
    pub fn with_rpy(position: [f64; 3], rpy: [f64; 3]) -> Self {
        IkTarget {
            position,
            rotation: Some(crate::model::rotation::rpy_matrix_unsnapped(rpy)),
        }
    }
}

/// How a solution was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// The model's closed form.
    ClosedForm,
    /// Levenberg–Marquardt within the limits.
    LevenbergMarquardt,
}

/// Joint positions that reach a target within the limits, and how well.
#[derive(Clone, Debug, PartialEq)]
pub struct IkSolution {
    /// Joint positions (rad or m), each within its limits.
    pub q: Vec<f64>,
    /// |target − FK(q)| (m), by the emitted `forward_kinematics`.
    pub position_error: f64,
    /// The angle between the target and the tool's orientation (rad), with an orientation
    /// target.
    pub orientation_error: Option<f64>,
    /// The iterations made over every seed tried (0 for the closed form).
    pub iterations: usize,
    /// The seed whose search converged.
    pub seed: Seed,
    /// How many seeds were tried, that one included.
    pub seeds_tried: usize,
    /// Closed form or search.
    pub method: Method,
}

/// The closed form when the model declares one, otherwise the search with the default
/// [`Seeds`]; the solution is within the joint limits.
pub fn solve(a: &Lowered, target: [f64; 3]) -> Result<Vec<f64>, IkError> {
    solve_target(a, &IkTarget::position(target), &Seeds::default()).map(|s| s.q)
}

/// Position targets in order (waypoints), each within the limits: the first like [`solve`],
/// each next one seeded first with the previous solution, so that consecutive solutions stay
/// on one branch where they can. The error carries the index of the target that failed.
pub fn solve_sequence(
    a: &Lowered,
    targets: &[[f64; 3]],
) -> Result<Vec<IkSolution>, (usize, IkError)> {
    let mut out: Vec<IkSolution> = Vec::with_capacity(targets.len());
    for (k, t) in targets.iter().enumerate() {
        let seeds = Seeds {
            given: out.last().map(|s| s.q.clone()).into_iter().collect(),
            ..Seeds::default()
        };
        out.push(solve_target(a, &IkTarget::position(*t), &seeds).map_err(|e| (k, e))?);
    }
    Ok(out)
}

/// The search from `start` alone (clamped into the limits), no closed form.
pub fn numeric(a: &Lowered, target: [f64; 3], start: &[f64]) -> Result<Vec<f64>, IkError> {
    let seeds = Seeds {
        given: vec![start.to_vec()],
        operating_point: false,
        quasi_random: 0,
    };
    let t = IkTarget::position(target);
    validate(&a.model, &t)?;
    within_reach(&a.model, &t)?;
    let p = problem(a, &t, true);
    let tried = seeds::seeds(&a.model, &seeds)
        .into_iter()
        .filter(|(s, _)| matches!(s, Seed::Given(_)))
        .collect();
    search_all(a, &t, &p, tried).map(|s| s.q)
}

/// A solution of `target` within the joint limits: the closed form for a position target on
/// a model that declares one, else Levenberg–Marquardt from each of `seeds` in turn.
pub fn solve_target(a: &Lowered, target: &IkTarget, seeds: &Seeds) -> Result<IkSolution, IkError> {
    validate(&a.model, target)?;
    let p = problem(a, target, true);
    let mut tried = seeds::seeds(&a.model, seeds);
    if target.rotation.is_none() {
        if let Some(q) = closed_form(a, target.position)? {
            if let Some(q) = into_limits(&a.model, &q) {
                let e = p.error(&q);
                return Ok(IkSolution {
                    q,
                    position_error: e.norm(),
                    orientation_error: None,
                    iterations: 0,
                    seed: Seed::ClosedForm,
                    seeds_tried: 0,
                    method: Method::ClosedForm,
                });
            }
            tried.insert(0, (Seed::ClosedForm, seeds::clamp(&a.model, &q)));
        }
    }
    within_reach(&a.model, target)?;
    search_all(a, target, &p, tried)
}

/// The search from each seed until one converges; then, failing that, the diagnosis.
fn search_all(
    a: &Lowered,
    target: &IkTarget,
    p: &Problem<'_>,
    tried: Vec<(Seed, Vec<f64>)>,
) -> Result<IkSolution, IkError> {
    let mut iterations = 0;
    let mut best: Option<Found> = None;
    for (k, (seed, start)) in tried.iter().enumerate() {
        let found = p.search(start.clone());
        iterations += found.iterations;
        if found.converged {
            return Ok(solution(&a.model, found, iterations, seed.clone(), k + 1));
        }
        keep_closest(&mut best, found);
    }
    let bounded = a
        .model
        .joints
        .iter()
        .any(|j| j.limits.0.is_finite() || j.limits.1.is_finite());
    if bounded {
        diagnose(a, target, &tried, iterations)
    } else {
        Err(no_convergence(a, target, best, iterations, tried.len()))
    }
}

/// `found` in `best` when it came closer to the target.
fn keep_closest(best: &mut Option<Found>, found: Found) {
    if best
        .as_ref()
        .is_none_or(|b| found.position_error < b.position_error)
    {
        *best = Some(found);
    }
}

/// The error for a target no seed reached: the closest approach.
fn no_convergence(
    a: &Lowered,
    target: &IkTarget,
    best: Option<Found>,
    iterations: usize,
    seeds: usize,
) -> IkError {
    let best = best.expect("at least the mid-range seed");
    let [x, y, z] = target.position;
    IkError::NoConvergence {
        x,
        y,
        z,
        oriented: target.rotation.is_some(),
        error: best.position_error,
        orientation_error: best.orientation_error,
        iterations,
        seeds,
        reach: reach(&a.model),
    }
}

/// No seed converged within the limits: search again without them. A solution there that
/// whole turns bring into the limits is a solution; one that is not names its violations.
fn diagnose(
    a: &Lowered,
    target: &IkTarget,
    tried: &[(Seed, Vec<f64>)],
    mut iterations: usize,
) -> Result<IkSolution, IkError> {
    let free = problem(a, target, false);
    let mut best: Option<Found> = None;
    for (k, (seed, start)) in tried.iter().enumerate() {
        let found = free.search(start.clone());
        iterations += found.iterations;
        if found.converged {
            if let Some(q) = into_limits(&a.model, &found.q) {
                let found = Found { q, ..found };
                return Ok(solution(&a.model, found, iterations, seed.clone(), k + 1));
            }
            let [x, y, z] = target.position;
            return Err(IkError::OutsideLimits {
                x,
                y,
                z,
                oriented: target.rotation.is_some(),
                violations: violations(&a.model, &found.q),
                q: found.q,
                seeds: tried.len(),
            });
        }
        keep_closest(&mut best, found);
    }
    Err(no_convergence(a, target, best, iterations, tried.len()))
}

/// A converged search as a solution, joints without limits wrapped into (−π, π].
fn solution(
    model: &Model,
    found: Found,
    iterations: usize,
    seed: Seed,
    seeds_tried: usize,
) -> IkSolution {
    let q = found
        .q
        .iter()
        .zip(&model.joints)
        .map(|(&v, j)| {
            let unbounded = j.limits.0 == f64::NEG_INFINITY && j.limits.1 == f64::INFINITY;
            if j.kind == JointKind::Revolute && unbounded {
                let w = v.rem_euclid(std::f64::consts::TAU);
                if w > std::f64::consts::PI {
                    w - std::f64::consts::TAU
                } else {
                    w
                }
            } else {
                v
            }
        })
        .collect();
    IkSolution {
        q,
        position_error: found.position_error,
        orientation_error: found.orientation_error,
        iterations,
        seed,
        seeds_tried,
        method: Method::LevenbergMarquardt,
    }
}

/// `q` with each revolute joint outside its limits moved by whole turns into them, or `None`
/// when some joint cannot be brought inside.
fn into_limits(model: &Model, q: &[f64]) -> Option<Vec<f64>> {
    q.iter()
        .zip(&model.joints)
        .map(|(&v, j)| {
            let (lo, hi, _) = j.limits;
            if (lo..=hi).contains(&v) {
                return Some(v);
            }
            if j.kind != JointKind::Revolute || !lo.is_finite() {
                return None;
            }
            let turn = std::f64::consts::TAU;
            let moved = v + ((lo - v) / turn).ceil() * turn;
            (moved <= hi).then_some(moved)
        })
        .collect()
}

/// The joints of `q` outside their limits.
fn violations(model: &Model, q: &[f64]) -> Vec<LimitViolation> {
    q.iter()
        .zip(&model.joints)
        .filter(|(v, j)| !(j.limits.0..=j.limits.1).contains(*v))
        .map(|(&value, j)| LimitViolation {
            joint: j.name.clone(),
            value,
            lower: j.limits.0,
            upper: j.limits.1,
        })
        .collect()
}

/// The search problem for a [`validate`]d `target`, within the limits or not.
fn problem<'a>(a: &'a Lowered, target: &IkTarget, limits: bool) -> Problem<'a> {
    let model = &a.model;
    let get = |name| {
        a.functions
            .get(name)
            .expect("every model has its kinematics")
    };
    let (lower, upper) = if limits {
        model
            .joints
            .iter()
            .map(|j| (j.limits.0, j.limits.1))
            .unzip()
    } else {
        (
            vec![f64::NEG_INFINITY; model.dof()],
            vec![f64::INFINITY; model.dof()],
        )
    };
    Problem {
        a,
        fk: get("forward_kinematics"),
        jacobian: get("end_effector_jacobian"),
        position: Vector3::from(target.position),
        rotation: target.rotation.map(|r| Matrix3::from_fn(|i, j| r[i][j])),
        lower,
        upper,
    }
}

/// The most |RᵀR − I| entry and |det R − 1| of an orientation target.
const ROTATION_TOLERANCE: f64 = 1e-6;

/// The target's own problems, before anything runs: a value not finite, a matrix that is not
/// a rotation, an orientation for fewer than six joints.
fn validate(model: &Model, target: &IkTarget) -> Result<(), IkError> {
    let finite = target
        .position
        .iter()
        .chain(target.rotation.iter().flatten().flatten());
    if let Some(v) = finite.into_iter().find(|v| !v.is_finite()) {
        return Err(IkError::InvalidTarget(format!(
            "the target has a value that is not finite ({v})"
        )));
    }
    if let Some(r) = target.rotation {
        if model.dof() < 6 {
            return Err(IkError::InvalidTarget(format!(
                "an orientation target needs an arm with at least 6 joints (3 for the position, 3 for the orientation); the model has {}: give the position alone",
                model.dof()
            )));
        }
        let m = Matrix3::from_fn(|i, j| r[i][j]);
        let off = (m.transpose() * m - Matrix3::identity()).abs().max();
        if off > ROTATION_TOLERANCE || (m.determinant() - 1.0).abs() > ROTATION_TOLERANCE {
            return Err(IkError::InvalidTarget(format!(
                "the target orientation is not a rotation matrix (|RᵀR − I| up to {off:.1e}, det R = {:.6}; needs orthonormal rows and det R = 1 within {ROTATION_TOLERANCE:e})",
                m.determinant()
            )));
        }
    }
    Ok(())
}

/// A target farther from the base than the sum of the arm's lengths, refused before a search.
fn within_reach(model: &Model, target: &IkTarget) -> Result<(), IkError> {
    let [x, y, z] = target.position;
    if let Some(r) = reach(model) {
        let distance = x.hypot(y).hypot(z);
        if distance > r * (1.0 + 1e-12) {
            return Err(IkError::OutsideWorkspace {
                x,
                y,
                z,
                distance,
                reach: r,
            });
        }
    }
    Ok(())
}

/// The closed form's solution, `None` when the model declares none.
fn closed_form(a: &Lowered, target: [f64; 3]) -> Result<Option<Vec<f64>>, IkError> {
    let Some(p) = a
        .functions
        .programs
        .iter()
        .find(|p| p.name == "inverse_kinematics")
    else {
        return Ok(None);
    };
    p.run(&Inputs {
        point: &target,
        ..Default::default()
    })
    .map(|mut o| Some(o.remove(0)))
    .map_err(|g| closed_form_error(a, target, &g))
}

/// The closed form's guard as the distance from the shoulder and the reach it violates.
fn closed_form_error(a: &Lowered, target: [f64; 3], g: &crate::program::RunError) -> IkError {
    let geometry = a
        .model
        .yaw_pitch_pitch()
        .expect("declared IK has its geometry");
    let (r1, r2) = (
        target[0].hypot(target[1]),
        target[2] - geometry.shoulder_height,
    );
    let beyond = matches!(g, crate::program::RunError::Guard(f) if f.code == crate::program::IK_BEYOND_REACH);
    let reason = if beyond {
        format!(
            "beyond the reach l2 + l3 = {} m (the boundary itself is singular)",
            geometry.reach()
        )
    } else {
        format!(
            "inside the inner reach |l2 − l3| = {} m",
            geometry.inner_reach()
        )
    };
    IkError::Unreachable {
        x: target[0],
        y: target[1],
        z: target[2],
        distance: r1.hypot(r2),
        reason,
    }
}

/// The sum of the lengths from the base to the tool (joint offsets and the tool point), an
/// upper bound of how far the tool gets from the base; `None` if a prismatic joint is on the
/// way (it can extend).
fn reach(m: &Model) -> Option<f64> {
    let norm = |v: [f64; 3]| v[0].hypot(v[1]).hypot(v[2]);
    let (mut link, point) = m.end_effector;
    let mut total = norm(point);
    while let Some(j) = m.links[link].parent_joint {
        let joint = m.full_joint(j);
        if joint.kind != JointKind::Revolute {
            return None;
        }
        total += norm(joint.xyz);
        link = joint.parent;
    }
    Some(total)
}
