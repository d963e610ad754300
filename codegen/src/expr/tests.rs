use super::*;

fn env(q: &[f64], qd: &[f64]) -> impl Fn(Symbol) -> f64 {
    let (q, qd) = (q.to_vec(), qd.to_vec());
    move |s: Symbol| match s.kind {
        SignalKind::Q => q[s.index as usize],
        SignalKind::Qd => qd[s.index as usize],
        _ => 0.0,
    }
}

#[test]
fn equal_expressions_share_one_id() {
    let mut p = ExprPool::new();
    let x = p.symbol(Symbol::q(0));
    let y = p.symbol(Symbol::qd(0));
    let a = p.add(x, y);
    let b = p.add(y, x);
    assert_eq!(a, b);
    let xy = p.mul(x, y);
    let yx = p.mul(y, x);
    assert_eq!(xy, yx);
    // 2x + 3x = 5x, x·x = x², x/x = 1
    let two_x = p.scale(2.0, x);
    let three_x = p.scale(3.0, x);
    let five_x = p.add(two_x, three_x);
    assert_eq!(five_x, p.scale(5.0, x));
    let xx = p.mul(x, x);
    assert_eq!(xx, p.powi(x, 2));
    let one = p.div(x, x);
    assert_eq!(p.as_const(one), Some(1.0));
    let zero = p.sub(a, b);
    assert!(p.is_zero(zero));
}

#[test]
fn constants_fold_and_coefficients_hoist() {
    let mut p = ExprPool::new();
    let x = p.symbol(Symbol::q(0));
    let two = p.constant(2.0);
    let three = p.constant(3.0);
    let six = p.mul(two, three);
    assert_eq!(p.as_const(six), Some(6.0));
    // (2x)·(3y) = 6·(x·y)
    let y = p.symbol(Symbol::qd(0));
    let tx = p.mul(two, x);
    let ty = p.mul(three, y);
    let prod = p.mul(tx, ty);
    let xy = p.mul(x, y);
    assert_eq!(prod, p.scale(6.0, xy));
}

#[test]
fn trig_atoms_differentiate_and_reduce() {
    let mut p = ExprPool::new();
    let mut n = Normalizer::new();
    let s = p.sin_q(0);
    let c = p.cos_q(0);
    assert_eq!(p.diff(s, Symbol::q(0)), c);
    let ds = p.diff(c, Symbol::q(0));
    assert_eq!(ds, p.neg(s));
    let unrelated = p.diff(s, Symbol::q(1));
    assert!(p.is_zero(unrelated));
    // s² + c² normalises to 1
    let s2 = p.powi(s, 2);
    let c2 = p.powi(c, 2);
    let sum = p.add(s2, c2);
    let one = n.normalize(&mut p, sum);
    assert_eq!(p.as_const(one), Some(1.0));
    // (s+c)² = 1 + 2sc
    let spc = p.add(s, c);
    let sq = p.powi(spc, 2);
    let got = n.normalize(&mut p, sq);
    let sc = p.mul(s, c);
    let want = p.linear_combination([(2.0, sc)], 1.0);
    assert_eq!(got, want);
}

#[test]
fn derivative_matches_central_difference() {
    let mut p = ExprPool::new();
    let q0 = p.symbol(Symbol::q(0));
    let s0 = p.sin_q(0);
    let c1 = p.cos_q(1);
    let qd = p.symbol(Symbol::qd(1));
    // e = q0² · s0 · c1 / (2 + c1) + sqrt(1 + qd²)
    let q2 = p.powi(q0, 2);
    let den = p.linear_combination([(1.0, c1)], 2.0);
    let num = p.product([(q2, 1), (s0, 1), (c1, 1), (den, -1)]);
    let qd2 = p.powi(qd, 2);
    let inside = p.linear_combination([(1.0, qd2)], 1.0);
    let root = p.call(Func::Sqrt, &[inside]);
    let e = p.add(num, root);
    let q = [0.7, -0.4];
    let v = [0.0, 1.3];
    for x in [Symbol::q(0), Symbol::q(1), Symbol::qd(1)] {
        let d = p.diff(e, x);
        let h = 1e-6;
        let shifted = |delta: f64| {
            let mut qq = q;
            let mut vv = v;
            match x.kind {
                SignalKind::Q => qq[x.index as usize] += delta,
                _ => vv[x.index as usize] += delta,
            }
            p.eval(e, &env(&qq, &vv))
        };
        let fd = (shifted(h) - shifted(-h)) / (2.0 * h);
        let exact = p.eval(d, &env(&q, &v));
        assert!(
            (fd - exact).abs() < 1e-8 * (1.0 + exact.abs()),
            "{x:?}: {fd} vs {exact}"
        );
    }
}

#[test]
fn normal_form_keeps_value() {
    let mut p = ExprPool::new();
    let mut n = Normalizer::new();
    let s = [p.sin_q(0), p.sin_q(1)];
    let c = [p.cos_q(0), p.cos_q(1)];
    // cos(a+b)² built from products, plus sin(a)³
    let cc = p.mul(c[0], c[1]);
    let ss = p.mul(s[0], s[1]);
    let cab = p.sub(cc, ss);
    let sq = p.powi(cab, 2);
    let s3 = p.powi(s[0], 3);
    let e = p.add(sq, s3);
    let ne = n.normalize(&mut p, e);
    for (a, b) in [(0.3, 1.1), (-2.0, 0.4), (3.0, -1.7)] {
        let f = env(&[a, b], &[]);
        let want = (a + b).cos().powi(2) + a.sin().powi(3);
        assert!((p.eval(ne, &f) - want).abs() < 1e-14);
    }
    // the normal form has no sine squared
    let text = p.to_text(ne);
    assert!(
        !text.contains("sin(q1)^2") && !text.contains("sin(q1)^3"),
        "{text}"
    );
}

#[test]
fn substitution_replaces_symbols_and_atoms() {
    let mut p = ExprPool::new();
    let s = p.sin_q(0);
    let qd = p.symbol(Symbol::qd(0));
    let e = p.mul(s, qd);
    let half = p.constant(0.5);
    let two = p.constant(2.0);
    let r = p.substitute(e, &[(Symbol::q(0), half), (Symbol::qd(0), two)]);
    assert_eq!(p.as_const(r), Some(2.0 * 0.5f64.sin()));
}

#[test]
fn printer_is_readable() {
    let mut p = ExprPool::new();
    let s = p.sin_q(0);
    let qd = p.symbol(Symbol::qd(1));
    let qd2 = p.powi(qd, 2);
    let a = p.scale(0.5, qd2);
    let b = p.scale(-9.81, s);
    let e = p.add(a, b);
    assert_eq!(p.to_text(e), "-9.81*sin(q1) + 0.5*qd2^2");
}

#[test]
fn addition_theorems_contract_to_angle_sums() {
    let mut p = ExprPool::new();
    let mut n = Normalizer::new();
    let (s0, c0, s1, c1) = (p.sin_q(0), p.cos_q(0), p.sin_q(1), p.cos_q(1));
    // c0 c1 − s0 s1 = cos(q1 + q2)
    let cc = p.mul(c0, c1);
    let ss = p.mul(s0, s1);
    let e = p.sub(cc, ss);
    let got = n.normalize(&mut p, e);
    assert_eq!(got, p.cos_angle(Angle::joint(0).plus(Angle::joint(1))));
    // s0 c1 + c0 s1 = sin(q1 + q2)
    let sc = p.mul(s0, c1);
    let cs = p.mul(c0, s1);
    let e = p.add(sc, cs);
    let got = n.normalize(&mut p, e);
    let both = Angle::joint(0).plus(Angle::joint(1));
    assert_eq!(got, p.sin_angle(both));
    // cos(q1) cos(q1 + q2) + sin(q1) sin(q1 + q2) = cos(q2), scaled and with a rest factor
    let (s01, c01) = (p.sin_angle(both), p.cos_angle(both));
    let qd = p.symbol(Symbol::qd(0));
    let a = p.product([(c0, 1), (c01, 1), (qd, 1)]);
    let b = p.product([(s0, 1), (s01, 1), (qd, 1)]);
    let e = p.linear_combination([(0.3, a), (0.3, b)], 0.0);
    let got = n.normalize(&mut p, e);
    let want = p.mul(c1, qd);
    assert_eq!(got, p.scale(0.3, want));
    // the contracted forms keep their values
    for (x, y) in [(0.3, 1.1), (-2.0, 0.4)] {
        let f = env(&[x, y], &[0.7]);
        assert!((p.eval(got, &f) - 0.3 * y.cos() * 0.7).abs() < 1e-15);
    }
}

#[test]
fn angle_sum_atoms_differentiate_in_every_summand() {
    let mut p = ExprPool::new();
    let both = Angle::joint(0).plus(Angle::joint(2));
    let s = p.sin_angle(both);
    let c = p.cos_angle(both);
    assert_eq!(p.diff(s, Symbol::q(0)), c);
    assert_eq!(p.diff(s, Symbol::q(2)), c);
    let d1 = p.diff(s, Symbol::q(1));
    assert!(p.is_zero(d1));
    assert_eq!(p.to_text(c), "cos(q1 + q3)");
}
