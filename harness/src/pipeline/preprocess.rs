//! From a logger export to a [`MotionRecord`] (thesis chapter 5): resample every channel
//! to a uniform grid (gaps filled with the previous value, jitter resolved with the nearest
//! sample), optionally upsample, band-pass the motions and differentiate them in the
//! frequency domain for velocities and accelerations, band-pass the measured forces keeping
//! their mean (the static tension).

use anyhow::{bail, Context, Result};

use super::record::MotionRecord;
use crate::logger::{LoggerData, Role};
use crate::signal::filter::{band_pass, band_pass_derivative, Band, FilterOptions};
use crate::signal::resample::{upsample, Interpolation};
use crate::signal::window::Window;

/// Settings of [`preprocess`]. Defaults follow the thesis: 1 s grid, the logger's
/// nearest/previous resampling, 0.04-0.2 Hz band, no taper, no upsampling.
#[derive(Debug, Clone)]
pub struct PreprocessOptions {
    /// Resampling interval [s].
    pub dt: f64,
    /// How the raw stamps become the grid (thesis 5.2: `Logger`).
    pub interpolation: Interpolation,
    /// Upsample by this integer factor (cubic spline) before filtering and differentiating
    /// (thesis 9.3); 1 for none.
    pub upsample: usize,
    /// Pass band [Hz] (clipped to Nyquist).
    pub band: Band,
    /// Taper applied to the whole record before filtering; rectangular (the default, the
    /// thesis's) for none. The filtered record *is* the tapered one: a Hann taper damps all
    /// but its middle, a Tukey taper its ends, and the derivatives there carry `w' x`. So
    /// the command line offers none (it did, and a report then showed the damped record as
    /// measured); the thesis's recommendation to mitigate leakage when filtering (chapter
    /// 9) needs a method that leaves the record whole.
    pub taper: Window,
}

impl PreprocessOptions {
    /// A note when the pass band reaches above the Nyquist frequency of the resampling
    /// interval, where [`preprocess`] clips it.
    pub fn band_note(&self) -> Option<String> {
        let nyquist = 0.5 / self.dt;
        // Frequencies to 4 decimals, without trailing zeros (1/6 Hz is 0.1667 Hz).
        let hz = |f: f64| format!("{f:.4}").trim_end_matches('0').trim_end_matches('.').to_string();
        (self.band.high_hz > nyquist * (1.0 + 1e-12) && self.band.low_hz < nyquist).then(|| {
            format!(
                "the band's upper edge {} Hz is above the Nyquist frequency {} Hz of the record resampled at {} s, which {}: the band is {}-{} Hz (resample finer with --dt for more)",
                hz(self.band.high_hz),
                hz(nyquist),
                hangoff_linear::Shown(self.dt),
                if self.upsample > 1 { "upsampling adds nothing above" } else { "holds nothing above" },
                hz(self.band.low_hz),
                hz(nyquist)
            )
        })
    }
}

impl Default for PreprocessOptions {
    fn default() -> Self {
        PreprocessOptions { dt: 1.0, interpolation: Interpolation::Logger, upsample: 1, band: Band::default(), taper: Window::Rectangular }
    }
}

/// The most values (samples times channels) a preprocessed record may hold: 1e8, 800 MB
/// (a three-hour record of 13 channels at 5 ms). Audacia's automatic 32x upsampling of
/// 1 s samples makes 4.5e6.
pub const MAX_RECORD_VALUES: f64 = 1e8;

/// Turn logged channels into the model's inputs and the measured forces.
///
/// Surge, heave and pitch must be mapped; every load-cell channel (and an `Other` channel
/// named `total_force`, if the logger records the total) becomes a measured series under its
/// channel name.
pub fn preprocess(data: &LoggerData, options: &PreprocessOptions) -> Result<MotionRecord> {
    if options.upsample == 0 {
        bail!("upsample factor must be at least 1");
    }
    // The band is clipped to the resampled record's Nyquist frequency, also when the record
    // is upsampled after: upsampling adds no content above it, and a band reaching there
    // would pass only the spline's interpolation artefacts ([`PreprocessOptions::band_note`]
    // says so).
    let band = options.band.clipped_to_nyquist(options.dt).context("the pass band (--band-low, --band-high)")?;
    let resampled = data.resample(options.dt, options.interpolation).context("resampling the logger channels")?;
    // The record holds nine inputs and the measured forces at the upsampled rate, and the
    // run its predictions beside them: a budget for all of it together, not per channel
    // (2e7 samples a channel passed, and a run with `--upsample 5000` took 5 GB).
    let forces = data.channels.iter().filter(|ch| ch.spec.is_force()).count();
    let samples = resampled.grid.len as f64 * options.upsample as f64;
    let values = samples * (9 + forces) as f64;
    if values > MAX_RECORD_VALUES {
        bail!(
            "resampled at {} s and upsampled {}x the record would hold {samples:.3e} samples of {} channels, {values:.3e} values, more than the {MAX_RECORD_VALUES:.0e} this tool holds for a record (use a larger --dt or a smaller --upsample)",
            options.dt,
            options.upsample,
            9 + forces
        );
    }
    let trace = |role: Role| -> Result<crate::signal::Trace> {
        let ch = data
            .by_role(role)
            .with_context(|| format!("the channel map has no {} channel (surge, heave and pitch are the model's inputs)", role.name()))?;
        let t = resampled.trace(&ch.spec.name).with_context(|| format!("channel '{}' has no samples", ch.spec.name))?.clone();
        if options.upsample > 1 {
            Ok(upsample(&t, options.upsample, Interpolation::CubicSpline).with_context(|| format!("upsampling '{}'", ch.spec.name))?)
        } else {
            Ok(t)
        }
    };
    let filter = FilterOptions { band, keep_mean: false, taper: options.taper };
    let mut inputs = vec![Vec::new(); 9];
    let mut grid = None;
    for (c, role) in [Role::Surge, Role::Heave, Role::Pitch].into_iter().enumerate() {
        let raw = trace(role)?;
        let what = role.name();
        inputs[c] = band_pass(&raw, &filter).with_context(|| format!("filtering {what}"))?.values;
        inputs[c + 3] = band_pass_derivative(&raw, &filter, 1).with_context(|| format!("differentiating {what}"))?.values;
        inputs[c + 6] = band_pass_derivative(&raw, &filter, 2).with_context(|| format!("differentiating {what} twice"))?.values;
        grid.get_or_insert((raw.t0, raw.dt));
    }
    let (t0, dt) = grid.expect("three motions were processed");
    let n = inputs[0].len();
    if inputs.iter().any(|c| c.len() != n) {
        bail!("the motion channels resampled to different lengths");
    }
    let force_filter = FilterOptions { keep_mean: true, ..filter };
    let mut measured = Vec::new();
    for ch in &data.channels {
        if !ch.spec.is_force() {
            continue;
        }
        // An optional channel the export does not have (the reader refuses a required one).
        let Some(t) = resampled.trace(&ch.spec.name).filter(|_| !ch.samples.is_empty()) else {
            continue;
        };
        let mut t = t.clone();
        if options.upsample > 1 {
            t = upsample(&t, options.upsample, Interpolation::CubicSpline)?;
        }
        let filtered = band_pass(&t, &force_filter).with_context(|| format!("filtering {}", ch.spec.name))?;
        if filtered.values.len() != n {
            bail!("channel '{}' resampled to {} samples, the motions to {n}", ch.spec.name, filtered.values.len());
        }
        measured.push((ch.spec.name.clone(), filtered.values));
    }
    Ok(MotionRecord { t0, dt, inputs, measured })
}
