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
    // Upsampled 32x (a twentieth of the 1.5729 Hz first mode's period, ceil(20 x 1.5729 x
    // 1 s)): fine enough, so no note of an interpolation error.
    assert_eq!(result.upsample, 32);
    assert!(!result.notes.iter().any(|n| n.contains("interpolation error")), "{:?}", result.notes);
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
        let mean = r["predicted"]["mean"].as_f64().unwrap();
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
    // The report names what it was made from (an old report in the same folder could pass
    // for a new one).
    let input = format!("logger export {} (channel map {})", logger.display(), root.join("data/logger/synthetic_audacia.channels.toml").display());
    assert_eq!(summary["input"].as_str(), Some(input.as_str()));
    let fl_model = summary["fl_model"].as_str().unwrap();
    assert!(fl_model.starts_with("the FMU built for this file and set (GUID {") && fl_model.ends_with("})"), "{fl_model}");
    assert!(html.contains(&format!("Input: {input}. FL prediction: {fl_model}.")), "the page names its input");
    assert!(html.contains("<svg"), "the page has inline figures");
    assert!(html.contains("normalised cross-covariance"), "the page has the reviewing figures");
    assert!(!html.contains("NaN"), "no NaN in the page");
    // Method 7's rows carry summary.json's numbers, FL | RL (7a read keys the review does
    // not have and showed "- / - | - / -" in every report).
    let cells = |model: &str| {
        let (sp, sg) = (&summary[model]["spectrum"]["value"], &summary[model]["spectrogram"]["value"]);
        let f = |v: &serde_json::Value| v.as_f64().unwrap_or_else(|| panic!("{model}: {v}"));
        [
            format!("{:.4} / {:.4}", f(&sp["predicted"]["peak_frequency_hz"]), f(&sp["measured"]["peak_frequency_hz"])),
            format!("{:.3} / {:.3}", f(&sg["map_correlation"]), f(&sg["band_energy_correlation"])),
            format!("{:.4} / {:.4}", f(&sg["predicted_mean_dominant_frequency_hz"]), f(&sg["measured_mean_dominant_frequency_hz"])),
        ]
    };
    let names = ["7a. spectrum peak frequency predicted / measured [Hz]", "7b. spectrogram correlation: power maps / in-band energy per segment", "7b. mean dominant frequency predicted / measured [Hz]"];
    for ((name, fl), rl) in names.iter().zip(cells("review_fl")).zip(cells("review_rl")) {
        let row = format!("<tr><th>{name}</th><td>{fl} | {rl}</td></tr>");
        assert!(html.contains(&row), "no row {row} in the review table");
    }
    let csv = std::fs::read_to_string(report.join("predictions.csv")).unwrap();
    assert!(csv.lines().next().unwrap().contains("fl_total_force"));
    assert_eq!(csv.lines().count(), 3601, "one row per second of the one-hour record");
}

/// `run` with a prebuilt FMU (`--fmu`, for a machine without this source tree or cargo)
/// predicts exactly what it does with the FMU it builds itself; an FMU of another set, or
/// one given with the switching model on, is refused before the run, naming why.
#[test]
fn a_prebuilt_fmu_gives_the_same_run_and_one_of_another_set_is_refused() {
    use hangoff::models::switching::SwitchingOptions;
    use hangoff::package::{build_fmu, PackageOptions};
    use hangoff::pipeline::{run_with_progress, RunOptions};
    let root = workspace_root();
    let dir = tempfile::tempdir().unwrap();
    let reeving = root.join("vessels/audacia.toml");
    // Ten minutes of the bundled record, preprocessed (a motion record).
    let logger = root.join("data/logger/synthetic_audacia.csv");
    let (record, _) = InputSource::detect(&logger, None, false).unwrap().load(&PreprocessOptions::default()).unwrap();
    let full = dir.path().join("full.csv");
    record.write_csv(&full).unwrap();
    let text = std::fs::read_to_string(&full).unwrap();
    let motions = dir.path().join("motions.csv");
    std::fs::write(&motions, text.lines().take(601).collect::<Vec<_>>().join("\n") + "\n").unwrap();
    let source = InputSource::detect(&motions, None, false).unwrap();
    let fmu = |set: &str| {
        let output = dir.path().join(format!("{set}.fmu"));
        build_fmu(&PackageOptions { reeving: reeving.clone(), set: Some(set.into()), output: output.clone(), workspace: None, verbose: false }).unwrap();
        output
    };
    let (adjusted, base) = (fmu("adjusted"), fmu("base"));
    let options = |fmu: Option<&std::path::Path>, switching: &SwitchingOptions| RunOptions {
        switching: switching.clone(),
        fmu: fmu.map(|p| p.to_path_buf()),
        ..RunOptions::default()
    };
    let run_with = |fmu: Option<&std::path::Path>, switching: &SwitchingOptions| {
        run_with_progress(&reeving, Some("adjusted"), &source, &options(fmu, switching), &|_| {})
    };
    let built = run_with(None, &SwitchingOptions::default()).unwrap();
    let given = run_with(Some(&adjusted), &SwitchingOptions::default()).unwrap();
    assert_eq!(built.fl.len(), given.fl.len());
    for (a, b) in built.fl.iter().zip(&given.fl) {
        assert_eq!(a.name, b.name);
        assert_eq!(a.values.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), b.values.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), "{}", a.name);
    }
    assert_eq!(given.fl[0].values.len(), 600, "the header and 600 samples were kept");
    // Each names the FMU it ran, with the same GUID (the same file and set).
    let guid = |r: &hangoff::pipeline::RunResult| r.fl_model.rsplit_once("(GUID ").map(|(_, g)| g.to_string());
    assert!(given.fl_model.starts_with(&format!("the FMU {} (GUID {{", adjusted.display())), "{}", given.fl_model);
    assert!(built.fl_model.starts_with("the FMU built for this file and set") && guid(&built).is_some() && guid(&built) == guid(&given), "{} / {}", built.fl_model, given.fl_model);
    assert_eq!(given.input, format!("motion record {}", motions.display()));
    // A motion record runs on its own 1 s samples, which the adjusted set's first mode
    // needs 32 times finer: the run says so, with the factor that would do.
    for r in [&built, &given] {
        let note = r.notes.iter().find(|n| n.contains("interpolation error")).unwrap_or_else(|| panic!("no note of the interpolation error: {:?}", r.notes));
        assert!(note.contains("samples every 1 s") && note.contains("(0.636 s, so at most 0.0318 s)") && note.contains("hangoff preprocess --upsample 32` (at its default 1 s resampling)"), "{note}");
    }
    let e = format!("{:#}", run_with(Some(&base), &SwitchingOptions::default()).unwrap_err());
    // The first parameter that differs, in alphabetical order (D1 before K1).
    assert!(e.contains(&format!("{}: parameter D1 is 1200 in the FMU but 42000 in {} (set adjusted); build the FMU for this set", base.display(), reeving.display())), "{e}");
    // The same parameters but a moved hinge: the FMU's GUID, from the file's bytes, shows it.
    let moved = dir.path().join("moved.toml");
    let text = std::fs::read_to_string(&reeving).unwrap();
    assert!(text.contains("A = [-110.0, 6.0]"));
    std::fs::write(&moved, text.replace("A = [-110.0, 6.0]", "A = [-100.0, 9.0]")).unwrap();
    let e = format!("{:#}", run_with_progress(&moved, Some("adjusted"), &source, &options(Some(&adjusted), &SwitchingOptions::default()), &|_| {}).unwrap_err());
    assert!(e.contains(&format!("{}: built from another reeving file, another version of {}, or by another version of hangoff", adjusted.display(), moved.display())) && e.contains("rebuild it"), "{e}");
    // The file's own values are base's: an FMU built without a set agrees in every
    // parameter, but its GUID names no set, and the message says which it was built for.
    let own = dir.path().join("own.fmu");
    build_fmu(&PackageOptions { reeving: reeving.clone(), set: None, output: own.clone(), workspace: None, verbose: false }).unwrap();
    let e = format!("{:#}", run_with_progress(&reeving, Some("base"), &source, &options(Some(&own), &SwitchingOptions::default()), &|_| {}).unwrap_err());
    assert!(
        e.contains(&format!("{}: built from {} for the file's own values (no --set), not for set base (its GUID says so, although its parameters agree)", own.display(), reeving.display()))
            && e.contains("rebuild it (hangoff build-fmu --set base)"),
        "{e}"
    );
    let slack = SwitchingOptions { slack: true, ..SwitchingOptions::default() };
    let e = format!("{:#}", run_with(Some(&adjusted), &slack).unwrap_err());
    assert!(e.contains("with --slack or --friction the FL prediction comes from the switching model"), "{e}");
}
