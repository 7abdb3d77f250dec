//! `fmi2SetReal`, `fmi2SetRealInputDerivatives` and `fmi2GetReal` give the same bits and
//! the same errors whether the value references come as one contiguous run of inputs or
//! outputs (the layer's fast path) or in any other order (the general path).

mod common;

use common::*;
use hangoff_fmu::fmi2::types::*;
use hangoff_fmu::fmi2_exports as fmi;
use hangoff_fmu::generated;

/// The nine inputs (vr 0-8, contiguous) at step k: sines with their rates and accelerations.
fn inputs(k: usize, h: f64) -> ([f64; 9], [f64; 9]) {
    let at = |t: f64| -> [f64; 9] {
        let (a, w) = ([0.4, 0.8, 0.01], [0.45, 0.62, 0.9]);
        std::array::from_fn(|i| {
            let (c, d) = (i % 3, i / 3);
            let arg = w[c] * t + 0.1 * c as f64;
            match d {
                0 => a[c] * arg.sin(),
                1 => a[c] * w[c] * arg.cos(),
                _ => -a[c] * w[c] * w[c] * arg.sin(),
            }
        })
    };
    let (u0, u1) = (at(k as f64 * h), at((k + 1) as f64 * h));
    (u0, std::array::from_fn(|i| (u1[i] - u0[i]) / h))
}

fn input_vrs() -> Vec<u32> {
    hangoff_linear::INPUT_NAMES.iter().map(|n| vr(n)).collect()
}

/// How a run passes its value references.
#[derive(Clone, Copy, Debug)]
enum Pattern {
    /// All inputs and all outputs as single contiguous runs (the fast path).
    Runs,
    /// One value reference per call.
    OneByOne,
    /// Reversed order, and the outputs with an input appended.
    Shuffled,
    /// Contiguous runs, but only part of them (inputs 2..7, outputs without the first).
    PartialRuns,
}

/// The output bits of `n` steps of `h`, plus the inputs read back after each step.
fn run(integrator: i32, h: f64, n: usize, pattern: Pattern) -> Vec<u64> {
    let ins = input_vrs();
    let outs = output_vrs();
    let mut s = Slave::started("path", damping("modal"), integrator, &[(vr("heave"), 0.2)]);
    let mut bits = Vec::new();
    for k in 0..n {
        let (u, du) = inputs(k, h);
        match pattern {
            Pattern::Runs => {
                assert_eq!(s.set_many(&ins, &u), Status::Ok);
                assert_eq!(s.set_der(&ins, &du), Status::Ok);
            }
            Pattern::OneByOne => {
                for i in 0..9 {
                    assert_eq!(s.set(ins[i], u[i]), Status::Ok);
                    assert_eq!(s.set_der(&ins[i..i + 1], &du[i..i + 1]), Status::Ok);
                }
            }
            Pattern::Shuffled => {
                let r: Vec<u32> = ins.iter().rev().copied().collect();
                let (ur, dr): (Vec<f64>, Vec<f64>) = (0..9).rev().map(|i| (u[i], du[i])).unzip();
                assert_eq!(s.set_der(&r, &dr), Status::Ok);
                assert_eq!(s.set_many(&r, &ur), Status::Ok);
            }
            Pattern::PartialRuns => {
                assert_eq!(s.set_many(&ins[..2], &u[..2]), Status::Ok);
                assert_eq!(s.set_many(&ins[2..7], &u[2..7]), Status::Ok);
                assert_eq!(s.set_many(&ins[7..], &u[7..]), Status::Ok);
                assert_eq!(s.set_der(&ins[..4], &du[..4]), Status::Ok);
                assert_eq!(s.set_der(&ins[4..], &du[4..]), Status::Ok);
            }
        }
        assert_eq!(s.step(h), Status::Ok, "{}", s.last());
        let values: Vec<f64> = match pattern {
            Pattern::Runs => s.get_many(&outs),
            Pattern::OneByOne => outs.iter().map(|&r| s.get(r)).collect(),
            Pattern::Shuffled => {
                let mut r: Vec<u32> = outs.iter().rev().copied().collect();
                r.push(ins[4]);
                let mut v = s.get_many(&r);
                assert_eq!(v.pop().unwrap().to_bits(), s.get(ins[4]).to_bits());
                v.reverse();
                v
            }
            Pattern::PartialRuns => {
                let mut v = vec![s.get(outs[0])];
                v.extend(s.get_many(&outs[1..]));
                v
            }
        };
        bits.extend(values.iter().map(|v| v.to_bits()));
        bits.extend(s.get_many(&ins).iter().map(|v| v.to_bits()));
    }
    bits
}

#[test]
fn contiguous_runs_give_the_bits_of_any_other_order() {
    for (integrator, h) in [(2, 1.0), (2, 0.1), (1, 1.0)] {
        let reference = run(integrator, h, 200, Pattern::OneByOne);
        for p in [Pattern::Runs, Pattern::Shuffled, Pattern::PartialRuns] {
            assert!(
                run(integrator, h, 200, p) == reference,
                "{p:?}, integrator {integrator}, h = {h}: not the bits of one-by-one calls"
            );
        }
    }
}

#[test]
fn contiguous_runs_refuse_what_single_values_refuse() {
    let ins = input_vrs();
    let outs = output_vrs();
    let mut s = Slave::started("bad_runs", damping("modal"), 2, &[]);
    let (u, du) = inputs(3, 1.0);
    assert_eq!(s.set_many(&ins, &u), Status::Ok);
    // A non-finite value in a run: the variable is named and nothing is set.
    for bad in [f64::NAN, f64::INFINITY] {
        let mut v = u;
        v[5] = bad;
        assert_eq!(s.set_many(&ins, &[0.5; 9]), Status::Ok);
        assert_eq!(s.set_many(&ins, &v), Status::Error);
        assert!(
            s.last().contains(&format!(
                "fmi2SetReal: pitch_vel (vr 5) = {bad}: must be finite; nothing was set"
            )),
            "{}",
            s.last()
        );
        assert_eq!(s.get_many(&ins), vec![0.5; 9], "a refused run set nothing");
        let mut d = du;
        d[8] = bad;
        assert_eq!(s.set_der(&ins, &d), Status::Error);
        assert!(
            s.last().contains(&format!(
                "fmi2SetRealInputDerivatives: pitch_acc (vr 8), derivative of order 1 = {bad}: must be finite; nothing was set"
            )),
            "{}",
            s.last()
        );
    }
    // A run that goes past the inputs: the first value reference that is not one.
    let past: Vec<u32> = (0..=9).collect();
    assert_eq!(s.set_many(&past, &[0.0; 10]), Status::Error);
    assert!(
        s.last().contains("fmi2SetReal: unknown value reference 9"),
        "{}",
        s.last()
    );
    assert_eq!(s.set_der(&past, &[0.0; 10]), Status::Error);
    assert!(
        s.last()
            .contains("fmi2SetRealInputDerivatives: unknown value reference 9"),
        "{}",
        s.last()
    );
    // A contiguous run of outputs cannot be set, nor their derivatives.
    assert_eq!(s.set_many(&outs, &vec![0.0; outs.len()]), Status::Error);
    assert!(
        s.last().contains("load_cell_1 (vr 100) is an output"),
        "{}",
        s.last()
    );
    assert_eq!(s.set_der(&outs, &vec![0.0; outs.len()]), Status::Error);
    assert!(
        s.last()
            .contains("load_cell_1 (vr 100) is an output; derivatives can only be set for inputs"),
        "{}",
        s.last()
    );
    // Orders other than 1 in a run.
    let mut order = [1; 9];
    order[3] = 2;
    let st = unsafe {
        fmi::fmi2SetRealInputDerivatives(s.c, ins.as_ptr(), 9, order.as_ptr(), du.as_ptr())
    };
    assert_eq!(st, Status::Error);
    assert!(
        s.last()
            .contains("surge_vel (vr 3): derivative order 2 is not supported"),
        "{}",
        s.last()
    );
    // Reading a run past the Real outputs: the next value reference is the Integer
    // output slack_segments.
    let last = *outs.last().unwrap();
    let past: Vec<u32> = (outs[0]..=last + 1).collect();
    let mut v = vec![0.0; past.len()];
    assert_eq!(
        unsafe { fmi::fmi2GetReal(s.c, past.as_ptr(), past.len(), v.as_mut_ptr()) },
        Status::Error
    );
    assert!(
        s.last().contains(&format!(
            "fmi2GetReal: variable slack_segments (vr {}) is of type Integer, not Real",
            last + 1
        )),
        "{}",
        s.last()
    );
    // Through all this the instance stayed usable and the runs still work.
    assert_eq!(s.set_many(&ins, &u), Status::Ok);
    assert_eq!(s.set_der(&ins, &du), Status::Ok);
    assert_eq!(s.step(1.0), Status::Ok);
    let got = s.get_many(&outs);
    assert!(got.iter().all(|v| v.is_finite()));
    // The rows, phi, min_tension and peak_tension.
    assert_eq!(got.len(), generated::OUTPUT_NAMES.len() + 3);
}

/// Before initialisation outputs cannot be read, as one run or one by one; inputs can,
/// once in initialisation mode.
#[test]
fn runs_follow_the_state_rules() {
    let ins = input_vrs();
    let outs = output_vrs();
    let s = Slave::new("early");
    let mut v = vec![0.0; outs.len()];
    assert_eq!(
        unsafe { fmi::fmi2GetReal(s.c, outs.as_ptr(), outs.len(), v.as_mut_ptr()) },
        Status::Error
    );
    assert!(
        s.last().contains("fmi2GetReal: illegal call sequence"),
        "{}",
        s.last()
    );
    unsafe {
        assert_eq!(
            fmi::fmi2SetupExperiment(s.c, 0, 0.0, 0.0, 0, 0.0),
            Status::Ok
        );
        assert_eq!(fmi::fmi2EnterInitializationMode(s.c), Status::Ok);
    }
    let (u, _) = inputs(1, 1.0);
    assert_eq!(s.set_many(&ins, &u), Status::Ok);
    assert_eq!(s.get_many(&ins), u.to_vec());
    // The outputs preview the equilibrium the exit will start from, the same as one by one.
    let run = s.get_many(&outs);
    let single: Vec<f64> = outs.iter().map(|&r| s.get(r)).collect();
    assert_eq!(
        run.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        single.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
}
