//! `hangoff synth`: a synthetic data-logger export of ship motions and load-cell forces,
//! and `hangoff rao-example`: the example RAO table of `data/rao/`.
//!
//! `synth` makes what the Audacia's logger would have written (thesis 5.1, 5.2 and
//! appendix A) for a chosen sea state:
//!
//! 1. Ship motions at the CoG: a seeded random-phase synthesis of spectrum x RAO
//!    ([`crate::seastate::synthesis`]), evaluated exactly at every time needed.
//! 2. Load-cell forces from the FL model: the reeving file's linear model for the chosen
//!    parameter set, advanced by `hangoff_linear`'s exact first-order-hold propagator on a
//!    [`PROPAGATION_STEP`] grid (the nine inputs joined linearly between grid points, for
//!    which the propagator is exact), starting [`WARM_UP`] seconds before the record from
//!    the static equilibrium `K q = f_g + B u(t_start)` at rest (qd = 0), so the start-up
//!    transient has died out (for damped sets) when the record begins. Between grid points
//!    the forces are interpolated linearly to the logger's time stamps.
//! 3. The logger's quirks: per channel, stamps about once a second with a fixed offset of
//!    a few milliseconds per channel and a uniform jitter of up to +-[`JITTER_MS`] ms;
//!    measurement noise from thesis table 5.1 (Gaussian, with the table's error taken as
//!    two standard deviations: surge and heave max(0.025 m, 2.5 %), pitch 0.01 deg,
//!    load cells 0.1 % + 0.01 %/degC x 20 degC = 0.3 % of the reading); rounding to the
//!    logger's resolution (motions 0.001 m, pitch 0.01 deg, loads 0.1 t); loads in metric
//!    tons (tonne-force, 9.806 65 kN); and no line while a channel's logged value does not
//!    change (gaps, thesis 5.2). Every line has status flag 1; lines are in time order.
//!
//! Pitch is logged in degrees, positive bow down as in model.md (so the channel map needs
//! no sign flip). Random numbers: the motion synthesis uses the seed itself, the logger
//! (jitter, noise) a second Xoshiro256++ stream seeded with `seed ^ LOGGER_STREAM`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use clap::Subcommand;
use hangoff_linear::{Integrator, Propagator};
use nalgebra::DVector;
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, Normal};

use crate::cli::VesselArgs;
use crate::logger::Timestamp;
use crate::output::{check_outputs, write_atomic, Staged};
use crate::seastate::rao::RaoTable;
use crate::seastate::rao_example::audacia_example_csv;
use crate::seastate::spectrum::{TabulatedSpectrum, WaveSpectrum};
use crate::seastate::synthesis::{MotionSynthesis, SynthesisOptions};

/// Step [s] of the FL propagation grid.
pub const PROPAGATION_STEP: f64 = 0.05;
/// Seconds simulated before the record starts.
pub const WARM_UP: f64 = 300.0;
/// Largest time-stamp jitter [ms].
pub const JITTER_MS: i64 = 4;
/// Offset of the first stamp after the start time [ms] (appendix A's example: .290).
pub const FIRST_STAMP_MS: i64 = 290;
/// XOR-ed into the seed for the logger's random stream.
pub const LOGGER_STREAM: u64 = 0x10_66e2_5eed;
/// Tonne-force [N].
pub const TONNE_FORCE: f64 = 9_806.65;
/// Load-cell error fraction of thesis table 5.1 at 20 degC: 0.1 % + 20 x 0.01 %.
pub const LOAD_CELL_ERROR: f64 = 0.003;

#[derive(Subcommand)]
#[allow(clippy::large_enum_variant)]
pub enum SynthCommand {
    /// Write a synthetic logger export (thesis appendix A format) of ship motions and FL-model
    /// load-cell forces for a sea state, with a matching channel map.
    Synth {
        #[command(flatten)]
        vessel: VesselArgs,
        /// The vessel's RAO table (CSV, docs/rao-format.md).
        #[arg(long, value_name = "CSV")]
        rao: PathBuf,
        /// Significant wave height Hs [m] of a JONSWAP spectrum.
        #[arg(long, value_name = "M")]
        hs: Option<f64>,
        /// Peak period Tp [s] of a JONSWAP spectrum.
        #[arg(long, value_name = "S")]
        tp: Option<f64>,
        /// JONSWAP peak enhancement factor (1 = Pierson-Moskowitz).
        #[arg(long, value_name = "G", default_value_t = 3.3)]
        gamma: f64,
        /// A tabulated wave spectrum (CSV) instead of --hs/--tp/--gamma.
        #[arg(long, value_name = "CSV", conflicts_with_all = ["hs", "tp", "gamma"])]
        spectrum: Option<PathBuf>,
        /// Length of the record [s].
        #[arg(long, value_name = "S", default_value_t = 3600.0)]
        duration: f64,
        /// Seed of the random phases, jitter and noise.
        #[arg(long, value_name = "N", default_value_t = 1)]
        seed: u64,
        /// Logger time of the record's start, `YYYY-MM-DD HH:MM:SS`.
        #[arg(long, value_name = "TIME", default_value = "2015-01-05 00:00:00")]
        start: String,
        /// Number of harmonic components of the motion synthesis.
        #[arg(long, value_name = "N", default_value_t = 1000)]
        components: usize,
        /// Leave out the measurement noise (rounding, jitter and gaps stay).
        #[arg(long)]
        no_noise: bool,
        /// Where to write the channel map [default: the output with extension `.channels.toml`].
        #[arg(long, value_name = "TOML")]
        channel_map: Option<PathBuf>,
        /// Also write the exact signals (no noise, no rounding) at whole seconds, SI units.
        #[arg(long, value_name = "CSV")]
        truth: Option<PathBuf>,
        /// The logger export to write.
        #[arg(short = 'o', long = "output", value_name = "CSV")]
        output: PathBuf,
    },
    /// Write the example RAO table (box-barge Froude-Krylov approximation of an
    /// Audacia-sized ship, head seas) shipped as data/rao/audacia_example.csv.
    RaoExample {
        /// Output file [default: standard output].
        #[arg(short = 'o', long = "output", value_name = "CSV")]
        output: Option<PathBuf>,
    },
}

/// The sea state of a synthetic record.
#[derive(Debug, Clone, PartialEq)]
pub enum SeaState {
    /// JONSWAP (exact m0 normalisation) with Hs [m], Tp [s], gamma [-].
    Jonswap { hs: f64, tp: f64, gamma: f64 },
    /// A tabulated spectrum file.
    Table(PathBuf),
}

/// Everything `hangoff synth` needs.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthConfig {
    pub reeving: PathBuf,
    pub set: Option<String>,
    pub rao: PathBuf,
    pub sea: SeaState,
    /// Record length [s].
    pub duration: f64,
    pub seed: u64,
    pub components: usize,
    /// `YYYY-MM-DD HH:MM:SS`.
    pub start: String,
    pub noise: bool,
    /// File name the channel map's comment refers to.
    pub logger_name: String,
}

/// One logger channel of the synthetic export.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthChannel {
    pub name: String,
    pub role: &'static str,
    pub tag: String,
    /// Unit as the channel map spells it: `m`, `deg`, `t`.
    pub unit: &'static str,
    /// Logger resolution in `unit`.
    pub resolution: f64,
    /// Lines written, and samples left out because the value did not change.
    pub lines: usize,
    pub gaps: usize,
}

/// The files `hangoff synth` writes, as text.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthOutput {
    pub logger_csv: String,
    pub channel_map: String,
    /// `time [s]`, the nine inputs, each load cell [N] and `total_force [N]`, at whole
    /// seconds of the record, exact (no noise or rounding).
    pub truth_csv: String,
    pub channels: Vec<SynthChannel>,
    pub synthesis: MotionSynthesis,
}

/// Tag prefix of the Audacia logger (thesis appendix A).
pub const TAG_PREFIX: &str = "AU-413L6-SER-001.ROOT";

/// Make the synthetic record; see the module documentation.
pub fn synthesize(cfg: &SynthConfig) -> anyhow::Result<SynthOutput> {
    if !(cfg.duration.is_finite() && cfg.duration >= 1.0) {
        bail!("--duration {} s: the record must last a finite number of seconds, at least one", cfg.duration);
    }
    let start_s = parse_start(&cfg.start)?;
    // The last stamp must be one the logger reader takes too (years 1900-2200).
    let end = format_stamp(start_s, ((cfg.duration + 1.0) * 1000.0).ceil() as i64);
    if let Err(why) = Timestamp::parse(&end) {
        bail!("--start {} with --duration {} s: the record would end at {end}, which the logger reader refuses ({why})", cfg.start, cfg.duration);
    }
    let spectrum = match &cfg.sea {
        SeaState::Jonswap { hs, tp, gamma } => WaveSpectrum::jonswap(*hs, *tp, *gamma)?,
        SeaState::Table(p) => WaveSpectrum::Tabulated(TabulatedSpectrum::load(p)?),
    };
    let rao = RaoTable::load(&cfg.rao)?;
    let synthesis = MotionSynthesis::new(&spectrum, &rao, SynthesisOptions { seed: cfg.seed, components: cfg.components, ..Default::default() })?;

    let setup = crate::analyses::ModelSetup::load(&cfg.reeving, cfg.set.as_deref())?;
    let model = setup.model();
    let rows = model.outputs.clone();
    let names: Vec<String> = rows.iter().map(|r| r.name.clone()).collect();
    let load_cells: Vec<usize> = (0..names.len()).filter(|&i| names[i].starts_with("load_cell_")).collect();
    let total_row = names.iter().position(|n| n == "total_force").context("the model has no total_force output")?;
    if load_cells.is_empty() {
        bail!("{}: the reeving has no load cell, so there is nothing to log", cfg.reeving.display());
    }
    let mut prop = Propagator::new(&model, Integrator::automatic(&model.damping), rows)
        .with_context(|| format!("{}: preparing the FL propagator", cfg.reeving.display()))?;

    // FL propagation on the grid t_j = -WARM_UP + j h, recording from t = -1 s.
    let h = PROPAGATION_STEP;
    let steps_warm = (WARM_UP / h).round() as usize;
    let steps_total = crate::signal::sample_count(steps_warm as f64 + ((cfg.duration + 2.0) / h).ceil())
        .map_err(|why| anyhow::anyhow!("--duration {} s: the forces are computed every {h} s, and {why}", cfg.duration))?;
    let time = |j: usize| -WARM_UP + h * j as f64;
    let mut u_prev = synthesis.inputs(time(0));
    let q0 = hangoff_linear::static_equilibrium(&model, &DVector::from_row_slice(&u_prev))?;
    prop.set_physical_state(&q0, &DVector::zeros(q0.len()))?;
    let first_recorded = steps_warm - (1.0 / h).round() as usize;
    let mut out = vec![0.0; prop.n_outputs()];
    let mut forces: Vec<Vec<f64>> = vec![Vec::with_capacity(steps_total - first_recorded + 1); names.len()];
    if first_recorded == 0 {
        prop.outputs(&u_prev, &mut out);
        for (k, f) in forces.iter_mut().enumerate() {
            f.push(out[k]);
        }
    }
    for j in 1..=steps_total {
        let u = synthesis.inputs(time(j));
        let mut du = [0.0; 9];
        for k in 0..9 {
            du[k] = (u[k] - u_prev[k]) / h;
        }
        prop.step(&u_prev, &du, h)?;
        if j >= first_recorded {
            prop.outputs(&u, &mut out);
            for (k, f) in forces.iter_mut().enumerate() {
                f.push(out[k]);
            }
        }
        u_prev = u;
    }
    let grid_t0 = time(first_recorded);
    // A load cell cannot read a pull below zero: there the rope would go slack, which the
    // linear model does not know. Such a record would look like a logger's and not be one.
    for &k in &load_cells {
        let in_record = |i: usize| (0.0..=cfg.duration).contains(&(grid_t0 + h * i as f64));
        if let Some((i, &f)) = forces[k].iter().enumerate().filter(|(i, _)| in_record(*i)).min_by(|a, b| a.1.total_cmp(b.1)) {
            if f < 0.0 {
                bail!(
                    "{}: the linear model's {} falls to {:.1} kN at t = {:.2} s, a rope that pushes: in this sea state the \
                     ropes go slack, which a record from the linear model cannot show; give a smaller sea state",
                    cfg.reeving.display(),
                    names[k],
                    f / 1e3,
                    grid_t0 + h * i as f64
                );
            }
        }
    }
    let force_at = |k: usize, t: f64| -> f64 {
        let x = (t - grid_t0) / h;
        let i = (x.floor() as usize).min(forces[k].len() - 2);
        let w = x - i as f64;
        forces[k][i] * (1.0 - w) + forces[k][i + 1] * w
    };

    // Channels.
    let mut channels = vec![
        SynthChannel { name: "surge".into(), role: "surge", tag: format!("{TAG_PREFIX}.PHOCT.Surge"), unit: "m", resolution: 0.001, lines: 0, gaps: 0 },
        SynthChannel { name: "heave".into(), role: "heave", tag: format!("{TAG_PREFIX}.PHOCT.Heave"), unit: "m", resolution: 0.001, lines: 0, gaps: 0 },
        SynthChannel { name: "pitch".into(), role: "pitch", tag: format!("{TAG_PREFIX}.PHOCT.Pitch"), unit: "deg", resolution: 0.01, lines: 0, gaps: 0 },
    ];
    for &k in &load_cells {
        let cable = names[k].trim_start_matches("load_cell_");
        channels.push(SynthChannel {
            name: names[k].clone(),
            role: "load_cell",
            tag: format!("{TAG_PREFIX}.SHS.LoadCell{cable}"),
            unit: "t",
            resolution: 0.1,
            lines: 0,
            gaps: 0,
        });
    }

    // Logger samples: (stamp ms since the start, channel, text).
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(cfg.seed ^ LOGGER_STREAM);
    let unit_normal = Normal::new(0.0, 1.0).expect("a unit normal distribution");
    let n_samples = cfg.duration.floor() as usize;
    let mut lines: Vec<(i64, usize, String)> = Vec::with_capacity(n_samples * channels.len());
    for (c, ch) in channels.iter_mut().enumerate() {
        let mut last: Option<String> = None;
        for i in 0..n_samples {
            let jitter = rng.random_range(-JITTER_MS..=JITTER_MS);
            let stamp_ms = 1000 * i as i64 + FIRST_STAMP_MS + c as i64 + jitter;
            let t = stamp_ms as f64 * 1e-3;
            let z = unit_normal.sample(&mut rng);
            let value = match c {
                0 | 1 => {
                    let x = synthesis.inputs(t)[c];
                    x + if cfg.noise { 0.5 * f64::max(0.025, 0.025 * x.abs()) * z } else { 0.0 }
                }
                2 => synthesis.inputs(t)[2].to_degrees() + if cfg.noise { 0.5 * 0.01 * z } else { 0.0 },
                _ => {
                    let f = force_at(load_cells[c - 3], t) / TONNE_FORCE;
                    f + if cfg.noise { 0.5 * LOAD_CELL_ERROR * f.abs() * z } else { 0.0 }
                }
            };
            let text = format_resolution(value, ch.resolution);
            if last.as_deref() == Some(text.as_str()) {
                ch.gaps += 1;
                continue;
            }
            last = Some(text.clone());
            ch.lines += 1;
            lines.push((stamp_ms, c, text));
        }
    }
    lines.sort_by_key(|(ms, c, _)| (*ms, *c));
    let mut logger_csv = String::with_capacity(lines.len() * 72);
    for (ms, c, text) in &lines {
        let _ = writeln!(logger_csv, "{},\"{}\",{},1", channels[*c].tag, format_stamp(start_s, *ms), text);
    }

    // Channel map.
    let mut channel_map = String::new();
    let _ = writeln!(channel_map, "# Channel map of the synthetic logger export {} (hangoff synth).", cfg.logger_name);
    let _ = writeln!(channel_map, "# Pitch is logged positive bow down (model.md), so no channel needs a sign flip.");
    let _ = writeln!(channel_map, "accepted_status = [1]");
    for ch in &channels {
        let _ = writeln!(channel_map, "\n[[channel]]\nname = \"{}\"\nrole = \"{}\"\ntag = \"{}\"\nunit = \"{}\"", ch.name, ch.role, ch.tag, ch.unit);
    }

    // Truth at whole seconds.
    let mut truth_csv = String::from("time [s],");
    truth_csv.push_str(&hangoff_linear::INPUT_NAMES.iter().zip(hangoff_linear::INPUT_UNITS).map(|(n, u)| format!("{n} [{u}]")).collect::<Vec<_>>().join(","));
    for &k in load_cells.iter().chain(std::iter::once(&total_row)) {
        let _ = write!(truth_csv, ",{} [N]", names[k]);
    }
    truth_csv.push('\n');
    for i in 0..n_samples {
        let t = i as f64;
        let u = synthesis.inputs(t);
        let _ = write!(truth_csv, "{t}");
        for x in u {
            let _ = write!(truth_csv, ",{x:.9e}");
        }
        for &k in load_cells.iter().chain(std::iter::once(&total_row)) {
            let _ = write!(truth_csv, ",{:.9e}", force_at(k, t));
        }
        truth_csv.push('\n');
    }
    Ok(SynthOutput { logger_csv, channel_map, truth_csv, channels, synthesis })
}

/// `value` rounded to `resolution` (0.001, 0.01, 0.1 ...) with as many decimals; no `-0`.
pub fn format_resolution(value: f64, resolution: f64) -> String {
    let decimals = (-resolution.log10()).round().max(0.0) as usize;
    let rounded = (value / resolution).round() * resolution;
    let s = format!("{rounded:.decimals$}");
    if s.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

/// Seconds since 1970-01-01 of `YYYY-MM-DD HH:MM:SS` (the logger reader's own parser).
fn parse_start(s: &str) -> anyhow::Result<i64> {
    let t = Timestamp::parse(s).map_err(|e| anyhow::anyhow!("--start: {e}"))?;
    if t.nanos().rem_euclid(1_000_000_000) != 0 {
        anyhow::bail!("--start `{s}`: give whole seconds (`YYYY-MM-DD HH:MM:SS`)");
    }
    Ok(t.nanos().div_euclid(1_000_000_000))
}

/// `"YYYY-MM-DD HH:MM:SS.mmm"` of `start_s` seconds plus `ms` milliseconds, as the logger
/// writes it (the logger reader's own formatting).
fn format_stamp(start_s: i64, ms: i64) -> String {
    Timestamp::from_nanos((start_s * 1000 + ms) * 1_000_000).to_string()
}

/// The default channel-map path: `x.csv` -> `x.channels.toml`.
pub fn default_channel_map(output: &Path) -> PathBuf {
    output.with_extension("channels.toml")
}

/// What one `hangoff synth` invocation makes and where it writes it.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthPlan {
    pub config: SynthConfig,
    pub output: PathBuf,
    pub channel_map: PathBuf,
    pub truth: Option<PathBuf>,
}

impl SynthCommand {
    /// The plan of a `synth` command (`None` for `rao-example`). Errors: no sea state given.
    pub fn plan(&self) -> anyhow::Result<Option<SynthPlan>> {
        let SynthCommand::Synth { vessel: VesselArgs { reeving, set }, rao, hs, tp, gamma, spectrum, duration, seed, start, components, no_noise, channel_map, truth, output } =
            self
        else {
            return Ok(None);
        };
        let sea = match (spectrum, hs, tp) {
            (Some(p), _, _) => SeaState::Table(p.clone()),
            (None, Some(hs), Some(tp)) => SeaState::Jonswap { hs: *hs, tp: *tp, gamma: *gamma },
            _ => bail!("give the sea state: --hs and --tp (JONSWAP, with --gamma), or --spectrum FILE"),
        };
        let logger_name = output.file_name().map_or_else(|| output.display().to_string(), |n| n.to_string_lossy().into_owned());
        let config = SynthConfig {
            reeving: reeving.clone(),
            set: set.clone(),
            rao: rao.clone(),
            sea,
            duration: *duration,
            seed: *seed,
            components: *components,
            start: start.clone(),
            noise: !no_noise,
            logger_name,
        };
        Ok(Some(SynthPlan {
            config,
            output: output.clone(),
            channel_map: channel_map.clone().unwrap_or_else(|| default_channel_map(output)),
            truth: truth.clone(),
        }))
    }

    pub fn run(self) -> anyhow::Result<()> {
        if let Some(plan) = self.plan()? {
            let spectrum = match &plan.config.sea {
                SeaState::Table(p) => Some(p.as_path()),
                SeaState::Jonswap { .. } => None,
            };
            check_outputs(
                &[("logger export", Some(&plan.output)), ("channel map", Some(&plan.channel_map)), ("truth", plan.truth.as_deref())],
                &[("reeving file", Some(&plan.config.reeving)), ("RAO table", Some(&plan.config.rao)), ("wave spectrum", spectrum)],
            )?;
            let result = synthesize(&plan.config)?;
            // All three or none: a logger export without its channel map (or truth) that
            // looks complete is worse than no output.
            let mut staged = Staged::new();
            staged.text(&plan.output, &result.logger_csv)?;
            staged.text(&plan.channel_map, &result.channel_map)?;
            if let Some(t) = &plan.truth {
                staged.text(t, &result.truth_csv)?;
            }
            staged.commit()?;
            for ch in &result.channels {
                eprintln!("{:<14} {:>6} lines, {:>5} unchanged samples not logged ({})", ch.name, ch.lines, ch.gaps, ch.tag);
            }
            match &plan.truth {
                Some(t) => eprintln!("wrote {}, {} and {}", plan.output.display(), plan.channel_map.display(), t.display()),
                None => eprintln!("wrote {} and {}", plan.output.display(), plan.channel_map.display()),
            }
            return Ok(());
        }
        let SynthCommand::RaoExample { output } = self else { unreachable!("plan() is None only for rao-example") };
        let text = audacia_example_csv();
        match output {
            Some(p) => write_atomic(&p, &text),
            None => {
                print!("{text}");
                Ok(())
            }
        }
    }
}
