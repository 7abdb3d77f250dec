//! The FMI 2.0 co-simulation layer. It knows nothing of hang-off physics: it owns the
//! instance state machine, the call-sequence checks, the value-reference table, the
//! importer's logger and the saved states, and calls a [`CoSimModel`] for everything else.
//!
//! - [`types`]: the C types of the standard;
//! - [`state`]: the state machine and the states each function may be called in;
//! - [`model`]: the [`CoSimModel`] trait a model implements;
//! - [`api`]: every FMI function as a generic Rust function over the model;
//! - `panics`: panics caught, and kept off the importer's stderr;
//! - [`export_fmi2!`](crate::export_fmi2): the `extern "C"` symbols for one model.
//!
//! Threading: every instance is an independent heap object reached only through its
//! pointer; the layer has no global mutable state (the panic hook, set once, keeps its
//! state per thread; saved-state handles come from an atomic counter), so instances may live on different threads (one thread at a time
//! per instance, as the standard requires).
//!
//! Panics: every exported function catches unwinding panics and turns them into
//! `fmi2Fatal`; this needs `panic = "unwind"`, Cargo's default, which this crate assumes
//! and which no profile of the workspace overrides.

pub mod api;
pub mod export;
pub(crate) mod instance;
pub mod model;
mod panics;
pub mod state;
pub mod types;

#[cfg(test)]
mod tests;

pub use instance::LOG_CATEGORIES;
pub use model::{CoSimModel, Experiment, ModelError};
pub use state::MachineState;
pub use types::Status;
