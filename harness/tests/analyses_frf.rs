//! The frequency response (`hangoff frf`) against time-domain harmonic runs of the exact
//! propagator, the input holds of `analyses::timedomain`, and the research-question figures.

use std::f64::consts::PI;
use std::path::PathBuf;

use hangoff::analyses::frf::{amplification, compute_frf, governing_motion, quasi_static_transfer_at, transfer_at, FrfGrid, TypicalAmplitudes};
use hangoff::analyses::timedomain::{quasi_static_split, simulate, InputHold, MotionRecord, Start};
use hangoff::analyses::{phi_row, ModelSetup};
use hangoff_linear::{LinearModel, MotionChannel};
use num_complex::Complex64;

fn vessel(name: &str) -> PathBuf {
    [env!("CARGO_MANIFEST_DIR"), "..", "vessels", name].iter().collect()
}

/// Drive channel `c` as `a sin(w t)` (velocity and acceleration tied, sampled exactly)
/// from the quasi-static start for `periods` periods at `steps` samples per period, and
/// project each output (load cells, total_force, phi) over the last `fit` whole periods on
/// `sin` and `cos`: for `y = |H| a sin(w t + arg H) + mean` the projections give
/// `a Re H` and `a Im H`.
#[allow(clippy::too_many_arguments)]
fn harmonic_run(model: &LinearModel, c: MotionChannel, a: f64, w: f64, periods: usize, steps: usize, fit: usize, hold: InputHold) -> Vec<Complex64> {
    let dt = 2.0 * PI / w / steps as f64;
    let n = periods * steps + 1;
    let k = c.index();
    let time: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
    let inputs: Vec<[f64; 9]> = time
        .iter()
        .map(|&t| {
            let mut u = [0.0; 9];
            u[k] = a * (w * t).sin();
            u[k + 3] = a * w * (w * t).cos();
            u[k + 6] = -a * w * w * (w * t).sin();
            u
        })
        .collect();
    let record = MotionRecord { time: time.clone(), inputs, source: "harmonic".into(), spacing: None };
    let mut rows = model.outputs.clone();
    rows.push(phi_row(model));
    let y = simulate(model, &record, &rows, &Start::QuasiStatic, hold).unwrap();
    let first = n - 1 - fit * steps;
    let m = (fit * steps) as f64;
    y.iter()
        .map(|series| {
            let (mut s, mut co) = (0.0, 0.0);
            for i in first..n - 1 {
                s += 2.0 * series[i] * (w * time[i]).sin() / m;
                co += 2.0 * series[i] * (w * time[i]).cos() / m;
            }
            Complex64::new(s / a, co / a)
        })
        .collect()
}

/// The complex transfer of every output and phi, from `frequency_response`, agrees with
/// harmonic runs of the propagator (modal integrator for `base_modal`, direct for the
/// viscous `adjusted` set) in amplitude and phase, on and off the first resonance, for
/// every motion. Independent prediction of the run: with the quasi-static split and a
/// linear hold, the direct part `d = (row_u + row_q T) . u(w)` is exact at the samples and
/// the dynamic part `H - d` is filtered by the hold's `sinc^2(w dt / 2)` (the Fourier
/// coefficient of the triangle kernel), so the run gives `d + sinc^2 (H - d)`, up to the
/// hold's images at 199 and 201 times the frequency (relative size (x/pi)^2 ~ 2.5e-5
/// with x = w dt / 2, times the model's gain there relative to the drive frequency).
#[test]
fn frf_matches_harmonic_runs_of_the_exact_propagator() {
    for (set, freqs) in [("base_modal", [0.05, 0.12, 0.293, 0.6]), ("adjusted", [0.05, 0.12, 1.0, 1.5729])] {
        let setup = ModelSetup::load(&vessel("audacia.toml"), Some(set)).unwrap();
        let model = setup.model();
        let damping = model.damping_matrix().unwrap();
        // The rows in the split coordinates: u_c += row_q . T_c, u_{3+c} += row_qd . T_c.
        let (_, t) = quasi_static_split(&model).unwrap();
        let mut rows = model.outputs.clone();
        rows.push(phi_row(&model));
        for row in &mut rows {
            for c in 0..3 {
                row.u[c] += row.q.dot(&t.column(c));
                row.u[3 + c] += row.qd.dot(&t.column(c));
            }
        }
        let steps = 200;
        for f in freqs {
            let w = 2.0 * PI * f;
            let h = transfer_at(&model, &damping, w).unwrap();
            let x = w * (2.0 * PI / w / steps as f64) / 2.0;
            let sinc2 = (x.sin() / x).powi(2);
            for c in MotionChannel::ALL {
                let a = if c == MotionChannel::Pitch { 0.01 } else { 1.0 };
                let got = harmonic_run(&model, c, a, w, 150, steps, 10, InputHold::Linear);
                let u = c.input_vector(w);
                for (o, g) in got.iter().enumerate() {
                    let e = h[o][c.index()];
                    let direct: Complex64 = (0..9).map(|k| u[k] * rows[o].u[k]).sum();
                    let expected = direct + (e - direct) * sinc2;
                    let err = (g - expected).norm() / e.norm();
                    assert!(err < 1e-4, "{set} {f} Hz {c:?} output {o}: expected {expected:.6e} (frf {e:.6e}), run {g:.6e}, relative error {err:.2e}");
                    let dphase = (g / expected).arg().to_degrees().abs();
                    assert!(dphase < 0.01, "{set} {f} Hz {c:?} output {o}: phase differs by {dphase} deg");
                }
            }
        }
    }
}

/// Why the analyses split off the quasi-static response: Audacia's adjusted (stiff)
/// ropes make the force under pitch a small difference between the DOF response and the
/// direct term, so a straight-line hold in the model's own coordinates (what an FMU driven
/// by a master computes) is more than 100 % wrong at 10 samples per period, the split with
/// straight lines through the samples about 1 %, and the band-limited hold (split, a finer
/// grid with eight steps per period of the 1.57 Hz first mode) 1e-5.
#[test]
fn stiff_reeving_needs_the_quasi_static_split_for_coarse_samples() {
    let setup = ModelSetup::load(&vessel("audacia.toml"), Some("adjusted")).unwrap();
    let model = setup.model();
    let damping = model.damping_matrix().unwrap();
    let w = 2.0 * PI * 0.1;
    let total = model.outputs.iter().position(|o| o.name == "total_force").unwrap();
    let h = transfer_at(&model, &damping, w).unwrap()[total][2];
    let err = |hold| {
        let g = harmonic_run(&model, MotionChannel::Pitch, 0.01, w, 150, 10, 10, hold)[total];
        (g - h).norm() / h.norm()
    };
    let (fmu, linear, band) = (err(InputHold::Fmu), err(InputHold::Linear), err(InputHold::BandLimited));
    assert!(fmu > 1.0, "FMU-style hold error {fmu}");
    assert!(linear > 0.005 && linear < 0.03, "split, straight lines through the samples: {linear}");
    assert!(band < 1e-4, "band-limited hold: {band}");
    // phi/theta is within a fraction of a percent of 1 (the cancellation).
    let phi = transfer_at(&model, &damping, 2.0 * PI * 0.05).unwrap()[model.outputs.len()][2];
    assert!((phi.norm() - 1.0).abs() < 5e-3, "{phi}");
}

/// The split model is exact: its frequency response plus the quasi-static part `T u`
/// through the output rows equals the original model's.
#[test]
fn quasi_static_split_leaves_the_frequency_response_unchanged() {
    let setup = ModelSetup::load(&vessel("audacia.toml"), Some("adjusted")).unwrap();
    let model = setup.model();
    let (split, t) = quasi_static_split(&model).unwrap();
    assert_eq!(t.ncols(), 3);
    let d = model.damping_matrix().unwrap();
    for f in [0.0, 0.07, 0.3, 1.6] {
        let w = 2.0 * PI * f;
        let a = hangoff_linear::frequency_response(&model, &d, w).unwrap();
        let b = hangoff_linear::frequency_response(&split, &d, w).unwrap();
        for c in 0..3 {
            for (x, y) in a.channels[c].outputs.iter().zip(&b.channels[c].outputs) {
                assert!((x - y).norm() <= 1e-9 * x.norm().max(1.0), "{f} Hz channel {c}: {x} vs {y}");
            }
        }
    }
}

#[test]
fn natural_frequencies_and_research_question_figures() {
    let setup = ModelSetup::load(&vessel("audacia.toml"), Some("adjusted_modal")).unwrap();
    let model = setup.model();
    let frf = compute_frf(&model, &FrfGrid { f_min_hz: 0.01, f_max_hz: 3.0, points: 300, log: false }).unwrap();
    assert_eq!(frf.frequencies_hz.len(), 300);
    assert!((frf.frequencies_hz[0] - 0.01).abs() < 1e-15 && (frf.frequencies_hz[299] - 3.0).abs() < 1e-12);
    // docs/audacia.md: the adjusted stinger mode at 1.573 Hz, damping 12 % (table 7.15).
    assert!((frf.modes[0].frequency_hz - 1.573).abs() < 0.005, "{}", frf.modes[0].frequency_hz);
    assert!((frf.modes[0].damping_ratio - 0.12).abs() < 1e-9);
    assert_eq!(frf.modes[0].dominant_dof, "phi");
    let names: Vec<&str> = frf.outputs.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["load_cell_1", "load_cell_2", "load_cell_3", "load_cell_4", "total_force", "phi"]);
    let amp = amplification(&model, &frf).unwrap();
    let get = |o: &str, c: &str| amp.iter().find(|a| a.output == o && a.channel == c).unwrap();
    // Rigid surge and heave stretch no rope: zero static gain, no static ratio.
    for c in ["surge", "heave"] {
        let a = get("total_force", c);
        assert!(a.static_gain < 1e-6 * a.peak, "{c}: {}", a.static_gain);
        assert!(a.wave_band_amplification.is_none() && a.first_mode_amplification.is_none());
    }
    // Pitch's static gain: phi follows the ship one to one (0.9998 rad/rad).
    let phi = get("phi", "pitch");
    assert!((phi.static_gain - 1.0).abs() < 1e-3, "{}", phi.static_gain);
    // The dynamic amplification against the quasi-static response: close to 1 + (f/f1)^2
    // in the wave band, and 1/(2 zeta) at the first mode.
    let tf = get("total_force", "heave");
    let f1 = frf.modes[0].frequency_hz;
    let band = 1.0 / (1.0 - (0.2 / f1).powi(2));
    assert!((tf.wave_band_daf - band).abs() < 0.01, "{} vs {band}", tf.wave_band_daf);
    assert!((tf.wave_band_daf_hz - 0.2).abs() < 1e-9);
    // The one-DOF oscillator's figures with zeta = 0.12: 1/(2 zeta) at f1, and the peak
    // 1/(2 zeta sqrt(1 - zeta^2)) at f1 sqrt(1 - 2 zeta^2) (on the 0.01 Hz grid). The sheave
    // modes far above add 0.3 % (measured 4.179 against 4.167): within 1 %.
    let zeta = frf.modes[0].damping_ratio;
    let at_f1 = 1.0 / (2.0 * zeta);
    assert!((tf.first_mode_daf - at_f1).abs() < 0.01 * at_f1, "{} vs {at_f1}", tf.first_mode_daf);
    let (peak, peak_hz) = (at_f1 / (1.0 - zeta * zeta).sqrt(), f1 * (1.0 - 2.0 * zeta * zeta).sqrt());
    assert!((tf.peak_daf - peak).abs() < 0.01 * peak, "{} vs {peak}", tf.peak_daf);
    assert!((tf.peak_daf_hz - peak_hz).abs() <= 0.0051, "{} vs {peak_hz} Hz", tf.peak_daf_hz);
    // The quasi-static transfer at 0 Hz is the static gain.
    let qs = quasi_static_transfer_at(&model, 0.0).unwrap();
    assert!((qs[4][2] - frf.static_gain[4][2]).norm() <= 1e-9 * frf.static_gain[4][2].norm());
    // Research question 5: pitch governs every output with 1 m / 1 m / 1 degree.
    for g in governing_motion(&model, &frf, &TypicalAmplitudes::default()).unwrap() {
        assert_eq!(g.governing, "pitch", "{}", g.output);
    }
}

#[test]
fn bad_grids_are_refused_with_the_option_named() {
    let msg = |g: FrfGrid| g.frequencies().unwrap_err().to_string();
    assert!(msg(FrfGrid { points: 0, ..FrfGrid::default() }).contains("--points = 0: a frequency grid needs at least 2 points"));
    assert!(msg(FrfGrid { points: 1, ..FrfGrid::default() }).contains("--points"));
    assert!(msg(FrfGrid { f_min_hz: 2.0, f_max_hz: 1.0, ..FrfGrid::default() }).contains("--fmax = 1: must be finite and above --fmin = 2 Hz"));
    assert!(msg(FrfGrid { f_min_hz: -1.0, ..FrfGrid::default() }).contains("--fmin = -1"));
    assert!(msg(FrfGrid { f_min_hz: 0.0, log: true, ..FrfGrid::default() }).contains("logarithmic grid needs --fmin > 0"));
    let g = FrfGrid { f_min_hz: 0.01, f_max_hz: 1.0, points: 3, log: true }.frequencies().unwrap();
    assert!((g[1] - 0.1).abs() < 1e-14);
}

/// A constant heave acceleration a is gravity g + a (model.md: the ship's heave
/// acceleration enters as the stinger's weight does), so from the quasi-static start every
/// output that gravity sets stays at its static value times (g + a) / g: in every vessel
/// file and set, with every input hold. The quasi-static split once lost the heave forcing
/// of Audacia's `adjusted_modal` set (and of coastal_lay and the paper example) in the
/// input compression: the force relaxed back to its static value, and the time-domain
/// analyses (sensitivity, uncertainty, study, Monte Carlo uplift) saw no heave.
#[test]
fn a_constant_heave_acceleration_scales_the_static_forces_by_g_plus_a_over_g() {
    let a = 1.5;
    let dt = 0.5;
    let time: Vec<f64> = (0..241).map(|i| i as f64 * dt).collect();
    let inputs = time.iter().map(|&t| {
        let mut u = [0.0; 9];
        (u[1], u[4], u[7]) = (0.5 * a * t * t, a * t, a);
        u
    }).collect();
    let record = MotionRecord { time, inputs, source: "constant heave acceleration".into(), spacing: None };
    for file in ["audacia.toml", "coastal_lay.toml", "examples/paper.toml"] {
        let reeving = hangoff_generator::Reeving::load(&vessel(file)).unwrap();
        let sets = std::iter::once(None).chain(reeving.model.sets.iter().map(|s| Some(s.name.clone())));
        for set in sets {
            let setup = ModelSetup::load(&vessel(file), set.as_deref()).unwrap();
            let model = setup.model();
            let g = setup.values[setup.parameter_index("g", "test").unwrap()];
            let rows: Vec<_> = model.outputs.iter().filter(|r| r.name != "phi").cloned().collect();
            let q = hangoff_linear::statics::static_equilibrium(&model, &nalgebra::DVector::zeros(9)).unwrap();
            let rest: Vec<f64> = rows.iter().map(|r| r.eval(&q, &nalgebra::DVector::zeros(q.len()), &nalgebra::DVector::zeros(9))).collect();
            for hold in [InputHold::BandLimited, InputHold::Linear, InputHold::Fmu] {
                let out = simulate(&model, &record, &rows, &Start::QuasiStatic, hold).unwrap();
                for ((row, y), f0) in rows.iter().zip(&out).zip(&rest) {
                    let want = f0 * (g + a) / g;
                    let worst = y.iter().map(|v| (v - want).abs()).fold(0.0, f64::max);
                    assert!(worst <= 1e-7 * want.abs(), "{file} {set:?} {hold:?}: {} is {worst:e} off {want:e} ({f0:e} at rest)", row.name);
                }
            }
        }
    }
}
