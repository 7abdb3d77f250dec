//! Slack ropes and bearing friction with *quasi-static sheaves*: the fast switching model.
//!
//! The full switching model ([`crate::hybrid`]) keeps every sheave's inertia, so a rope
//! going slack is 12 segments going slack one after another, microseconds apart, and every
//! new combination costs an eigendecomposition of the whole system; a stuck/slip cycle of a
//! light sheave is a fast oscillation of its own. Yet a sheave's spin inertia is some 1e-7
//! of the stinger's: the sheaves follow the rope. This model takes that limit.
//!
//! # The model
//! Each sheave is in moment balance at every instant (its inertia and damping are carried
//! along into the stinger's equation by projection on the quasi-static motion, as in a
//! Guyan reduction, so the stinger sees the same total inertia):
//!
//! ```text
//!     sum_j g_ji T_j + sigma_i kappa_i (T_a + T_b) = 0     (a slipping bearing, sigma = sign alpha_i')
//!     |sum_j g_ji T_j| <= kappa_i (T_a + T_b)               (a stuck one, alpha_i frozen)
//! ```
//!
//! with the notation of [`crate::hybrid`] (`kappa = fr d_bore/2 sin(wrap/2)`, thesis eq.
//! 7.51-7.53). Without friction every sheave is free and a rope's tension is the same in
//! all its segments. Segment elongations depend on the stinger only through the relative
//! rotation `psi = phi - pitch` (model.md: everything but the stinger is ship-fixed), so in
//! every combination of switch states each sheave angle and each tension is affine in
//! psi, and the stinger obeys one linear equation
//!
//! ```text
//!     M* phi'' + D* phi' + K* phi = F*(u)
//! ```
//!
//! solved exactly ([`oscillator`]) between switches.
//!
//! # The switches
//! - A rope goes slack as a whole: with friction proportional to the radial load, a
//!   bearing next to a segment at zero tension cannot hold any tension difference, so when
//!   one segment of a rope reaches zero all do. It takes load again when its total
//!   elongation turns positive, with its sheaves where a frictionless rope would have them.
//! - A stuck bearing slips when its moment reaches the friction limit; slipping bearings
//!   stick when psi' changes sign (each slipping sheave turns with `s_i psi'`).
//!
//! Every guard is affine in psi, so each is a level of psi. Between the zeros of psi'
//! (found by bracketing between the inflections of the homogeneous solution, where no zero
//! can hide) psi is monotone, and the first level crossed on each monotone piece is the
//! next switch, located to the time tolerance. Tensions are affine in psi in each state, so
//! the largest tension since the previous communication point is taken at the extremes of
//! psi: exact, with no tolerance.
//!
//! # What it needs of the model
//! Every DOF but the first is a sheave whose DOF meets only its rope's segments in K (no
//! sheave terms in the rest of K, f, B; mass and damping may couple DOFs), every segment's
//! elongation depends on the stinger through phi - pitch only, and no rope damping (segment
//! tensions without velocity terms). [`QuasiStaticModel::new`] checks all of it and names
//! what does not hold.

mod oscillator;
mod propagator;
mod rope;

pub use propagator::{QuasiStaticPropagator, QuasiStaticState};
pub use rope::Chord;

use crate::hybrid::HybridModel;
use crate::LinearError;
use rope::{Rope, RopeSegment, RopeSheave};

/// Index of pitch [rad] among the inputs, and of its velocity.
const PITCH: usize = 2;
const PITCH_VEL: usize = 5;

/// The stinger's own terms and the ropes, built from a [`HybridModel`].
#[derive(Debug, Clone)]
pub struct QuasiStaticModel {
    /// Stinger inertia, damping and stiffness without any rope [SI, per rad].
    pub(crate) m0: f64,
    pub(crate) d0: f64,
    pub(crate) k0: f64,
    /// Static forcing [N m] and input row (nine inputs) of the stinger without ropes.
    pub(crate) f0: f64,
    pub(crate) b0: [f64; 9],
    pub(crate) ropes: Vec<Rope>,
    /// Mass and damping (without rope damping) of all DOFs, for the projection onto the
    /// stinger when they are not diagonal; `None` when they are (the sums per rope do).
    pub(crate) coupled: Option<(nalgebra::DMatrix<f64>, nalgebra::DMatrix<f64>)>,
    pub(crate) n_dof: usize,
    pub(crate) n_segments: usize,
    /// The model's segment names, by segment index (for messages).
    pub(crate) segment_names: Vec<String>,
}

impl QuasiStaticModel {
    /// The quasi-static-sheave form of `model` (checks the conditions in the module docs).
    pub fn new(model: &HybridModel) -> Result<Self, LinearError> {
        let n = model.n;
        let unsupported = |what: String| Err(LinearError::InvalidValue { name: "quasi-static sheaves".into(), value: f64::NAN, reason: what });
        let scale = |m: &nalgebra::DMatrix<f64>| m.abs().max().max(f64::MIN_POSITIVE);
        // Sheave DOFs meet nothing but rope segments in K (mass and damping may couple them:
        // they are carried along by projection, below).
        let k_tiny = 1e-12 * scale(&model.stiffness_rest);
        for i in 1..n {
            if let Some(j) = (0..n).find(|&j| model.stiffness_rest[(i, j)].abs() > k_tiny) {
                return unsupported(format!("the stiffness matrix couples sheave DOF {i} to DOF {j} other than through rope segments"));
            }
        }
        let b_tiny = 1e-12 * scale(&model.input_rest);
        for i in 1..n {
            if model.input_rest.row(i).iter().any(|v| v.abs() > b_tiny) || model.forcing[i].abs() > 1e-12 * model.forcing.amax().max(1.0) {
                return unsupported(format!("sheave DOF {i} has forcing of its own"));
            }
        }
        // Segments: elastic elongation through phi - pitch only, no rope damping.
        let mut segs = Vec::with_capacity(model.segments.len());
        for seg in &model.segments {
            let row = &seg.row;
            let k = row.q.amax().max(row.u.amax()) ;
            let tiny = 1e-9 * k.max(f64::MIN_POSITIVE);
            if row.qd.iter().any(|v| v.abs() > tiny) || (3..6).any(|c| row.u[c].abs() > tiny) {
                return unsupported(format!("segment {} has rope damping (its tension depends on velocities); use the full switching model", row.name));
            }
            if (0..9).any(|c| c != PITCH && !(3..6).contains(&c) && row.u[c].abs() > tiny) || (row.u[PITCH] + row.q[0]).abs() > tiny {
                return unsupported(format!("segment {}'s elongation depends on the ship's motion other than through phi - pitch", row.name));
            }
            segs.push(seg);
        }
        // Ropes: the segments linked through shared sheaves.
        let mut rope_of_sheave = vec![usize::MAX; n];
        let mut ropes: Vec<(Vec<usize>, Vec<usize>)> = Vec::new();
        let mut rope_of_segment = vec![usize::MAX; segs.len()];
        for start in 0..segs.len() {
            if rope_of_segment[start] != usize::MAX {
                continue;
            }
            let r = ropes.len();
            ropes.push((Vec::new(), Vec::new()));
            let mut stack = vec![start];
            rope_of_segment[start] = r;
            while let Some(j) = stack.pop() {
                ropes[r].0.push(j);
                for i in 1..n {
                    if segs[j].g[i] == 0.0 {
                        continue;
                    }
                    if rope_of_sheave[i] == usize::MAX {
                        rope_of_sheave[i] = r;
                        ropes[r].1.push(i);
                        for (j2, s2) in segs.iter().enumerate() {
                            if s2.g[i] != 0.0 && rope_of_segment[j2] == usize::MAX {
                                rope_of_segment[j2] = r;
                                stack.push(j2);
                            }
                        }
                    }
                }
            }
        }
        if let Some(i) = (1..n).find(|&i| rope_of_sheave[i] == usize::MAX) {
            return unsupported(format!("DOF {i} is on no rope segment"));
        }
        let mut out = Vec::with_capacity(ropes.len());
        for (seg_ids, dofs) in ropes {
            // Along the rope: from the segment no sheave leads into, sheave by sheave.
            let mut bearing_of = Vec::with_capacity(dofs.len());
            for &dof in &dofs {
                match model.bearings.iter().position(|b| b.dof == dof) {
                    Some(b) => bearing_of.push(b),
                    None => return unsupported(format!("sheave DOF {dof} has no bearing (sheave contact) data")),
                }
            }
            let into = |seg: usize| bearing_of.iter().position(|&b| model.bearings[b].segments[1] == seg);
            let starts: Vec<usize> = seg_ids.iter().copied().filter(|&j| into(j).is_none()).collect();
            let [start] = starts[..] else {
                return unsupported(format!("the rope of segment {} is not one chain from winch to dead end", segs[seg_ids[0]].row.name));
            };
            let (mut path_segs, mut path_sheaves) = (vec![start], Vec::new());
            while let Some(local) = bearing_of.iter().position(|&b| model.bearings[b].segments[0] == *path_segs.last().expect("non-empty")) {
                if path_sheaves.contains(&local) || path_sheaves.len() > dofs.len() {
                    return unsupported(format!("the rope over sheave DOF {} runs in a loop", dofs[local]));
                }
                path_sheaves.push(local);
                path_segs.push(model.bearings[bearing_of[local]].segments[1]);
            }
            if path_segs.len() != seg_ids.len() || path_sheaves.len() != dofs.len() {
                return unsupported(format!("the rope of segment {} is not one chain from winch to dead end", segs[start].row.name));
            }
            let n_sh = path_sheaves.len();
            let mut segments = Vec::with_capacity(path_segs.len());
            for (pos, &j) in path_segs.iter().enumerate() {
                let g = &segs[j].g;
                let prev = (pos > 0).then(|| dofs[path_sheaves[pos - 1]]);
                let next = (pos < n_sh).then(|| dofs[path_sheaves[pos]]);
                if let Some(other) = (1..n).find(|&d| g[d] != 0.0 && Some(d) != prev && Some(d) != next) {
                    return unsupported(format!("segment {} turns sheave DOF {other}, which is not at either of its ends", segs[j].row.name));
                }
                let k = model.segments[j].row.q.dot(g) / g.norm_squared().max(f64::MIN_POSITIVE);
                segments.push(RopeSegment { index: j, k, a: g[0], g_prev: prev.map_or(0.0, |d| g[d]), g_next: next.map_or(0.0, |d| g[d]) });
            }
            let sheaves: Vec<RopeSheave> = path_sheaves
                .iter()
                .map(|&local| {
                    let (dof, b) = (dofs[local], bearing_of[local]);
                    RopeSheave { dof, bearing: b, kappa: model.bearings[b].moment_per_tension, inertia: model.mass[(dof, dof)], damping: model.damping_rest[(dof, dof)] }
                })
                .collect();
            // The rope passes over each sheave: its two segments' terms cancel in the total
            // elongation (so a slack rope takes load at total elongation zero).
            for (i, sh) in sheaves.iter().enumerate() {
                let (a, b) = (segments[i].g_next, segments[i + 1].g_prev);
                if (a + b).abs() > 1e-9 * (a.abs() + b.abs()) || a == 0.0 {
                    return unsupported(format!("the rope does not pass over sheave DOF {} (its elongations do not cancel)", sh.dof));
                }
            }
            out.push(Rope::new(segments, sheaves)?);
        }
        let b0 = std::array::from_fn(|c| model.input_rest[(0, c)]);
        let k0 = model.stiffness_rest[(0, 0)];
        if k0 == 0.0 {
            return unsupported("the stinger has no stiffness without its ropes (no gravity pendulum term)".into());
        }
        let diagonal = |m: &nalgebra::DMatrix<f64>| {
            let tiny = 1e-12 * scale(m);
            (0..n).all(|i| (0..n).all(|j| i == j || m[(i, j)].abs() <= tiny))
        };
        let coupled = (!(diagonal(&model.mass) && diagonal(&model.damping_rest))).then(|| (model.mass.clone(), model.damping_rest.clone()));
        Ok(QuasiStaticModel {
            coupled,
            m0: model.mass[(0, 0)],
            d0: model.damping_rest[(0, 0)],
            k0,
            f0: model.forcing[0],
            b0,
            ropes: out,
            n_dof: n,
            n_segments: model.segments.len(),
            segment_names: model.segments.iter().map(|s| s.row.name.clone()).collect(),
        })
    }

    /// Number of ropes.
    pub fn n_ropes(&self) -> usize {
        self.ropes.len()
    }

    /// Number of DOFs of the full model (the stinger and every sheave).
    pub fn n_dof(&self) -> usize {
        self.n_dof
    }

    /// Number of rope segments.
    pub fn n_segments(&self) -> usize {
        self.n_segments
    }

    /// Segment `j`'s name (its output row's).
    pub fn segment_name(&self, j: usize) -> &str {
        self.segment_names.get(j).map_or("?", String::as_str)
    }

    /// The model's segment indices, rope by rope.
    pub fn rope_segments(&self) -> Vec<Vec<usize>> {
        self.ropes.iter().map(|r| r.segments.iter().map(|s| s.index).collect()).collect()
    }
}
