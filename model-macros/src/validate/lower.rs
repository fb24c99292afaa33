//! Lowering: a parsed expression becomes an IR expression, every name
//! resolved in its context.

use proc_macro2::Span;
use quote::ToTokens;
use syn::spanned::Spanned;
use syn::{Expr as SExpr, Ident};

use super::symbols::{allowed, backticked, did_you_mean, suggest, Ctx, Scope, Sym};
use super::Errors;
use crate::ir::{BinOp, DofId, Expr, InputId, ParamId};
use crate::sym::Func;

pub(super) fn lit_number(e: &SExpr) -> Option<f64> {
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

pub(super) fn lit_int(e: &SExpr) -> Option<i64> {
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

pub(super) fn func_by_name(name: &str) -> Option<Func> {
    Func::ALL.iter().copied().find(|f| f.name() == name)
}

pub(super) fn func_list() -> String {
    let mut names: Vec<&str> = Func::ALL.iter().map(|f| f.name()).collect();
    names.extend(["powi", "powf"]);
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Lowers one expression. Returns `None` after reporting an error.
pub(super) fn lower(e: &SExpr, scope: &Scope<'_>, ctx: Ctx, errs: &mut Errors) -> Option<Expr> {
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
                syn::BinOp::BitXor(_) => {
                    // Both sides may hold further carets.
                    lower(&b.left, scope, ctx, errs);
                    errs.push_spanned(&b.op, power_hint(&b.left, &b.right));
                    lower(&b.right, scope, ctx, errs);
                    return None;
                }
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

/// `x ^ 2` is an exclusive or in Rust: the power it meant. `^` binds
/// more loosely than `* / + -`, so `k * x ^ 2 + c` parsed as
/// `(k * x) ^ (2 + c)`: the power joins the operand just left of the
/// caret and the one just right of it.
fn power_hint(base: &SExpr, exponent: &SExpr) -> String {
    let text = |e: &SExpr| e.to_token_stream().to_string().replace(' ', "");
    let b = rightmost(base);
    let e = leftmost(exponent);
    let bt = match b {
        SExpr::Path(_)
        | SExpr::Lit(_)
        | SExpr::Paren(_)
        | SExpr::MethodCall(_)
        | SExpr::Call(_) => text(b),
        _ => format!("({})", text(b)),
    };
    let call = match lit_int(e) {
        Some(_) => format!("{bt}.powi({})", text(e)),
        None => format!("{bt}.powf({})", text(e)),
    };
    format!(
        "`^` is not a power in Rust (it is an exclusive or, and binds more loosely than `*` and `+`); write `{call}` for `{}^{}`",
        text(b),
        text(e)
    )
}

fn rightmost(e: &SExpr) -> &SExpr {
    match e {
        SExpr::Binary(b) => rightmost(&b.right),
        _ => e,
    }
}

fn leftmost(e: &SExpr) -> &SExpr {
    match e {
        SExpr::Binary(b) => leftmost(&b.left),
        _ => e,
    }
}

#[allow(clippy::too_many_arguments)]
pub(super) fn lower_call(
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

pub(super) fn lower_name(
    ident: &Ident,
    scope: &Scope<'_>,
    ctx: Ctx,
    errs: &mut Errors,
) -> Option<Expr> {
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
                let bad = match ctx {
                    Ctx::Deflection => None,
                    Ctx::Coefficient | Ctx::Law => {
                        contains_dof(&value).then_some("a degree of freedom")
                    }
                    Ctx::Derived | Ctx::Inertia => (contains_dof(&value) || contains_input(&value))
                        .then_some("a degree of freedom or an input"),
                };
                if let Some(what) = bad {
                    let inst = scope
                        .instance
                        .as_ref()
                        .map(|i| format!(" in instance `{i}`"))
                        .unwrap_or_default();
                    errs.push(
                        ident.span(),
                        format!(
                            "index variable `{name}` stands for an expression of {what}{inst}, which cannot appear in {}; use the index variable in the deflection, or give this index value a parameter",
                            ctx.place()
                        ),
                    );
                    return None;
                }
                value
            }
        }),
        Some(&s) => {
            // Where the name could appear instead.
            let elsewhere = match s {
                Sym::Input(_) => {
                    "; inputs can appear in deflections, element coefficients and force laws"
                }
                Sym::Dof(_) => "; degrees of freedom can appear in deflections",
                _ => "",
            };
            let allowed_here = match ctx {
                Ctx::Derived => format!(
                    "parameters, derived quantities declared above and numbers{elsewhere}"
                ),
                Ctx::Inertia => format!("parameters, derived quantities and numbers{elsewhere}"),
                Ctx::Coefficient => "parameters, derived quantities, inputs, index variables and numbers; a coefficient cannot follow the state: put the state dependence into the deflection, or write the force as a function of the deflection and its rate with `law(|d, v| ...)`".to_owned(),
                Ctx::Law => {
                    let args = match &scope.law_args {
                        Some((d, v)) if v.is_empty() => format!("the closure argument `{d}` (deflection), "),
                        Some((d, v)) => format!("the closure arguments `{d}` (deflection) and `{v}` (its rate), "),
                        None => String::new(),
                    };
                    format!("{args}parameters, derived quantities, inputs, index variables and numbers; a law sees the state only through its deflection and rate, so a force of another coordinate needs an element of its own")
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
pub(super) fn unknown_name(name: &str, scope: &Scope<'_>, ctx: Ctx) -> String {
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

pub(super) fn contains_input(e: &Expr) -> bool {
    match e {
        Expr::Input(_) => true,
        Expr::Num(_) | Expr::Param(_) | Expr::Dof(_) | Expr::Deflection | Expr::Rate => false,
        Expr::Neg(a) | Expr::Func(_, a) | Expr::Powi(a, _) => contains_input(a),
        Expr::Bin(_, a, b) | Expr::Powf(a, b) => contains_input(a) || contains_input(b),
    }
}

pub(super) fn contains_dof(e: &Expr) -> bool {
    match e {
        Expr::Dof(_) => true,
        Expr::Num(_) | Expr::Param(_) | Expr::Input(_) | Expr::Deflection | Expr::Rate => false,
        Expr::Neg(a) | Expr::Func(_, a) | Expr::Powi(a, _) => contains_dof(a),
        Expr::Bin(_, a, b) | Expr::Powf(a, b) => contains_dof(a) || contains_dof(b),
    }
}
