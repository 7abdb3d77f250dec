//! Test support for the importer tests: builds the C mass-spring-damper model
//! (tests/fmus/msd.c) into a real FMU, writes crafted archives, and gives the model's
//! analytic solution.
#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Which build of the test model to make; the flags go both into the C build and into the
/// hand-written modelDescription.xml, so they always agree.
#[derive(Clone, Copy, Debug)]
pub struct Variant {
    pub interpolate: bool,
    pub state: bool,
    pub variable_step: bool,
    pub once_per_process: bool,
    pub omit_functions: bool,
}

impl Variant {
    /// canInterpolateInputs, FMU states, variable steps.
    pub const FULL: Variant = Variant { interpolate: true, state: true, variable_step: true, once_per_process: false, omit_functions: false };
    /// Held inputs, no FMU state, fixed step size.
    pub const HOLD: Variant = Variant { interpolate: false, state: false, variable_step: false, once_per_process: false, omit_functions: false };
}

/// Model constants as the C model starts them (kg, N/m, N.s/m).
pub const M: f64 = 1.0;
pub const K: f64 = 4.0;
pub const C: f64 = 0.4;

/// Compiles tests/fmus/msd.c into `dir/msd.so` for `variant`.
pub fn compile_model(dir: &Path, variant: Variant) -> PathBuf {
    let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fmus/msd.c");
    let output = dir.join("msd.so");
    let compiler = std::env::var("CC").unwrap_or_else(|_| "cc".to_string());
    let mut command = Command::new(compiler);
    command.args(["-shared", "-fPIC", "-O2", "-Wall", "-Wextra", "-o"]).arg(&output).arg(&source).arg("-lm");
    if !variant.interpolate {
        command.arg("-DMSD_NO_INTERPOLATION");
    }
    if !variant.state {
        command.arg("-DMSD_NO_STATE");
    }
    if variant.omit_functions {
        command.arg("-DMSD_OMIT_FUNCTIONS");
    }
    let result = command.output().expect("a C compiler (cc) is needed to build the test FMU");
    assert!(result.status.success(), "compiling msd.c failed:\n{}", String::from_utf8_lossy(&result.stderr));
    output
}

/// The model description of the test model, with the capability flags of `variant`.
pub fn model_description(variant: Variant) -> String {
    let flag = |b: bool| if b { "true" } else { "false" };
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="msd" guid="{{7d1a3c52-msd-test}}"
    description="Mass-spring-damper test model" generationTool="hangoff importer tests"
    variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="msd" canHandleVariableCommunicationStepSize="{variable}"
      canInterpolateInputs="{interpolate}" maxOutputDerivativeOrder="0"
      canGetAndSetFMUstate="{state}" canSerializeFMUstate="{state}"
      canBeInstantiatedOnlyOncePerProcess="{once}"/>
  <UnitDefinitions>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="m"><BaseUnit m="1"/><DisplayUnit name="mm" factor="1000"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="N/m"><BaseUnit kg="1" s="-2"/></Unit>
    <Unit name="N.s/m"><BaseUnit kg="1" s="-1"/></Unit>
    <Unit name="N.s"><BaseUnit kg="1" m="1" s="-1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Force"><Real quantity="Force" unit="N"/></SimpleType>
    <SimpleType name="FailMode">
      <Enumeration>
        <Item name="none" value="0"/><Item name="error" value="1"/>
        <Item name="fatal" value="2"/><Item name="discard" value="3"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories><Category name="logAll"/><Category name="logError"/></LogCategories>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="force" valueReference="0" causality="input" description="Applied force"><Real declaredType="Force" start="0"/></ScalarVariable>
    <ScalarVariable name="x" valueReference="1" causality="output"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="v" valueReference="2" causality="output"><Real unit="m/s" derivative="2"/></ScalarVariable>
    <ScalarVariable name="impulse" valueReference="3" causality="output" description="Integral of the force"><Real unit="N.s"/></ScalarVariable>
    <ScalarVariable name="m" valueReference="10" causality="parameter" variability="fixed"><Real unit="kg" start="1"/></ScalarVariable>
    <ScalarVariable name="k" valueReference="11" causality="parameter" variability="fixed"><Real unit="N/m" start="4"/></ScalarVariable>
    <ScalarVariable name="c" valueReference="12" causality="parameter" variability="tunable"><Real unit="N.s/m" start="0.4"/></ScalarVariable>
    <ScalarVariable name="x0" valueReference="13" causality="parameter" variability="fixed"><Real unit="m" start="0"/></ScalarVariable>
    <ScalarVariable name="v0" valueReference="14" causality="parameter" variability="fixed"><Real unit="m/s" start="0"/></ScalarVariable>
    <ScalarVariable name="fail_time" valueReference="15" causality="parameter" variability="fixed"><Real unit="s" start="0"/></ScalarVariable>
    <ScalarVariable name="fail_mode" valueReference="0" causality="parameter" variability="fixed"><Enumeration declaredType="FailMode" start="0"/></ScalarVariable>
    <ScalarVariable name="invert_force" valueReference="0" causality="parameter" variability="fixed"><Boolean start="false"/></ScalarVariable>
    <ScalarVariable name="label" valueReference="0" causality="parameter" variability="fixed"><String start="msd"/></ScalarVariable>
    <ScalarVariable name="time" valueReference="99" causality="independent"><Real unit="s"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies="1" dependenciesKind="dependent"/>
    </Outputs>
    <Derivatives><Unknown index="3"/></Derivatives>
    <InitialUnknowns><Unknown index="2"/><Unknown index="3"/><Unknown index="4"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"#,
        variable = flag(variant.variable_step),
        interpolate = flag(variant.interpolate),
        state = flag(variant.state),
        once = flag(variant.once_per_process),
    )
}

/// One entry of a hand-made zip archive.
pub enum Entry<'a> {
    File(&'a str, &'a [u8]),
    Symlink(&'a str, &'a str),
    Dir(&'a str),
}

/// Writes a zip archive with exactly `entries` (names unchecked, so crafted ones go in).
pub fn write_zip(path: &Path, entries: &[Entry]) {
    let file = std::fs::File::create(path).unwrap();
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    for entry in entries {
        match entry {
            Entry::File(name, bytes) => {
                zip.start_file(*name, options).unwrap();
                zip.write_all(bytes).unwrap();
            }
            Entry::Symlink(name, target) => zip.add_symlink(*name, *target, options).unwrap(),
            Entry::Dir(name) => zip.add_directory(*name, options).unwrap(),
        }
    }
    zip.finish().unwrap();
}

/// Builds `dir/<name>.fmu` from the compiled test model, with `xml` as its model description.
pub fn build_fmu_with(dir: &Path, name: &str, variant: Variant, xml: &str) -> PathBuf {
    let build = dir.join(format!("{name}-build"));
    std::fs::create_dir_all(&build).unwrap();
    let binary = std::fs::read(compile_model(&build, variant)).unwrap();
    let path = dir.join(format!("{name}.fmu"));
    write_zip(&path, &[
        Entry::File("modelDescription.xml", xml.as_bytes()),
        Entry::Dir("binaries/"),
        Entry::Dir("binaries/linux64/"),
        Entry::File("binaries/linux64/msd.so", &binary),
        Entry::File("resources/readme.txt", b"test resources"),
    ]);
    path
}

/// Builds `dir/<name>.fmu`: the test model in `variant`.
pub fn build_fmu(dir: &Path, name: &str, variant: Variant) -> PathBuf {
    build_fmu_with(dir, name, variant, &model_description(variant))
}

/// The model's free response constants: decay rate sigma (1/s) and damped frequency (rad/s).
fn modal() -> (f64, f64) {
    let sigma = C / (2.0 * M);
    (sigma, (K / M - sigma * sigma).sqrt())
}

/// Displacement (m) for a unit step of force (1 N from t = 0), zero initial state.
pub fn step_response(t: f64) -> f64 {
    if t <= 0.0 {
        return 0.0;
    }
    let (sigma, wd) = modal();
    (1.0 - (-sigma * t).exp() * ((wd * t).cos() + sigma / wd * (wd * t).sin())) / K
}

/// Displacement (m) for a unit ramp of force (1 N/s from t = 0), zero initial state.
pub fn ramp_response(t: f64) -> f64 {
    if t <= 0.0 {
        return 0.0;
    }
    let (sigma, wd) = modal();
    let a = C / (K * K);
    let b = (sigma * a - 1.0 / K) / wd;
    t / K - C / (K * K) + (-sigma * t).exp() * (a * (wd * t).cos() + b * (wd * t).sin())
}

/// Free response (m) from x(0) = x0, v(0) = 0.
pub fn free_response(t: f64, x0: f64) -> f64 {
    let (sigma, wd) = modal();
    x0 * (-sigma * t).exp() * ((wd * t).cos() + sigma / wd * (wd * t).sin())
}

/// Displacement (m) for the force that joins samples (times, values) by straight lines,
/// starting at rest: superposition of a step of the first value and ramps at each slope change.
pub fn piecewise_linear_response(times: &[f64], values: &[f64], t: f64) -> f64 {
    let mut x = values[0] * step_response(t - times[0]);
    let mut previous_slope = 0.0;
    for i in 0..times.len() - 1 {
        let slope = (values[i + 1] - values[i]) / (times[i + 1] - times[i]);
        x += (slope - previous_slope) * ramp_response(t - times[i]);
        previous_slope = slope;
    }
    // Beyond the last sample the force is not used by the tests.
    x
}

/// The built `hangoff` program with `args`, TMPDIR pointed at `tmp` and RUST_LOG unset,
/// to be run.
pub fn hangoff_command(tmp: &Path, args: &[&std::ffi::OsStr]) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_hangoff"));
    cmd.args(args).env("TMPDIR", tmp).env_remove("RUST_LOG");
    cmd
}

/// Runs the built `hangoff` program with `args`, TMPDIR pointed at `tmp` (so the test can see
/// that the program leaves no temporary folders); returns (success, stdout, stderr).
pub fn run_hangoff(tmp: &Path, args: &[&std::ffi::OsStr]) -> (bool, String, String) {
    let output = hangoff_command(tmp, args).output().unwrap();
    (output.status.success(), String::from_utf8_lossy(&output.stdout).into_owned(), String::from_utf8_lossy(&output.stderr).into_owned())
}
