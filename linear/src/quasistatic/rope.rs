//! One rope (a chain of segments over sheaves) with quasi-static sheaves: its switch
//! states, the sheave angles they imply, and its guards as affine functions of the
//! relative stinger rotation psi = phi - pitch.
//!
//! Segments and sheaves are numbered along the rope: segment j runs from sheave j - 1 to
//! sheave j (segment 0 starts at the winch, the last ends at the dead end), so a sheave's
//! moment balance involves its two neighbours only and the balances of the free sheaves
//! form a tridiagonal system (a stuck sheave's row is `alpha_i = alpha_fixed`).

use crate::hybrid::Bearing;
use crate::LinearError;

/// One segment of a rope: `e = a psi + g_prev alpha_(j-1) + g_next alpha_j` [m], `T = k e`.
#[derive(Debug, Clone)]
pub(crate) struct RopeSegment {
    /// Index into the model's segments.
    pub index: usize,
    pub k: f64,
    /// Elongation per radian of psi [m/rad].
    pub a: f64,
    /// Elongation per radian of the sheave before it and the one after it [m/rad] (0 at
    /// the winch and the dead end).
    pub g_prev: f64,
    pub g_next: f64,
}

/// One sheave of a rope (between segments i and i + 1).
#[derive(Debug, Clone)]
pub(crate) struct RopeSheave {
    /// Index into q.
    pub dof: usize,
    /// Index into the model's bearings (sheave contacts), as events name it.
    pub bearing: usize,
    /// Friction moment per newton of radial tension sum [m].
    pub kappa: f64,
    /// Spin inertia [kg m^2] and viscous damping [N m s/rad] of the sheave's DOF.
    pub inertia: f64,
    pub damping: f64,
}

/// The fixed data of a rope: `segments.len() == sheaves.len() + 1`.
#[derive(Debug, Clone)]
pub(crate) struct Rope {
    pub segments: Vec<RopeSegment>,
    pub sheaves: Vec<RopeSheave>,
    /// Total elongation per radian of psi, `sum a` (the sheave terms telescope away).
    pub total_a: f64,
    /// `alpha = s psi` of a frictionless taut rope (where a slack rope's sheaves are put
    /// when it takes load again: unloaded, they turned freely).
    pub frictionless_s: Vec<f64>,
}

/// What a guard protects; a guard `c1 psi + c0` must stay >= 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Guard {
    /// A taut segment's tension (local index).
    Tension(usize),
    /// A slack rope's total elongation, negated (it stays slack while that is >= 0).
    Taut,
    /// A stuck sheave (local index): `kappa N - sign lambda`, sign +1 or -1.
    StickLimit(usize, f64),
}

/// A rope's switch state and what follows from it.
#[derive(Debug, Clone)]
pub(crate) struct RopeState {
    pub slack: bool,
    /// One per sheave; all `Slipping` (the direction unused) when friction is off.
    pub bearings: Vec<Bearing>,
    /// The angle of every stuck sheave (and the last angle of the others).
    pub alpha_fixed: Vec<f64>,
    /// `alpha_i = s_i psi + t_i` for every sheave in this state.
    pub s: Vec<f64>,
    pub t: Vec<f64>,
    /// `T_j = tau_j psi + tau0_j` per segment (zero when slack).
    pub tau: Vec<f64>,
    pub tau0: Vec<f64>,
    /// The rope's generalised force on the stinger is `-(stiffness psi + offset)` [N m];
    /// its free sheaves add `inertia psi''` and `damping psi'`.
    pub stiffness: f64,
    pub offset: f64,
    pub inertia: f64,
    pub damping: f64,
    /// (guard, c1, c0).
    pub guards: Vec<(Guard, f64, f64)>,
    /// [`RopeState::thresholds`] with and without the slack guards.
    levels: [Levels; 2],
    /// Scratch of the tridiagonal solve.
    scratch: Vec<f64>,
}

type Levels = ((f64, Option<Guard>), (f64, Option<Guard>));

const NO_LEVELS: Levels = ((f64::INFINITY, None), (f64::NEG_INFINITY, None));

impl Rope {
    /// Put the frictionless positions in place (after the rope is built).
    pub fn with_frictionless_positions(mut self) -> Result<Self, LinearError> {
        let n = self.sheaves.len();
        let st = self.state(false, vec![Bearing::Slipping(1); n], vec![0.0; n], false)?;
        self.frictionless_s = st.s;
        Ok(self)
    }

    /// The state for these switch states (angles of stuck sheaves in `alpha_fixed`).
    pub fn state(&self, slack: bool, bearings: Vec<Bearing>, alpha_fixed: Vec<f64>, friction: bool) -> Result<RopeState, LinearError> {
        let (n_seg, n_sh) = (self.segments.len(), self.sheaves.len());
        let mut st = RopeState {
            slack,
            bearings,
            alpha_fixed,
            s: vec![0.0; n_sh],
            t: vec![0.0; n_sh],
            tau: vec![0.0; n_seg],
            tau0: vec![0.0; n_seg],
            stiffness: 0.0,
            offset: 0.0,
            inertia: 0.0,
            damping: 0.0,
            guards: Vec::with_capacity(n_seg + 2 * n_sh),
            levels: [NO_LEVELS; 2],
            scratch: vec![0.0; 3 * n_sh],
        };
        self.refresh(&mut st, friction)?;
        Ok(st)
    }

    /// Recompute everything in `st` that follows from its switch states.
    pub fn refresh(&self, st: &mut RopeState, friction: bool) -> Result<(), LinearError> {
        let n = self.sheaves.len();
        st.guards.clear();
        (st.stiffness, st.offset, st.inertia, st.damping) = (0.0, 0.0, 0.0, 0.0);
        if st.slack {
            st.s.iter_mut().for_each(|v| *v = 0.0);
            st.t.copy_from_slice(&st.alpha_fixed);
            st.tau.iter_mut().for_each(|v| *v = 0.0);
            st.tau0.iter_mut().for_each(|v| *v = 0.0);
            st.guards.push((Guard::Taut, -self.total_a, 0.0));
            st.find_levels();
            return Ok(());
        }
        let free = |i: usize| !friction || st.bearings[i] != Bearing::Stuck;
        // Row i: lower alpha_(i-1) + diag alpha_i + upper alpha_(i+1) = r_psi psi + r_0.
        // A free sheave's balance sum_j w_ij T_j = 0 over its segments j = i, i + 1, with
        // w = g plus, for a slipping bearing, sigma kappa (eq. 7.51-7.53; module docs).
        let (cp, rest) = st.scratch.split_at_mut(n);
        let (dp_psi, dp_0) = rest.split_at_mut(n);
        let mut prev = (0.0, 0.0, 0.0); // (c', d'_psi, d'_0) of row i - 1 (Thomas algorithm)
        for i in 0..n {
            let (lower, diag, upper, r_psi, r_0) = if free(i) {
                let slip = match st.bearings[i] {
                    Bearing::Slipping(sigma) if friction => f64::from(sigma) * self.sheaves[i].kappa,
                    _ => 0.0,
                };
                let (sa, sb) = (&self.segments[i], &self.segments[i + 1]);
                let (wa, wb) = ((sa.g_next + slip) * sa.k, (sb.g_prev + slip) * sb.k);
                let (mut lower, mut upper) = (wa * sa.g_prev, wb * sb.g_next);
                let diag = wa * sa.g_next + wb * sb.g_prev;
                let (r_psi, mut r_0) = (-(wa * sa.a + wb * sb.a), 0.0);
                // A stuck neighbour's angle is known: move it to the right-hand side.
                if i > 0 && !free(i - 1) {
                    r_0 -= lower * st.alpha_fixed[i - 1];
                    lower = 0.0;
                }
                if i + 1 < n && !free(i + 1) {
                    r_0 -= upper * st.alpha_fixed[i + 1];
                    upper = 0.0;
                }
                (lower, diag, upper, r_psi, r_0)
            } else {
                (0.0, 1.0, 0.0, 0.0, st.alpha_fixed[i])
            };
            let denom = diag - lower * prev.0;
            if !denom.is_finite() || denom.abs() <= 1e-300 {
                return Err(LinearError::Numerical("the sheaves of a rope have no unique quasi-static position (a sheave without taut rope on it?)".into()));
            }
            cp[i] = upper / denom;
            dp_psi[i] = (r_psi - lower * prev.1) / denom;
            dp_0[i] = (r_0 - lower * prev.2) / denom;
            prev = (cp[i], dp_psi[i], dp_0[i]);
        }
        for i in (0..n).rev() {
            let (next_s, next_t) = if i + 1 < n { (st.s[i + 1], st.t[i + 1]) } else { (0.0, 0.0) };
            st.s[i] = dp_psi[i] - cp[i] * next_s;
            st.t[i] = dp_0[i] - cp[i] * next_t;
        }
        for (j, seg) in self.segments.iter().enumerate() {
            let (mut e1, mut e0) = (seg.a, 0.0);
            if j > 0 {
                e1 += seg.g_prev * st.s[j - 1];
                e0 += seg.g_prev * st.t[j - 1];
            }
            if j < n {
                e1 += seg.g_next * st.s[j];
                e0 += seg.g_next * st.t[j];
            }
            st.tau[j] = seg.k * e1;
            st.tau0[j] = seg.k * e0;
            st.stiffness += seg.a * st.tau[j];
            st.offset += seg.a * st.tau0[j];
            st.guards.push((Guard::Tension(j), st.tau[j], st.tau0[j]));
        }
        for (i, sh) in self.sheaves.iter().enumerate() {
            if free(i) {
                st.inertia += sh.inertia * st.s[i] * st.s[i];
                st.damping += sh.damping * st.s[i] * st.s[i];
            } else {
                // lambda = g T of its two segments (the moment the bearing holds), N = T_a + T_b.
                let (sa, sb) = (&self.segments[i], &self.segments[i + 1]);
                let l1 = sa.g_next * st.tau[i] + sb.g_prev * st.tau[i + 1];
                let l0 = sa.g_next * st.tau0[i] + sb.g_prev * st.tau0[i + 1];
                let (n1, n0) = (st.tau[i] + st.tau[i + 1], st.tau0[i] + st.tau0[i + 1]);
                for sign in [1.0, -1.0] {
                    st.guards.push((Guard::StickLimit(i, sign), sh.kappa * n1 - sign * l1, sh.kappa * n0 - sign * l0));
                }
            }
        }
        st.find_levels();
        Ok(())
    }
}

impl RopeState {
    fn find_levels(&mut self) {
        self.levels = [NO_LEVELS; 2];
        for &(g, c1, c0) in &self.guards {
            if c1 == 0.0 {
                continue;
            }
            let root = -c0 / c1;
            let with_slack = [true, !matches!(g, Guard::Tension(_) | Guard::Taut)];
            for (levels, counts) in self.levels.iter_mut().zip(with_slack) {
                if !counts {
                    continue;
                }
                if c1 < 0.0 && root < levels.0 .0 {
                    levels.0 = (root, Some(g));
                } else if c1 > 0.0 && root > levels.1 .0 {
                    levels.1 = (root, Some(g));
                }
            }
        }
    }

    /// Sheave i's angle at psi.
    pub fn alpha(&self, i: usize, psi: f64) -> f64 {
        self.s[i] * psi + self.t[i]
    }

    /// Segment tensions at psi [N].
    pub fn tension(&self, j: usize, psi: f64) -> f64 {
        self.tau[j] * psi + self.tau0[j]
    }

    /// The nearest levels of psi above and below the present one where a guard turns
    /// negative: (up, its guard), (down, its guard); infinite when none. Every guard holds
    /// now, so these bracket the present psi (to rounding: the caller clamps). Slack
    /// guards count only with `slack` on.
    pub fn thresholds(&self, slack: bool) -> ((f64, Option<Guard>), (f64, Option<Guard>)) {
        if slack { self.levels[0] } else { self.levels[1] }
    }
}
