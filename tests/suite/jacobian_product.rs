//! The generated `jacobian_mul` (the stage product of the variational
//! equations, with the Jacobian's structural zeros skipped) against the
//! plain product `jacobian(x, u) * m` that nalgebra forms.
//!
//! The generated sums run over the same columns in the same ascending
//! order as nalgebra's product and drop only exact zeros, so the two are
//! equal bit for bit (`==` also accepts a zero of the other sign, the one
//! difference adding an exact zero can make). Checked at random states,
//! inputs and matrices of every paper model: the 3-DOF, the 10-DOF, the
//! bump-stop 3-DOF on both sides of its kinks, and the air-spring 3-DOF
//! whose Jacobian includes the thermodynamic states of its external
//! elements.

use carbody::model_core::nalgebra::{SMatrix, SVector};
use carbody::model_core::{InputSample, Model};
use carbody::models::{TenDof, ThreeDof, ThreeDofAirSpring, ThreeDofBumpStops};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// `trials` random points: states scaled by `scale` about `base`,
/// matrices with entries in [-1, 1], inputs of a few millimetres.
fn check<M, const NQ: usize, const NX: usize, const NU: usize>(
    name: &str,
    model: &M,
    base: SVector<f64, NX>,
    scale: SVector<f64, NX>,
    trials: usize,
) where
    M: Model<NQ, NX, NU>,
{
    let mut rng = ChaCha8Rng::seed_from_u64(0x6a61_636f_6269);
    let mut structural_zeros = 0;
    for trial in 0..trials {
        let x = base + scale.map(|s| s * rng.gen_range(-1.0..1.0));
        let u = InputSample::new(
            SVector::from_fn(|_, _| rng.gen_range(-0.01..0.01)),
            SVector::from_fn(|_, _| rng.gen_range(-0.1..0.1)),
        );
        let m = SMatrix::<f64, NX, NX>::from_fn(|_, _| rng.gen_range(-1.0..1.0));
        let j = model.jacobian(&x, &u);
        structural_zeros = j.iter().filter(|v| **v == 0.0).count();
        let expected = j * m;
        let got = model.jacobian_mul(&x, &u, &m);
        for r in 0..NX {
            for c in 0..NX {
                assert!(
                    got[(r, c)] == expected[(r, c)],
                    "{name}, trial {trial}, entry ({r}, {c}): {:e} against {:e}",
                    got[(r, c)],
                    expected[(r, c)]
                );
            }
        }
    }
    // A model whose Jacobian has no zeros would not exercise the skipping.
    assert!(structural_zeros > 0, "{name}: no structural zeros");
}

#[test]
fn the_three_dof_product_is_nalgebras() {
    let scale = SVector::<f64, 6>::from([0.05, 0.3, 0.05, 0.2, 1.0, 0.2]);
    check("3-DOF", &ThreeDof::default(), SVector::zeros(), scale, 200);
}

#[test]
fn the_ten_dof_product_is_nalgebras() {
    let scale = SVector::<f64, 20>::from_fn(|i, _| if i < 10 { 0.02 } else { 0.2 });
    check("10-DOF", &TenDof::default(), SVector::zeros(), scale, 100);
}

#[test]
fn the_bump_stop_product_is_nalgebras_on_both_sides_of_the_kinks() {
    // Lateral travel up to 0.1 m crosses the 40 mm gaps in both directions.
    let scale = SVector::<f64, 6>::from([0.05, 0.1, 0.05, 0.2, 1.0, 0.2]);
    check(
        "bump stops",
        &ThreeDofBumpStops::default(),
        SVector::zeros(),
        scale,
        400,
    );
}

#[test]
fn the_air_spring_product_is_nalgebras() {
    let model = ThreeDofAirSpring::default();
    // About the rest state, where the gas masses and pressures are
    // physical; a relative perturbation keeps them so.
    let rest = model.rest_state();
    let scale = SVector::<f64, 14>::from_fn(|i, _| {
        if i < 6 {
            [0.02, 0.05, 0.02, 0.1, 0.3, 0.1][i]
        } else {
            0.01 * rest[i].abs()
        }
    });
    check("air-spring 3-DOF", &model, rest, scale, 100);
}
