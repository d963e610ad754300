//! Mimic joints under `--mimic lock` (`MimicMode::Lock`): each becomes a fixed joint at its
//! offset (its origin followed by the turn or shift of `offset` about or along its axis), so
//! the merge step joins its child to its parent like any fixed joint. Under the default
//! `Couple` the joint stays moving and `assemble` writes its coupling.

use super::read::{Robot, UrdfJointKind};
use super::tree::held;
use crate::model::rotation;

/// Turns every mimic joint into a fixed joint at its offset, placed as `--lock` places a
/// joint held at a value; the `<mimic>` is kept, so the notes can say which fixed joints were
/// locked mimic joints.
pub(super) fn lock(robot: &mut Robot<'_, '_>) {
    for joint in robot.joints.iter_mut() {
        let Some(mimic) = &joint.mimic else { continue };
        let moves = joint.axis.iter().any(|&a| a != 0.0);
        if moves && mimic.offset != 0.0 && joint.kind != UrdfJointKind::Fixed {
            // A prismatic joint moves its child's origin, a revolute one turns it.
            let (turn, xyz) = held(joint, Some(mimic.offset));
            if joint.kind == UrdfJointKind::Prismatic {
                joint.xyz = xyz;
            } else {
                joint.rpy = rotation::rpy_of(&turn);
            }
        }
        joint.kind = UrdfJointKind::Fixed;
    }
}
