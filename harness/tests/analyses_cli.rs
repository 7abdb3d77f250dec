//! The analysis commands as a user runs them: output files, JSON, and every bad input
//! with its message.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root(p: &str) -> String {
    [env!("CARGO_MANIFEST_DIR"), "..", p].iter().collect::<PathBuf>().display().to_string()
}

fn hangoff(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_hangoff")).args(args).output().expect("run hangoff");
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

fn fails_with(args: &[&str], message: &str) {
    let (ok, out, err) = hangoff(args);
    assert!(!ok, "expected a failure for {args:?}, got\n{out}");
    assert!(err.contains(message), "{args:?}: expected '{message}' in\n{err}");
}

fn audacia() -> String {
    root("vessels/audacia.toml")
}

/// The evaluated model of a reeving file for a set (for figures the commands must print),
/// straight from the generator (the analyses refuse some of the files these tests make).
fn model_of(file: &str, set: Option<&str>) -> hangoff_linear::LinearModel {
    let reeving = hangoff_generator::Reeving::load(Path::new(file)).unwrap();
    reeving.linear_model(reeving.set(set).unwrap())
}

/// The static equilibrium's segment tensions and total force [N] (thesis eq. 7.66).
fn static_forces(model: &hangoff_linear::LinearModel) -> (Vec<f64>, f64) {
    let u = nalgebra::DVector::zeros(9);
    let q = hangoff_linear::statics::static_equilibrium(model, &u).unwrap();
    let qd = nalgebra::DVector::zeros(q.len());
    let segments = model.segments.iter().map(|s| s.eval(&q, &qd, &u)).collect();
    (segments, model.output("total_force").unwrap().eval(&q, &qd, &u))
}

fn rao() -> String {
    root("data/rao/audacia_example.csv")
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

#[test]
fn frf_writes_csv_plot_and_json() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("frf.csv").display().to_string();
    let svg = dir.path().join("frf.svg").display().to_string();
    let (ok, out, err) = hangoff(&["frf", &audacia(), "--set", "base", "--points", "50", "-o", &csv, "--plot", &svg]);
    assert!(ok, "{err}");
    assert!(out.contains("research question 2") && out.contains("research question 5"), "{out}");
    // The first mode as the library finds it (checked against the hand figure in
    // model_commands.rs), printed to four decimals.
    let grid = hangoff::analyses::frf::FrfGrid { points: 50, ..Default::default() };
    let f1 = hangoff::analyses::frf::compute_frf(&model_of(&audacia(), Some("base")), &grid).unwrap().modes[0].frequency_hz;
    let mode_1 = format!("mode  1  {f1:>8.4} Hz");
    assert!(out.contains(&mode_1), "{mode_1} in {out}");
    // The base set's stinger is overdamped (zeta 8.65, the damped system's, as `modes`
    // gives it): the amplification peaks at a sheave mode, which the answer names beside
    // the first.
    let answer = out.lines().find(|l| l.contains("answer: the system amplifies most at")).expect("an answer to question 2");
    let (_, modes, _) = hangoff(&["modes", &audacia(), "--set", "base", "--json"]);
    let zeta = serde_json::from_str::<serde_json::Value>(&modes).unwrap()[0]["damping_ratio"].as_f64().unwrap();
    assert!(zeta > 8.0, "{zeta}");
    assert!(answer.contains("Hz (near mode ") && answer.contains(&format!("; mode 1 (phi) at {f1:.4} Hz, damping ratio {zeta:.3e})")), "{answer}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "frequency_hz,output,input,magnitude,unit,phase_deg,real,imag");
    assert_eq!(lines.len(), 1 + 50 * 6 * 3);
    assert!(lines[1].starts_with("0.005,load_cell_1,surge,") && lines[3].contains(",pitch,") && lines[3].contains(",N/rad,"));
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
    let (ok, out, err) = hangoff(&["frf", &audacia(), "--set", "base", "--points", "20", "--json", "--rao", &rao(), "--hs", "2", "--tp", "9"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["natural_modes"].as_array().unwrap().len(), 45);
    assert_eq!(v["amplification"].as_array().unwrap().len(), 6 * 3);
    let shares = &v["sea_state_shares"][4];
    assert_eq!(shares["output"], "total_force");
    let s: f64 = shares["statistics"]["share"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).sum();
    assert!((s - 1.0).abs() < 1e-9);
    // The printed sea-state table gives forces in kN, as the JSON's newtons / 1000, with
    // the unit beside them (it printed newtons with no unit, under kN in question 5).
    let std_n = shares["statistics"]["std"].as_f64().unwrap();
    let (ok, out, err) = hangoff(&["frf", &audacia(), "--set", "base", "--points", "20", "--rao", &rao(), "--hs", "2", "--tp", "9"]);
    assert!(ok, "{err}");
    let line = out.lines().find(|l| l.trim_start().starts_with("total_force") && l.contains(" std ")).expect("the sea state's total_force line");
    let words: Vec<&str> = line.split_whitespace().collect();
    assert_eq!((words[1], words[3]), ("std", "kN"), "{line}");
    let std_kn: f64 = words[2].parse().unwrap();
    assert!((std_kn - std_n / 1e3).abs() <= 1e-4 * std_kn, "{line}: JSON std {std_n} N");
    assert!(line.contains(" kN^2)"), "{line}");
}

#[test]
fn uplift_prints_both_estimates_and_json() {
    let (ok, out, err) = hangoff(&["uplift", &audacia(), "--set", "adjusted_modal", "--rao", &rao(), "--hs", "3", "--tp", "9", "--threshold", "17000", "--duration", "1", "--monte-carlo", "20", "--mc-method", "spectral"]);
    assert!(ok, "{err}");
    assert!(out.contains("P(uplift), spectral") && out.contains("P(uplift), Monte Carlo") && out.contains("Wilson"), "{out}");
    // Named as the options name them, not by their Rust names.
    assert!(out.contains("gamma 3.3 (scaled to m0 = Hs^2/16) with RAOs") && out.contains("of 20 realisations (spectral, dt "), "{out}");
    let (ok, out, err) = hangoff(&["uplift", &audacia(), "--set", "adjusted_modal", "--rao", &rao(), "--hs", "3", "--tp", "9", "--threshold", "17000", "--duration", "1", "--json"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let p = v["spectral"]["probability"].as_f64().unwrap();
    assert!(p > 0.0 && p < 1.0, "{p}");
    assert_eq!(v["threshold_n"].as_f64().unwrap(), 17.0e6);
    assert!(v["monte_carlo"].is_null());
    // min_tension: the union bound is the reported probability, the governing segment's own
    // estimate is shown under its own label; both as in the JSON.
    let args = ["uplift", &audacia(), "--set", "adjusted_modal", "--rao", &rao(), "--hs", "3", "--tp", "9", "--threshold", "300", "--duration", "1", "--output", "min_tension"];
    let (ok, out, err) = hangoff(&args);
    assert!(ok, "{err}");
    let (ok, json, err) = hangoff(&[&args[..], &["--json"]].concat());
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let (union, governing) = (v["spectral"]["upper_bound"].as_f64().unwrap(), v["spectral"]["largest_segment"].as_f64().unwrap());
    assert!(governing > 0.0 && governing <= union && union <= 1.0, "{governing} {union}");
    assert!(out.contains(&format!("P(uplift), spectral     {union:>14.4e}   union bound over 48 segments (reported)")), "{out}");
    assert!(out.contains(&format!("P(segment below)        {governing:>14.4e}")), "{out}");
    assert_eq!(out.matches("P(uplift), spectral").count(), 1, "{out}");
}

#[test]
fn a_threshold_above_the_mean_gives_probability_one_with_a_note() {
    let (ok, out, err) = hangoff(&["uplift", &audacia(), "--set", "base", "--rao", &rao(), "--hs", "2", "--tp", "9", "--threshold", "20000", "--duration", "3"]);
    assert!(ok, "{err}");
    assert!(out.contains("P(uplift), spectral           1.0000e0"), "{out}");
    // The mean is the static hang-off force (a linear model in a zero-mean sea).
    let (_, mean) = static_forces(&model_of(&audacia(), Some("base")));
    let note = format!("note: the threshold 20000.000 kN is at or above the mean {:.3} kN", mean / 1e3);
    assert!(out.contains(&note) && out.contains("probability 1"), "{note} in {out}");
}

#[test]
fn bad_inputs_are_named() {
    let a = audacia();
    let r = rao();
    // Unknown output and parameter names.
    fails_with(
        &["uplift", &a, "--rao", &r, "--hs", "2", "--tp", "9", "--threshold", "17000", "--duration", "1", "--output", "load_cell_9"],
        "unknown output 'load_cell_9'; the model's outputs are: load_cell_1, load_cell_2, load_cell_3, load_cell_4, total_force, phi, min_tension",
    );
    fails_with(&["uplift", &a, "--rao", &r, "--hs", "2", "--tp", "9", "--threshold", "17000", "--duration", "1", "--output", "phi"], "uplift is about a force");
    let dir = tempfile::tempdir().unwrap();
    // A figure is SVG or PNG: another extension (it was written as SVG under that name) is
    // refused before any work, and nothing is written.
    for name in ["x.pdf", "x"] {
        let p = dir.path().join(name).display().to_string();
        fails_with(&["frf", &a, "--points", "10", "--plot", &p], &format!("--plot {p}: figures are written as SVG or PNG; give a file name ending in .svg or .png"));
        fails_with(
            &["operability", &a, "--rao", &r, "--hs-range", "1:2:2", "--tp-range", "7:9:2", "--threshold", "17000", "--duration", "1", "-o", &dir.path().join("op.csv").display().to_string(), "--plot", &p],
            "figures are written as SVG or PNG",
        );
        assert!(!dir.path().join(name).exists() && !dir.path().join("op.csv").exists());
    }
    let data = write(dir.path(), "m.csv", "time,surge,heave,pitch,total_force\n0,0,0,0,1\n1,0,0.1,0.001,2\n2,0,0,0,1\n3,0,-0.1,-0.001,0\n");
    fails_with(&["calibrate", &a, &data, "--fit", "K2_scale,Kx"], "unknown parameter 'Kx' (--fit); the parameters of");
    fails_with(&["calibrate", &a, &data, "--fit", "K2_scale", "--max-evaluations", "0"], "--max-evaluations 0: the fit needs at least one evaluation");
    fails_with(&["calibrate", &a, &data, "--set", "base", "--fit", "zeta_1"], "--fit item 'zeta_1': zeta_1 does not enter the model of");
    fails_with(&["calibrate", &a, &data, "--set", "base", "--fit", "zeta_1"], "(damping model viscous), so fitting it changes nothing");
    // The measured column: named like the output, or `measured_<output>` as `preprocess`
    // writes it; with neither, both names are in the message.
    let none = write(dir.path(), "none.csv", "time,surge,heave,pitch,force\n0,0,0,0,1\n1,0,0.1,0.001,2\n2,0,0,0,1\n3,0,-0.1,-0.001,0\n");
    fails_with(&["calibrate", &a, &none, "--fit", "K2_scale", "--band", "none"], "no measured column 'total_force' or 'measured_total_force' (columns: surge, heave, pitch, force)");
    let prefixed = write(dir.path(), "prefixed.csv", "time,surge,heave,pitch,measured_total_force\n0,0,0,0,1\n1,0,0.1,0.001,2\n2,0,0,0,1\n3,0,-0.1,-0.001,0\n");
    let (_, _, err) = hangoff(&["calibrate", &a, &prefixed, "--fit", "K2_scale", "--band", "none"]);
    assert!(!err.contains("no measured column"), "measured_total_force is taken: {err}");
    // A motion or the time is not a measured force (metres read as newtons).
    fails_with(&["calibrate", &a, &data, "--fit", "K2_scale", "--band", "none", "--measured", "surge"], "m.csv: column 'surge' is a ship motion (an input of the model), not a measured force");
    fails_with(&["calibrate", &a, &data, "--fit", "K2_scale", "--band", "none", "--measured", "time"], "m.csv: column 'time' is the time, not a measured force");
    fails_with(&["uncertainty", &a, &data, "--measured", "time"], "m.csv: column 'time' is the time, not a measured force");
    // A time column in milliseconds: samples 1000 "s" apart resolve no wave.
    let ms = write(dir.path(), "ms.csv", "time,surge,heave,pitch,total_force\n0,0,0,0,1\n1000,0,0.1,0.001,2\n2000,0,0,0,1\n3000,0,-0.1,-0.001,0\n");
    fails_with(&["sensitivity", &a, &ms], "ms.csv: line 3: a time step of 1000 s; ship motions need samples at most 12.5 s apart (is the time column in seconds?)");
    // A record too short for the derivatives' band names its file and column.
    fails_with(&["uncertainty", &a, &data], "m.csv: column surge: trace of 4 s (4 samples) is shorter than one period of the lower band edge");
    // A start-up skip far beyond the record is refused, not wrapped round to a small index
    // (the slice after it panicked).
    let rows: String = (0..100).map(|i| format!("{i},0,{},{}\n", 0.1 * (0.6 * i as f64).sin(), 1e-3 * (0.6 * i as f64).sin())).collect();
    let long = write(dir.path(), "long.csv", &format!("time,surge,heave,pitch,total_force\n{}", rows.replace("\n", ",1e6\n")));
    fails_with(&["uncertainty", &a, &long, "--skip", "1e300"], "long.csv: too few samples after skipping 1e300 s");
    fails_with(&["calibrate", &a, &long, "--fit", "K2_scale", "--skip", "1e300"], "long.csv: 100 samples leave fewer than 8 after skipping 1e300 s");
    // Options that mean nothing without the one they go with are refused, not ignored.
    fails_with(&["frf", &a, "--plot-output", "phi"], "the following required arguments were not provided");
    fails_with(&["uplift", &a, "--rao", &r, "--hs", "2", "--tp", "9", "--threshold", "17000", "--duration", "1", "--dt", "0.1"], "--monte-carlo");
    let sp = write(dir.path(), "sp.csv", "omega [rad/s],S [m^2 s/rad]\n0.5,0\n0.6,1\n0.7,0\n");
    fails_with(&["force-spectrum", &a, "--rao", &r, "--spectrum", &sp, "--gamma", "7"], "cannot be used with '--gamma <GAMMA>'");
    fails_with(&["uncertainty", &a, &data, "--temperature", "NaN"], "--temperature NaN: must be a number of degrees C between -50 and 100");
    fails_with(&["uncertainty", &a, &data, "--temperature", "1e6"], "--temperature 1000000: must be a number of degrees C between -50 and 100");
    fails_with(&["uncertainty", &a, &data, "--temperature=-300"], "--temperature -300: must be a number");
    fails_with(&["uncertainty", &a, &data, "--skip=-3"], "--skip = -3: must be a number of seconds, 0 or more");
    fails_with(&["uncertainty", &a, &data, "--output", "phi"], "uncertainty: phi is not a force; the measurement errors of table 5.1 are propagated to a load cell or total_force");
    fails_with(&["frf", &a, "--amplitudes", "surge=NaN"], "--amplitudes item 'surge=NaN': an amplitude must be a positive number");
    fails_with(&["frf", &a, "--amplitudes", "surge=-1"], "an amplitude must be a positive number");
    fails_with(&["frf", &a, "--amplitudes", "surge=1,surge=2"], "--amplitudes: 'surge' is given twice");
    fails_with(&["frf", &a, "--amplitudes", "surge=1deg"], "--amplitudes item 'surge=1deg': 'deg' is not a unit of surge; give it in m");
    fails_with(&["frf", &a, "--amplitudes", "pitch=2m"], "'m' is not a unit of pitch; give it in rad (the default) or deg");
    fails_with(&["frf", &a, "--amplitudes", "pitch=abc"], "--amplitudes item 'pitch=abc': 'abc' is not a number (with m, rad or deg after it, or none)");
    fails_with(&["frf", &a, "--amplitudes", "roll=1"], "--amplitudes: unknown motion 'roll'");
    // Sizes that would run for hours without adding accuracy.
    let (ok, _, err) = hangoff(&["uplift", &a, "--rao", &r, "--hs", "2", "--tp", "9", "--threshold", "17000", "--duration", "1", "--monte-carlo", "100001"]);
    assert!(!ok && err.trim() == "error: --monte-carlo 100001: at most 100000 realisations (they resolve a probability to within +-0.003 at 95 %; more only take longer)", "named once, without other flags: {err}");
    fails_with(&["uplift", &a, "--rao", &r, "--hs", "2", "--tp", "9", "--threshold", "17000", "--duration", "1", "--monte-carlo", "2", "--dt", "0"], "error: --dt 0: must be a positive number of seconds");
    fails_with(&["synth", &a, "--rao", &r, "--hs", "2", "--tp", "9", "--duration", "60", "--components", "100001", "-o", &dir.path().join("never.csv").display().to_string()], "100001 components: at most 100000");
    assert!(!dir.path().join("never.csv").exists());
    // A negative value taken for an option: clap's tip (`-- -1`) does not work for a value;
    // a stray positional number is not such a value.
    fails_with(&["modes", &a, "3"], "unexpected argument '3' found");
    fails_with(&["frf", &a, "--fmin", "-1"], "unexpected argument '-1': a negative value must be joined to its option with '=' (--option=-1)");
    fails_with(&["frf", &a, "--points", "2.5"], "invalid value '2.5' for '--points <POINTS>': not a whole number (0 or more)");
    fails_with(&["force-spectrum", &a, "--rao", &r, "--hs", "2", "--tp", "9", "--check-hours=-1"], "--check-hours -1: must be a number of hours");
    // Flags of a part not asked for are refused, not ignored.
    fails_with(&["force-spectrum", &a, "--rao", &r, "--hs", "2", "--tp", "9", "--seed", "3"], "--seed is the check record's: it goes with --check-hours h");
    let motions = write(dir.path(), "still.csv", "time,surge,heave,pitch\n0,0,0,0\n1,0,0,0\n2,0,0,0\n");
    let study = dir.path().join("study_never").display().to_string();
    fails_with(&["study", &a, &motions, "--report", &study, "--duration", "5"], "--duration is the uplift's and needs a sea state");
    assert!(!std::path::Path::new(&study).exists());
    fails_with(&["sensitivity", &a, "--rao", &r, "--hs", "2", "--tp", "9", "--output", "tension"], "unknown output 'tension'");
    fails_with(&["frf", &a, "--plot", "/tmp/x.svg", "--plot-output", "min_tension"], "only the linear outputs can be plotted");
    // Non-increasing RAO frequencies (the RAO reader's message, with file and line).
    let bad_rao = write(
        dir.path(),
        "rao.csv",
        "omega [rad/s],surge_amp [m/m],surge_phase [deg],heave_amp [m/m],heave_phase [deg],pitch_amp [deg/m],pitch_phase [deg]\n0.5,0.1,90,1,0,0.5,-90\n0.4,0.1,90,1,0,0.5,-90\n",
    );
    fails_with(&["uplift", &a, "--rao", &bad_rao, "--hs", "2", "--tp", "9", "--threshold", "17000", "--duration", "1"], "frequencies must be strictly increasing");
    // An RAO amplitude whose square overflows: refused, naming the output and the table,
    // instead of statistics of inf and NaN with exit code 0.
    let huge = write(
        dir.path(),
        "huge.csv",
        "omega [rad/s],surge_amp [m/m],surge_phase [deg],heave_amp [m/m],heave_phase [deg],pitch_amp [deg/m],pitch_phase [deg]\n0.05,0.1,90,1,0,0.5,-90\n0.6,0.1,90,1e200,0,0.5,-90\n3.0,0.1,90,1,0,0.5,-90\n",
    );
    fails_with(&["force-spectrum", &a, "--rao", &huge, "--hs", "2", "--tp", "9"], "the response spectrum of total_force is not finite (m0 = inf");
    fails_with(&["frf", &a, "--rao", &huge, "--hs", "2", "--tp", "9"], "huge.csv) or the wave spectrum holds values so large that their squares overflow");
    // An all-zero RAO: no response, so no motion governs it (it said "surge").
    let zero = write(
        dir.path(),
        "zero.csv",
        "omega [rad/s],surge_amp [m/m],surge_phase [deg],heave_amp [m/m],heave_phase [deg],pitch_amp [deg/m],pitch_phase [deg]\n0.05,0,0,0,0,0,0\n3.0,0,0,0,0,0,0\n",
    );
    let (ok, out, err) = hangoff(&["force-spectrum", &a, "--rao", &zero, "--hs", "2", "--tp", "9"]);
    assert!(ok && out.contains("governing motion: none") && !out.contains("governing motion: surge"), "{out}{err}");
    let one_row = write(dir.path(), "one.csv", "omega [rad/s],surge_amp [m/m],surge_phase [deg],heave_amp [m/m],heave_phase [deg],pitch_amp [deg/m],pitch_phase [deg]\n0.5,0.1,90,1,0,0.5,-90\n");
    fails_with(&["force-spectrum", &a, "--rao", &one_row, "--hs", "2", "--tp", "9"], "one.csv: the table has one row: RAOs are interpolated between frequencies, so at least two are needed");
    // A spectrum with no energy on the RAO's range.
    let swell = write(dir.path(), "s.csv", "omega [rad/s],S [m^2 s/rad]\n3.5,0\n4,1\n4.5,0\n");
    fails_with(&["uplift", &a, "--rao", &r, "--spectrum", &swell, "--threshold", "17000", "--duration", "1"], "has no energy in the RAO table's range [0.0500, 3.0000] rad/s");
    // A sea state the RAO table hardly covers (Tp 0.5 s: almost all its waves are shorter
    // than the table's 3 rad/s) is refused, not reported as no response and no uplift;
    // Tp 4 s leaves 5.9 % above the table (JONSWAP, integrated numerically), over the 5 %.
    let short = "lies outside the RAO table's range [0.0500, 3.0000] rad/s";
    fails_with(&["uplift", &a, "--rao", &r, "--hs", "4", "--tp", "0.5", "--threshold", "18900", "--duration", "3"], short);
    fails_with(&["force-spectrum", &a, "--rao", &r, "--hs", "2", "--tp", "4"], "5.9 % of the wave variance of JONSWAP Hs 2 m, Tp 4 s");
    let op = dir.path().join("op.csv").display().to_string();
    fails_with(&["operability", &a, "--rao", &r, "--hs-range", "1:3:3", "--tp-range", "0.5:2:3", "--threshold", "17500", "--duration", "3", "-o", &op], short);
    assert!(!std::path::Path::new(&op).exists(), "no table is written");
    // Zero grid points.
    fails_with(&["frf", &a, "--points", "0"], "--points = 0: a frequency grid needs at least 2 points");
    let csv = dir.path().join("t.csv").display().to_string();
    fails_with(&["operability", &a, "--rao", &r, "--hs-range", "1:4:0", "--tp-range", "6:12:4", "--threshold", "17000", "--duration", "3", "-o", &csv], "--hs-range points = 0: the grid needs at least one point");
    // Sizes that would not fit in memory are refused before anything is computed (they
    // used to end in an out-of-memory abort).
    fails_with(&["frf", &a, "--points", "100000001"], "--points = 100000001: at most 100000");
    fails_with(&["operability", &a, "--rao", &r, "--hs-range", "1:4:5000", "--tp-range", "6:12:4", "--threshold", "17000", "--duration", "3", "-o", &csv], "--hs-range points = 5000: at most 1000 per axis");
    fails_with(&["operability", &a, "--rao", &r, "--hs-range", "1:4:1", "--tp-range", "6:12:4", "--threshold", "17000", "--duration", "3", "-o", &csv], "--hs-range: one point from 1 to 4: give start = end for a single value, or more points");
    fails_with(&["operability", &a, "--rao", &r, "--hs-range", "2:2:3", "--tp-range", "6:12:4", "--threshold", "17000", "--duration", "3", "-o", &csv], "--hs-range: 3 points from 2 to the same value: give 1 point");
    assert!(!Path::new(&csv).exists(), "no table is written");
    // Every sea state of the grid acceptable (a threshold 8 MN below the mean): the limit
    // lies above the grid, which the answer says instead of naming the top Hs as the limit.
    let (ok, out, err) = hangoff(&["operability", &a, "--rao", &r, "--hs-range", "1:2:2", "--tp-range", "8:9:2", "--threshold", "11000", "--duration", "3", "-o", &csv]);
    assert!(ok, "{err}");
    assert!(out.contains("Tp   8.00 s: 2.000 m or more (the top of the grid)") && out.contains("Tp   9.00 s: 2.000 m or more (the top of the grid)"), "{out}");
    // A check record shorter than its start-up and five minutes: its statistics would come
    // from a handful of samples.
    fails_with(&["force-spectrum", &a, "--rao", &r, "--hs", "2", "--tp", "8", "--check-hours", "0.05"], "--check-hours 0.05: the check leaves out 267 s of start-up (10 periods of the slowest wave component, 0.2356 rad/s) and needs 300 s after it: give at least 0.157 h");
    // 1e6 h at the check's 0.22 s step: 1.64e10 samples.
    fails_with(&["force-spectrum", &a, "--rao", &r, "--hs", "2", "--tp", "8", "--check-hours", "1e6"], "--check-hours 1000000: duration [s] = 3600000000: at a step of");
    fails_with(&["force-spectrum", &a, "--rao", &r, "--hs", "2", "--tp", "8", "--check-hours", "1e6"], "more than the 2e7 this tool holds in memory");
    fails_with(&["uplift", &a, "--rao", &r, "--hs", "2", "--tp", "8", "--threshold", "17000", "--duration", "1e4", "--monte-carlo", "2"], "--duration 10000 h, --monte-carlo 2: duration [s] = 36000000: a realisation at a step of");
    let synth_out = dir.path().join("synth.csv").display().to_string();
    fails_with(&["synth", &a, "--rao", &r, "--hs", "2", "--tp", "8", "--duration", "1e9", "-o", &synth_out], "--duration 1000000000 s: the forces are computed every 0.05 s, and that makes 2.0000e10 samples");
    assert!(!Path::new(&synth_out).exists());
    // Missing sea-state options.
    fails_with(&["uplift", &a, "--rao", &r, "--tp", "9", "--threshold", "17000", "--duration", "1"], "a sea state needs --hs [m]");
    fails_with(&["uplift", &a, "--hs", "2", "--tp", "9", "--threshold", "17000", "--duration", "1"], "a sea state needs --rao FILE");
    fails_with(&["uplift", &a, "--rao", &r, "--hs", "2", "--tp", "9", "--threshold", "17000", "--duration", "0"], "--duration 0: must be a positive number of hours");
    fails_with(&["uplift", &a, "--rao", &r, "--hs", "2", "--tp", "9", "--gamma", "30", "--threshold", "17000", "--duration", "1"], "gamma = 30");
    fails_with(&["uplift", &a, "--rao", &r, "--hs", "2", "--tp", "9", "--threshold", "17000", "--duration", "1", "--monte-carlo", "0", "--mc-method", "spectral"], "--monte-carlo = 0");
    fails_with(&["uplift", &a, "--rao", &r, "--hs", "2", "--tp", "9", "--threshold", "17000", "--duration", "1", "--monte-carlo", "10", "--mc-method", "exact"], "unknown Monte Carlo method 'exact'");
    // A threshold is a tension.
    fails_with(&["uplift", &a, "--rao", &r, "--hs", "2", "--tp", "9", "--threshold=-5", "--duration", "1"], "--threshold -5: must be a tension in kN, 0 or more");
    // A method for realisations not asked for is a mistake, as --seed and --dt without them.
    fails_with(&["uplift", &a, "--rao", &r, "--hs", "2", "--tp", "9", "--threshold", "17000", "--duration", "1", "--mc-method", "spectral"], "--monte-carlo");
    fails_with(&["sensitivity", &a], "sensitivity needs a motion record (CSV) or a sea state");
    // Options that would mean nothing for the excitation given are refused, not ignored.
    fails_with(&["sensitivity", &a, "m.csv", "--gamma", "2"], "give either a motion record or a sea state (--rao, --hs, --tp, --gamma, --spectrum), not both");
    fails_with(&["sensitivity", &a, "--rao", &r, "--hs", "2", "--tp", "9", "--skip", "100"], "--skip applies to a motion record only, not to a sea state");
    fails_with(&["sensitivity", &a, "--rao", &r, "--hs", "2", "--tp", "9", "--band", "none", "--hold", "linear"], "--band, --hold apply to a motion record only");
    fails_with(&["sensitivity", &a, "--rao", &r, "--hs", "2", "--tp", "9", "--skip", "0", "--hold", "band-limited"], "--skip, --hold apply to a motion record only");
    // A trace that is not uniformly sampled, and a missing column.
    let trace = write(dir.path(), "f.csv", "time,total_force\n0,1\n1,2\n2.5,1\n3,0\n");
    fails_with(&["uplift-trace", &trace, "--threshold", "0.001"], "f.csv: samples are not uniformly spaced: at line 4 the time steps by 1.5 s from the row before");
    // A sample missing in a long trace is named where it is missing (against the mean
    // interval the first interval was named).
    let rows: String = (0..200).filter(|&i| i != 101).map(|i| format!("{i},{}\n", 1.0 + (0.3 * i as f64).sin())).collect();
    let gap = write(dir.path(), "gap.csv", &format!("time,total_force\n{rows}"));
    fails_with(&["uplift-trace", &gap, "--threshold", "0.001"], "samples are not uniformly spaced: at line 103 the time steps by 2 s from the row before, the record's usual interval is 1 s");
    // The same gap in a motion record, named by its line whether the derivatives are taken
    // from the displacements (three columns) or used as written (all nine: the interval
    // was checked later, and named by the sample's index).
    for nine in [false, true] {
        let rows: String = (0..200)
            .filter(|&i| i != 101)
            .map(|i| {
                let h = 0.1 * (0.6 * i as f64).sin();
                if nine { format!("{i},0,{h},0,0,0,0,0,0,0\n") } else { format!("{i},0,{h},0\n") }
            })
            .collect();
        let header = if nine { "time,surge,heave,pitch,surge_vel,heave_vel,pitch_vel,surge_acc,heave_acc,pitch_acc" } else { "time,surge,heave,pitch" };
        let m = write(dir.path(), "gap_motions.csv", &format!("{header}\n{rows}"));
        fails_with(&["sensitivity", &a, &m], "gap_motions.csv: samples are not uniformly spaced: at line 103 the time steps by 2 s from the row before");
    }
    fails_with(&["uplift-trace", &trace, "--column", "load", "--threshold", "1"], "no column 'load' (columns: total_force)");
    // Unknown set.
    fails_with(&["frf", &a, "--set", "nope"], "nope");
}

#[test]
fn trace_calibrate_sensitivity_and_uncertainty_run_from_files() {
    let dir = tempfile::tempdir().unwrap();
    // A 20-minute record of sinusoidal motions at 0.5 s: uncertainty and sensitivity only
    // need the motions.
    let mut text = String::from("time,surge,heave,pitch\n");
    for i in 0..2400 {
        let t = i as f64 * 0.5;
        let w = 2.0 * std::f64::consts::PI / 9.0;
        text.push_str(&format!("{t},{},{},{}\n", 0.3 * (w * t).sin(), 0.8 * (w * t + 0.4).sin(), 0.01 * (w * t + 1.1).sin()));
    }
    let motions = write(dir.path(), "motions.csv", &text);
    calibrate_recovers_a_known_factor_from_a_file(dir.path());
    let (ok, out, err) = hangoff(&["sensitivity", &audacia(), &motions, "--set", "base", "--skip", "100"]);
    assert!(ok, "{err}");
    assert!(out.contains("rank") && out.contains("K2"), "{out}");
    assert!(out.contains("base: std total_force ") && out.contains(" N, std "), "the output's std with its unit: {out}");
    let (ok, out, err) = hangoff(&["uncertainty", &audacia(), &motions, "--set", "base", "--skip", "100"]);
    assert!(ok, "{err}");
    assert!(out.contains("maximum input motions (maximum error)") && out.contains("accuracy band"), "{out}");
    let (ok, out, err) = hangoff(&["uncertainty", &audacia(), &motions, "--set", "base", "--json"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["predicted"].as_array().unwrap().len(), 3);
    // A force trace: a sinusoid around 1000 kN crossing 950 kN once per 10 s period.
    let mut f = String::from("time,total_force\n");
    for i in 0..4000 {
        let t = i as f64 * 0.25;
        f.push_str(&format!("{t},{}\n", 1.0e6 + 1.0e5 * (2.0 * std::f64::consts::PI * 0.1 * t).sin()));
    }
    let trace = write(dir.path(), "trace.csv", &f);
    let (ok, out, err) = hangoff(&["uplift-trace", &trace, "--threshold", "950", "--segments", "5"]);
    assert!(ok, "{err}");
    assert!(out.contains("counted down-crossings below 950 kN: 100") && out.contains("band-passed 0.04-0.2 Hz first (mean kept)"), "{out}");
    // Its header gives no unit: the values are taken as N, and it says so.
    assert!(err.contains("trace.csv: column 'total_force' gives no unit in its header ('total_force [N]'); its values are taken as N"), "{err}");
    let (ok, out, err) = hangoff(&["uplift-trace", &trace, "--threshold", "950", "--segments", "5", "--band", "none"]);
    assert!(ok && out.contains("as recorded (--band none)") && out.contains("below 950 kN: 100"), "{err}");
    fails_with(&["uplift-trace", &trace, "--threshold", "950", "--band", "0.3:0.1"], "--band '0.3:0.1': need 0 <= low < high");
    let (ok, out, err) = hangoff(&["force-spectrum", &audacia(), "--set", "adjusted_modal", "--rao", &rao(), "--hs", "2", "--tp", "9", "--check-hours", "0.5"]);
    assert!(ok, "{err}");
    assert!(out.contains("standard deviation") && out.contains("check: 0.5 h synthesised"), "{out}");
    // The spectrum table: each density's unit in its header, and the response density
    // integrates over omega to the m0 the command reports (trapezoids on its own grid).
    let dir = tempfile::tempdir().unwrap();
    for (output, header) in [("phi", "S_phi_rad2_s_rad"), ("total_force", "S_total_force_N2_s_rad")] {
        let table = dir.path().join(format!("{output}.csv"));
        let (ok, json, err) = hangoff(&["force-spectrum", &audacia(), "--rao", &rao(), "--hs", "2", "--tp", "9", "--output", output, "-o", table.to_str().unwrap(), "--json"]);
        assert!(ok, "{err}");
        let m0 = serde_json::from_str::<serde_json::Value>(&json).unwrap()["statistics"]["m0"].as_f64().unwrap();
        let text = std::fs::read_to_string(&table).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next().unwrap(), format!("omega_rad_s,f_hz,S_eta_m2_s_rad,{header}"));
        let rows: Vec<(f64, f64)> = lines.map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (v[0], v[3])
        }).collect();
        let integral: f64 = rows.windows(2).map(|w| 0.5 * (w[1].0 - w[0].0) * (w[0].1 + w[1].1)).sum();
        assert!((integral / m0 - 1.0).abs() < 0.01, "{output}: the table integrates to {integral}, m0 {m0}");
    }
}

/// `calibrate` as a user runs it: a file of motions (with their rates, so that nothing is
/// filtered) and a "measured" total force that the library predicted with K2 x 1.3 (base
/// set); the command, started from the file's K2, must fit the factor back (to 1e-3, the
/// library test's accuracy) and say it converged.
fn calibrate_recovers_a_known_factor_from_a_file(dir: &Path) {
    use hangoff::analyses::calibrate::{predict, MeasuredRecord};
    use hangoff::analyses::timedomain::{Derivatives, InputHold, MotionRecord};
    use hangoff::analyses::ModelSetup;
    let w = 2.0 * std::f64::consts::PI / 9.0;
    let (amp, phase) = ([0.3, 0.8, 0.01], [0.0, 0.4, 1.1]);
    let mut text = String::from("time,surge,heave,pitch,surge_vel,heave_vel,pitch_vel,surge_acc,heave_acc,pitch_acc\n");
    for i in 0..2400 {
        let t = i as f64 * 0.5;
        let x: Vec<f64> = (0..3).map(|c| amp[c] * (w * t + phase[c]).sin()).collect();
        let v: Vec<f64> = (0..3).map(|c| amp[c] * w * (w * t + phase[c]).cos()).collect();
        let a: Vec<f64> = x.iter().map(|x| -w * w * x).collect();
        let row: Vec<String> = std::iter::once(t).chain(x).chain(v).chain(a).map(|v| v.to_string()).collect();
        text.push_str(&(row.join(",") + "\n"));
    }
    let motions_only = write(dir, "calibrate_motions.csv", &text);
    let setup = ModelSetup::load(Path::new(&audacia()), Some("base")).unwrap();
    let motions = MotionRecord::read_csv(Path::new(&motions_only), Derivatives::AsWritten).unwrap();
    let mut truth = setup.values.clone();
    truth[setup.parameter_index("K2", "test").unwrap()] *= 1.3;
    let record = MeasuredRecord { motions, output: "total_force".into(), measured: vec![] };
    let measured = predict(&setup, &truth, &record, InputHold::BandLimited).unwrap();
    let with_measured: String = text
        .lines()
        .enumerate()
        .map(|(i, line)| if i == 0 { format!("{line},total_force [N]\n") } else { format!("{line},{}\n", measured[i - 1]) })
        .collect();
    let data = write(dir, "calibrate.csv", &with_measured);
    let (ok, out, err) = hangoff(&["calibrate", &audacia(), &data, "--set", "base", "--fit", "K2_scale", "--json"]);
    assert!(ok, "{err}");
    let r: serde_json::Value = serde_json::from_str(&out).unwrap();
    let factor = r["items"][0]["factor"].as_f64().unwrap();
    assert!((factor - 1.3).abs() < 1e-3, "K2 factor {factor}: {out}");
    assert_eq!(r["converged"].as_bool(), Some(true), "{out}");
    assert!(r["objective_after"].as_f64().unwrap() < 1e-6 * r["objective_before"].as_f64().unwrap(), "{out}");
}

/// A reeving file every analysis must refuse, naming the file: a geometry whose static
/// equilibrium has a rope pushing (the top block put below the lower one), and a sheave
/// mass far out of scale (1e-6 kg) whose modes cannot be resolved. `static` used to be the
/// only command to look, and the rest printed numbers (a "mean" of -18 252 kN) or an error
/// without the file that blamed the stiffness.
#[test]
fn every_analysis_refuses_a_model_it_cannot_describe_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(audacia()).unwrap();
    assert!(text.contains("C = [-133.208, 17.093]") && text.contains("m_sheave = { value = 1157.0"));
    let pushing = write(dir.path(), "pushing.toml", &text.replace("C = [-133.208, 17.093]", "C = [-133.208, -10.0]"));
    let light = write(dir.path(), "light.toml", &text.replace("m_sheave = { value = 1157.0", "m_sheave = { value = 1e-6"));
    let (pushing_segments, _) = static_forces(&model_of(&pushing, None));
    let most_negative = pushing_segments.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(most_negative < 0.0, "the geometry makes a rope push: {pushing_segments:?}");
    let pushes = format!("pushing.toml: at the static equilibrium a rope segment would push with {:.2} kN", most_negative / 1e3);
    let r = rao();
    for args in [
        vec!["frf", "FILE", "--json"],
        vec!["force-spectrum", "FILE", "--rao", &r, "--hs", "2", "--tp", "9"],
        vec!["uplift", "FILE", "--rao", &r, "--hs", "2", "--tp", "9", "--threshold", "17000", "--duration", "1"],
        vec!["sensitivity", "FILE", "--rao", &r, "--hs", "2", "--tp", "9"],
    ] {
        for (file, says) in [
            (&pushing, pushes.as_str()),
            (&light, "light.toml: numerical failure: the natural frequencies span too wide a range to resolve"),
        ] {
            let with: Vec<&str> = args.iter().map(|a| if *a == "FILE" { file.as_str() } else { a }).collect();
            fails_with(&with, says);
        }
    }
    fails_with(&["modes", &pushing], "pushing.toml: at the static equilibrium a rope segment would push");
    fails_with(&["matrices", &pushing], "pushing.toml: at the static equilibrium a rope segment would push");
}

/// A record without motion (or with its motion outside the band) leaves rounding in the
/// predicted force, some 1e-7 N: sensitivity and uncertainty refuse to rank or propagate
/// it (they printed "M2 +113 %" from it), as they refuse a sea state without response; a
/// measured column that does not vary is refused too.
#[test]
fn sensitivity_and_uncertainty_refuse_a_record_without_response() {
    let dir = tempfile::tempdir().unwrap();
    let a = audacia();
    let calm: String = (0..3600).map(|i| format!("{},0,0,0,1.9e7\n", i as f64 * 0.5)).collect();
    let calm = write(dir.path(), "calm.csv", &format!("time,surge,heave,pitch,measured_total_force\n{calm}"));
    fails_with(&["sensitivity", &a, &calm, "--set", "adjusted"], "total_force does not respond to this excitation (standard deviation");
    fails_with(&["uncertainty", &a, &calm, "--set", "adjusted"], "total_force does not respond to the motions of");
    // Moving, but the measured force constant.
    let moving = write(dir.path(), "moving.csv", &format!("time,surge,heave,pitch,measured_total_force\n{}", sine_rows(|_, _| ",1.9e7".into())));
    fails_with(&["uncertainty", &a, &moving, "--set", "adjusted", "--measured", "measured_total_force"], "the measured column 'measured_total_force' does not vary");
}

/// Ten minutes of surge, heave and pitch as 9 s sines every 0.5 s, CSV rows after `time`,
/// each followed by `extra(t, w)`.
fn sine_rows(extra: impl Fn(f64, f64) -> String) -> String {
    (0..1200)
        .map(|i| {
            let (t, w) = (i as f64 * 0.5, 2.0 * std::f64::consts::PI / 9.0);
            format!("{t},{},{},{}{}\n", 0.3 * (w * t).sin(), 0.8 * (w * t + 0.4).sin(), 0.01 * (w * t + 1.1).sin(), extra(t, w))
        })
        .collect()
}

/// `calibrate --peak-threshold` reaches the reviews before and after the fit (a load cell's
/// peaks never rise the thesis's 190 kN above its mean).
#[test]
fn calibrate_reviews_with_the_peak_threshold_given() {
    let dir = tempfile::tempdir().unwrap();
    let rows = sine_rows(|t, w| format!(",{}", 4.6e5 + 2e4 * (w * t).sin()));
    let data = write(dir.path(), "cell.csv", &format!("time,surge,heave,pitch,load_cell_1\n{rows}"));
    let a = audacia();
    let run = |extra: &[&str]| {
        let mut args = vec!["calibrate", a.as_str(), data.as_str(), "--set", "base", "--output", "load_cell_1", "--fit", "K2_scale", "--max-evaluations", "2", "--json"];
        args.extend_from_slice(extra);
        let (ok, out, err) = hangoff(&args);
        assert!(ok, "{err}");
        serde_json::from_str::<serde_json::Value>(&out).unwrap()
    };
    let default = run(&[]);
    assert_eq!(default["review_before"]["options"]["peak_threshold_above_mean"], 190e3);
    assert!(default["review_before"]["peak_amplitude_correlation"].get("not_computed").is_some(), "{}", default["review_before"]["peak_amplitude_correlation"]);
    let given = run(&["--peak-threshold", "10"]);
    for when in ["review_before", "review_after"] {
        assert_eq!(given[when]["options"]["peak_threshold_above_mean"], 10e3);
        // The measured crests, 20 kN above the mean, at t = 2.25 + 9 k s: 67 in 600 s.
        assert_eq!(given[when]["peaks"]["measured"].as_u64(), Some(67), "{}", given[when]["peaks"]);
    }
}

/// Headers may carry units, as `synth --truth` writes them (`heave [m]`): a file with the SI
/// units gives the same results as without, and one in other units is refused, naming the
/// column (nothing is converted: a pitch in degrees was read as radians).
#[test]
fn headers_with_units_are_read_and_other_units_refused() {
    let dir = tempfile::tempdir().unwrap();
    let rows = sine_rows(|_, _| String::new());
    let plain = write(dir.path(), "plain.csv", &format!("time,surge,heave,pitch\n{rows}"));
    let si = write(dir.path(), "si.csv", &format!("time [s],surge [m],heave [m],pitch [rad]\n{rows}"));
    let deg = write(dir.path(), "deg.csv", &format!("time [s],surge [m],heave [m],pitch [deg]\n{rows}"));
    let run = |file: &str| hangoff(&["uncertainty", &audacia(), file, "--set", "base", "--skip", "100", "--json"]);
    let (ok, a, err) = run(&plain);
    assert!(ok, "{err}");
    let (ok, b, err) = run(&si);
    assert!(ok && a == b, "{err}");
    fails_with(&["uncertainty", &audacia(), &deg, "--set", "base"], "deg.csv, line 1, column 'pitch': is in 'deg'; it must be in rad (nothing is converted)");
    // A force trace in kN is not taken for one in N.
    let trace: String = (0..400).map(|i| format!("{},{}\n", i as f64 * 0.25, 1.0e6 + 1.0e5 * (0.2 * std::f64::consts::PI * i as f64 * 0.25).sin())).collect();
    let newton = write(dir.path(), "n.csv", &format!("time [s],total_force [N]\n{trace}"));
    let (ok, out, err) = hangoff(&["uplift-trace", &newton, "--threshold", "950", "--segments", "2", "--band", "none"]);
    assert!(ok && out.contains("below 950 kN: 10") && !err.contains("gives no unit"), "{out} {err}");
    let kilo = write(dir.path(), "kn.csv", &format!("time [s],total_force [kN]\n{trace}"));
    fails_with(&["uplift-trace", &kilo, "--threshold", "950"], "kn.csv, line 1, column 'total_force': is in 'kN'; it must be in N");
}

#[test]
fn a_command_that_fails_on_one_output_leaves_none_of_them() {
    let dir = tempfile::tempdir().unwrap();
    let (a, r) = (audacia(), rao());
    let missing = dir.path().join("no-such-dir");
    let at = |name: &str| dir.path().join(name).display().to_string();
    // frf: the table, then a figure whose directory does not exist.
    fails_with(&["frf", &a, "-o", &at("f.csv"), "--plot", &missing.join("f.svg").display().to_string()], "no-such-dir/f.svg: cannot be written: the folder ");
    // synth: the logger export and its channel map, then a truth file that cannot be made.
    let truth = missing.join("truth.csv").display().to_string();
    fails_with(&["synth", &a, "--rao", &r, "--hs", "1.5", "--tp", "11", "--duration", "60", "-o", &at("l.csv"), "--truth", &truth], "truth.csv: cannot be written: the folder ");
    let left: Vec<String> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(left.is_empty(), "nothing written, no temporary left: {left:?}");
    // A target that exists and is not a regular file is refused, not replaced.
    let sub = at("sub");
    std::fs::create_dir(&sub).unwrap();
    fails_with(&["frf", &a, "-o", &sub], "exists and is not a regular file");
    assert!(std::path::Path::new(&sub).is_dir());
    // A written result is an ordinary file with the permissions any new file of the user's
    // gets: readable by others with the usual umask 022, private with 077 (not a temporary
    // file's 0600 whatever the umask).
    #[cfg(unix)]
    for (umask, expected) in [(0o022, 0o644), (0o077, 0o600)] {
        use std::os::unix::fs::PermissionsExt;
        use std::os::unix::process::CommandExt;
        let target = at(&format!("f{umask:o}.csv"));
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_hangoff"));
        cmd.args(["frf", &a, "-o", &target]);
        // SAFETY: only umask(2), async-signal-safe, between fork and exec.
        unsafe {
            cmd.pre_exec(move || {
                libc::umask(umask);
                Ok(())
            });
        }
        let out = cmd.output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        assert_eq!(std::fs::metadata(&target).unwrap().permissions().mode() & 0o777, expected, "umask {umask:o}");
    }
}

/// A result may not be one of the command's inputs (the reeving file, the RAO table, ...),
/// nor the same file as another of its results: refused before anything is computed, and
/// the input is left as it was. (`force-spectrum -o` onto the reeving file replaced it with
/// the spectrum table.)
#[test]
fn a_result_is_never_written_over_an_input_or_another_result() {
    let dir = tempfile::tempdir().unwrap();
    let copy = |from: &str, name: &str| {
        let p = dir.path().join(name);
        std::fs::copy(from, &p).unwrap();
        p.display().to_string()
    };
    let (a, r) = (copy(&audacia(), "a.toml"), copy(&rao(), "r.csv"));
    let before = |p: &str| std::fs::read(p).unwrap();
    let (a0, r0) = (before(&a), before(&r));
    let s = dir.path().join("s.csv").display().to_string();
    std::fs::write(&s, "omega [rad/s],S [m^2 s/rad]\n0.5,0\n0.6,1\n0.7,0\n").unwrap();
    let s0 = before(&s);
    let svg = dir.path().join("z.svg").display().to_string();
    fails_with(&["force-spectrum", &a, "--rao", &r, "--hs", "2", "--tp", "8", "-o", &a], "a.toml: is also the reeving file; write the result to another file");
    fails_with(&["force-spectrum", &a, "--rao", &r, "--spectrum", &s, "-o", &s], "s.csv: is also the wave spectrum");
    fails_with(&["frf", &a, "--rao", &r, "--hs", "2", "--tp", "8", "-o", &r], "r.csv: is also the RAO table");
    fails_with(&["frf", &a, "-o", &svg, "--plot", &svg], "z.svg: is also the plot");
    fails_with(&["operability", &a, "--rao", &r, "--hs-range", "1:2:2", "--tp-range", "8:9:2", "--threshold", "17000", "--duration", "3", "-o", &r], "r.csv: is also the RAO table");
    fails_with(&["operability", &a, "--rao", &r, "--hs-range", "1:2:2", "--tp-range", "8:9:2", "--threshold", "17000", "--duration", "3", "-o", &svg, "--plot", &svg], "z.svg: is also the plot");
    fails_with(&["synth", &a, "--rao", &r, "--hs", "2", "--tp", "8", "--duration", "10", "-o", &r], "r.csv: is also the RAO table");
    fails_with(&["synth", &a, "--rao", &r, "--hs", "2", "--tp", "8", "--duration", "10", "-o", &svg, "--channel-map", &a], "a.toml: is also the reeving file");
    fails_with(&["build-fmu", &a, "-o", &a], "a.toml: is also the reeving file");
    // Another spelling of the same path is the same file.
    let dotted = dir.path().join(".").join("a.toml").display().to_string();
    fails_with(&["frf", &a, "-o", &dotted], "is also the reeving file");
    assert_eq!((before(&a), before(&r), before(&s)), (a0, r0, s0), "the inputs are as they were");
    assert!(!std::path::Path::new(&svg).exists());
}

/// `build-fmu` finds out that its .fmu cannot be written before it builds (the check came
/// after minutes of compiling): from a workspace whose fmu crate cannot build at all, the
/// message is the output's, and a missing folder below a writable one is no obstacle up
/// to the build (it is created when the archive is written).
#[test]
fn build_fmu_refuses_an_unwritable_output_before_building() {
    let dir = tempfile::tempdir().unwrap();
    let workspace = dir.path().join("ws");
    std::fs::create_dir_all(workspace.join("fmu")).unwrap();
    std::fs::write(workspace.join("fmu/Cargo.toml"), "this is not a manifest\n").unwrap();
    std::fs::write(workspace.join("Cargo.toml"), "this is not a manifest either\n").unwrap();
    let file = dir.path().join("plain.txt");
    std::fs::write(&file, "").unwrap();
    let ws = workspace.display().to_string();
    let under_file = file.join("x.fmu").display().to_string();
    fails_with(&["build-fmu", &audacia(), "-o", &under_file, "--workspace", &ws], &format!("{under_file}: cannot be written: {} is a file, not a folder", file.display()));
    // Past the check, the broken workspace is what stops it: no folder made, no archive.
    let missing = dir.path().join("new/x.fmu").display().to_string();
    let (ok, _, err) = hangoff(&["build-fmu", &audacia(), "-o", &missing, "--workspace", &ws]);
    assert!(!ok && !err.contains("cannot be written"), "{err}");
    assert!(!dir.path().join("new").exists(), "nothing written before the build");
}

#[test]
fn missing_derivatives_are_taken_band_passed_by_default() {
    use hangoff::analyses::timedomain::{Derivatives, MotionRecord};
    use hangoff::master::TimeTable;
    use hangoff::signal::filter::Band;
    // Pitch only: three wave components over a record that is not a whole number of their
    // periods (as a logged one never is), rounded to the 0.01 degree resolution of the
    // thesis's motion sensor (table 5.1).
    let n = 2048;
    let comps = [(0.004, 0.0977, 0.3), (0.007, 0.0871, 1.1), (0.003, 0.1463, 2.0)]; // (rad, Hz, phase)
    let step = 0.01f64.to_radians();
    let exact = |t: f64| -> (f64, f64) {
        comps.iter().fold((0.0, 0.0), |(p, a), &(amp, f, ph)| {
            let w = 2.0 * std::f64::consts::PI * f;
            (p + amp * (w * t + ph).sin(), a - amp * w * w * (w * t + ph).sin())
        })
    };
    let time: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let pitch: Vec<f64> = time.iter().map(|&t| (exact(t).0 / step).round() * step).collect();
    let zeros = vec![0.0; n];
    let table = TimeTable::from_columns(time.clone(), vec![("surge", zeros.clone()), ("heave", zeros), ("pitch", pitch)]).unwrap();
    // The acceleration's rms error over the middle of the record, relative to its rms.
    let error = |d: Derivatives| {
        let r = MotionRecord::from_table(&table, d).unwrap();
        let mid = n / 10..n - n / 10;
        let e: f64 = mid.clone().map(|i| (r.inputs[i][8] - exact(time[i]).1).powi(2)).sum();
        let a: f64 = mid.map(|i| exact(time[i]).1.powi(2)).sum();
        (e / a).sqrt()
    };
    let (filtered, unfiltered) = (error(Derivatives::BandPassed(Band::default())), error(Derivatives::AsWritten));
    // Unfiltered, the rounding noise is amplified by (2 pi f)^2 up to the Nyquist frequency
    // and the record's end jump rings through the whole record.
    assert!(filtered < 0.03 && unfiltered > 2.0 * filtered, "rms error band-passed {filtered}, unfiltered {unfiltered}");

    // The commands take missing derivatives band-passed unless told `--band none`.
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("time,surge,heave,pitch\n");
    for (t, p) in time.iter().zip(table.column("pitch").unwrap()) {
        text.push_str(&format!("{t},0,0,{p}\n"));
    }
    let bare = write(dir.path(), "bare.csv", &text);
    let a = audacia();
    let run = |file: &str, extra: &[&str]| -> String {
        let mut args = vec!["sensitivity", a.as_str(), file, "--set", "base", "--skip", "200", "--json"];
        args.extend_from_slice(extra);
        let (ok, out, err) = hangoff(&args);
        assert!(ok, "{err}");
        out
    };
    let default = run(&bare, &[]);
    assert_eq!(default, run(&bare, &["--band", "0.04:0.2"]));
    let unfiltered = run(&bare, &["--band", "none"]);
    assert_ne!(default, unfiltered);

    // A record with all nine columns is used as written; a band, or `none`, replaces its
    // derivative columns (here zeros) as it fills a bare record's.
    let mut text = String::from("time,surge,heave,pitch,surge_vel,heave_vel,pitch_vel,surge_acc,heave_acc,pitch_acc\n");
    for (t, p) in time.iter().zip(table.column("pitch").unwrap()) {
        text.push_str(&format!("{t},0,0,{p},0,0,0,0,0,0\n"));
    }
    let full = write(dir.path(), "full.csv", &text);
    let strip = |json: &str| json.replace(&full, "").replace(&bare, "");
    assert_eq!(strip(&run(&full, &["--band", "none"])), strip(&unfiltered));
    assert_eq!(strip(&run(&full, &["--band", "0.04:0.2"])), strip(&default));
    assert_ne!(strip(&run(&full, &[])), strip(&unfiltered), "the zero derivatives as written");
}

#[test]
fn synth_names_every_file_it_wrote() {
    let dir = tempfile::tempdir().unwrap();
    let at = |name: &str| dir.path().join(name).display().to_string();
    let (ok, _, err) = hangoff(&["synth", &audacia(), "--rao", &rao(), "--hs", "1.5", "--tp", "11", "--duration", "60", "-o", &at("l.csv"), "--truth", &at("t.csv")]);
    assert!(ok, "{err}");
    assert!(err.contains(&format!("wrote {}, {} and {}", at("l.csv"), at("l.channels.toml"), at("t.csv"))), "{err}");
    for name in ["l.csv", "l.channels.toml", "t.csv"] {
        assert!(dir.path().join(name).is_file(), "{name}");
    }
}
