//! `hangoff study`: on the bundled synthetic record (data/README.md) the report answers the
//! five research questions with the numbers the individual commands give, and those
//! numbers agree with independent derivations; bad input leaves no report behind.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

fn root(p: &str) -> String {
    let p: PathBuf = [env!("CARGO_MANIFEST_DIR"), "..", p].iter().collect();
    p.to_str().unwrap().to_string()
}

fn hangoff(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hangoff")).args(args).output().unwrap()
}

fn ok(args: &[&str]) -> String {
    let out = hangoff(args);
    assert!(out.status.success(), "hangoff {args:?} failed:\n{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

fn json(text: &str) -> Value {
    serde_json::from_str(text).unwrap()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// A CSV column by header name.
fn column(path: &Path, name: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header.iter().position(|h| *h == name || h.starts_with(&format!("{name} ["))).unwrap_or_else(|| panic!("no {name} in {header:?}"));
    lines.map(|l| l.split(',').nth(k).unwrap().parse().unwrap()).collect()
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    (m, (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt())
}

#[test]
fn study_of_the_bundled_record_answers_the_five_questions() {
    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("study");
    let (reeving, logger, rao) = (root("vessels/audacia.toml"), root("data/logger/synthetic_audacia.csv"), root("data/rao/audacia_example.csv"));
    let stdout = ok(&[
        "study", &reeving, &logger, "--set", "adjusted", "--report", report.to_str().unwrap(),
        "--rao", &rao, "--hs", "1.5", "--tp", "11", "--threshold", "17500", "--duration", "3",
    ]);
    assert!(stdout.contains("(13 figures;"), "{stdout}");
    let html = std::fs::read_to_string(report.join("index.html")).unwrap();
    let s = json(&std::fs::read_to_string(report.join("summary.json")).unwrap());
    let kn = |x: f64| x / 1e3;
    // Every question has an answer with its figures, and every figure was drawn.
    for k in 1..=5 {
        let head = format!("Question {k} (");
        let note = html.split("<p class=\"note\">").find(|p| p.starts_with(&head)).unwrap_or_else(|| panic!("no answer to question {k}"));
        assert!(note.contains(" Figure"), "question {k} cites no figure: {note}");
        assert!(html.contains(&format!(". Question {k}: ")), "no figure of question {k}");
    }
    assert!(html.contains("None: every figure was computed and drawn."));
    assert_eq!(html.matches("<svg").count(), 13);

    // The record analysed: the measured total force is 10 x the four load cells (thesis
    // eq. 7.68), and its mean and std those of synth's exact truth. What may differ: the
    // load cells' noise (sigma 0.15 % of some 470 kN a cell, 14 kN on the total) averages to
    // 0.25 kN over the hour's 3600 samples (the mean: within 1 kN, four standard errors), and
    // of its variance at most the band-pass's share (0.16 of the 0.5 Hz Nyquist band) is
    // left, 63 kN^2, which moves a 279 kN std by 0.11 kN; the band-pass also takes the
    // truth's own content outside 0.04-0.2 Hz (allowed: 1 kN on the std, 0.35 %).
    let record = report.join("record.csv");
    let measured = column(&record, "measured_total_force");
    let cells: Vec<Vec<f64>> = (1..=4).map(|c| column(&record, &format!("measured_load_cell_{c}"))).collect();
    for i in (0..measured.len()).step_by(97) {
        assert!(rel(measured[i], 10.0 * (cells[0][i] + cells[1][i] + cells[2][i] + cells[3][i])) < 1e-12);
    }
    let (m_mean, m_std) = mean_std(&measured);
    let (t_mean, t_std) = mean_std(&column(Path::new(&root("data/logger/synthetic_audacia.truth.csv")), "total_force"));
    assert!((kn(m_mean) - kn(t_mean)).abs() < 1.0 && (kn(m_std) - kn(t_std)).abs() < 1.0, "measured {m_mean} {m_std}, truth {t_mean} {t_std}");
    let q1 = &s["q1"];
    assert!(rel(f(&q1["measured_std"]), m_std) < 1e-9 && rel(f(&q1["measured_mean"]), m_mean) < 1e-12);

    // Question 1: the FMU and RL reviews are those of `hangoff run`; the exact truth of
    // the synthetic record (FL adjusted, propagated exactly) has a std the FL predictions
    // meet within 1 %, and the direct integrator meets the FMU within 0.5 %.
    let run_dir = dir.path().join("run");
    ok(&["run", &reeving, &logger, "--set", "adjusted", "--report", run_dir.to_str().unwrap()]);
    let run = json(&std::fs::read_to_string(run_dir.join("summary.json")).unwrap());
    let model = |name: &str| q1["models"].as_array().unwrap().iter().find(|m| m["name"] == name).unwrap_or_else(|| panic!("no model {name}")).clone();
    for (name, key) in [("FL (FMU)", "review_fl"), ("RL", "review_rl")] {
        let want = f(&run[key]["standard_deviation"]["value"]["predicted"]);
        let got = model(name);
        assert!(rel(f(&got["std"]), want) < 1e-12, "{name}: {} against `hangoff run` {want}", got["std"]);
        assert!(rel(f(&got["cross_covariance"]), f(&run[key]["cross_covariance"]["value"]["best_value"])) < 1e-12);
        assert!(html.contains(&format!("{name}: mean {:.1} kN, std {:.1} kN", kn(f(&got["mean"])), kn(want))), "{name} not in the report");
    }
    let (_, truth_std) = mean_std(&column(Path::new(&root("data/logger/synthetic_audacia.truth.csv")), "total_force"));
    for name in ["FL (FMU)", "FL direct"] {
        assert!(rel(f(&model(name)["std"]), truth_std) < 0.01, "{name}: {} against the truth {truth_std}", model(name)["std"]);
    }
    assert!(rel(f(&model("FL direct")["std"]), f(&model("FL (FMU)")["std"])) < 0.005);
    assert_eq!(q1["modal_set"], "set adjusted_modal");
    let best = q1["best"].as_str().unwrap();
    let smallest = q1["models"].as_array().unwrap().iter().min_by(|a, b| f(&a["std_relative_difference"]).abs().total_cmp(&f(&b["std_relative_difference"]).abs())).unwrap();
    assert_eq!(best, smallest["name"]);
    assert!(html.contains(&format!("By the standard deviation the most accurate is {best}.")));

    // Question 2: `hangoff frf`'s first mode; far below it the force follows the motion
    // quasi-statically, the DAF of a one-degree-of-freedom oscillator 1/(1 - (f/f1)^2)
    // to within 1e-3 at each motion's peak frequency in the wave band.
    let frf = json(&ok(&["frf", &reeving, "--set", "adjusted", "--json"]));
    let q2 = &s["q2"];
    let f1 = f(&frf["natural_modes"][0]["frequency_hz"]);
    assert!(rel(f(&q2["first_mode_hz"]), f1) < 1e-12);
    for c in 0..3 {
        let fp = f(&q2["motion_peak_hz"][c]);
        assert!((0.04..=0.2).contains(&fp), "motion {c} peaks at {fp} Hz");
        let sdof = 1.0 / (1.0 - (fp / f1).powi(2));
        assert!((f(&q2["daf_at_motion_peak"][c]) - sdof).abs() < 1e-3, "motion {c}: DAF {} against {sdof}", q2["daf_at_motion_peak"][c]);
    }
    assert!(html.contains("the response is quasi-static"));

    // Question 3 as `hangoff uncertainty` gives it on the same record; scaling a trace by
    // 1 +- e scales its std by the same factor, so the measured band is e x the measured std.
    let unc = json(&ok(&["uncertainty", &reeving, record.to_str().unwrap(), "--set", "adjusted", "--measured", "measured_total_force", "--json"]));
    let q3 = &s["q3"];
    for k in 0..3 {
        assert!(rel(f(&q3["predicted"][k]["std"]), f(&unc["predicted"][k]["std"])) < 1e-12);
    }
    assert!(rel(f(&q3["total_band"]), f(&unc["total_band"])) < 1e-12);
    assert!(rel(f(&q3["measured_band"]), 0.003 * m_std) < 1e-9, "{}", q3["measured_band"]);
    assert!(html.contains(&format!("the accuracy band is {:.2} kN", kn(f(&unc["total_band"])))));

    // Question 4 as `hangoff sensitivity` ranks it on the same record; to first order in
    // the fraction, reducing every motion by 2 % reduces the force std by 2 %, so the three
    // motion changes add to -2 % (within the second-order term, 0.02^2).
    let sens = json(&ok(&["sensitivity", &reeving, record.to_str().unwrap(), "--set", "adjusted", "--json"]));
    let (a, b) = (s["q4"]["ranking"].as_array().unwrap(), sens["ranking"].as_array().unwrap());
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert_eq!(x["name"], y["name"]);
        assert!((f(&x["output_change"]) - f(&y["output_change"])).abs() < 1e-12);
    }
    let top = b.iter().find(|e| e["varied"] == "Parameter").unwrap();
    assert_eq!(s["q4_most_influential"], top["name"]);
    assert!(html.contains(&format!("{} {:+.3} %", top["name"].as_str().unwrap(), 100.0 * f(&top["output_change"]))));
    let motions: f64 = b.iter().filter(|e| e["varied"] == "Motion").map(|e| f(&e["output_change"])).sum();
    assert!((motions + 0.02).abs() < 4e-4, "motion changes add to {motions}");

    // Question 5: pitch governs (thesis 7.11.2); each motion alone gives less than all
    // together would with the others in phase (sum of the stds), and the sensitivity
    // numbers are question 4's.
    let q5 = &s["q5"];
    assert_eq!(q5["governing"], "pitch");
    let alone: Vec<f64> = (0..3).map(|c| f(&q5["std_alone"][c])).collect();
    assert!(alone[2] > alone[1] && alone[1] > alone[0]);
    assert!(f(&model("FL direct")["std"]) <= alone.iter().sum::<f64>());
    for (c, name) in ["surge", "heave", "pitch"].iter().enumerate() {
        let e = b.iter().find(|e| e["name"] == *name).unwrap();
        assert!((f(&q5["sensitivity"][c]) - f(&e["output_change"])).abs() < 1e-12);
    }

    // The sea state's uplift probability is `hangoff uplift`'s spectral estimate.
    let up = json(&ok(&["uplift", &reeving, "--set", "adjusted", "--rao", &rao, "--hs", "1.5", "--tp", "11", "--threshold", "17500", "--duration", "3", "--json"]));
    let p = f(&up["spectral"]["probability"]);
    assert!(rel(f(&s["sea"]["probability"]), p) < 1e-12);
    assert!(html.contains(&format!("{p:.3e}")), "{p:.3e} not in the report");
    // The contents table names each figure's form: the Hs x Tp map and the ranking are not
    // a spectrogram and time traces.
    let kind_of = |id: &str| {
        let at = html.find(&format!("<a href=\"#fig-{id}\">")).unwrap_or_else(|| panic!("no figure {id} in the contents"));
        html[at..].split("</td><td>").nth(1).unwrap().to_string()
    };
    assert_eq!(kind_of("sea-operability"), "heat map");
    assert_eq!(kind_of("rq4-sensitivity"), "line chart");
    assert_eq!(kind_of("rq3-errors"), "time traces");
}

#[test]
fn study_of_a_motion_record_and_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let reeving = root("vessels/audacia.toml");
    // A motion record (`hangoff preprocess` output) of the first 20 minutes.
    let record = dir.path().join("motions.csv");
    let text = std::fs::read_to_string(root("data/logger/synthetic_audacia.csv")).unwrap();
    let logger = dir.path().join("short.csv");
    let cut: Vec<&str> = text.lines().filter(|l| l.split(',').nth(1).is_some_and(|t| t < "\"2015-01-05 00:20:00")).collect();
    std::fs::write(&logger, cut.join("\n") + "\n").unwrap();
    std::fs::copy(root("data/logger/synthetic_audacia.channels.toml"), dir.path().join("short.channels.toml")).unwrap();
    ok(&["preprocess", logger.to_str().unwrap(), "--channels", dir.path().join("short.channels.toml").to_str().unwrap(), "-o", record.to_str().unwrap()]);
    let report = dir.path().join("study");
    ok(&["study", &reeving, record.to_str().unwrap(), "--set", "adjusted", "--report", report.to_str().unwrap(), "--skip", "30"]);
    let s = json(&std::fs::read_to_string(report.join("summary.json")).unwrap());
    assert_eq!(s["samples"].as_u64().unwrap() as usize, column(&record, "time").len());
    assert_eq!(s["skip_s"], 30.0);
    // A motion record is used as written, every 1 s: the FMU's straight lines between
    // samples excite the first mode (1.57 Hz) and the report says so; the band-limited
    // hold of the direct integrator stays within 5 % of the measured std; the FMU's
    // prediction is that of `hangoff run` on the same record.
    let html = std::fs::read_to_string(report.join("index.html")).unwrap();
    assert!(html.contains("coarser than a twentieth of the first mode"), "no note on the FMU's interpolation error");
    let models = s["q1"]["models"].as_array().unwrap();
    assert!(f(&models[1]["std_relative_difference"]).abs() < 0.05, "{models:?}");
    let run_dir = dir.path().join("run");
    ok(&["run", &reeving, record.to_str().unwrap(), "--set", "adjusted", "--report", run_dir.to_str().unwrap(), "--peak-threshold", "100"]);
    let run = json(&std::fs::read_to_string(run_dir.join("summary.json")).unwrap());
    let fmu = f(&run["review_fl"]["standard_deviation"]["value"]["predicted"]);
    let fl_total = column(&run_dir.join("predictions.csv"), "fl_total_force");
    let (fl_mean, _) = mean_std(&fl_total);
    let (_, fmu_std) = mean_std(&fl_total[30..]);
    assert!(rel(f(&models[0]["std"]), fmu_std) < 1e-9 && fmu > 0.0, "{} against {fmu_std}", models[0]["std"]);
    // `--peak-threshold` reaches the review: the FL peaks it counts are the samples above
    // both neighbours that rise more than 100 kN above the trace's mean (thesis 6.2.1).
    let rises = fl_total.windows(3).filter(|w| w[1] > w[0] && w[1] > w[2] && w[1] > fl_mean + 100e3).count();
    assert!(rises > 0);
    assert_eq!(run["review_fl"]["options"]["peak_threshold_above_mean"], 100e3);
    assert_eq!(run["review_fl"]["peaks"]["predicted"].as_u64(), Some(rises as u64), "{}", run["review_fl"]["peaks"]);

    // Bad input: a clear error naming the file or field, a non-zero exit and no report.
    let bad = |args: &[&str], says: &[&str]| {
        let target = dir.path().join("bad");
        let mut all = vec!["study", reeving.as_str()];
        all.extend_from_slice(args);
        all.extend_from_slice(&["--report", target.to_str().unwrap()]);
        let out = hangoff(&all);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} succeeded");
        for s in says {
            assert!(err.contains(s), "{args:?}: '{s}' not in: {err}");
        }
        let left: Vec<String> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).filter(|n| n.contains("bad")).collect();
        assert!(left.is_empty(), "{args:?} left {left:?}");
    };
    let missing = dir.path().join("missing.csv");
    bad(&[missing.to_str().unwrap()], &["missing.csv", "cannot open"]);
    let odd = dir.path().join("odd.csv");
    let mut t = std::fs::read_to_string(&record).unwrap();
    t = t.replacen("time,surge,", "time,surgex,", 1);
    std::fs::write(&odd, t).unwrap();
    bad(&[odd.to_str().unwrap()], &["odd.csv", "'surge'"]);
    let nomap = dir.path().join("nomap.csv");
    std::fs::copy(&logger, &nomap).unwrap();
    bad(&[nomap.to_str().unwrap()], &["nomap.csv", "channel map", "--channels"]);
    bad(&[record.to_str().unwrap(), "--set", "nope"], &["audacia.toml", "'nope'"]);
    // Fails after the pipeline ran: still nothing written.
    bad(&[record.to_str().unwrap(), "--set", "adjusted", "--modal-set", "nothere"], &["--modal-set", "'nothere'"]);
    bad(&[record.to_str().unwrap(), "--set", "adjusted", "--hs", "2", "--tp", "9", "--threshold", "17500"], &["--rao"]);
    // What the sea state lacks is named before the threshold it is for; a threshold is a
    // tension.
    let rao = root("data/rao/audacia_example.csv");
    bad(&[record.to_str().unwrap(), "--set", "adjusted", "--hs", "1.5"], &["a sea state needs --rao FILE"]);
    bad(&[record.to_str().unwrap(), "--set", "adjusted", "--rao", &rao, "--hs", "1.5"], &["a sea state needs --tp [s]"]);
    bad(&[record.to_str().unwrap(), "--set", "adjusted", "--rao", &rao, "--hs", "1.5", "--tp", "11"], &["needs --threshold [kN]"]);
    bad(&[record.to_str().unwrap(), "--set", "adjusted", "--rao", &rao, "--hs", "1.5", "--tp", "11", "--threshold=-5"], &["--threshold -5: must be a tension in kN, 0 or more"]);
    bad(&[record.to_str().unwrap(), "--set", "adjusted", "--fraction", "1.5"], &["--fraction"]);
    // An existing report is kept unless --overwrite.
    let before = std::fs::read_to_string(report.join("index.html")).unwrap();
    let out = hangoff(&["study", &reeving, record.to_str().unwrap(), "--set", "adjusted", "--report", report.to_str().unwrap()]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("--overwrite"));
    assert_eq!(std::fs::read_to_string(report.join("index.html")).unwrap(), before);
}

/// Question 2 on a motion record (used as written, not filtered) whose only motion is a
/// 0.5 Hz pitch: the pitch's energy is where it is, above the 0.04-0.2 Hz band (a peak
/// searched inside the band put it at the band's 0.2 Hz edge), and surge and heave, which
/// do not move, have no peak (they were put at the band's first line).
#[test]
fn question_2_finds_a_motion_outside_the_band_and_none_where_nothing_moves() {
    let dir = tempfile::tempdir().unwrap();
    let (w, a) = (2.0 * std::f64::consts::PI * 0.5, 0.5f64.to_radians());
    let mut text = String::from("time,surge,heave,pitch,surge_vel,heave_vel,pitch_vel,surge_acc,heave_acc,pitch_acc\n");
    for i in 0..=4000 {
        let t = i as f64 * 0.05;
        text.push_str(&format!("{t},0,0,{},0,0,{},0,0,{}\n", a * (w * t).sin(), a * w * (w * t).cos(), -a * w * w * (w * t).sin()));
    }
    let record = dir.path().join("pitch.csv");
    std::fs::write(&record, text).unwrap();
    let report = dir.path().join("report");
    let out = ok(&["study", &root("vessels/audacia.toml"), record.to_str().unwrap(), "--set", "base", "--report", report.to_str().unwrap()]);
    let q2 = out.lines().find(|l| l.contains("Question 2 (")).unwrap_or_else(|| panic!("{out}"));
    let pitch_peak: f64 = q2.split("heave - (no motion), pitch ").nth(1).and_then(|r| r.split(' ').next()).and_then(|v| v.parse().ok()).unwrap_or_else(|| panic!("{q2}"));
    // To the spectrum's line spacing (it reads 0.511 Hz).
    assert!((pitch_peak - 0.5).abs() < 0.03, "{q2}");
    assert!(q2.contains("carry their energy at surge - (no motion), heave - (no motion), pitch ") && q2.contains(" Hz (above the 0.04-0.2 Hz band)"), "{q2}");
    assert!(q2.contains("where the amplification is surge -, heave -, pitch "), "{q2}");
    // 0.5 Hz lies above base's 0.293 Hz first mode: not "far below" it.
    assert!(!q2.contains("far below the first mode") && q2.contains("is not amplified"), "{q2}");
}
