//! Sea state to forces: spectral moments of PM and JONSWAP spectra against closed forms,
//! the force response spectrum's complex channel sum, and a synthesised record through
//! the exact propagator against the spectral variance.

use std::f64::consts::PI;
use std::path::PathBuf;

use hangoff::analyses::response::{integration_grid, GridOptions, TransferRow, WaveTransfer};
use hangoff::analyses::stats::erfc;
use hangoff::analyses::timedomain::{simulate, InputHold, MotionRecord, Start};
use hangoff::analyses::{ModelSetup, OutputSel};
use hangoff::seastate::{MotionSynthesis, RaoTable, SynthesisOptions, WaveSpectrum};
use hangoff_linear::frequency_response;
use num_complex::Complex64;

fn root(p: &str) -> PathBuf {
    [env!("CARGO_MANIFEST_DIR"), "..", p].iter().collect()
}

/// A transfer of 1 on the grid over [lo, hi]: its statistics are the wave spectrum's moments.
fn unit_transfer(lo: f64, hi: f64, points: usize) -> WaveTransfer {
    let (omega, weight) = integration_grid(lo, hi, &[], &GridOptions { points, points_per_mode: 0 }).unwrap();
    let n = omega.len();
    let one = vec![Complex64::new(1.0, 0.0); n];
    let zero = vec![Complex64::new(0.0, 0.0); n];
    WaveTransfer {
        omega,
        weight,
        rows: vec![TransferRow { name: "eta".into(), unit: "m", mean: 0.0, channel: [zero.clone(), one.clone(), zero], total: one }],
        output: "eta".into(),
        rao_source: "unit".into(),
    }
}

/// Exponential integral E1(x) = integral_x^inf e^-t / t dt: series below 2, continued
/// fraction above (Abramowitz & Stegun 5.1.11, 5.1.22).
fn e1(x: f64) -> f64 {
    if x < 2.0 {
        let mut sum = 0.0;
        let mut term = 1.0;
        for k in 1..200 {
            term *= -x / k as f64;
            sum += term / k as f64;
            if term.abs() < 1e-18 {
                break;
            }
        }
        -0.577_215_664_901_532_9 - x.ln() - sum
    } else {
        let mut f = 0.0;
        for k in (1..300).rev() {
            let k = k as f64;
            f = k / (1.0 + k / (x + f));
        }
        (-x).exp() / (x + f)
    }
}

/// Pierson-Moskowitz `S = A w^-5 exp(-B w^-4)`, `A = 5/16 Hs^2 wp^4`, `B = 5/4 wp^4`. With
/// `y = B w^-4`, `m_n` over [w1, w2] is `A/4 B^((n-4)/4) [Gamma(1 - n/4, y2) - Gamma(1 - n/4, y1)]`
/// (upper incomplete gamma, y_i = B / w_i^4): `Gamma(1, y) = e^-y` for m0,
/// `Gamma(1/2, y) = sqrt(pi) erfc(sqrt(y))` for m2 and `Gamma(0, y) = E1(y)` for m4.
#[test]
fn pierson_moskowitz_moments_match_closed_forms() {
    let (hs, tp) = (3.0, 8.0);
    let wp = 2.0 * PI / tp;
    let (a, b) = (5.0 / 16.0 * hs * hs * wp.powi(4), 1.25 * wp.powi(4));
    let spectrum = WaveSpectrum::pierson_moskowitz(hs, tp).unwrap();
    for (w1, w2) in [(0.2, 3.0), (0.3, 1.2), (0.05, 40.0)] {
        let t = unit_transfer(w1, w2, 20_000);
        // The moments over part of the spectrum (a fifth of its variance lies outside
        // [0.3, 1.2] rad/s, which `statistics` refuses as a sea state the table does not
        // cover): the quadrature on its own.
        let s: Vec<f64> = t.omega.iter().map(|&w| spectrum.density(w)).collect();
        let grid_m0: f64 = s.iter().zip(&t.weight).map(|(s, w)| s * w).sum();
        let st = t.statistics_with(0, &s, grid_m0, hs * hs / 16.0);
        let (y1, y2) = (b / w1.powi(4), b / w2.powi(4));
        let m0 = a / (4.0 * b) * ((-y2).exp() - (-y1).exp());
        let m2 = a / 4.0 * b.powf(-0.5) * PI.sqrt() * (erfc(y2.sqrt()) - erfc(y1.sqrt()));
        let m4 = a / 4.0 * (e1(y2) - e1(y1));
        for (name, got, want) in [("m0", st.m0, m0), ("m2", st.m2, m2), ("m4", st.m4, m4)] {
            assert!((got - want).abs() <= 2e-6 * want, "[{w1}, {w2}] {name}: {got} vs {want}");
        }
        assert!((st.tz - 2.0 * PI * (m0 / m2).sqrt()).abs() < 1e-5 * st.tz);
    }
    // Over a wide range m0 is Hs^2/16, and m2 -> m0 wp^2 sqrt(5 pi / 4).
    let st = unit_transfer(0.05, 40.0, 40_000).statistics(&spectrum).unwrap()[0];
    assert!((st.m0 - hs * hs / 16.0).abs() < 1e-6 * hs * hs / 16.0, "{}", st.m0);
    assert!((st.m2 - hs * hs / 16.0 * wp * wp * (5.0 * PI / 4.0).sqrt()).abs() < 2e-3 * st.m2);
    assert!((st.std - hs / 4.0).abs() < 1e-6);
}

/// JONSWAP: m0 = Hs^2/16 by its normalisation, and m0-m4 agree with the seastate module's
/// own (Simpson in ln w) integration, an independent quadrature.
#[test]
fn jonswap_moments_match_an_independent_quadrature() {
    for (hs, tp, gamma) in [(2.0, 9.0, 3.3), (4.0, 12.0, 7.0), (1.0, 6.0, 1.0)] {
        let spectrum = WaveSpectrum::jonswap(hs, tp, gamma).unwrap();
        let (lo, hi) = (0.05, 30.0);
        let st = unit_transfer(lo, hi, 60_000).statistics(&spectrum).unwrap()[0];
        let m = |n: u32| spectrum.moment(n, Some(hi)).unwrap() - spectrum.moment(n, Some(lo)).unwrap();
        assert!((st.m0 - hs * hs / 16.0).abs() < 1e-5 * st.m0, "Hs {hs} Tp {tp} gamma {gamma}: m0 {}", st.m0);
        for (n, got) in [(0, st.m0), (1, st.m1), (2, st.m2), (4, st.m4)] {
            assert!((got - m(n)).abs() < 1e-5 * got, "gamma {gamma}: m{n} {got} vs {}", m(n));
        }
        assert_eq!(st.wave_m0_total, hs * hs / 16.0);
    }
}

fn rao_of(omega: &[f64], surge: Complex64, heave: Complex64, pitch: Complex64) -> RaoTable {
    let col = |h: Complex64| omega.iter().map(|_| h).collect::<Vec<_>>();
    RaoTable::from_complex("test RAO", omega.to_vec(), [col(surge), col(heave), col(pitch)]).unwrap()
}

/// S_F = |sum_c H_c RAO_c|^2 S_eta, a complex sum: flipping the pitch RAO's phase changes
/// the variance by four times the heave-pitch cross term; shares add to 1.
#[test]
fn force_spectrum_adds_the_channels_as_complex_numbers() {
    let setup = ModelSetup::load(&root("vessels/audacia.toml"), Some("base")).unwrap();
    let model = setup.model();
    let sel = OutputSel::parse(&model, "total_force").unwrap();
    let w: Vec<f64> = (0..=100).map(|i| 0.2 + 0.02 * i as f64).collect();
    let spectrum = WaveSpectrum::jonswap(2.5, 9.0, 3.3).unwrap();
    let heave = Complex64::new(0.8, 0.0);
    let pitch = Complex64::from_polar(0.01, 0.6);
    let a = WaveTransfer::new(&model, sel, &rao_of(&w, Complex64::new(0.0, 0.0), heave, pitch), &GridOptions::default()).unwrap();
    let b = WaveTransfer::new(&model, sel, &rao_of(&w, Complex64::new(0.0, 0.0), heave, -pitch), &GridOptions::default()).unwrap();
    let (sa, sb) = (a.statistics(&spectrum).unwrap()[0], b.statistics(&spectrum).unwrap()[0]);
    assert!((sa.alone[1] - sb.alone[1]).abs() < 1e-9 * sa.alone[1]);
    assert!((sa.alone[2] - sb.alone[2]).abs() < 1e-9 * sa.alone[2]);
    assert!((sa.m0 - sb.m0).abs() > 1e-3 * sa.m0, "the phase must matter");
    // m0 = alone_heave + alone_pitch + 2 cross; flipping pitch flips the cross term.
    let cross_a = (sa.m0 - sa.alone[1] - sa.alone[2]) / 2.0;
    let cross_b = (sb.m0 - sb.alone[1] - sb.alone[2]) / 2.0;
    assert!((cross_a + cross_b).abs() < 1e-9 * sa.m0, "{cross_a} {cross_b}");
    for s in [sa, sb] {
        assert!((s.share.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert_eq!(s.alone[0], 0.0);
    }
    // Independent point check of S_F at one grid frequency.
    let k = a.omega.len() / 3;
    let wk = a.omega[k];
    let fr = frequency_response(&model, &model.damping_matrix().unwrap(), wk).unwrap();
    let i = model.outputs.iter().position(|o| o.name == "total_force").unwrap();
    let g = fr.channels[1].outputs[i] * heave + fr.channels[2].outputs[i] * pitch;
    let s_f = a.response_density(0, &spectrum)[k];
    assert!((s_f - g.norm_sqr() * spectrum.density(wk)).abs() < 1e-9 * s_f);
}

/// "For checking": the colleague's seeded random-phase synthesis of the motions, run
/// through the exact propagator, is the superposition of each component's steady-state
/// response `Re(sum_j G_j(w_i) a_i H_j(w_i) e^(i (w_i t + phase_i)))` at every sample after
/// the start-up (an independent route: frequency responses, no time stepping), so it has
/// that series' variance; over a long record that tends to the components' own sum
/// `sum_i |G(w_i) a_i|^2 / 2`, and that to the spectral m0 within the synthesis's sampling
/// error. (Compared with the components' sum directly, as this test once did, the record's
/// finite length leaves a few per cent: pitch alone gave 3.5 % below it, which the missing
/// heave of a bug in the input compression once offset.)
#[test]
fn synthesised_record_through_the_propagator_has_the_spectral_variance() {
    let setup = ModelSetup::load(&root("vessels/audacia.toml"), Some("adjusted_modal")).unwrap();
    let model = setup.model();
    let rao = RaoTable::load(&root("data/rao/audacia_example.csv")).unwrap();
    let spectrum = WaveSpectrum::jonswap(2.0, 9.0, 3.3).unwrap();
    let sel = OutputSel::parse(&model, "total_force").unwrap();
    let st = WaveTransfer::new(&model, sel, &rao, &GridOptions::default()).unwrap().statistics(&spectrum).unwrap()[0];
    let synth = MotionSynthesis::new(&spectrum, &rao, SynthesisOptions { seed: 11, components: 400, ..SynthesisOptions::default() }).unwrap();
    let record = MotionRecord::from_synthesis(&synth, 0.25, 4.0 * 3600.0).unwrap();
    let y = simulate(&model, &record, &sel.rows(&model), &Start::QuasiStatic, InputHold::BandLimited).unwrap().remove(0);
    let skip = 2000; // 500 s of start-up
    let y = &y[skip..];
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let var = y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / y.len() as f64;
    let d = model.damping_matrix().unwrap();
    let i = model.outputs.iter().position(|o| o.name == "total_force").unwrap();
    // Each component's complex force amplitude G a H.
    let forces: Vec<(f64, f64, Complex64)> = synth
        .components
        .iter()
        .map(|c| {
            let fr = frequency_response(&model, &d, c.omega).unwrap();
            (c.omega, c.phase, (0..3).map(|j| fr.channels[j].outputs[i] * c.motion[j]).sum())
        })
        .collect();
    let own: f64 = forces.iter().map(|(_, _, g)| g.norm_sqr() / 2.0).sum();
    let superposed: Vec<f64> = record.time[skip..]
        .iter()
        .map(|&t| forces.iter().map(|&(w, phase, g)| (g * Complex64::from_polar(1.0, w * t + phase)).re).sum())
        .collect();
    // The band-limited hold interpolates the whole record through one transform, which
    // rings in its last samples (not periodic): the departure is an rms, 87 N of a 496 kN
    // std when measured, its largest (17 kN) at the very last sample.
    let rms = (y.iter().zip(&superposed).map(|(a, b)| (a - st.mean - b).powi(2)).sum::<f64>() / y.len() as f64).sqrt();
    let sup_var = superposed.iter().map(|v| v * v).sum::<f64>() / superposed.len() as f64;
    assert!(rms < 1e-3 * var.sqrt(), "the run departs from the superposition by {rms:e} N rms (std {:e} N)", var.sqrt());
    assert!((var - sup_var).abs() < 1e-3 * sup_var, "record variance {var} vs the superposition's {sup_var}");
    assert!((var - own).abs() < 0.05 * own, "record variance {var} vs components' {own}");
    assert!((mean - st.mean).abs() < 0.01 * st.std, "mean {mean} vs static {}", st.mean);
    // The band of the synthesis holds (nearly) all of the response: compare with m0.
    assert!((own - st.m0).abs() < 0.05 * st.m0, "components' variance {own} vs spectral m0 {}", st.m0);
}

#[test]
fn a_spectrum_without_energy_on_the_rao_range_is_refused() {
    let setup = ModelSetup::load(&root("vessels/audacia.toml"), Some("base")).unwrap();
    let model = setup.model();
    let w: Vec<f64> = (0..=20).map(|i| 0.2 + 0.05 * i as f64).collect();
    let rao = rao_of(&w, Complex64::new(0.1, 0.0), Complex64::new(1.0, 0.0), Complex64::new(0.01, 0.0));
    let t = WaveTransfer::new(&model, OutputSel::parse(&model, "total_force").unwrap(), &rao, &GridOptions { points: 200, points_per_mode: 0 }).unwrap();
    let table = WaveSpectrum::tabulated(vec![3.0, 4.0, 5.0], vec![0.0, 1.0, 0.0], "swell above the table").unwrap();
    let msg = t.statistics(&table).unwrap_err().to_string();
    assert!(msg.contains("has no energy in the RAO table's range [0.2000, 1.2000] rad/s"), "{msg}");
    let grid = integration_grid(1.0, 1.0, &[], &GridOptions::default()).unwrap_err().to_string();
    assert!(grid.contains("empty or invalid"), "{grid}");
    let none = integration_grid(0.1, 1.0, &[], &GridOptions { points: 0, points_per_mode: 0 }).unwrap_err().to_string();
    assert!(none.contains("grid points = 0"), "{none}");
}

