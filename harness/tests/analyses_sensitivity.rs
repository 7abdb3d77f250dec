//! Sensitivity (thesis 7.11) and uncertainty by measurement errors (thesis 7.10).

use std::path::PathBuf;

use hangoff::analyses::response::GridOptions;
use hangoff::analyses::sensitivity::{sensitivity, Excitation, SensitivityResult, Varied};
use hangoff::analyses::timedomain::{simulate, Derivatives, InputHold, MotionRecord, Start};
use hangoff::analyses::uncertainty::{uncertainty, MeasurementErrors};
use hangoff::analyses::{load_cell_sheave, ModelSetup, OutputSel};
use hangoff::master::InputTable;
use hangoff::seastate::{MotionSynthesis, RaoTable, SynthesisOptions, WaveSpectrum};
use hangoff::signal::filter::Band;

fn root(p: &str) -> PathBuf {
    [env!("CARGO_MANIFEST_DIR"), "..", p].iter().collect()
}

fn sea_state_ranking(set: &str) -> SensitivityResult {
    let setup = ModelSetup::load(&root("vessels/audacia.toml"), Some(set)).unwrap();
    let rao = RaoTable::load(&root("data/rao/audacia_example.csv")).unwrap();
    let spectrum = WaveSpectrum::jonswap(2.0, 9.0, 3.3).unwrap();
    let sheave = load_cell_sheave(&setup.reeving).unwrap();
    assert_eq!(sheave, 6, "the thesis's sheave 6 (7.11.1)");
    let ex = Excitation::SeaState { rao: &rao, spectrum: &spectrum, grid: GridOptions { points: 800, ..GridOptions::default() } };
    sensitivity(&setup, "total_force", sheave, 0.02, &ex).unwrap()
}

fn motions(r: &SensitivityResult) -> Vec<&str> {
    r.ranking.iter().filter(|e| e.varied == Varied::Motion).map(|e| e.name.as_str()).collect()
}

fn change(r: &SensitivityResult, name: &str) -> f64 {
    r.ranking.iter().find(|e| e.name == name).unwrap().output_change
}

/// Thesis 7.11.1: "the second spring stiffness (K2) is the most influential"; 7.11.2: pitch
/// above heave above surge. With the base stiffness set (softer ropes, the stinger mode at
/// 0.29 Hz) K2 leads every named parameter; a 2 % reduction changes the force standard
/// deviation by about 1.4 % (the thesis: 14 %, docs/analyses.md).
#[test]
fn base_set_ranks_k2_first_and_pitch_over_heave_over_surge() {
    let r = sea_state_ranking("base");
    let first_parameter = r.ranking.iter().find(|e| e.varied == Varied::Parameter).unwrap();
    assert_eq!(first_parameter.name, "K2", "{:?}", r.ranking);
    // Scaling every mass, stiffness and viscous damping by one factor leaves the motion
    // as it is (gravity and inertia forcing scale with the masses, the damping with them)
    // and scales every tension by it: the force's std is homogeneous of degree 1 in them,
    // so their elasticities sum to 1 (Euler), and their 2 % cuts change it by -2 % in all,
    // to second order in the 2 % (4e-4 of a unit elasticity).
    let homogeneous = ["M1", "M2", "M3", "m_LBS", "m_rope", "m_sheave", "K1", "K2", "K3_1", "K3_2", "K3_3", "K3_4", "D1", "D2"];
    let total: f64 = homogeneous.iter().map(|n| change(&r, n)).sum();
    assert!((total + 0.02).abs() < 1e-3, "the changes sum to {total}, not -0.02: {:?}", r.ranking);
    assert!(change(&r, "K2") < -0.01, "K2 carries most of it: {}", change(&r, "K2"));
    assert_eq!(motions(&r), vec!["pitch", "heave", "surge"]);
    // Reducing pitch by 2 % reduces the (pitch-dominated) force std by about 2 %.
    assert!((change(&r, "pitch") + 0.02).abs() < 0.001);
    // K1 moves sheave 6 more than the force (it is the sheave's own dead-end part).
    let k1 = r.ranking.iter().find(|e| e.name == "K1").unwrap();
    assert!(k1.sheave_change.abs() > 10.0 * k1.output_change.abs());
    // The modal fractions do not enter with the base set's damping; the bearing friction
    // constants do not enter the linear model, and Audacia's stinger displaces no water.
    assert_eq!(
        r.unused,
        vec!["zeta_1", "zeta_2_5", "zeta_6_up", "friction_coefficient", "bore_diameter", "water_level", "water_density"]
    );
}

/// With the adjusted (stiff) set the stinger follows the ship's rotation and the force is
/// inertial: the masses lead; among the parameters the thesis varied (stiffness and
/// damping) K2 still comes first. The motion ranking is unchanged.
#[test]
fn adjusted_set_ranks_k2_first_among_stiffness_and_damping() {
    let r = sea_state_ranking("adjusted");
    let thesis = ["K1", "K2", "K3_1", "K3_2", "K3_3", "K3_4", "D1", "D2"];
    let first = r.ranking.iter().find(|e| thesis.contains(&e.name.as_str())).unwrap();
    assert_eq!(first.name, "K2");
    let first_parameter = r.ranking.iter().find(|e| e.varied == Varied::Parameter).unwrap();
    assert!(first_parameter.name.starts_with('M'), "{}", first_parameter.name);
    assert_eq!(motions(&r), vec!["pitch", "heave", "surge"]);
}

/// The same ranking from a motion record through the propagator (time domain) as from the
/// sea state's spectra: the relative changes agree.
#[test]
fn record_and_sea_state_sensitivities_agree() {
    let setup = ModelSetup::load(&root("vessels/audacia.toml"), Some("base")).unwrap();
    let rao = RaoTable::load(&root("data/rao/audacia_example.csv")).unwrap();
    let spectrum = WaveSpectrum::jonswap(2.0, 9.0, 3.3).unwrap();
    let synth = MotionSynthesis::new(&spectrum, &rao, SynthesisOptions { seed: 3, components: 600, ..SynthesisOptions::default() }).unwrap();
    let record = MotionRecord::from_synthesis(&synth, 0.5, 3600.0).unwrap();
    let ex = Excitation::Record { motions: &record, skip_s: 100.0, hold: InputHold::BandLimited };
    let r = sensitivity(&setup, "total_force", 6, 0.02, &ex).unwrap();
    let s = sea_state_ranking("base");
    assert_eq!(r.ranking.iter().find(|e| e.varied == Varied::Parameter).unwrap().name, "K2");
    for name in ["K2", "pitch", "K3_1"] {
        let (a, b) = (change(&r, name), change(&s, name));
        assert!((a - b).abs() < 0.1 * b.abs(), "{name}: record {a}, sea state {b}");
    }
    assert!((r.output_std - s.output_std).abs() < 0.05 * s.output_std, "{} vs {}", r.output_std, s.output_std);
}

#[test]
fn sensitivity_inputs_are_checked() {
    let setup = ModelSetup::load(&root("vessels/audacia.toml"), Some("base")).unwrap();
    let rao = RaoTable::load(&root("data/rao/audacia_example.csv")).unwrap();
    let spectrum = WaveSpectrum::jonswap(2.0, 9.0, 3.3).unwrap();
    let ex = Excitation::SeaState { rao: &rao, spectrum: &spectrum, grid: GridOptions { points: 200, points_per_mode: 0 } };
    let msg = |o: &str, s: u32, f: f64| sensitivity(&setup, o, s, f, &ex).unwrap_err().to_string();
    assert!(msg("total_force", 6, 0.0).contains("--fraction = 0: must lie strictly between 0 and 1"));
    assert!(msg("load_cell_7", 6, 0.02).contains("unknown output 'load_cell_7'; the model's outputs are: load_cell_1, load_cell_2, load_cell_3, load_cell_4, total_force, phi, min_tension"));
    assert!(msg("min_tension", 6, 0.02).contains("min_tension is not a linear output"));
    assert!(msg("total_force", 99, 0.02).contains("the model has no sheave 99 (DOF alpha_99)"));
    // A record's start-up skip: a number of seconds, 0 or more, that leaves samples (an
    // infinite one overflowed the sample index and panicked).
    let synth = MotionSynthesis::new(&spectrum, &rao, SynthesisOptions { seed: 3, components: 100, ..SynthesisOptions::default() }).unwrap();
    let record = MotionRecord::from_synthesis(&synth, 1.0, 200.0).unwrap();
    for (skip, expected) in [(f64::INFINITY, "--skip = inf: must be a number of seconds, 0 or more"), (f64::NAN, "--skip = NaN: must be"), (-1.0, "--skip = -1: must be"), (1e300, "too few samples after skipping 1e300 s"), (195.0, "too few samples after skipping 195 s")] {
        let ex = Excitation::Record { motions: &record, skip_s: skip, hold: InputHold::BandLimited };
        let m = sensitivity(&setup, "total_force", 6, 0.02, &ex).unwrap_err().to_string();
        assert!(m.contains(expected), "skip {skip:e}: {m}");
    }
}

/// Thesis eq. 7.71-7.73 and table 5.1, and tables 7.19-7.20 on a synthetic record.
#[test]
fn uncertainty_follows_table_5_1() {
    let e = MeasurementErrors::default();
    // Surge/heave: 0.025 m or 2.5 %, whichever is larger; sign kept (magnitudes grow).
    assert!((e.perturb(0, 0.5, 1.0) - 0.525).abs() < 1e-15);
    assert!((e.perturb(1, 2.0, 1.0) - 2.05).abs() < 1e-15);
    assert!((e.perturb(0, -0.5, 1.0) + 0.525).abs() < 1e-15);
    assert!((e.perturb(1, -2.0, -1.0) + 1.95).abs() < 1e-15);
    // A sample smaller than its error changes sign in the "minimum" case, as the formula says.
    assert!((e.perturb(1, 0.01, -1.0) + 0.015).abs() < 1e-15);
    // Pitch: 0.01 degrees.
    assert!((e.perturb(2, 0.02, 1.0) - (0.02 + 0.01f64.to_radians())).abs() < 1e-15);
    assert!((e.load_cell_error() - 0.003).abs() < 1e-15);

    let setup = ModelSetup::load(&root("vessels/audacia.toml"), Some("adjusted_modal")).unwrap();
    let model = setup.model();
    let rao = RaoTable::load(&root("data/rao/audacia_example.csv")).unwrap();
    let synth = MotionSynthesis::new(&WaveSpectrum::jonswap(2.0, 9.0, 3.3).unwrap(), &rao, SynthesisOptions { seed: 8, components: 400, ..SynthesisOptions::default() }).unwrap();
    let record = MotionRecord::from_synthesis(&synth, 1.0, 3600.0).unwrap();
    let sel = OutputSel::parse(&model, "total_force").unwrap();
    let force = simulate(&model, &record, &sel.rows(&model), &Start::QuasiStatic, InputHold::BandLimited).unwrap().remove(0);
    let col = |k: usize| record.inputs.iter().map(|u| u[k]).collect::<Vec<f64>>();
    let table = InputTable::from_columns(record.time.clone(), vec![("surge", col(0)), ("heave", col(1)), ("pitch", col(2)), ("measured", force)]).unwrap();
    let r = uncertainty(&setup, &table, "total_force", Some("measured"), &e, Band::default(), 100.0, InputHold::BandLimited).unwrap();
    let [max, min, base] = [&r.predicted[0], &r.predicted[1], &r.predicted[2]];
    assert!(max.std > base.std && min.std < base.std, "{} {} {}", max.std, base.std, min.std);
    // The size of the change, in closed form (the next test's argument, for all three
    // channels at once): each perturbed channel is (1 + k_c) x_c plus a part uncorrelated
    // with every channel at every lag (Bussgang, for jointly Gaussian motions), with
    // k_c = cov(g_c(x_c), x_c) / var(x_c) for the error g_c = perturb(x_c) - x_c. So the
    // force is F +- G with cov(F, G) = sum k_c cov(F, F_c), F_c the response to channel c
    // alone, and (sigma+ - sigma-) / (2 sigma) = cov(F, G) / var(F) to third order; their
    // sum is the uncorrelated part's variance, which makes the maximum case the larger
    // change (thesis table 7.19: +3.4 % and -2.0 %).
    let cov = |a: &[f64], b: &[f64]| {
        let (ma, mb) = (a.iter().sum::<f64>() / a.len() as f64, b.iter().sum::<f64>() / b.len() as f64);
        a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum::<f64>() / a.len() as f64
    };
    let mut prepared = MotionRecord::from_table(&table, Derivatives::BandPassed(Band::default())).unwrap();
    for (u, raw) in prepared.inputs.iter_mut().zip(&record.inputs) {
        // The displacements as given, their rates band-passed: what uncertainty simulates.
        u[..3].copy_from_slice(&raw[..3]);
    }
    let skip = record.time.iter().position(|&t| t >= 100.0).unwrap();
    let response = |r: &MotionRecord| simulate(&model, r, &sel.rows(&model), &Start::QuasiStatic, InputHold::BandLimited).unwrap().remove(0)[skip..].to_vec();
    let whole = response(&prepared);
    let var_f = cov(&whole, &whole);
    let mut first_order = 0.0;
    for c in 0..3 {
        let x = col(c);
        let g: Vec<f64> = x.iter().map(|&v| e.perturb(c, v, 1.0) - v).collect();
        let k = cov(&g, &x) / cov(&x, &x);
        let alone = response(&prepared.scaled(std::array::from_fn(|d| if d == c { 1.0 } else { 0.0 })));
        first_order += k * cov(&whole, &alone) / var_f;
    }
    let (up, down) = (max.std_change, min.std_change);
    println!("std changes {up:+.5} / {down:+.5}, closed form +-{first_order:.5}");
    assert!(first_order > 0.01, "the test needs errors that matter: {first_order}");
    assert!(((up - down) / 2.0 - first_order).abs() < 0.03 * first_order, "std changes +{up} / {down}: half their difference vs {first_order} in closed form");
    assert!(up + down > 0.0, "the maximum case changes the std more: +{up} / {down}");
    // Measured: every sample x (1 +- 0.3 %), so mean and std scale exactly.
    let m = r.measured.as_ref().unwrap();
    assert!((m[0].std / m[2].std - 1.003).abs() < 1e-12 && (m[1].std / m[2].std - 0.997).abs() < 1e-12);
    assert!((m[0].mean / m[2].mean - 1.003).abs() < 1e-12);
    assert!((r.measured_band.unwrap() - 0.003 * m[2].std).abs() < 1e-9 * m[2].std);
    // The accuracy band of thesis 7.10.5: input error on the measured std plus the load cells'.
    assert!((r.input_band - r.input_relative * m[2].std).abs() < 1e-9 * m[2].std);
    assert!((r.total_band - r.input_band - r.measured_band.unwrap()).abs() < 1e-9);
    let msg = uncertainty(&setup, &table, "total_force", Some("nope"), &e, Band::default(), 0.0, InputHold::BandLimited).unwrap_err().to_string();
    assert!(msg.contains("no measured column 'nope' (columns: surge, heave, pitch, measured)"), "{msg}");
}

/// The pitch error's effect in closed form. For a Gaussian record x with standard deviation
/// sigma, the "maximum" case x + e sign(x) is (1 + c e) x plus a part uncorrelated with x
/// at every lag, with c = E|x| / sigma^2 = sqrt(2/pi) / sigma (Bussgang's theorem); so any
/// linear response's standard deviation changes by +c e (and by -c e in the "minimum"
/// case), to first order in e / sigma. The derivatives are derived from the perturbed
/// displacement and so scale with it. Surge and heave are zero: their error is then a
/// constant offset, which moves the mean only.
#[test]
fn a_pitch_error_changes_the_force_std_by_e_times_sqrt_2_over_pi_over_sigma() {
    let e = MeasurementErrors::default();
    let setup = ModelSetup::load(&root("vessels/audacia.toml"), Some("base")).unwrap();
    let rao = RaoTable::load(&root("data/rao/audacia_example.csv")).unwrap();
    let synth = MotionSynthesis::new(&WaveSpectrum::jonswap(2.0, 9.0, 3.3).unwrap(), &rao, SynthesisOptions { seed: 3, components: 600, ..SynthesisOptions::default() }).unwrap();
    let record = MotionRecord::from_synthesis(&synth, 0.5, 4.0 * 3600.0).unwrap();
    let pitch: Vec<f64> = record.inputs.iter().map(|u| u[2]).collect();
    let zeros = vec![0.0; pitch.len()];
    let table = InputTable::from_columns(record.time.clone(), vec![("surge", zeros.clone()), ("heave", zeros), ("pitch", pitch.clone())]).unwrap();
    let r = uncertainty(&setup, &table, "total_force", None, &e, Band::default(), 200.0, InputHold::BandLimited).unwrap();
    // c from the record itself (its E|x| and variance: the sample's own Bussgang factor).
    let n = pitch.len() as f64;
    let mean = pitch.iter().sum::<f64>() / n;
    let var = pitch.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    let c = pitch.iter().map(|x| x.abs()).sum::<f64>() / n / var;
    let sigma = var.sqrt();
    assert!((c * sigma - (2.0 / std::f64::consts::PI).sqrt()).abs() < 0.02, "a Gaussian record: c sigma = {} vs sqrt(2/pi)", c * sigma);
    let expected = c * e.pitch_abs_rad;
    let (up, down) = (r.predicted[0].std_change, r.predicted[1].std_change);
    println!("pitch sigma {:.4} deg, e/sigma {:.4}: std change +{up:.5} / {down:.5}, closed form +-{expected:.5}", sigma.to_degrees(), e.pitch_abs_rad / sigma);
    assert!(expected > 0.01, "the test needs an error that matters: {expected}");
    // Second order in e / sigma (0.078 here) and the sample's departure from Gaussian are
    // what is left: measured 0.5 % and 1 % of the change.
    for (got, sign) in [(up, 1.0), (down, -1.0)] {
        assert!((got - sign * expected).abs() < 0.03 * expected, "std change {got} vs {}", sign * expected);
    }
}
