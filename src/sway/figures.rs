//! The figures of sweeps, curves, histories and studies.

use super::*;

/// Which amplitude a figure shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Quantity {
    /// Relative bounce `z_c - z0`, in mm.
    RelativeBounce,
    /// Roll `theta_c`, in mrad.
    Roll,
    /// Lateral `y_c`, in mm.
    Lateral,
}

impl Quantity {
    /// All three, in the order of the paper's panels.
    pub const ALL: [Quantity; 3] = [Self::RelativeBounce, Self::Roll, Self::Lateral];

    /// File stem suffix.
    pub fn stem(self) -> &'static str {
        match self {
            Self::RelativeBounce => "relative_bounce",
            Self::Roll => "roll",
            Self::Lateral => "lateral",
        }
    }

    /// Axis text with the unit.
    pub fn label(self) -> &'static str {
        match self {
            Self::RelativeBounce => "relative bounce z_c - z0 [mm]",
            Self::Roll => "roll theta_c [mrad]",
            Self::Lateral => "lateral y_c [mm]",
        }
    }

    fn of_row(self, r: &SweepRow) -> f64 {
        1e3 * match self {
            Self::RelativeBounce => r.relative_bounce_m,
            Self::Roll => r.roll_rad,
            Self::Lateral => r.lateral_m,
        }
    }

    fn of_branch(self, b: &BranchAmplitudes) -> f64 {
        1e3 * match self {
            Self::RelativeBounce => b.relative_bounce_m,
            Self::Roll => b.roll_rad,
            Self::Lateral => b.lateral_m,
        }
    }
}

/// The response figure of one quantity against the swept value (Hz, or
/// mm for amplitudes): the numerical points of each direction and the
/// MMS branches (stable as lines, unstable as markers).
pub fn sweep_figure(
    title: &str,
    over: SweepOver,
    quantity: Quantity,
    rows: &[SweepRow],
    mms: &[MmsRow],
) -> LinePlot {
    let x_of = |f: f64, a: f64| match over {
        SweepOver::Frequency => f,
        SweepOver::Amplitude => 1e3 * a,
    };
    let x_label = match over {
        SweepOver::Frequency => "excitation frequency f [Hz]",
        SweepOver::Amplitude => "bogie frame bounce amplitude A [mm]",
    };
    let mut plot = LinePlot::new(title, x_label, quantity.label());
    let mms_series = |label: &str, pick: &dyn Fn(&MmsRow) -> Option<BranchAmplitudes>| {
        let (mut stable, mut unstable) = (Vec::new(), Vec::new());
        for r in mms {
            let x = x_of(r.frequency_hz, r.amplitude_m);
            match pick(r) {
                Some(b) if b.stable => {
                    stable.push((x, quantity.of_branch(&b)));
                    unstable.push((x, f64::NAN));
                }
                Some(b) => {
                    stable.push((x, f64::NAN));
                    unstable.push((x, quantity.of_branch(&b)));
                }
                None => {
                    stable.push((x, f64::NAN));
                    unstable.push((x, f64::NAN));
                }
            }
        }
        (
            Series::line(format!("MMS {label}, stable"), stable),
            Series::points(format!("MMS {label}, unstable"), unstable),
        )
    };
    let mut add = Vec::new();
    if !mms.is_empty() {
        let (s, u) = mms_series("single-mode", &|r| Some(r.single));
        add.push(s);
        add.push(u);
        let (s, u) = mms_series("coupled", &|r| r.plus);
        add.push(s);
        add.push(u);
        if mms.iter().any(|r| r.minus.is_some()) {
            let (_, u) = mms_series("coupled (-)", &|r| r.minus);
            add.push(u);
        }
    }
    for s in add {
        if s.points.iter().any(|p| p.1.is_finite()) {
            plot = plot.series(s);
        }
    }
    for dir in ["up", "down"] {
        let pts: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| r.direction == dir)
            .map(|r| (x_of(r.frequency_hz, r.amplitude_m), quantity.of_row(r)))
            .collect();
        if !pts.is_empty() {
            plot = plot.series(
                Series::points(format!("RK4 sweep {dir}"), pts).style(SeriesStyle::LinePoints),
            );
        }
    }
    plot
}

/// The MMS response figure of one quantity against the excitation
/// amplitude or frequency (Fig. 6), without numerical points.
pub fn mms_figure(title: &str, over: SweepOver, quantity: Quantity, mms: &[MmsRow]) -> LinePlot {
    sweep_figure(title, over, quantity, &[], mms)
}

/// A time history figure of one quantity (mm or mrad against s).
///
/// Over thousands of periods a sampled oscillation cannot be drawn
/// legibly, so the figure shows its envelope: the largest and smallest
/// value in each window of two excitation periods (the samples are in the
/// CSV).
pub fn history_figure(title: &str, quantity: Quantity, h: &TimeHistory) -> LinePlot {
    let range = |e: &EnvelopePoint| match quantity {
        Quantity::RelativeBounce => e.relative_bounce_range_m,
        Quantity::Roll => e.roll_range_rad,
        Quantity::Lateral => e.lateral_range_m,
    };
    let side = |k: usize| -> Vec<(f64, f64)> {
        h.envelope
            .iter()
            .map(|e| (e.t_s, 1e3 * range(e)[k]))
            .collect()
    };
    LinePlot::new(title, "time t [s]", quantity.label())
        .series(Series::line("largest value per two periods", side(1)))
        .series(Series::line("smallest value per two periods", side(0)))
}

/// The threshold (mm) against the varied parameter; `x_label` names it
/// with its unit.
pub fn study_figure(title: &str, x_label: &str, points: &[StudyPoint]) -> LinePlot {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .map(|p| {
            (
                p.value,
                p.threshold_amplitude_m.map_or(f64::NAN, |a| 1e3 * a),
            )
        })
        .collect();
    LinePlot::new(title, x_label, "threshold amplitude A_c [mm]")
        .series(Series::points("threshold", pts).style(SeriesStyle::LinePoints))
}
