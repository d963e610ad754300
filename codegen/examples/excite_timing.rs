//! Times the excitation design (`identify::excite`) on a synthetic 7-joint base regressor with
//! 60 columns shaped like a serial arm's (link p's columns act on joints up to p: inertial
//! terms q̈·trig(q), velocity products, gravity trig(q), then viscous and Coulomb friction),
//! costing about as much per evaluation as an interpreted 7-joint Y_b. A profiling aid, not a
//! model: `cargo run --release -p arm-codegen --example excite_timing [-- BUDGET]`.
use arm_codegen::identify::{design_excitation, BaseRegressor, ExciteOptions, JointLimits};
use std::time::Instant;

const N: usize = 7;
const R: usize = 60;
const DYNAMIC: usize = R - 2 * N;

struct Synthetic;

impl BaseRegressor for Synthetic {
    fn dof(&self) -> usize {
        N
    }
    fn base_count(&self) -> usize {
        R
    }
    fn eval(&self, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        for c in 0..DYNAMIC {
            let (p, kind) = (c % N, c / N);
            for j in 0..=p {
                let k = kind as f64;
                let (s, co) = ((1.0 + 0.5 * k) * q[p] - 0.3 * q[j] + 0.2 * k).sin_cos();
                out[j * R + c] = match kind % 3 {
                    0 => qdd[p] * co + qdd[j] * s,
                    1 => qd[p] * qd[j] * s + qdd[j] * co,
                    _ => 9.81 * (q[j] + 0.5 * q[p]).cos() + qd[j] * qd[p] * co,
                };
            }
        }
        for j in 0..N {
            out[j * R + DYNAMIC + j] = qd[j];
            out[j * R + DYNAMIC + N + j] = (qd[j] / 1e-3).tanh();
        }
    }
}

fn main() {
    let budget = std::env::args()
        .nth(1)
        .map_or(100_000, |b| b.parse().expect("BUDGET: a whole number"));
    let (q, mut out) = ([0.1; N], vec![0.0; N * R]);
    let t = Instant::now();
    for i in 0..100_000 {
        Synthetic.eval(&q, &[0.2 + 1e-9 * i as f64; N], &q, &mut out);
    }
    let per_eval = t.elapsed().as_secs_f64() / 100_000.0;
    let beta = vec![0.1; R];
    let limits = vec![
        JointLimits {
            effort: Some(200.0),
            ..JointLimits::default()
        };
        N
    ];
    let options = ExciteOptions {
        budget,
        ..ExciteOptions::default()
    };
    let t = Instant::now();
    let d =
        design_excitation(&Synthetic, &beta, &limits, &options).unwrap_or_else(|e| panic!("{e}"));
    println!(
        "Y_b eval {:.2} µs; design {:.2} s, {} regressor evaluations; cond(W_b) start {:.4e}, achieved {:.4e}",
        per_eval * 1e6,
        t.elapsed().as_secs_f64(),
        d.evaluations,
        d.start_condition,
        d.condition
    );
}
