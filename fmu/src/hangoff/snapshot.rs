//! Saved model states (fmi2GetFMUstate, fmi2SerializeFMUstate): the byte layout, the
//! reader that checks everything fmi2Set* would have checked, and putting the propagator's
//! part back. The layout is private to this FMU; the GUID ties a state to its vessel.

use hangoff_linear::hybrid::{Bearing, Pattern};
use hangoff_linear::quasistatic::{Chord, QuasiStaticState};
use hangoff_linear::switching::SwitchingState;
use nalgebra::DVector;

use super::switching::Switching;
use crate::bytes::ByteReader;
use super::{linear_error, HangoffModel, Numerics, Phase, Role, VesselSpec, N_INPUTS};

/// Little-endian writer for snapshots (read with [`ByteReader`]).
struct Bytes(Vec<u8>);
impl Bytes {
    fn f64s(&mut self, v: &[f64]) {
        self.0.extend_from_slice(&(v.len() as u32).to_le_bytes());
        for x in v {
            self.0.extend_from_slice(&x.to_le_bytes());
        }
    }
    fn i32(&mut self, v: i32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn flags(&mut self, v: &[bool]) {
        self.0.extend(v.iter().map(|b| *b as u8));
    }
}

/// 4: the switching options (the `slack`, `friction`, `sheave_inertia` and `friction_chord`
/// switches as i32 0 / 1) and the switching model's state: the full model's (q, qd, pattern) or the
/// quasi-static model's (phi, phi', rope and bearing states, held sheave angles, each
/// rope's chord: direction 0 / 1 / -1 and start), and peak_tension. Earlier versions (3:
/// no chords) are refused.
const SNAPSHOT_VERSION: u8 = 4;

/// A saved model state, read and checked ([`HangoffModel::parse_snapshot`]).
pub(super) struct Snapshot {
    pub(super) phase: Phase,
    pub(super) params: Vec<f64>,
    pub(super) damping_model: i32,
    pub(super) integrator: i32,
    pub(super) switching: Switching,
    pub(super) u: [f64; N_INPUTS],
    pub(super) du: [f64; N_INPUTS],
    pub(super) value_set: [bool; N_INPUTS],
    pub(super) slope_set: [bool; N_INPUTS],
    pub(super) prop_state: Option<Saved>,
}

/// The propagator part of a saved state.
pub(super) enum Saved {
    Linear(Vec<f64>),
    /// The switching model's state, peak_tension.
    Switching(SwitchingState, f64),
}

impl Numerics {
    /// Put a saved propagator state back (inputs `u` at its time); on failure nothing
    /// changes.
    pub(super) fn restore(&mut self, state: Saved, u: &[f64; N_INPUTS]) -> Result<(), String> {
        match (state, self.propagator.as_mut(), self.hybrid.as_mut()) {
            (Saved::Linear(s), Some(p), _) => {
                let old = p.snapshot();
                if let Err(e) = p.restore(&s) {
                    p.restore(&old).expect("a snapshot of this propagator restores");
                    return Err(linear_error(e));
                }
                Ok(())
            }
            (Saved::Switching(state, peak), None, Some(h)) => {
                // Into a copy: the quasi-static model sets the stinger's state before it
                // rebuilds the ropes, which can still fail (a restore is rare, a copy cheap).
                let mut restored = h.propagator.clone();
                restored.restore_state(&state, u).map_err(linear_error)?;
                h.propagator = restored;
                h.peak = peak;
                Ok(())
            }
            _ => Err("the saved state is of another propagator kind".into()),
        }
    }
}

impl<S: VesselSpec> HangoffModel<S> {
    /// The bytes of [`crate::fmi2::CoSimModel::snapshot`] (layout: [`SNAPSHOT_VERSION`]).
    pub(super) fn write_snapshot(&self) -> Vec<u8> {
        let mut b = Bytes(Vec::with_capacity(1024));
        b.0.push(SNAPSHOT_VERSION);
        b.0.push(self.phase as u8);
        b.f64s(&self.params);
        b.i32(self.damping_model);
        b.i32(self.integrator);
        b.i32(self.switching.slack as i32);
        b.i32(self.switching.friction as i32);
        b.i32(self.switching.sheave_inertia as i32);
        b.i32(self.switching.friction_chord as i32);
        b.f64s(&[self.switching.event_tolerance, self.switching.peak_tolerance]);
        b.f64s(&self.u);
        b.f64s(&self.du);
        b.flags(&self.value_set);
        b.flags(&self.slope_set);
        match (&self.numerics, self.phase) {
            (Some(n), Phase::Running) => match (&n.propagator, &n.hybrid) {
                (Some(p), _) => {
                    b.0.push(1);
                    b.f64s(&p.snapshot());
                }
                (None, Some(h)) => {
                    let bearing = |br: &Bearing| match br {
                        Bearing::Stuck => 0u8,
                        Bearing::Slipping(s) => *s as u8,
                    };
                    match h.propagator.state() {
                        SwitchingState::Full(q, qd, pattern) => {
                            b.0.push(2);
                            b.f64s(q.as_slice());
                            b.f64s(qd.as_slice());
                            b.0.extend_from_slice(&(pattern.slack.len() as u32).to_le_bytes());
                            b.flags(&pattern.slack);
                            b.0.extend_from_slice(&(pattern.bearings.len() as u32).to_le_bytes());
                            b.0.extend(pattern.bearings.iter().map(bearing));
                        }
                        SwitchingState::QuasiStatic(st) => {
                            b.0.push(3);
                            b.f64s(&[st.phi, st.phi_rate]);
                            b.0.extend_from_slice(&(st.rope_slack.len() as u32).to_le_bytes());
                            b.flags(&st.rope_slack);
                            b.0.extend_from_slice(&(st.bearings.len() as u32).to_le_bytes());
                            b.0.extend(st.bearings.iter().map(bearing));
                            b.f64s(&st.alpha_fixed);
                            // Per rope its chord's direction (0: none) and start.
                            b.0.extend(st.rope_chord.iter().map(|c| c.map_or(0, |c| c.direction as u8)));
                            b.f64s(&st.rope_chord.iter().map(|c| c.map_or(0.0, |c| c.psi_turn)).collect::<Vec<_>>());
                        }
                    }
                    b.f64s(&[h.peak]);
                }
                (None, None) => unreachable!("numerics have a propagator"),
            },
            _ => b.0.push(0),
        }
        b.0
    }

    /// A [`CoSimModel::snapshot`]'s bytes read and checked, without touching a model: the
    /// layout (version, lengths, no bytes left over) and everything fmi2Set* would have
    /// refused. What only the numerics can tell (a propagator state of the wrong size for
    /// the vessel) is left to [`CoSimModel::restore`].
    pub(super) fn parse_snapshot(bytes: &[u8]) -> Result<Snapshot, String> {
        let mut c = ByteReader::new(bytes, "model state");
        let version = c.take(1)?[0];
        if version != SNAPSHOT_VERSION {
            return Err(format!(
                "model state version {version} is not {SNAPSHOT_VERSION}"
            ));
        }
        let phase = match c.take(1)?[0] {
            0 => Phase::Setup,
            1 => Phase::Initialising,
            2 => Phase::Running,
            p => return Err(format!("invalid model phase {p}")),
        };
        let params = c.f64s()?;
        if params.len() != Self::spec().parameters.len() {
            return Err(format!(
                "the state has {} parameters, this FMU {}",
                params.len(),
                Self::spec().parameters.len()
            ));
        }
        let damping_model = c.i32()?;
        let integrator = c.i32()?;
        let switch = |name: &str, v: i32| match v {
            0 => Ok(false),
            1 => Ok(true),
            v => Err(format!("{name} = {v} in the saved state: must be 0 (false) or 1 (true)")),
        };
        let slack = switch("slack", c.i32()?)?;
        let friction = switch("friction", c.i32()?)?;
        let sheave_inertia = switch("sheave_inertia", c.i32()?)?;
        let friction_chord = switch("friction_chord", c.i32()?)?;
        let tolerances = c.f64s()?;
        let [event_tolerance, peak_tolerance] = tolerances[..] else {
            return Err("the state's tolerances have the wrong length".into());
        };
        let switching = Switching { slack, friction, event_tolerance, peak_tolerance, sheave_inertia, friction_chord };
        switching.check()?;
        let u = c.f64s()?;
        let du = c.f64s()?;
        if u.len() != N_INPUTS || du.len() != N_INPUTS {
            return Err("the state's inputs have the wrong length".into());
        }
        let value_set = c.flags::<N_INPUTS>()?;
        let slope_set = c.flags::<N_INPUTS>()?;
        let prop_state = match c.take(1)?[0] {
            0 => None,
            1 if !switching.on() => Some(Saved::Linear(c.f64s()?)),
            k @ (2 | 3) if switching.on() && (k == 2) == sheave_inertia => {
                let bearings = |c: &mut ByteReader| -> Result<Vec<Bearing>, String> {
                    let n_b = c.u32()? as usize;
                    c.take(n_b)?
                        .iter()
                        .map(|&b| match b as i8 {
                            0 => Ok(Bearing::Stuck),
                            s @ (1 | -1) => Ok(Bearing::Slipping(s)),
                            s => Err(format!("invalid bearing state {s}")),
                        })
                        .collect()
                };
                let state = if k == 2 {
                    let q = DVector::from_vec(c.f64s()?);
                    let qd = DVector::from_vec(c.f64s()?);
                    let n_seg = c.u32()? as usize;
                    let slack = c.take(n_seg)?.iter().map(|&b| b != 0).collect();
                    SwitchingState::Full(q, qd, Pattern { slack, bearings: bearings(&mut c)? })
                } else {
                    let phi = c.f64s()?;
                    let [phi, phi_rate] = phi[..] else {
                        return Err("the state's stinger rotation has the wrong length".into());
                    };
                    let n_ropes = c.u32()? as usize;
                    let rope_slack = c.take(n_ropes)?.iter().map(|&b| b != 0).collect();
                    let bearings = bearings(&mut c)?;
                    let alpha_fixed = c.f64s()?;
                    let directions = c.take(n_ropes)?.to_vec();
                    let psi_turns = c.f64s()?;
                    if psi_turns.len() != n_ropes {
                        return Err("the state's chords have the wrong length".into());
                    }
                    let rope_chord = directions
                        .iter()
                        .zip(&psi_turns)
                        .map(|(&d, &psi_turn)| match d as i8 {
                            0 => Ok(None),
                            direction @ (1 | -1) => Ok(Some(Chord { direction, psi_turn })),
                            d => Err(format!("invalid chord direction {d}")),
                        })
                        .collect::<Result<_, _>>()?;
                    SwitchingState::QuasiStatic(QuasiStaticState { phi, phi_rate, rope_slack, bearings, alpha_fixed, rope_chord })
                };
                let peak = c.f64s()?;
                let [peak] = peak[..] else {
                    return Err("the state's peak tension has the wrong length".into());
                };
                Some(Saved::Switching(state, peak))
            }
            k => return Err(format!("invalid propagator state kind {k} for slack = {slack}, friction = {friction}")),
        };
        if c.position() != bytes.len() {
            let extra = bytes.len() - c.position();
            return Err(format!(
                "{extra} unexpected byte{} at the end of the model state (it ends at byte {})",
                if extra == 1 { "" } else { "s" },
                c.position()
            ));
        }
        // What fmi2Set* would have refused, and a phase that does not go with the saved
        // propagator state (a running model without one, or one before initialisation with
        // one), are refused here too: they would panic or step with stale numerics later.
        Self::check_integer_role(Role::DampingModel, damping_model).map_err(|why| format!("damping_model = {damping_model} in the saved state: {why}"))?;
        Self::check_integer_role(Role::Integrator, integrator).map_err(|why| format!("integrator = {integrator} in the saved state: {why}"))?;
        if let Some(i) = params.iter().position(|v| !v.is_finite()) {
            return Err(format!("parameter {} = {} in the saved state is not finite", Self::spec().parameters[i].name, params[i]));
        }
        if u.iter().chain(&du).any(|v| !v.is_finite()) {
            return Err("the saved state's inputs or their slopes are not finite".into());
        }
        if (phase == Phase::Running) != prop_state.is_some() {
            return Err(format!("the saved model phase {phase:?} does not go with {} propagator state", if prop_state.is_some() { "a" } else { "no" }));
        }
        let (u, du) = (u.try_into().expect("length checked"), du.try_into().expect("length checked"));
        Ok(Snapshot { phase, params, damping_model, integrator, switching, u, du, value_set, slope_set, prop_state })
    }
}

