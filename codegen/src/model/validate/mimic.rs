//! The rules of mimic joints: the joint followed exists, is another joint, and is not itself
//! a mimic joint (a chain of couplings is written as couplings to the first joint); the
//! multiplier and offset are finite and bounded. The joints are then split into the
//! independent ones (the order of q) and the mimic ones, numbered after them.

use std::collections::BTreeMap;

use super::checker::Checker;
use crate::model::schema::Joint;
use crate::model::{Coupling, JointSpec, MAX_MAGNITUDE};

/// The independent joints, the mimic joints, and `child_of` renumbered (link → joint in the
/// full numbering: independent joints first, then mimic joints).
pub(super) struct Split {
    pub(super) joints: Vec<JointSpec>,
    pub(super) mimics: Vec<JointSpec>,
    pub(super) child_of: BTreeMap<usize, usize>,
}

/// Checks the `mimic` of every joint and splits `specs` (one per entry of `joints`).
pub(super) fn split(
    c: &mut Checker,
    joints: &[Joint],
    specs: Vec<JointSpec>,
    child_of: &BTreeMap<usize, usize>,
) -> Split {
    let independent: Vec<usize> = (0..joints.len())
        .filter(|&i| joints[i].mimic.is_none())
        .collect();
    let mimic: Vec<usize> = (0..joints.len())
        .filter(|&i| joints[i].mimic.is_some())
        .collect();
    // File index → full index.
    let mut full = vec![0; joints.len()];
    for (k, &i) in independent.iter().chain(&mimic).enumerate() {
        full[i] = k;
    }
    let mut couplings = BTreeMap::new();
    for &i in &mimic {
        if let Some(coupling) = coupling(c, joints, i, &full) {
            couplings.insert(i, coupling);
        }
    }
    let mut specs: Vec<Option<JointSpec>> = specs.into_iter().map(Some).collect();
    let mut take = |i: usize| specs[i].take().expect("each joint taken once");
    let out_joints = independent.iter().map(|&i| take(i)).collect();
    let mimics = mimic
        .iter()
        .map(|&i| {
            let mut spec = take(i);
            // A coupling with a problem was reported; the model is not built then.
            spec.mimic = Some(couplings.get(&i).copied().unwrap_or(Coupling {
                leader: 0,
                multiplier: 1.0,
                offset: 0.0,
            }));
            spec
        })
        .collect();
    Split {
        joints: out_joints,
        mimics,
        child_of: child_of.iter().map(|(&l, &j)| (l, full[j])).collect(),
    }
}

/// The coupling of joint `i`, or `None` with the problem reported.
fn coupling(c: &mut Checker, joints: &[Joint], i: usize, full: &[usize]) -> Option<Coupling> {
    let j = &joints[i];
    let m = j.mimic.as_ref().expect("a mimic joint");
    let at = format!("joints[{i}].mimic");
    let numbers_ok = c.within(
        &format!("{at}.multiplier"),
        &format!("joint `{}`: mimic multiplier", j.name),
        &[m.multiplier],
        MAX_MAGNITUDE,
    ) & c.within(
        &format!("{at}.offset"),
        &format!("joint `{}`: mimic offset", j.name),
        &[m.offset],
        MAX_MAGNITUDE,
    );
    let Some(leader) = joints.iter().position(|k| k.name == m.joint) else {
        let names: Vec<&str> = joints
            .iter()
            .filter(|k| k.mimic.is_none())
            .map(|k| k.name.as_str())
            .collect();
        c.report(
            format!("{at}.joint"),
            format!(
                "joint `{}` mimics `{}`, which is not a joint of the model (independent joints are: {}); name one of them",
                j.name,
                m.joint,
                names.join(", ")
            ),
        );
        return None;
    };
    if leader == i {
        c.report(
            format!("{at}.joint"),
            format!(
                "joint `{}` mimics itself; name the joint it follows",
                j.name
            ),
        );
        return None;
    }
    if let Some(next) = &joints[leader].mimic {
        c.report(
            format!("{at}.joint"),
            format!(
                "joint `{}` mimics `{}`, which itself mimics `{}`: chained mimic joints are not supported; couple `{}` to `{}` directly (multipliers multiply, offsets add up)",
                j.name, m.joint, next.joint, j.name, next.joint
            ),
        );
        return None;
    }
    numbers_ok.then_some(Coupling {
        leader: full[leader],
        multiplier: m.multiplier,
        offset: m.offset,
    })
}
