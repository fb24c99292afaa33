//! Random declarations: DOFs, inputs, parameters, derived quantities,
//! element kinds, multiplicities, index sets (plain, tuples, products,
//! values naming DOFs and inputs) and nonlinear deflections.

/// Whether the language accepts inputs in coefficients and force laws.
pub const INPUTS_IN_COEFFICIENTS: bool = true;

/// SplitMix64: small, seeded, reproducible.
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }

    pub fn chance(&mut self, p: f64) -> bool {
        self.uniform(0.0, 1.0) < p
    }

    fn pick<'a>(&mut self, v: &'a [String]) -> &'a str {
        &v[self.below(v.len())]
    }
}

fn num(rng: &mut Rng, lo: f64, hi: f64) -> String {
    format!("{:?}", rng.uniform(lo, hi))
}

/// What a model has, for the expressions of its elements.
struct Names {
    dofs: Vec<String>,
    inputs: Vec<String>,
    /// Parameters and derived quantities, all positive.
    coefs: Vec<String>,
}

/// A positive coefficient: a parameter, a derived quantity, or a small
/// expression of them, an index variable or an input.
fn coefficient(rng: &mut Rng, n: &Names, index: &[String]) -> String {
    let c = rng.pick(&n.coefs).to_owned();
    match rng.below(6) {
        0 if !index.is_empty() => format!("{c} * (2.0 + {})", rng.pick(index)),
        1 if INPUTS_IN_COEFFICIENTS && !n.inputs.is_empty() => {
            format!("{c} * (1.0 + {})", rng.pick(&n.inputs))
        }
        2 => format!("{c} * {}", rng.pick(&n.coefs)),
        3 => format!("({c} + {})", num(rng, 0.1, 1.0)),
        _ => c,
    }
}

/// A term of a deflection that depends on a DOF.
fn state_term(rng: &mut Rng, n: &Names, index: &[String]) -> String {
    let q = rng.pick(&n.dofs).to_owned();
    match rng.below(12) {
        0 => format!("{q}.sin()"),
        1 => format!("cos({q}) - 1.0"),
        2 => format!("{q}.powi(2)"),
        3 => format!("(1.0 + {q}.powi(2)).sqrt()"),
        4 => format!("tanh({q})"),
        5 => format!("{q}.atan()"),
        6 => format!("{q} * {}", rng.pick(&n.dofs)),
        7 => format!("((0.3 * {q}).exp() - 1.0)"),
        8 => format!("{q} / (2.0 + {q}.cos())"),
        9 => format!("(2.0 + {q}.sin()).ln()"),
        10 if !index.is_empty() => format!("{} * {q}", rng.pick(index)),
        _ => format!("{} * {q}", rng.pick(&n.coefs)),
    }
}

fn deflection(rng: &mut Rng, n: &Names, index: &[String]) -> String {
    let mut d = state_term(rng, n, index);
    for _ in 0..rng.below(3) {
        let t = match rng.below(4) {
            0 if !n.inputs.is_empty() => rng.pick(&n.inputs).to_owned(),
            1 if !index.is_empty() => rng.pick(index).to_owned(),
            _ => state_term(rng, n, index),
        };
        let op = if rng.chance(0.5) { "+" } else { "-" };
        d = format!("{d} {op} {t}");
    }
    d
}

/// An index value: mostly a number, sometimes a DOF or an input.
fn index_value(rng: &mut Rng, n: &Names) -> String {
    match rng.below(12) {
        0 => rng.pick(&n.dofs).to_owned(),
        1 if !n.inputs.is_empty() => rng.pick(&n.inputs).to_owned(),
        _ => num(rng, -1.0, 1.0),
    }
}

/// The index sets of an element, and its index variable names.
fn indices(rng: &mut Rng, n: &Names, e: usize) -> (String, Vec<String>) {
    if rng.chance(0.55) {
        return (String::new(), Vec::new());
    }
    let mut vars = Vec::new();
    let mut sets = Vec::new();
    for s in 0..1 + usize::from(rng.chance(0.25)) {
        let count = 1 + rng.below(3);
        if rng.chance(0.25) {
            let (a, b) = (format!("a{e}_{s}"), format!("b{e}_{s}"));
            let vals: Vec<String> = (0..count)
                .map(|_| format!("({}, {})", index_value(rng, n), index_value(rng, n)))
                .collect();
            sets.push(format!("({a}, {b}) = {}", vals.join(", ")));
            vars.extend([a, b]);
        } else {
            let v = format!("i{e}_{s}");
            let vals: Vec<String> = (0..count).map(|_| index_value(rng, n)).collect();
            sets.push(format!("{v} = {}", vals.join(", ")));
            vars.push(v);
        }
    }
    (format!("[{}]", sets.join("; ")), vars)
}

fn element(rng: &mut Rng, n: &Names, e: usize) -> String {
    let (idx, vars) = indices(rng, n, e);
    let mult = if rng.chance(0.3) {
        format!(" * {}", 2 + rng.below(3))
    } else {
        String::new()
    };
    let d = deflection(rng, n, &vars);
    let kind = rng.below(13);
    let mut c = || coefficient(rng, n, &vars);
    let body = match kind {
        0 => format!("spring({}, {d})", c()),
        1 => format!("quadratic_spring({}, {}, {d})", c(), c()),
        2 => format!("damper({}, {d})", c()),
        3 => format!("spring_damper({}, {}, {d})", c(), c()),
        4 => format!("quadratic_spring_damper({}, {}, {}, {d})", c(), c(), c()),
        5 => format!("torsion({}, {d})", c()),
        6 => format!(
            "law(|dd, vv| {} * dd + {} * dd.powi(3) + {} * vv + {} * (dd * vv).sin(), {d})",
            c(),
            c(),
            c(),
            c()
        ),
        7 => {
            let (k1, k3) = (c(), c());
            format!(
                "law(|dd, vv| {k1} * dd + {k3} * dd.powi(3) + {} * vv, {d}, potential = |dd| 0.5 * {k1} * dd.powi(2) + 0.25 * {k3} * dd.powi(4))",
                c()
            )
        }
        8 => format!("force({}, {d})", c()),
        9 => {
            let ks: Vec<String> = (0..1 + rng.below(4))
                .map(|_| coefficient(rng, n, &vars))
                .collect();
            format!("polynomial_spring([{}], {d})", ks.join(", "))
        }
        k => {
            let kind = ["bump_stop", "bump_stop_upper", "bump_stop_lower"][k - 10];
            let gap = format!("{} * {}", rng.pick(&n.coefs), num(rng, 0.0, 0.4));
            let k = coefficient(rng, n, &vars);
            format!("{kind}({k}, {gap}, {d})")
        }
    };
    format!("e{e}{idx}{mult}: {body}")
}

/// The source of the `k`-th random model.
pub fn declaration(rng: &mut Rng, k: usize) -> String {
    let nq = 1 + rng.below(3);
    let nu = rng.below(3);
    let np = 2 + rng.below(3);
    let params: Vec<String> = (0..np)
        .map(|i| format!("p{i}: f64 = {}", num(rng, 0.5, 2.0)))
        .collect();
    let mut coefs: Vec<String> = (0..np).map(|i| format!("p{i}")).collect();
    let derived = if rng.chance(0.4) {
        let d = format!("g0 = {} * {}", rng.pick(&coefs), num(rng, 0.5, 2.0));
        coefs.push("g0".into());
        format!("derived {{ {d} }}")
    } else {
        String::new()
    };
    let n = Names {
        dofs: (0..nq).map(|i| format!("q{i}")).collect(),
        inputs: (0..nu).map(|i| format!("u{i}")).collect(),
        coefs,
    };
    let dofs: Vec<String> = n
        .dofs
        .iter()
        .map(|q| {
            let m = if rng.chance(0.5) {
                num(rng, 0.5, 3.0)
            } else {
                format!("{} * {}", rng.pick(&n.coefs), num(rng, 0.5, 2.0))
            };
            format!("{q}: {m}")
        })
        .collect();
    let elements: Vec<String> = (0..1 + rng.below(4)).map(|e| element(rng, &n, e)).collect();
    format!(
        "struct Fuzz{k} {{ params {{ {} }} {derived} inputs {{ {} }} dofs {{ {} }} elements {{ {} }} }}",
        params.join(", "),
        n.inputs.join(", "),
        dofs.join(", "),
        elements.join(", ")
    )
}
