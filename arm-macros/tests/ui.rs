//! The one UI test of `arm_model!`: how rustc shows a broken model (RON syntax error) at the
//! literal, and that the stub module leaves no secondary errors in code that uses it. Every
//! other message is tested through the macro's expansion function (unit tests in src/lib.rs),
//! and a good model through `arm-generated`, which expands the macro for real — so trybuild
//! builds its copy of the dependencies for one case only. Regenerate the `.stderr` file with
//! `TRYBUILD=overwrite cargo test -p arm-macros --test ui`, then read it.

#[test]
fn ui() {
    // trybuild compiles each case in a crate under target/tests/trybuild/, whose
    // CARGO_MANIFEST_DIR holds none of the models: point the macro back at this crate, so
    // `tests/ui/models/x.ron` means the same here as in a user's crate.
    std::env::set_var("ARM_MODEL_MANIFEST_DIR", env!("CARGO_MANIFEST_DIR"));
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/fail_syntax_error.rs");
}
