//! The hang-off FMU: an FMI 2.0 co-simulation slave whose inputs are the ship's motions and
//! whose outputs are the stinger hang-off cable forces, for the vessel whose reeving file
//! `build.rs` compiled in (`HANGOFF_REEVING`, default `vessels/audacia.toml`, and
//! `HANGOFF_SET`).
//!
//! - [`fmi2`]: the FMI 2.0 layer, independent of the physics;
//! - [`hangoff`]: the model behind it, driven by `hangoff_linear`'s exact propagator;
//! - [`descriptors`]: the variable and parameter tables the generated code fills;
//! - [`generated`]: the code the generator wrote for this vessel;
//! - [`Vessel`] / [`Fmu`]: this build's vessel and the model type the C symbols export.
//!
//! The crate is a `cdylib` (the FMU's binary) and an `rlib` (so Rust tests can call the
//! exported functions directly). It must be built with `panic = "unwind"` (Cargo's
//! default): every exported function catches panics and reports `fmi2Fatal`.

// Every exported function turns a panic into fmi2Fatal with catch_unwind, which only works
// when panics unwind.
#[cfg(panic = "abort")]
compile_error!("hangoff-fmu must be built with panic = \"unwind\" (Cargo's default): its FMI functions catch panics and report fmi2Fatal");

mod bytes;
pub mod descriptors;
pub mod fmi2;
pub mod hangoff;

// `pub mod generated { .. }`: the generated model of this build's vessel, wrapped by build.rs.
include!(concat!(env!("OUT_DIR"), "/generated_module.rs"));

/// The modelDescription.xml the generator wrote along with [`generated`] (identical to the
/// one packaged into the .fmu).
pub const MODEL_DESCRIPTION: &str = include_str!(concat!(env!("OUT_DIR"), "/modelDescription.xml"));

/// This build's vessel.
pub struct Vessel;

impl hangoff::VesselSpec for Vessel {
    const SPEC: hangoff::Spec = hangoff::Spec {
        model_identifier: generated::MODEL_IDENTIFIER,
        guid: generated::GUID,
        model_name: generated::MODEL_NAME,
        dof_names: generated::DOF_NAMES,
        parameters: generated::PARAMETERS,
        damping_models: generated::DAMPING_MODELS,
        default_damping_model: generated::DEFAULT_DAMPING_MODEL,
        output_names: generated::OUTPUT_NAMES,
        variables: generated::VARIABLES,
        linear_model: generated::linear_model,
    };
}

/// The model the exported FMI functions drive.
pub type Fmu = hangoff::HangoffModel<Vessel>;

export_fmi2!(crate::Fmu);
