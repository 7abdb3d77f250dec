//! A reeving small enough to derive on paper: one cable, winch - top sheave 1 - bottom
//! sheave 2 - top sheave 3 - dead end, and a stinger of two parts (a rod and a point mass).
//! The matrices below are worked out by hand from model.md in the comments, independently
//! of the generator's code, and compared entry by entry.

use hangoff_generator::Reeving;
use nalgebra::DVector;

mod common;
use common::SMALL;

fn load() -> Reeving {
    Reeving::from_str(SMALL, std::path::Path::new("paper.toml"), SMALL.as_bytes()).expect("the small case is valid")
}

fn close(a: f64, b: f64, what: &str) {
    let tol = 1e-9 * a.abs().max(b.abs()).max(1.0);
    assert!((a - b).abs() <= tol, "{what}: generator {a}, by hand {b}");
}

// Geometry relative to the hinge A = (-50, 5): B = sheave 2 at r_B = (-10, 0); C = (-60, 15)
// is 10 m above B. With phi about +y, a stinger point moves by dA + phi (rz, -rx), so B
// moves up by 10 phi. Ship points move by (x + Pz theta, z - Px theta), so
// dB - dC = (-10 theta, 10 phi - 10 theta) for any surge and heave.
//
// Elongations (R = 0.5):
//   du0 (W->1, ship-ship, e = (-1, 0)): e.(dC - dW) = 0,               du0 = R a1
//   du1 (1->2, e = (0,-1)): -(10 phi - 10 theta),                       du1 = 10 th - 10 phi - R a1 + R a2
//   du2 (2->3, e = (0, 1)): 10 theta - 10 phi,                          du2 = 10 th - 10 phi - R a2 + R a3
//   du3 (3->D, ship-ship):                                               du3 = -R a3
// V = 1/2 k3 du0^2 + 1/2 k2 (du1^2 + du2^2) + 1/2 k1 du3^2 + gravity.
const R: f64 = 0.5;
const G: f64 = 9.81;
const M1: f64 = 2000.0;
const M2: f64 = 500.0;
const MS: f64 = 40.0;
const K1: f64 = 3.0e6;
const K2: f64 = 1.0e6;
const K3: f64 = 2.0e6;

#[test]
fn dofs_are_phi_then_sheaves_by_id() {
    let r = load();
    assert_eq!(r.model.dof_names(), vec!["phi", "alpha_1", "alpha_2", "alpha_3"]);
}

#[test]
fn stiffness_matches_the_paper_derivation() {
    let k = load().linear_model(None).stiffness;
    // Gravity pendulum: only the tip mass sits off the hinge's horizontal (rz = -2):
    // V_g = -1/2 m g rz phi^2 -> K_phiphi += -m2 g rz = 2 m2 g.
    close(k[(0, 0)], 2.0 * K2 * 100.0 + 2.0 * M2 * G, "K phi,phi");
    close(k[(0, 1)], 10.0 * K2 * R, "K phi,a1");
    close(k[(0, 2)], 0.0, "K phi,a2 (middle sheave: equal and opposite)");
    close(k[(0, 3)], -10.0 * K2 * R, "K phi,a3");
    close(k[(1, 1)], (K3 + K2) * R * R, "K a1,a1");
    close(k[(1, 2)], -K2 * R * R, "K a1,a2");
    close(k[(1, 3)], 0.0, "K a1,a3");
    close(k[(2, 2)], 2.0 * K2 * R * R, "K a2,a2");
    close(k[(2, 3)], -K2 * R * R, "K a2,a3");
    close(k[(3, 3)], (K1 + K2) * R * R, "K a3,a3");
    assert_eq!(k, k.transpose(), "K is exactly symmetric");
}

#[test]
fn mass_matches_the_paper_derivation() {
    let m = load().linear_model(None).mass;
    // M_phiphi = sum m |r|^2 + I_cg: rod CoG at (-5, 0) with I = m1 10^2 / 12, tip at
    // (-20, -2), bottom sheave mass at (-10, 0). Each sheave adds J = 1/2 ms R^2.
    let j = 0.5 * MS * R * R;
    close(m[(0, 0)], M1 * 25.0 + M1 * 100.0 / 12.0 + M2 * (400.0 + 4.0) + MS * 100.0, "M phi,phi");
    for i in 1..4 {
        close(m[(i, i)], j, "M sheave");
        close(m[(0, i)], 0.0, "no phi-sheave inertia coupling (model.md)");
    }
    close(m[(1, 2)], 0.0, "M a1,a2");
}

#[test]
fn forcing_matches_the_paper_derivation() {
    let lm = load().linear_model(None);
    // f_g,phi = sum m g rx (rx: -5, -20, -10); gravity pulls the aft-reaching tip down,
    // which is negative phi.
    close(lm.gravity_force[0], G * (M1 * -5.0 + M2 * -20.0 + MS * -10.0), "f_g phi");
    for i in 1..4 {
        close(lm.gravity_force[i], 0.0, "no gravity on sheave rotation");
    }
    let b = &lm.input_matrix;
    // Surge and heave cancel out of every elongation: no spring forcing from them.
    for i in 0..4 {
        close(b[(i, 0)], 0.0, "B surge");
        close(b[(i, 1)], 0.0, "B heave");
        for c in 3..6 {
            close(b[(i, c)], 0.0, "no velocity columns without rope damping");
        }
    }
    // Pitch: B = -d2V/dq dtheta.
    close(b[(0, 2)], 200.0 * K2, "B phi,pitch");
    close(b[(1, 2)], 10.0 * K2 * R, "B a1,pitch");
    close(b[(2, 2)], 0.0, "B a2,pitch");
    close(b[(3, 2)], -10.0 * K2 * R, "B a3,pitch");
    // Accelerations: B = -d2T/dqdot dydot: -m rz for surge, m rx for heave,
    // -m (rz Az + rx Ax) for pitch with A = (-50, 5).
    close(b[(0, 6)], -(M2 * -2.0), "B phi,surge_acc");
    close(b[(0, 7)], M1 * -5.0 + M2 * -20.0 + MS * -10.0, "B phi,heave_acc");
    let pitch_acc = -(M1 * (-5.0 * -50.0) + M2 * (-2.0 * 5.0 + -20.0 * -50.0) + MS * (-10.0 * -50.0));
    close(b[(0, 8)], pitch_acc, "B phi,pitch_acc");
    for i in 1..4 {
        for c in 6..9 {
            close(b[(i, c)], 0.0, "sheave spin is not driven by ship accelerations");
        }
    }
}

#[test]
fn rigid_rotation_with_the_ship_stretches_nothing() {
    // phi = theta with the sheaves at rest is a rigid rotation of the stinger with the ship:
    // K q must equal the pitch forcing B[:, pitch] theta (gravity aside).
    let lm = load().linear_model(None);
    let mut q = DVector::zeros(4);
    q[0] = 1.0;
    let spring_part = &lm.stiffness * &q - DVector::from_vec(vec![2.0 * M2 * G, 0.0, 0.0, 0.0]);
    for i in 0..4 {
        close(spring_part[i], lm.input_matrix[(i, 2)], "K [1,0,0,0] = B pitch");
    }
}

#[test]
fn static_load_cell_tension_balances_the_moment_about_the_hinge() {
    let lm = load().linear_model(None);
    let q = lm.stiffness.clone().cholesky().unwrap().solve(&lm.gravity_force);
    let zero = DVector::zeros(4);
    let u = DVector::zeros(9);
    let tension = lm.output("load_cell_main").unwrap().eval(&q, &zero, &u);

    // By hand: sheaves are free to turn, so the tension T is the same in all four segments.
    // The cable's total elongation is du0+du1+du2+du3 = -20 phi (the alphas telescope), so
    // T = -20 phi k_s with 1/k_s = 1/k3 + 2/k2 + 1/k1. The moment about A: the two vertical
    // parts pull B (r = (-10, 0)) up with 2T, torque 20 T; gravity gives sum m g rx; the
    // pendulum term -2 m2 g phi. Balance: 20 T + f_g - 2 m2 g phi = 0.
    let f_g = G * (M1 * -5.0 + M2 * -20.0 + MS * -10.0);
    let k_s = 1.0 / (1.0 / K3 + 2.0 / K2 + 1.0 / K1);
    let phi = f_g / (400.0 * k_s + 2.0 * M2 * G);
    let t = -20.0 * k_s * phi;
    close(q[0], phi, "static phi");
    close(tension, t, "load-cell tension");
    // The balance itself, on the generator's phi and tension (the hand values satisfy it by
    // construction); scaled by the cable's moment so that 1e-9 is relative to it.
    close((20.0 * tension + f_g - 2.0 * M2 * G * q[0]) / (20.0 * tension), 0.0, "moment balance on the generator's state");
    for s in &lm.segments {
        close(s.eval(&q, &zero, &u), t, &format!("{} carries the same tension", s.name));
    }
    // One cable, two block-to-block parts.
    close(lm.output("total_force").unwrap().eval(&q, &zero, &u), 2.0 * t, "total force = 2 T");
}
