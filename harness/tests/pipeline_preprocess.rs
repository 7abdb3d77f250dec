//! `preprocess` on a constructed logger export whose motions are known sinusoids inside the
//! wave band: the resampled, filtered inputs and their frequency-domain derivatives must
//! match the analytic values, and the measured load cell keeps its static mean.

use std::f64::consts::PI;
use std::fmt::Write;

use hangoff::logger::{read_logger, ChannelMap, ReadOptions};
use hangoff::pipeline::{preprocess, MotionRecord, PreprocessOptions};

const MAP: &str = r#"
[[channel]]
name = "surge"
role = "surge"
tag = "SHIP.Surge"
unit = "m"

[[channel]]
name = "heave"
role = "heave"
tag = "SHIP.Heave"
unit = "m"

[[channel]]
name = "pitch"
role = "pitch"
tag = "SHIP.Pitch"
unit = "deg"

[[channel]]
name = "load_cell_1"
role = "load_cell"
tag = "SHIP.LC1"
unit = "t"
"#;

// Periods that fit the 2048 s record an integer number of times, so the FFT sees no leakage.
const N: usize = 2048;
fn f(k: usize) -> f64 {
    k as f64 / N as f64
}

fn surge(t: f64) -> f64 {
    0.4 * (2.0 * PI * f(150) * t).sin()
}
fn heave(t: f64) -> f64 {
    0.8 * (2.0 * PI * f(190) * t + 0.3).sin()
}
fn pitch_deg(t: f64) -> f64 {
    0.5 * (2.0 * PI * f(170) * t + 1.0).cos()
}
fn load_tons(t: f64) -> f64 {
    480.0 + 20.0 * (2.0 * PI * f(170) * t).sin()
}

fn stamp(seconds: f64) -> String {
    let ms = (seconds * 1000.0).round() as i64;
    let (s, ms) = (ms.div_euclid(1000), ms.rem_euclid(1000));
    format!("\"2015-01-05 {:02}:{:02}:{:02}.{:03}\"", s / 3600, (s / 60) % 60, s % 60, ms)
}

/// A logger export: every channel stamped near each whole second with up to 4 ms of jitter,
/// values rounded to the logger's resolution (mm, 0.001 degree, 0.1 t).
fn logger_text() -> String {
    let mut s = String::new();
    for i in 0..N {
        let t = i as f64;
        // First and last stamps on the second, so the grid holds exactly N samples.
        let jitter = |k: usize| if i == 0 || i == N - 1 { 0.0 } else { (((i * 7 + k * 13) % 9) as f64 - 4.0) * 1e-3 };
        // The record starts at 00:00:10 so that no jittered stamp falls before midnight.
        let _ = writeln!(s, "SHIP.Surge,{},{:.3},1", stamp(10.0 + t + jitter(0)), surge(t));
        let _ = writeln!(s, "SHIP.Heave,{},{:.3},1", stamp(10.0 + t + jitter(1)), heave(t));
        let _ = writeln!(s, "SHIP.Pitch,{},{:.4},1", stamp(10.0 + t + jitter(2)), pitch_deg(t));
        let _ = writeln!(s, "SHIP.LC1,{},{:.1},1", stamp(10.0 + t + jitter(3)), load_tons(t));
    }
    s
}

#[test]
fn motions_and_their_derivatives_match_the_analytic_sinusoids() {
    let map = ChannelMap::from_toml_str(MAP, std::path::Path::new("map.toml")).unwrap();
    let text = logger_text();
    let data = read_logger(text.as_bytes(), std::path::Path::new("log.csv"), &map, &ReadOptions::default()).unwrap();
    let rec = preprocess(&data, &PreprocessOptions::default()).unwrap();
    assert_eq!(rec.dt, 1.0);
    assert_eq!(rec.len(), N);
    let w = |k: usize| 2.0 * PI * f(k);
    let deg = PI / 180.0;
    let mut worst = [0.0_f64; 9];
    for i in 0..N {
        // Grid point i is the logged second i (the grid starts within a few ms of the first stamp).
        let t = i as f64;
        assert!(rec.t0.abs() < 0.01);
        let expected = [
            surge(t),
            heave(t),
            pitch_deg(t) * deg,
            0.4 * w(150) * (w(150) * t).cos(),
            0.8 * w(190) * (w(190) * t + 0.3).cos(),
            -0.5 * deg * w(170) * (w(170) * t + 1.0).sin(),
            -0.4 * w(150).powi(2) * (w(150) * t).sin(),
            -0.8 * w(190).powi(2) * (w(190) * t + 0.3).sin(),
            -0.5 * deg * w(170).powi(2) * (w(170) * t + 1.0).cos(),
        ];
        for c in 0..9 {
            worst[c] = worst[c].max((rec.inputs[c][i] - expected[c]).abs());
        }
    }
    // Rounding (0.5 mm, 5e-5 degree) and the few-ms jitter resolved by the nearest sample
    // leave errors of a few per mille of each amplitude.
    let amplitude = [0.4, 0.8, 0.5 * deg, 0.4 * w(150), 0.8 * w(190), 0.5 * deg * w(170), 0.4 * w(150).powi(2), 0.8 * w(190).powi(2), 0.5 * deg * w(170).powi(2)];
    for c in 0..9 {
        assert!(worst[c] < 0.01 * amplitude[c], "input {c}: error {} vs amplitude {}", worst[c], amplitude[c]);
    }
    // The load cell, in N, keeps its static mean through the band-pass.
    let lc = rec.measured("load_cell_1").unwrap();
    let mean = lc.iter().sum::<f64>() / lc.len() as f64;
    let tf = 9.806_65e3;
    assert!((mean - 480.0 * tf).abs() < 0.1 * tf, "mean {mean}");
    let i = 100;
    let expected = load_tons(i as f64) * tf;
    assert!((lc[i] - expected).abs() < 0.5 * tf, "{} vs {expected}", lc[i]);
}

#[test]
fn the_record_round_trips_through_csv() {
    let map = ChannelMap::from_toml_str(MAP, std::path::Path::new("map.toml")).unwrap();
    let text = logger_text();
    let data = read_logger(text.as_bytes(), std::path::Path::new("log.csv"), &map, &ReadOptions::default()).unwrap();
    let rec = preprocess(&data, &PreprocessOptions::default()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("motions.csv");
    rec.write_csv(&path).unwrap();
    let back = MotionRecord::read_csv(&path).unwrap();
    assert_eq!(back.len(), rec.len());
    assert_eq!(back.measured.len(), 1);
    for c in 0..9 {
        for i in (0..rec.len()).step_by(97) {
            assert!((back.inputs[c][i] - rec.inputs[c][i]).abs() <= 1e-12 * rec.inputs[c][i].abs().max(1e-12));
        }
    }
    let header = std::fs::read_to_string(&path).unwrap().lines().next().unwrap().to_string();
    assert_eq!(header, "time,surge,heave,pitch,surge_vel,heave_vel,pitch_vel,surge_acc,heave_acc,pitch_acc,measured_load_cell_1");
}

#[test]
fn a_missing_motion_channel_is_named() {
    let map = ChannelMap::from_toml_str(&MAP.replace("name = \"pitch\"\nrole = \"pitch\"", "name = \"pitch\"\nrole = \"other\""), std::path::Path::new("map.toml")).unwrap();
    let text = logger_text();
    let data = read_logger(text.as_bytes(), std::path::Path::new("log.csv"), &map, &ReadOptions::default()).unwrap();
    let err = format!("{:#}", preprocess(&data, &PreprocessOptions::default()).unwrap_err());
    assert!(err.contains("no pitch channel"), "{err}");
}

#[test]
fn a_record_shorter_than_one_filter_period_is_refused() {
    let map = ChannelMap::from_toml_str(MAP, std::path::Path::new("map.toml")).unwrap();
    let text: String = logger_text().lines().take(4 * 20).map(|l| format!("{l}\n")).collect();
    let data = read_logger(text.as_bytes(), std::path::Path::new("log.csv"), &map, &ReadOptions::default()).unwrap();
    let err = format!("{:#}", preprocess(&data, &PreprocessOptions::default()).unwrap_err());
    assert!(err.contains("filtering surge") && err.to_lowercase().contains("short"), "{err}");
}

#[test]
fn an_optional_load_cell_the_export_lacks_is_left_out_and_said() {
    // A map for a vessel whose fifth load cell is only sometimes logged (`required = false`).
    let map = MAP.to_string() + "\n[[channel]]\nname = \"load_cell_5\"\nrole = \"load_cell\"\ntag = \"SHIP.LC5\"\nunit = \"t\"\nrequired = false\n";
    let map = ChannelMap::from_toml_str(&map, std::path::Path::new("map.toml")).unwrap();
    let data = read_logger(logger_text().as_bytes(), std::path::Path::new("log.csv"), &map, &ReadOptions::default()).unwrap();
    let note = data.note().unwrap_or_default();
    assert!(note.contains("optional channel `load_cell_5` (tag `SHIP.LC5`) never appears and is left out"), "{note}");
    let record = preprocess(&data, &PreprocessOptions::default()).unwrap();
    assert_eq!(record.measured.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>(), ["load_cell_1"]);
}
