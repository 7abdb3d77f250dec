//! Exact propagation of `M qdd + D qd + K q = f_g + B u` between communication points.
//!
//! Over one step of length h the nine inputs are linear in time,
//! `u(t0 + s) = u0 + s du` for s in [0, h], with value and slope given independently (what
//! an FMU receives through `fmi2SetRealInputDerivatives` of order 1). For such inputs the
//! linear ODE has an exact discrete solution (a first-order hold), so a step of any length
//! carries no truncation error; the per-h coefficients are cached.
//!
//! Two integrators:
//! - [`Integrator::Direct`]: state `x = [q; qd]`, `xdot = A x + G (f_g + B u)`,
//!   discretised once per h through the matrix exponential of the augmented system
//!   `[[A, G, 0], [0, 0, I], [0, 0, 0]]` (the 'foh' construction of scipy's
//!   `cont2discrete`). Any damping matrix.
//! - [`Integrator::Modal`]: mass-normalised undamped modes `q = Phi eta`; each mode obeys
//!   `eta'' + 2 zeta w eta' + w^2 eta = phi^T (f_g + B u(t))` and is advanced by its own
//!   exact 2x2 first-order hold. Only for classical damping (none, Rayleigh, modal, or a
//!   matrix diagonal in the modes).
//!
//! Hot-path layout (the FMU calls [`Propagator::step`] and [`Propagator::outputs`] every
//! communication point): gravity and the input matrix are compressed once to their column
//! space (typically 2-4 independent directions, since gravity acts like a heave
//! acceleration), output rows are projected once onto the propagator's coordinates, and
//! all per-step work is register-blocked matrix-vector products and per-mode updates on
//! preallocated buffers, with no allocation, compiled for AVX2 + FMA and picked at run time
//! when the CPU has them. Results are deterministic for a given build and CPU;
//! [`Propagator::snapshot`] and [`Propagator::restore`] continue bit for bit (see
//! [`Propagator::use_portable_kernels`] for CPU-independent results).
//!
//! Files: this one holds the [`Propagator`] itself; `inputs` the input compression,
//! `outputs` the projected output rows, `modal` and `direct` the two integrators' per-h
//! discretisations, `cache` the per-step-size cache they share.

use std::ops::Range;

use nalgebra::DVector;

use crate::kernel::{self, Isa};
use crate::modes::{classical_damping_ratios, modes, symmetric_part};
use crate::{DampingModel, LinearError, LinearModel, OutputRow, Shown, INPUT_NAMES};

mod cache;
mod direct;
mod inputs;
mod modal;
mod outputs;

use cache::Cache;
use direct::DirectCore;
use inputs::{InputMap, INPUT_SLOTS};
use modal::{m_disc, ModalCore};
use outputs::{min_of, OutputMap, SUBSET_CHUNK};
pub use modal::{oscillator_foh, OscillatorFoh};

/// Largest modal coupling (max off-diagonal of `Phi^T D Phi` relative to its max diagonal)
/// that the modal integrator accepts for a `DampingModel::Matrix`.
pub const CLASSICAL_TOLERANCE: f64 = 1e-12;

/// A column of the normalised forcing `[f_g B]` whose part outside the span of the columns
/// already chosen is below this (relative to its norm) is taken as a combination of them
/// when compressing the inputs (gravity is a heave acceleration, ship accelerations act on
/// phi alone, rope damping makes pitch velocity parallel to pitch).
pub const INPUT_RANK_TOLERANCE: f64 = 1e-13;

/// Distinct step sizes whose discretisation is kept (least recently used is evicted).
pub const CACHE_CAPACITY: usize = 8;

const SNAPSHOT_VERSION: f64 = 1.0;

/// Coefficients smaller than this are flushed to zero so that decayed modes never run
/// through subnormal arithmetic (which is some 100 times slower) in the hot loop.
const FLUSH_BELOW: f64 = 1e-290;

/// How the propagator advances the state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Integrator {
    /// Dense first-order hold of the 2 n_dof state through a matrix exponential.
    Direct,
    /// Per-mode exact solution in mass-normalised modal coordinates (classical damping).
    Modal,
}

impl Integrator {
    /// The FMU's `integrator = 0` choice: modal when the damping model is classical by
    /// construction (none, Rayleigh, modal), direct for a physical damping matrix.
    pub fn automatic(damping: &DampingModel) -> Integrator {
        match damping {
            DampingModel::Matrix(_) => Integrator::Direct,
            _ => Integrator::Modal,
        }
    }

    fn code(self) -> f64 {
        match self {
            Integrator::Direct => 0.0,
            Integrator::Modal => 1.0,
        }
    }
}

/// Exact propagator of one linear model; see the module documentation.
#[derive(Debug, Clone)]
pub struct Propagator {
    integrator: Integrator,
    isa: Isa,
    n: usize,
    inputs: InputMap,
    core: Core,
    out: OutputMap,
    /// Modal: `[eta; etad]`; direct: `[q; qd]`.
    state: Vec<f64>,
    /// Modal: modal forces at both ends of the step.
    scratch: Vec<f64>,
    /// The state before the last step (each step computes the next state here and swaps
    /// it in), for [`Propagator::undo_step`].
    previous: Vec<f64>,
    /// Whether `previous` is the state before the last step (set by a step, cleared by
    /// an undo and by setting or restoring the state).
    undoable: bool,
}

impl Propagator {
    /// Prepare a propagator for `model` that evaluates `output_rows` (any rows with the
    /// model's n_dof, e.g. `model.outputs` followed by `model.segments`). The state starts
    /// at q = 0, qd = 0; set it with [`Propagator::set_physical_state`].
    ///
    /// Errors: malformed model or rows ([`LinearError::Dimension`],
    /// [`LinearError::InvalidValue`]); M or K not positive definite; for
    /// [`Integrator::Modal`], [`LinearError::NonClassicalDamping`] when the damping matrix
    /// does not diagonalise in the undamped modes.
    pub fn new(
        model: &LinearModel,
        integrator: Integrator,
        output_rows: Vec<OutputRow>,
    ) -> Result<Self, LinearError> {
        model.check_dimensions()?;
        let n = model.n_dof();
        for row in &output_rows {
            row.check_dimensions(n)?;
        }
        let (inputs, basis) = InputMap::new(&model.gravity_force, &model.input_matrix);
        let (core, out) = match integrator {
            Integrator::Modal => {
                let md = modes(&model.mass, &model.stiffness)?;
                let zeta = classical_damping_ratios(&model.damping, &md, CLASSICAL_TOLERANCE)?;
                let phi = &md.shapes;
                let force = phi.transpose() * &basis;
                let out = OutputMap::new(&output_rows, n, |r| (r.q.tr_mul(phi), r.qd.tr_mul(phi)));
                let core = ModalCore {
                    omega: md.omega.as_slice().to_vec(),
                    zeta,
                    to_modal: phi.transpose() * symmetric_part(&model.mass),
                    shapes: md.shapes,
                    force: force.as_slice().to_vec(),
                    cache: Cache::default(),
                };
                (Core::Modal(core), out)
            }
            Integrator::Direct => {
                let core = DirectCore::new(model, &basis)?;
                let out = OutputMap::new(&output_rows, n, |r| (r.q.transpose(), r.qd.transpose()));
                (Core::Direct(core), out)
            }
        };
        Ok(Propagator {
            integrator,
            isa: Isa::detect(),
            n,
            inputs,
            core,
            out,
            state: vec![0.0; 2 * n],
            scratch: vec![0.0; 2 * n],
            previous: vec![0.0; 2 * n],
            undoable: false,
        })
    }

    /// Choose the portable build of the inner loops (separate multiply and add, the same
    /// results on every x86-64 CPU for a given binary) instead of the fastest one for this
    /// CPU (AVX2 with fused multiply-add where available, the default). The two differ in
    /// the last bits; switching mid-run is allowed.
    pub fn use_portable_kernels(&mut self, portable: bool) {
        self.isa = if portable {
            Isa::Baseline
        } else {
            Isa::detect()
        };
    }

    /// The integrator in use.
    pub fn integrator(&self) -> Integrator {
        self.integrator
    }

    /// Number of generalised coordinates.
    pub fn n_dof(&self) -> usize {
        self.n
    }

    /// Number of output rows [`Propagator::outputs`] evaluates.
    pub fn n_outputs(&self) -> usize {
        self.out.names.len()
    }

    /// Names of the output rows, in evaluation order.
    pub fn output_names(&self) -> &[String] {
        &self.out.names
    }

    /// Number of independent forcing directions left after compressing `[f_g B]`.
    pub fn input_rank(&self) -> usize {
        self.inputs.rank
    }

    /// Undamped natural frequencies [rad/s] and damping ratios used by the modal
    /// integrator; `None` for the direct one.
    pub fn modal_parameters(&self) -> Option<(&[f64], &[f64])> {
        match &self.core {
            Core::Modal(m) => Some((&m.omega, &m.zeta)),
            Core::Direct(_) => None,
        }
    }

    /// Set the state from physical coordinates q [rad] and qd [rad/s] (model.md order).
    pub fn set_physical_state(
        &mut self,
        q: &DVector<f64>,
        qd: &DVector<f64>,
    ) -> Result<(), LinearError> {
        let n = self.n;
        if q.len() != n || qd.len() != n {
            return Err(LinearError::Dimension(format!(
                "state has {} and {} entries, expected {n} each",
                q.len(),
                qd.len()
            )));
        }
        crate::finite("q", q.as_slice())?;
        crate::finite("qd", qd.as_slice())?;
        match &self.core {
            Core::Modal(m) => {
                self.state[..n].copy_from_slice((&m.to_modal * q).as_slice());
                self.state[n..].copy_from_slice((&m.to_modal * qd).as_slice());
            }
            Core::Direct(_) => {
                self.state[..n].copy_from_slice(q.as_slice());
                self.state[n..].copy_from_slice(qd.as_slice());
            }
        }
        self.undoable = false;
        Ok(())
    }

    /// The current state in physical coordinates (q [rad], qd [rad/s]).
    pub fn physical_state(&self) -> (DVector<f64>, DVector<f64>) {
        let n = self.n;
        let q = DVector::from_column_slice(&self.state[..n]);
        let qd = DVector::from_column_slice(&self.state[n..]);
        match &self.core {
            Core::Modal(m) => (&m.shapes * q, &m.shapes * qd),
            Core::Direct(_) => (q, qd),
        }
    }

    /// Compute and cache the discretisation for step size `h` [s] ahead of time, so that
    /// the first [`Propagator::step`] with it does no allocation or factorisation.
    pub fn prepare(&mut self, h: f64) -> Result<(), LinearError> {
        check_step(h)?;
        match &mut self.core {
            Core::Modal(m) => m
                .cache
                .get_or_insert(h, |h| m_disc(&m.omega, &m.zeta, h))
                .map(|_| ()),
            Core::Direct(d) => d.discretisation(h).map(|_| ()),
        }
    }

    /// Advance the state by `h` [s] (> 0, finite) for inputs `u(t0 + s) = u0 + s du`
    /// (values and slopes in [`INPUT_NAMES`] order and units; slopes per second). Exact for
    /// such inputs. A step size not seen before costs one discretisation (cached): some
    /// 50 us for the modal integrator, a few ms for the direct one at 45 DOFs.
    ///
    /// Errors: [`LinearError::InvalidValue`] for a bad `h` or a non-finite input (the
    /// state is then left unchanged); [`LinearError::Numerical`] if a discretisation is not
    /// finite.
    pub fn step(&mut self, u0: &[f64; 9], du: &[f64; 9], h: f64) -> Result<(), LinearError> {
        // A step that fails leaves the state as it was, and nothing to undo.
        self.undoable = false;
        check_step(h)?;
        // A NaN would otherwise stay in the state for good.
        // (Branch-free: it vectorises.)
        if !u0.iter().chain(du).fold(true, |ok, v| ok & v.is_finite()) {
            return Err(non_finite_input(u0, du));
        }
        let r = self.inputs.rank;
        let mut w0 = [0.0; INPUT_SLOTS];
        let mut w1 = [0.0; INPUT_SLOTS];
        self.inputs.apply(u0, du, &mut w0, &mut w1);
        match &mut self.core {
            Core::Modal(m) => {
                let ModalCore {
                    omega,
                    zeta,
                    force,
                    cache,
                    ..
                } = m;
                let c = cache.get_or_insert(h, |h| m_disc(omega, zeta, h))?;
                kernel::modal_step(
                    self.isa,
                    c,
                    force,
                    &w0[..r],
                    &w1[..r],
                    &self.state,
                    &mut self.previous,
                    &mut self.scratch,
                );
            }
            Core::Direct(d) => {
                let c = d.discretisation(h)?;
                let mut w = [0.0; 2 * INPUT_SLOTS];
                w[..r].copy_from_slice(&w0[..r]);
                w[r..2 * r].copy_from_slice(&w1[..r]);
                kernel::gemv(self.isa, &c.e, &self.state, &w[..2 * r], &mut self.previous);
            }
        }
        std::mem::swap(&mut self.state, &mut self.previous);
        self.undoable = true;
        Ok(())
    }

    /// Put the state back to where it was before the last [`Propagator::step`] (the FMU
    /// does after a step whose outputs overflow, so that its outputs stay those of the
    /// last successful communication point). Returns false, and changes nothing, when there
    /// is no step to undo: none since the state was set or restored, or it was undone.
    pub fn undo_step(&mut self) -> bool {
        if !self.undoable {
            return false;
        }
        std::mem::swap(&mut self.state, &mut self.previous);
        self.undoable = false;
        true
    }

    /// Evaluate every output row at the current state for the current inputs `u` (the
    /// inputs at the end of the last step), writing `out[i]` for row i.
    ///
    /// Panics if `out.len() != self.n_outputs()`.
    pub fn outputs(&self, u: &[f64; 9], out: &mut [f64]) {
        self.out.eval(self.isa, &self.state, u, out);
    }

    /// [`Propagator::outputs`], then the smallest of `out[rows]` (e.g. the segment rows for
    /// `min_tension`); `f64::INFINITY` for an empty range.
    ///
    /// Panics if `out.len() != self.n_outputs()` or `rows` is out of range.
    pub fn min_output(&self, u: &[f64; 9], out: &mut [f64], rows: Range<usize>) -> f64 {
        self.outputs(u, out);
        min_of(self.isa, &out[rows])
    }

    /// Rows `rows` only: `out[k]` is row `rows.start + k`, the same bits as
    /// [`Propagator::outputs`] gives for it, at the cost of the blocks of rows it needs.
    ///
    /// Panics if `out.len() != rows.len()` or `rows` is out of range.
    pub fn outputs_range(&self, u: &[f64; 9], rows: Range<usize>, out: &mut [f64]) {
        assert!(
            rows.start <= rows.end && rows.end <= self.n_outputs() && out.len() == rows.len(),
            "output rows {rows:?} of {} into a buffer of {}",
            self.n_outputs(),
            out.len()
        );
        let start = rows.start;
        self.out.eval_subset(
            self.isa,
            &self.state,
            u,
            rows.len(),
            |k| start + k,
            |k, y| out[k] = y,
        );
    }

    /// Any rows, in any order (repeats allowed): `out[k]` is row `rows[k]`, the same bits as
    /// [`Propagator::outputs`] gives for it.
    ///
    /// Panics if `out.len() != rows.len()` or a row is out of range.
    pub fn output_rows(&self, u: &[f64; 9], rows: &[usize], out: &mut [f64]) {
        assert_eq!(out.len(), rows.len(), "output buffer length");
        self.out.eval_subset(
            self.isa,
            &self.state,
            u,
            rows.len(),
            |k| rows[k],
            |k, y| out[k] = y,
        );
    }

    /// The smallest of rows `rows` (the value [`Propagator::min_output`] gives), evaluating
    /// only those rows; `f64::INFINITY` for an empty range.
    ///
    /// Panics if `rows` is out of range.
    pub fn min_output_range(&self, u: &[f64; 9], rows: Range<usize>) -> f64 {
        assert!(
            rows.start <= rows.end && rows.end <= self.n_outputs(),
            "output rows {rows:?} of {}",
            self.n_outputs()
        );
        let n = rows.len();
        let start = rows.start;
        let mut buf = [0.0; SUBSET_CHUNK];
        if n > SUBSET_CHUNK {
            let mut m = f64::INFINITY;
            let mut zero = false;
            let mut any = |_: usize, y: f64| {
                zero |= y == 0.0;
                m = m.min(y);
            };
            self.out
                .eval_subset(self.isa, &self.state, u, n, |k| start + k, &mut any);
            if !(zero && m == 0.0) {
                return m;
            }
            // Signed zeros: take them in row order, as the fold of min_output does.
            let mut one = [0.0];
            return rows
                .map(|r| {
                    self.outputs_range(u, r..r + 1, &mut one);
                    one[0]
                })
                .fold(f64::INFINITY, f64::min);
        }
        let vals = &mut buf[..n];
        self.out.eval_subset(
            self.isa,
            &self.state,
            u,
            n,
            |k| start + k,
            |k, y| vals[k] = y,
        );
        min_of(self.isa, vals)
    }

    /// True when every output row is certainly finite at the current state for inputs `u`
    /// (every state entry and input the rows use is below a bound derived from the rows'
    /// absolute sums); false when some may not be (evaluate them to know). A cheap check
    /// for a caller that must detect a non-finite output without evaluating every row.
    pub fn outputs_surely_finite(&self, u: &[f64; 9]) -> bool {
        self.out.surely_finite(self.isa, &self.state, u)
    }

    /// The complete dynamic state as numbers: a version tag, the integrator, the state
    /// length, then the state in the propagator's own coordinates. [`Propagator::restore`]
    /// on a propagator built from the same model, integrator and rows continues bit for bit.
    pub fn snapshot(&self) -> Vec<f64> {
        let mut s = Vec::with_capacity(3 + self.state.len());
        s.push(SNAPSHOT_VERSION);
        s.push(self.integrator.code());
        s.push(self.state.len() as f64);
        s.extend_from_slice(&self.state);
        s
    }

    /// Restore a state taken by [`Propagator::snapshot`].
    ///
    /// Errors: [`LinearError::Snapshot`] when the snapshot is from another version,
    /// integrator or model size, or holds non-finite numbers.
    pub fn restore(&mut self, snapshot: &[f64]) -> Result<(), LinearError> {
        let len = self.state.len();
        if snapshot.len() != 3 + len {
            return Err(LinearError::Snapshot(format!(
                "{} numbers, expected {} for {} DOFs",
                snapshot.len(),
                3 + len,
                self.n
            )));
        }
        if snapshot[0] != SNAPSHOT_VERSION {
            return Err(LinearError::Snapshot(format!(
                "version {}, expected {SNAPSHOT_VERSION}",
                Shown(snapshot[0])
            )));
        }
        if snapshot[1] != self.integrator.code() {
            return Err(LinearError::Snapshot(format!(
                "taken with integrator code {}, this propagator is {:?}",
                Shown(snapshot[1]), self.integrator
            )));
        }
        if snapshot[2] != len as f64 {
            return Err(LinearError::Snapshot(format!(
                "state length {}, expected {len}",
                Shown(snapshot[2])
            )));
        }
        if snapshot[3..].iter().any(|v| !v.is_finite()) {
            return Err(LinearError::Snapshot("non-finite state".into()));
        }
        self.state.copy_from_slice(&snapshot[3..]);
        self.undoable = false;
        Ok(())
    }
}

#[cold]
fn non_finite_input(u0: &[f64; 9], du: &[f64; 9]) -> LinearError {
    let (what, values) = if u0.iter().all(|v| v.is_finite()) {
        ("du", du)
    } else {
        ("u0", u0)
    };
    let k = values.iter().position(|v| !v.is_finite()).unwrap_or(0);
    LinearError::InvalidValue {
        name: format!("{what}[{k}] ({})", INPUT_NAMES[k]),
        value: values[k],
        reason: "inputs must be finite".into(),
    }
}

fn check_step(h: f64) -> Result<(), LinearError> {
    if h.is_finite() && h > 0.0 {
        Ok(())
    } else {
        Err(LinearError::InvalidValue {
            name: "h".into(),
            value: h,
            reason: "the step size must be finite and positive".into(),
        })
    }
}

#[derive(Debug, Clone)]
enum Core {
    Modal(ModalCore),
    Direct(DirectCore),
}

#[cfg(test)]
mod tests;
