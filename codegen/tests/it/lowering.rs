//! How lowering multiplies out products: a pair of factors already computed is reused, and
//! otherwise the pair that occurs in the most products of the function goes first. Counts
//! are of the program's multiplications; values against plain f64 arithmetic.

use arm_codegen::expr::{ExprPool, SignalKind, Symbol};
use arm_codegen::program::{
    lower, refine, schedule, FunctionSpec, Inputs, Op, OutputSpec, Program, Temp,
};

fn spec(outputs: Vec<arm_codegen::expr::ExprId>) -> FunctionSpec {
    FunctionSpec::infallible(
        "f",
        "",
        vec![SignalKind::Q],
        4,
        vec![OutputSpec::vector("f", outputs)],
    )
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
        assert!(
            (g - w).abs() <= 1e-15 * w.abs().max(1.0),
            "{got:?} vs {want:?}"
        );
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

/// `a·x + b + a·y` spread over two sum nodes (the inner one shared, so the pool keeps it
/// apart): the program's sum tree is flattened and `a` pulled out, one multiplication.
#[test]
fn a_common_factor_across_nested_sums_is_pulled_out() {
    let mut pool = ExprPool::new();
    let q: Vec<_> = (0..4).map(|k| pool.symbol(Symbol::q(k))).collect();
    let a = pool.sin_q(0);
    let ax = pool.mul(a, q[1]);
    let inner = pool.add(ax, q[3]);
    let inner = pool.share(inner);
    let ay = pool.mul(a, q[2]);
    let e = pool.add(inner, ay);
    let mut p = lower(&pool, spec(vec![e]));
    refine(&mut p);
    let c = p.op_counts();
    assert_eq!((c.muls, c.adds), (1, 2), "{}", p.to_text());
    let x = [0.4, 1.5, -2.0, 0.25];
    let got = p
        .run(&Inputs {
            q: &x,
            ..Default::default()
        })
        .unwrap()[0][0];
    let want = x[0].sin() * x[1] + x[3] + x[0].sin() * x[2];
    assert!((got - want).abs() <= 1e-15, "{got} vs {want}");
}

/// In every function of every model in models/, no sum of the program has a factor common
/// to two of its product terms that could be pulled out, and no number multiplies a product
/// that already has a number (both cost a multiplication the rewrite saves).
#[test]
fn no_program_of_the_models_keeps_a_foldable_factor() {
    use arm_codegen::program::{Op, Temp};
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models");
    for name in [
        "pendulum.ron",
        "planar2.ron",
        "sofyan3dof.ron",
        "ur5.urdf",
        "panda.urdf",
    ] {
        let model = arm_codegen::model::Model::load(dir.join(name)).unwrap();
        let a = arm_codegen::analyze(model);
        for p in &a.functions.programs {
            let mut uses = vec![0usize; p.ops.len()];
            for op in &p.ops {
                op.for_each_operand(|t| uses[t.0 as usize] += 1);
            }
            for o in &p.outputs {
                for t in &o.values {
                    uses[t.0 as usize] += 1;
                }
            }
            let is_const = |t: Temp| matches!(p.ops[t.0 as usize], Op::Const(_));
            for op in &p.ops {
                if let Op::Mul(x, y) = op {
                    let (k, other) = if is_const(*x) { (*x, *y) } else { (*y, *x) };
                    if !is_const(k) || uses[other.0 as usize] != 1 {
                        continue;
                    }
                    if let Op::Mul(u, v) = p.ops[other.0 as usize] {
                        assert!(
                            !(is_const(u) || is_const(v)),
                            "{name} {}: a number times a product with a number",
                            p.name
                        );
                    }
                }
                // a·x ± a·y with both products used only here.
                if let Op::Add(x, y) | Op::Sub(x, y) = op {
                    let factors = |t: Temp| match p.ops[t.0 as usize] {
                        Op::Mul(u, v) if uses[t.0 as usize] == 1 => Some([u, v]),
                        _ => None,
                    };
                    if let (Some(f), Some(g)) = (factors(*x), factors(*y)) {
                        assert!(
                            !f.iter().any(|u| g.contains(u)),
                            "{name} {}: a common factor left in a sum: {op:?} = {:?} and {:?}",
                            p.name,
                            p.ops[x.0 as usize],
                            p.ops[y.0 as usize]
                        );
                    }
                }
            }
        }
    }
}

/// A sum of eight terms is added pairwise, not as a chain: three additions deep instead of
/// seven, with the same seven additions.
#[test]
fn a_long_sum_is_added_pairwise() {
    use arm_codegen::program::Op;
    let mut pool = ExprPool::new();
    let mut terms: Vec<_> = (0..4).map(|k| pool.cos_q(k)).collect();
    terms.extend((0..4).map(|k| pool.sin_q(k)));
    let e = pool.sum(terms.iter().copied());
    let mut p = lower(&pool, spec(vec![e]));
    refine(&mut p);
    let mut depth = vec![0usize; p.ops.len()];
    for (i, op) in p.ops.iter().enumerate() {
        depth[i] = match *op {
            Op::Add(a, b) | Op::Sub(a, b) => 1 + depth[a.0 as usize].max(depth[b.0 as usize]),
            _ => 0,
        };
    }
    let out = p.outputs[0].values[0].0 as usize;
    assert_eq!(p.op_counts().adds, 7, "{}", p.to_text());
    assert!(
        depth[out] <= 3,
        "additions {} deep:\n{}",
        depth[out],
        p.to_text()
    );
    let x = [0.3, -0.7, 1.9, 2.4];
    let got = p
        .run(&Inputs {
            q: &x,
            ..Default::default()
        })
        .unwrap()[0][0];
    let want: f64 = (0..4).map(|k| x[k].cos() + x[k].sin()).sum();
    assert!((got - want).abs() <= 1e-14, "{got} vs {want}");
}

/// The most values a program's order keeps live at once: a value is live from its op to its
/// last use (outputs to the end, where the emitters write them).
fn most_live(p: &Program) -> usize {
    let n = p.ops.len();
    let mut last = vec![0usize; n];
    for (i, op) in p.ops.iter().enumerate() {
        op.for_each_operand(|t| last[t.0 as usize] = last[t.0 as usize].max(i));
    }
    for o in &p.outputs {
        for v in &o.values {
            last[v.0 as usize] = n;
        }
    }
    let mut live = 0usize;
    let mut most = 0;
    let mut ending = vec![0usize; n + 1];
    for i in 0..n {
        if !matches!(p.ops[i], Op::Input(_) | Op::Const(_)) {
            live += 1;
            ending[last[i].max(i)] += 1;
        }
        most = most.max(live);
        live -= ending[i];
    }
    most
}

/// A valid order that is as bad as can be: level by level (every op after all ops of smaller
/// depth), as a lowering that meets nodes breadth first would give.
fn by_level(p: &Program) -> Program {
    let mut depth = vec![0usize; p.ops.len()];
    for (i, op) in p.ops.iter().enumerate() {
        op.for_each_operand(|t| depth[i] = depth[i].max(depth[t.0 as usize] + 1));
    }
    let mut order: Vec<usize> = (0..p.ops.len()).collect();
    order.sort_by_key(|&i| depth[i]);
    let mut new = vec![0u32; p.ops.len()];
    for (k, &i) in order.iter().enumerate() {
        new[i] = k as u32;
    }
    let m = |t: Temp| Temp(new[t.0 as usize]);
    let mut q = p.clone();
    q.ops = order.iter().map(|&i| p.ops[i].map_operands(m)).collect();
    for o in &mut q.outputs {
        o.values.iter_mut().for_each(|v| *v = m(*v));
    }
    for g in &mut q.guards {
        g.value = m(g.value);
    }
    q
}

/// Σ_k (q_k + q̇_k)·(q_k · q̇_k) put in level order, which computes all sixteen factors before
/// any product. Scheduled, each product follows its two factors and the running sum: at most
/// four values live, and the same bits.
#[test]
fn scheduling_computes_values_next_to_their_users() {
    let mut pool = ExprPool::new();
    let n = 8;
    let q: Vec<_> = (0..n).map(|k| pool.symbol(Symbol::q(k))).collect();
    let qd: Vec<_> = (0..n).map(|k| pool.symbol(Symbol::qd(k))).collect();
    let sums: Vec<_> = (0..n).map(|k| pool.add(q[k], qd[k])).collect();
    let prods: Vec<_> = (0..n).map(|k| pool.mul(q[k], qd[k])).collect();
    let terms: Vec<_> = (0..n).map(|k| pool.mul(sums[k], prods[k])).collect();
    let total = pool.sum(terms);
    let mut f = spec(vec![total]);
    f.inputs = vec![SignalKind::Q, SignalKind::Qd];
    f.dof = n;
    let mut p = by_level(&lower(&pool, f));
    let x: Vec<f64> = (0..n).map(|k| 0.37 * k as f64 - 1.1).collect();
    let v: Vec<f64> = (0..n).map(|k| 1.3 - 0.29 * k as f64).collect();
    let inputs = Inputs {
        q: &x,
        qd: &v,
        ..Default::default()
    };
    let before = p.run(&inputs).unwrap();
    let live_before = most_live(&p);
    let ops_before = p.op_counts();
    schedule(&mut p);
    assert!(
        live_before >= 2 * n,
        "lowering's order: {live_before} live\n{}",
        p.to_text()
    );
    assert!(
        most_live(&p) <= 4,
        "{} live after scheduling:\n{}",
        most_live(&p),
        p.to_text()
    );
    assert_eq!(p.op_counts(), ops_before);
    let after = p.run(&inputs).unwrap();
    let bits = |r: &Vec<Vec<f64>>| r.concat().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&before), bits(&after));
}

/// On the models' programs (scheduled by `analyze`): the guards are sorted by temporary, which
/// is how the emitters and the interpreter check them (each right after its value), and the
/// order is the schedule's, whatever order the program comes in: each program put in level
/// order (a valid order that computes values long before their users) and scheduled comes
/// back op for op. Level order moves most programs, so an unscheduled program fails here.
/// (Fewer values live is the schedule's aim, not a guarantee: the Panda's `coriolis` has
/// more live in depth-first order than in level order.)
#[test]
fn the_models_programs_are_scheduled() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models");
    let mut reordered = 0;
    for file in ["panda.urdf", "ur5.urdf", "sofyan3dof.ron"] {
        let model = arm_codegen::model::Model::load(root.join(file)).unwrap();
        let a = arm_codegen::analyze(model);
        for p in &a.functions.programs {
            assert!(
                p.guards.windows(2).all(|w| w[0].value <= w[1].value),
                "{file}: {}: guards out of order",
                p.name
            );
            let mut again = by_level(p);
            if again.ops != p.ops {
                reordered += 1;
            }
            schedule(&mut again);
            assert!(
                again.ops == p.ops
                    && again
                        .outputs
                        .iter()
                        .map(|o| &o.values)
                        .eq(p.outputs.iter().map(|o| &o.values))
                    && again
                        .guards
                        .iter()
                        .map(|g| g.value)
                        .eq(p.guards.iter().map(|g| g.value)),
                "{file}: {}: not in the schedule's order",
                p.name
            );
        }
    }
    assert!(reordered > 0, "level order left every program as it was");
}

/// `lower_functions` lowers extra functions as the controller's always were: one Horner
/// factorisation shared across the specs, then the final pass on each, in the order given.
#[test]
fn extra_functions_are_lowered_with_one_factorizer_and_refined() {
    use arm_codegen::program::{factor_and_lower, lower_functions, optimize::Factorizer};
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/planar2.ron");
    let model = arm_codegen::model::Model::load(path).unwrap();
    let specs = |d: &arm_codegen::mechanics::Derivation| {
        let n = d.dynamics.dof;
        let mut g = spec(d.dynamics.gravity.clone());
        g.dof = n;
        let mut v = spec(vec![d.dynamics.potential_energy]);
        v.name = "v".into();
        v.dof = n;
        vec![g, v]
    };
    let mut d = arm_codegen::mechanics::derive(&model);
    let extra = specs(&d);
    let got = lower_functions(&mut d, &extra);
    let mut d = arm_codegen::mechanics::derive(&model);
    let mut factorizer = Factorizer::new();
    let want: Vec<Program> = specs(&d)
        .into_iter()
        .map(|s| {
            let mut p = factor_and_lower(&mut d.pool, &mut factorizer, s);
            refine(&mut p);
            p
        })
        .collect();
    assert_eq!(got.len(), 2);
    for (g, w) in got.iter().zip(&want) {
        assert_eq!(g.to_text(), w.to_text());
    }
}
