//! Names and user text in generated files: `C_NAMES`, the suffix of every name a C header
//! declares, the model-name rule derived from it (`name_problem`, applied by
//! `model::validate`; `model_name_like`, used by the URDF import and in suggestions), and the
//! escaping of user text for comments (`comment_text`, `c_comment_text`).
//!
//! A leaf module: it imports nothing from the crate, so both `model` (which enforces the
//! rules on user input) and `emit` (which prints the names) can use it without a cycle.

/// The suffix of every identifier an emitted C header declares at file scope, spelled as
/// emitted: a lower-case entry `s` is the function or type `<name>_s`, an upper-case entry `S`
/// the macro `<NAME>_S` (the include guard too). There is no other file-scope name in a
/// header (its test checks every declaration against this list), so all of a header's names
/// begin with `<name>_` or `<NAME>_`.
///
/// Model names are lower-case snake case ([`name_problem`]), so upper-casing is injective and
/// a function or type (which has a lower-case letter) never equals a macro (which has none).
/// Two models `a` and `b` then declare the same name only if `a_s == b_t` for entries `s`, `t`
/// of the same case: with `a` the shorter, `b = a_w` and `s = w_t`. So a name ending in `_w`,
/// where `w_t` and `t` are both entries, is rejected, and every other pair of models can
/// share a translation unit. (That is `_mass_coriolis`, `_control`, `_set` and `_copy`
/// today: `mass_coriolis_gravity`/`gravity`, `control_reference`/`reference`,
/// `set_reference`/`reference`, `COPY_TABLE`/`TABLE`.)
///
/// Function parameters and locals (`q`, `x_ref`, `g_ref`, `t0`, `table`, `i`, `M`, ...) are
/// not file-scope names; none is `<name>_<entry>`.
pub(crate) const C_NAMES: &[&str] = &[
    // The include guard and the macros.
    "ARMGEN_H",
    "DOF",
    "TABLE",
    "COPY_TABLE",
    "SAMPLE_PERIOD",
    "GAIN_TABLE_SIZE",
    // The controller's table accessors and the cached reference (`emit::c`).
    "gain",
    "q_star",
    "u_star",
    "gain_table_q",
    "gain_table",
    "reference",
    "set_reference",
    "control_reference",
    // The sin and cos kernel of double-precision headers (`emit::c`).
    "sincos",
    // One function per program: `program::functions` and `control::emitted`.
    "mass_matrix",
    "coriolis",
    "coriolis_matrix",
    "gravity",
    "kinetic_energy",
    "potential_energy",
    "lagrangian",
    "mass_coriolis_gravity",
    "nonlinear_effects",
    "inverse_dynamics",
    "forward_dynamics",
    "gravity_jacobian",
    "coriolis_jacobians",
    "linearize",
    "aba_derivatives",
    "inverse_kinematics",
    "forward_kinematics",
    "end_effector_jacobian",
    // The identification functions, when asked for (`program::regressor`).
    "regressor",
    "base_regressor",
    "control_feedforward",
    "control_tick",
    "control_step",
];

/// True for lower-case snake case: `[a-z][a-z0-9_]*` without `__` and not ending in `_`.
fn is_snake_case(name: &str) -> bool {
    name.starts_with(|c: char| c.is_ascii_lowercase())
        && name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
        && !name.contains("__")
        && !name.ends_with('_')
}

/// The ending `_w` of `name` that could make its C names collide with those of the model
/// `name` without it, with the two entries of [`C_NAMES`] that would meet: (w, s, t) with
/// `s = w_t`.
fn colliding_ending(name: &str) -> Option<(&'static str, &'static str, &'static str)> {
    for &s in C_NAMES {
        for (at, _) in s.match_indices('_') {
            let (w, t) = (&s[..at], &s[at + 1..]);
            if C_NAMES.contains(&t)
                && name.len() > w.len() + 1
                && name.ends_with(&format!("_{}", w.to_ascii_lowercase()))
            {
                return Some((&s[..at], s, &s[at + 1..]));
            }
        }
    }
    None
}

/// A valid model name close to `name`, for suggestions and for names derived from elsewhere
/// (a URDF robot): lower-cased, every other character `_`, repeated and outer `_` dropped,
/// `model_` before a leading digit, `_arm` after an ending that would collide.
pub(crate) fn model_name_like(name: &str) -> String {
    let mut out = String::new();
    for c in name.chars().flat_map(char::to_lowercase) {
        let c = if c.is_ascii_lowercase() || c.is_ascii_digit() {
            c
        } else {
            '_'
        };
        if !(c == '_' && (out.is_empty() || out.ends_with('_'))) {
            out.push(c);
        }
    }
    while out.ends_with('_') {
        out.pop();
    }
    if out.is_empty() {
        out = "model".to_string();
    } else if out.starts_with(|c: char| c.is_ascii_digit()) {
        out = format!("model_{out}");
    }
    if colliding_ending(&out).is_some() {
        out.push_str("_arm");
    }
    out
}

/// What is wrong with a model name, if anything (for `validate`, field `name`): it must be
/// lower-case snake case, and it must not end in a way that makes the C header of another
/// model declare one of its names (see [`C_NAMES`]).
pub(crate) fn name_problem(name: &str) -> Option<String> {
    if !is_snake_case(name) {
        return Some(format!(
            "model name `{}` must be lower-case snake case (`a`-`z`, digits and single `_`, starting with a letter, not ending in `_`), such as `{}`: it prefixes every name of the emitted C header",
            comment_text(name),
            model_name_like(name)
        ));
    }
    let (w, s, t) = colliding_ending(name)?;
    let base = &name[..name.len() - w.len() - 1];
    // `ours` is also `{base}_{s}`: the name of that entry in the other header.
    let ours = if s.starts_with(|c: char| c.is_ascii_uppercase()) {
        format!("{}_{t}", name.to_ascii_uppercase())
    } else {
        format!("{name}_{t}")
    };
    Some(format!(
        "model name `{name}` ends in `_{}`, so its C header would declare `{ours}`, which the header of a model `{base}` declares too (its `{s}`), and the two could not be included together; rename it, e.g. `{}`",
        w.to_ascii_lowercase(),
        model_name_like(name)
    ))
}

/// `text` on one line for a comment or message: line breaks, tabs and other control
/// characters, and the invisible characters that reorder text (bidirectional controls, which
/// rustc and gcc refuse in comments) are written as escapes (`\n`, `\r`, `\t`,
/// `\u{202e}`).
pub(crate) fn comment_text(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if c.is_control()
                || matches!(c, '\u{061c}' | '\u{200e}' | '\u{200f}' | '\u{2028}' | '\u{2029}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}' | '\u{feff}') =>
            {
                out.push_str(&format!("\\u{{{:04x}}}", u32::from(c)));
            }
            c => out.push(c),
        }
    }
    out
}

/// `text` for the inside of a C block comment: [`comment_text`], with `*/` and `/*` broken
/// by a space (one would end the comment, the other trips `-Wcomment`) and trigraphs (`??/`
/// and the like, which C99 replaces even in comments) broken by a space too.
pub(crate) fn c_comment_text(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in comment_text(text).chars() {
        let last = out.chars().last();
        let splits = matches!((last, c), (Some('*'), '/') | (Some('/'), '*'))
            || (out.ends_with("??") && "=/'()!<>-".contains(c));
        if splits {
            out.push(' ');
        }
        out.push(c);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every file-scope name of a model's header: `<name>_<entry>` / `<NAME>_<ENTRY>`.
    fn c_names_of(name: &str) -> impl Iterator<Item = String> + '_ {
        C_NAMES.iter().map(move |e| {
            if e.starts_with(|c: char| c.is_ascii_uppercase()) {
                format!("{}_{e}", name.to_ascii_uppercase())
            } else {
                format!("{name}_{e}")
            }
        })
    }

    #[test]
    fn the_models_names_and_plain_names_are_accepted() {
        for name in [
            "pendulum",
            "planar2",
            "sofyan3dof",
            "ur5",
            "panda",
            "arm",
            "arm_x",
            "x",
            "a1_b2",
            "high_gain",
            "pendulum_mass",
            "pendulum_mass_matrix",
            "armgen",
            "table",
        ] {
            assert_eq!(name_problem(name), None, "{name}");
        }
    }

    #[test]
    fn names_that_are_not_lower_case_snake_case_are_rejected_with_a_valid_suggestion() {
        for (name, suggestion) in [
            ("Arm", "arm"),
            ("ARM", "arm"),
            ("_arm", "arm"),
            ("arm_", "arm"),
            ("arm__x", "arm_x"),
            ("2link", "model_2link"),
            ("planar-2 arm", "planar_2_arm"),
            ("", "model"),
            ("ärm", "rm"),
            ("UR5e-Control", "ur5e_control_arm"),
        ] {
            let message = name_problem(name).unwrap_or_else(|| panic!("`{name}` accepted"));
            assert!(
                message.contains("must be lower-case snake case")
                    && message.contains(&format!("such as `{suggestion}`")),
                "{name}: {message}"
            );
            assert_eq!(name_problem(suggestion), None, "{suggestion}");
        }
        let message = name_problem("a\n*/b").unwrap();
        assert!(
            message.starts_with("model name `a\\n*/b` must"),
            "{message}"
        );
    }

    #[test]
    fn names_whose_c_names_could_meet_another_models_are_rejected() {
        let message = name_problem("pendulum_mass_coriolis").unwrap();
        assert_eq!(
            message,
            "model name `pendulum_mass_coriolis` ends in `_mass_coriolis`, so its C header would declare `pendulum_mass_coriolis_gravity`, which the header of a model `pendulum` declares too (its `mass_coriolis_gravity`), and the two could not be included together; rename it, e.g. `pendulum_mass_coriolis_arm`"
        );
        for (name, declared) in [
            ("x_control", "x_control_reference"),
            ("x_set", "x_set_reference"),
            ("arm_copy", "ARM_COPY_TABLE"),
        ] {
            let message = name_problem(name).unwrap_or_else(|| panic!("`{name}` accepted"));
            assert!(
                message.contains(&format!("would declare `{declared}`")),
                "{name}: {message}"
            );
            assert_eq!(name_problem(&model_name_like(name)), None, "{name}");
        }
        // The ending alone is a name like any other.
        assert_eq!(name_problem("control"), None);
    }

    #[test]
    fn the_entries_are_distinct_snake_case_of_one_case_each() {
        for (i, e) in C_NAMES.iter().enumerate() {
            let lower = e.to_ascii_lowercase();
            assert!(is_snake_case(&lower), "{e}");
            assert!(*e == lower || *e == e.to_ascii_uppercase(), "{e}");
            assert!(!C_NAMES[..i].contains(e), "{e} twice");
        }
    }

    /// Every pair of accepted names made of up to three words from the entries (and a few
    /// others) declares disjoint sets of C names: the rule is sufficient, exhaustively over
    /// the names most likely to collide.
    #[test]
    fn accepted_names_never_declare_the_same_c_name() {
        let mut words: Vec<String> = C_NAMES
            .iter()
            .flat_map(|e| e.split('_'))
            .map(str::to_ascii_lowercase)
            .chain(["x", "arm", "pendulum"].map(String::from))
            .collect();
        words.sort();
        words.dedup();
        let mut names: Vec<String> = words.clone();
        for a in &words {
            for b in &words {
                names.push(format!("{a}_{b}"));
                for c in &words {
                    names.push(format!("{a}_{b}_{c}"));
                }
            }
        }
        // Millions of C names: each is keyed by a byte-wise FNV-1a hash of its text, computed
        // without building the string (the strings and SipHash were most of the test's
        // time); a hash seen twice is confirmed on the texts, so only a real collision fails.
        let fnv = |bytes: &mut dyn Iterator<Item = u8>| {
            bytes.fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
                (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
            })
        };
        let c_name_hash = |name: &str, e: &str| {
            let upper = e.starts_with(|c: char| c.is_ascii_uppercase());
            let head = name
                .bytes()
                .map(|b| if upper { b.to_ascii_uppercase() } else { b });
            fnv(&mut head.chain(std::iter::once(b'_')).chain(e.bytes()))
        };
        let mut owner: rustc_hash::FxHashMap<u64, (usize, usize)> = Default::default();
        owner.reserve(names.len() * C_NAMES.len());
        let mut accepted = 0;
        for (i, name) in names.iter().enumerate() {
            if name_problem(name).is_some() {
                continue;
            }
            accepted += 1;
            for (k, e) in C_NAMES.iter().enumerate() {
                let h = c_name_hash(name, e);
                if let Some(&(j, l)) = owner.get(&h) {
                    let (mine, theirs) = (
                        c_names_of(name).nth(k).unwrap(),
                        c_names_of(&names[j]).nth(l).unwrap(),
                    );
                    assert_ne!(
                        mine, theirs,
                        "`{}` and `{name}` both declare `{mine}`",
                        names[j]
                    );
                    continue;
                }
                owner.insert(h, (i, k));
            }
        }
        assert!(accepted > names.len() / 2, "{accepted} of {}", names.len());
    }

    #[test]
    fn suggestions_are_accepted() {
        for name in [
            "pendulum_mass_coriolis",
            "a_set",
            "My Robot (v2)!",
            "__",
            "9",
            "x_control_copy",
        ] {
            let like = model_name_like(name);
            assert_eq!(name_problem(&like), None, "{name} -> {like}");
        }
    }

    #[test]
    fn comment_text_stays_on_its_line_and_in_its_comment() {
        for (text, escaped) in [
            ("a\nb\r\tc", "a\\nb\\r\\tc"),
            ("x\u{0}\u{202e}y", "x\\u{0000}\\u{202e}y"),
            ("θ · ∂", "θ · ∂"),
        ] {
            assert_eq!(comment_text(text), escaped, "{text:?}");
        }
        for (text, escaped) in [
            ("*/ #error /* x", "* / #error / * x"),
            ("a*/*/b", "a* / * /b"),
            ("why??/", "why?? /"),
            ("ok?? fine", "ok?? fine"),
        ] {
            assert_eq!(c_comment_text(text), escaped, "{text:?}");
        }
    }
}
