//! The exact motion of one damped DOF under a force linear in time,
//!
//! ```text
//!     m x'' + d x' + k x = f0 + f1 t,     x(0) = x0, x'(0) = v0,
//! ```
//!
//! and what the event search needs of it: values and derivatives at any time, and the
//! instants where a derivative of the homogeneous part changes sign (between them the
//! first derivative is monotone, so its zeros can be bracketed without missing any).

use std::f64::consts::PI;

use crate::LinearError;

/// The homogeneous part, by the roots of `m s^2 + d s + k`.
#[derive(Debug, Clone, Copy)]
enum Homogeneous {
    /// `e^(-sigma t) (a cos wt + b sin wt)`.
    Oscillating { sigma: f64, omega: f64, a: f64, b: f64 },
    /// `a e^(l1 t) + b e^(l2 t)`, l1 != l2.
    Real { l1: f64, l2: f64, a: f64, b: f64 },
    /// `(a + b t) e^(l t)` (repeated root).
    Critical { l: f64, a: f64, b: f64 },
}

/// `x(t) = p0 + p1 t + y(t)` with `y` homogeneous.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Oscillator {
    p0: f64,
    p1: f64,
    y: Homogeneous,
}

impl Oscillator {
    /// The motion from (x0, v0). `k` must not be zero (a DOF without any stiffness has no
    /// linear particular solution; the model refuses it before it gets here).
    pub fn new(m: f64, d: f64, k: f64, f0: f64, f1: f64, x0: f64, v0: f64) -> Result<Self, LinearError> {
        if m.is_nan() || m <= 0.0 || k == 0.0 || !k.is_finite() || !d.is_finite() {
            return Err(LinearError::Numerical(format!("stinger equation m = {m:e}, d = {d:e}, k = {k:e} has no exact solution here")));
        }
        let p1 = f1 / k;
        let p0 = (f0 - d * p1) / k;
        let (y0, w0) = (x0 - p0, v0 - p1);
        let disc = d * d - 4.0 * m * k;
        let y = if disc.abs() <= 1e-10 * (d * d + (4.0 * m * k).abs()) {
            let l = -d / (2.0 * m);
            Homogeneous::Critical { l, a: y0, b: w0 - l * y0 }
        } else if disc < 0.0 {
            let sigma = d / (2.0 * m);
            let omega = (-disc).sqrt() / (2.0 * m);
            Homogeneous::Oscillating { sigma, omega, a: y0, b: (w0 + sigma * y0) / omega }
        } else {
            // Roots without cancellation: q = -(d + sign(d) sqrt(disc)) / 2.
            let sign = if d >= 0.0 { 1.0 } else { -1.0 };
            let q = -0.5 * (d + sign * disc.sqrt());
            let (l1, l2) = (q / m, k / q);
            let a = (w0 - l2 * y0) / (l1 - l2);
            Homogeneous::Real { l1, l2, a, b: y0 - a }
        };
        Ok(Oscillator { p0, p1, y })
    }

    /// The `order`-th derivative of x at t (order 0, 1, 2).
    pub fn eval(&self, t: f64, order: u8) -> f64 {
        let particular = match order {
            0 => self.p0 + self.p1 * t,
            1 => self.p1,
            _ => 0.0,
        };
        particular + self.homogeneous(t, order)
    }

    fn homogeneous(&self, t: f64, order: u8) -> f64 {
        match self.y {
            Homogeneous::Oscillating { sigma, omega, a, b } => {
                // Each derivative is again e^(-sigma t)(a cos + b sin) with the pair mapped by
                // (a, b) -> (-sigma a + omega b, -omega a - sigma b).
                let (mut a, mut b) = (a, b);
                for _ in 0..order {
                    (a, b) = (-sigma * a + omega * b, -omega * a - sigma * b);
                }
                let (s, c) = (omega * t).sin_cos();
                (-sigma * t).exp() * (a * c + b * s)
            }
            Homogeneous::Real { l1, l2, a, b } => a * l1.powi(order as i32) * (l1 * t).exp() + b * l2.powi(order as i32) * (l2 * t).exp(),
            Homogeneous::Critical { l, a, b } => {
                // d^n/dt^n (a + b t) e^(lt) = (l^n a + n l^(n-1) b + l^n b t) e^(lt).
                let n = order as i32;
                let ln = l.powi(n);
                let lower = if n == 0 { 0.0 } else { f64::from(n) * l.powi(n - 1) };
                (ln * a + lower * b + ln * b * t) * (l * t).exp()
            }
        }
    }

    /// x and x' at t together (one exponential and one sine and cosine for both).
    pub fn eval01(&self, t: f64) -> (f64, f64) {
        let (x, v, _) = self.eval012(t);
        (x, v)
    }

    /// x, x' and the homogeneous part's second derivative at t, sharing the exponentials
    /// and the sine and cosine.
    pub fn eval012(&self, t: f64) -> (f64, f64, f64) {
        let (h0, h1, h2) = match self.y {
            Homogeneous::Oscillating { sigma, omega, a, b } => {
                let (s, c) = (omega * t).sin_cos();
                let e = (-sigma * t).exp();
                let (a1, b1) = (-sigma * a + omega * b, -omega * a - sigma * b);
                let (a2, b2) = (-sigma * a1 + omega * b1, -omega * a1 - sigma * b1);
                (e * (a * c + b * s), e * (a1 * c + b1 * s), e * (a2 * c + b2 * s))
            }
            Homogeneous::Real { l1, l2, a, b } => {
                let (e1, e2) = (a * (l1 * t).exp(), b * (l2 * t).exp());
                (e1 + e2, l1 * e1 + l2 * e2, l1 * l1 * e1 + l2 * l2 * e2)
            }
            Homogeneous::Critical { l, a, b } => {
                let e = (l * t).exp();
                ((a + b * t) * e, (l * a + b + l * b * t) * e, (l * l * a + 2.0 * l * b + l * l * b * t) * e)
            }
        };
        (self.p0 + self.p1 * t + h0, self.p1 + h1, h2)
    }

    /// The homogeneous part's second derivative at t = 0 (from the coefficients).
    pub fn start_curvature(&self) -> f64 {
        match self.y {
            Homogeneous::Oscillating { sigma, omega, a, b } => {
                let (a1, b1) = (-sigma * a + omega * b, -omega * a - sigma * b);
                -sigma * a1 + omega * b1
            }
            Homogeneous::Real { l1, l2, a, b } => l1 * l1 * a + l2 * l2 * b,
            Homogeneous::Critical { l, a, b } => l * l * a + 2.0 * l * b,
        }
    }

    /// The shortest time between two zeros of the homogeneous part's second derivative
    /// (half a damped period; infinite when it has at most one). On an interval shorter than
    /// this with the second derivative of one sign at both ends, x' is monotone.
    pub fn inflection_spacing(&self) -> f64 {
        match self.y {
            Homogeneous::Oscillating { omega, .. } => PI / omega,
            _ => f64::INFINITY,
        }
    }

    /// The first positive zero of the homogeneous part's second derivative and the
    /// spacing of the next ones (infinite when there are no more): between consecutive
    /// ones (and the ends of an interval) x' is monotone.
    pub fn inflection_series(&self) -> Option<(f64, f64)> {
        match self.y {
            Homogeneous::Oscillating { sigma, omega, a, b } => {
                let (mut a2, mut b2) = (a, b);
                for _ in 0..2 {
                    (a2, b2) = (-sigma * a2 + omega * b2, -omega * a2 - sigma * b2);
                }
                if a2 == 0.0 && b2 == 0.0 {
                    return None;
                }
                // a2 cos wt + b2 sin wt = R cos(wt - theta): zeros at wt = theta + pi/2 + k pi.
                let theta = b2.atan2(a2);
                let period = PI / omega;
                let first = (theta + 0.5 * PI).rem_euclid(PI) / omega;
                Some((if first > 0.0 { first } else { first + period }, period))
            }
            Homogeneous::Real { l1, l2, a, b } => {
                // a l1^2 e^(l1 t) = -b l2^2 e^(l2 t).
                let r = -b * l2 * l2 / (a * l1 * l1);
                let t = if r > 0.0 && r.is_finite() { r.ln() / (l1 - l2) } else { f64::NAN };
                (t > 0.0).then_some((t, f64::INFINITY))
            }
            Homogeneous::Critical { l, a, b } => {
                let t = if b != 0.0 && l != 0.0 { -(l * l * a + 2.0 * l * b) / (l * l * b) } else { f64::NAN };
                (t > 0.0).then_some((t, f64::INFINITY))
            }
        }
    }
}

/// A root of `f` in [a, b] where `fa = f(a)` and `fb = f(b)` have opposite signs (or one is
/// zero), to within `tol` in t: the Illinois variant of false position, which keeps the
/// bracket (so the root is never lost) and converges superlinearly. Returns the end of the
/// final bracket on `fb`'s side, so the crossing has happened at the returned time.
pub(crate) fn bracketed_root(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64, mut fa: f64, mut fb: f64, tol: f64) -> f64 {
    if fa == 0.0 {
        return a;
    }
    let mut side = 0i8;
    for _ in 0..200 {
        if (b - a).abs() <= tol || fb == 0.0 {
            break;
        }
        let mut t = (a * fb - b * fa) / (fb - fa);
        if !(t > a.min(b) && t < a.max(b)) {
            t = 0.5 * (a + b);
        }
        let ft = f(t);
        if (ft > 0.0) == (fb > 0.0) && ft != 0.0 {
            b = t;
            fb = ft;
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        } else {
            a = t;
            fa = ft;
            if ft == 0.0 {
                return t;
            }
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        }
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Integrate m x'' + d x' + k x = f0 + f1 t with a fine RK4 as the reference.
    fn rk4(m: f64, d: f64, k: f64, f0: f64, f1: f64, x0: f64, v0: f64, t_end: f64) -> (f64, f64) {
        let n = 20_000;
        let h = t_end / n as f64;
        let acc = |t: f64, x: f64, v: f64| (f0 + f1 * t - d * v - k * x) / m;
        let (mut x, mut v) = (x0, v0);
        for i in 0..n {
            let t = i as f64 * h;
            let (k1x, k1v) = (v, acc(t, x, v));
            let (k2x, k2v) = (v + 0.5 * h * k1v, acc(t + 0.5 * h, x + 0.5 * h * k1x, v + 0.5 * h * k1v));
            let (k3x, k3v) = (v + 0.5 * h * k2v, acc(t + 0.5 * h, x + 0.5 * h * k2x, v + 0.5 * h * k2v));
            let (k4x, k4v) = (v + h * k3v, acc(t + h, x + h * k3x, v + h * k3v));
            x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
            v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        }
        (x, v)
    }

    #[test]
    fn all_three_root_cases_match_a_fine_numerical_integration() {
        // Under-, over- and critically damped, and an unstable k < 0.
        for (m, d, k) in [(2.0, 0.3, 50.0), (1.0, 30.0, 20.0), (1.0, 2.0 * 10.0, 100.0), (1.0, 0.5, -4.0)] {
            let (f0, f1, x0, v0) = (3.0, -1.5, 0.2, -0.7);
            let o = Oscillator::new(m, d, k, f0, f1, x0, v0).unwrap();
            assert!((o.eval(0.0, 0) - x0).abs() < 1e-12 && (o.eval(0.0, 1) - v0).abs() < 1e-12);
            let (x, v) = rk4(m, d, k, f0, f1, x0, v0, 1.3);
            let scale = 1.0 + x.abs() + v.abs();
            assert!((o.eval(1.3, 0) - x).abs() < 1e-9 * scale, "{m} {d} {k}: x {} vs {x}", o.eval(1.3, 0));
            assert!((o.eval(1.3, 1) - v).abs() < 1e-9 * scale, "{m} {d} {k}: v {} vs {v}", o.eval(1.3, 1));
            // x and x' together are the same as each alone.
            for t in [0.0, 0.31, 1.3] {
                let (x, v, a) = o.eval012(t);
                assert!((x - o.eval(t, 0)).abs() <= 1e-14 * scale && (v - o.eval(t, 1)).abs() <= 1e-14 * scale, "eval012 at {t}");
                // The particular solution is linear: x'' is the homogeneous part's alone.
                assert!((a - o.eval(t, 2)).abs() <= 1e-12 * (scale + k.abs() * scale), "eval012's x'' at {t}: {a} vs {}", o.eval(t, 2));
            }
            // The equation holds with the second derivative.
            let t = 0.77;
            let res = m * o.eval(t, 2) + d * o.eval(t, 1) + k * o.eval(t, 0) - f0 - f1 * t;
            assert!(res.abs() < 1e-9 * (f0.abs() + k.abs()), "residual {res}");
        }
    }

    #[test]
    fn x_prime_is_monotone_between_inflections() {
        let o = Oscillator::new(1.0, 0.2, 100.0, 0.0, 0.0, 1.0, 0.0).unwrap();
        let (first, spacing) = o.inflection_series().unwrap();
        let inf: Vec<f64> = std::iter::successors(Some(first), |t| Some(t + spacing)).take_while(|&t| t < 3.0).collect();
        // w = sqrt(100 - 0.01) ~ 9.9995: x'' = 0 every pi/w, 9 or 10 times in 3 s.
        let period = PI / (100.0f64 - 0.01).sqrt();
        assert!(inf[0] < period && inf.windows(2).all(|p| (p[1] - p[0] - period).abs() < 1e-12), "{inf:?}");
        assert_eq!(inf.len(), ((3.0 - inf[0]) / period).floor() as usize + 1);
        assert!((o.inflection_spacing() - period).abs() < 1e-15);
        assert_eq!(o.eval012(0.0).2, o.start_curvature());
        for t in &inf {
            assert!(o.eval(*t, 2).abs() < 1e-9 * 100.0, "x''({t}) = {}", o.eval(*t, 2));
        }
        let mut edges = vec![0.0];
        edges.extend(&inf);
        edges.push(3.0);
        for w in edges.windows(2) {
            let n = 50;
            let vals: Vec<f64> = (0..=n).map(|i| o.eval(w[0] + (w[1] - w[0]) * i as f64 / n as f64, 1)).collect();
            let up = vals.windows(2).all(|p| p[1] >= p[0] - 1e-12);
            let down = vals.windows(2).all(|p| p[1] <= p[0] + 1e-12);
            assert!(up || down, "x' not monotone on {w:?}");
        }
    }

    #[test]
    fn the_bracketed_root_is_on_the_far_side_within_tolerance() {
        let f = |t: f64| (t - 0.3).powi(3) + 0.01 * (t - 0.3);
        let t = bracketed_root(f, 0.0, 1.0, f(0.0), f(1.0), 1e-9);
        assert!((t - 0.3).abs() <= 1e-9 && f(t) >= 0.0, "{t}");
    }
}
