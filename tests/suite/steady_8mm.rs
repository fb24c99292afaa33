//! The steady amplitudes of the tuned 3-DOF at 8 mm bogie bounce, as the
//! sweep reports them (`carbody::sway::sweep`, the library function of
//! `carbody sweep`), against RK4 runs of the hand-written Eq. 13
//! (`common::eq13_rhs`) written here: below the 2:1 tongue (1.0 Hz),
//! inside it at the bounce frequency (the car body sways) and above it
//! (1.04 Hz). At 8 mm the tongue spans about 1.0149 to 1.0210 Hz.
//!
//! Two comparisons per point:
//! - the same trajectory: the hand-written equations stepped on the
//!   sweep's grid from the same start to the sweep's own end time, and
//!   measured over the same last window. This checks the measurement
//!   (windows, probes, half peak-to-peak values and harmonics) and the
//!   generated equations along a run of up to 2 10^6 steps;
//! - the steady state: the same run continued 1000 s further, long after
//!   the transient. This checks that a converged point is steady, to the
//!   bound that the convergence test implies.
//!
//! What the runs show about two oddities of the 8 mm sweeps:
//! - `converged = false` at the swaying point under the default
//!   `--max-time-s 1500`: from the seed roll of 1e-4 rad the sway grows at
//!   the Floquet rate of only about 3.4e-3 /s (`chart` at this cell) and
//!   needs about 2500 s to saturate; the sweep stops at 1500 s and
//!   reports the still-growing transient (roll 0.0148 rad, about half the
//!   steady value). The test gives the swaying point its time and checks
//!   that it needs more than the default.
//! - the half peak-to-peak roll is larger than the amplitude of its
//!   harmonic at `f / 2` (0.0341 against 0.0310 rad when steady): the
//!   parametric term `8 a b^2 (z_c - z0) theta_c` of Eq. 13 turns the
//!   `f / 2` sway into a harmonic at `3 f / 2` as well, about 15 % of it,
//!   and the two measures must differ. The lateral motion, dominated by
//!   the lower-centre sway mode, keeps its `3 f / 2` part small and its
//!   two measures agree closely.

use std::f64::consts::PI;

use carbody::model_core::analysis::{SwayKind, SweepDirection};
use carbody::models::ThreeDofParams;
use carbody::presets;
use carbody::sway::{self, SweepOver, SweepRow, SweepSettings};

use crate::common::{eq13_rhs, lower_sway_radius};

/// The excitation amplitude (m).
const AMPLITUDE_M: f64 = 0.008;

/// The convergence test of the sweeps here: a relative change per window
/// below `1e-6` (the default is `1e-4`, whose error bound below would be
/// 100 times wider than the steady-state comparison can use).
const REL_TOL: f64 = 1e-6;

/// The slowest relaxation towards the swaying orbit, a lower bound (1/s):
/// the envelope of the roll of a run at the bounce frequency approaches
/// its steady value by a factor of about 0.45 every 196 s, a rate of about
/// 4e-3 /s; 1e-3 /s leaves a factor of 4.
const SWAY_RELAXATION_MIN_PER_S: f64 = 1e-3;

/// Seconds the steady-state runs go on past the sweep's end.
const EXTRA_S: f64 = 1000.0;

/// The measures of one window of two excitation periods, from its
/// samples at the step points.
#[derive(Debug, Clone, Copy)]
struct Measures {
    relative_bounce_hpp: f64,
    relative_bounce_h1: f64,
    bounce_h1: f64,
    roll_hpp: f64,
    roll_max_abs: f64,
    /// Harmonics of `theta_c` at `k f / 2`, `k = 0..=9` (0: twice the
    /// mean, by the same formula).
    roll_harmonics: [f64; 10],
    lateral_hpp: f64,
    lateral_max_abs: f64,
    lateral_h05: f64,
}

/// Amplitude of the harmonic at `k f / 2` of samples taken at `N` points
/// per excitation period over two periods: `2/n |sum x_j exp(-i pi k j / N)|`.
fn harmonic(x: &[f64], k: usize, per_period: usize) -> f64 {
    let (mut c, mut s) = (0.0, 0.0);
    for (j, v) in x.iter().enumerate() {
        let phase = PI * (k * j) as f64 / per_period as f64;
        c += v * phase.cos();
        s += v * phase.sin();
    }
    2.0 / x.len() as f64 * c.hypot(s)
}

fn half_peak_to_peak(x: &[f64]) -> f64 {
    let max = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = x.iter().copied().fold(f64::INFINITY, f64::min);
    0.5 * (max - min)
}

fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// Classic RK4 of the hand-written Eq. 13 under `z0 = A cos(w t)`,
/// written out here: the step is `T / N` with `N = ceil(T / dt)` steps per
/// period (the sweep's grid for its step `dt`), windows of two periods
/// start at `k 2T`, and the step points `k 2T + j T / N` are the samples.
struct Run<'a> {
    p: &'a ThreeDofParams,
    omega: f64,
    period: f64,
    per_period: usize,
    x: [f64; 6],
    /// Windows completed.
    windows: usize,
}

impl<'a> Run<'a> {
    fn new(p: &'a ThreeDofParams, frequency_hz: f64, dt: f64, x0: [f64; 6]) -> Self {
        let period = 1.0 / frequency_hz;
        Self {
            p,
            omega: 2.0 * PI * frequency_hz,
            period,
            per_period: (period / dt - 1e-9).ceil() as usize,
            x: x0,
            windows: 0,
        }
    }

    fn input(&self, t: f64) -> (f64, f64) {
        let (s, c) = (self.omega * t).sin_cos();
        (AMPLITUDE_M * c, -AMPLITUDE_M * self.omega * s)
    }

    fn rhs(&self, t: f64, x: &[f64; 6]) -> [f64; 6] {
        let (z0, z0d) = self.input(t);
        eq13_rhs(self.p, x, z0, z0d)
    }

    fn step(&mut self, t: f64, h: f64) {
        let x = self.x;
        let add = |a: &[f64; 6], k: &[f64; 6], s: f64| std::array::from_fn(|i| a[i] + s * k[i]);
        let k1 = self.rhs(t, &x);
        let k2 = self.rhs(t + 0.5 * h, &add(&x, &k1, 0.5 * h));
        let k3 = self.rhs(t + 0.5 * h, &add(&x, &k2, 0.5 * h));
        let k4 = self.rhs(t + h, &add(&x, &k3, h));
        self.x =
            std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }

    /// Runs until `windows` windows are complete in all; the measures of
    /// the last one.
    fn until(&mut self, windows: usize) -> Measures {
        assert!(windows > self.windows, "nothing to run");
        let h = self.period / self.per_period as f64;
        let n = 2 * self.per_period;
        let mut samples = Vec::with_capacity(n);
        while self.windows < windows {
            let start = self.windows as f64 * 2.0 * self.period;
            let last = self.windows + 1 == windows;
            for j in 0..n {
                let t = start + j as f64 * h;
                if last {
                    samples.push((t, self.x));
                }
                self.step(t, h);
            }
            self.windows += 1;
        }
        let col = |i: usize| samples.iter().map(|(_, x)| x[i]).collect::<Vec<f64>>();
        let relative: Vec<f64> = samples
            .iter()
            .map(|(t, x)| x[0] - self.input(*t).0)
            .collect();
        let (bounce, lateral, roll) = (col(0), col(1), col(2));
        let per = self.per_period;
        Measures {
            relative_bounce_hpp: half_peak_to_peak(&relative),
            relative_bounce_h1: harmonic(&relative, 2, per),
            bounce_h1: harmonic(&bounce, 2, per),
            roll_hpp: half_peak_to_peak(&roll),
            roll_max_abs: max_abs(&roll),
            roll_harmonics: std::array::from_fn(|k| harmonic(&roll, k, per)),
            lateral_hpp: half_peak_to_peak(&lateral),
            lateral_max_abs: max_abs(&lateral),
            lateral_h05: harmonic(&lateral, 1, per),
        }
    }
}

/// `|a - b| <= rel max(|a|, |b|)`.
fn close(what: &str, program: f64, reference: f64, rel: f64) {
    let scale = program.abs().max(reference.abs());
    assert!(
        (program - reference).abs() <= rel * scale,
        "{what}: program {program:e}, reference {reference:e} (relative difference {:e} above {rel:e})",
        (program - reference).abs() / scale
    );
}

/// The sweep's row at one frequency, started from the seeded rest state.
fn program_row(frequency_hz: f64, settings: &SweepSettings) -> SweepRow {
    let model = presets::three_dof("tuned").expect("tuned preset");
    let rows = sway::sweep(
        &model,
        SweepOver::Frequency,
        &[frequency_hz],
        AMPLITUDE_M,
        &[SweepDirection::Up],
        SwayKind::LowerCentre,
        settings,
        &|| {},
    )
    .expect("sweep");
    assert_eq!(rows.len(), 1);
    rows.into_iter().next().expect("one row")
}

#[test]
fn the_8mm_steady_amplitudes_match_long_rk4_runs_of_the_hand_written_eq13() {
    let model = presets::three_dof("tuned").expect("tuned preset");
    let p = model.params;
    let settings = SweepSettings {
        rel_tol: REL_TOL,
        max_time_s: 6000.0,
        ..SweepSettings::default()
    };
    let seed = settings.initial_roll_rad;
    let rho = lower_sway_radius(&p);
    // The bounce frequency sqrt(4 k_z / m_c) / 2 pi: the tuned preset puts
    // the lower-centre sway at half of it, the middle of the tongue.
    let f_bounce = (4.0 * p.k_z / p.m_c).sqrt() / (2.0 * PI);
    // Relaxation rate of the forced bounce, zeta w = 2 c_z / m_c (1/s).
    let bounce_relaxation = 2.0 * p.c_z / p.m_c;
    for (frequency_hz, swaying) in [(1.0, false), (f_bounce, true), (1.04, false)] {
        let row = program_row(frequency_hz, &settings);
        let at = format!("{frequency_hz} Hz");
        assert!(row.converged, "{at}: {row:?}");
        let x0 = [0.0, rho * seed, seed, 0.0, 0.0, 0.0];
        let mut run = Run::new(&p, frequency_hz, settings.dt_s, x0);
        let window_s = 2.0 * run.period;
        let windows = (row.t_end_s / window_s).round() as usize;
        assert!((windows as f64 * window_s - row.t_end_s).abs() < 1e-9 * row.t_end_s);

        // The same trajectory at the sweep's end. The two runs step the
        // same equations on the same grid from the same state (the seed's
        // lateral part differs by the rounding of rho); each step's
        // right-hand sides differ by rounding, about 1e-16 relative, and
        // over at most 3e6 steps that accumulates to below 3e-10 (a
        // growing sway multiplies its errors and itself alike, and the
        // swaying orbit attracts): 1e-9.
        let same = run.until(windows);
        let same_time = 1e-9;
        close(
            &format!("{at} relative bounce, half peak-to-peak"),
            row.relative_bounce_hpp_m,
            same.relative_bounce_hpp,
            same_time,
        );
        close(
            &format!("{at} relative bounce, harmonic at f"),
            row.relative_bounce_m,
            same.relative_bounce_h1,
            same_time,
        );
        close(
            &format!("{at} bounce, harmonic at f"),
            row.bounce_m,
            same.bounce_h1,
            same_time,
        );
        close(
            &format!("{at} roll, half peak-to-peak"),
            row.roll_hpp_rad,
            same.roll_hpp,
            same_time,
        );
        close(
            &format!("{at} roll, harmonic at f/2"),
            row.roll_rad,
            same.roll_harmonics[1],
            same_time,
        );
        close(
            &format!("{at} lateral, half peak-to-peak"),
            row.lateral_hpp_m,
            same.lateral_hpp,
            same_time,
        );
        close(
            &format!("{at} lateral, harmonic at f/2"),
            row.lateral_m,
            same.lateral_h05,
            same_time,
        );

        // The steady state, 1000 s later.
        let extra = (EXTRA_S / window_s).ceil() as usize;
        let late = run.until(windows + extra);
        // The forced bounce has settled to the bound of the convergence
        // test, rel_tol / (lambda W): a relative change per window below
        // rel_tol leaves an error of about that, for the relaxation rate
        // lambda and the window length W. Outside the tongue the test
        // cannot see what the decaying remainder of the roll (at most
        // half the seed, the roll's floor) still does to the bounce: its
        // square drives the bounce through 4 a b^2 theta_c^2 / m_c of
        // Eq. 13, at f among others, and the bounce's response to that at
        // f is at most 4 a b^2 theta^2 / m_c / |w_b^2 - w^2 + i (4 c_z / m_c) w|.
        let w = 2.0 * PI * frequency_hz;
        let bounce_gain = ((4.0 * p.k_z / p.m_c - w * w).hypot(4.0 * p.c_z / p.m_c * w)).recip();
        let roll_floor = 0.5 * seed;
        let remainder = 4.0 * p.a * p.b * p.b * roll_floor * roll_floor / p.m_c * bounce_gain;
        let bounce_tol = REL_TOL / (bounce_relaxation * window_s) + remainder / late.bounce_h1;
        if swaying {
            // The sweep needs more than its default longest run here:
            // that is why `carbody sweep` reports `converged = false` at
            // 8 mm with its defaults.
            assert!(
                row.t_end_s > SweepSettings::default().max_time_s,
                "{at}: converged at {} s",
                row.t_end_s
            );
            // Every amplitude settles at the pace of the slowest
            // relaxation, the sway's, and so does the bounce coupled to it.
            let tol = REL_TOL / (SWAY_RELAXATION_MIN_PER_S * window_s);
            close(
                &format!("{at} steady max |theta_c|"),
                row.roll_hpp_rad,
                late.roll_max_abs,
                tol,
            );
            close(
                &format!("{at} steady max |y_c|"),
                row.lateral_hpp_m,
                late.lateral_max_abs,
                tol,
            );
            close(
                &format!("{at} steady roll at f/2"),
                row.roll_rad,
                late.roll_harmonics[1],
                tol,
            );
            close(
                &format!("{at} steady lateral at f/2"),
                row.lateral_m,
                late.lateral_h05,
                tol,
            );
            close(
                &format!("{at} steady relative bounce"),
                row.relative_bounce_hpp_m,
                late.relative_bounce_hpp,
                tol,
            );
            close(
                &format!("{at} steady relative bounce at f"),
                row.relative_bounce_m,
                late.relative_bounce_h1,
                tol,
            );
            close(
                &format!("{at} steady bounce at f"),
                row.bounce_m,
                late.bounce_h1,
                tol,
            );
            // A swaying car body: the roll is far above the seed.
            assert!(late.roll_max_abs > 100.0 * seed, "{at}: {late:?}");

            // Why the half peak-to-peak roll and its harmonic at f/2
            // differ. The orbit is half-wave symmetric, theta_c(t + T) =
            // -theta_c(t) (Eq. 13 is odd in (y_c, theta_c) and the forcing
            // has period T): its even harmonics of f/2 (mean, f, 2f, ...)
            // vanish up to the transient left (below `tol` of the orbit,
            // as above), and max |theta_c| is its half peak-to-peak value.
            let h = late.roll_harmonics;
            for k in (0..h.len()).step_by(2) {
                assert!(
                    h[k] < tol * h[1],
                    "{at}: harmonic {k} f/2 of the roll: {h:?}"
                );
            }
            close(
                &format!("{at} max |theta_c| against half peak-to-peak"),
                late.roll_max_abs,
                late.roll_hpp,
                tol,
            );
            // The odd harmonics beyond f/2 are there: the parametric term
            // 8 a b^2 (z_c - z0) theta_c makes 3 f / 2 of f and f / 2.
            assert!(h[3] > 0.1 * h[1], "{at}: 3f/2 harmonic of the roll {h:?}");
            // So the two measures differ by more than the tolerances; the
            // half peak-to-peak value is bounded by the sum of the
            // harmonics (triangle inequality; those above 9 f / 2 are
            // below 1e-3 of the one at f/2).
            assert!(late.roll_hpp > 1.05 * h[1], "{at}: {late:?}");
            let odd_sum: f64 = h.iter().skip(1).step_by(2).sum();
            assert!(h[9] < 1e-3 * h[1], "{at}: {h:?}");
            assert!(late.roll_hpp <= odd_sum * (1.0 + 1e-3), "{at}: {late:?}");
            // The lateral motion has little beyond f/2: its two measures
            // agree within 1 % (measured: 0.05 %).
            close(
                &format!("{at} lateral half peak-to-peak against f/2"),
                late.lateral_hpp,
                late.lateral_h05,
                1e-2,
            );
        } else {
            close(
                &format!("{at} steady relative bounce"),
                row.relative_bounce_hpp_m,
                late.relative_bounce_hpp,
                bounce_tol,
            );
            close(
                &format!("{at} steady relative bounce at f"),
                row.relative_bounce_m,
                late.relative_bounce_h1,
                bounce_tol,
            );
            close(
                &format!("{at} steady bounce at f"),
                row.bounce_m,
                late.bounce_h1,
                bounce_tol,
            );
            // Outside the tongue the sway decays: the sweep stops once the
            // roll is below its floor (half the seed), and what it reports
            // is the decaying remainder of the seed, not a steady sway;
            // 1000 s later it has fallen by more than a factor of 10 (the
            // sway mode's own decay, zeta w = 0.0083 /s, gives e^-8).
            assert!(row.roll_hpp_rad <= 0.5 * seed, "{at}: {row:?}");
            assert!(late.roll_max_abs < 0.1 * row.roll_hpp_rad, "{at}: {late:?}");
            assert!(
                late.lateral_max_abs < 0.1 * row.lateral_hpp_m,
                "{at}: {late:?}"
            );
        }
    }
}
