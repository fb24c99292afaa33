//! Numeric evaluation of a node (compile-time checks and tests).

use super::{Arena, Id, Node, Var};

/// Evaluates `id` with variable values from `env`.
pub fn eval(a: &Arena, id: Id, env: &dyn Fn(Var) -> f64) -> f64 {
    let order = a.reachable(&[id]);
    let mut val = vec![0.0; a.len()];
    for n in order {
        let v = match a.node(n) {
            Node::Const(b) => f64::from_bits(*b),
            Node::Var(x) => env(*x),
            Node::Add(ts) => ts.iter().map(|t| val[t.0 as usize]).sum(),
            Node::Mul(fs) => fs.iter().map(|f| val[f.0 as usize]).product(),
            Node::Pow(b, e) => val[b.0 as usize].powi(*e),
            Node::PowF(b, e) => val[b.0 as usize].powf(val[e.0 as usize]),
            Node::Func(f, x) => f.apply(val[x.0 as usize]),
        };
        val[n.0 as usize] = v;
    }
    val[id.0 as usize]
}
