//! The FMU through its exported FMI functions, as an importer drives it: 10,800 s (three
//! hours, a logger record) at 1 s and 0.1 s communication steps, every input piecewise
//! linear (fmi2SetReal of the nine values and fmi2SetRealInputDerivatives of their slopes
//! at each step), fmi2DoStep, and every output each step (fmi2GetReal of the Real ones,
//! fmi2GetInteger of `slack_segments`, fmi2GetBoolean of `any_slack`, each call checked);
//! for the modal and the direct integrator.
//!
//! A variant reads only the load cells and `total_force` (no `phi`, no `min_tension`), and
//! "set-up only" times instantiation, initialisation and freeing without any step. The
//! "slack", "slack+friction" and "slack+fr.chord" (friction in the chord mode,
//! `friction_chord`) cases switch those options on (quasi-static sheaves, the
//! default damping model) in a JONSWAP seaway that slackens Audacia's ropes again and
//! again (`hangoff_linear::synthetic::JonswapSea`, Tp 9 s, heave 1.6 m and pitch 1.6
//! degrees standard deviation: issue 7's benchmark through the FMI layer).
//!
//! `cargo bench -p hangoff-fmu --bench fmi_run` prints a summary table (best and median of
//! `HANGOFF_BENCH_RUNS` runs, default 21, after a warm-up run: wall time, ratio to real
//! time, time per step, and the same runs' CPU time on Linux), then criterion's
//! measurements of the same runs. A filter argument
//! (`cargo bench -p hangoff-fmu --bench fmi_run -- "1 s modal"`) selects cases in both;
//! `HANGOFF_BENCH_SUMMARY_ONLY=1` skips criterion. Numbers and how they were obtained:
//! docs/performance.md.

use std::ffi::{c_void, CString};
use std::hint::black_box;
use std::ptr;
use std::time::{Duration, Instant};

use criterion::Criterion;
use hangoff_fmu::descriptors::{Causality, VarType};
use hangoff_fmu::fmi2::types::*;
use hangoff_fmu::fmi2_exports as fmi;
use hangoff_fmu::generated;
use hangoff_fmu_testlogger::{Capture, LOGGER};

const DURATION: f64 = 10_800.0;

/// A ship motion: three sines per channel (wave periods 6-14 s), value, rate, acceleration.
fn motion(t: f64) -> [f64; 9] {
    let comps = [(0.45, 0.03), (0.62, 0.05), (0.9, 0.02)];
    let amp = [0.4, 0.8, 0.01]; // surge m, heave m, pitch rad
    let mut u = [0.0; 9];
    for (c, a) in amp.iter().enumerate() {
        for (k, (w, phase)) in comps.iter().enumerate() {
            let s = a * (1.0 - 0.3 * k as f64);
            let arg = w * t + phase * (c + 1) as f64;
            u[c] += s * arg.sin();
            u[c + 3] += s * w * arg.cos();
            u[c + 6] -= s * w * w * arg.sin();
        }
    }
    u
}

fn damping_index(name: &str) -> i32 {
    generated::DAMPING_MODELS
        .iter()
        .position(|d| *d == name)
        .expect("damping model") as i32
}

struct Setup {
    capture: Box<Capture>,
    input_vrs: [u32; 9],
    /// Every Real output (load cells, total_force, phi, min_tension, peak_tension), and the
    /// Integer and Boolean ones (slack_segments, any_slack).
    output_vrs: Vec<u32>,
    integer_output_vrs: Vec<u32>,
    boolean_output_vrs: Vec<u32>,
    /// The load cells and total_force.
    force_vrs: Vec<u32>,
    damping_vr: u32,
    integrator_vr: u32,
    slack_vr: u32,
    friction_vr: u32,
    friction_chord_vr: u32,
}

fn setup() -> Setup {
    let outputs = |t: VarType| {
        generated::VARIABLES
            .iter()
            .filter(|v| v.causality == Causality::Output && v.var_type == t)
            .map(|v| v.vr)
            .collect::<Vec<u32>>()
    };
    let vr = |n: &str| {
        generated::VARIABLES
            .iter()
            .find(|v| v.name == n)
            .unwrap()
            .vr
    };
    Setup {
        capture: Capture::new(),
        input_vrs: std::array::from_fn(|i| {
            hangoff_linear::INPUT_NAMES
                .iter()
                .map(|n| vr(n))
                .nth(i)
                .unwrap()
        }),
        output_vrs: outputs(VarType::Real),
        integer_output_vrs: outputs(VarType::Integer),
        boolean_output_vrs: outputs(VarType::Boolean),
        force_vrs: generated::VARIABLES
            .iter()
            .filter(|v| v.name.starts_with("load_cell_") || v.name == "total_force")
            .map(|v| v.vr)
            .collect(),
        damping_vr: vr("damping_model"),
        integrator_vr: vr("integrator"),
        slack_vr: vr("slack"),
        friction_vr: vr("friction"),
        friction_chord_vr: vr("friction_chord"),
    }
}

/// The input record at every communication point (computed before timing: the bench
/// measures the FMU, not the signal generator).
fn record(h: f64, motion: impl Fn(f64) -> [f64; 9]) -> Vec<[f64; 9]> {
    let n = (DURATION / h).round() as usize;
    (0..=n).map(|k| motion(k as f64 * h)).collect()
}

/// Which switching options a case sets (both off: the linear model).
#[derive(Clone, Copy, PartialEq)]
enum Options {
    Linear,
    Slack,
    SlackFriction,
    /// Slack and friction in the chord friction mode (`friction_chord`).
    SlackFrictionChord,
}

/// Which outputs the master reads after each step.
#[derive(Clone, Copy, PartialEq)]
enum Reads {
    All,
    Forces,
    /// No step at all: instantiation, initialisation and freeing.
    SetupOnly,
}

/// CPU time of the calling thread (Linux `CLOCK_THREAD_CPUTIME_ID`): what a run cost the
/// core it ran on, without the time other processes had that core (on a shared machine
/// the wall-time median mostly measures how often the run was preempted).
#[cfg(all(target_os = "linux", target_pointer_width = "64"))]
fn thread_cpu_time() -> Option<Duration> {
    #[repr(C)]
    struct Timespec {
        tv_sec: i64,
        tv_nsec: i64,
    }
    extern "C" {
        fn clock_gettime(clock: i32, tp: *mut Timespec) -> i32;
    }
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    let mut t = Timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: glibc's clock_gettime with a valid clock id and a pointer to a timespec
    // (two 64-bit fields on 64-bit Linux).
    let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut t) };
    (rc == 0).then(|| Duration::new(t.tv_sec as u64, t.tv_nsec as u32))
}

#[cfg(not(all(target_os = "linux", target_pointer_width = "64")))]
fn thread_cpu_time() -> Option<Duration> {
    None
}

/// One full run; returns the wall time, the thread's CPU time (where available) and a
/// checksum of the outputs.
fn run(
    s: &Setup,
    h: f64,
    inputs: &[[f64; 9]],
    damping: i32,
    integrator: i32,
    reads: Reads,
    options: Options,
) -> (Duration, Option<Duration>, f64) {
    let cb = fmi2CallbackFunctions {
        // SAFETY: same C ABI (fmi2Status is a C int).
        logger: Some(unsafe {
            std::mem::transmute::<
                hangoff_fmu_testlogger::CLogger,
                unsafe extern "C" fn(*mut c_void, fmi2String, Status, fmi2String, fmi2String, ...),
            >(LOGGER)
        }),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: s.capture.env(),
    };
    let name = CString::new("bench").unwrap();
    let guid = CString::new(generated::GUID).unwrap();
    let n = if reads == Reads::SetupOnly {
        0
    } else {
        (DURATION / h).round() as usize
    };
    let vrs = if reads == Reads::Forces {
        &s.force_vrs
    } else {
        &s.output_vrs
    };
    let mut out = vec![0.0; vrs.len()];
    let mut ints = vec![0; s.integer_output_vrs.len()];
    let mut bools = vec![0; s.boolean_output_vrs.len()];
    let order = [1; 9];
    let mut checksum = 0.0;
    let cpu_start = thread_cpu_time();
    let start = Instant::now();
    unsafe {
        let c = fmi::fmi2Instantiate(
            name.as_ptr(),
            FMI2_CO_SIMULATION,
            guid.as_ptr(),
            ptr::null(),
            &cb,
            0,
            0,
        );
        assert!(!c.is_null());
        assert_eq!(
            fmi::fmi2SetInteger(c, &s.damping_vr, 1, &damping),
            Status::Ok
        );
        assert_eq!(
            fmi::fmi2SetInteger(c, &s.integrator_vr, 1, &integrator),
            Status::Ok
        );
        let on = [FMI2_TRUE];
        if options != Options::Linear {
            assert_eq!(fmi::fmi2SetBoolean(c, &s.slack_vr, 1, on.as_ptr()), Status::Ok);
        }
        if matches!(options, Options::SlackFriction | Options::SlackFrictionChord) {
            assert_eq!(fmi::fmi2SetBoolean(c, &s.friction_vr, 1, on.as_ptr()), Status::Ok);
        }
        if options == Options::SlackFrictionChord {
            assert_eq!(fmi::fmi2SetBoolean(c, &s.friction_chord_vr, 1, on.as_ptr()), Status::Ok);
        }
        assert_eq!(
            fmi::fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, DURATION),
            Status::Ok
        );
        assert_eq!(fmi::fmi2EnterInitializationMode(c), Status::Ok);
        assert_eq!(
            fmi::fmi2SetReal(c, s.input_vrs.as_ptr(), 9, inputs[0].as_ptr()),
            Status::Ok
        );
        assert_eq!(fmi::fmi2ExitInitializationMode(c), Status::Ok);
        for k in 0..n {
            let t = k as f64 * h;
            let (u, next) = (&inputs[k], &inputs[k + 1]);
            let slope: [f64; 9] = std::array::from_fn(|i| (next[i] - u[i]) / h);
            fmi::fmi2SetReal(c, s.input_vrs.as_ptr(), 9, u.as_ptr());
            fmi::fmi2SetRealInputDerivatives(
                c,
                s.input_vrs.as_ptr(),
                9,
                order.as_ptr(),
                slope.as_ptr(),
            );
            let st = fmi::fmi2DoStep(c, t, h, 1);
            assert_eq!(st, Status::Ok, "fmi2DoStep at t = {t} s");
            assert_eq!(fmi::fmi2GetReal(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()), Status::Ok);
            checksum += out[0];
            if reads == Reads::All {
                let (iv, bv) = (&s.integer_output_vrs, &s.boolean_output_vrs);
                assert_eq!(fmi::fmi2GetInteger(c, iv.as_ptr(), iv.len(), ints.as_mut_ptr()), Status::Ok);
                assert_eq!(fmi::fmi2GetBoolean(c, bv.as_ptr(), bv.len(), bools.as_mut_ptr()), Status::Ok);
                checksum += f64::from(ints[0]) + f64::from(bools[0]);
            }
        }
        fmi::fmi2Terminate(c);
        fmi::fmi2FreeInstance(c);
    }
    let wall = start.elapsed();
    let cpu = thread_cpu_time()
        .zip(cpu_start)
        .map(|(end, start)| end.saturating_sub(start));
    (wall, cpu, black_box(checksum))
}

/// The first command-line argument that is not an option (criterion's filter), if any.
fn filter() -> Option<String> {
    std::env::args().skip(1).find(|a| !a.starts_with('-'))
}

fn main() {
    let s = setup();
    let modal = damping_index("modal");
    let default_damping = generated::DEFAULT_DAMPING_MODEL;
    // (step label, h, integrator label, damping, integrator, reads, reads label, options)
    let cases = [
        ("1.0 s", 1.0, "modal (2)", modal, 2, Reads::All, "all", Options::Linear),
        ("1.0 s", 1.0, "modal (2)", modal, 2, Reads::Forces, "forces", Options::Linear),
        ("1.0 s", 1.0, "direct (1)", modal, 1, Reads::All, "all", Options::Linear),
        ("0.1 s", 0.1, "modal (2)", modal, 2, Reads::All, "all", Options::Linear),
        ("0.1 s", 0.1, "direct (1)", modal, 1, Reads::All, "all", Options::Linear),
        ("-", 1.0, "modal (2)", modal, 2, Reads::SetupOnly, "set-up only", Options::Linear),
        ("-", 1.0, "direct (1)", modal, 1, Reads::SetupOnly, "set-up only", Options::Linear),
        ("1.0 s", 1.0, "slack", default_damping, 0, Reads::All, "all", Options::Slack),
        ("1.0 s", 1.0, "slack+friction", default_damping, 0, Reads::All, "all", Options::SlackFriction),
        ("1.0 s", 1.0, "slack+fr.chord", default_damping, 0, Reads::All, "all", Options::SlackFrictionChord),
    ];
    let name = |label: &str, integ: &str, reads: &str| format!("{label} {integ} {reads}");
    let filter = filter();
    let selected = |n: &str| filter.as_deref().is_none_or(|f| n.contains(f));
    let runs: usize = std::env::var("HANGOFF_BENCH_RUNS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(21)
        .max(1);
    println!("{} FMU ({} DOFs), {DURATION} s simulated, modal damping (slack cases: the default damping model, quasi-static sheaves, a JONSWAP seaway), inputs piecewise linear; reads: all = every output each step, forces = load cells and total_force only", generated::MODEL_IDENTIFIER, generated::DOF_NAMES.len());
    println!("best and median of {runs} runs after a warm-up run");
    println!(
        "{:<6} {:<11} {:<12} {:>10} {:>10} {:>14} {:>10} {:>10} {:>10} {:>10}",
        "step",
        "integrator",
        "reads",
        "best [ms]",
        "median",
        "real time / x",
        "best [us]",
        "median",
        "CPU best",
        "median"
    );
    println!(
        "{:<31} {:>10} {:>10} {:>14} {:>21} {:>21}",
        "", "wall", "wall", "(best)", "per step (wall)", "CPU time [ms]"
    );
    let sea = hangoff_linear::synthetic::JonswapSea::new(9.0, 1.6, 1.6f64.to_radians());
    let records = [record(1.0, motion), record(0.1, motion), record(1.0, |t| sea.at(t))];
    let inputs = |h: f64, o: Options| match (h == 1.0, o) {
        (true, Options::Linear) => &records[0],
        (false, _) => &records[1],
        (true, _) => &records[2],
    };
    for (label, h, integ_name, damping, integrator, reads, reads_name, options) in cases {
        if !selected(&name(label, integ_name, reads_name)) {
            continue;
        }
        let _ = run(&s, h, inputs(h, options), damping, integrator, reads, options); // warm-up
        let (mut times, mut cpu_times): (Vec<f64>, Vec<Option<f64>>) = (0..runs)
            .map(|_| {
                let (wall, cpu, _) = run(&s, h, inputs(h, options), damping, integrator, reads, options);
                (wall.as_secs_f64(), cpu.map(|c| c.as_secs_f64()))
            })
            .unzip();
        times.sort_by(f64::total_cmp);
        let best = times[0];
        let median = times[runs / 2];
        // CPU time of the same runs, best and median [ms] ("-" where not measured).
        let cpu: Option<Vec<f64>> = cpu_times.drain(..).collect();
        let cpu = cpu.map_or_else(
            || format!("{:>10} {:>10}", "-", "-"),
            |mut c| {
                c.sort_by(f64::total_cmp);
                format!("{:>10.3} {:>10.3}", c[0] * 1e3, c[runs / 2] * 1e3)
            },
        );
        if reads == Reads::SetupOnly {
            println!(
                "{label:<6} {integ_name:<11} {reads_name:<12} {:>10.3} {:>10.3} {:>14} {:>10} {:>10} {cpu}",
                best * 1e3,
                median * 1e3,
                "",
                "",
                ""
            );
            continue;
        }
        let steps = DURATION / h;
        println!(
            "{label:<6} {integ_name:<11} {reads_name:<12} {:>10.2} {:>10.2} {:>14.0} {:>10.3} {:>10.3} {cpu}",
            best * 1e3,
            median * 1e3,
            DURATION / best,
            best / steps * 1e6,
            median / steps * 1e6
        );
    }
    if std::env::var_os("HANGOFF_BENCH_SUMMARY_ONLY").is_some_and(|v| v != "0") {
        return;
    }
    let mut c = Criterion::default()
        .configure_from_args()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500));
    let mut g = c.benchmark_group("fmi_run_10800s");
    for (label, h, integ_name, damping, integrator, reads, reads_name, options) in cases {
        g.bench_function(name(label, integ_name, reads_name), |b| {
            b.iter(|| run(&s, h, inputs(h, options), damping, integrator, reads, options))
        });
    }
    g.finish();
    c.final_summary();
}
