//! `hangoff simulate` and `hangoff inspect` as a user runs them: the result file, the
//! tables and JSON, and for every bad input a clear message, a non-zero exit, no output file
//! and no temporary folder left behind.

mod importer_common;

use std::ffi::OsStr;
use std::path::{Path, PathBuf};

use importer_common::*;

struct Setup {
    dir: tempfile::TempDir,
    /// TMPDIR of the program under test: must be empty after every run.
    tmp: PathBuf,
    fmu: PathBuf,
    hold_fmu: PathBuf,
}

fn setup() -> Setup {
    let dir = tempfile::tempdir().unwrap();
    let tmp = dir.path().join("tmp");
    std::fs::create_dir(&tmp).unwrap();
    let fmu = build_fmu(dir.path(), "msd", Variant::FULL);
    let hold_fmu = build_fmu(dir.path(), "hold", Variant::HOLD);
    Setup { dir, tmp, fmu, hold_fmu }
}

impl Setup {
    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    fn write(&self, name: &str, text: &str) -> PathBuf {
        let path = self.path(name);
        std::fs::write(&path, text).unwrap();
        path
    }

    fn run(&self, args: &[&OsStr]) -> (bool, String, String) {
        let outcome = run_hangoff(&self.tmp, args);
        self.assert_no_temporary_files("");
        outcome
    }

    /// The program's TMPDIR is empty (`what`: the case, for the message).
    fn assert_no_temporary_files(&self, what: &str) {
        let left: Vec<_> = std::fs::read_dir(&self.tmp).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert!(left.is_empty(), "{what}temporary files left behind: {left:?}");
    }

    /// Runs `hangoff simulate` expecting failure; returns stderr after checking that no
    /// result file appeared.
    fn simulate_fails(&self, fmu: &Path, extra: &[&str]) -> String {
        let output = self.path("result.csv");
        let mut args: Vec<&OsStr> = vec![OsStr::new("simulate"), fmu.as_os_str(), OsStr::new("-o"), output.as_os_str()];
        args.extend(extra.iter().map(OsStr::new));
        let (ok, _, stderr) = self.run(&args);
        assert!(!ok, "expected failure for {extra:?}");
        assert!(!output.exists(), "no result file may be written when the run fails");
        let leftovers: Vec<_> = std::fs::read_dir(self.dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with(".hangoff-result"))
            .collect();
        assert!(leftovers.is_empty(), "{leftovers:?}");
        stderr
    }
}

fn motions(s: &Setup) -> PathBuf {
    s.write("motions.csv", "time,force\n0,0\n1,2\n2,0\n3,1\n")
}

#[test]
fn simulate_writes_the_result() {
    let s = setup();
    let input = motions(&s);
    let output = s.path("out.csv");
    let (ok, stdout, stderr) = s.run(&[
        OsStr::new("simulate"),
        s.fmu.as_os_str(),
        OsStr::new("--input"),
        input.as_os_str(),
        OsStr::new("-o"),
        output.as_os_str(),
        OsStr::new("--step"),
        OsStr::new("0.5"),
        OsStr::new("--param"),
        OsStr::new("c=0.8"),
        OsStr::new("--param"),
        OsStr::new("fail_mode=none"),
        OsStr::new("--param"),
        OsStr::new("invert_force=false"),
    ]);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("7 rows"), "{stdout}");
    let text = std::fs::read_to_string(&output).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "time,x,v,impulse");
    assert_eq!(lines.len(), 8);
    assert!(lines[1].starts_with("0,0,0,0"), "{}", lines[1]);
    assert!(lines[7].starts_with("3,"), "{}", lines[7]);

    // --record picks the columns; the hold-only FMU runs the same input.
    let output = s.path("held.csv");
    let (ok, _, stderr) = s.run(&[
        OsStr::new("simulate"),
        s.hold_fmu.as_os_str(),
        OsStr::new("-i"),
        input.as_os_str(),
        OsStr::new("-o"),
        output.as_os_str(),
        OsStr::new("--record"),
        OsStr::new("impulse,x"),
        OsStr::new("--stop"),
        OsStr::new("2"),
    ]);
    assert!(ok, "{stderr}");
    let text = std::fs::read_to_string(&output).unwrap();
    assert_eq!(text.lines().next(), Some("time,impulse,x"));
    assert_eq!(text.lines().count(), 202, "DefaultExperiment's 0.01 s step from 0 to 2 s");
}

/// A motion record (`hangoff preprocess`) holds measured forces as `measured_<name>`
/// beside the inputs: `simulate` leaves them out with a note, and runs as without them.
#[test]
fn simulate_leaves_a_records_measured_columns_out_and_says_so() {
    let s = setup();
    let plain = motions(&s);
    let record = s.write("record.csv", "time,force,measured_load_cell_1\n0,0,5\n1,2,6\n2,0,7\n3,1,8\n");
    let run = |input: &Path, output: &Path| {
        let (ok, _, stderr) = s.run(&[OsStr::new("simulate"), s.fmu.as_os_str(), OsStr::new("-i"), input.as_os_str(), OsStr::new("-o"), output.as_os_str(), OsStr::new("--step"), OsStr::new("0.5")]);
        assert!(ok, "{stderr}");
        (std::fs::read_to_string(output).unwrap(), stderr)
    };
    let (expected, quiet) = run(&plain, &s.path("plain.csv"));
    let (got, note) = run(&record, &s.path("from_record.csv"));
    assert_eq!(got, expected);
    assert!(!quiet.contains("not used"), "{quiet}");
    assert!(note.contains(&format!("note: {}: measured_load_cell_1 not used (measurements, not inputs of the FMU)", record.display())), "{note}");
}

#[test]
fn simulate_never_writes_its_result_over_the_fmu_or_the_input() {
    let s = setup();
    let input = motions(&s);
    let (fmu_bytes, input_text) = (std::fs::read(&s.fmu).unwrap(), std::fs::read_to_string(&input).unwrap());
    for (target, what) in [(&s.fmu, "is also the FMU"), (&input, "is also the input table")] {
        let (ok, _, stderr) = s.run(&[OsStr::new("simulate"), s.fmu.as_os_str(), OsStr::new("--input"), input.as_os_str(), OsStr::new("-o"), target.as_os_str()]);
        assert!(!ok && stderr.contains(&format!("{}: {what}; write the result to another file", target.display())), "{stderr}");
    }
    assert_eq!(std::fs::read(&s.fmu).unwrap(), fmu_bytes);
    assert_eq!(std::fs::read_to_string(&input).unwrap(), input_text);
}

#[test]
fn a_single_input_row_needs_a_stop_time() {
    let s = setup();
    let one = s.write("one.csv", "time,force\n0.5,2\n");
    let stderr = s.simulate_fails(&s.fmu.clone(), &["--input", one.to_str().unwrap()]);
    assert!(stderr.contains("one.csv has a single row (t = 0.5 s), whose values are held: give the stop time (--stop), or at least two rows"), "{stderr}");
    // With --stop the row is held to it.
    let output = s.path("held.csv");
    let (ok, stdout, stderr) = s.run(&[OsStr::new("simulate"), s.fmu.as_os_str(), OsStr::new("--input"), one.as_os_str(), OsStr::new("--stop"), OsStr::new("1.5"), OsStr::new("--step"), OsStr::new("0.5"), OsStr::new("-o"), output.as_os_str()]);
    assert!(ok && stdout.contains("0.5 s to 1.5 s"), "{stdout}{stderr}");
}

#[test]
fn inspect_shows_tables_and_json() {
    let s = setup();
    let (ok, stdout, stderr) = s.run(&[OsStr::new("inspect"), s.fmu.as_os_str()]);
    assert!(ok, "{stderr}");
    for expected in [
        "model           msd",
        "platforms       linux64",
        "default run     start 0 s, stop 10 s, step 0.01 s, tolerance -",
        "canInterpolateInputs                    yes",
        "canBeInstantiatedOnlyOncePerProcess     no",
        "units           N, m, m/s, kg, N/m, N.s/m, N.s, s",
        "variables (14)",
    ] {
        assert!(stdout.contains(expected), "missing '{expected}' in:\n{stdout}");
    }
    let force_row = stdout.lines().find(|l| l.trim_start().starts_with("force")).unwrap();
    for cell in ["0", "input", "continuous", "Real (Force)", "N", "Applied force"] {
        assert!(force_row.contains(cell), "{force_row}");
    }
    assert!(stdout.lines().any(|l| l.contains("fail_mode") && l.contains("Enumeration (FailMode)")), "{stdout}");

    let (ok, stdout, stderr) = s.run(&[OsStr::new("inspect"), s.fmu.as_os_str(), OsStr::new("--json")]);
    assert!(ok, "{stderr}");
    let json: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(json["platforms"], serde_json::json!(["linux64"]));
    let md = &json["model_description"];
    assert_eq!(md["co_simulation"]["model_identifier"], "msd");
    assert_eq!(md["co_simulation"]["can_interpolate_inputs"], true);
    assert_eq!(md["model_variables"][0]["name"], "force");
    assert_eq!(md["model_variables"][0]["causality"], "input");
    assert_eq!(md["model_variables"][0]["type"]["type"], "Real");
    assert_eq!(md["model_variables"][0]["type"]["declared_type"], "Force");
    assert_eq!(md["model_structure"]["outputs"][2]["dependencies"], serde_json::json!([1]));
}

#[test]
fn bad_fmu_files_fail_clearly() {
    let s = setup();
    let missing = s.path("missing.fmu");
    let stderr = s.simulate_fails(&missing, &[]);
    assert!(stderr.contains(&format!("error: cannot read FMU '{}'", missing.display())), "{stderr}");

    let not_fmu = s.path("plain.fmu");
    write_zip(&not_fmu, &[Entry::File("readme.txt", b"hi")]);
    let stderr = s.simulate_fails(&not_fmu, &[]);
    assert!(stderr.contains("is not an FMU: the archive has no modelDescription.xml"), "{stderr}");

    let v1 = s.path("v1.fmu");
    let xml = model_description(Variant::FULL).replace(r#"fmiVersion="2.0""#, r#"fmiVersion="1.0""#);
    write_zip(&v1, &[Entry::File("modelDescription.xml", xml.as_bytes())]);
    let stderr = s.simulate_fails(&v1, &[]);
    assert!(stderr.contains("modelDescription.xml, line 2: fmiVersion is \"1.0\""), "{stderr}");
    let (ok, _, stderr) = s.run(&[OsStr::new("inspect"), v1.as_os_str()]);
    assert!(!ok && stderr.contains("fmiVersion is \"1.0\""), "{stderr}");

    let windows = s.path("windows.fmu");
    let xml = model_description(Variant::FULL);
    write_zip(&windows, &[Entry::File("modelDescription.xml", xml.as_bytes()), Entry::File("binaries/win64/msd.dll", b"MZ")]);
    let stderr = s.simulate_fails(&windows, &[]);
    assert!(stderr.contains("it has no linux64 binary, only binaries for win64"), "{stderr}");

    let escape = s.path("escape.fmu");
    write_zip(&escape, &[Entry::File("modelDescription.xml", xml.as_bytes()), Entry::File("../../evil.sh", b"#!/bin/sh")]);
    let stderr = s.simulate_fails(&escape, &[]);
    assert!(stderr.contains("entry '../../evil.sh' has a path with '..'"), "{stderr}");
}

#[test]
fn bad_parameters_fail_clearly() {
    let s = setup();
    let input = motions(&s);
    let input = input.to_str().unwrap();
    let fmu = &s.fmu;
    let stderr = s.simulate_fails(fmu, &["-i", input, "--param", "kk=3"]);
    assert!(stderr.contains("in --param: parameter 'kk': FMU 'msd' has no such variable (its parameters: m, k, c, x0, v0, fail_time, fail_mode, invert_force, label)"), "{stderr}");
    let stderr = s.simulate_fails(fmu, &["-i", input, "--param", "m=heavy"]);
    assert!(stderr.contains("parameter 'm': 'heavy' is not a number"), "{stderr}");
    let stderr = s.simulate_fails(fmu, &["-i", input, "--param", "m"]);
    assert!(stderr.contains("parameter 'm': expected NAME=VALUE"), "{stderr}");
    let stderr = s.simulate_fails(fmu, &["-i", input, "--param", "fail_mode=sometimes"]);
    assert!(stderr.contains("'sometimes' is not an integer or an item of enumeration 'FailMode'"), "{stderr}");
    let stderr = s.simulate_fails(fmu, &["-i", input, "--param", "x=1"]);
    assert!(stderr.contains("parameter 'x': it is of causality output with a calculated value, so it cannot be set"), "{stderr}");
    let stderr = s.simulate_fails(fmu, &["-i", input, "--record", "y"]);
    assert!(stderr.contains("output 'y': FMU 'msd' has no such variable (its outputs: x, v, impulse)"), "{stderr}");
    // The last of two values would win without a word.
    let stderr = s.simulate_fails(fmu, &["-i", input, "--param", "m=2", "--param", "c=0.5", "--param", "m=3"]);
    assert!(stderr.contains("--param m is given twice (2 and 3); give each parameter once"), "{stderr}");
}

/// What the FMU says when a call fails is said once, in the error that names the call: not
/// also as a log line before it.
#[test]
fn the_fmus_message_on_a_failed_call_is_said_once() {
    let s = setup();
    let input = motions(&s);
    let stderr = s.simulate_fails(&s.fmu, &["-i", input.to_str().unwrap(), "--param", "m=-2"]);
    let said = "mass m = -2 must be positive";
    assert_eq!(stderr.matches(said).count(), 1, "{stderr}");
    assert!(stderr.contains("fmi2ExitInitializationMode returned fmi2Error; the FMU said:\n  [logError] mass m = -2 must be positive"), "{stderr}");
}

/// An input the table has no column for keeps its start value, and the run says so.
#[test]
fn simulate_names_the_inputs_a_table_leaves_out() {
    let s = setup();
    let times = s.write("times.csv", "time\n0\n1\n2\n");
    let output = s.path("out.csv");
    let (ok, _, stderr) = s.run(&[OsStr::new("simulate"), s.fmu.as_os_str(), OsStr::new("-i"), times.as_os_str(), OsStr::new("-o"), output.as_os_str()]);
    assert!(ok, "{stderr}");
    assert!(stderr.contains("times.csv: no column for input force; it keeps its start value"), "{stderr}");
    // With every input given, no such note.
    let (ok, _, stderr) = s.run(&[OsStr::new("simulate"), s.fmu.as_os_str(), OsStr::new("-i"), motions(&s).as_os_str(), OsStr::new("-o"), output.as_os_str()]);
    assert!(ok && !stderr.contains("no column for input"), "{stderr}");
}

#[test]
fn bad_input_files_fail_clearly() {
    let s = setup();
    let fmu = &s.fmu;
    let missing = s.path("nope.csv");
    let stderr = s.simulate_fails(fmu, &["-i", missing.to_str().unwrap()]);
    assert!(stderr.contains(&format!("cannot read input file '{}'", missing.display())), "{stderr}");

    let cases = [
        ("unknown.csv", "time,forse\n0,0\n1,1\n", "unknown.csv, column 'forse': FMU 'msd' has no variable of this name (its inputs: force)"),
        ("param.csv", "time,m\n0,1\n1,1\n", "param.csv, column 'm': it is a variable of causality parameter, not an input; set parameters with --param"),
        ("text.csv", "time,force\n0,0\nsoon,1\n", "text.csv, line 3, column 'time': 'soon' is not a number"),
        ("value.csv", "time,force\n0,0\n1,strong\n", "value.csv, line 3, column 'force': 'strong' is not a number"),
        ("order.csv", "time,force\n0,0\n2,1\n1,1\n", "order.csv, line 4, column 'time': time 1 s does not increase (the previous row has 2 s)"),
        ("same.csv", "time,force\n0,0\n0,1\n", "same.csv, line 3, column 'time': time 0 s does not increase"),
        ("nan.csv", "time,force\n0,0\n1,NaN\n2,0\n", "nan.csv, line 3, column 'force': the value is NaN; values must be finite numbers"),
        ("ragged.csv", "time,force\n0,0\n1\n", "ragged.csv, line 3: 1 fields where the header has 2"),
        ("header.csv", "t,force\n0,0\n", "header.csv, line 1: the first column is 't'; it must be 'time'"),
        ("empty.csv", "time,force\n", "empty.csv: the file has a header but no data rows"),
    ];
    for (name, text, expected) in cases {
        let path = s.write(name, text);
        let stderr = s.simulate_fails(fmu, &["-i", path.to_str().unwrap()]);
        let expected = expected.replacen(name, &path.display().to_string(), 1);
        assert!(stderr.contains(&expected), "{name}: expected '{expected}' in: {stderr}");
    }
}

#[test]
fn an_fmu_error_fails_the_run_with_its_message() {
    let s = setup();
    let input = motions(&s);
    let stderr = s.simulate_fails(&s.fmu, &["-i", input.to_str().unwrap(), "--param", "m=-1"]);
    assert!(
        stderr.contains(&format!(
            "error: simulating '{}': initialising: instance 'msd': fmi2ExitInitializationMode returned fmi2Error; the FMU said:\n  [logError] mass m = -1 must be positive",
            s.fmu.display()
        )),
        "{stderr}"
    );
    let stderr = s.simulate_fails(&s.fmu, &["-i", input.to_str().unwrap(), "--param", "fail_mode=error", "--param", "fail_time=1.5"]);
    // The step lies between the samples at 1 s and 2 s, lines 3 and 4 of the file.
    let step = format!("step from t = 1.5 s to 1.51 s (inputs from {}, lines 3-4): instance 'msd': fmi2DoStep returned fmi2Error", input.display());
    assert!(stderr.contains(&step), "{stderr}");
    assert!(stderr.contains("requested failure at t = 1.5"), "{stderr}");
    let stderr = s.simulate_fails(&s.fmu, &["-i", input.to_str().unwrap(), "--param", "fail_mode=fatal"]);
    assert!(stderr.contains("fmi2DoStep returned fmi2Fatal"), "{stderr}");

    // A previous result at the same path is left as it was.
    let output = s.path("result.csv");
    std::fs::write(&output, "old").unwrap();
    let (ok, _, _) = s.run(&[
        OsStr::new("simulate"),
        s.fmu.as_os_str(),
        OsStr::new("-i"),
        input.as_os_str(),
        OsStr::new("-o"),
        output.as_os_str(),
        OsStr::new("--param"),
        OsStr::new("m=-1"),
    ]);
    assert!(!ok);
    assert_eq!(std::fs::read_to_string(&output).unwrap(), "old");
}

#[test]
fn impossible_timing_fails_clearly() {
    let s = setup();
    let input = motions(&s);
    let input = input.to_str().unwrap();
    let stderr = s.simulate_fails(&s.fmu, &["-i", input, "--stop", "9"]);
    assert!(stderr.contains("covers 0 s to 3 s, but the simulation runs from 0 s to 9 s"), "{stderr}");
    let stderr = s.simulate_fails(&s.fmu, &["-i", input, "--step", "0"]);
    assert!(stderr.contains("the communication step 0 s is not a positive number"), "{stderr}");
    let stderr = s.simulate_fails(&s.fmu, &["-i", input, "--start", "2", "--stop", "1"]);
    assert!(stderr.contains("the simulation must run forward: start 2 s, stop 1 s"), "{stderr}");
    let stderr = s.simulate_fails(&s.hold_fmu, &["-i", input, "--step", "0.7"]);
    assert!(stderr.contains("cannot handle a variable communication step size"), "{stderr}");
}

/// A running `hangoff simulate` of an FMU that runs for hours (1e5 steps of 1e4 s, each 1e7
/// of the model's internal RK4 steps), TMPDIR at `tmp`, with SIGHUP ignored as `nohup`
/// leaves it when `nohup_like`, its standard error `stderr` (piped to us if `None`);
/// returned once its FMU is unpacked (and so it steps). The guard kills it when dropped,
/// so a failing test does not leave it running.
fn long_simulate(s: &Setup, output: &Path, nohup_like: bool, stderr: Option<std::process::Stdio>) -> KillOnDrop {
    let mut cmd = hangoff_command(&s.tmp, &[OsStr::new("simulate"), s.fmu.as_os_str(), OsStr::new("-o"), output.as_os_str(), OsStr::new("--stop"), OsStr::new("1e9"), OsStr::new("--step"), OsStr::new("1e4")]);
    cmd.stderr(stderr.unwrap_or_else(std::process::Stdio::piped));
    {
        use std::os::unix::process::CommandExt;
        // The dispositions a program started from an interactive shell has, whatever this
        // test was started with (`nohup cargo test` ignores SIGHUP, `cargo test &` in a
        // script SIGINT, and a child inherits ignored signals).
        // SAFETY: only signal(2), async-signal-safe, between fork and exec.
        unsafe {
            cmd.pre_exec(move || {
                for signal in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
                    libc::signal(signal, libc::SIG_DFL);
                }
                if nohup_like {
                    libc::signal(libc::SIGHUP, libc::SIG_IGN);
                }
                Ok(())
            });
        }
    }
    let mut child = KillOnDrop(Some(cmd.spawn().unwrap()));
    let started = std::time::Instant::now();
    loop {
        let unpacked = std::fs::read_dir(&s.tmp).unwrap().filter_map(|e| e.ok()).any(|e| e.path().join("modelDescription.xml").exists());
        if unpacked {
            break;
        }
        assert!(started.elapsed().as_secs() < 60, "the run never unpacked its FMU");
        child.assert_running();
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    child.assert_running();
    child
}

struct KillOnDrop(Option<std::process::Child>);

impl KillOnDrop {
    fn assert_running(&mut self) {
        let child = self.0.as_mut().unwrap();
        if child.try_wait().unwrap().is_some() {
            let mut why = String::new();
            if let Some(e) = child.stderr.as_mut() {
                std::io::Read::read_to_string(e, &mut why).unwrap();
            }
            panic!("the run ended by itself: {why}");
        }
    }

    fn signal(&self, signal: libc::c_int) {
        // SAFETY: kill(2) on our own child's pid; no memory is involved.
        assert_eq!(unsafe { libc::kill(self.0.as_ref().unwrap().id() as libc::pid_t, signal) }, 0);
    }

    /// Its status and standard error (if piped) once it has ended, within a minute.
    fn ended(mut self) -> (std::process::ExitStatus, String) {
        let mut child = self.0.take().unwrap();
        let started = std::time::Instant::now();
        let status = loop {
            if let Some(status) = child.try_wait().unwrap() {
                break status;
            }
            if started.elapsed().as_secs() > 60 {
                let _ = child.kill();
                panic!("still running a minute after the signal");
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
        };
        let mut stderr = String::new();
        if let Some(e) = child.stderr.as_mut() {
            std::io::Read::read_to_string(e, &mut stderr).unwrap();
        }
        (status, stderr)
    }
}

impl Drop for KillOnDrop {
    fn drop(&mut self) {
        if let Some(mut child) = self.0.take() {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// Interrupted (Ctrl-C, `kill`, a lost terminal) while it runs, `simulate` says
/// "interrupted", removes the FMU it unpacked into TMPDIR (a signal skips the destructors
/// that otherwise remove it: every interrupted run left one behind) and ends by that
/// signal, so that a shell sees it was interrupted (and a script's loop stops at Ctrl-C).
#[test]
fn an_interrupted_run_leaves_nothing_behind_and_ends_by_the_signal() {
    use std::os::unix::process::ExitStatusExt;
    let s = setup();
    let output = s.path("long.csv");
    for (signal, name) in [(libc::SIGINT, "SIGINT"), (libc::SIGTERM, "SIGTERM"), (libc::SIGHUP, "SIGHUP")] {
        let child = long_simulate(&s, &output, false, None);
        child.signal(signal);
        let (status, stderr) = child.ended();
        assert_eq!((status.signal(), status.code()), (Some(signal), None), "{name}: {status:?} {stderr}");
        assert!(stderr.contains("error: interrupted"), "{name}: {stderr}");
        s.assert_no_temporary_files(&format!("{name}: "));
        assert!(!output.exists(), "{name}: no result file from an interrupted run");
    }
}

/// Started with SIGHUP ignored (`nohup hangoff ...` over a connection that may drop), the
/// run is not ended by a hangup; Ctrl-C still stops it, and cleans up.
#[test]
fn a_hangup_the_run_was_started_to_ignore_does_not_stop_it() {
    use std::os::unix::process::ExitStatusExt;
    let s = setup();
    let mut child = long_simulate(&s, &s.path("long.csv"), true, None);
    child.signal(libc::SIGHUP);
    std::thread::sleep(std::time::Duration::from_millis(500));
    child.assert_running();
    child.signal(libc::SIGINT);
    let (status, stderr) = child.ended();
    assert_eq!(status.signal(), Some(libc::SIGINT), "{status:?} {stderr}");
    s.assert_no_temporary_files("");
}

/// Standard output that cannot be written ends the run with an error and exit code 1 from
/// a panic hook that skips the destructors: the FMU it unpacked is removed all the same.
#[test]
fn an_unwritable_standard_output_leaves_no_unpacked_fmu_behind() {
    let s = setup();
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full").expect("/dev/full");
    let out = hangoff_command(&s.tmp, &[OsStr::new("simulate"), s.fmu.as_os_str(), OsStr::new("-o"), s.path("r.csv").as_os_str(), OsStr::new("--stop"), OsStr::new("1")]).stdout(full).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("error: cannot write to standard output"), "{err}");
    s.assert_no_temporary_files("");
}

/// With its standard error a full pipe (a paused pager, a stalled log collector), a
/// signal still ends the run at once and cleans up: the handler does not wait to say
/// "interrupted".
#[test]
fn a_signal_ends_the_run_even_when_standard_error_is_blocked() {
    use std::os::fd::AsRawFd;
    use std::os::unix::process::ExitStatusExt;
    let s = setup();
    let (read_end, write_end) = std::io::pipe().unwrap();
    // Non-blocking for filling it here (the child gets it back blocking, as a real full
    // pipe is). The flag belongs to the pipe, so it is set and cleared on one descriptor.
    let blocking = |on: bool| {
        let fd = write_end.as_raw_fd();
        // SAFETY: fcntl(2) reads and sets the status flags of a descriptor we own.
        unsafe {
            let flags = libc::fcntl(fd, libc::F_GETFL);
            libc::fcntl(fd, libc::F_SETFL, if on { flags & !libc::O_NONBLOCK } else { flags | libc::O_NONBLOCK });
        }
    };
    blocking(false);
    let mut filled = 0usize;
    loop {
        match std::io::Write::write(&mut &write_end, &[b'x'; 4096]) {
            Ok(n) => filled += n,
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => break,
            Err(e) => panic!("filling the pipe: {e}"),
        }
    }
    assert!(filled > 0);
    blocking(true);
    let child = long_simulate(&s, &s.path("long.csv"), false, Some(write_end.into()));
    child.signal(libc::SIGTERM);
    let (status, _) = child.ended();
    drop(read_end);
    assert_eq!(status.signal(), Some(libc::SIGTERM), "{status:?}");
    s.assert_no_temporary_files("");
}

/// A closed pipe on standard output (`hangoff inspect x.fmu | head` once `head` has quit)
/// ends the program by SIGPIPE, which runs no destructors: `inspect` and `simulate` remove
/// their unpacked FMU before they print, so nothing is left behind.
#[test]
fn a_closed_standard_output_leaves_no_unpacked_fmu_behind() {
    use std::os::unix::process::ExitStatusExt;
    let s = setup();
    let result = s.path("r.csv");
    let runs: [Vec<&OsStr>; 3] = [
        vec![OsStr::new("inspect"), s.fmu.as_os_str()],
        vec![OsStr::new("inspect"), s.fmu.as_os_str(), OsStr::new("--json")],
        vec![OsStr::new("simulate"), s.fmu.as_os_str(), OsStr::new("-o"), result.as_os_str(), OsStr::new("--stop"), OsStr::new("1")],
    ];
    for args in runs {
        let (read_end, write_end) = std::io::pipe().unwrap();
        // The reader has gone before anything is written.
        drop(read_end);
        let out = hangoff_command(&s.tmp, &args).stdout(write_end).output().unwrap();
        assert_eq!(out.status.signal(), Some(libc::SIGPIPE), "{args:?}: {:?} {}", out.status, String::from_utf8_lossy(&out.stderr));
        s.assert_no_temporary_files(&format!("{args:?}: "));
    }
}
