//! Static equilibrium and linearization of a [`Model`].

use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use serde::Serialize;

use super::{non_negative, AnalysisError};
use crate::model::{InputSample, LinearMck, Model};

/// Settings of the Newton iteration of [`static_equilibrium`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EquilibriumOptions {
    /// Maximum Newton iterations (default 50).
    pub max_iterations: usize,
    /// Converged when the max-norm of the residual (accelerations in
    /// m/s^2 or rad/s^2, and the rates of the internal states) is at most
    /// this (default `1e-10`).
    pub residual_tolerance: f64,
    /// Also converged when a full Newton step is at most
    /// `step_tolerance * (1 + |x|)` in max-norm: the residual is then at
    /// the level of rounding (default `1e-13`).
    pub step_tolerance: f64,
}

impl Default for EquilibriumOptions {
    fn default() -> Self {
        Self {
            max_iterations: 50,
            residual_tolerance: 1e-10,
            step_tolerance: 1e-13,
        }
    }
}

impl EquilibriumOptions {
    /// Sets [`Self::max_iterations`].
    #[must_use]
    pub fn max_iterations(mut self, n: usize) -> Self {
        self.max_iterations = n;
        self
    }

    /// Sets [`Self::residual_tolerance`].
    #[must_use]
    pub fn residual_tolerance(mut self, tol: f64) -> Self {
        self.residual_tolerance = tol;
        self
    }

    /// Sets [`Self::step_tolerance`].
    #[must_use]
    pub fn step_tolerance(mut self, tol: f64) -> Self {
        self.step_tolerance = tol;
        self
    }

    fn validate(&self) -> Result<(), AnalysisError> {
        for (name, value) in [
            ("residual_tolerance", self.residual_tolerance),
            ("step_tolerance", self.step_tolerance),
        ] {
            non_negative(name, value)?;
        }
        Ok(())
    }
}

/// A static equilibrium found by [`static_equilibrium`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Equilibrium<const NX: usize> {
    /// The equilibrium state: `q`, `q' = 0`, and the internal states.
    pub x: SVector<f64, NX>,
    /// Newton iterations used.
    pub iterations: usize,
    /// Max-norm of `rhs(x)` at the result (m/s^2, rad/s^2, internal rates).
    pub residual: f64,
}

/// The static equilibrium of `model` under the constant inputs `inputs`
/// (their rates zero), by Newton's method with a backtracking line search
/// on the max-norm of the residual (Dennis & Schnabel, *Numerical Methods
/// for Unconstrained Optimization and Nonlinear Equations*, 1996, Sec. 6.3).
///
/// The unknowns are the whole state `x = [q, q', s]`; the equations are
/// `q' = 0` and the second half of `rhs(x) = 0` (the accelerations and,
/// when `NX > 2 NQ`, the rates of the internal states). Their Jacobian is
/// the rows `NQ..NX` of [`Model::jacobian`] below an identity block for
/// `q'`. `guess` starts the iteration (its `q'` part is ignored).
///
/// # Errors
/// [`AnalysisError::EquilibriumNotConverged`] when the residual does not
/// reach the tolerance within the iterations or the line search cannot
/// decrease it (no equilibrium near the guess);
/// [`AnalysisError::SingularMatrix`] when the Newton matrix is singular
/// (a neutrally stable direction, e.g. a free rigid-body mode);
/// [`AnalysisError::NonFinite`] for a non-finite guess or residual;
/// [`AnalysisError::InvalidSetting`] for a negative or NaN tolerance.
pub fn static_equilibrium<Mo, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    inputs: &SVector<f64, NU>,
    guess: &SVector<f64, NX>,
    options: &EquilibriumOptions,
) -> Result<Equilibrium<NX>, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
{
    options.validate()?;
    let u = InputSample::new(*inputs, SVector::zeros());
    let mut x = *guess;
    for i in NQ..(2 * NQ).min(NX) {
        x[i] = 0.0;
    }
    if x.iter().any(|v| !v.is_finite()) {
        return Err(AnalysisError::NonFinite {
            context: "equilibrium guess",
        });
    }
    let residual_of = |x: &SVector<f64, NX>| -> Result<DVector<f64>, AnalysisError> {
        let f = model.rhs(x, &u);
        let mut r = DVector::zeros(NX);
        // Rows 0..NQ of the system are `q' = 0`; rows NQ.. are the
        // accelerations and internal rates of `rhs`.
        for i in 0..NX {
            r[i] = if i < NQ { x[NQ + i] } else { f[i] };
        }
        if r.iter().all(|v| v.is_finite()) {
            Ok(r)
        } else {
            Err(AnalysisError::NonFinite {
                context: "equilibrium residual",
            })
        }
    };
    let mut r = residual_of(&x)?;
    let mut norm = r.amax();
    for iteration in 0..options.max_iterations {
        if norm <= options.residual_tolerance {
            return Ok(Equilibrium {
                x,
                iterations: iteration,
                residual: norm,
            });
        }
        let j = model.jacobian(&x, &u);
        let mut newton = DMatrix::zeros(NX, NX);
        for i in 0..NQ {
            newton[(i, NQ + i)] = 1.0;
        }
        for i in NQ..NX {
            for k in 0..NX {
                newton[(i, k)] = j[(i, k)];
            }
        }
        if newton.iter().any(|v| !v.is_finite()) {
            return Err(AnalysisError::NonFinite {
                context: "equilibrium jacobian",
            });
        }
        let step = crate::dense::solve_vector(newton, &(-&r))
            .filter(|s| s.iter().all(|v| v.is_finite()))
            .ok_or(AnalysisError::SingularMatrix {
                context: "static equilibrium",
            })?;
        let step = SVector::<f64, NX>::from_iterator(step.iter().copied());
        // Backtracking: halve the step until the residual decreases
        // (Armijo condition on the max-norm with slope 1e-4).
        let mut alpha = 1.0;
        let mut accepted = None;
        for _ in 0..40 {
            let trial = x + step * alpha;
            if let Ok(rt) = residual_of(&trial) {
                let nt = rt.amax();
                if nt <= (1.0 - 1e-4 * alpha) * norm {
                    accepted = Some((trial, rt, nt));
                    break;
                }
            }
            alpha *= 0.5;
        }
        let Some((trial, rt, nt)) = accepted else {
            return Err(AnalysisError::EquilibriumNotConverged {
                iterations: iteration + 1,
                residual: norm,
                tolerance: options.residual_tolerance,
            });
        };
        let full_step_small =
            alpha == 1.0 && step.amax() <= options.step_tolerance * (1.0 + trial.amax());
        x = trial;
        r = rt;
        norm = nt;
        if full_step_small {
            return Ok(Equilibrium {
                x,
                iterations: iteration + 1,
                residual: norm,
            });
        }
    }
    if norm <= options.residual_tolerance {
        return Ok(Equilibrium {
            x,
            iterations: options.max_iterations,
            residual: norm,
        });
    }
    Err(AnalysisError::EquilibriumNotConverged {
        iterations: options.max_iterations,
        residual: norm,
        tolerance: options.residual_tolerance,
    })
}

/// State-space matrices of `x' = A dx + B du + B_rate du'` about a point.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StateSpace<const NX: usize, const NU: usize> {
    /// `A = d rhs / d x` (1/s, 1/s^2 and mixed, by state component).
    pub A: SMatrix<f64, NX, NX>,
    /// `B = d rhs / d u`.
    pub B: SMatrix<f64, NX, NU>,
    /// `B_rate = d rhs / d u'`.
    pub B_rate: SMatrix<f64, NX, NU>,
}

/// The state-space matrices at `(x, u)` from the model's analytic
/// Jacobians ([`Model::jacobian`], [`Model::input_jacobian`]).
///
/// # Errors
/// [`AnalysisError::NonFinite`] when a Jacobian entry is NaN or infinite.
#[allow(non_snake_case)]
pub fn state_space<Mo, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    x: &SVector<f64, NX>,
    u: &InputSample<NU>,
) -> Result<StateSpace<NX, NU>, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
{
    let A = model.jacobian(x, u);
    let ij = model.input_jacobian(x, u);
    if A.iter()
        .chain(ij.value.iter())
        .chain(ij.rate.iter())
        .any(|v| !v.is_finite())
    {
        return Err(AnalysisError::NonFinite {
            context: "state-space matrices",
        });
    }
    Ok(StateSpace {
        A,
        B: ij.value,
        B_rate: ij.rate,
    })
}

/// The second-order matrices `M q'' + C q' + K q = ...` at `(x, u)` from
/// [`Model::linear_mck`] (`K = -dQ/dq`, `C = -dQ/dq'`; SI units: kg,
/// N s/m, N/m and their rotational counterparts).
///
/// # Errors
/// [`AnalysisError::NonFinite`] when an entry is NaN or infinite.
pub fn second_order<Mo, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    x: &SVector<f64, NX>,
    u: &InputSample<NU>,
) -> Result<LinearMck<NQ>, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
{
    let mck = model.linear_mck(x, u);
    if mck
        .M
        .iter()
        .chain(mck.C.iter())
        .chain(mck.K.iter())
        .any(|v| !v.is_finite())
    {
        return Err(AnalysisError::NonFinite {
            context: "second-order matrices",
        });
    }
    Ok(mck)
}

/// The linearization of a model about one point: both the first-order
/// state-space form and the second-order `M, C, K` form.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Linearization<const NQ: usize, const NX: usize, const NU: usize> {
    /// The state linearized about.
    pub x: SVector<f64, NX>,
    /// Input values at the point.
    pub u: SVector<f64, NU>,
    /// Input rates at the point.
    pub u_rate: SVector<f64, NU>,
    /// State-space matrices.
    pub state_space: StateSpace<NX, NU>,
    /// Mass matrix (kg, kg m^2).
    pub M: SMatrix<f64, NQ, NQ>,
    /// Damping matrix `-dQ/dq'`.
    pub C: SMatrix<f64, NQ, NQ>,
    /// Stiffness matrix `-dQ/dq`.
    pub K: SMatrix<f64, NQ, NQ>,
}

impl<const NQ: usize, const NX: usize, const NU: usize> Linearization<NQ, NX, NU> {
    /// The second-order matrices as a [`LinearMck`].
    pub fn mck(&self) -> LinearMck<NQ> {
        LinearMck {
            M: self.M,
            C: self.C,
            K: self.K,
        }
    }
}

/// [`state_space`] and [`second_order`] together at `(x, u)`.
///
/// # Errors
/// [`AnalysisError::NonFinite`] when a matrix entry is NaN or infinite.
pub fn linearize<Mo, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    x: &SVector<f64, NX>,
    u: &InputSample<NU>,
) -> Result<Linearization<NQ, NX, NU>, AnalysisError>
where
    Mo: Model<NQ, NX, NU>,
{
    let state_space = state_space(model, x, u)?;
    let mck = second_order(model, x, u)?;
    Ok(Linearization {
        x: *x,
        u: u.value,
        u_rate: u.rate,
        state_space,
        M: mck.M,
        C: mck.C,
        K: mck.K,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::test_models::{Chain2, Maxwell, NoEquilibrium, ThreeDof};

    #[test]
    fn equilibrium_with_internal_state_and_cubic_spring() {
        // m q'' = F - k1 q - a q^3 - k2 (q - s), c s' = k2 (q - s):
        // at rest s = q and k1 q + a q^3 = F; with k1 = 1, a = 4, F = 1
        // the root is q = 0.5.
        let model = Maxwell::default();
        let eq = static_equilibrium(
            &model,
            &SVector::from([1.0]),
            &SVector::from([3.0, 7.0, -2.0]),
            &EquilibriumOptions::default(),
        );
        let eq = match eq {
            Ok(eq) => eq,
            Err(e) => panic!("{e}"),
        };
        assert!((eq.x[0] - 0.5).abs() < 1e-12, "{:?}", eq.x);
        assert_eq!(eq.x[1], 0.0);
        assert!((eq.x[2] - 0.5).abs() < 1e-12, "{:?}", eq.x);
        assert!(eq.residual <= 1e-10);
        assert!(eq.iterations > 1 && eq.iterations < 30);
    }

    #[test]
    fn equilibrium_of_linear_model_in_one_step() {
        let model = ThreeDof::paper();
        let z0 = 0.01;
        let eq = static_equilibrium(
            &model,
            &SVector::from([z0]),
            &SVector::zeros(),
            &EquilibriumOptions::default(),
        )
        .map_err(|e| e.to_string());
        assert_eq!(eq.as_ref().map(|e| e.iterations), Ok(1));
        let x = eq.map(|e| e.x).unwrap_or_default();
        assert!((x[0] - z0).abs() < 1e-15);
        assert!(x[1].abs() < 1e-15 && x[2].abs() < 1e-15);
    }

    #[test]
    fn no_equilibrium_is_a_typed_error() {
        let model = NoEquilibrium;
        let r = static_equilibrium(
            &model,
            &SVector::<f64, 0>::zeros(),
            &SVector::from([0.3, 0.0]),
            &EquilibriumOptions::default(),
        );
        assert!(
            matches!(r, Err(AnalysisError::EquilibriumNotConverged { residual, .. }) if residual > 0.4),
            "{r:?}"
        );
    }

    #[test]
    fn invalid_tolerance_is_rejected() {
        let r = static_equilibrium(
            &Chain2::default(),
            &SVector::<f64, 0>::zeros(),
            &SVector::zeros(),
            &EquilibriumOptions::default().residual_tolerance(f64::NAN),
        );
        assert!(matches!(
            r,
            Err(AnalysisError::InvalidSetting {
                name: "residual_tolerance",
                ..
            })
        ));
    }

    #[test]
    fn linearization_matches_finite_differences_and_mck() {
        let model = ThreeDof::paper();
        let x = SVector::from([0.01, -0.002, 0.003, 0.1, 0.05, -0.02]);
        let u = InputSample::new(SVector::from([0.004]), SVector::from([-0.03]));
        let lin = match linearize(&model, &x, &u) {
            Ok(l) => l,
            Err(e) => panic!("{e}"),
        };
        let e = 1e-6;
        for k in 0..6 {
            let mut xp = x;
            let mut xm = x;
            xp[k] += e;
            xm[k] -= e;
            let fd = (model.rhs(&xp, &u) - model.rhs(&xm, &u)) / (2.0 * e);
            for i in 0..6 {
                let a = lin.state_space.A[(i, k)];
                assert!((a - fd[i]).abs() <= 1e-6 * (1.0 + a.abs()), "A[{i},{k}]");
            }
        }
        let mut up = u;
        up.value[0] += e;
        let fd = (model.rhs(&x, &up) - model.rhs(&x, &u)) / e;
        for i in 0..6 {
            assert!((lin.state_space.B[(i, 0)] - fd[i]).abs() < 1e-4);
        }
        // The acceleration rows of A are -M^-1 K and -M^-1 C.
        let minv = lin.M.try_inverse().unwrap_or_default();
        let mk = -minv * lin.K;
        let mc = -minv * lin.C;
        for i in 0..3 {
            for k in 0..3 {
                assert!((lin.state_space.A[(3 + i, k)] - mk[(i, k)]).abs() < 1e-9);
                assert!((lin.state_space.A[(3 + i, 3 + k)] - mc[(i, k)]).abs() < 1e-9);
            }
        }
        assert_eq!(lin.mck().K, lin.K);
    }
}
