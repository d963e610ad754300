//! Every symbolic derivative the mechanics relies on agrees with a central finite difference
//! of the interpreted function it differentiates, at seeded random states of every model.

use arm_codegen::expr::{SignalKind, Symbol};
use arm_tests::{central, model_names, random_vec, rng, shifted, Arm};

const STATES: usize = 25;
/// Central differences of smooth trig polynomials: truncation ~h²·f''' ≈ 1e-12, rounding
/// ~eps·|f|/h ≈ 1e-11 at h = 1e-5.
const H: f64 = 1e-5;
const TOL: f64 = 1e-8;

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= TOL * scale.max(1.0)
}

#[test]
fn mass_matrix_derivatives_match_finite_differences() {
    for name in model_names() {
        let mut arm = Arm::new(&name);
        let n = arm.dof();
        let mut r = rng(1);
        for _ in 0..STATES {
            let q = random_vec(&mut r, n, 3.0);
            let env = |s: Symbol| {
                if s.kind == SignalKind::Q {
                    q[s.index as usize]
                } else {
                    0.0
                }
            };
            for i in 0..n {
                for j in 0..n {
                    for k in 0..n {
                        let mij = arm.analysis.derivation.dynamics.mass_matrix[i][j];
                        let pool = &mut arm.analysis.derivation.pool;
                        let d = pool.diff(mij, Symbol::q(k));
                        let exact = pool.eval(d, &env);
                        let fd = central(|x| arm.mass_matrix(x)[(i, j)], &q, k, H);
                        assert!(
                            close(exact, fd, 1.0),
                            "{name}: dM{i}{j}/dq{k} at {q:?}: symbolic {exact}, fd {fd}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn gravity_is_the_gradient_of_potential_energy() {
    for name in model_names() {
        let arm = Arm::new(&name);
        let n = arm.dof();
        let mut r = rng(2);
        for _ in 0..STATES {
            let q = random_vec(&mut r, n, 3.0);
            let g = arm.gravity(&q);
            for k in 0..n {
                let fd = central(|x| arm.potential_energy(x), &q, k, H);
                assert!(
                    close(g[k], fd, g.amax()),
                    "{name}: G{k} at {q:?}: {} vs dV/dq {fd}",
                    g[k]
                );
            }
        }
    }
}

#[test]
fn generalised_momentum_is_the_velocity_gradient_of_kinetic_energy() {
    for name in model_names() {
        let arm = Arm::new(&name);
        let n = arm.dof();
        let mut r = rng(3);
        for _ in 0..STATES {
            let q = random_vec(&mut r, n, 3.0);
            let qd = random_vec(&mut r, n, 2.0);
            let p = arm.mass_matrix(&q) * nalgebra::DVector::from_column_slice(&qd);
            for k in 0..n {
                let fd = central(|v| arm.kinetic_energy(&q, v), &qd, k, H);
                assert!(
                    close(p[k], fd, p.amax()),
                    "{name}: (M qd){k} = {} vs dT/dqd {fd}",
                    p[k]
                );
            }
        }
    }
}

#[test]
fn end_effector_jacobian_matches_finite_differences() {
    for name in model_names() {
        let arm = Arm::new(&name);
        let n = arm.dof();
        let mut r = rng(4);
        for _ in 0..STATES {
            let q = random_vec(&mut r, n, 3.0);
            let j = arm.end_effector_jacobian(&q);
            for k in 0..n {
                let plus = arm.forward_kinematics(&shifted(&q, k, H));
                let minus = arm.forward_kinematics(&shifted(&q, k, -H));
                for a in 0..3 {
                    let fd = (plus[a] - minus[a]) / (2.0 * H);
                    assert!(
                        close(j[(a, k)], fd, 1.0),
                        "{name}: J[{a},{k}] = {} vs {fd}",
                        j[(a, k)]
                    );
                }
            }
        }
    }
}

#[test]
fn interpreter_agrees_with_direct_dag_evaluation() {
    // The lowered program (CSE, power expansion) computes what the expressions say.
    for name in model_names() {
        let arm = Arm::new(&name);
        let n = arm.dof();
        let mut r = rng(5);
        let d = &arm.analysis.derivation;
        for _ in 0..STATES {
            let q = random_vec(&mut r, n, 3.0);
            let qd = random_vec(&mut r, n, 2.0);
            let env = |s: Symbol| match s.kind {
                SignalKind::Q => q[s.index as usize],
                SignalKind::Qd => qd[s.index as usize],
                _ => 0.0,
            };
            let c = arm.coriolis(&q, &qd);
            let m = arm.mass_matrix(&q);
            for i in 0..n {
                let direct = d.pool.eval(d.dynamics.coriolis[i], &env);
                assert!(
                    (direct - c[i]).abs() <= 1e-13 * c.amax().max(1.0),
                    "{name}: c{i}"
                );
                for j in 0..n {
                    let direct = d.pool.eval(d.dynamics.mass_matrix[i][j], &env);
                    assert!(
                        (direct - m[(i, j)]).abs() <= 1e-14 * m.amax().max(1e-3),
                        "{name}: M{i}{j}"
                    );
                }
            }
            let t = d.pool.eval(d.dynamics.kinetic_energy, &env);
            assert!((t - arm.kinetic_energy(&q, &qd)).abs() <= 1e-14 * t.abs().max(1.0));
        }
    }
}
