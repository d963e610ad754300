//! Closed-loop simulation of the full nonlinear model (not its linearisation).
//!
//! The plant integrates ẋ = [q̇; q̈(q, q̇, u)] with classical RK4 at a fine step; the
//! controller runs at its own sample period and its output is held between samples (zero-
//! order hold). Options model what a real arm adds: torque limits, encoder quantisation (with
//! velocities then estimated by differencing the quantised positions), and a plant that
//! differs from the controller's model (an unmodelled payload, parameter errors).

use crate::model::Model;
use crate::program::Inputs;
use crate::program::Lowered;

/// Simulation settings.
#[derive(Clone, Debug)]
pub struct SimConfig {
    /// RK4 step (s).
    pub step: f64,
    /// Controller sample period (s); a multiple of `step` is expected (rounded to one).
    pub period: f64,
    /// Length of the run (s).
    pub duration: f64,
    /// |u_i| ≤ limit_i, when given (N·m).
    pub torque_limits: Option<Vec<f64>>,
    /// Encoder resolution in bits per revolution, when positions are quantised.
    pub encoder_bits: Option<u32>,
    /// Velocities estimated by differencing the measured positions, as a sketch does (always
    /// so when the positions are quantised); exact velocities otherwise.
    pub differenced_velocity: bool,
}

impl SimConfig {
    /// 1 ms RK4 steps, 10 ms control, exact sensors, no limits.
    pub fn new(duration: f64) -> Self {
        SimConfig {
            step: 1e-3,
            period: 1e-2,
            duration,
            torque_limits: None,
            encoder_bits: None,
            differenced_velocity: false,
        }
    }

    /// The step test's settings, `(period, step, duration)`: controller period (s), RK4 step
    /// (s) and length of the run (s), in the order the report states them, with exact
    /// sensors and no limits.
    pub fn step_test((period, step, duration): (f64, f64, f64)) -> Self {
        SimConfig {
            step,
            period,
            duration,
            torque_limits: None,
            encoder_bits: None,
            differenced_velocity: false,
        }
    }
}

/// A recorded run, sampled at every controller tick.
#[derive(Clone, Debug, Default)]
pub struct Trajectory {
    /// Sample times (s).
    pub t: Vec<f64>,
    /// Joint positions at the samples.
    pub q: Vec<Vec<f64>>,
    /// Joint velocities at the samples.
    pub qd: Vec<Vec<f64>>,
    /// The input applied from each sample to the next (after limits).
    pub u: Vec<Vec<f64>>,
    /// The reference at each sample.
    pub q_ref: Vec<Vec<f64>>,
}

/// What the controller sees at a tick.
pub struct Measurement<'a> {
    /// Time (s).
    pub t: f64,
    /// Measured (possibly quantised) positions.
    pub q: &'a [f64],
    /// Measured (possibly estimated) velocities.
    pub qd: &'a [f64],
}

/// A control law: measurement → (input, the reference it tracked, for the record).
pub trait Control {
    /// The input to hold until the next tick, and the position reference used.
    fn control(&mut self, m: &Measurement<'_>) -> (Vec<f64>, Vec<f64>);
}

/// An encoder reading of `q` (rad) at `bits` bits per revolution (at most 30).
pub fn quantise(q: f64, bits: u32) -> f64 {
    let lsb = std::f64::consts::TAU / f64::from(1u32 << bits.min(30));
    (q / lsb).round() * lsb
}

/// The arm's state (q, q̇) under a held input, advanced by classical RK4.
pub struct Plant<'a> {
    fd: &'a crate::program::Program,
    scratch: Vec<f64>,
    /// Joint positions.
    pub q: Vec<f64>,
    /// Joint velocities.
    pub qd: Vec<f64>,
}

impl<'a> Plant<'a> {
    /// The plant of `analysis` (its forward dynamics) at rest or moving at (q0, q̇0).
    pub fn new(analysis: &'a Lowered, q0: &[f64], qd0: &[f64]) -> Self {
        let fd = analysis
            .functions
            .get("forward_dynamics")
            .expect("every model has forward dynamics");
        Plant {
            fd,
            scratch: Vec::with_capacity(fd.ops.len()),
            q: q0.to_vec(),
            qd: qd0.to_vec(),
        }
    }

    fn accel(&mut self, q: &[f64], qd: &[f64], u: &[f64]) -> Result<Vec<f64>, String> {
        let mut out = vec![0.0; q.len()];
        self.fd
            .run_first(
                &Inputs {
                    q,
                    qd,
                    tau: u,
                    ..Default::default()
                },
                &mut self.scratch,
                &mut out,
            )
            .map_err(|e| e.to_string())?;
        Ok(out)
    }

    /// Advances the state by `duration` (s) under the input `u` held constant, in `substeps`
    /// equal RK4 steps. Fails if the plant reaches a singular mass matrix.
    pub fn advance(&mut self, u: &[f64], duration: f64, substeps: usize) -> Result<(), String> {
        let n = self.q.len();
        let h = duration / substeps as f64;
        let add = |x: &[f64], d: &[f64], s: f64| -> Vec<f64> {
            x.iter().zip(d).map(|(a, b)| a + s * b).collect()
        };
        for _ in 0..substeps {
            let (q, qd) = (self.q.clone(), self.qd.clone());
            let k1v = self.accel(&q, &qd, u)?;
            let k1q = qd.clone();
            let (q2, v2) = (add(&q, &k1q, h / 2.0), add(&qd, &k1v, h / 2.0));
            let k2v = self.accel(&q2, &v2, u)?;
            let (q3, v3) = (add(&q, &v2, h / 2.0), add(&qd, &k2v, h / 2.0));
            let k3v = self.accel(&q3, &v3, u)?;
            let (q4, v4) = (add(&q, &v3, h), add(&qd, &k3v, h));
            let k4v = self.accel(&q4, &v4, u)?;
            for i in 0..n {
                self.q[i] += h / 6.0 * (k1q[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
                self.qd[i] += h / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
            }
        }
        Ok(())
    }
}

/// Runs the closed loop from (q0, q̇0). Fails if the plant reaches a singular mass matrix.
pub fn simulate(
    plant: &Lowered,
    control: &mut dyn Control,
    q0: &[f64],
    qd0: &[f64],
    config: &SimConfig,
) -> Result<Trajectory, String> {
    let n = plant.model.dof();
    let mut arm = Plant::new(plant, q0, qd0);
    let substeps = ((config.period / config.step).round() as usize).max(1);
    let ticks = (config.duration / config.period).round() as usize;
    let mut previous_measured: Option<Vec<f64>> = None;
    let mut out = Trajectory::default();
    for tick in 0..=ticks {
        let t = tick as f64 * config.period;
        let (q, qd) = (&arm.q, &arm.qd);
        let (qm, qdm) = match (config.encoder_bits, config.differenced_velocity) {
            (None, false) => (q.clone(), qd.clone()),
            (bits, _) => {
                let qm: Vec<f64> = match bits {
                    Some(bits) => q.iter().map(|&v| quantise(v, bits)).collect(),
                    None => q.clone(),
                };
                let qdm = match &previous_measured {
                    Some(prev) => qm
                        .iter()
                        .zip(prev)
                        .map(|(a, b)| (a - b) / config.period)
                        .collect(),
                    None => vec![0.0; n],
                };
                previous_measured = Some(qm.clone());
                (qm, qdm)
            }
        };
        let (mut u, q_ref) = control.control(&Measurement {
            t,
            q: &qm,
            qd: &qdm,
        });
        if let Some(limits) = &config.torque_limits {
            for (ui, &l) in u.iter_mut().zip(limits) {
                *ui = ui.clamp(-l, l);
            }
        }
        out.t.push(t);
        out.q.push(arm.q.clone());
        out.qd.push(arm.qd.clone());
        out.u.push(u.clone());
        out.q_ref.push(q_ref);
        if tick == ticks {
            break;
        }
        arm.advance(&u, config.period, substeps)
            .map_err(|e| format!("at t = {t:.3} s: {e}"))?;
    }
    Ok(out)
}

/// The model with a point payload of `mass` kg at the end effector, merged into the
/// end-effector link (mass, centre of mass and inertia about the new centre).
pub fn with_payload(model: &Model, mass: f64) -> Model {
    let mut m = model.clone();
    let (link, point) = m.end_effector;
    let l = &mut m.links[link];
    let total = l.mass + mass;
    if total == 0.0 {
        return m;
    }
    let com: [f64; 3] = [0, 1, 2].map(|i| (l.mass * l.com[i] + mass * point[i]) / total);
    let shift = |inertia: &mut [[f64; 3]; 3], mass: f64, d: [f64; 3]| {
        let d2 = d.iter().map(|v| v * v).sum::<f64>();
        for i in 0..3 {
            for j in 0..3 {
                inertia[i][j] += mass * (if i == j { d2 } else { 0.0 } - d[i] * d[j]);
            }
        }
    };
    let mut inertia = l.inertia;
    shift(&mut inertia, l.mass, [0, 1, 2].map(|i| l.com[i] - com[i]));
    shift(&mut inertia, mass, [0, 1, 2].map(|i| point[i] - com[i]));
    l.mass = total;
    l.com = com;
    l.inertia = inertia;
    m
}

/// The model with every link's mass and inertia scaled by `factor` (a parameter error of the
/// plant against the controller's model, e.g. 1.1 for 10 % heavier links).
pub fn with_mass_error(model: &Model, factor: f64) -> Model {
    let mut m = model.clone();
    for l in &mut m.links {
        l.mass *= factor;
        l.inertia = l.inertia.map(|row| row.map(|v| v * factor));
    }
    m
}

/// Step-response metrics of one joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepMetrics {
    /// 10 %–90 % rise time (s); `None` when the response never gets to 90 % in the run.
    pub rise_time: Option<f64>,
    /// Time after which the error stays within 2 % of the step (s); `None` if it is still
    /// outside at the end of the run.
    pub settling_time: Option<f64>,
    /// Peak overshoot beyond the target, in % of the step.
    pub overshoot: f64,
    /// |target − final value| (rad).
    pub steady_state_error: f64,
    /// max |u| (N·m).
    pub peak_torque: f64,
    /// ∫ u² dt (N²·m²·s).
    pub effort: f64,
}

/// As JSON (`armgen simulate --json`, `armgen-hil --json`): `rises` and `settles` say whether
/// the times exist, and a time that does not is left out (no `null`); the overshoot is
/// `overshoot_percent`.
impl serde::Serialize for StepMetrics {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct as _;
        let mut st = s.serialize_struct("StepMetrics", 8)?;
        st.serialize_field("rises", &self.rise_time.is_some())?;
        st.serialize_field("settles", &self.settling_time.is_some())?;
        for (key, time) in [
            ("rise_time", self.rise_time),
            ("settling_time", self.settling_time),
        ] {
            match time {
                Some(t) => st.serialize_field(key, &t)?,
                None => st.skip_field(key)?,
            }
        }
        st.serialize_field("overshoot_percent", &self.overshoot)?;
        st.serialize_field("steady_state_error", &self.steady_state_error)?;
        st.serialize_field("peak_torque", &self.peak_torque)?;
        st.serialize_field("effort", &self.effort)?;
        st.end()
    }
}

/// Metrics of joint `j` for a step from `start` to `target`.
pub fn step_metrics(tr: &Trajectory, j: usize, start: f64, target: f64) -> StepMetrics {
    let size = target - start;
    let frac = |v: f64| (v - start) / size;
    let cross = |level: f64| {
        tr.t.iter()
            .zip(&tr.q)
            .find(|(_, q)| frac(q[j]) >= level)
            .map(|(t, _)| *t)
    };
    let rise_time = match (cross(0.1), cross(0.9)) {
        (Some(a), Some(b)) => Some(b - a),
        _ => None,
    };
    let band = 0.02 * size.abs();
    let last_out = tr.q.iter().rposition(|q| (q[j] - target).abs() > band);
    let settling_time = match last_out {
        None => Some(0.0),
        Some(k) if k + 1 < tr.t.len() => Some(tr.t[k + 1]),
        Some(_) => None,
    };
    let peak =
        tr.q.iter()
            .map(|q| frac(q[j]))
            .fold(f64::NEG_INFINITY, f64::max);
    let overshoot = ((peak - 1.0) * 100.0).max(0.0);
    let steady_state_error = (target - tr.q.last().map_or(start, |q| q[j])).abs();
    let peak_torque = tr.u.iter().map(|u| u[j].abs()).fold(0.0, f64::max);
    let dt = if tr.t.len() > 1 {
        tr.t[1] - tr.t[0]
    } else {
        0.0
    };
    let effort =
        tr.u.iter()
            .take(tr.u.len().saturating_sub(1))
            .map(|u| u[j] * u[j] * dt)
            .sum();
    StepMetrics {
        rise_time,
        settling_time,
        overshoot,
        steady_state_error,
        peak_torque,
        effort,
    }
}
