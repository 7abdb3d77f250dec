//! Engineering analyses on the linear hang-off model (`docs/analyses.md`, `docs/uplift.md`):
//!
//! - [`frf`]: complex frequency response from each ship motion to each output, natural
//!   frequencies, dynamic amplification (research question 2) and the governing motion
//!   (research question 5).
//! - [`response`]: a sea state (wave spectrum x RAO table) to the force response spectrum
//!   `S_F(w) = |sum_c H_c(w) RAO_c(w)|^2 S_eta(w)` and its moments.
//! - [`uplift`]: the probability that a force falls below a threshold at least once in a
//!   duration, from Rice's crossing rate and a Poisson assumption, and from a trace.
//! - [`montecarlo`]: seeded time-domain realisations (FFT random-phase synthesis, either of
//!   the force directly, of the nine inputs run through the exact propagator, or of them
//!   run through the vessel's FMU with [`fmu_drive`]).
//! - [`operability`]: the uplift probability over an Hs x Tp grid.
//! - [`timedomain`]: motion records and the exact propagator run over them.
//! - [`calibrate`] with [`optimise`] (bounded Nelder-Mead): fit named parameters to a record.
//! - [`sensitivity`] and [`uncertainty`]: thesis 7.11 and 7.10.
//! - [`stats`]: normal distribution, binomial confidence intervals, crossing counts.
//! - [`plot`]: SVG figures (plotters).
//! - [`study`]: one HTML report answering the thesis's five research questions.
//!
//! Units: SI everywhere in the library (N, m, rad, s, rad/s); the command line takes and
//! prints kN, hours and degrees where it says so. Frequencies are angular (`omega`, rad/s)
//! unless a name ends in `_hz`.

// `!(x > 0.0)` is meant: it is true for NaN too. Index loops run over parallel arrays
// (channels, grid points) where an index reads clearer than zipped iterators.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

pub mod calibrate;
pub mod fmu_drive;
pub mod frf;
pub mod montecarlo;
pub mod operability;
pub mod optimise;
pub mod plot;
pub mod response;
pub mod sensitivity;
pub mod stats;
pub mod study;
pub mod timedomain;
pub mod uncertainty;
pub mod uplift;

use std::path::{Path, PathBuf};

use hangoff_generator::model::ParameterKind;
use hangoff_generator::{DampingKind, Reeving};
use hangoff_linear::{LinearError, LinearModel, OutputRow, INPUT_NAMES};
use nalgebra::DVector;

/// Errors of the analyses. Each names the variable, option, file or column at fault.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    /// An output name the model does not have.
    #[error("unknown output '{name}'; the model's outputs are: {available}")]
    UnknownOutput { name: String, available: String },
    /// A parameter name the reeving file does not define.
    #[error("unknown parameter '{name}' ({context}); the parameters of {file} are: {available}")]
    UnknownParameter { name: String, context: String, file: String, available: String },
    /// A value out of its range: `name` is the option or variable.
    #[error("{name} = {}: {reason}", hangoff_linear::Shown(*.value))]
    InvalidValue { name: String, value: f64, reason: String },
    /// Anything else that is wrong with an input, with its own message.
    #[error("{0}")]
    Invalid(String),
    /// A file (or a column of it) that cannot be used.
    #[error("{}: {message}", path.display())]
    File { path: PathBuf, message: String },
    #[error(transparent)]
    Linear(#[from] LinearError),
    #[error(transparent)]
    Signal(#[from] crate::signal::SignalError),
    #[error(transparent)]
    Seastate(#[from] crate::seastate::SeastateError),
    #[error(transparent)]
    Review(#[from] crate::review::ReviewError),
    #[error(transparent)]
    Generator(#[from] hangoff_generator::GeneratorError),
    #[error(transparent)]
    Table(#[from] crate::master::SimulationError),
}

/// Result of the analyses.
pub type Result<T, E = AnalysisError> = std::result::Result<T, E>;

/// `Err(InvalidValue)` unless `value` is finite and strictly positive.
pub(crate) fn positive(name: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(AnalysisError::InvalidValue { name: name.into(), value, reason: "must be finite and positive".into() })
    }
}

/// Refuse a start-up skip that is not a number of seconds, 0 or more (`--skip`).
pub(crate) fn check_skip(skip_s: f64) -> Result<()> {
    if skip_s.is_finite() && skip_s >= 0.0 {
        Ok(())
    } else {
        Err(AnalysisError::InvalidValue { name: "--skip".into(), value: skip_s, reason: "must be a number of seconds, 0 or more".into() })
    }
}

/// The number of samples a start-up skip of `skip_s` [s] leaves out at interval `dt` [s], if
/// at least `keep` of the `len` samples remain. Compared in floating point: a huge skip
/// saturates the cast to usize, and `skip + keep` then wrapped round to a small number.
pub(crate) fn skipped_samples(skip_s: f64, dt: f64, len: usize, keep: usize) -> Option<usize> {
    let n = (skip_s / dt).round();
    (n >= 0.0 && n + keep as f64 <= len as f64).then_some(n as usize)
}

/// Refuse a "measured" column of `file` that is the time or one of the model's inputs (a
/// ship motion): taken for a force, its metres or radians would be read as newtons and
/// every figure computed from them would look plausible.
pub fn check_measured_column(file: &std::path::Path, column: &str) -> Result<()> {
    let what = if column == "time" {
        "the time"
    } else if hangoff_linear::INPUT_NAMES.contains(&column) {
        "a ship motion (an input of the model)"
    } else {
        return Ok(());
    };
    Err(AnalysisError::File { path: file.into(), message: format!("column '{column}' is {what}, not a measured force") })
}

/// A response quantity the analyses can look at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputSel {
    /// Row `i` of [`LinearModel::outputs`] (`load_cell_<cable>`, `total_force`) [N].
    Row(usize),
    /// The stinger rotation phi = q[0] [rad].
    Phi,
    /// Generalised coordinate `q[d]` (e.g. `alpha_6`, a sheave rotation) [rad].
    Dof(usize),
    /// The smallest rope-segment tension (min over [`LinearModel::segments`]) [N]: not a
    /// linear output; every analysis says how it treats it.
    MinTension,
}

impl OutputSel {
    /// Look up an output by its contract name: `load_cell_<cable>`, `total_force`, `phi`,
    /// `min_tension`, or a DOF name (`alpha_<id>`). Errors: [`AnalysisError::UnknownOutput`] listing the names.
    pub fn parse(model: &LinearModel, name: &str) -> Result<OutputSel> {
        if name == "phi" {
            return Ok(OutputSel::Phi);
        }
        if name == "min_tension" {
            return Ok(OutputSel::MinTension);
        }
        if let Some(d) = model.dof_names.iter().position(|n| n == name && name != "phi") {
            return Ok(OutputSel::Dof(d));
        }
        match model.outputs.iter().position(|o| o.name == name) {
            Some(i) => Ok(OutputSel::Row(i)),
            None => Err(AnalysisError::UnknownOutput { name: name.into(), available: output_names(model).join(", ") }),
        }
    }

    /// The contract name.
    pub fn name(self, model: &LinearModel) -> String {
        match self {
            OutputSel::Row(i) => model.outputs[i].name.clone(),
            OutputSel::Phi => "phi".into(),
            OutputSel::Dof(d) => model.dof_names[d].clone(),
            OutputSel::MinTension => "min_tension".into(),
        }
    }

    /// SI unit of the quantity.
    pub fn unit(self) -> &'static str {
        match self {
            OutputSel::Phi | OutputSel::Dof(_) => "rad",
            _ => "N",
        }
    }

    /// The linear rows that make the quantity: one row, or every segment for
    /// `min_tension`. phi is the row `q = e_0`.
    pub fn rows(self, model: &LinearModel) -> Vec<OutputRow> {
        match self {
            OutputSel::Row(i) => vec![model.outputs[i].clone()],
            OutputSel::Phi => vec![phi_row(model)],
            OutputSel::Dof(d) => {
                let mut row = OutputRow::zeros(model.dof_names[d].clone(), model.n_dof());
                row.q[d] = 1.0;
                vec![row]
            }
            OutputSel::MinTension => model.segments.clone(),
        }
    }
}

/// Every name [`OutputSel::parse`] accepts.
pub fn output_names(model: &LinearModel) -> Vec<String> {
    model.outputs.iter().map(|o| o.name.clone()).chain(["phi".to_string(), "min_tension".to_string()]).collect()
}

/// The output row `y = phi = q[0]`.
pub fn phi_row(model: &LinearModel) -> OutputRow {
    let mut row = OutputRow::zeros("phi", model.n_dof());
    row.q[0] = 1.0;
    row
}

/// Static equilibrium under gravity with the ship at rest: q [rad] and the value of each
/// row [row unit].
pub fn static_values(model: &LinearModel, rows: &[OutputRow]) -> Result<(DVector<f64>, Vec<f64>)> {
    let u0 = DVector::zeros(INPUT_NAMES.len());
    let q = hangoff_linear::static_equilibrium(model, &u0)?;
    let qd = DVector::zeros(q.len());
    let values = rows.iter().map(|r| r.eval(&q, &qd, &u0)).collect();
    Ok((q, values))
}

/// Whether an output's standard deviation `std` about its mean `mean` is no response at
/// all: zero, or rounding (below 1e-9 of the mean's size), as from a record without motion
/// or with its motion outside the band. Ratios to such a figure are noise.
pub(crate) fn no_response(std: f64, mean: f64) -> bool {
    !(std > 1e-9 * mean.abs())
}

/// Refuse a model whose static equilibrium its linearisation cannot describe
/// ([`hangoff_linear::check_equilibrium`]: a rope segment that pushes, or a rotation far
/// from the reference geometry). Such a file is wrong (its points, stiffnesses or units),
/// and every result from it would be meaningless; `what` names it ("file (set s)").
pub fn check_static_equilibrium(model: &LinearModel, what: &str) -> Result<()> {
    let u0 = DVector::zeros(INPUT_NAMES.len());
    let q = hangoff_linear::static_equilibrium(model, &u0)?;
    hangoff_linear::check_equilibrium(model, &q, &u0).map_err(|problem| AnalysisError::Invalid(format!("{what}: {problem}: {}", problem.remedy(model))))
}

/// A reeving file, one of its parameter sets, and the parameter values and damping model
/// that set gives: the starting point of every analysis that varies parameters.
#[derive(Debug, Clone)]
pub struct ModelSetup {
    pub reeving: Reeving,
    /// The set's name (`None`: the file's own `[parameters]`).
    pub set: Option<String>,
    /// Parameter values of the set, in [`hangoff_generator::Model::parameters`] order.
    pub values: Vec<f64>,
    /// Damping model of the set.
    pub damping: DampingKind,
}

/// What a reeving's static buoyancy amounts to for its parameter values `values` (`model`
/// evaluated with them, whose static forcing holds it, with their g); `None` when no part
/// of the stinger displaces water.
pub fn buoyancy_of(reeving: &Reeving, values: &[f64], model: &LinearModel) -> Option<hangoff_linear::buoyancy::BuoyancySummary> {
    let g = reeving.model.parameter_index(hangoff_generator::validate::GRAVITY).map(|i| values[i])?;
    model.buoyancy_summary(g)
}

impl ModelSetup {
    /// Load `path` and select `set`. Errors name the file and field (generator errors) or
    /// list the available sets.
    pub fn load(path: &Path, set: Option<&str>) -> Result<Self> {
        let reeving = Reeving::load(path)?;
        Self::from_reeving(reeving, set)
    }

    /// As [`ModelSetup::load`] for a reeving already read. The set's static equilibrium
    /// must be one the linear model describes ([`check_static_equilibrium`]), and its
    /// natural modes must be resolvable (every dynamic analysis needs them).
    pub fn from_reeving(reeving: Reeving, set: Option<&str>) -> Result<Self> {
        let s = reeving.set(set)?;
        let values = reeving.model.parameter_values(s);
        let damping = reeving.model.damping_for(s);
        let setup = ModelSetup { reeving, set: set.map(str::to_string), values, damping };
        let model = setup.model();
        check_static_equilibrium(&model, &setup.label())?;
        hangoff_linear::modes(&model.mass, &model.stiffness).map_err(|e| AnalysisError::Invalid(format!("{}: {e}", setup.label())))?;
        Ok(setup)
    }

    /// The numeric model of the set.
    pub fn model(&self) -> LinearModel {
        self.reeving.linear_model_with(&self.values, self.damping)
    }

    /// What the set's static buoyancy amounts to (`None`: no part of the stinger displaces
    /// water in the reeving file).
    pub fn buoyancy(&self) -> Option<hangoff_linear::buoyancy::BuoyancySummary> {
        buoyancy_of(&self.reeving, &self.values, &self.model())
    }

    /// The numeric model for other parameter values (checked against each parameter's
    /// kind: masses and stiffnesses positive, damping non-negative, fractions in [0, 1)).
    pub fn model_with(&self, values: &[f64]) -> Result<LinearModel> {
        if values.len() != self.values.len() {
            return Err(AnalysisError::Invalid(format!(
                "{} parameter values given, {} has {}",
                values.len(),
                self.file(),
                self.values.len()
            )));
        }
        for (p, &v) in self.reeving.model.parameters.iter().zip(values) {
            if let Some(reason) = ParameterKind::violation(p.kind, v) {
                return Err(AnalysisError::InvalidValue { name: format!("parameter {}", p.name), value: v, reason: reason.into() });
            }
        }
        Ok(self.reeving.linear_model_with(values, self.damping))
    }

    /// Parameter names in file order.
    pub fn parameter_names(&self) -> Vec<String> {
        self.reeving.model.parameters.iter().map(|p| p.name.clone()).collect()
    }

    /// Index of a parameter; `context` says where the name came from (e.g. `--fit`).
    pub fn parameter_index(&self, name: &str, context: &str) -> Result<usize> {
        self.reeving.model.parameter_index(name).ok_or_else(|| AnalysisError::UnknownParameter {
            name: name.into(),
            context: context.into(),
            file: self.file(),
            available: self.parameter_names().join(", "),
        })
    }

    /// The reeving file's path as text.
    pub fn file(&self) -> String {
        self.reeving.model.file.display().to_string()
    }

    /// `file (set NAME)` for reports ([`set_label`]).
    pub fn label(&self) -> String {
        set_label(&self.reeving.model.file, self.set.as_deref())
    }
}

/// `file (set NAME)`, or the file alone for its own values: how messages and reports name
/// a model.
pub fn set_label(file: &Path, set: Option<&str>) -> String {
    match set {
        Some(s) => format!("{} (set {s})", file.display()),
        None => file.display().to_string(),
    }
}

/// The sheave of the first load-cell cable next to its load cell (Audacia: sheave 6, the
/// thesis's choice in 7.11.1: joined to both a K1 and a K2 part). `None` if no cable has a
/// load cell or the load-cell part does not touch a sheave.
pub fn load_cell_sheave(reeving: &Reeving) -> Option<u32> {
    use hangoff_generator::model::Element;
    let m = &reeving.model;
    let cable = m.cables.iter().find(|c| c.load_cell.is_some())?;
    let seg = &cable.segments[cable.load_cell_segment()?];
    [&seg.a, &seg.b].into_iter().find_map(|e| match e {
        Element::Sheave(i) => Some(m.sheaves[*i].id),
        _ => None,
    })
}

/// DOF index of `alpha_<id>`.
pub fn sheave_dof(model: &LinearModel, id: u32) -> Result<usize> {
    let name = format!("alpha_{id}");
    model.dof_names.iter().position(|n| *n == name).ok_or_else(|| {
        AnalysisError::Invalid(format!(
            "the model has no sheave {id} (DOF {name}); its sheave DOFs are {}",
            model.dof_names[1..].join(", ")
        ))
    })
}
