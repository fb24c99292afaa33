//! Differential fuzzing of the compiler: random declarations go through
//! the macro's passes (parse, validate, IR, symbolic equations, evaluation
//! form), and the generated right-hand side, Jacobians, element forces and
//! energy are compared at random states with [`interp`], which reads the
//! declaration's virtual-work formulas straight from the parse tree.
//!
//! A declaration the interpreter finds invalid (a degree of freedom in a
//! coefficient, through an index value) must be rejected, with an error
//! naming each offending instance; a valid one must keep every instance.

mod gen;
mod interp;

use std::time::Instant;

use interp::{Dual, Interp, Scalar};

use crate::parse::ModelDecl;
use crate::sym::{eval, Var};

/// Models per run.
const MODELS: usize = 600;
/// Random states per model.
const POINTS: usize = 3;
/// Relative tolerance, against `max(|a|, |b|, 1)`.
const TOL: f64 = 1e-10;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= TOL * a.abs().max(b.abs()).max(1.0)
}

#[test]
fn generated_equations_match_a_direct_interpreter() {
    let seed = std::env::var("FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0x5eed_ca4b_0d1e_u64);
    let mut rng = gen::Rng(seed);
    let start = Instant::now();
    let (mut rejected, mut instances) = (0, 0);
    for k in 0..MODELS {
        let src = gen::declaration(&mut rng, k);
        let decl: ModelDecl =
            syn::parse_str(&src).unwrap_or_else(|e| panic!("model {k} does not parse: {e}\n{src}"));
        let it = Interp::new(&decl);
        let invalid = it.invalid_instances(gen::INPUTS_IN_COEFFICIENTS);
        let model = match crate::validate::resolve(&decl) {
            Err(e) => {
                let msgs: Vec<String> = e.into_iter().map(|e| e.to_string()).collect();
                assert!(
                    !invalid.is_empty(),
                    "model {k}: a valid declaration is rejected: {msgs:#?}\n{src}"
                );
                for name in &invalid {
                    let tag = format!("in instance `{name}`");
                    assert!(
                        msgs.iter().any(|m| m.contains(&tag)),
                        "model {k}: no error names the invalid instance `{name}`: {msgs:#?}\n{src}"
                    );
                }
                rejected += 1;
                continue;
            }
            Ok(m) => m,
        };
        assert!(
            invalid.is_empty(),
            "model {k}: accepted although the instances {invalid:?} use a degree of freedom in a coefficient\n{src}"
        );
        let names: Vec<&str> = model.elements.iter().map(|e| e.name.as_str()).collect();
        let want: Vec<&str> = it.instances.iter().map(|i| i.name.as_str()).collect();
        assert_eq!(names, want, "model {k}: element instances\n{src}");
        instances += names.len();
        let eq = crate::equations::build(&model).into_eval_form();
        let p: Vec<f64> = model.params.iter().map(|p| p.default).collect();
        let nq = model.dofs.len();
        let nu = model.inputs.len();
        for _ in 0..POINTS {
            let q: Vec<f64> = (0..nq).map(|_| rng.uniform(-0.6, 0.6)).collect();
            let qd: Vec<f64> = (0..nq).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let u: Vec<f64> = (0..nu).map(|_| rng.uniform(-0.3, 0.3)).collect();
            let ud: Vec<f64> = (0..nu).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let env = |v: Var| match v {
                Var::Q(i) => q[i],
                Var::Qd(i) => qd[i],
                Var::U(j) => u[j],
                Var::Ud(j) => ud[j],
                Var::P(k) => p[k],
                other => panic!("unexpected variable {other:?}"),
            };
            let at = |id| eval(&eq.arena, id, &env);
            let want = it.point(&q, &qd, &u, &ud, &p);
            let ctx = || format!("model {k} at q={q:?} qd={qd:?} u={u:?} ud={ud:?}\n{src}");
            for (r, w) in want.rhs.iter().enumerate() {
                let g = at(eq.rhs[r]);
                assert!(close(g, *w), "rhs[{r}]: {g} vs {w}, {}", ctx());
            }
            for (e, w) in want.element_forces.iter().enumerate() {
                let g = at(eq.element_forces[e]);
                assert!(close(g, *w), "element force {e}: {g} vs {w}, {}", ctx());
            }
            let g = at(eq.energy);
            assert!(
                close(g, want.energy),
                "energy: {g} vs {}, {}",
                want.energy,
                ctx()
            );
            // Jacobians: one dual pass per column.
            let lift = |v: &[f64], seed: Option<usize>| -> Vec<Dual<f64>> {
                v.iter()
                    .enumerate()
                    .map(|(i, x)| Dual::seed(*x, f64::from(u8::from(Some(i) == seed))))
                    .collect()
            };
            let column = |which: usize, c: usize| {
                let s = |w: usize| (w == which).then_some(c);
                it.point(
                    &lift(&q, s(0)),
                    &lift(&qd, s(1)),
                    &lift(&u, s(2)),
                    &lift(&ud, s(3)),
                    &p,
                )
                .rhs
            };
            for c in 0..2 * nq {
                let col = if c < nq {
                    column(0, c)
                } else {
                    column(1, c - nq)
                };
                for (r, w) in col.iter().enumerate() {
                    let g = at(eq.jac[r][c]);
                    assert!(
                        close(g, w.d.val()),
                        "jacobian[{r}][{c}]: {g} vs {}, {}",
                        w.d,
                        ctx()
                    );
                }
            }
            for j in 0..nu {
                for (which, jac, label) in
                    [(2, &eq.jac_u, "d rhs/du"), (3, &eq.jac_ud, "d rhs/du'")]
                {
                    for (r, w) in column(which, j).iter().enumerate() {
                        let g = at(jac[r][j]);
                        assert!(
                            close(g, w.d.val()),
                            "{label}[{r}][{j}]: {g} vs {}, {}",
                            w.d,
                            ctx()
                        );
                    }
                }
            }
        }
    }
    let took = start.elapsed();
    eprintln!(
        "fuzz: {MODELS} models ({rejected} rejected as invalid, {instances} element instances), {POINTS} states each, in {took:.2?}"
    );
    assert!(rejected > 0 && rejected < MODELS / 4, "{rejected} rejected");
}
