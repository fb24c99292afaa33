//! Evaluation form: canonical expressions rewritten for cheap evaluation.
//!
//! The canonical form is made for algebra (flat sums and products, factors
//! ordered by id); evaluated as written it multiplies parameters into
//! every term again, at every call. The evaluation form keeps the value
//! and reorders the work so that what depends on parameters alone is a
//! subexpression of its own: code generation binds it once, and a
//! compiler hoists it out of an integrator's loop because the parameters
//! do not change there. The rewrite, applied after all differentiation:
//!
//! - every product is `K * s1 * s2 ...`: one parameter-only coefficient
//!   `K` (numbers, parameters and their powers, folded canonically) in
//!   front of the state-dependent factors;
//! - a parameter-only factor of a sum used nowhere else is distributed
//!   into the sum's coefficients (`(f1 + f2) / J` becomes
//!   `(1/J) f1 + (1/J) f2`, whose coefficients are parameter-only again);
//!   a shared sum (an element force, a deflection) stays one value;
//! - the terms of a sum with equal state parts are combined
//!   (`k1 s + k2 s -> (k1 + k2) s`, the coefficient sum parameter-only);
//! - terms whose coefficients agree up to a number share one
//!   multiplication (`2 b s1 - 2 b s2 -> (2 b) (s1 - s2)`), which is what
//!   a hand-written model does with the left and right springs of a
//!   symmetric suspension.
//!
//! State-dependent sums inside products (deflections, element forces) are
//! not expanded: they are computed once and shared.
//!
//! Nodes built here are interned in the same arena but do not keep the
//! canonical invariants (products are nested and ordered for evaluation);
//! they must not be fed back into the algebra.

use std::collections::HashMap;

use super::{Arena, Id, Node, Var};

/// For every node of `a`, whether it depends on numbers and parameters
/// only (children precede parents in the arena).
pub fn param_flags(a: &Arena) -> Vec<bool> {
    let mut flags = Vec::with_capacity(a.len());
    extend_flags(a, &mut flags);
    flags
}

fn extend_flags(a: &Arena, flags: &mut Vec<bool>) {
    while flags.len() < a.len() {
        let n = Id(flags.len() as u32);
        let f = match a.node(n) {
            Node::Const(_) => true,
            Node::Var(v) => matches!(v, Var::P(_)),
            _ => a.children(n).iter().all(|c| flags[c.0 as usize]),
        };
        flags.push(f);
    }
}

/// A product of state factors as (base, power), sorted.
type Monomial = Vec<(Id, i32)>;

/// Terms whose coefficients are numbers times one parameter-only node
/// (`None`: numbers alone), as (number, monomial).
type CoefGroup = (Option<Id>, Vec<(f64, Monomial)>);

/// One term of a sum being built: `(-1 if neg) * coef * state`.
struct Term {
    neg: bool,
    /// Positive parameter-only coefficient; `None` for 1.
    coef: Option<Id>,
    /// State-dependent part; `None` for 1.
    state: Option<Id>,
}

/// The rewriter, with its memo.
pub struct EvalForm {
    memo: HashMap<Id, Id>,
    flags: Vec<bool>,
    /// Number of parents of each canonical node among those reachable
    /// from the roots.
    parents: Vec<u32>,
    /// Sums whose terms include all the terms of other sums: their terms
    /// with those replaced by the smaller sums.
    absorb: HashMap<Id, Vec<Id>>,
}

impl EvalForm {
    /// A rewriter for the nodes of `a` reachable from `roots` (all the
    /// quantities that will be rewritten).
    pub fn new(a: &Arena, roots: &[Id]) -> Self {
        let flags = param_flags(a);
        let reach = a.reachable(roots);
        let mut parents = vec![0u32; a.len()];
        for &n in &reach {
            for c in a.children(n) {
                parents[c.0 as usize] += 1;
            }
        }
        for r in roots {
            parents[r.0 as usize] += 1;
        }
        // Sums computed as values of their own (an element force) whose
        // terms were flattened into a larger sum (a generalized force
        // where the element enters with coefficient one): the larger sum
        // reuses the value, which counts as one more use of it.
        let sums: Vec<Id> = reach
            .iter()
            .copied()
            .filter(|&n| !flags[n.0 as usize] && matches!(a.node(n), Node::Add(_)))
            .collect();
        let mut containing: HashMap<Id, Vec<Id>> = HashMap::new();
        for &s in &sums {
            if let Node::Add(ts) = a.node(s) {
                if ts.iter().all(|t| a.as_const(*t).is_none()) {
                    containing.entry(ts[0]).or_default().push(s);
                }
            }
        }
        let mut absorb: HashMap<Id, Vec<Id>> = HashMap::new();
        for &q in &sums {
            let Node::Add(ts) = a.node(q) else { continue };
            let mut cands: Vec<Id> = ts
                .iter()
                .filter_map(|t| containing.get(t))
                .flatten()
                .copied()
                .filter(|&c| c != q)
                .collect();
            if cands.is_empty() {
                continue;
            }
            let len = |c: &Id| a.children(*c).len();
            cands.sort_by_key(|c| std::cmp::Reverse(len(c)));
            let mut free: std::collections::HashSet<Id> = ts.iter().copied().collect();
            let mut chosen = Vec::new();
            for c in cands {
                let cts = a.children(c);
                if cts.iter().all(|t| free.contains(t)) {
                    for t in &cts {
                        free.remove(t);
                    }
                    parents[c.0 as usize] += 1;
                    chosen.push(c);
                }
            }
            if !chosen.is_empty() {
                let mut terms = chosen;
                terms.extend(ts.iter().copied().filter(|t| free.contains(t)));
                absorb.insert(q, terms);
            }
        }
        Self {
            memo: HashMap::new(),
            flags,
            parents,
            absorb,
        }
    }

    /// The terms of sum `q`, with those of smaller sums computed elsewhere
    /// replaced by these sums.
    fn sum_terms(&self, a: &Arena, q: Id) -> Vec<Id> {
        match self.absorb.get(&q) {
            Some(ts) => ts.clone(),
            None => a.children(q),
        }
    }

    /// Fixes the rewrite of `from` to `to` (a node rewritten before).
    pub fn preset(&mut self, from: Id, to: Id) {
        self.memo.insert(from, to);
    }

    /// True when a canonical node is used in more than one place, so that
    /// it is computed once and must not be dissolved into its users.
    fn shared(&self, id: Id) -> bool {
        self.parents.get(id.0 as usize).copied().unwrap_or(0) > 1
    }

    fn param(&mut self, a: &Arena, id: Id) -> bool {
        extend_flags(a, &mut self.flags);
        self.flags[id.0 as usize]
    }

    /// The evaluation form of `id` (same value).
    pub fn rewrite(&mut self, a: &mut Arena, id: Id) -> Id {
        if let Some(r) = self.memo.get(&id) {
            return *r;
        }
        let r = if self.param(a, id) {
            id
        } else {
            match a.node(id).clone() {
                Node::Const(_) | Node::Var(_) => id,
                Node::Add(_) => {
                    let terms = self
                        .sum_terms(a, id)
                        .into_iter()
                        .map(|t| (1.0, Vec::new(), t))
                        .collect();
                    self.sum(a, terms)
                }
                Node::Mul(fs) => self.product(a, &fs),
                Node::Pow(b, e) => {
                    let b2 = self.rewrite(a, b);
                    if b2 == b {
                        id
                    } else {
                        a.intern(Node::Pow(b2, e))
                    }
                }
                Node::PowF(b, e) => {
                    let (b2, e2) = (self.rewrite(a, b), self.rewrite(a, e));
                    a.intern(Node::PowF(b2, e2))
                }
                Node::Func(f, x) => {
                    let x2 = self.rewrite(a, x);
                    a.intern(Node::Func(f, x2))
                }
            }
        };
        self.memo.insert(id, r);
        r
    }

    /// Splits factors into (number, parameter-only factors, the rest).
    fn split(&mut self, a: &Arena, fs: &[Id]) -> (f64, Vec<Id>, Vec<Id>) {
        let mut c = 1.0;
        let mut p = Vec::new();
        let mut s = Vec::new();
        for &f in fs {
            if let Some(x) = a.as_const(f) {
                c *= x;
            } else if self.param(a, f) {
                p.push(f);
            } else {
                s.push(f);
            }
        }
        (c, p, s)
    }

    fn product(&mut self, a: &mut Arena, fs: &[Id]) -> Id {
        let (c, p, s) = self.split(a, fs);
        if s.len() == 1 && (c != 1.0 || !p.is_empty()) && !self.shared(s[0]) {
            if let Node::Add(_) = a.node(s[0]) {
                let terms = self
                    .sum_terms(a, s[0])
                    .into_iter()
                    .map(|t| (c, p.clone(), t))
                    .collect();
                return self.sum(a, terms);
            }
        }
        let mut kf = vec![a.num(c)];
        kf.extend(p);
        let k = a.mul(&kf);
        let fs: Vec<Id> = s.iter().map(|&f| self.rewrite(a, f)).collect();
        let state = match fs.len() {
            0 => None,
            1 => Some(fs[0]),
            _ => Some(a.intern(Node::Mul(fs))),
        };
        self.term_node(a, k, state)
    }

    /// `k * state` for a parameter-only `k` of either sign.
    fn term_node(&mut self, a: &mut Arena, k: Id, state: Option<Id>) -> Id {
        match state {
            None => k,
            Some(s) if a.as_const(k) == Some(1.0) => s,
            Some(s) => a.intern(Node::Mul(vec![k, s])),
        }
    }

    /// Product of state factors, each rewritten.
    fn monomial(&mut self, a: &mut Arena, s: &[(Id, i32)]) -> Option<Id> {
        let fs: Vec<Id> = s
            .iter()
            .map(|&(b, e)| {
                let f = a.pow(b, e);
                self.rewrite(a, f)
            })
            .collect();
        match fs.len() {
            0 => None,
            1 => Some(fs[0]),
            _ => Some(a.intern(Node::Mul(fs))),
        }
    }

    /// The sum of `c * prod(P) * t` over `terms`, grouped.
    fn sum(&mut self, a: &mut Arena, terms: Vec<(f64, Vec<Id>, Id)>) -> Id {
        let list = self.collect(a, terms);
        let out = self.horner(a, list);
        self.build_sum(a, out)
    }

    /// The terms as (combined parameter-only coefficient, state monomial),
    /// equal monomials combined, zero coefficients dropped, in first-seen
    /// order. A monomial is a sorted list of (base, positive power); a
    /// negative power is a base of its own.
    fn collect(&mut self, a: &mut Arena, terms: Vec<(f64, Vec<Id>, Id)>) -> Vec<(Id, Monomial)> {
        let mut keys: Vec<Monomial> = Vec::new();
        let mut coefs: HashMap<Monomial, Vec<Id>> = HashMap::new();
        for (c, mut p, t) in terms {
            let (c, s) = match a.node(t).clone() {
                Node::Const(x) => (c * f64::from_bits(x), Vec::new()),
                Node::Mul(fs) => {
                    let (c2, p2, s2) = self.split(a, &fs);
                    p.extend(p2);
                    (c * c2, s2)
                }
                _ if self.param(a, t) => {
                    p.push(t);
                    (c, Vec::new())
                }
                _ => (c, vec![t]),
            };
            let mut mono: Monomial = s
                .iter()
                .map(|&f| match a.node(f) {
                    Node::Pow(b, e) if *e > 0 => (*b, *e),
                    _ => (f, 1),
                })
                .collect();
            mono.sort();
            let mut kf = vec![a.num(c)];
            kf.extend(p);
            let k = a.mul(&kf);
            coefs
                .entry(mono.clone())
                .or_insert_with(|| {
                    keys.push(mono);
                    Vec::new()
                })
                .push(k);
        }
        let mut out = Vec::with_capacity(keys.len());
        for key in keys {
            let k = a.add(&coefs[&key]);
            if !a.is_zero(k) {
                out.push((k, key));
            }
        }
        out
    }

    /// Horner's scheme over state factors: the factor found in most terms
    /// (at least two) is taken out, `k1 x + k2 x^2 -> x (k1 + k2 x)`, and
    /// both parts recursively; what is left is grouped by coefficient.
    fn horner(&mut self, a: &mut Arena, list: Vec<(Id, Monomial)>) -> Vec<Term> {
        let mut counts: Vec<(Id, usize)> = Vec::new();
        for (_, mono) in &list {
            for &(b, _) in mono {
                match counts.iter_mut().find(|(x, _)| *x == b) {
                    Some((_, n)) => *n += 1,
                    None => counts.push((b, 1)),
                }
            }
        }
        let best = counts
            .iter()
            .fold(None, |best: Option<(Id, usize)>, &(b, n)| match best {
                Some((_, m)) if m >= n => best,
                _ => Some((b, n)),
            });
        let Some((x, _)) = best.filter(|(_, n)| *n >= 2) else {
            return self.group(a, list);
        };
        let (with, without): (Vec<_>, Vec<_>) = list
            .into_iter()
            .partition(|(_, mono)| mono.iter().any(|(b, _)| *b == x));
        let reduced: Vec<(Id, Monomial)> = with
            .into_iter()
            .map(|(k, mono)| {
                let mono = mono
                    .into_iter()
                    .filter_map(|(b, e)| match (b == x, e) {
                        (true, 1) => None,
                        (true, e) => Some((b, e - 1)),
                        _ => Some((b, e)),
                    })
                    .collect();
                (k, mono)
            })
            .collect();
        let xr = self.rewrite(a, x);
        let mut inner = self.horner(a, reduced);
        let mut out = Vec::new();
        if inner.len() == 1 {
            let t = inner.remove(0);
            let state = match t.state {
                Some(s) => a.intern(Node::Mul(vec![xr, s])),
                None => xr,
            };
            out.push(Term {
                state: Some(state),
                ..t
            });
        } else {
            let s = self.build_sum(a, inner);
            out.push(Term {
                neg: false,
                coef: None,
                state: Some(a.intern(Node::Mul(vec![xr, s]))),
            });
        }
        out.extend(self.horner(a, without));
        out
    }

    /// Terms whose coefficients agree up to a number share one
    /// multiplication; the parameter-only constant term comes last.
    fn group(&mut self, a: &mut Arena, list: Vec<(Id, Monomial)>) -> Vec<Term> {
        let mut constant = None;
        let mut groups: Vec<CoefGroup> = Vec::new();
        for (k, key) in list {
            if key.is_empty() {
                constant = Some(k);
                continue;
            }
            let (c, r) = a.split_coef(k);
            match groups.iter_mut().find(|(g, _)| *g == r) {
                Some((_, members)) => members.push((c, key)),
                None => groups.push((r, vec![(c, key)])),
            }
        }
        let mut out: Vec<Term> = Vec::new();
        for (r, members) in groups {
            // A number alone is worth sharing when the members agree on
            // it and it is not one.
            let m0 = members[0].0;
            let same = members.iter().all(|(c, _)| c.abs() == m0.abs());
            let shared = members.len() > 1 && (r.is_some() || (same && m0.abs() != 1.0));
            if !shared {
                for (c, key) in members {
                    let mut kf = vec![a.num(c.abs())];
                    kf.extend(r);
                    let k = a.mul(&kf);
                    let state = self.monomial(a, &key);
                    out.push(Term {
                        neg: c < 0.0,
                        coef: (a.as_const(k) != Some(1.0)).then_some(k),
                        state,
                    });
                }
                continue;
            }
            let common = if same { m0 } else { 1.0 };
            let inner: Vec<Term> = members
                .iter()
                .map(|(c, key)| {
                    let x = c / common;
                    let k = a.num(x.abs());
                    Term {
                        neg: x < 0.0,
                        coef: (x.abs() != 1.0).then_some(k),
                        state: self.monomial(a, key),
                    }
                })
                .collect();
            let inner = self.build_sum(a, inner);
            let mut kf = vec![a.num(common.abs())];
            kf.extend(r);
            let k = a.mul(&kf);
            out.push(Term {
                neg: common < 0.0,
                coef: (a.as_const(k) != Some(1.0)).then_some(k),
                state: Some(inner),
            });
        }
        if let Some(k) = constant {
            let (c, r) = a.split_coef(k);
            let mag = match r {
                Some(r) => {
                    let m = a.num(c.abs());
                    a.mul(&[m, r])
                }
                None => a.num(c.abs()),
            };
            out.push(Term {
                neg: c < 0.0,
                coef: Some(mag),
                state: None,
            });
        }
        out
    }

    /// A sum of terms; a single term becomes a product with its sign
    /// folded into the coefficient.
    fn build_sum(&mut self, a: &mut Arena, mut terms: Vec<Term>) -> Id {
        if terms.is_empty() {
            return a.num(0.0);
        }
        if terms.len() == 1 {
            let t = terms.remove(0);
            let mut kf = Vec::new();
            if t.neg {
                kf.push(a.num(-1.0));
            }
            kf.extend(t.coef);
            let k = if kf.is_empty() {
                a.num(1.0)
            } else {
                a.mul(&kf)
            };
            return self.term_node(a, k, t.state);
        }
        let nodes: Vec<Id> = terms
            .into_iter()
            .map(|t| {
                let mut fs = Vec::new();
                if t.neg {
                    fs.push(a.num(-1.0));
                }
                fs.extend(t.coef);
                fs.extend(t.state);
                match fs.len() {
                    0 => a.num(1.0),
                    1 => fs[0],
                    _ => a.intern(Node::Mul(fs)),
                }
            })
            .collect();
        a.intern(Node::Add(nodes))
    }
}

/// Number of arithmetic operations needed to evaluate `roots` once, not
/// counting nodes that depend on parameters alone (computed once), sharing
/// every node (as code generation does) and counting a negation as free
/// (it becomes a subtraction).
#[cfg(test)]
pub fn state_op_count(a: &Arena, roots: &[Id]) -> usize {
    let flags = param_flags(a);
    a.reachable(roots)
        .into_iter()
        .filter(|n| !flags[n.0 as usize])
        .map(|n| match a.node(n) {
            Node::Const(_) | Node::Var(_) => 0,
            Node::Add(ts) => ts.len() - 1,
            Node::Mul(fs) => {
                // A leading -1 folds into a subtraction or a sign.
                let negated = fs.first().and_then(|f| a.as_const(*f)) == Some(-1.0);
                fs.len() - 1 - usize::from(negated)
            }
            Node::Pow(_, e) => e.unsigned_abs() as usize - 1 + usize::from(*e < 0),
            Node::PowF(..) | Node::Func(..) => 1,
        })
        .sum()
}
