//! The engineering analyses (issue 6, `docs/analyses.md`, `docs/uplift.md`): `frf`,
//! `force-spectrum`, `uplift`, `uplift-trace`, `operability`, `calibrate`, `sensitivity`,
//! `uncertainty`, `study`.
//!
//! The command line takes forces in kN, durations in hours and angles in degrees where an
//! option says so; everything else is SI. `--json` prints the library's result structures
//! (SI units) instead of the tables.

use std::io::IsTerminal;
use std::path::PathBuf;

use anyhow::{anyhow, bail, Context};
use clap::{Args, Subcommand};
use hangoff_linear::MotionChannel;
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;

use crate::analyses::calibrate::{calibrate, parse_fit, CalibrationOptions, MeasuredRecord, Objective};
use crate::analyses::frf::{amplification, compute_frf, governing_motion, transfer_unit, FrfGrid, TypicalAmplitudes};
use crate::analyses::fmu_drive::{drive, fmu_output, vessel_fmu};
use crate::analyses::montecarlo::{check_realisations, monte_carlo_with, McMethod, McOptions};
use crate::analyses::operability::{operability, GridRange};
use crate::analyses::optimise::NelderMeadOptions;
use crate::analyses::plot::{check_plot_path, frf_plot, operability_plot};
use crate::analyses::response::{governing_name, GridOptions, ResponseStatistics, WaveTransfer};
use crate::analyses::sensitivity::{sensitivity, Excitation};
use crate::analyses::timedomain::{band_limited_substeps, first_mode_hz, simulate, Derivatives, InputHold, MotionRecord, Start};
use crate::analyses::uncertainty::{uncertainty, MeasurementErrors};
use crate::analyses::uplift::{min_tension_bounds, rice_poisson, trace_uplift, UpliftEstimate};
use crate::analyses::study::{study, SeaStudy, StudyInputs};
use crate::cli::VesselArgs;
use crate::cli::pipeline::{with_spinner, FilterArgs, ReviewArgs, SwitchingArgs};
use crate::pipeline::{InputSource, RunOptions};
use crate::analyses::{load_cell_sheave, ModelSetup, OutputSel};
use crate::report::WriteOptions;
use crate::master::{InputTable, ResultTable};
use crate::output::{check_outputs, write_atomic, Staged};
use crate::seastate::{MotionSynthesis, RaoTable, SynthesisOptions, TabulatedSpectrum, WaveSpectrum};
use crate::signal::filter::{Band, FilterOptions};
use crate::signal::spectrum::SpectrumOptions;
use crate::signal::Trace;

/// A sea state: a JONSWAP (gamma = 1: Pierson-Moskowitz) or tabulated wave spectrum and
/// the vessel's RAO table.
#[derive(Args, Debug, Clone)]
pub struct SeaStateArgs {
    /// RAO table of surge, heave and pitch at the ship's CoG (docs/rao-format.md).
    #[arg(long)]
    pub rao: Option<PathBuf>,
    /// Significant wave height Hs [m].
    #[arg(long)]
    pub hs: Option<f64>,
    /// Peak period Tp [s].
    #[arg(long)]
    pub tp: Option<f64>,
    /// JONSWAP peak enhancement factor (1: Pierson-Moskowitz) [default: 3.3].
    #[arg(long, conflicts_with = "spectrum")]
    pub gamma: Option<f64>,
    /// A tabulated wave spectrum instead of Hs/Tp (CSV, docs/rao-format.md).
    #[arg(long)]
    pub spectrum: Option<PathBuf>,
}

impl SeaStateArgs {
    /// The JONSWAP peak enhancement factor when `--gamma` is not given (DNV-RP-C205).
    const DEFAULT_GAMMA: f64 = 3.3;

    /// Whether any sea-state option was given.
    fn given(&self) -> bool {
        self.rao.is_some() || self.hs.is_some() || self.tp.is_some() || self.gamma.is_some() || self.spectrum.is_some()
    }

    /// The RAO table and spectrum; errors name the missing option.
    fn resolve(&self) -> anyhow::Result<(RaoTable, WaveSpectrum)> {
        let rao_path = self.rao.as_ref().context("a sea state needs --rao FILE")?;
        let rao = RaoTable::load(rao_path)?;
        let spectrum = match (&self.spectrum, self.hs, self.tp) {
            (Some(p), None, None) => WaveSpectrum::Tabulated(TabulatedSpectrum::load(p)?),
            (Some(_), _, _) => bail!("give either --spectrum FILE or --hs and --tp, not both"),
            (None, Some(hs), Some(tp)) => WaveSpectrum::jonswap(hs, tp, self.gamma.unwrap_or(Self::DEFAULT_GAMMA))?,
            (None, None, _) => bail!("a sea state needs --hs [m] (and --tp [s]), or --spectrum FILE"),
            (None, _, None) => bail!("a sea state needs --tp [s] (and --hs [m]), or --spectrum FILE"),
        };
        Ok((rao, spectrum))
    }
}

/// A force threshold [kN] for uplift: a tension, 0 or more (below zero a rope would push,
/// which the ropes' own slack is, not an uplift threshold).
fn check_threshold(threshold_kn: f64) -> anyhow::Result<()> {
    if !(threshold_kn.is_finite() && threshold_kn >= 0.0) {
        bail!("--threshold {threshold_kn}: must be a tension in kN, 0 or more");
    }
    Ok(())
}

/// `--hold` when not given.
const DEFAULT_HOLD: &str = "band-limited";

/// The choices of `--hold` (`calibrate`, `sensitivity`, `uncertainty`), a literal for `concat!`.
macro_rules! hold_help {
    () => {
        ": `band-limited` (band-limited interpolation onto a grid with eight steps per period of the first mode; within 1e-4 for band-limited motions), `linear` (the quasi-static split, straight lines through the samples) or `fmu` (the model's own coordinates, straight lines: what an FMU driven by a master computes, far off for stiff ropes). docs/analyses.md compares them"
    };
}

#[derive(Subcommand)]
pub enum AnalysesCommand {
    /// Frequency response from surge, heave and pitch to every output, natural frequencies,
    /// dynamic amplification (research question 2) and the governing motion (question 5).
    Frf {
        #[command(flatten)]
        vessel: VesselArgs,
        /// Lowest frequency [Hz].
        #[arg(long, default_value_t = 0.005)]
        fmin: f64,
        /// Highest frequency [Hz].
        #[arg(long, default_value_t = 3.0)]
        fmax: f64,
        /// Grid points.
        #[arg(long, default_value_t = 600)]
        points: usize,
        /// Logarithmic spacing.
        #[arg(long)]
        log: bool,
        /// Write the table (frequency, output, input, magnitude, phase) as CSV.
        #[arg(short = 'o', long = "output")]
        csv: Option<PathBuf>,
        /// Draw magnitude and phase of one output as SVG.
        #[arg(long)]
        plot: Option<PathBuf>,
        /// The output to plot.
        #[arg(long, default_value = "total_force", requires = "plot")]
        plot_output: String,
        /// Typical amplitudes for question 5, e.g. `surge=1,heave=1,pitch=1deg` (m, rad or deg).
        #[arg(long)]
        amplitudes: Option<String>,
        /// With a sea state, question 5 also gives each motion's share of the force variance.
        #[command(flatten)]
        sea: SeaStateArgs,
        /// Print the results as JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Force response spectrum of a sea state: m0, m2, m4, standard deviation, Tz, per-motion
    /// contributions; with --check-hours, a synthesised record through the exact propagator or the FMU.
    ForceSpectrum {
        #[command(flatten)]
        vessel: VesselArgs,
        #[command(flatten)]
        sea: SeaStateArgs,
        /// total_force, load_cell_<name>, phi or alpha_<id>.
        #[arg(long, default_value = "total_force")]
        output: String,
        /// Write w [rad/s], f [Hz], S_eta and S_F as CSV.
        #[arg(short = 'o', long = "csv")]
        csv: Option<PathBuf>,
        /// Length of the check record [h] (0: no check): motions synthesised from the sea state (random phases, seeded) and run through the exact propagator or the FMU (--check-method).
        #[arg(long, default_value_t = 0.0)]
        check_hours: f64,
        /// Seed of the check record's phases (with --check-hours) [default: 1].
        #[arg(long)]
        seed: Option<u64>,
        /// Run the check record through `propagator` (exact propagator) or `fmu` (the
        /// vessel's FMU, built unless --fmu is given).
        #[arg(long, default_value = "propagator")]
        check_method: String,
        /// The FMU of the reeving file and set for `--check-method fmu`.
        #[arg(long)]
        fmu: Option<PathBuf>,
        /// Print the results as JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Probability that a force falls below a threshold at least once in a duration, from the
    /// spectral moments (Rice + Poisson) and optionally from Monte Carlo realisations.
    Uplift {
        #[command(flatten)]
        vessel: VesselArgs,
        #[command(flatten)]
        sea: SeaStateArgs,
        /// Threshold [kN].
        #[arg(long)]
        threshold: f64,
        /// Duration [h].
        #[arg(long)]
        duration: f64,
        /// total_force, load_cell_<name> or min_tension.
        #[arg(long, default_value = "total_force")]
        output: String,
        /// Number of seeded time-domain realisations.
        #[arg(long)]
        monte_carlo: Option<usize>,
        /// Seed of the realisations' random phases (with --monte-carlo).
        #[arg(long, default_value_t = 1, requires = "monte_carlo")]
        seed: u64,
        /// How the --monte-carlo realisations are computed: `propagator` (the default:
        /// inputs through the exact propagator), `fmu` (inputs through the vessel's FMU,
        /// built unless --fmu is given) or `spectral` (the force directly).
        #[arg(long, requires = "monte_carlo")]
        mc_method: Option<String>,
        /// The FMU of the reeving file and set for `--mc-method fmu` (default: built for them).
        #[arg(long)]
        fmu: Option<PathBuf>,
        /// Sample interval of the realisations [s] (default Tz/40 of the force, within 0.02-0.5 s; for `fmu` at most a twentieth of the first mode's period).
        #[arg(long, requires = "monte_carlo")]
        dt: Option<f64>,
        /// Print the results as JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Threshold down-crossings of a recorded or predicted force trace (CSV column) and the
    /// spectral estimate from the trace's own mean, m0 and m2.
    UpliftTrace {
        /// CSV with a `time` column [s] (uniform) and the force column [N].
        trace: PathBuf,
        /// The force column; its values in N (a unit in its header, `total_force [N]`, must be N).
        #[arg(long, default_value = "total_force")]
        column: String,
        /// Threshold [kN].
        #[arg(long)]
        threshold: f64,
        /// Duration of the prediction [h] (default: the record length).
        #[arg(long)]
        duration: Option<f64>,
        /// Segments averaged in the energy spectrum (thesis: 6).
        #[arg(long, default_value_t = 6)]
        segments: usize,
        /// Band-pass the trace first, `low:high` [Hz] (mean kept), or `none` for a trace
        /// that is filtered already. The thesis's band by default: its spectrum is of
        /// filtered values (eq. 5.2), and noise outside the band inflates the estimate.
        #[arg(long, default_value = "0.04:0.2")]
        band: String,
        /// Print the results as JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Uplift probability over an Hs x Tp grid (JONSWAP), as CSV and an SVG heat map.
    Operability {
        #[command(flatten)]
        vessel: VesselArgs,
        /// RAO table of surge, heave and pitch at the ship's CoG (docs/rao-format.md).
        #[arg(long)]
        rao: PathBuf,
        /// Hs grid `start:end:points` [m].
        #[arg(long)]
        hs_range: String,
        /// Tp grid `start:end:points` [s].
        #[arg(long)]
        tp_range: String,
        /// JONSWAP peak enhancement factor of every sea state (1: Pierson-Moskowitz).
        #[arg(long, default_value_t = 3.3)]
        gamma: f64,
        /// Threshold [kN].
        #[arg(long)]
        threshold: f64,
        /// Duration [h].
        #[arg(long)]
        duration: f64,
        /// total_force, load_cell_<name> or min_tension.
        #[arg(long, default_value = "total_force")]
        output: String,
        /// Largest acceptable probability (drawn as the iso-line).
        #[arg(long, default_value_t = 0.01)]
        acceptable: f64,
        /// Write the grid as CSV: per sea state Hs, Tp, the force std and Tz, the probability
        /// and whether it is acceptable.
        #[arg(short = 'o', long = "output-csv")]
        csv: PathBuf,
        /// Draw the grid as an SVG heat map with the acceptable probability's iso-line.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// Fit scale factors on named parameters to a measured record (motions + measured column).
    Calibrate {
        #[command(flatten)]
        vessel: VesselArgs,
        /// CSV: time [s], surge [m], heave [m], pitch [rad] (optionally the _vel/_acc columns) and the measured column [N].
        data: PathBuf,
        /// Comma-separated: NAME, NAME_scale or PREFIX* (a group), each optionally =low:high.
        #[arg(long)]
        fit: String,
        /// The model output fitted (total_force, load_cell_<name>).
        #[arg(long, default_value = "total_force")]
        output: String,
        /// The measured column [N] (default: the column named like --output, or
        /// `measured_<output>` as `hangoff preprocess` writes it).
        #[arg(long)]
        measured: Option<String>,
        /// Default bounds on each factor, low:high.
        #[arg(long, default_value = "0.1:10")]
        bounds: String,
        /// `rms` (time-domain error) or `moments` (mean, std, band energies).
        #[arg(long, default_value = "rms")]
        objective: String,
        /// Seconds at the start left out (start-up).
        #[arg(long, default_value_t = 0.0)]
        skip: f64,
        /// Most evaluations of the objective (each a simulation of the record); the best
        /// point so far is reported, as not converged, when they run out.
        #[arg(long, default_value_t = 400)]
        max_evaluations: usize,
        /// How the velocities/accelerations are derived: band-passed in `low:high` Hz
        /// (default, when any is missing: the thesis's 0.04:0.2), or `none` (unfiltered).
        /// Given, it replaces the record's own derivative columns; without it a record
        /// with all nine columns is used as written.
        #[arg(long)]
        band: Option<String>,
        #[arg(long, default_value = DEFAULT_HOLD, help = concat!("Input hold between samples", hold_help!()))]
        hold: String,
        #[command(flatten)]
        review: ReviewArgs,
        /// Print the results as JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Reduce each named parameter and each motion by a fraction and rank the relative change of
    /// the force standard deviation and of a sheave's rotation (thesis 7.11).
    Sensitivity {
        #[command(flatten)]
        vessel: VesselArgs,
        /// A motion record (CSV) instead of a sea state.
        motions: Option<PathBuf>,
        #[command(flatten)]
        sea: SeaStateArgs,
        /// Fraction by which each parameter and motion is reduced.
        #[arg(long, default_value_t = 0.02)]
        fraction: f64,
        /// The output whose standard deviation is ranked: total_force, load_cell_<name> or phi.
        #[arg(long, default_value = "total_force")]
        output: String,
        /// Sheave id (default: the sheave next to the first load cell; Audacia: 6).
        #[arg(long)]
        sheave: Option<u32>,
        /// Seconds of a motion record left out (start-up) [default: 0].
        #[arg(long)]
        skip: Option<f64>,
        /// How the velocities/accelerations of a motion record are derived, as for
        /// `calibrate --band`.
        #[arg(long)]
        band: Option<String>,
        #[arg(long, help = concat!("Input hold between the samples of a motion record", hold_help!(), " [default: band-limited]"))]
        hold: Option<String>,
        /// Print the results as JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// One HTML report answering the thesis's five research questions for a record (logger
    /// export or motion record): the pipeline, RL and FL (FMU, direct and modal) predictions,
    /// review, sensitivity and uncertainty; with --rao/--hs/--tp and --threshold also the
    /// sea state's uplift probability and operability map.
    Study {
        #[command(flatten)]
        vessel: VesselArgs,
        /// A logger export (thesis appendix A format) or a motion record (`hangoff preprocess` output).
        input: PathBuf,
        /// The report directory (index.html, figures.json, summary.json, record.csv, and
        /// slack_events.csv with --slack or --friction).
        #[arg(long)]
        report: PathBuf,
        /// Parameter set of the modal-integrator prediction (default: <set>_modal if the file
        /// has it, else the set with modal damping).
        #[arg(long)]
        modal_set: Option<String>,
        /// The FMU of the reeving file and set for the FL prediction (`hangoff build-fmu`),
        /// instead of building one; its parameters must be the set's.
        #[arg(long, value_name = "FMU")]
        fmu: Option<PathBuf>,
        /// Channel map of a logger export (default: <stem>.channels.toml beside it).
        #[arg(long)]
        channels: Option<PathBuf>,
        /// Skip malformed logger lines (the report says how many) instead of failing.
        #[arg(long)]
        skip_malformed: bool,
        #[command(flatten)]
        filter: FilterArgs,
        #[command(flatten)]
        switching: SwitchingArgs,
        /// Fraction by which the sensitivity reduces each parameter and motion.
        #[arg(long, default_value_t = 0.02)]
        fraction: f64,
        /// Seconds at the start left out of every statistic (start-up).
        #[arg(long, default_value_t = 0.0)]
        skip: f64,
        /// Optional sea state for the uplift probability and operability map.
        #[command(flatten)]
        sea: SeaStateArgs,
        /// Uplift threshold [kN] (with a sea state).
        #[arg(long)]
        threshold: Option<f64>,
        /// Uplift duration [h] (with a sea state) [default: 3].
        #[arg(long)]
        duration: Option<f64>,
        /// Replace an existing report directory.
        #[arg(long)]
        overwrite: bool,
        /// Also write PNG files of the figures.
        #[arg(long)]
        png: bool,
    },
    /// Propagate the measurement errors of thesis table 5.1 to bands on the predicted and
    /// measured standard deviations (thesis tables 7.19, 7.20).
    Uncertainty {
        #[command(flatten)]
        vessel: VesselArgs,
        /// CSV: time, surge, heave, pitch (SI) and optionally the measured column.
        data: PathBuf,
        /// The predicted force the errors are propagated to: total_force or load_cell_<name>.
        #[arg(long, default_value = "total_force")]
        output: String,
        /// The measured column of the same file.
        #[arg(long)]
        measured: Option<String>,
        /// Ambient temperature [degrees C] of the load-cell error.
        #[arg(long, default_value_t = 20.0)]
        temperature: f64,
        /// Band in which velocities and accelerations are derived, low:high [Hz].
        #[arg(long, default_value = "0.04:0.2")]
        band: String,
        /// Seconds at the start left out (start-up).
        #[arg(long, default_value_t = 0.0)]
        skip: f64,
        #[arg(long, default_value = DEFAULT_HOLD, help = concat!("Input hold between samples", hold_help!()))]
        hold: String,
        /// Print the results as JSON instead of text.
        #[arg(long)]
        json: bool,
    },
}

/// How a motion record's velocities and accelerations are derived (`--band`):
/// band-passed in the given band, or the thesis's 0.04-0.2 Hz when none is given and any
/// is missing (thesis 5.4 differentiates after filtering: unfiltered, the record's end
/// jump rings through the derivatives and the logger's resolution noise is amplified by
/// (2 pi f)^2), or unfiltered with `none`. A record with all nine columns is used as it is
/// unless `--band` is given (a band or `none`), which replaces its derivative columns.
fn derivatives_for(table: &InputTable, band: Option<&str>) -> anyhow::Result<Derivatives> {
    Ok(match band {
        Some("none") => Derivatives::Unfiltered,
        Some(text) => Derivatives::BandPassed(parse_band(text, "--band")?),
        None if hangoff_linear::INPUT_NAMES.iter().all(|n| table.column(n).is_some()) => Derivatives::AsWritten,
        None => Derivatives::BandPassed(Band::default()),
    })
}

fn parse_band(text: &str, option: &str) -> anyhow::Result<Band> {
    let (a, b) = text.split_once(':').with_context(|| format!("{option} '{text}': expected low:high in Hz"))?;
    let lo: f64 = a.trim().parse().with_context(|| format!("{option}: '{a}' is not a number"))?;
    let hi: f64 = b.trim().parse().with_context(|| format!("{option}: '{b}' is not a number"))?;
    if !(lo >= 0.0 && hi > lo) {
        bail!("{option} '{text}': need 0 <= low < high");
    }
    Ok(Band::new(lo, hi))
}

fn parse_amplitudes(text: &str) -> anyhow::Result<TypicalAmplitudes> {
    let mut a = TypicalAmplitudes::default();
    let mut seen = std::collections::HashSet::new();
    for item in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let (k, v) = item.split_once('=').with_context(|| format!("--amplitudes item '{item}': expected name=value"))?;
        // A value with its unit, `1`, `1m`, `0.5 deg`: the unit is the trailing letters
        // (of a value that is not a number as a whole: `NaN` and `inf` are refused below).
        let v = v.trim();
        let (number, unit) = if v.parse::<f64>().is_ok() { (v, "") } else { v.split_at(v.trim_end_matches(|c: char| c.is_ascii_alphabetic()).len()) };
        let x: f64 = number.trim().parse().with_context(|| format!("--amplitudes item '{item}': '{v}' is not a number (with m, rad or deg after it, or none)"))?;
        if !(x.is_finite() && x > 0.0) {
            bail!("--amplitudes item '{item}': an amplitude must be a positive number");
        }
        if !seen.insert(k.trim().to_string()) {
            bail!("--amplitudes: '{}' is given twice", k.trim());
        }
        match (k.trim(), unit) {
            ("surge", "" | "m") => a.surge_m = x,
            ("heave", "" | "m") => a.heave_m = x,
            ("pitch", "" | "rad") => a.pitch_rad = x,
            ("pitch", "deg") => a.pitch_rad = x.to_radians(),
            (motion @ ("surge" | "heave" | "pitch"), unit) => {
                let units = if motion == "pitch" { "rad (the default) or deg" } else { "m" };
                bail!("--amplitudes item '{item}': '{unit}' is not a unit of {motion}; give it in {units}")
            }
            (other, _) => bail!("--amplitudes: unknown motion '{other}' (surge [m], heave [m], pitch [rad or deg])"),
        }
    }
    Ok(a)
}

fn kn(x: f64) -> f64 {
    x / 1e3
}

/// The default sample interval of realisations: Tz/40 of the force, within 0.02-0.5 s,
/// and below the RAO table's Nyquist limit.
fn default_dt(stats: &[ResponseStatistics], rao: &RaoTable) -> f64 {
    let tz = stats.iter().map(|s| s.tz).fold(f64::INFINITY, f64::min);
    let (_, hi) = rao.omega_range();
    (tz / 40.0).clamp(0.02, 0.5).min(0.9 * std::f64::consts::PI / hi)
}

/// The sample interval at which an FMU driven with straight lines between samples is
/// within 1 % of the smooth-input answer: a twentieth of the first mode's period
/// ([`crate::pipeline::run::SAMPLES_PER_FIRST_MODE_PERIOD`], docs/pipeline.md) [s].
fn fmu_dt(model: &hangoff_linear::LinearModel) -> anyhow::Result<f64> {
    Ok(1.0 / (crate::pipeline::run::SAMPLES_PER_FIRST_MODE_PERIOD * first_mode_hz(model)?))
}

const P_SPECTRAL: &str = "P(uplift), spectral";

/// `p_label`: what the probability is of (`P(uplift), spectral` for the output itself).
/// `mean_label`: what the mean is ("mean (static)" of the model, "mean (the trace's)").
fn print_estimate(e: &UpliftEstimate, p_label: &str, mean_label: &str) {
    println!("  {mean_label:<23} {:>14.3} kN", kn(e.mean));
    println!("  standard deviation      {:>14.3} kN", kn(e.std));
    println!("  threshold               {:>14.3} kN   beta = (mean - threshold)/std = {:.3}", kn(e.threshold), e.beta);
    println!("  zero-crossing rate      {:>14.4} 1/s   (mean period {:.2} s)", e.zero_crossing_rate, 1.0 / e.zero_crossing_rate);
    println!("  Rice down-crossing rate {:>14.4e} 1/h", e.rate * 3600.0);
    println!("  expected down-crossings {:>14.4e}     in {:.2} h", e.expected_crossings, e.duration_s / 3600.0);
    println!("  P(start below)          {:>14.4e}", e.p_initial);
    println!("  {p_label:<23} {:>14.4e}", e.probability);
    if let Some(n) = &e.note {
        println!("  note: {n}");
    }
}

impl AnalysesCommand {
    pub fn run(self) -> anyhow::Result<()> {
        match self {
            AnalysesCommand::Frf { vessel: VesselArgs { reeving, set }, fmin, fmax, points, log, csv, plot, plot_output, amplitudes, sea, json } => {
                check_outputs(&[("table (-o)", csv.as_deref()), ("plot", plot.as_deref())], &[("reeving file", Some(&reeving)), ("RAO table", sea.rao.as_deref()), ("wave spectrum", sea.spectrum.as_deref())])?;
                if let Some(p) = &plot {
                    check_plot_path("--plot", p)?;
                }
                let setup = ModelSetup::load(&reeving, set.as_deref())?;
                let model = setup.model();
                let grid = FrfGrid { f_min_hz: fmin, f_max_hz: fmax, points, log };
                let frf = compute_frf(&model, &grid)?;
                let amp = amplification(&model, &frf)?;
                let typical = match &amplitudes {
                    Some(t) => parse_amplitudes(t)?,
                    None => TypicalAmplitudes::default(),
                };
                let gov = governing_motion(&model, &frf, &typical)?;
                let plot_index = frf.outputs.iter().position(|o| o.name == plot_output);
                if plot.is_some() && plot_index.is_none() {
                    OutputSel::parse(&model, &plot_output)?;
                    bail!("--plot-output {plot_output}: only the linear outputs can be plotted ({})", frf.outputs.iter().map(|o| o.name.as_str()).collect::<Vec<_>>().join(", "));
                }
                let sea_shares = if sea.given() {
                    let (rao, spectrum) = sea.resolve()?;
                    let mut v = Vec::new();
                    for o in &frf.outputs {
                        let sel = OutputSel::parse(&model, &o.name)?;
                        let t = WaveTransfer::new(&model, sel, &rao, &GridOptions::default())?;
                        v.push((o.name.clone(), t.statistics(&spectrum)?[0], spectrum.describe()));
                    }
                    Some(v)
                } else {
                    None
                };
                // The table and the figure together, or neither.
                let mut staged = Staged::new();
                if let Some(path) = &csv {
                    let mut s = String::from("frequency_hz,output,input,magnitude,unit,phase_deg,real,imag\n");
                    for (f, v) in frf.frequencies_hz.iter().zip(&frf.values) {
                        for (o, out) in frf.outputs.iter().enumerate() {
                            for (c, ch) in MotionChannel::ALL.iter().enumerate() {
                                let h = v[o][c];
                                s.push_str(&format!("{f},{},{},{:e},{},{},{:e},{:e}\n", out.name, ch.name(), h.norm(), transfer_unit(out.unit, *ch), h.arg().to_degrees(), h.re, h.im));
                            }
                        }
                    }
                    staged.text(path, &s)?;
                }
                if let (Some(path), Some(i)) = (&plot, plot_index) {
                    frf_plot(&frf, i, &staged.path_for(path)?, &format!("{}: frequency response of {}", setup.label(), plot_output))?;
                }
                staged.commit()?;
                if json {
                    let v = json!({
                        "model": setup.label(),
                        "natural_modes": frf.modes,
                        "amplification": amp,
                        "governing_motion": gov,
                        "typical_amplitudes": typical,
                        "sea_state_shares": sea_shares.as_ref().map(|v| v.iter().map(|(n, s, d)| json!({"output": n, "sea_state": d, "statistics": s})).collect::<Vec<_>>()),
                    });
                    println!("{}", serde_json::to_string_pretty(&v)?);
                    return Ok(());
                }
                println!("frequency response of {} ({} points, {fmin}-{fmax} Hz)", setup.label(), points);
                println!("natural frequencies (first 6, and any others on the grid):");
                for m in frf.modes.iter().filter(|m| m.mode <= 6 || (m.frequency_hz >= fmin && m.frequency_hz <= fmax)) {
                    println!("  mode {:>2}  {:>8.4} Hz  (damped system {:>8.4} Hz)  damping ratio {:>9.3e}  {}", m.mode, m.frequency_hz, m.damped_frequency_hz, m.damping_ratio, m.dominant_dof);
                }
                println!("\nresearch question 2: which excitation frequency amplifies most");
                println!("  |H|: peak on the grid; static ratio |H(f)|/|H(0)| ('-' where H(0) = 0); DAF = |H(f)|/|H_quasi-static(f)|");
                println!(
                    "  {:<12} {:<6} {:>11} {:>11} {:>8} {:>11} {:>11} {:>15} {:>8} {:>15}  unit",
                    "output", "motion", "|H(0)|", "peak |H|", "at Hz", "static wave", "static f1", "DAF wave band", "DAF f1", "DAF peak"
                );
                for a in &amp {
                    let r = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.4e}"));
                    println!(
                        "  {:<12} {:<6} {:>11.4e} {:>11.4e} {:>8.4} {:>11} {:>11} {:>8.4} @{:.3} {:>8.3} {:>8.3} @{:.3}  {}",
                        a.output,
                        a.channel,
                        a.static_gain,
                        a.peak,
                        a.peak_hz,
                        r(a.wave_band_amplification),
                        r(a.first_mode_amplification),
                        a.wave_band_daf,
                        a.wave_band_daf_hz,
                        a.first_mode_daf,
                        a.peak_daf,
                        a.peak_daf_hz,
                        a.unit
                    );
                }
                let tf = amp.iter().filter(|a| a.output == "total_force").max_by(|a, b| a.peak_daf.total_cmp(&b.peak_daf));
                if let Some(a) = tf {
                    // The peak need not be at the first mode: an overdamped stinger (base) leaves
                    // it to a sheave mode.
                    let nearest = frf.modes.iter().enumerate().min_by(|(_, x), (_, y)| (x.frequency_hz - a.peak_daf_hz).abs().total_cmp(&(y.frequency_hz - a.peak_daf_hz).abs()));
                    let mode = |i: usize| {
                        let m = &frf.modes[i];
                        format!("mode {} ({}) at {:.4} Hz, damping ratio {:.3e}", i + 1, m.dominant_dof, m.frequency_hz, m.damping_ratio)
                    };
                    let modes = match nearest {
                        Some((i, _)) if i > 0 => format!("near {}; {}", mode(i), mode(0)),
                        _ => mode(0),
                    };
                    println!(
                        "  answer: the system amplifies most at {:.3} Hz ({modes}): total_force DAF {:.2} there; over the wave band 0.04-0.2 Hz the DAF is at most {:.4}",
                        a.peak_daf_hz, a.peak_daf, a.wave_band_daf
                    );
                }
                println!("\nresearch question 5: which motion governs (|H| x typical amplitude, largest over 0.04-0.2 Hz;");
                println!("  amplitudes surge {} m, heave {} m, pitch {:.3} deg)", typical.surge_m, typical.heave_m, typical.pitch_rad.to_degrees());
                for g in &gov {
                    let sc = if g.unit == "N" { 1e-3 } else { 1.0 };
                    let u = if g.unit == "N" { "kN" } else { g.unit };
                    println!(
                        "  {:<14} surge {:>10.4} {u}  heave {:>10.4} {u}  pitch {:>10.4} {u}   governing: {}",
                        g.output,
                        g.response[0] * sc,
                        g.response[1] * sc,
                        g.response[2] * sc,
                        g.governing
                    );
                }
                if let Some(v) = &sea_shares {
                    println!("\n  in the sea state ({}): share of the variance (and variance alone) per motion", v[0].2);
                    for (n, s, _) in v {
                        // Forces in kN (variances in kN^2), as question 5 above prints them.
                        let unit = frf.outputs.iter().find(|o| o.name == *n).map(|o| o.unit).ok_or_else(|| anyhow!("frf: no unit for output '{n}'"))?;
                        let (sc, u) = if unit == "N" { (1e-3, "kN") } else { (1.0, unit) };
                        let u2 = format!("{u}^2");
                        println!(
                            "  {:<14} std {:>10.4e} {u}  surge {:>7.3} ({:.3e} {u2})  heave {:>7.3} ({:.3e} {u2})  pitch {:>7.3} ({:.3e} {u2})   governing: {}",
                            n,
                            s.std * sc,
                            s.share[0],
                            s.alone[0] * sc * sc,
                            s.share[1],
                            s.alone[1] * sc * sc,
                            s.share[2],
                            s.alone[2] * sc * sc,
                            governing_name(s)
                        );
                    }
                }
            }
            AnalysesCommand::ForceSpectrum { vessel: VesselArgs { reeving, set }, sea, output, csv, check_hours, seed, check_method, fmu, json } => {
                check_outputs(&[("table (-o)", csv.as_deref())], &[("reeving file", Some(&reeving)), ("RAO table", sea.rao.as_deref()), ("wave spectrum", sea.spectrum.as_deref()), ("FMU", fmu.as_deref())])?;
                let setup = ModelSetup::load(&reeving, set.as_deref())?;
                let model = setup.model();
                let sel = OutputSel::parse(&model, &output)?;
                if sel == OutputSel::MinTension {
                    bail!("--output min_tension: the smallest segment tension is not a linear output and has no spectrum; use `uplift --output min_tension`");
                }
                let (rao, spectrum) = sea.resolve()?;
                let t = WaveTransfer::new(&model, sel, &rao, &GridOptions::default())?;
                let st = t.statistics(&spectrum)?[0];
                let through_fmu = match check_method.as_str() {
                    "propagator" => false,
                    "fmu" => true,
                    other => bail!("--check-method {other}: expected propagator or fmu"),
                };
                if !(check_hours.is_finite() && check_hours >= 0.0) {
                    bail!("--check-hours {check_hours}: must be a number of hours, 0 for no check record");
                }
                if (fmu.is_some() && !through_fmu) || (through_fmu && !(check_hours > 0.0)) {
                    bail!("--fmu and --check-method fmu go with --check-hours h (a check record run through the FMU)");
                }
                if seed.is_some() && !(check_hours > 0.0) {
                    bail!("--seed is the check record's: it goes with --check-hours h");
                }
                let seed = seed.unwrap_or(1);
                let check = if check_hours > 0.0 {
                    let dt = if through_fmu { default_dt(&[st], &rao).min(fmu_dt(&model)?) } else { default_dt(&[st], &rao) };
                    let synth = MotionSynthesis::new(&spectrum, &rao, SynthesisOptions { seed, ..SynthesisOptions::default() })?;
                    // The start-up left out: 10 periods of the slowest wave component. Five
                    // minutes at least after it (some 40 wave periods), or the check's
                    // statistics come from a handful of samples (0.05 h, shorter than the
                    // start-up, gave a std of 26 kN for a spectral 613).
                    const CHECK_AFTER_START_UP_S: f64 = 300.0;
                    let skip_s = 10.0 * 2.0 * std::f64::consts::PI / synth.band.0;
                    if check_hours * 3600.0 < skip_s + CHECK_AFTER_START_UP_S {
                        bail!(
                            "--check-hours {check_hours}: the check leaves out {skip_s:.0} s of start-up (10 periods of the slowest wave component, {:.4} rad/s) and needs {CHECK_AFTER_START_UP_S} s after it: give at least {:.3} h",
                            synth.band.0,
                            (skip_s + CHECK_AFTER_START_UP_S) / 3600.0
                        );
                    }
                    let record = MotionRecord::from_synthesis(&synth, dt, check_hours * 3600.0).map_err(|e| anyhow::anyhow!("--check-hours {check_hours}: {e}"))?;
                    let y = if through_fmu {
                        // The FMU starts at static equilibrium too, and is stepped on the
                        // band-limited hold's finer grid, as the propagator is; its outputs
                        // are taken back on the record's.
                        let (f, _guard) = vessel_fmu(&setup, &reeving, set.as_deref(), fmu.as_deref())?;
                        let l = band_limited_substeps(first_mode_hz(&model)?, dt);
                        let y = drive(&f, 0.0, dt / l as f64, &record.step_inputs(InputHold::BandLimited, l)?, &[fmu_output(&model, sel)?])?.remove(0);
                        y.into_iter().step_by(l).collect()
                    } else {
                        simulate(&model, &record, &sel.rows(&model), &Start::QuasiStatic, InputHold::BandLimited)?.remove(0)
                    };
                    // Skip the start-up: 10 periods of the slowest wave component.
                    let skip = (skip_s / dt).ceil() as usize;
                    let y = &y[skip..];
                    let mean = y.iter().sum::<f64>() / y.len() as f64;
                    let std = (y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / y.len() as f64).sqrt();
                    let expected = synth.expected_variance();
                    Some((mean, std, dt, synth.options.components, expected))
                } else {
                    None
                };
                if let Some(path) = &csv {
                    let s_f = t.response_density(0, &spectrum);
                    let mut s = format!("omega_rad_s,f_hz,S_eta_m2_s_rad,S_{output}_{}2_s_rad\n", sel.unit());
                    for (k, w) in t.omega.iter().enumerate() {
                        s.push_str(&format!("{w},{},{:e},{:e}\n", w / (2.0 * std::f64::consts::PI), spectrum.density(*w), s_f[k]));
                    }
                    write_atomic(path, &s)?;
                }
                if json {
                    let v = json!({
                        "model": setup.label(), "output": output, "sea_state": spectrum.describe(), "rao": rao.source,
                        "statistics": st,
                        "check": check.map(|(m, s, dt, n, _)| json!({"hours": check_hours, "seed": seed, "dt_s": dt, "components": n, "mean": m, "std": s, "through": check_method})),
                    });
                    println!("{}", serde_json::to_string_pretty(&v)?);
                    return Ok(());
                }
                let (sc, u) = if sel.unit() == "N" { (1e-3, "kN") } else { (1.0, "rad") };
                println!("force response spectrum of {output}, {}: {} with RAOs {}", setup.label(), spectrum.describe(), rao.source.display());
                println!("  mean (static)      {:>14.4} {u}", st.mean * sc);
                println!("  m0                 {:>14.6e} {u}^2", st.m0 * sc * sc);
                println!("  m2                 {:>14.6e} {u}^2 (rad/s)^2", st.m2 * sc * sc);
                println!("  m4                 {:>14.6e} {u}^2 (rad/s)^4", st.m4 * sc * sc);
                println!("  standard deviation {:>14.4} {u}", st.std * sc);
                println!("  mean zero up-crossing period Tz {:.3} s, bandwidth q {:.3}", st.tz, st.bandwidth_q);
                println!("  per motion: share of m0 (variance alone)");
                for (c, ch) in MotionChannel::ALL.iter().enumerate() {
                    println!("    {:<6} {:>8.4}  ({:.4e} {u}^2)", ch.name(), st.share[c], st.alone[c] * sc * sc);
                }
                println!("  governing motion: {}", governing_name(&st));
                println!("  wave variance outside the RAO range: {:.3} %", 100.0 * st.wave_energy_outside());
                if let Some((m, s, dt, n, _)) = check {
                    println!(
                        "  check: {check_hours} h synthesised ({n} components, seed {seed}, dt {dt:.3} s) through {}: mean {:.4} {u}, std {:.4} {u} (spectral {:.4})",
                        if through_fmu { "the FMU" } else { "the exact propagator" },
                        m * sc,
                        s * sc,
                        st.std * sc
                    );
                }
            }
            AnalysesCommand::Uplift { vessel: VesselArgs { reeving, set }, sea, threshold, duration, output, monte_carlo: mc, seed, mc_method, fmu, dt, json } => {
                let setup = ModelSetup::load(&reeving, set.as_deref())?;
                let model = setup.model();
                let sel = OutputSel::parse(&model, &output)?;
                if sel == OutputSel::Phi || matches!(sel, OutputSel::Dof(_)) {
                    bail!("--output {output}: uplift is about a force; use total_force, load_cell_<name> or min_tension");
                }
                if !(duration.is_finite() && duration > 0.0) {
                    bail!("--duration {duration}: must be a positive number of hours");
                }
                let method = McMethod::parse(mc_method.as_deref().unwrap_or("propagator"))?;
                if fmu.is_some() && !(method == McMethod::Fmu && mc.is_some()) {
                    bail!("--fmu is used by --monte-carlo N --mc-method fmu only");
                }
                let (rao, spectrum) = sea.resolve()?;
                let t = WaveTransfer::new(&model, sel, &rao, &GridOptions::default())?;
                let stats = t.statistics(&spectrum)?;
                check_threshold(threshold)?;
                let (thr, dur) = (threshold * 1e3, duration * 3600.0);
                let estimates: Vec<UpliftEstimate> =
                    stats.iter().zip(&t.rows).map(|(s, r)| rice_poisson(&r.name, s.mean, s.m0, s.m2, thr, dur)).collect::<Result<_, _>>()?;
                let bounds = if sel == OutputSel::MinTension { Some(min_tension_bounds(estimates.clone())?) } else { None };
                let mc_result = match mc {
                    Some(n) => {
                        // Named here by their flags, before the context of the run below.
                        check_realisations(n)?;
                        if let Some(d) = dt.filter(|d| !(d.is_finite() && *d > 0.0)) {
                            bail!("--dt {d}: must be a positive number of seconds");
                        }
                        let dt = match (method, dt) {
                            (McMethod::Fmu, given) => {
                                let finest = fmu_dt(&model)?;
                                if given.is_some_and(|d| d > finest) {
                                    eprintln!("note: --dt {} s is coarser than {finest:.4} s, a twentieth of the first mode's period: the FMU's straight lines between samples will excite that mode (docs/uplift.md)", given.unwrap_or_default());
                                }
                                given.unwrap_or_else(|| default_dt(&stats, &rao).min(finest))
                            }
                            (_, given) => given.unwrap_or_else(|| default_dt(&stats, &rao)),
                        };
                        let options = McOptions { realisations: n, seed, dt, method, confidence: 0.95 };
                        let loaded = if method == McMethod::Fmu { Some(vessel_fmu(&setup, &reeving, set.as_deref(), fmu.as_deref())?) } else { None };
                        Some(monte_carlo_with(&model, sel, &rao, &spectrum, thr, dur, &options, loaded.as_ref().map(|(f, _)| f)).map_err(|e| anyhow::anyhow!("--duration {duration} h, --monte-carlo {n}: {e}"))?)
                    }
                    None => None,
                };
                if json {
                    let v = json!({
                        "model": setup.label(), "output": output, "sea_state": spectrum.describe(), "rao": rao.source,
                        "threshold_n": thr, "duration_s": dur,
                        "spectral": if bounds.is_some() { serde_json::to_value(&bounds)? } else { serde_json::to_value(&estimates[0])? },
                        "statistics": if sel == OutputSel::MinTension { serde_json::Value::Null } else { serde_json::to_value(stats[0])? },
                        "monte_carlo": mc_result,
                    });
                    println!("{}", serde_json::to_string_pretty(&v)?);
                    return Ok(());
                }
                println!("uplift of {output}, {}: {} with RAOs {}", setup.label(), spectrum.describe(), rao.source.display());
                println!("threshold {threshold} kN over {duration} h");
                match &bounds {
                    None => {
                        print_estimate(&estimates[0], P_SPECTRAL, "mean (static)");
                        println!("  Tz {:.3} s, bandwidth q {:.3}, governing motion {}", stats[0].tz, stats[0].bandwidth_q, governing_name(&stats[0]));
                    }
                    Some(b) => {
                        println!("  min_tension: each segment's tension is Gaussian; reported is the union bound of the segments'");
                        println!("  estimates (conservative). The governing segment's own estimate is no lower bound: Rice-Poisson");
                        println!("  overestimates a narrow-banded force's first passage (docs/uplift.md 3)");
                        let g = b.segments.iter().find(|e| e.name == b.governing_segment).expect("governing segment is listed");
                        println!("  governing segment {}", b.governing_segment);
                        print_estimate(g, "P(segment below)", "mean (static)");
                        println!("  {P_SPECTRAL:<23} {:>14.4e}   union bound over {} segments (reported)", b.upper_bound, b.segments.len());
                    }
                }
                if let Some(m) = &mc_result {
                    println!(
                        "  P(uplift), Monte Carlo  {:>14.4e}   {} of {} realisations ({}, dt {:.3} s, {} components, seed {})",
                        m.probability, m.hits, m.realisations, m.method.name(), m.dt_s, m.components, m.seed
                    );
                    println!(
                        "    95 % Wilson [{:.4e}, {:.4e}], Clopper-Pearson [{:.4e}, {:.4e}]; mean down-crossings per realisation {:.4e}",
                        m.wilson.low, m.wilson.high, m.clopper_pearson.low, m.clopper_pearson.high, m.mean_down_crossings
                    );
                    println!("    rms standard deviation of the realisations {:.3} kN{}{}", kn(m.mean_variance.sqrt()), if stats.len() == 1 { format!(" (spectral {:.3} kN)", kn(stats[0].std)) } else { String::new() }, if m.warm_up_s > 0.0 { format!("; each after a {:.1} s warm-up", m.warm_up_s) } else { String::new() });
                }
            }
            AnalysesCommand::UpliftTrace { trace, column, threshold, duration, segments, band, json } => {
                let band = match band.as_str() {
                    "none" => None,
                    text => Some(FilterOptions { band: parse_band(text, "--band")?, ..FilterOptions::default() }),
                };
                let table = ResultTable::read_csv(&trace)?;
                let values = table.column_in(&column, "N")?.with_context(|| format!("{}: no column '{column}' (columns: {})", trace.display(), table.names().join(", ")))?.to_vec();
                if table.unit(&column).is_none() {
                    // A force in kN without its unit would be read 1000 times too small and
                    // every down-crossing missed: say what it was taken as.
                    eprintln!("note: {}: column '{column}' gives no unit in its header ('{column} [N]'); its values are taken as N", trace.display());
                }
                let dt = crate::analyses::timedomain::uniform_interval_in(&table)?;
                let tr = Trace::new(table.time()[0], dt, values);
                if let Some(d) = duration {
                    if !(d.is_finite() && d > 0.0) {
                        bail!("--duration {d}: must be a positive number of hours");
                    }
                }
                check_threshold(threshold)?;
                let r = trace_uplift(&column, &tr, threshold * 1e3, duration.map(|h| h * 3600.0), &SpectrumOptions { segments, ..SpectrumOptions::default() }, band.as_ref())
                    .with_context(|| format!("{}: column {column}", trace.display()))?;
                if json {
                    println!("{}", serde_json::to_string_pretty(&r)?);
                    return Ok(());
                }
                println!("threshold down-crossings of {} in {} ({} samples, dt {} s, {:.3} h)", column, trace.display(), r.samples, r.dt_s, r.record_s / 3600.0);
                match &band {
                    Some(b) => println!("  band-passed {}-{} Hz first (mean kept)", b.band.low_hz, b.band.high_hz),
                    None => println!("  as recorded (--band none)"),
                }
                println!("  counted down-crossings below {threshold} kN: {}", r.down_crossings);
                match r.first_below_s {
                    Some(t) => println!("  first sample below the threshold at {t:.3} s"),
                    None => println!("  no sample below the threshold"),
                }
                println!("  Rice's expected count in the record (trace's own mean, m0, m2): {:.4e}", r.expected_in_record);
                print_estimate(&r.estimate, P_SPECTRAL, "mean (the trace's)");
            }
            AnalysesCommand::Operability { vessel: VesselArgs { reeving, set }, rao, hs_range, tp_range, gamma, threshold, duration, output, acceptable, csv, plot } => {
                check_outputs(&[("table (-o)", Some(&csv)), ("plot", plot.as_deref())], &[("reeving file", Some(&reeving)), ("RAO table", Some(&rao))])?;
                if let Some(p) = &plot {
                    check_plot_path("--plot", p)?;
                }
                let setup = ModelSetup::load(&reeving, set.as_deref())?;
                let model = setup.model();
                let sel = OutputSel::parse(&model, &output)?;
                if sel == OutputSel::Phi || matches!(sel, OutputSel::Dof(_)) {
                    bail!("--output {output}: uplift is about a force; use total_force, load_cell_<name> or min_tension");
                }
                if !(acceptable > 0.0 && acceptable < 1.0) {
                    bail!("--acceptable {acceptable}: must be a probability strictly between 0 and 1");
                }
                let hs = GridRange::parse(&hs_range, "--hs-range")?;
                let tp = GridRange::parse(&tp_range, "--tp-range")?;
                let rao = RaoTable::load(&rao)?;
                let template = WaveSpectrum::jonswap(1.0, 10.0, gamma)?;
                let t = WaveTransfer::new(&model, sel, &rao, &GridOptions::default())?;
                let bar = if std::io::stderr().is_terminal() {
                    let b = ProgressBar::new((hs.n * tp.n) as u64);
                    b.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} sea states {elapsed}").expect("valid template"));
                    Some(b)
                } else {
                    None
                };
                check_threshold(threshold)?;
                let table = operability(&t, &template, &hs, &tp, threshold * 1e3, duration * 3600.0, bar.as_ref())?;
                if let Some(b) = &bar {
                    b.finish_and_clear();
                }
                let mut staged = Staged::new();
                staged.text(&csv, &table.to_csv(acceptable))?;
                if let Some(p) = &plot {
                    operability_plot(&table, acceptable, &staged.path_for(p)?, &format!("P({output} < {threshold} kN in {duration} h), {}, JONSWAP gamma {gamma}", setup.label()))?;
                }
                staged.commit()?;
                println!("operability of {}: {output} below {threshold} kN in {duration} h, JONSWAP gamma {gamma}, RAOs {}", setup.label(), rao.source.display());
                println!("  {} sea states written to {}", hs.n * tp.n, csv.display());
                if let Some(n) = &table.note {
                    println!("  note: {n}");
                }
                println!("  largest Hs with P <= {acceptable}:");
                // The grid's top Hs acceptable says only that the limit lies above the grid.
                let top = hs.values().last().copied().unwrap_or(f64::NAN);
                for (tp, h) in table.limiting_hs(acceptable) {
                    let shown = match h {
                        None => "none on the grid".to_string(),
                        Some(h) if h >= top => format!("{h:.3} m or more (the top of the grid)"),
                        Some(h) => format!("{h:.3} m"),
                    };
                    println!("    Tp {tp:>6.2} s: {shown}");
                }
            }
            AnalysesCommand::Calibrate { vessel: VesselArgs { reeving, set }, data, fit, output, measured, bounds, objective, skip, max_evaluations, band, hold, review, json } => {
                if max_evaluations == 0 {
                    bail!("--max-evaluations 0: the fit needs at least one evaluation");
                }
                let setup = ModelSetup::load(&reeving, set.as_deref())?;
                let (lo, hi) = bounds.split_once(':').with_context(|| format!("--bounds '{bounds}': expected low:high"))?;
                let b = (lo.trim().parse::<f64>().context("--bounds low")?, hi.trim().parse::<f64>().context("--bounds high")?);
                let items = parse_fit(&setup, &fit, b)?;
                let table = InputTable::read_csv(&data)?;
                let motions = MotionRecord::from_table(&table, derivatives_for(&table, band.as_deref())?)?;
                // By default the column named like the output, or as `preprocess` names the
                // measured channels (`measured_<output>`), as `review` reads them.
                let candidates = match &measured {
                    Some(name) => vec![name.clone()],
                    None => vec![output.clone(), format!("measured_{output}")],
                };
                let unit = OutputSel::parse(&setup.model(), &output)?.unit();
                for name in &candidates {
                    crate::analyses::check_measured_column(&data, name)?;
                }
                let measured = candidates
                    .iter()
                    .find(|name| table.column(name).is_some())
                    .with_context(|| format!("{}: no measured column {} (columns: {})", data.display(), candidates.iter().map(|c| format!("'{c}'")).collect::<Vec<_>>().join(" or "), table.names().join(", ")))?
                    .clone();
                let m = table.column_in(&measured, unit)?.expect("found").to_vec();
                let record = MeasuredRecord { motions, output: output.clone(), measured: m };
                let options = CalibrationOptions {
                    objective: Objective::parse(&objective)?,
                    skip_s: skip,
                    optimiser: NelderMeadOptions { max_evaluations, ..NelderMeadOptions::default() },
                    hold: InputHold::parse(&hold)?,
                    review: review.options()?,
                };
                let r = calibrate(&setup, &record, &items, &options)?;
                if json {
                    println!("{}", serde_json::to_string_pretty(&r)?);
                    return Ok(());
                }
                println!("calibration of {} ({output}) to {} ({measured}), objective {objective}", setup.label(), data.display());
                println!("  {}", r.message);
                if !r.converged {
                    println!("  WARNING: the fit did not converge; the best point found is reported");
                }
                println!("  objective before {:.6e}, after {:.6e}", r.objective_before, r.objective_after);
                for it in &r.items {
                    println!("  {:<12} factor {:.6}{}", it.label, it.factor, if it.at_bound { "  (at a bound)" } else { "" });
                    for (n, a, b) in &it.parameters {
                        println!("      {n:<10} {a:.6e} -> {b:.6e}");
                    }
                }
                let f = |r: &crate::review::ReviewReport| {
                    let s = r.standard_deviation.value().map_or("-".into(), |s| format!("{:.3} kN (measured {:.3} kN)", kn(s.predicted), kn(s.measured)));
                    let c = r.cross_covariance.value().map_or("-".into(), |c| format!("{:.4} at lag {:.2} s", c.best_value, c.best_lag_s));
                    format!("mean {:.3} kN (measured {:.3} kN), std {s}, cross-covariance {c}", kn(r.predicted.mean), kn(r.measured.mean))
                };
                println!("  review before: {}", f(&r.review_before));
                println!("  review after:  {}", f(&r.review_after));
            }
            AnalysesCommand::Sensitivity { vessel: VesselArgs { reeving, set }, motions, sea, fraction, output, sheave, skip, band, hold, json } => {
                let setup = ModelSetup::load(&reeving, set.as_deref())?;
                let sheave = match sheave {
                    Some(s) => s,
                    None => load_cell_sheave(&setup.reeving).context("the model has no load-cell sheave; give --sheave ID")?,
                };
                let record;
                let sea_state;
                let excitation = match (&motions, sea.given()) {
                    (Some(_), true) => bail!("give either a motion record or a sea state (--rao, --hs, --tp, --gamma, --spectrum), not both"),
                    (None, false) => bail!("sensitivity needs a motion record (CSV) or a sea state (--rao, --hs, --tp)"),
                    (Some(p), false) => {
                        let table = InputTable::read_csv(p)?;
                        record = MotionRecord::from_table(&table, derivatives_for(&table, band.as_deref())?)?;
                        Excitation::Record { motions: &record, skip_s: skip.unwrap_or(0.0), hold: InputHold::parse(hold.as_deref().unwrap_or(DEFAULT_HOLD))? }
                    }
                    (None, true) => {
                        // These shape a motion record; a sea state's spectrum has no start-up,
                        // derivatives or hold between samples.
                        let record_only = [("--skip", skip.is_some()), ("--band", band.is_some()), ("--hold", hold.is_some())];
                        let given: Vec<&str> = record_only.iter().filter(|(_, g)| *g).map(|(f, _)| *f).collect();
                        if !given.is_empty() {
                            let verb = if given.len() == 1 { "applies" } else { "apply" };
                            bail!("{} {verb} to a motion record only, not to a sea state", given.join(", "));
                        }
                        sea_state = sea.resolve()?;
                        Excitation::SeaState { rao: &sea_state.0, spectrum: &sea_state.1, grid: GridOptions { points: 1200, ..GridOptions::default() } }
                    }
                };
                let r = sensitivity(&setup, &output, sheave, fraction, &excitation)?;
                if json {
                    println!("{}", serde_json::to_string_pretty(&r)?);
                    return Ok(());
                }
                println!("sensitivity of {} ({output} and {}), each reduced by {} %", setup.label(), r.sheave, 100.0 * fraction);
                let unit = OutputSel::parse(&setup.model(), &output)?.unit();
                println!("  base: std {output} {:.6e} {unit}, std {} {:.6e} rad", r.output_std, r.sheave, r.sheave_std);
                println!("  {:<4} {:<12} {:<9} {:>14} {:>14}", "rank", "name", "kind", "output std %", "sheave std %");
                for (i, e) in r.ranking.iter().enumerate() {
                    println!("  {:<4} {:<12} {:<9} {:>14.4} {:>14.4}", i + 1, e.name, e.varied.name(), 100.0 * e.output_change, 100.0 * e.sheave_change);
                }
                if !r.unused.is_empty() {
                    println!("  not used with this set's damping model: {}", r.unused.join(", "));
                }
            }
            AnalysesCommand::Study { vessel: VesselArgs { reeving, set }, input, report, modal_set, fmu, channels, skip_malformed, filter, switching, fraction, skip, sea, threshold, duration, overwrite, png } => {
                crate::report::check_target(&report, overwrite)?;
                let mut inputs = vec![("reeving file", reeving.as_path()), ("input", input.as_path())];
                inputs.extend(channels.as_deref().map(|c| ("channel map", c)));
                inputs.extend(fmu.as_deref().map(|f| ("FMU", f)));
                inputs.extend(sea.rao.as_deref().map(|r| ("RAO table", r)));
                inputs.extend(sea.spectrum.as_deref().map(|r| ("wave spectrum", r)));
                crate::report::check_inputs_outside(&report, &inputs)?;
                let switching = switching.options()?;
                let sea = match (sea.given(), threshold) {
                    (false, None) if duration.is_some() => bail!("--duration is the uplift's and needs a sea state (--rao with --hs and --tp, or --spectrum) and --threshold"),
                    (false, None) => None,
                    (false, Some(_)) => bail!("--threshold needs a sea state (--rao with --hs and --tp, or --spectrum)"),
                    (true, threshold) => {
                        let duration = duration.unwrap_or(3.0);
                        // What the sea state lacks first, then the threshold it is for.
                        let (rao, spectrum) = sea.resolve()?;
                        let t = threshold.context("a sea state in the study needs --threshold [kN] for the uplift probability")?;
                        check_threshold(t)?;
                        if !(duration.is_finite() && duration > 0.0) {
                            bail!("--duration {duration}: must be a positive number of hours");
                        }
                        Some(SeaStudy { rao, spectrum, threshold: t * 1e3, duration_s: duration * 3600.0 })
                    }
                };
                let inputs = StudyInputs {
                    reeving,
                    set,
                    modal_set,
                    source: {
                        let source = InputSource::detect(&input, channels.as_deref(), skip_malformed)?;
                        filter.check_for(&source, channels.as_deref(), skip_malformed)?;
                        source
                    },
                    // The study's question 1 compares means, spreads and cross-covariances, not
                    // the peak methods, so it takes no --peak-threshold.
                    run: RunOptions { preprocess: filter.options()?, upsample: filter.upsample, switching, fmu, review: Default::default() },
                    fraction,
                    skip_s: skip,
                    sea,
                };
                let result = with_spinner(|stage| study(&inputs, stage))?;
                let written = result.report.write(&report, &WriteOptions { png, overwrite, ..WriteOptions::default() })?;
                println!("wrote {} ({} figures; numbers in {})", written.html.display(), written.drawn, report.join("summary.json").display());
                for (id, why) in &written.not_drawn {
                    println!("  not drawn: {id}: {why}");
                }
                for n in &result.report.notes {
                    println!("  {n}");
                }
            }
            AnalysesCommand::Uncertainty { vessel: VesselArgs { reeving, set }, data, output, measured, temperature, band, skip, hold, json } => {
                let setup = ModelSetup::load(&reeving, set.as_deref())?;
                let table = InputTable::read_csv(&data)?;
                // Table 5.1's load-cell error grows 0.01 % a degree; outside a load cell's
                // working range (and below absolute zero) that is no error model at all.
                if !(temperature.is_finite() && (-50.0..=100.0).contains(&temperature)) {
                    bail!("--temperature {temperature}: must be a number of degrees C between -50 and 100 (a load cell's working range)");
                }
                let errors = MeasurementErrors { temperature_c: temperature, ..MeasurementErrors::default() };
                let r = uncertainty(&setup, &table, &output, measured.as_deref(), &errors, parse_band(&band, "--band")?, skip, InputHold::parse(&hold)?)?;
                if json {
                    println!("{}", serde_json::to_string_pretty(&r)?);
                    return Ok(());
                }
                println!("uncertainty by measurement errors (thesis 7.10, table 5.1) of {} over {}", setup.label(), data.display());
                println!("  predicted {output} (thesis table 7.19):");
                println!("    {:<42} {:>12} {:>12} {:>9}", "case", "mean kN", "std kN", "change");
                for c in &r.predicted {
                    println!("    {:<42} {:>12.3} {:>12.3} {:>8.2}%", c.label, kn(c.mean), kn(c.std), 100.0 * c.std_change);
                }
                if let Some(m) = &r.measured {
                    println!("  measured (thesis table 7.20, load-cell error {:.2} %):", 100.0 * errors.load_cell_error());
                    println!("    {:<42} {:>12} {:>12} {:>12} {:>12}", "case", "mean kN", "std kN", "max kN", "min kN");
                    for c in m {
                        println!("    {:<42} {:>12.3} {:>12.3} {:>12.3} {:>12.3}", c.label, kn(c.mean), kn(c.std), kn(c.max), kn(c.min));
                    }
                }
                println!(
                    "  input error: {:.2} % of the std = {:.3} kN; measured error {}; accuracy band {:.3} kN (thesis 7.10.5: 9.1 + 0.8 = 9.9 kN)",
                    100.0 * r.input_relative,
                    kn(r.input_band),
                    r.measured_band.map_or("not given".into(), |b| format!("{:.3} kN", kn(b))),
                    kn(r.total_band)
                );
            }
        }
        Ok(())
    }
}
