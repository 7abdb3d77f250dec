//! Writing a command's result files: each is written to a temporary file beside its target
//! and renamed into place, all of a command's files together once every one of them is
//! written, so that a failure (a missing directory for the last file, a figure that cannot
//! be drawn) leaves none of them behind looking complete.
//!
//! Rules every result file follows:
//! - an existing target that is not a regular file (a directory, `/dev/null`, a device) is
//!   refused: renaming onto it would replace the device node when run as root;
//! - a result file is an ordinary file with the permissions any new file of the user's gets
//!   (0666 less the umask and as the folder's default ACL says: 0644 with the usual 022,
//!   private with 077), not a temporary file's 0600: it is created with mode 0666 and the
//!   kernel applies the rest.

use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use tempfile::TempPath;

/// Result files staged beside their targets, moved into place by [`Staged::commit`];
/// dropped uncommitted, the temporary files are removed.
#[derive(Default)]
pub struct Staged {
    /// Each temporary file, its target, and its registration for removal should the program
    /// be interrupted ([`crate::interrupt`]).
    files: Vec<(TempPath, PathBuf, crate::interrupt::Registered)>,
}

impl Staged {
    pub fn new() -> Self {
        Staged::default()
    }

    /// A temporary path beside `target`, with its extension (a figure's format follows
    /// it), for the caller to write the file's content to. Fails now when the target's
    /// directory does not exist or cannot be written, or the target is not a regular file.
    pub fn path_for(&mut self, target: &Path) -> Result<PathBuf> {
        check_target(target)?;
        let dir = folder_of(target);
        let suffix = target.extension().map(|e| format!(".{}", e.to_string_lossy())).unwrap_or_default();
        let mut builder = tempfile::Builder::new();
        builder.prefix(".hangoff-").suffix(&suffix);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            builder.permissions(std::fs::Permissions::from_mode(0o666));
        }
        let file = builder
            .tempfile_in(dir)
            .map_err(|e| anyhow!("{}: cannot be written: {}", target.display(), why_not_writable(dir, &e)))?;
        let path = file.into_temp_path();
        let staged = path.to_path_buf();
        let registered = crate::interrupt::register(&staged);
        self.files.push((path, target.to_path_buf(), registered));
        Ok(staged)
    }

    /// Stage `text` as the content of `target`.
    pub fn text(&mut self, target: &Path, text: &str) -> Result<()> {
        let path = self.path_for(target)?;
        std::fs::write(&path, text).with_context(|| format!("{}: writing", target.display()))
    }

    /// Move every staged file into place, in the order staged. Each is flushed to disk
    /// first, so that after a crash a file that has its final name also has its content.
    pub fn commit(self) -> Result<()> {
        for (path, ..) in &self.files {
            std::fs::File::open(path).and_then(|f| f.sync_all()).with_context(|| format!("{}: flushing to disk", path.display()))?;
        }
        // The renames: an interruption waits until they are all done, and none starts once
        // the program is interrupted.
        let _committing = crate::interrupt::committing();
        for (path, target, _registered) in self.files {
            path.persist(&target).map_err(|e| anyhow!("{}: {}", target.display(), e.error))?;
        }
        Ok(())
    }
}

/// Why a file could not be created in `dir`, said of the folder: the io error itself names
/// the temporary file (which the user never asked for), or says "File exists" of a folder
/// that a file is in the way of.
pub fn why_not_writable(dir: &Path, error: &std::io::Error) -> String {
    match nearest_existing(dir) {
        Some(a) if !a.is_dir() => format!("{} is a file, not a folder", a.display()),
        Some(a) if a != dir => format!("the folder {} does not exist", dir.display()),
        _ => match error.kind() {
            std::io::ErrorKind::NotFound => format!("the folder {} takes no new files", dir.display()),
            kind => std::io::Error::from(kind).to_string(),
        },
    }
}

/// The folder a result file goes into ("." for a bare file name).
pub fn folder_of(target: &Path) -> &Path {
    match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// The first of `dir` and its ancestors that exists. A relative path's last ancestor is the
/// empty path, which is the working folder (".").
fn nearest_existing(dir: &Path) -> Option<&Path> {
    dir.ancestors().map(|a| if a.as_os_str().is_empty() { Path::new(".") } else { a }).find(|a| a.exists())
}

/// Refuse, before a long computation, a result that could not be written where asked, for
/// a command that creates its result's missing folders (`build-fmu`): the nearest existing
/// of the folder and its ancestors must be a folder that takes a new file. Says why as
/// [`Staged::path_for`] does.
pub fn check_creatable(target: &Path) -> Result<()> {
    let existing = nearest_existing(folder_of(target)).unwrap_or(Path::new("."));
    let probe = if existing.is_dir() {
        tempfile::Builder::new().prefix(".hangoff-").tempfile_in(existing).map(drop)
    } else {
        Err(std::io::Error::from(std::io::ErrorKind::NotADirectory))
    };
    probe.map_err(|e| anyhow!("{}: cannot be written: {}", target.display(), why_not_writable(existing, &e)))
}

/// Write one result file atomically ([`Staged`] with one file).
pub fn write_atomic(target: &Path, text: &str) -> Result<()> {
    let mut staged = Staged::new();
    staged.text(target, text)?;
    staged.commit()
}

/// Refuse a target that exists and is not a regular file.
pub fn check_target(target: &Path) -> Result<()> {
    match std::fs::metadata(target) {
        Ok(m) if !m.is_file() => bail!("{}: exists and is not a regular file; a result is written only to a new or an ordinary file", target.display()),
        _ => Ok(()),
    }
}

/// Refuse a result file that is one of the command's inputs (or another of its results):
/// writing it would destroy what the command reads, or one result the other.
pub fn distinct(target: &Path, others: &[(&str, &Path)]) -> Result<()> {
    let same = |a: &Path, b: &Path| match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(x), Ok(y)) => x == y,
        _ => std::path::absolute(a).ok() == std::path::absolute(b).ok(),
    };
    for (what, other) in others {
        if same(target, other) {
            bail!("{}: is also the {what}; write the result to another file", target.display());
        }
    }
    Ok(())
}

/// Refuse, before a command computes anything, result files that are one of its inputs or
/// the same file as another of its results (by any spelling of the path), and targets that
/// are not regular files. `None` entries (options not given) are left out.
pub fn check_outputs(outputs: &[(&str, Option<&Path>)], inputs: &[(&str, Option<&Path>)]) -> Result<()> {
    fn given<'a>(list: &[(&'a str, Option<&'a Path>)]) -> Vec<(&'a str, &'a Path)> {
        list.iter().filter_map(|&(what, p)| p.map(|p| (what, p))).collect()
    }
    let (outputs, inputs) = (given(outputs), given(inputs));
    for (i, &(_, target)) in outputs.iter().enumerate() {
        check_target(target)?;
        let others: Vec<(&str, &Path)> = inputs.iter().chain(&outputs[i + 1..]).copied().collect();
        distinct(target, &others)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_folder_is_named_missing_also_on_a_relative_path() {
        let not_found = std::io::Error::from(std::io::ErrorKind::NotFound);
        // A relative path's ancestors end in the empty path (the working folder), which
        // `exists()` calls missing: that once gave "takes no new files".
        for dir in ["no_such_folder_for_hangoff", "no_such_folder_for_hangoff/below"] {
            assert_eq!(why_not_writable(Path::new(dir), &not_found), format!("the folder {dir} does not exist"));
        }
        let file = tempfile::NamedTempFile::new().unwrap();
        let below = file.path().join("x");
        assert_eq!(why_not_writable(&below, &not_found), format!("{} is a file, not a folder", file.path().display()));
    }
}
