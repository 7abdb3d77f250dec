//! Errors of the generator. Every error names the reeving file and, where it concerns a
//! value, the field (a TOML-like path such as `cables[2].sheaves`) and why it is wrong.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum GeneratorError {
    #[error("{}: cannot read the reeving file: {source}", file.display())]
    Io { file: PathBuf, source: std::io::Error },
    /// TOML syntax or schema error (unknown key, wrong type); the message has line and column.
    #[error("{}: {message}", file.display())]
    Parse { file: PathBuf, message: String },
    /// The file parses but describes an invalid model.
    #[error("{}: {field}: {reason}", file.display())]
    Invalid { file: PathBuf, field: String, reason: String },
    /// An unknown parameter set was requested.
    #[error("{}: no parameter set named '{name}' ({available})", file.display())]
    UnknownSet { file: PathBuf, name: String, available: String },
    #[error("code generation failed: {0}")]
    Template(String),
    #[error("cannot write {}: {source}", path.display())]
    Write { path: PathBuf, source: std::io::Error },
}

/// A validation problem before the file name is attached.
#[derive(Debug, Clone, PartialEq)]
pub struct Invalid {
    pub field: String,
    pub reason: String,
}

impl Invalid {
    pub fn new(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self { field: field.into(), reason: reason.into() }
    }

    pub fn in_file(self, file: &std::path::Path) -> GeneratorError {
        GeneratorError::Invalid { file: file.to_path_buf(), field: self.field, reason: self.reason }
    }
}
