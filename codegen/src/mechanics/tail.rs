//! What both forms of the equations of motion derive alike, once each form has its own M,
//! C, G, friction and inverse dynamics: the energies T, V and L, viscous friction, the end
//! effector, and the Jacobians of the end effector, of G and of C q̇ by q.
//!
//! [`finish`] is the one tail of [`super::lagrange::derive`] and [`super::recursive::derive`];
//! the forms differ only in how each entry is simplified (the Lagrangian form normalises, the
//! recursive one keeps its DAG) and in the derivatives they take their own way
//! ([`Derivatives`]). Like all of mechanics, it only builds expressions.

use super::{Dynamics, Form, Kinematics};
use crate::expr::{ExprId, ExprPool, Symbol};
use crate::model::Model;

/// How a form simplifies each entry it builds: the Lagrangian form normalises, the recursive
/// one keeps the DAG as built.
pub(super) type Simplify<'a> = &'a mut dyn FnMut(&mut ExprPool, ExprId) -> ExprId;

/// The equations a form derives its own way, before [`finish`].
pub(super) struct Equations {
    /// Which form these are.
    pub form: Form,
    /// M(q).
    pub mass_matrix: Vec<Vec<ExprId>>,
    /// C(q, q̇).
    pub coriolis_matrix: Vec<Vec<ExprId>>,
    /// C(q, q̇) q̇.
    pub coriolis: Vec<ExprId>,
    /// G(q).
    pub gravity: Vec<ExprId>,
    /// Viscous friction ([`friction`]).
    pub friction: Vec<ExprId>,
    /// Coulomb friction ([`coulomb`]).
    pub coulomb: Vec<ExprId>,
    /// h(q, q̇) = C q̇ + G + friction.
    pub nonlinear_effects: Vec<ExprId>,
    /// τ(q, q̇, q̈).
    pub inverse_dynamics: Vec<ExprId>,
    /// V(q), when the form needed it before the tail (the Lagrangian form differentiates it
    /// for G); otherwise [`finish`] builds it, after T.
    pub potential_energy: Option<ExprId>,
    /// The recursive form's articulated-body forward dynamics (see [`Dynamics::articulated`]).
    pub articulated: Option<(Vec<ExprId>, Vec<ExprId>)>,
}

/// The Jacobians [`finish`] derives alike for both forms, which a form's own
/// [`Derivatives`] may build on.
pub(super) struct Jacobians {
    /// ∂p_ee/∂q, 3 × N.
    pub end_effector: Vec<Vec<ExprId>>,
    /// ∂G/∂q.
    pub gravity: Vec<Vec<ExprId>>,
    /// ∂(C q̇)/∂q.
    pub coriolis_q: Vec<Vec<ExprId>>,
}

/// The derivatives each form takes its own way: ∂(C q̇)/∂q̇ and those of the inverse dynamics.
pub(super) struct Derivatives {
    /// ∂(C q̇)/∂q̇.
    pub coriolis_qd: Vec<Vec<ExprId>>,
    /// ∂τ/∂q.
    pub inverse_dynamics_q: Vec<Vec<ExprId>>,
    /// ∂τ/∂q̇.
    pub inverse_dynamics_qd: Vec<Vec<ExprId>>,
}

/// The common tail of both derivations, in this order (which fixes the ids of the nodes, and
/// so the emitted programs): T = ½ q̇ᵀ M q̇, V (unless the form built it), L = T − V, the
/// end effector, the Jacobians of the end effector, G and C q̇ by q, then the form's own
/// `derivatives`. Every new entry but L goes through `simplify`.
pub(super) fn finish(
    pool: &mut ExprPool,
    model: &Model,
    kin: &Kinematics,
    eq: Equations,
    simplify: Simplify<'_>,
    derivatives: impl FnOnce(&mut ExprPool, &Equations, &Jacobians, Simplify<'_>) -> Derivatives,
) -> Dynamics {
    let n = model.dof();
    let qd: Vec<ExprId> = (0..n).map(|k| pool.symbol(Symbol::qd(k))).collect();
    let t = kinetic_energy(pool, &eq.mass_matrix, &qd);
    let kinetic_energy = simplify(pool, t);
    let potential_energy = match eq.potential_energy {
        Some(v) => v,
        None => {
            let v = potential_energy(pool, model, kin);
            simplify(pool, v)
        }
    };
    let lagrangian = pool.sub(kinetic_energy, potential_energy);

    let (ee_link, point) = model.end_effector;
    let ee = kin.link_frames[ee_link].transform_point(pool, point);
    let end_effector = ee.map(|e| simplify(pool, e));
    let jacobians = Jacobians {
        end_effector: jacobian(pool, &end_effector, n, Symbol::q, simplify),
        gravity: jacobian(pool, &eq.gravity, n, Symbol::q, simplify),
        coriolis_q: jacobian(pool, &eq.coriolis, n, Symbol::q, simplify),
    };
    let own = derivatives(pool, &eq, &jacobians, simplify);
    Dynamics {
        form: eq.form,
        dof: n,
        mass_matrix: eq.mass_matrix,
        coriolis_matrix: eq.coriolis_matrix,
        coriolis: eq.coriolis,
        gravity: eq.gravity,
        friction: eq.friction,
        coulomb: eq.coulomb,
        nonlinear_effects: eq.nonlinear_effects,
        kinetic_energy,
        potential_energy,
        lagrangian,
        inverse_dynamics: eq.inverse_dynamics,
        end_effector,
        end_effector_jacobian: jacobians.end_effector,
        gravity_jacobian: jacobians.gravity,
        coriolis_jacobian_q: jacobians.coriolis_q,
        coriolis_jacobian_qd: own.coriolis_qd,
        inverse_dynamics_jacobian_q: own.inverse_dynamics_q,
        inverse_dynamics_jacobian_qd: own.inverse_dynamics_qd,
        articulated: eq.articulated,
    }
}

/// V(q) = −Σ mᵢ g·p_com,i (J), zero at the base's origin (not simplified).
pub(super) fn potential_energy(pool: &mut ExprPool, model: &Model, kin: &Kinematics) -> ExprId {
    let mut terms = Vec::new();
    for (l, link) in model.links.iter().enumerate() {
        if link.mass == 0.0 {
            continue;
        }
        let com = kin.com_position(pool, model, l);
        for (axis, &g) in model.gravity.iter().enumerate() {
            terms.push((-link.mass * g, com[axis]));
        }
    }
    pool.linear_combination(terms, 0.0)
}

/// T = ½ q̇ᵀ M q̇ (J), not simplified.
fn kinetic_energy(pool: &mut ExprPool, m: &[Vec<ExprId>], qd: &[ExprId]) -> ExprId {
    let mut terms = Vec::new();
    for (i, row) in m.iter().enumerate() {
        for (j, &mij) in row.iter().enumerate() {
            let qq = pool.mul(qd[i], qd[j]);
            let t = pool.mul(mij, qq);
            terms.push((0.5, t));
        }
    }
    pool.linear_combination(terms, 0.0)
}

/// Viscous friction b_i q̇_i per joint.
pub(super) fn friction(pool: &mut ExprPool, model: &Model, qd: &[ExprId]) -> Vec<ExprId> {
    model
        .joints
        .iter()
        .zip(qd)
        .map(|(j, &v)| pool.scale(j.friction, v))
        .collect()
}

/// Coulomb friction f_i tanh(q̇_i / ε) per joint (ε = [`super::COULOMB_WIDTH`]); a joint
/// without it gets zero and no node.
pub(super) fn coulomb(pool: &mut ExprPool, model: &Model, qd: &[ExprId]) -> Vec<ExprId> {
    model
        .joints
        .iter()
        .zip(qd)
        .map(|(j, &v)| {
            if j.coulomb == 0.0 {
                return pool.zero();
            }
            let x = pool.scale(1.0 / super::COULOMB_WIDTH, v);
            let t = pool.call(crate::expr::Func::Tanh, &[x]);
            pool.scale(j.coulomb, t)
        })
        .collect()
}

/// `[row][column]` = ∂f_row/∂x_column for x = `by(0)`, …, `by(n − 1)`, each entry passed
/// through `simplify`.
pub(super) fn jacobian(
    pool: &mut ExprPool,
    f: &[ExprId],
    n: usize,
    by: fn(usize) -> Symbol,
    simplify: Simplify<'_>,
) -> Vec<Vec<ExprId>> {
    f.iter()
        .map(|&fi| {
            (0..n)
                .map(|k| {
                    let d = pool.diff(fi, by(k));
                    simplify(pool, d)
                })
                .collect()
        })
        .collect()
}
