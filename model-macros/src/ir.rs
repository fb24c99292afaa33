//! The resolved model: owned, every reference a typed index, spans kept
//! for the names. No `syn::Expr` past this point.

use proc_macro2::{Ident, Span, TokenStream};

use crate::sym::Func;

/// Index of a parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ParamId(pub usize);
/// Index of an input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InputId(pub usize);
/// Index of a degree of freedom.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DofId(pub usize);

/// Binary operators of the expression language.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
}

/// A resolved expression. Derived quantities are inlined and index
/// variables replaced by their value of the element instance.
#[derive(Debug, Clone, PartialEq)]
pub enum Expr {
    Num(f64),
    Param(ParamId),
    Input(InputId),
    Dof(DofId),
    /// The deflection, inside a user force law.
    Deflection,
    /// The deflection rate, inside a user force law.
    Rate,
    Neg(Box<Expr>),
    Bin(BinOp, Box<Expr>, Box<Expr>),
    Func(Func, Box<Expr>),
    Powi(Box<Expr>, i32),
    Powf(Box<Expr>, Box<Expr>),
}

impl Expr {
    /// The value with parameters at `params` (`None` where the expression
    /// involves inputs, DOFs or force-law arguments).
    pub fn value(&self, params: &[f64]) -> Option<f64> {
        Some(match self {
            Expr::Num(x) => *x,
            Expr::Param(p) => *params.get(p.0)?,
            Expr::Input(_) | Expr::Dof(_) | Expr::Deflection | Expr::Rate => return None,
            Expr::Neg(x) => -x.value(params)?,
            Expr::Bin(op, l, r) => {
                let (l, r) = (l.value(params)?, r.value(params)?);
                match op {
                    BinOp::Add => l + r,
                    BinOp::Sub => l - r,
                    BinOp::Mul => l * r,
                    BinOp::Div => l / r,
                }
            }
            Expr::Func(f, x) => f.apply(x.value(params)?),
            Expr::Powi(x, k) => x.value(params)?.powi(*k),
            Expr::Powf(x, y) => x.value(params)?.powf(y.value(params)?),
        })
    }
}

/// A declared parameter.
#[derive(Debug)]
pub struct Param {
    pub name: Ident,
    pub default: f64,
    pub doc: String,
    pub unit: String,
}

/// A declared input.
#[derive(Debug)]
pub struct Input {
    pub name: Ident,
    pub doc: String,
    pub unit: String,
}

/// A degree of freedom with its inertia.
#[derive(Debug)]
pub struct Dof {
    pub name: Ident,
    pub doc: String,
    pub unit: String,
    pub inertia: Expr,
}

/// An element kind, as written in `name: kind(args)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Spring,
    QuadraticSpring,
    PolynomialSpring,
    Damper,
    SpringDamper,
    QuadraticSpringDamper,
    Torsion,
    Force,
    BumpStop,
    BumpStopUpper,
    BumpStopLower,
    Law,
    Stateful,
}

impl Kind {
    /// Every kind, in the order the documentation lists them.
    pub const ALL: [Kind; 13] = [
        Kind::Spring,
        Kind::QuadraticSpring,
        Kind::PolynomialSpring,
        Kind::Damper,
        Kind::SpringDamper,
        Kind::QuadraticSpringDamper,
        Kind::Torsion,
        Kind::Force,
        Kind::BumpStop,
        Kind::BumpStopUpper,
        Kind::BumpStopLower,
        Kind::Law,
        Kind::Stateful,
    ];

    /// The name a declaration writes.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Spring => "spring",
            Kind::QuadraticSpring => "quadratic_spring",
            Kind::PolynomialSpring => "polynomial_spring",
            Kind::Damper => "damper",
            Kind::SpringDamper => "spring_damper",
            Kind::QuadraticSpringDamper => "quadratic_spring_damper",
            Kind::Torsion => "torsion",
            Kind::Force => "force",
            Kind::BumpStop => "bump_stop",
            Kind::BumpStopUpper => "bump_stop_upper",
            Kind::BumpStopLower => "bump_stop_lower",
            Kind::Law => "law",
            Kind::Stateful => "stateful",
        }
    }

    /// The kind called `name`.
    pub fn from_name(name: &str) -> Option<Kind> {
        Kind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// What each argument is, in order; the last is the deflection, except
    /// for `law`, whose optional `potential = |d| ...` comes after it.
    pub fn args(self) -> &'static [&'static str] {
        match self {
            Kind::Spring => &["stiffness", "deflection"],
            Kind::QuadraticSpring => &["stiffness", "quadratic coefficient", "deflection"],
            Kind::PolynomialSpring => &["coefficients `[k1, k2, ...]`", "deflection"],
            Kind::Damper => &["damping", "deflection"],
            Kind::SpringDamper => &["stiffness", "damping", "deflection"],
            Kind::QuadraticSpringDamper => &[
                "stiffness",
                "quadratic coefficient",
                "damping",
                "deflection",
            ],
            Kind::Torsion => &["torsional stiffness", "angle"],
            Kind::Force => &["force", "deflection"],
            Kind::BumpStop | Kind::BumpStopUpper | Kind::BumpStopLower => {
                &["stiffness", "gap", "deflection"]
            }
            Kind::Law => &["force law `|d, v| ...`", "deflection"],
            Kind::Stateful => &["external element", "deflection"],
        }
    }

    /// The names of all kinds.
    pub fn names() -> impl Iterator<Item = &'static str> {
        Kind::ALL.into_iter().map(Kind::name)
    }
}

/// Which way a bump stop acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopSide {
    /// Beyond `|d| = gap`, both ways.
    Both,
    /// Beyond `d = gap` only.
    Upper,
    /// Beyond `d = -gap` only.
    Lower,
}

/// The force law of an element, `f(d, d')`.
#[derive(Debug, Clone, PartialEq)]
pub enum Law {
    /// `k d`
    Spring { k: Expr },
    /// `k d + a d^2`
    QuadraticSpring { k: Expr, a: Expr },
    /// `k1 d + k2 d^2 + k3 d^3 + ...`, potential `sum k_i d^(i+1) / (i+1)`
    PolynomialSpring { k: Vec<Expr> },
    /// `c d'`
    Damper { c: Expr },
    /// `k d + c d'`
    SpringDamper { k: Expr, c: Expr },
    /// `k d + a d^2 + c d'` (an air spring with its damper on one
    /// deflection)
    QuadraticSpringDamper { k: Expr, a: Expr, c: Expr },
    /// `k phi` (a moment; same algebra as a spring)
    Torsion { k: Expr },
    /// A prescribed force `F` doing virtual work on the deflection:
    /// `Q_i = F dd/dq_i` (no potential: its work is external).
    Force { f: Expr },
    /// No force while the deflection is within the gap; beyond it
    /// `k (|d| - gap) sign(d)` (or one-sided), potential
    /// `k (|d| - gap)^2 / 2`.
    BumpStop { k: Expr, gap: Expr, side: StopSide },
    /// A user law in `Expr::Deflection` and `Expr::Rate`, with its
    /// potential in `Expr::Deflection` if declared.
    User {
        force: Expr,
        potential: Option<Expr>,
    },
    /// A stateful element implemented by the external `ext` (index into
    /// [`Model::externals`]).
    Stateful { ext: usize },
}

/// A stateful element implementation: a field of the model struct whose
/// type implements `StatefulElement<NS>`, `NS` = the number of states.
#[derive(Debug)]
pub struct External {
    pub name: Ident,
    pub ty: syn::Type,
    pub states: Vec<Ident>,
    pub doc: String,
}

/// One instance of a declared element (index values substituted).
#[derive(Debug)]
pub struct Element {
    /// The declared potential of a `law`, for errors of later passes.
    pub potential_span: Option<Span>,
    /// Instance name, e.g. `air_spring[side=-1]`.
    pub name: String,
    /// Declared name, e.g. `air_spring`.
    pub base: String,
    /// Doc text of the declaration.
    pub doc: String,
    pub law: Law,
    /// How many identical elements act in parallel.
    pub multiplicity: f64,
    pub deflection: Expr,
}

/// A whole resolved model.
#[derive(Debug)]
pub struct Model {
    pub crate_path: TokenStream,
    pub name: Ident,
    pub vis: syn::Visibility,
    pub doc: String,
    pub params: Vec<Param>,
    pub inputs: Vec<Input>,
    pub dofs: Vec<Dof>,
    pub externals: Vec<External>,
    pub elements: Vec<Element>,
    /// The DOF of each role of [`ROLE_NAMES`], in that order.
    pub roles: [Option<DofId>; 5],
}

/// The role names of a `roles` section, in the order of the fields of
/// the runtime's `Roles`.
pub const ROLE_NAMES: [&str; 5] = ["bounce", "lateral", "roll", "pitch", "yaw"];

/// A named state-index constant of the model's inherent impl.
#[derive(Debug)]
pub struct StateConst {
    /// `X`, `X_DOT`, `AIR_SPRING_0_M_MAIN`.
    pub name: String,
    /// Index in the state vector.
    pub index: usize,
    /// Doc text of the constant.
    pub doc: String,
    /// What generates it, for an error: "degree of freedom `x`".
    pub origin: String,
    /// What to rename, for an error.
    pub subject: String,
    /// The declared name it comes from.
    pub span: Span,
}

impl Model {
    /// The state-index constants: for each DOF `x`, `X` (its index) and
    /// `X_DOT` (its rate's); for each internal state of a stateful
    /// element instance, its state name (`air_spring.0.m_main`) in upper
    /// case with `_` for `.` (`AIR_SPRING_0_M_MAIN`).
    pub fn state_constants(&self) -> Vec<StateConst> {
        let nq = self.dofs.len();
        let mut out = Vec::new();
        for (i, d) in self.dofs.iter().enumerate() {
            let n = d.name.to_string();
            out.push(StateConst {
                name: n.to_uppercase(),
                index: i,
                doc: format!("the position of `{n}`"),
                origin: format!("the position of degree of freedom `{n}`"),
                subject: "the degree of freedom".into(),
                span: d.name.span(),
            });
            out.push(StateConst {
                name: format!("{}_DOT", n.to_uppercase()),
                index: nq + i,
                doc: format!("the rate of `{n}`"),
                origin: format!("the rate of degree of freedom `{n}`"),
                subject: "the degree of freedom".into(),
                span: d.name.span(),
            });
        }
        let mut next = 2 * nq;
        let mut instance: Vec<(&str, usize)> = Vec::new();
        for el in &self.elements {
            let Law::Stateful { ext } = el.law else {
                continue;
            };
            let k = match instance.iter_mut().find(|(b, _)| *b == el.base) {
                Some((_, k)) => {
                    *k += 1;
                    *k
                }
                None => {
                    instance.push((&el.base, 0));
                    0
                }
            };
            for s in &self.externals[ext].states {
                let state = format!("{}.{k}.{s}", el.base);
                out.push(StateConst {
                    name: state.replace('.', "_").to_uppercase(),
                    index: next,
                    doc: format!("the internal state `{state}`"),
                    origin: format!("the internal state `{state}`"),
                    subject: "the element or the state".into(),
                    span: s.span(),
                });
                next += 1;
            }
        }
        out
    }
}
