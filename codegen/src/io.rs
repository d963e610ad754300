//! Writing generated files: only when their text changed (so build scripts do not touch
//! timestamps needlessly), and all or nothing (a temporary file beside each target, renamed
//! over it when every one is complete), so a reader never sees a half-written file and a
//! failed write changes no target.

use std::io::Write;
use std::path::{Path, PathBuf};

use tempfile::{NamedTempFile, TempPath};

/// Writes `text` to `path` unless the file already holds exactly that text. Returns whether
/// it wrote. See [`write_all_or_nothing`].
pub fn write_if_changed(path: &Path, text: &str) -> std::io::Result<bool> {
    let written = write_all_or_nothing(&[(path, text)]).map_err(|(_, e)| e)?;
    Ok(written[0])
}

/// Writes a set of files all or nothing: each text goes to a temporary file beside its target
/// (files that already hold their text are left alone); only when every temporary file is
/// complete are they renamed over their targets. On any failure the temporary files are
/// removed and no target has changed (unless a rename itself fails part-way, which leaves the
/// targets renamed before it written); the error names the path that failed. Two entries
/// with the same path are refused before anything is written. Returns, per file, whether it
/// was written.
pub fn write_all_or_nothing(
    files: &[(&Path, &str)],
) -> Result<Vec<bool>, (PathBuf, std::io::Error)> {
    refuse_repeated_paths(files)?;
    let mut pending: Vec<(TempPath, &Path)> = Vec::new();
    let mut written = Vec::with_capacity(files.len());
    for &(path, text) in files {
        if std::fs::read(path).is_ok_and(|old| old == text.as_bytes()) {
            written.push(false);
            continue;
        }
        // Dropping `pending` on return removes every temporary file written so far.
        let tmp = temporary_beside(path, text).map_err(|e| (path.to_path_buf(), e))?;
        pending.push((tmp, path));
        written.push(true);
    }
    for (tmp, path) in pending {
        tmp.persist(path)
            .map_err(|e| (path.to_path_buf(), e.error))?;
    }
    Ok(written)
}

/// `text` in a new temporary file in `path`'s directory (so the rename stays on one file
/// system), named after `path` and hidden (`.name.XXXXXX.tmp`).
fn temporary_beside(path: &Path, text: &str) -> std::io::Result<TempPath> {
    if path.is_dir() {
        return Err(std::io::Error::other("is a directory, not a file"));
    }
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut file = tempfile::Builder::new()
        .prefix(&format!(".{name}."))
        .suffix(".tmp")
        .tempfile_in(dir)?;
    file.write_all(text.as_bytes())?;
    file.as_file().sync_data().ok();
    Ok(NamedTempFile::into_temp_path(file))
}

/// Whether two paths name one file, whether or not it exists yet: their directories are
/// resolved (`x`, `./x` and `sub/../x` are the same file), their file names compared. A
/// path without a file name (`.`, `..`) is compared as written; a missing directory too.
pub fn same_file(a: &Path, b: &Path) -> bool {
    let identity = |p: &Path| -> PathBuf {
        let dir = match p.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        match (std::fs::canonicalize(dir), p.file_name()) {
            (Ok(dir), Some(name)) => dir.join(name),
            _ => p.to_path_buf(),
        }
    };
    identity(a) == identity(b)
}

/// The first path given twice ([`same_file`]), as an error: the second write would replace
/// the first.
fn refuse_repeated_paths(files: &[(&Path, &str)]) -> Result<(), (PathBuf, std::io::Error)> {
    for (k, (a, _)) in files.iter().enumerate() {
        if files[..k].iter().any(|(b, _)| same_file(a, b)) {
            return Err((
                a.to_path_buf(),
                std::io::Error::other("is given for two outputs; give each output its own file"),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_path_given_twice_is_refused_before_anything_is_written() {
        let dir = tempfile::tempdir().unwrap();
        let x = dir.path().join("x");
        std::fs::write(&x, "old").unwrap();
        let same = dir.path().join(".").join("x");
        let err = write_all_or_nothing(&[(&x, "a"), (&same, "b")]).unwrap_err();
        assert_eq!(err.0, same);
        assert_eq!(std::fs::read_to_string(&x).unwrap(), "old");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            1,
            "no temporary file left"
        );
    }

    #[test]
    fn same_file_resolves_directories_not_spellings_of_a_name() {
        let dir = tempfile::tempdir().unwrap();
        let x = dir.path().join("x");
        std::fs::create_dir(dir.path().join("sub")).unwrap();
        assert!(same_file(&x, &dir.path().join("sub/../x")));
        assert!(same_file(&x, &dir.path().join(".").join("x")));
        assert!(!same_file(&x, &dir.path().join("y")));
        assert!(!same_file(Path::new("."), Path::new("..")));
    }

    #[test]
    fn a_failed_write_changes_no_target_and_leaves_no_temporary_file() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a");
        std::fs::write(&a, "old").unwrap();
        let missing = dir.path().join("no/such/dir/b");
        let err = write_all_or_nothing(&[(&a, "new"), (&missing, "b")]).unwrap_err();
        assert_eq!(err.0, missing);
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "old");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        assert_eq!(
            write_all_or_nothing(&[(&a, "new"), (&a.with_file_name("c"), "c")]).unwrap(),
            vec![true, true]
        );
        assert!(!write_if_changed(&a, "new").unwrap());
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "new");
    }
}
