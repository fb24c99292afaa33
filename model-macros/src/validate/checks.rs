//! Checks across the resolved model, after every name is known: they use
//! the spans the IR keeps.

use std::collections::HashMap;

use proc_macro2::Ident;

use super::symbols::{backticked, did_you_mean, suggest};
use super::Errors;
use crate::equations::{lower, DEFLECTION, RATE};
use crate::ir::{self, DofId, Law, ROLE_NAMES};
use crate::parse::RoleDecl;
use crate::sym::{eval, Arena, Var};

/// Deflections at which a declared potential is compared with its law.
const PROBES: [f64; 5] = [-0.9, -0.35, 0.2, 0.6, 1.1];

/// A `law` with `potential = |d| V` must have `dV/dd = f(d, 0)`, the
/// conservative part of its force, or `energy()` would be wrong. Checked
/// with the default parameters and the inputs at zero, at a few
/// deflections.
pub(super) fn law_potentials(elements: &[ir::Element], defaults: &[f64], errs: &mut Errors) {
    for el in elements {
        let (
            Law::User {
                force,
                potential: Some(p),
            },
            Some(span),
        ) = (&el.law, el.potential_span)
        else {
            continue;
        };
        let mut a = Arena::new();
        let f = lower(&mut a, force);
        let zero = a.num(0.0);
        let f0 = a.substitute(f, &|v| (v == RATE).then_some(zero));
        let v = lower(&mut a, p);
        let dv = a.diff(v, DEFLECTION);
        for d in PROBES {
            let env = |x: Var| match x {
                Var::P(k) => defaults.get(k).copied().unwrap_or(0.0),
                x if x == DEFLECTION => d,
                _ => 0.0,
            };
            let (want, got) = (eval(&a, f0, &env), eval(&a, dv, &env));
            if !(want.is_finite() && got.is_finite()) {
                continue;
            }
            if (want - got).abs() > 1e-8 * want.abs().max(got.abs()).max(1.0) {
                errs.push(
                    span,
                    format!(
                        "the potential of `{}` does not match its force: dV/dd = {got:.6} but f(d, 0) = {want:.6} at d = {d} with the default parameters and inputs at zero; the potential must satisfy dV/dd = f(d, 0), e.g. `potential = |d| 0.5 * k * d.powi(2)` for the force `k * d`",
                        el.name
                    ),
                );
                break;
            }
        }
    }
}

/// Resolves a `roles { role: dof, ... }` section: each role known and
/// given once, each DOF declared and given at most one role.
pub(super) fn roles(
    decls: &[&RoleDecl],
    dofs: &[ir::Dof],
    errs: &mut Errors,
) -> [Option<DofId>; 5] {
    let mut out: [Option<DofId>; 5] = [None; 5];
    // The role already given to each DOF, and the DOF of each role.
    let mut role_of: HashMap<usize, &Ident> = HashMap::new();
    let mut given: [Option<&Ident>; 5] = [None; 5];
    for r in decls {
        let role = r.role.to_string();
        let slot = ROLE_NAMES.iter().position(|n| *n == role);
        if slot.is_none() {
            errs.push(
                r.role.span(),
                format!(
                    "unknown role `{role}`{}roles are {}",
                    did_you_mean(suggest(&role, ROLE_NAMES)),
                    backticked(ROLE_NAMES)
                ),
            );
        }
        let dof = r.dof.to_string();
        let id = dofs.iter().position(|d| d.name == dof);
        if id.is_none() {
            let names: Vec<String> = dofs.iter().map(|d| d.name.to_string()).collect();
            errs.push(
                r.dof.span(),
                format!(
                    "unknown degree of freedom `{dof}` in `roles`{}declared degrees of freedom: {}",
                    did_you_mean(suggest(&dof, names.iter().map(String::as_str))),
                    backticked(names.iter().map(String::as_str))
                ),
            );
        }
        if let Some(s) = slot {
            match given[s] {
                Some(first) => errs.push(
                    r.role.span(),
                    format!(
                        "role `{role}` is given twice; it already names `{first}`, and a role names one degree of freedom"
                    ),
                ),
                None => given[s] = Some(&r.dof),
            }
        }
        if let (Some(s), Some(i)) = (slot, id) {
            match role_of.get(&i) {
                Some(first) => errs.push(
                    r.dof.span(),
                    format!(
                        "degree of freedom `{dof}` is given two roles, `{first}` and `{role}`; a degree of freedom has at most one role"
                    ),
                ),
                None => {
                    role_of.insert(i, &r.role);
                    if out[s].is_none() {
                        out[s] = Some(DofId(i));
                    }
                }
            }
        }
    }
    out
}

/// The associated items generated on every model, which a state-index
/// constant must not shadow, with what each is.
const RESERVED: [(&str, &str); 17] = [
    ("NQ", "the number of degrees of freedom"),
    ("NX", "the number of state components"),
    ("NU", "the number of inputs"),
    ("NP", "the number of parameters"),
    ("NE", "the number of element instances"),
    ("ELEMENT_NAMES", "the element names"),
    ("ELEMENT_DOCS", "the element docs"),
    ("DOF_UNITS", "the DOF units"),
    ("DOF_DOCS", "the DOF docs"),
    ("INPUT_UNITS", "the input units"),
    ("INPUT_DOCS", "the input docs"),
    ("NAME", "the model name of `Model`"),
    ("DOF_NAMES", "the DOF names of `Model`"),
    ("STATE_NAMES", "the state names of `Model`"),
    ("INPUT_NAMES", "the input names of `Model`"),
    ("PARAMS", "the parameter list of `Model`"),
    ("ROLES", "the roles of `Model`"),
];

/// Every state-index constant ([`ir::Model::state_constants`]) must have a
/// name of its own.
pub(super) fn state_constants(m: &ir::Model, errs: &mut Errors) {
    let mut taken: HashMap<String, String> = RESERVED
        .iter()
        .map(|(n, what)| ((*n).to_owned(), (*what).to_owned()))
        .collect();
    let mut origins = std::collections::HashSet::new();
    for c in m.state_constants() {
        // A DOF declared twice is reported as such already.
        if !origins.insert(c.origin.clone()) {
            continue;
        }
        match taken.get(&c.name) {
            Some(prev) => errs.push(
                c.span,
                format!(
                    "{} generates the state-index constant `{}`, which is already {prev}; rename {}",
                    c.origin, c.name, c.subject
                ),
            ),
            None => {
                taken.insert(c.name.clone(), c.doc.clone());
            }
        }
    }
}
