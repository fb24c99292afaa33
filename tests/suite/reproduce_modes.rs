//! The reproduction's modes section (`carbody::reproduce::modes`): both
//! tables written and the 2:1 condition checked for each 3-DOF preset.

use carbody::reproduce::modes::run;
use carbody::reproduce::{Context, Status};

#[test]
fn the_section_writes_both_tables_and_checks_the_two_to_one_condition() {
    let dir = tempfile::tempdir().expect("tempdir");
    let ctx = Context {
        out: dir.path().to_path_buf(),
        quick: true,
        progress: false,
    };
    let r = run(&ctx).expect("runs");
    assert_eq!(r.files.len(), 2);
    let csv = std::fs::read_to_string(dir.path().join("modes_three_dof_paper.csv")).expect("csv");
    assert_eq!(csv.lines().count(), 4, "{csv}");
    let claim = |id: &str| r.claims.iter().find(|c| c.id == id).expect("claim").status;
    // Independent check of the paper preset: 4 k_z / M_c is the bounce
    // stiffness; the sway block is the 2x2 of Eq. 13 (as in the tests).
    assert_eq!(claim("two_to_one_paper"), Status::Differs);
    assert_eq!(claim("two_to_one_tuned"), Status::Reproduced);
    assert_eq!(claim("sway_centres_paper"), Status::Reproduced);
}
