//! The kinematic tree over the URDF links: unique names, resolved joint ends, one root and no
//! cycle (every problem of a kind at once), and the placement of every link in the frame of
//! the link a chain of fixed joints merges it into.

use std::collections::BTreeMap;

use super::read::{Robot, UrdfJoint, UrdfJointKind};
use super::reader::Reader;
use super::select::Selection;
use crate::model::rotation::{self, Matrix, IDENTITY};

/// The joint tree over the URDF links, with every link placed in the frame of the link it
/// merges into.
pub(super) struct Tree {
    /// The base of the model: the one link that is no joint's child, or the selected root.
    pub(super) root: usize,
    /// The one link that is no joint's child.
    pub(super) tree_root: usize,
    /// Per joint: parent and child link indices.
    pub(super) ends: Vec<(usize, usize)>,
    /// Per link: where it ends up; `None` for a link above the root (dropped).
    pub(super) placement: Vec<Option<Placement>>,
    /// The links below the root in depth-first order (children in joint order).
    pub(super) order: Vec<usize>,
    /// Per joint: a degree of freedom of the model (the others below the root are merged).
    pub(super) moving: Vec<bool>,
    /// Per joint: the value a locked joint is held at.
    pub(super) locked: Vec<Option<f64>>,
    /// The tip of the kept chain, when one was selected.
    pub(super) tip: Option<usize>,
    children: Vec<Vec<usize>>,
}

/// Where a URDF link ends up: in the frame of `host` (itself, unless a fixed joint merged it),
/// `p_host = rotation · p_link + offset`.
#[derive(Clone, Copy, Debug)]
pub(super) struct Placement {
    /// The link it merges into (itself for the root and the child of a moving joint).
    pub(super) host: usize,
    pub(super) rotation: Matrix,
    pub(super) offset: [f64; 3],
    /// Moving joints between the root and the link.
    pub(super) moving_depth: usize,
    /// Joints of any kind between the root and the link.
    pub(super) depth: usize,
}

impl Tree {
    /// Checks names, links and the tree shape (all problems of a kind at once); places every
    /// link.
    pub(super) fn build(reader: &mut Reader<'_, '_>, robot: &Robot<'_, '_>) -> Option<Tree> {
        let link_index = unique_names(reader, robot);
        if robot.links.is_empty() {
            reader.report(
                robot.node.range().start,
                "the robot has no `<link>`; a model needs at least a base link",
            );
        }
        let ends = resolve_ends(reader, robot, &link_index);
        if !reader.problems.is_empty() {
            return None;
        }
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
        for (j, &(parent, _)) in ends.iter().enumerate() {
            children[parent].push(j);
        }
        let root = choose_root(reader, robot, &ends, &children)?;
        if !reader.problems.is_empty() {
            return None;
        }
        let moving: Vec<bool> = robot
            .joints
            .iter()
            .map(|j| j.kind != UrdfJointKind::Fixed)
            .collect();
        let locked = vec![None; robot.joints.len()];
        let (placement, order) = place(robot, &ends, &children, root, &moving, &locked);
        Some(Tree {
            root,
            tree_root: root,
            ends,
            placement,
            order,
            moving,
            locked,
            tip: None,
            children,
        })
    }

    /// The tree re-placed for a selection: its root the base, its moving joints the degrees
    /// of freedom, the links above the root dropped.
    pub(super) fn select(self, robot: &Robot<'_, '_>, selection: Selection) -> Tree {
        let Selection {
            root,
            moving,
            locked,
            tip,
        } = selection;
        let (placement, order) = place(robot, &self.ends, &self.children, root, &moving, &locked);
        Tree {
            root,
            placement,
            order,
            moving,
            locked,
            tip,
            ..self
        }
    }

    /// The rotation of the root's frame in the tree root's, `p_tree_root = R · p_root`, with
    /// the joints between them held at their locked value or 0.
    pub(super) fn root_rotation(&self, robot: &Robot<'_, '_>) -> Matrix {
        let mut turn = IDENTITY;
        let mut link = self.root;
        while let Some(j) = self.ends.iter().position(|&(_, child)| child == link) {
            let (above, _) = held(&robot.joints[j], self.locked[j]);
            turn = rotation::snapped(rotation::mul(&above, &turn));
            link = self.ends[j].0;
        }
        turn
    }

    /// The placement of a link below the root.
    pub(super) fn place_of(&self, link: usize) -> &Placement {
        self.placement[link]
            .as_ref()
            .expect("the link is below the root")
    }
}

/// Reports links and joints defined twice; link name → first index.
fn unique_names<'a>(
    reader: &mut Reader<'_, '_>,
    robot: &Robot<'a, '_>,
) -> BTreeMap<&'a str, usize> {
    let mut check = |what: &str, items: Vec<(&'a str, usize)>| {
        let mut first: BTreeMap<&'a str, usize> = BTreeMap::new();
        for (name, at) in items {
            if let Some(&earlier) = first.get(name) {
                let line = reader.at(earlier).line;
                reader.report(
                    at,
                    format!("{what} `{name}` is defined twice (first on line {line}); rename one"),
                );
            } else {
                first.insert(name, at);
            }
        }
    };
    check(
        "link",
        robot
            .links
            .iter()
            .map(|l| (l.name, l.node.range().start))
            .collect(),
    );
    check(
        "joint",
        robot
            .joints
            .iter()
            .map(|j| (j.name, j.node.range().start))
            .collect(),
    );
    let mut index = BTreeMap::new();
    for (i, l) in robot.links.iter().enumerate() {
        index.entry(l.name).or_insert(i);
    }
    index
}

/// Per joint, its parent and child link indices; reports undefined links, a joint that is its
/// own parent, and links with two parent joints.
fn resolve_ends(
    reader: &mut Reader<'_, '_>,
    robot: &Robot<'_, '_>,
    link_index: &BTreeMap<&str, usize>,
) -> Vec<(usize, usize)> {
    let names = robot.link_names();
    let mut ends = Vec::new();
    let mut child_of: BTreeMap<usize, usize> = BTreeMap::new();
    for (i, j) in robot.joints.iter().enumerate() {
        let mut find = |(name, at): (&str, usize), role: &str| -> Option<usize> {
            let found = link_index.get(name).copied();
            if found.is_none() {
                reader.report(
                    at,
                    format!(
                        "joint `{}`: {role} link `{name}` is not defined (links are: {names})",
                        j.name
                    ),
                );
            }
            found
        };
        let (parent, child) = (find(j.parent, "parent"), find(j.child, "child"));
        let (Some(parent), Some(child)) = (parent, child) else {
            continue;
        };
        if parent == child {
            reader.report(j.child.1, format!("joint `{}`: link `{}` cannot be both its parent and its child; name another child link", j.name, j.child.0));
        } else if let Some(&other) = child_of.get(&child) {
            reader.report(
                j.child.1,
                format!(
                    "link `{}` is the child of two joints, `{}` and `{}`: the joints of a URDF form a tree, so give each link one parent joint",
                    j.child.0, robot.joints[other].name, j.name
                ),
            );
        } else {
            child_of.insert(child, i);
        }
        ends.push((parent, child));
    }
    ends
}

/// The links in the subtree of `root`, depth-first, children in joint order.
fn subtree(root: usize, ends: &[(usize, usize)], children: &[Vec<usize>]) -> Vec<usize> {
    let mut order = Vec::new();
    let mut stack = vec![root];
    while let Some(l) = stack.pop() {
        order.push(l);
        stack.extend(children[l].iter().rev().map(|&j| ends[j].1));
    }
    order
}

/// The one link that is no joint's child. With several, the one with the most links below it
/// (the first in the file on a tie) is the root and each other is reported; links below no
/// root at all are on a cycle.
fn choose_root(
    reader: &mut Reader<'_, '_>,
    robot: &Robot<'_, '_>,
    ends: &[(usize, usize)],
    children: &[Vec<usize>],
) -> Option<usize> {
    let is_child: Vec<bool> = (0..robot.links.len())
        .map(|l| ends.iter().any(|&(_, c)| c == l))
        .collect();
    let roots: Vec<usize> = (0..robot.links.len()).filter(|&l| !is_child[l]).collect();
    let Some(root) = roots
        .iter()
        .copied()
        .rev()
        .max_by_key(|&r| subtree(r, ends, children).len())
    else {
        reader.report(
            robot.joints.first().map_or(robot.node.range().start, |j| j.node.range().start),
            "every link is the child of a joint, so the joints form a cycle; one link must be the root",
        );
        return None;
    };
    let name = |l: usize| robot.links[l].name;
    for &r in roots.iter().filter(|&&r| r != root) {
        reader.report(
            robot.links[r].node.range().start,
            format!(
                "link `{}` is not the child of any joint, so it is not connected to the root link `{}`; add a joint with `<child link=\"{}\"/>` or remove the link",
                name(r), name(root), name(r)
            ),
        );
    }
    let mut reached = vec![false; robot.links.len()];
    for &r in &roots {
        for l in subtree(r, ends, children) {
            reached[l] = true;
        }
    }
    let cycle: Vec<usize> = (0..robot.links.len()).filter(|&l| !reached[l]).collect();
    if let Some(&first) = cycle.first() {
        reader.report(
            robot.links[first].node.range().start,
            format!(
                "links {} are not below the root link `{}`: their joints form a cycle; a URDF is a tree",
                cycle.iter().map(|&l| format!("`{}`", name(l))).collect::<Vec<_>>().join(", "),
                name(root)
            ),
        );
    }
    Some(root)
}

/// Every link below `root` in the frame of the link it merges into (through the joints that
/// are not `moving`, a locked one at its value), and those links in depth-first order.
fn place(
    robot: &Robot<'_, '_>,
    ends: &[(usize, usize)],
    children: &[Vec<usize>],
    root: usize,
    moving: &[bool],
    locked: &[Option<f64>],
) -> (Vec<Option<Placement>>, Vec<usize>) {
    let mut placement: Vec<Option<Placement>> = vec![None; robot.links.len()];
    placement[root] = Some(Placement {
        host: root,
        rotation: IDENTITY,
        offset: [0.0; 3],
        moving_depth: 0,
        depth: 0,
    });
    let order = subtree(root, ends, children);
    for &l in &order {
        let here = placement[l].expect("a parent is placed before its children");
        for &j in &children[l] {
            let joint = &robot.joints[j];
            let child = ends[j].1;
            placement[child] = Some(if !moving[j] {
                let (turn, xyz) = held(joint, locked[j]);
                let shift = rotation::mul_vec(&here.rotation, xyz);
                Placement {
                    host: here.host,
                    rotation: rotation::snapped(rotation::mul(&here.rotation, &turn)),
                    offset: [0, 1, 2].map(|i| here.offset[i] + shift[i]),
                    moving_depth: here.moving_depth,
                    depth: here.depth + 1,
                }
            } else {
                Placement {
                    host: child,
                    rotation: IDENTITY,
                    offset: [0.0; 3],
                    moving_depth: here.moving_depth + 1,
                    depth: here.depth + 1,
                }
            });
        }
    }
    (placement, order)
}

/// The transform of a joint held still, child to parent: its origin, composed with its
/// motion at `value` when it is locked (a rotation about the unit axis, or a translation
/// along it).
pub(super) fn held(joint: &UrdfJoint<'_, '_>, value: Option<f64>) -> (Matrix, [f64; 3]) {
    let origin = rotation::rpy_matrix(joint.rpy);
    let Some(value) = value.filter(|&v| v != 0.0) else {
        return (origin, joint.xyz);
    };
    let axis = unit(joint.axis);
    if joint.kind == UrdfJointKind::Prismatic {
        let along = rotation::mul_vec(&origin, axis.map(|a| a * value));
        (origin, [0, 1, 2].map(|i| joint.xyz[i] + along[i]))
    } else {
        let turn = rotation::snapped(rotation::mul(&origin, &rotation::about_axis(axis, value)));
        (turn, joint.xyz)
    }
}

/// `v` scaled to unit length (the validated model normalises joint axes the same way);
/// as written when it is zero.
fn unit(v: [f64; 3]) -> [f64; 3] {
    let norm = v.iter().map(|a| a * a).sum::<f64>().sqrt();
    if norm > 0.0 {
        v.map(|a| a / norm)
    } else {
        v
    }
}

/// Warns about links that move and show geometry but have no `<inertial>` (massless: if the
/// joint moves nothing else, the mass check of every model refuses it).
pub(super) fn warn_geometry_without_inertial(
    reader: &mut Reader<'_, '_>,
    robot: &Robot<'_, '_>,
    tree: &Tree,
) {
    for (l, link) in robot.links.iter().enumerate() {
        let moves = tree.placement[l].is_some_and(|p| p.host != tree.root);
        if link.has_geometry && link.body.is_none() && moves {
            reader.warn(
                link.node.range().start,
                format!("link `{}` moves and has geometry but no `<inertial>`: imported as massless (as Pinocchio does; armgen does not compute inertia from meshes); add its `<inertial>` if the body has mass", link.name),
            );
        }
    }
}
