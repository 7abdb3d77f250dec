//! The validated model: what a reeving file describes, with every name resolved, every
//! value checked, and each cable's path expanded into rope segments.

use std::path::PathBuf;

use crate::poly::Poly;

/// What values a parameter may take (inferred from where the file uses it).
pub use hangoff_linear::ParameterKind;

/// A named parameter: the values users tune.
#[derive(Debug, Clone)]
pub struct Parameter {
    pub name: String,
    /// Value in `[parameters]`.
    pub value: f64,
    pub unit: String,
    pub description: String,
    pub kind: ParameterKind,
}

/// A rigid part of the stinger, in the reference configuration.
#[derive(Debug, Clone)]
pub struct Part {
    pub name: String,
    pub mass: Poly,
    /// Centre of gravity [m], ship frame.
    pub cog: [f64; 2],
    /// Rotational inertia about the part's own CoG [kg m^2].
    pub inertia: Poly,
    /// The water it displaces, reference geometry (static buoyancy), when given.
    pub buoyancy: Option<BuoyantShape>,
}

pub use hangoff_linear::{BuoyantPart, BuoyantShape, SheaveContact};

pub use crate::format::{Carrier, LoadCellEnd, TerminalKind};

#[derive(Debug, Clone)]
pub struct Sheave {
    pub id: u32,
    pub block: String,
    pub carrier: Carrier,
    /// Axle position [m], ship frame, reference configuration.
    pub position: [f64; 2],
    /// Radius of the rope's centre line on the sheave [m].
    pub radius: f64,
    /// Rotational inertia about the axle [kg m^2].
    pub inertia: Poly,
    /// Mass [kg], when given; stinger-carried sheave masses move with the stinger.
    pub mass: Option<Poly>,
}

#[derive(Debug, Clone)]
pub struct Terminal {
    pub name: String,
    pub kind: TerminalKind,
    /// Ship-fixed position [m].
    pub position: [f64; 2],
}

/// One end of a rope segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Element {
    /// Index into `Model::terminals`.
    Terminal(usize),
    /// Index into `Model::sheaves` (ascending id, so also DOF `1 + index`).
    Sheave(usize),
}

/// A straight piece of rope between two consecutive elements `a -> b` of a cable path.
#[derive(Debug, Clone)]
pub struct Segment {
    pub a: Element,
    pub b: Element,
    /// Stiffness k_j [N/m].
    pub stiffness: Poly,
    /// Reference length [m] between the element points.
    pub length: f64,
    /// Unit vector from a to b in the reference geometry (sheave radius ignored for
    /// direction, as in the thesis).
    pub direction: [f64; 2],
    /// True when one end is ship-fixed and the other stinger-fixed (a "part" of the tackle
    /// that carries the stinger).
    pub block_to_block: bool,
}

#[derive(Debug, Clone)]
pub struct Cable {
    pub name: String,
    pub from: usize,
    pub to: usize,
    /// Sheave indices in path order.
    pub sheaves: Vec<usize>,
    pub segments: Vec<Segment>,
    pub load_cell: Option<LoadCellEnd>,
}

impl Cable {
    /// Number of block-to-block parts (10 for each of Audacia's cables): the factor of the
    /// load-cell tension in the total hang-off force (thesis eq. 7.68).
    pub fn parts(&self) -> usize {
        self.segments.iter().filter(|s| s.block_to_block).count()
    }

    /// Index of the segment whose tension the load cell measures.
    pub fn load_cell_segment(&self) -> Option<usize> {
        self.load_cell.map(|end| match end {
            LoadCellEnd::From => 0,
            LoadCellEnd::To => self.segments.len() - 1,
        })
    }
}

/// Damping models the file defines. `kind` names follow model.md.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum DampingKind {
    None,
    Viscous,
    Modal,
    Rayleigh,
    Rope,
}

impl DampingKind {
    pub const ALL: [DampingKind; 5] =
        [DampingKind::None, DampingKind::Viscous, DampingKind::Modal, DampingKind::Rayleigh, DampingKind::Rope];

    pub fn name(self) -> &'static str {
        match self {
            DampingKind::None => "none",
            DampingKind::Viscous => "viscous",
            DampingKind::Modal => "modal",
            DampingKind::Rayleigh => "rayleigh",
            DampingKind::Rope => "rope",
        }
    }

    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == s)
    }
}

#[derive(Debug, Clone)]
pub struct ModalRangeDef {
    pub first: usize,
    pub last: Option<usize>,
    pub zeta: Poly,
}

#[derive(Debug, Clone, Default)]
pub struct Damping {
    /// (phi, sheaves) [N m s/rad]
    pub viscous: Option<(Poly, Poly)>,
    pub modal: Option<Vec<ModalRangeDef>>,
    /// (a [1/s], b [s])
    pub rayleigh: Option<(Poly, Poly)>,
    /// beta [s]: c_j = beta k_j
    pub rope: Option<Poly>,
}

impl Damping {
    /// The models this file defines, `none` first; the FMU's `damping_model` parameter
    /// indexes this list.
    pub fn available(&self) -> Vec<DampingKind> {
        let mut v = vec![DampingKind::None];
        if self.viscous.is_some() {
            v.push(DampingKind::Viscous);
        }
        if self.modal.is_some() {
            v.push(DampingKind::Modal);
        }
        if self.rayleigh.is_some() {
            v.push(DampingKind::Rayleigh);
        }
        if self.rope.is_some() {
            v.push(DampingKind::Rope);
        }
        v
    }
}

/// A named set of parameter values (thesis base and adjusted cases).
#[derive(Debug, Clone)]
pub struct ParameterSet {
    pub name: String,
    pub description: String,
    pub damping: Option<DampingKind>,
    /// (parameter index, value)
    pub values: Vec<(usize, f64)>,
}

/// A validated reeving model.
#[derive(Debug, Clone)]
pub struct Model {
    pub file: PathBuf,
    /// SHA-256 of the file's bytes, hex.
    pub sha256: String,
    pub name: String,
    pub description: String,
    pub parameters: Vec<Parameter>,
    /// Hinge A [m], ship-fixed.
    pub hinge: [f64; 2],
    pub parts: Vec<Part>,
    /// Sorted by ascending id.
    pub sheaves: Vec<Sheave>,
    pub terminals: Vec<Terminal>,
    pub cables: Vec<Cable>,
    pub damping: Damping,
    pub default_damping: DampingKind,
    pub sets: Vec<ParameterSet>,
}

impl Model {
    /// Generalised coordinate names, model.md order.
    pub fn dof_names(&self) -> Vec<String> {
        std::iter::once("phi".to_string()).chain(self.sheaves.iter().map(|s| format!("alpha_{}", s.id))).collect()
    }

    pub fn n_dof(&self) -> usize {
        1 + self.sheaves.len()
    }

    pub fn parameter_index(&self, name: &str) -> Option<usize> {
        self.parameters.iter().position(|p| p.name == name)
    }

    pub fn set(&self, name: &str) -> Option<&ParameterSet> {
        self.sets.iter().find(|s| s.name == name)
    }

    /// Parameter values for a set (or the file's own values for `None`).
    pub fn parameter_values(&self, set: Option<&ParameterSet>) -> Vec<f64> {
        let mut v: Vec<f64> = self.parameters.iter().map(|p| p.value).collect();
        if let Some(set) = set {
            for &(i, x) in &set.values {
                v[i] = x;
            }
        }
        v
    }

    /// The parts that displace water, file order.
    pub fn buoyant_parts(&self) -> Vec<BuoyantPart> {
        self.parts
            .iter()
            .filter_map(|p| p.buoyancy.clone().map(|shape| BuoyantPart { name: p.name.clone(), shape }))
            .collect()
    }

    /// Index of the first segment of each cable in the flat segment list (cable by cable,
    /// path order: the order of `LinearModel::segments`).
    pub fn segment_offsets(&self) -> Vec<usize> {
        self.cables
            .iter()
            .scan(0, |acc, c| {
                let o = *acc;
                *acc += c.segments.len();
                Some(o)
            })
            .collect()
    }

    /// The rope contact of every sheave, in DOF order: the segments on either side in the
    /// path of the cable that runs over it, and its wrap angle from the reference geometry
    /// (the angle between the incoming and outgoing path directions).
    pub fn sheave_contacts(&self) -> Vec<SheaveContact> {
        let offsets = self.segment_offsets();
        (0..self.sheaves.len())
            .map(|s| {
                let (c, pos) = self
                    .cables
                    .iter()
                    .enumerate()
                    .find_map(|(c, cable)| cable.sheaves.iter().position(|&x| x == s).map(|pos| (c, pos)))
                    .expect("validation puts every sheave on exactly one cable");
                // Path element pos + 1 is this sheave: segment pos ends there, pos + 1 starts.
                let cable = &self.cables[c];
                let (a, b) = (&cable.segments[pos], &cable.segments[pos + 1]);
                let cos = (a.direction[0] * b.direction[0] + a.direction[1] * b.direction[1]).clamp(-1.0, 1.0);
                SheaveContact {
                    dof: 1 + s,
                    segments: [offsets[c] + pos, offsets[c] + pos + 1],
                    wrap_angle: cos.acos(),
                    radius: self.sheaves[s].radius,
                }
            })
            .collect()
    }

    /// Damping model for a set (or the file's default).
    pub fn damping_for(&self, set: Option<&ParameterSet>) -> DampingKind {
        set.and_then(|s| s.damping).unwrap_or(self.default_damping)
    }

    /// Names of the load-cell outputs, `load_cell_<cable>`, file order.
    pub fn load_cell_names(&self) -> Vec<String> {
        self.cables.iter().filter(|c| c.load_cell.is_some()).map(|c| format!("load_cell_{}", c.name)).collect()
    }

    /// The model identifier used for the FMU: `hangoff_<vessel>` as a C identifier.
    pub fn model_identifier(&self) -> String {
        let clean: String =
            self.name.chars().map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_lowercase() } else { '_' }).collect();
        format!("hangoff_{clean}")
    }
}
