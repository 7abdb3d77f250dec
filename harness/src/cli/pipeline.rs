//! The data-path commands: `preprocess`, `run`, `review`, `demo`.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};

use crate::cli::VesselArgs;
use crate::logger::{read_logger_file, ChannelMap, ReadOptions};
use crate::master::TimeTable;
use crate::models::switching::SwitchingOptions;
use crate::pipeline::report::{write_review_report, write_run_report};
use crate::report::{check_inputs_outside, check_target};
use crate::pipeline::{preprocess, run_with_progress, InputSource, PreprocessOptions, RunOptions, RunResult};
use crate::review::{review, ReviewOptions};
use crate::signal::filter::Band;
use crate::signal::resample::Interpolation;
use crate::signal::Trace;

/// Resampling and filtering options shared by `preprocess` and `run`. Each is `None` when
/// not given (its default then applies), so that a motion record, which is used as
/// written, refuses any of them given, whatever the value.
#[derive(Args, Debug, Clone)]
pub struct FilterArgs {
    /// Resampling interval [s] [default: 1].
    #[arg(long)]
    pub dt: Option<f64>,
    /// Resampling method: logger (thesis 5.2: nearest stamp within dt/2, else the previous value), linear or cubic [default: logger].
    #[arg(long)]
    pub resample: Option<String>,
    /// Upsample by this factor (cubic) before filtering and differentiating. `run` chooses it
    /// from the model's first natural frequency unless given.
    #[arg(long)]
    pub upsample: Option<usize>,
    /// Lower edge of the pass band [Hz] [default: 0.04].
    #[arg(long)]
    pub band_low: Option<f64>,
    /// Upper edge of the pass band [Hz] (clipped to Nyquist) [default: 0.2].
    #[arg(long)]
    pub band_high: Option<f64>,
}

impl FilterArgs {
    /// The preprocessing flags given: a motion record is used as it was written, so with
    /// one these would be ignored.
    fn given(&self) -> Vec<&'static str> {
        [
            ("--upsample", self.upsample.is_some()),
            ("--dt", self.dt.is_some()),
            ("--resample", self.resample.is_some()),
            ("--band-low", self.band_low.is_some()),
            ("--band-high", self.band_high.is_some()),
        ]
        .into_iter()
        .filter_map(|(flag, given)| given.then_some(flag))
        .collect()
    }

    /// Refuse the logger-export options for a motion record (instead of ignoring them).
    pub fn check_for(&self, source: &InputSource, channels: Option<&Path>, skip_malformed: bool) -> Result<()> {
        if let InputSource::Motions(path) = source {
            let mut given = self.given();
            if channels.is_some() {
                given.push("--channels");
            }
            if skip_malformed {
                given.push("--skip-malformed");
            }
            if !given.is_empty() {
                let verb = if given.len() == 1 { "applies" } else { "apply" };
                bail!("{}: a motion record is used as it was written; {} {verb} to logger exports only", path.display(), given.join(", "));
            }
        }
        Ok(())
    }

    pub fn options(&self) -> Result<PreprocessOptions> {
        let d = PreprocessOptions::default();
        let interpolation = match self.resample.as_deref() {
            None => d.interpolation,
            Some("logger") => Interpolation::Logger,
            Some("linear") => Interpolation::Linear,
            Some("cubic") => Interpolation::CubicSpline,
            Some(other) => bail!("--resample {other}: expected logger, linear or cubic"),
        };
        let dt = self.dt.unwrap_or(d.dt);
        if !(dt.is_finite() && dt > 0.0) {
            bail!("--dt {dt}: must be a positive number of seconds");
        }
        let band = Band::new(self.band_low.unwrap_or(d.band.low_hz), self.band_high.unwrap_or(d.band.high_hz));
        Ok(PreprocessOptions { dt, interpolation, upsample: self.upsample.unwrap_or(1), band, ..d })
    }
}

/// The reviewing-method options shared by `review`, `run` and `study`.
#[derive(Args, Debug, Clone)]
pub struct ReviewArgs {
    /// The peak methods (3-6) count the peaks that rise more than this above their
    /// trace's mean [kN]. The thesis's 190 kN (6.2.1) is for Audacia's total force: a
    /// single load cell carries a fortieth of it, and about 1 % of the mean keeps the
    /// thesis's proportion.
    #[arg(long, value_name = "KN", default_value_t = 190.0)]
    pub peak_threshold: f64,
}

impl ReviewArgs {
    /// The options, checked.
    pub fn options(&self) -> Result<ReviewOptions> {
        let t = self.peak_threshold;
        if !(t.is_finite() && t >= 0.0) {
            bail!("--peak-threshold {t}: must be a number of kN, 0 or more");
        }
        Ok(ReviewOptions { peak_threshold_above_mean: t * 1e3, ..ReviewOptions::default() })
    }
}

/// The switching-model options shared by `run` and `study` (docs/hybrid.md).
#[derive(Args, Debug, Clone)]
pub struct SwitchingArgs {
    /// Ropes go slack instead of pushing: the FL prediction comes from the switching model,
    /// and the report lists every slack event with the snap-load peak after it.
    #[arg(long)]
    pub slack: bool,
    /// Coulomb bearing friction with sticking (the reeving's [friction] constants).
    #[arg(long)]
    pub friction: bool,
    /// With --slack or --friction: switching instants are located to within this [s].
    #[arg(long, default_value_t = SwitchingOptions::default().event_tolerance, allow_hyphen_values = true)]
    pub event_tolerance: f64,
    /// With --slack or --friction: peak tensions are located to within this [N].
    #[arg(long, default_value_t = SwitchingOptions::default().peak_tolerance, allow_hyphen_values = true)]
    pub peak_tolerance: f64,
    /// With --slack or --friction: keep every sheave's inertia (the full switching model;
    /// slow, for small reevings and checks) instead of quasi-static sheaves.
    #[arg(long)]
    pub sheave_inertia: bool,
    /// With --friction: the chord friction mode, many times faster at roller-bearing
    /// friction: a rope slipping all over that turns goes linearly to slipping all over
    /// the other way (exact at both ends) instead of through every stick and slip
    /// (docs/hybrid.md gives its accuracy).
    #[arg(long)]
    pub friction_chord: bool,
}

impl SwitchingArgs {
    /// The options, checked (a bad tolerance is refused even with both options off).
    pub fn options(&self) -> Result<SwitchingOptions> {
        let o = SwitchingOptions {
            slack: self.slack,
            friction: self.friction,
            event_tolerance: self.event_tolerance,
            peak_tolerance: self.peak_tolerance,
            sheave_inertia: self.sheave_inertia,
            friction_chord: self.friction_chord,
            ..SwitchingOptions::default()
        };
        o.check()?;
        let d = SwitchingOptions::default();
        let given: Vec<&str> = [
            (o.event_tolerance != d.event_tolerance, "--event-tolerance"),
            (o.peak_tolerance != d.peak_tolerance, "--peak-tolerance"),
            (o.sheave_inertia, "--sheave-inertia"),
        ]
        .into_iter()
        .filter_map(|(set, flag)| set.then_some(flag))
        .collect();
        if !o.on() && !given.is_empty() {
            let (list, verb) = match given.as_slice() {
                [one] => (one.to_string(), "has"),
                [rest @ .., last] => (format!("{} and {last}", rest.join(", ")), "have"),
                [] => unreachable!("checked non-empty"),
            };
            eprintln!("note: {list} {verb} no effect without --slack or --friction");
        } else if o.on() && !o.sheave_inertia && o.peak_tolerance != d.peak_tolerance {
            // Quasi-static sheaves take the largest tension between switches exactly.
            eprintln!("note: --peak-tolerance has no effect with quasi-static sheaves (their peaks are exact); it is the peak search's of --sheave-inertia");
        }
        if o.friction_chord && !o.friction {
            eprintln!("note: --friction-chord has no effect without --friction");
        }
        Ok(o)
    }
}

#[derive(Subcommand)]
pub enum PipelineCommand {
    /// Read a logger export, resample, filter and differentiate it into the model's nine
    /// inputs plus the measured forces (a motion record CSV).
    Preprocess {
        /// The logger export (thesis appendix A format).
        logger: PathBuf,
        /// Channel map (TOML) naming surge, heave, pitch and the load cells (default:
        /// <stem>.channels.toml beside the export, as for `run`).
        #[arg(long)]
        channels: Option<PathBuf>,
        /// The motion record to write (CSV: time, the nine inputs, measured_<load cell>).
        #[arg(short, long)]
        output: PathBuf,
        /// Skip malformed lines (and say how many) instead of failing.
        #[arg(long)]
        skip_malformed: bool,
        #[command(flatten)]
        filter: FilterArgs,
    },
    /// The whole path: preprocess, FL prediction through the FMU, RL prediction, review of
    /// both against the measured load cells, report.
    Run {
        #[command(flatten)]
        vessel: VesselArgs,
        /// A logger export or a motion record (`hangoff preprocess` output).
        input: PathBuf,
        /// Channel map of a logger export (default: <stem>.channels.toml beside it).
        #[arg(long)]
        channels: Option<PathBuf>,
        /// Skip malformed lines of a logger export (the report says how many) instead of
        /// failing.
        #[arg(long)]
        skip_malformed: bool,
        /// The FMU of the reeving file and set for the FL prediction (`hangoff build-fmu`),
        /// instead of building one (which needs this source tree and cargo); its parameters
        /// must be the set's.
        #[arg(long, value_name = "FMU")]
        fmu: Option<PathBuf>,
        /// Where to write the report (index.html, summary.json, predictions.csv, and
        /// slack_events.csv with --slack or --friction): a new directory, or one holding an
        /// earlier hangoff report and nothing else, which is replaced.
        #[arg(long)]
        report: PathBuf,
        #[command(flatten)]
        filter: FilterArgs,
        #[command(flatten)]
        switching: SwitchingArgs,
        #[command(flatten)]
        review: ReviewArgs,
    },
    /// Review a predicted force trace against a measured one with the thesis's seven methods.
    Review {
        /// CSV with a `time` column [s] and the predicted force [N] (e.g. a run's
        /// predictions.csv or `hangoff simulate` output).
        #[arg(long)]
        predicted: PathBuf,
        /// CSV with a `time` column [s] and the measured force [N] (e.g. a motion record).
        #[arg(long)]
        measured: PathBuf,
        /// Column to compare (the predicted file may hold it as `fl_<column>`, as a run's
        /// predictions.csv does; the measured file as `measured_<column>`).
        #[arg(long, default_value = "total_force")]
        column: String,
        #[command(flatten)]
        review: ReviewArgs,
        /// Write an HTML + JSON report here (a new directory, or an earlier hangoff report,
        /// which is replaced); otherwise print the figures as JSON.
        #[arg(long)]
        report: Option<PathBuf>,
    },
    /// Run `hangoff run` on the bundled synthetic sample record with vessels/audacia.toml.
    Demo {
        /// Where to write the report (an earlier demo report there is replaced).
        #[arg(long, default_value = "reports/demo")]
        report: PathBuf,
    },
}

/// Run `f` with a spinner naming the stage it reports, when stderr is a terminal (long
/// records take a while).
pub(crate) fn with_spinner<T>(f: impl FnOnce(&dyn Fn(&str)) -> T) -> T {
    use std::io::IsTerminal;
    let bar = std::io::stderr().is_terminal().then(|| {
        let bar = indicatif::ProgressBar::new_spinner();
        bar.enable_steady_tick(std::time::Duration::from_millis(120));
        bar
    });
    let stage = |s: &str| {
        if let Some(b) = &bar {
            b.set_message(s.to_string());
        }
    };
    let result = f(&stage);
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    result
}

/// `run` with a spinner naming the stage.
fn run_shown(reeving: &Path, set: Option<&str>, source: &InputSource, options: &RunOptions) -> Result<RunResult> {
    with_spinner(|stage| run_with_progress(reeving, set, source, options, stage))
}

fn workspace_file(rel: &str) -> PathBuf {
    crate::package::default_workspace().join(rel)
}

/// The run's notes (also in its report) on stderr, where a warning such as an interpolation
/// error is seen without opening the report.
fn print_notes(notes: &[String]) {
    for n in notes {
        eprintln!("note: {n}");
    }
}

/// The first of `names` that is a column of the CSV time table, and it as a uniformly
/// sampled trace.
fn trace_of<'a>(table: &TimeTable, names: &'a [String], file: &Path) -> Result<(&'a str, Trace)> {
    let name = names.iter().find(|n| table.column(n).is_some()).with_context(|| {
        format!("{}: no column {} (it has: {})", file.display(), names.join(" or "), table.names().join(", "))
    })?;
    let t = table.time();
    if t.len() < 2 {
        bail!("{}: needs at least two rows", file.display());
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if let Some(i) = t.windows(2).position(|w| ((w[1] - w[0]) - dt).abs() > 1e-6 * dt) {
        bail!("{}: time is not uniformly sampled: at {} it steps by {} s, the mean interval is {dt} s; resample it first", file.display(), table.row_name(i + 1), t[i + 1] - t[i]);
    }
    // The reviewing methods compare forces in N (the peak threshold is given in kN).
    Ok((name, Trace::new(t[0], dt, table.column_in(name, "N")?.expect("found").to_vec())))
}

impl PipelineCommand {
    pub fn run(self) -> Result<()> {
        match self {
            PipelineCommand::Preprocess { logger, channels, output, skip_malformed, filter } => {
                let channels = crate::pipeline::run::channel_map_for(&logger, channels.as_deref())?;
                crate::output::distinct(&output, &[("logger export it is made from", &logger), ("channel map", &channels)])?;
                let map = ChannelMap::load(&channels)?;
                let data = read_logger_file(&logger, &map, &ReadOptions { skip_malformed, header_lines: 0 })?;
                let options = filter.options()?;
                for note in data.note().into_iter().chain(options.band_note()) {
                    eprintln!("{}: {note}", logger.display());
                }
                let record = preprocess(&data, &options).with_context(|| format!("preprocessing {}", logger.display()))?;
                record.write_csv(&output)?;
                println!("wrote {} ({} samples at {} s)", output.display(), record.len(), record.dt);
            }
            PipelineCommand::Run { vessel: VesselArgs { reeving, set }, input, channels, skip_malformed, fmu, report, filter, switching, review } => {
                let options = RunOptions {
                    preprocess: filter.options()?,
                    upsample: filter.upsample,
                    switching: switching.options()?,
                    fmu: fmu.clone(),
                    review: review.options()?,
                };
                // An earlier report there is replaced, anything else refused, before the run.
                check_target(&report, true)?;
                let mut inputs = vec![("reeving file", reeving.as_path()), ("input", input.as_path())];
                inputs.extend(channels.as_deref().map(|c| ("channel map", c)));
                inputs.extend(fmu.as_deref().map(|f| ("FMU", f)));
                check_inputs_outside(&report, &inputs)?;
                let source = InputSource::detect(&input, channels.as_deref(), skip_malformed)?;
                filter.check_for(&source, channels.as_deref(), skip_malformed)?;
                let result = run_shown(&reeving, set.as_deref(), &source, &options)?;
                let index = write_run_report(&result, &report)?;
                print_notes(&result.notes);
                println!("report: {}", index.display());
            }
            PipelineCommand::Review { predicted, measured, column, review: review_args, report } => {
                let options = review_args.options()?;
                if let Some(dir) = &report {
                    check_target(dir, true)?;
                    check_inputs_outside(dir, &[("predicted trace", predicted.as_path()), ("measured trace", measured.as_path())])?;
                }
                let p = TimeTable::read_csv(&predicted)?;
                let m = TimeTable::read_csv(&measured)?;
                // A run's predictions.csv holds the FL prediction as fl_<column>.
                let (p_names, m_names) = ([column.clone(), format!("fl_{column}")], [format!("measured_{column}"), column.clone()]);
                let (p_name, pt) = trace_of(&p, &p_names, &predicted)?;
                let (m_name, mt) = trace_of(&m, &m_names, &measured)?;
                // One file on both sides (a run's predictions.csv) must give two columns: the
                // same one twice reviews perfectly and says nothing.
                let same_file = predicted == measured || matches!((predicted.canonicalize(), measured.canonicalize()), (Ok(a), Ok(b)) if a == b);
                if same_file && p_name == m_name {
                    bail!("{}: --predicted and --measured both read its column '{p_name}'; a file holding both has the measured one as measured_{column}", predicted.display());
                }
                crate::review::check_long_enough(pt.len(), pt.dt, &options.band).with_context(|| format!("reviewing {} against {}", predicted.display(), measured.display()))?;
                let figures = review(&pt, &mt, &options).with_context(|| format!("reviewing {} ('{p_name}') against {} ('{m_name}')", predicted.display(), measured.display()))?;
                match report {
                    Some(dir) => {
                        let index = write_review_report(&figures, &pt, &mt, &column, &dir)?;
                        println!("report: {}", index.display());
                    }
                    None => println!("{}", serde_json::to_string_pretty(&figures)?),
                }
            }
            PipelineCommand::Demo { report } => {
                check_target(&report, true)?;
                let reeving = workspace_file("vessels/audacia.toml");
                let logger = workspace_file("data/logger/synthetic_audacia.csv");
                let source = InputSource::detect(&logger, None, false)?;
                eprintln!("demo: {} with {} (synthetic, see data/README.md)", logger.display(), reeving.display());
                let result = run_shown(&reeving, Some("adjusted"), &source, &RunOptions::default())?;
                let index = write_run_report(&result, &report)?;
                print_notes(&result.notes);
                println!("report: {}", index.display());
            }
        }
        Ok(())
    }
}
