//! Input compression: gravity and the nine inputs reduced once to the column space of
//! their forcing, so that a step multiplies by a few directions instead of ten.


use nalgebra::{DMatrix, DVector};

use super::INPUT_RANK_TOLERANCE;



/// Gravity plus the nine inputs.
pub(super) const INPUT_SLOTS: usize = 1 + 9;

/// `[f_g B] v = U w` with `v = [1; u]` (or `[0; du]` for slopes) and `w = W v`, U of full
/// column rank r.
#[derive(Debug, Clone)]
pub(super) struct InputMap {
    pub(super) rank: usize,
    /// Slots of v (0 = gravity, 1 + k = input k) with a non-zero forcing column.
    pub(super) active: Vec<usize>,
    /// W restricted to the active slots, row-major r x active.len().
    pub(super) w: Vec<f64>,
}

impl InputMap {
    /// The map and the basis U (n x r).
    pub(super) fn new(gravity: &DVector<f64>, input_matrix: &DMatrix<f64>) -> (Self, DMatrix<f64>) {
        let n = gravity.len();
        let column = |slot: usize| {
            if slot == 0 {
                gravity.clone_owned()
            } else {
                input_matrix.column(slot - 1).into_owned()
            }
        };
        // Exactly zero columns (surge and heave displacements always cancel; velocities
        // without rope damping) stay exactly out of the map.
        let active: Vec<usize> = (0..INPUT_SLOTS)
            .filter(|&s| column(s).iter().any(|v| *v != 0.0))
            .collect();
        if active.is_empty() {
            return (
                InputMap {
                    rank: 0,
                    active,
                    w: Vec::new(),
                },
                DMatrix::zeros(n, 0),
            );
        }
        let norms: Vec<f64> = active.iter().map(|&s| column(s).norm()).collect();
        let na = active.len();
        let mut unit = DMatrix::zeros(n, na);
        for (a, &slot) in active.iter().enumerate() {
            unit.set_column(a, &(column(slot) / norms[a]));
        }
        // Column subset selection by pivoted modified Gram-Schmidt: the basis is made of
        // actual (normalised) forcing columns and every other column is expressed in it.
        // An orthogonal basis (SVD) would be as exact norm-wise, but it mixes the rows:
        // gravity, which acts on phi alone, would come back with rounding-level moments on
        // the sheaves, and the sheaves are some 1e4 times more compliant than the stinger.
        let mut residual = unit.clone();
        let mut chosen: Vec<usize> = Vec::new();
        // The triangular factor of the selection: unit column a = sum_k factor[k][a] q_k,
        // plus what is left below the tolerance for the columns not chosen.
        let mut factor: Vec<Vec<f64>> = Vec::new();
        loop {
            let best = (0..na)
                .filter(|a| !chosen.contains(a))
                .map(|a| (a, residual.column(a).norm()))
                .fold(None, |acc: Option<(usize, f64)>, (a, r)| match acc {
                    Some((_, rb)) if rb >= r => acc,
                    _ => Some((a, r)),
                });
            let Some((pick, norm)) = best else { break };
            if norm <= INPUT_RANK_TOLERANCE {
                break;
            }
            let q = residual.column(pick) / norm;
            let mut projections = vec![0.0; na];
            projections[pick] = norm;
            for a in 0..na {
                if !chosen.contains(&a) && a != pick {
                    // Twice, for orthogonality to rounding level (Kahan's "twice is enough").
                    for _ in 0..2 {
                        let c = q.dot(&residual.column(a));
                        residual.column_mut(a).axpy(-c, &q, 1.0);
                        projections[a] += c;
                    }
                }
            }
            factor.push(projections);
            chosen.push(pick);
        }
        let rank = chosen.len();
        let mut basis = DMatrix::zeros(n, rank);
        for (k, &a) in chosen.iter().enumerate() {
            basis.set_column(k, &unit.column(a));
        }
        // Coefficients of each active column in the chosen ones: the least-squares solution
        // from the triangular factor (back substitution on the chosen columns' part of it,
        // whose diagonal is each pick's residual norm, above the tolerance). The normal
        // equations squared the condition of a basis with a nearly dependent column (a
        // residual of 3e-9 in Audacia's quasi-static split): their Cholesky factorisation
        // failed and every column not chosen, heave among them, lost its forcing.
        // Chosen columns map to themselves exactly.
        let mut w = vec![0.0; rank * na];
        for a in 0..na {
            if let Some(k) = chosen.iter().position(|&c| c == a) {
                w[k * na + a] = norms[a];
                continue;
            }
            let mut x = vec![0.0; rank];
            for j in (0..rank).rev() {
                let tail: f64 = (j + 1..rank).map(|l| factor[j][chosen[l]] * x[l]).sum();
                x[j] = (factor[j][a] - tail) / factor[j][chosen[j]];
            }
            for k in 0..rank {
                w[k * na + a] = x[k] * norms[a];
            }
        }
        (InputMap { rank, active, w }, basis)
    }

    /// `w0 = W [1; u0]` and `w1 = W [0; du]` (the first `rank` entries; the rest are left
    /// alone). Each entry is `0 + c_1 v_1 + c_2 v_2 + ..` over the active slots in order.
    #[inline]
    pub(super) fn apply(
        &self,
        u0: &[f64; 9],
        du: &[f64; 9],
        w0: &mut [f64; INPUT_SLOTS],
        w1: &mut [f64; INPUT_SLOTS],
    ) {
        let v0: [f64; INPUT_SLOTS] = std::array::from_fn(|s| if s == 0 { 1.0 } else { u0[s - 1] });
        let v1: [f64; INPUT_SLOTS] = std::array::from_fn(|s| if s == 0 { 0.0 } else { du[s - 1] });
        // The active slots' values once (not per row, and without a branch per term).
        let na = self.active.len();
        if na == 0 {
            return; // rank 0: no forcing at all
        }
        let mut g0 = [0.0; INPUT_SLOTS];
        let mut g1 = [0.0; INPUT_SLOTS];
        for (a, &slot) in self.active.iter().enumerate() {
            g0[a] = v0[slot];
            g1[a] = v1[slot];
        }
        let (g0, g1) = (&g0[..na], &g1[..na]);
        for (k, row) in self.w.chunks_exact(na).take(self.rank).enumerate() {
            let (mut a0, mut a1) = (0.0, 0.0);
            for ((&c, &x0), &x1) in row.iter().zip(g0).zip(g1) {
                a0 += c * x0;
                a1 += c * x1;
            }
            w0[k] = a0;
            w1[k] = a1;
        }
    }
}
