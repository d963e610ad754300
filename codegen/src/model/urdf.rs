//! URDF import: the links and joints of a `<robot>` become a [`ModelFile`], which the same
//! semantic rules (`validate`) as a RON file then check.
//!
//! What is read:
//!
//! - `<link>`: its `<inertial>`. The mass; the origin's `xyz` is the centre of mass; the
//!   origin's `rpy` turns the `<inertia>` tensor into link axes, `I_link = R·I·Rᵀ` with
//!   `R = Rz(yaw)·Ry(pitch)·Rx(roll)`. A link without `<inertial>` is a massless frame.
//!   `<visual>` and `<collision>` geometry is dropped.
//! - `<joint>`: `revolute` (position limits `lower`, `upper`, `effort` and `velocity`),
//!   `continuous` (a revolute joint without position limits; `effort` and `velocity` are kept
//!   when a `<limit>` gives them), `prismatic`, and `fixed`. `<dynamics damping>` becomes the
//!   viscous `friction`; `<dynamics friction>` (Coulomb friction) has no counterpart in the
//!   model and is dropped, as are `<calibration>` and `<safety_controller>`. `<axis>` defaults
//!   to (1, 0, 0) as in URDF. Joints keep their file order, which is the order of q.
//! - Fixed joints are merged into their parent link: the child's mass adds, the centre of mass
//!   is the mass-weighted mean, the inertia tensors (the child's turned by the fixed joint's
//!   rotation) are combined about the new centre of mass by the parallel-axis theorem, and the
//!   joints below the merged child are re-expressed in the parent frame (`xyz' = xyz_f +
//!   R_f·xyz`, `R' = R_f·R`, roll-pitch-yaw read back from `R'`). Chains of fixed joints merge
//!   into the nearest link that is the child of a moving joint, or into the root.
//! - The root is the one link that is no joint's child (a `world` link fixed to the base is
//!   simply the root with the base merged into it). Links are written root first, then the
//!   child of every moving joint in joint order.
//! - Branches (a link carrying two moving joints) are imported as they are: a model's joints
//!   form a tree, and the mechanics derives trees.
//! - The end effector: the link a caller names (`tool`; a merged link gives its surviving
//!   link and the fixed offset), else the default rule: the link with the most moving joints
//!   between it and the root, then the most joints of any kind (the tip of a chain of fixed
//!   tool frames), then a massless link before a massive one (a tool frame such as
//!   `panda_hand_tcp` before the fingers beside it), then the first in the file; the point is
//!   that link's origin.
//! - Rotation-matrix entries within [`ROTATION_SNAP`](super::ROTATION_SNAP) of 0 or ±1 are
//!   snapped (inertial and fixed-joint origins here, joint origins in the kinematics).
//!
//! Refused, each with a located error: files that are not XML or whose root is not
//! `<robot>`, xacro files (`xmlns:xacro`, `<xacro:…>` elements, `${…}` expressions), `mimic`,
//! `floating` and `planar` joints, unknown joint types, missing attributes and elements that
//! URDF requires, values that are not finite numbers, duplicate names, joints naming
//! undefined links, links with two parent joints, more than one root or a cycle, and a link
//! that moves and has `<visual>` or `<collision>` geometry but no `<inertial>` (armgen does
//! not compute inertia from meshes, and treating a visible body as massless would give wrong
//! dynamics; links with neither are frames and fine). Problems found after the import (by
//! the semantic rules of every model, e.g. a lower limit above the upper one) are reported at
//! the URDF element they come from.

use std::collections::BTreeMap;

use roxmltree::{Document, Node};

use super::diagnostics::{lowercase_first, suggestion};
use super::rotation::{self, Matrix, IDENTITY};
use super::schema::{self, EndEffector, JointKind, Limits, ModelFile, Origin};
use super::{validate, Model, ModelError, Problem, UrdfProblem};

/// Gravity of an imported model: URDF has none; ROS and URDF put z up.
pub const GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// The joint types armgen imports.
const JOINT_TYPES: &[&str] = &["revolute", "continuous", "prismatic", "fixed"];

/// Reads URDF text as a [`ModelFile`]; `source` names the file in messages, `tool` the link
/// of the end effector (default: see the module documentation). The file is not validated
/// yet: [`Model::parse`] of a `.urdf` path does both.
pub fn to_model_file(
    text: &str,
    source: &str,
    tool: Option<&str>,
) -> Result<ModelFile, ModelError> {
    import(text, source, tool).map(|i| i.file)
}

/// Reads URDF text: the model file, what the import changed, and where each link and joint
/// came from (so that [`UrdfImport::into_model`] reports problems at their elements).
pub fn import(text: &str, source: &str, tool: Option<&str>) -> Result<UrdfImport, ModelError> {
    let doc = Document::parse(text).map_err(|e| xml_error(text, source, &e))?;
    let mut reader = Reader {
        text,
        problems: Vec::new(),
    };
    let robot = read_robot(&mut reader, &doc);
    let fail = |reader: Reader<'_>| ModelError::Urdf {
        path: source.to_string(),
        problems: reader.problems,
    };
    let Some(robot) = robot else {
        return Err(fail(reader));
    };
    let Some(tree) = Tree::build(&mut reader, &robot) else {
        return Err(fail(reader));
    };
    refuse_geometry_without_inertial(&mut reader, &robot, &tree);
    if !reader.problems.is_empty() {
        return Err(fail(reader));
    }
    Assembly {
        reader: &reader,
        robot: &robot,
        tree: &tree,
        source,
    }
    .run(tool)
}

/// An imported URDF file.
#[derive(Clone, Debug)]
pub struct UrdfImport {
    /// The model, not validated yet.
    pub file: ModelFile,
    /// What the import merged, dropped and assumed, one sentence each: the header of the RON
    /// file `armgen import` writes.
    pub notes: Vec<String>,
    source: String,
    /// Field paths of `file` (`links[2]`, `joints[0].limits`, …) with the position of the URDF
    /// element each comes from; the first entry, with an empty path, is the `<robot>` element
    /// (the fallback).
    locations: Vec<(String, Position)>,
}

impl UrdfImport {
    /// Validates the model; problems are located at the URDF elements they come from.
    pub fn into_model(self) -> Result<Model, ModelError> {
        let UrdfImport {
            file,
            source,
            locations,
            ..
        } = self;
        match validate::validate(file, &source) {
            Err(ModelError::Invalid { path, problems }) => Err(ModelError::Urdf {
                path,
                problems: problems
                    .into_iter()
                    .map(|p| locate(&locations, p))
                    .collect(),
            }),
            other => other,
        }
    }

    /// The model as RON, with the notes as its header comment.
    pub fn to_ron(&self) -> String {
        super::ron_writer::to_ron_with_comment(&self.file, &self.notes)
    }
}

/// `p` at the element of the longest field path that contains its field.
fn locate(locations: &[(String, Position)], p: Problem) -> UrdfProblem {
    let contains = |key: &str| {
        p.field == key
            || p.field
                .strip_prefix(key)
                .is_some_and(|rest| rest.starts_with('.') || rest.starts_with('['))
    };
    let at = locations
        .iter()
        .filter(|(key, _)| contains(key))
        .max_by_key(|(key, _)| key.len())
        .or(locations.first())
        .map(|(_, at)| at.clone())
        .unwrap_or_default();
    UrdfProblem {
        line: at.line,
        column: at.column,
        message: p.message,
        source_line: at.source_line,
    }
}

/// A place in the text, ready for a message.
#[derive(Clone, Debug, Default)]
struct Position {
    line: usize,
    column: usize,
    source_line: String,
}

fn position(text: &str, offset: usize) -> Position {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let end = text[offset..].find('\n').map_or(text.len(), |i| offset + i);
    Position {
        line: text[..offset].matches('\n').count() + 1,
        column: text[start..offset].chars().count() + 1,
        source_line: text[start..end].trim_end_matches('\r').to_string(),
    }
}

fn line_and_column(text: &str, line: usize, column: usize) -> Position {
    Position {
        line,
        column,
        source_line: text
            .lines()
            .nth(line.saturating_sub(1))
            .unwrap_or("")
            .to_string(),
    }
}

/// roxmltree's error at its position; an unknown `xacro:` prefix is a xacro file.
fn xml_error(text: &str, source: &str, e: &roxmltree::Error) -> ModelError {
    let pos = e.pos();
    let mut at = line_and_column(text, pos.row as usize, pos.col as usize);
    let message = match e {
        roxmltree::Error::UnknownNamespace(prefix, _) if prefix == "xacro" => {
            // roxmltree points at the prefix; the caret goes on the `<` of the element.
            let rest: String = at.source_line.chars().skip(at.column - 1).collect();
            let name: String = rest
                .chars()
                .take_while(|c| !c.is_whitespace() && *c != '>' && *c != '/')
                .collect();
            if at.column > 1 && at.source_line.chars().nth(at.column - 2) == Some('<') {
                at.column -= 1;
            }
            xacro_message(&format!("`<{name}>`"))
        }
        roxmltree::Error::UnexpectedCloseTag(open, close, _) => format!(
            "not well-formed XML: `</{close}>` while `<{open}>` is still open; close it first (`</{open}>`, or write `<{open} …/>`)"
        ),
        _ => format!(
            "not well-formed XML: {}",
            lowercase_first(&e.to_string().replace(&format!(" at {pos}"), ""))
        ),
    };
    ModelError::Urdf {
        path: source.to_string(),
        problems: vec![UrdfProblem {
            line: at.line,
            column: at.column,
            message,
            source_line: at.source_line,
        }],
    }
}

fn xacro_message(what: &str) -> String {
    format!("this is a xacro file ({what}), not URDF: expand it first, e.g. `xacro robot.urdf.xacro > robot.urdf`, and import the result")
}

/// Collects located problems while reading elements.
struct Reader<'t> {
    text: &'t str,
    problems: Vec<UrdfProblem>,
}

impl<'t> Reader<'t> {
    fn report(&mut self, offset: usize, message: impl Into<String>) {
        let at = position(self.text, offset);
        self.problems.push(UrdfProblem {
            line: at.line,
            column: at.column,
            message: message.into(),
            source_line: at.source_line,
        });
    }

    fn at(&self, offset: usize) -> Position {
        position(self.text, offset)
    }

    /// A required attribute; reports its absence at the element.
    fn required<'a>(&mut self, node: Node<'a, 't>, attribute: &str, what: &str) -> Option<&'a str> {
        let value = node.attribute(attribute);
        if value.is_none() {
            self.report(
                node.range().start,
                format!(
                    "{what}: `<{}>` has no `{attribute}` attribute; add it",
                    tag(node)
                ),
            );
        }
        value
    }

    /// The child element `name`, reporting its absence at `node` when `required`.
    fn child<'a>(
        &mut self,
        node: Node<'a, 't>,
        name: &str,
        what: &str,
        required: bool,
    ) -> Option<Node<'a, 't>> {
        let mut found = node
            .children()
            .filter(|c| c.is_element() && c.tag_name().name() == name);
        let first = found.next();
        if let Some(second) = found.next() {
            self.report(
                second.range().start,
                format!(
                    "{what}: `<{}>` has a second `<{name}>`; keep one",
                    tag(node)
                ),
            );
        }
        if first.is_none() && required {
            self.report(
                node.range().start,
                format!(
                    "{what}: `<{}>` has no `<{name}>` element; add it",
                    tag(node)
                ),
            );
        }
        first
    }

    /// A whitespace-separated list of `n` finite numbers in `attribute`, or `default` when the
    /// attribute is absent; problems are reported at the offending number.
    fn numbers<const N: usize>(
        &mut self,
        node: Node<'_, 't>,
        attribute: &str,
        what: &str,
        default: Option<[f64; N]>,
    ) -> Option<[f64; N]> {
        let Some(attr) = node.attribute_node(attribute) else {
            if default.is_none() {
                self.required(node, attribute, what);
            }
            return default;
        };
        let range = attr.range_value();
        let raw = &self.text[range.clone()];
        let value = attr.value();
        let described = format!("{what}: `{attribute}` of `<{}>`", tag(node));
        if value.contains("${") || value.contains("$(") {
            self.report(
                range.start,
                xacro_message(&format!("`{value}` is a xacro expression")),
            );
            return None;
        }
        // Offsets of the tokens in the raw text, for the caret; an entity reference in the
        // value moves them, so then every problem points at the start of the value.
        let offsets: Vec<usize> = if raw == value {
            token_offsets(raw)
                .into_iter()
                .map(|o| range.start + o)
                .collect()
        } else {
            vec![range.start; value.split_whitespace().count()]
        };
        let tokens: Vec<&str> = value.split_whitespace().collect();
        if tokens.len() != N {
            let expected = if N == 1 {
                "a number".to_string()
            } else {
                format!("{N} numbers separated by spaces")
            };
            self.report(
                range.start,
                format!("{described} must be {expected}, got `{value}`"),
            );
            return None;
        }
        let mut out = [0.0; N];
        let mut ok = true;
        for (k, token) in tokens.iter().enumerate() {
            match token.parse::<f64>() {
                Ok(v) if v.is_finite() => out[k] = v,
                Ok(_) => {
                    self.report(
                        offsets[k],
                        format!("{described} must be finite, got `{token}`"),
                    );
                    ok = false;
                }
                Err(_) => {
                    self.report(
                        offsets[k],
                        format!("{described} must be a number, got `{token}`"),
                    );
                    ok = false;
                }
            }
        }
        ok.then_some(out)
    }

    fn number(
        &mut self,
        node: Node<'_, 't>,
        attribute: &str,
        what: &str,
        default: Option<f64>,
    ) -> Option<f64> {
        self.numbers::<1>(node, attribute, what, default.map(|d| [d]))
            .map(|[v]| v)
    }

    /// `xyz` and `rpy` of an optional `<origin>` child (zero when absent).
    fn origin(&mut self, node: Node<'_, 't>, what: &str) -> ([f64; 3], [f64; 3]) {
        match self.child(node, "origin", what, false) {
            None => ([0.0; 3], [0.0; 3]),
            Some(origin) => (
                self.numbers(origin, "xyz", what, Some([0.0; 3]))
                    .unwrap_or_default(),
                self.numbers(origin, "rpy", what, Some([0.0; 3]))
                    .unwrap_or_default(),
            ),
        }
    }
}

/// Byte offsets of the whitespace-separated tokens of `s`.
fn token_offsets(s: &str) -> Vec<usize> {
    let mut out = Vec::new();
    let mut previous_blank = true;
    for (i, c) in s.char_indices() {
        let blank = c.is_whitespace();
        if !blank && previous_blank {
            out.push(i);
        }
        previous_blank = blank;
    }
    out
}

/// The element's tag as written (with its prefix, e.g. `xacro:macro`).
fn tag(node: Node<'_, '_>) -> String {
    let text = node.document().input_text();
    let start = node.range().start + 1;
    text.get(start..)
        .map(|rest| {
            rest.chars()
                .take_while(|c| !c.is_whitespace() && *c != '>' && *c != '/')
                .collect()
        })
        .unwrap_or_else(|| node.tag_name().name().to_string())
}

/// A rigid body in the frame of its URDF link.
#[derive(Clone, Copy, Debug)]
struct Body {
    mass: f64,
    com: [f64; 3],
    /// About the centre of mass, in link axes.
    inertia: Matrix,
}

struct UrdfLink<'a, 't> {
    name: &'a str,
    node: Node<'a, 't>,
    body: Option<Body>,
    has_geometry: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum UrdfJointKind {
    Revolute,
    Continuous,
    Prismatic,
    Fixed,
}

struct UrdfJoint<'a, 't> {
    name: &'a str,
    node: Node<'a, 't>,
    kind: UrdfJointKind,
    parent: (&'a str, usize),
    child: (&'a str, usize),
    xyz: [f64; 3],
    rpy: [f64; 3],
    axis: [f64; 3],
    limits: Option<Limits>,
    damping: f64,
    /// Coulomb friction (dropped, noted).
    coulomb: f64,
    /// Child elements read but not kept: `calibration`, `safety_controller`.
    ignored: Vec<String>,
}

struct Robot<'a, 't> {
    node: Node<'a, 't>,
    name: String,
    links: Vec<UrdfLink<'a, 't>>,
    joints: Vec<UrdfJoint<'a, 't>>,
    /// Top-level elements other than links and joints, with their counts.
    dropped: BTreeMap<String, usize>,
}

/// Reads the `<robot>` element; `None` (with the problems reported) when the file is not a
/// URDF robot armgen can read.
fn read_robot<'a, 't>(reader: &mut Reader<'t>, doc: &'a Document<'t>) -> Option<Robot<'a, 't>> {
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

/// The first sign that the document is xacro: an element in the xacro namespace, else the
/// declaration of the namespace.
fn xacro_at(root: Node<'_, '_>) -> Option<(usize, String)> {
    let is_xacro = |uri: &str| uri.contains("xacro");
    if let Some(e) = root
        .descendants()
        .find(|n| n.is_element() && n.tag_name().namespace().is_some_and(is_xacro))
    {
        return Some((e.range().start, format!("`<{}>`", tag(e))));
    }
    let declared = root
        .namespaces()
        .any(|ns| ns.name() == Some("xacro") || is_xacro(ns.uri()));
    declared.then(|| {
        let text = root.document().input_text();
        let start = root.range().start;
        let offset = text[root.range()]
            .find("xmlns:xacro")
            .map_or(start, |i| start + i);
        (offset, "`xmlns:xacro` on the root element".to_string())
    })
}

fn read_link<'a, 't>(reader: &mut Reader<'t>, node: Node<'a, 't>) -> UrdfLink<'a, 't> {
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
    reader: &mut Reader<'t>,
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
        if let Some(problem) = validate::inertia_problem(name, &tensor) {
            reader.report(inertia_node.range().start, problem);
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
fn read_joint<'a, 't>(reader: &mut Reader<'t>, node: Node<'a, 't>) -> Option<UrdfJoint<'a, 't>> {
    let name = reader.required(node, "name", "a joint").unwrap_or_default();
    let what = format!("joint `{name}`");
    let before = reader.problems.len();
    let kind = read_joint_kind(reader, node, &what);
    if let Some(mimic) = reader.child(node, "mimic", &what, false) {
        let leader = mimic.attribute("joint").unwrap_or("another joint");
        reader.report(
            mimic.range().start,
            format!("{what}: mimic joints are not supported (it follows `{leader}`; every joint of a model is an independent coordinate): remove `<mimic>` to make it independent, or make it fixed"),
        );
    }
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
    let limits = read_limits(reader, node, kind, &what);
    // `damping` is the viscous friction of the model; `friction` (Coulomb) has no counterpart
    // and is only kept to say in the notes that it was dropped.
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
        damping,
        coulomb,
        ignored,
    })
}

/// The `type` of a joint, reporting a missing, unknown or unsupported one.
fn read_joint_kind<'t>(
    reader: &mut Reader<'t>,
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
/// for fixed ones.
fn read_limits<'t>(
    reader: &mut Reader<'t>,
    node: Node<'_, 't>,
    kind: UrdfJointKind,
    what: &str,
) -> Option<Limits> {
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
                (Some(lower), Some(upper), Some(effort), Some(velocity)) => Some(Limits {
                    lower,
                    upper,
                    effort,
                    velocity,
                }),
                _ => None,
            }
        }
    }
}

/// The joint tree over the URDF links, with every link placed in the frame of the link it
/// merges into.
struct Tree {
    root: usize,
    /// Per joint: parent and child link indices.
    ends: Vec<(usize, usize)>,
    /// Per link: where it ends up.
    placement: Vec<Placement>,
    /// Links in depth-first order from the root (children in joint order).
    order: Vec<usize>,
}

/// Where a URDF link ends up: in the frame of `host` (itself, unless a fixed joint merged it),
/// `p_host = rotation · p_link + offset`.
#[derive(Clone, Copy, Debug)]
struct Placement {
    host: usize,
    rotation: Matrix,
    offset: [f64; 3],
    /// Moving joints between the root and the link.
    moving_depth: usize,
    /// Joints of any kind between the root and the link.
    depth: usize,
}

impl Tree {
    /// Checks names, links and the tree shape (all problems of a kind at once); places every
    /// link.
    fn build(reader: &mut Reader<'_>, robot: &Robot<'_, '_>) -> Option<Tree> {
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
        let (placement, order) = place(robot, &ends, &children, root);
        if !reader.problems.is_empty() {
            return None;
        }
        Some(Tree {
            root,
            ends,
            placement: placement
                .into_iter()
                .map(|p| p.expect("every link is below the root"))
                .collect(),
            order,
        })
    }
}

/// Reports links and joints defined twice; link name → first index.
fn unique_names<'a>(reader: &mut Reader<'_>, robot: &Robot<'a, '_>) -> BTreeMap<&'a str, usize> {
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
    reader: &mut Reader<'_>,
    robot: &Robot<'_, '_>,
    link_index: &BTreeMap<&str, usize>,
) -> Vec<(usize, usize)> {
    let names = robot
        .links
        .iter()
        .map(|l| l.name)
        .collect::<Vec<_>>()
        .join(", ");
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
    reader: &mut Reader<'_>,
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

/// Every link below `root` in the frame of the link it merges into, and the links in
/// depth-first order.
fn place(
    robot: &Robot<'_, '_>,
    ends: &[(usize, usize)],
    children: &[Vec<usize>],
    root: usize,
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
            placement[child] = Some(if joint.kind == UrdfJointKind::Fixed {
                let turn = rotation::rpy_matrix(joint.rpy);
                let shift = rotation::mul_vec(&here.rotation, joint.xyz);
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

/// Refuses links that move and show geometry but have no `<inertial>`.
fn refuse_geometry_without_inertial(reader: &mut Reader<'_>, robot: &Robot<'_, '_>, tree: &Tree) {
    for (l, link) in robot.links.iter().enumerate() {
        if link.has_geometry && link.body.is_none() && tree.placement[l].host != tree.root {
            reader.report(
                link.node.range().start,
                format!("link `{}` has geometry but no `<inertial>`: add its mass and inertia; armgen does not compute inertia from meshes", link.name),
            );
        }
    }
}

/// Builds the model file from a checked tree.
struct Assembly<'r, 'a, 't> {
    reader: &'r Reader<'t>,
    robot: &'r Robot<'a, 't>,
    tree: &'r Tree,
    source: &'r str,
}

impl Assembly<'_, '_, '_> {
    fn run(self, tool: Option<&str>) -> Result<UrdfImport, ModelError> {
        let (robot, tree) = (self.robot, self.tree);
        // The `<robot>` element first: the place of problems no element is closer to.
        let mut locations = vec![(String::new(), self.element(robot.node))];
        if let Some(a) = robot.node.attribute_node("name") {
            locations.push(("name".to_string(), self.reader.at(a.range_value().start)));
        }
        // Surviving links: the root, then the child of every moving joint in joint order.
        let moving: Vec<usize> = (0..robot.joints.len())
            .filter(|&j| robot.joints[j].kind != UrdfJointKind::Fixed)
            .collect();
        let survivors: Vec<usize> = std::iter::once(tree.root)
            .chain(moving.iter().map(|&j| tree.ends[j].1))
            .collect();
        let mut links = Vec::new();
        for (k, &l) in survivors.iter().enumerate() {
            locations.push((format!("links[{k}]"), self.element(robot.links[l].node)));
            links.push(self.merged_link(l));
        }
        let mut joints = Vec::new();
        for (k, &j) in moving.iter().enumerate() {
            let joint = &robot.joints[j];
            locations.push((format!("joints[{k}]"), self.element(joint.node)));
            for (field, element) in [
                ("axis", "axis"),
                ("limits", "limit"),
                ("friction", "dynamics"),
                ("origin", "origin"),
            ] {
                if let Some(e) = joint.node.children().find(|c| c.has_tag_name(element)) {
                    locations.push((format!("joints[{k}].{field}"), self.element(e)));
                }
            }
            joints.push(self.joint(j));
        }
        let (end_effector, tool_note) = self.end_effector(tool)?;
        // A model name is lower-case snake case (it prefixes the C names): `UR5e` becomes
        // `ur5e`, `arm-2` `arm_2`.
        let name = crate::names::model_name_like(&robot.name);
        let file = ModelFile {
            name: name.clone(),
            description: format!(
                "imported from the URDF robot `{}` ({})",
                robot.name,
                file_name(self.source)
            ),
            gravity: GRAVITY,
            links,
            joints,
            end_effector,
            controller: None,
            ik: None,
            waypoints: Vec::new(),
            derivation: Default::default(),
        };
        let mut notes = vec![format!(
            "Imported from {} (URDF robot `{}`) by `armgen import`; edit that file and import again rather than editing this one.",
            self.source, robot.name
        )];
        if name != robot.name {
            notes.push(format!(
                "Model name: `{name}`, from the robot name `{}` (model names are lower-case snake case, and keep the C names of two models apart).",
                crate::names::comment_text(&robot.name)
            ));
        }
        notes.extend(self.merge_notes());
        notes.extend(self.dropped_notes());
        notes.push(format!(
            "Gravity: URDF has none; ({:?}, {:?}, {:?}) m/s² assumed (z up).",
            GRAVITY[0], GRAVITY[1], GRAVITY[2]
        ));
        notes.push(tool_note);
        Ok(UrdfImport {
            file,
            notes,
            source: self.source.to_string(),
            locations,
        })
    }

    fn element(&self, node: Node<'_, '_>) -> Position {
        self.reader.at(node.range().start)
    }

    /// The link `host` with every link merged into it.
    fn merged_link(&self, host: usize) -> schema::Link {
        let robot = self.robot;
        let mut bodies = Vec::new();
        for (l, link) in robot.links.iter().enumerate() {
            let place = &self.tree.placement[l];
            if place.host != host {
                continue;
            }
            if let Some(b) = link.body {
                let com = rotation::mul_vec(&place.rotation, b.com);
                bodies.push(Body {
                    mass: b.mass,
                    com: [0, 1, 2].map(|i| place.offset[i] + com[i]),
                    inertia: rotation::rotate_tensor(&place.rotation, &b.inertia),
                });
            }
        }
        let body = combine(&bodies);
        let t = body.inertia;
        let sym = |i: usize, j: usize| 0.5 * (t[i][j] + t[j][i]);
        let inertia = (t.iter().flatten().any(|&v| v != 0.0)).then(|| schema::Inertia {
            ixx: t[0][0],
            iyy: t[1][1],
            izz: t[2][2],
            ixy: sym(0, 1),
            ixz: sym(0, 2),
            iyz: sym(1, 2),
        });
        schema::Link {
            name: robot.links[host].name.to_string(),
            mass: body.mass,
            com: body.com,
            inertia,
        }
    }

    /// A moving joint, its origin in the frame of the link its parent merged into.
    fn joint(&self, j: usize) -> schema::Joint {
        let joint = &self.robot.joints[j];
        let (parent, child) = self.tree.ends[j];
        let place = &self.tree.placement[parent];
        let (xyz, rpy) = if place.rotation == IDENTITY {
            ([0, 1, 2].map(|i| place.offset[i] + joint.xyz[i]), joint.rpy)
        } else {
            let shift = rotation::mul_vec(&place.rotation, joint.xyz);
            let turn = rotation::snapped(rotation::mul(
                &place.rotation,
                &rotation::rpy_matrix(joint.rpy),
            ));
            (
                [0, 1, 2].map(|i| place.offset[i] + shift[i]),
                rotation::rpy_of(&turn),
            )
        };
        schema::Joint {
            name: joint.name.to_string(),
            kind: if joint.kind == UrdfJointKind::Prismatic {
                JointKind::Prismatic
            } else {
                JointKind::Revolute
            },
            parent: self.robot.links[place.host].name.to_string(),
            child: self.robot.links[child].name.to_string(),
            origin: Origin { xyz, rpy },
            axis: joint.axis,
            friction: joint.damping,
            armature: 0.0,
            limits: joint.limits,
        }
    }

    /// The end effector and the sentence saying how it was chosen.
    fn end_effector(&self, tool: Option<&str>) -> Result<(EndEffector, String), ModelError> {
        let robot = self.robot;
        let place = &self.tree.placement;
        let (link, how) = match tool {
            Some(name) => match robot.links.iter().position(|l| l.name == name) {
                Some(l) => (l, "as named by `--tool`".to_string()),
                None => {
                    let names = robot
                        .links
                        .iter()
                        .map(|l| l.name)
                        .collect::<Vec<_>>()
                        .join(", ");
                    return Err(ModelError::Invalid {
                        path: self.source.to_string(),
                        problems: vec![Problem {
                            field: "tool".into(),
                            message: format!("the tool link `{name}` is not a link of the robot (links are: {names}); name one of them"),
                        }],
                    });
                }
            },
            None => {
                let massless = |l: usize| robot.links[l].body.is_none_or(|b| b.mass == 0.0);
                let best = self
                    .tree
                    .order
                    .iter()
                    .copied()
                    .min_by_key(|&l| {
                        (
                            std::cmp::Reverse(place[l].moving_depth),
                            std::cmp::Reverse(place[l].depth),
                            !massless(l),
                            l,
                        )
                    })
                    .expect("the root exists");
                (best, "the deepest link (most moving joints above it, then most joints, then massless first, then file order); `--tool LINK` chooses another".to_string())
            }
        };
        let host = place[link].host;
        let point = place[link].offset;
        let on = if host == link {
            String::new()
        } else {
            format!(" (merged into `{}`)", robot.links[host].name)
        };
        let note = format!(
            "End effector: the origin of link `{}`{on}: {how}.",
            robot.links[link].name
        );
        Ok((
            EndEffector {
                link: robot.links[host].name.to_string(),
                point,
            },
            note,
        ))
    }

    fn merge_notes(&self) -> Vec<String> {
        let robot = self.robot;
        let merged: Vec<String> = robot
            .joints
            .iter()
            .enumerate()
            .filter(|(_, j)| j.kind == UrdfJointKind::Fixed)
            .map(|(j, joint)| {
                let child = self.tree.ends[j].1;
                let host = self.tree.placement[child].host;
                format!(
                    "`{}` (`{}` into `{}`)",
                    joint.name, robot.links[child].name, robot.links[host].name
                )
            })
            .collect();
        if merged.is_empty() {
            return Vec::new();
        }
        vec![format!(
            "Fixed joints merged into their parent link (masses added, centres of mass averaged, inertias combined by the parallel-axis theorem, joints below re-expressed): {}.",
            merged.join(", ")
        )]
    }

    fn dropped_notes(&self) -> Vec<String> {
        let robot = self.robot;
        let mut notes = Vec::new();
        let shown: Vec<&str> = robot
            .links
            .iter()
            .filter(|l| l.has_geometry)
            .map(|l| l.name)
            .collect();
        if !shown.is_empty() {
            notes.push(format!(
                "Dropped: the visual and collision geometry of {}.",
                quoted(&shown)
            ));
        }
        let coulomb: Vec<&str> = robot
            .joints
            .iter()
            .filter(|j| j.coulomb != 0.0)
            .map(|j| j.name)
            .collect();
        if !coulomb.is_empty() {
            notes.push(format!(
                "Dropped: the Coulomb `<dynamics friction>` of {} (the model has viscous friction only, from `damping`).",
                quoted(&coulomb)
            ));
        }
        let mut ignored: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
        for j in &robot.joints {
            for e in &j.ignored {
                ignored.entry(e.as_str()).or_default().push(j.name);
            }
        }
        for (element, joints) in ignored {
            notes.push(format!("Dropped: `<{element}>` of {}.", quoted(&joints)));
        }
        if !robot.dropped.is_empty() {
            let elements: Vec<String> = robot
                .dropped
                .iter()
                .map(|(e, n)| {
                    if *n == 1 {
                        format!("`<{e}>`")
                    } else {
                        format!("`<{e}>` ×{n}")
                    }
                })
                .collect();
            notes.push(format!("Dropped: top-level {}.", elements.join(", ")));
        }
        notes
    }
}

fn quoted(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn file_name(source: &str) -> &str {
    std::path::Path::new(source)
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or(source)
}

/// One body from several in the same frame: masses add, the centre of mass is the
/// mass-weighted mean, and each inertia moves to it by the parallel-axis theorem,
/// `I += m (|d|² E − d dᵀ)` with `d` from the common centre of mass to the body's. A single
/// massive body is returned as it is (no rounding through `m·c / m`); massless bodies add
/// only their inertia.
fn combine(bodies: &[Body]) -> Body {
    let massive: Vec<&Body> = bodies.iter().filter(|b| b.mass != 0.0).collect();
    let mass: f64 = massive.iter().map(|b| b.mass).sum();
    let com = match massive.as_slice() {
        [] => [0.0; 3],
        [one] => one.com,
        many => [0, 1, 2].map(|i| many.iter().map(|b| b.mass * b.com[i]).sum::<f64>() / mass),
    };
    let mut inertia = [[0.0; 3]; 3];
    for b in bodies {
        let d = [0, 1, 2].map(|i| b.com[i] - com[i]);
        let shifted = massive.len() > 1 && b.mass != 0.0;
        let dd: f64 = d.iter().map(|v| v * v).sum();
        for i in 0..3 {
            for j in 0..3 {
                let mut v = b.inertia[i][j];
                if shifted {
                    let delta = if i == j { dd } else { 0.0 };
                    v += b.mass * (delta - d[i] * d[j]);
                }
                inertia[i][j] += v;
            }
        }
    }
    if bodies.len() == 1 {
        inertia = bodies[0].inertia;
    }
    Body { mass, com, inertia }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot(body: &str) -> String {
        format!("<?xml version=\"1.0\"?>\n<robot name=\"r\">\n{body}\n</robot>\n")
    }

    fn err(text: &str) -> Vec<UrdfProblem> {
        match import(text, "r.urdf", None) {
            Err(ModelError::Urdf { problems, .. }) => problems,
            Err(other) => panic!("expected URDF problems, got {other}"),
            Ok(_) => panic!("the file imported"),
        }
    }

    #[test]
    fn positions_count_lines_and_characters() {
        let text = "ab\nθx y\n";
        let p = position(text, text.find('y').unwrap());
        assert_eq!((p.line, p.column, p.source_line.as_str()), (2, 4, "θx y"));
        let p = position(text, 0);
        assert_eq!((p.line, p.column, p.source_line.as_str()), (1, 1, "ab"));
        assert_eq!(token_offsets(" 1  2.5 x"), [1, 4, 8]);
    }

    #[test]
    fn a_bad_number_is_located_at_the_number_itself() {
        let text = robot(
            r#"<link name="a"/><link name="b"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
<joint name="j" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0 0x 0"/><limit effort="1" velocity="1" lower="-1" upper="1"/></joint>"#,
        );
        let problems = err(&text);
        assert_eq!(problems.len(), 1, "{problems:?}");
        let line = text.lines().nth(problems[0].line - 1).unwrap();
        let column = line.find("0x").unwrap() + 1;
        assert_eq!((problems[0].line, problems[0].column), (4, column));
        assert_eq!(
            problems[0].message,
            "joint `j`: `xyz` of `<origin>` must be a number, got `0x`"
        );
    }

    #[test]
    fn a_second_chain_is_reported_at_its_root_not_as_a_cycle() {
        let joint = |name: &str, parent: &str, child: &str| {
            format!(
                r#"<joint name="{name}" type="continuous"><parent link="{parent}"/><child link="{child}"/></joint>"#
            )
        };
        let text = robot(&format!(
            "<link name=\"a\"/><link name=\"b\"/><link name=\"c\"/>\n<link name=\"x\"/><link name=\"y\"/>\n{}{}{}",
            joint("j1", "a", "b"),
            joint("j2", "b", "c"),
            joint("j3", "x", "y")
        ));
        let problems = err(&text);
        assert_eq!(problems.len(), 1, "{problems:?}");
        assert!(
            problems[0].message.starts_with("link `x` is not the child of any joint, so it is not connected to the root link `a`"),
            "{problems:?}"
        );
        assert_eq!((problems[0].line, problems[0].column), (4, 1));
    }

    #[test]
    fn combining_one_body_keeps_its_numbers_exactly() {
        let b = Body {
            mass: 0.1,
            com: [0.3, 0.1, 0.7],
            inertia: [[0.1, 0.0, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 0.3]],
        };
        let c = combine(&[
            b,
            Body {
                mass: 0.0,
                com: [1.0; 3],
                inertia: [[0.0; 3]; 3],
            },
        ]);
        assert_eq!((c.mass, c.com, c.inertia), (b.mass, b.com, b.inertia));
    }

    #[test]
    fn two_point_masses_combine_like_a_dumbbell() {
        // 1 kg at x = 0 and 3 kg at x = 2: COM at 1.5; I_yy = I_zz = 1·1.5² + 3·0.5² = 3.
        let point = |mass, x| Body {
            mass,
            com: [x, 0.0, 0.0],
            inertia: [[0.0; 3]; 3],
        };
        let c = combine(&[point(1.0, 0.0), point(3.0, 2.0)]);
        assert_eq!(c.mass, 4.0);
        assert_eq!(c.com, [1.5, 0.0, 0.0]);
        assert_eq!(
            c.inertia,
            [[0.0, 0.0, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, 3.0]]
        );
    }
}
