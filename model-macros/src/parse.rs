//! Syntax of a model declaration: `syn::Parse` impls only, no meaning.
//!
//! ```text
//! model     := ("crate" "=" path ";")? attr* vis "struct" Ident "{" section* "}"
//! section   := "params" "{" list(param) "}" | "derived" "{" list(derived) "}"
//!            | "inputs" "{" list(input) "}" | "dofs" "{" list(dof) "}"
//!            | "externals" "{" list(external) "}" | "elements" "{" list(element) "}"
//!            | "roles" "{" list(role) "}"                  // each section at most once
//! list(x)   := (x ("," x)* ","?)?
//! param     := doc* Ident ":" Type "=" Expr                // Type `f64`, Expr a number literal
//! derived   := doc* Ident "=" Expr
//! input     := doc* Ident
//! dof       := doc* Ident ":" Expr                         // inertia
//! external  := doc* Ident ":" Type "{" list(Ident) "}"     // internal state names
//! element   := doc* Ident ("[" index (";" index)* ";"? "]")? ("*" IntLit)? ":" Ident "(" args ")"
//! index     := Ident "=" Expr ("," Expr)* ","?
//!            | "(" list(Ident) ")" "=" tuple ("," tuple)* ","?
//! tuple     := "(" list(Expr) ")"
//! args      := list(Expr)                                  // per kind; see `ir::Kind::args`
//!              // polynomial_spring: "[" list(Expr) "]" "," Expr
//!              // law: closure "," Expr ("," "potential" "=" "|" Ident "|" Expr)?
//! closure   := "|" Ident "," Ident "|" Expr                // deflection, rate
//! role      := ("bounce" | "lateral" | "roll" | "pitch" | "yaw") ":" Ident
//! ```
//! Expressions (`Expr`) are Rust expressions restricted, in validation,
//! to numbers, declared names, `+ - * /`, unary `-`, parentheses, the
//! functions `sin cos tan sqrt exp ln abs tanh atan signum` (called as
//! `f(x)` or `x.f()`), `x.powi(integer literal)` and `x.powf(e)`.
//! Every identifier is kept as parsed so that later passes can point at it.

use proc_macro2::{Span, TokenStream};
use syn::parse::{Parse, ParseStream};
use syn::punctuated::Punctuated;
use syn::{braced, bracketed, parenthesized, Attribute, Expr, Ident, Token, Type, Visibility};

use crate::suggest::closest;

/// Custom keywords of the language.
pub mod kw {
    syn::custom_keyword!(params);
    syn::custom_keyword!(derived);
    syn::custom_keyword!(inputs);
    syn::custom_keyword!(dofs);
    syn::custom_keyword!(elements);
    syn::custom_keyword!(externals);
    syn::custom_keyword!(roles);
}

/// The section names, in the order a model usually declares them.
const SECTIONS: [&str; 7] = [
    "params",
    "derived",
    "inputs",
    "dofs",
    "externals",
    "elements",
    "roles",
];

/// A whole `vehicle_model!` invocation.
pub struct ModelDecl {
    /// Path to the runtime crate (`::model_core` unless given).
    pub crate_path: Option<TokenStream>,
    pub attrs: Vec<Attribute>,
    pub vis: Visibility,
    pub name: Ident,
    pub sections: Vec<Section>,
}

/// One braced section of the model body.
pub enum Section {
    Params(Ident, Vec<ParamDecl>),
    Derived(Ident, Vec<DerivedDecl>),
    Inputs(Ident, Vec<InputDecl>),
    Dofs(Ident, Vec<DofDecl>),
    Elements(Ident, Vec<ElementDecl>),
    Externals(Ident, Vec<ExternalDecl>),
    Roles(Ident, Vec<RoleDecl>),
}

/// `role: dof`: what a degree of freedom is (`bounce: z_c`).
pub struct RoleDecl {
    pub role: Ident,
    pub dof: Ident,
}

/// `name: Type { state, ... }`: a stateful element implementation (a field
/// of the model) and the names of its internal states.
pub struct ExternalDecl {
    pub attrs: Vec<Attribute>,
    pub name: Ident,
    pub ty: Type,
    pub states: Vec<Ident>,
    /// Span of the state list braces.
    pub states_span: Span,
}

pub struct ParamDecl {
    pub attrs: Vec<Attribute>,
    pub name: Ident,
    pub ty: Type,
    pub default: Expr,
}

pub struct DerivedDecl {
    /// Doc comments are accepted for the reader; nothing is generated from them.
    #[allow(dead_code)]
    pub attrs: Vec<Attribute>,
    pub name: Ident,
    pub value: Expr,
}

pub struct InputDecl {
    pub attrs: Vec<Attribute>,
    pub name: Ident,
}

pub struct DofDecl {
    pub attrs: Vec<Attribute>,
    pub name: Ident,
    pub inertia: Expr,
}

/// `var = v1, v2, ...` or `(a, b) = (a1, b1), (a2, b2), ...`: each value
/// (tuple) gives one instance of the element.
pub struct IndexDecl {
    pub vars: Vec<Ident>,
    /// One entry per instance, each with one expression per variable.
    pub values: Vec<Vec<Expr>>,
}

pub struct ElementDecl {
    pub attrs: Vec<Attribute>,
    pub name: Ident,
    pub indices: Vec<IndexDecl>,
    pub multiplicity: Option<Expr>,
    pub kind: Ident,
    /// Span of the argument parentheses.
    pub args_span: Span,
    pub args: Vec<Expr>,
}

impl Parse for ModelDecl {
    fn parse(input: ParseStream<'_>) -> syn::Result<Self> {
        let crate_path = if input.peek(Token![crate]) && input.peek2(Token![=]) {
            input.parse::<Token![crate]>()?;
            input.parse::<Token![=]>()?;
            let mut path = TokenStream::new();
            while !input.peek(Token![;]) {
                if input.is_empty() {
                    return Err(input.error("expected `;` after the crate path"));
                }
                let tt: proc_macro2::TokenTree = input.parse()?;
                path.extend([tt]);
            }
            input.parse::<Token![;]>()?;
            Some(path)
        } else {
            None
        };
        let attrs = input.call(Attribute::parse_outer)?;
        let vis: Visibility = input.parse()?;
        input.parse::<Token![struct]>()?;
        let name: Ident = input.parse()?;
        let body;
        braced!(body in input);
        let mut sections = Vec::new();
        while !body.is_empty() {
            sections.push(body.parse()?);
        }
        if !input.is_empty() {
            return Err(input.error("unexpected tokens after the model body"));
        }
        Ok(Self {
            crate_path,
            attrs,
            vis,
            name,
            sections,
        })
    }
}

fn entries<T: Parse>(input: ParseStream<'_>) -> syn::Result<Vec<T>> {
    let content;
    braced!(content in input);
    let list = Punctuated::<T, Token![,]>::parse_terminated(&content)?;
    Ok(list.into_iter().collect())
}

impl Parse for Section {
    fn parse(input: ParseStream<'_>) -> syn::Result<Self> {
        let look = input.lookahead1();
        if look.peek(kw::params) {
            let k: kw::params = input.parse()?;
            Ok(Section::Params(
                Ident::new("params", k.span),
                entries(input)?,
            ))
        } else if look.peek(kw::derived) {
            let k: kw::derived = input.parse()?;
            Ok(Section::Derived(
                Ident::new("derived", k.span),
                entries(input)?,
            ))
        } else if look.peek(kw::inputs) {
            let k: kw::inputs = input.parse()?;
            Ok(Section::Inputs(
                Ident::new("inputs", k.span),
                entries(input)?,
            ))
        } else if look.peek(kw::dofs) {
            let k: kw::dofs = input.parse()?;
            Ok(Section::Dofs(Ident::new("dofs", k.span), entries(input)?))
        } else if look.peek(kw::elements) {
            let k: kw::elements = input.parse()?;
            Ok(Section::Elements(
                Ident::new("elements", k.span),
                entries(input)?,
            ))
        } else if look.peek(kw::externals) {
            let k: kw::externals = input.parse()?;
            Ok(Section::Externals(
                Ident::new("externals", k.span),
                entries(input)?,
            ))
        } else if look.peek(kw::roles) {
            let k: kw::roles = input.parse()?;
            Ok(Section::Roles(Ident::new("roles", k.span), entries(input)?))
        } else if input.peek(Ident) {
            let found: Ident = input.parse()?;
            let name = found.to_string();
            let hint = match closest(&name, SECTIONS.iter().copied()) {
                Some(c) => format!("; did you mean `{c}`? "),
                None => "; ".to_owned(),
            };
            let all: Vec<String> = SECTIONS.iter().map(|s| format!("`{s}`")).collect();
            Err(syn::Error::new(
                found.span(),
                format!(
                    "unknown section `{name}`{hint}sections are {}",
                    all.join(", ")
                ),
            ))
        } else {
            Err(look.error())
        }
    }
}

impl Parse for ExternalDecl {
    fn parse(input: ParseStream<'_>) -> syn::Result<Self> {
        let attrs = input.call(Attribute::parse_outer)?;
        let name = input.parse()?;
        input.parse::<Token![:]>()?;
        let ty = input.parse()?;
        let content;
        let brace = braced!(content in input);
        let states = Punctuated::<Ident, Token![,]>::parse_terminated(&content)?
            .into_iter()
            .collect();
        Ok(Self {
            attrs,
            name,
            ty,
            states,
            states_span: brace.span.join(),
        })
    }
}

impl Parse for RoleDecl {
    fn parse(input: ParseStream<'_>) -> syn::Result<Self> {
        let role = input.parse()?;
        input.parse::<Token![:]>()?;
        let dof = input.parse()?;
        Ok(Self { role, dof })
    }
}

impl Parse for ParamDecl {
    fn parse(input: ParseStream<'_>) -> syn::Result<Self> {
        let attrs = input.call(Attribute::parse_outer)?;
        let name = input.parse()?;
        input.parse::<Token![:]>()?;
        let ty = input.parse()?;
        input.parse::<Token![=]>()?;
        let default = input.parse()?;
        Ok(Self {
            attrs,
            name,
            ty,
            default,
        })
    }
}

impl Parse for DerivedDecl {
    fn parse(input: ParseStream<'_>) -> syn::Result<Self> {
        let attrs = input.call(Attribute::parse_outer)?;
        let name = input.parse()?;
        input.parse::<Token![=]>()?;
        let value = input.parse()?;
        Ok(Self { attrs, name, value })
    }
}

impl Parse for InputDecl {
    fn parse(input: ParseStream<'_>) -> syn::Result<Self> {
        let attrs = input.call(Attribute::parse_outer)?;
        let name = input.parse()?;
        Ok(Self { attrs, name })
    }
}

impl Parse for DofDecl {
    fn parse(input: ParseStream<'_>) -> syn::Result<Self> {
        let attrs = input.call(Attribute::parse_outer)?;
        let name = input.parse()?;
        input.parse::<Token![:]>()?;
        let inertia = input.parse()?;
        Ok(Self {
            attrs,
            name,
            inertia,
        })
    }
}

impl Parse for IndexDecl {
    fn parse(input: ParseStream<'_>) -> syn::Result<Self> {
        let tuple = input.peek(syn::token::Paren);
        let vars: Vec<Ident> = if tuple {
            let content;
            parenthesized!(content in input);
            Punctuated::<Ident, Token![,]>::parse_terminated(&content)?
                .into_iter()
                .collect()
        } else {
            vec![input.parse()?]
        };
        input.parse::<Token![=]>()?;
        let mut values = Vec::new();
        loop {
            if tuple {
                let content;
                parenthesized!(content in input);
                let vs: Vec<Expr> = Punctuated::<Expr, Token![,]>::parse_terminated(&content)?
                    .into_iter()
                    .collect();
                values.push(vs);
            } else {
                values.push(vec![input.parse()?]);
            }
            if !input.peek(Token![,]) {
                break;
            }
            input.parse::<Token![,]>()?;
            if input.is_empty() || input.peek(Token![;]) {
                break;
            }
        }
        Ok(Self { vars, values })
    }
}

impl Parse for ElementDecl {
    fn parse(input: ParseStream<'_>) -> syn::Result<Self> {
        let attrs = input.call(Attribute::parse_outer)?;
        let name = input.parse()?;
        let mut indices = Vec::new();
        if input.peek(syn::token::Bracket) {
            let content;
            bracketed!(content in input);
            let list = Punctuated::<IndexDecl, Token![;]>::parse_terminated(&content)?;
            indices = list.into_iter().collect();
        }
        let multiplicity = if input.peek(Token![*]) {
            input.parse::<Token![*]>()?;
            // A bare literal: anything longer would swallow the `:` after it.
            if !input.peek(syn::Lit) {
                let found: proc_macro2::TokenTree = input.parse()?;
                return Err(syn::Error::new_spanned(
                    &found,
                    format!(
                        "the multiplicity after `*` must be a positive integer literal, found `{found}`"
                    ),
                ));
            }
            Some(Expr::Lit(input.parse()?))
        } else {
            None
        };
        input.parse::<Token![:]>()?;
        let kind = input.parse()?;
        let content;
        let paren = parenthesized!(content in input);
        let args = Punctuated::<Expr, Token![,]>::parse_terminated(&content)?;
        Ok(Self {
            attrs,
            name,
            indices,
            multiplicity,
            kind,
            args_span: paren.span.join(),
            args: args.into_iter().collect(),
        })
    }
}

/// The doc text of a list of attributes, lines joined by spaces.
pub fn doc_text(attrs: &[Attribute]) -> String {
    let mut lines = Vec::new();
    for attr in attrs {
        if !attr.path().is_ident("doc") {
            continue;
        }
        if let syn::Meta::NameValue(nv) = &attr.meta {
            if let Expr::Lit(syn::ExprLit {
                lit: syn::Lit::Str(s),
                ..
            }) = &nv.value
            {
                lines.push(s.value().trim().to_owned());
            }
        }
    }
    lines.join(" ").trim().to_owned()
}

/// Splits a doc text `"car body mass [kg]"` into `("car body mass", "kg")`.
pub fn split_unit(doc: &str) -> (String, String) {
    let trimmed = doc.trim_end();
    if let Some(stripped) = trimmed.strip_suffix(']') {
        if let Some(open) = stripped.rfind('[') {
            let unit = stripped[open + 1..].trim().to_owned();
            let text = stripped[..open].trim_end().to_owned();
            return (text, unit);
        }
    }
    (trimmed.to_owned(), String::new())
}

#[cfg(test)]
mod tests {
    use super::*;
    use quote::quote;

    #[test]
    fn parses_a_small_model() {
        let m: ModelDecl = syn::parse2(quote! {
            /// A mass on a spring.
            pub struct Osc {
                params { /// mass [kg]
                    m: f64 = 1.0, k: f64 = 4.0 }
                inputs { u }
                dofs { x: m }
                elements {
                    s[side = -1.0, 1.0; e = 1.0] * 2: spring(k, x - u + side),
                }
            }
        })
        .expect("parses");
        assert_eq!(m.name, "Osc");
        assert_eq!(m.sections.len(), 4);
        let Section::Elements(_, els) = &m.sections[3] else {
            panic!("elements last")
        };
        assert_eq!(els[0].indices.len(), 2);
        assert_eq!(els[0].indices[0].values.len(), 2);
        assert_eq!(els[0].args.len(), 2);
        assert!(els[0].multiplicity.is_some());
    }

    #[test]
    fn unit_is_split_from_doc() {
        assert_eq!(
            split_unit("car body mass [kg]"),
            ("car body mass".into(), "kg".into())
        );
        assert_eq!(split_unit("no unit"), ("no unit".into(), String::new()));
    }

    #[test]
    fn a_multiplicity_must_be_a_literal() {
        let r = syn::parse2::<ModelDecl>(quote! {
            struct A { elements { s * n: spring(k, x) } }
        });
        let msg = r.err().map(|e| e.to_string()).unwrap_or_default();
        assert_eq!(
            msg,
            "the multiplicity after `*` must be a positive integer literal, found `n`"
        );
    }

    #[test]
    fn unknown_section_is_an_error() {
        let r = syn::parse2::<ModelDecl>(quote! { struct A { parms { } } });
        let msg = r.err().map(|e| e.to_string()).unwrap_or_default();
        assert!(
            msg.contains("unknown section `parms`; did you mean `params`?"),
            "{msg}"
        );
        let r = syn::parse2::<ModelDecl>(quote! { struct A { 3 { } } });
        let msg = r.err().map(|e| e.to_string()).unwrap_or_default();
        assert!(msg.contains("expected one of"), "{msg}");
    }
}
