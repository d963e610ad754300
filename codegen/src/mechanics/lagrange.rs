//! The Lagrangian form of the equations of motion: M(q) = Σ mᵢJvᵢᵀJvᵢ + JωᵢᵀRᵢIᵢRᵢᵀJωᵢ
//! (+ armature) from the centre-of-mass Jacobians, V(q) and G = ∂V/∂q, the Coriolis matrix
//! from the Christoffel symbols of M (so that Ṁ − 2C is skew-symmetric by construction),
//! C(q, q̇)q̇, friction and the inverse dynamics, every polynomial quantity expanded into the
//! pool's normal form within the normaliser's budget ([`super::LAGRANGIAN_BUDGET`]).
//!
//! The rest (energies, end effector, Jacobians) is the tail both forms share
//! ([`super::tail::finish`]).

use super::kinematics::{self, Kinematics};
use super::tail::{self, Derivatives, Equations, Jacobians};
use super::{Dynamics, Form};
use crate::expr::{ExprId, ExprPool, Normalizer, Symbol};
use crate::model::{JointKind, Model};

/// ∂M_ij/∂q_k, `[i][j][k]`, normalised.
type MassDerivatives = Vec<Vec<Vec<ExprId>>>;

/// The Lagrangian form, or `None` when the normaliser's budget ran out.
pub(super) fn derive(
    pool: &mut ExprPool,
    norm: &mut Normalizer,
    model: &Model,
    kin: &Kinematics,
) -> Option<Dynamics> {
    let n = model.dof();
    let m = mass_matrix(pool, norm, model, kin);
    if norm.exhausted() {
        return None;
    }
    let v = tail::potential_energy(pool, model, kin);
    let v = norm.normalize(pool, v);
    let gravity: Vec<ExprId> = (0..n)
        .map(|k| {
            let d = pool.diff(v, Symbol::q(k));
            norm.normalize(pool, d)
        })
        .collect();
    let qd: Vec<ExprId> = (0..n).map(|k| pool.symbol(Symbol::qd(k))).collect();
    let dm = mass_derivatives(pool, norm, &m);
    if norm.exhausted() {
        return None;
    }
    let coriolis_matrix = christoffel_coriolis(pool, norm, &dm, &qd);
    let coriolis: Vec<ExprId> = (0..n)
        .map(|i| {
            let row = coriolis_matrix[i].clone();
            let d = pool.dot(&row, &qd);
            norm.normalize(pool, d)
        })
        .collect();
    if norm.exhausted() {
        return None;
    }

    let friction = tail::friction(pool, model, &qd);
    let coulomb = tail::coulomb(pool, model, &qd);
    let qdd: Vec<ExprId> = (0..n).map(|k| pool.symbol(Symbol::qdd(k))).collect();
    let inverse_dynamics: Vec<ExprId> = (0..n)
        .map(|i| {
            let mq = pool.dot(&m[i], &qdd);
            pool.sum([mq, coriolis[i], gravity[i], friction[i], coulomb[i]])
        })
        .collect();
    let nonlinear_effects: Vec<ExprId> = (0..n)
        .map(|i| pool.sum([coriolis[i], gravity[i], friction[i], coulomb[i]]))
        .collect();
    let eq = Equations {
        form: Form::Lagrangian,
        mass_matrix: m,
        coriolis_matrix,
        coriolis,
        gravity,
        friction,
        coulomb,
        nonlinear_effects,
        inverse_dynamics,
        potential_energy: Some(v),
        articulated: None,
    };
    let mut normalise = |pool: &mut ExprPool, d: ExprId| norm.normalize(pool, d);
    let dynamics = tail::finish(
        pool,
        model,
        kin,
        eq,
        &mut normalise,
        |pool, eq, jac, simplify| derivatives(pool, model, eq, jac, &dm, &qdd, simplify),
    );
    (!norm.exhausted()).then_some(dynamics)
}

/// M(q) from the COM Jacobians of every link with mass or inertia, plus the armature,
/// normalised (zeros once the budget ran out: check [`Normalizer::exhausted`]).
fn mass_matrix(
    pool: &mut ExprPool,
    norm: &mut Normalizer,
    model: &Model,
    kin: &Kinematics,
) -> Vec<Vec<ExprId>> {
    let n = model.dof();
    let mut m = vec![vec![pool.zero(); n]; n];
    for (l, link) in model.links.iter().enumerate() {
        let has_rotational = link.inertia.iter().flatten().any(|&v| v != 0.0);
        if link.mass == 0.0 && !has_rotational {
            continue;
        }
        let chain = model.chain_to(l);
        let com = kin.com_position(pool, model, l);
        let jv: Vec<[ExprId; 3]> = (0..n)
            .map(|k| com.map(|p| pool.diff(p, Symbol::q(k))))
            .collect();
        let jw: Vec<[ExprId; 3]> = (0..n)
            .map(|k| {
                if chain.contains(&k) && model.joints[k].kind == JointKind::Revolute {
                    kin.joint_axes[k]
                } else {
                    [pool.zero(); 3]
                }
            })
            .collect();
        // World inertia R I Rᵀ.
        let r = kin.link_frames[l].rotation;
        let inertia_world = has_rotational.then(|| {
            let i_local = link.inertia.map(|row| row.map(|v| pool.constant(v)));
            let ri = kinematics::mat_mul(pool, &r, &i_local);
            let rt = kinematics::transpose(&r);
            kinematics::mat_mul(pool, &ri, &rt)
        });
        for i in 0..n {
            for j in i..n {
                let vv = pool.dot(&jv[i], &jv[j]);
                let mut entry = pool.scale(link.mass, vv);
                if let Some(iw) = &inertia_world {
                    let iwj = kinematics::mat_vec(pool, iw, &jw[j]);
                    let ww = pool.dot(&jw[i], &iwj);
                    entry = pool.add(entry, ww);
                }
                m[i][j] = pool.add(m[i][j], entry);
            }
        }
    }
    for i in 0..n {
        let arm = pool.constant(model.joints[i].armature);
        m[i][i] = pool.add(m[i][i], arm);
        for j in i..n {
            m[i][j] = norm.normalize(pool, m[i][j]);
            m[j][i] = m[i][j];
        }
    }
    m
}

/// ∂M_ij/∂q_k for every i, j, k, normalised.
fn mass_derivatives(
    pool: &mut ExprPool,
    norm: &mut Normalizer,
    m: &[Vec<ExprId>],
) -> MassDerivatives {
    let n = m.len();
    (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    (0..n)
                        .map(|k| {
                            let d = pool.diff(m[i][j], Symbol::q(k));
                            norm.normalize(pool, d)
                        })
                        .collect()
                })
                .collect()
        })
        .collect()
}

/// C_ij = Σ_k Γ_ijk q̇_k with the Christoffel symbols
/// Γ_ijk = ½ (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i), normalised.
fn christoffel_coriolis(
    pool: &mut ExprPool,
    norm: &mut Normalizer,
    dm: &MassDerivatives,
    qd: &[ExprId],
) -> Vec<Vec<ExprId>> {
    let n = qd.len();
    let mut coriolis_matrix = vec![vec![pool.zero(); n]; n];
    for i in 0..n {
        for j in 0..n {
            let mut terms = Vec::new();
            for k in 0..n {
                let a = pool.add(dm[i][j][k], dm[i][k][j]);
                let gamma = pool.sub(a, dm[j][k][i]);
                let t = pool.mul(gamma, qd[k]);
                terms.push((0.5, t));
            }
            let cij = pool.linear_combination(terms, 0.0);
            coriolis_matrix[i][j] = norm.normalize(pool, cij);
        }
    }
    coriolis_matrix
}

/// The Lagrangian form's own derivatives: ∂(Cq̇)/∂q̇ normalised,
/// ∂τ/∂q_k = ∂M/∂q_k q̈ + ∂(Cq̇)/∂q_k + ∂G/∂q_k from the ∂M/∂q it already has, and
/// ∂τ/∂q̇_k = ∂(Cq̇)/∂q̇_k + b_k e_k.
fn derivatives(
    pool: &mut ExprPool,
    model: &Model,
    eq: &Equations,
    jac: &Jacobians,
    dm: &MassDerivatives,
    qdd: &[ExprId],
    simplify: tail::Simplify<'_>,
) -> Derivatives {
    let n = model.dof();
    let coriolis_qd = tail::jacobian(pool, &eq.coriolis, n, Symbol::qd, simplify);
    let inverse_dynamics_q: Vec<Vec<ExprId>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|k| {
                    let dm_qdd = pool.dot(&dm[i].iter().map(|row| row[k]).collect::<Vec<_>>(), qdd);
                    pool.sum([dm_qdd, jac.coriolis_q[i][k], jac.gravity[i][k]])
                })
                .collect()
        })
        .collect();
    let inverse_dynamics_qd: Vec<Vec<ExprId>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|k| {
                    let b = if i == k {
                        model.joints[k].friction
                    } else {
                        0.0
                    };
                    pool.linear_combination([(1.0, coriolis_qd[i][k])], b)
                })
                .collect()
        })
        .collect();
    Derivatives {
        coriolis_qd,
        inverse_dynamics_q,
        inverse_dynamics_qd,
    }
}
