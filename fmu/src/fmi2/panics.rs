//! Panics inside the FMI functions. They are caught ([`catch`]) and reported through the
//! importer's logger as `fmi2Fatal`; they never unwind into the importer.
//!
//! Rust's default panic hook would also print "thread ... panicked at ..." with a backtrace
//! hint to the stderr of the importing application, which is not ours to write to. The hook
//! installed here ([`install_hook`]) keeps quiet while an FMI function runs on the thread,
//! and keeps the panic's location for the logged message instead. Outside the FMI functions
//! (a test harness that links this crate, say) it hands over to the hook that was there.
//! The FMU's shared library has its own copy of std, so its hook sees only its own panics.

use std::cell::{Cell, RefCell};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Once;

thread_local! {
    /// How many FMI functions are running on this thread (0 or 1: they do not nest, but a
    /// count is as cheap as a flag and cannot be left set by a nested one).
    static DEPTH: Cell<u32> = const { Cell::new(0) };
    /// Where the last panic inside an FMI function happened, `file:line`.
    static LOCATION: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// Install the quiet hook (once per process; `fmi2Instantiate` calls it).
pub(crate) fn install_hook() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if DEPTH.with(Cell::get) > 0 {
                let at = info.location().map(|l| format!("{}:{}", l.file(), l.line()));
                LOCATION.with(|c| *c.borrow_mut() = at);
            } else {
                previous(info);
            }
        }));
    });
}

/// Run `f`, and if it panics, return the panic's message and location instead
/// ("message (at file:line)"). Inlined like `catch_unwind` itself: it wraps every FMI
/// call, and called out of line it cost 472 instructions more per communication step of
/// four calls, against 42 inlined (callgrind, docs/performance.md).
#[inline(always)]
pub(crate) fn catch<R>(f: impl FnOnce() -> R) -> Result<R, String> {
    DEPTH.with(|d| d.set(d.get() + 1));
    let result = catch_unwind(AssertUnwindSafe(f));
    DEPTH.with(|d| d.set(d.get() - 1));
    result.map_err(describe)
}

/// The message and location of a caught panic.
#[cold]
fn describe(payload: Box<dyn std::any::Any + Send>) -> String {
    let text = if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic payload".to_string()
    };
    match LOCATION.with(|c| c.borrow_mut().take()) {
        Some(at) => format!("{text} (at {at})"),
        None => text,
    }
}
