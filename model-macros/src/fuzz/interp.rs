//! A direct interpreter of a declaration's virtual-work formulas over the
//! parse tree: no IR, no symbolic engine. Derivatives come from forward
//! dual numbers, so they are exact to rounding.
//!
//! ```text
//! d_e'  = sum_i (d d_e / d q_i) q_i' + sum_j (d d_e / d u_j) u_j'
//! Q_i   = - sum_e n_e f_e(d_e, d_e') d d_e / d q_i   (+ F d d_e / d q_i for a prescribed force)
//! q_i'' = Q_i / m_i,    E = sum_i m_i q_i'^2 / 2 + sum_e n_e V_e(d_e)
//! ```

use std::collections::HashMap;

use syn::Expr;

use crate::parse::{ElementDecl, ModelDecl, Section};

/// The arithmetic the interpreter needs, for numbers and dual numbers.
pub trait Scalar: Clone {
    fn cst(x: f64) -> Self;
    fn val(&self) -> f64;
    fn add(&self, o: &Self) -> Self;
    fn sub(&self, o: &Self) -> Self;
    fn mul(&self, o: &Self) -> Self;
    fn div(&self, o: &Self) -> Self;
    fn neg(&self) -> Self {
        Self::cst(0.0).sub(self)
    }
    /// `f(self)` given `f` and `f'` at the value.
    fn chain(&self, f: f64, df: f64) -> Self;
    fn func(&self, name: &str) -> Option<Self> {
        let x = self.val();
        Some(match name {
            "sin" => self.chain(x.sin(), x.cos()),
            "cos" => self.chain(x.cos(), -x.sin()),
            "tan" => self.chain(x.tan(), 1.0 / x.cos().powi(2)),
            "sqrt" => self.chain(x.sqrt(), 0.5 / x.sqrt()),
            "exp" => self.chain(x.exp(), x.exp()),
            "ln" => self.chain(x.ln(), 1.0 / x),
            "abs" => self.chain(x.abs(), sign(x)),
            "tanh" => self.chain(x.tanh(), 1.0 - x.tanh().powi(2)),
            "atan" => self.chain(x.atan(), 1.0 / (1.0 + x * x)),
            "signum" => self.chain(sign(x), 0.0),
            _ => return None,
        })
    }
    fn powi(&self, k: i32) -> Self {
        let x = self.val();
        let d = if k == 0 {
            0.0
        } else {
            f64::from(k) * x.powi(k - 1)
        };
        self.chain(x.powi(k), d)
    }
}

pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

impl Scalar for f64 {
    fn cst(x: f64) -> Self {
        x
    }
    fn val(&self) -> f64 {
        *self
    }
    fn add(&self, o: &Self) -> Self {
        self + o
    }
    fn sub(&self, o: &Self) -> Self {
        self - o
    }
    fn mul(&self, o: &Self) -> Self {
        self * o
    }
    fn div(&self, o: &Self) -> Self {
        self / o
    }
    fn chain(&self, f: f64, _df: f64) -> Self {
        f
    }
}

/// `v + d eps` with `eps^2 = 0`; nested for second derivatives.
#[derive(Clone, Debug)]
pub struct Dual<T> {
    pub v: T,
    pub d: T,
}

impl<T: Scalar> Dual<T> {
    pub fn seed(v: T, d: f64) -> Self {
        Self { v, d: T::cst(d) }
    }
}

impl<T: Scalar> Scalar for Dual<T> {
    fn cst(x: f64) -> Self {
        Self {
            v: T::cst(x),
            d: T::cst(0.0),
        }
    }
    fn val(&self) -> f64 {
        self.v.val()
    }
    fn add(&self, o: &Self) -> Self {
        Self {
            v: self.v.add(&o.v),
            d: self.d.add(&o.d),
        }
    }
    fn sub(&self, o: &Self) -> Self {
        Self {
            v: self.v.sub(&o.v),
            d: self.d.sub(&o.d),
        }
    }
    fn mul(&self, o: &Self) -> Self {
        Self {
            v: self.v.mul(&o.v),
            d: self.d.mul(&o.v).add(&self.v.mul(&o.d)),
        }
    }
    fn div(&self, o: &Self) -> Self {
        let v = self.v.div(&o.v);
        Self {
            d: self.d.sub(&v.mul(&o.d)).div(&o.v),
            v,
        }
    }
    fn chain(&self, _f: f64, _df: f64) -> Self {
        unreachable!("dual numbers use `func` and `powi`")
    }
    fn func(&self, name: &str) -> Option<Self> {
        let v = self.v.func(name)?;
        let x = self.v.clone();
        let df = match name {
            "sin" => x.func("cos")?,
            "cos" => x.func("sin")?.neg(),
            "tan" => T::cst(1.0).div(&x.func("cos")?.powi(2)),
            "sqrt" => T::cst(0.5).div(&v),
            "exp" => v.clone(),
            "ln" => T::cst(1.0).div(&x),
            "abs" => x.func("signum")?,
            "tanh" => T::cst(1.0).sub(&v.powi(2)),
            "atan" => T::cst(1.0).div(&T::cst(1.0).add(&x.mul(&x))),
            "signum" => T::cst(0.0),
            _ => return None,
        };
        Some(Self {
            d: self.d.mul(&df),
            v,
        })
    }
    fn powi(&self, k: i32) -> Self {
        let df = if k == 0 {
            T::cst(0.0)
        } else {
            T::cst(f64::from(k)).mul(&self.v.powi(k - 1))
        };
        Self {
            v: self.v.powi(k),
            d: self.d.mul(&df),
        }
    }
}

/// What a name stands for during an evaluation.
#[derive(Clone)]
enum Binding<'a, T> {
    Value(T),
    /// An expression evaluated where it is used (derived quantities,
    /// index values).
    Expr(&'a Expr),
}

/// Names in scope, innermost last.
struct Env<'a, T> {
    frames: Vec<HashMap<String, Binding<'a, T>>>,
}

impl<'a, T: Scalar> Env<'a, T> {
    fn lookup(&self, n: &str) -> Option<Binding<'a, T>> {
        self.frames.iter().rev().find_map(|f| f.get(n).cloned())
    }

    fn eval(&self, e: &'a Expr) -> Result<T, String> {
        Ok(match e {
            Expr::Lit(l) => T::cst(match &l.lit {
                syn::Lit::Float(f) => f.base10_parse::<f64>().map_err(|e| e.to_string())?,
                syn::Lit::Int(i) => i.base10_parse::<f64>().map_err(|e| e.to_string())?,
                _ => return Err("literal".into()),
            }),
            Expr::Paren(p) => self.eval(&p.expr)?,
            Expr::Group(g) => self.eval(&g.expr)?,
            Expr::Unary(u) => self.eval(&u.expr)?.neg(),
            Expr::Binary(b) => {
                let (l, r) = (self.eval(&b.left)?, self.eval(&b.right)?);
                match b.op {
                    syn::BinOp::Add(_) => l.add(&r),
                    syn::BinOp::Sub(_) => l.sub(&r),
                    syn::BinOp::Mul(_) => l.mul(&r),
                    syn::BinOp::Div(_) => l.div(&r),
                    _ => return Err("operator".into()),
                }
            }
            Expr::Path(p) => {
                let n = p.path.get_ident().ok_or("path")?.to_string();
                match self.lookup(&n).ok_or_else(|| format!("unbound `{n}`"))? {
                    Binding::Value(v) => v,
                    Binding::Expr(x) => self.eval(x)?,
                }
            }
            Expr::MethodCall(m) => {
                let x = self.eval(&m.receiver)?;
                self.call(&m.method.to_string(), x, m.args.iter().collect())?
            }
            Expr::Call(c) => {
                let Expr::Path(f) = &*c.func else {
                    return Err("call".into());
                };
                let name = f.path.get_ident().ok_or("call")?.to_string();
                let x = self.eval(&c.args[0])?;
                self.call(&name, x, c.args.iter().skip(1).collect())?
            }
            _ => return Err("expression".into()),
        })
    }

    fn call(&self, name: &str, x: T, rest: Vec<&'a Expr>) -> Result<T, String> {
        match name {
            "powi" => {
                let k = self.eval(rest[0])?.val();
                Ok(x.powi(k as i32))
            }
            _ => x.func(name).ok_or_else(|| format!("function `{name}`")),
        }
    }

    /// Whether `e` depends on a name bound in `names`, through derived
    /// quantities and index values.
    fn mentions(&self, e: &'a Expr, names: &[String]) -> bool {
        let mut found = false;
        visit_names(e, &mut |n| {
            if names.iter().any(|x| x == n) {
                found = true;
            } else if let Some(Binding::Expr(x)) = self.lookup(n) {
                found |= self.mentions(x, names);
            }
        });
        found
    }
}

fn visit_names(e: &Expr, f: &mut dyn FnMut(&str)) {
    match e {
        Expr::Paren(p) => visit_names(&p.expr, f),
        Expr::Group(g) => visit_names(&g.expr, f),
        Expr::Unary(u) => visit_names(&u.expr, f),
        Expr::Binary(b) => {
            visit_names(&b.left, f);
            visit_names(&b.right, f);
        }
        Expr::Path(p) => {
            if let Some(i) = p.path.get_ident() {
                f(&i.to_string());
            }
        }
        Expr::MethodCall(m) => {
            visit_names(&m.receiver, f);
            m.args.iter().for_each(|a| visit_names(a, f));
        }
        Expr::Call(c) => c.args.iter().for_each(|a| visit_names(a, f)),
        Expr::Closure(c) => visit_names(&c.body, f),
        Expr::Array(a) => a.elems.iter().for_each(|x| visit_names(x, f)),
        _ => {}
    }
}

/// Index bindings of an instance, and its label parts.
type Combo<'a> = (Vec<(String, &'a Expr)>, Vec<String>);

/// One element instance: the declaration and its index bindings.
pub struct Instance<'a> {
    pub decl: &'a ElementDecl,
    pub name: String,
    pub index: Vec<(String, &'a Expr)>,
    pub multiplicity: f64,
}

/// The declaration, read directly.
pub struct Interp<'a> {
    pub params: Vec<(String, f64)>,
    pub derived: Vec<(String, &'a Expr)>,
    pub inputs: Vec<String>,
    pub dofs: Vec<(String, &'a Expr)>,
    pub instances: Vec<Instance<'a>>,
}

/// The quantities compared with the generated ones, at one point.
pub struct Point<T> {
    pub rhs: Vec<T>,
    pub element_forces: Vec<T>,
    pub energy: T,
}

impl<'a> Interp<'a> {
    pub fn new(decl: &'a ModelDecl) -> Self {
        let mut it = Interp {
            params: Vec::new(),
            derived: Vec::new(),
            inputs: Vec::new(),
            dofs: Vec::new(),
            instances: Vec::new(),
        };
        for s in &decl.sections {
            match s {
                Section::Params(_, v) => {
                    for p in v {
                        let x = Env::<f64> { frames: vec![] }
                            .eval(&p.default)
                            .unwrap_or(0.0);
                        it.params.push((p.name.to_string(), x));
                    }
                }
                Section::Derived(_, v) => {
                    it.derived
                        .extend(v.iter().map(|d| (d.name.to_string(), &d.value)));
                }
                Section::Inputs(_, v) => it.inputs.extend(v.iter().map(|i| i.name.to_string())),
                Section::Dofs(_, v) => it
                    .dofs
                    .extend(v.iter().map(|d| (d.name.to_string(), &d.inertia))),
                Section::Elements(_, v) => {
                    for el in v {
                        it.expand(el);
                    }
                }
                _ => {}
            }
        }
        it
    }

    fn expand(&mut self, el: &'a ElementDecl) {
        let mut combos: Vec<Combo<'a>> = vec![(vec![], vec![])];
        for idx in &el.indices {
            let mut next = Vec::new();
            for (binds, labels) in &combos {
                for tuple in &idx.values {
                    let mut b = binds.clone();
                    let mut l = labels.clone();
                    let mut parts = Vec::new();
                    for (var, v) in idx.vars.iter().zip(tuple) {
                        b.push((var.to_string(), v));
                        let text = match (Env::<f64> { frames: vec![] }).eval(v) {
                            Ok(x) => format!("{x}"),
                            Err(_) => quote::ToTokens::to_token_stream(v)
                                .to_string()
                                .replace(' ', ""),
                        };
                        parts.push(format!("{var}={text}"));
                    }
                    l.push(parts.join(","));
                    next.push((b, l));
                }
            }
            combos = next;
        }
        let multiplicity = el
            .multiplicity
            .as_ref()
            .and_then(|m| Env::<f64> { frames: vec![] }.eval(m).ok())
            .unwrap_or(1.0);
        for (index, labels) in combos {
            let name = if labels.is_empty() {
                el.name.to_string()
            } else {
                format!("{}[{}]", el.name, labels.join(";"))
            };
            self.instances.push(Instance {
                decl: el,
                name,
                index,
                multiplicity,
            });
        }
    }

    fn base_env<T: Scalar>(&self, q: &[T], u: &[T], p: &[f64]) -> Env<'a, T> {
        let mut f = HashMap::new();
        for ((n, _), v) in self.params.iter().zip(p) {
            f.insert(n.clone(), Binding::Value(T::cst(*v)));
        }
        for (n, e) in &self.derived {
            f.insert(n.clone(), Binding::Expr(e));
        }
        for (n, v) in self.inputs.iter().zip(u) {
            f.insert(n.clone(), Binding::Value(v.clone()));
        }
        for ((n, _), v) in self.dofs.iter().zip(q) {
            f.insert(n.clone(), Binding::Value(v.clone()));
        }
        Env { frames: vec![f] }
    }

    fn instance_env<T: Scalar>(&self, mut env: Env<'a, T>, inst: &Instance<'a>) -> Env<'a, T> {
        let mut f = HashMap::new();
        for (n, e) in &inst.index {
            f.insert(n.clone(), Binding::Expr(e));
        }
        env.frames.push(f);
        env
    }

    /// The instances whose coefficients (every argument but the
    /// deflection) depend on a name the language forbids there.
    pub fn invalid_instances(&self, inputs_allowed: bool) -> Vec<String> {
        let mut forbidden: Vec<String> = self.dofs.iter().map(|d| d.0.clone()).collect();
        if !inputs_allowed {
            forbidden.extend(self.inputs.iter().cloned());
        }
        let zeros = vec![0.0; self.dofs.len().max(self.inputs.len())];
        let p: Vec<f64> = self.params.iter().map(|p| p.1).collect();
        let mut out = Vec::new();
        for inst in &self.instances {
            let env = self.instance_env(self.base_env::<f64>(&zeros, &zeros, &p), inst);
            let defl = deflection_arg(inst.decl);
            let bad = inst
                .decl
                .args
                .iter()
                .filter(|a| !std::ptr::eq(*a, defl))
                .any(|a| env.mentions(a, &forbidden));
            if bad {
                out.push(inst.name.clone());
            }
        }
        out
    }

    /// Evaluates the model at a point; `p` are the parameter values.
    pub fn point<T: Scalar>(&self, q: &[T], qd: &[T], u: &[T], ud: &[T], p: &[f64]) -> Point<T> {
        let nq = q.len();
        let nu = u.len();
        let zero = T::cst(0.0);
        let mut forces = vec![zero.clone(); nq];
        let mut energy = zero.clone();
        let mut element_forces = Vec::new();
        for inst in &self.instances {
            let defl = deflection_arg(inst.decl);
            // Value and partials of the deflection, one dual pass each.
            let d = self
                .instance_env(self.base_env(q, u, p), inst)
                .eval(defl)
                .expect("deflection");
            let mut grad_q = Vec::with_capacity(nq);
            for i in 0..nq {
                let qq: Vec<Dual<T>> = (0..nq)
                    .map(|k| Dual::seed(q[k].clone(), f64::from(u8::from(k == i))))
                    .collect();
                let uu: Vec<Dual<T>> = u.iter().map(|x| Dual::seed(x.clone(), 0.0)).collect();
                let env = self.instance_env(self.base_env(&qq, &uu, p), inst);
                grad_q.push(env.eval(defl).expect("deflection").d);
            }
            let mut rate = zero.clone();
            for i in 0..nq {
                rate = rate.add(&grad_q[i].mul(&qd[i]));
            }
            for (j, udj) in ud.iter().enumerate() {
                let qq: Vec<Dual<T>> = q.iter().map(|x| Dual::seed(x.clone(), 0.0)).collect();
                let uu: Vec<Dual<T>> = (0..nu)
                    .map(|k| Dual::seed(u[k].clone(), f64::from(u8::from(k == j))))
                    .collect();
                let env = self.instance_env(self.base_env(&qq, &uu, p), inst);
                let g = env.eval(defl).expect("deflection").d;
                rate = rate.add(&g.mul(udj));
            }
            let env = self.instance_env(self.base_env(q, u, p), inst);
            let (f, v, shown) = law(&env, inst.decl, &d, &rate);
            let n = T::cst(inst.multiplicity);
            element_forces.push(shown);
            energy = energy.add(&n.mul(&v));
            for i in 0..nq {
                forces[i] = forces[i].sub(&n.mul(&f).mul(&grad_q[i]));
            }
        }
        let env = self.base_env(q, u, p);
        let mut rhs: Vec<T> = qd.to_vec();
        for (i, (_, m)) in self.dofs.iter().enumerate() {
            let m = env.eval(m).expect("inertia");
            rhs.push(forces[i].div(&m));
            energy = energy.add(&T::cst(0.5).mul(&m).mul(&qd[i].powi(2)));
        }
        Point {
            rhs,
            element_forces,
            energy,
        }
    }
}

/// The deflection argument: the last one, or the second of a `law`.
pub fn deflection_arg(el: &ElementDecl) -> &Expr {
    if el.kind == "law" {
        &el.args[1]
    } else {
        el.args.last().expect("a deflection")
    }
}

/// `max(x, 0)`.
fn ramp<T: Scalar>(x: &T) -> T {
    if x.val() > 0.0 {
        x.clone()
    } else {
        T::cst(0.0)
    }
}

/// The restoring force `f(d, d')` of an element (`Q = -n f dd/dq`), its
/// potential `V(d)`, and the force reported for the element.
fn law<'a, T: Scalar>(env: &Env<'a, T>, el: &'a ElementDecl, d: &T, v: &T) -> (T, T, T) {
    let a = |i: usize| env.eval(&el.args[i]).expect("coefficient");
    let half = T::cst(0.5);
    let zero = T::cst(0.0);
    let (f, e) = match el.kind.to_string().as_str() {
        "spring" | "torsion" => (a(0).mul(d), half.mul(&a(0)).mul(&d.powi(2))),
        "damper" => (a(0).mul(v), zero),
        "spring_damper" => (
            a(0).mul(d).add(&a(1).mul(v)),
            half.mul(&a(0)).mul(&d.powi(2)),
        ),
        "quadratic_spring" | "quadratic_spring_damper" => {
            let mut f = a(0).mul(d).add(&a(1).mul(&d.powi(2)));
            if el.args.len() == 4 {
                f = f.add(&a(2).mul(v));
            }
            let e = half
                .mul(&a(0))
                .mul(&d.powi(2))
                .add(&T::cst(1.0 / 3.0).mul(&a(1)).mul(&d.powi(3)));
            (f, e)
        }
        "polynomial_spring" => {
            let Expr::Array(ks) = &el.args[0] else {
                panic!("an array")
            };
            let (mut f, mut e) = (zero.clone(), zero);
            for (i, k) in ks.elems.iter().enumerate() {
                let k = env.eval(k).expect("coefficient");
                let p = i as i32 + 1;
                f = f.add(&k.mul(&d.powi(p)));
                e = e.add(&k.mul(&d.powi(p + 1)).div(&T::cst(f64::from(p + 1))));
            }
            (f, e)
        }
        "force" => {
            let force = a(0);
            return (force.neg(), zero, force);
        }
        "bump_stop" | "bump_stop_upper" | "bump_stop_lower" => {
            let (k, gap) = (a(0), a(1));
            let kind = el.kind.to_string();
            let over = match kind.as_str() {
                "bump_stop" => ramp(&d.func("abs").expect("abs").sub(&gap)),
                "bump_stop_upper" => ramp(&d.sub(&gap)),
                _ => ramp(&d.neg().sub(&gap)),
            };
            let dir = match kind.as_str() {
                "bump_stop" => T::cst(sign(d.val())),
                "bump_stop_upper" => T::cst(1.0),
                _ => T::cst(-1.0),
            };
            (k.mul(&over).mul(&dir), half.mul(&k).mul(&over.powi(2)))
        }
        "law" => {
            let Expr::Closure(c) = &el.args[0] else {
                panic!("a closure")
            };
            let arg = |i: usize| match &c.inputs[i] {
                syn::Pat::Ident(p) => p.ident.to_string(),
                _ => panic!("an argument name"),
            };
            let mut frame = HashMap::new();
            frame.insert(arg(0), Binding::Value(d.clone()));
            frame.insert(arg(1), Binding::Value(v.clone()));
            let mut inner = Env {
                frames: env.frames.clone(),
            };
            inner.frames.push(frame);
            let f = inner.eval(&c.body).expect("law");
            let mut e = zero;
            if let Some(Expr::Assign(p)) = el.args.get(2) {
                if let Expr::Closure(pc) = &*p.right {
                    let name = match &pc.inputs[0] {
                        syn::Pat::Ident(p) => p.ident.to_string(),
                        _ => panic!("an argument name"),
                    };
                    let mut frame = HashMap::new();
                    frame.insert(name, Binding::Value(d.clone()));
                    let mut inner = Env {
                        frames: env.frames.clone(),
                    };
                    inner.frames.push(frame);
                    e = inner.eval(&pc.body).expect("potential");
                }
            }
            (f, e)
        }
        other => panic!("kind `{other}`"),
    };
    (f.clone(), e, f)
}
