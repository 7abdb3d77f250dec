//! Motion records and the exact propagator run over them.
//!
//! A [`MotionRecord`] holds the nine model inputs (model.md order and units) at increasing
//! times. [`simulate`] advances [`hangoff_linear::Propagator`], which is exact for inputs
//! that are linear over each step (value and slope per input, as an FMU receives them
//! through `fmi2SetRealInputDerivatives`), and records the chosen output rows at every
//! sample, `y_n = row_q . q_n + row_qd . qd_n + row_u . u_n` with the record's own samples
//! `u_n`.
//!
//! # Why the hold matters ([`InputHold`])
//!
//! Joining samples by straight lines filters each harmonic of the motion by
//! `sinc^2(w dt / 2)` (a relative error of about `(w dt)^2 / 12`) and adds images near the
//! sampling frequency; the displacement inputs' kinks also hit the model with impulsive
//! relative accelerations. In a stiff reeving the load-cell force under pitch is a small
//! difference between the DOF response and the direct term `row_u . u_n` (the stinger
//! follows the ship's rotation to within a fraction of a percent: Audacia's `adjusted`
//! set has phi/theta = 1.0025 at 0.05 Hz), so these small errors are amplified hundreds of
//! times: pitch at 0.1 Hz sampled every second gives a force more than 100 % wrong in the
//! model's own coordinates ([`InputHold::Fmu`], what an FMU driven by a master gets;
//! `docs/analyses.md`, tested in `harness/tests/analyses_frf.rs`).
//!
//! The default holds therefore first split off the quasi-static response to the
//! displacements (the mode-acceleration idea): `q = q' + T u_disp` with
//! `T = K^-1 B_disp` (n x 3), so that
//!
//! ```text
//!     M q'' + D q' + K q' = f_g + (B_vel - D T) u_vel + (B_acc - M T) u_acc
//!     y = row_q . q' + row_qd . q'' + (row_u + [row_q T, row_qd T, 0]) . u
//! ```
//!
//! exactly, for consistent inputs (velocity and acceleration the derivatives of the
//! displacement). The displacements then enter only through the output, at the exact
//! samples; the DOFs respond to the velocities and accelerations, whose interpolation
//! error is no longer amplified. [`InputHold::Linear`] holds these inputs linearly;
//! [`InputHold::BandLimited`] (the default) interpolates each column band-limited onto a
//! grid [`band_limited_substeps`] times finer (in the frequency domain, after removing the
//! straight line from the first to the last sample so that the periodic extension is
//! continuous), pre-filtered by `1 / sinc^2(w h / 2)` for the fine step h, and holds the
//! fine samples linearly: each harmonic below the record's Nyquist frequency has its exact
//! amplitude, and the images that straight lines add (near multiples of 1/h) lie far above
//! the model's first mode. Pre-filtering the record's own samples alone corrected the
//! amplitudes but left the images near 1/dt, which a stiff set's 1.57 Hz mode turned into
//! a 2 % error of the force's standard deviation at 1 s samples.

use std::path::Path;

use hangoff_linear::{static_equilibrium, Integrator, LinearModel, OutputRow, Propagator};
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

use super::{AnalysisError, Result};
use crate::signal::resample::{uniform_step, OffGrid};
use crate::master::InputTable;
use crate::seastate::MotionSynthesis;
use crate::signal::filter::{band_pass, band_pass_derivative, differentiate, Band, FilterOptions};
use crate::signal::Trace;


/// The nine inputs over time.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionRecord {
    /// Sample times [s], strictly increasing.
    pub time: Vec<f64>,
    /// Inputs at each time, [`hangoff_linear::INPUT_NAMES`] order (m, rad, m/s, rad/s,
    /// m/s2, rad/s2).
    pub inputs: Vec<[f64; 9]>,
    /// Where the record came from, for messages.
    pub source: String,
    /// Why its samples are not uniformly spaced, naming the file's line, when it was read
    /// from a table ([`MotionRecord::from_table`]; `None` when they are, or for records of
    /// other origins, whose messages give the sample's index).
    pub spacing: Option<String>,
}

/// How the velocities and accelerations of a motion file are obtained.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Derivatives {
    /// The file's own velocity and acceleration columns as written where it has them, the
    /// missing ones by frequency-domain differentiation of the displacement as given
    /// (thesis eq. 5.6, no filtering).
    AsWritten,
    /// Every velocity and acceleration by frequency-domain differentiation of the
    /// displacement as given, the file's own columns replaced (`--band none`).
    Unfiltered,
    /// Band-pass the displacements in the band (keeping their mean) and differentiate in
    /// the same pass (thesis 5.3-5.4), the file's own derivative columns replaced.
    BandPassed(Band),
}

/// The longest interval between the samples of a motion record [s]: half the period of
/// the wave band's lower edge (0.04 Hz), beyond which not even the longest swell is
/// resolved.
pub const MAX_MOTION_INTERVAL_S: f64 = 12.5;

/// Why a table's samples are too far apart for ship motions (the first such step, by its
/// line), or `None`. Waves of 3-25 s are lost between samples farther apart than
/// [`MAX_MOTION_INTERVAL_S`]; a time column in milliseconds reads as samples 1000 s apart.
pub fn too_coarse_for_motions(table: &InputTable) -> Option<String> {
    let (i, h) = table.time().windows(2).map(|w| w[1] - w[0]).enumerate().find(|(_, h)| *h > MAX_MOTION_INTERVAL_S)?;
    Some(format!(
        "{}: a time step of {} s; ship motions need samples at most {MAX_MOTION_INTERVAL_S} s apart (is the time column in seconds?)",
        table.row_name(i + 1),
        hangoff_linear::Shown(h)
    ))
}

impl MotionRecord {
    /// Sample the colleague's random-phase synthesis at `t = i dt`, `i = 0..=duration/dt`.
    pub fn from_synthesis(synthesis: &MotionSynthesis, dt: f64, duration_s: f64) -> Result<MotionRecord> {
        super::positive("dt", dt)?;
        super::positive("duration", duration_s)?;
        let n = crate::signal::sample_count((duration_s / dt).round() + 1.0)
            .map_err(|why| AnalysisError::InvalidValue { name: "duration [s]".into(), value: duration_s, reason: format!("at a step of {dt} s {why}") })?;
        Ok(MotionRecord {
            time: (0..n).map(|i| i as f64 * dt).collect(),
            inputs: synthesis.series(0.0, dt, n),
            source: format!("synthesis of {} with {}", synthesis.spectrum, synthesis.rao_source),
            spacing: None,
        })
    }

    /// From a table with columns `surge` [m], `heave` [m], `pitch` [rad] and optionally
    /// the `_vel` and `_acc` columns. The derivatives are derived as `derivatives` says
    /// (needs uniform sampling): only the missing ones with [`Derivatives::AsWritten`],
    /// all of them otherwise. With [`Derivatives::BandPassed`] the displacements are
    /// band-passed as well, so that the nine inputs stay consistent.
    ///
    /// Errors name the file and the missing column, or the non-uniform interval.
    pub fn from_table(table: &InputTable, derivatives: Derivatives) -> Result<MotionRecord> {
        let origin = table.origin().to_string();
        let time = table.time().to_vec();
        if let Some(message) = too_coarse_for_motions(table) {
            return Err(AnalysisError::File { path: origin.into(), message });
        }
        let mut cols: Vec<Option<Vec<f64>>> = Vec::with_capacity(9);
        for (name, unit) in hangoff_linear::INPUT_NAMES.iter().zip(hangoff_linear::INPUT_UNITS) {
            cols.push(table.column_in(name, unit)?.map(<[f64]>::to_vec));
        }
        for c in 0..3 {
            if cols[c].is_none() {
                return Err(AnalysisError::File {
                    path: origin.clone().into(),
                    message: format!(
                        "no column '{}' (motion files need time, surge [m], heave [m] and pitch [rad]; columns found: {})",
                        hangoff_linear::INPUT_NAMES[c],
                        table.names().join(", ")
                    ),
                });
            }
        }
        let band = match derivatives {
            Derivatives::BandPassed(b) => Some(b),
            Derivatives::AsWritten | Derivatives::Unfiltered => None,
        };
        let replace = derivatives != Derivatives::AsWritten;
        let missing = cols.iter().any(Option::is_none);
        let spacing = spacing_in(table);
        if missing || replace {
            let dt = interval_naming(&time, &origin, spacing.as_deref())?;
            for c in 0..3 {
                // A record too short for the band (or sampled too coarsely for it) is the
                // file's fault: say which file and column.
                let in_file = |e: crate::signal::SignalError| AnalysisError::File { path: origin.clone().into(), message: format!("column {}: {e}", hangoff_linear::INPUT_NAMES[c]) };
                let disp = Trace::new(time[0], dt, cols[c].clone().expect("checked above"));
                if let Some(b) = band {
                    let options = FilterOptions { band: b, keep_mean: true, ..FilterOptions::default() };
                    cols[c] = Some(band_pass(&disp, &options).map_err(in_file)?.values);
                    let options = FilterOptions { band: b, ..FilterOptions::default() };
                    cols[c + 3] = Some(band_pass_derivative(&disp, &options, 1).map_err(in_file)?.values);
                    cols[c + 6] = Some(band_pass_derivative(&disp, &options, 2).map_err(in_file)?.values);
                } else {
                    if replace || cols[c + 3].is_none() {
                        cols[c + 3] = Some(differentiate(&disp, 1).map_err(in_file)?.values);
                    }
                    if replace || cols[c + 6].is_none() {
                        cols[c + 6] = Some(differentiate(&disp, 2).map_err(in_file)?.values);
                    }
                }
            }
        }
        let cols: Vec<Vec<f64>> = cols.into_iter().map(|c| c.expect("every column filled")).collect();
        let inputs = (0..time.len()).map(|i| std::array::from_fn(|k| cols[k][i])).collect();
        Ok(MotionRecord { time, inputs, source: origin, spacing })
    }

    /// The nine inputs of a pipeline record ([`crate::pipeline::MotionRecord`], uniform
    /// samples from its `t0` [s] every `dt` [s]); its measured columns are left out.
    pub fn from_pipeline(record: &crate::pipeline::MotionRecord, source: &str) -> MotionRecord {
        MotionRecord { time: record.times(), inputs: record.input_rows(), source: source.to_string(), spacing: None }
    }

    /// Read a motion CSV (`time,surge,heave,pitch[,...]`, SI units) with
    /// [`MotionRecord::from_table`].
    pub fn read_csv(path: &Path, derivatives: Derivatives) -> Result<MotionRecord> {
        Self::from_table(&InputTable::read_csv(path)?, derivatives)
    }

    /// A copy with motion channel c (displacement, velocity and acceleration) scaled by
    /// `factors[c]`.
    pub fn scaled(&self, factors: [f64; 3]) -> MotionRecord {
        let mut r = self.clone();
        for u in &mut r.inputs {
            for c in 0..3 {
                for k in [c, c + 3, c + 6] {
                    u[k] *= factors[c];
                }
            }
        }
        r
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether the record has no samples.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// The (uniform) sample interval [s]. Errors: fewer than two samples or non-uniform
    /// (naming the file's line where the record was read from one).
    pub fn dt(&self) -> Result<f64> {
        interval_naming(&self.time, &self.source, self.spacing.as_deref())
    }
}

/// [`uniform_interval`] of a table's samples, its error naming the file's line.
pub fn uniform_interval_in(table: &InputTable) -> Result<f64> {
    interval_naming(table.time(), table.origin(), spacing_in(table).as_deref())
}

/// [`uniform_interval`], its non-uniform error replaced by `spacing` ([`spacing_in`]'s
/// message, with the file's line) where there is one.
fn interval_naming(time: &[f64], origin: &str, spacing: Option<&str>) -> Result<f64> {
    uniform_interval(time, origin).map_err(|e| match spacing {
        Some(message) => AnalysisError::File { path: origin.into(), message: message.to_string() },
        None => e,
    })
}

/// Why a table's samples are not uniformly spaced ([`uniform_interval`]'s message with the
/// file's lines for the sample indices), or `None` when they are (or too few to say).
pub fn spacing_in(table: &InputTable) -> Option<String> {
    let time = table.time();
    if time.len() < 2 {
        return None;
    }
    match uniform_step(time).err()? {
        OffGrid::Step { sample: i, step, usual } => Some(format!(
            "samples are not uniformly spaced: at {} the time steps by {step} s from the row before, the record's usual interval is {usual} s (resample the file first)",
            table.row_name(i)
        )),
        OffGrid::Drift { sample: i, dt } => Some(format!(
            "samples are not uniformly spaced: at {} the time {} s lies off the grid {} s + i x {dt} s by more than 1 % of the interval (resample the file first)",
            table.row_name(i),
            time[i],
            time[0]
        )),
    }
}

/// The common interval of uniformly spaced times. Errors name the origin and the first
/// interval that differs.
pub fn uniform_interval(time: &[f64], origin: &str) -> Result<f64> {
    if time.len() < 2 {
        return Err(AnalysisError::File { path: origin.into(), message: format!("{} samples: at least 2 are needed", time.len()) });
    }
    uniform_step(time).map_err(|off| {
        let message = match off {
            OffGrid::Step { sample: i, step, usual } => format!(
                "samples are not uniformly spaced: time[{i}] - time[{}] = {step} s, the record's usual interval is {usual} s (resample the file first)",
                i - 1
            ),
            OffGrid::Drift { sample: i, dt } => format!(
                "samples are not uniformly spaced: time[{i}] = {} s lies off the grid {} s + i x {dt} s by more than 1 % of the interval (resample the file first)",
                time[i],
                time[0]
            ),
        };
        AnalysisError::File { path: origin.into(), message }
    })
}

/// How the propagator's inputs are held between samples (module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum InputHold {
    /// The model's own coordinates, straight lines through the samples: what an FMU
    /// driven by a co-simulation master computes.
    Fmu,
    /// Quasi-static split, straight lines through the samples.
    Linear,
    /// Quasi-static split, band-limited interpolation onto a finer grid
    /// ([`band_limited_substeps`]), pre-filtered by `1/sinc^2(w h/2)`, straight lines
    /// through it: a band-limited record's harmonics with their exact amplitudes and its
    /// images far above the first mode. Needs uniform sampling.
    BandLimited,
}

impl InputHold {
    /// Parse `band-limited`, `linear` or `fmu`.
    pub fn parse(s: &str) -> Result<InputHold> {
        match s {
            "band-limited" => Ok(InputHold::BandLimited),
            "linear" => Ok(InputHold::Linear),
            "fmu" => Ok(InputHold::Fmu),
            _ => Err(AnalysisError::Invalid(format!("unknown input hold '{s}'; use 'band-limited', 'linear' or 'fmu'"))),
        }
    }

    /// Whether the quasi-static response to the displacements is split off.
    pub fn split(self) -> bool {
        self != InputHold::Fmu
    }
}

/// The quasi-static split of `model` (module documentation): the model in `q' = q - T
/// u_disp` and `T = K^-1 B_disp` (n_dof x 3).
pub fn quasi_static_split(model: &LinearModel) -> Result<(LinearModel, DMatrix<f64>)> {
    model.check_dimensions()?;
    let n = model.n_dof();
    let k = (&model.stiffness + model.stiffness.transpose()) * 0.5;
    let chol = k.cholesky().ok_or(hangoff_linear::LinearError::StiffnessNotPositiveDefinite)?;
    let b = &model.input_matrix;
    let t = chol.solve(&b.columns(0, 3).into_owned());
    let d = model.damping_matrix()?;
    let mut split = model.clone();
    for c in 0..3 {
        let tc = t.column(c);
        split.input_matrix.set_column(c, &DVector::zeros(n));
        let vel = b.column(3 + c) - &d * tc;
        split.input_matrix.set_column(3 + c, &vel);
        let acc = b.column(6 + c) - &model.mass * tc;
        split.input_matrix.set_column(6 + c, &acc);
    }
    let shift = |row: &mut OutputRow| {
        for c in 0..3 {
            row.u[c] += row.q.dot(&t.column(c));
            row.u[3 + c] += row.qd.dot(&t.column(c));
        }
    };
    split.outputs.iter_mut().for_each(shift);
    split.segments.iter_mut().for_each(shift);
    Ok((split, t))
}

/// A propagator prepared for a model, its output rows and an input hold: run it over
/// records (cloned per run when runs go in parallel).
#[derive(Debug, Clone)]
pub struct Runner {
    prop: Propagator,
    hold: InputHold,
    /// `T` of the quasi-static split (`None` for [`InputHold::Fmu`]).
    split: Option<DMatrix<f64>>,
    /// The model's first (slowest) natural frequency [Hz], for the band-limited hold's
    /// sub-steps.
    first_mode_hz: f64,
    model: LinearModel,
}

impl Runner {
    /// Build the propagator ([`Integrator::automatic`]) for `rows` of `model`.
    pub fn new(model: &LinearModel, rows: &[OutputRow], hold: InputHold) -> Result<Runner> {
        Self::with_integrator(model, rows, hold, Integrator::automatic(&model.damping))
    }

    /// As [`Runner::new`] with a chosen integrator ([`Integrator::Modal`] needs classical
    /// damping: none, Rayleigh, modal).
    pub fn with_integrator(model: &LinearModel, rows: &[OutputRow], hold: InputHold, integrator: Integrator) -> Result<Runner> {
        let (prop, split) = if hold.split() {
            let (m, t) = quasi_static_split(model)?;
            let mut rows = rows.to_vec();
            for row in &mut rows {
                for c in 0..3 {
                    row.u[c] += row.q.dot(&t.column(c));
                    row.u[3 + c] += row.qd.dot(&t.column(c));
                }
            }
            (Propagator::new(&m, integrator, rows)?, Some(t))
        } else {
            (Propagator::new(model, integrator, rows.to_vec())?, None)
        };
        Ok(Runner { prop, hold, split, first_mode_hz: first_mode_hz(model)?, model: model.clone() })
    }

    /// The hold in use.
    pub fn hold(&self) -> InputHold {
        self.hold
    }

    /// Propagator steps per sample interval `dt` [s]: [`band_limited_substeps`] for the
    /// band-limited hold, 1 for the others (their straight lines are the same at any
    /// refinement).
    pub fn substeps(&self, dt: f64) -> usize {
        match self.hold {
            InputHold::BandLimited => band_limited_substeps(self.first_mode_hz, dt),
            InputHold::Fmu | InputHold::Linear => 1,
        }
    }

    /// Cache the discretisation for records sampled every `dt` [s] (the step is `dt`
    /// over [`Runner::substeps`]).
    pub fn prepare(&mut self, dt: f64) -> Result<()> {
        Ok(self.prop.prepare(dt / self.substeps(dt) as f64)?)
    }

    /// Run over `record` (step inputs per the hold); `[row][sample]`.
    pub fn run(&mut self, record: &MotionRecord, start: &Start) -> Result<Vec<Vec<f64>>> {
        let substeps = match self.hold {
            InputHold::BandLimited => self.substeps(record.dt()?),
            InputHold::Fmu | InputHold::Linear => 1,
        };
        let steps = record.step_inputs(self.hold, substeps)?;
        self.run_with_steps(record, &steps, substeps, start)
    }

    /// Run over `record`, stepping `substeps` times per sample interval with
    /// `step_inputs` (`substeps` per interval and one at the end; the outputs use the
    /// record's own samples).
    pub fn run_with_steps(&mut self, record: &MotionRecord, step_inputs: &[[f64; 9]], substeps: usize, start: &Start) -> Result<Vec<Vec<f64>>> {
        if record.is_empty() {
            return Err(AnalysisError::Invalid(format!("{}: the motion record is empty", record.source)));
        }
        let substeps = substeps.max(1);
        if step_inputs.len() != (record.len() - 1) * substeps + 1 {
            return Err(AnalysisError::Invalid(format!("{} step inputs for {} samples at {substeps} steps each", step_inputs.len(), record.len())));
        }
        let u0 = DVector::from_column_slice(&record.inputs[0]);
        let (mut q, mut qd) = match start {
            Start::QuasiStatic => {
                let q = static_equilibrium(&self.model, &u0)?;
                let n = q.len();
                (q, DVector::zeros(n))
            }
            Start::State(q, qd) => (q.clone(), qd.clone()),
        };
        if let Some(t) = &self.split {
            q -= t * u0.rows(0, 3);
            qd -= t * u0.rows(3, 3);
        }
        self.prop.set_physical_state(&q, &qd)?;
        let n_rows = self.prop.n_outputs();
        let mut out = vec![Vec::with_capacity(record.len()); n_rows];
        let mut buf = vec![0.0; n_rows];
        self.prop.outputs(&record.inputs[0], &mut buf);
        for (o, v) in out.iter_mut().zip(&buf) {
            o.push(*v);
        }
        for i in 1..record.len() {
            let h = (record.time[i] - record.time[i - 1]) / substeps as f64;
            for j in (i - 1) * substeps..i * substeps {
                let (a, b) = (&step_inputs[j], &step_inputs[j + 1]);
                let du: [f64; 9] = std::array::from_fn(|k| (b[k] - a[k]) / h);
                self.prop.step(a, &du, h)?;
            }
            self.prop.outputs(&record.inputs[i], &mut buf);
            for (o, v) in out.iter_mut().zip(&buf) {
                o.push(*v);
            }
        }
        Ok(out)
    }
}

/// Steps per period of the model's first natural mode that the band-limited hold's fine
/// grid has at least (measured on Audacia's adjusted set, 1 s samples of the bundled
/// record, docs/analyses.md: the force's standard deviation within 0.06 % from 4 on).
pub const STEPS_PER_FIRST_MODE_PERIOD: f64 = 8.0;

/// At most this many sub-steps per sample interval (a record that would need more is far
/// too coarse for the model; it is run with these).
pub const MAX_SUBSTEPS: usize = 256;

/// Sub-steps per sample interval `dt` [s] of the band-limited hold for a model whose first
/// natural frequency is `first_mode_hz`: enough for [`STEPS_PER_FIRST_MODE_PERIOD`].
pub fn band_limited_substeps(first_mode_hz: f64, dt: f64) -> usize {
    let n = (STEPS_PER_FIRST_MODE_PERIOD * first_mode_hz * dt).ceil();
    if n.is_finite() && n > 1.0 {
        (n as usize).min(MAX_SUBSTEPS)
    } else {
        1
    }
}

/// The model's first (slowest) natural frequency [Hz].
pub fn first_mode_hz(model: &LinearModel) -> Result<f64> {
    Ok(hangoff_linear::modes(&model.mass, &model.stiffness)?.frequencies_hz()[0])
}

/// The band-limited hold's inputs for one uniformly sampled column: remove the straight
/// line through the first and last samples, interpolate the rest band-limited onto a grid
/// `substeps` times finer (zero-padding its DFT; the Nyquist bin of an even length split
/// between +f and -f), multiply each fine bin of frequency f by `1/sinc^2(pi f h)` for the
/// fine step h, transform back and add the line again (a straight line is held exactly
/// already). `(n - 1) substeps + 1` values; the original samples at every `substeps`-th
/// (before the pre-filter).
pub fn band_limited_column(values: &[f64], substeps: usize) -> Vec<f64> {
    let n = values.len();
    let l = substeps.max(1);
    if n < 3 {
        // Nothing but a straight line to hold.
        let (a, b) = (values.first().copied().unwrap_or(0.0), values.last().copied().unwrap_or(0.0));
        return (0..(n.max(1) - 1) * l + 1).map(|i| if n < 2 { a } else { a + (b - a) * i as f64 / l as f64 }).collect();
    }
    let (a, b) = (values[0], values[n - 1]);
    let slope = (b - a) / (n - 1) as f64;
    let mut buf: Vec<Complex64> = values.iter().enumerate().map(|(i, v)| Complex64::new(v - a - slope * i as f64, 0.0)).collect();
    let mut planner = rustfft::FftPlanner::new();
    planner.plan_fft_forward(n).process(&mut buf);
    let nf = n * l;
    let mut fine = vec![Complex64::new(0.0, 0.0); nf];
    for (k, x) in buf.iter().enumerate() {
        // Signed frequency index; an even length's Nyquist bin goes half to each side.
        let (m, share) = if 2 * k < n { (k as i64, 1.0) } else if 2 * k == n { (k as i64, 0.5) } else { (k as i64 - n as i64, 1.0) };
        let mut put = |m: i64, v: Complex64| {
            // Cycles per fine sample, |u| <= pi / (2 l).
            let u = std::f64::consts::PI * m as f64 / nf as f64;
            let gain = if u == 0.0 { 1.0 } else { (u / u.sin()).powi(2) };
            fine[m.rem_euclid(nf as i64) as usize] += v * gain;
        };
        put(m, *x * share);
        if share < 1.0 {
            put(-m, *x * share);
        }
    }
    planner.plan_fft_inverse(nf).process(&mut fine);
    (0..(n - 1) * l + 1).map(|i| fine[i].re / n as f64 + a + slope * i as f64 / l as f64).collect()
}

impl MotionRecord {
    /// The inputs the propagator is stepped with for `hold`, `substeps` steps per sample
    /// interval (the samples themselves for [`InputHold::Fmu`] and [`InputHold::Linear`],
    /// which take 1). Errors: non-uniform sampling for [`InputHold::BandLimited`], or
    /// sub-steps with another hold.
    pub fn step_inputs(&self, hold: InputHold, substeps: usize) -> Result<Vec<[f64; 9]>> {
        match hold {
            InputHold::Fmu | InputHold::Linear if substeps <= 1 => Ok(self.inputs.clone()),
            InputHold::Fmu | InputHold::Linear => Err(AnalysisError::Invalid(format!("{substeps} sub-steps: only the band-limited hold refines the samples"))),
            InputHold::BandLimited => {
                self.dt().map_err(|e| AnalysisError::Invalid(format!("{e} (the band-limited input hold needs uniform samples; use the linear hold)")))?;
                let cols: Vec<Vec<f64>> =
                    (0..9).map(|k| band_limited_column(&self.inputs.iter().map(|u| u[k]).collect::<Vec<_>>(), substeps)).collect();
                Ok((0..cols[0].len()).map(|i| std::array::from_fn(|k| cols[k][i])).collect())
            }
        }
    }
}

/// How a run starts.
#[derive(Debug, Clone, PartialEq)]
pub enum Start {
    /// Quasi-static: `K q = f_g + B u(t0)` with the first sample's nine inputs, qd = 0.
    QuasiStatic,
    /// A given physical state (q [rad], qd [rad/s]).
    State(DVector<f64>, DVector<f64>),
}

/// Run `model` over `record` with the input hold `hold` and return each of `rows` at
/// every sample (`[row][sample]`, row units).
pub fn simulate(model: &LinearModel, record: &MotionRecord, rows: &[OutputRow], start: &Start, hold: InputHold) -> Result<Vec<Vec<f64>>> {
    Runner::new(model, rows, hold)?.run(record, start)
}

/// [`simulate`] with a chosen integrator.
pub fn simulate_with(
    model: &LinearModel,
    record: &MotionRecord,
    rows: &[OutputRow],
    start: &Start,
    hold: InputHold,
    integrator: Integrator,
) -> Result<Vec<Vec<f64>>> {
    Runner::with_integrator(model, rows, hold, integrator)?.run(record, start)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A straight line plus harmonics that repeat every n samples and are symmetric about
    /// i = -1/2, so that the first and last samples differ by the line alone: the line
    /// removed is the record's own, what is left is the harmonics (and a constant), and the
    /// fine grid must hold each harmonic at the fine times scaled by 1/sinc^2(w h / 2) for
    /// the fine step h, plus the line.
    #[test]
    fn the_band_limited_column_is_the_harmonics_on_the_fine_grid_pre_filtered() {
        let n = 64;
        let (c0, c1) = (0.5, -0.01);
        let harmonics = [(3.0, 0.7), (11.0, -0.3), (29.0, 0.05)];
        let value = |t: f64, l: f64| {
            c0 + c1 * t
                + harmonics
                    .iter()
                    .map(|&(k, a)| {
                        let u = std::f64::consts::PI * k / (n as f64 * l);
                        let gain = if u == 0.0 { 1.0 } else { (u / u.sin()).powi(2) };
                        a * gain * (2.0 * std::f64::consts::PI * k * (t + 0.5) / n as f64).cos()
                    })
                    .sum::<f64>()
        };
        // The record itself: no pre-filter (l = infinity, gain 1).
        let raw: Vec<f64> = (0..n).map(|i| value(i as f64, f64::INFINITY)).collect();
        for l in [1usize, 4, 13] {
            let got = band_limited_column(&raw, l);
            assert_eq!(got.len(), (n - 1) * l + 1);
            for (m, g) in got.iter().enumerate() {
                let expected = value(m as f64 / l as f64, l as f64);
                assert!((g - expected).abs() < 1e-12, "{l} sub-steps, fine sample {m}: {g} vs {expected}");
            }
        }
        // Two samples are a straight line, held as it is.
        assert_eq!(band_limited_column(&[1.0, 3.0], 4), vec![1.0, 1.5, 2.0, 2.5, 3.0]);
    }

    #[test]
    fn the_fine_grid_has_eight_steps_per_period_of_the_first_mode() {
        // Audacia's adjusted set (1.5703 Hz) and base set (0.2930 Hz) at 1 s samples.
        assert_eq!(band_limited_substeps(1.5703, 1.0), 13);
        assert_eq!(band_limited_substeps(0.2930, 1.0), 3);
        // Samples fine enough already, and far too coarse ones.
        assert_eq!(band_limited_substeps(0.2930, 0.1), 1);
        assert_eq!(band_limited_substeps(1.5703, 1e3), MAX_SUBSTEPS);
        assert_eq!(band_limited_substeps(f64::NAN, 1.0), 1);
    }
}
