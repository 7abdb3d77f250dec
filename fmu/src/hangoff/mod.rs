//! The hang-off model behind the FMI layer: the generated items of one vessel
//! ([`Spec`]) driven by `hangoff_linear`'s exact propagator.
//!
//! # Variables (docs/generated-code.md)
//! - inputs vr 0-8: ship motions at the CoG (surge [m], heave [m], pitch [rad], their rates
//!   and accelerations, model.md order and signs);
//! - outputs vr 100..: `load_cell_<cable>` [N] per load cell, `total_force` [N], `phi`
//!   [rad], `min_tension` [N] (positive in tension);
//! - parameters vr 1000 + i: the reeving file's named parameters (fixed; settable before
//!   `fmi2ExitInitializationMode`; NaN and infinities are refused when set, range
//!   violations such as a negative stiffness at `fmi2ExitInitializationMode`);
//! - vr 2000 `damping_model` (index into the generated `DAMPING_MODELS`), vr 2001
//!   `integrator` (0 automatic, 1 direct, 2 modal), vr 2002/2003 `slack`/`friction`
//!   (Boolean, default false), vr 2004/2005 `event_tolerance` [s] / `peak_tolerance` [N],
//!   vr 2006 `sheave_inertia` (Boolean: the full switching model instead of quasi-static
//!   sheaves), vr 2007 `friction_chord` (Boolean: the chord friction mode of the
//!   quasi-static sheaves);
//! - outputs after `min_tension`: `peak_tension` [N] (Real), `slack_segments` (Integer)
//!   and `any_slack` (Boolean).
//!
//! # Slack and friction ([`switching`], docs/fmu.md)
//! With both off the linear [`Propagator`] runs as before, bit for bit. With either on,
//! `hangoff_linear::switching::SwitchingPropagator` replaces it (quasi-static sheaves, or
//! the full model with `sheave_inertia`): same static start, same piecewise-linear inputs,
//! outputs from its effective (slack: zero) segment tensions.
//!
//! # Initialisation
//! `fmi2ExitInitializationMode` builds the linear model for the parameter values, and puts
//! the state at the static equilibrium `K q = f_g + B u(t0)` for the inputs set at the
//! start time (thesis eq. 7.66) with zero velocities, so constant inputs keep it at rest.
//!
//! # Inputs between communication points
//! Each input is linear over a communication step: `u(t) = u_k + s_k (t - t_k)`, which the
//! propagator integrates exactly (first-order hold). The slope `s_k` of an input is, per
//! communication point (the standard says input values and their derivatives are "set with
//! respect to the beginning of a communication time step", section 4.2.1):
//! - the value given with `fmi2SetRealInputDerivatives` (order 1) at this point, whether
//!   it came before or after `fmi2SetReal`;
//! - else 0 when a new value was set with `fmi2SetReal` at this point (a value without a
//!   derivative is held: zero-order hold, what a master that never sets derivatives expects);
//! - else the previous step's slope, and the value continues along its line
//!   (`u_{k+1} = u_k + s_k h`): an input the master leaves alone keeps the line it described.
//!
//! # Saved states ([`snapshot`])
//! [`CoSimModel::snapshot`] holds the parameters, inputs, slopes, flags and the
//! propagator's own state, so restoring continues bit for bit (in this or another
//! instance of the same FMU: the numerics are rebuilt from the same parameters
//! deterministically when needed).

use std::marker::PhantomData;
use std::ops::Range;

use hangoff_linear::propagate::{Integrator, Propagator};
use hangoff_linear::switching::SwitchingState;
use hangoff_linear::{LinearModel, OutputRow, Shown};
use nalgebra::DVector;

use crate::descriptors::{Parameter, Variable};
use crate::fmi2::{CoSimModel, Experiment, MachineState, ModelError};

mod snapshot;
mod switching;

use snapshot::Snapshot;
use switching::{build_hybrid, Hybrid, Switching};

/// Number of inputs (model.md).
pub const N_INPUTS: usize = 9;

/// What a master can do about a step whose outputs overflow.
const STEP_REMEDY: &str = "restore an earlier FMU state or reset";

/// First value reference of each group (docs/generated-code.md).
pub const VR_OUTPUTS: u32 = 100;
pub const VR_PARAMETERS: u32 = 1000;
pub const VR_DAMPING_MODEL: u32 = 2000;
pub const VR_INTEGRATOR: u32 = 2001;
pub const VR_SLACK: u32 = 2002;
pub const VR_FRICTION: u32 = 2003;
pub const VR_EVENT_TOLERANCE: u32 = 2004;
pub const VR_PEAK_TOLERANCE: u32 = 2005;
pub const VR_SHEAVE_INERTIA: u32 = 2006;
pub const VR_FRICTION_CHORD: u32 = 2007;

/// The generated items of one vessel (docs/generated-code.md), gathered for the runtime.
#[derive(Clone, Copy)]
pub struct Spec {
    pub model_identifier: &'static str,
    pub guid: &'static str,
    pub model_name: &'static str,
    pub dof_names: &'static [&'static str],
    pub parameters: &'static [Parameter],
    pub damping_models: &'static [&'static str],
    pub default_damping_model: i32,
    pub output_names: &'static [&'static str],
    pub variables: &'static [Variable],
    /// The evaluated model for parameter values (PARAMETERS order) and damping index.
    pub linear_model: fn(&[f64], i32) -> LinearModel,
}

/// A type naming one vessel's [`Spec`] (the FMU's generated one, or a test's).
pub trait VesselSpec: 'static {
    const SPEC: Spec;
}

/// What a variable of the table is to this model.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Role {
    Input(usize),
    /// Index into the propagator's output vector (contract rows, then phi).
    Output(usize),
    MinTension,
    PeakTension,
    SlackSegments,
    AnySlack,
    Parameter(usize),
    DampingModel,
    Integrator,
    Slack,
    Friction,
    EventTolerance,
    PeakTolerance,
    SheaveInertia,
    FrictionChord,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
enum Phase {
    /// Instantiated: values may be set, nothing is built.
    Setup = 0,
    /// Between enter and exit of initialisation mode.
    Initialising = 1,
    /// After exit: stepping.
    Running = 2,
}

impl Phase {
    fn said(self) -> &'static str {
        match self {
            Phase::Setup => "before initialisation",
            Phase::Initialising => "in initialisation mode",
            Phase::Running => "after initialisation",
        }
    }
}

/// The propagator and what it was built from.
struct Numerics {
    params: Vec<f64>,
    damping_model: i32,
    integrator_choice: i32,
    switching: Switching,
    model: LinearModel,
    /// The linear propagator (slack and friction off) ...
    propagator: Option<Propagator>,
    /// ... or the switching model (either on).
    hybrid: Option<Box<Hybrid>>,
    /// Rows given to the propagator: the contract outputs, `phi`, then every segment.
    n_outputs: usize,
    out: Vec<f64>,
}

/// The hang-off co-simulation model for vessel `S`.
pub struct HangoffModel<S: VesselSpec> {
    roles: Vec<Role>,
    params: Vec<f64>,
    damping_model: i32,
    integrator: i32,
    switching: Switching,
    /// slack_segments at the point the outputs were computed for.
    n_slack: i32,
    /// Input values at the current communication point (SI, model.md order).
    u: [f64; N_INPUTS],
    /// Input slopes [unit/s] for the next step (see the module docs for the rule).
    du: [f64; N_INPUTS],
    value_set: [bool; N_INPUTS],
    slope_set: [bool; N_INPUTS],
    phase: Phase,
    numerics: Option<Numerics>,
    /// Output values by propagator row (contract rows, then phi), then min_tension and
    /// peak_tension; the rows are valid when `rows_fresh`, min_tension, peak_tension and
    /// `n_slack` when `min_fresh`. Outputs are computed
    /// when read (fmi2GetReal), only those asked for, and kept until the next step or set.
    values: Vec<f64>,
    rows_fresh: bool,
    min_fresh: bool,
    /// Every output at this point is known to be finite (a step's bound check or
    /// evaluation showed it, and no value has been set since), so reading them needs no
    /// check of its own.
    outputs_finite: bool,
    /// Outputs asked for by the fmi2GetReal in progress (CoSimModel::request_output).
    want_rows: bool,
    want_min: bool,
    _vessel: PhantomData<S>,
}

fn linear_error(e: hangoff_linear::LinearError) -> String {
    e.to_string()
}

impl<S: VesselSpec> HangoffModel<S> {
    fn spec() -> Spec {
        S::SPEC
    }

    /// Roles of the variable table, from the value-reference layout.
    fn roles() -> Vec<Role> {
        let spec = Self::spec();
        let n_rows = spec.output_names.len();
        spec.variables
            .iter()
            .map(|v| match v.vr {
                vr if (vr as usize) < N_INPUTS => Role::Input(vr as usize),
                vr if (VR_OUTPUTS..VR_OUTPUTS + n_rows as u32 + 1).contains(&vr) => Role::Output((vr - VR_OUTPUTS) as usize),
                vr if vr == VR_OUTPUTS + n_rows as u32 + 1 => Role::MinTension,
                vr if vr == VR_OUTPUTS + n_rows as u32 + 2 => Role::PeakTension,
                vr if vr == VR_OUTPUTS + n_rows as u32 + 3 => Role::SlackSegments,
                vr if vr == VR_OUTPUTS + n_rows as u32 + 4 => Role::AnySlack,
                vr if (VR_PARAMETERS..VR_PARAMETERS + spec.parameters.len() as u32).contains(&vr) => Role::Parameter((vr - VR_PARAMETERS) as usize),
                VR_DAMPING_MODEL => Role::DampingModel,
                VR_INTEGRATOR => Role::Integrator,
                VR_SLACK => Role::Slack,
                VR_FRICTION => Role::Friction,
                VR_EVENT_TOLERANCE => Role::EventTolerance,
                VR_PEAK_TOLERANCE => Role::PeakTolerance,
                VR_SHEAVE_INERTIA => Role::SheaveInertia,
                VR_FRICTION_CHORD => Role::FrictionChord,
                vr => panic!("variable {} has value reference {vr}, outside the layout of docs/generated-code.md", v.name),
            })
            .collect()
    }

    /// The integrator that choice `c` (0 automatic, 1 direct, 2 modal) means for `model`:
    /// automatic is modal when the damping is classical by construction (none, modal,
    /// Rayleigh) and direct for a physical damping matrix (viscous, rope).
    pub fn integrator_for(c: i32, model: &LinearModel) -> Integrator {
        match c {
            1 => Integrator::Direct,
            2 => Integrator::Modal,
            _ => Integrator::automatic(&model.damping),
        }
    }

    /// Check every parameter against its kind (ParameterKind::violation).
    fn check_parameters(&self) -> Result<(), String> {
        Self::check_parameter_values(&self.params)
    }

    fn check_parameter_values(params: &[f64]) -> Result<(), String> {
        let spec = Self::spec();
        let bad: Vec<String> = spec
            .parameters
            .iter()
            .zip(params)
            .filter_map(|(p, v)| {
                p.kind
                    .violation(*v)
                    .map(|why| {
                        // A dimensionless parameter's unit "1" would read as a second number.
                        let unit = if p.unit == "1" || p.unit.is_empty() { String::new() } else { format!(" {}", p.unit) };
                        format!("parameter {} = {}{unit}: {why}", p.name, hangoff_linear::Shown(*v))
                    })
            })
            .collect();
        if bad.is_empty() {
            Ok(())
        } else {
            Err(format!("invalid parameter values: {}", bad.join("; ")))
        }
    }

    /// Whether the present numerics were built from exactly these values.
    fn numerics_match(&self, params: &[f64], damping_model: i32, integrator: i32, switching: &Switching) -> bool {
        self.numerics.as_ref().is_some_and(|n| {
            n.damping_model == damping_model
                && n.integrator_choice == integrator
                && n.switching.same(switching)
                && n.params.len() == params.len()
                && n.params
                    .iter()
                    .zip(params)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
        })
    }

    /// The rule for an Integer parameter's value (fmi2SetInteger, and a restored state).
    fn check_integer_role(role: Role, value: i32) -> Result<(), String> {
        match role {
            Role::DampingModel => {
                let names = Self::spec().damping_models;
                if usize::try_from(value).is_ok_and(|i| i < names.len()) {
                    Ok(())
                } else {
                    let list: Vec<String> = names
                        .iter()
                        .enumerate()
                        .map(|(i, n)| format!("{i} = {n}"))
                        .collect();
                    Err(format!("must be one of {}", list.join(", ")))
                }
            }
            Role::Integrator => {
                if (0..=2).contains(&value) {
                    Ok(())
                } else {
                    Err("must be 0 (automatic), 1 (direct) or 2 (modal)".into())
                }
            }
            r => Err(format!("{r:?} is not an Integer variable")),
        }
    }

    /// Evaluate the generated model and build its propagator (after the parameter check).
    fn build_numerics(
        params: &[f64],
        damping_model: i32,
        integrator_choice: i32,
        switching: Switching,
    ) -> Result<Numerics, String> {
        let spec = Self::spec();
        let model = (spec.linear_model)(params, damping_model);
        if switching.on() {
            let hybrid = build_hybrid(&model, spec.output_names, &switching)?;
            let n_outputs = model.outputs.len() + 1;
            return Ok(Numerics {
                params: params.to_vec(),
                damping_model,
                integrator_choice,
                switching,
                model,
                propagator: None,
                hybrid: Some(Box::new(hybrid)),
                n_outputs,
                out: Vec::new(),
            });
        }
        let n_dof = model.n_dof();
        let mut rows: Vec<OutputRow> = model.outputs.clone();
        let mut phi = OutputRow::zeros("phi", n_dof);
        phi.q[0] = 1.0;
        rows.push(phi);
        let n_outputs = rows.len();
        rows.extend(model.segments.iter().cloned());
        let integrator = Self::integrator_for(integrator_choice, &model);
        let propagator = Propagator::new(&model, integrator, rows).map_err(|e| {
            format!(
                "cannot build the {integrator:?} integrator for these parameters: {}",
                linear_error(e)
            )
        })?;
        let out = vec![0.0; propagator.n_outputs()];
        Ok(Numerics {
            params: params.to_vec(),
            damping_model,
            integrator_choice,
            switching,
            model,
            propagator: Some(propagator),
            hybrid: None,
            n_outputs,
            out,
        })
    }

    /// The numerics for the current parameters, reusing the present ones when they match.
    fn ensure_numerics(&mut self) -> Result<&mut Numerics, String> {
        if !self.numerics_match(&self.params, self.damping_model, self.integrator, &self.switching) {
            self.check_parameters()?;
            self.numerics = Some(Self::build_numerics(
                &self.params,
                self.damping_model,
                self.integrator,
                self.switching,
            )?);
        }
        Ok(self.numerics.as_mut().expect("built above"))
    }

    /// Build the numerics and put the state at the static equilibrium for the current
    /// inputs (thesis eq. 7.66), velocities zero.
    fn initialise_state(&mut self) -> Result<(), String> {
        let u = DVector::from_row_slice(&self.u);
        let n = self.ensure_numerics()?;
        let q = hangoff_linear::statics::static_equilibrium(&n.model, &u)
            .map_err(|e| format!("no static equilibrium: {}", linear_error(e)))?;
        // The run starts from this state: one in which a rope pushes (a stinger that floats)
        // or far from the reference geometry is no state of the system, and the switching
        // model would start it flying off its slack ropes.
        hangoff_linear::check_equilibrium(&n.model, &q, &u).map_err(|problem| {
            let mut hint = problem.remedy(&n.model);
            // The inputs at the start are as likely a cause of a rotation far off (or of
            // numbers that overflow) as the parameters: a pitch given in degrees. Those that
            // move the equilibrium are named (surge and heave displacements do not).
            if !matches!(problem, hangoff_linear::UnfitEquilibrium::SegmentPushes { .. }) {
                hint += &format!(
                    ", and the inputs at the start time (pitch {} rad, surge_acc {} m/s2, heave_acc {} m/s2, pitch_acc {} rad/s2)",
                    Shown(u[2]),
                    Shown(u[6]),
                    Shown(u[7]),
                    Shown(u[8])
                );
            }
            format!("no hanging equilibrium for these parameters and inputs: {problem}: {hint}")
        })?;
        let qd = DVector::zeros(q.len());
        let u0 = self.u;
        let n = self.numerics.as_mut().expect("built above");
        n.set_state(&q, &qd, &u0)?;
        self.invalidate();
        Ok(())
    }

    /// Forget the computed outputs (after a step, a set, a restore).
    fn invalidate(&mut self) {
        self.rows_fresh = false;
        self.min_fresh = false;
        self.outputs_finite = false;
    }

    /// The evaluated linear model in use (after initialisation).
    pub fn linear_model(&self) -> Option<&LinearModel> {
        self.numerics.as_ref().map(|n| &n.model)
    }

    /// The physical state (q [rad], qd [rad/s]) after initialisation.
    pub fn state(&self) -> Option<(DVector<f64>, DVector<f64>)> {
        self.numerics.as_ref().map(|n| match (&n.propagator, &n.hybrid) {
            (Some(p), _) => p.physical_state(),
            (None, Some(h)) => (h.propagator.q(), h.propagator.qd()),
            (None, None) => unreachable!("numerics have a propagator"),
        })
    }

    /// Which segments are slack now, when slack or friction is on and the model is
    /// initialised.
    pub fn slack_segments(&self) -> Option<Vec<bool>> {
        self.numerics.as_ref()?.hybrid.as_ref().map(|h| h.propagator.slack_segments())
    }

    /// The switching model's saved state (switch states included), when slack or friction
    /// is on and the model is initialised.
    pub fn switching_state(&self) -> Option<SwitchingState> {
        self.numerics.as_ref()?.hybrid.as_ref().map(|h| h.propagator.state())
    }

    /// The switches of the last step (times from the step's start) with slack or friction on.
    pub fn last_events(&self) -> Option<&[hangoff_linear::hybrid::Event]> {
        self.numerics.as_ref()?.hybrid.as_ref().map(|h| h.propagator.last_events())
    }

    /// Replace the physical state (after initialisation), e.g. to start a free-vibration
    /// test away from equilibrium. Errors before initialisation or on a wrong length.
    pub fn set_state(&mut self, q: &DVector<f64>, qd: &DVector<f64>) -> Result<(), String> {
        let Some(n) = self.numerics.as_mut() else {
            return Err("the model is not initialised".into());
        };
        let n_dof = n.model.n_dof();
        if q.len() != n_dof || qd.len() != n_dof {
            return Err(format!(
                "the state has {} DOFs, not {}/{}",
                n_dof,
                q.len(),
                qd.len()
            ));
        }
        n.set_state(q, qd, &self.u)?;
        self.invalidate();
        Ok(())
    }

    /// The slopes for the step from the current point (module docs).
    fn step_slopes(&self) -> [f64; N_INPUTS] {
        std::array::from_fn(|i| {
            if self.slope_set[i] {
                self.du[i]
            } else if self.value_set[i] {
                0.0
            } else {
                self.du[i]
            }
        })
    }

    /// Compute the outputs not yet fresh among the contract rows and phi (`rows`) and
    /// min_tension (`min`). Every value is the same bits whichever of them are computed
    /// together (the propagator evaluates each row the same way).
    fn compute_values(&mut self, rows: bool, min: bool) {
        let Some(n) = self.numerics.as_mut() else {
            return;
        };
        let rows = rows && !self.rows_fresh;
        let min = min && !self.min_fresh;
        if !(rows || min) {
            return;
        }
        self.values.resize(n.n_outputs + 2, 0.0);
        if let Some(h) = &n.hybrid {
            // Everything at once from the effective (slack: zero) segment tensions.
            self.n_slack = h.values(&self.u, &mut self.values);
            self.rows_fresh = true;
            self.min_fresh = true;
            return;
        }
        let p = n.propagator.as_ref().expect("linear numerics");
        let segments = n.n_outputs..n.out.len();
        if min {
            // The segment rows share blocks with the contract rows: evaluate all at once.
            let m = p.min_output(&self.u, &mut n.out, segments.clone());
            self.values[..n.n_outputs].copy_from_slice(&n.out[..n.n_outputs]);
            self.values[n.n_outputs] = m;
            // The linear path tracks no peak between points: the largest tension now.
            self.values[n.n_outputs + 1] = n.out[segments].iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
            self.n_slack = 0;
            self.rows_fresh = true;
            self.min_fresh = true;
        } else {
            p.outputs_range(&self.u, 0..n.n_outputs, &mut self.values[..n.n_outputs]);
            self.rows_fresh = true;
        }
    }

    fn compute_all_values(&mut self) {
        self.compute_values(true, true);
    }

    /// The range of `u` that variables `first..first + n` are, if they are inputs in order.
    /// The layer calls the fast paths only for runs of consecutive value references, and
    /// the roles follow the value references, so the first and the last role tell.
    #[inline]
    fn input_range(&self, first: usize, n: usize) -> Option<Range<usize>> {
        let last = first.checked_add(n.checked_sub(1)?)?;
        match (self.roles.get(first)?, self.roles.get(last)?) {
            (&Role::Input(j), &Role::Input(l)) if l == j + n - 1 && l < N_INPUTS => Some(j..l + 1),
            _ => None,
        }
    }

    /// The range of `values` that variables `first..first + n` are, if they are outputs in
    /// order (what [`CoSimModel::get_real`] reads for each; as for `input_range`).
    #[inline]
    fn output_range(&self, first: usize, n: usize) -> Option<Range<usize>> {
        let last = first.checked_add(n.checked_sub(1)?)?;
        let (j, l) = (self.value_index(*self.roles.get(first)?)?, self.value_index(*self.roles.get(last)?)?);
        (l == j + n - 1 && l < self.values.len()).then_some(j..l + 1)
    }

    /// Where a Real output's value is kept in `values`: the propagator rows (contract rows,
    /// phi) in order, then min_tension and peak_tension; `None` for any other role.
    #[inline]
    fn value_index(&self, role: Role) -> Option<usize> {
        match role {
            Role::Output(j) => Some(j),
            Role::MinTension => self.values.len().checked_sub(2),
            Role::PeakTension => self.values.len().checked_sub(1),
            _ => None,
        }
    }

    /// The discard of a step whose output `k` (index into `values`) is not finite.
    #[cold]
    fn non_finite_output(&self, k: usize, slopes: &[f64; N_INPUTS], remedy: &str) -> ModelError {
        ModelError::discard(format!("output {} is no longer finite (inputs {:?}, slopes {:?}); {remedy}", self.output_name(k), self.u, slopes))
    }

    /// The discard of a step at whose end input values `u_end` are not all finite.
    #[cold]
    fn overflowing_input(&self, u_end: &[f64; N_INPUTS], slopes: &[f64; N_INPUTS], h: f64) -> ModelError {
        let k = u_end.iter().position(|v| !v.is_finite()).unwrap_or(0);
        let name = Self::input_variable(k).map_or("?", |v| v.name);
        ModelError::discard(format!(
            "input {name} = {} with slope {} would not be finite at the end of the step of {} s; take shorter steps or set a smaller derivative",
            Shown(self.u[k]),
            Shown(slopes[k]),
            Shown(h)
        ))
    }

    /// Input `k`'s variable (its value reference is `k`, docs/generated-code.md).
    fn input_variable(k: usize) -> Option<&'static Variable> {
        Self::spec().variables.iter().find(|v| v.vr == k as u32)
    }

    /// The name of the output at index `k` of `values`.
    fn output_name(&self, k: usize) -> &'static str {
        Self::spec().variables.iter().zip(&self.roles).find(|(_, r)| self.value_index(**r) == Some(k)).map_or("?", |(v, _)| v.name)
    }
}

impl<S: VesselSpec> HangoffModel<S> {
    /// Move the inputs to the end of a step of `h` with `slopes`; returns what they were
    /// (values, slopes, which were set at this point), for [`Self::put_back_inputs`].
    fn advance_inputs(&mut self, slopes: [f64; N_INPUTS], h: f64) -> InputsAtPoint {
        let before = (self.u, self.du, self.value_set, self.slope_set);
        for (u, s) in self.u.iter_mut().zip(&slopes) {
            *u += s * h;
        }
        self.du = slopes;
        self.value_set = [false; N_INPUTS];
        self.slope_set = [false; N_INPUTS];
        before
    }

    /// Undo [`Self::advance_inputs`] after a step whose outputs overflow (the fmi2Discard
    /// leaves the instance at the communication point it started from, which is
    /// fmi2LastSuccessfulTime, with that point's outputs).
    fn put_back_inputs(&mut self, (u, du, value_set, slope_set): InputsAtPoint) {
        (self.u, self.du, self.value_set, self.slope_set) = (u, du, value_set, slope_set);
        self.invalidate();
    }
}

/// The inputs at a communication point: values, slopes, and which of each the master set
/// there.
type InputsAtPoint = ([f64; N_INPUTS], [f64; N_INPUTS], [bool; N_INPUTS], [bool; N_INPUTS]);

impl Numerics {
    /// Put the propagator at (q, qd) with the inputs `u` (the switching model re-derives
    /// its switch states from the state; peak_tension is then the largest tension now).
    fn set_state(&mut self, q: &DVector<f64>, qd: &DVector<f64>, u: &[f64; N_INPUTS]) -> Result<(), String> {
        if let Some(p) = self.propagator.as_mut() {
            return p.set_physical_state(q, qd).map_err(linear_error);
        }
        let h = self.hybrid.as_mut().expect("numerics have a propagator");
        h.propagator.set_state(q, qd, u).map_err(linear_error)?;
        h.peak = f64::NEG_INFINITY;
        Ok(())
    }
}

/// Whether every value is finite (branch-free: it vectorises).
#[inline]
fn all_finite(values: &[f64]) -> bool {
    values.iter().fold(true, |ok, x| ok & x.is_finite())
}

/// `dst[r] = values` and `set[r] = true` (straight array stores for the usual run of all
/// the inputs).
#[inline]
fn set_run(dst: &mut [f64; N_INPUTS], set: &mut [bool; N_INPUTS], r: Range<usize>, values: &[f64]) {
    if let Ok(all) = <&[f64; N_INPUTS]>::try_from(values) {
        *dst = *all;
        *set = [true; N_INPUTS];
    } else {
        dst[r.clone()].copy_from_slice(values);
        set[r].fill(true);
    }
}

impl<S: VesselSpec> CoSimModel for HangoffModel<S> {
    const GUID: &'static str = S::SPEC.guid;
    const MODEL_IDENTIFIER: &'static str = S::SPEC.model_identifier;
    const MAX_INPUT_DERIVATIVE_ORDER: i32 = 1;

    fn variables() -> &'static [Variable] {
        Self::spec().variables
    }

    fn new() -> Self {
        let spec = Self::spec();
        HangoffModel {
            roles: Self::roles(),
            params: spec.parameters.iter().map(|p| p.start).collect(),
            damping_model: spec.default_damping_model,
            integrator: 0,
            switching: Switching::DEFAULT,
            n_slack: 0,
            u: std::array::from_fn(|i| Self::input_variable(i).and_then(|v| v.start).unwrap_or(0.0)),
            du: [0.0; N_INPUTS],
            value_set: [false; N_INPUTS],
            slope_set: [false; N_INPUTS],
            phase: Phase::Setup,
            numerics: None,
            values: Vec::new(),
            rows_fresh: false,
            min_fresh: false,
            outputs_finite: false,
            want_rows: false,
            want_min: false,
            _vessel: PhantomData,
        }
    }

    fn reset(&mut self) {
        // Keep the numerics: they are rebuilt only if the parameters end up different.
        let numerics = self.numerics.take();
        *self = Self::new();
        self.numerics = numerics;
    }

    fn request_output(&mut self, var: usize) {
        match self.roles[var] {
            Role::Output(_) => self.want_rows = true,
            Role::MinTension | Role::PeakTension | Role::SlackSegments | Role::AnySlack => self.want_min = true,
            _ => {}
        }
    }

    fn update_outputs(&mut self) -> Result<(), ModelError> {
        let (mut rows, mut min) = (self.want_rows, self.want_min);
        (self.want_rows, self.want_min) = (false, false);
        if !(rows || min) {
            (rows, min) = (true, true);
        }
        if (!rows || self.rows_fresh) && (!min || self.min_fresh) {
            return Ok(());
        }
        match self.phase {
            Phase::Setup => {
                return Err(ModelError::error(
                    "outputs are not defined before fmi2EnterInitializationMode",
                ))
            }
            // A preview of what fmi2ExitInitializationMode will start from (all outputs:
            // the state is rebuilt each time).
            Phase::Initialising => {
                self.initialise_state().map_err(ModelError::error)?;
                (rows, min) = (true, true);
            }
            Phase::Running => {}
        }
        self.compute_values(rows, min);
        // Inputs too large for the model (a pitch of 1e308) give infinite outputs at this
        // point whatever the step did: not values to hand out with fmi2OK.
        let (head, tail) = self.values.split_at(self.values.len().saturating_sub(2));
        if !self.outputs_finite && ((rows && !all_finite(head)) || (min && !all_finite(tail))) {
            let k = self.values.iter().position(|v| !v.is_finite()).expect("a value is not finite");
            let slopes = self.step_slopes();
            let e = self.non_finite_output(k, &slopes, "set inputs the model can take, or restore an earlier FMU state");
            // Not fresh: the next read computes them again and is refused again.
            self.invalidate();
            return Err(e);
        }
        Ok(())
    }

    fn get_real(&self, var: usize) -> f64 {
        match self.roles[var] {
            Role::Input(i) => self.u[i],
            r @ (Role::Output(_) | Role::MinTension | Role::PeakTension) => self.values[self.value_index(r).expect("an output's place in values")],
            Role::Parameter(i) => self.params[i],
            Role::DampingModel => self.damping_model as f64,
            Role::Integrator => self.integrator as f64,
            Role::EventTolerance => self.switching.event_tolerance,
            Role::PeakTolerance => self.switching.peak_tolerance,
            r => unreachable!("{r:?} is not a Real variable"),
        }
    }

    fn get_integer(&self, var: usize) -> i32 {
        match self.roles[var] {
            Role::DampingModel => self.damping_model,
            Role::Integrator => self.integrator,
            Role::SlackSegments => self.n_slack,
            r => unreachable!("{r:?} is not an Integer variable"),
        }
    }

    fn get_boolean(&self, var: usize) -> bool {
        match self.roles[var] {
            Role::Slack => self.switching.slack,
            Role::Friction => self.switching.friction,
            Role::SheaveInertia => self.switching.sheave_inertia,
            Role::FrictionChord => self.switching.friction_chord,
            Role::AnySlack => self.n_slack > 0,
            r => unreachable!("{r:?} is not a Boolean variable"),
        }
    }

    fn check_real(&self, var: usize, value: f64) -> Result<(), String> {
        match self.roles.get(var) {
            Some(Role::EventTolerance) => hangoff_linear::hybrid::check_time_tolerance(value),
            Some(Role::PeakTolerance) => hangoff_linear::hybrid::check_peak_tolerance(value),
            _ if value.is_finite() => Ok(()),
            _ => Err("must be finite".into()),
        }
    }

    fn set_real(&mut self, var: usize, value: f64) {
        match self.roles[var] {
            Role::Input(i) => {
                self.u[i] = value;
                self.value_set[i] = true;
            }
            Role::Parameter(i) => self.params[i] = value,
            Role::EventTolerance => self.switching.event_tolerance = value,
            Role::PeakTolerance => self.switching.peak_tolerance = value,
            r => unreachable!("{r:?} cannot be set as Real"),
        }
        self.invalidate();
    }

    fn check_integer(&self, var: usize, value: i32) -> Result<(), String> {
        Self::check_integer_role(self.roles[var], value)
    }

    fn set_integer(&mut self, var: usize, value: i32) {
        match self.roles[var] {
            Role::DampingModel => self.damping_model = value,
            Role::Integrator => self.integrator = value,
            r => unreachable!("{r:?} cannot be set as Integer"),
        }
        self.invalidate();
    }

    fn check_boolean(&self, var: usize, _value: bool) -> Result<(), String> {
        match self.roles[var] {
            // Either value is an option setting.
            Role::Slack | Role::Friction | Role::SheaveInertia | Role::FrictionChord => Ok(()),
            r => Err(format!("{r:?} is not a Boolean parameter")),
        }
    }

    fn set_boolean(&mut self, var: usize, value: bool) {
        match self.roles[var] {
            Role::Slack => self.switching.slack = value,
            Role::Friction => self.switching.friction = value,
            Role::SheaveInertia => self.switching.sheave_inertia = value,
            Role::FrictionChord => self.switching.friction_chord = value,
            r => unreachable!("{r:?} cannot be set as Boolean"),
        }
        self.invalidate();
    }

    fn check_input_derivative(&self, _var: usize, _order: i32, value: f64) -> Result<(), String> {
        self.check_real(0, value)
    }

    fn set_input_derivative(&mut self, var: usize, _order: i32, value: f64) {
        if let Role::Input(i) = self.roles[var] {
            self.du[i] = value;
            self.slope_set[i] = true;
        }
    }

    // The fast paths: a run of inputs is a range of `u`/`du`, a run of outputs one of
    // `values` (outputs are laid out in value-reference order: the rows, phi, min_tension).

    fn set_real_inputs(&mut self, first: usize, values: &[f64]) -> bool {
        let Some(r) = self.input_range(first, values.len()) else {
            return false;
        };
        if !all_finite(values) {
            return false;
        }
        set_run(&mut self.u, &mut self.value_set, r, values);
        self.invalidate();
        true
    }

    fn set_input_derivatives(&mut self, first: usize, _orders: &[i32], values: &[f64]) -> bool {
        let Some(r) = self.input_range(first, values.len()) else {
            return false;
        };
        if !all_finite(values) {
            return false;
        }
        set_run(&mut self.du, &mut self.slope_set, r, values);
        true
    }

    fn request_outputs(&mut self, first: usize, n: usize) {
        match (
            self.roles.get(first),
            n.checked_sub(1).and_then(|k| self.roles.get(first + k)),
        ) {
            // A run of Real outputs in value-reference order: min_tension and peak_tension
            // can only be its last ones.
            (Some(Role::Output(_)), Some(Role::Output(_))) => self.want_rows = true,
            (Some(Role::Output(_)), Some(Role::MinTension | Role::PeakTension)) => {
                (self.want_rows, self.want_min) = (true, true)
            }
            _ => (0..n).for_each(|k| self.request_output(first + k)),
        }
    }

    fn get_real_outputs(&self, first: usize, out: &mut [f64]) {
        match self.output_range(first, out.len()) {
            Some(r) => out.copy_from_slice(&self.values[r]),
            None => out
                .iter_mut()
                .enumerate()
                .for_each(|(k, o)| *o = self.get_real(first + k)),
        }
    }

    fn enter_initialization(&mut self, _experiment: &Experiment) -> Result<(), ModelError> {
        self.phase = Phase::Initialising;
        self.invalidate();
        Ok(())
    }

    fn exit_initialization(&mut self) -> Result<(), ModelError> {
        self.check_parameters().map_err(ModelError::error)?;
        self.initialise_state().map_err(ModelError::error)?;
        self.phase = Phase::Running;
        Ok(())
    }

    fn do_step(&mut self, _t: f64, h: f64) -> Result<(), ModelError> {
        let slopes = self.step_slopes();
        // An input that overflows along its line by the step's end (a slope of 1e300 over
        // 1e10 s) would be stored as infinite after an OK step, and the state saved then
        // could not be restored: the step is refused before anything moves.
        let u_end: [f64; N_INPUTS] = std::array::from_fn(|i| self.u[i] + slopes[i] * h);
        if !all_finite(&u_end) {
            return Err(self.overflowing_input(&u_end, &slopes, h));
        }
        if self.numerics.as_ref().is_some_and(|n| n.hybrid.is_some()) {
            return self.hybrid_step(slopes, h);
        }
        let n = self
            .numerics
            .as_mut()
            .ok_or_else(|| ModelError::error("the model is not initialised"))?;
        let p = n.propagator.as_mut().expect("linear numerics");
        p.step(&self.u, &slopes, h).map_err(|e| {
            ModelError::error(format!("the propagator failed: {}", linear_error(e)))
        })?;
        // Outputs are computed when read; here only a finiteness check: with finite inputs
        // the exact propagation stays finite unless the numbers overflow. The bound check
        // is exact in one direction (every row finite); when it cannot tell, evaluate.
        let surely_finite = p.outputs_surely_finite(&u_end);
        let inputs_before = self.advance_inputs(slopes, h);
        self.invalidate();
        if !surely_finite {
            self.compute_all_values();
            if let Some(k) = self.values.iter().position(|v| !v.is_finite()) {
                let e = self.non_finite_output(k, &slopes, STEP_REMEDY);
                let n = self.numerics.as_mut().expect("stepped above");
                n.propagator.as_mut().expect("linear numerics").undo_step();
                self.put_back_inputs(inputs_before);
                return Err(e);
            }
        }
        self.outputs_finite = true;
        Ok(())
    }

    fn snapshot(&self) -> Vec<u8> {
        self.write_snapshot()
    }

    fn check_snapshot(bytes: &[u8], saved_in: MachineState) -> Result<(), String> {
        let phase = Self::parse_snapshot(bytes)?.phase;
        // The phase each machine state leaves the model in (an error can come in any).
        let fits = match saved_in {
            MachineState::Instantiated => phase == Phase::Setup,
            MachineState::InitializationMode => phase == Phase::Initialising,
            MachineState::StepComplete | MachineState::StepFailed | MachineState::Terminated => phase == Phase::Running,
            _ => true,
        };
        if !fits {
            return Err(format!("the model's part was saved {} but the machine state is {saved_in:?}", phase.said()));
        }
        Ok(())
    }

    fn restore(&mut self, bytes: &[u8]) -> Result<(), String> {
        let before = self.snapshot();
        self.restore_unchecked(bytes)?;
        // A state whose outputs are not finite (crafted bytes: a coordinate of 1e306) is
        // no state to continue from; the instance goes back to what it was.
        if self.phase == Phase::Running {
            self.compute_all_values();
            if let Some(k) = self.values.iter().position(|v| !v.is_finite()) {
                let (name, value) = (self.output_name(k), self.values[k]);
                self.restore_unchecked(&before).expect("the instance's own state restores");
                return Err(format!("the saved state gives output {name} = {value}, not a state to continue from"));
            }
        }
        Ok(())
    }
}

impl<S: VesselSpec> HangoffModel<S> {
    /// [`CoSimModel::restore`] without the check of the outputs it leads to.
    fn restore_unchecked(&mut self, bytes: &[u8]) -> Result<(), String> {
        let Snapshot { phase, params, damping_model, integrator, switching, u, du, value_set, slope_set, prop_state } = Self::parse_snapshot(bytes)?;
        let u_now: [f64; N_INPUTS] = u;
        // Restore the propagator first, so that a failure leaves `self` unchanged.
        if let Some(state) = prop_state {
            if self.numerics_match(&params, damping_model, integrator, &switching) {
                let n = self.numerics.as_mut().expect("matched");
                n.restore(state, &u_now)?;
            } else {
                Self::check_parameter_values(&params)?;
                let mut n = Self::build_numerics(&params, damping_model, integrator, switching)?;
                n.restore(state, &u_now)?;
                self.numerics = Some(n);
            }
        }
        self.params = params;
        self.damping_model = damping_model;
        self.integrator = integrator;
        self.switching = switching;
        self.u = u;
        self.du = du;
        self.value_set = value_set;
        self.slope_set = slope_set;
        self.phase = phase;
        self.invalidate();
        Ok(())
    }
}

#[cfg(test)]
mod tests;
