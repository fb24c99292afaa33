//! The symbolic layer: a hash-consed expression graph with simplifying
//! constructors, differentiation and evaluation.
//!
//! Every node lives once in an [`Arena`]; building an expression that
//! already exists returns the existing [`Id`]. That is global value
//! numbering, so common subexpressions are shared by construction and code
//! generation only has to bind each shared node once.
//!
//! Canonical forms kept by the constructors:
//! - sums are flat, like terms combined (`x + 2 x -> 3 x`), constants folded
//!   into one trailing term, terms ordered by id;
//! - products are flat, a constant coefficient first, equal bases combined
//!   through integer powers (`x * x -> x^2`, `x / x -> 1`), factors ordered
//!   by id;
//! - integer powers of products are distributed, powers of powers merged;
//! - functions of constants are folded.

mod diff;
mod eval;
mod evalform;

pub use eval::eval;
#[cfg(test)]
pub use evalform::state_op_count;
pub use evalform::{param_flags, EvalForm};

use std::collections::HashMap;

/// Index of a node in the arena.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Id(pub u32);

/// A leaf variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Var {
    /// Generalized coordinate `q_i`.
    Q(usize),
    /// Generalized velocity `q_i'`.
    Qd(usize),
    /// Input `u_j`.
    U(usize),
    /// Input rate `u_j'`.
    Ud(usize),
    /// Parameter `p_k`.
    P(usize),
    /// Internal state `s_j` of a stateful element.
    S(usize),
    /// A value computed by stateful element instance `e` (opaque to the
    /// algebra; its derivatives follow the chain rule of [`ExtInfo`]).
    Ext(usize, Slot),
    /// Free variable (force-law placeholders, tests).
    Free(usize),
}

/// What an opaque stateful-element variable stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Slot {
    /// Force `f(s, d, v)`.
    F,
    /// `df/dd`.
    Fd,
    /// `df/dv`.
    Fv,
    /// `df/ds_k`.
    Fs(usize),
    /// State rate `g_k(s, d, v)`.
    R(usize),
    /// `dg_k/dd`.
    Rd(usize),
    /// `dg_k/dv`.
    Rv(usize),
    /// `dg_k/ds_j`.
    Rs(usize, usize),
}

/// The arguments of a stateful element instance: its deflection and rate
/// nodes and its block of internal states.
#[derive(Debug, Clone, Copy)]
pub struct ExtInfo {
    pub d: Id,
    pub v: Id,
    /// First internal state index.
    pub s0: usize,
    /// Number of internal states.
    pub ns: usize,
}

/// Unary functions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Func {
    Sin,
    Cos,
    Tan,
    Sqrt,
    Exp,
    Ln,
    Abs,
    Tanh,
    Atan,
    Signum,
}

impl Func {
    /// Name as a Rust `f64` method.
    pub fn name(self) -> &'static str {
        match self {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Tan => "tan",
            Func::Sqrt => "sqrt",
            Func::Exp => "exp",
            Func::Ln => "ln",
            Func::Abs => "abs",
            Func::Tanh => "tanh",
            Func::Atan => "atan",
            Func::Signum => "signum",
        }
    }

    /// All functions, for name lookup.
    pub const ALL: [Func; 10] = [
        Func::Sin,
        Func::Cos,
        Func::Tan,
        Func::Sqrt,
        Func::Exp,
        Func::Ln,
        Func::Abs,
        Func::Tanh,
        Func::Atan,
        Func::Signum,
    ];

    /// Applies the function to a number.
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Func::Sin => x.sin(),
            Func::Cos => x.cos(),
            Func::Tan => x.tan(),
            Func::Sqrt => x.sqrt(),
            Func::Exp => x.exp(),
            Func::Ln => x.ln(),
            Func::Abs => x.abs(),
            Func::Tanh => x.tanh(),
            Func::Atan => x.atan(),
            Func::Signum => {
                if x > 0.0 {
                    1.0
                } else if x < 0.0 {
                    -1.0
                } else {
                    0.0
                }
            }
        }
    }
}

/// One node of the graph.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Node {
    /// A number, stored by its bits (never `-0.0`).
    Const(u64),
    Var(Var),
    /// Sum of at least two terms.
    Add(Vec<Id>),
    /// Product of at least two factors; a constant factor comes first.
    Mul(Vec<Id>),
    /// Integer power, exponent not 0 or 1.
    Pow(Id, i32),
    /// Real power `base^exponent`.
    PowF(Id, Id),
    Func(Func, Id),
}

/// The expression graph.
#[derive(Debug, Default)]
pub struct Arena {
    nodes: Vec<Node>,
    index: HashMap<Node, Id>,
    diff_memo: HashMap<(Id, Var), Id>,
    /// Stateful element instances, by index.
    pub ext: Vec<ExtInfo>,
    /// Set when a derivative of a partial-derivative slot was needed:
    /// second derivatives of stateful elements are not available.
    pub opaque_second_order: bool,
}

fn norm_bits(x: f64) -> u64 {
    if x == 0.0 {
        0.0f64.to_bits()
    } else {
        x.to_bits()
    }
}

impl Arena {
    /// An empty arena.
    pub fn new() -> Self {
        Self::default()
    }

    /// The node behind an id.
    pub fn node(&self, id: Id) -> &Node {
        &self.nodes[id.0 as usize]
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    fn intern(&mut self, node: Node) -> Id {
        if let Some(id) = self.index.get(&node) {
            return *id;
        }
        let id = Id(u32::try_from(self.nodes.len()).unwrap_or(u32::MAX));
        self.nodes.push(node.clone());
        self.index.insert(node, id);
        id
    }

    /// A numeric constant. Non-finite constants are kept as they are.
    pub fn num(&mut self, x: f64) -> Id {
        self.intern(Node::Const(norm_bits(x)))
    }

    /// A variable.
    pub fn var(&mut self, v: Var) -> Id {
        self.intern(Node::Var(v))
    }

    /// The value of a constant node.
    pub fn as_const(&self, id: Id) -> Option<f64> {
        match self.node(id) {
            Node::Const(b) => Some(f64::from_bits(*b)),
            _ => None,
        }
    }

    /// True when the node is the constant zero.
    pub fn is_zero(&self, id: Id) -> bool {
        self.as_const(id) == Some(0.0)
    }

    /// Splits a term into its constant coefficient and the rest.
    fn split_coef(&mut self, id: Id) -> (f64, Option<Id>) {
        match self.node(id).clone() {
            Node::Const(b) => (f64::from_bits(b), None),
            Node::Mul(fs) => {
                if let Some(c) = self.as_const(fs[0]) {
                    let rest = if fs.len() == 2 {
                        fs[1]
                    } else {
                        self.intern(Node::Mul(fs[1..].to_vec()))
                    };
                    (c, Some(rest))
                } else {
                    (1.0, Some(id))
                }
            }
            _ => (1.0, Some(id)),
        }
    }

    /// Sum of terms.
    pub fn add(&mut self, terms: &[Id]) -> Id {
        let mut flat = Vec::with_capacity(terms.len());
        for &t in terms {
            match self.node(t) {
                Node::Add(ts) => flat.extend(ts.iter().copied()),
                _ => flat.push(t),
            }
        }
        let mut constant = 0.0;
        // Coefficients of each non-constant rest, in first-seen order.
        let mut order: Vec<Id> = Vec::new();
        let mut coef: HashMap<Id, f64> = HashMap::new();
        for t in flat {
            let (c, rest) = self.split_coef(t);
            match rest {
                None => constant += c,
                Some(r) => {
                    let e = coef.entry(r).or_insert_with(|| {
                        order.push(r);
                        0.0
                    });
                    *e += c;
                }
            }
        }
        let mut out = Vec::with_capacity(order.len() + 1);
        for r in order {
            let c = coef[&r];
            if c == 0.0 {
                continue;
            }
            let term = if c == 1.0 {
                r
            } else {
                let k = self.num(c);
                self.mul(&[k, r])
            };
            out.push(term);
        }
        out.sort();
        if constant != 0.0 || out.is_empty() {
            let k = self.num(constant);
            if out.is_empty() {
                return k;
            }
            out.push(k);
        }
        if out.len() == 1 {
            return out[0];
        }
        self.intern(Node::Add(out))
    }

    /// Product of factors.
    pub fn mul(&mut self, factors: &[Id]) -> Id {
        let mut flat = Vec::with_capacity(factors.len());
        for &f in factors {
            match self.node(f) {
                Node::Mul(fs) => flat.extend(fs.iter().copied()),
                _ => flat.push(f),
            }
        }
        let mut constant = 1.0;
        let mut order: Vec<Id> = Vec::new();
        let mut expo: HashMap<Id, i32> = HashMap::new();
        for f in flat {
            match self.node(f).clone() {
                Node::Const(b) => constant *= f64::from_bits(b),
                Node::Pow(base, e) => {
                    let x = expo.entry(base).or_insert_with(|| {
                        order.push(base);
                        0
                    });
                    *x += e;
                }
                _ => {
                    let x = expo.entry(f).or_insert_with(|| {
                        order.push(f);
                        0
                    });
                    *x += 1;
                }
            }
        }
        if constant == 0.0 {
            return self.num(0.0);
        }
        let mut out = Vec::with_capacity(order.len() + 1);
        for b in order {
            let e = expo[&b];
            if e != 0 {
                out.push(self.pow(b, e));
            }
        }
        // Powers can fold to constants (`pow` of a constant base).
        let mut rest = Vec::with_capacity(out.len());
        for f in out {
            match self.node(f).clone() {
                Node::Const(b) => constant *= f64::from_bits(b),
                Node::Mul(fs) => {
                    // A distributed power of a product: merge again.
                    let inner = self.mul(&fs);
                    let (c, r) = self.split_coef(inner);
                    constant *= c;
                    if let Some(r) = r {
                        match self.node(r) {
                            Node::Mul(fs2) => rest.extend(fs2.iter().copied()),
                            _ => rest.push(r),
                        }
                    }
                }
                _ => rest.push(f),
            }
        }
        rest.sort();
        if constant == 0.0 {
            return self.num(0.0);
        }
        if rest.is_empty() {
            return self.num(constant);
        }
        if constant == 1.0 && rest.len() == 1 {
            return rest[0];
        }
        let mut fs = Vec::with_capacity(rest.len() + 1);
        if constant != 1.0 {
            fs.push(self.num(constant));
        }
        fs.extend(rest);
        self.intern(Node::Mul(fs))
    }

    /// Integer power.
    pub fn pow(&mut self, base: Id, e: i32) -> Id {
        if e == 0 {
            return self.num(1.0);
        }
        if e == 1 {
            return base;
        }
        match self.node(base).clone() {
            Node::Const(b) => self.num(f64::from_bits(b).powi(e)),
            Node::Pow(b, e2) => match e.checked_mul(e2) {
                Some(p) => self.pow(b, p),
                None => self.intern(Node::Pow(base, e)),
            },
            Node::Mul(fs) => {
                let ps: Vec<Id> = fs.iter().map(|&f| self.pow(f, e)).collect();
                self.mul(&ps)
            }
            _ => self.intern(Node::Pow(base, e)),
        }
    }

    /// Real power `base^exponent`.
    pub fn powf(&mut self, base: Id, exponent: Id) -> Id {
        if let Some(e) = self.as_const(exponent) {
            if e.fract() == 0.0 && e.abs() < 1024.0 {
                // Exact conversion: integral and small.
                return self.pow(base, e as i32);
            }
            if let Some(b) = self.as_const(base) {
                return self.num(b.powf(e));
            }
        }
        self.intern(Node::PowF(base, exponent))
    }

    /// A unary function.
    pub fn func(&mut self, f: Func, x: Id) -> Id {
        if let Some(c) = self.as_const(x) {
            return self.num(f.apply(c));
        }
        self.intern(Node::Func(f, x))
    }

    /// `-x`.
    pub fn neg(&mut self, x: Id) -> Id {
        let m = self.num(-1.0);
        self.mul(&[m, x])
    }

    /// `a - b`.
    pub fn sub(&mut self, a: Id, b: Id) -> Id {
        let nb = self.neg(b);
        self.add(&[a, nb])
    }

    /// `a / b`.
    pub fn div(&mut self, a: Id, b: Id) -> Id {
        let inv = self.pow(b, -1);
        self.mul(&[a, inv])
    }

    /// Derivative of `id` with respect to `v`, simplified.
    pub fn diff(&mut self, id: Id, v: Var) -> Id {
        diff::diff(self, id, v)
    }

    /// Ids of all nodes reachable from `roots`, in increasing order
    /// (children always precede parents).
    pub fn reachable(&self, roots: &[Id]) -> Vec<Id> {
        let mut seen = vec![false; self.nodes.len()];
        let mut stack: Vec<Id> = roots.to_vec();
        while let Some(id) = stack.pop() {
            if seen[id.0 as usize] {
                continue;
            }
            seen[id.0 as usize] = true;
            stack.extend(self.children(id));
        }
        seen.iter()
            .enumerate()
            .filter(|(_, s)| **s)
            .map(|(i, _)| Id(i as u32))
            .collect()
    }

    /// Direct children of a node.
    pub fn children(&self, id: Id) -> Vec<Id> {
        match self.node(id) {
            Node::Const(_) | Node::Var(_) => Vec::new(),
            Node::Add(ts) | Node::Mul(ts) => ts.clone(),
            Node::Pow(b, _) | Node::Func(_, b) => vec![*b],
            Node::PowF(b, e) => vec![*b, *e],
        }
    }

    /// Replaces variables by expressions (`map` returns `None` to keep one).
    pub fn substitute(&mut self, id: Id, map: &dyn Fn(Var) -> Option<Id>) -> Id {
        let mut memo: HashMap<Id, Id> = HashMap::new();
        self.subst_rec(id, map, &mut memo)
    }

    fn subst_rec(
        &mut self,
        id: Id,
        map: &dyn Fn(Var) -> Option<Id>,
        memo: &mut HashMap<Id, Id>,
    ) -> Id {
        if let Some(r) = memo.get(&id) {
            return *r;
        }
        let r = match self.node(id).clone() {
            Node::Const(_) => id,
            Node::Var(v) => map(v).unwrap_or(id),
            Node::Add(ts) => {
                let ts: Vec<Id> = ts.iter().map(|&t| self.subst_rec(t, map, memo)).collect();
                self.add(&ts)
            }
            Node::Mul(fs) => {
                let fs: Vec<Id> = fs.iter().map(|&f| self.subst_rec(f, map, memo)).collect();
                self.mul(&fs)
            }
            Node::Pow(b, e) => {
                let b = self.subst_rec(b, map, memo);
                self.pow(b, e)
            }
            Node::PowF(b, e) => {
                let b = self.subst_rec(b, map, memo);
                let e = self.subst_rec(e, map, memo);
                self.powf(b, e)
            }
            Node::Func(f, x) => {
                let x = self.subst_rec(x, map, memo);
                self.func(f, x)
            }
        };
        memo.insert(id, r);
        r
    }
}

#[cfg(test)]
mod tests;
