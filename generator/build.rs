//! Fingerprints the code an FMU is made of (the FMU runtime, the propagators, the
//! generator and its templates, the model-description templates), so that the GUID of an
//! FMU ([`codegen::guid`](src/codegen.rs)) changes with that code as well as with the
//! reeving file: an FMU built by another version of hangoff is then told apart from this
//! version's by its GUID alone (`hangoff run --fmu` refuses it), although its reeving,
//! set and parameters agree.

use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

/// The folders, relative to the workspace root, whose files go into the fingerprint.
const SOURCES: [&str; 5] = ["fmu/src", "linear/src", "generator/src", "generator/templates", "modelDescription"];

fn files_below(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            files_below(&path, out);
        } else {
            out.push(path);
        }
    }
}

fn main() {
    let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let root = manifest.parent().expect("the generator crate sits in the workspace").to_path_buf();
    let mut hasher = Sha256::new();
    for dir in SOURCES {
        let base = root.join(dir);
        println!("cargo:rerun-if-changed={}", base.display());
        let mut files = Vec::new();
        files_below(&base, &mut files);
        // By path relative to the root, so that the fingerprint does not depend on where
        // the workspace is or on the order the folder lists its files in.
        let mut named: Vec<(String, PathBuf)> = files.into_iter().map(|p| (p.strip_prefix(&root).unwrap_or(&p).to_string_lossy().replace('\\', "/"), p)).collect();
        named.sort();
        for (name, path) in named {
            let Ok(bytes) = std::fs::read(&path) else { continue };
            hasher.update(name.as_bytes());
            hasher.update([0]);
            hasher.update((bytes.len() as u64).to_le_bytes());
            hasher.update(&bytes);
        }
    }
    let hex: String = hasher.finalize().iter().take(8).map(|b| format!("{b:02x}")).collect();
    println!("cargo:rustc-env=HANGOFF_FMU_CODE_FINGERPRINT={hex}");
}
