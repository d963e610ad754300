//! `arm_model!` and `build.rs` give the same code for the paper's arm: every function of
//! `via_macro::sofyan3dof` returns the same bits as the one of `sofyan3dof` at 100 seeded
//! random states (and at a singular one, where both must fail alike), and every constant is
//! equal. A last test reads the file build.rs wrote, so an item added to the emitter cannot be
//! left out of the comparison.

use arm_generated::sofyan3dof as build;
use arm_generated::via_macro::sofyan3dof as mac;
use rand::{rngs::StdRng, Rng, SeedableRng};

const N: usize = build::DOF;

/// What a call returned, as bits: `f64::to_bits` of every number in order, or the error.
#[derive(Debug, PartialEq, Eq)]
enum Outcome {
    Value(Vec<u64>),
    Error(String),
}

trait Bits {
    fn push_bits(&self, out: &mut Vec<u64>);

    fn bits(&self) -> Vec<u64> {
        let mut out = Vec::new();
        self.push_bits(&mut out);
        out
    }
}

impl Bits for f64 {
    fn push_bits(&self, out: &mut Vec<u64>) {
        out.push(self.to_bits());
    }
}

impl<T: Bits, const K: usize> Bits for [T; K] {
    fn push_bits(&self, out: &mut Vec<u64>) {
        self.iter().for_each(|x| x.push_bits(out));
    }
}

impl<A: Bits, B: Bits> Bits for (A, B) {
    fn push_bits(&self, out: &mut Vec<u64>) {
        self.0.push_bits(out);
        self.1.push_bits(out);
    }
}

impl<A: Bits, B: Bits, C: Bits> Bits for (A, B, C) {
    fn push_bits(&self, out: &mut Vec<u64>) {
        self.0.push_bits(out);
        self.1.push_bits(out);
        self.2.push_bits(out);
    }
}

fn outcome<T: Bits, E: std::fmt::Debug>(result: Result<T, E>) -> Outcome {
    match result {
        Ok(v) => Outcome::Value(v.bits()),
        // The error types are distinct (one per module); their Debug text is the same.
        Err(e) => Outcome::Error(format!("{e:?}")),
    }
}

fn infallible<T>(v: T) -> Result<T, std::convert::Infallible> {
    Ok(v)
}

fn fallible<T, E>(r: Result<T, E>) -> Result<T, E> {
    r
}

/// The arguments of every generated function, named like their parameters.
struct State {
    q: [f64; N],
    qd: [f64; N],
    qdd: [f64; N],
    tau: [f64; N],
    p: [f64; 3],
    x: [f64; 2 * N],
    x_ref: [f64; 2 * N],
    g_ref: [f64; N],
}

impl State {
    fn random(rng: &mut StdRng) -> Self {
        let mut uniform = |scale: f64| rng.gen_range(-scale..scale);
        let pi = std::f64::consts::PI;
        State {
            q: std::array::from_fn(|_| uniform(pi)),
            qd: std::array::from_fn(|_| uniform(3.0)),
            qdd: std::array::from_fn(|_| uniform(5.0)),
            tau: std::array::from_fn(|_| uniform(2.0)),
            // Some targets are out of reach (the arm spans about 0.35 m): both must fail alike.
            p: std::array::from_fn(|_| uniform(0.4)),
            x: std::array::from_fn(|i| uniform(if i < N { pi } else { 3.0 })),
            x_ref: std::array::from_fn(|i| uniform(if i < N { pi } else { 3.0 })),
            g_ref: std::array::from_fn(|_| uniform(1.0)),
        }
    }

    fn at(q: [f64; N]) -> Self {
        let mut x = [0.0; 2 * N];
        x[..N].copy_from_slice(&q);
        State {
            q,
            qd: [0.0; N],
            qdd: [0.0; N],
            tau: [0.0; N],
            p: [0.2, 0.0, 0.1],
            x,
            x_ref: x,
            g_ref: [0.0; N],
        }
    }
}

/// Calls one function of both modules with the same arguments, asserts equal bits and
/// records the name.
macro_rules! same {
    ($called:ident, $s:ident, $wrap:ident, $f:ident($($arg:ident),*)) => {{
        let a = outcome($wrap(build::$f($(&$s.$arg),*)));
        let b = outcome($wrap(mac::$f($(&$s.$arg),*)));
        assert_eq!(a, b, "{} differs at q = {:?}, q̇ = {:?}", stringify!($f), $s.q, $s.qd);
        $called.push(stringify!($f));
        a
    }};
}

/// Every function of the model at one state; returns the names called and whether
/// forward dynamics failed there.
fn compare(s: &State) -> (Vec<&'static str>, bool) {
    let mut called = Vec::new();
    same!(called, s, infallible, mass_matrix(q));
    same!(called, s, infallible, coriolis(q, qd));
    same!(called, s, infallible, coriolis_matrix(q, qd));
    same!(called, s, infallible, gravity(q));
    same!(called, s, infallible, kinetic_energy(q, qd));
    same!(called, s, infallible, potential_energy(q));
    same!(called, s, infallible, lagrangian(q, qd));
    same!(called, s, infallible, nonlinear_effects(q, qd));
    same!(called, s, infallible, mass_coriolis_gravity(q, qd));
    same!(called, s, infallible, inverse_dynamics(q, qd, qdd));
    let forward = same!(called, s, fallible, forward_dynamics(q, qd, tau));
    same!(called, s, infallible, gravity_jacobian(q));
    same!(called, s, infallible, coriolis_jacobians(q, qd));
    same!(called, s, fallible, linearize(q, qd, tau));
    same!(called, s, fallible, aba_derivatives(q, qd, tau));
    same!(called, s, fallible, inverse_kinematics(p));
    same!(called, s, infallible, forward_kinematics(q));
    same!(called, s, infallible, end_effector_jacobian(q));
    same!(called, s, infallible, control_feedforward(x_ref));
    same!(called, s, infallible, control_tick(x, x_ref, g_ref));
    same!(called, s, infallible, control_step(x, x_ref));
    same!(called, s, infallible, regressor(q, qd, qdd));
    same!(called, s, infallible, base_regressor(q, qd, qdd));
    // The hand-written controller API: a cached reference and its tick.
    let (a, b) = (build::set_reference(&s.x_ref), mac::set_reference(&s.x_ref));
    assert_eq!(
        (a.x_ref, a.g_ref).bits(),
        (b.x_ref, b.g_ref).bits(),
        "set_reference differs at {:?}",
        s.x_ref
    );
    assert_eq!(
        a.control(&s.x).bits(),
        b.control(&s.x).bits(),
        "Reference::control differs at {:?}",
        s.x
    );
    called.push("set_reference");
    (called, matches!(forward, Outcome::Error(_)))
}

/// Every constant of the model, compared; returns the names.
fn compare_constants() -> Vec<&'static str> {
    let mut compared = Vec::new();
    macro_rules! equal {
        ($($name:ident),*) => {$(
            assert_eq!(mac::$name, build::$name, "{} differs", stringify!($name));
            compared.push(stringify!($name));
        )*};
    }
    macro_rules! same_bits {
        ($($name:ident),*) => {$(
            assert_eq!(mac::$name.bits(), build::$name.bits(), "{} differs", stringify!($name));
            compared.push(stringify!($name));
        )*};
    }
    equal!(MODEL, DOF, JOINT_NAMES, GAIN_TABLE_NAMES);
    same_bits!(
        GRAVITY,
        FRICTION,
        ARMATURE,
        K,
        Q_STAR,
        U_STAR,
        SAMPLE_PERIOD,
        GAIN_TABLE_Q,
        GAIN_TABLE
    );
    compared
}

#[test]
fn every_function_gives_the_same_bits_at_random_states() {
    let mut rng = StdRng::seed_from_u64(0x5eed_a4e1);
    let mut singular = 0;
    for _ in 0..100 {
        let (_, failed) = compare(&State::random(&mut rng));
        singular += usize::from(failed);
    }
    assert_eq!(singular, 0, "forward dynamics failed at random states");
}

#[test]
fn both_fail_alike_where_the_mass_matrix_is_singular() {
    // Upper arm and forearm straight up: every mass lies on the yaw axis, so M11 = 0.
    let (_, failed) = compare(&State::at([0.0, std::f64::consts::FRAC_PI_2, 0.0]));
    assert!(
        failed,
        "forward dynamics should report the singular mass matrix"
    );
}

#[test]
fn the_constants_are_equal() {
    compare_constants();
    let pivot = 2;
    assert_eq!(
        format!("{:?}", mac::SingularMassMatrix { pivot }),
        format!("{:?}", build::SingularMassMatrix { pivot })
    );
    assert_eq!(
        mac::SingularMassMatrix { pivot }.code(),
        build::SingularMassMatrix { pivot }.code()
    );
    assert_eq!(
        mac::Unreachable { code: 1 }.code(),
        build::Unreachable { code: 1 }.code()
    );
}

#[test]
fn the_comparison_covers_every_item_build_rs_wrote() {
    // prettyplease puts top-level items at column 0.
    let file = include_str!(concat!(env!("OUT_DIR"), "/sofyan3dof.rs"));
    let mut generated: Vec<&str> = file
        .lines()
        .filter_map(|l| {
            l.strip_prefix("pub fn ")
                .or_else(|| l.strip_prefix("pub const "))
        })
        .map(|rest| {
            rest.split(|c: char| !(c.is_alphanumeric() || c == '_'))
                .next()
                .unwrap_or("")
        })
        .collect();
    let (mut covered, _) = compare(&State::at([0.0; N]));
    covered.extend(compare_constants());
    generated.sort_unstable();
    covered.sort_unstable();
    assert_eq!(
        covered, generated,
        "an item was added to or removed from the generated module: update this test"
    );
}

/// `precision = f32` through the macro gives f32 code that agrees with the f64 code of the
/// same model to float rounding.
#[test]
fn the_macros_f32_setting_gives_f32_code() {
    use arm_generated::via_macro_f32::pendulum as single;
    for q in [-2.0f32, -0.3, 0.0, 0.7, 2.5] {
        let g: [f32; 1] = single::gravity(&[q]);
        let want = arm_generated::pendulum::gravity(&[f64::from(q)]);
        assert!(
            (f64::from(g[0]) - want[0]).abs() <= 1e-6 * want[0].abs().max(1.0),
            "q = {q}: {} vs {}",
            g[0],
            want[0]
        );
    }
}
