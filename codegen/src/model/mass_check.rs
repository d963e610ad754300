//! The validation rule that every joint moves mass: the joint-space mass matrix M(q) must be
//! positive definite at a generic configuration, or the derivation would divide by a pivot
//! that is identically zero (and the emitted forward dynamics would fail everywhere).
//!
//! M is computed numerically here, independently of the symbolic engine, from the composite
//! of every link's contribution, M = Σ_b m_b J_v,bᵀ J_v,b + J_ω,bᵀ I_b J_ω,b + diag(armature),
//! at three generic configurations, and factored as L D Lᵀ. A joint is reported when its
//! pivot D_j is negligible at all three: a configuration-dependent singularity (a point-mass
//! arm pointing straight up) does not survive generic angles, but a joint that moves no mass
//! (all of it on its axis, or none beyond it) or that moves the arm exactly as an earlier
//! joint does, does.

use super::rotation::{about_axis, mul, mul_vec, rotate_tensor, rpy_matrix, Matrix, IDENTITY};
use super::{JointKind, Model};

/// A pivot of M below this share of the joint's own inertia M_jj (or, where that is zero, of
/// the largest diagonal entry) counts as zero: the runtime guard of the emitted forward
/// dynamics uses the same ratio ([`super::SINGULAR_PIVOT_RATIO`], which `program` applies to its guards).
const RATIO: f64 = super::SINGULAR_PIVOT_RATIO;

/// Why joint `joint` makes M singular everywhere.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Singular {
    /// M_jj is negligible: nothing beyond the joint has mass (or inertia about its axis).
    NoMass { joint: usize },
    /// M_jj is not, but the joint's column of M depends on the earlier joints' columns: the
    /// joint moves the arm as a combination of `with` does.
    Dependent { joint: usize, with: Vec<usize> },
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// M(q), numerically. With mimic joints, M = Gᵀ M_full(G q + b) G, M_full that of the
/// tree with the mimic joints made independent (see `coupling`).
pub(crate) fn mass_matrix(model: &Model, q: &[f64]) -> Vec<Vec<f64>> {
    if !model.mimics.is_empty() {
        let full = model.with_mimics_as_joints();
        return model.project_matrix(&mass_matrix(&full, &model.full_positions(q)));
    }
    let n = model.joints.len();
    let links = model.links.len();
    // World pose of every link (rotation, origin), and of every joint (axis, origin).
    let mut pose: Vec<Option<(Matrix, [f64; 3])>> = vec![None; links];
    pose[model.root_link] = Some((IDENTITY, [0.0; 3]));
    let mut axis_world = vec![[0.0; 3]; n];
    let mut origin_world = vec![[0.0; 3]; n];
    let mut done = vec![false; n];
    // The joints form a tree over the links (validated), so this settles in ≤ n sweeps.
    for _ in 0..n {
        for (j, joint) in model.joints.iter().enumerate() {
            if done[j] {
                continue;
            }
            let Some((r_p, p_p)) = pose[joint.parent] else {
                continue;
            };
            let r_j = mul(&r_p, &rpy_matrix(joint.rpy));
            let o_j = add(p_p, mul_vec(&r_p, joint.xyz));
            let a = mul_vec(&r_j, joint.axis);
            let child = match joint.kind {
                JointKind::Revolute => (mul(&r_j, &about_axis(joint.axis, q[j])), o_j),
                JointKind::Prismatic => (r_j, add(o_j, a.map(|x| x * q[j]))),
            };
            pose[joint.child] = Some(child);
            axis_world[j] = a;
            origin_world[j] = o_j;
            done[j] = true;
        }
    }
    // The joints on the path from the base to each link.
    let mut path: Vec<Vec<usize>> = vec![Vec::new(); links];
    for (b, p) in path.iter_mut().enumerate() {
        let mut link = b;
        while let Some(j) = model.links[link].parent_joint {
            p.push(j);
            link = model.joints[j].parent;
        }
    }
    let mut m = vec![vec![0.0; n]; n];
    for (b, link) in model.links.iter().enumerate() {
        let Some((r_b, p_b)) = pose[b] else { continue };
        let com = add(p_b, mul_vec(&r_b, link.com));
        let inertia = rotate_tensor(&r_b, &link.inertia);
        // Linear and angular Jacobian columns of this link's centre of mass.
        let columns: Vec<(usize, [f64; 3], [f64; 3])> = path[b]
            .iter()
            .map(|&j| match model.joints[j].kind {
                JointKind::Revolute => (
                    j,
                    cross(axis_world[j], sub(com, origin_world[j])),
                    axis_world[j],
                ),
                JointKind::Prismatic => (j, axis_world[j], [0.0; 3]),
            })
            .collect();
        for &(i, vi, wi) in &columns {
            let iw = mul_vec(&inertia, wi);
            for &(k, vk, wk) in &columns {
                m[i][k] += link.mass * dot(vi, vk) + dot(iw, wk);
            }
        }
    }
    for (j, joint) in model.joints.iter().enumerate() {
        m[j][j] += joint.armature;
    }
    m
}

/// The pivots D of M = L D Lᵀ, and L.
fn ldlt(m: &[Vec<f64>]) -> (Vec<Vec<f64>>, Vec<f64>) {
    let n = m.len();
    let mut l = vec![vec![0.0; n]; n];
    let mut d = vec![0.0; n];
    for j in 0..n {
        d[j] = m[j][j] - (0..j).map(|k| l[j][k] * l[j][k] * d[k]).sum::<f64>();
        l[j][j] = 1.0;
        for i in j + 1..n {
            let v = m[i][j] - (0..j).map(|k| l[i][k] * l[j][k] * d[k]).sum::<f64>();
            // A zero pivot is reported below; the factorisation just continues past it.
            l[i][j] = if d[j] > 0.0 { v / d[j] } else { 0.0 };
        }
    }
    (l, d)
}

/// The first joint whose pivot of M is negligible at every one of three generic
/// configurations, if any.
pub(crate) fn singular_joint(model: &Model) -> Option<Singular> {
    let n = model.joints.len();
    // Generic angles (and prismatic offsets, in m), none a multiple of a quarter turn.
    let configurations: Vec<Vec<f64>> = (0..3)
        .map(|c| {
            (0..n)
                .map(|j| 0.37 + 0.61 * c as f64 + 0.23 * j as f64 * (c as f64 + 1.0))
                .collect()
        })
        .collect();
    let mut first: Option<Singular> = None;
    let mut all_singular = true;
    for q in &configurations {
        let m = mass_matrix(model, q);
        let largest = (0..n).map(|j| m[j][j]).fold(0.0_f64, f64::max);
        let (l, d) = ldlt(&m);
        let found = (0..n).find_map(|j| {
            let own = m[j][j];
            let scale = if own > RATIO * largest { own } else { largest };
            let negligible = !(d[j] > RATIO * scale) || !(largest >= f64::MIN_POSITIVE);
            if !negligible {
                return None;
            }
            Some(
                if !(own > RATIO * largest) || !(largest >= f64::MIN_POSITIVE) {
                    Singular::NoMass { joint: j }
                } else {
                    let with: Vec<usize> = (0..j).filter(|&k| l[j][k].abs() > 1e-6).collect();
                    Singular::Dependent { joint: j, with }
                },
            )
        });
        match found {
            Some(s) => {
                if first.is_none() {
                    first = Some(s);
                }
            }
            None => all_singular = false,
        }
    }
    if all_singular {
        first
    } else {
        None
    }
}
