//! The master against the C mass-spring-damper FMU and its analytic solution: interpolated
//! inputs (steps smaller and larger than the input spacing), held inputs, free response,
//! parameters, recording choices and the CSV result.

mod importer_common;

use hangoff::fmi::Fmu;
use hangoff::master::{simulate, InputTable, ResultTable, SimulationOptions};
use importer_common::*;

/// Arbitrary piecewise-linear force samples (N) every 0.5 s over 0..8 s.
fn wavy_force() -> (Vec<f64>, Vec<f64>) {
    let times: Vec<f64> = (0..=16).map(|i| i as f64 * 0.5).collect();
    let values = times.iter().enumerate().map(|(i, &t)| 3.0 * (0.9 * t).sin() + (i % 3) as f64 - 1.0).collect();
    (times, values)
}

/// Integral of the piecewise-linear force from the first sample to `t` (trapezoids).
fn linear_impulse(times: &[f64], values: &[f64], t: f64) -> f64 {
    let mut total = 0.0;
    for i in 0..times.len() - 1 {
        let (a, b) = (times[i], times[i + 1].min(t));
        if b <= a {
            break;
        }
        let slope = (values[i + 1] - values[i]) / (times[i + 1] - times[i]);
        total += (b - a) * (values[i] + 0.5 * slope * (b - a));
    }
    total
}

fn assert_close(what: &str, t: f64, got: f64, want: f64, tolerance: f64) {
    assert!((got - want).abs() <= tolerance, "{what} at t = {t}: got {got}, analytic {want} (difference {:e})", got - want);
}

fn check_interpolated(result: &ResultTable, times: &[f64], values: &[f64]) {
    let x = result.column("x").unwrap();
    let impulse = result.column("impulse").unwrap();
    for (i, &t) in result.time().iter().enumerate() {
        assert_close("x", t, x[i], piecewise_linear_response(times, values, t), 1e-9);
        assert_close("impulse", t, impulse[i], linear_impulse(times, values, t), 1e-9);
    }
}

#[test]
fn interpolated_inputs_follow_the_straight_lines_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::open(&build_fmu(dir.path(), "msd", Variant::FULL)).unwrap();
    let (times, values) = wavy_force();
    let inputs = InputTable::from_columns(times.clone(), vec![("force", values.clone())]).unwrap();

    // Communication step smaller than the input spacing: value and slope inside segments.
    let fine = simulate(&fmu, &inputs, &SimulationOptions { step: Some(0.1), ..Default::default() }).unwrap();
    assert_eq!(fine.len(), 81);
    assert_eq!(fine.names(), ["x", "v", "impulse"]);
    check_interpolated(&fine, &times, &values);

    // Larger than the spacing: the master splits steps at the samples, records on its grid.
    let coarse = simulate(&fmu, &inputs, &SimulationOptions { step: Some(1.0), ..Default::default() }).unwrap();
    assert_eq!(coarse.time(), (0..=8).map(f64::from).collect::<Vec<_>>());
    check_interpolated(&coarse, &times, &values);

    // A step that does not divide the span: the last step is shorter.
    let odd = simulate(&fmu, &inputs, &SimulationOptions { step: Some(0.3), ..Default::default() }).unwrap();
    assert_eq!(*odd.time().last().unwrap(), 8.0);
    check_interpolated(&odd, &times, &values);
}

#[test]
fn held_inputs_are_constant_over_each_step() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::open(&build_fmu(dir.path(), "hold", Variant::HOLD)).unwrap();
    // A ramp of 2 N/s sampled every second; the FMU cannot interpolate, so with a 0.25 s step
    // it must see 2 t_k held over [t_k, t_k + 0.25): a staircase.
    let times: Vec<f64> = (0..=10).map(f64::from).collect();
    let values: Vec<f64> = times.iter().map(|t| 2.0 * t).collect();
    let inputs = InputTable::from_columns(times.clone(), vec![("force", values.clone())]).unwrap();
    let h = 0.25;
    let result = simulate(&fmu, &inputs, &SimulationOptions { step: Some(h), ..Default::default() }).unwrap();
    assert_eq!(result.len(), 41);

    let x = result.column("x").unwrap();
    let impulse = result.column("impulse").unwrap();
    let mut largest_gap_to_ramp: f64 = 0.0;
    for (i, &t) in result.time().iter().enumerate() {
        let steps: Vec<f64> = (0..i).map(|k| k as f64 * h).collect();
        // The held force rises by 2 h at every step start after the first (it starts at 0).
        let staircase: f64 = steps.iter().skip(1).map(|&tk| 2.0 * h * step_response(t - tk)).sum();
        assert_close("x", t, x[i], staircase, 1e-9);
        let held_impulse: f64 = steps.iter().map(|&tk| 2.0 * tk * h).sum();
        assert_close("impulse", t, impulse[i], held_impulse, 1e-9);
        largest_gap_to_ramp = largest_gap_to_ramp.max((x[i] - 2.0 * ramp_response(t)).abs());
    }
    // The staircase really differs from the ramp (so the test would see interpolation).
    assert!(largest_gap_to_ramp > 1e-2, "{largest_gap_to_ramp}");
}

#[test]
fn fixed_step_fmu_refuses_a_step_that_does_not_fit() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::open(&build_fmu(dir.path(), "hold", Variant::HOLD)).unwrap();
    let inputs = InputTable::from_columns(vec![0.0, 10.0], vec![("force", vec![0.0, 1.0])]).unwrap();
    let message = simulate(&fmu, &inputs, &SimulationOptions { step: Some(0.3), ..Default::default() }).unwrap_err().to_string();
    assert!(message.contains("cannot handle a variable communication step size"), "{message}");
}

#[test]
fn free_response_and_default_experiment() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::open(&build_fmu(dir.path(), "msd", Variant::FULL)).unwrap();
    let options = SimulationOptions::default().parameter("x0", 0.1);
    // No inputs, no times given: DefaultExperiment's 0..10 s in steps of 0.01 s.
    let result = simulate(&fmu, &InputTable::empty(), &options).unwrap();
    assert_eq!(result.len(), 1001);
    assert_eq!(*result.time().last().unwrap(), 10.0);
    let x = result.column("x").unwrap();
    for (i, &t) in result.time().iter().enumerate() {
        assert_close("x", t, x[i], free_response(t, 0.1), 1e-10);
    }
}

#[test]
fn without_any_step_the_input_samples_are_the_communication_points() {
    let dir = tempfile::tempdir().unwrap();
    let xml = model_description(Variant::FULL).replace(r#" stepSize="0.01""#, "");
    let fmu = Fmu::open(&build_fmu_with(dir.path(), "nostep", Variant::FULL, &xml)).unwrap();
    let times = vec![0.0, 0.4, 1.0, 1.1, 2.5];
    let values = vec![1.0, -1.0, 0.5, 2.0, 0.0];
    let inputs = InputTable::from_columns(times.clone(), vec![("force", values.clone())]).unwrap();
    let result = simulate(&fmu, &inputs, &SimulationOptions::default()).unwrap();
    assert_eq!(result.time(), times.as_slice());
    check_interpolated(&result, &times, &values);
}

#[test]
fn parameters_of_every_type_and_chosen_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::open(&build_fmu(dir.path(), "msd", Variant::FULL)).unwrap();
    let inputs = InputTable::from_columns(vec![0.0, 4.0], vec![("force", vec![0.0, 4.0])]).unwrap();
    let options = SimulationOptions {
        step: Some(0.5),
        outputs: Some(vec!["x".into(), "fail_mode".into(), "invert_force".into(), "c".into()]),
        ..Default::default()
    }
    .parameter("invert_force", true)
    .parameter("label", "renamed")
    .parameter("fail_mode", 0)
    .parameter("c", 0.4);
    let result = simulate(&fmu, &inputs, &options).unwrap();
    assert_eq!(result.names(), ["x", "fail_mode", "invert_force", "c"]);
    assert!(result.column("v").is_none());
    assert!(result.column("invert_force").unwrap().iter().all(|&b| b == 1.0));
    assert!(result.column("fail_mode").unwrap().iter().all(|&b| b == 0.0));
    for (i, &t) in result.time().iter().enumerate() {
        // invert_force flips the applied force, so the ramp response changes sign.
        assert_close("x", t, result.column("x").unwrap()[i], -ramp_response(t), 1e-9);
    }

    let message = simulate(&fmu, &inputs, &SimulationOptions::default().parameter("m", true)).unwrap_err().to_string();
    assert!(message.contains("parameter 'm'") && message.contains("Real"), "{message}");
    let message = simulate(&fmu, &inputs, &SimulationOptions::default().parameter("x", 1.0)).unwrap_err().to_string();
    assert!(message.contains("parameter 'x'") && message.contains("cannot be set"), "{message}");
    let options = SimulationOptions { outputs: Some(vec!["label".into()]), ..Default::default() };
    let message = simulate(&fmu, &inputs, &options).unwrap_err().to_string();
    assert!(message.contains("output 'label'") && message.contains("String"), "{message}");
}

#[test]
fn csv_inputs_and_results_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::open(&build_fmu(dir.path(), "msd", Variant::FULL)).unwrap();
    let (times, values) = wavy_force();
    let mut text = String::from("time, force\n");
    for (t, v) in times.iter().zip(&values) {
        text.push_str(&format!("{t},{v}\n"));
    }
    let input_path = dir.path().join("motions.csv");
    std::fs::write(&input_path, text).unwrap();
    let from_file = InputTable::read_csv(&input_path).unwrap();
    let from_memory = InputTable::from_columns(times, vec![("force", values)]).unwrap();
    assert_eq!(from_file.column("force"), from_memory.column("force"));

    let options = SimulationOptions { step: Some(0.05), ..Default::default() };
    let result = simulate(&fmu, &from_file, &options).unwrap();
    assert_eq!(result, simulate(&fmu, &from_memory, &options).unwrap());

    let out_dir = dir.path().join("out");
    std::fs::create_dir(&out_dir).unwrap();
    let out = out_dir.join("result.csv");
    result.write_csv(&out).unwrap();
    assert_eq!(ResultTable::read_csv(&out).unwrap(), result, "the CSV must read back bit for bit");
    let files: Vec<_> = std::fs::read_dir(&out_dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(files, ["result.csv"], "no temporary file may be left beside the result");
    let header = std::fs::read_to_string(&out).unwrap().lines().next().unwrap().to_string();
    assert_eq!(header, "time,x,v,impulse");
    // A result file like every other (crate::output): with the permissions of any new file
    // (not a temporary file's 0600), and never written over something that is not a
    // regular file, nor into a folder that does not exist.
    use std::os::unix::fs::PermissionsExt;
    let plain = dir.path().join("plain");
    std::fs::write(&plain, "").unwrap();
    let mode = |p: &std::path::Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode(&out), mode(&plain));
    let e = format!("{:#}", result.write_csv(&out_dir).unwrap_err());
    assert!(e.contains("exists and is not a regular file"), "{e}");
    let e = format!("{:#}", result.write_csv(&dir.path().join("missing").join("r.csv")).unwrap_err());
    assert!(e.contains("missing/r.csv: cannot be written: the folder ") && e.ends_with("missing does not exist") && !e.contains(".hangoff-"), "{e}");
    let files: Vec<_> = std::fs::read_dir(&out_dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(files, ["result.csv"]);
}

#[test]
fn input_table_problems_name_the_column() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::open(&build_fmu(dir.path(), "msd", Variant::FULL)).unwrap();
    let unknown = InputTable::from_columns(vec![0.0, 1.0], vec![("forse", vec![0.0, 1.0])]).unwrap();
    let message = simulate(&fmu, &unknown, &SimulationOptions::default()).unwrap_err().to_string();
    assert!(message.contains("column 'forse'") && message.contains("its inputs: force"), "{message}");
    let parameter = InputTable::from_columns(vec![0.0, 1.0], vec![("m", vec![1.0, 1.0])]).unwrap();
    let message = simulate(&fmu, &parameter, &SimulationOptions::default()).unwrap_err().to_string();
    assert!(message.contains("column 'm'") && message.contains("not an input") && message.contains("--param"), "{message}");
    let short = InputTable::from_columns(vec![0.0, 1.0], vec![("force", vec![0.0, 1.0])]).unwrap();
    let message = simulate(&fmu, &short, &SimulationOptions { stop: Some(5.0), ..Default::default() }).unwrap_err().to_string();
    assert!(message.contains("covers 0 s to 1 s"), "{message}");
}
