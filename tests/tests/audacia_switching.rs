//! The quasi-static switching model with slack ropes and bearing friction on the Audacia
//! reeving (vessels/audacia.toml, both parameter sets) through the 3 hours of sea the
//! switching bench uses (tests/benches/switching.rs): a million switches and more, most of
//! them bearings sticking at turns of psi and slipping again. The direction rules at and
//! just after a turn are where this model can chatter (a bearing stuck for one direction
//! while the next stretch moves the other way): the synthetic chain's tests did not catch
//! a variant of them that did here. Every step must run, none anywhere near the switch
//! limit, and the ropes must go slack again and again. With the largest time tolerance
//! accepted (10 ms) as well, where a guard counts as at its level anywhere within 10 ms of
//! psi's motion (the direction rules near turns chattered there twice). With
//! plain-bearing friction, where a rope taken up again has its stick limits at zero, and
//! without slack, where a rope that pushes leaves friction without a limit. And half-hour
//! runs across reevings, seas and frictions, each bearing checked against Coulomb's law at
//! every communication point.

use std::sync::Arc;

use hangoff_generator::Reeving;
use hangoff_linear::hybrid::{Bearing, EventKind, HybridModel, HybridOptions, MAX_TIME_TOLERANCE};
use hangoff_linear::quasistatic::{QuasiStaticModel, QuasiStaticPropagator};
use hangoff_linear::switching::{SheaveModel, SwitchingPropagator};
use hangoff_linear::{static_equilibrium, LinearModel};
use hangoff_linear::synthetic::JonswapSea;
use nalgebra::DVector;

/// The switching bench's sea (Tp 9 s, heave 1.6 m and pitch 1.6 degrees standard
/// deviation) times `scale`.
fn sea(scale: f64) -> JonswapSea {
    JonswapSea::new(9.0, 1.6 * scale, 1.6f64.to_radians() * scale)
}

/// Second i of `sea` as an FMU importer feeds it: the inputs at its start, their slope
/// over it (1 s samples, linear between), and the inputs at its end.
fn second(sea: &JonswapSea, i: usize) -> ([f64; 9], [f64; 9], [f64; 9]) {
    let (a, b) = (sea.at(i as f64), sea.at(i as f64 + 1.0));
    (a, std::array::from_fn(|c| b[c] - a[c]), b)
}

/// `set` of `reeving` (its default set for `None`), with this friction coefficient if given.
fn linear_model(reeving: &Reeving, set: Option<&str>, friction: Option<f64>) -> LinearModel {
    let mut model = reeving.linear_model(reeving.set(set).expect("parameter set"));
    if let Some(fr) = friction {
        model.friction_coefficient = fr;
    }
    model
}

/// The quasi-static switching model of `model` at its static equilibrium, at rest, at the
/// sea's inputs at t = 0.
fn at_rest(model: &LinearModel, options: HybridOptions, sea: &JonswapSea) -> QuasiStaticPropagator {
    let hm = HybridModel::from_linear(model).expect("switching model");
    let qm = Arc::new(QuasiStaticModel::new(&hm).expect("quasi-static sheaves"));
    let q0 = static_equilibrium(model, &DVector::zeros(9)).expect("static equilibrium");
    let mut p = QuasiStaticPropagator::new(qm, options).expect("propagator");
    p.set_state(&q0, &DVector::zeros(q0.len()), &sea.at(0.0)).expect("initial state");
    p
}

/// What a 3-hour run shows.
struct Run {
    slack: usize,
    sticks: usize,
    slips: usize,
    /// The most switches in one step, and the limit.
    most: usize,
    limit: usize,
    /// The largest tension of the record [N].
    peak: f64,
}

fn run(reeving: &Reeving, set: &str, time_tolerance: f64) -> Run {
    let sea = sea(1.0);
    let options = HybridOptions { slack: true, friction: true, time_tolerance, ..Default::default() };
    let limit = options.max_events_per_step;
    let model = linear_model(reeving, Some(set), None);
    let mut p = at_rest(&model, options, &sea);
    let mut r = Run { slack: 0, sticks: 0, slips: 0, most: 0, limit, peak: 0.0 };
    // Coulomb's law at every communication point, where switches are located exactly (with
    // the largest tolerance it holds only to the guards' motion over 10 ms: see below).
    let exact = time_tolerance == HybridOptions::default().time_tolerance;
    for i in 0..3 * 3600 {
        let (a, du, b) = second(&sea, i);
        p.step(&a, &du, 1.0).unwrap_or_else(|e| panic!("{set}, tolerance {time_tolerance} s, step from {i} s: {e}"));
        if exact {
            obeys_coulomb(&model, &p, &b, &format!("{set}, {} s", i + 1));
        }
        let ev = p.last_events();
        r.most = r.most.max(ev.len());
        r.slack += ev.iter().filter(|e| matches!(e.kind, EventKind::Slack(0))).count();
        r.sticks += ev.iter().filter(|e| matches!(e.kind, EventKind::Stick(_))).count();
        r.slips += ev.iter().filter(|e| matches!(e.kind, EventKind::Slip(..))).count();
        assert!(p.phi().0.is_finite() && p.last_peak_tension().0.is_finite(), "{set}, step from {i} s");
        r.peak = r.peak.max(p.last_peak_tension().0);
    }
    r
}

#[test]
fn three_hours_of_a_heavy_sea_with_friction_run_through_every_turn_on_both_parameter_sets() {
    let reeving = Reeving::load(&hangoff_tests::vessel("audacia.toml")).expect("vessels/audacia.toml");
    for set in ["base", "adjusted"] {
        let exact = run(&reeving, set, HybridOptions::default().time_tolerance);
        let coarse = run(&reeving, set, MAX_TIME_TOLERANCE);
        for (r, tol) in [(&exact, "default"), (&coarse, "largest")] {
            // Slack many times an hour, bearings sticking and slipping at every turn (about
            // one a second), and the busiest second far from the limit.
            assert!(r.slack > 3 * 10, "{set}, {tol} tolerance: rope 1 went slack {} times", r.slack);
            assert!(r.sticks > 3 * 3600 && r.slips > 3 * 3600, "{set}, {tol} tolerance: {} sticks, {} slips", r.sticks, r.slips);
            assert!(r.most < r.limit / 5, "{set}, {tol} tolerance: a step with {} switches (limit {})", r.most, r.limit);
        }
        // Switches 10 ms off move the stinger by a fraction of a percent of its period:
        // the same slack events to a few, the same peak load to a couple of percent.
        let slack_diff = exact.slack.abs_diff(coarse.slack) as f64;
        assert!(slack_diff <= 0.02 * exact.slack as f64, "{set}: slack {} times at 1 us, {} at 10 ms", exact.slack, coarse.slack);
        assert!((coarse.peak - exact.peak).abs() <= 0.02 * exact.peak, "{set}: peak {} N at 1 us, {} N at 10 ms", exact.peak, coarse.peak);
    }
}

/// Plain-bearing friction (coefficient 0.5 and 2 on the 0.25 m bore, against the rolling
/// bearings' 0.0011): a rope taken up again within the time tolerance short of its taut
/// level had every tension a little below zero there, so every stick limit
/// `kappa (T_a + T_b) - |lambda|` too, and a sheave was stuck and slipped between its two
/// limits without end (the 1465th and the 135th second of this sea). Resolved at the
/// level, the ropes go slack and take load again through the record, and at every
/// communication point each bearing of a taut rope is where Coulomb friction allows: a
/// stuck one within its limit, a slipping one at it and turning its way.
#[test]
fn with_plain_bearing_friction_ropes_take_load_again_in_a_state_friction_allows() {
    let sea = sea(1.0);
    let reeving = Reeving::load(&hangoff_tests::vessel("audacia.toml")).expect("vessels/audacia.toml");
    for (fr, seconds) in [(0.5, 1800), (2.0, 600)] {
        let model = linear_model(&reeving, Some("base"), Some(fr));
        let mut p = at_rest(&model, HybridOptions { slack: true, friction: true, ..Default::default() }, &sea);
        let (mut taken_up, mut slipping, mut stuck) = (0, 0, 0);
        for i in 0..seconds {
            let (a, du, b) = second(&sea, i);
            p.step(&a, &du, 1.0).unwrap_or_else(|e| panic!("fr {fr}, step from {i} s: {e}"));
            taken_up += p.last_events().iter().filter(|e| matches!(e.kind, EventKind::Taut(0))).count();
            let (st, sl) = obeys_coulomb(&model, &p, &b, &format!("fr {fr}, {} s", i + 1));
            (stuck, slipping) = (stuck + st, slipping + sl);
        }
        assert!(taken_up >= 5, "fr {fr}: rope 1 took load again {taken_up} times");
        assert!(slipping > 100 && stuck > 100, "fr {fr}: {slipping} slipping and {stuck} stuck bearings seen");
    }
}

/// Friction with slack off: a rope the sea unloads past zero pushes, its bearings' friction
/// limit `kappa (T_a + T_b)` is negative and no stick or slip state holds. With the rolling
/// bearings' friction the quasi-static model gets through such a step, so the switching
/// model (what the FMU and the harness drive) stops at its end, saying why and what to do,
/// before any result past that point.
#[test]
fn friction_without_slack_stops_where_a_rope_pushes_and_says_why() {
    let sea = sea(1.0);
    let reeving = Reeving::load(&hangoff_tests::vessel("audacia.toml")).expect("vessels/audacia.toml");
    let model = linear_model(&reeving, Some("base"), None);
    let q0 = static_equilibrium(&model, &DVector::zeros(9)).expect("static equilibrium");
    let options = HybridOptions { slack: false, friction: true, ..Default::default() };
    let mut p = SwitchingPropagator::new(&model, options, SheaveModel::QuasiStatic).expect("propagator");
    p.set_state(&q0, &DVector::zeros(q0.len()), &sea.at(0.0)).expect("initial state");
    for i in 0..600 {
        let (a, du, b) = second(&sea, i);
        match p.step(&a, &du, 1.0) {
            Ok(()) => assert!(p.tensions(&b).iter().all(|&t| t >= 0.0), "{} s: a rope pushes and the step was taken", i + 1),
            Err(e) => {
                let message = e.to_string();
                assert!(message.contains("with friction on and slack off") && message.contains("kN") && message.contains("turn slack on"), "step from {i} s: {message}");
                return;
            }
        }
    }
    panic!("the ropes push in this sea (with slack on they go slack 30 times an hour)");
}

/// The same with plain-bearing friction: the quasi-static model finds no stick or slip
/// state inside the step where the rope pushes, and says why, not "chattering".
#[test]
fn plain_bearing_friction_without_slack_stops_inside_the_step_and_says_why() {
    let sea = sea(1.0);
    let reeving = Reeving::load(&hangoff_tests::vessel("audacia.toml")).expect("vessels/audacia.toml");
    let model = linear_model(&reeving, Some("base"), Some(0.5));
    let mut p = at_rest(&model, HybridOptions { slack: false, friction: true, ..Default::default() }, &sea);
    let failed = (0..600).find_map(|i| {
        let (a, du, _) = second(&sea, i);
        p.step(&a, &du, 1.0).err().map(|e| (i, e.to_string()))
    });
    let (i, message) = failed.expect("a rope pushes in this sea, and friction has no limit there");
    assert!(message.contains("with friction on and slack off") && message.contains("kN") && message.contains("turn slack on"), "step from {i} s: {message}");
}

/// Checks that every bearing of a taut rope is where Coulomb friction allows at the inputs
/// `u` of the present time: a stuck one within its limit and not turning, a slipping one at
/// its limit and turning its way; returns how many were stuck and how many slipping.
fn obeys_coulomb(model: &LinearModel, p: &QuasiStaticPropagator, u: &[f64; 9], what: &str) -> (usize, usize) {
    obeys_coulomb_off_chords(model, p, u, &vec![false; model.segments.len()], what)
}

/// [`obeys_coulomb`] where the segments marked `on_chord` belong to ropes on a chord (the
/// chord friction mode): their sheaves, reported stuck, move along the chord, so only the
/// limit is checked for them.
fn obeys_coulomb_off_chords(model: &LinearModel, p: &QuasiStaticPropagator, u: &[f64; 9], on_chord: &[bool], what: &str) -> (usize, usize) {
    let (tension, slack, qd, state) = (p.tensions(u), p.slack_segments(), p.qd(), p.state());
    let (mut stuck, mut slipping) = (0, 0);
    for (contact, bearing) in model.sheave_contacts.iter().zip(&state.bearings) {
        let [sa, sb] = contact.segments;
        if slack[sa] {
            continue;
        }
        // The moment the rope puts on the sheave, sum_j g_j T_j with g_j the segment's
        // elongation per radian of the sheave (its tension row is k_j g_j), and the friction
        // limit kappa N (eq. 7.51-7.53).
        let lever = |j: usize| model.segments[j].q[contact.dof] / model.segment_stiffness[j];
        let lambda = lever(sa) * tension[sa] + lever(sb) * tension[sb];
        let kappa = model.friction_coefficient * model.bore_diameter / 2.0 * (contact.wrap_angle / 2.0).sin();
        let n = tension[sa] + tension[sb];
        let tol = 1e-6 * (tension[sa].abs() + tension[sb].abs()) * lever(sa).abs().max(kappa) + 1.0;
        assert!(tension[sa] >= -tol && tension[sb] >= -tol, "{what}: a taut rope pushes at sheave {}: {} N, {} N", contact.dof, tension[sa], tension[sb]);
        match *bearing {
            Bearing::Stuck => {
                stuck += 1;
                assert!(lambda.abs() <= kappa * n + tol, "{what}: sheave {} stuck with moment {lambda} N m beyond kappa N = {}", contact.dof, kappa * n);
                if !on_chord[sa] {
                    assert_eq!(qd[contact.dof], 0.0, "{what}: a stuck sheave does not turn");
                }
            }
            Bearing::Slipping(sigma) => {
                slipping += 1;
                let off = lambda + f64::from(sigma) * kappa * n;
                assert!(off.abs() <= tol, "{what}: sheave {} slipping {sigma} off its friction balance by {off} N m", contact.dof);
                assert!(f64::from(sigma) * qd[contact.dof] >= -1e-9, "{what}: sheave {} slips against its direction", contact.dof);
            }
        }
    }
    (stuck, slipping)
}

/// Beyond the bench sea: Audacia's two parameter sets and the coastal-lay reeving
/// (vessels/coastal_lay.toml), half and twice the sea, the rolling bearings' friction and
/// a plain bearing's; half an hour each. The direction rules near turns, the retightening
/// and the rounding rules were each found by a run like one of these stopping as
/// chattering. Every step must run and, at the default time tolerance, every bearing obey
/// Coulomb's law at every communication point. At the largest tolerance (10 ms) a guard
/// counts as at its level anywhere within 10 ms of psi's motion, so the law holds only to
/// that; there the run must give the default's slack events and peak load to a few percent.
#[test]
fn every_bearing_obeys_coulomb_across_reevings_seas_and_frictions_at_either_tolerance() {
    for (vessel, set) in [("audacia.toml", Some("base")), ("audacia.toml", Some("adjusted")), ("coastal_lay.toml", None)] {
        let reeving = Reeving::load(&hangoff_tests::vessel(vessel)).expect("reeving");
        for scale in [0.5, 2.0] {
            let sea = sea(scale);
            for fr in [None, Some(0.1)] {
                let model = linear_model(&reeving, set, fr);
                let run = |time_tolerance: f64| {
                    let what = format!("{vessel} {set:?}, sea x{scale}, friction {fr:?}, tolerance {time_tolerance} s");
                    let options = HybridOptions { slack: true, friction: true, time_tolerance, ..Default::default() };
                    let mut p = at_rest(&model, options, &sea);
                    let (mut stuck, mut slipping, mut slack, mut peak) = (0, 0, 0, 0.0f64);
                    for i in 0..1800 {
                        let (a, du, b) = second(&sea, i);
                        p.step(&a, &du, 1.0).unwrap_or_else(|e| panic!("{what}, step from {i} s: {e}"));
                        slack += p.last_events().iter().filter(|e| matches!(e.kind, EventKind::Slack(0))).count();
                        peak = peak.max(p.last_peak_tension().0);
                        if time_tolerance == HybridOptions::default().time_tolerance {
                            let (st, sl) = obeys_coulomb(&model, &p, &b, &format!("{what}, {} s", i + 1));
                            (stuck, slipping) = (stuck + st, slipping + sl);
                        }
                    }
                    (what, stuck, slipping, slack, peak)
                };
                let (what, stuck, slipping, slack, peak) = run(HybridOptions::default().time_tolerance);
                assert!(stuck > 0 && slipping > 0, "{what}: {stuck} stuck and {slipping} slipping bearings seen");
                if scale > 1.0 {
                    assert!(slack > 0, "{what}: twice the sea slackens the ropes");
                }
                let (coarse, _, _, coarse_slack, coarse_peak) = run(MAX_TIME_TOLERANCE);
                assert!(coarse_slack.abs_diff(slack) as f64 <= 0.05 * slack as f64 + 2.0, "{coarse}: slack {coarse_slack} times, {slack} at the default tolerance");
                assert!((coarse_peak - peak).abs() <= 0.03 * peak, "{coarse}: peak {coarse_peak} N, {peak} N at the default tolerance");
            }
        }
    }
}

/// The chord friction mode (`FrictionMode::Chord`) through the bench's 3 hours on both
/// parameter sets at the thesis's roller-bearing friction: every step runs and ropes go
/// onto chords; at every communication point every bearing is within its friction limit
/// (a sheave on a chord moves between two states at their limits, and so stays within
/// them: `|lambda| <= kappa N` along it by the triangle inequality) and those of a rope off a
/// chord obey Coulomb's law as in the exact mode; and a segment's standard deviation over
/// the record moves from the exact mode's by less than half of what friction moves it
/// (measured: 0.00 % against 0.11 % on `base`, 1.6 % against 11.9 % on `adjusted`;
/// docs/hybrid.md).
#[test]
fn the_chord_mode_runs_three_hours_within_the_friction_limits_on_both_parameter_sets() {
    use hangoff_linear::hybrid::FrictionMode;
    let reeving = Reeving::load(&hangoff_tests::vessel("audacia.toml")).expect("vessels/audacia.toml");
    let sea = sea(1.0);
    for set in ["base", "adjusted"] {
        let model = linear_model(&reeving, Some(set), None);
        let rope_segments = QuasiStaticModel::new(&HybridModel::from_linear(&model).unwrap()).unwrap().rope_segments();
        let record = |friction: bool, friction_mode: FrictionMode| {
            let mut p = at_rest(&model, HybridOptions { slack: true, friction, friction_mode, ..Default::default() }, &sea);
            let (mut tensions, mut chords) = (Vec::new(), 0);
            for i in 0..3 * 3600 {
                let (a, du, b) = second(&sea, i);
                p.step(&a, &du, 1.0).unwrap_or_else(|e| panic!("{set}, {friction_mode:?}, step from {i} s: {e}"));
                if friction && friction_mode == FrictionMode::Chord {
                    let mut on_chord = vec![false; model.segments.len()];
                    for (segments, chord) in rope_segments.iter().zip(p.state().rope_chord) {
                        chords += usize::from(chord.is_some());
                        segments.iter().for_each(|&j| on_chord[j] = chord.is_some());
                    }
                    obeys_coulomb_off_chords(&model, &p, &b, &on_chord, &format!("{set}, chord mode, {} s", i + 1));
                }
                tensions.push(p.tensions(&b));
            }
            (tensions, chords)
        };
        let std_of = |rec: &[Vec<f64>]| -> Vec<f64> {
            let n = rec.len() as f64;
            (0..rec[0].len())
                .map(|j| {
                    let mean = rec.iter().map(|t| t[j]).sum::<f64>() / n;
                    (rec.iter().map(|t| (t[j] - mean).powi(2)).sum::<f64>() / n).sqrt()
                })
                .collect()
        };
        let (none, exact, (chord, chords)) = (record(false, FrictionMode::Exact).0, record(true, FrictionMode::Exact).0, record(true, FrictionMode::Chord));
        // At communication points (a chord of `adjusted`, at 1.57 Hz, lasts a fraction of
        // a second: 5 755 rope-seconds of 43 200; of `base` 25 160).
        assert!(chords > 1000, "{set}: ropes on chords at {chords} rope-seconds");
        let largest_change = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| ((y - x) / x).abs()).fold(0.0, f64::max);
        let (s_none, s_exact, s_chord) = (std_of(&none), std_of(&exact), std_of(&chord));
        let (effect, miss) = (largest_change(&s_none, &s_exact), largest_change(&s_exact, &s_chord));
        eprintln!("{set}: friction moves a segment's standard deviation by up to {:.2} %, the chord mode misses the exact one by {:.2} %; ropes on chords at {chords} rope-seconds", 100.0 * effect, 100.0 * miss);
        assert!(effect > 0.0 && miss < 0.5 * effect, "{set}: friction's effect on the standard deviations {effect}, the chord mode's miss {miss}");
    }
}
