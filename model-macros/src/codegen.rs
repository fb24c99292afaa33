//! Code generation: the parameter struct, the model struct and its
//! `impl Model`, from the symbolic equations.
//!
//! Each generated function loads the variables it uses, binds every node
//! that is used more than once to a `let` (the arena already shares common
//! subexpressions), and writes the outputs into a fixed-size nalgebra
//! value. Nothing allocates; every size is a const generic.

use std::collections::HashSet;

use proc_macro2::{Ident, Literal, TokenStream};
use quote::{format_ident, quote};

use crate::equations::{Equations, StatefulInstance};
use crate::ir;
use crate::sym::{param_flags, Arena, Func, Id, Node, Slot, Var};

struct Names<'a> {
    m: &'a ir::Model,
    stateful: &'a [StatefulInstance],
}

impl Names<'_> {
    fn var(&self, v: Var) -> Ident {
        match v {
            Var::Q(i) => format_ident!("q_{}", self.m.dofs[i].name),
            Var::Qd(i) => format_ident!("qd_{}", self.m.dofs[i].name),
            Var::U(j) => format_ident!("u_{}", self.m.inputs[j].name),
            Var::Ud(j) => format_ident!("ud_{}", self.m.inputs[j].name),
            Var::P(k) => format_ident!("p_{}", self.m.params[k].name),
            Var::Free(k) => format_ident!("free_{}", k),
            Var::S(j) => format_ident!("s_{}", j),
            Var::Ext(e, slot) => match slot {
                Slot::F => format_ident!("ext_{}_f", e),
                Slot::Fd => format_ident!("ext_{}_fd", e),
                Slot::Fv => format_ident!("ext_{}_fv", e),
                Slot::Fs(k) => format_ident!("ext_{}_fs{}", e, k),
                Slot::R(k) => format_ident!("ext_{}_r{}", e, k),
                Slot::Rd(k) => format_ident!("ext_{}_rd{}", e, k),
                Slot::Rv(k) => format_ident!("ext_{}_rv{}", e, k),
                Slot::Rs(k, j) => format_ident!("ext_{}_rs{}_{}", e, k, j),
            },
        }
    }

    /// Code computing a stateful element's value `slot`, given the names
    /// of its deflection and rate; `done` records the calls already made.
    fn ext_load(
        &self,
        e: usize,
        slot: Slot,
        d: &TokenStream,
        v: &TokenStream,
        done: &mut HashSet<(usize, u8)>,
    ) -> TokenStream {
        let cr = &self.m.crate_path;
        let inst = &self.stateful[e];
        let ext = &self.m.externals[inst.ext];
        let (field, ty, ns) = (&ext.name, &ext.ty, inst.ns);
        let base = 2 * self.m.dofs.len() + inst.s0;
        let tr = quote!(<#ty as #cr::StatefulElement<#ns>>);
        let s = format_ident!("ext_{}_s", e);
        let mut out = TokenStream::new();
        if done.insert((e, 0)) {
            out.extend(quote!(
                let #s = #cr::nalgebra::SVector::<f64, #ns>::from_fn(|k, _| x[#base + k]);
            ));
        }
        let fp = format_ident!("ext_{}_fp", e);
        let g = format_ident!("ext_{}_g", e);
        let gp = format_ident!("ext_{}_gp", e);
        let (call, key): (TokenStream, u8) = match slot {
            Slot::F => (quote!(), 1),
            Slot::Fd | Slot::Fv | Slot::Fs(_) => (
                quote!(let #fp = #tr::force_partials(&self.#field, &#s, #d, #v);),
                2,
            ),
            Slot::R(_) => (
                quote!(let #g = #tr::state_rate(&self.#field, &#s, #d, #v);),
                3,
            ),
            _ => (
                quote!(let #gp = #tr::state_partials(&self.#field, &#s, #d, #v);),
                4,
            ),
        };
        if key > 1 && done.insert((e, key)) {
            out.extend(call);
        }
        let name = self.var(Var::Ext(e, slot));
        let value = match slot {
            Slot::F => quote!(#tr::force(&self.#field, &#s, #d, #v)),
            Slot::Fd => quote!(#fp.dd),
            Slot::Fv => quote!(#fp.dv),
            Slot::Fs(k) => quote!(#fp.ds[#k]),
            Slot::R(k) => quote!(#g[#k]),
            Slot::Rd(k) => quote!(#gp.dd[#k]),
            Slot::Rv(k) => quote!(#gp.dv[#k]),
            Slot::Rs(k, j) => quote!(#gp.ds[(#k, #j)]),
        };
        out.extend(quote!(let #name: f64 = #value;));
        out
    }

    fn load(&self, v: Var) -> TokenStream {
        let nq = self.m.dofs.len();
        let name = self.var(v);
        match v {
            Var::Q(i) => quote!(let #name: f64 = x[#i];),
            Var::Qd(i) => {
                let k = nq + i;
                quote!(let #name: f64 = x[#k];)
            }
            Var::U(j) => quote!(let #name: f64 = u.value[#j];),
            Var::Ud(j) => quote!(let #name: f64 = u.rate[#j];),
            Var::P(k) => {
                let f = &self.m.params[k].name;
                quote!(let #name: f64 = self.params.#f;)
            }
            Var::S(j) => {
                let k = 2 * nq + j;
                quote!(let #name: f64 = x[#k];)
            }
            Var::Free(_) | Var::Ext(..) => quote!(),
        }
    }
}

fn number(x: f64) -> TokenStream {
    if x.is_nan() {
        quote!(f64::NAN)
    } else if x.is_infinite() {
        if x > 0.0 {
            quote!(f64::INFINITY)
        } else {
            quote!(f64::NEG_INFINITY)
        }
    } else if x < 0.0 {
        let l = Literal::f64_suffixed(-x);
        quote!((-#l))
    } else {
        let l = Literal::f64_suffixed(x);
        quote!(#l)
    }
}

struct Emitter<'a> {
    a: &'a Arena,
    names: &'a Names<'a>,
    bound: HashSet<Id>,
    /// Whether each node depends on parameters alone.
    param: Vec<bool>,
    /// Each node's latency estimate (see [`latency_depths`]).
    depth: Vec<u32>,
}

impl Emitter<'_> {
    /// Reference to a node: its binding, its variable, or its expression.
    fn refer(&self, id: Id) -> TokenStream {
        if self.bound.contains(&id) {
            let t = format_ident!("t_{}", id.0);
            return quote!(#t);
        }
        self.expr(id)
    }

    /// The terms of a sum or the factors of a product in the order they
    /// are written: shallowest first (stable), so that the deepest,
    /// which is ready last, enters the left-to-right chain last.
    fn by_depth(&self, ids: &[Id]) -> Vec<Id> {
        let mut v = ids.to_vec();
        v.sort_by_key(|i| self.depth[i.0 as usize]);
        v
    }

    fn expr(&self, id: Id) -> TokenStream {
        match self.a.node(id) {
            Node::Const(b) => number(f64::from_bits(*b)),
            Node::Var(v) => {
                let n = self.names.var(*v);
                quote!(#n)
            }
            Node::Add(ts) => {
                let mut out = TokenStream::new();
                for (k, t) in self.by_depth(ts).iter().enumerate() {
                    let (neg, body) = self.signed_term(*t);
                    match (k, neg) {
                        (0, false) => out.extend(body),
                        (0, true) => out.extend(quote!(-#body)),
                        (_, false) => out.extend(quote!(+ #body)),
                        (_, true) => out.extend(quote!(- #body)),
                    }
                }
                quote!((#out))
            }
            Node::Mul(fs) => {
                let (neg, mag) = self.product(fs);
                if neg {
                    quote!((-#mag))
                } else {
                    mag
                }
            }
            Node::Pow(b, e) => {
                if *e < 0 {
                    let d = self.power(*b, -*e);
                    quote!((1.0f64 / #d))
                } else {
                    self.power(*b, *e)
                }
            }
            Node::PowF(b, e) => {
                let b = self.refer(*b);
                let e = self.refer(*e);
                quote!(#b.powf(#e))
            }
            Node::Func(Func::Signum, x) => {
                let x = self.refer(*x);
                quote!((if #x > 0.0f64 { 1.0f64 } else if #x < 0.0f64 { -1.0f64 } else { 0.0f64 }))
            }
            Node::Func(f, x) => {
                let x = self.refer(*x);
                let m = format_ident!("{}", f.name());
                quote!(#x.#m())
            }
        }
    }

    /// `b^k` for `k >= 1` as multiplications or `powi`.
    fn power(&self, b: Id, k: i32) -> TokenStream {
        let b = self.refer(b);
        match k {
            1 => b,
            2 => quote!((#b * #b)),
            3 => quote!((#b * #b * #b)),
            k => quote!(#b.powi(#k)),
        }
    }

    /// A product as (is negative, magnitude): the constant's sign pulled
    /// out, state-dependent factors with negative powers written as one
    /// division (a parameter-only `1/p` stays a factor, to be hoisted).
    fn product(&self, fs: &[Id]) -> (bool, TokenStream) {
        let mut coef = 1.0;
        let mut num = Vec::new();
        let mut den = Vec::new();
        for &f in &self.by_depth(fs) {
            match self.a.node(f) {
                Node::Const(b) => coef *= f64::from_bits(*b),
                Node::Pow(b, e)
                    if *e < 0 && !self.bound.contains(&f) && !self.param[b.0 as usize] =>
                {
                    den.push(self.power(*b, -*e))
                }
                _ => num.push(self.refer(f)),
            }
        }
        let neg = coef < 0.0;
        if coef.abs() != 1.0 || num.is_empty() {
            num.insert(0, number(coef.abs()));
        }
        let numerator = join_mul(num);
        if den.is_empty() {
            (neg, numerator)
        } else {
            let d = join_mul(den);
            (neg, quote!((#numerator / #d)))
        }
    }

    /// A sum's term as (is negative, magnitude expression).
    fn signed_term(&self, t: Id) -> (bool, TokenStream) {
        if self.bound.contains(&t) {
            return (false, self.refer(t));
        }
        match self.a.node(t) {
            Node::Const(b) if f64::from_bits(*b) < 0.0 => (true, number(-f64::from_bits(*b))),
            Node::Mul(fs) => self.product(fs),
            _ => (false, self.expr(t)),
        }
    }
}

fn join_mul(parts: Vec<TokenStream>) -> TokenStream {
    if parts.len() == 1 {
        return parts.into_iter().next().unwrap_or_default();
    }
    let mut out = TokenStream::new();
    for (k, p) in parts.into_iter().enumerate() {
        if k > 0 {
            out.extend(quote!(*));
        }
        out.extend(p);
    }
    quote!((#out))
}

/// Latency of each node in floating-point operations on the path from
/// the state and inputs, as the emitted code evaluates it: a node of
/// parameters alone costs nothing (it is hoisted out of an integrator's
/// loop), a sum or product is a left-to-right chain over its operands in
/// order of depth (each link one operation after the later of its
/// operands), a division or a function several. Floating-point addition
/// and multiplication are not associative, so the compiler keeps the
/// written order: writing the deepest operand last shortens the chain
/// that one right-hand side evaluation waits on, and an RK4 step waits
/// on four in sequence.
fn latency_depths(a: &Arena, param: &[bool]) -> Vec<u32> {
    const DIV: u32 = 4;
    const FUNC: u32 = 8;
    let mut depth: Vec<u32> = Vec::with_capacity(a.len());
    for (i, &parameter_only) in param.iter().enumerate().take(a.len()) {
        let n = Id(i as u32);
        let d = if parameter_only {
            0
        } else {
            let chain = |ids: &[Id], depth: &[u32]| {
                let mut ds: Vec<u32> = ids.iter().map(|c| depth[c.0 as usize]).collect();
                ds.sort_unstable();
                let mut it = ds.into_iter();
                let first = it.next().unwrap_or(0);
                it.fold(first, |acc, d| acc.max(d) + 1)
            };
            match a.node(n) {
                Node::Const(_) | Node::Var(_) => 0,
                Node::Add(ts) | Node::Mul(ts) => chain(ts, &depth),
                Node::Pow(b, e) => {
                    let b = depth[b.0 as usize];
                    let k = e.unsigned_abs();
                    let mul = match k {
                        0 | 1 => 0,
                        2 => 1,
                        3 => 2,
                        _ => FUNC,
                    };
                    b + mul + if *e < 0 { DIV } else { 0 }
                }
                Node::PowF(b, e) => depth[b.0 as usize].max(depth[e.0 as usize]) + FUNC,
                Node::Func(Func::Abs | Func::Signum, x) => depth[x.0 as usize] + 1,
                Node::Func(_, x) => depth[x.0 as usize] + FUNC,
            }
        };
        depth.push(d);
    }
    depth
}

/// The nodes reachable from `roots`, each after its children and a
/// stateful element's values after its deflection and rate (which the
/// graph does not link, and which may be younger nodes).
fn emission_order(a: &Arena, roots: &[Id]) -> Vec<Id> {
    let deps = |n: Id| -> Vec<Id> {
        match a.node(n) {
            Node::Var(Var::Ext(e, _)) => a.ext.get(*e).map_or(Vec::new(), |i| vec![i.d, i.v]),
            _ => a.children(n),
        }
    };
    let mut state = vec![0u8; a.len()]; // 0 new, 1 open, 2 done
    let mut order = Vec::new();
    for &r in roots {
        let mut stack = vec![(r, false)];
        while let Some((n, expanded)) = stack.pop() {
            let k = n.0 as usize;
            if expanded {
                if state[k] != 2 {
                    state[k] = 2;
                    order.push(n);
                }
                continue;
            }
            if state[k] != 0 {
                continue;
            }
            state[k] = 1;
            stack.push((n, true));
            for c in deps(n).into_iter().rev() {
                if state[c.0 as usize] == 0 {
                    stack.push((c, false));
                }
            }
        }
    }
    order
}

/// Loads and bindings for `outputs`, and the expression of each output.
fn block(a: &Arena, names: &Names<'_>, outputs: &[Id]) -> (TokenStream, Vec<TokenStream>) {
    // A stateful element's values depend on its deflection and rate
    // nodes, which the graph does not link: add them as roots.
    let mut roots = outputs.to_vec();
    let mut ext_args: Vec<Id> = Vec::new();
    for n in a.reachable(outputs) {
        if let Node::Var(Var::Ext(e, _)) = a.node(n) {
            if let Some(info) = a.ext.get(*e) {
                ext_args.extend([info.d, info.v]);
            }
        }
    }
    roots.extend(&ext_args);
    let reach = emission_order(a, &roots);
    let mut uses = vec![0u32; a.len()];
    for &n in &reach {
        for c in a.children(n) {
            uses[c.0 as usize] += 1;
        }
    }
    for &o in outputs {
        uses[o.0 as usize] += 1;
    }
    for &d in &ext_args {
        uses[d.0 as usize] += 2;
    }
    let mut bound = HashSet::new();
    let mut loads = TokenStream::new();
    let mut vars: Vec<Var> = Vec::new();
    for &n in &reach {
        match a.node(n) {
            Node::Var(v) => vars.push(*v),
            Node::Const(_) => {}
            // A negation is written where it is used (a subtraction in
            // a sum), not bound.
            Node::Mul(fs) if fs.len() == 2 && a.as_const(fs[0]) == Some(-1.0) => {}
            _ => {
                if uses[n.0 as usize] >= 2 {
                    bound.insert(n);
                }
            }
        }
    }
    vars.sort();
    for v in vars {
        loads.extend(names.load(v));
    }
    let param = param_flags(a);
    let depth = latency_depths(a, &param);
    let em = Emitter {
        a,
        names,
        bound,
        param,
        depth,
    };
    let mut lets = TokenStream::new();
    let mut done = HashSet::new();
    for &n in &reach {
        if let Node::Var(Var::Ext(e, slot)) = a.node(n) {
            let info = a.ext[*e];
            let (d, v) = (em.refer(info.d), em.refer(info.v));
            lets.extend(names.ext_load(*e, *slot, &d, &v, &mut done));
            continue;
        }
        if em.bound.contains(&n) {
            let t = format_ident!("t_{}", n.0);
            let e = em.expr(n);
            lets.extend(quote!(let #t: f64 = #e;));
        }
    }
    let outs = outputs.iter().map(|o| em.refer(*o)).collect();
    (quote!(#loads #lets), outs)
}

fn str_array(items: &[String]) -> TokenStream {
    quote!([#(#items),*])
}

/// What every emitter needs: the model, its equations, the variable
/// names and the sizes.
struct Cx<'a> {
    m: &'a ir::Model,
    eq: &'a Equations,
    names: Names<'a>,
    nq: usize,
    nx: usize,
    nu: usize,
}

impl Cx<'_> {
    fn block(&self, outputs: &[Id]) -> (TokenStream, Vec<TokenStream>) {
        block(&self.eq.arena, &self.names, outputs)
    }

    /// `x: &SVector<f64, NX>, u: &InputSample<NU>`.
    fn args(&self) -> TokenStream {
        let (cr, nx, nu) = (&self.m.crate_path, self.nx, self.nu);
        quote!(x: &#cr::nalgebra::SVector<f64, #nx>, u: &#cr::InputSample<#nu>)
    }
}

fn emit_rhs(cx: &Cx<'_>) -> TokenStream {
    let (cr, nx, args) = (&cx.m.crate_path, cx.nx, cx.args());
    let (pre, out) = cx.block(&cx.eq.rhs);
    // Always inlined: inside an integrator's loop the parameter-only
    // subexpressions (divisions by the inertias, products of parameters)
    // are then computed once for the whole run instead of once per call;
    // a large model's rhs (the 10-DOF) is otherwise left out of line.
    quote! {
        #[inline(always)]
        fn rhs(&self, #args) -> #cr::nalgebra::SVector<f64, #nx> {
            #pre
            #cr::nalgebra::SVector::<f64, #nx>::from([#(#out),*])
        }
    }
}

fn emit_jacobian(cx: &Cx<'_>) -> TokenStream {
    let (cr, nx, args) = (&cx.m.crate_path, cx.nx, cx.args());
    let flat: Vec<Id> = cx.eq.jac.iter().flatten().copied().collect();
    let (pre, set) = matrix_body(&cx.eq.arena, &cx.names, &flat, nx, quote!(j));
    quote! {
        #[inline]
        fn jacobian(&self, #args) -> #cr::nalgebra::SMatrix<f64, #nx, #nx> {
            #pre
            let mut j = #cr::nalgebra::SMatrix::<f64, #nx, #nx>::zeros();
            #set
            j
        }
    }
}

/// `jacobian(x, u) * m` without forming the Jacobian: each row sums only
/// its structurally nonzero entries, in ascending column order (nalgebra's
/// order, so the result is the same bit for bit), and an entry that is the
/// constant 1 or -1 (the kinematic rows `q' = q'`) copies the row of `m`.
fn emit_jacobian_mul(cx: &Cx<'_>) -> TokenStream {
    let (cr, nx, args) = (&cx.m.crate_path, cx.nx, cx.args());
    let a = &cx.eq.arena;
    let flat: Vec<Id> = cx.eq.jac.iter().flatten().copied().collect();
    let (pre, outs) = cx.block(&flat);
    let mut entries = TokenStream::new();
    let mut rows = TokenStream::new();
    for r in 0..nx {
        let mut sum: Option<TokenStream> = None;
        for k in 0..nx {
            let id = flat[r * nx + k];
            if a.is_zero(id) {
                continue;
            }
            let term = match a.as_const(id) {
                Some(1.0) => quote!(m[(#k, c)]),
                Some(-1.0) => quote!((-m[(#k, c)])),
                _ => {
                    let name = format_ident!("j_{}_{}", r, k);
                    let e = &outs[r * nx + k];
                    entries.extend(quote!(let #name: f64 = #e;));
                    quote!((#name * m[(#k, c)]))
                }
            };
            sum = Some(match sum {
                None => term,
                Some(s) => quote!(#s + #term),
            });
        }
        if let Some(s) = sum {
            rows.extend(quote!(out[(#r, c)] = #s;));
        }
    }
    quote! {
        #[inline]
        fn jacobian_mul(
            &self,
            #args,
            m: &#cr::nalgebra::SMatrix<f64, #nx, #nx>,
        ) -> #cr::nalgebra::SMatrix<f64, #nx, #nx> {
            #pre
            #entries
            let mut out = #cr::nalgebra::SMatrix::<f64, #nx, #nx>::zeros();
            for c in 0..#nx {
                #rows
            }
            out
        }
    }
}

fn emit_input_jacobian(cx: &Cx<'_>) -> TokenStream {
    let (cr, nx, nu, args) = (&cx.m.crate_path, cx.nx, cx.nu, cx.args());
    let a = &cx.eq.arena;
    let ju_flat: Vec<Id> = cx.eq.jac_u.iter().flatten().copied().collect();
    let jud_flat: Vec<Id> = cx.eq.jac_ud.iter().flatten().copied().collect();
    let mut both = ju_flat.clone();
    both.extend(&jud_flat);
    let (pre, outs) = cx.block(&both);
    let mut set = TokenStream::new();
    for (k, id) in both.iter().enumerate() {
        if a.is_zero(*id) {
            continue;
        }
        let e = &outs[k];
        let (which, kk) = if k < ju_flat.len() {
            (quote!(jv), k)
        } else {
            (quote!(jr), k - ju_flat.len())
        };
        let (r, c) = (kk / nu.max(1), kk % nu.max(1));
        set.extend(quote!(#which[(#r, #c)] = #e;));
    }
    quote! {
        fn input_jacobian(&self, #args) -> #cr::InputJacobian<#nx, #nu> {
            #pre
            let mut jv = #cr::nalgebra::SMatrix::<f64, #nx, #nu>::zeros();
            let mut jr = #cr::nalgebra::SMatrix::<f64, #nx, #nu>::zeros();
            #set
            #cr::InputJacobian { value: jv, rate: jr }
        }
    }
}

fn emit_mass_matrix(cx: &Cx<'_>) -> TokenStream {
    let (cr, nq, nx) = (&cx.m.crate_path, cx.nq, cx.nx);
    let (pre, out) = cx.block(&cx.eq.mass);
    let set = (0..nq).map(|i| {
        let e = &out[i];
        quote!(mm[(#i, #i)] = #e;)
    });
    quote! {
        fn mass_matrix(
            &self,
            x: &#cr::nalgebra::SVector<f64, #nx>,
        ) -> #cr::nalgebra::SMatrix<f64, #nq, #nq> {
            #pre
            let mut mm = #cr::nalgebra::SMatrix::<f64, #nq, #nq>::zeros();
            #(#set)*
            mm
        }
    }
}

fn emit_linear_mck(cx: &Cx<'_>) -> TokenStream {
    let (cr, nq, args) = (&cx.m.crate_path, cx.nq, cx.args());
    let a = &cx.eq.arena;
    let mut ids = cx.eq.mass.clone();
    ids.extend(cx.eq.stiffness.iter().flatten());
    ids.extend(cx.eq.damping.iter().flatten());
    let (pre, outs) = cx.block(&ids);
    let mut set = TokenStream::new();
    for (k, id) in ids.iter().enumerate() {
        if a.is_zero(*id) {
            continue;
        }
        let e = &outs[k];
        if k < nq {
            set.extend(quote!(mm[(#k, #k)] = #e;));
        } else if k < nq + nq * nq {
            let kk = k - nq;
            let (r, c) = (kk / nq, kk % nq);
            set.extend(quote!(kk[(#r, #c)] = #e;));
        } else {
            let kk = k - nq - nq * nq;
            let (r, c) = (kk / nq, kk % nq);
            set.extend(quote!(cc[(#r, #c)] = #e;));
        }
    }
    quote! {
        fn linear_mck(&self, #args) -> #cr::LinearMck<#nq> {
            #pre
            let mut mm = #cr::nalgebra::SMatrix::<f64, #nq, #nq>::zeros();
            let mut kk = #cr::nalgebra::SMatrix::<f64, #nq, #nq>::zeros();
            let mut cc = #cr::nalgebra::SMatrix::<f64, #nq, #nq>::zeros();
            #set
            #cr::LinearMck { M: mm, C: cc, K: kk }
        }
    }
}

/// Second derivatives through stateful elements are not available: such
/// models keep the trait's finite-difference default.
fn emit_stiffness_gradient(cx: &Cx<'_>) -> TokenStream {
    let (cr, nq, args) = (&cx.m.crate_path, cx.nq, cx.args());
    let a = &cx.eq.arena;
    if a.opaque_second_order {
        return quote!();
    }
    let flat: Vec<Id> = cx
        .eq
        .stiffness_gradient
        .iter()
        .flatten()
        .flatten()
        .copied()
        .collect();
    let (pre, outs) = cx.block(&flat);
    let mut set = TokenStream::new();
    for (n, id) in flat.iter().enumerate() {
        if a.is_zero(*id) {
            continue;
        }
        let e = &outs[n];
        let k = n / (nq * nq);
        let r = (n / nq) % nq;
        let c = n % nq;
        set.extend(quote!(dk[#k][(#r, #c)] = #e;));
    }
    quote! {
        fn stiffness_gradient(&self, #args) -> [#cr::nalgebra::SMatrix<f64, #nq, #nq>; #nq] {
            #pre
            let mut dk = [#cr::nalgebra::SMatrix::<f64, #nq, #nq>::zeros(); #nq];
            #set
            dk
        }
    }
}

fn emit_rest_state(cx: &Cx<'_>) -> TokenStream {
    let (cr, nq, nx) = (&cx.m.crate_path, cx.nq, cx.nx);
    if cx.eq.stateful.is_empty() {
        return quote!();
    }
    let blocks = cx.eq.stateful.iter().map(|inst| {
        let ext = &cx.m.externals[inst.ext];
        let (field, ty, ns) = (&ext.name, &ext.ty, inst.ns);
        let base = 2 * nq + inst.s0;
        quote! {
            let s = <#ty as #cr::StatefulElement<#ns>>::rest_state(&self.#field);
            for k in 0..#ns {
                x[#base + k] = s[k];
            }
        }
    });
    quote! {
        fn rest_state(&self) -> #cr::nalgebra::SVector<f64, #nx> {
            let mut x = #cr::nalgebra::SVector::<f64, #nx>::zeros();
            #(#blocks)*
            x
        }
    }
}

fn emit_energy(cx: &Cx<'_>) -> TokenStream {
    let args = cx.args();
    let (pre, out) = cx.block(&[cx.eq.energy]);
    let e = &out[0];
    quote! {
        fn energy(&self, #args) -> f64 {
            #pre
            #e
        }
    }
}

fn emit_element_forces(cx: &Cx<'_>) -> TokenStream {
    let (ne, args) = (cx.m.elements.len(), cx.args());
    let (pre, out) = cx.block(&cx.eq.element_forces);
    quote! {
        /// The force of one element of each instance (N or N m),
        /// multiplicity not applied.
        pub fn element_forces(&self, #args) -> [f64; #ne] {
            #pre
            [#(#out),*]
        }
    }
}

fn emit_generalized_forces(cx: &Cx<'_>) -> TokenStream {
    let (cr, nq, args) = (&cx.m.crate_path, cx.nq, cx.args());
    let (pre, out) = cx.block(&cx.eq.forces);
    quote! {
        /// Generalized forces `Q` of all elements (N or N m).
        pub fn generalized_forces(&self, #args) -> #cr::nalgebra::SVector<f64, #nq> {
            #pre
            #cr::nalgebra::SVector::<f64, #nq>::from([#(#out),*])
        }
    }
}

/// The whole generated code of a model.
pub fn generate(m: &ir::Model, eq: &Equations) -> TokenStream {
    let cr = &m.crate_path;
    let name = &m.name;
    let vis = &m.vis;
    let params_name = format_ident!("{}Params", name);
    let params_name_str = params_name.to_string();
    let names = Names {
        m,
        stateful: &eq.stateful,
    };
    let nq = eq.nq;
    let nx = 2 * nq + eq.ni;
    let nu = eq.nu;
    let np = m.params.len();
    let ne = m.elements.len();

    // Parameter struct.
    let fields = m.params.iter().map(|p| {
        let n = &p.name;
        let doc = if p.unit.is_empty() {
            format!(" {}", p.doc)
        } else {
            format!(" {} [{}]", p.doc, p.unit)
        };
        quote!(#[doc = #doc] pub #n: f64,)
    });
    let mirror_fields = m.params.iter().map(|p| {
        let n = &p.name;
        quote!(#n: f64,)
    });
    let defaults = m.params.iter().map(|p| {
        let n = &p.name;
        let v = number(p.default);
        quote!(#n: #v,)
    });
    let pnames: Vec<String> = m.params.iter().map(|p| p.name.to_string()).collect();
    let pidents: Vec<&Ident> = m.params.iter().map(|p| &p.name).collect();
    let param_infos = m.params.iter().map(|p| {
        let n = p.name.to_string();
        let (u, d) = (&p.unit, &p.doc);
        let v = number(p.default);
        quote!(#cr::ParamInfo { name: #n, unit: #u, doc: #d, default: #v })
    });

    let dof_names: Vec<String> = m.dofs.iter().map(|d| d.name.to_string()).collect();
    let mut state_names = dof_names.clone();
    state_names.extend(dof_names.iter().map(|d| format!("{d}_dot")));
    for inst in &eq.stateful {
        for s in &m.externals[inst.ext].states {
            state_names.push(format!("{}.{}.{}", inst.base, inst.instance, s));
        }
    }
    let input_names: Vec<String> = m.inputs.iter().map(|i| i.name.to_string()).collect();
    let element_names: Vec<String> = m.elements.iter().map(|e| e.name.clone()).collect();
    let dof_arr = str_array(&dof_names);
    let state_arr = str_array(&state_names);
    let input_arr = str_array(&input_names);
    let element_arr = str_array(&element_names);
    let dof_units = str_array(&m.dofs.iter().map(|d| d.unit.clone()).collect::<Vec<_>>());
    let dof_docs = str_array(&m.dofs.iter().map(|d| d.doc.clone()).collect::<Vec<_>>());
    let input_units = str_array(&m.inputs.iter().map(|d| d.unit.clone()).collect::<Vec<_>>());
    let input_docs = str_array(&m.inputs.iter().map(|d| d.doc.clone()).collect::<Vec<_>>());
    let element_docs = str_array(&m.elements.iter().map(|d| d.doc.clone()).collect::<Vec<_>>());
    let state_consts = m.state_constants().into_iter().map(|c| {
        let n = format_ident!("{}", c.name, span = c.span);
        let (i, doc) = (c.index, format!(" Index of {} in the state.", c.doc));
        quote!(#[doc = #doc] pub const #n: usize = #i;)
    });
    let roles = {
        let fields = ir::ROLE_NAMES.iter().zip(&m.roles).map(|(r, d)| {
            let f = format_ident!("{}", r);
            match d {
                Some(d) => {
                    let i = d.0;
                    quote!(#f: ::core::option::Option::Some(#i),)
                }
                None => quote!(#f: ::core::option::Option::None,),
            }
        });
        quote!(#cr::Roles { #(#fields)* })
    };

    let cx = Cx {
        m,
        eq,
        names,
        nq,
        nx,
        nu,
    };
    let functions = [
        emit_rhs(&cx),
        emit_jacobian(&cx),
        emit_jacobian_mul(&cx),
        emit_input_jacobian(&cx),
        emit_mass_matrix(&cx),
        emit_linear_mck(&cx),
        emit_stiffness_gradient(&cx),
        emit_rest_state(&cx),
        emit_energy(&cx),
    ];
    let element_forces = emit_element_forces(&cx);
    let generalized_forces = emit_generalized_forces(&cx);
    let ext_fields = m.externals.iter().map(|e| {
        let (n, ty) = (&e.name, &e.ty);
        let doc = format!(" {}", e.doc);
        quote!(#[doc = #doc] pub #n: #ty,)
    });
    let ext_inits: Vec<TokenStream> = m
        .externals
        .iter()
        .map(|e| {
            let n = &e.name;
            quote!(#n: ::core::default::Default::default(),)
        })
        .collect();
    let model_derive = if m.externals.is_empty() {
        quote!(#[derive(Debug, Clone, Copy, PartialEq, Default)])
    } else {
        quote!(#[derive(Debug, Clone, Default)])
    };

    let doc = if m.doc.is_empty() {
        format!(" Generated model `{name}`.")
    } else {
        format!(" {}", m.doc)
    };
    let pdoc = format!(" Parameters of [`{name}`], SI units; defaults as declared.");
    let allow = quote!(#[allow(unused_variables, unused_parens, unused_mut, non_snake_case, clippy::all, clippy::pedantic)]);

    quote! {
        #[doc = #pdoc]
        #[derive(Debug, Clone, Copy, PartialEq)]
        #vis struct #params_name {
            #(#fields)*
        }

        // serde through the runtime's re-export, with every helper name
        // inside this block: a remote derive on a mirror of the struct.
        const _: () = {
            use #cr::__private::serde as __carbody_serde;

            /// A missing field takes its declared default.
            fn __carbody_default() -> #params_name {
                ::core::default::Default::default()
            }

            #[allow(dead_code)]
            #[derive(__carbody_serde::Serialize, __carbody_serde::Deserialize)]
            #[serde(crate = "__carbody_serde", remote = #params_name_str, deny_unknown_fields, default = "__carbody_default")]
            struct __Mirror {
                #(#mirror_fields)*
            }

            impl __carbody_serde::Serialize for #params_name {
                fn serialize<S: __carbody_serde::Serializer>(
                    &self,
                    serializer: S,
                ) -> ::core::result::Result<S::Ok, S::Error> {
                    __Mirror::serialize(self, serializer)
                }
            }

            impl<'de> __carbody_serde::Deserialize<'de> for #params_name {
                fn deserialize<D: __carbody_serde::Deserializer<'de>>(
                    deserializer: D,
                ) -> ::core::result::Result<Self, D::Error> {
                    __Mirror::deserialize(deserializer)
                }
            }
        };

        impl ::core::default::Default for #params_name {
            fn default() -> Self {
                Self { #(#defaults)* }
            }
        }

        impl #params_name {
            /// Parameter names in declaration order.
            pub const NAMES: [&'static str; #np] = [#(#pnames),*];

            /// The value of the parameter called `name`.
            pub fn get(&self, name: &str) -> ::core::option::Option<f64> {
                match name {
                    #(#pnames => ::core::option::Option::Some(self.#pidents),)*
                    _ => ::core::option::Option::None,
                }
            }

            /// Mutable access to the parameter called `name`.
            pub fn get_mut(&mut self, name: &str) -> ::core::option::Option<&mut f64> {
                match name {
                    #(#pnames => ::core::option::Option::Some(&mut self.#pidents),)*
                    _ => ::core::option::Option::None,
                }
            }

            /// All values in declaration order.
            pub fn values(&self) -> [f64; #np] {
                [#(self.#pidents),*]
            }
        }

        #[doc = #doc]
        #model_derive
        #vis struct #name {
            /// The parameter set.
            pub params: #params_name,
            #(#ext_fields)*
        }

        #allow
        impl #name {
            /// Number of degrees of freedom.
            pub const NQ: usize = #nq;
            /// Number of state components.
            pub const NX: usize = #nx;
            /// Number of inputs.
            pub const NU: usize = #nu;
            /// Number of parameters.
            pub const NP: usize = #np;
            /// Number of element instances.
            pub const NE: usize = #ne;
            /// Names of the element instances (index values in brackets).
            pub const ELEMENT_NAMES: [&'static str; #ne] = #element_arr;
            /// Doc text of each element instance's declaration.
            pub const ELEMENT_DOCS: [&'static str; #ne] = #element_docs;
            /// SI unit of each degree of freedom.
            pub const DOF_UNITS: [&'static str; #nq] = #dof_units;
            /// Doc text of each degree of freedom.
            pub const DOF_DOCS: [&'static str; #nq] = #dof_docs;
            /// SI unit of each input.
            pub const INPUT_UNITS: [&'static str; #nu] = #input_units;
            /// Doc text of each input.
            pub const INPUT_DOCS: [&'static str; #nu] = #input_docs;
            #(#state_consts)*

            /// A model with the given parameters.
            pub fn new(params: #params_name) -> Self {
                Self { params, #(#ext_inits)* }
            }

            #element_forces

            #generalized_forces
        }

        impl #cr::registry::DeclaredModel for #name {
            fn accept<V: #cr::registry::ModelVisitor>(visitor: V) -> V::Output {
                visitor.visit::<Self, #nq, #nx, #nu>()
            }
        }

        #allow
        impl #cr::Model<#nq, #nx, #nu> for #name {
            type Params = #params_name;
            const NAME: &'static str = stringify!(#name);
            const DOF_NAMES: [&'static str; #nq] = #dof_arr;
            const STATE_NAMES: [&'static str; #nx] = #state_arr;
            const INPUT_NAMES: [&'static str; #nu] = #input_arr;
            const PARAMS: &'static [#cr::ParamInfo] = &[#(#param_infos),*];
            const ROLES: #cr::Roles = #roles;

            fn params(&self) -> &#params_name {
                &self.params
            }

            fn params_mut(&mut self) -> &mut #params_name {
                &mut self.params
            }

            fn param(&self, name: &str) -> ::core::result::Result<f64, #cr::ParamError> {
                self.params
                    .get(name)
                    .ok_or_else(|| #cr::ParamError::unknown(name, &#params_name::NAMES))
            }

            fn set_param(&mut self, name: &str, value: f64) -> ::core::result::Result<(), #cr::ParamError> {
                match self.params.get_mut(name) {
                    ::core::option::Option::Some(slot) => {
                        if !value.is_finite() {
                            return ::core::result::Result::Err(#cr::ParamError::NonFinite {
                                name: name.into(),
                                value,
                            });
                        }
                        let old = ::core::mem::replace(slot, value);
                        // The inertias depend on parameters alone: each
                        // must stay a positive number.
                        let mm = self.mass_matrix(&#cr::nalgebra::SVector::<f64, #nx>::zeros());
                        for (i, dof) in Self::DOF_NAMES.iter().enumerate() {
                            let m = mm[(i, i)];
                            if !(m.is_finite() && m > 0.0) {
                                if let ::core::option::Option::Some(slot) = self.params.get_mut(name) {
                                    *slot = old;
                                }
                                return ::core::result::Result::Err(#cr::ParamError::Invalid {
                                    name: name.into(),
                                    value,
                                    reason: ::std::format!("it makes the inertia of `{dof}` {m}; inertias must be positive"),
                                });
                            }
                        }
                        ::core::result::Result::Ok(())
                    }
                    ::core::option::Option::None => ::core::result::Result::Err(
                        #cr::ParamError::unknown(name, &#params_name::NAMES),
                    ),
                }
            }

            #(#functions)*
        }
    }
}

/// Body and element assignments of a `rows x cols` matrix output.
fn matrix_body(
    a: &Arena,
    names: &Names<'_>,
    flat: &[Id],
    cols: usize,
    target: TokenStream,
) -> (TokenStream, TokenStream) {
    let (pre, outs) = block(a, names, flat);
    let mut set = TokenStream::new();
    for (k, id) in flat.iter().enumerate() {
        if a.is_zero(*id) {
            continue;
        }
        let e = &outs[k];
        let (r, c) = (k / cols, k % cols);
        set.extend(quote!(#target[(#r, #c)] = #e;));
    }
    (pre, set)
}

/// Output on error: the compile errors and a placeholder struct so that
/// uses of the model do not pile up further errors.
pub fn fallback(
    name: Option<&Ident>,
    vis: Option<&syn::Visibility>,
    err: syn::Error,
) -> TokenStream {
    let errors = err.to_compile_error();
    match name {
        Some(n) => {
            quote! {
                #errors
                #vis struct #n;
            }
        }
        None => errors,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Depths counted by hand: `s = x y` is one product after the state;
    /// `s (s + x)` waits on the sum (2), then multiplies (3); the sum
    /// `y + p x + s (s + x)`, written shallowest first, has `y + p x`
    /// ready at 2 and adds the deepest term last, at 4. Nodes of
    /// parameters alone (`p q`, `1 / (p q)`) cost nothing.
    #[test]
    fn latency_depths_follow_the_written_chains() {
        let mut a = Arena::new();
        let x = a.var(Var::Q(0));
        let y = a.var(Var::Qd(0));
        let p = a.var(Var::P(0));
        let q = a.var(Var::P(1));
        let s = a.mul(&[x, y]);
        let sx = a.add(&[s, x]);
        let t = a.mul(&[s, sx]);
        let px = a.mul(&[p, x]);
        let sum = a.add(&[t, px, y]);
        let pq = a.mul(&[p, q]);
        let inv = a.pow(pq, -1);
        let param = param_flags(&a);
        let d = latency_depths(&a, &param);
        let at = |i: Id| d[i.0 as usize];
        assert_eq!((at(x), at(p), at(pq), at(inv)), (0, 0, 0, 0));
        assert_eq!((at(s), at(sx), at(t), at(px)), (1, 2, 3, 1));
        assert_eq!(at(sum), 4);
    }
}
