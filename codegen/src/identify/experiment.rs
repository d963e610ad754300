//! An identification experiment in simulation: the arm follows an excitation trajectory
//! under computed-torque control on the model it has, while the plant is the arm it really
//! is; the log holds what a sketch can record — the encoder readings and the torques it
//! commanded.
//!
//! - Control: τ = ID_model(q_m, q̇_ref, q̈_ref + K_p (q_ref − q_m) + K_d (q̇_ref − q̇_m)) at
//!   the model's sample period, K_p = ω², K_d = 2ω (critically damped, ω =
//!   [`TRACKING_BANDWIDTH`]). q_m is the encoder reading; q̇_m its difference quotient when
//!   the encoders quantise, low-passed at [`VELOCITY_FILTER`] × ω (first order), and only the
//!   PD term sees it (the velocity terms of the model take the reference's): the steps of a
//!   differenced encoder, amplified by M K_d, would otherwise saturate a large arm's joints.
//! - The log's torque is the commanded one held at the plant's effort limits, as a drive
//!   that reports its applied torque gives it; the run's saturation is in [`ExperimentLog`].
//! - Actuation noise: the plant receives the commanded torque plus Gaussian noise of the
//!   stated σ (seeded, so a run is reproducible); the log holds the commanded torque, so the
//!   noise is what the fit sees as error.

use rand::{Rng, SeedableRng};

use super::Fourier;
use crate::control::simulate::{quantise, simulate, Control, Measurement, SimConfig};
use crate::program::{Inputs, Lowered, Program};

/// The tracking loop's natural frequency ω (rad/s).
pub const TRACKING_BANDWIDTH: f64 = 20.0;

/// The measured velocity's low-pass cutoff, in multiples of ω.
pub const VELOCITY_FILTER: f64 = 5.0;

/// What the simulated experiment does besides following the trajectory.
#[derive(Clone, Debug, PartialEq)]
pub struct Conditions {
    /// Length of the log (s).
    pub duration: f64,
    /// Controller sample period (s): the log's sample period.
    pub period: f64,
    /// Encoder resolution (bits per revolution), when the positions are quantised.
    pub encoder_bits: Option<u32>,
    /// σ of the actuation noise (N·m or N).
    pub torque_noise: f64,
    /// Seed of the noise.
    pub seed: u64,
}

/// A log of an experiment: per sample the time, the measured positions and the commanded
/// torques, and the true positions (which a real arm would not give; for checks).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ExperimentLog {
    /// Sample times (s).
    pub t: Vec<f64>,
    /// Measured positions.
    pub q: Vec<Vec<f64>>,
    /// Commanded torques.
    pub tau: Vec<Vec<f64>>,
    /// True positions.
    pub q_true: Vec<Vec<f64>>,
    /// Effort saturation and position-limit crossings of the run.
    pub notes: crate::control::simulate::RunNotes,
}

/// The computed-torque tracking law with its record of commanded torques.
struct Tracking<'a> {
    trajectory: &'a Fourier,
    inverse_dynamics: &'a Program,
    noise: f64,
    rng: rand::rngs::StdRng,
    commanded: Vec<Vec<f64>>,
    scratch: Vec<f64>,
    /// The low-passed velocity and the filter's coefficient per tick (1: no filter).
    velocity: Option<Vec<f64>>,
    smoothing: f64,
}

/// A standard normal number from `rng` (Box–Muller), for seeded noise.
pub fn gaussian(rng: &mut impl Rng) -> f64 {
    let u: f64 = 1.0 - rng.gen::<f64>();
    let v: f64 = rng.gen();
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

impl Control for Tracking<'_> {
    fn control(&mut self, m: &Measurement<'_>) -> (Vec<f64>, Vec<f64>) {
        let p = self.trajectory.state(m.t);
        let (q, qd, qdd) = (p.q, p.qd, p.qdd);
        let k = self.smoothing;
        // The first tick has no previous reading to difference: the reference's velocity.
        let v: Vec<f64> = match &self.velocity {
            Some(v) => v
                .iter()
                .zip(m.qd)
                .map(|(old, new)| old + k * (new - old))
                .collect(),
            None => qd.clone(),
        };
        let (kp, kd) = (
            TRACKING_BANDWIDTH * TRACKING_BANDWIDTH,
            2.0 * TRACKING_BANDWIDTH,
        );
        let a: Vec<f64> = (0..q.len())
            .map(|j| qdd[j] + kp * (q[j] - m.q[j]) + kd * (qd[j] - v[j]))
            .collect();
        self.velocity = Some(v);
        let inputs = Inputs {
            q: m.q,
            qd: &qd,
            qdd: &a,
            ..Default::default()
        };
        let mut tau = vec![0.0; q.len()];
        self.inverse_dynamics
            .run_first(&inputs, &mut self.scratch, &mut tau)
            .expect("the inverse dynamics has no guards");
        self.commanded.push(tau.clone());
        let applied = tau
            .iter()
            .map(|t| t + self.noise * gaussian(&mut self.rng))
            .collect();
        (applied, q)
    }
}

/// Runs the experiment: `model` is the arm as the controller knows it, `plant` the arm as it
/// is. The arm starts on the trajectory, in its state at t = 0.
pub fn run(
    model: &Lowered,
    plant: &Lowered,
    trajectory: &Fourier,
    conditions: &Conditions,
) -> Result<ExperimentLog, String> {
    let mut control = Tracking {
        trajectory,
        inverse_dynamics: model
            .functions
            .get("inverse_dynamics")
            .expect("every model has the inverse dynamics"),
        noise: conditions.torque_noise,
        rng: rand::rngs::StdRng::seed_from_u64(conditions.seed),
        commanded: Vec::new(),
        scratch: Vec::new(),
        velocity: None,
        smoothing: if conditions.encoder_bits.is_some() {
            // First order at ω_f: y += (1 − e^{−ω_f T}) (x − y).
            1.0 - (-VELOCITY_FILTER * TRACKING_BANDWIDTH * conditions.period).exp()
        } else {
            1.0
        },
    };
    let config = SimConfig {
        step: (conditions.period / 10.0).min(1e-3),
        period: conditions.period,
        duration: conditions.duration,
        torque_limits: None,
        encoder_bits: conditions.encoder_bits,
        differenced_velocity: conditions.encoder_bits.is_some(),
    };
    let start = trajectory.state(0.0);
    let run = simulate(plant, &mut control, &start.q, &start.qd, &config)?;
    let measured = |q: &Vec<f64>| match conditions.encoder_bits {
        Some(bits) => q.iter().map(|&v| quantise(v, bits)).collect(),
        None => q.clone(),
    };
    let samples = control.commanded.len().min(run.t.len());
    let limits = plant.model.effort_limits_or(f64::INFINITY);
    let held = |tau: &Vec<f64>| -> Vec<f64> {
        tau.iter()
            .zip(&limits)
            .map(|(t, l)| t.clamp(-l, *l))
            .collect()
    };
    Ok(ExperimentLog {
        t: run.t[..samples].to_vec(),
        q: run.q[..samples].iter().map(measured).collect(),
        tau: control.commanded[..samples].iter().map(held).collect(),
        q_true: run.q[..samples].to_vec(),
        notes: run.notes,
    })
}

/// The log as CSV: a comment line, then `t,<q columns>,<tau columns>` named `q1…`, `tau1…`
/// (what `armgen identify` reads), then `q_true1…` (ignored by identification).
pub fn to_csv(log: &ExperimentLog, comment: &str) -> String {
    let n = log.q.first().map_or(0, Vec::len);
    let mut out = format!("# {comment}\nt");
    for prefix in ["q", "tau", "q_true"] {
        for j in 1..=n {
            out += &format!(",{prefix}{j}");
        }
    }
    out.push('\n');
    for k in 0..log.t.len() {
        out += &format!("{}", log.t[k]);
        for v in log.q[k].iter().chain(&log.tau[k]).chain(&log.q_true[k]) {
            out += &format!(",{v}");
        }
        out.push('\n');
    }
    out
}
