//! UI tests of `arm_model!`: every kind of error, as rustc shows it, and one model that
//! compiles and runs. Regenerate the `.stderr` files with `TRYBUILD=overwrite cargo test -p
//! arm-macros --test ui`, then read them.

#[test]
fn ui() {
    // trybuild compiles each case in a crate under target/tests/trybuild/, whose
    // CARGO_MANIFEST_DIR holds none of the models: point the macro back at this crate, so
    // `tests/ui/models/x.ron` means the same here as in a user's crate.
    std::env::set_var("ARM_MODEL_MANIFEST_DIR", env!("CARGO_MANIFEST_DIR"));
    let t = trybuild::TestCases::new();
    t.pass("tests/ui/pass_*.rs");
    t.compile_fail("tests/ui/fail_*.rs");
}
