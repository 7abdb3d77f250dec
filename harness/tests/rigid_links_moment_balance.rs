//! The rigid-links model against a moment balance worked out by hand, and against the FL
//! model's frequency response in the limit of infinitely stiff ropes.

use std::path::{Path, PathBuf};

use hangoff::models::rigid_links::RigidLinks;
use hangoff_generator::{DampingKind, Reeving};
use hangoff_linear::{frequency_response, MotionChannel};
use nalgebra::DMatrix;

/// One cable, winch - top sheave 1 (at C) - bottom sheave 2 (at B, on the stinger) - top
/// sheave 3 (at C) - dead end with the load cell: two vertical block-to-block parts.
const SMALL: &str = include_str!("../../vessels/examples/paper.toml");

fn small() -> Reeving {
    Reeving::from_str(SMALL, Path::new("paper.toml"), SMALL.as_bytes()).unwrap()
}

fn close(a: f64, b: f64, what: &str) {
    assert!((a - b).abs() <= 1e-10 * b.abs().max(1.0), "{what}: model {a}, by hand {b}");
}

// By hand. Hinge A = (-50, 5). Masses on the stinger, arms r = CoG - A:
//   rod   2000 kg at (-55, 5): r = (-5, 0),  I_cg = 2000 * 10^2 / 12 = 16 666.67 kg m2
//   tip    500 kg at (-70, 3): r = (-20, -2)
//   sheave 2, 40 kg at B = (-60, 5): r = (-10, 0)   (sheaves 1 and 3 are on the ship)
// S_x = -10 000 - 10 000 - 400 = -20 400 kg m;  S_z = 500 * -2 = -1 000 kg m
// I_A = 2000*25 + 16 666.67 + 500*404 + 40*100 = 272 666.67 kg m2
// P   = A_z S_z + A_x S_x = 5 * -1000 + (-50)(-20 400) = 1 015 000 kg m2
// Rope parts 1->2 and 2->3 are vertical at B: e (stinger end to ship end) = (0, 1),
// lambda = rz ex - rx ez = 0 - (-10)(1) = 10 m each; Lambda = 20 m; N = 2; one cable with
// the load cell, so F_total = 2 T = 2 M / 20 = M / 10.
const G: f64 = 9.81;
const SX: f64 = -20_400.0;
const SZ: f64 = -1_000.0;
const IA: f64 = 272_666.666_666_666_7;
const P: f64 = 1_015_000.0;

#[test]
fn small_reeving_sums_are_the_hand_worked_ones() {
    let rl = RigidLinks::from_reeving(&small(), None).unwrap();
    close(rl.first_moment_x, SX, "S_x");
    close(rl.first_moment_z, SZ, "S_z");
    close(rl.inertia_about_hinge, IA, "I_A");
    close(rl.pitch_coupling, P, "P");
    assert_eq!(rl.cables.len(), 1);
    assert_eq!(rl.cables[0].parts, 2);
    close(rl.cables[0].lever, 20.0, "Lambda");
    assert_eq!(rl.connection_point, [-60.0, 5.0]);
    assert_eq!(rl.cable_direction, [0.0, 1.0]);
}

#[test]
fn cable_force_is_the_hand_worked_moment_balance() {
    let rl = RigidLinks::from_reeving(&small(), None).unwrap();
    let at = |k: usize, v: f64| {
        let mut u = [0.0; 9];
        u[k] = v;
        rl.evaluate(&u)
    };
    // At rest: M = -g S_x = 9.81 * 20 400 = 200 124 N m; T = 10 006.2 N; total 20 012.4 N.
    let rest = at(0, 0.0);
    close(rest.moment, 200_124.0, "static moment");
    close(rest.tensions[0], 10_006.2, "static tension");
    close(rest.total_force, 20_012.4, "static total");
    close(rl.static_total_force(), 20_012.4, "static_total_force");
    // Heave acceleration 1 m/s2 acts like g + 1: M = 10.81 * 20 400 = 220 524 N m.
    close(at(7, 1.0).total_force, 22_052.4, "heave acceleration");
    // Surge acceleration 1 m/s2: M = 200 124 + S_z = 199 124 N m.
    close(at(6, 1.0).total_force, 19_912.4, "surge acceleration");
    // Pitch 0.01 rad (bow down) swings the tip (below the hinge) aft:
    // M = 200 124 - g S_z 0.01 = 200 124 + 98.1 N m.
    close(at(2, 0.01).total_force, 20_022.21, "pitch angle");
    // Pitch acceleration 0.01 rad/s2: M = 200 124 + (I_A + P) 0.01 = 212 000.666.. N m.
    close(at(8, 0.01).total_force, 21_300.066_666_666_67, "pitch acceleration");
    // Surge and heave displacements and all velocities change nothing.
    for k in [0, 1, 3, 4, 5] {
        close(at(k, 0.7).total_force, 20_012.4, "displacement/velocity");
    }
    // Linear: the coefficients reproduce a combined sample.
    let u = [0.3, -0.2, 0.004, 0.1, 0.2, 0.003, -0.4, 0.6, -0.002];
    let (f0, c) = rl.total_force_coefficients();
    let lin: f64 = f0 + (0..9).map(|k| c[k] * u[k]).sum::<f64>();
    close(rl.evaluate(&u).total_force, lin, "linear combination");
    let by_hand = (200_124.0 + 0.6 * 20_400.0 + SZ * -0.4 - G * SZ * 0.004 + (IA + P) * -0.002) / 10.0;
    close(lin, by_hand, "combined sample");
}

#[test]
fn hinge_and_connection_point_follow_thesis_equations_6_1_and_6_3() {
    let rl = RigidLinks::from_reeving(&small(), None).unwrap();
    let u = [0.1, 0.2, 0.01, 0.5, -0.3, 0.02, 0.05, 0.4, -0.03];
    // x_P = x + P_z theta, z_P = z - P_x theta, same for the derivatives.
    let a = rl.hinge_motion(&u);
    close(a.x, 0.1 + 5.0 * 0.01, "x_A");
    close(a.z, 0.2 + 50.0 * 0.01, "z_A");
    close(a.vx, 0.5 + 5.0 * 0.02, "vx_A");
    close(a.vz, -0.3 + 50.0 * 0.02, "vz_A");
    close(a.ax, 0.05 + 5.0 * -0.03, "ax_A");
    close(a.az, 0.4 + 50.0 * -0.03, "az_A");
    let b = rl.connection_motion(&u);
    close(b.z, 0.2 + 60.0 * 0.01, "z_B");
    let (d, v, acc) = b.along(rl.cable_direction);
    close(d, b.z, "along the vertical cable");
    close(v, b.vz, "velocity along");
    close(acc, b.az, "acceleration along");
}

/// The FL model with every rope stiffness multiplied by `scale` and no damping.
fn stiff(r: &Reeving, scale: f64, stiffness_names: &[&str]) -> hangoff_linear::LinearModel {
    let m = &r.model;
    let mut p = m.parameter_values(None);
    for name in stiffness_names {
        let i = m.parameter_index(name).unwrap();
        p[i] *= scale;
    }
    r.linear_model_with(&p, DampingKind::None)
}

fn assert_fl_tends_to_rl(r: &Reeving, names: &[&str], what: &str) {
    let rl = RigidLinks::from_reeving(r, None).unwrap();
    let (_, c) = rl.total_force_coefficients();
    let mut errors = Vec::new();
    for scale in [1e1, 1e3, 1e5] {
        let lm = stiff(r, scale, names);
        let zero = DMatrix::zeros(lm.n_dof(), lm.n_dof());
        let total = lm.outputs.iter().position(|o| o.name == "total_force").unwrap();
        let mut worst: f64 = 0.0;
        for omega in [0.3, 0.8] {
            let fr = frequency_response(&lm, &zero, omega).unwrap();
            for ch in MotionChannel::ALL {
                let k = ch.index();
                // RL response to a unit harmonic displacement: displacement coefficient
                // plus acceleration coefficient times -w^2 (no velocity term).
                let rl_h = c[k] - omega * omega * c[k + 6];
                let fl_h = fr.channel(ch).outputs[total];
                let scale_ref = (c[k].abs() + omega * omega * c[k + 6].abs()).max(1.0);
                worst = worst.max((fl_h.re - rl_h).abs() / scale_ref).max(fl_h.im.abs() / scale_ref);
            }
        }
        errors.push(worst);
    }
    // The difference falls like 1/stiffness until rounding in the stiff solve takes over.
    assert!(errors[1] < 0.05 * errors[0], "{what}: FL-RL differences {errors:?} do not shrink with stiffness");
    assert!(errors[2] < 1e-5, "{what}: at 1e5 x stiffness FL and RL differ by {} (relative)", errors[2]);
    assert!(errors[0] > 1e-6, "{what}: the softest case should still differ visibly ({errors:?})");
}

/// The FL static total force for `scale` x stiffness.
fn fl_static_total(r: &Reeving, scale: f64, names: &[&str]) -> f64 {
    let lm = stiff(r, scale, names);
    let q = hangoff_linear::static_equilibrium(&lm, &nalgebra::DVector::zeros(9)).unwrap();
    let zero = nalgebra::DVector::zeros(q.len());
    lm.output("total_force").unwrap().eval(&q, &zero, &nalgebra::DVector::zeros(9))
}

#[test]
fn fl_frequency_response_tends_to_rigid_links_as_ropes_stiffen_small() {
    assert_fl_tends_to_rl(&small(), &["k1", "k2", "k3"], "small reeving");
}

#[test]
fn fl_frequency_response_tends_to_rigid_links_as_ropes_stiffen_audacia() {
    let path: PathBuf = [env!("CARGO_MANIFEST_DIR"), "..", "vessels", "audacia.toml"].iter().collect();
    let r = Reeving::load(&path).unwrap();
    assert_fl_tends_to_rl(&r, &["K1", "K2", "K3_1", "K3_2", "K3_3", "K3_4"], "audacia");
    // The static total force is the FL model's in the limit of stiff ropes; with the base
    // stiffness the FL stinger sags and the force is some 0.7 % lower (1.892E4 kN, thesis
    // 7.6.3: 1.891E4 kN).
    let names = ["K1", "K2", "K3_1", "K3_2", "K3_3", "K3_4"];
    let rl = RigidLinks::from_reeving(&r, r.set(Some("base")).unwrap()).unwrap();
    let f = rl.static_total_force();
    let fl_stiff = fl_static_total(&r, 1e5, &names);
    assert!((f - fl_stiff).abs() < 1e-6 * f, "RL {f} N vs stiff FL {fl_stiff} N");
    let fl_base = fl_static_total(&r, 1.0, &names);
    assert!((fl_base / 1.892e7 - 1.0).abs() < 1e-3, "FL base static force {fl_base} N");
    assert!(f > fl_base && f < 1.01 * fl_base, "RL {f} N vs FL base {fl_base} N");
    assert_eq!(rl.total_parts(), 40);
}

#[test]
fn a_reeving_whose_parts_pass_through_the_hinge_is_refused() {
    // Move B and C so that the rope line through them passes through the hinge A (zero lever).
    let text = SMALL.replace("C = [-60.0, 15.0]", "C = [-70.0, 15.0]").replace("B = [-60.0, 5.0]", "B = [-60.0, 10.0]");
    // Line from B (-60, 10) to C (-70, 15) extended passes through (-50, 5) = A. Such a
    // cable does not hold the stinger (rotating it stretches no part), which the generator
    // refuses before either model is built; the rigid-links model, which would have no
    // lever to balance the moment with, keeps its own check behind it.
    let e = Reeving::from_str(&text, Path::new("through_hinge.toml"), text.as_bytes()).unwrap_err().to_string();
    assert!(e.contains("through_hinge.toml") && e.contains("cable 'main' does not hold the stinger"), "{e}");
}

/// A submerged tip: what its static buoyancy holds up the tackle need not. By hand, the
/// tip (at P2 = (-70, 3), arm -20 m from A) displacing V = 0.2 m3 below a water level of
/// 4 m: buoyancy rho g V = 2011.05 N upward, moment about +y at A -rho g V (-20) =
/// +40 221 N m; the required moment at rest falls from -g S_x = 200 124 N m to 159 903 N m
/// and the total force (M / 10) from 20 012.4 N to 15 990.3 N. The FL model carries the same
/// term in its static forcing, so with stiff ropes it tends to the same static force.
#[test]
fn static_buoyancy_relieves_the_rigid_tackle_by_its_moment() {
    let text = SMALL.replace("name = \"tip\"\nmass = \"m2\"\nat = \"P2\"", "name = \"tip\"\nmass = \"m2\"\nat = \"P2\"\ndisplaced_volume = 0.2")
        + "\n[buoyancy]\nwater_level = 4.0\nwater_density = 1025.0\n";
    assert!(text.contains("displaced_volume = 0.2"), "the tip got its displaced volume");
    let wet = Reeving::from_str(&text, Path::new("paper_wet.toml"), text.as_bytes()).unwrap();
    let rl = RigidLinks::from_reeving(&wet, None).unwrap();
    let buoyancy_moment = -1025.0 * G * 0.2 * (-70.0 - -50.0);
    close(rl.buoyancy_moment, buoyancy_moment, "buoyancy moment");
    let at_rest = rl.evaluate(&[0.0; 9]);
    close(at_rest.moment, -G * SX - buoyancy_moment, "M_req at rest");
    close(at_rest.total_force, (-G * SX - buoyancy_moment) / 10.0, "F_total at rest");
    close(rl.static_total_force(), (-G * SX - buoyancy_moment) / 10.0, "static total force");
    let (f_static, _) = rl.total_force_coefficients();
    close(f_static, (-G * SX - buoyancy_moment) / 10.0, "the coefficients' static part");
    // Dry, the same file without the water is the hand-worked 20 012.4 N.
    close(RigidLinks::from_reeving(&small(), None).unwrap().static_total_force(), -G * SX / 10.0, "dry");
    let fl = fl_static_total(&wet, 1e5, &["k1", "k2", "k3"]);
    assert!((fl - at_rest.total_force).abs() < 1e-6 * at_rest.total_force, "FL with stiff ropes {fl} vs RL {}", at_rest.total_force);
}
