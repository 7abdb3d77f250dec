//! The row-subset output evaluations (`outputs_range`, `output_rows`, `min_output_range`)
//! and the finiteness bound against the full evaluation: the same bits, row by row, for
//! both integrators, both kernel builds, with and without duplicate rows.

use hangoff_linear::synthetic::{chain_model, ChainSpec};
use hangoff_linear::{
    static_equilibrium, DampingModel, Integrator, LinearModel, OutputRow, Propagator,
};
use nalgebra::DVector;

fn input(t: f64) -> [f64; 9] {
    std::array::from_fn(|k| {
        let kf = k as f64;
        (0.01 + 0.002 * kf) * (0.7 * t + kf).sin() * if k % 3 == 2 { 0.05 } else { 1.0 }
    })
}

/// The FMU's layout: contract rows, phi, then every segment (load cells are duplicates of
/// segment rows); optionally a second copy of the segments (more duplicates than a block).
fn fmu_rows(m: &LinearModel, extra_copies: bool) -> Vec<OutputRow> {
    let mut rows: Vec<OutputRow> = m.outputs.clone();
    let mut phi = OutputRow::zeros("phi", m.n_dof());
    phi.q[0] = 1.0;
    rows.push(phi);
    rows.extend(m.segments.iter().cloned());
    if extra_copies {
        rows.extend(m.segments.iter().cloned());
    }
    rows
}

fn propagators(m: &LinearModel, rows: &[OutputRow]) -> Vec<Propagator> {
    let q0 = static_equilibrium(m, &DVector::zeros(9)).unwrap();
    let qd = DVector::from_fn(m.n_dof(), |i, _| 1e-3 * ((i as f64) * 0.37).cos());
    let mut all = Vec::new();
    for integrator in [Integrator::Modal, Integrator::Direct] {
        for portable in [false, true] {
            let mut p = Propagator::new(m, integrator, rows.to_vec()).unwrap();
            p.use_portable_kernels(portable);
            p.set_physical_state(&q0, &qd).unwrap();
            all.push(p);
        }
    }
    all
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn subsets_equal_the_full_evaluation_bit_for_bit() {
    for (spec, extra) in [
        (ChainSpec::default(), false),
        (ChainSpec::default(), true),
        (
            ChainSpec {
                cables: 2,
                sheaves_per_cable: 3,
                ..Default::default()
            },
            false,
        ),
    ] {
        let mut m = chain_model(&spec);
        m.damping = DampingModel::Rayleigh { a: 0.4, b: 3e-4 };
        let rows = fmu_rows(&m, extra);
        let n_rows = rows.len();
        let n_contract = m.outputs.len() + 1;
        for mut p in propagators(&m, &rows) {
            let mut full = vec![0.0; n_rows];
            let mut t = 0.0;
            for h in [0.2, 1.0, 0.05, 1.0, 2.5] {
                let (u0, u1) = (input(t), input(t + h));
                let du: [f64; 9] = std::array::from_fn(|k| (u1[k] - u0[k]) / h);
                p.step(&u0, &du, h).unwrap();
                t += h;
                p.outputs(&u1, &mut full);
                // Every contiguous range, including empty ones.
                for a in 0..=n_rows {
                    for b in a..=n_rows {
                        let mut part = vec![f64::NAN; b - a];
                        p.outputs_range(&u1, a..b, &mut part);
                        assert_eq!(bits(&part), bits(&full[a..b]), "rows {a}..{b}");
                        let want = full[a..b].iter().copied().fold(f64::INFINITY, f64::min);
                        assert_eq!(
                            p.min_output_range(&u1, a..b).to_bits(),
                            want.to_bits(),
                            "min of rows {a}..{b}"
                        );
                    }
                }
                // Arbitrary subsets in any order, with repeats.
                let picks: Vec<usize> = (0..3 * n_rows).map(|k| (k * 37 + 11) % n_rows).collect();
                let mut some = vec![f64::NAN; picks.len()];
                p.output_rows(&u1, &picks, &mut some);
                let want: Vec<f64> = picks.iter().map(|&r| full[r]).collect();
                assert_eq!(bits(&some), bits(&want));
                // The FMU's min_tension, the old way and the new ones.
                let mut buf = vec![0.0; n_rows];
                let old = p.min_output(&u1, &mut buf, n_contract..n_rows);
                assert_eq!(bits(&buf), bits(&full));
                let fold = full[n_contract..]
                    .iter()
                    .copied()
                    .fold(f64::INFINITY, f64::min);
                assert_eq!(old.to_bits(), fold.to_bits());
                assert!(p.outputs_surely_finite(&u1));
            }
        }
    }
}

#[test]
fn finiteness_bound_is_never_wrong() {
    let m = chain_model(&ChainSpec::default());
    let rows = fmu_rows(&m, false);
    let n = m.n_dof();
    for mut p in propagators(&m, &rows) {
        let mut out = vec![0.0; rows.len()];
        let u = input(0.3);
        assert!(p.outputs_surely_finite(&u));
        for bad in [
            f64::NAN,
            f64::INFINITY,
            -f64::INFINITY,
            1e300,
            -1e305,
            f64::MAX,
        ] {
            // A huge or non-finite velocity, displacement or input.
            for (q_scale, qd_scale) in [(bad, 0.0), (0.0, bad), (1.0, 1.0)] {
                let q = DVector::from_element(n, 0.0).map(|_| q_scale);
                let qd = DVector::from_element(n, 0.0).map(|_| qd_scale);
                let mut ub = u;
                if q_scale == 1.0 {
                    ub[1] = bad;
                }
                if !(q_scale.is_finite() && qd_scale.is_finite()) {
                    // set_physical_state refuses non-finite states; restore takes none.
                    continue;
                }
                p.set_physical_state(&q, &qd).unwrap();
                p.outputs(&ub, &mut out);
                if p.outputs_surely_finite(&ub) {
                    assert!(out.iter().all(|v| v.is_finite()), "bound said finite");
                }
                if out.iter().any(|v| !v.is_finite()) {
                    assert!(!p.outputs_surely_finite(&ub));
                }
            }
        }
        // Non-finite inputs the rows use are never "surely finite".
        for k in 0..9 {
            let mut ub = u;
            ub[k] = f64::NAN;
            p.outputs(&ub, &mut out);
            if out.iter().any(|v| v.is_nan()) {
                assert!(!p.outputs_surely_finite(&ub), "input {k}");
            }
        }
    }
}

#[test]
#[should_panic(expected = "output rows 0..4 of 54 into a buffer of 3")]
fn outputs_range_checks_the_buffer() {
    let m = chain_model(&ChainSpec::default());
    let p = Propagator::new(&m, Integrator::Modal, fmu_rows(&m, false)).unwrap();
    let mut out = vec![0.0; 3];
    p.outputs_range(&[0.0; 9], 0..4, &mut out);
}

#[test]
#[should_panic(expected = "output row 54 out of range")]
fn output_rows_checks_the_rows() {
    let m = chain_model(&ChainSpec::default());
    let rows = fmu_rows(&m, false);
    let n = rows.len();
    let p = Propagator::new(&m, Integrator::Modal, rows).unwrap();
    let mut out = vec![0.0; 1];
    p.output_rows(&[0.0; 9], &[n], &mut out);
}
