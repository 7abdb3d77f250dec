//! The data-path commands' bad input: a clear message, a non-zero exit, and no output.

use std::path::PathBuf;
use std::process::Command;

fn root() -> PathBuf {
    [env!("CARGO_MANIFEST_DIR"), ".."].iter().collect()
}

fn hangoff(args: &[&str], cwd: &std::path::Path) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_hangoff")).args(args).current_dir(cwd).output().expect("run hangoff");
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

#[test]
fn a_logger_export_without_a_channel_map_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log.csv");
    std::fs::write(&log, "A.B.Heave,\"2015-01-05 00:00:02.290\",-0.074,1\n").unwrap();
    let report = dir.path().join("rep");
    let reeving = root().join("vessels/audacia.toml");
    let (ok, _, err) = hangoff(&["run", reeving.to_str().unwrap(), log.to_str().unwrap(), "--report", report.to_str().unwrap()], dir.path());
    assert!(!ok);
    assert!(err.contains("log.csv") && err.contains("needs a channel map"), "{err}");
    assert!(!report.exists(), "no report is left");
}

#[test]
fn preprocess_finds_the_channel_map_beside_the_export_as_run_does() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(root().join("data/logger/synthetic_audacia.csv"), dir.path().join("log.csv")).unwrap();
    let map = root().join("data/logger/synthetic_audacia.channels.toml");
    let (ok, _, err) = hangoff(&["preprocess", "log.csv", "--channels", map.to_str().unwrap(), "-o", "given.csv"], dir.path());
    assert!(ok, "{err}");
    let (ok, _, err) = hangoff(&["preprocess", "log.csv", "-o", "beside.csv"], dir.path());
    assert!(!ok && err.contains("log.csv: a logger export needs a channel map: give --channels <map.toml> (looked for log.channels.toml)"), "{err}");
    // An export that is not there is missing, with or without a map beside it.
    for args in [&["preprocess", "gone.csv", "-o", "gone_out.csv"][..], &["preprocess", "gone.csv", "--channels", map.to_str().unwrap(), "-o", "gone_out.csv"]] {
        let (ok, _, err) = hangoff(args, dir.path());
        assert!(!ok && err.contains("gone.csv: cannot open") && err.contains("No such file") && !err.contains("channel map"), "{err}");
        assert!(!dir.path().join("gone_out.csv").exists());
    }
    std::fs::copy(&map, dir.path().join("log.channels.toml")).unwrap();
    let (ok, _, err) = hangoff(&["preprocess", "log.csv", "-o", "beside.csv"], dir.path());
    assert!(ok, "{err}");
    assert_eq!(std::fs::read(dir.path().join("given.csv")).unwrap(), std::fs::read(dir.path().join("beside.csv")).unwrap());
    // A motion record is told from a logger export by its time column, also with its unit.
    use hangoff::pipeline::InputSource;
    let text = std::fs::read_to_string(dir.path().join("given.csv")).unwrap().replacen("time,", "time [s],", 1);
    std::fs::write(dir.path().join("units.csv"), text).unwrap();
    for name in ["given.csv", "units.csv"] {
        let source = InputSource::detect(&dir.path().join(name), None, false).unwrap();
        assert!(matches!(source, InputSource::Motions(_)), "{name}: {source:?}");
        source.load(&Default::default()).unwrap();
    }
    // A row left out of a motion record is named by its line as an editor counts it: here
    // a blank line 4, and the sample after the gap (t = 6 s) on line 8.
    let text = std::fs::read_to_string(dir.path().join("given.csv")).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines.remove(6);
    lines.insert(3, "");
    std::fs::write(dir.path().join("gap.csv"), lines.join("\n") + "\n").unwrap();
    let e = format!("{:#}", InputSource::detect(&dir.path().join("gap.csv"), None, false).unwrap().load(&Default::default()).unwrap_err());
    assert!(e.contains("gap.csv: line 8: time step 2 s differs from the record's, 1 s"), "{e}");
    // Also when the row missing is the second.
    let mut lines: Vec<&str> = text.lines().collect();
    lines.remove(2);
    std::fs::write(dir.path().join("second.csv"), lines.join("\n") + "\n").unwrap();
    let e = format!("{:#}", InputSource::detect(&dir.path().join("second.csv"), None, false).unwrap().load(&Default::default()).unwrap_err());
    assert!(e.contains("second.csv: line 3: time step 2 s differs from the record's, 1 s"), "{e}");
    // Times in milliseconds: uniform, but 1000 "s" apart.
    let ms: String = text.lines().enumerate().map(|(i, l)| if i == 0 { format!("{l}\n") } else { let (t, rest) = l.split_once(',').unwrap(); format!("{},{rest}\n", t.parse::<f64>().unwrap() * 1000.0) }).collect();
    std::fs::write(dir.path().join("ms.csv"), ms).unwrap();
    let e = format!("{:#}", InputSource::detect(&dir.path().join("ms.csv"), None, false).unwrap().load(&Default::default()).unwrap_err());
    assert!(e.contains("ms.csv: line 3: a time step of 1000 s; ship motions need samples at most 12.5 s apart (is the time column in seconds?)"), "{e}");
    // Times written rounded (a third of a second to the millisecond) are the uniform grid
    // they round, with its step; a slow drift off that grid is refused, naming the row.
    let thirds: String = text
        .lines()
        .enumerate()
        .map(|(i, l)| if i == 0 { format!("{l}\n") } else { format!("{:.3},{}\n", (i - 1) as f64 / 3.0, l.split_once(',').unwrap().1) })
        .collect();
    std::fs::write(dir.path().join("thirds.csv"), &thirds).unwrap();
    let (record, _) = InputSource::detect(&dir.path().join("thirds.csv"), None, false).unwrap().load(&Default::default()).unwrap();
    let n = text.lines().count() - 1;
    assert!((record.dt - ((n - 1) as f64 / 3.0 * 1000.0).round() / 1000.0 / (n - 1) as f64).abs() < 1e-12 && (record.dt - 1.0 / 3.0).abs() < 1e-4, "{}", record.dt);
    let drift: String = text
        .lines()
        .enumerate()
        .map(|(i, l)| if i == 0 { format!("{l}\n") } else { let k = (i - 1) as f64; format!("{},{}\n", k + 0.004 * k * (k - (n - 1) as f64) / (n - 1) as f64, l.split_once(',').unwrap().1) })
        .collect();
    std::fs::write(dir.path().join("drift.csv"), &drift).unwrap();
    let e = format!("{:#}", InputSource::detect(&dir.path().join("drift.csv"), None, false).unwrap().load(&Default::default()).unwrap_err());
    assert!(e.contains("lies off the record's uniform grid") && e.contains("by more than 1 % of the step"), "{e}");
    // Nearly a motion record's header: said so, not taken for a logger export without its
    // channel map.
    for (name, header) in [("capital.csv", text.replacen("time,", "Time,", 1)), ("semicolons.csv", text.replace(',', ";"))] {
        std::fs::write(dir.path().join(name), header).unwrap();
        let e = format!("{:#}", InputSource::detect(&dir.path().join(name), None, false).unwrap_err());
        assert!(e.contains(&format!("{name}: the first line starts like a motion record's header but is not one: it must be comma-separated with the time column first, named `time` in lower case")), "{e}");
    }
    // A logger export whose first tag starts with "Time" is one (its stamp is quoted).
    std::fs::write(dir.path().join("timer.csv"), "TimeSync.Master,\"2015-01-05 00:00:00.290\",1,1\n").unwrap();
    let e = format!("{:#}", InputSource::detect(&dir.path().join("timer.csv"), None, false).unwrap_err());
    assert!(e.contains("channel map") && !e.contains("motion record's header"), "{e}");
}

/// A motion record of a ship at rest, `rows` samples 1 s apart, with constant measured
/// forces (`measured_<name>` [N]).
fn write_calm_record(path: &std::path::Path, rows: usize, measured: &[(&str, f64)]) {
    let mut text = String::from("time,surge,heave,pitch,surge_vel,heave_vel,pitch_vel,surge_acc,heave_acc,pitch_acc");
    for (name, _) in measured {
        text.push_str(&format!(",measured_{name}"));
    }
    text.push('\n');
    for i in 0..rows {
        text.push_str(&format!("{i},0,0,0,0,0,0,0,0,0"));
        for (_, value) in measured {
            text.push_str(&format!(",{value}"));
        }
        text.push('\n');
    }
    std::fs::write(path, text).unwrap();
}

/// A review of traces shorter than one period of the band's lower edge (25 s) says nothing
/// (two samples have a cross-covariance of 1): refused by `review`, naming the length
/// needed; `run` on such a motion record gives its prediction and says why it has no
/// review.
#[test]
fn a_review_of_too_short_traces_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("a.csv"), "time,total_force\n0,1\n1,2\n").unwrap();
    std::fs::write(dir.path().join("b.csv"), "time,total_force\n0,5\n1,100\n").unwrap();
    let (ok, out, err) = hangoff(&["review", "--predicted", "a.csv", "--measured", "b.csv"], dir.path());
    assert!(!ok && out.is_empty() && err.contains("a review needs traces of at least 25 s (one period of the band's lower edge, and 3 samples); these span 1 s in 2 samples"), "{out}{err}");
    // A trace whose samples are not uniform is named at its line.
    std::fs::write(dir.path().join("c.csv"), "time,total_force\n0,1\n1,2\n2.5,1\n3,0\n").unwrap();
    let (ok, _, err) = hangoff(&["review", "--predicted", "c.csv", "--measured", "b.csv"], dir.path());
    assert!(!ok && err.contains("c.csv: time is not uniformly sampled: at line 4 it steps by 1.5 s, the mean interval is 1 s; resample it first"), "{err}");
    write_calm_record(&dir.path().join("short.csv"), 10, &[("total_force", 1.9e7)]);
    let reeving = root().join("vessels/audacia.toml");
    let (ok, _, err) = hangoff(&["run", reeving.to_str().unwrap(), "short.csv", "--set", "adjusted", "--report", "rep"], dir.path());
    assert!(ok && err.contains("note: no review: a review needs traces of at least 25 s") && err.contains("these span 9 s in 10 samples"), "{err}");
    let summary = std::fs::read_to_string(dir.path().join("rep").join("summary.json")).unwrap();
    assert!(summary.contains("no review: a review needs traces of at least 25 s"), "the report says it too");
}

/// A logger export written with semicolons (a spreadsheet in a European locale) is named
/// as such.
#[test]
fn a_semicolon_separated_logger_export_is_named_as_such() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root().join("data/logger/synthetic_audacia.csv")).unwrap();
    let semi: String = text.lines().take(200).map(|l| l.replace(',', ";") + "\n").collect();
    std::fs::write(dir.path().join("semi.csv"), semi).unwrap();
    let map = root().join("data/logger/synthetic_audacia.channels.toml");
    let (ok, _, err) = hangoff(&["preprocess", "semi.csv", "--channels", map.to_str().unwrap(), "-o", "x.csv"], dir.path());
    assert!(!ok && err.contains("semi.csv:1: malformed line: the fields are separated by semicolons; a logger export separates them by commas"), "{err}");
    assert!(!dir.path().join("x.csv").exists());
}

#[test]
fn preprocess_of_an_empty_export_names_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("empty.csv");
    std::fs::write(&log, "").unwrap();
    let map = root().join("data/logger/synthetic_audacia.channels.toml");
    let out = dir.path().join("motions.csv");
    let (ok, _, err) = hangoff(&["preprocess", log.to_str().unwrap(), "--channels", map.to_str().unwrap(), "-o", out.to_str().unwrap()], dir.path());
    assert!(!ok);
    assert!(err.contains("empty.csv"), "{err}");
    assert!(!out.exists());
}

#[test]
fn a_result_is_never_written_over_the_commands_own_input() {
    let dir = tempfile::tempdir().unwrap();
    let log = root().join("data/logger/synthetic_audacia.csv");
    let copy = dir.path().join("log.csv");
    std::fs::copy(&log, &copy).unwrap();
    let map = root().join("data/logger/synthetic_audacia.channels.toml");
    let before = std::fs::read(&copy).unwrap();
    let (ok, _, err) = hangoff(&["preprocess", "log.csv", "--channels", map.to_str().unwrap(), "-o", "./log.csv"], dir.path());
    assert!(!ok && err.contains("is also the logger export it is made from"), "{err}");
    assert_eq!(std::fs::read(&copy).unwrap(), before, "the export is untouched");
    // synth: the truth file may not be the logger export it writes beside it.
    let reeving = root().join("vessels/audacia.toml");
    let rao = root().join("data/rao/audacia_example.csv");
    let (ok, _, err) = hangoff(&["synth", reeving.to_str().unwrap(), "--rao", rao.to_str().unwrap(), "--hs", "1.5", "--tp", "11", "--duration", "60", "-o", "l.csv", "--truth", "l.csv"], dir.path());
    assert!(!ok && err.contains("l.csv: is also the truth; write the result to another file"), "{err}");
    assert!(!dir.path().join("l.csv").exists());
}

#[test]
fn run_refuses_a_peak_threshold_that_is_not_a_force() {
    // Checked with the other options, before the record is read or a model built.
    let dir = tempfile::tempdir().unwrap();
    let reeving = root().join("vessels/audacia.toml");
    let (ok, _, err) = hangoff(&["run", reeving.to_str().unwrap(), "m.csv", "--report", "rep", "--peak-threshold", "nan"], dir.path());
    assert!(!ok && err.contains("--peak-threshold NaN: must be a number of kN, 0 or more"), "{err}");
    assert!(!dir.path().join("rep").exists());
}

#[test]
fn logger_options_with_a_motion_record_are_refused_not_ignored() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("time,surge,heave,pitch\n");
    for i in 0..200 {
        text.push_str(&format!("{i},0,{},0\n", 0.1 * (0.6 * i as f64).sin()));
    }
    std::fs::write(dir.path().join("m.csv"), text).unwrap();
    let reeving = root().join("vessels/audacia.toml");
    for (flags, named) in [
        (&["--dt", "0.5"][..], "--dt applies"),
        (&["--band-high", "0.3", "--band-low", "0.05"][..], "--band-low, --band-high apply"),
        (&["--skip-malformed"][..], "--skip-malformed applies"),
        (&["--upsample", "4", "--dt", "2"][..], "--upsample, --dt apply"),
        // Given at their defaults they are given all the same (they were let through).
        (&["--dt", "1", "--band-low", "0.04"][..], "--dt, --band-low apply"),
        (&["--resample", "logger"][..], "--resample applies"),
    ] {
        let mut args = vec!["run", reeving.to_str().unwrap(), "m.csv", "--report", "rep"];
        args.extend_from_slice(flags);
        let (ok, _, err) = hangoff(&args, dir.path());
        assert!(!ok && err.contains(&format!("m.csv: a motion record is used as it was written; {named} to logger exports only")), "{flags:?}: {err}");
        assert!(!dir.path().join("rep").exists());
    }
}

#[test]
fn a_band_above_the_records_nyquist_frequency_is_clipped_there_also_when_upsampling() {
    // The bundled export resampled at 1 s has nothing above 0.5 Hz; upsampled, a band up to
    // 0.8 Hz would pass only the spline's artefacts there, so it is clipped to 0.5 Hz, with
    // a note: the same record as asked for with 0.5 Hz.
    let dir = tempfile::tempdir().unwrap();
    let log = root().join("data/logger/synthetic_audacia.csv");
    let map = root().join("data/logger/synthetic_audacia.channels.toml");
    let args = |high: &'static str, out: &'static str| vec!["preprocess".to_string(), log.display().to_string(), "--channels".into(), map.display().to_string(), "-o".into(), out.into(), "--upsample".into(), "4".into(), "--band-high".into(), high.into()];
    let run = |a: Vec<String>| hangoff(&a.iter().map(String::as_str).collect::<Vec<_>>(), dir.path());
    let (ok, _, err) = run(args("0.8", "high.csv"));
    assert!(ok, "{err}");
    assert!(err.contains("the band's upper edge 0.8 Hz is above the Nyquist frequency 0.5 Hz of the record resampled at 1 s, which upsampling adds nothing above: the band is 0.04-0.5 Hz"), "{err}");
    let (ok, _, err) = run(args("0.5", "nyquist.csv"));
    assert!(ok && !err.contains("Nyquist"), "up to the Nyquist frequency is fine, without a note: {err}");
    assert_eq!(std::fs::read(dir.path().join("high.csv")).unwrap(), std::fs::read(dir.path().join("nyquist.csv")).unwrap());
    // So `run` takes the default band at a coarse --dt, which it upsamples, and says so
    // in its report.
    let reeving = root().join("vessels/audacia.toml");
    let rep = dir.path().join("rep");
    let (ok, _, err) = hangoff(
        &["run", reeving.to_str().unwrap(), log.to_str().unwrap(), "--channels", map.to_str().unwrap(), "--set", "base", "--slack", "--dt", "3", "--report", rep.to_str().unwrap()],
        dir.path(),
    );
    assert!(ok, "{err}");
    let report = std::fs::read_to_string(rep.join("index.html")).unwrap();
    assert!(report.contains("the band&#39;s upper edge 0.2 Hz is above the Nyquist frequency 0.1667 Hz") || report.contains("the band's upper edge 0.2 Hz is above the Nyquist frequency 0.1667 Hz"), "{err}");
}

#[test]
fn a_step_or_factor_that_would_not_fit_in_memory_is_refused_and_said_once() {
    let dir = tempfile::tempdir().unwrap();
    let log = root().join("data/logger/synthetic_audacia.csv").display().to_string();
    let map = root().join("data/logger/synthetic_audacia.channels.toml").display().to_string();
    // The bundled export spans 0.012-3599.013 s: 3.6e12 points at 1 ns.
    let (ok, _, err) = hangoff(&["preprocess", &log, "--channels", &map, "-o", "m.csv", "--dt", "1e-9"], dir.path());
    let grid = "invalid grid: 0.012 s to 3599.0130000000004 s at a step of 0.000000001 s: that makes 3.5990e12 samples, more than the 2e7 this tool holds in memory (use a larger step)";
    assert!(!ok && err.contains(grid), "{err}");
    // The resampler's error is its own message's last part, and is said once.
    assert_eq!(err.matches("invalid grid").count(), 1, "{err}");
    // 3599 samples at 1 s upsampled 1e8 times; and 5000 times, 1.8e7 samples a channel (each
    // under the 2e7 a trace may hold, but 2.3e8 values with the 13 channels: that run took
    // 5 GB), refused before any of it is made.
    for (factor, samples) in [("100000000", "3.599e11"), ("5000", "1.800e7")] {
        let (ok, _, err) = hangoff(&["preprocess", &log, "--channels", &map, "-o", "m.csv", "--resample", "cubic", "--upsample", factor], dir.path());
        let says = format!("resampled at 1 s and upsampled {factor}x the record would hold {samples} samples of 13 channels");
        assert!(!ok && err.contains(&says) && err.contains("more than the 1e8 this tool holds for a record (use a larger --dt or a smaller --upsample)"), "{err}");
    }
    assert!(!dir.path().join("m.csv").exists());
}

/// A channel that goes quiet for minutes (a stopped logger, a misdated line) is filled by
/// the resampling with its last value: `preprocess` says so, naming the channel and when.
#[test]
fn a_long_gap_in_a_channel_is_pointed_out() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root().join("data/logger/synthetic_audacia.csv")).unwrap();
    // Heave's lines from 00:16:40 to 00:18:59 left out: 140 s without a sample.
    let quiet = |l: &&str| l.contains(".Heave,") && (l.contains("\"2015-01-05 00:16:") && l[l.find("00:16:").unwrap() + 6..].as_bytes()[0] >= b'4' || l.contains("\"2015-01-05 00:17:") || l.contains("\"2015-01-05 00:18:"));
    let kept: Vec<&str> = text.lines().filter(|l| !quiet(l)).collect();
    assert!(text.lines().count() - kept.len() > 130, "the test removes heave's lines");
    std::fs::write(dir.path().join("gap.csv"), kept.join("\n") + "\n").unwrap();
    let map = root().join("data/logger/synthetic_audacia.channels.toml");
    let (ok, _, err) = hangoff(&["preprocess", "gap.csv", "--channels", map.to_str().unwrap(), "-o", "m.csv"], dir.path());
    assert!(ok, "{err}");
    assert!(err.contains("gap.csv: channel `heave` has no sample for 14") && err.contains("from 2015-01-05 00:16:39") && err.contains("the resampling holds its last value"), "{err}");
    // The bundled export has no such gap, and nothing is said.
    let (ok, _, err) = hangoff(&["preprocess", root().join("data/logger/synthetic_audacia.csv").to_str().unwrap(), "--channels", map.to_str().unwrap(), "-o", "n.csv"], dir.path());
    assert!(ok && err.is_empty(), "{err}");
}

#[test]
fn review_reports_figures_it_cannot_compute_with_the_reason() {
    // Two short, flat-ish traces: no peak rises 190 kN above the mean, so the peak methods
    // cannot be computed, and the review says so instead of failing.
    let dir = tempfile::tempdir().unwrap();
    let mut p = String::from("time,total_force\n");
    let mut m = String::from("time,total_force\n");
    for i in 0..600 {
        let t = i as f64;
        p.push_str(&format!("{t},{}\n", 1.9e7 + 1e4 * (0.5 * t).sin()));
        m.push_str(&format!("{t},{}\n", 1.9e7 + 1.1e4 * (0.5 * t + 0.1).sin()));
    }
    std::fs::write(dir.path().join("p.csv"), p).unwrap();
    std::fs::write(dir.path().join("m.csv"), m).unwrap();
    let (ok, out, err) = hangoff(&["review", "--predicted", "p.csv", "--measured", "m.csv"], dir.path());
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    // A run's predictions.csv holds both, as measured_total_force and fl_total_force: it
    // reviews against itself to the same figures.
    let both: String = std::fs::read_to_string(dir.path().join("p.csv"))
        .unwrap()
        .lines()
        .zip(std::fs::read_to_string(dir.path().join("m.csv")).unwrap().lines())
        .enumerate()
        .map(|(i, (p, m))| if i == 0 { "time,measured_total_force,fl_total_force\n".to_string() } else { format!("{},{}\n", m, p.split_once(',').unwrap().1) })
        .collect();
    std::fs::write(dir.path().join("predictions.csv"), both).unwrap();
    let (ok, again, err) = hangoff(&["review", "--predicted", "predictions.csv", "--measured", "predictions.csv"], dir.path());
    assert!(ok, "{err}");
    assert_eq!(serde_json::from_str::<serde_json::Value>(&again).unwrap(), v);
    // A column the file has but not as measured_<column>: both sides would read it.
    let (ok, _, err) = hangoff(&["review", "--predicted", "predictions.csv", "--measured", "./predictions.csv", "--column", "fl_total_force"], dir.path());
    assert!(!ok && err.contains("predictions.csv: --predicted and --measured both read its column 'fl_total_force'"), "{err}");
    // Traces on different time bases: the message names both files and which is which.
    let late: String = std::fs::read_to_string(dir.path().join("m.csv")).unwrap().lines().enumerate().map(|(i, l)| if i == 0 { format!("{l}\n") } else { let (t, f) = l.split_once(',').unwrap(); format!("{},{f}\n", t.parse::<f64>().unwrap() + 0.5) }).collect();
    std::fs::write(dir.path().join("late.csv"), late).unwrap();
    let (ok, _, err) = hangoff(&["review", "--predicted", "p.csv", "--measured", "late.csv"], dir.path());
    assert!(!ok && err.contains("reviewing p.csv ('total_force') against late.csv ('total_force'): the traces are not on the same time base: start times 0 s (predicted) and 0.5 s (measured) differ"), "{err}");
    let reason = v["peak_amplitude_correlation"]["not_computed"]["reason"].as_str().or_else(|| v["peak_amplitude_correlation"]["reason"].as_str());
    assert!(reason.is_some(), "peak correlation should be 'not computed' with a reason: {}", v["peak_amplitude_correlation"]);
    assert!(v["standard_deviation"].to_string().contains("predicted"), "the other figures are computed");
    // With a threshold for forces of this size (--peak-threshold in kN) the peaks count: one
    // a period of 4 pi s in 600 s, each predicted one paired with the measured one 0.2 s
    // later, and sampled at 1 s each crest is read at most 0.25 rad of phase off, so the
    // mean amplitude difference lies between -1000 N (11 kN against 10 kN) and cos(0.25)
    // times that.
    let (ok, out, err) = hangoff(&["review", "--predicted", "p.csv", "--measured", "m.csv", "--peak-threshold", "5"], dir.path());
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["options"]["peak_threshold_above_mean"], 5000.0);
    assert_eq!((v["peaks"]["predicted"].as_u64(), v["peaks"]["paired"].as_u64()), (Some(48), Some(48)), "{}", v["peaks"]);
    let d = v["mean_peak_amplitude_difference"]["value"].as_f64().unwrap();
    assert!((-1000.0..=-1000.0 * 0.25f64.cos()).contains(&d), "{d}");
    let (ok, _, err) = hangoff(&["review", "--predicted", "p.csv", "--measured", "m.csv", "--peak-threshold=-1"], dir.path());
    assert!(!ok && err.contains("--peak-threshold -1: must be a number of kN, 0 or more"), "{err}");
    let (ok, _, err) = hangoff(&["review", "--predicted", "p.csv", "--measured", "m.csv", "--column", "phi"], dir.path());
    assert!(!ok && err.contains("no column phi"), "{err}");
    // A report goes into a new directory, or replaces an earlier report; a folder of the
    // user's own files, or the input file itself, is refused and left as it was.
    let (ok, _, err) = hangoff(&["review", "--predicted", "p.csv", "--measured", "m.csv", "--report", "rep"], dir.path());
    assert!(ok, "{err}");
    let (ok, _, err) = hangoff(&["review", "--predicted", "p.csv", "--measured", "m.csv", "--report", "rep"], dir.path());
    assert!(ok, "an earlier report is replaced: {err}");
    std::fs::write(dir.path().join("rep").join("notes.txt"), "mine").unwrap();
    let (ok, _, err) = hangoff(&["review", "--predicted", "p.csv", "--measured", "m.csv", "--report", "rep"], dir.path());
    assert!(!ok && err.contains("`notes.txt`"), "{err}");
    assert!(dir.path().join("rep").join("notes.txt").exists());
    let (ok, _, err) = hangoff(&["review", "--predicted", "p.csv", "--measured", "m.csv", "--report", "m.csv"], dir.path());
    assert!(!ok && err.contains("not a directory"), "{err}");
    assert!(std::fs::read_to_string(dir.path().join("m.csv")).unwrap().starts_with("time"));
    // An input the earlier report holds (as a run's report holds its predictions.csv): the
    // report would replace its folder and delete it; refused, the input kept.
    std::fs::remove_file(dir.path().join("rep").join("notes.txt")).unwrap();
    std::fs::copy(dir.path().join("p.csv"), dir.path().join("rep").join("predictions.csv")).unwrap();
    let manifest = dir.path().join("rep").join(".hangoff-report");
    let listed = std::fs::read_to_string(&manifest).unwrap();
    std::fs::write(&manifest, format!("{listed}predictions.csv\n")).unwrap();
    let (ok, _, err) = hangoff(&["review", "--predicted", "rep/predictions.csv", "--measured", "m.csv", "--report", "./rep"], dir.path());
    assert!(!ok && err.contains("it holds the predicted trace rep/predictions.csv, and a report replaces its folder whole, so the input would be deleted"), "{err}");
    assert!(dir.path().join("rep").join("predictions.csv").exists());
}

/// Load cells logged under names that are not the reeving's (`load_cell_<cable>`) are a
/// channel map to mend: `run` refuses before any model runs, naming the names it has and
/// the rule (it ran to the end and said "no review" in a note, with exit status 0).
#[test]
fn run_refuses_load_cells_named_otherwise_than_the_reevings_cables() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(root().join("data/logger/synthetic_audacia.csv"), dir.path().join("rec.csv")).unwrap();
    let map = std::fs::read_to_string(root().join("data/logger/synthetic_audacia.channels.toml")).unwrap();
    assert!(map.contains("name = \"load_cell_1\""));
    std::fs::write(dir.path().join("rec.channels.toml"), map.replace("name = \"load_cell_1\"", "name = \"load_cell_sb\"")).unwrap();
    let reeving = root().join("vessels/audacia.toml");
    let (ok, _, err) = hangoff(&["run", reeving.to_str().unwrap(), "rec.csv", "--set", "adjusted", "--report", "rep"], dir.path());
    assert!(!ok, "{err}");
    assert!(err.contains("lacks load cell(s) load_cell_1 of the reeving (it has: load_cell_sb,") && err.contains("measured load_cell_sb is no load cell of the reeving: a load cell's channel must be named load_cell_<cable> after the reeving file's cable names (load_cell_1, load_cell_2, load_cell_3, load_cell_4)"), "{err}");
    assert!(!dir.path().join("rep").exists());
}

/// One load cell missing among correctly named ones is a record without a review, not a
/// channel map to mend: the prediction runs and the note says which is missing.
#[test]
fn a_record_missing_one_load_cell_runs_without_a_review() {
    let dir = tempfile::tempdir().unwrap();
    write_calm_record(&dir.path().join("three.csv"), 60, &[("load_cell_1", 4.7e5), ("load_cell_2", 4.7e5), ("load_cell_3", 4.7e5)]);
    let reeving = root().join("vessels/audacia.toml");
    let (ok, _, err) = hangoff(&["run", reeving.to_str().unwrap(), "three.csv", "--set", "adjusted", "--report", "rep"], dir.path());
    assert!(ok && err.contains("note: no review: the record has no measured total_force and lacks load cell(s) load_cell_4 of the reeving"), "{err}");
    assert!(dir.path().join("rep").join("index.html").exists());
}

/// The measured total's mean against the model's: a factor g (load cells in t read as kN)
/// is said in a note; a few per cent is not.
#[test]
fn a_measured_mean_a_factor_off_the_models_is_noted() {
    use hangoff::pipeline::run::implausible_measured_mean;
    let model = 1.9e7;
    let measured = |mean: f64| vec![mean - 1e5, mean, mean + 1e5];
    let note = implausible_measured_mean(&measured(model / 9.81), model).expect("a factor g is noted");
    assert!(note.contains("The measured total force's mean, 1937 kN, is 0.102 times the model's 19000 kN: check the load cells' unit"), "{note}");
    assert!(implausible_measured_mean(&measured(1.5 * model), model).is_some());
    assert!(implausible_measured_mean(&measured(-model), model).is_some());
    for f in [0.7, 0.95, 1.0, 1.1, 1.45] {
        assert_eq!(implausible_measured_mean(&measured(f * model), model), None, "{f}");
    }
}

/// A motion record whose pitch column is in degrees (a ship pitching 5 degrees read as
/// 5 rad) is run, as a logger export with the same slip would be, with a note naming the
/// column and the unit; a pitch of 5 degrees given in radians gets none.
#[test]
fn a_motion_record_with_pitch_in_degrees_is_noted() {
    let dir = tempfile::tempdir().unwrap();
    let reeving = root().join("vessels/audacia.toml");
    for (name, pitch, noted) in [("degrees.csv", 5.0, true), ("radians.csv", 5f64.to_radians(), false)] {
        let mut text = String::from("time,surge,heave,pitch,surge_vel,heave_vel,pitch_vel,surge_acc,heave_acc,pitch_acc\n");
        for i in 0..60 {
            let (w, t) = (2.0 * std::f64::consts::PI / 10.0, i as f64);
            text.push_str(&format!("{i},0,0,{},0,0,{},0,0,{}\n", pitch * (w * t).sin(), pitch * w * (w * t).cos(), -pitch * w * w * (w * t).sin()));
        }
        std::fs::write(dir.path().join(name), text).unwrap();
        let (ok, _, err) = hangoff(&["run", reeving.to_str().unwrap(), name, "--set", "adjusted", "--report", &format!("rep_{name}")], dir.path());
        assert!(ok, "{err}");
        // The sampled sine's largest value: 5 sin(0.4 pi) at t = 1 s.
        let said = err.contains(&format!("{name}: column pitch reaches 4.7553 rad (272.5 degrees), beyond any pipelay operation: check its unit (degrees or radians)"));
        assert!(err.contains("column pitch reaches") == noted, "{name}: {err}");
        assert_eq!(said, noted, "{name}: {err}");
    }
}
