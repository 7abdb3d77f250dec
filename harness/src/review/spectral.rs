//! Frequency-plot and spectrogram comparison (thesis 6.2.1 "frequency plot and
//! spectrogram", 6.2.3): figures that condense the plots into numbers.

use serde::Serialize;

use super::peaks::pearson;
use super::{check_time_base, ReviewError};
use crate::signal::filter::Band;
use crate::signal::spectrogram::{spectrogram, Spectrogram, SpectrogramOptions};
use crate::signal::spectrum::{energy_spectrum, EnergySpectrum, SpectrumOptions};
use crate::signal::Trace;

/// Energy of a trace in one band.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BandEnergy {
    pub band: Band,
    /// `Σ E·df` over the band \[unit²\].
    pub energy: f64,
    /// Share of the spectrum's total energy `m0` (0 when `m0 = 0`).
    pub fraction: f64,
}

/// Spectral figures of one trace.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpectrumSummary {
    /// Frequency of the highest spectral line inside the review band \[Hz\].
    pub peak_frequency_hz: f64,
    /// Density at that line [unit²/Hz].
    pub peak_density: f64,
    /// Zeroth moment \[unit²\].
    pub m0: f64,
    /// `√m0` \[unit\].
    pub std_dev: f64,
    /// Energy in each comparison band.
    pub band_energies: Vec<BandEnergy>,
}

/// Comparison of the energy density spectra of the predicted and measured traces.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpectrumComparison {
    /// Frequency step of both spectra \[Hz\].
    pub df: f64,
    pub predicted: SpectrumSummary,
    pub measured: SpectrumSummary,
    /// `f_peak,pred - f_peak,meas` \[Hz\].
    pub peak_frequency_difference_hz: f64,
    /// `√m0,pred / √m0,meas`; `None` if the measured spectrum holds no energy.
    pub std_dev_ratio: Option<f64>,
    /// Predicted over measured energy per comparison band; `None` where the measured band
    /// holds no energy (less than `1e-12·m0` of the measured trace).
    pub band_energy_ratios: Vec<Option<f64>>,
}

/// Compares the energy spectra of `predicted` and `measured` (same time base). The peak
/// frequency is searched inside `band`; `bands` are the bands whose energies are compared.
///
/// Errors: invalid traces or time bases, spectrum options the traces cannot satisfy, or a
/// review band that holds no spectral line.
pub fn compare_spectra(predicted: &Trace, measured: &Trace, options: &SpectrumOptions, band: &Band, bands: &[Band]) -> Result<SpectrumComparison, ReviewError> {
    check_time_base(predicted, measured)?;
    let sp = energy_spectrum(predicted, options)?;
    let sm = energy_spectrum(measured, options)?;
    let p = summary(&sp, band, bands)?;
    let m = summary(&sm, band, bands)?;
    // A measured energy at round-off level (an empty band of an exact spectrum) would give
    // a meaningless ratio, so below 1e-12 of the measured total there is none.
    let floor = 1e-12 * m.m0;
    let ratio = |a: f64, b: f64, floor: f64| if b > floor { Some(a / b) } else { None };
    Ok(SpectrumComparison {
        df: sp.df,
        peak_frequency_difference_hz: p.peak_frequency_hz - m.peak_frequency_hz,
        std_dev_ratio: ratio(p.std_dev, m.std_dev, 0.0),
        band_energy_ratios: p.band_energies.iter().zip(&m.band_energies).map(|(a, b)| ratio(a.energy, b.energy, floor)).collect(),
        predicted: p,
        measured: m,
    })
}

fn summary(s: &EnergySpectrum, band: &Band, bands: &[Band]) -> Result<SpectrumSummary, ReviewError> {
    let (peak_frequency_hz, peak_density) = s.peak_in(Some(band)).ok_or_else(|| {
        ReviewError::NotComputable(format!("the band {}-{} Hz holds no line of a spectrum with step {} Hz", band.low_hz, band.high_hz, s.df))
    })?;
    let m0 = s.m0();
    Ok(SpectrumSummary {
        peak_frequency_hz,
        peak_density,
        m0,
        std_dev: m0.sqrt(),
        band_energies: bands
            .iter()
            .zip(s.band_energies(bands))
            .map(|(b, energy)| BandEnergy { band: *b, energy, fraction: if m0 > 0.0 { energy / m0 } else { 0.0 } })
            .collect(),
    })
}

/// Comparison of the spectrograms of the predicted and measured traces, restricted to the
/// review band.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpectrogramComparison {
    /// Number of time segments.
    pub segments: usize,
    /// Samples per segment.
    pub segment_len: usize,
    /// Frequency step \[Hz\].
    pub df: f64,
    /// Pearson correlation of the two power maps over all segments and in-band lines: do the
    /// same frequencies carry energy at the same times? `None` if a map is constant.
    pub map_correlation: Option<f64>,
    /// Pearson correlation of the in-band energy per segment: do the energy "lumps" that
    /// make the largest peaks coincide in time? `None` with fewer than 2 segments or a
    /// constant series.
    pub band_energy_correlation: Option<f64>,
    /// Mean over segments of `|f_dom,pred - f_dom,meas|` \[Hz\], the dominant (highest in-band)
    /// frequency per segment.
    pub dominant_frequency_mean_abs_difference_hz: f64,
    /// Mean dominant in-band frequency of the predicted trace \[Hz\].
    pub predicted_mean_dominant_frequency_hz: f64,
    /// Mean dominant in-band frequency of the measured trace \[Hz\].
    pub measured_mean_dominant_frequency_hz: f64,
}

/// Compares the spectrograms of `predicted` and `measured` (same time base) inside `band`.
///
/// Errors: invalid traces or time bases, spectrogram options the traces cannot satisfy, or a
/// band holding no line of the spectrogram.
pub fn compare_spectrograms(predicted: &Trace, measured: &Trace, options: &SpectrogramOptions, band: &Band) -> Result<SpectrogramComparison, ReviewError> {
    check_time_base(predicted, measured)?;
    let gp = spectrogram(predicted, options)?;
    let gm = spectrogram(measured, options)?;
    let lines: Vec<usize> = (0..gp.frequencies.len()).filter(|&k| band.contains(gp.frequencies[k], gp.df)).collect();
    if lines.is_empty() {
        return Err(ReviewError::NotComputable(format!(
            "the band {}-{} Hz holds no line of a spectrogram with step {} Hz (segments of {} samples)",
            band.low_hz, band.high_hz, gp.df, gp.segment_len
        )));
    }
    let flat = |g: &Spectrogram| -> Vec<f64> { g.power.iter().flat_map(|col| lines.iter().map(move |&k| col[k])).collect() };
    let energy = |g: &Spectrogram| -> Vec<f64> { g.power.iter().map(|col| lines.iter().map(|&k| col[k]).sum::<f64>() * g.df).collect() };
    let range = Some((band.low_hz, band.high_hz));
    let dp: Vec<f64> = gp.dominant_frequencies(range).into_iter().flatten().collect();
    let dm: Vec<f64> = gm.dominant_frequencies(range).into_iter().flatten().collect();
    let segments = gp.times.len();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    Ok(SpectrogramComparison {
        segments,
        segment_len: gp.segment_len,
        df: gp.df,
        map_correlation: pearson(&flat(&gp), &flat(&gm)),
        band_energy_correlation: pearson(&energy(&gp), &energy(&gm)),
        dominant_frequency_mean_abs_difference_hz: mean(&dp.iter().zip(&dm).map(|(a, b)| (a - b).abs()).collect::<Vec<_>>()),
        predicted_mean_dominant_frequency_hz: mean(&dp),
        measured_mean_dominant_frequency_hz: mean(&dm),
    })
}
