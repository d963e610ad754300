//! Fixed-joint body merging: the bodies of the links a chain of fixed joints joins become one
//! body of the surviving link (masses added, centres of mass averaged, inertias combined by
//! the parallel-axis theorem), and the note that says which joints were merged.

use super::read::{Robot, UrdfJointKind};
use super::tree::Tree;
use crate::model::rotation::{self, Matrix};
use crate::model::schema;

/// A rigid body in the frame of its URDF link.
#[derive(Clone, Copy, Debug)]
pub(super) struct Body {
    pub(super) mass: f64,
    pub(super) com: [f64; 3],
    /// About the centre of mass, in link axes.
    pub(super) inertia: Matrix,
}

/// The link `host` with every link merged into it.
pub(super) fn merged_link(robot: &Robot<'_, '_>, tree: &Tree, host: usize) -> schema::Link {
    let mut bodies = Vec::new();
    for (l, link) in robot.links.iter().enumerate() {
        let Some(place) = &tree.placement[l] else {
            continue;
        };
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

/// The notes of what a fixed joint, a locked joint or the selection merged into which link,
/// and of the links above the root that were dropped.
pub(super) fn merge_notes(robot: &Robot<'_, '_>, tree: &Tree) -> Vec<String> {
    let kept = |j: usize| tree.placement[tree.ends[j].1].is_some() && tree.ends[j].1 != tree.root;
    let into = |j: usize| {
        let child = tree.ends[j].1;
        let host = tree.place_of(child).host;
        format!(
            "`{}` (`{}` into `{}`)",
            robot.joints[j].name, robot.links[child].name, robot.links[host].name
        )
    };
    let fixed = |j: usize| robot.joints[j].kind == UrdfJointKind::Fixed;
    let mut notes = Vec::new();
    let mut note = |joints: Vec<String>, text: &dyn Fn(String) -> String| {
        if !joints.is_empty() {
            notes.push(text(joints.join(", ")));
        }
    };
    let all = 0..robot.joints.len();
    note(
        all.clone()
            .filter(|&j| kept(j) && fixed(j))
            .map(into)
            .collect(),
        &|list| {
            format!("Fixed joints merged into their parent link (masses added, centres of mass averaged, inertias combined by the parallel-axis theorem, joints below re-expressed): {list}.")
        },
    );
    note(
        all.clone()
            .filter(|&j| kept(j) && tree.locked[j].is_some())
            .map(|j| {
                let unit = if robot.joints[j].kind == UrdfJointKind::Prismatic {
                    "m"
                } else {
                    "rad"
                };
                format!(
                    "{} at {:?} {unit}",
                    into(j),
                    tree.locked[j].unwrap_or_default()
                )
            })
            .collect(),
        &|list| {
            format!("Locked joints, merged like fixed joints with their origin moved by the joint's motion at the value: {list}.")
        },
    );
    notes.extend(off_chain_note(robot, tree));
    let dropped: Vec<&str> = (0..robot.links.len())
        .filter(|&l| tree.placement[l].is_none())
        .map(|l| robot.links[l].name)
        .collect();
    if !dropped.is_empty() {
        let listed: Vec<String> = dropped.iter().take(12).map(|n| format!("`{n}`")).collect();
        let more = if dropped.len() > 12 { ", …" } else { "" };
        notes.push(format!(
            "Dropped {} links above or beside the root `{}` (the root is the fixed base: their joints and masses are not part of this model): {}{more}.",
            dropped.len(),
            robot.links[tree.root].name,
            listed.join(", ")
        ));
    }
    notes
}

/// The note of the joints off the selected chain: held at 0 and merged, grouped by the link
/// they merge into.
fn off_chain_note(robot: &Robot<'_, '_>, tree: &Tree) -> Option<String> {
    let tip = tree.tip?;
    let mut by_host: Vec<(usize, Vec<&str>)> = Vec::new();
    for (j, joint) in robot.joints.iter().enumerate() {
        let child = tree.ends[j].1;
        let off = joint.kind != UrdfJointKind::Fixed && tree.locked[j].is_none() && !tree.moving[j];
        let Some(place) = tree.placement[child].filter(|_| off && child != tree.root) else {
            continue;
        };
        match by_host.iter_mut().find(|(h, _)| *h == place.host) {
            Some((_, joints)) => joints.push(joint.name),
            None => by_host.push((place.host, vec![joint.name])),
        }
    }
    if by_host.is_empty() {
        return None;
    }
    let groups: Vec<String> = by_host
        .iter()
        .map(|(host, joints)| {
            let base = if *host == tree.root {
                " (the fixed base: this mass does not change the dynamics)"
            } else {
                ""
            };
            let joints: Vec<String> = joints.iter().map(|j| format!("`{j}`")).collect();
            format!(
                "into `{}`{base}: {}",
                robot.links[*host].name,
                joints.join(", ")
            )
        })
        .collect();
    Some(format!(
        "Off the chain from `{}` to `{}`, joints held at 0 (`--lock` holds one elsewhere) and merged like fixed joints, their links fixed mass on the link they hang on; {}.",
        robot.links[tree.root].name,
        robot.links[tip].name,
        groups.join("; ")
    ))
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
