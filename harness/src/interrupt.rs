//! What the program leaves behind when it is interrupted (Ctrl-C, or a `kill`): nothing.
//!
//! A signal ends the process without running destructors, so the temporary folders and
//! files that are otherwise removed when they are dropped (an unpacked FMU, the staged
//! result files beside their targets, a report being assembled, a build's staging folder)
//! stayed behind: every interrupted run left a 1.4 MB unpacked FMU in the system's
//! temporary directory. Each of them is [`register`]ed while it exists; the handler that
//! [`install`] sets removes every registered path, says so, and ends with exit status 130.
//!
//! Only the `hangoff` program installs the handler; as a library (and in the tests) the
//! registry is kept but nothing listens for signals.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

/// The paths to remove on a signal, each with the key its [`Registered`] guard holds.
static LIVE: Mutex<Vec<(u64, PathBuf)>> = Mutex::new(Vec::new());
static NEXT: AtomicU64 = AtomicU64::new(0);

/// Exit status of an interrupted run (128 + SIGINT, the shells' convention).
pub const EXIT_INTERRUPTED: i32 = 130;

/// A path kept in the registry while this lives: drop it when the path has gone (or has been
/// moved into place as a result, which an interruption must not delete).
#[derive(Debug)]
pub struct Registered(u64);

impl Drop for Registered {
    fn drop(&mut self) {
        let mut live = LIVE.lock().unwrap_or_else(|e| e.into_inner());
        live.retain(|(key, _)| *key != self.0);
    }
}

/// Remove `path` (a file or a folder) if the program is interrupted while the guard lives.
pub fn register(path: &Path) -> Registered {
    let key = NEXT.fetch_add(1, Ordering::Relaxed);
    LIVE.lock().unwrap_or_else(|e| e.into_inner()).push((key, path.to_path_buf()));
    Registered(key)
}

/// A temporary folder that goes when it is dropped (as the [`tempfile::TempDir`] it holds
/// does) or when the program is interrupted.
#[derive(Debug)]
pub struct TempDir {
    // Field order is drop order: the folder first, then its registration.
    dir: tempfile::TempDir,
    _registered: Registered,
}

impl From<tempfile::TempDir> for TempDir {
    fn from(dir: tempfile::TempDir) -> Self {
        let _registered = register(dir.path());
        TempDir { dir, _registered }
    }
}

impl TempDir {
    /// A fresh folder in the system's temporary directory (`TMPDIR` if set).
    pub fn new() -> std::io::Result<TempDir> {
        tempfile::tempdir().map(TempDir::from)
    }

    pub fn path(&self) -> &Path {
        self.dir.path()
    }
}

/// The paths registered now (for tests and for the handler).
pub fn registered() -> Vec<PathBuf> {
    LIVE.lock().unwrap_or_else(|e| e.into_inner()).iter().map(|(_, p)| p.clone()).collect()
}

/// Remove these paths, folders with what they hold; what is already gone, or cannot be
/// removed, is passed over (the program is ending either way).
fn remove(paths: &[PathBuf]) {
    for path in paths {
        let _ = if path.is_dir() { std::fs::remove_dir_all(path) } else { std::fs::remove_file(path) };
    }
}

/// Set the handler for SIGINT, SIGTERM and SIGHUP: remove every registered path and end
/// with [`EXIT_INTERRUPTED`] and "error: interrupted". Standard error stays locked from the
/// message to the exit, so that an error the work in progress meets when its files vanish
/// is not printed after it.
pub fn install() -> Result<(), ctrlc::Error> {
    ctrlc::set_handler(|| {
        use std::io::Write as _;
        let mut err = std::io::stderr().lock();
        let _ = writeln!(err, "error: interrupted; the run's temporary files are removed (a result file is written whole or not at all)");
        remove(&registered());
        std::process::exit(EXIT_INTERRUPTED);
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_path_is_registered_while_its_guard_lives_and_removed_with_what_it_holds() {
        let dir = tempfile::tempdir().unwrap();
        let folder = dir.path().join("unpacked");
        std::fs::create_dir_all(folder.join("binaries")).unwrap();
        std::fs::write(folder.join("binaries/x.so"), b"x").unwrap();
        let file = dir.path().join(".staged.csv");
        std::fs::write(&file, b"time\n").unwrap();
        let kept = dir.path().join("kept.csv");
        std::fs::write(&kept, b"time\n").unwrap();
        let (a, b) = (register(&folder), register(&file));
        {
            // A guard dropped takes its path out of the registry: it is not removed.
            let _gone = register(&kept);
        }
        // (Other tests of this process register their own paths meanwhile: only these are
        // looked at, and removed.)
        let mine: Vec<PathBuf> = registered().into_iter().filter(|p| p.starts_with(dir.path())).collect();
        assert_eq!(mine, [folder.clone(), file.clone()]);
        remove(&mine);
        assert!(!folder.exists() && !file.exists() && kept.exists());
        drop((a, b));
        assert!(!registered().iter().any(|p| p.starts_with(dir.path())));
        // Removing again what is gone passes over it.
        remove(&mine);
    }
}
