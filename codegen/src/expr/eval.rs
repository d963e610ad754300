//! Direct f64 evaluation of the DAG (the reference the lowered program is checked against).

use super::{ExprId, ExprPool, Node, Symbol};

impl ExprPool {
    /// Evaluates several roots at once; `value_of` gives every free variable (q for the atoms).
    pub fn eval_many(&self, roots: &[ExprId], value_of: &dyn Fn(Symbol) -> f64) -> Vec<f64> {
        let order = self.reachable(roots);
        let mut values = vec![0.0; self.len()];
        for id in order {
            values[id.index()] = match self.node(id) {
                Node::Const(v) => v.get(),
                Node::Symbol(s) => value_of(*s),
                Node::Sin(a) => a.value(|k| value_of(Symbol::q(k))).sin(),
                Node::Cos(a) => a.value(|k| value_of(Symbol::q(k))).cos(),
                Node::Sum { terms, constant } => {
                    terms.iter().fold(constant.get(), |acc, &(c, t)| {
                        acc + c.get() * values[t.index()]
                    })
                }
                Node::Product(factors) => factors
                    .iter()
                    .fold(1.0, |acc, &(b, e)| acc * values[b.index()].powi(e)),
                Node::Share(x) => values[x.index()],
                Node::Call(func, args) => func.apply(|k| values[args[k].index()]),
            };
        }
        roots.iter().map(|r| values[r.index()]).collect()
    }

    /// Evaluates one expression.
    pub fn eval(&self, root: ExprId, value_of: &dyn Fn(Symbol) -> f64) -> f64 {
        self.eval_many(&[root], value_of)[0]
    }
}
