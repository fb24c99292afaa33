//! The Floquet threshold search: the largest multiplier of the periodic response, classified by the block that leaves the unit circle.

use super::*;
use model_core::analysis::{floquet_refining, threshold_search, FloquetAnalysis, LinearInvariants};
use model_core::number::Shortest;

/// Largest multiplier moduli of the bounce and sway blocks.
#[derive(Debug, Clone, Copy)]
pub(super) struct BlockModuli {
    bounce: f64,
    sway: f64,
    /// True when one of the coupling blocks vanishes (at most `1e-8` of
    /// the largest entry), so that the multipliers are those of the two
    /// blocks. Not so for a model whose internal states couple to both
    /// (the gas states of air springs on either side, whose difference
    /// drives the roll): its blocks tell nothing apart.
    decoupled: bool,
}

/// The invariants of `invariants` that lie on the states `idx` (to
/// `1e-9` of their norm), restricted to them: the orthonormal basis of
/// the complement within those states, `|idx| x k`, or `None` when no
/// invariant lies there.
fn block_complement(invariants: &[&[f64]], idx: &[usize]) -> Option<DMatrix<f64>> {
    let inside: Vec<Vec<f64>> = invariants
        .iter()
        .map(|w| idx.iter().map(|&i| w[i]).collect::<Vec<f64>>())
        .filter(|w| w.iter().map(|v| v * v).sum::<f64>() >= 1.0 - 1e-9)
        .collect();
    if inside.is_empty() {
        return None;
    }
    let w = DMatrix::from_fn(idx.len(), inside.len(), |i, j| inside[j][i]);
    let projector = DMatrix::<f64>::identity(idx.len(), idx.len()) - &w * w.transpose();
    let eigen = model_core::nalgebra::SymmetricEigen::new(projector);
    let keep: Vec<usize> = (0..idx.len())
        .filter(|&i| eigen.eigenvalues[i] > 0.5)
        .collect();
    Some(DMatrix::from_fn(idx.len(), keep.len(), |i, j| {
        eigen.eigenvectors[(i, keep[j])]
    }))
}

/// True for the states of the sway block of a model: its lateral, roll
/// and yaw DOFs (by [`RailwayNames`]) and their rates. The rest (bounce,
/// pitch, longitudinal DOFs, their rates and any internal state) is the
/// bounce block: `(z_c, z_c')` for the 3-DOF, the vertical motions of the
/// car body and bogies for the 10-DOF.
pub(super) fn sway_states<M, const NQ: usize, const NX: usize, const NU: usize>() -> [bool; NX]
where
    M: Model<NQ, NX, NU>,
{
    let roles = M::ROLES;
    // The declared lateral, roll and yaw roles, and the other bodies'
    // lateral, roll and yaw DOFs of the railway naming (a bogie's `y_b1`
    // sways with the car body).
    let swaying = |dof: usize| {
        [roles.lateral, roles.roll, roles.yaw].contains(&Some(dof))
            || RailwayNames
                .role(M::DOF_NAMES[dof])
                .is_some_and(|r| matches!(r.motion, Motion::Lateral | Motion::Roll | Motion::Yaw))
    };
    core::array::from_fn(|i| {
        let dof = if i < NQ { i } else { i.wrapping_sub(NQ) };
        dof < NQ && i < 2 * NQ && swaying(dof)
    })
}

/// The block moduli of a monodromy matrix on the invariant manifold of no
/// sway ([`sway_states`]): there the coupling blocks are proportional to
/// the sway (the roll moment of the air springs `a (d_r^2 - d_l^2)` to
/// `theta_c`) and vanish.
pub(super) fn block_moduli<M, const NQ: usize, const NX: usize, const NU: usize>(
    m: &SMatrix<f64, NX, NX>,
    invariants: &LinearInvariants<NX>,
) -> BlockModuli
where
    M: Model<NQ, NX, NU>,
{
    let sway = sway_states::<M, NQ, NX, NU>();
    let vectors: Vec<&[f64]> = invariants.vectors().iter().map(|w| w.as_slice()).collect();
    block_moduli_of(
        &DMatrix::from_column_slice(NX, NX, m.as_slice()),
        &vectors,
        &sway,
    )
}

/// [`block_moduli`] of the monodromy matrix `m`, the invariants
/// `invariants` (vectors of the state) and the sway states `sway`.
fn block_moduli_of(m: &DMatrix<f64>, invariants: &[&[f64]], sway: &[bool]) -> BlockModuli {
    let n = sway.len();
    let largest = |keep: bool| {
        let idx: Vec<usize> = (0..n).filter(|&i| sway[i] == keep).collect();
        if idx.is_empty() {
            return 0.0;
        }
        let mut block = DMatrix::from_fn(idx.len(), idx.len(), |i, j| m[(idx[i], idx[j])]);
        // The block on its part of the invariant subspace: the trivial
        // multipliers of the model's linear invariants left out.
        if let Some(q) = block_complement(invariants, &idx) {
            block = q.transpose() * block * q;
        }
        block
            .complex_eigenvalues()
            .iter()
            .map(|c| c.norm())
            .fold(0.0f64, f64::max)
    };
    let coupling = |rows: bool| {
        let mut c = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                if sway[i] == rows && sway[j] != rows {
                    c = c.max(m[(i, j)].abs());
                }
            }
        }
        c
    };
    let scale = m.amax();
    BlockModuli {
        bounce: largest(false),
        sway: largest(true),
        decoupled: coupling(true).min(coupling(false)) <= 1e-8 * scale,
    }
}

/// The DOFs that carry the critical Floquet vector of a monodromy matrix
/// `m` (the eigenvector of its largest multiplier), by decreasing share
/// `|v_q|^2 + |v_q'|^2`, each with its share of the largest: the DOFs
/// above `1e-6` of it. The instability of a model without roles is
/// classified by them (states beyond the DOFs and their rates, such as
/// gas states, are left out).
pub(super) fn critical_dofs<M, const NQ: usize, const NX: usize, const NU: usize>(
    m: &SMatrix<f64, NX, NX>,
    invariants: &LinearInvariants<NX>,
) -> Vec<CriticalDof>
where
    M: Model<NQ, NX, NU>,
{
    let restricted = (!invariants.is_empty()).then(|| invariants.restrict(m));
    critical_dofs_of(
        &DMatrix::from_column_slice(NX, NX, m.as_slice()),
        restricted,
        &M::DOF_NAMES,
    )
}

/// [`critical_dofs`] of the monodromy matrix `m`, restricted to the
/// invariant subspace (`restricted`, when the model has invariants), of
/// a model with the DOFs `dofs`.
fn critical_dofs_of(
    m: &DMatrix<f64>,
    restricted: Option<DMatrix<f64>>,
    dofs: &[&'static str],
) -> Vec<CriticalDof> {
    use model_core::nalgebra::Complex;
    let (nq, nx) = (dofs.len(), m.nrows());
    // The largest multiplier of the invariant subspace (the trivial ones
    // of linear invariants are no instability); its eigenvector is then
    // found in the full state.
    let eig = match restricted {
        None => m.clone().complex_eigenvalues(),
        Some(r) => r.complex_eigenvalues(),
    };
    let Some(lambda) = eig
        .iter()
        .copied()
        .max_by(|a, b| a.norm().total_cmp(&b.norm()))
    else {
        return Vec::new();
    };
    // Inverse iteration with a shift a hair off the eigenvalue.
    let shift = lambda * Complex::new(1.0 + 1e-10, 0.0) + Complex::new(1e-14, 0.0);
    let a = DMatrix::from_fn(nx, nx, |i, j| {
        Complex::new(m[(i, j)], 0.0)
            - if i == j {
                shift
            } else {
                Complex::new(0.0, 0.0)
            }
    });
    let lu = a.lu();
    let mut v = model_core::nalgebra::DVector::from_element(nx, Complex::new(1.0, 0.0));
    for _ in 0..4 {
        let Some(w) = lu.solve(&v) else {
            return Vec::new();
        };
        let n = w.norm();
        if !(n.is_finite() && n > 0.0) {
            return Vec::new();
        }
        v = w.unscale(n);
    }
    let share: Vec<f64> = (0..nq)
        .map(|i| {
            v[i].norm_sqr()
                + if nq + i < nx {
                    v[nq + i].norm_sqr()
                } else {
                    0.0
                }
        })
        .collect();
    let top = share.iter().copied().fold(0.0f64, f64::max);
    if top <= 0.0 || top.is_nan() {
        return Vec::new();
    }
    let mut out: Vec<CriticalDof> = (0..nq)
        .filter(|&i| share[i] >= 1e-6 * top)
        .map(|i| CriticalDof {
            dof: dofs[i],
            share: share[i] / top,
        })
        .collect();
    model_core::order::sort_by(&mut out, |a, b| b.share.total_cmp(&a.share));
    out
}

/// Which block loses stability between `lower` (stable) and `upper`
/// (unstable) under `family`: the periodic orbit is found again at
/// `lower` from `guess` and at `upper` from it, whose monodromy matrix
/// and shooting residuals are returned too. `None` when either shooting
/// escapes.
/// The block moduli below and above a loss of stability, the monodromy
/// matrix above it and the residuals of that orbit.
pub(super) type Classified<const NX: usize> = (
    BlockModuli,
    BlockModuli,
    SMatrix<f64, NX, NX>,
    OrbitResidual,
    LinearInvariants<NX>,
);

/// The Floquet analysis of `family(a)` from `guess` with the default RK4
/// of `options`, run again like the search's analyses when the response
/// escapes ([`floquet_refining`], up to
/// [`ThresholdOptions::retry_refinements`] times).
/// `None` when it escapes on every grid. Every analysis is counted in
/// `evaluations`, every retry recorded in `retries`.
#[allow(clippy::too_many_arguments)]
fn floquet_retrying<M, E, F, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    family: &F,
    period: f64,
    a: f64,
    guess: &SVector<f64, NX>,
    options: &ThresholdOptions,
    evaluations: &mut usize,
    retries: &mut Vec<AnalysisRetry>,
) -> Result<Option<FloquetAnalysis<NX>>, SwayError>
where
    M: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    F: Fn(f64) -> E,
{
    let mut found = Vec::new();
    let (result, analyses) = floquet_refining(
        model,
        &family(a),
        period,
        guess,
        &options.floquet,
        &options.floquet.spectral_rk4(),
        options.retry_refinements,
        a,
        &mut found,
    );
    *evaluations += analyses;
    retries.extend(found.iter().map(AnalysisRetry::from));
    match result {
        Ok(fl) => Ok(Some(fl)),
        Err(e) if e.is_escape() => Ok(None),
        Err(e) => Err(SwayError::from(e)),
    }
}

/// The classification of a loss of stability told above [`Classified`],
/// each analysis run again like the search's after an escape
/// ([`floquet_retrying`]): `None` when either escapes on every grid. The
/// analyses are counted in `evaluations`, their retries recorded in
/// `retries`.
#[allow(clippy::too_many_arguments)]
pub(super) fn classify_instability<M, E, F, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    family: &F,
    period: f64,
    lower: f64,
    upper: f64,
    guess: &SVector<f64, NX>,
    options: &ThresholdOptions,
    evaluations: &mut usize,
    retries: &mut Vec<AnalysisRetry>,
) -> Result<Option<Classified<NX>>, SwayError>
where
    M: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    F: Fn(f64) -> E,
{
    let mut run = |a: f64, g: &SVector<f64, NX>| {
        floquet_retrying(model, family, period, a, g, options, evaluations, retries)
    };
    let Some(lo) = run(lower, guess)? else {
        return Ok(None);
    };
    let Some(hi) = run(upper, &lo.orbit.x0)? else {
        return Ok(None);
    };
    Ok(Some((
        block_moduli::<M, NQ, NX, NU>(&lo.orbit.monodromy, &lo.invariants),
        block_moduli::<M, NQ, NX, NU>(&hi.orbit.monodromy, &hi.invariants),
        hi.orbit.monodromy,
        OrbitResidual::of(&hi.orbit),
        hi.invariants,
    )))
}

/// The shooting residuals of a periodic orbit.
#[derive(Debug, Clone, Copy)]
pub(super) struct OrbitResidual {
    absolute: f64,
    relative: f64,
}

impl OrbitResidual {
    fn of<const NX: usize>(orbit: &model_core::analysis::PeriodicOrbit<NX>) -> Self {
        Self {
            absolute: orbit.residual,
            relative: orbit.relative_residual,
        }
    }
}

/// The Floquet threshold (module docs) of `model` under the excitations
/// `family(A)` of period `period` (s), from [`rolled_equilibrium`] with
/// `r.initial_roll_rad`, over `r`'s amplitude range; the report carries
/// `r.frequency_hz` and `sway`.
pub(crate) fn floquet_search<M, E, F, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    family: F,
    period: f64,
    r: &ThresholdRequest,
    sway: SwayMode,
) -> Result<ThresholdReport, SwayError>
where
    M: Model<NQ, NX, NU>,
    E: Excitation<NU>,
    F: Fn(f64) -> E,
{
    let guess = rolled_equilibrium(model, r.initial_roll_rad)?;
    let search = threshold_search(
        model,
        &family,
        period,
        &guess,
        r.amplitude_min_m,
        r.amplitude_max_m,
        &r.floquet,
    )?;
    let mut retries: Vec<AnalysisRetry> = search.retries.iter().map(AnalysisRetry::from).collect();
    let t = search.threshold;
    let o = &r.floquet;
    let mut d = floquet_details(o);
    let outcome = match t {
        Threshold::Found {
            amplitude,
            lower,
            upper,
            max_modulus_lower,
            max_modulus_upper,
            evaluations,
        } => {
            d.max_multiplier_below = Some(max_modulus_lower);
            d.max_multiplier_above = Some(max_modulus_upper);
            // The analyses of the classification are counted too.
            let mut evaluations = evaluations;
            // A model without sway states has no blocks to tell apart: its
            // instability is told by the DOFs of the critical vector.
            let classified = if sway_states::<M, NQ, NX, NU>().contains(&true) {
                classify_instability(
                    model,
                    &family,
                    period,
                    lower,
                    upper,
                    &guess,
                    o,
                    &mut evaluations,
                    &mut retries,
                )?
            } else {
                let fl = floquet_retrying(
                    model,
                    &family,
                    period,
                    upper,
                    &guess,
                    o,
                    &mut evaluations,
                    &mut retries,
                )?;
                if let Some(fl) = fl {
                    d.critical_dofs = Some(critical_dofs::<M, NQ, NX, NU>(
                        &fl.orbit.monodromy,
                        &fl.invariants,
                    ));
                    d.orbit_residual = Some(fl.orbit.residual);
                    d.orbit_relative_residual = Some(fl.orbit.relative_residual);
                }
                None
            };
            d.evaluations = Some(evaluations);
            match classified {
                Some((below, above, monodromy, residual, invariants)) => {
                    let critical = critical_dofs::<M, NQ, NX, NU>(&monodromy, &invariants);
                    by_blocks(
                        &mut d,
                        amplitude,
                        [lower, upper],
                        (below, above),
                        residual,
                        critical,
                    )
                }
                // Not classified (the orbit could not be found again): the
                // loss of stability as found.
                None => (Some(amplitude), Outcome::Found, None, Some([lower, upper])),
            }
        }
        other => not_found(other, &mut d, &retries),
    };
    d.retries = retries;
    Ok(floquet_report(r.frequency_hz, sway, d, outcome))
}

/// The threshold, the outcome, the reason and the bracket of a report.
type Found = (Option<f64>, Outcome, Option<String>, Option<[f64; 2]>);

/// The details of a Floquet search with options `o`, before the search
/// fills them in.
fn floquet_details(o: &model_core::analysis::ThresholdOptions) -> FloquetDetails {
    FloquetDetails {
        max_multiplier_below: None,
        max_multiplier_above: None,
        escape_amplitude_m: None,
        last_stable_amplitude_m: None,
        evaluations: None,
        unstable_block: None,
        sway_multipliers: None,
        bounce_multipliers: None,
        critical_dofs: None,
        orbit_residual: None,
        orbit_relative_residual: None,
        steps_per_period: o.floquet.steps_per_period,
        max_h_lambda: o.floquet.max_h_lambda,
        shooting_tolerance: o.floquet.tolerance,
        scan_points: o.scan_points,
        relative_tolerance: o.relative_tolerance,
        retries: Vec::new(),
    }
}

/// A threshold found between the amplitudes `bracket`, classified by the
/// block moduli below and above it, with the residual and the critical
/// DOFs of the orbit above.
fn by_blocks(
    d: &mut FloquetDetails,
    amplitude: f64,
    bracket: [f64; 2],
    (below, above): (BlockModuli, BlockModuli),
    residual: OrbitResidual,
    critical: Vec<CriticalDof>,
) -> Found {
    d.orbit_residual = Some(residual.absolute);
    d.orbit_relative_residual = Some(residual.relative);
    d.critical_dofs = Some(critical);
    // Blocks that do not separate classify nothing: the loss of stability
    // as found, with its critical DOFs.
    if !(below.decoupled && above.decoupled) {
        return (Some(amplitude), Outcome::Found, None, Some(bracket));
    }
    d.sway_multipliers = Some([below.sway, above.sway]);
    d.bounce_multipliers = Some([below.bounce, above.bounce]);
    if above.sway > 1.0 || above.sway >= above.bounce {
        d.unstable_block = Some("sway");
        (Some(amplitude), Outcome::Found, None, Some(bracket))
    } else {
        d.unstable_block = Some("bounce");
        (
            None,
            Outcome::BounceUnstable,
            Some(format!(
                "the forced bounce response loses stability at {} mm \
                 (bounce |multiplier| {}, sway {}) before the sway does: \
                 no sway threshold below it",
                sig(1e3 * amplitude, 4),
                Shortest(above.bounce),
                Shortest(above.sway)
            )),
            Some(bracket),
        )
    }
}

/// What a search that found no threshold reports (`retries`: the
/// analyses run again after an escape).
fn not_found(t: Threshold, d: &mut FloquetDetails, retries: &[AnalysisRetry]) -> Found {
    match t {
        Threshold::NoneBelow {
            max_amplitude,
            max_modulus,
        } => {
            d.max_multiplier_below = Some(max_modulus);
            (
                None,
                Outcome::StableUpToMax,
                Some(format!(
                    "no instability up to the largest amplitude {} m \
                     (max |multiplier| {} there); raise --amplitude-max-m",
                    Shortest(max_amplitude),
                    Shortest(max_modulus)
                )),
                None,
            )
        }
        Threshold::UnstableAtMin {
            amplitude,
            max_modulus,
        } => {
            d.max_multiplier_above = Some(max_modulus);
            (
                None,
                Outcome::UnstableAtMin,
                Some(format!(
                    "already unstable at the smallest amplitude {} m \
                     (max |multiplier| {}); lower --amplitude-min-m",
                    Shortest(amplitude),
                    Shortest(max_modulus)
                )),
                None,
            )
        }
        Threshold::ResponseEscapes {
            amplitude,
            last_stable,
            reason,
        } => {
            d.escape_amplitude_m = Some(amplitude);
            d.last_stable_amplitude_m = last_stable;
            // The retries there, which did not find the orbit either.
            let retried = retries
                .iter()
                .rev()
                .find(|q| q.amplitude_m == amplitude && q.recovered_steps_per_period.is_none())
                .map_or(String::new(), |q| {
                    format!(
                        "; run again {}: {}",
                        if q.attempts == 1 {
                            "with twice the steps per period".to_owned()
                        } else {
                            format!(
                                "{} times, each with twice the steps per period of the one \
                                 before",
                                q.attempts
                            )
                        },
                        q.retry_reason.as_deref().unwrap_or("?")
                    )
                });
            (
                None,
                Outcome::ResponseEscapes,
                Some(format!(
                    "the forced response escapes at {} m before any loss of \
                     stability was seen: {reason}{retried}",
                    Shortest(amplitude)
                )),
                None,
            )
        }
        other => (
            None,
            Outcome::ResponseEscapes,
            Some(format!("unrecognised outcome {other:?}")),
            None,
        ),
    }
}

/// The report of a Floquet search.
fn floquet_report(
    frequency_hz: f64,
    sway: SwayMode,
    d: FloquetDetails,
    (threshold, outcome, reason, bracket): Found,
) -> ThresholdReport {
    ThresholdReport {
        method: ThresholdMethod::Floquet,
        frequency_hz,
        threshold_amplitude_m: threshold,
        outcome,
        reason,
        bracket_m: bracket,
        sway,
        details: ThresholdDetails::Floquet(d),
    }
}
