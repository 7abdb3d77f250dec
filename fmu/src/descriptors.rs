//! Plain descriptions of the model's variables and parameters. The generated model code
//! (`$OUT_DIR/hangoff_model.rs`, written by `build.rs` through the generator) fills these
//! tables; the FMI layer reads them. They carry no behaviour.

/// FMI 2.0 causality of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
}

/// FMI 2.0 variability of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    Fixed,
    /// Integer and Boolean outputs (FMI 2.0 allows no continuous Integer or Boolean).
    Discrete,
    Continuous,
}

/// FMI 2.0 base type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    /// `fmi2Boolean` at the C boundary (fmi2True = 1, fmi2False = 0), `bool` to a model.
    Boolean,
}

/// One entry of the FMU's variable table (the same table renders modelDescription.xml).
#[derive(Debug, Clone, Copy)]
pub struct Variable {
    /// Contract name (model.md), e.g. `pitch`, `load_cell_1`, `K2`.
    pub name: &'static str,
    /// FMI value reference.
    pub vr: u32,
    pub causality: Causality,
    pub variability: Variability,
    pub var_type: VarType,
    /// Start value (inputs and parameters); outputs have none. A Boolean's is 0 (false)
    /// or 1 (true), an Integer's a whole number.
    pub start: Option<f64>,
    /// SI unit as declared in UnitDefinitions ("" for dimensionless or integer selectors).
    pub unit: &'static str,
    pub description: &'static str,
}

/// What values a named parameter of the reeving file may take; checked at
/// `fmi2ExitInitializationMode`.
pub use hangoff_linear::ParameterKind;

/// A named (real) parameter of the reeving file.
#[derive(Debug, Clone, Copy)]
pub struct Parameter {
    pub name: &'static str,
    pub unit: &'static str,
    pub description: &'static str,
    /// Value in the reeving file (after the chosen parameter set).
    pub start: f64,
    pub kind: ParameterKind,
}
