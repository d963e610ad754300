//! The C headers of many models in one translation unit. Every name a header declares at
//! file scope is `<model>_<entry>` or `<MODEL>_<ENTRY>` (entries: `names::C_NAMES` in arm-codegen), and
//! validation rejects the model names whose names could meet another model's, so any set of
//! valid models compiles together, as C99 and as C++11 with `-Wall -Wextra -Werror`. The
//! names chosen here are the likeliest to collide: prefixes of each other (`arm`, `arm_x`,
//! `arm_arm`), one-letter names that equal parameter prefixes (`x`, `g`), names equal to
//! locals (`table`) or to the guard's word (`armgen`), and `pendulum` beside
//! `pendulum_mass_matrix`. `pendulum_mass_coriolis`, which declared
//! `pendulum_mass_coriolis_gravity` like `pendulum` does, is rejected now.
//!
//! The compilers are the ones build.rs compiled the wrappers with (`ARMTEST_CC`,
//! `ARMTEST_CXX`): without them arm-tests does not build, so this never skips.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use arm_codegen::emit::c::{self, COptions};
use arm_codegen::emit::Precision;
use arm_codegen::model::{Model, ModelError};
use arm_codegen::{analyze, Analysis};
use arm_tests::workspace_root;

fn text(file: &str) -> String {
    std::fs::read_to_string(workspace_root().join(file)).expect("a model of the repository")
}

/// A change to a model's text.
type Edit = fn(String) -> String;

/// `file`'s model renamed to `name` (and with `edit` applied to its text).
fn renamed(file: &str, name: &str, edit: Edit) -> Result<Model, ModelError> {
    let original = Model::load(workspace_root().join(file)).unwrap_or_else(|e| panic!("{e}"));
    let text = edit(text(file)).replacen(
        &format!("name: \"{}\"", original.name),
        &format!("name: \"{name}\""),
        1,
    );
    Model::parse(&text, &format!("{name}.ron"))
}

fn same(text: String) -> String {
    text
}

fn gravity_compensated(text: String) -> String {
    text.replace("form: Feedforward", "form: GravityCompensation")
}

/// The models of the translation unit; the ones with a controller first.
fn models() -> Vec<Analysis> {
    let sofyan = "models/sofyan3dof.ron";
    let pendulum = "models/pendulum.ron";
    let edits: [(&str, &str, Edit); 12] = [
        (sofyan, "arm", same),
        (sofyan, "arm_x", same),
        (sofyan, "arm_arm", same),
        (sofyan, "arm_gain", same),
        (sofyan, "x", same),
        (sofyan, "g", same),
        (sofyan, "table", same),
        (sofyan, "armgen", gravity_compensated),
        (sofyan, "arm_gc", gravity_compensated),
        (pendulum, "pendulum", same),
        (pendulum, "pendulum_mass_matrix", same),
        (pendulum, "pendulum_mass", same),
    ];
    let mut out: Vec<Analysis> = edits
        .into_iter()
        .map(|(file, name, edit)| {
            analyze(renamed(file, name, edit).unwrap_or_else(|e| panic!("{e}")))
        })
        .collect();
    // Every user string of this one tries to leave its comment.
    out.push(analyze(
        Model::load(workspace_root().join("tests/fixtures/hostile_text.ron"))
            .unwrap_or_else(|e| panic!("{e}")),
    ));
    for a in &out[..9] {
        assert!(
            matches!(a.control, Some(Ok(_))),
            "{}: a controller",
            a.model.name
        );
    }
    out
}

fn scratch(tag: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("c_names_{tag}"));
    std::fs::create_dir_all(&dir).expect("a scratch directory");
    dir
}

fn run(cmd: &mut Command) -> String {
    let o = cmd.output().unwrap_or_else(|e| panic!("{cmd:?}: {e}"));
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(o.status.success(), "{cmd:?} failed:\n{text}");
    text
}

#[test]
fn the_headers_of_many_models_compile_in_one_translation_unit() {
    let models = models();
    for precision in [Precision::F64, Precision::F32] {
        let real = if precision == Precision::F32 {
            "float"
        } else {
            "double"
        };
        let dir = scratch(real);
        let mut main = String::from("#include <stdio.h>\n");
        for a in &models {
            let name = &a.model.name;
            let header = c::emit(a, &COptions { precision }).unwrap_or_else(|e| panic!("{e}"));
            std::fs::write(dir.join(format!("{name}.h")), header).expect("write a header");
            let _ = writeln!(main, "#include \"{name}.h\"");
        }
        // Every header once more: the include guards hold.
        for a in &models {
            let _ = writeln!(main, "#include \"{}.h\"", a.model.name);
        }
        main += "\nint main(void) {\n    int dof = 0;\n";
        for a in &models {
            let (name, upper) = (&a.model.name, a.model.name.to_uppercase());
            let _ = writeln!(
                main,
                "    {{\n        {real} q[{upper}_DOF] = {{0}}, g[{upper}_DOF];\n        {name}_gravity(q, g);\n        dof += {upper}_DOF + (g[0] != g[0]);\n    }}"
            );
            if matches!(a.control, Some(Ok(_))) {
                let _ = writeln!(
                    main,
                    "    {{\n        {real} x[2 * {upper}_DOF] = {{0}}, u[{upper}_DOF];\n        {name}_control_step(x, x, u);\n        dof += (u[0] != u[0]) + ({upper}_SAMPLE_PERIOD > 1);\n    }}"
                );
            }
        }
        main += "    printf(\"%d\\n\", dof);\n    return 0;\n}\n";
        let expected: usize = models.iter().map(|a| a.model.dof()).sum();
        for (compiler, std, source) in [
            (env!("ARMTEST_CC"), "-std=c99", "main.c"),
            (env!("ARMTEST_CXX"), "-std=c++11", "main.cpp"),
        ] {
            std::fs::write(dir.join(source), &main).expect("write the translation unit");
            let exe = dir.join(format!("{source}.exe"));
            run(Command::new(compiler)
                .current_dir(&dir)
                .args([
                    std,
                    "-Wall",
                    "-Wextra",
                    "-Werror",
                    "-pedantic",
                    "-Wshadow",
                    "-Wredundant-decls",
                ])
                .arg(source)
                .arg("-lm")
                .arg("-o")
                .arg(&exe));
            let printed = run(&mut Command::new(&exe));
            assert_eq!(printed.trim(), expected.to_string(), "{compiler} {real}");
        }
    }
}

#[test]
fn names_that_would_collide_are_rejected_with_the_field_and_a_fix() {
    for (name, declared, fix) in [
        (
            "pendulum_mass_coriolis",
            "`pendulum_mass_coriolis_gravity`",
            "`pendulum_mass_coriolis_arm`",
        ),
        (
            "arm_control",
            "`arm_control_reference`",
            "`arm_control_arm`",
        ),
        ("Arm", "", "such as `arm`"),
        ("arm_", "", "such as `arm`"),
        ("arm__x", "", "such as `arm_x`"),
    ] {
        let error = renamed("models/pendulum.ron", name, same)
            .err()
            .unwrap_or_else(|| panic!("`{name}` loaded"));
        let ModelError::Invalid { problems, .. } = &error else {
            panic!("{name}: {error}")
        };
        assert_eq!(problems.len(), 1, "{problems:?}");
        assert_eq!(problems[0].field, "name");
        assert!(
            problems[0].message.contains(declared) && problems[0].message.contains(fix),
            "{name}: {}",
            problems[0].message
        );
        assert!(
            error.to_string().contains(": name: model name `"),
            "{error}"
        );
    }
}
