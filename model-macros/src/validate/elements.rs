//! Element expansion: index sets into instances, and each instance's
//! arguments into its force law.

use quote::{quote, ToTokens};
use syn::spanned::Spanned;
use syn::Expr as SExpr;

use super::lower::{contains_dof, lit_int, lit_number, lower};
use super::symbols::{backticked, did_you_mean, suggest, Ctx, Scope, Sym};
use super::Errors;
use crate::ir::{self, Expr, Kind, Law};
use crate::parse::{doc_text, ElementDecl};
use crate::suggest::distance;

pub(super) fn resolve_element(
    el: &ElementDecl,
    scope: &mut Scope<'_>,
    externals: &[String],
    defaults: &[f64],
    errs: &mut Errors,
) -> Vec<ir::Element> {
    let name = el.kind.to_string();
    let Some(kind) = Kind::from_name(&name) else {
        let hint = did_you_mean(suggest(&name, Kind::names()));
        errs.push(
            el.kind.span(),
            format!(
                "unknown element kind `{name}`{hint}available kinds: {}",
                backticked(Kind::names())
            ),
        );
        return Vec::new();
    };
    let arg_names = kind.args();
    // A `law` may end in `potential = |d| ...`.
    let potential_arg = match (kind, el.args.get(2)) {
        (Kind::Law, Some(SExpr::Assign(a))) => Some(a),
        _ => None,
    };
    let given = el.args.len() - usize::from(potential_arg.is_some());
    if given != arg_names.len() {
        // A related kind that takes as many arguments: `spring(k, c, x)`
        // is probably a `spring_damper`.
        let mut related: Vec<&str> = Kind::names()
            .filter(|k| {
                Kind::from_name(k).map_or(0, |k| k.args().len()) == el.args.len()
                    && (k.contains(name.as_str()) || name.contains(k))
            })
            .collect();
        related.sort_by_key(|k| distance(&name, k));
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
        let extra = if kind == Kind::Law {
            ", and optionally `potential = |d| ...`"
        } else {
            ""
        };
        errs.push(
            el.args_span,
            format!(
                "`{name}` takes {} arguments ({}{extra}), found {}{hint}",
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

    let user_law = kind == Kind::Law;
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
    let mut instance_errs: Vec<Errors> = Vec::new();
    for (combo, combo_labels) in &combos {
        instance_errs.push(Errors::default());
        let Some(sink) = instance_errs.last_mut() else {
            continue;
        };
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
        let defl_arg = &el.args[arg_names.len() - 1];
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
        let law = match kind {
            Kind::Spring => coef(0, sink).map(|k| Law::Spring { k }),
            Kind::Torsion => coef(0, sink).map(|k| Law::Torsion { k }),
            Kind::Damper => coef(0, sink).map(|c| Law::Damper { c }),
            Kind::Force => coef(0, sink).map(|f| Law::Force { f }),
            Kind::QuadraticSpring => {
                let k = coef(0, sink);
                let a = coef(1, sink);
                k.zip(a).map(|(k, a)| Law::QuadraticSpring { k, a })
            }
            Kind::SpringDamper => {
                let k = coef(0, sink);
                let c = coef(1, sink);
                k.zip(c).map(|(k, c)| Law::SpringDamper { k, c })
            }
            Kind::QuadraticSpringDamper => {
                let k = coef(0, sink);
                let a = coef(1, sink);
                let c = coef(2, sink);
                k.zip(a)
                    .zip(c)
                    .map(|((k, a), c)| Law::QuadraticSpringDamper { k, a, c })
            }
            Kind::PolynomialSpring => match &el.args[0] {
                SExpr::Array(arr) if !arr.elems.is_empty() => {
                    let ks: Vec<Option<Expr>> = arr
                        .elems
                        .iter()
                        .map(|k| lower(k, &sc, Ctx::Coefficient, sink))
                        .collect();
                    ks.into_iter()
                        .collect::<Option<Vec<Expr>>>()
                        .map(|k| Law::PolynomialSpring { k })
                }
                SExpr::Array(arr) => {
                    sink.push_spanned(
                        arr,
                        "`polynomial_spring` needs at least one coefficient: `[k1, k2, ...]` gives the force `k1 d + k2 d^2 + ...`",
                    );
                    None
                }
                other => {
                    sink.push_spanned(
                        other,
                        format!(
                            "the first argument of `polynomial_spring` must be the list of coefficients `[k1, k2, ...]` (force `k1 d + k2 d^2 + ...`), found `{}`; e.g. `polynomial_spring([{}], d)`",
                            other.to_token_stream(),
                            other.to_token_stream()
                        ),
                    );
                    None
                }
            },
            Kind::BumpStop | Kind::BumpStopUpper | Kind::BumpStopLower => {
                let k = coef(0, sink);
                let gap = coef(1, sink);
                for (e, what, v) in [(&el.args[0], "stiffness", &k), (&el.args[1], "gap", &gap)] {
                    if let Some(x) = v.as_ref().and_then(|v| v.value(defaults)) {
                        if !(x.is_finite() && x >= 0.0) {
                            sink.push_spanned(
                                e,
                                format!(
                                    "the {what} of `{name}` is {x} with the default parameters; it must be a non-negative number"
                                ),
                            );
                        }
                    }
                }
                let side = match kind {
                    Kind::BumpStopUpper => ir::StopSide::Upper,
                    Kind::BumpStopLower => ir::StopSide::Lower,
                    _ => ir::StopSide::Both,
                };
                k.zip(gap).map(|(k, gap)| Law::BumpStop { k, gap, side })
            }
            Kind::Stateful => {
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
            Kind::Law => match (&el.args[0], &law_args) {
                (SExpr::Closure(c), Some(_)) => {
                    let force = lower(&c.body, &sc, Ctx::Law, sink);
                    let potential = potential_arg.map(|p| lower_potential(p, &sc, sink));
                    match potential {
                        Some(None) => None,
                        Some(Some(v)) => force.map(|force| Law::User {
                            force,
                            potential: Some(v),
                        }),
                        None => force.map(|force| Law::User {
                            force,
                            potential: None,
                        }),
                    }
                }
                _ => None,
            },
        };
        if let (Some(law), Some(deflection)) = (law, deflection) {
            out.push(ir::Element {
                potential_span: potential_arg.map(|p| p.span()),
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
    if out.len() != combos.len() && errs.is_empty() && instance_errs.iter().all(Errors::is_empty) {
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
    errs.absorb_instances(instance_errs);
    for n in &index_names {
        if matches!(scope.names.get(n), Some(Sym::Index(_))) {
            scope.names.remove(n);
        }
    }
    out
}

/// `potential = |d| V(d)` of a user law: the name must be `potential`,
/// the closure of the deflection alone.
fn lower_potential(p: &syn::ExprAssign, sc: &Scope<'_>, errs: &mut Errors) -> Option<Expr> {
    let named = matches!(&*p.left, SExpr::Path(l) if l.path.is_ident("potential"));
    if !named {
        errs.push_spanned(
            &p.left,
            format!(
                "unknown argument `{}` of `law`; the optional third argument is `potential = |d| ...`",
                p.left.to_token_stream()
            ),
        );
        return None;
    }
    let SExpr::Closure(c) = &*p.right else {
        errs.push_spanned(
            &p.right,
            format!(
                "the potential of `law` must be a closure of the deflection, found `{}`; e.g. `potential = |d| 0.5 * k * d.powi(2)`",
                p.right.to_token_stream()
            ),
        );
        return None;
    };
    let arg = match c.inputs.iter().collect::<Vec<_>>().as_slice() {
        [syn::Pat::Ident(pi)] => pi.ident.to_string(),
        _ => {
            let (or1, inputs, or2) = (&c.or1_token, &c.inputs, &c.or2_token);
            errs.push_spanned(
                &quote!(#or1 #inputs #or2),
                format!(
                    "the potential takes 1 argument (the deflection), found {}; write it as `potential = |d| ...`",
                    c.inputs.len()
                ),
            );
            return None;
        }
    };
    let ps = Scope {
        names: sc.names.clone(),
        ambiguous: sc.ambiguous.clone(),
        derived: sc.derived.clone(),
        index_values: sc.index_values,
        // No rate: a potential depends on the deflection alone.
        law_args: Some((arg, String::new())),
        instance: sc.instance.clone(),
    };
    lower(&c.body, &ps, Ctx::Law, errs)
}
