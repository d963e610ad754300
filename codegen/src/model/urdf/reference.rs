//! RON model files that name a URDF file and a selection ([`UrdfModelFile`]): the URDF is
//! read relative to the model file and imported with the selection, and the sections the RON
//! file adds (controller, IK, waypoints, derivation, name) replace the import's defaults.
//! Problems of the imported part are reported at their URDF elements, problems of the
//! sections the RON file adds under their field paths in the RON file.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::{import, locate, ImportOptions};
use crate::model::schema::UrdfModelFile;
use crate::model::{validate, Model, ModelError};

/// Only the `urdf` field, to tell the two forms of a RON model apart.
#[derive(Deserialize)]
struct Probe {
    #[serde(default)]
    urdf: Option<String>,
}

/// The URDF file a RON model names, relative to the model file `source`; `None` for a model
/// that lists its links and joints (or does not parse: the full parse reports that).
pub fn referenced_urdf(text: &str, source: &str) -> Option<PathBuf> {
    let probe: Probe = ron_options().from_str(text).ok()?;
    Some(beside(source, &probe.urdf?))
}

/// The model of a RON file that names a URDF file; `None` when it lists links and joints.
pub(crate) fn load(text: &str, source: &str) -> Option<Result<Model, ModelError>> {
    let urdf = referenced_urdf(text, source)?;
    Some(load_urdf_model(text, source, &urdf))
}

fn load_urdf_model(text: &str, source: &str, urdf: &Path) -> Result<Model, ModelError> {
    let spec: UrdfModelFile = ron_options()
        .from_str(text)
        .map_err(|e| ModelError::syntax(source, text, e))?;
    let shown = urdf.display().to_string();
    let urdf_text = std::fs::read_to_string(urdf).map_err(|e| ModelError::Io {
        path: shown.clone(),
        message: format!("{e} (the URDF file `{}` names, relative to it)", source),
    })?;
    let options = ImportOptions {
        tool: spec.tool,
        root: spec.root,
        tip: spec.tip,
        lock: spec.lock.into_iter().collect(),
        mimic: spec.mimic,
        ..ImportOptions::default()
    };
    let mut imported = import(&urdf_text, &shown, &options).map_err(|e| on_ron(e, source))?;
    let file = &mut imported.file;
    if let Some(name) = spec.name {
        file.name = name;
    }
    file.controller = spec.controller;
    file.ik = spec.ik;
    file.waypoints = spec.waypoints;
    file.derivation = spec.derivation;
    // Problems of the sections this file adds are this file's; the others are located at
    // their URDF elements.
    let added = ["name", "controller", "ik", "waypoints", "derivation"];
    match validate::validate(imported.file, source) {
        Err(ModelError::Invalid { path, problems })
            if problems
                .iter()
                .any(|p| added.iter().any(|a| p.field.starts_with(a))) =>
        {
            Err(ModelError::Invalid { path, problems })
        }
        Err(ModelError::Invalid { problems, .. }) => Err(ModelError::Urdf {
            path: shown,
            problems: problems
                .into_iter()
                .map(|p| locate(&imported.locations, p))
                .collect(),
        }),
        other => other,
    }
}

/// A problem with the selection (an option of the import) is one of this file's fields.
fn on_ron(e: ModelError, source: &str) -> ModelError {
    match e {
        ModelError::Invalid { problems, .. } => ModelError::Invalid {
            path: source.to_string(),
            problems,
        },
        other => other,
    }
}

/// `relative` beside the file `source` (relative to the working directory when `source` has
/// no directory).
fn beside(source: &str, relative: &str) -> PathBuf {
    match Path::new(source).parent() {
        Some(dir) => dir.join(relative),
        None => PathBuf::from(relative),
    }
}

fn ron_options() -> ron::Options {
    ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
}
