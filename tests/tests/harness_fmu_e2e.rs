//! End to end: the Audacia FMU built by `hangoff build-fmu`, driven by the harness's
//! master with piecewise-linear inputs (value + slope), against the steady state computed
//! directly from the same linear model, and against the exact propagator on a measured-like
//! record.

use std::f64::consts::PI;

use hangoff::fmi::Fmu;
use hangoff::master::{simulate, SimulationOptions, TimeTable};
use hangoff::package::{build_fmu, PackageOptions};
use hangoff_generator::Reeving;
use hangoff_linear::frequency::{steady_state, MotionChannel};
use hangoff_linear::{Integrator, Propagator, INPUT_NAMES};
use hangoff_tests::{vessel, workspace_root};
use nalgebra::{Complex, DMatrix, DVector};

fn build(set: &str, dir: &std::path::Path) -> Fmu {
    let packaged = build_fmu(&PackageOptions {
        reeving: vessel("audacia.toml"),
        set: Some(set.into()),
        output: dir.join(format!("audacia-{set}.fmu")),
        workspace: Some(workspace_root()),
        verbose: false,
    })
    .unwrap();
    Fmu::open(&packaged.path).unwrap()
}

/// Inputs for motion channel c (0 surge, 1 heave, 2 pitch) = a sin(w t) sampled every `dt`
/// (velocity and acceleration exact).
fn harmonic(c: usize, a: f64, w: f64, dt: f64, n: usize) -> TimeTable {
    let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
    let mut cols: Vec<(&str, Vec<f64>)> = INPUT_NAMES.iter().map(|n| (*n, vec![0.0; t.len()])).collect();
    for (i, &ti) in t.iter().enumerate() {
        cols[c].1[i] = a * (w * ti).sin();
        cols[c + 3].1[i] = a * w * (w * ti).cos();
        cols[c + 6].1[i] = -a * w * w * (w * ti).sin();
    }
    TimeTable::from_columns(t, cols).unwrap()
}

/// The Audacia FMU of set `adjusted_modal` (modal damping, table 7.15, decays the start-up
/// transient within a record), its linear model and physical damping matrix.
fn adjusted_modal(dir: &std::path::Path) -> (Fmu, hangoff_linear::LinearModel, DMatrix<f64>) {
    let fmu = build("adjusted_modal", dir);
    let r = Reeving::load(&vessel("audacia.toml")).unwrap();
    let model = r.linear_model(r.set(Some("adjusted_modal")).unwrap());
    let damping = model.damping_matrix().unwrap();
    (fmu, model, damping)
}

#[test]
fn harmonic_pitch_through_the_harness_matches_the_steady_state() {
    let dir = tempfile::tempdir().unwrap();
    let (fmu, model, damping) = adjusted_modal(dir.path());
    let a = 0.7_f64.to_radians();
    let w = 2.0 * PI * 0.1; // in the wave band
    // Fine sampling: linear interpolation of a sine between samples shrinks it by (w dt)^2/12.
    let dt = 0.01;
    let n = 60_000;
    let inputs = harmonic(2, a, w, dt, n);
    let out = simulate(&fmu, &inputs, &SimulationOptions { step: Some(dt), ..Default::default() }).unwrap();
    let ss = steady_state(&model, &damping, MotionChannel::Pitch, a, w).unwrap();
    let time = out.time();
    for name in ["load_cell_1", "load_cell_4", "total_force"] {
        let idx = model.outputs.iter().position(|o| o.name == name).unwrap();
        let h = &ss.outputs[idx];
        let static_value = {
            let q = hangoff_linear::static_equilibrium(&model, &DVector::zeros(9)).unwrap();
            model.outputs[idx].eval(&q, &DVector::zeros(q.len()), &DVector::zeros(9))
        };
        let y = out.column(name).unwrap();
        let mut worst = 0.0_f64;
        // After 300 s the transient (slowest mode decays at 0.12 x 1.6 Hz) is gone.
        for (k, &t) in time.iter().enumerate().filter(|(_, &t)| t > 300.0) {
            let expected = static_value + h.at(w, t);
            worst = worst.max((y[k] - expected).abs());
        }
        let amplitude = h.amplitude;
        assert!(worst < 2e-3 * amplitude, "{name}: error {worst} vs amplitude {amplitude}");
    }
}

/// Images of the sampled spectrum summed on either side of the fundamental
/// ([`interpolated_harmonic_response`]).
const IMAGES: i32 = 4000;

/// The exact periodic response of the linear model, at the sample times `n dt`, to every
/// input interpolated linearly between samples of `Im(U_c e^(i w t))` (what the FMU is
/// given), derived independently of any propagator. The interpolant of samples of
/// `e^(i w t)` is `sum_k sinc^2(w_k dt / 2) e^(i w_k t)` over the images `w_k = w + 2 pi
/// k / dt` (the triangle kernel's Fourier transform over the sampled spectrum), so
///
/// ```text
///     y(n dt) = row_u . u(n dt) + Im sum_k sum_c U_c sinc^2(w_k dt/2) (row_q + i w_k row_qd) . Q_c(w_k) e^(i w n dt)
/// ```
///
/// with `Q_c(w) = (K - w^2 M + i w D)^-1 B_c`. The direct term is exact at the samples. The
/// images matter: with the stiff `adjusted` set the fundamental alone is off by 70 % of the
/// amplitude at 1 s steps. Each image's DOF term
/// falls off as 1/k^4 (sinc^2 times the mass-dominated 1/w^2), so the sum's tail beyond
/// [`IMAGES`] as 1/K^3: truncated at 40 it was 1350 N off for load cell 1, at 400 1.7 N,
/// so at 4000 about 2e-3 N, 1e-8 of the amplitude.
fn interpolated_harmonic_response(model: &hangoff_linear::LinearModel, damping: &DMatrix<f64>, amplitudes: &[(usize, Complex<f64>)], w: f64, dt: f64) -> Vec<Complex<f64>> {
    let n = model.n_dof();
    let mut per_output = vec![Complex::new(0.0, 0.0); model.outputs.len()];
    for k in -IMAGES..=IMAGES {
        let wk = w + 2.0 * PI * f64::from(k) / dt;
        let x = 0.5 * wk * dt;
        let sinc2 = if x == 0.0 { 1.0 } else { (x.sin() / x).powi(2) };
        let dynamic = DMatrix::from_fn(n, n, |i, j| Complex::new(model.stiffness[(i, j)] - wk * wk * model.mass[(i, j)], wk * damping[(i, j)]));
        let rhs = DVector::from_fn(n, |i, _| amplitudes.iter().map(|&(c, u)| u * model.input_matrix[(i, c)] * sinc2).sum::<Complex<f64>>());
        let q = dynamic.lu().solve(&rhs).expect("no undamped resonance");
        for (y, row) in per_output.iter_mut().zip(&model.outputs) {
            *y += (0..n).map(|j| q[j] * Complex::new(row.q[j], wk * row.qd[j])).sum::<Complex<f64>>();
        }
    }
    per_output
}

#[test]
fn harmonic_motions_at_one_second_steps_match_the_exact_response_to_their_interpolation() {
    // Issues 4 and 6: the FMU is exact for inputs linear between communication points, so
    // at 1 s steps (5 to 20 samples per period) it must reproduce the exact response to
    // the straight lines between samples, images and all, to 1e-6 of the dynamic
    // amplitude, for each motion channel and two wave frequencies.
    let dir = tempfile::tempdir().unwrap();
    let (fmu, model, damping) = adjusted_modal(dir.path());
    let q_static = hangoff_linear::static_equilibrium(&model, &DVector::zeros(9)).unwrap();
    let (dt, n) = (1.0, 600);
    for (c, a) in [(0, 1.0), (1, 1.0), (2, 0.7_f64.to_radians())] {
        for f in [0.05, 0.2] {
            let w = 2.0 * PI * f;
            let inputs = harmonic(c, a, w, dt, n);
            let out = simulate(&fmu, &inputs, &SimulationOptions { step: Some(dt), ..Default::default() }).unwrap();
            // x = Im(a e^(i w t)), its rate Im(i w a e^(i w t)), its acceleration Im(-w^2 a e^(i w t)).
            let amplitudes = [(c, Complex::new(a, 0.0)), (c + 3, Complex::new(0.0, w * a)), (c + 6, Complex::new(-w * w * a, 0.0))];
            let dofs_part = interpolated_harmonic_response(&model, &damping, &amplitudes, w, dt);
            for name in ["load_cell_1", "load_cell_4", "total_force"] {
                let idx = model.outputs.iter().position(|o| o.name == name).unwrap();
                let row = &model.outputs[idx];
                let static_value = row.eval(&q_static, &DVector::zeros(q_static.len()), &DVector::zeros(9));
                let y = out.column(name).unwrap();
                let (mut worst, mut amplitude) = (0.0_f64, 0.0_f64);
                // After 300 s the start-up transient (slowest mode decays at 0.12 x 1.6 Hz) is gone.
                for (k, &t) in out.time().iter().enumerate().filter(|(_, &t)| t > 300.0) {
                    // At a sample the interpolated inputs are the samples themselves; the
                    // DOFs' static part is q_static (K q = f_g at zero input), their
                    // harmonic part adds.
                    let e = Complex::new(0.0, w * t).exp();
                    let direct: f64 = amplitudes.iter().map(|&(i, u)| row.u[i] * (u * e).im).sum();
                    let expected = static_value + direct + (dofs_part[idx] * e).im;
                    worst = worst.max((y[k] - expected).abs());
                    amplitude = amplitude.max((expected - static_value).abs());
                }
                let what = format!("{} at {f} Hz, {name}", INPUT_NAMES[c]);
                assert!(amplitude > 100.0, "{what}: the motion moves the force ({amplitude} N)");
                assert!(worst < 1e-6 * amplitude, "{what}: error {worst} N vs amplitude {amplitude} N");
            }
        }
    }
}

#[test]
fn a_record_through_the_harness_equals_the_exact_propagator() {
    // The same piecewise-linear inputs through the FMU (harness, 1 s steps, slopes passed
    // with fmi2SetRealInputDerivatives) and through hangoff-linear's propagator directly:
    // the harness's plumbing (values, slopes, timing) on every input channel at once. The
    // integration itself is checked against an independent derivation above.
    let dir = tempfile::tempdir().unwrap();
    let fmu = build("adjusted", dir.path());
    let r = Reeving::load(&vessel("audacia.toml")).unwrap();
    let model = r.linear_model(r.set(Some("adjusted")).unwrap());
    let n = 600;
    let t: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let wave = |c: usize, ti: f64| -> f64 {
        let (amp, f, ph) = [(0.3, 0.07, 0.1), (0.6, 0.09, 1.3), (0.004, 0.11, 2.0)][c % 3];
        let w = 2.0 * PI * f;
        match c / 3 {
            0 => amp * (w * ti + ph).sin(),
            1 => amp * w * (w * ti + ph).cos(),
            _ => -amp * w * w * (w * ti + ph).sin(),
        }
    };
    let cols: Vec<(&str, Vec<f64>)> = INPUT_NAMES.iter().enumerate().map(|(c, n)| (*n, t.iter().map(|&ti| wave(c, ti)).collect())).collect();
    let table = TimeTable::from_columns(t.clone(), cols.clone()).unwrap();
    let out = simulate(&fmu, &table, &SimulationOptions { step: Some(1.0), ..Default::default() }).unwrap();

    let mut prop = Propagator::new(&model, Integrator::Direct, model.outputs.clone()).unwrap();
    let u = |i: usize| -> [f64; 9] { std::array::from_fn(|c| cols[c].1[i]) };
    let u0 = DVector::from_row_slice(&u(0));
    let q0 = hangoff_linear::static_equilibrium(&model, &u0).unwrap();
    prop.set_physical_state(&q0, &DVector::zeros(q0.len())).unwrap();
    let total = model.outputs.iter().position(|o| o.name == "total_force").unwrap();
    let y = out.column("total_force").unwrap();
    let mut buf = vec![0.0; model.outputs.len()];
    let mut worst = 0.0_f64;
    for i in 0..n - 1 {
        prop.outputs(&u(i), &mut buf);
        worst = worst.max((buf[total] - y[i]).abs());
        let du: [f64; 9] = std::array::from_fn(|c| u(i + 1)[c] - u(i)[c]);
        prop.step(&u(i), &du, 1.0).unwrap();
    }
    // The FMU steps this same propagator, so the two agree to rounding; the tolerance is
    // relative to the force's range over the record (not to its static value: 1e-6 of
    // that was 19 N).
    let range = y.iter().fold(f64::NEG_INFINITY, |m, v| m.max(*v)) - y.iter().fold(f64::INFINITY, |m, v| m.min(*v));
    assert!(range > 1e5, "the record moves the force ({range} N)");
    assert!(worst < 1e-9 * range, "largest difference {worst} N over a range of {range} N");

    // The same record as a CSV whose header gives each input's unit: the FMU's units are
    // accepted and drive it identically; another unit is refused, naming the column.
    let csv = |units: [&str; 9]| {
        let header: Vec<String> = INPUT_NAMES.iter().zip(units).map(|(n, u)| format!("{n} [{u}]")).collect();
        let mut text = format!("time [s],{}\n", header.join(","));
        for (i, ti) in t.iter().enumerate() {
            let row: Vec<String> = cols.iter().map(|(_, v)| format!("{:e}", v[i])).collect();
            text.push_str(&format!("{ti},{}\n", row.join(",")));
        }
        let path = dir.path().join("record.csv");
        std::fs::write(&path, text).unwrap();
        TimeTable::read_csv(&path).unwrap()
    };
    let with_units = simulate(&fmu, &csv(hangoff_linear::INPUT_UNITS), &SimulationOptions { step: Some(1.0), ..Default::default() }).unwrap();
    assert_eq!(with_units.column("total_force").unwrap(), y);
    let mut mm = hangoff_linear::INPUT_UNITS;
    mm[1] = "mm";
    let e = simulate(&fmu, &csv(mm), &SimulationOptions::default()).unwrap_err().to_string();
    assert!(e.ends_with("record.csv, column 'heave': is in 'mm', but the FMU's input is in m (nothing is converted)"), "{e}");
}
