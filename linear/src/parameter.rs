//! What values a named model parameter may take. Shared by the generator (which infers the
//! kind from where a reeving file uses a parameter) and the FMU (which checks values set by
//! an importer at fmi2ExitInitializationMode).

/// The admissible range of a named parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParameterKind {
    /// Strictly positive: stiffness, mass, inertia, gravity.
    Positive,
    /// Zero or positive: viscous damping values, Rayleigh coefficients, rope damping.
    NonNegative,
    /// A fraction of critical damping, in [0, 1).
    Fraction,
    /// A water level [m, ship frame]: finite and strictly below the stinger's hinge, whose
    /// height z this holds ([`crate::buoyancy::water_level_violation`]).
    WaterLevel { hinge_z: f64 },
    /// The sheave bearings' Coulomb friction coefficient [-], in [0, 1) (thesis eq. 7.51;
    /// roller bearings have some 0.001).
    FrictionCoefficient,
    /// The sheave bearings' bore diameter [m]: not negative, and smaller than the rope's
    /// diameter on the smallest sheave, `sheave_diameter` (2 R), which it sits inside.
    BoreDiameter { sheave_diameter: f64 },
}

impl ParameterKind {
    /// Why `value` is not allowed for this kind, or `None` when it is.
    pub fn violation(self, value: f64) -> Option<&'static str> {
        if !value.is_finite() {
            return Some("must be finite");
        }
        match self {
            ParameterKind::Positive if value <= 0.0 => Some("must be positive"),
            ParameterKind::NonNegative if value < 0.0 => Some("must not be negative"),
            ParameterKind::Fraction if !(0.0..1.0).contains(&value) => {
                Some("must be a fraction of critical damping in [0, 1)")
            }
            ParameterKind::WaterLevel { hinge_z } => crate::buoyancy::water_level_violation(value, hinge_z),
            ParameterKind::FrictionCoefficient if value < 0.0 => Some("must not be negative"),
            ParameterKind::FrictionCoefficient if value >= 1.0 => {
                Some("must be below 1: a bearing's Coulomb friction coefficient (the thesis's is 0.0011)")
            }
            ParameterKind::BoreDiameter { .. } if value < 0.0 => Some("must not be negative"),
            ParameterKind::BoreDiameter { sheave_diameter } if value >= sheave_diameter => {
                Some("must be smaller than the sheaves (the rope's diameter on the smallest one): the bearing sits inside it")
            }
            _ => None,
        }
    }

    /// The stricter of two uses of one parameter (a fraction is also non-negative; a value
    /// used as a mass and as a damping value must be positive). A water level, a friction
    /// coefficient and a bore diameter are only ever themselves (reserved names the
    /// generator never lets a file use elsewhere), so they win.
    pub fn merge(self, other: ParameterKind) -> ParameterKind {
        use ParameterKind::*;
        match (self, other) {
            (WaterLevel { hinge_z: a }, WaterLevel { hinge_z: b }) => WaterLevel { hinge_z: a.min(b) },
            (w @ WaterLevel { .. }, _) | (_, w @ WaterLevel { .. }) => w,
            (BoreDiameter { sheave_diameter: a }, BoreDiameter { sheave_diameter: b }) => BoreDiameter { sheave_diameter: a.min(b) },
            (d @ BoreDiameter { .. }, _) | (_, d @ BoreDiameter { .. }) => d,
            (FrictionCoefficient, _) | (_, FrictionCoefficient) => FrictionCoefficient,
            (Fraction, _) | (_, Fraction) => Fraction,
            (Positive, _) | (_, Positive) => Positive,
            _ => NonNegative,
        }
    }
}
