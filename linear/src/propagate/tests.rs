use super::*;

/// `min_of` is the plain fold of `f64::min`, bit for bit, whatever the length, the
/// position of the smallest value, NaNs, infinities and signed zeros.
#[test]
fn min_of_is_the_fold_of_f64_min() {
    let specials = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        0.0,
        -0.0,
        1.5,
        -2.25,
    ];
    let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    for len in 0..40 {
        for _ in 0..200 {
            let v: Vec<f64> = (0..len)
                .map(|_| match next() % 4 {
                    0 => specials[(next() % specials.len() as u64) as usize],
                    _ => (next() % 1000) as f64 - 500.0,
                })
                .collect();
            let fold = v.iter().copied().fold(f64::INFINITY, f64::min);
            for isa in [Isa::Baseline, Isa::detect()] {
                assert_eq!(min_of(isa, &v).to_bits(), fold.to_bits(), "{v:?}");
            }
        }
    }
}

fn compose(a: &OscillatorFoh, t: f64) -> OscillatorFoh {
    // Two steps of length t: the second sees f0 + f1 t + f1 tau.
    let p = a.phi;
    let mul = |v: [f64; 2]| {
        [
            p[0][0] * v[0] + p[0][1] * v[1],
            p[1][0] * v[0] + p[1][1] * v[1],
        ]
    };
    let (pg0, pg1) = (mul(a.g0), mul(a.g1));
    let mut phi = [[0.0; 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            phi[i][j] = p[i][0] * p[0][j] + p[i][1] * p[1][j];
        }
    }
    OscillatorFoh {
        phi,
        g0: [pg0[0] + a.g0[0], pg0[1] + a.g0[1]],
        g1: [
            pg1[0] + a.g1[0] + t * a.g0[0],
            pg1[1] + a.g1[1] + t * a.g0[1],
        ],
    }
}

/// The eight coefficients of a hold, in one order.
fn coefficients(f: &OscillatorFoh) -> [f64; 8] {
    [f.phi[0][0], f.phi[0][1], f.phi[1][0], f.phi[1][1], f.g0[0], f.g0[1], f.g1[0], f.g1[1]]
}

fn max_diff(a: &OscillatorFoh, b: &OscillatorFoh) -> f64 {
    coefficients(a)
        .iter()
        .zip(coefficients(b))
        .map(|(p, q)| (p - q).abs() / q.abs().max(1.0))
        .fold(0.0, f64::max)
}

/// The hold over 2T equals two holds over T, in every regime and across the switch
/// between series-with-doubling and closed form.
#[test]
fn oscillator_hold_composes() {
    for &zeta in &[0.0, 0.02, 0.5, 0.999, 1.0, 1.001, 3.0, 40.0] {
        for &t in &[1e-7, 0.01, 0.3, 0.5, 0.7, 1.0, 1.3, 7.0, 60.0] {
            let one = oscillator_foh(zeta, 2.0 * t);
            let two = compose(&oscillator_foh(zeta, t), t);
            let scale = 1.0 + 2.0 * t; // g1 grows like T
            let d = max_diff(&one, &two) / scale.max(1.0);
            assert!(d < 2e-14 * (1.0 + 2.0 * t), "zeta {zeta} t {t}: {d:e}");
        }
    }
}

/// Independent closed forms: overdamped roots and the undamped oscillator for a long
/// step; leading-order series for a tiny one.
#[test]
fn oscillator_hold_matches_closed_forms() {
    // Undamped: phi = rotation, g0 = [1 - cos, sin], g1 = [T - sin, 1 - cos].
    for &t in &[0.2, 3.0, 1e4] {
        let f = oscillator_foh(0.0, t);
        let (s, c) = t.sin_cos();
        let e = OscillatorFoh {
            phi: [[c, s], [-s, c]],
            g0: [1.0 - c, s],
            g1: [t - s, 1.0 - c],
        };
        assert!(
            max_diff(&f, &e) < 1e-15 * t.max(1.0),
            "t {t}: {:e}",
            max_diff(&f, &e)
        );
    }
    // Overdamped: y = c1 e^{l1 t} + c2 e^{l2 t} with l = -zeta -+ sqrt(zeta^2 - 1).
    for &(zeta, t) in &[(2.0, 0.1), (2.0, 3.0), (25.0, 0.7), (25.0, 400.0)] {
        let r = ((zeta * zeta) - 1.0_f64).sqrt();
        let (l1, l2) = (-zeta + r, -zeta - r);
        let hom = |y0: f64, v0: f64| {
            let c1 = (v0 - l2 * y0) / (l1 - l2);
            let c2 = y0 - c1;
            [
                c1 * (l1 * t).exp() + c2 * (l2 * t).exp(),
                c1 * l1 * (l1 * t).exp() + c2 * l2 * (l2 * t).exp(),
            ]
        };
        let (a, b) = (hom(1.0, 0.0), hom(0.0, 1.0));
        // Constant force: particular 1; ramp: particular tau - 2 zeta.
        let s0 = hom(-1.0, 0.0);
        let s1 = hom(2.0 * zeta, -1.0);
        let e = OscillatorFoh {
            phi: [[a[0], b[0]], [a[1], b[1]]],
            g0: [s0[0] + 1.0, s0[1]],
            g1: [s1[0] + t - 2.0 * zeta, s1[1] + 1.0],
        };
        let f = oscillator_foh(zeta, t);
        assert!(
            max_diff(&f, &e) < 1e-13 * t.max(1.0),
            "zeta {zeta} t {t}: {:e}",
            max_diff(&f, &e)
        );
    }
    // Tiny step: g = t - zeta t^2 + (4 zeta^2 - 1) t^3 / 6, G1 = t^2/2 - zeta t^3/3,
    // G2 = t^3/6 - zeta t^4/12 (relative error O(t^2) of the truncation).
    let (zeta, t) = (0.3, 1e-6);
    let f = oscillator_foh(zeta, t);
    let g = t - zeta * t * t + (4.0 * zeta * zeta - 1.0) * t * t * t / 6.0;
    let g1 = t * t / 2.0 - zeta * t * t * t / 3.0;
    let g2 = t * t * t / 6.0 - zeta * t.powi(4) / 12.0;
    assert!((f.phi[0][1] - g).abs() < 1e-15 * g);
    assert!((f.g0[0] - g1).abs() < 1e-11 * g1);
    assert!((f.g1[0] - g2).abs() < 1e-11 * g2);
    assert!((f.phi[0][0] - (1.0 - g1)).abs() < 1e-16);
}

#[test]
fn cache_keeps_the_most_recent_step_sizes() {
    let mut c: Cache<f64> = Cache::default();
    let mut made = 0;
    for i in 0..(CACHE_CAPACITY + 3) {
        let h = 1.0 + i as f64;
        assert_eq!(
            *c.get_or_insert(h, |h| {
                made += 1;
                Ok(2.0 * h)
            })
            .unwrap(),
            2.0 * h
        );
    }
    assert_eq!(c.entries.len(), CACHE_CAPACITY);
    // The last one is still there: no new computation.
    let last = (CACHE_CAPACITY + 2) as f64 + 1.0;
    let before = made;
    assert_eq!(
        *c.get_or_insert(last, |_| {
            made += 1;
            Ok(0.0)
        })
        .unwrap(),
        2.0 * last
    );
    assert_eq!(made, before);
    // The first was evicted.
    assert_eq!(*c.get_or_insert(1.0, |_| Ok(-1.0)).unwrap(), -1.0);
}

/// The input compression reproduces every forcing column from the chosen ones, also when
/// a chosen column is nearly dependent on the others (a residual of 1e-9, as the pitch
/// acceleration has in Audacia's quasi-static split). The normal equations square the
/// basis's condition: on this basis they lost 4e-10 of a column not chosen, and on
/// Audacia's split their Cholesky factorisation failed outright, which mapped every column
/// not chosen (the heave acceleration, parallel to gravity, among them) to zero.
#[test]
fn input_compression_reproduces_every_column_with_a_nearly_dependent_basis() {
    let n = 6;
    let gravity = DVector::from_fn(n, |i, _| if i == 0 { -5.0e9 } else { 0.0 });
    let v = DVector::from_vec(vec![4.2e11, -3.0e8, 2.5e8, -1.0e8, 7.0e7, 3.0e7]);
    let v2 = DVector::from_vec(vec![-7.3e9, 1.1e6, -2.0e6, 4.0e5, 9.0e5, -3.0e5]);
    let w = DVector::from_vec(vec![0.0, 1.0, -2.0, 3.0, 1.5, -0.5]);
    let mut b = nalgebra::DMatrix::zeros(n, 9);
    b.set_column(2, &v);
    b.set_column(5, &v2);
    let nearly = &v * 0.3e-2 + &v2 * 0.7 + &w * (1e-9 * v2.norm() / w.norm());
    b.set_column(8, &nearly);
    b.set_column(7, &(&gravity * 0.01));
    b.set_column(6, &(&gravity * 2.0 - &v2 * 4.0));
    let (map, basis) = InputMap::new(&gravity, &b);
    assert_eq!(map.rank, 4, "gravity, v, v2 and the nearly dependent column span four directions");
    let column = |slot: usize| if slot == 0 { gravity.clone() } else { b.column(slot - 1).into_owned() };
    for (a, &slot) in map.active.iter().enumerate() {
        let coefficients = DVector::from_fn(map.rank, |k, _| map.w[k * map.active.len() + a]);
        let back = &basis * coefficients;
        let want = column(slot);
        assert!((&back - &want).norm() <= 1e-12 * want.norm(), "slot {slot}: {back} vs {want}");
    }
}
