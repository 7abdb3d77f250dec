//! [`HybridPropagator`]: the switching model advanced over communication steps.

use std::collections::HashMap;
use std::sync::Arc;

use nalgebra::DVector;
use num_complex::Complex64;

use super::pattern::{Bearing, Pattern, PatternSystem, RowKind};
use super::search::Interval;
use super::{Event, EventKind, HybridModel, HybridOptions, N_U};
use crate::LinearError;

/// Patterns whose decomposition is kept; the cache is emptied when it would grow beyond.
pub const PATTERN_CACHE_CAPACITY: usize = 256;

/// Exact propagation of the slack/friction model with inputs linear over each step (the
/// same contract as [`crate::Propagator::step`]). State: q [rad], qd [rad/s] of every DOF;
/// a stuck sheave keeps its q and has qd = 0.
#[derive(Debug, Clone)]
pub struct HybridPropagator {
    model: Arc<HybridModel>,
    options: HybridOptions,
    q: DVector<f64>,
    qd: DVector<f64>,
    pattern: Pattern,
    cache: HashMap<Pattern, Arc<PatternSystem>>,
    events: Vec<Event>,
    peak: (f64, usize),
    /// When `peak` was reached, from the last step's start [s].
    peak_time: f64,
    patterns_built: usize,
}

impl HybridPropagator {
    /// A propagator at q = qd = 0 with every segment taut and every bearing stuck (but those
    /// without a friction moment, which turn freely).
    pub fn new(model: Arc<HybridModel>, options: HybridOptions) -> Result<Self, LinearError> {
        options.check()?;
        if options.friction && options.friction_mode != super::FrictionMode::Exact {
            return Err(LinearError::ChordMode("it needs quasi-static sheaves; the full switching model (sheave inertia) follows friction exactly".into()));
        }
        let n = model.n;
        let pattern = Pattern::at_rest(&model, &options);
        Ok(HybridPropagator {
            model,
            options,
            q: DVector::zeros(n),
            qd: DVector::zeros(n),
            pattern,
            cache: HashMap::new(),
            events: Vec::new(),
            peak: (f64::NAN, 0),
            peak_time: 0.0,
            patterns_built: 0,
        })
    }

    /// Set the state; the switch states are re-derived from it for input `u` (a segment
    /// with negative elastic elongation is slack, a sheave at rest is stuck unless it has no
    /// friction moment, a moving one slips in its direction of motion).
    pub fn set_state(&mut self, q: &DVector<f64>, qd: &DVector<f64>, u: &[f64; N_U]) -> Result<(), LinearError> {
        let n = self.model.n;
        if q.len() != n || qd.len() != n {
            return Err(LinearError::Dimension(format!("state of {}/{} entries for {n} DOFs", q.len(), qd.len())));
        }
        crate::finite("q", q.as_slice())?;
        crate::finite("qd", qd.as_slice())?;
        self.q = q.clone();
        self.qd = qd.clone();
        let uv = DVector::from_column_slice(u);
        for (j, seg) in self.model.segments.iter().enumerate() {
            let e = seg.row.q.dot(q) + seg.elastic_u.dot(&uv);
            self.pattern.slack[j] = self.options.slack && e < 0.0;
        }
        if self.options.friction {
            for (i, b) in self.model.bearings.iter().enumerate() {
                let v = qd[b.dof];
                self.pattern.bearings[i] = if v == 0.0 { b.at_rest() } else { Bearing::Slipping(if v > 0.0 { 1 } else { -1 }) };
            }
        }
        (self.peak, self.peak_time) = (self.max_tension(u), 0.0);
        Ok(())
    }

    /// Put back a state exactly as [`HybridPropagator::q`], [`HybridPropagator::qd`] and
    /// [`HybridPropagator::pattern`] gave it (a saved state): unlike
    /// [`HybridPropagator::set_state`] the switch states are taken as given, not re-derived
    /// (right after a switch a guard may sit within the time tolerance of zero). The
    /// pattern must fit the model and the options (no slack segment without `slack`,
    /// bearings only with `friction`); the last step's events and peak are forgotten.
    pub fn restore_state(&mut self, q: &DVector<f64>, qd: &DVector<f64>, pattern: Pattern) -> Result<(), LinearError> {
        let n = self.model.n;
        if q.len() != n || qd.len() != n {
            return Err(LinearError::Dimension(format!("state of {}/{} entries for {n} DOFs", q.len(), qd.len())));
        }
        crate::finite("q", q.as_slice())?;
        crate::finite("qd", qd.as_slice())?;
        let n_bearings = if self.options.friction { self.model.bearings.len() } else { 0 };
        if pattern.slack.len() != self.model.segments.len() || pattern.bearings.len() != n_bearings {
            return Err(LinearError::Dimension(format!(
                "a pattern of {} segments and {} bearings for {} segments and {n_bearings} bearings",
                pattern.slack.len(),
                pattern.bearings.len(),
                self.model.segments.len()
            )));
        }
        if !self.options.slack && pattern.slack.iter().any(|&s| s) {
            return Err(LinearError::Numerical("a slack segment in a pattern with the slack option off".into()));
        }
        if pattern.bearings.iter().any(|b| matches!(b, Bearing::Slipping(s) if s.abs() != 1)) {
            return Err(LinearError::Numerical("a slipping bearing with a direction other than +1 or -1".into()));
        }
        self.q = q.clone();
        self.qd = qd.clone();
        self.pattern = pattern;
        self.events.clear();
        (self.peak, self.peak_time) = ((f64::NAN, 0), 0.0);
        Ok(())
    }

    pub fn q(&self) -> &DVector<f64> {
        &self.q
    }

    pub fn qd(&self) -> &DVector<f64> {
        &self.qd
    }

    pub fn pattern(&self) -> &Pattern {
        &self.pattern
    }

    pub fn options(&self) -> &HybridOptions {
        &self.options
    }

    /// Segment `j`'s name, as the model's output rows give it.
    pub fn segment_name(&self, j: usize) -> &str {
        self.model.segment_name(j)
    }

    /// The switches of the last step, in time order.
    pub fn last_events(&self) -> &[Event] {
        &self.events
    }

    /// The largest segment tension [N] during the last step and the segment it was in.
    pub fn last_peak_tension(&self) -> (f64, usize) {
        self.peak
    }

    /// When [`Self::last_peak_tension`] was reached, from the last step's start [s] (where
    /// the search found it: within `time_tolerance` of the instant of a tension within
    /// `peak_tolerance` of the true largest).
    pub fn last_peak_time(&self) -> f64 {
        self.peak_time
    }

    /// How many pattern systems have been decomposed so far (each new combination of
    /// switch states costs one eigendecomposition; this is what a run's time depends on).
    pub fn patterns_built(&self) -> usize {
        self.patterns_built
    }

    /// Every segment's tension [N] now (0 for a slack one).
    pub fn tensions(&self, u: &[f64; N_U]) -> Vec<f64> {
        let uv = DVector::from_column_slice(u);
        self.model
            .segments
            .iter()
            .zip(&self.pattern.slack)
            .map(|(s, &slack)| if slack { 0.0 } else { s.row.eval(&self.q, &self.qd, &uv) })
            .collect()
    }

    /// (largest tension [N], its segment) now.
    fn max_tension(&self, u: &[f64; N_U]) -> (f64, usize) {
        self.tensions(u).into_iter().enumerate().fold((f64::NEG_INFINITY, 0), |b, (j, t)| if t > b.0 { (t, j) } else { b })
    }

    fn system(&mut self, pattern: &Pattern) -> Result<Arc<PatternSystem>, LinearError> {
        if let Some(s) = self.cache.get(pattern) {
            return Ok(s.clone());
        }
        if self.cache.len() >= PATTERN_CACHE_CAPACITY {
            self.cache.clear();
        }
        let sys = Arc::new(PatternSystem::build(&self.model, pattern, &self.options)?);
        self.patterns_built += 1;
        self.cache.insert(pattern.clone(), sys.clone());
        Ok(sys)
    }

    /// Advance by `h` [s] with inputs `u(s) = u0 + s du`.
    pub fn step(&mut self, u0: &[f64; N_U], du: &[f64; N_U], h: f64) -> Result<(), LinearError> {
        if !(h > 0.0 && h.is_finite()) {
            return Err(LinearError::InvalidValue { name: "step size".into(), value: h, reason: "must be positive and finite".into() });
        }
        crate::finite("u0", u0)?;
        crate::finite("du", du)?;
        self.events.clear();
        (self.peak, self.peak_time) = (self.max_tension(u0), 0.0);
        let mut t = 0.0;
        let budget = std::cell::Cell::new(super::search::MAX_SEARCH_WORK_PER_STEP);
        let exhausted = |t: f64, events: usize| {
            LinearError::StepTooLong(format!(
                "the switch and peak searches of this step of {} s ran out of their bound of work in the stretch from {} s into it, after {events} switches (fast sheave modes near a switching level); take shorter steps",
                crate::Shown(h),
                crate::Shown(t)
            ))
        };
        loop {
            let pattern = self.pattern.clone();
            let sys = self.system(&pattern)?;
            let u_t = at(u0, du, t);
            let (w0, w1) = sys.extended_input(&u_t, du, &self.q);
            let iv = Interval::new(&sys, &self.q, &self.qd, w0, w1, &budget);
            let rest = h - t;
            let hit = iv.first_switch(rest, self.options.time_tolerance).map_err(|_| exhausted(t, self.events.len()))?;
            let t_end = hit.map_or(rest, |(te, _)| te);
            let peak = iv.peak_tension(t_end, self.options.peak_tolerance, self.options.time_tolerance).map_err(|_| exhausted(t, self.events.len()))?;
            if let Some((p, i, at)) = peak {
                if p > self.peak.0 {
                    if let RowKind::Tension(j) = sys.rows[i].kind {
                        (self.peak, self.peak_time) = ((p, j), t + at);
                    }
                }
            }
            let mut z = vec![Complex64::new(0.0, 0.0); sys.basis.lambda.len()];
            iv.z_at(t_end, &mut z);
            sys.write_state(&z, &mut self.q, &mut self.qd);
            let Some((te, row)) = hit else { break };
            t += te;
            if self.events.len() >= self.options.max_events_per_step {
                return Err(super::too_many_switches(&self.events, t, h, &self.options));
            }
            let kind = self.switch(sys.rows[row].kind, &at(u0, du, t))?;
            self.events.push(Event { time: t, kind });
            if !self.q.iter().chain(self.qd.iter()).all(|v| v.is_finite()) {
                return Err(LinearError::Numerical(format!("non-finite state after {kind:?} at {t} s")));
            }
        }
        Ok(())
    }

    /// Apply the switch that guard `kind` asks for; returns what happened.
    fn switch(&mut self, kind: RowKind, u: &[f64; N_U]) -> Result<EventKind, LinearError> {
        Ok(match kind {
            RowKind::Segment(j) => {
                self.pattern.slack[j] = !self.pattern.slack[j];
                if self.pattern.slack[j] {
                    EventKind::Slack(j)
                } else {
                    EventKind::Taut(j)
                }
            }
            RowKind::Velocity(i) => {
                // Came to rest: stick if static friction can hold it, else reverse.
                let dof = self.model.bearings[i].dof;
                self.qd[dof] = 0.0;
                let mut trial = self.pattern.clone();
                trial.bearings[i] = Bearing::Stuck;
                let sys = self.system(&trial)?;
                let (w0, _) = sys.extended_input(u, &[0.0; N_U], &self.q);
                let mut limits = [0.0; 2];
                for row in &sys.rows[..sys.n_guards] {
                    if let RowKind::StickLimit(b, sign) = row.kind {
                        if b == i {
                            limits[usize::from(sign < 0.0)] = sys.row_at(row, &self.q, &self.qd, &w0);
                        }
                    }
                }
                // limits = [kappa N - lambda, kappa N + lambda].
                if limits[0] >= 0.0 && limits[1] >= 0.0 {
                    self.pattern = trial;
                    EventKind::Stick(i)
                } else {
                    let sigma = if limits[0] < 0.0 { -1 } else { 1 };
                    self.pattern.bearings[i] = Bearing::Slipping(sigma);
                    EventKind::Slip(i, sigma)
                }
            }
            RowKind::StickLimit(i, sign) => {
                // lambda beyond +kappa N: the rope drives the sheave negative, and vice versa.
                let sigma = if sign > 0.0 { -1 } else { 1 };
                self.pattern.bearings[i] = Bearing::Slipping(sigma);
                EventKind::Slip(i, sigma)
            }
            RowKind::Tension(_) => return Err(LinearError::Numerical("a tension row was taken for a guard".into())),
        })
    }
}

fn at(u0: &[f64; N_U], du: &[f64; N_U], t: f64) -> [f64; N_U] {
    std::array::from_fn(|c| u0[c] + t * du[c])
}
