//! What the excitation run prints: text for people, one JSON object for scripts.

use std::fmt::Write as _;

use super::ExciteRun;
use crate::sim::F_CPU;

fn span(v: &[u64]) -> (u64, u64) {
    (
        v.iter().copied().min().unwrap_or(0),
        v.iter().copied().max().unwrap_or(0),
    )
}

impl ExciteRun {
    /// Cycles per tick (interrupt to torques out), min and max over the run.
    pub fn tick_cycles(&self) -> (u64, u64) {
        span(&self.hil.tick_cycles)
    }

    /// Cycles of the control computation (reference, law, inverse dynamics), min and max.
    pub fn control_cycles(&self) -> (u64, u64) {
        span(&self.hil.control_cycles)
    }

    /// The summary as text.
    pub fn text(&self) -> String {
        let f = &self.options.trajectory;
        let (t0, t1) = self.tick_cycles();
        let (c0, c1) = self.control_cycles();
        let budget = (self.period * F_CPU).round() as u64;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "armgen-hil excite: {}, {} ticks of {} s ({:.3} s) following a {}-harmonic Fourier trajectory of period {} s",
            self.model,
            self.samples.len(),
            self.period,
            self.samples.len() as f64 * self.period,
            f.a.first().map_or(0, Vec::len),
            f.period
        );
        let _ = writeln!(
            s,
            "law: computed torque tau = ID(q, qd_ref, qdd_ref + Kp e + Kd e_dot), Kp = {} 1/s^2, Kd = {} 1/s",
            self.gains.0, self.gains.1
        );
        let _ = writeln!(
            s,
            "cycles per tick: {t0}..{t1} of {budget} ({:.1} % at most; control {c0}..{c1}); deadline misses {}, firmware overruns {}",
            t1 as f64 / budget as f64 * 100.0,
            self.hil.deadline_misses,
            self.hil.firmware_overruns
        );
        let _ = writeln!(
            s,
            "flash {} B, static RAM {} B; torques clamped at the limits: {}",
            self.flash_bytes, self.ram_bytes, self.hil.clamped
        );
        let errors: Vec<String> = self
            .max_tracking_error()
            .iter()
            .map(|e| format!("{e:.5}"))
            .collect();
        let _ = writeln!(
            s,
            "tracking error |q_true - q_ref|, largest per joint: {} (rad or m)",
            errors.join(" ")
        );
        for f in &self.failed {
            let _ = writeln!(s, "FAILED: {f}");
        }
        s
    }

    /// The summary as one JSON object.
    pub fn json(&self) -> serde_json::Value {
        let (t0, t1) = self.tick_cycles();
        let (c0, c1) = self.control_cycles();
        serde_json::json!({
            "model": self.model,
            "plant": self.plant.as_ref().map(|p| p.display().to_string()),
            "sample_period": self.period,
            "ticks": self.samples.len(),
            "gains": { "kp": self.gains.0, "kd": self.gains.1 },
            "cycles_per_tick": { "min": t0, "max": t1 },
            "control_cycles": { "min": c0, "max": c1 },
            "deadline_misses": self.hil.deadline_misses,
            "firmware_overruns": self.hil.firmware_overruns,
            "flash_bytes": self.flash_bytes,
            "ram_bytes": self.ram_bytes,
            "clamped": self.hil.clamped,
            "max_tracking_error": self.max_tracking_error(),
            "failed": self.failed,
        })
    }
}
