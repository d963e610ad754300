//! Symbolic rigid-body mechanics: kinematics, energies, the equations of motion.
//!
//! From a validated [`Model`] this builds, in one [`ExprPool`], the world pose of every link
//! (`kinematics.rs`) and the equations of motion in one or both forms: the expanded
//! Lagrangian form (`lagrange.rs`) and the recursive one ([`recursive`]), which share their
//! tail (`tail.rs`: energies, end effector, Jacobians) and fill one [`Dynamics`]. This module
//! owns the shared types and [`derive_with`], which picks the forms.
//!
//! Mechanics knows nothing about output languages; it only builds expressions.

mod kinematics;
mod lagrange;
mod mimic;
pub mod recursive;
pub mod regressor;
mod tail;

use crate::expr::{ExprId, ExprPool, Normalizer};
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
    /// Coulomb friction forces f_i tanh(q̇_i / ε), ε = [`COULOMB_WIDTH`]: a smooth sign, the
    /// one model of Coulomb friction in the inverse dynamics, h, the forward dynamics and so
    /// the simulation plant; the linearisation leaves it out (it has no derivative at rest
    /// worth designing with). Zero for joints without Coulomb friction.
    pub coulomb: Vec<ExprId>,
    /// h(q, q̇) = C q̇ + G + friction + Coulomb friction: the inverse dynamics at q̈ = 0.
    pub nonlinear_effects: Vec<ExprId>,
    /// T = ½ q̇ᵀ M q̇ (J).
    pub kinetic_energy: ExprId,
    /// V(q) = −Σ mᵢ g·p_com,i (J); zero at the base's origin.
    pub potential_energy: ExprId,
    /// L = T − V (J).
    pub lagrangian: ExprId,
    /// τ = M q̈ + C q̇ + G + friction + Coulomb friction.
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
    /// ∂τ/∂q̇ of the inverse dynamics, viscous friction included, Coulomb friction not
    /// (see [`Dynamics::coulomb`]), `[row][column]`.
    pub inverse_dynamics_jacobian_qd: Vec<Vec<ExprId>>,
    /// Recursive form only: forward dynamics by the articulated-body algorithm, as
    /// (q̈(q, q̇, τ), the articulated inertias D_i about each joint axis, which must be
    /// positive). The function set emits it or the LDLᵀ solve of M, whichever is cheaper.
    pub articulated: Option<(Vec<ExprId>, Vec<ExprId>)>,
}

/// The width ε of the smooth sign tanh(q̇/ε) of Coulomb friction (rad/s or m/s): at
/// |q̇| = 5ε the force is within 1e-4 of its full magnitude f.
pub const COULOMB_WIDTH: f64 = 1e-3;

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

/// Derives the equations of motion in the forms `choice` asks for. A model with mimic
/// joints is derived as its full tree, then projected onto the independent joints (`mimic.rs`).
pub fn derive_with(model: &Model, choice: FormChoice) -> Derivation {
    if model.mimics.is_empty() {
        derive_tree(model, choice)
    } else {
        mimic::derive_coupled(model, choice)
    }
}

/// [`derive_with`] of a model without mimic joints.
fn derive_tree(model: &Model, choice: FormChoice) -> Derivation {
    debug_assert!(model.mimics.is_empty(), "derived as a tree");
    let mut pool = ExprPool::new();
    let mut norm = Normalizer::with_budget(LAGRANGIAN_BUDGET);
    let kin = Kinematics::build(&mut pool, model);
    let want_lagrangian = choice != FormChoice::Only(Form::Recursive);
    let want_recursive = choice != FormChoice::Only(Form::Lagrangian);
    let (lagrangian, stopped) = if want_lagrangian {
        match lagrange::derive(&mut pool, &mut norm, model, &kin) {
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
