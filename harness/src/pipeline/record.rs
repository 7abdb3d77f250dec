//! The preprocessed motion record: the nine model inputs on a uniform time grid plus the
//! measured cable forces, as `hangoff preprocess` writes it and `hangoff run` reads it.
//!
//! CSV layout: `time,surge,heave,pitch,surge_vel,heave_vel,pitch_vel,surge_acc,heave_acc,
//! pitch_acc[,measured_<name>...]`, time in seconds from the record's start, SI units
//! (model.md), measured forces in N under their channel names (`measured_load_cell_1`, ...).

use std::path::Path;

use anyhow::{bail, Context, Result};
use hangoff_linear::INPUT_NAMES;

use crate::master::TimeTable;
use crate::signal::resample::{uniform_step, OffGrid};
use crate::signal::Trace;

/// Prefix of the measured columns.
pub const MEASURED: &str = "measured_";

/// Uniformly sampled model inputs and measured forces.
#[derive(Debug, Clone)]
pub struct MotionRecord {
    /// Start time [s] and sample interval [s].
    pub t0: f64,
    pub dt: f64,
    /// The nine inputs in model.md order (INPUT_NAMES), one value per sample.
    pub inputs: Vec<Vec<f64>>,
    /// Measured forces [N] by name (without the `measured_` prefix).
    pub measured: Vec<(String, Vec<f64>)>,
}

impl MotionRecord {
    pub fn len(&self) -> usize {
        self.inputs.first().map_or(0, Vec::len)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn times(&self) -> Vec<f64> {
        (0..self.len()).map(|i| self.t0 + i as f64 * self.dt).collect()
    }

    /// Displacements no ship's record holds (a pitch beyond
    /// [`crate::logger::PLAUSIBLE_PITCH_DEG`], a surge or heave beyond
    /// [`crate::logger::PLAUSIBLE_MOTION_M`]), as the logger reader notes them: a column
    /// written in degrees or millimetres. `None` when every column is plausible.
    pub fn implausible_motions(&self) -> Option<String> {
        let parts: Vec<String> = ["surge", "heave", "pitch"]
            .iter()
            .enumerate()
            .filter_map(|(k, name)| {
                let largest = self.inputs[k].iter().fold(0.0f64, |m, v| m.max(v.abs()));
                crate::logger::implausible_displacement(k == 2, &format!("column {name}"), largest)
            })
            .collect();
        (!parts.is_empty()).then(|| parts.join("; "))
    }

    /// The inputs at sample `i`, model.md order.
    pub fn input_row(&self, i: usize) -> [f64; 9] {
        std::array::from_fn(|c| self.inputs[c][i])
    }

    pub fn input_rows(&self) -> Vec<[f64; 9]> {
        (0..self.len()).map(|i| self.input_row(i)).collect()
    }

    /// Every `factor`-th sample (the inverse of upsampling by `factor`).
    pub fn decimate(&self, factor: usize) -> MotionRecord {
        let pick = |v: &Vec<f64>| v.iter().step_by(factor.max(1)).copied().collect::<Vec<f64>>();
        MotionRecord {
            t0: self.t0,
            dt: self.dt * factor.max(1) as f64,
            inputs: self.inputs.iter().map(pick).collect(),
            measured: self.measured.iter().map(|(n, v)| (n.clone(), pick(v))).collect(),
        }
    }

    /// The nine inputs only, as the master's input table.
    pub fn input_table(&self) -> Result<TimeTable> {
        let cols: Vec<(&str, Vec<f64>)> = INPUT_NAMES.iter().copied().zip(self.inputs.iter().cloned()).collect();
        Ok(TimeTable::from_columns(self.times(), cols)?)
    }

    pub fn measured(&self, name: &str) -> Option<&[f64]> {
        self.measured.iter().find(|(n, _)| n == name).map(|(_, v)| v.as_slice())
    }

    /// A measured series as a trace.
    pub fn measured_trace(&self, name: &str) -> Option<Trace> {
        self.measured(name).map(|v| Trace::new(self.t0, self.dt, v.to_vec()))
    }

    pub fn write_csv(&self, path: &Path) -> Result<()> {
        let mut cols: Vec<(String, Vec<f64>)> =
            INPUT_NAMES.iter().map(|n| n.to_string()).zip(self.inputs.iter().cloned()).collect();
        cols.extend(self.measured.iter().map(|(n, v)| (format!("{MEASURED}{n}"), v.clone())));
        TimeTable::from_columns(self.times(), cols)?.write_csv(path)?;
        Ok(())
    }

    /// Read a record written by [`MotionRecord::write_csv`]: the nine inputs are required,
    /// measured columns optional, time uniform.
    pub fn read_csv(path: &Path) -> Result<Self> {
        let table = TimeTable::read_csv(path)?;
        let time = table.time();
        if time.len() < 2 {
            bail!("{}: a motion record needs at least two rows", path.display());
        }
        if let Some(why) = crate::analyses::timedomain::too_coarse_for_motions(&table) {
            bail!("{}: {why}", path.display());
        }
        // A missing row is named where it is missing; times written rounded pass
        // (`signal::resample::uniform_step`).
        let uniform = "a motion record is on a uniform time grid; `hangoff preprocess` writes one from a logger export";
        let dt = match uniform_step(time) {
            Ok(dt) => dt,
            Err(OffGrid::Step { sample, step, usual }) => bail!(
                "{}: {}: time step {step} s differs from the record's, {usual} s (a row missing or repeated? {uniform})",
                path.display(),
                table.row_name(sample)
            ),
            Err(OffGrid::Drift { sample, dt }) => bail!(
                "{}: {}: time {} s lies off the record's uniform grid ({} s + i x {dt} s) by more than 1 % of the step ({uniform})",
                path.display(),
                table.row_name(sample),
                time[sample],
                time[0]
            ),
        };
        let mut inputs = Vec::with_capacity(9);
        for (name, unit) in INPUT_NAMES.iter().zip(hangoff_linear::INPUT_UNITS) {
            let col = table
                .column_in(name, unit)?
                .with_context(|| format!("{}: no column '{name}' (a motion record has all nine inputs of model.md)", path.display()))?;
            inputs.push(col.to_vec());
        }
        let mut measured = Vec::new();
        for name in table.names() {
            if let Some(n) = name.strip_prefix(MEASURED) {
                // Measured channels are forces (load cells, the total) in N.
                measured.push((n.to_string(), table.column_in(name, "N")?.expect("listed").to_vec()));
            } else if !INPUT_NAMES.contains(&name.as_str()) {
                bail!("{}: unknown column '{name}' (expected the nine inputs and measured_<name> columns)", path.display());
            }
        }
        Ok(MotionRecord { t0: time[0], dt, inputs, measured })
    }
}
