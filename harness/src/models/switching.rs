//! The flexible-links model with slack ropes and Coulomb bearing friction (issue 7) over a
//! record: the one place in the harness that builds and drives the switching model
//! (`hangoff_linear::switching`: quasi-static sheaves, or every sheave's inertia with
//! `--sheave-inertia`; docs/hybrid.md). `hangoff run` and `hangoff study` use it when
//! `--slack` or `--friction` is given.
//!
//! - [`SwitchingOptions`]: what is switched on and how precisely switches and peaks are
//!   located (the FMU's `slack`, `friction`, `event_tolerance`, `peak_tolerance`,
//!   `sheave_inertia`).
//! - [`SwitchingModel`]: built from a [`LinearModel`], an [`OutputMap`] (how the contract
//!   outputs follow from the segment tensions) and the options.
//! - [`SwitchingModel::run`]: over a record whose inputs are linear between samples, from
//!   the static equilibrium for the first sample's inputs (as the FMU starts): the outputs
//!   at every `every`-th sample, every switch at its located time, and the slack events
//!   ([`SlackEvent`]) with the snap-load peak after each.
//!
//! # Slack events and the snap-load window
//! A slack event is a maximal interval during which at least one rope segment is slack:
//! it starts at the first segment's Slack switch and ends at the Taut switch after which no
//! segment is slack (the retightening instant). Its snap-load peak is the largest segment
//! tension (any segment) from the retightening instant until the first of: the next slack
//! event's start, the end of the record, and the first communication point (recorded
//! sample) at least one period of the linear model's first natural mode after
//! retightening at which the largest tension has come down from that peak. A lightly
//! damped rope's first load peak comes within a quarter to a half of that period; where the
//! first mode is overdamped the tension goes on rising with the motion for seconds, and
//! the window follows it to its first maximum rather than cutting it off. The peak is the switching model's
//! `last_peak_tension` at its `last_peak_time` (exact with quasi-static sheaves; with
//! sheave inertia a tension the model attains, the true largest within `peak_tolerance`
//! above it); where the window starts or ends inside a step, that step is repeated in
//! pieces from its saved state on a second propagator, so the window is exactly
//! [retightening, end] and nothing before the retightening counts.
//!
//! Every call of the propagator is in this module (the small `Engine` wrapper).

use std::collections::BTreeSet;

use anyhow::{anyhow, bail, Context, Result};
use hangoff_generator::model::Cable;
use hangoff_linear::hybrid::{check_tolerances, EventKind, FrictionMode, HybridOptions, Tolerance, SHORTEST_PIECE_TOLERANCES};
use hangoff_linear::switching::{SheaveModel, SwitchingPropagator, SwitchingState};
use hangoff_linear::LinearError;
use hangoff_linear::{LinearModel, OutputRow};
use nalgebra::DVector;
use serde::Serialize;

use crate::pipeline::record::MotionRecord;
use crate::pipeline::run::Series;

/// What is switched on, and the tolerances (the library's defaults unless given).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SwitchingOptions {
    /// Ropes go slack instead of pushing (`--slack`).
    pub slack: bool,
    /// Coulomb bearing friction with sticking (`--friction`).
    pub friction: bool,
    /// Switching instants are located to within this [s] (`--event-tolerance`).
    pub event_tolerance: f64,
    /// Peak tensions are located to within this [N] (`--peak-tolerance`).
    pub peak_tolerance: f64,
    /// A step with more switches than this is refused: as chattering where they come
    /// within a few time tolerances of each other, as too long otherwise.
    pub max_events_per_step: usize,
    /// The full switching model (every sheave's inertia, `--sheave-inertia`) instead of
    /// quasi-static sheaves (docs/hybrid.md).
    pub sheave_inertia: bool,
    /// With friction and quasi-static sheaves: the chord friction mode
    /// (`--friction-chord`, `FrictionMode::Chord`, docs/hybrid.md) instead of every stick
    /// and slip located exactly.
    pub friction_chord: bool,
}

impl Default for SwitchingOptions {
    /// Both off, the library's tolerances.
    fn default() -> Self {
        let d = HybridOptions::default();
        SwitchingOptions {
            slack: false,
            friction: false,
            event_tolerance: d.time_tolerance,
            peak_tolerance: d.peak_tolerance,
            max_events_per_step: d.max_events_per_step,
            sheave_inertia: false,
            friction_chord: false,
        }
    }
}

impl SwitchingOptions {
    /// Whether the switching model replaces the linear one.
    pub fn on(&self) -> bool {
        self.slack || self.friction
    }

    /// Check the tolerances (also when both options are off: a bad value is bad input);
    /// the messages name the command-line flags.
    pub fn check(&self) -> Result<()> {
        // The library's bounds and order (the FMU's `event_tolerance` has the same bounds).
        check_tolerances(self.event_tolerance, self.peak_tolerance).map_err(|(which, why)| match which {
            Tolerance::Time => anyhow!("--event-tolerance {}: {why}", hangoff_linear::Shown(self.event_tolerance)),
            Tolerance::Peak => anyhow!("--peak-tolerance {}: must be a positive number of newtons", self.peak_tolerance),
        })?;
        if self.max_events_per_step == 0 {
            bail!("the largest number of switches in one step must be at least 1");
        }
        if self.friction_chord && self.sheave_inertia {
            bail!("--friction-chord is a mode of the quasi-static sheaves; the full switching model (--sheave-inertia) follows friction exactly: give one of the two");
        }
        Ok(())
    }

    /// "slack on, friction off" and the like, for messages.
    pub fn describe(&self) -> String {
        let on = |b: bool| if b { "on" } else { "off" };
        let sheaves = if self.sheave_inertia { "sheave inertia" } else { "quasi-static sheaves" };
        let chord = if self.friction && self.friction_chord { " (chord mode)" } else { "" };
        format!("slack {}, friction {}{chord}, {sheaves}", on(self.slack), on(self.friction))
    }

    fn sheave_model(&self) -> SheaveModel {
        if self.sheave_inertia {
            SheaveModel::Full
        } else {
            SheaveModel::QuasiStatic
        }
    }

    fn hybrid(&self) -> HybridOptions {
        HybridOptions {
            slack: self.slack,
            friction: self.friction,
            time_tolerance: self.event_tolerance,
            peak_tolerance: self.peak_tolerance,
            max_events_per_step: self.max_events_per_step,
            friction_mode: if self.friction_chord { FrictionMode::Chord } else { FrictionMode::Exact },
            ..HybridOptions::default()
        }
    }
}

/// Each contract output of the model (`LinearModel::outputs`, in order) as a combination
/// `sum coef * T_segment` of the effective segment tensions (a slack segment carries 0).
#[derive(Debug, Clone, PartialEq)]
pub struct OutputMap {
    rows: Vec<(String, Vec<(usize, f64)>)>,
}

impl OutputMap {
    /// The map of a reeving's model: `load_cell_<cable>` is the tension of the cable's
    /// load-cell segment (`segment_<cable>_<index>`), `total_force` the sum over the load
    /// cells of the cable's block-to-block parts times it (thesis eq. 7.68).
    pub fn from_cables(model: &LinearModel, cables: &[Cable]) -> Result<Self> {
        let mut cells: Vec<(String, usize, f64)> = Vec::new();
        for c in cables {
            let Some(j) = c.load_cell_segment() else { continue };
            let name = format!("segment_{}_{}", c.name, j + 1);
            let seg = model.segments.iter().position(|s| s.name == name).with_context(|| format!("the model has no segment {name} (the load cell of cable {})", c.name))?;
            cells.push((format!("load_cell_{}", c.name), seg, c.parts() as f64));
        }
        let rows = model
            .outputs
            .iter()
            .map(|r| {
                if r.name == "total_force" {
                    Ok((r.name.clone(), cells.iter().map(|(_, s, p)| (*s, *p)).collect()))
                } else if let Some((_, s, _)) = cells.iter().find(|(n, _, _)| *n == r.name) {
                    Ok((r.name.clone(), vec![(*s, 1.0)]))
                } else {
                    bail!("output {}: neither a load cell of the reeving nor total_force", r.name)
                }
            })
            .collect::<Result<Vec<_>>>()?;
        Self::new(model, rows)
    }

    /// A map given row by row; checked against the model: one entry per output row, same
    /// names and order, and each combination of segment rows equal to the output row's
    /// coefficients (to 1e-9 of their size).
    pub fn new(model: &LinearModel, rows: Vec<(String, Vec<(usize, f64)>)>) -> Result<Self> {
        if rows.len() != model.outputs.len() {
            bail!("{} output combinations for {} outputs", rows.len(), model.outputs.len());
        }
        for ((name, parts), out) in rows.iter().zip(&model.outputs) {
            if *name != out.name {
                bail!("output combination {name} where the model has output {}", out.name);
            }
            let mut sum = OutputRow::zeros(name.clone(), model.n_dof());
            for &(s, c) in parts {
                let seg = model.segments.get(s).with_context(|| format!("output {name}: segment {s} does not exist"))?;
                sum.q.axpy(c, &seg.q, 1.0);
                sum.qd.axpy(c, &seg.qd, 1.0);
                sum.u.axpy(c, &seg.u, 1.0);
            }
            let size = out.q.amax().max(out.qd.amax()).max(out.u.amax()).max(f64::MIN_POSITIVE);
            let off = (&sum.q - &out.q).amax().max((&sum.qd - &out.qd).amax()).max((&sum.u - &out.u).amax());
            if off > 1e-9 * size {
                bail!("output {name} is not the combination {parts:?} of segment tensions (coefficients differ by {off:e} of {size:e})");
            }
        }
        Ok(OutputMap { rows })
    }
}

/// One switch of the run, at its located time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Switch {
    /// Record time [s].
    pub time: f64,
    pub kind: SwitchKind,
}

/// What switched (segment and bearing indices as in the model).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SwitchKind {
    Slack { segment: usize },
    Taut { segment: usize },
    Stick { bearing: usize },
    Slip { bearing: usize, direction: i8 },
}

/// A maximal interval with at least one slack segment (module documentation).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SlackEvent {
    /// First segment slack [s, record time].
    pub start_s: f64,
    /// Retightening instant [s]: no segment slack any more; `None` when the record ends
    /// with segments still slack.
    pub end_s: Option<f64>,
    /// `end_s - start_s` [s] (to the end of the record when it does not end).
    pub duration_s: f64,
    /// Every segment slack at some time during the event (names).
    pub segments: Vec<String>,
    /// The load cells among them (`load_cell_<cable>` of a cable whose load-cell segment
    /// went slack).
    pub load_cells: Vec<String>,
    /// The largest number of segments slack at once.
    pub max_slack: usize,
    /// Every segment slack at once: nothing holds the stinger, which falls freely.
    pub all_slack: bool,
    /// Snap-load peak: the largest segment tension [N] in the window after retightening,
    /// and the segment; `None` when the event does not end.
    pub snap_peak_n: Option<f64>,
    pub snap_peak_segment: Option<String>,
    /// When the snap-load peak was reached [s, record time] (exact with quasi-static
    /// sheaves; with sheave inertia where the peak search found it).
    pub snap_peak_time_s: Option<f64>,
    /// End of the snap-load window [s].
    pub window_end_s: Option<f64>,
}

/// What a run of the switching model gives.
#[derive(Debug, Clone)]
pub struct SwitchingRun {
    pub options: SwitchingOptions,
    /// Outputs at the recorded samples, named as the FMU's: the contract outputs, `phi`,
    /// `min_tension`, `peak_tension` (largest segment tension since the previous recorded
    /// sample), `slack_segments`, `any_slack`.
    pub outputs: Vec<Series>,
    /// Every switch in time order.
    pub switches: Vec<Switch>,
    pub slack_events: Vec<SlackEvent>,
    /// Shortest length of the snap-load window [s] (one period of the first natural mode).
    pub snap_window_s: f64,
    pub segment_names: Vec<String>,
    /// Start and end of the record [s].
    pub t_start: f64,
    pub t_end: f64,
    /// The bearings' Coulomb friction coefficient [-] and bore diameter [m] the run used
    /// (the reeving's `[friction]` constants; in effect only with friction on).
    pub friction_coefficient: f64,
    pub bore_diameter_m: f64,
}

impl SwitchingRun {
    pub fn output(&self, name: &str) -> Option<&[f64]> {
        self.outputs.iter().find(|s| s.name == name).map(|s| s.values.as_slice())
    }

    /// Total time with some segment slack [s].
    pub fn total_slack_time(&self) -> f64 {
        // From +0: an empty f64 sum is -0, which summary.json printed as "-0.0".
        self.slack_events.iter().fold(0.0, |total, e| total + e.duration_s)
    }

    /// The event with the largest snap-load peak.
    pub fn largest_snap(&self) -> Option<&SlackEvent> {
        self.slack_events.iter().filter(|e| e.snap_peak_n.is_some()).max_by(|a, b| a.snap_peak_n.unwrap().total_cmp(&b.snap_peak_n.unwrap()))
    }

    /// (stick, slip) switches of the bearings.
    pub fn bearing_switches(&self) -> (usize, usize) {
        let stick = self.switches.iter().filter(|s| matches!(s.kind, SwitchKind::Stick { .. })).count();
        let slip = self.switches.iter().filter(|s| matches!(s.kind, SwitchKind::Slip { .. })).count();
        (stick, slip)
    }

    /// The slack-event table as CSV (`slack_events.csv`, columns in docs/pipeline.md).
    pub fn slack_events_csv(&self) -> String {
        let mut s = String::from("start_s,end_s,duration_s,segments,load_cells,max_slack_at_once,all_slack,snap_peak_n,snap_peak_segment,snap_peak_time_s,window_end_s\n");
        let opt = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x}"));
        for e in &self.slack_events {
            s.push_str(&format!(
                "{},{},{},{},{},{},{},{},{},{},{}\n",
                e.start_s,
                opt(e.end_s),
                e.duration_s,
                e.segments.join(";"),
                e.load_cells.join(";"),
                e.max_slack,
                e.all_slack,
                opt(e.snap_peak_n),
                e.snap_peak_segment.as_deref().unwrap_or(""),
                opt(e.snap_peak_time_s),
                opt(e.window_end_s)
            ));
        }
        s
    }
}

/// The switching model of one linear model, ready to run records.
#[derive(Debug, Clone)]
pub struct SwitchingModel {
    linear: LinearModel,
    /// The propagator as built (never stepped): every run starts from a copy of it.
    fresh: SwitchingPropagator,
    options: SwitchingOptions,
    outputs: OutputMap,
    load_cell_of: Vec<Option<String>>,
    snap_window_s: f64,
}

impl SwitchingModel {
    pub fn new(model: &LinearModel, outputs: OutputMap, options: &SwitchingOptions) -> Result<Self> {
        options.check()?;
        if !options.on() {
            bail!("the switching model needs --slack or --friction");
        }
        // Built once, here, so that a reeving the model cannot take is refused before any run.
        let fresh = SwitchingPropagator::new(model, options.hybrid(), options.sheave_model()).map_err(|e| anyhow::anyhow!("cannot build the switching model ({}): {e}", options.describe()))?;
        let f1 = crate::analyses::timedomain::first_mode_hz(model).context("the natural modes (for the snap-load window)")?;
        let load_cell_of = (0..model.segments.len())
            .map(|j| outputs.rows.iter().find(|(n, p)| n.starts_with("load_cell_") && p.len() == 1 && p[0].0 == j).map(|(n, _)| n.clone()))
            .collect();
        Ok(SwitchingModel { linear: model.clone(), fresh, options: options.clone(), outputs, load_cell_of, snap_window_s: 1.0 / f1 })
    }

    /// The model of a reeving (outputs mapped by [`OutputMap::from_cables`]).
    pub fn for_cables(model: &LinearModel, cables: &[Cable], options: &SwitchingOptions) -> Result<Self> {
        Self::new(model, OutputMap::from_cables(model, cables)?, options)
    }

    pub fn options(&self) -> &SwitchingOptions {
        &self.options
    }

    /// Shortest length of the snap-load window [s] (one period of the first mode).
    pub fn snap_window_s(&self) -> f64 {
        self.snap_window_s
    }

    fn propagator(&self) -> Engine {
        Engine::new(self.fresh.clone())
    }

    /// Run over `record` (inputs linear between its samples, one propagator step per
    /// sample interval) from the static equilibrium for its first inputs, recording every
    /// `every`-th sample (0, every, 2 every, ...: the samples `MotionRecord::decimate`
    /// keeps). `progress(done, total)` is told the steps done now and then.
    pub fn run(&self, record: &MotionRecord, every: usize, progress: &dyn Fn(usize, usize)) -> Result<SwitchingRun> {
        let n = record.len();
        if n < 2 {
            bail!("the switching model needs a record of at least two samples");
        }
        let every = every.max(1);
        let h = record.dt;
        if !(h.is_finite() && h > 0.0) {
            bail!("the record's step {h} s is not a positive number of seconds");
        }
        if self.options.event_tolerance >= h {
            bail!("--event-tolerance {} s: must be smaller than the step of the FL inputs ({h} s)", self.options.event_tolerance);
        }
        let what = self.options.describe();
        let u_first = record.input_row(0);
        let q0 = hangoff_linear::static_equilibrium(&self.linear, &DVector::from_row_slice(&u_first)).map_err(|e| anyhow::anyhow!("no static equilibrium for the first sample's inputs: {e}"))?;
        let mut prop = self.propagator();
        prop.start(&q0, &u_first).map_err(|e| anyhow::anyhow!("the switching model ({what}) cannot start at t = {} s: {e}", record.t0))?;
        let mut probe: Option<Engine> = None;

        let n_seg = self.linear.segments.len();
        let t_end = record.t0 + (n - 1) as f64 * h;
        let mut rec = Recorder::new(self, (n - 1) / every + 1);
        let mut peak_since = max_of(&prop.tensions(&u_first), record.t0);
        rec.push(self, &prop, &u_first, peak_since.tension, record.t0)?;
        peak_since = Peak::NONE;

        let mut tracker = SlackTracker::new(prop.slack().to_vec(), record.t0);
        let mut switches = Vec::new();
        let report_every = (n / 100).max(1);
        for i in 0..n - 1 {
            let t = record.t0 + i as f64 * h;
            let u0 = record.input_row(i);
            let u1 = record.input_row(i + 1);
            let du: [f64; 9] = std::array::from_fn(|c| (u1[c] - u0[c]) / h);
            let saved = prop.save();
            prop.step(&saved, &u0, &du, h).map_err(|e| anyhow::anyhow!("the switching model ({what}) failed in the step from t = {t} s to {} s: {e}", t + h))?;
            for &(time, kind) in prop.switches() {
                let at = t + time;
                switches.push(Switch { time: at, kind });
                tracker.switch(kind, at, at + self.snap_window_s, t_end);
            }
            let end_tension = max_of(&prop.tensions(&u1), t + h);
            let step_peak = prop.peak(t).max(end_tension);
            peak_since = peak_since.max(step_peak);

            // The snap-load windows over this step: whole steps from this run, partial
            // ones from the step repeated in pieces.
            let mut cuts: Vec<f64> = Vec::new();
            for w in tracker.windows.iter_mut() {
                let (a, b) = ((w.from - t).max(0.0), (w.to - t).min(h));
                if b <= a {
                    continue;
                }
                if a == 0.0 && b == h {
                    w.peak = w.peak.max(step_peak);
                } else {
                    cuts.extend([a, b]);
                }
            }
            if !cuts.is_empty() {
                // Pieces [0, c1], [c1, c2], ... up to the last end of a partial window.
                cuts.retain(|&c| c > 0.0);
                cuts.sort_by(f64::total_cmp);
                cuts.dedup();
                let p = match probe.as_mut() {
                    Some(p) => p,
                    None => probe.insert(self.propagator()),
                };
                p.restore(&saved, &u0).map_err(|e| anyhow::anyhow!("repeating the step from t = {t} s: {e}"))?;
                let mut s0 = 0.0;
                for &s1 in &cuts {
                    let us: [f64; 9] = std::array::from_fn(|c| u0[c] + s0 * du[c]);
                    let ue: [f64; 9] = std::array::from_fn(|c| u0[c] + s1 * du[c]);
                    let before = p.save();
                    p.step(&before, &us, &du, s1 - s0)
                        .map_err(|e| anyhow::anyhow!("the switching model ({what}) failed repeating the step from t = {} s to {} s for a snap-load peak: {e}", t + s0, t + s1))?;
                    let piece = p.peak(t + s0).max(max_of(&p.tensions(&ue), t + s1));
                    let (pa, pb) = (s0, s1);
                    for w in tracker.windows.iter_mut() {
                        let (a, b) = ((w.from - t).max(0.0), (w.to - t).min(h));
                        let partial = b > a && !(a == 0.0 && b == h);
                        if partial && a <= pa && pb <= b {
                            w.peak = w.peak.max(piece);
                        }
                    }
                    s0 = s1;
                }
            }
            tracker.come_down(t, t + h, end_tension.tension);
            tracker.close_windows(t + h, i + 2 == n);

            if (i + 1) % every == 0 {
                rec.push(self, &prop, &u1, peak_since.tension, t + h)?;
                peak_since = Peak::NONE;
            }
            if (i + 1) % report_every == 0 {
                progress(i + 1, n - 1);
            }
        }
        let slack_events = tracker.finish(t_end, n_seg, |j| self.segment_name(j), |j| self.load_cell_of[j].clone());
        Ok(SwitchingRun {
            options: self.options.clone(),
            outputs: rec.series,
            switches,
            slack_events,
            snap_window_s: self.snap_window_s,
            segment_names: (0..n_seg).map(|j| self.segment_name(j)).collect(),
            t_start: record.t0,
            t_end,
            friction_coefficient: self.linear.friction_coefficient,
            bore_diameter_m: self.linear.bore_diameter,
        })
    }

    fn segment_name(&self, j: usize) -> String {
        self.linear.segments.get(j).map_or_else(|| format!("segment {j}"), |s| s.name.clone())
    }
}

/// The propagator (either sheave model), behind the few calls this module makes of it.
///
/// A step the propagator refuses as too long to walk ([`LinearError::StepTooLong`]: more
/// switches than `max_events_per_step` spread over it, more search work than it allows, or
/// a stretch of more half-periods than it walks) is done again from its saved state in two
/// halves, each of them split again if it is refused too, down to pieces of
/// [`SHORTEST_PIECE_TOLERANCES`] time tolerances and at most [`MAX_REFUSED_PIECES`]
/// refusals a step. The propagator is exact between switches and locates each one to the
/// tolerance whatever the step, so the pieces reach what one step would have (the library's
/// tests: 1 s and 0.1 s steps give the same switches to 1e-6 s); the FMU leaves that to its
/// master instead (a discard). The switches and the largest tension of the pieces are
/// gathered as those of the one step.
struct Engine {
    prop: SwitchingPropagator,
    time_tolerance: f64,
    /// The last step's switches: (time from its start [s], what).
    switches: Vec<(f64, SwitchKind)>,
    /// The last step's largest segment tension, its time from the step's start [s].
    peak: Peak,
    /// The pieces of the last step refused as too long, and the shortest one [s].
    refused: usize,
    shortest_piece: f64,
    /// The piece [s from the step's start] that failed, for the message.
    failed: Option<(f64, f64)>,
}

/// At most this many refusals in one step. A refusal for search work costs the whole
/// work bound of a step (some seconds with `--sheave-inertia`), so the halving of one step
/// takes at most some minutes before the run is given up; a refusal for too many switches
/// costs milliseconds.
const MAX_REFUSED_PIECES: usize = 32;

/// A state of the [`Engine`] saved to repeat a step from.
struct Saved(SwitchingState);

impl Engine {
    fn new(prop: SwitchingPropagator) -> Self {
        let time_tolerance = prop.options().time_tolerance;
        Engine { prop, time_tolerance, switches: Vec::new(), peak: Peak::NONE, refused: 0, shortest_piece: f64::NAN, failed: None }
    }

    /// At static equilibrium `q` (velocities zero) for the inputs `u`.
    fn start(&mut self, q: &DVector<f64>, u: &[f64; 9]) -> Result<(), LinearError> {
        self.prop.set_state(q, &DVector::zeros(q.len()), u)
    }

    /// Advance by `h` [s] with the inputs `u0 + s du` from the state `before` (which is
    /// the engine's state now), in pieces where one step is refused as too long. A failure
    /// in a piece names the piece, whose start the propagator's times are counted from.
    fn step(&mut self, before: &Saved, u0: &[f64; 9], du: &[f64; 9], h: f64) -> Result<()> {
        self.switches.clear();
        self.peak = Peak::NONE;
        (self.refused, self.shortest_piece, self.failed) = (0, h, None);
        self.piece(before, u0, du, 0.0, h).map_err(|e| {
            let Some((a, b)) = self.failed.filter(|&(a, b)| a > 0.0 || b < h) else { return anyhow!("{e}") };
            let shown = |v: f64| hangoff_linear::Shown(v);
            let why = if self.refused >= MAX_REFUSED_PIECES {
                format!("after {MAX_REFUSED_PIECES} pieces refused as too long, the most one step may take")
            } else {
                format!("the shortest the time tolerance of {} s allows ({SHORTEST_PIECE_TOLERANCES} tolerances)", shown(self.time_tolerance))
            };
            // The library's advice to take shorter steps has been followed already.
            let e = e.to_string();
            let e = e.strip_suffix("; take shorter steps").unwrap_or(&e);
            anyhow!("{e} (in the piece from {} s to {} s into the step, whose start these times count from: the step was done again in halves down to pieces of {} s, {why})", shown(a), shown(b), shown(self.shortest_piece))
        })
    }

    /// The part `[a, b]` [s] of the step whose inputs are `u0 + s du`, from the state
    /// `before` at `a`.
    fn piece(&mut self, before: &Saved, u0: &[f64; 9], du: &[f64; 9], a: f64, b: f64) -> Result<(), LinearError> {
        let ua: [f64; 9] = std::array::from_fn(|c| u0[c] + a * du[c]);
        match self.prop.step(&ua, du, b - a) {
            Ok(()) => {
                self.switches.extend(self.prop.last_events().iter().map(|e| (a + e.time, switch_kind(e.kind))));
                let (tension, segment) = self.prop.last_peak_tension();
                self.peak = self.peak.max(Peak { tension, segment, time: a + self.prop.last_peak_time() });
                Ok(())
            }
            Err(LinearError::StepTooLong(_)) if (b - a) / 2.0 >= SHORTEST_PIECE_TOLERANCES * self.time_tolerance && self.refused < MAX_REFUSED_PIECES => {
                self.refused += 1;
                self.prop.restore_state(&before.0, &ua)?;
                let mid = a + (b - a) / 2.0;
                self.shortest_piece = self.shortest_piece.min(mid - a);
                self.piece(before, u0, du, a, mid)?;
                let at_mid = self.save();
                self.piece(&at_mid, u0, du, mid, b)
            }
            Err(e) => {
                self.failed.get_or_insert((a, b));
                Err(e)
            }
        }
    }

    /// The switches of the last step: (time from the step's start [s], what).
    fn switches(&self) -> &[(f64, SwitchKind)] {
        &self.switches
    }

    /// The largest segment tension during the last step, which started at `t0` [s].
    fn peak(&self, t0: f64) -> Peak {
        Peak { time: t0 + self.peak.time, ..self.peak }
    }

    /// Every segment's tension [N] now (0 when slack).
    fn tensions(&self, u: &[f64; 9]) -> Vec<f64> {
        self.prop.tensions(u)
    }

    /// Which segments are slack now.
    fn slack(&self) -> Vec<bool> {
        self.prop.slack_segments()
    }

    /// The stinger's rotation [rad] now.
    fn phi(&self) -> f64 {
        self.prop.phi()
    }

    fn save(&self) -> Saved {
        Saved(self.prop.state())
    }

    /// Back to a saved state (the inputs `u` at its time).
    fn restore(&mut self, s: &Saved, u: &[f64; 9]) -> Result<(), LinearError> {
        self.prop.restore_state(&s.0, u)
    }
}

/// The harness's name for a switch of the library's.
fn switch_kind(kind: EventKind) -> SwitchKind {
    match kind {
        EventKind::Slack(j) => SwitchKind::Slack { segment: j },
        EventKind::Taut(j) => SwitchKind::Taut { segment: j },
        EventKind::Stick(b) => SwitchKind::Stick { bearing: b },
        EventKind::Slip(b, d) => SwitchKind::Slip { bearing: b, direction: d },
    }
}

/// A largest segment tension [N], its segment and when [s, record time].
#[derive(Debug, Clone, Copy)]
struct Peak {
    tension: f64,
    segment: usize,
    time: f64,
}

impl Peak {
    /// Below every tension.
    const NONE: Peak = Peak { tension: f64::NEG_INFINITY, segment: 0, time: f64::NAN };

    /// The larger (the earlier of equal ones: `self` comes first).
    fn max(self, other: Peak) -> Peak {
        if other.tension > self.tension {
            other
        } else {
            self
        }
    }
}

/// The largest of the tensions `t` [N] at `time` [s].
fn max_of(t: &[f64], time: f64) -> Peak {
    t.iter().enumerate().fold(Peak::NONE, |b, (j, &v)| if v > b.tension { Peak { tension: v, segment: j, time } } else { b })
}

/// The output columns being filled.
struct Recorder {
    series: Vec<Series>,
}

impl Recorder {
    fn new(m: &SwitchingModel, capacity: usize) -> Self {
        let mut names: Vec<String> = m.outputs.rows.iter().map(|(n, _)| n.clone()).collect();
        names.extend(["phi", "min_tension", "peak_tension", "slack_segments", "any_slack"].map(String::from));
        Recorder { series: names.into_iter().map(|name| Series { name, values: Vec::with_capacity(capacity) }).collect() }
    }

    fn push(&mut self, m: &SwitchingModel, p: &Engine, u: &[f64; 9], peak: f64, t: f64) -> Result<()> {
        let tensions = p.tensions(u);
        let n_slack = p.slack().iter().filter(|&&s| s).count();
        let mut values: Vec<f64> = m.outputs.rows.iter().map(|(_, parts)| parts.iter().map(|&(s, c)| c * tensions[s]).sum()).collect();
        values.push(p.phi());
        values.push(tensions.iter().copied().fold(f64::INFINITY, f64::min));
        values.push(peak);
        values.push(n_slack as f64);
        values.push(if n_slack > 0 { 1.0 } else { 0.0 });
        if let Some(k) = values.iter().position(|v| !v.is_finite()) {
            bail!("the switching model ({}) gave a non-finite {} at t = {t} s", m.options.describe(), self.series[k].name);
        }
        for (s, v) in self.series.iter_mut().zip(values) {
            s.values.push(v);
        }
        Ok(())
    }
}

/// A snap-load window being followed.
struct Window {
    event: usize,
    from: f64,
    /// Where it ends: the record's end or the next event's start until it closes earlier.
    to: f64,
    /// It may close at a communication point from here on [s] (one period of the first
    /// mode after `from`).
    shortest_to: f64,
    peak: Peak,
}

/// Slack events as the switches come.
struct SlackTracker {
    slack: Vec<bool>,
    open: Option<Open>,
    done: Vec<(Open, f64)>,
    windows: Vec<Window>,
    /// (event, peak, window end) of closed windows.
    peaks: Vec<(usize, Peak, f64)>,
}

struct Open {
    start: f64,
    segments: BTreeSet<usize>,
    max_slack: usize,
}

impl SlackTracker {
    fn new(slack: Vec<bool>, t0: f64) -> Self {
        let n = slack.iter().filter(|&&s| s).count();
        let open = (n > 0).then(|| Open { start: t0, segments: slack.iter().enumerate().filter(|(_, &s)| s).map(|(j, _)| j).collect(), max_slack: n });
        SlackTracker { slack, open, done: Vec::new(), windows: Vec::new(), peaks: Vec::new() }
    }

    /// A switch at `at`; a window opened here may close from `shortest_to` on and ends by
    /// `t_end`.
    fn switch(&mut self, kind: SwitchKind, at: f64, shortest_to: f64, t_end: f64) {
        match kind {
            SwitchKind::Slack { segment } => {
                self.slack[segment] = true;
                let n = self.slack.iter().filter(|&&s| s).count();
                let open = self.open.get_or_insert_with(|| Open { start: at, segments: BTreeSet::new(), max_slack: 0 });
                open.segments.insert(segment);
                open.max_slack = open.max_slack.max(n);
                // A new slack event ends the snap-load windows of the earlier ones.
                for w in &mut self.windows {
                    w.to = w.to.min(at);
                }
            }
            SwitchKind::Taut { segment } => {
                self.slack[segment] = false;
                if self.slack.iter().all(|&s| !s) {
                    if let Some(open) = self.open.take() {
                        self.done.push((open, at));
                        self.windows.push(Window { event: self.done.len() - 1, from: at, to: t_end.max(at), shortest_to, peak: Peak::NONE });
                    }
                }
            }
            SwitchKind::Stick { .. } | SwitchKind::Slip { .. } => {}
        }
    }

    /// At the communication point `t`, the end of a step from `start`, where the largest
    /// tension is `now` [N]: a window past its shortest length whose tension has come down
    /// from its peak ends here. A tension still rising has its peak at the step's end, which
    /// the model evaluates along its own path (a pitch of `u0 + h du`, not `u1`): equal to
    /// `now` but for rounding, so "down" means down by more than 1e-9 of the peak. Only a
    /// window open over the whole step is judged; one opened inside it has its peak from
    /// the step repeated in pieces, and is judged at the next point.
    fn come_down(&mut self, start: f64, t: f64, now: f64) {
        for w in &mut self.windows {
            if w.from <= start && t >= w.shortest_to && now < w.peak.tension - 1e-9 * w.peak.tension.abs() {
                w.to = w.to.min(t);
            }
        }
    }

    /// Windows ending by `t` (all of them at the record's end) are finished.
    fn close_windows(&mut self, t: f64, at_end: bool) {
        let mut i = 0;
        while i < self.windows.len() {
            let w = &self.windows[i];
            if w.to <= t || at_end {
                let w = self.windows.swap_remove(i);
                self.peaks.push((w.event, w.peak, w.to));
            } else {
                i += 1;
            }
        }
    }

    fn finish(mut self, t_end: f64, n_seg: usize, name: impl Fn(usize) -> String, load_cell: impl Fn(usize) -> Option<String>) -> Vec<SlackEvent> {
        self.close_windows(t_end, true);
        let event = |open: &Open, end: Option<f64>| SlackEvent {
            start_s: open.start,
            end_s: end,
            duration_s: end.unwrap_or(t_end) - open.start,
            segments: open.segments.iter().map(|&j| name(j)).collect(),
            load_cells: open.segments.iter().filter_map(|&j| load_cell(j)).collect(),
            max_slack: open.max_slack,
            all_slack: open.max_slack == n_seg,
            snap_peak_n: None,
            snap_peak_segment: None,
            snap_peak_time_s: None,
            window_end_s: None,
        };
        let mut events: Vec<SlackEvent> = self.done.iter().map(|(o, end)| event(o, Some(*end))).collect();
        for (k, peak, to) in self.peaks {
            if peak.tension.is_finite() {
                events[k].snap_peak_n = Some(peak.tension);
                events[k].snap_peak_segment = Some(name(peak.segment));
                events[k].snap_peak_time_s = Some(peak.time);
            }
            events[k].window_end_s = Some(to);
        }
        if let Some(open) = &self.open {
            events.push(event(open, None));
        }
        events
    }
}

/// The numbers of a [`SwitchingRun`] for `summary.json` (SI units).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SwitchingSummary {
    pub slack: bool,
    pub friction: bool,
    /// With friction on: the bearings' friction coefficient [-] and bore diameter [m].
    pub friction_coefficient: Option<f64>,
    pub bore_diameter_m: Option<f64>,
    pub event_tolerance_s: f64,
    pub peak_tolerance_n: f64,
    pub max_events_per_step: usize,
    /// Shortest length of the snap-load window [s] and how the window is bounded.
    pub snap_window_s: f64,
    pub snap_window: String,
    /// Every switch, and the bearings' stick and slip switches among them.
    pub switches: usize,
    pub stick_switches: usize,
    pub slip_switches: usize,
    pub slack_events: usize,
    /// Events with every segment slack at once (free fall of the stinger).
    pub free_fall_events: usize,
    /// The record ends with a segment slack (its event has no end and no snap peak).
    pub slack_at_end: bool,
    pub total_slack_time_s: f64,
    pub largest_snap_peak_n: Option<f64>,
    /// Start [s] of the event the largest snap peak followed.
    pub largest_snap_peak_event_start_s: Option<f64>,
    /// The full switching model (every sheave's inertia) rather than quasi-static sheaves.
    pub sheave_inertia: bool,
    /// How friction was followed: "exact" or "chord" (`--friction-chord`); None with
    /// friction off.
    pub friction_mode: Option<String>,
    pub events: Vec<SlackEvent>,
}

/// How the snap-load window is bounded (module documentation), for reports.
pub const SNAP_WINDOW: &str = "from the retightening instant until the first recorded sample, at least one period of the first natural mode later, at which the tension has come down from its peak; at most until the next slack event starts or the record ends";

impl SwitchingRun {
    pub fn summary(&self) -> SwitchingSummary {
        let (stick, slip) = self.bearing_switches();
        let largest = self.largest_snap();
        SwitchingSummary {
            slack: self.options.slack,
            friction: self.options.friction,
            friction_coefficient: self.options.friction.then_some(self.friction_coefficient),
            bore_diameter_m: self.options.friction.then_some(self.bore_diameter_m),
            event_tolerance_s: self.options.event_tolerance,
            peak_tolerance_n: self.options.peak_tolerance,
            max_events_per_step: self.options.max_events_per_step,
            snap_window_s: self.snap_window_s,
            snap_window: SNAP_WINDOW.to_string(),
            switches: self.switches.len(),
            stick_switches: stick,
            slip_switches: slip,
            slack_events: self.slack_events.len(),
            free_fall_events: self.slack_events.iter().filter(|e| e.all_slack).count(),
            slack_at_end: self.slack_events.last().is_some_and(|e| e.end_s.is_none()),
            total_slack_time_s: self.total_slack_time(),
            largest_snap_peak_n: largest.and_then(|e| e.snap_peak_n),
            largest_snap_peak_event_start_s: largest.map(|e| e.start_s),
            sheave_inertia: self.options.sheave_inertia,
            friction_mode: self.options.friction.then(|| if self.options.friction_chord { "chord" } else { "exact" }.to_string()),
            events: self.slack_events.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A step done in halves reports its switches and its largest tension at the step's
    /// times, as one step with no limit does: the mass on a rope whose top moves down at
    /// 0.5 m/s from static equilibrium (harness/tests/switching_model.rs) goes slack, taut
    /// and slack again in half a second, its largest tension at 0.17 s, in the fourth of
    /// the pieces the halving makes with one switch allowed.
    #[test]
    fn a_step_done_in_halves_reports_its_switches_and_peak_at_the_steps_times() {
        let model = hangoff_linear::synthetic::hanging_mass(1000.0, 1.0e6, 1e-7);
        let engine = |max_events_per_step| {
            let o = SwitchingOptions { slack: true, sheave_inertia: true, max_events_per_step, event_tolerance: 1e-7, peak_tolerance: 1.0, ..Default::default() };
            Engine::new(SwitchingPropagator::new(&model, o.hybrid(), o.sheave_model()).unwrap())
        };
        let (mut u0, mut du) = ([0.0; 9], [0.0; 9]);
        (u0[4], du[1]) = (-0.5, -0.5);
        let q0 = hangoff_linear::static_equilibrium(&model, &DVector::from_row_slice(&u0)).unwrap();
        let run = |e: &mut Engine| {
            e.start(&q0, &u0).unwrap();
            let before = e.save();
            e.step(&before, &u0, &du, 0.5).unwrap();
        };
        let (mut split, mut whole) = (engine(1), engine(10_000));
        run(&mut split);
        run(&mut whole);
        assert!(split.refused >= 3 && whole.refused == 0, "{} {}", split.refused, whole.refused);
        assert!(whole.switches().len() >= 3, "{:?}", whole.switches());
        assert_eq!(split.switches().len(), whole.switches().len());
        for (a, b) in split.switches().iter().zip(whole.switches()) {
            assert!(a.1 == b.1 && (a.0 - b.0).abs() < 3e-7, "{a:?} vs {b:?}");
        }
        let (ps, pw) = (split.peak(10.0), whole.peak(10.0));
        assert!((ps.tension - pw.tension).abs() < 2.0 && ps.segment == pw.segment, "{ps:?} vs {pw:?}");
        // Within the 0.35 ms the 1 N peak tolerance leaves near the top of the swing.
        assert!((ps.time - pw.time).abs() < 1e-3 && (pw.time - 10.17).abs() < 0.01, "{ps:?} vs {pw:?}");
    }
}
