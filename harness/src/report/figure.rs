//! The figure data model: plain numbers with their axis labels (units in the labels, e.g.
//! `time [s]`, `force [kN]`). Everything is `Serialize`, so a report's `figures.json` holds
//! exactly what was plotted.

use serde::Serialize;

use super::ReportError;

/// One named curve or point set: `x[i]`, `y[i]`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Series {
    pub name: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
}

impl Series {
    pub fn new(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Series { name: name.into(), x, y }
    }

    /// A series sampled at `t0 + i dt`.
    pub fn uniform(name: impl Into<String>, t0: f64, dt: f64, y: Vec<f64>) -> Self {
        let x = (0..y.len()).map(|i| t0 + dt * i as f64).collect();
        Series { name: name.into(), x, y }
    }
}

/// One bar of a binned spectrum: energy density over [f_first, f_last].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EnergyBar {
    pub f_first: f64,
    pub f_last: f64,
    pub density: f64,
}

/// A vertical marker line at `x` with a label (e.g. a natural frequency).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Marker {
    pub x: f64,
    pub label: String,
}

/// A shaded interval `[from, to]` of the x axis (e.g. a slack event).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Span {
    pub from: f64,
    pub to: f64,
}

/// One transfer function of a magnitude/phase plot.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BodeSeries {
    pub name: String,
    pub frequency: Vec<f64>,
    pub magnitude: Vec<f64>,
    /// Phase [deg].
    pub phase_deg: Vec<f64>,
}

/// What a figure shows.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Plot {
    /// Several series against time.
    TimeTraces { x_label: String, y_label: String, series: Vec<Series> },
    /// Spectral densities against frequency; `log_y` drops values <= 0.
    Spectrum { x_label: String, y_label: String, series: Vec<Series>, log_y: bool },
    /// Equal-energy bins as bars, optionally over the unbinned spectrum.
    BinnedSpectrum { x_label: String, y_label: String, bars: Vec<EnergyBar>, overlay: Option<Series> },
    /// Heat map: `power[i][j]` at time `times[i]` and frequency `frequencies[j]` (both
    /// increasing, the cells centred on them); `log` colours by log10 of the power.
    Spectrogram { x_label: String, y_label: String, colour_label: String, times: Vec<f64>, frequencies: Vec<f64>, power: Vec<Vec<f64>>, log: bool },
    /// Normalised cross-covariance against lag [s], with the best lag marked.
    CrossCovariance { x_label: String, y_label: String, lag: Vec<f64>, values: Vec<f64>, best_lag: Option<f64> },
    /// Peak pairs: measured (x) against predicted (y), with the line y = x.
    PeakScatter { x_label: String, y_label: String, x: Vec<f64>, y: Vec<f64> },
    /// Time traces over shaded intervals (labelled `shaded_label` in the legend), with
    /// optional marked points (e.g. the snap-load peaks after slack events).
    ShadedTimeTraces { x_label: String, y_label: String, series: Vec<Series>, shaded: Vec<Span>, shaded_label: String, points: Option<Series> },
    /// Magnitude (top) and phase (bottom) against frequency, with vertical markers.
    MagnitudePhase { x_label: String, magnitude_label: String, series: Vec<BodeSeries>, markers: Vec<Marker>, log_x: bool, log_magnitude: bool },
}

/// A figure of a report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Figure {
    /// Identifier: letters, digits, `-` and `_` (used for anchors and file names).
    pub id: String,
    pub title: String,
    /// A sentence or two under the figure.
    pub caption: String,
    pub plot: Plot,
}

impl Figure {
    pub fn new(id: impl Into<String>, title: impl Into<String>, plot: Plot) -> Self {
        Figure { id: id.into(), title: title.into(), caption: String::new(), plot }
    }

    pub fn with_caption(mut self, caption: impl Into<String>) -> Self {
        self.caption = caption.into();
        self
    }

    fn err(&self, reason: impl Into<String>) -> ReportError {
        ReportError::Data { figure: self.id.clone(), reason: reason.into() }
    }

    /// Check the data can be plotted: a valid id, at least one point, matching lengths,
    /// finite numbers, increasing spectrogram axes. Every error names the series and index.
    pub fn validate(&self) -> Result<(), ReportError> {
        if self.id.is_empty() || !self.id.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') {
            return Err(self.err("the id must be non-empty letters, digits, `-` and `_`"));
        }
        let series_ok = |s: &Series| -> Result<(), ReportError> {
            if s.x.len() != s.y.len() {
                return Err(self.err(format!("series `{}` has {} x and {} y values", s.name, s.x.len(), s.y.len())));
            }
            if s.x.is_empty() {
                return Err(self.err(format!("series `{}` is empty", s.name)));
            }
            finite(self, &s.name, "x", &s.x)?;
            finite(self, &s.name, "y", &s.y)
        };
        match &self.plot {
            Plot::TimeTraces { series, .. } | Plot::Spectrum { series, .. } => {
                if series.is_empty() {
                    return Err(self.err("no series to plot"));
                }
                series.iter().try_for_each(series_ok)
            }
            Plot::BinnedSpectrum { bars, overlay, .. } => {
                if bars.is_empty() {
                    return Err(self.err("no bins to plot"));
                }
                for (i, b) in bars.iter().enumerate() {
                    if !(b.f_first.is_finite() && b.f_last.is_finite() && b.density.is_finite() && b.f_last >= b.f_first) {
                        return Err(self.err(format!("bin {i} is not finite or has f_last < f_first")));
                    }
                }
                overlay.iter().try_for_each(series_ok)
            }
            Plot::Spectrogram { times, frequencies, power, .. } => {
                if times.is_empty() || frequencies.is_empty() {
                    return Err(self.err("the spectrogram has no times or no frequencies"));
                }
                if power.len() != times.len() || power.iter().any(|r| r.len() != frequencies.len()) {
                    return Err(self.err(format!("power must be {} rows of {} values", times.len(), frequencies.len())));
                }
                finite(self, "times", "t", times)?;
                finite(self, "frequencies", "f", frequencies)?;
                if times.windows(2).any(|w| w[1] <= w[0]) || frequencies.windows(2).any(|w| w[1] <= w[0]) {
                    return Err(self.err("times and frequencies must be strictly increasing"));
                }
                for (i, row) in power.iter().enumerate() {
                    finite(self, &format!("power row {i}"), "value", row)?;
                }
                Ok(())
            }
            Plot::ShadedTimeTraces { series, shaded, points, .. } => {
                if series.is_empty() {
                    return Err(self.err("no series to plot"));
                }
                series.iter().try_for_each(series_ok)?;
                for (i, sp) in shaded.iter().enumerate() {
                    if !(sp.from.is_finite() && sp.to.is_finite() && sp.to >= sp.from) {
                        return Err(self.err(format!("shaded interval {i} is not finite or ends before it starts")));
                    }
                }
                points.iter().try_for_each(series_ok)
            }
            Plot::CrossCovariance { lag, values, .. } => series_ok(&Series::new("cross-covariance", lag.clone(), values.clone())),
            Plot::PeakScatter { x, y, .. } => series_ok(&Series::new("peak pairs", x.clone(), y.clone())),
            Plot::MagnitudePhase { series, markers, .. } => {
                if series.is_empty() {
                    return Err(self.err("no transfer function to plot"));
                }
                for s in series {
                    series_ok(&Series::new(&s.name, s.frequency.clone(), s.magnitude.clone()))?;
                    series_ok(&Series::new(format!("{} phase", s.name), s.frequency.clone(), s.phase_deg.clone()))?;
                }
                for m in markers {
                    if !m.x.is_finite() {
                        return Err(self.err(format!("marker `{}` is not finite", m.label)));
                    }
                }
                Ok(())
            }
        }
    }
}

fn finite(fig: &Figure, series: &str, axis: &str, v: &[f64]) -> Result<(), ReportError> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => Err(fig.err(format!("series `{series}`: {axis}[{i}] = {} is not finite", v[i]))),
    }
}
