//! Signal processing of logged and predicted time traces (thesis chapter 5, appendices B and G).
//!
//! The chain the thesis applies to every trace is: resample to a uniform 1 s grid
//! ([`resample`]), Fourier transform, rectangular band-pass in the frequency domain
//! ([`filter`]), optionally differentiate in the frequency domain ([`filter`] as well, since
//! both act on the same spectrum), inverse transform with enforced conjugate symmetry
//! ([`fft`]), and review the result as energy density spectra ([`spectrum`]) and
//! spectrograms ([`spectrogram`]).
//!
//! Conventions used throughout:
//! - Time in seconds, frequency in hertz (cycles per second, not rad/s).
//! - Values in SI units (m, rad, N); spectra are in unit²/Hz.
//! - The discrete Fourier transform is the thesis's eq. B.1,
//!   `X[k] = Σ_n x[n] e^{-i 2π k n / N}` (no scaling forward, `1/N` on the inverse), which is
//!   also what rustfft computes.

pub mod fft;
pub mod filter;
pub mod resample;
pub mod spectrogram;
pub mod spectrum;
pub mod window;

use serde::Serialize;

/// A uniformly sampled time trace.
///
/// Sample `i` is taken at `t0 + i·dt` seconds. `t0` is relative to whatever origin the
/// producer chose (for logger data: the first stamp of the file, see
/// [`crate::logger::LoggerData::origin`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trace {
    /// Time of the first sample \[s\].
    pub t0: f64,
    /// Sample interval \[s\], positive.
    pub dt: f64,
    /// Sample values in SI units.
    pub values: Vec<f64>,
}

impl Trace {
    /// A trace starting at `t0` with interval `dt`. Use [`Trace::validate`] before numerical
    /// work; every public function of this module does so itself.
    pub fn new(t0: f64, dt: f64, values: Vec<f64>) -> Self {
        Trace { t0, dt, values }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// True when the trace holds no samples.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Time of sample `i` \[s\].
    pub fn time(&self, i: usize) -> f64 {
        self.t0 + i as f64 * self.dt
    }

    /// The sample times \[s\].
    pub fn times(&self) -> Vec<f64> {
        (0..self.len()).map(|i| self.time(i)).collect()
    }

    /// Length of the record as the DFT sees it, `N·dt` \[s\] (one sample interval more than
    /// last minus first time, because the transform treats the trace as periodic).
    pub fn duration(&self) -> f64 {
        self.len() as f64 * self.dt
    }

    /// Nyquist frequency `1/(2·dt)` \[Hz\] (thesis eq. 5.1).
    pub fn nyquist(&self) -> f64 {
        0.5 / self.dt
    }

    /// Arithmetic mean of the samples (NaN for an empty trace).
    pub fn mean(&self) -> f64 {
        mean(&self.values)
    }

    /// Checks that the trace is non-empty, `dt` is positive and finite, `t0` is finite and
    /// every sample is finite.
    pub fn validate(&self) -> Result<(), SignalError> {
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(SignalError::BadInterval { dt: self.dt });
        }
        if !self.t0.is_finite() {
            return Err(SignalError::BadStart { t0: self.t0 });
        }
        if self.values.is_empty() {
            return Err(SignalError::Empty);
        }
        check_finite(&self.values)
    }
}

/// Errors of the signal-processing functions.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SignalError {
    #[error("the trace is empty")]
    Empty,
    #[error("sample {index} of the trace is not finite ({value}); resample or clean the trace first")]
    NonFinite { index: usize, value: f64 },
    #[error("sample interval dt = {dt} s must be positive and finite")]
    BadInterval { dt: f64 },
    #[error("trace start time t0 = {t0} s must be finite")]
    BadStart { t0: f64 },
    #[error(
        "trace of {duration_s} s ({samples} samples) is shorter than one period of the lower band \
         edge (1/{f_low_hz} Hz = {required_s} s)"
    )]
    TooShort { duration_s: f64, samples: usize, f_low_hz: f64, required_s: f64 },
    #[error(
        "band {low_hz}-{high_hz} Hz lies entirely at or above the Nyquist frequency {nyquist_hz} Hz \
         (dt = {dt} s)"
    )]
    BandAboveNyquist { low_hz: f64, high_hz: f64, nyquist_hz: f64, dt: f64 },
    #[error("invalid band {low_hz}-{high_hz} Hz: {reason}")]
    InvalidBand { low_hz: f64, high_hz: f64, reason: String },
    #[error("invalid {name}: {reason}")]
    InvalidParameter { name: &'static str, reason: String },
}

/// The most samples one trace or record may be made to hold: 2e7, a three-hour record at
/// 0.54 ms (160 MB a channel). Past it a mistyped step or duration would end in an
/// out-of-memory abort, with nothing said, instead of an error.
pub const MAX_SAMPLES: usize = 20_000_000;

/// `count` (a number of samples, computed in floating point so that a huge one does not
/// wrap) as a `usize`, or why it is too many.
pub fn sample_count(count: f64) -> Result<usize, String> {
    if count.is_finite() && count >= 0.0 && count <= MAX_SAMPLES as f64 {
        Ok(count as usize)
    } else {
        Err(format!("that makes {count:.4e} samples, more than the {:.0e} this tool holds in memory", MAX_SAMPLES as f64))
    }
}

/// Fails on the first non-finite value.
pub(crate) fn check_finite(values: &[f64]) -> Result<(), SignalError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(SignalError::NonFinite { index, value: values[index] }),
        None => Ok(()),
    }
}

/// Arithmetic mean (NaN for an empty slice).
pub(crate) fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}
