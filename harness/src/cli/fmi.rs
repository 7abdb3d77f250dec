//! `hangoff simulate` and `hangoff inspect`: run or describe any FMI 2.0 co-simulation FMU.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};

use crate::fmi::{Fmu, FmuArchive, ModelDescription};
use crate::master::{parse_parameter, simulate, InputTable, SimulationOptions};

#[derive(clap::Subcommand)]
pub enum FmiCommand {
    /// Simulate an FMI 2.0 co-simulation FMU, its inputs driven from a CSV time series.
    ///
    /// Inputs are joined linearly between samples (passed with their slope to FMUs that can
    /// interpolate inputs, held over each step otherwise). The result CSV holds time and the
    /// recorded variables at each communication point; it is written only if the run succeeds.
    Simulate {
        /// The .fmu file.
        fmu: PathBuf,
        /// Input samples: CSV with header `time,<input names...>`, time in seconds, strictly
        /// increasing. Without it the FMU's inputs keep their start values.
        #[arg(long, short = 'i', value_name = "CSV")]
        input: Option<PathBuf>,
        /// Result CSV: `time,<recorded names...>`.
        #[arg(long = "output", short = 'o', value_name = "CSV")]
        output: PathBuf,
        /// Communication step, s [default: DefaultExperiment stepSize, else the input sample times].
        #[arg(long, value_name = "S")]
        step: Option<f64>,
        /// Start time, s [default: first input time, else DefaultExperiment startTime, else 0].
        #[arg(long, value_name = "T")]
        start: Option<f64>,
        /// Stop time, s [default: last input time, else DefaultExperiment stopTime].
        #[arg(long, value_name = "T")]
        stop: Option<f64>,
        /// Relative tolerance passed to the FMU [default: DefaultExperiment tolerance].
        #[arg(long)]
        tolerance: Option<f64>,
        /// A parameter value set before initialisation; repeat for several.
        #[arg(long = "param", value_name = "NAME=VALUE")]
        params: Vec<String>,
        /// Variables to record, comma-separated or repeated [default: every output].
        #[arg(long, value_name = "NAME", value_delimiter = ',')]
        record: Vec<String>,
        /// Turn on the FMU's own debug logging (shown with RUST_LOG=hangoff::fmu=info).
        #[arg(long)]
        fmu_log: bool,
    },
    /// Show an FMU's model description: capabilities, units and variables.
    Inspect {
        /// The .fmu file.
        fmu: PathBuf,
        /// Print JSON (the whole parsed model description) instead of tables.
        #[arg(long)]
        json: bool,
    },
}

/// An input table that leaves out some of the FMU's inputs is allowed (they keep their
/// start values), but said: a table without `pitch` beside `pitch_vel` drives the FMU with
/// the pitch held at its start value and its rates applied.
fn note_inputs_not_given(table: &InputTable, md: &ModelDescription) {
    let missing: Vec<&str> = md.inputs().map(|v| v.name.as_str()).filter(|n| !table.names().iter().any(|c| c == n)).collect();
    if !missing.is_empty() {
        let keep = if missing.len() == 1 { "it keeps its start value" } else { "they keep their start values" };
        eprintln!("note: {}: no column for input {}; {keep}", table.origin(), missing.join(", "));
    }
}

/// A motion record (`hangoff preprocess`) holds the measured load cells beside the inputs,
/// as `measured_<name>`: those columns are left out (with a note) unless the FMU has a
/// variable of that name. Any other column that is not an input stays an error.
fn without_measurements(table: InputTable, md: &ModelDescription) -> InputTable {
    let measured = |n: &str| n.starts_with("measured_") && md.variable(n).is_none();
    let left_out: Vec<&str> = table.names().iter().map(String::as_str).filter(|n| measured(n)).collect();
    if !left_out.is_empty() {
        eprintln!("note: {}: {} not used (measurements, not inputs of the FMU)", table.origin(), left_out.join(", "));
    }
    table.without_columns(measured)
}

impl FmiCommand {
    pub fn run(self) -> anyhow::Result<()> {
        match self {
            FmiCommand::Simulate { fmu, input, output, step, start, stop, tolerance, params, record, fmu_log } => {
                crate::output::check_outputs(&[("result table (-o)", Some(&output))], &[("FMU", Some(&fmu)), ("input table", input.as_deref())])?;
                let fmu_file = fmu;
                let fmu = Fmu::open(&fmu_file)?;
                let parameters = params
                    .iter()
                    .map(|text| parse_parameter(fmu.model_description(), text))
                    .collect::<Result<Vec<_>, _>>()
                    .context("in --param")?;
                // The last of two values would win without a word.
                for (i, (name, value)) in parameters.iter().enumerate() {
                    if let Some((_, other)) = parameters[..i].iter().find(|(n, _)| n == name) {
                        bail!("--param {name} is given twice ({other} and {value}); give each parameter once");
                    }
                }
                let inputs = match &input {
                    Some(path) => {
                        let table = without_measurements(InputTable::read_csv(path)?, fmu.model_description());
                        note_inputs_not_given(&table, fmu.model_description());
                        table
                    }
                    None => InputTable::empty(),
                };
                let options = SimulationOptions {
                    start,
                    stop,
                    step,
                    tolerance,
                    parameters,
                    outputs: if record.is_empty() { None } else { Some(record) },
                    fmu_logging: fmu_log,
                    instance_name: None,
                };
                let result = simulate(&fmu, &inputs, &options).with_context(|| format!("simulating '{}'", fmu_file.display()))?;
                result.write_csv(&output)?;
                // Unloaded and its folder removed before anything is printed: a closed pipe
                // on standard output ends the program by SIGPIPE, destructors unrun.
                drop(fmu);
                println!(
                    "wrote {}: {} rows of time and {} variable(s), {} s to {} s",
                    output.display(),
                    result.len(),
                    result.names().len(),
                    result.time().first().copied().unwrap_or(0.0),
                    result.time().last().copied().unwrap_or(0.0)
                );
                Ok(())
            }
            FmiCommand::Inspect { fmu, json } => {
                let archive = FmuArchive::open(&fmu)?;
                let text = if json {
                    let document = serde_json::json!({
                        "file": fmu.display().to_string(),
                        "platforms": archive.platforms(),
                        "model_description": archive.model_description(),
                    });
                    format!("{}\n", serde_json::to_string_pretty(&document)?)
                } else {
                    describe(&fmu, &archive.platforms(), archive.model_description())
                };
                // The unpacked folder removed before anything is printed: `inspect ... |
                // head` ends the program by SIGPIPE, destructors unrun.
                drop(archive);
                print!("{text}");
                Ok(())
            }
        }
    }
}

/// The human-readable report of `hangoff inspect`.
fn describe(path: &Path, platforms: &[String], md: &ModelDescription) -> String {
    let mut out = String::new();
    let cs = &md.co_simulation;
    let mut line = |label: &str, value: &str| {
        if !value.is_empty() {
            out.push_str(&format!("{label:<16}{value}\n"));
        }
    };
    line("file", &path.display().to_string());
    line("model", &md.model_name);
    line("description", md.description.as_deref().unwrap_or(""));
    line("FMI", &format!("{} co-simulation{}", md.fmi_version, if md.model_exchange { " (and model exchange)" } else { "" }));
    line("guid", &md.guid);
    line("identifier", &cs.model_identifier);
    line("generated by", md.generation_tool.as_deref().unwrap_or(""));
    line("generated at", md.generation_date_and_time.as_deref().unwrap_or(""));
    line("platforms", &if platforms.is_empty() { "none (no binaries)".to_string() } else { platforms.join(", ") });
    if let Some(de) = &md.default_experiment {
        let show = |v: Option<f64>, unit: &str| v.map(|v| format!("{v}{unit}")).unwrap_or_else(|| "-".to_string());
        line(
            "default run",
            &format!(
                "start {}, stop {}, step {}, tolerance {}",
                show(de.start_time, " s"),
                show(de.stop_time, " s"),
                show(de.step_size, " s"),
                show(de.tolerance, "")
            ),
        );
    }

    out.push_str("\ncapabilities\n");
    let flags = [
        ("canHandleVariableCommunicationStepSize", cs.can_handle_variable_communication_step_size),
        ("canInterpolateInputs", cs.can_interpolate_inputs),
        ("canGetAndSetFMUstate", cs.can_get_and_set_fmu_state),
        ("canSerializeFMUstate", cs.can_serialize_fmu_state),
        ("canBeInstantiatedOnlyOncePerProcess", cs.can_be_instantiated_only_once_per_process),
        ("needsExecutionTool", cs.needs_execution_tool),
        ("canRunAsynchronuously", cs.can_run_asynchronuously),
        ("providesDirectionalDerivative", cs.provides_directional_derivative),
    ];
    for (name, value) in flags {
        out.push_str(&format!("  {name:<40}{}\n", if value { "yes" } else { "no" }));
    }
    out.push_str(&format!("  {:<40}{}\n", "maxOutputDerivativeOrder", cs.max_output_derivative_order));

    if !md.unit_definitions.is_empty() {
        let units: Vec<&str> = md.unit_definitions.iter().map(|u| u.name.as_str()).collect();
        out.push_str(&format!("\nunits           {}\n", units.join(", ")));
    }

    out.push_str(&format!("\nvariables ({})\n", md.model_variables.len()));
    let header = ["name", "vr", "causality", "variability", "type", "start", "unit", "description"];
    let rows: Vec<[String; 8]> = md
        .model_variables
        .iter()
        .map(|v| {
            [
                v.name.clone(),
                v.value_reference.to_string(),
                v.causality.as_str().to_string(),
                v.variability.as_str().to_string(),
                match v.declared_type() {
                    Some(t) => format!("{} ({t})", v.type_name()),
                    None => v.type_name().to_string(),
                },
                v.start_text(),
                md.unit_of(v).unwrap_or("").to_string(),
                v.description.clone().unwrap_or_default(),
            ]
        })
        .collect();
    let mut widths = header.map(str::len);
    for row in &rows {
        for (width, cell) in widths.iter_mut().zip(row) {
            *width = (*width).max(cell.chars().count());
        }
    }
    let render = |cells: &[&str]| {
        let mut text = String::from(" ");
        for (i, cell) in cells.iter().enumerate() {
            if i + 1 == cells.len() {
                text.push_str(&format!(" {cell}"));
            } else {
                text.push_str(&format!(" {cell:<width$}", width = widths[i]));
            }
        }
        text.trim_end().to_string() + "\n"
    };
    out.push_str(&render(&header));
    for row in &rows {
        let cells: Vec<&str> = row.iter().map(String::as_str).collect();
        out.push_str(&render(&cells));
    }
    out
}
