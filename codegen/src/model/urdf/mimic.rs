//! Mimic joints under `--mimic lock` (`MimicMode::Lock`): each becomes a fixed joint at its
//! offset (its origin followed by the turn or shift of `offset` about or along its axis), so
//! the merge step joins its child to its parent like any fixed joint. Under the default
//! `Couple` the joint stays moving and `assemble` writes its coupling.

use super::read::{Robot, UrdfJointKind};
use crate::model::rotation::{self, Matrix};

/// Turns every mimic joint into a fixed joint at its offset; the `<mimic>` is kept, so the
/// notes can say which fixed joints were locked mimic joints.
pub(super) fn lock(robot: &mut Robot<'_, '_>) {
    for joint in robot.joints.iter_mut() {
        let Some(mimic) = &joint.mimic else { continue };
        let offset = mimic.offset;
        let norm = joint.axis.iter().map(|a| a * a).sum::<f64>().sqrt();
        if norm > 0.0 && offset != 0.0 {
            let axis = joint.axis.map(|a| a / norm);
            let placed = rotation::rpy_matrix(joint.rpy);
            match joint.kind {
                UrdfJointKind::Prismatic => {
                    let shift = rotation::mul_vec(&placed, axis.map(|a| a * offset));
                    joint.xyz = [0, 1, 2].map(|i| joint.xyz[i] + shift[i]);
                }
                UrdfJointKind::Revolute | UrdfJointKind::Continuous => {
                    let turned = rotation::mul(&placed, &about(axis, offset));
                    joint.rpy = rotation::rpy_of(&rotation::snapped(turned));
                }
                UrdfJointKind::Fixed => {}
            }
        }
        joint.kind = UrdfJointKind::Fixed;
    }
}

/// The rotation by `angle` about the unit `axis` (Rodrigues).
fn about(axis: [f64; 3], angle: f64) -> Matrix {
    let (s, c) = angle.sin_cos();
    let [x, y, z] = axis;
    let v = 1.0 - c;
    [
        [c + x * x * v, x * y * v - z * s, x * z * v + y * s],
        [y * x * v + z * s, c + y * y * v, y * z * v - x * s],
        [z * x * v - y * s, z * y * v + x * s, c + z * z * v],
    ]
}
