//! Static equilibrium under gravity and a constant ship offset (thesis eq. 7.66).

use nalgebra::{Cholesky, DMatrix, DVector, Dyn};

use crate::{LinearError, LinearModel, INPUT_NAMES};

/// The static deflection q [rad] solving `K q = f_g + B u0` for constant inputs `u0`
/// (nine values in [`INPUT_NAMES`] order; velocities and accelerations of a truly static
/// ship are zero, but they are applied as given). With `u0 = 0` this is the equilibrium
/// under gravity alone, the start of every time-domain run.
///
/// Errors: [`LinearError::StiffnessNotPositiveDefinite`] when the Cholesky factorisation
/// of K fails; [`LinearError::Dimension`] / [`LinearError::InvalidValue`] for a malformed
/// model or input.
pub fn static_equilibrium(
    model: &LinearModel,
    u0: &DVector<f64>,
) -> Result<DVector<f64>, LinearError> {
    model.check_dimensions()?;
    if u0.len() != INPUT_NAMES.len() {
        return Err(LinearError::Dimension(format!(
            "u0 has {} entries, expected {}",
            u0.len(),
            INPUT_NAMES.len()
        )));
    }
    crate::finite("u0", u0.as_slice())?;
    let chol = stiffness_cholesky(&model.stiffness)?;
    let rhs = &model.gravity_force + &model.input_matrix * u0;
    Ok(chol.solve(&rhs))
}

/// A Cholesky pivot `L_ii^2` at or below this fraction of `K_ii` means K is singular to
/// rounding (an unrestrained DOF): rounding lets a singular K factorise with a pivot near
/// 1e-16 of its diagonal, which would give an "equilibrium" of 1e16 times the load.
pub const SINGULAR_PIVOT_RATIO: f64 = 1e-12;

/// Cholesky factor of the symmetric part of K, refusing a K that is indefinite or singular
/// to rounding ([`LinearError::StiffnessNotPositiveDefinite`]).
pub(crate) fn stiffness_cholesky(
    stiffness: &DMatrix<f64>,
) -> Result<Cholesky<f64, Dyn>, LinearError> {
    let k = crate::modes::symmetric_part(stiffness);
    let chol = k
        .clone()
        .cholesky()
        .ok_or(LinearError::StiffnessNotPositiveDefinite)?;
    let l = chol.l_dirty();
    for i in 0..k.nrows() {
        if l[(i, i)] * l[(i, i)] <= SINGULAR_PIVOT_RATIO * k[(i, i)] {
            return Err(LinearError::StiffnessNotPositiveDefinite);
        }
    }
    Ok(chol)
}

/// The largest static stinger rotation from the reference geometry at which the
/// linearised model is trusted [rad] (20 degrees; Audacia's is 2.6 degrees).
pub const MAX_STATIC_ROTATION_RAD: f64 = 0.35;

/// Why a static equilibrium is not one the linearised model describes: the parameters (or
/// the reeving file's points) are wrong, and every result from them would be meaningless.
#[derive(Debug, Clone, PartialEq)]
pub enum UnfitEquilibrium {
    /// A value of q is not finite: the parameters' numbers overflow.
    NotFinite,
    /// The segment `segment` (its output row's name) would carry `tension` < 0 [N]: push,
    /// which a rope cannot. The one with the most negative tension is named.
    SegmentPushes { segment: String, tension: f64 },
    /// The stinger rotation `phi` [rad] is beyond [`MAX_STATIC_ROTATION_RAD`].
    FarFromReference { phi: f64 },
}

impl std::fmt::Display for UnfitEquilibrium {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            UnfitEquilibrium::NotFinite => write!(f, "the static equilibrium is not finite (the parameters' numbers overflow)"),
            UnfitEquilibrium::SegmentPushes { segment, tension } => write!(
                f,
                "at the static equilibrium a rope segment would push with {:.2} kN ({segment} < 0), which a rope cannot",
                tension / 1e3
            ),
            UnfitEquilibrium::FarFromReference { phi } => write!(
                f,
                "the static rotation phi = {phi:.4} rad ({:.1} deg) is far outside the few degrees about the reference geometry in which the linearised model holds",
                phi.to_degrees()
            ),
        }
    }
}

impl UnfitEquilibrium {
    /// What to check in `model` (its reeving file or the parameters set) against this
    /// problem: for a rope that pushes, the points, and when part of the stinger is under
    /// water first the buoyancy that lifts it off its cables (the water level, density and
    /// displaced volumes); for a rotation far off or numbers that overflow, the masses,
    /// stiffnesses, g and the points. The FMU adds the inputs it started from.
    pub fn remedy(&self, model: &crate::LinearModel) -> String {
        let in_water = model.water_density > 0.0
            && model.buoyancy.iter().any(|part| crate::buoyancy::submerged(part, model.water_level).is_some());
        match self {
            UnfitEquilibrium::SegmentPushes { .. } if in_water => format!(
                "the cables must hold the stinger up, and with water_level = {} m and water_density = {} kg/m3 its buoyancy lifts it off them (check the displaced volumes, the water level and the density, then the points)",
                crate::Shown(model.water_level),
                crate::Shown(model.water_density)
            ),
            UnfitEquilibrium::SegmentPushes { .. } => "check the points (the cables must hold the stinger up)".into(),
            UnfitEquilibrium::FarFromReference { .. } | UnfitEquilibrium::NotFinite => "check the masses, the stiffnesses, g and the points".into(),
        }
    }
}

/// Check that the static equilibrium `q` [rad] for the inputs `u0` is one the linearised
/// model describes: finite, every segment in tension (a segment unloaded at rest comes out
/// zero to rounding, of either sign, so a push below 1e-9 of the largest tension passes),
/// and the stinger within [`MAX_STATIC_ROTATION_RAD`] of the reference geometry.
pub fn check_equilibrium(
    model: &LinearModel,
    q: &DVector<f64>,
    u0: &DVector<f64>,
) -> Result<(), UnfitEquilibrium> {
    if q.iter().any(|v| !v.is_finite()) {
        return Err(UnfitEquilibrium::NotFinite);
    }
    let qd = DVector::zeros(q.len());
    let tensions: Vec<f64> = model.segments.iter().map(|s| s.eval(q, &qd, u0)).collect();
    if tensions.iter().any(|t| !t.is_finite()) {
        return Err(UnfitEquilibrium::NotFinite);
    }
    let largest = tensions.iter().copied().fold(0.0, f64::max);
    if let Some((j, &t)) = tensions.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1)) {
        if t < -1e-9 * largest.max(1.0) {
            return Err(UnfitEquilibrium::SegmentPushes { segment: model.segments[j].name.clone(), tension: t });
        }
    }
    if q.len() > 0 && !(q[0].abs() <= MAX_STATIC_ROTATION_RAD) {
        return Err(UnfitEquilibrium::FarFromReference { phi: q[0] });
    }
    Ok(())
}
