//! Misuse of `#[model]` (a non-`Copy` argument, a constructor without `?`, a struct as a site
//! value, …), and exact tools on a model without tables, are compile errors that
//! point at the culprit and say what to do.

#[test]
fn ui() {
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/*.rs");
}
