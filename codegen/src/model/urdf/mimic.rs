//! Mimic joints: a `<mimic>` that names no joint of the file (kept independent, with a warning),
//! and mimic joints under `--mimic lock` (`MimicMode::Lock`): each becomes a fixed joint at its
//! offset (its origin followed by the turn or shift of `offset` about or along its axis), so
//! the merge step joins its child to its parent like any fixed joint. Under the default
//! `Couple` the joint stays moving and `assemble` writes its coupling.

use std::collections::BTreeSet;

use super::read::{Robot, UrdfJointKind};
use super::reader::Reader;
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

/// A `<mimic>` that names no joint of the file cannot couple anything: the joint is kept as an
/// independent joint (as Pinocchio's default loader reads every mimic joint) with one warning
/// at the `<mimic>` element.
pub(super) fn drop_dangling(reader: &mut Reader<'_, '_>, robot: &mut Robot<'_, '_>) {
    let names: BTreeSet<&str> = robot.joints.iter().map(|j| j.name).collect();
    for joint in robot.joints.iter_mut() {
        let Some(mimic) = &joint.mimic else { continue };
        if names.contains(mimic.leader) {
            continue;
        }
        let at = joint
            .node
            .children()
            .find(|c| c.has_tag_name("mimic"))
            .map_or(joint.node.range().start, |e| {
                e.attribute_node("joint")
                    .map_or(e.range().start, |a| a.range_value().start)
            });
        reader.warn(
            at,
            format!(
                "joint `{}`: `<mimic joint=\"{}\">` names no joint of the file, so it couples nothing; `{}` is imported as an independent joint (as Pinocchio's default loader reads it); name the joint it follows to couple it",
                joint.name, mimic.leader, joint.name
            ),
        );
        joint.mimic = None;
    }
}
