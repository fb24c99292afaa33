//! The stability chart (Ince-Strutt tongue) of the tuned 3-DOF around its
//! 2:1 resonance: the narrow band of Conclusion 2.

use super::{sig, Claim, Context, ReproduceError, SectionReport, Status};
use crate::cli::chart::{self, CellValue, ChartOptions, Grid, HarmonicChart};
use crate::cli::common::parse_range;
use crate::presets;

const SECTION: &str = "chart";

/// The section: a frequency x amplitude Floquet chart of the tuned 3-DOF,
/// and the width of its unstable band.
///
/// # Errors
/// [`ReproduceError`] from the chart or the writes.
pub fn run(ctx: &Context) -> Result<SectionReport, ReproduceError> {
    let mut report = SectionReport::new(SECTION);
    let dir = ctx.out.join("chart");
    let (nf, na) = if ctx.quick { (21, 9) } else { (81, 41) };
    let fail = |e: crate::cli::error::CliError| ReproduceError::analysis(SECTION, e);
    let grid = Grid::frequency_amplitude(
        parse_range(&format!("0.99:1.05:{nf}"), "--frequency-hz").map_err(fail)?,
        parse_range(&format!("0:0.012:{na}"), "--amplitude-m").map_err(fail)?,
    );
    let model = presets::three_dof("tuned").map_err(|e| ReproduceError::analysis(SECTION, e))?;
    let request = HarmonicChart {
        preset: "tuned".into(),
        grid,
        initial_roll_rad: 1e-4,
        options: ChartOptions::default(),
        shard: None,
    };
    std::fs::create_dir_all(&dir).map_err(|source| ReproduceError::Io {
        path: dir.clone(),
        source,
    })?;
    let (meta, computed) = chart::harmonic_chart_into(&model, &request, &dir).map_err(fail)?;
    for f in ["chart.csv", "chart.json", "chart.svg", "chart.png"] {
        report.files.push(std::path::Path::new("chart").join(f));
    }
    // The unstable band at the largest amplitude of the grid: (f, A,
    // unstable) of every cell, a cell without a periodic response counted
    // as unstable, as the CSV's `stable` column does.
    let mut rows: Vec<(f64, f64, bool)> = Vec::new();
    for row in &computed {
        let f = meta.grid.rows.values[row.index];
        for (a, cell) in meta.grid.columns.values.iter().zip(&row.cells) {
            let unstable = match cell {
                CellValue::Periodic { max_multiplier, .. } => *max_multiplier >= 1.0,
                CellValue::Escapes { .. } => true,
            };
            rows.push((f, *a, unstable));
        }
    }
    let a_max = rows.iter().map(|r| r.1).fold(0.0, f64::max);
    let unstable: Vec<f64> = rows
        .iter()
        .filter(|r| r.1 == a_max && r.2)
        .map(|r| r.0)
        .collect();
    let (lo, hi) = (
        unstable.iter().copied().fold(f64::INFINITY, f64::min),
        unstable.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    let df = (1.05 - 0.99) / (nf as f64 - 1.0);
    let centre = 0.5 * (lo + hi);
    let narrow = !unstable.is_empty() && (hi - lo + df) / centre < 0.05;
    report.claims.push(Claim {
        id: "narrow_band".into(),
        claim: "the frequency band that excites the parametric resonance is narrow (Conclusion 2)"
            .into(),
        paper: "narrow band".into(),
        computed: if unstable.is_empty() {
            format!("no instability up to {} mm", sig(a_max * 1e3, 3))
        } else {
            format!(
                "unstable for {} to {} Hz at {} mm ({} % of the centre frequency, grid step {} Hz)",
                sig(lo, 4),
                sig(hi, 4),
                sig(a_max * 1e3, 3),
                sig(100.0 * (hi - lo + df) / centre, 2),
                sig(df, 2)
            )
        },
        status: if narrow {
            Status::Reproduced
        } else {
            Status::Differs
        },
        criterion: "band width < 5 % of its centre frequency".into(),
        reason: "Floquet multipliers of the periodic response, z0 = A cos(2 pi f t)".into(),
        preset: "tuned".into(),
    });
    Ok(report)
}
