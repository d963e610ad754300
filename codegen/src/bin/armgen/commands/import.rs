//! `armgen import`: a URDF file read, validated and written as a RON model.

use std::path::PathBuf;

use crate::common::{note, output_error, Failure, Outcome};

/// Import a URDF file as a RON model: fixed joints merged, unsupported features refused.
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
    /// Mimic joints: couple (default; a coupled coordinate, not a degree of freedom) or lock
    /// (fixed at their offset).
    #[arg(long, value_enum, default_value = "couple")]
    mimic: MimicFlag,
}

/// `--mimic`: how `<mimic>` joints are modelled.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum MimicFlag {
    /// q_m = multiplier · q_leader + offset, not a degree of freedom.
    Couple,
    /// Fixed at the offset, merged like a fixed joint.
    Lock,
}

/// Reads and validates the URDF file, writes the RON model (atomically, only when it
/// changed) and says on stderr what it wrote.
pub fn exec(args: Args) -> Outcome {
    let Args {
        urdf,
        out,
        tool,
        mimic,
    } = args;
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
    let imported = arm_codegen::model::urdf::import(
        &text,
        &shown,
        &arm_codegen::model::urdf::ImportOptions {
            mimic: match mimic {
                MimicFlag::Couple => arm_codegen::model::urdf::MimicMode::Couple,
                MimicFlag::Lock => arm_codegen::model::urdf::MimicMode::Lock,
            },
            ..arm_codegen::model::urdf::ImportOptions::with_tool(tool.as_deref())
        },
    )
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
    Ok(String::new())
}
