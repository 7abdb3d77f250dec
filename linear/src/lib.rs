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
//! Besides the linear equations, a [`LinearModel`] carries the data of the options that
//! model.md lists as left out of the linear model: the stiffness and neighbourhood of the
//! rope segments and the bearing constants (for slack ropes and Coulomb friction), and the
//! displacing parts of the stinger (static buoyancy, [`buoyancy`], already included in
//! `gravity_force`).
//!
//! This crate holds only numbers: the generator builds a [`LinearModel`] from a reeving
//! file (interpreting its symbolic coefficients), and the FMU builds the same structure
//! from the generated Rust code. What both then do with it (damping assembly, static
//! equilibrium, modes, exact propagation, frequency response) lives here, once.

pub mod buoyancy;
pub mod damped;
pub mod damping;
pub mod error;
pub mod frequency;
pub mod hybrid;
mod kernel;
pub mod modes;
pub mod parameter;
pub mod propagate;
pub mod quasistatic;
pub mod statics;
pub mod switching;
pub mod synthetic;

pub use buoyancy::{static_buoyancy_force, BuoyantPart, BuoyantShape};
pub use damping::{DampingModel, ModalRange};
pub use error::{LinearError, Shown};
pub use frequency::{
    frequency_response, steady_state, FrequencyResponse, Harmonic, MotionChannel, SteadyState,
};
pub use modes::{dominant_dof, modal_damping_matrix, modal_damping_ratios, modes, Modes};
pub use parameter::ParameterKind;
pub use propagate::{Integrator, Propagator};
pub use statics::{check_equilibrium, static_equilibrium, UnfitEquilibrium};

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

/// Friction coefficient of a sheave bearing when the reeving file gives none: 0.0011, a
/// typical catalogue value for cylindrical roller bearings (thesis eq. 7.51, `fr`).
pub const DEFAULT_FRICTION_COEFFICIENT: f64 = 0.0011;

/// Bearing bore diameter [m] when the reeving file gives none: 0.25 m, an estimate for
/// Audacia's 1.54 m sheaves (a bore of about 1/6 of the outer diameter; a double-row
/// cylindrical roller bearing of that bore is rated for a static radial load of the order
/// of a few MN, a few times the ~0.95 MN an Audacia sheave carries at rest: 2 x 18.9 MN /
/// 40 parts). The friction moment is proportional to it: give the real value when known.
pub const DEFAULT_BORE_DIAMETER: f64 = 0.25;

/// Water density [kg/m^3] when the reeving file gives none: sea water.
pub const DEFAULT_WATER_DENSITY: f64 = 1025.0;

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

/// The rope contact of one sheave: the data of the Coulomb bearing friction of thesis
/// eq. 7.51-7.53. The radial (normal) load on the sheave's axle is, by eq. 7.53,
///
/// ```text
///     N = sin(wrap_angle / 2) (T_a + T_b)
/// ```
///
/// with `T_a`, `T_b` the tensions of `segments[0]` and `segments[1]` (rows of
/// [`LinearModel::segments`]), and the friction moment of the bearing (eq. 7.51) has the
/// magnitude `friction_coefficient * bore_diameter / 2 * N` ([`LinearModel`] fields),
/// opposing the sheave's rotation (or, at rest, any rotation while the rope's moment stays
/// below it).
#[derive(Debug, Clone, PartialEq)]
pub struct SheaveContact {
    /// Index into q of this sheave's `alpha`.
    pub dof: usize,
    /// Indices into [`LinearModel::segments`] of the rope segments on either side of the
    /// sheave: `[upstream, downstream]` in the cable's path direction (the segment that
    /// ends at the sheave, the one that starts there).
    pub segments: [usize; 2],
    /// Contact (wrap) angle d-theta of eq. 7.53 [rad], from the reference geometry: pi
    /// minus the angle between the two rope legs as seen from the sheave (equivalently the
    /// angle between the path directions of the incoming and the outgoing segment), so pi
    /// for a rope that reverses direction, 0 for one that runs straight on. Sheave radii
    /// are ignored for the directions, as everywhere in model.md.
    pub wrap_angle: f64,
    /// Sheave radius [m] (rope centre line).
    pub radius: f64,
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
    /// Static forcing f_g [N m] at the reference configuration: gravity plus the static
    /// buoyancy of the submerged parts ([`buoyancy::static_buoyancy_force`] for
    /// [`LinearModel::buoyancy`], `water_level`, `water_density` and the model's g; zero
    /// when the stinger is out of the water). Every consumer (static equilibrium, the
    /// propagators) takes the static forcing from here, so it must not be added again.
    pub gravity_force: DVector<f64>,
    /// Input matrix B (n_dof x 9), columns in [`INPUT_NAMES`] order.
    pub input_matrix: DMatrix<f64>,
    /// Contract outputs: one `load_cell_<cable>` per load cell, then `total_force` [N].
    pub outputs: Vec<OutputRow>,
    /// The tension row of every rope segment [N], for `min_tension` and slack checks.
    pub segments: Vec<OutputRow>,
    /// Axial stiffness k_j [N/m] of each entry of `segments` (same order), for the
    /// parameter values the model was evaluated with: a segment's tension is
    /// `T_j = k_j du_j` with `du_j = segments[j].q . q / k_j + ...` (the rows are `k_j g_j`).
    pub segment_stiffness: Vec<f64>,
    /// The rope contact of every sheave DOF, in DOF order (`sheave_contacts[i].dof == i + 1`
    /// for a reeving; empty for a model without sheaves).
    pub sheave_contacts: Vec<SheaveContact>,
    /// Friction coefficient of the sheaves' double-row cylindrical roller bearings
    /// (`fr` of eq. 7.51), dimensionless, >= 0.
    pub friction_coefficient: f64,
    /// Bore diameter of the sheaves' bearings (`d_bore` of eq. 7.51) [m], >= 0.
    pub bore_diameter: f64,
    /// The stinger's hinge A [m], ship frame (the origin of the buoyancy moments).
    pub hinge: [f64; 2],
    /// The parts that displace water, reference geometry ([`buoyancy`]).
    pub buoyancy: Vec<BuoyantPart>,
    /// Still water level [m], z in the ship frame, that `gravity_force` was evaluated with.
    pub water_level: f64,
    /// Water density [kg/m^3] that `gravity_force` was evaluated with.
    pub water_density: f64,
}

impl LinearModel {
    /// What the static buoyancy in `gravity_force` amounts to for gravity `g` [m/s^2] (the
    /// parameter set's, which `gravity_force` was evaluated with); `None`: no part
    /// displaces water.
    pub fn buoyancy_summary(&self, g: f64) -> Option<buoyancy::BuoyancySummary> {
        buoyancy::summary(self.hinge, &self.buoyancy, self.water_level, self.water_density, g)
    }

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
        if self.segment_stiffness.len() != self.segments.len() {
            return Err(LinearError::Dimension(format!(
                "segment_stiffness has {} entries for {} segments",
                self.segment_stiffness.len(),
                self.segments.len()
            )));
        }
        finite("segment_stiffness", &self.segment_stiffness)?;
        for (i, c) in self.sheave_contacts.iter().enumerate() {
            if c.dof == 0 || c.dof >= n || c.segments.iter().any(|&s| s >= self.segments.len()) {
                return Err(LinearError::Dimension(format!(
                    "sheave_contacts[{i}] refers to DOF {} and segments {:?} of {n} DOFs and {} segments",
                    c.dof,
                    c.segments,
                    self.segments.len()
                )));
            }
            finite(&format!("sheave_contacts[{i}]"), &[c.wrap_angle, c.radius])?;
        }
        finite(
            "friction/buoyancy constants",
            &[self.friction_coefficient, self.bore_diameter, self.water_level, self.water_density],
        )?;
        Ok(())
    }

    /// Half the bearing bore diameter [m]: the lever of the bearing friction force.
    pub fn bearing_radius(&self) -> f64 {
        0.5 * self.bore_diameter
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
