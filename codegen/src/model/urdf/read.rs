//! XML elements to raw URDF links and joints: the `<robot>` element, each `<link>` with its
//! `<inertial>` (the inertia turned into link axes), each `<joint>` with its type, ends,
//! origin, axis, limits, dynamics and mimic coupling. Xacro, floating and planar joints and unknown
//! types are refused here; names and the tree are checked afterwards ([`super::tree`]).

use std::collections::BTreeMap;

use roxmltree::{Document, Node};

use super::merge::Body;
use super::reader::{tag, Reader};
use super::xacro_message;
use crate::model::diagnostics::suggestion;
use crate::model::rotation;
use crate::model::schema::Limits;
use crate::model::validate::{self, InertiaDefect};
use crate::model::MAX_MAGNITUDE;

/// The joint types armgen imports.
const JOINT_TYPES: &[&str] = &["revolute", "continuous", "prismatic", "fixed"];

/// A `<link>` as read.
pub(super) struct UrdfLink<'a, 't> {
    pub(super) name: &'a str,
    pub(super) node: Node<'a, 't>,
    pub(super) body: Option<Body>,
    pub(super) has_geometry: bool,
}

/// The `type` of a joint armgen imports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum UrdfJointKind {
    Revolute,
    Continuous,
    Prismatic,
    Fixed,
}

/// A URDF way of writing "no such limit" in `<limit>`, read as none.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(super) enum NoLimit {
    /// `lower == upper` on a revolute joint: no position limits.
    EqualPosition,
    /// `effort="0"`: no effort limit.
    ZeroEffort,
    /// `velocity="0"`: no velocity limit.
    ZeroVelocity,
    /// A limit at or beyond [`MAX_MAGNITUDE`] (`-1e16`): that limit is none.
    Huge,
}

impl NoLimit {
    /// What the file says and how it is read, for the notes.
    pub(super) fn sentence(self) -> String {
        match self {
            NoLimit::EqualPosition => "`lower` equal to `upper` on a revolute joint read as no position limits".to_string(),
            NoLimit::ZeroEffort => "`effort=\"0\"` read as no effort limit".to_string(),
            NoLimit::ZeroVelocity => "`velocity=\"0\"` read as no velocity limit".to_string(),
            NoLimit::Huge => format!("limits of magnitude {MAX_MAGNITUDE:e} or more (armgen's bound for model constants) read as none"),
        }
    }
}

/// A `<joint>` as read; its ends are link names with the offset of their attribute.
pub(super) struct UrdfJoint<'a, 't> {
    pub(super) name: &'a str,
    pub(super) node: Node<'a, 't>,
    pub(super) kind: UrdfJointKind,
    pub(super) parent: (&'a str, usize),
    pub(super) child: (&'a str, usize),
    pub(super) xyz: [f64; 3],
    pub(super) rpy: [f64; 3],
    pub(super) axis: [f64; 3],
    pub(super) limits: Option<Limits>,
    /// The limits written as URDF's idioms for "none", read as none (noted).
    pub(super) no_limits: Vec<NoLimit>,
    pub(super) damping: f64,
    /// Coulomb friction, `<dynamics friction>`.
    pub(super) coulomb: f64,
    /// `<mimic>`: the joint it follows, q = multiplier · q_leader + offset.
    pub(super) mimic: Option<UrdfMimic<'a>>,
    /// Child elements read but not kept: `calibration`, `safety_controller`.
    pub(super) ignored: Vec<String>,
}

/// A `<mimic joint multiplier offset>` element (multiplier 1 and offset 0 by default).
pub(super) struct UrdfMimic<'a> {
    pub(super) leader: &'a str,
    pub(super) multiplier: f64,
    pub(super) offset: f64,
}

/// The `<robot>` element as read: links and joints in file order.
pub(super) struct Robot<'a, 't> {
    pub(super) node: Node<'a, 't>,
    pub(super) name: String,
    pub(super) links: Vec<UrdfLink<'a, 't>>,
    pub(super) joints: Vec<UrdfJoint<'a, 't>>,
    /// Top-level elements other than links and joints, with their counts.
    pub(super) dropped: BTreeMap<String, usize>,
}

impl Robot<'_, '_> {
    /// The links' names in file order, comma-separated, for messages that list them.
    pub(super) fn link_names(&self) -> String {
        self.links
            .iter()
            .map(|l| l.name)
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// Reads the `<robot>` element; `None` (with the problems reported) when the file is not a
/// URDF robot armgen can read.
pub(super) fn read_robot<'a, 't>(
    reader: &mut Reader<'_, 't>,
    doc: &'a Document<'t>,
) -> Option<Robot<'a, 't>> {
    let node = doc.root_element();
    if let Some((offset, what)) = xacro_at(node) {
        reader.report(offset, xacro_message(&what));
        return None;
    }
    if node.tag_name().name() != "robot" {
        reader.report(
            node.range().start,
            format!(
                "the root element is `<{}>`, a URDF file has `<robot name=\"…\">`",
                tag(node)
            ),
        );
        return None;
    }
    let name = reader
        .required(node, "name", "the robot")
        .unwrap_or_default()
        .to_string();
    let mut robot = Robot {
        node,
        name,
        links: Vec::new(),
        joints: Vec::new(),
        dropped: BTreeMap::new(),
    };
    for child in node.children().filter(Node::is_element) {
        match child.tag_name().name() {
            "link" => robot.links.push(read_link(reader, child)),
            "joint" => {
                if let Some(j) = read_joint(reader, child) {
                    robot.joints.push(j);
                }
            }
            other => *robot.dropped.entry(other.to_string()).or_default() += 1,
        }
    }
    reader.problems.is_empty().then_some(robot)
}

/// The first sign that the document is xacro: an element in the xacro namespace. Declaring
/// the namespace is not one: every file xacro writes keeps `xmlns:xacro` on its root
/// (expressions in values are refused where values are read, [`Reader`]).
fn xacro_at(root: Node<'_, '_>) -> Option<(usize, String)> {
    root.descendants()
        .find(|n| {
            n.is_element()
                && n.tag_name()
                    .namespace()
                    .is_some_and(|uri| uri.contains("xacro"))
        })
        .map(|e| (e.range().start, format!("`<{}>`", tag(e))))
}

fn read_link<'a, 't>(reader: &mut Reader<'_, 't>, node: Node<'a, 't>) -> UrdfLink<'a, 't> {
    let name = reader.required(node, "name", "a link").unwrap_or_default();
    let what = format!("link `{name}`");
    let has_geometry = node
        .children()
        .any(|c| c.is_element() && matches!(c.tag_name().name(), "visual" | "collision"));
    let body = reader
        .child(node, "inertial", &what, false)
        .and_then(|inertial| read_inertial(reader, inertial, name, &what));
    UrdfLink {
        name,
        node,
        body,
        has_geometry,
    }
}

fn read_inertial<'t>(
    reader: &mut Reader<'_, 't>,
    node: Node<'_, 't>,
    name: &str,
    what: &str,
) -> Option<Body> {
    let (com, rpy) = reader.origin(node, what);
    let mass_node = reader.child(node, "mass", what, true);
    let mass = mass_node.and_then(|m| reader.number(m, "value", what, None));
    if let (Some(m), Some(node)) = (mass, mass_node) {
        if m < 0.0 {
            let at = node
                .attribute_node("value")
                .map_or(node.range().start, |a| a.range_value().start);
            reader.report(at, format!("{what}: mass must be non-negative, got {m}"));
        }
    }
    let inertia_node = reader.child(node, "inertia", what, true)?;
    let mut entries = [0.0; 6];
    let mut complete = true;
    for (k, attribute) in ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]
        .iter()
        .enumerate()
    {
        match reader.number(inertia_node, attribute, what, None) {
            Some(v) => entries[k] = v,
            None => complete = false,
        }
    }
    let [ixx, ixy, ixz, iyy, iyz, izz] = entries;
    let tensor = [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]];
    if complete {
        match validate::inertia_defect(name, &tensor) {
            Some(InertiaDefect::Refused(problem)) => {
                reader.report(inertia_node.range().start, problem)
            }
            Some(InertiaDefect::Warning(problem)) => {
                reader.warn(inertia_node.range().start, problem)
            }
            None => {}
        }
    }
    let mass = mass?;
    complete.then(|| Body {
        mass,
        com,
        inertia: rotation::rotate_tensor(&rotation::rpy_matrix(rpy), &tensor),
    })
}

/// A `<joint>`; `None` when anything in it was reported (the problems are collected).
fn read_joint<'a, 't>(
    reader: &mut Reader<'_, 't>,
    node: Node<'a, 't>,
) -> Option<UrdfJoint<'a, 't>> {
    let name = reader.required(node, "name", "a joint").unwrap_or_default();
    let what = format!("joint `{name}`");
    let before = reader.problems.len();
    let kind = read_joint_kind(reader, node, &what);
    let mimic = read_mimic(reader, node, &what);
    let mut end = |role: &str| -> Option<(&'a str, usize)> {
        let element = reader.child(node, role, &what, true)?;
        let link = reader.required(element, "link", &what)?;
        let at = element
            .attribute_node("link")
            .map_or(element.range().start, |a| a.range_value().start);
        Some((link, at))
    };
    let parent = end("parent");
    let child = end("child");
    let (xyz, rpy) = reader.origin(node, &what);
    let kind = kind?;
    let moving = kind != UrdfJointKind::Fixed;
    let axis = match reader.child(node, "axis", &what, false) {
        Some(axis) if moving => reader
            .numbers(axis, "xyz", &what, None)
            .unwrap_or([1.0, 0.0, 0.0]),
        _ => [1.0, 0.0, 0.0],
    };
    let (limits, no_limits) = match read_limits(reader, node, kind, &what) {
        Some((limits, no_limits)) => (Some(limits), no_limits),
        None => (None, Vec::new()),
    };
    // `damping` is the viscous friction of the model, `friction` its Coulomb friction.
    let (damping, coulomb) = match reader.child(node, "dynamics", &what, false) {
        Some(d) if moving => (
            reader.number(d, "damping", &what, Some(0.0)).unwrap_or(0.0),
            reader
                .number(d, "friction", &what, Some(0.0))
                .unwrap_or(0.0),
        ),
        _ => (0.0, 0.0),
    };
    let ignored = node
        .children()
        .filter(|c| {
            c.is_element() && matches!(c.tag_name().name(), "calibration" | "safety_controller")
        })
        .map(|c| c.tag_name().name().to_string())
        .collect();
    if reader.problems.len() > before {
        return None;
    }
    Some(UrdfJoint {
        name,
        node,
        kind,
        parent: parent?,
        child: child?,
        xyz,
        rpy,
        axis,
        limits,
        no_limits,
        damping,
        coulomb,
        mimic,
        ignored,
    })
}

/// The `<mimic>` of a joint; `None` without one, or when a problem with it was reported
/// (the joint is then not read).
fn read_mimic<'a, 't>(
    reader: &mut Reader<'_, 't>,
    node: Node<'a, 't>,
    what: &str,
) -> Option<UrdfMimic<'a>> {
    let element = reader.child(node, "mimic", what, false)?;
    let leader = reader.required(element, "joint", what);
    let multiplier = reader.number(element, "multiplier", what, Some(1.0));
    let offset = reader.number(element, "offset", what, Some(0.0));
    Some(UrdfMimic {
        leader: leader?,
        multiplier: multiplier?,
        offset: offset?,
    })
}

/// The `type` of a joint, reporting a missing, unknown or unsupported one.
fn read_joint_kind<'t>(
    reader: &mut Reader<'_, 't>,
    node: Node<'_, 't>,
    what: &str,
) -> Option<UrdfJointKind> {
    let type_attr = node.attribute_node("type");
    match node.attribute("type") {
        None => {
            reader.report(
                node.range().start,
                format!(
                    "{what}: `<joint>` has no `type` attribute; add type=\"revolute\" (or {})",
                    JOINT_TYPES[1..].join(", ")
                ),
            );
            None
        }
        Some(t) => {
            let at = type_attr.map_or(node.range().start, |a| a.range_value().start);
            match t {
                "revolute" => Some(UrdfJointKind::Revolute),
                "continuous" => Some(UrdfJointKind::Continuous),
                "prismatic" => Some(UrdfJointKind::Prismatic),
                "fixed" => Some(UrdfJointKind::Fixed),
                "floating" | "planar" => {
                    reader.report(
                        at,
                        format!("{what}: `{t}` joints are not supported: armgen models arms whose joints each have one degree of freedom (revolute, continuous, prismatic) on a fixed base; replace it by such joints or make it fixed"),
                    );
                    None
                }
                other => {
                    reader.report(
                        at,
                        format!(
                            "{what}: unknown joint type `{other}`{} (types are: {}, and the unsupported floating, planar)",
                            suggestion(other, JOINT_TYPES),
                            JOINT_TYPES.join(", ")
                        ),
                    );
                    None
                }
            }
        }
    }
}

/// The `<limit>` of a joint: required for revolute and prismatic joints (lower and upper
/// default to 0, as in URDF), optional for continuous ones (position limits ignored), unread
/// for fixed ones; with the idioms for "none" it read as none.
fn read_limits<'t>(
    reader: &mut Reader<'_, 't>,
    node: Node<'_, 't>,
    kind: UrdfJointKind,
    what: &str,
) -> Option<(Limits, Vec<NoLimit>)> {
    let limit_node = reader.child(node, "limit", what, false);
    match (kind, limit_node) {
        (UrdfJointKind::Fixed, _) => None,
        (UrdfJointKind::Continuous, None) => None,
        (UrdfJointKind::Revolute | UrdfJointKind::Prismatic, None) => {
            reader.report(
                node.range().start,
                format!(
                    "{what}: a {} joint needs `<limit lower=\"…\" upper=\"…\" effort=\"…\" velocity=\"…\"/>`; add it{}",
                    node.attribute("type").unwrap_or(""),
                    if kind == UrdfJointKind::Revolute { " (or make the joint continuous)" } else { "" }
                ),
            );
            None
        }
        (kind, Some(limit)) => {
            let effort = reader.number(limit, "effort", what, None);
            let velocity = reader.number(limit, "velocity", what, None);
            let (lower, upper) = if kind == UrdfJointKind::Continuous {
                (Some(f64::NEG_INFINITY), Some(f64::INFINITY))
            } else {
                // URDF: lower and upper default to 0.
                (
                    reader.number(limit, "lower", what, Some(0.0)),
                    reader.number(limit, "upper", what, Some(0.0)),
                )
            };
            match (lower, upper, effort, velocity) {
                (Some(lower), Some(upper), Some(effort), Some(velocity)) => Some(no_limit_idioms(
                    kind,
                    Limits {
                        lower,
                        upper,
                        effort,
                        velocity,
                    },
                )),
                _ => None,
            }
        }
    }
}

/// The limits with URDF's idioms for "none" read as none (±∞), and which idioms were found:
/// a limit at or beyond [`MAX_MAGNITUDE`] in its direction (`lower="-1e16"`), `lower ==
/// upper` on a revolute joint, `effort="0"`, `velocity="0"` (a continuous joint's ±∞ position
/// limits are its own, not an idiom).
fn no_limit_idioms(kind: UrdfJointKind, mut l: Limits) -> (Limits, Vec<NoLimit>) {
    let mut found = Vec::new();
    let mut none = |found_it: bool, idiom: NoLimit| {
        if found_it && !found.contains(&idiom) {
            found.push(idiom);
        }
        found_it
    };
    if none(
        l.lower.is_finite() && l.lower <= -MAX_MAGNITUDE,
        NoLimit::Huge,
    ) {
        l.lower = f64::NEG_INFINITY;
    }
    if none(
        l.upper.is_finite() && l.upper >= MAX_MAGNITUDE,
        NoLimit::Huge,
    ) {
        l.upper = f64::INFINITY;
    }
    if none(l.effort >= MAX_MAGNITUDE, NoLimit::Huge) {
        l.effort = f64::INFINITY;
    }
    if none(l.velocity >= MAX_MAGNITUDE, NoLimit::Huge) {
        l.velocity = f64::INFINITY;
    }
    if none(
        kind == UrdfJointKind::Revolute && l.lower == l.upper,
        NoLimit::EqualPosition,
    ) {
        (l.lower, l.upper) = (f64::NEG_INFINITY, f64::INFINITY);
    }
    if none(l.effort == 0.0, NoLimit::ZeroEffort) {
        l.effort = f64::INFINITY;
    }
    if none(l.velocity == 0.0, NoLimit::ZeroVelocity) {
        l.velocity = f64::INFINITY;
    }
    found.sort();
    (l, found)
}
