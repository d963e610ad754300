// A model that parses but breaks two rules: one error per problem, with its field path.
arm_macros::arm_model!("tests/ui/models/two_problems.ron");

fn main() {
    let q = [0.0; two_problems::DOF];
    let m = two_problems::mass_matrix(&q);
    let e: f64 = two_problems::kinetic_energy(&q, &q) + m[0][1] * 2.0;
    let qdd = two_problems::forward_dynamics(&q, &q, &q).unwrap();
    let (a, b) = two_problems::linearize(&q, &q, &q).unwrap();
    for row in &m {
        println!("{row:?} {} {:?} {:?}", qdd[0], a[0], b.len());
    }
    let joints = two_problems::inverse_kinematics(&[0.1, 0.0, 0.2]).map_err(|e| e.code());
    let reference = two_problems::set_reference(&[0.0; 6]);
    let u = reference.control(&[0.0; 6]);
    println!("{e} {joints:?} {} {} {}", u[0], two_problems::K[0][1], two_problems::JOINT_NAMES[0]);
}

#[allow(dead_code)]
fn step(q: &[f64; 2]) -> Result<f64, two_problems::SingularMassMatrix> {
    let qdd = two_problems::forward_dynamics(q, q, q)?;
    Ok(qdd.iter().sum())
}
