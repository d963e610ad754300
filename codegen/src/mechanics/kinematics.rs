//! Forward kinematics in the trig atoms: link poses as rotation matrices and positions.

use crate::expr::{Angle, ExprId, ExprPool, Symbol};
use crate::model::rotation::{rpy_matrix, snap};
use crate::model::{JointKind, Model};

/// A symbolic 3-vector.
pub type Vec3 = [ExprId; 3];
/// A symbolic 3×3 matrix, `[row][column]`.
pub type Mat3 = [[ExprId; 3]; 3];

/// A pose: maps link coordinates to base coordinates, `p_base = rotation · p_link + origin`.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Rotation from link to base axes.
    pub rotation: Mat3,
    /// Position of the link origin in the base frame (m).
    pub origin: Vec3,
}

impl Frame {
    /// `rotation · point + origin` for a numeric point in link coordinates.
    pub fn transform_point(&self, pool: &mut ExprPool, point: [f64; 3]) -> Vec3 {
        let p = point.map(|v| pool.constant(v));
        let rp = mat_vec(pool, &self.rotation, &p);
        [0, 1, 2].map(|i| pool.add(rp[i], self.origin[i]))
    }
}

/// The world pose of every link and the world axis of every joint.
#[derive(Clone, Debug)]
pub struct Kinematics {
    /// Pose of each link frame, indexed like `Model::links`.
    pub link_frames: Vec<Frame>,
    /// Unit axis of each joint in the base frame, indexed like `Model::joints`.
    pub joint_axes: Vec<Vec3>,
}

impl Kinematics {
    /// Builds every link pose from the joint origins and axes (URDF conventions).
    pub fn build(pool: &mut ExprPool, model: &Model) -> Kinematics {
        let identity = identity(pool);
        let zero = [pool.zero(); 3];
        let mut frames: Vec<Option<Frame>> = vec![None; model.links.len()];
        let mut axes: Vec<Vec3> = vec![zero; model.joints.len()];
        frames[model.root_link] = Some(Frame {
            rotation: identity,
            origin: zero,
        });
        // For links whose rotation ends in a revolute joint: the rotation before it, the
        // axis and the angle, so a following joint about the same axis adds its angle
        // (R(u, a)·R(u, b) = R(u, a + b)) instead of multiplying matrices.
        let mut runs: Vec<Option<(Mat3, [f64; 3], Angle)>> = vec![None; model.links.len()];
        // Joints in base-to-tip order: every chain lists ancestors first.
        let mut order: Vec<usize> = Vec::new();
        for l in 0..model.links.len() {
            for j in model.chain_to(l) {
                if !order.contains(&j) {
                    order.push(j);
                }
            }
        }
        for j in order {
            let joint = &model.joints[j];
            let parent = frames[joint.parent].clone().expect("parent before child");
            let fixed = constant_matrix(pool, rpy_matrix(joint.rpy));
            let placed = mat_mul(pool, &parent.rotation, &fixed);
            let xyz = parent.transform_point(pool, joint.xyz);
            let axis_local = joint.axis.map(|a| pool.constant(a));
            axes[j] = mat_vec(pool, &placed, &axis_local);
            let frame = match joint.kind {
                JointKind::Revolute => {
                    let untwisted = joint.rpy.iter().all(|&a| a == 0.0);
                    let (pre, angle) = match runs[joint.parent] {
                        Some((pre, axis, angle)) if untwisted && same_axis(axis, joint.axis) => {
                            (pre, angle.plus(Angle::joint(j)))
                        }
                        _ => (placed, Angle::joint(j)),
                    };
                    runs[joint.child] = Some((pre, joint.axis, angle));
                    let r = axis_rotation(pool, joint.axis, angle);
                    Frame {
                        rotation: mat_mul(pool, &pre, &r),
                        origin: xyz,
                    }
                }
                JointKind::Prismatic => {
                    let q = pool.symbol(Symbol::q(j));
                    let origin = [0, 1, 2].map(|i| {
                        let shift = pool.mul(axes[j][i], q);
                        pool.add(xyz[i], shift)
                    });
                    Frame {
                        rotation: placed,
                        origin,
                    }
                }
            };
            frames[joint.child] = Some(frame);
        }
        Kinematics {
            link_frames: frames
                .into_iter()
                .map(|f| f.expect("every link is reached"))
                .collect(),
            joint_axes: axes,
        }
    }

    /// The centre of mass of a link in the base frame.
    pub fn com_position(&self, pool: &mut ExprPool, model: &Model, link: usize) -> Vec3 {
        self.link_frames[link].transform_point(pool, model.links[link].com)
    }
}

fn identity(pool: &mut ExprPool) -> Mat3 {
    let (z, o) = (pool.zero(), pool.one());
    [[o, z, z], [z, o, z], [z, z, o]]
}

fn constant_matrix(pool: &mut ExprPool, m: [[f64; 3]; 3]) -> Mat3 {
    m.map(|row| row.map(|v| pool.constant(v)))
}

fn same_axis(a: [f64; 3], b: [f64; 3]) -> bool {
    a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-12)
}

/// Rodrigues' rotation about a unit axis u by an angle (sum), in the trig atoms:
/// `R = u uᵀ + cos θ (I − u uᵀ) + sin θ [u]×`.
fn axis_rotation(pool: &mut ExprPool, u: [f64; 3], angle: Angle) -> Mat3 {
    let s = pool.sin_angle(angle);
    let c = pool.cos_angle(angle);
    let cross = [[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]];
    let mut out = identity(pool);
    for i in 0..3 {
        for j in 0..3 {
            let uu = snap(u[i] * u[j]);
            let delta = if i == j { 1.0 } else { 0.0 };
            out[i][j] = pool.linear_combination([(snap(delta - uu), c), (cross[i][j], s)], uu);
        }
    }
    out
}

/// Matrix product.
pub fn mat_mul(pool: &mut ExprPool, a: &Mat3, b: &Mat3) -> Mat3 {
    let mut out = *a;
    for i in 0..3 {
        for j in 0..3 {
            let col = [b[0][j], b[1][j], b[2][j]];
            out[i][j] = pool.dot(&a[i], &col);
        }
    }
    out
}

/// Matrix–vector product.
pub fn mat_vec(pool: &mut ExprPool, a: &Mat3, v: &Vec3) -> Vec3 {
    [0, 1, 2].map(|i| pool.dot(&a[i], v))
}

/// Transpose.
pub fn transpose(a: &Mat3) -> Mat3 {
    [0, 1, 2].map(|i| [a[0][i], a[1][i], a[2][i]])
}
