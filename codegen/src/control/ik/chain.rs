//! The tool frame's orientation and its rotational Jacobian, computed numerically from the
//! model's joint transforms (URDF conventions: a joint's origin `xyz`, `rpy`, then its motion
//! about or along `axis`), mimic joints through q_full = G q + b.
//!
//! This is the one place control evaluates the model without a lowered program: the emitted
//! function set has the tool's position and position Jacobian (`forward_kinematics`,
//! `end_effector_jacobian`), which the solver uses, but not its orientation, which only an
//! orientation target needs. It must never replace those programs for the position.

use nalgebra::{DMatrix, Matrix3, Vector3};

use crate::model::rotation::{about_axis, rpy_matrix};
use crate::model::{JointKind, Model};

/// A `[row][column]` matrix as nalgebra's.
fn matrix(m: [[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| m[i][j])
}

/// The rotation from the tool link's axes to the base axes at `q`, and the 3×N Jacobian of
/// the tool's angular velocity in the base frame (ω = J_ω q̇, rad/s per rad/s or per m/s).
pub(super) fn orientation(model: &Model, q: &[f64]) -> (Matrix3<f64>, DMatrix<f64>) {
    let full = model.full_positions(q);
    let coupling = model.coupling_jacobian();
    let mut rotation = Matrix3::identity();
    let mut jacobian = DMatrix::zeros(3, model.dof());
    for j in model.chain_to(model.end_effector.0) {
        let joint = model.full_joint(j);
        rotation *= matrix(rpy_matrix(joint.rpy));
        if joint.kind == JointKind::Revolute {
            let axis = rotation * Vector3::from(joint.axis);
            for (k, g) in coupling[j].iter().enumerate() {
                if *g != 0.0 {
                    let mut column = jacobian.column_mut(k);
                    column += axis * *g;
                }
            }
            rotation *= matrix(about_axis(joint.axis, full[j]));
        }
    }
    (rotation, jacobian)
}

/// The rotation vector (axis × angle, rad, base frame) that turns `from` into `to`:
/// log(to · fromᵀ). Its norm is the angle between the two orientations, in [0, π].
pub(super) fn rotation_error(to: &Matrix3<f64>, from: &Matrix3<f64>) -> Vector3<f64> {
    let r = to * from.transpose();
    let skew = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    );
    // The skew part is 2 sin θ · axis and the trace 1 + 2 cos θ: atan2 keeps every digit of θ
    // near 0 and π, where acos of the trace alone would lose half of them.
    let angle = (skew.norm() / 2.0).atan2((r.trace() - 1.0) / 2.0);
    if angle < 1e-6 {
        // sin θ ≈ θ: the skew part is 2θ·axis to third order.
        return skew / 2.0;
    }
    if angle < std::f64::consts::PI - 1e-6 {
        return skew * (angle / (2.0 * angle.sin()));
    }
    // Near a half turn the skew part vanishes: the axis from the symmetric part,
    // (R + Rᵀ)/2 − cos θ·I = (1 − cos θ)·a aᵀ, its largest column normalised, signed by the
    // skew part.
    let s = (r + r.transpose()) / 2.0 - Matrix3::identity() * ((r.trace() - 1.0) / 2.0);
    let k = (0..3)
        .max_by(|&a, &b| s[(a, a)].total_cmp(&s[(b, b)]))
        .expect("three columns");
    let mut axis = s.column(k).normalize();
    if axis.dot(&skew) < 0.0 {
        axis = -axis;
    }
    axis * angle
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_error_is_the_angle_about_the_axis() {
        for angle in [
            0.0,
            1e-8,
            0.3,
            2.0,
            std::f64::consts::PI - 1e-9,
            std::f64::consts::PI,
        ] {
            let axis = Vector3::new(1.0, -2.0, 0.5).normalize();
            let r = matrix(about_axis([axis.x, axis.y, axis.z], angle));
            let e = rotation_error(&r, &Matrix3::identity());
            assert!((e - axis * angle).norm() < 1e-9, "{angle}: {e:?}");
        }
    }
}
