//! [`QuasiStaticPropagator`]: the quasi-static-sheave switching model advanced over
//! communication steps (the method is in the module docs of [`super`]).

use std::sync::Arc;

use nalgebra::DVector;

use super::oscillator::{bracketed_root, Oscillator};
use super::rope::{slip_direction, Chord, Guard, RopeState};
use super::{QuasiStaticModel, PITCH, PITCH_VEL};
use crate::hybrid::{too_many_switches, Bearing, Event, EventKind, FrictionMode, HybridOptions};
use crate::LinearError;

const N_U: usize = 9;

/// Everything a saved state needs: the stinger's state and every switch state.
#[derive(Debug, Clone, PartialEq)]
pub struct QuasiStaticState {
    /// Stinger rotation phi [rad] and its rate [rad/s].
    pub phi: f64,
    pub phi_rate: f64,
    /// Per rope (in [`QuasiStaticModel::rope_segments`] order): slack or not.
    pub rope_slack: Vec<bool>,
    /// Per bearing (sheave contact order); all `Slipping(1)` when friction is off.
    pub bearings: Vec<Bearing>,
    /// Per DOF: the angle a stuck (or slack-rope) sheave is held at [rad]; entry 0 unused.
    pub alpha_fixed: Vec<f64>,
    /// Per rope: the chord it follows (the chord friction mode; `None` otherwise).
    pub rope_chord: Vec<Option<Chord>>,
}

/// The stinger equation's coefficients in one combination of switch states.
#[derive(Debug, Clone, Copy)]
struct Coefficients {
    m: f64,
    d: f64,
    k: f64,
    f: f64,
    d_p: f64,
    k_p: f64,
}

/// What ended a stretch of motion in one combination of switch states.
#[derive(Debug, Clone, Copy)]
enum Stop {
    /// psi reached a guard's level in this rope.
    Level(usize, Guard),
    /// psi' changed sign while bearings were slipping.
    Reversal,
}

/// Exact propagation of the quasi-static-sheave switching model with inputs linear over
/// each step (the contract of [`crate::Propagator::step`]). The same public surface as
/// [`crate::hybrid::HybridPropagator`]: events name segments and bearings the same way.
#[derive(Debug, Clone)]
pub struct QuasiStaticPropagator {
    model: Arc<QuasiStaticModel>,
    options: HybridOptions,
    phi: f64,
    phi_rate: f64,
    /// Pitch [rad] and the slope of the pitch input over the current step [rad/s] at the
    /// state's time (for psi and psi').
    pitch: f64,
    pitch_slope: f64,
    ropes: Vec<RopeState>,
    events: Vec<Event>,
    peak: (f64, usize),
    /// When `peak` was reached, from the last step's start [s].
    peak_time: f64,
    /// The stinger equation for `ropes`; `None` after any of them changed.
    coefficients: Option<Coefficients>,
}

impl QuasiStaticPropagator {
    /// A propagator at phi = 0, at rest, every rope taut, every bearing with friction stuck
    /// at 0.
    pub fn new(model: Arc<QuasiStaticModel>, options: HybridOptions) -> Result<Self, LinearError> {
        options.check()?;
        // Without a friction moment anywhere (a coefficient or a bore of zero), friction on
        // is friction off: every stick limit would be zero, and a sheave stuck at rest
        // slipped and stuck again at the same instant without end ("chattering").
        let frictionless = model.ropes.iter().all(|r| r.sheaves.iter().all(|s| s.kappa == 0.0));
        let options = HybridOptions { friction: options.friction && !frictionless, ..options };
        if options.friction && options.friction_mode == FrictionMode::Chord {
            // Found now, so that a friction too large for chords is refused here, not in a run.
            for rope in model.ropes.iter().filter(|r| (0..r.sheaves.len()).any(|i| r.has_friction(i))) {
                rope.chord_shapes().map_err(|e| LinearError::ChordMode(format!("the rope over sheave DOF {}: {}", rope.sheaves[0].dof, e.to_string().trim_start_matches("the chord friction mode: "))))?;
            }
        }
        let ropes = model
            .ropes
            .iter()
            .map(|r| {
                r.state(false, r.bearings_at_rest(options.friction), vec![0.0; r.sheaves.len()], options.friction)
            })
            .collect::<Result<_, _>>()?;
        Ok(QuasiStaticPropagator { model, options, phi: 0.0, phi_rate: 0.0, pitch: 0.0, pitch_slope: 0.0, ropes, events: Vec::new(), peak: (f64::NAN, 0), peak_time: 0.0, coefficients: None })
    }

    /// Set the state from a full (q, qd) for input `u`: a rope whose total elongation is
    /// negative is slack (with `slack` on); with friction every bearing of a taut rope is
    /// stuck where q has it, unless its moment exceeds the limit or it has no friction
    /// moment ([`super::rope::Rope::has_friction`]); without, the sheaves take
    /// their quasi-static positions (at a static equilibrium, the ones q has).
    pub fn set_state(&mut self, q: &DVector<f64>, qd: &DVector<f64>, u: &[f64; N_U]) -> Result<(), LinearError> {
        let n = self.model.n_dof;
        if q.len() != n || qd.len() != n {
            return Err(LinearError::Dimension(format!("state of {}/{} entries for {n} DOFs", q.len(), qd.len())));
        }
        crate::finite("q", q.as_slice())?;
        crate::finite("qd", qd.as_slice())?;
        crate::finite("u", u)?;
        self.phi = q[0];
        self.phi_rate = qd[0];
        self.pitch = u[PITCH];
        self.pitch_slope = u[PITCH_VEL];
        let psi = self.psi();
        let model = self.model.clone();
        for (r, rope) in model.ropes.iter().enumerate() {
            let alpha: Vec<f64> = rope.sheaves.iter().map(|s| q[s.dof]).collect();
            let slack = self.options.slack && rope.total_a * psi < 0.0;
            self.set_rope(r, rope.state(slack, rope.bearings_at_rest(self.options.friction), alpha, self.options.friction)?);
        }
        self.resolve(psi, self.phi_rate - self.pitch_slope, 0.0, 0.0, None)?;
        self.events.clear();
        (self.peak, self.peak_time) = (self.max_tension(psi), 0.0);
        Ok(())
    }

    /// The switch states and stinger state, to save.
    pub fn state(&self) -> QuasiStaticState {
        let mut bearings = vec![Bearing::Slipping(1); self.model.ropes.iter().map(|r| r.sheaves.len()).sum()];
        let mut alpha_fixed = vec![0.0; self.model.n_dof];
        for (rope, st) in self.model.ropes.iter().zip(&self.ropes) {
            for (i, sh) in rope.sheaves.iter().enumerate() {
                bearings[sh.bearing] = st.bearings[i];
                alpha_fixed[sh.dof] = st.alpha_fixed[i];
            }
        }
        QuasiStaticState { phi: self.phi, phi_rate: self.phi_rate, rope_slack: self.ropes.iter().map(|r| r.slack).collect(), bearings, alpha_fixed, rope_chord: self.ropes.iter().map(|r| r.chord).collect() }
    }

    /// Restore a state from [`Self::state`] (the pitch and its slope at that time given
    /// by `u`, as for [`Self::set_state`]).
    pub fn restore_state(&mut self, s: &QuasiStaticState, u: &[f64; N_U]) -> Result<(), LinearError> {
        let n_b: usize = self.model.ropes.iter().map(|r| r.sheaves.len()).sum();
        if s.rope_slack.len() != self.model.ropes.len() || s.rope_chord.len() != self.model.ropes.len() || s.bearings.len() != n_b || s.alpha_fixed.len() != self.model.n_dof {
            return Err(LinearError::Snapshot(format!("{} ropes / {} bearings / {} DOFs saved, the model has {} / {n_b} / {}", s.rope_slack.len(), s.bearings.len(), s.alpha_fixed.len(), self.model.ropes.len(), self.model.n_dof)));
        }
        crate::finite("saved state", &[s.phi, s.phi_rate])?;
        crate::finite("saved sheave angles", &s.alpha_fixed)?;
        self.phi = s.phi;
        self.phi_rate = s.phi_rate;
        self.pitch = u[PITCH];
        self.pitch_slope = u[PITCH_VEL];
        let model = self.model.clone();
        for (r, rope) in model.ropes.iter().enumerate() {
            let bearings = rope.sheaves.iter().map(|sh| s.bearings[sh.bearing]).collect();
            let alpha = rope.sheaves.iter().map(|sh| s.alpha_fixed[sh.dof]).collect();
            let mut st = rope.state(s.rope_slack[r], bearings, alpha, self.options.friction)?;
            if let Some(chord) = s.rope_chord[r] {
                if !(self.options.friction && self.options.friction_mode == FrictionMode::Chord) || s.rope_slack[r] || !chord.psi_turn.is_finite() || chord.direction.abs() != 1 {
                    return Err(LinearError::Snapshot(format!("rope {r} follows a chord {chord:?} where this propagator has none (slack, or not in the chord friction mode)")));
                }
                st.chord = Some(chord);
                rope.refresh(&mut st, true)?;
            }
            self.set_rope(r, st);
        }
        self.events.clear();
        (self.peak, self.peak_time) = (self.max_tension(self.psi()), 0.0);
        Ok(())
    }

    /// The options in use.
    pub fn options(&self) -> &HybridOptions {
        &self.options
    }

    /// Per rope (in [`QuasiStaticModel::rope_segments`] order), where its chords end as a
    /// multiple of the psi of the turn they start at: `[psi falling, psi rising]` (the chord
    /// friction mode with friction on; `None` otherwise, or for a rope without friction).
    pub fn chord_ends(&self) -> Vec<Option<[f64; 2]>> {
        let chords = self.options.friction && self.options.friction_mode == FrictionMode::Chord;
        self.model.ropes.iter().map(|r| if chords { r.chord_shapes().ok().map(|s| [s[0].lambda, s[1].lambda]) } else { None }).collect()
    }

    /// Segment `j`'s name, as the model's output rows give it.
    pub fn segment_name(&self, j: usize) -> &str {
        self.model.segment_name(j)
    }

    /// Switches in the last step, times from its start [s], in order.
    pub fn last_events(&self) -> &[Event] {
        &self.events
    }

    /// The largest segment tension [N] in the last step (its start included) and its
    /// segment; exact (tensions are affine in psi between switches).
    pub fn last_peak_tension(&self) -> (f64, usize) {
        self.peak
    }

    /// When [`Self::last_peak_tension`] was reached, from the last step's start [s]: at an
    /// extreme of psi, a switch or an end of the step, so exact as well (the first such
    /// instant if several reach the same tension; 0 after a state was set).
    pub fn last_peak_time(&self) -> f64 {
        self.peak_time
    }

    /// Stinger rotation phi [rad] and rate [rad/s].
    pub fn phi(&self) -> (f64, f64) {
        (self.phi, self.phi_rate)
    }

    /// The full q [rad]: phi and every sheave angle (a slack rope's sheaves where they were
    /// when it went slack).
    pub fn q(&self) -> DVector<f64> {
        let mut q = DVector::zeros(self.model.n_dof);
        q[0] = self.phi;
        let psi = self.psi();
        for (rope, st) in self.model.ropes.iter().zip(&self.ropes) {
            for (i, sh) in rope.sheaves.iter().enumerate() {
                q[sh.dof] = st.alpha(i, psi);
            }
        }
        q
    }

    /// The full qd [rad/s]: a free sheave turns with `s psi'`, a stuck one not.
    pub fn qd(&self) -> DVector<f64> {
        let mut qd = DVector::zeros(self.model.n_dof);
        qd[0] = self.phi_rate;
        let rate = self.phi_rate - self.pitch_slope;
        for (rope, st) in self.model.ropes.iter().zip(&self.ropes) {
            for (sh, s) in rope.sheaves.iter().zip(&st.s) {
                qd[sh.dof] = s * rate;
            }
        }
        qd
    }

    /// Every segment's tension [N] now, for input `u` (0 for a slack one).
    pub fn tensions(&self, u: &[f64; N_U]) -> Vec<f64> {
        let psi = self.phi - u[PITCH];
        let mut out = vec![0.0; self.model.n_segments];
        for (rope, st) in self.model.ropes.iter().zip(&self.ropes) {
            if st.slack {
                continue;
            }
            for (j, seg) in rope.segments.iter().enumerate() {
                out[seg.index] = st.tension(j, psi);
            }
        }
        out
    }

    /// Per segment: slack or not.
    pub fn slack_segments(&self) -> Vec<bool> {
        let mut out = vec![false; self.model.n_segments];
        for (rope, st) in self.model.ropes.iter().zip(&self.ropes) {
            for seg in &rope.segments {
                out[seg.index] = st.slack;
            }
        }
        out
    }

    fn psi(&self) -> f64 {
        self.phi - self.pitch
    }

    fn max_tension(&self, psi: f64) -> (f64, usize) {
        let mut best = (f64::NEG_INFINITY, 0);
        for (rope, st) in self.model.ropes.iter().zip(&self.ropes) {
            // A slack rope's segments all carry 0 (the first of them stands for it).
            let (t, j) = if st.slack { (0.0, 0) } else { st.tau.iter().zip(&st.tau0).enumerate().fold((f64::NEG_INFINITY, 0), |b, (j, (a, c))| if a * psi + c > b.0 { (a * psi + c, j) } else { b }) };
            if t > best.0 {
                best = (t, rope.segments[j].index);
            }
        }
        best
    }

    /// The stinger's equation in the present switch states (module docs of [`super`]):
    ///
    /// ```text
    ///     m phi'' + d phi' + k phi = f + b.u + d_p pitch' + k_p pitch
    /// ```
    ///
    /// where the sheaves turn with `alpha = s psi + t`: with q = e phi - (e - e_0) pitch +
    /// const, m = e'Me, d = e'De, d_p = e'D(e - e_0), k_p the ropes' stiffness. `pitch`
    /// here is the pitch input as it moves over the step (linear in time), so `pitch'` is
    /// its slope and the sheaves' inertia sees no pitch acceleration ([`Self::equation`]).
    fn coefficients_of(model: &QuasiStaticModel, ropes: &[RopeState]) -> Coefficients {
        let m = model;
        let mut c = Coefficients { m: m.m0, d: m.d0, k: m.k0, f: m.f0, d_p: 0.0, k_p: 0.0 };
        for st in ropes {
            c.m += st.inertia;
            c.d += st.damping;
            c.k += st.stiffness;
            c.d_p += st.damping;
            c.k_p += st.stiffness;
            c.f -= st.offset;
        }
        if let Some((mass, damping)) = &m.coupled {
            let mut e = DVector::zeros(m.n_dof);
            for (rope, st) in m.ropes.iter().zip(ropes) {
                for (sh, s) in rope.sheaves.iter().zip(&st.s) {
                    e[sh.dof] = *s;
                }
            }
            let mut e_sheaves = e.clone();
            e[0] = 1.0;
            let (me, de) = (mass * &e, damping * &e);
            c.m = e.dot(&me);
            c.d = e.dot(&de);
            e_sheaves[0] = 0.0;
            c.d_p = e_sheaves.dot(&de);
        }
        c
    }

    /// The stinger's equation now: (M*, D*, K*, F0, F1) for inputs u0 + s du.
    fn equation(&mut self, u0: &[f64; N_U], du: &[f64; N_U]) -> (f64, f64, f64, f64, f64) {
        let c = *self.coefficients.get_or_insert_with(|| Self::coefficients_of(&self.model, &self.ropes));
        let b0 = &self.model.b0;
        // The sheaves turn with psi' = phi' - (the pitch input's slope over the step), so
        // their damping sees that slope and their inertia no pitch acceleration (the pitch
        // is linear in time within a step); the stinger's own terms take the velocity and
        // acceleration inputs, as in the linear model.
        let force = |u: &[f64; N_U]| (0..N_U).map(|i| b0[i] * u[i]).sum::<f64>() + c.k_p * u[PITCH];
        (c.m, c.d, c.k, c.f + force(u0) + c.d_p * du[PITCH], force(du))
    }

    /// Advance by `h` [s] with inputs `u(s) = u0 + s du`.
    pub fn step(&mut self, u0: &[f64; N_U], du: &[f64; N_U], h: f64) -> Result<(), LinearError> {
        if !(h > 0.0 && h.is_finite()) {
            return Err(LinearError::InvalidValue { name: "step size".into(), value: h, reason: "must be positive and finite".into() });
        }
        crate::finite("u0", u0)?;
        crate::finite("du", du)?;
        self.events.clear();
        self.pitch = u0[PITCH];
        self.pitch_slope = du[PITCH];
        (self.peak, self.peak_time) = (self.max_tension(self.psi()), 0.0);
        // The pitch slope may have changed at the communication point, and psi' with it: a
        // turn exactly here is found by no search inside the step.
        if self.options.friction || self.options.slack {
            let (mm, dd, kk, f0, _) = self.equation(u0, du);
            let accel = (f0 - dd * self.phi_rate - kk * self.phi) / mm;
            self.resolve_tracking_peak(self.psi(), self.phi_rate - du[PITCH], accel, 0.0, None)?;
        }
        let tol = self.options.time_tolerance;
        let mut t = 0.0;
        loop {
            let u_t: [f64; N_U] = std::array::from_fn(|c| u0[c] + t * du[c]);
            let rest = h - t;
            let (mm, dd, kk, f0, f1) = self.equation(&u_t, du);
            let osc = Oscillator::new(mm, dd, kk, f0, f1, self.phi, self.phi_rate)?;
            let (th0, th1) = (u_t[PITCH], du[PITCH]);
            let psi = |s: f64| osc.eval(s, 0) - (th0 + th1 * s);
            let psid = |s: f64| osc.eval(s, 1) - th1;
            // The levels psi may not pass in either direction.
            let psi_now = psi(0.0);
            let (mut up, mut down) = ((f64::INFINITY, usize::MAX, None), (f64::NEG_INFINITY, usize::MAX, None));
            for (r, st) in self.ropes.iter().enumerate() {
                let ((u_l, u_g), (d_l, d_g)) = st.thresholds(self.options.slack);
                if u_l < up.0 {
                    up = (u_l.max(psi_now), r, u_g);
                }
                if d_l > down.0 {
                    down = (d_l.min(psi_now), r, d_g);
                }
            }
            let slipping = self.options.friction && self.ropes.iter().any(RopeState::any_slipping);
            // The common case first: psi moving towards its nearest level and reaching it
            // before psi' can turn (between inflections psi' is monotone, so with the same
            // sign at both ends it kept that sign in between, and psi was monotone up to the
            // level). Newton from the first-order guess finds it; anything else (a
            // turn first, no level, slow convergence) takes the general walk below.
            let rate = self.phi_rate - th1;
            // psi'' at the start: the homogeneous part's (the particular one is linear).
            let curvature0 = osc.start_curvature();
            // Within the turn tolerance of a turn psi moves the way psi'' points
            // ([`direction`]), which the walk handles; the fast path only takes a rate that
            // decides the direction.
            let near_turn = is_near_turn(rate, curvature0, tol);
            let target = if near_turn { None } else if rate > 0.0 { Some(up) } else if rate < 0.0 { Some(down) } else { None };
            let fast = target.and_then(|(level, r, g)| {
                let g = g?;
                let spacing = osc.inflection_spacing();
                let mut s = (level - psi_now) / rate;
                for _ in 0..8 {
                    if !(0.0..=rest).contains(&s) || s >= spacing {
                        return None;
                    }
                    let (x, v, curvature) = osc.eval012(s);
                    let (p, pd) = (x - (th0 + th1 * s), v - th1);
                    if pd * rate <= 0.0 {
                        return None;
                    }
                    // Within the time tolerance of the level (to first order), with psi'' of
                    // one sign at both ends of an interval shorter than the inflections'
                    // spacing: no inflection between, so psi' kept its sign.
                    if (level - p).abs() <= pd.abs() * tol {
                        return (curvature * curvature0 > 0.0).then_some(((s, Stop::Level(r, g)), (x, v)));
                    }
                    s += (level - p) / pd;
                }
                None
            });
            let (mut stop, at_end) = (fast.map(|f| f.0), fast.map(|f| f.1));
            if stop.is_none() {
                // psi is monotone between the zeros of psi', and psi' between the inflections
                // of the homogeneous motion, so each zero is bracketed between two of them.
                // Walk the pieces in order and stop at the first switch. The inflections are
                // taken one at a time: a long step may hold very many, of which the walk
                // usually needs the first few.
                let (mut next, spacing) = osc.inflection_series().unwrap_or((f64::INFINITY, f64::INFINITY));
                let level_on = |start: f64, end: f64, psi_b: f64| -> Option<(f64, Stop)> {
                    // The direction from psi' inside the piece (over a very short piece the
                    // difference of the two ends is rounding), but from psi'' on the first
                    // piece after a turn within the turn tolerance ([`direction`]).
                    let rising = if start == 0.0 && near_turn { curvature0 } else { psid(0.5 * (start + end)) };
                    let level = if rising > 0.0 && psi_b >= up.0 { Some((up.0, up.1, up.2?)) } else if rising < 0.0 && psi_b <= down.0 { Some((down.0, down.1, down.2?)) } else { None };
                    level.map(|(lv, r, g)| {
                        let f = |s: f64| psi(s) - lv;
                        (bracketed_root(f, start, end, f(start), f(end), tol), Stop::Level(r, g))
                    })
                };
                let mut start = 0.0;
                // A psi' within the turn tolerance of zero at the start (just after a turn,
                // located to that tolerance) is turning the way psi'' points, as `resolve`
                // took it: not a turn to stop at again.
                let fa0 = if near_turn { curvature0 * tol } else { psid(0.0) };
                let (mut a, mut fa) = (0.0, fa0);
                let mut pieces = 0usize;
                loop {
                    let last = !(next < rest);
                    let b = if last { rest } else { next };
                    let fb = psid(b);
                    if (fa < 0.0 && fb > 0.0) || (fa > 0.0 && fb < 0.0) {
                        let c = bracketed_root(psid, a, b, fa, fb, tol * TURN_TOLERANCE);
                        let psi_c = psi(c);
                        if let Some(found) = level_on(start, c, psi_c) {
                            stop = Some(found);
                            break;
                        }
                        self.track_peak(psi_c, t + c);
                        if slipping {
                            stop = Some((c, Stop::Reversal));
                            break;
                        }
                        start = c;
                    }
                    let psi_b = psi(b);
                    if let Some(found) = level_on(start, b, psi_b) {
                        stop = Some(found);
                        break;
                    }
                    self.track_peak(psi_b, t + b);
                    if last {
                        break;
                    }
                    start = b;
                    (a, fa) = (b, fb);
                    pieces += 1;
                    // A step far longer than the stinger's period (or a period below the
                    // time's resolution, where `next` would stand still) is refused instead
                    // of walked for minutes.
                    next += spacing;
                    if pieces >= MAX_PIECES_PER_STRETCH || !(next > b) {
                        return Err(LinearError::StepTooLong(format!(
                            "the stretch of {} s from {t} s into it spans more than {MAX_PIECES_PER_STRETCH} half-periods of the stinger's oscillation ({} s each) without a switch; take shorter steps",
                            crate::Shown(rest),
                            crate::Shown(spacing)
                        )));
                    }
                }
            }
            let t_end = stop.map_or(rest, |(te, _)| te);
            (self.phi, self.phi_rate) = at_end.unwrap_or_else(|| osc.eval01(t_end));
            self.pitch = th0 + th1 * t_end;
            if !(self.phi.is_finite() && self.phi_rate.is_finite()) {
                return Err(LinearError::Numerical(format!("non-finite stinger state {t_end} s into a stretch at {t} s")));
            }
            let Some((_, what)) = stop else { break };
            t += t_end;
            if self.events.len() >= self.options.max_events_per_step {
                return Err(too_many_switches(&self.events, t, h, &self.options));
            }
            let psi_e = self.psi();
            self.track_peak(psi_e, t);
            // The direction psi moves in from here: at a reversal psi' is (nearly) zero and
            // the new direction is that of psi''.
            let rate = if matches!(what, Stop::Reversal) { 0.0 } else { self.phi_rate - th1 };
            let accel = osc.eval(t_end, 2);
            match what {
                Stop::Level(r, g) => {
                    self.switch(r, g, psi_e, t)?;
                    // Only rope r changed; a level another rope reached at the same psi is
                    // the next stretch's switch at its start.
                    self.resolve_tracking_peak(psi_e, rate, accel, t, Some(r))?;
                    continue;
                }
                Stop::Reversal => {
                    let chords = self.options.friction_mode == FrictionMode::Chord;
                    let dir = direction(0.0, accel, tol);
                    for (rope, st) in self.model.ropes.iter().zip(self.ropes.iter_mut()) {
                        if st.slack || !st.any_slipping() {
                            continue;
                        }
                        // A rope slipping all over that turns takes its chord (`resolve`).
                        if chords && rope.turns_onto_chord(st, dir) {
                            continue;
                        }
                        for i in 0..st.bearings.len() {
                            if st.bearings[i] != Bearing::Stuck && rope.has_friction(i) {
                                st.alpha_fixed[i] = st.alpha(i, psi_e);
                                st.bearings[i] = Bearing::Stuck;
                                self.events.push(Event { time: t, kind: EventKind::Stick(rope.sheaves[i].bearing) });
                            }
                        }
                        rope.refresh(st, true)?;
                    }
                    self.coefficients = None;
                }
            }
            self.resolve_tracking_peak(psi_e, rate, accel, t, None)?;
        }
        Ok(())
    }

    /// [`Self::resolve`], and the largest tension again where it switched something: a
    /// switch at its level leaves every tension where it was, but one resolved within the
    /// time tolerance ahead of its level (a stick limit a little short of zero, at a coarse
    /// tolerance) moves them at this psi, and psi may move away from the new largest at
    /// once (at a 10 ms tolerance it was 10 % above the step's peak found without this).
    fn resolve_tracking_peak(&mut self, psi: f64, rate: f64, accel: f64, t: f64, only: Option<usize>) -> Result<(), LinearError> {
        let before = self.events.len();
        self.resolve(psi, rate, accel, t, only)?;
        if self.events.len() > before {
            self.track_peak(psi, t);
        }
        Ok(())
    }

    /// Why rope r has no consistent switch state at psi, for the error.
    fn inconsistent(&self, r: usize, psi: f64) -> LinearError {
        let (rope, st) = (&self.model.ropes[r], &self.ropes[r]);
        let dof = rope.sheaves.first().map_or(0, |s| s.dof);
        let least = (0..st.tau.len()).map(|j| st.tension(j, psi)).fold(f64::INFINITY, f64::min);
        if self.options.friction && !self.options.slack && least < 0.0 {
            return LinearError::PushingRopeWithFriction { rope: format!("at psi = {psi:e} rad the rope over sheave DOF {dof}"), tension: least };
        }
        LinearError::Numerical(format!("no consistent switch state of the rope over sheave DOF {dof} at psi = {psi:e} rad (chattering)"))
    }

    fn set_rope(&mut self, r: usize, state: RopeState) {
        self.ropes[r] = state;
        self.coefficients = None;
    }

    /// psi at an extreme or a switch, `time` from the step's start.
    fn track_peak(&mut self, psi: f64, time: f64) {
        let p = self.max_tension(psi);
        if p.0 > self.peak.0 {
            (self.peak, self.peak_time) = (p, time);
        }
    }

    /// Apply the switch guard `g` of rope `r` asks for, at psi, `t` into the step.
    fn switch(&mut self, r: usize, g: Guard, psi: f64, t: f64) -> Result<(), LinearError> {
        let rope = &self.model.ropes[r];
        let friction = self.options.friction;
        let st = &mut self.ropes[r];
        match g {
            Guard::Tension(_) => {
                for i in 0..st.alpha_fixed.len() {
                    st.alpha_fixed[i] = st.alpha(i, psi);
                }
                st.slack = true;
                st.chord = None;
                for seg in &rope.segments {
                    self.events.push(Event { time: t, kind: EventKind::Slack(seg.index) });
                }
            }
            Guard::Taut => {
                // Unloaded, the sheaves turned freely: they start where a frictionless rope
                // has them, held by friction from there (the limit is zero at zero load, so
                // the first increment of load sets them slipping as it must).
                for (i, s) in rope.frictionless_s.iter().enumerate() {
                    st.alpha_fixed[i] = s * psi;
                    st.bearings[i] = rope.bearing_at_rest(i, friction);
                }
                st.slack = false;
                st.taken_up = true;
                for seg in &rope.segments {
                    self.events.push(Event { time: t, kind: EventKind::Taut(seg.index) });
                }
            }
            Guard::StickLimit(i, sign) => {
                let sigma = slip_direction(sign);
                st.bearings[i] = Bearing::Slipping(sigma);
                self.events.push(Event { time: t, kind: EventKind::Slip(rope.sheaves[i].bearing, sigma) });
            }
            Guard::ChordEnd { through } => {
                rope.leave_chord(st, psi, through)?;
                for (i, sh) in rope.sheaves.iter().enumerate() {
                    if let (true, Bearing::Slipping(sigma)) = (rope.has_friction(i), st.bearings[i]) {
                        self.events.push(Event { time: t, kind: EventKind::Slip(sh.bearing, sigma) });
                    }
                }
            }
        }
        match g {
            Guard::StickLimit(i, _) => rope.refresh_sheave(st, i, friction)?,
            Guard::ChordEnd { .. } => {}
            _ => rope.refresh(st, friction)?,
        }
        self.coefficients = None;
        Ok(())
    }

    /// Bring every rope's switch states in line with psi and the direction it moves in
    /// (`rate`, or `accel` when the rate is zero): apply every guard that is negative, or
    /// zero and about to turn negative, and stick every slipping sheave that would turn
    /// against its direction.
    /// `only`: the one rope that can be out of line (all when `None`).
    fn resolve(&mut self, psi: f64, rate: f64, accel: f64, t: f64, only: Option<usize>) -> Result<(), LinearError> {
        let dir = direction(rate, accel, self.options.time_tolerance);
        let psi_tol = rate.abs() * self.options.time_tolerance;
        let model = self.model.clone();
        for r in 0..self.ropes.len() {
            if only.is_some_and(|o| o != r) {
                continue;
            }
            let limit = 8 * (model.ropes[r].sheaves.len() + 2);
            let mut changed = 0;
            // Whether every guard but those the re-solved sheaves reach is known to hold at
            // this psi in this direction: after a switch at a level (`only`), or once a
            // check of the whole rope found none violated (a stick since then re-solved
            // only its run).
            let mut others_hold = only.is_some();
            'again: loop {
                if changed > limit {
                    return Err(self.inconsistent(r, psi));
                }
                let st = &self.ropes[r];
                // A rope taken up within the time tolerance short of its taut level has
                // every tension a little below zero, and with friction every stick limit
                // kappa N - |lambda| below zero too: no stick or slip is consistent there, and
                // with plain-bearing friction (coefficient 0.5 against the rolling bearings'
                // 0.0011) a sheave was stuck and slipped between its two limits without end.
                // Its switch states are resolved at the level (psi = 0, total elongation
                // zero), where the problem is homogeneous in psi and the directions alone
                // decide; the sheaves it sticks are held where they are there, within the
                // tolerance of where they are now.
                let psi = if self.options.friction && st.taken_up && model.ropes[r].total_a * psi < 0.0 { 0.0 } else { psi };
                if let Some(g) = st.first_violated(psi, psi_tol, dir, self.options.slack, others_hold) {
                    self.switch(r, g, psi, t)?;
                    changed += 1;
                    continue 'again;
                }
                others_hold = true;
                if self.options.friction && !st.slack {
                    // A rope slipping all over that turns takes its chord instead of the
                    // cascade of sticks and slips (the chord friction mode).
                    let rope = &model.ropes[r];
                    let chords = self.options.friction_mode == FrictionMode::Chord;
                    if chords && rope.turns_onto_chord(st, dir) {
                        rope.enter_chord(&mut self.ropes[r], psi, dir)?;
                        for (i, sh) in rope.sheaves.iter().enumerate() {
                            if rope.has_friction(i) {
                                self.events.push(Event { time: t, kind: EventKind::Stick(sh.bearing) });
                            }
                        }
                        self.coefficients = None;
                        // Consistent on the chord as it enters ([`Rope::enter_chord`]).
                        break;
                    }
                    // One slipping sheave that would turn against its direction sticks; the
                    // others are checked again in the new state (sticking one can leave the
                    // next consistently slipping, and then it does not stop).
                    let range = if only.is_some() { st.touched_sheaves() } else { 0..st.bearings.len() };
                    let turned = |i: &usize| rope.turns_against(st, *i, dir);
                    // Slipping all over as a chord ends, in the direction psi moves: every
                    // sheave turns its way (the cascade that found the state checked it).
                    let slips_onward = chords && dir != 0.0 && rope.full_slip_direction(st) == Some(dir);
                    let found = if st.may_turn_against() && !slips_onward { range.clone().find(turned) } else { None };
                    if let Some(i) = found {
                        let st = &mut self.ropes[r];
                        st.alpha_fixed[i] = st.alpha(i, psi);
                        st.bearings[i] = Bearing::Stuck;
                        self.events.push(Event { time: t, kind: EventKind::Stick(rope.sheaves[i].bearing) });
                        rope.refresh_sheave(st, i, true)?;
                        self.coefficients = None;
                        changed += 1;
                        continue 'again;
                    }
                }
                break;
            }
            model.ropes[r].settle(&mut self.ropes[r], self.options.friction);
        }
        Ok(())
    }
}

/// The fraction of the time tolerance to which turns of psi (zeros of psi') are located.
const TURN_TOLERANCE: f64 = 1e-3;

/// At most this many pieces between inflections are walked in one stretch between
/// switches (some 3e5 s for Audacia's stiffest set, 1.7e6 s for its base set, where the
/// stinger oscillates: without damping, or with modal damping; the base set's default
/// viscous damping overdamps it, and an overdamped stretch has no half-periods to walk).
const MAX_PIECES_PER_STRETCH: usize = 1_000_000;

/// Whether psi is within the turn tolerance (`tol` times [`TURN_TOLERANCE`]) of a turn: its
/// rate `rate` is smaller than its second derivative `accel` times that (a turn located to
/// that tolerance can leave either sign of psi' behind it). Not the time tolerance itself:
/// that counted a turn up to 10 ms ahead as passed, and where the step ended before it, the
/// walk saw a sign change of psi' that was not there and stopped at a "turn" every 5 us
/// (Audacia's `adjusted` set, friction 0.05, twice the bench sea).
fn is_near_turn(rate: f64, accel: f64, tol: f64) -> bool {
    accel != 0.0 && rate.abs() <= accel.abs() * tol * TURN_TOLERANCE
}

/// The direction (+1, -1, or 0 at rest) psi moves in from an instant where its rate is
/// `rate` and its second derivative `accel`: the rate's, except within the turn tolerance
/// of a turn ([`is_near_turn`]), where it is the way psi'' points. The walk, the fast path,
/// the level search and [`QuasiStaticPropagator::resolve`] all take the direction by this
/// one rule: when one of them takes the raw rate while another turns with psi'', a sheave
/// is stuck for one direction and slips for the other at the same instant, again and again
/// (chattering; with a time tolerance of 10 ms on Audacia's `base` set it did).
fn direction(rate: f64, accel: f64, tol: f64) -> f64 {
    if is_near_turn(rate, accel, tol) {
        accel.signum()
    } else if rate != 0.0 {
        rate.signum()
    } else {
        0.0
    }
}
