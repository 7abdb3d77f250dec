//! The exact solution of `x' = A x + E w(t)` with `w` linear in time, in the eigenvector
//! basis of A (any damping: A need not be symmetric or classically damped).
//!
//! With `A = V diag(lambda) V^-1`, `z = V^-1 x` and `w(s) = w0 + w1 s`, each modal
//! coordinate obeys `z_k' = lambda_k z_k + beta0_k + beta1_k s` (`beta = V^-1 E w`), whose
//! solution is
//!
//! ```text
//!     z_k(s) = e^{lambda s} z_k(0) + s phi1(lambda s) beta0_k + s^2 phi2(lambda s) beta1_k
//! ```
//!
//! with `phi1(x) = (e^x - 1)/x` and `phi2(x) = (e^x - 1 - x)/x^2` (both entire; evaluated
//! by their Taylor series near 0, so a zero eigenvalue of a free-falling body is exact).
//! Evaluating the state at an arbitrary time costs one exponential per mode, which is what
//! event location needs.
//!
//! A defective A (a degree of freedom with neither stiffness nor damping, whose rigid-body
//! motion is a Jordan block) has no eigenvector basis; [`ModalBasis::new`] refuses it
//! rather than return a basis that loses all accuracy.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self, ComputeEigenvectors};
use faer::diag::Diag;
use faer::{Mat, Par};
use nalgebra::DMatrix;
use num_complex::Complex64;

use crate::LinearError;

/// Largest accepted condition number (1-norm) of the eigenvector matrix: beyond it the
/// basis is numerically defective and results would carry `cond * 1e-16` relative errors.
pub const MAX_BASIS_CONDITION: f64 = 1e10;

/// The eigendecomposition of a real state matrix.
#[derive(Debug, Clone)]
pub(crate) struct ModalBasis {
    /// Eigenvalues [1/s]; complex-conjugate pairs are adjacent.
    pub lambda: Vec<Complex64>,
    /// Right eigenvectors, one per column.
    pub v: DMatrix<Complex64>,
    /// `V^-1`.
    pub v_inv: DMatrix<Complex64>,
}

impl ModalBasis {
    /// Decompose `a` (square, finite). Sequential: an FMU must not spawn threads.
    pub fn new(a: &DMatrix<f64>) -> Result<Self, LinearError> {
        let m = a.nrows();
        if m == 0 {
            // Every DOF stuck: nothing moves.
            return Ok(ModalBasis { lambda: Vec::new(), v: DMatrix::zeros(0, 0), v_inv: DMatrix::zeros(0, 0) });
        }
        let fa = Mat::<f64>::from_fn(m, m, |i, j| a[(i, j)]);
        let mut s_re = Diag::<f64>::zeros(m);
        let mut s_im = Diag::<f64>::zeros(m);
        let mut u = Mat::<f64>::zeros(m, m);
        let params = unblocked_params();
        let mut buf = MemBuffer::new(evd::evd_scratch::<f64>(
            m,
            ComputeEigenvectors::No,
            ComputeEigenvectors::Yes,
            Par::Seq,
            params,
        ));
        evd::evd_real(
            fa.as_ref(),
            s_re.as_mut(),
            s_im.as_mut(),
            None,
            Some(u.as_mut()),
            Par::Seq,
            MemStack::new(&mut buf),
            params,
        )
        .map_err(|e| LinearError::Numerical(format!("eigendecomposition of the state matrix: {e:?}")))?;
        // faer returns a conjugate pair as two adjacent real columns (re, im).
        let mut lambda = Vec::with_capacity(m);
        let mut v = DMatrix::<Complex64>::zeros(m, m);
        let mut j = 0;
        while j < m {
            if s_im[j] == 0.0 || j + 1 == m {
                lambda.push(Complex64::new(s_re[j], 0.0));
                for i in 0..m {
                    v[(i, j)] = Complex64::new(u[(i, j)], 0.0);
                }
                j += 1;
            } else {
                lambda.push(Complex64::new(s_re[j], s_im[j]));
                lambda.push(Complex64::new(s_re[j], -s_im[j]));
                for i in 0..m {
                    v[(i, j)] = Complex64::new(u[(i, j)], u[(i, j + 1)]);
                    v[(i, j + 1)] = Complex64::new(u[(i, j)], -u[(i, j + 1)]);
                }
                j += 2;
            }
        }
        if lambda.iter().any(|l| !l.re.is_finite() || !l.im.is_finite()) {
            return Err(LinearError::Numerical("non-finite eigenvalue of the state matrix".into()));
        }
        repeated_eigenvalue_bases(a, &lambda, &mut v)?;
        // Unit columns: faer's are not normalised, and the condition check needs them to be.
        for mut col in v.column_iter_mut() {
            let norm = col.iter().map(|c| c.norm_sqr()).sum::<f64>().sqrt();
            if norm > 0.0 {
                col /= Complex64::new(norm, 0.0);
            }
        }
        let v_inv = v.clone().try_inverse().ok_or_else(defective)?;
        let cond = one_norm(&v) * one_norm(&v_inv);
        if cond.is_nan() || cond > MAX_BASIS_CONDITION {
            return Err(defective());
        }
        Ok(ModalBasis { lambda, v, v_inv })
    }
}

/// Eigenvalues this close (relative) are one repeated eigenvalue.
const REPEATED: f64 = 1e-7;

/// ... and so are eigenvalues this close in absolute terms, as a multiple of rounding on
/// the matrix's scale: a zero eigenvalue comes out as 0, -7e-24 or -6e-17 (sheaves on slack
/// segments with their bearings slipping), which the relative test alone keeps apart.
const REPEATED_ROUNDING: f64 = 1e3 * f64::EPSILON;

/// Give every repeated eigenvalue an orthonormal eigenvector basis.
///
/// Identical cables give exactly repeated eigenvalues (the sheave modes of one cable are
/// those of the next). A non-symmetric eigensolver returns nearly parallel eigenvectors for
/// them, so the basis would be numerically singular although the eigenvalue is semi-simple;
/// the null space of `A - lambda I` from an SVD is a well-conditioned basis of it.
fn repeated_eigenvalue_bases(a: &DMatrix<f64>, lambda: &[Complex64], v: &mut DMatrix<Complex64>) -> Result<(), LinearError> {
    let m = lambda.len();
    let floor = REPEATED_ROUNDING * a.amax();
    let mut done = vec![false; m];
    for i in 0..m {
        if done[i] {
            continue;
        }
        let close = |j: usize| (lambda[j] - lambda[i]).norm() <= REPEATED * lambda[i].norm() + floor;
        let cluster: Vec<usize> = (i..m).filter(|&j| !done[j] && close(j)).collect();
        for &j in &cluster {
            done[j] = true;
        }
        if cluster.len() < 2 {
            continue;
        }
        let mean = cluster.iter().map(|&j| lambda[j]).sum::<Complex64>() / cluster.len() as f64;
        let shifted = DMatrix::from_fn(m, m, |r, c| Complex64::new(a[(r, c)], 0.0) - if r == c { mean } else { Complex64::new(0.0, 0.0) });
        let svd = shifted.svd(false, true);
        let v_t = svd.v_t.ok_or_else(|| LinearError::Numerical("SVD of a repeated eigenvalue's shifted matrix".into()))?;
        // The null space: the right singular vectors of the c smallest singular values.
        let sigma = &svd.singular_values;
        let mut order: Vec<usize> = (0..m).collect();
        order.sort_by(|&p, &q| sigma[p].total_cmp(&sigma[q]));
        let scale = sigma.max().max(1e-300);
        let c = cluster.len();
        if sigma[order[c - 1]] > 1e-6 * scale {
            return Err(defective());
        }
        for (k, &j) in cluster.iter().enumerate() {
            let row = order[k];
            for r in 0..m {
                v[(r, j)] = v_t[(row, r)].conj();
            }
        }
    }
    Ok(())
}

/// faer's eigensolver with the unblocked double-shift QR for every size we meet: its
/// multishift QR with aggressive early deflation (the default from 75 rows) was seen to
/// spend minutes reordering the Schur form of a hang-off state matrix with many equal
/// eigenvalue pairs (identical cables), where the unblocked sweep takes milliseconds.
fn unblocked_params() -> faer::Spec<evd::EvdParams, f64> {
    let mut params = <evd::EvdParams as faer::Auto<f64>>::auto();
    params.schur.blocking_threshold = usize::MAX;
    params.into()
}

fn defective() -> LinearError {
    LinearError::Numerical(
        "the state matrix is defective: some degree of freedom has neither stiffness nor \
         damping (a sheave or the stinger with every rope slack and no damping); slack ropes \
         and friction need damping on every degree of freedom (modal, viscous or Rayleigh \
         with a mass part)"
            .into(),
    )
}

fn one_norm(m: &DMatrix<Complex64>) -> f64 {
    (0..m.ncols()).map(|j| m.column(j).iter().map(|c| c.norm()).sum::<f64>()).fold(0.0, f64::max)
}

/// `(e^x, phi1(x), phi2(x))`.
pub(crate) fn phi012(x: Complex64) -> (Complex64, Complex64, Complex64) {
    if x.norm() < 0.5 {
        // Taylor series: phi_j(x) = sum_k x^k / (k + j)!; 18 terms leave < 1e-19 at |x| = 0.5.
        let e = x.exp();
        let mut p1 = Complex64::new(0.0, 0.0);
        let mut p2 = Complex64::new(0.0, 0.0);
        let mut term1 = Complex64::new(1.0, 0.0); // x^k / (k+1)!
        let mut term2 = Complex64::new(0.5, 0.0); // x^k / (k+2)!
        for k in 0..18 {
            p1 += term1;
            p2 += term2;
            term1 = term1 * x / (k as f64 + 2.0);
            term2 = term2 * x / (k as f64 + 3.0);
        }
        (e, p1, p2)
    } else {
        let e = x.exp();
        let p1 = (e - 1.0) / x;
        let p2 = (p1 - 1.0) / x;
        (e, p1, p2)
    }
}

/// A bound on `|e^{lambda s} - 1|` for `0 <= s <= delta`.
pub(crate) fn exp_variation(lambda: Complex64, delta: f64) -> f64 {
    let w = lambda.norm() * delta;
    if lambda.re <= 0.0 {
        w.min(2.0)
    } else {
        w * (lambda.re * delta).exp()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phi_functions_match_their_definitions_on_both_branches() {
        for &x in &[
            Complex64::new(0.3, 0.2),
            Complex64::new(-0.49, 0.0),
            Complex64::new(0.51, -0.1),
            Complex64::new(-3.0, 7.0),
            Complex64::new(1e-9, 0.0),
        ] {
            let (e, p1, p2) = phi012(x);
            assert!((e - x.exp()).norm() < 1e-15 * e.norm().max(1.0));
            // phi1 = 1 + x phi2 and phi1 x = e^x - 1 hold on both branches.
            assert!((p1 - (1.0 + x * p2)).norm() < 1e-14, "{x}");
            if x.norm() > 1e-3 {
                assert!((p1 * x - (x.exp() - 1.0)).norm() < 1e-14, "{x}");
            }
        }
        let (_, p1, p2) = phi012(Complex64::new(0.0, 0.0));
        assert_eq!((p1.re, p2.re), (1.0, 0.5));
    }

    #[test]
    fn basis_diagonalises_an_oscillator_and_refuses_a_free_mass() {
        // x'' + 0.2 x' + 4 x = 0: lambda = -0.1 +- i sqrt(3.99).
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, -0.2]);
        let b = ModalBasis::new(&a).unwrap();
        let im = 3.99f64.sqrt();
        let mut l: Vec<_> = b.lambda.iter().map(|l| (l.re, l.im)).collect();
        l.sort_by(|p, q| p.1.partial_cmp(&q.1).unwrap());
        assert!((l[0].0 + 0.1).abs() < 1e-14 && (l[0].1 + im).abs() < 1e-14);
        assert!((l[1].0 + 0.1).abs() < 1e-14 && (l[1].1 - im).abs() < 1e-14);
        let back = &b.v * DMatrix::from_diagonal(&nalgebra::DVector::from_vec(b.lambda.clone())) * &b.v_inv;
        for i in 0..2 {
            for j in 0..2 {
                assert!((back[(i, j)].re - a[(i, j)]).abs() < 1e-13 && back[(i, j)].im.abs() < 1e-13);
            }
        }
        // x'' = 0 is a Jordan block.
        let free = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let e = ModalBasis::new(&free).unwrap_err().to_string();
        assert!(e.contains("defective"), "{e}");
    }

    #[test]
    fn two_identical_oscillators_get_a_well_conditioned_basis() {
        // Two uncoupled copies of x'' + 0.2 x' + 4 x = 0, mixed by an orthogonal change of
        // coordinates so the repeated eigenvalues are not handed over already separated.
        let one = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, -0.2]);
        let mut a = DMatrix::zeros(4, 4);
        a.view_mut((0, 0), (2, 2)).copy_from(&one);
        a.view_mut((2, 2), (2, 2)).copy_from(&one);
        let (c, s) = (0.6f64, 0.8f64);
        let r = DMatrix::from_row_slice(4, 4, &[c, 0.0, -s, 0.0, 0.0, c, 0.0, -s, s, 0.0, c, 0.0, 0.0, s, 0.0, c]);
        let a = &r * a * r.transpose();
        let b = ModalBasis::new(&a).unwrap();
        let back = &b.v * DMatrix::from_diagonal(&nalgebra::DVector::from_vec(b.lambda.clone())) * &b.v_inv;
        for i in 0..4 {
            for j in 0..4 {
                assert!((back[(i, j)].re - a[(i, j)]).abs() < 1e-12 && back[(i, j)].im.abs() < 1e-12, "{back}");
            }
        }
        assert!(one_norm(&b.v) * one_norm(&b.v_inv) < 1e3);
    }
}
