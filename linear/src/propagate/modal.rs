//! The modal integrator: each mass-normalised mode advanced by its exact first-order
//! hold (the unit oscillator's, scaled per mode).


use nalgebra::DMatrix;

use crate::kernel;
use crate::{LinearError, Shown};

use super::cache::Cache;
use super::FLUSH_BELOW;


#[derive(Debug, Clone)]
pub(super) struct ModalCore {
    pub(super) omega: Vec<f64>,
    pub(super) zeta: Vec<f64>,
    /// Phi (n x n), q = Phi eta.
    pub(super) shapes: DMatrix<f64>,
    /// Phi^T M, eta = Phi^T M q.
    pub(super) to_modal: DMatrix<f64>,
    /// Phi^T U, column-major n x r: modal force per unit compressed input.
    pub(super) force: Vec<f64>,
    pub(super) cache: Cache<ModalDisc>,
}

/// Per-mode first-order-hold coefficients for one h:
/// `eta' = a11 eta + a12 etad + b0q p0 + b1q p1`, `etad' = a21 eta + a22 etad + b0v p0 + b1v p1`
/// with p0 the modal force at the start of the step and p1 its slope.
pub(super) type ModalDisc = kernel::ModalCoefficients;

pub(super) fn m_disc(omega: &[f64], zeta: &[f64], h: f64) -> Result<ModalDisc, LinearError> {
    let n = omega.len();
    let mut d = ModalDisc {
        a11: Vec::with_capacity(n),
        a12: Vec::with_capacity(n),
        a21: Vec::with_capacity(n),
        a22: Vec::with_capacity(n),
        b0q: Vec::with_capacity(n),
        b1q: Vec::with_capacity(n),
        b0v: Vec::with_capacity(n),
        b1v: Vec::with_capacity(n),
    };
    let flush = |x: f64| if x.abs() < FLUSH_BELOW { 0.0 } else { x };
    for (&w, &z) in omega.iter().zip(zeta) {
        let f = oscillator_foh(z, w * h);
        let values = [
            f.phi[0][0],
            f.phi[0][1] / w,
            f.phi[1][0] * w,
            f.phi[1][1],
            f.g0[0] / (w * w),
            f.g1[0] / (w * w * w),
            f.g0[1] / w,
            f.g1[1] / (w * w),
        ];
        if values.iter().any(|v| !v.is_finite()) {
            return Err(LinearError::Numerical(format!(
                "modal discretisation for w = {w} rad/s, zeta = {z}, h = {} s is not finite",
                Shown(h)
            )));
        }
        d.a11.push(flush(values[0]));
        d.a12.push(flush(values[1]));
        d.a21.push(flush(values[2]));
        d.a22.push(flush(values[3]));
        d.b0q.push(flush(values[4]));
        d.b1q.push(flush(values[5]));
        d.b0v.push(flush(values[6]));
        d.b1v.push(flush(values[7]));
    }
    Ok(d)
}

/// First-order hold of the unit oscillator `y'' + 2 zeta y' + y = f0 + f1 tau` over a
/// dimensionless time T = w h: `[y; y'](T) = phi [y; y'](0) + g0 f0 + g1 f1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OscillatorFoh {
    /// State transition e^{A T}, A = [[0, 1], [-1, -2 zeta]].
    pub phi: [[f64; 2]; 2],
    /// Response to a unit constant force.
    pub g0: [f64; 2],
    /// Response to a unit ramp force `f = tau`.
    pub g1: [f64; 2],
}

/// Underdamped steps at least this long (in units of 1/w) use the closed form, whose phase
/// is exact for any length; shorter ones, and all (critically) overdamped ones, use a
/// Taylor series on a short sub-step followed by exact doubling.
pub(super) const CLOSED_FORM_MIN_T: f64 = 1.0;

/// Taylor sub-steps are at most this long relative to the fastest root, so the series
/// (terms bounded by 0.5^k / k!) reaches rounding level in some 20 terms with no
/// cancellation.
pub(super) const TAYLOR_MAX_RT: f64 = 0.5;

/// The exact first-order hold of the unit oscillator for damping ratio `zeta` >= 0 over
/// dimensionless time `t` = w h > 0 (see [`OscillatorFoh`]). Robust for the undamped,
/// underdamped, critically damped and overdamped cases and for any `t`.
pub fn oscillator_foh(zeta: f64, t: f64) -> OscillatorFoh {
    if zeta < 1.0 && t >= CLOSED_FORM_MIN_T {
        return oscillator_closed_form(zeta, t);
    }
    // Fastest root |lambda|: 1 when underdamped, zeta + sqrt(zeta^2 - 1) otherwise.
    let rho = if zeta <= 1.0 {
        1.0
    } else {
        zeta + (zeta * zeta - 1.0).sqrt()
    };
    let mut doublings = 0;
    let mut t0 = t;
    while rho * t0 > TAYLOR_MAX_RT && doublings < 1100 {
        t0 *= 0.5;
        doublings += 1;
    }
    let mut f = oscillator_taylor(zeta, t0);
    for _ in 0..doublings {
        // Two equal sub-steps: the second sees the force f0 + f1 t0 + f1 tau.
        let p = f.phi;
        let mul = |v: [f64; 2]| {
            [
                p[0][0] * v[0] + p[0][1] * v[1],
                p[1][0] * v[0] + p[1][1] * v[1],
            ]
        };
        let pg0 = mul(f.g0);
        let pg1 = mul(f.g1);
        f.g1 = [
            pg1[0] + f.g1[0] + t0 * f.g0[0],
            pg1[1] + f.g1[1] + t0 * f.g0[1],
        ];
        f.g0 = [pg0[0] + f.g0[0], pg0[1] + f.g0[1]];
        f.phi = [
            [
                p[0][0] * p[0][0] + p[0][1] * p[1][0],
                p[0][0] * p[0][1] + p[0][1] * p[1][1],
            ],
            [
                p[1][0] * p[0][0] + p[1][1] * p[1][0],
                p[1][0] * p[0][1] + p[1][1] * p[1][1],
            ],
        ];
        t0 *= 2.0;
    }
    f
}

/// Series of the impulse response g (g(0) = 0, g'(0) = 1) and its integrals G1, G2; then
/// `phi = [[1 - G1, g], [-g, g']]`, `g0 = [G1, g]`, `g1 = [G2, G1]`.
pub(super) fn oscillator_taylor(zeta: f64, t: f64) -> OscillatorFoh {
    // a_k: coefficients of g(tau) = sum a_k tau^k; tk = t^k.
    let (mut a_prev, mut a) = (0.0_f64, 1.0_f64);
    let (mut g, mut gd, mut g1, mut g2) = (0.0, 0.0, 0.0, 0.0);
    let mut tk = t; // t^k for k = 1
    let mut k = 1.0_f64;
    let mut previous_term = f64::INFINITY;
    for _ in 0..60 {
        let tg = a * tk;
        g += tg;
        gd += k * a * tk / t;
        g1 += tg * t / (k + 1.0);
        g2 += tg * t * t / ((k + 1.0) * (k + 2.0));
        // Two consecutive negligible terms: for zeta = 0 every other coefficient is zero.
        let small = 1e-18 * g.abs();
        if tg.abs() <= small && previous_term <= small {
            break;
        }
        previous_term = tg.abs();
        let a_next = -(2.0 * zeta * k * a + a_prev) / (k * (k + 1.0));
        a_prev = a;
        a = a_next;
        tk *= t;
        k += 1.0;
    }
    OscillatorFoh {
        phi: [[1.0 - g1, g], [-g, gd]],
        g0: [g1, g],
        g1: [g2, g1],
    }
}

pub(super) fn oscillator_closed_form(zeta: f64, t: f64) -> OscillatorFoh {
    let wd = ((1.0 - zeta) * (1.0 + zeta)).sqrt();
    let x = wd * t;
    let e = (-zeta * t).exp();
    let c = x.cos();
    // sin(wd t) / wd, stable as wd -> 0 (near critical damping).
    let sc = if x.abs() > 1e-4 {
        x.sin() / wd
    } else {
        t * (1.0 - x * x / 6.0 * (1.0 - x * x / 20.0))
    };
    let g = e * sc;
    let p11 = e * (c + zeta * sc);
    let p22 = e * (c - zeta * sc);
    let big_g1 = 1.0 - p11;
    let big_g2 = t - g - 2.0 * zeta * big_g1;
    OscillatorFoh {
        phi: [[p11, g], [-g, p22]],
        g0: [big_g1, g],
        g1: [big_g2, big_g1],
    }
}
