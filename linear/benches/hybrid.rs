//! The slack/friction model on an Audacia-sized synthetic model (45 DOFs, 48 segments,
//! thesis table 7.15 modal damping): a 3-hour record at 1 s steps in a seaway violent
//! enough to slacken the ropes repeatedly, with slack only and with slack and friction.
//! Prints wall time, switches and slack events. Not a criterion bench: one run of a
//! 3-hour record is the figure of interest.
//!
//! `cargo bench -p hangoff-linear --bench hybrid` runs one minute of record by default:
//! the 3-hour record (`HANGOFF_BENCH_HOURS=3`) is far beyond reach of this method on a
//! model of this size (docs/performance.md). `HANGOFF_BENCH_TRACE=1` prints every step,
//! `HANGOFF_BENCH_PEAK_TOL` sets the peak tolerance [N]. A step the propagator refuses as
//! too long (with friction, its bound of search work) is done again in halves from the
//! state before it, as `hangoff run` does (harness/src/models/switching.rs; without its
//! cap of 32 refusals a step); the time of the refused attempts counts.

use std::sync::Arc;
use std::time::Instant;

use hangoff_linear::hybrid::{Event, EventKind, HybridModel, HybridOptions, HybridPropagator, SHORTEST_PIECE_TOLERANCES};
use hangoff_linear::synthetic::{chain_model, thesis_table_7_15_damping, ChainSpec};
use hangoff_linear::{static_equilibrium, DampingModel, LinearError};
use nalgebra::DVector;

const H: f64 = 1.0;

/// What one step did, gathered over its pieces.
#[derive(Default)]
struct StepOutcome {
    /// Switches, their times from the step's start [s].
    events: Vec<Event>,
    /// The largest segment tension [N].
    peak: f64,
    /// Pieces refused as too long and done again in halves.
    halvings: usize,
}

/// The part [a, b] [s] of the step of inputs `u0 + s du`, in halves where it is refused as
/// too long, gathered into `out`.
fn step_in_pieces(p: &mut HybridPropagator, u0: &[f64; 9], du: &[f64; 9], a: f64, b: f64, out: &mut StepOutcome) -> Result<(), LinearError> {
    let ua: [f64; 9] = std::array::from_fn(|c| u0[c] + a * du[c]);
    let (q, qd, pattern) = (p.q().clone(), p.qd().clone(), p.pattern().clone());
    match p.step(&ua, du, b - a) {
        Ok(()) => {
            out.events.extend(p.last_events().iter().map(|e| Event { time: a + e.time, kind: e.kind }));
            out.peak = out.peak.max(p.last_peak_tension().0);
            Ok(())
        }
        Err(LinearError::StepTooLong(_)) if (b - a) / 2.0 >= SHORTEST_PIECE_TOLERANCES * p.options().time_tolerance => {
            p.restore_state(&q, &qd, pattern)?;
            out.halvings += 1;
            let mid = a + (b - a) / 2.0;
            step_in_pieces(p, u0, du, a, mid, out)?;
            step_in_pieces(p, u0, du, mid, b, out)
        }
        Err(e) => Err(e),
    }
}

fn main() {
    let hours: f64 = std::env::var("HANGOFF_BENCH_HOURS").ok().and_then(|s| s.parse().ok()).unwrap_or(1.0 / 60.0);
    let steps = (hours * 3600.0 / H) as usize;
    let spec = ChainSpec::default();
    let mut model = chain_model(&spec);
    model.damping = DampingModel::Modal(thesis_table_7_15_damping());
    model.friction_coefficient = 0.0011;
    model.bore_diameter = 0.25;
    let hm = Arc::new(HybridModel::from_linear(&model).unwrap());
    let q0 = static_equilibrium(&model, &DVector::zeros(9)).unwrap();
    // Pitch of 6 degrees at 7 s plus 2 degrees at 11 s: pitch accelerations up to 0.1
    // rad/s2 unload the ropes by more than their static tension.
    let u = |t: f64| {
        let mut u = [0.0; 9];
        for (a, w) in [(6f64.to_radians(), 2.0 * std::f64::consts::PI / 7.0), (2f64.to_radians(), 2.0 * std::f64::consts::PI / 11.0)] {
            u[2] += a * (w * t).sin();
            u[5] += a * w * (w * t).cos();
            u[8] -= a * w * w * (w * t).sin();
        }
        u
    };
    for friction in [false, true] {
        let options = HybridOptions { slack: true, friction, max_events_per_step: std::env::var("HANGOFF_BENCH_MAX_EVENTS").ok().and_then(|s| s.parse().ok()).unwrap_or(10_000), peak_tolerance: std::env::var("HANGOFF_BENCH_PEAK_TOL").ok().and_then(|s| s.parse().ok()).unwrap_or(100.0), ..Default::default() };
        let mut p = HybridPropagator::new(hm.clone(), options).unwrap();
        p.set_state(&q0, &DVector::zeros(q0.len()), &[0.0; 9]).unwrap();
        let (mut switches, mut slack_events, mut peak, mut splits) = (0usize, 0usize, 0f64, 0usize);
        let start = Instant::now();
        for i in 0..steps {
            let t = i as f64 * H;
            let (a, b) = (u(t), u(t + H));
            let du: [f64; 9] = std::array::from_fn(|c| (b[c] - a[c]) / H);
            let t0 = Instant::now();
            let mut step = StepOutcome::default();
            step_in_pieces(&mut p, &a, &du, 0.0, H, &mut step).unwrap();
            if std::env::var("HANGOFF_BENCH_TRACE").is_ok() {
                eprintln!("step {i}: {:.1} ms, {} events, {} halvings, {} patterns, slack {}", t0.elapsed().as_secs_f64() * 1e3, step.events.len(), step.halvings, p.patterns_built(), p.pattern().n_slack());
            }
            switches += step.events.len();
            slack_events += step.events.iter().filter(|e| matches!(e.kind, EventKind::Slack(_))).count();
            peak = peak.max(step.peak);
            splits += step.halvings;
        }
        let wall = start.elapsed().as_secs_f64();
        println!(
            "slack{}: {hours} h at {H} s steps: {:.1} ms ({:.0}x real time, {:.2} us/step), {switches} switches, {slack_events} segments went slack, {} patterns decomposed, {splits} steps halved, peak tension {:.0} kN",
            if friction { " + friction" } else { "" },
            wall * 1e3,
            hours * 3600.0 / wall,
            wall * 1e6 / steps as f64,
            p.patterns_built(),
            peak / 1e3
        );
    }
}
