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
    #[error("{name} = {value}: {reason}")]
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
    /// A numerical routine did not converge or produced non-finite numbers.
    #[error("numerical failure: {0}")]
    Numerical(String),
    /// A state snapshot does not fit this propagator.
    #[error("invalid snapshot: {0}")]
    Snapshot(String),
}
