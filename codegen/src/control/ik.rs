//! Inverse kinematics: the model's closed form when it declares one, damped least squares on
//! the emitted position Jacobian for any model.

use nalgebra::{DMatrix, DVector};

use crate::program::Inputs;
use crate::Analysis;

/// Why no joint solution was found.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum IkError {
    /// The closed form rejected the target; the message names the distance and the reach.
    #[error(
        "unreachable target ({x}, {y}, {z}) m: it is {distance:.4} m from the shoulder, {reason}"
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
    #[error("no joint solution found by damped least squares: {0}")]
    NoConvergence(String),
}

/// Closed-form IK when the model declares it, otherwise [`numeric`] from q = 0.
pub fn solve(a: &Analysis, target: [f64; 3]) -> Result<Vec<f64>, IkError> {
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
            (target[0] * target[0] + target[1] * target[1]).sqrt(),
            target[2] - geometry.shoulder_height,
        );
        let distance = (r1 * r1 + r2 * r2).sqrt();
        let reason = if g.meaning.contains("beyond") {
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

/// Damped least squares: q ← q + Jᵀ(JJᵀ + λ²I)⁻¹(p − FK(q)) with the emitted Jacobian, until
/// the position error is below 1e-10 m (at most 500 iterations).
pub fn numeric(a: &Analysis, target: [f64; 3], start: &[f64]) -> Result<Vec<f64>, IkError> {
    let n = a.model.dof();
    let fk = a.functions.get("forward_kinematics");
    let jac = a.functions.get("end_effector_jacobian");
    let mut q = start.to_vec();
    let lambda2 = 1e-4;
    let mut err_norm = f64::INFINITY;
    for _ in 0..500 {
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
    Err(IkError::NoConvergence(format!(
        "the tool stays {err_norm:.3e} m from the target (unreachable, or a bad start)"
    )))
}
