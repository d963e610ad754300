//! How lowering multiplies out products: a pair of factors already computed is reused, and
//! otherwise the pair that occurs in the most products of the function goes first. Counts
//! are of the program's multiplications; values against plain f64 arithmetic.

use arm_codegen::expr::{ExprPool, SignalKind, Symbol};
use arm_codegen::program::{lower, FailureKind, FunctionSpec, Inputs, OutputSpec};

fn spec(outputs: Vec<arm_codegen::expr::ExprId>) -> FunctionSpec {
    FunctionSpec {
        name: "f".into(),
        doc: String::new(),
        inputs: vec![SignalKind::Q],
        dof: 4,
        outputs: vec![OutputSpec::vector("f", outputs)],
        guards: Vec::new(),
        fallible: false,
        failure: FailureKind::SingularMassMatrix,
        variant: String::new(),
    }
}

/// As in an LDLᵀ factorisation: l_j = a_j / d and the terms l_i · l_j · d = a_i · a_j / d
/// (the pool flattens them to a_i·a_j·d⁻¹). Each term reuses l_j: one multiplication, not
/// the two of multiplying a_i·a_j first.
#[test]
fn a_computed_pair_is_reused() {
    let mut pool = ExprPool::new();
    let q: Vec<_> = (0..4).map(|k| pool.symbol(Symbol::q(k))).collect();
    let d = pool.add(q[3], q[0]);
    let l: Vec<_> = (0..3).map(|k| pool.div(q[k], d)).collect();
    let mut outputs = l.clone();
    for i in 0..3 {
        for j in 0..i {
            let t = pool.product([(l[i], 1), (l[j], 1), (d, 1)]);
            outputs.push(t);
        }
    }
    let p = lower(&pool, spec(outputs));
    let c = p.op_counts();
    // 1/d once, three l_j = a_j · (1/d), three terms of one multiplication each.
    assert_eq!((c.divs, c.muls), (1, 6), "{}", p.to_text());
    let x = [0.3, -1.1, 2.5, 0.7];
    let got = p
        .run(&Inputs {
            q: &x,
            ..Default::default()
        })
        .unwrap()
        .remove(0);
    let dd = x[3] + x[0];
    let mut want: Vec<f64> = (0..3).map(|k| x[k] / dd).collect();
    for i in 0..3 {
        for j in 0..i {
            want.push(x[i] * x[j] / dd);
        }
    }
    for (g, w) in got.iter().zip(&want) {
        assert!((g - w).abs() <= 1e-15 * w.abs().max(1.0), "{got:?} vs {want:?}");
    }
}

/// w_i · w_j · r for many i with the same (w_j, r): that pair occurs in the most products,
/// so it is computed once and each product costs one more multiplication.
#[test]
fn the_most_shared_pair_goes_first() {
    let mut pool = ExprPool::new();
    let q: Vec<_> = (0..4).map(|k| pool.symbol(Symbol::q(k))).collect();
    let r = pool.sin_q(3);
    let outputs: Vec<_> = (0..3)
        .map(|i| pool.product([(q[i], 1), (q[3], 1), (r, 1)]))
        .collect();
    let p = lower(&pool, spec(outputs));
    // q3 · sin q3 once, then three products: 4 (left to right in id order it would be 6
    // whenever q_i sorts before q3).
    assert_eq!(p.op_counts().muls, 4, "{}", p.to_text());
}
