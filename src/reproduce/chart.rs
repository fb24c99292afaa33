//! The stability chart (Ince-Strutt tongue) of the tuned 3-DOF around its
//! 2:1 resonance: the narrow band of Conclusion 2.

use clap::Parser;

use super::{sig, Claim, Context, ReproduceError, SectionReport, Status};
use crate::cli::chart::{self, ChartArgs};

const SECTION: &str = "chart";

#[derive(Debug, Parser)]
struct Wrapper {
    #[command(flatten)]
    chart: ChartArgs,
}

/// The section: a frequency x amplitude Floquet chart of the tuned 3-DOF,
/// and the width of its unstable band.
///
/// # Errors
/// [`ReproduceError`] from the chart or the writes.
pub fn run(ctx: &Context) -> Result<SectionReport, ReproduceError> {
    let mut report = SectionReport::new(SECTION);
    let dir = ctx.out.join("chart");
    let (nf, na) = if ctx.quick { (21, 9) } else { (81, 41) };
    let args = [
        "chart".to_owned(),
        "--model".into(),
        "three-dof".into(),
        "--preset".into(),
        "tuned".into(),
        "--frequency-hz".into(),
        format!("0.99:1.05:{nf}"),
        "--amplitude-m".into(),
        format!("0:0.012:{na}"),
        "--output".into(),
        dir.display().to_string(),
    ];
    let w = Wrapper::try_parse_from(args).map_err(|e| ReproduceError::analysis(SECTION, e))?;
    chart::run(&w.chart).map_err(|e| ReproduceError::analysis(SECTION, e))?;
    for f in ["chart.csv", "chart.json", "chart.svg", "chart.png"] {
        report.files.push(std::path::Path::new("chart").join(f));
    }
    // The unstable band at the largest amplitude of the grid.
    let csv_path = dir.join("chart.csv");
    let text = std::fs::read_to_string(&csv_path).map_err(|source| ReproduceError::Io {
        path: csv_path.clone(),
        source,
    })?;
    let mut rows: Vec<(f64, f64, bool)> = Vec::new();
    for line in text.lines().skip(1) {
        let cols: Vec<&str> = line.split(',').collect();
        if cols.len() < 5 {
            continue;
        }
        let (Ok(f), Ok(a)) = (cols[0].parse::<f64>(), cols[1].parse::<f64>()) else {
            continue;
        };
        rows.push((f, a, cols[4] == "false"));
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
