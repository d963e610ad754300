//! The report's step and waypoint runs with the settings it states: every weight set's step
//! test, the comparison of the laws, and the waypoint test nominal and disturbed. The CLI's
//! `simulate` and the tests call these too, so they see the runs the report shows.

use super::ReportSettings;
use crate::control::design::Law;
use crate::control::experiments::{self, StepExperiment, WaypointExperiment};
use crate::control::simulate::{with_payload, SimConfig};
use crate::model::ControllerSpec;
use crate::{analyze, Analysis};

/// The step experiments of every weight set but the waypoint set (model's law) and the comparison laws for
/// the default weights.
pub struct StepResults {
    /// One per weight set, in model order (the model's controller form).
    pub by_weights: Vec<StepExperiment>,
    /// The default weights with every law whose run succeeded.
    pub by_law: Vec<StepExperiment>,
    /// The laws compared whose design or run failed, and why.
    pub law_failures: Vec<(Law, String)>,
}

/// The model's controller section, or the error every run gives without one.
pub(super) fn controller(a: &Analysis) -> Result<&ControllerSpec, String> {
    a.model
        .controller
        .as_ref()
        .ok_or_else(|| "the model has no controller section".to_string())
}

/// Runs the report's experiments.
pub fn run_steps(
    a: &Analysis,
    settings: &ReportSettings,
    progress: &mut dyn FnMut(&str),
) -> Result<StepResults, String> {
    let ctl = controller(a)?;
    let law = Law::from(ctl.form);
    let config = SimConfig::step_test(settings.step);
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
    // The model's law with the default weights is a run made above (unless the default set
    // is the waypoint set): the same simulation, so it is reused.
    let default = &ctl.weights[ctl.default_weights];
    let (mut by_law, mut law_failures) = (Vec::new(), Vec::new());
    for l in [
        Law::Feedforward,
        Law::GravityCompensation,
        Law::PaperZeroInput,
    ] {
        let made = by_weights
            .iter()
            .find(|e| l == law && e.weights == default.name && e.law == l);
        match made {
            Some(e) => by_law.push(e.clone()),
            None => {
                progress(&format!("step test, {}", l.label()));
                // A comparison law that fails does not take the model's runs with it.
                match experiments::step_test(a, default, l, &config) {
                    Ok(e) => by_law.push(e),
                    Err(e) if l != law => law_failures.push((l, e)),
                    Err(e) => return Err(e),
                }
            }
        }
    }
    Ok(StepResults {
        by_weights,
        by_law,
        law_failures,
    })
}

/// The waypoint test's settings: nominal (the controller's period, exact sensors) and
/// disturbed (also quantised encoders and torque limits: each joint's effort limit, or the
/// setting's limit for a joint without one), and the disturbed plant (the
/// model with the payload).
pub(super) fn waypoint_configs(
    a: &Analysis,
    ctl: &ControllerSpec,
    settings: &ReportSettings,
) -> (SimConfig, SimConfig, Analysis) {
    let mut nominal = SimConfig::new(0.0);
    nominal.period = ctl.sample_period;
    let (payload, bits, limit) = settings.disturbance;
    let mut disturbed = nominal.clone();
    disturbed.encoder_bits = Some(bits);
    // A joint's own effort limit where the model states one, the setting's otherwise.
    let limits = a.model.effort_limits_or(limit);
    disturbed.torque_limits = Some(limits);
    (nominal, disturbed, analyze(with_payload(&a.model, payload)))
}

/// The nominal and disturbed waypoint runs.
pub fn run_waypoints(
    a: &Analysis,
    settings: &ReportSettings,
    progress: &mut dyn FnMut(&str),
) -> Result<(WaypointExperiment, WaypointExperiment), String> {
    let ctl = controller(a)?;
    let law = Law::from(ctl.form);
    let w = &ctl.weights[ctl.waypoint_weights];
    let (move_time, hold_time) = settings.waypoint_timing;
    let (nominal_cfg, cfg, plant) = waypoint_configs(a, ctl, settings);
    progress("waypoint test, nominal");
    let nominal = experiments::waypoint_test(a, a, w, law, &nominal_cfg, move_time, hold_time)?;
    progress("waypoint test, disturbed");
    let disturbed = experiments::waypoint_test(a, &plant, w, law, &cfg, move_time, hold_time)?;
    Ok((nominal, disturbed))
}
