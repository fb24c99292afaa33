//! Named parameter sets of the paper's models (see `docs/PAPER_READING.md`).
//!
//! - `paper`: Table 2 as printed, `k_z = 2.526e5 N/m`, `a = 4.13e4 N/m^2`
//!   (Eq. 7's coefficients read in SI).
//! - `tuned`: `a = 4.13e6 N/m^2` (Eq. 7 read with the amplitude in cm) and
//!   `k_z` solved at run time so that the bounce natural frequency is
//!   exactly twice the lower-centre sway frequency, the 2:1 condition that
//!   the paper's Eqs. 31-39 assume.
//!
//! The 10-DOF vehicle ([`ten_dof`]):
//! - `paper`: Table 3 as printed in SI, with the readings of
//!   `docs/PAPER_READING.md`: `l_b = 1.25 m` the half wheelbase,
//!   `l_c = 9 m` the half distance between the bogie centres,
//!   `c_y = c_sy = 15 kN s/m`, `H1..H5` as printed, and the secondary
//!   vertical `k_z`, `a` (missing from Table 3) from the 3-DOF `paper`
//!   preset.
//! - `tuned`: the `paper` set with the 3-DOF `tuned` preset's `k_z` and
//!   `a`. It is NOT re-tuned to 2:1 of the 10-DOF's own modes: the 10-DOF's
//!   car body bounce and sway frequencies differ from the 3-DOF's (the
//!   primary suspension is in series, the lever is `e = H1 - H3`, not `h`,
//!   and `c_y` differs), so the 3-DOF's 2:1 condition does not carry over.
//!   [`car_body_bounce_and_lower_sway_hz`] gives the ratio it has.

use model_core::analysis::{modal_analysis, ModalAnalysis, ModalOptions, SwayKind};
use model_core::nalgebra::{SMatrix, SVector, SymmetricEigen};
use model_core::{InputSample, Model};

use crate::models::{TenDof, ThreeDof};

/// A preset could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PresetError {
    /// No preset has this name.
    #[error("unknown preset `{name}`; valid: {valid}")]
    Unknown {
        /// The name asked for.
        name: String,
        /// Valid names, comma separated.
        valid: String,
    },
    /// The 2:1 tuning has no solution for these parameters.
    #[error("cannot tune k_z: {reason}")]
    Tuning {
        /// Why the root find failed.
        reason: String,
    },
}

/// Names of the 3-DOF presets.
pub const THREE_DOF_PRESETS: [&str; 2] = ["paper", "tuned"];

/// The undamped natural circular frequencies (rad/s) and mode shapes of
/// a model with a diagonal mass matrix, about the rest state, ascending.
///
/// A small helper for tuning; the full modal analysis lives in
/// `model_core::analysis`.
fn undamped_modes<M>(model: &M) -> Vec<(f64, SVector<f64, 3>)>
where
    M: Model<3, 6, 1>,
{
    let mck = model.linear_mck(&SVector::zeros(), &InputSample::zero());
    let inv_sqrt_m = SMatrix::<f64, 3, 3>::from_diagonal(&mck.M.diagonal().map(|m| 1.0 / m.sqrt()));
    let a = inv_sqrt_m * mck.K * inv_sqrt_m;
    let a = (a + a.transpose()) * 0.5;
    let eig = SymmetricEigen::new(a);
    let mut modes: Vec<(f64, SVector<f64, 3>)> = (0..3)
        .map(|i| {
            let lam = eig.eigenvalues[i];
            let shape = inv_sqrt_m * eig.eigenvectors.column(i);
            (lam.max(0.0).sqrt() * lam.signum(), shape)
        })
        .collect();
    modes.sort_by(|a, b| a.0.total_cmp(&b.0));
    modes
}

/// Bounce and lower-centre sway circular frequencies (rad/s) of a 3-DOF.
///
/// The bounce mode is the one dominated by `z_c`; among the other two,
/// the lower-centre sway is the one whose lateral motion and roll are in
/// phase (sway radius `y / theta > 0`).
pub fn bounce_and_lower_sway(model: &ThreeDof) -> Option<(f64, f64)> {
    let modes = undamped_modes(model);
    let bounce = modes
        .iter()
        .max_by(|a, b| (a.1[0].abs() / a.1.norm()).total_cmp(&(b.1[0].abs() / b.1.norm())))?;
    let lower = modes
        .iter()
        .filter(|m| !std::ptr::eq(*m, bounce))
        .find(|m| m.1[2] != 0.0 && m.1[1] / m.1[2] > 0.0)?;
    Some((bounce.0, lower.0))
}

/// Solves `k_z` so that `w_bounce = 2 w_lower_sway`, by bisection on
/// `ln k_z` over [1e3, 1e9] N/m.
///
/// # Errors
/// [`PresetError::Tuning`] when the condition is not bracketed.
pub fn solve_two_to_one_kz(mut model: ThreeDof) -> Result<f64, PresetError> {
    let mut residual = |kz: f64| -> Result<f64, PresetError> {
        model.params.k_z = kz;
        let (wb, ws) = bounce_and_lower_sway(&model).ok_or_else(|| PresetError::Tuning {
            reason: format!("no bounce or lower-centre sway mode at k_z = {kz} N/m"),
        })?;
        Ok(wb - 2.0 * ws)
    };
    let (mut lo, mut hi) = (1e3f64.ln(), 1e9f64.ln());
    let mut r_lo = residual(lo.exp())?;
    let r_hi = residual(hi.exp())?;
    if r_lo.signum() == r_hi.signum() {
        return Err(PresetError::Tuning {
            reason: format!(
                "w_bounce - 2 w_sway keeps its sign over k_z in [1e3, 1e9] N/m ({r_lo}, {r_hi})"
            ),
        });
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        let r = residual(mid.exp())?;
        if r.signum() == r_lo.signum() {
            lo = mid;
            r_lo = r;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-15 {
            break;
        }
    }
    Ok((0.5 * (lo + hi)).exp())
}

/// The 3-DOF model with a named preset: `default` or `paper` (the
/// declared values, Table 2) or `tuned`.
///
/// # Errors
/// [`PresetError::Unknown`] for an unknown name; [`PresetError::Tuning`]
/// when `tuned` has no solution.
pub fn three_dof(name: &str) -> Result<ThreeDof, PresetError> {
    let mut model = ThreeDof::default();
    match name {
        // The declared values are Table 2's.
        "default" | "paper" => Ok(model),
        "tuned" => {
            model.params.a = 4.13e6;
            model.params.k_z = solve_two_to_one_kz(model)?;
            Ok(model)
        }
        _ => Err(PresetError::Unknown {
            name: name.to_owned(),
            valid: format!("default, {}", THREE_DOF_PRESETS.join(", ")),
        }),
    }
}

/// Re-solves the tuned `k_z` after other parameters changed (for
/// `--set` overrides of a `tuned` model that do not set `k_z` itself).
///
/// # Errors
/// [`PresetError::Tuning`] when the condition has no solution.
pub fn retune(model: &mut ThreeDof) -> Result<(), PresetError> {
    model.params.k_z = solve_two_to_one_kz(*model)?;
    Ok(())
}

/// Names of the 10-DOF presets.
pub const TEN_DOF_PRESETS: [&str; 2] = ["paper", "tuned"];

/// The 10-DOF model with a named preset (see the module docs).
///
/// # Errors
/// [`PresetError::Unknown`] for an unknown name; [`PresetError::Tuning`]
/// when the 3-DOF `tuned` preset, whose `k_z` and `a` `tuned` takes, has
/// no solution.
pub fn ten_dof(name: &str) -> Result<TenDof, PresetError> {
    let mut model = TenDof::default();
    match name {
        // The declared values are Table 3's.
        "default" | "paper" => Ok(model),
        "tuned" => {
            let three = three_dof("tuned")?;
            model.params.k_z = three.params.k_z;
            model.params.a = three.params.a;
            Ok(model)
        }
        _ => Err(PresetError::Unknown {
            name: name.to_owned(),
            valid: format!("default, {}", TEN_DOF_PRESETS.join(", ")),
        }),
    }
}

/// The modal analysis of any model about its rest state (zero state and
/// inputs, the static equilibrium of models whose deflections are
/// measured from it), with the default options.
///
/// # Errors
/// [`PresetError::Tuning`] carrying the analysis error.
pub fn rest_modes<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
) -> Result<ModalAnalysis, PresetError>
where
    M: Model<NQ, NX, NU>,
{
    modal_analysis(
        model,
        &SVector::zeros(),
        &InputSample::zero(),
        &ModalOptions::default(),
    )
    .map_err(|e| PresetError::Tuning {
        reason: format!("modal analysis failed: {e}"),
    })
}

/// The car body bounce and lower-centre sway frequencies (Hz) of a modal
/// analysis of a model with the DOFs `z_c`, `y_c` and `theta_c`.
///
/// Bounce is the mode with the largest kinetic-energy share of `z_c`; the
/// lower-centre sway is, among the modes whose car body sway radius is
/// lower-centre (`y_c / theta_c > 0`), the one with the largest share of
/// `y_c` plus `theta_c`. `None` when the model lacks those DOFs or modes.
pub fn car_body_bounce_and_lower_sway_hz(modal: &ModalAnalysis) -> Option<(f64, f64)> {
    let index = |n: &str| modal.dof_names.iter().position(|d| d == n);
    let (iz, iy, it) = (index("z_c")?, index("y_c")?, index("theta_c")?);
    let bounce = modal
        .modes
        .iter()
        .max_by(|a, b| a.energy_share[iz].total_cmp(&b.energy_share[iz]))?;
    let sway_share = |m: &model_core::analysis::Mode| m.energy_share[iy] + m.energy_share[it];
    let lower = modal
        .modes
        .iter()
        .filter(|m| {
            !std::ptr::eq(*m, bounce)
                && m.sway
                    .as_ref()
                    .is_some_and(|s| s.kind == SwayKind::LowerCentre)
        })
        .max_by(|a, b| sway_share(a).total_cmp(&sway_share(b)))?;
    Some((bounce.frequency_hz, lower.frequency_hz))
}
