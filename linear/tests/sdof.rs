//! Single-DOF mass-spring-damper against closed-form solutions derived here
//! independently of the crate (particular + homogeneous solution in physical time).

use hangoff_linear::{
    frequency_response, modes, static_equilibrium, steady_state, DampingModel, Integrator,
    LinearModel, MotionChannel, OutputRow, Propagator,
};
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

const M: f64 = 2.0;
const K: f64 = 50.0; // w = 5 rad/s
const FG: f64 = 3.0;
const B_PITCH: f64 = 40.0;
const B_PITCH_VEL: f64 = 0.0;
const B_PITCH_ACC: f64 = -1.5;

fn sdof(c: f64) -> LinearModel {
    let mut b = DMatrix::zeros(1, 9);
    b[(0, 2)] = B_PITCH;
    b[(0, 5)] = B_PITCH_VEL;
    b[(0, 8)] = B_PITCH_ACC;
    let mut x = OutputRow::zeros("x", 1);
    x.q[0] = 1.0;
    let mut force = OutputRow::zeros("force", 1);
    force.q[0] = K;
    force.qd[0] = c;
    force.u[2] = -7.0;
    LinearModel {
        dof_names: vec!["phi".into()],
        mass: DMatrix::from_element(1, 1, M),
        stiffness: DMatrix::from_element(1, 1, K),
        damping: if c == 0.0 {
            DampingModel::None
        } else {
            DampingModel::Matrix(DMatrix::from_element(1, 1, c))
        },
        gravity_force: DVector::from_element(1, FG),
        input_matrix: b,
        outputs: vec![x, force],
        ..hangoff_linear::synthetic::bare(vec![])
    }
}

fn damping_for(zeta: f64) -> f64 {
    2.0 * zeta * (K * M).sqrt()
}

/// Exact x(h), v(h) of m x'' + c x' + k x = f0 + f1 s from x(0) = x0, x'(0) = v0.
fn exact(c: f64, x0: f64, v0: f64, f0: f64, f1: f64, h: f64) -> (f64, f64) {
    let w = (K / M).sqrt();
    let zeta = c / (2.0 * (K * M).sqrt());
    let beta = f1 / K;
    let alpha = (f0 - c * beta) / K;
    let (e0, ed0) = (x0 - alpha, v0 - beta);
    let (e, ed) = if zeta < 1.0 {
        let wd = w * (1.0 - zeta * zeta).sqrt();
        let a = e0;
        let b = (ed0 + zeta * w * e0) / wd;
        let env = (-zeta * w * h).exp();
        let (s, co) = (wd * h).sin_cos();
        let e = env * (a * co + b * s);
        let ed = -zeta * w * e + env * (-a * wd * s + b * wd * co);
        (e, ed)
    } else if zeta == 1.0 {
        let a = e0;
        let b = ed0 + w * e0;
        let env = (-w * h).exp();
        (env * (a + b * h), env * (b - w * (a + b * h)))
    } else {
        let r = (zeta * zeta - 1.0).sqrt();
        let (l1, l2) = (-w * (zeta - r), -w * (zeta + r));
        let c1 = (ed0 - l2 * e0) / (l1 - l2);
        let c2 = e0 - c1;
        (
            c1 * (l1 * h).exp() + c2 * (l2 * h).exp(),
            c1 * l1 * (l1 * h).exp() + c2 * l2 * (l2 * h).exp(),
        )
    };
    (e + alpha + beta * h, ed + beta)
}

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale.max(b.abs())
}

#[test]
fn natural_frequency_and_static_deflection() {
    let m = sdof(0.0);
    let md = modes(&m.mass, &m.stiffness).unwrap();
    assert!((md.omega[0] - (K / M).sqrt()).abs() < 1e-14 * 5.0);
    assert!((md.frequencies_hz()[0] - 5.0 / (2.0 * std::f64::consts::PI)).abs() < 1e-15);
    // Mass-normalised: phi^2 m = 1.
    assert!((md.shapes[(0, 0)] * md.shapes[(0, 0)] * M - 1.0).abs() < 1e-15);
    let mut u0 = DVector::zeros(9);
    u0[2] = 0.01;
    u0[8] = 0.2;
    let q = static_equilibrium(&m, &u0).unwrap();
    let expected = (FG + B_PITCH * 0.01 + B_PITCH_ACC * 0.2) / K;
    assert!((q[0] - expected).abs() < 1e-15 * expected.abs());
}

#[test]
fn steps_match_closed_form_for_constant_and_ramp_inputs() {
    for integrator in [Integrator::Modal, Integrator::Direct] {
        for zeta in [0.0, 0.03, 0.7, 1.0, 2.5] {
            let c = damping_for(zeta);
            let mut model = sdof(c);
            if integrator == Integrator::Modal && (zeta == 0.03 || zeta == 2.5) {
                model.damping = DampingModel::Rayleigh { a: c / M, b: 0.0 };
            }
            let mut p = Propagator::new(&model, integrator, model.outputs.clone()).unwrap();
            for &h in &[0.05, 0.37, 1.0, 3.0, 40.0] {
                for (u0p, dup, u0a, dua) in [(0.02, 0.0, 0.1, 0.0), (0.01, 0.004, -0.2, 0.05)] {
                    let (x0, v0) = (0.013, -0.21);
                    p.set_physical_state(
                        &DVector::from_element(1, x0),
                        &DVector::from_element(1, v0),
                    )
                    .unwrap();
                    let mut u0 = [0.0; 9];
                    let mut du = [0.0; 9];
                    u0[2] = u0p;
                    du[2] = dup;
                    u0[8] = u0a;
                    du[8] = dua;
                    p.step(&u0, &du, h).unwrap();
                    let f0 = FG + B_PITCH * u0p + B_PITCH_ACC * u0a;
                    let f1 = B_PITCH * dup + B_PITCH_ACC * dua;
                    let (xe, ve) = exact(c, x0, v0, f0, f1, h);
                    let (q, qd) = p.physical_state();
                    let scale = x0.abs() + (f0 / K).abs() + (f1 * h / K).abs();
                    let vscale = v0.abs() + scale * (K / M).sqrt();
                    assert!(
                        rel(q[0], xe, scale) < 1e-12,
                        "{integrator:?} zeta {zeta} h {h}: x {} vs {xe} ({:e})",
                        q[0],
                        rel(q[0], xe, scale)
                    );
                    assert!(
                        rel(qd[0], ve, vscale) < 1e-12,
                        "{integrator:?} zeta {zeta} h {h}: v {} vs {ve} ({:e})",
                        qd[0],
                        rel(qd[0], ve, vscale)
                    );
                    // Output rows at the end of the step see the inputs there.
                    let mut u1 = u0;
                    u1[2] += du[2] * h;
                    u1[8] += du[8] * h;
                    let mut out = [0.0; 2];
                    p.outputs(&u1, &mut out);
                    assert!(rel(out[0], xe, scale) < 1e-12);
                    let fe = K * xe + c * ve - 7.0 * u1[2];
                    assert!(
                        rel(out[1], fe, K * scale) < 1e-11,
                        "force {} vs {fe}",
                        out[1]
                    );
                }
            }
        }
    }
}

#[test]
fn frequency_response_matches_receptance() {
    let c = damping_for(0.04);
    let model = sdof(c);
    let d = model.damping_matrix().unwrap();
    for &w in &[0.0, 1.0, 4.9, 5.0, 12.0] {
        let fr = frequency_response(&model, &d, w).unwrap();
        let pitch = fr.channel(MotionChannel::Pitch);
        let force = Complex64::new(B_PITCH - w * w * B_PITCH_ACC, w * B_PITCH_VEL);
        let h = force / Complex64::new(K - w * w * M, w * c);
        assert!(
            (pitch.phi - h).norm() < 1e-14 * h.norm(),
            "w {w}: {} vs {h}",
            pitch.phi
        );
        assert!((pitch.outputs[0] - h).norm() < 1e-14 * h.norm());
        let y = h * Complex64::new(K, w * c) - 7.0;
        assert!((pitch.outputs[1] - y).norm() < 1e-13 * y.norm());
        // Surge and heave do not drive this model.
        assert_eq!(
            fr.channel(MotionChannel::Surge).phi,
            Complex64::new(0.0, 0.0)
        );
        assert_eq!(
            fr.channel(MotionChannel::Heave).phi,
            Complex64::new(0.0, 0.0)
        );
    }
    let ss = steady_state(&model, &d, MotionChannel::Pitch, 0.02, 4.0).unwrap();
    let h =
        Complex64::new(B_PITCH - 16.0 * B_PITCH_ACC, 0.0) / Complex64::new(K - 16.0 * M, 4.0 * c);
    assert!((ss.phi.amplitude - 0.02 * h.norm()).abs() < 1e-15);
    assert!((ss.phi.phase - h.arg()).abs() < 1e-14);
    // Below resonance with light damping the response lags slightly.
    assert!(ss.phi.phase < 0.0 && ss.phi.phase > -0.5);
}

#[test]
fn undamped_resonance_is_an_error_not_a_panic() {
    let model = sdof(0.0);
    let d = DMatrix::zeros(1, 1);
    assert!(frequency_response(&model, &d, 5.0).is_err());
    assert!(frequency_response(&model, &d, -1.0).is_err());
}

#[test]
fn unrestrained_models_are_refused() {
    // Two DOFs joined by one spring and tied to nothing: K is singular.
    let mut m = sdof(0.0);
    m.dof_names = vec!["phi".into(), "alpha_1".into()];
    m.mass = DMatrix::from_row_slice(2, 2, &[M, 0.0, 0.0, 1.0]);
    m.stiffness = DMatrix::from_row_slice(2, 2, &[K, -K, -K, K]);
    m.gravity_force = DVector::from_vec(vec![FG, 0.0]);
    m.input_matrix = DMatrix::zeros(2, 9);
    m.outputs.clear();
    assert!(matches!(
        static_equilibrium(&m, &DVector::zeros(9)),
        Err(hangoff_linear::LinearError::StiffnessNotPositiveDefinite)
    ));
    for integrator in [Integrator::Modal, Integrator::Direct] {
        assert!(matches!(
            Propagator::new(&m, integrator, vec![]),
            Err(hangoff_linear::LinearError::StiffnessNotPositiveDefinite)
        ));
    }
    // Wrong input length.
    assert!(matches!(
        static_equilibrium(&sdof(0.0), &DVector::zeros(3)),
        Err(hangoff_linear::LinearError::Dimension(_))
    ));
}
