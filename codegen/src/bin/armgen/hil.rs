//! The firmware-in-the-loop runner, `armgen-hil`, found and run as a subprocess for the
//! report's section: `armgen-hil MODEL --report` prints the section's Markdown. The only code
//! of the binary that starts another program or searches PATH.

use std::path::{Path, PathBuf};

/// The runner's file name.
const RUNNER: &str = "armgen-hil";

/// The runner: $ARMGEN_HIL, else the one beside this executable, else the one on PATH.
fn runner() -> Option<PathBuf> {
    if let Some(exe) = std::env::var_os("ARMGEN_HIL") {
        return Some(PathBuf::from(exe));
    }
    let file = format!("{RUNNER}{}", std::env::consts::EXE_SUFFIX);
    let beside = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent().map(|d| d.join(&file)))
        .filter(|b| b.is_file());
    beside.or_else(|| which::which(RUNNER).ok())
}

/// The report's firmware-in-the-loop section for the model at `model`, or for the built-in
/// model `builtin` (handed to the runner as a file in a temporary directory); Err says why
/// there is none.
pub fn report_section(model: Option<&Path>, builtin: &str) -> Result<String, String> {
    let exe =
        runner().ok_or("`armgen-hil` was not found ($ARMGEN_HIL, beside armgen, or on PATH)")?;
    // Removed when dropped, after the runner is done with it.
    let scratch;
    let path = match model {
        Some(p) => p.to_path_buf(),
        None => {
            scratch = tempfile::Builder::new()
                .prefix("armgen-report-")
                .tempdir()
                .map_err(|e| format!("a temporary directory: {e}"))?;
            let p = scratch.path().join("sofyan3dof.ron");
            std::fs::write(&p, builtin).map_err(|e| format!("{}: {e}", p.display()))?;
            p
        }
    };
    let out = std::process::Command::new(&exe)
        .arg(&path)
        .arg("--report")
        .output()
        .map_err(|e| format!("{} cannot be run ({e})", exe.display()))?;
    if out.status.success() {
        Ok(String::from_utf8_lossy(&out.stdout).into_owned())
    } else {
        let err = String::from_utf8_lossy(&out.stderr);
        Err(format!(
            "{} failed: {}",
            exe.display(),
            err.lines().next().unwrap_or("no message")
        ))
    }
}
