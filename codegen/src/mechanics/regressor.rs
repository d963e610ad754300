//! The joint-torque regressor: the inverse dynamics written linearly in the standard
//! parameters, τ = Y(q, q̇, q̈) π.
//!
//! The standard parameters are [`PER_JOINT`] per joint: the moving link's mass m, first
//! moments m·c (x, y, z) and inertia about the link frame's origin in the link frame (xx, xy,
//! yy, xz, yz, zz — Pinocchio's order, tensor entries, not products of inertia), then the
//! joint's viscous friction, Coulomb friction and armature.
//!
//! Column p of Y is the inverse dynamics of the model with every parameter zero but π_p = 1:
//! the recursive Newton–Euler passes of [`super::recursive`] with unit bodies. Its forward
//! pass (velocities, accelerations) does not depend on the parameters, so the pool shares it
//! between the columns, and a unit body's wrench reaches only its own joint and the joints
//! towards the base (exact zeros fold away). The friction columns are q̇_j and the smooth
//! sign tanh(q̇_j / ε) of [`super::COULOMB_WIDTH`], the armature column q̈_j, on row j.

use super::recursive::{axis_to_z, Body, Chain};
use crate::expr::{ExprId, ExprPool, Func, Symbol};
use crate::model::rotation::{mul as mat_mul, mul_vec as mat_vec, transpose};
use crate::model::Model;

/// Standard parameters per joint (see the module documentation).
pub const PER_JOINT: usize = 13;

/// The short names of one joint's [`PER_JOINT`] standard parameters, in order.
pub const PARAMETER_SUFFIXES: [&str; PER_JOINT] = [
    "m", "mx", "my", "mz", "ixx", "ixy", "iyy", "ixz", "iyz", "izz", "fv", "fc", "ia",
];

/// The inertia entries (row, column) of parameters 4..10, in Pinocchio's order.
const INERTIA_ENTRIES: [(usize, usize); 6] = [(0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2)];

/// The model's own standard parameters, [`PER_JOINT`] per joint: the moving link's mass,
/// m·c and the inertia about the link origin (parallel-axis theorem from the COM inertia),
/// in the link frame, then friction, Coulomb friction and armature.
///
/// A model with mimic joints has the parameters of its full tree
/// ([`Model::with_mimics_as_joints`]): a mimic joint's link and friction act through its
/// leader, so they are parameters too.
pub fn standard_parameters(model: &Model) -> Vec<f64> {
    let model = &model.with_mimics_as_joints();
    let mut pi = Vec::with_capacity(PER_JOINT * model.dof());
    for joint in &model.joints {
        let link = &model.links[joint.child];
        let (m, c) = (link.mass, link.com);
        let c2: f64 = c.iter().map(|v| v * v).sum();
        let origin = |r: usize, k: usize| {
            let delta = if r == k { c2 } else { 0.0 };
            link.inertia[r][k] + m * (delta - c[r] * c[k])
        };
        pi.push(m);
        pi.extend(c.map(|v| m * v));
        pi.extend(INERTIA_ENTRIES.map(|(r, k)| origin(r, k)));
        pi.extend([joint.friction, joint.coulomb, joint.armature]);
    }
    pi
}

/// Y(q, q̇, q̈), `[joint][parameter]`, N × [`PER_JOINT`]·N_full (N_full counts the mimic
/// joints too; see [`standard_parameters`]).
pub fn regressor(pool: &mut ExprPool, model: &Model) -> Vec<Vec<ExprId>> {
    if model.mimics.is_empty() {
        tree_regressor(pool, model)
    } else {
        super::mimic::regressor(pool, model)
    }
}

/// [`regressor`] of a model without mimic joints.
pub(super) fn tree_regressor(pool: &mut ExprPool, model: &Model) -> Vec<Vec<ExprId>> {
    debug_assert!(model.mimics.is_empty(), "the regressor of a tree");
    let n = model.dof();
    let chain = Chain::new(pool, model);
    let base = Chain::model_bodies(model);
    let qd: Vec<ExprId> = (0..n).map(|k| pool.symbol(Symbol::qd(k))).collect();
    let qdd: Vec<ExprId> = (0..n).map(|k| pool.symbol(Symbol::qdd(k))).collect();
    let zero = pool.zero();
    let mut y = vec![vec![zero; PER_JOINT * n]; n];
    for j in 0..n {
        let work = axis_to_z(model.joints[j].axis);
        for p in 0..10 {
            let bodies = unit_bodies(&base, j, p, &work);
            let tau = chain
                .with_parameters(bodies)
                .rnea(pool, &qd, &qdd, model.gravity);
            for (row, t) in y.iter_mut().zip(tau) {
                row[PER_JOINT * j + p] = t;
            }
        }
        let x = pool.scale(1.0 / super::COULOMB_WIDTH, qd[j]);
        y[j][PER_JOINT * j + 10] = qd[j];
        y[j][PER_JOINT * j + 11] = pool.call(Func::Tanh, &[x]);
        y[j][PER_JOINT * j + 12] = qdd[j];
    }
    y
}

/// The bodies with every inertial parameter zero but parameter `p` (< 10) of joint `j`'s
/// link, which is one; `work` turns the working frame into the link frame.
fn unit_bodies(base: &[Body], j: usize, p: usize, work: &[[f64; 3]; 3]) -> Vec<Body> {
    let mut bodies: Vec<Body> = base
        .iter()
        .map(|b| Body {
            mass: 0.0,
            h: [0.0; 3],
            inertia: [[0.0; 3]; 3],
            ..b.clone()
        })
        .collect();
    let b = &mut bodies[j];
    match p {
        0 => b.mass = 1.0,
        1..=3 => {
            let mut h = [0.0; 3];
            h[p - 1] = 1.0;
            b.h = mat_vec(&transpose(work), h);
        }
        _ => {
            let (r, c) = INERTIA_ENTRIES[p - 4];
            let mut i = [[0.0; 3]; 3];
            i[r][c] = 1.0;
            i[c][r] = 1.0;
            b.inertia = mat_mul(&mat_mul(&transpose(work), &i), work);
        }
    }
    bodies
}
