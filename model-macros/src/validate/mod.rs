//! Resolution and validation: the parsed declaration becomes the IR.
//!
//! Every problem found is pushed into one [`Errors`] accumulator, with the
//! span of the offending tokens; independent mistakes are all reported.

mod checks;
mod elements;
mod lower;
mod symbols;

use std::collections::{HashMap, HashSet};

use proc_macro2::{Ident, Span};
use quote::{quote, ToTokens};

use crate::ir::{self, Expr};
use crate::parse::{doc_text, split_unit, ElementDecl, ModelDecl, Section};
use elements::resolve_element;
use lower::{lit_number, lower};
use symbols::{Ctx, Scope, Sym};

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

    /// Takes over the errors of the instances of one element: all of the
    /// first instance's, and of every later instance those its first did
    /// not report (as many times as it did). A mistake that does not
    /// depend on the instance is so reported once, however often it
    /// occurs in the declaration; an instance-dependent one, whose
    /// message names the instance, for every instance.
    pub fn absorb_instances(&mut self, instances: Vec<Errors>) {
        let mut it = instances.into_iter();
        let Some(first) = it.next() else {
            return;
        };
        let mut counts: HashMap<String, usize> = HashMap::new();
        for e in &first.all {
            *counts.entry(e.to_string()).or_default() += 1;
        }
        self.all.extend(first.all);
        for inst in it {
            let mut left = counts.clone();
            for e in inst.all {
                match left.get_mut(&e.to_string()) {
                    Some(n) if *n > 0 => *n -= 1,
                    _ => self.all.push(e),
                }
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
    let mut roles_d = Vec::new();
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
            Section::Roles(i, v) => {
                roles_d.extend(v.iter());
                ("roles", i)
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

    let defaults: Vec<f64> = params.iter().map(|p| p.default).collect();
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
        elements.extend(resolve_element(
            el,
            &mut scope,
            &external_names,
            &defaults,
            &mut errs,
        ));
    }

    checks::law_potentials(&elements, &defaults, &mut errs);
    let roles = checks::roles(&roles_d, &dofs, &mut errs);
    let crate_path = decl
        .crate_path
        .clone()
        .unwrap_or_else(|| quote!(::model_core));
    let model = ir::Model {
        crate_path,
        name: decl.name.clone(),
        vis: decl.vis.clone(),
        doc: doc_text(&decl.attrs),
        params,
        inputs,
        dofs,
        externals,
        elements,
        roles,
    };
    checks::state_constants(&model, &mut errs);
    errs.finish()?;
    Ok(model)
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
    fn a_mistake_repeated_in_one_element_is_reported_at_each_place_once() {
        let errs = errors_of(quote! {
            struct M {
                params { m: f64 = 1.0, k: f64 = 1.0 }
                dofs { x: m, y: m }
                elements { s[c = 1.0, y; e = 1.0, 2.0]: spring(k * zz * c, x + zz) }
            }
        });
        // `zz` twice, reported twice (not once per instance); `c` = `y`
        // in the two instances that have it.
        let zz = errs.iter().filter(|e| e.contains("`zz`")).count();
        assert_eq!(zz, 2, "{errs:?}");
        let named: Vec<&String> = errs.iter().filter(|e| e.contains("in instance")).collect();
        assert_eq!(named.len(), 2, "{errs:?}");
        assert!(named[0].contains("in instance `s[c=y;e=1]`"), "{errs:?}");
        assert!(named[1].contains("in instance `s[c=y;e=2]`"), "{errs:?}");
        assert_eq!(errs.len(), 4, "{errs:?}");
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
