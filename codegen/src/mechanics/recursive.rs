//! The recursive form of the equations of motion: recursive Newton–Euler (RNEA) for the
//! inverse dynamics, C(q, q̇)q̇, G(q) and the nonlinear effects, and the composite-rigid-body
//! algorithm (CRBA) for M(q), built in the expression pool without ever expanding.
//!
//! The expressions are DAGs whose size grows linearly with the joint count (M quadratically),
//! where the expanded Lagrangian form grows about threefold per joint with general axes. The
//! structure is exploited the way customised Newton–Euler generators do it:
//!
//! - **Joint frames with the axis on z.** Every link is described in a *working frame*, its
//!   URDF frame turned by a constant rotation W so that its joint axis is +z. The transform
//!   from parent to child is then `E · Rz(q)` with E constant (for the usual ±x/±y/±z axes and
//!   quarter-turn origins, E is a signed permutation and costs nothing), and rotating a vector
//!   by Rz(q) costs 4 multiplications and 2 additions.
//! - **Constants folded**: E, the joint offsets, first moments m·c and inertias about the
//!   link origin are numbers computed once; the pool folds exact zeros and ones, so a
//!   zero offset or a diagonal inertia drops its terms.
//! - **Symmetric inertia**: composite inertias are stored as their six distinct entries and
//!   rotated about z with the closed form in sin², sin·cos (20 operations, not 54).
//!
//! Everything returned is an ordinary expression, so it goes through the same
//! differentiation, lowering, CSE, interpreter and emitters as the Lagrangian form.

use super::kinematics::{self, Kinematics};
use super::tail::{self, Derivatives, Equations};
use super::Dynamics;
use crate::expr::{ExprId, ExprPool, Symbol};
use crate::model::rotation::{mul as mat_mul, mul_vec as mat_vec, rpy_matrix, snap, transpose};
use crate::model::{JointKind, Model};

type V3 = [ExprId; 3];
type M3 = [[f64; 3]; 3];
/// A spatial vector, (angular; linear).
type Spatial = [ExprId; 6];
/// A spatial 6×6 matrix, blocks [[angular, coupling], [couplingᵀ, linear]].
type SpatialMatrix = [[ExprId; 6]; 6];

/// One moving body in its working frame.
#[derive(Clone)]
pub(super) struct Body {
    /// Revolute or prismatic.
    pub(super) kind: JointKind,
    /// The body of the parent link's joint, `None` for the base.
    pub(super) parent: Option<usize>,
    /// Rotation from the parent's working frame to this joint's frame before the joint
    /// moves (constant; the joint then turns about or slides along +z).
    pub(super) e: M3,
    /// The joint origin in the parent's working frame (m).
    pub(super) p: [f64; 3],
    /// Mass (kg).
    pub(super) mass: f64,
    /// First moment m·c in the working frame (kg·m).
    pub(super) h: [f64; 3],
    /// Inertia about the working frame's origin (kg·m²).
    pub(super) inertia: M3,
}

/// A rotation whose third column is the unit vector `a`: a signed permutation when `a` is a
/// coordinate axis, otherwise a right-handed basis completed from the coordinate axis least
/// aligned with `a`.
pub(super) fn axis_to_z(a: [f64; 3]) -> M3 {
    let a = a.map(snap);
    let columns = |c1: [f64; 3], c2: [f64; 3]| -> M3 { [0, 1, 2].map(|i| [c1[i], c2[i], a[i]]) };
    let unit = |i: usize, sign: f64| {
        let mut e = [0.0; 3];
        e[i] = sign;
        e
    };
    // (axis, first column, second column) for the six coordinate axes.
    let table = [
        (unit(2, 1.0), unit(0, 1.0), unit(1, 1.0)),
        (unit(2, -1.0), unit(0, 1.0), unit(1, -1.0)),
        (unit(0, 1.0), unit(1, 1.0), unit(2, 1.0)),
        (unit(0, -1.0), unit(2, 1.0), unit(1, 1.0)),
        (unit(1, 1.0), unit(2, 1.0), unit(0, 1.0)),
        (unit(1, -1.0), unit(0, 1.0), unit(2, 1.0)),
    ];
    match table.iter().find(|(axis, _, _)| *axis == a) {
        Some(&(_, c1, c2)) => columns(c1, c2),
        _ => {
            let k = (0..3)
                .min_by(|&i, &j| a[i].abs().total_cmp(&a[j].abs()))
                .expect("three entries");
            let mut e = [0.0; 3];
            e[k] = 1.0;
            // c1 = normalise(e − (e·a) a), c2 = a × c1.
            let d = a[k];
            let mut c1 = [0, 1, 2].map(|i| e[i] - d * a[i]);
            let norm = c1.iter().map(|v| v * v).sum::<f64>().sqrt();
            c1 = c1.map(|v| v / norm);
            let c2 = [
                a[1] * c1[2] - a[2] * c1[1],
                a[2] * c1[0] - a[0] * c1[2],
                a[0] * c1[1] - a[1] * c1[0],
            ];
            columns(c1, c2)
        }
    }
}

/// The bodies of a model in working frames, indexed by joint.
fn bodies(model: &Model) -> Vec<Body> {
    let n = model.dof();
    // Working-frame rotation of every link (W: working axes → link axes).
    let mut work: Vec<M3> =
        vec![[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]; model.links.len()];
    for j in 0..n {
        work[model.joints[j].child] = axis_to_z(model.joints[j].axis);
    }
    (0..n)
        .map(|j| {
            let joint = &model.joints[j];
            let wp = work[joint.parent];
            let wc = work[joint.child];
            let fixed = rpy_matrix(joint.rpy);
            let e = mat_mul(&mat_mul(&transpose(&wp), &fixed), &wc).map(|r| r.map(snap));
            let p = mat_vec(&transpose(&wp), joint.xyz);
            let link = &model.links[joint.child];
            let com = mat_vec(&transpose(&wc), link.com);
            let ic = mat_mul(&mat_mul(&transpose(&wc), &link.inertia), &wc);
            let m = link.mass;
            // Parallel-axis theorem: I_o = I_c + m (|c|² 1 − c cᵀ).
            let c2: f64 = com.iter().map(|v| v * v).sum();
            let mut inertia = ic;
            for r in 0..3 {
                for c in 0..3 {
                    let delta = if r == c { c2 } else { 0.0 };
                    inertia[r][c] += m * (delta - com[r] * com[c]);
                }
            }
            Body {
                kind: joint.kind,
                parent: model.links[joint.parent].parent_joint,
                e,
                p,
                mass: m,
                h: com.map(|v| m * v),
                inertia,
            }
        })
        .collect()
}

/// Regroups the inertial parameters (Khalil and Kleinfinger's base parameters, in the
/// working frames): the part of a body that a joint's motion cannot tell from its parent's is
/// moved into the parent, which leaves the kinetic and potential energy, and so every
/// equation of motion, exactly as they were, and sets parameters to zero.
///
/// - Revolute joint about z: the body (m, h, I about the joint origin) splits into
///   K = (m, (0, 0, h_z), diag(I_yy, I_yy, 0)), which is invariant under rotations about z,
///   and the rest. With ω = ω_p + q̇ z, K's kinetic energy
///   ½ m v² + h_z v·(ω × z) + ½ I_yy (ω_x² + ω_y²) equals that of K fixed to the parent (the
///   ω_z terms are what K leaves out), and its potential energy depends only on the joint
///   origin and axis, which the parent carries. So K joins the parent (rotated by E, shifted
///   from the joint origin to the parent's by the parallel-axis theorem) and the body keeps
///   m = 0, h = (h_x, h_y, 0), I_yy = 0 and I_xx − I_yy.
/// - Prismatic joint: the body does not turn relative to its parent, so its rotational
///   inertia ½ ωᵀ I ω is that of a massless inertia fixed to the parent: I moves, m and h stay.
///
/// Tips first, so what a body receives moves on with it.
fn regroup(bodies: &mut [Body], order: &[usize]) {
    for &j in order.iter().rev() {
        let Some(p) = bodies[j].parent else {
            continue;
        };
        let (e, r) = (bodies[j].e, bodies[j].p);
        let b = &mut bodies[j];
        let (moved_mass, moved_h, moved_i) = match b.kind {
            JointKind::Revolute => {
                let yy = b.inertia[1][1];
                let k_h = [0.0, 0.0, b.h[2]];
                let k_i = [[yy, 0.0, 0.0], [0.0, yy, 0.0], [0.0, 0.0, 0.0]];
                let m = b.mass;
                b.mass = 0.0;
                b.h[2] = 0.0;
                b.inertia[0][0] -= yy;
                b.inertia[1][1] = 0.0;
                (m, k_h, k_i)
            }
            JointKind::Prismatic => {
                let i = b.inertia;
                b.inertia = [[0.0; 3]; 3];
                (0.0, [0.0; 3], i)
            }
        };
        // Into the parent's axes, then about the parent's origin (a pure inertia, with no
        // mass and no first moment, needs no shift).
        let h = mat_vec(&e, moved_h);
        let mut i = mat_mul(&mat_mul(&e, &moved_i), &transpose(&e));
        let rh: f64 = (0..3).map(|k| r[k] * h[k]).sum();
        let rr: f64 = (0..3).map(|k| r[k] * r[k]).sum();
        for a in 0..3 {
            for c in 0..3 {
                let delta = if a == c { 1.0 } else { 0.0 };
                i[a][c] += moved_mass * (rr * delta - r[a] * r[c]) + 2.0 * rh * delta
                    - h[a] * r[c]
                    - r[a] * h[c];
            }
        }
        let parent = &mut bodies[p];
        parent.mass += moved_mass;
        for k in 0..3 {
            parent.h[k] += h[k] + moved_mass * r[k];
            for c in 0..3 {
                parent.inertia[k][c] += i[k][c];
            }
        }
    }
}

/// Vector helpers over the pool.
struct Ops<'p> {
    pool: &'p mut ExprPool,
}

impl Ops<'_> {
    /// Each component as one shared term (see [`crate::expr::Node::Share`]).
    fn share(&mut self, v: V3) -> V3 {
        v.map(|x| self.pool.share(x))
    }

    fn constant_vec(&mut self, v: [f64; 3]) -> V3 {
        v.map(|x| self.pool.constant(x))
    }

    /// `m · v` for a constant matrix.
    fn const_mat_vec(&mut self, m: &M3, v: &V3) -> V3 {
        [0, 1, 2].map(|i| {
            let terms: Vec<(f64, ExprId)> = (0..3).map(|k| (m[i][k], v[k])).collect();
            self.pool.linear_combination(terms, 0.0)
        })
    }

    /// `mᵀ · v` for a constant matrix.
    fn const_mat_t_vec(&mut self, m: &M3, v: &V3) -> V3 {
        self.const_mat_vec(&transpose(m), v)
    }

    fn add(&mut self, a: &V3, b: &V3) -> V3 {
        [0, 1, 2].map(|i| self.pool.add(a[i], b[i]))
    }

    fn scale(&mut self, c: f64, a: &V3) -> V3 {
        a.map(|x| self.pool.scale(c, x))
    }

    fn cross(&mut self, a: &V3, b: &V3) -> V3 {
        let mut term = |i: usize, j: usize| {
            let x = self.pool.mul(a[i], b[j]);
            let y = self.pool.mul(a[j], b[i]);
            self.pool.sub(x, y)
        };
        [term(1, 2), term(2, 0), term(0, 1)]
    }

    /// `a × b` for a constant `a`.
    fn const_cross(&mut self, a: [f64; 3], b: &V3) -> V3 {
        let mut term = |i: usize, j: usize| {
            self.pool
                .linear_combination([(a[i], b[j]), (-a[j], b[i])], 0.0)
        };
        [term(1, 2), term(2, 0), term(0, 1)]
    }

    /// Rz(q)ᵀ · v.
    fn rz_t(&mut self, c: ExprId, s: ExprId, v: &V3) -> V3 {
        let (cx, sy) = (self.pool.mul(c, v[0]), self.pool.mul(s, v[1]));
        let (sx, cy) = (self.pool.mul(s, v[0]), self.pool.mul(c, v[1]));
        [self.pool.add(cx, sy), self.pool.sub(cy, sx), v[2]]
    }

    /// Rz(q) · v.
    fn rz(&mut self, c: ExprId, s: ExprId, v: &V3) -> V3 {
        let (cx, sy) = (self.pool.mul(c, v[0]), self.pool.mul(s, v[1]));
        let (sx, cy) = (self.pool.mul(s, v[0]), self.pool.mul(c, v[1]));
        [self.pool.sub(cx, sy), self.pool.add(sx, cy), v[2]]
    }
}

/// Products of angular-velocity components, and U = `[ω̇]× + [ω]×[ω]×`, so that
/// ω̇ × r + ω × (ω × r) = U r (Khalil's formulation): one set of six products serves the
/// centripetal terms of the children's origins, the first moments and ω × (I ω).
struct Spin {
    /// ω_a ω_b for (xx, yy, zz, xy, xz, yz).
    p: [ExprId; 6],
    /// U, row-major.
    u: [[ExprId; 3]; 3],
}

impl Spin {
    fn new(pool: &mut ExprPool, w: &V3, wd: &V3) -> Spin {
        let p = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)].map(|(a, b)| pool.mul(w[a], w[b]));
        let [xx, yy, zz, xy, xz, yz] = p;
        let lc = |pool: &mut ExprPool, t: &[(f64, ExprId)]| {
            pool.linear_combination(t.iter().copied(), 0.0)
        };
        let u = [
            [
                lc(pool, &[(-1.0, yy), (-1.0, zz)]),
                lc(pool, &[(1.0, xy), (-1.0, wd[2])]),
                lc(pool, &[(1.0, xz), (1.0, wd[1])]),
            ],
            [
                lc(pool, &[(1.0, xy), (1.0, wd[2])]),
                lc(pool, &[(-1.0, xx), (-1.0, zz)]),
                lc(pool, &[(1.0, yz), (-1.0, wd[0])]),
            ],
            [
                lc(pool, &[(1.0, xz), (-1.0, wd[1])]),
                lc(pool, &[(1.0, yz), (1.0, wd[0])]),
                lc(pool, &[(-1.0, xx), (-1.0, yy)]),
            ],
        ];
        let u = u.map(|row| row.map(|x| pool.share(x)));
        Spin { p, u }
    }

    /// U r for an expression vector r.
    fn apply(&self, pool: &mut ExprPool, r: &V3) -> V3 {
        [0, 1, 2].map(|i| {
            let terms: Vec<ExprId> = (0..3).map(|k| pool.mul(self.u[i][k], r[k])).collect();
            pool.sum(terms)
        })
    }

    /// U h for a constant h.
    fn apply_const(&self, pool: &mut ExprPool, h: [f64; 3]) -> V3 {
        [0, 1, 2].map(|i| pool.linear_combination((0..3).map(|k| (h[k], self.u[i][k])), 0.0))
    }

    /// ω × (I ω) for a constant symmetric I, linear in the six products.
    fn gyroscopic(&self, pool: &mut ExprPool, i: &M3) -> V3 {
        let [xx, yy, zz, xy, xz, yz] = self.p;
        let (ixx, iyy, izz, ixy, ixz, iyz) = (i[0][0], i[1][1], i[2][2], i[0][1], i[0][2], i[1][2]);
        [
            pool.linear_combination(
                [
                    (ixz, xy),
                    (iyz, yy),
                    (-iyz, zz),
                    (izz - iyy, yz),
                    (-ixy, xz),
                ],
                0.0,
            ),
            pool.linear_combination(
                [
                    (ixx - izz, xz),
                    (ixy, yz),
                    (ixz, zz),
                    (-ixz, xx),
                    (-iyz, xy),
                ],
                0.0,
            ),
            pool.linear_combination(
                [
                    (iyy - ixx, xy),
                    (ixy, xx),
                    (-ixy, yy),
                    (iyz, xz),
                    (-ixz, yz),
                ],
                0.0,
            ),
        ]
    }
}

/// The joint's rotation parent → child, as (E, cos q, sin q); (E, 1, 0) for a prismatic joint.
#[derive(Clone)]
struct JointRotation {
    e: M3,
    c: ExprId,
    s: ExprId,
    revolute: bool,
}

impl JointRotation {
    /// Child-frame coordinates of a parent-frame vector: Rz(q)ᵀ Eᵀ v.
    fn to_child(&self, ops: &mut Ops<'_>, v: &V3) -> V3 {
        let u = ops.const_mat_t_vec(&self.e, v);
        let out = if self.revolute {
            ops.rz_t(self.c, self.s, &u)
        } else {
            u
        };
        ops.share(out)
    }

    /// Parent-frame coordinates of a child-frame vector: E Rz(q) v.
    fn to_parent(&self, ops: &mut Ops<'_>, v: &V3) -> V3 {
        let u = if self.revolute {
            ops.rz(self.c, self.s, v)
        } else {
            *v
        };
        let out = ops.const_mat_vec(&self.e, &u);
        ops.share(out)
    }
}

/// The recursive derivation's inputs that do not change between passes.
#[derive(Clone)]
pub(super) struct Chain {
    bodies: Vec<Body>,
    rotations: Vec<JointRotation>,
    /// Joint origin in the parent's working frame, with a prismatic parent-side offset
    /// p + q·E e_z for prismatic joints (m).
    origins: Vec<V3>,
    children: Vec<Vec<usize>>,
    /// Joints from the base outwards: every joint after its parent.
    order: Vec<usize>,
}

impl Chain {
    /// The chain of a model with other inertial parameters: `bodies` are the model's (as the
    /// chain holds them, in working frames) with their mass, first moment and inertia
    /// replaced, regrouped as [`Chain::new`] does.
    pub(super) fn with_parameters(&self, mut bodies: Vec<Body>) -> Chain {
        regroup(&mut bodies, &self.order);
        Chain {
            bodies,
            ..self.clone()
        }
    }

    /// The bodies as the chain was built from the model, before regrouping.
    pub(super) fn model_bodies(model: &Model) -> Vec<Body> {
        bodies(model)
    }

    pub(super) fn new(pool: &mut ExprPool, model: &Model) -> Chain {
        let mut bodies = bodies(model);
        let n = bodies.len();
        let mut rotations = Vec::with_capacity(n);
        let mut origins = Vec::with_capacity(n);
        let mut children = vec![Vec::new(); n];
        for (j, b) in bodies.iter().enumerate() {
            if let Some(p) = b.parent {
                children[p].push(j);
            }
            let revolute = b.kind == JointKind::Revolute;
            let (c, s) = if revolute {
                (pool.cos_q(j), pool.sin_q(j))
            } else {
                (pool.one(), pool.zero())
            };
            rotations.push(JointRotation {
                e: b.e,
                c,
                s,
                revolute,
            });
            let mut origin = b.p.map(|v| pool.constant(v));
            if !revolute {
                let q = pool.symbol(Symbol::q(j));
                for (i, o) in origin.iter_mut().enumerate() {
                    let shift = pool.scale(b.e[i][2], q);
                    *o = pool.add(*o, shift);
                }
            }
            origins.push(origin);
        }
        let mut order: Vec<usize> = (0..n).filter(|&j| bodies[j].parent.is_none()).collect();
        let mut next = 0;
        while next < order.len() {
            order.extend(children[order[next]].iter().copied());
            next += 1;
        }
        debug_assert_eq!(order.len(), n, "the joints form a tree");
        regroup(&mut bodies, &order);
        Chain {
            bodies,
            rotations,
            origins,
            children,
            order,
        }
    }

    /// Joint forces of the recursive Newton–Euler algorithm for joint velocities `qd`,
    /// accelerations `qdd` and gravity `gravity` (exact zeros fold away, so G, C·q̇ and the
    /// full inverse dynamics are passes of one routine).
    pub(super) fn rnea(
        &self,
        pool: &mut ExprPool,
        qd: &[ExprId],
        qdd: &[ExprId],
        gravity: [f64; 3],
    ) -> Vec<ExprId> {
        let (mut force, mut moment) = self.body_wrenches(pool, qd, qdd, gravity);
        let n = self.bodies.len();
        let zero = pool.zero();
        let mut ops = Ops { pool };
        let mut tau = vec![zero; n];
        for &j in self.order.iter().rev() {
            let (mut f, mut m) = (force[j], moment[j]);
            for &c in &self.children[j] {
                let fc = self.rotations[c].to_parent(&mut ops, &force[c]);
                let mc = self.rotations[c].to_parent(&mut ops, &moment[c]);
                let r_fc = ops.cross(&self.origins[c], &fc);
                f = ops.add(&f, &fc);
                let s = ops.add(&m, &mc);
                m = ops.add(&s, &r_fc);
            }
            force[j] = ops.share(f);
            moment[j] = ops.share(m);
            tau[j] = match self.bodies[j].kind {
                JointKind::Revolute => m[2],
                JointKind::Prismatic => f[2],
            };
        }
        tau
    }

    /// The forward pass of Newton–Euler: every body's own wrench (force, moment about its
    /// origin, in its working frame) for the given motion, before the children's are added.
    fn body_wrenches(
        &self,
        pool: &mut ExprPool,
        qd: &[ExprId],
        qdd: &[ExprId],
        gravity: [f64; 3],
    ) -> (Vec<V3>, Vec<V3>) {
        let n = self.bodies.len();
        let zero = pool.zero();
        let mut ops = Ops { pool };
        let z3 = [zero; 3];
        let motion = self.motion(&mut ops, qd, qdd, gravity);
        // Body wrenches about the working origin, then the backward pass.
        let mut force = vec![z3; n];
        let mut moment = vec![z3; n];
        for j in 0..n {
            let b = &self.bodies[j];
            let spin = &motion.spins[j];
            let (wd, a) = (motion.omega_dot[j], motion.accel[j]);
            // f = m a + U h
            let ma = ops.scale(b.mass, &a);
            let uh = spin.apply_const(ops.pool, b.h);
            let f = ops.add(&ma, &uh);
            force[j] = ops.share(f);
            // n = I ω̇ + ω × (I ω) + h × a
            let i_wd = ops.const_mat_vec(&b.inertia, &wd);
            let gyro = spin.gyroscopic(ops.pool, &b.inertia);
            let h_a = ops.const_cross(b.h, &a);
            let s = ops.add(&i_wd, &gyro);
            let m = ops.add(&s, &h_a);
            moment[j] = ops.share(m);
        }
        (force, moment)
    }

    /// Every body's angular velocity, angular acceleration and the acceleration of its
    /// origin (gravity as an upward acceleration of the base), in its working frame, from
    /// the base outwards.
    fn motion(
        &self,
        ops: &mut Ops<'_>,
        qd: &[ExprId],
        qdd: &[ExprId],
        gravity: [f64; 3],
    ) -> Motion {
        let n = self.bodies.len();
        let z3 = [ops.pool.zero(); 3];
        let mut omega = vec![z3; n];
        let mut omega_dot = vec![z3; n];
        let mut accel = vec![z3; n];
        let base_accel = ops.constant_vec(gravity.map(|g| -g));
        let mut spins: Vec<Option<Spin>> = (0..n).map(|_| None).collect();
        for &j in &self.order {
            let (w_p, wd_p, a_p) = match self.bodies[j].parent {
                Some(p) => (omega[p], omega_dot[p], accel[p]),
                None => (z3, z3, base_accel),
            };
            let r = &self.origins[j];
            // Acceleration of the joint origin, parent axes: a_p + U_p r.
            let a_o = match self.bodies[j].parent {
                Some(p) => {
                    let ur = spins[p].as_ref().expect("parent first").apply(ops.pool, r);
                    ops.add(&a_p, &ur)
                }
                None => a_p,
            };
            let rot = &self.rotations[j];
            let w_in = rot.to_child(ops, &w_p);
            let wd_in = rot.to_child(ops, &wd_p);
            let a_in = rot.to_child(ops, &a_o);
            if rot.revolute {
                // ω = Rᵀω_p + q̇ z; ω̇ = Rᵀω̇_p + q̈ z + (Rᵀω_p) × q̇ z.
                omega[j] = [w_in[0], w_in[1], ops.pool.add(w_in[2], qd[j])];
                let x = ops.pool.mul(w_in[1], qd[j]);
                let y = ops.pool.mul(w_in[0], qd[j]);
                omega_dot[j] = [
                    ops.pool.add(wd_in[0], x),
                    ops.pool.sub(wd_in[1], y),
                    ops.pool.add(wd_in[2], qdd[j]),
                ];
                accel[j] = a_in;
            } else {
                // a = Rᵀ a_o + 2 ω × q̇ z + q̈ z, ω and ω̇ carried over.
                omega[j] = w_in;
                omega_dot[j] = wd_in;
                let x = ops.pool.mul(w_in[1], qd[j]);
                let y = ops.pool.mul(w_in[0], qd[j]);
                accel[j] = [
                    ops.pool.linear_combination([(1.0, a_in[0]), (2.0, x)], 0.0),
                    ops.pool
                        .linear_combination([(1.0, a_in[1]), (-2.0, y)], 0.0),
                    ops.pool.add(a_in[2], qdd[j]),
                ];
            }
            omega[j] = ops.share(omega[j]);
            omega_dot[j] = ops.share(omega_dot[j]);
            accel[j] = ops.share(accel[j]);
            spins[j] = Some(Spin::new(ops.pool, &omega[j], &omega_dot[j]));
        }
        Motion {
            omega_dot,
            accel,
            spins: spins
                .into_iter()
                .map(|s| s.expect("every body visited"))
                .collect(),
        }
    }

    /// Forward dynamics by the articulated-body algorithm, linear in the joint count:
    /// q̈ and the articulated inertias D_i = Sᵢᵀ IAᵢ Sᵢ about each joint axis (the pivots a
    /// guard checks). Written for accelerations relative to the motion at q̈ = 0, so the
    /// velocity-product and gravity terms are the Newton–Euler body wrenches of that motion:
    /// F_i = IA_i δa_i + pA_i with IA, pA of the subtree, δa_i = X_i δa_p + S_i q̈_i.
    fn aba(
        &self,
        pool: &mut ExprPool,
        qd: &[ExprId],
        tau: &[ExprId],
        armature: &[f64],
        gravity: [f64; 3],
    ) -> (Vec<ExprId>, Vec<ExprId>) {
        let n = self.bodies.len();
        let zero = pool.zero();
        let zeros = vec![zero; n];
        let (force0, moment0) = self.body_wrenches(pool, qd, &zeros, gravity);
        let mut ops = Ops { pool };
        // Spatial articulated inertia [[A, B], [Bᵀ, C]] (angular, linear) and bias (n; f).
        let mut ia = self.spatial_inertias(&mut ops);
        let mut pa: Vec<Spatial> = (0..n)
            .map(|j| {
                let (m, f) = (moment0[j], force0[j]);
                [m[0], m[1], m[2], f[0], f[1], f[2]]
            })
            .collect();
        let mut u_vec: Vec<Spatial> = vec![[zero; 6]; n];
        let mut d = vec![zero; n];
        let mut u_scalar = vec![zero; n];
        for &j in self.order.iter().rev() {
            let k = self.axis(j);
            let col: Spatial = [0, 1, 2, 3, 4, 5].map(|r| ia[j][r][k]);
            // The joint's own rotor inertia (armature) adds to the pivot: τ = Sᵀ F + a q̈.
            d[j] = ops.pool.linear_combination([(1.0, col[k])], armature[j]);
            d[j] = ops.pool.share(d[j]);
            u_vec[j] = col;
            u_scalar[j] = ops.pool.sub(tau[j], pa[j][k]);
            u_scalar[j] = ops.pool.share(u_scalar[j]);
            let Some(p) = self.bodies[j].parent else {
                continue;
            };
            // Ia = IA − U Uᵀ / D, pa = pA + U u / D, in the child's frame.
            let scaled: Spatial = col.map(|x| {
                let q = ops.pool.div(x, d[j]);
                ops.pool.share(q)
            });
            let mut art = ia[j];
            for r in 0..6 {
                for k2 in r..6 {
                    let t = ops.pool.mul(col[r], scaled[k2]);
                    let e = ops.pool.sub(ia[j][r][k2], t);
                    art[r][k2] = ops.pool.share(e);
                    art[k2][r] = art[r][k2];
                }
            }
            let bias: Spatial = [0, 1, 2, 3, 4, 5].map(|r| {
                let t = ops.pool.mul(scaled[r], u_scalar[j]);
                let e = ops.pool.add(pa[j][r], t);
                ops.pool.share(e)
            });
            let (ia_p, pa_p) = (&mut ia[p], &mut pa[p]);
            self.add_to_parent(&mut ops, j, &art, &bias, ia_p, pa_p);
        }
        let qdd = self.aba_forward(&mut ops, &u_vec, &u_scalar, &d);
        (qdd, d)
    }

    /// The index of joint j's motion subspace S in spatial (angular; linear) coordinates.
    fn axis(&self, j: usize) -> usize {
        match self.bodies[j].kind {
            JointKind::Revolute => 2,
            JointKind::Prismatic => 5,
        }
    }

    /// Every body's spatial inertia about its working origin, in constants:
    /// `[[I, [h]×], [[h]×ᵀ, m 1]]` (n = I α + h × a, f = m a − h × α).
    fn spatial_inertias(&self, ops: &mut Ops<'_>) -> Vec<SpatialMatrix> {
        let zero = ops.pool.zero();
        let c = |ops: &mut Ops<'_>, v: f64| ops.pool.constant(v);
        let mut ia: Vec<SpatialMatrix> = Vec::with_capacity(self.bodies.len());
        for b in &self.bodies {
            let mut m6 = [[zero; 6]; 6];
            for r in 0..3 {
                for k in 0..3 {
                    m6[r][k] = c(ops, b.inertia[r][k]);
                }
                m6[3 + r][3 + r] = c(ops, b.mass);
            }
            // H = [h]× couples: n = I α + h × a, f = m a − h × α.
            let h = b.h;
            let hx = [[0.0, -h[2], h[1]], [h[2], 0.0, -h[0]], [-h[1], h[0], 0.0]];
            for r in 0..3 {
                for k in 0..3 {
                    m6[r][3 + k] = c(ops, hx[r][k]);
                    m6[3 + k][r] = m6[r][3 + k];
                }
            }
            ia.push(m6);
        }
        ia
    }

    /// Adds joint j's articulated inertia `art` and bias `bias` (child frame, about the
    /// child's origin) to its parent's `ia` and `pa`: the blocks rotated by R, then the
    /// reference point shifted by the joint origin r.
    fn add_to_parent(
        &self,
        ops: &mut Ops<'_>,
        j: usize,
        art: &SpatialMatrix,
        bias: &Spatial,
        ia: &mut SpatialMatrix,
        pa: &mut Spatial,
    ) {
        let zero = ops.pool.zero();
        let rot = &self.rotations[j];
        let block = |m: &SpatialMatrix, r0: usize, c0: usize| -> [[ExprId; 3]; 3] {
            [0, 1, 2].map(|r| [0, 1, 2].map(|k| m[r0 + r][c0 + k]))
        };
        let a_blk = rotate_matrix(ops, rot, &block(art, 0, 0));
        let b_blk = rotate_matrix(ops, rot, &block(art, 0, 3));
        let c_blk = rotate_matrix(ops, rot, &block(art, 3, 3));
        let n_rot = rot.to_parent(ops, &[bias[0], bias[1], bias[2]]);
        let f_rot = rot.to_parent(ops, &[bias[3], bias[4], bias[5]]);
        let r = self.origins[j];
        let neg = |ops: &mut Ops<'_>, x: ExprId| ops.pool.neg(x);
        let rx: [[ExprId; 3]; 3] = [
            [zero, neg(ops, r[2]), r[1]],
            [r[2], zero, neg(ops, r[0])],
            [neg(ops, r[1]), r[0], zero],
        ];
        // A + R×Bᵀ − B R× − R× C R×,  B + R× C,  C.
        let bt = kinematics::transpose(&b_blk);
        let rx_bt = kinematics::mat_mul(ops.pool, &rx, &bt);
        let b_rx = kinematics::mat_mul(ops.pool, &b_blk, &rx);
        let rx_c = kinematics::mat_mul(ops.pool, &rx, &c_blk);
        let rx_c_rx = kinematics::mat_mul(ops.pool, &rx_c, &rx);
        for r2 in 0..3 {
            for k2 in 0..3 {
                if k2 >= r2 {
                    let e = ops.pool.linear_combination(
                        [
                            (1.0, a_blk[r2][k2]),
                            (1.0, rx_bt[r2][k2]),
                            (-1.0, b_rx[r2][k2]),
                            (-1.0, rx_c_rx[r2][k2]),
                        ],
                        0.0,
                    );
                    let e = ops.pool.add(ia[r2][k2], e);
                    ia[r2][k2] = ops.pool.share(e);
                    ia[k2][r2] = ia[r2][k2];
                    let e = ops.pool.add(ia[3 + r2][3 + k2], c_blk[r2][k2]);
                    ia[3 + r2][3 + k2] = ops.pool.share(e);
                    ia[3 + k2][3 + r2] = ia[3 + r2][3 + k2];
                }
                let e = ops.pool.sum([ia[r2][3 + k2], b_blk[r2][k2], rx_c[r2][k2]]);
                ia[r2][3 + k2] = ops.pool.share(e);
                ia[3 + k2][r2] = ia[r2][3 + k2];
            }
        }
        // Bias: n + r × f, f.
        let r_f = ops.cross(&r, &f_rot);
        for i in 0..3 {
            let e = ops.pool.sum([pa[i], n_rot[i], r_f[i]]);
            pa[i] = ops.pool.share(e);
            let e = ops.pool.add(pa[3 + i], f_rot[i]);
            pa[3 + i] = ops.pool.share(e);
        }
    }

    /// The forward pass of the articulated-body algorithm: δa_c = X δa_p + S q̈,
    /// q̈ = (u − Uᵀ X δa_p) / D, from the base outwards.
    fn aba_forward(
        &self,
        ops: &mut Ops<'_>,
        u_vec: &[Spatial],
        u_scalar: &[ExprId],
        d: &[ExprId],
    ) -> Vec<ExprId> {
        let n = self.bodies.len();
        let zero = ops.pool.zero();
        let mut da: Vec<Spatial> = vec![[zero; 6]; n];
        let mut qdd = vec![zero; n];
        for &j in &self.order {
            let x_da: Spatial = match self.bodies[j].parent {
                None => [zero; 6],
                Some(p) => {
                    let alpha = [da[p][0], da[p][1], da[p][2]];
                    let lin = [da[p][3], da[p][4], da[p][5]];
                    let ar = ops.cross(&alpha, &self.origins[j]);
                    let moved = ops.add(&lin, &ar);
                    let rot = &self.rotations[j];
                    let a2 = rot.to_child(ops, &alpha);
                    let l2 = rot.to_child(ops, &moved);
                    [a2[0], a2[1], a2[2], l2[0], l2[1], l2[2]]
                }
            };
            let ux = ops.pool.dot(&u_vec[j], &x_da);
            let num = ops.pool.sub(u_scalar[j], ux);
            let q = ops.pool.div(num, d[j]);
            qdd[j] = ops.pool.share(q);
            let mut next = x_da;
            let k = self.axis(j);
            next[k] = ops.pool.add(next[k], qdd[j]);
            da[j] = next.map(|x| ops.pool.share(x));
        }
        qdd
    }

    /// M(q) by the composite-rigid-body algorithm: the composite body of every subtree
    /// ([`Chain::composites`]), then column i of M as the wrench a unit acceleration of
    /// joint i needs, carried down to the base ([`Chain::mass_matrix_column`]), plus the
    /// armature on the diagonal.
    fn crba(&self, pool: &mut ExprPool, model: &Model) -> Vec<Vec<ExprId>> {
        let n = self.bodies.len();
        let zero = pool.zero();
        let mut ops = Ops { pool };
        let composites = self.composites(&mut ops);
        let mut out = vec![vec![zero; n]; n];
        for i in 0..n {
            self.mass_matrix_column(&mut ops, &composites, i, &mut out);
        }
        // Entries of joints on different branches stay zero.
        for (i, row) in out.iter_mut().enumerate() {
            let arm = ops.pool.constant(model.joints[i].armature);
            row[i] = ops.pool.add(row[i], arm);
        }
        out
    }

    /// The composite body of each subtree, in its own working frame, tips first: each
    /// child's composite rotated into its parent's axes and shifted to the parent's origin
    /// ([`shift_inertia`]).
    fn composites(&self, ops: &mut Ops<'_>) -> Composites {
        let mut c = Composites {
            mass: self
                .bodies
                .iter()
                .map(|b| ops.pool.constant(b.mass))
                .collect(),
            first: self
                .bodies
                .iter()
                .map(|b| b.h.map(|v| ops.pool.constant(v)))
                .collect(),
            inertia: self
                .bodies
                .iter()
                .map(|b| {
                    let i = &b.inertia;
                    [i[0][0], i[1][1], i[2][2], i[0][1], i[0][2], i[1][2]]
                        .map(|v| ops.pool.constant(v))
                })
                .collect(),
        };
        for &j in self.order.iter().rev() {
            let Some(p) = self.bodies[j].parent else {
                continue;
            };
            let rot = &self.rotations[j];
            // The child's composite in the parent's axes, about the child's origin.
            let sym = if rot.revolute {
                rotate_z_symmetric(ops.pool, &c.inertia[j], rot.c, rot.s)
            } else {
                c.inertia[j]
            };
            let sym = rotate_const_symmetric(ops.pool, &rot.e, &sym);
            let h = rot.to_parent(ops, &c.first[j]);
            let m = c.mass[j];
            let r = self.origins[j];
            let shift = shift_inertia(ops, m, &r, &h);
            let moved: [ExprId; 6] = [0, 1, 2, 3, 4, 5].map(|k| ops.pool.add(sym[k], shift[k]));
            c.inertia[p] = [0, 1, 2, 3, 4, 5].map(|k| {
                let sum = ops.pool.add(c.inertia[p][k], moved[k]);
                ops.pool.share(sum)
            });
            let mr = [0, 1, 2].map(|i| ops.pool.mul(m, r[i]));
            let hp = ops.add(&h, &mr);
            let fp = ops.add(&c.first[p], &hp);
            c.first[p] = ops.share(fp);
            c.mass[p] = ops.pool.add(c.mass[p], m);
        }
        c
    }

    /// Column (and row) i of M: the wrench that a unit acceleration of joint i needs from
    /// its composite body, projected on every joint from i down to the base.
    fn mass_matrix_column(
        &self,
        ops: &mut Ops<'_>,
        composites: &Composites,
        i: usize,
        out: &mut [Vec<ExprId>],
    ) {
        let zero = ops.pool.zero();
        let full = full_symmetric(&composites.inertia[i]);
        // revolute: n = I z, f = z × h (= −h × z); prismatic: f = m z, n = h × z.
        let (mut f, mut m) = match self.bodies[i].kind {
            JointKind::Revolute => {
                let h = composites.first[i];
                (
                    [ops.pool.neg(h[1]), h[0], zero],
                    [full[0][2], full[1][2], full[2][2]],
                )
            }
            JointKind::Prismatic => {
                let h = composites.first[i];
                (
                    [zero, zero, composites.mass[i]],
                    [h[1], ops.pool.neg(h[0]), zero],
                )
            }
        };
        let mut j = i;
        loop {
            out[j][i] = match self.bodies[j].kind {
                JointKind::Revolute => m[2],
                JointKind::Prismatic => f[2],
            };
            out[i][j] = out[j][i];
            let Some(p) = self.bodies[j].parent else {
                break;
            };
            let rot = &self.rotations[j];
            let fp = rot.to_parent(ops, &f);
            let mp = rot.to_parent(ops, &m);
            let r_f = ops.cross(&self.origins[j], &fp);
            let sum = ops.add(&mp, &r_f);
            m = ops.share(sum);
            f = fp;
            j = p;
        }
    }
}

/// The motion of every body in its working frame (see [`Chain::motion`]).
struct Motion {
    /// ω̇.
    omega_dot: Vec<V3>,
    /// The acceleration of the working origin, gravity included.
    accel: Vec<V3>,
    /// The products of ω and U = `[ω̇]× + [ω]×[ω]×` ([`Spin`]).
    spins: Vec<Spin>,
}

/// The composite body of every subtree, in its working frame (see [`Chain::composites`]).
struct Composites {
    /// Mass.
    mass: Vec<ExprId>,
    /// First moment m·c.
    first: Vec<V3>,
    /// Inertia about the origin, six entries: xx yy zz xy xz yz.
    inertia: Vec<[ExprId; 6]>,
}

/// The change of a body's inertia (six entries) when its reference point moves from the
/// child's origin to the parent's, r away, for mass m and first moment h about the child's
/// origin: `J − m[r]×² − [r]×[h]× − [h]×[r]×`, with `−[a]×[b]× − [b]×[a]× = 2(a·b)1 − a bᵀ − b aᵀ`,
/// written per entry.
fn shift_inertia(ops: &mut Ops<'_>, m: ExprId, r: &V3, h: &V3) -> [ExprId; 6] {
    let rr = [0, 1, 2].map(|i| ops.pool.mul(r[i], r[i]));
    let rh = [0, 1, 2].map(|i| ops.pool.mul(r[i], h[i]));
    let diag = |ops: &mut Ops<'_>, a: usize, b: usize| {
        // m (r_a² + r_b²) + 2 (r_a h_a + r_b h_b)
        let sq = ops.pool.add(rr[a], rr[b]);
        let mr = ops.pool.mul(m, sq);
        ops.pool
            .linear_combination([(1.0, mr), (2.0, rh[a]), (2.0, rh[b])], 0.0)
    };
    let off = |ops: &mut Ops<'_>, a: usize, b: usize| {
        // −m r_a r_b − r_a h_b − r_b h_a
        let rab = ops.pool.mul(r[a], r[b]);
        let mr = ops.pool.mul(m, rab);
        let x = ops.pool.mul(r[a], h[b]);
        let y = ops.pool.mul(r[b], h[a]);
        ops.pool
            .linear_combination([(-1.0, mr), (-1.0, x), (-1.0, y)], 0.0)
    };
    [
        diag(ops, 1, 2),
        diag(ops, 0, 2),
        diag(ops, 0, 1),
        off(ops, 0, 1),
        off(ops, 0, 2),
        off(ops, 1, 2),
    ]
}

/// R M Rᵀ for the joint rotation R = E Rz(q) and any 3×3 M (child axes → parent axes).
fn rotate_matrix(ops: &mut Ops<'_>, rot: &JointRotation, m: &[[ExprId; 3]; 3]) -> [[ExprId; 3]; 3] {
    // Columns of M rotated (R M), then rows (… Rᵀ), each a vector rotation.
    let cols: Vec<V3> = (0..3)
        .map(|j| rot.to_parent(ops, &[m[0][j], m[1][j], m[2][j]]))
        .collect();
    let rm: [[ExprId; 3]; 3] = [0, 1, 2].map(|i| [cols[0][i], cols[1][i], cols[2][i]]);
    let rows: Vec<V3> = (0..3).map(|i| rot.to_parent(ops, &rm[i])).collect();
    [0, 1, 2].map(|i| rows[i])
}

fn full_symmetric(s: &[ExprId; 6]) -> [[ExprId; 3]; 3] {
    [[s[0], s[3], s[4]], [s[3], s[1], s[5]], [s[4], s[5], s[2]]]
}

/// Rz I Rzᵀ of a symmetric I = (xx yy zz xy xz yz), in the closed form
/// xx' = xx + s²(yy − xx) − 2cs·xy, yy' = yy − s²(yy − xx) + 2cs·xy,
/// xy' = cs(xx − yy) + (1 − 2s²) xy, xz' = c xz − s yz, yz' = s xz + c yz, zz' = zz.
fn rotate_z_symmetric(pool: &mut ExprPool, i: &[ExprId; 6], c: ExprId, s: ExprId) -> [ExprId; 6] {
    let [xx, yy, zz, xy, xz, yz] = *i;
    let s2 = pool.powi(s, 2);
    let cs = pool.mul(c, s);
    let diff = pool.sub(yy, xx);
    let s2d = pool.mul(s2, diff);
    let csxy = pool.mul(cs, xy);
    let xx2 = pool.linear_combination([(1.0, xx), (1.0, s2d), (-2.0, csxy)], 0.0);
    let yy2 = pool.linear_combination([(1.0, yy), (-1.0, s2d), (2.0, csxy)], 0.0);
    let csd = pool.mul(cs, diff);
    let k = pool.linear_combination([(-2.0, s2)], 1.0);
    let kxy = pool.mul(k, xy);
    let xy2 = pool.linear_combination([(-1.0, csd), (1.0, kxy)], 0.0);
    let (cxz, syz) = (pool.mul(c, xz), pool.mul(s, yz));
    let (sxz, cyz) = (pool.mul(s, xz), pool.mul(c, yz));
    let xz2 = pool.sub(cxz, syz);
    let yz2 = pool.add(sxz, cyz);
    [xx2, yy2, zz, xy2, xz2, yz2]
}

/// E S Eᵀ of a symmetric S for a constant E (free for a signed permutation).
fn rotate_const_symmetric(pool: &mut ExprPool, e: &M3, s: &[ExprId; 6]) -> [ExprId; 6] {
    let full = full_symmetric(s);
    let entry = |pool: &mut ExprPool, a: usize, b: usize| {
        let mut terms = Vec::new();
        for (k, row) in full.iter().enumerate() {
            for (l, &v) in row.iter().enumerate() {
                let c = e[a][k] * e[b][l];
                if c != 0.0 {
                    terms.push((c, v));
                }
            }
        }
        pool.linear_combination(terms, 0.0)
    };
    [
        entry(pool, 0, 0),
        entry(pool, 1, 1),
        entry(pool, 2, 2),
        entry(pool, 0, 1),
        entry(pool, 0, 2),
        entry(pool, 1, 2),
    ]
}

/// The recursive form of a model's dynamics. `kinematics` gives the end effector and the
/// potential energy (as unexpanded products of the joint rotations), in the tail both forms
/// share (`finish` in `tail.rs`), which keeps every entry as built.
pub fn derive(pool: &mut ExprPool, model: &Model, kin: &Kinematics) -> Dynamics {
    let eq = equations(pool, model);
    let mut keep = |_: &mut ExprPool, d: ExprId| d;
    tail::finish(pool, model, kin, eq, &mut keep, |pool, eq, _, keep| {
        derivatives(pool, model.dof(), eq, keep)
    })
}

/// M by CRBA; G, C q̇, h and τ as passes of RNEA; q̈ by ABA; C = ½ ∂(C q̇)/∂q̇.
fn equations(pool: &mut ExprPool, model: &Model) -> Equations {
    let n = model.dof();
    let chain = Chain::new(pool, model);
    let zero = pool.zero();
    let zeros = vec![zero; n];
    let qd: Vec<ExprId> = (0..n).map(|k| pool.symbol(Symbol::qd(k))).collect();
    let qdd: Vec<ExprId> = (0..n).map(|k| pool.symbol(Symbol::qdd(k))).collect();

    let mass_matrix = chain.crba(pool, model);
    let gravity = chain.rnea(pool, &zeros, &zeros, model.gravity);
    let coriolis = chain.rnea(pool, &qd, &zeros, [0.0; 3]);
    let friction = tail::friction(pool, model, &qd);
    let coulomb = tail::coulomb(pool, model, &qd);
    let bias = chain.rnea(pool, &qd, &zeros, model.gravity);
    let nonlinear_effects: Vec<ExprId> = (0..n)
        .map(|i| pool.sum([bias[i], friction[i], coulomb[i]]))
        .collect();
    let rnea = chain.rnea(pool, &qd, &qdd, model.gravity);
    // τ − friction drives the articulated bodies.
    let tau_net: Vec<ExprId> = (0..n)
        .map(|i| {
            let t = pool.symbol(Symbol::tau(i));
            pool.linear_combination([(1.0, t), (-1.0, friction[i]), (-1.0, coulomb[i])], 0.0)
        })
        .collect();
    let armature: Vec<f64> = model.joints.iter().map(|j| j.armature).collect();
    let articulated = chain.aba(pool, &qd, &tau_net, &armature, model.gravity);
    // Rotor inertia reflected to the joint (armature) adds a_i q̈_i, as on M's diagonal.
    let inverse_dynamics: Vec<ExprId> = (0..n)
        .map(|i| {
            let arm = pool.scale(model.joints[i].armature, qdd[i]);
            pool.sum([rnea[i], friction[i], arm, coulomb[i]])
        })
        .collect();

    // C = ½ ∂(C q̇)/∂q̇: C q̇ is a quadratic form in q̇ whose coefficients are the Christoffel
    // symbols, symmetric in their last two indices, so this is the Christoffel C exactly.
    let coriolis_matrix: Vec<Vec<ExprId>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|k| {
                    let d = pool.diff(coriolis[i], Symbol::qd(k));
                    pool.scale(0.5, d)
                })
                .collect()
        })
        .collect();
    Equations {
        form: super::Form::Recursive,
        mass_matrix,
        coriolis_matrix,
        coriolis,
        gravity,
        friction,
        coulomb,
        nonlinear_effects,
        inverse_dynamics,
        potential_energy: None,
        articulated: Some(articulated),
    }
}

/// The recursive form's own derivatives: ∂(C q̇)/∂q̇ = 2 C (no differentiation), and the
/// inverse dynamics differentiated as a DAG.
fn derivatives(
    pool: &mut ExprPool,
    n: usize,
    eq: &Equations,
    keep: tail::Simplify<'_>,
) -> Derivatives {
    let coriolis_qd: Vec<Vec<ExprId>> = eq
        .coriolis_matrix
        .iter()
        .map(|row| row.iter().map(|&c| pool.scale(2.0, c)).collect())
        .collect();
    // Coulomb friction is left out of the derivatives (see `Dynamics::coulomb`).
    let smooth: Vec<ExprId> = (0..n)
        .map(|i| pool.sub(eq.inverse_dynamics[i], eq.coulomb[i]))
        .collect();
    Derivatives {
        coriolis_qd,
        inverse_dynamics_q: tail::jacobian(pool, &smooth, n, Symbol::q, keep),
        inverse_dynamics_qd: tail::jacobian(pool, &smooth, n, Symbol::qd, keep),
    }
}
