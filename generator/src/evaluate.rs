//! Substitute parameter values into the symbolic equations: the interpreter twin of the
//! generated code (a test checks that both give the same matrices).

use hangoff_linear::{DampingModel, LinearModel, ModalRange, OutputRow};
use nalgebra::{DMatrix, DVector};

use crate::energy::{Equations, SymbolicRow};
use crate::model::{DampingKind, Model};

fn matrix(m: &[Vec<crate::poly::Poly>], p: &[f64]) -> DMatrix<f64> {
    DMatrix::from_fn(m.len(), m.first().map_or(0, Vec::len), |i, j| m[i][j].eval(p))
}

fn row(r: &SymbolicRow, extra: Option<&SymbolicRow>, p: &[f64]) -> OutputRow {
    let v = |x: &[crate::poly::Poly], y: Option<&[crate::poly::Poly]>| {
        DVector::from_iterator(x.len(), x.iter().enumerate().map(|(i, e)| e.eval(p) + y.map_or(0.0, |y| y[i].eval(p))))
    };
    OutputRow {
        name: r.name.clone(),
        q: v(&r.q, extra.map(|e| e.q.as_slice())),
        qd: v(&r.qd, extra.map(|e| e.qd.as_slice())),
        u: v(&r.u, extra.map(|e| e.u.as_slice())),
    }
}

/// The numeric linear model for parameter values `p` and damping model `damping`.
///
/// `damping` must be one the model defines (`Damping::available`).
pub fn evaluate(model: &Model, eq: &Equations, p: &[f64], damping: DampingKind) -> LinearModel {
    let rope = damping == DampingKind::Rope;
    let mut input = matrix(&eq.input, p);
    if let (true, Some(ri)) = (rope, &eq.rope_input) {
        input += matrix(ri, p);
    }
    let mass = matrix(&eq.mass, p);
    let stiffness = matrix(&eq.stiffness, p);
    let damping_model = match damping {
        DampingKind::None => DampingModel::None,
        DampingKind::Viscous => DampingModel::Matrix(matrix(eq.viscous.as_ref().expect("viscous damping defined"), p)),
        DampingKind::Rope => DampingModel::Matrix(matrix(eq.rope_damping.as_ref().expect("rope damping defined"), p)),
        DampingKind::Rayleigh => {
            let (a, b) = model.damping.rayleigh.as_ref().expect("rayleigh damping defined");
            DampingModel::Rayleigh { a: a.eval(p), b: b.eval(p) }
        }
        DampingKind::Modal => DampingModel::Modal(
            model
                .damping
                .modal
                .as_ref()
                .expect("modal damping defined")
                .iter()
                .map(|r| ModalRange { first: r.first, last: r.last, zeta: r.zeta.eval(p) })
                .collect(),
        ),
    };
    let rows = |base: &[SymbolicRow], extra: &Option<Vec<SymbolicRow>>| -> Vec<OutputRow> {
        base.iter()
            .enumerate()
            .map(|(i, r)| row(r, if rope { extra.as_ref().map(|e| &e[i]) } else { None }, p))
            .collect()
    };
    let param = |name: &str| p[model.parameter_index(name).expect("a parameter every model has")];
    let n = eq.gravity.len();
    let buoyancy = model.buoyant_parts();
    let (water_level, water_density) = (param(crate::validate::WATER_LEVEL), param(crate::validate::WATER_DENSITY));
    // Static forcing: gravity plus the static buoyancy of the submerged parts.
    let gravity_force = DVector::from_iterator(n, eq.gravity.iter().map(|g| g.eval(p)))
        + hangoff_linear::static_buoyancy_force(
            model.hinge,
            &buoyancy,
            water_level,
            water_density,
            param(crate::validate::GRAVITY),
            n,
        );
    LinearModel {
        dof_names: eq.dof_names.clone(),
        mass,
        stiffness,
        damping: damping_model,
        gravity_force,
        input_matrix: input,
        outputs: rows(&eq.outputs, &eq.rope_outputs),
        segments: rows(&eq.segments, &eq.rope_segments),
        segment_stiffness: model.cables.iter().flat_map(|c| c.segments.iter().map(|s| s.stiffness.eval(p))).collect(),
        sheave_contacts: model.sheave_contacts(),
        friction_coefficient: param(crate::validate::FRICTION_COEFFICIENT),
        bore_diameter: param(crate::validate::BORE_DIAMETER),
        hinge: model.hinge,
        buoyancy,
        water_level,
        water_density,
    }
}
