//! Vertical track inputs of the wheelsets of a vehicle running at a
//! constant speed: a sinusoidal (corrugated) track with the phase lags of
//! paper Eqs. 40-41, its in-phase limit, and a sampled track profile.
//!
//! Any model whose inputs are wheelset displacements can use these
//! excitations; the wheelsets are described only by their distances
//! behind the first wheelset.
//!
//! # Sinusoidal track (Eqs. 40-41)
//! A track of wavelength `L_r` (m) and amplitude `A0` (m) run over at the
//! speed `v` (m/s) moves wheelset `k`, a distance `d_k` behind the first,
//! by
//! ```text
//! w      = 2 pi v / L_r                 (rad/s)
//! beta_k = 2 pi d_k / L_r               (rad)
//! z_tk   = A0 sin(w t - beta_k),   z_tk' = A0 w cos(w t - beta_k)
//! ```
//! For the two-bogie vehicle, `d = 0, 2 l_b, 2 l_c, 2 (l_b + l_c)`
//! ([`two_bogie_distances`]) with `l_b` the half wheelbase and `l_c` the
//! half distance between the bogie centres, so that
//! `beta_1 = 4 pi l_b / L_r` etc. as in Eq. 41. At 250 km/h and 2.5 Hz,
//! `L_r = v / f = 27.78 m`.
//!
//! The in-phase limit (`L_r -> infinity` at a fixed frequency: every
//! wheelset moves together, `z_tk = A0 sin(w t)`) is its own
//! [`TrackGeometry::InPhase`], not a huge wavelength.
//!
//! # Sampled profile
//! [`TrackProfile`] holds a vertical irregularity `r(s)` (m) against the
//! distance along the track `s` (m), interpolated linearly between the
//! samples. [`ProfileTrack`] runs a vehicle over it: the first wheelset is
//! at `s_1(t) = s_start + v t` and wheelset `k` at `s_k(t) = s_1(t) - d_k`,
//! so each wheelset sees the profile delayed by `d_k / v`;
//! `z_tk = r(s_k)` and `z_tk' = v r'(s_k)` with `r'` the slope of the
//! interpolating segment. Outside the sampled range the track is level:
//! the input and its rate are zero. [`ProfileTrack::ensure_covers`] turns
//! a run that would leave the profile into an error before it starts.

use std::f64::consts::PI;
use std::io::BufRead;
use std::path::Path;

use thiserror::Error;

use crate::excitation::{Excitation, HarmonicExcitation, HarmonicForm};
use crate::model::InputSample;

/// A track excitation could not be built.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum TrackError {
    /// A setting (speed, wavelength, amplitude, distance, ...) is invalid.
    #[error("invalid track setting `{name}` = {value}: {reason}")]
    InvalidSetting {
        /// Setting name.
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// The profile file could not be read.
    #[error("cannot read track profile `{path}`: {message}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        message: String,
    },
    /// A line of a profile CSV is malformed.
    #[error("track profile line {line}: {message}")]
    Parse {
        /// 1-based line number.
        line: usize,
        /// What is wrong with it.
        message: String,
    },
    /// The distances of a profile do not increase strictly.
    #[error(
        "track profile line {line}: distance {distance_m} m does not increase \
         (previous {previous_m} m)"
    )]
    NotIncreasing {
        /// 1-based line number (the sample index + 1 for in-memory profiles).
        line: usize,
        /// The offending distance (m).
        distance_m: f64,
        /// The distance before it (m).
        previous_m: f64,
    },
    /// A profile needs at least two samples to interpolate.
    #[error("a track profile needs at least 2 samples, found {found}")]
    TooFewPoints {
        /// The number of samples.
        found: usize,
    },
    /// Distances and irregularities of an in-memory profile differ in length.
    #[error("track profile: {distances} distances but {values} irregularity values")]
    LengthMismatch {
        /// Number of distances.
        distances: usize,
        /// Number of irregularity values.
        values: usize,
    },
    /// A run would take a wheelset off the sampled profile.
    #[error(
        "wheelset {wheelset} leaves the track profile [{start_m} m, {end_m} m] at \
         t = {t_s} s (position {position_m} m); the profile covers t in \
         [{covered_from_s} s, {covered_to_s} s]"
    )]
    OutsideProfile {
        /// 1-based wheelset number.
        wheelset: usize,
        /// The time at which it is off the profile (s).
        t_s: f64,
        /// Its position then (m).
        position_m: f64,
        /// First sampled distance (m).
        start_m: f64,
        /// Last sampled distance (m).
        end_m: f64,
        /// Earliest time with every wheelset on the profile (s).
        covered_from_s: f64,
        /// Latest time with every wheelset on the profile (s).
        covered_to_s: f64,
    },
}

/// The distances (m) of the four wheelsets of a two-bogie vehicle behind
/// the first: `[0, 2 l_b, 2 l_c, 2 (l_b + l_c)]`.
///
/// `half_wheelbase_m` is `l_b`, `half_bogie_distance_m` is `l_c` (half the
/// distance between the bogie centres).
pub fn two_bogie_distances(half_wheelbase_m: f64, half_bogie_distance_m: f64) -> [f64; 4] {
    let (lb, lc) = (half_wheelbase_m, half_bogie_distance_m);
    [0.0, 2.0 * lb, 2.0 * lc, 2.0 * (lb + lc)]
}

fn positive(name: &'static str, value: f64) -> Result<f64, TrackError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(TrackError::InvalidSetting {
            name,
            value,
            reason: "must be finite and positive",
        })
    }
}

fn finite(name: &'static str, value: f64) -> Result<f64, TrackError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(TrackError::InvalidSetting {
            name,
            value,
            reason: "must be finite",
        })
    }
}

fn distances_ok<const NU: usize>(distances_m: &[f64; NU]) -> Result<(), TrackError> {
    for &d in distances_m {
        if !(d.is_finite() && d >= 0.0) {
            return Err(TrackError::InvalidSetting {
                name: "distance behind the first wheelset",
                value: d,
                reason: "must be finite and non-negative (m)",
            });
        }
    }
    Ok(())
}

/// How the wheelsets of a [`WheelsetTrack`] are phased.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum TrackGeometry {
    /// A track of finite wavelength run over at a speed: wheelset `k`
    /// lags by `beta_k = 2 pi d_k / L_r`.
    Wavelength {
        /// Vehicle speed `v` (m/s).
        speed_mps: f64,
        /// Track wavelength `L_r` (m).
        wavelength_m: f64,
    },
    /// The in-phase limit `L_r -> infinity` at a fixed frequency: no lag.
    InPhase,
}

/// Wheelset inputs from a sinusoidal track: `z_tk = A0 sin(w t - beta_k)`
/// (paper Eq. 40) for `NU` wheelsets; see the module docs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelsetTrack<const NU: usize> {
    amplitude_m: f64,
    omega: f64,
    distances_m: [f64; NU],
    lags: [f64; NU],
    geometry: TrackGeometry,
}

impl<const NU: usize> WheelsetTrack<NU> {
    /// A track of wavelength `wavelength_m` (m) and amplitude `amplitude_m`
    /// (m) run over at `speed_mps` (m/s), the wheelsets `distances_m` (m)
    /// behind the first (usually `distances_m[0] = 0`).
    ///
    /// # Errors
    /// [`TrackError::InvalidSetting`] for a speed or wavelength that is not
    /// finite and positive, a non-finite amplitude, or a distance that is
    /// not finite and non-negative.
    pub fn from_wavelength(
        speed_mps: f64,
        amplitude_m: f64,
        wavelength_m: f64,
        distances_m: [f64; NU],
    ) -> Result<Self, TrackError> {
        let v = positive("speed", speed_mps)?;
        let l = positive("wavelength", wavelength_m)?;
        let a = finite("amplitude", amplitude_m)?;
        distances_ok(&distances_m)?;
        Ok(Self {
            amplitude_m: a,
            omega: 2.0 * PI * v / l,
            distances_m,
            lags: distances_m.map(|d| 2.0 * PI * d / l),
            geometry: TrackGeometry::Wavelength {
                speed_mps: v,
                wavelength_m: l,
            },
        })
    }

    /// The track whose wavelength gives the excitation frequency
    /// `frequency_hz` (Hz) at `speed_mps` (m/s): `L_r = v / f`.
    ///
    /// # Errors
    /// As [`Self::from_wavelength`]; the frequency must be finite and positive.
    pub fn from_frequency(
        speed_mps: f64,
        amplitude_m: f64,
        frequency_hz: f64,
        distances_m: [f64; NU],
    ) -> Result<Self, TrackError> {
        let v = positive("speed", speed_mps)?;
        let f = positive("frequency", frequency_hz)?;
        Self::from_wavelength(v, amplitude_m, v / f, distances_m)
    }

    /// The in-phase limit: every wheelset at `amplitude_m sin(2 pi f t)`.
    ///
    /// # Errors
    /// [`TrackError::InvalidSetting`] for a frequency that is not finite and
    /// positive, or a non-finite amplitude.
    pub fn in_phase(amplitude_m: f64, frequency_hz: f64) -> Result<Self, TrackError> {
        let f = positive("frequency", frequency_hz)?;
        let a = finite("amplitude", amplitude_m)?;
        Ok(Self {
            amplitude_m: a,
            omega: 2.0 * PI * f,
            distances_m: [0.0; NU],
            lags: [0.0; NU],
            geometry: TrackGeometry::InPhase,
        })
    }

    /// The same track (speed, wavelength, lags) with the amplitude
    /// `amplitude_m` (m): the excitation family of an amplitude search.
    ///
    /// Not checked, like [`crate::Harmonic`]'s amplitude: a non-finite
    /// amplitude gives non-finite inputs, which the integrators report as
    /// a non-finite state.
    #[must_use]
    pub fn with_amplitude(mut self, amplitude_m: f64) -> Self {
        self.amplitude_m = amplitude_m;
        self
    }

    /// Track amplitude `A0` (m).
    pub fn amplitude_m(&self) -> f64 {
        self.amplitude_m
    }

    /// Circular excitation frequency `w = 2 pi v / L_r` (rad/s).
    pub fn omega(&self) -> f64 {
        self.omega
    }

    /// Excitation frequency `v / L_r` (Hz).
    pub fn frequency_hz(&self) -> f64 {
        self.omega / (2.0 * PI)
    }

    /// Excitation period (s).
    pub fn period_s(&self) -> f64 {
        2.0 * PI / self.omega
    }

    /// The phasing of the wheelsets.
    pub fn geometry(&self) -> TrackGeometry {
        self.geometry
    }

    /// Wavelength `L_r` (m); `None` in the in-phase limit.
    pub fn wavelength_m(&self) -> Option<f64> {
        match self.geometry {
            TrackGeometry::Wavelength { wavelength_m, .. } => Some(wavelength_m),
            TrackGeometry::InPhase => None,
        }
    }

    /// Speed `v` (m/s); `None` in the in-phase limit.
    pub fn speed_mps(&self) -> Option<f64> {
        match self.geometry {
            TrackGeometry::Wavelength { speed_mps, .. } => Some(speed_mps),
            TrackGeometry::InPhase => None,
        }
    }

    /// Distances of the wheelsets behind the first (m); all zero in the
    /// in-phase limit.
    pub fn distances_m(&self) -> [f64; NU] {
        self.distances_m
    }

    /// Phase lags `beta_k = 2 pi d_k / L_r` (rad), not reduced modulo
    /// `2 pi`; all zero in the in-phase limit.
    pub fn phase_lags(&self) -> [f64; NU] {
        self.lags
    }

    /// Value (m) and rate (m/s) of wheelset `k`'s input at time `t` (s);
    /// `None` when `k >= NU`.
    pub fn value_rate(&self, k: usize, t: f64) -> Option<(f64, f64)> {
        let lag = *self.lags.get(k)?;
        let (s, c) = (self.omega * t - lag).sin_cos();
        Some((self.amplitude_m * s, self.amplitude_m * self.omega * c))
    }
}

impl<const NU: usize> HarmonicExcitation<NU> for WheelsetTrack<NU> {
    /// `theta_k = w t - beta_k`, `z_tk = A0 sin(theta_k)`,
    /// `z_tk' = (A0 w) cos(theta_k)`.
    fn harmonic_form(&self) -> HarmonicForm<NU> {
        HarmonicForm {
            omega: self.omega,
            phase: self.lags.map(|b| -b),
            value: [[self.amplitude_m, 0.0]; NU],
            rate: [[0.0, self.amplitude_m * self.omega]; NU],
        }
    }
}

impl<const NU: usize> Excitation<NU> for WheelsetTrack<NU> {
    fn sample(&self, t: f64) -> InputSample<NU> {
        let mut out = InputSample::zero();
        for k in 0..NU {
            let (s, c) = (self.omega * t - self.lags[k]).sin_cos();
            out.value[k] = self.amplitude_m * s;
            out.rate[k] = self.amplitude_m * self.omega * c;
        }
        out
    }
}

/// A vertical track irregularity `r(s)` (m) sampled against the distance
/// along the track `s` (m), linearly interpolated.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackProfile {
    distance_m: Vec<f64>,
    irregularity_m: Vec<f64>,
}

impl TrackProfile {
    /// A profile from its samples: strictly increasing distances (m) and
    /// the irregularity at each (m).
    ///
    /// # Errors
    /// [`TrackError::LengthMismatch`], [`TrackError::TooFewPoints`],
    /// [`TrackError::NotIncreasing`] (with `line` = sample index + 1), and
    /// [`TrackError::InvalidSetting`] for a non-finite sample.
    pub fn new(distance_m: Vec<f64>, irregularity_m: Vec<f64>) -> Result<Self, TrackError> {
        if distance_m.len() != irregularity_m.len() {
            return Err(TrackError::LengthMismatch {
                distances: distance_m.len(),
                values: irregularity_m.len(),
            });
        }
        for (&s, &r) in distance_m.iter().zip(&irregularity_m) {
            finite("profile distance", s)?;
            finite("profile irregularity", r)?;
        }
        let lines: Vec<usize> = (1..=distance_m.len()).collect();
        Self::checked(distance_m, irregularity_m, &lines)
    }

    fn checked(
        distance_m: Vec<f64>,
        irregularity_m: Vec<f64>,
        lines: &[usize],
    ) -> Result<Self, TrackError> {
        if distance_m.len() < 2 {
            return Err(TrackError::TooFewPoints {
                found: distance_m.len(),
            });
        }
        for i in 1..distance_m.len() {
            if distance_m[i] <= distance_m[i - 1] {
                return Err(TrackError::NotIncreasing {
                    line: lines[i],
                    distance_m: distance_m[i],
                    previous_m: distance_m[i - 1],
                });
            }
        }
        Ok(Self {
            distance_m,
            irregularity_m,
        })
    }

    /// Samples `r(s)` at `start_m, start_m + step_m, ...` up to and
    /// including `end_m` (the last step may be shorter).
    ///
    /// # Errors
    /// [`TrackError::InvalidSetting`] unless `start_m < end_m` are finite
    /// and `step_m` is finite and positive; those of [`Self::new`] when `r`
    /// gives a non-finite value.
    pub fn from_fn(
        r: impl Fn(f64) -> f64,
        start_m: f64,
        end_m: f64,
        step_m: f64,
    ) -> Result<Self, TrackError> {
        finite("profile start", start_m)?;
        finite("profile end", end_m)?;
        positive("profile step", step_m)?;
        if end_m <= start_m {
            return Err(TrackError::InvalidSetting {
                name: "profile end",
                value: end_m,
                reason: "must be greater than the start",
            });
        }
        let n = ((end_m - start_m) / step_m).ceil();
        if n > 1e8 {
            return Err(TrackError::InvalidSetting {
                name: "profile step",
                value: step_m,
                reason: "gives more than 1e8 samples",
            });
        }
        let n = n as usize;
        let mut s: Vec<f64> = (0..n).map(|i| start_m + i as f64 * step_m).collect();
        // The last regular sample may round onto the end; keep the end exact.
        while s.last().is_some_and(|&x| x >= end_m) {
            s.pop();
        }
        s.push(end_m);
        let v = s.iter().map(|&x| r(x)).collect();
        Self::new(s, v)
    }

    /// Parses a profile CSV: one sample per line, `distance,irregularity`
    /// (m, m), distances strictly increasing. Blank lines and lines
    /// starting with `#` are skipped; the first other line may be a header
    /// (it is taken as one when its first field is not a number).
    ///
    /// # Errors
    /// [`TrackError::Parse`] naming the line of a malformed row (field
    /// count, a field that is not a finite number),
    /// [`TrackError::NotIncreasing`] and [`TrackError::TooFewPoints`].
    pub fn from_csv_str(text: &str) -> Result<Self, TrackError> {
        Self::from_csv_reader(text.as_bytes())
    }

    /// As [`Self::from_csv_str`], from a reader.
    ///
    /// # Errors
    /// Those of [`Self::from_csv_str`]; a read error is a
    /// [`TrackError::Parse`] at the line that could not be read.
    pub fn from_csv_reader<R: BufRead>(reader: R) -> Result<Self, TrackError> {
        let mut s = Vec::new();
        let mut r = Vec::new();
        let mut lines = Vec::new();
        let mut header_allowed = true;
        for (i, line) in reader.lines().enumerate() {
            let n = i + 1;
            let line = line.map_err(|e| TrackError::Parse {
                line: n,
                message: format!("cannot read: {e}"),
            })?;
            let text = line.trim();
            if text.is_empty() || text.starts_with('#') {
                continue;
            }
            let fields: Vec<&str> = text.split(',').map(str::trim).collect();
            let first_is_number = fields.first().is_some_and(|f| f.parse::<f64>().is_ok());
            if header_allowed && !first_is_number {
                header_allowed = false;
                continue;
            }
            header_allowed = false;
            if fields.len() != 2 {
                return Err(TrackError::Parse {
                    line: n,
                    message: format!(
                        "expected 2 fields (distance [m], irregularity [m]), found {}",
                        fields.len()
                    ),
                });
            }
            let num = |k: usize, what: &str| -> Result<f64, TrackError> {
                match fields[k].parse::<f64>() {
                    Ok(v) if v.is_finite() => Ok(v),
                    Ok(v) => Err(TrackError::Parse {
                        line: n,
                        message: format!("the {what} must be finite, found `{v}`"),
                    }),
                    Err(_) => Err(TrackError::Parse {
                        line: n,
                        message: format!("the {what} `{}` is not a number", fields[k]),
                    }),
                }
            };
            s.push(num(0, "distance")?);
            r.push(num(1, "irregularity")?);
            lines.push(n);
        }
        Self::checked(s, r, &lines)
    }

    /// Reads a profile CSV file (see [`Self::from_csv_str`]).
    ///
    /// # Errors
    /// [`TrackError::Io`] when the file cannot be opened; those of
    /// [`Self::from_csv_str`].
    pub fn from_csv_path(path: &Path) -> Result<Self, TrackError> {
        let file = std::fs::File::open(path).map_err(|e| TrackError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_csv_reader(std::io::BufReader::new(file))
    }

    /// First sampled distance (m).
    pub fn start_m(&self) -> f64 {
        self.distance_m[0]
    }

    /// Last sampled distance (m).
    pub fn end_m(&self) -> f64 {
        self.distance_m[self.distance_m.len() - 1]
    }

    /// Number of samples (at least 2).
    pub fn len(&self) -> usize {
        self.distance_m.len()
    }

    /// Always false: a profile has at least two samples.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The sampled distances (m).
    pub fn distances_m(&self) -> &[f64] {
        &self.distance_m
    }

    /// The sampled irregularities (m).
    pub fn irregularities_m(&self) -> &[f64] {
        &self.irregularity_m
    }

    /// The interpolated irregularity (m) and its slope `dr/ds` (m/m) at
    /// `s_m`; `None` outside `[start_m, end_m]`. On a sample the slope is
    /// that of the segment after it (of the last segment at the end).
    pub fn value_slope(&self, s_m: f64) -> Option<(f64, f64)> {
        let (d, r) = (&self.distance_m, &self.irregularity_m);
        if !(s_m >= d[0] && s_m <= d[d.len() - 1]) {
            return None;
        }
        // First sample beyond s, then the segment [i, i + 1] that holds s.
        let after = d.partition_point(|&x| x <= s_m);
        let i = after.saturating_sub(1).min(d.len() - 2);
        let slope = (r[i + 1] - r[i]) / (d[i + 1] - d[i]);
        Some((r[i] + slope * (s_m - d[i]), slope))
    }
}

/// Wheelset inputs from a vehicle running over a [`TrackProfile`] at a
/// constant speed; see the module docs.
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileTrack<const NU: usize> {
    profile: TrackProfile,
    speed_mps: f64,
    distances_m: [f64; NU],
    start_m: f64,
}

impl<const NU: usize> ProfileTrack<NU> {
    /// The vehicle at `speed_mps` (m/s), its wheelsets `distances_m` (m)
    /// behind the first, starting with the last wheelset on the first
    /// sample: `s_1(0) = profile.start_m() + max d_k`, so every wheelset
    /// is on the profile from `t = 0`.
    ///
    /// # Errors
    /// [`TrackError::InvalidSetting`] for a speed that is not finite and
    /// positive or a distance that is not finite and non-negative.
    pub fn new(
        profile: TrackProfile,
        speed_mps: f64,
        distances_m: [f64; NU],
    ) -> Result<Self, TrackError> {
        let v = positive("speed", speed_mps)?;
        distances_ok(&distances_m)?;
        let dmax = distances_m.iter().copied().fold(0.0, f64::max);
        Ok(Self {
            start_m: profile.start_m() + dmax,
            profile,
            speed_mps: v,
            distances_m,
        })
    }

    /// Places the first wheelset at `start_m` (m) at `t = 0`.
    ///
    /// # Errors
    /// [`TrackError::InvalidSetting`] for a non-finite position.
    pub fn with_start(mut self, start_m: f64) -> Result<Self, TrackError> {
        self.start_m = finite("start position", start_m)?;
        Ok(self)
    }

    /// The profile.
    pub fn profile(&self) -> &TrackProfile {
        &self.profile
    }

    /// Vehicle speed (m/s).
    pub fn speed_mps(&self) -> f64 {
        self.speed_mps
    }

    /// Distances of the wheelsets behind the first (m).
    pub fn distances_m(&self) -> [f64; NU] {
        self.distances_m
    }

    /// Position of the first wheelset at `t = 0` (m).
    pub fn start_m(&self) -> f64 {
        self.start_m
    }

    /// Position of wheelset `k` (0-based) at time `t` (s), in m.
    pub fn position_m(&self, k: usize, t: f64) -> Option<f64> {
        Some(self.start_m + self.speed_mps * t - self.distances_m.get(k)?)
    }

    /// The time interval (s) during which every wheelset is on the
    /// profile; empty (`from > to`) when the vehicle is longer than it.
    pub fn covered_time_s(&self) -> (f64, f64) {
        let dmax = self.distances_m.iter().copied().fold(0.0, f64::max);
        let dmin = self.distances_m.iter().copied().fold(dmax, f64::min);
        let v = self.speed_mps;
        (
            (self.profile.start_m() + dmax - self.start_m) / v,
            (self.profile.end_m() + dmin - self.start_m) / v,
        )
    }

    /// Checks that every wheelset stays on the profile for
    /// `t_start_s <= t <= t_end_s`.
    ///
    /// # Errors
    /// [`TrackError::OutsideProfile`] naming the first wheelset and the
    /// time at which it is off the profile.
    pub fn ensure_covers(&self, t_start_s: f64, t_end_s: f64) -> Result<(), TrackError> {
        let (from, to) = self.covered_time_s();
        let (a, b) = (self.profile.start_m(), self.profile.end_m());
        for t in [t_start_s, t_end_s] {
            for k in 0..NU {
                let s = self.start_m + self.speed_mps * t - self.distances_m[k];
                if !(s >= a && s <= b) {
                    return Err(TrackError::OutsideProfile {
                        wheelset: k + 1,
                        t_s: t,
                        position_m: s,
                        start_m: a,
                        end_m: b,
                        covered_from_s: from,
                        covered_to_s: to,
                    });
                }
            }
        }
        Ok(())
    }
}

impl<const NU: usize> Excitation<NU> for ProfileTrack<NU> {
    fn sample(&self, t: f64) -> InputSample<NU> {
        let mut out = InputSample::zero();
        for k in 0..NU {
            let s = self.start_m + self.speed_mps * t - self.distances_m[k];
            if let Some((r, slope)) = self.profile.value_slope(s) {
                out.value[k] = r;
                out.rate[k] = slope * self.speed_mps;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn approx(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn eq41_at_250_kmh_and_2_5_hz() {
        let v = 250.0 / 3.6;
        let d = two_bogie_distances(1.25, 9.0);
        let tr = WheelsetTrack::from_frequency(v, 0.02, 2.5, d).expect("valid");
        let l = tr.wavelength_m().expect("finite");
        assert!(approx(l, 27.777_777_777_777_78, 1e-12), "{l}");
        // beta = 4 pi l_b / L, 4 pi l_c / L, 4 pi (l_b + l_c) / L.
        let b = tr.phase_lags();
        assert_eq!(b[0], 0.0);
        assert!(approx(b[1], 0.565_486_677_646_163, 1e-12), "{}", b[1]);
        assert!(approx(b[2], 4.071_504_079_052_372, 1e-12), "{}", b[2]);
        assert!(approx(b[3], 4.636_990_756_698_535, 1e-12), "{}", b[3]);
        assert!(approx(tr.frequency_hz(), 2.5, 1e-12));
    }

    #[test]
    fn rates_are_derivatives_and_lags_delay() {
        let tr = WheelsetTrack::from_wavelength(30.0, 0.01, 20.0, [0.0, 2.5, 18.0]).expect("valid");
        let t = 0.731;
        let h = 1e-6;
        let (p, m) = (tr.sample(t + h), tr.sample(t - h));
        let s = tr.sample(t);
        for k in 0..3 {
            let fd = (p.value[k] - m.value[k]) / (2.0 * h);
            assert!(approx(s.rate[k], fd, 1e-7), "{k}");
        }
        // Wheelset k sees wheelset 1's input d_k / v later.
        let later = tr.sample(t + 18.0 / 30.0);
        assert!(approx(later.value[2], s.value[0], 1e-14));
        assert_eq!(
            tr.value_rate(2, t + 18.0 / 30.0),
            Some((later.value[2], later.rate[2]))
        );
        assert_eq!(tr.value_rate(3, t), None);
    }

    #[test]
    fn with_amplitude_scales_the_inputs_only() {
        let d = two_bogie_distances(1.25, 9.0);
        let tr = WheelsetTrack::from_wavelength(250.0 / 3.6, 0.0, 28.74, d).expect("valid");
        let a = tr.with_amplitude(0.02);
        let direct = WheelsetTrack::from_wavelength(250.0 / 3.6, 0.02, 28.74, d).expect("valid");
        assert_eq!(a, direct);
        assert_eq!(a.sample(0.37), direct.sample(0.37));
        assert_eq!(tr.sample(0.37).value, InputSample::<4>::zero().value);
    }

    #[test]
    fn in_phase_is_explicit() {
        let tr = WheelsetTrack::<4>::in_phase(0.02, 2.5).expect("valid");
        assert_eq!(tr.geometry(), TrackGeometry::InPhase);
        assert_eq!(tr.wavelength_m(), None);
        let s = tr.sample(0.3);
        assert!(s.value.iter().all(|v| *v == s.value[0]));
        assert!(s.rate.iter().all(|v| *v == s.rate[0]));
    }

    #[test]
    fn invalid_settings_are_errors() {
        let d = [0.0, 2.5];
        assert!(WheelsetTrack::from_wavelength(0.0, 0.01, 20.0, d).is_err());
        assert!(WheelsetTrack::from_wavelength(10.0, f64::NAN, 20.0, d).is_err());
        assert!(WheelsetTrack::from_wavelength(10.0, 0.01, f64::INFINITY, d).is_err());
        assert!(WheelsetTrack::from_frequency(10.0, 0.01, -1.0, d).is_err());
        assert!(WheelsetTrack::from_wavelength(10.0, 0.01, 20.0, [0.0, -1.0]).is_err());
        assert!(WheelsetTrack::<2>::in_phase(0.01, 0.0).is_err());
    }

    #[test]
    fn csv_errors_name_the_line() {
        let e = TrackProfile::from_csv_str("s,r\n0,0\n1,abc\n").expect_err("bad");
        assert!(matches!(e, TrackError::Parse { line: 3, .. }), "{e}");
        assert!(e.to_string().contains("line 3"), "{e}");
        let e = TrackProfile::from_csv_str("0,0\n\n1,0,5\n").expect_err("bad");
        assert!(matches!(e, TrackError::Parse { line: 3, .. }), "{e}");
        let e = TrackProfile::from_csv_str("# c\n0,0\n2,0\n2,1\n").expect_err("bad");
        assert!(
            matches!(e, TrackError::NotIncreasing { line: 4, .. }),
            "{e}"
        );
        let e = TrackProfile::from_csv_str("0,0\nx,1\n").expect_err("bad");
        assert!(matches!(e, TrackError::Parse { line: 2, .. }), "{e}");
        let e = TrackProfile::from_csv_str("0,inf\n1,0\n").expect_err("bad");
        assert!(matches!(e, TrackError::Parse { line: 1, .. }), "{e}");
        let e = TrackProfile::from_csv_str("distance,r\n0,0\n").expect_err("bad");
        assert_eq!(e, TrackError::TooFewPoints { found: 1 });
        let p = TrackProfile::from_csv_str("distance_m, z_m\n0, 0\n2, 0.002\n").expect("ok");
        assert_eq!(p.value_slope(1.0), Some((0.001, 0.001)));
        assert_eq!(p.value_slope(2.5), None);
        assert_eq!(p.value_slope(2.0), Some((0.002, 0.001)));
    }

    #[test]
    fn profile_track_is_zero_off_the_profile_and_checks_coverage() {
        let p = TrackProfile::new(vec![0.0, 10.0], vec![0.0, 0.01]).expect("ok");
        let tr = ProfileTrack::new(p, 5.0, [0.0, 4.0]).expect("ok");
        assert_eq!(tr.start_m(), 4.0);
        assert_eq!(tr.covered_time_s(), (0.0, 1.2));
        let s = tr.sample(0.0);
        assert!(approx(s.value[0], 0.004, 1e-15) && s.value[1] == 0.0);
        assert!(approx(s.rate[1], 0.005, 1e-15));
        assert!(tr.ensure_covers(0.0, 1.2).is_ok());
        let e = tr.ensure_covers(0.0, 1.3).expect_err("leaves");
        assert!(
            matches!(e, TrackError::OutsideProfile { wheelset: 1, .. }),
            "{e}"
        );
        let late = tr.sample(3.0);
        assert_eq!(late.value[0], 0.0);
        assert_eq!(late.rate[0], 0.0);
    }
}
