//! The direct integrator: the first-order hold of the whole state through the matrix
//! exponential of the augmented system (scipy's `cont2discrete` 'foh').


use nalgebra::DMatrix;

use crate::kernel::Blocked;
use crate::modes::symmetric_part;
use crate::{LinearError, LinearModel, Shown};

use super::cache::Cache;
use super::FLUSH_BELOW;


#[derive(Debug, Clone)]
pub(super) struct DirectCore {
    /// Balanced state matrix for x_hat = [q; qd / omega_scale].
    pub(super) a_hat: DMatrix<f64>,
    /// Balanced forcing per compressed input, [0; M^-1 U / omega_scale].
    pub(super) b_hat: DMatrix<f64>,
    /// Power of two near the largest natural frequency: balancing q against qd keeps the
    /// exponential's norm near w_max h instead of w_max^2 h.
    pub(super) omega_scale: f64,
    pub(super) cache: Cache<DirectDisc>,
}

/// `x' = E [x; w0; w1]`, E of 2n x (2n + 2r).
#[derive(Debug, Clone)]
pub(super) struct DirectDisc {
    pub(super) e: Blocked,
}

impl DirectCore {
    /// The discretisation for step `h` [s], from the cache or made and kept there.
    pub(super) fn discretisation(&mut self, h: f64) -> Result<&DirectDisc, LinearError> {
        let DirectCore { cache, a_hat, b_hat, omega_scale } = self;
        cache.get_or_insert(h, |h| direct_disc(a_hat, b_hat, *omega_scale, h))
    }

    pub(super) fn new(model: &LinearModel, basis: &DMatrix<f64>) -> Result<Self, LinearError> {
        crate::modes::check_pair(&model.mass, &model.stiffness)?;
        let n = model.n_dof();
        let r = basis.ncols();
        let mass = symmetric_part(&model.mass);
        let chol = mass
            .cholesky()
            .ok_or(LinearError::MassNotPositiveDefinite)?;
        // The model must have a positive definite K for the static start and the modes;
        // reject a singular one here too, so that both integrators accept the same models.
        crate::statics::stiffness_cholesky(&model.stiffness)?;
        let damping = model.damping_matrix()?;
        let mk = chol.solve(&symmetric_part(&model.stiffness));
        let md = chol.solve(&damping);
        let mb = chol.solve(basis);
        let omega_scale = pow2(norm1(&mk).sqrt());
        let mut a_hat = DMatrix::zeros(2 * n, 2 * n);
        for i in 0..n {
            a_hat[(i, n + i)] = omega_scale;
        }
        a_hat
            .view_mut((n, 0), (n, n))
            .copy_from(&(-mk / omega_scale));
        a_hat.view_mut((n, n), (n, n)).copy_from(&(-md));
        let mut b_hat = DMatrix::zeros(2 * n, r);
        b_hat
            .view_mut((n, 0), (n, r))
            .copy_from(&(mb / omega_scale));
        Ok(DirectCore {
            a_hat,
            b_hat,
            omega_scale,
            cache: Cache::default(),
        })
    }
}

/// The power of two nearest to x > 0 (exact scaling factor), clamped to 2^+-500.
pub(super) fn pow2(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return 1.0;
    }
    2.0_f64.powi((x.log2().round() as i32).clamp(-500, 500))
}

/// Largest absolute column sum.
pub(super) fn norm1(m: &DMatrix<f64>) -> f64 {
    m.column_iter()
        .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

pub(super) fn direct_disc(
    a_hat: &DMatrix<f64>,
    b_hat: &DMatrix<f64>,
    omega_scale: f64,
    h: f64,
) -> Result<DirectDisc, LinearError> {
    let nn = a_hat.nrows();
    let n = nn / 2;
    let r = b_hat.ncols();
    let rho = {
        let v = norm1(a_hat) * h;
        if v > 0.0 {
            v
        } else {
            1.0
        }
    };
    // Input columns and the hold's ramp coupling are scaled by powers of two so that every
    // block of the augmented matrix has about the norm of A h: the exponential's error is
    // relative to the whole matrix's norm, which a large forcing block would dominate.
    let sigma: Vec<f64> = (0..r)
        .map(|k| pow2(rho / (b_hat.column(k).lp_norm(1) * h)))
        .collect();
    let tau: Vec<f64> = sigma.iter().map(|s| pow2(rho * s / h)).collect();
    let size = nn + 2 * r;
    let mut z = DMatrix::zeros(size, size);
    z.view_mut((0, 0), (nn, nn)).copy_from(&(a_hat * h));
    for k in 0..r {
        z.view_mut((0, nn + k), (nn, 1))
            .copy_from(&(b_hat.column(k) * (sigma[k] * h)));
        z[(nn + k, nn + r + k)] = h * tau[k] / sigma[k];
    }
    let ez = balanced_exp(z);
    if ez.iter().any(|v| !v.is_finite()) {
        return Err(LinearError::Numerical(format!(
            "the matrix exponential for h = {} s is not finite",
            Shown(h)
        )));
    }
    // Undo the balancing: x = T x_hat with T = diag(I, omega_scale I); w_tilde = w / sigma,
    // v_tilde = v / tau.
    let e = Blocked::from_fn(nn, nn + 2 * r, |i, j| {
        let col_scale = if j < n {
            1.0
        } else if j < nn {
            1.0 / omega_scale
        } else if j < nn + r {
            1.0 / sigma[j - nn]
        } else {
            1.0 / tau[j - nn - r]
        };
        let row_scale = if i < n { 1.0 } else { omega_scale };
        let v = ez[(i, j)] * row_scale * col_scale;
        if v.abs() < FLUSH_BELOW {
            0.0
        } else {
            v
        }
    });
    Ok(DirectDisc { e })
}

/// The largest 1-norm of a balanced `Z` whose exponential is computed ([`balanced_exp`]),
/// well below the 1e30 where nalgebra's estimate of `||Z^10||` overflows.
pub(super) const MAX_EXP_NORM: f64 = 1e25;

/// `exp(Z)` through a diagonal similarity `D^-1 Z D` (powers of two, so exact) that brings
/// each row's and column's off-diagonal norms together (Parlett and Reinsch, as LAPACK's
/// `dgebal` without permutations): the scaling-and-squaring error is relative to the
/// norm of the matrix, which balancing can lower by orders of magnitude for the mixed
/// units of q [rad], qd [rad/s] and the forcing blocks.
pub(super) fn balanced_exp(mut z: DMatrix<f64>) -> DMatrix<f64> {
    let n = z.nrows();
    // A non-finite entry, or entries so large that a row's or column's sum overflows
    // (parameters whose ratios overflow, e.g. a sheave of 1e-300 kg), has no exponential
    // here: NaN, which the caller reports. Balancing an infinite sum would never end
    // (inf >= 2 inf).
    if z.iter().any(|v| !v.is_finite()) || !norm1(&z).is_finite() || !norm1(&z.transpose()).is_finite() {
        return DMatrix::from_element(n, n, f64::NAN);
    }
    let mut d = vec![1.0_f64; n];
    // Each accepted rescaling lowers a row-plus-column norm by 5 %, so this terminates;
    // the cap only bounds the work for pathological inputs.
    for _ in 0..200 {
        let mut converged = true;
        for i in 0..n {
            let mut c = 0.0;
            let mut r = 0.0;
            for j in 0..n {
                if j != i {
                    c += z[(j, i)].abs();
                    r += z[(i, j)].abs();
                }
            }
            if c == 0.0 || r == 0.0 || !(c.is_finite() && r.is_finite()) {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            let (mut c2, mut r2) = (c, r);
            while c2 < r2 / 2.0 {
                c2 *= 2.0;
                r2 /= 2.0;
                f *= 2.0;
            }
            while c2 >= r2 * 2.0 {
                c2 /= 2.0;
                r2 *= 2.0;
                f /= 2.0;
            }
            if (c2 + r2) < 0.95 * s {
                converged = false;
                d[i] *= f;
                for j in 0..n {
                    z[(i, j)] /= f;
                    z[(j, i)] *= f;
                }
            }
        }
        if converged {
            break;
        }
    }
    // nalgebra's exponential estimates ||Z^10||^(1/10) to choose its squarings: beyond a
    // norm of about 1e30 that overflows, the count becomes u64::MAX and it never returns.
    if z.iter().any(|v| !v.is_finite()) || norm1(&z) > MAX_EXP_NORM {
        return DMatrix::from_element(n, n, f64::NAN);
    }
    let mut e = z.exp();
    for j in 0..n {
        for i in 0..n {
            e[(i, j)] *= d[i] / d[j];
        }
    }
    e
}
