//! Drive an FMU of the model.md contract with sampled model inputs through the harness's
//! co-simulation master ([`crate::master::simulate`]): the nine inputs joined linearly
//! between samples (value and slope per step, `fmi2SetRealInputDerivatives`), one
//! communication step per sample interval, outputs read at every sample.
//!
//! Used by the FMU method of [`super::montecarlo`], the FMU check of `hangoff
//! force-spectrum` and the FL prediction of `hangoff run`. [`vessel_fmu`] opens the FMU a
//! user gives, after [`check_parameters`] has made sure it was built for the parameter set
//! the other estimates use, or builds one.

use std::path::Path;

use anyhow::Context as _;
use hangoff_generator::DampingKind;
use hangoff_linear::{LinearModel, INPUT_NAMES};

use super::{AnalysisError, ModelSetup, OutputSel, Result};
use crate::fmi::model_description::VariableKind;
use crate::fmi::Fmu;
use crate::master::{simulate, InputTable, SimulationOptions};
use crate::package::{build_fmu, PackageOptions};

/// The FMU output of a selection: a contract output, `phi` or `min_tension` (the FMU has
/// no sheave rotations).
pub fn fmu_output(model: &LinearModel, sel: OutputSel) -> Result<String> {
    match sel {
        OutputSel::Dof(_) => Err(AnalysisError::Invalid(format!("the FMU has no output {}; use a load cell, total_force, phi or min_tension", sel.name(model)))),
        s => Ok(s.name(model)),
    }
}

/// Run `fmu` from static equilibrium at `t0` [s] over `inputs` (model.md order and units)
/// sampled every `dt` [s]; returns each of `outputs` at every sample (`[output][sample]`).
pub fn drive(fmu: &Fmu, t0: f64, dt: f64, inputs: &[[f64; 9]], outputs: &[String]) -> Result<Vec<Vec<f64>>> {
    super::positive("dt", dt)?;
    if inputs.len() < 2 {
        return Err(AnalysisError::Invalid(format!("{} input samples: the FMU needs at least 2", inputs.len())));
    }
    let time: Vec<f64> = (0..inputs.len()).map(|i| t0 + i as f64 * dt).collect();
    let cols: Vec<(&str, Vec<f64>)> = INPUT_NAMES.iter().enumerate().map(|(k, n)| (*n, inputs.iter().map(|u| u[k]).collect())).collect();
    let table = InputTable::from_columns(time, cols)?;
    let options = SimulationOptions { step: Some(dt), outputs: Some(outputs.to_vec()), ..SimulationOptions::default() };
    let result = simulate(fmu, &table, &options)?;
    if result.len() != inputs.len() {
        return Err(AnalysisError::Invalid(format!("the FMU returned {} samples for {} inputs", result.len(), inputs.len())));
    }
    Ok(outputs.iter().map(|n| result.column(n).expect("recorded").to_vec()).collect())
}

/// Check that `fmu` was built for `setup`: every parameter of the reeving file is an FMU
/// parameter whose start value equals the set's value (to 1e-12 relative), the FMU's
/// `damping_model` is the set's, and its GUID is the one the generator gives this file's
/// bytes and set and this version's FMU code ([`hangoff_generator::codegen::guid`]): the
/// parameters alone do not show a moved point, another reeving or an older FMU. Errors name the parameter and both values, or say that
/// the FMU was built from another version of the file.
pub fn check_parameters(fmu: &Fmu, setup: &ModelSetup, fmu_name: &str) -> Result<()> {
    let md = fmu.model_description();
    let expected_guid = hangoff_generator::codegen::guid(&setup.reeving.model.sha256, setup.set.as_deref());
    let same_file = md.guid == expected_guid;
    for (p, &v) in setup.reeving.model.parameters.iter().zip(&setup.values) {
        let start = match md.variable(&p.name).map(|s| &s.kind) {
            Some(VariableKind::Real { start, .. }) => *start,
            _ => None,
        };
        match start {
            Some(s) if (s - v).abs() <= 1e-12 * v.abs().max(s.abs()) => {}
            Some(s) => return Err(AnalysisError::Invalid(format!("{fmu_name}: parameter {} is {s} in the FMU but {v} in {}; build the FMU for this set", p.name, setup.label()))),
            None if same_file => {
                return Err(AnalysisError::Invalid(format!("{fmu_name}: no Real parameter {}: it was built from {} by another version of hangoff; rebuild it (hangoff build-fmu)", p.name, setup.file())))
            }
            None => return Err(AnalysisError::Invalid(format!("{fmu_name}: no Real parameter {} of {}; is it the FMU of this reeving file?", p.name, setup.file()))),
        }
    }
    let want = match setup.damping {
        DampingKind::None => Some(0),
        DampingKind::Viscous => Some(1),
        DampingKind::Modal => Some(2),
        _ => None,
    };
    let have = match md.variable("damping_model").map(|s| &s.kind) {
        Some(VariableKind::Integer { start, .. }) | Some(VariableKind::Enumeration { start, .. }) => *start,
        _ => None,
    };
    if let (Some(w), Some(h)) = (want, have) {
        if i64::from(h) != w {
            return Err(AnalysisError::Invalid(format!("{fmu_name}: damping_model {h} in the FMU, but {} uses {} damping ({w})", setup.label(), setup.damping.name())));
        }
    }
    if !same_file {
        // The GUID holds the set's name too: an FMU of this very file for another set (or
        // for the file's own values) whose numbers agree is still not this set's.
        let model = &setup.reeving.model;
        let built_for = std::iter::once(None).chain(model.sets.iter().map(|s| Some(s.name.as_str()))).find(|s| md.guid == hangoff_generator::codegen::guid(&model.sha256, *s));
        if let Some(other) = built_for {
            let name = |s: Option<&str>| s.map_or("the file's own values (no --set)".to_string(), |n| format!("set {n}"));
            return Err(AnalysisError::Invalid(format!(
                "{fmu_name}: built from {} for {}, not for {} (its GUID says so, although its parameters agree); use the FMU of {} or rebuild it (hangoff build-fmu{})",
                setup.file(),
                name(other),
                name(setup.set.as_deref()),
                name(setup.set.as_deref()),
                setup.set.as_deref().map_or(String::new(), |n| format!(" --set {n}"))
            )));
        }
        return Err(AnalysisError::Invalid(format!(
            "{fmu_name}: built from another reeving file, another version of {}, or by another version of hangoff (its GUID is {}; this file's bytes and set and this hangoff's FMU code give {expected_guid}): its points, parts, reeving or code may differ although its parameters agree; rebuild it (hangoff build-fmu)",
            setup.file(),
            md.guid
        )));
    }
    Ok(())
}

/// The FMU at `given`, checked against `setup` ([`check_parameters`]), or one built for the
/// reeving file and set in a temporary folder (kept alive by the returned guard).
pub fn vessel_fmu(setup: &ModelSetup, reeving: &Path, set: Option<&str>, given: Option<&Path>) -> anyhow::Result<(Fmu, Option<crate::interrupt::TempDir>)> {
    match given {
        Some(p) => {
            let fmu = Fmu::open(p)?;
            check_parameters(&fmu, setup, &p.display().to_string())?;
            Ok((fmu, None))
        }
        None => {
            let dir = crate::interrupt::TempDir::new().context("creating a temporary folder for the FMU")?;
            let options = PackageOptions { reeving: reeving.to_path_buf(), set: set.map(str::to_string), output: dir.path().join("model.fmu"), workspace: None, verbose: false };
            let packaged = build_fmu(&options).context("building the FMU")?;
            Ok((Fmu::open(&packaged.path)?, Some(dir)))
        }
    }
}
