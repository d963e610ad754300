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
    /// Leave out the controller section and waypoints that are otherwise scaffolded from the
    /// joint limits (operating point, Bryson weights, law, sample period, reachable waypoints).
    #[arg(long)]
    no_controller: bool,
    #[command(flatten)]
    selection: Selection,
}

/// The part of the tree to import (see the URDF section of the README).
#[derive(clap::Args)]
struct Selection {
    /// Keep only the links below this one; it becomes the fixed base (default: the tree's root).
    #[arg(long, value_name = "LINK")]
    root: Option<String>,
    /// Keep only the joints on the chain from the root to this link; the rest of the tree
    /// below the root is held at 0 and merged as fixed mass.
    #[arg(long, value_name = "LINK")]
    tip: Option<String>,
    /// Joints held at a value (rad or m) and merged like fixed joints, e.g. `--lock a=0.3,b=0`.
    #[arg(long, value_name = "JOINT=VALUE,…", value_delimiter = ',', value_parser = parse_lock)]
    lock: Vec<(String, f64)>,
    /// Mimic joints: couple (default; a coupled coordinate, not a degree of freedom) or lock
    /// (fixed at their offset).
    #[arg(long, value_enum, default_value = "couple")]
    mimic: MimicFlag,
}

/// `JOINT=VALUE`.
fn parse_lock(text: &str) -> Result<(String, f64), String> {
    let (joint, value) = text
        .split_once('=')
        .ok_or_else(|| format!("`{text}` is not JOINT=VALUE"))?;
    let value: f64 = value.trim().parse().map_err(|_| {
        format!("the value of `{joint}` must be a number (rad or m), got `{value}`")
    })?;
    Ok((joint.trim().to_string(), value))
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
        no_controller,
        selection,
    } = args;
    let options = arm_codegen::model::urdf::ImportOptions {
        root: selection.root,
        tip: selection.tip,
        lock: selection.lock,
        strict: strict(),
        mimic: match selection.mimic {
            MimicFlag::Couple => arm_codegen::model::urdf::MimicMode::Couple,
            MimicFlag::Lock => arm_codegen::model::urdf::MimicMode::Lock,
        },
        ..arm_codegen::model::urdf::ImportOptions::with_tool(tool.as_deref())
    };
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
    let imported = arm_codegen::model::urdf::import(&text, &shown, &options)
        .map_err(|e| Failure::input(e.to_string()))?;
    let model = imported
        .clone()
        .into_model()
        .map_err(|e| Failure::input(e.to_string()))?;
    let (ron, model) = if no_controller {
        (imported.to_ron(), model)
    } else {
        with_controller(&imported, model, &out)?
    };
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

/// The RON text with a scaffolded controller section and waypoints, checked to load back
/// (a failure is armgen's bug, exit 1); the model returned is the import's.
fn with_controller(
    imported: &arm_codegen::model::urdf::UrdfImport,
    model: arm_codegen::model::Model,
    out: &std::path::Path,
) -> Result<(String, arm_codegen::model::Model), Failure> {
    let lowered = arm_codegen::program::Lowered::new(model);
    let scaffold = arm_codegen::control::scaffold::scaffold(&lowered);
    let ron = arm_codegen::control::scaffold::to_ron(imported, &scaffold);
    if let Err(e) = arm_codegen::model::Model::parse(&ron, &out.display().to_string()) {
        return Err(Failure::internal(format!(
            "error: the scaffolded controller section does not load back (a bug in armgen): {e}"
        )));
    }
    Ok((ron, lowered.model))
}
