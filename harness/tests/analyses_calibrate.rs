//! Calibration: the bounded Nelder-Mead on functions with known minima, and the recovery
//! of known parameter factors from synthetic records made with them.

use std::path::PathBuf;

use hangoff::analyses::calibrate::{calibrate, parse_fit, predict, CalibrationOptions, MeasuredRecord, Objective};
use hangoff::analyses::optimise::{nelder_mead, NelderMeadOptions};
use hangoff::analyses::timedomain::{InputHold, MotionRecord};
use hangoff::analyses::ModelSetup;
use hangoff::seastate::{MotionSynthesis, RaoTable, SynthesisOptions, WaveSpectrum};

fn root(p: &str) -> PathBuf {
    [env!("CARGO_MANIFEST_DIR"), "..", p].iter().collect()
}

#[test]
fn nelder_mead_finds_known_minima() {
    // Rosenbrock: minimum 0 at (1, 1).
    let rosen = |x: &[f64]| Ok((1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2));
    let o = NelderMeadOptions { step: 0.5, f_tolerance: 1e-14, x_tolerance: 1e-9, max_evaluations: 5000 };
    let m = nelder_mead(rosen, &[-1.2, 1.0], &[-5.0, -5.0], &[5.0, 5.0], &o).unwrap();
    assert!(m.converged, "{}", m.message);
    assert!((m.x[0] - 1.0).abs() < 1e-5 && (m.x[1] - 1.0).abs() < 1e-5, "{:?}", m.x);
    // A minimum outside the box lands on the bound: (x - 3)^2 + (y + 1)^2 on [0, 2] x [0, 2].
    let q = |x: &[f64]| Ok((x[0] - 3.0).powi(2) + (x[1] + 1.0).powi(2));
    let m = nelder_mead(q, &[1.0, 1.0], &[0.0, 0.0], &[2.0, 2.0], &o).unwrap();
    assert!((m.x[0] - 2.0).abs() < 1e-8 && m.x[1].abs() < 1e-8, "{:?}", m.x);
    assert!((m.f - 2.0).abs() < 1e-12);
    // One dimension.
    let m = nelder_mead(|x: &[f64]| Ok((x[0] - 0.3).powi(2)), &[0.0], &[-1.0], &[1.0], &o).unwrap();
    assert!((m.x[0] - 0.3).abs() < 1e-8);
    // Too few evaluations: not converged, says so, reports the best point found.
    let m = nelder_mead(rosen, &[-1.2, 1.0], &[-5.0, -5.0], &[5.0, 5.0], &NelderMeadOptions { max_evaluations: 15, ..o }).unwrap();
    assert!(!m.converged);
    assert!(m.message.contains("did not converge within 15 evaluations"), "{}", m.message);
    assert!(m.f <= (1.0f64 - -1.2).powi(2) + 100.0 * (1.0f64 - 1.44).powi(2));
    // Bad input.
    assert!(nelder_mead(q, &[1.0], &[0.0, 0.0], &[2.0, 2.0], &o).is_err());
    assert!(nelder_mead(q, &[1.0, 1.0], &[3.0, 0.0], &[2.0, 2.0], &o).unwrap_err().to_string().contains("coordinate 0"));
}

fn record(seed: u64, seconds: f64) -> MotionRecord {
    let rao = RaoTable::load(&root("data/rao/audacia_example.csv")).unwrap();
    let spectrum = WaveSpectrum::jonswap(2.5, 9.0, 3.3).unwrap();
    let synth = MotionSynthesis::new(&spectrum, &rao, SynthesisOptions { seed, components: 300, ..SynthesisOptions::default() }).unwrap();
    MotionRecord::from_synthesis(&synth, 0.5, seconds).unwrap()
}

/// Synthetic "measurements" made with K2 x 1.3 and M3 x 0.92 are fitted back from the
/// file's values, to 0.1 %, with both objectives; the objective falls to round-off.
#[test]
fn calibration_recovers_known_factors() {
    let setup = ModelSetup::load(&root("vessels/audacia.toml"), Some("base")).unwrap();
    let motions = record(21, 900.0);
    let mut truth = setup.values.clone();
    let k2 = setup.parameter_index("K2", "test").unwrap();
    let m3 = setup.parameter_index("M3", "test").unwrap();
    truth[k2] *= 1.3;
    truth[m3] *= 0.92;
    let rec0 = MeasuredRecord { motions: motions.clone(), output: "total_force".into(), measured: vec![] };
    let measured = predict(&setup, &truth, &rec0, InputHold::BandLimited).unwrap();
    let rec = MeasuredRecord { measured, ..rec0 };
    let items = parse_fit(&setup, "K2_scale, M3", (0.5, 2.0)).unwrap();
    assert_eq!(items[0].names, vec!["K2"]);
    for objective in [Objective::parse("rms").unwrap(), Objective::parse("moments").unwrap()] {
        let options = CalibrationOptions {
            objective: objective.clone(),
            skip_s: 60.0,
            optimiser: NelderMeadOptions { max_evaluations: 300, ..NelderMeadOptions::default() },
            hold: InputHold::BandLimited,
            review: Default::default(),
        };
        let r = calibrate(&setup, &rec, &items, &options).unwrap();
        assert!(r.converged, "{objective:?}: {}", r.message);
        assert!((r.items[0].factor - 1.3).abs() < 1e-3, "{objective:?}: K2 factor {}", r.items[0].factor);
        assert!((r.items[1].factor - 0.92).abs() < 1e-3, "{objective:?}: M3 factor {}", r.items[1].factor);
        assert!(r.objective_after < 1e-6 * r.objective_before, "{objective:?}: {} -> {}", r.objective_before, r.objective_after);
        assert_eq!(r.items[0].parameters[0].0, "K2");
        assert!((r.items[0].parameters[0].2 / r.items[0].parameters[0].1 - r.items[0].factor).abs() < 1e-12);
        // The review figures: before, the std is off; after, it matches.
        let after = r.review_after.standard_deviation.value().unwrap();
        assert!(after.relative_difference.unwrap().abs() < 1e-3, "{:?}", after);
        let before = r.review_before.standard_deviation.value().unwrap();
        assert!(before.relative_difference.unwrap().abs() > 0.05, "{:?}", before);
    }
}

/// A group: one factor on K3_1..K3_4. A fit that cannot reach the truth within its bounds
/// ends at the bound and says so.
#[test]
fn group_fit_and_a_fit_against_a_bound() {
    let setup = ModelSetup::load(&root("vessels/audacia.toml"), Some("base")).unwrap();
    let motions = record(5, 600.0);
    let mut truth = setup.values.clone();
    for n in ["K3_1", "K3_2", "K3_3", "K3_4"] {
        truth[setup.parameter_index(n, "test").unwrap()] *= 0.7;
    }
    let rec0 = MeasuredRecord { motions, output: "load_cell_2".into(), measured: vec![] };
    let measured = predict(&setup, &truth, &rec0, InputHold::BandLimited).unwrap();
    let rec = MeasuredRecord { measured, ..rec0 };
    let options = CalibrationOptions { objective: Objective::Rms, skip_s: 30.0, optimiser: NelderMeadOptions::default(), hold: InputHold::BandLimited, review: Default::default() };
    let items = parse_fit(&setup, "K3_*_scale", (0.1, 10.0)).unwrap();
    assert_eq!(items[0].names, vec!["K3_1", "K3_2", "K3_3", "K3_4"]);
    let r = calibrate(&setup, &rec, &items, &options).unwrap();
    assert!((r.items[0].factor - 0.7).abs() < 1e-3, "{}", r.items[0].factor);
    let bounded = parse_fit(&setup, "K3_*=0.8:1.2", (0.1, 10.0)).unwrap();
    let r = calibrate(&setup, &rec, &bounded, &options).unwrap();
    assert!((r.items[0].factor - 0.8).abs() < 1e-6 && r.items[0].at_bound, "{:?}", r.items[0]);
}

#[test]
fn fit_lists_are_checked() {
    let setup = ModelSetup::load(&root("vessels/audacia.toml"), None).unwrap();
    let msg = |s: &str| parse_fit(&setup, s, (0.1, 10.0)).unwrap_err().to_string();
    let m = msg("K9_scale");
    assert!(m.contains("unknown parameter 'K9' (--fit); the parameters of") && m.contains("K1, K2, K3_1"), "{m}");
    assert!(msg("Q*").contains("unknown parameter 'Q*' (--fit group matches no parameter)"));
    assert!(msg("K3_*, K3_2").contains("parameter K3_2 is in both 'K3_*' and 'K3_2'"));
    assert!(msg("K2=2:1").contains("factor bounds [2, 1] must satisfy 0 < low <= high"));
    assert!(msg("K2=a:1").contains("'a' is not a number"));
    // Default bounds that cannot be used are --bounds' fault, whichever item takes them.
    let m = parse_fit(&setup, "K2", (0.0, 10.0)).unwrap_err().to_string();
    assert!(m.contains("--bounds 0:10: factor bounds must satisfy 0 < low <= high"), "{m}");
    assert!(msg(" , ").contains("no parameter to fit"));
    // Gravity is not the vessel's to fit, alone or in a group that holds it.
    for item in ["g", "g_scale", "*"] {
        let m = msg(item);
        assert!(m.contains(&format!("--fit item '{item}': g is the gravitational acceleration, a constant")), "{m}");
    }
}
