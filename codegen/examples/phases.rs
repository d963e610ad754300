//! Times the phases of one analysis (derive, lower) for a model: a profiling aid for the
//! scaling benchmark. `cargo run --release -p arm-codegen --example phases -- MODEL`.
use arm_codegen::mechanics::{derive_with, Form, FormChoice};
fn main() {
    let path = std::env::args().nth(1).expect("usage: phases MODEL");
    let model = arm_codegen::model::Model::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let t = std::time::Instant::now();
    let choice = if std::env::args().nth(2).as_deref() == Some("recursive") {
        FormChoice::Only(Form::Recursive)
    } else {
        FormChoice::Auto
    };
    let mut d = derive_with(&model, choice);
    let derived = t.elapsed();
    let f = arm_codegen::program::build_functions(&model, &mut d);
    let lowered = t.elapsed() - derived;
    println!(
        "derive {:.3}s, lower {:.3}s, {} nodes, {} functions",
        derived.as_secs_f64(),
        lowered.as_secs_f64(),
        d.pool.len(),
        f.programs.len()
    );
}
