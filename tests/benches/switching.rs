//! The switching model (slack ropes, bearing friction) with quasi-static sheaves on the
//! Audacia reeving (vessels/audacia.toml, 45 DOFs, 48 segments, 4 ropes): a 3-hour record
//! at 1 s steps in a sea state that slackens the ropes again and again, with slack only
//! and with slack and friction (issue 7's speed target), friction in the exact mode and in
//! the chord mode (`FrictionMode`, docs/hybrid.md). Prints the best wall time of
//! `HANGOFF_BENCH_REPEAT` (default 5) runs, switches and slack events, what friction changes
//! in the record and how far the chord mode is from the exact one.
//!
//! `cargo bench -p hangoff-tests --bench switching`. `HANGOFF_BENCH_HOURS` sets the record
//! length (default 3), `HANGOFF_BENCH_SCALE` scales the sea (default 1), `HANGOFF_BENCH_STEP`
//! the sampling and communication step [s] (default 1), `HANGOFF_BENCH_TOL` the time
//! tolerance [s] (default 1e-6), `HANGOFF_BENCH_SET` runs one parameter set only (`base`
//! or `adjusted`; default both), `HANGOFF_BENCH_FRICTION` the bearings' friction
//! coefficient (default the reeving's, 0.0011: rolling bearings), `HANGOFF_BENCH_FRICTION_MODES`
//! the friction modes run (`exact,chord` by default; either alone). Only the steps are timed,
//! not the counting of their events or the recording of the tensions that show what
//! friction changes.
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
use hangoff_linear::hybrid::{EventKind, FrictionMode, HybridModel, HybridOptions};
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
    let friction_coefficient = std::env::var("HANGOFF_BENCH_FRICTION").ok().map(|s| s.parse::<f64>().expect("HANGOFF_BENCH_FRICTION: a number"));
    let modes: Vec<FrictionMode> = std::env::var("HANGOFF_BENCH_FRICTION_MODES")
        .unwrap_or_else(|_| "exact,chord".into())
        .split(',')
        .map(|m| match m.trim() {
            "exact" => FrictionMode::Exact,
            "chord" => FrictionMode::Chord,
            m => panic!("HANGOFF_BENCH_FRICTION_MODES: {m:?} is neither exact nor chord"),
        })
        .collect();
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
        let mut model = reeving.linear_model(reeving.set(Some(set)).expect("parameter set"));
        if let Some(fr) = friction_coefficient {
            model.friction_coefficient = fr;
        }
        let hm = HybridModel::from_linear(&model).expect("switching model");
        let qm = Arc::new(QuasiStaticModel::new(&hm).expect("quasi-static sheaves"));
        let q0 = static_equilibrium(&model, &DVector::zeros(9)).expect("static equilibrium");
        // Every segment's tension at every communication point of the last run, without
        // friction and with it: what friction changes.
        let mut traces: Vec<(bool, FrictionMode, Vec<Vec<f64>>)> = Vec::new();
        for (friction, friction_mode) in [(false, FrictionMode::Exact), (true, FrictionMode::Exact), (true, FrictionMode::Chord)] {
            if friction && !modes.contains(&friction_mode) {
                continue;
            }
            let options = HybridOptions { slack: true, friction, time_tolerance: tol, friction_mode, ..Default::default() };
            let mut best = f64::INFINITY;
            let (mut switches, mut slack_events, mut peak) = (0usize, 0usize, 0f64);
            let (mut sticks, mut at_start, mut instants) = (0usize, 0usize, 0usize);
            let mut trace = Vec::new();
            let mut chord_ends = Vec::new();
            for _ in 0..repeat {
                let mut p = QuasiStaticPropagator::new(qm.clone(), options.clone()).expect("propagator");
                p.set_state(&q0, &DVector::zeros(q0.len()), &record[0].0).expect("initial state");
                (switches, slack_events, peak, sticks, at_start, instants) = (0, 0, 0.0, 0, 0, 0);
                let mut elapsed = 0.0;
                trace = Vec::with_capacity(record.len());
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
                    trace.push(p.tensions(&std::array::from_fn(|c| a[c] + h * du[c])));
                }
                best = best.min(elapsed);
                if friction_mode == FrictionMode::Chord {
                    chord_ends = p.chord_ends();
                }
            }
            traces.push((friction, friction_mode, trace));
            if !chord_ends.is_empty() {
                let shown: Vec<String> = chord_ends.iter().map(|e| e.map_or("none".into(), |[down, up]| format!("{down:.6} / {up:.6}"))).collect();
                println!("  chords end at (psi falling / rising, times the psi of the turn), per rope: {}", shown.join(", "));
            }
            println!(
                "Audacia {set}, sea x{scale}, quasi-static sheaves, slack{}: {hours} h at {h} s steps: {:.1} ms best of {repeat} ({:.2} us/step), {switches} switches at {instants} instants ({sticks} sticks, {at_start} of them at a communication point), rope 1 went slack {slack_events} times, peak tension {:.0} kN",
                if friction { format!(" + friction (coefficient {}, {friction_mode:?})", model.friction_coefficient) } else { String::new() },
                best * 1e3,
                best * 1e6 / steps as f64,
                peak / 1e3
            );
        }
        let trace = |friction: bool, mode: FrictionMode| traces.iter().find(|t| t.0 == friction && (!friction || t.1 == mode)).map(|t| &t.2);
        let (without, exact, chord) = (trace(false, FrictionMode::Exact), trace(true, FrictionMode::Exact), trace(true, FrictionMode::Chord));
        if let (Some(without), Some(exact)) = (without, exact) {
            println!("  friction's effect on {set}: {}", friction_effect(without, exact));
        }
        if let (Some(exact), Some(chord)) = (exact, chord) {
            println!("  the chord mode against the exact friction on {set}: {}", friction_effect(exact, chord));
        }
    }
}

/// What friction changes in the segment tensions (`without` and `with` friction, per
/// communication point, per segment): point by point, the largest difference and per
/// segment the RMS difference against the standard deviation of its tension without
/// friction (largest over the segments); and the statistics, each segment's mean and
/// standard deviation (the largest change over the segments). Where friction changes the
/// snaps (`adjusted`, 870 slack events), the two records part at them, and the statistics
/// say more than the point-by-point difference.
fn friction_effect(without: &[Vec<f64>], with: &[Vec<f64>]) -> String {
    let n_seg = without.first().map_or(0, Vec::len);
    let n = without.len() as f64;
    let stats = |rec: &[Vec<f64>], j: usize| {
        let mean = rec.iter().map(|t| t[j]).sum::<f64>() / n;
        (mean, (rec.iter().map(|t| (t[j] - mean).powi(2)).sum::<f64>() / n).sqrt())
    };
    let (mut largest, mut rms_ratio, mut mean_change, mut std_change) = (0f64, 0f64, 0f64, 0f64);
    for j in 0..n_seg {
        let ((m0, s0), (m1, s1)) = (stats(without, j), stats(with, j));
        let rms = (without.iter().zip(with).map(|(a, b)| (b[j] - a[j]).powi(2)).sum::<f64>() / n).sqrt();
        largest = largest.max(without.iter().zip(with).map(|(a, b)| (b[j] - a[j]).abs()).fold(0.0, f64::max));
        rms_ratio = rms_ratio.max(rms / s0);
        mean_change = mean_change.max(((m1 - m0) / m0).abs());
        std_change = std_change.max(((s1 - s0) / s0).abs());
    }
    format!(
        "point by point at most {:.1} kN, RMS up to {:.2} % of a segment's standard deviation; a segment's mean changes by up to {:.2} %, its standard deviation by up to {:.2} %",
        largest / 1e3,
        100.0 * rms_ratio,
        100.0 * mean_change,
        100.0 * std_change
    )
}
