//! The stub module `arm_model!` emits beside the errors of a model that does not load: code
//! written against the model's module type-checks against it, so a broken model shows its
//! own errors and none in the code that uses it. This file compiling is the test; it is the
//! code a user of `models/x.ron` would write (indexing M, `?` on forward dynamics, the
//! linearisation's tuple, IK's error code, the controller and the constants).

arm_macros::__stub_module!("models/missing_comma.ron");

#[allow(dead_code, unreachable_code, unused_variables)]
fn uses_every_kind_of_item() {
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
    println!(
        "{e} {joints:?} {} {} {}",
        u[0],
        missing_comma::K[0][1],
        missing_comma::JOINT_NAMES[0]
    );
}

#[allow(dead_code)]
fn step(q: &[f64; 2]) -> Result<f64, missing_comma::SingularMassMatrix> {
    let qdd = missing_comma::forward_dynamics(q, q, q)?;
    Ok(qdd.iter().sum())
}

#[test]
fn code_using_a_broken_model_s_module_compiles_against_the_stub() {
    // The stub has no joints and its functions never run (the real build stops at the
    // errors); what is tested is that the code above compiled.
    assert_eq!(missing_comma::DOF, 0);
    assert_eq!(missing_comma::MODEL, "missing_comma");
}
