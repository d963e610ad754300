//! Numeric rotations of the model files: roll-pitch-yaw matrices, snapping, and reading
//! roll-pitch-yaw back from a matrix (for URDF joints re-expressed through fixed joints).
//! Matrices are `[row][column]` and map child coordinates to parent coordinates.

use super::ROTATION_SNAP;

/// A 3×3 matrix, `[row][column]`.
pub(crate) type Matrix = [[f64; 3]; 3];

/// The identity.
pub(crate) const IDENTITY: Matrix = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// `R = Rz(yaw) · Ry(pitch) · Rx(roll)` as computed, without snapping.
pub(crate) fn rpy_matrix_unsnapped(rpy: [f64; 3]) -> Matrix {
    let (sr, cr) = rpy[0].sin_cos();
    let (sp, cp) = rpy[1].sin_cos();
    let (sy, cy) = rpy[2].sin_cos();
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

/// `R = Rz(yaw) · Ry(pitch) · Rx(roll)` with every entry snapped (see [`snap`]): the matrix
/// mechanics builds the kinematics from.
pub(crate) fn rpy_matrix(rpy: [f64; 3]) -> Matrix {
    snapped(rpy_matrix_unsnapped(rpy))
}

/// `v` replaced by 0, 1 or −1 when it lies strictly within [`ROTATION_SNAP`] of it.
pub(crate) fn snap(v: f64) -> f64 {
    for target in [0.0, 1.0, -1.0] {
        if (v - target).abs() < ROTATION_SNAP {
            return target;
        }
    }
    v
}

/// Every entry snapped.
pub(crate) fn snapped(m: Matrix) -> Matrix {
    m.map(|row| row.map(snap))
}

/// `a · b`.
pub(crate) fn mul(a: &Matrix, b: &Matrix) -> Matrix {
    let mut out = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            out[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    out
}

/// `a · v`.
pub(crate) fn mul_vec(a: &Matrix, v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| (0..3).map(|k| a[i][k] * v[k]).sum())
}

/// `aᵀ`.
pub(crate) fn transpose(a: &Matrix) -> Matrix {
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| a[j][i]))
}

/// `R · I · Rᵀ`: a tensor given in rotated axes, expressed in the axes `R` maps to.
pub(crate) fn rotate_tensor(r: &Matrix, tensor: &Matrix) -> Matrix {
    mul(&mul(r, tensor), &transpose(r))
}

/// Roll, pitch, yaw with `rpy_matrix(rpy_of(r)) = r` for a rotation matrix `r`; pitch in
/// [−π/2, π/2], roll and yaw in (−π, π].
///
/// At pitch = ±π/2 (gimbal lock: `r[2][0] = ∓1`) only roll ∓ yaw is determined; roll is set
/// to 0 and the whole turn goes into yaw. There `r = [[0, ±sin(r∓y)…]]` reduces with roll = 0 to
/// `r[0][1] = −sin yaw`, `r[1][1] = cos yaw` for both signs of the pitch.
pub(crate) fn rpy_of(r: &Matrix) -> [f64; 3] {
    let cos_pitch = r[0][0].hypot(r[1][0]);
    if cos_pitch < ROTATION_SNAP {
        let pitch = if r[2][0] < 0.0 {
            std::f64::consts::FRAC_PI_2
        } else {
            -std::f64::consts::FRAC_PI_2
        };
        let yaw = (-r[0][1]).atan2(r[1][1]);
        return [0.0, pitch, yaw].map(clean_zero);
    }
    let pitch = (-r[2][0]).atan2(cos_pitch);
    let roll = r[2][1].atan2(r[2][2]);
    let yaw = r[1][0].atan2(r[0][0]);
    [roll, pitch, yaw].map(clean_zero)
}

/// −0 as 0, so that written files do not show `-0.0` for an angle that is simply zero.
fn clean_zero(v: f64) -> f64 {
    if v == 0.0 {
        0.0
    } else {
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

    /// π/2 as the UR5's URDF writes it, 4.9e-12 short: what snapping is for.
    #[allow(clippy::approx_constant)]
    const FEW_DIGITS_QUARTER: f64 = 1.57079632679;

    fn close(a: &Matrix, b: &Matrix, tol: f64) -> bool {
        (0..3).all(|i| (0..3).all(|j| (a[i][j] - b[i][j]).abs() <= tol))
    }

    /// The rotation mechanics gives the child of a joint at q = 0 (axis z, so the joint's own
    /// turn is the identity).
    fn mechanics_rotation(rpy: [f64; 3]) -> Matrix {
        let text = format!(
            r#"(name: "m", gravity: (0.0, 0.0, -9.81), links: [(name: "a"), (name: "b", mass: 1.0, com: (0.1, 0.2, 0.3))],
               joints: [(name: "j", parent: "a", child: "b", origin: (rpy: ({:?}, {:?}, {:?})), axis: (0.0, 0.0, 1.0))],
               end_effector: (link: "b"))"#,
            rpy[0], rpy[1], rpy[2]
        );
        let model = crate::model::Model::parse(&text, "m.ron").expect("a valid model");
        let mut pool = crate::expr::ExprPool::new();
        let kinematics = crate::mechanics::Kinematics::build(&mut pool, &model);
        kinematics.link_frames[1]
            .rotation
            .map(|row| row.map(|e| pool.eval(e, &|_| 0.0)))
    }

    #[test]
    fn the_snapped_matrix_is_the_one_mechanics_builds() {
        for rpy in [
            [0.0, 0.0, 0.0],
            [0.3, -1.2, 2.5],
            [0.0, FEW_DIGITS_QUARTER, 0.0],
            [-FRAC_PI_2, 0.0, FRAC_PI_4],
            [PI, FRAC_PI_2, -PI],
        ] {
            assert!(
                close(&rpy_matrix(rpy), &mechanics_rotation(rpy), 1e-15),
                "{rpy:?}: {:?} vs {:?}",
                rpy_matrix(rpy),
                mechanics_rotation(rpy)
            );
        }
        // Snapped entries are exact in both.
        assert_eq!(
            mechanics_rotation([0.0, FEW_DIGITS_QUARTER, 0.0]),
            rpy_matrix([0.0, FEW_DIGITS_QUARTER, 0.0])
        );
    }

    #[test]
    fn rpy_round_trips_through_the_matrix_including_gimbal_lock() {
        let angles = [
            -PI + 0.1,
            -2.0,
            -FRAC_PI_2,
            -0.7,
            0.0,
            0.4,
            FRAC_PI_2,
            2.9,
            PI,
        ];
        for &roll in &angles {
            for &pitch in &[-FRAC_PI_2, -1.0, -0.2, 0.0, 0.5, 1.3, FRAC_PI_2] {
                for &yaw in &angles {
                    let r = rpy_matrix([roll, pitch, yaw]);
                    let back = rpy_of(&r);
                    assert!(
                        close(&rpy_matrix(back), &r, 1e-14),
                        "rpy ({roll}, {pitch}, {yaw}) -> {back:?}"
                    );
                    assert!((-FRAC_PI_2..=FRAC_PI_2).contains(&back[1]), "{back:?}");
                    if pitch.abs() != FRAC_PI_2 {
                        assert!((back[1] - pitch).abs() < 1e-12, "{back:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn quarter_turns_come_back_exact() {
        // Ry(π/2): x → −z. The snapped matrix has exact zeros and ones, and so has the angle.
        let r = rpy_matrix([0.0, FEW_DIGITS_QUARTER, 0.0]);
        assert_eq!(r, [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]);
        assert_eq!(rpy_of(&r), [0.0, FRAC_PI_2, 0.0]);
        // Gimbal lock with a yaw: Rz(π/2)·Ry(−π/2).
        let r = rpy_matrix([0.0, -FRAC_PI_2, FRAC_PI_2]);
        assert_eq!(rpy_of(&r), [0.0, -FRAC_PI_2, FRAC_PI_2]);
        assert_eq!(rpy_of(&IDENTITY), [0.0, 0.0, 0.0]);
    }

    #[test]
    fn a_rod_along_x_turned_a_quarter_about_y_lies_along_z() {
        // A thin rod along x: small I_xx, equal I_yy = I_zz. Turned by Ry(π/2), x → −z.
        let rod = [[0.001, 0.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.0, 0.5]];
        let turned = rotate_tensor(&rpy_matrix([0.0, FRAC_PI_2, 0.0]), &rod);
        assert_eq!(
            turned,
            [[0.5, 0.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.0, 0.001]]
        );
    }
}
