//! One handle on the two switching models (slack ropes, bearing friction), so that callers
//! (the FMU, the harness) choose between them with a flag and drive them the same way:
//! [`crate::quasistatic`] (sheaves in moment balance, fast; the default) or
//! [`crate::hybrid`] (every sheave's inertia kept, for small reevings and checks).
//! docs/hybrid.md compares them.

use std::sync::Arc;

use nalgebra::DVector;

use crate::hybrid::{Event, HybridModel, HybridOptions, HybridPropagator, Pattern};
use crate::quasistatic::{QuasiStaticModel, QuasiStaticPropagator, QuasiStaticState};
use crate::{LinearError, LinearModel};

/// Which switching model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SheaveModel {
    /// Sheaves in moment balance, their inertia carried into the stinger's equation.
    #[default]
    QuasiStatic,
    /// Every sheave a DOF with its own inertia.
    Full,
}

/// The switching model of a [`LinearModel`], advanced over communication steps with
/// inputs linear over each (the contract of [`crate::Propagator::step`]).
#[derive(Debug, Clone)]
pub enum SwitchingPropagator {
    QuasiStatic(QuasiStaticPropagator),
    Full(HybridPropagator),
}

/// A saved state of either model.
#[derive(Debug, Clone, PartialEq)]
pub enum SwitchingState {
    QuasiStatic(QuasiStaticState),
    /// q [rad], qd [rad/s] of every DOF and the switch states.
    Full(DVector<f64>, DVector<f64>, Pattern),
}

impl SwitchingPropagator {
    /// The switching model of `model` (its static forcing, segment stiffnesses and bearing
    /// constants, as [`HybridModel::from_linear`] takes them), at q = qd = 0.
    pub fn new(model: &LinearModel, options: HybridOptions, sheaves: SheaveModel) -> Result<Self, LinearError> {
        let hm = HybridModel::from_linear(model)?;
        Ok(match sheaves {
            SheaveModel::QuasiStatic => SwitchingPropagator::QuasiStatic(QuasiStaticPropagator::new(Arc::new(QuasiStaticModel::new(&hm)?), options)?),
            SheaveModel::Full => SwitchingPropagator::Full(HybridPropagator::new(Arc::new(hm), options)?),
        })
    }

    /// Which model this is.
    pub fn sheave_model(&self) -> SheaveModel {
        match self {
            SwitchingPropagator::QuasiStatic(_) => SheaveModel::QuasiStatic,
            SwitchingPropagator::Full(_) => SheaveModel::Full,
        }
    }

    /// Set the state from (q [rad], qd [rad/s]) for inputs `u`; the switch states follow
    /// from it (see each model's `set_state`).
    pub fn set_state(&mut self, q: &DVector<f64>, qd: &DVector<f64>, u: &[f64; 9]) -> Result<(), LinearError> {
        match self {
            SwitchingPropagator::QuasiStatic(p) => p.set_state(q, qd, u),
            SwitchingPropagator::Full(p) => p.set_state(q, qd, u),
        }
    }

    /// Advance by `h` [s] with inputs `u(s) = u0 + s du`.
    ///
    /// With friction on and slack off, a rope that pushes at the end of the step is an
    /// error (the state is then at the step's end): its bearings' friction limit
    /// `kappa (T_a + T_b)` is negative there, and no stick or slip state means anything
    /// (docs/hybrid.md). The quasi-static model may already stop inside the step, where no
    /// state holds.
    pub fn step(&mut self, u0: &[f64; 9], du: &[f64; 9], h: f64) -> Result<(), LinearError> {
        match self {
            SwitchingPropagator::QuasiStatic(p) => p.step(u0, du, h)?,
            SwitchingPropagator::Full(p) => p.step(u0, du, h)?,
        }
        if self.options().friction && !self.options().slack {
            let u1: [f64; 9] = std::array::from_fn(|c| u0[c] + h * du[c]);
            if let Some((j, tension)) = self.tensions(&u1).into_iter().enumerate().find(|(_, t)| *t < 0.0) {
                let name = match self {
                    SwitchingPropagator::QuasiStatic(p) => p.segment_name(j),
                    SwitchingPropagator::Full(p) => p.segment_name(j),
                };
                return Err(LinearError::PushingRopeWithFriction { rope: name.to_string(), tension });
            }
        }
        Ok(())
    }

    /// The options in use.
    pub fn options(&self) -> &HybridOptions {
        match self {
            SwitchingPropagator::QuasiStatic(p) => p.options(),
            SwitchingPropagator::Full(p) => p.options(),
        }
    }

    /// Every segment's tension [N] now (0 for a slack one), for inputs `u`.
    pub fn tensions(&self, u: &[f64; 9]) -> Vec<f64> {
        match self {
            SwitchingPropagator::QuasiStatic(p) => p.tensions(u),
            SwitchingPropagator::Full(p) => p.tensions(u),
        }
    }

    /// The switches of the last step, times [s] from its start.
    pub fn last_events(&self) -> &[Event] {
        match self {
            SwitchingPropagator::QuasiStatic(p) => p.last_events(),
            SwitchingPropagator::Full(p) => p.last_events(),
        }
    }

    /// The largest segment tension [N] over the last step and its segment.
    pub fn last_peak_tension(&self) -> (f64, usize) {
        match self {
            SwitchingPropagator::QuasiStatic(p) => p.last_peak_tension(),
            SwitchingPropagator::Full(p) => p.last_peak_tension(),
        }
    }

    /// When [`Self::last_peak_tension`] was reached, from the last step's start [s].
    pub fn last_peak_time(&self) -> f64 {
        match self {
            SwitchingPropagator::QuasiStatic(p) => p.last_peak_time(),
            SwitchingPropagator::Full(p) => p.last_peak_time(),
        }
    }

    /// q [rad] of every DOF now.
    pub fn q(&self) -> DVector<f64> {
        match self {
            SwitchingPropagator::QuasiStatic(p) => p.q(),
            SwitchingPropagator::Full(p) => p.q().clone(),
        }
    }

    /// qd [rad/s] of every DOF now.
    pub fn qd(&self) -> DVector<f64> {
        match self {
            SwitchingPropagator::QuasiStatic(p) => p.qd(),
            SwitchingPropagator::Full(p) => p.qd().clone(),
        }
    }

    /// Stinger rotation phi [rad] now.
    pub fn phi(&self) -> f64 {
        match self {
            SwitchingPropagator::QuasiStatic(p) => p.phi().0,
            SwitchingPropagator::Full(p) => p.q()[0],
        }
    }

    /// Per segment: slack now.
    pub fn slack_segments(&self) -> Vec<bool> {
        match self {
            SwitchingPropagator::QuasiStatic(p) => p.slack_segments(),
            SwitchingPropagator::Full(p) => p.pattern().slack.clone(),
        }
    }

    /// The state, to restore with [`Self::restore_state`].
    pub fn state(&self) -> SwitchingState {
        match self {
            SwitchingPropagator::QuasiStatic(p) => SwitchingState::QuasiStatic(p.state()),
            SwitchingPropagator::Full(p) => SwitchingState::Full(p.q().clone(), p.qd().clone(), p.pattern().clone()),
        }
    }

    /// Restore a state of the same model (inputs `u` at its time, for the quasi-static
    /// model's relative rotation).
    pub fn restore_state(&mut self, state: &SwitchingState, u: &[f64; 9]) -> Result<(), LinearError> {
        match (self, state) {
            (SwitchingPropagator::QuasiStatic(p), SwitchingState::QuasiStatic(s)) => p.restore_state(s, u),
            (SwitchingPropagator::Full(p), SwitchingState::Full(q, qd, pattern)) => p.restore_state(q, qd, pattern.clone()),
            _ => Err(LinearError::Snapshot("the state is of the other sheave model".into())),
        }
    }
}
