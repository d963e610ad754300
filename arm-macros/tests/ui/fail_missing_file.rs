// A file that does not exist: the error names the path as written and the path tried.
arm_macros::arm_model!("tests/ui/models/no_such_model.ron");

fn main() {
    let q = [0.0; no_such_model::DOF];
    let m = no_such_model::mass_matrix(&q);
    let e: f64 = no_such_model::kinetic_energy(&q, &q) + m[0][1] * 2.0;
    let qdd = no_such_model::forward_dynamics(&q, &q, &q).unwrap();
    let (a, b) = no_such_model::linearize(&q, &q, &q).unwrap();
    for row in &m {
        println!("{row:?} {} {:?} {:?}", qdd[0], a[0], b.len());
    }
    let joints = no_such_model::inverse_kinematics(&[0.1, 0.0, 0.2]).map_err(|e| e.code());
    let reference = no_such_model::set_reference(&[0.0; 6]);
    let u = reference.control(&[0.0; 6]);
    println!("{e} {joints:?} {} {} {}", u[0], no_such_model::K[0][1], no_such_model::JOINT_NAMES[0]);
}

#[allow(dead_code)]
fn step(q: &[f64; 2]) -> Result<f64, no_such_model::SingularMassMatrix> {
    let qdd = no_such_model::forward_dynamics(q, q, q)?;
    Ok(qdd.iter().sum())
}
