//! The generated Rust code (compiled into the FMU crate for vessels/audacia.toml) and the
//! generator's interpreter evaluate the same symbolic equations: they must agree for any
//! parameter values and every damping model, so a changed parameter changes the FMU's
//! matrices exactly as `hangoff matrices` shows.

use hangoff_fmu::generated;
use hangoff_generator::{DampingKind, Reeving};
use hangoff_linear::LinearModel;
use nalgebra::DMatrix;

fn same(a: &DMatrix<f64>, b: &DMatrix<f64>, what: &str) {
    assert_eq!(a.shape(), b.shape(), "{what} shape");
    for (x, y) in a.iter().zip(b.iter()) {
        assert!((x - y).abs() <= 1e-12 * x.abs().max(y.abs()).max(1e-300), "{what}: {x} vs {y}");
    }
}

fn compare(g: &LinearModel, i: &LinearModel) {
    assert_eq!(g.dof_names, i.dof_names);
    same(&g.mass, &i.mass, "M");
    same(&g.stiffness, &i.stiffness, "K");
    same(&g.input_matrix, &i.input_matrix, "B");
    same(&DMatrix::from_column_slice(g.n_dof(), 1, g.gravity_force.as_slice()), &DMatrix::from_column_slice(i.n_dof(), 1, i.gravity_force.as_slice()), "f_g");
    same(&g.damping_matrix().unwrap(), &i.damping_matrix().unwrap(), "D");
    for (a, b) in g.outputs.iter().zip(&i.outputs).chain(g.segments.iter().zip(&i.segments)) {
        assert_eq!(a.name, b.name);
        for (x, y) in a.q.iter().chain(a.qd.iter()).chain(a.u.iter()).zip(b.q.iter().chain(b.qd.iter()).chain(b.u.iter())) {
            assert!((x - y).abs() <= 1e-12 * x.abs().max(y.abs()).max(1e-300), "{}: {x} vs {y}", a.name);
        }
    }
    assert_eq!(g.outputs.len(), i.outputs.len());
    assert_eq!(g.segments.len(), i.segments.len());
    // The data of the options outside the linear equations (friction, slack, buoyancy).
    same(&DMatrix::from_column_slice(g.segment_stiffness.len(), 1, &g.segment_stiffness), &DMatrix::from_column_slice(i.segment_stiffness.len(), 1, &i.segment_stiffness), "segment_stiffness");
    assert_eq!(g.sheave_contacts, i.sheave_contacts);
    assert_eq!((g.friction_coefficient, g.bore_diameter), (i.friction_coefficient, i.bore_diameter));
    assert_eq!((g.hinge, g.water_level, g.water_density), (i.hinge, i.water_level, i.water_density));
    assert_eq!(g.buoyancy, i.buoyancy);
}

#[test]
fn generated_code_matches_the_interpreter_for_changed_parameters() {
    let r = Reeving::load(&hangoff_tests::vessel("audacia.toml")).unwrap();
    assert_eq!(generated::REEVING_SHA256, r.model.sha256, "the FMU crate was generated from vessels/audacia.toml");
    let names: Vec<&str> = generated::PARAMETERS.iter().map(|p| p.name).collect();
    let file_names: Vec<String> = r.model.parameters.iter().map(|p| p.name.clone()).collect();
    assert_eq!(names, file_names);
    // The file's values and a perturbed set (every parameter scaled differently).
    let base = r.model.parameter_values(None);
    let perturbed: Vec<f64> =
        base.iter().enumerate().map(|(k, v)| if names[k].starts_with("zeta") { v * 1.5 } else { v * (1.0 + 0.1 * k as f64) }).collect();
    for p in [base, perturbed] {
        for (index, name) in generated::DAMPING_MODELS.iter().enumerate() {
            let kind = DampingKind::from_name(name).unwrap();
            let g = generated::linear_model(&p, index as i32);
            let i = r.linear_model_with(&p, kind);
            compare(&g, &i);
        }
    }
}
