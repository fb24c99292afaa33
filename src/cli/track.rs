//! The wheelset track inputs of the 10-DOF vehicle from command-line
//! values, shared by `simulate`, `threshold` and `compare`.

use model_core::number::Shortest;
use std::path::Path;

use clap::Args;
use model_core::{ProfileTrack, TrackProfile, WheelsetTrack};

use super::common::positive;
use super::error::CliError;
use crate::models::TenDof;
use crate::track_sway::{wheelset_distances, SineTrack, TrackPitch};

/// The track wavelength printed in the paper for 250 km/h and 2.5 Hz (m);
/// `v / f` gives 27.78 m.
pub const PAPER_WAVELENGTH_M: f64 = 28.74;

/// The excitation frequency and the sine track flags of `simulate` and
/// `threshold`: the frequency alone (3-DOF), or the speed with either the
/// frequency or the wavelength (10-DOF).
#[derive(Debug, Args)]
pub struct SineTrackArgs {
    /// Excitation frequency f [Hz]: of the bogie frame bounce
    /// z0 = A cos(2 pi f t) (three-dof), or of the track, whose wavelength
    /// is then L = v / f (ten-dof, instead of `--wavelength-m`).
    #[arg(long, value_name = "F", allow_hyphen_values = true)]
    pub frequency_hz: Option<f64>,
    /// Vehicle speed v on the track [km/h] (ten-dof).
    #[arg(long, value_name = "V", allow_hyphen_values = true)]
    pub speed_kmh: Option<f64>,
    /// Track wavelength L [m] (ten-dof, instead of `--frequency-hz`):
    /// f = v / L.
    #[arg(long, value_name = "L", allow_hyphen_values = true)]
    pub wavelength_m: Option<f64>,
}

/// Speed in m/s from a `--speed-kmh` value.
pub fn speed_mps(speed_kmh: f64) -> Result<f64, CliError> {
    Ok(positive("--speed-kmh", speed_kmh)? / 3.6)
}

/// The wheelset distances behind the first from the model's `l_b`, `l_c`.
pub fn distances(model: &TenDof) -> [f64; 4] {
    wheelset_distances(model)
}

/// The length of a sine track from `--frequency-hz` or `--wavelength-m`
/// (exactly one, finite and positive).
pub fn track_pitch(
    frequency_hz: Option<f64>,
    wavelength_m: Option<f64>,
) -> Result<TrackPitch, CliError> {
    match (frequency_hz, wavelength_m) {
        (Some(f), None) => Ok(TrackPitch::FrequencyHz(positive("--frequency-hz", f)?)),
        (None, Some(l)) => Ok(TrackPitch::WavelengthM(positive("--wavelength-m", l)?)),
        (Some(_), Some(_)) => Err(CliError::BadInput(
            "give either `--frequency-hz` or `--wavelength-m`, not both".into(),
        )),
        (None, None) => Err(CliError::BadInput(
            "the track needs `--frequency-hz` or `--wavelength-m` with `--speed-kmh`".into(),
        )),
    }
}

/// The sine track under `model` at `speed_kmh` (km/h) with either the
/// excitation frequency or the wavelength given (exactly one), the
/// wheelsets lagging or, with `in_phase`, all in phase.
pub fn sine_track_shape(
    model: &TenDof,
    speed_kmh: f64,
    frequency_hz: Option<f64>,
    wavelength_m: Option<f64>,
    in_phase: bool,
) -> Result<SineTrack, CliError> {
    speed_mps(speed_kmh)?;
    let pitch = track_pitch(frequency_hz, wavelength_m)?;
    Ok(SineTrack::new(model, speed_kmh, pitch, in_phase)?)
}

/// A sinusoidal track at `speed_kmh` with either the excitation frequency
/// or the wavelength given (exactly one).
pub fn sine_track(
    model: &TenDof,
    speed_kmh: f64,
    frequency_hz: Option<f64>,
    wavelength_m: Option<f64>,
    amplitude_m: f64,
) -> Result<WheelsetTrack<4>, CliError> {
    speed_mps(speed_kmh)?;
    let a = positive("--amplitude-m", amplitude_m)?;
    let shape = sine_track_shape(model, speed_kmh, frequency_hz, wavelength_m, false)?;
    Ok(shape.at(a))
}

/// A sampled track profile run over at `speed_kmh`, checked to cover
/// `duration_s` with every wheelset on it from `t = 0`.
pub fn profile_track(
    model: &TenDof,
    path: &Path,
    speed_kmh: f64,
    duration_s: f64,
) -> Result<ProfileTrack<4>, CliError> {
    let v = speed_mps(speed_kmh)?;
    let profile = TrackProfile::from_csv_path(path)
        .map_err(|e| CliError::BadInput(format!("track profile `{}`: {e}", path.display())))?;
    let track = ProfileTrack::new(profile, v, distances(model))?;
    track.ensure_covers(0.0, duration_s)?;
    Ok(track)
}

/// One line describing a sinusoidal track, for stderr and reports.
pub fn describe(track: &WheelsetTrack<4>) -> String {
    let lags: Vec<String> = track
        .phase_lags()
        .iter()
        .map(|b| Shortest(*b).to_string())
        .collect();
    match (track.speed_mps(), track.wavelength_m()) {
        (Some(v), Some(l)) => format!(
            "track: v = {} m/s, L_r = {} m, f = {} Hz, A0 = {} m, phase lags beta = [{}] rad",
            Shortest(v),
            Shortest(l),
            Shortest(track.frequency_hz()),
            Shortest(track.amplitude_m()),
            lags.join(", ")
        ),
        _ => format!(
            "track: all wheelsets in phase, f = {} Hz, A0 = {} m",
            Shortest(track.frequency_hz()),
            Shortest(track.amplitude_m())
        ),
    }
}
