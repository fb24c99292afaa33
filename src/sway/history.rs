//! Time histories of the sway and their envelopes.

use super::*;

/// The envelope over one window of two excitation periods (half
/// peak-to-peak values).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EnvelopePoint {
    /// Window midpoint (s).
    pub t_s: f64,
    /// `z_c - z0` (m).
    pub relative_bounce_m: f64,
    /// `theta_c` (rad).
    pub roll_rad: f64,
    /// `y_c` (m).
    pub lateral_m: f64,
    /// Smallest and largest `z_c - z0` in the window (m).
    pub relative_bounce_range_m: [f64; 2],
    /// Smallest and largest `theta_c` (rad).
    pub roll_range_rad: [f64; 2],
    /// Smallest and largest `y_c` (m).
    pub lateral_range_m: [f64; 2],
}

/// A time history of the 3-DOF under `z0 = A cos(2 pi f t)`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimeHistory {
    /// Excitation amplitude (m).
    pub amplitude_m: f64,
    /// Excitation frequency (Hz).
    pub frequency_hz: f64,
    /// Initial roll (rad) along the sway mode.
    pub initial_roll_rad: f64,
    /// RK4 step (s).
    pub dt_s: f64,
    /// Sample times (s).
    pub t_s: Vec<f64>,
    /// `z0` (m).
    pub z0_m: Vec<f64>,
    /// `z_c` (m).
    pub bounce_m: Vec<f64>,
    /// `z_c - z0` (m).
    pub relative_bounce_m: Vec<f64>,
    /// `theta_c` (rad).
    pub roll_rad: Vec<f64>,
    /// `y_c` (m).
    pub lateral_m: Vec<f64>,
    /// The envelope, one point per window of two periods.
    pub envelope: Vec<EnvelopePoint>,
}

/// Integrates the 3-DOF from rest with the initial roll `initial_roll_rad`
/// (rad) along the sway mode of `kind` for `duration_s` (s) with RK4
/// steps of at most `dt_s` (s, shortened to a whole number per period),
/// sampling every `sample_every` steps and recording the envelope of
/// every window of two periods.
///
/// # Errors
/// [`SwayError::InvalidSetting`] for invalid values; those of
/// [`sway_mode`]. A diverging run stops at the first non-finite state
/// (the history ends there).
#[allow(clippy::too_many_arguments)]
pub fn time_history(
    model: &ThreeDof,
    amplitude_m: f64,
    frequency_hz: f64,
    duration_s: f64,
    dt_s: f64,
    sample_every: usize,
    kind: SwayKind,
    initial_roll_rad: f64,
) -> Result<TimeHistory, SwayError> {
    check_non_negative("--amplitude-m", amplitude_m)?;
    check_positive("--frequency-hz", frequency_hz)?;
    check_positive("--duration-s", duration_s)?;
    check_positive("--dt-s", dt_s)?;
    check_initial_roll(initial_roll_rad)?;
    let every = sample_every.max(1);
    let sway = sway_mode(model, kind)?;
    let period = 1.0 / frequency_hz;
    let (n, h) = period_steps(period, dt_s)?;
    let per_window = 2 * n;
    let windows = (duration_s / (2.0 * period) + 1e-9).floor().max(1.0) as usize;
    let exc = Harmonic::from_hz(amplitude_m, frequency_hz);
    let mut x = seeded_state(&sway, initial_roll_rad);
    let cap = windows * per_window / every + 2;
    let mut out = TimeHistory {
        amplitude_m,
        frequency_hz,
        initial_roll_rad,
        dt_s: h,
        t_s: Vec::with_capacity(cap),
        z0_m: Vec::with_capacity(cap),
        bounce_m: Vec::with_capacity(cap),
        relative_bounce_m: Vec::with_capacity(cap),
        roll_rad: Vec::with_capacity(cap),
        lateral_m: Vec::with_capacity(cap),
        envelope: Vec::with_capacity(windows),
    };
    let mut step = 0usize;
    for k in 0..windows {
        let mut ext = [(f64::INFINITY, f64::NEG_INFINITY); 3];
        for _ in 0..per_window {
            let t = step as f64 * h;
            let (z0, _) = exc.value_rate(t);
            let vals = [x[Z_C] - z0, x[THETA_C], x[Y_C]];
            for (e, v) in ext.iter_mut().zip(vals) {
                e.0 = e.0.min(v);
                e.1 = e.1.max(v);
            }
            if step % every == 0 {
                out.t_s.push(t);
                out.z0_m.push(z0);
                out.bounce_m.push(x[Z_C]);
                out.relative_bounce_m.push(vals[0]);
                out.roll_rad.push(vals[1]);
                out.lateral_m.push(vals[2]);
            }
            rk4_step_inplace(model, &exc, t, &mut x, h);
            step += 1;
        }
        if x.iter().any(|v| !v.is_finite()) {
            break;
        }
        let hpp = |e: (f64, f64)| 0.5 * (e.1 - e.0);
        out.envelope.push(EnvelopePoint {
            t_s: (k as f64 + 0.5) * 2.0 * period,
            relative_bounce_m: hpp(ext[0]),
            roll_rad: hpp(ext[1]),
            lateral_m: hpp(ext[2]),
            relative_bounce_range_m: [ext[0].0, ext[0].1],
            roll_range_rad: [ext[1].0, ext[1].1],
            lateral_range_m: [ext[2].0, ext[2].1],
        });
    }
    Ok(out)
}

impl TimeHistory {
    /// Growth rate (1/s) of the roll envelope over the windows whose
    /// midpoints lie in `[from_s, to_s]`: the least-squares slope of
    /// `ln` envelope against time; `None` with fewer than 3 windows.
    pub fn roll_growth_rate(&self, from_s: f64, to_s: f64) -> Option<f64> {
        let pts: Vec<(f64, f64)> = self
            .envelope
            .iter()
            .filter(|e| e.t_s >= from_s && e.t_s <= to_s)
            .map(|e| (e.t_s, e.roll_rad))
            .collect();
        log_slope(&pts)
    }

    /// The samples as CSV: `t_s,z0_m,z_c_m,relative_bounce_m,theta_c_rad,y_c_m`.
    pub fn csv(&self) -> String {
        let mut s = String::from("t_s,z0_m,z_c_m,relative_bounce_m,theta_c_rad,y_c_m\n");
        for i in 0..self.t_s.len() {
            s.push_str(&format!(
                "{},{},{},{},{},{}\n",
                Shortest(self.t_s[i]),
                Shortest(self.z0_m[i]),
                Shortest(self.bounce_m[i]),
                Shortest(self.relative_bounce_m[i]),
                Shortest(self.roll_rad[i]),
                Shortest(self.lateral_m[i])
            ));
        }
        s
    }

    /// The envelope as CSV, one line per window of two periods:
    /// `t_s,relative_bounce_m,theta_c_rad,y_c_m` (half peak-to-peak), then
    /// the smallest and largest value of each (`_min`, `_max`).
    pub fn envelope_csv(&self) -> String {
        let mut s = String::from(
            "t_s,relative_bounce_m,theta_c_rad,y_c_m,relative_bounce_min_m,relative_bounce_max_m,theta_c_min_rad,theta_c_max_rad,y_c_min_m,y_c_max_m\n",
        );
        for e in &self.envelope {
            s.push_str(&format!(
                "{},{},{},{},{},{},{},{},{},{}\n",
                Shortest(e.t_s),
                Shortest(e.relative_bounce_m),
                Shortest(e.roll_rad),
                Shortest(e.lateral_m),
                Shortest(e.relative_bounce_range_m[0]),
                Shortest(e.relative_bounce_range_m[1]),
                Shortest(e.roll_range_rad[0]),
                Shortest(e.roll_range_rad[1]),
                Shortest(e.lateral_range_m[0]),
                Shortest(e.lateral_range_m[1])
            ));
        }
        s
    }
}
