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
        let place = &tree.placement[l];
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

/// The note listing the fixed joints merged, each with the link it merged and where.
pub(super) fn merge_notes(robot: &Robot<'_, '_>, tree: &Tree) -> Vec<String> {
    let merged: Vec<String> = robot
        .joints
        .iter()
        .enumerate()
        .filter(|(_, j)| j.kind == UrdfJointKind::Fixed)
        .map(|(j, joint)| {
            let child = tree.ends[j].1;
            let host = tree.placement[child].host;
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
