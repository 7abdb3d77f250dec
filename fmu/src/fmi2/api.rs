//! The FMI 2.0 functions as generic Rust functions over a [`CoSimModel`]. The
//! [`export_fmi2!`](crate::export_fmi2) macro turns them into the `#[no_mangle] extern "C"`
//! symbols of the shared library; tests can also call them directly for any model.
//!
//! Every function:
//! - checks the instance pointer and the call sequence (an illegal call returns
//!   `fmi2Error` and logs a message naming the function and the state);
//! - checks its pointer and value arguments (a NULL array with a non-zero length, an
//!   unknown value reference, a value of the wrong base type, a variable that cannot be set
//!   in this state, a value the model rejects: `fmi2Error` with a message naming the
//!   variable). A rejected set changes nothing, and the instance stays in its state;
//! - runs inside `std::panic::catch_unwind` (the `panics` module): a panic becomes
//!   `fmi2Fatal`, a logged message with its location and the `Fatal` state, and never
//!   unwinds into the importer, nor prints to its stderr. This relies on the crate
//!   being built with `panic = "unwind"` (Cargo's default); with `panic = "abort"` a panic
//!   would abort the importing process instead.
//!
//! # Safety
//! The functions are `unsafe` because they dereference the raw pointers the importer gives
//! them; the importer must keep the FMI 2.0 contract (valid instance pointers from
//! `fmi2Instantiate` of this library, arrays of at least the given length, NUL-terminated
//! strings, no concurrent calls on one instance).

#![allow(clippy::missing_safety_doc)] // the module documentation states the contract

use std::ffi::{c_int, CStr, CString};
use std::io::Write as _;
use std::ptr;

use super::instance::{
    call_logger, Instance, RunKind, SavedState, CAT_CALLS, CAT_DISCARD, CAT_ERROR, CAT_WARNING, INSTANCE_MAGIC,
    LOG_CATEGORIES,
};
use super::panics;
use super::model::{CoSimModel, Experiment};
use super::state::{self, MachineState, Mask};
use super::types::*;
use hangoff_linear::Shown;
use crate::bytes::ByteReader;
use crate::descriptors::{Causality, VarType, Variability, Variable};

/// The instance behind `c`, if `c` is non-NULL and looks like one of ours.
unsafe fn instance_ptr<M: CoSimModel>(c: fmi2Component) -> Option<*mut Instance<M>> {
    if c.is_null() {
        return None;
    }
    let p = c as *mut Instance<M>;
    // SAFETY: the importer passes a pointer returned by fmi2Instantiate (FMI contract). The
    // magic check is best effort: it catches a foreign pointer, and a freed instance until
    // the allocator hands its memory out again (then a call on the freed handle reaches
    // whatever lives there now, a new instance, say: the importer's error, which no check
    // on an address can catch; fmi2FMUstate handles are looked up instead, for that reason).
    if unsafe { (*p).magic } != INSTANCE_MAGIC {
        return None;
    }
    Some(p)
}

/// Run `body` on the instance after the state check, catching panics.
unsafe fn call<M: CoSimModel>(
    c: fmi2Component,
    function: &'static str,
    allowed: Mask,
    body: impl FnOnce(&mut Instance<M>) -> Status,
) -> Status {
    let Some(p) = (unsafe { instance_ptr::<M>(c) }) else {
        // No instance: nobody to log to.
        return Status::Error;
    };
    // SAFETY: see instance_ptr; the importer does not call one instance concurrently.
    let inst = unsafe { &mut *p };
    let result = panics::catch(|| {
        if let Err(s) = inst.check_state(function, allowed) {
            return s;
        }
        inst.trace(|| function.to_string());
        body(&mut *inst)
    });
    match result {
        Ok(status) => status,
        Err(text) => {
            inst.state = MachineState::Fatal;
            // Logging itself must not unwind either.
            let _ = panics::catch(|| {
                inst.log(Status::Fatal, CAT_ERROR, &format!("{function}: internal error (panic): {text}; the instance is unusable, free it"))
            });
            Status::Fatal
        }
    }
}

/// `vr[0..nvr]` as a slice, or an error if the array is NULL with nvr > 0.
unsafe fn slice<'a, T>(
    inst: &Instance<impl CoSimModel>,
    function: &str,
    what: &str,
    p: *const T,
    n: usize,
) -> Result<&'a [T], Status> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(inst.error(function, &format!("{what} is NULL but its length is {n}")));
    }
    // SAFETY: the importer passes an array of at least n elements (FMI contract).
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

unsafe fn slice_mut<'a, T>(
    inst: &Instance<impl CoSimModel>,
    function: &str,
    what: &str,
    p: *mut T,
    n: usize,
) -> Result<&'a mut [T], Status> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(inst.error(function, &format!("{what} is NULL but its length is {n}")));
    }
    // SAFETY: as in `slice`.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

fn type_name(t: VarType) -> &'static str {
    match t {
        VarType::Real => "Real",
        VarType::Integer => "Integer",
        VarType::Boolean => "Boolean",
    }
}

/// "a parameter", "an input", "an output".
fn causality_name(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "a parameter",
        Causality::Input => "an input",
        Causality::Output => "an output",
    }
}

/// Index of `vr` if it is a variable of type `want` (String variables do not exist in this
/// FMU: `want` is `None` for them).
#[inline(always)]
fn resolve<M: CoSimModel>(
    inst: &Instance<M>,
    function: &str,
    vr: fmi2ValueReference,
    want: Option<VarType>,
    want_name: &str,
) -> Result<usize, Status> {
    match inst.lookup(vr) {
        Some(index) if Some(inst.variable(index).var_type) == want => Ok(index),
        found => Err(resolve_error(inst, function, vr, found, want_name)),
    }
}

/// The error of [`resolve`] (out of line: the per-step calls never take it).
#[cold]
#[inline(never)]
fn resolve_error<M: CoSimModel>(
    inst: &Instance<M>,
    function: &str,
    vr: fmi2ValueReference,
    found: Option<usize>,
    want_name: &str,
) -> Status {
    let Some(index) = found else {
        return inst.error(function, &format!("unknown value reference {vr}"));
    };
    let v = inst.variable(index);
    inst.error(
        function,
        &format!(
            "variable {} (vr {vr}) is of type {}, not {want_name}",
            v.name,
            type_name(v.var_type)
        ),
    )
}

/// Whether variable `v` may be set in `state` (FMI 2.0 section 4.2.4: inputs in
/// Instantiated, InitializationMode and StepComplete; fixed parameters only before
/// `fmi2ExitInitializationMode`; outputs never).
fn settable(v: &Variable, state: MachineState) -> Result<(), String> {
    match v.causality {
        Causality::Output => Err("is an output; outputs cannot be set".to_string()),
        Causality::Input => Ok(()),
        Causality::Parameter => match v.variability {
            Variability::Fixed if !matches!(state, MachineState::Instantiated | MachineState::InitializationMode) => Err(format!(
                "is a fixed parameter; it can only be set before fmi2ExitInitializationMode (the instance is in state {state})"
            )),
            _ => Ok(()),
        },
    }
}

// ---------------------------------------------------------------------------------------
// Inquiry and logging
// ---------------------------------------------------------------------------------------

pub fn get_types_platform() -> fmi2String {
    TYPES_PLATFORM.as_ptr()
}

pub fn get_version() -> fmi2String {
    VERSION.as_ptr()
}

/// `fmi2SetDebugLogging`: `nCategories == 0` switches debug logging (the discard messages
/// and the call trace); otherwise each name must be one of [`LOG_CATEGORIES`], and with
/// `loggingOn` only those are logged, without it those are switched off. Error and warning
/// messages are sent whatever the setting (FMI 2.0 section 2.1.3).
pub unsafe fn set_debug_logging<M: CoSimModel>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n_categories: usize,
    categories: *const fmi2String,
) -> Status {
    const F: &str = "fmi2SetDebugLogging";
    unsafe {
        call::<M>(c, F, state::SET_DEBUG_LOGGING, |inst| {
            let on = logging_on != FMI2_FALSE;
            let names = match slice(inst, F, "categories[]", categories, n_categories) {
                Ok(s) => s,
                Err(s) => return s,
            };
            if names.is_empty() {
                inst.log_on = [true, true, on, on];
                return Status::Ok;
            }
            let mut picked = Vec::with_capacity(names.len());
            for &name in names {
                if name.is_null() {
                    return inst.error(F, "a category name is NULL");
                }
                let name = CStr::from_ptr(name).to_string_lossy();
                match LOG_CATEGORIES.iter().position(|c| *c == name) {
                    Some(k) => picked.push(k),
                    None => {
                        return inst.error(
                            F,
                            &format!(
                                "unknown log category \"{name}\" (this FMU has {})",
                                LOG_CATEGORIES.join(", ")
                            ),
                        )
                    }
                }
            }
            // FMI 2.0: with loggingOn and categories, "only" those are logged; errors and
            // warnings are sent whatever the setting (section 2.1.3).
            if on {
                inst.log_on = [true; LOG_CATEGORIES.len()];
                inst.log_on[CAT_DISCARD] = false;
                inst.log_on[CAT_CALLS] = false;
            }
            for k in picked {
                inst.log_on[k] = on || k == CAT_ERROR || k == CAT_WARNING;
            }
            Status::Ok
        })
    }
}

// ---------------------------------------------------------------------------------------
// Creation and destruction
// ---------------------------------------------------------------------------------------

/// `fmi2Instantiate`: NULL (and a logged reason, when there is a logger) for a NULL
/// callback structure or logger, a NULL or empty instance name, a type other than
/// `fmi2CoSimulation`, or a GUID other than [`CoSimModel::GUID`].
pub unsafe fn instantiate<M: CoSimModel>(
    instance_name: fmi2String,
    fmu_type: c_int,
    guid: fmi2String,
    _resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    const F: &str = "fmi2Instantiate";
    panics::install_hook();
    let result = panics::catch(|| {
        if functions.is_null() {
            let _ = writeln!(
                std::io::stderr(),
                "{}: {F}: the callback functions structure is NULL",
                M::MODEL_IDENTIFIER
            );
            return ptr::null_mut();
        }
        // SAFETY: non-NULL pointer to the importer's structure (FMI contract).
        let callbacks = unsafe { *functions };
        let Some(logger) = callbacks.logger else {
            let _ = writeln!(
                std::io::stderr(),
                "{}: {F}: the callback functions have no logger (functions->logger is NULL)",
                M::MODEL_IDENTIFIER
            );
            return ptr::null_mut();
        };
        let env = callbacks.component_environment;
        let fail = |name: &CStr, message: String| {
            call_logger(
                logger,
                env,
                name,
                Status::Error,
                LOG_CATEGORIES[CAT_ERROR],
                &format!("{F}: {message}"),
            );
            ptr::null_mut()
        };
        if instance_name.is_null() {
            return fail(c"", "the instance name is NULL".to_string());
        }
        // SAFETY: NUL-terminated string (FMI contract).
        let name: CString = unsafe { CStr::from_ptr(instance_name) }.to_owned();
        if name.as_bytes().is_empty() {
            return fail(&name, "the instance name is empty".to_string());
        }
        if fmu_type != FMI2_CO_SIMULATION {
            let kind = if fmu_type == FMI2_MODEL_EXCHANGE {
                "fmi2ModelExchange".to_string()
            } else {
                format!("invalid fmi2Type {fmu_type}")
            };
            return fail(
                &name,
                format!("{kind} requested, but this FMU supports fmi2CoSimulation only"),
            );
        }
        if guid.is_null() {
            return fail(&name, format!("the GUID is NULL (expected {})", M::GUID));
        }
        // SAFETY: NUL-terminated string (FMI contract).
        let got = unsafe { CStr::from_ptr(guid) }.to_string_lossy();
        if got != M::GUID {
            return fail(
                &name,
                format!("wrong GUID {got}: this binary is {} with GUID {} (modelDescription.xml and binary do not match)", M::MODEL_IDENTIFIER, M::GUID),
            );
        }
        match Instance::<M>::new(name, &callbacks, logging_on != FMI2_FALSE) {
            Some(inst) => {
                inst.trace(|| format!("{F}: {} instantiated", M::MODEL_IDENTIFIER));
                Box::into_raw(Box::new(inst)) as fmi2Component
            }
            None => ptr::null_mut(),
        }
    });
    match result {
        Ok(c) => c,
        Err(text) => {
            // Not eprintln!, which panics when stderr cannot be written: outside the
            // catch_unwind that panic would abort the importer.
            let _ = writeln!(
                std::io::stderr(),
                "{}: {F}: internal error (panic): {text}",
                M::MODEL_IDENTIFIER
            );
            ptr::null_mut()
        }
    }
}

/// `fmi2FreeInstance`: NULL is ignored; an instance in any state but `StepInProgress`
/// (which never occurs) is freed.
pub unsafe fn free_instance<M: CoSimModel>(c: fmi2Component) {
    const F: &str = "fmi2FreeInstance";
    let Some(p) = (unsafe { instance_ptr::<M>(c) }) else {
        return;
    };
    let _ = panics::catch(|| {
        // SAFETY: pointer from fmi2Instantiate, not yet freed (magic intact).
        let inst = unsafe { &mut *p };
        if inst.check_state(F, state::FREE_INSTANCE).is_err() {
            return;
        }
        inst.trace(|| F.to_string());
        inst.magic = 0;
        // SAFETY: created by Box::into_raw in `instantiate`.
        drop(unsafe { Box::from_raw(p) });
    });
}

// ---------------------------------------------------------------------------------------
// Initialisation, termination, reset
// ---------------------------------------------------------------------------------------

pub unsafe fn setup_experiment<M: CoSimModel>(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> Status {
    const F: &str = "fmi2SetupExperiment";
    unsafe {
        call::<M>(c, F, state::SETUP_EXPERIMENT, |inst| {
            if !start_time.is_finite() {
                return inst.error(F, &format!("startTime = {} is not finite", Shown(start_time)));
            }
            let stop = if stop_time_defined != FMI2_FALSE {
                if !stop_time.is_finite() || stop_time < start_time {
                    return inst.error(F, &format!("stopTime = {} must be finite and not before startTime = {}", Shown(stop_time), Shown(start_time)));
                }
                Some(stop_time)
            } else {
                None
            };
            let tol = if tolerance_defined != FMI2_FALSE {
                if !(tolerance.is_finite() && tolerance > 0.0) {
                    return inst.error(
                        F,
                        &format!("tolerance = {tolerance} must be positive and finite"),
                    );
                }
                Some(tolerance)
            } else {
                None
            };
            inst.experiment = Experiment {
                start_time,
                stop_time: stop,
                tolerance: tol,
            };
            inst.time = start_time;
            Status::Ok
        })
    }
}

pub unsafe fn enter_initialization_mode<M: CoSimModel>(c: fmi2Component) -> Status {
    const F: &str = "fmi2EnterInitializationMode";
    unsafe {
        call::<M>(c, F, state::ENTER_INITIALIZATION_MODE, |inst| {
            let experiment = inst.experiment;
            match inst.model.enter_initialization(&experiment) {
                Ok(()) => {
                    inst.time = experiment.start_time;
                    inst.state = MachineState::InitializationMode;
                    Status::Ok
                }
                Err(e) => inst.error(F, &e.message),
            }
        })
    }
}

/// `fmi2ExitInitializationMode`. When the model rejects its parameters the instance stays
/// in `InitializationMode`, so the importer may correct them and call again (or reset).
pub unsafe fn exit_initialization_mode<M: CoSimModel>(c: fmi2Component) -> Status {
    const F: &str = "fmi2ExitInitializationMode";
    unsafe {
        call::<M>(c, F, state::EXIT_INITIALIZATION_MODE, |inst| {
            match inst.model.exit_initialization() {
                Ok(()) => {
                    inst.state = MachineState::StepComplete;
                    Status::Ok
                }
                Err(e) => {
                    inst.log(e.status, CAT_ERROR, &format!("{F}: {}", e.message));
                    e.status
                }
            }
        })
    }
}

pub unsafe fn terminate<M: CoSimModel>(c: fmi2Component) -> Status {
    unsafe {
        call::<M>(c, "fmi2Terminate", state::TERMINATE, |inst| {
            inst.state = MachineState::Terminated;
            Status::Ok
        })
    }
}

/// `fmi2Reset`: back to `Instantiated` with every variable at its start value; the debug
/// logging settings are kept.
pub unsafe fn reset<M: CoSimModel>(c: fmi2Component) -> Status {
    unsafe {
        call::<M>(c, "fmi2Reset", state::RESET, |inst| {
            inst.model.reset();
            inst.experiment = Experiment::default();
            inst.time = 0.0;
            inst.state = MachineState::Instantiated;
            Status::Ok
        })
    }
}

// ---------------------------------------------------------------------------------------
// Getting and setting values
// ---------------------------------------------------------------------------------------

/// The C value type of one base type's getter and setter, with what the shared bodies need
/// of it: the model's methods for the type, the functions' names and the states the setter
/// may be called in. Real, Integer and Boolean go through the same checks this way.
trait Value: Copy + std::fmt::Display {
    const TYPE: VarType;
    const GET: &'static str;
    const SET: &'static str;
    const SET_STATES: Mask;
    fn get<M: CoSimModel>(m: &M, var: usize) -> Self;
    fn check<M: CoSimModel>(m: &M, var: usize, value: Self) -> Result<(), String>;
    fn set<M: CoSimModel>(m: &mut M, var: usize, value: Self);
}

impl Value for fmi2Real {
    const TYPE: VarType = VarType::Real;
    const GET: &'static str = "fmi2GetReal";
    const SET: &'static str = "fmi2SetReal";
    const SET_STATES: Mask = state::SET_REAL;
    fn get<M: CoSimModel>(m: &M, var: usize) -> Self {
        m.get_real(var)
    }
    fn check<M: CoSimModel>(m: &M, var: usize, value: Self) -> Result<(), String> {
        m.check_real(var, value)
    }
    fn set<M: CoSimModel>(m: &mut M, var: usize, value: Self) {
        m.set_real(var, value)
    }
}

impl Value for fmi2Integer {
    const TYPE: VarType = VarType::Integer;
    const GET: &'static str = "fmi2GetInteger";
    const SET: &'static str = "fmi2SetInteger";
    const SET_STATES: Mask = state::SET_INTEGER;
    fn get<M: CoSimModel>(m: &M, var: usize) -> Self {
        m.get_integer(var)
    }
    fn check<M: CoSimModel>(m: &M, var: usize, value: Self) -> Result<(), String> {
        m.check_integer(var, value)
    }
    fn set<M: CoSimModel>(m: &mut M, var: usize, value: Self) {
        m.set_integer(var, value)
    }
}

/// An `fmi2Boolean` as it crosses the C boundary (`repr(transparent)`, so the importer's
/// arrays are read and written as such): fmi2True (1) and fmi2False (0) are `true` and
/// `false` to the model and in messages; any other int is shown as itself and refused.
#[repr(transparent)]
#[derive(Clone, Copy)]
struct CBoolean(fmi2Boolean);

impl CBoolean {
    /// The standard defines no value but fmi2True and fmi2False: another is refused rather
    /// than guessed at.
    fn value(self) -> Result<bool, String> {
        match self.0 {
            FMI2_TRUE => Ok(true),
            FMI2_FALSE => Ok(false),
            _ => Err("is not an fmi2Boolean (fmi2True is 1, fmi2False 0)".to_string()),
        }
    }
}

impl std::fmt::Display for CBoolean {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.value() {
            Ok(b) => write!(f, "{b}"),
            Err(_) => write!(f, "{}", self.0),
        }
    }
}

impl Value for CBoolean {
    const TYPE: VarType = VarType::Boolean;
    const GET: &'static str = "fmi2GetBoolean";
    const SET: &'static str = "fmi2SetBoolean";
    const SET_STATES: Mask = state::SET_BOOLEAN;
    fn get<M: CoSimModel>(m: &M, var: usize) -> Self {
        CBoolean(if m.get_boolean(var) { FMI2_TRUE } else { FMI2_FALSE })
    }
    fn check<M: CoSimModel>(m: &M, var: usize, value: Self) -> Result<(), String> {
        m.check_boolean(var, value.value()?)
    }
    fn set<M: CoSimModel>(m: &mut M, var: usize, value: Self) {
        // Accepted by `check`, so fmi2True or fmi2False.
        m.set_boolean(var, value.0 == FMI2_TRUE)
    }
}

/// `vrs` and `out` of one length from the importer's pointers, or the error of a NULL one.
unsafe fn get_args<'a, T>(
    inst: &Instance<impl CoSimModel>,
    function: &str,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut T,
) -> Result<(&'a [fmi2ValueReference], &'a mut [T]), Status> {
    // Both checked (each NULL array is reported), the first error returned.
    match unsafe {
        (
            slice(inst, function, "vr[]", vr, nvr),
            slice_mut(inst, function, "value[]", value, nvr),
        )
    } {
        (Ok(a), Ok(b)) => Ok((a, b)),
        (Err(s), _) | (_, Err(s)) => Err(s),
    }
}

/// The general path of the getters: the outputs among `vrs` brought up to date, then
/// `out[k]` is variable `vrs[k]`, which must be of type `T::TYPE`.
fn get_values<M: CoSimModel, T: Value>(
    inst: &mut Instance<M>,
    vrs: &[fmi2ValueReference],
    out: &mut [T],
) -> Status {
    if let Err(s) = update_requested_outputs(inst, T::GET, vrs) {
        return s;
    }
    for (o, &r) in out.iter_mut().zip(vrs) {
        match resolve(inst, T::GET, r, Some(T::TYPE), type_name(T::TYPE)) {
            Ok(i) => *o = T::get(&inst.model, i),
            Err(s) => return s,
        }
    }
    Status::Ok
}

/// Bring the outputs up to date (the model's error, logged, otherwise).
fn update_outputs<M: CoSimModel>(inst: &mut Instance<M>, function: &str) -> Result<(), Status> {
    inst.model.update_outputs().map_err(|e| {
        inst.log(e.status, CAT_ERROR, &format!("{function}: {}", e.message));
        e.status
    })
}

/// Bring the outputs among `vrs` up to date, and only when some are asked for (so that
/// inputs and parameters can be read back whatever state the outputs are in). Every
/// getter's general path goes through it: Integer and Boolean outputs are refreshed like
/// Real ones.
fn update_requested_outputs<M: CoSimModel>(inst: &mut Instance<M>, function: &str, vrs: &[fmi2ValueReference]) -> Result<(), Status> {
    let mut wants_output = false;
    for &r in vrs {
        if let Some(i) = inst.lookup(r) {
            if inst.variable(i).causality == Causality::Output {
                inst.model.request_output(i);
                wants_output = true;
            }
        }
    }
    if wants_output {
        update_outputs(inst, function)?;
    }
    Ok(())
}

/// `fmi2GetInteger` and `fmi2GetBoolean`: the state check, the arguments, then
/// [`get_values`].
unsafe fn get_typed<M: CoSimModel, T: Value>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut T,
) -> Status {
    unsafe {
        call::<M>(c, T::GET, state::GET_VALUES, |inst| {
            match get_args(inst, T::GET, vr, nvr, value) {
                Ok((vrs, out)) => get_values(inst, vrs, out),
                Err(s) => s,
            }
        })
    }
}

/// `fmi2GetReal`. A run of consecutive outputs (what a master reads every step) takes a
/// fast path: no per-element lookup, the values copied at once; the same values.
pub unsafe fn get_real<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> Status {
    const F: &str = fmi2Real::GET;
    unsafe {
        call::<M>(c, F, state::GET_VALUES, |inst| {
            let (vrs, out) = match get_args(inst, F, vr, nvr, value) {
                Ok(a) => a,
                Err(s) => return s,
            };
            if let Some(first) = inst.run_of(vrs, RunKind::RealOutputs) {
                inst.model.request_outputs(first, vrs.len());
                if let Err(s) = update_outputs(inst, F) {
                    return s;
                }
                inst.model.get_real_outputs(first, out);
                return Status::Ok;
            }
            get_values(inst, vrs, out)
        })
    }
}

pub unsafe fn get_integer<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> Status {
    unsafe { get_typed::<M, fmi2Integer>(c, vr, nvr, value) }
}

/// `fmi2GetBoolean`: like `fmi2GetInteger`, each value fmi2True (1) or fmi2False (0).
pub unsafe fn get_boolean<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> Status {
    unsafe { get_typed::<M, CBoolean>(c, vr, nvr, value.cast()) }
}

/// String getters and setters: this FMU has no String variables, so any value reference
/// is unknown (`nvr == 0` is fine).
unsafe fn get_absent<M: CoSimModel>(
    c: fmi2Component,
    function: &'static str,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value_is_null: bool,
    mask: Mask,
    type_label: &str,
) -> Status {
    unsafe {
        call::<M>(c, function, mask, |inst| {
            let vrs = match slice(inst, function, "vr[]", vr, nvr) {
                Ok(s) => s,
                Err(s) => return s,
            };
            if nvr > 0 && value_is_null {
                return inst.error(
                    function,
                    &format!("value[] is NULL but its length is {nvr}"),
                );
            }
            for &r in vrs {
                if let Err(s) = resolve(inst, function, r, None, type_label) {
                    return s;
                }
            }
            Status::Ok
        })
    }
}

pub unsafe fn get_string<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> Status {
    unsafe {
        get_absent::<M>(
            c,
            "fmi2GetString",
            vr,
            nvr,
            value.is_null(),
            state::GET_VALUES,
            "String",
        )
    }
}

pub unsafe fn set_string<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> Status {
    unsafe {
        get_absent::<M>(
            c,
            "fmi2SetString",
            vr,
            nvr,
            value.is_null(),
            state::SET_STRING,
            "String",
        )
    }
}

/// `vrs` and `vals` of one length from the importer's pointers, or the error of a NULL one.
unsafe fn set_args<'a, T>(
    inst: &Instance<impl CoSimModel>,
    function: &str,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const T,
) -> Result<(&'a [fmi2ValueReference], &'a [T]), Status> {
    // Both checked (each NULL array is reported), the first error returned.
    match unsafe {
        (
            slice(inst, function, "vr[]", vr, nvr),
            slice(inst, function, "value[]", value, nvr),
        )
    } {
        (Ok(a), Ok(b)) => Ok((a, b)),
        (Err(s), _) | (_, Err(s)) => Err(s),
    }
}

/// The general path of the setters: every value is checked first (value reference, type
/// `T::TYPE`, settability in this state, the model's check); only if every one passes are
/// they stored.
fn set_values<M: CoSimModel, T: Value>(
    inst: &mut Instance<M>,
    vrs: &[fmi2ValueReference],
    vals: &[T],
) -> Status {
    let function = T::SET;
    // Check everything, then store (a second lookup is cheaper than an allocation).
    for (&r, &x) in vrs.iter().zip(vals) {
        let i = match resolve(inst, function, r, Some(T::TYPE), type_name(T::TYPE)) {
            Ok(i) => i,
            Err(s) => return s,
        };
        let v = inst.variable(i);
        if let Err(why) = settable(v, inst.state) {
            return inst.error(function, &format!("{} (vr {r}) {why}", v.name));
        }
        if let Err(why) = T::check(&inst.model, i, x) {
            return inst.error(
                function,
                &format!("{} (vr {r}) = {x}: {why}; nothing was set", v.name),
            );
        }
    }
    for (&r, &x) in vrs.iter().zip(vals) {
        let i = inst.lookup(r).expect("checked above");
        T::set(&mut inst.model, i, x);
    }
    Status::Ok
}

/// `fmi2SetInteger` and `fmi2SetBoolean`: the state check, the arguments, then
/// [`set_values`].
unsafe fn set_typed<M: CoSimModel, T: Value>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const T,
) -> Status {
    unsafe {
        call::<M>(c, T::SET, T::SET_STATES, |inst| {
            match set_args(inst, T::SET, vr, nvr, value) {
                Ok((vrs, vals)) => set_values(inst, vrs, vals),
                Err(s) => s,
            }
        })
    }
}

/// `fmi2SetReal`: all values are checked first (value reference, type, settability in this
/// state, the model's own check, e.g. finiteness); only if every one passes are they stored.
/// A run of consecutive inputs (what a master sets every step) takes a fast path: no
/// per-element lookup, the model checks and stores the run at once; when it refuses a
/// value, the general path finds and reports it.
pub unsafe fn set_real<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> Status {
    const F: &str = fmi2Real::SET;
    unsafe {
        call::<M>(c, F, fmi2Real::SET_STATES, |inst| {
            let (vrs, vals) = match set_args(inst, F, vr, nvr, value) {
                Ok(a) => a,
                Err(s) => return s,
            };
            // Inputs may be set in every state fmi2SetReal may be called in.
            if let Some(first) = inst.run_of(vrs, RunKind::RealInputs) {
                if inst.model.set_real_inputs(first, vals) {
                    return Status::Ok;
                }
            }
            set_values(inst, vrs, vals)
        })
    }
}

pub unsafe fn set_integer<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> Status {
    unsafe { set_typed::<M, fmi2Integer>(c, vr, nvr, value) }
}

/// `fmi2SetBoolean`: like `fmi2SetInteger` (every value checked first, then all stored);
/// a value other than fmi2True (1) or fmi2False (0) is refused.
pub unsafe fn set_boolean<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> Status {
    unsafe { set_typed::<M, CBoolean>(c, vr, nvr, value.cast()) }
}

// ---------------------------------------------------------------------------------------
// FMU state
// ---------------------------------------------------------------------------------------

/// Byte layout of a saved state (little endian): `b"HOFMUST1"`, u32 GUID length, GUID
/// bytes, u8 machine state, f64 time, f64 start time, u8 stop-time flag, f64 stop time, u8
/// tolerance flag, f64 tolerance, then the model's own snapshot ([`CoSimModel::snapshot`]).
const STATE_TAG: &[u8; 8] = b"HOFMUST1";

fn encode_state<M: CoSimModel>(inst: &Instance<M>) -> Vec<u8> {
    let model = inst.model.snapshot();
    let mut b = Vec::with_capacity(64 + M::GUID.len() + model.len());
    b.extend_from_slice(STATE_TAG);
    b.extend_from_slice(&(M::GUID.len() as u32).to_le_bytes());
    b.extend_from_slice(M::GUID.as_bytes());
    b.push(inst.state as u8);
    b.extend_from_slice(&inst.time.to_le_bytes());
    let e = inst.experiment;
    b.extend_from_slice(&e.start_time.to_le_bytes());
    b.push(e.stop_time.is_some() as u8);
    b.extend_from_slice(&e.stop_time.unwrap_or(0.0).to_le_bytes());
    b.push(e.tolerance.is_some() as u8);
    b.extend_from_slice(&e.tolerance.unwrap_or(0.0).to_le_bytes());
    b.extend_from_slice(&model);
    b
}

struct DecodedState<'a> {
    state: MachineState,
    time: f64,
    experiment: Experiment,
    model: &'a [u8],
}

fn decode_state<M: CoSimModel>(b: &[u8]) -> Result<DecodedState<'_>, String> {
    let mut r = ByteReader::new(b, "serialised state");
    if r.take(8)? != STATE_TAG {
        return Err("not a serialised state of a hangoff FMU (bad header)".into());
    }
    let n = r.u32()? as usize;
    let guid = r.take(n)?;
    if guid != M::GUID.as_bytes() {
        return Err(format!(
            "the state belongs to the FMU with GUID {}, not to this one ({})",
            String::from_utf8_lossy(guid),
            M::GUID
        ));
    }
    let s = r.take(1)?[0];
    let state =
        MachineState::from_u8(s).ok_or_else(|| format!("invalid saved machine state {s}"))?;
    // A state is saved only where fmi2GetFMUstate is allowed; any other (StepInProgress,
    // StepCanceled, Fatal) would leave an instance that could not even be reset or freed.
    if !state::FMU_STATE.contains(state) {
        return Err(format!("the saved machine state {state:?} is not one a state is saved in"));
    }
    let time = r.f64()?;
    let start_time = r.f64()?;
    let has_stop = r.take(1)?[0] != 0;
    let stop = r.f64()?;
    let has_tol = r.take(1)?[0] != 0;
    let tol = r.f64()?;
    // What fmi2SetupExperiment and fmi2DoStep would not have let through: a NaN time would
    // switch off the communication-point check.
    if !(time.is_finite() && start_time.is_finite()) || (has_stop && !(stop.is_finite() && stop >= start_time)) || (has_tol && !(tol.is_finite() && tol > 0.0)) {
        return Err(format!("the saved time {time} s or experiment (start {start_time}, stop {stop}, tolerance {tol}) is not one this FMU can be in"));
    }
    // The clock starts at startTime and steps only forward, never past stopTime.
    let stepped = matches!(state, MachineState::StepComplete | MachineState::StepFailed | MachineState::Terminated | MachineState::Error);
    // (A step may end past stopTime by its slack, with the largest step a saved clock
    // cannot tell: that of the whole run.)
    if stepped && (time < start_time - time_slack(start_time, 0.0) || (has_stop && time > stop + stop_slack(start_time, stop, stop - start_time))) {
        return Err(format!("the saved time {time} s lies outside the experiment's [{start_time}, {}] s", if has_stop { stop.to_string() } else { "no stop".into() }));
    }
    // Before the first step the clock is the start time (fmi2SetupExperiment sets both).
    if !stepped && time.to_bits() != start_time.to_bits() {
        return Err(format!("the saved time {time} s is not the start time {start_time} s, as it is in the machine state {state:?} (no step taken)"));
    }
    Ok(DecodedState {
        state,
        time,
        experiment: Experiment {
            start_time,
            stop_time: has_stop.then_some(stop),
            tolerance: has_tol.then_some(tol),
        },
        model: r.rest(),
    })
}

/// Where in `inst.saved_states` the state behind `s` is, if it is one this instance made
/// and has not freed. `s` is a handle ([`SavedState::handle`]), only compared: a foreign,
/// stale or made-up one is reported, never dereferenced.
fn saved_index<M: CoSimModel>(inst: &Instance<M>, s: fmi2FMUstate) -> Option<usize> {
    inst.saved_states.iter().position(|saved| saved.handle == s.addr())
}

/// Store `bytes` as the state `*state_out`: a new one of this instance when it is NULL, else
/// the given one (which must be this instance's) overwritten.
unsafe fn store_state<M: CoSimModel>(inst: &mut Instance<M>, function: &str, state_out: *mut fmi2FMUstate, bytes: Vec<u8>) -> Status {
    // SAFETY: the caller checked that state_out is not NULL; it points to the importer's
    // fmi2FMUstate variable (FMI contract).
    let existing = unsafe { *state_out };
    if existing.is_null() {
        let saved = SavedState::new(bytes);
        let token = saved.token();
        inst.saved_states.push(saved);
        // SAFETY: as above.
        unsafe { *state_out = token };
        return Status::Ok;
    }
    match saved_index(inst, existing) {
        Some(i) => {
            inst.saved_states[i].bytes = bytes;
            Status::Ok
        }
        None => inst.error(function, "*FMUstate is neither NULL nor a state of this instance"),
    }
}

/// `fmi2GetFMUstate`: a new state when `*state` is NULL, else the given one is overwritten.
pub unsafe fn get_fmu_state<M: CoSimModel>(
    c: fmi2Component,
    state_out: *mut fmi2FMUstate,
) -> Status {
    const F: &str = "fmi2GetFMUstate";
    unsafe {
        call::<M>(c, F, state::FMU_STATE, |inst| {
            if state_out.is_null() {
                return inst.error(F, "FMUstate is NULL");
            }
            let bytes = encode_state(inst);
            store_state(inst, F, state_out, bytes)
        })
    }
}

/// `fmi2SetFMUstate`: the instance continues exactly (bit for bit) from the saved state,
/// including its machine state and communication point.
pub unsafe fn set_fmu_state<M: CoSimModel>(c: fmi2Component, fmu_state: fmi2FMUstate) -> Status {
    const F: &str = "fmi2SetFMUstate";
    unsafe {
        call::<M>(c, F, state::FMU_STATE, |inst| {
            let Some(i) = saved_index(inst, fmu_state) else {
                return inst.error(F, "FMUstate is NULL or not a state of this instance");
            };
            // The bytes were checked when they were saved or deserialised; decoding borrows
            // them while the model restores, so they are taken out and put back.
            let bytes = std::mem::take(&mut inst.saved_states[i].bytes);
            let status = restore_state(inst, F, &bytes);
            inst.saved_states[i].bytes = bytes;
            status
        })
    }
}

/// Restore the instance (machine state, time, experiment and model) from saved bytes.
fn restore_state<M: CoSimModel>(inst: &mut Instance<M>, function: &str, bytes: &[u8]) -> Status {
    let d = match decode_state::<M>(bytes) {
        Ok(d) => d,
        Err(why) => return inst.error(function, &why),
    };
    if let Err(why) = inst.model.restore(d.model) {
        return inst.error(function, &why);
    }
    inst.state = d.state;
    inst.time = d.time;
    inst.experiment = d.experiment;
    Status::Ok
}

/// `fmi2FreeFMUstate`: a NULL pointer (or `*FMUstate == NULL`) is ignored.
pub unsafe fn free_fmu_state<M: CoSimModel>(
    c: fmi2Component,
    fmu_state: *mut fmi2FMUstate,
) -> Status {
    const F: &str = "fmi2FreeFMUstate";
    unsafe {
        call::<M>(c, F, state::FMU_STATE, |inst| {
            if fmu_state.is_null() || (*fmu_state).is_null() {
                return Status::Ok;
            }
            match saved_index(inst, *fmu_state) {
                Some(i) => {
                    drop(inst.saved_states.swap_remove(i));
                    *fmu_state = ptr::null_mut();
                    Status::Ok
                }
                None => inst.error(F, "FMUstate is not a state of this instance"),
            }
        })
    }
}

pub unsafe fn serialized_fmu_state_size<M: CoSimModel>(
    c: fmi2Component,
    fmu_state: fmi2FMUstate,
    size: *mut usize,
) -> Status {
    const F: &str = "fmi2SerializedFMUstateSize";
    unsafe {
        call::<M>(c, F, state::FMU_STATE, |inst| {
            let Some(i) = saved_index(inst, fmu_state) else {
                return inst.error(F, "FMUstate is NULL or not a state of this instance");
            };
            let s = &inst.saved_states[i];
            if size.is_null() {
                return inst.error(F, "size is NULL");
            }
            *size = s.bytes.len();
            Status::Ok
        })
    }
}

pub unsafe fn serialize_fmu_state<M: CoSimModel>(
    c: fmi2Component,
    fmu_state: fmi2FMUstate,
    out: *mut fmi2Byte,
    size: usize,
) -> Status {
    const F: &str = "fmi2SerializeFMUstate";
    unsafe {
        call::<M>(c, F, state::FMU_STATE, |inst| {
            let Some(i) = saved_index(inst, fmu_state) else {
                return inst.error(F, "FMUstate is NULL or not a state of this instance");
            };
            let s = &inst.saved_states[i];
            if size < s.bytes.len() {
                return inst.error(F, &format!("size = {size} is smaller than the serialised state ({} bytes; see fmi2SerializedFMUstateSize)", s.bytes.len()));
            }
            let dst = match slice_mut(inst, F, "serializedState[]", out as *mut u8, s.bytes.len()) {
                Ok(d) => d,
                Err(st) => return st,
            };
            dst.copy_from_slice(&s.bytes);
            Status::Ok
        })
    }
}

/// `fmi2DeSerializeFMUstate`: the bytes are checked here (header, GUID, machine state, and
/// the model part as far as it can be without restoring it: [`CoSimModel::check_snapshot`]);
/// what only the model's numerics can tell is checked when the state is set.
pub unsafe fn deserialize_fmu_state<M: CoSimModel>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state_out: *mut fmi2FMUstate,
) -> Status {
    const F: &str = "fmi2DeSerializeFMUstate";
    unsafe {
        call::<M>(c, F, state::FMU_STATE, |inst| {
            if state_out.is_null() {
                return inst.error(F, "FMUstate is NULL");
            }
            let src = match slice(inst, F, "serializedState[]", bytes as *const u8, size) {
                Ok(s) => s,
                Err(st) => return st,
            };
            if let Err(why) = decode_state::<M>(src).and_then(|d| M::check_snapshot(d.model, d.state)) {
                return inst.error(F, &why);
            }
            let bytes = src.to_vec();
            store_state(inst, F, state_out, bytes)
        })
    }
}

// ---------------------------------------------------------------------------------------
// Derivatives
// ---------------------------------------------------------------------------------------

/// Not provided (modelDescription: `providesDirectionalDerivative="false"`): `fmi2Error`.
pub unsafe fn get_directional_derivative<M: CoSimModel>(
    c: fmi2Component,
    _v_unknown: *const fmi2ValueReference,
    _n_unknown: usize,
    _v_known: *const fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const fmi2Real,
    _dv_unknown: *mut fmi2Real,
) -> Status {
    const F: &str = "fmi2GetDirectionalDerivative";
    unsafe {
        call::<M>(c, F, state::GET_DIRECTIONAL_DERIVATIVE, |inst| {
            inst.error(
                F,
                "not provided by this FMU (providesDirectionalDerivative is false)",
            )
        })
    }
}

/// `fmi2SetRealInputDerivatives`: only for Real inputs, orders 1..=MAX_INPUT_DERIVATIVE_ORDER;
/// checked as a whole before anything is stored, like `fmi2SetReal` (and with the same
/// fast path for a run of consecutive inputs).
pub unsafe fn set_real_input_derivatives<M: CoSimModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> Status {
    const F: &str = "fmi2SetRealInputDerivatives";
    unsafe {
        call::<M>(c, F, state::SET_REAL_INPUT_DERIVATIVES, |inst| {
            let (vrs, orders, vals) = match (
                slice(inst, F, "vr[]", vr, nvr),
                slice(inst, F, "order[]", order, nvr),
                slice(inst, F, "value[]", value, nvr),
            ) {
                (Ok(a), Ok(b), Ok(d)) => (a, b, d),
                (Err(s), _, _) | (_, Err(s), _) | (_, _, Err(s)) => return s,
            };
            if let Some(first) = inst.run_of(vrs, RunKind::RealInputs) {
                let max = M::MAX_INPUT_DERIVATIVE_ORDER;
                let orders_ok = orders.iter().fold(true, |ok, &o| ok & (1 <= o && o <= max));
                if orders_ok && inst.model.set_input_derivatives(first, orders, vals) {
                    return Status::Ok;
                }
            }
            for k in 0..nvr {
                let (r, o, x) = (vrs[k], orders[k], vals[k]);
                let i = match resolve(inst, F, r, Some(VarType::Real), "Real") {
                    Ok(i) => i,
                    Err(s) => return s,
                };
                let v = inst.variable(i);
                if v.causality != Causality::Input {
                    return inst.error(
                        F,
                        &format!(
                            "{} (vr {r}) is {}; derivatives can only be set for inputs",
                            v.name,
                            causality_name(v.causality)
                        ),
                    );
                }
                if o < 1 || o > M::MAX_INPUT_DERIVATIVE_ORDER {
                    return inst.error(
                        F,
                        &format!("{} (vr {r}): derivative order {o} is not supported (orders 1 to {} are)", v.name, M::MAX_INPUT_DERIVATIVE_ORDER),
                    );
                }
                if let Err(why) = inst.model.check_input_derivative(i, o, x) {
                    return inst.error(
                        F,
                        &format!(
                            "{} (vr {r}), derivative of order {o} = {x}: {why}; nothing was set",
                            v.name
                        ),
                    );
                }
            }
            for k in 0..nvr {
                let i = inst.lookup(vrs[k]).expect("checked above");
                inst.model.set_input_derivative(i, orders[k], vals[k]);
            }
            Status::Ok
        })
    }
}

/// Not provided (modelDescription: `maxOutputDerivativeOrder="0"`): `fmi2Error`.
pub unsafe fn get_real_output_derivatives<M: CoSimModel>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> Status {
    const F: &str = "fmi2GetRealOutputDerivatives";
    unsafe {
        call::<M>(c, F, state::GET_REAL_OUTPUT_DERIVATIVES, |inst| {
            inst.error(
                F,
                "output derivatives are not provided by this FMU (maxOutputDerivativeOrder is 0)",
            )
        })
    }
}

// ---------------------------------------------------------------------------------------
// Stepping and status
// ---------------------------------------------------------------------------------------

/// How far `currentCommunicationPoint` may stray from the instance's own clock [s]: the
/// importer's clock may be `start + n h` while ours is the last point plus its step; they
/// differ by a rounding or two of the time, and a step may be given to some 1e-9 of itself.
/// Not relative to the time itself: at t = 1.7e9 s (a clock in Unix seconds) 1e-9 of it
/// let a master skip 1.7 s of physics unnoticed.
fn time_slack(time: f64, h: f64) -> f64 {
    1e-9 * h.abs() + 16.0 * f64::EPSILON * time.abs().max(1.0)
}

/// How far past stopTime a step may end [s]: a master that adds up its steps (`t += h`)
/// drifts from `start + n h` by up to 1e-9 of the run (3.2e-8 s after 3600 s in 0.01 s
/// steps), and its last step must still be taken.
fn stop_slack(start: f64, stop: f64, h: f64) -> f64 {
    1e-9 * ((stop - start).abs() + h.abs()) + time_slack(stop, h)
}

/// `fmi2DoStep`, synchronous. `communicationStepSize` must be positive and finite,
/// `currentCommunicationPoint` the instance's current time (to rounding), and the step may
/// not end past a stopTime given to `fmi2SetupExperiment`: otherwise `fmi2Error` and the
/// instance stays where it is. A model `Discard` leaves the instance in
/// `StepFailed` (restore a saved state or terminate); a model `Error` in `Error`.
pub unsafe fn do_step<M: CoSimModel>(
    c: fmi2Component,
    t: fmi2Real,
    h: fmi2Real,
    _no_set_prior: fmi2Boolean,
) -> Status {
    const F: &str = "fmi2DoStep";
    unsafe {
        call::<M>(c, F, state::DO_STEP, |inst| {
            if !(h.is_finite() && h > 0.0) {
                return inst.error(
                    F,
                    &format!("communicationStepSize = {}: must be positive and finite", Shown(h)),
                );
            }
            if !t.is_finite() || (t - inst.time).abs() > time_slack(inst.time, h) {
                return inst.error(
                    F,
                    &format!(
                        "currentCommunicationPoint = {} but the instance is at t = {} s",
                        Shown(t),
                        Shown(inst.time)
                    ),
                );
            }
            // FMI 2.0 (fmi2SetupExperiment): "if the environment tries to compute past
            // stopTime the FMU has to return fmi2Status = fmi2Error".
            if let Some(stop) = inst.experiment.stop_time {
                if t + h > stop + stop_slack(inst.experiment.start_time, stop, h) {
                    return inst.error(
                        F,
                        &format!("a step from t = {} s by {} s ends at {} s, past stopTime = {} s set by fmi2SetupExperiment", Shown(t), Shown(h), Shown(t + h), Shown(stop)),
                    );
                }
            }
            match inst.model.do_step(t, h) {
                Ok(()) => {
                    inst.time = t + h;
                    Status::Ok
                }
                Err(e) => {
                    let (next, cat) = match e.status {
                        Status::Discard => (MachineState::StepFailed, CAT_DISCARD),
                        _ => (MachineState::Error, CAT_ERROR),
                    };
                    inst.log(
                        e.status,
                        cat,
                        &format!("{F}: step from t = {} s by {} s: {}", Shown(t), Shown(h), e.message),
                    );
                    inst.state = next;
                    e.status
                }
            }
        })
    }
}

/// Asynchronous steps do not exist here, so `StepInProgress` never holds and every call is
/// an illegal call sequence (`fmi2Error`).
pub unsafe fn cancel_step<M: CoSimModel>(c: fmi2Component) -> Status {
    unsafe { call::<M>(c, "fmi2CancelStep", state::CANCEL_STEP, |_| Status::Ok) }
}

fn unavailable_status<M: CoSimModel>(inst: &Instance<M>, function: &str, kind: c_int) -> Status {
    let name = match kind {
        FMI2_DO_STEP_STATUS => "fmi2DoStepStatus",
        FMI2_PENDING_STATUS => "fmi2PendingStatus",
        FMI2_LAST_SUCCESSFUL_TIME => "fmi2LastSuccessfulTime",
        FMI2_TERMINATED => "fmi2Terminated",
        _ => return inst.error(function, &format!("invalid fmi2StatusKind {kind}")),
    };
    // FMI 2.0 section 2.1.3: in co-simulation fmi2Discard is returned when the slave cannot
    // provide the requested status information.
    inst.log(
        Status::Discard,
        CAT_DISCARD,
        &format!("{function}: status {name} is not available from {function} (this FMU steps synchronously and never returns fmi2Pending)"),
    );
    Status::Discard
}

pub unsafe fn get_status<M: CoSimModel>(
    c: fmi2Component,
    kind: c_int,
    value: *mut c_int,
) -> Status {
    const F: &str = "fmi2GetStatus";
    unsafe {
        call::<M>(c, F, state::GET_STATUS, |inst| {
            if value.is_null() {
                return inst.error(F, "value is NULL");
            }
            unavailable_status(inst, F, kind)
        })
    }
}

/// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`: the current communication point [s].
pub unsafe fn get_real_status<M: CoSimModel>(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2Real,
) -> Status {
    const F: &str = "fmi2GetRealStatus";
    unsafe {
        call::<M>(c, F, state::GET_STATUS, |inst| {
            if value.is_null() {
                return inst.error(F, "value is NULL");
            }
            if kind == FMI2_LAST_SUCCESSFUL_TIME {
                *value = inst.time;
                return Status::Ok;
            }
            unavailable_status(inst, F, kind)
        })
    }
}

pub unsafe fn get_integer_status<M: CoSimModel>(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2Integer,
) -> Status {
    const F: &str = "fmi2GetIntegerStatus";
    unsafe {
        call::<M>(c, F, state::GET_STATUS, |inst| {
            if value.is_null() {
                return inst.error(F, "value is NULL");
            }
            unavailable_status(inst, F, kind)
        })
    }
}

/// `fmi2GetBooleanStatus(fmi2Terminated)`: always false (this FMU never asks to stop).
pub unsafe fn get_boolean_status<M: CoSimModel>(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2Boolean,
) -> Status {
    const F: &str = "fmi2GetBooleanStatus";
    unsafe {
        call::<M>(c, F, state::GET_STATUS, |inst| {
            if value.is_null() {
                return inst.error(F, "value is NULL");
            }
            if kind == FMI2_TERMINATED {
                *value = FMI2_FALSE;
                return Status::Ok;
            }
            unavailable_status(inst, F, kind)
        })
    }
}

pub unsafe fn get_string_status<M: CoSimModel>(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2String,
) -> Status {
    const F: &str = "fmi2GetStringStatus";
    unsafe {
        call::<M>(c, F, state::GET_STATUS, |inst| {
            if value.is_null() {
                return inst.error(F, "value is NULL");
            }
            unavailable_status(inst, F, kind)
        })
    }
}
