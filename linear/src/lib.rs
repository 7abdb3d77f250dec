//! The numeric linear hang-off model of `../shared/design/model.md`:
//!
//! ```text
//!     M qdd + D qd + K q = f_g + B u
//!     y_i = row_q_i . q + row_qd_i . qd + row_u_i . u
//! ```
//!
//! `q` are the generalised coordinates in model.md order (`phi`, then `alpha_<id>` by
//! ascending sheave id), all in radians. `u` are the nine inputs in model.md order
//! ([`INPUT_NAMES`]): ship surge [m], heave [m], pitch [rad] at the ship's CoG, then their
//! velocities and accelerations. Forces are in N, moments in N m, everything SI.
//!
//! This crate holds only numbers: the generator builds a [`LinearModel`] from a reeving
//! file (interpreting its symbolic coefficients), and the FMU builds the same structure
//! from the generated Rust code. What both then do with it (damping assembly, static
//! equilibrium, modes, exact propagation, frequency response) lives here, once.

pub mod damping;
pub mod error;
pub mod frequency;
pub mod hybrid;
mod kernel;
pub mod modes;
pub mod parameter;
pub mod propagate;
pub mod statics;
pub mod synthetic;

pub use damping::{DampingModel, ModalRange};
pub use error::LinearError;
pub use frequency::{
    frequency_response, steady_state, FrequencyResponse, Harmonic, MotionChannel, SteadyState,
};
pub use modes::{dominant_dof, modal_damping_matrix, modal_damping_ratios, modes, Modes};
pub use parameter::ParameterKind;
pub use propagate::{Integrator, Propagator};
pub use statics::static_equilibrium;

use nalgebra::{DMatrix, DVector};

/// The nine inputs of every hang-off model, in this order (model.md, "Frames and inputs").
pub const INPUT_NAMES: [&str; 9] = [
    "surge",
    "heave",
    "pitch",
    "surge_vel",
    "heave_vel",
    "pitch_vel",
    "surge_acc",
    "heave_acc",
    "pitch_acc",
];

/// Units of [`INPUT_NAMES`], same order.
pub const INPUT_UNITS: [&str; 9] = [
    "m", "m", "rad", "m/s", "m/s", "rad/s", "m/s2", "m/s2", "rad/s2",
];

/// One linear output: `y = q . row_q + qd . row_qd + u . row_u`.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputRow {
    /// Contract name, e.g. `load_cell_1`, `total_force`, or `segment_<cable>_<index>`.
    pub name: String,
    /// Coefficients on q (length n_dof).
    pub q: DVector<f64>,
    /// Coefficients on qd (length n_dof); zero unless rope damping is on.
    pub qd: DVector<f64>,
    /// Coefficients on the nine inputs.
    pub u: DVector<f64>,
}

impl OutputRow {
    /// A row of zeros with the given name.
    pub fn zeros(name: impl Into<String>, n_dof: usize) -> Self {
        Self {
            name: name.into(),
            q: DVector::zeros(n_dof),
            qd: DVector::zeros(n_dof),
            u: DVector::zeros(INPUT_NAMES.len()),
        }
    }

    /// Check the row's lengths against `n_dof` DOFs and nine inputs, and that it is finite.
    pub fn check_dimensions(&self, n_dof: usize) -> Result<(), LinearError> {
        if self.q.len() != n_dof || self.qd.len() != n_dof || self.u.len() != INPUT_NAMES.len() {
            return Err(LinearError::Dimension(format!(
                "output row {} has q/qd/u lengths {}/{}/{}, expected {n_dof}/{n_dof}/{}",
                self.name,
                self.q.len(),
                self.qd.len(),
                self.u.len(),
                INPUT_NAMES.len()
            )));
        }
        finite(&self.name, self.q.as_slice())?;
        finite(&self.name, self.qd.as_slice())?;
        finite(&self.name, self.u.as_slice())
    }

    /// Evaluate the row for a state and input.
    pub fn eval(&self, q: &DVector<f64>, qd: &DVector<f64>, u: &DVector<f64>) -> f64 {
        self.q.dot(q) + self.qd.dot(qd) + self.u.dot(u)
    }
}

/// A fully evaluated linear hang-off model (all parameters substituted).
#[derive(Debug, Clone)]
pub struct LinearModel {
    /// DOF names in model.md order: `phi`, `alpha_<id>`...
    pub dof_names: Vec<String>,
    /// Mass matrix M [kg m^2 for rotations], symmetric positive definite.
    pub mass: DMatrix<f64>,
    /// Stiffness matrix K [N m / rad], symmetric positive definite for a restrained reeving.
    pub stiffness: DMatrix<f64>,
    /// Damping model; [`LinearModel::damping_matrix`] assembles it.
    pub damping: DampingModel,
    /// Gravity forcing f_g [N m] at the reference configuration.
    pub gravity_force: DVector<f64>,
    /// Input matrix B (n_dof x 9), columns in [`INPUT_NAMES`] order.
    pub input_matrix: DMatrix<f64>,
    /// Contract outputs: one `load_cell_<cable>` per load cell, then `total_force` [N].
    pub outputs: Vec<OutputRow>,
    /// The tension row of every rope segment [N], for `min_tension` and slack checks.
    pub segments: Vec<OutputRow>,
}

impl LinearModel {
    /// Number of generalised coordinates.
    pub fn n_dof(&self) -> usize {
        self.dof_names.len()
    }

    /// The physical damping matrix D for the selected damping model (modal fractions are
    /// turned into D = M Phi diag(2 zeta w) Phi^T M with mass-normalised Phi).
    pub fn damping_matrix(&self) -> Result<DMatrix<f64>, LinearError> {
        self.damping.assemble(&self.mass, &self.stiffness)
    }

    /// Check that every part of the model has the dimensions `n_dof` implies and holds only
    /// finite numbers. Every numeric entry point of this crate calls it first.
    pub fn check_dimensions(&self) -> Result<(), LinearError> {
        let n = self.n_dof();
        let square = |name: &str, m: &DMatrix<f64>| -> Result<(), LinearError> {
            if m.nrows() != n || m.ncols() != n {
                return Err(LinearError::Dimension(format!(
                    "{name} is {}x{}, expected {n}x{n} for {n} DOFs",
                    m.nrows(),
                    m.ncols()
                )));
            }
            finite(name, m.as_slice())
        };
        if n == 0 {
            return Err(LinearError::Dimension(
                "the model has no degrees of freedom".into(),
            ));
        }
        square("mass", &self.mass)?;
        square("stiffness", &self.stiffness)?;
        if let DampingModel::Matrix(d) = &self.damping {
            square("damping", d)?;
        }
        if self.gravity_force.len() != n {
            return Err(LinearError::Dimension(format!(
                "gravity_force has {} entries, expected {n}",
                self.gravity_force.len()
            )));
        }
        finite("gravity_force", self.gravity_force.as_slice())?;
        if self.input_matrix.nrows() != n || self.input_matrix.ncols() != INPUT_NAMES.len() {
            return Err(LinearError::Dimension(format!(
                "input_matrix is {}x{}, expected {n}x{}",
                self.input_matrix.nrows(),
                self.input_matrix.ncols(),
                INPUT_NAMES.len()
            )));
        }
        finite("input_matrix", self.input_matrix.as_slice())?;
        for row in self.outputs.iter().chain(&self.segments) {
            row.check_dimensions(n)?;
        }
        Ok(())
    }

    /// Look up a contract output by name.
    pub fn output(&self, name: &str) -> Option<&OutputRow> {
        self.outputs.iter().find(|o| o.name == name)
    }
}

/// `Err(InvalidValue)` naming the first non-finite entry of `values`.
pub(crate) fn finite(name: &str, values: &[f64]) -> Result<(), LinearError> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(LinearError::InvalidValue {
            name: format!("{name}[{i}]"),
            value: values[i],
            reason: "must be finite".into(),
        }),
    }
}
