//! The quasi-static switching model with slack ropes and bearing friction on the Audacia
//! reeving (vessels/audacia.toml, both parameter sets) through the 3 hours of sea the
//! switching bench uses (tests/benches/switching.rs): a million switches and more, most of
//! them bearings sticking at turns of psi and slipping again. The direction rules at and
//! just after a turn are where this model can chatter (a bearing stuck for one direction
//! while the next stretch moves the other way): the synthetic chain's tests did not catch
//! a variant of them that did here. Every step must run, none anywhere near the switch
//! limit, and the ropes must go slack again and again.

use std::sync::Arc;

use hangoff_generator::Reeving;
use hangoff_linear::hybrid::{EventKind, HybridModel, HybridOptions};
use hangoff_linear::quasistatic::{QuasiStaticModel, QuasiStaticPropagator};
use hangoff_linear::static_equilibrium;
use hangoff_linear::synthetic::JonswapSea;
use nalgebra::DVector;

#[test]
fn three_hours_of_a_heavy_sea_with_friction_run_through_every_turn_on_both_parameter_sets() {
    // Tp 9 s, heave 1.6 m and pitch 1.6 degrees standard deviation, sampled at 1 s.
    let sea = JonswapSea::new(9.0, 1.6, 1.6f64.to_radians());
    let reeving = Reeving::load(&hangoff_tests::vessel("audacia.toml")).expect("vessels/audacia.toml");
    for set in ["base", "adjusted"] {
        let model = reeving.linear_model(reeving.set(Some(set)).expect("parameter set"));
        let hm = HybridModel::from_linear(&model).expect("switching model");
        let qm = Arc::new(QuasiStaticModel::new(&hm).expect("quasi-static sheaves"));
        let q0 = static_equilibrium(&model, &DVector::zeros(9)).expect("static equilibrium");
        let options = HybridOptions { slack: true, friction: true, ..Default::default() };
        let limit = options.max_events_per_step;
        let mut p = QuasiStaticPropagator::new(qm, options).expect("propagator");
        p.set_state(&q0, &DVector::zeros(q0.len()), &sea.at(0.0)).expect("initial state");
        let (mut most, mut slack, mut sticks, mut slips) = (0, 0, 0, 0);
        for i in 0..3 * 3600 {
            let (a, b) = (sea.at(i as f64), sea.at(i as f64 + 1.0));
            let du: [f64; 9] = std::array::from_fn(|c| b[c] - a[c]);
            p.step(&a, &du, 1.0).unwrap_or_else(|e| panic!("{set}, step from {i} s: {e}"));
            let ev = p.last_events();
            most = most.max(ev.len());
            slack += ev.iter().filter(|e| matches!(e.kind, EventKind::Slack(0))).count();
            sticks += ev.iter().filter(|e| matches!(e.kind, EventKind::Stick(_))).count();
            slips += ev.iter().filter(|e| matches!(e.kind, EventKind::Slip(..))).count();
            assert!(p.phi().0.is_finite() && p.last_peak_tension().0.is_finite(), "{set}, step from {i} s");
        }
        // Slack many times an hour, bearings sticking and slipping at every turn (about
        // one a second), and the busiest second far from the limit.
        assert!(slack > 3 * 10, "{set}: rope 1 went slack {slack} times");
        assert!(sticks > 3 * 3600 && slips > 3 * 3600, "{set}: {sticks} sticks, {slips} slips");
        assert!(most < limit / 5, "{set}: a step with {most} switches (limit {limit})");
    }
}
