//! Rules of the assembled model, checked only once every other rule holds: the mass matrix
//! must not be singular in every configuration (`mass_check`), and a closed-form inverse
//! kinematics must fit the arm's geometry.

use crate::model::mass_check::{singular_joint, Singular};
use crate::model::{JointKind, Model, Problem};

/// The first of these rules the model breaks, if any.
pub(super) fn problem(model: &Model) -> Option<Problem> {
    if let Some(s) = singular_joint(model) {
        let (joint, message) = singular_message(model, s);
        return Some(Problem {
            field: format!("joints[{}]", model.joints[joint].file_index),
            message,
        });
    }
    if model.ik.is_some() {
        if let Err(reason) = model.yaw_pitch_pitch() {
            return Some(Problem {
                field: "ik.kind".to_string(),
                message: format!(
                    "YawPitchPitch inverse kinematics does not fit this arm: {reason}"
                ),
            });
        }
    }
    None
}

/// The joint at fault and why M(q) is singular.
fn singular_message(model: &Model, s: Singular) -> (usize, String) {
    let name = |j: usize| format!("`{}`", model.joints[j].name);
    match s {
        Singular::NoMass { joint } => {
            let what = match model.joints[joint].kind {
                JointKind::Revolute => {
                    "every link it moves has its mass on the joint's axis, or none"
                }
                JointKind::Prismatic => "the links it moves have no mass",
            };
            (joint, format!(
                "joint {} moves no mass: {what}, so the mass matrix M(q) is singular in every configuration; give a link beyond the joint mass away from its axis, or give the joint an `armature`",
                name(joint)
            ))
        }
        Singular::Dependent { joint, with } => {
            let others: Vec<String> = with.iter().map(|&k| name(k)).collect();
            (joint, format!(
                "joint {} moves the arm exactly as {} {} (their axes coincide), so the mass matrix M(q) is singular in every configuration; remove one of them, or give the joint an `armature`",
                name(joint),
                if others.is_empty() { "the joints before it".to_string() } else { others.join(" and ") },
                if others.len() == 1 { "does" } else { "do" }
            ))
        }
    }
}
