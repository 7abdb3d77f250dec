//! Where in an interval the first guard turns negative, and the largest tension in it.
//!
//! Over `[t_a, t_a + delta]` each modal coordinate moves by at most
//!
//! ```text
//!     dev_k = min( |e^{l s} - 1| |z_k - P_k| + delta |beta1_k / l|,         (split)
//!                  |e^{l s} - 1| |z_k| + delta |beta0_k| + delta^2/2 |beta1_k| )  (Lipschitz)
//! ```
//!
//! (`P_k` the mode's particular solution for the linear forcing, `|e^{l s} - 1| <=
//! min(2, |l| delta)` for a stable mode; growth factors for an unstable one), so a row
//! `r = Re sum_k W_rk z_k + w_r . w(t)` stays within `sum_k |W_rk| dev_k` plus its exact
//! input drift of its value at `t_a`. A sub-interval whose bounds keep every guard
//! positive holds no switch; any other is halved, down to the time tolerance. A guard
//! found negative at a sub-interval's end is bracketed and its zero found by the Illinois
//! method; the bracket (at most `BRACKET_TOLERANCES` time tolerances long) may hold more
//! than one crossing, so the part of it before the zero found is searched again the same
//! way. The bound is rigorous, so a switch is missed only when a guard dips below zero and
//! comes back within one time tolerance.

use nalgebra::DVector;
use num_complex::Complex64;

use super::modal::{exp_variation, phi012};
use super::pattern::{PatternSystem, Row};

/// A guard counts as crossed when it is below `-CROSSING_EPS` times its scale: a guard that
/// has just switched sits at zero to rounding.
const CROSSING_EPS: f64 = 1e-10;

/// A guard is not called crossed within this many units of rounding of its modal sum
/// (`sum_k |W_rk z_k|`): a sheave that has just started slipping has a velocity guard at
/// zero with zero slope, and the reconstruction's rounding alone would otherwise make it
/// "reverse" at once, again and again at the same instant (its physical scale is zero).
const ROUNDING_ULPS: f64 = 64.0 * f64::EPSILON;

/// Bracketing stops at this many time tolerances; the Illinois iteration takes over.
const BRACKET_TOLERANCES: f64 = 64.0;

/// The zero of a crossed guard is located to this [s] at most, whatever the time
/// tolerance: a switch placed up to a coarse tolerance late lets a mass into a stiff rope
/// by its speed times the delay before the rope engages (a 1e7 N/m rope hit at 0.14 m/s,
/// 10 ms: up to 14 kN on a 27 kN snap, and energy gained at every bounce); the Illinois
/// method converges superlinearly, so from a coarse tolerance's bracket this takes a few
/// evaluations more. The time tolerance still sets how far apart switches must be to be
/// told apart (the bracket, chattering). Not finer than this: at the default tolerance
/// (the same 1e-6 s) a thousandth of it changed the sequence of patterns of the hybrid
/// bench with friction (1820 decomposed instead of 1523, some 25 % longer) for no
/// accuracy that matters.
const ROOT_TIME_FLOOR: f64 = 1e-6;

/// The peak search halves sub-intervals down to this [s] at most, whatever the time
/// tolerance: its bounds are first order in the sub-interval's length, so near a peak
/// they prove `peak_tolerance` only on short ones, and a peak left in an unproven one of
/// a coarse time tolerance's length was missed by `T'' (tol/2)^2 / 2` (9.6 N of a 1 N
/// peak tolerance at a 10 ms tolerance on a mass on a rope). Over 1e-6 s a tension moves
/// from its peak by `T'' 1e-12 / 8`, far below a newton for any rope here.
const PEAK_TIME_FLOOR: f64 = 1e-6;

/// The work one step may spend on its switch and peak searches, counted per evaluation of
/// the modal state ([`Interval::z_at`]) as (modes + 1) x (rows + 1), about what it and the
/// guard values after it cost: measured on Audacia's full model with friction, some 25 ns
/// a unit, so about 5 s. A guard that hovers near zero while fast sheave modes oscillate
/// (friction with sheave inertia, a long step) is halved down to the time tolerance over
/// the whole step; a step of 200 s held an FMU call for minutes before this bound. Past it
/// the step is refused as too long (an fmi2Discard: shorter steps from the same state will
/// do). Counted in work rather than time so that a step's outcome does not depend on the
/// machine.
pub(crate) const MAX_SEARCH_WORK_PER_STEP: usize = 200_000_000;

/// A search stopped because the step's work ([`MAX_SEARCH_WORK_PER_STEP`]) ran out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Exhausted;

/// The exact solution over one interval of one pattern.
pub(crate) struct Interval<'a> {
    pub sys: &'a PatternSystem,
    z0: Vec<Complex64>,
    b0: Vec<Complex64>,
    b1: Vec<Complex64>,
    w0: DVector<f64>,
    w1: DVector<f64>,
    /// Per-row threshold below zero for a crossing.
    threshold: Vec<f64>,
    /// Search work left to the step this interval belongs to ([`MAX_SEARCH_WORK_PER_STEP`]).
    budget: &'a std::cell::Cell<usize>,
    /// The work of one evaluation: (modes + 1) x (rows + 1).
    cost: usize,
}

impl<'a> Interval<'a> {
    /// The interval that starts at the physical state (q, qd) with extended input
    /// `w(s) = w0 + s w1`, its searches drawing on the step's `budget` of work.
    pub fn new(sys: &'a PatternSystem, q: &DVector<f64>, qd: &DVector<f64>, w0: DVector<f64>, w1: DVector<f64>, budget: &'a std::cell::Cell<usize>) -> Self {
        let z0 = sys.to_modal(q, qd);
        let m = z0.len();
        let mv = |w: &DVector<f64>| -> Vec<Complex64> {
            (0..m).map(|r| (0..w.len()).map(|c| sys.modal_input[(r, c)] * w[c]).sum()).collect()
        };
        let b0 = mv(&w0);
        let b1 = mv(&w1);
        // The threshold is in physical terms (modal coordinates of a nearly defective
        // pattern are large and cancel, so they would inflate it), but never inside the
        // rounding error of the modal sum the row's value is computed by.
        let threshold = sys
            .rows
            .iter()
            .map(|r| {
                let modal: f64 = r.modal_abs.iter().zip(&z0).map(|(a, z)| a * z.norm()).sum();
                (CROSSING_EPS * sys.row_magnitude(r, q, qd, &w0)).max(ROUNDING_ULPS * modal)
            })
            .collect();
        let cost = (m + 1) * (sys.rows.len() + 1);
        Interval { sys, z0, b0, b1, w0, w1, threshold, budget, cost }
    }

    /// Modal coordinates at time t after the interval's start (drawing one evaluation's
    /// work from the step's budget).
    pub fn z_at(&self, t: f64, out: &mut [Complex64]) {
        self.budget.set(self.budget.get().saturating_sub(self.cost));
        for (k, o) in out.iter_mut().enumerate() {
            let l = self.sys.basis.lambda[k];
            let (e, p1, p2) = phi012(l * t);
            *o = e * self.z0[k] + t * p1 * self.b0[k] + t * t * p2 * self.b1[k];
        }
    }

    pub fn value(&self, row: &Row, z: &[Complex64], t: f64) -> f64 {
        let modal: f64 = row.modal.iter().zip(z).map(|(a, b)| (a * b).re).sum();
        let direct: f64 = (0..row.w.len()).map(|c| row.w[c] * (self.w0[c] + t * self.w1[c])).sum();
        modal + direct
    }

    fn values(&self, rows: std::ops::Range<usize>, z: &[Complex64], t: f64) -> Vec<f64> {
        rows.map(|i| self.value(&self.sys.rows[i], z, t)).collect()
    }

    /// Per-mode bound on |z_k(t) - z_k(t_a)| over [t_a, t_a + delta].
    fn deviation(&self, za: &[Complex64], ta: f64, delta: f64) -> Vec<f64> {
        za.iter()
            .enumerate()
            .map(|(k, &z)| {
                let l = self.sys.basis.lambda[k];
                let beta0 = self.b0[k] + self.b1[k] * ta;
                let mv = exp_variation(l, delta);
                let grow = (l.re.max(0.0) * delta).exp();
                let lip = mv * z.norm() + grow * (delta * beta0.norm() + 0.5 * delta * delta * self.b1[k].norm());
                if l.norm() > 0.0 {
                    let p = -beta0 / l - self.b1[k] / (l * l);
                    let split = mv * (z - p).norm() + delta * (self.b1[k] / l).norm();
                    lip.min(split)
                } else {
                    lip
                }
            })
            .collect()
    }

    /// (lower, upper) bound of row i over [t_a, t_a + delta] given its value there.
    fn bounds(&self, i: usize, va: f64, dev: &[f64], delta: f64) -> (f64, f64) {
        let row = &self.sys.rows[i];
        let spread: f64 = row.modal_abs.iter().zip(dev).map(|(a, d)| a * d).sum();
        let drift: f64 = (0..row.w.len()).map(|c| row.w[c] * self.w1[c]).sum::<f64>() * delta;
        (va + drift.min(0.0) - spread, va + drift.max(0.0) + spread)
    }

    fn crossed(&self, i: usize, v: f64) -> bool {
        v < -self.threshold[i]
    }

    fn exhausted(&self) -> bool {
        self.budget.get() == 0
    }

    /// The first guard to cross zero in [0, horizon]: (time, row index), time to within
    /// `tol` and on the far side of the crossing (so the guard has switched sides);
    /// [`Exhausted`] when the step's search work ran out first.
    pub fn first_switch(&self, horizon: f64, tol: f64) -> Result<Option<(f64, usize)>, Exhausted> {
        let hit = self.first_switch_within_budget(horizon, tol);
        if self.exhausted() {
            return Err(Exhausted);
        }
        Ok(hit)
    }

    fn first_switch_within_budget(&self, horizon: f64, tol: f64) -> Option<(f64, usize)> {
        let ng = self.sys.n_guards;
        if ng == 0 {
            return None;
        }
        let m = self.z0.len();
        let va = self.values(0..ng, &self.z0, 0.0);
        // A guard already outside at the start (a switch that makes another one due, such
        // as a segment going slack and unloading a stuck bearing) switches at once.
        if let Some(i) = (0..ng).find(|&i| self.crossed(i, va[i])) {
            return Some((0.0, i));
        }
        let mut zb = vec![Complex64::new(0.0, 0.0); m];
        self.z_at(horizon, &mut zb);
        let vb = self.values(0..ng, &zb, horizon);
        self.search(0.0, &self.z0, &va, horizon, &vb, tol)
    }

    /// `za`, `va`: modal state and guard values at `ta`; `vb`: guard values at `tb`.
    fn search(&self, ta: f64, za: &[Complex64], va: &[f64], tb: f64, vb: &[f64], tol: f64) -> Option<(f64, usize)> {
        if self.exhausted() {
            return None;
        }
        let ng = self.sys.n_guards;
        let delta = tb - ta;
        let dev = self.deviation(za, ta, delta);
        if (0..ng).all(|i| self.bounds(i, va[i], &dev, delta).0 > 0.0) {
            return None;
        }
        let any_crossed = (0..ng).any(|i| self.crossed(i, vb[i]));
        if any_crossed && delta <= BRACKET_TOLERANCES * tol {
            let (before, (hit, i)) = (0..ng)
                .filter(|&i| self.crossed(i, vb[i]))
                .map(|i| {
                    let (a, b) = self.root(i, ta, va[i], tb, vb[i], tol.min(ROOT_TIME_FLOOR));
                    (a, (b, i))
                })
                .min_by(|x, y| x.1 .0.total_cmp(&y.1 .0))?;
            // The bracket can hold more than the crossing found: a guard that dips below
            // zero and comes back, or one that crosses three times (a whole slack episode
            // of a stiff rope inside 64 coarse tolerances), where the Illinois method may
            // settle on a later root. So what lies before the root's bracket is searched
            // with the same bounds, and an earlier switch found there comes first.
            if before > ta {
                let mut z = vec![Complex64::new(0.0, 0.0); za.len()];
                self.z_at(before, &mut z);
                let v = self.values(0..ng, &z, before);
                if let Some(earlier) = self.search(ta, za, va, before, &v, tol) {
                    return Some(earlier);
                }
            }
            return Some((hit, i));
        }
        if !any_crossed && delta <= tol {
            return None;
        }
        let mid = 0.5 * (ta + tb);
        if !(mid > ta && mid < tb) {
            // No time between the two: the interval is as short as time can resolve, and
            // halving it again would recurse without end. A guard crossed at tb crossed here.
            return (0..ng).find(|&i| self.crossed(i, vb[i])).map(|i| (tb, i));
        }
        let mut zm = vec![Complex64::new(0.0, 0.0); za.len()];
        self.z_at(mid, &mut zm);
        let vm = self.values(0..ng, &zm, mid);
        if let Some(hit) = self.search(ta, za, va, mid, &vm, tol) {
            return Some(hit);
        }
        self.search(mid, &zm, &vm, tb, vb, tol)
    }

    /// Illinois iteration for a zero of row i between a (not crossed) and b (crossed);
    /// returns the final bracket: a time not crossed and a crossed one within `tol` of it
    /// (the zero between them).
    fn root(&self, i: usize, mut a: f64, mut fa: f64, mut b: f64, mut fb: f64, tol: f64) -> (f64, f64) {
        let row = &self.sys.rows[i];
        let mut z = vec![Complex64::new(0.0, 0.0); self.z0.len()];
        let mut side = 0i8;
        for _ in 0..200 {
            if b - a <= tol {
                break;
            }
            let mut t = (a * fb - b * fa) / (fb - fa);
            if !(t > a && t < b) {
                t = 0.5 * (a + b);
            }
            // Keep the bracket shrinking from both ends.
            t = t.clamp(a + 0.01 * (b - a), b - 0.01 * (b - a));
            self.z_at(t, &mut z);
            let ft = self.value(row, &z, t);
            if self.crossed(i, ft) {
                b = t;
                fb = ft;
                if side == -1 {
                    fa *= 0.5;
                }
                side = -1;
            } else {
                a = t;
                fa = ft;
                if side == 1 {
                    fb *= 0.5;
                }
                side = 1;
            }
        }
        (a, b)
    }

    /// The largest tension row value over [0, horizon], to within `tol_value` (sub-intervals
    /// are not halved below the smaller of `tol_time` and [`PEAK_TIME_FLOOR`]): (value, row
    /// index, time [s] it is reached), or None when no tension row exists; [`Exhausted`]
    /// when the step's search work ran out first.
    pub fn peak_tension(&self, horizon: f64, tol_value: f64, tol_time: f64) -> Result<Option<(f64, usize, f64)>, Exhausted> {
        let peak = self.peak_tension_within_budget(horizon, tol_value, tol_time);
        if self.exhausted() {
            return Err(Exhausted);
        }
        Ok(peak)
    }

    fn peak_tension_within_budget(&self, horizon: f64, tol_value: f64, tol_time: f64) -> Option<(f64, usize, f64)> {
        let rows = self.sys.n_guards..self.sys.rows.len();
        if rows.is_empty() {
            return None;
        }
        let m = self.z0.len();
        let va = self.values(rows.clone(), &self.z0, 0.0);
        let mut zb = vec![Complex64::new(0.0, 0.0); m];
        self.z_at(horizon, &mut zb);
        let vb = self.values(rows.clone(), &zb, horizon);
        let mut best = (f64::NEG_INFINITY, 0, 0.0);
        for (k, &v) in va.iter().chain(&vb).enumerate() {
            if v > best.0 {
                best = (v, rows.start + k % rows.len(), if k < rows.len() { 0.0 } else { horizon });
            }
        }
        let floor = tol_time.min(PEAK_TIME_FLOOR);
        let mut stack = vec![(0.0, self.z0.clone(), va, horizon, vb)];
        while let Some((ta, za, va, tb, vb)) = stack.pop() {
            let delta = tb - ta;
            if self.exhausted() {
                break;
            }
            if delta <= floor {
                continue;
            }
            let dev = self.deviation(&za, ta, delta);
            let promising = rows.clone().enumerate().any(|(k, i)| self.bounds(i, va[k], &dev, delta).1 > best.0 + tol_value);
            if !promising {
                continue;
            }
            let mid = 0.5 * (ta + tb);
            let mut zm = vec![Complex64::new(0.0, 0.0); m];
            self.z_at(mid, &mut zm);
            let vm = self.values(rows.clone(), &zm, mid);
            for (k, &v) in vm.iter().enumerate() {
                if v > best.0 {
                    best = (v, rows.start + k, mid);
                }
            }
            stack.push((mid, zm.clone(), vm.clone(), tb, vb));
            stack.push((ta, za, va, mid, vm));
        }
        Some(best)
    }
}
