//! One rope (a chain of segments over sheaves) with quasi-static sheaves: its switch
//! states, the sheave angles they imply, and its guards as affine functions of the
//! relative stinger rotation psi = phi - pitch.
//!
//! Segments and sheaves are numbered along the rope: segment j runs from sheave j - 1 to
//! sheave j (segment 0 starts at the winch, the last ends at the dead end), so a sheave's
//! moment balance involves its two neighbours only and the balances of the free sheaves
//! form a tridiagonal system (a stuck sheave's row is `alpha_i = alpha_fixed`).

use std::sync::OnceLock;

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

/// One sheave's row of the tridiagonal balance for one slip direction:
/// `lower alpha_(i-1) + diag alpha_i + upper alpha_(i+1) = r_psi psi` (before stuck
/// neighbours move to the right-hand side).
#[derive(Debug, Clone, Copy, Default)]
struct BalanceRow {
    lower: f64,
    diag: f64,
    upper: f64,
    r_psi: f64,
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
    /// The rounding error of a sheave's rate per unit psi (`s`) [rad/rad], 1e-12 of the
    /// largest frictionless one: a slipping sheave whose `s` is smaller than this does not
    /// move with psi at all, whatever its sign says (a sheave whose neighbours' pulls
    /// balance can have `s = +-1e-16`).
    pub s_rounding: f64,
    /// Per sheave, its balance row slipping with sigma = -1, without friction, and with
    /// sigma = +1 (index sigma + 1): they depend on the rope only, so they are set up once.
    rows: Vec<[BalanceRow; 3]>,
    /// The solutions of runs of free sheaves ([`Rope::solve_run`]), filled as they are met.
    runs: RunTable,
    /// The two chords of the chord friction mode ([`Rope::chord_shapes`]), found when first
    /// asked for.
    chords: OnceLock<Result<[ChordShape; 2], String>>,
}

/// A rope following a chord in the chord friction mode
/// ([`crate::hybrid::FrictionMode::Chord`]): psi moves in `direction` (+1, -1) from
/// `psi_turn`, where the rope turned while slipping all over the other way, towards
/// `lambda psi_turn` ([`ChordShape::lambda`]), where it slips all over this way. Every
/// sheave angle is linear in psi in between; a turn of psi on the chord goes back along it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chord {
    pub direction: i8,
    /// psi where the chord starts [rad].
    pub psi_turn: f64,
}

/// A rope's chord for one direction of psi, the same for every turn: the rope is
/// homogeneous in psi (each tension is zero at psi = 0, each stick limit proportional to
/// the tensions), so the exact cascade from slipping all over one way to slipping all over
/// the other, and where it ends, scale with the psi of the turn.
#[derive(Debug, Clone)]
pub(crate) struct ChordShape {
    /// The bearings slipping all over with psi moving in the chord's direction (where it
    /// ends; where it starts, they slip as the other direction's chord ends).
    pub to: Vec<Bearing>,
    /// Where it ends, as a multiple of the psi it starts at (above 1 for a chord that loads
    /// the rope, below for one that unloads it).
    pub lambda: f64,
    /// The rope on this chord from psi_turn = [`Rope::load_direction`] (1 rad the way that
    /// loads it), settled; on any other chord of this direction it is this scaled by
    /// psi_turn ([`Rope::place_on_chord`]).
    on_chord: RopeState,
    /// The rope slipping all over as `to`, settled (homogeneous: the same at every psi).
    slipping: RopeState,
}

/// The slip direction of a stuck sheave whose stick limit with this sign was reached:
/// the moment beyond `+kappa N` drives it negative, beyond `-kappa N` positive.
pub(crate) fn slip_direction(sign: f64) -> i8 {
    if sign > 0.0 {
        -1
    } else {
        1
    }
}

/// Index of a direction of psi (+1, -1) into a rope's two chords.
fn chord_index(direction: f64) -> usize {
    usize::from(direction > 0.0)
}

/// The longest run of free sheaves whose solutions are kept: a run of `len` sheaves has
/// `2^len` combinations of slip directions, and its slot a table of that many entries.
/// Longer runs (ropes over more than 12 sheaves) are solved afresh at every visit.
const MAX_TABLED_RUN: usize = 12;

/// Per run of free sheaves (slot `first * n + last`), a table of its solutions indexed by
/// slip directions (bit k set for sheave `first + k` slipping in +1; the last entry for no
/// friction). A solution is a function of the rope alone, so the table belongs to the rope
/// and every state shares it: a saved state does not copy it, and a state reached switch by
/// switch and one restored from the same switch states read the same numbers.
#[derive(Clone)]
struct RunTable {
    slots: Vec<OnceLock<Box<[OnceLock<Box<[f64]>>]>>>,
}

impl std::fmt::Debug for RunTable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let filled = self.slots.iter().filter_map(OnceLock::get).map(|t| t.iter().filter(|e| e.get().is_some()).count()).sum::<usize>();
        write!(f, "RunTable({filled} solutions)")
    }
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
    /// An end of the chord a rope follows ([`Chord`]): the far one, where it slips all over
    /// in the chord's direction (`through`), or the one it started from.
    ChordEnd { through: bool },
}

/// A rope's switch state and what follows from it.
///
/// The guards sit at fixed places (one per segment's tension, two per sheave's stick
/// limit, the two ends of a chord, one for a slack rope's elongation), so that a switch of one sheave rewrites the
/// guards its neighbourhood holds and no others; a guard that does not apply is
/// `0 psi + infinity`.
#[derive(Debug, Clone)]
pub(crate) struct RopeState {
    pub slack: bool,
    /// Taken up since the last [`Rope::settle`]: its switch states are resolved at its taut
    /// level, where every tension is zero (the propagator's `resolve`).
    pub taken_up: bool,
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
    /// How many bearings with friction are slipping (friction on; 0 otherwise).
    n_slipping: usize,
    /// Whether any stick-limit guard can be live (a sheave stuck off a chord): true from a
    /// solve until the sums say otherwise, so that [`RopeState::first_violated`] can pass
    /// over the stick limits of a rope slipping all over or on a chord, where every one is
    /// `0 psi + infinity`.
    limits_live: bool,
    /// Settled and slipping all over as a chord ends: the direction psi moves in along that
    /// chord (+1, -1; the chord friction mode only, [`Rope::full_slip_direction`]).
    full_slip: Option<f64>,
    /// The four sums, `n_slipping` and the levels are out of date ([`Rope::settle`]).
    unsettled: bool,
    /// The sheaves re-solved since the last [`Rope::settle`] (first, last): only their
    /// segments' and neighbours' guards and their own directions can have changed.
    touched: Option<(usize, usize)>,
    /// Per guard place: `c1 psi + c0`.
    c1: Vec<f64>,
    c0: Vec<f64>,
    /// [`RopeState::thresholds`] with and without the slack guards.
    levels: [Levels; 2],
    /// Per entry of `levels`: every guard it covers holds strictly between its two levels
    /// (no negative guard that does not move with psi).
    bounded_by_levels: [bool; 2],
    /// The chord it follows (the chord friction mode; its bearings with friction are then
    /// all `Stuck`, `alpha_fixed` where it entered the chord).
    pub chord: Option<Chord>,
}

type Levels = ((f64, Option<Guard>), (f64, Option<Guard>));

const NO_LEVELS: Levels = ((f64::INFINITY, None), (f64::NEG_INFINITY, None));

impl Rope {
    /// The rope over these segments and sheaves, with its balance rows and frictionless
    /// positions set up.
    pub fn new(segments: Vec<RopeSegment>, sheaves: Vec<RopeSheave>) -> Result<Self, LinearError> {
        let total_a = segments.iter().map(|s| s.a).sum();
        // A free sheave's balance sum_j w_ij T_j = 0 over its segments j = i, i + 1, with
        // w = g plus, for a slipping bearing, sigma kappa (eq. 7.51-7.53; module docs).
        let rows = sheaves
            .iter()
            .enumerate()
            .map(|(i, sh)| {
                let (sa, sb) = (&segments[i], &segments[i + 1]);
                [-1.0, 0.0, 1.0].map(|sigma| {
                    let slip = sigma * sh.kappa;
                    let (wa, wb) = ((sa.g_next + slip) * sa.k, (sb.g_prev + slip) * sb.k);
                    BalanceRow { lower: wa * sa.g_prev, diag: wa * sa.g_next + wb * sb.g_prev, upper: wb * sb.g_next, r_psi: -(wa * sa.a + wb * sb.a) }
                })
            })
            .collect();
        let n = sheaves.len();
        let runs = RunTable { slots: (0..n * n).map(|_| OnceLock::new()).collect() };
        let mut rope = Rope { segments, sheaves, total_a, frictionless_s: Vec::new(), s_rounding: 0.0, rows, runs, chords: OnceLock::new() };
        let st = rope.state(false, vec![Bearing::Slipping(1); n], vec![0.0; n], false)?;
        rope.s_rounding = 1e-12 * st.s.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
        rope.frictionless_s = st.s;
        Ok(rope)
    }

    /// Whether sheave i's bearing has a friction moment at all. One the rope runs straight
    /// past (a wrap below [`crate::hybrid::STRAIGHT_WRAP`], so kappa = 0) has no radial load: it turns freely and never
    /// sticks, among neighbours that do (stuck at rest, its stick limit would be zero, and
    /// it slipped and stuck again at the same instant).
    pub fn has_friction(&self, i: usize) -> bool {
        self.sheaves[i].kappa > 0.0
    }

    /// Sheave i's bearing where the rope comes to rest: stuck with friction on, unless it
    /// has no friction moment ([`Rope::has_friction`]); slipping (its direction then
    /// immaterial) otherwise.
    pub fn bearing_at_rest(&self, i: usize, friction: bool) -> Bearing {
        if friction && self.has_friction(i) {
            Bearing::Stuck
        } else {
            Bearing::Slipping(1)
        }
    }

    /// The bearings of the whole rope at rest ([`Rope::bearing_at_rest`]).
    pub fn bearings_at_rest(&self, friction: bool) -> Vec<Bearing> {
        (0..self.sheaves.len()).map(|i| self.bearing_at_rest(i, friction)).collect()
    }

    /// The rope's two chords (index 0 for psi falling, 1 for psi rising), from three exact
    /// cascades at psi of 1 rad in the direction that loads the rope (slack off): from the
    /// frictionless position loaded until every bearing slips, unloaded from there until
    /// every bearing slips the other way, and loaded again (which must end where the first
    /// did). An error where a turn does not get through to slipping all over the other way
    /// (the rope unloads to zero tension first, or, stuck after unloading, no bearing slips
    /// however far it is loaded again: a friction too large for chords), so that the mode
    /// is refused at set-up instead of failing in a run.
    pub fn chord_shapes(&self) -> Result<&[ChordShape; 2], LinearError> {
        self.chords.get_or_init(|| self.chord_cascades()).as_ref().map_err(|e| LinearError::ChordMode(e.clone()))
    }

    /// The direction of psi that loads the rope (+1, -1): psi has this sign where it is taut.
    pub fn load_direction(&self) -> f64 {
        if self.total_a >= 0.0 {
            1.0
        } else {
            -1.0
        }
    }

    fn chord_cascades(&self) -> Result<[ChordShape; 2], String> {
        let load = self.load_direction();
        let error = |e: LinearError| e.to_string();
        let held_at = |s: &[f64]| self.state(false, self.bearings_at_rest(true), s.iter().map(|v| v * load).collect(), true).map_err(|e| e.to_string());
        let (loaded, _) = self.cascade(held_at(&self.frictionless_s)?, load, load)?;
        let (unloaded, psi_unloaded) = self.cascade(held_at(&loaded.s)?, load, -load)?;
        let (reloaded, psi_reloaded) = self.cascade(held_at(&unloaded.s)?, load, load)?;
        if reloaded.bearings != loaded.bearings {
            return Err(format!("loaded after unloading, the rope slips all over as {:?}, loaded from rest as {:?}: no one state to chord from", reloaded.bearings, loaded.bearings));
        }
        let shape = |from: &RopeState, to: &RopeState, psi_end: f64, direction: i8| -> Result<ChordShape, String> {
            let lambda = psi_end / load;
            if !(lambda > 0.0 && lambda.is_finite() && (lambda - 1.0).abs() > 1e-12) {
                return Err(format!("a turn ends at {lambda} times its psi: no chord"));
            }
            // alpha = S_from psi_turn at the start, S_to lambda psi_turn at the end.
            let s: Vec<f64> = from.s.iter().zip(&to.s).map(|(f, t)| (t * lambda - f) / (lambda - 1.0)).collect();
            let t: Vec<f64> = from.s.iter().zip(&to.s).map(|(f, t)| lambda * (f - t) / (lambda - 1.0)).collect();
            let on_chord = self.chord_state(&s, &t, lambda, Chord { direction, psi_turn: load }).map_err(error)?;
            // Solved afresh, as a restored state is, not switch by switch as the cascade got there.
            let slipping = self.state(false, to.bearings.clone(), vec![0.0; self.sheaves.len()], true).map_err(error)?;
            Ok(ChordShape { to: to.bearings.clone(), lambda, on_chord, slipping })
        };
        let unloading = shape(&loaded, &unloaded, psi_unloaded, -load as i8)?;
        let loading = shape(&unloaded, &reloaded, psi_reloaded, load as i8)?;
        // Index by the direction psi moves along the chord: unloading is against `load`.
        Ok(if load > 0.0 { [unloading, loading] } else { [loading, unloading] })
    }

    /// The exact cascade of rope state `st` as psi moves from `psi` in direction `dir`
    /// alone (slack off), until every bearing with friction slips: that state and its psi.
    fn cascade(&self, mut st: RopeState, mut psi: f64, dir: f64) -> Result<(RopeState, f64), String> {
        let n = self.sheaves.len();
        let with_friction = (0..n).filter(|&i| self.has_friction(i)).count();
        let start = psi;
        let error = |e: LinearError| e.to_string();
        for _ in 0..64 * (n + 2) {
            match st.first_violated(psi, 0.0, dir, false, false) {
                Some(Guard::StickLimit(i, sign)) => {
                    st.bearings[i] = Bearing::Slipping(slip_direction(sign));
                    self.refresh_sheave(&mut st, i, true).map_err(error)?;
                    continue;
                }
                Some(g) => return Err(format!("a turn's cascade met {g:?}")),
                None => {}
            }
            if let Some(i) = (0..n).find(|&i| self.turns_against(&st, i, dir)) {
                st.alpha_fixed[i] = st.alpha(i, psi);
                st.bearings[i] = Bearing::Stuck;
                self.refresh_sheave(&mut st, i, true).map_err(error)?;
                continue;
            }
            self.settle(&mut st, true);
            if st.n_slipping == with_friction {
                return Ok((st, psi));
            }
            let ((up, _), (down, _)) = st.thresholds(false);
            let next = if dir > 0.0 { up } else { down };
            let unloading = dir * start < 0.0;
            // With psi unloading the rope, no level ahead means one beyond psi = 0: slack first.
            if (unloading && !next.is_finite()) || (next.is_finite() && (0..st.tau.len()).any(|j| st.tension(j, next) <= 0.0)) {
                return Err("after a turn the rope unloads to zero tension before every bearing slips the other way: the friction is too large for a chord (the exact mode follows it)".into());
            }
            if !next.is_finite() {
                return Err("after a turn no bearing reaches its friction limit however far the rope is loaded: the friction is too large for a chord (the exact mode follows it)".into());
            }
            psi = next;
        }
        Err("a turn's cascade did not end".into())
    }

    /// The direction psi moves in (+1, -1) if this taut rope slips all over as one of its
    /// chords ends, off a chord (only then does a turn of psi start a chord): for a settled
    /// rope as its sums found it, in a cascade from its bearings.
    pub fn full_slip_direction(&self, st: &RopeState) -> Option<f64> {
        if !st.unsettled {
            return st.full_slip;
        }
        if st.slack || st.chord.is_some() {
            return None;
        }
        self.chord_end_of(self.chords.get()?.as_ref().ok()?, st)
    }

    /// Whether this rope, with psi now moving in `dir` (0 at rest), goes onto a chord: it
    /// slips all over the other way, as a chord ends (the chord mode's rule for a turn, both
    /// inside a step and at a communication point).
    pub fn turns_onto_chord(&self, st: &RopeState, dir: f64) -> bool {
        dir != 0.0 && self.full_slip_direction(st) == Some(-dir)
    }

    fn chord_end_of(&self, shapes: &[ChordShape; 2], st: &RopeState) -> Option<f64> {
        [-1.0, 1.0].into_iter().find(|&d| shapes[chord_index(d)].to == st.bearings)
    }

    /// Put this rope, slipping all over against `direction`, on the chord from psi in
    /// `direction`; its bearings with friction are stuck there (the chord holds the sheaves
    /// from here, not their stick limits). The rope is consistent on it at once: every
    /// tension is the slipping rope's, the chord's start is where psi is, moving away.
    pub fn enter_chord(&self, st: &mut RopeState, psi: f64, direction: f64) -> Result<(), LinearError> {
        for i in 0..self.sheaves.len() {
            st.alpha_fixed[i] = st.alpha(i, psi);
        }
        self.place_on_chord(st, Chord { direction: if direction > 0.0 { 1 } else { -1 }, psi_turn: psi })
    }

    /// Take this rope off its chord at an end (`through`: the far one) at psi, slipping all
    /// over as the chord has it there (its bearings then say how each slips).
    pub fn leave_chord(&self, st: &mut RopeState, psi: f64, through: bool) -> Result<(), LinearError> {
        let chord = st.chord.ok_or_else(|| LinearError::Numerical("a chord's end reached by a rope on no chord".into()))?;
        let d = f64::from(chord.direction);
        // Through: slipping all over in the chord's direction (its end); back: the other way,
        // as at its start (the end of the other direction's chord).
        let slipping = &self.chord_shapes()?[chord_index(if through { d } else { -d })].slipping;
        for i in 0..self.sheaves.len() {
            st.alpha_fixed[i] = st.alpha(i, psi);
        }
        st.copy_scaled(slipping, 1.0);
        st.full_slip = Some(if through { d } else { -d });
        Ok(())
    }

    /// The rope on a chord, from scratch (for [`ChordShape::on_chord`]): every sheave at
    /// `alpha = s psi + t psi_turn`, the segments' tensions that follow, no stick limit, and
    /// the chord's two ends as guards.
    fn chord_state(&self, s: &[f64], t: &[f64], lambda: f64, chord: Chord) -> Result<RopeState, LinearError> {
        let n = self.sheaves.len();
        let alpha = (0..n).map(|i| (s[i] + t[i]) * chord.psi_turn).collect();
        let mut st = self.state(false, self.bearings_at_rest(true), alpha, true)?;
        st.chord = Some(chord);
        let taut = st.c1.len() - 1;
        for i in 0..n {
            (st.s[i], st.t[i]) = (s[i], t[i] * chord.psi_turn);
            self.update_limits(&mut st, i, true);
        }
        self.update_segments(&mut st, 0, n);
        // Back to the start: d (psi - psi_turn) >= 0; through: d (lambda psi_turn - psi) >= 0.
        let d = f64::from(chord.direction);
        st.set_guard(taut - 2, d, -d * chord.psi_turn);
        st.set_guard(taut - 1, -d, d * lambda * chord.psi_turn);
        self.sums_and_levels(&mut st, true);
        st.touched = None;
        Ok(st)
    }

    /// Put this rope on `chord`: its direction's [`ChordShape::on_chord`], scaled to its
    /// psi_turn (every tension and guard is homogeneous in psi and psi_turn together).
    fn place_on_chord(&self, st: &mut RopeState, chord: Chord) -> Result<(), LinearError> {
        let c = chord.psi_turn / self.load_direction();
        if !(c > 0.0 && c.is_finite()) {
            return Err(LinearError::Numerical(format!("a chord from psi = {:e} rad, where the rope is slack", chord.psi_turn)));
        }
        st.copy_scaled(&self.chord_shapes()?[chord_index(f64::from(chord.direction))].on_chord, c);
        st.chord = Some(chord);
        Ok(())
    }

    /// The state for these switch states (angles of stuck sheaves in `alpha_fixed`).
    pub fn state(&self, slack: bool, bearings: Vec<Bearing>, alpha_fixed: Vec<f64>, friction: bool) -> Result<RopeState, LinearError> {
        let (n_seg, n_sh) = (self.segments.len(), self.sheaves.len());
        let n_guards = n_seg + 2 * n_sh + 3;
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
            n_slipping: 0,
            limits_live: true,
            full_slip: None,
            unsettled: false,
            taken_up: false,
            touched: None,
            c1: vec![0.0; n_guards],
            c0: vec![f64::INFINITY; n_guards],
            levels: [NO_LEVELS; 2],
            bounded_by_levels: [false; 2],
            chord: None,
        };
        self.refresh(&mut st, friction)?;
        Ok(st)
    }

    /// Recompute everything in `st` that follows from its switch states.
    pub fn refresh(&self, st: &mut RopeState, friction: bool) -> Result<(), LinearError> {
        let n = self.sheaves.len();
        let taut = st.c1.len() - 1;
        if st.slack {
            st.s.iter_mut().for_each(|v| *v = 0.0);
            st.t.copy_from_slice(&st.alpha_fixed);
            st.tau.iter_mut().for_each(|v| *v = 0.0);
            st.tau0.iter_mut().for_each(|v| *v = 0.0);
            for g in 0..taut {
                st.set_guard(g, 0.0, f64::INFINITY);
            }
            st.set_guard(taut, -self.total_a, 0.0);
        } else if let Some(chord) = st.chord {
            // Settled as it is placed.
            return self.place_on_chord(st, chord);
        } else {
            st.set_guard(taut, 0.0, f64::INFINITY);
            st.set_guard(taut - 2, 0.0, f64::INFINITY);
            st.set_guard(taut - 1, 0.0, f64::INFINITY);
            if n == 0 {
                self.update_segments(st, 0, 0);
            } else {
                self.solve(st, 0, n - 1, friction)?;
            }
        }
        // Everything was re-solved: a check after this switch looks at the whole rope.
        st.touch(0, n.saturating_sub(1));
        self.sums_and_levels(st, friction);
        Ok(())
    }

    /// Recompute what follows from a change of sheave i's bearing state alone (a taut rope):
    /// only the free sheaves it is linked to through other free sheaves move differently,
    /// and only their segments and the stuck sheaves at either end of them see it. The
    /// rope's terms in the stinger equation and its levels wait for [`Rope::settle`]
    /// (switches come in cascades, and only the last state's are needed).
    pub fn refresh_sheave(&self, st: &mut RopeState, i: usize, friction: bool) -> Result<(), LinearError> {
        debug_assert!(!st.slack);
        let free = |j: usize| !friction || st.bearings[j] != Bearing::Stuck;
        let (mut lo, mut hi) = (i, i);
        while lo > 0 && free(lo - 1) {
            lo -= 1;
        }
        while hi + 1 < self.sheaves.len() && free(hi + 1) {
            hi += 1;
        }
        self.solve(st, lo, hi, friction)?;
        st.unsettled = true;
        Ok(())
    }

    /// Whether sheave i, slipping, would turn against its slip direction with psi moving in
    /// direction `dir` (+1, -1; 0 at rest), so that it sticks. At rest every slipping sheave
    /// with friction does (one without never sticks: [`Rope::has_friction`]). A sheave whose
    /// rate per psi is rounding (below [`Rope::s_rounding`]) does not move either way, and
    /// slips on: deciding by the sign of its rounding stuck it, its
    /// stick limit slipped it again, and so on at the same instant (a chatter Audacia's
    /// `base` set ran into with a time tolerance of 30 ms).
    pub fn turns_against(&self, st: &RopeState, i: usize, dir: f64) -> bool {
        match st.bearings[i] {
            Bearing::Slipping(_) if !self.has_friction(i) => false,
            Bearing::Slipping(sigma) => dir == 0.0 || f64::from(sigma) * st.s[i] * dir < -self.s_rounding,
            Bearing::Stuck => false,
        }
    }

    /// Bring the rope's terms in the stinger equation and its levels up to date after
    /// [`Rope::refresh_sheave`].
    pub fn settle(&self, st: &mut RopeState, friction: bool) {
        if st.unsettled {
            self.sums_and_levels(st, friction);
        }
        st.touched = None;
        st.taken_up = false;
    }

    /// The rope's terms in the stinger equation and its levels, from its solved state.
    fn sums_and_levels(&self, st: &mut RopeState, friction: bool) {
        self.sums(st, friction);
        st.find_levels();
        st.unsettled = false;
    }

    /// Solve the balances of sheaves lo..=hi (whole runs of free sheaves and stuck ones
    /// between them; the sheaves just outside are stuck or absent) and update the segments
    /// and stick limits they reach.
    fn solve(&self, st: &mut RopeState, lo: usize, hi: usize, friction: bool) -> Result<(), LinearError> {
        let n = self.sheaves.len();
        let stuck = |st: &RopeState, j: usize| friction && st.bearings[j] == Bearing::Stuck;
        st.limits_live = true;
        st.full_slip = None;
        let mut i = lo;
        while i <= hi {
            if stuck(st, i) {
                (st.s[i], st.t[i]) = (0.0, st.alpha_fixed[i]);
                i += 1;
                continue;
            }
            let mut end = i;
            while end < hi && !stuck(st, end + 1) {
                end += 1;
            }
            self.solve_run(st, i, end, friction)?;
            i = end + 1;
        }
        st.touch(lo, hi);
        // Segment j runs from sheave j - 1 to sheave j.
        self.update_segments(st, lo, hi + 1);
        for i in lo.saturating_sub(1)..=(hi + 1).min(n - 1) {
            self.update_limits(st, i, !stuck(st, i));
        }
        Ok(())
    }

    /// The free sheaves a..=b, a whole run (a - 1 and b + 1 stuck or absent): their
    /// balances are linear in psi and in the two stuck neighbours' angles,
    /// `alpha = S psi + U alpha_(a-1) + V alpha_(b+1)`, and S, U, V depend only on the run
    /// and its sheaves' slip directions. So they are solved once (Thomas algorithm, three
    /// right-hand sides) and kept in the rope's [`RunTable`]; every later visit of the same
    /// run is a lookup and two products per sheave, and the same numbers whichever switch
    /// or refresh gets there (a restored state continues bit for bit).
    fn solve_run(&self, st: &mut RopeState, a: usize, b: usize, friction: bool) -> Result<(), LinearError> {
        let n = self.sheaves.len();
        let direction = |st: &RopeState, i: usize| match st.bearings[i] {
            Bearing::Slipping(sigma) if friction => sigma.signum(),
            _ => 0,
        };
        let len = b - a + 1;
        let fresh;
        let sol: &[f64] = if len <= MAX_TABLED_RUN {
            let table = self.runs.slots[a * n + b].get_or_init(|| (0..=1usize << len).map(|_| OnceLock::new()).collect());
            let index = if friction { (a..=b).fold(0, |k, i| k | (usize::from(direction(st, i) > 0) << (i - a))) } else { 1 << len };
            match table[index].get() {
                Some(sol) => sol,
                None => {
                    let sol = self.run_solution(a, b, |i| direction(st, i))?;
                    table[index].get_or_init(|| sol)
                }
            }
        } else {
            fresh = self.run_solution(a, b, |i| direction(st, i))?;
            &fresh
        };
        let left = if a > 0 { st.alpha_fixed[a - 1] } else { 0.0 };
        let right = if b + 1 < n { st.alpha_fixed[b + 1] } else { 0.0 };
        let (sv, rest) = sol.split_at(len);
        let (uv, vv) = rest.split_at(len);
        for k in 0..len {
            st.s[a + k] = sv[k];
            st.t[a + k] = uv[k] * left + vv[k] * right;
        }
        Ok(())
    }

    /// S, U, V of [`Rope::solve_run`] (concatenated) for the run a..=b with these slip
    /// directions (-1, +1, 0 without friction): the Thomas algorithm with three
    /// right-hand sides.
    fn run_solution(&self, a: usize, b: usize, direction: impl Fn(usize) -> i8) -> Result<Box<[f64]>, LinearError> {
        let n = self.sheaves.len();
        let len = b - a + 1;
        let mut sol = vec![0.0; 3 * len];
        let mut cp = vec![0.0; len];
        let (sv, rest) = sol.split_at_mut(len);
        let (uv, vv) = rest.split_at_mut(len);
        let mut prev = (0.0, 0.0, 0.0, 0.0); // (c', d'_S, d'_U, d'_V) of the row before
        for (k, i) in (a..=b).enumerate() {
            let row = self.rows[i][(direction(i) + 1) as usize];
            // The couplings to the stuck (or absent) neighbours are the right-hand sides
            // of U and V.
            let (lower, upper) = (if k == 0 { 0.0 } else { row.lower }, if i == b { 0.0 } else { row.upper });
            let (r_u, r_v) = (if k == 0 && a > 0 { -row.lower } else { 0.0 }, if i == b && b + 1 < n { -row.upper } else { 0.0 });
            let denom = row.diag - lower * prev.0;
            if !denom.is_finite() || denom.abs() <= 1e-300 {
                return Err(LinearError::Numerical("the sheaves of a rope have no unique quasi-static position (a sheave without taut rope on it?)".into()));
            }
            let inv = 1.0 / denom;
            cp[k] = upper * inv;
            sv[k] = (row.r_psi - lower * prev.1) * inv;
            uv[k] = (r_u - lower * prev.2) * inv;
            vv[k] = (r_v - lower * prev.3) * inv;
            prev = (cp[k], sv[k], uv[k], vv[k]);
        }
        for k in (0..len - 1).rev() {
            sv[k] -= cp[k] * sv[k + 1];
            uv[k] -= cp[k] * uv[k + 1];
            vv[k] -= cp[k] * vv[k + 1];
        }
        Ok(sol.into_boxed_slice())
    }

    /// Tensions and tension guards of segments lo..=hi.
    fn update_segments(&self, st: &mut RopeState, lo: usize, hi: usize) {
        let n = self.sheaves.len();
        for j in lo..=hi {
            let seg = &self.segments[j];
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
            st.set_guard(j, st.tau[j], st.tau0[j]);
        }
    }

    /// Sheave i's two stick-limit guards: live while it is stuck, out of the way if free.
    fn update_limits(&self, st: &mut RopeState, i: usize, free: bool) {
        let place = self.segments.len() + 2 * i;
        if free {
            st.set_guard(place, 0.0, f64::INFINITY);
            st.set_guard(place + 1, 0.0, f64::INFINITY);
            return;
        }
        // lambda = g T of its two segments (the moment the bearing holds), N = T_a + T_b.
        let (sa, sb, kappa) = (&self.segments[i], &self.segments[i + 1], self.sheaves[i].kappa);
        let l1 = sa.g_next * st.tau[i] + sb.g_prev * st.tau[i + 1];
        let l0 = sa.g_next * st.tau0[i] + sb.g_prev * st.tau0[i + 1];
        let (n1, n0) = (st.tau[i] + st.tau[i + 1], st.tau0[i] + st.tau0[i + 1]);
        st.set_guard(place, kappa * n1 - l1, kappa * n0 - l0);
        st.set_guard(place + 1, kappa * n1 + l1, kappa * n0 + l0);
    }

    /// The rope's terms in the stinger equation.
    fn sums(&self, st: &mut RopeState, friction: bool) {
        (st.stiffness, st.offset, st.inertia, st.damping) = (0.0, 0.0, 0.0, 0.0);
        // A sheave without friction turns freely and is not counted: nothing it does is a
        // switch (a turn of psi sticks none of it).
        st.n_slipping = if friction { (0..st.bearings.len()).filter(|&i| st.bearings[i] != Bearing::Stuck && self.has_friction(i)).count() } else { 0 };
        st.limits_live = friction && !st.slack && st.chord.is_none() && st.bearings.contains(&Bearing::Stuck);
        // Slipping all over (nothing stuck) as a chord ends; the chords are known only once
        // set up, so the kept states of the set-up itself have none.
        st.full_slip = if friction && !st.slack && st.chord.is_none() && !st.limits_live { self.chords.get().and_then(|c| c.as_ref().ok()).and_then(|shapes| self.chord_end_of(shapes, st)) } else { None };
        if st.slack {
            return;
        }
        for (j, seg) in self.segments.iter().enumerate() {
            st.stiffness += seg.a * st.tau[j];
            st.offset += seg.a * st.tau0[j];
        }
        for (i, sh) in self.sheaves.iter().enumerate() {
            // On a chord every sheave turns with psi.
            if !friction || st.bearings[i] != Bearing::Stuck || st.chord.is_some() {
                st.inertia += sh.inertia * st.s[i] * st.s[i];
                st.damping += sh.damping * st.s[i] * st.s[i];
            }
        }
    }
}

impl RopeState {
    /// Become `tpl` with psi scaled by `c` > 0 (every offset `t`, `tau0`, `c0`, `offset` and
    /// level times `c`, every rate as it is), settled, the whole rope touched; `alpha_fixed`
    /// and `taken_up` stay. Copied into the vectors there are, not cloned: this is every
    /// turn's work in the chord mode.
    fn copy_scaled(&mut self, tpl: &RopeState, c: f64) {
        let scaled = |to: &mut [f64], from: &[f64]| to.iter_mut().zip(from).for_each(|(a, b)| *a = b * c);
        self.slack = tpl.slack;
        self.bearings.copy_from_slice(&tpl.bearings);
        self.s.copy_from_slice(&tpl.s);
        scaled(&mut self.t, &tpl.t);
        self.tau.copy_from_slice(&tpl.tau);
        scaled(&mut self.tau0, &tpl.tau0);
        self.c1.copy_from_slice(&tpl.c1);
        scaled(&mut self.c0, &tpl.c0);
        (self.stiffness, self.offset, self.inertia, self.damping) = (tpl.stiffness, tpl.offset * c, tpl.inertia, tpl.damping);
        self.n_slipping = tpl.n_slipping;
        self.limits_live = tpl.limits_live;
        self.full_slip = tpl.full_slip;
        self.levels = tpl.levels.map(|((up, g_up), (down, g_down))| ((up * c, g_up), (down * c, g_down)));
        self.bounded_by_levels = tpl.bounded_by_levels;
        self.unsettled = false;
        self.chord = tpl.chord;
        self.touched = None;
        self.touch(0, self.bearings.len().saturating_sub(1));
    }

    fn touch(&mut self, lo: usize, hi: usize) {
        self.touched = Some(self.touched.map_or((lo, hi), |(a, b)| (a.min(lo), b.max(hi))));
    }

    /// The sheaves re-solved since the rope was last settled, as a range (empty if none;
    /// a rope without sheaves has its one segment touched by a refresh, and no sheave).
    pub fn touched_sheaves(&self) -> std::ops::Range<usize> {
        self.touched.map_or(0..0, |(lo, hi)| lo.min(self.bearings.len())..(hi + 1).min(self.bearings.len()))
    }

    fn set_guard(&mut self, place: usize, c1: f64, c0: f64) {
        self.c1[place] = c1;
        self.c0[place] = c0;
    }

    /// The guard at a place (module layout: tensions, stick limits, chord ends, taut).
    fn guard_at(&self, place: usize) -> Guard {
        let n_seg = self.tau.len();
        if place < n_seg {
            Guard::Tension(place)
        } else if place + 1 == self.c1.len() {
            Guard::Taut
        } else if place + 3 >= self.c1.len() {
            Guard::ChordEnd { through: place + 2 == self.c1.len() }
        } else {
            let k = place - n_seg;
            Guard::StickLimit(k / 2, if k.is_multiple_of(2) { 1.0 } else { -1.0 })
        }
    }

    fn find_levels(&mut self) {
        let n_seg = self.tau.len();
        let taut = self.c1.len() - 1;
        // The nearest level above (a falling guard: c1 < 0, level c0 / |c1|) and below (a
        // rising one: level -c0 / c1) among the places in `range`, each kept as the place
        // and the fraction (c0, |c1|) and compared by cross-multiplication, so that a scan
        // divides once per result, not once per guard; (1, 0) stands for no level.
        // A guard that does not move with psi and is negative has no level; `constant`
        // says there is one (then the levels do not bound where the guards hold).
        let mut constant = [false; 3];
        let mut scan = |range: std::ops::Range<usize>, which: usize| {
            let (mut up, mut down) = ((1.0, 0.0, usize::MAX), (1.0, 0.0, usize::MAX));
            for g in range {
                let (c1, c0) = (self.c1[g], self.c0[g]);
                if c1 < 0.0 {
                    if c0 * up.1 < up.0 * -c1 {
                        up = (c0, -c1, g);
                    }
                } else if c1 > 0.0 {
                    if c0 * down.1 < down.0 * c1 {
                        down = (c0, c1, g);
                    }
                } else if c0 < 0.0 {
                    constant[which] = true;
                }
            }
            let level = |(num, den, g): (f64, f64, usize), sign: f64| if g == usize::MAX { (sign * f64::INFINITY, g) } else { (sign * num / den, g) };
            (level(up, 1.0), level(down, -1.0))
        };
        // Tension and taut guards are the slack ones.
        let (limits, tensions, slack) = (scan(n_seg..taut, 0), scan(0..n_seg, 1), scan(taut..taut + 1, 2));
        let nearest = |a: ((f64, usize), (f64, usize)), b: ((f64, usize), (f64, usize))| {
            (if b.0 .0 < a.0 .0 { b.0 } else { a.0 }, if b.1 .0 > a.1 .0 { b.1 } else { a.1 })
        };
        let all = nearest(nearest(limits, tensions), slack);
        let named = |(level, g): (f64, usize)| (level, (g != usize::MAX).then(|| self.guard_at(g)));
        self.levels = [all, limits].map(|(up, down)| (named(up), named(down)));
        self.bounded_by_levels = [!constant.contains(&true), !constant[0]];
    }

    /// The first guard (stick limits, then tensions and taut) that is negative at psi, or within its tolerance
    /// of zero and moving towards negative (psi moving in direction `dir`). A switch is
    /// located to the time tolerance, so psi is known to `psi_tol` (|psi'| times it): a
    /// guard that close to zero is at its level, and the direction decides. Slack guards
    /// count only with `slack` on.
    ///
    /// With `touched_only`, only the guards the sheaves re-solved since the last settle
    /// reach (the rest held before those switches, at this psi, in this direction).
    pub fn first_violated(&self, psi: f64, psi_tol: f64, dir: f64, slack: bool, touched_only: bool) -> Option<Guard> {
        let n_seg = self.tau.len();
        let taut = self.c1.len() - 1;
        // A settled rope's guards hold strictly between its levels: inside them by more than
        // the tolerance below allows (in psi: psi_tol and 1e-10 of |psi| and the level's
        // |c0 / c1|, twice that here), none is violated. Most checks (every rope at every
        // communication point and every other rope's switch) end here.
        let which = usize::from(!slack);
        if !self.unsettled && self.bounded_by_levels[which] {
            let ((up, _), (down, _)) = self.levels[which];
            let margin = |level: f64| psi_tol + 2e-10 * (psi.abs() + level.abs());
            if (up == f64::INFINITY || psi < up - margin(up)) && (down == f64::NEG_INFINITY || psi > down + margin(down)) {
                return None;
            }
        }
        let (segs, mut limits) = if touched_only { self.touched_places()? } else { (0..n_seg, n_seg..taut) };
        if !self.limits_live {
            // Only a chord's ends can be live among them.
            limits = limits.start.max(taut - 2)..limits.end;
        }
        let violated = |g: usize| {
            let (c1, c0) = (self.c1[g], self.c0[g]);
            if c0 == f64::INFINITY {
                return false;
            }
            let v = c1 * psi + c0;
            let tol = c1.abs() * psi_tol + 1e-10 * (c1.abs() * psi.abs() + c0.abs());
            v < -tol || (v <= tol && c1 * dir < 0.0)
        };
        // Stick limits first: where a rope takes load again every guard is at zero, and a
        // segment that stuck sheaves would unload is loaded once they slip.
        let found = limits.find(|&g| violated(g));
        let mut slack_places = segs.chain(taut..taut + 1);
        found.or_else(|| if slack { slack_places.find(|&g| violated(g)) } else { None }).map(|g| self.guard_at(g))
    }

    /// The guard places the sheaves re-solved since the last settle reach: their segments'
    /// tensions (lo..=hi + 1) and the stick limits of lo - 1..=hi + 1 (and a chord's ends
    /// with the last sheave: a chord's refresh touches the whole rope); `None` if none was.
    fn touched_places(&self) -> Option<(std::ops::Range<usize>, std::ops::Range<usize>)> {
        let (n_seg, taut) = (self.tau.len(), self.c1.len() - 1);
        let (lo, hi) = self.touched?;
        Some((lo..(hi + 2).min(n_seg), n_seg + 2 * lo.saturating_sub(1)..(n_seg + 2 * (hi + 2)).min(taut)))
    }

    /// Whether a sheave of it may slip with friction (so turn against its direction): not
    /// for a settled rope whose every bearing with friction is stuck or on a chord.
    pub fn may_turn_against(&self) -> bool {
        self.unsettled || self.n_slipping > 0
    }

    /// Whether any sheave of this taut rope is slipping (with friction on).
    pub fn any_slipping(&self) -> bool {
        debug_assert!(!self.unsettled, "slipping count of an unsettled rope");
        !self.slack && self.n_slipping > 0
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
        debug_assert!(!self.unsettled, "levels of an unsettled rope");
        if slack { self.levels[0] } else { self.levels[1] }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A rope reeved over `n` sheaves that turn alternately one way and the other, with
    /// uneven stiffnesses and lever arms (so no two sheaves are alike).
    fn rope(n: usize) -> Rope {
        let segments = (0..=n)
            .map(|j| {
                let r = 0.7 + 0.05 * j as f64;
                let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
                RopeSegment {
                    index: j,
                    k: 1e6 * (1.0 + 0.3 * (j % 3) as f64),
                    a: 2.0 + 0.4 * (j % 4) as f64 - 0.1 * j as f64,
                    g_prev: if j > 0 { sign * (0.7 + 0.05 * (j - 1) as f64) } else { 0.0 },
                    g_next: if j < n { -sign * r } else { 0.0 },
                }
            })
            .collect();
        let sheaves = (0..n).map(|i| RopeSheave { dof: i + 1, bearing: i, kappa: 0.02 + 0.003 * i as f64, inertia: 100.0 + i as f64, damping: 10.0 }).collect();
        Rope::new(segments, sheaves).expect("rope")
    }

    /// Bit for bit (signed zeros too): a run is solved by the same arithmetic whichever
    /// switch or refresh gets to it, so a state reached switch by switch is the one a saved
    /// state restores to.
    fn assert_same(a: &RopeState, b: &RopeState, what: &str) {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let vecs = [(&a.s, &b.s, "s"), (&a.t, &b.t, "t"), (&a.tau, &b.tau, "tau"), (&a.tau0, &b.tau0, "tau0"), (&a.c1, &b.c1, "c1"), (&a.c0, &b.c0, "c0")];
        for (x, y, name) in vecs {
            assert_eq!(bits(x), bits(y), "{what}: {name} {x:?} vs {y:?}");
        }
        let sums = |s: &RopeState| bits(&[s.stiffness, s.offset, s.inertia, s.damping]);
        assert_eq!(sums(a), sums(b), "{what}: stiffness, offset, inertia, damping");
        assert_eq!(a.n_slipping, b.n_slipping, "{what}");
        for slack in [true, false] {
            assert_eq!(a.thresholds(slack), b.thresholds(slack), "{what}: levels");
        }
    }

    #[test]
    fn one_sheave_refreshed_locally_is_the_whole_rope_solved_again_bit_for_bit() {
        let rope = rope(9);
        let n = rope.sheaves.len();
        let mut local = rope.state(false, vec![Bearing::Stuck; n], (0..n).map(|i| 1e-3 * (i as f64 - 3.0)).collect(), true).unwrap();
        // Stick, slip either way, stick again, in an order that splits and joins runs of
        // free sheaves at the ends and in the middle.
        let order = [4, 0, 8, 5, 3, 1, 2, 7, 6, 4, 0, 5, 8, 2, 4, 3];
        for (step, &i) in order.iter().enumerate() {
            let psi = 0.01 + 1e-4 * step as f64;
            let before = local.clone();
            local.bearings[i] = match local.bearings[i] {
                Bearing::Stuck => Bearing::Slipping(if step % 3 == 0 { -1 } else { 1 }),
                _ => {
                    local.alpha_fixed[i] = local.alpha(i, psi);
                    Bearing::Stuck
                }
            };
            rope.refresh_sheave(&mut local, i, true).unwrap();
            // Every guard that changed is among those a check after the switch looks at,
            // and every sheave whose motion changed among the touched ones.
            let (segs, limits) = local.touched_places().expect("a switch touches");
            for g in 0..local.c1.len() {
                if (local.c1[g], local.c0[g]) != (before.c1[g], before.c0[g]) {
                    assert!(segs.contains(&g) || limits.contains(&g), "step {step}: guard place {g} changed outside {segs:?} / {limits:?}");
                }
            }
            for k in 0..n {
                if local.s[k] != before.s[k] {
                    assert!(local.touched_sheaves().contains(&k), "step {step}: sheave {k} moves differently, outside {:?}", local.touched_sheaves());
                }
            }
            // Settled every other switch: a cascade of two before the sums and levels.
            if step % 2 == 1 || step + 1 == order.len() {
                rope.settle(&mut local, true);
                let whole = rope.state(false, local.bearings.clone(), local.alpha_fixed.clone(), true).unwrap();
                assert_same(&local, &whole, &format!("after switching sheave {i} (step {step})"));
            }
        }
    }

    /// One sheave with friction between a segment that stretches with psi (a per radian)
    /// and one that does not, equal stiffness k, levers -r and +r: slipping either way
    /// (`sigma`), the balance `-r T0 + r T1 + sigma kappa (T0 + T1) = 0` with
    /// `T0 = k (a psi - r alpha)`, `T1 = k r alpha` gives `alpha = a psi (r - sigma kappa) / (2 r^2)`.
    /// After a turn the sheave sticks where it was and slips the other way once the ratio
    /// `T0 / T1` reaches `(r - sigma kappa) / (r + sigma kappa)` of the other direction,
    /// which it does at `(r - kappa) / (r + kappa)` times the psi of the turn going down
    /// and `(r + kappa) / (r - kappa)` going up. One stuck sheave is the whole cascade, so
    /// the chord is exact: the sheave does not move along it.
    #[test]
    fn a_rope_over_one_sheave_chords_where_its_sheave_slips_again_and_holds_it_still() {
        let (k, a, r, kappa) = (2e6, 3.0, 0.8, 0.02);
        let segments = vec![
            RopeSegment { index: 0, k, a, g_prev: 0.0, g_next: -r },
            RopeSegment { index: 1, k, a: 0.0, g_prev: r, g_next: 0.0 },
        ];
        let sheaves = vec![RopeSheave { dof: 1, bearing: 0, kappa, inertia: 10.0, damping: 0.0 }];
        let rope = Rope::new(segments, sheaves).unwrap();
        let shapes = rope.chord_shapes().unwrap();
        let (down, up) = ((r - kappa) / (r + kappa), (r + kappa) / (r - kappa));
        assert!((shapes[0].lambda - down).abs() < 1e-12 && (shapes[1].lambda - up).abs() < 1e-12, "chords end at {} / {}, by hand {down} / {up}", shapes[0].lambda, shapes[1].lambda);
        // Slipping all over: the hand-worked angles.
        for (d, sigma) in [(-1.0, -1.0), (1.0, 1.0)] {
            let slipping = &shapes[chord_index(d)].slipping;
            assert_eq!(slipping.bearings, vec![Bearing::Slipping(sigma as i8)]);
            assert!((slipping.s[0] - a * (r - sigma * kappa) / (2.0 * r * r)).abs() < 1e-12);
        }
        // On the chord down from psi = 0.01 the sheave stays where slipping up left it.
        let psi_turn = 0.01;
        let mut st = shapes[chord_index(1.0)].slipping.clone();
        rope.enter_chord(&mut st, psi_turn, -1.0).unwrap();
        let held = a * psi_turn * (r - kappa) / (2.0 * r * r);
        for psi in [psi_turn, 0.5 * (1.0 + down) * psi_turn, down * psi_turn] {
            assert!((st.alpha(0, psi) - held).abs() < 1e-12 * held, "alpha {} at psi {psi}, held at {held}", st.alpha(0, psi));
            assert!((st.tension(0, psi) - k * (a * psi - r * held)).abs() < 1e-6 && (st.tension(1, psi) - k * r * held).abs() < 1e-6);
        }
        assert_eq!(st.bearings, vec![Bearing::Stuck]);
        // Its two ends are its levels.
        let ((lv_up, g_up), (lv_down, g_down)) = st.thresholds(false);
        assert_eq!((g_up, g_down), (Some(Guard::ChordEnd { through: false }), Some(Guard::ChordEnd { through: true })));
        assert!((lv_up - psi_turn).abs() < 1e-18 && (lv_down - down * psi_turn).abs() < 1e-15);
    }

    /// A rope reeved as a real one is: from a winch (a ship-fixed segment) over `n` sheaves
    /// alternately on the ship and the stinger (every segment between them stretching with
    /// psi, by uneven amounts) to a dead end (ship-fixed again); a sheave turned by alpha
    /// pays `r alpha` of rope from the segment before it to the one after, so that without
    /// friction every segment carries the same tension, positive for psi > 0.
    fn reeved_rope(n: usize) -> Rope {
        let lever = |i: usize| 0.7 + 0.03 * i as f64;
        let segments = (0..=n)
            .map(|j| RopeSegment {
                index: j,
                k: 1e6 * (1.0 + 0.2 * (j % 4) as f64),
                a: if j == 0 || j == n { 0.0 } else { 2.0 + 0.3 * (j % 3) as f64 },
                g_prev: if j > 0 { lever(j - 1) } else { 0.0 },
                g_next: if j < n { -lever(j) } else { 0.0 },
            })
            .collect();
        let sheaves = (0..n).map(|i| RopeSheave { dof: i + 1, bearing: i, kappa: 0.01 + 0.002 * i as f64, inertia: 100.0, damping: 10.0 }).collect();
        Rope::new(segments, sheaves).expect("rope")
    }

    /// On a rope of nine sheaves the chord is not the cascade, but its ends are the exact
    /// states: at the turn every tension is the slipping rope's, at the far end the rope
    /// slipping the other way (solved afresh here); and the rope is homogeneous in psi, so a
    /// cascade from another psi ends at the same multiple of it.
    #[test]
    fn a_chord_starts_and_ends_at_the_exact_states_slipping_all_over() {
        let rope = reeved_rope(9);
        let shapes = rope.chord_shapes().unwrap();
        let load = rope.load_direction();
        for d in [-1.0, 1.0] {
            let shape = &shapes[chord_index(d)];
            let from = &shapes[chord_index(-d)].slipping;
            let psi_turn = 0.02 * load;
            let mut st = from.clone();
            rope.enter_chord(&mut st, psi_turn, d).unwrap();
            let to = rope.state(false, shape.to.clone(), vec![0.0; 9], true).unwrap();
            let psi_end = shape.lambda * psi_turn;
            for j in 0..10 {
                let scale = from.tension(j, psi_turn).abs();
                assert!((st.tension(j, psi_turn) - from.tension(j, psi_turn)).abs() < 1e-9 * scale, "d {d}, segment {j} at the turn");
                assert!((st.tension(j, psi_end) - to.tension(j, psi_end)).abs() < 1e-9 * scale, "d {d}, segment {j} at the far end");
            }
            // Homogeneity: the exact cascade from twice the psi ends at twice the psi.
            let held = rope.state(false, rope.bearings_at_rest(true), from.s.iter().map(|s| s * 2.0 * load).collect(), true).unwrap();
            let (end, psi) = rope.cascade(held, 2.0 * load, d).unwrap();
            assert_eq!(end.bearings, shape.to);
            assert!((psi / (2.0 * load) - shape.lambda).abs() < 1e-12, "{} vs {}", psi / (2.0 * load), shape.lambda);
            // Loading and unloading chords end on either side of the turn.
            assert_eq!(shape.lambda > 1.0, d * load > 0.0, "d {d}: lambda {}", shape.lambda);
        }
    }

    #[test]
    fn a_rope_without_sheaves_has_its_segment_and_no_sheave_touched() {
        let rope = Rope::new(vec![RopeSegment { index: 0, k: 1e6, a: 2.0, g_prev: 0.0, g_next: 0.0 }], Vec::new()).unwrap();
        let mut st = rope.state(true, Vec::new(), Vec::new(), true).unwrap();
        st.slack = false;
        rope.refresh(&mut st, true).unwrap();
        assert_eq!(st.touched_sheaves(), 0..0);
        let (segs, limits) = st.touched_places().unwrap();
        // No stick limit among its guard places, only the (unused) ends of a chord.
        assert_eq!(segs, 0..1);
        assert!(limits.clone().all(|g| matches!(st.guard_at(g), Guard::ChordEnd { .. })), "{limits:?}");
        // Below zero elongation its tension guard is violated, and a check of the touched
        // places sees it.
        assert_eq!(st.first_violated(-1e-3, 0.0, -1.0, true, true), Some(Guard::Tension(0)));
    }

    #[test]
    fn a_slipping_sheave_whose_rate_is_rounding_does_not_turn_against_its_direction() {
        // Three sheaves reeved alike between two ship-fixed end segments: with the middle
        // sheave slipping, the pulls on the first balance, and its rate per psi is zero to
        // rounding, of one sign or the other depending on the slip directions.
        let n = 3;
        let segments = (0..=n)
            .map(|j| {
                let (sign, end) = (if j % 2 == 0 { 1.0 } else { -1.0 }, j == 0 || j == n);
                RopeSegment { index: j, k: if end { 5e5 } else { 1e6 }, a: if end { 0.0 } else { 2.0 }, g_prev: if j > 0 { sign * 0.8 } else { 0.0 }, g_next: if j < n { -sign * 0.8 } else { 0.0 } }
            })
            .collect();
        let sheaves = (0..n).map(|i| RopeSheave { dof: i + 1, bearing: i, kappa: 0.02, inertia: 100.0, damping: 10.0 }).collect();
        let rope = Rope::new(segments, sheaves).unwrap();
        let st = rope.state(false, vec![Bearing::Slipping(1), Bearing::Slipping(1), Bearing::Stuck], vec![0.0; n], true).unwrap();
        assert!(st.s[0] != 0.0 && st.s[0].abs() < rope.s_rounding, "s = {:?}, rounding {:e}", st.s, rope.s_rounding);
        assert!(st.s[1].abs() > 1.0, "the middle sheave turns: {:?}", st.s);
        for dir in [1.0, -1.0] {
            assert!(!rope.turns_against(&st, 0, dir), "a sheave that does not move turns neither way (dir {dir})");
            // The middle one turns with s psi', so against +1 slip when s psi' < 0.
            assert_eq!(rope.turns_against(&st, 1, dir), st.s[1] * dir < 0.0, "dir {dir}");
            assert!(!rope.turns_against(&st, 2, dir), "a stuck sheave does not turn");
        }
        // At rest every slipping sheave sticks.
        assert!(rope.turns_against(&st, 0, 0.0) && rope.turns_against(&st, 1, 0.0));
    }
}
