//! The thesis's verification cases (section 7.7) and the FMU's numerical contract, run on
//! this build's vessel (default: Audacia): through the exported FMI functions where the
//! standard offers the means, through the model's Rust interface where a test needs a
//! state the standard cannot set (free vibration, harmonic runs started on their steady
//! state).

mod common;

use common::*;
use hangoff_fmu::fmi2::{CoSimModel, Experiment, Status};
use hangoff_fmu::{generated, Fmu};
use hangoff_linear::frequency::{steady_state, MotionChannel, SteadyState};
use hangoff_linear::statics::static_equilibrium;
use hangoff_linear::LinearModel;
use nalgebra::DVector;

fn params() -> Vec<f64> {
    generated::PARAMETERS.iter().map(|p| p.start).collect()
}

fn model(damping_name: &str) -> LinearModel {
    generated::linear_model(&params(), damping(damping_name))
}

fn var_index(name: &str) -> usize {
    generated::VARIABLES
        .iter()
        .position(|v| v.name == name)
        .unwrap()
}

/// Relative difference, against a scale.
fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale.abs().max(f64::MIN_POSITIVE)
}

/// The model driven through its Rust interface (the same code the C symbols call).
struct Direct {
    m: Fmu,
    t: f64,
}

impl Direct {
    fn new(damping_model: i32, integrator: i32, inputs: &[(usize, f64)]) -> Direct {
        let mut m = Fmu::new();
        m.set_integer(var_index("damping_model"), damping_model);
        m.set_integer(var_index("integrator"), integrator);
        m.enter_initialization(&Experiment::default()).unwrap();
        for &(i, v) in inputs {
            m.set_real(i, v);
        }
        m.exit_initialization().unwrap();
        Direct { m, t: 0.0 }
    }
    fn set_input(&mut self, i: usize, v: f64, slope: f64) {
        self.m.set_real(i, v);
        self.m.set_input_derivative(i, 1, slope);
    }
    fn step(&mut self, h: f64) {
        self.m.do_step(self.t, h).unwrap();
        self.t += h;
    }
    fn get(&mut self, name: &str) -> f64 {
        self.m.update_outputs().unwrap();
        self.m.get_real(var_index(name))
    }
}

#[test]
fn constant_inputs_stay_exactly_at_the_static_equilibrium() {
    let offsets = [(vr("surge"), 1.5), (vr("heave"), -2.0), (vr("pitch"), 0.01)];
    for integrator in [1, 2] {
        for inputs in [&[][..], &offsets[..]] {
            let mut s = Slave::started("static", damping("modal"), integrator, inputs);
            let outs = output_vrs();
            let y0 = s.get_many(&outs);
            // The initial outputs are those of the static equilibrium (thesis eq. 7.66).
            let lm = model("modal");
            let mut u = DVector::zeros(9);
            for &(r, v) in inputs {
                u[r as usize] = v;
            }
            let q = static_equilibrium(&lm, &u).unwrap();
            let qd = DVector::zeros(lm.n_dof());
            for (k, row) in lm.outputs.iter().enumerate() {
                let expect = row.eval(&q, &qd, &u);
                assert!(
                    rel(y0[k], expect, expect) < 1e-9,
                    "{}: {} vs {expect}",
                    row.name,
                    y0[k]
                );
            }
            // The Real outputs end with phi, min_tension, peak_tension.
            assert!(rel(y0[outs.len() - 3], q[0], q[0]) < 1e-12, "phi");
            let min_t = lm
                .segments
                .iter()
                .map(|r| r.eval(&q, &qd, &u))
                .fold(f64::INFINITY, f64::min);
            assert!(rel(y0[outs.len() - 2], min_t, min_t) < 1e-9, "min_tension");
            // The linear path: the largest segment tension at the point.
            let max_t = lm
                .segments
                .iter()
                .map(|r| r.eval(&q, &qd, &u))
                .fold(f64::NEG_INFINITY, f64::max);
            assert!(rel(y0[outs.len() - 1], max_t, max_t) < 1e-9, "peak_tension");
            assert!(min_t > 0.0, "every rope is in tension at rest");
            for _ in 0..100 {
                assert_eq!(s.step(1.0), Status::Ok);
            }
            let y = s.get_many(&outs);
            for (k, name) in output_names().iter().enumerate() {
                assert!(
                    rel(y[k], y0[k], y0[k]) < 1e-10,
                    "integrator {integrator}, {name} drifted: {} -> {}",
                    y0[k],
                    y[k]
                );
            }
        }
    }
}

#[test]
fn free_vibration_from_1_1_times_the_static_state_decays_to_it() {
    for (damping_name, integrator) in [("modal", 2), ("modal", 1), ("viscous", 1)] {
        let mut d = Direct::new(damping(damping_name), integrator, &[]);
        let (q_s, _) = d.m.state().unwrap();
        let phi_s = q_s[0];
        let n = q_s.len();
        d.m.set_state(&(&q_s * 1.1), &DVector::zeros(n)).unwrap();
        let mut crossings = 0;
        let mut last = 0.1 * phi_s;
        let h = 0.02;
        for k in 0..(400.0 / h) as usize {
            d.step(h);
            if k < 1000 {
                let dev = d.get("phi") - phi_s;
                if dev * last < 0.0 {
                    crossings += 1;
                }
                last = dev;
            }
        }
        // Underdamped (modal, 5 %): phi swings through its equilibrium (thesis figure 7.10)
        // twice per period of the first mode's damped frequency f1 sqrt(1 - zeta^2), give
        // or take the one the start may add or the end cut off; then it settles. The base
        // case's viscous D2 overdamps the stinger DOF.
        if damping_name == "modal" {
            let model = d.m.linear_model().unwrap();
            let m = hangoff_linear::modes::modes(&model.mass, &model.stiffness).unwrap();
            let f_d = m.frequencies_hz()[0] * (1.0f64 - 0.05 * 0.05).sqrt();
            let expected = 2.0 * f_d * 20.0;
            assert!(
                (crossings as f64 - expected).abs() <= 1.0,
                "{damping_name}: phi crossed its equilibrium {crossings} times in 20 s, {expected:.1} expected"
            );
        }
        let (q, qd) = d.m.state().unwrap();
        let dev = (&q - &q_s).amax() / q_s.amax();
        assert!(
            dev < 1e-6,
            "{damping_name}/{integrator}: still {dev:e} away from equilibrium after 400 s"
        );
        assert!(
            qd.amax() < 1e-6 * q_s.amax(),
            "velocities have not died out"
        );
    }
    // Without damping the swing does not decay: the exact propagator keeps the energy about
    // the equilibrium, 1/2 qd' M qd + 1/2 dq' K dq with dq = q - q_s, at its start value
    // 1/2 (0.1 q_s)' K (0.1 q_s), to rounding, over 200 s (20 000 steps).
    let mut d = Direct::new(damping("none"), 2, &[]);
    let (q_s, _) = d.m.state().unwrap();
    d.m.set_state(&(&q_s * 1.1), &DVector::zeros(q_s.len()))
        .unwrap();
    let model = d.m.linear_model().unwrap().clone();
    let energy = |q: &DVector<f64>, qd: &DVector<f64>| {
        let dq = q - &q_s;
        0.5 * qd.dot(&(&model.mass * qd)) + 0.5 * dq.dot(&(&model.stiffness * &dq))
    };
    let e0 = energy(&(&q_s * 1.1), &DVector::zeros(q_s.len()));
    for _ in 0..20_000 {
        d.step(0.01);
    }
    let (q, qd) = d.m.state().unwrap();
    let e = energy(&q, &qd);
    assert!((e - e0).abs() < 1e-9 * e0, "undamped energy {e} against {e0} at the start");
    assert!(0.5 * qd.dot(&(&model.mass * &qd)) > 1e-3 * e0, "still swinging (kinetic energy {:e})", 0.5 * qd.dot(&(&model.mass * &qd)));
}

/// Run pitch `a sin(w t)` from its steady state for `periods` periods with `per_period`
/// piecewise-linear steps (chords through the sine's samples: exact for the FMU, but a
/// chord differs from the sine by O((w h)^2), amplified in the forces, which are small
/// differences of large rope terms), comparing phi, the load cells and total_force with the
/// exact steady state; returns the largest error relative to each output's amplitude.
fn harmonic_run(
    damping_name: &str,
    integrator: i32,
    a: f64,
    w: f64,
    per_period: usize,
    periods: usize,
) -> (f64, SteadyState) {
    let lm = model(damping_name);
    let dmat = lm.damping_matrix().unwrap();
    let ss = steady_state(&lm, &dmat, MotionChannel::Pitch, a, w).unwrap();
    let h = 2.0 * std::f64::consts::PI / w / per_period as f64;
    let (v0, s0) = pitch_chord(a, w, 0.0, h);
    let mut d = Direct::new(
        damping(damping_name),
        integrator,
        &[(2, v0[0]), (5, v0[1]), (8, v0[2])],
    );
    // Static state for zero input plus the steady-state harmonic part at t = 0.
    let q_s = static_equilibrium(&lm, &DVector::zeros(9)).unwrap();
    let q0 = DVector::from_iterator(
        lm.n_dof(),
        ss.dofs
            .iter()
            .enumerate()
            .map(|(i, hm)| q_s[i] + hm.amplitude * hm.phase.sin()),
    );
    let qd0 = DVector::from_iterator(
        lm.n_dof(),
        ss.dofs.iter().map(|hm| hm.amplitude * w * hm.phase.cos()),
    );
    d.m.set_state(&q0, &qd0).unwrap();
    let qd = DVector::zeros(lm.n_dof());
    let u0 = DVector::zeros(9);
    let statics: Vec<f64> = lm.outputs.iter().map(|r| r.eval(&q_s, &qd, &u0)).collect();
    let mut worst: f64 = 0.0;
    for k in 0..per_period * periods {
        let t = k as f64 * h;
        let (v, sl) = if k == 0 {
            (v0, s0)
        } else {
            pitch_chord(a, w, t, h)
        };
        d.set_input(2, v[0], sl[0]);
        d.set_input(5, v[1], sl[1]);
        d.set_input(8, v[2], sl[2]);
        d.step(h);
        let t1 = t + h;
        let phi_e = q_s[0] + ss.phi.at(w, t1);
        let e_phi = rel(d.get("phi"), phi_e, ss.phi.amplitude);
        if std::env::var_os("HANGOFF_DEBUG").is_some() && k % (per_period / 8) == 0 {
            println!(
                "t={t1:.4} phi {:.6e} expect {:.6e} err {e_phi:.2e}",
                d.get("phi"),
                phi_e
            );
        }
        worst = worst.max(e_phi);
        for (j, row) in lm.outputs.iter().enumerate() {
            let e = statics[j] + ss.outputs[j].at(w, t1);
            let err = rel(d.get(&row.name), e, ss.outputs[j].amplitude);
            if std::env::var_os("HANGOFF_DEBUG").is_some() && k % (per_period / 8) == 0 {
                println!(
                    "   {} {:.6e} expect {:.6e} err {err:.2e}",
                    row.name,
                    d.get(&row.name),
                    e
                );
            }
            worst = worst.max(err);
        }
    }
    (worst, ss)
}

#[test]
fn harmonic_pitch_far_below_the_first_mode_is_quasi_static() {
    // Thesis test 2: A = 0.7 deg, w = 0.007 rad/s.
    let a = 0.7f64.to_radians();
    for integrator in [1, 2] {
        let (err, ss) = harmonic_run("modal", integrator, a, 0.007, 4000, 1);
        // Measured 5.7e-5 (the chords and the force's amplification of them).
        assert!(
            err < 2e-4,
            "integrator {integrator}: FMU vs steady state {err:e}"
        );
        // ... and the steady state is the static answer to the instantaneous pitch.
        let lm = model("modal");
        let mut u = DVector::zeros(9);
        let q0 = static_equilibrium(&lm, &u).unwrap();
        u[2] = a;
        let q1 = static_equilibrium(&lm, &u).unwrap();
        // At r = w / w1 = 3.8e-3 the dynamic part is of order r^2 = 1.4e-5 (measured 3.9e-5).
        assert!(
            rel(ss.phi.amplitude, q1[0] - q0[0], q1[0] - q0[0]) < 1e-4,
            "phi {} vs quasi-static {}",
            ss.phi.amplitude,
            q1[0] - q0[0]
        );
        let qd = DVector::zeros(lm.n_dof());
        let total = lm
            .outputs
            .iter()
            .position(|r| r.name == "total_force")
            .unwrap();
        let qs_total = lm.outputs[total].eval(&q1, &qd, &u)
            - lm.outputs[total].eval(&q0, &qd, &DVector::zeros(9));
        // The force follows psi = phi - pitch, far smaller than either, so its dynamic part
        // is relatively larger (measured 0.42 %).
        assert!(
            rel(ss.outputs[total].amplitude, qs_total.abs(), qs_total) < 1e-2,
            "total force {} vs quasi-static {qs_total}",
            ss.outputs[total].amplitude
        );
        // phi lags the pitch by the first mode's 2 zeta r / (1 - r^2) (5 % damping), to the
        // sheaves' share (measured 3.770e-4 against 3.802e-4 rad).
        let md = hangoff_linear::modes::modes(&lm.mass, &lm.stiffness).unwrap();
        let r = 0.007 / md.omega[0];
        let lag = 2.0 * 0.05 * r / (1.0 - r * r);
        assert!(
            (ss.phi.phase + lag).abs() < 0.05 * lag,
            "quasi-static: phase {} against the first mode's lag {lag}",
            ss.phi.phase
        );
    }
}

#[test]
fn harmonic_pitch_far_above_all_modes_is_mass_dominated() {
    // Thesis test 1: A = 0.7 deg, w = 700 rad/s, above the highest natural frequency.
    let a = 0.7f64.to_radians();
    let (err, ss) = harmonic_run("modal", 2, a, 700.0, 4000, 2);
    assert!(err < 1e-3, "FMU vs steady state {err:e}");
    let lm = model("modal");
    let md = hangoff_linear::modes::modes(&lm.mass, &lm.stiffness).unwrap();
    assert!(700.0 > 10.0 * md.omega[md.omega.len() - 1]);
    // The ropes no longer matter: the stinger moves as inertia alone dictates,
    // M q'' = B_acc a'' (q = M^-1 B_acc a), in antiphase...
    let inertial = lm.mass.clone().try_inverse().unwrap() * lm.input_matrix.column(8) * a;
    assert!(
        rel(ss.phi.amplitude, inertial[0].abs(), inertial[0]) < 1e-2,
        "phi {} vs inertial {}",
        ss.phi.amplitude,
        inertial[0]
    );
    // ...and the sheaves hardly turn: little rope runs over them compared with the slow case.
    let slow = steady_state(
        &lm,
        &lm.damping_matrix().unwrap(),
        MotionChannel::Pitch,
        a,
        0.007,
    )
    .unwrap();
    let max_alpha = |s: &SteadyState| {
        s.dofs
            .iter()
            .skip(1)
            .map(|h| h.amplitude)
            .fold(0.0, f64::max)
    };
    assert!(
        max_alpha(&ss) < max_alpha(&slow),
        "sheaves {} vs quasi-static {}",
        max_alpha(&ss),
        max_alpha(&slow)
    );
}

#[test]
fn harmonic_pitch_at_the_first_natural_frequency_resonates_as_its_damping_says() {
    // Thesis test 3: excitation at the first natural frequency.
    let a = 0.7f64.to_radians();
    let lm = model("modal");
    let md = hangoff_linear::modes::modes(&lm.mass, &lm.stiffness).unwrap();
    let w1 = md.omega[0];
    for integrator in [1, 2] {
        let (err, ss) = harmonic_run("modal", integrator, a, w1, 4000, 2);
        assert!(
            err < 1e-3,
            "integrator {integrator}: FMU vs steady state {err:e}"
        );
        // Single-mode resonance: eta_1 = |phi_1 . B u(w1)| / (2 zeta_1 w1^2), so
        // phi = Phi[0, 0] eta_1; the other modes add a little.
        let zeta1 = generated::PARAMETERS
            .iter()
            .find(|p| p.name == "zeta_1")
            .unwrap()
            .start;
        let u = MotionChannel::Pitch.input_vector(w1);
        let mut f = num_complex::Complex64::new(0.0, 0.0);
        for i in 0..lm.n_dof() {
            for (j, uj) in u.iter().enumerate() {
                f += md.shapes[(i, 0)] * lm.input_matrix[(i, j)] * uj;
            }
        }
        let single = (md.shapes[(0, 0)] * f.norm() * a / (2.0 * zeta1 * w1 * w1)).abs();
        assert!(
            rel(ss.phi.amplitude, single, single) < 0.03,
            "phi {} vs single-mode {single}",
            ss.phi.amplitude
        );
        // A quarter period behind the excitation's displacement term, as at any resonance.
        assert!(
            (ss.phi.phase.abs() - std::f64::consts::FRAC_PI_2).abs() < 0.05,
            "phase {}",
            ss.phi.phase
        );
    }
}

#[test]
fn resonance_builds_up_from_rest_to_the_steady_state_through_fmi() {
    // From the static state, through the exported functions only: after many time
    // constants 1/(zeta w1) the response is the steady state.
    let a = 0.7f64.to_radians();
    let lm = model("modal");
    let w1 = hangoff_linear::modes::modes(&lm.mass, &lm.stiffness)
        .unwrap()
        .omega[0];
    let ss = steady_state(
        &lm,
        &lm.damping_matrix().unwrap(),
        MotionChannel::Pitch,
        a,
        w1,
    )
    .unwrap();
    let h = 2.0 * std::f64::consts::PI / w1 / 200.0;
    let (v0, _) = pitch_chord(a, w1, 0.0, h);
    let pitch = [vr("pitch"), vr("pitch_vel"), vr("pitch_acc")];
    let mut s = Slave::started(
        "resonance",
        damping("modal"),
        0,
        &[(pitch[0], v0[0]), (pitch[1], v0[1]), (pitch[2], v0[2])],
    );
    let phi_vr = vr("phi");
    let q_s = static_equilibrium(&lm, &DVector::zeros(9)).unwrap();
    let n_steps = (120.0 / h) as usize;
    let mut early_max: f64 = 0.0;
    let mut worst: f64 = 0.0;
    for k in 0..n_steps {
        let t = k as f64 * h;
        let (v, sl) = pitch_chord(a, w1, t, h);
        assert_eq!(s.set_many(&pitch, &v), Status::Ok);
        assert_eq!(s.set_der(&pitch, &sl), Status::Ok);
        assert_eq!(s.step(h), Status::Ok);
        let dev = s.get(phi_vr) - q_s[0];
        if t < 2.0 * 2.0 * std::f64::consts::PI / w1 {
            early_max = early_max.max(dev.abs());
        }
        if k >= n_steps - 400 {
            worst = worst.max(rel(dev, ss.phi.at(w1, t + h), ss.phi.amplitude));
        }
    }
    assert!(
        early_max < 0.6 * ss.phi.amplitude,
        "the response builds up: {early_max} early vs {}",
        ss.phi.amplitude
    );
    assert!(worst < 2e-3, "late response vs steady state: {worst:e}");
}
