//! The standard functions of a model as specs, before lowering: the dynamics quantities, the
//! forward dynamics (by LDLᵀ and by articulated bodies), the Jacobians, the linearisation,
//! the kinematics and the closed-form inverse kinematics. Each spec names its expressions
//! in the pool; [`super::build_functions`] lowers them and keeps the cheaper form.
//!
//! The specs are built in a fixed order, which fixes the ids of the nodes they add to the
//! pool (the solves, the substitutions), and so the emitted programs.

use super::ldlt::Ldlt;
use super::lower::{FunctionSpec, GuardSpec, OutputSpec};
use crate::expr::{ExprId, ExprPool, SignalKind, Symbol};
use crate::mechanics::Dynamics;
use crate::model::{Model, SINGULAR_PIVOT_RATIO};
use SignalKind::{Qd, Qdd, Tau, Q};

/// A matrix of expressions as rows (or a list of columns).
type Rows = Vec<Vec<ExprId>>;

fn flat(m: &[Vec<ExprId>]) -> Vec<ExprId> {
    m.iter().flatten().copied().collect()
}

fn columns_to_rows(cols: &[Vec<ExprId>]) -> Rows {
    let n = cols.first().map_or(0, Vec::len);
    (0..n)
        .map(|i| cols.iter().map(|c| c[i]).collect())
        .collect()
}

/// The dynamics functions of one form, before lowering, in emission order; the variants of
/// one function (forward dynamics, linearisation) follow each other.
pub(super) fn dynamics_specs(
    model: &Model,
    pool: &mut ExprPool,
    dy: &Dynamics,
) -> Vec<FunctionSpec> {
    let n = model.dof();
    let mut specs = equations(n, dy);
    let fd = ForwardDynamics::new(pool, model, dy);
    specs.extend(fd.specs(pool, model, dy));
    specs.extend(jacobians(n, dy));
    specs.extend(linearize(pool, dy, &fd));
    specs.extend(kinematics(n, dy));
    specs
}

/// The quantities of the equations of motion, each its own function, and M, C q̇, G in one.
fn equations(n: usize, dy: &Dynamics) -> Vec<FunctionSpec> {
    let spec = |name: &str, doc: &str, inputs: Vec<SignalKind>, outputs: Vec<OutputSpec>| {
        FunctionSpec::infallible(name, doc, inputs, n, outputs)
    };
    vec![
        spec(
            "mass_matrix",
            "Joint-space mass matrix M(q) (kg·m² for revolute rows/columns, kg for prismatic), N×N row-major, symmetric.",
            vec![Q],
            vec![OutputSpec::matrix("mass_matrix", n, n, flat(&dy.mass_matrix))],
        ),
        spec(
            "coriolis",
            "Coriolis and centrifugal forces C(q, q̇)·q̇ (N·m or N), length N.",
            vec![Q, Qd],
            vec![OutputSpec::vector("coriolis", dy.coriolis.clone())],
        ),
        spec(
            "coriolis_matrix",
            "Coriolis matrix C(q, q̇) from the Christoffel symbols of M (so Ṁ − 2C is skew-symmetric), N×N row-major.",
            vec![Q, Qd],
            vec![OutputSpec::matrix("coriolis_matrix", n, n, flat(&dy.coriolis_matrix))],
        ),
        spec(
            "gravity",
            "Gravity forces G(q) = ∂V/∂q (N·m or N), length N.",
            vec![Q],
            vec![OutputSpec::vector("gravity", dy.gravity.clone())],
        ),
        spec(
            "kinetic_energy",
            "Kinetic energy T = ½ q̇ᵀ M(q) q̇ (J).",
            vec![Q, Qd],
            vec![OutputSpec::scalar("kinetic_energy", dy.kinetic_energy)],
        ),
        spec(
            "potential_energy",
            "Gravitational potential energy V(q) (J), zero with every centre of mass at the base origin's height.",
            vec![Q],
            vec![OutputSpec::scalar("potential_energy", dy.potential_energy)],
        ),
        spec(
            "lagrangian",
            "Lagrangian L = T − V (J).",
            vec![Q, Qd],
            vec![OutputSpec::scalar("lagrangian", dy.lagrangian)],
        ),
        spec(
            "mass_coriolis_gravity",
            "M(q), C(q, q̇)·q̇ and G(q) in one call, sharing the trigonometry and the common subexpressions (cheaper than three calls, e.g. on a microcontroller where a sin/cos costs a dozen multiplies).",
            vec![Q, Qd],
            vec![
                OutputSpec::matrix("M", n, n, flat(&dy.mass_matrix)),
                OutputSpec::vector("c", dy.coriolis.clone()),
                OutputSpec::vector("g", dy.gravity.clone()),
            ],
        ),
        spec(
            "nonlinear_effects",
            "Nonlinear effects h(q, q̇) = C(q, q̇) q̇ + G(q) + friction (N·m or N), length N: the inverse dynamics at q̈ = 0.",
            vec![Q, Qd],
            vec![OutputSpec::vector("nonlinear_effects", dy.nonlinear_effects.clone())],
        ),
        spec(
            "inverse_dynamics",
            "Inverse dynamics τ = M(q) q̈ + C(q, q̇) q̇ + G(q) + friction (N·m or N), length N.",
            vec![Q, Qd, Qdd],
            vec![OutputSpec::vector("inverse_dynamics", dy.inverse_dynamics.clone())],
        ),
    ]
}

/// Forward dynamics q̈ = M⁻¹ (τ − C q̇ − G − friction) by the unrolled LDLᵀ solve, which the
/// linearisation reuses, and the scales of the pivot guards.
struct ForwardDynamics {
    ldlt: Ldlt,
    qdd: Vec<ExprId>,
    /// The guards on the LDLᵀ pivots.
    guards: Vec<GuardSpec>,
    /// M_jj at q = 0, what a pivot of joint j is compared with.
    diag: Vec<f64>,
    /// The largest of `diag` (at least the smallest positive number), for a joint whose
    /// M_jj vanishes at q = 0.
    fallback: f64,
}

impl ForwardDynamics {
    fn new(pool: &mut ExprPool, model: &Model, dy: &Dynamics) -> Self {
        let n = model.dof();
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
        let mut fd = ForwardDynamics {
            ldlt,
            qdd,
            guards: Vec::new(),
            diag,
            fallback,
        };
        fd.guards = fd.pivot_guards(pool, &fd.ldlt.d, &|j| {
            format!("pivot {} of M(q) (joint `{}`)", j + 1, model.joints[j].name)
        });
        fd
    }

    /// A pivot below SINGULAR_PIVOT_RATIO of the joint's inertia at q = 0 means M is
    /// singular; constant pivots need no guard.
    fn pivot_guards(
        &self,
        pool: &ExprPool,
        pivots: &[ExprId],
        what: &dyn Fn(usize) -> String,
    ) -> Vec<GuardSpec> {
        pivots
            .iter()
            .enumerate()
            .filter(|(_, &p)| pool.as_const(p).is_none())
            .map(|(j, &p)| {
                let scale = if self.diag[j] > 0.0 { self.diag[j] } else { self.fallback };
                GuardSpec::above(p, SINGULAR_PIVOT_RATIO * scale, j + 1, format!("{} is not positive: the mass matrix is singular here; add armature to the joint or avoid this configuration", what(j)))
            })
            .collect()
    }

    /// `forward_dynamics` by LDLᵀ and, in the recursive form, by articulated bodies (the
    /// cheaper is kept).
    fn specs(&self, pool: &ExprPool, model: &Model, dy: &Dynamics) -> Vec<FunctionSpec> {
        let n = model.dof();
        let mut fd = FunctionSpec::infallible(
            "forward_dynamics",
            "Forward dynamics q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − G(q) − friction) by an unrolled LDLᵀ solve, length N. Fails (status 1) when a pivot of M is not positive: M is singular there (e.g. a point-mass arm pointing straight up without armature).",
            vec![Q, Qd, Tau],
            n,
            vec![OutputSpec::vector("forward_dynamics", self.qdd.clone())],
        );
        fd.guards = self.guards.clone();
        fd.fallible = true;
        fd.variant = "LDLT of M".into();
        let mut specs = vec![fd];
        if let Some((qdd_aba, pivots)) = &dy.articulated {
            let mut aba = FunctionSpec::infallible(
                "forward_dynamics",
                "Forward dynamics q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − G(q) − friction) by the articulated-body algorithm, length N. Fails (status 1) when an articulated inertia about a joint axis is not positive: M is singular there (e.g. a point-mass arm pointing straight up without armature).",
                vec![Q, Qd, Tau],
                n,
                vec![OutputSpec::vector("forward_dynamics", qdd_aba.clone())],
            );
            aba.guards = self.pivot_guards(pool, pivots, &|j| {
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
        specs
    }
}

/// ∂G/∂q and the Jacobians of C q̇.
fn jacobians(n: usize, dy: &Dynamics) -> Vec<FunctionSpec> {
    vec![
        FunctionSpec::infallible(
            "gravity_jacobian",
            "Gravity Jacobian ∂G/∂q (N·m/rad), N×N row-major: entry (i, k) = ∂G_i/∂q_k.",
            vec![Q],
            n,
            vec![OutputSpec::matrix("gravity_jacobian", n, n, flat(&dy.gravity_jacobian))],
        ),
        FunctionSpec::infallible(
            "coriolis_jacobians",
            "Jacobians of C(q, q̇)q̇: `dq` = ∂(Cq̇)/∂q and `dqd` = ∂(Cq̇)/∂q̇, each N×N row-major, entry (i, k) = ∂(Cq̇)_i/∂x_k.",
            vec![Q, Qd],
            n,
            vec![
                OutputSpec::matrix("dq", n, n, flat(&dy.coriolis_jacobian_q)),
                OutputSpec::matrix("dqd", n, n, flat(&dy.coriolis_jacobian_qd)),
            ],
        ),
    ]
}

/// Up to this many joints the linearisation's columns −M⁻¹ ∂τ/∂x are also computed by
/// solves (and the cheaper variant kept): the solves won only on the 2- and 3-joint models
/// in models/ (lost on the UR5 and the Panda), and lowering two variants of an O(N³)
/// function dominates the generation time.
const SOLVES_UP_TO: usize = 4;

/// Linearisation of ẋ = f(x, u) = [q̇; q̈(q, q̇, u)] at any (x, u):
/// ∂q̈/∂q_k = −M⁻¹ (∂M/∂q_k q̈ + ∂(Cq̇)/∂q_k + ∂G/∂q_k), which includes the ∂M⁻¹/∂q term;
/// ∂q̈/∂q̇_k = −M⁻¹ (∂(Cq̇)/∂q̇_k + b_k e_k); ∂q̈/∂u = M⁻¹. Every solve reuses one LDLᵀ, and
/// ∂τ_ID/∂q and ∂τ_ID/∂q̇ are taken at q̈ = q̈(q, q̇, τ) by one substitution for all entries.
///
/// M⁻¹ is the symmetric L⁻ᵀ D⁻¹ L⁻¹, each entry once (unit-vector solves compute both
/// triangles separately and were never cheaper on any model in models/). The 2N columns
/// come by solves (up to [`SOLVES_UP_TO`] joints) and by products with that M⁻¹: one
/// variant each, in that order.
fn linearize(pool: &mut ExprPool, dy: &Dynamics, fd: &ForwardDynamics) -> Vec<FunctionSpec> {
    let n = dy.dof;
    let qdd = without_coulomb(pool, dy, fd);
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
    let mut variants: Vec<(&str, [Rows; 3])> = Vec::new();
    let solved = (n <= SOLVES_UP_TO).then(|| columns_by_solves(pool, &fd.ldlt, id_dq, id_dqd));
    let symmetric = fd.ldlt.inverse(pool);
    if let Some((dq, dqd)) = solved {
        variants.push((
            "symmetric M⁻¹, columns by solves",
            [dq, dqd, symmetric.clone()],
        ));
    }
    let pq = columns_by_products(pool, &symmetric, id_dq);
    let pqd = columns_by_products(pool, &symmetric, id_dqd);
    variants.push(("symmetric M⁻¹, columns by products", [pq, pqd, symmetric]));
    let (zero, one) = (pool.zero(), pool.one());
    variants
        .into_iter()
        .map(|(label, [cols_q, cols_qd, minv_rows])| {
            let (dq_rows, dqd_rows) = (columns_to_rows(&cols_q), columns_to_rows(&cols_qd));
            // A = [0 1; ∂q̈/∂q ∂q̈/∂q̇], B = [0; M⁻¹].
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
            let mut lin = FunctionSpec::infallible(
                "linearize",
                "Linearisation of ẋ = f(x, u), x = [q; q̇], u = τ, at any state and input: `A` = ∂f/∂x (2N×2N) and `B` = ∂f/∂u (2N×N), row-major. Includes the ∂M⁻¹/∂q·(u − C q̇ − G) term, so it is exact away from equilibria too. Fails (status 1) where M is singular.",
                vec![Q, Qd, Tau],
                n,
                vec![OutputSpec::matrix("A", 2 * n, 2 * n, a), OutputSpec::matrix("B", 2 * n, n, b)],
            );
            lin.guards = fd.guards.clone();
            lin.variant = label.into();
            lin.fallible = true;
            lin
        })
        .collect()
}

/// q̈ of the dynamics without Coulomb friction, M⁻¹ (τ − h + Coulomb), where the linearisation
/// evaluates ∂M/∂q q̈: it linearises the model without Coulomb friction (see
/// `Dynamics::coulomb`). The forward dynamics' own q̈ when no joint has any.
fn without_coulomb(pool: &mut ExprPool, dy: &Dynamics, fd: &ForwardDynamics) -> Vec<ExprId> {
    if dy.coulomb.iter().all(|&c| pool.is_zero(c)) {
        return fd.qdd.clone();
    }
    let rhs: Vec<ExprId> = (0..dy.dof)
        .map(|i| {
            let tau = pool.symbol(Symbol::tau(i));
            pool.linear_combination(
                [
                    (1.0, tau),
                    (-1.0, dy.nonlinear_effects[i]),
                    (1.0, dy.coulomb[i]),
                ],
                0.0,
            )
        })
        .collect();
    fd.ldlt.solve(pool, &rhs)
}

/// The columns −M⁻¹ ∂τ/∂q_k and −M⁻¹ ∂τ/∂q̇_k by LDLᵀ solves, alternating k by k.
fn columns_by_solves(
    pool: &mut ExprPool,
    ldlt: &Ldlt,
    id_dq: &[ExprId],
    id_dqd: &[ExprId],
) -> (Rows, Rows) {
    let n = ldlt.d.len();
    let mut dqdd_dq = Vec::with_capacity(n);
    let mut dqdd_dqd = Vec::with_capacity(n);
    for k in 0..n {
        let r: Vec<ExprId> = (0..n).map(|i| pool.neg(id_dq[i * n + k])).collect();
        dqdd_dq.push(ldlt.solve(pool, &r));
        let r: Vec<ExprId> = (0..n).map(|i| pool.neg(id_dqd[i * n + k])).collect();
        dqdd_dqd.push(ldlt.solve(pool, &r));
    }
    (dqdd_dq, dqdd_dqd)
}

/// The columns −M⁻¹ J_k of a row-major N×N `jac` as products with the rows of M⁻¹.
fn columns_by_products(pool: &mut ExprPool, minv_rows: &[Vec<ExprId>], jac: &[ExprId]) -> Rows {
    let n = minv_rows.len();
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
}

/// The end effector's position and its Jacobian.
fn kinematics(n: usize, dy: &Dynamics) -> Vec<FunctionSpec> {
    vec![
        FunctionSpec::infallible(
            "forward_kinematics",
            "End-effector position in the base frame (m), [x, y, z].",
            vec![Q],
            n,
            vec![OutputSpec::vector(
                "forward_kinematics",
                dy.end_effector.to_vec(),
            )],
        ),
        FunctionSpec::infallible(
            "end_effector_jacobian",
            "Position Jacobian ∂p/∂q of the end effector (m/rad or m/m), 3×N row-major.",
            vec![Q],
            n,
            vec![OutputSpec::matrix(
                "end_effector_jacobian",
                3,
                n,
                flat(&dy.end_effector_jacobian),
            )],
        ),
    ]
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
pub(super) fn inverse_kinematics(
    pool: &mut ExprPool,
    g: &crate::model::YawPitchPitch,
) -> FunctionSpec {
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
