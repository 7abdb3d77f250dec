//! One rope (a chain of segments over sheaves) with quasi-static sheaves: its switch
//! states, the sheave angles they imply, and its guards as affine functions of the
//! relative stinger rotation psi = phi - pitch.

use nalgebra::DMatrix;

use crate::hybrid::Bearing;
use crate::LinearError;

/// One segment of a rope: `e = a psi + sum_i g_i alpha_i` [m], `T = k e` [N].
#[derive(Debug, Clone)]
pub(crate) struct RopeSegment {
    /// Index into the model's segments.
    pub index: usize,
    pub k: f64,
    /// Elongation per radian of psi [m/rad].
    pub a: f64,
    /// (local sheave, elongation per radian of its alpha [m/rad]).
    pub g: Vec<(usize, f64)>,
}

/// One sheave of a rope.
#[derive(Debug, Clone)]
pub(crate) struct RopeSheave {
    /// Index into q.
    pub dof: usize,
    /// Index into the model's bearings (sheave contacts), as events name it.
    pub bearing: usize,
    /// Local indices of the segments on either side (for the radial load N).
    pub sides: [usize; 2],
    /// Friction moment per newton of radial tension sum [m] (0 when friction is off).
    pub kappa: f64,
    /// Spin inertia [kg m^2] and viscous damping [N m s/rad] of the sheave's DOF.
    pub inertia: f64,
    pub damping: f64,
}

/// The fixed data of a rope.
#[derive(Debug, Clone)]
pub(crate) struct Rope {
    pub segments: Vec<RopeSegment>,
    pub sheaves: Vec<RopeSheave>,
    /// Total elongation per radian of psi, `sum a` (the sheave terms telescope away).
    pub total_a: f64,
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
    /// its sheaves add `inertia psi''` and `damping psi'`.
    pub stiffness: f64,
    pub offset: f64,
    pub inertia: f64,
    pub damping: f64,
    /// (guard, c1, c0).
    pub guards: Vec<(Guard, f64, f64)>,
}

impl Rope {
    /// The state for these switch states (sheave angles of stuck sheaves in `alpha_fixed`).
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
            guards: Vec::new(),
        };
        if slack {
            st.t.clone_from(&st.alpha_fixed);
            // Slack while the total elongation is negative: the guard is -E.
            st.guards.push((Guard::Taut, -self.total_a, 0.0));
            return Ok(st);
        }
        // The free sheaves: all without friction, the slipping ones with it.
        let free: Vec<usize> = (0..n_sh).filter(|&i| !friction || st.bearings[i] != Bearing::Stuck).collect();
        let mut local = vec![usize::MAX; n_sh];
        for (f, &i) in free.iter().enumerate() {
            local[i] = f;
        }
        // Moment balance of free sheave i: sum_j w_ij T_j = 0 with w_ij = g_ji plus, for a
        // slipping bearing, sigma kappa on its two sides (eq. 7.51-7.53; model docs).
        let nf = free.len();
        let mut a = DMatrix::<f64>::zeros(nf, nf);
        let mut rhs = DMatrix::<f64>::zeros(nf, 2);
        for (f, &i) in free.iter().enumerate() {
            let sh = &self.sheaves[i];
            let slip = match st.bearings[i] {
                Bearing::Slipping(sigma) if friction => f64::from(sigma) * sh.kappa,
                _ => 0.0,
            };
            for (j, seg) in self.segments.iter().enumerate() {
                let mut w: f64 = seg.g.iter().filter(|(l, _)| *l == i).map(|(_, g)| g).sum();
                if sh.sides.contains(&j) {
                    w += slip;
                }
                if w == 0.0 {
                    continue;
                }
                let wk = w * seg.k;
                rhs[(f, 0)] -= wk * seg.a;
                for &(l, g) in &seg.g {
                    if local[l] != usize::MAX {
                        a[(f, local[l])] += wk * g;
                    } else {
                        rhs[(f, 1)] -= wk * g * st.alpha_fixed[l];
                    }
                }
            }
        }
        if nf > 0 {
            let sol = a.lu().solve(&rhs).ok_or_else(|| {
                LinearError::Numerical("the sheaves of a rope have no unique quasi-static position (a sheave without taut rope on it?)".into())
            })?;
            for (f, &i) in free.iter().enumerate() {
                st.s[i] = sol[(f, 0)];
                st.t[i] = sol[(f, 1)];
            }
        }
        for i in 0..n_sh {
            if local[i] == usize::MAX {
                st.t[i] = st.alpha_fixed[i];
            }
        }
        for (j, seg) in self.segments.iter().enumerate() {
            let (mut e1, mut e0) = (seg.a, 0.0);
            for &(l, g) in &seg.g {
                e1 += g * st.s[l];
                e0 += g * st.t[l];
            }
            st.tau[j] = seg.k * e1;
            st.tau0[j] = seg.k * e0;
            st.stiffness += seg.a * st.tau[j];
            st.offset += seg.a * st.tau0[j];
            st.guards.push((Guard::Tension(j), st.tau[j], st.tau0[j]));
        }
        for &i in &free {
            let sh = &self.sheaves[i];
            st.inertia += sh.inertia * st.s[i] * st.s[i];
            st.damping += sh.damping * st.s[i] * st.s[i];
        }
        if friction {
            for (i, sh) in self.sheaves.iter().enumerate() {
                if st.bearings[i] != Bearing::Stuck {
                    continue;
                }
                // lambda = sum_j g_ji T_j (the rope's moment the bearing must hold), N = T_a + T_b.
                let (mut l1, mut l0) = (0.0, 0.0);
                for (j, seg) in self.segments.iter().enumerate() {
                    for &(l, g) in &seg.g {
                        if l == i {
                            l1 += g * st.tau[j];
                            l0 += g * st.tau0[j];
                        }
                    }
                }
                let n1 = st.tau[sh.sides[0]] + st.tau[sh.sides[1]];
                let n0 = st.tau0[sh.sides[0]] + st.tau0[sh.sides[1]];
                for sign in [1.0, -1.0] {
                    st.guards.push((Guard::StickLimit(i, sign), sh.kappa * n1 - sign * l1, sh.kappa * n0 - sign * l0));
                }
            }
        }
        Ok(st)
    }

    /// Sheave angles with every bearing free and the rope taut at psi (the position a
    /// frictionless rope takes; where a slack rope's sheaves are put when it takes load).
    pub fn frictionless_alpha(&self, psi: f64) -> Result<Vec<f64>, LinearError> {
        let n = self.sheaves.len();
        let st = self.state(false, vec![Bearing::Slipping(1); n], vec![0.0; n], false)?;
        Ok((0..n).map(|i| st.s[i] * psi + st.t[i]).collect())
    }
}

impl RopeState {
    /// Sheave angles at psi.
    pub fn alpha(&self, psi: f64) -> impl Iterator<Item = f64> + '_ {
        self.s.iter().zip(&self.t).map(move |(s, t)| s * psi + t)
    }

    /// Segment tensions at psi [N].
    pub fn tension(&self, j: usize, psi: f64) -> f64 {
        self.tau[j] * psi + self.tau0[j]
    }

    /// The nearest psi above and below `psi` where a guard that holds now turns negative:
    /// (up, its guard), (down, its guard); infinite when none.
    /// Slack guards count only with `slack` on.
    pub fn thresholds(&self, psi: f64, slack: bool) -> ((f64, Option<Guard>), (f64, Option<Guard>)) {
        let mut up = (f64::INFINITY, None);
        let mut down = (f64::NEG_INFINITY, None);
        for &(g, c1, c0) in &self.guards {
            if c1 == 0.0 || (!slack && matches!(g, Guard::Tension(_) | Guard::Taut)) {
                continue;
            }
            let root = -c0 / c1;
            if c1 < 0.0 && root < up.0 {
                up = (root.max(psi), Some(g));
            } else if c1 > 0.0 && root > down.0 {
                down = (root.min(psi), Some(g));
            }
        }
        (up, down)
    }
}
