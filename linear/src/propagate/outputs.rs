//! Output rows projected onto the propagator's coordinates, stored register-blocked and
//! evaluated whole or by subset (the smallest segment tension without all of them).



use crate::kernel::{self, Blocked, Isa};
use crate::{OutputRow, INPUT_NAMES};


/// Output rows projected onto the state: `y = C [s; u_active]`, over the state entries it
/// needs (the q-part only when no row has qd terms) and the inputs some row uses.
/// Identical rows (a load cell is also the last segment of its cable) are evaluated once
/// when that saves a block of [`kernel::LANES`] rows; otherwise every row is stored, in
/// order, and evaluated straight into the output (a row's value does not depend on where
/// it is stored, so both layouts give the same bits).
#[derive(Debug, Clone)]
pub(super) struct OutputMap {
    pub(super) names: Vec<String>,
    pub(super) n_cols: usize,
    pub(super) u_cols: Vec<usize>,
    /// The stored rows.
    pub(super) c: Blocked,
    /// For each row, the index of its stored row; never larger than the row's own index.
    /// `None`: every row is stored at its own index.
    pub(super) source: Option<Vec<usize>>,
    /// If every `|[state; u_active]|` entry is below this, every row is finite (see
    /// [`super::Propagator::outputs_surely_finite`]).
    pub(super) finite_below: f64,
}

/// Stored rows evaluated at a time by the row-subset evaluations (on the stack).
pub(super) const SUBSET_CHUNK: usize = 16 * kernel::LANES;

impl OutputMap {
    /// `project` maps a row to its (q-state, qd-state) coefficient rows.
    pub(super) fn new(
        rows: &[OutputRow],
        n: usize,
        project: impl Fn(&OutputRow) -> (nalgebra::RowDVector<f64>, nalgebra::RowDVector<f64>),
    ) -> Self {
        let uses_qd = rows.iter().any(|r| r.qd.iter().any(|v| *v != 0.0));
        let n_cols = if uses_qd { 2 * n } else { n };
        let u_cols: Vec<usize> = (0..INPUT_NAMES.len())
            .filter(|&k| rows.iter().any(|r| r.u[k] != 0.0))
            .collect();
        let mut all: Vec<Vec<f64>> = Vec::with_capacity(rows.len());
        let mut distinct: Vec<usize> = Vec::new();
        let mut source = Vec::with_capacity(rows.len());
        for row in rows {
            let (cq, cv) = project(row);
            let mut coefficients: Vec<f64> = cq.iter().copied().collect();
            if uses_qd {
                coefficients.extend(cv.iter());
            }
            coefficients.extend(u_cols.iter().map(|&k| row.u[k]));
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            let key = bits(&coefficients);
            match distinct.iter().position(|&d| bits(&all[d]) == key) {
                Some(i) => source.push(i),
                None => {
                    source.push(distinct.len());
                    distinct.push(all.len());
                }
            }
            all.push(coefficients);
        }
        let n_c = n_cols + u_cols.len();
        let dedup = distinct.len().div_ceil(kernel::LANES) < rows.len().div_ceil(kernel::LANES);
        let (c, source) = if dedup {
            (
                Blocked::from_fn(distinct.len(), n_c, |i, j| all[distinct[i]][j]),
                Some(source),
            )
        } else {
            (Blocked::from_fn(rows.len(), n_c, |i, j| all[i][j]), None)
        };
        // |y_i| <= sum_j |c_ij| |x_j| < S T with S the largest absolute row sum; T =
        // MAX / (2 S) leaves a factor 2 for rounding (relative n eps), so no partial sum
        // or product can overflow. S = 0: any finite x gives 0.
        let s_max = (0..c.rows())
            .map(|i| c.row(i).map(f64::abs).sum::<f64>())
            .fold(0.0, f64::max);
        let finite_below = if s_max > 0.0 {
            f64::MAX / (2.0 * s_max)
        } else {
            f64::INFINITY
        };
        OutputMap {
            names: rows.iter().map(|r| r.name.clone()).collect(),
            n_cols,
            u_cols,
            c,
            source,
            finite_below,
        }
    }

    #[inline]
    pub(super) fn active_inputs(&self, u: &[f64; 9]) -> [f64; 9] {
        let mut ua = [0.0; 9];
        for (a, &k) in self.u_cols.iter().enumerate() {
            ua[a] = u[k];
        }
        ua
    }

    #[inline]
    pub(super) fn eval(&self, isa: Isa, state: &[f64], u: &[f64; 9], out: &mut [f64]) {
        assert_eq!(out.len(), self.names.len(), "output buffer length");
        let ua = self.active_inputs(u);
        let n_stored = self.c.rows();
        kernel::gemv(
            isa,
            &self.c,
            &state[..self.n_cols],
            &ua[..self.u_cols.len()],
            &mut out[..n_stored],
        );
        if let Some(source) = &self.source {
            // Spread from the back: source[i] <= i, so out[source[i]] still holds its
            // distinct value when row i is written.
            for i in (0..out.len()).rev() {
                out[i] = out[source[i]];
            }
        }
    }

    /// The stored row of output row `i`.
    #[inline]
    pub(super) fn stored(&self, i: usize) -> usize {
        match &self.source {
            Some(s) => s[i],
            None => i,
        }
    }

    /// `emit(k, y)` for each `k` in `0..n` with `y` the value of output row `row_of(k)`,
    /// evaluating only the blocks of stored rows those rows need (in chunks on the stack).
    #[inline]
    pub(super) fn eval_subset(
        &self,
        isa: Isa,
        state: &[f64],
        u: &[f64; 9],
        n: usize,
        row_of: impl Fn(usize) -> usize,
        mut emit: impl FnMut(usize, f64),
    ) {
        const L: usize = kernel::LANES;
        if n == 0 {
            return;
        }
        let (mut lo, mut hi) = (usize::MAX, 0);
        for k in 0..n {
            let r = row_of(k);
            assert!(r < self.names.len(), "output row {r} out of range");
            let d = self.stored(r);
            lo = lo.min(d);
            hi = hi.max(d);
        }
        let ua = self.active_inputs(u);
        let (x, extra) = (&state[..self.n_cols], &ua[..self.u_cols.len()]);
        let mut buf = [0.0; SUBSET_CHUNK];
        let n_stored = self.c.rows();
        let mut b = lo / L;
        let last = hi / L;
        while b <= last {
            let end = (b + SUBSET_CHUNK / L).min(last + 1);
            let (first_row, end_row) = (b * L, (end * L).min(n_stored));
            kernel::gemv_blocks(
                isa,
                &self.c,
                b..end,
                x,
                extra,
                &mut buf[..end_row - first_row],
            );
            for k in 0..n {
                let d = self.stored(row_of(k));
                if (first_row..end_row).contains(&d) {
                    emit(k, buf[d - first_row]);
                }
            }
            b = end;
        }
    }

    /// Whether every entry of `[state; u_active]` is below `finite_below` in magnitude.
    #[inline]
    pub(super) fn surely_finite(&self, isa: Isa, state: &[f64], u: &[f64; 9]) -> bool {
        let t = self.finite_below;
        // A NaN fails the comparison too. Branch-free so that it vectorises.
        let state_ok = kernel::all_below(isa, &state[..self.n_cols], t);
        let u_ok = self
            .u_cols
            .iter()
            .fold(true, |ok, &k| ok & (u[k].abs() < t));
        state_ok & u_ok
    }
}

/// The smallest of `values`, as `values.fold(INFINITY, f64::min)` (NaNs are skipped, all
/// NaN or empty gives infinity), with independent chains.
///
/// The chains keep `v` when `v < m` ([`kernel::min_chains`]): `f64::min` but for which of
/// two equal values is kept, which matters only for +0 and -0 (handled below).
#[inline]
pub(super) fn min_of(isa: Isa, values: &[f64]) -> f64 {
    let r = kernel::min_chains(isa, values);
    if r == 0.0 {
        // +0 and -0 compare equal: which one a fold returns depends on the order.
        return values.iter().copied().fold(f64::INFINITY, f64::min);
    }
    r
}
