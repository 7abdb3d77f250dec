//! `hangoff::models::switching` on a model small enough for closed forms: a mass m on one
//! rope of stiffness k whose top moves down with the ship at constant speed v from static
//! equilibrium (the drop of linear/tests/hybrid.rs). The rope slackens at
//! `t_s = asin(g / (w v)) / w`, the mass flies freely for `2 v cos(w t_s) / g` (its one rope
//! slack: nothing holds it), and the rope, taking load at the relative speed
//! `v_r = v cos(w t_s)`, stretches to `g/w^2 + sqrt((g/w^2)^2 + (v_r/w)^2)` (energy balance),
//! which is the snap-load peak. Also: a step with too many switches is done in halves with
//! the same result, or is an error naming it where halving cannot separate them, and an
//! output map that does not reproduce the model's output rows is refused.
//!
//! The mass is no stinger: its rope's elongation follows the heave, which the quasi-static
//! sheave model cannot take (it is refused, naming why), so these runs use the full
//! switching model (`sheave_inertia`).

use hangoff::models::switching::{OutputMap, SwitchingModel, SwitchingOptions};
use hangoff::pipeline::MotionRecord;
use hangoff_linear::LinearModel;

const G: f64 = 9.81;
const HEAVE: usize = 1;
const M: f64 = 1000.0;
const K: f64 = 1.0e6;
const V: f64 = 0.5;

/// The hanging mass (`hangoff_linear::synthetic::hanging_mass`, DOF y, the mass's height
/// [m]; elongation z - y) with damping ratio 1e-7 (an undamped free DOF is a defective
/// system the full switching model refuses; this moves the closed-form answers by some
/// 1e-7 relative).
fn hanging_mass() -> LinearModel {
    hangoff_linear::synthetic::hanging_mass(M, K, 1e-7)
}

fn model(options: &SwitchingOptions) -> SwitchingModel {
    let lm = hanging_mass();
    let map = OutputMap::new(&lm, vec![("load_cell_rope".into(), vec![(0, 1.0)])]).unwrap();
    SwitchingModel::new(&lm, map, options).unwrap()
}

/// The ship moving down at V from t = 0, sampled every `dt` for `seconds`.
fn drop_record(dt: f64, seconds: f64) -> MotionRecord {
    let n = (seconds / dt).round() as usize + 1;
    let mut inputs = vec![vec![0.0; n]; 9];
    inputs[HEAVE] = (0..n).map(|i| -V * i as f64 * dt).collect();
    inputs[3 + HEAVE] = vec![-V; n];
    MotionRecord { t0: 0.0, dt, inputs, measured: vec![] }
}

fn closed_form() -> (f64, f64, f64) {
    let w = (K / M).sqrt();
    let ts = (G / (w * V)).asin() / w;
    let vr = V * (w * ts).cos();
    let s = G / (w * w);
    (ts, 2.0 * vr / G, K * (s + (s * s + (vr / w).powi(2)).sqrt()))
}

#[test]
fn the_dropped_mass_gives_the_closed_form_event_and_snap_peak() {
    let tol = 1e-7;
    let options = SwitchingOptions { slack: true, sheave_inertia: true, event_tolerance: tol, peak_tolerance: 1.0, ..Default::default() };
    let m = model(&options);
    let run = m.run(&drop_record(0.01, 0.5), 1, &|_, _| {}).unwrap();
    let (ts, tf, peak) = closed_form();
    // Hand values: w = 31.62 rad/s, t_s = 0.02116 s, flight 0.0799 s, peak 25.6 kN.
    assert!((ts - 0.02116).abs() < 1e-5 && (tf - 0.0799).abs() < 1e-4 && (peak - 25.6e3).abs() < 100.0, "{ts} {tf} {peak}");
    let e = &run.slack_events[0];
    assert!((e.start_s - ts).abs() < 3.0 * tol, "slack at {} vs {ts}", e.start_s);
    let end = e.end_s.unwrap();
    assert!((end - ts - tf).abs() < 4.0 * tol, "taut at {end} vs {}", ts + tf);
    assert_eq!(e.duration_s, end - e.start_s);
    // Its only rope slack: nothing holds the mass, which falls freely.
    assert!(e.all_slack && e.max_slack == 1, "{e:?}");
    assert_eq!((e.segments.clone(), e.load_cells.clone()), (vec!["segment_rope_1".to_string()], vec!["load_cell_rope".to_string()]));
    let p = e.snap_peak_n.unwrap();
    assert!((p - peak).abs() < 1e-4 * peak + 2.0, "snap peak {p} vs {peak}");
    assert_eq!(e.snap_peak_segment.as_deref(), Some("segment_rope_1"));
    // The window: one period of the only mode (2 pi / w = 0.1987 s) after retightening
    // unless the mass leaves the rope first: after retightening the elongation is
    // s + A sin(w tau - phi) with sin(phi) = s / A, zero again at w tau = pi + 2 phi.
    let w = (K / M).sqrt();
    let a = ((G / (w * w)).powi(2) + (V * (w * ts).cos() / w).powi(2)).sqrt();
    let again = (std::f64::consts::PI + 2.0 * (G / (w * w) / a).asin()) / w;
    assert!((run.snap_window_s - 2.0 * std::f64::consts::PI / w).abs() < 1e-12);
    assert!(again < run.snap_window_s, "{again}");
    assert!((e.window_end_s.unwrap() - (end + again)).abs() < 1e-5, "window end {:?} vs {}", e.window_end_s, end + again);
    assert_eq!(e.window_end_s, Some(run.slack_events[1].start_s), "the window ends where the next event starts");
    // The peak at the top of the swing, w tau - phi = pi / 2; near it the tension falls by
    // K w^2 A dtau^2 / 2, within the 1 N peak tolerance up to the dt below.
    let top = end + (std::f64::consts::PI / 2.0 + (G / (w * w) / a).asin()) / w;
    let dt = (2.0 * 1.0 / (K * w * w * a)).sqrt();
    let at = e.snap_peak_time_s.unwrap();
    assert!((at - top).abs() <= dt, "snap peak at {at} s vs the top of the swing {top} s (+- {dt} s)");
    // The mass bounces: more events, each a free fall, and every output finite; the load
    // cell reads exactly 0 at the samples inside an event.
    assert!(run.slack_events.len() >= 3 && run.slack_events.iter().all(|e| e.all_slack));
    let cell = run.output("load_cell_rope").unwrap();
    let slack = run.output("slack_segments").unwrap();
    for o in &run.outputs {
        assert!(o.values.iter().all(|v| v.is_finite()), "{}", o.name);
        assert_eq!(o.values.len(), 51);
    }
    for (i, (&c, &s)) in cell.iter().zip(slack).enumerate() {
        let t = i as f64 * 0.01;
        let inside = run.slack_events.iter().any(|e| e.start_s < t && e.end_s.is_none_or(|x| t < x));
        assert_eq!(s == 1.0, inside, "t = {t}");
        if inside {
            assert_eq!(c, 0.0, "t = {t}");
        }
    }
    // The CSV carries the same numbers.
    let csv = run.slack_events_csv();
    let first: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(first[0].parse::<f64>().unwrap(), e.start_s);
    assert_eq!(first[1].parse::<f64>().unwrap(), end);
    assert_eq!(first[6], "true");
    assert_eq!(first[7].parse::<f64>().unwrap(), p);
}

/// Heavily damped (damping ratio 3, so the mass sinks at no more than its terminal speed
/// m g / c = 5.2 cm/s), the mass is left behind by the ship moving down at V for 0.2 s,
/// catches the rope up about a second and a half later, and the tension then rises towards
/// m g without overshoot (time constant c / k = 0.19 s): no load peak within a period of
/// the undamped mode, 2 pi / w = 0.199 s, after retightening. The snap-load window follows
/// the tension until it comes down, here never: it ends with the record, and its peak is
/// the tension there, well above the one a period after retightening (where a window of one
/// period would have cut it off).
#[test]
fn an_overdamped_rope_has_its_snap_window_follow_the_tension_to_its_peak() {
    let options = SwitchingOptions { slack: true, sheave_inertia: true, peak_tolerance: 1.0, ..Default::default() };
    let lm = hangoff_linear::synthetic::hanging_mass(M, K, 3.0);
    let map = OutputMap::new(&lm, vec![("load_cell_rope".into(), vec![(0, 1.0)])]).unwrap();
    let m = SwitchingModel::new(&lm, map, &options).unwrap();
    let (dt, seconds, stop): (f64, f64, f64) = (0.01, 4.0, 0.2);
    let n = (seconds / dt).round() as usize + 1;
    let mut inputs = vec![vec![0.0; n]; 9];
    inputs[HEAVE] = (0..n).map(|i| -V * (i as f64 * dt).min(stop)).collect();
    inputs[3 + HEAVE] = (0..n).map(|i| if (i as f64 * dt) < stop { -V } else { 0.0 }).collect();
    let run = m.run(&MotionRecord { t0: 0.0, dt, inputs, measured: vec![] }, 1, &|_, _| {}).unwrap();
    assert_eq!(run.slack_events.len(), 1, "{:?}", run.slack_events);
    let e = &run.slack_events[0];
    let end = e.end_s.expect("the rope takes load again");
    assert!(end > 1.0 && end < 2.5, "retightening at {end} s");
    assert!((run.snap_window_s - 2.0 * std::f64::consts::PI / (K / M).sqrt()).abs() < 1e-12);
    // The tension at the samples after retightening rises all the way.
    let cell = run.output("load_cell_rope").unwrap();
    let after: Vec<f64> = (0..n).filter(|&i| i as f64 * dt > end).map(|i| cell[i]).collect();
    assert!(after.windows(2).all(|w| w[1] >= w[0]), "monotone rise");
    let at_period = cell[((end + run.snap_window_s) / dt).ceil() as usize];
    let last = *after.last().unwrap();
    assert!(last > 0.99 * M * G && at_period < 0.8 * last, "{at_period} at a period after retightening, {last} at the end");
    // So the window runs to the record's end and takes the tension there.
    assert_eq!(e.window_end_s, Some(seconds));
    let p = e.snap_peak_n.unwrap();
    assert!((p - last).abs() <= 1.0, "snap peak {p} vs the final tension {last}");
    assert!((e.snap_peak_time_s.unwrap() - seconds).abs() < 0.05, "{:?}", e.snap_peak_time_s);
}

#[test]
fn recording_every_few_samples_keeps_the_events_and_takes_the_peak_since_the_last_row() {
    let options = SwitchingOptions { slack: true, sheave_inertia: true, peak_tolerance: 1.0, ..Default::default() };
    let m = model(&options);
    let rec = drop_record(0.01, 0.5);
    let all = m.run(&rec, 1, &|_, _| {}).unwrap();
    let some = m.run(&rec, 5, &|_, _| {}).unwrap();
    assert_eq!(all.slack_events, some.slack_events);
    assert_eq!(some.outputs[0].values.len(), 11);
    let (pa, ps) = (all.output("peak_tension").unwrap(), some.output("peak_tension").unwrap());
    for k in 1..11 {
        let most = pa[5 * k - 4..=5 * k].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(ps[k], most, "row {k}");
        assert_eq!(some.output("load_cell_rope").unwrap()[k], all.output("load_cell_rope").unwrap()[5 * k]);
    }
}

#[test]
fn a_step_with_more_switches_than_allowed_is_done_again_in_halves_with_the_same_result() {
    // Each 0.5 s step of the first holds a slack and a taut switch (0.02 s and 0.10 s into
    // the record, and again later), one is allowed: the first step is refused and done in
    // halves down to 0.0625 s, where they fall into pieces of their own. The exact
    // propagator gives what one step with no limit gives, to the event tolerance.
    let tol = 1e-7;
    let limited = SwitchingOptions { slack: true, sheave_inertia: true, max_events_per_step: 1, event_tolerance: tol, peak_tolerance: 1.0, ..Default::default() };
    let unlimited = SwitchingOptions { max_events_per_step: 10_000, ..limited.clone() };
    let rec = drop_record(0.5, 1.0);
    let split = model(&limited).run(&rec, 1, &|_, _| {}).unwrap();
    let whole = model(&unlimited).run(&rec, 1, &|_, _| {}).unwrap();
    assert!(split.switches.len() >= 4, "{:?}", split.switches);
    assert_eq!(split.switches.len(), whole.switches.len());
    for (a, b) in split.switches.iter().zip(&whole.switches) {
        assert_eq!(a.kind, b.kind);
        assert!((a.time - b.time).abs() < 3.0 * tol, "{a:?} vs {b:?}");
    }
    // And the closed form's first slack instant and free flight, as in the one-step run.
    let (ts, tf, peak) = closed_form();
    let e = &split.slack_events[0];
    assert!((e.start_s - ts).abs() < 3.0 * tol && (e.end_s.unwrap() - ts - tf).abs() < 4.0 * tol, "{e:?}");
    assert!((e.snap_peak_n.unwrap() - peak).abs() < 1e-4 * peak + 2.0, "{e:?}");
    // The snap peaks at the same times, within the 0.35 ms that the 1 N peak tolerance
    // leaves the search near the top of a swing (linear/tests/hybrid.rs). (These windows
    // start inside steps, so their peaks come from the steps' repeated pieces; the times
    // of a step done in halves are checked in harness/src/models/switching.rs's tests.)
    assert_eq!(split.slack_events.len(), whole.slack_events.len());
    for (a, b) in split.slack_events.iter().zip(&whole.slack_events) {
        let (ta, tb) = (a.snap_peak_time_s.unwrap(), b.snap_peak_time_s.unwrap());
        assert!((ta - tb).abs() < 1e-3, "snap peak at {ta} s vs {tb} s");
    }
    for name in ["load_cell_rope", "phi", "peak_tension"] {
        let (a, b) = (split.output(name).unwrap(), whole.output(name).unwrap());
        for (k, (x, y)) in a.iter().zip(b).enumerate() {
            assert!((x - y).abs() <= 1e-6 * y.abs().max(1.0) + 1.0, "{name} at sample {k}: {x} vs {y}");
        }
    }
}

#[test]
fn a_step_that_halving_cannot_separate_is_an_error_naming_the_step_and_the_pieces() {
    // With a 5 ms tolerance pieces are not split below 0.1 s, and [0, 0.125 s] holds both
    // the slack (0.02 s) and the taut switch (0.10 s), 0.08 s apart: more than ten
    // tolerances, so not chattering, but two where one is allowed.
    let options = SwitchingOptions { slack: true, sheave_inertia: true, max_events_per_step: 1, event_tolerance: 5e-3, ..Default::default() };
    let e = model(&options).run(&drop_record(0.5, 1.0), 1, &|_, _| {}).unwrap_err().to_string();
    assert!(
        e.contains("the switching model (slack on, friction off, sheave inertia) failed in the step from t = 0 s to 0.5 s")
            && e.contains("the step is too long: more than 1 switches in one step of 0.125 s, the last 2 spread over")
            && e.contains("(not chattering) (in the piece from 0 s to 0.125 s into the step, whose start these times count from: the step was done again in halves down to pieces of 0.125 s, the shortest the time tolerance of 0.005 s allows (20 tolerances))")
            && !e.contains("take shorter steps"),
        "{e}"
    );
    // A 20 s step of the bouncing mass holds dozens of switches, one allowed: the halving
    // gives up after its most refusals, naming them.
    let options = SwitchingOptions { slack: true, sheave_inertia: true, max_events_per_step: 1, ..Default::default() };
    let e = model(&options).run(&drop_record(20.0, 20.0), 1, &|_, _| {}).unwrap_err().to_string();
    assert!(e.contains("failed in the step from t = 0 s to 20 s") && e.contains("after 32 pieces refused as too long, the most one step may take"), "{e}");
}

#[test]
fn bad_options_and_maps_are_refused() {
    let lm = hanging_mass();
    let map = || OutputMap::new(&lm, vec![("load_cell_rope".into(), vec![(0, 1.0)])]).unwrap();
    for (o, flag) in [
        (SwitchingOptions { slack: true, sheave_inertia: true, event_tolerance: -1e-6, ..Default::default() }, "--event-tolerance -1e-6: must be positive and finite"),
        (SwitchingOptions { slack: true, sheave_inertia: true, event_tolerance: f64::NAN, ..Default::default() }, "--event-tolerance NaN"),
        (SwitchingOptions { slack: true, sheave_inertia: true, peak_tolerance: 0.0, ..Default::default() }, "--peak-tolerance 0: must be a positive number of newtons"),
        // Both bad: named in the library's (and the FMU's) order, a time tolerance out of its
        // bounds after a bad peak tolerance, one not even positive before it.
        (SwitchingOptions { slack: true, event_tolerance: 0.05, peak_tolerance: -5.0, ..Default::default() }, "--peak-tolerance -5: must be a positive number of newtons"),
        (SwitchingOptions { slack: true, event_tolerance: 0.0, peak_tolerance: -5.0, ..Default::default() }, "--event-tolerance 0: must be positive and finite"),
        (SwitchingOptions { slack: true, event_tolerance: 0.05, ..Default::default() }, "--event-tolerance 0.05: must be at most 0.01 s"),
        (SwitchingOptions { slack: false, friction: false, ..Default::default() }, "needs --slack or --friction"),
    ] {
        let e = SwitchingModel::new(&lm, map(), &o).unwrap_err().to_string();
        assert!(e.contains(flag), "{e}");
    }
    // A tolerance not below the record's step.
    let m = model(&SwitchingOptions { slack: true, sheave_inertia: true, event_tolerance: 0.01, ..Default::default() });
    let e = m.run(&drop_record(0.01, 0.1), 1, &|_, _| {}).unwrap_err().to_string();
    assert!(e.contains("--event-tolerance 0.01 s: must be smaller than the step of the FL inputs (0.01 s)"), "{e}");
    // A map whose combination is not the output row.
    let e = OutputMap::new(&lm, vec![("load_cell_rope".into(), vec![(0, 2.0)])]).unwrap_err().to_string();
    assert!(e.contains("output load_cell_rope is not the combination"), "{e}");
    let e = OutputMap::new(&lm, vec![("total_force".into(), vec![(0, 1.0)])]).unwrap_err().to_string();
    assert!(e.contains("where the model has output load_cell_rope"), "{e}");
}

#[test]
fn the_quasi_static_model_refuses_a_rope_that_follows_the_heave() {
    let options = SwitchingOptions { slack: true, ..Default::default() };
    let lm = hanging_mass();
    let map = OutputMap::new(&lm, vec![("load_cell_rope".into(), vec![(0, 1.0)])]).unwrap();
    let e = format!("{:#}", SwitchingModel::new(&lm, map, &options).unwrap_err());
    assert!(e.contains("quasi-static sheaves") && e.contains("segment_rope_1's elongation depends on the ship's motion other than through phi - pitch"), "{e}");
}
