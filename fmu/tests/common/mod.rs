//! Drive this build's FMU through its exported C functions (the rlib carries the same
//! symbols as the shared library), with the C logger shim collecting the messages.
#![allow(dead_code)]

use std::ffi::{c_void, CString};
use std::ptr;

use hangoff_fmu::descriptors::{Causality, VarType};
use hangoff_fmu::fmi2::types::*;
use hangoff_fmu::fmi2_exports as fmi;
use hangoff_fmu::generated;
use hangoff_fmu_testlogger::{Capture, LOGGER};

pub type Logger =
    unsafe extern "C" fn(*mut c_void, fmi2String, Status, fmi2String, fmi2String, ...);

pub fn callbacks(capture: &Capture) -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        // SAFETY: identical C ABI; fmi2Status is passed as a C int.
        logger: Some(unsafe {
            std::mem::transmute::<hangoff_fmu_testlogger::CLogger, Logger>(LOGGER)
        }),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: capture.env(),
    }
}

/// Value reference of a variable of the generated table, by name.
pub fn vr(name: &str) -> u32 {
    generated::VARIABLES
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .vr
}

/// Index of a damping model by name.
pub fn damping(name: &str) -> i32 {
    generated::DAMPING_MODELS
        .iter()
        .position(|d| *d == name)
        .unwrap_or_else(|| panic!("no damping model {name}")) as i32
}

/// The value references of all Real outputs, in table order (the Integer `slack_segments`
/// and the Boolean `any_slack` follow them).
pub fn output_vrs() -> Vec<u32> {
    generated::VARIABLES
        .iter()
        .filter(|v| v.causality == Causality::Output && v.var_type == VarType::Real)
        .map(|v| v.vr)
        .collect()
}

pub fn output_names() -> Vec<&'static str> {
    generated::VARIABLES
        .iter()
        .filter(|v| v.causality == Causality::Output && v.var_type == VarType::Real)
        .map(|v| v.name)
        .collect()
}

pub fn real_parameter_vrs() -> Vec<u32> {
    generated::VARIABLES
        .iter()
        .filter(|v| v.causality == Causality::Parameter && v.var_type == VarType::Real)
        .map(|v| v.vr)
        .collect()
}

/// One instance.
pub struct Slave {
    pub capture: Box<Capture>,
    pub c: fmi2Component,
    pub t: f64,
}

impl Slave {
    pub fn new(name: &str) -> Slave {
        let capture = Capture::new();
        let cb = callbacks(&capture);
        let name = CString::new(name).unwrap();
        let guid = CString::new(generated::GUID).unwrap();
        let c = unsafe {
            fmi::fmi2Instantiate(
                name.as_ptr(),
                FMI2_CO_SIMULATION,
                guid.as_ptr(),
                ptr::null(),
                &cb,
                0,
                0,
            )
        };
        assert!(
            !c.is_null(),
            "fmi2Instantiate failed: {:?}",
            capture.records()
        );
        Slave { capture, c, t: 0.0 }
    }

    /// Instantiate, set integer parameters, enter and leave initialisation with `inputs`
    /// (vr, value) set at t = 0.
    pub fn started(
        name: &str,
        damping_model: i32,
        integrator: i32,
        inputs: &[(u32, f64)],
    ) -> Slave {
        let s = Slave::new(name);
        assert_eq!(s.set_int(vr("damping_model"), damping_model), Status::Ok);
        assert_eq!(s.set_int(vr("integrator"), integrator), Status::Ok);
        unsafe {
            assert_eq!(
                fmi::fmi2SetupExperiment(s.c, 0, 0.0, 0.0, 0, 0.0),
                Status::Ok
            );
            assert_eq!(fmi::fmi2EnterInitializationMode(s.c), Status::Ok);
        }
        for &(r, v) in inputs {
            assert_eq!(s.set(r, v), Status::Ok);
        }
        assert_eq!(
            unsafe { fmi::fmi2ExitInitializationMode(s.c) },
            Status::Ok,
            "{}",
            s.last()
        );
        s
    }

    pub fn set(&self, r: u32, v: f64) -> Status {
        unsafe { fmi::fmi2SetReal(self.c, &r, 1, &v) }
    }
    pub fn set_many(&self, vrs: &[u32], vals: &[f64]) -> Status {
        assert_eq!(vrs.len(), vals.len());
        unsafe { fmi::fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr()) }
    }
    pub fn set_der(&self, vrs: &[u32], vals: &[f64]) -> Status {
        let order = vec![1; vrs.len()];
        unsafe {
            fmi::fmi2SetRealInputDerivatives(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                order.as_ptr(),
                vals.as_ptr(),
            )
        }
    }
    pub fn set_int(&self, r: u32, v: i32) -> Status {
        unsafe { fmi::fmi2SetInteger(self.c, &r, 1, &v) }
    }
    /// fmi2SetBoolean of one value as the importer passes it (fmi2True = 1, fmi2False = 0).
    pub fn set_bool(&self, r: u32, v: fmi2Boolean) -> Status {
        unsafe { fmi::fmi2SetBoolean(self.c, &r, 1, &v) }
    }
    /// fmi2GetBoolean of one value: the status and the raw fmi2Boolean (-7 if untouched).
    pub fn get_bool(&self, r: u32) -> (Status, fmi2Boolean) {
        let mut v = -7;
        let s = unsafe { fmi::fmi2GetBoolean(self.c, &r, 1, &mut v) };
        (s, v)
    }
    pub fn get(&self, r: u32) -> f64 {
        let mut v = f64::NAN;
        let s = unsafe { fmi::fmi2GetReal(self.c, &r, 1, &mut v) };
        assert_eq!(s, Status::Ok, "fmi2GetReal({r}): {}", self.last());
        v
    }
    pub fn get_many(&self, vrs: &[u32]) -> Vec<f64> {
        let mut v = vec![f64::NAN; vrs.len()];
        let s = unsafe { fmi::fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) };
        assert_eq!(s, Status::Ok, "{}", self.last());
        v
    }
    pub fn step(&mut self, h: f64) -> Status {
        let s = unsafe { fmi::fmi2DoStep(self.c, self.t, h, 1) };
        if s == Status::Ok {
            self.t += h;
        }
        s
    }
    /// The last logged message.
    pub fn last(&self) -> String {
        self.capture.last().map(|r| r.message).unwrap_or_default()
    }
}

impl Drop for Slave {
    fn drop(&mut self) {
        unsafe { fmi::fmi2FreeInstance(self.c) };
    }
}

/// Pitch input `a sin(w t)` with its rate and acceleration: values at t and the slopes
/// that make every input linear over [t, t + h] through the next point's values.
pub fn pitch_chord(a: f64, w: f64, t: f64, h: f64) -> ([f64; 3], [f64; 3]) {
    let at = |t: f64| {
        [
            a * (w * t).sin(),
            a * w * (w * t).cos(),
            -a * w * w * (w * t).sin(),
        ]
    };
    let (v0, v1) = (at(t), at(t + h));
    (
        v0,
        [
            (v1[0] - v0[0]) / h,
            (v1[1] - v0[1]) / h,
            (v1[2] - v0[2]) / h,
        ],
    )
}
