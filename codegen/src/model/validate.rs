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
        self.problems.push(Problem { field: field.into(), message: message.into() });
    }

    fn finite(&mut self, field: &str, values: &[f64]) -> bool {
        if let Some(v) = values.iter().find(|v| !v.is_finite()) {
            self.report(field, format!("every value must be a finite number, got {v}"));
            false
        } else {
            true
        }
    }

    fn non_negative(&mut self, field: &str, what: &str, v: f64) {
        if !v.is_finite() {
            self.report(field, format!("{what} must be a finite number, got {v}"));
        } else if v < 0.0 {
            self.report(field, format!("{what} must be non-negative, got {v}"));
        }
    }

    /// Checks names are non-empty and unique; returns name → first index.
    fn names<'a>(&mut self, list: &str, what: &str, names: impl Iterator<Item = &'a str>) -> BTreeMap<String, usize> {
        let mut seen = BTreeMap::new();
        for (i, name) in names.enumerate() {
            if name.trim().is_empty() {
                self.report(format!("{list}[{i}].name"), format!("{what} name must not be empty"));
            } else if let Some(&first) = seen.get(name) {
                self.report(
                    format!("{list}[{i}].name"),
                    format!("{what} `{name}` is defined twice (first at {list}[{first}]); rename one"),
                );
            } else {
                seen.insert(name.to_string(), i);
            }
        }
        seen
    }
}

fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

fn listing(names: &BTreeMap<String, usize>) -> String {
    let mut by_index: Vec<(&usize, &String)> = names.iter().map(|(n, i)| (i, n)).collect();
    by_index.sort();
    by_index.into_iter().map(|(_, n)| n.as_str()).collect::<Vec<_>>().join(", ")
}

pub(super) fn validate(file: ModelFile, source: &str) -> Result<Model, ModelError> {
    let mut c = Checker { problems: Vec::new() };

    if !is_identifier(&file.name) {
        c.report(
            "name",
            format!(
                "model name `{}` must be an identifier (letters, digits, `_`, not starting with a digit): it prefixes the emitted C functions",
                file.name
            ),
        );
    }
    c.finite("gravity", &file.gravity);

    // Links.
    let link_names = c.names("links", "link", file.links.iter().map(|l| l.name.as_str()));
    let mut links = Vec::with_capacity(file.links.len());
    for (i, l) in file.links.iter().enumerate() {
        let at = format!("links[{i}]");
        c.non_negative(&format!("{at}.mass"), &format!("link `{}`: mass", l.name), l.mass);
        c.finite(&format!("{at}.com"), &l.com);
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
    let joint_names = c.names("joints", "joint", file.joints.iter().map(|j| j.name.as_str()));
    if file.joints.is_empty() {
        c.report("joints", "a model needs at least one joint");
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
        let parent = find(&mut c, "parent", "parent", &j.parent);
        let child = find(&mut c, "child", "child", &j.child);
        if parent != usize::MAX && parent == child {
            c.report(format!("{at}.child"), format!("joint `{}`: a link cannot be its own parent (`{}`)", j.name, j.child));
        } else if child != usize::MAX {
            if let Some(&other) = child_of.get(&child) {
                c.report(
                    format!("{at}.child"),
                    format!(
                        "link `{}` is the child of two joints, `{}` and `{}`: the joints must form a tree",
                        j.child, file.joints[other].name, j.name
                    ),
                );
            } else {
                child_of.insert(child, i);
            }
        }
        c.finite(&format!("{at}.origin.xyz"), &j.origin.xyz);
        c.finite(&format!("{at}.origin.rpy"), &j.origin.rpy);
        let mut axis = j.axis;
        if c.finite(&format!("{at}.axis"), &j.axis) {
            let norm = j.axis.iter().map(|a| a * a).sum::<f64>().sqrt();
            if norm < 1e-9 {
                c.report(format!("{at}.axis"), format!("joint `{}`: axis must not be zero, got {:?}", j.name, j.axis));
            } else {
                axis = j.axis.map(|a| a / norm);
            }
        }
        c.non_negative(&format!("{at}.friction"), &format!("joint `{}`: friction", j.name), j.friction);
        c.non_negative(&format!("{at}.armature"), &format!("joint `{}`: armature", j.name), j.armature);
        let limits = match j.limits {
            None => (f64::NEG_INFINITY, f64::INFINITY, f64::INFINITY),
            Some(l) => {
                if l.lower.is_nan() || l.upper.is_nan() || l.effort.is_nan() {
                    c.report(format!("{at}.limits"), format!("joint `{}`: limits must be numbers, got NaN", j.name));
                } else if l.lower >= l.upper {
                    c.report(
                        format!("{at}.limits"),
                        format!("joint `{}`: lower limit {} must be below upper limit {}", j.name, l.lower, l.upper),
                    );
                }
                if l.effort <= 0.0 {
                    c.report(
                        format!("{at}.limits.effort"),
                        format!("joint `{}`: effort limit must be positive, got {}", j.name, l.effort),
                    );
                }
                (l.lower, l.upper, l.effort)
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
        });
    }
    for (&link, &joint) in &child_of {
        links[link].parent_joint = Some(joint);
    }

    // The tree: exactly one root, no cycles.
    let roots: Vec<usize> = (0..links.len()).filter(|l| !child_of.contains_key(l)).collect();
    let mut root_link = 0;
    if links.is_empty() {
        c.report("links", "a model needs at least one link (the base)");
    } else if roots.len() > 1 && c.problems.is_empty() {
        let names: Vec<String> = roots.iter().map(|&r| format!("`{}`", links[r].name)).collect();
        c.report(
            "joints",
            format!(
                "the joints do not connect all links into one tree: {} are not moved by any joint; attach all but the base with a joint",
                names.join(", ")
            ),
        );
    } else if roots.is_empty() && c.problems.is_empty() {
        c.report("joints", "every link is the child of a joint, so the joints form a cycle; one link must be the base");
    } else if let Some(&r) = roots.first() {
        root_link = r;
    }
    if c.problems.is_empty() {
        for start in 0..links.len() {
            let mut l = start;
            let mut steps = 0;
            while let Some(j) = links[l].parent_joint {
                l = joints[j].parent;
                steps += 1;
                if steps > links.len() {
                    c.report("joints", format!("the joints form a cycle through link `{}`", links[start].name));
                    break;
                }
            }
            if steps > links.len() {
                break;
            }
        }
    }

    // End effector.
    let ee_link = match link_names.get(&file.end_effector.link) {
        Some(&k) => k,
        None => {
            c.report(
                "end_effector.link",
                format!("end-effector link `{}` is not defined (links are: {})", file.end_effector.link, listing(&link_names)),
            );
            0
        }
    };
    c.finite("end_effector.point", &file.end_effector.point);

    let dof = file.joints.len();
    let controller = file.controller.as_ref().map(|ctl| check_controller(&mut c, ctl, dof));

    if let Some(ik) = &file.ik {
        match ik.kind {
            schema::IkKind::YawPitchPitch => {
                if dof != 3 || file.joints.iter().any(|j| j.kind != JointKind::Revolute) {
                    c.report("ik.kind", format!("YawPitchPitch inverse kinematics needs 3 revolute joints, the model has {dof} joints"));
                }
            }
        }
    }
    let _ = c.names("waypoints", "waypoint", file.waypoints.iter().map(|w| w.name.as_str()));
    for (i, w) in file.waypoints.iter().enumerate() {
        c.finite(&format!("waypoints[{i}].xyz"), &w.xyz);
    }
    let _ = joint_names;

    if !c.problems.is_empty() {
        return Err(ModelError::Invalid { path: source.to_string(), problems: c.problems });
    }
    Ok(Model {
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
    })
}

fn check_inertia(c: &mut Checker, at: &str, link: &str, t: &schema::Inertia) -> [[f64; 3]; 3] {
    let m = [[t.ixx, t.ixy, t.ixz], [t.ixy, t.iyy, t.iyz], [t.ixz, t.iyz, t.izz]];
    if !c.finite(at, &[t.ixx, t.iyy, t.izz, t.ixy, t.ixz, t.iyz]) {
        return m;
    }
    let eig = Matrix3::from_fn(|i, j| m[i][j]).symmetric_eigenvalues();
    let mut p = [eig[0], eig[1], eig[2]];
    p.sort_by(f64::total_cmp);
    let scale = p[2].abs().max(1e-300);
    let tol = 1e-9 * scale;
    if p[0] < -tol {
        c.report(
            at,
            format!(
                "link `{link}`: inertia tensor must be positive semi-definite, its principal moments are {}, {}, {}",
                p[0], p[1], p[2]
            ),
        );
    } else if p[0] + p[1] < p[2] - tol {
        c.report(
            at,
            format!(
                "link `{link}`: principal moments {}, {}, {} violate the triangle inequality (no rigid body has them): the two smaller must add up to at least the largest",
                p[0], p[1], p[2]
            ),
        );
    }
    m
}

fn check_controller(c: &mut Checker, ctl: &schema::Controller, dof: usize) -> Option<ControllerSpec> {
    let before = c.problems.len();
    let q = &ctl.operating_point.q;
    if q.len() != dof {
        c.report(
            "controller.operating_point.q",
            format!("operating point has {} entries, the model has {dof} joints", q.len()),
        );
    }
    c.finite("controller.operating_point.q", q);
    if !(ctl.sample_period.is_finite() && ctl.sample_period > 0.0) {
        c.report("controller.sample_period", format!("sample period must be a positive number of seconds, got {}", ctl.sample_period));
    }
    let names = c.names("controller.weights", "weight set", ctl.weights.iter().map(|w| w.name.as_str()));
    let default_weights = match names.get(&ctl.default_weights) {
        Some(&k) => k,
        None => {
            c.report(
                "controller.default_weights",
                format!("weight set `{}` is not defined (weight sets are: {})", ctl.default_weights, listing(&names)),
            );
            0
        }
    };
    let mut weights = Vec::new();
    for (i, w) in ctl.weights.iter().enumerate() {
        let at = format!("controller.weights[{i}]");
        let q = weight_matrix(c, &format!("{at}.q"), &w.name, "Q", &w.q, 2 * dof, false);
        let r = weight_matrix(c, &format!("{at}.r"), &w.name, "R", &w.r, dof, true);
        weights.push(NamedWeights { name: w.name.clone(), q, r });
    }
    if let Some(k) = &ctl.reference_gain {
        if k.len() != dof || k.iter().any(|row| row.len() != 2 * dof) {
            c.report("controller.reference_gain", format!("gain must be {dof} rows of {} entries", 2 * dof));
        }
        for row in k {
            c.finite("controller.reference_gain", row);
        }
    }
    (c.problems.len() == before).then(|| ControllerSpec {
        operating_q: q.clone(),
        form: ctl.form,
        sample_period: ctl.sample_period,
        default_weights,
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
                c.report(at, format!("weight set `{set}`: {what} diagonal has {} entries, expected {n}", d.len()));
                return vec![vec![0.0; n]; n];
            }
            (0..n).map(|i| (0..n).map(|j| if i == j { d[i] } else { 0.0 }).collect()).collect()
        }
        Weight::Full(rows) => {
            if rows.len() != n || rows.iter().any(|r| r.len() != n) {
                c.report(at, format!("weight set `{set}`: {what} must be {n}×{n}"));
                return vec![vec![0.0; n]; n];
            }
            rows.clone()
        }
    };
    let flat: Vec<f64> = m.iter().flatten().copied().collect();
    if !c.finite(at, &flat) {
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
