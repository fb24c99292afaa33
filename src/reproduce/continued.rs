//! The continued branches of Figs. 6-8: the periodic responses of a
//! 3-DOF car body under the bogie frame bounce `z0 = A cos(2 pi f t)`,
//! followed by numerical continuation
//! ([`model_core::analysis::continuation`]) in the amplitude or the
//! frequency, unstable parts included, with the swaying (period-2T)
//! branches switched onto at every period doubling.
//!
//! Each orbit is measured as the sweeps measure their last window: the
//! harmonic at `f` of the relative bounce `z_c - z0` and the harmonics at
//! `f / 2` of the roll `theta_c` and the lateral `y_c`, over a window of
//! two excitation periods of the orbit itself (the same RK4 steps as the
//! shooting, from the orbit's state at `t = 0`).

use std::f64::consts::PI;
use std::time::Instant;

use model_core::analysis::{
    continue_orbits, orbit_at, switch_at_period_doubling, BifurcationKind, Branch,
    ContinuationOptions, Detuning, Forcing, Parameter, Projection, SwayKind, ThresholdOptions,
};
use model_core::integrate::rk4_step_inplace;
use model_core::nalgebra::SVector;
use model_core::number::Shortest;
use model_core::{Excitation, Harmonic, Model};
use serde::Serialize;

use super::{sig, ReproduceError, Table};
use crate::figures::{branch_series, LinePlot, Series};
use crate::models::ThreeDof;
use crate::sway::{self, Quantity, SweepOver, SweepRow, ThresholdMethod, ThresholdRequest};

/// Relative tolerance of the Floquet threshold searches that the
/// period doublings are compared with (the CLI's default is `1e-4`).
pub const FLOQUET_TOLERANCE: f64 = 1e-9;

/// The excitation family of the continuation: `z0 = A cos(2 pi f t)`.
pub fn harmonic(frequency_hz: f64, amplitude: f64) -> Harmonic {
    Harmonic::from_hz(amplitude, frequency_hz)
}

/// The amplitudes of an orbit, as the sweeps measure them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct OrbitAmplitudes {
    /// Harmonic at `f` of `z_c - z0` (m).
    pub relative_bounce_m: f64,
    /// Harmonic at `f / 2` of `theta_c` (rad).
    pub roll_rad: f64,
    /// Harmonic at `f / 2` of `y_c` (m).
    pub lateral_m: f64,
    /// Largest `|y_c - h theta_c|` over the window: the lateral travel of
    /// the secondary suspension (m).
    pub peak_travel_m: f64,
}

impl OrbitAmplitudes {
    /// The value of `q` in the units of the figures (mm, mrad).
    pub fn of(&self, q: Quantity) -> f64 {
        1e3 * match q {
            Quantity::RelativeBounce => self.relative_bounce_m,
            Quantity::Roll => self.roll_rad,
            Quantity::Lateral => self.lateral_m,
        }
    }
}

/// The amplitudes of the orbit through `state` at `t = 0` under
/// `z0 = amplitude cos(2 pi frequency_hz t)`: RK4 with `steps_per_period`
/// steps per excitation period over two periods,
/// `|2/n sum_j x_j exp(-i 2 pi k f t_j)|` over the `n` step starts
/// (`k = 1` for the bounce, `1/2` for roll and lateral). The model's
/// first three states are `z_c`, `y_c`, `theta_c` and `h` its parameter
/// of that name.
pub fn orbit_amplitudes<M: Model<3, 6, 1>>(
    model: &M,
    frequency_hz: f64,
    amplitude: f64,
    steps_per_period: usize,
    state: &[f64],
) -> OrbitAmplitudes {
    let h_lever = model.param("h").unwrap_or(0.0);
    let excitation = harmonic(frequency_hz, amplitude);
    let period = 1.0 / frequency_hz;
    let n = 2 * steps_per_period.max(1);
    let dt = 2.0 * period / n as f64;
    let mut x = SVector::<f64, 6>::from_iterator(state.iter().copied());
    let (mut b, mut r, mut l) = ([0.0f64; 2], [0.0f64; 2], [0.0f64; 2]);
    let mut peak = 0.0f64;
    for j in 0..n {
        let t = j as f64 * dt;
        let z0 = excitation.sample(t).value[0];
        let w1 = 2.0 * PI * frequency_hz * t;
        let w2 = 0.5 * w1;
        let rel = x[0] - z0;
        b[0] += rel * w1.cos();
        b[1] -= rel * w1.sin();
        r[0] += x[2] * w2.cos();
        r[1] -= x[2] * w2.sin();
        l[0] += x[1] * w2.cos();
        l[1] -= x[1] * w2.sin();
        peak = peak.max((x[1] - h_lever * x[2]).abs());
        rk4_step_inplace(model, &excitation, t, &mut x, dt);
    }
    let amp = |c: [f64; 2]| 2.0 / n as f64 * c[0].hypot(c[1]);
    OrbitAmplitudes {
        relative_bounce_m: amp(b),
        roll_rad: amp(r),
        lateral_m: amp(l),
        peak_travel_m: peak,
    }
}

/// One measured orbit of a branch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MeasuredPoint {
    /// Excitation frequency (Hz).
    pub frequency_hz: f64,
    /// Excitation amplitude (m).
    pub amplitude_m: f64,
    /// Stable orbit.
    pub stable: bool,
    /// Largest Floquet multiplier modulus.
    pub max_multiplier: f64,
    /// The amplitudes.
    pub amplitudes: OrbitAmplitudes,
    /// The state at `t = 0`.
    pub state: [f64; 6],
}

fn state6(v: &[f64]) -> [f64; 6] {
    let mut s = [0.0; 6];
    for (a, b) in s.iter_mut().zip(v) {
        *a = *b;
    }
    s
}

/// A located bifurcation, measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeasuredBifurcation {
    /// Its kind.
    pub kind: BifurcationKind,
    /// Excitation frequency (Hz).
    pub frequency_hz: f64,
    /// Excitation amplitude (m).
    pub amplitude_m: f64,
    /// The critical multiplier (real, imaginary part).
    pub critical: (f64, f64),
    /// Located to the continuation's tolerance.
    pub located: bool,
    /// The amplitudes of the orbit there.
    pub amplitudes: OrbitAmplitudes,
}

/// A continued branch with its measured orbits.
#[derive(Debug, Clone)]
pub struct ContinuedBranch {
    /// `forced` or `swaying`.
    pub label: &'static str,
    /// The branch.
    pub branch: Branch<6>,
    /// Its orbits, measured, in branch order.
    pub points: Vec<MeasuredPoint>,
    /// Its bifurcations, measured.
    pub bifurcations: Vec<MeasuredBifurcation>,
}

impl ContinuedBranch {
    fn new<M: Model<3, 6, 1>>(model: &M, label: &'static str, branch: Branch<6>) -> Self {
        let n = branch.steps_per_period;
        let points = branch
            .points
            .iter()
            .map(|p| MeasuredPoint {
                frequency_hz: p.frequency_hz,
                amplitude_m: p.amplitude,
                stable: p.stable,
                max_multiplier: p.max_modulus,
                amplitudes: orbit_amplitudes(model, p.frequency_hz, p.amplitude, n, &p.state),
                state: state6(&p.state),
            })
            .collect();
        let bifurcations = branch
            .bifurcations
            .iter()
            .map(|b| MeasuredBifurcation {
                kind: b.kind,
                frequency_hz: b.frequency_hz,
                amplitude_m: b.amplitude,
                critical: (b.critical.re, b.critical.im),
                located: b.located,
                amplitudes: orbit_amplitudes(model, b.frequency_hz, b.amplitude, n, &b.state),
            })
            .collect();
        Self {
            label,
            branch,
            points,
            bifurcations,
        }
    }

    /// The period doublings.
    pub fn period_doublings(&self) -> impl Iterator<Item = &MeasuredBifurcation> {
        self.bifurcations
            .iter()
            .filter(|b| b.kind == BifurcationKind::PeriodDoubling)
    }
}

/// The forced response and the swaying branches from its period
/// doublings.
#[derive(Debug, Clone)]
pub struct Response {
    /// The forced (period-T) response.
    pub forced: ContinuedBranch,
    /// One swaying (period-2T) branch per period doubling of `forced`.
    pub swaying: Vec<ContinuedBranch>,
    /// Wall time of the continuation and the measures (s).
    pub seconds: f64,
}

impl Response {
    /// Every branch, the forced one first.
    pub fn branches(&self) -> impl Iterator<Item = &ContinuedBranch> {
        std::iter::once(&self.forced).chain(&self.swaying)
    }

    /// The measured orbit of the first swaying branch at the amplitude or
    /// frequency `value` ([`orbit_at`]), `None` outside it.
    ///
    /// # Errors
    /// [`ReproduceError::Analysis`] when the corrector fails there.
    pub fn swaying_at<M: Model<3, 6, 1> + Clone>(
        &self,
        model: &M,
        value: f64,
        section: &'static str,
    ) -> Result<Option<MeasuredPoint>, ReproduceError> {
        let Some(s) = self.swaying.first() else {
            return Ok(None);
        };
        let inside = s
            .branch
            .points
            .windows(2)
            .any(|w| (w[0].parameter - value) * (w[1].parameter - value) <= 0.0);
        if !inside {
            return Ok(None);
        }
        let p = orbit_at(model, harmonic, &s.branch, value, &options())
            .map_err(|e| ReproduceError::analysis(section, e))?;
        Ok(Some(MeasuredPoint {
            frequency_hz: p.frequency_hz,
            amplitude_m: p.amplitude,
            stable: p.stable,
            max_multiplier: p.max_modulus,
            amplitudes: orbit_amplitudes(
                model,
                p.frequency_hz,
                p.amplitude,
                s.branch.steps_per_period,
                &p.state,
            ),
            state: state6(&p.state),
        }))
    }
}

/// The continuation settings of the reproduction: the defaults (256 RK4
/// steps per period at least, single shooting, corrector to `1e-10`).
pub fn options() -> ContinuationOptions {
    ContinuationOptions::default()
}

/// Continues the response of `model` in `parameter` over `[from, to]`
/// (Hz or m) with the other excitation parameter `fixed`, from its rest
/// state with a roll of `1e-4` rad, and switches at every period
/// doubling.
///
/// # Errors
/// [`ReproduceError::Analysis`] of `section` when a continuation cannot
/// start.
pub fn response<M: Model<3, 6, 1> + Clone>(
    model: &M,
    parameter: Parameter,
    from: f64,
    to: f64,
    fixed: f64,
    section: &'static str,
) -> Result<Response, ReproduceError> {
    let fail = |e: &dyn std::fmt::Display| ReproduceError::analysis(section, e);
    let start = Instant::now();
    let guess = sway::rolled_equilibrium(model, 1e-4).map_err(|e| fail(&e))?;
    let forcing = match parameter {
        Parameter::Frequency => Forcing::new(from, fixed),
        _ => Forcing::new(fixed, from),
    };
    let o = options();
    let forced = continue_orbits(model, harmonic, forcing, &parameter, from, to, &guess, &o)
        .map_err(|e| fail(&e))?;
    let mut swaying = Vec::new();
    for pd in forced.of_kind(BifurcationKind::PeriodDoubling) {
        let s =
            switch_at_period_doubling(model, harmonic, &forced, pd, &o).map_err(|e| fail(&e))?;
        swaying.push(ContinuedBranch::new(model, "swaying", s));
    }
    let forced = ContinuedBranch::new(model, "forced", forced);
    Ok(Response {
        forced,
        swaying,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// `(x, y, stable)` of a branch in a figure.
type BranchPoint = (f64, f64, bool);

/// `plot` with the branches of `response` added for quantity `q`
/// (stable solid, unstable dashed) and the period doublings marked.
pub fn add_to_figure(
    plot: LinePlot,
    over: SweepOver,
    q: Quantity,
    response: &Response,
) -> LinePlot {
    add_labelled(plot, over, q, response, "")
}

/// [`add_to_figure`] with `suffix` after every legend text.
pub fn add_labelled(
    mut plot: LinePlot,
    over: SweepOver,
    q: Quantity,
    response: &Response,
    suffix: &str,
) -> LinePlot {
    let x_of = |f: f64, a: f64| match over {
        SweepOver::Frequency => f,
        SweepOver::Amplitude => 1e3 * a,
    };
    let label = |b: &ContinuedBranch| match b.label {
        "swaying" => format!("continuation, swaying (2T){suffix}"),
        _ => format!("continuation, forced (T){suffix}"),
    };
    // One legend entry per kind of branch: the swaying branches are
    // joined with breaks between them.
    let mut runs: Vec<(String, Vec<BranchPoint>)> = Vec::new();
    for b in response.branches() {
        let pts: Vec<BranchPoint> = b
            .points
            .iter()
            .map(|p| {
                (
                    x_of(p.frequency_hz, p.amplitude_m),
                    p.amplitudes.of(q),
                    p.stable,
                )
            })
            .collect();
        match runs.iter_mut().find(|r| r.0 == label(b)) {
            Some(r) => {
                r.1.push((f64::NAN, f64::NAN, pts.first().is_some_and(|p| p.2)));
                r.1.extend(pts);
            }
            None => runs.push((label(b), pts)),
        }
    }
    for (l, pts) in runs {
        for s in branch_series(&l, &pts) {
            if s.points.iter().any(|p| p.1.is_finite()) {
                plot = plot.series(s);
            }
        }
    }
    let marks: Vec<(f64, f64)> = response
        .forced
        .period_doublings()
        .map(|b| (x_of(b.frequency_hz, b.amplitude_m), b.amplitudes.of(q)))
        .collect();
    if !marks.is_empty() {
        plot = plot.series(Series::points(
            format!("period doubling (continuation){suffix}"),
            marks,
        ));
    }
    plot
}

/// The header of [`branches_csv`].
pub const BRANCHES_CSV_HEADER: &str = "branch,index,period_multiple,frequency_hz,amplitude_m,stable,max_multiplier,relative_bounce_m,roll_rad,lateral_m,peak_travel_m";

/// Every orbit of the branches of `response` as CSV
/// ([`BRANCHES_CSV_HEADER`]; SI units; `index` counts the swaying
/// branches).
pub fn branches_csv(response: &Response) -> String {
    let mut s = String::from(BRANCHES_CSV_HEADER);
    s.push('\n');
    let mut k = 0;
    for b in response.branches() {
        let index = if b.label == "swaying" {
            k += 1;
            k
        } else {
            0
        };
        for p in &b.points {
            let a = &p.amplitudes;
            s.push_str(&format!(
                "{},{index},{},{},{},{},{},{},{},{},{}\n",
                b.label,
                b.branch.period_multiple,
                Shortest(p.frequency_hz),
                Shortest(p.amplitude_m),
                p.stable,
                Shortest(p.max_multiplier),
                Shortest(a.relative_bounce_m),
                Shortest(a.roll_rad),
                Shortest(a.lateral_m),
                Shortest(a.peak_travel_m)
            ));
        }
    }
    s
}

/// The header of [`bifurcations_csv`].
pub const BIFURCATIONS_CSV_HEADER: &str =
    "branch,kind,frequency_hz,amplitude_m,critical_re,critical_im,located,relative_bounce_m";

/// The bifurcations of every branch of `response` as CSV
/// ([`BIFURCATIONS_CSV_HEADER`]).
pub fn bifurcations_csv(response: &Response) -> String {
    let mut s = String::from(BIFURCATIONS_CSV_HEADER);
    s.push('\n');
    for b in response.branches() {
        for f in &b.bifurcations {
            s.push_str(&format!(
                "{},{},{},{},{},{},{},{}\n",
                b.label,
                f.kind.name(),
                Shortest(f.frequency_hz),
                Shortest(f.amplitude_m),
                Shortest(f.critical.0),
                Shortest(f.critical.1),
                f.located,
                Shortest(f.amplitudes.relative_bounce_m)
            ));
        }
    }
    s
}

/// A one-line summary of `response` for the notes.
pub fn summary(response: &Response) -> String {
    let pds: Vec<String> = response
        .forced
        .period_doublings()
        .map(|b| {
            format!(
                "({} Hz, {} mm)",
                sig(b.frequency_hz, 10),
                sig(1e3 * b.amplitude_m, 10)
            )
        })
        .collect();
    let sway: Vec<String> = response
        .swaying
        .iter()
        .map(|s| {
            let stable = s.points.iter().filter(|p| p.stable).count();
            format!(
                "{} points ({stable} stable), stop: {}",
                s.points.len(),
                stop_text(&s.branch.stop)
            )
        })
        .collect();
    format!(
        "forced branch {} points, stop: {}; period doublings {}; swaying branches: {}; {} s",
        response.forced.points.len(),
        stop_text(&response.forced.branch.stop),
        if pds.is_empty() {
            "none".to_owned()
        } else {
            pds.join(", ")
        },
        if sway.is_empty() {
            "none".to_owned()
        } else {
            sway.join("; ")
        },
        sig(response.seconds, 2)
    )
}

/// A stop reason in words.
pub fn stop_text(stop: &model_core::analysis::StopReason) -> String {
    use model_core::analysis::StopReason as S;
    match stop {
        S::RangeLeft { bound, .. } => format!("range end {}", sig(*bound, 8)),
        S::StepUnderflow {
            parameter, reason, ..
        } => format!("step underflow at {} ({reason})", sig(*parameter, 8)),
        S::Escape { parameter, reason } => format!("escape at {} ({reason})", sig(*parameter, 8)),
        S::MaxPoints { points } => format!("{points} points"),
        S::Rejoined { parameter } => {
            format!("rejoined the forced branch near {}", sig(*parameter, 8))
        }
        other => format!("{other:?}"),
    }
}

fn rel(x: f64, reference: f64) -> String {
    format!("{:+.2e}", (x - reference) / reference)
}

fn mm_full(x: f64) -> String {
    format!("{} mm", sig(1e3 * x, 10))
}

/// The tongue edge of the multiple-scales threshold at amplitude `a`
/// between `inside` (threshold below `a`) and `outside` (above, or
/// none), by bisection in frequency to `1e-12` Hz.
fn mms_edge(model: &ThreeDof, a: f64, mut inside: f64, mut outside: f64) -> Option<f64> {
    let below = |f: f64| {
        sway::threshold(model, &ThresholdRequest::new(ThresholdMethod::Mms, f))
            .ok()
            .and_then(|r| r.threshold_amplitude_m)
            .is_some_and(|t| t < a)
    };
    if !below(inside) || below(outside) {
        return None;
    }
    while (inside - outside).abs() > 1e-12 {
        let mid = 0.5 * (inside + outside);
        if below(mid) {
            inside = mid;
        } else {
            outside = mid;
        }
    }
    Some(0.5 * (inside + outside))
}

/// The rows that compare the continuation with the other methods: every
/// period doubling against the Floquet threshold search
/// ([`sway::threshold`], bisected to [`FLOQUET_TOLERANCE`]) and the
/// multiple-scales threshold at its frequency (and, for a frequency
/// response, the multiple-scales tongue edge at its amplitude); the
/// swaying branch at `check_amplitudes` against the multiple-scales
/// coupled branch and the converged swaying RK4 steady states of
/// `rk4_rows` (down sweep first), whose windows settled to `rk4_rel_tol`.
///
/// # Errors
/// [`ReproduceError::Analysis`] of `section` when a threshold search or
/// a corrector fails.
#[allow(clippy::too_many_arguments)]
pub fn comparison_table(
    model: &ThreeDof,
    amplitude: &Response,
    frequency: &[(f64, &Response)],
    check_amplitudes: &[f64],
    rk4_rows: &[SweepRow],
    rk4_rel_tol: f64,
    excited_roll_rad: f64,
    section: &'static str,
) -> Result<Table, ReproduceError> {
    let fail = |e: &dyn std::fmt::Display| ReproduceError::analysis(section, e);
    let mut t = Table::new(
        "Continuation against the Floquet threshold search, the multiple scales and the RK4 steady states",
        &[
            "continuation",
            "value",
            "compared with",
            "its value",
            "relative difference (theirs - continuation) / continuation",
        ],
    );
    let floquet_at = |f: f64| -> Result<Option<f64>, ReproduceError> {
        let mut req = ThresholdRequest::new(ThresholdMethod::Floquet, f);
        req.floquet = ThresholdOptions::default().relative_tolerance(FLOQUET_TOLERANCE);
        Ok(sway::threshold(model, &req)
            .map_err(|e| fail(&e))?
            .threshold_amplitude_m)
    };
    let mms_at = |f: f64| -> Result<Option<f64>, ReproduceError> {
        Ok(
            sway::threshold(model, &ThresholdRequest::new(ThresholdMethod::Mms, f))
                .map_err(|e| fail(&e))?
                .threshold_amplitude_m,
        )
    };
    let opt = |v: Option<f64>| v.map_or_else(|| "none".to_owned(), mm_full);
    let opt_rel = |v: Option<f64>, r: f64| v.map_or_else(|| "n/a".to_owned(), |v| rel(v, r));
    for pd in amplitude.forced.period_doublings() {
        let what = format!(
            "period doubling of the amplitude response at {} Hz: A",
            sig(pd.frequency_hz, 17)
        );
        let fl = floquet_at(pd.frequency_hz)?;
        t.row(vec![
            what.clone(),
            mm_full(pd.amplitude_m),
            format!(
                "Floquet threshold at that frequency (bisected to {FLOQUET_TOLERANCE:e} relative)"
            ),
            opt(fl),
            opt_rel(fl, pd.amplitude_m),
        ]);
        let m = mms_at(pd.frequency_hz)?;
        t.row(vec![
            what,
            mm_full(pd.amplitude_m),
            "multiple-scales threshold at that frequency (exact projection, consistent detuning)"
                .into(),
            opt(m),
            opt_rel(m, pd.amplitude_m),
        ]);
    }
    for (a, r) in frequency {
        let pds: Vec<&MeasuredBifurcation> = r.forced.period_doublings().collect();
        let centre = match pds.as_slice() {
            [lo, hi] => Some(0.5 * (lo.frequency_hz + hi.frequency_hz)),
            _ => None,
        };
        for (k, pd) in pds.iter().enumerate() {
            let edge = if pds.len() == 2 {
                ["lower", "upper"][k]
            } else {
                "an"
            };
            let what = format!(
                "{edge} edge of the tongue at A = {} mm (period doubling of the frequency response)",
                sig(1e3 * a, 4)
            );
            let fl = floquet_at(pd.frequency_hz)?;
            t.row(vec![
                format!("{what}: f = {} Hz, A", sig(pd.frequency_hz, 14)),
                mm_full(*a),
                format!("Floquet threshold at that frequency (bisected to {FLOQUET_TOLERANCE:e} relative)"),
                opt(fl),
                opt_rel(fl, *a),
            ]);
            let m = mms_at(pd.frequency_hz)?;
            t.row(vec![
                format!("{what}: f = {} Hz, A", sig(pd.frequency_hz, 14)),
                mm_full(*a),
                "multiple-scales threshold at that frequency".into(),
                opt(m),
                opt_rel(m, *a),
            ]);
            // The multiple-scales tongue edge on the same side, bracketed
            // between the tongue's centre and the end of the range.
            let mms_centre = centre.unwrap_or(pd.frequency_hz);
            let outer = if k == 0 {
                r.forced.branch.from.min(r.forced.branch.to)
            } else {
                r.forced.branch.from.max(r.forced.branch.to)
            };
            let me = mms_edge(model, *a, mms_centre, outer);
            t.row(vec![
                format!("{what}: f"),
                format!("{} Hz", sig(pd.frequency_hz, 14)),
                "multiple-scales tongue edge at that amplitude (bisected to 1e-12 Hz)".into(),
                me.map_or_else(|| "none".to_owned(), |f| format!("{} Hz", sig(f, 14))),
                opt_rel(me, pd.frequency_hz),
            ]);
        }
    }
    let sway_mode = sway::sway_mode(model, SwayKind::LowerCentre).map_err(|e| fail(&e))?;
    let f_b = amplitude
        .forced
        .points
        .first()
        .map_or(sway_mode.bounce_frequency_hz, |p| p.frequency_hz);
    for &a in check_amplitudes {
        let Some(c) = amplitude.swaying_at(model, a, section)? else {
            continue;
        };
        let mms = sway::mms_curve(
            model,
            SwayKind::LowerCentre,
            Projection::Exact,
            Detuning::Consistent,
            SweepOver::Amplitude,
            &[a],
            f_b,
        )
        .map_err(|e| fail(&e))?;
        let plus = mms.first().and_then(|r| r.plus);
        let pick = |dir: &str| {
            rk4_rows.iter().find(|r| {
                r.direction == dir
                    && (r.amplitude_m - a).abs() < 1e-12
                    && r.converged
                    && r.roll_rad > excited_roll_rad
            })
        };
        let rk = pick("down").or_else(|| pick("up"));
        let quantities = [
            (
                "roll theta_c (harmonic at f/2)",
                c.amplitudes.roll_rad,
                plus.map(|p| p.roll_rad),
                rk.map(|r| r.roll_rad),
                "rad",
            ),
            (
                "lateral y_c (harmonic at f/2)",
                c.amplitudes.lateral_m,
                plus.map(|p| p.lateral_m),
                rk.map(|r| r.lateral_m),
                "m",
            ),
            (
                "relative bounce z_c - z0 (harmonic at f)",
                c.amplitudes.relative_bounce_m,
                plus.map(|p| p.relative_bounce_m),
                rk.map(|r| r.relative_bounce_m),
                "m",
            ),
        ];
        for (name, value, m, k, unit) in quantities {
            let what = format!(
                "swaying branch at A = {} mm{}: {name}",
                sig(1e3 * a, 4),
                if c.stable { "" } else { " (unstable)" }
            );
            let v = |x: f64| format!("{} {unit}", sig(x, 7));
            t.row(vec![
                what.clone(),
                v(value),
                "multiple-scales coupled branch (+)".into(),
                m.map_or_else(|| "none".to_owned(), v),
                opt_rel(m, value),
            ]);
            t.row(vec![
                what,
                v(value),
                match rk {
                    Some(r) => format!(
                        "RK4 steady state ({} sweep, {} s, windows settled to {rk4_rel_tol:e})",
                        r.direction,
                        sig(r.t_end_s, 4)
                    ),
                    None => "RK4 steady state".into(),
                },
                k.map_or_else(|| "no converged swaying point".to_owned(), v),
                opt_rel(k, value),
            ]);
        }
    }
    Ok(t)
}
