//! One run of `armgen report` on the built-in paper's arm, shared by the tests that read the
//! report (the CLI's files, the verdict, the plots): the run takes seconds of simulation and
//! tuning, and the three used to make one each. The firmware-in-the-loop section comes from
//! `armgen-hil MODEL --report` (tools/hil, tested there): here a stand-in that echoes its
//! arguments shows the wiring.

use std::path::PathBuf;
use std::process::Command;
use std::sync::OnceLock;

const WORKSPACE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/..");

/// What the run wrote.
pub struct PaperReport {
    /// Every file of the output directory (name, text), sorted by name.
    pub files: Vec<(String, String)>,
}

impl PaperReport {
    /// A written file's text.
    pub fn file(&self, name: &str) -> &str {
        &self
            .files
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("the report wrote no `{name}`"))
            .1
    }

    /// report.md.
    pub fn markdown(&self) -> &str {
        self.file("report.md")
    }
}

/// The run, made on first use; it panics (failing each test that reads it) when `armgen
/// report` fails.
pub fn paper_report() -> &'static PaperReport {
    static RUN: OnceLock<PaperReport> = OnceLock::new();
    RUN.get_or_init(|| {
        // Cargo's per-target scratch directory, so that nothing is left in the system's.
        let root = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("paper-report");
        let _ = std::fs::remove_dir_all(&root);
        let out = root.join("armgen-report");
        std::fs::create_dir_all(&root).unwrap();
        let fake = root.join("fake-armgen-hil");
        std::fs::write(
            &fake,
            "#!/bin/sh\necho \"stand-in section for $(basename \"$1\") $2\"\n",
        )
        .unwrap();
        use std::os::unix::fs::PermissionsExt as _;
        std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_armgen"))
            .args(["report", "--out", out.to_str().unwrap(), "--quiet"])
            .env("ARMGEN_HIL", &fake)
            .current_dir(WORKSPACE)
            .output()
            .expect("armgen runs");
        assert!(
            o.status.success(),
            "armgen report failed: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let mut files: Vec<(String, String)> = std::fs::read_dir(&out)
            .expect("the output directory")
            .map(|entry| {
                let path = entry.unwrap().path();
                let name = path.file_name().unwrap().to_str().unwrap().to_string();
                let text = std::fs::read_to_string(&path)
                    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                (name, text)
            })
            .collect();
        files.sort();
        let _ = std::fs::remove_dir_all(&root);
        PaperReport { files }
    })
}
