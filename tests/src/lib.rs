//! Shared helpers for armgen's cross-crate tests: loading models, calling the interpreted
//! functions with plain vectors, seeded random states and central finite differences.

use std::path::PathBuf;

use arm_codegen::model::Model;
use arm_codegen::program::Inputs;
use arm_codegen::{analyze, Analysis};
use nalgebra::{DMatrix, DVector};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// Asserts `got` equals `want` in the norm-wise relative sense,
/// ‖got − want‖₂ ≤ rel · max(1, ‖want‖₂): the usual relative error of a vector or matrix
/// (entry-wise relative errors are meaningless for entries that are zero up to rounding).
pub fn assert_close(what: &str, got: &[f64], want: &[f64], rel: f64) {
    assert_eq!(got.len(), want.len(), "{what}: length");
    let norm = |v: &mut dyn Iterator<Item = f64>| v.map(|x| x * x).sum::<f64>().sqrt();
    let scale = norm(&mut want.iter().copied()).max(1.0);
    let error = norm(&mut got.iter().zip(want).map(|(g, w)| g - w));
    assert!(
        error <= rel * scale,
        "{what}: got {got:?}, want {want:?} (‖difference‖ {error:e}, allowed {:e})",
        rel * scale
    );
}

/// The workspace root (where `models/` lives).
pub fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Loads `models/<name>.ron`; panics with the rendered diagnostic if it is invalid.
pub fn load_model(name: &str) -> Model {
    let path = workspace_root().join("models").join(format!("{name}.ron"));
    Model::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// A derived model with convenience calls returning nalgebra values.
pub struct Arm {
    /// The analysis (derivation + lowered functions).
    pub analysis: Analysis,
}

impl Arm {
    /// Derives `models/<name>.ron`.
    pub fn new(name: &str) -> Self {
        Self::from_model(load_model(name))
    }

    /// Derives an in-memory (possibly modified) model, with the identification functions
    /// (as `tests/build.rs` and arm-generated emit them).
    pub fn from_model(model: Model) -> Self {
        let mut analysis = analyze(model);
        analysis.add_identification();
        Arm { analysis }
    }

    /// Degrees of freedom.
    pub fn dof(&self) -> usize {
        self.analysis.model.dof()
    }

    fn call(&self, name: &str, inputs: &Inputs<'_>) -> Vec<f64> {
        self.analysis
            .functions
            .get(name)
            .unwrap_or_else(|| panic!("no function {name}"))
            .run(inputs)
            .unwrap_or_else(|g| panic!("{name}: {g:?}"))[0]
            .clone()
    }

    /// M(q).
    pub fn mass_matrix(&self, q: &[f64]) -> DMatrix<f64> {
        let n = self.dof();
        DMatrix::from_row_slice(
            n,
            n,
            &self.call(
                "mass_matrix",
                &Inputs {
                    q,
                    ..Default::default()
                },
            ),
        )
    }

    /// C(q, q̇) (the matrix).
    pub fn coriolis_matrix(&self, q: &[f64], qd: &[f64]) -> DMatrix<f64> {
        let n = self.dof();
        DMatrix::from_row_slice(
            n,
            n,
            &self.call(
                "coriolis_matrix",
                &Inputs {
                    q,
                    qd,
                    ..Default::default()
                },
            ),
        )
    }

    /// C(q, q̇) q̇.
    pub fn coriolis(&self, q: &[f64], qd: &[f64]) -> DVector<f64> {
        DVector::from_vec(self.call(
            "coriolis",
            &Inputs {
                q,
                qd,
                ..Default::default()
            },
        ))
    }

    /// G(q).
    pub fn gravity(&self, q: &[f64]) -> DVector<f64> {
        DVector::from_vec(self.call(
            "gravity",
            &Inputs {
                q,
                ..Default::default()
            },
        ))
    }

    /// T(q, q̇).
    pub fn kinetic_energy(&self, q: &[f64], qd: &[f64]) -> f64 {
        self.call(
            "kinetic_energy",
            &Inputs {
                q,
                qd,
                ..Default::default()
            },
        )[0]
    }

    /// V(q).
    pub fn potential_energy(&self, q: &[f64]) -> f64 {
        self.call(
            "potential_energy",
            &Inputs {
                q,
                ..Default::default()
            },
        )[0]
    }

    /// L(q, q̇).
    pub fn lagrangian(&self, q: &[f64], qd: &[f64]) -> f64 {
        self.call(
            "lagrangian",
            &Inputs {
                q,
                qd,
                ..Default::default()
            },
        )[0]
    }

    /// τ = M q̈ + C q̇ + G + friction.
    pub fn inverse_dynamics(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> DVector<f64> {
        DVector::from_vec(self.call(
            "inverse_dynamics",
            &Inputs {
                q,
                qd,
                qdd,
                ..Default::default()
            },
        ))
    }

    /// q̈ = M⁻¹(τ − C q̇ − G − friction), or the guard failure.
    pub fn forward_dynamics(
        &self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
    ) -> Result<DVector<f64>, String> {
        self.analysis
            .functions
            .get("forward_dynamics")
            .expect("every model has forward dynamics")
            .run(&Inputs {
                q,
                qd,
                tau,
                ..Default::default()
            })
            .map(|o| DVector::from_vec(o[0].clone()))
            .map_err(|e| e.to_string())
    }

    /// End-effector position.
    pub fn forward_kinematics(&self, q: &[f64]) -> DVector<f64> {
        DVector::from_vec(self.call(
            "forward_kinematics",
            &Inputs {
                q,
                ..Default::default()
            },
        ))
    }

    /// ∂p_ee/∂q, 3 × N.
    pub fn end_effector_jacobian(&self, q: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(
            3,
            self.dof(),
            &self.call(
                "end_effector_jacobian",
                &Inputs {
                    q,
                    ..Default::default()
                },
            ),
        )
    }
}

/// A seeded generator, so failures reproduce.
pub fn rng(seed: u64) -> StdRng {
    StdRng::seed_from_u64(seed)
}

/// `n` values uniform in `[-scale, scale]`.
pub fn random_vec(rng: &mut StdRng, n: usize, scale: f64) -> Vec<f64> {
    (0..n).map(|_| rng.gen_range(-scale..=scale)).collect()
}

/// `x + h e_k`.
pub fn shifted(x: &[f64], k: usize, h: f64) -> Vec<f64> {
    let mut y = x.to_vec();
    y[k] += h;
    y
}

/// `x + t v`.
pub fn along(x: &[f64], v: &[f64], t: f64) -> Vec<f64> {
    x.iter().zip(v).map(|(a, b)| a + t * b).collect()
}

/// Central difference `(f(x + h e_k) − f(x − h e_k)) / 2h` of a scalar function.
pub fn central<F: Fn(&[f64]) -> f64>(f: F, x: &[f64], k: usize, h: f64) -> f64 {
    (f(&shifted(x, k, h)) - f(&shifted(x, k, -h))) / (2.0 * h)
}

/// The largest absolute entry of a matrix (at least `floor`), for relative tolerances.
pub fn scale_of(m: &DMatrix<f64>, floor: f64) -> f64 {
    m.iter().fold(floor, |a, v| a.max(v.abs()))
}

/// Every model in `models/` (the valid ones), by name.
pub fn model_names() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(workspace_root().join("models"))
        .expect("models/ exists")
        .filter_map(|e| {
            let p = e.ok()?.path();
            if p.extension()? == "ron" {
                Some(p.file_stem()?.to_string_lossy().into_owned())
            } else {
                None
            }
        })
        .collect();
    names.sort();
    names
}

/// The control tables of the paper's arm as `arm_generated` holds them, flattened row-major,
/// under the names of the C accessors (`sofyan3dof_<name>`): what the C header's tables must
/// hold on the host and on the AVR.
pub fn sofyan3dof_control_tables() -> [(&'static str, Vec<f64>); 5] {
    use arm_generated::sofyan3dof as m;
    [
        ("gain", m::K.iter().flatten().copied().collect()),
        ("q_star", m::Q_STAR.to_vec()),
        ("u_star", m::U_STAR.to_vec()),
        (
            "gain_table",
            m::GAIN_TABLE.iter().flatten().flatten().copied().collect(),
        ),
        (
            "gain_table_q",
            m::GAIN_TABLE_Q.iter().flatten().copied().collect(),
        ),
    ]
}

/// Checks every `(snapshot name, description, text)` against its insta snapshot and fails once
/// at the end, naming every snapshot that changed — so one run shows every diff (insta prints
/// each and, outside CI, writes each `.snap.new` for `cargo insta review`), not only the first.
/// A macro, so that the snapshots keep the calling test's name as their prefix.
#[macro_export]
macro_rules! assert_snapshots {
    ($cases:expr) => {{
        let mut changed: Vec<String> = Vec::new();
        for (name, description, text) in $cases {
            let (name, description, text): (String, String, String) = (name, description, text);
            let check = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                insta::with_settings!({ description => description.clone(), omit_expression => true }, {
                    insta::assert_snapshot!(name.clone(), text.clone());
                });
            }));
            if check.is_err() {
                changed.push(name);
            }
        }
        assert!(
            changed.is_empty(),
            "{} snapshot(s) changed: {}. Review them with `cargo insta review` (or run `cargo insta test --workspace --review`), or accept all with `INSTA_UPDATE=always cargo test --workspace --no-fail-fast` and read `git diff`",
            changed.len(),
            changed.join(", ")
        );
    }};
}
