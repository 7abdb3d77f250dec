//! Static buoyancy and the friction / slack data of `LinearModel`, against numbers worked
//! out by hand for `tests/data/paper_buoyant.toml` (the paper reeving of
//! vessels/examples/paper.toml with a sloping leg that dips into the water) and for the
//! paper reeving itself.
//!
//! Hand statics of the paper reeving. At static equilibrium every sheave row of K q = f_g
//! reads R (T_upstream - T_downstream) = 0 (no static load on a sheave's rotation), so all
//! four segments carry one tension T. Only the two block-to-block parts (sheave 1 at C down
//! to sheave 2 at B, and back up to sheave 3 at C) join ship and stinger; both are vertical
//! and 10 m aft of the hinge A = (-50, 5), so each lengthens by -10 phi: the phi row reads
//!     -10 T - 10 T + K_pend phi = f_phi,   K_pend = -g sum m r_z (the pendulum term),
//! and the hang-off force (2 parts x the load cell) is F = 2 T = -(f_phi - K_pend phi) / 10.
//! A buoyant force B = rho g V up at a point r = c - A adds f_phi = -B r_x (model.md's
//! kinematics: the point rises by -phi r_x), so it changes F by
//!     dF = -(sum rho g V (-r_x) - K_pend dphi) / 10.

use std::path::{Path, PathBuf};

use hangoff_generator::{DampingKind, Reeving};
use hangoff_linear::buoyancy::submerged;
use hangoff_linear::{static_buoyancy_force, static_equilibrium, LinearModel};
use nalgebra::DVector;

const G: f64 = 9.81;
const RHO: f64 = 1025.0;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests").join("data").join(name)
}

fn buoyant() -> Reeving {
    Reeving::load(&data("paper_buoyant.toml")).unwrap()
}

fn paper() -> Reeving {
    Reeving::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../vessels/examples/paper.toml")).unwrap()
}

/// The model with the file's values except `water_level`.
fn at_level(r: &Reeving, level: f64) -> LinearModel {
    let mut p = r.model.parameter_values(None);
    p[r.model.parameter_index("water_level").unwrap()] = level;
    r.linear_model_with(&p, DampingKind::None)
}

/// Static (phi, total_force) under gravity and buoyancy alone.
fn statics(m: &LinearModel) -> (f64, f64) {
    let u0 = DVector::zeros(9);
    let q = static_equilibrium(m, &u0).unwrap();
    let f = m.output("total_force").unwrap().eval(&q, &DVector::zeros(q.len()), &u0);
    (q[0], f)
}

fn close(a: f64, b: f64, rel: f64, what: &str) {
    assert!((a - b).abs() <= rel * b.abs(), "{what}: {a} vs {b} (relative {:e})", (a - b).abs() / b.abs());
}

/// K_pend = -g sum m r_z over the stinger's masses: rod (CoG (-55, 5), r_z 0), tip (-70, 3)
/// r_z -2, leg (CoG (-65, -1)) r_z -6, bottom sheave at B r_z 0.
const K_PEND: f64 = G * (500.0 * 2.0 + 300.0 * 6.0);

#[test]
fn the_file_values_reach_the_model() {
    let m = buoyant().linear_model(None);
    assert_eq!(m.friction_coefficient, 0.002);
    assert_eq!(m.bore_diameter, 0.12);
    assert_eq!(m.water_level, -1.0);
    assert_eq!(m.water_density, 1025.0);
    assert_eq!(m.hinge, [-50.0, 5.0]);
    assert_eq!(m.buoyancy.iter().map(|b| b.name.as_str()).collect::<Vec<_>>(), ["rod", "tip", "leg"]);
    // A set overrides them like any parameter.
    let r = buoyant();
    let s = r.linear_model(r.set(Some("stiff")).unwrap());
    assert_eq!((s.water_level, s.bore_diameter, s.friction_coefficient), (4.5, 0.2, 0.002));
    // Without [friction] and [buoyancy]: the documented defaults, and a water level 10 m
    // below the lowest stinger point (P2 at z = 3), rounded down: -7.
    let p = paper().linear_model(None);
    assert_eq!((p.friction_coefficient, p.bore_diameter, p.water_density), (0.0011, 0.25, 1025.0));
    assert_eq!(p.water_level, -7.0);
    assert!(p.buoyancy.is_empty());
}

#[test]
fn a_fully_submerged_leg_and_tip_lower_the_hang_off_force_by_the_buoyancy_moment_over_the_lever() {
    let r = buoyant();
    // Water level 4.5: the leg (z 4 to -6) and the tip (z 3) are wholly under water, the rod
    // (z 5, level with the hinge) is dry.
    let dry = at_level(&r, -7.0);
    let wet = at_level(&r, 4.5);
    let (phi0, f0) = statics(&dry);
    let (phi1, f1) = statics(&wet);
    // Leg: V = 0.05 sqrt(500) m^3 at its middle (-65, -1), r_x = -15; tip: 0.3 m^3, r_x = -20.
    let moment = RHO * G * (0.05 * 500f64.sqrt() * 15.0 + 0.3 * 20.0);
    close(wet.gravity_force[0] - dry.gravity_force[0], moment, 1e-12, "buoyancy moment on phi");
    let expected = -(moment - K_PEND * (phi1 - phi0)) / 10.0;
    close(f1 - f0, expected, 1e-8, "change of the static hang-off force");
    // The pendulum correction is small: the force drops by the moment over the lever arm
    // to 1e-3.
    close(f1 - f0, -moment / 10.0, 1e-3, "moment / lever");
    assert!(f1 < f0 && f1 > 0.0, "{f0} -> {f1}");
    // No static load on the sheave rotations.
    assert!(wet.gravity_force.rows(1, 3).iter().all(|&x| x == 0.0));
}

#[test]
fn a_partly_submerged_leg_is_clipped_at_the_water_level() {
    let r = buoyant();
    let file = r.linear_model(None); // water level -1 from [buoyancy]
    let leg = file.buoyancy.iter().find(|b| b.name == "leg").unwrap();
    // z = 4 - 10 t crosses -1 at t = 1/2: the submerged piece runs from (-65, -1) to
    // (-75, -6): length sqrt(125), centroid (-70, -3.5).
    let (v, c) = submerged(leg, -1.0).unwrap();
    close(v, 0.05 * 125f64.sqrt(), 1e-14, "submerged volume");
    assert!((c[0] + 70.0).abs() < 1e-12 && (c[1] + 3.5).abs() < 1e-12, "{c:?}");
    // The tip (z 3) and the rod (z 5) are dry.
    let moment = RHO * G * 0.05 * 125f64.sqrt() * 20.0;
    let dry = at_level(&r, -7.0);
    close(file.gravity_force[0] - dry.gravity_force[0], moment, 1e-12, "buoyancy moment on phi");
    let (phi0, f0) = statics(&dry);
    let (phi1, f1) = statics(&file);
    close(f1 - f0, -(moment - K_PEND * (phi1 - phi0)) / 10.0, 1e-8, "change of the static hang-off force");
    // A quarter of the leg: level -3.5 leaves t in [3/4, 1], centroid t = 7/8 at x = -72.5.
    let quarter = at_level(&r, -3.5);
    let moment = RHO * G * 0.05 * (500f64.sqrt() / 4.0) * 22.5;
    close(quarter.gravity_force[0] - dry.gravity_force[0], moment, 1e-12, "quarter leg");
}

#[test]
fn out_of_the_water_the_forcing_is_gravity_alone() {
    let r = buoyant();
    let dry = at_level(&r, -6.0); // the leg's lowest end is at z = -6: not below the level
    let parts = &dry.buoyancy;
    let zero = static_buoyancy_force(dry.hinge, parts, -6.0, RHO, G, dry.n_dof());
    assert!(zero.iter().all(|&x| x == 0.0));
    // Gravity by hand: f_phi = g sum m r_x (rod -5, tip -20, leg -15, bottom sheave -10).
    let fg = G * (2000.0 * -5.0 + 500.0 * -20.0 + 300.0 * -15.0 + 40.0 * -10.0);
    close(dry.gravity_force[0], fg, 1e-14, "gravity only");
    // No water at all gives the same bits.
    let mut p = r.model.parameter_values(None);
    p[r.model.parameter_index("water_level").unwrap()] = -6.0;
    p[r.model.parameter_index("water_density").unwrap()] = 0.0;
    assert_eq!(r.linear_model_with(&p, DampingKind::None).gravity_force, dry.gravity_force);
}

#[test]
fn audacia_is_unchanged_by_any_water_level() {
    let r = Reeving::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../vessels/audacia.toml")).unwrap();
    let base = r.linear_model(None);
    assert!(base.buoyancy.is_empty(), "audacia.toml declares no displaced volumes");
    let gravity: Vec<f64> = r.equations.gravity.iter().map(|g| g.eval(&r.model.parameter_values(None))).collect();
    assert_eq!(base.gravity_force.as_slice(), &gravity[..]);
    let (_, f) = statics(&base);
    for level in [base.hinge[1] - 1e-6, 0.0, -1000.0] {
        let m = at_level(&r, level);
        assert_eq!(m.gravity_force, base.gravity_force);
        assert_eq!(statics(&m).1.to_bits(), f.to_bits());
    }
    // And the FMU's descriptions of the two water parameters say so, where a buoyant
    // stinger's do not.
    let note = "(no effect here: no part of this stinger declares a displaced volume)";
    for (reeving, dry) in [(&r, true), (&buoyant(), false)] {
        let values = reeving.model.parameter_values(None);
        let vars = hangoff_generator::fmi::variables(&reeving.model, &values, 0);
        for name in ["water_level", "water_density"] {
            let v = vars.iter().find(|v| v.name == name).unwrap();
            assert_eq!(v.description.ends_with(note), dry, "{name}: {}", v.description);
        }
        assert!(vars.iter().filter(|v| v.description.contains(note)).count() == if dry { 2 } else { 0 });
    }
}

#[test]
fn sheave_contacts_and_segment_stiffness_of_the_paper_reeving() {
    let m = paper().linear_model(None);
    // Segments, path order: W -> 1 (k3), 1 -> 2 (k2), 2 -> 3 (k2), 3 -> D (k1).
    assert_eq!(m.segment_stiffness, [2.0e6, 1.0e6, 1.0e6, 3.0e6]);
    let names: Vec<&str> = m.segments.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["segment_main_1", "segment_main_2", "segment_main_3", "segment_main_4"]);
    // Sheave 1 at C: in from the winch going aft (-1, 0), out down to B (0, -1): a quarter
    // turn. Sheave 2 at B: down, then up: the rope reverses, pi. Sheave 3 at C: up, then
    // forward to the dead end: a quarter turn.
    let pi = std::f64::consts::PI;
    let expected = [(1, [0, 1], pi / 2.0), (2, [1, 2], pi), (3, [2, 3], pi / 2.0)];
    assert_eq!(m.sheave_contacts.len(), 3);
    for (c, (dof, segs, wrap)) in m.sheave_contacts.iter().zip(expected) {
        assert_eq!((c.dof, c.segments), (dof, segs));
        assert!((c.wrap_angle - wrap).abs() < 1e-15, "sheave {dof}: {} vs {wrap}", c.wrap_angle);
        assert_eq!(c.radius, 0.5);
    }
    // The rows are k_j g_j: segment 1 -> 2 (top sheave down to the stinger, 10 m aft of A)
    // lengthens by -10 phi - 0.5 alpha_1 + 0.5 alpha_2.
    let g: Vec<f64> = m.segments[1].q.iter().map(|x| x / m.segment_stiffness[1]).collect();
    for (x, y) in g.iter().zip([-10.0, -0.5, 0.5, 0.0]) {
        assert!((x - y).abs() < 1e-12, "{g:?}");
    }
    // A parameter set changes the stiffness with the parameter.
    let r = buoyant();
    let s = r.linear_model(r.set(Some("stiff")).unwrap());
    assert_eq!(s.segment_stiffness, [2.0e6, 1.5e6, 1.5e6, 3.0e6]);
}

#[test]
fn audacia_sheave_contacts_join_the_segments_that_meet_at_each_sheave() {
    use hangoff_generator::model::Element;
    let r = Reeving::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../vessels/audacia.toml")).unwrap();
    let m = r.linear_model(None);
    let flat: Vec<_> = r.model.cables.iter().flat_map(|c| c.segments.iter()).collect();
    assert_eq!(m.sheave_contacts.len(), r.model.sheaves.len());
    assert_eq!(m.segment_stiffness.len(), flat.len());
    let mut reversing = 0;
    for (i, c) in m.sheave_contacts.iter().enumerate() {
        assert_eq!(c.dof, i + 1);
        assert_eq!(flat[c.segments[0]].b, Element::Sheave(i), "upstream segment of alpha_{}", i + 1);
        assert_eq!(flat[c.segments[1]].a, Element::Sheave(i), "downstream segment of alpha_{}", i + 1);
        assert_eq!(c.segments[1], c.segments[0] + 1);
        assert!(c.wrap_angle > 0.0 && c.wrap_angle <= std::f64::consts::PI);
        if std::f64::consts::PI - c.wrap_angle < 1e-3 {
            reversing += 1;
        }
    }
    // Every sheave but the first and last of each of the 4 cables turns its rope between
    // the blocks: 44 - 8.
    assert_eq!(reversing, 36);
    m.check_dimensions().unwrap();
}
