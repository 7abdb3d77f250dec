//! Seeded random-phase synthesis of ship motions from a wave spectrum and an RAO table.
//!
//! The band [w_lo, w_hi] is cut into N equal bins of width dw. Component i takes a
//! frequency w_i drawn uniformly inside bin i (so the record does not repeat after
//! 2 pi / dw, and `E[S(w_i)] dw` is exactly the bin's share of m0), a wave amplitude
//! `a_i = sqrt(2 S(w_i) dw)` and a phase `phi_i` uniform in [0, 2 pi). With the complex RAO
//! `H_j(w)` of motion j (surge, heave, pitch; [`super::rao`] conventions):
//!
//! ```text
//!     zeta(t)   = sum_i a_i cos(w_i t + phi_i)                       wave elevation at the CoG [m]
//!     x_j(t)    = sum_i Re( a_i H_j(w_i) e^{i (w_i t + phi_i)} )      motion [m or rad]
//!     x_j'(t)   = sum_i Re( i w_i a_i H_j(w_i) e^{i (...)} )          exact velocity
//!     x_j''(t)  = sum_i Re( -w_i^2 a_i H_j(w_i) e^{i (...)} )         exact acceleration
//! ```
//!
//! The variance of x_j over a long record tends to `sum_i a_i^2 |H_j|^2 / 2`
//! ([`MotionSynthesis::expected_variance`]), whose expectation over the seeds is the
//! response spectrum's m0, `integral |H_j|^2 S dw` over the band. Everything is
//! reproducible from the seed: the generator is `rand`'s Xoshiro256++ (a documented,
//! portable algorithm) seeded with `seed_from_u64`.

use std::f64::consts::PI;

use num_complex::Complex64;
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use serde::Serialize;

use super::rao::{Motion, RaoTable};
use super::spectrum::WaveSpectrum;
use super::SeastateError;

/// Options of [`MotionSynthesis::new`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SynthesisOptions {
    /// Seed of the random frequencies and phases.
    pub seed: u64,
    /// Number of harmonic components N (default 1000).
    pub components: usize,
    /// Lower band edge [rad/s]; default: the larger of the RAO table's lowest frequency
    /// and 0.3 w_p (below which a PM/JONSWAP spectrum holds no energy worth a component).
    pub omega_min: Option<f64>,
    /// Upper band edge [rad/s]; default: the smaller of the RAO table's highest frequency
    /// and 8 w_p.
    pub omega_max: Option<f64>,
    /// Largest fraction of the wave spectrum's m0 that may fall outside the band before
    /// [`MotionSynthesis::new`] refuses (default 0.01): an RAO table that does not cover
    /// the sea state is an error, not a silent loss of energy.
    pub max_dropped_fraction: f64,
}

impl Default for SynthesisOptions {
    fn default() -> Self {
        SynthesisOptions { seed: 1, components: 1000, omega_min: None, omega_max: None, max_dropped_fraction: 0.01 }
    }
}

/// One harmonic component.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Component {
    /// Angular frequency [rad/s].
    pub omega: f64,
    /// Wave amplitude a_i [m].
    pub amplitude: f64,
    /// Random phase phi_i [rad].
    pub phase: f64,
    /// `a_i H_j(w_i)` for surge [m], heave [m], pitch [rad], as (re, im).
    #[serde(skip)]
    pub motion: [Complex64; 3],
}

/// A synthesised sea state: evaluate the wave elevation and the nine model inputs at any
/// time [s].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MotionSynthesis {
    pub components: Vec<Component>,
    /// Band [rad/s] the components cover.
    pub band: (f64, f64),
    /// Wave m0 [m^2] of the whole spectrum and of the band.
    pub wave_m0_total: f64,
    pub wave_m0_band: f64,
    pub options: SynthesisOptions,
    /// Description of the spectrum and the RAO source, for reports.
    pub spectrum: String,
    pub rao_source: String,
}

/// The most harmonic components a synthesis may have.
pub const MAX_COMPONENTS: usize = 100_000;

impl MotionSynthesis {
    /// Draw the components. Errors: a bad option, an empty band, or a band (the RAO
    /// table's range) that leaves more than `max_dropped_fraction` of m0 out, naming the
    /// RAO file.
    pub fn new(spectrum: &WaveSpectrum, rao: &RaoTable, options: SynthesisOptions) -> Result<Self, SeastateError> {
        if options.components == 0 {
            return Err(SeastateError::Invalid("the synthesis needs at least one component".into()));
        }
        if options.components > MAX_COMPONENTS {
            return Err(SeastateError::Invalid(format!(
                "{} components: at most {MAX_COMPONENTS} (each costs a sine per sample; beyond some thousands the spectrum is resolved and more add run time, not accuracy)",
                options.components
            )));
        }
        let wp = spectrum.peak_omega();
        let (r_lo, r_hi) = rao.omega_range();
        let lo = options.omega_min.unwrap_or_else(|| r_lo.max(0.3 * wp));
        let hi = options.omega_max.unwrap_or_else(|| r_hi.min(8.0 * wp));
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
            return Err(SeastateError::Invalid(format!("synthesis band [{lo}, {hi}] rad/s is empty or invalid")));
        }
        if lo < r_lo || hi > r_hi {
            return Err(SeastateError::File {
                path: rao.source.clone(),
                message: format!("the synthesis band [{lo}, {hi}] rad/s reaches outside the RAO table's range [{r_lo}, {r_hi}] rad/s"),
            });
        }
        let total = match spectrum {
            WaveSpectrum::Tabulated(t) => t.moment(0, f64::INFINITY),
            _ => spectrum.moment(0, None)?,
        };
        let band_m0 = spectrum.moment(0, Some(hi))? - spectrum.moment(0, Some(lo))?;
        if total.is_nan() || total <= 0.0 {
            return Err(SeastateError::Invalid(format!("{} holds no energy", spectrum.describe())));
        }
        let dropped = 1.0 - band_m0 / total;
        if dropped > options.max_dropped_fraction {
            return Err(SeastateError::File {
                path: rao.source.clone(),
                message: format!(
                    "the RAO table's range [{r_lo:.4}, {r_hi:.4}] rad/s (band [{lo:.4}, {hi:.4}]) leaves {:.2} % of the wave variance of {} out (limit {:.2} %)",
                    100.0 * dropped,
                    spectrum.describe(),
                    100.0 * options.max_dropped_fraction
                ),
            });
        }
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(options.seed);
        let n = options.components;
        let dw = (hi - lo) / n as f64;
        let mut components = Vec::with_capacity(n);
        for i in 0..n {
            let u: f64 = rng.random();
            let omega = lo + dw * (i as f64 + u);
            let phase = 2.0 * PI * rng.random::<f64>();
            let amplitude = (2.0 * spectrum.density(omega) * dw).sqrt();
            let motion = Motion::ALL.map(|m| amplitude * rao.at(m, omega).expect("the band lies inside the RAO table"));
            components.push(Component { omega, amplitude, phase, motion });
        }
        Ok(MotionSynthesis {
            components,
            band: (lo, hi),
            wave_m0_total: total,
            wave_m0_band: band_m0,
            options,
            spectrum: spectrum.describe(),
            rao_source: rao.source.display().to_string(),
        })
    }

    /// Wave elevation at the ship's CoG [m] at time `t` [s].
    pub fn elevation(&self, t: f64) -> f64 {
        self.components.iter().map(|c| c.amplitude * (c.omega * t + c.phase).cos()).sum()
    }

    /// The nine model inputs at time `t` [s], model.md order and units: surge [m], heave
    /// [m], pitch [rad] (bow down), their velocities [m/s, m/s, rad/s] and accelerations
    /// [m/s2, m/s2, rad/s2], all exact derivatives of the displacement sums.
    pub fn inputs(&self, t: f64) -> [f64; 9] {
        let mut u = [0.0; 9];
        for c in &self.components {
            let (s, co) = (c.omega * t + c.phase).sin_cos();
            let w = c.omega;
            for j in 0..3 {
                let h = c.motion[j];
                let x = h.re * co - h.im * s;
                u[j] += x;
                u[3 + j] -= w * (h.re * s + h.im * co);
                u[6 + j] -= w * w * x;
            }
        }
        u
    }

    /// [`MotionSynthesis::inputs`] at `t0 + i dt` for i in 0..n.
    pub fn series(&self, t0: f64, dt: f64, n: usize) -> Vec<[f64; 9]> {
        (0..n).map(|i| self.inputs(t0 + dt * i as f64)).collect()
    }

    /// The variance each displacement tends to over a long record, `sum a_i^2 |H_j|^2 / 2`
    /// (surge [m^2], heave [m^2], pitch [rad^2]).
    pub fn expected_variance(&self) -> [f64; 3] {
        let mut v = [0.0; 3];
        for c in &self.components {
            for (vj, h) in v.iter_mut().zip(&c.motion) {
                *vj += h.norm_sqr() / 2.0;
            }
        }
        v
    }

    /// The wave elevation's long-record variance `sum a_i^2 / 2` [m^2].
    pub fn expected_elevation_variance(&self) -> f64 {
        self.components.iter().map(|c| c.amplitude * c.amplitude / 2.0).sum()
    }
}

/// The response spectrum's moment `integral_lo^hi w^n |H_j(w)|^2 S(w) dw` by Simpson's rule
/// on `intervals` intervals (a deterministic reference for the synthesis).
pub fn response_moment(spectrum: &WaveSpectrum, rao: &RaoTable, motion: Motion, n: i32, band: (f64, f64), intervals: usize) -> f64 {
    let f = |w: f64| rao.at(motion, w).map_or(0.0, |h| h.norm_sqr()) * spectrum.density(w) * w.powi(n);
    let m = intervals + intervals % 2;
    let h = (band.1 - band.0) / m as f64;
    let mut s = f(band.0) + f(band.1);
    for i in 1..m {
        s += if i % 2 == 1 { 4.0 } else { 2.0 } * f(band.0 + h * i as f64);
    }
    s * h / 3.0
}
