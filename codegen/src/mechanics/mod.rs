//! Symbolic rigid-body mechanics: kinematics, energies, the equations of motion.
//!
//! From a validated [`Model`] this builds, in one [`ExprPool`]: the world pose of every link,
//! the centre-of-mass Jacobians, the mass matrix M(q) = Σ mᵢJvᵢᵀJvᵢ + JωᵢᵀRᵢIᵢRᵢᵀJωᵢ (+
//! armature), the potential V(q) and gravity G = ∂V/∂q, the Coriolis matrix from the
//! Christoffel symbols of M (so that Ṁ − 2C is skew-symmetric by construction), C(q,q̇)q̇, the
//! kinetic energy T = ½q̇ᵀMq̇, the Lagrangian, viscous friction and the inverse dynamics.
//!
//! Mechanics knows nothing about output languages; it only builds expressions.

mod kinematics;
pub mod recursive;

use crate::expr::{ExprId, ExprPool, Normalizer, Symbol};
use crate::model::Model;

pub use kinematics::{Frame, Kinematics};

/// How a set of equations of motion was derived.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Form {
    /// Energies expanded into trig polynomials in normal form, M from the COM Jacobians, C
    /// from the Christoffel symbols: the fewest operations on small arms, growing about
    /// threefold per joint with general axes.
    Lagrangian,
    /// Recursive Newton–Euler and composite rigid bodies ([`recursive`]), never expanded:
    /// linear in the joint count (M quadratic).
    Recursive,
}

impl Form {
    /// The lowercase name used by the CLI, the macro and model files.
    pub fn name(self) -> &'static str {
        match self {
            Form::Lagrangian => "lagrangian",
            Form::Recursive => "recursive",
        }
    }
}

/// Which forms to derive and emit: the cheaper per function, or one forced.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FormChoice {
    /// Both forms (the Lagrangian one while it stays within [`LAGRANGIAN_BUDGET`]); each
    /// function takes the cheaper.
    #[default]
    Auto,
    /// Only this form (the Lagrangian form still stops at its budget).
    Only(Form),
}

impl From<crate::model::Derivation> for FormChoice {
    /// The forms a model's `derivation` field asks for.
    fn from(d: crate::model::Derivation) -> Self {
        match d {
            crate::model::Derivation::Auto => FormChoice::Auto,
            crate::model::Derivation::Lagrangian => FormChoice::Only(Form::Lagrangian),
            crate::model::Derivation::Recursive => FormChoice::Only(Form::Recursive),
        }
    }
}

/// The Lagrangian form stops when its normaliser has produced (or multiplied out) this many
/// monomials in total. The paper's arm needs about 900, the UR5 about 30 thousand (both
/// measured with `armgen stats MODEL --json`, key `lagrangian_monomials`); a 7-joint arm with
/// general axes (the Panda) would need tens of millions, seconds and hundreds of MB, where the
/// recursive form takes milliseconds.
pub const LAGRANGIAN_BUDGET: usize = 45_000;

/// The equations of motion of a model, as expressions in a pool.
///
/// Layouts: matrices are `Vec` of rows, indexed `[row][column]` by joint; vectors are indexed
/// by joint. In the Lagrangian form, the polynomial quantities (M, C, G, T, V) are in the
/// pool's normal form; in the recursive form nothing is expanded.
#[derive(Clone, Debug)]
pub struct Dynamics {
    /// How these expressions were derived.
    pub form: Form,
    /// Degrees of freedom N.
    pub dof: usize,
    /// M(q), N × N, symmetric (kg·m², kg).
    pub mass_matrix: Vec<Vec<ExprId>>,
    /// C(q, q̇) with C_ij = Σ_k Γ_ijk q̇_k, Γ the Christoffel symbols of the first kind.
    pub coriolis_matrix: Vec<Vec<ExprId>>,
    /// C(q, q̇)q̇, the Coriolis and centrifugal generalised forces.
    pub coriolis: Vec<ExprId>,
    /// G(q) = ∂V/∂q.
    pub gravity: Vec<ExprId>,
    /// Viscous friction forces b_i q̇_i.
    pub friction: Vec<ExprId>,
    /// h(q, q̇) = C q̇ + G + friction: the inverse dynamics at q̈ = 0.
    pub nonlinear_effects: Vec<ExprId>,
    /// T = ½ q̇ᵀ M q̇ (J).
    pub kinetic_energy: ExprId,
    /// V(q) = −Σ mᵢ g·p_com,i (J); zero at the base's origin.
    pub potential_energy: ExprId,
    /// L = T − V (J).
    pub lagrangian: ExprId,
    /// τ = M q̈ + C q̇ + G + friction.
    pub inverse_dynamics: Vec<ExprId>,
    /// End-effector position in the base frame (m).
    pub end_effector: [ExprId; 3],
    /// The position Jacobian ∂p_ee/∂q, 3 × N.
    pub end_effector_jacobian: Vec<Vec<ExprId>>,
    /// ∂G/∂q, `[row][column]` = ∂G_row/∂q_column.
    pub gravity_jacobian: Vec<Vec<ExprId>>,
    /// ∂(C q̇)/∂q, `[row][column]`.
    pub coriolis_jacobian_q: Vec<Vec<ExprId>>,
    /// ∂(C q̇)/∂q̇, `[row][column]`.
    pub coriolis_jacobian_qd: Vec<Vec<ExprId>>,
    /// ∂τ/∂q of the inverse dynamics (in terms of q, q̇, q̈), `[row][column]`.
    pub inverse_dynamics_jacobian_q: Vec<Vec<ExprId>>,
    /// ∂τ/∂q̇ of the inverse dynamics, friction included, `[row][column]`.
    pub inverse_dynamics_jacobian_qd: Vec<Vec<ExprId>>,
    /// Recursive form only: forward dynamics by the articulated-body algorithm, as
    /// (q̈(q, q̇, τ), the articulated inertias D_i about each joint axis, which must be
    /// positive). The function set emits it or the LDLᵀ solve of M, whichever is cheaper.
    pub articulated: Option<(Vec<ExprId>, Vec<ExprId>)>,
}

/// A model's derivation: the pool that owns every expression and the results.
pub struct Derivation {
    /// The expression arena.
    pub pool: ExprPool,
    /// The normaliser whose memo belongs to `pool`.
    pub normalizer: Normalizer,
    /// The kinematics the dynamics were built from.
    pub kinematics: Kinematics,
    /// The equations of motion in the form that readers of one set should see: the
    /// Lagrangian form when it was derived, else the recursive one.
    pub dynamics: Dynamics,
    /// The other form, when both were derived (always the recursive one).
    pub alternative: Option<Dynamics>,
    /// Why the Lagrangian form is missing, when it was wanted but stopped at its budget.
    pub stopped: Option<String>,
}

impl Derivation {
    /// Every derived form, the Lagrangian one first.
    pub fn forms(&self) -> impl Iterator<Item = &Dynamics> {
        std::iter::once(&self.dynamics).chain(self.alternative.as_ref())
    }
}

/// Derives the equations of motion of a model in both forms (see [`FormChoice::Auto`]).
pub fn derive(model: &Model) -> Derivation {
    derive_with(model, FormChoice::Auto)
}

/// Derives the equations of motion in the forms `choice` asks for.
pub fn derive_with(model: &Model, choice: FormChoice) -> Derivation {
    let mut pool = ExprPool::new();
    let mut norm = Normalizer::with_budget(LAGRANGIAN_BUDGET);
    let kin = Kinematics::build(&mut pool, model);
    let want_lagrangian = choice != FormChoice::Only(Form::Recursive);
    let want_recursive = choice != FormChoice::Only(Form::Lagrangian);
    let (lagrangian, stopped) = if want_lagrangian {
        match derive_lagrangian(&mut pool, &mut norm, model, &kin) {
            Some(d) => (Some(d), None),
            None => (
                None,
                Some(format!(
                    "the Lagrangian form stopped after {LAGRANGIAN_BUDGET} monomials (its expansion grows about threefold per joint); the recursive form is used"
                )),
            ),
        }
    } else {
        (None, None)
    };
    // The recursive form is always available: a forced Lagrangian form that ran out of
    // budget falls back to it.
    let recursive =
        (want_recursive || lagrangian.is_none()).then(|| recursive::derive(&mut pool, model, &kin));
    let (dynamics, alternative) = match (lagrangian, recursive) {
        (Some(l), r) => (l, r),
        (None, Some(r)) => (r, None),
        (None, None) => unreachable!("the recursive form is derived when the Lagrangian is not"),
    };
    Derivation {
        pool,
        normalizer: norm,
        kinematics: kin,
        dynamics,
        alternative,
        stopped,
    }
}

/// V(q) = −Σ mᵢ g·p_com,i (J), zero at the base's origin (not normalised).
fn potential_energy(pool: &mut ExprPool, model: &Model, kin: &Kinematics) -> ExprId {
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

/// T = ½ q̇ᵀ M q̇ (J), not normalised.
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
fn friction(pool: &mut ExprPool, model: &Model, qd: &[ExprId]) -> Vec<ExprId> {
    model
        .joints
        .iter()
        .zip(qd)
        .map(|(j, &v)| pool.scale(j.friction, v))
        .collect()
}

/// `[row][column]` = ∂f_row/∂x_column for x = `by(0)`, …, `by(n − 1)`, each entry passed
/// through `finish` (the Lagrangian form normalises, the recursive one keeps the DAG).
fn jacobian(
    pool: &mut ExprPool,
    f: &[ExprId],
    n: usize,
    by: fn(usize) -> Symbol,
    finish: &mut dyn FnMut(&mut ExprPool, ExprId) -> ExprId,
) -> Vec<Vec<ExprId>> {
    f.iter()
        .map(|&fi| {
            (0..n)
                .map(|k| {
                    let d = pool.diff(fi, by(k));
                    finish(pool, d)
                })
                .collect()
        })
        .collect()
}

/// The Lagrangian form, or `None` when the normaliser's budget ran out.
fn derive_lagrangian(
    pool: &mut ExprPool,
    norm: &mut Normalizer,
    model: &Model,
    kin: &Kinematics,
) -> Option<Dynamics> {
    let n = model.dof();

    // Mass matrix.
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
                if chain.contains(&k) && model.joints[k].kind == crate::model::JointKind::Revolute {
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

    if norm.exhausted() {
        return None;
    }

    // Potential energy and gravity.
    let v = potential_energy(pool, model, kin);
    let v = norm.normalize(pool, v);
    let gravity: Vec<ExprId> = (0..n)
        .map(|k| {
            let d = pool.diff(v, Symbol::q(k));
            norm.normalize(pool, d)
        })
        .collect();

    // Christoffel symbols: Γ_ijk = ½ (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i).
    let qd: Vec<ExprId> = (0..n).map(|k| pool.symbol(Symbol::qd(k))).collect();
    let dm: Vec<Vec<Vec<ExprId>>> = (0..n)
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
        .collect();
    if norm.exhausted() {
        return None;
    }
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

    // Energies.
    let t = kinetic_energy(pool, &m, &qd);
    let kinetic_energy = norm.normalize(pool, t);
    let lagrangian = pool.sub(kinetic_energy, v);

    // Friction and inverse dynamics.
    let friction = friction(pool, model, &qd);
    let qdd: Vec<ExprId> = (0..n).map(|k| pool.symbol(Symbol::qdd(k))).collect();
    let inverse_dynamics: Vec<ExprId> = (0..n)
        .map(|i| {
            let mq = pool.dot(&m[i], &qdd);
            pool.sum([mq, coriolis[i], gravity[i], friction[i]])
        })
        .collect();

    // End effector.
    let (ee_link, point) = model.end_effector;
    let frame = kin.link_frames[ee_link].clone();
    let ee = frame.transform_point(pool, point);
    let end_effector = ee.map(|e| norm.normalize(pool, e));
    let mut normalise = |pool: &mut ExprPool, d: ExprId| norm.normalize(pool, d);
    let end_effector_jacobian = jacobian(pool, &end_effector, n, Symbol::q, &mut normalise);
    let gravity_jacobian = jacobian(pool, &gravity, n, Symbol::q, &mut normalise);
    let coriolis_jacobian_q = jacobian(pool, &coriolis, n, Symbol::q, &mut normalise);
    let coriolis_jacobian_qd = jacobian(pool, &coriolis, n, Symbol::qd, &mut normalise);
    // ∂τ/∂q_k = ∂M/∂q_k q̈ + ∂(Cq̇)/∂q_k + ∂G/∂q_k; ∂τ/∂q̇_k = ∂(Cq̇)/∂q̇_k + b_k e_k.
    let inverse_dynamics_jacobian_q: Vec<Vec<ExprId>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|k| {
                    let dm_qdd =
                        pool.dot(&dm[i].iter().map(|row| row[k]).collect::<Vec<_>>(), &qdd);
                    pool.sum([dm_qdd, coriolis_jacobian_q[i][k], gravity_jacobian[i][k]])
                })
                .collect()
        })
        .collect();
    let inverse_dynamics_jacobian_qd: Vec<Vec<ExprId>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|k| {
                    let b = if i == k {
                        model.joints[k].friction
                    } else {
                        0.0
                    };
                    pool.linear_combination([(1.0, coriolis_jacobian_qd[i][k])], b)
                })
                .collect()
        })
        .collect();
    if norm.exhausted() {
        return None;
    }
    let nonlinear_effects: Vec<ExprId> = (0..n)
        .map(|i| pool.sum([coriolis[i], gravity[i], friction[i]]))
        .collect();
    Some(Dynamics {
        form: Form::Lagrangian,
        dof: n,
        mass_matrix: m,
        coriolis_matrix,
        coriolis,
        gravity,
        friction,
        nonlinear_effects,
        kinetic_energy,
        potential_energy: v,
        lagrangian,
        inverse_dynamics,
        end_effector,
        end_effector_jacobian,
        gravity_jacobian,
        coriolis_jacobian_q,
        coriolis_jacobian_qd,
        inverse_dynamics_jacobian_q,
        inverse_dynamics_jacobian_qd,
        articulated: None,
    })
}
