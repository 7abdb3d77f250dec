//! A safe wrapper around one FMI 2.0 co-simulation instance.
//!
//! The wrapper tracks the FMI 2.0 state machine and checks every call against it, against
//! the variable table (value reference and type must be declared; the variable must be
//! settable in the current state) and against the capability flags before anything is
//! passed to the FMU. So no call sequence through this API makes the harness hand the FMU
//! something the standard does not allow; what remains is the FMU's own correctness.
//!
//! Statuses: fmi2OK and fmi2Warning succeed (warnings reach the log); fmi2Discard, fmi2Error,
//! fmi2Fatal and fmi2Pending become [`FmiError::Status`] with the FMU's logged messages
//! (which are then not also logged: the error is where they are said, so a caller that
//! drops such an error without showing it drops them too).
//! After fmi2Error only `reset`, `set_fmu_state` and dropping are allowed; after fmi2Fatal
//! nothing is called again on any instance of the FMU, and dropping abandons the instance
//! instead of freeing it (the standard forbids calling a fatally failed FMU).

use std::collections::HashMap;
use std::ffi::{c_char, c_int, c_void, CString};
use std::mem::ManuallyDrop;
use std::ptr::NonNull;
use std::sync::atomic::{AtomicU64, Ordering};

use super::binary::{read_c_string, Component, FmuStatePtr, Functions, RawStatus, FMI2_COSIMULATION, FMI2_LAST_SUCCESSFUL_TIME, FMI2_TERMINATED};
use super::error::{FmiError, LogMessage, Result, Status};
use super::logger::EnvironmentBox;
use super::model_description::{BaseType, Causality, Initial, ScalarVariable, Variability};
use super::Fmu;

/// Where an instance is in the FMI 2.0 co-simulation state machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InstanceState {
    /// After fmi2Instantiate or fmi2Reset.
    Instantiated,
    InitializationMode,
    /// Initialised, ready for fmi2DoStep ("slaveInitialized"/"stepComplete").
    StepComplete,
    /// fmi2DoStep returned fmi2Discard: outputs can be read, the step was not completed.
    StepFailed,
    Terminated,
    /// An fmi2 function returned fmi2Error (or fmi2Pending, which the harness never asks for).
    Error,
    /// An fmi2 function returned fmi2Fatal: the FMU must not be called again.
    Fatal,
}

/// A value of any FMI 2.0 base type (Enumeration values are `Integer`).
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

impl From<f64> for Value {
    fn from(v: f64) -> Self {
        Value::Real(v)
    }
}
impl From<i32> for Value {
    fn from(v: i32) -> Self {
        Value::Integer(v)
    }
}
impl From<bool> for Value {
    fn from(v: bool) -> Self {
        Value::Boolean(v)
    }
}
impl From<&str> for Value {
    fn from(v: &str) -> Self {
        Value::String(v.to_string())
    }
}
impl From<String> for Value {
    fn from(v: String) -> Self {
        Value::String(v)
    }
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Real(v) => write!(f, "{v}"),
            Value::Integer(v) => write!(f, "{v}"),
            Value::Boolean(v) => write!(f, "{v}"),
            Value::String(v) => write!(f, "{v:?}"),
        }
    }
}

/// A saved FMU state (fmi2FMUstate), valid only with the instance that made it. The
/// instance frees any state still held when it is dropped.
#[derive(Debug)]
pub struct FmuState {
    instance: u64,
    key: u64,
}

struct Snapshot {
    pointer: FmuStatePtr,
    /// The wrapper's state when the snapshot was taken, restored with it.
    state: InstanceState,
}

static NEXT_INSTANCE_ID: AtomicU64 = AtomicU64::new(1);

/// Largest serialised FMU state accepted, in bytes: beyond this the FMU's size is not believed.
const MAX_SERIALIZED_STATE: usize = 1 << 30;

/// One instance of a co-simulation FMU. Not `Send`: FMI 2.0 wants an instance called from
/// one thread.
pub struct Instance<'fmu> {
    fmu: &'fmu Fmu,
    component: NonNull<c_void>,
    environment: ManuallyDrop<EnvironmentBox>,
    state: InstanceState,
    experiment_set: bool,
    id: u64,
    snapshots: HashMap<u64, Snapshot>,
    next_snapshot: u64,
    name: String,
    /// fmi2Instantiate's strings; kept alive because some FMUs keep the pointers.
    _strings: [CString; 3],
}

/// What a call does with the variables it names.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Access {
    Get,
    Set,
}

impl Fmu {
    /// Creates a co-simulation instance (fmi2Instantiate). `name` identifies it in messages;
    /// `visible` asks an FMU with a user interface to show it; `logging_on` enables the FMU's
    /// debug logging (its messages go to the `log` crate, target `hangoff::fmu`).
    pub fn instantiate(&self, name: &str, visible: bool, logging_on: bool) -> Result<Instance<'_>> {
        Instance::new(self, name, visible, logging_on)
    }
}

impl<'fmu> Instance<'fmu> {
    fn new(fmu: &'fmu Fmu, name: &str, visible: bool, logging_on: bool) -> Result<Instance<'fmu>> {
        let md = fmu.model_description();
        let usage = |message: String| FmiError::Usage { instance: name.to_string(), function: "fmi2Instantiate", message };
        if fmu.poisoned.load(Ordering::SeqCst) {
            return Err(FmiError::Sequence {
                instance: name.to_string(),
                function: "fmi2Instantiate",
                state: "after an instance of this FMU returned fmi2Fatal".to_string(),
            });
        }
        let instance_name = CString::new(name).map_err(|_| usage("the instance name contains a NUL character".to_string()))?;
        let guid = CString::new(md.guid.as_str()).map_err(|_| usage("the FMU's guid contains a NUL character".to_string()))?;
        let resources = CString::new(fmu.resource_uri()).map_err(|_| usage("the resource path contains a NUL character".to_string()))?;

        if md.co_simulation.can_be_instantiated_only_once_per_process {
            if fmu.live_instances.compare_exchange(0, 1, Ordering::SeqCst, Ordering::SeqCst).is_err() {
                return Err(usage("the FMU declares canBeInstantiatedOnlyOncePerProcess and an instance already exists".to_string()));
            }
        } else {
            fmu.live_instances.fetch_add(1, Ordering::SeqCst);
        }

        let environment = EnvironmentBox::new(name, md);
        // SAFETY: all strings are NUL-terminated and outlive the instance (kept in
        // `_strings`); the callbacks struct lives in `environment`, which outlives the
        // component (dropped after fmi2FreeInstance).
        let component = unsafe {
            (fmu.binary.functions.instantiate)(
                instance_name.as_ptr(),
                FMI2_COSIMULATION,
                guid.as_ptr(),
                resources.as_ptr(),
                environment.callbacks(),
                visible as c_int,
                logging_on as c_int,
            )
        };
        let Some(component) = NonNull::new(component) else {
            fmu.live_instances.fetch_sub(1, Ordering::SeqCst);
            return Err(FmiError::Instantiate { instance: name.to_string(), messages: environment.get().messages() });
        };
        environment.get().log_errors();
        Ok(Instance {
            fmu,
            component,
            environment: ManuallyDrop::new(environment),
            state: InstanceState::Instantiated,
            experiment_set: false,
            id: NEXT_INSTANCE_ID.fetch_add(1, Ordering::Relaxed),
            snapshots: HashMap::new(),
            next_snapshot: 1,
            name: name.to_string(),
            _strings: [instance_name, guid, resources],
        })
    }

    /// The instance name given to `instantiate`.
    pub fn name(&self) -> &str {
        &self.name
    }

    pub fn state(&self) -> InstanceState {
        self.state
    }

    pub fn fmu(&self) -> &'fmu Fmu {
        self.fmu
    }

    /// What the FMU logged during the most recent fmi2 call.
    pub fn last_messages(&self) -> Vec<LogMessage> {
        self.environment.get().messages()
    }

    // -----------------------------------------------------------------------------------
    // Plumbing: every FMU call goes through `call`.

    fn sequence_error(&self, function: &'static str, detail: String) -> FmiError {
        FmiError::Sequence { instance: self.name.clone(), function, state: detail }
    }

    fn usage_error(&self, function: &'static str, message: String) -> FmiError {
        FmiError::Usage { instance: self.name.clone(), function, message }
    }

    /// The call is allowed only in `allowed` states.
    fn require(&self, function: &'static str, allowed: &[InstanceState]) -> Result<()> {
        if self.state == InstanceState::Fatal || self.fmu.poisoned.load(Ordering::SeqCst) {
            return Err(self.sequence_error(function, "after fmi2Fatal: the FMU must not be called again".to_string()));
        }
        if allowed.contains(&self.state) {
            Ok(())
        } else {
            let names: Vec<String> = allowed.iter().map(|s| format!("{s:?}")).collect();
            Err(self.sequence_error(function, format!("in state {:?} (only in {})", self.state, names.join(", "))))
        }
    }

    /// Calls into the FMU and maps its status, updating the state for Error and Fatal.
    fn call(&mut self, function: &'static str, f: impl FnOnce(&Functions, Component) -> RawStatus) -> Result<Status> {
        self.environment.get().clear();
        let raw = f(&self.fmu.binary.functions, self.component.as_ptr());
        self.check(function, Status::from_raw(raw))
    }

    fn check(&mut self, function: &'static str, status: Status) -> Result<Status> {
        match status {
            Status::Ok | Status::Warning => {
                self.environment.get().log_errors();
                return Ok(status);
            }
            Status::Discard => {}
            Status::Error | Status::Pending => self.state = InstanceState::Error,
            Status::Fatal | Status::Unknown(_) => {
                self.state = InstanceState::Fatal;
                self.fmu.poisoned.store(true, Ordering::SeqCst);
            }
        }
        Err(FmiError::Status { instance: self.name.clone(), function, status, messages: self.environment.get().messages() })
    }

    /// Why the variable cannot be set in the current state, if it cannot (FMI 2.0, 3.2.3).
    fn not_settable(&self, variable: &ScalarVariable) -> Option<&'static str> {
        if variable.variability == Variability::Constant {
            return Some("it is a constant");
        }
        if variable.causality == Causality::Independent {
            return Some("it is the independent variable");
        }
        let input = variable.causality == Causality::Input;
        let initial = variable.effective_initial();
        match self.state {
            InstanceState::Instantiated if input || matches!(initial, Some(Initial::Exact | Initial::Approx)) => None,
            InstanceState::Instantiated => Some("before initialisation only inputs and variables with initial exact or approx can be set"),
            InstanceState::InitializationMode if input || initial == Some(Initial::Exact) => None,
            InstanceState::InitializationMode => Some("in initialisation mode only inputs and variables with initial exact can be set"),
            InstanceState::StepComplete
                if input || (variable.causality == Causality::Parameter && variable.variability == Variability::Tunable) =>
            {
                None
            }
            InstanceState::StepComplete => Some("after initialisation only inputs and tunable parameters can be set"),
            _ => Some("variables cannot be set in this state"),
        }
    }

    /// Every value reference must belong to a declared variable of `base` type, settable now
    /// when `access` is Set.
    fn check_references(&self, function: &'static str, vrs: &[u32], base: BaseType, access: Access) -> Result<()> {
        for &vr in vrs {
            let mut variables = self.fmu.variables_with_reference(base, vr).peekable();
            let Some(first) = variables.peek().copied() else {
                return Err(self.usage_error(function, format!("no {base:?} variable has value reference {vr}")));
            };
            if access == Access::Set && variables.all(|v| self.not_settable(v).is_some()) {
                let why = self.not_settable(first).unwrap_or_default();
                return Err(self.usage_error(function, format!("cannot set '{}' ({}): {why}", first.name, first.causality.as_str())));
            }
        }
        Ok(())
    }

    fn check_lengths(&self, function: &'static str, vrs: usize, values: usize) -> Result<()> {
        if vrs == values {
            Ok(())
        } else {
            Err(self.usage_error(function, format!("{vrs} value references but {values} values")))
        }
    }

    const GET_STATES: &'static [InstanceState] =
        &[InstanceState::InitializationMode, InstanceState::StepComplete, InstanceState::StepFailed, InstanceState::Terminated];
    const SET_STATES: &'static [InstanceState] =
        &[InstanceState::Instantiated, InstanceState::InitializationMode, InstanceState::StepComplete];

    fn prepare(&self, function: &'static str, vrs: &[u32], values: usize, base: BaseType, access: Access) -> Result<()> {
        self.require(function, if access == Access::Get { Self::GET_STATES } else { Self::SET_STATES })?;
        self.check_lengths(function, vrs.len(), values)?;
        self.check_references(function, vrs, base, access)
    }

    // -----------------------------------------------------------------------------------
    // Life cycle

    /// fmi2SetDebugLogging: `categories` empty means all categories.
    pub fn set_debug_logging(&mut self, logging_on: bool, categories: &[&str]) -> Result<()> {
        const F: &str = "fmi2SetDebugLogging";
        self.require(F, &[
            InstanceState::Instantiated,
            InstanceState::InitializationMode,
            InstanceState::StepComplete,
            InstanceState::StepFailed,
            InstanceState::Terminated,
            InstanceState::Error,
        ])?;
        let owned = categories
            .iter()
            .map(|c| CString::new(*c))
            .collect::<std::result::Result<Vec<_>, _>>()
            .map_err(|_| self.usage_error(F, "a category contains a NUL character".to_string()))?;
        let pointers: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: `pointers` holds `len` valid C strings for the duration of the call.
        self.call(F, |f, c| unsafe { (f.set_debug_logging)(c, logging_on as c_int, pointers.len(), pointers.as_ptr()) })?;
        Ok(())
    }

    /// fmi2SetupExperiment: `tolerance` (None: the FMU's default), `start_time` and optional
    /// `stop_time`, in seconds. Once, before `enter_initialization_mode`.
    pub fn setup_experiment(&mut self, tolerance: Option<f64>, start_time: f64, stop_time: Option<f64>) -> Result<()> {
        const F: &str = "fmi2SetupExperiment";
        self.require(F, &[InstanceState::Instantiated])?;
        if self.experiment_set {
            return Err(self.sequence_error(F, "twice (it was already called since instantiation or reset)".to_string()));
        }
        if !start_time.is_finite() {
            return Err(self.usage_error(F, format!("start time {start_time} is not finite")));
        }
        if let Some(stop) = stop_time.filter(|&stop| !(stop.is_finite() && stop >= start_time)) {
            return Err(self.usage_error(F, format!("stop time {stop} is not a finite time at or after the start time {start_time}")));
        }
        if let Some(tol) = tolerance.filter(|&t| !(t > 0.0 && t.is_finite())) {
            return Err(self.usage_error(F, format!("tolerance {tol} is not a positive number")));
        }
        // SAFETY: plain values.
        self.call(F, |f, c| unsafe {
            (f.setup_experiment)(c, tolerance.is_some() as c_int, tolerance.unwrap_or(0.0), start_time, stop_time.is_some() as c_int, stop_time.unwrap_or(0.0))
        })?;
        self.experiment_set = true;
        Ok(())
    }

    /// fmi2EnterInitializationMode (after `setup_experiment`).
    pub fn enter_initialization_mode(&mut self) -> Result<()> {
        const F: &str = "fmi2EnterInitializationMode";
        self.require(F, &[InstanceState::Instantiated])?;
        if !self.experiment_set {
            return Err(self.sequence_error(F, "before setup_experiment (fmi2SetupExperiment must come first)".to_string()));
        }
        // SAFETY: the component is live.
        self.call(F, |f, c| unsafe { (f.enter_initialization_mode)(c) })?;
        self.state = InstanceState::InitializationMode;
        Ok(())
    }

    /// fmi2ExitInitializationMode: the instance is then ready for `do_step`.
    pub fn exit_initialization_mode(&mut self) -> Result<()> {
        const F: &str = "fmi2ExitInitializationMode";
        self.require(F, &[InstanceState::InitializationMode])?;
        // SAFETY: the component is live.
        self.call(F, |f, c| unsafe { (f.exit_initialization_mode)(c) })?;
        self.state = InstanceState::StepComplete;
        Ok(())
    }

    /// fmi2DoStep from `current_time` over `step_size` (seconds, > 0).
    /// `no_set_fmu_state_prior` promises that no earlier state will be restored.
    /// On fmi2Discard the instance is in `StepFailed`: outputs and
    /// [`last_successful_time`](Self::last_successful_time) can be read, then terminate.
    pub fn do_step(&mut self, current_time: f64, step_size: f64, no_set_fmu_state_prior: bool) -> Result<()> {
        const F: &str = "fmi2DoStep";
        self.require(F, &[InstanceState::StepComplete])?;
        if !(current_time.is_finite() && step_size > 0.0 && step_size.is_finite()) {
            return Err(self.usage_error(F, format!("step from {current_time} over {step_size} s: the time must be finite and the step positive")));
        }
        // SAFETY: plain values.
        let result = self.call(F, |f, c| unsafe { (f.do_step)(c, current_time, step_size, no_set_fmu_state_prior as c_int) });
        if let Err(FmiError::Status { status: Status::Discard, .. }) = &result {
            self.state = InstanceState::StepFailed;
        }
        result.map(drop)
    }

    /// fmi2Terminate: ends the simulation; outputs stay readable.
    pub fn terminate(&mut self) -> Result<()> {
        const F: &str = "fmi2Terminate";
        self.require(F, &[InstanceState::StepComplete, InstanceState::StepFailed])?;
        // SAFETY: the component is live.
        self.call(F, |f, c| unsafe { (f.terminate)(c) })?;
        self.state = InstanceState::Terminated;
        Ok(())
    }

    /// fmi2Reset: back to the state after instantiation (also recovers from fmi2Error).
    pub fn reset(&mut self) -> Result<()> {
        const F: &str = "fmi2Reset";
        self.require(F, &[
            InstanceState::Instantiated,
            InstanceState::InitializationMode,
            InstanceState::StepComplete,
            InstanceState::StepFailed,
            InstanceState::Terminated,
            InstanceState::Error,
        ])?;
        // SAFETY: the component is live.
        self.call(F, |f, c| unsafe { (f.reset)(c) })?;
        self.state = InstanceState::Instantiated;
        self.experiment_set = false;
        Ok(())
    }

    // -----------------------------------------------------------------------------------
    // Values by value reference

    /// fmi2SetReal: `values[i]` to the Real variable with reference `vrs[i]`.
    pub fn set_reals(&mut self, vrs: &[u32], values: &[f64]) -> Result<()> {
        const F: &str = "fmi2SetReal";
        self.prepare(F, vrs, values.len(), BaseType::Real, Access::Set)?;
        if vrs.is_empty() {
            return Ok(());
        }
        // SAFETY: both slices have `vrs.len()` elements.
        self.call(F, |f, c| unsafe { (f.set_real)(c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }).map(drop)
    }

    /// fmi2GetReal into `out` (same length as `vrs`).
    pub fn get_reals_into(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<()> {
        const F: &str = "fmi2GetReal";
        self.prepare(F, vrs, out.len(), BaseType::Real, Access::Get)?;
        if vrs.is_empty() {
            return Ok(());
        }
        // SAFETY: both slices have `vrs.len()` elements.
        self.call(F, |f, c| unsafe { (f.get_real)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }).map(drop)
    }

    /// fmi2GetReal.
    pub fn get_reals(&mut self, vrs: &[u32]) -> Result<Vec<f64>> {
        let mut out = vec![0.0; vrs.len()];
        self.get_reals_into(vrs, &mut out)?;
        Ok(out)
    }

    /// fmi2SetInteger (Integer and Enumeration variables).
    pub fn set_integers(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        const F: &str = "fmi2SetInteger";
        self.prepare(F, vrs, values.len(), BaseType::Integer, Access::Set)?;
        if vrs.is_empty() {
            return Ok(());
        }
        // SAFETY: both slices have `vrs.len()` elements; i32 is C int here.
        self.call(F, |f, c| unsafe { (f.set_integer)(c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }).map(drop)
    }

    /// fmi2GetInteger (Integer and Enumeration variables).
    pub fn get_integers(&mut self, vrs: &[u32]) -> Result<Vec<i32>> {
        const F: &str = "fmi2GetInteger";
        self.prepare(F, vrs, vrs.len(), BaseType::Integer, Access::Get)?;
        let mut out = vec![0; vrs.len()];
        if !vrs.is_empty() {
            // SAFETY: both buffers have `vrs.len()` elements.
            self.call(F, |f, c| unsafe { (f.get_integer)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) })?;
        }
        Ok(out)
    }

    /// fmi2SetBoolean.
    pub fn set_booleans(&mut self, vrs: &[u32], values: &[bool]) -> Result<()> {
        const F: &str = "fmi2SetBoolean";
        self.prepare(F, vrs, values.len(), BaseType::Boolean, Access::Set)?;
        if vrs.is_empty() {
            return Ok(());
        }
        let raw: Vec<c_int> = values.iter().map(|&b| b as c_int).collect();
        // SAFETY: both buffers have `vrs.len()` elements.
        self.call(F, |f, c| unsafe { (f.set_boolean)(c, vrs.as_ptr(), vrs.len(), raw.as_ptr()) }).map(drop)
    }

    /// fmi2GetBoolean.
    pub fn get_booleans(&mut self, vrs: &[u32]) -> Result<Vec<bool>> {
        const F: &str = "fmi2GetBoolean";
        self.prepare(F, vrs, vrs.len(), BaseType::Boolean, Access::Get)?;
        let mut raw: Vec<c_int> = vec![0; vrs.len()];
        if !vrs.is_empty() {
            // SAFETY: both buffers have `vrs.len()` elements.
            self.call(F, |f, c| unsafe { (f.get_boolean)(c, vrs.as_ptr(), vrs.len(), raw.as_mut_ptr()) })?;
        }
        Ok(raw.into_iter().map(|b| b != 0).collect())
    }

    /// fmi2SetString.
    pub fn set_strings(&mut self, vrs: &[u32], values: &[&str]) -> Result<()> {
        const F: &str = "fmi2SetString";
        self.prepare(F, vrs, values.len(), BaseType::String, Access::Set)?;
        if vrs.is_empty() {
            return Ok(());
        }
        let owned = values
            .iter()
            .map(|v| CString::new(*v))
            .collect::<std::result::Result<Vec<_>, _>>()
            .map_err(|_| self.usage_error(F, "a string value contains a NUL character".to_string()))?;
        let pointers: Vec<*const c_char> = owned.iter().map(|s| s.as_ptr()).collect();
        // SAFETY: `pointers` holds `vrs.len()` C strings alive for the call.
        self.call(F, |f, c| unsafe { (f.set_string)(c, vrs.as_ptr(), vrs.len(), pointers.as_ptr()) }).map(drop)
    }

    /// fmi2GetString (copied at once: the FMU's strings are only valid until its next call).
    pub fn get_strings(&mut self, vrs: &[u32]) -> Result<Vec<String>> {
        const F: &str = "fmi2GetString";
        self.prepare(F, vrs, vrs.len(), BaseType::String, Access::Get)?;
        let mut pointers: Vec<*const c_char> = vec![std::ptr::null(); vrs.len()];
        if !vrs.is_empty() {
            // SAFETY: both buffers have `vrs.len()` elements.
            self.call(F, |f, c| unsafe { (f.get_string)(c, vrs.as_ptr(), vrs.len(), pointers.as_mut_ptr()) })?;
        }
        pointers
            .into_iter()
            .zip(vrs)
            // SAFETY: the FMU returned NUL-terminated strings valid until its next call.
            .map(|(p, vr)| unsafe { read_c_string(p) }.ok_or_else(|| self.usage_error(F, format!("the FMU returned a NULL string for value reference {vr}"))))
            .collect()
    }

    // -----------------------------------------------------------------------------------
    // Values by name

    fn reference(&self, name: &str, base: BaseType) -> Result<u32> {
        let variable = self.fmu.variable(name)?;
        if variable.base_type() != base {
            let function = match base {
                BaseType::Real => "fmi2Get/SetReal",
                BaseType::Integer => "fmi2Get/SetInteger",
                BaseType::Boolean => "fmi2Get/SetBoolean",
                BaseType::String => "fmi2Get/SetString",
            };
            return Err(self.usage_error(function, format!("'{name}' is {}, not {base:?}", variable.type_name())));
        }
        Ok(variable.value_reference)
    }

    pub fn set_real(&mut self, name: &str, value: f64) -> Result<()> {
        let vr = self.reference(name, BaseType::Real)?;
        self.set_reals(&[vr], &[value])
    }

    pub fn get_real(&mut self, name: &str) -> Result<f64> {
        let vr = self.reference(name, BaseType::Real)?;
        Ok(self.get_reals(&[vr])?[0])
    }

    /// Integer or Enumeration variable.
    pub fn set_integer(&mut self, name: &str, value: i32) -> Result<()> {
        let vr = self.reference(name, BaseType::Integer)?;
        self.set_integers(&[vr], &[value])
    }

    /// Integer or Enumeration variable.
    pub fn get_integer(&mut self, name: &str) -> Result<i32> {
        let vr = self.reference(name, BaseType::Integer)?;
        Ok(self.get_integers(&[vr])?[0])
    }

    pub fn set_boolean(&mut self, name: &str, value: bool) -> Result<()> {
        let vr = self.reference(name, BaseType::Boolean)?;
        self.set_booleans(&[vr], &[value])
    }

    pub fn get_boolean(&mut self, name: &str) -> Result<bool> {
        let vr = self.reference(name, BaseType::Boolean)?;
        Ok(self.get_booleans(&[vr])?[0])
    }

    pub fn set_string(&mut self, name: &str, value: &str) -> Result<()> {
        let vr = self.reference(name, BaseType::String)?;
        self.set_strings(&[vr], &[value])
    }

    pub fn get_string(&mut self, name: &str) -> Result<String> {
        let vr = self.reference(name, BaseType::String)?;
        Ok(self.get_strings(&[vr])?.remove(0))
    }

    /// Sets a variable of any type by name; an Integer value is accepted for a Real variable.
    pub fn set_value(&mut self, name: &str, value: &Value) -> Result<()> {
        let base = self.fmu.variable(name)?.base_type();
        match (base, value) {
            (BaseType::Real, Value::Real(v)) => self.set_real(name, *v),
            (BaseType::Real, Value::Integer(v)) => self.set_real(name, f64::from(*v)),
            (BaseType::Integer, Value::Integer(v)) => self.set_integer(name, *v),
            (BaseType::Boolean, Value::Boolean(v)) => self.set_boolean(name, *v),
            (BaseType::String, Value::String(v)) => self.set_string(name, v),
            (base, value) => Err(self.usage_error("set_value", format!("'{name}' is {base:?}; cannot set it to {value}"))),
        }
    }

    /// Reads a variable of any type by name.
    pub fn get_value(&mut self, name: &str) -> Result<Value> {
        match self.fmu.variable(name)?.base_type() {
            BaseType::Real => self.get_real(name).map(Value::Real),
            BaseType::Integer => self.get_integer(name).map(Value::Integer),
            BaseType::Boolean => self.get_boolean(name).map(Value::Boolean),
            BaseType::String => self.get_string(name).map(Value::String),
        }
    }

    // -----------------------------------------------------------------------------------
    // Derivatives and status

    /// fmi2SetRealInputDerivatives: `values[i]` is the `orders[i]`-th time derivative (per
    /// second^order) of Real input `vrs[i]`, used by the FMU over the next step. Needs
    /// canInterpolateInputs.
    pub fn set_real_input_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &[f64]) -> Result<()> {
        const F: &str = "fmi2SetRealInputDerivatives";
        let md = self.fmu.model_description();
        if !md.co_simulation.can_interpolate_inputs {
            return Err(FmiError::Capability { model: md.model_name.clone(), function: F, capability: "canInterpolateInputs=\"true\"" });
        }
        self.require(F, &[InstanceState::InitializationMode, InstanceState::StepComplete])?;
        self.check_lengths(F, vrs.len(), values.len())?;
        self.check_lengths(F, vrs.len(), orders.len())?;
        self.check_derivative_targets(F, vrs, orders, Causality::Input, i32::MAX)?;
        if vrs.is_empty() {
            return Ok(());
        }
        // SAFETY: all three slices have `vrs.len()` elements.
        self.call(F, |f, c| unsafe { (f.set_real_input_derivatives)(c, vrs.as_ptr(), vrs.len(), orders.as_ptr(), values.as_ptr()) }).map(drop)
    }

    /// fmi2GetRealOutputDerivatives: the `orders[i]`-th time derivatives of Real outputs at the
    /// current time. Orders up to maxOutputDerivativeOrder.
    pub fn get_real_output_derivatives(&mut self, vrs: &[u32], orders: &[i32]) -> Result<Vec<f64>> {
        const F: &str = "fmi2GetRealOutputDerivatives";
        let md = self.fmu.model_description();
        let max = md.co_simulation.max_output_derivative_order;
        if max == 0 {
            return Err(FmiError::Capability { model: md.model_name.clone(), function: F, capability: "maxOutputDerivativeOrder of at least 1" });
        }
        self.require(F, &[InstanceState::StepComplete, InstanceState::StepFailed])?;
        self.check_lengths(F, vrs.len(), orders.len())?;
        self.check_derivative_targets(F, vrs, orders, Causality::Output, i32::try_from(max).unwrap_or(i32::MAX))?;
        let mut out = vec![0.0; vrs.len()];
        if !vrs.is_empty() {
            // SAFETY: all buffers have `vrs.len()` elements.
            self.call(F, |f, c| unsafe { (f.get_real_output_derivatives)(c, vrs.as_ptr(), vrs.len(), orders.as_ptr(), out.as_mut_ptr()) })?;
        }
        Ok(out)
    }

    fn check_derivative_targets(&self, function: &'static str, vrs: &[u32], orders: &[i32], causality: Causality, max_order: i32) -> Result<()> {
        for (&vr, &order) in vrs.iter().zip(orders) {
            if !(1..=max_order).contains(&order) {
                return Err(self.usage_error(function, format!("derivative order {order} for value reference {vr} is not between 1 and {max_order}")));
            }
            if !self.fmu.variables_with_reference(BaseType::Real, vr).any(|v| v.causality == causality) {
                return Err(self.usage_error(function, format!("value reference {vr} is not a Real {} variable", causality.as_str())));
            }
        }
        Ok(())
    }

    /// fmi2GetRealStatus(fmi2LastSuccessfulTime): where the FMU stopped, in seconds (after
    /// a discarded step).
    pub fn last_successful_time(&mut self) -> Result<f64> {
        const F: &str = "fmi2GetRealStatus";
        self.require(F, &[InstanceState::StepComplete, InstanceState::StepFailed])?;
        let mut time = f64::NAN;
        // SAFETY: one f64 out-parameter.
        self.call(F, |f, c| unsafe { (f.get_real_status)(c, FMI2_LAST_SUCCESSFUL_TIME, &mut time) })?;
        Ok(time)
    }

    /// fmi2GetBooleanStatus(fmi2Terminated): whether the FMU asked to end the simulation
    /// (after a discarded step).
    pub fn terminated_by_fmu(&mut self) -> Result<bool> {
        const F: &str = "fmi2GetBooleanStatus";
        self.require(F, &[InstanceState::StepComplete, InstanceState::StepFailed])?;
        let mut flag: c_int = 0;
        // SAFETY: one int out-parameter.
        self.call(F, |f, c| unsafe { (f.get_boolean_status)(c, FMI2_TERMINATED, &mut flag) })?;
        Ok(flag != 0)
    }

    // -----------------------------------------------------------------------------------
    // FMU state

    const STATE_STATES: &'static [InstanceState] = &[
        InstanceState::Instantiated,
        InstanceState::InitializationMode,
        InstanceState::StepComplete,
        InstanceState::StepFailed,
        InstanceState::Terminated,
    ];

    fn require_capability(&self, function: &'static str, serialize: bool) -> Result<()> {
        let md = self.fmu.model_description();
        let cs = &md.co_simulation;
        let missing = if !cs.can_get_and_set_fmu_state {
            Some("canGetAndSetFMUstate=\"true\"")
        } else if serialize && !cs.can_serialize_fmu_state {
            Some("canSerializeFMUstate=\"true\"")
        } else {
            None
        };
        match missing {
            Some(capability) => Err(FmiError::Capability { model: md.model_name.clone(), function, capability }),
            None => Ok(()),
        }
    }

    fn snapshot(&self, function: &'static str, state: &FmuState) -> Result<FmuStatePtr> {
        if state.instance != self.id {
            return Err(self.usage_error(function, "the FMU state belongs to another instance".to_string()));
        }
        self.snapshots
            .get(&state.key)
            .map(|s| s.pointer)
            .ok_or_else(|| self.usage_error(function, "the FMU state is no longer held".to_string()))
    }

    fn keep(&mut self, pointer: FmuStatePtr, state: InstanceState) -> FmuState {
        let key = self.next_snapshot;
        self.next_snapshot += 1;
        self.snapshots.insert(key, Snapshot { pointer, state });
        FmuState { instance: self.id, key }
    }

    /// fmi2GetFMUstate: a copy of the instance's complete state. Needs canGetAndSetFMUstate.
    pub fn get_fmu_state(&mut self) -> Result<FmuState> {
        const F: &str = "fmi2GetFMUstate";
        self.require_capability(F, false)?;
        self.require(F, Self::STATE_STATES)?;
        let mut pointer: FmuStatePtr = std::ptr::null_mut();
        // SAFETY: a NULL state asks the FMU to allocate a new one.
        self.call(F, |f, c| unsafe { (f.get_fmu_state)(c, &mut pointer) })?;
        if pointer.is_null() {
            return Err(self.usage_error(F, "the FMU returned fmi2OK but no state".to_string()));
        }
        Ok(self.keep(pointer, self.state))
    }

    /// fmi2SetFMUstate: restores a state of this instance (also after fmi2Error). The
    /// wrapper's state returns to the one at `get_fmu_state` (or at `deserialize_fmu_state`).
    pub fn set_fmu_state(&mut self, state: &FmuState) -> Result<()> {
        const F: &str = "fmi2SetFMUstate";
        self.require_capability(F, false)?;
        let mut allowed = Self::STATE_STATES.to_vec();
        allowed.push(InstanceState::Error);
        self.require(F, &allowed)?;
        let pointer = self.snapshot(F, state)?;
        let restored = self.snapshots[&state.key].state;
        // SAFETY: `pointer` came from this instance and has not been freed.
        self.call(F, |f, c| unsafe { (f.set_fmu_state)(c, pointer) })?;
        self.state = restored;
        Ok(())
    }

    /// fmi2FreeFMUstate.
    pub fn free_fmu_state(&mut self, state: FmuState) -> Result<()> {
        const F: &str = "fmi2FreeFMUstate";
        self.require_capability(F, false)?;
        let mut allowed = Self::STATE_STATES.to_vec();
        allowed.push(InstanceState::Error);
        self.require(F, &allowed)?;
        let mut pointer = self.snapshot(F, &state)?;
        self.snapshots.remove(&state.key);
        // SAFETY: `pointer` came from this instance; it is forgotten here whatever the status.
        self.call(F, |f, c| unsafe { (f.free_fmu_state)(c, &mut pointer) }).map(drop)
    }

    /// fmi2SerializedFMUstateSize + fmi2SerializeFMUstate. Needs canSerializeFMUstate.
    pub fn serialize_fmu_state(&mut self, state: &FmuState) -> Result<Vec<u8>> {
        const F: &str = "fmi2SerializeFMUstate";
        self.require_capability(F, true)?;
        self.require(F, Self::STATE_STATES)?;
        let pointer = self.snapshot(F, state)?;
        let mut size: usize = 0;
        // SAFETY: `pointer` is a live state of this instance; one size_t out-parameter.
        self.call("fmi2SerializedFMUstateSize", |f, c| unsafe { (f.serialized_fmu_state_size)(c, pointer, &mut size) })?;
        if size > MAX_SERIALIZED_STATE {
            return Err(self.usage_error(F, format!("the FMU claims a serialised state of {size} bytes (more than 1 GiB)")));
        }
        let mut bytes = vec![0u8; size];
        // SAFETY: `bytes` has `size` writable bytes.
        self.call(F, |f, c| unsafe { (f.serialize_fmu_state)(c, pointer, bytes.as_mut_ptr().cast(), size) })?;
        Ok(bytes)
    }

    /// fmi2DeSerializeFMUstate: a state from bytes made by `serialize_fmu_state` of an
    /// instance of the same FMU. Restoring it puts the wrapper in the state this instance is
    /// in now, so deserialise into an instance at the same stage (normally initialised).
    pub fn deserialize_fmu_state(&mut self, bytes: &[u8]) -> Result<FmuState> {
        const F: &str = "fmi2DeSerializeFMUstate";
        self.require_capability(F, true)?;
        self.require(F, Self::STATE_STATES)?;
        let mut pointer: FmuStatePtr = std::ptr::null_mut();
        // SAFETY: `bytes` is readable for its length; a NULL state asks for a new one.
        self.call(F, |f, c| unsafe { (f.deserialize_fmu_state)(c, bytes.as_ptr().cast(), bytes.len(), &mut pointer) })?;
        if pointer.is_null() {
            return Err(self.usage_error(F, "the FMU returned fmi2OK but no state".to_string()));
        }
        Ok(self.keep(pointer, self.state))
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        let fatal = self.state == InstanceState::Fatal || self.fmu.poisoned.load(Ordering::SeqCst);
        if fatal {
            // The standard forbids any further call, fmi2FreeInstance included; the FMU may
            // still hold the environment pointer, so that is abandoned too (a small leak).
            log::warn!("instance '{}' is abandoned without fmi2FreeInstance after fmi2Fatal", self.name);
        } else {
            let functions = &self.fmu.binary.functions;
            let component = self.component.as_ptr();
            // SAFETY: the component is live and in a state where these calls are allowed:
            // terminate only from StepComplete/StepFailed, then states, then the instance.
            self.environment.get().clear();
            unsafe {
                if matches!(self.state, InstanceState::StepComplete | InstanceState::StepFailed) {
                    let status = Status::from_raw((functions.terminate)(component));
                    if !matches!(status, Status::Ok | Status::Warning) {
                        log::warn!("instance '{}': fmi2Terminate returned {status} while dropping", self.name);
                    }
                }
                for (_, mut snapshot) in self.snapshots.drain() {
                    (functions.free_fmu_state)(component, &mut snapshot.pointer);
                }
                (functions.free_instance)(component);
            }
            // Nothing returns these calls' errors: what the FMU said goes to the log.
            self.environment.get().log_errors();
            // SAFETY: the FMU no longer exists, so nothing refers to the environment.
            unsafe { ManuallyDrop::drop(&mut self.environment) };
        }
        self.fmu.live_instances.fetch_sub(1, Ordering::SeqCst);
    }
}
