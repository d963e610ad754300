//! Times identification on a synthetic 60 s, 1 kHz, 7-joint log (r = 63 base parameters):
//! reading the CSV, filtering and differentiating q, accumulating the normal equations,
//! the weighted fit and the physically consistent fit. The regressor is a cheap stand-in
//! (a few sin/cos per sample), so the figures are those of the identification itself.
//! `cargo run --release -p arm-codegen --example identify_time`.
use std::fmt::Write as _;
use std::time::Instant;

use arm_codegen::identify::{
    consistent_fit, filter, fit, is_physically_consistent, BaseRegressor, ConsistentOptions, Log,
    NormalEquations, Parameters, PER_JOINT, STANDARD_SUFFIXES,
};

const DOF: usize = 7;
const PER: usize = 9;
/// Each joint's base parameters, as standard-parameter suffix indices.
const NAMED: [usize; PER] = [9, 1, 2, 10, 11, 12, 4, 6, 3];

struct Synthetic;

impl BaseRegressor for Synthetic {
    fn dof(&self) -> usize {
        DOF
    }
    fn base_count(&self) -> usize {
        DOF * PER
    }
    fn eval(&self, q: &[f64], qd: &[f64], qdd: &[f64], out: &mut [f64]) {
        let trig: Vec<(f64, f64)> = q.iter().map(|q| q.sin_cos()).collect();
        let mut features = [0.0; DOF * PER];
        for k in 0..DOF {
            let (s, c) = trig[k];
            let (v, a) = (qd[k], qdd[k]);
            let f = [
                a,
                c,
                s,
                v,
                (v / 1e-3).tanh(),
                a * c,
                v * v * s,
                v * c,
                a * s,
            ];
            features[k * PER..(k + 1) * PER].copy_from_slice(&f);
        }
        for i in 0..DOF {
            let (s, c) = trig[i];
            for (col, f) in features.iter().enumerate() {
                // Armature and friction act on their own joint only, like a real arm's.
                let own = matches!(col % PER, 0 | 3 | 4);
                let w = match (own, (col + i) % 2 == 0) {
                    (true, _) => f64::from(u8::from(col / PER == i)),
                    (false, true) => 1.0 + 0.5 * c,
                    (false, false) => s,
                };
                out[i * DOF * PER + col] = f * w;
            }
        }
    }
}

fn state(t: f64) -> [[f64; DOF]; 3] {
    let omega = 2.0 * std::f64::consts::PI / 10.0;
    let mut out = [[0.0; DOF]; 3];
    for j in 0..DOF {
        out[0][j] = 0.2 * j as f64 - 0.6;
        for k in 1..=5 {
            let a = 0.5 * (1.3 * j as f64 + 2.1 * k as f64 + 0.4).sin() / k as f64;
            let b = 0.5 * (0.7 * j as f64 - 1.7 * k as f64 + 1.1).cos() / k as f64;
            let w = k as f64 * omega;
            let (s, c) = (w * t).sin_cos();
            out[0][j] += a / w * s - b / w * c;
            out[1][j] += a * c + b * s;
            out[2][j] += -a * w * s + b * w * c;
        }
    }
    out
}

fn parameters() -> (Parameters, Vec<f64>) {
    let mut truth = Vec::new();
    for j in 0..DOF {
        let m = 3.0 - 0.3 * j as f64;
        let (c, h) = ([0.1, 0.02, 0.01], [0.15, 0.04, 0.03]);
        let [x, y, z] = h.map(|h| h * h * m / 3.0);
        let i_c = [y + z, 0.0, x + z, 0.0, 0.0, x + y];
        let shift = [
            c[1] * c[1] + c[2] * c[2],
            -c[0] * c[1],
            c[0] * c[0] + c[2] * c[2],
            -c[0] * c[2],
            -c[1] * c[2],
            c[0] * c[0] + c[1] * c[1],
        ];
        truth.extend([m, m * c[0], m * c[1], m * c[2]]);
        truth.extend((0..6).map(|i| i_c[i] + m * shift[i]));
        truth.extend([0.2, 0.3, 0.05]);
    }
    let names = (0..DOF)
        .flat_map(|j| {
            STANDARD_SUFFIXES
                .iter()
                .map(move |s| format!("joint{}.{s}", j + 1))
        })
        .collect();
    let base = (0..DOF)
        .flat_map(|j| NAMED.iter().map(move |&s| vec![(j * PER_JOINT + s, 1.0)]))
        .collect();
    let prior = truth.iter().map(|v| 1.2 * v).collect();
    (
        Parameters {
            dof: DOF,
            standard_names: names,
            prior,
            base,
        },
        truth,
    )
}

fn main() {
    let (parameters, truth) = parameters();
    let beta = parameters.base_values(&truth);
    let (rate, seconds) = (1000.0, 60.0);
    let mut text = String::from("t");
    for prefix in ["q", "tau"] {
        for j in 1..=DOF {
            let _ = write!(text, ",{prefix}{j}");
        }
    }
    text.push('\n');
    let mut y = vec![0.0; DOF * DOF * PER];
    let mut state_noise = 12345u64;
    for k in 0..(rate * seconds) as usize {
        let t = k as f64 / rate;
        let [q, qd, qdd] = state(t);
        Synthetic.eval(&q, &qd, &qdd, &mut y);
        let _ = write!(text, "{t}");
        for v in q {
            let _ = write!(text, ",{v}");
        }
        for j in 0..DOF {
            let row = &y[j * DOF * PER..(j + 1) * DOF * PER];
            // A uniform torque noise of ±0.02 N·m (xorshift).
            state_noise ^= state_noise << 13;
            state_noise ^= state_noise >> 7;
            state_noise ^= state_noise << 17;
            let noise = 0.04 * ((state_noise >> 11) as f64 / (1u64 << 53) as f64 - 0.5);
            let tau: f64 = row.iter().zip(&beta).map(|(y, b)| y * b).sum::<f64>() + noise;
            let _ = write!(text, ",{tau}");
        }
        text.push('\n');
    }
    let names: Vec<String> = (1..=DOF).map(|j| format!("joint{j}")).collect();
    let start = Instant::now();
    let log = Log::parse(&text, "synthetic.csv", &names).unwrap_or_else(|e| panic!("{e}"));
    let parsed = start.elapsed();
    let (samples, note) =
        filter::samples(&log, Default::default()).unwrap_or_else(|e| panic!("{e}"));
    let filtered = start.elapsed();
    let normal = NormalEquations::accumulate(&Synthetic, &samples);
    let accumulated = start.elapsed();
    let fitted = fit::fit_normal(normal, &parameters, &log.file).unwrap_or_else(|e| panic!("{e}"));
    let solved = start.elapsed();
    let consistent = consistent_fit(&fitted, &parameters, &ConsistentOptions::default());
    let done = start.elapsed();
    // The stand-in regressor's own share of the normal equations' time.
    let eval_start = Instant::now();
    let mut sink = 0.0;
    for k in 0..samples.len() {
        let at = k * DOF..(k + 1) * DOF;
        Synthetic.eval(
            &samples.q[at.clone()],
            &samples.qd[at.clone()],
            &samples.qdd[at],
            &mut y,
        );
        sink += y[k % y.len()];
    }
    let evaluation = eval_start.elapsed();
    let worst = (0..beta.len())
        .map(|k| ((fitted.beta[k] - beta[k]) / fitted.sigma[k]).abs())
        .fold(0.0, f64::max);
    println!(
        "{} samples × {DOF} joints, r = {}; {}",
        log.samples(),
        beta.len(),
        note.map(|n| n.to_string()).unwrap_or_default()
    );
    println!(
        "read {:.3} s, filter+differentiate {:.3} s, normal equations {:.3} s (of which evaluating Y_b {:.3} s), weighted fit {:.4} s, consistent fit {:.3} s ({} iterations, converged: {}, consistent: {}, data term {:.3e}); total {:.3} s",
        parsed.as_secs_f64(),
        (filtered - parsed).as_secs_f64(),
        (accumulated - filtered).as_secs_f64(),
        evaluation.as_secs_f64() + 0.0 * sink,
        (solved - accumulated).as_secs_f64(),
        (done - solved).as_secs_f64(),
        consistent.iterations,
        consistent.converged,
        is_physically_consistent(&consistent.pi),
        consistent.data_cost,
        done.as_secs_f64()
    );
    println!(
        "condition {:.1}, largest |β̂ − β| / σ = {worst:.2}, fit RMS {:?} N·m",
        fitted.condition,
        fitted
            .fit_rms
            .iter()
            .map(|r| format!("{r:.4}"))
            .collect::<Vec<_>>()
    );
}
