//! Shared helpers for the end-to-end tests in `tests/tests/`.
//!
//! The tests that cross-check the FMU with fmpy need a Python with fmpy. They find it in
//! `$HANGOFF_PYTHON`, or in the workspace's `.venv/`, which [`python`] creates from
//! `tests/python/requirements.txt` on first use, so `cargo test --release --workspace`
//! works on a fresh machine that reaches PyPI. When no Python can be had, those tests fail
//! (they never skip silently).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Mutex, OnceLock};

/// The workspace root (the folder holding `vessels/`).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("tests/ sits in the workspace").to_path_buf()
}

/// A reeving file in `vessels/`.
pub fn vessel(name: &str) -> PathBuf {
    workspace_root().join("vessels").join(name)
}

fn run(cmd: &mut Command) -> Result<(), String> {
    let out = cmd.output().map_err(|e| format!("cannot run {cmd:?}: {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!("{cmd:?} failed:\n{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr)))
    }
}

fn ensure_python() -> Result<PathBuf, String> {
    if let Some(p) = std::env::var_os("HANGOFF_PYTHON") {
        return Ok(PathBuf::from(p));
    }
    let root = workspace_root();
    let venv = root.join(".venv");
    let python = venv.join("bin").join("python");
    let requirements = root.join("tests").join("python").join("requirements.txt");
    let wanted = std::fs::read_to_string(&requirements).map_err(|e| format!("{}: {e}", requirements.display()))?;
    let marker = venv.join(".hangoff-requirements");
    if python.exists() && std::fs::read_to_string(&marker).ok().as_deref() == Some(wanted.as_str()) {
        return Ok(python);
    }
    if !python.exists() {
        run(Command::new("python3").arg("-m").arg("venv").arg(&venv))?;
    }
    run(Command::new(&python).args(["-m", "pip", "install", "--quiet", "-r"]).arg(&requirements))?;
    std::fs::write(&marker, wanted).map_err(|e| format!("{}: {e}", marker.display()))?;
    Ok(python)
}

/// A Python interpreter with fmpy installed (see the module docs). Panics with the reason
/// when none can be had, so the calling test fails.
pub fn python() -> PathBuf {
    static PYTHON: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    match PYTHON.get_or_init(ensure_python) {
        Ok(p) => p.clone(),
        Err(e) => panic!("no Python with fmpy for the cross-check tests: {e}"),
    }
}

/// The FMU of `reeving` (its own parameter values), packaged with `hangoff build-fmu`'s
/// library function once per test process; the path of the .fmu. Panics with the reason
/// when packaging fails, so the calling test fails.
///
/// The FMUs go into `test-fmus/` beside the test executables' `deps/` (in the target
/// directory, wherever that is), each under a name that says which reeving file it is, so
/// that the next run replaces them (the archive is written to a temporary file and renamed
/// into place, so a concurrent test process reads one whole FMU or the other). A temporary
/// directory held in a static is never dropped: each run left its FMUs behind in the
/// system's temporary directory.
pub fn packaged_fmu(reeving: &Path) -> PathBuf {
    static BUILT: Mutex<Option<HashMap<PathBuf, PathBuf>>> = Mutex::new(None);
    let mut built = BUILT.lock().unwrap_or_else(|e| e.into_inner());
    let built = built.get_or_insert_with(HashMap::new);
    if let Some(p) = built.get(reeving) {
        return p.clone();
    }
    let exe = std::env::current_exe().expect("the test executable's path");
    let dir = exe.parent().and_then(Path::parent).expect("test executables sit in <target>/<profile>/deps").join("test-fmus");
    let root = workspace_root();
    let relative = reeving.strip_prefix(&root).unwrap_or(reeving).with_extension("");
    let name: String = relative.to_string_lossy().chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect();
    let output = dir.join(format!("{name}.fmu"));
    let options = hangoff::package::PackageOptions { reeving: reeving.to_path_buf(), set: None, output: output.clone(), workspace: Some(root), verbose: false };
    hangoff::package::build_fmu(&options).unwrap_or_else(|e| panic!("packaging the FMU of {}: {e:#}", reeving.display()));
    built.insert(reeving.to_path_buf(), output.clone());
    output
}
