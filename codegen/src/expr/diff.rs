//! Symbolic differentiation, memoised per (node, variable).

use super::{ExprId, ExprPool, Func, Node, SignalKind, Symbol};

impl ExprPool {
    /// ∂e/∂x. Joint angles reach an expression through the trig atoms too:
    /// ∂sin(q_i)/∂q_i = cos(q_i), ∂cos(q_i)/∂q_i = −sin(q_i).
    ///
    /// The result is not normalised; pass it through a [`super::Normalizer`] when a
    /// canonical polynomial is wanted.
    pub fn diff(&mut self, e: ExprId, x: Symbol) -> ExprId {
        if let Some(&d) = self.derivatives.get(&(e, x)) {
            return d;
        }
        let d = self.diff_uncached(e, x);
        self.derivatives.insert((e, x), d);
        d
    }

    fn diff_uncached(&mut self, e: ExprId, x: Symbol) -> ExprId {
        match self.node(e).clone() {
            Node::Const(_) => self.zero(),
            Node::Symbol(s) => self.constant(if s == x { 1.0 } else { 0.0 }),
            Node::Sin(a) => {
                if x.kind == SignalKind::Q && a.contains(x.index as usize) {
                    self.cos_angle(a)
                } else {
                    self.zero()
                }
            }
            Node::Cos(a) => {
                if x.kind == SignalKind::Q && a.contains(x.index as usize) {
                    let s = self.sin_angle(a);
                    self.neg(s)
                } else {
                    self.zero()
                }
            }
            Node::Sum { terms, .. } => {
                let parts: Vec<(f64, ExprId)> = terms
                    .iter()
                    .map(|&(c, t)| (c.get(), self.diff(t, x)))
                    .collect();
                self.linear_combination(parts, 0.0)
            }
            Node::Product(factors) => {
                let mut parts = Vec::new();
                for (k, &(base, exp)) in factors.iter().enumerate() {
                    let db = self.diff(base, x);
                    if self.is_zero(db) {
                        continue;
                    }
                    let mut rest: Vec<(ExprId, i32)> = factors
                        .iter()
                        .enumerate()
                        .map(|(j, &(b, e))| if j == k { (b, e - 1) } else { (b, e) })
                        .collect();
                    rest.push((db, 1));
                    let term = self.product(rest);
                    parts.push((f64::from(exp), term));
                }
                self.linear_combination(parts, 0.0)
            }
            Node::Call(func, args) => self.diff_call(func, &args, x),
            Node::Share(inner) => {
                let d = self.diff(inner, x);
                self.share(d)
            }
        }
    }

    fn diff_call(&mut self, func: Func, args: &[ExprId], x: Symbol) -> ExprId {
        let a = args[0];
        let da = self.diff(a, x);
        match func {
            Func::Sin => {
                let c = self.call(Func::Cos, &[a]);
                self.mul(c, da)
            }
            Func::Cos => {
                let s = self.call(Func::Sin, &[a]);
                let p = self.mul(s, da);
                self.neg(p)
            }
            Func::Sqrt => {
                let r = self.call(Func::Sqrt, &[a]);
                let q = self.div(da, r);
                self.scale(0.5, q)
            }
            Func::Atan2 => {
                // d atan2(y, x) = (x dy − y dx) / (x² + y²)
                let (y, xx) = (args[0], args[1]);
                let dy = da;
                let dx = self.diff(xx, x);
                let num_a = self.mul(xx, dy);
                let num_b = self.mul(y, dx);
                let num = self.sub(num_a, num_b);
                let x2 = self.powi(xx, 2);
                let y2 = self.powi(y, 2);
                let den = self.add(x2, y2);
                self.div(num, den)
            }
            Func::Tanh => {
                // d tanh(a) = (1 − tanh² a) da
                let t = self.call(Func::Tanh, &[a]);
                let t2 = self.powi(t, 2);
                let sech2 = self.linear_combination([(-1.0, t2)], 1.0);
                self.mul(sech2, da)
            }
            Func::Acos => {
                // d acos(a) = −da / sqrt(1 − a²)
                let a2 = self.powi(a, 2);
                let one_minus = self.linear_combination([(-1.0, a2)], 1.0);
                let r = self.call(Func::Sqrt, &[one_minus]);
                let q = self.div(da, r);
                self.neg(q)
            }
        }
    }

    /// Replaces free variables by expressions (trig atoms of a substituted q_i become
    /// sin/cos calls of its replacement).
    pub fn substitute(&mut self, e: ExprId, map: &[(Symbol, ExprId)]) -> ExprId {
        self.substitute_many(&[e], map)[0]
    }

    /// [`ExprPool::substitute`] for many roots at once, sharing the work on common subgraphs.
    pub fn substitute_many(&mut self, roots: &[ExprId], map: &[(Symbol, ExprId)]) -> Vec<ExprId> {
        let order = self.reachable(roots);
        let mut done: Vec<Option<ExprId>> = vec![None; self.len()];
        let lookup = |s: Symbol| map.iter().find(|(k, _)| *k == s).map(|&(_, v)| v);
        for id in order {
            let new = match self.node(id).clone() {
                Node::Const(_) => id,
                Node::Symbol(s) => lookup(s).unwrap_or(id),
                Node::Sin(a) | Node::Cos(a)
                    if a.joints().any(|k| lookup(Symbol::q(k)).is_some()) =>
                {
                    let parts: Vec<ExprId> = a
                        .joints()
                        .map(|k| lookup(Symbol::q(k)).unwrap_or_else(|| self.symbol(Symbol::q(k))))
                        .collect();
                    let angle = self.sum(parts);
                    let func = if matches!(self.node(id), Node::Sin(_)) {
                        Func::Sin
                    } else {
                        Func::Cos
                    };
                    self.call(func, &[angle])
                }
                Node::Sin(_) | Node::Cos(_) => id,
                Node::Sum { terms, constant } => {
                    let t: Vec<(f64, ExprId)> = terms
                        .iter()
                        .map(|&(c, t)| (c.get(), done[t.index()].expect("child first")))
                        .collect();
                    self.linear_combination(t, constant.get())
                }
                Node::Product(factors) => {
                    let f: Vec<(ExprId, i32)> = factors
                        .iter()
                        .map(|&(b, e)| (done[b.index()].expect("child first"), e))
                        .collect();
                    self.product(f)
                }
                Node::Share(x) => {
                    let inner = done[x.index()].expect("child first");
                    self.share(inner)
                }
                Node::Call(func, args) => {
                    let a: Vec<ExprId> = args
                        .iter()
                        .map(|a| done[a.index()].expect("child first"))
                        .collect();
                    self.call(func, &a)
                }
            };
            if done.len() < self.len() {
                done.resize(self.len(), None);
            }
            done[id.index()] = Some(new);
        }
        roots
            .iter()
            .map(|r| done[r.index()].expect("root substituted"))
            .collect()
    }
}
