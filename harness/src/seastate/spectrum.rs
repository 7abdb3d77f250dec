//! One-sided wave-elevation spectra S(w) [m^2 s/rad] over angular frequency w [rad/s], so
//! that the elevation variance is `m0 = integral of S(w) dw` [m^2] and the significant wave
//! height `Hs = 4 sqrt(m0)`.
//!
//! **Pierson-Moskowitz** in its two-parameter (ITTC / Bretschneider) form, with peak
//! frequency `wp = 2 pi / Tp`:
//!
//! ```text
//!     S_PM(w) = 5/16 Hs^2 wp^4 w^-5 exp(-5/4 (wp/w)^4)
//! ```
//!
//! whose zeroth moment is exactly `Hs^2 / 16` (substitute `u = 5/4 (wp/w)^4`: the integral
//! is `A / (4 B)` with `A = 5/16 Hs^2 wp^4`, `B = 5/4 wp^4`). Its higher moments are
//! `m_n = A/4 B^((n-4)/4) Gamma(1 - n/4)` for n < 4; m4 diverges logarithmically (the
//! w^-5 tail), so m4 needs an upper cut-off.
//!
//! **JONSWAP** (DNV-RP-C205 3.5.5) is the PM shape times the peak enhancement:
//!
//! ```text
//!     S_J(w) = C(gamma) S_PM(w) gamma^exp(-(w - wp)^2 / (2 sigma^2 wp^2)),
//!     sigma = 0.07 for w <= wp, 0.09 for w > wp
//! ```
//!
//! Normalisation: with [`JonswapNormalisation::Exact`] (the default) C(gamma) is computed
//! by numerical integration so that m0 is exactly `Hs^2 / 16` for every gamma, as for PM:
//! the parameter Hs then *is* the spectrum's significant wave height `4 sqrt(m0)`.
//! [`JonswapNormalisation::Dnv`] uses DNV's closed form `C = 1 - 0.287 ln(gamma)`, which
//! is within 0.25 % of exact for 1 <= gamma <= 5 and 1.75 % off at gamma = 7 (0.4415
//! against 0.4494). gamma = 1 is PM exactly.
//!
//! A **tabulated** spectrum is piecewise linear between its points and zero outside them;
//! its moments are integrated exactly for that shape. The CSV format is described in
//! `docs/rao-format.md` (section "Tabulated wave spectrum").

use std::f64::consts::PI;
use std::path::Path;

use serde::Serialize;

use super::{positive, SeastateError};

/// How the JONSWAP scale factor C(gamma) is chosen; see the module documentation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum JonswapNormalisation {
    /// C from numerical integration: m0 = Hs^2/16 exactly.
    Exact,
    /// DNV-RP-C205's closed form C = 1 - 0.287 ln(gamma).
    Dnv,
}

/// A one-sided wave-elevation spectrum; see the module documentation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum WaveSpectrum {
    /// Hs [m], Tp [s].
    PiersonMoskowitz { hs: f64, tp: f64 },
    /// Hs [m], Tp [s], gamma [-], and the scale factor `c` in use.
    Jonswap { hs: f64, tp: f64, gamma: f64, normalisation: JonswapNormalisation, c: f64 },
    /// Piecewise-linear table.
    Tabulated(TabulatedSpectrum),
}

/// A tabulated spectrum: strictly increasing w [rad/s] with densities S [m^2 s/rad] >= 0.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TabulatedSpectrum {
    /// Angular frequencies [rad/s], strictly increasing, >= 0.
    pub omega: Vec<f64>,
    /// Densities S(w) [m^2 s/rad], >= 0.
    pub density: Vec<f64>,
    /// Where it came from (file name or "in memory"), for messages.
    pub source: String,
}

/// Spectral moments `m_n = integral_0^omega_max w^n S(w) dw` (units m^2 (rad/s)^n).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SpectralMoments {
    pub m0: f64,
    pub m1: f64,
    pub m2: f64,
    pub m4: f64,
    /// The upper integration limit [rad/s] (m4 of PM and JONSWAP depends on it).
    pub omega_max: f64,
}

impl SpectralMoments {
    /// Significant wave height 4 sqrt(m0) [m].
    pub fn hs(&self) -> f64 {
        4.0 * self.m0.sqrt()
    }
    /// Mean zero-upcrossing period 2 pi sqrt(m0/m2) [s].
    pub fn tz(&self) -> f64 {
        2.0 * PI * (self.m0 / self.m2).sqrt()
    }
    /// Mean period 2 pi m0/m1 [s].
    pub fn t1(&self) -> f64 {
        2.0 * PI * self.m0 / self.m1
    }
    /// Spectral bandwidth parameter sqrt(1 - m2^2/(m0 m4)) [-].
    pub fn bandwidth(&self) -> f64 {
        (1.0 - self.m2 * self.m2 / (self.m0 * self.m4)).max(0.0).sqrt()
    }
}

/// Below `LOW * wp` the PM factor exp(-5/4 (wp/w)^4) is below 1e-86 000: zero.
const LOW: f64 = 0.05;
/// The analytic spectra are integrated numerically up to `HIGH * wp`; above it they are
/// `C A w^-5 (1 - B w^-4)` to relative 2e-14 and integrated in closed form.
const HIGH: f64 = 50.0;
/// Simpson intervals on each side of the peak (in ln w).
const SIMPSON_INTERVALS: usize = 20_000;

impl WaveSpectrum {
    /// Pierson-Moskowitz for significant wave height `hs` [m] and peak period `tp` [s].
    pub fn pierson_moskowitz(hs: f64, tp: f64) -> Result<Self, SeastateError> {
        Ok(WaveSpectrum::PiersonMoskowitz { hs: positive("Hs", hs)?, tp: positive("Tp", tp)? })
    }

    /// JONSWAP with the exact normalisation (m0 = Hs^2/16).
    pub fn jonswap(hs: f64, tp: f64, gamma: f64) -> Result<Self, SeastateError> {
        Self::jonswap_with(hs, tp, gamma, JonswapNormalisation::Exact)
    }

    /// JONSWAP with a chosen normalisation; gamma must be in [1, 20].
    pub fn jonswap_with(hs: f64, tp: f64, gamma: f64, normalisation: JonswapNormalisation) -> Result<Self, SeastateError> {
        let (hs, tp) = (positive("Hs", hs)?, positive("Tp", tp)?);
        if !(gamma.is_finite() && (1.0..=20.0).contains(&gamma)) {
            return Err(SeastateError::InvalidValue {
                name: "gamma".into(),
                value: gamma,
                reason: "the JONSWAP peak enhancement factor must be between 1 and 20".into(),
            });
        }
        let c = match normalisation {
            JonswapNormalisation::Dnv => 1.0 - 0.287 * gamma.ln(),
            JonswapNormalisation::Exact => {
                let raw = WaveSpectrum::Jonswap { hs, tp, gamma, normalisation, c: 1.0 };
                let m0 = raw.moment(0, None)?;
                hs * hs / 16.0 / m0
            }
        };
        Ok(WaveSpectrum::Jonswap { hs, tp, gamma, normalisation, c })
    }

    /// A tabulated spectrum from points (w [rad/s], S [m^2 s/rad]).
    pub fn tabulated(omega: Vec<f64>, density: Vec<f64>, source: &str) -> Result<Self, SeastateError> {
        Ok(WaveSpectrum::Tabulated(TabulatedSpectrum::new(omega, density, source)?))
    }

    /// Peak angular frequency [rad/s] (for a table: the frequency of its largest density).
    pub fn peak_omega(&self) -> f64 {
        match self {
            WaveSpectrum::PiersonMoskowitz { tp, .. } | WaveSpectrum::Jonswap { tp, .. } => 2.0 * PI / tp,
            WaveSpectrum::Tabulated(t) => {
                let i = (0..t.density.len()).fold(0, |b, i| if t.density[i] > t.density[b] { i } else { b });
                t.omega[i]
            }
        }
    }

    /// Spectral density S(w) [m^2 s/rad] at `omega` [rad/s]; zero for w <= 0.
    pub fn density(&self, omega: f64) -> f64 {
        if omega.is_nan() || omega <= 0.0 {
            return 0.0;
        }
        match self {
            WaveSpectrum::PiersonMoskowitz { hs, tp } => pm(*hs, *tp, omega),
            WaveSpectrum::Jonswap { hs, tp, gamma, c, .. } => {
                let wp = 2.0 * PI / tp;
                let sigma = if omega <= wp { 0.07 } else { 0.09 };
                let r = (-(omega - wp).powi(2) / (2.0 * sigma * sigma * wp * wp)).exp();
                c * pm(*hs, *tp, omega) * gamma.powf(r)
            }
            WaveSpectrum::Tabulated(t) => t.density(omega),
        }
    }

    /// Density per hertz S(f) = 2 pi S(w = 2 pi f) [m^2/Hz] at `f_hz` [Hz].
    pub fn density_hz(&self, f_hz: f64) -> f64 {
        2.0 * PI * self.density(2.0 * PI * f_hz)
    }

    /// The spectral moment `m_n = integral_0^omega_max w^n S(w) dw` for n = 0..=4
    /// (`omega_max = None`: to infinity). For PM and JONSWAP, m4 to infinity diverges and is
    /// an error; give a cut-off.
    pub fn moment(&self, n: u32, omega_max: Option<f64>) -> Result<f64, SeastateError> {
        if n > 4 {
            return Err(SeastateError::Invalid(format!("spectral moment m{n}: only m0 to m4 are supported")));
        }
        if let Some(w) = omega_max {
            positive("omega_max", w)?;
        }
        match self {
            WaveSpectrum::Tabulated(t) => Ok(t.moment(n, omega_max.unwrap_or(f64::INFINITY))),
            WaveSpectrum::PiersonMoskowitz { hs, tp } | WaveSpectrum::Jonswap { hs, tp, .. } => {
                if n == 4 && omega_max.is_none() {
                    return Err(SeastateError::Invalid(
                        "m4 of a Pierson-Moskowitz or JONSWAP spectrum diverges (w^-5 tail): give an upper cut-off frequency".into(),
                    ));
                }
                let wp = 2.0 * PI / tp;
                let w_max = omega_max.unwrap_or(f64::INFINITY);
                let lo = LOW * wp;
                if w_max <= lo {
                    return Ok(0.0);
                }
                let f = |x: f64| {
                    let w = x.exp();
                    self.density(w) * w.powi(n as i32 + 1)
                };
                let hi = w_max.min(HIGH * wp);
                let mut sum = 0.0;
                // Split at the peak, where the JONSWAP width sigma changes.
                if hi <= wp {
                    sum += simpson(f, lo.ln(), hi.ln(), SIMPSON_INTERVALS);
                } else {
                    sum += simpson(f, lo.ln(), wp.ln(), SIMPSON_INTERVALS);
                    sum += simpson(f, wp.ln(), hi.ln(), SIMPSON_INTERVALS);
                }
                if w_max > HIGH * wp {
                    // Tail: C A w^(n-5) (1 - B w^-4), the peak factor being 1 there.
                    let c = match self {
                        WaveSpectrum::Jonswap { c, .. } => *c,
                        _ => 1.0,
                    };
                    let a = 5.0 / 16.0 * hs * hs * wp.powi(4);
                    let b = 1.25 * wp.powi(4);
                    let from = HIGH * wp;
                    let power_integral = |p: i32| -> f64 {
                        // integral_from^w_max w^p dw, p != -1 unless n == 4
                        if p == -1 {
                            (w_max / from).ln()
                        } else if w_max.is_infinite() {
                            -from.powi(p + 1) / (p + 1) as f64
                        } else {
                            (w_max.powi(p + 1) - from.powi(p + 1)) / (p + 1) as f64
                        }
                    };
                    let n = n as i32;
                    sum += c * a * (power_integral(n - 5) - b * power_integral(n - 9));
                }
                Ok(sum)
            }
        }
    }

    /// m0, m1, m2 and m4 up to `omega_max` [rad/s].
    pub fn moments(&self, omega_max: f64) -> Result<SpectralMoments, SeastateError> {
        Ok(SpectralMoments {
            m0: self.moment(0, Some(omega_max))?,
            m1: self.moment(1, Some(omega_max))?,
            m2: self.moment(2, Some(omega_max))?,
            m4: self.moment(4, Some(omega_max))?,
            omega_max,
        })
    }

    /// A short description for reports, e.g. `JONSWAP Hs 2 m, Tp 10 s, gamma 3.3`.
    pub fn describe(&self) -> String {
        match self {
            WaveSpectrum::PiersonMoskowitz { hs, tp } => format!("Pierson-Moskowitz Hs {hs} m, Tp {tp} s"),
            WaveSpectrum::Jonswap { hs, tp, gamma, normalisation, .. } => {
                let how = match normalisation {
                    JonswapNormalisation::Exact => "scaled to m0 = Hs^2/16",
                    JonswapNormalisation::Dnv => "DNV-RP-C205's scale 1 - 0.287 ln(gamma)",
                };
                format!("JONSWAP Hs {hs} m, Tp {tp} s, gamma {gamma} ({how})")
            }
            WaveSpectrum::Tabulated(t) => format!("tabulated spectrum {} ({} points)", t.source, t.omega.len()),
        }
    }
}

fn pm(hs: f64, tp: f64, omega: f64) -> f64 {
    let wp = 2.0 * PI / tp;
    let ratio4 = (wp / omega).powi(4);
    5.0 / 16.0 * hs * hs * wp.powi(4) / omega.powi(5) * (-1.25 * ratio4).exp()
}

/// Composite Simpson rule with `n` (even) intervals on [a, b].
fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let n = n + n % 2;
    let h = (b - a) / n as f64;
    let mut s = f(a) + f(b);
    for i in 1..n {
        let x = a + h * i as f64;
        s += if i % 2 == 1 { 4.0 } else { 2.0 } * f(x);
    }
    s * h / 3.0
}

impl TabulatedSpectrum {
    /// Check and build: at least two points, w finite, >= 0 and strictly increasing, S
    /// finite and >= 0.
    pub fn new(omega: Vec<f64>, density: Vec<f64>, source: &str) -> Result<Self, SeastateError> {
        if omega.len() != density.len() || omega.len() < 2 {
            return Err(SeastateError::Invalid(format!(
                "{source}: a tabulated spectrum needs at least two (frequency, density) points of equal count, got {} and {}",
                omega.len(),
                density.len()
            )));
        }
        for i in 0..omega.len() {
            if !(omega[i].is_finite() && omega[i] >= 0.0) || (i > 0 && omega[i] <= omega[i - 1]) {
                return Err(SeastateError::Invalid(format!(
                    "{source}: point {}: frequencies must be finite, >= 0 and strictly increasing",
                    i + 1
                )));
            }
            if !(density[i].is_finite() && density[i] >= 0.0) {
                return Err(SeastateError::Invalid(format!("{source}: point {}: density must be finite and >= 0", i + 1)));
            }
        }
        Ok(TabulatedSpectrum { omega, density, source: source.to_string() })
    }

    /// Read a spectrum table (CSV, `docs/rao-format.md`): a header naming the frequency
    /// column `omega [rad/s]` or `f [Hz]` and the density column `S [m^2 s/rad]` or
    /// `S [m^2/Hz]`, in either order; `#` starts a comment line. Every error names the
    /// file, line and column.
    pub fn load(path: &Path) -> Result<Self, SeastateError> {
        let table = super::rao::CsvTable::read(path)?;
        let (f_col, f_scale) = table.find_one(&[("omega [rad/s]", 1.0), ("f [Hz]", 2.0 * PI)], "frequency")?;
        let density_options: [(&str, f64); 2] = [("S [m^2 s/rad]", 1.0), ("S [m^2/Hz]", 1.0 / (2.0 * PI))];
        let (s_col, s_scale) = table.find_one(&density_options, "spectral density")?;
        table.reject_unknown(&[f_col, s_col])?;
        let mut omega = Vec::with_capacity(table.rows.len());
        let mut density = Vec::with_capacity(table.rows.len());
        for row in 0..table.rows.len() {
            let w = table.number(row, f_col)? * f_scale;
            if w < 0.0 {
                return Err(table.error(row, f_col, "frequency must not be negative"));
            }
            if let Some(&prev) = omega.last() {
                if w <= prev {
                    return Err(table.error(row, f_col, "frequencies must be strictly increasing"));
                }
            }
            let s = table.number(row, s_col)? * s_scale;
            if s < 0.0 {
                return Err(table.error(row, s_col, "spectral density must not be negative"));
            }
            omega.push(w);
            density.push(s);
        }
        if omega.len() < 2 {
            return Err(SeastateError::File { path: path.to_path_buf(), message: "a spectrum table needs at least two rows".into() });
        }
        TabulatedSpectrum::new(omega, density, &path.display().to_string())
    }

    /// Linear interpolation; zero outside the table.
    pub fn density(&self, omega: f64) -> f64 {
        let (w, s) = (&self.omega, &self.density);
        if omega < w[0] || omega > w[w.len() - 1] {
            return 0.0;
        }
        let i = w.partition_point(|&x| x <= omega).clamp(1, w.len() - 1);
        let t = (omega - w[i - 1]) / (w[i] - w[i - 1]);
        s[i - 1] + t * (s[i] - s[i - 1])
    }

    /// Exact moment of the piecewise-linear shape up to `omega_max`.
    pub fn moment(&self, n: u32, omega_max: f64) -> f64 {
        let n = n as i32;
        let mut total = 0.0;
        for i in 1..self.omega.len() {
            let (a, mut b) = (self.omega[i - 1], self.omega[i]);
            if a >= omega_max {
                break;
            }
            let (sa, mut sb) = (self.density[i - 1], self.density[i]);
            if b > omega_max {
                sb = sa + (sb - sa) * (omega_max - a) / (b - a);
                b = omega_max;
            }
            // S = p + q w on [a, b]
            let q = (sb - sa) / (b - a);
            let p = sa - q * a;
            let pw = |k: i32| (b.powi(k) - a.powi(k)) / k as f64;
            total += p * pw(n + 1) + q * pw(n + 2);
        }
        total
    }
}
