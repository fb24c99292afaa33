//! Sweeps of the steady amplitudes over frequency or amplitude, up and down.

use super::*;

/// What a sweep varies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum SweepOver {
    /// The excitation frequency (Hz), at a fixed amplitude.
    Frequency,
    /// The excitation amplitude (m), at a fixed frequency.
    Amplitude,
}

impl SweepOver {
    /// `(frequency_hz, amplitude_m)` of the point with swept value `v`
    /// and fixed value `fixed`.
    pub fn point(self, v: f64, fixed: f64) -> (f64, f64) {
        match self {
            Self::Frequency => (v, fixed),
            Self::Amplitude => (fixed, v),
        }
    }
}

/// Settings of a numerical sweep.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SweepSettings {
    /// Largest RK4 step (s), default `2e-3`.
    pub dt_s: f64,
    /// Longest run of one point (s), default 1500.
    pub max_time_s: f64,
    /// No point converges before this time (s), default 100: long enough
    /// for a slowly growing sway to show.
    pub min_time_s: f64,
    /// Largest relative change per window of two periods of every
    /// amplitude for convergence (default `1e-4`).
    pub rel_tol: f64,
    /// Windows in a row that must settle (default 3).
    pub consecutive: usize,
    /// Initial roll `theta_s` (rad) along the sway mode, and the re-seed
    /// level (module docs), default `1e-4`.
    pub initial_roll_rad: f64,
}

impl Default for SweepSettings {
    fn default() -> Self {
        Self {
            dt_s: 2e-3,
            max_time_s: 1500.0,
            min_time_s: 100.0,
            rel_tol: 1e-4,
            consecutive: 3,
            initial_roll_rad: 1e-4,
        }
    }
}

impl SweepSettings {
    pub(crate) fn validate(&self) -> Result<(), SwayError> {
        check_positive("--dt-s", self.dt_s)?;
        check_positive("--max-time-s", self.max_time_s)?;
        check_non_negative("--min-time-s", self.min_time_s)?;
        if self.min_time_s >= self.max_time_s {
            return Err(invalid(
                "--min-time-s",
                self.min_time_s,
                format!("must be below `--max-time-s` ({})", self.max_time_s),
            ));
        }
        check_positive("--rel-tol", self.rel_tol)?;
        if self.consecutive == 0 {
            return Err(invalid("consecutive", 0.0, "must be at least 1"));
        }
        check_initial_roll(self.initial_roll_rad)
    }
}

/// One point of a numerical sweep: amplitudes of the last window of two
/// excitation periods.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepRow {
    /// `up` or `down`.
    pub direction: &'static str,
    /// Excitation frequency (Hz).
    pub frequency_hz: f64,
    /// Excitation amplitude (m).
    pub amplitude_m: f64,
    /// Amplitude of the harmonic at `f` of `z_c - z0` (m).
    pub relative_bounce_m: f64,
    /// Amplitude of the harmonic at `f` of `z_c` (m).
    pub bounce_m: f64,
    /// Amplitude of the harmonic at `f / 2` of `theta_c` (rad).
    pub roll_rad: f64,
    /// Amplitude of the harmonic at `f / 2` of `y_c` (m).
    pub lateral_m: f64,
    /// Half peak-to-peak `z_c - z0` (m).
    pub relative_bounce_hpp_m: f64,
    /// Half peak-to-peak `theta_c` (rad).
    pub roll_hpp_rad: f64,
    /// Half peak-to-peak `y_c` (m).
    pub lateral_hpp_m: f64,
    /// True when every amplitude settled.
    pub converged: bool,
    /// True when the start was re-seeded with the initial roll.
    pub reseeded: bool,
    /// Time integrated (s).
    pub t_end_s: f64,
}

/// Probes of the sweeps: relative bounce, bounce, roll, lateral.
pub(super) fn sweep_probes(sway: &SwayMode, seed: f64) -> [Probe; 4] {
    let floor = 0.5 * seed.abs();
    [
        Probe::relative(Z_C, 0).with_floor(1e-9),
        Probe::state(Z_C).with_floor(1e-9),
        Probe::state(THETA_C).with_floor(floor),
        Probe::state(Y_C).with_floor(floor * sway.rho_m.abs()),
    ]
}

/// Re-seeds a collapsed sway (module docs); true when it did.
pub(super) fn reseed(x: &mut SVector<f64, 6>, sway: &SwayMode, seed: f64) -> bool {
    let level = seed.abs();
    if x[THETA_C].abs() <= level && x[Y_C].abs() <= level * sway.rho_m.abs() {
        x[THETA_C] = seed;
        x[Y_C] = sway.rho_m * seed;
        x[THETA_C_DOT] = 0.0;
        x[Y_C_DOT] = 0.0;
        true
    } else {
        false
    }
}

/// A numerical sweep of `values` (Hz for [`SweepOver::Frequency`], m for
/// [`SweepOver::Amplitude`]) at the fixed amplitude (m) or frequency (Hz)
/// `fixed`, in each of `directions` (module docs). The directions run in
/// parallel, each point in sequence; `on_point` is called after each
/// point (for a progress bar). Rows: every direction in the order of
/// `directions`, its points in the order visited.
///
/// # Errors
/// [`SwayError::InvalidSetting`] for an empty or non-finite sweep, a
/// non-positive frequency or a negative amplitude, or invalid settings;
/// [`SwayError::NoSwayMode`] and the errors of the steady-state runs.
#[allow(clippy::too_many_arguments)]
pub fn sweep(
    model: &ThreeDof,
    over: SweepOver,
    values: &[f64],
    fixed: f64,
    directions: &[SweepDirection],
    kind: SwayKind,
    settings: &SweepSettings,
    on_point: &(dyn Fn() + Sync),
) -> Result<Vec<SweepRow>, SwayError> {
    settings.validate()?;
    if values.is_empty() {
        return Err(invalid("--steps", 0.0, "a sweep needs at least one value"));
    }
    for &v in values {
        let (f, a) = over.point(v, fixed);
        check_positive("--frequency-hz", f)?;
        check_non_negative("--amplitude-m", a)?;
    }
    let sway = sway_mode(model, kind)?;
    let seed = settings.initial_roll_rad;
    let probes = sweep_probes(&sway, seed);
    let options = SteadyOptions::default()
        .rk4(settings.dt_s)
        .rel_tol(settings.rel_tol)
        .consecutive(settings.consecutive)
        .min_time(settings.min_time_s)
        .max_time(settings.max_time_s);
    let mut ascending = values.to_vec();
    ascending.sort_by(f64::total_cmp);
    let branches: Vec<Vec<SweepRow>> =
        model_core::parallel::try_map_slice(directions, |&direction| {
            let order: Vec<f64> = match direction {
                SweepDirection::Up => ascending.clone(),
                SweepDirection::Down => ascending.iter().rev().copied().collect(),
            };
            let start = seeded_state(&sway, seed);
            let mut x = start;
            let mut rows = Vec::with_capacity(order.len());
            for v in order {
                let (f, a) = over.point(v, fixed);
                let reseeded = reseed(&mut x, &sway, seed);
                let forcing = PeriodicForcing::new(Harmonic::from_hz(a, f), 1.0 / f);
                let r = steady_response(model, &forcing, 0.0, &x, &probes, &options)?;
                let escaped = matches!(
                    &r.status,
                    model_core::analysis::Convergence::NotConverged {
                        reason: model_core::analysis::NotConverged::Escaped { .. }
                    }
                );
                x = if escaped { start } else { r.x_end };
                let w = |i: usize| r.last.get(i).copied().unwrap_or_default();
                rows.push(SweepRow {
                    direction: direction_name(direction),
                    frequency_hz: f,
                    amplitude_m: a,
                    relative_bounce_m: w(0).first_harmonic,
                    bounce_m: w(1).first_harmonic,
                    roll_rad: w(2).half_harmonic,
                    lateral_m: w(3).half_harmonic,
                    relative_bounce_hpp_m: w(0).half_peak_to_peak,
                    roll_hpp_rad: w(2).half_peak_to_peak,
                    lateral_hpp_m: w(3).half_peak_to_peak,
                    converged: r.is_converged(),
                    reseeded,
                    t_end_s: r.t_end,
                });
                on_point();
            }
            Ok::<_, SwayError>(rows)
        })?;
    Ok(branches.into_iter().flatten().collect())
}

/// The header of [`sweep_csv`].
pub const SWEEP_CSV_HEADER: &str = "direction,frequency_hz,amplitude_m,relative_bounce_m,bounce_m,roll_rad,lateral_m,relative_bounce_hpp_m,roll_hpp_rad,lateral_hpp_m,converged,reseeded,t_end_s,initial_roll_rad";

/// The rows of a sweep as CSV ([`SWEEP_CSV_HEADER`]; SI units; harmonic
/// amplitudes and half peak-to-peak values of the last window; numbers in
/// shortest round-trip form).
pub fn sweep_csv(rows: &[SweepRow], initial_roll_rad: f64) -> String {
    let mut s = String::from(SWEEP_CSV_HEADER);
    s.push('\n');
    for r in rows {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            r.direction,
            Shortest(r.frequency_hz),
            Shortest(r.amplitude_m),
            Shortest(r.relative_bounce_m),
            Shortest(r.bounce_m),
            Shortest(r.roll_rad),
            Shortest(r.lateral_m),
            Shortest(r.relative_bounce_hpp_m),
            Shortest(r.roll_hpp_rad),
            Shortest(r.lateral_hpp_m),
            r.converged,
            r.reseeded,
            Shortest(r.t_end_s),
            Shortest(initial_roll_rad)
        ));
    }
    s
}
