//! Compile-time cost of `vehicle_model!`: the macro's passes (parse,
//! validate, symbolic equations, code generation) run in-process on the
//! declaration of the paper's 3-DOF model, read from its source file.
//!
//! The passes are the macro crate's own modules, included by path: a
//! proc-macro crate cannot be linked as a library.

#![allow(
    dead_code,
    unused_imports,
    unreachable_pub,
    missing_debug_implementations
)]

#[path = "../model-macros/src/codegen.rs"]
mod codegen;
#[path = "../model-macros/src/equations.rs"]
mod equations;
#[path = "../model-macros/src/ir.rs"]
mod ir;
#[path = "../model-macros/src/parse.rs"]
mod parse;
#[path = "../model-macros/src/suggest.rs"]
mod suggest;
#[path = "../model-macros/src/sym/mod.rs"]
mod sym;
#[path = "../model-macros/src/validate/mod.rs"]
mod validate;

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use proc_macro2::TokenStream;

/// The tokens of the `vehicle_model!` invocation in a source file.
fn declaration(path: &str) -> TokenStream {
    let src = std::fs::read_to_string(path).expect("model source");
    let file: syn::File = syn::parse_file(&src).expect("parses");
    for item in file.items {
        if let syn::Item::Macro(m) = item {
            let body = m.mac.tokens;
            return quote::quote!(crate = ::model_core; #body);
        }
    }
    panic!("no model declaration in {path}");
}

fn expand(tokens: TokenStream) -> TokenStream {
    let decl: parse::ModelDecl = syn::parse2(tokens).expect("parses");
    let model = validate::resolve(&decl).expect("valid");
    let eq = equations::build(&model);
    codegen::generate(&model, &eq)
}

fn bench(c: &mut Criterion) {
    let three = declaration(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/src/models/three_dof.rs"
    ));
    c.bench_function("expand/three_dof", |b| {
        b.iter(|| expand(black_box(three.clone())))
    });
    let ten_path = concat!(env!("CARGO_MANIFEST_DIR"), "/src/models/ten_dof.rs");
    if std::path::Path::new(ten_path).exists() {
        let ten = declaration(ten_path);
        c.bench_function("expand/ten_dof", |b| {
            b.iter(|| expand(black_box(ten.clone())))
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
