//! The quasi-static switching model with slack ropes and bearing friction on the Audacia
//! reeving (vessels/audacia.toml, both parameter sets) through the 3 hours of sea the
//! switching bench uses (tests/benches/switching.rs): a million switches and more, most of
//! them bearings sticking at turns of psi and slipping again. The direction rules at and
//! just after a turn are where this model can chatter (a bearing stuck for one direction
//! while the next stretch moves the other way): the synthetic chain's tests did not catch
//! a variant of them that did here. Every step must run, none anywhere near the switch
//! limit, and the ropes must go slack again and again. With the largest time tolerance
//! accepted (10 ms) as well: a turn less than a tolerance ahead counts as passed, and every
//! rule must agree on that.

use std::sync::Arc;

use hangoff_generator::Reeving;
use hangoff_linear::hybrid::{EventKind, HybridModel, HybridOptions, MAX_TIME_TOLERANCE};
use hangoff_linear::quasistatic::{QuasiStaticModel, QuasiStaticPropagator};
use hangoff_linear::static_equilibrium;
use hangoff_linear::synthetic::JonswapSea;
use nalgebra::DVector;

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
    // Tp 9 s, heave 1.6 m and pitch 1.6 degrees standard deviation, sampled at 1 s.
    let sea = JonswapSea::new(9.0, 1.6, 1.6f64.to_radians());
    let model = reeving.linear_model(reeving.set(Some(set)).expect("parameter set"));
    let hm = HybridModel::from_linear(&model).expect("switching model");
    let qm = Arc::new(QuasiStaticModel::new(&hm).expect("quasi-static sheaves"));
    let q0 = static_equilibrium(&model, &DVector::zeros(9)).expect("static equilibrium");
    let options = HybridOptions { slack: true, friction: true, time_tolerance, ..Default::default() };
    let limit = options.max_events_per_step;
    let mut p = QuasiStaticPropagator::new(qm, options).expect("propagator");
    p.set_state(&q0, &DVector::zeros(q0.len()), &sea.at(0.0)).expect("initial state");
    let mut r = Run { slack: 0, sticks: 0, slips: 0, most: 0, limit, peak: 0.0 };
    for i in 0..3 * 3600 {
        let (a, b) = (sea.at(i as f64), sea.at(i as f64 + 1.0));
        let du: [f64; 9] = std::array::from_fn(|c| b[c] - a[c]);
        p.step(&a, &du, 1.0).unwrap_or_else(|e| panic!("{set}, tolerance {time_tolerance} s, step from {i} s: {e}"));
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
