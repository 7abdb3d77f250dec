//! A synthetic, stinger-like hang-off model built directly in numbers, for tests and
//! benchmarks that must not depend on the generator or a reeving file.
//!
//! Each of `cables` cables runs winch -> sheave 1 (top block, ship-fixed) -> sheave 2
//! (bottom block, stinger-fixed) -> sheave 3 (top) -> ... -> sheave m -> dead end (load
//! cell, ship-fixed). The elongation of every segment follows model.md: a segment that
//! joins the two blocks lengthens by `c (phi - theta)` (its lever c about the hinge; pitch
//! enters only through the relative rotation), and by `R alpha_b - R alpha_a` through the
//! sheaves at its ends. The stinger is one rigid body with its CoG at `(rx, rz)` from the
//! hinge; gravity gives `f_g = g m rx` and the pendulum stiffness `-g m rz`; ship
//! accelerations act through the hinge's motion. Every sheave reverses its rope (wrap angle pi);
//! the bearings have the default friction constants; no part displaces water (the water
//! level is 100 m below the hinge). With the default [`ChainSpec`] (4 cables
//! of 11 sheaves) it has Audacia's size: 45 DOFs, 48 segment rows, 4 load cells.
//!
//! Also here: [`hanging_mass`], the one-rope closed-form case of the switching models, and
//! [`JonswapSea`], a deterministic seaway for benchmarks.

use nalgebra::{DMatrix, DVector};

use crate::{DampingModel, LinearModel, OutputRow};

/// Gravitational acceleration [m/s2].
pub const G: f64 = 9.81;

/// Parameters of [`chain_model`]; all SI.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainSpec {
    /// Number of cables (each ends at its own load cell).
    pub cables: usize,
    /// Sheaves per cable, alternating top block (odd) and bottom block (even).
    pub sheaves_per_cable: usize,
    /// Stinger mass [kg].
    pub stinger_mass: f64,
    /// Stinger inertia about its own CoG [kg m2].
    pub stinger_inertia: f64,
    /// Stinger CoG relative to the hinge, (x forward, z up) [m].
    pub stinger_cog: (f64, f64),
    /// Hinge position relative to the ship's CoG [m].
    pub hinge: (f64, f64),
    /// Sheave spin inertia [kg m2].
    pub sheave_inertia: f64,
    /// Sheave radius [m].
    pub sheave_radius: f64,
    /// Axial stiffness of a block-to-block segment [N/m]; the winch and dead-end segments
    /// get 0.4 and 1.5 times this.
    pub segment_stiffness: f64,
    /// Lever of the block-to-block segments about the hinge [m] (varied by a few percent
    /// per cable and segment so that no two modes coincide).
    pub lever: f64,
    /// Rope damping c_j = beta * k_j [s]; 0 for an undamped model (`DampingModel::None`),
    /// otherwise `DampingModel::Matrix` with velocity inputs and qd output terms.
    pub rope_beta: f64,
}

impl Default for ChainSpec {
    /// Audacia-like numbers: stinger mode near 0.3 Hz, sheave modes up to some 10 Hz,
    /// sheave inertia about 1e-6 of the stinger's about the hinge, a static stinger
    /// deflection of a few degrees.
    fn default() -> Self {
        ChainSpec {
            cables: 4,
            sheaves_per_cable: 11,
            stinger_mass: 1.0e6,
            stinger_inertia: 2.0e8,
            stinger_cog: (45.0, -5.0),
            hinge: (-60.0, 10.0),
            sheave_inertia: 1500.0,
            sheave_radius: 0.9,
            segment_stiffness: 2.0e6,
            lever: 30.0,
            rope_beta: 0.0,
        }
    }
}

/// Build the synthetic model of `spec` (see the module documentation).
pub fn chain_model(spec: &ChainSpec) -> LinearModel {
    let m = spec.sheaves_per_cable;
    let n = 1 + spec.cables * m;
    let mut dof_names = vec!["phi".to_string()];
    for c in 0..spec.cables {
        for s in 0..m {
            dof_names.push(format!("alpha_{}", c * m + s + 1));
        }
    }
    let (rx, rz) = spec.stinger_cog;
    let (ax, az) = spec.hinge;
    let (sx, sz) = (spec.stinger_mass * rx, spec.stinger_mass * rz);

    let mut mass = DMatrix::zeros(n, n);
    mass[(0, 0)] = spec.stinger_inertia + spec.stinger_mass * (rx * rx + rz * rz);
    for i in 1..n {
        mass[(i, i)] = spec.sheave_inertia;
    }
    let mut stiffness = DMatrix::zeros(n, n);
    stiffness[(0, 0)] = -G * sz;
    let mut gravity_force = DVector::zeros(n);
    gravity_force[0] = G * sx;
    let mut input_matrix = DMatrix::zeros(n, 9);
    input_matrix[(0, 6)] = -sz;
    input_matrix[(0, 7)] = sx;
    input_matrix[(0, 8)] = -(sz * az + sx * ax);
    let mut damping = DMatrix::zeros(n, n);

    let r = spec.sheave_radius;
    let mut segments = Vec::new();
    let mut segment_stiffness = Vec::new();
    let mut sheave_contacts = Vec::new();
    let mut load_cells = Vec::new();
    for c in 0..spec.cables {
        let first = 1 + c * m;
        let mut blocks = 0usize;
        let mut load_cell = None;
        for j in 0..=m {
            // Segment j runs from element j (0 = winch) to element j + 1 (m + 1 = dead end).
            let mut g = DVector::<f64>::zeros(n);
            let mut h = DVector::<f64>::zeros(9);
            let mut k = spec.segment_stiffness;
            if j > 0 {
                g[first + j - 1] -= r;
            }
            if j < m {
                g[first + j] += r;
            }
            if j == 0 {
                k *= 0.4;
            } else if j == m {
                k *= 1.5;
            }
            // Between sheave j (1-based) and sheave j + 1 one end is on each block.
            if j > 0 && j < m {
                let lever = spec.lever * (1.0 + 0.013 * c as f64 + 0.007 * j as f64);
                g[0] += lever;
                h[2] -= lever;
                blocks += 1;
            }
            let beta = spec.rope_beta;
            stiffness += &g * g.transpose() * k;
            input_matrix.column_mut(2).axpy(-k * h[2], &g, 1.0);
            let mut row = OutputRow::zeros(format!("segment_{}_{}", c + 1, j + 1), n);
            row.q = &g * k;
            row.u = &h * k;
            if beta > 0.0 {
                damping += &g * g.transpose() * (beta * k);
                input_matrix.column_mut(5).axpy(-beta * k * h[2], &g, 1.0);
                row.qd = &g * (beta * k);
                row.u[5] = beta * k * h[2];
            }
            if j < m {
                // Sheave j + 1 of this cable, between segments j and j + 1: the rope runs
                // from one block to the other and back, so it reverses direction.
                sheave_contacts.push(crate::SheaveContact {
                    dof: first + j,
                    segments: [segments.len(), segments.len() + 1],
                    wrap_angle: std::f64::consts::PI,
                    radius: r,
                });
            }
            if j == m {
                let mut cell = row.clone();
                cell.name = format!("load_cell_{}", c + 1);
                load_cell = Some(cell);
            }
            segments.push(row);
            segment_stiffness.push(k);
        }
        if let Some(cell) = load_cell {
            load_cells.push((cell, blocks as f64));
        }
    }
    let mut total = OutputRow::zeros("total_force", n);
    for (cell, parts) in &load_cells {
        total.q += &cell.q * *parts;
        total.qd += &cell.qd * *parts;
        total.u += &cell.u * *parts;
    }
    let mut outputs: Vec<OutputRow> = load_cells.into_iter().map(|(c, _)| c).collect();
    outputs.push(total);

    LinearModel {
        dof_names,
        mass,
        stiffness,
        damping: if spec.rope_beta > 0.0 {
            DampingModel::Matrix(damping)
        } else {
            DampingModel::None
        },
        gravity_force,
        input_matrix,
        outputs,
        segments,
        segment_stiffness,
        sheave_contacts,
        friction_coefficient: crate::DEFAULT_FRICTION_COEFFICIENT,
        bore_diameter: crate::DEFAULT_BORE_DIAMETER,
        hinge: [spec.hinge.0, spec.hinge.1],
        buoyancy: Vec::new(),
        water_level: spec.hinge.1 - 100.0,
        water_density: crate::DEFAULT_WATER_DENSITY,
    }
}

/// The modal damping of the thesis's adjusted modal case (table 7.15): 12 % of critical on
/// mode 1, 1 % on modes 2-5, 11 % on modes 6 and up. Tests and benches use it as a
/// realistic classical damping.
pub fn thesis_table_7_15_damping() -> Vec<crate::ModalRange> {
    vec![
        crate::ModalRange { first: 1, last: Some(1), zeta: 0.12 },
        crate::ModalRange { first: 2, last: Some(5), zeta: 0.01 },
        crate::ModalRange { first: 6, last: None, zeta: 0.11 },
    ]
}

/// A ship motion for benchmarks and tests: heave and pitch at the CoG as sums of 120
/// harmonics between 0.04 and 0.4 Hz with a JONSWAP shape (peak enhancement 3.3), scaled
/// to the given standard deviations, pitch a quarter period behind heave, phases from the
/// golden ratio (deterministic). [`JonswapSea::at`] gives the nine inputs (model.md order)
/// with exact velocities and accelerations; no surge.
#[derive(Debug, Clone)]
pub struct JonswapSea {
    /// (omega [rad/s], amplitude per unit standard deviation, phase [rad]).
    components: Vec<(f64, f64, f64)>,
    heave_std: f64,
    pitch_std: f64,
}

impl JonswapSea {
    /// Peak period `tp` [s], heave standard deviation [m], pitch standard deviation [rad].
    pub fn new(tp: f64, heave_std: f64, pitch_std: f64) -> Self {
        let fp = 1.0 / tp;
        let shape = |f: f64| {
            let sigma = if f <= fp { 0.07 } else { 0.09 };
            let r = (-((f - fp).powi(2)) / (2.0 * sigma * sigma * fp * fp)).exp();
            f.powi(-5) * (-1.25 * (fp / f).powi(4)).exp() * 3.3f64.powf(r)
        };
        let n = 120;
        let df = (0.4 - 0.04) / n as f64;
        let mut components: Vec<(f64, f64, f64)> = (0..n)
            .map(|k| {
                let f = 0.04 + (k as f64 + 0.5) * df;
                (2.0 * std::f64::consts::PI * f, (2.0 * shape(f) * df).sqrt(), 2.0 * std::f64::consts::PI * ((k as f64 * 0.618_033_988_75) % 1.0))
            })
            .collect();
        let std: f64 = components.iter().map(|c| 0.5 * c.1 * c.1).sum::<f64>().sqrt();
        components.iter_mut().for_each(|c| c.1 /= std);
        JonswapSea { components, heave_std, pitch_std }
    }

    /// The nine inputs at time `t` [s].
    pub fn at(&self, t: f64) -> [f64; 9] {
        let mut u = [0.0; 9];
        for &(w, a, ph) in &self.components {
            let (s, c) = (w * t + ph).sin_cos();
            let (sp, cp) = (w * t + ph - 0.5 * std::f64::consts::PI).sin_cos();
            let (ah, ap) = (a * self.heave_std, a * self.pitch_std);
            u[1] += ah * s;
            u[4] += ah * w * c;
            u[7] -= ah * w * w * s;
            u[2] += ap * sp;
            u[5] += ap * w * cp;
            u[8] -= ap * w * w * sp;
        }
        u
    }
}

/// A mass `m` [kg] hanging from one rope of stiffness `k` [N/m] whose top moves with the
/// ship's heave: the closed-form test case of the switching models. DOF `y`, the mass's
/// height [m]; elongation `heave - y`; a dashpot of damping ratio `zeta` on y (the full
/// switching model refuses an undamped free DOF: a Jordan block). Output `load_cell_rope`
/// and segment `segment_rope_1` are the rope's tension [N]; no sheaves, dry.
pub fn hanging_mass(m: f64, k: f64, zeta: f64) -> LinearModel {
    const HEAVE: usize = 1;
    let mut row = OutputRow::zeros("segment_rope_1", 1);
    row.q[0] = -k;
    row.u[HEAVE] = k;
    let mut cell = row.clone();
    cell.name = "load_cell_rope".into();
    let mut b = DMatrix::zeros(1, 9);
    b[(0, HEAVE)] = k;
    LinearModel {
        dof_names: vec!["y".into()],
        mass: DMatrix::from_element(1, 1, m),
        stiffness: DMatrix::from_element(1, 1, k),
        damping: DampingModel::Matrix(DMatrix::from_element(1, 1, 2.0 * zeta * (k * m).sqrt())),
        gravity_force: DVector::from_element(1, -m * G),
        input_matrix: b,
        outputs: vec![cell],
        segments: vec![row],
        ..bare(vec![k])
    }
}

/// A model with no DOFs, no outputs and no sheaves, out of the water (level -100 m), no
/// bearing friction, and these segment stiffnesses [N/m]: the rest of a model built by hand
/// with struct update syntax (`LinearModel { mass, ..., ..bare(k) }`).
pub fn bare(segment_stiffness: Vec<f64>) -> LinearModel {
    LinearModel {
        dof_names: vec![],
        mass: DMatrix::zeros(0, 0),
        stiffness: DMatrix::zeros(0, 0),
        damping: DampingModel::None,
        gravity_force: DVector::zeros(0),
        input_matrix: DMatrix::zeros(0, 9),
        outputs: vec![],
        segments: vec![],
        segment_stiffness,
        sheave_contacts: vec![],
        friction_coefficient: 0.0,
        bore_diameter: 0.0,
        hinge: [0.0, 0.0],
        buoyancy: vec![],
        water_level: -100.0,
        water_density: crate::DEFAULT_WATER_DENSITY,
    }
}
