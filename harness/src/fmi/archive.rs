//! Unpacking an `.fmu` (a zip archive) into a private temporary folder.
//!
//! An FMU is untrusted input: every entry is checked before anything is written, so a
//! crafted archive cannot write outside the folder (`../`, absolute paths, symbolic links),
//! fill the disk (declared sizes, compression ratio, sizes that lie) or exhaust inodes
//! (entry count). The folder is removed when the [`UnpackedFmu`] is dropped.

use std::fs;
use std::io::{self, Read, Write};
use std::path::{Component, Path, PathBuf};

use super::error::{FmiError, Result};

/// Largest total uncompressed size accepted, in bytes (2 GiB).
pub const MAX_TOTAL_SIZE: u64 = 2 << 30;
/// Most entries (files and folders) accepted in one archive.
pub const MAX_ENTRIES: usize = 10_000;
/// Largest uncompressed/compressed ratio accepted for entries above [`RATIO_CHECK_MIN_SIZE`].
/// Binaries and XML compress by 3x to 50x; only crafted data approaches deflate's 1032x limit.
pub const MAX_COMPRESSION_RATIO: u64 = 250;
/// Entries smaller than this (bytes) are never refused for their ratio: a small file of
/// zeros is harmless.
pub const RATIO_CHECK_MIN_SIZE: u64 = 1 << 20;

/// An FMU archive unpacked into its own temporary folder; the folder goes when this is dropped.
#[derive(Debug)]
pub struct UnpackedFmu {
    path: PathBuf,
    /// Removed on drop, and when the program is interrupted.
    dir: crate::interrupt::TempDir,
}

/// What the first pass learnt about an entry that is safe to extract.
struct Planned {
    index: usize,
    name: String,
    relative: PathBuf,
    is_dir: bool,
    size: u64,
}

impl UnpackedFmu {
    /// Unpacks the FMU at `path` into a fresh temporary folder (under the system temporary
    /// directory, `TMPDIR` if set). Refuses the whole archive, writing nothing, if any entry
    /// is unsafe; the error names the entry and the reason.
    pub fn unpack(path: &Path) -> Result<UnpackedFmu> {
        let file = fs::File::open(path).map_err(|source| FmiError::Open { path: path.to_path_buf(), source })?;
        if file.metadata().map(|m| m.is_dir()).unwrap_or(false) {
            return Err(FmiError::Open {
                path: path.to_path_buf(),
                source: io::Error::new(io::ErrorKind::InvalidInput, "it is a directory"),
            });
        }
        let mut archive = zip::ZipArchive::new(io::BufReader::new(file))
            .map_err(|e| FmiError::NotZip { path: path.to_path_buf(), reason: e.to_string() })?;

        let plan = plan_entries(path, &mut archive)?;
        if !plan.iter().any(|p| !p.is_dir && p.relative == Path::new("modelDescription.xml")) {
            return Err(FmiError::NotFmu {
                path: path.to_path_buf(),
                reason: "the archive has no modelDescription.xml at its top level".to_string(),
            });
        }

        let dir = tempfile::Builder::new()
            .prefix("hangoff-fmu-")
            .tempdir()
            .map(crate::interrupt::TempDir::from)
            .map_err(|e| FmiError::Unpack { path: path.to_path_buf(), entry: String::new(), reason: format!("cannot create a temporary folder: {e}") })?;
        extract(path, &mut archive, &plan, dir.path())?;
        Ok(UnpackedFmu { path: path.to_path_buf(), dir })
    }

    /// The `.fmu` file this was unpacked from, as given.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The folder holding the unpacked archive (exists until `self` is dropped).
    pub fn dir(&self) -> &Path {
        self.dir.path()
    }

    /// Names of the folders under `binaries/` (FMI platform names such as `linux64`), sorted.
    pub fn platforms(&self) -> Vec<String> {
        let mut names: Vec<String> = fs::read_dir(self.dir().join("binaries"))
            .into_iter()
            .flatten()
            .flatten()
            .filter(|e| e.file_type().map(|t| t.is_dir()).unwrap_or(false))
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }
}

/// First pass: check every entry's name, kind and size without writing anything.
fn plan_entries<R: Read + io::Seek>(path: &Path, archive: &mut zip::ZipArchive<R>) -> Result<Vec<Planned>> {
    let refuse_archive = |reason: String| FmiError::UnsafeArchive { path: path.to_path_buf(), reason };
    if archive.len() > MAX_ENTRIES {
        return Err(refuse_archive(format!("it has {} entries, more than the {MAX_ENTRIES} accepted", archive.len())));
    }
    let mut plan = Vec::with_capacity(archive.len());
    let mut total: u64 = 0;
    for index in 0..archive.len() {
        let entry = archive
            .by_index_raw(index)
            .map_err(|e| FmiError::NotZip { path: path.to_path_buf(), reason: format!("entry {index}: {e}") })?;
        let name = match entry.name() {
            Ok(name) => name.into_owned(),
            Err(e) => return Err(refuse_archive(format!("entry {index} has an unreadable name: {e}"))),
        };
        let refuse = |reason: &str| FmiError::UnsafeEntry { path: path.to_path_buf(), entry: name.clone(), reason: reason.to_string() };
        if entry.is_symlink() {
            return Err(refuse("is a symbolic link; links could point outside the FMU folder"));
        }
        if entry.encrypted() {
            return Err(refuse("is encrypted"));
        }
        let relative = safe_relative_path(&name).map_err(&refuse)?;
        let size = entry.size();
        let compressed = entry.compressed_size();
        if size > RATIO_CHECK_MIN_SIZE && size / compressed.max(1) > MAX_COMPRESSION_RATIO {
            return Err(refuse(&format!(
                "expands from {compressed} to {size} bytes, a compression ratio above the {MAX_COMPRESSION_RATIO}:1 accepted"
            )));
        }
        total = total.saturating_add(size);
        if total > MAX_TOTAL_SIZE {
            return Err(refuse(&format!(
                "brings the archive's uncompressed size above the {} GiB accepted",
                MAX_TOTAL_SIZE >> 30
            )));
        }
        let is_dir = entry.is_dir();
        if relative.as_os_str().is_empty() {
            if is_dir {
                continue; // "./" or "/"-only names that stay inside: nothing to create
            }
            return Err(refuse("has an empty file name"));
        }
        plan.push(Planned { index, name, relative, is_dir, size });
    }
    Ok(plan)
}

/// The entry's path relative to the unpack folder, or why it is refused. Backslashes count
/// as separators because some Windows tools write them, and a backslash path must not be able
/// to escape either.
fn safe_relative_path(name: &str) -> std::result::Result<PathBuf, &'static str> {
    if name.contains('\0') {
        return Err("has a NUL character in its name");
    }
    let normalised = name.replace('\\', "/");
    if normalised.starts_with('/') {
        return Err("has an absolute path");
    }
    let bytes = normalised.as_bytes();
    if bytes.len() >= 2 && bytes[1] == b':' && bytes[0].is_ascii_alphabetic() {
        return Err("has an absolute (drive-letter) path");
    }
    let mut relative = PathBuf::new();
    for component in Path::new(&normalised).components() {
        match component {
            Component::Normal(part) => relative.push(part),
            Component::CurDir => {}
            Component::ParentDir => return Err("has a path with '..' that leads out of the FMU folder"),
            Component::RootDir | Component::Prefix(_) => return Err("has an absolute path"),
        }
    }
    Ok(relative)
}

/// Second pass: write the planned entries. Sizes are enforced on the actual data too, because
/// the sizes in the headers are only claims.
fn extract<R: Read + io::Seek>(path: &Path, archive: &mut zip::ZipArchive<R>, plan: &[Planned], root: &Path) -> Result<()> {
    let mut total: u64 = 0;
    for planned in plan {
        let fail = |reason: String| FmiError::Unpack { path: path.to_path_buf(), entry: planned.name.clone(), reason };
        let target = root.join(&planned.relative);
        if planned.is_dir {
            fs::create_dir_all(&target).map_err(|e| fail(e.to_string()))?;
            continue;
        }
        if let Some(parent) = target.parent() {
            fs::create_dir_all(parent).map_err(|e| fail(e.to_string()))?;
        }
        let mut entry = archive.by_index(planned.index).map_err(|e| fail(e.to_string()))?;
        // create_new: a second entry with the same name must not overwrite the first silently.
        let mut out = fs::OpenOptions::new().write(true).create_new(true).open(&target).map_err(|e| {
            if e.kind() == io::ErrorKind::AlreadyExists {
                FmiError::UnsafeEntry { path: path.to_path_buf(), entry: planned.name.clone(), reason: "appears twice in the archive".to_string() }
            } else {
                fail(e.to_string())
            }
        })?;
        let mut limited = (&mut entry).take(planned.size + 1);
        let written = io::copy(&mut limited, &mut out).map_err(|e| fail(e.to_string()))?;
        if written > planned.size {
            return Err(FmiError::UnsafeEntry {
                path: path.to_path_buf(),
                entry: planned.name.clone(),
                reason: format!("holds more data than the {} bytes its header declares", planned.size),
            });
        }
        total += written;
        if total > MAX_TOTAL_SIZE {
            return Err(fail(format!("the archive expands beyond {} GiB", MAX_TOTAL_SIZE >> 30)));
        }
        out.flush().map_err(|e| fail(e.to_string()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::safe_relative_path;
    use std::path::PathBuf;

    #[test]
    fn names_that_leave_the_folder_are_refused() {
        assert!(safe_relative_path("../evil.so").is_err());
        assert!(safe_relative_path("binaries/../../evil.so").is_err());
        assert!(safe_relative_path("/etc/passwd").is_err());
        assert!(safe_relative_path("..\\evil.dll").is_err());
        assert!(safe_relative_path("C:\\evil.dll").is_err());
        assert!(safe_relative_path("a\0b").is_err());
    }

    #[test]
    fn ordinary_names_are_kept() {
        assert_eq!(safe_relative_path("modelDescription.xml").unwrap(), PathBuf::from("modelDescription.xml"));
        assert_eq!(safe_relative_path("./binaries/linux64/m.so").unwrap(), PathBuf::from("binaries/linux64/m.so"));
        assert_eq!(safe_relative_path("resources\\data.txt").unwrap(), PathBuf::from("resources/data.txt"));
    }
}
