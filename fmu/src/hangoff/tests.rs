use super::*;
use crate::Fmu;

fn var(name: &str) -> usize {
    Fmu::variables()
        .iter()
        .position(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}"))
}

/// A running model at the static equilibrium for some ship position.
fn running(integrator: i32) -> Fmu {
    let mut m = Fmu::new();
    let modal = crate::generated::DAMPING_MODELS
        .iter()
        .position(|d| *d == "modal")
        .expect("a modal damping model") as i32;
    m.set_integer(var("damping_model"), modal);
    m.set_integer(var("integrator"), integrator);
    m.enter_initialization(&Experiment::default()).unwrap();
    m.set_real(var("heave"), 0.3);
    m.exit_initialization().unwrap();
    m
}

fn drive(m: &mut Fmu, k: usize) {
    let t = k as f64;
    m.set_real(var("heave"), 0.8 * (0.6 * t).sin());
    m.set_real(var("pitch"), 0.01 * (0.45 * t).cos());
    m.set_input_derivative(var("heave"), 1, 0.48 * (0.6 * t).cos());
    m.do_step(t, 1.0).unwrap();
}

/// Step `a` and `b` with the inputs of step `k` and check that outputs `outs` are the same
/// bits in both.
fn step_both_alike(a: &mut Fmu, b: &mut Fmu, k: usize, outs: &[usize]) {
    drive(a, k);
    drive(b, k);
    a.update_outputs().unwrap();
    b.update_outputs().unwrap();
    for &i in outs {
        assert_eq!(a.get_real(i).to_bits(), b.get_real(i).to_bits(), "step {k} var {i}");
    }
}

fn outputs() -> Vec<usize> {
    Fmu::variables()
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == crate::descriptors::Causality::Output && v.var_type == crate::descriptors::VarType::Real)
        .map(|(i, _)| i)
        .collect()
}

/// Reading some outputs, all, or none at a step gives the same bits for every output
/// read as an eager evaluation of all of them.
#[test]
fn lazy_outputs_are_the_eager_ones() {
    let outs = outputs();
    let min = var("min_tension");
    for integrator in [1, 2] {
        let mut eager = running(integrator);
        let mut lazy = running(integrator);
        for k in 0..60 {
            drive(&mut eager, k);
            drive(&mut lazy, k);
            eager.update_outputs().unwrap();
            let all: Vec<u64> = outs.iter().map(|&i| eager.get_real(i).to_bits()).collect();
            // Lazy: forces only, then min_tension alone, then all; or nothing.
            let pick: Vec<usize> = match k % 4 {
                0 => outs.iter().copied().filter(|&i| i != min).collect(),
                1 => vec![min],
                2 => outs.clone(),
                _ => continue,
            };
            for round in [&pick[..], &[min][..], &outs[..]] {
                for &i in round {
                    lazy.request_output(i);
                }
                lazy.update_outputs().unwrap();
                for &i in round {
                    let j = outs.iter().position(|&o| o == i).unwrap();
                    assert_eq!(lazy.get_real(i).to_bits(), all[j], "step {k} var {i}");
                }
            }
        }
    }
}

/// The bearing friction constants and the still water are Real parameters with the
/// reeving file's (here: the defaults') start values, in the table and in
/// modelDescription.xml.
#[test]
fn friction_and_buoyancy_constants_are_fmu_parameters() {
    use crate::descriptors::{Causality, VarType};
    for name in ["friction_coefficient", "bore_diameter", "water_level", "water_density"] {
        let v = &Fmu::variables()[var(name)];
        assert_eq!((v.causality, v.var_type), (Causality::Parameter, VarType::Real), "{name}");
        let p = crate::generated::PARAMETERS.iter().find(|p| p.name == name).unwrap();
        assert_eq!(v.start, Some(p.start), "{name}");
        assert!(!v.description.is_empty() && !v.unit.is_empty(), "{name}");
        let decl = format!("<ScalarVariable name=\"{name}\" valueReference=\"{}\" causality=\"parameter\"", v.vr);
        let at = crate::MODEL_DESCRIPTION.find(&decl).unwrap_or_else(|| panic!("{decl}"));
        let rest = &crate::MODEL_DESCRIPTION[at..];
        let real = &rest[rest.find("<Real").unwrap()..];
        assert!(real.starts_with(&format!("<Real start=\"{:?}\" unit=\"{}\"", p.start, v.unit)), "{name}: {}", &real[..60]);
    }
    // audacia.toml has no [friction] or [buoyancy]: the documented defaults, and a
    // water level well below the stinger (which hangs from its hinge downwards).
    let start = |n: &str| Fmu::variables()[var(n)].start.unwrap();
    assert_eq!(start("friction_coefficient"), hangoff_linear::DEFAULT_FRICTION_COEFFICIENT);
    assert_eq!(start("bore_diameter"), hangoff_linear::DEFAULT_BORE_DIAMETER);
    assert_eq!(start("water_density"), hangoff_linear::DEFAULT_WATER_DENSITY);
    assert!(start("water_level") <= crate::generated::HINGE[1] - 10.0);
}

/// Negative friction constants or density and a water level at or above the hinge
/// are refused at fmi2ExitInitializationMode, naming the parameter; the instance
/// stays in initialisation mode and takes a good value.
#[test]
fn bad_friction_and_buoyancy_values_are_refused_at_exit_initialization() {
    let hinge_z = crate::generated::HINGE[1];
    // The value with its unit, except a dimensionless one's "1".
    for (name, value, says) in [
        ("friction_coefficient", -0.0011, "parameter friction_coefficient = -0.0011: must not be negative".to_string()),
        ("bore_diameter", -0.25, "parameter bore_diameter = -0.25 m: must not be negative".into()),
        ("water_density", -1025.0, "parameter water_density = -1025 kg/m3: must not be negative".into()),
        ("water_level", hinge_z, format!("parameter water_level = {hinge_z} m: must lie below the stinger's hinge A")),
        ("water_level", hinge_z + 20.0, format!("parameter water_level = {} m: must lie below the stinger's hinge A", hinge_z + 20.0)),
    ] {
        let mut m = Fmu::new();
        m.enter_initialization(&Experiment::default()).unwrap();
        m.set_real(var(name), value);
        let e = m.exit_initialization().unwrap_err();
        assert!(e.message.starts_with("invalid parameter values: parameter ") && e.message.contains(&says), "{name} = {value}: {}", e.message);
        let good = Fmu::variables()[var(name)].start.unwrap();
        m.set_real(var(name), good);
        m.exit_initialization().unwrap();
    }
}

/// Parameters whose static equilibrium is no state of the system are refused at
/// fmi2ExitInitializationMode, saying why: here a stinger turned far from the reference
/// geometry (g a hundred times the earth's on Audacia's ropes: phi about 100 times
/// 2.6 degrees). The instance stays in initialisation mode and takes a good value.
#[test]
fn an_equilibrium_the_linear_model_cannot_describe_is_refused_at_exit_initialization() {
    let mut m = Fmu::new();
    m.enter_initialization(&Experiment::default()).unwrap();
    m.set_real(var("g"), 981.0);
    let e = m.exit_initialization().unwrap_err();
    assert!(
        e.message.starts_with("no hanging equilibrium for these parameters and inputs: the static rotation phi = ")
            && e.message.contains("is far outside the few degrees about the reference geometry"),
        "{}",
        e.message
    );
    m.set_real(var("g"), 9.81);
    m.exit_initialization().unwrap();
}

/// Parameter values that pass their kind's check but whose ratios overflow (a sheave of
/// 1e-300 kg against a stinger of 1e5) give a step error, not a step that never returns
/// (the direct integrator's balancing looped on an infinite row).
#[test]
fn a_model_whose_numbers_overflow_fails_its_step_instead_of_hanging() {
    for integrator in [0, 1] {
        let mut m = Fmu::new();
        m.set_integer(var("integrator"), integrator);
        m.enter_initialization(&Experiment::default()).unwrap();
        m.set_real(var("m_sheave"), 1e-300);
        let outcome = m.exit_initialization().and_then(|_| m.do_step(0.0, 1.0));
        let e = outcome.expect_err("an overflowing model cannot step");
        // An error, not a discard: no shorter step is finite (the sheave modes are at some
        // 1e150 rad/s), and the message says what failed in which step.
        assert_eq!(e.status, crate::fmi2::Status::Error, "integrator {integrator}: {}", e.message);
        assert!(e.message.contains("the matrix exponential for h = 1 s is not finite"), "integrator {integrator}: {}", e.message);
    }
}

/// The running model carries the values set for the constants; Audacia's stinger
/// displaces no water, so no water level changes its static state.
#[test]
fn set_constants_reach_the_linear_model_and_audacias_statics_ignore_the_water() {
    let start = |level: f64| {
        let mut m = Fmu::new();
        m.enter_initialization(&Experiment::default()).unwrap();
        m.set_real(var("friction_coefficient"), 0.004);
        m.set_real(var("bore_diameter"), 0.3);
        m.set_real(var("water_level"), level);
        m.set_real(var("water_density"), 1000.0);
        m.exit_initialization().unwrap();
        m
    };
    let hinge_z = crate::generated::HINGE[1];
    let dry = start(-1000.0);
    let lm = dry.linear_model().unwrap();
    assert_eq!((lm.friction_coefficient, lm.bore_diameter, lm.water_level, lm.water_density), (0.004, 0.3, -1000.0, 1000.0));
    assert!(lm.buoyancy.is_empty());
    assert_eq!(lm.sheave_contacts.len(), lm.n_dof() - 1);
    assert_eq!(lm.segment_stiffness.len(), lm.segments.len());
    let wet = start(hinge_z - 0.5);
    let (q0, _) = dry.state().unwrap();
    let (q1, _) = wet.state().unwrap();
    assert_eq!(q0, q1);
    assert_eq!(wet.linear_model().unwrap().gravity_force, lm.gravity_force);
}

fn started(bools: &[(&str, bool)], reals: &[(&str, f64)]) -> Fmu {
    let mut m = Fmu::new();
    let modal = crate::generated::DAMPING_MODELS.iter().position(|d| *d == "modal").unwrap() as i32;
    m.set_integer(var("damping_model"), modal);
    m.set_integer(var("integrator"), 2);
    for &(n, v) in bools {
        m.check_boolean(var(n), v).unwrap();
        m.set_boolean(var(n), v);
    }
    for &(n, v) in reals {
        m.check_real(var(n), v).unwrap();
        m.set_real(var(n), v);
    }
    m.enter_initialization(&Experiment::default()).unwrap();
    m.set_real(var("heave"), 0.3);
    m.exit_initialization().unwrap();
    m
}

/// With slack and friction off the tolerances change nothing: the same bits as the
/// default instance, and no slack reported.
#[test]
fn with_options_off_the_tolerances_change_nothing() {
    let outs = outputs();
    let mut a = running(2);
    let mut b = started(&[("slack", false), ("friction", false)], &[("event_tolerance", 1e-3), ("peak_tolerance", 5.0)]);
    assert!(b.slack_segments().is_none());
    for k in 0..40 {
        step_both_alike(&mut a, &mut b, k, &outs);
        assert_eq!((b.get_integer(var("slack_segments")), b.get_boolean(var("any_slack"))), (0, false));
    }
}

/// Audacia with slack on at rest: the switching model starts from the same static
/// state with every segment taut, and its outputs (each load cell mapped to its
/// segment, total_force to the parts sum) are the linear ones.
#[test]
fn slack_on_at_rest_gives_the_linear_outputs() {
    let outs = outputs();
    let mut lin = running(2);
    let mut hy = started(&[("slack", true)], &[]);
    assert!(hy.slack_segments().is_some_and(|s| s.iter().all(|&x| !x)));
    for k in 0..3 {
        lin.update_outputs().unwrap();
        hy.update_outputs().unwrap();
        for &i in &outs {
            let (x, y) = (lin.get_real(i), hy.get_real(i));
            assert!((x - y).abs() <= 1e-9 * x.abs().max(1.0), "step {k} {}: linear {x}, switching {y}", Fmu::variables()[i].name);
        }
        assert!(!hy.get_boolean(var("any_slack")));
        lin.do_step(k as f64, 1.0).unwrap();
        hy.do_step(k as f64, 1.0).unwrap();
        assert!(hy.last_events().unwrap().is_empty());
    }
}

/// A step far too long to walk (1e9 s, some 1e9 half-periods of the stinger) is
/// discarded with its reason and leaves the switching model where it was, so that a
/// shorter step from the same point runs and gives what a fresh instance gives; it used
/// to list every half-period in memory and abort the host for lack of it.
#[test]
fn a_step_too_long_to_walk_is_discarded_and_undone() {
    for options in [[("slack", true), ("friction", false)], [("slack", true), ("friction", true)]] {
        let mut m = started(&options, &[]);
        m.set_real(var("heave_acc"), -3.0);
        let before = m.switching_state();
        let e = m.do_step(0.0, 1e9).unwrap_err();
        assert_eq!(e.status, crate::fmi2::Status::Discard, "{}", e.message);
        assert!(e.message.contains("step of 1000000000 s") && e.message.contains("take shorter steps"), "{}", e.message);
        assert_eq!(m.switching_state(), before, "the state is the one before the step");
        m.do_step(0.0, 1.0).unwrap();
        let mut fresh = started(&options, &[]);
        fresh.set_real(var("heave_acc"), -3.0);
        fresh.do_step(0.0, 1.0).unwrap();
        m.update_outputs().unwrap();
        fresh.update_outputs().unwrap();
        for i in outputs() {
            assert_eq!(m.get_real(i).to_bits(), fresh.get_real(i).to_bits(), "{}", Fmu::variables()[i].name);
        }
    }
}

/// An undamped stinger ringing with friction on switches bearings at every swing, over
/// a hundred times a second: a step of 1000 s holds more than the 10 000 switches a
/// step may have, spread over it. That is a discard ("take shorter steps", the state
/// undone), not chattering (it was an error, and the instance lost); the same 100 s in
/// steps of 10 s and of 1 s run, to the same tensions (to the switches' time tolerance).
#[test]
fn a_step_with_too_many_switches_spread_over_it_is_discarded_not_called_chattering() {
    let start = || {
        let mut m = Fmu::new();
        let none = crate::generated::DAMPING_MODELS.iter().position(|d| *d == "none").expect("a model without damping") as i32;
        m.set_integer(var("damping_model"), none);
        for name in ["slack", "friction"] {
            m.check_boolean(var(name), true).unwrap();
            m.set_boolean(var(name), true);
        }
        m.enter_initialization(&Experiment::default()).unwrap();
        m.exit_initialization().unwrap();
        m.set_real(var("heave_acc"), -3.0);
        m
    };
    let mut m = start();
    let before = m.switching_state();
    let e = m.do_step(0.0, 1000.0).unwrap_err();
    assert_eq!(e.status, crate::fmi2::Status::Discard, "{}", e.message);
    assert!(e.message.contains("the step is too long: more than 10000 switches in one step of 1000 s, the last 1000 spread over") && e.message.contains("take shorter steps"), "{}", e.message);
    assert!(!e.message.contains("chattering, or"), "{}", e.message);
    assert_eq!(m.switching_state(), before, "the state is the one before the step");
    let (mut coarse, mut fine) = (start(), start());
    for k in 0..10 {
        coarse.do_step(10.0 * k as f64, 10.0).unwrap();
    }
    for k in 0..100 {
        fine.do_step(k as f64, 1.0).unwrap();
    }
    coarse.update_outputs().unwrap();
    fine.update_outputs().unwrap();
    let cell = var("load_cell_1");
    let (a, b) = (coarse.get_real(cell), fine.get_real(cell));
    assert!((a - b).abs() <= 1.0, "load_cell_1 after 100 s: {a} N in 10 s steps, {b} N in 1 s steps");
}

/// A linear step of 1e300 s: the modal integrator takes it exactly (every mode has
/// settled: the static equilibrium for the held inputs, as after 1e5 s); the direct
/// one's matrix exponential overflows, an error naming h in exponent form (it echoed
/// 301 digits).
#[test]
fn a_linear_step_of_1e300_s_settles_or_names_its_length() {
    let mut settled = running(2);
    settled.set_real(var("heave_acc"), -3.0);
    settled.do_step(0.0, 1e300).unwrap();
    let mut reference = running(2);
    reference.set_real(var("heave_acc"), -3.0);
    reference.do_step(0.0, 1e5).unwrap();
    settled.update_outputs().unwrap();
    reference.update_outputs().unwrap();
    for i in outputs() {
        let (x, y) = (settled.get_real(i), reference.get_real(i));
        assert!((x - y).abs() <= 1e-9 * y.abs().max(1.0), "{}: {x} after 1e300 s, {y} after 1e5 s", Fmu::variables()[i].name);
    }
    let mut direct = running(1);
    let e = direct.do_step(0.0, 1e300).unwrap_err();
    assert_eq!(e.status, crate::fmi2::Status::Error, "{}", e.message);
    assert!(e.message.contains("the matrix exponential for h = 1e300 s is not finite"), "{}", e.message);
}

/// A snapshot whose model phase does not go with its propagator state (a running
/// model's, relabelled as not yet initialised) is refused, and leaves the model as it
/// was: it used to restore and then panic, or step with numerics for other values.
#[test]
fn a_snapshot_whose_phase_contradicts_its_contents_is_refused() {
    let a = running(2);
    let mut snap = a.snapshot();
    for phase in [0u8, 1] {
        snap[1] = phase;
        let mut b = running(2);
        let before = b.snapshot();
        let e = b.restore(&snap).unwrap_err();
        assert!(e.contains("does not go with a propagator state"), "{e}");
        assert_eq!(b.snapshot(), before, "nothing changed");
    }
}

/// Snapshots of versions 1 (before the switching options), 2 (before `sheave_inertia`)
/// and 3 (before chords) are refused with a message.
#[test]
fn snapshots_of_previous_versions_are_refused() {
    let a = running(2);
    for old in [1, 2, 3] {
        let mut snap = a.snapshot();
        snap[0] = old;
        let e = Fmu::new().restore(&snap).unwrap_err();
        assert!(e.contains(&format!("model state version {old} is not 4")), "{e}");
    }
}

/// The Boolean switches are saved as i32 0/1 after damping_model and integrator
/// (slack, friction, sheave_inertia, friction_chord), round-trip with the state of the
/// sheave model in use, and a saved flag other than 0 and 1 is refused naming the switch.
#[test]
fn snapshots_keep_the_switches_and_the_sheave_model() {
    for inertia in [false, true] {
        let a = started(&[("slack", true), ("sheave_inertia", inertia)], &[]);
        let snap = a.snapshot();
        // version, phase, the parameters (u32 count + f64s), damping_model, integrator.
        let at = 2 + 4 + 8 * crate::generated::PARAMETERS.len() + 4 + 4;
        assert_eq!(&snap[at..at + 16], &[1, 0, 0, 0, 0, 0, 0, 0, u8::from(inertia), 0, 0, 0, 0, 0, 0, 0], "slack, friction, sheave_inertia, friction_chord as i32");
        let mut b = Fmu::new();
        b.restore(&snap).unwrap();
        assert!(b.get_boolean(var("slack")) && !b.get_boolean(var("friction")));
        assert_eq!(b.get_boolean(var("sheave_inertia")), inertia);
        assert_eq!(b.switching_state(), a.switching_state(), "the switching model is back as it was");
        assert!(matches!(b.switching_state(), Some(SwitchingState::Full(..))) == inertia);
        let mut bad = snap.clone();
        bad[at + 4] = 2;
        let e = Fmu::new().restore(&bad).unwrap_err();
        assert!(e.contains("friction = 2 in the saved state: must be 0 (false) or 1 (true)"), "{e}");
        bad[at + 4] = 0;
        bad[at + 12] = 7;
        let e = Fmu::new().restore(&bad).unwrap_err();
        assert!(e.contains("friction_chord = 7 in the saved state"), "{e}");
    }
}

/// `friction_chord` with `sheave_inertia` is refused at fmi2ExitInitializationMode with
/// why (the full model follows friction exactly); the instance takes the quasi-static
/// sheaves after it.
#[test]
fn friction_chord_with_sheave_inertia_is_refused_at_exit_initialization() {
    let mut m = Fmu::new();
    for n in ["slack", "friction", "sheave_inertia", "friction_chord"] {
        m.set_boolean(var(n), true);
    }
    m.enter_initialization(&Experiment::default()).unwrap();
    let e = m.exit_initialization().unwrap_err();
    assert!(e.message.contains("the chord friction mode: it needs quasi-static sheaves"), "{}", e.message);
    m.set_boolean(var("sheave_inertia"), false);
    m.exit_initialization().unwrap();
}

/// `friction_chord` runs the chord friction mode: with slack and friction on, the drive's
/// record puts ropes on chords (the saved state says so; never in the exact mode), its
/// switches come at far fewer instants, and a state saved on a chord, restored into
/// another instance, continues bit for bit (with the switch saved along).
#[test]
fn friction_chord_runs_the_chord_mode_and_a_state_on_a_chord_continues_bit_for_bit() {
    let on_chord = |m: &Fmu| matches!(m.switching_state(), Some(SwitchingState::QuasiStatic(st)) if st.rope_chord.iter().any(Option::is_some));
    let run = |chord: bool| {
        let mut m = started(&[("slack", true), ("friction", true), ("friction_chord", chord)], &[]);
        let (mut instants, mut chorded, mut saved) = (0, false, None);
        for k in 0..120 {
            drive(&mut m, k);
            let ev = m.last_events().unwrap();
            instants += ev.windows(2).filter(|w| w[1].time != w[0].time).count() + usize::from(!ev.is_empty());
            chorded |= on_chord(&m);
            if saved.is_none() && on_chord(&m) {
                saved = Some((k + 1, m.snapshot()));
            }
        }
        (instants, chorded, saved)
    };
    let (exact, exact_chorded, _) = run(false);
    let (chord, chorded, saved) = run(true);
    eprintln!("switches at {exact} instants exact, {chord} in the chord mode");
    assert!(!exact_chorded && chorded, "chords in the chord mode only");
    assert!(chord * 2 < exact, "switches at {chord} instants on chords, {exact} exact");
    let (at, snap) = saved.expect("a state on a chord");
    let (mut a, mut b) = (Fmu::new(), Fmu::new());
    a.restore(&snap).unwrap();
    b.restore(&snap).unwrap();
    assert!(b.get_boolean(var("friction_chord")) && on_chord(&b));
    let outs = outputs();
    for k in at..at + 20 {
        step_both_alike(&mut a, &mut b, k, &outs);
    }
}

/// The checks of a saved state that need no numerics are made without restoring it
/// (fmi2DeSerializeFMUstate's): the quasi-static model's state with friction passes;
/// one whose model phase does not fit its machine state, cut short anywhere, or with a
/// byte more, is refused with where and why (the last two as the restore refuses them).
#[test]
fn a_saved_state_is_checked_without_restoring_it() {
    let mut a = started(&[("slack", true), ("friction", true)], &[]);
    for k in 0..3 {
        drive(&mut a, k);
    }
    let snap = a.snapshot();
    assert!(matches!(a.switching_state(), Some(SwitchingState::QuasiStatic(..))));
    let stepping = MachineState::StepComplete;
    Fmu::check_snapshot(&snap, stepping).unwrap();
    // A running model's state saved with a machine state before initialisation, and
    // one set up but not initialised saved as stepping, are none the FMU can be in.
    for (bytes, saved_in, said) in [
        (&snap, MachineState::Instantiated, "saved after initialisation but the machine state is Instantiated"),
        (&snap, MachineState::InitializationMode, "saved after initialisation but the machine state is InitializationMode"),
        (&Fmu::new().snapshot(), stepping, "saved before initialisation but the machine state is StepComplete"),
    ] {
        assert!(Fmu::check_snapshot(bytes, saved_in).unwrap_err().contains(said), "{saved_in:?}");
    }
    for cut in [1, 2, 20, snap.len() / 2, snap.len() - 8, snap.len() - 1] {
        let e = Fmu::check_snapshot(&snap[..cut], stepping).unwrap_err();
        assert!(e.contains("truncated"), "cut at {cut}: {e}");
        assert_eq!(Fmu::new().restore(&snap[..cut]).unwrap_err(), e, "restore gives the same reason");
    }
    let mut padded = snap.clone();
    padded.push(7);
    let e = Fmu::check_snapshot(&padded, stepping).unwrap_err();
    assert!(e.contains(&format!("1 unexpected byte at the end of the model state (it ends at byte {})", snap.len())), "{e}");
}

/// A saved state's tolerances are checked as fmi2SetReal checks them, and when both are
/// bad they are named in the library's and the command line's order
/// (`hybrid::check_tolerances`): a time tolerance that is not positive before a bad peak
/// tolerance, one merely out of bounds after it.
#[test]
fn a_saved_states_bad_tolerances_are_named_in_the_librarys_order() {
    let snap = started(&[("slack", true)], &[]).snapshot();
    // version, phase, parameters, damping_model, integrator, four switches, the
    // tolerances' count, then event_tolerance and peak_tolerance.
    let at = 2 + 4 + 8 * crate::generated::PARAMETERS.len() + 4 + 4 + 16 + 4;
    assert_eq!(&snap[at - 4..at], &2u32.to_le_bytes(), "two tolerances");
    let with = |event: f64, peak: f64| {
        let mut s = snap.clone();
        s[at..at + 8].copy_from_slice(&event.to_le_bytes());
        s[at + 8..at + 16].copy_from_slice(&peak.to_le_bytes());
        Fmu::new().restore(&s).unwrap_err()
    };
    let cases = [
        (1.0, -1.0, "peak_tolerance = -1: must be positive and finite"),
        (-1.0, -1.0, "event_tolerance = -1: must be positive and finite"),
        (1.0, 100.0, "event_tolerance = 1: must be at most 0.01 s"),
        (1e-6, f64::NAN, "peak_tolerance = NaN: must be positive and finite"),
    ];
    for (event, peak, said) in cases {
        let e = with(event, peak);
        assert!(e.contains(said), "event {event}, peak {peak}: {e}");
    }
}

/// A restored snapshot gives the same outputs, whichever were read before it was taken.
#[test]
fn snapshots_continue_bit_for_bit_with_lazy_outputs() {
    let outs = outputs();
    let mut a = running(2);
    for k in 0..10 {
        drive(&mut a, k);
    }
    a.request_output(var("load_cell_1"));
    a.update_outputs().unwrap();
    let snap = a.snapshot();
    let mut b = Fmu::new();
    b.restore(&snap).unwrap();
    for k in 10..30 {
        step_both_alike(&mut a, &mut b, k, &outs);
    }
}

/// A start far from the reference geometry because of the inputs (a pitch of 5 given in
/// degrees where radians are meant) is refused naming the inputs, not only the parameters.
#[test]
fn a_start_far_off_the_reference_geometry_names_the_start_inputs() {
    let mut m = Fmu::new();
    m.enter_initialization(&Experiment::default()).unwrap();
    m.set_real(var("pitch"), 5.0);
    let e = m.exit_initialization().expect_err("a 286 degree stinger is no state of the linear model");
    assert!(e.message.contains("far outside the few degrees") && e.message.contains("and the inputs at the start time (pitch 5 rad, surge_acc 0 m/s2, heave_acc 0 m/s2, pitch_acc 0 rad/s2)"), "{}", e.message);
}

/// With friction and sheave inertia a long step's switch search can halve its way down to
/// the time tolerance over the whole step (fast sheave modes near a switching level): a
/// 200 s step held the call for minutes. Its work is bounded: the step is a discard that
/// says to take shorter steps, the instance is where it was, and a shorter step goes on.
#[test]
fn a_step_whose_switch_search_would_not_end_is_discarded_not_hung() {
    let mut m = Fmu::new();
    m.set_boolean(var("friction"), true);
    m.set_boolean(var("sheave_inertia"), true);
    m.enter_initialization(&Experiment::default()).unwrap();
    m.exit_initialization().unwrap();
    m.set_real(var("heave_acc"), -0.16);
    let before = m.state().unwrap();
    let e = m.do_step(0.0, 200.0).expect_err("a search past its work bound is refused");
    assert_eq!(e.status, crate::fmi2::Status::Discard, "{}", e.message);
    assert!(e.message.contains("ran out of their bound of work") && e.message.contains("take shorter steps"), "{}", e.message);
    assert_eq!(m.state().unwrap(), before, "the instance is put back where the step started");
    m.do_step(0.0, 0.5).expect("a shorter step from the same state");
}

/// An input whose line overflows by the end of the step is a discard before anything
/// moves: the instance keeps its inputs and state, and a state saved afterwards restores.
#[test]
fn an_input_that_would_overflow_by_the_steps_end_is_discarded() {
    let mut m = Fmu::new();
    m.enter_initialization(&Experiment::default()).unwrap();
    m.exit_initialization().unwrap();
    m.set_input_derivative(var("surge"), 1, 1e300);
    let before = m.state().unwrap();
    let e = m.do_step(0.0, 1e10).expect_err("surge would be 1e310");
    assert_eq!(e.status, crate::fmi2::Status::Discard, "{}", e.message);
    assert!(e.message.contains("input surge = 0 with slope 1e300 would not be finite at the end of the step of 10000000000 s"), "{}", e.message);
    assert_eq!(m.state().unwrap(), before);
    assert_eq!(m.get_real(var("surge")), 0.0);
    let saved = m.snapshot();
    m.restore(&saved).expect("the state after the discard restores");
    m.do_step(0.0, 1.0).expect("a step of 1 s with that slope is finite");
}

/// Outputs that the present inputs make infinite (a pitch of 1e308) are not handed out as
/// values: reading them is a discard naming the output, in either model.
#[test]
fn outputs_made_infinite_by_the_inputs_are_a_discard_when_read() {
    for slack in [false, true] {
        let mut m = Fmu::new();
        m.set_boolean(var("slack"), slack);
        m.enter_initialization(&Experiment::default()).unwrap();
        m.exit_initialization().unwrap();
        m.set_real(var("pitch"), 1e308);
        m.request_output(var("peak_tension"));
        let e = m.update_outputs().expect_err("a pitch of 1e308 has no finite outputs");
        assert_eq!(e.status, crate::fmi2::Status::Discard, "slack {slack}: {}", e.message);
        assert!(e.message.contains("is no longer finite") && e.message.contains("1e308") && e.message.contains("set inputs the model can take"), "slack {slack}: {}", e.message);
        // Read again: refused again (the first read left the values fresh, and the second
        // handed out the infinities with fmi2OK).
        m.request_output(var("peak_tension"));
        assert!(m.update_outputs().is_err(), "slack {slack}: a second read hands out no infinities");
        m.set_real(var("pitch"), 0.0);
        m.request_output(var("peak_tension"));
        m.update_outputs().expect("finite inputs again: finite outputs");
        assert!(m.get_real(var("peak_tension")).is_finite());
    }
}

/// A saved state that leads to infinite outputs (crafted bytes: every coordinate of the
/// propagator 1e306) is refused when set, and the instance keeps the state it had.
#[test]
fn a_restored_state_with_infinite_outputs_is_refused_and_undone() {
    let mut m = Fmu::new();
    m.enter_initialization(&Experiment::default()).unwrap();
    m.exit_initialization().unwrap();
    m.set_real(var("pitch"), 0.002);
    m.do_step(0.0, 0.5).unwrap();
    let good = m.snapshot();
    let n_state = 2 * m.linear_model().unwrap().n_dof();
    let mut bad = good.clone();
    let end = bad.len();
    for c in bad[end - 8 * n_state..].chunks_exact_mut(8) {
        c.copy_from_slice(&1e306f64.to_le_bytes());
    }
    m.request_output(var("total_force"));
    m.update_outputs().unwrap();
    let before = m.get_real(var("total_force"));
    let e = m.restore(&bad).expect_err("coordinates of 1e306 overflow the outputs");
    assert!(e.contains("the saved state gives output") && e.contains("not a state to continue from"), "{e}");
    m.request_output(var("total_force"));
    m.update_outputs().unwrap();
    assert_eq!(m.get_real(var("total_force")).to_bits(), before.to_bits(), "the instance is as it was");
    assert_eq!(m.snapshot(), good);
}
