//! Semantic checks. Every rule adds a [`Problem`] and carries on, so that one run reports
//! everything wrong with a file.

use std::collections::BTreeMap;

use nalgebra::{DMatrix, Matrix3};

use super::schema::{self, JointKind, ModelFile, Weight};
use super::{ControllerSpec, JointSpec, LinkSpec, Model, ModelError, NamedWeights, Problem};

struct Checker {
    problems: Vec<Problem>,
}

impl Checker {
    fn report(&mut self, field: impl Into<String>, message: impl Into<String>) {
        self.problems.push(Problem {
            field: field.into(),
            message: message.into(),
        });
    }

    /// Reports the first value that is NaN or infinite; `what` names the item, e.g.
    /// "link `bob`: centre of mass".
    fn finite(&mut self, field: &str, what: &str, values: &[f64]) -> bool {
        if let Some(v) = values.iter().find(|v| !v.is_finite()) {
            self.report(field, format!("{what} must be finite, got {v:?}"));
            false
        } else {
            true
        }
    }

    /// [`Checker::finite`], and every magnitude at most `limit` (see [`super::MAX_MAGNITUDE`]).
    fn within(&mut self, field: &str, what: &str, values: &[f64], limit: f64) -> bool {
        if !self.finite(field, what, values) {
            return false;
        }
        if let Some(v) = values.iter().find(|v| v.abs() > limit) {
            self.report(
                field,
                format!("{what} must be at most {limit:e} in magnitude (armgen's limit for model constants, in SI units), got {v:?}"),
            );
            return false;
        }
        true
    }

    fn non_negative(&mut self, field: &str, what: &str, v: f64) {
        if !v.is_finite() {
            self.report(field, format!("{what} must be a finite number, got {v:?}"));
        } else if v < 0.0 {
            self.report(field, format!("{what} must be non-negative, got {v:?}"));
        } else {
            self.within(field, what, &[v], super::MAX_MAGNITUDE);
        }
    }

    /// Checks names are non-empty and unique; returns name → first index.
    fn names<'a>(
        &mut self,
        list: &str,
        what: &str,
        names: impl Iterator<Item = &'a str>,
    ) -> BTreeMap<String, usize> {
        let mut seen = BTreeMap::new();
        for (i, name) in names.enumerate() {
            if name.trim().is_empty() {
                self.report(
                    format!("{list}[{i}].name"),
                    format!("{what} name must not be empty"),
                );
            } else if let Some(&first) = seen.get(name) {
                self.report(
                    format!("{list}[{i}].name"),
                    format!(
                        "{what} `{name}` is defined twice (first at {list}[{first}]); rename one"
                    ),
                );
            } else {
                seen.insert(name.to_string(), i);
            }
        }
        seen
    }
}

fn listing(names: &BTreeMap<String, usize>) -> String {
    let mut by_index: Vec<(&usize, &String)> = names.iter().map(|(n, i)| (i, n)).collect();
    by_index.sort();
    /// More names than this are counted, not listed.
    const SHOWN: usize = 12;
    let shown: Vec<&str> = by_index
        .iter()
        .take(SHOWN)
        .map(|(_, n)| n.as_str())
        .collect();
    let mut out = shown.join(", ");
    if by_index.len() > SHOWN {
        out += &format!(" and {} more", by_index.len() - SHOWN);
    }
    out
}

pub(super) fn validate(file: ModelFile, source: &str) -> Result<Model, ModelError> {
    let mut c = Checker {
        problems: Vec::new(),
    };

    // The rule keeps the names of two models' C headers apart (`names::C_NAMES`).
    if let Some(problem) = crate::names::name_problem(&file.name) {
        c.report("name", problem);
    }
    c.within("gravity", "gravity", &file.gravity, super::MAX_MAGNITUDE);

    // Links. The tree checks below only make sense when every link name is unique and every
    // joint names existing, distinct links; otherwise they would repeat the same mistake.
    let before_names = c.problems.len();
    let link_names = c.names("links", "link", file.links.iter().map(|l| l.name.as_str()));
    let mut links_resolved = c.problems.len() == before_names;
    let mut links = Vec::with_capacity(file.links.len());
    for (i, l) in file.links.iter().enumerate() {
        let at = format!("links[{i}]");
        c.non_negative(
            &format!("{at}.mass"),
            &format!("link `{}`: mass", l.name),
            l.mass,
        );
        c.within(
            &format!("{at}.com"),
            &format!("link `{}`: centre of mass", l.name),
            &l.com,
            super::MAX_MAGNITUDE,
        );
        let inertia = match &l.inertia {
            None => [[0.0; 3]; 3],
            Some(t) => check_inertia(&mut c, &format!("{at}.inertia"), &l.name, t),
        };
        links.push(LinkSpec {
            name: l.name.clone(),
            mass: l.mass,
            com: l.com,
            inertia,
            parent_joint: None,
        });
    }

    // Joints.
    // Joint names only need to be unique; nothing refers to them by name.
    let _ = c.names(
        "joints",
        "joint",
        file.joints.iter().map(|j| j.name.as_str()),
    );
    if file.joints.is_empty() {
        c.report("joints", "a model needs at least one joint");
    }
    if file.joints.len() > super::MAX_JOINTS {
        c.report(
            "joints",
            format!(
                "{} joints is more than armgen's limit of {} (generation time and memory grow with the cube of the joint count)",
                file.joints.len(),
                super::MAX_JOINTS
            ),
        );
    }
    if file.waypoints.len() > super::MAX_WAYPOINTS {
        c.report(
            "waypoints",
            format!(
                "{} waypoints is more than armgen's limit of {}",
                file.waypoints.len(),
                super::MAX_WAYPOINTS
            ),
        );
    }
    let mut joints = Vec::with_capacity(file.joints.len());
    let mut child_of: BTreeMap<usize, usize> = BTreeMap::new();
    for (i, j) in file.joints.iter().enumerate() {
        let at = format!("joints[{i}]");
        let find = |c: &mut Checker, field: &str, role: &str, name: &str| -> usize {
            match link_names.get(name) {
                Some(&k) => k,
                None => {
                    c.report(
                        format!("{at}.{field}"),
                        format!(
                            "joint `{}`: {role} link `{name}` is not defined (links are: {})",
                            j.name,
                            listing(&link_names)
                        ),
                    );
                    usize::MAX
                }
            }
        };
        let resolved_before = c.problems.len();
        let parent = find(&mut c, "parent", "parent", &j.parent);
        let child = find(&mut c, "child", "child", &j.child);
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
                        j.child, file.joints[other].name, j.name
                    ),
                );
            } else {
                child_of.insert(child, i);
            }
        }
        if c.problems.len() > resolved_before {
            links_resolved = false;
        }
        c.within(
            &format!("{at}.origin.xyz"),
            &format!("joint `{}`: origin translation", j.name),
            &j.origin.xyz,
            super::MAX_MAGNITUDE,
        );
        c.within(
            &format!("{at}.origin.rpy"),
            &format!("joint `{}`: origin rotation", j.name),
            &j.origin.rpy,
            super::MAX_MAGNITUDE,
        );
        let mut axis = j.axis;
        if c.finite(
            &format!("{at}.axis"),
            &format!("joint `{}`: axis", j.name),
            &j.axis,
        ) {
            // Scaled by the largest component first, so that (0, 0, 1e200) does not overflow
            // its norm (and 1e-200 does not underflow it).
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
                    format!("{at}.axis"),
                    format!(
                        "joint `{}`: axis must not be zero, got ({:?}, {:?}, {:?}); give a direction such as (0.0, 0.0, 1.0)",
                        j.name, j.axis[0], j.axis[1], j.axis[2]
                    ),
                );
            } else {
                axis = j.axis.map(|a| (a / largest) / (norm / largest));
            }
        }
        c.non_negative(
            &format!("{at}.friction"),
            &format!("joint `{}`: friction", j.name),
            j.friction,
        );
        c.non_negative(
            &format!("{at}.armature"),
            &format!("joint `{}`: armature", j.name),
            j.armature,
        );
        let (limits, velocity_limit) = match j.limits {
            None => (
                (f64::NEG_INFINITY, f64::INFINITY, f64::INFINITY),
                f64::INFINITY,
            ),
            Some(l) => {
                if l.lower.is_nan() || l.upper.is_nan() || l.effort.is_nan() || l.velocity.is_nan()
                {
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
                    if v.is_finite() && v.abs() > super::MAX_MAGNITUDE {
                        c.report(
                            format!("{at}.limits"),
                            format!("joint `{}`: {what} must be at most {:e} in magnitude (armgen's limit for model constants), got {v:?}; leave the limits out for none", j.name, super::MAX_MAGNITUDE),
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
        };
        joints.push(JointSpec {
            name: j.name.clone(),
            kind: j.kind,
            parent,
            child,
            xyz: j.origin.xyz,
            rpy: j.origin.rpy,
            axis,
            friction: j.friction,
            armature: j.armature,
            limits,
            velocity_limit,
        });
    }
    for (&link, &joint) in &child_of {
        links[link].parent_joint = Some(joint);
    }

    // The tree: exactly one root, no cycles.
    let roots: Vec<usize> = (0..links.len())
        .filter(|l| !child_of.contains_key(l))
        .collect();
    let mut root_link = 0;
    if links.is_empty() {
        c.report("links", "a model needs at least one link (the base)");
    } else if !links_resolved {
        // Already reported: an unknown or repeated link name leaves links without a parent.
    } else if let Some((&base, others)) = roots.split_first() {
        root_link = base;
        for &r in others {
            c.report(
                format!("links[{r}]"),
                format!(
                    "link `{}` is not moved by any joint, so it is not connected to the base `{}`; add a joint with `child: \"{}\"`",
                    links[r].name, links[base].name, links[r].name
                ),
            );
        }
        if others.is_empty() {
            check_cycles(&mut c, &links, &joints);
        }
    } else {
        c.report("joints", "every link is the child of a joint, so the joints form a cycle; one link must be the base");
    }

    // End effector.
    let ee_link = match link_names.get(&file.end_effector.link) {
        Some(&k) => k,
        None => {
            c.report(
                "end_effector.link",
                format!(
                    "end-effector link `{}` is not defined (links are: {})",
                    file.end_effector.link,
                    listing(&link_names)
                ),
            );
            0
        }
    };
    c.within(
        "end_effector.point",
        "end-effector point",
        &file.end_effector.point,
        super::MAX_MAGNITUDE,
    );

    let dof = file.joints.len();
    let controller = file
        .controller
        .as_ref()
        .map(|ctl| check_controller(&mut c, ctl, dof));

    if let Some(ik) = &file.ik {
        match ik.kind {
            schema::IkKind::YawPitchPitch => {
                if dof != 3 || file.joints.iter().any(|j| j.kind != JointKind::Revolute) {
                    c.report("ik.kind", format!("YawPitchPitch inverse kinematics needs 3 revolute joints, the model has {dof} joints"));
                }
            }
        }
    }
    let _ = c.names(
        "waypoints",
        "waypoint",
        file.waypoints.iter().map(|w| w.name.as_str()),
    );
    for (i, w) in file.waypoints.iter().enumerate() {
        c.within(
            &format!("waypoints[{i}].xyz"),
            &format!("waypoint `{}`", w.name),
            &w.xyz,
            super::MAX_MAGNITUDE,
        );
    }

    if !c.problems.is_empty() {
        return Err(ModelError::Invalid {
            path: source.to_string(),
            problems: c.problems,
        });
    }
    let model = Model {
        name: file.name,
        description: file.description,
        source: source.to_string(),
        gravity: file.gravity,
        links,
        joints,
        root_link,
        end_effector: (ee_link, file.end_effector.point),
        controller: controller.flatten(),
        ik: file.ik,
        waypoints: file.waypoints,
        derivation: file.derivation,
    };
    if let Some(s) = super::mass_check::singular_joint(&model) {
        let name = |j: usize| format!("`{}`", model.joints[j].name);
        let (joint, message) = match s {
            super::mass_check::Singular::NoMass { joint } => {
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
            super::mass_check::Singular::Dependent { joint, with } => {
                let others: Vec<String> = with.iter().map(|&k| name(k)).collect();
                (joint, format!(
                    "joint {} moves the arm exactly as {} {} (their axes coincide), so the mass matrix M(q) is singular in every configuration; remove one of them, or give the joint an `armature`",
                    name(joint),
                    if others.is_empty() { "the joints before it".to_string() } else { others.join(" and ") },
                    if others.len() == 1 { "does" } else { "do" }
                ))
            }
        };
        c.report(format!("joints[{joint}]"), message);
        return Err(ModelError::Invalid {
            path: source.to_string(),
            problems: c.problems,
        });
    }
    if model.ik.is_some() {
        if let Err(reason) = model.yaw_pitch_pitch() {
            c.report(
                "ik.kind",
                format!("YawPitchPitch inverse kinematics does not fit this arm: {reason}"),
            );
            return Err(ModelError::Invalid {
                path: source.to_string(),
                problems: c.problems,
            });
        }
    }
    Ok(model)
}

fn check_inertia(c: &mut Checker, at: &str, link: &str, t: &schema::Inertia) -> [[f64; 3]; 3] {
    let m = [
        [t.ixx, t.ixy, t.ixz],
        [t.ixy, t.iyy, t.iyz],
        [t.ixz, t.iyz, t.izz],
    ];
    if !c.within(
        at,
        &format!("link `{link}`: inertia"),
        &[t.ixx, t.iyy, t.izz, t.ixy, t.ixz, t.iyz],
        super::MAX_MAGNITUDE,
    ) {
        return m;
    }
    if let Some(problem) = inertia_problem(link, &m) {
        c.report(at, problem);
    }
    m
}

/// Why the finite symmetric tensor `m` of link `link` is not the inertia of a rigid body about
/// its centre of mass, if it is not: it must be positive semi-definite and its principal
/// moments must satisfy the triangle inequality (1e-9 relative tolerance for both).
pub(super) fn inertia_problem(link: &str, m: &[[f64; 3]; 3]) -> Option<String> {
    let eig = Matrix3::from_fn(|i, j| m[i][j]).symmetric_eigenvalues();
    let mut p = [eig[0], eig[1], eig[2]];
    p.sort_by(f64::total_cmp);
    let scale = p[2].abs().max(1e-300);
    let tol = 1e-9 * scale;
    if p[0] < -tol {
        Some(format!(
            "link `{link}`: inertia tensor must be positive semi-definite, its principal moments are {}, {}, {}; check the signs of the moments and the size of the products",
            p[0], p[1], p[2]
        ))
    } else if p[0] + p[1] < p[2] - tol {
        Some(format!(
            "link `{link}`: principal moments {}, {}, {} violate the triangle inequality (no rigid body has them): the two smaller must add up to at least the largest",
            p[0], p[1], p[2]
        ))
    } else {
        None
    }
}

fn check_controller(
    c: &mut Checker,
    ctl: &schema::Controller,
    dof: usize,
) -> Option<ControllerSpec> {
    let before = c.problems.len();
    let q = &ctl.operating_point.q;
    if q.len() != dof {
        c.report(
            "controller.operating_point.q",
            format!("operating point has {} entries, the model has {dof} joints; give one position per joint", q.len()),
        );
    }
    c.within(
        "controller.operating_point.q",
        "operating point",
        q,
        super::MAX_MAGNITUDE,
    );
    if !(ctl.sample_period.is_finite()
        && ctl.sample_period > 0.0
        && ctl.sample_period <= super::MAX_SAMPLE_PERIOD)
    {
        c.report(
            "controller.sample_period",
            format!(
                "sample period must be a positive number of seconds, at most {:?}, got {:?}",
                super::MAX_SAMPLE_PERIOD,
                ctl.sample_period
            ),
        );
    }
    if ctl.weights.len() > super::MAX_WEIGHT_SETS {
        c.report(
            "controller.weights",
            format!(
                "{} weight sets is more than armgen's limit of {}",
                ctl.weights.len(),
                super::MAX_WEIGHT_SETS
            ),
        );
    }
    let names = c.names(
        "controller.weights",
        "weight set",
        ctl.weights.iter().map(|w| w.name.as_str()),
    );
    let default_weights = match names.get(&ctl.default_weights) {
        Some(&k) => k,
        None => {
            c.report(
                "controller.default_weights",
                format!(
                    "weight set `{}` is not defined (weight sets are: {})",
                    ctl.default_weights,
                    listing(&names)
                ),
            );
            0
        }
    };
    let waypoint_weights = match &ctl.waypoint_weights {
        None => default_weights,
        Some(name) => match names.get(name) {
            Some(&k) => k,
            None => {
                c.report(
                    "controller.waypoint_weights",
                    format!(
                        "weight set `{name}` is not defined (weight sets are: {})",
                        listing(&names)
                    ),
                );
                0
            }
        },
    };
    let mut weights = Vec::new();
    for (i, w) in ctl.weights.iter().enumerate() {
        let at = format!("controller.weights[{i}]");
        let q = weight_matrix(c, &format!("{at}.q"), &w.name, "Q", &w.q, 2 * dof, false);
        let r = weight_matrix(c, &format!("{at}.r"), &w.name, "R", &w.r, dof, true);
        weights.push(NamedWeights {
            name: w.name.clone(),
            q,
            r,
            source: String::new(),
        });
    }
    if let Some(k) = &ctl.reference_gain {
        if k.len() != dof || k.iter().any(|row| row.len() != 2 * dof) {
            c.report(
                "controller.reference_gain",
                format!("gain must be {dof} rows of {} entries", 2 * dof),
            );
        }
        for row in k {
            c.within(
                "controller.reference_gain",
                "reference gain",
                row,
                super::MAX_MAGNITUDE,
            );
        }
    }
    (c.problems.len() == before).then(|| ControllerSpec {
        operating_q: q.clone(),
        form: ctl.form,
        sample_period: ctl.sample_period,
        default_weights,
        waypoint_weights,
        weights,
        reference_gain: ctl.reference_gain.clone(),
    })
}

fn weight_matrix(
    c: &mut Checker,
    at: &str,
    set: &str,
    what: &str,
    w: &Weight,
    n: usize,
    definite: bool,
) -> Vec<Vec<f64>> {
    let m: Vec<Vec<f64>> = match w {
        Weight::Diagonal(d) => {
            if d.len() != n {
                c.report(
                    at,
                    format!(
                        "weight set `{set}`: {what} diagonal has {} entries, expected {n} ({})",
                        d.len(),
                        sizes(what, n)
                    ),
                );
                return vec![vec![0.0; n]; n];
            }
            (0..n)
                .map(|i| (0..n).map(|j| if i == j { d[i] } else { 0.0 }).collect())
                .collect()
        }
        Weight::Full(rows) => {
            if rows.len() != n || rows.iter().any(|r| r.len() != n) {
                c.report(
                    at,
                    format!(
                        "weight set `{set}`: {what} must be {n}×{n} ({})",
                        sizes(what, n)
                    ),
                );
                return vec![vec![0.0; n]; n];
            }
            rows.clone()
        }
    };
    let flat: Vec<f64> = m.iter().flatten().copied().collect();
    if !c.within(
        at,
        &format!("weight set `{set}`: {what}"),
        &flat,
        super::MAX_WEIGHT,
    ) {
        return m;
    }
    let scale = flat.iter().fold(0.0_f64, |a, v| a.max(v.abs())).max(1e-300);
    for i in 0..n {
        for j in 0..i {
            if (m[i][j] - m[j][i]).abs() > 1e-12 * scale {
                c.report(at, format!("weight set `{set}`: {what} must be symmetric, entry ({i}, {j}) = {} but ({j}, {i}) = {}", m[i][j], m[j][i]));
                return m;
            }
        }
    }
    let eig = DMatrix::from_fn(n, n, |i, j| m[i][j]).symmetric_eigenvalues();
    let smallest = eig.iter().copied().fold(f64::INFINITY, f64::min);
    if definite && smallest <= 1e-12 * scale {
        c.report(at, format!("weight set `{set}`: {what} must be positive definite, its smallest eigenvalue is {smallest}"));
    } else if !definite && smallest < -1e-12 * scale {
        c.report(at, format!("weight set `{set}`: {what} must be positive semi-definite, its smallest eigenvalue is {smallest}"));
    }
    m
}

/// Why a weight matrix has `n` rows, for size messages.
fn sizes(what: &str, n: usize) -> String {
    if what == "Q" {
        format!(
            "one per state: {} joint positions, then {} velocities",
            n / 2,
            n / 2
        )
    } else {
        format!("one per joint: {n} joints")
    }
}

/// With one root and every link resolved, walks up from each link; a walk longer than the
/// number of links has gone round a cycle.
fn check_cycles(c: &mut Checker, links: &[LinkSpec], joints: &[JointSpec]) {
    for start in 0..links.len() {
        let mut l = start;
        let mut steps = 0;
        while let Some(j) = links[l].parent_joint {
            l = joints[j].parent;
            steps += 1;
            if steps > links.len() {
                c.report(
                    "joints",
                    format!(
                        "the joints form a cycle through link `{}`; one link must be the base",
                        links[start].name
                    ),
                );
                return;
            }
        }
    }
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
