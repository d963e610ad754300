// A good model (the workspace's pendulum): the module is named after the model, its functions
// compute, and the constants describe the model.
arm_macros::arm_model!("../models/pendulum.ron");

fn main() {
    assert_eq!(pendulum::MODEL, "pendulum");
    assert_eq!(pendulum::DOF, 1);
    let m = pendulum::mass_matrix(&[0.3]);
    assert!((m[0][0] - 0.5 * 0.4 * 0.4).abs() < 1e-15, "M = m l², got {}", m[0][0]);
    let qdd = pendulum::forward_dynamics(&[0.0], &[0.0], &[0.0]).unwrap();
    assert!((qdd[0] + 9.81 / 0.4).abs() < 1e-12, "θ̈ = −g/l at θ = 0, got {}", qdd[0]);
}
