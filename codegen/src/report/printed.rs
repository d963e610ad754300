//! The equations the paper prints for its arm (Sofyan et al. 2025: M, G and C·q̇ of section
//! 2.5, the Lagrangian of eq. 12), evaluated with a model's parameters, so that the report's
//! verdict can decide the errata with numbers: each printed expression against the derived
//! one at seeded states, as printed and with the erratum corrected.
//!
//! They describe a yaw–pitch–pitch arm of three point masses (the column's on the yaw axis, the
//! others along their links), with gravity along −z; [`Params::of`] refuses any other model,
//! so the comparison appears only for models that have the data.

use crate::model::Model;

/// The paper's parameters (Table 1), read off a model.
#[derive(Clone, Copy, Debug)]
pub struct Params {
    m1: f64,
    m2: f64,
    m3: f64,
    /// p·l2: the upper arm's centre of mass along it.
    p: f64,
    /// q·l3: the forearm's.
    q: f64,
    l1: f64,
    l2: f64,
    l3: f64,
    g: f64,
}

/// The parameter groups that the printed M and C·q̇ share: a = l2²(m3 + m2 p²),
/// b = m3 q² l3², e = m3 q l2 l3.
#[derive(Clone, Copy, Debug)]
struct Groups {
    a: f64,
    b: f64,
    e: f64,
}

impl Params {
    /// The parameters, when the model is an arm the printed equations describe.
    pub fn of(model: &Model) -> Option<Params> {
        let geometry = model.yaw_pitch_pitch().ok()?;
        if geometry.yaw_sign != 1.0 || geometry.pitch_sign != 1.0 {
            return None;
        }
        let link = |j: usize| &model.links[model.joints[j].child];
        let point_mass = |j: usize| link(j).inertia.iter().flatten().all(|&v| v == 0.0);
        let on_x = |j: usize| link(j).com[1] == 0.0 && link(j).com[2] == 0.0;
        let (c1, c2, c3) = (link(0), link(1), link(2));
        let gravity = model.gravity;
        if !(0..3).all(point_mass)
            || c1.com[0] != 0.0
            || c1.com[1] != 0.0
            || !on_x(1)
            || !on_x(2)
            || gravity[0] != 0.0
            || gravity[1] != 0.0
            || gravity[2] >= 0.0
        {
            return None;
        }
        let (l2, l3) = (geometry.upper_arm, geometry.forearm);
        Some(Params {
            m1: c1.mass,
            m2: c2.mass,
            m3: c3.mass,
            p: c2.com[0] / l2,
            q: c3.com[0] / l3,
            l1: geometry.shoulder_height,
            l2,
            l3,
            g: -gravity[2],
        })
    }

    /// The groups of parameters that M(θ) and C(θ, θ̇)·θ̇ are written in.
    fn groups(&self) -> Groups {
        Groups {
            a: self.l2 * self.l2 * (self.m3 + self.m2 * self.p * self.p),
            b: self.m3 * self.q * self.q * self.l3 * self.l3,
            e: self.m3 * self.q * self.l2 * self.l3,
        }
    }

    /// Section 2.5, M(θ) as printed (row-major).
    pub fn mass_matrix(&self, t: &[f64]) -> Vec<f64> {
        let (c2, c3, c23) = (t[1].cos(), t[2].cos(), (t[1] + t[2]).cos());
        let Groups { a, b, e } = self.groups();
        let m11 = b * c23 * c23 + 2.0 * e * c23 * c2 + a * c2 * c2;
        let m22 = b + 2.0 * e * c3 + a;
        let m23 = b + e * c3;
        let m33 = b;
        vec![m11, 0.0, 0.0, 0.0, m22, m23, 0.0, m23, m33]
    }

    /// Section 2.5, G(θ) as printed.
    pub fn gravity(&self, t: &[f64]) -> Vec<f64> {
        let (c2, c23) = (t[1].cos(), (t[1] + t[2]).cos());
        let Params {
            m2,
            m3,
            p,
            q,
            l2,
            l3,
            g,
            ..
        } = *self;
        vec![
            0.0,
            (m3 + m2 * p) * g * l2 * c2 + m3 * q * g * l3 * c23,
            m3 * q * g * l3 * c23,
        ]
    }

    /// Section 2.5, C(θ, θ̇)·θ̇ as printed (the paper's C is this vector); `corrected` applies
    /// erratum E4 (sin(2θ2 + θ3) for the printed sin(θ2 + θ3) in the θ̇1θ̇2 factor of c11).
    pub fn coriolis(&self, t: &[f64], v: &[f64], corrected: bool) -> Vec<f64> {
        let (s2, c2, s3) = (t[1].sin(), t[1].cos(), t[2].sin());
        let (s23, c23) = ((t[1] + t[2]).sin(), (t[1] + t[2]).cos());
        let Groups { a, b, e } = self.groups();
        let term = if corrected {
            (2.0 * t[1] + t[2]).sin()
        } else {
            s23
        };
        let c11 = (-2.0 * b * c23 * s23 - 2.0 * e * term - 2.0 * a * c2 * s2) * v[0] * v[1]
            + (-2.0 * b * c23 * s23 - 2.0 * e * s23 * c2) * v[0] * v[2];
        let c21 = -e * s3 * v[2] * v[2] - 2.0 * e * s3 * v[1] * v[2]
            + (b * c23 * s23 + e * (2.0 * t[1] + t[2]).sin() + a * c2 * s2) * v[0] * v[0];
        let c31 = (b * c23 * s23 + e * s23 * c2) * v[0] * v[0] + e * s3 * v[1] * v[1];
        vec![c11, c21, c31]
    }

    /// Eq. 12, the Lagrangian as printed; `corrected` applies errata E1 (θ̇3² for the printed
    /// second θ̇2²) and E2 (the sign of the (m2 p + m3) g l2 sin θ2 term).
    pub fn lagrangian(&self, t: &[f64], v: &[f64], corrected: bool) -> f64 {
        let (c2, s2, c3) = (t[1].cos(), t[1].sin(), t[2].cos());
        let (c23, s23) = ((t[1] + t[2]).cos(), (t[1] + t[2]).sin());
        let Params {
            m1,
            m2,
            m3,
            p,
            q,
            l1,
            l2,
            l3,
            g,
        } = *self;
        let half_a = l2 * l2 / 2.0 * (m3 + m2 * p * p);
        let last_rate = if corrected { v[2] } else { v[1] };
        let sign = if corrected { -1.0 } else { 1.0 };
        (0.5 * m3 * q * q * l3 * l3 * c23 * c23 + m3 * q * l2 * l3 * c23 * c2 + half_a * c2 * c2)
            * v[0]
            * v[0]
            + (0.5 * m3 * q * q * l3 * l3 + m3 * q * l2 * l3 * c3 + half_a) * v[1] * v[1]
            + 0.5 * m3 * q * q * l3 * l3 * last_rate * last_rate
            + (m3 * q * q * l3 * l3 + m3 * q * l2 * l3 * c3) * v[1] * v[2]
            - (m1 / 2.0 + m2 + m3) * g * l1
            + sign * (m2 * p + m3) * g * l2 * s2
            - m3 * q * g * l3 * s23
    }
}

/// Seeded states (θ, θ̇) for the comparison: fixed, generic values (no multiple of π/4).
pub fn states() -> Vec<([f64; 3], [f64; 3])> {
    (0..8)
        .map(|k| {
            let x = k as f64;
            (
                [0.3 + 0.71 * x, -0.4 + 0.37 * x, 0.9 - 0.53 * x],
                [0.8 - 0.31 * x, -0.6 + 0.27 * x, 0.5 + 0.19 * x],
            )
        })
        .collect()
}
