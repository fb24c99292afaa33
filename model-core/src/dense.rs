//! Dense linear algebra on dynamically sized matrices, compiled once.
//!
//! nalgebra's decompositions are generic. Called from code that is
//! generic over a model (an analysis, a subcommand), each one is compiled
//! again in every crate that names a model, and its LLVM IR (an SVD or a
//! Schur form is thousands of lines) is optimized again at every rebuild
//! of that crate. These functions are not generic: they are compiled
//! once, in this crate, and code generic over a model calls them. Each
//! one is exactly the nalgebra call it names, so results are the same
//! bit for bit.

use nalgebra::{Complex, DMatrix, DVector, Dyn, SymmetricEigen, SVD};

/// `a^-1 b` by LU decomposition with partial pivoting; `None` when `a`
/// is singular.
pub fn solve(a: DMatrix<f64>, b: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    a.lu().solve(b)
}

/// `a^-1 b` for a vector `b` (see [`solve`]).
pub fn solve_vector(a: DMatrix<f64>, b: &DVector<f64>) -> Option<DVector<f64>> {
    a.lu().solve(b)
}

/// `a^-1 b` for complex matrices (see [`solve`]).
pub fn solve_complex(
    a: DMatrix<Complex<f64>>,
    b: &DMatrix<Complex<f64>>,
) -> Option<DMatrix<Complex<f64>>> {
    a.lu().solve(b)
}

/// The inverse of a square matrix; `None` when singular.
pub fn inverse(a: DMatrix<f64>) -> Option<DMatrix<f64>> {
    a.try_inverse()
}

/// The singular value decomposition (`nalgebra::SVD::try_new` with
/// tolerance `f64::EPSILON`); `None` when the iteration does not converge
/// within `max_iterations` (0: no limit).
pub fn svd(
    a: DMatrix<f64>,
    compute_u: bool,
    compute_v: bool,
    max_iterations: usize,
) -> Option<SVD<f64, Dyn, Dyn>> {
    SVD::try_new(a, compute_u, compute_v, f64::EPSILON, max_iterations)
}

/// The singular values of `a`.
pub fn singular_values(a: DMatrix<f64>) -> DVector<f64> {
    a.singular_values()
}

/// The eigen-decomposition of a symmetric matrix
/// (`nalgebra::SymmetricEigen::try_new` with tolerance `f64::EPSILON`);
/// `None` when the iteration does not converge within `max_iterations`
/// (0: no limit).
pub fn symmetric_eigen(a: DMatrix<f64>, max_iterations: usize) -> Option<SymmetricEigen<f64, Dyn>> {
    SymmetricEigen::try_new(a, f64::EPSILON, max_iterations)
}

/// The eigenvalues of a real square matrix from its real Schur form
/// (`Matrix::complex_eigenvalues`, without balancing).
pub fn complex_eigenvalues(a: DMatrix<f64>) -> DVector<Complex<f64>> {
    a.complex_eigenvalues()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_wrappers_are_the_nalgebra_calls() {
        let a = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0]);
        let b = DVector::from_column_slice(&[1.0, 2.0, 3.0]);
        let x = solve_vector(a.clone(), &b).expect("regular");
        assert!((&a * &x - &b).amax() < 1e-14);
        let inv = inverse(a.clone()).expect("regular");
        assert!((&a * inv - DMatrix::<f64>::identity(3, 3)).amax() < 1e-14);
        let e = symmetric_eigen(a.clone(), 0).expect("converges");
        let s = singular_values(a.clone());
        // Symmetric positive definite: the singular values are the eigenvalues.
        let mut ev: Vec<f64> = e.eigenvalues.iter().copied().collect();
        let mut sv: Vec<f64> = s.iter().copied().collect();
        ev.sort_by(f64::total_cmp);
        sv.sort_by(f64::total_cmp);
        for (p, q) in ev.iter().zip(&sv) {
            assert!((p - q).abs() < 1e-13);
        }
        let l = complex_eigenvalues(a.clone());
        let trace: f64 = l.iter().map(|c| c.re).sum();
        assert!((trace - 9.0).abs() < 1e-13);
        assert!(solve_vector(DMatrix::zeros(2, 2), &DVector::zeros(2)).is_none());
        assert!(svd(a, true, true, 0).is_some());
    }
}
