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

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

    /// π/2 as the UR5's URDF writes it, 4.9e-12 short: what snapping is for.
    #[allow(clippy::approx_constant)]
    const FEW_DIGITS_QUARTER: f64 = 1.57079632679;

    /// The rotation mechanics gives the child of a joint at q = 0 (axis z, so the joint's own
    /// turn is the identity).
    fn mechanics_rotation(rpy: [f64; 3]) -> [[f64; 3]; 3] {
        let text = format!(
            r#"(name: "m", gravity: (0.0, 0.0, -9.81), links: [(name: "a"), (name: "b", mass: 1.0, com: (0.1, 0.2, 0.3))],
               joints: [(name: "j", parent: "a", child: "b", origin: (rpy: ({:?}, {:?}, {:?})), axis: (0.0, 0.0, 1.0))],
               end_effector: (link: "b"))"#,
            rpy[0], rpy[1], rpy[2]
        );
        let model = Model::parse(&text, "m.ron").expect("a valid model");
        let mut pool = ExprPool::new();
        let kinematics = Kinematics::build(&mut pool, &model);
        kinematics.link_frames[1]
            .rotation
            .map(|row| row.map(|e| pool.eval(e, &|_| 0.0)))
    }

    #[test]
    fn the_snapped_matrix_is_the_one_mechanics_builds() {
        let close = |a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]| {
            (0..3).all(|i| (0..3).all(|j| (a[i][j] - b[i][j]).abs() <= 1e-15))
        };
        for rpy in [
            [0.0, 0.0, 0.0],
            [0.3, -1.2, 2.5],
            [0.0, FEW_DIGITS_QUARTER, 0.0],
            [-FRAC_PI_2, 0.0, FRAC_PI_4],
            [PI, FRAC_PI_2, -PI],
        ] {
            assert!(
                close(&rpy_matrix(rpy), &mechanics_rotation(rpy)),
                "{rpy:?}: {:?} vs {:?}",
                rpy_matrix(rpy),
                mechanics_rotation(rpy)
            );
        }
        // Snapped entries are exact in both.
        assert_eq!(
            mechanics_rotation([0.0, FEW_DIGITS_QUARTER, 0.0]),
            rpy_matrix([0.0, FEW_DIGITS_QUARTER, 0.0])
        );
    }
}
