//! Linear first integrals of a model: the vectors `w` with
//! `w^T f(x, u, u') = 0` for every state and input, so that `w^T x` is
//! conserved by the flow whatever the excitation.
//!
//! The gas that the orifice of an air spring exchanges between bag and
//! reservoir conserves the spring's total gas mass `m_b + m_f`: `w` is 1
//! on the two masses and 0 elsewhere. Each such `w` is a left eigenvector
//! of every monodromy matrix with eigenvalue 1 (`w^T X' = w^T J X = 0`),
//! so the shooting Jacobian `X(T) - I` is singular and a multiplier of
//! modulus 1 is always present. [`crate::analysis::floquet()`] uses the
//! invariants found here to shoot on the level set `w^T x = w^T x_guess`
//! and to judge stability on the invariant subspace `{w^T dx = 0}`.
//!
//! # Detection
//! A linear first integral satisfies `w^T A(x) = 0`, `w^T B(x) = 0` and
//! `w^T B_rate(x) = 0` at every state (`A = d f / d x`, `B = d f / d u`,
//! `B_rate = d f / d u'`) and `w^T f(x) = 0`. [`LinearInvariants::detect`]
//! takes
//!
//! 1. the left singular vectors of `A(x_ref)` whose singular values are at
//!    most [`INVARIANT_TOLERANCE`] times the largest (Golub & Van Loan,
//!    *Matrix Computations*, 4th ed., Sec. 2.4.2: the left null space is
//!    spanned by the columns of `U` of the zero singular values);
//! 2. of their span, the subspace on which, after each block is divided by
//!    its largest singular value, `[A(x_ref), A(x_2), B, B_rate, f]` at
//!    `x_ref` and at a second state `x_2` vanish to the same relative
//!    tolerance (the left singular vectors of the projected blocks, by a
//!    second SVD). `x_2` moves every component of `x_ref` by 1 % of its
//!    magnitude (or by `1e-4` where it is below `1e-2`), with a fixed
//!    pattern of signs and sizes between 0.5 and 1.
//!
//! Step 2 keeps an accidental singularity from being taken for an
//! invariant: a hardening spring without linear stiffness has a singular
//! `A` at rest but not at `x_2`; an integrator of an input `s' = u` has
//! `w^T A = 0` everywhere but `w^T B != 0`.
//!
//! The basis returned is orthonormal and as sparse as the span allows
//! (from its reduced row echelon form), each vector signed so that its
//! largest component is positive.

use nalgebra::{DMatrix, DVector, SMatrix, SVector, SymmetricEigen};
use serde::Serialize;

use super::to_dynamic;
use crate::model::{InputSample, Model};

/// The relative tolerance of [`LinearInvariants::detect`]: a singular value
/// of `A` at most `1e-10` times the largest one counts as zero, and so does
/// `|w^T Y|` at most `1e-10` times the largest singular value of each
/// verified block `Y`. The orifice flow of an air spring enters the rates
/// of the two masses with opposite signs, exactly; rounding leaves
/// `|w^T A|` near `1e-16` of `|A|`, a dissipative direction of an
/// ordinary model is many orders above `1e-10`.
pub const INVARIANT_TOLERANCE: f64 = 1e-10;

/// Relative size of the move from the reference state to the second
/// state of the check.
const PERTURBATION: f64 = 1e-2;
/// Below this magnitude a component is moved by `PERTURBATION` times it.
const PERTURBATION_FLOOR: f64 = 1e-2;

/// An orthonormal basis of a model's linear first integrals (see the
/// module docs); empty for a model without any.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinearInvariants<const NX: usize> {
    vectors: Vec<SVector<f64, NX>>,
}

impl<const NX: usize> Default for LinearInvariants<NX> {
    fn default() -> Self {
        Self::none()
    }
}

impl<const NX: usize> LinearInvariants<NX> {
    /// No invariants.
    pub fn none() -> Self {
        Self {
            vectors: Vec::new(),
        }
    }

    /// The invariants of `model` detected at the state `x` (typically the
    /// equilibrium) with the inputs `u` (see the module docs). Empty when
    /// the model has none, or when a Jacobian or right-hand side is not
    /// finite at `x` or at the second state of the check (nothing can be
    /// verified there).
    pub fn detect<Mo, const NQ: usize, const NU: usize>(
        model: &Mo,
        x: &SVector<f64, NX>,
        u: &InputSample<NU>,
    ) -> Self
    where
        Mo: Model<NQ, NX, NU>,
    {
        detect(model, x, u).unwrap_or_else(Self::none)
    }

    /// An orthonormal set of invariant vectors `w` (kept as given, up to
    /// sign: each one's largest component made positive); vectors that
    /// are not finite, or not orthonormal to `1e-12`, are refused with
    /// `None`.
    pub fn from_orthonormal(vectors: Vec<SVector<f64, NX>>) -> Option<Self> {
        for (i, a) in vectors.iter().enumerate() {
            if a.iter().any(|v| !v.is_finite()) {
                return None;
            }
            for (j, b) in vectors.iter().enumerate() {
                let expected = if i == j { 1.0 } else { 0.0 };
                if (a.dot(b) - expected).abs() > 1e-12 {
                    return None;
                }
            }
        }
        Some(Self {
            vectors: vectors.into_iter().map(signed).collect(),
        })
    }

    /// The orthonormal invariant vectors `w`.
    pub fn vectors(&self) -> &[SVector<f64, NX>] {
        &self.vectors
    }

    /// The number of independent invariants.
    pub fn len(&self) -> usize {
        self.vectors.len()
    }

    /// True for a model without linear invariants.
    pub fn is_empty(&self) -> bool {
        self.vectors.is_empty()
    }

    /// The conserved values `w^T x`, one per invariant, in state units.
    pub fn values(&self, x: &SVector<f64, NX>) -> Vec<f64> {
        self.vectors.iter().map(|w| w.dot(x)).collect()
    }

    /// The invariant vectors as the columns of an `NX x r` matrix `W`.
    pub fn matrix(&self) -> DMatrix<f64> {
        DMatrix::from_fn(NX, self.len(), |i, j| self.vectors[j][i])
    }

    /// An orthonormal basis `Q` (`NX x (NX - r)`) of the invariant
    /// subspace `{dx : w^T dx = 0}`: the eigenvectors of the projector
    /// `I - W W^T` of eigenvalue 1.
    pub fn complement(&self) -> DMatrix<f64> {
        complement_of(&self.matrix())
    }

    /// `Q^T M Q`: a monodromy matrix `M` restricted to the invariant
    /// subspace, which it maps into itself (`W^T M = W^T`). Its
    /// eigenvalues are the multipliers that decide stability.
    pub fn restrict(&self, m: &SMatrix<f64, NX, NX>) -> DMatrix<f64> {
        restricted(&self.complement(), &to_dynamic(m))
    }
}

// The dense linear algebra below is not generic: it is compiled once,
// here, rather than once per model in every crate that names one.

/// The orthonormal basis `Q` of `{dx : W^T dx = 0}` for the orthonormal
/// columns `W` (`nx x r`).
fn complement_of(w: &DMatrix<f64>) -> DMatrix<f64> {
    let nx = w.nrows();
    let projector = DMatrix::<f64>::identity(nx, nx) - w * w.transpose();
    let eigen = SymmetricEigen::new(projector);
    let columns: Vec<usize> = (0..nx).filter(|&i| eigen.eigenvalues[i] > 0.5).collect();
    DMatrix::from_fn(nx, columns.len(), |i, j| {
        eigen.eigenvectors[(i, columns[j])]
    })
}

/// `Q^T M Q`.
pub(crate) fn restricted(q: &DMatrix<f64>, m: &DMatrix<f64>) -> DMatrix<f64> {
    q.transpose() * m * q
}

/// `w` with its largest-magnitude component positive.
fn signed<const NX: usize>(mut w: SVector<f64, NX>) -> SVector<f64, NX> {
    make_largest_positive(w.as_mut_slice());
    w
}

/// Negates `w` when its largest-magnitude component is negative.
fn make_largest_positive(w: &mut [f64]) {
    let largest = w
        .iter()
        .copied()
        .fold(0.0f64, |a, v| if v.abs() > a.abs() { v } else { a });
    if largest < 0.0 {
        for v in w.iter_mut() {
            *v = -*v;
        }
    }
}

/// The second state of the check: every component moved by
/// `PERTURBATION` of its magnitude (or of `PERTURBATION_FLOOR`), by a
/// fixed factor in `[0.5, 1]` with alternating sign.
fn perturbed<const NX: usize>(x: &SVector<f64, NX>) -> SVector<f64, NX> {
    SVector::from_fn(|i, _| {
        // The fractional parts of i times the golden ratio: well spread,
        // never two equal.
        let spread = 0.5 + 0.5 * ((i as f64 + 1.0) * 0.618_033_988_749_895).fract();
        let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
        x[i] + sign * spread * PERTURBATION * x[i].abs().max(PERTURBATION_FLOOR)
    })
}

/// The largest singular value of `y`, 0 for an empty or zero matrix.
fn largest_singular_value(y: &DMatrix<f64>) -> f64 {
    if y.is_empty() {
        return 0.0;
    }
    y.clone()
        .singular_values()
        .iter()
        .copied()
        .fold(0.0, f64::max)
}

fn detect<Mo, const NQ: usize, const NX: usize, const NU: usize>(
    model: &Mo,
    x: &SVector<f64, NX>,
    u: &InputSample<NU>,
) -> Option<LinearInvariants<NX>>
where
    Mo: Model<NQ, NX, NU>,
{
    if NX == 0 || x.iter().any(|v| !v.is_finite()) {
        return None;
    }
    // Step 1: the left null space of A at the reference state.
    let Some(Candidates { a, sigma_max, c }) = null_candidates(to_dynamic(&model.jacobian(x, u)))?
    else {
        return Some(LinearInvariants::none());
    };
    // Step 2: the part of that span on which every block vanishes.
    let x2 = perturbed(x);
    let b = model.input_jacobian(x, u);
    let b2 = model.input_jacobian(&x2, u);
    let checked = Checked {
        a,
        sigma_max,
        a2: to_dynamic(&model.jacobian(&x2, u)),
        inputs: [
            to_dynamic(&b.value),
            to_dynamic(&b.rate),
            to_dynamic(&b2.value),
            to_dynamic(&b2.rate),
        ],
        f2: to_dynamic(&model.rhs(&x2, u)),
        step: DMatrix::from_column_slice(NX, 1, (x2 - x).as_slice()),
    };
    let vectors = verified_invariants(&c, checked)?
        .into_iter()
        .map(|v| SVector::from_column_slice(&v))
        .collect();
    Some(LinearInvariants { vectors })
}

/// The left null space of the state Jacobian `a`, before the check.
struct Candidates {
    a: DMatrix<f64>,
    sigma_max: f64,
    /// Its left singular vectors of relatively zero singular value, as
    /// columns.
    c: DMatrix<f64>,
}

/// `None` for a Jacobian that is not finite or whose SVD fails,
/// `Some(None)` when it has no null space.
fn null_candidates(a: DMatrix<f64>) -> Option<Option<Candidates>> {
    let nx = a.nrows();
    if a.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let svd = crate::dense::svd(a.clone(), true, false, 100 * nx * nx + 1000)?;
    let sigma_max = svd.singular_values.iter().copied().fold(0.0, f64::max);
    let u_mat = svd.u.as_ref()?;
    let candidates: Vec<usize> = (0..svd.singular_values.len())
        .filter(|&i| svd.singular_values[i] <= INVARIANT_TOLERANCE * sigma_max)
        .collect();
    if candidates.is_empty() {
        return Some(None);
    }
    let c = DMatrix::from_fn(nx, candidates.len(), |i, j| u_mat[(i, candidates[j])]);
    Some(Some(Candidates { a, sigma_max, c }))
}

/// What the candidates are checked against: the state Jacobian at both
/// states, the input Jacobians (value and rate) at both, and the
/// right-hand side at the second state.
struct Checked {
    a: DMatrix<f64>,
    sigma_max: f64,
    a2: DMatrix<f64>,
    inputs: [DMatrix<f64>; 4],
    f2: DMatrix<f64>,
    /// `x_2 - x_ref`.
    step: DMatrix<f64>,
}

/// The sparse orthonormal basis of the combinations of the candidates
/// `c` on which every checked block vanishes.
fn verified_invariants(c: &DMatrix<f64>, checked: Checked) -> Option<Vec<Vec<f64>>> {
    let Checked {
        a,
        sigma_max,
        a2,
        inputs,
        f2,
        step,
    } = checked;
    // `f(x_2)` on the scale of the flow across the move, not its own
    // norm alone: `f(x_ref)` is the equilibrium's residual, rounding.
    let a2_scale = largest_singular_value(&a2);
    let f_scale = f2.norm().max(a2_scale * step.norm());
    let mut blocks = vec![(a, sigma_max), (a2, a2_scale)];
    for b in inputs {
        let s = largest_singular_value(&b);
        blocks.push((b, s));
    }
    blocks.push((f2, f_scale));
    if blocks
        .iter()
        .any(|(b, s)| !s.is_finite() || b.iter().any(|v| !v.is_finite()))
    {
        return None;
    }
    let scaled: Vec<DMatrix<f64>> = blocks
        .iter()
        .filter(|(_, s)| *s > 0.0)
        .map(|(b, s)| c.transpose() * b / *s)
        .collect();
    let columns: usize = scaled.iter().map(|b| b.ncols()).sum();
    let k = c.ncols();
    let mut projected = DMatrix::<f64>::zeros(k, columns);
    let mut at = 0;
    for b in &scaled {
        projected.columns_mut(at, b.ncols()).copy_from(b);
        at += b.ncols();
    }
    // The combinations `v` of the candidates with `|v^T projected|` within
    // the tolerance: the left singular vectors of small singular values
    // (and all of them beyond the number of columns).
    let combinations: DMatrix<f64> = if columns == 0 {
        DMatrix::identity(k, k)
    } else {
        // The left singular vectors of `projected` are the eigenvectors of
        // `projected projected^T` (k x k, symmetric): eigenvalue
        // `sigma^2`, and 0 for the directions beyond the column count.
        let gram = &projected * projected.transpose();
        let eigen = crate::dense::symmetric_eigen(gram, 100 * k * k + 1000)?;
        let keep: Vec<usize> = (0..k)
            .filter(|&i| eigen.eigenvalues[i].max(0.0).sqrt() <= INVARIANT_TOLERANCE)
            .collect();
        DMatrix::from_fn(k, keep.len(), |i, j| eigen.eigenvectors[(i, keep[j])])
    };
    let w = c * combinations;
    Some(sparse_basis(&w))
}

/// An orthonormal basis of the span of the columns of `w` that is as
/// sparse as its structure allows: the reduced row echelon form of `W^T`
/// (Gauss-Jordan with partial pivoting), entries at most
/// [`INVARIANT_TOLERANCE`] of a vector's largest set to zero, then
/// modified Gram-Schmidt. Invariants on disjoint states (the gas masses
/// of two air springs) come out one per spring, `(1, 1) / sqrt 2` on its
/// two masses, rather than mixed by the SVD's rotation of the null space.
fn sparse_basis(w: &DMatrix<f64>) -> Vec<Vec<f64>> {
    let nx = w.nrows();
    let mut rows = w.transpose();
    let r = rows.nrows();
    let mut pivot_row = 0;
    for col in 0..nx {
        if pivot_row == r {
            break;
        }
        let (best, value) = (pivot_row..r)
            .map(|i| (i, rows[(i, col)].abs()))
            .fold((pivot_row, -1.0), |a, b| if b.1 > a.1 { b } else { a });
        if value <= INVARIANT_TOLERANCE {
            continue;
        }
        rows.swap_rows(pivot_row, best);
        let p = rows[(pivot_row, col)];
        for j in 0..nx {
            rows[(pivot_row, j)] /= p;
        }
        for i in 0..r {
            if i != pivot_row {
                let factor = rows[(i, col)];
                if factor != 0.0 {
                    for j in 0..nx {
                        rows[(i, j)] -= factor * rows[(pivot_row, j)];
                    }
                }
            }
        }
        pivot_row += 1;
    }
    let mut out: Vec<DVector<f64>> = Vec::with_capacity(r);
    for i in 0..r {
        let mut v = DVector::from_fn(nx, |j, _| rows[(i, j)]);
        let largest = v.amax();
        v.apply(|e| {
            if e.abs() <= INVARIANT_TOLERANCE * largest {
                *e = 0.0;
            }
        });
        for q in &out {
            v -= q * q.dot(&v);
        }
        let n = v.norm();
        if n > 0.0 && n.is_finite() {
            let mut unit = v / n;
            make_largest_positive(unit.as_mut_slice());
            out.push(unit);
        }
    }
    out.into_iter().map(|v| v.as_slice().to_vec()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::test_models::{Mathieu, ThreeDof};

    #[test]
    fn models_without_first_integrals_have_none() {
        let m = Mathieu {
            w0: 2.0,
            zeta: 0.05,
        };
        assert!(LinearInvariants::detect(&m, &SVector::zeros(), &InputSample::zero()).is_empty());
        let t = ThreeDof::paper();
        assert!(LinearInvariants::detect(&t, &SVector::zeros(), &InputSample::zero()).is_empty());
    }

    #[test]
    fn the_complement_is_orthonormal_and_orthogonal_to_the_invariants() {
        let s = 0.5f64.sqrt();
        let inv = LinearInvariants::<4>::from_orthonormal(vec![SVector::from([0.0, 0.0, s, s])])
            .expect("orthonormal");
        let q = inv.complement();
        assert_eq!(q.ncols(), 3);
        let qtq = q.transpose() * &q;
        assert!((qtq - DMatrix::<f64>::identity(3, 3)).amax() < 1e-14);
        assert!((inv.matrix().transpose() * &q).amax() < 1e-14);
        assert!(LinearInvariants::<2>::from_orthonormal(vec![SVector::from([1.0, 1.0])]).is_none());
    }
}
