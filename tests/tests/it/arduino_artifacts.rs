//! The checked-in Arduino artefacts in `generated/c/` are current: the float header equals
//! what the emitter produces from models/sofyan3dof.ron now, and the example sketch uses it.

use arm_codegen::emit::c::{emit_functions, COptions};
use arm_codegen::emit::Precision;
use arm_tests::{load_model, workspace_root};

/// What the Arduino needs: gravity, dynamics for estimation, IK, FK and the controller — so
/// the header's functions fit the Uno's flash (the full header is tested in avr.rs).
const FUNCTIONS: &str = "gravity,mass_coriolis_gravity,forward_dynamics,inverse_kinematics,forward_kinematics,control_feedforward,control_tick,control_step";
const REGENERATE: &str = concat!(
    "cargo run --release -p arm-codegen --features cli --bin armgen -- emit models/sofyan3dof.ron --c generated/c/sofyan3dof/sofyan3dof.h --real f32 --functions ",
    "gravity,mass_coriolis_gravity,forward_dynamics,inverse_kinematics,forward_kinematics,control_feedforward,control_tick,control_step"
);

#[test]
fn checked_in_float_header_is_fresh() {
    let mut model = load_model("sofyan3dof");
    model.source = "models/sofyan3dof.ron".into();
    let functions: Vec<String> = FUNCTIONS.split(',').map(String::from).collect();
    let want = emit_functions(
        &arm_codegen::analyze(model),
        &COptions {
            precision: Precision::F32,
        },
        Some(&functions),
    )
    .unwrap();
    let path = workspace_root().join("generated/c/sofyan3dof/sofyan3dof.h");
    let have = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        have == want,
        "generated/c/sofyan3dof/sofyan3dof.h is stale; regenerate it with:\n    {REGENERATE}"
    );
}

#[test]
fn example_sketch_uses_the_header() {
    let dir = workspace_root().join("generated/c/sofyan3dof");
    let sketch = std::fs::read_to_string(dir.join("sofyan3dof.ino")).expect("sketch exists");
    assert!(sketch.contains("#include \"sofyan3dof.h\""));
    assert!(sketch.contains("#define ARMGEN_ARM sofyan3dof"));
    assert!(sketch.contains("#include \"armgen_loop.h\""));
    let looped = std::fs::read_to_string(dir.join("armgen_loop.h")).expect("loop exists");
    let header = std::fs::read_to_string(dir.join("sofyan3dof.h")).expect("header exists");
    // Every `ARMGEN_FN(…)` the loop calls is defined by the header as `sofyan3dof_…`.
    let mut calls = 0;
    for (at, _) in looped.match_indices("ARMGEN_FN(") {
        let rest = &looped[at + "ARMGEN_FN(".len()..];
        let name = &rest[..rest.find(')').expect("a closing parenthesis")];
        if name == "f" {
            continue; // the macro's definition
        }
        let defined = header.contains(&format!(" sofyan3dof_{name}("))
            || header.contains(&format!("}} sofyan3dof_{name};"));
        assert!(
            defined,
            "armgen_loop.h uses `sofyan3dof_{name}`, which the header does not define"
        );
        calls += 1;
    }
    assert!(calls >= 6, "the loop should use the generated controller");
}
