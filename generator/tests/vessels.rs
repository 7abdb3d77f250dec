//! Properties every generated model must have, and Audacia's appendix-D structure.

use std::path::PathBuf;

use hangoff_generator::Reeving;
use nalgebra::{DMatrix, DVector};

fn vessel(name: &str) -> Reeving {
    let path: PathBuf = [env!("CARGO_MANIFEST_DIR"), "..", "vessels", name].iter().collect();
    Reeving::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn all_sets(r: &Reeving) -> Vec<Option<String>> {
    std::iter::once(None).chain(r.model.sets.iter().map(|s| Some(s.name.clone()))).collect()
}

fn assert_symmetric(m: &DMatrix<f64>, what: &str) {
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            assert_eq!(m[(i, j)], m[(j, i)], "{what} not symmetric at ({i}, {j})");
        }
    }
}

#[test]
fn mass_and_stiffness_are_symmetric_positive_definite_for_both_vessels_and_every_set() {
    for name in ["audacia.toml", "coastal_lay.toml"] {
        let r = vessel(name);
        for set in all_sets(&r) {
            let lm = r.linear_model(r.set(set.as_deref()).unwrap());
            assert_symmetric(&lm.mass, "M");
            assert_symmetric(&lm.stiffness, "K");
            let dm = lm.damping_matrix().ok();
            if let Some(d) = dm {
                assert_symmetric(&d, "D");
            }
            assert!(lm.mass.clone().cholesky().is_some(), "{name} {set:?}: M not positive definite");
            assert!(lm.stiffness.clone().cholesky().is_some(), "{name} {set:?}: K not positive definite");
        }
    }
}

/// The sheaves appendix D couples: each cable's path, consecutive pairs.
fn appendix_d_pairs() -> Vec<(u32, u32)> {
    let runs: [(std::ops::RangeInclusive<u32>, std::ops::RangeInclusive<u32>); 4] =
        [(1..=6, 25..=29), (7..=12, 30..=34), (13..=18, 35..=39), (19..=24, 40..=44)];
    let mut pairs = Vec::new();
    for (top, bottom) in runs {
        let top: Vec<u32> = top.collect();
        let bottom: Vec<u32> = bottom.collect();
        for i in 0..bottom.len() {
            pairs.push((top[i], bottom[i]));
            pairs.push((bottom[i], top[i + 1]));
        }
    }
    pairs
}

#[test]
fn audacia_sheave_block_has_exactly_appendix_d_structure() {
    let r = vessel("audacia.toml");
    for set in all_sets(&r) {
        let s = r.set(set.as_deref()).unwrap();
        let p = r.model.parameter_values(s);
        let v = |n: &str| p[r.model.parameter_index(n).unwrap()];
        let rr = 0.77 * 0.77;
        let (k1, k2) = (v("K1"), v("K2"));
        let k3 = [v("K3_1"), v("K3_2"), v("K3_3"), v("K3_4")];
        let k = r.linear_model(s).stiffness;
        let at = |a: u32, b: u32| k[(a as usize, b as usize)]; // DOF of sheave n is n (phi is 0)
        let tol = |x: f64| 1e-12 * x.abs();
        for n in 1..=44u32 {
            let expected = match n {
                6 | 7 | 18 | 19 => (k1 + k2) * rr,
                1 => (k3[0] + k2) * rr,
                12 => (k3[1] + k2) * rr,
                13 => (k3[2] + k2) * rr,
                24 => (k3[3] + k2) * rr,
                _ => 2.0 * k2 * rr,
            };
            assert!((at(n, n) - expected).abs() <= tol(expected), "{set:?}: K[{n},{n}] = {} want {expected}", at(n, n));
        }
        let pairs = appendix_d_pairs();
        assert_eq!(pairs.len(), 40);
        for a in 1..=44u32 {
            for b in 1..=44u32 {
                if a == b {
                    continue;
                }
                let coupled = pairs.contains(&(a, b)) || pairs.contains(&(b, a));
                let x = at(a, b).abs();
                if coupled {
                    assert!((x - k2 * rr).abs() <= tol(k2 * rr), "{set:?}: |K[{a},{b}]| = {x}, want K2 R^2");
                } else {
                    assert_eq!(x, 0.0, "{set:?}: K[{a},{b}] should be zero");
                }
            }
        }
        // Only the 8 end sheaves couple to phi, with magnitude K2 R c, c the rope's lever.
        let ends = [1u32, 6, 7, 12, 13, 18, 19, 24];
        let c = at(0, 1).abs() / (k2 * 0.77);
        for n in 1..=44u32 {
            let x = k[(0, n as usize)].abs();
            if ends.contains(&n) {
                assert!((x - k2 * 0.77 * c).abs() <= 1e-9 * x, "{set:?}: |K[phi,{n}]| = {x}");
            } else {
                assert_eq!(x, 0.0, "{set:?}: K[phi,{n}] should be zero");
            }
        }
        // The lever c is the perpendicular distance from the hinge to the rope line B-C.
        let (a, b, cc) = ([-110.0, 6.0], [-135.639, 3.305], [-133.208, 17.093]);
        let e = [cc[0] - b[0], cc[1] - b[1]];
        let len = f64::hypot(e[0], e[1]);
        let lever = ((b[0] - a[0]) * e[1] - (b[1] - a[1]) * e[0]).abs() / len;
        assert!((c - lever).abs() < 1e-9 * lever, "lever {c} vs geometry {lever}");
    }
}

#[test]
fn static_total_force_tends_to_the_rigid_links_value_as_stiffness_grows() {
    // Rigid links: the moment balance of the rigid stinger about the hinge under gravity,
    // with the 40 parallel parts at lever c, gives F = sum(m g rx) / c whatever the split.
    let r = vessel("audacia.toml");
    let m = &r.model;
    let mut p = m.parameter_values(None);
    let g = p[m.parameter_index("g").unwrap()];
    let mut moment = 0.0;
    for part in &m.parts {
        moment += part.mass.eval(&p) * g * (part.cog[0] - m.hinge[0]);
    }
    for s in m.sheaves.iter().filter(|s| s.carrier == hangoff_generator::model::Carrier::Stinger) {
        moment += s.mass.as_ref().unwrap().eval(&p) * g * (s.position[0] - m.hinge[0]);
    }
    let (a, b, c) = (m.hinge, [-135.639, 3.305], [-133.208, 17.093]);
    let e = [c[0] - b[0], c[1] - b[1]];
    let lever = ((b[0] - a[0]) * e[1] - (b[1] - a[1]) * e[0]).abs() / f64::hypot(e[0], e[1]);
    let rigid = moment.abs() / lever;

    let mut previous_error = f64::INFINITY;
    for scale in [1.0, 1e2, 1e4, 1e6] {
        for name in ["K1", "K2", "K3_1", "K3_2", "K3_3", "K3_4"] {
            let i = m.parameter_index(name).unwrap();
            p[i] = m.parameters[i].value * scale;
        }
        let lm = r.linear_model_with(&p, hangoff_generator::DampingKind::None);
        let q = lm.stiffness.clone().cholesky().unwrap().solve(&lm.gravity_force);
        let zero = DVector::zeros(q.len());
        let f = lm.output("total_force").unwrap().eval(&q, &zero, &DVector::zeros(9));
        let error = (f - rigid).abs() / rigid;
        assert!(error < previous_error, "error must shrink with stiffness: {error} after {previous_error}");
        previous_error = error;
    }
    assert!(previous_error < 1e-7, "at 1e6 x stiffness the static force is within {previous_error} of rigid links");
}

#[test]
fn generated_sources_name_the_file_and_hash() {
    let r = vessel("audacia.toml");
    let s = r.generate(None).unwrap();
    assert!(s.rust.contains(&r.model.sha256));
    assert!(s.rust.contains("pub fn linear_model"));
    assert!(s.rust.contains("// phi, alpha_1"), "matrix entries are commented with their DOFs");
    assert!(s.model_description.contains(&s.guid));
    assert!(s.equations.contains("[alpha_19]"));
    // The GUID follows the file and the set.
    let other = r.generate(r.set(Some("adjusted")).unwrap()).unwrap();
    assert_ne!(s.guid, other.guid);
    let coastal = vessel("coastal_lay.toml").generate(None).unwrap();
    assert_ne!(s.guid, coastal.guid);
    assert_ne!(s.model_identifier, coastal.model_identifier);
    // ... and the code the FMU is built from: the GUID of the same file and set without
    // the code's fingerprint (what every version before 2026-12-24 gave) is not this one's.
    let fingerprint = hangoff_generator::codegen::CODE_FINGERPRINT;
    assert!(fingerprint.len() == 16 && fingerprint.chars().all(|c| c.is_ascii_hexdigit()), "{fingerprint}");
    use sha2::Digest;
    let h = sha2::Sha256::digest(format!("hangoff-fmu:{}:", r.model.sha256).as_bytes());
    let hex: String = h.iter().take(16).map(|b| format!("{b:02x}")).collect();
    let without_code = format!("{{{}-{}-{}-{}-{}}}", &hex[0..8], &hex[8..12], &hex[12..16], &hex[16..20], &hex[20..32]);
    assert_ne!(s.guid, without_code);
    assert_eq!(s.guid, hangoff_generator::codegen::guid(&r.model.sha256, None));
}

#[test]
fn equations_text_reads_like_appendix_d() {
    let r = vessel("audacia.toml");
    let text = hangoff_generator::equations::render(&r, None);
    // Sheave 2 of cable 1 (a middle sheave): 2 K2 R^2 on itself, -K2 R^2 to 25 and 26.
    let line = text.lines().find(|l| l.trim_start().starts_with("[alpha_2]")).unwrap();
    assert!(line.contains("1.1858 K2 alpha_2"), "{line}");
    assert!(line.contains("0.5929 K2 alpha_25") && line.contains("0.5929 K2 alpha_26"), "{line}");
    assert!(!line.contains("phi"), "a middle sheave does not couple to phi: {line}");
}
