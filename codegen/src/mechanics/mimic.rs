//! Mimic joints by projection. The full tree (the mimic joints made independent,
//! `Model::with_mimics_as_joints`) is derived in either form; its coordinates are the affine
//! function q_full = G q + b of the independent ones, with G constant, so
//!
//! - q_full, q̇_full = G q̇ and q̈_full = G q̈ are substituted into every expression,
//! - M = Gᵀ M_full G, C = Gᵀ C_full G, and the forces (C q̇, G, friction, h, τ) are Gᵀ of the
//!   full ones: the principle of virtual work for the constraint q_full = G q + b, which is
//!   exactly the Lagrangian of the full tree with the expression substituted (so the
//!   Lagrangian form and the recursive one agree, and Ṁ − 2C stays skew-symmetric),
//! - the Jacobians follow by the chain rule: ∂f/∂q = Gᵀ (∂f_full/∂q_full) G, and the end
//!   effector's J = J_full G.
//!
//! The articulated-body forward dynamics of the full tree solves a different problem (the
//! mimic joints free), so it is dropped: forward dynamics of a coupled model is the LDLᵀ
//! solve of the projected M in both forms. The trig atoms of a mimic joint become sin and cos
//! calls of its expression (`ExprPool::substitute_many`); the Lagrangian form's entries are
//! normalised again, with those calls as atoms.

use rustc_hash::FxHashMap as HashMap;

use super::{derive_tree, Derivation, Dynamics, Form, FormChoice, Frame, Kinematics};
use crate::expr::{ExprId, ExprPool, Normalizer, Symbol};
use crate::model::Model;

/// The coupled model's derivation: the full tree's, substituted and projected.
pub(super) fn derive_coupled(model: &Model, choice: FormChoice) -> Derivation {
    let full = model.with_mimics_as_joints();
    let mut d = derive_tree(&full, choice);
    let projection = Projection::new(model);
    let mut roots = Vec::new();
    for dy in d.forms() {
        collect(dy, &mut roots);
    }
    for frame in &d.kinematics.link_frames {
        roots.extend(frame.rotation.iter().flatten());
        roots.extend(frame.origin);
    }
    roots.extend(d.kinematics.joint_axes.iter().flatten());
    let map = projection.substitution(&mut d.pool);
    let new = d.pool.substitute_many(&roots, &map);
    let sub: HashMap<ExprId, ExprId> = roots.iter().copied().zip(new).collect();
    let s = |e: &ExprId| sub[e];
    let pool = &mut d.pool;
    let norm = &mut d.normalizer;
    d.dynamics = projection.dynamics(pool, norm, &d.dynamics, &s);
    if d.dynamics.form == Form::Lagrangian && norm.exhausted() {
        // The projected Lagrangian entries ran out of the normaliser's budget: the recursive
        // form only, as for a tree whose expansion stops.
        let mut r = derive_coupled(model, FormChoice::Only(Form::Recursive));
        r.stopped = Some(format!(
            "the Lagrangian form stopped after {} monomials while projecting the mimic joints; the recursive form is used",
            super::LAGRANGIAN_BUDGET
        ));
        return r;
    }
    d.alternative = d
        .alternative
        .as_ref()
        .map(|a| projection.dynamics(pool, norm, a, &s));
    d.kinematics = Kinematics {
        link_frames: d
            .kinematics
            .link_frames
            .iter()
            .map(|f| Frame {
                rotation: f.rotation.map(|row| row.map(|e| s(&e))),
                origin: f.origin.map(|e| s(&e)),
            })
            .collect(),
        joint_axes: d
            .kinematics
            .joint_axes
            .iter()
            .map(|a| a.map(|e| s(&e)))
            .collect(),
    };
    d
}

/// The regressor of a coupled model: the full tree's (columns: its standard parameters),
/// with q_full = G q + b substituted and each column projected by Gᵀ, as the forces are.
pub(super) fn regressor(pool: &mut ExprPool, model: &Model) -> Vec<Vec<ExprId>> {
    let full = model.with_mimics_as_joints();
    let y = super::regressor::tree_regressor(pool, &full);
    let projection = Projection::new(model);
    let map = projection.substitution(pool);
    let columns = y[0].len();
    let flat: Vec<ExprId> = y.iter().flatten().copied().collect();
    let substituted = pool.substitute_many(&flat, &map);
    let projected: Vec<Vec<ExprId>> = (0..columns)
        .map(|c| {
            let column: Vec<ExprId> = (0..y.len()).map(|r| substituted[r * columns + c]).collect();
            projection.forces(pool, &column)
        })
        .collect();
    (0..model.dof())
        .map(|i| projected.iter().map(|column| column[i]).collect())
        .collect()
}

/// Every expression of a form, in a fixed order.
fn collect(dy: &Dynamics, out: &mut Vec<ExprId>) {
    for m in [
        &dy.mass_matrix,
        &dy.coriolis_matrix,
        &dy.end_effector_jacobian,
        &dy.gravity_jacobian,
        &dy.coriolis_jacobian_q,
        &dy.coriolis_jacobian_qd,
        &dy.inverse_dynamics_jacobian_q,
        &dy.inverse_dynamics_jacobian_qd,
    ] {
        out.extend(m.iter().flatten());
    }
    for v in [
        &dy.coriolis,
        &dy.gravity,
        &dy.friction,
        &dy.coulomb,
        &dy.nonlinear_effects,
        &dy.inverse_dynamics,
    ] {
        out.extend(v);
    }
    out.extend([dy.kinetic_energy, dy.potential_energy, dy.lagrangian]);
    out.extend(dy.end_effector);
}

/// G and b of q_full = G q + b.
struct Projection {
    /// N, the independent joints.
    dof: usize,
    /// `[full joint][joint]`.
    jacobian: Vec<Vec<f64>>,
    /// (full index, leader, multiplier, offset) of each mimic joint.
    mimics: Vec<(usize, usize, f64, f64)>,
}

impl Projection {
    fn new(model: &Model) -> Self {
        let n = model.dof();
        Projection {
            dof: n,
            jacobian: model.coupling_jacobian(),
            mimics: model
                .mimics
                .iter()
                .enumerate()
                .filter_map(|(r, j)| j.mimic.map(|c| (n + r, c.leader, c.multiplier, c.offset)))
                .collect(),
        }
    }

    /// q_m → m q_J + b, q̇_m → m q̇_J, q̈_m → m q̈_J for every mimic joint.
    fn substitution(&self, pool: &mut ExprPool) -> Vec<(Symbol, ExprId)> {
        let mut map = Vec::new();
        for &(m, leader, k, b) in &self.mimics {
            for (by, offset) in [
                (Symbol::q as fn(usize) -> Symbol, b),
                (Symbol::qd, 0.0),
                (Symbol::qdd, 0.0),
            ] {
                let x = pool.symbol(by(leader));
                map.push((by(m), pool.linear_combination([(k, x)], offset)));
            }
        }
        map
    }

    /// Gᵀ v.
    fn forces(&self, pool: &mut ExprPool, v: &[ExprId]) -> Vec<ExprId> {
        (0..self.dof)
            .map(|i| {
                let terms: Vec<(f64, ExprId)> = v
                    .iter()
                    .enumerate()
                    .filter(|(r, _)| self.jacobian[*r][i] != 0.0)
                    .map(|(r, &e)| (self.jacobian[r][i], e))
                    .collect();
                pool.linear_combination(terms, 0.0)
            })
            .collect()
    }

    /// A G (rows kept): each row r of A G is Gᵀ of A's row r.
    fn columns(&self, pool: &mut ExprPool, a: &[Vec<ExprId>]) -> Vec<Vec<ExprId>> {
        a.iter().map(|row| self.forces(pool, row)).collect()
    }

    /// Gᵀ A G.
    fn both(&self, pool: &mut ExprPool, a: &[Vec<ExprId>]) -> Vec<Vec<ExprId>> {
        let ag = self.columns(pool, a);
        let n = self.dof;
        let by_column: Vec<Vec<ExprId>> = (0..n)
            .map(|k| ag.iter().map(|row| row[k]).collect())
            .collect();
        let gtag: Vec<Vec<ExprId>> = by_column.iter().map(|c| self.forces(pool, c)).collect();
        // gtag[k][i] = (Gᵀ A G)[i][k].
        (0..n)
            .map(|i| (0..n).map(|k| gtag[k][i]).collect())
            .collect()
    }

    /// One form projected; `s` maps a full expression to its substituted one.
    fn dynamics(
        &self,
        pool: &mut ExprPool,
        norm: &mut Normalizer,
        full: &Dynamics,
        s: &dyn Fn(&ExprId) -> ExprId,
    ) -> Dynamics {
        let mut out = Finish {
            pool,
            norm,
            lagrangian: full.form == Form::Lagrangian,
            s,
        };
        let coriolis = out.vector(self, &full.coriolis);
        let gravity = out.vector(self, &full.gravity);
        let friction = out.vector(self, &full.friction);
        let coulomb = out.vector(self, &full.coulomb);
        let nonlinear_effects = out.vector(self, &full.nonlinear_effects);
        let inverse_dynamics = out.vector(self, &full.inverse_dynamics);
        let mass_matrix = out.matrix(self, &full.mass_matrix, true);
        let coriolis_matrix = out.matrix(self, &full.coriolis_matrix, true);
        let gravity_jacobian = out.matrix(self, &full.gravity_jacobian, true);
        let coriolis_jacobian_q = out.matrix(self, &full.coriolis_jacobian_q, true);
        let coriolis_jacobian_qd = out.matrix(self, &full.coriolis_jacobian_qd, true);
        let inverse_dynamics_jacobian_q = out.matrix(self, &full.inverse_dynamics_jacobian_q, true);
        let inverse_dynamics_jacobian_qd =
            out.matrix(self, &full.inverse_dynamics_jacobian_qd, true);
        let end_effector_jacobian = out.matrix(self, &full.end_effector_jacobian, false);
        Dynamics {
            form: full.form,
            dof: self.dof,
            mass_matrix,
            coriolis_matrix,
            coriolis,
            gravity,
            friction,
            coulomb,
            nonlinear_effects,
            kinetic_energy: s(&full.kinetic_energy),
            potential_energy: s(&full.potential_energy),
            lagrangian: s(&full.lagrangian),
            inverse_dynamics,
            end_effector: full.end_effector.map(|e| s(&e)),
            end_effector_jacobian,
            gravity_jacobian,
            coriolis_jacobian_q,
            coriolis_jacobian_qd,
            inverse_dynamics_jacobian_q,
            inverse_dynamics_jacobian_qd,
            articulated: None,
        }
    }
}

/// Substitutes, projects and (in the Lagrangian form) normalises the entries of one form.
struct Finish<'a> {
    pool: &'a mut ExprPool,
    norm: &'a mut Normalizer,
    lagrangian: bool,
    s: &'a dyn Fn(&ExprId) -> ExprId,
}

impl Finish<'_> {
    fn simplify(&mut self, e: ExprId) -> ExprId {
        if self.lagrangian {
            self.norm.normalize(self.pool, e)
        } else {
            e
        }
    }

    /// Gᵀ v of the substituted v.
    fn vector(&mut self, p: &Projection, v: &[ExprId]) -> Vec<ExprId> {
        let v: Vec<ExprId> = v.iter().map(self.s).collect();
        let g = p.forces(self.pool, &v);
        g.into_iter().map(|e| self.simplify(e)).collect()
    }

    /// Gᵀ A G (`rows`) or A G of the substituted A.
    fn matrix(&mut self, p: &Projection, a: &[Vec<ExprId>], rows: bool) -> Vec<Vec<ExprId>> {
        let a: Vec<Vec<ExprId>> = a.iter().map(|r| r.iter().map(self.s).collect()).collect();
        let g = if rows {
            p.both(self.pool, &a)
        } else {
            p.columns(self.pool, &a)
        };
        g.into_iter()
            .map(|row| row.into_iter().map(|e| self.simplify(e)).collect())
            .collect()
    }
}
