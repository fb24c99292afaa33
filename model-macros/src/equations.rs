//! From the IR to the symbolic equations of motion.
//!
//! For element `e` with deflection `d_e(q, u, p)`, multiplicity `n_e` and
//! force law `f_e(d, d')`:
//!
//! ```text
//! d_e'  = sum_i (d d_e / d q_i) q_i' + sum_j (d d_e / d u_j) u_j'
//! Q_i   = - sum_e n_e f_e(d_e, d_e') d d_e / d q_i        (virtual work)
//! q_i'' = Q_i / m_i
//! ```
//! The first-order state is `x = [q, q']`; the Jacobians, the linear
//! `M, C, K` (`K = -dQ/dq`, `C = -dQ/dq'`) and the energy follow by
//! symbolic differentiation of the same graph.

use crate::ir::{self, BinOp, Expr, Law, StopSide};
use crate::sym::{Arena, EvalForm, ExtInfo, Func, Id, Slot, Var};

/// All generated quantities as nodes of one arena.
pub struct Equations {
    pub arena: Arena,
    pub nq: usize,
    pub nu: usize,
    /// Number of internal states.
    pub ni: usize,
    /// Stateful element instances, in the order of their state blocks.
    pub stateful: Vec<StatefulInstance>,
    /// `rhs[r]`, `r < 2 nq`.
    pub rhs: Vec<Id>,
    /// `jac[r][c] = d rhs[r] / d x[c]`.
    pub jac: Vec<Vec<Id>>,
    /// `d rhs / d u`.
    pub jac_u: Vec<Vec<Id>>,
    /// `d rhs / d u'`.
    pub jac_ud: Vec<Vec<Id>>,
    /// Diagonal of the mass matrix.
    pub mass: Vec<Id>,
    /// `K[i][j] = -d Q_i / d q_j`.
    pub stiffness: Vec<Vec<Id>>,
    /// `C[i][j] = -d Q_i / d q_j'`.
    pub damping: Vec<Vec<Id>>,
    /// `dK[k][i][j] = d K[i][j] / d q_k`.
    pub stiffness_gradient: Vec<Vec<Vec<Id>>>,
    /// Generalized forces `Q_i`.
    pub forces: Vec<Id>,
    /// Force of one element of each instance (multiplicity not applied).
    pub element_forces: Vec<Id>,
    /// Kinetic plus potential energy.
    pub energy: Id,
}

/// One stateful element instance and its block of internal states.
pub struct StatefulInstance {
    /// Index into the model's externals.
    pub ext: usize,
    /// First internal state (0-based within the internal block).
    pub s0: usize,
    /// Number of internal states.
    pub ns: usize,
    /// Instance number within its element declaration.
    pub instance: usize,
    /// Declared element name.
    pub base: String,
}

/// The deflection and its rate inside a user law.
pub const DEFLECTION: Var = Var::Free(0);
pub const RATE: Var = Var::Free(1);

pub fn lower(a: &mut Arena, e: &Expr) -> Id {
    match e {
        Expr::Num(x) => a.num(*x),
        Expr::Param(p) => a.var(Var::P(p.0)),
        Expr::Input(u) => a.var(Var::U(u.0)),
        Expr::Dof(q) => a.var(Var::Q(q.0)),
        Expr::Deflection => a.var(DEFLECTION),
        Expr::Rate => a.var(RATE),
        Expr::Neg(x) => {
            let x = lower(a, x);
            a.neg(x)
        }
        Expr::Bin(op, l, r) => {
            let l = lower(a, l);
            let r = lower(a, r);
            match op {
                BinOp::Add => a.add(&[l, r]),
                BinOp::Sub => a.sub(l, r),
                BinOp::Mul => a.mul(&[l, r]),
                BinOp::Div => a.div(l, r),
            }
        }
        Expr::Func(f, x) => {
            let x = lower(a, x);
            a.func(*f, x)
        }
        Expr::Powi(x, k) => {
            let x = lower(a, x);
            a.pow(x, *k)
        }
        Expr::Powf(x, y) => {
            let x = lower(a, x);
            let y = lower(a, y);
            a.powf(x, y)
        }
    }
}

/// Force `k d` and potential `k d^2 / 2` of a linear spring.
fn spring(a: &mut Arena, k: Id, d: Id) -> (Id, Id) {
    let half = a.num(0.5);
    let d2 = a.pow(d, 2);
    let f = a.mul(&[k, d]);
    let e = a.mul(&[half, k, d2]);
    (f, e)
}

/// Force `k d + q d^2` and potential `k d^2 / 2 + q d^3 / 3` of a
/// quadratic spring.
fn quadratic(a: &mut Arena, k: &Expr, q: &Expr, d: Id) -> (Id, Id) {
    let k = lower(a, k);
    let q = lower(a, q);
    let (fk, ek) = spring(a, k, d);
    let d2 = a.pow(d, 2);
    let fq = a.mul(&[q, d2]);
    let f = a.add(&[fk, fq]);
    let third = a.num(1.0 / 3.0);
    let d3 = a.pow(d, 3);
    let eq = a.mul(&[third, q, d3]);
    let e = a.add(&[ek, eq]);
    (f, e)
}

/// `max(x, 0)` as `(x + |x|) / 2`: its derivative `(1 + sign x) / 2` is
/// the step, exact on each side of the kink.
fn ramp(a: &mut Arena, x: Id) -> Id {
    let ax = a.func(Func::Abs, x);
    let s = a.add(&[x, ax]);
    let half = a.num(0.5);
    a.mul(&[half, s])
}

/// The restoring force `f(d, d')` of a law (`Q_i = -n f dd/dq_i`), its
/// potential `V(d)`, and the force reported as the element's.
fn law(a: &mut Arena, law: &Law, d: Id, v: Id) -> (Id, Id, Id) {
    let (f, e) = match law {
        Law::Spring { k } | Law::Torsion { k } => {
            let k = lower(a, k);
            spring(a, k, d)
        }
        Law::QuadraticSpring { k, a: q } => quadratic(a, k, q, d),
        Law::PolynomialSpring { k } => {
            let mut fs = Vec::with_capacity(k.len());
            let mut es = Vec::with_capacity(k.len());
            for (i, ki) in k.iter().enumerate() {
                let ki = lower(a, ki);
                let p = i as i32 + 1;
                let dp = a.pow(d, p);
                fs.push(a.mul(&[ki, dp]));
                let dp1 = a.pow(d, p + 1);
                let w = a.num(1.0 / f64::from(p + 1));
                es.push(a.mul(&[w, ki, dp1]));
            }
            (a.add(&fs), a.add(&es))
        }
        Law::QuadraticSpringDamper { k, a: q, c } => {
            let (fs, e) = quadratic(a, k, q, d);
            let c = lower(a, c);
            let fc = a.mul(&[c, v]);
            (a.add(&[fs, fc]), e)
        }
        Law::Damper { c } => {
            let c = lower(a, c);
            let f = a.mul(&[c, v]);
            (f, a.num(0.0))
        }
        Law::SpringDamper { k, c } => {
            let k = lower(a, k);
            let c = lower(a, c);
            let (fk, e) = spring(a, k, d);
            let fc = a.mul(&[c, v]);
            (a.add(&[fk, fc]), e)
        }
        Law::Force { f } => {
            // Virtual work `F dd`: the restoring force is `-F`.
            let shown = lower(a, f);
            let zero = a.num(0.0);
            return (a.neg(shown), zero, shown);
        }
        Law::BumpStop { k, gap, side } => {
            let k = lower(a, k);
            let gap = lower(a, gap);
            let (over, dir) = match side {
                StopSide::Both => {
                    let ad = a.func(Func::Abs, d);
                    let x = a.sub(ad, gap);
                    (ramp(a, x), a.func(Func::Signum, d))
                }
                StopSide::Upper => {
                    let x = a.sub(d, gap);
                    (ramp(a, x), a.num(1.0))
                }
                StopSide::Lower => {
                    let nd = a.neg(d);
                    let x = a.sub(nd, gap);
                    (ramp(a, x), a.num(-1.0))
                }
            };
            let f = a.mul(&[k, over, dir]);
            let half = a.num(0.5);
            let o2 = a.pow(over, 2);
            (f, a.mul(&[half, k, o2]))
        }
        Law::Stateful { .. } => (a.num(0.0), a.num(0.0)),
        Law::User { force, potential } => {
            let f = lower(a, force);
            let f = a.substitute(f, &|var| match var {
                DEFLECTION => Some(d),
                RATE => Some(v),
                _ => None,
            });
            let e = match potential {
                Some(p) => {
                    let e = lower(a, p);
                    a.substitute(e, &|var| (var == DEFLECTION).then_some(d))
                }
                None => a.num(0.0),
            };
            (f, e)
        }
    };
    (f, e, f)
}

/// Builds the equations of a resolved model.
pub fn build(m: &ir::Model) -> Equations {
    let mut a = Arena::new();
    let nq = m.dofs.len();
    let nu = m.inputs.len();
    let zero = a.num(0.0);
    let mut forces = vec![zero; nq];
    let mut potential = Vec::new();
    let mut element_forces = Vec::new();
    let mut stateful: Vec<StatefulInstance> = Vec::new();
    let mut internal_rows: Vec<Id> = Vec::new();
    let mut ni = 0;
    for el in &m.elements {
        let d = lower(&mut a, &el.deflection);
        let grad_q: Vec<Id> = (0..nq).map(|i| a.diff(d, Var::Q(i))).collect();
        let grad_u: Vec<Id> = (0..nu).map(|j| a.diff(d, Var::U(j))).collect();
        let mut rate_terms = Vec::new();
        for (i, g) in grad_q.iter().enumerate() {
            let qd = a.var(Var::Qd(i));
            rate_terms.push(a.mul(&[*g, qd]));
        }
        for (j, g) in grad_u.iter().enumerate() {
            let ud = a.var(Var::Ud(j));
            rate_terms.push(a.mul(&[*g, ud]));
        }
        let v = a.add(&rate_terms);
        let (f, e, shown) = match el.law {
            Law::Stateful { ext } => {
                let ns = m.externals[ext].states.len();
                let idx = a.ext.len();
                a.ext.push(ExtInfo { d, v, s0: ni, ns });
                let instance = stateful.iter().filter(|s| s.base == el.base).count();
                stateful.push(StatefulInstance {
                    ext,
                    s0: ni,
                    ns,
                    instance,
                    base: el.base.clone(),
                });
                for k in 0..ns {
                    internal_rows.push(a.var(Var::Ext(idx, Slot::R(k))));
                }
                ni += ns;
                let f = a.var(Var::Ext(idx, Slot::F));
                (f, a.num(0.0), f)
            }
            _ => law(&mut a, &el.law, d, v),
        };
        element_forces.push(shown);
        let n = a.num(el.multiplicity);
        potential.push(a.mul(&[n, e]));
        let nf = a.num(-el.multiplicity);
        for (i, g) in grad_q.iter().enumerate() {
            let contrib = a.mul(&[nf, f, *g]);
            forces[i] = a.add(&[forces[i], contrib]);
        }
    }
    let mass: Vec<Id> = m.dofs.iter().map(|d| lower(&mut a, &d.inertia)).collect();
    let mut rhs = Vec::with_capacity(2 * nq);
    for i in 0..nq {
        rhs.push(a.var(Var::Qd(i)));
    }
    for i in 0..nq {
        rhs.push(a.div(forces[i], mass[i]));
    }
    rhs.extend(internal_rows);
    let state_var = |c: usize| {
        if c < nq {
            Var::Q(c)
        } else if c < 2 * nq {
            Var::Qd(c - nq)
        } else {
            Var::S(c - 2 * nq)
        }
    };
    let jac: Vec<Vec<Id>> = rhs
        .clone()
        .iter()
        .map(|&r| (0..2 * nq + ni).map(|c| a.diff(r, state_var(c))).collect())
        .collect();
    let jac_u: Vec<Vec<Id>> = rhs
        .clone()
        .iter()
        .map(|&r| (0..nu).map(|j| a.diff(r, Var::U(j))).collect())
        .collect();
    let jac_ud: Vec<Vec<Id>> = rhs
        .clone()
        .iter()
        .map(|&r| (0..nu).map(|j| a.diff(r, Var::Ud(j))).collect())
        .collect();
    let mut stiffness = Vec::with_capacity(nq);
    let mut damping = Vec::with_capacity(nq);
    for f in forces.clone() {
        let mut krow = Vec::with_capacity(nq);
        let mut crow = Vec::with_capacity(nq);
        for j in 0..nq {
            let dk = a.diff(f, Var::Q(j));
            krow.push(a.neg(dk));
            let dc = a.diff(f, Var::Qd(j));
            crow.push(a.neg(dc));
        }
        stiffness.push(krow);
        damping.push(crow);
    }
    let stiffness_gradient: Vec<Vec<Vec<Id>>> = (0..nq)
        .map(|k| {
            stiffness
                .iter()
                .map(|row| row.iter().map(|&kij| a.diff(kij, Var::Q(k))).collect())
                .collect()
        })
        .collect();
    let mut energy_terms = potential;
    let half = a.num(0.5);
    for (i, mi) in mass.iter().enumerate() {
        let qd = a.var(Var::Qd(i));
        let qd2 = a.pow(qd, 2);
        energy_terms.push(a.mul(&[half, *mi, qd2]));
    }
    let energy = a.add(&energy_terms);
    Equations {
        arena: a,
        nq,
        nu,
        ni,
        stateful,
        rhs,
        jac,
        jac_u,
        jac_ud,
        mass,
        stiffness,
        damping,
        stiffness_gradient,
        forces,
        element_forces,
        energy,
    }
}

impl Equations {
    /// Rewrites every generated quantity into its evaluation form
    /// ([`EvalForm`]): parameter-only coefficients grouped, like terms
    /// combined. Each generated function is rewritten on its own, so that
    /// what it shares is judged within it; the deflections and rates of
    /// stateful elements first, the same in every function. Done last:
    /// the rewritten nodes are for code generation only.
    pub fn into_eval_form(mut self) -> Self {
        let a = &mut self.arena;
        let ext_roots: Vec<Id> = a.ext.iter().flat_map(|e| [e.d, e.v]).collect();
        let mut ev = EvalForm::new(a, &ext_roots);
        let mut ext_pairs = Vec::with_capacity(ext_roots.len());
        for &r in &ext_roots {
            ext_pairs.push((r, ev.rewrite(a, r)));
        }
        for (k, e) in a.ext.iter_mut().enumerate() {
            e.d = ext_pairs[2 * k].1;
            e.v = ext_pairs[2 * k + 1].1;
        }
        let rewrite_block = |a: &mut Arena, ids: Vec<&mut Id>| {
            let mut roots: Vec<Id> = ids.iter().map(|id| **id).collect();
            roots.extend(&ext_roots);
            let mut ev = EvalForm::new(a, &roots);
            for &(from, to) in &ext_pairs {
                ev.preset(from, to);
            }
            for id in ids {
                *id = ev.rewrite(a, *id);
            }
        };
        rewrite_block(a, self.rhs.iter_mut().collect());
        rewrite_block(a, self.jac.iter_mut().flatten().collect());
        rewrite_block(
            a,
            self.jac_u
                .iter_mut()
                .chain(self.jac_ud.iter_mut())
                .flatten()
                .collect(),
        );
        rewrite_block(
            a,
            self.mass
                .iter_mut()
                .chain(self.stiffness.iter_mut().flatten())
                .chain(self.damping.iter_mut().flatten())
                .collect(),
        );
        rewrite_block(
            a,
            self.stiffness_gradient
                .iter_mut()
                .flatten()
                .flatten()
                .collect(),
        );
        rewrite_block(a, self.forces.iter_mut().collect());
        rewrite_block(a, self.element_forces.iter_mut().collect());
        rewrite_block(a, vec![&mut self.energy]);
        self
    }
}

#[cfg(test)]
mod tests {
    use quote::quote;

    use crate::sym::state_op_count;

    /// The 3-DOF car body of Eq. 13, declared compactly.
    fn three_dof() -> super::Equations {
        let decl: crate::parse::ModelDecl = syn::parse2(quote! {
            struct Body {
                params {
                    m: f64 = 5.6e4, j: f64 = 1.1e5, h: f64 = 0.6, b: f64 = 1.0,
                    kz: f64 = 5.7e5, qa: f64 = 4.1e6, cz: f64 = 1e4,
                    ky: f64 = 1.5e5, cy: f64 = 200.0, karb: f64 = 2e6, g: f64 = 9.81,
                }
                inputs { z0 }
                dofs { z: m, y: m, th: j }
                elements {
                    s[side = -1.0, 1.0] * 2: quadratic_spring(kz, qa, z - z0 + side * b * th),
                    d[side = -1.0, 1.0] * 2: damper(cz, z - z0 + side * b * th),
                    lat * 4: spring_damper(ky, cy, y - h * th),
                    arb: torsion(2.0 * karb, th),
                    grav: torsion(-m * g * h, th),
                }
            }
        })
        .expect("parses");
        let model = crate::validate::resolve(&decl).expect("valid");
        super::build(&model)
    }

    #[test]
    fn evaluation_form_cuts_the_work_of_the_three_dof() {
        let eq = three_dof();
        let before = state_op_count(&eq.arena, &eq.rhs);
        let eq = eq.into_eval_form();
        let after = state_op_count(&eq.arena, &eq.rhs);
        // Measured 63 and 40. Hand-written Eq. 13 needs about 33: it
        // expands the left and right spring forces into one polynomial,
        // the generated form keeps them as values of their own.
        assert!(before >= 55, "canonical form: {before}");
        assert!(after <= 40, "evaluation form: {after} (canonical {before})");
    }
}
