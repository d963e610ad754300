//! Rules of the end effector and of the inverse kinematics that places it: the end-effector
//! link exists and its point is finite; a closed-form solver's kind fits the joint count.

use std::collections::BTreeMap;

use super::checker::{listing, Checker};
use crate::model::schema::{EndEffector, IkKind, JointKind, ModelFile};
use crate::model::MAX_MAGNITUDE;

/// The index of the end-effector link (0 when it names none, and reported).
pub(super) fn check(
    c: &mut Checker,
    end_effector: &EndEffector,
    link_names: &BTreeMap<String, usize>,
) -> usize {
    let link = match link_names.get(&end_effector.link) {
        Some(&k) => k,
        None => {
            c.report(
                "end_effector.link",
                format!(
                    "end-effector link `{}` is not defined (links are: {})",
                    end_effector.link,
                    listing(link_names)
                ),
            );
            0
        }
    };
    c.within(
        "end_effector.point",
        "end-effector point",
        &end_effector.point,
        MAX_MAGNITUDE,
    );
    link
}

/// The joints a closed-form inverse kinematics needs. Whether it fits the arm's geometry is
/// checked on the assembled model ([`super::assembled`]).
pub(super) fn check_ik_kind(c: &mut Checker, file: &ModelFile) {
    let Some(ik) = &file.ik else {
        return;
    };
    let dof = file.joints.len();
    match ik.kind {
        IkKind::YawPitchPitch => {
            if dof != 3 || file.joints.iter().any(|j| j.kind != JointKind::Revolute) {
                c.report("ik.kind", format!("YawPitchPitch inverse kinematics needs 3 revolute joints, the model has {dof} joints"));
            }
        }
    }
}
