//! Properties of the symbolic layer: simplification preserves value, the
//! derivative matches central finite differences.

use super::*;
use proptest::prelude::*;

/// A plain expression tree, evaluated directly in `f64`.
#[derive(Debug, Clone)]
enum T {
    X(usize),
    C(f64),
    Add(Box<T>, Box<T>),
    Sub(Box<T>, Box<T>),
    Mul(Box<T>, Box<T>),
    /// `a / (b^2 + 1)`: never divides by zero.
    Div(Box<T>, Box<T>),
    Pow(Box<T>, i32),
    Sin(Box<T>),
    Cos(Box<T>),
    Tanh(Box<T>),
    Atan(Box<T>),
    /// `sqrt(a^2 + 1)`
    Sqrt(Box<T>),
    /// `ln(a^2 + 1)`
    Ln(Box<T>),
    /// `exp(sin a)`
    Exp(Box<T>),
}

fn tree() -> impl Strategy<Value = T> {
    let leaf = prop_oneof![
        (0usize..3).prop_map(T::X),
        (-3.0f64..3.0).prop_map(T::C),
        Just(T::C(0.0)),
        Just(T::C(1.0)),
    ];
    leaf.prop_recursive(5, 40, 2, |inner| {
        prop_oneof![
            (inner.clone(), inner.clone()).prop_map(|(a, b)| T::Add(Box::new(a), Box::new(b))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| T::Sub(Box::new(a), Box::new(b))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| T::Mul(Box::new(a), Box::new(b))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| T::Div(Box::new(a), Box::new(b))),
            (inner.clone(), 0i32..4).prop_map(|(a, e)| T::Pow(Box::new(a), e)),
            inner.clone().prop_map(|a| T::Sin(Box::new(a))),
            inner.clone().prop_map(|a| T::Cos(Box::new(a))),
            inner.clone().prop_map(|a| T::Tanh(Box::new(a))),
            inner.clone().prop_map(|a| T::Atan(Box::new(a))),
            inner.clone().prop_map(|a| T::Sqrt(Box::new(a))),
            inner.clone().prop_map(|a| T::Ln(Box::new(a))),
            inner.prop_map(|a| T::Exp(Box::new(a))),
        ]
    })
}

fn direct(t: &T, x: &[f64; 3]) -> f64 {
    match t {
        T::X(i) => x[*i],
        T::C(c) => *c,
        T::Add(a, b) => direct(a, x) + direct(b, x),
        T::Sub(a, b) => direct(a, x) - direct(b, x),
        T::Mul(a, b) => direct(a, x) * direct(b, x),
        T::Div(a, b) => {
            let d = direct(b, x);
            direct(a, x) / (d * d + 1.0)
        }
        T::Pow(a, e) => direct(a, x).powi(*e),
        T::Sin(a) => direct(a, x).sin(),
        T::Cos(a) => direct(a, x).cos(),
        T::Tanh(a) => direct(a, x).tanh(),
        T::Atan(a) => direct(a, x).atan(),
        T::Sqrt(a) => {
            let v = direct(a, x);
            (v * v + 1.0).sqrt()
        }
        T::Ln(a) => {
            let v = direct(a, x);
            (v * v + 1.0).ln()
        }
        T::Exp(a) => direct(a, x).sin().exp(),
    }
}

fn build(a: &mut Arena, t: &T) -> Id {
    match t {
        T::X(i) => a.var(Var::Free(*i)),
        T::C(c) => a.num(*c),
        T::Add(p, q) => {
            let (p, q) = (build(a, p), build(a, q));
            a.add(&[p, q])
        }
        T::Sub(p, q) => {
            let (p, q) = (build(a, p), build(a, q));
            a.sub(p, q)
        }
        T::Mul(p, q) => {
            let (p, q) = (build(a, p), build(a, q));
            a.mul(&[p, q])
        }
        T::Div(p, q) => {
            let (p, q) = (build(a, p), build(a, q));
            let q2 = a.pow(q, 2);
            let one = a.num(1.0);
            let d = a.add(&[q2, one]);
            a.div(p, d)
        }
        T::Pow(p, e) => {
            let p = build(a, p);
            a.pow(p, *e)
        }
        T::Sin(p) => {
            let p = build(a, p);
            a.func(Func::Sin, p)
        }
        T::Cos(p) => {
            let p = build(a, p);
            a.func(Func::Cos, p)
        }
        T::Tanh(p) => {
            let p = build(a, p);
            a.func(Func::Tanh, p)
        }
        T::Atan(p) => {
            let p = build(a, p);
            a.func(Func::Atan, p)
        }
        T::Sqrt(p) | T::Ln(p) => {
            let p = build(a, p);
            let p2 = a.pow(p, 2);
            let one = a.num(1.0);
            let s = a.add(&[p2, one]);
            let f = if matches!(t, T::Sqrt(_)) {
                Func::Sqrt
            } else {
                Func::Ln
            };
            a.func(f, s)
        }
        T::Exp(p) => {
            let p = build(a, p);
            let s = a.func(Func::Sin, p);
            a.func(Func::Exp, s)
        }
    }
}

fn env(x: [f64; 3]) -> impl Fn(Var) -> f64 {
    move |v| match v {
        Var::Free(i) => x[i],
        _ => f64::NAN,
    }
}

fn point() -> impl Strategy<Value = [f64; 3]> {
    [-1.5f64..1.5, -1.5f64..1.5, -1.5f64..1.5]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn simplification_preserves_value(t in tree(), x in point()) {
        let mut a = Arena::new();
        let id = build(&mut a, &t);
        let want = direct(&t, &x);
        let got = eval(&a, id, &env(x));
        prop_assume!(want.is_finite() && want.abs() < 1e6);
        let tol = 1e-9 * (1.0 + want.abs());
        prop_assert!((got - want).abs() <= tol, "got {got}, want {want}, tree {t:?}");
    }

    #[test]
    fn derivative_matches_central_differences(t in tree(), x in point(), k in 0usize..3) {
        let mut a = Arena::new();
        let id = build(&mut a, &t);
        let d = a.diff(id, Var::Free(k));
        let got = eval(&a, d, &env(x));
        let h = 1e-5;
        let mut xp = x;
        xp[k] += h;
        let mut xm = x;
        xm[k] -= h;
        let fp = direct(&t, &xp);
        let fm = direct(&t, &xm);
        let f0 = direct(&t, &x);
        prop_assume!(fp.is_finite() && fm.is_finite() && f0.abs() < 1e4);
        let fd = (fp - fm) / (2.0 * h);
        prop_assume!(fd.abs() < 1e4);
        // Central differences: truncation O(h^2 f'''), rounding O(eps f / h).
        let tol = 1e-5 * (1.0 + f0.abs() + fd.abs());
        prop_assert!((got - fd).abs() <= tol, "got {got}, fd {fd}, tree {t:?}");
    }
}

#[test]
fn like_terms_and_powers_combine() {
    let mut a = Arena::new();
    let x = a.var(Var::Free(0));
    let y = a.var(Var::Free(1));
    let two = a.num(2.0);
    let x2 = a.mul(&[two, x]);
    let s = a.add(&[x, x2]);
    let three = a.num(3.0);
    assert_eq!(s, a.mul(&[three, x]));
    let xx = a.mul(&[x, x]);
    assert_eq!(xx, a.pow(x, 2));
    assert_eq!(a.div(x, x), a.num(1.0));
    let xy = a.mul(&[x, y]);
    let yx = a.mul(&[y, x]);
    assert_eq!(xy, yx);
    let z = a.sub(xy, yx);
    assert!(a.is_zero(z));
}

#[test]
fn derivative_of_quadratic_spring_force() {
    // f = k d + a d^2 with d = z - b theta: df/dtheta = -b (k + 2 a d).
    let mut ar = Arena::new();
    let (z, th, k, aa, b) = (
        ar.var(Var::Free(0)),
        ar.var(Var::Free(1)),
        ar.var(Var::Free(2)),
        ar.var(Var::Free(3)),
        ar.var(Var::Free(4)),
    );
    let bth = ar.mul(&[b, th]);
    let d = ar.sub(z, bth);
    let kd = ar.mul(&[k, d]);
    let d2 = ar.pow(d, 2);
    let ad2 = ar.mul(&[aa, d2]);
    let f = ar.add(&[kd, ad2]);
    let df = ar.diff(f, Var::Free(1));
    let vals = [0.3, -0.2, 2.0, 5.0, 1.5];
    let got = eval(&ar, df, &|v| match v {
        Var::Free(i) => vals[i],
        _ => 0.0,
    });
    let dv = 0.3 - 1.5 * -0.2;
    let want = -1.5 * (2.0 + 2.0 * 5.0 * dv);
    assert!((got - want).abs() < 1e-12, "{got} vs {want}");
}

/// Tree variables 0 and 1 as parameters, 2 as a state: the evaluation
/// form then has parameter-only parts to group.
fn with_params(a: &mut Arena, id: Id) -> Id {
    let (p0, p1, q0) = (a.var(Var::P(0)), a.var(Var::P(1)), a.var(Var::Q(0)));
    a.substitute(id, &|v| match v {
        Var::Free(0) => Some(p0),
        Var::Free(1) => Some(p1),
        Var::Free(2) => Some(q0),
        _ => None,
    })
}

fn env_params(x: [f64; 3]) -> impl Fn(Var) -> f64 {
    move |v| match v {
        Var::P(i) => x[i],
        Var::Q(0) => x[2],
        _ => f64::NAN,
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn evaluation_form_preserves_value(t in tree(), u in tree(), x in point()) {
        let mut a = Arena::new();
        let id = build(&mut a, &t);
        let id = with_params(&mut a, id);
        // A second root sharing nodes with the first.
        let other = build(&mut a, &u);
        let other = with_params(&mut a, other);
        let both = a.add(&[id, other]);
        let want = [eval(&a, id, &env_params(x)), eval(&a, both, &env_params(x))];
        let mut ev = EvalForm::new(&a, &[id, both]);
        let got = [ev.rewrite(&mut a, id), ev.rewrite(&mut a, both)]
            .map(|r| eval(&a, r, &env_params(x)));
        for k in 0..2 {
            prop_assume!(want[k].is_finite() && want[k].abs() < 1e6);
            let tol = 1e-9 * (1.0 + want[k].abs());
            prop_assert!((got[k] - want[k]).abs() <= tol, "root {k}: got {}, want {}, trees {t:?} {u:?}", got[k], want[k]);
        }
    }
}

/// Builds `sum_i c_i * prod(factors_i)` canonically.
fn poly(a: &mut Arena, terms: &[(f64, &[Id])]) -> Id {
    let ts: Vec<Id> = terms
        .iter()
        .map(|(c, fs)| {
            let mut v = vec![a.num(*c)];
            v.extend_from_slice(fs);
            a.mul(&v)
        })
        .collect();
    a.add(&ts)
}

#[test]
fn evaluation_form_takes_out_common_state_factors() {
    // k d + a d^2 + b d^3 (a cubic spring): Horner, d (k + d (a + b d)),
    // five operations against eight (d^3 costs two).
    let mut ar = Arena::new();
    let (k, q, b) = (ar.var(Var::P(0)), ar.var(Var::P(1)), ar.var(Var::P(2)));
    let d = ar.var(Var::Q(0));
    let (d2, d3) = (ar.pow(d, 2), ar.pow(d, 3));
    let f = poly(&mut ar, &[(1.0, &[k, d]), (1.0, &[q, d2]), (1.0, &[b, d3])]);
    assert_eq!(state_op_count(&ar, &[f]), 1 + 2 + 3 + 2);
    let r = EvalForm::new(&ar, &[f]).rewrite(&mut ar, f);
    assert_eq!(state_op_count(&ar, &[r]), 5);
}

#[test]
fn evaluation_form_shares_coefficients_of_symmetric_terms() {
    // Roll moment of a left and a right spring force f_l, f_r (shared,
    // used elsewhere too) on the lever b, over J:
    // (2 b f_l - 2 b f_r) / J -> (2 b / J) (f_l - f_r): two operations.
    let mut ar = Arena::new();
    let (b, jx, k) = (ar.var(Var::P(0)), ar.var(Var::P(1)), ar.var(Var::P(2)));
    let (z, th) = (ar.var(Var::Q(0)), ar.var(Var::Q(1)));
    let bth = ar.mul(&[b, th]);
    let dl = ar.sub(z, bth);
    let dr = ar.add(&[z, bth]);
    let fl = ar.mul(&[k, dl]);
    let fr = ar.mul(&[k, dr]);
    let fl = ar.func(Func::Tanh, fl);
    let fr = ar.func(Func::Tanh, fr);
    let m = poly(&mut ar, &[(2.0, &[b, fl]), (-2.0, &[b, fr])]);
    let roll = ar.div(m, jx);
    let bounce = ar.add(&[fl, fr]);
    let before = state_op_count(&ar, &[roll, bounce]);
    let mut ev = EvalForm::new(&ar, &[roll, bounce]);
    let r = [ev.rewrite(&mut ar, roll), ev.rewrite(&mut ar, bounce)];
    // Deflections at most 2 + 2, forces 2 + 2, bounce 1, roll 2 (one
    // subtraction, one multiplication by the hoisted 2 b / J).
    let after = state_op_count(&ar, &r);
    assert!(after <= 11, "{after}");
    assert!(before > after + 1, "{before} vs {after}");
    let vals = |v: Var| match v {
        Var::P(i) => [1.1, 1.1e5, 3.0][i],
        Var::Q(i) => [0.01, -0.002][i],
        _ => f64::NAN,
    };
    let (want, got) = (eval(&ar, roll, &vals), eval(&ar, r[0], &vals));
    assert!((got - want).abs() <= 1e-15 * want.abs(), "{got} vs {want}");
}
