//! Sec. 5 and Fig. 11: the 3-DOF against the 10-DOF under the same track
//! excitation, 250 km/h, 2.5 Hz, 20 mm.

use super::{sig, Claim, Context, ReproduceError, SectionReport, Status};
use crate::cli::compare::{compare_report, CompareArgs, CompareReport, Measured};

const SECTION: &str = "compare";

/// The paper's printed wavelength for 250 km/h and 2.5 Hz (m).
const PAPER_WAVELENGTH_M: f64 = 28.74;

/// One comparison run and its report.
struct Case {
    dir: &'static str,
    preset: &'static str,
    frequency_hz: Option<f64>,
    wavelength_m: Option<f64>,
}

/// A number of the report for the claims: NaN where it is missing or not
/// finite (where the report's JSON has `null`).
fn value(x: Option<f64>) -> f64 {
    x.filter(|x| x.is_finite()).unwrap_or(f64::NAN)
}

/// Lateral amplitude (m) and its trend (amplitude over the last window /
/// over the window before) of a model's report.
fn lateral(m: &Measured) -> (f64, f64) {
    (value(Some(m.amplitude)), value(m.trend))
}

fn excited(trend: f64) -> bool {
    trend > 1.0
}

/// The section: Fig. 11 at the paper's settings for both presets, and at
/// the paper's printed wavelength, with the claims of Sec. 5.
///
/// # Errors
/// [`ReproduceError`] from the runs or the writes.
pub fn run(ctx: &Context) -> Result<SectionReport, ReproduceError> {
    let mut report = SectionReport::new(SECTION);
    let duration = if ctx.quick { 80.0 } else { 200.0 };
    let cases = [
        Case {
            dir: "fig11_paper",
            preset: "paper",
            frequency_hz: Some(2.5),
            wavelength_m: None,
        },
        Case {
            dir: "fig11_tuned",
            preset: "tuned",
            frequency_hz: Some(2.5),
            wavelength_m: None,
        },
        Case {
            dir: "fig11_tuned_28.74m",
            preset: "tuned",
            frequency_hz: None,
            wavelength_m: Some(PAPER_WAVELENGTH_M),
        },
    ];
    let mut reports: Vec<CompareReport> = Vec::new();
    for c in &cases {
        ctx.say(&format!("[reproduce] compare: {} ...", c.dir));
        let args = CompareArgs::new(
            250.0,
            c.frequency_hz,
            c.wavelength_m,
            0.02,
            duration,
            c.preset,
        );
        let dir = ctx.out.join(c.dir);
        let r =
            compare_report(&args, Some(&dir)).map_err(|e| ReproduceError::analysis(SECTION, e))?;
        let mut names: Vec<String> = std::fs::read_dir(&dir)
            .map_err(|source| ReproduceError::Io {
                path: dir.clone(),
                source,
            })?
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| !n.starts_with('.'))
            .collect();
        names.sort();
        report
            .files
            .extend(names.iter().map(|n| std::path::Path::new(c.dir).join(n)));
        reports.push(r);
    }

    let wavelength = value(Some(reports[0].excitation.wavelength_m));
    report.claims.push(Claim {
        id: "wavelength_28_74_m".into(),
        claim: "track wavelength at 250 km/h and 2.5 Hz".into(),
        paper: "28.74 m".into(),
        computed: format!("{} m", sig(wavelength, 4)),
        status: if (wavelength - PAPER_WAVELENGTH_M).abs() < 0.05 {
            Status::Reproduced
        } else {
            Status::Differs
        },
        criterion: "|L - 28.74| < 0.05 m".into(),
        reason: "L_r = v / f = (250 / 3.6) / 2.5; 28.74 m corresponds to 2.416 Hz at 250 km/h"
            .into(),
        preset: "-".into(),
    });

    for (k, c) in cases.iter().enumerate() {
        let r = &reports[k];
        let (l3, tr3) = lateral(&r.three_dof.car_body_lateral_m);
        let (l10, tr10) = lateral(&r.ten_dof.car_body_lateral_m);
        let ok = excited(tr3) && !excited(tr10);
        let freq = value(Some(r.excitation.frequency_hz));
        report.claims.push(Claim {
            id: format!("fig11_lateral_{}", c.dir),
            claim: "3-DOF car body lateral motion excited, 10-DOF lateral motion attenuated (Fig. 11)".into(),
            paper: "3-DOF grows, 10-DOF decays".into(),
            computed: format!(
                "{} Hz: 3-DOF lateral {} mm (trend {}), 10-DOF {} mm (trend {})",
                sig(freq, 4),
                sig(l3 * 1e3, 3),
                sig(tr3, 4),
                sig(l10 * 1e3, 3),
                sig(tr10, 3)
            ),
            status: if ok { Status::Reproduced } else { Status::Differs },
            criterion: "trend (last 10 periods over the 10 before) > 1 for the 3-DOF, <= 1 for the 10-DOF".into(),
            reason: if ok {
                String::new()
            } else {
                "the excitation lies outside the 3-DOF's 2:1 sway instability band for this preset, so its sway is not excited either".into()
            },
            preset: c.preset.into(),
        });
        let ratio = value(r.ten_over_three.car_body_bounce);
        let lag = value(Some(r.ten_dof.bogie_2_lag_behind_bogie_1_deg));
        let mod_ratio = value(r.ten_over_three.mean_air_spring_deflection);
        report.claims.push(Claim {
            id: format!("bounce_attenuation_{}", c.dir),
            claim: "the bogies' phase difference weakens the car body bounce (Sec. 5, Conclusion 3)".into(),
            paper: "10-DOF bounce smaller than 3-DOF".into(),
            computed: format!(
                "10-DOF / 3-DOF car body bounce {}; bogie 2 lags bogie 1 by {} deg; mean air spring deflection ratio {}",
                sig(ratio, 3),
                sig(lag, 4),
                sig(mod_ratio, 3)
            ),
            status: if ratio < 1.0 { Status::Reproduced } else { Status::Differs },
            criterion: "bounce ratio < 1".into(),
            reason: "Table 3's c_sy = 15 kN s/m (75 x Table 2) also damps the 10-DOF's sway on its own".into(),
            preset: c.preset.into(),
        });
    }
    report.notes.push(format!(
        "Runs of {duration} s at 1 ms (RK4), initial roll 1e-4 rad in both models; amplitudes are half the peak-to-peak range over the last 10 periods."
    ));
    report.notes.push(
        "The 3-DOF's bogie input is z0 = A0 cos(w t), as in the paper (`carbody compare --bogie-input wheelset-mean` uses the mean of the two wheelsets instead).".into(),
    );
    Ok(report)
}
