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

    /// The closed range `[min, max]` that holds every admissible value (either end `None`
    /// when open), as modelDescription.xml declares it: FMI 2.0's `min` and `max` are
    /// inclusive, so a strict end (a positive mass, a fraction below 1) is declared at the
    /// bound and refused by [`ParameterKind::violation`] there.
    pub fn bounds(self) -> (Option<f64>, Option<f64>) {
        match self {
            ParameterKind::Positive | ParameterKind::NonNegative => (Some(0.0), None),
            ParameterKind::Fraction | ParameterKind::FrictionCoefficient => (Some(0.0), Some(1.0)),
            ParameterKind::WaterLevel { hinge_z } => (None, Some(hinge_z)),
            ParameterKind::BoreDiameter { sheave_diameter } => (Some(0.0), Some(sheave_diameter)),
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

#[cfg(test)]
mod tests {
    use super::ParameterKind::{self, *};

    /// Every value outside the declared range is refused, the ends of the range are refused
    /// exactly where the kind is strict, and a value inside is taken: the declaration never
    /// hides an admissible value nor admits one the FMU refuses short of the strict ends.
    #[test]
    fn the_declared_range_holds_exactly_the_admissible_values() {
        let kinds: [(ParameterKind, f64, [bool; 2]); 6] = [
            // (kind, a value inside, [min admissible, max admissible])
            (Positive, 3.0, [false, true]),
            (NonNegative, 3.0, [true, true]),
            (Fraction, 0.02, [true, false]),
            (FrictionCoefficient, 0.0011, [true, false]),
            (WaterLevel { hinge_z: 6.0 }, -30.0, [true, false]),
            (BoreDiameter { sheave_diameter: 1.2 }, 0.3, [true, false]),
        ];
        for (kind, inside, at_ends) in kinds {
            let (min, max) = kind.bounds();
            assert_eq!(kind.violation(inside), None, "{kind:?} takes {inside}");
            for (end, admissible, outward) in [(min, at_ends[0], -1.0), (max, at_ends[1], 1.0)] {
                let Some(end) = end else {
                    // An open end: arbitrarily far out is admissible.
                    assert_eq!(kind.violation(outward * 1e300), None, "{kind:?}");
                    continue;
                };
                assert_eq!(kind.violation(end).is_none(), admissible, "{kind:?} at its bound {end}");
                let beyond = end + outward * (1e-9 * end.abs()).max(1e-12);
                assert!(kind.violation(beyond).is_some(), "{kind:?} refuses {beyond}, beyond its declared bound {end}");
            }
        }
    }
}
