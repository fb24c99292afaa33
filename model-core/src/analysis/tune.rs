//! Tuning one parameter so that two modes stand in a given frequency
//! ratio (the 2:1 bounce / lower-centre sway condition of an
//! autoparametric resonance, or any other).
//!
//! [`tune_frequency_ratio`] solves `f_a(p) / f_b(p) = r` for the
//! parameter `p` by bracketing and bisection on `ln p`: the modes are the
//! undamped modes of [`modal_analysis`] about the static equilibrium at
//! zero input, found again at every trial value by their
//! [`ModeSelector`].

use nalgebra::SVector;
use serde::Serialize;

use super::linear::{static_equilibrium, EquilibriumOptions};
use super::modes::{modal_analysis, ModalAnalysis, ModalOptions, Mode, SwayKind};
use super::AnalysisError;
use crate::model::{InputSample, Model};
use crate::number::Shortest;

/// Which mode of a modal analysis.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModeSelector {
    /// The `n`-th mode in frequency order, from 1.
    Index(usize),
    /// The lowest mode whose sway is of this kind.
    Sway(SwayKind),
    /// The lowest mode whose label equals this text, or else contains
    /// every word of it (words split at spaces and `-`).
    Label(String),
}

impl ModeSelector {
    /// A selector from text: a whole number is an index from 1;
    /// `lower-sway` and `upper-sway` are the lowest lower- and
    /// upper-centre sway modes; anything else is a label.
    pub fn parse(text: &str) -> Self {
        let t = text.trim();
        if let Ok(n) = t.parse::<usize>() {
            return Self::Index(n);
        }
        match t {
            "lower-sway" | "lower-centre-sway" | "lower-center-sway" => {
                Self::Sway(SwayKind::LowerCentre)
            }
            "upper-sway" | "upper-centre-sway" | "upper-center-sway" => {
                Self::Sway(SwayKind::UpperCentre)
            }
            _ => Self::Label(t.to_owned()),
        }
    }
}

impl core::fmt::Display for ModeSelector {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Index(n) => write!(f, "{n}"),
            Self::Sway(SwayKind::LowerCentre) => f.write_str("lower-sway"),
            Self::Sway(SwayKind::UpperCentre) => f.write_str("upper-sway"),
            Self::Label(l) => f.write_str(l),
        }
    }
}

/// The mode of `modal` that `selector` names (the modes are in frequency
/// order).
///
/// # Errors
/// [`AnalysisError::ModeNotFound`] listing the modes.
pub fn select_mode<'m>(
    modal: &'m ModalAnalysis,
    selector: &ModeSelector,
) -> Result<&'m Mode, AnalysisError> {
    let found = match selector {
        ModeSelector::Index(n) => n.checked_sub(1).and_then(|i| modal.modes.get(i)),
        ModeSelector::Sway(kind) => modal
            .modes
            .iter()
            .find(|m| m.sway.as_ref().is_some_and(|s| s.kind == *kind)),
        ModeSelector::Label(text) => {
            let words: Vec<String> = text
                .split(|c: char| c.is_whitespace() || c == '-')
                .filter(|w| !w.is_empty())
                .map(str::to_lowercase)
                .collect();
            modal
                .modes
                .iter()
                .find(|m| m.label.eq_ignore_ascii_case(text))
                .or_else(|| {
                    modal.modes.iter().find(|m| {
                        let label = m.label.to_lowercase();
                        !words.is_empty() && words.iter().all(|w| label.contains(w.as_str()))
                    })
                })
        }
    };
    found.ok_or_else(|| AnalysisError::ModeNotFound {
        selector: selector.to_string(),
        available: modal
            .modes
            .iter()
            .enumerate()
            .map(|(i, m)| {
                format!(
                    "{} `{}` ({} Hz)",
                    i + 1,
                    m.label,
                    crate::number::Shortest(m.frequency_hz)
                )
            })
            .collect::<Vec<_>>()
            .join(", "),
    })
}

/// Settings of [`tune_frequency_ratio`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TuneOptions {
    /// Search range of the parameter, as factors of its current value
    /// (default `[1e-3, 1e3]`): the bracket grows by factors of 2 from
    /// the current value until the ratio is crossed or the range is left.
    pub range_factor: [f64; 2],
    /// Bisection stops when the bracket's relative width is below this
    /// (default `1e-12`).
    pub relative_tolerance: f64,
}

impl Default for TuneOptions {
    fn default() -> Self {
        Self {
            range_factor: [1e-3, 1e3],
            relative_tolerance: 1e-12,
        }
    }
}

/// One of the two modes at the solution.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TunedMode {
    /// The selector as given.
    pub selector: String,
    /// The mode's label.
    pub label: String,
    /// Undamped natural frequency (Hz).
    pub frequency_hz: f64,
}

/// The solution of [`tune_frequency_ratio`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Tuning {
    /// The tuned parameter.
    pub param: String,
    /// Its value before tuning (SI).
    pub initial_value: f64,
    /// Its solved value (SI).
    pub value: f64,
    /// The ratio asked for.
    pub target_ratio: f64,
    /// `f_a / f_b` at the solved value.
    pub ratio: f64,
    /// The two modes at the solution.
    pub modes: [TunedMode; 2],
    /// Modal analyses performed.
    pub evaluations: usize,
}

/// `ln(f_a / f_b)` of `model` with its current parameters, and the modes.
fn log_ratio<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    a: &ModeSelector,
    b: &ModeSelector,
) -> Result<(f64, [TunedMode; 2]), AnalysisError>
where
    M: Model<NQ, NX, NU>,
{
    // From the rest state: zero for a model without internal states, the
    // gas at its rest mass and temperature for an air spring (from zero
    // gas mass the pressures divide by zero).
    let eq = static_equilibrium(
        model,
        &SVector::zeros(),
        &model.rest_state(),
        &EquilibriumOptions::default(),
    )?;
    let modal = modal_analysis(model, &eq.x, &InputSample::zero(), &ModalOptions::default())?;
    let ma = select_mode(&modal, a)?;
    let mb = select_mode(&modal, b)?;
    let tuned = |s: &ModeSelector, m: &Mode| TunedMode {
        selector: s.to_string(),
        label: m.label.clone(),
        frequency_hz: m.frequency_hz,
    };
    let r = (ma.frequency_hz / mb.frequency_hz).ln();
    if !r.is_finite() {
        return Err(AnalysisError::TuningFailed {
            param: String::new(),
            reason: format!(
                "a mode has no positive frequency ({} Hz, {} Hz)",
                ma.frequency_hz, mb.frequency_hz
            ),
        });
    }
    Ok((r, [tuned(a, ma), tuned(b, mb)]))
}

/// Solves the parameter `param` of `model` so that the undamped
/// frequencies of the modes `a` and `b` stand in the ratio
/// `f_a / f_b = ratio`; `model` keeps the solved value.
///
/// The parameter must be positive; the search brackets the root on
/// `ln p` by doubling the distance from the current value within
/// [`TuneOptions::range_factor`], then bisects.
///
/// # Errors
/// [`AnalysisError::Param`] for an unknown parameter or an invalid trial
/// value, [`AnalysisError::InvalidSetting`] for a ratio that is not
/// positive or a parameter that is not positive,
/// [`AnalysisError::ModeNotFound`] when a selector matches no mode at the
/// current value, [`AnalysisError::TuningFailed`] when the range holds no
/// solution.
pub fn tune_frequency_ratio<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &mut M,
    param: &str,
    ratio: f64,
    a: &ModeSelector,
    b: &ModeSelector,
    options: &TuneOptions,
) -> Result<Tuning, AnalysisError>
where
    M: Model<NQ, NX, NU>,
{
    if !(ratio.is_finite() && ratio > 0.0) {
        return Err(AnalysisError::InvalidSetting {
            name: "ratio",
            value: ratio,
            reason: "must be finite and positive",
        });
    }
    let [lo_f, hi_f] = options.range_factor;
    if !(lo_f.is_finite() && hi_f.is_finite() && lo_f > 0.0 && lo_f <= 1.0 && hi_f >= 1.0) {
        return Err(AnalysisError::InvalidSetting {
            name: "range_factor",
            value: lo_f,
            reason: "must be finite with 0 < low <= 1 <= high",
        });
    }
    let tol = options.relative_tolerance;
    if !(tol.is_finite() && tol > 0.0) {
        return Err(AnalysisError::InvalidSetting {
            name: "relative_tolerance",
            value: tol,
            reason: "must be finite and positive",
        });
    }
    let p0 = model.param(param)?;
    if p0.is_nan() || p0 <= 0.0 {
        return Err(AnalysisError::InvalidSetting {
            name: "param",
            value: p0,
            reason: "the tuned parameter must be positive (the search is on its logarithm)",
        });
    }
    let target = ratio.ln();
    let mut evaluations = 0usize;
    let failed = |reason: String| AnalysisError::TuningFailed {
        param: param.to_owned(),
        reason,
    };
    // g(ln p): the log-ratio error at p; None where the analysis fails at
    // a trial value (the bracket search steps past it).
    let mut g = |model: &mut M, p: f64| -> Result<Option<f64>, AnalysisError> {
        model.set_param(param, p)?;
        evaluations += 1;
        match log_ratio(model, a, b) {
            Ok((r, _)) => Ok(Some(r - target)),
            Err(AnalysisError::ModeNotFound { .. } | AnalysisError::TuningFailed { .. }) => {
                Ok(None)
            }
            Err(e) => Err(e),
        }
    };
    let g0 = match g(model, p0)? {
        Some(v) => v,
        None => {
            // Report the selector that fails at the current value.
            model.set_param(param, p0)?;
            log_ratio(model, a, b)?;
            return Err(failed("the modes cannot be evaluated".into()));
        }
    };
    // Walk out from ln p0 in both directions by doubling steps; a
    // direction's last point of the sign of g0 and its first point of the
    // other sign bracket a root.
    let (ln_lo, ln_hi) = ((p0 * lo_f).ln(), (p0 * hi_f).ln());
    let ln0 = p0.ln();
    let mut last = [ln0, ln0];
    let mut reached = [false, false];
    let mut step = std::f64::consts::LN_2 / 4.0;
    let mut bracket = (g0 == 0.0).then_some((p0, p0));
    while bracket.is_none() {
        let mut any = false;
        for (d, sign) in [(0usize, 1.0f64), (1, -1.0)] {
            if reached[d] {
                continue;
            }
            let x = (ln0 + sign * step).clamp(ln_lo, ln_hi);
            reached[d] = x <= ln_lo || x >= ln_hi;
            any = true;
            match g(model, x.exp())? {
                Some(v) if v == 0.0 || v.signum() != g0.signum() => {
                    let (u, w) = (last[d].min(x), last[d].max(x));
                    bracket = Some((u.exp(), w.exp()));
                    break;
                }
                Some(_) => last[d] = x,
                None => {}
            }
        }
        if !any {
            model.set_param(param, p0)?;
            return Err(failed(format!(
                "the ratio {} is not crossed between {} and {} (factors {} and {} of the \
                 current value {})",
                Shortest(ratio),
                Shortest(p0 * lo_f),
                Shortest(p0 * hi_f),
                Shortest(lo_f),
                Shortest(hi_f),
                Shortest(p0)
            )));
        }
        step *= 2.0;
    }
    let Some((mut lo, mut hi)) = bracket else {
        return Err(failed("no bracket".into()));
    };
    let g_lo = g(model, lo)?.ok_or_else(|| failed("the modes are lost at the bracket".into()))?;
    let mut iterations = 0;
    while (hi - lo) > tol * hi && iterations < 200 {
        iterations += 1;
        let mid = (0.5 * (lo.ln() + hi.ln())).exp();
        match g(model, mid)? {
            Some(0.0) => {
                lo = mid;
                hi = mid;
            }
            Some(v) if v.signum() == g_lo.signum() => lo = mid,
            Some(_) => hi = mid,
            None => {
                return Err(failed(format!(
                    "the modes are lost at {param} = {}",
                    Shortest(mid)
                )))
            }
        }
    }
    let value = (0.5 * (lo.ln() + hi.ln())).exp();
    model.set_param(param, value)?;
    evaluations += 1;
    let (r, modes) = log_ratio(model, a, b)?;
    Ok(Tuning {
        param: param.to_owned(),
        initial_value: p0,
        value,
        target_ratio: ratio,
        ratio: r.exp(),
        modes,
        evaluations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::test_models::Chain2;

    #[test]
    fn a_two_mass_chain_is_tuned_to_the_closed_form() {
        // Chain2: m1 = 2, m2 = 1, k2 = 1000; its frequencies solve
        // 2 w^4 - (k1 + 3 k2) w^2 + k1 k2 = 0. With w_hi = 3 w_lo the sum
        // and product of the roots give 9 (k1 + 3 k2)^2 = 200 k1 k2, i.e.
        // 9 k1^2 - 146000 k1 + 81e6 = 0.
        let disc = (146_000.0f64.powi(2) - 4.0 * 9.0 * 81e6).sqrt();
        let roots = [(146_000.0 - disc) / 18.0, (146_000.0 + disc) / 18.0];
        let mut m = Chain2::default();
        let t = tune_frequency_ratio(
            &mut m,
            "k1",
            3.0,
            &ModeSelector::Index(2),
            &ModeSelector::Index(1),
            &TuneOptions::default(),
        )
        .expect("tuned");
        // Bisection to 1e-12 of a smooth root; the closed form in double
        // precision.
        let near = roots
            .iter()
            .map(|r| (t.value - r).abs() / r)
            .fold(f64::INFINITY, f64::min);
        assert!(near < 1e-9, "{} vs {roots:?}", t.value);
        assert!((t.ratio - 3.0).abs() < 1e-9, "{}", t.ratio);
        assert_eq!(m.param("k1").expect("k1"), t.value);
        // A ratio outside the search range is a typed failure, and the
        // parameter keeps its value.
        let mut m = Chain2::default();
        let e = tune_frequency_ratio(
            &mut m,
            "k1",
            1e3,
            &ModeSelector::Index(2),
            &ModeSelector::Index(1),
            &TuneOptions::default(),
        )
        .expect_err("no solution");
        assert!(matches!(e, AnalysisError::TuningFailed { .. }), "{e}");
        assert_eq!(m.param("k1").expect("k1"), 3000.0);
        let e = tune_frequency_ratio(
            &mut m,
            "k1",
            2.0,
            &ModeSelector::Index(7),
            &ModeSelector::Index(1),
            &TuneOptions::default(),
        )
        .expect_err("no mode 7");
        assert!(matches!(e, AnalysisError::ModeNotFound { .. }), "{e}");
    }

    #[test]
    fn selectors_parse() {
        assert_eq!(ModeSelector::parse("2"), ModeSelector::Index(2));
        assert_eq!(
            ModeSelector::parse("lower-sway"),
            ModeSelector::Sway(SwayKind::LowerCentre)
        );
        assert_eq!(
            ModeSelector::parse("bounce"),
            ModeSelector::Label("bounce".into())
        );
    }
}
