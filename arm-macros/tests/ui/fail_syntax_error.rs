// A RON syntax error: the error shows models/x.ron:line:column, the line and a caret.
arm_macros::arm_model!("tests/ui/models/missing_comma.ron");

fn main() {
    let q = [0.0; missing_comma::DOF];
    let m = missing_comma::mass_matrix(&q);
    let e: f64 = missing_comma::kinetic_energy(&q, &q) + m[0][1] * 2.0;
    let qdd = missing_comma::forward_dynamics(&q, &q, &q).unwrap();
    let (a, b) = missing_comma::linearize(&q, &q, &q).unwrap();
    for row in &m {
        println!("{row:?} {} {:?} {:?}", qdd[0], a[0], b.len());
    }
    let joints = missing_comma::inverse_kinematics(&[0.1, 0.0, 0.2]).map_err(|e| e.code());
    let reference = missing_comma::set_reference(&[0.0; 6]);
    let u = reference.control(&[0.0; 6]);
    println!("{e} {joints:?} {} {} {}", u[0], missing_comma::K[0][1], missing_comma::JOINT_NAMES[0]);
}

#[allow(dead_code)]
fn step(q: &[f64; 2]) -> Result<f64, missing_comma::SingularMassMatrix> {
    let qdd = missing_comma::forward_dynamics(q, q, q)?;
    Ok(qdd.iter().sum())
}
