//! Resolution and validation: the parsed declaration becomes the IR.
//!
//! Every problem found is pushed into one [`Errors`] accumulator, with the
//! span of the offending tokens; independent mistakes are all reported.

use std::collections::{HashMap, HashSet};

use proc_macro2::Span;
use quote::{quote, ToTokens};
use syn::spanned::Spanned;
use syn::{Expr as SExpr, Ident};

use crate::ir::{self, BinOp, DofId, Expr, InputId, Law, ParamId};
use crate::parse::{doc_text, split_unit, ElementDecl, ModelDecl, Section};
use crate::suggest::{closest, distance};
use crate::sym::Func;

/// Collects errors; converts into one combined `syn::Error`.
#[derive(Default)]
pub struct Errors {
    all: Vec<syn::Error>,
}

impl Errors {
    pub fn push(&mut self, span: Span, msg: impl std::fmt::Display) {
        self.all.push(syn::Error::new(span, msg));
    }

    pub fn push_spanned(&mut self, tokens: &dyn ToTokens, msg: impl std::fmt::Display) {
        self.all.push(syn::Error::new_spanned(tokens, msg));
    }

    /// Takes over the errors of `other` whose message is not already
    /// among those taken from it: the instances of one element report an
    /// instance-independent mistake once, and each instance-dependent one
    /// (whose message names the instance) for every instance.
    pub fn absorb_unique(&mut self, other: Errors) {
        let mut seen = HashSet::new();
        for e in other.all {
            if seen.insert(e.to_string()) {
                self.all.push(e);
            }
        }
    }

    pub fn is_empty(&self) -> bool {
        self.all.is_empty()
    }

    pub fn finish(self) -> syn::Result<()> {
        let mut it = self.all.into_iter();
        match it.next() {
            Some(mut first) => {
                first.extend(it);
                Err(first)
            }
            None => Ok(()),
        }
    }
}

/// What a name refers to.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Sym {
    Param(usize),
    Derived(usize),
    Input(usize),
    Dof(usize),
    Index(usize),
}

impl Sym {
    fn describe(self) -> &'static str {
        match self {
            Sym::Param(_) => "a parameter",
            Sym::Derived(_) => "a derived quantity",
            Sym::Input(_) => "an input",
            Sym::Dof(_) => "a degree of freedom",
            Sym::Index(_) => "an index variable",
        }
    }

    fn short(self) -> &'static str {
        match self {
            Sym::Param(_) => "parameter",
            Sym::Derived(_) => "derived quantity",
            Sym::Input(_) => "input",
            Sym::Dof(_) => "degree of freedom",
            Sym::Index(_) => "index variable",
        }
    }

    fn plural(self) -> &'static str {
        match self {
            Sym::Param(_) => "parameters",
            Sym::Derived(_) => "derived quantities",
            Sym::Input(_) => "inputs",
            Sym::Dof(_) => "degrees of freedom",
            Sym::Index(_) => "index variables",
        }
    }

    /// Kind first, then declaration order: lists read as the model does.
    fn order(self) -> (u8, usize) {
        match self {
            Sym::Dof(i) => (0, i),
            Sym::Input(i) => (1, i),
            Sym::Param(i) => (2, i),
            Sym::Derived(i) => (3, i),
            Sym::Index(i) => (4, i),
        }
    }

    fn same_kind(self, other: Sym) -> bool {
        self.order().0 == other.order().0
    }
}

/// The closest candidate by edit distance, for a "did you mean". A
/// candidate that shares nothing with the name (`c` for `j`) is no hint.
fn suggest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let len = name.chars().count();
    closest(
        name,
        candidates
            .into_iter()
            .filter(|c| distance(name, c) < len.max(c.chars().count())),
    )
}

/// `"; did you mean `x`? "` or `"; "`, to go before the list of what exists.
fn did_you_mean(hint: Option<&str>) -> String {
    match hint {
        Some(c) => format!("; did you mean `{c}`? "),
        None => "; ".to_owned(),
    }
}

fn backticked<'a>(names: impl IntoIterator<Item = &'a str>) -> String {
    names
        .into_iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Where an expression stands, which decides the names it may use.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Ctx {
    /// A derived quantity: parameters, earlier derived quantities, numbers.
    Derived,
    /// An inertia: parameters, derived quantities, numbers.
    Inertia,
    /// An element coefficient: also its index variables.
    Coefficient,
    /// A deflection: DOFs, inputs, parameters, numbers.
    Deflection,
    /// A user force law: its two closure arguments, parameters, numbers.
    Law,
}

impl Ctx {
    fn place(self) -> &'static str {
        match self {
            Ctx::Derived => "a derived quantity",
            Ctx::Inertia => "an inertia",
            Ctx::Coefficient => "an element coefficient",
            Ctx::Deflection => "a deflection",
            Ctx::Law => "a force law",
        }
    }
}

struct Scope<'a> {
    names: HashMap<String, Sym>,
    /// Names already reported (declared twice with different kinds, or an
    /// index variable shadowing a name): their uses are not reported again.
    ambiguous: HashSet<String>,
    /// Values of the derived quantities lowered so far, by index.
    derived: Vec<Expr>,
    /// Values of the index variables for the instance being lowered.
    index_values: &'a [Expr],
    /// Closure argument names of a user law: deflection and rate.
    law_args: Option<(String, String)>,
    /// The element instance being lowered, when its element has indices.
    instance: Option<String>,
}

impl Scope<'_> {
    /// Names usable in `ctx`, in declaration order.
    fn candidates(&self, ctx: Ctx) -> Vec<(&str, Sym)> {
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

fn allowed(s: Sym, ctx: Ctx) -> bool {
    match ctx {
        Ctx::Derived | Ctx::Inertia | Ctx::Coefficient | Ctx::Law => {
            matches!(s, Sym::Param(_) | Sym::Derived(_) | Sym::Index(_))
        }
        Ctx::Deflection => true,
    }
}

/// Element kinds: name, argument names.
pub const KINDS: &[(&str, &[&str])] = &[
    ("spring", &["stiffness", "deflection"]),
    (
        "quadratic_spring",
        &["stiffness", "quadratic coefficient", "deflection"],
    ),
    ("damper", &["damping", "deflection"]),
    ("spring_damper", &["stiffness", "damping", "deflection"]),
    (
        "quadratic_spring_damper",
        &[
            "stiffness",
            "quadratic coefficient",
            "damping",
            "deflection",
        ],
    ),
    ("torsion", &["torsional stiffness", "angle"]),
    ("law", &["force law `|d, v| ...`", "deflection"]),
    ("stateful", &["external element", "deflection"]),
];

fn lit_number(e: &SExpr) -> Option<f64> {
    match e {
        SExpr::Lit(l) => match &l.lit {
            syn::Lit::Float(f) => f.base10_parse::<f64>().ok(),
            syn::Lit::Int(i) => i.base10_parse::<f64>().ok(),
            _ => None,
        },
        SExpr::Unary(u) if matches!(u.op, syn::UnOp::Neg(_)) => lit_number(&u.expr).map(|x| -x),
        SExpr::Paren(p) => lit_number(&p.expr),
        SExpr::Group(g) => lit_number(&g.expr),
        _ => None,
    }
}

fn lit_int(e: &SExpr) -> Option<i64> {
    match e {
        SExpr::Lit(l) => match &l.lit {
            syn::Lit::Int(i) => i.base10_parse::<i64>().ok(),
            _ => None,
        },
        SExpr::Unary(u) if matches!(u.op, syn::UnOp::Neg(_)) => lit_int(&u.expr).map(|x| -x),
        SExpr::Paren(p) => lit_int(&p.expr),
        _ => None,
    }
}

fn func_by_name(name: &str) -> Option<Func> {
    Func::ALL.iter().copied().find(|f| f.name() == name)
}

fn func_list() -> String {
    let mut names: Vec<&str> = Func::ALL.iter().map(|f| f.name()).collect();
    names.extend(["powi", "powf"]);
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Lowers one expression. Returns `None` after reporting an error.
fn lower(e: &SExpr, scope: &Scope<'_>, ctx: Ctx, errs: &mut Errors) -> Option<Expr> {
    match e {
        SExpr::Lit(_) => match lit_number(e) {
            Some(x) => Some(Expr::Num(x)),
            None => {
                errs.push_spanned(
                    e,
                    format!("expected a number, found `{}`", e.to_token_stream()),
                );
                None
            }
        },
        SExpr::Paren(p) => lower(&p.expr, scope, ctx, errs),
        SExpr::Group(g) => lower(&g.expr, scope, ctx, errs),
        SExpr::Unary(u) => match u.op {
            syn::UnOp::Neg(_) => Some(Expr::Neg(Box::new(lower(&u.expr, scope, ctx, errs)?))),
            _ => {
                errs.push_spanned(
                    e,
                    "unsupported operator; expressions use `+ - * /` and functions",
                );
                None
            }
        },
        SExpr::Binary(b) => {
            let op = match b.op {
                syn::BinOp::Add(_) => BinOp::Add,
                syn::BinOp::Sub(_) => BinOp::Sub,
                syn::BinOp::Mul(_) => BinOp::Mul,
                syn::BinOp::Div(_) => BinOp::Div,
                _ => {
                    errs.push_spanned(
                        &b.op,
                        "unsupported operator; expressions use `+ - * /` and functions",
                    );
                    return None;
                }
            };
            // Lower both sides before giving up so both report.
            let l = lower(&b.left, scope, ctx, errs);
            let r = lower(&b.right, scope, ctx, errs);
            Some(Expr::Bin(op, Box::new(l?), Box::new(r?)))
        }
        SExpr::Path(p) => {
            let Some(ident) = p.path.get_ident() else {
                errs.push_spanned(e, "expected a name declared in the model");
                return None;
            };
            lower_name(ident, scope, ctx, errs)
        }
        SExpr::MethodCall(m) => {
            let name = m.method.to_string();
            let recv = lower(&m.receiver, scope, ctx, errs);
            lower_call(
                &m.method,
                &name,
                recv,
                &m.args.iter().collect::<Vec<_>>(),
                m.span(),
                scope,
                ctx,
                errs,
            )
        }
        SExpr::Call(c) => {
            let SExpr::Path(fp) = &*c.func else {
                errs.push_spanned(&c.func, "expected a function name");
                return None;
            };
            let Some(fname) = fp.path.get_ident() else {
                errs.push_spanned(&c.func, "expected a function name");
                return None;
            };
            let args: Vec<&SExpr> = c.args.iter().collect();
            if args.is_empty() {
                errs.push(c.span(), format!("`{fname}` needs an argument"));
                return None;
            }
            let first = lower(args[0], scope, ctx, errs);
            lower_call(
                fname,
                &fname.to_string(),
                first,
                &args[1..],
                c.span(),
                scope,
                ctx,
                errs,
            )
        }
        _ => {
            errs.push_spanned(
                e,
                "unsupported expression; use numbers, declared names, `+ - * /`, and functions such as `sin(x)` or `x.powi(2)`",
            );
            None
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn lower_call(
    fident: &Ident,
    name: &str,
    first: Option<Expr>,
    rest: &[&SExpr],
    span: Span,
    scope: &Scope<'_>,
    ctx: Ctx,
    errs: &mut Errors,
) -> Option<Expr> {
    match name {
        "powi" => {
            let [n] = rest else {
                errs.push(span, "`powi` takes one integer exponent");
                return None;
            };
            match lit_int(n).and_then(|v| i32::try_from(v).ok()) {
                Some(k) => Some(Expr::Powi(Box::new(first?), k)),
                None => {
                    errs.push_spanned(
                        *n,
                        format!(
                            "the exponent of `powi` must be an integer literal, found `{}`; use `powf` for a real exponent",
                            n.to_token_stream()
                        ),
                    );
                    None
                }
            }
        }
        "powf" => {
            let [n] = rest else {
                errs.push(span, "`powf` takes one exponent");
                return None;
            };
            let ex = lower(n, scope, ctx, errs);
            Some(Expr::Powf(Box::new(first?), Box::new(ex?)))
        }
        _ => match func_by_name(name) {
            Some(f) => {
                if !rest.is_empty() {
                    errs.push(span, format!("`{name}` takes no further argument"));
                    return None;
                }
                Some(Expr::Func(f, Box::new(first?)))
            }
            None => {
                let all: Vec<&str> = Func::ALL
                    .iter()
                    .map(|f| f.name())
                    .chain(["powi", "powf"])
                    .collect();
                let hint = did_you_mean(suggest(name, all.iter().copied()));
                errs.push(
                    fident.span(),
                    format!(
                        "unknown function `{name}`{hint}available functions: {}",
                        func_list()
                    ),
                );
                None
            }
        },
    }
}

fn lower_name(ident: &Ident, scope: &Scope<'_>, ctx: Ctx, errs: &mut Errors) -> Option<Expr> {
    let name = ident.to_string();
    if ctx == Ctx::Law {
        if let Some((d, v)) = &scope.law_args {
            if &name == d {
                return Some(Expr::Deflection);
            }
            if &name == v {
                return Some(Expr::Rate);
            }
        }
    }
    if scope.ambiguous.contains(&name) {
        return None;
    }
    match scope.names.get(&name) {
        Some(&Sym::Derived(i)) if allowed(Sym::Derived(i), ctx) && i >= scope.derived.len() => {
            let msg = if i == scope.derived.len() {
                format!("derived quantity `{name}` refers to itself")
            } else {
                format!("derived quantity `{name}` is used before its declaration; a derived quantity can use only those declared above it")
            };
            errs.push(ident.span(), msg);
            None
        }
        Some(&s) if allowed(s, ctx) => Some(match s {
            Sym::Param(i) => Expr::Param(ParamId(i)),
            Sym::Derived(i) => scope.derived[i].clone(),
            Sym::Input(i) => Expr::Input(InputId(i)),
            Sym::Dof(i) => Expr::Dof(DofId(i)),
            Sym::Index(i) => {
                let value = scope.index_values.get(i).cloned().unwrap_or(Expr::Num(0.0));
                if ctx != Ctx::Deflection && (contains_dof(&value) || contains_input(&value)) {
                    let inst = scope
                        .instance
                        .as_ref()
                        .map(|i| format!(" in instance `{i}`"))
                        .unwrap_or_default();
                    errs.push(
                        ident.span(),
                        format!(
                            "index variable `{name}` stands for an expression with a degree of freedom or an input{inst}, which cannot appear in {}",
                            ctx.place()
                        ),
                    );
                    return None;
                }
                value
            }
        }),
        Some(&s) => {
            let allowed_here = match ctx {
                Ctx::Derived => {
                    "parameters, derived quantities declared above and numbers".to_owned()
                }
                Ctx::Inertia => "parameters, derived quantities and numbers".to_owned(),
                Ctx::Coefficient => "parameters, derived quantities, index variables and numbers; for a force that depends on the state, use `law(|d, v| ...)`".to_owned(),
                Ctx::Law => {
                    let args = scope
                        .law_args
                        .as_ref()
                        .map(|(d, v)| format!("the closure arguments `{d}` (deflection) and `{v}` (its rate), "))
                        .unwrap_or_default();
                    format!("{args}parameters, derived quantities, index variables and numbers")
                }
                Ctx::Deflection => String::new(),
            };
            errs.push(
                ident.span(),
                format!(
                    "`{name}` is {}, which cannot appear in {}; allowed here: {allowed_here}",
                    s.describe(),
                    ctx.place()
                ),
            );
            None
        }
        None => {
            errs.push(ident.span(), unknown_name(&name, scope, ctx));
            None
        }
    }
}

/// The message for a name that resolves to nothing usable in `ctx`.
fn unknown_name(name: &str, scope: &Scope<'_>, ctx: Ctx) -> String {
    if let (Ctx::Law, Some((d, v))) = (ctx, &scope.law_args) {
        if let Some(c) = suggest(name, [d.as_str(), v.as_str()]) {
            return format!(
                "unknown name `{name}` in the force law; did you mean `{c}`? the closure arguments are `{d}` (deflection) and `{v}` (its rate)"
            );
        }
    }
    let cands = scope.candidates(ctx);
    let declared = |kind: Sym| -> Option<String> {
        let names: Vec<&str> = cands
            .iter()
            .filter(|(_, s)| s.same_kind(kind))
            .map(|(n, _)| *n)
            .collect();
        (!names.is_empty()).then(|| format!("{}: {}", kind.plural(), backticked(names)))
    };
    if let Some((c, s)) = suggest(name, cands.iter().map(|(n, _)| *n))
        .and_then(|c| cands.iter().find(|(n, _)| *n == c))
    {
        let list = declared(*s).unwrap_or_default();
        return format!(
            "unknown {} `{name}`; did you mean `{c}`? declared {list}",
            s.short()
        );
    }
    let (noun, what, kinds): (&str, &str, &[Sym]) = match ctx {
        Ctx::Deflection => (
            "name",
            ": not a degree of freedom, input, parameter or derived quantity",
            &[Sym::Dof(0), Sym::Input(0)],
        ),
        Ctx::Derived | Ctx::Inertia => ("parameter", "", &[Sym::Param(0), Sym::Derived(0)]),
        Ctx::Coefficient | Ctx::Law => (
            "parameter",
            "",
            &[Sym::Param(0), Sym::Derived(0), Sym::Index(0)],
        ),
    };
    let lists: Vec<String> = kinds.iter().filter_map(|k| declared(*k)).collect();
    let lists = if lists.is_empty() {
        format!("; the model declares no {}", kinds[0].plural())
    } else {
        format!("; declared {}", lists.join("; "))
    };
    format!("unknown {noun} `{name}`{what}{lists}")
}

fn contains_input(e: &Expr) -> bool {
    match e {
        Expr::Input(_) => true,
        Expr::Num(_) | Expr::Param(_) | Expr::Dof(_) | Expr::Deflection | Expr::Rate => false,
        Expr::Neg(a) | Expr::Func(_, a) | Expr::Powi(a, _) => contains_input(a),
        Expr::Bin(_, a, b) | Expr::Powf(a, b) => contains_input(a) || contains_input(b),
    }
}

fn contains_dof(e: &Expr) -> bool {
    match e {
        Expr::Dof(_) => true,
        Expr::Num(_) | Expr::Param(_) | Expr::Input(_) | Expr::Deflection | Expr::Rate => false,
        Expr::Neg(a) | Expr::Func(_, a) | Expr::Powi(a, _) => contains_dof(a),
        Expr::Bin(_, a, b) | Expr::Powf(a, b) => contains_dof(a) || contains_dof(b),
    }
}

/// Resolves and validates a parsed declaration.
pub fn resolve(decl: &ModelDecl) -> syn::Result<ir::Model> {
    let mut errs = Errors::default();
    let mut names: HashMap<String, Sym> = HashMap::new();
    let mut ambiguous: HashSet<String> = HashSet::new();

    let mut declare = |ident: &Ident, s: Sym, errs: &mut Errors| {
        let n = ident.to_string();
        match names.get(&n) {
            Some(prev) if prev.same_kind(s) => errs.push(
                ident.span(),
                format!(
                    "duplicate name `{n}`: already declared as {}; rename or remove one of them",
                    prev.describe()
                ),
            ),
            Some(prev) => {
                errs.push(
                    ident.span(),
                    format!(
                        "duplicate name `{n}`: already declared as {}, declared here as {}; parameters, derived quantities, inputs and degrees of freedom share one namespace, rename one of them",
                        prev.describe(),
                        s.describe()
                    ),
                );
                // Either meaning would report its uses wrongly.
                ambiguous.insert(n);
            }
            None => {
                names.insert(n, s);
            }
        }
    };

    let mut params_d = Vec::new();
    let mut derived_d = Vec::new();
    let mut inputs_d = Vec::new();
    let mut dofs_d = Vec::new();
    let mut elements_d: Vec<&ElementDecl> = Vec::new();
    let mut externals_d = Vec::new();
    let mut seen_sections: HashMap<&'static str, ()> = HashMap::new();
    for s in &decl.sections {
        let (key, ident) = match s {
            Section::Params(i, v) => {
                params_d.extend(v.iter());
                ("params", i)
            }
            Section::Derived(i, v) => {
                derived_d.extend(v.iter());
                ("derived", i)
            }
            Section::Inputs(i, v) => {
                inputs_d.extend(v.iter());
                ("inputs", i)
            }
            Section::Dofs(i, v) => {
                dofs_d.extend(v.iter());
                ("dofs", i)
            }
            Section::Elements(i, v) => {
                elements_d.extend(v.iter());
                ("elements", i)
            }
            Section::Externals(i, v) => {
                externals_d.extend(v.iter());
                ("externals", i)
            }
        };
        if seen_sections.insert(key, ()).is_some() {
            errs.push(
                ident.span(),
                format!("duplicate section `{key}`; declare all of them in one block"),
            );
        }
    }

    // Parameters.
    let mut params = Vec::new();
    for p in &params_d {
        declare(&p.name, Sym::Param(params.len()), &mut errs);
        let ty = p.ty.to_token_stream().to_string();
        if ty != "f64" {
            errs.push_spanned(
                &p.ty,
                format!("parameter `{}` must be `f64`, found `{ty}`", p.name),
            );
        }
        let default = match lit_number(&p.default) {
            Some(x) if x.is_finite() => x,
            _ => {
                errs.push_spanned(
                    &p.default,
                    format!(
                        "the default of parameter `{}` must be a number literal, found `{}`; a computed value belongs in `derived {{ name = expression }}`",
                        p.name,
                        p.default.to_token_stream()
                    ),
                );
                0.0
            }
        };
        let (doc, unit) = split_unit(&doc_text(&p.attrs));
        params.push(ir::Param {
            name: p.name.clone(),
            default,
            doc,
            unit,
        });
    }
    // Inputs and DOFs are declared before derived quantities are lowered
    // so that a misuse is reported as such, not as an unknown name.
    let mut inputs = Vec::new();
    for i in &inputs_d {
        declare(&i.name, Sym::Input(inputs.len()), &mut errs);
        let (doc, unit) = split_unit(&doc_text(&i.attrs));
        inputs.push(ir::Input {
            name: i.name.clone(),
            doc,
            unit,
        });
    }
    for (k, d) in dofs_d.iter().enumerate() {
        declare(&d.name, Sym::Dof(k), &mut errs);
    }
    for (k, d) in derived_d.iter().enumerate() {
        declare(&d.name, Sym::Derived(k), &mut errs);
    }
    let mut scope = Scope {
        names,
        ambiguous,
        derived: Vec::new(),
        index_values: &[],
        law_args: None,
        instance: None,
    };
    for d in &derived_d {
        // Only the derived quantities above are lowered yet; a use of a
        // later one is reported by `lower_name`.
        let e = lower(&d.value, &scope, Ctx::Derived, &mut errs);
        scope.derived.push(e.unwrap_or(Expr::Num(0.0)));
    }

    let mut dofs = Vec::new();
    for d in &dofs_d {
        let inertia = lower(&d.inertia, &scope, Ctx::Inertia, &mut errs).unwrap_or(Expr::Num(1.0));
        // With the defaults the inertia must be a positive number: a zero
        // or negative mass has no equation of motion.
        let defaults: Vec<f64> = params.iter().map(|p| p.default).collect();
        if let Some(m) = inertia.value(&defaults) {
            if !(m.is_finite() && m > 0.0) {
                errs.push_spanned(
                    &d.inertia,
                    format!(
                        "the inertia of `{}` is {m} with the default parameters; it must be positive",
                        d.name
                    ),
                );
            }
        }
        let (doc, unit) = split_unit(&doc_text(&d.attrs));
        dofs.push(ir::Dof {
            name: d.name.clone(),
            doc,
            unit,
            inertia,
        });
    }
    if dofs.is_empty() {
        errs.push(decl.name.span(), format!("model `{}` declares no degree of freedom; add a `dofs {{ name: inertia, ... }}` section", decl.name));
    }

    let mut externals: Vec<ir::External> = Vec::new();
    for x in &externals_d {
        if externals.iter().any(|e| e.name == x.name) {
            errs.push(x.name.span(), format!("duplicate external `{}`", x.name));
        }
        if x.states.is_empty() {
            errs.push(
                x.states_span,
                format!(
                    "external `{}` declares no internal state; list its state names, e.g. `{{ m_b, t_b }}`",
                    x.name
                ),
            );
        }
        externals.push(ir::External {
            name: x.name.clone(),
            ty: x.ty.clone(),
            states: x.states.clone(),
            doc: doc_text(&x.attrs),
        });
    }
    let external_names: Vec<String> = externals.iter().map(|e| e.name.to_string()).collect();

    let mut elements = Vec::new();
    let mut element_names: HashMap<String, ()> = HashMap::new();
    for el in &elements_d {
        if element_names.insert(el.name.to_string(), ()).is_some() {
            errs.push(
                el.name.span(),
                format!(
                    "duplicate element name `{}`; element names must be unique",
                    el.name
                ),
            );
        }
        elements.extend(resolve_element(el, &mut scope, &external_names, &mut errs));
    }

    errs.finish()?;
    let crate_path = decl
        .crate_path
        .clone()
        .unwrap_or_else(|| quote!(::model_core));
    Ok(ir::Model {
        crate_path,
        name: decl.name.clone(),
        vis: decl.vis.clone(),
        doc: doc_text(&decl.attrs),
        params,
        inputs,
        dofs,
        externals,
        elements,
    })
}

fn resolve_element(
    el: &ElementDecl,
    scope: &mut Scope<'_>,
    externals: &[String],
    errs: &mut Errors,
) -> Vec<ir::Element> {
    let kind = el.kind.to_string();
    let Some((_, arg_names)) = KINDS.iter().find(|(k, _)| *k == kind) else {
        let hint = did_you_mean(suggest(&kind, KINDS.iter().map(|(k, _)| *k)));
        errs.push(
            el.kind.span(),
            format!(
                "unknown element kind `{kind}`{hint}available kinds: {}",
                backticked(KINDS.iter().map(|(k, _)| *k))
            ),
        );
        return Vec::new();
    };
    if el.args.len() != arg_names.len() {
        // A related kind that takes as many arguments: `spring(k, c, x)`
        // is probably a `spring_damper`.
        let mut related: Vec<&str> = KINDS
            .iter()
            .filter(|(k, a)| {
                a.len() == el.args.len() && (k.contains(kind.as_str()) || kind.contains(k))
            })
            .map(|(k, _)| *k)
            .collect();
        related.sort_by_key(|k| distance(&kind, k));
        let hint = if related.is_empty() {
            String::new()
        } else {
            format!(
                "; did you mean {}?",
                related
                    .iter()
                    .map(|k| format!("`{k}`"))
                    .collect::<Vec<_>>()
                    .join(" or ")
            )
        };
        errs.push(
            el.args_span,
            format!(
                "`{kind}` takes {} arguments ({}), found {}{hint}",
                arg_names.len(),
                arg_names.join(", "),
                el.args.len()
            ),
        );
        return Vec::new();
    }
    let multiplicity = match &el.multiplicity {
        None => 1.0,
        Some(m) => match lit_int(m) {
            Some(k) if k >= 1 => k as f64,
            _ => {
                errs.push_spanned(
                    m,
                    format!(
                        "the multiplicity after `*` must be a positive integer literal, found `{}`",
                        m.to_token_stream()
                    ),
                );
                1.0
            }
        },
    };

    // Index variables: names local to this element. Their values are
    // lowered once each, in the element's outer scope (an index value
    // cannot name another index variable), then substituted per instance.
    let mut index_names: Vec<String> = Vec::new();
    // Per declaration, per instance: (lowered values, label text).
    let mut index_sets: Vec<Vec<(Vec<Expr>, String)>> = Vec::new();
    let mut ambiguous = scope.ambiguous.clone();
    let outer = Scope {
        names: scope.names.clone(),
        ambiguous: scope.ambiguous.clone(),
        derived: scope.derived.clone(),
        index_values: &[],
        law_args: None,
        instance: None,
    };
    for idx in &el.indices {
        for var in &idx.vars {
            let n = var.to_string();
            if let Some(s) = scope.names.get(&n) {
                errs.push(
                    var.span(),
                    format!(
                        "index variable `{n}` shadows {} of the same name; rename the index variable",
                        s.describe()
                    ),
                );
                ambiguous.insert(n.clone());
            }
            if index_names.contains(&n) {
                errs.push(
                    var.span(),
                    format!("duplicate index variable `{n}`; each index set needs its own name"),
                );
            }
            index_names.push(n);
        }
        let mut set = Vec::new();
        for tuple in &idx.values {
            if tuple.len() != idx.vars.len() {
                let vars: Vec<String> = idx.vars.iter().map(|v| v.to_string()).collect();
                errs.push_spanned(
                    &quote!(#(#tuple),*),
                    format!(
                        "this index value has {} {} but the index variables `({})` are {}",
                        tuple.len(),
                        if tuple.len() == 1 { "entry" } else { "entries" },
                        vars.join(", "),
                        idx.vars.len()
                    ),
                );
                continue;
            }
            let mut vals = Vec::new();
            let mut labels = Vec::new();
            for (var, v) in idx.vars.iter().zip(tuple) {
                let lowered = lower(v, &outer, Ctx::Deflection, errs).unwrap_or(Expr::Num(0.0));
                let text = match lit_number(v) {
                    Some(x) => format!("{x}"),
                    None => v.to_token_stream().to_string().replace(' ', ""),
                };
                labels.push(format!("{var}={text}"));
                vals.push(lowered);
            }
            set.push((vals, labels.join(",")));
        }
        index_sets.push(set);
    }
    for (k, n) in index_names.iter().enumerate() {
        scope.names.entry(n.clone()).or_insert(Sym::Index(k));
    }

    // Cartesian product over the declarations; tuples zip within one.
    let mut combos: Vec<(Vec<Expr>, Vec<String>)> = vec![(Vec::new(), Vec::new())];
    for set in &index_sets {
        let mut next = Vec::new();
        for (vals, labels) in &combos {
            for (v, l) in set {
                let mut vals2 = vals.clone();
                vals2.extend(v.iter().cloned());
                let mut labels2 = labels.clone();
                labels2.push(l.clone());
                next.push((vals2, labels2));
            }
        }
        combos = next;
    }

    let user_law = kind == "law";
    let mut law_args = None;
    if user_law {
        match &el.args[0] {
            SExpr::Closure(c) if c.inputs.len() == 2 => {
                let mut ns = Vec::new();
                for p in &c.inputs {
                    match p {
                        syn::Pat::Ident(pi) => ns.push(pi.ident.to_string()),
                        other => errs.push_spanned(
                            other,
                            format!(
                                "expected an argument name, found `{}`",
                                other.to_token_stream()
                            ),
                        ),
                    }
                }
                if ns.len() == 2 {
                    law_args = Some((ns[0].clone(), ns[1].clone()));
                }
            }
            SExpr::Closure(c) => {
                let (or1, inputs, or2) = (&c.or1_token, &c.inputs, &c.or2_token);
                errs.push_spanned(
                    &quote!(#or1 #inputs #or2),
                    format!(
                        "the force law takes 2 arguments (the deflection and its rate), found {}; write it as `|d, v| ...`",
                        c.inputs.len()
                    ),
                );
            }
            other => errs.push_spanned(
                other,
                format!(
                    "the first argument of `law` must be a closure of the deflection and its rate, found `{}`; e.g. `|d, v| k * d + c * v.powi(3)`",
                    other.to_token_stream()
                ),
            ),
        }
    }

    let mut out = Vec::new();
    let doc = doc_text(&el.attrs);
    // Every instance is lowered and reports its own errors; a mistake
    // that does not depend on the instance is reported once.
    let mut instance_errs = Errors::default();
    for (combo, combo_labels) in &combos {
        let sink = &mut instance_errs;
        let label = if combo_labels.is_empty() {
            el.name.to_string()
        } else {
            format!("{}[{}]", el.name, combo_labels.join(";"))
        };
        let sc = Scope {
            names: scope.names.clone(),
            ambiguous: ambiguous.clone(),
            derived: scope.derived.clone(),
            index_values: combo,
            law_args: law_args.clone(),
            instance: (!combo_labels.is_empty()).then(|| label.clone()),
        };
        let coef = |i: usize, sink: &mut Errors| lower(&el.args[i], &sc, Ctx::Coefficient, sink);
        let defl_arg = &el.args[el.args.len() - 1];
        let deflection = lower(defl_arg, &sc, Ctx::Deflection, sink);
        if let Some(d) = &deflection {
            if !contains_dof(d) {
                let dofs: Vec<&str> = sc
                    .candidates(Ctx::Deflection)
                    .into_iter()
                    .filter(|(_, s)| matches!(s, Sym::Dof(_)))
                    .map(|(n, _)| n)
                    .collect();
                let which = match &sc.instance {
                    Some(i) => format!("instance `{i}`"),
                    None => format!("element `{}`", el.name),
                };
                sink.push_spanned(
                    defl_arg,
                    format!(
                        "the deflection of {which} involves no degree of freedom; it must depend on at least one of {}",
                        backticked(dofs)
                    ),
                );
            }
        }
        let law = match kind.as_str() {
            "spring" => coef(0, sink).map(|k| Law::Spring { k }),
            "torsion" => coef(0, sink).map(|k| Law::Torsion { k }),
            "damper" => coef(0, sink).map(|c| Law::Damper { c }),
            "quadratic_spring" => {
                let k = coef(0, sink);
                let a = coef(1, sink);
                k.zip(a).map(|(k, a)| Law::QuadraticSpring { k, a })
            }
            "spring_damper" => {
                let k = coef(0, sink);
                let c = coef(1, sink);
                k.zip(c).map(|(k, c)| Law::SpringDamper { k, c })
            }
            "quadratic_spring_damper" => {
                let k = coef(0, sink);
                let a = coef(1, sink);
                let c = coef(2, sink);
                k.zip(a)
                    .zip(c)
                    .map(|((k, a), c)| Law::QuadraticSpringDamper { k, a, c })
            }
            "stateful" => {
                let name = match &el.args[0] {
                    SExpr::Path(p) => p.path.get_ident().map(|i| i.to_string()),
                    _ => None,
                };
                match name
                    .as_ref()
                    .and_then(|n| externals.iter().position(|e| e == n))
                {
                    Some(ext) => Some(Law::Stateful { ext }),
                    None => {
                        let found = el.args[0].to_token_stream().to_string();
                        let hint =
                            did_you_mean(suggest(&found, externals.iter().map(|s| s.as_str())));
                        let msg = if externals.is_empty() {
                            format!("unknown external `{found}`: declare it in an `externals {{ name: Type {{ states }} }}` section")
                        } else {
                            format!(
                                "unknown external `{found}`{hint}declared externals: {}",
                                backticked(externals.iter().map(|s| s.as_str()))
                            )
                        };
                        sink.push_spanned(&el.args[0], msg);
                        None
                    }
                }
            }
            _ => match (&el.args[0], &law_args) {
                (SExpr::Closure(c), Some(_)) => {
                    lower(&c.body, &sc, Ctx::Law, sink).map(|force| Law::User { force })
                }
                _ => None,
            },
        };
        if let (Some(law), Some(deflection)) = (law, deflection) {
            out.push(ir::Element {
                name: label,
                base: el.name.to_string(),
                doc: doc.clone(),
                law,
                multiplicity,
                deflection,
            });
        }
    }
    // An instance is left out only with an error that says why; this
    // guard keeps a gap in that reasoning from becoming a silent drop.
    if out.len() != combos.len() && errs.is_empty() && instance_errs.is_empty() {
        errs.push(
            el.name.span(),
            format!(
                "element `{}` declares {} instances but only {} could be lowered; this is a bug of the model compiler",
                el.name,
                combos.len(),
                out.len()
            ),
        );
    }
    errs.absorb_unique(instance_errs);
    for n in &index_names {
        if matches!(scope.names.get(n), Some(Sym::Index(_))) {
            scope.names.remove(n);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use quote::quote;

    fn errors_of(ts: proc_macro2::TokenStream) -> Vec<String> {
        let decl: ModelDecl = match syn::parse2(ts) {
            Ok(d) => d,
            Err(e) => return vec![e.to_string()],
        };
        match resolve(&decl) {
            Ok(_) => Vec::new(),
            Err(e) => e.into_iter().map(|e| e.to_string()).collect(),
        }
    }

    #[test]
    fn a_valid_model_resolves() {
        let errs = errors_of(quote! {
            struct M {
                params { m: f64 = 2.0, k: f64 = 3.0, b: f64 = 1 }
                derived { kk = 2.0 * k }
                inputs { u }
                dofs { x: m, th: m * b }
                elements {
                    s[side = -1.0, 1.0] * 2: spring(kk, x - u + side * b * th),
                    l: law(|d, v| k * d + v.powi(3), x.sin()),
                }
            }
        });
        assert!(errs.is_empty(), "{errs:?}");
    }

    #[test]
    fn independent_mistakes_are_all_reported() {
        let errs = errors_of(quote! {
            struct M {
                params { m: f64 = 2.0, k: f64 = abc, m: f64 = 1.0 }
                dofs { x: mm }
                elements {
                    a: sprung(k, x),
                    b: spring(k, x, x),
                    c: spring(k, 1.0 + m),
                    d: damper(k, xx),
                }
            }
        });
        let all = errs.join("\n");
        assert_eq!(errs.len(), 7, "{all}");
        assert!(all.contains("must be a number literal"), "{all}");
        assert!(all.contains("duplicate name `m`"), "{all}");
        assert!(
            all.contains("unknown parameter `mm`; did you mean `m`? declared parameters: `m`, `k`"),
            "{all}"
        );
        assert!(
            all.contains("unknown element kind `sprung`; did you mean `spring`?"),
            "{all}"
        );
        assert!(all.contains("`spring` takes 2 arguments"), "{all}");
        assert!(all.contains("involves no degree of freedom"), "{all}");
        assert!(
            all.contains("unknown degree of freedom `xx`; did you mean `x`?"),
            "{all}"
        );
    }

    #[test]
    fn a_dof_in_a_coefficient_is_rejected() {
        let errs = errors_of(quote! {
            struct M { params { m: f64 = 1.0 } dofs { x: m } elements { s: spring(x, x) } }
        });
        assert_eq!(errs.len(), 1);
        assert!(errs[0].contains("`x` is a degree of freedom"), "{errs:?}");
    }

    #[test]
    fn a_name_declared_with_two_kinds_is_reported_once() {
        let errs = errors_of(quote! {
            struct M {
                params { m: f64 = 1.0, k: f64 = 1.0, z: f64 = 0.5 }
                dofs { z: m }
                elements { s: spring(k * z, z) }
            }
        });
        assert_eq!(errs.len(), 1, "{errs:?}");
        assert!(
            errs[0].contains("duplicate name `z`: already declared as a parameter, declared here as a degree of freedom"),
            "{errs:?}"
        );
    }

    #[test]
    fn derived_quantities_see_only_those_above() {
        let errs = errors_of(quote! {
            struct M {
                params { m: f64 = 1.0 }
                derived { a = 2.0 * b, b = m, c = c + 1.0 }
                dofs { x: m }
                elements { s: spring(a + b, x) }
            }
        });
        assert_eq!(errs.len(), 2, "{errs:?}");
        assert!(
            errs[0].contains("derived quantity `b` is used before its declaration"),
            "{errs:?}"
        );
        assert!(
            errs[1].contains("derived quantity `c` refers to itself"),
            "{errs:?}"
        );
    }

    #[test]
    fn hints_name_the_kind_found_and_skip_unrelated_names() {
        let errs = errors_of(quote! {
            struct M {
                params { m: f64 = 1.0, k: f64 = 1.0, c: f64 = 1.0 }
                inputs { z0 }
                dofs { z: m, th: j }
                elements {
                    a: spring(k, z - z00),
                    b: spring(k, c, z),
                }
            }
        });
        assert_eq!(errs.len(), 3, "{errs:?}");
        assert_eq!(
            errs[0],
            "unknown parameter `j`; declared parameters: `m`, `k`, `c`"
        );
        assert_eq!(
            errs[1],
            "unknown input `z00`; did you mean `z0`? declared inputs: `z0`"
        );
        assert!(
            errs[2].ends_with("found 3; did you mean `spring_damper` or `quadratic_spring`?"),
            "{errs:?}"
        );
    }

    #[test]
    fn an_index_variable_shadowing_a_name_is_reported_once() {
        let errs = errors_of(quote! {
            struct M {
                params { m: f64 = 1.0, k: f64 = 1.0 }
                dofs { x: m }
                elements { s[k = -1.0, 1.0]: spring(k, x) }
            }
        });
        assert_eq!(errs.len(), 1, "{errs:?}");
        assert!(
            errs[0].contains("index variable `k` shadows a parameter"),
            "{errs:?}"
        );
    }
}
