//! The whole path of `hangoff run`: input record -> flexible-links prediction through the
//! FMU and the harness -> rigid-links prediction -> review of both against the measured
//! load cells.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use hangoff_generator::Reeving;

use super::preprocess::{preprocess, PreprocessOptions};
use super::record::MotionRecord;
use crate::fmi::Fmu;
use crate::logger::{read_logger_file, ChannelMap, ReadOptions};
use crate::master::{simulate, SimulationOptions};
use crate::models::rigid_links::RigidLinks;
use crate::models::switching::{SwitchingModel, SwitchingOptions, SwitchingRun};
use crate::analyses::fmu_drive::vessel_fmu;
use crate::analyses::ModelSetup;
use crate::review::{review, ReviewOptions, ReviewReport};
use crate::signal::Trace;

/// The channel map of logger export `path`: `channels` if given, else `<stem>.channels.toml`
/// beside the export (as `hangoff synth` writes it), which must exist. The export itself
/// must open (a missing one is said to be missing, not to lack its map).
pub fn channel_map_for(path: &Path, channels: Option<&Path>) -> Result<PathBuf> {
    std::fs::File::open(path).with_context(|| format!("{}: cannot open", path.display()))?;
    if let Some(c) = channels {
        return Ok(c.to_path_buf());
    }
    let stem = path.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
    let guess = path.with_file_name(format!("{stem}.channels.toml"));
    if !guess.exists() {
        bail!("{}: a logger export needs a channel map: give --channels <map.toml> (looked for {})", path.display(), guess.display());
    }
    Ok(guess)
}

/// Where the measurements come from.
#[derive(Debug, Clone)]
pub enum InputSource {
    /// A preprocessed motion record (`hangoff preprocess` output).
    Motions(PathBuf),
    /// A logger export with its channel map.
    Logger { path: PathBuf, channels: PathBuf, skip_malformed: bool },
}

impl InputSource {
    /// The source as a report names it: the file, and a logger export's channel map.
    pub fn describe(&self) -> String {
        match self {
            InputSource::Motions(p) => format!("motion record {}", p.display()),
            InputSource::Logger { path, channels, .. } => format!("logger export {} (channel map {})", path.display(), channels.display()),
        }
    }

    /// A CSV whose header starts with `time,` is a motion record; anything else a logger
    /// export, whose channel map is `channels` or else `<file stem>.channels.toml` beside it.
    pub fn detect(path: &Path, channels: Option<&Path>, skip_malformed: bool) -> Result<Self> {
        use std::io::BufRead;
        let file = std::fs::File::open(path).with_context(|| format!("{}: cannot open", path.display()))?;
        let mut first = String::new();
        std::io::BufReader::new(file).read_line(&mut first).with_context(|| format!("{}: cannot read", path.display()))?;
        // A motion record's header starts with its time column, with or without its unit
        // (and quoted or not), as the CSV reader takes it.
        let field = first.trim_start_matches('\u{feff}').split(',').next().unwrap_or_default().trim().trim_matches('"');
        if first.contains(',') && crate::master::split_unit(field).0 == "time" {
            return Ok(InputSource::Motions(path.to_path_buf()));
        }
        // Almost a motion record's header (`Time,...`, `time;...`): say so, rather than ask
        // for the channel map of a logger export it is not.
        let lower = first.trim_start_matches('\u{feff}').trim().to_ascii_lowercase();
        // (A logger line has its quoted stamp after the first comma; a header has none.)
        let looks_like_header = (lower.starts_with("time") || lower.starts_with("\"time")) && !first.contains(",\"");
        if channels.is_none() && looks_like_header {
            bail!(
                "{}: the first line starts like a motion record's header but is not one: it must be comma-separated with the time column first, named `time` in lower case (it is `{}`)",
                path.display(),
                first.trim().chars().take(60).collect::<String>()
            );
        }
        let channels = channel_map_for(path, channels)?;
        Ok(InputSource::Logger { path: path.to_path_buf(), channels, skip_malformed })
    }

    /// Read (and for a logger export, preprocess) the record. Also returns a note on skipped
    /// lines and samples put in time order, and on values no ship's record holds (a unit
    /// slip), when there were any.
    pub fn load(&self, options: &PreprocessOptions) -> Result<(MotionRecord, Option<String>)> {
        match self {
            InputSource::Motions(p) => {
                let record = MotionRecord::read_csv(p)?;
                let note = record.implausible_motions().map(|n| format!("{}: {n}", p.display()));
                Ok((record, note))
            }
            InputSource::Logger { path, channels, skip_malformed } => {
                let map = ChannelMap::load(channels)?;
                let data = read_logger_file(path, &map, &ReadOptions { skip_malformed: *skip_malformed, header_lines: 0 })?;
                let notes: Vec<String> = data.note().into_iter().chain(options.band_note()).collect();
                let note = (!notes.is_empty()).then(|| format!("{}: {}", path.display(), notes.join("; ")));
                Ok((preprocess(&data, options).with_context(|| format!("preprocessing {}", path.display()))?, note))
            }
        }
    }
}

/// A predicted or measured force series on the record's time grid.
#[derive(Debug, Clone)]
pub struct Series {
    pub name: String,
    /// [N]
    pub values: Vec<f64>,
}

/// What `hangoff run` computed.
#[derive(Debug)]
pub struct RunResult {
    pub reeving: PathBuf,
    pub set: Option<String>,
    /// What the record was read from, as the report names it ([`InputSource::describe`]).
    pub input: String,
    /// What gave the FL prediction: the FMU (given, or built for the file and set) with its
    /// GUID, or the switching model.
    pub fl_model: String,
    pub record: MotionRecord,
    /// The record the FL model ran on: `record` upsampled `upsample` times (`record` is
    /// every `upsample`-th sample of it).
    pub fl_record: MotionRecord,
    pub upsample: usize,
    pub notes: Vec<String>,
    /// Flexible-links outputs: load cells, total_force, phi, min_tension, ... through the
    /// FMU (linear model), or from the switching model with `--slack`/`--friction`.
    pub fl: Vec<Series>,
    /// The switching model's run (its switches and slack events) when it gave `fl`.
    pub switching: Option<SwitchingRun>,
    /// The static buoyancy in the FL and RL models' static forcing (`None`: no part of the
    /// stinger displaces water in the reeving file).
    pub buoyancy: Option<hangoff_linear::buoyancy::BuoyancySummary>,
    /// Rigid-links total force.
    pub rl_total: Vec<f64>,
    /// Measured total force, when the record has it or its load cells.
    pub measured_total: Option<Vec<f64>>,
    /// Review of the FL and RL total force against the measured one (or why not), with
    /// these settings.
    pub review_options: ReviewOptions,
    pub review_fl: std::result::Result<ReviewReport, String>,
    pub review_rl: std::result::Result<ReviewReport, String>,
}

impl RunResult {
    pub fn fl(&self, name: &str) -> Option<&[f64]> {
        self.fl.iter().find(|s| s.name == name).map(|s| s.values.as_slice())
    }
}

/// The FL prediction's mean total force [N] (the static force, to the motions' effect).
fn fl_total_static(fl: &[Series]) -> Result<f64> {
    let t = fl.iter().find(|s| s.name == "total_force").context("the FL prediction has no total_force")?;
    Ok(crate::signal::mean(&t.values))
}

/// A note when the measured total force's mean is far (a factor 1.5 or more) from the
/// model's: the load cells' unit or scale in the channel map is wrong (t taken for kN is
/// a factor g), or the reeving is another vessel's. The review still runs, but its figures
/// then compare unlike things.
pub fn implausible_measured_mean(measured: &[f64], predicted_mean: f64) -> Option<String> {
    let mean = crate::signal::mean(measured);
    let ratio = mean / predicted_mean;
    (!(ratio > 1.0 / 1.5 && ratio < 1.5)).then(|| {
        format!(
            "The measured total force's mean, {:.0} kN, is {ratio:.3} times the model's {:.0} kN: check the load cells' unit and scale in the channel map (t read as kN is a factor g = 9.81), and that the reeving file is this vessel's. The review compares them as they are.",
            mean / 1e3,
            predicted_mean / 1e3
        )
    })
}

/// The measured total force: the logger's own total when it has one, else the sum over
/// load cells of the cable's parts times the tension (thesis eq. 7.68), which needs every
/// load cell of the reeving in the record under its output name (`load_cell_<cable>`).
pub fn measured_total(record: &MotionRecord, reeving: &Reeving) -> std::result::Result<Vec<f64>, String> {
    if let Some(t) = record.measured("total_force") {
        return Ok(t.to_vec());
    }
    let mut total = vec![0.0; record.len()];
    let mut missing = Vec::new();
    for c in reeving.model.cables.iter().filter(|c| c.load_cell.is_some()) {
        let name = format!("load_cell_{}", c.name);
        match record.measured(&name) {
            Some(v) => {
                for (t, x) in total.iter_mut().zip(v) {
                    *t += c.parts() as f64 * x;
                }
            }
            None => missing.push(name),
        }
    }
    if missing.is_empty() {
        Ok(total)
    } else {
        let have: Vec<&str> = record.measured.iter().map(|(n, _)| n.as_str()).collect();
        Err(format!(
            "the record has no measured total_force and lacks load cell(s) {} of the reeving (it has: {})",
            missing.join(", "),
            if have.is_empty() { "none".to_string() } else { have.join(", ") }
        ))
    }
}

/// How finely the inputs must be sampled for the FL model: the FMU integrates exactly for
/// inputs that are piecewise linear between samples, and the kinks of a linear interpolant
/// at the logger's 1 s excite a stiff hang-off (Audacia's adjusted first mode is 1.57 Hz)
/// at its natural frequency, which the real, smooth motion does not (the thesis saw this
/// as "response at the fundamental frequency", 7.8.4). Twenty samples per period of the
/// first mode bring the force standard deviation within 1 % of the smooth-input answer
/// (docs/pipeline.md).
pub const SAMPLES_PER_FIRST_MODE_PERIOD: f64 = 20.0;

/// The largest upsampling [`automatic_upsampling`] chooses.
pub const MAX_AUTOMATIC_UPSAMPLING: usize = 64;

/// The upsampling factor for a record sampled every `dt` seconds and a model whose first
/// natural frequency is `f1` Hz (at least 1, at most [`MAX_AUTOMATIC_UPSAMPLING`]).
pub fn automatic_upsampling(dt: f64, f1: f64) -> usize {
    needed_upsampling(dt, f1).min(MAX_AUTOMATIC_UPSAMPLING)
}

/// The warning for an FL model (`what`: "FMU", "switching model") that ran on samples every
/// `dt` seconds, too coarse for a first mode at `f1` Hz ([`SAMPLES_PER_FIRST_MODE_PERIOD`]):
/// the straight lines between them excite that mode, and the prediction is wrong by more
/// than the model is (at Audacia's 1 s samples the adjusted set's force std comes out 46 %
/// low, docs/pipeline.md). `remedy` says what would make the samples fine enough. `None`
/// when they are.
pub fn coarse_samples_note(dt: f64, f1: f64, what: &str, remedy: &str) -> Option<String> {
    (automatic_upsampling(dt, f1) > 1).then(|| {
        format!(
            "The {what} ran on samples every {dt} s, coarser than a twentieth of the first mode's period ({:.3} s, so at most \
             {:.4} s): straight lines between them excite that mode, so the FL prediction carries an interpolation error, the \
             larger the coarser the samples (docs/pipeline.md: Audacia's adjusted force std 46 % low at 1 s, 2 % at 0.1 s). \
             {remedy}",
            1.0 / f1,
            1.0 / (SAMPLES_PER_FIRST_MODE_PERIOD * f1)
        )
    })
}

/// The upsampling of samples every `dt` seconds that a first mode at `f1` Hz needs, without
/// [`automatic_upsampling`]'s cap.
fn needed_upsampling(dt: f64, f1: f64) -> usize {
    (SAMPLES_PER_FIRST_MODE_PERIOD * f1 * dt).ceil().max(1.0) as usize
}

/// Predict the FL outputs by driving the vessel's FMU through the harness with the
/// record's inputs (piecewise linear between samples), recording every `output_dt` seconds
/// (a multiple of the record's step; the master splits the steps at the samples).
pub fn predict_fl(fmu: &Fmu, record: &MotionRecord, output_dt: f64) -> Result<Vec<Series>> {
    let options = SimulationOptions { step: Some(output_dt), ..Default::default() };
    let result = simulate(&fmu, &record.input_table()?, &options)?;
    Ok(result
        .names()
        .iter()
        .map(|n| Series { name: n.clone(), values: result.column(n).expect("listed").to_vec() })
        .collect())
}

/// A note when the linear model's ropes push (its `min_tension` below zero somewhere): the
/// real ropes are slack then, which only the switching model (`--slack`) follows, so the
/// linear prediction there is not the system's. `None` when no rope pushes (or the FMU has
/// no `min_tension`).
fn pushing_ropes_note(fl: &[Series], t0: f64, dt: f64) -> Option<String> {
    let min = &fl.iter().find(|s| s.name == "min_tension")?.values;
    let below = min.iter().filter(|&&v| v < 0.0).count();
    if below == 0 {
        return None;
    }
    let (at, lowest) = min.iter().copied().enumerate().fold((0, f64::INFINITY), |b, (i, v)| if v < b.1 { (i, v) } else { b });
    Some(format!(
        "The linear FL model's ropes push in {below} of {} samples ({:.1} %; the smallest rope tension {:.1} kN at t = {} s): \
         real ropes go slack there, and the linear prediction around those times is not the system's. \
         `--slack` follows the ropes through it (docs/hybrid.md).",
        min.len(),
        100.0 * below as f64 / min.len() as f64,
        lowest / 1e3,
        t0 + at as f64 * dt
    ))
}

/// What `hangoff run` does besides reading its inputs: the preprocessing, the FL model and
/// the review.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    pub preprocess: PreprocessOptions,
    /// Upsampling of a logger export for the FL model (`None`: [`automatic_upsampling`]).
    pub upsample: Option<usize>,
    /// Slack ropes and bearing friction (`--slack`, `--friction`): the FL prediction then
    /// comes from the switching model, [`crate::models::switching`], on the same inputs and
    /// from the same static equilibrium; with both off the FMU gives it.
    pub switching: SwitchingOptions,
    /// An FMU of the reeving file and set to use instead of building one (its parameters
    /// and GUID are checked against the set's before anything else is done).
    pub fmu: Option<PathBuf>,
    /// The reviewing methods' settings (the peak threshold is for the total force).
    pub review: ReviewOptions,
}

/// Run the whole path with the default options but for the preprocessing and the
/// upsampling (`None` chooses the factor from the model's first natural frequency,
/// [`automatic_upsampling`]); the FL model runs on the upsampled inputs, and everything is
/// reviewed and reported on the record's own grid.
pub fn run(
    reeving_path: &Path,
    set: Option<&str>,
    source: &InputSource,
    options: &PreprocessOptions,
    upsample: Option<usize>,
) -> Result<RunResult> {
    let options = RunOptions { preprocess: options.clone(), upsample, ..RunOptions::default() };
    run_with_progress(reeving_path, set, source, &options, &|_| {})
}

/// [`run`] with every option, telling `stage` what it is doing (for a progress display).
pub fn run_with_progress(
    reeving_path: &Path,
    set: Option<&str>,
    source: &InputSource,
    run_options: &RunOptions,
    stage: &dyn Fn(&str),
) -> Result<RunResult> {
    let RunOptions { preprocess: options, upsample, switching, fmu, review: review_options } = run_options;
    let fmu = fmu.as_deref();
    switching.check()?;
    if let (Some(p), true) = (fmu, switching.on()) {
        bail!("--fmu {}: with --slack or --friction the FL prediction comes from the switching model (docs/hybrid.md), not from an FMU", p.display());
    }
    stage("reading the reeving file");
    let setup = ModelSetup::from_reeving(Reeving::load(reeving_path)?, set)?;
    let reeving = &setup.reeving;
    let set_ref = reeving.set(set)?;
    let given_fmu = match fmu {
        Some(p) => {
            stage("checking the FMU");
            Some(vessel_fmu(&setup, reeving_path, set, Some(p))?.0)
        }
        None => None,
    };
    let model = reeving.linear_model(set_ref);
    let switching_model = switching
        .on()
        .then(|| SwitchingModel::for_cables(&model, &reeving.model.cables, switching).with_context(|| reeving_path.display().to_string()))
        .transpose()?;
    let f1 = crate::analyses::timedomain::first_mode_hz(&model)?;
    let factor = match (*upsample, source) {
        // A motion record is used as it is: it was resampled when it was written.
        (None, InputSource::Motions(_)) => 1,
        (Some(_), InputSource::Motions(p)) => {
            bail!("{}: --upsample applies to logger exports; a motion record is used as it was written", p.display())
        }
        (Some(k), InputSource::Logger { .. }) => k,
        (None, InputSource::Logger { .. }) => automatic_upsampling(options.dt, f1),
    };
    stage("reading and preprocessing the record");
    let (fine, note) = source.load(&PreprocessOptions { upsample: factor, ..options.clone() })?;
    let record = fine.decimate(factor);
    let measured = measured_total(&record, reeving);
    if let Err(why) = &measured {
        // A force logged under a name that is none of the reeving's load cells: a channel
        // map to mend before the run. A load cell merely missing from the record (all
        // names right) is a record without a review.
        let cells: Vec<String> = reeving.model.cables.iter().filter(|c| c.load_cell.is_some()).map(|c| format!("load_cell_{}", c.name)).collect();
        let unknown: Vec<&str> = record.measured.iter().map(|(n, _)| n.as_str()).filter(|n| *n != "total_force" && !cells.iter().any(|c| c == n)).collect();
        if !unknown.is_empty() {
            bail!(
                "{}: {why}; measured {} is no load cell of the reeving: a load cell's channel must be named load_cell_<cable> after the reeving file's cable names ({}), or the total total_force, for the review",
                source.describe(),
                unknown.join(", "),
                cells.join(", ")
            );
        }
    }
    let mut notes: Vec<String> = note.into_iter().collect();
    let buoyancy = setup.buoyancy();
    notes.extend(buoyancy.as_ref().map(|b| b.describe()));
    let what = if switching_model.is_some() { "switching model" } else { "FMU" };
    let remedy = match (source, *upsample) {
        (InputSource::Motions(_), _) => {
            let d = PreprocessOptions::default().dt;
            format!(
                "A motion record is used as written: write it from the logger export with `hangoff preprocess --upsample {}` \
                 (at its default {d} s resampling), or run on the export itself, which is upsampled for it.",
                needed_upsampling(d, f1)
            )
        }
        (_, Some(_)) => format!("Run without --upsample, which chooses {}x here.", automatic_upsampling(options.dt, f1)),
        (_, None) => format!(
            "The automatic upsampling stops at {}x, and --dt {} s would need {}x: resample the export finer (a smaller --dt).",
            MAX_AUTOMATIC_UPSAMPLING,
            options.dt,
            needed_upsampling(options.dt, f1)
        ),
    };
    let coarse = coarse_samples_note(fine.dt, f1, what, &remedy);
    if factor > 1 {
        notes.push(format!(
            "The FL model ran on inputs upsampled {factor}x (cubic spline, before filtering and differentiation){}; results are shown every {} s.",
            if coarse.is_none() { " so that the linear interpolation between samples does not excite its first mode" } else { "" },
            record.dt
        ));
    }
    notes.extend(coarse);
    let (fl, switching_run, fl_model) = match &switching_model {
        None => {
            let (fmu, _dir, whose) = match (given_fmu, fmu) {
                (Some(f), Some(path)) => {
                    stage("running the FL model (the FMU given)");
                    (f, None, format!("the FMU {}", path.display()))
                }
                _ => {
                    stage("building the FMU and running the FL model");
                    let (f, dir) = vessel_fmu(&setup, reeving_path, set, None)?;
                    (f, dir, "the FMU built for this file and set".to_string())
                }
            };
            let described = format!("{whose} (GUID {})", fmu.model_description().guid);
            let fl = predict_fl(&fmu, &fine, record.dt)?;
            notes.extend(pushing_ropes_note(&fl, record.t0, record.dt));
            (fl, None, described)
        }
        Some(m) => {
            let what = m.options().describe();
            stage(&format!("running the switching model ({what})"));
            let progress = |done: usize, total: usize| {
                stage(&format!("running the switching model ({what}): {:.0} of {:.0} s", done as f64 * fine.dt, total as f64 * fine.dt));
            };
            let r = m.run(&fine, factor, &progress)?;
            notes.push(format!(
                "FL: the switching model ({what}; docs/hybrid.md) on the interpreted model of the reeving file, from the static \
                 equilibrium for the first inputs, instead of the linear FMU; switches located to {} s. \
                 {} switches, {} slack events.",
                m.options().event_tolerance,
                r.switches.len(),
                r.slack_events.len()
            ));
            (r.outputs.clone(), Some(r), format!("the switching model ({what})"))
        }
    };
    if fl.iter().any(|s| s.values.len() != record.len()) {
        bail!("the FMU returned a different number of samples than the record has ({})", record.len());
    }
    stage("rigid-links model and review");
    let rl = RigidLinks::from_reeving(reeving, set_ref)?;
    let rl_total = rl.total_force_series(&record.input_rows());
    match &measured {
        Err(why) => notes.push(format!("no review: {why}")),
        Ok(m) => notes.extend(implausible_measured_mean(m, fl_total_static(&fl)?)),
    }
    let trace = |v: &[f64]| Trace::new(record.t0, record.dt, v.to_vec());
    // A record too short to say anything in a review (two samples correlate perfectly)
    // still gives its prediction.
    let long_enough = crate::review::check_long_enough(record.len(), record.dt, &review_options.band).map_err(|e| e.to_string());
    if let (Ok(_), Err(why)) = (&measured, &long_enough) {
        notes.push(format!("no review: {why}"));
    }
    let review_of = |pred: &[f64]| -> std::result::Result<ReviewReport, String> {
        let m = measured.as_ref().map_err(Clone::clone)?;
        long_enough.clone()?;
        review(&trace(pred), &trace(m), review_options).map_err(|e| e.to_string())
    };
    let fl_total = fl.iter().find(|s| s.name == "total_force").context("the FMU has no total_force output")?;
    let review_fl = review_of(&fl_total.values);
    let review_rl = review_of(&rl_total);
    Ok(RunResult {
        reeving: reeving_path.to_path_buf(),
        set: set.map(str::to_string),
        input: source.describe(),
        fl_model,
        record,
        fl_record: fine,
        upsample: factor,
        notes,
        fl,
        switching: switching_run,
        buoyancy,
        rl_total,
        measured_total: measured.ok(),
        review_options: review_options.clone(),
        review_fl,
        review_rl,
    })
}
