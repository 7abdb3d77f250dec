//! The switching model (slack ropes, bearing friction) with quasi-static sheaves on the
//! Audacia reeving (vessels/audacia.toml, 45 DOFs, 48 segments, 4 ropes): a 3-hour record
//! at 1 s steps in a sea state that slackens the ropes again and again, with slack only
//! and with slack and friction (issue 7's speed target). Prints the best wall time of
//! `HANGOFF_BENCH_REPEAT` (default 5) runs, switches and slack events.
//!
//! `cargo bench -p hangoff-tests --bench switching`. `HANGOFF_BENCH_HOURS` sets the record
//! length (default 3), `HANGOFF_BENCH_SCALE` scales the sea (default 1), `HANGOFF_BENCH_STEP`
//! the sampling and communication step [s] (default 1), `HANGOFF_BENCH_TOL` the time
//! tolerance [s] (default 1e-6), `HANGOFF_BENCH_SET` runs one parameter set only (`base`
//! or `adjusted`; default both). Only the steps are timed, not the counting of their
//! events.
//!
//! The sea: heave and pitch at the CoG as sums of 120 harmonics with a JONSWAP shape
//! (Tp 9 s, gamma 3.3), heave 1.6 m and pitch 1.6 degrees standard deviation (pitch lagging
//! heave by a quarter period); velocities and accelerations are the exact derivatives,
//! sampled at the step and interpolated linearly as an FMU importer would. Besides switches it
//! counts switch instants: each is one exact restart of the stinger's closed form (the
//! switches at one instant are one cascade in one rope, or a turn).

use std::sync::Arc;
use std::time::Instant;

use hangoff_generator::Reeving;
use hangoff_linear::hybrid::{EventKind, HybridModel, HybridOptions};
use hangoff_linear::quasistatic::{QuasiStaticModel, QuasiStaticPropagator};
use hangoff_linear::static_equilibrium;
use hangoff_linear::synthetic::JonswapSea;
use nalgebra::DVector;

fn main() {
    let env = |name: &str, default: f64| std::env::var(name).ok().and_then(|s| s.parse().ok()).unwrap_or(default);
    let hours = env("HANGOFF_BENCH_HOURS", 3.0);
    let repeat = env("HANGOFF_BENCH_REPEAT", 5.0) as usize;
    let scale = env("HANGOFF_BENCH_SCALE", 1.0);
    let h = env("HANGOFF_BENCH_STEP", 1.0);
    let tol = env("HANGOFF_BENCH_TOL", HybridOptions::default().time_tolerance);
    let steps = (hours * 3600.0 / h).round() as usize;
    let sea = JonswapSea::new(9.0, 1.6 * scale, 1.6f64.to_radians() * scale);
    let u = |t: f64| sea.at(t);
    let record: Vec<([f64; 9], [f64; 9])> = (0..steps)
        .map(|i| {
            let (a, b) = (u(i as f64 * h), u((i + 1) as f64 * h));
            (a, std::array::from_fn(|c| (b[c] - a[c]) / h))
        })
        .collect();
    let reeving = Reeving::load(&hangoff_tests::vessel("audacia.toml")).expect("vessels/audacia.toml");
    const SETS: [&str; 2] = ["adjusted", "base"];
    let only = std::env::var("HANGOFF_BENCH_SET").ok();
    if let Some(set) = only.as_deref().filter(|s| !SETS.contains(s)) {
        panic!("HANGOFF_BENCH_SET={set}: the sets are {SETS:?}");
    }
    for set in SETS.into_iter().filter(|s| only.as_deref().is_none_or(|o| o == *s)) {
        let model = reeving.linear_model(reeving.set(Some(set)).expect("parameter set"));
        let hm = HybridModel::from_linear(&model).expect("switching model");
        let qm = Arc::new(QuasiStaticModel::new(&hm).expect("quasi-static sheaves"));
        let q0 = static_equilibrium(&model, &DVector::zeros(9)).expect("static equilibrium");
        for friction in [false, true] {
            let options = HybridOptions { slack: true, friction, time_tolerance: tol, ..Default::default() };
            let mut best = f64::INFINITY;
            let (mut switches, mut slack_events, mut peak) = (0usize, 0usize, 0f64);
            let (mut sticks, mut at_start, mut instants) = (0usize, 0usize, 0usize);
            for _ in 0..repeat {
                let mut p = QuasiStaticPropagator::new(qm.clone(), options.clone()).expect("propagator");
                p.set_state(&q0, &DVector::zeros(q0.len()), &record[0].0).expect("initial state");
                (switches, slack_events, peak, sticks, at_start, instants) = (0, 0, 0.0, 0, 0, 0);
                let mut elapsed = 0.0;
                for (a, du) in &record {
                    let start = Instant::now();
                    p.step(a, du, h).expect("step");
                    elapsed += start.elapsed().as_secs_f64();
                    switches += p.last_events().len();
                    instants += p.last_events().windows(2).filter(|w| w[1].time != w[0].time).count() + usize::from(!p.last_events().is_empty());
                    slack_events += p.last_events().iter().filter(|e| matches!(e.kind, EventKind::Slack(0))).count();
                    sticks += p.last_events().iter().filter(|e| matches!(e.kind, EventKind::Stick(_))).count();
                    at_start += p.last_events().iter().filter(|e| e.time == 0.0 && matches!(e.kind, EventKind::Stick(_))).count();
                    peak = peak.max(p.last_peak_tension().0);
                }
                best = best.min(elapsed);
            }
            println!(
                "Audacia {set}, sea x{scale}, quasi-static sheaves, slack{}: {hours} h at {h} s steps: {:.1} ms best of {repeat} ({:.2} us/step), {switches} switches at {instants} instants ({sticks} sticks, {at_start} of them at a communication point), rope 1 went slack {slack_events} times, peak tension {:.0} kN",
                if friction { " + friction" } else { "" },
                best * 1e3,
                best * 1e6 / steps as f64,
                peak / 1e3
            );
        }
    }
}
