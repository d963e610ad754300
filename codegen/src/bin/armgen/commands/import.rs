//! `armgen import`: a URDF file read, validated and written as a RON model.

use std::path::PathBuf;

use crate::common::{note, output_error, print_warnings, strict, Failure, Outcome};

/// Import a URDF file as a RON model: fixed joints merged, unsupported features refused, the
/// warnings printed (and written into the RON file as comments).
#[derive(clap::Args)]
pub struct Args {
    /// The URDF file.
    urdf: PathBuf,
    /// Where to write the RON model.
    #[arg(long)]
    out: PathBuf,
    /// The link of the end effector (default: the deepest link; see README).
    #[arg(long)]
    tool: Option<String>,
}

/// Reads and validates the URDF file, writes the RON model (atomically, only when it
/// changed) and says on stderr what it wrote.
pub fn exec(args: Args) -> Outcome {
    let Args { urdf, out, tool } = args;
    let shown = urdf.display().to_string();
    let text = std::fs::read_to_string(&urdf).map_err(|e| {
        Failure::input(
            arm_codegen::model::ModelError::Io {
                path: shown.clone(),
                message: e.to_string(),
            }
            .to_string(),
        )
    })?;
    let options = arm_codegen::model::urdf::ImportOptions {
        strict: strict(),
        ..arm_codegen::model::urdf::ImportOptions::with_tool(tool.as_deref())
    };
    let imported = arm_codegen::model::urdf::import(&text, &shown, &options)
        .map_err(|e| Failure::input(e.to_string()))?;
    let ron = imported.to_ron();
    let model = imported
        .into_model()
        .map_err(|e| Failure::input(e.to_string()))?;
    arm_codegen::write_if_changed(&out, &ron).map_err(|e| output_error(&out, &e))?;
    note(&format!(
        "wrote {}: {} ({} DOF, {} links, end effector on `{}`)\n",
        out.display(),
        model.name,
        model.dof(),
        model.links.len(),
        model.links[model.end_effector.0].name
    ));
    for n in model.snapped_rotations() {
        note(&format!("{n}\n"));
    }
    print_warnings(&model.warnings);
    Ok(String::new())
}
