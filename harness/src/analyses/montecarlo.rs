//! Monte Carlo uplift: seeded time-domain realisations of a sea state, counting those in
//! which the force falls below the threshold at least once.
//!
//! Each realisation is a random sum over the frequencies `w_k = k dw` inside the RAO
//! table's range, `dw = 2 pi / (N dt)` with N the FFT length (at least the record length,
//! so the record does not repeat within the duration), with complex Gaussian coefficients
//! `A_k Z_k`: `A_k = sqrt(2 S_eta(w_k) dw)` and `Z_k = sqrt(-ln u1) e^{i 2 pi u2}`
//! (Rayleigh amplitude with `E|Z|^2 = 1`, uniform phase; u1, u2 from Xoshiro256++ seeded
//! per realisation from `seed` and the realisation's index, so results do not depend on
//! the number of threads). Random amplitudes make each realisation an exactly Gaussian
//! process; fixed amplitudes with random phases only (as the motion synthesis of
//! [`crate::seastate::synthesis`] uses) give lighter tails when few components carry the
//! energy, and too few deep excursions for a narrow-band force. Sums are evaluated by one
//! inverse FFT per signal. Two methods:
//!
//! - [`McMethod::Spectral`]: the output itself, `y(t) = mean + Re sum_k A_k G(w_k)
//!   e^{i(w_k t + eps_k)}` with the exact frequency response G at every w_k: a realisation
//!   of exactly the Gaussian process the spectral estimate assumes, so it checks the Rice +
//!   Poisson approximation alone. Fast.
//! - [`McMethod::Propagator`]: the nine inputs (`Re sum_k A_k RAO_c(w_k) (1, i w_k, -w_k^2)
//!   e^{i(...)}`) sampled every dt and run through [`hangoff_linear::Propagator`] (exact for
//!   inputs linear between samples) with the band-limited hold of [`super::timedomain`]
//!   (each component pre-filtered by `1/sinc^2(w dt/2)`; without it a stiff reeving's
//!   force would carry a large interpolation error), started in the steady state of the
//!   same sum (so there is no start-up transient). This checks the whole time-domain chain.
//! - [`McMethod::Fmu`]: the same nine inputs, pre-filtered the same way, driven through the
//!   vessel's FMU by the harness's master ([`super::fmu_drive`], straight lines between
//!   samples, the FMU's own coordinates). An FMU starts at static equilibrium, not in the
//!   steady state, so each realisation starts a warm-up earlier, at `-W`: the sum is
//!   periodic in the FFT length, so its samples before 0 are the buffer's last ones, and
//!   the samples from 0 on are those of the other methods. `W = ln(1e6) / r` with `r` the
//!   slowest modal decay rate (`zeta w`, or `w (zeta - sqrt(zeta^2 - 1))` for an overdamped
//!   mode), within 10 s and one FFT period, so that the start-up has decayed by 1e-6. The
//!   realisations run one after another (one FMU instance at a time).
//!
//! `min_tension` takes the smallest segment tension at every sample. A realisation counts
//! when a sample is below the threshold or a three-sample local minimum's parabola dips
//! below it ([`super::stats::falls_below`]).

use std::f64::consts::PI;
use std::sync::Arc;

use hangoff_linear::{frequency_response, LinearModel, MotionChannel};
use nalgebra::DVector;
use num_complex::Complex64;
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;
use rustfft::{Fft, FftPlanner};
use serde::Serialize;

use super::response::rao_at;
use super::stats::{clopper_pearson_interval, count_excursions, falls_below, wilson_interval, Interval};
use super::timedomain::{InputHold, MotionRecord, Runner, Start};
use crate::fmi::Fmu;
use super::{static_values, AnalysisError, OutputSel, Result};
use crate::seastate::{RaoTable, WaveSpectrum};

/// The most realisations one estimate may run.
pub const MAX_REALISATIONS: usize = 100_000;

/// How realisations are made (module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum McMethod {
    Spectral,
    Propagator,
    Fmu,
}

impl McMethod {
    /// Its name on the command line (`--mc-method`).
    pub fn name(self) -> &'static str {
        match self {
            McMethod::Spectral => "spectral",
            McMethod::Propagator => "propagator",
            McMethod::Fmu => "fmu",
        }
    }

    /// Parse `spectral`, `propagator` or `fmu`.
    pub fn parse(s: &str) -> Result<McMethod> {
        match s {
            "spectral" => Ok(McMethod::Spectral),
            "propagator" => Ok(McMethod::Propagator),
            "fmu" => Ok(McMethod::Fmu),
            _ => Err(AnalysisError::Invalid(format!("unknown Monte Carlo method '{s}'; use 'spectral', 'propagator' or 'fmu'"))),
        }
    }
}

/// Options of [`monte_carlo`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct McOptions {
    /// Number of realisations (>= 1).
    pub realisations: usize,
    /// Seed of the phases.
    pub seed: u64,
    /// Sample interval [s].
    pub dt: f64,
    pub method: McMethod,
    /// Two-sided confidence of the intervals (default 0.95).
    pub confidence: f64,
}

/// The Monte Carlo estimate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct McResult {
    pub method: McMethod,
    pub realisations: usize,
    /// Realisations with at least one excursion below the threshold.
    pub hits: usize,
    /// `hits / realisations`.
    pub probability: f64,
    pub confidence: f64,
    pub wilson: Interval,
    pub clopper_pearson: Interval,
    /// Mean number of down-crossings per realisation, sampled ones plus dips between
    /// samples ([`super::stats::count_excursions`]); compare with Rice's expected number,
    /// which is exact for the mean of a Gaussian process.
    pub mean_down_crossings: f64,
    /// Sample standard deviation of the number of down-crossings per realisation.
    pub std_down_crossings: f64,
    /// Mean over realisations of the sample variance of the (minimum) output [unit^2].
    pub mean_variance: f64,
    pub dt_s: f64,
    pub duration_s: f64,
    /// Harmonic components with energy, and the FFT length.
    pub components: usize,
    pub fft_len: usize,
    pub seed: u64,
    /// Warm-up before each realisation [s] (FMU method; 0 otherwise).
    pub warm_up_s: f64,
}

/// The smallest length >= n whose prime factors are 2, 3, 5 and 7 (fast FFT sizes).
#[allow(clippy::manual_is_multiple_of)] // is_multiple_of needs Rust 1.87; the workspace allows 1.85
pub fn smooth_fft_len(n: usize) -> usize {
    let mut m = n.max(2);
    loop {
        let mut r = m;
        for p in [2, 3, 5, 7] {
            while r % p == 0 {
                r /= p;
            }
        }
        if r == 1 {
            return m;
        }
        m += 1;
    }
}

/// The realisation's seed: SplitMix64 of `seed` and `index`, so realisation i of seed s
/// does not coincide with realisation i-1 of seed s+1.
pub fn realisation_seed(seed: u64, index: u64) -> u64 {
    let mix = |mut z: u64| {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    };
    mix(seed ^ mix(index))
}

/// The frequency components of a record: frequencies, amplitudes and what each
/// component does to the rows (and, for the propagator, to the inputs and DOFs).
struct Components {
    fft_len: usize,
    samples: usize,
    /// FFT bin of each component.
    bins: Vec<usize>,
    omega: Vec<f64>,
    amplitude: Vec<f64>,
    /// `[component][row]`: G of each row.
    rows: Vec<Vec<Complex64>>,
    /// `[component][channel]`: RAO_c (propagator method).
    rao: Vec<[Complex64; 3]>,
    /// `[component]`: DOF response per unit wave, `sum_c Q_c RAO_c` (propagator method).
    dofs: Vec<DVector<Complex64>>,
}

fn components(
    model: &LinearModel,
    output: OutputSel,
    rao: &RaoTable,
    spectrum: &WaveSpectrum,
    duration_s: f64,
    dt: f64,
    with_dofs: bool,
) -> Result<Components> {
    let samples = crate::signal::sample_count((duration_s / dt).floor() + 1.0)
        .map_err(|why| AnalysisError::InvalidValue { name: "duration [s]".into(), value: duration_s, reason: format!("a realisation at a step of {dt} s: {why}") })?;
    let (lo, hi) = rao.omega_range();
    // The FFT must hold the record and resolve up to hi below its Nyquist frequency.
    if hi >= PI / dt {
        return Err(AnalysisError::InvalidValue {
            name: "dt".into(),
            value: dt,
            reason: format!("the RAO table reaches {hi:.4} rad/s, at or above the Nyquist frequency pi/dt = {:.4} rad/s", PI / dt),
        });
    }
    let fft_len = smooth_fft_len(samples);
    let dw = 2.0 * PI / (fft_len as f64 * dt);
    let (k0, k1) = ((lo / dw).ceil() as usize, (hi / dw).floor() as usize);
    let mut bins = Vec::new();
    let mut omega = Vec::new();
    let mut amplitude = Vec::new();
    for k in k0.max(1)..=k1 {
        let w = k as f64 * dw;
        let a = (2.0 * spectrum.density(w) * dw).sqrt();
        if a > 0.0 {
            bins.push(k);
            omega.push(w);
            amplitude.push(a);
        }
    }
    if bins.is_empty() {
        return Err(AnalysisError::Invalid(format!(
            "the wave spectrum ({}) has no energy at the record's frequencies inside the RAO table's range [{lo:.4}, {hi:.4}] rad/s",
            spectrum.describe()
        )));
    }
    let damping = model.damping_matrix()?;
    let n_rows = output.rows(model).len();
    let per: Vec<(Vec<Complex64>, [Complex64; 3], DVector<Complex64>)> = omega
        .par_iter()
        .map(|&w| -> Result<_> {
            let fr = frequency_response(model, &damping, w)?;
            let r = rao_at(rao, w);
            let g = (0..n_rows)
                .map(|j| {
                    (0..3)
                        .map(|c| {
                            let ch = &fr.channels[c];
                            let h = match output {
                                OutputSel::Row(i) => ch.outputs[i],
                                OutputSel::Phi => ch.phi,
                                OutputSel::Dof(d) => ch.dofs[d],
                                OutputSel::MinTension => ch.segments[j],
                            };
                            h * r[c]
                        })
                        .sum()
                })
                .collect();
            let dofs = if with_dofs {
                MotionChannel::ALL.iter().enumerate().fold(DVector::zeros(model.n_dof()), |acc, (c, ch)| acc + &fr.channel(*ch).dofs * r[c])
            } else {
                DVector::zeros(0)
            };
            Ok((g, r, dofs))
        })
        .collect::<Result<_>>()?;
    let mut rows = Vec::with_capacity(per.len());
    let mut raos = Vec::with_capacity(per.len());
    let mut dofs = Vec::with_capacity(per.len());
    for (g, r, d) in per {
        rows.push(g);
        raos.push(r);
        dofs.push(d);
    }
    Ok(Components { fft_len, samples, bins, omega, amplitude, rows, rao: raos, dofs })
}

/// `Re sum_k c_k e^{i 2 pi k n / N}` for `-warm <= n < samples` (periodic in N), by one
/// inverse FFT.
fn synthesise(fft: &Arc<dyn Fft<f64>>, buf: &mut [Complex64], scratch: &mut [Complex64], warm: usize, samples: usize) -> Vec<f64> {
    fft.process_with_scratch(buf, scratch);
    let n = buf.len();
    (0..warm + samples).map(|i| buf[(n - warm + i) % n].re).collect()
}

/// The FFT plans a realisation needs: one over the record's grid, and one over the grid
/// `substeps` times finer that the propagator or FMU is stepped on (the band-limited
/// hold, [`super::timedomain::band_limited_substeps`]).
struct Plans {
    coarse: Arc<dyn Fft<f64>>,
    fine: Arc<dyn Fft<f64>>,
    substeps: usize,
}

/// Everything a realisation needs that does not change between realisations.
struct Prepared {
    comp: Components,
    means: Vec<f64>,
    q_static: DVector<f64>,
    fft: Plans,
    /// A runner with the discretisation for dt cached (propagator method).
    propagator: Option<Runner>,
    /// The FMU's output and the warm-up in samples (FMU method; the FMU itself is passed
    /// to [`Prepared::realise`], since an FMU cannot be shared between threads).
    fmu: Option<(String, usize)>,
    n_rows: usize,
    dt: f64,
}

/// The warm-up of the FMU method [s] (module documentation).
fn warm_up(model: &LinearModel, dt: f64, fft_len: usize) -> Result<f64> {
    let modes = super::frf::natural_modes(model, &model.damping_matrix()?)?;
    let rate = modes
        .iter()
        .map(|m| {
            let (w, z) = (2.0 * PI * m.damped_frequency_hz, m.damping_ratio);
            if z < 1.0 { z * w } else { w * (z - (z * z - 1.0).sqrt()) }
        })
        .fold(f64::INFINITY, f64::min);
    Ok((1e6f64.ln() / rate).max(10.0).min(fft_len as f64 * dt))
}

impl Prepared {
    #[allow(clippy::too_many_arguments)]
    fn new(model: &LinearModel, output: OutputSel, rao: &RaoTable, spectrum: &WaveSpectrum, duration_s: f64, dt: f64, method: McMethod, fmu: bool) -> Result<Self> {
        super::positive("duration", duration_s)?;
        super::positive("dt", dt)?;
        let with_propagator = method == McMethod::Propagator;
        let comp = components(model, output, rao, spectrum, duration_s, dt, with_propagator)?;
        let fmu = match (method, fmu) {
            (McMethod::Fmu, true) => {
                let warm = (warm_up(model, dt, comp.fft_len)? / dt).ceil() as usize;
                Some((super::fmu_drive::fmu_output(model, output)?, warm.min(comp.fft_len)))
            }
            (McMethod::Fmu, false) => return Err(AnalysisError::Invalid("the fmu Monte Carlo method needs an FMU (build one with `hangoff build-fmu` or let `uplift` build it)".into())),
            _ => None,
        };
        let rows = output.rows(model);
        let (q_static, means) = static_values(model, &rows)?;
        let propagator = if with_propagator {
            let mut p = Runner::new(model, &rows, InputHold::BandLimited)?;
            p.prepare(dt)?;
            Some(p)
        } else {
            None
        };
        // The propagator's band-limited grid when there is one (it knows the first mode).
        let substeps = match &propagator {
            Some(p) => p.substeps(dt),
            None => super::timedomain::band_limited_substeps(super::timedomain::first_mode_hz(model)?, dt),
        };
        let mut planner = FftPlanner::new();
        let fft = Plans { coarse: planner.plan_fft_inverse(comp.fft_len), fine: planner.plan_fft_inverse(comp.fft_len * substeps), substeps };
        Ok(Prepared { comp, means, q_static, fft, propagator, fmu, n_rows: rows.len(), dt })
    }

    /// Realisation `index`: every row's series (`[row][sample]`).
    fn realise(&self, seed: u64, index: usize, fmu: Option<&Fmu>) -> Result<Vec<Vec<f64>>> {
        let comp = &self.comp;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(realisation_seed(seed, index as u64));
        // Complex Gaussian coefficients: Rayleigh amplitude sqrt(-ln u1) (E = 1 in square),
        // uniform phase 2 pi u2.
        let phase: Vec<Complex64> = comp
            .omega
            .iter()
            .map(|_| {
                let u1: f64 = 1.0 - rng.random::<f64>();
                let u2: f64 = rng.random();
                Complex64::from_polar((-u1.ln()).sqrt(), 2.0 * PI * u2)
            })
            .collect();
        let mut buf = vec![Complex64::new(0.0, 0.0); comp.fft_len];
        let mut scratch = vec![Complex64::new(0.0, 0.0); self.fft.coarse.get_inplace_scratch_len()];
        if self.propagator.is_none() && self.fmu.is_none() {
            return Ok((0..self.n_rows)
                .map(|j| {
                    buf.iter_mut().for_each(|b| *b = Complex64::new(0.0, 0.0));
                    for (i, &k) in comp.bins.iter().enumerate() {
                        buf[k] = comp.amplitude[i] * comp.rows[i][j] * phase[i];
                    }
                    let mut y = synthesise(&self.fft.coarse, &mut buf, &mut scratch, 0, comp.samples);
                    y.iter_mut().for_each(|v| *v += self.means[j]);
                    y
                })
                .collect());
        }
        // The nine inputs at the record's samples: displacement, velocity (x i w),
        // acceleration (x -w^2); and the same on the grid `substeps` times finer,
        // pre-filtered by 1/sinc^2(w h/2) for its step h, to step the propagator or the FMU
        // with (the band-limited hold of super::timedomain, exact here since every
        // component is known).
        let warm = self.fmu.as_ref().map_or(0, |f| f.1);
        let l = self.fft.substeps;
        let h = self.dt / l as f64;
        let mut inputs: Vec<[f64; 9]> = vec![[0.0; 9]; warm + comp.samples];
        let mut steps: Vec<[f64; 9]> = vec![[0.0; 9]; (warm + comp.samples - 1) * l + 1];
        let mut fine_buf = vec![Complex64::new(0.0, 0.0); comp.fft_len * l];
        let mut fine_scratch = vec![Complex64::new(0.0, 0.0); self.fft.fine.get_inplace_scratch_len()];
        for c in 0..3 {
            for d in 0..3 {
                let fill = |target: &mut [Complex64], step: Option<f64>| {
                    target.iter_mut().for_each(|b| *b = Complex64::new(0.0, 0.0));
                    for (i, &k) in comp.bins.iter().enumerate() {
                        let w = comp.omega[i];
                        let f = [Complex64::new(1.0, 0.0), Complex64::new(0.0, w), Complex64::new(-w * w, 0.0)][d];
                        let g = step.map_or(1.0, |h| {
                            let x = 0.5 * w * h;
                            (x / x.sin()).powi(2)
                        });
                        target[k] = comp.amplitude[i] * comp.rao[i][c] * phase[i] * f * g;
                    }
                };
                fill(&mut buf, None);
                for (u, v) in inputs.iter_mut().zip(synthesise(&self.fft.coarse, &mut buf, &mut scratch, warm, comp.samples)) {
                    u[c + 3 * d] = v;
                }
                fill(&mut fine_buf, Some(h));
                for (u, v) in steps.iter_mut().zip(synthesise(&self.fft.fine, &mut fine_buf, &mut fine_scratch, warm * l, (comp.samples - 1) * l + 1)) {
                    u[c + 3 * d] = v;
                }
            }
        }
        if let (Some((name, warm)), Some(fmu)) = (&self.fmu, fmu) {
            let y = super::fmu_drive::drive(fmu, -(*warm as f64) * self.dt, h, &steps, std::slice::from_ref(name))?;
            // Back on the record's grid.
            return Ok(y.into_iter().map(|v| v[*warm * l..].iter().step_by(l).copied().collect()).collect());
        }
        let prepared = self.propagator.as_ref().expect("the propagator method");
        // The steady state of the same sum at t = 0: no start-up transient.
        let mut q = self.q_static.clone();
        let mut qd = DVector::zeros(q.len());
        for i in 0..comp.bins.len() {
            let z = &comp.dofs[i] * (comp.amplitude[i] * phase[i]);
            let iw = Complex64::new(0.0, comp.omega[i]);
            for d in 0..q.len() {
                q[d] += z[d].re;
                qd[d] += (iw * z[d]).re;
            }
        }
        let record = MotionRecord {
            time: (0..comp.samples).map(|i| i as f64 * self.dt).collect(),
            inputs,
            source: format!("Monte Carlo realisation {index}"),
            spacing: None,
        };
        let mut runner = prepared.clone();
        runner.run_with_steps(&record, &steps, l, &Start::State(q, qd))
    }
}

/// The Monte Carlo estimate of the probability that `output` falls below `threshold` [N]
/// at least once in `duration_s` in the sea state (module documentation); not for
/// [`McMethod::Fmu`] ([`monte_carlo_with`]).
pub fn monte_carlo(
    model: &LinearModel,
    output: OutputSel,
    rao: &RaoTable,
    spectrum: &WaveSpectrum,
    threshold: f64,
    duration_s: f64,
    options: &McOptions,
) -> Result<McResult> {
    monte_carlo_with(model, output, rao, spectrum, threshold, duration_s, options, None)
}

/// Refuse a number of realisations (`--monte-carlo`) below 1 or above [`MAX_REALISATIONS`].
pub fn check_realisations(n: usize) -> Result<()> {
    if n == 0 {
        return Err(AnalysisError::InvalidValue { name: "--monte-carlo".into(), value: 0.0, reason: "needs at least one realisation".into() });
    }
    if n > MAX_REALISATIONS {
        return Err(AnalysisError::Invalid(format!(
            "--monte-carlo {n}: at most {MAX_REALISATIONS} realisations (they resolve a probability to within +-0.003 at 95 %; more only take longer)"
        )));
    }
    Ok(())
}

/// [`monte_carlo`] with the FMU of `model` for [`McMethod::Fmu`] (see
/// [`super::fmu_drive::check_parameters`] for an FMU from elsewhere). The FMU method runs
/// the realisations one after another, the others in parallel.
#[allow(clippy::too_many_arguments)]
pub fn monte_carlo_with(
    model: &LinearModel,
    output: OutputSel,
    rao: &RaoTable,
    spectrum: &WaveSpectrum,
    threshold: f64,
    duration_s: f64,
    options: &McOptions,
    fmu: Option<&Fmu>,
) -> Result<McResult> {
    check_realisations(options.realisations)?;
    let prepared = Prepared::new(model, output, rao, spectrum, duration_s, options.dt, options.method, fmu.is_some())?;
    let statistics = |series: Vec<Vec<f64>>| -> (bool, usize, f64) {
        let min: Vec<f64> = if series.len() == 1 {
            series.into_iter().next().expect("one row")
        } else {
            (0..prepared.comp.samples).map(|i| series.iter().map(|s| s[i]).fold(f64::INFINITY, f64::min)).collect()
        };
        let mean = min.iter().sum::<f64>() / min.len() as f64;
        let var = min.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / min.len() as f64;
        (falls_below(&min, threshold, true), count_excursions(&min, threshold, true), var)
    };
    let results: Vec<(bool, usize, f64)> = match (options.method, fmu) {
        (McMethod::Fmu, f) => (0..options.realisations).map(|r| Ok(statistics(prepared.realise(options.seed, r, f)?))).collect::<Result<_>>()?,
        _ => (0..options.realisations).into_par_iter().map(|r| Ok(statistics(prepared.realise(options.seed, r, None)?))).collect::<Result<_>>()?,
    };
    let hits = results.iter().filter(|r| r.0).count();
    let n_real = options.realisations;
    let mean_count = results.iter().map(|r| r.1 as f64).sum::<f64>() / n_real as f64;
    Ok(McResult {
        method: options.method,
        realisations: n_real,
        hits,
        probability: hits as f64 / n_real as f64,
        confidence: options.confidence,
        wilson: wilson_interval(hits, n_real, options.confidence)?,
        clopper_pearson: clopper_pearson_interval(hits, n_real, options.confidence)?,
        mean_down_crossings: mean_count,
        std_down_crossings: if n_real > 1 { (results.iter().map(|r| (r.1 as f64 - mean_count).powi(2)).sum::<f64>() / (n_real - 1) as f64).sqrt() } else { 0.0 },
        mean_variance: results.iter().map(|r| r.2).sum::<f64>() / n_real as f64,
        dt_s: options.dt,
        duration_s,
        components: prepared.comp.bins.len(),
        fft_len: prepared.comp.fft_len,
        seed: options.seed,
        warm_up_s: prepared.fmu.as_ref().map_or(0.0, |f| f.1 as f64 * options.dt),
    })
}

/// Realisation `index` of `seed`: every row's series (`[row][sample]`, samples at
/// `i dt`), by the chosen method (`fmu` for [`McMethod::Fmu`]: the FMU's one output). The
/// methods give the same series for the same seed and index up to the time-domain
/// interpolation (a check, and data for plots).
#[allow(clippy::too_many_arguments)]
pub fn realisation(
    model: &LinearModel,
    output: OutputSel,
    rao: &RaoTable,
    spectrum: &WaveSpectrum,
    duration_s: f64,
    dt: f64,
    method: McMethod,
    seed: u64,
    index: usize,
    fmu: Option<&Fmu>,
) -> Result<Vec<Vec<f64>>> {
    Prepared::new(model, output, rao, spectrum, duration_s, dt, method, fmu.is_some())?.realise(seed, index, fmu)
}
