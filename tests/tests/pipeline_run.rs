//! `hangoff run` end to end on the bundled synthetic record (data/logger): preprocess, FL
//! through the FMU, RL, review, report. The synthetic "measured" forces were made by the FL
//! model with the adjusted set, so the FL prediction must correlate with them closely and
//! match their standard deviation; the report's figures must be finite.

use hangoff::pipeline::report::write_run_report;
use hangoff::pipeline::{run, InputSource, PreprocessOptions};
use hangoff_generator::Reeving;
use hangoff_linear::static_equilibrium;
use hangoff_tests::workspace_root;
use nalgebra::DVector;

#[test]
fn run_on_the_bundled_sample_record_writes_a_complete_report() {
    let root = workspace_root();
    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("report");
    let logger = root.join("data/logger/synthetic_audacia.csv");
    let source = InputSource::detect(&logger, None, false).unwrap();
    let result = run(&root.join("vessels/audacia.toml"), Some("adjusted"), &source, &PreprocessOptions::default(), None).unwrap();
    write_run_report(&result, &report).unwrap();
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(report.join("summary.json")).unwrap()).unwrap();
    // The preprocessed motions have zero mean (the band-pass removes it), so the linear
    // model's mean force is its static value at rest: the total force at the static
    // equilibrium of the adjusted set, computed here from the reeving file.
    let reeving = Reeving::load(&root.join("vessels/audacia.toml")).unwrap();
    let model = reeving.linear_model(reeving.set(Some("adjusted")).unwrap());
    let q = static_equilibrium(&model, &DVector::zeros(9)).unwrap();
    let static_force = model.output("total_force").unwrap().eval(&q, &DVector::zeros(q.len()), &DVector::zeros(9));
    for model in ["review_fl", "review_rl"] {
        let r = &summary[model];
        let mean = r["mean_predicted"].as_f64().unwrap();
        let std = &r["standard_deviation"]["value"];
        let (p, m) = (std["predicted"].as_f64().unwrap(), std["measured"].as_f64().unwrap());
        assert!(p.is_finite() && m.is_finite());
        // FL is that linear model: its mean is the static force but for the start-up and
        // the record's finite length (31 N of a 279 kN std). RL balances the same static
        // load with rigid links, 4.4 kN (0.02 %) off the elastic model's.
        let mean_tolerance = if model == "review_fl" { 0.01 * m } else { 0.05 * m };
        assert!((mean - static_force).abs() < mean_tolerance, "{model} mean {mean} vs static {static_force}");
        // Both follow the measured spread: 0.6 % (FL) and 0.3 % (RL) off it (the measured
        // load cells carry thesis table 5.1's noise and rounding, and the predictions run on
        // the motions as logged and filtered, data/README.md).
        assert!((p - m).abs() < 0.015 * m, "{model}: std {p} vs measured {m}");
        let xc = &r["cross_covariance"]["value"];
        assert!(xc["best_value"].as_f64().unwrap() > 0.95, "{model}: {xc}");
        assert_eq!(xc["best_lag_s"].as_f64().unwrap(), 0.0, "{model}: no lag against its own synthetic truth");
        let pac = r["peak_amplitude_correlation"]["value"].as_f64().unwrap();
        assert!(pac > 0.9, "{model}: peak amplitude correlation {pac}");
    }
    let html = std::fs::read_to_string(report.join("index.html")).unwrap();
    assert!(html.contains("<svg"), "the page has inline figures");
    assert!(html.contains("normalised cross-covariance"), "the page has the reviewing figures");
    assert!(!html.contains("NaN"), "no NaN in the page");
    let csv = std::fs::read_to_string(report.join("predictions.csv")).unwrap();
    assert!(csv.lines().next().unwrap().contains("fl_total_force"));
    assert_eq!(csv.lines().count(), 3601, "one row per second of the one-hour record");
}
