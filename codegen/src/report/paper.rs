//! `armgen report`: the whole chain on one model — derivation, linearisation, LQR for every
//! weight set, the step and waypoint experiments — as `report.md` plus SVG plots.
//!
//! The text has no timestamp and no machine-dependent numbers, so the same model gives the
//! same report.

use std::fmt::Write as _;

use nalgebra::DMatrix;

use super::plots;
use crate::control::design::{self, Law};
use crate::control::experiments::{self, StepExperiment, WaypointExperiment};
use crate::control::simulate::{with_payload, SimConfig};
use crate::emit::latex;
use crate::program::Inputs;
use crate::{analyze, Analysis};

/// The settings of the experiments, stated in the report.
#[derive(Clone, Debug)]
pub struct ReportSettings {
    /// Step test: controller period (s), RK4 step (s) and duration (s).
    pub step: (f64, f64, f64),
    /// Waypoint test: move and hold times per waypoint (s).
    pub waypoint_timing: (f64, f64),
    /// Disturbance case: payload (kg), encoder bits, torque limit (N·m).
    pub disturbance: (f64, u32, f64),
    /// A tuning spec (its path as shown, and its text): when given, the report tunes a weight
    /// set to it (`armgen tune`) and shows it beside the model's sets.
    pub spec: Option<(String, String)>,
    /// The firmware-in-the-loop section (markdown from `armgen-hil MODEL --report`), or why
    /// it was not run.
    pub firmware: Result<String, String>,
}

impl Default for ReportSettings {
    fn default() -> Self {
        ReportSettings {
            step: (1e-4, 1e-4, 10.0),
            waypoint_timing: (1.5, 1.5),
            disturbance: (0.05, 12, 1.5),
            spec: None,
            firmware: Err("not requested".into()),
        }
    }
}

/// A value rounded to `digits` decimals, with a negative zero made positive (no "-0.00000").
fn rounded(v: f64, digits: i32) -> f64 {
    let scale = 10f64.powi(digits);
    (v * scale).round() / scale + 0.0
}

fn matrix(m: &DMatrix<f64>) -> String {
    let mut out = String::from("```text\n");
    for i in 0..m.nrows() {
        let row: Vec<String> = (0..m.ncols())
            .map(|j| format!("{:>11.5}", rounded(m[(i, j)], 5)))
            .collect();
        let _ = writeln!(out, "{}", row.join(" "));
    }
    out.push_str("```\n");
    out
}

fn vector(v: &[f64]) -> String {
    format!(
        "({})",
        v.iter()
            .map(|x| format!("{:.5}", rounded(*x, 5)))
            .collect::<Vec<_>>()
            .join(", ")
    )
}

/// A time of a step response, "—" when the response never gets there in the run.
fn seconds(v: Option<f64>) -> String {
    match v {
        None => "—".into(),
        Some(v) => format!("{v:.3}"),
    }
}

/// The step experiments of every weight set but the waypoint set (model's law) and the comparison laws for
/// the default weights.
pub struct StepResults {
    /// One per weight set, in model order (the model's controller form).
    pub by_weights: Vec<StepExperiment>,
    /// The default weights with every law.
    pub by_law: Vec<StepExperiment>,
}

/// Runs the report's experiments.
pub fn run_steps(
    a: &Analysis,
    settings: &ReportSettings,
    progress: &mut dyn FnMut(&str),
) -> Result<StepResults, String> {
    let ctl = a
        .model
        .controller
        .as_ref()
        .ok_or("the model has no controller section")?;
    let law = Law::from(ctl.form);
    let (period, step, duration) = settings.step;
    let config = SimConfig {
        step,
        period,
        duration,
        torque_limits: None,
        encoder_bits: None,
        differenced_velocity: false,
    };
    let mut by_weights = Vec::new();
    // The waypoint weights are for small moves along a trajectory, not for 90° steps.
    let waypoint_only = ctl.waypoint_weights != ctl.default_weights;
    for (k, w) in ctl.weights.iter().enumerate() {
        if waypoint_only && k == ctl.waypoint_weights {
            continue;
        }
        progress(&format!("step test, weights `{}`", w.name));
        by_weights.push(experiments::step_test(a, w, law, &config)?);
    }
    let mut by_law = Vec::new();
    for l in [
        Law::Feedforward,
        Law::GravityCompensation,
        Law::PaperZeroInput,
    ] {
        progress(&format!("step test, {}", l.label()));
        by_law.push(experiments::step_test(
            a,
            &ctl.weights[ctl.default_weights],
            l,
            &config,
        )?);
    }
    Ok(StepResults { by_weights, by_law })
}

/// The nominal and disturbed waypoint runs.
pub fn run_waypoints(
    a: &Analysis,
    settings: &ReportSettings,
    progress: &mut dyn FnMut(&str),
) -> Result<(WaypointExperiment, WaypointExperiment), String> {
    let ctl = a
        .model
        .controller
        .as_ref()
        .ok_or("the model has no controller section")?;
    let law = Law::from(ctl.form);
    let w = &ctl.weights[ctl.waypoint_weights];
    let (move_time, hold_time) = settings.waypoint_timing;
    let mut nominal_cfg = SimConfig::new(0.0);
    nominal_cfg.period = ctl.sample_period;
    progress("waypoint test, nominal");
    let nominal = experiments::waypoint_test(a, a, w, law, &nominal_cfg, move_time, hold_time)?;
    let (payload, bits, limit) = settings.disturbance;
    let plant = analyze(with_payload(&a.model, payload));
    let mut cfg = nominal_cfg.clone();
    cfg.encoder_bits = Some(bits);
    cfg.torque_limits = Some(vec![limit; a.model.dof()]);
    progress("waypoint test, disturbed");
    let disturbed = experiments::waypoint_test(a, &plant, w, law, &cfg, move_time, hold_time)?;
    Ok((nominal, disturbed))
}

fn tool_path(a: &Analysis, e: &WaypointExperiment) -> Vec<[f64; 3]> {
    e.trajectory
        .q
        .iter()
        .step_by(2)
        .map(|q| crate::control::design::tool_position(a, q))
        .collect()
}

fn waypoint_table(out: &mut String, e: &WaypointExperiment) -> f64 {
    let _ = writeln!(out, "| waypoint | reference x, y, z (cm) | reached x, y, z (cm) | error x | error y | error z |");
    let _ = writeln!(out, "|---|---|---|---:|---:|---:|");
    let mut worst: f64 = 0.0;
    for r in &e.rows {
        let err = r.error();
        worst = worst.max(err.iter().copied().fold(0.0, f64::max));
        let cm = |p: [f64; 3]| {
            format!(
                "{:.2}, {:.2}, {:.2}",
                p[0] * 100.0 + 0.0,
                p[1] * 100.0 + 0.0,
                p[2] * 100.0 + 0.0
            )
        };
        let _ = writeln!(
            out,
            "| {} | {} | {} | {:.3} | {:.3} | {:.3} |",
            r.name,
            cm(r.reference),
            cm(r.reached),
            err[0] * 100.0,
            err[1] * 100.0,
            err[2] * 100.0
        );
    }
    worst
}

/// Where a weight set comes from: a short class read from the model file's comment above it,
/// and the comment itself.
pub fn source_label(w: &crate::model::NamedWeights) -> String {
    let c = w.source.to_lowercase();
    let class = if c.contains("armgen tune") {
        "tuned by `armgen tune`"
    } else if c.contains("ours") || c.contains("armgen") {
        "armgen's own, not the paper's"
    } else if c.contains("unreadable") || c.contains("damaged") || c.contains("reading") {
        "the paper's, as read from damaged text"
    } else if c.is_empty() {
        "not stated in the model file"
    } else {
        "the source the model file names"
    };
    if w.source.is_empty() {
        format!("source: {class}")
    } else {
        format!("source: {class} (model file: “{}”)", w.source)
    }
}

/// A change within this share of the value counts as no change (Table 2's claims).
pub const CLAIM_BAND: f64 = 0.01;

/// Table 2's claims against one weight change: (label, set name, "faster/more torque" expected).
const CLAIMS: [(&str, &str, bool); 4] = [
    ("Q increased", "q_up", true),
    ("Q decreased", "q_down", false),
    ("R increased", "r_up", false),
    ("R decreased", "r_down", true),
];

/// Writes the report. `errata` is the paper's errata text (Markdown), when the model has one.
/// Returns the files: `report.md` and the SVG plots.
pub fn report(
    a: &Analysis,
    errata: Option<&str>,
    settings: &ReportSettings,
    progress: &mut dyn FnMut(&str),
) -> Result<Vec<(String, String)>, String> {
    let model = &a.model;
    let ctl = model
        .controller
        .as_ref()
        .ok_or("the model has no controller section: nothing to design")?;
    // Fail before any work: the waypoint experiment needs the closed-form IK.
    if !a
        .functions
        .programs
        .iter()
        .any(|p| p.name == "inverse_kinematics")
    {
        return Err("the model declares no inverse kinematics (an `ik` section), which the report's waypoint experiment needs".into());
    }
    let n = model.dof();
    let pool = &a.derivation.pool;
    let d = &a.derivation.dynamics;
    let mut files = Vec::new();
    let mut md = String::new();
    let _ = writeln!(md, "# armgen report: `{}`\n", model.name);
    let _ = writeln!(md, "{}\n", model.description);
    let _ = writeln!(md, "Generated by `armgen report` from `{}`: the derivation, the linearisation, the LQR for every weight set, and the paper's step and waypoint experiments on the nonlinear model. SI units throughout (angles in rad unless marked).\n", crate::emit::generated_from(&model.source));

    // 1. Model.
    let _ = writeln!(md, "## 1. Model\n");
    let _ = writeln!(md, "| joint | kind | parent → child | origin xyz (m) | axis | friction | armature |\n|---|---|---|---|---|---:|---:|");
    for j in &model.joints {
        let _ = writeln!(
            md,
            "| {} | {:?} | {} → {} | {:?} | {:?} | {} | {} |",
            j.name,
            j.kind,
            model.links[j.parent].name,
            model.links[j.child].name,
            j.xyz,
            j.axis,
            j.friction,
            j.armature
        );
    }
    let _ = writeln!(
        md,
        "\n| link | mass (kg) | centre of mass (m) |\n|---|---:|---|"
    );
    for l in &model.links {
        let _ = writeln!(md, "| {} | {} | {:?} |", l.name, l.mass, l.com);
    }

    // 2. Equations.
    progress("equations");
    let _ = writeln!(md, "\n## 2. Derived equations\n");
    if !super::formulas_printable(a) {
        let _ = writeln!(
            md,
            "The expanded formulas of this model are too large to print; it is derived in the recursive form (operation counts per function, both forms where derived):\n\n```text\n{}```\n",
            super::structure_text(a)
        );
    } else {
        let _ = writeln!(md, "Derived symbolically from the model (M = Σ mᵢJᵥᵢᵀJᵥᵢ + JωᵢᵀRᵢIᵢRᵢᵀJωᵢ, G = ∂V/∂q, C from the Christoffel symbols of M), not typed in. Coefficients are rounded to six digits here; the emitted code keeps full precision.\n");
        let _ = writeln!(
            md,
            "$$T = {}$$\n",
            latex::expression(pool, d.kinetic_energy)
        );
        let _ = writeln!(
            md,
            "$$V = {}$$\n",
            latex::expression(pool, d.potential_energy)
        );
        for i in 0..n {
            for j in i..n {
                let _ = writeln!(
                    md,
                    "$$M_{{{}{}}} = {}$$\n",
                    i + 1,
                    j + 1,
                    latex::expression(pool, d.mass_matrix[i][j])
                );
            }
        }
        for i in 0..n {
            let _ = writeln!(
                md,
                "$$(C\\dot\\theta)_{{{}}} = {}$$\n",
                i + 1,
                latex::expression(pool, d.coriolis[i])
            );
        }
        for i in 0..n {
            let _ = writeln!(
                md,
                "$$G_{{{}}} = {}$$\n",
                i + 1,
                latex::expression(pool, d.gravity[i])
            );
        }
    }
    if let Some(text) = errata {
        let _ = writeln!(md, "## 3. Errata of the paper\n\n{}\n", text.trim());
    } else {
        let _ = writeln!(
            md,
            "## 3. Errata\n\nNo source to compare with for this model.\n"
        );
    }

    // 4. Operating point.
    progress("linearisation");
    let q_star = &ctl.operating_q;
    let ff = design::design_model(a, Law::Feedforward, q_star)
        .map_err(|e| format!("operating point: {e}"))?;
    let gc = design::design_model(a, Law::GravityCompensation, q_star)
        .map_err(|e| format!("operating point: {e}"))?;
    let zero = vec![0.0; n];
    let accel_zero = a
        .functions
        .get("forward_dynamics")
        .expect("every model has forward dynamics")
        .run(&Inputs {
            q: q_star,
            qd: &zero,
            tau: &zero,
            ..Default::default()
        })
        .map_err(|e| e.to_string())?
        .remove(0);
    let _ = writeln!(md, "## 4. Operating point and linearisation\n");
    let _ = writeln!(md, "x* = (q*, 0) with q* = {}. The holding input is u* = G(q*) = {} N·m, and f(x*, u*) = 0: the largest |q̈| there is {:.1e} rad/s² (rounding).\n", vector(q_star), vector(&ff.u_star), ff.drift);
    let _ = writeln!(md, "With the paper's u* = 0 instead, q̈(x*, 0) = {} rad/s²: the arm falls, so x* is not an equilibrium and ẋ = Ax + Bu is not the linearisation there. The consistent designs below use u* = G(q*).\n", vector(&accel_zero));
    let _ = writeln!(md, "Feedforward design model (u = G(q_ref) − K(x − x_ref)), A = ∂f/∂x at (x*, u*), with the gravity gradient −M⁻¹∂G/∂q; rows q̇ then q̈, columns q then q̇ (upper right dimensionless, lower left 1/s², lower right 1/s):\n\n{}", matrix(&ff.a));
    let _ = writeln!(
        md,
        "B = ∂f/∂u = [0; M⁻¹(q*)] (lower block rad/(N·m·s²)):\n\n{}",
        matrix(&ff.b)
    );
    let _ = writeln!(md, "Gravity-compensated design model (u = G(q) − K(x − x_ref)): the same B, and A without the gravity term:\n\n{}", matrix(&gc.a));

    // 5. Gains.
    progress("LQR gains");
    let mut printed_stable: Option<(bool, f64)> = None;
    let _ = writeln!(md, "## 5. LQR gains\n");
    let _ = writeln!(md, "Continuous-time K from the CARE (sign function + Newton–Kleinman), discrete-time K from the DARE on the exact zero-order-hold discretisation at T = {} s (what the {} Hz controller applies). Residuals are relative (Frobenius).\n", ctl.sample_period, (1.0 / ctl.sample_period).round());
    for w in &ctl.weights {
        let (q, r) = design::weights(w);
        let qd: Vec<f64> = (0..2 * n).map(|i| q[(i, i)]).collect();
        let rd: Vec<f64> = (0..n).map(|i| r[(i, i)]).collect();
        let _ = writeln!(
            md,
            "### Weights `{}`: Q = diag{}, R = diag{}\n\n{}.\n",
            w.name,
            vector(&qd),
            vector(&rd),
            source_label(w)
        );
        for law in [Law::Feedforward, Law::GravityCompensation] {
            let dsg = design::design(a, law, q_star, &q, &r, Some(ctl.sample_period))
                .map_err(|e| format!("weights `{}`: {e}", w.name))?;
            let disc = dsg.discrete.as_ref().expect("a period was given");
            let eig: Vec<String> = dsg
                .continuous
                .closed_loop_eigenvalues
                .iter()
                .map(|l| {
                    if l.im.abs() < 1e-9 {
                        format!("{:.3}", l.re)
                    } else {
                        format!("{:.3}{:+.3}i", l.re, l.im)
                    }
                })
                .collect();
            let _ = writeln!(md, "{}: continuous K (residual {:.1e}, closed-loop eigenvalues {} 1/s; stabilising: {}); columns q (N·m/rad) then q̇ (N·m·s/rad):\n\n{}", law.label(), dsg.continuous.residual, eig.join(", "), dsg.continuous.stabilising, matrix(&dsg.continuous.k));
            let _ = writeln!(
                md,
                "discrete K at T = {} s (residual {:.1e}, spectral radius {:.4}; same units):\n\n{}",
                ctl.sample_period,
                disc.residual,
                disc.closed_loop_eigenvalues
                    .iter()
                    .map(|l| l.norm())
                    .fold(0.0, f64::max),
                matrix(&disc.k)
            );
        }
    }
    // The gain printed in a source: its closed loop under each law, and (below) its runs.
    let mut printed: Option<DMatrix<f64>> = None;
    if let Some(k) = &ctl.reference_gain {
        let kp = DMatrix::from_fn(n, 2 * n, |i, j| k[i][j]);
        let _ = writeln!(
            md,
            "### The gain printed in the source (section 3.2)\n\nColumns q (N·m/rad) then q̇ (N·m·s/rad):\n\n{}",
            matrix(&kp)
        );
        let m11 = ff.b[(n, 0)].recip();
        let (k1, k4) = (kp[(0, 0)], kp[(0, n)]);
        let ratios: Vec<f64> = ctl.weights.iter().map(|w| w.q[0][0] / w.r[0][0]).collect();
        let (lo, hi) = ratios
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        let fit = k1 * k1;
        let inside = ratios.iter().any(|&r| (r - fit).abs() <= 0.05 * fit);
        let _ = writeln!(md, "Its Q and R are not given. Its first row is that of a continuous LQR of joint 1 alone (a double integrator with inertia M11(q*) = {:.5} kg·m²), for which K = [√(Q11/R11), √(Q44/R11 + 2·M11·√(Q11/R11))]: the printed values fit Q11/R11 = {:.4} and Q44/R11 = {:.4}. The model's weight sets have Q11/R11 from {:.4} to {:.4}: {}.\n", m11, fit, k4 * k4 - 2.0 * m11 * k1, lo, hi, if inside { "one of them is within 5 % of the fit" } else { "none of them is within 5 % of the fit" });
        let _ = writeln!(md, "| law | closed-loop eigenvalues of A − BK (1/s) | stable (continuous) | spectral radius at T = {} s | stable (discrete) |\n|---|---|---|---:|---|", ctl.sample_period);
        for law in [
            Law::Feedforward,
            Law::GravityCompensation,
            Law::PaperZeroInput,
        ] {
            let Ok(dm) = design::design_model(a, law, q_star) else {
                continue;
            };
            let eig = crate::control::lqr::eigenvalues(&(&dm.a - &dm.b * &kp)).unwrap_or_default();
            let (ad, bd) = crate::control::lqr::discretize(&dm.a, &dm.b, ctl.sample_period);
            let radius = crate::control::lqr::eigenvalues(&(&ad - &bd * &kp))
                .unwrap_or_default()
                .iter()
                .map(|l| l.norm())
                .fold(0.0, f64::max);
            let text: Vec<String> = eig
                .iter()
                .map(|l| {
                    if l.im.abs() < 1e-9 {
                        format!("{:.3}", rounded(l.re, 3))
                    } else {
                        format!("{:.3}{:+.3}i", rounded(l.re, 3), rounded(l.im, 3))
                    }
                })
                .collect();
            let stable = !eig.is_empty() && eig.iter().all(|l| l.re < 0.0);
            let _ = writeln!(
                md,
                "| {} | {} | {} | {:.4} | {} |",
                law.label(),
                text.join(", "),
                if stable { "yes" } else { "no" },
                radius,
                if radius < 1.0 { "yes" } else { "no" }
            );
            if law == Law::from(ctl.form) {
                printed_stable = Some((stable, radius));
            }
        }
        let _ = writeln!(md);
        printed = Some(kp);
    }

    // 6. Step test.
    let mut steps = run_steps(a, settings, progress)?;
    // A set tuned to the spec, run beside the model's.
    let tuned = match &settings.spec {
        None => None,
        Some((path, text)) => {
            progress("tuning to the spec");
            let plan =
                crate::control::tune::load_spec(text, path, model).map_err(|e| e.to_string())?;
            let t = crate::control::tune::tune(a, &plan, None, "tuned", &mut |_| {})?;
            let initial =
                crate::control::tune::evaluate(a, &plan, &ctl.weights[ctl.default_weights]);
            let (sp, st, sd) = settings.step;
            let cfg = SimConfig {
                step: st,
                period: sp,
                duration: sd,
                torque_limits: None,
                encoder_bits: None,
                differenced_velocity: false,
            };
            steps.by_weights.push(experiments::step_test(
                a,
                &t.best.weights,
                Law::from(ctl.form),
                &cfg,
            )?);
            Some((path.clone(), plan, t, initial))
        }
    };
    let (period, step, duration) = settings.step;
    let _ = writeln!(md, "## 6. Step test (section 3.1)\n");
    // How well conditioned M is where each step starts (computed, for the text below).
    let conditioning: Vec<String> = (0..n)
        .map(|j| {
            let mut q0 = q_star.clone();
            q0[j] = 0.0;
            let m = a
                .functions
                .get("mass_matrix")
                .expect("every model has a mass matrix")
                .run(&Inputs {
                    q: &q0,
                    ..Default::default()
                })
                .map(|o| DMatrix::from_row_slice(n, n, &o[0]))
                .ok();
            let cond = m
                .map(|m| m.symmetric_eigenvalues())
                .map(|e| e.max() / e.min().max(f64::MIN_POSITIVE));
            format!(
                "θ{}: {}",
                j + 1,
                cond.map_or("—".to_string(), |c| format!("{c:.3e}"))
            )
        })
        .collect();
    let _ = writeln!(md, "Each joint in turn steps from 0 to 90° from rest while the others sit at q*, on the nonlinear model (RK4, {} s steps), for {} s, with the gain designed at q* and the controller at {} s (zero-order hold). A joint at a time, as the paper does. The condition number of M where each step starts is {} (a large one means fast modes, which is why this test runs the controller faster than the model's {} s period; section 8 uses that period). Rise time 10–90 %, settling to within 2 % of the step, overshoot in % of the step, steady-state error at the end, peak |τ| and ∫τ² dt of the stepping joint.\n", step, duration, period, conditioning.join(", "), ctl.sample_period);
    let _ = writeln!(md, "| weights | joint | rise (s) | settling (s) | overshoot (%) | steady-state error (rad) | peak torque (N·m) | effort ∫τ²dt (N²·m²·s) |\n|---|---|---:|---:|---:|---:|---:|---:|");
    for e in &steps.by_weights {
        for (j, m) in e.metrics.iter().enumerate() {
            let _ = writeln!(
                md,
                "| {} | θ{} | {} | {} | {:.1} | {:.4} | {:.3} | {:.4} |",
                e.weights,
                j + 1,
                seconds(m.rise_time),
                seconds(m.settling_time),
                m.overshoot,
                m.steady_state_error,
                m.peak_torque,
                m.effort
            );
        }
    }
    let _ = writeln!(
        md,
        "\nThe three control laws with the default weights `{}`:\n",
        ctl.weights[ctl.default_weights].name
    );
    let _ = writeln!(md, "| law | joint | rise (s) | settling (s) | overshoot (%) | steady-state error (rad) | peak torque (N·m) |\n|---|---|---:|---:|---:|---:|---:|");
    for e in &steps.by_law {
        for (j, m) in e.metrics.iter().enumerate() {
            let _ = writeln!(
                md,
                "| {} | θ{} | {} | {} | {:.1} | {:.4} | {:.3} |",
                e.law.label(),
                j + 1,
                seconds(m.rise_time),
                seconds(m.settling_time),
                m.overshoot,
                m.steady_state_error,
                m.peak_torque
            );
        }
    }
    let _ = writeln!(md, "\nThe paper's law has no gravity term: where gravity loads a joint its steady-state error above is not zero, since LQR without the holding input cannot reach the reference.\n");
    let sets: Vec<&StepExperiment> = steps.by_weights.iter().collect();
    for (j, joint) in model.joints.iter().enumerate() {
        let name = format!("step_joint{}.svg", j + 1);
        files.push((name.clone(), plots::step_comparison(&sets, j)?));
        let _ = writeln!(md, "![step of θ{} ({}), every weight set]({name})\n\n*θ{} ({}) steps in its own run while the other joints hold at q\\*; one trace per weight set, the dashed line is the step target.*\n", j + 1, joint.name, j + 1, joint.name);
    }

    // The printed gain's step runs.
    let mut verdict: Vec<(String, &'static str, String)> = Vec::new();
    if let Some(kp) = &printed {
        let law = Law::from(ctl.form);
        let cfg = SimConfig {
            step,
            period,
            duration,
            torque_limits: None,
            encoder_bits: None,
            differenced_velocity: false,
        };
        let _ = writeln!(md, "The gain printed in the source, applied as given ({}), each joint stepping in its own run as above:\n", law.label());
        let _ = writeln!(md, "| joint | rise (s) | settling (s) | overshoot (%) | steady-state error (rad) | peak torque (N·m) |\n|---|---:|---:|---:|---:|---:|");
        for j in 0..n {
            match experiments::step_run(a, law, kp, &cfg, j) {
                Ok((run, start, target)) => {
                    let m = crate::control::simulate::step_metrics(&run, j, start[j], target[j]);
                    let _ = writeln!(
                        md,
                        "| θ{} | {} | {} | {:.1} | {:.4} | {:.3} |",
                        j + 1,
                        seconds(m.rise_time),
                        seconds(m.settling_time),
                        m.overshoot,
                        m.steady_state_error,
                        m.peak_torque
                    );
                }
                Err(e) => {
                    let _ = writeln!(md, "| θ{} | {e} | | | | |", j + 1);
                }
            }
        }
        let _ = writeln!(md);
    }

    // 7. Table 2's claims, when the model has the sets they compare.
    let base = steps.by_weights.iter().find(|e| e.weights == "initial");
    let claims: Vec<(&str, &StepExperiment, bool)> = CLAIMS
        .iter()
        .filter_map(|&(label, set, more)| {
            steps
                .by_weights
                .iter()
                .find(|e| e.weights == set)
                .map(|e| (label, e, more))
        })
        .collect();
    if let (Some(base), false) = (base, claims.is_empty()) {
        let _ = writeln!(md, "## 7. Table 2's claims, checked\n");
        let _ = writeln!(md, "Table 2 says more Q gives a faster rise and more torque, more R a slower rise and less torque. Against the `initial` set, per joint; a change within ±{} % of the `initial` value counts as no change (neither holds nor fails):\n", CLAIM_BAND * 100.0);
        let _ = writeln!(md, "| change | joint | rise: initial → changed (s) | faster as claimed? | peak torque: initial → changed (N·m) | torque as claimed? |\n|---|---|---|---|---|---|");
        let (mut holds, mut fails, mut within, mut untestable) = (0, 0, 0, 0);
        for &(label, e, more) in &claims {
            for j in 0..n {
                // `more`: the change should speed the rise and raise the torque.
                let judge = |a: Option<f64>, b: Option<f64>, should_rise: bool| -> &'static str {
                    match (a, b) {
                        (Some(a), Some(b)) => {
                            if (b - a).abs() <= CLAIM_BAND * a.abs() {
                                "within band"
                            } else if (b > a) == should_rise {
                                "holds"
                            } else {
                                "fails"
                            }
                        }
                        _ => "cannot be tested (no rise)",
                    }
                };
                let (r0, r1) = (base.metrics[j].rise_time, e.metrics[j].rise_time);
                let (t0, t1) = (base.metrics[j].peak_torque, e.metrics[j].peak_torque);
                let rv = judge(r0, r1, !more);
                let tv = judge(Some(t0), Some(t1), more);
                for v in [rv, tv] {
                    match v {
                        "holds" => holds += 1,
                        "fails" => fails += 1,
                        "within band" => within += 1,
                        _ => untestable += 1,
                    }
                }
                let _ = writeln!(
                    md,
                    "| {label} | θ{} | {} → {} | {rv} | {:.4} → {:.4} | {tv} |",
                    j + 1,
                    seconds(r0),
                    seconds(r1),
                    t0,
                    t1
                );
            }
        }
        let total = claims.len() * n * 2;
        let _ = writeln!(md, "\nOf the {total} per-joint claims: {holds} hold, {fails} fail, {within} change by less than ±{} %, {untestable} cannot be tested.\n", CLAIM_BAND * 100.0);
        // How each changed set differs from `initial`, computed from the weights.
        let wset = |name: &str| ctl.weights.iter().find(|w| w.name == name);
        if let Some(w0) = wset("initial") {
            let _ = writeln!(md, "The changed sets scale the diagonal unevenly (per entry, changed / initial):\n\n| set | Q position entries | Q velocity entries | R entries |\n|---|---|---|---|");
            for &(_, e, _) in &claims {
                if let Some(w) = wset(&e.weights) {
                    let ratio = |a: &[Vec<f64>], b: &[Vec<f64>], range: std::ops::Range<usize>| {
                        range
                            .map(|i| format!("{:.3}", b[i][i] / a[i][i]))
                            .collect::<Vec<_>>()
                            .join(", ")
                    };
                    let _ = writeln!(
                        md,
                        "| `{}` | {} | {} | {} |",
                        w.name,
                        ratio(&w0.q, &w.q, 0..n),
                        ratio(&w0.q, &w.q, n..2 * n),
                        ratio(&w0.r, &w.r, 0..n)
                    );
                }
            }
            let _ = writeln!(md, "\nThe peak torque of a step is set by the position gain times the initial error, so it follows √(Q_pos/R), not Q or R alone; and raising the velocity weights more than the position weights adds damping, which can slow the rise. What LQR does guarantee — scaling all of R up (or Q down) never increases the control energy and never decreases the state cost, from a fixed initial state of the linear loop — is asserted in the test suite.\n");
        }
        verdict.push((
            "Table 2: more Q → faster rise and more torque, more R → slower and less".into(),
            if fails == 0 && untestable == 0 { "holds" } else { "fails" },
            format!("{holds} of {total} per-joint claims hold, {fails} fail, {within} within ±{} %, {untestable} untestable (section 7)", CLAIM_BAND * 100.0),
        ));
        // The paper's sets only (not a tuned one).
        let max_overshoot = std::iter::once(base)
            .chain(claims.iter().map(|c| c.1))
            .flat_map(|e| e.metrics.iter().map(|m| m.overshoot))
            .fold(0.0_f64, f64::max);
        if max_overshoot < 0.1 {
            verdict.push((
                "Table 2: overshoot rises with Q and falls with R".into(),
                "cannot be tested",
                format!("no step run of any weight set overshoots (largest {max_overshoot:.3} %)"),
            ));
        }
    }

    // 8. Waypoints.
    let (nominal, disturbed) = run_waypoints(a, settings, progress)?;
    let (payload, bits, limit) = settings.disturbance;
    let (move_time, hold_time) = settings.waypoint_timing;
    let _ = writeln!(md, "## 8. Waypoint test (section 3.2, Tables 3 and 4)\n");
    let _ = writeln!(
        md,
        "Joint targets by the closed-form IK (the paper's branch, θ3 ∈ (0, π)):\n"
    );
    let _ = writeln!(
        md,
        "| waypoint | x, y, z (cm) | θ1, θ2, θ3 (deg) |\n|---|---|---|"
    );
    for (w, q) in model.waypoints.iter().zip(&nominal.joint_targets) {
        let _ = writeln!(
            md,
            "| {} | {:.1}, {:.1}, {:.1} | {:.2}, {:.2}, {:.2} |",
            w.name,
            w.xyz[0] * 100.0,
            w.xyz[1] * 100.0,
            w.xyz[2] * 100.0,
            q[0].to_degrees(),
            q[1].to_degrees(),
            q[2].to_degrees()
        );
    }
    let _ = writeln!(md, "\nThe arm starts at rest on waypoint 1, moves to each next one along a minimum-jerk joint trajectory in {move_time} s and holds for {hold_time} s; the position is measured at the end of each hold. Controller: {}, weights `{}`, at {} Hz, with gains designed at every waypoint and, each tick, the one of the waypoint nearest to the reference applied (gain scheduling: the paper's \"gain tuned for the trajectory\" done per operating point; switching by segment instead applies a gain designed for a very different M11 and goes unstable at this rate leaving the pick and place points).\n", Law::from(ctl.form).label(), ctl.weights[ctl.waypoint_weights].name, (1.0 / ctl.sample_period).round());
    let _ = writeln!(md, "Nominal (plant = model, exact sensors):\n");
    let worst_nominal = waypoint_table(&mut md, &nominal);
    let _ = writeln!(md, "\nDisturbed: an unmodelled {} g payload at the tool, {}-bit encoders (velocities by differencing), torque limits ±{} N·m:\n", payload * 1000.0, bits, limit);
    let worst_disturbed = waypoint_table(&mut md, &disturbed);
    let meets = |w: f64| if w <= 0.01 { "meets" } else { "misses" };
    let _ = writeln!(md, "\nLargest error on any axis: {:.3} cm nominal, {:.3} cm disturbed — {} / {} the paper's requirement of ≤ 1 cm on every axis.\n", worst_nominal * 100.0, worst_disturbed * 100.0, meets(worst_nominal), meets(worst_disturbed));
    let paths = [
        ("nominal", tool_path(a, &nominal)),
        ("disturbed", tool_path(a, &disturbed)),
    ];
    files.push((
        "waypoints.svg".into(),
        plots::waypoint_plot(&nominal, &paths)?,
    ));
    let _ = writeln!(md, "![waypoint path](waypoints.svg)\n");
    let runs = [("nominal", &nominal), ("disturbed", &disturbed)];
    files.push((
        "waypoint_errors.svg".into(),
        plots::waypoint_errors(&runs, 0.01)?,
    ));
    let _ = writeln!(md, "![waypoint error per axis, nominal and disturbed, against the 1 cm requirement](waypoint_errors.svg)");
    verdict.insert(
        0,
        (
            "x* = (0, 0, 90°) is an equilibrium with the paper's u* = 0".into(),
            if accel_zero.iter().all(|v| v.abs() < 1e-9) {
                "holds"
            } else {
                "fails"
            },
            format!(
                "q̈(x*, 0) = {} rad/s²; with u* = G(q*) the drift is {:.1e} (section 4)",
                vector(&accel_zero),
                ff.drift
            ),
        ),
    );
    // The errata, decided by the printed equations against the derived ones.
    if let (Some(_), Some(pp)) = (errata, super::printed::Params::of(model)) {
        let run = |name: &str, q: &[f64], qd: &[f64]| -> Vec<f64> {
            a.functions
                .get(name)
                .and_then(|p| {
                    p.run(&Inputs {
                        q,
                        qd,
                        ..Default::default()
                    })
                    .ok()
                })
                .map(|mut o| o.remove(0))
                .unwrap_or_default()
        };
        // Largest |printed − derived| over the states, relative to the largest |derived|.
        type Printed<'p> = &'p dyn Fn(&[f64], &[f64]) -> Vec<f64>;
        let compare = |printed: Printed<'_>, name: &str| -> f64 {
            let (mut diff, mut scale) = (0.0_f64, f64::MIN_POSITIVE);
            for (t, v) in super::printed::states() {
                let d = run(name, &t, &v);
                for (x, y) in printed(&t, &v).iter().zip(&d) {
                    diff = diff.max((x - y).abs());
                    scale = scale.max(y.abs());
                }
            }
            diff / scale
        };
        let m = compare(&|t, _| pp.mass_matrix(t), "mass_matrix");
        let g = compare(&|t, _| pp.gravity(t), "gravity");
        // Per row of C·q̇, relative to the largest entry of the derived vector.
        let c_rows = |corrected: bool| -> [f64; 3] {
            let mut out = [0.0; 3];
            for (row, o) in out.iter_mut().enumerate() {
                let (mut diff, mut scale) = (0.0_f64, f64::MIN_POSITIVE);
                for (t, v) in super::printed::states() {
                    let d = run("coriolis", &t, &v);
                    diff = diff.max((pp.coriolis(&t, &v, corrected)[row] - d[row]).abs());
                    scale = scale.max(d.iter().fold(0.0_f64, |m, x| m.max(x.abs())));
                }
                *o = diff / scale;
            }
            out
        };
        let (printed_c, corrected_c) = (c_rows(false), c_rows(true));
        let l = |corrected: bool| {
            compare(
                &move |t, v| vec![pp.lagrangian(t, v, corrected)],
                "lagrangian",
            )
        };
        let (printed_l, corrected_l) = (l(false), l(true));
        let tol = 1e-12;
        let verdict_of = |x: f64| if x <= tol { "holds" } else { "fails" };
        verdict.push((
            "M(θ) and G(θ) as printed (section 2.5)".into(),
            verdict_of(m.max(g)),
            format!("largest relative difference from the derived ones at 8 seeded states: M {m:.1e}, G {g:.1e}"),
        ));
        verdict.push((
            "C(θ, θ̇)·θ̇ as printed (section 2.5)".into(),
            verdict_of(printed_c.iter().fold(0.0, |a: f64, &b| a.max(b))),
            format!("relative difference from the derived C·q̇ per row: {:.1e}, {:.1e}, {:.1e}; with erratum E4 (sin(2θ2 + θ3) in c11): {:.1e}, {:.1e}, {:.1e} (section 3)", printed_c[0], printed_c[1], printed_c[2], corrected_c[0], corrected_c[1], corrected_c[2]),
        ));
        verdict.push((
            "the Lagrangian of eq. 12 as printed".into(),
            verdict_of(printed_l),
            format!("relative difference from the derived L: {printed_l:.1e}; with errata E1 and E2: {corrected_l:.1e} (section 3)"),
        ));
    }
    let cm = |w: f64| format!("{:.3} cm", w * 100.0);
    verdict.push((
        "every axis within 1 cm at the waypoints (Table 4)".into(),
        if worst_nominal <= 0.01 && worst_disturbed <= 0.01 { "holds" } else { "fails" },
        format!(
            "largest error {} nominal, {} disturbed ({} g payload, {}-bit encoders, ±{} N·m), weights `{}` ({}) (section 8)",
            cm(worst_nominal),
            cm(worst_disturbed),
            payload * 1000.0,
            bits,
            limit,
            ctl.weights[ctl.waypoint_weights].name,
            source_label(&ctl.weights[ctl.waypoint_weights])
        ),
    ));
    if let Some(kp) = &printed {
        let law = Law::from(ctl.form);
        let mut cfg = SimConfig::new(0.0);
        cfg.period = ctl.sample_period;
        let nominal_printed =
            experiments::waypoint_test_with_gain(a, a, kp, law, &cfg, move_time, hold_time);
        let plant = analyze(with_payload(model, payload));
        cfg.encoder_bits = Some(bits);
        cfg.torque_limits = Some(vec![limit; n]);
        let disturbed_printed =
            experiments::waypoint_test_with_gain(a, &plant, kp, law, &cfg, move_time, hold_time);
        let worst =
            |e: &Result<WaypointExperiment, String>| e.as_ref().ok().map(|e| e.worst_error());
        let (wn, wd) = (worst(&nominal_printed), worst(&disturbed_printed));
        let text = |w: Option<f64>| w.map_or_else(|| "none (the run fails)".to_string(), cm);
        let _ = writeln!(md, "\nThe gain printed in the source, applied as given at every waypoint ({}): largest error {} nominal, {} disturbed.\n", law.label(), text(wn), text(wd));
        let (stable, radius) = printed_stable.unwrap_or((false, f64::NAN));
        verdict.push((
            "the printed gain holds the arm and meets 1 cm at the waypoints".into(),
            if stable && radius < 1.0 && wn.is_some_and(|w| w <= 0.01) && wd.is_some_and(|w| w <= 0.01) {
                "holds"
            } else {
                "fails"
            },
            format!(
                "closed loop under {}: {} (continuous), spectral radius {:.4} at T = {} s; waypoint error {} nominal, {} disturbed (sections 5 and 8)",
                law.label(),
                if stable { "stable" } else { "unstable" },
                radius,
                ctl.sample_period,
                text(wn),
                text(wd)
            ),
        ));
    }
    if let Some((path, plan, t, initial)) = &tuned {
        let w = &t.best.weights;
        let diag = |m: &Vec<Vec<f64>>| vector(&(0..m.len()).map(|i| m[i][i]).collect::<Vec<_>>());
        let _ = writeln!(md, "## 9. A weight set tuned to a spec (`armgen tune`)\n");
        let _ = writeln!(md, "The spec `{}` states what the weights are for; `armgen tune` searched diagonal Q and R from Bryson's rule ({} experiment evaluations), judged by the nonlinear step test at the controller's period and the waypoint test in the spec's disturbance scenario. The set `tuned` ({}; armgen's own, not the paper's): Q = diag{}, R = diag{}. It is drawn with the model's sets in the step plots of section 6.\n", path, t.evaluations, if t.best.met() { "every item met" } else { "not every item met" }, diag(&w.q), diag(&w.r));
        let default = &ctl.weights[ctl.default_weights].name;
        let _ = writeln!(
            md,
            "| item | bound | `{default}` | `tuned` |\n|---|---:|---:|---:|"
        );
        for (m0, m1) in initial.measured.iter().zip(&t.best.measured) {
            let mark = |m: &crate::control::tune::Measured| {
                format!(
                    "{} {}",
                    crate::control::tune::value_text(m.value),
                    if m.met() { "✓" } else { "✗" }
                )
            };
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} |",
                m1.item.label,
                m1.item.limit,
                mark(m0),
                mark(m1)
            );
        }
        let rows = crate::control::tune::tradeoff(a, plan, w);
        let _ = writeln!(md, "\nThe trade-off of `tuned` as R is scaled by ρ over a decade each way (the step test at the controller's period):\n\n{}", crate::control::tune::tradeoff_table(&rows));
        files.push((
            "tradeoff_tuned.svg".into(),
            plots::tradeoff_plot(&rows, "tuned")?,
        ));
        let _ = writeln!(md, "![trade-off of the tuned set](tradeoff_tuned.svg)\n");
        verdict.push((
            "Q and R can only be tuned by trial and error".into(),
            if t.best.met() { "fails" } else { "holds" },
            format!("`armgen tune` met {} of {} items of `{}` in {} evaluations, where `{default}` meets {} (section 9)", t.best.measured.iter().filter(|m| m.met()).count(), t.best.measured.len(), path, t.evaluations, initial.measured.iter().filter(|m| m.met()).count()),
        ));
    }
    let section = if tuned.is_some() { 10 } else { 9 };
    match &settings.firmware {
        Ok(text) => {
            let _ = writeln!(
                md,
                "## {section}. Firmware in the loop (`armgen-hil`)\n\n{text}"
            );
        }
        Err(why) => {
            let _ = writeln!(md, "## {section}. Firmware in the loop\n\nNot run: {why}. `armgen-hil` (tools/hil; README, Firmware in the loop) runs the Arduino sketch in simavr against the simulated arm.\n");
        }
    }
    let mut top = String::from("## Verdict\n\nEach line a claim of the source, what decides it (computed for this model by this run), and where the report shows it.\n\n| claim | verdict | deciding numbers |\n|---|---|---|\n");
    for (claim, v, why) in &verdict {
        let _ = writeln!(top, "| {claim} | **{v}** | {why} |");
    }
    if errata.is_some() {
        let _ = writeln!(top, "| eq. 14 writes ∂L/∂θ̇ for ∂L/∂θ (erratum E3) | **fails** | a typesetting error with no number to compute: the derivation above uses ∂L/∂θ (section 3) |");
    }
    top.push('\n');
    let at = md.find("## 1. Model").unwrap_or(md.len());
    md.insert_str(at, &top);
    files.insert(0, ("report.md".into(), md));
    Ok(files)
}
