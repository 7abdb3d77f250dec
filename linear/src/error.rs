//! Errors of the numeric layer.

/// What can go wrong when evaluating a linear model numerically.
#[derive(Debug, thiserror::Error)]
pub enum LinearError {
    /// The mass matrix is not symmetric positive definite (Cholesky failed).
    #[error("the mass matrix is not positive definite")]
    MassNotPositiveDefinite,
    /// The stiffness matrix is singular or indefinite: some DOF is not restrained.
    #[error("the stiffness matrix is singular or not positive definite (is every cable restrained at both ends?)")]
    StiffnessNotPositiveDefinite,
    /// A value is out of its valid range.
    #[error("{name} = {}: {reason}", Shown(*.value))]
    InvalidValue {
        name: String,
        value: f64,
        reason: String,
    },
    /// Dimensions of the parts of a model do not agree.
    #[error("dimension mismatch: {0}")]
    Dimension(String),
    /// A matrix that must be symmetric is not (largest |A_ij - A_ji| relative to max |A_ij|).
    #[error("the {matrix} matrix is not symmetric (relative asymmetry {asymmetry:e})")]
    NotSymmetric {
        matrix: &'static str,
        asymmetry: f64,
    },
    /// The damping matrix does not diagonalise in the undamped modes, so the modal
    /// integrator cannot represent it; `coupling` is max |(Phi^T D Phi)_ij|, i != j,
    /// relative to max |(Phi^T D Phi)_ii|.
    #[error("the damping is not classical (modal coupling {coupling:e} relative); use the direct integrator")]
    NonClassicalDamping { coupling: f64 },
    /// With bearing friction on and slack ropes off, a rope pushes (`rope`: which rope or
    /// segment, and when); its bearings' friction limit, proportional to the radial load
    /// `T_a + T_b`, is negative there, and no stick or slip state holds.
    #[error("{rope} carries {:.3} kN with friction on and slack off: bearing friction, proportional to the radial load, has no limit for a rope that pushes; turn slack on", tension / 1e3)]
    PushingRopeWithFriction {
        rope: String,
        /// Its (negative) tension [N].
        tension: f64,
    },
    /// A step is too long for the method to walk (shorter steps from the same state will
    /// do).
    #[error("the step is too long: {0}")]
    StepTooLong(String),
    /// A numerical routine did not converge or produced non-finite numbers.
    #[error("numerical failure: {0}")]
    Numerical(String),
    /// The chord friction mode ([`crate::hybrid::FrictionMode::Chord`]) cannot be had for
    /// this model or propagator.
    #[error("the chord friction mode: {0}")]
    ChordMode(String),
    /// A state snapshot does not fit this propagator.
    #[error("invalid snapshot: {0}")]
    Snapshot(String),
}

/// A value as an error message shows it: as Rust prints it (the shortest text that reads
/// back to the same number) from 1e-5 to 1e15, in exponent form outside that range, so that
/// a mistyped `1e300` is echoed as `1e300`, not as 301 digits.
#[derive(Debug, Clone, Copy)]
pub struct Shown(pub f64);

impl std::fmt::Display for Shown {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let a = self.0.abs();
        if a == 0.0 || !a.is_finite() || (1e-5..1e15).contains(&a) {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:e}", self.0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_far_from_one_are_shown_in_exponent_form() {
        let shown = |v: f64| Shown(v).to_string();
        assert_eq!((shown(1e300), shown(-2.5e-300), shown(1e15), shown(9e-6)), ("1e300".into(), "-2.5e-300".into(), "1e15".into(), "9e-6".into()));
        assert_eq!((shown(0.5), shown(100.0), shown(-0.0), shown(123456.75), shown(1e-5)), ("0.5".into(), "100".into(), "-0".into(), "123456.75".into(), "0.00001".into()));
        assert_eq!((shown(f64::NAN), shown(f64::NEG_INFINITY)), ("NaN".into(), "-inf".into()));
        let e = LinearError::InvalidValue { name: "dt".into(), value: 1e300, reason: "too long".into() };
        assert_eq!(e.to_string(), "dt = 1e300: too long");
    }
}
