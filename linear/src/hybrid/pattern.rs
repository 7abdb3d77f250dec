//! One combination of switch states (a [`Pattern`]) and the linear system it gives.
//!
//! In a pattern every slack segment's terms are out of the equations, every slipping
//! bearing adds its friction moment (linear in the tensions, so in the state), and every
//! stuck sheave's DOF is removed. The free DOFs F then obey
//!
//! ```text
//!     M_FF qdd_F + D_FF qd_F + K_FF q_F = B_F u + f_F - K_FZ alpha_Z
//! ```
//!
//! i.e. `x' = A x + E w` with `x = [q_F; qd_F]` and `w = [u; 1; alpha_Z]`. Guards and
//! tension rows are affine in (x, w): `r = x_coef . x + w_coef . w`.

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

use super::modal::ModalBasis;
use super::{BearingFriction, HybridModel, HybridOptions, N_U};
use crate::LinearError;

/// State of one bearing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Bearing {
    /// At rest, held by static friction.
    Stuck,
    /// Rotating; +1 or -1 is the sign of alpha'.
    Slipping(i8),
}

/// Which segments are slack and what each bearing does.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Pattern {
    /// One per segment.
    pub slack: Vec<bool>,
    /// One per bearing (empty when friction is off).
    pub bearings: Vec<Bearing>,
}

impl Pattern {
    /// Every segment taut, every bearing with a friction moment stuck (the state at static
    /// equilibrium; [`BearingFriction::at_rest`]).
    pub fn at_rest(model: &HybridModel, options: &HybridOptions) -> Self {
        Pattern {
            slack: vec![false; model.segments.len()],
            bearings: if options.friction { model.bearings.iter().map(BearingFriction::at_rest).collect() } else { Vec::new() },
        }
    }

    /// Number of slack segments.
    pub fn n_slack(&self) -> usize {
        self.slack.iter().filter(|&&s| s).count()
    }
}

/// What a row of a [`PatternSystem`] is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum RowKind {
    /// Guard on segment s's elastic elongation: `e_s` while taut, `-e_s` while slack.
    Segment(usize),
    /// Guard of a slipping bearing: `sigma alpha'`.
    Velocity(usize),
    /// Guard of a stuck bearing: `kappa N - sign lambda` (sign +1 and -1).
    StickLimit(usize, f64),
    /// Tension of a taut segment (not a guard): tracked for the peak.
    Tension(usize),
}

/// An affine function of the reduced state and the extended input.
#[derive(Debug, Clone)]
pub(crate) struct Row {
    pub kind: RowKind,
    pub x: DVector<f64>,
    pub w: DVector<f64>,
    /// `x . V`: the row on the modal coordinates.
    pub modal: Vec<Complex64>,
    /// `|x . V|` elementwise, for the bounds of [`super::search`].
    pub modal_abs: Vec<f64>,
}

/// A row over the full (q, qd, u, 1) before the stuck DOFs are taken out.
struct FullRow {
    q: DVector<f64>,
    qd: DVector<f64>,
    u: DVector<f64>,
    c: f64,
}

impl FullRow {
    fn zero(n: usize) -> Self {
        FullRow { q: DVector::zeros(n), qd: DVector::zeros(n), u: DVector::zeros(N_U), c: 0.0 }
    }
    fn add(&mut self, s: f64, q: &DVector<f64>, qd: &DVector<f64>, u: &DVector<f64>) {
        self.q.axpy(s, q, 1.0);
        self.qd.axpy(s, qd, 1.0);
        self.u.axpy(s, u, 1.0);
    }
}

/// The linear system of one pattern, decomposed for exact propagation.
#[derive(Debug, Clone)]
pub(crate) struct PatternSystem {
    /// Free DOFs, ascending.
    pub free: Vec<usize>,
    /// Stuck DOFs, ascending (their alpha values are the tail of w).
    pub stuck: Vec<usize>,
    pub basis: ModalBasis,
    /// `V^-1 E` (2 n_free x n_w).
    pub modal_input: DMatrix<Complex64>,
    /// Guards first, then tension rows.
    pub rows: Vec<Row>,
    pub n_guards: usize,
}

impl PatternSystem {
    /// Length of w: nine inputs, the constant 1, the stuck angles.
    pub fn n_w(&self) -> usize {
        N_U + 1 + self.stuck.len()
    }

    pub fn build(model: &HybridModel, pattern: &Pattern, options: &HybridOptions) -> Result<Self, LinearError> {
        let n = model.n;
        let mut k = model.stiffness_rest.clone();
        let mut d = model.damping_rest.clone();
        let mut b = model.input_rest.clone();
        for (j, seg) in model.segments.iter().enumerate() {
            if !pattern.slack[j] {
                k += &seg.g * seg.row.q.transpose();
                d += &seg.g * seg.row.qd.transpose();
                b -= &seg.g * seg.row.u.transpose();
            }
        }
        // Radial load N of each bearing: the tension sum of its taut segments.
        let radial = |i: usize| -> FullRow {
            let mut r = FullRow::zero(n);
            for &s in &model.bearings[i].segments {
                if !pattern.slack[s] {
                    let row = &model.segments[s].row;
                    r.add(1.0, &row.q, &row.qd, &row.u);
                }
            }
            r
        };
        let mut stuck = Vec::new();
        for (i, state) in pattern.bearings.iter().enumerate() {
            let br = &model.bearings[i];
            match *state {
                Bearing::Stuck => stuck.push(br.dof),
                Bearing::Slipping(sigma) => {
                    // Moment -sigma kappa N on the right-hand side, i.e. +sigma kappa N on the left.
                    let nr = radial(i);
                    let s = sigma as f64 * br.moment_per_tension;
                    let dof = br.dof;
                    for c in 0..n {
                        k[(dof, c)] += s * nr.q[c];
                        d[(dof, c)] += s * nr.qd[c];
                    }
                    for c in 0..N_U {
                        b[(dof, c)] -= s * nr.u[c];
                    }
                }
            }
        }
        stuck.sort_unstable();
        let free: Vec<usize> = (0..n).filter(|i| stuck.binary_search(i).is_err()).collect();
        let nf = free.len();
        let nz = stuck.len();
        let n_w = N_U + 1 + nz;
        let sub = |m: &DMatrix<f64>, rows: &[usize], cols: &[usize]| DMatrix::from_fn(rows.len(), cols.len(), |i, j| m[(rows[i], cols[j])]);
        let m_ff = sub(&model.mass, &free, &free);
        let chol = m_ff.cholesky().ok_or(LinearError::MassNotPositiveDefinite)?;
        let k_ff = sub(&k, &free, &free);
        let d_ff = sub(&d, &free, &free);
        let mut rhs_w = DMatrix::zeros(nf, n_w);
        for (i, &fi) in free.iter().enumerate() {
            for c in 0..N_U {
                rhs_w[(i, c)] = b[(fi, c)];
            }
            rhs_w[(i, N_U)] = model.forcing[fi];
            for (zc, &zi) in stuck.iter().enumerate() {
                rhs_w[(i, N_U + 1 + zc)] = -k[(fi, zi)];
            }
        }
        let a_low_q = -chol.solve(&k_ff);
        let a_low_qd = -chol.solve(&d_ff);
        let e_low = chol.solve(&rhs_w);
        let mut a = DMatrix::zeros(2 * nf, 2 * nf);
        let mut e = DMatrix::zeros(2 * nf, n_w);
        for i in 0..nf {
            a[(i, nf + i)] = 1.0;
            for j in 0..nf {
                a[(nf + i, j)] = a_low_q[(i, j)];
                a[(nf + i, nf + j)] = a_low_qd[(i, j)];
            }
            for c in 0..n_w {
                e[(nf + i, c)] = e_low[(i, c)];
            }
        }
        let basis = ModalBasis::new(&a)?;
        let to_complex = |m: &DMatrix<f64>| m.map(|v| Complex64::new(v, 0.0));
        let modal_input = &basis.v_inv * to_complex(&e);

        let reduce = |r: &FullRow| -> (DVector<f64>, DVector<f64>) {
            let mut x = DVector::zeros(2 * nf);
            for (i, &fi) in free.iter().enumerate() {
                x[i] = r.q[fi];
                x[nf + i] = r.qd[fi];
            }
            let mut w = DVector::zeros(n_w);
            w.rows_mut(0, N_U).copy_from(&r.u);
            w[N_U] = r.c;
            for (zc, &zi) in stuck.iter().enumerate() {
                w[N_U + 1 + zc] = r.q[zi];
            }
            (x, w)
        };
        let mut affine: Vec<(RowKind, DVector<f64>, DVector<f64>)> = Vec::new();
        if options.slack {
            for (j, seg) in model.segments.iter().enumerate() {
                let sign = if pattern.slack[j] { -1.0 } else { 1.0 };
                let mut r = FullRow::zero(n);
                r.add(sign, &seg.row.q, &DVector::zeros(n), &seg.elastic_u);
                let (x, w) = reduce(&r);
                affine.push((RowKind::Segment(j), x, w));
            }
        }
        for (i, state) in pattern.bearings.iter().enumerate() {
            let br = &model.bearings[i];
            match *state {
                // A bearing without a friction moment turns freely: coming to rest it
                // turns on, so its speed is no guard (it would stop at every zero of it to
                // find a zero stick limit and "slip" the other way).
                Bearing::Slipping(_) if !br.has_friction() => {}
                Bearing::Slipping(sigma) => {
                    let mut r = FullRow::zero(n);
                    r.qd[br.dof] = sigma as f64;
                    let (x, w) = reduce(&r);
                    affine.push((RowKind::Velocity(i), x, w));
                }
                Bearing::Stuck => {
                    // lambda = M_sF qdd_F + K_s. q + D_s. qd - f_s - B_s. u, with qdd_F from
                    // the free DOFs' equations (rows nf.. of A and E).
                    let s = br.dof;
                    let mut lam = FullRow::zero(n);
                    for c in 0..n {
                        lam.q[c] = k[(s, c)];
                        lam.qd[c] = d[(s, c)];
                    }
                    for c in 0..N_U {
                        lam.u[c] = -b[(s, c)];
                    }
                    lam.c = -model.forcing[s];
                    let (mut lx, mut lw) = reduce(&lam);
                    for (i2, &fi) in free.iter().enumerate() {
                        let msf = model.mass[(s, fi)];
                        if msf != 0.0 {
                            for j in 0..2 * nf {
                                lx[j] += msf * a[(nf + i2, j)];
                            }
                            for c in 0..n_w {
                                lw[c] += msf * e[(nf + i2, c)];
                            }
                        }
                    }
                    let nr = radial(i);
                    let (nx, nw) = reduce(&nr);
                    let kappa = br.moment_per_tension;
                    for sign in [1.0, -1.0] {
                        affine.push((RowKind::StickLimit(i, sign), kappa * &nx - sign * &lx, kappa * &nw - sign * &lw));
                    }
                }
            }
        }
        let n_guards = affine.len();
        for (j, seg) in model.segments.iter().enumerate() {
            if !pattern.slack[j] {
                let mut r = FullRow::zero(n);
                r.add(1.0, &seg.row.q, &seg.row.qd, &seg.row.u);
                let (x, w) = reduce(&r);
                affine.push((RowKind::Tension(j), x, w));
            }
        }
        let rows = affine
            .into_iter()
            .map(|(kind, x, w)| {
                let modal: Vec<Complex64> = (0..2 * nf).map(|c| (0..2 * nf).map(|r| basis.v[(r, c)] * x[r]).sum()).collect();
                let modal_abs = modal.iter().map(|c| c.norm()).collect();
                Row { kind, x, w, modal, modal_abs }
            })
            .collect();
        Ok(PatternSystem { free, stuck, basis, modal_input, rows, n_guards })
    }

    /// Modal coordinates of the full physical state.
    pub fn to_modal(&self, q: &DVector<f64>, qd: &DVector<f64>) -> Vec<Complex64> {
        let nf = self.free.len();
        let x: Vec<f64> = self.free.iter().map(|&i| q[i]).chain(self.free.iter().map(|&i| qd[i])).collect();
        (0..2 * nf).map(|r| (0..2 * nf).map(|c| self.basis.v_inv[(r, c)] * x[c]).sum()).collect()
    }

    /// Write the free DOFs' q and qd from modal coordinates (stuck DOFs are left as they are;
    /// their qd is 0).
    pub fn write_state(&self, z: &[Complex64], q: &mut DVector<f64>, qd: &mut DVector<f64>) {
        let nf = self.free.len();
        for r in 0..2 * nf {
            let v: f64 = (0..2 * nf).map(|c| (self.basis.v[(r, c)] * z[c]).re).sum();
            if r < nf {
                q[self.free[r]] = v;
            } else {
                qd[self.free[r - nf]] = v;
            }
        }
        for &s in &self.stuck {
            qd[s] = 0.0;
        }
    }

    /// The extended input w at the start of an interval and its slope.
    pub fn extended_input(&self, u: &[f64; N_U], du: &[f64; N_U], q: &DVector<f64>) -> (DVector<f64>, DVector<f64>) {
        let n_w = self.n_w();
        let mut w0 = DVector::zeros(n_w);
        let mut w1 = DVector::zeros(n_w);
        for c in 0..N_U {
            w0[c] = u[c];
            w1[c] = du[c];
        }
        w0[N_U] = 1.0;
        for (zc, &zi) in self.stuck.iter().enumerate() {
            w0[N_U + 1 + zc] = q[zi];
        }
        (w0, w1)
    }
}

impl PatternSystem {
    /// A row's value at a physical state (no modal coordinates needed).
    pub fn row_at(&self, row: &Row, q: &DVector<f64>, qd: &DVector<f64>, w: &DVector<f64>) -> f64 {
        let nf = self.free.len();
        let mut v = row.w.dot(w);
        for (i, &fi) in self.free.iter().enumerate() {
            v += row.x[i] * q[fi] + row.x[nf + i] * qd[fi];
        }
        v
    }

    /// `sum |coefficient * value|` of a row at a physical state: the size of the terms
    /// whose rounding the row's value carries.
    pub fn row_magnitude(&self, row: &Row, q: &DVector<f64>, qd: &DVector<f64>, w: &DVector<f64>) -> f64 {
        let nf = self.free.len();
        let mut v: f64 = row.w.iter().zip(w.iter()).map(|(a, b)| (a * b).abs()).sum();
        for (i, &fi) in self.free.iter().enumerate() {
            v += (row.x[i] * q[fi]).abs() + (row.x[nf + i] * qd[fi]).abs();
        }
        v
    }
}
