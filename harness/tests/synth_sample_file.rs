//! `hangoff synth`: the shipped sample regenerates byte for byte from the command in
//! data/README.md; its lines have the logger's format and quirks; the logger reader reads it.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use clap::Parser;
use hangoff::cli::synth::{synthesize, SeaState, SynthCommand, SynthConfig, LOAD_CELL_ERROR, TONNE_FORCE};
use hangoff::logger::{read_logger_file, ChannelMap, ReadOptions, Timestamp};

#[derive(Parser)]
struct Cli {
    #[command(subcommand)]
    command: SynthCommand,
}

fn root() -> PathBuf {
    [env!("CARGO_MANIFEST_DIR"), ".."].iter().collect()
}

/// The `hangoff synth ...` line of data/README.md, parsed by the real command-line parser.
fn readme_command() -> SynthCommand {
    let readme = std::fs::read_to_string(root().join("data/README.md")).unwrap();
    let line = readme.lines().find(|l| l.starts_with("hangoff synth ")).expect("data/README.md gives the synth command");
    Cli::try_parse_from(line.split_whitespace()).unwrap_or_else(|e| panic!("{line}: {e}")).command
}

#[test]
fn shipped_sample_regenerates_identically_from_the_readme_command() {
    let plan = readme_command().plan().unwrap().expect("a synth command");
    let mut cfg = plan.config.clone();
    cfg.reeving = root().join(&cfg.reeving);
    cfg.rao = root().join(&cfg.rao);
    let out = synthesize(&cfg).unwrap();
    let shipped = |p: &Path| std::fs::read_to_string(root().join(p)).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    assert!(out.logger_csv == shipped(&plan.output), "{} differs from a fresh `hangoff synth` run", plan.output.display());
    assert_eq!(out.channel_map, shipped(&plan.channel_map));
    let truth = plan.truth.as_ref().expect("the README command writes the truth file");
    assert!(out.truth_csv == shipped(truth), "{} differs", truth.display());
    // Small enough for git.
    assert!(out.logger_csv.len() < 5_000_000);
}

/// (tag, stamp in ms since midnight, value text, status)
fn parse_line(line: &str) -> (String, i64, String, String) {
    let f: Vec<&str> = line.split(',').collect();
    assert_eq!(f.len(), 4, "four fields: {line}");
    let stamp = f[1].strip_prefix('"').and_then(|s| s.strip_suffix('"')).unwrap_or_else(|| panic!("quoted stamp: {line}"));
    assert_eq!(stamp.len(), 23, "YYYY-MM-DD HH:MM:SS.mmm: {line}");
    assert_eq!(&stamp[..11], "2015-01-05 ");
    let n = |r: std::ops::Range<usize>| stamp[r].parse::<i64>().unwrap();
    let ms = ((n(11..13) * 60 + n(14..16)) * 60 + n(17..19)) * 1000 + n(20..23);
    (f[0].to_string(), ms, f[2].to_string(), f[3].to_string())
}

fn short_config(noise: bool) -> SynthConfig {
    SynthConfig {
        reeving: root().join("vessels/audacia.toml"),
        set: Some("adjusted".into()),
        rao: root().join("data/rao/audacia_example.csv"),
        sea: SeaState::Jonswap { hs: 1.5, tp: 11.0, gamma: 3.3 },
        duration: 900.0,
        seed: 5,
        components: 400,
        start: "2015-01-05 00:00:00".into(),
        noise,
        logger_name: "short.csv".into(),
    }
}

#[test]
fn lines_have_the_logger_format_and_quirks() {
    let out = synthesize(&short_config(true)).unwrap();
    let decimals: HashMap<&str, usize> = out.channels.iter().map(|c| (c.tag.as_str(), if c.unit == "t" { 1 } else if c.unit == "deg" { 2 } else { 3 })).collect();
    let mut per_tag: HashMap<String, Vec<(i64, String)>> = HashMap::new();
    let mut previous_ms = i64::MIN;
    for line in out.logger_csv.lines() {
        let (tag, ms, value, status) = parse_line(line);
        assert!(ms >= previous_ms, "lines are in time order: {line}");
        previous_ms = ms;
        assert_eq!(status, "1");
        let d = *decimals.get(tag.as_str()).unwrap_or_else(|| panic!("unknown tag {tag}"));
        let dot = value.find('.').unwrap_or_else(|| panic!("decimal point: {line}"));
        assert_eq!(value.len() - dot - 1, d, "resolution of {tag}: {line}");
        assert!(value.parse::<f64>().is_ok());
        per_tag.entry(tag).or_default().push((ms, value));
    }
    assert_eq!(per_tag.len(), 7, "surge, heave, pitch and four load cells");
    let mut gaps = 0;
    for (tag, samples) in &per_tag {
        let ch = out.channels.iter().find(|c| &c.tag == tag).unwrap();
        assert_eq!(samples.len(), ch.lines);
        assert_eq!(ch.lines + ch.gaps, 900, "{tag}: one sample a second, logged or not");
        gaps += ch.gaps;
        for w in samples.windows(2) {
            let dt = w[1].0 - w[0].0;
            // Whole seconds with a few milliseconds of jitter.
            let whole = ((dt as f64) / 1000.0).round() as i64;
            assert!(whole >= 1 && (dt - 1000 * whole).abs() <= 8, "{tag}: stamps {} -> {}", w[0].0, w[1].0);
            assert_ne!(w[0].1, w[1].1, "{tag}: an unchanged value is not logged again");
        }
    }
    assert!(gaps > 0, "some samples repeat at the logger's resolution and are left out");
    // Loads are in tons: cable 1's static tension (its share of the stinger's weight, from
    // the model's static equilibrium, divided by one tonne-force), which the record's mean
    // of the logged lines holds to its sampling error: a cell's std of some 0.7 t over about
    // 80 wave periods in 900 s, 0.08 t (measured 0.004 t).
    let reeving = hangoff_generator::Reeving::load(&root().join("vessels/audacia.toml")).unwrap();
    let model = reeving.linear_model(reeving.set(Some("adjusted")).unwrap());
    let q = hangoff_linear::static_equilibrium(&model, &nalgebra::DVector::zeros(9)).unwrap();
    let zero = nalgebra::DVector::zeros(q.len());
    let static_t = model.output("load_cell_1").unwrap().eval(&q, &zero, &nalgebra::DVector::zeros(9)) / TONNE_FORCE;
    let lc: Vec<f64> = per_tag[&format!("{}.SHS.LoadCell1", hangoff::cli::synth::TAG_PREFIX)].iter().map(|(_, v)| v.parse().unwrap()).collect();
    let mean = lc.iter().sum::<f64>() / lc.len() as f64;
    assert!((mean - static_t).abs() < 0.3, "load cell 1 mean {mean} t, static {static_t} t");
}

#[test]
fn without_noise_the_motions_are_the_synthesis_rounded_at_the_stamps() {
    let out = synthesize(&short_config(false)).unwrap();
    let mut checked = 0;
    for line in out.logger_csv.lines() {
        let (tag, ms, value, _) = parse_line(line);
        let v: f64 = value.parse().unwrap();
        let t = ms as f64 / 1000.0;
        let u = out.synthesis.inputs(t);
        let (exact, res) = if tag.ends_with("PHOCT.Heave") {
            (u[1], 0.001)
        } else if tag.ends_with("PHOCT.Surge") {
            (u[0], 0.001)
        } else if tag.ends_with("PHOCT.Pitch") {
            (u[2].to_degrees(), 0.01)
        } else {
            continue;
        };
        assert!((v - exact).abs() <= 0.5 * res + 1e-9, "{line}: exact {exact}");
        checked += 1;
    }
    assert!(checked > 2000);
    // With noise the heave differs from the rounded synthesis by about the table 5.1 error.
    let noisy = synthesize(&short_config(true)).unwrap();
    let mut sq = 0.0;
    let mut n = 0.0;
    for line in noisy.logger_csv.lines().filter(|l| l.contains("PHOCT.Heave")) {
        let (_, ms, value, _) = parse_line(line);
        let d = value.parse::<f64>().unwrap() - noisy.synthesis.inputs(ms as f64 / 1000.0)[1];
        sq += d * d;
        n += 1.0;
    }
    let rms = (sq / n).sqrt();
    // sigma = 0.0125 m (0.025 m / 2) plus rounding (0.001/sqrt(12)); the 2.5 % branch never
    // wins for heave below 1 m. Gaps drop a few samples, so allow 10 %.
    let expected = (0.0125f64.powi(2) + 0.001f64.powi(2) / 12.0).sqrt();
    assert!((rms / expected - 1.0).abs() < 0.1, "heave noise rms {rms} vs {expected}");
}

#[test]
fn the_logger_reader_reads_the_shipped_sample_with_its_channel_map() {
    let csv = root().join("data/logger/synthetic_audacia.csv");
    let map = ChannelMap::load(&root().join("data/logger/synthetic_audacia.channels.toml")).unwrap();
    let data = read_logger_file(&csv, &map, &ReadOptions::default()).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(data.stats.samples, text.lines().count());
    assert_eq!(data.channels.len(), 7);
    // Every load cell in newtons against the truth, which is exact at whole seconds and
    // interpolated linearly to each stamp (as synth does from its finer grid). What may
    // differ, derived from synth's own rules, not from a run of it:
    // - noise: sigma = LOAD_CELL_ERROR / 2 of the reading; the largest of some 3600 draws
    //   lies within 4.5 sigma (probability of one beyond it: 3600 x 7e-6 = 2.5 %, for one
    //   of the four cells);
    // - rounding to the logged 0.1 t: half of it;
    // - interpolating the truth from whole seconds instead of synth's grid: at most
    //   max|f''| h^2 / 8, with f'' h^2 the truth's own largest second difference.
    let truth = std::fs::read_to_string(root().join("data/logger/synthetic_audacia.truth.csv")).unwrap();
    let header: Vec<&str> = truth.lines().next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = truth.lines().skip(1).map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
    let column = |cell: usize| -> Vec<f64> {
        let col = header.iter().position(|h| *h == format!("load_cell_{cell} [N]")).unwrap();
        rows.iter().map(|r| r[col]).collect()
    };
    // The truth `f` at t [s], linear between whole seconds (None past its end).
    let at = |f: &[f64], t: f64| -> Option<f64> {
        let k = t.floor();
        (k >= 0.0 && (k as usize) + 1 < f.len()).then(|| f[k as usize] + (t - k) * (f[k as usize + 1] - f[k as usize]))
    };
    // The truth's time zero is the record's start (synth's default --start), not the
    // first stamp (the reader's origin, 0.287 s later).
    let start = Timestamp::parse("2015-01-05 00:00:00.000").unwrap();
    // The largest |logged - truth| of cell `logged` against truth column `f`, shifted by `shift` s.
    let worst = |logged: usize, f: &[f64], shift: f64| -> f64 {
        let lc = data.channel(&format!("load_cell_{logged}")).unwrap();
        assert_eq!(lc.si_unit, "N");
        lc.samples
            .iter()
            .filter_map(|s| at(f, s.time.seconds_since(start) + shift).map(|x| (s.value - x).abs()))
            .fold(0.0, f64::max)
    };
    for cell in 1..=4 {
        let f = column(cell);
        let largest = f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let second_difference = f.windows(3).map(|w| (w[0] - 2.0 * w[1] + w[2]).abs()).fold(0.0, f64::max);
        let budget = 4.5 * 0.5 * LOAD_CELL_ERROR * largest + 0.05 * TONNE_FORCE + second_difference / 8.0;
        let own = worst(cell, &f, 0.0);
        assert!(own < budget, "load cell {cell}: largest logged-minus-truth difference {own} N, budget {budget} N");
        assert!(own > 0.05 * TONNE_FORCE, "load cell {cell}: the logged values are not the truth itself");
        // The budget tells the right signal from the wrong one: another cell's truth, or the
        // right one a sample late, is outside it.
        for other in (1..=4).filter(|&o| o != cell) {
            let w = worst(cell, &column(other), 0.0);
            assert!(w > budget, "load cell {cell} against cell {other}'s truth: {w} N within the budget {budget} N");
        }
        let late = worst(cell, &f, 1.0);
        assert!(late > budget, "load cell {cell} a second late: {late} N within the budget {budget} N");
    }
}

#[test]
fn bad_arguments_are_named() {
    let e = Cli::try_parse_from(["hangoff", "synth", "v.toml", "--rao", "r.csv", "-o", "x.csv"]).unwrap().command.plan().unwrap_err().to_string();
    assert!(e.contains("--hs") && e.contains("--spectrum"), "{e}");
    let mut cfg = short_config(true);
    cfg.start = "2015-02-30 00:00:00".into();
    let e = refused(&cfg).to_string();
    assert!(e.contains("2015-02-30") && e.contains("no such date"), "{e}");
    // A record the logger reader could not read back: it would end past 2200.
    let mut cfg = short_config(true);
    cfg.start = "2200-12-31 23:59:00".into();
    let e = refused(&cfg).to_string();
    assert!(e.contains("--start 2200-12-31 23:59:00 with --duration") && e.contains("the year 2201 is outside 1900-2200"), "{e}");
    let mut cfg = short_config(true);
    cfg.set = Some("nonexistent".into());
    let e = format!("{:#}", refused(&cfg));
    assert!(e.contains("audacia.toml") && e.contains("nonexistent"), "{e}");
    let mut cfg = short_config(true);
    cfg.sea = SeaState::Jonswap { hs: 1.5, tp: 200.0, gamma: 3.3 };
    let e = refused(&cfg).to_string();
    assert!(e.contains("audacia_example.csv") && e.contains("wave variance"), "{e}");
    // --gamma shapes a JONSWAP spectrum, not a tabulated one.
    let e = Cli::try_parse_from(["hangoff", "synth", "v.toml", "--rao", "r.csv", "-o", "x.csv", "--spectrum", "s.csv", "--gamma", "2"]).err().unwrap().to_string();
    assert!(e.contains("'--spectrum <CSV>' cannot be used with '--gamma <G>'"), "{e}");
    // A sea the linear model answers with a load cell that pushes is refused, naming it: a
    // logger never reads that (the rope goes slack). At Tp 11 s the example RAO keeps the
    // load cells above 16 t up to Hs 20 m in these 15 minutes; Hs 50 m is well past that.
    let mut cfg = short_config(true);
    cfg.sea = SeaState::Jonswap { hs: 50.0, tp: 11.0, gamma: 3.3 };
    let e = refused(&cfg).to_string();
    let kn: f64 = e.split("falls to ").nth(1).and_then(|r| r.split(' ').next()).and_then(|v| v.parse().ok()).unwrap_or_else(|| panic!("{e}"));
    assert!(e.contains("audacia.toml: the linear model's load_cell_") && e.contains("a rope that pushes") && kn < 0.0, "{e}");
}

/// The error of a configuration that must be refused (without printing a whole record).
fn refused(cfg: &SynthConfig) -> anyhow::Error {
    match synthesize(cfg) {
        Ok(_) => panic!("the configuration must be refused"),
        Err(e) => e,
    }
}
