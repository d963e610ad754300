//! A model whose every user string tries to break out of the comment or literal it lands in
//! (`tests/fixtures/hostile_text.ron`: `*/`, line breaks, a carriage return, NUL, bidirectional
//! controls), expanded by `arm_model!` and compiled for real: the doc comments keep the text
//! on one line, escaped, and the string constants hold it exactly. (Its C header is compiled
//! by `tests/tests/it/c_names.rs`.)

arm_macros::arm_model!("../tests/fixtures/hostile_text.ron", precision = f32);

#[test]
fn the_names_survive_as_string_constants() {
    assert_eq!(hostile_text::MODEL, "hostile_text");
    assert_eq!(
        hostile_text::JOINT_NAMES,
        ["yaw", "shoulder */\n#error joint\t\u{0}", "elbow"]
    );
    assert_eq!(
        hostile_text::GAIN_TABLE_NAMES[1],
        "2 */ pick\n#error waypoint"
    );
}

#[test]
fn the_functions_work() {
    let g = hostile_text::gravity(&[0.0, 0.3, 1.2]);
    assert!(g.iter().all(|v| v.is_finite()) && g[1] != 0.0, "{g:?}");
    let u = hostile_text::set_reference(&[0.0; 6]).control(&[0.0; 6]);
    assert!(u.iter().all(|v| v.is_finite()), "{u:?}");
}
