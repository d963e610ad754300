//! From a [`Log`] to the samples a fit uses: q, q̇, q̈ and τ for every sample. When the log
//! lacks q̇ or q̈, the positions are low-pass filtered with zero phase and differentiated by
//! central differences. It owns the filter and the differences; it never reads files or fits.
//!
//! **The filter**: a 4th-order Butterworth low-pass (two biquad sections from the bilinear
//! transform, the cutoff pre-warped), run forward and then backward over the signal
//! (`filtfilt`). Butterworth because its pass band is maximally flat: the excitation's
//! harmonics, well below the cutoff, keep their amplitude, so q̇ and q̈ keep their scale;
//! 4th order because q̈ amplifies noise (encoder quantisation) by ω², so the stop band must
//! fall fast (−80 dB per decade, −160 dB after the two passes). Running it both ways cancels
//! the phase, so q̇ and q̈ stay aligned in time with the logged τ (a causal filter would delay
//! them and bias the fit). The ends are padded by odd reflection about the end values and the
//! filter starts in its steady state for the first padded value, as SciPy's `filtfilt` does.
//! τ is not filtered: the least-squares fit averages its noise.
//!
//! **The cutoff**: by default a fiftieth of the sample rate ([`default_cutoff`]: 20 Hz at
//! 1 kHz), far above a Fourier excitation's harmonics (a 10 s period with 5 harmonics reaches
//! 0.5 Hz) and far below the Nyquist frequency. Gautier's rule is 10 × the highest harmonic:
//! [`cutoff_for`] gives it for a [`Fourier`] trajectory, and [`Derivatives::cutoff`] overrides.
//!
//! **Differences**: q̇_k = (q_{k+1} − q_{k−1}) / 2h, q̈_k = (q_{k+1} − 2 q_k + q_{k−1}) / h²
//! (from the logged q̇, filtered, by central differences when only q̈ is missing).
//!
//! **The ends**: the reflection keeps q and q̇ continuous at an end but flips q̈, and the
//! filter smears that jump over its settling time; so [`SETTLING_PERIODS`] / f_c seconds are
//! dropped at each end (0.3 s at 20 Hz: the q̈ error there has decayed to 1e-6 of |q̈|), with
//! the end samples that have no central difference. Differences need uniform sampling: a log
//! whose time steps differ from their mean by more than [`UNIFORM_TOLERANCE`] is refused (with
//! the sample's line) rather than resampled, since resampling would interpolate τ as well and
//! hide a real gap in the log.

use super::log::{Log, LogError};
use super::Fourier;

/// How far (relative to the mean step) a time step may be from the mean step for a log to
/// count as uniformly sampled.
pub const UNIFORM_TOLERANCE: f64 = 0.01;

/// Cutoff periods dropped at each end of a filtered log: the filter's settling time.
pub const SETTLING_PERIODS: f64 = 6.0;

/// The samples a fit uses. Invariant: `time` has N entries, the others N × n row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Samples {
    /// The log's file name (for messages; empty for synthetic samples).
    pub file: String,
    /// Degrees of freedom n.
    pub dof: usize,
    /// Sample times (s).
    pub time: Vec<f64>,
    /// Positions (filtered when derivatives were computed).
    pub q: Vec<f64>,
    /// Velocities.
    pub qd: Vec<f64>,
    /// Accelerations.
    pub qdd: Vec<f64>,
    /// Torques or forces, as logged.
    pub tau: Vec<f64>,
}

impl Samples {
    /// The number N of samples.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }
}

/// How missing derivatives are computed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Derivatives {
    /// The low-pass cutoff (Hz); `None`: [`default_cutoff`] of the log's sample rate.
    pub cutoff: Option<f64>,
}

/// What the filter did, for the report: `None` when the log had q̇ and q̈.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilterNote {
    /// The sample rate (Hz).
    pub sample_rate: f64,
    /// The cutoff used (Hz).
    pub cutoff: f64,
    /// Samples dropped at each end (the filter's settling, and the end difference).
    pub dropped: usize,
}

impl std::fmt::Display for FilterNote {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "q low-pass filtered (4th-order Butterworth, {} Hz cutoff at {} Hz sampling, forward and backward: zero phase), q̇ and q̈ by central differences, {} samples dropped at each end",
            self.cutoff, self.sample_rate, self.dropped
        )
    }
}

/// The default cutoff for a sample rate (Hz): `sample_rate / 50`.
pub fn default_cutoff(sample_rate: f64) -> f64 {
    sample_rate / 50.0
}

/// Gautier's cutoff for a Fourier excitation: 10 × its highest harmonic's frequency (Hz).
pub fn cutoff_for(trajectory: &Fourier) -> f64 {
    let harmonics = trajectory.a.iter().map(Vec::len).max().unwrap_or(1).max(1);
    10.0 * harmonics as f64 / trajectory.period
}

/// The log's samples with q̇ and q̈, computing those the log lacks (see the module doc).
pub fn samples(log: &Log, options: Derivatives) -> Result<(Samples, Option<FilterNote>), LogError> {
    if let (Some(qd), Some(qdd)) = (&log.qd, &log.qdd) {
        let samples = Samples {
            file: log.file.clone(),
            dof: log.dof,
            time: log.time.clone(),
            q: log.q.clone(),
            qd: qd.clone(),
            qdd: qdd.clone(),
            tau: log.tau.clone(),
        };
        return Ok((samples, None));
    }
    let step = uniform_step(log)?;
    let sample_rate = 1.0 / step;
    let cutoff = options
        .cutoff
        .unwrap_or_else(|| default_cutoff(sample_rate));
    if !(cutoff > 0.0 && cutoff < 0.5 * sample_rate) {
        let message = format!(
            "the filter cutoff {cutoff} Hz must lie between 0 and half the sample rate ({} Hz)",
            0.5 * sample_rate
        );
        return Err(at_sample(log, 0, message));
    }
    let dropped = 1 + (SETTLING_PERIODS * sample_rate / cutoff).ceil() as usize;
    if log.samples() <= 2 * dropped {
        let message = format!(
            "the log has {} samples; filtering at {cutoff} Hz drops {dropped} at each end (the filter's settling time, {SETTLING_PERIODS} / cutoff): log a longer motion, or log q̇ and q̈",
            log.samples()
        );
        return Err(at_sample(log, log.samples() - 1, message));
    }
    let filter = Butterworth4::new(cutoff / sample_rate);
    let n = log.dof;
    let columns = |values: &[f64]| -> Vec<Vec<f64>> {
        (0..n)
            .map(|j| filter.filtfilt(&column(values, n, j)))
            .collect()
    };
    let q = columns(&log.q);
    let qd_source = log.qd.as_ref().map(|qd| columns(qd));
    let inner = dropped..log.samples() - dropped;
    let mut out = Samples {
        file: log.file.clone(),
        dof: n,
        time: log.time[inner.clone()].to_vec(),
        q: Vec::new(),
        qd: Vec::new(),
        qdd: Vec::new(),
        tau: log.tau[n * dropped..n * (log.samples() - dropped)].to_vec(),
    };
    for k in inner {
        for j in 0..n {
            let (a, b, c) = (q[j][k - 1], q[j][k], q[j][k + 1]);
            out.q.push(b);
            out.qd.push(match &log.qd {
                Some(qd) => qd[k * n + j],
                None => (c - a) / (2.0 * step),
            });
            out.qdd.push(match (&log.qdd, &qd_source) {
                (Some(qdd), _) => qdd[k * n + j],
                (None, Some(v)) => (v[j][k + 1] - v[j][k - 1]) / (2.0 * step),
                (None, None) => (c - 2.0 * b + a) / (step * step),
            });
        }
    }
    let note = FilterNote {
        sample_rate,
        cutoff,
        dropped,
    };
    Ok((out, Some(note)))
}

/// Joint `j`'s values of a row-major N × n array.
fn column(values: &[f64], n: usize, j: usize) -> Vec<f64> {
    values.iter().skip(j).step_by(n).copied().collect()
}

/// An error at sample `k`'s time field.
fn at_sample(log: &Log, k: usize, message: String) -> LogError {
    LogError::At {
        file: log.file.clone(),
        line: log.lines[k],
        column: log.time_columns[k],
        message,
    }
}

/// The mean time step, if every step is within [`UNIFORM_TOLERANCE`] of it.
fn uniform_step(log: &Log) -> Result<f64, LogError> {
    let count = log.samples();
    let mean = (log.time[count - 1] - log.time[0]) / (count - 1) as f64;
    for k in 1..count {
        let step = log.time[k] - log.time[k - 1];
        if (step - mean).abs() > UNIFORM_TOLERANCE * mean {
            let message = format!(
                "time step {} s differs from the log's mean step {} s by more than {} %: \
                 differentiating q needs uniform sampling (log q̇ and q̈, or resample the log)",
                short(step),
                short(mean),
                UNIFORM_TOLERANCE * 100.0
            );
            return Err(at_sample(log, k, message));
        }
    }
    Ok(mean)
}

/// `x` to 6 significant digits, printed as short as it round-trips (0.0015, not 0.00149…).
fn short(x: f64) -> String {
    format!("{x:.5e}").parse::<f64>().unwrap_or(x).to_string()
}

/// One biquad section, transposed direct form II: y = b0 x + z1, z1' = b1 x − a1 y + z2,
/// z2' = b2 x − a2 y.
#[derive(Clone, Copy, Debug)]
struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
}

impl Biquad {
    /// The bilinear-transform low-pass with pre-warped K = tan(π f_c / f_s) and quality `q`.
    fn low_pass(k: f64, q: f64) -> Biquad {
        let norm = 1.0 / (1.0 + k / q + k * k);
        let b0 = k * k * norm;
        Biquad {
            b: [b0, 2.0 * b0, b0],
            a: [2.0 * (k * k - 1.0) * norm, (1.0 - k / q + k * k) * norm],
        }
    }

    /// Filters `x` in place, starting in the steady state for a constant input `x[0]`.
    fn run(&self, x: &mut [f64]) {
        let [b0, b1, b2] = self.b;
        let [a1, a2] = self.a;
        let Some(&x0) = x.first() else { return };
        // The steady state for a constant input x0 (the DC gain is 1, so y = x0).
        let mut z2 = (b2 - a2) * x0;
        let mut z1 = (1.0 - b0) * x0;
        for value in x.iter_mut() {
            let input = *value;
            let y = b0 * input + z1;
            z1 = b1 * input - a1 * y + z2;
            z2 = b2 * input - a2 * y;
            *value = y;
        }
    }
}

/// A 4th-order Butterworth low-pass as two biquad sections.
#[derive(Clone, Copy, Debug)]
struct Butterworth4 {
    sections: [Biquad; 2],
}

impl Butterworth4 {
    /// For the cutoff as a fraction of the sample rate (0 < `relative` < ½).
    fn new(relative: f64) -> Butterworth4 {
        let k = (std::f64::consts::PI * relative).tan();
        // The 4th-order Butterworth poles' quality factors: 1 / (2 cos(π/8)), 1 / (2 cos(3π/8)).
        let q = |angle: f64| 1.0 / (2.0 * angle.cos());
        let pi = std::f64::consts::PI;
        Butterworth4 {
            sections: [
                Biquad::low_pass(k, q(pi / 8.0)),
                Biquad::low_pass(k, q(3.0 * pi / 8.0)),
            ],
        }
    }

    fn run(&self, x: &mut [f64]) {
        for section in &self.sections {
            section.run(x);
        }
    }

    /// Zero-phase filtering: padded by odd reflection, forward, reversed, forward, reversed.
    fn filtfilt(&self, x: &[f64]) -> Vec<f64> {
        let count = x.len();
        let pad = (count - 1).min(PAD);
        let (first, last) = (x[0], x[count - 1]);
        let mut y = Vec::with_capacity(count + 2 * pad);
        y.extend((1..=pad).rev().map(|i| 2.0 * first - x[i]));
        y.extend_from_slice(x);
        y.extend((1..=pad).map(|i| 2.0 * last - x[count - 1 - i]));
        self.run(&mut y);
        y.reverse();
        self.run(&mut y);
        y.reverse();
        y[pad..pad + count].to_vec()
    }
}

/// Padding at each end (samples): SciPy pads by 3 × the filter length (15 here); longer
/// padding lets the start-up transient of a low cutoff die out before the data begin.
const PAD: usize = 600;

#[cfg(test)]
mod tests {
    use super::*;

    /// A log of q = A sin(ω t) + B cos(2ω t), sampled at `rate`, τ = 0.
    fn sine_log(rate: f64, seconds: f64, times: impl Fn(usize) -> f64) -> Log {
        let count = (rate * seconds) as usize + 1;
        let time: Vec<f64> = (0..count).map(times).collect();
        let q = time.iter().map(|&t| position(t)).collect();
        Log {
            file: "sine.csv".into(),
            dof: 1,
            time: time.clone(),
            q,
            qd: None,
            qdd: None,
            tau: vec![0.0; count],
            lines: (2..count + 2).collect(),
            time_columns: vec![1; count],
        }
    }

    const OMEGA: f64 = 2.0 * std::f64::consts::PI * 0.5;

    fn position(t: f64) -> f64 {
        0.8 * (OMEGA * t).sin() + 0.3 * (2.0 * OMEGA * t).cos()
    }

    fn velocity(t: f64) -> f64 {
        0.8 * OMEGA * (OMEGA * t).cos() - 0.6 * OMEGA * (2.0 * OMEGA * t).sin()
    }

    fn acceleration(t: f64) -> f64 {
        -0.8 * OMEGA * OMEGA * (OMEGA * t).sin() - 1.2 * OMEGA * OMEGA * (2.0 * OMEGA * t).cos()
    }

    fn max_error(
        samples: &Samples,
        f: impl Fn(&Samples, usize) -> f64,
        truth: fn(f64) -> f64,
    ) -> f64 {
        (0..samples.len())
            .map(|k| (f(samples, k) - truth(samples.time[k])).abs())
            .fold(0.0, f64::max)
    }

    /// q = 0.8 sin ωt + 0.3 cos 2ωt at 0.5 Hz, 1 kHz, 20 Hz cutoff: the Butterworth's gain at
    /// 1 Hz is 1 − 2e-11 (both passes), the central differences' errors are h²/6 |q⁽³⁾| ≤ 1.7e-5
    /// and h²/12 |q⁽⁴⁾| ≤ 4.5e-5: q within 1e-6 rad, q̇ within 3e-5 rad/s (of a 2.5 rad/s peak),
    /// q̈ within 1e-4 rad/s² (of 12 rad/s²), at every sample kept (the ends included).
    #[test]
    fn derivatives_of_a_sine_match_the_analytic_ones() {
        let log = sine_log(1000.0, 4.0, |k| k as f64 * 1e-3);
        let (samples, note) = super::samples(&log, Derivatives::default()).unwrap();
        let note = note.unwrap();
        assert_eq!(
            (note.sample_rate.round(), note.cutoff.round()),
            (1000.0, 20.0)
        );
        assert_eq!(note.dropped, 301);
        assert_eq!(samples.len(), log.samples() - 2 * 301);
        assert_eq!(samples.time[0], log.time[301]);
        assert!(max_error(&samples, |s, k| s.q[k], position) < 1e-6);
        assert!(max_error(&samples, |s, k| s.qd[k], velocity) < 3e-5);
        assert!(max_error(&samples, |s, k| s.qdd[k], acceleration) < 1e-4);
    }

    /// The filter removes what it must: white noise of σ = 1e-4 rad on q gives q̈ noise of
    /// σ·√(Σ w²) for the difference kernel; without the filter that is σ √6 / h² ≈ 245 rad/s²;
    /// with the 20 Hz cutoff it is about 0.14 rad/s² (σ (2π)² √(2 f_c⁵ / 5 f_s)): under 1.
    #[test]
    fn the_filter_suppresses_noise_before_the_second_difference() {
        let mut log = sine_log(1000.0, 4.0, |k| k as f64 * 1e-3);
        let mut state: u64 = 7;
        for q in &mut log.q {
            // A deterministic uniform noise of standard deviation 1e-4 (xorshift).
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            *q += 1e-4 * 12f64.sqrt() * ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5);
        }
        let (samples, _) = super::samples(&log, Derivatives::default()).unwrap();
        let rms = (0..samples.len())
            .map(|k| (samples.qdd[k] - acceleration(samples.time[k])).powi(2))
            .sum::<f64>()
            / samples.len() as f64;
        assert!(rms.sqrt() < 1.0, "q̈ noise rms {}", rms.sqrt());
    }

    #[test]
    fn logged_derivatives_are_used_as_they_are() {
        let mut log = sine_log(100.0, 1.0, |k| k as f64 * 0.01);
        log.qd = Some(log.time.iter().map(|&t| velocity(t)).collect());
        log.qdd = Some(log.time.iter().map(|&t| acceleration(t)).collect());
        let (samples, note) = super::samples(&log, Derivatives::default()).unwrap();
        assert_eq!(note, None);
        assert_eq!(Some(samples.qd), log.qd);
        // Only q̈ missing: it comes from the logged q̇ by central differences.
        log.qdd = None;
        let (samples, _) = super::samples(&log, Derivatives { cutoff: Some(20.0) }).unwrap();
        assert!(max_error(&samples, |s, k| s.qdd[k], acceleration) < 1e-2);
    }

    #[test]
    fn a_non_uniform_log_is_refused_at_the_sample() {
        let log = sine_log(1000.0, 1.0, |k| {
            k as f64 * 1e-3 + if k >= 500 { 5e-4 } else { 0.0 }
        });
        let message = super::samples(&log, Derivatives::default())
            .unwrap_err()
            .to_string();
        assert!(
            message.starts_with("sine.csv:502:1: time step 0.0015"),
            "{message}"
        );
        assert!(message.contains("needs uniform sampling"), "{message}");
    }

    #[test]
    fn a_log_shorter_than_the_filters_settling_is_refused() {
        let log = sine_log(1000.0, 0.5, |k| k as f64 * 1e-3);
        let message = super::samples(&log, Derivatives::default())
            .unwrap_err()
            .to_string();
        assert!(
            message.starts_with(
                "sine.csv:502:1: the log has 501 samples; filtering at 20 Hz drops 301"
            ),
            "{message}"
        );
    }

    #[test]
    fn a_cutoff_above_nyquist_is_refused() {
        let log = sine_log(100.0, 1.0, |k| k as f64 * 0.01);
        let message = super::samples(&log, Derivatives { cutoff: Some(60.0) })
            .unwrap_err()
            .to_string();
        assert!(
            message.contains("must lie between 0 and half the sample rate (50 Hz)"),
            "{message}"
        );
    }

    #[test]
    fn gautiers_cutoff_is_ten_times_the_highest_harmonic() {
        let trajectory = Fourier {
            period: 10.0,
            q0: vec![0.0],
            a: vec![vec![0.0; 5]],
            b: vec![vec![0.0; 5]],
        };
        assert!((cutoff_for(&trajectory) - 5.0).abs() < 1e-12);
    }
}
