//! The RAO table reader: units, interpolation, every bad-input message; the shipped example
//! table and its closed-form method.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use hangoff::seastate::rao::{Motion, RaoTable};
use hangoff::seastate::rao_example::{audacia_example_csv, BoxBarge};
use hangoff::seastate::G;

const HEADER: &str = "omega [rad/s],surge_amp [m/m],surge_phase [deg],heave_amp [m/m],heave_phase [deg],pitch_amp [rad/m],pitch_phase [deg]";

fn write(dir: &Path, text: &str) -> PathBuf {
    let p = dir.join("rao.csv");
    std::fs::write(&p, text).unwrap();
    p
}

fn load_err(text: &str) -> (String, PathBuf, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), text);
    let e = RaoTable::load(&p).expect_err("the table must be refused").to_string();
    (e, p, dir)
}

#[test]
fn reads_units_in_any_column_order_and_interpolates_amplitude_and_unwrapped_phase() {
    let dir = tempfile::tempdir().unwrap();
    // Hz and deg/m, columns shuffled, comments and a blank line.
    let text = "# example\n\npitch_phase [deg], f [Hz], heave_amp [m/m], heave_phase [deg], surge_amp [m/m], surge_phase [deg], pitch_amp [deg/m]\n\
                -90, 0.1, 1.0, 170, 0.5, 90, 1.0\n\
                -90, 0.2, 0.5, -170, 0.3, 90, 3.0\n";
    let p = write(dir.path(), text);
    let t = RaoTable::load(&p).unwrap();
    assert!((t.omega[0] - 0.2 * PI).abs() < 1e-15 && (t.omega[1] - 0.4 * PI).abs() < 1e-15);
    assert!((t.amplitude[2][0] - PI / 180.0).abs() < 1e-15, "pitch deg/m -> rad/m");
    // Midway: amplitude 0.75, phase through 180 deg (170 -> 190), not through 0.
    let h = t.at(Motion::Heave, 0.3 * PI).unwrap();
    assert!((h.norm() - 0.75).abs() < 1e-12);
    assert!((h.arg().abs() - PI).abs() < 1e-12, "phase {} deg", h.arg().to_degrees());
    let pitch = t.at(Motion::Pitch, 0.3 * PI).unwrap();
    assert!((pitch.norm() - 2.0 * PI / 180.0).abs() < 1e-15);
    assert!((pitch.arg() + PI / 2.0).abs() < 1e-12);
    assert!(t.at(Motion::Surge, 0.1).is_none(), "outside the table the RAO is undefined");
    assert!(t.at(Motion::Surge, 2.0).is_none());
}

#[test]
fn missing_column_names_the_file_the_header_line_and_the_column() {
    let text = "# comment\nomega [rad/s],surge_amp [m/m],surge_phase [deg],heave_amp [m/m],pitch_amp [rad/m],pitch_phase [deg]\n0.5,1,0,1,0.01,-90\n";
    let (e, p, _d) = load_err(text);
    assert!(e.starts_with(&format!("{}:2:", p.display())), "{e}");
    assert!(e.contains("heave_phase [deg]") && e.contains("missing"), "{e}");
}

#[test]
fn pitch_amplitude_without_a_known_unit_is_refused() {
    let text = "omega [rad/s],surge_amp [m/m],surge_phase [deg],heave_amp [m/m],heave_phase [deg],pitch_amp,pitch_phase [deg]\n0.5,1,0,1,0,0.01,-90\n";
    let (e, p, _d) = load_err(text);
    assert!(e.starts_with(&format!("{}:1:", p.display())), "{e}");
    assert!(e.contains("pitch_amp [rad/m]") && e.contains("pitch_amp [deg/m]"), "{e}");
}

#[test]
fn unknown_column_is_named() {
    let text = format!("{HEADER},roll_amp [deg/m]\n0.5,1,0,1,0,0.01,-90,0\n");
    let (e, _p, _d) = load_err(&text);
    assert!(e.contains(":1:") && e.contains("roll_amp [deg/m]") && e.contains("(8)") && e.contains("unknown column"), "{e}");
}

#[test]
fn non_increasing_frequency_names_line_and_column() {
    let text = format!("{HEADER}\n0.5,1,0,1,0,0.01,-90\n0.6,1,0,1,0,0.01,-90\n0.6,1,0,1,0,0.01,-90\n");
    let (e, p, _d) = load_err(&text);
    assert!(e.starts_with(&format!("{}:4:", p.display())), "{e}");
    assert!(e.contains("`omega [rad/s]` (1)") && e.contains("strictly increasing"), "{e}");
    let text = format!("{HEADER}\n0.5,1,0,1,0,0.01,-90\n0.4,1,0,1,0,0.01,-90\n");
    let (e, _p, _d) = load_err(&text);
    assert!(e.contains(":3:") && e.contains("increasing"), "{e}");
    let text = format!("{HEADER}\n0,1,0,1,0,0.01,-90\n");
    let (e, _p, _d) = load_err(&text);
    assert!(e.contains(":2:") && e.contains("positive"), "{e}");
}

/// A phase of many turns is unwrapped by whole turns at once (a loop of one turn at a time
/// took minutes at 1e13 degrees), and one beyond a million degrees, which no RAO has, is
/// refused at its line and column.
#[test]
fn phases_of_many_turns_are_unwrapped_and_absurd_ones_refused() {
    let dir = tempfile::tempdir().unwrap();
    // Heave phase 10 deg, then 2000 turns plus 30 deg: a jump of 20 deg after unwrapping.
    let text = format!("{HEADER}\n0.5,1,0,1,10,0.01,-90\n0.6,1,0,1,720030,0.01,-90\n");
    let p = write(dir.path(), &text);
    let t = RaoTable::load(&p).unwrap();
    let step = (t.phase[1][1] - t.phase[1][0]).to_degrees();
    assert!((step - 20.0).abs() < 1e-6, "unwrapped jump {step} deg");
    let h = t.at(Motion::Heave, 0.55).unwrap();
    assert!((h.arg().to_degrees() - 20.0).abs() < 1e-6, "midway phase {} deg", h.arg().to_degrees());
    let text = format!("{HEADER}\n0.5,1,0,1,10,0.01,-90\n0.6,1,0,1,1e308,0.01,-90\n");
    let (e, p, _d) = load_err(&text);
    assert!(e.starts_with(&format!("{}:3:", p.display())), "{e}");
    assert!(e.contains("`heave_phase [deg]` (5)") && e.contains("a phase beyond +-1e6 degrees (2778 turns) is no RAO phase"), "{e}");
}

#[test]
fn bad_fields_name_line_and_column() {
    let text = format!("{HEADER}\n0.5,1,0,1,0,abc,-90\n");
    let (e, _p, _d) = load_err(&text);
    assert!(e.contains(":2:") && e.contains("`pitch_amp [rad/m]` (6)") && e.contains("`abc` is not a finite number"), "{e}");
    let text = format!("{HEADER}\n0.5,1,0,1,0,0.01\n");
    let (e, _p, _d) = load_err(&text);
    assert!(e.contains(":2:") && e.contains("expected 7 fields") && e.contains("found 6"), "{e}");
    let text = format!("{HEADER}\n0.5,1,0,-1,0,0.01,-90\n");
    let (e, _p, _d) = load_err(&text);
    assert!(e.contains(":2:") && e.contains("heave_amp [m/m]") && e.contains("negative"), "{e}");
    let text = format!("{HEADER}\n0.5,1,0,1,NaN,0.01,-90\n");
    let (e, _p, _d) = load_err(&text);
    assert!(e.contains("heave_phase [deg]") && e.contains("finite"), "{e}");
    let (e, _p, _d) = load_err("# only a comment\n");
    assert!(e.contains("no header"), "{e}");
    let (e, _p, _d) = load_err(&format!("{HEADER}\n"));
    assert!(e.contains("no data rows"), "{e}");
    let e = RaoTable::load(Path::new("/nonexistent/rao.csv")).unwrap_err().to_string();
    assert!(e.contains("/nonexistent/rao.csv") && e.contains("cannot read"), "{e}");
}

#[test]
fn shipped_example_table_is_what_the_documented_method_generates() {
    let path: PathBuf = [env!("CARGO_MANIFEST_DIR"), "..", "data", "rao", "audacia_example.csv"].iter().collect();
    let shipped = std::fs::read_to_string(&path).unwrap();
    assert_eq!(shipped, audacia_example_csv(), "regenerate with `hangoff rao-example -o data/rao/audacia_example.csv`");
    assert!(shipped.contains("APPROXIMATION"));
    let t = RaoTable::load(&path).unwrap();
    assert_eq!(t.omega.len(), 119);
    // The file holds the closed form to its 6 significant digits.
    let barge = BoxBarge::audacia();
    for (i, &w) in t.omega.iter().enumerate() {
        let exact = barge.rao(w);
        for m in Motion::ALL {
            let k = m as usize;
            assert!((t.amplitude[k][i] - exact[k].norm()).abs() <= 1e-5 * exact[k].norm() + 1e-12, "{m:?} at {w}");
        }
    }
}

#[test]
fn box_barge_tends_to_the_long_wave_limits_and_cuts_off_near_the_ship_length() {
    let b = BoxBarge::audacia();
    // Long waves: heave follows the surface, pitch the wave slope k (phase -90 deg: bow down
    // as the slope rises towards the bow), surge the particle motion (phase +90 deg).
    let w = 0.001;
    let k = w * w / G;
    let [surge, heave, pitch] = b.rao(w);
    assert!((heave.norm() - 1.0).abs() < 1e-3 && heave.arg().abs() < 1e-3);
    assert!((pitch.norm() / k - 1.0).abs() < 1e-3, "pitch/k = {}", pitch.norm() / k);
    assert!((pitch.arg() + PI / 2.0).abs() < 1e-3);
    assert!((surge.norm() - 1.0).abs() < 1e-3 && (surge.arg() - PI / 2.0).abs() < 1e-3);
    // The pitch factor 3 (sin u - u cos u) / u^3 vanishes at tan u = u, u = 4.4934:
    // lambda = 2 pi L / (2 u) = 0.699 L.
    let u = 4.493_409_457_909_064_f64;
    let k0 = 2.0 * u / b.length;
    let w0 = (G * k0).sqrt();
    assert!(b.rao(w0)[2].norm() < 1e-12 * k0);
    // Heave cancels where one wavelength fits the length (sinc(pi) = 0).
    let w1 = (G * 2.0 * PI / b.length).sqrt();
    assert!(b.rao(w1)[1].norm() < 1e-12);
    // Short waves: nothing.
    let [s, h, p] = b.rao(3.0);
    assert!(s.norm() < 0.01 && h.norm() < 1e-3 && p.norm() < 1e-4, "{s} {h} {p}");
    // Natural frequencies of the stated strip approximation.
    assert!((b.heave_natural_frequency() - (G / (10.0 + PI * 4.0)).sqrt()).abs() < 1e-12);
}
