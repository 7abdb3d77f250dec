//! The switching model (slack ropes, bearing friction) with quasi-static sheaves on the
//! Audacia reeving (vessels/audacia.toml, 45 DOFs, 48 segments, 4 ropes): a 3-hour record
//! at 1 s steps in a sea state that slackens the ropes again and again, with slack only
//! and with slack and friction (issue 7's speed target). Prints the best wall time of
//! `HANGOFF_BENCH_REPEAT` (default 5) runs, switches and slack events.
//!
//! `cargo bench -p hangoff-tests --bench switching`. `HANGOFF_BENCH_HOURS` sets the record
//! length (default 3), `HANGOFF_BENCH_SCALE` scales the sea (default 1).
//!
//! The sea: heave and pitch at the CoG as sums of 120 harmonics with a JONSWAP shape
//! (Tp 9 s, gamma 3.3), heave 1.6 m and pitch 1.6 degrees standard deviation (pitch lagging
//! heave by a quarter period); velocities and accelerations are the exact derivatives,
//! sampled at 1 s and interpolated linearly as an FMU importer would.

use std::f64::consts::PI;
use std::sync::Arc;
use std::time::Instant;

use hangoff_generator::Reeving;
use hangoff_linear::hybrid::{EventKind, HybridModel, HybridOptions};
use hangoff_linear::quasistatic::{QuasiStaticModel, QuasiStaticPropagator};
use hangoff_linear::static_equilibrium;
use nalgebra::DVector;

const H: f64 = 1.0;

fn jonswap(f: f64, fp: f64) -> f64 {
    let sigma = if f <= fp { 0.07 } else { 0.09 };
    let r = (-((f - fp).powi(2)) / (2.0 * sigma * sigma * fp * fp)).exp();
    f.powi(-5) * (-1.25 * (fp / f).powi(4)).exp() * 3.3f64.powf(r)
}

fn main() {
    let env = |name: &str, default: f64| std::env::var(name).ok().and_then(|s| s.parse().ok()).unwrap_or(default);
    let hours = env("HANGOFF_BENCH_HOURS", 3.0);
    let repeat = env("HANGOFF_BENCH_REPEAT", 5.0) as usize;
    let scale = env("HANGOFF_BENCH_SCALE", 1.0);
    let steps = (hours * 3600.0 / H) as usize;
    // Harmonics between 0.04 and 0.4 Hz with the JONSWAP shape, golden-ratio phases.
    let fp = 1.0 / 9.0;
    let n_h = 120;
    let df = (0.4 - 0.04) / n_h as f64;
    let comps: Vec<(f64, f64, f64)> = (0..n_h)
        .map(|k| {
            let f = 0.04 + (k as f64 + 0.5) * df;
            (2.0 * PI * f, (2.0 * jonswap(f, fp) * df).sqrt(), 2.0 * PI * ((k as f64 * 0.618_033_988_75) % 1.0))
        })
        .collect();
    let var: f64 = comps.iter().map(|c| 0.5 * c.1 * c.1).sum();
    let (heave_std, pitch_std) = (1.6 * scale, 1.6f64.to_radians() * scale);
    let u = |t: f64| {
        let mut u = [0.0; 9];
        for &(w, a, ph) in &comps {
            let (s, c) = (w * t + ph).sin_cos();
            let (sp, cp) = (w * t + ph - 0.5 * PI).sin_cos();
            let (ah, ap) = (a * heave_std / var.sqrt(), a * pitch_std / var.sqrt());
            u[1] += ah * s;
            u[4] += ah * w * c;
            u[7] -= ah * w * w * s;
            u[2] += ap * sp;
            u[5] += ap * w * cp;
            u[8] -= ap * w * w * sp;
        }
        u
    };
    let record: Vec<([f64; 9], [f64; 9])> = (0..steps)
        .map(|i| {
            let (a, b) = (u(i as f64 * H), u((i + 1) as f64 * H));
            (a, std::array::from_fn(|c| (b[c] - a[c]) / H))
        })
        .collect();
    let reeving = Reeving::load(&hangoff_tests::vessel("audacia.toml")).expect("vessels/audacia.toml");
    for set in ["adjusted", "base"] {
        let model = reeving.linear_model(reeving.set(Some(set)).expect("parameter set"));
        let hm = HybridModel::from_linear(&model).expect("switching model");
        let qm = Arc::new(QuasiStaticModel::new(&hm).expect("quasi-static sheaves"));
        let q0 = static_equilibrium(&model, &DVector::zeros(9)).expect("static equilibrium");
        for friction in [false, true] {
            let options = HybridOptions { slack: true, friction, ..Default::default() };
            let mut best = f64::INFINITY;
            let (mut switches, mut slack_events, mut peak, mut min_total) = (0usize, 0usize, 0f64, f64::INFINITY);
            let (mut sticks, mut at_start) = (0usize, 0usize);
            for _ in 0..repeat {
                let mut p = QuasiStaticPropagator::new(qm.clone(), options.clone()).expect("propagator");
                p.set_state(&q0, &DVector::zeros(q0.len()), &record[0].0).expect("initial state");
                (switches, slack_events, peak, sticks, at_start) = (0, 0, 0.0, 0, 0);
                let start = Instant::now();
                for (a, du) in &record {
                    p.step(a, du, H).expect("step");
                    switches += p.last_events().len();
                    slack_events += p.last_events().iter().filter(|e| matches!(e.kind, EventKind::Slack(0))).count();
                    sticks += p.last_events().iter().filter(|e| matches!(e.kind, EventKind::Stick(_))).count();
                    at_start += p.last_events().iter().filter(|e| e.time == 0.0 && matches!(e.kind, EventKind::Stick(_))).count();
                    peak = peak.max(p.last_peak_tension().0);
                }
                best = best.min(start.elapsed().as_secs_f64());
                min_total = min_total.min(p.phi().0);
            }
            println!(
                "Audacia {set}, sea x{scale}, quasi-static sheaves, slack{}: {hours} h at {H} s steps: {:.1} ms best of {repeat} ({:.2} us/step), {switches} switches ({sticks} sticks, {at_start} of them at a communication point), rope 1 went slack {slack_events} times, peak tension {:.0} kN",
                if friction { " + friction" } else { "" },
                best * 1e3,
                best * 1e6 / steps as f64,
                peak / 1e3
            );
        }
    }
}
