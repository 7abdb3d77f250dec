//! The quasi-static-sheave switching model against independent derivations: the matrix
//! (Guyan) condensation of the linear model, the closed form of a stinger whose ropes go
//! slack, the moment balance of slipping sheaves, and independence of the step.

use std::f64::consts::PI;
use std::sync::Arc;

use hangoff_linear::hybrid::{Bearing, EventKind, HybridModel, HybridOptions};
use hangoff_linear::quasistatic::{QuasiStaticModel, QuasiStaticPropagator};
use hangoff_linear::synthetic::{chain_model, thesis_table_7_15_damping, ChainSpec};
use hangoff_linear::{static_equilibrium, DampingModel, Integrator, LinearModel, Propagator};
use nalgebra::{DMatrix, DVector};

const PITCH: usize = 2;

/// The synthetic Audacia-like chain with viscous damping `zeta` of critical per DOF.
fn chain(cables: usize, zeta: f64) -> LinearModel {
    let spec = ChainSpec { cables, ..Default::default() };
    let mut model = chain_model(&spec);
    let n = model.n_dof();
    let mut d = DMatrix::zeros(n, n);
    for i in 0..n {
        d[(i, i)] = zeta * 2.0 * (model.stiffness[(i, i)] * model.mass[(i, i)]).sqrt();
    }
    model.damping = if zeta > 0.0 { DampingModel::Matrix(d) } else { DampingModel::None };
    model
}

fn propagator(model: &LinearModel, options: HybridOptions) -> QuasiStaticPropagator {
    let hm = HybridModel::from_linear(model).unwrap();
    QuasiStaticPropagator::new(Arc::new(QuasiStaticModel::new(&hm).unwrap()), options).unwrap()
}

/// Pitch `a sin(w t)` with its velocity and acceleration.
fn pitch(a: f64, w: f64, t: f64) -> [f64; 9] {
    let mut u = [0.0; 9];
    u[PITCH] = a * (w * t).sin();
    u[5] = a * w * (w * t).cos();
    u[8] = -a * w * w * (w * t).sin();
    u
}

fn slope(a: &[f64; 9], b: &[f64; 9], h: f64) -> [f64; 9] {
    std::array::from_fn(|c| (b[c] - a[c]) / h)
}

/// The linear model condensed by matrices: q = T phi + S u_pos with the sheaves in static
/// balance (K_ss alpha + K_sp phi = B_s u), mass and damping projected the same way, as a
/// one-DOF LinearModel for the ordinary exact propagator.
fn guyan(model: &LinearModel) -> LinearModel {
    let n = model.n_dof();
    let k = &model.stiffness;
    let kss = k.view((1, 1), (n - 1, n - 1)).into_owned();
    let lu = kss.lu();
    let t_s = lu.solve(&(-k.view((1, 0), (n - 1, 1)).into_owned())).unwrap();
    let s_s = lu.solve(&model.input_matrix.view((1, 0), (n - 1, 9)).into_owned()).unwrap();
    let mut t = DMatrix::zeros(n, 1);
    t[(0, 0)] = 1.0;
    t.view_mut((1, 0), (n - 1, 1)).copy_from(&t_s);
    let mut s = DMatrix::zeros(n, 9);
    s.view_mut((1, 0), (n - 1, 9)).copy_from(&s_s);
    let d = model.damping_matrix().unwrap();
    let (m, tt) = (&model.mass, t.transpose());
    // The sheaves follow the position inputs; their inertia and damping see those inputs'
    // acceleration and velocity columns.
    let mut b = &tt * &model.input_matrix - &tt * k * &s;
    let (ms, ds) = (&tt * m * &s, &tt * &d * &s);
    for c in 0..3 {
        b[(0, c + 6)] -= ms[(0, c)];
        b[(0, c + 3)] -= ds[(0, c)];
    }
    LinearModel {
        dof_names: vec!["phi".into()],
        mass: &tt * m * &t,
        stiffness: &tt * k * &t,
        damping: DampingModel::Matrix(&tt * &d * &t),
        gravity_force: &tt * &model.gravity_force,
        input_matrix: b,
        outputs: vec![],
        segments: vec![],
        segment_stiffness: vec![],
        sheave_contacts: vec![],
        ..model.clone()
    }
}

#[test]
fn without_switches_it_is_the_matrix_condensation_of_the_linear_model() {
    for modal in [false, true] {
        let mut model = chain(4, 0.02);
        if modal {
            model.damping = DampingModel::Modal(thesis_table_7_15_damping());
        }
        let reduced = guyan(&model);
        let mut reference = Propagator::new(&reduced, Integrator::Direct, vec![]).unwrap();
        let mut p = propagator(&model, HybridOptions { slack: true, friction: false, ..Default::default() });
        let q0 = static_equilibrium(&model, &DVector::zeros(9)).unwrap();
        p.set_state(&q0, &DVector::zeros(model.n_dof()), &[0.0; 9]).unwrap();
        let r0 = static_equilibrium(&reduced, &DVector::zeros(9)).unwrap();
        assert!((r0[0] - q0[0]).abs() < 1e-12 * q0[0].abs(), "same static rotation: {} vs {}", r0[0], q0[0]);
        reference.set_physical_state(&r0, &DVector::zeros(1)).unwrap();
        let (a, w, h) = (0.5f64.to_radians(), 2.0 * PI / 8.0, 0.1);
        let mut worst: f64 = 0.0;
        for i in 0..400 {
            // Piecewise-linear pitch with its velocity input the slope (consistent inputs:
            // the sheaves follow the pitch as it moves over the step).
            let (mut u0, mut u1) = ([0.0; 9], [0.0; 9]);
            u0[PITCH] = pitch(a, w, i as f64 * h)[PITCH];
            u1[PITCH] = pitch(a, w, (i + 1) as f64 * h)[PITCH];
            u0[5] = (u1[PITCH] - u0[PITCH]) / h;
            let mut du = slope(&u0, &u1, h);
            du[5] = 0.0;
            p.step(&u0, &du, h).unwrap();
            reference.step(&u0, &du, h).unwrap();
            assert!(p.last_events().is_empty(), "a mild pitch switches nothing");
            let (phi, _) = p.phi();
            let reference_phi = reference.physical_state().0[0];
            worst = worst.max((phi - reference_phi).abs() / (reference_phi - q0[0]).abs().max(1e-6));
        }
        assert!(worst < 1e-8, "modal {modal}: relative difference {worst:e}");
    }
}

#[test]
fn a_kicked_stinger_goes_slack_flies_and_snaps_back_as_the_closed_form_says() {
    // Undamped, no ship motion: all ropes reach zero tension at psi = 0 together.
    let model = chain(4, 0.0);
    let n = model.n_dof();
    let hm = HybridModel::from_linear(&model).unwrap();
    let mut p = propagator(&model, HybridOptions { slack: true, friction: false, time_tolerance: 1e-9, ..Default::default() });
    let q0 = static_equilibrium(&model, &DVector::zeros(9)).unwrap();
    let phi_eq = q0[0];
    // Closed form from the model's numbers: taut, each rope a spring of k_eff = 1/sum(1/k)
    // on its total elongation a psi, sheaves moving with the stinger by static balance.
    let reduced = guyan(&model);
    let (m_t, k_t) = (reduced.mass[(0, 0)], reduced.stiffness[(0, 0)]);
    let m_s = model.mass[(0, 0)];
    let k_ropes: f64 = {
        let mut total = 0.0;
        for c in 0..4 {
            let segs = &model.segments[c * 12..(c + 1) * 12];
            let ks = &model.segment_stiffness[c * 12..(c + 1) * 12];
            let a: f64 = segs.iter().zip(ks).map(|(s, k)| s.q[0] / k).sum();
            let k_eff = 1.0 / ks.iter().map(|k| 1.0 / k).sum::<f64>();
            total += k_eff * a * a;
        }
        total
    };
    let k_s = k_t - k_ropes;
    let f = model.gravity_force[0];
    assert!((phi_eq - f / k_t).abs() < 1e-9 * phi_eq.abs());
    let (w_t, w_s) = ((k_t / m_t).sqrt(), (k_s / m_s).sqrt());
    let phi_p = f / k_s;
    // A kick towards psi = 0 (the unstretched reference) large enough to get there.
    let v0 = -1.5 * phi_eq * w_t;
    let mut qd = DVector::zeros(n);
    qd[0] = v0;
    p.set_state(&q0, &qd, &[0.0; 9]).unwrap();
    let t1 = (-phi_eq * w_t / v0).asin() / w_t;
    let v1 = v0 * (w_t * t1).cos();
    let x = 2.0 * (-v1 / (w_s * phi_p)).atan();
    let x = if x < 0.0 { x + 2.0 * PI } else { x };
    let t2 = t1 + x / w_s;
    // Back on the ropes at psi = 0 with -v1: amplitude about phi_eq.
    let amp = (phi_eq * phi_eq + (v1 / w_t).powi(2)).sqrt();
    let k_eff0 = 1.0 / model.segment_stiffness[..12].iter().map(|k| 1.0 / k).sum::<f64>();
    let a0: f64 = model.segments[..12].iter().zip(&model.segment_stiffness[..12]).map(|(s, k)| s.q[0] / k).sum();
    // Into the ropes again from psi = 0: the largest stretch is |phi_eq| + amp.
    let peak_rope0 = k_eff0 * a0.abs() * (phi_eq.abs() + amp);
    let _ = hm;
    let h = 0.05;
    let (mut slack_at, mut taut_at, mut peak0) = (None, None, 0f64);
    for i in 0..((t2 + 2.0 * PI / w_t) / h) as usize {
        p.step(&[0.0; 9], &[0.0; 9], h).unwrap();
        for e in p.last_events() {
            let t = i as f64 * h + e.time;
            match e.kind {
                EventKind::Slack(0) if slack_at.is_none() => slack_at = Some(t),
                EventKind::Taut(0) if taut_at.is_none() => taut_at = Some(t),
                _ => {}
            }
        }
        if taut_at.is_some() {
            // Peak of rope 0's segments only: the ropes have different levers.
            peak0 = peak0.max(p.tensions(&[0.0; 9])[..12].iter().cloned().fold(0.0, f64::max));
        }
    }
    let (ts, tt) = (slack_at.expect("went slack"), taut_at.expect("took load again"));
    assert!((ts - t1).abs() < 1e-8, "slack at {ts} s, closed form {t1} s");
    assert!((tt - t2).abs() < 1e-8, "taut at {tt} s, closed form {t2} s");
    // Sampled every 50 ms the largest tension is a little below the peak; last_peak_tension
    // is exact.
    assert!(peak0 <= peak_rope0 * (1.0 + 1e-9) && peak0 > 0.97 * peak_rope0, "sampled peak {peak0} vs {peak_rope0}");
}

#[test]
fn the_exact_peak_is_the_closed_form_snap_load() {
    // One rope: the stinger pushed up from equilibrium at rest by the static load removed
    // (psi from phi_eq): the free vibration reaches 2 phi_eq without slack (no slack).
    let model = chain(1, 0.0);
    let mut p = propagator(&model, HybridOptions { slack: true, friction: false, ..Default::default() });
    let q0 = static_equilibrium(&model, &DVector::zeros(9)).unwrap();
    let reduced = guyan(&model);
    let w = (reduced.stiffness[(0, 0)] / reduced.mass[(0, 0)]).sqrt();
    // Start at phi = 0.5 phi_eq at rest: oscillates between 0.5 and 1.5 phi_eq.
    let mut q = q0.clone();
    for i in 0..q.len() {
        q[i] *= 0.5;
    }
    p.set_state(&q, &DVector::zeros(q.len()), &[0.0; 9]).unwrap();
    let t_eq: Vec<f64> = {
        let mut e = propagator(&model, HybridOptions::default());
        e.set_state(&q0, &DVector::zeros(q0.len()), &[0.0; 9]).unwrap();
        e.tensions(&[0.0; 9])
    };
    // One step over the whole half period and more: the peak between communication points.
    p.step(&[0.0; 9], &[0.0; 9], 1.3 * PI / w).unwrap();
    let (peak, seg) = p.last_peak_tension();
    let expected = 1.5 * t_eq[seg];
    assert!((peak - expected).abs() < 1e-9 * expected, "peak {peak} vs 1.5 x static {expected}");
    assert!(t_eq.iter().all(|&t| 1.5 * t <= peak * (1.0 + 1e-12)), "the largest segment");
    // Reached at the top of the swing, half a period in (psi' = 0 there, located to a
    // thousandth of the time tolerance).
    let at = p.last_peak_time();
    let located = 1e-3 * HybridOptions::default().time_tolerance;
    assert!((at - PI / w).abs() < 2.0 * located, "peak at {at} s, half a period is {} s", PI / w);
}

/// A friction coefficient of zero with friction on is the frictionless model, step for step
/// (it chattered at the first instant: every stick limit was zero).
#[test]
fn friction_on_with_a_zero_coefficient_is_friction_off() {
    let mut model = chain(1, 0.02);
    model.friction_coefficient = 0.0;
    let q0 = static_equilibrium(&model, &DVector::zeros(9)).unwrap();
    let run = |friction: bool| {
        let mut p = propagator(&model, HybridOptions { slack: true, friction, ..Default::default() });
        p.set_state(&q0, &DVector::zeros(q0.len()), &[0.0; 9]).unwrap();
        let mut out = Vec::new();
        // Pitch of 6 degrees at 7 s: more than the ropes' static tension unloads them.
        let w = 2.0 * PI / 7.0;
        for i in 0..60 {
            let (u0, u1) = (pitch(0.105, w, i as f64 * 0.5), pitch(0.105, w, (i + 1) as f64 * 0.5));
            p.step(&u0, &slope(&u0, &u1, 0.5), 0.5).unwrap();
            out.push((p.phi(), p.last_peak_tension().0, p.last_events().len()));
        }
        out
    };
    let (on, off) = (run(true), run(false));
    assert!(off.iter().any(|o| o.2 > 0), "the sea slackens the rope: switches to compare");
    assert_eq!(on, off);
}

/// A sheave the rope runs straight past (wrap angle 0) has no radial load and so no
/// friction moment, while its neighbours have: it turns freely, never sticks, and its
/// rope moment stays zero (T_a = T_b), through reversals and slack events alike.
#[test]
fn a_sheave_without_wrap_turns_freely_among_sheaves_with_friction() {
    // Exactly straight, and straight to the rounding of the geometry's acos (a direction
    // product a rounding below 1).
    for wrap in [0.0, 1.5e-8] {
        sheave_without_wrap(wrap);
    }
}

fn sheave_without_wrap(wrap: f64) {
    let mut model = chain(1, 0.02);
    model.friction_coefficient = 0.05;
    let free = model.sheave_contacts.len() / 2;
    model.sheave_contacts[free].wrap_angle = wrap;
    let contact = model.sheave_contacts[free].clone();
    let q0 = static_equilibrium(&model, &DVector::zeros(9)).unwrap();
    let mut p = propagator(&model, HybridOptions { slack: true, friction: true, ..Default::default() });
    p.set_state(&q0, &DVector::zeros(q0.len()), &[0.0; 9]).unwrap();
    let bearing = |p: &QuasiStaticPropagator| p.state().bearings[free];
    assert!(matches!(bearing(&p), Bearing::Slipping(_)), "free from the start: {:?}", bearing(&p));
    let w = 2.0 * PI / 7.0;
    let (mut sticks, mut others_stuck, mut slack) = (0, 0, 0);
    for i in 0..60 {
        let (u0, u1) = (pitch(0.105, w, i as f64 * 0.5), pitch(0.105, w, (i + 1) as f64 * 0.5));
        p.step(&u0, &slope(&u0, &u1, 0.5), 0.5).unwrap();
        for e in p.last_events() {
            match e.kind {
                EventKind::Stick(b) if b == free => sticks += 1,
                EventKind::Stick(_) => others_stuck += 1,
                EventKind::Slack(_) => slack += 1,
                _ => {}
            }
        }
        assert!(matches!(bearing(&p), Bearing::Slipping(_)), "step {i}: {:?}", bearing(&p));
        let t = p.tensions(&u1);
        let (ta, tb) = (t[contact.segments[0]], t[contact.segments[1]]);
        assert!((ta - tb).abs() <= 1e-9 * (ta.abs() + tb.abs()) + 1e-6, "step {i}: the free sheave holds a moment, {ta} vs {tb} N");
    }
    assert_eq!(sticks, 0, "the sheave without friction never sticks");
    assert!(others_stuck > 0 && slack > 0, "the sea reverses and slackens the rope: {others_stuck} sticks of the others, {slack} slack events");
}

#[test]
fn slipping_sheaves_hold_the_friction_ratio_and_stuck_ones_do_not_move() {
    // Friction large enough to see: fr 0.05 on a 0.25 m bore, kappa = 6.25 mm.
    let mut model = chain(1, 0.02);
    model.friction_coefficient = 0.05;
    let kappa = 0.05 * 0.25 / 2.0;
    let r = 0.9;
    let mut p = propagator(&model, HybridOptions { slack: true, friction: true, ..Default::default() });
    let q0 = static_equilibrium(&model, &DVector::zeros(9)).unwrap();
    p.set_state(&q0, &DVector::zeros(q0.len()), &[0.0; 9]).unwrap();
    // A pitch far too small to overcome friction: nothing slips, no sheave turns.
    let tiny = 1e-9;
    for i in 0..20 {
        let (u0, u1) = (pitch(tiny, 1.0, i as f64 * 0.1), pitch(tiny, 1.0, (i + 1) as f64 * 0.1));
        p.step(&u0, &slope(&u0, &u1, 0.1), 0.1).unwrap();
        assert!(p.last_events().is_empty(), "{:?}", p.last_events());
    }
    let q = p.q();
    assert!((1..q.len()).all(|i| q[i] == q0[i]), "stuck sheaves keep their angle");
    assert!(p.state().bearings.iter().all(|b| *b == Bearing::Stuck));
    // A slow large pitch ramp: every sheave slips; across each the tensions keep the ratio
    // of its moment balance r (T_in - T_out) = -sigma kappa (T_in + T_out) (wrap pi).
    let rate = 0.5f64.to_radians();
    let (mut u0, mut du) = ([0.0; 9], [0.0; 9]);
    du[PITCH] = rate;
    u0[5] = rate;
    for _ in 0..10 {
        p.step(&u0, &du, 0.2).unwrap();
        u0[PITCH] += 0.2 * rate;
    }
    let st = p.state();
    let tension = p.tensions(&u0);
    let qd = p.qd();
    let mut slipping = 0;
    for (b, contact) in st.bearings.iter().zip(&model.sheave_contacts) {
        let (ta, tb) = (tension[contact.segments[0]], tension[contact.segments[1]]);
        // Segment j's row has -r on the sheave before it (g[first + j - 1] -= r) and +r on
        // the one after: the rope's moment the bearing holds is lambda = r T_a - r T_b.
        let lambda = r * (ta - tb);
        match *b {
            Bearing::Slipping(sigma) => {
                slipping += 1;
                let balance = lambda + f64::from(sigma) * kappa * (ta + tb);
                assert!(balance.abs() < 1e-9 * ta, "sheave {}: {balance}", contact.dof);
                assert!(f64::from(sigma) * qd[contact.dof] > 0.0, "turns in its slip direction");
            }
            Bearing::Stuck => {
                assert!(lambda.abs() <= kappa * (ta + tb) * (1.0 + 1e-9), "sheave {} held beyond the limit", contact.dof);
                assert_eq!(qd[contact.dof], 0.0);
            }
        }
    }
    // Inner sheaves see levers 0.7 % apart, below the 1.4 % (2 kappa / r) friction holds:
    // some slip, not all.
    assert!(slipping >= 2 && slipping < model.sheave_contacts.len(), "{slipping} slipping: {:?}", st.bearings);
    // Reverse the ramp: at the turn every slipping sheave sticks (and none turns on).
    let before: Vec<Bearing> = st.bearings.clone();
    du[PITCH] = -rate;
    u0[5] = -rate;
    p.step(&u0, &du, 0.2).unwrap();
    let stuck: Vec<usize> = p.last_events().iter().filter_map(|e| match e.kind { EventKind::Stick(b) => Some(b), _ => None }).collect();
    let was_slipping: Vec<usize> = (0..before.len()).filter(|&b| before[b] != Bearing::Stuck).collect();
    assert_eq!(stuck, was_slipping, "events {:?}", p.last_events());
}

#[test]
fn results_do_not_depend_on_the_communication_step() {
    let model = chain(4, 0.02);
    let run = |h: f64, friction: bool| {
        let mut p = propagator(&model, HybridOptions { slack: true, friction, time_tolerance: 1e-9, ..Default::default() });
        let q0 = static_equilibrium(&model, &DVector::zeros(9)).unwrap();
        p.set_state(&q0, &DVector::zeros(q0.len()), &[0.0; 9]).unwrap();
        let (a, w) = (6f64.to_radians(), 2.0 * PI / 7.0);
        let mut events = Vec::new();
        let mut peak: f64 = 0.0;
        let n = (30.0 / h).round() as usize;
        for i in 0..n {
            // The same piecewise-linear pitch (knots every second) for both step sizes.
            let knot = |t: f64| {
                let k = t.floor();
                let (p0, p1) = (pitch(a, w, k), pitch(a, w, k + 1.0));
                let mut u: [f64; 9] = std::array::from_fn(|c| p0[c] + (t - k) * (p1[c] - p0[c]));
                u[5] = p1[PITCH] - p0[PITCH];
                u[8] = 0.0;
                u
            };
            let t = i as f64 * h;
            let (u0, u1) = (knot(t), knot(t + h - 1e-12));
            let du = slope(&u0, &u1, h - 1e-12);
            p.step(&u0, &du, h).unwrap();
            events.extend(p.last_events().iter().filter(|e| matches!(e.kind, EventKind::Slack(0) | EventKind::Taut(0))).map(|e| (t + e.time, e.kind)));
            peak = peak.max(p.last_peak_tension().0);
        }
        (events, peak, p.phi().0)
    };
    for friction in [false, true] {
        let (e1, p1, phi1) = run(1.0, friction);
        let (e2, p2, phi2) = run(0.1, friction);
        assert!(!e1.is_empty(), "the record slackens the ropes");
        assert_eq!(e1.len(), e2.len(), "friction {friction}: same switches");
        for (a, b) in e1.iter().zip(&e2) {
            assert_eq!(a.1, b.1);
            assert!((a.0 - b.0).abs() < 1e-6, "friction {friction}: {a:?} vs {b:?}");
        }
        assert!((p1 - p2).abs() < 1e-6 * p1, "peaks {p1} vs {p2}");
        assert!((phi1 - phi2).abs() < 1e-9, "final phi {phi1} vs {phi2}");
    }
}

/// The full switching model and the quasi-static one of `model` with slack ropes (and
/// friction as asked), both at its static equilibrium at rest.
fn both_models(model: &LinearModel, friction: bool) -> (hangoff_linear::hybrid::HybridPropagator, QuasiStaticPropagator, DVector<f64>) {
    let hm = Arc::new(HybridModel::from_linear(model).unwrap());
    let options = HybridOptions { slack: true, friction, peak_tolerance: 10.0, ..Default::default() };
    let mut full = hangoff_linear::hybrid::HybridPropagator::new(hm.clone(), options.clone()).unwrap();
    let mut qs = QuasiStaticPropagator::new(Arc::new(QuasiStaticModel::new(&hm).unwrap()), options).unwrap();
    let q0 = static_equilibrium(model, &DVector::zeros(9)).unwrap();
    full.set_state(&q0, &DVector::zeros(q0.len()), &[0.0; 9]).unwrap();
    qs.set_state(&q0, &DVector::zeros(q0.len()), &[0.0; 9]).unwrap();
    (full, qs, q0)
}

/// The quasi-static sheaves against the full switching model (every sheave's inertia kept,
/// [`hangoff_linear::hybrid::HybridPropagator`]) on one rope of the chain, slack only, in a
/// pitch that slackens it every wave. The sheave modes (some 10 Hz) are far above the
/// stinger's (0.3 Hz), so the two must agree closely on when the rope goes slack and takes
/// load again and on the stinger's motion; the snap peak differs by the sheaves' own
/// vibration, which the quasi-static model leaves out. Prints the differences (docs/hybrid.md).
#[test]
fn quasi_static_sheaves_agree_with_the_full_switching_model() {
    let model = chain(1, 0.05);
    let (mut full, mut qs, q0) = both_models(&model, false);
    let (a, w, h) = (20f64.to_radians(), 2.0 * PI / 7.0, 0.1);
    let (mut slack_full, mut slack_qs) = (Vec::new(), Vec::new());
    let (mut peak_full, mut peak_qs, mut dphi, mut phi_range): (f64, f64, f64, f64) = (0.0, 0.0, 0.0, 0.0);
    for i in 0..(21.0 / h) as usize {
        let t = i as f64 * h;
        let (u0, u1) = (pitch(a, w, t), pitch(a, w, t + h));
        let du = slope(&u0, &u1, h);
        full.step(&u0, &du, h).unwrap();
        qs.step(&u0, &du, h).unwrap();
        // The rope is slack when its dead-end (load-cell) segment is.
        let last = model.segments.len() - 1;
        slack_full.extend(full.last_events().iter().filter(|e| e.kind == EventKind::Slack(last)).map(|e| t + e.time));
        slack_qs.extend(qs.last_events().iter().filter(|e| e.kind == EventKind::Slack(last)).map(|e| t + e.time));
        peak_full = peak_full.max(full.last_peak_tension().0);
        peak_qs = peak_qs.max(qs.last_peak_tension().0);
        dphi = dphi.max((full.q()[0] - qs.phi().0).abs());
        phi_range = phi_range.max((full.q()[0] - q0[0]).abs());
    }
    eprintln!("slack at {slack_full:?} (full) vs {slack_qs:?} (quasi-static); peak {peak_full:.0} vs {peak_qs:.0} N; max |dphi| {dphi:e} of {phi_range:e} rad");
    assert!(slack_full.len() >= 2, "the pitch slackens the rope every wave");
    assert_eq!(slack_full.len(), slack_qs.len());
    for (f, q) in slack_full.iter().zip(&slack_qs) {
        assert!((f - q).abs() < 0.02 * 7.0, "slack at {f} s (full) vs {q} s");
    }
    assert!(dphi < 0.05 * phi_range, "stinger motion differs by {dphi:e} of {phi_range:e} rad");
    // The snap peaks differed by 4.6 % (8.61 against 8.21 MN, docs/hybrid.md): twice that
    // is the most the sheaves' own vibration may add.
    assert!((peak_full - peak_qs).abs() < 0.10 * peak_full, "peaks {peak_full} vs {peak_qs}");
}

#[test]
fn hours_of_a_violent_sea_with_friction_run_through_every_turn() {
    // The chain bench's violent sea (pitch 6 degrees at 7 s plus 2 at 11 s, the ropes
    // slack at every wave, thousands of turns of psi): the state just after a turn has
    // psi' within the time tolerance of zero with either sign, and a sheave can slip on
    // from there; the next stretch must move on, not stop at the same turn again (which
    // chattered past the switch limit within a step).
    let mut model = chain(4, 0.02);
    model.friction_coefficient = 0.0011;
    model.bore_diameter = 0.25;
    let mut p = propagator(&model, HybridOptions { slack: true, friction: true, ..Default::default() });
    let q0 = static_equilibrium(&model, &DVector::zeros(9)).unwrap();
    p.set_state(&q0, &DVector::zeros(q0.len()), &[0.0; 9]).unwrap();
    let u = |t: f64| {
        let (a, b) = (pitch(6f64.to_radians(), 2.0 * PI / 7.0, t), pitch(2f64.to_radians(), 2.0 * PI / 11.0, t));
        std::array::from_fn::<f64, 9, _>(|c| a[c] + b[c])
    };
    let (mut most, mut slack, mut sticks) = (0, 0, 0);
    for i in 0..3 * 3600 {
        let (a, b) = (u(i as f64), u(i as f64 + 1.0));
        p.step(&a, &slope(&a, &b, 1.0), 1.0).unwrap_or_else(|e| panic!("step {i}: {e}"));
        let ev = p.last_events();
        most = most.max(ev.len());
        slack += ev.iter().filter(|e| matches!(e.kind, EventKind::Slack(0))).count();
        sticks += ev.iter().filter(|e| matches!(e.kind, EventKind::Stick(_))).count();
        assert!(p.phi().0.is_finite() && p.last_peak_tension().0.is_finite(), "step {i}");
    }
    // Slack at every wave, bearings sticking at every turn, and no step near chattering.
    assert!(slack > 3 * 3600 / 11 && sticks > 3 * 3600, "{slack} slack events, {sticks} sticks");
    assert!(most < 1000, "a step with {most} switches");
}

/// One rope of the synthetic chain with friction (fr 0.01: the inner sheaves slip and stick
/// as the pitch turns) under pitch `amplitude` [deg] at 7 s, inputs piecewise linear over
/// `sample` [s]: the full model and the quasi-static one, each fed the same inputs with
/// steps of `h`. Returns per model the bearing switches and the dead-end segment's slack
/// switches (absolute times), and the largest |phi - phi0|, the largest difference between
/// the two in phi and in the dead-end tension, and the range of that tension.
fn friction_run(amplitude: f64, sample: f64, h: f64, t_end: f64) -> (Vec<(f64, EventKind)>, Vec<(f64, EventKind)>, [f64; 4]) {
    let mut model = chain(1, 0.05);
    model.friction_coefficient = 0.01;
    let (mut full, mut qs, q0) = both_models(&model, true);
    let (a, w) = (amplitude.to_radians(), 2.0 * PI / 7.0);
    let (mut ev_full, mut ev_qs) = (Vec::new(), Vec::new());
    let mut worst = [0.0f64; 4];
    let last = model.segments.len() - 1;
    let n = (t_end / h).round() as usize;
    for i in 0..n {
        let t = i as f64 * h;
        // The sample interval this step lies in, and the inputs at the step's start on it.
        let k = (t / sample + 1e-9).floor();
        let (s0, s1) = (pitch(a, w, k * sample), pitch(a, w, (k + 1.0) * sample));
        let du = slope(&s0, &s1, sample);
        let u0: [f64; 9] = std::array::from_fn(|c| s0[c] + (t - k * sample) * du[c]);
        let u1: [f64; 9] = std::array::from_fn(|c| u0[c] + h * du[c]);
        full.step(&u0, &du, h).unwrap_or_else(|e| panic!("full model, step at {t} s: {e}"));
        qs.step(&u0, &du, h).unwrap();
        let kept = |e: &&hangoff_linear::hybrid::Event| matches!(e.kind, EventKind::Stick(_) | EventKind::Slip(..)) || e.kind == EventKind::Slack(last) || e.kind == EventKind::Taut(last);
        ev_full.extend(full.last_events().iter().filter(kept).map(|e| (t + e.time, e.kind)));
        ev_qs.extend(qs.last_events().iter().filter(kept).map(|e| (t + e.time, e.kind)));
        let (phi_full, phi_qs) = (full.q()[0], qs.phi().0);
        let (t_full, t_qs) = (full.tensions(&u1)[last], qs.tensions(&u1)[last]);
        worst[0] = worst[0].max((phi_full - q0[0]).abs());
        worst[1] = worst[1].max((phi_full - phi_qs).abs());
        worst[2] = worst[2].max((t_full - t_qs).abs());
        worst[3] = worst[3].max(t_full.abs());
    }
    (ev_full, ev_qs, worst)
}

/// The full model with friction on a rope of several sheaves: a sheave that has just
/// started slipping has its velocity guard at zero with zero slope. Rounding of the modal
/// sum made it "reverse" at once, then slip on the same way, hundreds of times at the same
/// instant (the chattering limit within the first 0.1 s). It must run through the waves,
/// and as an exact method give the same switches whatever the communication step.
#[test]
fn the_full_model_with_friction_slips_and_sticks_without_chattering_whatever_the_step() {
    let (coarse, _, _) = friction_run(5.0, 0.5, 0.5, 7.0);
    let (fine, _, _) = friction_run(5.0, 0.5, 0.05, 7.0);
    let slips = coarse.iter().filter(|e| matches!(e.1, EventKind::Slip(..))).count();
    let sticks = coarse.iter().filter(|e| matches!(e.1, EventKind::Stick(_))).count();
    assert!(slips >= 10 && sticks >= 5, "stick-slip in a wave: {slips} slips, {sticks} sticks");
    assert_eq!(coarse.len(), fine.len(), "same switches at 0.5 s and 0.05 s steps");
    let tol = HybridOptions::default().time_tolerance;
    for (c, f) in coarse.iter().zip(&fine) {
        assert_eq!(c.1, f.1, "same switch in the same order");
        assert!((c.0 - f.0).abs() <= 2.0 * tol, "{c:?} vs {f:?}");
    }
}

/// With friction the quasi-static sheaves and the full model agree on the stinger (the
/// sheaves' inertia is some 1e-7 of the stinger's) to the 5 % they agree to without
/// friction, and under a pitch that only turns the bearings (5 degrees) on the load-cell
/// tension to within the stick-slip pattern's differences (the full model's sheaves take
/// time to follow the rope, so they stick at other instants, and a stuck sheave's angle
/// carries the difference on). Under a pitch that slackens the rope every wave (20
/// degrees) the full model runs through every slack event and retightening with friction
/// on (a pattern with sheaves on slack segments had its zero eigenvalues split by rounding
/// and was refused as defective), and the two see the same slack events, as without
/// friction. Inputs sampled at 0.1 s: at 0.5 s the kinks of the pitch shake the full
/// model's sheaves into a fourth slack event (docs/hybrid.md). Prints the differences.
#[test]
fn with_friction_quasi_static_sheaves_agree_with_the_full_model() {
    for amplitude in [5.0, 20.0] {
        let (full, qs, [phi_range, dphi, dt, t_range]) = friction_run(amplitude, 0.1, 0.1, 21.0);
        let count = |ev: &[(f64, EventKind)]| ev.iter().filter(|e| matches!(e.1, EventKind::Stick(_))).count();
        let slack = |ev: &[(f64, EventKind)]| ev.iter().filter(|e| matches!(e.1, EventKind::Slack(_))).map(|e| e.0).collect::<Vec<_>>();
        let (slack_full, slack_qs) = (slack(&full), slack(&qs));
        eprintln!(
            "pitch {amplitude} deg: sticks {} (full) vs {} (quasi-static); slack at {slack_full:?} vs {slack_qs:?}; max |dphi| {dphi:e} of {phi_range:e} rad; dead-end tension within {dt:.0} of {t_range:.0} N",
            count(&full),
            count(&qs)
        );
        assert!(count(&full) > 0 && count(&qs) > 0, "pitch {amplitude}: bearings stick in both");
        assert!(dphi < 0.05 * phi_range, "pitch {amplitude}: stinger motion differs by {dphi:e} of {phi_range:e} rad");
        if amplitude < 10.0 {
            assert!(dt < 0.15 * t_range, "pitch {amplitude}: dead-end tension differs by {dt} of {t_range} N");
        } else {
            // Three waves in 21 s, each slackening the rope.
            assert!(slack_full.len() >= 3, "pitch {amplitude}: slack at {slack_full:?}");
            assert_eq!(slack_full.len(), slack_qs.len(), "pitch {amplitude}: slack at {slack_full:?} vs {slack_qs:?}");
            for (f, q) in slack_full.iter().zip(&slack_qs) {
                assert!((f - q).abs() < 0.02 * 7.0, "slack at {f} s (full) vs {q} s");
            }
        }
    }
}

/// A step far longer than the stinger's period: the stinger, given a constant heave
/// acceleration from rest, settles at the static equilibrium of that input over 1000 s
/// (some 300 damped periods walked), and a step of 1e9 s is refused with a reason instead
/// of walking its half-periods one by one (until 2026-12-23 they were first listed in
/// memory, and such a step aborted the FMU's host for lack of it).
#[test]
fn a_step_of_hours_settles_and_one_of_decades_is_refused() {
    let model = chain(4, 0.02);
    let mut u = [0.0; 9];
    u[7] = -3.0;
    let q0 = static_equilibrium(&model, &DVector::zeros(9)).unwrap();
    let settled = static_equilibrium(&model, &DVector::from_column_slice(&u)).unwrap();
    assert!((settled[0] - q0[0]).abs() > 1e-4, "the input moves the equilibrium: {} vs {}", settled[0], q0[0]);
    for slack in [true, false] {
        let options = HybridOptions { slack, friction: !slack, ..Default::default() };
        let mut p = propagator(&model, options.clone());
        p.set_state(&q0, &DVector::zeros(q0.len()), &u).unwrap();
        p.step(&u, &[0.0; 9], 1000.0).unwrap();
        let (phi, rate) = p.phi();
        if slack {
            // No friction: the sheaves are free and the equilibrium is the linear model's.
            assert!((phi - settled[0]).abs() < 1e-9 * settled[0].abs().max(1e-3), "phi {phi} against the static {}", settled[0]);
        }
        assert!(rate.abs() < 1e-9, "at rest after 1000 s: {rate}");
        let mut p = propagator(&model, options);
        p.set_state(&q0, &DVector::zeros(q0.len()), &u).unwrap();
        let e = p.step(&u, &[0.0; 9], 1e9).unwrap_err().to_string();
        assert!(e.contains("half-periods of the stinger's oscillation") && e.contains("take shorter steps"), "{e}");
    }
}

/// The largest tension of a step is at least every tension the step passes through, also
/// at a coarse time tolerance, where the switch states resolved at the step's start can
/// move the tensions at the same psi (a stick limit within the tolerance of zero slips
/// its sheave) and psi may then move away from that largest one at once. Each step is
/// compared with the tension 1 ns into the same step taken from its saved state.
#[test]
fn the_peak_of_a_step_holds_the_tensions_right_after_its_start() {
    let mut model = chain(4, 0.02);
    model.friction_coefficient = 0.5;
    model.bore_diameter = 0.25;
    let options = HybridOptions { slack: true, friction: true, time_tolerance: 1e-2, ..Default::default() };
    let mut p = propagator(&model, options.clone());
    let mut probe = propagator(&model, options);
    let q0 = static_equilibrium(&model, &DVector::zeros(9)).unwrap();
    p.set_state(&q0, &DVector::zeros(q0.len()), &[0.0; 9]).unwrap();
    // Pitch piecewise linear between knots 5 s apart on 6 deg at 7 s plus 2 deg at 11 s,
    // stepped every 0.01 s.
    let f = |t: f64| 6f64.to_radians() * (2.0 * PI * t / 7.0).sin() + 2f64.to_radians() * (2.0 * PI * t / 11.0).sin();
    let (h, knot) = (0.01, 5.0);
    let mut events = 0usize;
    for i in 0..3000 {
        let t = i as f64 * h;
        let k = (t / knot + 1e-9).floor();
        let s = (f((k + 1.0) * knot) - f(k * knot)) / knot;
        let mut u = [0.0; 9];
        u[PITCH] = f(k * knot) + (t - k * knot) * s;
        u[5] = s;
        let mut du = [0.0; 9];
        du[PITCH] = s;
        let saved = p.state();
        p.step(&u, &du, h).unwrap();
        events += p.last_events().len();
        let peak = p.last_peak_tension().0;
        probe.restore_state(&saved, &u).unwrap();
        probe.step(&u, &du, 1e-9).unwrap();
        let u1: [f64; 9] = std::array::from_fn(|c| u[c] + 1e-9 * du[c]);
        let at_start = probe.tensions(&u1).into_iter().fold(f64::NEG_INFINITY, f64::max);
        // Within 1 ns the tension moves by far less than a newton.
        assert!(at_start <= peak + 1.0, "step at {t} s: {at_start} N 1 ns in, peak {peak} N");
    }
    assert!(events > 1000, "the bearings stick and slip: {events} switches");
}

/// The chord friction mode (`FrictionMode::Chord`) on the 4-rope chain at the thesis's
/// roller-bearing friction (0.0011) in a pitch that turns psi every second or two and
/// keeps the ropes taut, against the exact mode:
/// - the record misses by less than half of what friction moves it (RMS over every
///   segment and communication point, against the frictionless run: the chord keeps
///   what friction does at both ends of every turn, exactly; measured a third);
/// - switches at a fraction of the instants (each instant a restart of the stinger's
///   closed form: the cost);
/// - a state saved on a chord continues bit for bit once restored;
/// - with friction off the mode changes nothing.
#[test]
fn the_chord_mode_keeps_most_of_what_friction_does_with_a_fraction_of_the_switches() {
    use hangoff_linear::hybrid::FrictionMode;
    let mut model = chain(4, 0.02);
    model.friction_coefficient = 0.0011;
    let q0 = static_equilibrium(&model, &DVector::zeros(9)).unwrap();
    let u = |t: f64| {
        let (a, b) = (pitch(0.9f64.to_radians(), 2.0 * PI / 7.0, t), pitch(0.3f64.to_radians(), 2.0 * PI / 3.0, t));
        std::array::from_fn::<f64, 9, _>(|c| a[c] + b[c])
    };
    let steps = 600;
    let start = |friction: bool, friction_mode: FrictionMode| {
        let mut p = propagator(&model, HybridOptions { slack: true, friction, friction_mode, ..Default::default() });
        p.set_state(&q0, &DVector::zeros(q0.len()), &u(0.0)).unwrap();
        p
    };
    let run = |p: &mut QuasiStaticPropagator, from: usize, to: usize| {
        let (mut tensions, mut instants, mut slack, mut on_chord) = (Vec::new(), 0, 0, None);
        for i in from..to {
            let (a, b) = (u(i as f64), u(i as f64 + 1.0));
            p.step(&a, &slope(&a, &b, 1.0), 1.0).unwrap_or_else(|e| panic!("step {i}: {e}"));
            let ev = p.last_events();
            instants += ev.windows(2).filter(|w| w[1].time != w[0].time).count() + usize::from(!ev.is_empty());
            slack += ev.iter().filter(|e| matches!(e.kind, EventKind::Slack(_))).count();
            tensions.push(p.tensions(&b));
            if on_chord.is_none() && p.state().rope_chord.iter().any(Option::is_some) {
                on_chord = Some((i + 1, p.state()));
            }
        }
        (tensions, instants, slack, on_chord)
    };
    let rms = |x: &[Vec<f64>], y: &[Vec<f64>]| (x.iter().zip(y).flat_map(|(a, b)| a.iter().zip(b).map(|(p, q)| (p - q).powi(2))).sum::<f64>() / (x.len() * x[0].len()) as f64).sqrt();
    let (none, _, _, _) = run(&mut start(false, FrictionMode::Exact), 0, steps);
    let (exact, exact_instants, slack, _) = run(&mut start(true, FrictionMode::Exact), 0, steps);
    let mut chord = start(true, FrictionMode::Chord);
    let (chorded, chord_instants, _, saved) = run(&mut chord, 0, steps);
    let (friction_effect, chord_error) = (rms(&exact, &none), rms(&chorded, &exact));
    eprintln!("friction moves the tensions by {friction_effect:.0} N RMS, the chord mode misses by {chord_error:.0} N; switches at {exact_instants} instants exact, {chord_instants} on chords");
    assert_eq!(slack, 0, "a sea that keeps the ropes taut (where slack snaps, records part at them)");
    assert!(friction_effect > 1e3, "friction matters in this sea: {friction_effect} N RMS");
    assert!(chord_error < 0.5 * friction_effect, "the chord mode is {chord_error} N RMS from the exact record, friction's effect {friction_effect} N");
    assert!(chord_instants * 3 < exact_instants, "switches at {chord_instants} instants on chords, {exact_instants} exact");
    // Saved on a chord, restored into a fresh propagator: the same record bit for bit.
    let (at, state) = saved.expect("a rope went onto a chord");
    let mut restored = start(true, FrictionMode::Chord);
    restored.restore_state(&state, &u(at as f64)).unwrap();
    let (again, _, _, _) = run(&mut restored, at, steps);
    let bits = |r: &[Vec<f64>]| r.iter().flatten().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&again), bits(&chorded[at..]), "restored at step {at}");
    // A chord saved is refused where the propagator has no chords.
    let err = start(true, FrictionMode::Exact).restore_state(&state, &u(at as f64)).unwrap_err();
    assert!(err.to_string().contains("chord"), "{err}");
    // Friction off: the mode is immaterial.
    let (none_chord, _, _, _) = run(&mut start(false, FrictionMode::Chord), 0, steps);
    assert_eq!(bits(&none_chord), bits(&none));
}

/// Friction whose moment per newton exceeds the sheaves' lever (coefficient 10 on the
/// 0.25 m bore: kappa 1.25 m against r 0.9 m) holds any tension ratio: after a turn no
/// bearing ever slips again, and there is no chord to the other slipping state. The mode
/// is refused at set-up, naming the rope; so is the full model (it follows friction
/// exactly).
#[test]
fn the_chord_mode_is_refused_where_a_turn_never_slips_through_and_for_the_full_model() {
    use hangoff_linear::hybrid::FrictionMode;
    let mut model = chain(1, 0.02);
    model.friction_coefficient = 10.0;
    let hm = HybridModel::from_linear(&model).unwrap();
    let options = HybridOptions { slack: true, friction: true, friction_mode: FrictionMode::Chord, ..Default::default() };
    let err = QuasiStaticPropagator::new(Arc::new(QuasiStaticModel::new(&hm).unwrap()), options.clone()).unwrap_err().to_string();
    assert!(err.contains("chord friction mode") && err.contains("rope over sheave DOF 1"), "{err}");
    model.friction_coefficient = 0.0011;
    let hm = Arc::new(HybridModel::from_linear(&model).unwrap());
    let err = hangoff_linear::hybrid::HybridPropagator::new(hm, options).unwrap_err().to_string();
    assert!(err.contains("quasi-static sheaves"), "{err}");
}
