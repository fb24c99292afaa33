//! Modal tables of the paper's models and the 2:1 condition of Eq. 31.

use model_core::analysis::{modal_analysis, ModalAnalysis, ModalOptions, SwayKind};
use model_core::number::{shortest, Shortest};
use model_core::{InputSample, Model};

use super::{sig, Claim, Context, ReproduceError, SectionReport, Status};
use crate::presets;

const SECTION: &str = "modes";

/// The modes of `model` about its rest state, as an analysis and a CSV
/// table (`mode,label,frequency_hz,damped_frequency_hz,damping_ratio,
/// dominant_dof,sway_radius_m`).
///
/// # Errors
/// [`ReproduceError::Analysis`] when the modal analysis fails.
pub fn mode_table<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
) -> Result<(ModalAnalysis, String), ReproduceError>
where
    M: Model<NQ, NX, NU>,
{
    let x = model.rest_state();
    let a = modal_analysis(model, &x, &InputSample::zero(), &ModalOptions::default())
        .map_err(|e| ReproduceError::analysis(SECTION, e))?;
    let mut csv = String::from(
        "mode,label,frequency_hz,damped_frequency_hz,damping_ratio,dominant_dof,sway_radius_m\n",
    );
    for (k, m) in a.modes.iter().enumerate() {
        let rho = m
            .sway
            .as_ref()
            .map(|s| shortest(s.rho_m))
            .unwrap_or_default();
        csv.push_str(&format!(
            "{},{},{},{},{},{},{}\n",
            k + 1,
            m.label,
            Shortest(m.frequency_hz),
            Shortest(m.damped_frequency_hz),
            Shortest(m.damping_ratio),
            m.dominant_dof,
            rho
        ));
    }
    Ok((a, csv))
}

/// Bounce frequency and lower-centre sway frequency and radius of a
/// car-body modal analysis.
fn bounce_and_sway(a: &ModalAnalysis) -> Option<(f64, f64, f64)> {
    let bounce = a.modes.iter().find(|m| m.dominant_dof == "z_c")?;
    let sway = a
        .modes
        .iter()
        .find(|m| matches!(&m.sway, Some(s) if s.kind == SwayKind::LowerCentre))?;
    let rho = sway.sway.as_ref().map(|s| s.rho_m)?;
    Some((bounce.frequency_hz, sway.frequency_hz, rho))
}

/// The section: modal tables of the 3-DOF (`paper`, `tuned`) and the
/// claims on the 2:1 condition and the sway centres.
///
/// # Errors
/// [`ReproduceError`] from the analyses or the writes.
pub fn run(ctx: &Context) -> Result<SectionReport, ReproduceError> {
    let mut report = SectionReport::new(SECTION);
    for preset in presets::THREE_DOF_PRESETS {
        let model = presets::three_dof(preset).map_err(|e| ReproduceError::analysis(SECTION, e))?;
        let (a, csv) = mode_table(&model)?;
        ctx.write(
            &mut report,
            &format!("modes_three_dof_{preset}.csv"),
            csv.as_bytes(),
        )?;
        let Some((fb, fs, rho)) = bounce_and_sway(&a) else {
            return Err(ReproduceError::analysis(
                SECTION,
                format!("no bounce or lower-centre sway mode in the 3-DOF `{preset}` preset"),
            ));
        };
        let ratio = fb / fs;
        let two_to_one = (ratio - 2.0).abs() < 0.02;
        report.claims.push(Claim {
            id: format!("two_to_one_{preset}"),
            claim: "bounce natural frequency twice the lower-centre sway frequency (Eq. 31, the condition of Secs. 3-4)".into(),
            paper: "w1 = 2 w2".into(),
            computed: format!(
                "bounce {} Hz, lower-centre sway {} Hz, ratio {}",
                sig(fb, 4),
                sig(fs, 4),
                sig(ratio, 4)
            ),
            status: if two_to_one { Status::Reproduced } else { Status::Differs },
            criterion: "|ratio - 2| < 0.02".into(),
            reason: if preset == "tuned" {
                "k_z solved at run time for the 2:1 condition".into()
            } else if two_to_one {
                String::new()
            } else {
                "Table 2 with Eq. 7's a0 = 0.2526 MN/m as k_z does not meet the 2:1 condition the paper's analysis assumes".into()
            },
            preset: preset.into(),
        });
        let upper = a
            .modes
            .iter()
            .find_map(|m| m.sway.as_ref().filter(|s| s.kind == SwayKind::UpperCentre));
        report.claims.push(Claim {
            id: format!("sway_centres_{preset}"),
            claim: "lateral and roll in phase: lower-centre sway; out of phase: upper-centre sway (Sec. 3)".into(),
            paper: "two sway modes, radii R1 (below the CG) and R2 (above)".into(),
            computed: format!(
                "R1 = {} m at {} Hz; R2 = {}",
                sig(rho, 3),
                sig(fs, 4),
                upper
                    .map(|s| format!("{} m", sig(s.radius_m, 3)))
                    .unwrap_or_else(|| "none".into())
            ),
            status: if rho > 0.0 && upper.is_some() { Status::Reproduced } else { Status::Differs },
            criterion: "rho = y/theta > 0 for one mode and < 0 for the other".into(),
            reason: "the paper gives no value of R1 or R2".into(),
            preset: preset.into(),
        });
        report.notes.push(format!(
            "3-DOF `{preset}`: {}",
            a.modes
                .iter()
                .map(|m| format!(
                    "{} {} Hz (zeta {})",
                    m.label,
                    sig(m.frequency_hz, 4),
                    sig(m.damping_ratio, 2)
                ))
                .collect::<Vec<_>>()
                .join("; ")
        ));
    }
    Ok(report)
}
