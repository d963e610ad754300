//! Constructors that keep every node in canonical form (see [`Node`]).

use super::{Angle, ExprId, ExprPool, Func, Node, Real, Symbol};

impl ExprPool {
    /// A constant.
    pub fn constant(&mut self, value: f64) -> ExprId {
        self.intern(Node::Const(Real::new(value)))
    }

    /// The constant 0.
    pub fn zero(&mut self) -> ExprId {
        self.constant(0.0)
    }

    /// The constant 1.
    pub fn one(&mut self) -> ExprId {
        self.constant(1.0)
    }

    /// A free variable.
    pub fn symbol(&mut self, symbol: Symbol) -> ExprId {
        self.intern(Node::Symbol(symbol))
    }

    /// sin(q_joint), the trig atom of a revolute joint.
    pub fn sin_q(&mut self, joint: usize) -> ExprId {
        self.intern(Node::Sin(Angle::joint(joint)))
    }

    /// cos(q_joint), the trig atom of a revolute joint.
    pub fn cos_q(&mut self, joint: usize) -> ExprId {
        self.intern(Node::Cos(Angle::joint(joint)))
    }

    /// sin of a sum of joint angles.
    pub fn sin_angle(&mut self, angle: Angle) -> ExprId {
        self.intern(Node::Sin(angle))
    }

    /// cos of a sum of joint angles.
    pub fn cos_angle(&mut self, angle: Angle) -> ExprId {
        self.intern(Node::Cos(angle))
    }

    /// A library call. sin/cos of a bare joint angle become the trig atoms; calls on
    /// constants are folded.
    pub fn call(&mut self, func: Func, args: &[ExprId]) -> ExprId {
        if let [a] = args {
            if let Node::Symbol(s) = *self.node(*a) {
                if s.kind == super::SignalKind::Q {
                    match func {
                        Func::Sin => return self.sin_q(s.index as usize),
                        Func::Cos => return self.cos_q(s.index as usize),
                        _ => {}
                    }
                }
            }
        }
        let values: Option<Vec<f64>> = args.iter().map(|&a| self.as_const(a)).collect();
        if let Some(v) = values {
            let folded = match func {
                Func::Sin => v[0].sin(),
                Func::Cos => v[0].cos(),
                Func::Sqrt => v[0].sqrt(),
                Func::Atan2 => v[0].atan2(v[1]),
                Func::Acos => v[0].acos(),
                Func::Tanh => v[0].tanh(),
            };
            if folded.is_finite() {
                return self.constant(folded);
            }
        }
        self.intern(Node::Call(func, args.into()))
    }

    /// `e` as one shared term ([`Node::Share`]) when it is a sum of several terms; other
    /// nodes are returned as they are (nothing flattens them).
    pub fn share(&mut self, e: ExprId) -> ExprId {
        match self.node(e) {
            Node::Sum { terms, constant } if terms.len() > 1 || constant.get() != 0.0 => {
                self.intern(Node::Share(e))
            }
            _ => e,
        }
    }

    /// `constant + Σ coefficient · term`, flattened and canonicalised.
    pub fn linear_combination(
        &mut self,
        terms: impl IntoIterator<Item = (f64, ExprId)>,
        constant: f64,
    ) -> ExprId {
        let mut constant = constant;
        let mut flat = std::mem::take(&mut self.scratch_terms);
        flat.clear();
        for (c, id) in terms {
            if c == 0.0 {
                continue;
            }
            match self.node(id) {
                Node::Const(v) => constant += c * v.get(),
                Node::Sum { terms, constant: k } => {
                    constant += c * k.get();
                    flat.extend(terms.iter().map(|&(ci, ti)| (c * ci.get(), ti)));
                }
                _ => flat.push((c, id)),
            }
        }
        // Stable sort by id, then merge equal terms in that order: deterministic.
        flat.sort_by_key(|&(_, id)| id);
        let mut merged = std::mem::take(&mut self.scratch_sum);
        merged.clear();
        let mut i = 0;
        while i < flat.len() {
            let id = flat[i].1;
            let mut c = 0.0;
            while i < flat.len() && flat[i].1 == id {
                c += flat[i].0;
                i += 1;
            }
            if c != 0.0 {
                merged.push((Real::new(c), id));
            }
        }
        let out = match merged.as_slice() {
            [] => self.constant(constant),
            [(c, id)] if c.get() == 1.0 && constant == 0.0 => *id,
            _ => self.intern_sum(&merged, Real::new(constant)),
        };
        self.scratch_terms = flat;
        self.scratch_sum = merged;
        out
    }

    /// `a + b`.
    pub fn add(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.linear_combination([(1.0, a), (1.0, b)], 0.0)
    }

    /// `a − b`.
    pub fn sub(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.linear_combination([(1.0, a), (-1.0, b)], 0.0)
    }

    /// `−a`.
    pub fn neg(&mut self, a: ExprId) -> ExprId {
        self.linear_combination([(-1.0, a)], 0.0)
    }

    /// `c · a` for a number `c`.
    pub fn scale(&mut self, c: f64, a: ExprId) -> ExprId {
        self.linear_combination([(c, a)], 0.0)
    }

    /// The sum of many expressions.
    pub fn sum(&mut self, items: impl IntoIterator<Item = ExprId>) -> ExprId {
        let terms: Vec<(f64, ExprId)> = items.into_iter().map(|id| (1.0, id)).collect();
        self.linear_combination(terms, 0.0)
    }

    /// `Π base ^ exponent`, flattened and canonicalised; a numeric factor ends up as the
    /// coefficient of a single-term sum.
    pub fn product(&mut self, factors: impl IntoIterator<Item = (ExprId, i32)>) -> ExprId {
        let mut coefficient = 1.0;
        let mut flat = std::mem::take(&mut self.scratch_factors);
        flat.clear();
        for (id, e) in factors {
            if e == 0 {
                continue;
            }
            match self.node(id) {
                Node::Const(v) => coefficient *= v.get().powi(e),
                Node::Product(fs) => flat.extend(fs.iter().map(|&(b, be)| (b, be * e))),
                Node::Sum { terms, constant } if terms.len() == 1 && constant.get() == 0.0 => {
                    let (c, t) = terms[0];
                    coefficient *= c.get().powi(e);
                    match self.node(t) {
                        Node::Product(fs) => flat.extend(fs.iter().map(|&(b, be)| (b, be * e))),
                        _ => flat.push((t, e)),
                    }
                }
                _ => flat.push((id, e)),
            }
        }
        if coefficient == 0.0 {
            self.scratch_factors = flat;
            return self.zero();
        }
        // Sort by id and merge equal bases in place.
        flat.sort_by_key(|&(id, _)| id);
        let mut len = 0;
        for i in 0..flat.len() {
            if len > 0 && flat[len - 1].0 == flat[i].0 {
                flat[len - 1].1 += flat[i].1;
            } else {
                flat[len] = flat[i];
                len += 1;
            }
        }
        flat.truncate(len);
        flat.retain(|&(_, e)| e != 0);
        let term = match flat.as_slice() {
            [] => None,
            [(id, 1)] => Some(*id),
            _ => Some(self.intern_product(&flat)),
        };
        self.scratch_factors = flat;
        match term {
            None => self.constant(coefficient),
            Some(t) => self.scale(coefficient, t),
        }
    }

    /// `a · b`.
    pub fn mul(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.product([(a, 1), (b, 1)])
    }

    /// `a / b`.
    pub fn div(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.product([(a, 1), (b, -1)])
    }

    /// `a ^ n` for an integer `n`.
    pub fn powi(&mut self, a: ExprId, n: i32) -> ExprId {
        self.product([(a, n)])
    }

    /// `Σ a_i · b_i`.
    pub fn dot(&mut self, a: &[ExprId], b: &[ExprId]) -> ExprId {
        let products: Vec<ExprId> = a.iter().zip(b).map(|(&x, &y)| self.mul(x, y)).collect();
        self.sum(products)
    }
}
