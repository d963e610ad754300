//! The standard function set of a model, lowered: what every emitter prints.

use super::lower::{factor_and_lower, FunctionSpec, GuardSpec, OutputSpec};
use super::OpCounts;
use super::Program;
use crate::expr::{ExprId, ExprPool, SignalKind, Symbol};
use crate::mechanics::{Derivation, Dynamics, Form};
use crate::model::Model;

pub use crate::model::SINGULAR_PIVOT_RATIO;

/// Every lowered function of a model, in a fixed order.
#[derive(Clone, Debug)]
pub struct FunctionSet {
    /// Degrees of freedom.
    pub dof: usize,
    /// The functions, in emission order.
    pub programs: Vec<Program>,
    /// For each dynamics function, the forms it was lowered from and the one kept.
    pub choices: Vec<FormChoiceRecord>,
}

/// How one function's form was chosen.
#[derive(Clone, Debug)]
pub struct FormChoiceRecord {
    /// The function.
    pub function: String,
    /// Each form it was lowered from, with its operation counts.
    pub candidates: Vec<(Form, OpCounts)>,
    /// The form emitted: the lowest [`OpCounts::cost`], the Lagrangian form on a tie.
    pub chosen: Form,
    /// Where a form has several ways to compute the function (forward dynamics by LDLᵀ or
    /// by articulated bodies, the linearisation's M⁻¹ by solves or symmetric): each way
    /// with its counts; the cheapest of a form is that form's candidate.
    pub variants: Vec<(Form, String, OpCounts)>,
}

impl FunctionSet {
    /// The function with a name, if the model has it (every model has the dynamics
    /// functions; `inverse_kinematics` and the controller's only when declared).
    pub fn get(&self, name: &str) -> Option<&Program> {
        self.programs.iter().find(|p| p.name == name)
    }

    /// A listing of every program (deterministic).
    pub fn to_text(&self) -> String {
        self.programs
            .iter()
            .map(Program::to_text)
            .collect::<Vec<_>>()
            .join("\n")
    }
}

/// A matrix of expressions as rows (or a list of columns).
type Rows = Vec<Vec<ExprId>>;

fn flat(m: &[Vec<ExprId>]) -> Vec<ExprId> {
    m.iter().flatten().copied().collect()
}

/// The unrolled LDLᵀ factorisation of a symmetric matrix: M = L D Lᵀ, L unit lower
/// triangular. Structural zeros of M fold away (the paper's M has M12 = M13 = 0).
struct Ldlt {
    l: Vec<Vec<ExprId>>,
    d: Vec<ExprId>,
}

impl Ldlt {
    fn new(pool: &mut ExprPool, m: &[Vec<ExprId>]) -> Self {
        let n = m.len();
        let mut l = vec![vec![pool.zero(); n]; n];
        let mut d = vec![pool.zero(); n];
        for j in 0..n {
            let mut terms = vec![(1.0, m[j][j])];
            for k in 0..j {
                let t = pool.product([(l[j][k], 2), (d[k], 1)]);
                terms.push((-1.0, t));
            }
            d[j] = pool.linear_combination(terms, 0.0);
            for i in j + 1..n {
                let mut terms = vec![(1.0, m[i][j])];
                for k in 0..j {
                    let t = pool.product([(l[i][k], 1), (l[j][k], 1), (d[k], 1)]);
                    terms.push((-1.0, t));
                }
                let num = pool.linear_combination(terms, 0.0);
                l[i][j] = pool.div(num, d[j]);
            }
        }
        Ldlt { l, d }
    }

    /// M⁻¹ = L⁻ᵀ D⁻¹ L⁻¹, symmetric: W = L⁻¹ by forward substitution, then
    /// (M⁻¹)_ij = Σ_{k ≥ max(i, j)} W_ki W_kj / d_k, each entry computed once.
    fn inverse(&self, pool: &mut ExprPool) -> Vec<Vec<ExprId>> {
        let n = self.d.len();
        let mut w = vec![vec![pool.zero(); n]; n];
        for i in 0..n {
            w[i][i] = pool.one();
            for j in (0..i).rev() {
                // W_ij = −Σ_{j ≤ k < i} L_ik W_kj
                let terms: Vec<(f64, ExprId)> = (j..i)
                    .map(|k| (-1.0, pool.mul(self.l[i][k], w[k][j])))
                    .collect();
                w[i][j] = pool.linear_combination(terms, 0.0);
            }
        }
        let mut out = vec![vec![pool.zero(); n]; n];
        for i in 0..n {
            for j in i..n {
                let terms: Vec<ExprId> = (j..n)
                    .map(|k| {
                        let ww = pool.mul(w[k][i], w[k][j]);
                        pool.div(ww, self.d[k])
                    })
                    .collect();
                out[i][j] = pool.sum(terms);
                out[j][i] = out[i][j];
            }
        }
        out
    }

    /// x with M x = b.
    fn solve(&self, pool: &mut ExprPool, b: &[ExprId]) -> Vec<ExprId> {
        let n = b.len();
        let mut y = vec![pool.zero(); n];
        for i in 0..n {
            let mut terms = vec![(1.0, b[i])];
            for k in 0..i {
                let t = pool.mul(self.l[i][k], y[k]);
                terms.push((-1.0, t));
            }
            y[i] = pool.linear_combination(terms, 0.0);
        }
        let mut x = vec![pool.zero(); n];
        for i in (0..n).rev() {
            let z = pool.div(y[i], self.d[i]);
            let mut terms = vec![(1.0, z)];
            for k in i + 1..n {
                let t = pool.mul(self.l[k][i], x[k]);
                terms.push((-1.0, t));
            }
            x[i] = pool.linear_combination(terms, 0.0);
        }
        x
    }
}

fn columns_to_rows(cols: &[Vec<ExprId>]) -> Vec<Vec<ExprId>> {
    let n = cols.first().map_or(0, Vec::len);
    (0..n)
        .map(|i| cols.iter().map(|c| c[i]).collect())
        .collect()
}

/// The status code of inverse kinematics for a target beyond the reach of the arm.
pub const IK_BEYOND_REACH: usize = 1;
/// The status code of inverse kinematics for a target closer to the shoulder than the arm
/// can fold.
pub const IK_TOO_CLOSE: usize = 2;

/// Below this, 1 ∓ cos(elbow) counts as zero: the target is on the boundary of the workspace,
/// where the elbow angle is not differentiable and the arm is singular.
pub const IK_BOUNDARY: f64 = 1e-12;

/// Closed-form inverse kinematics of a yaw–pitch–pitch arm with one inverse-trigonometric call
/// per angle: θ1 = atan2(y, x); with r1 = √(x² + y²), r2 = z − h and
/// D = (r1² + r2² − l2² − l3²)/(2 l2 l3) = cos φ3, φ3 = ±acos D (the branch), s = ±√(1 − D²)
/// and φ2 = atan2(r2 k1 − r1 s, r1 k1 + r2 s) with k1 = l2/l3 + D (the difference of the two
/// angles of the paper's eq. 9 as one atan2, both arguments divided by l3 > 0, which leaves
/// atan2 unchanged and saves two multiplications).
///
/// The guards compare D itself with ±1 (D < 1: not beyond reach, D > −1: not folded too
/// close), two comparisons and no arithmetic; they keep acos and √ in their domains in any
/// precision, since |D| < 1 gives D·D ≤ 1 after rounding (rounding is monotonic). The elbow
/// uses acos rather than atan2(s, D) because it is cheaper where it matters: on the ATmega328P
/// acosf takes 2 490–2 590 cycles and atan2f 2 860–3 010 at the paper's waypoints.
fn inverse_kinematics(pool: &mut ExprPool, g: &crate::model::YawPitchPitch) -> FunctionSpec {
    use crate::expr::Func;
    let p: Vec<ExprId> = (0..3)
        .map(|i| {
            pool.symbol(Symbol {
                kind: SignalKind::Point,
                index: i,
            })
        })
        .collect();
    let yaw = pool.call(Func::Atan2, &[p[1], p[0]]);
    let x2 = pool.powi(p[0], 2);
    let y2 = pool.powi(p[1], 2);
    let r1_sq = pool.add(x2, y2);
    let r1 = pool.call(Func::Sqrt, &[r1_sq]);
    let r2 = pool.linear_combination([(1.0, p[2])], -g.shoulder_height);
    let r2_sq = pool.powi(r2, 2);
    let (l2, l3) = (g.upper_arm, g.forearm);
    let d = pool.linear_combination(
        [
            (1.0 / (2.0 * l2 * l3), r1_sq),
            (1.0 / (2.0 * l2 * l3), r2_sq),
        ],
        -(l2 * l2 + l3 * l3) / (2.0 * l2 * l3),
    );
    let d_sq = pool.powi(d, 2);
    let one_minus = pool.linear_combination([(-1.0, d_sq)], 1.0);
    let root = pool.call(Func::Sqrt, &[one_minus]);
    let sign = if g.branch == crate::model::ElbowBranch::Positive {
        1.0
    } else {
        -1.0
    };
    let s = pool.scale(sign, root);
    let elbow = pool.call(Func::Acos, &[d]);
    let phi3 = pool.scale(sign, elbow);
    let k1 = pool.linear_combination([(1.0, d)], l2 / l3);
    let k2 = s;
    let (a, b) = (pool.mul(r2, k1), pool.mul(r1, k2));
    let num = pool.sub(a, b);
    let (c, e) = (pool.mul(r1, k1), pool.mul(r2, k2));
    let den = pool.add(c, e);
    let phi2 = pool.call(Func::Atan2, &[num, den]);
    let q = vec![
        pool.scale(g.yaw_sign, yaw),
        pool.scale(g.pitch_sign, phi2),
        pool.scale(g.pitch_sign, phi3),
    ];
    FunctionSpec {
        name: "inverse_kinematics".into(),
        doc: format!(
            "Closed-form inverse kinematics: joint angles (rad) that put the end effector at p = [x, y, z] (m), elbow branch {:?} (θ3 {} 0). Fails with code 1 when p is beyond the reach l2 + l3 = {} m from the shoulder, 2 when it is closer than |l2 − l3| = {} m (boundaries included).",
            g.branch,
            if sign > 0.0 { ">" } else { "<" },
            g.reach(),
            g.inner_reach()
        ),
        inputs: vec![SignalKind::Point],
        dof: 3,
        outputs: vec![OutputSpec::vector("inverse_kinematics", q)],
        guards: vec![
            GuardSpec::below(d, 1.0 - IK_BOUNDARY, IK_BEYOND_REACH, format!("the target is beyond the reach of the arm ({} m from the shoulder)", g.reach())),
            GuardSpec::above(d, -1.0 + IK_BOUNDARY, IK_TOO_CLOSE, format!("the target is closer to the shoulder than the arm can fold ({} m)", g.inner_reach())),
        ],
        fallible: true,
        failure: super::FailureKind::Unreachable,
        variant: String::new(),
    }
}

/// The dynamics functions of one form, before lowering.
fn dynamics_specs(model: &Model, pool: &mut ExprPool, dy: &Dynamics) -> Vec<FunctionSpec> {
    use SignalKind::{Qd, Qdd, Tau, Q};
    let n = model.dof();
    let mut specs = Vec::new();
    let spec =
        |name: &str, doc: &str, inputs: Vec<SignalKind>, outputs: Vec<OutputSpec>| FunctionSpec {
            name: name.into(),
            doc: doc.into(),
            inputs,
            dof: n,
            outputs,
            guards: Vec::new(),
            fallible: false,
            failure: super::FailureKind::SingularMassMatrix,
            variant: String::new(),
        };
    specs.push(spec(
        "mass_matrix",
        "Joint-space mass matrix M(q) (kg·m² for revolute rows/columns, kg for prismatic), N×N row-major, symmetric.",
        vec![Q],
        vec![OutputSpec::matrix("mass_matrix", n, n, flat(&dy.mass_matrix))],
    ));
    specs.push(spec(
        "coriolis",
        "Coriolis and centrifugal forces C(q, q̇)·q̇ (N·m or N), length N.",
        vec![Q, Qd],
        vec![OutputSpec::vector("coriolis", dy.coriolis.clone())],
    ));
    specs.push(spec(
        "coriolis_matrix",
        "Coriolis matrix C(q, q̇) from the Christoffel symbols of M (so Ṁ − 2C is skew-symmetric), N×N row-major.",
        vec![Q, Qd],
        vec![OutputSpec::matrix("coriolis_matrix", n, n, flat(&dy.coriolis_matrix))],
    ));
    specs.push(spec(
        "gravity",
        "Gravity forces G(q) = ∂V/∂q (N·m or N), length N.",
        vec![Q],
        vec![OutputSpec::vector("gravity", dy.gravity.clone())],
    ));
    specs.push(spec(
        "kinetic_energy",
        "Kinetic energy T = ½ q̇ᵀ M(q) q̇ (J).",
        vec![Q, Qd],
        vec![OutputSpec::scalar("kinetic_energy", dy.kinetic_energy)],
    ));
    specs.push(spec(
        "potential_energy",
        "Gravitational potential energy V(q) (J), zero with every centre of mass at the base origin's height.",
        vec![Q],
        vec![OutputSpec::scalar("potential_energy", dy.potential_energy)],
    ));
    specs.push(spec(
        "lagrangian",
        "Lagrangian L = T − V (J).",
        vec![Q, Qd],
        vec![OutputSpec::scalar("lagrangian", dy.lagrangian)],
    ));
    specs.push(spec(
        "mass_coriolis_gravity",
        "M(q), C(q, q̇)·q̇ and G(q) in one call, sharing the trigonometry and the common subexpressions (cheaper than three calls, e.g. on a microcontroller where a sin/cos costs a dozen multiplies).",
        vec![Q, Qd],
        vec![OutputSpec::matrix("M", n, n, flat(&dy.mass_matrix)), OutputSpec::vector("c", dy.coriolis.clone()), OutputSpec::vector("g", dy.gravity.clone())],
    ));
    let bias = dy.nonlinear_effects.clone();
    specs.push(spec(
        "nonlinear_effects",
        "Nonlinear effects h(q, q̇) = C(q, q̇) q̇ + G(q) + friction (N·m or N), length N: the inverse dynamics at q̈ = 0.",
        vec![Q, Qd],
        vec![OutputSpec::vector("nonlinear_effects", bias)],
    ));
    specs.push(spec(
        "inverse_dynamics",
        "Inverse dynamics τ = M(q) q̈ + C(q, q̇) q̇ + G(q) + friction (N·m or N), length N.",
        vec![Q, Qd, Qdd],
        vec![OutputSpec::vector(
            "inverse_dynamics",
            dy.inverse_dynamics.clone(),
        )],
    ));

    // Forward dynamics q̈ = M⁻¹ (τ − C q̇ − G − friction), guarded by the LDLᵀ pivots.
    let tau: Vec<ExprId> = (0..n).map(|i| pool.symbol(Symbol::tau(i))).collect();
    let rhs: Vec<ExprId> = (0..n)
        .map(|i| pool.linear_combination([(1.0, tau[i]), (-1.0, dy.nonlinear_effects[i])], 0.0))
        .collect();
    let ldlt = Ldlt::new(pool, &dy.mass_matrix);
    let qdd = ldlt.solve(pool, &rhs);
    let zero_q = vec![0.0; n];
    let diag: Vec<f64> = (0..n)
        .map(|i| {
            pool.eval(dy.mass_matrix[i][i], &|s: Symbol| {
                if s.kind == Q {
                    zero_q[s.index as usize]
                } else {
                    0.0
                }
            })
        })
        .collect();
    let fallback = diag
        .iter()
        .copied()
        .fold(0.0_f64, f64::max)
        .max(f64::MIN_POSITIVE);
    // A pivot below SINGULAR_PIVOT_RATIO of the joint's inertia at q = 0 means M is singular.
    let pivot_guards = |pool: &ExprPool,
                        pivots: &[ExprId],
                        what: &dyn Fn(usize) -> String|
     -> Vec<GuardSpec> {
        pivots
                .iter()
                .enumerate()
                .filter(|(_, &p)| pool.as_const(p).is_none())
                .map(|(j, &p)| {
                    let scale = if diag[j] > 0.0 { diag[j] } else { fallback };
                    GuardSpec::above(p, SINGULAR_PIVOT_RATIO * scale, j + 1, format!("{} is not positive: the mass matrix is singular here; add armature to the joint or avoid this configuration", what(j)))
                })
                .collect()
    };
    let guards = pivot_guards(pool, &ldlt.d, &|j| {
        format!("pivot {} of M(q) (joint `{}`)", j + 1, model.joints[j].name)
    });
    let mut fd = spec(
        "forward_dynamics",
        "Forward dynamics q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − G(q) − friction) by an unrolled LDLᵀ solve, length N. Fails (status 1) when a pivot of M is not positive: M is singular there (e.g. a point-mass arm pointing straight up without armature).",
        vec![Q, Qd, Tau],
        vec![OutputSpec::vector("forward_dynamics", qdd.clone())],
    );
    fd.guards = guards.clone();
    fd.fallible = true;
    fd.variant = "LDLT of M".into();
    specs.push(fd);
    if let Some((qdd_aba, pivots)) = &dy.articulated {
        // The same function by the articulated-body algorithm; the cheaper is kept.
        let mut aba = spec(
            "forward_dynamics",
            "Forward dynamics q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − G(q) − friction) by the articulated-body algorithm, length N. Fails (status 1) when an articulated inertia about a joint axis is not positive: M is singular there (e.g. a point-mass arm pointing straight up without armature).",            vec![Q, Qd, Tau],
            vec![OutputSpec::vector("forward_dynamics", qdd_aba.clone())],
        );
        aba.guards = pivot_guards(pool, pivots, &|j| {
            format!(
                "the articulated inertia about joint `{}` (pivot {})",
                model.joints[j].name,
                j + 1
            )
        });
        aba.fallible = true;
        aba.variant = "articulated bodies".into();
        specs.push(aba);
    }

    specs.push(spec(
        "gravity_jacobian",
        "Gravity Jacobian ∂G/∂q (N·m/rad), N×N row-major: entry (i, k) = ∂G_i/∂q_k.",
        vec![Q],
        vec![OutputSpec::matrix(
            "gravity_jacobian",
            n,
            n,
            flat(&dy.gravity_jacobian),
        )],
    ));
    specs.push(spec(
        "coriolis_jacobians",
        "Jacobians of C(q, q̇)q̇: `dq` = ∂(Cq̇)/∂q and `dqd` = ∂(Cq̇)/∂q̇, each N×N row-major, entry (i, k) = ∂(Cq̇)_i/∂x_k.",
        vec![Q, Qd],
        vec![OutputSpec::matrix("dq", n, n, flat(&dy.coriolis_jacobian_q)), OutputSpec::matrix("dqd", n, n, flat(&dy.coriolis_jacobian_qd))],
    ));

    // Linearisation of ẋ = f(x, u) = [q̇; q̈(q, q̇, u)] at any (x, u):
    // ∂q̈/∂q_k = −M⁻¹ (∂M/∂q_k q̈ + ∂(Cq̇)/∂q_k + ∂G/∂q_k), which includes the ∂M⁻¹/∂q term;
    // ∂q̈/∂q̇_k = −M⁻¹ (∂(Cq̇)/∂q̇_k + b_k e_k); ∂q̈/∂u = M⁻¹. Every solve reuses one LDLᵀ.
    // ∂τ_ID/∂q and ∂τ_ID/∂q̇ at q̈ = q̈(q, q̇, τ): one substitution for all entries.
    let qdd_map: Vec<(Symbol, ExprId)> = (0..n).map(|i| (Symbol::qdd(i), qdd[i])).collect();
    let jac_roots: Vec<ExprId> = dy
        .inverse_dynamics_jacobian_q
        .iter()
        .chain(&dy.inverse_dynamics_jacobian_qd)
        .flatten()
        .copied()
        .collect();
    let at_qdd = pool.substitute_many(&jac_roots, &qdd_map);
    let (id_dq, id_dqd) = at_qdd.split_at(n * n);
    // M⁻¹ as the symmetric L⁻ᵀ D⁻¹ L⁻¹, each entry once (unit-vector solves compute both
    // triangles separately and were never cheaper on any model in models/). The 2N columns
    // −M⁻¹ ∂τ/∂x come by solves or by products with that M⁻¹: both are lowered and the
    // cheaper kept (see `build_functions`); past SOLVES_UP_TO joints only the products: the
    // solves won only on the 2- and 3-joint models in models/ (lost on the UR5 and the
    // Panda), and lowering two variants of an O(N³) function dominates the generation time.
    const SOLVES_UP_TO: usize = 4;
    let mut dqdd_dq = Vec::with_capacity(n);
    let mut dqdd_dqd = Vec::with_capacity(n);
    if n <= SOLVES_UP_TO {
        for k in 0..n {
            let r: Vec<ExprId> = (0..n).map(|i| pool.neg(id_dq[i * n + k])).collect();
            dqdd_dq.push(ldlt.solve(pool, &r));
            let r: Vec<ExprId> = (0..n).map(|i| pool.neg(id_dqd[i * n + k])).collect();
            dqdd_dqd.push(ldlt.solve(pool, &r));
        }
    }
    let symmetric = ldlt.inverse(pool);
    let by_products =
        |pool: &mut ExprPool, minv_rows: &[Vec<ExprId>], jac: &[ExprId]| -> Vec<Vec<ExprId>> {
            (0..n)
                .map(|k| {
                    (0..n)
                        .map(|i| {
                            let terms: Vec<(f64, ExprId)> = (0..n)
                                .map(|j| (-1.0, pool.mul(minv_rows[i][j], jac[j * n + k])))
                                .collect();
                            pool.linear_combination(terms, 0.0)
                        })
                        .collect()
                })
                .collect()
        };
    let mut variants: Vec<(&str, [Rows; 3])> = Vec::new();
    if n <= SOLVES_UP_TO {
        variants.push((
            "symmetric M⁻¹, columns by solves",
            [dqdd_dq.clone(), dqdd_dqd.clone(), symmetric.clone()],
        ));
    }
    let pq = by_products(pool, &symmetric, id_dq);
    let pqd = by_products(pool, &symmetric, id_dqd);
    variants.push((
        "symmetric M⁻¹, columns by products",
        [pq, pqd, symmetric.clone()],
    ));
    let (zero, one) = (pool.zero(), pool.one());
    for (label, [cols_q, cols_qd, minv_rows]) in variants {
        let (dq_rows, dqd_rows) = (columns_to_rows(&cols_q), columns_to_rows(&cols_qd));
        let mut a = Vec::with_capacity(4 * n * n);
        for i in 0..n {
            for j in 0..2 * n {
                a.push(if j == n + i { one } else { zero });
            }
        }
        for i in 0..n {
            a.extend(dq_rows[i].iter().copied());
            a.extend(dqd_rows[i].iter().copied());
        }
        let mut b = vec![zero; n * n];
        for row in &minv_rows {
            b.extend(row.iter().copied());
        }
        let mut lin = spec(
            "linearize",
            "Linearisation of ẋ = f(x, u), x = [q; q̇], u = τ, at any state and input: `A` = ∂f/∂x (2N×2N) and `B` = ∂f/∂u (2N×N), row-major. Includes the ∂M⁻¹/∂q·(u − C q̇ − G) term, so it is exact away from equilibria too. Fails (status 1) where M is singular.",
            vec![Q, Qd, Tau],
            vec![OutputSpec::matrix("A", 2 * n, 2 * n, a), OutputSpec::matrix("B", 2 * n, n, b)],
        );
        lin.guards = guards.clone();
        lin.variant = label.into();
        lin.fallible = true;
        specs.push(lin);
    }

    specs.push(spec(
        "forward_kinematics",
        "End-effector position in the base frame (m), [x, y, z].",
        vec![Q],
        vec![OutputSpec::vector(
            "forward_kinematics",
            dy.end_effector.to_vec(),
        )],
    ));
    specs.push(spec(
        "end_effector_jacobian",
        "Position Jacobian ∂p/∂q of the end effector (m/rad or m/m), 3×N row-major.",
        vec![Q],
        vec![OutputSpec::matrix(
            "end_effector_jacobian",
            3,
            n,
            flat(&dy.end_effector_jacobian),
        )],
    ));
    specs
}

/// One lowering of a function on its way to being emitted: whether it has had the final
/// pass ([`super::lower::refine`]) and which entry of the variant list records it.
struct Lowered {
    program: Program,
    refined: bool,
    variant: Option<usize>,
}

/// Variants of one function within a form: function name, form, label, op counts.
type Variants = Vec<(String, Form, String, OpCounts)>;

impl Lowered {
    fn new(program: Program) -> Self {
        Lowered {
            program,
            refined: false,
            variant: None,
        }
    }

    fn cost(&self) -> usize {
        self.program.op_counts().cost()
    }

    /// The final pass, once; the variant's record follows the new counts.
    fn refine(&mut self, variants: &mut Variants) {
        if self.refined {
            return;
        }
        super::lower::refine(&mut self.program);
        self.refined = true;
        if let Some(i) = self.variant {
            variants[i].3 = self.program.op_counts();
        }
    }
}

/// Two lowerings of one function whose costs are within 5 % of each other get the final
/// pass before they are compared, so the pass cannot reverse the choice; others keep their
/// counts (the pass saves a few per cent at most) and only the one chosen gets it.
fn refine_if_close(a: &mut Lowered, b: &mut Lowered, variants: &mut Variants) {
    let (ca, cb) = (a.cost(), b.cost());
    if ca.max(cb) * 100 <= ca.min(cb) * 105 {
        a.refine(variants);
        b.refine(variants);
    }
}

/// Lowers the standard functions of a derived model: every dynamics function from each
/// derived form, keeping per function the cheaper program under [`OpCounts::cost`].
pub fn build_functions(model: &Model, derivation: &mut Derivation) -> FunctionSet {
    let n = model.dof();
    let forms: Vec<Dynamics> = derivation.forms().cloned().collect();
    let pool = &mut derivation.pool;
    let mut factorizer = super::optimize::Factorizer::new();
    let mut lowered: Vec<(Form, Vec<Lowered>)> = Vec::new();
    let mut variants: Variants = Vec::new();
    for dy in &forms {
        let specs = dynamics_specs(model, pool, dy);
        // Variants of one function follow each other; keep the cheapest (the first on a tie).
        let mut programs: Vec<Lowered> = Vec::new();
        for s in specs {
            let label = s.variant.clone();
            // Horner factoring pays on the expanded form; on the recursive DAG it can cost
            // more than it saves, so there both are lowered (up to 12 joints: beyond, the
            // programs are large and the factored lowering alone is kept) and the cheaper wins.
            let mut l = if dy.form == Form::Recursive && n <= 12 {
                let mut plain = Lowered::new(super::lower::lower(pool, s.clone()));
                let mut factored = Lowered::new(factor_and_lower(pool, &mut factorizer, s));
                refine_if_close(&mut plain, &mut factored, &mut variants);
                if plain.cost() < factored.cost() {
                    plain
                } else {
                    factored
                }
            } else {
                Lowered::new(factor_and_lower(pool, &mut factorizer, s))
            };
            if !label.is_empty() {
                l.variant = Some(variants.len());
                variants.push((
                    l.program.name.clone(),
                    dy.form,
                    label,
                    l.program.op_counts(),
                ));
            }
            match programs.last_mut() {
                Some(last) if last.program.name == l.program.name => {
                    if l.cost() < last.cost() {
                        *last = l;
                    }
                }
                _ => programs.push(l),
            }
        }
        lowered.push((dy.form, programs));
    }
    let mut per_form: Vec<(Form, std::vec::IntoIter<Lowered>)> = lowered
        .into_iter()
        .map(|(form, programs)| (form, programs.into_iter()))
        .collect();
    let count = per_form.first().map_or(0, |f| f.1.len());
    let mut programs = Vec::with_capacity(count + 1);
    let mut choices = Vec::with_capacity(count);
    for _ in 0..count {
        // The same function from each form, in form order.
        let mut cands: Vec<(Form, Lowered)> = per_form
            .iter_mut()
            .map(|(form, it)| (*form, it.next().expect("every form has every function")))
            .collect();
        debug_assert!(cands
            .iter()
            .all(|c| c.1.program.name == cands[0].1.program.name));
        if let [(_, a), (_, b)] = &mut cands[..] {
            refine_if_close(a, b, &mut variants);
        }
        // The cheapest (the first form on a tie) gets the final pass, and the record shows
        // what is emitted.
        let at = (0..cands.len())
            .min_by_key(|&i| cands[i].1.cost())
            .expect("at least one form");
        cands[at].1.refine(&mut variants);
        let candidates: Vec<(Form, OpCounts)> = cands
            .iter()
            .map(|(form, l)| (*form, l.program.op_counts()))
            .collect();
        let (chosen, best) = cands.swap_remove(at);
        let name = best.program.name.clone();
        choices.push(FormChoiceRecord {
            variants: variants
                .iter()
                .filter(|v| v.0 == name)
                .map(|v| (v.1, v.2.clone(), v.3))
                .collect(),
            function: name,
            candidates,
            chosen,
        });
        programs.push(best.program);
    }
    // Inverse kinematics does not depend on the form; it goes before forward kinematics.
    let fk_at = programs
        .iter()
        .position(|p| p.name == "forward_kinematics")
        .unwrap_or(programs.len());
    let mut specs = Vec::new();
    if let (Some(_), Ok(g)) = (&model.ik, model.yaw_pitch_pitch()) {
        specs.push(inverse_kinematics(pool, &g));
    }
    for (offset, s) in specs.into_iter().enumerate() {
        let mut p = factor_and_lower(pool, &mut factorizer, s);
        super::lower::refine(&mut p);
        programs.insert(fk_at + offset, p);
    }
    FunctionSet {
        dof: n,
        programs,
        choices,
    }
}

/// Lowers functions beyond the standard set (the controller's, say) over a derivation's
/// pool: one Horner factorisation shared by all of `specs`, then the final pass
/// ([`super::refine`]) on each program, in the order given. The caller appends the programs
/// to its [`FunctionSet`].
pub fn lower_functions(derivation: &mut Derivation, specs: &[FunctionSpec]) -> Vec<Program> {
    let pool = &mut derivation.pool;
    let mut factorizer = super::optimize::Factorizer::new();
    specs
        .iter()
        .map(|s| {
            let mut p = factor_and_lower(pool, &mut factorizer, s.clone());
            super::lower::refine(&mut p);
            p
        })
        .collect()
}
