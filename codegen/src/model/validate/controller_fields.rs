//! The required fields of a controller section: the ones a section lacks, listed in one
//! message, each with its field path, what it means and an example sized to the model, so
//! that a hand-written section is complete after one round instead of one per field.

use crate::model::schema::{Controller, WeightSet};

/// The weight set name the examples use when the file names none.
const EXAMPLE_SET: &str = "nominal";

/// A required field the section lacks.
struct Missing {
    /// Its field path.
    path: String,
    /// What it is, in a clause.
    meaning: String,
    /// The field as it could be written for this model.
    example: String,
}

/// The message listing every required field `ctl` lacks (`dof` joints sizes the examples);
/// `None` when it has them all.
pub(super) fn missing(ctl: &Controller, dof: usize) -> Option<String> {
    let set_name = ctl
        .default_weights
        .clone()
        .or_else(|| {
            ctl.weights
                .as_ref()
                .and_then(|sets| sets.iter().find_map(|w| w.name.clone()))
        })
        .unwrap_or_else(|| EXAMPLE_SET.to_string());
    let mut out = Vec::new();
    match &ctl.operating_point {
        None => out.push(operating_point("controller.operating_point", dof, true)),
        Some(p) if p.q.is_none() => {
            out.push(operating_point("controller.operating_point.q", dof, false));
        }
        Some(_) => {}
    }
    if ctl.default_weights.is_none() {
        out.push(Missing {
            path: "controller.default_weights".into(),
            meaning: "the weight set the controller uses when `--weights` names none".into(),
            example: format!("default_weights: {set_name:?},"),
        });
    }
    match ctl.weights.as_deref() {
        None => out.push(weights(&set_name, dof, "")),
        Some([]) => out.push(weights(&set_name, dof, " (the list is empty)")),
        Some(sets) => {
            for (i, w) in sets.iter().enumerate() {
                out.extend(weight_set_fields(i, w, dof));
            }
        }
    }
    (!out.is_empty()).then(|| render(&out))
}

/// The message: a count, where a whole section comes from, then one entry per field.
fn render(missing: &[Missing]) -> String {
    let count = match missing.len() {
        1 => "a required field".to_string(),
        n => format!("{n} required fields"),
    };
    format!(
        "the controller section lacks {count} (for a URDF robot, `armgen import ROBOT.urdf --out ROBOT.ron` writes a whole section to start from):{}",
        entries(missing)
    )
}

/// One entry per field, each on its own lines after a line break: the path, the meaning and
/// the example.
fn entries(missing: &[Missing]) -> String {
    let mut text = String::new();
    for m in missing {
        text += &format!(
            "\n  {}: {}; for example\n      {}",
            m.path, m.meaning, m.example
        );
    }
    text
}

/// The required fields of a controller section of a model with `dof` joints, one entry each
/// after a line break (for the message of a model without a section).
pub(crate) fn required(dof: usize) -> String {
    let mut all = vec![operating_point("controller.operating_point", dof, true)];
    all.push(Missing {
        path: "controller.default_weights".into(),
        meaning: "the weight set the controller uses when `--weights` names none".into(),
        example: format!("default_weights: {EXAMPLE_SET:?},"),
    });
    all.push(weights(EXAMPLE_SET, dof, ""));
    entries(&all)
}

fn operating_point(path: &str, dof: usize, whole: bool) -> Missing {
    let q = numbers(&vec![0.0; dof]);
    Missing {
        path: path.into(),
        meaning: format!(
            "the joint positions q* (rad or m, {dof} of them) the controller is designed at and holds, with q̇* = 0"
        ),
        example: if whole {
            format!("operating_point: (q: {q}),")
        } else {
            format!("q: {q}")
        },
    }
}

fn weights(set_name: &str, dof: usize, why: &str) -> Missing {
    Missing {
        path: "controller.weights".into(),
        meaning: format!(
            "the named LQR weight sets{why}: each a name, Q on the state (the {dof} positions, then the {dof} velocities) and R on the {dof} joint torques, here by Bryson's rule (1/Δ² for an acceptable deviation Δ of 0.1 rad, 1 rad/s and 10 N·m)"
        ),
        example: format!(
            "weights: [(name: {set_name:?}, {}, {})],",
            q_example(dof),
            r_example(dof)
        ),
    }
}

/// The fields weight set `i` lacks.
fn weight_set_fields(i: usize, w: &WeightSet, dof: usize) -> Vec<Missing> {
    let at = |field: &str| format!("controller.weights[{i}].{field}");
    let mut out = Vec::new();
    if w.name.is_none() {
        out.push(Missing {
            path: at("name"),
            meaning:
                "the set's name, which `default_weights`, `waypoint_weights` and `--weights` use"
                    .into(),
            example: format!("name: {EXAMPLE_SET:?},"),
        });
    }
    if w.q.is_none() {
        out.push(Missing {
            path: at("q"),
            meaning: format!(
                "the state weight Q, positive semi-definite: a diagonal of {} entries (the positions, then the velocities) or a full {0}×{0} matrix",
                2 * dof
            ),
            example: format!("{},", q_example(dof)),
        });
    }
    if w.r.is_none() {
        out.push(Missing {
            path: at("r"),
            meaning: format!(
                "the input weight R, positive definite: a diagonal of {dof} entries (one per joint torque) or a full {dof}×{dof} matrix"
            ),
            example: format!("{},", r_example(dof)),
        });
    }
    out
}

fn q_example(dof: usize) -> String {
    let mut d = vec![100.0; dof];
    d.extend(vec![1.0; dof]);
    format!("q: Diagonal({})", numbers(&d))
}

fn r_example(dof: usize) -> String {
    format!("r: Diagonal({})", numbers(&vec![0.01; dof]))
}

fn numbers(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", items.join(", "))
}
