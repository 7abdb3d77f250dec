//! The uplift probability over a grid of sea states (Hs x Tp, JONSWAP with one gamma):
//! an operability table. The model's transfer from wave elevation to the output
//! ([`super::response::WaveTransfer`]) is computed once; each sea state then costs one pass
//! over the integration grid, and the cells are computed in parallel (rayon).

use indicatif::ProgressBar;
use rayon::prelude::*;
use serde::Serialize;

use super::response::{jonswap_like, WaveTransfer};
use super::uplift::{min_tension_bounds, rice_poisson};
use super::{AnalysisError, Result};
use crate::seastate::WaveSpectrum;

/// The most values one axis of an operability grid may have.
pub const MAX_GRID_POINTS: usize = 1000;

/// An inclusive range of `n` evenly spaced values, written `a:b:n` on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GridRange {
    pub start: f64,
    pub end: f64,
    pub n: usize,
}

impl GridRange {
    /// Parse `a:b:n` (`n` >= 1; `n = 1` exactly when `a = b`). `option` names the option in errors.
    pub fn parse(text: &str, option: &str) -> Result<GridRange> {
        let parts: Vec<&str> = text.split(':').collect();
        let bad = |reason: &str| AnalysisError::Invalid(format!("{option} '{text}': {reason} (expected start:end:points, e.g. 0.5:4:8)"));
        if parts.len() != 3 {
            return Err(bad("three fields separated by ':' are needed"));
        }
        let num = |s: &str, what: &str| s.trim().parse::<f64>().map_err(|_| bad(&format!("{what} '{s}' is not a number")));
        let (start, end) = (num(parts[0], "start")?, num(parts[1], "end")?);
        let n: usize = parts[2].trim().parse().map_err(|_| bad(&format!("points '{}' is not a whole number", parts[2])))?;
        let range = GridRange { start, end, n };
        range.check(option)?;
        Ok(range)
    }

    /// Check: finite positive ends, start <= end, n >= 1 (n = 1 exactly when start = end).
    pub fn check(&self, option: &str) -> Result<()> {
        if self.n == 0 {
            return Err(AnalysisError::InvalidValue { name: format!("{option} points"), value: 0.0, reason: "the grid needs at least one point".into() });
        }
        if self.n > MAX_GRID_POINTS {
            return Err(AnalysisError::InvalidValue {
                name: format!("{option} points"),
                value: self.n as f64,
                reason: format!("at most {MAX_GRID_POINTS} per axis (each cell is a response spectrum; a map of more cells than pixels shows nothing more)"),
            });
        }
        for v in [self.start, self.end] {
            super::positive(option, v)?;
        }
        if self.end < self.start {
            return Err(AnalysisError::Invalid(format!("{option}: start {} must not exceed end {}", self.start, self.end)));
        }
        if self.n == 1 && self.end != self.start {
            return Err(AnalysisError::Invalid(format!(
                "{option}: one point from {} to {}: give start = end for a single value, or more points",
                self.start, self.end
            )));
        }
        // Every point the same value: each sea state would be computed and listed n times.
        if self.n > 1 && self.end == self.start {
            return Err(AnalysisError::Invalid(format!(
                "{option}: {} points from {} to the same value: give 1 point for a single value, or an end above the start",
                self.n, self.start
            )));
        }
        Ok(())
    }

    /// The values.
    pub fn values(&self) -> Vec<f64> {
        if self.n == 1 {
            return vec![self.start];
        }
        (0..self.n).map(|i| self.start + (self.end - self.start) * i as f64 / (self.n - 1) as f64).collect()
    }
}

/// One sea state of the table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OperabilityCell {
    pub hs_m: f64,
    pub tp_s: f64,
    /// Force standard deviation [N] (for min_tension: of the governing segment).
    pub std: f64,
    /// Mean zero up-crossing period of the force [s].
    pub tz_s: f64,
    /// Uplift probability in the duration (for min_tension: the union bound).
    pub probability: f64,
    /// For min_tension: the largest single-segment estimate (the governing segment's; not a
    /// lower bound, [`super::uplift::MinTensionEstimate::largest_segment`]).
    pub largest_segment: Option<f64>,
    /// Share of the wave variance outside the RAO range.
    pub wave_energy_outside: f64,
}

/// The operability table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OperabilityTable {
    pub output: String,
    pub hs_m: Vec<f64>,
    pub tp_s: Vec<f64>,
    /// `cells[i_tp][i_hs]`.
    pub cells: Vec<Vec<OperabilityCell>>,
    pub gamma: f64,
    pub threshold: f64,
    pub duration_s: f64,
    /// Mean (static) value of the output [N] (for min_tension: the smallest segment mean).
    pub mean: f64,
    /// A note when the threshold is at or above the mean (every cell then has P = 1).
    pub note: Option<String>,
}

/// Compute the table. `template` is a JONSWAP (or PM) spectrum whose gamma and
/// normalisation every cell uses ([`jonswap_like`]). `progress`, when given, is advanced
/// once per cell.
pub fn operability(
    transfer: &WaveTransfer,
    template: &WaveSpectrum,
    hs: &GridRange,
    tp: &GridRange,
    threshold: f64,
    duration_s: f64,
    progress: Option<&ProgressBar>,
) -> Result<OperabilityTable> {
    hs.check("--hs-range")?;
    tp.check("--tp-range")?;
    super::positive("duration", duration_s)?;
    let (hs_v, tp_v) = (hs.values(), tp.values());
    let cells: Vec<(usize, usize)> = (0..tp_v.len()).flat_map(|i| (0..hs_v.len()).map(move |j| (i, j))).collect();
    let computed: Vec<OperabilityCell> = cells
        .par_iter()
        .map(|&(i, j)| -> Result<OperabilityCell> {
            let spectrum = jonswap_like(template, hs_v[j], tp_v[i])?;
            let (s, grid_m0, total) = transfer.wave_density(&spectrum)?;
            let cell = if transfer.rows.len() == 1 {
                let st = transfer.statistics_with(0, &s, grid_m0, total);
                let est = rice_poisson(&transfer.rows[0].name, st.mean, st.m0, st.m2, threshold, duration_s)?;
                OperabilityCell { hs_m: hs_v[j], tp_s: tp_v[i], std: st.std, tz_s: st.tz, probability: est.probability, largest_segment: None, wave_energy_outside: st.wave_energy_outside() }
            } else {
                let stats: Vec<_> = (0..transfer.rows.len()).map(|r| transfer.statistics_with(r, &s, grid_m0, total)).collect();
                let per = stats
                    .iter()
                    .zip(&transfer.rows)
                    .map(|(st, row)| rice_poisson(&row.name, st.mean, st.m0, st.m2, threshold, duration_s))
                    .collect::<Result<Vec<_>>>()?;
                let b = min_tension_bounds(per)?;
                let g = b.segments.iter().position(|e| e.name == b.governing_segment).unwrap_or(0);
                OperabilityCell {
                    hs_m: hs_v[j],
                    tp_s: tp_v[i],
                    std: stats[g].std,
                    tz_s: stats[g].tz,
                    probability: b.upper_bound,
                    largest_segment: Some(b.largest_segment),
                    wave_energy_outside: stats[g].wave_energy_outside(),
                }
            };
            if let Some(p) = progress {
                p.inc(1);
            }
            Ok(cell)
        })
        .collect::<Result<_>>()?;
    let mut rows: Vec<Vec<OperabilityCell>> = vec![Vec::with_capacity(hs_v.len()); tp_v.len()];
    for ((i, _), c) in cells.iter().zip(computed) {
        rows[*i].push(c);
    }
    let mean = transfer.rows.iter().map(|r| r.mean).fold(f64::INFINITY, f64::min);
    let note = (threshold >= mean).then(|| {
        format!(
            "the threshold {:.3} kN is at or above the mean (static) value {:.3} kN of {}: every sea state has probability 1",
            threshold / 1e3,
            mean / 1e3,
            transfer.output
        )
    });
    let gamma = match template {
        WaveSpectrum::Jonswap { gamma, .. } => *gamma,
        _ => 1.0,
    };
    Ok(OperabilityTable { output: transfer.output.clone(), hs_m: hs_v, tp_s: tp_v, cells: rows, gamma, threshold, duration_s, mean, note })
}

impl OperabilityTable {
    /// The CSV text: one row per sea state, `hs_m,tp_s,std_kN,tz_s,probability,
    /// largest_segment,wave_energy_outside,acceptable` (acceptable: probability <= `acceptable`).
    pub fn to_csv(&self, acceptable: f64) -> String {
        let mut s = String::from("hs_m,tp_s,std_kN,tz_s,probability,largest_segment,wave_energy_outside,acceptable\n");
        for row in &self.cells {
            for c in row {
                s.push_str(&format!(
                    "{},{},{:.6},{:.4},{:.6e},{},{:.3e},{}\n",
                    c.hs_m,
                    c.tp_s,
                    c.std / 1e3,
                    c.tz_s,
                    c.probability,
                    c.largest_segment.map_or(String::new(), |l| format!("{l:.6e}")),
                    c.wave_energy_outside,
                    c.probability <= acceptable
                ));
            }
        }
        s
    }

    /// For each Tp, the largest Hs of the grid whose probability is at most `acceptable`
    /// (`None` if even the smallest Hs exceeds it).
    pub fn limiting_hs(&self, acceptable: f64) -> Vec<(f64, Option<f64>)> {
        self.cells
            .iter()
            .zip(&self.tp_s)
            .map(|(row, &tp)| (tp, row.iter().filter(|c| c.probability <= acceptable).map(|c| c.hs_m).fold(None, |m: Option<f64>, h| Some(m.map_or(h, |m| m.max(h))))))
            .collect()
    }
}
