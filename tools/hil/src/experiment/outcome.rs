//! What a run of the runner found ([`Outcome`]): the runs, firmware beside host, and the
//! figures taken from them (cycles, load, deadline misses, the distance from the host run),
//! written as the runner's text, its JSON and its CSV trace.

use std::fmt::Write as _;

use arm_codegen::control::design;
use arm_codegen::control::experiments::WaypointRow;
use arm_codegen::control::simulate::{StepMetrics, Trajectory};
use arm_codegen::Analysis;
use serde::Serialize;

use super::table::{Column, Row, Table, TextLayout};
use super::Kind;
use crate::sim::{HilRun, F_CPU};

/// min / median / max.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Spread {
    // The fields in the JSON's (alphabetical) key order.
    /// Largest.
    pub max: u64,
    /// Median (the lower middle of an even count).
    pub median: u64,
    /// Smallest.
    pub min: u64,
}

impl Spread {
    /// Of a non-empty list (zeros for an empty one).
    pub fn of(values: &[u64]) -> Spread {
        let mut v = values.to_vec();
        v.sort_unstable();
        if v.is_empty() {
            return Spread::default();
        }
        Spread {
            min: v[0],
            median: v[(v.len() - 1) / 2],
            max: v[v.len() - 1],
        }
    }
}

/// One run: the firmware's and the host's.
#[derive(Clone, Debug)]
pub struct Pair {
    /// With the firmware in the loop.
    pub firmware: HilRun,
    /// The host simulation.
    pub host: Trajectory,
    /// Largest tool-position distance between the two over the run (m).
    pub gap: f64,
}

/// What the runner found.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// Model name.
    pub model: String,
    /// The experiment.
    pub kind: Kind,
    /// Disturbed.
    pub disturbed: bool,
    /// Weight set used.
    pub weights: String,
    /// The runs (one for the waypoints, one per joint for the step test).
    pub runs: Vec<Pair>,
    /// Waypoint rows, firmware and host (waypoint test).
    pub rows: Vec<(WaypointRow, WaypointRow)>,
    /// Step metrics of the joints whose runs completed: (joint, firmware, host).
    pub steps: Vec<(usize, StepMetrics, StepMetrics)>,
    /// Flash and RAM of the firmware (B).
    pub flash_bytes: u64,
    /// Static RAM (B).
    pub ram_bytes: u64,
    /// Control period (s).
    pub period: f64,
    /// The disturbed case's torque limits (N·m), per joint; empty when nominal.
    pub torque_limits: Vec<f64>,
    /// Checks not met, in words.
    pub failed: Vec<String>,
}

/// The JSON object (`--json`); the fields in alphabetical order, as the output has always
/// listed its keys.
#[derive(Serialize)]
struct Json<'a> {
    control_cycles: Spread,
    cpu_load: Load,
    cycles_per_tick: Spread,
    deadline_misses: usize,
    disturbed: bool,
    experiment: &'static str,
    failed: &'a [String],
    firmware_overruns: u64,
    flash_bytes: u64,
    host_gap: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    joints: Option<Vec<JointJson>>,
    model: &'a str,
    passed: bool,
    ram_bytes: u64,
    #[serde(skip_serializing_if = "Option::is_none")]
    rows: Option<Vec<WaypointJson<'a>>>,
    simulated_seconds: f64,
    speed: f64,
    weights: &'a str,
}

/// Share of the period the median and the longest tick take.
#[derive(Serialize)]
struct Load {
    max: f64,
    median: f64,
}

/// One joint of the step test.
#[derive(Serialize)]
struct JointJson {
    /// The metrics as `armgen simulate --json` writes them, keys sorted like every object
    /// of this output (a JSON value: its map is ordered by key).
    firmware: serde_json::Value,
    host: serde_json::Value,
    joint: usize,
}

/// One waypoint.
#[derive(Serialize)]
struct WaypointJson<'a> {
    error: [f64; 3],
    host_error: [f64; 3],
    host_reached: [f64; 3],
    reached: [f64; 3],
    reference: [f64; 3],
    waypoint: &'a str,
}

fn metrics_json(m: &StepMetrics) -> serde_json::Value {
    serde_json::to_value(m).expect("metrics serialise")
}

impl Outcome {
    fn all(&self, f: impl Fn(&HilRun) -> &Vec<u64>) -> Vec<u64> {
        self.runs
            .iter()
            .flat_map(|r| f(&r.firmware).clone())
            .collect()
    }
    /// Cycles per tick, from the tick's interrupt to its torques out.
    pub fn cycles_per_tick(&self) -> Spread {
        Spread::of(&self.all(|r| &r.tick_cycles))
    }
    /// Cycles of the control computation per tick.
    pub fn control_cycles(&self) -> Spread {
        Spread::of(&self.all(|r| &r.control_cycles))
    }
    /// Cycles around the control computation (sampling, torques out, wake-up), tick by tick:
    /// each tick's cycles less its control computation's.
    pub fn io_cycles(&self) -> Spread {
        let io: Vec<u64> = self
            .runs
            .iter()
            .flat_map(|r| {
                let f = &r.firmware;
                f.tick_cycles
                    .iter()
                    .zip(&f.control_cycles)
                    .map(|(&tick, &control)| tick.saturating_sub(control))
            })
            .collect();
        Spread::of(&io)
    }
    /// Deadline misses over all runs.
    pub fn deadline_misses(&self) -> usize {
        self.runs.iter().map(|r| r.firmware.deadline_misses).sum()
    }
    /// Largest firmware-to-host tool distance (m).
    pub fn gap(&self) -> f64 {
        self.runs.iter().map(|r| r.gap).fold(0.0, f64::max)
    }
    /// Simulated seconds over all runs.
    pub fn simulated_seconds(&self) -> f64 {
        self.runs.iter().map(|r| r.firmware.simulated_seconds).sum()
    }
    /// Simulated seconds per wall second.
    pub fn speed(&self) -> f64 {
        let wall: f64 = self.runs.iter().map(|r| r.firmware.wall_seconds).sum();
        self.simulated_seconds() / wall.max(1e-9)
    }
    /// Share of the period the median and the longest tick take.
    pub fn cpu_load(&self) -> (f64, f64) {
        let p = self.period * F_CPU;
        let s = self.cycles_per_tick();
        (s.median as f64 / p, s.max as f64 / p)
    }

    /// The JSON object (`--json`), on one line.
    pub fn json(&self) -> String {
        let (median, max) = self.cpu_load();
        let json = Json {
            control_cycles: self.control_cycles(),
            cpu_load: Load { max, median },
            cycles_per_tick: self.cycles_per_tick(),
            deadline_misses: self.deadline_misses(),
            disturbed: self.disturbed,
            experiment: match self.kind {
                Kind::Step => "step",
                Kind::Waypoints => "waypoints",
            },
            failed: &self.failed,
            firmware_overruns: self
                .runs
                .iter()
                .map(|r| u64::from(r.firmware.firmware_overruns))
                .sum(),
            flash_bytes: self.flash_bytes,
            host_gap: self.gap(),
            joints: (self.kind == Kind::Step).then(|| {
                self.steps
                    .iter()
                    .map(|(j, f, h)| JointJson {
                        firmware: metrics_json(f),
                        host: metrics_json(h),
                        joint: j + 1,
                    })
                    .collect()
            }),
            model: &self.model,
            passed: self.failed.is_empty(),
            ram_bytes: self.ram_bytes,
            rows: (self.kind == Kind::Waypoints).then(|| {
                self.rows
                    .iter()
                    .map(|(f, h)| WaypointJson {
                        error: f.error(),
                        host_error: h.error(),
                        host_reached: h.reached,
                        reached: f.reached,
                        reference: f.reference,
                        waypoint: &f.name,
                    })
                    .collect()
            }),
            simulated_seconds: self.simulated_seconds(),
            speed: self.speed(),
            weights: &self.weights,
        };
        serde_json::to_string(&json).expect("the outcome serialises")
    }

    /// The waypoint errors per axis (cm), firmware beside host.
    pub fn waypoint_table(&self) -> Table {
        Table {
            label: "waypoint",
            columns: vec![
                Column::centimetres("error x (cm)"),
                Column::centimetres("error y (cm)"),
                Column::centimetres("error z (cm)"),
            ],
            rows: self
                .rows
                .iter()
                .map(|(f, h)| {
                    let (e, he) = (f.error(), h.error());
                    Row {
                        label: f.name.clone(),
                        cells: (0..3)
                            .map(|i| [Some(e[i] * 100.0), Some(he[i] * 100.0)])
                            .collect(),
                    }
                })
                .collect(),
        }
    }

    /// The step metrics per joint, firmware beside host: the runner prints every column,
    /// the report all but the peak torque.
    pub fn step_table(&self) -> Table {
        Table {
            label: "joint",
            columns: vec![
                Column::new("rise (s)", 3, 7, Some(2)),
                Column::new("settling (s)", 3, 7, Some(2)),
                Column::new("overshoot (%)", 1, 5, Some(1)),
                Column::new("steady-state error (rad)", 5, 8, Some(4)),
                Column::new("peak torque (N·m)", 3, 6, None),
            ],
            rows: self
                .steps
                .iter()
                .map(|(j, f, h)| Row {
                    label: format!("θ{}", j + 1),
                    cells: vec![
                        [f.rise_time, h.rise_time],
                        [f.settling_time, h.settling_time],
                        [Some(f.overshoot), Some(h.overshoot)],
                        [Some(f.steady_state_error), Some(h.steady_state_error)],
                        [Some(f.peak_torque), Some(h.peak_torque)],
                    ],
                })
                .collect(),
        }
    }

    /// The disturbed case in words: payload, encoders, torque limits (one figure when every
    /// joint has the same).
    pub fn disturbance_text(&self) -> String {
        let (payload, bits, _) = super::DISTURBANCE;
        let l = &self.torque_limits;
        let limits = if l.windows(2).all(|w| w[0] == w[1]) {
            format!("±{} N·m", l.first().copied().unwrap_or(f64::INFINITY))
        } else {
            let each: Vec<String> = l.iter().map(|v| v.to_string()).collect();
            format!("±({}) N·m", each.join(", "))
        };
        format!(
            "{:.0} g payload, {bits}-bit encoders, {limits}",
            payload * 1e3
        )
    }

    /// The text report: the experiment's table, then the figures and the verdict.
    pub fn text(&self) -> String {
        let how = if self.disturbed {
            format!("disturbed ({})", self.disturbance_text())
        } else {
            "nominal".to_string()
        };
        let mut out = match self.kind {
            Kind::Waypoints => format!(
                "waypoint test, {how}, firmware in the loop (host simulation in brackets)\nwaypoint      error x (cm)        error y (cm)        error z (cm)\n{}",
                self.waypoint_table().text(TextLayout { label_width: 12, gap: "", trail: "   " })
            ),
            Kind::Step => format!(
                "step test, weights `{}`, {how}, firmware in the loop (host simulation in brackets)\njoint  rise(s)          settle(s)        overshoot(%)   sse(rad)            peak(N·m)\n{}",
                self.weights,
                self.step_table().text(TextLayout { label_width: 0, gap: " ", trail: "" })
            ),
        };
        self.figures_text(&mut out);
        out
    }

    /// The text report's lines after the table: distance from the host run, cycles and load,
    /// deadline misses, sizes, speed, verdict.
    fn figures_text(&self, out: &mut String) {
        let (c, k) = (self.cycles_per_tick(), self.control_cycles());
        let (median_load, max_load) = self.cpu_load();
        let _ = writeln!(
            out,
            "largest distance of the tool from the host run: {:.3} mm",
            self.gap() * 1e3
        );
        let _ = writeln!(
            out,
            "cycles_per_tick (interrupt to torques out): min {} median {} max {} of {} ({:.1} % median, {:.1} % max CPU load at {} Hz)",
            c.min,
            c.median,
            c.max,
            (self.period * F_CPU).round(),
            median_load * 100.0,
            max_load * 100.0,
            (1.0 / self.period).round()
        );
        let _ = writeln!(
            out,
            "control computation: min {} median {} max {} cycles; I/O and scheduling: {} cycles (median per tick)",
            k.min,
            k.median,
            k.max,
            self.io_cycles().median
        );
        let _ = writeln!(out, "deadline_misses: {}", self.deadline_misses());
        let _ = writeln!(
            out,
            "flash_bytes: {} of 32256, ram_bytes: {} of 2048 (static)",
            self.flash_bytes, self.ram_bytes
        );
        let sim = self.simulated_seconds();
        if sim > 0.0 {
            let _ = writeln!(
                out,
                "simulated {sim:.1} s at {:.1}× real time",
                self.speed()
            );
        }
        if self.failed.is_empty() {
            out.push_str("verdict: passed\n");
        } else {
            let _ = writeln!(out, "verdict: FAILED: {}", self.failed.join("; "));
        }
    }

    /// The time series (`--trace`): one row per tick and run, firmware and host.
    pub fn trace_csv(&self, analysis: &Analysis) -> String {
        let n = analysis.model.dof();
        let mut out = String::from("run,t");
        for prefix in ["q", "qd", "u", "host_q", "host_u"] {
            for i in 1..=n {
                let _ = write!(out, ",{prefix}{i}");
            }
        }
        out.push_str(",x,y,z,host_x,host_y,host_z\n");
        for (r, pair) in self.runs.iter().enumerate() {
            let (f, h) = (&pair.firmware.trajectory, &pair.host);
            for k in 0..f.t.len().min(h.t.len()) {
                let _ = write!(out, "{},{}", r + 1, f.t[k]);
                for v in f.q[k]
                    .iter()
                    .chain(&f.qd[k])
                    .chain(&f.u[k])
                    .chain(&h.q[k])
                    .chain(&h.u[k])
                {
                    let _ = write!(out, ",{v}");
                }
                for v in design::tool_position(analysis, &f.q[k])
                    .iter()
                    .chain(&design::tool_position(analysis, &h.q[k]))
                {
                    let _ = write!(out, ",{v}");
                }
                out.push('\n');
            }
        }
        out
    }
}
