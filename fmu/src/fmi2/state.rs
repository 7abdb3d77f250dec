//! The instance state machine of FMI 2.0 for co-simulation (standard section 4.2.4) and
//! the states in which each function may be called.
//!
//! The masks follow the standard's call-sequence table (they are the co-simulation subset
//! of the masks in modelica/Reference-FMUs). Two deliberate extensions:
//! - `fmi2FreeInstance` is also accepted in [`MachineState::Fatal`], so that an importer can
//!   release the memory of an instance whose call panicked (the panic was caught; the
//!   memory is intact).
//! - `fmi2SetDebugLogging` and `fmi2GetTypesPlatform`/`fmi2GetVersion` are accepted in
//!   every state but `Fatal`.

use std::fmt;

/// The state of one instance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum MachineState {
    /// After `fmi2Instantiate` or `fmi2Reset`.
    Instantiated = 1,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    InitializationMode = 2,
    /// Ready for `fmi2DoStep`.
    StepComplete = 3,
    /// Never entered: this FMU steps synchronously (kept for the masks' completeness).
    StepInProgress = 4,
    /// `fmi2DoStep` returned `fmi2Discard`.
    StepFailed = 5,
    /// Never entered: `fmi2CancelStep` only applies to asynchronous steps.
    StepCanceled = 6,
    /// After `fmi2Terminate`.
    Terminated = 7,
    /// A function returned `fmi2Error` for a reason that leaves the model unusable.
    Error = 8,
    /// A function panicked; only `fmi2FreeInstance` is accepted.
    Fatal = 9,
}

impl MachineState {
    /// The bit of this state in a [`Mask`].
    #[inline]
    pub const fn bit(self) -> u16 {
        1 << (self as u8)
    }

    /// Inverse of `self as u8`, for restoring saved states.
    pub fn from_u8(v: u8) -> Option<Self> {
        use MachineState::*;
        Some(match v {
            1 => Instantiated,
            2 => InitializationMode,
            3 => StepComplete,
            4 => StepInProgress,
            5 => StepFailed,
            6 => StepCanceled,
            7 => Terminated,
            8 => Error,
            9 => Fatal,
            _ => return None,
        })
    }

    const ALL: [MachineState; 9] = [
        MachineState::Instantiated,
        MachineState::InitializationMode,
        MachineState::StepComplete,
        MachineState::StepInProgress,
        MachineState::StepFailed,
        MachineState::StepCanceled,
        MachineState::Terminated,
        MachineState::Error,
        MachineState::Fatal,
    ];
}

impl fmt::Display for MachineState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self, f)
    }
}

/// A set of states.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Mask(pub u16);

impl Mask {
    #[inline]
    pub fn contains(self, s: MachineState) -> bool {
        self.0 & s.bit() != 0
    }

    /// The states of the mask, for messages.
    pub fn describe(self) -> String {
        let names: Vec<String> = MachineState::ALL
            .iter()
            .filter(|s| self.contains(**s))
            .map(|s| s.to_string())
            .collect();
        if names.is_empty() {
            "no state of this FMU".to_string()
        } else {
            names.join(", ")
        }
    }
}

const fn m(states: &[MachineState]) -> Mask {
    let mut bits = 0u16;
    let mut i = 0;
    while i < states.len() {
        bits |= states[i].bit();
        i += 1;
    }
    Mask(bits)
}

use MachineState::*;

pub const ANY_BUT_FATAL: Mask = m(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepInProgress,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
]);
pub const SET_DEBUG_LOGGING: Mask = ANY_BUT_FATAL;
pub const FREE_INSTANCE: Mask = m(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    Fatal,
]);
pub const SETUP_EXPERIMENT: Mask = m(&[Instantiated]);
pub const ENTER_INITIALIZATION_MODE: Mask = m(&[Instantiated]);
pub const EXIT_INITIALIZATION_MODE: Mask = m(&[InitializationMode]);
pub const TERMINATE: Mask = m(&[StepComplete, StepFailed]);
pub const RESET: Mask = m(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
]);
pub const GET_VALUES: Mask = m(&[
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
]);
pub const SET_REAL: Mask = m(&[Instantiated, InitializationMode, StepComplete]);
pub const SET_INTEGER: Mask = m(&[Instantiated, InitializationMode, StepComplete]);
pub const SET_BOOLEAN: Mask = SET_INTEGER;
pub const SET_STRING: Mask = SET_INTEGER;
pub const FMU_STATE: Mask = RESET;
pub const GET_DIRECTIONAL_DERIVATIVE: Mask = GET_VALUES;
pub const SET_REAL_INPUT_DERIVATIVES: Mask = m(&[Instantiated, InitializationMode, StepComplete]);
pub const GET_REAL_OUTPUT_DERIVATIVES: Mask =
    m(&[StepComplete, StepFailed, StepCanceled, Terminated, Error]);
pub const DO_STEP: Mask = m(&[StepComplete]);
pub const CANCEL_STEP: Mask = m(&[StepInProgress]);
pub const GET_STATUS: Mask = m(&[StepComplete, StepInProgress, StepFailed, Terminated]);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn masks_match_the_standard_table() {
        assert!(DO_STEP.contains(StepComplete));
        assert!(!DO_STEP.contains(InitializationMode));
        assert!(SET_REAL.contains(Instantiated) && !SET_REAL.contains(Terminated));
        assert!(!GET_VALUES.contains(Instantiated));
        assert!(FREE_INSTANCE.contains(Fatal) && !RESET.contains(Fatal));
        assert_eq!(CANCEL_STEP.describe(), "StepInProgress");
        for s in MachineState::ALL {
            assert_eq!(MachineState::from_u8(s as u8), Some(s));
        }
    }
}
