//! The `vehicle_model!` procedural macro of carbody.
//!
//! A model is declared once: parameters with defaults, inputs, degrees of
//! freedom with their inertia, and force elements acting on deflections.
//! The macro works in passes, each a module:
//!
//! 1. `parse`: syntax only (`syn::Parse`);
//! 2. `validate`: names resolved, every mistake collected with its span;
//! 3. `ir`: the resolved model, references as typed indices;
//! 4. `sym` and `equations`: the symbolic equations of motion from
//!    virtual work, simplified and differentiated, then rewritten into an
//!    evaluation form (parameter-only coefficients grouped, like terms
//!    combined, Horner's scheme);
//! 5. `codegen`: monomorphized `impl Model` on nalgebra fixed sizes.
//!
//! The macro is normally used through `carbody::vehicle_model!`, which
//! points the generated code at carbody's re-export of the runtime; used
//! directly, the generated code refers to `::model_core`, or to the path
//! given as `crate = some::path;` before the model.

mod codegen;
mod equations;
#[cfg(test)]
mod fuzz;
mod ir;
mod parse;
mod suggest;
mod sym;
mod validate;

use proc_macro::TokenStream;

/// Declares a vehicle model and generates its equations.
///
/// See the carbody crate documentation for the language.
#[proc_macro]
pub fn vehicle_model(input: TokenStream) -> TokenStream {
    expand(input.into()).into()
}

fn expand(input: proc_macro2::TokenStream) -> proc_macro2::TokenStream {
    let decl: parse::ModelDecl = match syn::parse2(input.clone()) {
        Ok(d) => d,
        Err(e) => {
            let (name, vis) = declared_name(input);
            return codegen::fallback(name.as_ref(), vis.as_ref(), e);
        }
    };
    match validate::resolve(&decl) {
        Ok(model) => {
            let eq = equations::build(&model).into_eval_form();
            codegen::generate(&model, &eq)
        }
        Err(e) => codegen::fallback(Some(&decl.name), Some(&decl.vis), e),
    }
}

/// The name and visibility of the model in a declaration that does not
/// parse (`[vis] struct Name` at the top level), so that the placeholder
/// struct keeps uses of the model from piling up further errors.
fn declared_name(
    input: proc_macro2::TokenStream,
) -> (Option<proc_macro2::Ident>, Option<syn::Visibility>) {
    use proc_macro2::TokenTree;
    let tokens: Vec<TokenTree> = input.into_iter().collect();
    for (k, t) in tokens.iter().enumerate() {
        let TokenTree::Ident(kw) = t else { continue };
        if kw != "struct" {
            continue;
        }
        let Some(TokenTree::Ident(name)) = tokens.get(k + 1) else {
            return (None, None);
        };
        // The visibility: from a `pub` right before `struct` (with its
        // optional restriction group).
        let start = (0..k)
            .rev()
            .find(|&i| matches!(&tokens[i], TokenTree::Ident(p) if p == "pub"));
        let vis = start.and_then(|i| {
            let ts: proc_macro2::TokenStream = tokens[i..k].iter().cloned().collect();
            syn::parse2::<syn::Visibility>(ts).ok()
        });
        return (Some(name.clone()), vis);
    }
    (None, None)
}

/// Expansion of a declaration as formatted Rust source (for snapshots).
#[allow(dead_code)]
#[cfg(test)]
fn expand_pretty(input: proc_macro2::TokenStream) -> String {
    let out = expand(input);
    match syn::parse2::<syn::File>(out.clone()) {
        Ok(f) => prettyplease::unparse(&f),
        Err(_) => out.to_string(),
    }
}

#[cfg(test)]
mod snapshot;
