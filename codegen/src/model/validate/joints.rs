//! Rules of the joints: unique names; ends that name existing, distinct links, each link the
//! child of at most one joint; finite origins; a non-zero axis (normalised here); non-negative
//! friction and armature (viscous and Coulomb); limits that are ordered, bounded and positive where they must be.

use std::collections::BTreeMap;

use super::checker::{listing, Checker, Item};
use crate::model::schema::Joint;
use crate::model::{JointSpec, MAX_MAGNITUDE};

/// The checked joints.
pub(super) struct Joints {
    /// One per joint; an end that names no link is `usize::MAX`.
    pub(super) specs: Vec<JointSpec>,
    /// Link index → the joint whose child it is.
    pub(super) child_of: BTreeMap<usize, usize>,
    /// Every end names a link, no joint is its own parent, no link has two parent joints.
    pub(super) ends_resolved: bool,
}

/// Joint names only need to be unique; nothing refers to them by name.
pub(super) fn check_names(c: &mut Checker, joints: &[Joint]) {
    let _ = c.names("joints", "joint", joints.iter().map(|j| j.name.as_str()));
}

/// Checks every joint against the links `link_names` (name → index).
pub(super) fn check(
    c: &mut Checker,
    joints: &[Joint],
    link_names: &BTreeMap<String, usize>,
) -> Joints {
    let mut out = Joints {
        specs: Vec::with_capacity(joints.len()),
        child_of: BTreeMap::new(),
        ends_resolved: true,
    };
    for (i, j) in joints.iter().enumerate() {
        let item = Item::new("joints", i, "joint", &j.name);
        let at = &item.at;
        let resolved_before = c.problems.len();
        let (parent, child) = ends(c, at, i, joints, link_names, &mut out.child_of);
        if c.problems.len() > resolved_before {
            out.ends_resolved = false;
        }
        item.within(c, "origin.xyz", "origin translation", &j.origin.xyz);
        item.within(c, "origin.rpy", "origin rotation", &j.origin.rpy);
        let axis = unit_axis(c, &item, j);
        item.non_negative(c, "friction", "friction", j.friction);
        item.non_negative(c, "armature", "armature", j.armature);
        item.non_negative(c, "coulomb", "Coulomb friction", j.coulomb);
        let (limits, velocity_limit) = limits(c, at, j);
        out.specs.push(JointSpec {
            name: j.name.clone(),
            kind: j.kind,
            parent,
            child,
            xyz: j.origin.xyz,
            rpy: j.origin.rpy,
            axis,
            friction: j.friction,
            coulomb: j.coulomb,
            armature: j.armature,
            limits,
            velocity_limit,
            file_index: i,
            mimic: None,
        });
    }
    out
}

/// The parent and child link indices of joint `i` (`usize::MAX` for a name that is no link's);
/// records the child in `child_of` unless it already has a parent joint.
fn ends(
    c: &mut Checker,
    at: &str,
    i: usize,
    joints: &[Joint],
    link_names: &BTreeMap<String, usize>,
    child_of: &mut BTreeMap<usize, usize>,
) -> (usize, usize) {
    let j = &joints[i];
    let mut find = |field: &str, role: &str, name: &str| -> usize {
        match link_names.get(name) {
            Some(&k) => k,
            None => {
                c.report(
                    format!("{at}.{field}"),
                    format!(
                        "joint `{}`: {role} link `{name}` is not defined (links are: {})",
                        j.name,
                        listing(link_names)
                    ),
                );
                usize::MAX
            }
        }
    };
    let parent = find("parent", "parent", &j.parent);
    let child = find("child", "child", &j.child);
    if parent != usize::MAX && parent == child {
        c.report(
            format!("{at}.child"),
            format!("joint `{}`: link `{}` cannot be both its parent and its child; name another child link", j.name, j.child),
        );
    } else if child != usize::MAX {
        if let Some(&other) = child_of.get(&child) {
            c.report(
                format!("{at}.child"),
                format!(
                    "link `{}` is the child of two joints, `{}` and `{}`: the joints must form a tree, so give each link at most one parent joint",
                    j.child, joints[other].name, j.name
                ),
            );
        } else {
            child_of.insert(child, i);
        }
    }
    (parent, child)
}

/// The joint's axis scaled to unit length; as written when it is not finite or zero (and
/// reported).
fn unit_axis(c: &mut Checker, item: &Item, j: &Joint) -> [f64; 3] {
    if !item.finite(c, "axis", "axis", &j.axis) {
        return j.axis;
    }
    // Scaled by the largest component first, so that (0, 0, 1e200) does not overflow its
    // norm (and 1e-200 does not underflow it).
    let largest = j.axis.iter().fold(0.0_f64, |m, a| m.max(a.abs()));
    let norm = if largest > 0.0 {
        largest
            * j.axis
                .iter()
                .map(|a| (a / largest).powi(2))
                .sum::<f64>()
                .sqrt()
    } else {
        0.0
    };
    if norm < 1e-9 {
        c.report(
            format!("{}.axis", item.at),
            format!(
                "joint `{}`: axis must not be zero, got ({:?}, {:?}, {:?}); give a direction such as (0.0, 0.0, 1.0)",
                j.name, j.axis[0], j.axis[1], j.axis[2]
            ),
        );
        return j.axis;
    }
    j.axis.map(|a| (a / largest) / (norm / largest))
}

/// (lower, upper, effort) and the velocity limit; none (infinite) without `limits`.
fn limits(c: &mut Checker, at: &str, j: &Joint) -> ((f64, f64, f64), f64) {
    let Some(l) = j.limits else {
        return (
            (f64::NEG_INFINITY, f64::INFINITY, f64::INFINITY),
            f64::INFINITY,
        );
    };
    if l.lower.is_nan() || l.upper.is_nan() || l.effort.is_nan() || l.velocity.is_nan() {
        c.report(
            format!("{at}.limits"),
            format!("joint `{}`: limits must be numbers, got NaN", j.name),
        );
    } else if l.lower >= l.upper {
        c.report(
            format!("{at}.limits"),
            format!(
                "joint `{}`: lower limit {} must be below upper limit {}",
                j.name, l.lower, l.upper
            ),
        );
    }
    for (what, v) in [
        ("lower limit", l.lower),
        ("upper limit", l.upper),
        ("effort limit", l.effort),
        ("velocity limit", l.velocity),
    ] {
        if v.is_finite() && v.abs() > MAX_MAGNITUDE {
            c.report(
                format!("{at}.limits"),
                format!("joint `{}`: {what} must be at most {:e} in magnitude (armgen's limit for model constants), got {v:?}; leave the limits out for none", j.name, MAX_MAGNITUDE),
            );
        }
    }
    if l.effort <= 0.0 {
        c.report(
            format!("{at}.limits.effort"),
            format!(
                "joint `{}`: effort limit must be positive, got {}",
                j.name, l.effort
            ),
        );
    }
    if l.velocity <= 0.0 {
        c.report(
            format!("{at}.limits.velocity"),
            format!(
                "joint `{}`: velocity limit must be positive, got {}",
                j.name, l.velocity
            ),
        );
    }
    ((l.lower, l.upper, l.effort), l.velocity)
}
