//! `hangoff run` and `hangoff study` with `--slack` and `--friction` (issue 7, item 4) on the
//! damped paper reeving (generator/tests/data/paper_slack.toml), driven by a heave so
//! violent (accelerations above g) that its rope goes slack, partly and wholly, again and
//! again:
//! - the slack-event table against the switching model's own Slack/Taut switches, found
//!   here by driving `hangoff_linear::switching::SwitchingPropagator` (quasi-static sheaves,
//!   what the commands use by default) directly step by step;
//! - each snap-load peak against the tensions of a run sampled 200 times finer, over the
//!   window the table states (which is checked against its definition);
//! - free fall (every segment slack) reported as such, with finite outputs;
//! - with nothing slack the report says so; friction is visible, runs on a moving ship
//!   with quasi-static sheaves, and with `--sheave-inertia` this reeving's light sheaves
//!   chatter: a clear error, no report;
//! - both options off: the outputs byte for byte those of a run without the flags;
//! - bad options: exit 1, the flag named, nothing written.

use std::path::{Path, PathBuf};
use std::process::Command;

use hangoff::pipeline::MotionRecord;
use hangoff_generator::Reeving;
use hangoff_linear::hybrid::{EventKind, HybridOptions};
use hangoff_linear::switching::{SheaveModel, SwitchingPropagator};
use hangoff_linear::statics::static_equilibrium;
use nalgebra::DVector;
use serde_json::Value;

fn root() -> PathBuf {
    [env!("CARGO_MANIFEST_DIR"), ".."].iter().collect()
}

fn reeving() -> PathBuf {
    root().join("generator/tests/data/paper_slack.toml")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn hangoff(args: &[&str]) -> (Option<i32>, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_hangoff")).args(args).output().expect("run hangoff");
    (out.status.code(), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

fn ok(args: &[&str]) -> String {
    let (code, out, err) = hangoff(args);
    assert_eq!(code, Some(0), "hangoff {args:?}:\n{err}");
    out
}

const W: f64 = 2.5;
const DT: f64 = 0.05;

/// A motion record of heave `amp sin(W t)` [m] (rate and acceleration exact) every DT for
/// `seconds`: peak acceleration amp W^2, above g for amp > 1.57 m.
fn heave_record(dir: &Path, amp: f64, seconds: f64) -> PathBuf {
    let path = dir.join(format!("heave_{amp}.csv"));
    let mut text = String::from("time,surge,heave,pitch,surge_vel,heave_vel,pitch_vel,surge_acc,heave_acc,pitch_acc\n");
    for i in 0..=(seconds / DT).round() as usize {
        let t = i as f64 * DT;
        let (sn, cs) = (W * t).sin_cos();
        text.push_str(&format!("{t},0,{},0,0,{},0,0,{},0\n", amp * sn, amp * W * cs, -amp * W * W * sn));
    }
    std::fs::write(&path, text).unwrap();
    path
}

fn json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// A CSV as (header, rows of cells).
fn csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    (header, lines.map(|l| l.split(',').map(String::from).collect()).collect())
}

fn column(path: &Path, name: &str) -> Vec<f64> {
    let (h, rows) = csv(path);
    let k = h.iter().position(|c| c == name).unwrap_or_else(|| panic!("no {name} in {h:?}"));
    rows.iter().map(|r| r[k].parse().unwrap()).collect()
}

/// One row of slack_events.csv.
#[derive(Debug)]
struct Row {
    start: f64,
    end: f64,
    duration: f64,
    segments: Vec<String>,
    load_cells: Vec<String>,
    max_slack: usize,
    all_slack: bool,
    peak: f64,
    peak_at: f64,
    window_end: f64,
    /// The record ends with this event open: no end, peak or window (NaN above).
    open: bool,
}

fn table(dir: &Path) -> Vec<Row> {
    let (h, rows) = csv(&dir.join("slack_events.csv"));
    assert_eq!(
        h,
        ["start_s", "end_s", "duration_s", "segments", "load_cells", "max_slack_at_once", "all_slack", "snap_peak_n", "snap_peak_segment", "snap_peak_time_s", "window_end_s"]
    );
    let list = |c: &str| if c.is_empty() { vec![] } else { c.split(';').map(String::from).collect() };
    let opt = |c: &str| if c.is_empty() { f64::NAN } else { c.parse().unwrap() };
    rows.iter()
        .map(|r| {
            assert_eq!(r.len(), 11, "{r:?}");
            let open = r[1].is_empty();
            assert_eq!([r[7].is_empty(), r[8].is_empty(), r[9].is_empty(), r[10].is_empty()], [open; 4], "no end, no snap peak: {r:?}");
            Row {
                start: r[0].parse().unwrap(),
                end: opt(&r[1]),
                duration: r[2].parse().unwrap(),
                segments: list(&r[3]),
                load_cells: list(&r[4]),
                max_slack: r[5].parse().unwrap(),
                all_slack: r[6].parse().unwrap(),
                peak: opt(&r[7]),
                peak_at: opt(&r[9]),
                window_end: opt(&r[10]),
                open,
            }
        })
        .collect()
}

/// Switches (record time, kind), (time, largest tension) samples, segment names.
type Driven = (Vec<(f64, EventKind)>, Vec<(f64, f64)>, Vec<String>);

/// The switching model of paper_slack.toml driven directly, as `hangoff run` must drive
/// it: from the static equilibrium for the first sample's inputs, one step per sample
/// interval with the inputs linear between samples. With `pieces` > 1 each step is cut
/// into that many equal sub-steps, and also at every time of `cuts` inside it (finer
/// sampling of the same trajectory, with samples exactly at those times). Returns the
/// switches (record time, kind), (time, largest segment tension) at every sub-step end,
/// and the segment names.
fn drive(record: &MotionRecord, pieces: usize, cuts: &[f64]) -> Driven {
    let r = Reeving::load(&reeving()).unwrap();
    let m = r.linear_model(None);
    let u0 = record.input_row(0);
    let q = static_equilibrium(&m, &DVector::from_row_slice(&u0)).unwrap();
    let options = HybridOptions { slack: true, friction: false, ..HybridOptions::default() };
    let mut p = SwitchingPropagator::new(&m, options, SheaveModel::QuasiStatic).unwrap();
    p.set_state(&q, &DVector::zeros(q.len()), &u0).unwrap();
    assert!(p.slack_segments().iter().all(|&s| !s), "taut at rest");
    let (mut events, mut tensions) = (Vec::new(), Vec::new());
    let h = record.dt;
    for i in 0..record.len() - 1 {
        let t = record.t0 + i as f64 * h;
        let (a, b) = (record.input_row(i), record.input_row(i + 1));
        let du: [f64; 9] = std::array::from_fn(|c| (b[c] - a[c]) / h);
        if pieces == 1 {
            p.step(&a, &du, h).unwrap();
            events.extend(p.last_events().iter().map(|e| (t + e.time, e.kind)));
            tensions.push((t + h, p.tensions(&b).into_iter().fold(f64::NEG_INFINITY, f64::max)));
            continue;
        }
        let mut ends: Vec<f64> = (1..=pieces).map(|k| h * k as f64 / pieces as f64).collect();
        ends.extend(cuts.iter().map(|c| c - t).filter(|&c| c > 1e-12 && c < h - 1e-12));
        ends.sort_by(f64::total_cmp);
        // A cut can coincide with a sub-step end or another cut (a snap peak at the
        // retightening instant): no empty steps.
        ends.dedup_by(|a, b| (*a - *b).abs() <= 1e-12);
        let mut s0 = 0.0;
        for s1 in ends {
            let u: [f64; 9] = std::array::from_fn(|c| a[c] + s0 * du[c]);
            p.step(&u, &du, s1 - s0).unwrap();
            events.extend(p.last_events().iter().map(|e| (t + s0 + e.time, e.kind)));
            let ue: [f64; 9] = std::array::from_fn(|c| a[c] + s1 * du[c]);
            tensions.push((t + s1, p.tensions(&ue).into_iter().fold(f64::NEG_INFINITY, f64::max)));
            s0 = s1;
        }
    }
    (events, tensions, m.segments.iter().map(|s| s.name.clone()).collect())
}

/// Slack intervals from switches: (start, end, segments that went slack, most at once).
fn intervals(events: &[(f64, EventKind)], n_seg: usize) -> Vec<(f64, f64, Vec<usize>, usize)> {
    let mut slack = vec![false; n_seg];
    let mut out = Vec::new();
    let mut open: Option<(f64, Vec<usize>, usize)> = None;
    for &(t, k) in events {
        match k {
            EventKind::Slack(j) => {
                slack[j] = true;
                let n = slack.iter().filter(|&&x| x).count();
                let o = open.get_or_insert((t, vec![], 0));
                if !o.1.contains(&j) {
                    o.1.push(j);
                }
                o.2 = o.2.max(n);
            }
            EventKind::Taut(j) => {
                slack[j] = false;
                if slack.iter().all(|&x| !x) {
                    let (s, mut segs, most) = open.take().unwrap();
                    segs.sort();
                    out.push((s, t, segs, most));
                }
            }
            _ => panic!("friction is off"),
        }
    }
    assert!(open.is_none(), "the record ends taut");
    out
}

/// Totals over the records of the table test: events with some or every segment slack,
/// windows ended by the next event, windows ended where the tension came down (and those
/// of them that went on past the first sample a first-mode period after retightening,
/// because the tension was still rising there).
#[derive(Default, Debug)]
struct Seen {
    partial: usize,
    whole: usize,
    by_next: usize,
    by_fall: usize,
    extended: usize,
}

/// One record through `hangoff run --slack`, checked against the propagator driven here.
fn check_table(amp: f64, seen: &mut Seen) {
    let dir = tempfile::tempdir().unwrap();
    let input = heave_record(dir.path(), amp, 30.0);
    let report = dir.path().join("report");
    ok(&["run", s(&reeving()), s(&input), "--report", s(&report), "--slack"]);
    let rows = table(&report);
    let record = MotionRecord::read_csv(&input).unwrap();
    let (events, coarse, names) = drive(&record, 1, &[]);
    let reference = intervals(&events, names.len());
    assert!(reference.len() >= 10, "amp {amp}: the rope goes slack again and again: {}", reference.len());
    assert_eq!(rows.len(), reference.len(), "amp {amp}");
    let (mut partial, mut whole) = (0, 0);
    for (r, (start, end, segs, most)) in rows.iter().zip(&reference) {
        // The same switches at the same instants (the harness drives the propagator the
        // same way; the CSV prints every digit).
        assert!((r.start - start).abs() <= 1e-9 && (r.end - end).abs() <= 1e-9, "{r:?} vs {start} {end}");
        assert_eq!(r.duration, r.end - r.start, "{r:?}");
        assert_eq!(r.segments, segs.iter().map(|&j| names[j].clone()).collect::<Vec<_>>(), "{r:?}");
        assert_eq!(r.max_slack, *most);
        assert_eq!(r.all_slack, *most == names.len());
        // The load cell sits on the cable's last segment (load_cell = "to").
        assert_eq!(r.load_cells.is_empty(), !segs.contains(&(names.len() - 1)), "{r:?}");
        if r.all_slack {
            whole += 1;
        } else {
            partial += 1;
        }
    }
    seen.partial += partial;
    seen.whole += whole;

    // The snap-load window: from retightening to the first recorded sample at least one
    // period of the first natural mode later at which the largest tension has come down
    // from the window's peak (judged at samples whose whole step lies in the window), at
    // most to the next event's start and the record's end. Checked below against a run
    // sampled finely: at every sample the window passed it was still at its running
    // largest, and where it ended it had come down.
    let r = Reeving::load(&reeving()).unwrap();
    let m = r.linear_model(None);
    let t1 = 1.0 / hangoff_linear::modes(&m.mass, &m.stiffness).unwrap().frequencies_hz()[0];
    assert!((t1 - 0.2763).abs() < 1e-3, "first mode period {t1}");
    let t_end = 30.0;
    let cuts: Vec<f64> = rows.iter().flat_map(|r| [r.end, r.window_end, r.peak_at]).collect();
    let (_, fine, _) = drive(&record, 200, &cuts);
    for (k, r) in rows.iter().enumerate() {
        let next = rows.get(k + 1).map_or(f64::INFINITY, |n| n.start);
        let cap = next.min(t_end);
        assert!(r.window_end <= cap + 1e-9, "amp {amp}, event {k}: window end {} past {cap}", r.window_end);
        // The samples judged: a whole step in the window, at least t1 after retightening.
        let judged: Vec<(f64, f64)> = coarse.iter().copied().filter(|&(c, _)| c - DT >= r.end - 1e-9 && c >= r.end + t1 - 1e-9 && c < r.window_end - 1e-9).collect();
        for &(c, tension) in &judged {
            let most = fine.iter().filter(|(t, _)| *t >= r.end - 1e-12 && *t <= c + 1e-12).map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
            assert!(tension >= most - 1e-6 * most.abs(), "amp {amp}, event {k}: at {c} s the tension {tension} had come down from {most}, yet the window went on to {}", r.window_end);
        }
        if (r.window_end - cap).abs() <= 1e-9 {
            seen.by_next += usize::from(next <= t_end);
        } else {
            // Ended at a sample where the tension was below the peak.
            let &(c, tension) = coarse.iter().find(|(c, _)| (c - r.window_end).abs() < 1e-9).expect("the window ends at a recorded sample");
            assert!(c >= r.end + t1 - 1e-9 && c - DT >= r.end - 1e-9 && tension < r.peak, "amp {amp}, event {k}: window end {c} (tension {tension}, peak {})", r.peak);
            seen.by_fall += 1;
            seen.extended += usize::from(c > r.end + t1 + DT + 1e-9);
        }
    }

    // Every tension of a run sampled every 0.25 ms (and at each window's ends: the
    // largest tension can be the retightening instant's, of another segment) inside a
    // window is at most the peak plus peak_tolerance (the located peak is a tension the
    // model reaches; the true largest lies within the tolerance above it), and the
    // finest-sampled largest is within the tolerance of it.
    let tol = 100.0;
    for (k, r) in rows.iter().enumerate() {
        // When: inside the window, and the largest tension at that instant of the finely
        // cut run is the peak (the sample sits at exactly that time; the two runs' switch
        // times agree to the 1e-6 s time tolerance, which moves tensions by well under a
        // newton here, so the peak tolerance bounds it).
        assert!(r.end <= r.peak_at && r.peak_at <= r.window_end, "event {k}: peak at {} outside {} - {}", r.peak_at, r.end, r.window_end);
        let at = fine.iter().find(|(t, _)| (t - r.peak_at).abs() < 1e-12).expect("a sample at the peak time").1;
        assert!((at - r.peak).abs() <= tol, "amp {amp}, event {k}: tension {at} at the peak time vs the peak {}", r.peak);
        let inside: Vec<f64> = fine.iter().filter(|(t, _)| *t >= r.end && *t <= r.window_end).map(|p| p.1).collect();
        assert!(inside.len() >= 3, "event {k}: window {} - {}", r.end, r.window_end);
        let most = inside.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        assert!(most <= r.peak + tol, "amp {amp}, event {k}: a tension {most} above the snap peak {} + {tol}", r.peak);
        assert!((r.peak - most).abs() <= tol, "amp {amp}, event {k}: snap peak {} vs finest-sampled {most}", r.peak);
    }
    // The peaks are snap loads: the largest is several times the static tension (10 kN).
    let largest = rows.iter().map(|r| r.peak).fold(0.0, f64::max);
    assert!(largest > 5.0 * 10.0e3, "{largest}");

    // summary.json and the page.
    let sw = &json(&report.join("summary.json"))["switching"];
    assert_eq!(sw["slack"], Value::Bool(true));
    assert_eq!(sw["friction"], Value::Bool(false));
    assert_eq!(sw["event_tolerance_s"].as_f64(), Some(1e-6));
    assert_eq!(sw["peak_tolerance_n"].as_f64(), Some(100.0));
    assert_eq!(sw["slack_events"].as_u64(), Some(rows.len() as u64));
    assert_eq!(sw["free_fall_events"].as_u64(), Some(whole as u64));
    assert_eq!(sw["switches"].as_u64(), Some(events.len() as u64));
    let total: f64 = rows.iter().map(|r| r.duration).sum();
    assert!((sw["total_slack_time_s"].as_f64().unwrap() - total).abs() < 1e-9);
    assert_eq!(sw["largest_snap_peak_n"].as_f64(), Some(largest));
    assert_eq!(sw["events"].as_array().unwrap().len(), rows.len());
    let html = std::fs::read_to_string(report.join("index.html")).unwrap();
    assert!(html.contains("id=\"table-slack-events\"") && html.contains("id=\"fig-slack-events\""));
    // Quasi-static sheaves locate the peak exactly; --peak-tolerance is the full model's.
    assert!(html.contains("exact (quasi-static sheaves)") && !html.contains("found to"), "the table's caption");
    assert!(html.contains(&format!("{} slack events", rows.len())) && html.contains(&format!("{whole} with every segment slack at once")), "the note");
    assert!(!html.contains("NaN"));
}

#[test]
fn the_slack_event_table_is_the_switching_models_own_and_each_snap_peak_holds_its_window() {
    // Heave 2 m: free falls with bounces between them (the next event ends the window);
    // 1.8 m: free falls with the rope taut long enough after each for its tension to come
    // down from the snap peak.
    let mut seen = Seen::default();
    for amp in [2.0, 1.8] {
        check_table(amp, &mut seen);
    }
    // With quasi-static sheaves (the default) a rope goes slack as a whole (docs/hybrid.md):
    // this reeving has one rope, so every event has every segment slack.
    assert!(seen.whole >= 20 && seen.partial == 0 && seen.by_next >= 10 && seen.by_fall >= 5, "{seen:?}");
}

#[test]
fn free_fall_keeps_every_output_finite_and_the_load_cell_at_zero() {
    let dir = tempfile::tempdir().unwrap();
    let input = heave_record(dir.path(), 2.0, 10.0);
    let report = dir.path().join("report");
    ok(&["run", s(&reeving()), s(&input), "--report", s(&report), "--slack"]);
    let p = report.join("predictions.csv");
    let (h, rows) = csv(&p);
    for (i, r) in rows.iter().enumerate() {
        for (name, v) in h.iter().zip(r) {
            assert!(v.parse::<f64>().unwrap().is_finite(), "row {i}: {name} = {v}");
        }
    }
    let (n, cell, min, phi) = (column(&p, "fl_slack_segments"), column(&p, "fl_load_cell_main"), column(&p, "fl_min_tension"), column(&p, "fl_phi"));
    let falling: Vec<usize> = (0..n.len()).filter(|&i| n[i] == 4.0).collect();
    assert!(falling.len() >= 5, "samples with every segment slack: {falling:?}");
    for &i in &falling {
        assert_eq!((cell[i], min[i]), (0.0, 0.0), "sample {i}");
    }
    // The stinger moves while unsupported (it falls), it does not stop.
    assert!(falling.windows(2).any(|w| w[1] == w[0] + 1 && phi[w[1]] != phi[w[0]]));
    let rows = table(&report);
    assert!(rows.iter().any(|r| r.all_slack && r.max_slack == 4));
    // The record ends in free fall: its event has no end and no snap peak, lasts to the end
    // of the record, and starts where the switching model driven here lets the rope go.
    let last = rows.last().unwrap();
    assert!(last.open && last.all_slack && rows[..rows.len() - 1].iter().all(|r| !r.open), "{last:?}");
    assert_eq!(last.duration, 10.0 - last.start);
    let (events, _, _) = drive(&MotionRecord::read_csv(&input).unwrap(), 1, &[]);
    let went = events.iter().rev().find(|(_, k)| matches!(k, EventKind::Slack(_))).expect("a slack switch").0;
    assert!((last.start - went).abs() <= 1e-9 && last.start > 9.9, "{last:?} vs {went}");
    let sw = &json(&report.join("summary.json"))["switching"];
    assert_eq!(sw["slack_at_end"], Value::Bool(true));
    assert!(std::fs::read_to_string(report.join("index.html")).unwrap().contains("the record ends with a segment slack"));
    // Every sample inside an event reports a slack segment, every other none.
    let t = column(&p, "time");
    for (i, &ti) in t.iter().enumerate() {
        let inside = rows.iter().any(|r| r.start < ti && (r.open || ti < r.end));
        let edge = rows.iter().any(|r| (r.start - ti).abs() < 1e-5 || (!r.open && (r.end - ti).abs() < 1e-5));
        if !edge {
            assert_eq!(n[i] > 0.0, inside, "t = {ti}");
        }
    }
}

#[test]
fn with_slack_on_and_nothing_slack_the_report_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let input = heave_record(dir.path(), 0.5, 20.0);
    let report = dir.path().join("report");
    ok(&["run", s(&reeving()), s(&input), "--report", s(&report), "--slack"]);
    assert_eq!(std::fs::read_to_string(report.join("slack_events.csv")).unwrap().lines().count(), 1, "the header only");
    let sw = &json(&report.join("summary.json"))["switching"];
    assert_eq!((sw["slack_events"].as_u64(), sw["switches"].as_u64()), (Some(0), Some(0)));
    assert_eq!(sw["largest_snap_peak_n"], Value::Null);
    assert_eq!((&sw["friction_coefficient"], &sw["bore_diameter_m"]), (&Value::Null, &Value::Null), "friction off: no constants in effect");
    let html = std::fs::read_to_string(report.join("index.html")).unwrap();
    assert!(html.contains("no rope segment went slack during the record"), "the note");
    assert!(html.contains("None: no rope segment went slack during the record."), "the table's place");
    assert!(column(&report.join("predictions.csv"), "fl_slack_segments").iter().all(|&x| x == 0.0));
}

/// Without `--slack` the linear FMU's ropes push where the real ones go slack: the run says
/// so (on stderr and in the report), with the share of samples and the smallest tension,
/// which are those of its own `fl_min_tension` column; a calm record gets no such note.
#[test]
fn a_run_without_slack_says_when_the_linear_models_ropes_push() {
    let dir = tempfile::tempdir().unwrap();
    let (violent, calm) = (heave_record(dir.path(), 2.5, 20.0), heave_record(dir.path(), 0.5, 20.0));
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let (code, _, err) = hangoff(&["run", s(&reeving()), s(&violent), "--report", s(&a)]);
    assert_eq!(code, Some(0), "{err}");
    let min = column(&a.join("predictions.csv"), "fl_min_tension");
    let below = min.iter().filter(|&&v| v < 0.0).count();
    let lowest = min.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(below > 0, "the heave lifts the stinger: smallest tension {lowest} N");
    let said = format!("ropes push in {below} of {} samples", min.len());
    assert!(err.contains(&said) && err.contains(&format!("{:.1} kN", lowest / 1e3)) && err.contains("--slack"), "{said} in:\n{err}");
    assert!(std::fs::read_to_string(a.join("index.html")).unwrap().contains(&said), "the report's notes");
    let (code, _, err) = hangoff(&["run", s(&reeving()), s(&calm), "--report", s(&b)]);
    assert_eq!(code, Some(0), "{err}");
    assert!(column(&b.join("predictions.csv"), "fl_min_tension").iter().all(|&v| v > 0.0));
    assert!(!err.contains("ropes push"), "{err}");
}

/// Static buoyancy is visible in a run: its note (stderr and report) and `summary.json`'s
/// `buoyancy`, the same numbers `hangoff static` gives (`harness/tests/model_commands.rs`
/// checks those by hand); a reeving without displaced volumes has neither.
#[test]
fn a_run_says_what_the_static_buoyancy_amounts_to() {
    let dir = tempfile::tempdir().unwrap();
    let input = heave_record(dir.path(), 0.3, 5.0);
    let buoyant = root().join("generator/tests/data/paper_buoyant.toml");
    let report = dir.path().join("r");
    let (code, _, err) = hangoff(&["run", s(&buoyant), s(&input), "--report", s(&report), "--slack"]);
    assert_eq!(code, Some(0), "{err}");
    let (code, out, _) = hangoff(&["static", s(&buoyant), "--json"]);
    assert_eq!(code, Some(0));
    let from_static: Value = serde_json::from_str(&out).unwrap();
    let b = &json(&report.join("summary.json"))["buoyancy"];
    assert_eq!(b, &from_static["buoyancy"]);
    assert_eq!(b["submerged_parts"], serde_json::json!(["leg"]), "{b}");
    let note = "Static buoyancy: water level z = -1 m (ship frame), density 1025 kg/m^3; submerged: leg";
    assert!(err.contains(note), "{err}");
    assert!(std::fs::read_to_string(report.join("index.html")).unwrap().contains(note));
    let dry = dir.path().join("dry");
    let (code, _, err) = hangoff(&["run", s(&reeving()), s(&input), "--report", s(&dry), "--slack"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(!err.contains("buoyancy") && json(&dry.join("summary.json")).get("buoyancy").is_none(), "{err}");
}

/// Both options off: the tolerances change nothing, byte for byte, and nothing of the
/// switching model appears. With slack on and nothing slack the switching model gives the
/// linear FMU's outputs (same inputs, same static start).
#[test]
fn options_off_change_nothing_and_slack_without_slack_is_the_linear_model() {
    let dir = tempfile::tempdir().unwrap();
    let input = heave_record(dir.path(), 0.5, 20.0);
    let (a, b, c) = (dir.path().join("a"), dir.path().join("b"), dir.path().join("c"));
    ok(&["run", s(&reeving()), s(&input), "--report", s(&a)]);
    let (code, _, err) = hangoff(&["run", s(&reeving()), s(&input), "--report", s(&b), "--event-tolerance", "1e-3", "--peak-tolerance", "5"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("--event-tolerance and --peak-tolerance have no effect without --slack or --friction"), "{err}");
    let (code, _, err) = hangoff(&["run", s(&reeving()), s(&input), "--report", s(&c), "--sheave-inertia"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("note: --sheave-inertia has no effect without --slack or --friction"), "{err}");
    assert!(std::fs::read(a.join("predictions.csv")).unwrap() == std::fs::read(c.join("predictions.csv")).unwrap());
    std::fs::remove_dir_all(&c).unwrap();
    let files = |d: &Path| {
        let mut v: Vec<String> = std::fs::read_dir(d).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    };
    assert_eq!(files(&a), [".hangoff-report", "figures.json", "index.html", "predictions.csv", "summary.json"]);
    assert_eq!(files(&a), files(&b));
    for f in files(&a) {
        assert!(std::fs::read(a.join(&f)).unwrap() == std::fs::read(b.join(&f)).unwrap(), "{f} differs");
    }
    assert!(json(&a.join("summary.json")).get("switching").is_none());
    assert!(json(&a.join("figures.json")).get("tables").is_none());
    assert!(!std::fs::read_to_string(a.join("index.html")).unwrap().contains("slack event"));

    // With nothing slack the full switching model is the linear model; quasi-static
    // sheaves differ from it by the sheaves' own dynamics, which they leave out (measured
    // 1.1e-4 of the force on this reeving).
    let d = dir.path().join("d");
    ok(&["run", s(&reeving()), s(&input), "--report", s(&c), "--slack", "--sheave-inertia"]);
    ok(&["run", s(&reeving()), s(&input), "--report", s(&d), "--slack"]);
    // Quasi-static sheaves have exact peaks: a peak tolerance changes nothing, and says so.
    let e = dir.path().join("e");
    let (code, _, err) = hangoff(&["run", s(&reeving()), s(&input), "--report", s(&e), "--slack", "--peak-tolerance", "5"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("note: --peak-tolerance has no effect with quasi-static sheaves (their peaks are exact)"), "{err}");
    assert!(std::fs::read(d.join("predictions.csv")).unwrap() == std::fs::read(e.join("predictions.csv")).unwrap());
    for (report, tolerance) in [(&c, 1e-8), (&d, 1e-3)] {
        for name in ["fl_load_cell_main", "fl_total_force", "fl_phi", "fl_min_tension"] {
            let (lin, sw) = (column(&a.join("predictions.csv"), name), column(&report.join("predictions.csv"), name));
            assert_eq!(lin.len(), sw.len());
            let scale = lin.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            for (i, (x, y)) in lin.iter().zip(&sw).enumerate() {
                assert!((x - y).abs() <= tolerance * scale, "{name} at sample {i}: FMU {x}, switching {y} ({})", report.display());
            }
        }
    }
}

#[test]
fn bad_options_are_refused_naming_the_flag_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let input = heave_record(dir.path(), 2.0, 5.0);
    let report = dir.path().join("report");
    let cases: [(&[&str], &str); 8] = [
        (&["--slack", "--event-tolerance", "-1e-6"], "--event-tolerance -1e-6: must be positive and finite"),
        (&["--slack", "--event-tolerance", "0"], "--event-tolerance 0: must be positive and finite"),
        (&["--event-tolerance", "inf"], "--event-tolerance inf: must be positive and finite"),
        (&["--slack", "--peak-tolerance", "-5"], "--peak-tolerance -5: must be a positive number of newtons"),
        (&["--friction", "--peak-tolerance", "NaN"], "--peak-tolerance NaN: must be a positive number of newtons"),
        (&["--slack", "--event-tolerance", "0.05"], "--event-tolerance 0.05: must be at most 0.01 s"),
        (&["--friction", "--sheave-inertia", "--event-tolerance", "1e-20"], "--event-tolerance 1e-20: must be at least 1e-9 s"),
        (&["--friction", "--sheave-inertia", "--friction-chord"], "--friction-chord is a mode of the quasi-static sheaves"),
    ];
    // A record sampled at 200 Hz: the largest tolerance is more than its step.
    let fine_dir = tempfile::tempdir().unwrap();
    let fine = fine_dir.path().join("fine.csv");
    let rows: String = (0..=400).map(|i| format!("{},0,{},0,0,0,0,0,0,0\n", i as f64 * 0.005, 0.01 * (i as f64 * 0.005).sin())).collect();
    std::fs::write(&fine, format!("time,surge,heave,pitch,surge_vel,heave_vel,pitch_vel,surge_acc,heave_acc,pitch_acc\n{rows}")).unwrap();
    let fine_report = fine_dir.path().join("report");
    for command in ["run", "study"] {
        let inputs = cases.iter().map(|(flags, message)| (&input, &report, dir.path(), *flags, *message));
        let too_coarse: &[&str] = &["--slack", "--event-tolerance", "0.01"];
        let step_case = (&fine, &fine_report, fine_dir.path(), too_coarse, "--event-tolerance 0.01 s: must be smaller than the step of the FL inputs (0.005 s)");
        for (input, report, dir, flags, message) in inputs.chain([step_case]) {
            let reeving = reeving();
            let mut args = vec![command, s(&reeving), s(input), "--report", s(report)];
            args.extend_from_slice(flags);
            let (code, _, err) = hangoff(&args);
            assert_eq!(code, Some(1), "{args:?}: {err}");
            assert!(err.contains(message), "{args:?}: {err}");
            assert!(!report.exists(), "{args:?}: no report");
            assert_eq!(std::fs::read_dir(dir).unwrap().count(), 1, "{args:?}: nothing but the input beside it");
        }
    }
}

/// Friction: at rest it runs and the report shows the option; on a moving ship it runs
/// with quasi-static sheaves (the default) and with `--sheave-inertia` (the full model),
/// its switches counted in both. A run the switching model refuses (the paper reeving
/// without damping, whose sheaves between slack segments have neither stiffness nor
/// damping, with the full model) fails naming the step and why, with a non-zero exit, and
/// an earlier report in the directory is left as it was.
#[test]
fn friction_is_reported_with_either_sheave_model_and_a_refused_run_leaves_no_report() {
    let dir = tempfile::tempdir().unwrap();
    let still = heave_record(dir.path(), 0.0, 5.0);
    let report = dir.path().join("report");
    ok(&["run", s(&reeving()), s(&still), "--report", s(&report), "--friction"]);
    let sw = &json(&report.join("summary.json"))["switching"];
    assert_eq!((sw["friction"].as_bool(), sw["slack"].as_bool(), sw["switches"].as_u64()), (Some(true), Some(false), Some(0)));
    // The constants it ran with (the reeving's defaults: no [friction] table in the file).
    let constants = (sw["friction_coefficient"].as_f64(), sw["bore_diameter_m"].as_f64());
    assert_eq!(constants, (Some(hangoff_linear::DEFAULT_FRICTION_COEFFICIENT), Some(hangoff_linear::DEFAULT_BORE_DIAMETER)), "{sw}");
    let html = std::fs::read_to_string(report.join("index.html")).unwrap();
    assert!(html.contains("Bearing friction on (--friction") && html.contains("0 stick and 0 slip switches"), "the note");
    assert!(html.contains(&format!("friction coefficient {} and bore diameter {} m", hangoff_linear::DEFAULT_FRICTION_COEFFICIENT, hangoff_linear::DEFAULT_BORE_DIAMETER)), "the constants in the note");
    assert!(html.contains("Slack ropes off: the ropes cannot go slack in this run"));
    let cell = column(&report.join("predictions.csv"), "fl_load_cell_main");
    assert!(cell.iter().all(|&x| x == cell[0]), "at rest the sheaves stick and nothing moves");
    let before: Vec<(String, Vec<u8>)> = ["index.html", "summary.json", "predictions.csv"].map(|f| (f.to_string(), std::fs::read(report.join(f)).unwrap())).to_vec();

    let (moving, reeving) = (heave_record(dir.path(), 0.3, 5.0), reeving());
    for inertia in [false, true] {
        let out = dir.path().join(format!("moving_{inertia}"));
        let mut args = vec!["run", s(&reeving), s(&moving), "--report", s(&out), "--friction"];
        if inertia {
            args.push("--sheave-inertia");
        }
        ok(&args);
        let sw = &json(&out.join("summary.json"))["switching"];
        assert!(sw["stick_switches"].as_u64().unwrap() > 0 && sw["slip_switches"].as_u64().unwrap() > 0, "{sw}");
        assert_eq!(sw["sheave_inertia"].as_bool(), Some(inertia));
    }
    let undamped = root().join("vessels/examples/paper.toml");
    let violent = heave_record(dir.path(), 2.0, 5.0);
    // Friction without slack on a sea that unloads the rope: refused, naming the segment
    // as the report names it (it said "rope segment 0"), and no report.
    let pushed = dir.path().join("pushed");
    let (code, _, err) = hangoff(&["run", s(&reeving), s(&violent), "--report", s(&pushed), "--friction"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("segment_main_1 carries -") && err.contains("with friction on and slack off") && err.contains("turn slack on"), "{err}");
    assert!(!pushed.exists());
    for command in ["run", "study"] {
        let mut args = vec![command, s(&undamped), s(&violent), "--report", s(&report), "--slack", "--sheave-inertia"];
        if command == "study" {
            args.push("--overwrite");
        }
        let (code, _, err) = hangoff(&args);
        assert_eq!(code, Some(1), "{command}: {err}");
        assert!(
            err.contains("the switching model (slack on, friction off, sheave inertia) failed in the step from t = ") && err.contains("defective"),
            "{command}: {err}"
        );
        for (f, bytes) in &before {
            assert!(std::fs::read(report.join(f)).unwrap() == *bytes, "{command}: {f} changed");
        }
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).filter(|n| n.to_string_lossy().starts_with('.')).collect();
        assert!(left.is_empty(), "{command}: scratch left behind: {left:?}");
    }
}

/// `--friction-chord`: the chord friction mode is what the run says it used (summary.json's
/// `friction_mode`, "exact" without the flag, null with friction off; the report's note),
/// and its prediction follows the exact mode's: in a heave that slackens the rope every
/// wave (2 m at 2.5 rad/s) friction moves the load cell by some 2 kN RMS, the chord mode
/// misses the exact record by some 26 N (with the rope taut, 0.3 m, friction moves it by 2 N
/// and the chord mode misses by as much: nothing to tell apart). Without `--friction` the
/// flag is noted as having no effect.
#[test]
fn the_chord_friction_mode_is_reported_and_follows_the_exact_mode() {
    let dir = tempfile::tempdir().unwrap();
    let (moving, reeving) = (heave_record(dir.path(), 2.0, 20.0), reeving());
    let run = |name: &str, flags: &[&str]| {
        let out = dir.path().join(name);
        let mut args = vec!["run", s(&reeving), s(&moving), "--report", s(&out), "--slack"];
        args.extend_from_slice(flags);
        let (code, _, err) = hangoff(&args);
        assert_eq!(code, Some(0), "{args:?}: {err}");
        (json(&out.join("summary.json"))["switching"].clone(), column(&out.join("predictions.csv"), "fl_load_cell_main"), std::fs::read_to_string(out.join("index.html")).unwrap(), err)
    };
    let (none, fl_none, _, _) = run("none", &[]);
    let (exact, fl_exact, html_exact, _) = run("exact", &["--friction"]);
    let (chord, fl_chord, html_chord, _) = run("chord", &["--friction", "--friction-chord"]);
    assert_eq!((none["friction_mode"].clone(), exact["friction_mode"].as_str(), chord["friction_mode"].as_str()), (Value::Null, Some("exact"), Some("chord")));
    assert!(html_exact.contains("every stick and slip located exactly") && html_chord.contains("in the chord mode (--friction-chord"));
    let rms = |a: &[f64], b: &[f64]| (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt();
    let (effect, miss) = (rms(&fl_exact, &fl_none), rms(&fl_chord, &fl_exact));
    eprintln!("friction moves the load cell by {effect:.1} N RMS, the chord mode misses by {miss:.1} N");
    assert!(effect > 0.0 && miss < 0.5 * effect, "friction's effect {effect} N RMS, the chord mode's miss {miss} N");
    let (without, _, _, err) = run("chord_without_friction", &["--friction-chord"]);
    assert!(err.contains("note: --friction-chord has no effect without --friction"), "{err}");
    assert_eq!(without["friction_mode"], Value::Null);
}

/// `hangoff study --slack` carries the same slack events as `hangoff run --slack` on the
/// same record (the study needs modal damping for its FL modal prediction: the test
/// reeving gets 5 % on every mode).
#[test]
fn study_reports_the_same_slack_events_as_run() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(reeving()).unwrap().replace("[points]", "zeta = { value = 0.05, unit = \"1\" }\n\n[points]")
        + "modal = [{ modes = \"1-\", zeta = \"zeta\" }]\n";
    let modal = dir.path().join("paper_slack_modal.toml");
    std::fs::write(&modal, text).unwrap();
    let input = heave_record(dir.path(), 2.0, 30.0);
    let (run_dir, study_dir) = (dir.path().join("run"), dir.path().join("study"));
    ok(&["run", s(&modal), s(&input), "--report", s(&run_dir), "--slack"]);
    let out = ok(&["study", s(&modal), s(&input), "--report", s(&study_dir), "--slack"]);
    assert!(out.contains("slack events"), "{out}");
    assert_eq!(std::fs::read_to_string(run_dir.join("slack_events.csv")).unwrap(), std::fs::read_to_string(study_dir.join("slack_events.csv")).unwrap());
    let (a, b) = (json(&run_dir.join("summary.json")), json(&study_dir.join("summary.json")));
    assert_eq!(a["switching"], b["switching"]);
    assert!(b["switching"]["slack_events"].as_u64().unwrap() >= 10);
    let names: Vec<&str> = b["q1"]["models"].as_array().unwrap().iter().map(|m| m["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["FL (switching)", "FL direct", "FL modal", "RL"]);
    let html = std::fs::read_to_string(study_dir.join("index.html")).unwrap();
    assert!(html.contains("id=\"table-slack-events\"") && html.contains("id=\"fig-slack-events\""));
    assert!(html.contains("and the slack events come from the switching model"));
    // Friction alone (a gentler sea, so that the rope never pushes): no slack events to
    // speak of.
    let gentle = heave_record(dir.path(), 0.3, 30.0);
    let friction_dir = dir.path().join("friction");
    ok(&["study", s(&modal), s(&gentle), "--report", s(&friction_dir), "--friction"]);
    let html = std::fs::read_to_string(friction_dir.join("index.html")).unwrap();
    assert!(html.contains("comes from the switching model with bearing friction") && !html.contains("the slack events come from"), "the note");
}

/// `hangoff study` on a reeving without modal damping (its FL modal prediction needs it):
/// a clear error naming the file and what to add, exit 1, nothing written (not a panic).
#[test]
fn study_without_modal_damping_says_what_is_missing() {
    let dir = tempfile::tempdir().unwrap();
    let input = heave_record(dir.path(), 0.5, 20.0);
    let report = dir.path().join("study");
    let (code, _, err) = hangoff(&["study", s(&reeving()), s(&input), "--report", s(&report)]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("paper_slack.toml") && err.contains("needs modal damping") && err.contains("--modal-set"), "{err}");
    assert!(!report.exists());
}
