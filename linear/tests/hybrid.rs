//! The slack/friction model against closed-form answers.

use std::f64::consts::PI;
use std::sync::Arc;

use hangoff_linear::hybrid::{
    BearingFriction, Event, EventKind, HybridModel, HybridOptions, HybridPropagator,
};
use hangoff_linear::synthetic;
use hangoff_linear::{DampingModel, LinearModel, OutputRow, Propagator, Integrator};
use nalgebra::{DMatrix, DVector};

const G: f64 = 9.81;
const SURGE: usize = 0;
const HEAVE: usize = 1;

/// The mass on one rope of `hangoff_linear::synthetic::hanging_mass` (damping ratio 1e-7
/// changes the closed-form answers by some 1e-7 relative) and its segment stiffnesses.
fn hanging_mass(m: f64, k: f64, zeta: f64) -> (LinearModel, Vec<f64>) {
    let model = synthetic::hanging_mass(m, k, zeta);
    let ks = model.segment_stiffness.clone();
    (model, ks)
}

fn start(model: &LinearModel, k: &[f64], options: HybridOptions, bearings: Vec<BearingFriction>) -> HybridPropagator {
    let hm = HybridModel::new(model, model.gravity_force.clone(), k, bearings).unwrap();
    HybridPropagator::new(Arc::new(hm), options).unwrap()
}

/// Run `t_end` seconds of the ship moving down at `v` from rest in steps of `h`; events
/// with absolute times, and the largest tension seen and when.
fn drop_run(h: f64, t_end: f64, tol: f64) -> (Vec<Event>, (f64, f64)) {
    let (m, k, v) = (1000.0, 1.0e6, 0.5);
    let (model, ks) = hanging_mass(m, k, 1e-7);
    let options = HybridOptions { slack: true, time_tolerance: tol, peak_tolerance: 1.0, ..Default::default() };
    let mut p = start(&model, &ks, options, Vec::new());
    let q0 = DVector::from_element(1, -m * G / k);
    p.set_state(&q0, &DVector::zeros(1), &[0.0; 9]).unwrap();
    let mut events = Vec::new();
    let mut peak = (0.0, 0.0);
    let n = (t_end / h).round() as usize;
    for i in 0..n {
        let t0 = i as f64 * h;
        let mut u = [0.0; 9];
        u[HEAVE] = -v * t0;
        u[3 + HEAVE] = -v;
        let mut du = [0.0; 9];
        du[HEAVE] = -v;
        p.step(&u, &du, h).unwrap();
        events.extend(p.last_events().iter().map(|e| Event { time: e.time + t0, kind: e.kind }));
        if p.last_peak_tension().0 > peak.0 {
            peak = (p.last_peak_tension().0, t0 + p.last_peak_time());
        }
    }
    (events, peak)
}

/// Closed forms (ship moving down at v from static equilibrium): the rope slackens at
/// t_s = asin(g / (w v)) / w, the mass flies freely (rope slack while v cos(w t_s) tau >
/// g tau^2 / 2) for tau_f = 2 v cos(w t_s) / g, and the rope, taking load at the relative
/// speed v cos(w t_s), stretches to g/w^2 + sqrt((g/w^2)^2 + (v cos(w t_s)/w)^2) (energy
/// balance of the mass on the rope under gravity), the largest stretch a time
/// `(pi - atan(v cos(w t_s) / (w g/w^2))) / w` after it took load (where the stretch
/// `g/w^2 (1 - cos w tau) + v cos(w t_s)/w sin w tau` stops growing).
fn drop_closed_form() -> (f64, f64, f64, f64) {
    let (m, k, v) = (1000.0f64, 1.0e6f64, 0.5f64);
    let w = (k / m).sqrt();
    let ts = (G / (w * v)).asin() / w;
    let vr = v * (w * ts).cos();
    let tf = 2.0 * vr / G;
    let s = G / (w * w);
    let peak = k * (s + (s * s + (vr / w).powi(2)).sqrt());
    let t_peak = ts + tf + (PI - (vr / (w * s)).atan()) / w;
    (ts, tf, peak, t_peak)
}

#[test]
fn a_dropped_rope_slackens_flies_and_snaps_as_the_closed_form_says() {
    let (ts, tf, peak, t_peak) = drop_closed_form();
    let tol = 1e-7;
    let (events, (seen_peak, seen_at)) = drop_run(0.05, 0.25, tol);
    assert!(events.len() >= 2, "{events:?}");
    assert_eq!(events[0].kind, EventKind::Slack(0));
    assert_eq!(events[1].kind, EventKind::Taut(0));
    // The located times sit just past the switch, within the tolerance (plus the 1e-7
    // damping ratio's effect, some 1e-9 s here).
    assert!((events[0].time - ts).abs() < 3.0 * tol, "slack at {} vs {ts}", events[0].time);
    assert!((events[1].time - events[0].time - tf).abs() < 3.0 * tol, "flight {} vs {tf}", events[1].time - events[0].time);
    assert!((seen_peak - peak).abs() < 1e-4 * peak + 2.0, "peak {seen_peak} vs {peak}");
    // Near its top the tension falls by k w^2 A dt^2 / 2 (A the swing's amplitude, 16 mm):
    // within the 1 N peak tolerance for dt up to 0.35 ms, so the search may place it that
    // far from the top.
    let amplitude = peak / 1.0e6 - 9.81e-3;
    let dt = (2.0 * 1.0 / (1.0e6 * 1.0e3 * amplitude)).sqrt();
    assert!((seen_at - t_peak).abs() <= dt, "peak at {seen_at} s vs {t_peak} s (+- {dt} s)");
}

#[test]
fn a_coarse_time_tolerance_still_finds_every_switch() {
    // At 5 ms the final bracket of a switch (64 tolerances, 0.32 s) holds a whole free
    // flight of the mass (0.08 s) and more: the search must still find the slack and taut
    // switches in order, each within the tolerance of where a fine tolerance puts it.
    let tol = 5e-3;
    let (reference, _) = drop_run(0.01, 3.0, 1e-7);
    assert!(reference.len() > 10, "the mass bounces repeatedly: {reference:?}");
    for h in [0.25, 1.0] {
        let (events, _) = drop_run(h, 3.0, tol);
        let kinds = |e: &[Event]| e.iter().map(|e| e.kind).collect::<Vec<_>>();
        assert_eq!(kinds(&events), kinds(&reference), "{h} s steps");
        for (a, b) in events.iter().zip(&reference) {
            assert!((a.time - b.time).abs() < 2.0 * tol, "{h} s steps: {a:?} vs {b:?}");
        }
    }
}

#[test]
fn switch_times_and_peaks_do_not_depend_on_the_communication_step() {
    let tol = 1e-6;
    let (coarse, (peak_coarse, _)) = drop_run(1.0, 3.0, tol);
    let (fine, (peak_fine, _)) = drop_run(0.01, 3.0, tol);
    assert!(coarse.len() > 10, "the mass bounces repeatedly: {coarse:?}");
    assert_eq!(coarse.len(), fine.len());
    for (a, b) in coarse.iter().zip(&fine) {
        assert_eq!(a.kind, b.kind);
        assert!((a.time - b.time).abs() < 2.0 * tol, "{a:?} vs {b:?}");
    }
    assert!((peak_coarse - peak_fine).abs() < 2.0, "{peak_coarse} vs {peak_fine}");
}

/// A sheave (inertia J, radius R) between two ropes of stiffness k whose far ends the ship
/// moves by s_a (surge) and s_b (heave): T_a = k (s_a + R alpha), T_b = k (s_b - R alpha),
/// rope moment R (T_b - T_a), radial load T_a + T_b = k (s_a + s_b) whatever alpha is.
fn sheave(j: f64, r: f64, k: f64) -> (LinearModel, Vec<f64>) {
    let mut ta = OutputRow::zeros("segment_a_1", 1);
    ta.q[0] = k * r;
    ta.u[SURGE] = k;
    let mut tb = OutputRow::zeros("segment_b_1", 1);
    tb.q[0] = -k * r;
    tb.u[HEAVE] = k;
    let mut b = DMatrix::zeros(1, 9);
    b[(0, SURGE)] = -k * r;
    b[(0, HEAVE)] = k * r;
    let model = LinearModel {
        dof_names: vec!["alpha_1".into()],
        mass: DMatrix::from_element(1, 1, j),
        stiffness: DMatrix::from_element(1, 1, 2.0 * k * r * r),
        damping: DampingModel::None,
        gravity_force: DVector::zeros(1),
        input_matrix: b,
        outputs: vec![],
        segments: vec![ta, tb],
        ..synthetic::bare(vec![k, k])
    };
    (model, vec![k, k])
}

/// Run a sheave held still by the ropes' pretension; returns alpha after every step and
/// the events with absolute times.
fn sheave_run(moment_over_limit: f64, t_end: f64, h: f64) -> (Vec<f64>, Vec<Event>, f64, f64) {
    sheave_run_with(0.01, moment_over_limit * 0.01 * 2000.0, t_end, h)
}

/// [`sheave_run`] with friction moment per tension `kappa` [m] and rope moment `moment`
/// [N m] on the sheave at rest; the angle it returns is [`sheave_run`]'s, the limit of
/// kappa = 0.01 over the rope stiffness (20 N m / K_r), whatever `kappa` is.
fn sheave_run_with(kappa: f64, moment: f64, t_end: f64, h: f64) -> (Vec<f64>, Vec<Event>, f64, f64) {
    let (j, r, k) = (5.0, 0.5, 1.0e5);
    let (model, ks) = sheave(j, r, k);
    // Pretension 1 kN per rope (s_a + s_b = 0.02 m): limit kappa N = 20 N m for
    // kappa = 0.01.
    let n_load = 2000.0;
    let limit = 0.01 * n_load;
    // Rope moment R k (s_b - s_a).
    let diff = moment / (r * k);
    let (sa, sb) = (0.5 * (n_load / k - diff), 0.5 * (n_load / k + diff));
    let options = HybridOptions { slack: false, friction: true, time_tolerance: 1e-9, ..Default::default() };
    let bearing = BearingFriction { dof: 0, segments: [0, 1], moment_per_tension: kappa };
    let mut p = start(&model, &ks, options, vec![bearing]);
    let mut u = [0.0; 9];
    u[SURGE] = sa;
    u[HEAVE] = sb;
    p.set_state(&DVector::zeros(1), &DVector::zeros(1), &u).unwrap();
    let mut alpha = Vec::new();
    let mut events = Vec::new();
    for i in 0..(t_end / h).round() as usize {
        p.step(&u, &[0.0; 9], h).unwrap();
        events.extend(p.last_events().iter().map(|e| Event { time: e.time + i as f64 * h, kind: e.kind }));
        alpha.push(p.q()[0]);
    }
    let stiffness = 2.0 * k * r * r;
    let omega = (stiffness / j).sqrt();
    (alpha, events, limit / stiffness, omega)
}

#[test]
fn a_sheave_below_the_friction_limit_does_not_move() {
    let (alpha, events, _, _) = sheave_run(0.9, 5.0, 0.1);
    assert!(events.is_empty(), "{events:?}");
    assert!(alpha.iter().all(|&a| a == 0.0), "{alpha:?}");
}

/// A bearing without a friction moment (a rope running straight past, or a coefficient of
/// zero) turns freely with friction on: from rest under a rope moment M it swings about
/// M / K_r as the frictionless sheave does, alpha = M / K_r (1 - cos w t), through every
/// zero of its speed without a switch (it stopped at each to find a zero stick limit and
/// "slip" the other way).
#[test]
fn a_sheave_without_a_friction_moment_turns_freely() {
    let moment = 80.0;
    let (alpha, events, unit, omega) = sheave_run_with(0.0, moment, 2.0, 0.01);
    assert!(events.is_empty(), "{events:?}");
    // unit = 20 N m / K_r, so M / K_r = 4 unit.
    let amplitude = moment / 20.0 * unit;
    assert!(2.0 > 2.0 * PI / omega, "the run spans more than one period: its speed turns");
    for (i, a) in alpha.iter().enumerate() {
        let t = (i + 1) as f64 * 0.01;
        let expected = amplitude * (1.0 - (omega * t).cos());
        assert!((a - expected).abs() < 1e-9 * amplitude, "t = {t}: {a} vs {expected}");
    }
}

#[test]
fn a_sheave_above_the_limit_moves_as_a_coulomb_oscillator_and_sticks_in_the_dead_band() {
    // Rope moment 4 kappa N on a sheave at rest with rope stiffness K_r = 2 k R^2: it slips
    // forward about the shifted centre (M - kappa N)/K_r for half a period pi/w, reaching
    // 2 (M - kappa N)/K_r = 6 kappa N/K_r; there the rope moment M - K_r alpha = -2 kappa N
    // exceeds the limit, so it slips back about (M + kappa N)/K_r for another half period to
    // 4 kappa N/K_r, where the rope moment is 0 and the bearing holds it for good.
    let (alpha, events, unit, omega) = sheave_run(4.0, 2.0, 0.01);
    let half = PI / omega;
    let kinds: Vec<_> = events.iter().map(|e| e.kind).collect();
    assert_eq!(kinds, vec![EventKind::Slip(0, 1), EventKind::Slip(0, -1), EventKind::Stick(0)], "{events:?}");
    assert!(events[0].time.abs() < 1e-12);
    assert!((events[1].time - half).abs() < 1e-8, "{} vs {half}", events[1].time);
    assert!((events[2].time - 2.0 * half).abs() < 1e-8, "{} vs {}", events[2].time, 2.0 * half);
    let last = *alpha.last().unwrap();
    assert!((last - 4.0 * unit).abs() < 1e-9 * unit.max(1e-12) + 1e-12, "{last} vs {}", 4.0 * unit);
    // Slipping forward, alpha = 3 kappa N/K_r (1 - cos w t): the rope moment minus the
    // friction limit accelerates it.
    let first_t = 0.01;
    let expected = 3.0 * unit * (1.0 - (omega * first_t).cos());
    assert!((alpha[0] - expected).abs() < 1e-9 * expected, "{} vs {expected}", alpha[0]);
}

/// With nothing going slack the switching model is the linear model: compare with the
/// exact linear propagator on a small damped model.
#[test]
fn without_switches_the_hybrid_propagator_is_the_linear_one() {
    let (model, ks) = hanging_mass(1000.0, 1.0e6, 0.02);
    let mut lin = Propagator::new(&model, Integrator::Direct, model.segments.clone()).unwrap();
    let mut hyb = start(&model, &ks, HybridOptions::default(), Vec::new());
    let q0 = DVector::from_element(1, -1000.0 * G / 1.0e6);
    lin.set_physical_state(&q0, &DVector::zeros(1)).unwrap();
    hyb.set_state(&q0, &DVector::zeros(1), &[0.0; 9]).unwrap();
    for i in 0..200 {
        let t = i as f64 * 0.05;
        let mut u = [0.0; 9];
        u[HEAVE] = 0.002 * (3.0 * t).sin();
        let mut du = [0.0; 9];
        du[HEAVE] = (0.002 * (3.0 * (t + 0.05)).sin() - u[HEAVE]) / 0.05;
        lin.step(&u, &du, 0.05).unwrap();
        hyb.step(&u, &du, 0.05).unwrap();
        assert!(hyb.last_events().is_empty());
        let (q, qd) = lin.physical_state();
        assert!((q[0] - hyb.q()[0]).abs() < 1e-12 * q0[0].abs(), "{} vs {}", q[0], hyb.q()[0]);
        assert!((qd[0] - hyb.qd()[0]).abs() < 1e-9, "{} vs {}", qd[0], hyb.qd()[0]);
    }
}

#[test]
fn the_peak_is_found_to_the_peak_tolerance_also_at_a_coarse_time_tolerance() {
    // A mass on a taut rope released 5 mm above static equilibrium vibrates freely (no
    // switch in 0.2 s): its largest tension is m g + k A, half a period (0.099 s) in (the
    // next maximum, 0.298 s in, is outside the step).
    let (m, k, a) = (1000.0, 1.0e6, 5e-3);
    let exact = m * G + k * a;
    for tol in [1e-2, 5e-3, 1e-6] {
        let (model, ks) = hanging_mass(m, k, 1e-7);
        let options = HybridOptions { slack: true, time_tolerance: tol, peak_tolerance: 1.0, ..Default::default() };
        let mut p = start(&model, &ks, options, Vec::new());
        p.set_state(&DVector::from_element(1, -m * G / k + a), &DVector::zeros(1), &[0.0; 9]).unwrap();
        p.step(&[0.0; 9], &[0.0; 9], 0.2).unwrap();
        assert!(p.last_events().is_empty(), "{:?}", p.last_events());
        let peak = p.last_peak_tension().0;
        assert!((p.last_peak_time() - PI * (m / k).sqrt()).abs() < 1e-3, "at {} s", p.last_peak_time());
        // Attained, so at most the exact value (the 1e-7 damping ratio takes some 1e-4 N
        // off it), and within the peak tolerance below it.
        assert!(peak <= exact + 1e-3 && peak >= exact - 1.0, "time tolerance {tol}: peak {peak} vs {exact}");
    }
}

#[test]
fn a_coarse_time_tolerance_does_not_engage_a_stiff_rope_late() {
    // A mass 2 mm above its static equilibrium on a stiff rope (k = 1e7 N/m, static
    // stretch 0.98 mm) falls freely 1.02 mm, hits the rope at v = sqrt(2 g s0) and
    // stretches it to g/w^2 + sqrt((g/w^2)^2 + (v/w)^2) (energy balance): 27 019 N. A
    // retightening placed up to a time tolerance late lets the mass into the rope by v tol
    // before the rope engages (1.4 mm at 10 ms: up to 14 kN more; 74 N more measured when
    // the zero was located to the tolerance itself), so the switch is located well inside
    // the tolerance: to the 1 N peak tolerance here.
    let (m, k) = (1000.0f64, 1.0e7f64);
    let w = (k / m).sqrt();
    let s = G / (w * w);
    let v = (2.0 * G * (2e-3 - s)).sqrt();
    let exact = k * (s + (s * s + (v / w).powi(2)).sqrt());
    assert!((exact - 27_019.0).abs() < 1.0, "{exact}");
    for (tol, h) in [(1e-2, 0.3f64), (1e-2, 0.05), (5e-3, 0.3), (1e-7, 0.3)] {
        let (model, ks) = hanging_mass(m, k, 1e-7);
        let options = HybridOptions { slack: true, time_tolerance: tol, peak_tolerance: 1.0, ..Default::default() };
        let mut p = start(&model, &ks, options, Vec::new());
        p.set_state(&DVector::from_element(1, -s + 2e-3), &DVector::zeros(1), &[0.0; 9]).unwrap();
        let mut first_peak = 0.0f64;
        let mut t = 0.0;
        // Up to the first retightening's largest stretch (the fall takes 14.4 ms, the
        // swing to the largest stretch some 20 ms more), before the mass leaves the rope.
        while t < 0.06 - 1e-12 {
            p.step(&[0.0; 9], &[0.0; 9], h.min(0.06 - t)).unwrap();
            first_peak = first_peak.max(p.last_peak_tension().0);
            t += h.min(0.06 - t);
        }
        assert!((first_peak - exact).abs() < 2.0, "tolerance {tol}, steps {h} s: snap {first_peak} N vs {exact} N");
    }
}
