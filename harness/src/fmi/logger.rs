//! The receiving end of the FMU's logger callback.
//!
//! The C shim (csrc/fmi_logger.c) formats each message and calls [`forward`] with the
//! componentEnvironment pointer, which points at the instance's [`Environment`]. The message
//! is kept on the instance so that an error from the FMU carries what it said, and goes to
//! the `log` crate (target `hangoff::fmu`): at once for information and warnings, and for
//! an error-status message only when the call it came with did not fail
//! ([`Environment::log_errors`]). When the call fails, the error quotes it, and a log line
//! before it would say it twice.

use std::collections::HashMap;
use std::ffi::{c_char, c_int, c_void};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr::NonNull;
use std::sync::Mutex;

use super::binary::{read_c_string, CallbackFunctions, LoggerFn, RawStatus};
use super::error::{LogMessage, Status};
use super::model_description::{BaseType, ModelDescription};

extern "C" {
    /// Defined in csrc/fmi_logger.c.
    fn hangoff_fmi_logger(env: *mut c_void, instance_name: *const c_char, status: c_int, category: *const c_char, format: *const c_char, ...);
    // The FMU's memory callbacks: the C library's, as FMI 2.0 intends.
    fn calloc(count: usize, size: usize) -> *mut c_void;
    fn free(ptr: *mut c_void);
}

/// Most messages kept from one fmi2 call; the rest are only counted (they still reach `log`).
const MAX_KEPT: usize = 200;

type ForwardFn = unsafe extern "C" fn(*mut c_void, *const c_char, RawStatus, *const c_char, *const c_char);

/// What componentEnvironment points at. `#[repr(C)]` with `forward` first, because the C
/// shim reads that field; the rest is Rust-only.
#[repr(C)]
pub(crate) struct Environment {
    forward: ForwardFn,
    /// Handed to fmi2Instantiate by pointer; lives here so it outlives the instance.
    pub callbacks: CallbackFunctions,
    instance: String,
    /// `#r12#`-style references in messages, by (type letter, value reference).
    names: HashMap<(char, u32), String>,
    kept: Mutex<Kept>,
}

#[derive(Default)]
struct Kept {
    messages: Vec<LogMessage>,
    dropped: usize,
}

/// Owns a heap [`Environment`] through a raw pointer. The FMU holds the same address, and
/// all access on both sides is shared (`&Environment`, interior mutability), so the address
/// can be handed out without any unique borrow being alive.
pub(crate) struct EnvironmentBox(NonNull<Environment>);

impl EnvironmentBox {
    pub fn new(instance: &str, model: &ModelDescription) -> EnvironmentBox {
        let names = model
            .model_variables
            .iter()
            .map(|v| {
                let letter = match v.base_type() {
                    BaseType::Real => 'r',
                    BaseType::Integer => 'i',
                    BaseType::Boolean => 'b',
                    BaseType::String => 's',
                };
                ((letter, v.value_reference), v.name.clone())
            })
            .collect();
        let environment = Box::new(Environment {
            forward,
            callbacks: CallbackFunctions {
                logger: Some(hangoff_fmi_logger as LoggerFn),
                allocate_memory: Some(calloc),
                free_memory: Some(free),
                step_finished: None,
                component_environment: std::ptr::null_mut(),
            },
            instance: instance.to_string(),
            names,
            kept: Mutex::new(Kept::default()),
        });
        let pointer = NonNull::from(Box::leak(environment));
        // SAFETY: freshly leaked, nobody else knows the address yet.
        unsafe { (*pointer.as_ptr()).callbacks.component_environment = pointer.as_ptr().cast() };
        EnvironmentBox(pointer)
    }

    pub fn get(&self) -> &Environment {
        // SAFETY: the pointer stays valid until `drop`, and is only ever read through.
        unsafe { self.0.as_ref() }
    }

    pub fn callbacks(&self) -> *const CallbackFunctions {
        &self.get().callbacks
    }
}

impl Drop for EnvironmentBox {
    fn drop(&mut self) {
        // SAFETY: created by Box::leak in `new`; the instance owning this has freed (or
        // deliberately abandoned) the FMU component before dropping it, see Instance::drop.
        drop(unsafe { Box::from_raw(self.0.as_ptr()) });
    }
}

impl Environment {
    /// Forgets what earlier calls logged; called before each fmi2 call.
    pub fn clear(&self) {
        let mut kept = self.kept.lock().unwrap_or_else(|e| e.into_inner());
        kept.messages.clear();
        kept.dropped = 0;
    }

    /// What the FMU logged since the last `clear`.
    pub fn messages(&self) -> Vec<LogMessage> {
        let kept = self.kept.lock().unwrap_or_else(|e| e.into_inner());
        let mut messages = kept.messages.clone();
        if kept.dropped > 0 {
            messages.push(LogMessage {
                instance: self.instance.clone(),
                status: Status::Ok,
                category: String::new(),
                message: format!("({} more messages not kept)", kept.dropped),
            });
        }
        messages
    }

    fn record(&self, message: LogMessage) {
        let mut kept = self.kept.lock().unwrap_or_else(|e| e.into_inner());
        let fits = kept.messages.len() < MAX_KEPT;
        // An error kept for the call's own error waits (`log_errors`); one past the cap
        // cannot travel with it, so it is logged now.
        if !is_error(message.status) || !fits {
            log_message(&message);
        }
        if fits {
            kept.messages.push(message);
        } else {
            kept.dropped += 1;
        }
    }

    /// Log the error-status messages kept since the last `clear`: for a call that did not
    /// fail (its error would have quoted them), and for the calls made while dropping.
    pub fn log_errors(&self) {
        let kept = self.kept.lock().unwrap_or_else(|e| e.into_inner());
        kept.messages.iter().filter(|m| is_error(m.status)).for_each(log_message);
    }

    /// Replaces FMI 2.0 variable references (`#r12#`, `#i3#`, `#b0#`, `#s1#`) by names and
    /// `##` by `#`; anything else is left as the FMU wrote it.
    fn expand_references(&self, text: &str) -> String {
        let mut out = String::with_capacity(text.len());
        let mut rest = text;
        while let Some(start) = rest.find('#') {
            out.push_str(&rest[..start]);
            let after = &rest[start + 1..];
            if let Some(tail) = after.strip_prefix('#') {
                out.push('#');
                rest = tail;
                continue;
            }
            let replaced = after.find('#').and_then(|end| {
                let reference = &after[..end];
                let mut chars = reference.chars();
                let letter = chars.next()?;
                let vr: u32 = chars.as_str().parse().ok()?;
                self.names.get(&(letter, vr)).map(|name| (name, end))
            });
            match replaced {
                Some((name, end)) => {
                    out.push_str(name);
                    rest = &after[end + 1..];
                }
                None => {
                    out.push('#');
                    rest = after;
                }
            }
        }
        out.push_str(rest);
        out
    }
}

/// Called by the C shim with the formatted message.
///
/// # Safety
/// `env` is the componentEnvironment given to fmi2Instantiate (an `Environment` that is
/// alive); the string pointers are NULL or NUL-terminated.
unsafe extern "C" fn forward(env: *mut c_void, instance: *const c_char, status: RawStatus, category: *const c_char, message: *const c_char) {
    // A panic must not unwind into the FMU's C frames.
    let _ = catch_unwind(AssertUnwindSafe(|| {
        let Some(env) = NonNull::new(env.cast::<Environment>()) else {
            return;
        };
        // SAFETY: see the function's contract.
        let env = unsafe { env.as_ref() };
        // SAFETY: see the function's contract.
        let (instance, category, text) = unsafe { (read_c_string(instance), read_c_string(category), read_c_string(message)) };
        env.record(LogMessage {
            instance: instance.unwrap_or_else(|| env.instance.clone()),
            status: Status::from_raw(status),
            category: category.unwrap_or_default(),
            message: env.expand_references(&text.unwrap_or_default()),
        });
    }));
}

fn is_error(status: Status) -> bool {
    matches!(status, Status::Error | Status::Fatal | Status::Unknown(_))
}

fn log_message(message: &LogMessage) {
    let level = match message.status {
        Status::Ok | Status::Pending => log::Level::Info,
        Status::Warning | Status::Discard => log::Level::Warn,
        Status::Error | Status::Fatal | Status::Unknown(_) => log::Level::Error,
    };
    log::log!(target: "hangoff::fmu", level, "{} {} {}", message.instance, message.status, message);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn environment() -> EnvironmentBox {
        let md = ModelDescription::parse(
            r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g"><CoSimulation modelIdentifier="m"/>
            <ModelVariables><ScalarVariable name="mass" valueReference="12" causality="parameter"><Real start="1"/></ScalarVariable></ModelVariables>
            <ModelStructure/></fmiModelDescription>"#,
            "t",
        )
        .unwrap();
        EnvironmentBox::new("inst", &md)
    }

    #[test]
    fn references_are_expanded() {
        let env = environment();
        let env = env.get();
        assert_eq!(env.expand_references("#r12# = 3 ## #r99# #x"), "mass = 3 # #r99# #x");
    }

    #[test]
    fn variadic_shim_formats_and_forwards() {
        let env = environment();
        let pointer = env.get().callbacks.component_environment;
        // SAFETY: the shim is called as an FMU would, with a valid environment and format.
        unsafe { hangoff_fmi_logger(pointer, c"inst".as_ptr(), 3, c"cat".as_ptr(), c"%s is %d (#r12#)".as_ptr(), c"x".as_ptr(), 42 as c_int) };
        let long = "y".repeat(2000);
        let long_c = std::ffi::CString::new(long.clone()).unwrap();
        // SAFETY: as above.
        unsafe { hangoff_fmi_logger(pointer, std::ptr::null(), 0, std::ptr::null(), c"%s".as_ptr(), long_c.as_ptr()) };
        let messages = env.get().messages();
        assert_eq!(messages[0].message, "x is 42 (mass)");
        assert_eq!(messages[0].status, Status::Error);
        assert_eq!(messages[0].category, "cat");
        assert_eq!(messages[1].message, long);
        assert_eq!(messages[1].instance, "inst");
    }

    /// The lines that reach the `log` crate from target `hangoff::fmu`, by this test's
    /// instance name (tests run in parallel threads of one process, and a logger is global).
    struct Capture(Mutex<Vec<(log::Level, String)>>);

    impl log::Log for Capture {
        fn enabled(&self, _: &log::Metadata<'_>) -> bool {
            true
        }
        fn log(&self, record: &log::Record<'_>) {
            if record.target() == "hangoff::fmu" {
                self.0.lock().unwrap().push((record.level(), record.args().to_string()));
            }
        }
        fn flush(&self) {}
    }

    static CAPTURE: Capture = Capture(Mutex::new(Vec::new()));

    /// An error-status message waits for the call's outcome: not logged when recorded (a
    /// failed call's error quotes it), logged by `log_errors` (the call did not fail); a
    /// warning is logged at once.
    #[test]
    fn error_lines_wait_for_the_calls_outcome_and_warnings_do_not() {
        let _ = log::set_logger(&CAPTURE);
        log::set_max_level(log::LevelFilter::Trace);
        let env = environment();
        let env = env.get();
        let mine = |tag: &str| CAPTURE.0.lock().unwrap().iter().filter(|(_, l)| l.contains(tag)).cloned().collect::<Vec<_>>();
        let message = |status, text: &str| LogMessage { instance: "capture-test".into(), status, category: "logError".into(), message: text.into() };
        env.record(message(Status::Error, "tag-e1 went wrong"));
        env.record(message(Status::Warning, "tag-w1 take care"));
        assert!(mine("tag-e1").is_empty(), "an error line waits");
        assert_eq!(mine("tag-w1").len(), 1, "a warning is logged at once");
        assert_eq!(env.messages().len(), 2, "both are kept for the call's error");
        env.log_errors();
        let logged = mine("tag-e1");
        assert_eq!(logged.len(), 1, "{logged:?}");
        assert_eq!(logged[0].0, log::Level::Error);
        assert!(logged[0].1.contains("capture-test fmi2Error [logError] tag-e1 went wrong"), "{logged:?}");
        assert_eq!(mine("tag-w1").len(), 1, "the warning is not logged again");
    }
}
