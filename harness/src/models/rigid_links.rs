//! The rigid-links (RL) model of thesis 6.1: the ship, the stinger and the hang-off tackle
//! are one rigid body (no rope flexibility), so the stinger moves with the ship
//! (phi = theta, every sheave at rest) and the cable forces follow from the moment balance
//! of the stinger about its hinge under gravity and the inertia of its parts. The full
//! derivation is in `docs/rigid-links.md`; in short, with r = (rx, rz) the arm from the
//! hinge A to each mass's CoG in the reference configuration (ship frame, m), and the nine
//! inputs of model.md (surge x, heave z, pitch theta bow down, and their derivatives):
//!
//! ```text
//!   M_req = (I_A + P) theta'' + S_z x'' - S_x z'' - g (S_x + S_z theta)        [N m, about +y]
//!   S_x = sum m rx,  S_z = sum m rz,  I_A = sum (m |r|^2 + I_cg),  P = sum m (rz A_z + rx A_x)
//! ```
//!
//! is the moment the tackle must exert on the stinger about +y at the hinge. A
//! block-to-block rope part j (one end ship-fixed, one stinger-fixed) with unit direction
//! e_j from its stinger end to its ship end and arm r_j from A to its stinger end exerts
//! `T_j lambda_j` with `lambda_j = rz_j e_xj - rx_j e_zj` [m]; a cable's tension is uniform
//! along it (frictionless sheaves at rest), so cable c with n_c parts exerts `T_c Lambda_c`,
//! `Lambda_c = sum_j lambda_j`. A rigid tackle of several cables is statically
//! indeterminate; the split used here gives each cable the share of the moment of its
//! number of parts, `M_c = M_req n_c / N`, so `T_c = M_c / Lambda_c`. The total force as the
//! logger reports it is `sum over load-cell cables of n_c T_c` (thesis eq. 7.68), the same
//! definition as the FL model's `total_force` output. When every part has the same lever
//! (Audacia: all 40 parts run from C to B) the total `M_req / lambda` does not depend on the
//! split at all, and it is the FL model's limit for infinitely stiff ropes.
//!
//! Masses: every stinger part (mass, CoG, inertia about its CoG) and every stinger-carried
//! sheave with a mass (a point mass at its axle), evaluated for one parameter set.

use std::path::PathBuf;

use hangoff_generator::model::{Carrier, Element, Model};
use hangoff_generator::{ParameterSet, Reeving};
use serde::Serialize;

/// A mass carried by the stinger.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RigidMass {
    pub name: String,
    /// Mass [kg].
    pub mass: f64,
    /// CoG [m], ship frame, reference configuration.
    pub cog: [f64; 2],
    /// Rotational inertia about the CoG [kg m^2].
    pub inertia: f64,
}

/// A cable of the rigid tackle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RigidCable {
    pub name: String,
    /// Block-to-block parts n_c.
    pub parts: usize,
    /// Sum of the parts' levers Lambda_c [m] (moment about +y at the hinge per newton of
    /// cable tension).
    pub lever: f64,
    /// Whether the cable's tension is logged by a load cell (and so counts in the total).
    pub load_cell: bool,
}

/// Displacement, velocity and acceleration of a ship-fixed point (thesis eq. 6.1, 6.3 for
/// the planar case): `x_P = x + P_z theta`, `z_P = z - P_x theta`, and their derivatives.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PointMotion {
    /// Displacement [m] along ship x (forward) and z (up).
    pub x: f64,
    pub z: f64,
    /// Velocity [m/s].
    pub vx: f64,
    pub vz: f64,
    /// Acceleration [m/s2].
    pub ax: f64,
    pub az: f64,
}

impl PointMotion {
    /// The component along a unit direction `e` = (ex, ez): (displacement, velocity,
    /// acceleration).
    pub fn along(&self, e: [f64; 2]) -> (f64, f64, f64) {
        (self.x * e[0] + self.z * e[1], self.vx * e[0] + self.vz * e[1], self.ax * e[0] + self.az * e[1])
    }
}

/// The RL prediction for one input sample.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RigidLinksOutput {
    /// Moment the tackle exerts on the stinger about +y at the hinge [N m].
    pub moment: f64,
    /// Tension of each cable [N], [`RigidLinks::cables`] order.
    pub tensions: Vec<f64>,
    /// Total hang-off force as the logger reports it [N]: sum over load-cell cables of
    /// parts x tension.
    pub total_force: f64,
}

/// The rigid-links model of one reeving file and parameter set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RigidLinks {
    /// Reeving file it was built from.
    pub source: PathBuf,
    /// Gravitational acceleration g [m/s2] (the file's parameter `g`).
    pub g: f64,
    /// Hinge A [m], ship-fixed.
    pub hinge: [f64; 2],
    pub masses: Vec<RigidMass>,
    pub cables: Vec<RigidCable>,
    /// Stinger connection point [m]: the mean of the stinger-fixed ends of the
    /// block-to-block parts (point B of the thesis).
    pub connection_point: [f64; 2],
    /// Mean unit direction of the block-to-block parts, from stinger to ship end.
    pub cable_direction: [f64; 2],
    /// S_x = sum m rx [kg m].
    pub first_moment_x: f64,
    /// S_z = sum m rz [kg m].
    pub first_moment_z: f64,
    /// I_A = sum (m |r|^2 + I_cg) [kg m^2].
    pub inertia_about_hinge: f64,
    /// P = sum m (rz A_z + rx A_x) [kg m^2]: the hinge's own pitch acceleration.
    pub pitch_coupling: f64,
    /// The static buoyancy's moment about +y at the hinge [N m]: `-sum rho g V (c - A)_x`
    /// over the submerged pieces at the reference geometry (thesis 7.3.5; 0 for a dry
    /// stinger). The FL model's static forcing has the same term, and like it this one does
    /// not change with the ship's motion (`hangoff_linear::buoyancy`).
    pub buoyancy_moment: f64,
}

/// Why a reeving has no rigid-links model.
#[derive(Debug, thiserror::Error)]
pub enum RigidLinksError {
    #[error("{}: {message}", file.display())]
    Model { file: PathBuf, message: String },
    #[error(transparent)]
    Generator(#[from] hangoff_generator::GeneratorError),
}

impl RigidLinks {
    /// Build from a loaded reeving and parameter set (`None`: the file's own values).
    pub fn from_reeving(reeving: &Reeving, set: Option<&ParameterSet>) -> Result<Self, RigidLinksError> {
        let p = reeving.model.parameter_values(set);
        Self::from_model(&reeving.model, &p)
    }

    /// Load a reeving file and build for the named set.
    pub fn load(path: &std::path::Path, set: Option<&str>) -> Result<Self, RigidLinksError> {
        let r = Reeving::load(path)?;
        let s = r.set(set)?;
        Self::from_reeving(&r, s)
    }

    /// Build from a validated model and parameter values (model order).
    pub fn from_model(model: &Model, p: &[f64]) -> Result<Self, RigidLinksError> {
        let err = |message: String| RigidLinksError::Model { file: model.file.clone(), message };
        let g = model
            .parameter_index(hangoff_generator::validate::GRAVITY)
            .map(|i| p[i])
            .ok_or_else(|| err("the file has no gravity parameter `g`".into()))?;
        let a = model.hinge;
        let param = |name: &str| model.parameter_index(name).map(|i| p[i]);
        let (level, density) = (param(hangoff_generator::validate::WATER_LEVEL), param(hangoff_generator::validate::WATER_DENSITY));
        let buoyancy_moment = match (level, density) {
            (Some(level), Some(density)) => hangoff_linear::static_buoyancy_force(a, &model.buoyant_parts(), level, density, g, 1)[0],
            _ => 0.0,
        };
        let mut masses: Vec<RigidMass> =
            model.parts.iter().map(|part| RigidMass { name: part.name.clone(), mass: part.mass.eval(p), cog: part.cog, inertia: part.inertia.eval(p) }).collect();
        for s in &model.sheaves {
            if let (Carrier::Stinger, Some(m)) = (s.carrier, &s.mass) {
                masses.push(RigidMass { name: format!("sheave_{}", s.id), mass: m.eval(p), cog: s.position, inertia: 0.0 });
            }
        }
        let (mut sx, mut sz, mut ia, mut pc) = (0.0, 0.0, 0.0, 0.0);
        for m in &masses {
            let (rx, rz) = (m.cog[0] - a[0], m.cog[1] - a[1]);
            sx += m.mass * rx;
            sz += m.mass * rz;
            ia += m.mass * (rx * rx + rz * rz) + m.inertia;
            pc += m.mass * (rz * a[1] + rx * a[0]);
        }
        let position = |e: Element| -> ([f64; 2], bool) {
            match e {
                Element::Terminal(t) => (model.terminals[t].position, false),
                Element::Sheave(s) => (model.sheaves[s].position, model.sheaves[s].carrier == Carrier::Stinger),
            }
        };
        let mut cables = Vec::new();
        let (mut bsum, mut esum, mut count) = ([0.0; 2], [0.0; 2], 0usize);
        for c in &model.cables {
            let mut lever = 0.0;
            for seg in c.segments.iter().filter(|s| s.block_to_block) {
                let (pa, a_on_stinger) = position(seg.a);
                let (pb, _) = position(seg.b);
                // e from the stinger end to the ship end.
                let (stinger_end, e) = if a_on_stinger {
                    (pa, seg.direction)
                } else {
                    (pb, [-seg.direction[0], -seg.direction[1]])
                };
                let (rx, rz) = (stinger_end[0] - a[0], stinger_end[1] - a[1]);
                lever += rz * e[0] - rx * e[1];
                for k in 0..2 {
                    bsum[k] += stinger_end[k];
                    esum[k] += e[k];
                }
                count += 1;
            }
            let parts = c.parts();
            if parts > 0 && lever.abs() < 1e-9 {
                return Err(err(format!(
                    "cable {}: its {parts} block-to-block parts pass through the hinge (zero lever), so a rigid tackle cannot hold the stinger with it",
                    c.name
                )));
            }
            cables.push(RigidCable { name: c.name.clone(), parts, lever, load_cell: c.load_cell.is_some() });
        }
        if count == 0 {
            return Err(err("no rope part joins a ship-fixed and a stinger-fixed element: nothing holds the stinger".into()));
        }
        let n = count as f64;
        let connection_point = [bsum[0] / n, bsum[1] / n];
        let norm = esum[0].hypot(esum[1]);
        let cable_direction = if norm > 0.0 { [esum[0] / norm, esum[1] / norm] } else { [0.0, 1.0] };
        Ok(RigidLinks {
            source: model.file.clone(),
            g,
            hinge: a,
            masses,
            cables,
            connection_point,
            cable_direction,
            first_moment_x: sx,
            first_moment_z: sz,
            inertia_about_hinge: ia,
            pitch_coupling: pc,
            buoyancy_moment,
        })
    }

    /// Total number of block-to-block parts N.
    pub fn total_parts(&self) -> usize {
        self.cables.iter().map(|c| c.parts).sum()
    }

    /// Motion of a ship-fixed point `p` [m] (ship frame) for inputs `u` (model.md order).
    pub fn point_motion(p: [f64; 2], u: &[f64; 9]) -> PointMotion {
        PointMotion {
            x: u[0] + p[1] * u[2],
            z: u[1] - p[0] * u[2],
            vx: u[3] + p[1] * u[5],
            vz: u[4] - p[0] * u[5],
            ax: u[6] + p[1] * u[8],
            az: u[7] - p[0] * u[8],
        }
    }

    /// Motion of the hinge A.
    pub fn hinge_motion(&self, u: &[f64; 9]) -> PointMotion {
        Self::point_motion(self.hinge, u)
    }

    /// Motion of the stinger connection point B (rigid links: it moves with the ship).
    pub fn connection_motion(&self, u: &[f64; 9]) -> PointMotion {
        Self::point_motion(self.connection_point, u)
    }

    /// The moment M_req [N m] the tackle must exert on the stinger about +y at the hinge
    /// (what the static buoyancy holds up the tackle need not: its generalised force is
    /// taken off, as gravity's is).
    pub fn required_moment(&self, u: &[f64; 9]) -> f64 {
        let (x_acc, z_acc, theta, theta_acc) = (u[6], u[7], u[2], u[8]);
        (self.inertia_about_hinge + self.pitch_coupling) * theta_acc + self.first_moment_z * x_acc - self.first_moment_x * z_acc
            - self.g * (self.first_moment_x + self.first_moment_z * theta)
            - self.buoyancy_moment
    }

    /// Cable tensions and the total force for one input sample `u` (model.md order/units).
    pub fn evaluate(&self, u: &[f64; 9]) -> RigidLinksOutput {
        let moment = self.required_moment(u);
        let n = self.total_parts() as f64;
        let tensions: Vec<f64> =
            self.cables.iter().map(|c| if c.parts == 0 { 0.0 } else { moment * c.parts as f64 / n / c.lever }).collect();
        let total_force = self.cables.iter().zip(&tensions).filter(|(c, _)| c.load_cell).map(|(c, t)| c.parts as f64 * t).sum();
        RigidLinksOutput { moment, tensions, total_force }
    }

    /// The total force [N] at rest (ship motion zero): gravity and the static buoyancy.
    pub fn static_total_force(&self) -> f64 {
        self.evaluate(&[0.0; 9]).total_force
    }

    /// The total force [N] for each input sample of a time series.
    pub fn total_force_series(&self, inputs: &[[f64; 9]]) -> Vec<f64> {
        inputs.iter().map(|u| self.evaluate(u).total_force).collect()
    }

    /// Total force per unit of required moment [N / (N m)]: `sum over load-cell cables of
    /// n_c^2 / (N Lambda_c)`.
    pub fn force_per_moment(&self) -> f64 {
        let n = self.total_parts() as f64;
        self.cables.iter().filter(|c| c.load_cell && c.parts > 0).map(|c| (c.parts * c.parts) as f64 / (n * c.lever)).sum()
    }

    /// The total force's linear coefficients: `F = F_static + sum_k c_k u_k`, per unit of
    /// each input in model.md units (N/m, N/rad, N/(m/s2), N/(rad/s2)); the velocity
    /// coefficients are zero (no damping in a rigid tackle).
    pub fn total_force_coefficients(&self) -> (f64, [f64; 9]) {
        let k = self.force_per_moment();
        let mut c = [0.0; 9];
        c[2] = -self.g * self.first_moment_z * k;
        c[6] = self.first_moment_z * k;
        c[7] = -self.first_moment_x * k;
        c[8] = (self.inertia_about_hinge + self.pitch_coupling) * k;
        ((-self.g * self.first_moment_x - self.buoyancy_moment) * k, c)
    }
}
