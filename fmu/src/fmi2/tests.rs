//! The FMI layer driven through its generic functions with a small mock model (no physics):
//! state machine, call-sequence errors, argument checks, saved states, panics.

use std::ffi::{c_int, c_void, CStr};
use std::ptr;

use hangoff_fmu_testlogger::{Capture, LOGGER};

use super::api;
use super::model::{CoSimModel, Experiment, ModelError};
use super::types::*;
use crate::descriptors::{Causality, VarType, Variability, Variable};

/// x' = u (with u linear over the step), y = k x, `positive` = x > 0; `n` an integer and
/// `on` a Boolean parameter (stored only). A step whose input exceeds 1e6 is discarded;
/// k = 13 makes do_step panic. `updates` counts `update_outputs` calls.
#[derive(Clone)]
struct Mock {
    u: f64,
    du: f64,
    x: f64,
    k: f64,
    n: i32,
    on: bool,
    initialised: bool,
    updates: u32,
}

const VARS: &[Variable] = &[
    Variable {
        name: "u",
        vr: 0,
        causality: Causality::Input,
        variability: Variability::Continuous,
        var_type: VarType::Real,
        start: Some(0.0),
        unit: "",
        description: "input",
    },
    Variable {
        name: "y",
        vr: 100,
        causality: Causality::Output,
        variability: Variability::Continuous,
        var_type: VarType::Real,
        start: None,
        unit: "",
        description: "output",
    },
    Variable {
        name: "k",
        vr: 1000,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        var_type: VarType::Real,
        start: Some(2.0),
        unit: "",
        description: "gain",
    },
    Variable {
        name: "n",
        vr: 2000,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        var_type: VarType::Integer,
        start: Some(1.0),
        unit: "",
        description: "selector",
    },
    Variable {
        name: "on",
        vr: 3000,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        var_type: VarType::Boolean,
        start: Some(0.0),
        unit: "",
        description: "switch",
    },
    Variable {
        name: "positive",
        vr: 101,
        causality: Causality::Output,
        variability: Variability::Discrete,
        var_type: VarType::Boolean,
        start: None,
        unit: "",
        description: "x > 0",
    },
];
/// Indices of the Boolean variables in VARS.
const ON: usize = 4;
const POSITIVE: usize = 5;

impl CoSimModel for Mock {
    const GUID: &'static str = "{00000000-0000-0000-0000-00000000beef}";
    const MODEL_IDENTIFIER: &'static str = "mock";
    const MAX_INPUT_DERIVATIVE_ORDER: i32 = 1;
    fn variables() -> &'static [Variable] {
        VARS
    }
    fn new() -> Self {
        Mock {
            u: 0.0,
            du: 0.0,
            x: 0.0,
            k: 2.0,
            n: 1,
            on: false,
            initialised: false,
            updates: 0,
        }
    }
    fn reset(&mut self) {
        *self = Mock::new();
    }
    fn update_outputs(&mut self) -> Result<(), ModelError> {
        self.updates += 1;
        Ok(())
    }
    fn get_real(&self, var: usize) -> f64 {
        match var {
            0 => self.u,
            1 => self.k * self.x,
            2 => self.k,
            _ => unreachable!(),
        }
    }
    fn get_integer(&self, _var: usize) -> i32 {
        self.n
    }
    fn check_real(&self, _var: usize, value: f64) -> Result<(), String> {
        if value.is_finite() {
            Ok(())
        } else {
            Err("must be finite".into())
        }
    }
    fn set_real(&mut self, var: usize, value: f64) {
        match var {
            0 => {
                self.u = value;
                self.du = 0.0;
            }
            2 => self.k = value,
            _ => unreachable!(),
        }
    }
    fn check_integer(&self, _var: usize, value: i32) -> Result<(), String> {
        if (0..3).contains(&value) {
            Ok(())
        } else {
            Err("must be 0, 1 or 2".into())
        }
    }
    fn set_integer(&mut self, _var: usize, value: i32) {
        self.n = value;
    }
    fn get_boolean(&self, var: usize) -> bool {
        match var {
            ON => self.on,
            POSITIVE => self.x > 0.0,
            _ => unreachable!(),
        }
    }
    fn check_boolean(&self, _var: usize, _value: bool) -> Result<(), String> {
        Ok(())
    }
    fn set_boolean(&mut self, var: usize, value: bool) {
        assert_eq!(var, ON, "the layer only sets the Boolean parameter");
        self.on = value;
    }
    fn check_input_derivative(&self, _var: usize, _order: i32, value: f64) -> Result<(), String> {
        self.check_real(0, value)
    }
    fn set_input_derivative(&mut self, _var: usize, _order: i32, value: f64) {
        self.du = value;
    }
    fn enter_initialization(&mut self, _e: &Experiment) -> Result<(), ModelError> {
        Ok(())
    }
    fn exit_initialization(&mut self) -> Result<(), ModelError> {
        if self.k < 0.0 {
            return Err(ModelError::error("parameter k = -1 must not be negative"));
        }
        self.initialised = true;
        Ok(())
    }
    fn do_step(&mut self, _t: f64, h: f64) -> Result<(), ModelError> {
        if self.k == 13.0 {
            panic!("unlucky gain");
        }
        if self.u > 1e6 {
            return Err(ModelError::discard("input too large"));
        }
        self.x += h * self.u + 0.5 * h * h * self.du;
        self.u += h * self.du;
        Ok(())
    }
    fn snapshot(&self) -> Vec<u8> {
        [self.u, self.du, self.x, self.k]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .chain(self.n.to_le_bytes())
            .chain([self.on as u8])
            .collect()
    }
    fn check_snapshot(b: &[u8], _saved_in: crate::fmi2::MachineState) -> Result<(), String> {
        if b.len() != 37 {
            return Err(format!("model state has {} bytes, expected 37", b.len()));
        }
        Ok(())
    }
    fn restore(&mut self, b: &[u8]) -> Result<(), String> {
        Self::check_snapshot(b, crate::fmi2::MachineState::StepComplete)?;
        let f = |i: usize| f64::from_le_bytes(b[8 * i..8 * i + 8].try_into().unwrap());
        *self = Mock {
            u: f(0),
            du: f(1),
            x: f(2),
            k: f(3),
            n: i32::from_le_bytes(b[32..36].try_into().unwrap()),
            on: b[36] != 0,
            initialised: true,
            updates: self.updates,
        };
        Ok(())
    }
}

struct Fixture {
    capture: Box<Capture>,
    c: fmi2Component,
}

fn callbacks(capture: &Capture) -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        // SAFETY: same C ABI; the status enum is passed as a C int.
        logger: Some(unsafe {
            std::mem::transmute::<
                hangoff_fmu_testlogger::CLogger,
                unsafe extern "C" fn(*mut c_void, fmi2String, Status, fmi2String, fmi2String, ...),
            >(LOGGER)
        }),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: capture.env(),
    }
}

fn instantiate(name: &CStr) -> Fixture {
    let capture = Capture::new();
    let cb = callbacks(&capture);
    let guid = std::ffi::CString::new(Mock::GUID).unwrap();
    let c = unsafe {
        api::instantiate::<Mock>(
            name.as_ptr(),
            FMI2_CO_SIMULATION,
            guid.as_ptr(),
            ptr::null(),
            &cb,
            0,
            0,
        )
    };
    assert!(!c.is_null());
    Fixture { capture, c }
}

impl Fixture {
    fn set_real(&self, vr: u32, v: f64) -> Status {
        unsafe { api::set_real::<Mock>(self.c, &vr, 1, &v) }
    }
    fn get_real(&self, vr: u32) -> (Status, f64) {
        let mut v = f64::NAN;
        let s = unsafe { api::get_real::<Mock>(self.c, &vr, 1, &mut v) };
        (s, v)
    }
    fn set_booleans(&self, vrs: &[u32], vals: &[fmi2Boolean]) -> Status {
        assert_eq!(vrs.len(), vals.len());
        unsafe { api::set_boolean::<Mock>(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr()) }
    }
    fn get_boolean(&self, vr: u32) -> (Status, fmi2Boolean) {
        let mut v = -7;
        let s = unsafe { api::get_boolean::<Mock>(self.c, &vr, 1, &mut v) };
        (s, v)
    }
    /// The model behind the instance (to look at what the layer did to it).
    fn model(&self) -> &Mock {
        // SAFETY: `c` is a live instance of Mock made by `instantiate`, used on this thread.
        unsafe { &(*(self.c as *const super::instance::Instance<Mock>)).model }
    }
    fn step(&self, t: f64, h: f64) -> Status {
        unsafe { api::do_step::<Mock>(self.c, t, h, 0) }
    }
    fn init(&self) {
        unsafe {
            assert_eq!(
                api::setup_experiment::<Mock>(self.c, 0, 0.0, 0.0, 0, 0.0),
                Status::Ok
            );
            assert_eq!(api::enter_initialization_mode::<Mock>(self.c), Status::Ok);
            assert_eq!(api::exit_initialization_mode::<Mock>(self.c), Status::Ok);
        }
    }
    fn last_error(&self) -> String {
        self.capture.last().map(|r| r.message).unwrap_or_default()
    }
}

impl Drop for Fixture {
    fn drop(&mut self) {
        unsafe { api::free_instance::<Mock>(self.c) };
    }
}

#[test]
fn instantiate_rejects_bad_arguments_with_a_reason() {
    let capture = Capture::new();
    let cb = callbacks(&capture);
    let guid = std::ffi::CString::new(Mock::GUID).unwrap();
    unsafe {
        let c = api::instantiate::<Mock>(
            c"a".as_ptr(),
            FMI2_CO_SIMULATION,
            c"{wrong}".as_ptr(),
            ptr::null(),
            &cb,
            0,
            0,
        );
        assert!(c.is_null());
        assert!(capture.contains(&["fmi2Instantiate", "wrong GUID {wrong}", Mock::GUID]));
        let c = api::instantiate::<Mock>(
            c"a".as_ptr(),
            FMI2_MODEL_EXCHANGE,
            guid.as_ptr(),
            ptr::null(),
            &cb,
            0,
            0,
        );
        assert!(c.is_null());
        assert!(capture.contains(&["fmi2ModelExchange requested"]));
        let c = api::instantiate::<Mock>(c"a".as_ptr(), 7, guid.as_ptr(), ptr::null(), &cb, 0, 0);
        assert!(c.is_null());
        assert!(capture.contains(&["invalid fmi2Type 7"]));
        let c = api::instantiate::<Mock>(
            c"".as_ptr(),
            FMI2_CO_SIMULATION,
            guid.as_ptr(),
            ptr::null(),
            &cb,
            0,
            0,
        );
        assert!(c.is_null());
        assert!(capture.contains(&["instance name is empty"]));
        let c = api::instantiate::<Mock>(
            ptr::null(),
            FMI2_CO_SIMULATION,
            guid.as_ptr(),
            ptr::null(),
            &cb,
            0,
            0,
        );
        assert!(c.is_null());
        assert!(capture.contains(&["instance name is NULL"]));
        let c = api::instantiate::<Mock>(
            c"a".as_ptr(),
            FMI2_CO_SIMULATION,
            ptr::null(),
            ptr::null(),
            &cb,
            0,
            0,
        );
        assert!(c.is_null());
        assert!(capture.contains(&["GUID is NULL"]));
        // No logger, no callbacks: NULL, nothing to log to.
        let no_logger = fmi2CallbackFunctions { logger: None, ..cb };
        assert!(api::instantiate::<Mock>(
            c"a".as_ptr(),
            FMI2_CO_SIMULATION,
            guid.as_ptr(),
            ptr::null(),
            &no_logger,
            0,
            0
        )
        .is_null());
        assert!(api::instantiate::<Mock>(
            c"a".as_ptr(),
            FMI2_CO_SIMULATION,
            guid.as_ptr(),
            ptr::null(),
            ptr::null(),
            0,
            0
        )
        .is_null());
        // freeing NULL is harmless
        api::free_instance::<Mock>(ptr::null_mut());
    }
}

#[test]
fn illegal_calls_name_the_function_and_the_state() {
    let f = instantiate(c"inst");
    assert_eq!(f.step(0.0, 1.0), Status::Error);
    assert!(
        f.last_error()
            .contains("fmi2DoStep: illegal call sequence: not allowed in state Instantiated"),
        "{}",
        f.last_error()
    );
    assert_eq!(f.get_real(100).0, Status::Error);
    assert!(f.last_error().contains("fmi2GetReal") && f.last_error().contains("Instantiated"));
    unsafe {
        assert_eq!(api::exit_initialization_mode::<Mock>(f.c), Status::Error);
        assert_eq!(api::terminate::<Mock>(f.c), Status::Error);
        assert_eq!(api::cancel_step::<Mock>(f.c), Status::Error);
        assert!(f.last_error().contains("fmi2CancelStep"));
    }
    f.init();
    unsafe {
        assert_eq!(
            api::setup_experiment::<Mock>(f.c, 0, 0.0, 0.0, 0, 0.0),
            Status::Error
        );
        assert!(
            f.last_error().contains("fmi2SetupExperiment")
                && f.last_error().contains("StepComplete")
        );
        assert_eq!(api::enter_initialization_mode::<Mock>(f.c), Status::Error);
        assert_eq!(api::terminate::<Mock>(f.c), Status::Ok);
    }
    assert_eq!(f.step(0.0, 1.0), Status::Error);
    assert!(f.last_error().contains("state Terminated"));
    assert_eq!(f.set_real(0, 1.0), Status::Error);
    // reads are still allowed after terminate
    assert_eq!(f.get_real(100).0, Status::Ok);
    unsafe { assert_eq!(api::reset::<Mock>(f.c), Status::Ok) };
    assert_eq!(f.get_real(1000).0, Status::Error); // Instantiated again
    f.init();
    assert_eq!(f.step(0.0, 1.0), Status::Ok);
}

#[test]
fn values_are_checked_and_a_rejected_set_changes_nothing() {
    let f = instantiate(c"inst");
    assert_eq!(f.set_real(1000, 3.0), Status::Ok);
    // unknown vr, wrong type, output, NaN
    assert_eq!(f.set_real(555, 1.0), Status::Error);
    assert!(f.last_error().contains("unknown value reference 555"));
    assert_eq!(f.set_real(2000, 1.0), Status::Error);
    assert!(f
        .last_error()
        .contains("n (vr 2000) is of type Integer, not Real"));
    assert_eq!(f.set_real(100, 1.0), Status::Error);
    assert!(f.last_error().contains("y (vr 100) is an output"));
    assert_eq!(f.set_real(0, f64::NAN), Status::Error);
    assert!(f.last_error().contains("u (vr 0) = NaN: must be finite"));
    // a batch with one bad value sets nothing
    let vrs = [0u32, 1000];
    let vals = [5.0, f64::INFINITY];
    assert_eq!(
        unsafe { api::set_real::<Mock>(f.c, vrs.as_ptr(), 2, vals.as_ptr()) },
        Status::Error
    );
    assert!(f.last_error().contains("k (vr 1000) = inf"));
    unsafe { api::enter_initialization_mode::<Mock>(f.c) };
    assert_eq!(f.get_real(0), (Status::Ok, 0.0));
    assert_eq!(f.get_real(1000), (Status::Ok, 3.0));
    // NULL arrays
    assert_eq!(
        unsafe { api::set_real::<Mock>(f.c, ptr::null(), 1, vals.as_ptr()) },
        Status::Error
    );
    assert!(f.last_error().contains("vr[] is NULL"));
    assert_eq!(
        unsafe { api::set_real::<Mock>(f.c, ptr::null(), 0, ptr::null()) },
        Status::Ok
    );
    // integers
    let (vr, bad, good) = (2000u32, 9, 2);
    assert_eq!(
        unsafe { api::set_integer::<Mock>(f.c, &vr, 1, &bad) },
        Status::Error
    );
    assert!(f
        .last_error()
        .contains("n (vr 2000) = 9: must be 0, 1 or 2"));
    assert_eq!(
        unsafe { api::set_integer::<Mock>(f.c, &vr, 1, &good) },
        Status::Ok
    );
    let mut got = 0;
    assert_eq!(
        unsafe { api::get_integer::<Mock>(f.c, &vr, 1, &mut got) },
        Status::Ok
    );
    assert_eq!(got, 2);
    // strings do not exist (booleans: booleans_go_through_the_same_checks)
    let mut s: fmi2String = ptr::null();
    assert_eq!(
        unsafe { api::get_string::<Mock>(f.c, &vr, 1, &mut s) },
        Status::Error
    );
    // invalid parameters at exit: error, still in initialisation mode, fixable
    assert_eq!(f.set_real(1000, -1.0), Status::Ok);
    assert_eq!(
        unsafe { api::exit_initialization_mode::<Mock>(f.c) },
        Status::Error
    );
    assert!(f
        .last_error()
        .contains("fmi2ExitInitializationMode: parameter k = -1"));
    assert_eq!(f.set_real(1000, 1.0), Status::Ok);
    assert_eq!(
        unsafe { api::exit_initialization_mode::<Mock>(f.c) },
        Status::Ok
    );
    // fixed parameters are frozen after initialisation, inputs are not
    assert_eq!(f.set_real(1000, 2.0), Status::Error);
    assert!(f.last_error().contains("k (vr 1000) is a fixed parameter"));
    assert_eq!(f.set_real(0, 2.0), Status::Ok);
    assert_eq!(
        unsafe { api::set_integer::<Mock>(f.c, &vr, 1, &good) },
        Status::Error
    );
}

/// fmi2GetBoolean and fmi2SetBoolean: the call-sequence, value-reference, type and
/// settability checks of Real and Integer, fmi2True/fmi2False only, outputs brought up to
/// date first.
#[test]
fn booleans_go_through_the_same_checks() {
    let f = instantiate(c"inst");
    let (on, positive, n, u) = (3000u32, 101u32, 2000u32, 0u32);
    // Reading before initialisation is an illegal call, as for Real values.
    assert_eq!(f.get_boolean(on).0, Status::Error);
    assert!(
        f.last_error()
            .contains("fmi2GetBoolean: illegal call sequence: not allowed in state Instantiated"),
        "{}",
        f.last_error()
    );
    assert_eq!(f.set_booleans(&[on], &[FMI2_TRUE]), Status::Ok);
    assert!(f.model().on);
    // Unknown value reference, other types, an output, a value that is no fmi2Boolean.
    assert_eq!(f.set_booleans(&[555], &[FMI2_TRUE]), Status::Error);
    assert!(f.last_error().contains("fmi2SetBoolean: unknown value reference 555"), "{}", f.last_error());
    assert_eq!(f.set_booleans(&[n], &[FMI2_TRUE]), Status::Error);
    assert!(f.last_error().contains("n (vr 2000) is of type Integer, not Boolean"), "{}", f.last_error());
    assert_eq!(f.set_booleans(&[positive], &[FMI2_FALSE]), Status::Error);
    assert!(f.last_error().contains("fmi2SetBoolean: positive (vr 101) is an output; outputs cannot be set"), "{}", f.last_error());
    assert_eq!(f.set_booleans(&[on], &[2]), Status::Error);
    assert!(
        f.last_error().contains("fmi2SetBoolean: on (vr 3000) = 2: is not an fmi2Boolean (fmi2True is 1, fmi2False 0); nothing was set"),
        "{}",
        f.last_error()
    );
    // A batch with one bad entry sets nothing; the valid fmi2False before it included.
    assert_eq!(f.set_booleans(&[on, 555], &[FMI2_FALSE, FMI2_TRUE]), Status::Error);
    assert_eq!(f.set_booleans(&[on, on], &[FMI2_FALSE, -1]), Status::Error);
    assert!(f.last_error().contains("on (vr 3000) = -1: is not an fmi2Boolean"), "{}", f.last_error());
    assert!(f.model().on, "a rejected batch changed the switch");
    // NULL arrays.
    assert_eq!(
        unsafe { api::set_boolean::<Mock>(f.c, &on, 1, ptr::null()) },
        Status::Error
    );
    assert!(f.last_error().contains("fmi2SetBoolean: value[] is NULL but its length is 1"));
    assert_eq!(
        unsafe { api::set_boolean::<Mock>(f.c, ptr::null(), 0, ptr::null()) },
        Status::Ok
    );
    unsafe {
        assert_eq!(api::setup_experiment::<Mock>(f.c, 0, 0.0, 0.0, 0, 0.0), Status::Ok);
        assert_eq!(api::enter_initialization_mode::<Mock>(f.c), Status::Ok);
    }
    // Read back as fmi2True; a parameter read does not update the outputs, an output
    // read does.
    let before = f.model().updates;
    assert_eq!(f.get_boolean(on), (Status::Ok, FMI2_TRUE));
    assert_eq!(f.model().updates, before);
    assert_eq!(f.get_boolean(positive), (Status::Ok, FMI2_FALSE));
    assert_eq!(f.model().updates, before + 1);
    assert_eq!(f.get_boolean(u).0, Status::Error);
    assert!(f.last_error().contains("fmi2GetBoolean: variable u (vr 0) is of type Real, not Boolean"), "{}", f.last_error());
    assert_eq!(f.get_boolean(999).0, Status::Error);
    assert!(f.last_error().contains("fmi2GetBoolean: unknown value reference 999"));
    let mut one = 0;
    assert_eq!(
        unsafe { api::get_boolean::<Mock>(f.c, &on, 1, ptr::null_mut()) },
        Status::Error
    );
    assert_eq!(
        unsafe { api::get_boolean::<Mock>(f.c, ptr::null(), 1, &mut one) },
        Status::Error
    );
    assert!(f.last_error().contains("vr[] is NULL but its length is 1"));
    // Still settable in initialisation mode, frozen after it.
    assert_eq!(f.set_booleans(&[on], &[FMI2_FALSE]), Status::Ok);
    assert_eq!(unsafe { api::exit_initialization_mode::<Mock>(f.c) }, Status::Ok);
    assert_eq!(f.set_booleans(&[on], &[FMI2_TRUE]), Status::Error);
    assert!(
        f.last_error().contains("fmi2SetBoolean: on (vr 3000) is a fixed parameter; it can only be set before fmi2ExitInitializationMode (the instance is in state StepComplete)"),
        "{}",
        f.last_error()
    );
    assert!(!f.model().on);
    // The output follows the state: x > 0 after a step with u = 1; several at once.
    assert_eq!(f.set_real(u, 1.0), Status::Ok);
    assert_eq!(f.step(0.0, 0.5), Status::Ok);
    let vrs = [positive, on, positive];
    let mut got = [-7; 3];
    assert_eq!(
        unsafe { api::get_boolean::<Mock>(f.c, vrs.as_ptr(), 3, got.as_mut_ptr()) },
        Status::Ok
    );
    assert_eq!(got, [FMI2_TRUE, FMI2_FALSE, FMI2_TRUE]);
    // Saved states carry the switch like any other parameter.
    let mut s: fmi2FMUstate = ptr::null_mut();
    unsafe {
        assert_eq!(api::get_fmu_state::<Mock>(f.c, &mut s), Status::Ok);
        assert_eq!(api::reset::<Mock>(f.c), Status::Ok);
        assert_eq!(f.set_booleans(&[on], &[FMI2_TRUE]), Status::Ok);
        assert_eq!(api::set_fmu_state::<Mock>(f.c, s), Status::Ok);
        assert_eq!(f.get_boolean(on), (Status::Ok, FMI2_FALSE));
        assert_eq!(f.get_boolean(positive), (Status::Ok, FMI2_TRUE));
        assert_eq!(api::free_fmu_state::<Mock>(f.c, &mut s), Status::Ok);
        // After terminate: reads go on, sets are illegal calls.
        assert_eq!(api::terminate::<Mock>(f.c), Status::Ok);
    }
    assert_eq!(f.get_boolean(positive), (Status::Ok, FMI2_TRUE));
    assert_eq!(f.set_booleans(&[on], &[FMI2_TRUE]), Status::Error);
    assert!(f.last_error().contains("fmi2SetBoolean: illegal call sequence: not allowed in state Terminated"), "{}", f.last_error());
}

#[test]
fn steps_check_their_arguments_and_follow_the_inputs() {
    let f = instantiate(c"inst");
    f.init();
    assert_eq!(f.step(0.0, 0.0), Status::Error);
    assert!(f.last_error().contains("communicationStepSize = 0"));
    assert_eq!(f.step(0.0, f64::NAN), Status::Error);
    assert_eq!(f.step(0.0, -1.0), Status::Error);
    assert_eq!(f.step(f64::INFINITY, 1.0), Status::Error);
    assert_eq!(f.step(0.5, 1.0), Status::Error);
    assert!(f
        .last_error()
        .contains("currentCommunicationPoint = 0.5 but the instance is at t = 0 s"));
    // still usable: ramp input with derivative
    assert_eq!(f.set_real(0, 1.0), Status::Ok);
    let (vr, order, d) = (0u32, 1, 2.0);
    assert_eq!(
        unsafe { api::set_real_input_derivatives::<Mock>(f.c, &vr, 1, &order, &d) },
        Status::Ok
    );
    assert_eq!(f.step(0.0, 0.5), Status::Ok);
    // x = 1*0.5 + 0.5*0.25*2 = 0.75, y = 2x
    assert_eq!(f.get_real(100), (Status::Ok, 1.5));
    let mut t = 0.0;
    assert_eq!(
        unsafe { api::get_real_status::<Mock>(f.c, FMI2_LAST_SUCCESSFUL_TIME, &mut t) },
        Status::Ok
    );
    assert_eq!(t, 0.5);
    // derivative checks
    let bad_order = 2;
    assert_eq!(
        unsafe { api::set_real_input_derivatives::<Mock>(f.c, &vr, 1, &bad_order, &d) },
        Status::Error
    );
    assert!(f
        .last_error()
        .contains("derivative order 2 is not supported"));
    let out = 100u32;
    assert_eq!(
        unsafe { api::set_real_input_derivatives::<Mock>(f.c, &out, 1, &order, &d) },
        Status::Error
    );
    assert!(f
        .last_error()
        .contains("y (vr 100) is an output; derivatives can only be set for inputs"));
    let nan = f64::NAN;
    assert_eq!(
        unsafe { api::set_real_input_derivatives::<Mock>(f.c, &vr, 1, &order, &nan) },
        Status::Error
    );
    // tiny rounding difference in the communication point is accepted
    assert_eq!(f.step(0.5 + 1e-15, 0.5), Status::Ok);
    // On a clock in Unix seconds a point a step ahead is refused, and the master's
    // start + n h is taken where the instance's clock adds up the steps.
    let g = instantiate(c"epoch");
    let t0 = 1.7e9;
    unsafe {
        assert_eq!(api::setup_experiment::<Mock>(g.c, 0, 0.0, t0, 0, 0.0), Status::Ok);
        assert_eq!(api::enter_initialization_mode::<Mock>(g.c), Status::Ok);
        assert_eq!(api::exit_initialization_mode::<Mock>(g.c), Status::Ok);
    }
    assert_eq!(g.step(t0, 0.1), Status::Ok);
    assert_eq!(g.step(t0 + 1.5, 0.1), Status::Error);
    assert!(g.last_error().contains("currentCommunicationPoint = 1700000001.5 but the instance is at t = 1700000000.1 s"), "{}", g.last_error());
    for n in 1..1000 {
        assert_eq!(g.step(t0 + n as f64 * 0.1, 0.1), Status::Ok, "step {n}: {}", g.last_error());
    }
    // A master that adds up its clock (t += h) ends its last step some 3e-8 s past a
    // stopTime of 3600 s in 0.01 s steps: that step is taken; one a millisecond past is not.
    let k = instantiate(c"adding");
    unsafe {
        assert_eq!(api::setup_experiment::<Mock>(k.c, 0, 0.0, 0.0, 1, 3600.0), Status::Ok);
        assert_eq!(api::enter_initialization_mode::<Mock>(k.c), Status::Ok);
        assert_eq!(api::exit_initialization_mode::<Mock>(k.c), Status::Ok);
    }
    let mut t = 0.0f64;
    while t < 3600.0 - 0.005 {
        assert_eq!(k.step(t, 0.01), Status::Ok, "at {t}: {}", k.last_error());
        t += 0.01;
    }
    assert!(t > 3600.0 + 1e-9, "the clock drifted past the stop: {t}");
    assert_eq!(k.step(t, 1e-3), Status::Error);
    assert!(k.last_error().contains("past stopTime = 3600 s"), "{}", k.last_error());
    // status queries
    let mut b = 7;
    assert_eq!(
        unsafe { api::get_boolean_status::<Mock>(f.c, FMI2_TERMINATED, &mut b) },
        Status::Ok
    );
    assert_eq!(b, 0);
    let mut st: c_int = 0;
    assert_eq!(
        unsafe { api::get_status::<Mock>(f.c, FMI2_DO_STEP_STATUS, &mut st) },
        Status::Discard
    );
    assert_eq!(
        unsafe { api::get_status::<Mock>(f.c, 42, &mut st) },
        Status::Error
    );
    // unsupported derivative functions
    let mut v = 0.0;
    assert_eq!(
        unsafe { api::get_real_output_derivatives::<Mock>(f.c, &out, 1, &order, &mut v) },
        Status::Error
    );
    assert!(f.last_error().contains("fmi2GetRealOutputDerivatives"));
    assert_eq!(
        unsafe { api::get_directional_derivative::<Mock>(f.c, &out, 1, &vr, 1, &v, &mut v) },
        Status::Error
    );
    // a discarded step leaves the instance in StepFailed; without debug logging
    // (loggingOn = fmi2False) its reason is not sent (FMI 2.0 section 2.1.3)
    f.capture.clear();
    assert_eq!(f.set_real(0, 2e6), Status::Ok);
    assert_eq!(f.step(1.0, 0.5), Status::Discard);
    assert!(f.capture.records().is_empty(), "{:?}", f.capture.records());
    assert_eq!(f.step(1.0, 0.5), Status::Error);
    assert!(f.last_error().contains("state StepFailed"));
    assert_eq!(unsafe { api::terminate::<Mock>(f.c) }, Status::Ok);
    // with the discard category on (all of debug logging, or that category alone) it is
    for cats in [&[][..], &[c"logStatusDiscard".as_ptr()][..]] {
        let g = instantiate(c"inst");
        g.init();
        assert_eq!(unsafe { api::set_debug_logging::<Mock>(g.c, 1, cats.len(), cats.as_ptr()) }, Status::Ok);
        assert_eq!(g.set_real(0, 2e6), Status::Ok);
        assert_eq!(g.step(0.0, 0.5), Status::Discard);
        let r = g.capture.last().unwrap();
        assert_eq!((r.category.as_str(), r.status), ("logStatusDiscard", Status::Discard as i32), "{}", r.message);
        assert!(r.message.contains("fmi2DoStep") && r.message.contains("input too large"), "{}", r.message);
    }
}

#[test]
fn saved_states_round_trip_bit_for_bit() {
    let f = instantiate(c"inst");
    f.init();
    f.set_real(0, 0.3);
    f.step(0.0, 0.1);
    let mut s: fmi2FMUstate = ptr::null_mut();
    unsafe {
        assert_eq!(api::get_fmu_state::<Mock>(f.c, &mut s), Status::Ok);
        let mut size = 0usize;
        assert_eq!(
            api::serialized_fmu_state_size::<Mock>(f.c, s, &mut size),
            Status::Ok
        );
        let mut bytes = vec![0u8; size];
        assert_eq!(
            api::serialize_fmu_state::<Mock>(f.c, s, bytes.as_mut_ptr() as *mut fmi2Byte, size - 1),
            Status::Error
        );
        assert_eq!(
            api::serialize_fmu_state::<Mock>(f.c, s, bytes.as_mut_ptr() as *mut fmi2Byte, size),
            Status::Ok
        );
        f.set_real(0, 0.7);
        f.step(0.1, 0.2);
        let y_first = f.get_real(100).1;
        assert_eq!(api::set_fmu_state::<Mock>(f.c, s), Status::Ok);
        f.set_real(0, 0.7);
        f.step(0.1, 0.2);
        assert_eq!(f.get_real(100).1.to_bits(), y_first.to_bits());
        // through the bytes, in another instance
        let g = instantiate(c"other");
        let mut s2: fmi2FMUstate = ptr::null_mut();
        assert_eq!(
            api::deserialize_fmu_state::<Mock>(
                g.c,
                bytes.as_ptr() as *const fmi2Byte,
                size,
                &mut s2
            ),
            Status::Ok
        );
        assert_eq!(api::set_fmu_state::<Mock>(g.c, s2), Status::Ok);
        g.set_real(0, 0.7);
        assert_eq!(g.step(0.1, 0.2), Status::Ok);
        assert_eq!(g.get_real(100).1.to_bits(), y_first.to_bits());
        // corrupted bytes are refused
        let mut bad = bytes.clone();
        bad[0] = b'X';
        let mut s3: fmi2FMUstate = ptr::null_mut();
        assert_eq!(
            api::deserialize_fmu_state::<Mock>(g.c, bad.as_ptr() as *const fmi2Byte, size, &mut s3),
            Status::Error
        );
        assert!(s3.is_null());
        assert_eq!(
            api::deserialize_fmu_state::<Mock>(g.c, bytes.as_ptr() as *const fmi2Byte, 10, &mut s3),
            Status::Error
        );
        assert!(g.last_error().contains("truncated"));
        // The model's part is checked at deserialisation too, not only when the state is
        // set: one byte more than the model saved is refused here, naming the model's reason.
        let mut padded = bytes.clone();
        padded.push(0);
        assert_eq!(
            api::deserialize_fmu_state::<Mock>(g.c, padded.as_ptr() as *const fmi2Byte, size + 1, &mut s3),
            Status::Error
        );
        assert!(s3.is_null());
        assert!(g.last_error().contains("model state has 38 bytes, expected 37"), "{}", g.last_error());
        // A saved clock before startTime is no time the instance can be at.
        let at = 8 + 4 + Mock::GUID.len() + 1;
        let mut early = bytes.clone();
        early[at..at + 8].copy_from_slice(&(-5.0f64).to_le_bytes());
        assert_eq!(
            api::deserialize_fmu_state::<Mock>(g.c, early.as_ptr() as *const fmi2Byte, size, &mut s3),
            Status::Error
        );
        assert!(g.last_error().contains("the saved time -5 s lies outside the experiment's [0, no stop] s"), "{}", g.last_error());
        // Before the first step the clock is the start time: a state saved in
        // initialisation mode whose clock was moved is refused too.
        let h = instantiate(c"initialising");
        assert_eq!(api::setup_experiment::<Mock>(h.c, 0, 0.0, 2.0, 1, 10.0), Status::Ok);
        assert_eq!(api::enter_initialization_mode::<Mock>(h.c), Status::Ok);
        let mut si: fmi2FMUstate = ptr::null_mut();
        assert_eq!(api::get_fmu_state::<Mock>(h.c, &mut si), Status::Ok);
        let mut isize = 0usize;
        assert_eq!(api::serialized_fmu_state_size::<Mock>(h.c, si, &mut isize), Status::Ok);
        let mut ibytes = vec![0u8; isize];
        assert_eq!(api::serialize_fmu_state::<Mock>(h.c, si, ibytes.as_mut_ptr() as *mut fmi2Byte, isize), Status::Ok);
        assert_eq!(api::free_fmu_state::<Mock>(h.c, &mut si), Status::Ok);
        let mut s4: fmi2FMUstate = ptr::null_mut();
        assert_eq!(api::deserialize_fmu_state::<Mock>(g.c, ibytes.as_ptr() as *const fmi2Byte, isize, &mut s4), Status::Ok, "as saved it restores");
        assert_eq!(api::free_fmu_state::<Mock>(g.c, &mut s4), Status::Ok);
        for moved in [-1e6f64, 3.0] {
            let mut b = ibytes.clone();
            b[at..at + 8].copy_from_slice(&moved.to_le_bytes());
            assert_eq!(api::deserialize_fmu_state::<Mock>(g.c, b.as_ptr() as *const fmi2Byte, isize, &mut s4), Status::Error, "{moved}");
            assert!(s4.is_null());
            assert!(g.last_error().contains(&format!("the saved time {moved} s is not the start time 2 s, as it is in the machine state InitializationMode")), "{}", g.last_error());
        }
        // reuse of an existing state object, then free; freeing NULL is fine
        assert_eq!(api::get_fmu_state::<Mock>(f.c, &mut s), Status::Ok);
        assert_eq!(api::free_fmu_state::<Mock>(f.c, &mut s), Status::Ok);
        assert!(s.is_null());
        assert_eq!(api::free_fmu_state::<Mock>(f.c, &mut s), Status::Ok);
        assert_eq!(api::free_fmu_state::<Mock>(g.c, &mut s2), Status::Ok);
        assert_eq!(
            api::set_fmu_state::<Mock>(f.c, ptr::null_mut()),
            Status::Error
        );
    }
}

#[test]
fn saved_states_belong_to_their_instance_and_are_freed_with_it() {
    use super::instance::live_states;
    let before = live_states::count();
    let f = instantiate(c"inst");
    let g = instantiate(c"other");
    f.init();
    g.init();
    let (mut a, mut b, mut c): (fmi2FMUstate, fmi2FMUstate, fmi2FMUstate) = (ptr::null_mut(), ptr::null_mut(), ptr::null_mut());
    unsafe {
        assert_eq!(api::get_fmu_state::<Mock>(f.c, &mut a), Status::Ok);
        assert_eq!(api::get_fmu_state::<Mock>(f.c, &mut b), Status::Ok);
        assert_eq!(api::get_fmu_state::<Mock>(g.c, &mut c), Status::Ok);
        assert_eq!(live_states::count(), before + 3);
        // Another instance's state is not this one's (a serialised state moves between
        // instances): not set, not overwritten, not freed.
        assert_eq!(api::set_fmu_state::<Mock>(g.c, a), Status::Error);
        assert!(g.last_error().contains("fmi2SetFMUstate: FMUstate is NULL or not a state of this instance"), "{}", g.last_error());
        assert_eq!(api::get_fmu_state::<Mock>(g.c, &mut a), Status::Error);
        assert!(g.last_error().contains("*FMUstate is neither NULL nor a state of this instance"), "{}", g.last_error());
        let mut a_copy = a;
        assert_eq!(api::free_fmu_state::<Mock>(g.c, &mut a_copy), Status::Error);
        assert_eq!(a_copy, a, "a refused free leaves the pointer as it was");
        // A freed state is recognised as gone (its pointer is looked up, not read).
        let stale = b;
        assert_eq!(api::free_fmu_state::<Mock>(f.c, &mut b), Status::Ok);
        assert!(b.is_null());
        assert_eq!(live_states::count(), before + 2);
        assert_eq!(api::set_fmu_state::<Mock>(f.c, stale), Status::Error);
        // Also once a new state has been made: an address would be reused by the allocator
        // and the stale pointer pass for the new state; a handle is never reused.
        let mut d: fmi2FMUstate = ptr::null_mut();
        assert_eq!(api::get_fmu_state::<Mock>(f.c, &mut d), Status::Ok);
        assert_ne!(d, stale);
        assert_eq!(api::set_fmu_state::<Mock>(f.c, stale), Status::Error);
        assert!(f.last_error().contains("FMUstate is NULL or not a state of this instance"), "{}", f.last_error());
        // Made-up handles (below the first one handed out, or far above) are refused
        // without being read.
        for bogus in [1usize, 0xfff, usize::MAX] {
            assert_eq!(api::set_fmu_state::<Mock>(f.c, ptr::without_provenance_mut(bogus)), Status::Error);
        }
        assert_eq!(api::free_fmu_state::<Mock>(f.c, &mut d), Status::Ok);
        // The state left with f is still f's to use.
        assert_eq!(api::set_fmu_state::<Mock>(f.c, a), Status::Ok);
    }
    // Freeing the instances frees the states the importer left, one each.
    drop(f);
    assert_eq!(live_states::count(), before + 1);
    drop(g);
    assert_eq!(live_states::count(), before);
}

#[test]
fn a_fatal_instance_frees_its_states_when_it_is_freed() {
    use super::instance::live_states;
    let before = live_states::count();
    let f = instantiate(c"inst");
    f.set_real(1000, 13.0);
    f.init();
    let mut s: fmi2FMUstate = ptr::null_mut();
    assert_eq!(unsafe { api::get_fmu_state::<Mock>(f.c, &mut s) }, Status::Ok);
    assert_eq!(f.step(0.0, 1.0), Status::Fatal);
    // After a fatal error only fmi2FreeInstance is allowed, so the instance frees it.
    assert_eq!(unsafe { api::free_fmu_state::<Mock>(f.c, &mut s) }, Status::Error);
    assert_eq!(live_states::count(), before + 1);
    drop(f);
    assert_eq!(live_states::count(), before);
}

#[test]
fn a_panic_becomes_fatal_and_does_not_unwind() {
    let f = instantiate(c"inst");
    f.set_real(1000, 13.0);
    f.init();
    assert_eq!(f.step(0.0, 1.0), Status::Fatal);
    let r = f.capture.last().unwrap();
    assert_eq!(r.status, Status::Fatal as i32);
    // The message says where: the mock model's panic in this file.
    assert!(
        r.message.contains(&format!("fmi2DoStep: internal error (panic): unlucky gain (at {}:", file!())),
        "{}",
        r.message
    );
    assert_eq!(f.get_real(100).0, Status::Error);
    assert!(f.last_error().contains("state Fatal"));
    // freeing a fatal instance is allowed (Drop)
}

/// Run by [`a_caught_panic_prints_nothing_to_the_importers_stderr`] in a child process
/// (ignored otherwise): a model panic inside fmi2DoStep, then one outside any FMI function.
#[test]
#[ignore = "run as a child process by a_caught_panic_prints_nothing_to_the_importers_stderr"]
fn panic_child() {
    let f = instantiate(c"inst");
    f.set_real(1000, 13.0);
    f.init();
    assert_eq!(f.step(0.0, 1.0), Status::Fatal);
    drop(f);
    eprintln!("child: the FMI panic was caught");
    // Outside an FMI function the previous hook still reports.
    let _ = std::panic::catch_unwind(|| panic!("a panic of the host's own"));
}

#[test]
fn a_caught_panic_prints_nothing_to_the_importers_stderr() {
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "fmi2::tests::panic_child", "--ignored", "--nocapture", "--test-threads=1"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let (inside, outside) = err.split_once("child: the FMI panic was caught").unwrap_or_else(|| panic!("the child did not get there: {err}"));
    assert!(!inside.contains("panicked") && !inside.contains("unlucky gain"), "stderr during the FMI call: {inside}");
    assert!(outside.contains("a panic of the host's own"), "the previous hook reports other panics: {outside}");
}

#[test]
fn debug_logging_categories() {
    let f = instantiate(c"inst");
    unsafe {
        let cats = [c"logCalls".as_ptr()];
        assert_eq!(
            api::set_debug_logging::<Mock>(f.c, 1, 1, cats.as_ptr()),
            Status::Ok
        );
        f.capture.clear();
        f.set_real(0, 1.0);
        let r = f.capture.last().unwrap();
        assert_eq!(
            (r.category.as_str(), r.message.as_str(), r.instance.as_str()),
            ("logCalls", "fmi2SetReal", "inst")
        );
        let bad = [c"logNothing".as_ptr()];
        assert_eq!(
            api::set_debug_logging::<Mock>(f.c, 1, 1, bad.as_ptr()),
            Status::Error
        );
        assert!(f
            .last_error()
            .contains("unknown log category \"logNothing\""));
        assert_eq!(
            api::set_debug_logging::<Mock>(f.c, 0, 0, ptr::null()),
            Status::Ok
        );
        f.capture.clear();
        f.set_real(0, 1.0);
        assert!(f.capture.records().is_empty());
        // errors are logged whatever the setting, and a % is printed as is
        f.set_real(0, f64::NAN);
        assert_eq!(f.capture.last().unwrap().category, "logStatusError");
        // With loggingOn and a list, only the listed categories: the call trace that all of
        // debug logging had switched on goes off.
        assert_eq!(api::set_debug_logging::<Mock>(f.c, 1, 0, ptr::null()), Status::Ok);
        f.capture.clear();
        f.set_real(0, 1.0);
        assert_eq!(f.capture.last().unwrap().category, "logCalls");
        let discard = [c"logStatusDiscard".as_ptr()];
        assert_eq!(api::set_debug_logging::<Mock>(f.c, 1, 1, discard.as_ptr()), Status::Ok);
        f.capture.clear();
        f.set_real(0, 1.0);
        assert!(f.capture.records().is_empty(), "{:?}", f.capture.records());
        // Errors cannot be switched off.
        let error = [c"logStatusError".as_ptr()];
        assert_eq!(api::set_debug_logging::<Mock>(f.c, 0, 1, error.as_ptr()), Status::Ok);
        f.set_real(0, f64::NAN);
        assert_eq!(f.capture.last().unwrap().category, "logStatusError");
    }
}

#[test]
fn instances_are_independent_across_threads() {
    let handles: Vec<_> = (0..4)
        .map(|k| {
            std::thread::spawn(move || {
                let f = instantiate(c"t");
                f.init();
                f.set_real(0, k as f64);
                let mut t = 0.0;
                for _ in 0..1000 {
                    assert_eq!(f.step(t, 0.01), Status::Ok);
                    t += 0.01;
                }
                f.get_real(100).1
            })
        })
        .collect();
    let ys: Vec<f64> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    for (k, y) in ys.iter().enumerate() {
        assert!(
            (y - 2.0 * k as f64 * 10.0).abs() < 1e-9,
            "instance {k}: {y}"
        );
    }
}
