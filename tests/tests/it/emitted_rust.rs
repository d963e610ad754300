//! The emitted Rust (compiled in `arm-generated` through the build.rs API) computes what the
//! interpreter computes, and its Jacobians and linearisation agree with central finite
//! differences of the emitted functions themselves.

use arm_codegen::program::Inputs;
use arm_tests::{random_vec, rng, Arm};

/// Flattens an emitted function's return value to its outputs, each row-major.
trait Flat {
    fn flat(&self) -> Vec<f64>;
}
impl Flat for f64 {
    fn flat(&self) -> Vec<f64> {
        vec![*self]
    }
}
impl<T: Flat, const K: usize> Flat for [T; K] {
    fn flat(&self) -> Vec<f64> {
        self.iter().flat_map(Flat::flat).collect()
    }
}

fn arr<const N: usize>(v: &[f64]) -> [f64; N] {
    v.try_into().expect("length N")
}

/// Every emitted function of a module as `(name, fn(q, qd, qdd, tau) -> Option<outputs>)`.
macro_rules! emitted {
    ($m:ident, ik, control) => {{
        let (name, mut table) = emitted!($m, ik);
        use arm_generated::$m as m;
        type F = fn(&[f64], &[f64], &[f64], &[f64]) -> Option<Vec<Vec<f64>>>;
        // Control functions read x = [q; qd], x_ref = [qdd; tau] and g_ref = tau.
        let x = |a: &[f64], b: &[f64]| -> [f64; 2 * m::DOF] { arr(&[a, b].concat()) };
        let _ = x;
        let ff: F = |_, _, a, t| {
            Some(vec![m::control_feedforward(&arr::<{ 2 * m::DOF }>(
                &[a, t].concat(),
            ))
            .flat()])
        };
        let tick: F = |q, v, a, t| {
            Some(vec![m::control_tick(
                &arr::<{ 2 * m::DOF }>(&[q, v].concat()),
                &arr::<{ 2 * m::DOF }>(&[a, t].concat()),
                &arr::<{ m::DOF }>(t),
            )
            .flat()])
        };
        let step: F = |q, v, a, t| {
            Some(vec![m::control_step(
                &arr::<{ 2 * m::DOF }>(&[q, v].concat()),
                &arr::<{ 2 * m::DOF }>(&[a, t].concat()),
            )
            .flat()])
        };
        table.push(("control_feedforward", ff));
        table.push(("control_tick", tick));
        table.push(("control_step", step));
        (name, table)
    }};
    ($m:ident, ik) => {{
        let (name, mut table) = emitted!($m);
        use arm_generated::$m as m;
        let ik: fn(&[f64], &[f64], &[f64], &[f64]) -> Option<Vec<Vec<f64>>> = |q, _, _, _| {
            m::inverse_kinematics(&arr::<3>(&q[..3]))
                .ok()
                .map(|x| vec![x.flat()])
        };
        let at = table
            .iter()
            .position(|f| f.0 == "forward_kinematics")
            .expect("fk");
        table.insert(at, ("inverse_kinematics", ik));
        (name, table)
    }};
    ($m:ident) => {{
        use arm_generated::$m as m;
        const N: usize = m::DOF;
        type F = fn(&[f64], &[f64], &[f64], &[f64]) -> Option<Vec<Vec<f64>>>;
        let table: Vec<(&str, F)> = vec![
            ("mass_matrix", |q, _, _, _| {
                Some(vec![m::mass_matrix(&arr::<N>(q)).flat()])
            }),
            ("coriolis", |q, v, _, _| {
                Some(vec![m::coriolis(&arr::<N>(q), &arr::<N>(v)).flat()])
            }),
            ("coriolis_matrix", |q, v, _, _| {
                Some(vec![m::coriolis_matrix(&arr::<N>(q), &arr::<N>(v)).flat()])
            }),
            ("gravity", |q, _, _, _| {
                Some(vec![m::gravity(&arr::<N>(q)).flat()])
            }),
            ("kinetic_energy", |q, v, _, _| {
                Some(vec![m::kinetic_energy(&arr::<N>(q), &arr::<N>(v)).flat()])
            }),
            ("potential_energy", |q, _, _, _| {
                Some(vec![m::potential_energy(&arr::<N>(q)).flat()])
            }),
            ("lagrangian", |q, v, _, _| {
                Some(vec![m::lagrangian(&arr::<N>(q), &arr::<N>(v)).flat()])
            }),
            ("mass_coriolis_gravity", |q, v, _, _| {
                let (a, b, c) = m::mass_coriolis_gravity(&arr::<N>(q), &arr::<N>(v));
                Some(vec![a.flat(), b.flat(), c.flat()])
            }),
            ("nonlinear_effects", |q, v, _, _| {
                Some(vec![m::nonlinear_effects(&arr::<N>(q), &arr::<N>(v)).flat()])
            }),
            ("inverse_dynamics", |q, v, a, _| {
                Some(vec![m::inverse_dynamics(
                    &arr::<N>(q),
                    &arr::<N>(v),
                    &arr::<N>(a),
                )
                .flat()])
            }),
            ("forward_dynamics", |q, v, _, t| {
                m::forward_dynamics(&arr::<N>(q), &arr::<N>(v), &arr::<N>(t))
                    .ok()
                    .map(|x| vec![x.flat()])
            }),
            ("gravity_jacobian", |q, _, _, _| {
                Some(vec![m::gravity_jacobian(&arr::<N>(q)).flat()])
            }),
            ("coriolis_jacobians", |q, v, _, _| {
                let (a, b) = m::coriolis_jacobians(&arr::<N>(q), &arr::<N>(v));
                Some(vec![a.flat(), b.flat()])
            }),
            ("linearize", |q, v, _, t| {
                m::linearize(&arr::<N>(q), &arr::<N>(v), &arr::<N>(t))
                    .ok()
                    .map(|(a, b)| vec![a.flat(), b.flat()])
            }),
            ("aba_derivatives", |q, v, _, t| {
                m::aba_derivatives(&arr::<N>(q), &arr::<N>(v), &arr::<N>(t))
                    .ok()
                    .map(|(a, b, c)| vec![a.flat(), b.flat(), c.flat()])
            }),
            ("forward_kinematics", |q, _, _, _| {
                Some(vec![m::forward_kinematics(&arr::<N>(q)).flat()])
            }),
            ("end_effector_jacobian", |q, _, _, _| {
                Some(vec![m::end_effector_jacobian(&arr::<N>(q)).flat()])
            }),
        ];
        (stringify!($m), table)
    }};
}

/// A table with the identification functions appended (emitted after all others).
macro_rules! with_regressors {
    ($m:ident, $table:expr) => {{
        let (name, mut table): Table = $table;
        use arm_generated::$m as m;
        const N: usize = m::DOF;
        table.push(("regressor", |q, v, a, _| {
            Some(vec![
                m::regressor(&arr::<N>(q), &arr::<N>(v), &arr::<N>(a)).flat()
            ])
        }));
        table.push(("base_regressor", |q, v, a, _| {
            Some(vec![m::base_regressor(
                &arr::<N>(q),
                &arr::<N>(v),
                &arr::<N>(a),
            )
            .flat()])
        }));
        (name, table)
    }};
}

/// A model's name and its emitted functions.
type Table = (
    &'static str,
    Vec<(
        &'static str,
        fn(&[f64], &[f64], &[f64], &[f64]) -> Option<Vec<Vec<f64>>>,
    )>,
);

fn all_models() -> Vec<Table> {
    vec![
        with_regressors!(pendulum, emitted!(pendulum)),
        with_regressors!(planar2, emitted!(planar2)),
        with_regressors!(sofyan3dof, emitted!(sofyan3dof, ik, control)),
    ]
}

#[test]
fn every_model_is_covered() {
    let covered: Vec<&str> = all_models().iter().map(|m| m.0).collect();
    assert_eq!(
        covered,
        arm_tests::model_names(),
        "add the new model to all_models()"
    );
    for (name, table) in all_models() {
        let arm = Arm::new(name);
        let emitted: Vec<&str> = table.iter().map(|f| f.0).collect();
        let programs: Vec<&str> = arm
            .analysis
            .functions
            .programs
            .iter()
            .map(|p| p.name.as_str())
            .collect();
        assert_eq!(
            emitted, programs,
            "{name}: the test table must list every emitted function"
        );
    }
}

#[test]
fn emitted_rust_equals_the_interpreter() {
    let mut worst: f64 = 0.0;
    for (name, table) in all_models() {
        let arm = Arm::new(name);
        let n = arm.dof();
        let mut r = rng(40);
        for _ in 0..100 {
            let (q, qd) = (random_vec(&mut r, n, 3.0), random_vec(&mut r, n, 2.0));
            let (qdd, tau) = (random_vec(&mut r, n, 5.0), random_vec(&mut r, n, 5.0));
            for (f, call) in &table {
                // Inverse kinematics reads a point: use q's first three entries, scaled into
                // the workspace of a ~0.35 m arm.
                let point: Vec<f64> = q.iter().chain(&qd).take(3).map(|v| v * 0.06).collect();
                let (x, x_ref) = (
                    [q.clone(), qd.clone()].concat(),
                    [qdd.clone(), tau.clone()].concat(),
                );
                let inputs = Inputs {
                    q: &q,
                    qd: &qd,
                    qdd: &qdd,
                    tau: &tau,
                    point: &point,
                    x: &x,
                    x_ref: &x_ref,
                    g_ref: &tau,
                };
                let q = if *f == "inverse_kinematics" {
                    point.clone()
                } else {
                    q.clone()
                };
                let interpreted = arm.analysis.functions.get(f).unwrap().run(&inputs).ok();
                let compiled = call(&q, &qd, &qdd, &tau);
                let (Some(a), Some(b)) = (&interpreted, &compiled) else {
                    assert_eq!(
                        interpreted.is_some(),
                        compiled.is_some(),
                        "{name}::{f}: guard outcome differs"
                    );
                    continue;
                };
                for (x, y) in a.iter().flatten().zip(b.iter().flatten()) {
                    let err = (x - y).abs() / x.abs().max(1.0);
                    worst = worst.max(err);
                    assert!(
                        err <= 1e-12,
                        "{name}::{f} at q={q:?}: interpreter {x}, emitted {y}"
                    );
                }
            }
        }
    }
    eprintln!("largest relative difference emitted vs interpreter: {worst:e}");
}

/// Central difference of a vector function along coordinate k.
fn fd(f: impl Fn(&[f64]) -> Vec<f64>, x: &[f64], k: usize, h: f64) -> Vec<f64> {
    let (mut p, mut m) = (x.to_vec(), x.to_vec());
    p[k] += h;
    m[k] -= h;
    f(&p)
        .iter()
        .zip(f(&m))
        .map(|(a, b)| (a - b) / (2.0 * h))
        .collect()
}

fn assert_column(what: &str, exact: &[f64], approx: &[f64], scale: f64) {
    for (i, (e, a)) in exact.iter().zip(approx).enumerate() {
        // h = 1e-6: truncation ~h²·f''' and rounding ~eps·|f|/h, both ≲ 1e-9 of the scale.
        assert!(
            (e - a).abs() <= 1e-6 * scale.max(1.0),
            "{what}[{i}]: symbolic {e}, finite difference {a}"
        );
    }
}

macro_rules! jacobian_checks {
    ($m:ident) => {{
        use arm_generated::$m as m;
        const N: usize = m::DOF;
        let mut r = rng(41);
        for _ in 0..40 {
            let q: [f64; N] = arr(&random_vec(&mut r, N, 3.0));
            let qd: [f64; N] = arr(&random_vec(&mut r, N, 2.0));
            let tau: [f64; N] = arr(&random_vec(&mut r, N, 2.0));
            let h = 1e-6;
            let gj = m::gravity_jacobian(&q);
            let (cq, cqd) = m::coriolis_jacobians(&q, &qd);
            let Ok((a, b)) = m::linearize(&q, &qd, &tau) else {
                continue;
            };
            let fd_of_forward = |x: &[f64]| -> Vec<f64> {
                let (qq, vv) = x.split_at(N);
                let acc = m::forward_dynamics(&arr(qq), &arr(vv), &tau).expect("regular");
                vv.iter().copied().chain(acc).collect()
            };
            let x: Vec<f64> = q.iter().chain(&qd).copied().collect();
            let scale = a.iter().flatten().fold(0.0_f64, |s, v| s.max(v.abs()));
            for k in 0..N {
                let col: Vec<f64> = (0..N).map(|i| gj[i][k]).collect();
                assert_column(
                    "dG/dq",
                    &col,
                    &fd(|x| m::gravity(&arr(x)).to_vec(), &q, k, h),
                    1.0,
                );
                let col: Vec<f64> = (0..N).map(|i| cq[i][k]).collect();
                assert_column(
                    "d(Cqd)/dq",
                    &col,
                    &fd(|x| m::coriolis(&arr(x), &qd).to_vec(), &q, k, h),
                    1.0,
                );
                let col: Vec<f64> = (0..N).map(|i| cqd[i][k]).collect();
                assert_column(
                    "d(Cqd)/dqd",
                    &col,
                    &fd(|v| m::coriolis(&q, &arr(v)).to_vec(), &qd, k, h),
                    1.0,
                );
                let col: Vec<f64> = (0..N).map(|i| b[N + i][k]).collect();
                let dtau = fd(
                    |t| {
                        m::forward_dynamics(&q, &qd, &arr(t))
                            .expect("regular")
                            .to_vec()
                    },
                    &tau,
                    k,
                    h,
                );
                assert_column("B", &col, &dtau, scale);
            }
            for k in 0..2 * N {
                let col: Vec<f64> = (0..2 * N).map(|i| a[i][k]).collect();
                assert_column(
                    concat!(stringify!($m), " A"),
                    &col,
                    &fd(fd_of_forward, &x, k, h),
                    scale,
                );
            }
        }
    }};
}

#[test]
fn jacobians_and_linearisation_match_finite_differences() {
    jacobian_checks!(pendulum);
    jacobian_checks!(planar2);
    jacobian_checks!(sofyan3dof);
}

/// The trig rule of the generated code, asserted from the programs' op counts: a function
/// calls sin and cos at most once per distinct angle and at most twice per joint in all;
/// an angle sum is either built from products by the addition theorems or, where the stated
/// cost model (`TRIG_COST` flops per call) makes it cheaper, one call on q_a + q_b; nothing
/// else transcendental is called.
#[test]
fn at_most_one_sin_and_one_cos_per_joint() {
    use arm_codegen::program::Op;
    for name in arm_tests::model_names() {
        let arm = Arm::new(&name);
        for p in &arm.analysis.functions.programs {
            let c = p.op_counts();
            assert!(
                c.trig <= 2 * arm.dof(),
                "{name}::{}: {} trig calls for {} joints",
                p.name,
                c.trig,
                arm.dof()
            );
            if p.name == "inverse_kinematics" {
                // One inverse-trigonometric call per angle (atan2 for the yaw and the
                // shoulder, acos for the elbow: the cheaper of the two on the AVR), two roots.
                let calls = |f: arm_codegen::expr::Func| {
                    p.ops
                        .iter()
                        .filter(|op| matches!(op, Op::Call(g, _) if *g == f))
                        .count()
                };
                assert!(
                    c.other_calls == 3 && c.sqrts <= 2 && c.trig == 0,
                    "{name}::{}: {c:?}",
                    p.name
                );
                assert_eq!(
                    calls(arm_codegen::expr::Func::Atan2),
                    2,
                    "{name}::{}",
                    p.name
                );
                assert_eq!(
                    calls(arm_codegen::expr::Func::Acos),
                    1,
                    "{name}::{}",
                    p.name
                );
                continue;
            }
            // The regressors' Coulomb columns are tanh(q̇_j / ε), one call per joint.
            let tanh = p
                .ops
                .iter()
                .filter(|op| matches!(op, Op::Call(arm_codegen::expr::Func::Tanh, _)))
                .count();
            let coulomb = if p.name.ends_with("regressor") {
                arm.dof()
            } else {
                0
            };
            assert_eq!(tanh, coulomb, "{name}::{}: tanh calls", p.name);
            assert_eq!(c.other_calls + c.sqrts, coulomb, "{name}::{}", p.name);
            let mut seen = std::collections::BTreeSet::new();
            for op in &p.ops {
                if let Op::Call(f, args) = op {
                    if *f == arm_codegen::expr::Func::Tanh {
                        continue;
                    }
                    assert!(
                        seen.insert((f.name(), args.clone())),
                        "{name}::{}: {} called twice on one argument",
                        p.name,
                        f.name()
                    );
                    // the argument is a joint angle, or a sum of joint angles
                    let mut stack = vec![args[0]];
                    while let Some(t) = stack.pop() {
                        match &p.ops[t.0 as usize] {
                            // a joint angle: q, or the position part of x or x_ref
                            Op::Input(s) => {
                                use arm_codegen::expr::SignalKind::{Reference, State, Q};
                                assert!(
                                    s.kind == Q
                                        || (matches!(s.kind, State | Reference)
                                            && (s.index as usize) < arm.dof()),
                                    "{name}::{}: trig of {s:?}",
                                    p.name
                                );
                            }
                            Op::Add(a, b) => stack.extend([*a, *b]),
                            other => {
                                panic!("{name}::{}: trig of a computed value {other:?}", p.name)
                            }
                        }
                    }
                }
            }
        }
    }
}
