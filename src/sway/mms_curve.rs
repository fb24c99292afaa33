//! The multiple-scales response curves beside the sweeps.

use super::*;

/// Amplitudes of one MMS branch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BranchAmplitudes {
    /// Relative bounce `a1` (m).
    pub relative_bounce_m: f64,
    /// Roll `a2` (rad).
    pub roll_rad: f64,
    /// Lateral `|rho| a2` (m).
    pub lateral_m: f64,
    /// Slow-flow stability.
    pub stable: bool,
}

impl From<&MmsSteadyState> for BranchAmplitudes {
    fn from(s: &MmsSteadyState) -> Self {
        Self {
            relative_bounce_m: s.a1,
            roll_rad: s.a2,
            lateral_m: s.lateral,
            stable: s.is_stable(),
        }
    }
}

/// The first-order steady states at one excitation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MmsRow {
    /// Excitation frequency (Hz).
    pub frequency_hz: f64,
    /// Excitation amplitude (m).
    pub amplitude_m: f64,
    /// The threshold at this frequency (m).
    pub threshold_amplitude_m: Option<f64>,
    /// Number of coupled solutions.
    pub coupled_solutions: usize,
    /// The single-mode branch (no sway).
    pub single: BranchAmplitudes,
    /// The `+` coupled branch.
    pub plus: Option<BranchAmplitudes>,
    /// The `-` coupled branch (a saddle).
    pub minus: Option<BranchAmplitudes>,
}

/// The MMS steady states along a sweep (the analytical curves beside
/// [`sweep`]).
///
/// # Errors
/// Those of [`sway_mode`], [`CarBodyParams::mms_coefficients`] and
/// [`mms_steady_states`] (invalid frequencies or amplitudes).
pub fn mms_curve(
    model: &ThreeDof,
    kind: SwayKind,
    projection: Projection,
    detuning: Detuning,
    over: SweepOver,
    values: &[f64],
    fixed: f64,
) -> Result<Vec<MmsRow>, SwayError> {
    let sway = sway_mode(model, kind)?;
    let c = mms_coefficients(model, &sway, projection)?;
    let mut ascending = values.to_vec();
    ascending.sort_by(f64::total_cmp);
    ascending
        .iter()
        .map(|&v| {
            let (f, a) = over.point(v, fixed);
            let omega = 2.0 * PI * f;
            let st = mms_steady_states(&c, omega, a, detuning)?;
            let t = mms_threshold(&c, omega, detuning)?;
            Ok(MmsRow {
                frequency_hz: f,
                amplitude_m: a,
                threshold_amplitude_m: t.map(|t| t.a0),
                coupled_solutions: match st.existence {
                    CoupledExistence::None => 0,
                    CoupledExistence::One => 1,
                    _ => 2,
                },
                single: BranchAmplitudes::from(&st.single),
                plus: st.coupled.first().map(BranchAmplitudes::from),
                minus: st.coupled.get(1).map(BranchAmplitudes::from),
            })
        })
        .collect()
}

/// The header of [`mms_csv`].
pub const MMS_CSV_HEADER: &str = "frequency_hz,amplitude_m,threshold_amplitude_m,coupled_solutions,single_relative_bounce_m,single_stable,plus_relative_bounce_m,plus_roll_rad,plus_lateral_m,plus_stable,minus_relative_bounce_m,minus_roll_rad,minus_lateral_m,minus_stable";

/// MMS rows as CSV ([`MMS_CSV_HEADER`], SI units; empty cells where a
/// branch does not exist).
pub fn mms_csv(rows: &[MmsRow]) -> String {
    let mut s = String::from(MMS_CSV_HEADER);
    s.push('\n');
    let opt = |v: Option<f64>| v.map(|v| Shortest(v).to_string()).unwrap_or_default();
    let branch = |b: &Option<BranchAmplitudes>| match b {
        Some(b) => format!(
            "{},{},{},{}",
            Shortest(b.relative_bounce_m),
            Shortest(b.roll_rad),
            Shortest(b.lateral_m),
            b.stable
        ),
        None => ",,,".to_owned(),
    };
    for r in rows {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{}\n",
            Shortest(r.frequency_hz),
            Shortest(r.amplitude_m),
            opt(r.threshold_amplitude_m),
            r.coupled_solutions,
            Shortest(r.single.relative_bounce_m),
            r.single.stable,
            branch(&r.plus),
            branch(&r.minus)
        ));
    }
    s
}
