//! The resolved model: owned, every reference a typed index, spans kept
//! for the names. No `syn::Expr` past this point.

use proc_macro2::{Ident, TokenStream};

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

/// The force law of an element, `f(d, d')`.
#[derive(Debug, Clone, PartialEq)]
pub enum Law {
    /// `k d`
    Spring { k: Expr },
    /// `k d + a d^2`
    QuadraticSpring { k: Expr, a: Expr },
    /// `c d'`
    Damper { c: Expr },
    /// `k d + c d'`
    SpringDamper { k: Expr, c: Expr },
    /// `k d + a d^2 + c d'` (an air spring with its damper on one
    /// deflection)
    QuadraticSpringDamper { k: Expr, a: Expr, c: Expr },
    /// `k phi` (a moment; same algebra as a spring)
    Torsion { k: Expr },
    /// A user law in `Expr::Deflection` and `Expr::Rate`.
    User { force: Expr },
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
}
