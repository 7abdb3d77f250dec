//! The switching model behind the FMU (parameters `slack`, `friction`, `sheave_inertia`,
//! `friction_chord`):
//! its options, how the contract outputs follow from its segment tensions, and a step
//! that puts the instance back where it was when it fails.

use hangoff_linear::hybrid::{FrictionMode, HybridOptions, Tolerance};
use hangoff_linear::switching::{SheaveModel, SwitchingPropagator};
use hangoff_linear::{LinearModel, OutputRow};
use nalgebra::{DMatrix, DVector};

use super::{linear_error, HangoffModel, VesselSpec, N_INPUTS};
use crate::fmi2::ModelError;

/// The switching-model options (parameters `slack`, `friction`, `event_tolerance` [s],
/// `peak_tolerance` [N], `sheave_inertia`, `friction_chord`); `slack` and `friction` off is
/// the linear model.
#[derive(Debug, Clone, Copy)]
pub(super) struct Switching {
    pub(super) slack: bool,
    pub(super) friction: bool,
    pub(super) event_tolerance: f64,
    pub(super) peak_tolerance: f64,
    /// The full switching model (every sheave's inertia) instead of quasi-static sheaves.
    pub(super) sheave_inertia: bool,
    /// The chord friction mode (`FrictionMode::Chord`) instead of the exact one.
    pub(super) friction_chord: bool,
}

impl Switching {
    pub(super) const DEFAULT: Switching = Switching { slack: false, friction: false, event_tolerance: 1e-6, peak_tolerance: 100.0, sheave_inertia: false, friction_chord: false };

    pub(super) fn sheave_model(&self) -> SheaveModel {
        if self.sheave_inertia {
            SheaveModel::Full
        } else {
            SheaveModel::QuasiStatic
        }
    }

    pub(super) fn on(&self) -> bool {
        self.slack || self.friction
    }

    pub(super) fn same(&self, o: &Switching) -> bool {
        self.slack == o.slack
            && self.friction == o.friction
            && self.sheave_inertia == o.sheave_inertia
            && self.friction_chord == o.friction_chord
            && self.event_tolerance.to_bits() == o.event_tolerance.to_bits()
            && self.peak_tolerance.to_bits() == o.peak_tolerance.to_bits()
    }

    pub(super) fn options(&self) -> HybridOptions {
        HybridOptions {
            slack: self.slack,
            friction: self.friction,
            time_tolerance: self.event_tolerance,
            peak_tolerance: self.peak_tolerance,
            friction_mode: if self.friction_chord { FrictionMode::Chord } else { FrictionMode::Exact },
            ..HybridOptions::default()
        }
    }

    /// The same checks as at fmi2SetReal (for a restored state), with the two tolerances
    /// named in the order the library and the command line name them
    /// ([`hangoff_linear::hybrid::check_tolerances`]).
    pub(super) fn check(&self) -> Result<(), String> {
        let (e, p) = (self.event_tolerance, self.peak_tolerance);
        hangoff_linear::hybrid::check_tolerances(e, p).map_err(|(which, why)| match which {
            Tolerance::Time => format!("event_tolerance = {}: {why}", hangoff_linear::Shown(e)),
            Tolerance::Peak => format!("peak_tolerance = {p}: {why}"),
        })
    }
}

/// The switching model (slack or friction on) and how the contract rows follow from its
/// segment tensions.
pub(super) struct Hybrid {
    pub(super) propagator: SwitchingPropagator,
    /// Per contract row (load cells, total_force): `sum coef * T_seg` over the effective
    /// segment tensions (a load cell is its dead-end segment, total_force the parts sum).
    pub(super) rows: Vec<Vec<(usize, f64)>>,
    /// The largest segment tension over the last step (-inf before the first): the
    /// `peak_tension` output is the larger of it and the tensions at the communication
    /// point ([`Hybrid::values`]), so a peak found to `peak_tolerance` is never below them.
    pub(super) peak: f64,
}


impl<S: VesselSpec> HangoffModel<S> {
    /// [`CoSimModel::do_step`] with the switching model: on failure (a defective state
    /// matrix, chattering, ...) the state is put back as it was before the step, so the
    /// instance stays at its communication point. A step too long to walk is a discard
    /// (the instance is intact, and a master may restore a saved state and retry with
    /// shorter steps); any other failure, which shorter steps would not cure, an error.
    pub(super) fn hybrid_step(&mut self, slopes: [f64; N_INPUTS], h: f64) -> Result<(), ModelError> {
        let n = self.numerics.as_mut().ok_or_else(|| ModelError::error("the model is not initialised"))?;
        let hy = n.hybrid.as_mut().expect("switching numerics");
        let before = hy.propagator.state();
        if let Err(e) = hy.propagator.step(&self.u, &slopes, h) {
            hy.propagator.restore_state(&before, &self.u).expect("a state of this propagator restores");
            let retry = matches!(e, hangoff_linear::LinearError::StepTooLong(_));
            let message = format!(
                "the switching model (slack = {}, friction = {}) failed in the step of {} s from the inputs {:?}: {}",
                self.switching.slack,
                self.switching.friction,
                hangoff_linear::Shown(h),
                self.u,
                linear_error(e)
            );
            return Err(if retry { ModelError::discard(message) } else { ModelError::error(message) });
        }
        let peak_before = std::mem::replace(&mut hy.peak, hy.propagator.last_peak_tension().0);
        let inputs_before = self.advance_inputs(slopes, h);
        self.invalidate();
        self.compute_all_values();
        if let Some(k) = self.values.iter().position(|v| !v.is_finite()) {
            let e = self.non_finite_output(k, &slopes, super::STEP_REMEDY);
            let hy = self.numerics.as_mut().and_then(|n| n.hybrid.as_mut()).expect("stepped above");
            hy.propagator.restore_state(&before, &inputs_before.0).expect("a state of this propagator restores");
            hy.peak = peak_before;
            self.put_back_inputs(inputs_before);
            return Err(e);
        }
        self.outputs_finite = true;
        Ok(())
    }
}

impl Hybrid {
    /// Write the outputs by propagator row (contract rows, phi), then min_tension and
    /// peak_tension into `values`; returns the number of slack segments.
    pub(super) fn values(&self, u: &[f64; N_INPUTS], values: &mut [f64]) -> i32 {
        let t = self.propagator.tensions(u);
        let n_rows = self.rows.len();
        for (v, row) in values.iter_mut().zip(&self.rows) {
            *v = row.iter().map(|&(seg, c)| c * t[seg]).sum();
        }
        values[n_rows] = self.propagator.phi();
        values[n_rows + 1] = t.iter().copied().fold(f64::INFINITY, f64::min);
        values[n_rows + 2] = t.iter().copied().fold(self.peak, f64::max);
        self.propagator.slack_segments().iter().filter(|&&s| s).count() as i32
    }
}

/// Whether two rows have the same coefficients (to rounding of their assembly).
fn same_row(a: &OutputRow, b: &OutputRow) -> bool {
    let scale = a.q.amax().max(a.qd.amax()).max(a.u.amax()).max(f64::MIN_POSITIVE);
    let tol = 1e-12 * scale;
    let close = |x: &DVector<f64>, y: &DVector<f64>| x.len() == y.len() && x.iter().zip(y.iter()).all(|(p, q)| (p - q).abs() <= tol);
    close(&a.q, &b.q) && close(&a.qd, &b.qd) && close(&a.u, &b.u)
}

fn row_vector(r: &OutputRow) -> DVector<f64> {
    DVector::from_iterator(r.q.len() * 2 + r.u.len(), r.q.iter().chain(r.qd.iter()).chain(r.u.iter()).copied())
}

/// The switching model of `model` and the map of each contract row onto the segments: a
/// load-cell row is the tension row of its dead-end segment; any other row (total_force)
/// must be a whole-number combination of the load-cell rows (the parts of each cable).
pub(super) fn build_hybrid(model: &LinearModel, output_names: &[&str], switching: &Switching) -> Result<Hybrid, String> {
    let what = "the switching model (slack/friction)";
    let propagator = SwitchingPropagator::new(model, switching.options(), switching.sheave_model())
        .map_err(|e| format!("cannot build {what}: {}", linear_error(e)))?;
    let mut rows: Vec<Option<Vec<(usize, f64)>>> = vec![None; model.outputs.len()];
    let mut cells = Vec::new();
    for (j, row) in model.outputs.iter().enumerate() {
        if let Some(s) = model.segments.iter().position(|seg| same_row(row, seg)) {
            rows[j] = Some(vec![(s, 1.0)]);
            cells.push((j, s));
        }
    }
    for (j, slot) in rows.iter_mut().enumerate() {
        if slot.is_some() {
            continue;
        }
        let name = output_names.get(j).copied().unwrap_or("?");
        let target = row_vector(&model.outputs[j]);
        let fail = || format!("cannot build {what}: output {name} is neither a rope segment's tension nor a sum of load-cell tensions");
        if cells.is_empty() {
            return Err(fail());
        }
        let a = DMatrix::from_columns(&cells.iter().map(|&(c, _)| row_vector(&model.outputs[c])).collect::<Vec<_>>());
        let x = a.clone().svd(true, true).solve(&target, 1e-14).map_err(|_| fail())?;
        let parts: Vec<f64> = x.iter().map(|v| v.round()).collect();
        let back = &a * DVector::from_column_slice(&parts);
        if (&back - &target).amax() > 1e-9 * target.amax().max(f64::MIN_POSITIVE) {
            return Err(fail());
        }
        *slot = Some(cells.iter().zip(&parts).filter(|(_, &p)| p != 0.0).map(|(&(_, s), &p)| (s, p)).collect());
    }
    Ok(Hybrid { propagator, rows: rows.into_iter().map(|r| r.expect("every row mapped")).collect(), peak: f64::NAN })
}

