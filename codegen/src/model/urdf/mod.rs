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
//!   when a `<limit>` gives them), `prismatic`, and `fixed`. URDF's ways of writing "no such
//!   limit" are read as none (±∞), each with a note: `lower == upper` on a revolute joint
//!   (position), `effort="0"`, `velocity="0"`, and a limit at or beyond
//!   [`MAX_MAGNITUDE`](super::MAX_MAGNITUDE) in its direction (`lower="-1e16"`). An effort
//!   limit that is kept is `tune`'s default peak-torque bound. `<dynamics damping>` becomes the
//!   viscous `friction`, `<dynamics friction>` the Coulomb friction `coulomb`;
//!   `<calibration>` and `<safety_controller>` are dropped. `<mimic joint multiplier offset>`
//!   makes the joint a coupled coordinate (`mimic`), or, under [`MimicMode::Lock`], a fixed
//!   joint at its offset. `<axis>` defaults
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
//! - A selection ([`ImportOptions`] `root`, `tip`, `lock`; `armgen import --root --tip --lock`;
//!   the RON form below): the links above `root` and their other branches are dropped (the
//!   root is the fixed base, gravity turned into its frame by the joints above it at 0 or
//!   their locked value); with a `tip`, only the moving joints on the chain from the root to
//!   the tip stay degrees of freedom, and every other joint below the root is held at 0 (or
//!   its locked value) and merged like a fixed joint, so the subtrees hanging off the chain
//!   are fixed mass on the link they hang on (on the root, where it does not change the
//!   dynamics). A locked joint is a fixed joint whose origin is composed with its motion at
//!   the value (a turn about its axis, a slide along it). The end effector is then the tip.
//!   Unknown names (with the nearest name), a tip not below the root, a locked value outside
//!   the joint's limits, a locked fixed joint and a lock on a dropped branch are errors under
//!   the option's name, all at once. The notes say what was dropped, merged and held.
//! - A RON model can name a URDF file and a selection instead of listing links and joints,
//!   `(urdf: "robots/talos.urdf", root: "torso_2_link", tip: "arm_left_7_link", lock:
//!   {"arm_left_1_joint": 0.3}, tool: …, name: …, controller: …, ik: …, waypoints: …,
//!   derivation: …)` ([`schema::UrdfModelFile`](super::schema::UrdfModelFile)), the path
//!   relative to the model file: the import with those options, with the sections the RON
//!   file adds. [`crate::Build`] reruns when that URDF file changes too.
//! - Rotation-matrix entries within [`ROTATION_SNAP`](super::ROTATION_SNAP) of 0 or ±1 are
//!   snapped (inertial and fixed-joint origins here, joint origins in the kinematics).
//!
//! Warnings, each located, leave the model usable as written (printed on stderr by the CLI,
//! listed by `armgen check`, written as comments into the RON file `armgen import` writes,
//! `cargo:warning=` lines of `Build`; errors under [`ImportOptions::strict`], `--strict`,
//! `Build::strict`): an `<inertia>` no rigid body has — principal moments that break the
//! triangle inequality, or a smallest moment below −1e-9 of the largest but not below
//! −max(1e-9 · largest, [`INERTIA_FLOOR`](super::INERTIA_FLOOR)) — and a link that moves and
//! has `<visual>` or `<collision>` geometry but no `<inertial>` (massless, as in Pinocchio;
//! armgen does not compute inertia from meshes). A joint that then moves no mass is refused
//! by the rules of every model.
//!
//! Refused, each with a located error: files that are not XML or whose root is not
//! `<robot>`, xacro files (an element in the xacro namespace, or a `${…}` or `$(…)`
//! expression in a value that is read; declaring `xmlns:xacro` is not one, every file xacro
//! writes keeps it), `floating` and `planar` joints, unknown joint types, missing
//! attributes and elements that URDF requires, values that are not finite numbers, a negative
//! mass, an inertia tensor indefinite beyond the tolerance above, duplicate names, joints
//! naming undefined links, links with two parent joints, more than one root or a cycle.
//! Problems found after the import (by the semantic rules of every model, e.g. a lower limit
//! above the upper one, a joint that moves no mass) are reported at the URDF element they
//! come from. A refused file's message lists every error found and then every warning.
//!
//! The import runs in five steps, one module each: `read` turns the XML elements into raw
//! links and joints, `tree` checks the joint tree, `select` resolves the selection and `tree`
//! places every kept link in the frame of the link it merges into, `merge` combines the
//! bodies of merged links, and `assemble` writes the [`ModelFile`] and its notes. `reference`
//! reads the RON form that names a URDF file. `reader` reads attributes and child elements, reporting
//! each problem at its place in the text; this module holds the entry points and those places.

mod assemble;
mod merge;
mod mimic;
mod read;
mod reader;
mod reference;
mod select;
mod tree;

use roxmltree::Document;

use super::diagnostics::lowercase_first;
use super::schema::ModelFile;
use super::{validate, Model, ModelError, Problem, UrdfProblem, Warning};
use reader::Reader;
pub(crate) use reference::load as load_reference;
pub use reference::referenced_urdf;

/// Gravity of an imported model: URDF has none; ROS and URDF put z up.
pub const GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// How a URDF file is imported: the selection and the policies a user chooses. The default
/// imports the whole tree with the end effector by the default rule, problems that leave the
/// dynamics defined as warnings.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ImportOptions {
    /// The link of the end effector (default: see the module documentation).
    pub tool: Option<String>,
    /// Warnings are errors (`--strict`).
    pub strict: bool,
    /// How mimic joints are modelled.
    pub mimic: MimicMode,
    /// Keep only the chain from this link (default: the tree's root).
    pub root: Option<String>,
    /// … to this link (default: every link below the root).
    pub tip: Option<String>,
    /// Joints fixed at a value (rad or m), their links merged.
    pub lock: Vec<(String, f64)>,
}

impl ImportOptions {
    /// The default options with the end effector on `tool`.
    pub fn with_tool(tool: Option<&str>) -> Self {
        ImportOptions {
            tool: tool.map(str::to_string),
            ..Self::default()
        }
    }
}

/// How a mimic joint (`<mimic joint multiplier offset>`) is modelled (in a RON model that
/// names a URDF: `mimic: Couple` or `mimic: Lock`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize)]
pub enum MimicMode {
    /// A coupled coordinate: q_m = multiplier · q + offset, not a new degree of freedom.
    #[default]
    Couple,
    /// Fixed at its offset.
    Lock,
}

/// Reads URDF text as a [`ModelFile`]; `source` names the file in messages. The file is not
/// validated yet: [`Model::parse`] of a `.urdf` path does both.
pub fn to_model_file(
    text: &str,
    source: &str,
    options: &ImportOptions,
) -> Result<ModelFile, ModelError> {
    import(text, source, options).map(|i| i.file)
}

/// Reads URDF text: the model file, what the import changed, its warnings, and where each
/// link and joint came from (so that [`UrdfImport::into_model`] reports problems at their
/// elements). A refused file's error lists every error found, then every warning.
pub fn import(text: &str, source: &str, options: &ImportOptions) -> Result<UrdfImport, ModelError> {
    let doc = Document::parse(text).map_err(|e| xml_error(text, source, &e))?;
    let mut reader = Reader::new(&doc);
    let robot = read::read_robot(&mut reader, &doc);
    let fail =
        |reader: Reader<'_, '_>| refusal(source, reader.problems, reader.warnings, options.strict);
    let Some(mut robot) = robot else {
        return Err(fail(reader));
    };
    mimic::drop_dangling(&mut reader, &mut robot);
    if options.mimic == MimicMode::Lock {
        mimic::lock(&mut robot);
    }
    let Some(tree) = tree::Tree::build(&mut reader, &robot) else {
        return Err(fail(reader));
    };
    let selection =
        select::resolve(&robot, &tree.ends, tree.root, options).map_err(|problems| {
            ModelError::Invalid {
                path: source.to_string(),
                problems,
            }
        })?;
    let tree = tree.select(&robot, selection);
    tree::warn_geometry_without_inertial(&mut reader, &robot, &tree);
    if !reader.problems.is_empty() {
        return Err(fail(reader));
    }
    let mut imported = assemble::Assembly {
        reader: &reader,
        robot: &robot,
        tree: &tree,
        source,
    }
    .run(options)?;
    imported.warnings = reader.warnings;
    imported.strict = options.strict;
    Ok(imported)
}

/// The error of a refused file: every error, then every warning (as errors under `strict`).
fn refusal(
    source: &str,
    mut errors: Vec<UrdfProblem>,
    warnings: Vec<UrdfProblem>,
    strict: bool,
) -> ModelError {
    errors.extend(
        warnings
            .into_iter()
            .map(|w| if strict { w.into_strict_error() } else { w }),
    );
    ModelError::Urdf {
        path: source.to_string(),
        problems: errors,
    }
}

/// An imported URDF file.
#[derive(Clone, Debug)]
pub struct UrdfImport {
    /// The model, not validated yet.
    pub file: ModelFile,
    /// What the import merged, dropped and assumed, one sentence each: the header of the RON
    /// file `armgen import` writes.
    pub notes: Vec<String>,
    /// Problems that leave the dynamics defined (the model is used as written), each located:
    /// printed on stderr, listed by `check`, written into the RON file as comments, and errors
    /// under [`ImportOptions::strict`].
    pub warnings: Vec<UrdfProblem>,
    /// Warnings are errors ([`ImportOptions::strict`]).
    strict: bool,
    source: String,
    /// Field paths of `file` (`links[2]`, `joints[0].limits`, …) with the position of the URDF
    /// element each comes from; the first entry, with an empty path, is the `<robot>` element
    /// (the fallback).
    locations: Vec<(String, Position)>,
}

impl UrdfImport {
    /// Validates the model; problems are located at the URDF elements they come from, and a
    /// refusal lists the import's warnings after them. The model's warnings are the import's:
    /// the rules of every model warn about the inertia of merged links, which the import has
    /// already warned about at the `<inertia>` elements they were merged from (merging
    /// physical tensors gives a physical one), so those are not repeated. Under
    /// [`ImportOptions::strict`] a warning refuses the file.
    pub fn into_model(self) -> Result<Model, ModelError> {
        let UrdfImport {
            file,
            source,
            locations,
            warnings,
            strict,
            ..
        } = self;
        match validate::validate(file, &source) {
            Err(ModelError::Invalid { problems, .. }) => {
                let errors = problems
                    .into_iter()
                    .map(|p| locate(&locations, p))
                    .collect();
                Err(refusal(&source, errors, warnings, strict))
            }
            Err(other) => Err(other),
            Ok(_) if strict && !warnings.is_empty() => {
                Err(refusal(&source, Vec::new(), warnings, strict))
            }
            Ok(mut model) => {
                model.warnings = warnings
                    .into_iter()
                    .map(|problem| Warning::Urdf {
                        path: source.clone(),
                        problem,
                    })
                    .collect();
                Ok(model)
            }
        }
    }

    /// The model as RON, with the notes and then the warnings (`Warning: FILE:LINE:COLUMN:
    /// …`) as its header comment.
    pub fn to_ron(&self) -> String {
        self.to_ron_with_comments(&super::ron_writer::SectionComments::default())
    }

    /// [`UrdfImport::to_ron`] with comments inside the controller and waypoint sections (the
    /// reasons of a scaffolded controller section).
    pub fn to_ron_with_comments(&self, notes: &super::ron_writer::SectionComments) -> String {
        let mut header = self.notes.clone();
        header.extend(self.warnings.iter().map(|w| {
            format!(
                "Warning: {}:{}:{}: {}",
                self.source, w.line, w.column, w.message
            )
        }));
        super::ron_writer::to_ron_with_comments(&self.file, &header, notes)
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
    at.problem(p.message)
}

/// A place in the text, ready for a message.
#[derive(Clone, Debug, Default)]
struct Position {
    line: usize,
    column: usize,
    source_line: String,
}

impl Position {
    /// The error `message` located here.
    fn problem(self, message: String) -> UrdfProblem {
        UrdfProblem {
            line: self.line,
            column: self.column,
            message,
            source_line: self.source_line,
            warning: false,
        }
    }

    /// The warning `message` located here.
    fn warning(self, message: String) -> UrdfProblem {
        UrdfProblem {
            warning: true,
            ..self.problem(message)
        }
    }
}

/// The place of byte `offset` of the document's text (roxmltree counts the line and the column
/// in characters), with the text of its line.
fn position(doc: &Document<'_>, offset: usize) -> Position {
    let text = doc.input_text();
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let at = doc.text_pos_at(offset);
    let start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let end = text[offset..].find('\n').map_or(text.len(), |i| offset + i);
    Position {
        line: at.row as usize,
        column: at.col as usize,
        source_line: text[start..end].trim_end_matches('\r').to_string(),
    }
}

/// The place roxmltree gives a parse error (there is no document to ask then).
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
        problems: vec![at.problem(message)],
    }
}

/// Why a xacro file is refused, and how to import it.
fn xacro_message(what: &str) -> String {
    format!("this is a xacro file ({what}), not URDF: expand it first, e.g. `xacro robot.urdf.xacro > robot.urdf`, and import the result")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot(body: &str) -> String {
        format!("<?xml version=\"1.0\"?>\n<robot name=\"r\">\n{body}\n</robot>\n")
    }

    fn err(text: &str) -> Vec<UrdfProblem> {
        match import(text, "r.urdf", &ImportOptions::default()) {
            Err(ModelError::Urdf { problems, .. }) => problems,
            Err(other) => panic!("expected URDF problems, got {other}"),
            Ok(_) => panic!("the file imported"),
        }
    }

    #[test]
    fn positions_count_lines_and_characters() {
        let text = "<r>\nθx y</r>\n";
        let doc = Document::parse(text).unwrap();
        let p = position(&doc, text.find('y').unwrap());
        assert_eq!(
            (p.line, p.column, p.source_line.as_str()),
            (2, 4, "θx y</r>")
        );
        let p = position(&doc, 0);
        assert_eq!((p.line, p.column, p.source_line.as_str()), (1, 1, "<r>"));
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
}
