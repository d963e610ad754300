//! Tests of the excitation design and its CSV, on the hand-derived arms of `identify::test_arms`.

use super::*;
use crate::identify::test_arms::*;
use crate::identify::{BaseRegressor, JointLimits};

/// The friction-free power balance: d/dt E = q̇ · Y_b β along a trajectory.
fn check_energy(
    y: &dyn BaseRegressor,
    beta: &[f64],
    energy: fn(&[f64], &[f64], &[f64]) -> f64,
    f: &Fourier,
) {
    let (n, r) = (y.dof(), y.base_count());
    let mut b = beta.to_vec();
    let friction = r - 2 * n..r;
    b[friction].iter_mut().for_each(|v| *v = 0.0);
    let mut row = vec![0.0; n * r];
    let h = 1e-5;
    for i in 0..7 {
        let t = 0.37 * i as f64;
        let (m, p, c) = (f.state(t - h), f.state(t + h), f.state(t));
        let de = (energy(&b, &p.q, &p.qd) - energy(&b, &m.q, &m.qd)) / (2.0 * h);
        y.eval(&c.q, &c.qd, &c.qdd, &mut row);
        let power: f64 = (0..n)
            .map(|j| {
                c.qd[j]
                    * row[j * r..(j + 1) * r]
                        .iter()
                        .zip(&b)
                        .map(|(y, b)| y * b)
                        .sum::<f64>()
            })
            .sum();
        assert!(
            (de - power).abs() < 1e-7,
            "t = {t}: dE/dt {de} vs q̇·τ {power}"
        );
    }
}

fn moving(n: usize) -> Fourier {
    Fourier {
        period: 3.0,
        q0: vec![0.2; n],
        a: (0..n).map(|j| vec![0.5, -0.3 + 0.1 * j as f64]).collect(),
        b: (0..n).map(|j| vec![0.2 * j as f64 - 0.1, 0.4]).collect(),
    }
}

#[test]
fn hand_regressors_balance_energy() {
    check_energy(&Pendulum, &PENDULUM_BETA, pendulum_energy, &moving(1));
    check_energy(&Planar2R, &PLANAR_BETA, planar_energy, &moving(2));
}

fn planar_limits() -> Vec<JointLimits> {
    vec![
        JointLimits {
            position: Some((-1.0, 2.0)),
            velocity: Some(1.5),
            acceleration: Some(6.0),
            effort: Some(3.2),
        },
        JointLimits {
            position: Some((-2.0, 0.5)),
            velocity: None,
            acceleration: Some(8.0),
            effort: Some(1.2),
        },
    ]
}

fn quick(start: Option<Fourier>) -> ExciteOptions {
    ExciteOptions {
        period: 5.0,
        harmonics: 3,
        samples: 40,
        budget: 16_000,
        start,
        ..ExciteOptions::default()
    }
}

#[test]
fn every_sample_is_inside_every_limit() {
    let d = design_excitation(&Planar2R, &PLANAR_BETA, &planar_limits(), &quick(None)).unwrap();
    let limits = planar_limits();
    let mut row = vec![0.0; 22];
    // Inside with the 5 % margin, up to the grid's slack (0.12 % for q, q̇, q̈; the effort,
    // not a trigonometric polynomial, gets half the margin).
    let within = |v: f64, limit: f64| v.abs() <= 0.95 * 1.0013 * limit;
    for p in d.trajectory.sample(500.0) {
        Planar2R.eval(&p.q, &p.qd, &p.qdd, &mut row);
        for (j, l) in limits.iter().enumerate() {
            let (lo, hi) = l.position.unwrap();
            let (inset, slack) = (0.025 * (hi - lo), 0.0013 * (hi - lo));
            assert!(
                p.q[j] >= lo + inset - slack && p.q[j] <= hi - inset + slack,
                "joint {j} at {}: q {}",
                p.t,
                p.q[j]
            );
            assert!(within(p.qd[j], l.velocity.unwrap_or(2.0)), "q̇ {}", p.qd[j]);
            assert!(within(p.qdd[j], l.acceleration.unwrap()), "q̈ {}", p.qdd[j]);
            let tau: f64 = row[j * 11..(j + 1) * 11]
                .iter()
                .zip(&PLANAR_BETA)
                .map(|(y, b)| y * b)
                .sum();
            assert!(
                tau.abs() <= 0.975 * l.effort.unwrap(),
                "joint {j} at {}: τ {tau}",
                p.t
            );
        }
    }
}

#[test]
fn the_design_improves_on_its_start_and_is_deterministic() {
    let limits = planar_limits();
    let d = design_excitation(&Planar2R, &PLANAR_BETA, &limits, &quick(None)).unwrap();
    assert!(
        d.condition <= d.start_condition,
        "{} > {}",
        d.condition,
        d.start_condition
    );
    assert!(d.condition.is_finite());
    let again = design_excitation(&Planar2R, &PLANAR_BETA, &limits, &quick(None)).unwrap();
    assert_eq!(
        format!("{:?}", d.trajectory),
        format!("{:?}", again.trajectory)
    );
    assert_eq!(d.condition.to_bits(), again.condition.to_bits());
    assert!(d.evaluations <= 16_000 + 4 * 40 + 62 * 64 * 3);
}

/// The stacked W_b's numerical rank (singular values above 1e-10 σ_max).
fn rank(y: &dyn BaseRegressor, f: &Fourier) -> usize {
    let (n, r) = (y.dof(), y.base_count());
    let mut w = nalgebra::DMatrix::zeros(100 * n, r);
    let mut block = vec![0.0; n * r];
    for (i, p) in f.sample_uniform(100).iter().enumerate() {
        y.eval(&p.q, &p.qd, &p.qdd, &mut block);
        for j in 0..n {
            w.row_mut(i * n + j)
                .copy_from_slice(&block[j * r..(j + 1) * r]);
        }
    }
    let sv = w.svd(false, false).singular_values;
    sv.iter().filter(|&&s| s > 1e-10 * sv.max()).count()
}

#[test]
fn a_rank_deficient_start_is_brought_to_full_rank() {
    // Joint 2 at rest: its inertia and friction columns are not excited.
    let mut start = moving(2);
    start.a[1] = vec![0.0; 2];
    start.b[1] = vec![0.0; 2];
    start.period = 5.0;
    start
        .a
        .iter_mut()
        .chain(start.b.iter_mut())
        .for_each(|c| c.push(0.0));
    assert!(rank(&Planar2R, &start) < 11);
    let d = design_excitation(
        &Planar2R,
        &PLANAR_BETA,
        &planar_limits(),
        &quick(Some(start)),
    )
    .unwrap();
    assert!(d.start_condition > 1e12, "start {}", d.start_condition);
    assert!(d.condition < 1e6, "cond {}", d.condition);
    assert_eq!(rank(&Planar2R, &d.trajectory), 11);
}

#[test]
fn a_pendulum_at_rest_is_excited() {
    let start = Fourier {
        period: 5.0,
        q0: vec![0.0],
        a: vec![vec![0.0; 3]],
        b: vec![vec![0.0; 3]],
    };
    let limits = [JointLimits {
        effort: Some(3.0),
        ..JointLimits::default()
    }];
    let d = design_excitation(&Pendulum, &PENDULUM_BETA, &limits, &quick(Some(start))).unwrap();
    assert!(d.start_condition.is_infinite() || d.start_condition > 1e12);
    assert!(d.condition < 1e4, "cond {}", d.condition);
    assert_eq!(rank(&Pendulum, &d.trajectory), 5);
    // Defaults: ±π, 2 rad/s, 10 rad/s², with the 5 % margin.
    let e = d.trajectory.extrema();
    assert!(e.velocity[0] <= 1.9 * 1.002 && e.acceleration[0] <= 9.5 * 1.002);
    assert!(e.position[0].0 >= -0.95 * std::f64::consts::PI - 1e-3);
}

#[test]
fn unusable_inputs_are_named() {
    let limits = [JointLimits {
        position: Some((1.0, -1.0)),
        ..JointLimits::default()
    }];
    let err = design_excitation(&Pendulum, &PENDULUM_BETA, &limits, &quick(None)).unwrap_err();
    assert!(
        err.to_string()
            .starts_with("joint 1: position range limit [1, -1]"),
        "{err}"
    );
    let few = ExciteOptions {
        samples: 5,
        ..quick(None)
    };
    let err = design_excitation(&Planar2R, &PLANAR_BETA, &planar_limits(), &few).unwrap_err();
    assert!(err.to_string().contains("use at least 6 samples"), "{err}");
    // Static gravity alone needs g·mx ≈ 1.47 N·m near q = 0; the range keeps q near 0.
    let weak = [JointLimits {
        position: Some((-0.1, 0.1)),
        effort: Some(1.0),
        ..JointLimits::default()
    }];
    let err = design_excitation(&Pendulum, &PENDULUM_BETA, &weak, &quick(None)).unwrap_err();
    assert!(
        matches!(err, ExciteError::EffortUnreachable { joint: 1, .. }),
        "{err}"
    );
}

#[test]
fn csv_states_the_coefficients_exactly() {
    let d = design_excitation(&Planar2R, &PLANAR_BETA, &planar_limits(), &quick(None)).unwrap();
    let names = ["shoulder".to_string(), "elbow".to_string()];
    let text = write_trajectory_csv(&d, 100.0, Some(&names));
    assert_eq!(Fourier::from_csv_comments(&text), Ok(d.trajectory.clone()));
    let header = text.lines().find(|l| !l.starts_with('#')).unwrap();
    assert_eq!(
        header,
        "t,q_shoulder,q_elbow,qd_shoulder,qd_elbow,qdd_shoulder,qdd_elbow"
    );
    let rows: Vec<_> = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .collect();
    assert_eq!(rows.len(), 500);
    // A row reads back to the trajectory's state at its time.
    let values: Vec<f64> = rows[123].split(',').map(|v| v.parse().unwrap()).collect();
    let p = d.trajectory.state(values[0]);
    assert_eq!(values[1..], [p.q, p.qd, p.qdd].concat()[..]);
    let summary = d.summary();
    assert!(
        summary.starts_with("cond(W_b) = ")
            && summary.contains("40 samples per 5 s period, raw columns"),
        "{summary}"
    );
    let plain = write_trajectory_csv(&d, 100.0, None);
    assert!(plain.contains("\nt,q1,q2,qd1,qd2,qdd1,qdd2\n"));
}

#[test]
fn bad_comment_lines_name_the_line() {
    let text =
        "# period = 2\n# harmonics = 1\n# joints = 1\n# q0 = 0\n# a1 = 0.5\n# b1 = x\nt,q1\n";
    assert_eq!(
        Fourier::from_csv_comments(text),
        Err("line 6: `b1`: `x` is not a finite number".into())
    );
    let short = text.replace("# a1 = 0.5", "# a1 = 0.5,1");
    assert_eq!(
        Fourier::from_csv_comments(&short),
        Err("line 5: `a1` has 2 values, expected 1".into())
    );
    let missing = text.replace("# q0 = 0\n", "");
    assert_eq!(
        Fourier::from_csv_comments(&missing),
        Err("no `# q0 = …` comment line".into())
    );
}

#[test]
fn equilibrated_columns_are_an_option_stated_in_the_csv() {
    let o = ExciteOptions {
        equilibrate: true,
        ..quick(None)
    };
    let d = design_excitation(&Planar2R, &PLANAR_BETA, &planar_limits(), &o).unwrap();
    assert!(d.condition <= d.start_condition);
    // Unit-norm columns: the condition number is that of W_b D⁻¹, D the column norms.
    let raw = design_excitation(
        &Planar2R,
        &PLANAR_BETA,
        &planar_limits(),
        &quick(Some(d.trajectory.clone())),
    );
    assert!(raw.unwrap().start_condition >= d.condition);
    assert!(write_trajectory_csv(&d, 10.0, None).contains("# condition_columns = equilibrated\n"));
}

/// A pendulum whose regressor breaks below q = −1.
struct Broken;

impl BaseRegressor for Broken {
    fn dof(&self) -> usize {
        1
    }
    fn base_count(&self) -> usize {
        5
    }
    fn eval(&self, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut [f64]) {
        Pendulum.eval(q, qd, qdd, out);
        out[2] = (q[0] + 1.0).sqrt();
    }
}

#[test]
fn a_non_finite_regressor_is_an_error() {
    let start = Fourier {
        period: 5.0,
        q0: vec![-1.5],
        a: vec![vec![0.1, 0.0, 0.0]],
        b: vec![vec![0.0; 3]],
    };
    let limits = [JointLimits::default()];
    let err = design_excitation(&Broken, &PENDULUM_BETA, &limits, &quick(Some(start))).unwrap_err();
    assert!(
        matches!(
            err,
            ExciteError::NonFinite {
                joint: 1,
                column: 3,
                ..
            }
        ),
        "{err}"
    );
    assert!(
        err.to_string()
            .starts_with("the base regressor is not finite at t = 0 s"),
        "{err}"
    );
}
