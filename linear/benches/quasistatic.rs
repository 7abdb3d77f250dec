//! The quasi-static-sheave switching model on the Audacia-sized synthetic model (45 DOFs,
//! 48 segments, 4 ropes): a 3-hour record at 1 s steps in a seaway violent enough to
//! slacken the ropes repeatedly, with slack only and with slack and friction. Prints wall
//! time (best of `HANGOFF_BENCH_REPEAT`, default 5), switches and slack events.
//!
//! `cargo bench -p hangoff-linear --bench quasistatic`; `HANGOFF_BENCH_HOURS` sets the
//! record length (default 3), `HANGOFF_BENCH_TOL` the time tolerance [s].

use std::sync::Arc;
use std::time::Instant;

use hangoff_linear::hybrid::{EventKind, HybridModel, HybridOptions};
use hangoff_linear::quasistatic::{QuasiStaticModel, QuasiStaticPropagator};
use hangoff_linear::synthetic::{chain_model, ChainSpec};
use hangoff_linear::{static_equilibrium, DampingModel};
use nalgebra::{DMatrix, DVector};

const H: f64 = 1.0;

fn main() {
    let hours: f64 = std::env::var("HANGOFF_BENCH_HOURS").ok().and_then(|s| s.parse().ok()).unwrap_or(3.0);
    let repeat: usize = std::env::var("HANGOFF_BENCH_REPEAT").ok().and_then(|s| s.parse().ok()).unwrap_or(5);
    let steps = (hours * 3600.0 / H) as usize;
    let spec = ChainSpec::default();
    let mut model = chain_model(&spec);
    // Viscous damping on every DOF, as Audacia's parameter sets have it.
    let n = model.n_dof();
    let mut d = DMatrix::zeros(n, n);
    d[(0, 0)] = 0.02 * 2.0 * (model.stiffness[(0, 0)] * model.mass[(0, 0)]).sqrt();
    for i in 1..n {
        d[(i, i)] = 0.02 * 2.0 * (model.stiffness[(i, i)] * model.mass[(i, i)]).sqrt();
    }
    model.damping = DampingModel::Matrix(d);
    model.friction_coefficient = 0.0011;
    model.bore_diameter = 0.25;
    let hm = HybridModel::from_linear(&model).unwrap();
    let qm = Arc::new(QuasiStaticModel::new(&hm).unwrap());
    let q0 = static_equilibrium(&model, &DVector::zeros(9)).unwrap();
    // Violent: pitch of 6 degrees at 7 s plus 2 degrees at 11 s (pitch accelerations up to
    // 0.1 rad/s2 unload the ropes by more than their static tension, every wave); moderate:
    // half that (the chain still goes slack at most waves: docs/performance.md).
    for (sea, scale) in [("violent", 1.0), ("moderate", 0.5)] {
        let u = |t: f64| {
            let mut u = [0.0; 9];
            for (a, w) in [(scale * 6f64.to_radians(), 2.0 * std::f64::consts::PI / 7.0), (scale * 2f64.to_radians(), 2.0 * std::f64::consts::PI / 11.0)] {
                u[2] += a * (w * t).sin();
                u[5] += a * w * (w * t).cos();
                u[8] -= a * w * w * (w * t).sin();
            }
            u
        };
        let record: Vec<([f64; 9], [f64; 9])> = (0..steps)
            .map(|i| {
                let t = i as f64 * H;
                let (a, b) = (u(t), u(t + H));
                (a, std::array::from_fn(|c| (b[c] - a[c]) / H))
            })
            .collect();
        let tol = std::env::var("HANGOFF_BENCH_TOL").ok().and_then(|s| s.parse().ok()).unwrap_or(HybridOptions::default().time_tolerance);
        for friction in [false, true] {
            let options = HybridOptions { slack: true, friction, time_tolerance: tol, ..Default::default() };
            let mut best = f64::INFINITY;
            let (mut switches, mut slack_events, mut peak) = (0usize, 0usize, 0f64);
            for _ in 0..repeat {
                let mut p = QuasiStaticPropagator::new(qm.clone(), options.clone()).unwrap();
                p.set_state(&q0, &DVector::zeros(n), &[0.0; 9]).unwrap();
                (switches, slack_events, peak) = (0, 0, 0.0);
                let start = Instant::now();
                for (a, du) in &record {
                    p.step(a, du, H).unwrap();
                    switches += p.last_events().len();
                    slack_events += p.last_events().iter().filter(|e| matches!(e.kind, EventKind::Slack(_))).count();
                    peak = peak.max(p.last_peak_tension().0);
                }
                best = best.min(start.elapsed().as_secs_f64());
            }
            println!(
                "{sea} sea, quasi-static sheaves, slack{}: {hours} h at {H} s steps: {:.1} ms best of {repeat} ({:.2} us/step), {switches} switches, {slack_events} segment slackenings, peak tension {:.0} kN",
                if friction { " + friction" } else { "" },
                best * 1e3,
                best * 1e6 / steps as f64,
                peak / 1e3
            );
        }
    }
}
