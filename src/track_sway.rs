//! Car body sway of the 10-DOF vehicle on a sine track: the threshold
//! track amplitude.
//!
//! The [`TenDof`] runs at the speed `v` over a sinusoidal track of
//! wavelength `L` and amplitude `A0`; wheelset `k`, a distance `d_k`
//! behind the first, sees `z_tk = A0 sin(w t - beta_k)` with
//! `w = 2 pi v / L` and `beta_k = 2 pi d_k / L` (paper Eqs. 40-41,
//! `model_core::track`), `d = 0, 2 l_b, 2 l_c, 2 (l_b + l_c)`. The
//! excitation period is `L / v`. A [`SineTrack`] is everything but the
//! amplitude; [`SineTrack::in_phase`] drops the lags and keeps the
//! frequency `v / L` (every wheelset at `A0 sin(w t)`).
//!
//! [`track_threshold`] finds the smallest `A0` at which the periodic
//! response loses stability, by the methods of [`crate::sway`] with the
//! track in place of the bogie frame bounce:
//! - [`ThresholdMethod::Floquet`]: the largest Floquet multiplier of the
//!   periodic response crosses 1 (scan, then bisection, from the static
//!   equilibrium with the initial roll). The lateral DOFs
//!   `y_b1, y_b2, y_c, theta_c` vanish on the invariant manifold of no
//!   sway (the track inputs are vertical), so the monodromy matrix
//!   splits there into a vertical block (`bounce` in the reports: bounce
//!   and pitch of the car body and both bogies) and a lateral `sway`
//!   block; a vertical block leaving the unit circle first is
//!   [`Outcome::BounceUnstable`], not a sway threshold.
//! - [`ThresholdMethod::Numerical`]: the zero crossing of the growth rate
//!   of the `theta_c` envelope in long RK4 runs from rest with the roll
//!   `theta_c = theta_s`, `y_c = rho theta_s` along the car body sway
//!   mode of the 10-DOF.
//! - [`ThresholdMethod::Mms`] does not apply: Eq. 16 is the theory of one
//!   mode pair of the 3-DOF, [`SwayError::MethodNotApplicable`].
//!
//! The report is a [`ThresholdReport`] with the track frequency `v / L` as
//! its frequency; [`track_threshold_json`] writes the JSON contract of
//! `carbody threshold` with the track fields `speed_kmh`, `wavelength_m`
//! and `in_phase` after `frequency_hz`.

use model_core::{two_bogie_distances, Model, TrackError, WheelsetTrack};
use serde_json::Value;

use crate::models::TenDof;
use crate::sway::{
    floquet_search, numerical_search, param_values, sway_mode, to_json_value, ExcitationJson,
    SwayError, ThresholdHead, ThresholdMethod, ThresholdOutput, ThresholdReport, ThresholdRequest,
    TrackJson,
};

#[cfg(doc)]
use crate::sway::Outcome;

/// The distances (m) of the four wheelsets of the 10-DOF behind the
/// first, from its `l_b` and `l_c`: `[0, 2 l_b, 2 l_c, 2 (l_b + l_c)]`.
pub fn wheelset_distances(model: &TenDof) -> [f64; 4] {
    two_bogie_distances(model.params.l_b, model.params.l_c)
}

/// How the length of a sine track is given.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum TrackPitch {
    /// The wavelength `L` (m).
    WavelengthM(f64),
    /// The excitation frequency `f` (Hz): `L = v / f`.
    FrequencyHz(f64),
}

/// A sine track under the 10-DOF at a speed: everything but the
/// amplitude (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SineTrack {
    speed_kmh: f64,
    wavelength_m: f64,
    in_phase: bool,
    /// The inputs at zero amplitude.
    base: WheelsetTrack<4>,
}

impl SineTrack {
    /// The track at `speed_kmh` (km/h) of the wavelength or frequency
    /// `pitch`, the wheelsets lagging by their distances in `model`
    /// ([`wheelset_distances`]), or all in phase at the same frequency.
    ///
    /// # Errors
    /// [`TrackError::InvalidSetting`] for a speed, wavelength or frequency
    /// that is not finite and positive.
    pub fn new(
        model: &TenDof,
        speed_kmh: f64,
        pitch: TrackPitch,
        in_phase: bool,
    ) -> Result<Self, TrackError> {
        let v = speed_kmh / 3.6;
        let d = wheelset_distances(model);
        let lagged = match pitch {
            TrackPitch::WavelengthM(l) => WheelsetTrack::from_wavelength(v, 0.0, l, d)?,
            TrackPitch::FrequencyHz(f) => WheelsetTrack::from_frequency(v, 0.0, f, d)?,
        };
        let wavelength_m = match lagged.wavelength_m() {
            Some(l) => l,
            None => v / lagged.frequency_hz(),
        };
        let base = if in_phase {
            WheelsetTrack::in_phase(0.0, lagged.frequency_hz())?
        } else {
            lagged
        };
        Ok(Self {
            speed_kmh,
            wavelength_m,
            in_phase,
            base,
        })
    }

    /// The wheelset inputs at the track amplitude `amplitude_m` (m).
    pub fn at(&self, amplitude_m: f64) -> WheelsetTrack<4> {
        self.base.with_amplitude(amplitude_m)
    }

    /// Vehicle speed (km/h).
    pub fn speed_kmh(&self) -> f64 {
        self.speed_kmh
    }

    /// Track wavelength `L` (m), also in phase (where it sets the frequency).
    pub fn wavelength_m(&self) -> f64 {
        self.wavelength_m
    }

    /// True when every wheelset moves in phase.
    pub fn in_phase(&self) -> bool {
        self.in_phase
    }

    /// Excitation frequency `v / L` (Hz).
    pub fn frequency_hz(&self) -> f64 {
        self.base.frequency_hz()
    }

    /// Excitation period `L / v` (s).
    pub fn period_s(&self) -> f64 {
        self.base.period_s()
    }

    /// Phase lags `beta_k` (rad) of the wheelsets; zero in phase.
    pub fn phase_lags_rad(&self) -> [f64; 4] {
        self.base.phase_lags()
    }

    /// The `excitation` object of the threshold JSON.
    fn excitation_json(&self) -> ExcitationJson {
        let form = if self.in_phase {
            "z_tk = A sin(2 pi f t), all wheelsets in phase, f = v / L"
        } else {
            "z_tk = A sin(2 pi f t - beta_k), beta_k = 2 pi d_k / L, f = v / L"
        };
        ExcitationJson {
            input: TenDof::INPUT_NAMES.join(", "),
            form: form.to_owned(),
            wheelset_distances_m: Some(self.base.distances_m()),
            phase_lags_rad: Some(self.phase_lags_rad()),
        }
    }
}

/// The threshold track amplitude of `model` on `track` by
/// `request.method` (module docs); `request.frequency_hz` is replaced by
/// the track's `v / L`, its other settings are those of
/// [`crate::sway::threshold`].
///
/// # Errors
/// [`SwayError::MethodNotApplicable`] for [`ThresholdMethod::Mms`];
/// [`SwayError::InvalidSetting`] for invalid settings; the errors of the
/// modal analysis and of the Floquet analysis that do not mean an
/// escaping response.
pub fn track_threshold(
    model: &TenDof,
    track: &SineTrack,
    request: &ThresholdRequest,
) -> Result<ThresholdReport, SwayError> {
    if request.method == ThresholdMethod::Mms {
        return Err(SwayError::MethodNotApplicable {
            method: "mms",
            reason: "`--method mms` applies to `--model three-dof` only: the multiple-scales \
                     threshold is the theory of one mode pair (car body bounce and one sway \
                     mode, Eq. 16); for `--model ten-dof` use `--method floquet` or \
                     `--method numerical`"
                .into(),
        });
    }
    let mut r = *request;
    r.frequency_hz = track.frequency_hz();
    r.validate()?;
    let sway = sway_mode(model, r.sway)?;
    let family = |a: f64| track.at(a);
    let period = track.period_s();
    match r.method {
        ThresholdMethod::Numerical => numerical_search(model, family, period, &r, sway),
        _ => floquet_search(model, family, period, &r, sway),
    }
}

/// The JSON of `carbody threshold --model ten-dof`: the contract of
/// [`crate::sway::threshold_json`] with `speed_kmh`, `wavelength_m` and
/// `in_phase` after `frequency_hz`, and the track's wheelset distances
/// and phase lags in `excitation` ([`track_threshold_output`]).
///
/// # Errors
/// [`SwayError::Param`] (not expected).
pub fn track_threshold_json(
    model: &TenDof,
    preset: &str,
    track: &SineTrack,
    request: &ThresholdRequest,
    report: &ThresholdReport,
) -> Result<Value, SwayError> {
    Ok(to_json_value(&track_threshold_output(
        model, preset, track, request, report,
    )?))
}

/// The typed output of `carbody threshold --model ten-dof`.
///
/// # Errors
/// [`SwayError::Param`] (not expected).
pub fn track_threshold_output(
    model: &TenDof,
    preset: &str,
    track: &SineTrack,
    request: &ThresholdRequest,
    report: &ThresholdReport,
) -> Result<ThresholdOutput, SwayError> {
    let head = ThresholdHead {
        model: TenDof::NAME,
        preset,
        params: param_values(model)?,
        excitation: track.excitation_json(),
        track: Some(TrackJson {
            speed_kmh: track.speed_kmh(),
            wavelength_m: track.wavelength_m(),
            in_phase: track.in_phase(),
        }),
    };
    Ok(ThresholdOutput::new(head, request, report))
}
