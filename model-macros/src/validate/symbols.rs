//! The symbol table: what each declared name refers to, where an
//! expression stands, and the hints of an unknown name.

use std::collections::{HashMap, HashSet};

use crate::ir::Expr;
use crate::suggest::{closest, distance};

/// What a name refers to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Sym {
    Param(usize),
    Derived(usize),
    Input(usize),
    Dof(usize),
    Index(usize),
}

impl Sym {
    pub(super) fn describe(self) -> &'static str {
        match self {
            Sym::Param(_) => "a parameter",
            Sym::Derived(_) => "a derived quantity",
            Sym::Input(_) => "an input",
            Sym::Dof(_) => "a degree of freedom",
            Sym::Index(_) => "an index variable",
        }
    }

    pub(super) fn short(self) -> &'static str {
        match self {
            Sym::Param(_) => "parameter",
            Sym::Derived(_) => "derived quantity",
            Sym::Input(_) => "input",
            Sym::Dof(_) => "degree of freedom",
            Sym::Index(_) => "index variable",
        }
    }

    pub(super) fn plural(self) -> &'static str {
        match self {
            Sym::Param(_) => "parameters",
            Sym::Derived(_) => "derived quantities",
            Sym::Input(_) => "inputs",
            Sym::Dof(_) => "degrees of freedom",
            Sym::Index(_) => "index variables",
        }
    }

    /// Kind first, then declaration order: lists read as the model does.
    pub(super) fn order(self) -> (u8, usize) {
        match self {
            Sym::Dof(i) => (0, i),
            Sym::Input(i) => (1, i),
            Sym::Param(i) => (2, i),
            Sym::Derived(i) => (3, i),
            Sym::Index(i) => (4, i),
        }
    }

    pub(super) fn same_kind(self, other: Sym) -> bool {
        self.order().0 == other.order().0
    }
}

/// The closest candidate by edit distance, for a "did you mean". A
/// candidate that shares nothing with the name (`c` for `j`) is no hint.
pub(super) fn suggest<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    let len = name.chars().count();
    closest(
        name,
        candidates
            .into_iter()
            .filter(|c| distance(name, c) < len.max(c.chars().count())),
    )
}

/// `"; did you mean `x`? "` or `"; "`, to go before the list of what exists.
pub(super) fn did_you_mean(hint: Option<&str>) -> String {
    match hint {
        Some(c) => format!("; did you mean `{c}`? "),
        None => "; ".to_owned(),
    }
}

pub(super) fn backticked<'a>(names: impl IntoIterator<Item = &'a str>) -> String {
    names
        .into_iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Where an expression stands, which decides the names it may use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Ctx {
    /// A derived quantity: parameters, earlier derived quantities, numbers.
    Derived,
    /// An inertia: parameters, derived quantities, numbers.
    Inertia,
    /// An element coefficient: parameters, inputs, index variables.
    Coefficient,
    /// A deflection: DOFs, inputs, parameters, numbers.
    Deflection,
    /// A user force law: its closure arguments, parameters, inputs.
    Law,
}

impl Ctx {
    pub(super) fn place(self) -> &'static str {
        match self {
            Ctx::Derived => "a derived quantity",
            Ctx::Inertia => "an inertia",
            Ctx::Coefficient => "an element coefficient",
            Ctx::Deflection => "a deflection",
            Ctx::Law => "a force law",
        }
    }
}

pub(super) struct Scope<'a> {
    pub(super) names: HashMap<String, Sym>,
    /// Names already reported (declared twice with different kinds, or an
    /// index variable shadowing a name): their uses are not reported again.
    pub(super) ambiguous: HashSet<String>,
    /// Values of the derived quantities lowered so far, by index.
    pub(super) derived: Vec<Expr>,
    /// Values of the index variables for the instance being lowered.
    pub(super) index_values: &'a [Expr],
    /// Closure argument names of a user law: deflection and rate.
    pub(super) law_args: Option<(String, String)>,
    /// The element instance being lowered, when its element has indices.
    pub(super) instance: Option<String>,
}

impl Scope<'_> {
    /// Names usable in `ctx`, in declaration order.
    pub(super) fn candidates(&self, ctx: Ctx) -> Vec<(&str, Sym)> {
        let mut v: Vec<(&str, Sym)> = self
            .names
            .iter()
            .filter(|(_, s)| allowed(**s, ctx))
            .filter(|(_, s)| !matches!(s, Sym::Derived(i) if *i >= self.derived.len()))
            .map(|(n, s)| (n.as_str(), *s))
            .collect();
        v.sort_by_key(|(_, s)| s.order());
        v
    }
}

pub(super) fn allowed(s: Sym, ctx: Ctx) -> bool {
    match ctx {
        Ctx::Derived | Ctx::Inertia => {
            matches!(s, Sym::Param(_) | Sym::Derived(_) | Sym::Index(_))
        }
        // Inputs are known functions of time: a coefficient or a law that
        // follows one (a parametric stiffness) keeps exact Jacobians.
        Ctx::Coefficient | Ctx::Law => {
            matches!(
                s,
                Sym::Param(_) | Sym::Derived(_) | Sym::Input(_) | Sym::Index(_)
            )
        }
        Ctx::Deflection => true,
    }
}
