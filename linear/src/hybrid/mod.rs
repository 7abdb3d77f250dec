//! Slack ropes and Coulomb bearing friction: the hang-off model as a piecewise-linear
//! (hybrid) system, integrated exactly between switching instants that are located to a
//! time tolerance (issue 7; model.md, "What the linear model leaves out").
//!
//! # The switching elements
//! - **Slack** (option `slack`): segment j carries `T_j = a_j.q + b_j.qd + c_j.u` (its
//!   [`crate::OutputRow`], `a_j = k_j g_j` with `g_j` the elongation per unit q) while its
//!   elastic elongation `e_j = a_j.q + c_j^el.u` (the row without its rope-damping terms)
//!   is positive, and nothing while it is negative: a rope cannot push. A slack segment's
//!   terms `g_j T_j` leave M qdd + D qd + K q = f + B u entirely.
//! - **Bearing friction** (option `friction`, thesis eq. 7.51-7.53): a sheave whose bearing
//!   slips in direction `sigma = sign(alpha')` feels the moment `-sigma kappa N`, with the
//!   radial load `N = T_a + T_b` of the segments on either side (taut ones only) and
//!   `kappa = fr d_bore/2 sin(wrap/2)` [m]. A sheave at rest *sticks*: its DOF is removed
//!   (`alpha` frozen, `alpha' = 0`) and the bearing supplies the moment `lambda` the rest of
//!   the system needs to keep it there, as long as `|lambda| <= kappa N` (one coefficient
//!   for sticking and sliding, as the thesis's model has). No sign function, so nothing
//!   chatters: the sheave stays at rest exactly while the rope's moment is below the limit.
//!
//! Between switches each combination of states (a [`pattern`]) is a linear system
//! `x' = A x + E w(t)` in the free DOFs, with `w = [u; 1; alpha_stuck]` linear in time over
//! a communication step; it is solved exactly in its eigenvector basis ([`modal`]). Every
//! switching condition is an affine function of (x, w) that must stay positive (a *guard*).
//! [`search`] finds the first guard to turn negative with rigorous per-mode bounds on how
//! far each guard can move over a sub-interval, bisecting only where a bound cannot rule a
//! switch out, and locates the switch by bracketing to `time_tolerance`. So results do not
//! depend on the communication step beyond that tolerance, and a switch (or a snap-load
//! peak, tracked the same way) between communication points is not missed unless it
//! comes and goes within 64 tolerances of another switch.
//!
//! A stinger with every rope slack falls freely (its DOF keeps only the gravity pendulum
//! stiffness and the damping) until the ropes take load again; no special case is needed.
//! The one thing the method cannot do is a DOF with neither stiffness nor damping (a
//! defective state matrix); it reports that instead of producing NaN.

pub mod modal;
mod pattern;
mod propagator;
mod search;

use nalgebra::{DMatrix, DVector};

pub use pattern::{Bearing, Pattern};
pub use propagator::HybridPropagator;

use crate::{LinearError, LinearModel, OutputRow, INPUT_NAMES};

/// One rope segment as the switching model sees it.
#[derive(Debug, Clone)]
pub struct RopeSegment {
    /// Its tension row [N] (elastic and rope-damping parts), as in `LinearModel::segments`.
    pub tension: OutputRow,
    /// Axial stiffness k_j [N/m] (positive).
    pub stiffness: f64,
}

/// The bearing of one sheave.
#[derive(Debug, Clone, PartialEq)]
pub struct BearingFriction {
    /// Index into q of the sheave's rotation alpha.
    pub dof: usize,
    /// Indices into the segments of the rope segments on either side.
    pub segments: [usize; 2],
    /// Friction moment per newton of radial tension sum, `fr d_bore/2 sin(wrap/2)` [m].
    pub moment_per_tension: f64,
}

impl BearingFriction {
    /// Whether it has a friction moment at all: one the rope runs straight past (a wrap
    /// below [`STRAIGHT_WRAP`]) or a coefficient or bore of zero has none, and turns freely.
    pub fn has_friction(&self) -> bool {
        self.moment_per_tension > 0.0
    }

    /// Its state at rest with friction on: stuck, unless it has no friction moment
    /// ([`Self::has_friction`]); then slipping, its direction immaterial.
    pub fn at_rest(&self) -> Bearing {
        if self.has_friction() {
            Bearing::Stuck
        } else {
            Bearing::Slipping(1)
        }
    }
}

/// What is switched on and how precisely switches are located.
#[derive(Debug, Clone, PartialEq)]
pub struct HybridOptions {
    /// Ropes go slack instead of pushing.
    pub slack: bool,
    /// Coulomb bearing friction with sticking.
    pub friction: bool,
    /// Switching instants are located to within this [s] (from [`MIN_TIME_TOLERANCE`] to
    /// [`MAX_TIME_TOLERANCE`]).
    pub time_tolerance: f64,
    /// The largest tension between communication points is found to within this [N].
    pub peak_tolerance: f64,
    /// A step with more switches than this is refused: as chattering (Zeno behaviour) if
    /// they come within a few time tolerances of each other, as too long otherwise
    /// ([`LinearError::StepTooLong`]).
    pub max_events_per_step: usize,
    /// How a rope passes from slipping one way to slipping the other after a turn of psi
    /// (with friction on; quasi-static sheaves only).
    pub friction_mode: FrictionMode,
}

/// How bearing friction is followed through a turn of psi (quasi-static sheaves,
/// [`crate::quasistatic`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FrictionMode {
    /// Every stick and slip of every bearing, located to the time tolerance.
    #[default]
    Exact,
    /// A rope slipping all over that turns follows the chord to the state of slipping all
    /// over the other way: every sheave angle linear in psi between the two exact states,
    /// instead of the cascade of sticks and slips between them (docs/hybrid.md, "The chord
    /// friction mode"). Exact at both ends of the chord, two switches a turn instead of
    /// dozens; a rope not slipping all over at a turn (after set-up or taking load again)
    /// is followed exactly until it is.
    Chord,
}

/// The largest time tolerance [s] accepted: 0.3-1.5 % of Audacia's 0.6-3.4 s periods. A
/// guard within a tolerance of psi's motion counts as at its level, and where that is a
/// noticeable part of the motion the switches at one instant stop being a consistent
/// cascade: at 30 ms one of 144 half-hour runs across reevings, seas and frictions stopped
/// as chattering, none at 10 ms (docs/hybrid.md).
pub const MAX_TIME_TOLERANCE: f64 = 0.01;

/// The smallest time tolerance [s] accepted: a thousandth of the default. Finer, the time
/// within a step stops being resolvable (a step's times carry some 1e-16 of its length),
/// the switch search bisects intervals that can no longer be halved, and a run with sheave
/// inertia takes minutes a step long before that.
pub const MIN_TIME_TOLERANCE: f64 = 1e-9;

impl Default for HybridOptions {
    fn default() -> Self {
        HybridOptions {
            slack: true,
            friction: false,
            time_tolerance: 1e-6,
            peak_tolerance: 100.0,
            max_events_per_step: 10_000,
            friction_mode: FrictionMode::Exact,
        }
    }
}

/// Why `v` [s] is no time tolerance (not positive and finite, or outside
/// [`MIN_TIME_TOLERANCE`]..=[`MAX_TIME_TOLERANCE`]): the one statement of its bounds, which
/// the FMU's `event_tolerance` checks name their own variable around.
pub fn check_time_tolerance(v: f64) -> Result<(), String> {
    if !(v > 0.0 && v.is_finite()) {
        return Err("must be positive and finite".into());
    }
    if v > MAX_TIME_TOLERANCE {
        return Err(format!("must be at most {MAX_TIME_TOLERANCE} s"));
    }
    if v < MIN_TIME_TOLERANCE {
        return Err(format!("must be at least {MIN_TIME_TOLERANCE:e} s"));
    }
    Ok(())
}

/// The wrap angle [rad] below which a rope runs straight past its sheave, with no radial
/// load and so no friction moment. A straight pass comes out of the geometry as the acos of
/// a direction product rounded just below 1, some 1e-8 rad; every real wrap is far larger
/// (Audacia's smallest is 0.135 rad).
pub const STRAIGHT_WRAP: f64 = 1e-6;

/// Which of the two tolerances [`check_tolerances`] refuses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tolerance {
    Time,
    Peak,
}

/// Check a time tolerance [s] and a peak tolerance [N] together, in one order wherever they
/// are named (the library's fields, the command line's flags, the FMU's restored states): a
/// time tolerance that is not even positive first, then a peak tolerance that is not
/// positive and finite, then a time tolerance out of its bounds ([`check_time_tolerance`]).
/// The error says which, and why.
pub fn check_tolerances(time: f64, peak: f64) -> Result<(), (Tolerance, String)> {
    let positive = |v: f64| v > 0.0 && v.is_finite();
    let bounds = || check_time_tolerance(time).map_err(|why| (Tolerance::Time, why));
    if !positive(time) {
        bounds()?;
    }
    check_peak_tolerance(peak).map_err(|why| (Tolerance::Peak, why))?;
    bounds()
}

/// Why `v` [N] is no peak tolerance (not positive and finite).
pub fn check_peak_tolerance(v: f64) -> Result<(), String> {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err("must be positive and finite".into())
    }
}

impl HybridOptions {
    /// Check the tolerances ([`check_tolerances`]'s order).
    pub fn check(&self) -> Result<(), LinearError> {
        check_tolerances(self.time_tolerance, self.peak_tolerance).map_err(|(which, reason)| {
            let (name, value) = match which {
                Tolerance::Time => ("time_tolerance", self.time_tolerance),
                Tolerance::Peak => ("peak_tolerance", self.peak_tolerance),
            };
            LinearError::InvalidValue { name: name.into(), value, reason }
        })
    }
}

/// Switches that come on average this many time tolerances apart or closer are chattering,
/// or too close for the tolerance to tell apart ([`too_many_switches`]).
pub const CHATTER_SPACING_TOLERANCES: f64 = 10.0;

/// The shortest piece, in time tolerances, that a master doing a refused step again in
/// halves should make: twice [`CHATTER_SPACING_TOLERANCES`], so that the halves of a piece
/// can still hold switches that are not chattering (`hangoff run`'s halving, the hybrid
/// bench's).
pub const SHORTEST_PIECE_TOLERANCES: f64 = 2.0 * CHATTER_SPACING_TOLERANCES;

/// The refusal of a step that reached [`HybridOptions::max_events_per_step`] switches
/// (`events`, the step's so far, of length `h` [s]) with one more due `next` seconds into
/// it. Where the last thousand come on average within ten time tolerances of each other,
/// the model chatters (an error: shorter steps meet it again), or switches faster than its
/// tolerance can tell apart: a switch that fires again at once, or one the root search
/// places a fraction of a tolerance on each time. Otherwise they are spread over the step,
/// as a long step in a seaway with friction has them (some 130-700 a second on Audacia's
/// sets, milliseconds apart): too many for one step, and shorter steps from the same state
/// will do.
pub(crate) fn too_many_switches(events: &[Event], next: f64, h: f64, options: &HybridOptions) -> LinearError {
    let max = options.max_events_per_step;
    let recent = &events[events.len().saturating_sub(999)..];
    let since = recent.first().map_or(next, |e| e.time);
    // The due switch counts: `count` switches, `count - 1` gaps over `span`.
    let (count, span) = (recent.len() + 1, next - since);
    let shown = |v: f64| if v >= 1e-3 { format!("{v:.3}") } else { format!("{v:.1e}") };
    let gap = span / (count - 1).max(1) as f64;
    if count > 1 && gap <= CHATTER_SPACING_TOLERANCES * options.time_tolerance {
        LinearError::Numerical(format!(
            "more than {max} switches in one step of {} s, the last {count} within {} s of {} s, {} s apart on average, within ten time tolerances ({} s): chattering, or switches the tolerance cannot tell apart; the last was {:?}",
            crate::Shown(h),
            shown(span),
            shown(next),
            shown(gap),
            crate::Shown(options.time_tolerance),
            recent.last().map(|e| e.kind)
        ))
    } else {
        LinearError::StepTooLong(format!(
            "more than {max} switches in one step of {} s, the last {count} spread over {} s up to {} s into it, {} s apart on average (not chattering); take shorter steps",
            crate::Shown(h),
            shown(span),
            shown(next),
            shown(gap)
        ))
    }
}

/// A switch, at `time` [s] after the start of the step in which it happened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    pub time: f64,
    pub kind: EventKind,
}

/// What switched.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventKind {
    /// Segment (index into the segments) went slack.
    Slack(usize),
    /// Segment took load again.
    Taut(usize),
    /// The sheave of bearing (index into the bearings) came to rest and stuck.
    Stick(usize),
    /// The bearing started slipping in this direction (+1 / -1 of alpha').
    Slip(usize, i8),
}

/// The linear model's pieces the switching model is assembled from: the parts of M, D,
/// K, f, B that no rope segment contributes ("rest"), and each segment's terms.
#[derive(Debug, Clone)]
pub struct HybridModel {
    pub(crate) n: usize,
    pub(crate) mass: DMatrix<f64>,
    pub(crate) stiffness_rest: DMatrix<f64>,
    pub(crate) damping_rest: DMatrix<f64>,
    pub(crate) input_rest: DMatrix<f64>,
    pub(crate) forcing: DVector<f64>,
    pub(crate) segments: Vec<SegmentTerms>,
    pub(crate) bearings: Vec<BearingFriction>,
}

/// `g` (elongation per unit q) and the tension row split into its parts.
#[derive(Debug, Clone)]
pub(crate) struct SegmentTerms {
    pub g: DVector<f64>,
    pub row: OutputRow,
    /// The row's u part without the rope-damping (velocity) entries.
    pub elastic_u: DVector<f64>,
}

/// Inputs 3..6 are velocities: they reach a tension only through rope damping.
const VELOCITY_INPUTS: std::ops::Range<usize> = 3..6;

impl HybridModel {
    /// Segment `j`'s name (its output row's).
    pub fn segment_name(&self, j: usize) -> &str {
        self.segments.get(j).map_or("?", |s| s.row.name.as_str())
    }

    /// Split `model` (its damping assembled to a matrix) into segment terms and the rest.
    /// `forcing` is the static forcing [N m]: gravity, plus buoyancy where there is any.
    /// `stiffness[j]` is segment j's k_j; `bearings` may be empty when friction is off.
    pub fn new(
        model: &LinearModel,
        forcing: DVector<f64>,
        stiffness: &[f64],
        bearings: Vec<BearingFriction>,
    ) -> Result<Self, LinearError> {
        model.check_dimensions()?;
        let n = model.n_dof();
        if stiffness.len() != model.segments.len() || forcing.len() != n {
            return Err(LinearError::Dimension(format!(
                "{} segment stiffnesses and {} forcing entries for {} segments and {n} DOFs",
                stiffness.len(),
                forcing.len(),
                model.segments.len()
            )));
        }
        crate::finite("forcing", forcing.as_slice())?;
        let damping = model.damping_matrix()?;
        let d_scale = damping.abs().max();
        let mut k_rest = model.stiffness.clone();
        let mut d_rest = damping;
        let mut b_rest = model.input_matrix.clone();
        let mut segments = Vec::with_capacity(stiffness.len());
        for (row, &k) in model.segments.iter().zip(stiffness) {
            if !(k > 0.0 && k.is_finite()) {
                return Err(LinearError::InvalidValue { name: format!("stiffness of {}", row.name), value: k, reason: "must be positive".into() });
            }
            let g = &row.q / k;
            k_rest -= &g * row.q.transpose();
            d_rest -= &g * row.qd.transpose();
            b_rest += &g * row.u.transpose();
            let mut elastic_u = row.u.clone();
            for i in VELOCITY_INPUTS {
                elastic_u[i] = 0.0;
            }
            segments.push(SegmentTerms { g, row: row.clone(), elastic_u });
        }
        // What is left of K in a sheave's row is rounding of the subtraction; the gravity
        // pendulum term in K_phiphi is many orders above it.
        flush(&mut k_rest, model.stiffness.abs().max());
        flush(&mut d_rest, d_scale);
        flush(&mut b_rest, model.input_matrix.abs().max());
        for b in &bearings {
            if b.dof >= n || b.segments.iter().any(|&s| s >= segments.len()) {
                return Err(LinearError::Dimension(format!("bearing of DOF {} refers to a DOF or segment that does not exist", b.dof)));
            }
            if !(b.moment_per_tension >= 0.0 && b.moment_per_tension.is_finite()) {
                return Err(LinearError::InvalidValue { name: format!("friction moment per tension of DOF {}", b.dof), value: b.moment_per_tension, reason: "must be non-negative".into() });
            }
        }
        Ok(HybridModel { n, mass: model.mass.clone(), stiffness_rest: k_rest, damping_rest: d_rest, input_rest: b_rest, forcing, segments, bearings })
    }

    /// The switching model of `model` as it stands: its static forcing (gravity and any
    /// buoyancy, already in `gravity_force`), its segment stiffnesses, and one bearing per
    /// sheave contact with `kappa = friction_coefficient * bore_diameter / 2 *
    /// sin(wrap_angle / 2)` (thesis eq. 7.51 and 7.53).
    pub fn from_linear(model: &LinearModel) -> Result<Self, LinearError> {
        let arm = model.friction_coefficient * model.bearing_radius();
        // A wrap below STRAIGHT_WRAP is a rope running straight past: no radial load.
        let wrap = |w: f64| if w.abs() < STRAIGHT_WRAP { 0.0 } else { w };
        let bearings = model
            .sheave_contacts
            .iter()
            .map(|c| BearingFriction { dof: c.dof, segments: c.segments, moment_per_tension: arm * (0.5 * wrap(c.wrap_angle)).sin() })
            .collect();
        Self::new(model, model.gravity_force.clone(), &model.segment_stiffness, bearings)
    }

    /// Number of DOFs.
    pub fn n_dof(&self) -> usize {
        self.n
    }

    /// Number of rope segments.
    pub fn n_segments(&self) -> usize {
        self.segments.len()
    }

    /// The bearings, in the order events refer to them.
    pub fn bearings(&self) -> &[BearingFriction] {
        &self.bearings
    }
}

fn flush(m: &mut DMatrix<f64>, scale: f64) {
    let tiny = 1e-12 * scale;
    m.iter_mut().for_each(|v| {
        if v.abs() < tiny {
            *v = 0.0
        }
    });
}

/// Number of inputs of the model.
pub(crate) const N_U: usize = INPUT_NAMES.len();

#[cfg(test)]
mod tests {
    use super::*;

    /// The time tolerance has a floor: below it the switch search halved intervals time
    /// cannot resolve, without end (a stack overflow at 1e-20 s).
    #[test]
    fn time_tolerances_beyond_either_bound_are_refused() {
        let with = |t: f64| HybridOptions { time_tolerance: t, ..Default::default() }.check();
        assert!(with(MIN_TIME_TOLERANCE).is_ok() && with(MAX_TIME_TOLERANCE).is_ok());
        assert!(with(1e-20).unwrap_err().to_string().contains("must be at least 1e-9 s"), "{:?}", with(1e-20));
        assert!(with(0.05).unwrap_err().to_string().contains("must be at most 0.01 s"));
    }

    /// Switches within a few time tolerances of each other are chattering, an error; as
    /// many spread over the step are a step too long, which shorter steps cure.
    #[test]
    fn too_many_switches_at_an_instant_chatter_and_spread_ones_make_the_step_too_long() {
        let options = HybridOptions { max_events_per_step: 3000, ..HybridOptions::default() };
        let at = |times: &mut dyn Iterator<Item = f64>| times.map(|time| Event { time, kind: EventKind::Stick(7) }).collect::<Vec<_>>();
        // 2000 switches spread over 20 s, then 1000 within 1e-7 s at 20 s (firing again at once).
        let mut crowded = at(&mut (0..2000).map(|k| 0.01 * k as f64));
        crowded.extend(at(&mut (0..1000).map(|k| 20.0 + 1e-10 * k as f64)));
        match too_many_switches(&crowded, 20.0 + 1e-7, 30.0, &options) {
            LinearError::Numerical(m) => assert!(m.contains("more than 3000 switches in one step of 30 s, the last 1000 within 1.0e-7 s of") && m.contains("chattering, or switches the tolerance cannot tell apart") && m.contains("Stick(7)"), "{m}"),
            e => panic!("{e}"),
        }
        // Placed 0.64 tolerance apart each (a root search's first probe): chattering too.
        let searched = at(&mut (0..3000).map(|k| 5.0 + 0.64e-6 * k as f64));
        assert!(matches!(too_many_switches(&searched, 5.0 + 0.64e-6 * 3000.0, 30.0, &options), LinearError::Numerical(_)));
        // The same number, one every 10 ms: the last thousand span 9.99 s.
        let spread = at(&mut (0..3000).map(|k| 0.01 * k as f64));
        match too_many_switches(&spread, 30.0, 30.0, &options) {
            LinearError::StepTooLong(m) => assert!(m.contains("the last 1000 spread over 9.990 s up to 30.000 s into it, 0.010 s apart on average (not chattering); take shorter steps"), "{m}"),
            e => panic!("{e}"),
        }
        // With the largest time tolerance (10 ms) switches 10 ms apart cannot be told from
        // chattering.
        let coarse = HybridOptions { time_tolerance: MAX_TIME_TOLERANCE, ..options };
        assert!(matches!(too_many_switches(&spread, 30.0, 30.0, &coarse), LinearError::Numerical(_)));
        // One allowed, the second due later: not an instant.
        let one = at(&mut [0.2].into_iter());
        assert!(matches!(too_many_switches(&one, 0.4, 0.5, &HybridOptions { max_events_per_step: 1, ..HybridOptions::default() }), LinearError::StepTooLong(_)));
    }
}
