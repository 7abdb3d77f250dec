//! What the program leaves behind when it is interrupted (Ctrl-C, `kill`, a lost terminal):
//! no temporary files, and no half-moved results.
//!
//! A signal ends the process without running destructors, so the temporary folders and
//! files that are otherwise removed when they are dropped (an unpacked FMU, the staged
//! result files beside their targets, a report being assembled, a build's staging folder)
//! stayed behind: every interrupted run left a 1.4 MB unpacked FMU in the system's
//! temporary directory. Each of them is [`register`]ed while it exists, and a child process
//! that must not outlive the program (the cargo build of an FMU) with
//! [`register_child_group`].
//!
//! [`install`] handles SIGINT, SIGTERM and SIGHUP on a thread of its own: it marks the
//! program interrupted (no move of results into place starts after that, and `main` does
//! not return), waits for a move that has begun ([`committing`]: a command's result files
//! are moved together, and a report replaces its predecessor whole), removes every
//! registered path, stops the registered children, says "interrupted" (unless standard
//! error cannot take it at once), and ends the process *by the same signal* with its
//! default action. So the exit status is the signal's (130, 143, 129 as shells show them),
//! and a shell script's loop stops at Ctrl-C as it does for any other program (bash goes
//! on after a child that merely exits). Each wait is bounded (5 s), so that a program stuck
//! on a full disk or a blocked terminal can still be interrupted. A signal the program was
//! started with ignored (`nohup`, a background job of a non-interactive shell) stays
//! ignored.
//!
//! The panic hook that ends the program when standard output cannot be written (a full
//! disk) calls [`clean_up`] too. What is not covered: SIGKILL and the out-of-memory killer
//! (nothing runs), and a broken pipe on standard output: SIGPIPE keeps its default, so
//! `hangoff ... | head` ends quietly. `inspect` and `simulate` remove their unpacked FMU
//! before they print (a test closes the pipe on them); a command that printed while it
//! still had one unpacked would leave it behind. A thread caught between creating a
//! temporary file and registering it (a moment) leaves that file.
//!
//! Only the `hangoff` program installs the handler; as a library (and in the tests) the
//! registry is kept but nothing listens for signals.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// What to clean up on a signal, each with the key its [`Registered`] guard holds.
static LIVE: Mutex<Vec<(u64, Entry)>> = Mutex::new(Vec::new());
static NEXT: AtomicU64 = AtomicU64::new(0);
/// Held while results are moved into place ([`committing`]).
static COMMIT: Mutex<()> = Mutex::new(());
/// Set first by [`clean_up`] (the handler's, or the panic hook's): from then on nothing is
/// moved into place.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);
/// How long the handler waits for a lock a working thread holds.
const WAIT: Duration = Duration::from_secs(5);

#[derive(Debug, Clone)]
enum Entry {
    Path(PathBuf),
    Group(u32),
}

/// An entry kept in the registry while this lives: drop it when the path has gone (or has
/// been moved into place as a result, which an interruption must not delete) or the child
/// has ended.
#[derive(Debug)]
pub struct Registered(u64);

impl Drop for Registered {
    fn drop(&mut self) {
        lock(&LIVE).retain(|(key, _)| *key != self.0);
    }
}

fn lock<T>(m: &'static Mutex<T>) -> MutexGuard<'static, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

fn add(entry: Entry) -> Registered {
    let key = NEXT.fetch_add(1, Ordering::Relaxed);
    lock(&LIVE).push((key, entry));
    Registered(key)
}

/// Remove `path` (a file or a folder) if the program is interrupted while the guard lives.
pub fn register(path: &Path) -> Registered {
    add(Entry::Path(path.to_path_buf()))
}

/// Stop the process group `pgid` (SIGTERM), a child started as the leader of a group of
/// its own, if the program is interrupted while the guard lives: its own children (cargo's
/// rustc) go with it, which they do not when only the child is signalled.
pub fn register_child_group(pgid: u32) -> Registered {
    add(Entry::Group(pgid))
}

/// Hold this while moving results into place: a signal waits for it (up to 5 s), so that a
/// command's result files are all new or all old, never some of each. Once the program is
/// interrupted it does not return: the thread waits for the process to end.
pub fn committing() -> MutexGuard<'static, ()> {
    let guard = lock(&COMMIT);
    if INTERRUPTED.load(Ordering::SeqCst) {
        drop(guard);
        wait_for_the_end();
    }
    guard
}

/// Return only if the program has not been interrupted (`main` calls this before it
/// returns, so that an interrupted run does not end with status 0 after all).
pub fn unless_interrupted() {
    if INTERRUPTED.load(Ordering::SeqCst) {
        wait_for_the_end();
    }
}

/// Wait for the handler (or the panic hook) to end the process.
fn wait_for_the_end() -> ! {
    loop {
        std::thread::park();
    }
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

/// The paths registered now (what a test looks at).
#[cfg(test)]
fn registered() -> Vec<PathBuf> {
    lock(&LIVE)
        .iter()
        .filter_map(|(_, e)| match e {
            Entry::Path(p) => Some(p.clone()),
            Entry::Group(_) => None,
        })
        .collect()
}

/// Remove these paths, folders with what they hold; what is already gone, or cannot be
/// removed, is passed over (the program is ending either way). A folder that a working
/// thread is still filling may not be empty at the first try, so it gets a second.
fn remove(entries: &[Entry]) {
    for entry in entries {
        match entry {
            Entry::Path(path) if path.is_dir() => {
                if std::fs::remove_dir_all(path).is_err() {
                    let _ = std::fs::remove_dir_all(path);
                }
            }
            Entry::Path(path) => {
                let _ = std::fs::remove_file(path);
            }
            Entry::Group(pgid) => {
                if let Ok(pgid) = libc::pid_t::try_from(*pgid) {
                    // SAFETY: kill(2) with a negative pid signals that process group; no
                    // memory is involved.
                    unsafe { libc::kill(-pgid, libc::SIGTERM) };
                }
            }
        }
    }
}

/// What [`clean_up`] holds until the process ends.
pub struct Held {
    _commit: Option<MutexGuard<'static, ()>>,
    _live: Option<MutexGuard<'static, Vec<(u64, Entry)>>>,
}

/// `m` locked, waiting at most [`WAIT`]; `None` if a thread holds it that long.
fn lock_within<T>(m: &'static Mutex<T>) -> Option<MutexGuard<'static, T>> {
    let deadline = Instant::now() + WAIT;
    loop {
        match m.try_lock() {
            Ok(g) => return Some(g),
            Err(std::sync::TryLockError::Poisoned(e)) => return Some(e.into_inner()),
            Err(std::sync::TryLockError::WouldBlock) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(10)),
            Err(std::sync::TryLockError::WouldBlock) => return None,
        }
    }
}

/// Clean up for an ending program: mark it interrupted, wait (at most 5 s) for a move into
/// place that has begun, then keep the registry locked (a thread still working blocks when
/// it registers anything more) and remove what it holds. Hold what it returns until the
/// process ends. Neither wait is unbounded: a thread stuck on a full disk or a blocked
/// terminal with a lock held must not make the program impossible to end.
pub fn clean_up() -> Held {
    INTERRUPTED.store(true, Ordering::SeqCst);
    let commit = lock_within(&COMMIT);
    let live = lock_within(&LIVE);
    if let Some(live) = &live {
        let entries: Vec<Entry> = live.iter().map(|(_, e)| e.clone()).collect();
        remove(&entries);
    }
    Held { _commit: commit, _live: live }
}

/// Whether `signal` is ignored now (as `nohup` leaves SIGHUP for the program it starts).
fn ignored(signal: libc::c_int) -> bool {
    // SAFETY: sigaction(2) with a null new action only reads the present one into `old`,
    // a zeroed sigaction it may fill.
    unsafe {
        let mut old: libc::sigaction = std::mem::zeroed();
        libc::sigaction(signal, std::ptr::null(), &mut old) == 0 && old.sa_sigaction == libc::SIG_IGN
    }
}

/// Write `text` to standard error without taking its lock (a thread blocked writing to a
/// full pipe holds it), and only if it can be written within 0.1 s: the handler must not
/// block on a paused pager or a stopped terminal.
fn say(text: &str) {
    let mut fd = libc::pollfd { fd: 2, events: libc::POLLOUT, revents: 0 };
    // SAFETY: poll(2) on one valid pollfd; write(2) on file descriptor 2 from a valid
    // buffer of that length (a short write is left short).
    unsafe {
        if libc::poll(&mut fd, 1, 100) == 1 && fd.revents & libc::POLLOUT != 0 {
            libc::write(2, text.as_ptr().cast(), text.len());
        }
    }
}

/// Handle SIGINT, SIGTERM and SIGHUP as the module docs say (those not ignored at start).
pub fn install() -> std::io::Result<()> {
    use signal_hook::consts::signal::{SIGHUP, SIGINT, SIGTERM};
    let wanted: Vec<libc::c_int> = [SIGINT, SIGTERM, SIGHUP].into_iter().filter(|&s| !ignored(s)).collect();
    if wanted.is_empty() {
        return Ok(());
    }
    let mut signals = signal_hook::iterator::Signals::new(&wanted)?;
    std::thread::Builder::new().name("interrupt".into()).spawn(move || {
        if let Some(signal) = signals.forever().next() {
            let _held = clean_up();
            say("error: interrupted; the run's temporary files are removed (a result file is written whole or not at all)\n");
            // End by the signal itself (its default action), so that whoever started the
            // program sees it was interrupted. For these signals it does not return (it
            // falls back on abort).
            let _ = signal_hook::low_level::emulate_default_handler(signal);
        }
    })?;
    Ok(())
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
        let entries: Vec<Entry> = mine.iter().cloned().map(Entry::Path).collect();
        remove(&entries);
        assert!(!folder.exists() && !file.exists() && kept.exists());
        drop((a, b));
        assert!(!registered().iter().any(|p| p.starts_with(dir.path())));
        // Removing again what is gone passes over it.
        remove(&entries);
    }

    /// A child started as a group of its own is stopped with its own children: a shell that
    /// starts a `sleep` and waits for it goes, and so does the `sleep`.
    #[test]
    fn a_registered_child_group_is_stopped_with_its_children() {
        use std::os::unix::process::{CommandExt, ExitStatusExt};
        let dir = tempfile::tempdir().unwrap();
        let pid_file = dir.path().join("grandchild");
        let script = format!("sleep 600 & echo $! > {}; wait", pid_file.display());
        let mut child = std::process::Command::new("sh").args(["-c", &script]).process_group(0).spawn().unwrap();
        let started = Instant::now();
        let grandchild: libc::pid_t = loop {
            if let Some(pid) = std::fs::read_to_string(&pid_file).ok().and_then(|s| s.trim().parse().ok()) {
                break pid;
            }
            assert!(started.elapsed() < Duration::from_secs(30), "the shell never started its sleep");
            std::thread::sleep(Duration::from_millis(10));
        };
        let _guard = register_child_group(child.id());
        remove(&[Entry::Group(child.id())]);
        let status = child.wait().unwrap();
        assert_eq!(status.signal(), Some(libc::SIGTERM), "{status:?}");
        // The sleep got SIGTERM too: it is gone (or a zombie of init's for a moment).
        let gone = (0..500).any(|_| {
            // SAFETY: kill(2) with signal 0 only checks that the process exists.
            let alive = unsafe { libc::kill(grandchild, 0) } == 0 && !std::fs::read_to_string(format!("/proc/{grandchild}/stat")).is_ok_and(|s| s.contains(") Z "));
            if alive {
                std::thread::sleep(Duration::from_millis(10));
            }
            !alive
        });
        assert!(gone, "the group's other process was not stopped");
    }
}
