//! Hand-derivable cases: the derived dynamics equal the textbook closed forms.

use arm_tests::{random_vec, rng, Arm};

fn assert_close(what: &str, got: f64, want: f64) {
    assert!(
        (got - want).abs() <= 1e-13 * want.abs().max(1e-3),
        "{what}: derived {got}, textbook {want}"
    );
}

#[test]
fn pendulum_matches_closed_form() {
    let arm = Arm::new("pendulum");
    let model = &arm.analysis.model;
    let m = model.links[1].mass;
    let l = model.links[1].com[0];
    let b = model.joints[0].friction;
    let g = -model.gravity[1];
    let mut r = rng(20);
    for _ in 0..50 {
        let v = random_vec(&mut r, 3, 3.0);
        let (th, thd, thdd) = (v[0], v[1], v[2]);
        assert_close("M", arm.mass_matrix(&[th])[(0, 0)], m * l * l);
        assert_close("G", arm.gravity(&[th])[0], m * g * l * th.cos());
        assert_close("V", arm.potential_energy(&[th]), m * g * l * th.sin());
        assert_close(
            "T",
            arm.kinetic_energy(&[th], &[thd]),
            0.5 * m * l * l * thd * thd,
        );
        assert_close("C qd", arm.coriolis(&[th], &[thd])[0], 0.0);
        let tau = m * l * l * thdd + m * g * l * th.cos() + b * thd;
        assert_close("ID", arm.inverse_dynamics(&[th], &[thd], &[thdd])[0], tau);
        let fd = arm.forward_dynamics(&[th], &[thd], &[0.7]).unwrap()[0];
        assert_close(
            "FD",
            fd,
            (0.7 - m * g * l * th.cos() - b * thd) / (m * l * l),
        );
        let p = arm.forward_kinematics(&[th]);
        assert_close("x", p[0], l * th.cos());
        assert_close("y", p[1], l * th.sin());
    }
}

/// Spong, Hutchinson & Vidyasagar, Robot Modeling and Control, §7.4.2 (two-link planar arm).
#[test]
fn planar_two_link_matches_closed_form() {
    let arm = Arm::new("planar2");
    let model = &arm.analysis.model;
    let (m1, lc1, i1) = (
        model.links[1].mass,
        model.links[1].com[0],
        model.links[1].inertia[2][2],
    );
    let (m2, lc2, i2) = (
        model.links[2].mass,
        model.links[2].com[0],
        model.links[2].inertia[2][2],
    );
    let l1 = model.joints[1].xyz[0];
    let l2 = model.end_effector.1[0];
    let g = -model.gravity[1];
    // The tensors have off-diagonal entries; planar motion about z must only see I_zz.
    assert!(model.links[1].inertia[0][1] != 0.0 && model.links[2].inertia[0][2] != 0.0);
    let mut r = rng(21);
    for _ in 0..50 {
        let q = random_vec(&mut r, 2, 3.1);
        let qd = random_vec(&mut r, 2, 2.0);
        let (c1, c2, s2, c12) = (q[0].cos(), q[1].cos(), q[1].sin(), (q[0] + q[1]).cos());
        let d11 = m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2) + i1 + i2;
        let d12 = m2 * (lc2 * lc2 + l1 * lc2 * c2) + i2;
        let d22 = m2 * lc2 * lc2 + i2;
        let m = arm.mass_matrix(&q);
        assert_close("M11", m[(0, 0)], d11);
        assert_close("M12", m[(0, 1)], d12);
        assert_close("M21", m[(1, 0)], d12);
        assert_close("M22", m[(1, 1)], d22);
        let h = -m2 * l1 * lc2 * s2;
        let c = arm.coriolis(&q, &qd);
        assert_close("c1", c[0], h * qd[1] * qd[1] + 2.0 * h * qd[0] * qd[1]);
        assert_close("c2", c[1], -h * qd[0] * qd[0]);
        let cm = arm.coriolis_matrix(&q, &qd);
        assert_close("C11", cm[(0, 0)], h * qd[1]);
        assert_close("C12", cm[(0, 1)], h * qd[1] + h * qd[0]);
        assert_close("C21", cm[(1, 0)], -h * qd[0]);
        assert_close("C22", cm[(1, 1)], 0.0);
        let gv = arm.gravity(&q);
        assert_close(
            "G1",
            gv[0],
            (m1 * lc1 + m2 * l1) * g * c1 + m2 * lc2 * g * c12,
        );
        assert_close("G2", gv[1], m2 * lc2 * g * c12);
        let p = arm.forward_kinematics(&q);
        assert_close("x", p[0], l1 * c1 + l2 * c12);
        assert_close("y", p[1], l1 * q[0].sin() + l2 * (q[0] + q[1]).sin());
        assert_close("z", p[2], 0.0);
    }
}
