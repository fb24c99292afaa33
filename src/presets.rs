//! Named parameter sets of the paper's models (see `docs/PAPER_READING.md`).
//!
//! - `paper`: Table 2 as printed, `k_z = 2.526e5 N/m`, `a = 4.13e4 N/m^2`
//!   (Eq. 7's coefficients read in SI).
//! - `tuned`: `a = 4.13e6 N/m^2` (Eq. 7 read with the amplitude in cm) and
//!   `k_z` solved at run time so that the bounce natural frequency is
//!   exactly twice the lower-centre sway frequency, the 2:1 condition that
//!   the paper's Eqs. 31-39 assume.

use model_core::nalgebra::{SMatrix, SVector, SymmetricEigen};
use model_core::{InputSample, Model};

use crate::models::ThreeDof;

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

/// The 3-DOF model with a named preset.
///
/// # Errors
/// [`PresetError::Unknown`] for an unknown name; [`PresetError::Tuning`]
/// when `tuned` has no solution.
pub fn three_dof(name: &str) -> Result<ThreeDof, PresetError> {
    let mut model = ThreeDof::default();
    match name {
        "paper" => Ok(model),
        "tuned" => {
            model.params.a = 4.13e6;
            model.params.k_z = solve_two_to_one_kz(model)?;
            Ok(model)
        }
        _ => Err(PresetError::Unknown {
            name: name.to_owned(),
            valid: THREE_DOF_PRESETS.join(", "),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tuned_meets_two_to_one() {
        let m = three_dof("tuned").expect("tunes");
        let (wb, ws) = bounce_and_lower_sway(&m).expect("modes");
        assert!((wb / ws - 2.0).abs() < 1e-10, "{wb} {ws}");
        // Bounce is uncoupled in the linear model: w_b^2 = 4 k_z / M_c.
        let wb_closed = (4.0 * m.params.k_z / m.params.m_c).sqrt();
        assert!((wb - wb_closed).abs() < 1e-9 * wb_closed);
    }

    #[test]
    fn unknown_preset_is_an_error() {
        let e = three_dof("tunde").expect_err("unknown");
        assert!(e.to_string().contains("paper, tuned"), "{e}");
    }
}
