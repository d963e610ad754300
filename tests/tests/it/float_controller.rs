//! The emitted float controller closes the loop: the paper's waypoint test rerun with the
//! float C header's `control_step` (u = G(q_ref) − K(x − x_ref) in single precision, the gain
//! baked into the header) driving the f64 nonlinear model meets the same ≤ 1 cm requirement,
//! and stays close to the same controller in f64.

// FFI into the compiled headers (see tests/build.rs); this test uses only part of the table.
#[allow(unsafe_code, dead_code)]
mod ffi {
    include!(concat!(env!("OUT_DIR"), "/ffi.rs"));
}

use arm_codegen::control::experiments::{
    run_waypoints_with, waypoint_joints, waypoint_reference, ReferenceFn,
};
use arm_codegen::control::simulate::{Control, Measurement, SimConfig};
use arm_codegen::emit::Precision;
use arm_tests::Arm;

/// The header's `control_step`, in float or double, tracking the waypoint reference.
struct Emitted {
    precision: Precision,
    reference: ReferenceFn<'static>,
}

impl Control for Emitted {
    fn control(&mut self, m: &Measurement<'_>) -> (Vec<f64>, Vec<f64>) {
        let (qr, qdr) = (self.reference)(m.t);
        let x: Vec<f64> = m.q.iter().chain(m.qd).copied().collect();
        let x_ref: Vec<f64> = qr.iter().chain(&qdr).copied().collect();
        let (status, out) = ffi::call(
            "sofyan3dof",
            self.precision,
            ffi::Lang::C,
            "control_step",
            &[&x, &x_ref],
        );
        assert_eq!(status, 0);
        (out[0].clone(), qr)
    }
}

#[test]
fn float_controller_meets_one_centimetre_on_the_waypoints() {
    let arm = Arm::new("sofyan3dof");
    let a = &arm.analysis;
    let ctl = a.model.controller.clone().unwrap();
    let targets = waypoint_joints(a).unwrap();
    let (move_time, hold_time) = (1.5, 2.5);
    let mut cfg = SimConfig::new(0.0);
    cfg.period = ctl.sample_period;
    let run = |precision| {
        let mut control = Emitted {
            precision,
            reference: waypoint_reference(&targets, move_time, hold_time),
        };
        run_waypoints_with(a, a, &mut control, &cfg, move_time, hold_time).unwrap()
    };
    let float = run(Precision::F32);
    let double = run(Precision::F64);
    for (f, d) in float.rows.iter().zip(&double.rows) {
        assert!(
            f.error().iter().all(|&e| e <= 0.01),
            "float controller, waypoint {}: error {:?} m",
            f.name,
            f.error()
        );
        // Rounding to float moves the tool by far less than the requirement.
        let gap = (0..3)
            .map(|i| (f.reached[i] - d.reached[i]).abs())
            .fold(0.0, f64::max);
        assert!(
            gap < 1e-3,
            "waypoint {}: float and double controllers differ by {gap} m",
            f.name
        );
    }
    let worst = float
        .rows
        .iter()
        .flat_map(|r| r.error())
        .fold(0.0, f64::max);
    eprintln!(
        "float controller: largest waypoint error {:.4} cm",
        worst * 100.0
    );
}
