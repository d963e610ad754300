//! The selection of an import: the root and tip links that bound the kept chain and the
//! joints locked at a value ([`ImportOptions`]), resolved against the tree with every problem
//! reported at once, under the option's name (`root`, `tip`, `lock`).
//!
//! What a selection keeps: the links below the root (the links above it and their other
//! branches are dropped: the root is the fixed base). With a tip, the moving joints on the
//! path from the root to the tip are the degrees of freedom, and every other joint below the
//! root is held at 0 (or its locked value) and its child merged, as by a fixed joint, into
//! the link it hangs on. Without a tip every moving joint below the root is kept. A locked
//! joint is a fixed joint whose origin is composed with its motion at the value. The joints
//! between the tree's root and the selected root are held too (at 0 or their locked value):
//! they turn gravity, which is given in the tree root's frame, into the new base's frame.

use super::read::{Robot, UrdfJointKind};
use super::ImportOptions;
use crate::model::diagnostics::suggestion;
use crate::model::Problem;

/// A resolved selection.
pub(super) struct Selection {
    /// The link that becomes the base.
    pub(super) root: usize,
    /// Per joint: a degree of freedom of the model (moving, below the root, on the chain to
    /// the tip when there is one, and not locked).
    pub(super) moving: Vec<bool>,
    /// Per joint: the value it is held at, when it is locked.
    pub(super) locked: Vec<Option<f64>>,
    /// The tip link, when one was named.
    pub(super) tip: Option<usize>,
}

/// Resolves the options against the tree (`ends` per joint, `root` the tree's root); every
/// problem is reported, under the option it concerns.
pub(super) fn resolve(
    robot: &Robot<'_, '_>,
    ends: &[(usize, usize)],
    tree_root: usize,
    options: &ImportOptions,
) -> Result<Selection, Vec<Problem>> {
    let mut problems = Vec::new();
    let link_names: Vec<&str> = robot.links.iter().map(|l| l.name).collect();
    let mut find_link = |field: &str, name: &str| {
        let found = link_names.iter().position(|&l| l == name);
        if found.is_none() {
            problems.push(unknown(field, "link", name, &link_names));
        }
        found
    };
    let root = options.root.as_deref().map(|n| find_link("root", n));
    let tip = options.tip.as_deref().map(|n| find_link("tip", n));
    let root = root.unwrap_or(Some(tree_root));
    let tree = Ancestry::new(ends, robot.links.len());
    let chain = match (root, tip) {
        (Some(root), Some(Some(tip))) => tree
            .chain(root, tip, &link_names)
            .map_err(|message| problems.push(problem("tip", message)))
            .ok(),
        _ => None,
    };
    let below = |root: usize, l: usize| tree.below(root, l);
    let locked = resolve_locks(robot, ends, root, &below, options, &mut problems);
    let (Some(root), true) = (root, problems.is_empty()) else {
        return Err(problems);
    };
    let free = |j: usize| {
        robot.joints[j].kind != UrdfJointKind::Fixed
            && below(root, ends[j].1)
            && ends[j].1 != root
            && locked[j].is_none()
    };
    let mut moving: Vec<bool> = (0..robot.joints.len())
        .map(|j| free(j) && chain.as_ref().is_none_or(|c| c.contains(&j)))
        .collect();
    // A mimic joint off the chain moves with its leader on it (the other finger of a gripper
    // whose tip is one finger): it stays, as the coupled coordinate it is.
    for j in 0..robot.joints.len() {
        let leader = robot.joints[j]
            .mimic
            .as_ref()
            .and_then(|m| robot.joints.iter().position(|l| l.name == m.leader));
        if !moving[j] && free(j) && leader.is_some_and(|l| moving[l]) {
            moving[j] = true;
        }
    }
    Ok(Selection {
        root,
        moving,
        locked,
        tip: tip.flatten(),
    })
}

/// The parent joint of every link, to walk up the tree.
struct Ancestry<'e> {
    ends: &'e [(usize, usize)],
    parent_joint: Vec<Option<usize>>,
}

impl<'e> Ancestry<'e> {
    fn new(ends: &'e [(usize, usize)], links: usize) -> Self {
        let mut parent_joint = vec![None; links];
        for (j, &(_, child)) in ends.iter().enumerate() {
            parent_joint[child] = Some(j);
        }
        Ancestry { ends, parent_joint }
    }

    /// The joints from `link` up to the tree's root, nearest first.
    fn joints_above(&self, mut link: usize) -> Vec<usize> {
        let mut path = Vec::new();
        while let Some(j) = self.parent_joint[link] {
            path.push(j);
            link = self.ends[j].0;
        }
        path
    }

    /// Whether `link` is `root` or below it.
    fn below(&self, root: usize, link: usize) -> bool {
        link == root
            || self
                .joints_above(link)
                .iter()
                .any(|&j| self.ends[j].0 == root)
    }

    /// The joints from the tip up to the root, or why there is no such chain.
    fn chain(&self, root: usize, tip: usize, names: &[&str]) -> Result<Vec<usize>, String> {
        if tip == root {
            return Err(format!("the tip link `{}` is the root link: the chain between them has no joint; name a link below the root", names[tip]));
        }
        let path = self.joints_above(tip);
        match path.iter().position(|&j| self.ends[j].0 == root) {
            Some(end) => Ok(path[..=end].to_vec()),
            None => {
                let links: Vec<&str> = path
                    .iter()
                    .rev()
                    .map(|&j| names[self.ends[j].0])
                    .chain(std::iter::once(names[tip]))
                    .collect();
                Err(format!(
                    "the tip link `{}` is not below the root link `{}` (its chain from the tree's root is {}); name a tip below the root, or a root above the tip",
                    names[tip], names[root], links.join(" → ")
                ))
            }
        }
    }
}

/// Per joint its locked value; reports unknown, repeated, fixed and dropped joints and
/// values outside the joint's limits.
fn resolve_locks(
    robot: &Robot<'_, '_>,
    ends: &[(usize, usize)],
    root: Option<usize>,
    below: &dyn Fn(usize, usize) -> bool,
    options: &ImportOptions,
    problems: &mut Vec<Problem>,
) -> Vec<Option<f64>> {
    let joint_names: Vec<&str> = robot.joints.iter().map(|j| j.name).collect();
    let mut locked = vec![None; robot.joints.len()];
    for (name, value) in &options.lock {
        let Some(j) = joint_names.iter().position(|n| n == name) else {
            problems.push(unknown("lock", "joint", name, &joint_names));
            continue;
        };
        let joint = &robot.joints[j];
        let unit = if joint.kind == UrdfJointKind::Prismatic {
            "m"
        } else {
            "rad"
        };
        let mut refuse =
            |why: String| problems.push(problem("lock", format!("joint `{name}` {why}")));
        if locked[j].is_some() {
            refuse("is locked twice; give one value".to_string());
        } else if joint.kind == UrdfJointKind::Fixed {
            refuse("is a fixed joint already; remove it from the locked joints".to_string());
        } else if !value.is_finite() {
            refuse(format!("cannot be locked at {value}: give a finite number"));
        } else if root.is_some_and(|r| !below(r, ends[j].1) && !below(ends[j].1, r)) {
            let root = root.map_or("", |r| robot.links[r].name);
            refuse(format!("is neither above nor below the root link `{root}`: it is dropped with its branch, so locking it changes nothing; remove it from the locked joints"));
        } else if let Some(l) = joint
            .limits
            .filter(|l| *value < l.lower || *value > l.upper)
        {
            refuse(format!(
                "cannot be locked at {value} {unit}: that is outside its limits [{}, {}] {unit}; lock it within them",
                l.lower, l.upper
            ));
        }
        locked[j] = Some(*value);
    }
    locked
}

/// The message for a name that is not a link (joint) of the robot: the nearest name, else
/// the list.
fn unknown(field: &str, what: &str, name: &str, names: &[&str]) -> Problem {
    let near = suggestion(name, names);
    let hint = if near.is_empty() {
        format!(" ({what}s are: {})", names.join(", "))
    } else {
        near
    };
    problem(
        field,
        format!("`{name}` is not a {what} of the robot{hint}"),
    )
}

fn problem(field: &str, message: String) -> Problem {
    Problem {
        field: field.to_string(),
        message,
    }
}
