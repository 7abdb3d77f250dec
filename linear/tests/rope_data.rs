//! The slack / friction data of a `LinearModel` (segment stiffness, sheave contacts) on the
//! synthetic chain, against model.md's elongation rule, and the dimension checks on them.

use hangoff_linear::synthetic::{chain_model, ChainSpec};
use hangoff_linear::{static_buoyancy_force, LinearError};

#[test]
fn chain_contacts_name_the_segments_that_wrap_each_sheave() {
    let spec = ChainSpec { cables: 2, sheaves_per_cable: 5, ..ChainSpec::default() };
    let m = chain_model(&spec);
    m.check_dimensions().unwrap();
    assert_eq!(m.sheave_contacts.len(), m.n_dof() - 1);
    assert_eq!(m.segment_stiffness.len(), m.segments.len());
    let r = spec.sheave_radius;
    for (i, c) in m.sheave_contacts.iter().enumerate() {
        assert_eq!(c.dof, i + 1);
        // du = ... - (R_a alpha_a - R_b alpha_b): the segment ending at the sheave (b end)
        // gets +R alpha, the one starting there (a end) -R alpha; the rows are k du.
        let [up, down] = c.segments;
        assert!((m.segments[up].q[c.dof] / m.segment_stiffness[up] - r).abs() < 1e-12);
        assert!((m.segments[down].q[c.dof] / m.segment_stiffness[down] + r).abs() < 1e-12);
        assert_eq!(c.wrap_angle, std::f64::consts::PI);
        assert_eq!(c.radius, r);
    }
    // Winch segments 0.4 k, dead-end segments 1.5 k (the module's documentation).
    let k = spec.segment_stiffness;
    assert_eq!(&m.segment_stiffness[..6], &[0.4 * k, k, k, k, k, 1.5 * k]);
    // Dry: the forcing is gravity alone.
    assert!(m.buoyancy.is_empty());
    let f = static_buoyancy_force(m.hinge, &m.buoyancy, m.water_level, m.water_density, 9.81, m.n_dof());
    assert!(f.iter().all(|&x| x == 0.0));
}

#[test]
fn malformed_rope_data_is_refused() {
    let good = chain_model(&ChainSpec { cables: 1, sheaves_per_cable: 3, ..ChainSpec::default() });
    let mut m = good.clone();
    m.segment_stiffness.pop();
    assert!(matches!(m.check_dimensions(), Err(LinearError::Dimension(_))));
    let mut m = good.clone();
    m.sheave_contacts[0].segments[1] = m.segments.len();
    assert!(matches!(m.check_dimensions(), Err(LinearError::Dimension(_))));
    let mut m = good.clone();
    m.sheave_contacts[0].dof = 0;
    assert!(matches!(m.check_dimensions(), Err(LinearError::Dimension(_))));
    let mut m = good;
    m.bore_diameter = f64::NAN;
    assert!(matches!(m.check_dimensions(), Err(LinearError::InvalidValue { .. })));
}
