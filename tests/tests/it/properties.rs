//! Property tests: random valid serial arms, written as RON and loaded through the real parser
//! and validator, driven through every physics identity in both derivation forms, and a few of
//! them through the emitted C and Rust, compiled.
//!
//! A random arm ([`arm`]) is a chain of 1–7 joints: revolute or prismatic, about exact
//! coordinate axes or general unit directions, with URDF origins (offsets up to 0.3 m per
//! component, roll-pitch-yaw zero, quarter turns or general), links of 0.1–5 kg with a centre of
//! mass up to 0.25 m per component off the joint frame and a point-mass or full 3-D inertia
//! R·diag(p)·Rᵀ (principal moments p = m·k², radii of gyration k of 0.01–0.15 m, the third
//! moment inside the triangle inequality), viscous friction and armature, gravity along −z,
//! −y or any direction, and a tool point on the last link.
//!
//! On every arm, at [`STATES`] random states (q, q̇, q̈, τ), in each form the model derives
//! (the Lagrangian one when it stays within its budget, always the recursive one), forced
//! through the model file's `derivation` field:
//!
//! - M symmetric (exactly) and positive definite (Cholesky, smallest eigenvalue > 0), and the
//!   forward dynamics' guards pass;
//! - Ṁ − 2C skew-symmetric (Ṁ by central differences of `mass_matrix` along q̇), and
//!   `coriolis` = `coriolis_matrix`·q̇;
//! - the Euler–Lagrange residual d/dt ∂L/∂q̇ − ∂L/∂q + friction − τ_ID vanishes, with L the
//!   emitted `lagrangian` and nested central differences;
//! - ID(FD(τ)) = τ;
//! - central differences of `potential_energy` (G = ∂V/∂q), `kinetic_energy` (M q̇ = ∂T/∂q̇),
//!   `gravity` (`gravity_jacobian`), `coriolis` (`coriolis_jacobians`), `forward_dynamics`
//!   (`linearize`'s A and B) and `forward_kinematics` (`end_effector_jacobian`);
//! - the composite functions equal their parts: `mass_coriolis_gravity`, `nonlinear_effects`,
//!   `kinetic_energy` = ½ q̇ᵀMq̇, `lagrangian` = T − V;
//! - the two forms agree on every function.
//!
//! Then one random arm for each joint count of [`C_ARMS`] is emitted as C and as Rust (the
//! default `Auto` form), each language compiled once for all of them (one file, one compiler
//! run), and run at the same states: C, Rust and the interpreter agree bit for bit. A failure
//! there is not shrunk (a compile per step would take minutes); it prints the arm's RON.
//!
//! Deterministic: fixed RNG seeds, no failure persistence (nothing is written into the
//! repository), fixed case counts. A failing property shrinks (proptest) to a minimal arm and
//! state, and the failure message holds that arm as RON text, ready for `armgen check` or a
//! regression test.

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::f64::consts::{FRAC_PI_2, PI, TAU};
use std::fmt::Write as _;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::process::Command;

use arm_codegen::emit::c::{self, COptions};
use arm_codegen::emit::rust::{self, RustOptions};
use arm_codegen::emit::Precision;
use arm_codegen::expr::SignalKind;
use arm_codegen::mechanics::Form;
use arm_codegen::model::ron_writer::to_ron;
use arm_codegen::model::schema::{
    Derivation, EndEffector, Inertia, Joint, JointKind, Link, ModelFile, Origin,
};
use arm_codegen::model::Model;
use arm_codegen::program::{Inputs, Program};
use arm_codegen::{analyze, Analysis};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngSeed, TestCaseError, TestError, TestRunner};

/// The largest chain.
const MAX_JOINTS: usize = 7;
/// Random states per arm.
const STATES: usize = 3;
/// The joint counts of the arms through the compiled C and Rust: one arm each, one C file
/// and one Rust file for all of them.
const C_ARMS: [usize; 6] = [1, 3, 4, 5, 6, 7];
/// A revolute joint whose child link has less inertia than this about the joint axis
/// (m·|a × c|² + aᵀIa, kg·m²) gets at least this much armature: otherwise M could be
/// singular (a point mass on the axis), which makes the model invalid (not a property
/// failure). With it, every joint's own link (or rotor) resists its motion, so the kinetic
/// energy is zero only at q̇ = 0 and M is positive definite at every q.
const MIN_AXIS_INERTIA: f64 = 1e-4;

// ---------------------------------------------------------------------------------------------
// Random arms.

/// One joint and the link it moves.
#[derive(Clone, Debug)]
struct JointCase {
    prismatic: bool,
    axis: [f64; 3],
    xyz: [f64; 3],
    rpy: [f64; 3],
    friction: f64,
    armature: f64,
    mass: f64,
    com: [f64; 3],
    /// ixx, iyy, izz, ixy, ixz, iyz about the centre of mass; `None` for a point mass.
    inertia: Option<[f64; 6]>,
}

/// A serial arm: base, then one link per joint.
#[derive(Clone, Debug)]
struct ArmCase {
    gravity: [f64; 3],
    joints: Vec<JointCase>,
    tool: [f64; 3],
}

/// One state: q, q̇, q̈, τ for up to [`MAX_JOINTS`] joints (the first N entries are used).
type State = [[f64; MAX_JOINTS]; 4];

/// An arm and the states it is checked at.
#[derive(Clone, Debug)]
struct Case {
    arm: ArmCase,
    states: Vec<State>,
}

/// `Rz(yaw)·Ry(pitch)·Rx(roll)`, URDF's convention.
fn rpy_matrix([r, p, y]: [f64; 3]) -> [[f64; 3]; 3] {
    let (sr, cr) = r.sin_cos();
    let (sp, cp) = p.sin_cos();
    let (sy, cy) = y.sin_cos();
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

fn triple(range: std::ops::Range<f64>) -> impl Strategy<Value = [f64; 3]> {
    [range.clone(), range.clone(), range]
}

/// A unit axis: ±x, ±y or ±z exactly (a third of the time), or a uniform direction.
fn axis() -> impl Strategy<Value = [f64; 3]> {
    prop_oneof![
        1 => (0usize..3, any::<bool>()).prop_map(|(k, negative)| {
            let mut a = [0.0; 3];
            a[k] = if negative { -1.0 } else { 1.0 };
            a
        }),
        2 => (-1.0..=1.0f64, 0.0..TAU).prop_map(|(z, phi)| {
            let r = (1.0 - z * z).max(0.0).sqrt();
            [r * phi.cos(), r * phi.sin(), z]
        }),
    ]
}

/// Roll, pitch, yaw: none, quarter turns (snapped to exact zeros and ones on load), or any.
fn rpy() -> impl Strategy<Value = [f64; 3]> {
    prop_oneof![
        Just([0.0; 3]),
        [0i32..4, 0i32..4, 0i32..4].prop_map(|k| k.map(|k| f64::from(k) * FRAC_PI_2)),
        triple(-PI..PI),
    ]
}

/// Radii of gyration k1, k2 (m), where the third principal moment lies between |p1 − p2| and
/// p1 + p2 (0 to 1), and the principal axes' roll-pitch-yaw; `None` for a point mass.
type InertiaShape = Option<(f64, f64, f64, [f64; 3])>;

fn inertia_shape() -> impl Strategy<Value = InertiaShape> {
    prop_oneof![
        1 => Just(None),
        3 => (0.01..0.15f64, 0.01..0.15f64, 0.0..=1.0f64, triple(-PI..PI)).prop_map(Some),
    ]
}

/// The inertia tensor R·diag(p)·Rᵀ of a shape: positive semi-definite, and its principal
/// moments p satisfy the triangle inequality by construction, so the validator accepts it.
fn inertia_tensor(mass: f64, (k1, k2, t, angles): (f64, f64, f64, [f64; 3])) -> [f64; 6] {
    let (p1, p2) = (mass * k1 * k1, mass * k2 * k2);
    let p3 = (p1 - p2).abs() + t * (p1 + p2 - (p1 - p2).abs());
    let r = rpy_matrix(angles);
    let p = [p1, p2, p3];
    let e = |i: usize, j: usize| (0..3).map(|k| r[i][k] * p[k] * r[j][k]).sum::<f64>();
    [e(0, 0), e(1, 1), e(2, 2), e(0, 1), e(0, 2), e(1, 2)]
}

fn joint() -> impl Strategy<Value = JointCase> {
    let placement = (prop::bool::weighted(0.2), axis(), triple(-0.3..0.3), rpy());
    let body = (
        0.0..0.5f64,
        prop_oneof![Just(0.0), 0.0..0.05f64],
        0.1..5.0f64,
        triple(-0.25..0.25),
        inertia_shape(),
    );
    (placement, body).prop_map(
        |((prismatic, axis, xyz, rpy), (friction, armature, mass, com, shape))| {
            let inertia = shape.map(|s| inertia_tensor(mass, s));
            let mut armature = armature;
            if !prismatic {
                // m·|a × c|² + aᵀ I a: the link's inertia about the joint axis.
                let [a, c] = [axis, com];
                let cross = [
                    a[1] * c[2] - a[2] * c[1],
                    a[2] * c[0] - a[0] * c[2],
                    a[0] * c[1] - a[1] * c[0],
                ];
                let mut about = mass * cross.iter().map(|x| x * x).sum::<f64>();
                if let Some([ixx, iyy, izz, ixy, ixz, iyz]) = inertia {
                    let i = [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]];
                    about += (0..3)
                        .map(|r| (0..3).map(|s| a[r] * i[r][s] * a[s]).sum::<f64>())
                        .sum::<f64>();
                }
                if about + armature < MIN_AXIS_INERTIA {
                    armature = MIN_AXIS_INERTIA;
                }
            }
            JointCase {
                prismatic,
                axis,
                xyz,
                rpy,
                friction,
                armature,
                mass,
                com,
                inertia,
            }
        },
    )
}

fn arm(joints: std::ops::RangeInclusive<usize>) -> impl Strategy<Value = ArmCase> {
    (
        prop_oneof![
            Just([0.0, 0.0, -9.81]),
            Just([0.0, -9.81, 0.0]),
            triple(-10.0..10.0),
        ],
        prop::collection::vec(joint(), joints),
        triple(-0.2..0.2),
    )
        .prop_map(|(gravity, joints, tool)| ArmCase {
            gravity,
            joints,
            tool,
        })
}

/// q ∈ ±2.5 (rad; prismatic entries are scaled to ±0.5 m when used), q̇ ∈ ±2, q̈ and τ ∈ ±5.
fn state() -> impl Strategy<Value = State> {
    (
        prop::array::uniform7(-2.5..2.5f64),
        prop::array::uniform7(-2.0..2.0f64),
        prop::array::uniform7(-5.0..5.0f64),
        prop::array::uniform7(-5.0..5.0f64),
    )
        .prop_map(|(q, qd, qdd, tau)| [q, qd, qdd, tau])
}

fn case(joints: std::ops::RangeInclusive<usize>) -> impl Strategy<Value = Case> {
    (arm(joints), prop::collection::vec(state(), STATES..=STATES))
        .prop_map(|(arm, states)| Case { arm, states })
}

impl ArmCase {
    fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The model file: links `base`, `link1`, …; joints `j1`, … in chain order.
    fn file(&self, name: &str, derivation: Derivation) -> ModelFile {
        let mut links = vec![Link {
            name: "base".into(),
            mass: 0.0,
            com: [0.0; 3],
            inertia: None,
        }];
        let mut joints = Vec::new();
        for (i, j) in self.joints.iter().enumerate() {
            links.push(Link {
                name: format!("link{}", i + 1),
                mass: j.mass,
                com: j.com,
                inertia: j.inertia.map(|[ixx, iyy, izz, ixy, ixz, iyz]| Inertia {
                    ixx,
                    iyy,
                    izz,
                    ixy,
                    ixz,
                    iyz,
                }),
            });
            joints.push(Joint {
                name: format!("j{}", i + 1),
                kind: if j.prismatic {
                    JointKind::Prismatic
                } else {
                    JointKind::Revolute
                },
                parent: links[i].name.clone(),
                child: format!("link{}", i + 1),
                origin: Origin {
                    xyz: j.xyz,
                    rpy: j.rpy,
                },
                axis: j.axis,
                friction: j.friction,
                coulomb: 0.0,
                armature: j.armature,
                limits: None,
                mimic: None,
            });
        }
        ModelFile {
            name: name.into(),
            description: String::new(),
            gravity: self.gravity,
            links,
            joints,
            end_effector: EndEffector {
                link: format!("link{}", self.dof()),
                point: self.tool,
            },
            controller: None,
            ik: None,
            waypoints: Vec::new(),
            derivation,
        }
    }

    /// The model as RON text, through arm-codegen's writer.
    fn ron(&self, name: &str, derivation: Derivation) -> String {
        to_ron(&self.file(name, derivation))
    }

    /// The state's vectors for this arm's N joints (prismatic positions scaled to ±0.5 m).
    fn vectors(&self, s: &State) -> [Vec<f64>; 4] {
        let n = self.dof();
        let mut q = s[0][..n].to_vec();
        for (x, j) in q.iter_mut().zip(&self.joints) {
            if j.prismatic {
                *x *= 0.2;
            }
        }
        [
            q,
            s[1][..n].to_vec(),
            s[2][..n].to_vec(),
            s[3][..n].to_vec(),
        ]
    }

    /// Natural magnitudes of the model, upper bounds from its parameters, for the floors of
    /// relative tolerances (an output that cancels to nearly zero is still computed from terms
    /// of this size, and rounds like them).
    fn scales(&self) -> Scales {
        // Every point of the arm lies within `reach` of the base origin (prismatic joints
        // move up to 0.5 m); at least 1 so that per-metre (prismatic) and per-radian entries
        // share one scale.
        let reach: f64 = self
            .joints
            .iter()
            .map(|j| norm(&j.xyz) + if j.prismatic { 0.5 } else { 0.0 })
            .sum::<f64>()
            + self
                .joints
                .iter()
                .map(|j| norm(&j.com))
                .fold(norm(&self.tool), f64::max);
        let r1 = reach.max(1.0);
        let mass: f64 = self.joints.iter().map(|j| j.mass).sum();
        let inertia = mass * r1 * r1
            + self
                .joints
                .iter()
                .map(|j| j.armature + j.inertia.map_or(0.0, |t| t[0] + t[1] + t[2]))
                .sum::<f64>();
        Scales {
            reach,
            inertia,
            gravity: norm(&self.gravity) * mass * r1,
            friction: self.joints.iter().map(|j| j.friction).fold(0.0, f64::max),
        }
    }
}

#[derive(Clone, Copy, Debug)]
struct Scales {
    /// m.
    reach: f64,
    /// kg·m² (and kg): bounds ‖M‖.
    inertia: f64,
    /// J: bounds V, ‖G‖, ‖∂G/∂q‖.
    gravity: f64,
    /// The largest friction coefficient.
    friction: f64,
}

// ---------------------------------------------------------------------------------------------
// Numerics.

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn sub(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x - y).collect()
}

thread_local! {
    /// The worst `error / allowed` ratio seen per check in this test's thread (each test runs
    /// on its own thread, and proptest runs the cases on it), printed at the end of the test
    /// (see them with `--nocapture`): how much room each tolerance leaves.
    static WORST: RefCell<BTreeMap<String, f64>> = const { RefCell::new(BTreeMap::new()) };
}

thread_local! {
    /// Arms checked, and how many of them in both forms (the others past the Lagrangian
    /// form's budget).
    static ARMS: RefCell<(usize, usize)> = const { RefCell::new((0, 0)) };
}

fn record(what: &str, ratio: f64) {
    WORST.with(|w| {
        let mut w = w.borrow_mut();
        let e = w.entry(what.to_string()).or_insert(0.0);
        *e = e.max(ratio);
    });
}

fn print_worst(test: &str) {
    WORST.with(|w| {
        for (what, ratio) in w.borrow().iter() {
            eprintln!("{test}: worst error / tolerance of {what}: {ratio:.2e}");
        }
    });
}

/// Norm-wise relative closeness: ‖got − want‖₂ ≤ tol · max(‖want‖₂, floor).
fn close(what: &str, got: &[f64], want: &[f64], tol: f64, floor: f64) -> Result<(), String> {
    if got.len() != want.len() {
        return Err(format!(
            "{what}: {} entries, want {}",
            got.len(),
            want.len()
        ));
    }
    let error = norm(&sub(got, want));
    let allowed = tol * norm(want).max(floor);
    record(what, error / allowed);
    if error <= allowed {
        Ok(())
    } else {
        Err(format!(
            "{what}: got {got:?}, want {want:?} (‖difference‖ {error:e}, allowed {allowed:e})"
        ))
    }
}

macro_rules! ensure {
    ($cond:expr, $($fmt:tt)+) => {
        if !$cond {
            return Err(format!($($fmt)+));
        }
    };
}

/// A function of an analysis by name.
fn program<'a>(a: &'a Analysis, name: &str) -> &'a Program {
    a.functions
        .programs
        .iter()
        .find(|p| p.name == name)
        .unwrap_or_else(|| panic!("the model has no function `{name}`"))
}

/// The interpreted functions of one analysis, with plain vectors.
struct Run<'a>(&'a Analysis);

impl Run<'_> {
    fn n(&self) -> usize {
        self.0.model.dof()
    }

    fn all(&self, name: &str, q: &[f64], qd: &[f64], qdd: &[f64], tau: &[f64]) -> Vec<Vec<f64>> {
        program(self.0, name)
            .run(&Inputs {
                q,
                qd,
                qdd,
                tau,
                ..Default::default()
            })
            .unwrap_or_else(|e| panic!("{name} failed: {e:?}"))
    }

    fn q(&self, name: &str, q: &[f64]) -> Vec<f64> {
        self.all(name, q, &[], &[], &[]).swap_remove(0)
    }

    fn qv(&self, name: &str, q: &[f64], qd: &[f64]) -> Vec<f64> {
        self.all(name, q, qd, &[], &[]).swap_remove(0)
    }

    fn mass(&self, q: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(self.n(), self.n(), &self.q("mass_matrix", q))
    }

    fn forward(&self, q: &[f64], qd: &[f64], tau: &[f64]) -> Vec<f64> {
        self.all("forward_dynamics", q, qd, &[], tau).swap_remove(0)
    }
}

fn shifted(x: &[f64], k: usize, h: f64) -> Vec<f64> {
    let mut y = x.to_vec();
    y[k] += h;
    y
}

/// Central-difference Jacobian of a vector function, N_out × N_in row-major.
fn jacobian(f: impl Fn(&[f64]) -> Vec<f64>, x: &[f64], h: f64) -> Vec<f64> {
    let columns: Vec<Vec<f64>> = (0..x.len())
        .map(|k| {
            let (p, m) = (f(&shifted(x, k, h)), f(&shifted(x, k, -h)));
            p.iter().zip(&m).map(|(a, b)| (a - b) / (2.0 * h)).collect()
        })
        .collect();
    let rows = columns.first().map_or(0, Vec::len);
    (0..rows)
        .flat_map(|i| columns.iter().map(move |c| c[i]))
        .collect()
}

/// Fourth-order central-difference Jacobian, N_out × N_in row-major:
/// (f(x − 2h) − 8 f(x − h) + 8 f(x + h) − f(x + 2h)) / 12h per column.
fn jacobian4(f: impl Fn(&[f64]) -> Vec<f64>, x: &[f64], h: f64) -> Vec<f64> {
    let columns: Vec<Vec<f64>> = (0..x.len())
        .map(|k| {
            let at = |t: f64| f(&shifted(x, k, t));
            let (m2, m1, p1, p2) = (at(-2.0 * h), at(-h), at(h), at(2.0 * h));
            (0..p1.len())
                .map(|i| (m2[i] - 8.0 * m1[i] + 8.0 * p1[i] - p2[i]) / (12.0 * h))
                .collect()
        })
        .collect();
    let rows = columns.first().map_or(0, Vec::len);
    (0..rows)
        .flat_map(|i| columns.iter().map(move |c| c[i]))
        .collect()
}

// ---------------------------------------------------------------------------------------------
// The properties.

/// First-order checks use second-order central differences at this step: truncation
/// h²/6·|f‴| and rounding ≈ eps·|f|/h, with |f‴| within the function's natural scale (the
/// functions are trig polynomials in revolute angles and polynomials of degree ≤ 2 in
/// prismatic positions, and the reach in the scales is at least 1 m): 1.7e-11 and 2.2e-11 of
/// that scale.
const H: f64 = 1e-5;

/// The tolerance of a second-order central difference at step `h`, relative to the natural
/// scale of what it differentiates: 1000 × (h² + eps/h), 1.2e-7 at h = 1e-5 (the measured
/// worst error, printed with `--nocapture`, is below 1e-3 of it).
fn fd_tolerance(h: f64) -> f64 {
    1e3 * (h * h + f64::EPSILON / h)
}

/// `linearize` is checked with fourth-order central differences of the forward dynamics, in q
/// at this step. Second order would not do: the q-derivatives of q̈ (which carries the
/// centrifugal terms in q̇² and M⁻¹) have a second-order error of up to 100 h² of their size
/// (measured), leaving a 1e-7 tolerance a 10× margin. The fourth-order error is
/// h⁴/30·|f⁽⁵⁾| ≈ 1e-14 of q̈'s scale here, and rounding ≈ 1.5·eps/h = 3e-12 of it.
const H_LIN: f64 = 1e-4;

/// The step in q̇ and τ: q̈ is quadratic in q̇ and linear in τ, where the fourth-order
/// difference is exact up to rounding at any step, so a long one keeps the rounding,
/// 1.5·eps·|q̈|/h, at 3e-14 of q̈'s scale.
const H_LIN_EXACT: f64 = 1e-2;

/// Natural magnitudes at one state, the floors of the relative tolerances: an output that
/// cancels to nearly zero is still computed from terms of this size, and rounds like them.
#[derive(Clone, Copy, Debug)]
struct Floors {
    /// M, kg·m² (and kg).
    m: f64,
    /// C·q̇, its q-Jacobian and C itself: S_M·max(1, |q̇|)².
    c: f64,
    /// V, G, ∂G/∂q.
    g: f64,
    /// ∂T/∂q̇ = M q̇ and ∂(C·q̇)/∂q̇: S_M·max(1, |q̇|).
    momentum: f64,
    /// T and L.
    energy: f64,
    /// τ of the inverse dynamics at this q̈ (and the nonlinear effects).
    tau: f64,
    /// Positions and the end-effector Jacobian, m.
    reach: f64,
    /// q̈ = M⁻¹(τ − h) of the forward dynamics: (|τ| + the terms of h)/λ_min(M).
    acc: f64,
    /// ∂q̈/∂q: (the terms of ∂h/∂q + S_M·|q̈|)/λ_min.
    acc_q: f64,
    /// ∂q̈/∂q̇: (the terms of ∂(C·q̇)/∂q̇ + friction)/λ_min.
    acc_qd: f64,
    /// ∂q̈/∂τ = M⁻¹: 1/λ_min.
    acc_tau: f64,
}

fn floors(
    sc: &Scales,
    qd: &[f64],
    qdd: &[f64],
    tau: &[f64],
    acc: &[f64],
    lambda_min: f64,
) -> Floors {
    let v = norm(qd).max(1.0);
    let c = sc.inertia * v * v;
    let nonlinear = c + sc.gravity + sc.friction * v;
    Floors {
        m: sc.inertia,
        c,
        g: sc.gravity,
        momentum: sc.inertia * v,
        energy: c + sc.gravity,
        tau: sc.inertia * norm(qdd) + nonlinear,
        reach: sc.reach.max(1.0),
        acc: (norm(tau) + nonlinear) / lambda_min,
        acc_q: (nonlinear + sc.inertia * norm(acc)) / lambda_min,
        acc_qd: (sc.inertia * v + sc.friction) / lambda_min,
        acc_tau: 1.0 / lambda_min,
    }
}

/// M(q), checked symmetric (bit for bit: both forms emit one triangle and mirror it) and
/// positive definite (Cholesky, smallest eigenvalue); with its smallest eigenvalue.
fn checked_mass(r: &Run<'_>, q: &[f64]) -> Result<(DMatrix<f64>, f64), String> {
    let m = r.mass(q);
    ensure!(m == m.transpose(), "M is not symmetric at q = {q:?}: {m}");
    let eig = m.clone().symmetric_eigen().eigenvalues;
    ensure!(
        eig.min() > 0.0 && m.clone().cholesky().is_some(),
        "M is not positive definite at q = {q:?}: eigenvalues {eig}"
    );
    Ok((m, eig.min()))
}

/// Every identity of one form at one state. One function on purpose: each identity reads
/// the same evaluated quantities (M, C, G, their derivatives) and reports the room it left,
/// so splitting it would evaluate them again or pass a dozen values around.
fn check_state(a: &Analysis, arm: &ArmCase, s: &State) -> Result<(), String> {
    let r = Run(a);
    let n = r.n();
    let [q, qd, qdd, tau] = arm.vectors(s);
    let dq = DVector::from_column_slice(&qd);

    let (m, lambda_min) = checked_mass(&r, &q)?;
    // The forward dynamics' guards pass wherever M is positive definite (`Run::forward`
    // fails the case otherwise).
    let acc = r.forward(&q, &qd, &tau);
    let f = floors(&arm.scales(), &qd, &qdd, &tau, &acc, lambda_min);

    // Ṁ − 2C skew-symmetric, Ṁ = Σ ∂M/∂q_k q̇_k by a central difference along q(t) = q + t q̇
    // (a derivative in t, so the natural scale gains a factor |q̇|).
    let along = |t: f64| -> Vec<f64> { q.iter().zip(&qd).map(|(x, v)| x + t * v).collect() };
    let mdot = (r.mass(&along(H)) - r.mass(&along(-H))) / (2.0 * H);
    let cm = DMatrix::from_row_slice(n, n, &r.qv("coriolis_matrix", &q, &qd));
    let skew = &mdot - 2.0 * &cm;
    close(
        "Ṁ − 2C + (Ṁ − 2C)ᵀ = 0",
        (&skew + skew.transpose()).as_slice(),
        &vec![0.0; n * n],
        fd_tolerance(H),
        f.c * norm(&qd).max(1.0),
    )?;

    // The same quantities through different functions: the same sums, rounded differently
    // (a few eps of the natural scale; 1e-12 ≈ 4500 eps).
    const SAME: f64 = 1e-12;
    let cv = r.qv("coriolis", &q, &qd);
    close(
        "coriolis = coriolis_matrix·q̇",
        &cv,
        (&cm * &dq).as_slice(),
        SAME,
        f.c,
    )?;
    let g = r.q("gravity", &q);
    let mcg = r.all("mass_coriolis_gravity", &q, &qd, &[], &[]);
    // nalgebra stores column-major; M is symmetric, so its storage is the row-major layout.
    close("mass_coriolis_gravity: M", &mcg[0], m.as_slice(), SAME, f.m)?;
    close("mass_coriolis_gravity: C·q̇", &mcg[1], &cv, SAME, f.c)?;
    close("mass_coriolis_gravity: G", &mcg[2], &g, SAME, f.g)?;
    let friction: Vec<f64> = arm
        .joints
        .iter()
        .zip(&qd)
        .map(|(j, v)| j.friction * v)
        .collect();
    let nle: Vec<f64> = (0..n).map(|i| cv[i] + g[i] + friction[i]).collect();
    close(
        "nonlinear_effects = C·q̇ + G + friction",
        &r.qv("nonlinear_effects", &q, &qd),
        &nle,
        SAME,
        f.tau,
    )?;
    let id = r.all("inverse_dynamics", &q, &qd, &qdd, &[]).swap_remove(0);
    let mqdd = &m * DVector::from_column_slice(&qdd);
    let parts: Vec<f64> = (0..n).map(|i| mqdd[i] + nle[i]).collect();
    close(
        "inverse_dynamics = M q̈ + C·q̇ + G + friction",
        &id,
        &parts,
        SAME,
        f.tau,
    )?;
    let t = r.qv("kinetic_energy", &q, &qd)[0];
    let v = r.q("potential_energy", &q)[0];
    close(
        "kinetic_energy = ½ q̇ᵀMq̇",
        &[t],
        &[0.5 * dq.dot(&(&m * &dq))],
        SAME,
        f.energy,
    )?;
    close(
        "lagrangian = T − V",
        &r.qv("lagrangian", &q, &qd),
        &[t - v],
        SAME,
        f.energy,
    )?;

    // ID(FD(τ)) = τ. The LDLᵀ solve is backward stable: M q̈ + h − τ is a few n·eps of
    // |M|·|q̈| + |h| + |τ| whatever the conditioning of M.
    let back = r.all("inverse_dynamics", &q, &qd, &acc, &[]).swap_remove(0);
    let back_floor = f.m * norm(&acc) + (f.tau - f.m * norm(&qdd)) + norm(&tau);
    close("ID(FD(τ)) = τ", &back, &tau, SAME, back_floor)?;

    // Derivatives against central differences of the function they differentiate.
    let fd = fd_tolerance(H);
    close(
        "G = ∂V/∂q",
        &g,
        &jacobian(|x| r.q("potential_energy", x), &q, H),
        fd,
        f.g,
    )?;
    close(
        "M q̇ = ∂T/∂q̇",
        (&m * &dq).as_slice(),
        &jacobian(|x| r.qv("kinetic_energy", &q, x), &qd, H),
        fd,
        f.momentum,
    )?;
    close(
        "gravity_jacobian = ∂G/∂q",
        &r.q("gravity_jacobian", &q),
        &jacobian(|x| r.q("gravity", x), &q, H),
        fd,
        f.g,
    )?;
    let cj = r.all("coriolis_jacobians", &q, &qd, &[], &[]);
    close(
        "coriolis_jacobians: ∂(C·q̇)/∂q",
        &cj[0],
        &jacobian(|x| r.qv("coriolis", x, &qd), &q, H),
        fd,
        f.c,
    )?;
    close(
        "coriolis_jacobians: ∂(C·q̇)/∂q̇",
        &cj[1],
        &jacobian(|x| r.qv("coriolis", &q, x), &qd, H),
        fd,
        f.momentum,
    )?;
    close(
        "end_effector_jacobian = ∂p/∂q",
        &r.q("end_effector_jacobian", &q),
        &jacobian(|x| r.q("forward_kinematics", x), &q, H),
        fd,
        f.reach,
    )?;

    // linearize: A = [[0, I], [∂q̈/∂q, ∂q̈/∂q̇]], B = [[0], [∂q̈/∂τ]]; the lower blocks against
    // fourth-order central differences of forward_dynamics (see `H_LIN`). 1e-8 of q̈'s
    // natural scales (which hold 1/λ_min, so the conditioning of M is in them) leaves over
    // 1000× room for the truncation and the rounding.
    let lin = r.all("linearize", &q, &qd, &[], &tau);
    let (la, lb) = (&lin[0], &lin[1]);
    let upper_a: Vec<f64> = (0..n * 2 * n)
        .map(|e| {
            if e % (2 * n) == n + e / (2 * n) {
                1.0
            } else {
                0.0
            }
        })
        .collect();
    ensure!(
        la[..n * 2 * n] == upper_a[..] && lb[..n * n].iter().all(|&x| x == 0.0),
        "linearize: the upper blocks of A and B are not [0, I] and 0: A = {la:?}, B = {lb:?}"
    );
    let lower = |m: &[f64], cols: usize, from: usize| -> Vec<f64> {
        (n..2 * n)
            .flat_map(|i| m[i * cols + from..i * cols + from + n].to_vec())
            .collect()
    };
    const LIN: f64 = 1e-8;
    close(
        "linearize: ∂q̈/∂q",
        &lower(la, 2 * n, 0),
        &jacobian4(|x| r.forward(x, &qd, &tau), &q, H_LIN),
        LIN,
        f.acc_q,
    )?;
    close(
        "linearize: ∂q̈/∂q̇",
        &lower(la, 2 * n, n),
        &jacobian4(|x| r.forward(&q, x, &tau), &qd, H_LIN_EXACT),
        LIN,
        f.acc_qd,
    )?;
    close(
        "linearize: ∂q̈/∂τ",
        &lower(lb, n, 0),
        &jacobian4(|x| r.forward(&q, &qd, x), &tau, H_LIN_EXACT),
        LIN,
        f.acc_tau,
    )?;

    // Euler–Lagrange from the Lagrangian alone (see `euler_lagrange`): nested differences,
    // rounding eps·|L|/(h_v·h_t) = 2.2e-9 and truncation h_t²·|d³p/dt³| ≈ 1e-8 of τ's natural
    // scale; 1e-6 leaves about 100×.
    let el = euler_lagrange(&r, &q, &qd, &qdd);
    let el_tau: Vec<f64> = (0..n).map(|i| el[i] + friction[i]).collect();
    close(
        "Euler–Lagrange: d/dt ∂L/∂q̇ − ∂L/∂q + friction = τ_ID",
        &el_tau,
        &id,
        1e-6,
        f.tau,
    )?;
    Ok(())
}

/// d/dt ∂L/∂q̇ − ∂L/∂q by nested central differences of the interpreted Lagrangian, along the
/// path q(t) = q + t q̇ + ½t² q̈, q̇(t) = q̇ + t q̈ at t = 0.
fn euler_lagrange(r: &Run<'_>, q: &[f64], qd: &[f64], qdd: &[f64]) -> Vec<f64> {
    let n = r.n();
    let lagrangian = |q: &[f64], v: &[f64]| r.qv("lagrangian", q, v)[0];
    // ∂L/∂q̇ at h_v = 1e-3: L is quadratic in q̇, so this is exact up to rounding.
    let momentum = |q: &[f64], v: &[f64]| jacobian(|x| vec![lagrangian(q, x)], v, 1e-3);
    let h_t = 1e-4;
    let at = |t: f64| {
        let qt: Vec<f64> = (0..n)
            .map(|i| q[i] + t * qd[i] + 0.5 * t * t * qdd[i])
            .collect();
        let vt: Vec<f64> = (0..n).map(|i| qd[i] + t * qdd[i]).collect();
        momentum(&qt, &vt)
    };
    let (plus, minus) = (at(h_t), at(-h_t));
    let dl_dq = jacobian(|x| vec![lagrangian(x, qd)], q, H);
    (0..n)
        .map(|k| (plus[k] - minus[k]) / (2.0 * h_t) - dl_dq[k])
        .collect()
}

/// The natural scale of output `k` of a function (see [`Floors`]).
fn floor_of(f: &Floors, function: &str, k: usize) -> f64 {
    match (function, k) {
        ("mass_matrix", _) | ("mass_coriolis_gravity", 0) => f.m,
        ("coriolis" | "coriolis_matrix", _)
        | ("mass_coriolis_gravity", 1)
        | ("coriolis_jacobians", 0) => f.c,
        ("coriolis_jacobians", _) => f.momentum,
        ("gravity" | "potential_energy" | "gravity_jacobian", _) | ("mass_coriolis_gravity", _) => {
            f.g
        }
        ("kinetic_energy" | "lagrangian", _) => f.energy,
        ("nonlinear_effects" | "inverse_dynamics", _) => f.tau,
        ("forward_dynamics", _) => f.acc,
        ("linearize", _) => f.acc_q.max(f.acc_qd).max(f.acc_tau),
        ("forward_kinematics" | "end_effector_jacobian", _) => f.reach,
        // A function this test does not know yet: relative to its own size only.
        _ => 0.0,
    }
}

/// The two forms agree on every function at one state, to 1e-11 (45 000 eps) of each
/// output's natural scale: both round sums of terms of that size, in different orders (the
/// forward dynamics' and the linearisation's scales hold 1/λ_min, so M's conditioning is in
/// them).
fn check_forms_agree(
    lag: &Analysis,
    rec: &Analysis,
    arm: &ArmCase,
    s: &State,
) -> Result<(), String> {
    let [q, qd, qdd, tau] = arm.vectors(s);
    let r = Run(lag);
    let (_, lambda_min) = checked_mass(&r, &q)?;
    let acc = r.forward(&q, &qd, &tau);
    let f = floors(&arm.scales(), &qd, &qdd, &tau, &acc, lambda_min);
    let inputs = Inputs {
        q: &q,
        qd: &qd,
        qdd: &qdd,
        tau: &tau,
        ..Default::default()
    };
    let names = |a: &Analysis| -> Vec<String> {
        a.functions
            .programs
            .iter()
            .map(|p| p.name.clone())
            .collect()
    };
    ensure!(
        names(lag) == names(rec),
        "the forms emit different functions: {:?} and {:?}",
        names(lag),
        names(rec)
    );
    for p in &lag.functions.programs {
        let run = |a: &Analysis| {
            program(a, &p.name)
                .run(&inputs)
                .map_err(|e| format!("{}: {e:?}", p.name))
        };
        let (x, y) = (run(lag)?, run(rec)?);
        for (k, (a, b)) in x.iter().zip(&y).enumerate() {
            let what = format!(
                "forms agree: {} output {k} (Lagrangian vs recursive)",
                p.name
            );
            close(&what, a, b, 1e-11, floor_of(&f, &p.name, k))?;
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Running cases.

fn config(cases: u32, seed: u64) -> Config {
    Config {
        cases,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(seed),
        // Each shrinking step derives the model again (tens of ms): a few hundred steps reach
        // a minimal arm within a minute.
        max_shrink_iters: 400,
        ..Config::default()
    }
}

/// Runs `body`, turning a panic into a failure message.
fn guarded<T>(body: impl FnOnce() -> Result<T, String>) -> Result<T, String> {
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(r) => r,
        Err(payload) => Err(payload
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_else(|| "panic".into())),
    }
}

fn state_text(arm: &ArmCase, s: &State) -> String {
    let [q, qd, qdd, tau] = arm.vectors(s);
    format!("q = {q:?}, qd = {qd:?}, qdd = {qdd:?}, tau = {tau:?}")
}

/// One case: both forms (as the model file forces them), every identity at every state.
fn check_case(c: &Case) -> Result<(), TestCaseError> {
    let mut analyses: Vec<(Derivation, String, Analysis)> = Vec::new();
    for derivation in [Derivation::Lagrangian, Derivation::Recursive] {
        let text = c.arm.ron("random_arm", derivation);
        let analysis = guarded(|| {
            let model =
                Model::parse(&text, "random_arm.ron").map_err(|e| format!("invalid model: {e}"))?;
            Ok(analyze(model))
        });
        let analysis = match analysis {
            Ok(a) => a,
            Err(e) => {
                return Err(TestCaseError::fail(format!("{e}\nmodel:\n{text}")));
            }
        };
        // A Lagrangian form past its budget falls back to the recursive one: nothing new.
        if derivation == Derivation::Lagrangian
            && analysis.derivation.dynamics.form != Form::Lagrangian
        {
            continue;
        }
        analyses.push((derivation, text, analysis));
    }
    for (derivation, text, a) in &analyses {
        for s in &c.states {
            guarded(|| check_state(a, &c.arm, s)).map_err(|e| {
                TestCaseError::fail(format!(
                    "{derivation:?} form: {e}\nat {}\nmodel:\n{text}",
                    state_text(&c.arm, s)
                ))
            })?;
        }
    }
    ARMS.with(|a| {
        let mut a = a.borrow_mut();
        a.0 += 1;
        a.1 += usize::from(analyses.len() == 2);
    });
    if let [(_, _, lag), (_, text, rec)] = &analyses[..] {
        for s in &c.states {
            guarded(|| check_forms_agree(lag, rec, &c.arm, s)).map_err(|e| {
                TestCaseError::fail(format!(
                    "{e}\nat {}\nmodel (either form):\n{text}",
                    state_text(&c.arm, s)
                ))
            })?;
        }
    }
    Ok(())
}

fn run_cases(test: &str, joints: std::ops::RangeInclusive<usize>, cases: u32, seed: u64) {
    let mut runner = TestRunner::new(config(cases, seed));
    let result = runner.run(&case(joints), |c| check_case(&c));
    print_worst(test);
    let (arms, both) = ARMS.with(|a| *a.borrow());
    eprintln!("{test}: {arms} arms checked (with shrinking steps), {both} of them in both forms");
    match result {
        Ok(()) => {}
        Err(TestError::Fail(reason, _)) => panic!("{test}: minimal failing case:\n{reason}"),
        Err(TestError::Abort(reason)) => panic!("{test}: aborted: {reason}"),
    }
}

// Case counts: 128 arms of 1–4 joints, 36 of 5–7, 3 states each, and the 6 arms of `C_ARMS`
// compiled; `PROPTEST_CASES=N` runs N arms in each of the two property tests instead (the same
// seeds, so the default cases are the first N). Each arm is derived in both forms (about 10 ms
// for 1–4 joints, 30–50 ms for 5–7, where the Lagrangian form stops at its budget) and checked
// at its states with finite differences. The counts were 400 and 160 until the warm test run
// had to fit in under a minute, then 160 and 48 until it had to fit in 45 s (issue 21);
// `PROPTEST_CASES=400 cargo test -p arm-tests --test it properties::` runs the first 400
// arms of each seed, the old counts and more. The
// tolerances were chosen on 1500 and 800 arms of the same seeds, where every check but the
// Euler–Lagrange one (230×) kept over 4000× room; `--nocapture` prints the room left.

/// 1–4 joints: the Lagrangian form mostly stays within its budget (on 312 of the first 400
/// arms), so both forms are checked and compared.
#[test]
fn small_random_arms_satisfy_every_identity_in_both_forms() {
    run_cases("1–4 joints", 1..=4, cases(128), 0x5eed_0101);
}

/// 5–7 joints: mostly the recursive form alone (the Lagrangian one stops at its budget on all
/// but 10 of the first 160 arms).
#[test]
fn large_random_arms_satisfy_every_identity() {
    run_cases("5–7 joints", 5..=MAX_JOINTS, cases(36), 0x5eed_0102);
}

/// `default` arms, or `PROPTEST_CASES` when it is set (proptest's own variable).
fn cases(default: u32) -> u32 {
    match std::env::var("PROPTEST_CASES") {
        Ok(v) => v
            .parse()
            .unwrap_or_else(|_| panic!("PROPTEST_CASES must be a whole number, got {v:?}")),
        Err(_) => default,
    }
}

// ---------------------------------------------------------------------------------------------
// Emitted C = emitted Rust, compiled.

/// The emitted text, whether an emitter returns it as a `String` or, where emission can refuse
/// a model, as a `Result` (then the refusal fails the test with the model's RON).
trait EmittedText {
    fn text(self) -> Result<String, String>;
}

impl EmittedText for String {
    fn text(self) -> Result<String, String> {
        Ok(self)
    }
}

impl<E: std::fmt::Debug> EmittedText for Result<String, E> {
    fn text(self) -> Result<String, String> {
        self.map_err(|e| format!("{e:?}"))
    }
}

/// One emitted arm: its name, RON text, analysis and states.
struct Emitted {
    name: String,
    text: String,
    analysis: Analysis,
    states: Vec<[Vec<f64>; 4]>,
}

/// Fixed inputs for the point argument (no random arm has inverse kinematics, so no function
/// reads it today; the drivers pass it anyway).
const POINT: [f64; 3] = [0.2, -0.1, 0.3];

fn argument(kind: SignalKind) -> &'static str {
    match kind {
        SignalKind::Q => "q",
        SignalKind::Qd => "qd",
        SignalKind::Qdd => "qdd",
        SignalKind::Tau => "tau",
        SignalKind::Point => "p",
        other => panic!("a random arm has no controller, but a function reads {other:?}"),
    }
}

/// Numbers as literals that C and Rust both read back to the same `f64`s: Rust's shortest
/// round-trip form, which both compilers round correctly.
fn literals(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:e}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A C `main` that calls every function of every arm at every state and prints a line
/// `arm state function status values…` (%.17g round-trips a double).
fn c_driver(arms: &[Emitted]) -> String {
    let mut out = String::from("#include <stdio.h>\n");
    for a in arms {
        let _ = writeln!(out, "#include \"{}.h\"", a.name);
    }
    out += "\nstatic void print(const double *v, int len) {\n    int i;\n    for (i = 0; i < len; ++i) {\n        printf(\" %.17g\", v[i]);\n    }\n}\n\nint main(void) {\n";
    let _ = writeln!(
        out,
        "    static const double p[3] = {{{}}};",
        literals(&POINT)
    );
    for a in arms {
        for (k, [q, qd, qdd, tau]) in a.states.iter().enumerate() {
            out += "    {\n";
            for (v, x) in [("q", q), ("qd", qd), ("qdd", qdd), ("tau", tau)] {
                let _ = writeln!(
                    out,
                    "        static const double {v}[{}] = {{{}}};",
                    x.len(),
                    literals(x)
                );
            }
            for prog in &a.analysis.functions.programs {
                let mut args: Vec<String> = prog
                    .inputs
                    .iter()
                    .map(|&k| argument(k).to_string())
                    .collect();
                out += "        {\n";
                for (o, output) in prog.outputs.iter().enumerate() {
                    let _ = writeln!(
                        out,
                        "            double o{o}[{}] = {{0}};",
                        output.rows * output.cols
                    );
                    args.push(format!("o{o}"));
                }
                let call = format!("{}_{}({})", a.name, prog.name, args.join(", "));
                if prog.fallible {
                    let _ = writeln!(out, "            int status = {call};");
                } else {
                    let _ = writeln!(out, "            int status = 0;\n            {call};");
                }
                let _ = writeln!(
                    out,
                    "            printf(\"{} {k} {} %d\", status);",
                    a.name, prog.name
                );
                for (o, output) in prog.outputs.iter().enumerate() {
                    let _ = writeln!(
                        out,
                        "            print(o{o}, {});",
                        output.rows * output.cols
                    );
                }
                out += "            printf(\"\\n\");\n        }\n";
            }
            out += "    }\n";
        }
    }
    out += "    (void)p;\n    return 0;\n}\n";
    out
}

/// The same `main` in Rust, over the emitted Rust of every arm (one module each); `{:?}`
/// prints the shortest text that reads back to the same `f64`.
fn rust_driver(arms: &[Emitted]) -> String {
    let mut out = String::from(
        "#![allow(warnings)]\n\
         trait Cells { fn cells(&self, out: &mut Vec<f64>); }\n\
         impl Cells for f64 { fn cells(&self, out: &mut Vec<f64>) { out.push(*self); } }\n\
         impl<T: Cells, const N: usize> Cells for [T; N] {\n    fn cells(&self, out: &mut Vec<f64>) { for x in self { x.cells(out); } }\n}\n\
         fn print<T: Cells>(v: &T) {\n    let mut c = Vec::new();\n    v.cells(&mut c);\n    for x in c { print!(\" {x:?}\"); }\n}\n",
    );
    for a in arms {
        let _ = writeln!(out, "mod {0} {{ include!(\"{0}.rs\"); }}", a.name);
    }
    out += "fn main() {\n";
    let _ = writeln!(out, "    let p: [f64; 3] = [{}];", literals(&POINT));
    for a in arms {
        for (k, [q, qd, qdd, tau]) in a.states.iter().enumerate() {
            out += "    {\n";
            for (v, x) in [("q", q), ("qd", qd), ("qdd", qdd), ("tau", tau)] {
                let _ = writeln!(
                    out,
                    "        let {v}: [f64; {}] = [{}];",
                    x.len(),
                    literals(x)
                );
            }
            for prog in &a.analysis.functions.programs {
                let args: Vec<String> = prog
                    .inputs
                    .iter()
                    .map(|&k| format!("&{}", argument(k)))
                    .collect();
                let call = format!("{}::{}({})", a.name, prog.name, args.join(", "));
                let names: Vec<String> = (0..prog.outputs.len()).map(|o| format!("o{o}")).collect();
                let pattern = if names.len() == 1 {
                    names[0].clone()
                } else {
                    format!("({})", names.join(", "))
                };
                let prints: String = names.iter().map(|o| format!(" print(&{o});")).collect();
                let head = format!("print!(\"{} {k} {}", a.name, prog.name);
                if prog.fallible {
                    let _ = writeln!(
                        out,
                        "        match {call} {{ Ok({pattern}) => {{ {head} 0\");{prints} }} Err(e) => {head} {{}}\", e.code()), }}\n        println!();"
                    );
                } else {
                    let _ = writeln!(
                        out,
                        "        {{ let {pattern} = {call}; {head} 0\");{prints} println!(); }}"
                    );
                }
            }
            out += "    }\n";
        }
    }
    out += "    let _ = p;\n}\n";
    out
}

/// Runs a driver and reads its lines: (arm, state, function) → (status, values).
fn outputs(exe: &std::path::Path) -> BTreeMap<(String, usize, String), (i32, Vec<f64>)> {
    let run = Command::new(exe)
        .output()
        .unwrap_or_else(|e| panic!("run {}: {e}", exe.display()));
    assert!(
        run.status.success(),
        "{} failed: {}",
        exe.display(),
        String::from_utf8_lossy(&run.stderr)
    );
    let text = String::from_utf8(run.stdout).expect("utf-8");
    text.lines()
        .map(|line| {
            let mut w = line.split_whitespace();
            let mut next = || {
                w.next()
                    .unwrap_or_else(|| panic!("short line `{line}`"))
                    .to_string()
            };
            let (arm, state, function, status) = (next(), next(), next(), next());
            let values = w
                .map(|x| {
                    x.parse::<f64>()
                        .unwrap_or_else(|e| panic!("`{x}` in `{line}`: {e}"))
                })
                .collect();
            (
                (arm, state.parse().expect("state"), function),
                (status.parse().expect("status"), values),
            )
        })
        .collect()
}

fn compile(what: &str, mut command: Command) {
    let out = command
        .output()
        .unwrap_or_else(|e| panic!("run the {what} compiler: {e}"));
    assert!(
        out.status.success(),
        "the {what} of the random arms does not compile:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// rustc of this toolchain: beside the cargo that builds the tests, else on the PATH.
fn rustc() -> std::path::PathBuf {
    let beside = std::path::Path::new(env!("CARGO")).with_file_name("rustc");
    if beside.exists() {
        beside
    } else {
        "rustc".into()
    }
}

/// One test on purpose (a long one): it emits, compiles and runs C and Rust for the same
/// random arms in one pass, so the two compilers run once and in parallel.
#[test]
fn emitted_c_equals_emitted_rust_on_random_arms() {
    let mut runner = TestRunner::new(config(1, 0x5eed_00c0));
    let mut arms = Vec::new();
    for (k, joints) in C_ARMS.into_iter().enumerate() {
        let c = case(joints..=joints)
            .new_tree(&mut runner)
            .expect("a random arm")
            .current();
        let name = format!("random_arm{k}");
        let text = c.arm.ron(&name, Derivation::Auto);
        let model = Model::parse(&text, &format!("{name}.ron"))
            .unwrap_or_else(|e| panic!("invalid random arm: {e}\n{text}"));
        let analysis = analyze(model);
        let states = c.states.iter().map(|s| c.arm.vectors(s)).collect();
        arms.push(Emitted {
            name,
            text,
            analysis,
            states,
        });
    }
    // One directory per process: other runs may share the target directory. Removed when the
    // test passes, kept (and named) when it fails.
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("properties_random_arms_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temporary directory");
    for a in &arms {
        let header = c::emit(
            &a.analysis,
            &COptions {
                precision: Precision::F64,
            },
        )
        .text()
        .unwrap_or_else(|e| panic!("C emission failed: {e}\n{}", a.text));
        std::fs::write(dir.join(format!("{}.h", a.name)), header).expect("write header");
        let items = rust::emit(
            &a.analysis,
            &RustOptions {
                precision: Precision::F64,
                libm: false,
            },
        )
        .text()
        .unwrap_or_else(|e| panic!("Rust emission failed: {e}\n{}", a.text));
        std::fs::write(dir.join(format!("{}.rs", a.name)), items).expect("write Rust");
    }
    std::fs::write(dir.join("driver.c"), c_driver(&arms)).expect("write the C driver");
    std::fs::write(dir.join("driver.rs"), rust_driver(&arms)).expect("write the Rust driver");
    let (c_exe, rust_exe) = (dir.join("driver_c"), dir.join("driver_rust"));
    // Both at -O0 (the quickest to compile); -ffp-contract=off keeps C from fusing a·b + c
    // (Rust never does): both then round every operation as the program says.
    // The header's `sincos` kernel is the arithmetic of the Rust's and the interpreter's
    // (program/trig.rs), so without contraction the three agree to the bit. ARMTEST_CC is
    // the compiler build.rs compiled every model's header with, so it exists wherever this
    // test builds (without one, the build fails); rustc comes with cargo.
    let mut cc = Command::new(env!("ARMTEST_CC"));
    cc.args([
        "-std=c99",
        "-Wall",
        "-Wextra",
        "-Werror",
        "-pedantic",
        "-O0",
        "-ffp-contract=off",
    ])
    .arg("-I")
    .arg(&dir)
    .arg(dir.join("driver.c"))
    .arg("-o")
    .arg(&c_exe)
    .arg("-lm");
    let mut rs = Command::new(rustc());
    rs.args([
        "--edition",
        "2021",
        "-C",
        "opt-level=0",
        "-C",
        "debuginfo=0",
        "-o",
    ])
    .arg(&rust_exe)
    .arg(dir.join("driver.rs"));
    // The two compilers in parallel.
    std::thread::scope(|s| {
        let c = s.spawn(|| compile("C", cc));
        compile("Rust", rs);
        c.join().expect("the C compile");
    });
    let (from_c, from_rust) = (outputs(&c_exe), outputs(&rust_exe));
    let mut failures = Vec::new();
    let mut compared = 0;
    for a in &arms {
        let mut bad = Vec::new();
        for (k, [q, qd, qdd, tau]) in a.states.iter().enumerate() {
            let inputs = Inputs {
                q,
                qd,
                qdd,
                tau,
                point: &POINT,
                ..Default::default()
            };
            for prog in &a.analysis.functions.programs {
                let key = (a.name.clone(), k, prog.name.clone());
                let (Some(c_out), Some(r_out)) = (from_c.get(&key), from_rust.get(&key)) else {
                    bad.push(format!(
                        "{} at state {k}: missing from a driver's output",
                        prog.name
                    ));
                    continue;
                };
                compared += 1;
                // Bit for bit: the emitters print the interpreter's program, one statement per
                // operation in its order, every operation is IEEE-rounded alike in C (no
                // contraction), Rust and the interpreter, all three take the same sines and
                // cosines from the same kernel arithmetic and call the same libm otherwise.
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                if c_out.0 != r_out.0 || bits(&c_out.1) != bits(&r_out.1) {
                    bad.push(format!(
                        "{} at state {k}: C gives status {} {:?}, Rust status {} {:?}",
                        prog.name, c_out.0, c_out.1, r_out.0, r_out.1
                    ));
                }
                match prog.run(&inputs) {
                    Ok(want) if r_out.0 == 0 && bits(&r_out.1) == bits(&want.concat()) => {}
                    Ok(want) => bad.push(format!(
                        "{} at state {k}: the interpreter gives {:?}, the emitted Rust status {} {:?}",
                        prog.name,
                        want.concat(),
                        r_out.0,
                        r_out.1
                    )),
                    Err(e) => bad.push(format!(
                        "{} at state {k}: the interpreter failed: {e:?}",
                        prog.name
                    )),
                }
            }
            if !bad.is_empty() {
                failures.push(format!(
                    "{}: at q = {q:?}, qd = {qd:?}, qdd = {qdd:?}, tau = {tau:?}:\n  {}\nmodel:\n{}",
                    a.name,
                    bad.join("\n  "),
                    a.text
                ));
                bad.clear();
            }
        }
    }
    assert!(
        failures.is_empty(),
        "emitted C, emitted Rust and the interpreter differ (files in {}):\n{}",
        dir.display(),
        failures.join("\n\n")
    );
    assert_eq!(compared, from_c.len(), "every line of the drivers compared");
    assert_eq!(
        compared,
        from_rust.len(),
        "every line of the drivers compared"
    );
    let joints: Vec<usize> = arms.iter().map(|a| a.analysis.model.dof()).collect();
    eprintln!("C = Rust = interpreter, bit for bit: {compared} calls on arms of {joints:?} joints");
    let _ = std::fs::remove_dir_all(&dir);
}
