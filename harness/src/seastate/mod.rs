//! Sea states and ship motions: wave spectra, vessel RAO tables and the synthesis of
//! seeded random-phase time series of the nine model inputs (model.md, "Frames and inputs").
//!
//! - [`spectrum`]: JONSWAP, Pierson-Moskowitz and tabulated one-sided wave-elevation
//!   spectra S(w) [m^2 s/rad] and their moments.
//! - [`rao`]: the RAO table reader (format: `docs/rao-format.md`).
//! - [`synthesis`]: surge, heave and pitch at the ship's CoG with their exact analytic
//!   velocities and accelerations, from spectrum x RAO.
//! - [`rao_example`]: the closed-form box-barge approximation behind
//!   `data/rao/audacia_example.csv`.
//!
//! Conventions (shared with model.md): ship frame x forward, z up; surge [m] positive
//! forward, heave [m] positive up, pitch [rad] positive bow down. Frequencies are angular,
//! w [rad/s], unless a name says `_hz`. A regular wave of amplitude a has elevation
//! `a cos(w t)` at the ship's CoG; a motion with RAO amplitude |H| and phase eps is
//! `a |H| cos(w t + eps)` (eps > 0: the motion leads the wave crest at the CoG).

pub mod rao;
pub mod rao_example;
pub mod spectrum;
pub mod synthesis;

use std::path::PathBuf;

pub use rao::{RaoTable, RaoUnits};
pub use spectrum::{JonswapNormalisation, SpectralMoments, TabulatedSpectrum, WaveSpectrum};
pub use synthesis::{MotionSynthesis, SynthesisOptions};

/// Standard gravity [m/s^2] used for deep-water dispersion `k = w^2 / g`.
pub const G: f64 = 9.806_65;

/// Errors of the sea-state module. File errors name the file, the 1-based line and the
/// column (header name or 1-based index) at fault.
#[derive(Debug, thiserror::Error)]
pub enum SeastateError {
    #[error("{}: cannot read: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{}:{line}: column {column}: {message}", path.display())]
    Table { path: PathBuf, line: usize, column: String, message: String },
    #[error("{}: {message}", path.display())]
    File { path: PathBuf, message: String },
    #[error("{name} = {}: {reason}", hangoff_linear::Shown(*.value))]
    InvalidValue { name: String, value: f64, reason: String },
    #[error("{0}")]
    Invalid(String),
}

/// `Err(InvalidValue)` unless `value` is finite and strictly positive.
pub(crate) fn positive(name: &str, value: f64) -> Result<f64, SeastateError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(SeastateError::InvalidValue { name: name.into(), value, reason: "must be finite and positive".into() })
    }
}
