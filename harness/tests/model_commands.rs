//! The model commands as a user runs them: `matrices`, `modes`, `equations`, `static`.

use std::path::PathBuf;
use std::process::Command;

fn vessel(name: &str) -> PathBuf {
    [env!("CARGO_MANIFEST_DIR"), "..", "vessels", name].iter().collect()
}

fn hangoff(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_hangoff")).args(args).output().expect("run hangoff");
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

#[test]
fn matrices_prints_the_json_contract_for_both_vessels() {
    for (name, set, n_dof, load_cells) in [
        ("audacia.toml", "base", 45, vec!["load_cell_1", "load_cell_2", "load_cell_3", "load_cell_4"]),
        ("audacia.toml", "adjusted_modal", 45, vec!["load_cell_1", "load_cell_2", "load_cell_3", "load_cell_4"]),
        ("coastal_lay.toml", "nominal", 15, vec!["load_cell_port", "load_cell_starboard"]),
    ] {
        let path = vessel(name);
        let (ok, out, err) = hangoff(&["matrices", path.to_str().unwrap(), "--set", set]);
        assert!(ok, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).expect("valid JSON");
        let dofs = v["dofs"].as_array().unwrap();
        assert_eq!(dofs.len(), n_dof);
        assert_eq!(dofs[0], "phi");
        assert_eq!(
            v["inputs"],
            serde_json::json!(["surge", "heave", "pitch", "surge_vel", "heave_vel", "pitch_vel", "surge_acc", "heave_acc", "pitch_acc"])
        );
        for key in ["M", "D", "K"] {
            let m = v[key].as_array().unwrap();
            assert_eq!(m.len(), n_dof, "{key} rows");
            assert!(m.iter().all(|r| r.as_array().unwrap().len() == n_dof), "{key} columns");
            for i in 0..n_dof {
                for j in 0..n_dof {
                    let (a, b) = (m[i][j].as_f64().unwrap(), m[j][i].as_f64().unwrap());
                    assert!((a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-30), "{key} symmetric at {i},{j}");
                }
            }
        }
        assert_eq!(v["f_gravity"].as_array().unwrap().len(), n_dof);
        let b = v["B"].as_array().unwrap();
        assert_eq!(b.len(), n_dof);
        assert!(b.iter().all(|r| r.as_array().unwrap().len() == 9));
        let outputs = v["outputs"].as_object().unwrap();
        for lc in load_cells.iter().chain(std::iter::once(&"total_force")) {
            let o = &outputs[*lc];
            assert_eq!(o["q"].as_array().unwrap().len(), n_dof, "{lc}.q");
            assert_eq!(o["qd"].as_array().unwrap().len(), n_dof, "{lc}.qd");
            assert_eq!(o["u"].as_array().unwrap().len(), 9, "{lc}.u");
        }
        assert_eq!(outputs.len(), load_cells.len() + 1);
    }
}

#[test]
fn modes_prints_the_calibrated_frequencies() {
    let path = vessel("audacia.toml");
    let first = |set: &str| {
        let (ok, out, err) = hangoff(&["modes", path.to_str().unwrap(), "--set", set, "--json"]);
        assert!(ok, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        let f: Vec<f64> = v.as_array().unwrap().iter().map(|m| m["frequency_hz"].as_f64().unwrap()).collect();
        assert_eq!(v[0]["dominant_dof"], "phi", "the first mode is the stinger's");
        f
    };
    let base = first("base");
    let adjusted = first("adjusted");
    assert_eq!(base.len(), 45);
    // The stinger mode by hand (docs/audacia.md), from vessels/audacia.toml's values: with
    // the sheaves free, cable n is a spring 100 / (1/K3_n + 10/K2 + 1/K1) on its ten parts
    // at the lever c = 24.7816 m (the hinge A's distance from the line B-C), and gravity
    // adds -g sum m r_z; the inertia about A is the three rods' m (d^2 + L^2/12) and the
    // masses at B (lower block, rope, 20 bottom sheaves) m r_B^2: 3.0604e9 kg m^2.
    let (c, inertia, gravity) = (24.7816_f64, 3.060_377e9, 6.98991e7);
    let f_hand = |k1: f64, k2: f64, k3: [f64; 4]| {
        let k_c: f64 = k3.iter().map(|k| 100.0 / (1.0 / k + 10.0 / k2 + 1.0 / k1)).sum();
        ((k_c * c * c + gravity) / inertia).sqrt() / (2.0 * std::f64::consts::PI)
    };
    let hand_base = f_hand(1.21e6, 5.9e5, [1.53e5, 1.84e5, 1.61e5, 1.94e5]);
    let hand_adjusted = f_hand(3.52e7, 1.71e7, [4.44e6, 5.34e6, 4.68e6, 5.64e6]);
    // The model's frequencies lie 0.5 % below the hand figures, for both sets by the same
    // factor, as an inertia the hand figures leave out would put them (the sheaves' spin,
    // geared up by the rope, is one): so the ratio is the stiffness sets' to 1e-3.
    for (f, hand) in [(base[0], hand_base), (adjusted[0], hand_adjusted)] {
        assert!(f < hand && hand - f < 0.01 * hand, "first mode {f} Hz, by hand {hand} Hz");
    }
    let ratio = adjusted[0] / base[0];
    assert!((ratio - hand_adjusted / hand_base).abs() < 1e-3 * ratio, "{ratio} vs {}", hand_adjusted / hand_base);
    // And below the bound that holds for any geometry with the static force F = 1.892e7 N
    // and the stinger's masses (sections, lower block, rope, 20 bottom sheaves: 1.04614e6
    // kg): sqrt(k_c (g/F)^2 sum m) / 2 pi = 0.348 Hz for base.
    let k_c_base: f64 = [1.53e5, 1.84e5, 1.61e5, 1.94e5].iter().map(|k| 100.0 / (1.0 / k + 10.0 / 5.9e5 + 1.0 / 1.21e6)).sum();
    let bound = (k_c_base * (9.81 / 1.892e7_f64).powi(2) * 1.04614e6).sqrt() / (2.0 * std::f64::consts::PI);
    assert!(base[0] < bound && (bound - 0.348).abs() < 1e-3, "{} vs the bound {bound}", base[0]);
    // Modes 2-5 at the thesis's 1.15-1.20 Hz (docs/audacia.md).
    for f in &base[1..5] {
        assert!((1.15 - 5e-4..=1.20 + 5e-4).contains(f), "mode at {f} Hz");
    }
    // The table form prints the same first frequency.
    let (ok, out, _) = hangoff(&["modes", path.to_str().unwrap(), "--set", "base"]);
    assert!(ok && out.contains(&format!("{:.4}", base[0])), "{out}");
    // How each mode oscillates: with modal damping (classical) the damped system's
    // |lambda| is the undamped frequency, and it oscillates at f sqrt(1 - zeta^2) with the
    // file's zeta_1 = 0.12; `base`'s viscous stinger mode is overdamped and oscillates not at all.
    let json = |set: &str| -> serde_json::Value {
        let (ok, out, err) = hangoff(&["modes", path.to_str().unwrap(), "--set", set, "--json"]);
        assert!(ok, "{err}");
        serde_json::from_str(&out).unwrap()
    };
    let modal = json("adjusted_modal");
    let (f, fd) = (modal[0]["frequency_hz"].as_f64().unwrap(), modal[0]["damped_frequency_hz"].as_f64().unwrap());
    assert!((fd - f).abs() < 1e-9 * f, "{fd} vs {f}");
    let osc = modal[0]["oscillation_frequency_hz"].as_f64().unwrap();
    assert!((osc - f * (1.0f64 - 0.12 * 0.12).sqrt()).abs() < 1e-9 * f, "{osc} vs {f} sqrt(1 - 0.12^2)");
    let viscous = json("base");
    assert!(viscous[0]["damping_ratio"].as_f64().unwrap() > 1.0 && viscous[0]["oscillation_frequency_hz"].is_null(), "{}", viscous[0]);
    assert!(out.contains("oscillates Hz") && out.lines().nth(1).unwrap().contains("overdamped"), "{out}");
}

#[test]
fn static_and_equations_run() {
    let path = vessel("audacia.toml");
    let (ok, out, err) = hangoff(&["static", path.to_str().unwrap(), "--set", "base", "--json"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let total = v["total_force"].as_f64().unwrap();
    assert!((total - 1.891e7).abs() / 1.891e7 < 0.002, "static hang-off force {total}");
    let lc: f64 = (1..=4).map(|i| v[format!("load_cell_{i}")].as_f64().unwrap()).sum();
    assert!((total - 10.0 * lc).abs() < 1e-6 * total, "total is 10 x the load cells");
    let (ok, out, err) = hangoff(&["equations", path.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert_eq!(out.lines().filter(|l| l.trim_start().starts_with("[alpha_")).count(), 44);
}

#[test]
fn a_bad_reeving_file_fails_with_its_name() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("typo.toml");
    let text = std::fs::read_to_string(vessel("audacia.toml")).unwrap().replace("radius = 0.77", "radius = -0.77");
    std::fs::write(&bad, text).unwrap();
    let (ok, out, err) = hangoff(&["matrices", bad.to_str().unwrap()]);
    assert!(!ok);
    assert!(out.is_empty(), "no partial output: {out}");
    assert!(err.contains("typo.toml") && err.contains("sheave_blocks[0].radius") && err.contains("must be positive"), "{err}");
    let (ok, _, err) = hangoff(&["modes", vessel("audacia.toml").to_str().unwrap(), "--set", "nonsense"]);
    assert!(!ok && err.contains("no parameter set named 'nonsense'"), "{err}");
}

/// Standard output that cannot be written (a full disk) is an error of the run, with exit
/// code 1 and one line on stderr, not a panic (exit code 101 and a backtrace hint).
#[test]
fn an_unwritable_standard_output_is_an_error_not_a_panic() {
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full").expect("/dev/full");
    let path = vessel("audacia.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_hangoff")).args(["static", path.to_str().unwrap()]).stdout(full).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(err.trim(), "error: cannot write to standard output: No space left on device (os error 28)");
}

/// A reeving whose equilibrium has a rope pushing, or a rotation far from the reference
/// geometry, is a wrong file: `static` says so instead of printing the numbers.
#[test]
fn static_refuses_an_equilibrium_the_linear_model_cannot_describe() {
    let dir = tempfile::tempdir().unwrap();
    let paper = std::fs::read_to_string(vessel("examples/paper.toml")).unwrap();
    // The top sheaves below the stinger: the cable pushes.
    assert!(paper.contains("C = [-60.0, 15.0]"));
    let below = dir.path().join("below.toml");
    std::fs::write(&below, paper.replace("C = [-60.0, 15.0]", "C = [-60.0, -15.0]")).unwrap();
    let (ok, out, err) = hangoff(&["static", below.to_str().unwrap()]);
    assert!(!ok && out.is_empty(), "{out}");
    assert!(err.contains("below.toml: at the static equilibrium a rope segment would push with") && err.contains("which a rope cannot"), "{err}");
    assert!(err.contains("check the points (the cables must hold the stinger up)") && !err.contains("water"), "a dry stinger's pushing rope is the points': {err}");
    // A stiffness so small that the stinger would turn by radians.
    assert!(paper.contains("k1 = { value = 3.0e6"));
    let soft = dir.path().join("soft.toml");
    std::fs::write(&soft, paper.replace("k1 = { value = 3.0e6", "k1 = { value = 1e-3").replace("k2 = { value = 1.0e6", "k2 = { value = 1e-3").replace("k3 = { value = 2.0e6", "k3 = { value = 1e-3")).unwrap();
    let (ok, _, err) = hangoff(&["static", soft.to_str().unwrap()]);
    assert!(!ok && err.contains("soft.toml: the static rotation phi =") && err.contains("is far outside the few degrees"), "{err}");
    // A tip whose buoyancy outweighs the stinger (5 m3 at 20 m from the hinge: a moment
    // of 1.0e6 N m against gravity's 2.0e5): the rope would push, and the water is named
    // as the cause, not the points alone.
    let floating = dir.path().join("floating.toml");
    let text = paper.replace("name = \"tip\"\nmass = \"m2\"\nat = \"P2\"", "name = \"tip\"\nmass = \"m2\"\nat = \"P2\"\ndisplaced_volume = 5.0") + "\n[buoyancy]\nwater_level = 4.0\n";
    assert!(text.contains("displaced_volume = 5.0"));
    std::fs::write(&floating, text).unwrap();
    let (ok, _, err) = hangoff(&["static", floating.to_str().unwrap()]);
    assert!(!ok && err.contains("floating.toml: at the static equilibrium a rope segment would push with"), "{err}");
    assert!(err.contains("with water_level = 4 m and water_density = 1025 kg/m3 its buoyancy lifts it off them (check the displaced volumes, the water level and the density, then the points)"), "{err}");
    // The bundled vessels are fine.
    for v in ["audacia.toml", "coastal_lay.toml", "examples/paper.toml"] {
        let (ok, _, err) = hangoff(&["static", vessel(v).to_str().unwrap()]);
        assert!(ok, "{v}: {err}");
    }
}

/// `static` says what the static buoyancy amounts to: the paper reeving's tip (at
/// P2 = (-70, 3), 20 m aft of the hinge A = (-50, ..)) displacing 0.2 m3 below a water level
/// of 4 m carries rho g V = 1025 x 9.81 x 0.2 = 2011.05 N upward, a moment about A of
/// -rho g V (-20) = +40 221 N m on phi (by hand, as in tests/rigid_links_moment_balance.rs).
/// With the water below the tip it adds nothing and says so; without displaced volumes there
/// is nothing to say.
#[test]
fn static_reports_the_static_buoyancy() {
    let dir = tempfile::tempdir().unwrap();
    let paper = std::fs::read_to_string(vessel("examples/paper.toml")).unwrap();
    let tip = "name = \"tip\"\nmass = \"m2\"\nat = \"P2\"";
    assert!(paper.contains(tip));
    let with_water = |level: f64| paper.replace(tip, &format!("{tip}\ndisplaced_volume = 0.2")) + &format!("\n[buoyancy]\nwater_level = {level}\nwater_density = 1025.0\n");
    let wet = dir.path().join("wet.toml");
    std::fs::write(&wet, with_water(4.0)).unwrap();
    let (ok, out, err) = hangoff(&["static", wet.to_str().unwrap(), "--json"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let b = &v["buoyancy"];
    assert_eq!((b["water_level_m"].as_f64(), b["water_density_kg_m3"].as_f64()), (Some(4.0), Some(1025.0)), "{b}");
    assert_eq!(b["submerged_parts"], serde_json::json!(["tip"]));
    let close = |x: &serde_json::Value, want: f64| (x.as_f64().unwrap() - want).abs() <= 1e-9 * want.abs();
    assert!(close(&b["submerged_volume_m3"], 0.2) && close(&b["force_n"], 1025.0 * 9.81 * 0.2) && close(&b["moment_nm"], 1025.0 * 9.81 * 0.2 * 20.0), "{b}");
    let (ok, out, err) = hangoff(&["static", wet.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(out.contains("Static buoyancy: water level z = 4 m (ship frame), density 1025 kg/m^3; submerged: tip (0.2000 m^3), an upward 2.01 kN, 40.22 kN m"), "{out}");
    let dry = dir.path().join("dry.toml");
    std::fs::write(&dry, with_water(-10.0)).unwrap();
    let (ok, out, err) = hangoff(&["static", dry.to_str().unwrap()]);
    assert!(ok && out.contains("water level z = -10 m") && out.contains("every displacing part of the stinger is above it"), "{out}{err}");
    let (ok, out, err) = hangoff(&["static", vessel("examples/paper.toml").to_str().unwrap(), "--json"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["buoyancy"], serde_json::Value::Null, "no displaced volumes: no buoyancy");
}
