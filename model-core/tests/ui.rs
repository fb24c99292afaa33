//! Compile-fail tests of `vehicle_model!`: every mistake is reported with
//! its span and message, and nothing else. The model that must compile is
//! `tests/full_language.rs`, a plain test: a trybuild pass case would
//! check every case in its own cargo run instead of one batch.

#[test]
fn ui() {
    let t = trybuild::TestCases::new();
    for category in [
        "names",
        "elements",
        "params",
        "expressions",
        "sections",
        "multiple",
        "indices",
        "roles",
    ] {
        t.compile_fail(format!("tests/ui/{category}/*.rs"));
    }
}
