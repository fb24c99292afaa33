//! Compile-fail tests of `vehicle_model!`: every mistake is reported with
//! its span and message, and nothing else; plus models that must compile.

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
    t.pass("tests/ui/pass/*.rs");
}
