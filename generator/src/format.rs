//! The reeving file as written on disk (TOML), before validation.
//!
//! Every table rejects unknown keys, so a typo is an error rather than a silent default.
//! Coordinates are `[x, z]` in metres in the ship frame of model.md (origin at the ship's
//! centre of gravity, x forward, z up), in the reference configuration.
//! `docs/reeving-format.md` documents the syntax with a fully commented example.

use std::collections::BTreeMap;

use serde::de::{self, DeserializeOwned, Deserializer};
use serde::Deserialize;

/// A number, or the name of a parameter of `[parameters]` (so users can tune it).
#[derive(Debug, Clone, PartialEq)]
pub enum ValueSpec {
    Number(f64),
    Name(String),
}

/// A coordinate pair, or the name of a point.
#[derive(Debug, Clone, PartialEq)]
pub enum PointSpec {
    Coordinates([f64; 2]),
    Name(String),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReevingFile {
    pub vessel: VesselSpec,
    #[serde(default)]
    pub parameters: BTreeMap<String, ParameterSpec>,
    /// Ship-fixed named points.
    #[serde(default, deserialize_with = "xz_map")]
    pub points: BTreeMap<String, [f64; 2]>,
    pub terminals: BTreeMap<String, TerminalSpec>,
    pub stinger: StingerSpec,
    #[serde(default)]
    pub ropes: BTreeMap<String, RopeSpec>,
    pub sheave_blocks: Vec<SheaveBlockSpec>,
    pub cables: Vec<CableSpec>,
    #[serde(default)]
    pub damping: Option<DampingSpec>,
    /// Sheave bearing friction constants (thesis eq. 7.51); defaults when absent.
    #[serde(default)]
    pub friction: Option<FrictionSpec>,
    /// Still water for the static buoyancy (thesis 7.3.5); the stinger is dry when absent.
    #[serde(default)]
    pub buoyancy: Option<BuoyancySpec>,
    #[serde(default)]
    pub sets: BTreeMap<String, SetSpec>,
}

/// `[friction]`: the constants of the sheaves' bearing friction M_f = fr d_bore / 2 N
/// (thesis eq. 7.51). They become the FMU parameters `friction_coefficient` and
/// `bore_diameter`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionSpec {
    /// Friction coefficient of the double-row cylindrical roller bearings (dimensionless,
    /// default 0.0011).
    #[serde(default)]
    pub coefficient: Option<f64>,
    /// Bore diameter of the bearings [m] (default 0.25).
    #[serde(default)]
    pub bore_diameter: Option<f64>,
}

/// `[buoyancy]`: the still water surface and density. They become the FMU parameters
/// `water_level` and `water_density`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BuoyancySpec {
    /// z of the still water surface in the ship frame [m] (relative to the ship's CoG, z
    /// up; typically negative). Default: 10 m below the lowest point of the stinger.
    #[serde(default)]
    pub water_level: Option<f64>,
    /// Water density [kg/m^3] (default 1025).
    #[serde(default)]
    pub water_density: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VesselSpec {
    pub name: String,
    #[serde(default)]
    pub description: String,
}

/// `name = 1.0` or `name = { value = 1.0, unit = "N/m", description = "..." }`.
#[derive(Debug, Clone)]
pub enum ParameterSpec {
    Plain(f64),
    Full(FullParameterSpec),
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FullParameterSpec {
    pub value: f64,
    #[serde(default)]
    pub unit: Option<String>,
    #[serde(default)]
    pub description: Option<String>,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum TerminalKind {
    Winch,
    DeadEnd,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerminalSpec {
    pub kind: TerminalKind,
    /// A ship-fixed point (name from `[points]` or coordinates).
    pub point: PointSpec,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StingerSpec {
    /// Name of the ship-fixed hinge point (in `[points]`).
    pub hinge: String,
    /// Stinger-fixed named points in the reference configuration.
    #[serde(default, deserialize_with = "xz_map")]
    pub points: BTreeMap<String, [f64; 2]>,
    pub parts: Vec<PartSpec>,
}

/// A rigid part of the stinger: a uniform rod, a body with given CoG and inertia, or a
/// point mass.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartSpec {
    pub name: String,
    pub mass: ValueSpec,
    /// Uniform rod between two stinger-fixed points: CoG at the middle, I = m L^2 / 12.
    #[serde(default)]
    pub rod: Option<RodSpec>,
    /// Body with its CoG at this stinger-fixed point ...
    #[serde(default)]
    pub cog: Option<PointSpec>,
    /// ... and this rotational inertia about its own CoG [kg m^2] (default 0).
    #[serde(default)]
    pub inertia: Option<ValueSpec>,
    /// Point mass at a stinger-fixed point.
    #[serde(default)]
    pub at: Option<PointSpec>,
    /// Shift of the CoG from where `rod` puts it [m] (the thesis's 'note on the centre of
    /// gravity': the sections' real CoG is not at half length). The inertia stays about
    /// the shifted CoG.
    #[serde(default, deserialize_with = "xz_opt")]
    pub cog_offset: Option<[f64; 2]>,
    /// Volume of water a `rod` part displaces per metre of its length [m^3/m] (static
    /// buoyancy, thesis 7.3.5), along the rod's centre line from `from` to `to`.
    #[serde(default)]
    pub displaced_volume_per_m: Option<f64>,
    /// Volume of water an `at` or `cog` part displaces [m^3], centred at its point.
    #[serde(default)]
    pub displaced_volume: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RodSpec {
    pub from: PointSpec,
    pub to: PointSpec,
}

/// Rope properties for segment stiffness k = E A / l_unstretched (thesis eq. 7.62-7.64).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RopeSpec {
    /// Young's modulus of the rope [N/m^2] (a parameter name keeps it tunable).
    pub youngs_modulus: ValueSpec,
    /// Metallic cross-section area [m^2].
    pub metallic_area: f64,
    /// Mass per metre [kg/m], for the self-weight strain of eq. 7.63.
    pub mass_per_metre: f64,
    /// Apply the static-strain correction l_unstretched = l / (1 + eps_tot) (eq. 7.63-7.64).
    #[serde(default)]
    pub static_strain_correction: bool,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Carrier {
    Ship,
    Stinger,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SheaveBlockSpec {
    pub name: String,
    pub carrier: Carrier,
    /// The block's point: a ship point (carrier ship) or a stinger point (carrier stinger),
    /// or coordinates. Every sheave of the block sits there unless `positions` says otherwise.
    pub point: PointSpec,
    /// Sheave ids: `"1-24"`, `"1-6, 13-18"`, or a list of integers.
    pub sheaves: IdListSpec,
    /// Sheave radius [m] (rope centre line).
    pub radius: f64,
    /// Sheave mass [kg]; inertia defaults to 1/2 m R^2 (thesis eq. 7.65). Stinger-carried
    /// sheave masses also move with the stinger.
    #[serde(default)]
    pub mass: Option<ValueSpec>,
    /// Rotational inertia about the axle [kg m^2], instead of the default from `mass`.
    #[serde(default)]
    pub inertia: Option<ValueSpec>,
    /// Per-sheave positions overriding the block point, keyed by sheave id.
    #[serde(default, deserialize_with = "xz_map")]
    pub positions: BTreeMap<String, [f64; 2]>,
}

/// A list of integer ids, as a list or a range string.
#[derive(Debug, Clone)]
pub enum IdListSpec {
    List(Vec<u32>),
    Ranges(String),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CableSpec {
    pub name: String,
    /// First terminal of the path.
    pub from: String,
    /// Last terminal of the path.
    pub to: String,
    /// The sheaves in path order, from `from` to `to`.
    pub sheaves: SheavePathSpec,
    /// Segment stiffness.
    pub stiffness: StiffnessSpec,
    /// Which terminal carries the load cell: "from", "to", or none.
    #[serde(default)]
    pub load_cell: Option<LoadCellEnd>,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum LoadCellEnd {
    From,
    To,
}

/// `[1, 25, 2, ...]`, or `{ alternate = ["1-6", "25-29"] }` for a run that alternates
/// between two blocks (1, 25, 2, 26, ..., 29, 6).
#[derive(Debug, Clone)]
pub enum SheavePathSpec {
    List(Vec<u32>),
    Alternate(AlternateSpec),
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AlternateSpec {
    pub alternate: [IdListSpec; 2],
}

/// Stiffness of each segment of a cable, from `from` to `to`.
#[derive(Debug, Clone)]
pub enum StiffnessSpec {
    /// One entry per segment.
    PerSegment(Vec<SegmentStiffnessSpec>),
    /// The first segment, the last segment, and all others.
    Grouped(GroupedStiffnessSpec),
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroupedStiffnessSpec {
    pub first: SegmentStiffnessSpec,
    pub last: SegmentStiffnessSpec,
    pub others: SegmentStiffnessSpec,
}

/// A stiffness [N/m] as a number or parameter name, or `{ rope = "name" }` derived from
/// rope properties and the segment's reference length.
#[derive(Debug, Clone, PartialEq)]
pub enum SegmentStiffnessSpec {
    Value(ValueSpec),
    Rope(RopeRefSpec),
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RopeRefSpec {
    pub rope: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DampingSpec {
    /// The damping model used unless a set or the FMU parameter says otherwise:
    /// "none", "viscous", "modal", "rayleigh" or "rope".
    pub model: String,
    #[serde(default)]
    pub viscous: Option<ViscousSpec>,
    #[serde(default)]
    pub modal: Option<Vec<ModalRangeSpec>>,
    #[serde(default)]
    pub rayleigh: Option<RayleighSpec>,
    #[serde(default)]
    pub rope: Option<RopeDampingSpec>,
}

/// Diagonal viscous damping: one value for the stinger DOF (thesis D2), one for every sheave
/// DOF (thesis D1) [N m s/rad]. Give the same parameter to both for uniform damping.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ViscousSpec {
    pub phi: ValueSpec,
    pub sheaves: ValueSpec,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModalRangeSpec {
    /// "1", "2-5", or "6-" (to the last mode). 1-based, ascending natural frequency.
    pub modes: String,
    /// Fraction of critical damping in [0, 1).
    pub zeta: ValueSpec,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RayleighSpec {
    /// Mass-proportional coefficient a [1/s].
    pub a: ValueSpec,
    /// Stiffness-proportional coefficient b [s].
    pub b: ValueSpec,
}

/// Axial damping in every rope segment, c_j = beta * k_j [N s/m].
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RopeDampingSpec {
    /// beta [s].
    pub beta: ValueSpec,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SetSpec {
    #[serde(default)]
    pub description: String,
    /// Damping model for this set (default: `[damping].model`).
    #[serde(default)]
    pub damping: Option<String>,
    /// Parameter values that override `[parameters]`.
    #[serde(default)]
    pub values: BTreeMap<String, f64>,
}

// ---------------------------------------------------------------------------------------
// The enums above that take one of several kinds of value
// ---------------------------------------------------------------------------------------
//
// They are told apart by the kind of TOML value (number, string, array, table), and the
// chosen variant is then read by its own rules. serde's untagged enums try every variant
// and report only "data did not match any variant of untagged enum ...", which hides what
// is wrong (a misspelt key, a string where a number belongs) from someone editing a file.

/// "a string", "an array", ... for messages.
fn kind_of(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::String(_) => "a string",
        toml::Value::Integer(_) => "an integer",
        toml::Value::Float(_) => "a number",
        toml::Value::Boolean(_) => "a boolean",
        toml::Value::Datetime(_) => "a date",
        toml::Value::Array(_) => "an array",
        toml::Value::Table(_) => "a table",
    }
}

/// Read `v` as a `T`, its errors passed on as they are (the file's parser adds the line).
fn read<T: DeserializeOwned, E: de::Error>(v: toml::Value) -> Result<T, E> {
    T::deserialize(v).map_err(|e| E::custom(e.message()))
}

fn wrong<E: de::Error>(expected: &str, v: &toml::Value) -> E {
    E::custom(format!("expected {expected}, found {}", kind_of(v)))
}

/// A TOML integer or float as f64 (an integer is a number here: `mass = 1000`).
fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

impl<'de> Deserialize<'de> for ValueSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = toml::Value::deserialize(d)?;
        match (&v, number(&v)) {
            (_, Some(x)) => Ok(Self::Number(x)),
            (toml::Value::String(name), _) => Ok(Self::Name(name.clone())),
            _ => Err(wrong("a number or the name of a parameter", &v)),
        }
    }
}

impl<'de> Deserialize<'de> for PointSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match toml::Value::deserialize(d)? {
            v @ toml::Value::Array(_) => xz_of(read(v)?, "").map(Self::Coordinates),
            toml::Value::String(name) => Ok(Self::Name(name)),
            v => Err(wrong("coordinates [x, z] or the name of a point", &v)),
        }
    }
}

impl<'de> Deserialize<'de> for ParameterSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = toml::Value::deserialize(d)?;
        if let Some(x) = number(&v) {
            return Ok(Self::Plain(x));
        }
        match v {
            toml::Value::Table(_) => read(v).map(Self::Full),
            v => Err(wrong("a number or a table { value = ..., unit = \"...\", description = \"...\" }", &v)),
        }
    }
}

impl<'de> Deserialize<'de> for IdListSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match toml::Value::deserialize(d)? {
            v @ toml::Value::Array(_) => read(v).map(Self::List),
            toml::Value::String(ranges) => Ok(Self::Ranges(ranges)),
            v => Err(wrong("a list of sheave ids or a range string like \"1-6, 13-18\"", &v)),
        }
    }
}

impl<'de> Deserialize<'de> for SheavePathSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match toml::Value::deserialize(d)? {
            v @ toml::Value::Array(_) => read(v).map(Self::List),
            v @ toml::Value::Table(_) => read(v).map(Self::Alternate),
            v => Err(wrong("a list of sheave ids or { alternate = [\"1-6\", \"25-29\"] }", &v)),
        }
    }
}

impl<'de> Deserialize<'de> for StiffnessSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match toml::Value::deserialize(d)? {
            v @ toml::Value::Array(_) => read(v).map(Self::PerSegment),
            v @ toml::Value::Table(_) => read(v).map(Self::Grouped),
            v => Err(wrong("a list with one stiffness per segment or { first = ..., others = ..., last = ... }", &v)),
        }
    }
}

impl<'de> Deserialize<'de> for SegmentStiffnessSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match toml::Value::deserialize(d)? {
            v @ toml::Value::Table(_) => read(v).map(Self::Rope),
            v => read(v).map(Self::Value),
        }
    }
}


// ---------------------------------------------------------------------------------------
// Coordinates
// ---------------------------------------------------------------------------------------
//
// Read as lists and checked for length: serde reads `[f64; 2]` from the first two elements
// and the TOML reader does not object to a third, so `[x, y, z]` from a 3-D drawing would
// silently become the point (x, y).

fn xz_of<E: de::Error>(v: Vec<f64>, name: &str) -> Result<[f64; 2], E> {
    <[f64; 2]>::try_from(v.as_slice()).map_err(|_| {
        let of = if name.is_empty() { String::new() } else { format!(" of '{name}'") };
        E::custom(format!("the coordinates{of} must be [x, z] in metres (2 numbers), found {} number{}", v.len(), if v.len() == 1 { "" } else { "s" }))
    })
}

fn xz_map<'de, D: Deserializer<'de>>(d: D) -> Result<BTreeMap<String, [f64; 2]>, D::Error> {
    BTreeMap::<String, Vec<f64>>::deserialize(d)?
        .into_iter()
        .map(|(name, v)| {
            let xz = xz_of(v, &name)?;
            Ok((name, xz))
        })
        .collect()
}

fn xz_opt<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f64; 2]>, D::Error> {
    Option::<Vec<f64>>::deserialize(d)?.map(|v| xz_of(v, "")).transpose()
}
