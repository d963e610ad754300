//! Assembling the [`ModelFile`] from a checked tree: the surviving links (the root, then the
//! child of every moving joint) with their merged bodies, the moving joints re-expressed in
//! the frames of those links, the end effector, the notes of what the import changed, and the
//! URDF element every field comes from.

use std::collections::BTreeMap;

use roxmltree::Node;

use super::merge::{merge_notes, merged_link};
use super::read::{NoLimit, Robot, UrdfJointKind};
use super::reader::Reader;
use super::tree::Tree;
use super::{ImportOptions, Position, UrdfImport, GRAVITY};
use crate::model::rotation::{self, IDENTITY};
use crate::model::schema::{self, EndEffector, JointKind, ModelFile, Origin};
use crate::model::{ModelError, Problem};

/// Builds the model file from a checked tree.
pub(super) struct Assembly<'r, 'a, 't> {
    pub(super) reader: &'r Reader<'a, 't>,
    pub(super) robot: &'r Robot<'a, 't>,
    pub(super) tree: &'r Tree,
    pub(super) source: &'r str,
}

impl Assembly<'_, '_, '_> {
    /// The model file, its notes and the place of every field.
    pub(super) fn run(self, options: &ImportOptions) -> Result<UrdfImport, ModelError> {
        let robot = self.robot;
        let (links, joints, locations) = self.parts();
        let (end_effector, tool_note) = self.end_effector(options.tool.as_deref())?;
        // A model name is lower-case snake case (it prefixes the C names): `UR5e` becomes
        // `ur5e`, `arm-2` `arm_2`.
        let name = crate::names::model_name_like(&robot.name);
        let notes = self.notes(&name, tool_note, options);
        let file = ModelFile {
            name,
            description: format!(
                "imported from the URDF robot `{}` ({})",
                robot.name,
                file_name(self.source)
            ),
            gravity: self.gravity(),
            links,
            joints,
            end_effector,
            controller: None,
            ik: None,
            waypoints: Vec::new(),
            derivation: Default::default(),
        };
        Ok(UrdfImport {
            file,
            notes,
            warnings: Vec::new(),
            strict: false,
            source: self.source.to_string(),
            locations,
        })
    }

    /// The surviving links (the root, then the child of every moving joint in joint order),
    /// the moving joints, and the field paths of both with the URDF element each comes from.
    fn parts(
        &self,
    ) -> (
        Vec<schema::Link>,
        Vec<schema::Joint>,
        Vec<(String, Position)>,
    ) {
        let (robot, tree) = (self.robot, self.tree);
        // The `<robot>` element first: the place of problems no element is closer to.
        let mut locations = vec![(String::new(), self.element(robot.node))];
        if let Some(a) = robot.node.attribute_node("name") {
            locations.push(("name".to_string(), self.reader.at(a.range_value().start)));
        }
        let moving: Vec<usize> = (0..robot.joints.len())
            .filter(|&j| tree.moving[j])
            .collect();
        let survivors: Vec<usize> = std::iter::once(tree.root)
            .chain(moving.iter().map(|&j| tree.ends[j].1))
            .collect();
        let mut links = Vec::new();
        for (k, &l) in survivors.iter().enumerate() {
            locations.push((format!("links[{k}]"), self.element(robot.links[l].node)));
            links.push(merged_link(robot, tree, l));
        }
        let mut joints = Vec::new();
        for (k, &j) in moving.iter().enumerate() {
            let joint = &robot.joints[j];
            locations.push((format!("joints[{k}]"), self.element(joint.node)));
            for (field, element) in [
                ("axis", "axis"),
                ("limits", "limit"),
                ("friction", "dynamics"),
                ("mimic", "mimic"),
                ("origin", "origin"),
            ] {
                if let Some(e) = joint.node.children().find(|c| c.has_tag_name(element)) {
                    locations.push((format!("joints[{k}].{field}"), self.element(e)));
                }
            }
            joints.push(self.joint(j));
        }
        (links, joints, locations)
    }

    /// What the import merged, dropped and assumed, one sentence each; `name` is the model's.
    fn notes(&self, name: &str, tool_note: String, options: &ImportOptions) -> Vec<String> {
        let robot = self.robot;
        let mut notes = vec![format!(
            "Imported from {} (URDF robot `{}`) by `{}`. Importing again rewrites this whole file, these comments and any section added by hand (`controller`, `ik`, `waypoints`) included: to keep such sections across imports, write a RON model that names the URDF and adds them (`(urdf: \"…\", controller: …)`, see the README) instead of editing this file.",
            self.source, robot.name, import_command(self.source, options)
        )];
        if name != robot.name {
            notes.push(format!(
                "Model name: `{name}`, from the robot name `{}` (model names are lower-case snake case, and keep the C names of two models apart).",
                crate::names::comment_text(&robot.name)
            ));
        }
        notes.extend(merge_notes(robot, self.tree));
        notes.extend(self.limit_notes());
        notes.extend(self.mimic_notes());
        notes.extend(self.dropped_notes());
        notes.push(format!(
            "Gravity: URDF has none; ({:?}, {:?}, {:?}) m/s² assumed (z up).",
            GRAVITY[0], GRAVITY[1], GRAVITY[2]
        ));
        let tree = self.tree;
        if tree.root != tree.tree_root {
            let g = self.gravity();
            notes.push(format!(
                "Gravity in the frame of the root `{}`: ({:?}, {:?}, {:?}) m/s², that of `{}` turned by the joints between them, held at 0 or their locked value.",
                robot.links[tree.root].name, g[0], g[1], g[2], robot.links[tree.tree_root].name
            ));
        }
        notes.push(tool_note);
        notes
    }

    /// Gravity in the root's frame: [`GRAVITY`] is in the tree root's.
    fn gravity(&self) -> [f64; 3] {
        let turn = self.tree.root_rotation(self.robot);
        rotation::mul_vec(&rotation::transpose(&turn), GRAVITY).map(|g| g + 0.0)
    }

    /// The place of an element's start.
    fn element(&self, node: Node<'_, '_>) -> Position {
        self.reader.at(node.range().start)
    }

    /// A moving joint, its origin in the frame of the link its parent merged into.
    fn joint(&self, j: usize) -> schema::Joint {
        let joint = &self.robot.joints[j];
        let (parent, child) = self.tree.ends[j];
        let place = self.tree.place_of(parent);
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
            coulomb: joint.coulomb,
            armature: 0.0,
            limits: joint.limits,
            mimic: joint.mimic.as_ref().map(|m| schema::Mimic {
                joint: m.leader.to_string(),
                multiplier: m.multiplier,
                offset: m.offset,
            }),
        }
    }

    /// The end effector and the sentence saying how it was chosen.
    fn end_effector(&self, tool: Option<&str>) -> Result<(EndEffector, String), ModelError> {
        let robot = self.robot;
        let tree = self.tree;
        let refuse = |message: String| ModelError::Invalid {
            path: self.source.to_string(),
            problems: vec![Problem {
                field: "tool".into(),
                message,
            }],
        };
        let (link, how) = match (tool, tree.tip) {
            (Some(name), _) => match robot.links.iter().position(|l| l.name == name) {
                Some(l) if tree.placement[l].is_none() => {
                    return Err(refuse(format!("the tool link `{name}` is above the root link `{}`, so it is not part of the model; name a link below the root", robot.links[tree.root].name)));
                }
                Some(l) => (l, "as named by `--tool`".to_string()),
                None => {
                    let names = robot.link_names();
                    return Err(refuse(format!("the tool link `{name}` is not a link of the robot (links are: {names}); name one of them")));
                }
            },
            (None, Some(tip)) => (
                tip,
                "the tip of the selected chain; `--tool LINK` chooses another".to_string(),
            ),
            (None, None) => {
                let place = |l: usize| tree.place_of(l);
                let massless = |l: usize| robot.links[l].body.is_none_or(|b| b.mass == 0.0);
                let best = self
                    .tree
                    .order
                    .iter()
                    .copied()
                    .min_by_key(|&l| {
                        (
                            std::cmp::Reverse(place(l).moving_depth),
                            std::cmp::Reverse(place(l).depth),
                            !massless(l),
                            l,
                        )
                    })
                    .expect("the root exists");
                (best, "the deepest link (most moving joints above it, then most joints, then massless first, then file order); `--tool LINK` chooses another".to_string())
            }
        };
        let host = tree.place_of(link).host;
        let point = tree.place_of(link).offset;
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

    /// One note per idiom for "no such limit" that some joint's `<limit>` uses, naming the
    /// joints.
    fn limit_notes(&self) -> Vec<String> {
        let mut by_idiom: BTreeMap<NoLimit, Vec<&str>> = BTreeMap::new();
        for j in &self.robot.joints {
            for &idiom in &j.no_limits {
                by_idiom.entry(idiom).or_default().push(j.name);
            }
        }
        by_idiom
            .into_iter()
            .map(|(idiom, joints)| format!("Limits: {} for {}.", idiom.sentence(), quoted(&joints)))
            .collect()
    }

    /// The couplings of the mimic joints, or the mimic joints locked (`--mimic lock`).
    fn mimic_notes(&self) -> Vec<String> {
        let (mut coupled, mut locked) = (Vec::new(), Vec::new());
        for j in &self.robot.joints {
            let Some(m) = &j.mimic else { continue };
            if j.kind == UrdfJointKind::Fixed {
                locked.push(format!("`{}` at {:?}", j.name, m.offset));
            } else {
                coupled.push(format!(
                    "`{}` = {:?} · `{}` + {:?}",
                    j.name, m.multiplier, m.leader, m.offset
                ));
            }
        }
        let mut notes = Vec::new();
        if !coupled.is_empty() {
            notes.push(format!("Mimic joints, coupled coordinates rather than degrees of freedom (`--mimic lock` fixes them at their offset instead): {}.", coupled.join(", ")));
        }
        if !locked.is_empty() {
            notes.push(format!(
                "Mimic joints locked at their offset (`--mimic lock`) and merged as fixed joints: {}.",
                locked.join(", ")
            ));
        }
        notes
    }

    /// The notes of what the import dropped: geometry, joint elements and top-level
    /// elements.
    fn dropped_notes(&self) -> Vec<String> {
        let robot = self.robot;
        let mut notes = Vec::new();
        // One note per kind of dropped content that some element has, naming those elements.
        let mut note = |names: Vec<&str>, text: &dyn Fn(String) -> String| {
            if !names.is_empty() {
                notes.push(text(quoted(&names)));
            }
        };
        note(
            robot
                .links
                .iter()
                .filter(|l| l.has_geometry)
                .map(|l| l.name)
                .collect(),
            &|links| format!("Dropped: the visual and collision geometry of {links}."),
        );
        let mut ignored: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
        for j in &robot.joints {
            for e in &j.ignored {
                ignored.entry(e.as_str()).or_default().push(j.name);
            }
        }
        for (element, joints) in ignored {
            note(joints, &|joints| {
                format!("Dropped: `<{element}>` of {joints}.")
            });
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

/// The `armgen import` command line that repeats an import (without `--out`).
fn import_command(source: &str, options: &ImportOptions) -> String {
    let mut command = format!("armgen import {source}");
    for (flag, value) in [
        ("root", &options.root),
        ("tip", &options.tip),
        ("tool", &options.tool),
    ] {
        if let Some(v) = value {
            command.push_str(&format!(" --{flag} {v}"));
        }
    }
    if !options.lock.is_empty() {
        let locks: Vec<String> = options
            .lock
            .iter()
            .map(|(j, v)| format!("{j}={v:?}"))
            .collect();
        command.push_str(&format!(" --lock {}", locks.join(",")));
    }
    command
}

/// Names in backticks, separated by commas.
fn quoted(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The last component of a path, for the description.
fn file_name(source: &str) -> &str {
    std::path::Path::new(source)
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or(source)
}
