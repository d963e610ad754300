//! Numeric rotations of the model files: roll-pitch-yaw matrices, snapping, and reading
//! roll-pitch-yaw back from a matrix (for URDF joints re-expressed through fixed joints).
//! Matrices are `[row][column]` and map child coordinates to parent coordinates.
//!
//! The products are nalgebra's ([`Rotation3::from_euler_angles`] builds the roll-pitch-yaw
//! matrix from the same formula, and its fixed-size products add the terms in index order), so
//! every entry is bit for bit what a hand-written `Σₖ aᵢₖ·bₖⱼ` gives; the plain arrays stay
//! the interface because mechanics reads entries as `m[i][j]`. Only [`rpy_of`] is our own:
//! nalgebra's `euler_angles` divides by cos(pitch) and puts gimbal lock into roll, not yaw.

use nalgebra::{Matrix3, Rotation3, Vector3};

use super::ROTATION_SNAP;

/// A 3×3 matrix, `[row][column]`.
pub(crate) type Matrix = [[f64; 3]; 3];

/// The identity.
pub(crate) const IDENTITY: Matrix = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

fn to_nalgebra(m: &Matrix) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| m[i][j])
}

fn from_nalgebra(m: &Matrix3<f64>) -> Matrix {
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| m[(i, j)]))
}

/// `R = Rz(yaw) · Ry(pitch) · Rx(roll)` as computed, without snapping.
pub(crate) fn rpy_matrix_unsnapped(rpy: [f64; 3]) -> Matrix {
    from_nalgebra(Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]).matrix())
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
    from_nalgebra(&(to_nalgebra(a) * to_nalgebra(b)))
}

/// `a · v`.
pub(crate) fn mul_vec(a: &Matrix, v: [f64; 3]) -> [f64; 3] {
    (to_nalgebra(a) * Vector3::from(v)).into()
}

/// `aᵀ`.
pub(crate) fn transpose(a: &Matrix) -> Matrix {
    from_nalgebra(&to_nalgebra(a).transpose())
}

/// `R · I · Rᵀ`: a tensor given in rotated axes, expressed in the axes `R` maps to.
pub(crate) fn rotate_tensor(r: &Matrix, tensor: &Matrix) -> Matrix {
    let r = to_nalgebra(r);
    from_nalgebra(&(r * to_nalgebra(tensor) * r.transpose()))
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

/// The rotation by `angle` (rad) about the unit vector `axis`, by Rodrigues' formula
/// `R = cos θ·E + sin θ·[k]× + (1 − cos θ)·k kᵀ`, unsnapped.
pub(crate) fn about_axis(axis: [f64; 3], angle: f64) -> Matrix {
    let (s, c) = angle.sin_cos();
    let k = axis;
    let cross = [[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]];
    [0, 1, 2].map(|i| {
        [0, 1, 2].map(|j| {
            let e = if i == j { 1.0 } else { 0.0 };
            c * e + s * cross[i][j] + (1.0 - c) * k[i] * k[j]
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    /// π/2 as the UR5's URDF writes it, 4.9e-12 short: what snapping is for.
    #[allow(clippy::approx_constant)]
    const FEW_DIGITS_QUARTER: f64 = 1.57079632679;

    fn close(a: &Matrix, b: &Matrix, tol: f64) -> bool {
        (0..3).all(|i| (0..3).all(|j| (a[i][j] - b[i][j]).abs() <= tol))
    }

    /// The index-order sums the products must equal bit for bit (emitted constants depend
    /// on it): `Σₖ aᵢₖ·bₖⱼ` added from k = 0.
    fn by_hand(a: &Matrix, b: &Matrix) -> Matrix {
        [0, 1, 2]
            .map(|i| [0, 1, 2].map(|j| (a[i][0] * b[0][j] + a[i][1] * b[1][j]) + a[i][2] * b[2][j]))
    }

    #[test]
    fn products_add_their_terms_in_index_order() {
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..200 {
            let a: Matrix = [0, 1, 2].map(|_| [0, 1, 2].map(|_| next()));
            let b: Matrix = [0, 1, 2].map(|_| [0, 1, 2].map(|_| next()));
            let v = [next(), next(), next()];
            assert_eq!(bits_of(&mul(&a, &b)), bits_of(&by_hand(&a, &b)));
            assert_eq!(
                mul_vec(&a, v).map(f64::to_bits),
                [0, 1, 2].map(|i| ((a[i][0] * v[0] + a[i][1] * v[1]) + a[i][2] * v[2]).to_bits())
            );
            assert_eq!(
                bits_of(&rotate_tensor(&a, &b)),
                bits_of(&by_hand(&by_hand(&a, &b), &transpose(&a)))
            );
            let rpy = [next() * 4.0, next() * 2.0, next() * 4.0];
            let (sr, cr) = rpy[0].sin_cos();
            let (sp, cp) = rpy[1].sin_cos();
            let (sy, cy) = rpy[2].sin_cos();
            let formula = [
                [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                [-sp, cp * sr, cp * cr],
            ];
            assert_eq!(bits_of(&rpy_matrix_unsnapped(rpy)), bits_of(&formula));
        }
        // A negative zero survives a product as it does in the sum.
        let z = [[-0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        assert_eq!(
            bits_of(&mul(&z, &IDENTITY)),
            bits_of(&by_hand(&z, &IDENTITY))
        );
    }

    fn bits_of(m: &Matrix) -> [[u64; 3]; 3] {
        m.map(|row| row.map(f64::to_bits))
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
