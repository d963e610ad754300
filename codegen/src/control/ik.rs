//! Inverse kinematics: the model's closed form when it declares one, damped least squares on
//! the emitted position Jacobian for any model.

use nalgebra::{DMatrix, DVector};

use crate::program::Inputs;
use crate::program::Lowered;

/// Why no joint solution was found.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum IkError {
    /// The closed form rejected the target; the message names the distance and the reach.
    #[error(
        "unreachable target ({x:?}, {y:?}, {z:?}) m: it is {} m from the shoulder, {reason}",
        metres(*distance)
    )]
    Unreachable {
        /// Target x.
        x: f64,
        /// Target y.
        y: f64,
        /// Target z.
        z: f64,
        /// Distance from the shoulder (m).
        distance: f64,
        /// What is violated.
        reason: String,
    },
    /// Damped least squares did not reach the target.
    #[error(
        "no joint solution found for the target ({x:?}, {y:?}, {z:?}) m by damped least squares from q = 0: the tool stays {error:.3e} m from it after {iterations} iterations{}",
        reach.map_or_else(String::new, |r| format!("; the arm reaches at most {} m from its base, the target is {} m away", metres(r), metres(x.hypot(*y).hypot(*z))))
    )]
    NoConvergence {
        /// Target x.
        x: f64,
        /// Target y.
        y: f64,
        /// Target z.
        z: f64,
        /// The remaining distance from the tool to the target (m).
        error: f64,
        /// The iterations made.
        iterations: usize,
        /// An upper bound of the distance from the base the tool can reach (the sum of the
        /// lengths along the chain to it), when every joint on the way is revolute.
        reach: Option<f64>,
    },
}

/// Closed-form IK when the model declares it, otherwise [`numeric`] from q = 0.
pub fn solve(a: &Lowered, target: [f64; 3]) -> Result<Vec<f64>, IkError> {
    let Some(p) = a
        .functions
        .programs
        .iter()
        .find(|p| p.name == "inverse_kinematics")
    else {
        return numeric(a, target, &vec![0.0; a.model.dof()]);
    };
    p.run(&Inputs {
        point: &target,
        ..Default::default()
    })
    .map(|mut o| o.remove(0))
    .map_err(|g| {
        let geometry = a
            .model
            .yaw_pitch_pitch()
            .expect("declared IK has its geometry");
        let (r1, r2) = (
            target[0].hypot(target[1]),
            target[2] - geometry.shoulder_height,
        );
        let distance = r1.hypot(r2);
        let beyond = matches!(&g, crate::program::RunError::Guard(f) if f.code == crate::program::IK_BEYOND_REACH);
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
            distance,
            reason,
        }
    })
}

/// The most iterations of [`numeric`].
const ITERATIONS: usize = 500;

/// Damped least squares: q ← q + Jᵀ(JJᵀ + λ²I)⁻¹(p − FK(q)) with the emitted Jacobian, until
/// the position error is below 1e-10 m (at most [`ITERATIONS`] iterations).
pub fn numeric(a: &Lowered, target: [f64; 3], start: &[f64]) -> Result<Vec<f64>, IkError> {
    let n = a.model.dof();
    let fk = a
        .functions
        .get("forward_kinematics")
        .expect("every model has forward kinematics");
    let jac = a
        .functions
        .get("end_effector_jacobian")
        .expect("every model has an end-effector Jacobian");
    let mut q = start.to_vec();
    let lambda2 = 1e-4;
    let mut err_norm = f64::INFINITY;
    for _ in 0..ITERATIONS {
        let p = fk
            .run(&Inputs {
                q: &q,
                ..Default::default()
            })
            .expect("no guards")
            .remove(0);
        let e = DVector::from_iterator(3, (0..3).map(|i| target[i] - p[i]));
        err_norm = e.norm();
        if err_norm < 1e-10 {
            return Ok(q);
        }
        let j = DMatrix::from_row_slice(
            3,
            n,
            &jac.run(&Inputs {
                q: &q,
                ..Default::default()
            })
            .expect("no guards")
            .remove(0),
        );
        let jjt = &j * j.transpose() + DMatrix::identity(3, 3) * lambda2;
        let Some(step) = jjt.lu().solve(&e) else {
            break;
        };
        let dq = j.transpose() * step;
        for i in 0..n {
            q[i] += dq[i];
        }
    }
    Err(IkError::NoConvergence {
        x: target[0],
        y: target[1],
        z: target[2],
        error: err_norm,
        iterations: ITERATIONS,
        reach: reach(a),
    })
}

/// A distance for a message: four decimals, or the shortest exact form when it is huge or tiny
/// (never 300 digits).
fn metres(v: f64) -> String {
    if v.is_finite() && (1e-3..1e6).contains(&v.abs()) {
        format!("{v:.4}")
    } else {
        format!("{v:?}")
    }
}

/// The sum of the lengths from the base to the tool (joint offsets and the tool point), an
/// upper bound of how far the tool gets from the base; `None` if a prismatic joint is on the
/// way (it can extend).
fn reach(a: &Lowered) -> Option<f64> {
    let m = &a.model;
    let norm = |v: [f64; 3]| v[0].hypot(v[1]).hypot(v[2]);
    let (mut link, point) = m.end_effector;
    let mut total = norm(point);
    while let Some(j) = m.links[link].parent_joint {
        let joint = m.full_joint(j);
        if joint.kind != crate::model::JointKind::Revolute {
            return None;
        }
        total += norm(joint.xyz);
        link = joint.parent;
    }
    Some(total)
}
