//! Symbolic differentiation with memoization.

use super::{Arena, Func, Id, Node, Slot, Var};

pub(super) fn diff(a: &mut Arena, id: Id, v: Var) -> Id {
    if let Some(r) = a.diff_memo.get(&(id, v)) {
        return *r;
    }
    let r = match a.node(id).clone() {
        Node::Const(_) => a.num(0.0),
        Node::Var(Var::Ext(e, slot)) => ext_diff(a, e, slot, v),
        Node::Var(w) => a.num(if w == v { 1.0 } else { 0.0 }),
        Node::Add(ts) => {
            let ds: Vec<Id> = ts.iter().map(|&t| diff(a, t, v)).collect();
            a.add(&ds)
        }
        Node::Mul(fs) => {
            // Product rule: sum over factors of (d f_i) * prod_{j != i} f_j.
            let mut terms = Vec::new();
            for i in 0..fs.len() {
                let d = diff(a, fs[i], v);
                if a.is_zero(d) {
                    continue;
                }
                let mut prod: Vec<Id> = Vec::with_capacity(fs.len());
                prod.extend(
                    fs.iter()
                        .enumerate()
                        .filter(|(j, _)| *j != i)
                        .map(|(_, f)| *f),
                );
                prod.push(d);
                terms.push(a.mul(&prod));
            }
            a.add(&terms)
        }
        Node::Pow(b, e) => {
            let db = diff(a, b, v);
            if a.is_zero(db) {
                a.num(0.0)
            } else {
                let k = a.num(f64::from(e));
                let p = a.pow(b, e - 1);
                a.mul(&[k, p, db])
            }
        }
        Node::PowF(b, e) => {
            // d(b^e) = b^e (e' ln b + e b' / b)
            let db = diff(a, b, v);
            let de = diff(a, e, v);
            let mut inner = Vec::new();
            if !a.is_zero(de) {
                let lnb = a.func(Func::Ln, b);
                inner.push(a.mul(&[de, lnb]));
            }
            if !a.is_zero(db) {
                let q = a.div(db, b);
                inner.push(a.mul(&[e, q]));
            }
            let s = a.add(&inner);
            a.mul(&[id, s])
        }
        Node::Func(f, x) => {
            let dx = diff(a, x, v);
            if a.is_zero(dx) {
                a.num(0.0)
            } else {
                let outer = match f {
                    Func::Sin => a.func(Func::Cos, x),
                    Func::Cos => {
                        let s = a.func(Func::Sin, x);
                        a.neg(s)
                    }
                    Func::Tan => {
                        // 1 + tan^2
                        let one = a.num(1.0);
                        let t2 = a.pow(id, 2);
                        a.add(&[one, t2])
                    }
                    Func::Sqrt => {
                        let half = a.num(0.5);
                        let inv = a.pow(id, -1);
                        a.mul(&[half, inv])
                    }
                    Func::Exp => id,
                    Func::Ln => a.pow(x, -1),
                    Func::Abs => a.func(Func::Signum, x),
                    Func::Tanh => {
                        let one = a.num(1.0);
                        let t2 = a.pow(id, 2);
                        let nt2 = a.neg(t2);
                        a.add(&[one, nt2])
                    }
                    Func::Atan => {
                        let one = a.num(1.0);
                        let x2 = a.pow(x, 2);
                        let s = a.add(&[one, x2]);
                        a.pow(s, -1)
                    }
                    Func::Signum => a.num(0.0),
                };
                a.mul(&[outer, dx])
            }
        }
    };
    a.diff_memo.insert((id, v), r);
    r
}

/// Chain rule through a stateful element: `f(s, d, v)` and `g_k(s, d, v)`
/// with `d`, `v` nodes of the graph and `s` a block of state variables.
fn ext_diff(a: &mut Arena, e: usize, slot: Slot, v: Var) -> Id {
    let Some(info) = a.ext.get(e).copied() else {
        return a.num(0.0);
    };
    let (pd, pv, ps): (Slot, Slot, Box<dyn Fn(usize) -> Slot>) = match slot {
        Slot::F => (Slot::Fd, Slot::Fv, Box::new(Slot::Fs)),
        Slot::R(k) => (Slot::Rd(k), Slot::Rv(k), Box::new(move |j| Slot::Rs(k, j))),
        _ => {
            a.opaque_second_order = true;
            return a.num(0.0);
        }
    };
    let mut terms = Vec::new();
    let dd = diff(a, info.d, v);
    if !a.is_zero(dd) {
        let p = a.var(Var::Ext(e, pd));
        terms.push(a.mul(&[p, dd]));
    }
    let dv = diff(a, info.v, v);
    if !a.is_zero(dv) {
        let p = a.var(Var::Ext(e, pv));
        terms.push(a.mul(&[p, dv]));
    }
    if let Var::S(j) = v {
        if j >= info.s0 && j < info.s0 + info.ns {
            terms.push(a.var(Var::Ext(e, ps(j - info.s0))));
        }
    }
    a.add(&terms)
}
