//! `hangoff study`: one HTML report (via [`crate::report`]) answering the thesis's five
//! research questions (2.3) for one record of ship motions and measured hang-off forces,
//! with the figures that support each answer.
//!
//! The record is a logger export (with its channel map) or a motion record, read and
//! preprocessed by the pipeline of `hangoff run` ([`crate::pipeline::run`]), which also
//! gives the flexible-links prediction through the FMU and the rigid-links prediction. The
//! questions, each answered on that record ([`questions`]):
//!
//! 1. Most accurate model: the FL model through the FMU, the FL model through the exact
//!    propagator with the direct integrator ([`hangoff_linear::Integrator::Direct`], the
//!    set's own damping: the thesis's direct time integration) and with the modal
//!    integrator ([`hangoff_linear::Integrator::Modal`] on the modal-damping variant: the
//!    thesis's modal analysis), and the RL model ([`crate::models::rigid_links`]), each
//!    reviewed against the measured total force ([`crate::review`], thesis 6.2.1). The
//!    most accurate is the one with the smallest |relative difference| of the standard
//!    deviation (the thesis's main figure of merit, tables 7.13 and 7.16).
//! 2. Amplifying excitation frequency: the model's natural frequencies and frequency
//!    response ([`super::frf`]), the frequencies at which this record's motions and force
//!    carry their energy, and the dynamic amplification factor (DAF, `|H| / |H_qs|`) there.
//! 3. Influence of noise in the measurement system: [`super::uncertainty`] on the record
//!    (the errors of thesis table 5.1).
//! 4. Most influential parameter: [`super::sensitivity`] on the record.
//! 5. Governing ship motion: the standard deviation of the force each motion gives alone
//!    (FL, direct integrator) and the sensitivity to each motion.
//!
//! With a sea state (RAO table, spectrum, threshold) the report also carries the force
//! spectrum of the sea state, its uplift probability and an operability map ([`sea`]).
//!
//! Besides `index.html` and `figures.json` the report directory holds `summary.json` (every
//! number of the answers, SI units, [`StudySummary`]) and `record.csv` (the preprocessed
//! record the questions were answered on, `hangoff preprocess` format with a
//! `measured_total_force` column [N]), so that each analysis can be repeated on its own
//! (`hangoff sensitivity REEVING record.csv`, `hangoff uncertainty REEVING record.csv
//! --measured measured_total_force`).
//!
//! With `--slack` or `--friction` ([`StudyInputs::switching`]) the FL prediction of
//! question 1 is the switching model's ([`crate::models::switching`]), and the report gains
//! the slack events as `hangoff run` reports them (table, figure, `slack_events.csv`, the
//! `switching` object of `summary.json`); the other predictions and questions stay linear.

pub mod questions;
pub mod sea;

use std::path::PathBuf;

use anyhow::Context;
use serde::Serialize;

use super::sensitivity::SensitivityResult;
use super::uncertainty::UncertaintyResult;
use super::ModelSetup;
use crate::models::switching::SwitchingSummary;
use crate::pipeline::{run_with_progress, InputSource, RunOptions};
use crate::report::Report;

pub use sea::{SeaAnswer, SeaStudy};

/// What the study is run on.
#[derive(Debug, Clone)]
pub struct StudyInputs {
    pub reeving: PathBuf,
    /// Parameter set (`None`: the file's own values).
    pub set: Option<String>,
    /// The set of the modal-integrator prediction (`None`: `<set>_modal` when the file has
    /// it, else the set's own values with modal damping).
    pub modal_set: Option<String>,
    /// The record, as `hangoff run` takes it.
    pub source: InputSource,
    /// The preprocessing, the FL prediction (the linear FMU, or the switching model with
    /// `--slack`/`--friction`) and the review of question 1, as `hangoff run` has them.
    pub run: RunOptions,
    /// Fraction by which the sensitivity reduces each parameter and motion [-].
    pub fraction: f64,
    /// Start-up left out of every statistic [s].
    pub skip_s: f64,
    /// The optional sea-state part.
    pub sea: Option<SeaStudy>,
}

/// Score of one model against the measured force (question 1).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelScore {
    pub name: String,
    /// Mean and standard deviation of the prediction [N].
    pub mean: f64,
    pub std: f64,
    /// `(std - std_measured) / std_measured` [-].
    pub std_relative_difference: Option<f64>,
    /// Best normalised cross-covariance [-] and its lag [s].
    pub cross_covariance: Option<f64>,
    pub lag_s: Option<f64>,
}

/// Question 1.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AccuracyAnswer {
    /// Mean and standard deviation of the measured total force [N] (`None` without one).
    pub measured_mean: Option<f64>,
    pub measured_std: Option<f64>,
    pub models: Vec<ModelScore>,
    /// The name of the most accurate model (`None` without a measured force).
    pub best: Option<String>,
    /// The set of the modal prediction.
    pub modal_set: String,
}

/// Question 2.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrequencyAnswer {
    /// First natural frequency [Hz], its dominant DOF and damping ratio [-].
    pub first_mode_hz: f64,
    pub first_mode_dof: String,
    pub first_mode_damping_ratio: f64,
    /// Peak frequency of each motion's energy spectrum in the band [Hz] (surge, heave, pitch).
    pub motion_peak_hz: [f64; 3],
    /// Peak frequency of the force spectrum in the band [Hz] (measured, else FL direct).
    pub force_peak_hz: f64,
    /// DAF of the total force to each motion at that motion's peak frequency [-].
    pub daf_at_motion_peak: [f64; 3],
    /// Largest DAF of the total force to heave over the wave band and where [Hz], and on
    /// the frequency grid (0.01-3 Hz) and where [Hz].
    pub wave_band_daf: f64,
    pub wave_band_daf_hz: f64,
    pub peak_daf: f64,
    pub peak_daf_hz: f64,
}

/// Question 5.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MotionAnswer {
    /// Standard deviation of the FL total force with one motion alone [N] (surge, heave, pitch).
    pub std_alone: [f64; 3],
    /// Relative change of the force standard deviation when the motion is reduced by the
    /// sensitivity fraction [-] (surge, heave, pitch).
    pub sensitivity: [f64; 3],
    pub governing: String,
}

/// Every number of the answers (SI units), written as `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StudySummary {
    pub reeving: String,
    pub set: Option<String>,
    /// The record: where from, samples, interval [s], start-up left out [s].
    pub record: String,
    pub samples: usize,
    pub dt_s: f64,
    pub skip_s: f64,
    pub q1: AccuracyAnswer,
    pub q2: FrequencyAnswer,
    pub q3: UncertaintyResult,
    pub q4: SensitivityResult,
    /// The parameter ranked first.
    pub q4_most_influential: String,
    pub q5: MotionAnswer,
    pub sea: Option<SeaAnswer>,
    /// The switching model's counts and slack events (`--slack`, `--friction`; absent
    /// without them).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub switching: Option<SwitchingSummary>,
    /// The static buoyancy in the models' static forcing (absent when no part of the
    /// stinger displaces water).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub buoyancy: Option<hangoff_linear::buoyancy::BuoyancySummary>,
}

/// The report and its numbers.
#[derive(Debug, Clone)]
pub struct Study {
    pub report: Report,
    pub summary: StudySummary,
}

fn source_name(source: &InputSource) -> String {
    match source {
        InputSource::Motions(p) => format!("motion record {}", p.display()),
        InputSource::Logger { path, channels, .. } => format!("logger export {} (channels {})", path.display(), channels.display()),
    }
}

/// Run the study (module documentation); `stage` is told what is being done.
pub fn study(inputs: &StudyInputs, stage: &dyn Fn(&str)) -> anyhow::Result<Study> {
    super::positive("--fraction", inputs.fraction)?;
    inputs.run.switching.check()?;
    if !(inputs.fraction < 1.0) {
        anyhow::bail!("--fraction {}: must lie strictly between 0 and 1", inputs.fraction);
    }
    crate::analyses::check_skip(inputs.skip_s)?;
    let setup = ModelSetup::load(&inputs.reeving, inputs.set.as_deref())?;
    // The sea-state inputs are checked before the long part.
    let sea_transfer = match &inputs.sea {
        Some(s) => Some(s.transfer(&setup.model())?),
        None => None,
    };
    let run = run_with_progress(&inputs.reeving, inputs.set.as_deref(), &inputs.source, &inputs.run, stage)?;
    let mut report = Report::new(format!("Research questions: {}", setup.label()));
    report.meta("reeving file", setup.label());
    report.meta("record", source_name(&inputs.source));
    report.meta("samples", format!("{} every {} s ({:.2} h), first {} s left out of the statistics", run.record.len(), run.record.dt, run.record.len() as f64 * run.record.dt / 3600.0, inputs.skip_s));
    for n in &run.notes {
        report.note(n.clone());
    }
    stage("answering the research questions");
    let answers = questions::answer(&setup, inputs, &run, &mut report)?;
    if let Some(sw) = &run.switching {
        report.note(if sw.options.slack {
            "The FL prediction of question 1 (FL (switching)) and the slack events come from the switching model (--slack/--friction, docs/hybrid.md); FL direct, FL modal and questions 2-5 use the linear model."
        } else {
            "The FL prediction of question 1 (FL (switching)) comes from the switching model with bearing friction (--friction, docs/hybrid.md; the ropes cannot go slack without --slack); FL direct, FL modal and questions 2-5 use the linear model."
        });
        crate::pipeline::report::add_switching_section(&mut report, sw, run.record.t0, run.record.dt);
    }
    let sea = match (&inputs.sea, &sea_transfer) {
        (Some(s), Some(t)) => {
            stage("sea state: uplift and operability");
            Some(s.add_to(t, &mut report)?)
        }
        _ => None,
    };
    let summary = StudySummary {
        reeving: inputs.reeving.display().to_string(),
        set: inputs.set.clone(),
        record: source_name(&inputs.source),
        samples: run.record.len(),
        dt_s: run.record.dt,
        skip_s: inputs.skip_s,
        q4_most_influential: answers.q4.ranking.iter().find(|e| e.varied == super::sensitivity::Varied::Parameter).map_or(String::new(), |e| e.name.clone()),
        q1: answers.q1,
        q2: answers.q2,
        q3: answers.q3,
        q4: answers.q4,
        q5: answers.q5,
        sea,
        switching: run.switching.as_ref().map(|sw| sw.summary()),
        buoyancy: run.buoyancy.clone(),
    };
    report.attach("summary.json", serde_json::to_string_pretty(&summary).context("serialising the summary")?);
    if let Some(sw) = &run.switching {
        report.attach("slack_events.csv", sw.slack_events_csv());
    }
    let mut record = run.record.clone();
    if let (Some(m), None) = (&run.measured_total, run.record.measured("total_force")) {
        record.measured.push(("total_force".into(), m.clone()));
    }
    let scratch = crate::interrupt::TempDir::new().context("creating a temporary folder")?;
    let csv = scratch.path().join("record.csv");
    record.write_csv(&csv)?;
    report.attach("record.csv", std::fs::read_to_string(&csv).with_context(|| format!("reading back {}", csv.display()))?);
    Ok(Study { report, summary })
}
