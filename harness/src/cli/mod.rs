//! Command groups of the `hangoff` program. Each group is a clap `Subcommand` enum in its
//! own module, flattened into the top-level command list in `main.rs`.

pub mod model;
pub mod analyses;
pub mod fmi;
pub mod package;
pub mod synth;
pub mod pipeline;

use std::path::PathBuf;

/// The vessel a command models: its reeving file and which of the file's parameter sets.
#[derive(clap::Args, Debug, Clone)]
pub struct VesselArgs {
    /// The vessel's reeving file (TOML), e.g. vessels/audacia.toml.
    pub reeving: PathBuf,
    /// A parameter set of the reeving file, e.g. `base` or `adjusted` (default: the file's
    /// own values).
    #[arg(long, value_name = "NAME")]
    pub set: Option<String>,
}

/// An error and its causes as one line, joined by ": " (as anyhow's `{:#}`), leaving out a
/// cause the text before it already ends with: an error that prints its source in its own
/// message and also returns it as `source()` would otherwise say the same thing twice.
pub fn error_text(error: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in error.chain() {
        let part = cause.to_string();
        if text.ends_with(&part) {
            continue;
        }
        if !text.is_empty() {
            text.push_str(": ");
        }
        text.push_str(&part);
    }
    text
}

#[cfg(test)]
mod tests {
    use super::error_text;

    #[derive(Debug, thiserror::Error)]
    #[error("reading channel `{channel}`: {source}")]
    struct Prints {
        channel: String,
        source: std::io::Error,
    }

    #[test]
    fn a_cause_already_in_the_message_is_said_once() {
        let inner = std::io::Error::other("disk on fire");
        let e = anyhow::Error::new(Prints { channel: "pitch".into(), source: inner }).context("preprocessing a.csv");
        assert_eq!(format!("{e:#}"), "preprocessing a.csv: reading channel `pitch`: disk on fire: disk on fire");
        assert_eq!(error_text(&e), "preprocessing a.csv: reading channel `pitch`: disk on fire");
        // Causes that are not repeated are all kept, in order.
        let e = anyhow::anyhow!("disk on fire").context("reading a.csv").context("run");
        assert_eq!(error_text(&e), "run: reading a.csv: disk on fire");
    }
}
