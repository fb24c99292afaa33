//! The coefficients of the multiple-scales analysis of a [`ThreeDof`], the sway mode of a model, and the seeded and equilibrium states the runs start from.

use super::*;

/// The parameters of the multiple-scales analysis of a [`ThreeDof`]: the
/// same quantities, the same SI units (Eq. 13), as model-core's
/// deprecated car body.
#[deprecated(
    since = "0.1.0",
    note = "use `CarBodyParams::from(&params)` (`carbody::sway::CarBodyParams`) instead"
)]
#[allow(deprecated)]
pub fn car_body_params(p: &ThreeDofParams) -> model_core::analysis::CarBodyParams {
    CarBodyParams::from(p).deprecated_form()
}

/// A sway mode of a linearized model about its rest state, with the car
/// body bounce frequency beside it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SwayMode {
    /// Lower-centre (`rho > 0`) or upper-centre (`rho < 0`) sway.
    pub kind: SwayKind,
    /// Sway radius `rho = y_c / theta_c` of the undamped mode shape (m/rad).
    pub rho_m: f64,
    /// Undamped natural frequency of the sway mode (Hz).
    pub frequency_hz: f64,
    /// Undamped natural frequency of the bounce mode (Hz).
    pub bounce_frequency_hz: f64,
}

impl SwayMode {
    /// The shape for [`CarBodyParams::mms_coefficients`].
    pub fn shape(&self) -> SwayShape {
        SwayShape {
            kind: self.kind,
            rho_m: self.rho_m,
        }
    }

    /// `2 f_sway` (Hz): the excitation frequency of the principal
    /// parametric resonance of this sway.
    pub fn resonance_hz(&self) -> f64 {
        2.0 * self.frequency_hz
    }
}

/// The sway mode of `kind` from the modal analysis of `model` (any model
/// with the car body DOFs `z_c`, `y_c` and `theta_c`) about its rest
/// state (the static equilibrium: deflections are measured from it).
///
/// Bounce is the mode with the largest kinetic-energy share of `z_c`;
/// among the other modes whose car body sway radius `y_c / theta_c` has
/// the sign of `kind`, the one with the largest share of `y_c` plus
/// `theta_c`.
///
/// # Errors
/// [`SwayError::Analysis`] when the modal analysis fails,
/// [`SwayError::NoSwayMode`] when no mode of that kind exists.
pub fn sway_mode<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    kind: SwayKind,
) -> Result<SwayMode, SwayError>
where
    M: Model<NQ, NX, NU>,
{
    let modal = modal_analysis(
        model,
        &model.rest_state(),
        &InputSample::zero(),
        &ModalOptions::default(),
    )?;
    let missing = |detail: &str| SwayError::NoSwayMode {
        kind: kind_name(kind),
        detail: detail.to_owned(),
    };
    let roles = roles_of::<M, NQ, NX, NU>();
    let (Some(iz), Some(iy), Some(it)) = (roles.bounce, roles.lateral, roles.roll) else {
        return Err(missing(
            ": the model declares no bounce, lateral and roll roles (`roles { bounce: .., lateral: .., roll: .. }`)",
        ));
    };
    let bounce = modal
        .modes
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.energy_share[iz].total_cmp(&b.1.energy_share[iz]))
        .ok_or_else(|| missing(": no modes"))?;
    let share = |m: &model_core::analysis::Mode| m.energy_share[iy] + m.energy_share[it];
    let sway = modal
        .modes
        .iter()
        .enumerate()
        .filter(|(i, m)| *i != bounce.0 && m.sway.as_ref().is_some_and(|s| s.kind == kind))
        .max_by(|a, b| share(a.1).total_cmp(&share(b.1)))
        .ok_or_else(|| missing(""))?;
    let rho_m = sway
        .1
        .sway
        .as_ref()
        .map(|s| s.rho_m)
        .ok_or_else(|| missing(""))?;
    Ok(SwayMode {
        kind,
        rho_m,
        frequency_hz: sway.1.frequency_hz,
        bounce_frequency_hz: bounce.1.frequency_hz,
    })
}

/// The roles of a model's DOFs, as its declaration gives them
/// (`roles { .. }`); none for a model that declares none.
pub fn roles_of<M, const NQ: usize, const NX: usize, const NU: usize>() -> Roles
where
    M: Model<NQ, NX, NU>,
{
    M::ROLES
}

/// The coefficients of Eq. 16 for `model` and its sway mode `sway`
/// ([`CarBodyParams::mms_coefficients`]).
///
/// # Errors
/// Those of [`CarBodyParams::mms_coefficients`] (e.g. a projected sway
/// stiffness that is not positive under the literal projection).
pub fn mms_coefficients(
    model: &ThreeDof,
    sway: &SwayMode,
    projection: Projection,
) -> Result<MmsCoefficients, SwayError> {
    Ok(CarBodyParams::from(&model.params).mms_coefficients(sway.shape(), projection)?)
}

/// The rest state with a sway of roll `roll` (rad) along the mode shape:
/// `theta_c = roll`, `y_c = rho roll`, rates zero.
pub fn seeded_state(sway: &SwayMode, roll: f64) -> SVector<f64, 6> {
    let mut x = SVector::zeros();
    x[THETA_C] = roll;
    x[Y_C] = sway.rho_m * roll;
    x
}

/// [`seeded_state`] for any model with the car body DOFs `y_c` and
/// `theta_c`: its rest state with `theta_c = roll` (rad) and
/// `y_c = rho roll`, the other coordinates and rates at rest.
///
/// # Errors
/// [`SwayError::NoSwayMode`] when the model lacks `y_c` or `theta_c`.
pub fn seeded_rest_state<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    sway: &SwayMode,
    roll: f64,
) -> Result<SVector<f64, NX>, SwayError>
where
    M: Model<NQ, NX, NU>,
{
    let Some((iy, it)) = roles_of::<M, NQ, NX, NU>().sway_pair() else {
        return Err(SwayError::NoSwayMode {
            kind: kind_name(sway.kind),
            detail: ": the model declares no lateral and roll roles".into(),
        });
    };
    let mut x = model.rest_state();
    x[it] = roll;
    x[iy] = sway.rho_m * roll;
    Ok(x)
}

/// The static equilibrium of `model` at zero input, searched from the
/// model's rest state ([`Model::rest_state`]: the zero state, with the
/// internal states of stateful elements such as the thermodynamic air
/// spring's gas masses and pressures at their rest values, where a zero
/// would be unphysical): the state about which the modal,
/// frequency-response and Floquet analyses linearise or start.
///
/// # Errors
/// [`AnalysisError`] when the static equilibrium is not found.
pub fn zero_input_equilibrium<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
) -> Result<SVector<f64, NX>, AnalysisError>
where
    M: Model<NQ, NX, NU>,
{
    // From the rest state, not from zeros: a stateful element's internal
    // states (an air spring's gas mass and temperature) are not zero at
    // rest, and its rates are not finite there.
    let eq = static_equilibrium(
        model,
        &SVector::zeros(),
        &model.rest_state(),
        &EquilibriumOptions::default(),
    )?;
    Ok(eq.x)
}

/// The static equilibrium of `model` at zero input with `theta_c` (when
/// the model has a car body roll DOF) raised by `roll` (rad): the initial
/// guess of the Floquet analyses. `theta_c = y_c = 0` is invariant; the
/// roll lets a guess off it show a sway that grows.
///
/// # Errors
/// [`SwayError::Analysis`] when the static equilibrium is not found.
pub fn rolled_equilibrium<M, const NQ: usize, const NX: usize, const NU: usize>(
    model: &M,
    roll: f64,
) -> Result<SVector<f64, NX>, SwayError>
where
    M: Model<NQ, NX, NU>,
{
    let mut x = zero_input_equilibrium(model)?;
    if let Some(i) = roles_of::<M, NQ, NX, NU>().roll {
        x[i] += roll;
    }
    Ok(x)
}
