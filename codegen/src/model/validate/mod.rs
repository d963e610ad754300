//! Semantic checks of a parsed model file, as rule groups: the model's name and gravity
//! (here), [`links`], [`joints`], the [`tree`] they form, the [`end_effector`] and inverse
//! kinematics, the [`controller`], the [`waypoints`], and the rules of the [`assembled`] model.
//! Each group pushes its problems into one [`Checker`] and carries on, so that one run
//! reports everything wrong with a file; the groups run in the order of the problems they
//! report, which is the order users see (and the diagnostics snapshots hold).

mod assembled;
mod checker;
mod controller;
pub(super) mod controller_fields;
mod end_effector;
mod joints;
mod links;
mod mimic;
mod tree;
mod waypoints;

use checker::Checker;
pub(super) use links::{inertia_defect, InertiaDefect};

use super::schema::ModelFile;
use super::{Model, ModelError, MAX_JOINTS, MAX_MAGNITUDE};

/// The model of `file` (`source` names it in messages), or every problem found.
pub(super) fn validate(file: ModelFile, source: &str) -> Result<Model, ModelError> {
    let mut c = Checker::default();
    check_name_and_gravity(&mut c, &file);
    let links = links::check(&mut c, &file.links);
    joints::check_names(&mut c, &file.joints);
    check_joint_count(&mut c, &file);
    waypoints::check_count(&mut c, &file.waypoints);
    let joints = joints::check(&mut c, &file.joints, &links.names);
    let ends_resolved = joints.ends_resolved;
    let split = mimic::split(&mut c, &file.joints, joints.specs, &joints.child_of);
    let mut link_specs = links.specs;
    let full: Vec<_> = split.joints.iter().chain(&split.mimics).cloned().collect();
    let root_link = tree::check(
        &mut c,
        &mut link_specs,
        &full,
        &split.child_of,
        links.names_unique && ends_resolved,
    );
    let ee_link = end_effector::check(&mut c, &file.end_effector, &links.names);
    let dof = split.joints.len();
    let controller = file
        .controller
        .as_ref()
        .map(|ctl| controller::check(&mut c, ctl, dof));
    end_effector::check_ik_kind(&mut c, &file);
    waypoints::check(&mut c, &file.waypoints);
    if !c.problems.is_empty() {
        return Err(invalid(source, c));
    }
    let model = Model {
        name: file.name,
        description: file.description,
        source: source.to_string(),
        gravity: file.gravity,
        links: link_specs,
        joints: split.joints,
        mimics: split.mimics,
        root_link,
        end_effector: (ee_link, file.end_effector.point),
        controller: controller.flatten(),
        ik: file.ik,
        waypoints: file.waypoints,
        derivation: file.derivation,
        warnings: std::mem::take(&mut c.warnings)
            .into_iter()
            .map(|problem| super::Warning::Field {
                path: source.to_string(),
                problem,
            })
            .collect(),
    };
    if let Some(problem) = assembled::problem(&model) {
        c.problems.push(problem);
        return Err(invalid(source, c));
    }
    Ok(model)
}

fn invalid(source: &str, c: Checker) -> ModelError {
    ModelError::Invalid {
        path: source.to_string(),
        problems: c.problems,
    }
}

/// The name rule keeps the names of two models' C headers apart (`names::C_NAMES`); gravity
/// is finite and bounded.
fn check_name_and_gravity(c: &mut Checker, file: &ModelFile) {
    if let Some(problem) = crate::names::name_problem(&file.name) {
        c.report("name", problem);
    }
    c.within("gravity", "gravity", &file.gravity, MAX_MAGNITUDE);
}

/// At least one joint, at most [`MAX_JOINTS`].
fn check_joint_count(c: &mut Checker, file: &ModelFile) {
    if file.joints.is_empty() {
        c.report("joints", "a model needs at least one joint");
    }
    c.count_within(
        "joints",
        file.joints.len(),
        MAX_JOINTS,
        "joints",
        " (generation time and memory grow with the cube of the joint count); from a URDF, import the chain you need (`armgen import --root LINK --tip LINK`) or hold joints still (`--lock JOINT=VALUE,…`)",
    );
}

#[cfg(test)]
mod tests {
    use crate::model::{Model, ModelError};

    fn problems(text: &str) -> Vec<String> {
        match Model::parse(text, "m.ron") {
            Err(ModelError::Invalid { problems, .. }) => {
                problems.into_iter().map(|p| p.field).collect()
            }
            other => panic!("expected validation problems, got {other:?}"),
        }
    }

    #[test]
    fn a_disconnected_link_is_reported_beside_unrelated_problems() {
        let text = r#"(
            name: "p",
            gravity: (0.0, -9.81, 0.0),
            links: [(name: "base"), (name: "bob", mass: -1.0), (name: "tool")],
            joints: [(name: "pivot", parent: "base", child: "bob", axis: (0.0, 0.0, 1.0))],
            end_effector: (link: "bob"),
        )"#;
        assert_eq!(problems(text), ["links[1].mass", "links[2]"]);
    }

    #[test]
    fn an_unknown_link_name_is_not_reported_again_as_a_disconnected_link() {
        let text = r#"(
            name: "p",
            gravity: (0.0, -9.81, 0.0),
            links: [(name: "base"), (name: "bob", mass: 1.0)],
            joints: [(name: "pivot", parent: "base", child: "bobb", axis: (0.0, 0.0, 1.0))],
            end_effector: (link: "bob"),
        )"#;
        assert_eq!(problems(text), ["joints[0].child"]);
    }

    #[test]
    fn a_velocity_limit_must_be_positive_and_defaults_to_none() {
        let text = |limits: &str| {
            format!(
                r#"(name: "p", gravity: (0.0, -9.81, 0.0), links: [(name: "base"), (name: "bob", mass: 1.0, com: (0.3, 0.0, 0.0))],
                   joints: [(name: "pivot", parent: "base", child: "bob", axis: (0.0, 0.0, 1.0), limits: {limits})],
                   end_effector: (link: "bob"))"#
            )
        };
        assert_eq!(
            problems(&text("(velocity: 0.0)")),
            ["joints[0].limits.velocity"]
        );
        let m = Model::parse(&text("(effort: 2.0)"), "m.ron").unwrap();
        assert_eq!(m.joints[0].velocity_limit, f64::INFINITY);
        let m = Model::parse(&text("(velocity: 3.5)"), "m.ron").unwrap();
        assert_eq!(m.joints[0].velocity_limit, 3.5);
    }

    #[test]
    fn a_cycle_away_from_the_base_is_reported() {
        let text = r#"(
            name: "p",
            gravity: (0.0, -9.81, 0.0),
            links: [(name: "base"), (name: "a", mass: 1.0), (name: "b", mass: 1.0)],
            joints: [
                (name: "j1", parent: "a", child: "b", axis: (0.0, 0.0, 1.0)),
                (name: "j2", parent: "b", child: "a", axis: (0.0, 0.0, 1.0)),
            ],
            end_effector: (link: "b"),
        )"#;
        assert_eq!(problems(text), ["joints"]);
    }
}
