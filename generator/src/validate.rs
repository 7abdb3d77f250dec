//! From the parsed file to a validated [`Model`]: resolve every name, check every value,
//! expand compact sheave runs and cable paths into segments. Each problem is reported with
//! the field it concerns.

use std::collections::{BTreeMap, BTreeSet};

use crate::error::Invalid;
use crate::format::*;
use crate::model::{self, *};
use crate::poly::Poly;

/// Gravity is always a parameter, named `g`, so it shows up in the FMU like the others.
pub const GRAVITY: &str = "g";
const STANDARD_GRAVITY: f64 = 9.80665;

/// Parameters every model has, from the `[friction]` and `[buoyancy]` sections (or their
/// defaults): FMU parameters like the named ones, but reserved names that a file cannot
/// declare in `[parameters]` or use elsewhere (a parameter set may override them).
pub const FRICTION_COEFFICIENT: &str = "friction_coefficient";
pub const BORE_DIAMETER: &str = "bore_diameter";
pub const WATER_LEVEL: &str = "water_level";
pub const WATER_DENSITY: &str = "water_density";
pub const RESERVED: [&str; 4] = [FRICTION_COEFFICIENT, BORE_DIAMETER, WATER_LEVEL, WATER_DENSITY];

/// The default water level: this far below the lowest point of the stinger's reference
/// geometry (rounded down to a whole metre), so a file without `[buoyancy]` keeps its
/// stinger out of the water (the thesis's case).
pub const DRY_WATER_MARGIN: f64 = 10.0;

struct Builder {
    parameters: Vec<model::Parameter>,
    used: Vec<bool>,
    /// Per parameter, its first use: the field and the SI unit that use takes.
    first_use: Vec<Option<(String, &'static str)>>,
    ship_points: BTreeMap<String, [f64; 2]>,
    stinger_points: BTreeMap<String, [f64; 2]>,
}

impl Builder {
    /// A number or parameter name for `field`, checked for `kind`; `unit` is the SI unit
    /// the field takes. A parameter's declared unit must be that unit (the model does not
    /// convert), and one parameter cannot serve two quantities.
    fn value(&mut self, spec: &ValueSpec, field: &str, kind: ParameterKind, unit: &'static str) -> Result<Poly, Invalid> {
        match spec {
            ValueSpec::Number(x) => match kind.violation(*x) {
                Some(why) => Err(Invalid::new(field, format!("{x} {why}"))),
                None => Ok(Poly::constant(*x)),
            },
            ValueSpec::Name(name) => {
                let i = self.parameters.iter().position(|p| &p.name == name).ok_or_else(|| {
                    Invalid::new(field, format!("unknown parameter '{name}' (declare it in [parameters])"))
                })?;
                check_unit(&self.parameters[i], field, unit)?;
                match &self.first_use[i] {
                    Some((first, first_unit)) if !same_unit(first_unit, unit) => {
                        return Err(Invalid::new(
                            field,
                            format!("'{name}' is in {unit} here but in {first_unit} as {first}: one parameter cannot be two quantities"),
                        ))
                    }
                    Some(_) => {}
                    None => self.first_use[i] = Some((field.to_string(), unit)),
                }
                self.used[i] = true;
                let p = &mut self.parameters[i];
                p.kind = p.kind.merge(kind);
                Ok(Poly::param(i))
            }
        }
    }

    fn ship_point(&self, spec: &PointSpec, field: &str) -> Result<[f64; 2], Invalid> {
        match spec {
            PointSpec::Coordinates(c) => finite_point(*c, field),
            // A stinger point here is a carrier mix-up, not a missing point: declaring it again
            // in [points] would make two points of one name.
            PointSpec::Name(n) if self.stinger_points.contains_key(n) => Err(Invalid::new(
                field,
                format!("'{n}' is a stinger point (it moves with the stinger): this needs a ship point from [points]{}", carrier_hint(field, "stinger")),
            )),
            PointSpec::Name(n) => self
                .ship_points
                .get(n)
                .copied()
                .ok_or_else(|| Invalid::new(field, format!("unknown ship point '{n}' (declare it in [points])"))),
        }
    }

    /// Stinger-fixed points may also name the hinge, which belongs to both bodies.
    fn stinger_point(&self, spec: &PointSpec, field: &str, hinge: &str) -> Result<[f64; 2], Invalid> {
        match spec {
            PointSpec::Coordinates(c) => finite_point(*c, field),
            PointSpec::Name(n) if n == hinge => Ok(self.ship_points[hinge]),
            PointSpec::Name(n) if self.ship_points.contains_key(n) => Err(Invalid::new(
                field,
                format!("'{n}' is a ship point: this needs a stinger point from [stinger.points]{}", carrier_hint(field, "ship")),
            )),
            PointSpec::Name(n) => self.stinger_points.get(n).copied().ok_or_else(|| {
                Invalid::new(field, format!("unknown stinger point '{n}' (declare it in [stinger.points])"))
            }),
        }
    }
}

/// For a sheave block's point: the carrier that would take the point named.
fn carrier_hint(field: &str, carrier: &str) -> String {
    if field.starts_with("sheave_blocks") { format!(" (or the block has carrier = \"{carrier}\")") } else { String::new() }
}

/// The SI units of the fields that take a value or a parameter. Numbers are in these
/// units; a parameter declared with a unit must give it in these.
mod si {
    pub const MASS: &str = "kg";
    pub const INERTIA: &str = "kg.m2";
    pub const STIFFNESS: &str = "N/m";
    pub const MODULUS: &str = "N/m2";
    pub const ROTATIONAL_DAMPING: &str = "N.m.s/rad";
    pub const FRACTION: &str = "1";
    pub const PER_SECOND: &str = "1/s";
    pub const SECOND: &str = "s";
    pub const ACCELERATION: &str = "m/s2";
}

/// Units compared as spelled without separators or brackets: `N.m.s/rad`, `N m s/rad`,
/// `N·m·s/rad` and `[N*m*s/rad]` are one unit, as are `m/s2`, `m/s^2` and `m/s²`. A few
/// equal units written otherwise count as one: `-`, `1` or nothing (dimensionless), `Pa`
/// and `N/m2`, `s^-1` and `1/s`, `N.m.s` and `kg.m2/s` for `N.m.s/rad` (a radian is
/// dimensionless). Nothing else is converted: `kN` is not `N`.
pub fn same_unit(a: &str, b: &str) -> bool {
    fn canonical(u: &str) -> String {
        let s: String = u
            .trim()
            .trim_start_matches('[')
            .trim_end_matches(']')
            .chars()
            .filter(|c| !matches!(c, ' ' | '.' | '*' | '^' | '\u{b7}' | '\u{22c5}'))
            .map(|c| match c {
                '\u{b9}' => '1',
                '\u{b2}' => '2',
                '\u{b3}' => '3',
                '\u{207b}' => '-',
                c => c,
            })
            .collect();
        let same = match s.as_str() {
            "" | "-" => "1",
            "Pa" => "N/m2",
            "s-1" | "/s" => "1/s",
            "ms-2" => "m/s2",
            "ms-1" => "m/s",
            "rads-1" => "rad/s",
            "rads-2" => "rad/s2",
            "Nms" | "kgm2/s" | "kgm2/s/rad" | "Nm/(rad/s)" => "Nms/rad",
            "kg/s2" => "N/m",
            other => other,
        };
        same.to_string()
    }
    canonical(a) == canonical(b)
}

/// A parameter given with a unit must be in the SI unit of the field using it.
fn check_unit(p: &model::Parameter, field: &str, unit: &str) -> Result<(), Invalid> {
    if p.unit.trim().is_empty() || same_unit(&p.unit, unit) {
        return Ok(());
    }
    let si = if unit == si::FRACTION { "1 (a plain number)" } else { unit };
    Err(Invalid::new(
        format!("parameters.{}", p.name),
        format!("its unit is '{}', but {field} takes {si}: give the value in {si} (the model uses SI units and converts nothing)", p.unit),
    ))
}

/// How far from the ship's CoG a point may lie [m]: a vessel and its stinger span some
/// hundreds of metres, and coordinates beyond this are a typo (or millimetres).
pub const MAX_COORDINATE: f64 = 10_000.0;

fn finite_point(c: [f64; 2], field: &str) -> Result<[f64; 2], Invalid> {
    if !c.iter().all(|x| x.is_finite()) {
        return Err(Invalid::new(field, "coordinates must be finite numbers"));
    }
    if c.iter().any(|x| x.abs() > MAX_COORDINATE) {
        return Err(Invalid::new(
            field,
            format!("[{}, {}] lies more than {MAX_COORDINATE} m from the ship's CoG: coordinates are in metres", c[0], c[1]),
        ));
    }
    Ok(c)
}

/// The most sheaves a model may have: far above any vessel's (Audacia has 44), low enough
/// that a typo like `"25-440000"` is refused at once instead of building a huge model, and
/// that a model this large can be built: the symbolic forms are dense, (n + 3)^2
/// coefficients, so 1000 sheaves take 0.7 s and 0.2 GB, 3000 took 24 s and 1.5 GB, and
/// the 10 000 this was would have needed some 17 GB.
pub const MAX_SHEAVES: usize = 1_000;

/// The smallest turn of a cable's path over a sheave (its wrap angle) [rad]: 1 degree.
pub const MIN_WRAP_ANGLE: f64 = std::f64::consts::PI / 180.0;

/// Expand `"1-6, 13-18"` (ranges may run downwards: `"12-7"`) or a list. Ids are positive
/// and at most [`MAX_SHEAVES`] are given.
pub fn expand_ids(spec: &IdListSpec, field: &str) -> Result<Vec<u32>, Invalid> {
    let ids = expand_id_list(spec, field)?;
    if ids.is_empty() {
        return Err(Invalid::new(field, "no sheave ids given"));
    }
    Ok(ids)
}

/// [`expand_ids`] that may be empty (the second half of an alternating run of one sheave).
fn expand_id_list(spec: &IdListSpec, field: &str) -> Result<Vec<u32>, Invalid> {
    let ids = expand_id_ranges(spec, field)?;
    if ids.contains(&0) {
        return Err(Invalid::new(field, "sheave ids start at 1"));
    }
    Ok(ids)
}

fn expand_id_ranges(spec: &IdListSpec, field: &str) -> Result<Vec<u32>, Invalid> {
    let too_many = |n: usize| Invalid::new(field, format!("{n} sheave ids: a model has at most {MAX_SHEAVES} (a typo in a range?)"));
    match spec {
        IdListSpec::List(v) if v.len() > MAX_SHEAVES => Err(too_many(v.len())),
        IdListSpec::List(v) => Ok(v.clone()),
        IdListSpec::Ranges(s) => {
            let mut out = Vec::new();
            for piece in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
                let parse = |t: &str| {
                    t.trim().parse::<u32>().map_err(|_| {
                        Invalid::new(field, format!("'{piece}' is not an id or a range like '1-6'"))
                    })
                };
                match piece.split_once('-') {
                    Some((a, b)) => {
                        let (a, b) = (parse(a)?, parse(b)?);
                        let n = out.len() + (a.abs_diff(b) as usize) + 1;
                        if n > MAX_SHEAVES {
                            return Err(too_many(n));
                        }
                        if a <= b {
                            out.extend(a..=b);
                        } else {
                            out.extend((b..=a).rev());
                        }
                    }
                    None => out.push(parse(piece)?),
                }
                if out.len() > MAX_SHEAVES {
                    return Err(too_many(out.len()));
                }
            }
            Ok(out)
        }
    }
}

fn expand_path(spec: &SheavePathSpec, field: &str) -> Result<Vec<u32>, Invalid> {
    match spec {
        SheavePathSpec::List(v) => Ok(v.clone()),
        SheavePathSpec::Alternate(alt) => {
            let a = expand_ids(&alt.alternate[0], &format!("{field}.alternate[0]"))?;
            let b = expand_id_list(&alt.alternate[1], &format!("{field}.alternate[1]"))?;
            if a.len() != b.len() && a.len() != b.len() + 1 {
                return Err(Invalid::new(
                    field,
                    format!(
                        "an alternating run needs as many ids in its first list as in its second, or one more \
                         (got {} and {})",
                        a.len(),
                        b.len()
                    ),
                ));
            }
            let mut out = Vec::with_capacity(a.len() + b.len());
            for (i, &x) in a.iter().enumerate() {
                out.push(x);
                if let Some(&y) = b.get(i) {
                    out.push(y);
                }
            }
            Ok(out)
        }
    }
}

/// Parse "1", "2-5" or "6-" (1-based).
fn parse_mode_range(s: &str, field: &str) -> Result<(usize, Option<usize>), Invalid> {
    let bad = || Invalid::new(field, format!("'{s}' is not a mode range like '1', '2-5' or '6-'"));
    let num = |t: &str| t.trim().parse::<usize>().ok().filter(|&n| n >= 1);
    match s.split_once('-') {
        None => num(s).map(|n| (n, Some(n))).ok_or_else(bad),
        Some((a, b)) if b.trim().is_empty() => num(a).map(|n| (n, None)).ok_or_else(bad),
        Some((a, b)) => match (num(a), num(b)) {
            (Some(a), Some(b)) if a <= b => Ok((a, Some(b))),
            _ => Err(bad()),
        },
    }
}

/// Rope-derived stiffness waiting for the static-strain correction (which needs the
/// static tension, so it is applied after the model is built).
#[derive(Debug, Clone)]
pub(crate) struct RopeSegment {
    pub cable: usize,
    pub segment: usize,
    /// E as a polynomial (parameter or constant), A, mass per metre.
    pub youngs_modulus: Poly,
    pub area: f64,
    pub mass_per_metre: f64,
}

pub(crate) struct Built {
    pub model: Model,
    pub strain_corrected: Vec<RopeSegment>,
}

pub(crate) fn build(file: &ReevingFile, path: &std::path::Path, sha256: String) -> Result<Built, Invalid> {
    // Parameters, with gravity always present.
    let mut parameters = Vec::new();
    for (name, spec) in &file.parameters {
        let field = format!("parameters.{name}");
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') || name.starts_with(|c: char| c.is_ascii_digit()) {
            return Err(Invalid::new(field, "a parameter name must be letters, digits and '_', not starting with a digit"));
        }
        let (value, unit, description) = match spec {
            ParameterSpec::Plain(v) => (*v, String::new(), String::new()),
            ParameterSpec::Full(f) => (f.value, f.unit.clone().unwrap_or_default(), f.description.clone().unwrap_or_default()),
        };
        if !value.is_finite() {
            return Err(Invalid::new(field, "value must be a finite number"));
        }
        plain_text(&format!("{field}.unit"), &unit, false)?;
        plain_text(&format!("{field}.description"), &description, true)?;
        if RESERVED.contains(&name.as_str()) {
            let section = if name.starts_with("water") { "buoyancy" } else { "friction" };
            let key = if name == FRICTION_COEFFICIENT { "coefficient" } else { name.as_str() };
            return Err(Invalid::new(
                field,
                format!("'{name}' is a reserved parameter: give its value as `{key}` in [{section}]"),
            ));
        }
        parameters.push(model::Parameter { name: name.clone(), value, unit, description, kind: ParameterKind::NonNegative });
    }
    if !parameters.iter().any(|p| p.name == GRAVITY) {
        parameters.push(model::Parameter {
            name: GRAVITY.into(),
            value: STANDARD_GRAVITY,
            unit: "m/s2".into(),
            description: "gravitational acceleration".into(),
            kind: ParameterKind::Positive,
        });
    }
    let n_params = parameters.len();
    let mut b = Builder {
        parameters,
        used: vec![false; n_params],
        first_use: vec![None; n_params],
        ship_points: BTreeMap::new(),
        stinger_points: BTreeMap::new(),
    };
    let g_index = b.parameters.iter().position(|p| p.name == GRAVITY).expect("gravity was inserted");
    check_unit(&b.parameters[g_index], "gravity", si::ACCELERATION)?;
    b.first_use[g_index] = Some(("gravity".to_string(), si::ACCELERATION));
    b.used[g_index] = true;
    b.parameters[g_index].kind = ParameterKind::Positive;

    if file.vessel.name.trim().is_empty() {
        return Err(Invalid::new("vessel.name", "must not be empty"));
    }
    // The FMU's model identifier (and so its library's file name) follows the vessel name.
    if file.vessel.name.chars().count() > MAX_VESSEL_NAME {
        return Err(Invalid::new("vessel.name", format!("{} characters: at most {MAX_VESSEL_NAME} (it names the FMU and its library file)", file.vessel.name.chars().count())));
    }
    plain_text("vessel.name", &file.vessel.name, false)?;
    plain_text("vessel.description", &file.vessel.description, true)?;

    for (name, p) in &file.points {
        b.ship_points.insert(name.clone(), finite_point(*p, &format!("points.{name}"))?);
    }
    for (name, p) in &file.stinger.points {
        let field = format!("stinger.points.{name}");
        if b.ship_points.contains_key(name) {
            return Err(Invalid::new(field, format!("'{name}' is already a ship point; names must be unique")));
        }
        b.stinger_points.insert(name.clone(), finite_point(*p, &field)?);
    }
    let hinge_name = file.stinger.hinge.clone();
    let hinge = *b
        .ship_points
        .get(&hinge_name)
        .ok_or_else(|| Invalid::new("stinger.hinge", format!("unknown ship point '{hinge_name}' (declare it in [points])")))?;

    // Terminals.
    let mut terminals = Vec::new();
    for (name, t) in &file.terminals {
        let position = b.ship_point(&t.point, &format!("terminals.{name}.point"))?;
        terminals.push(Terminal { name: name.clone(), kind: t.kind, position });
    }

    // Stinger parts.
    if file.stinger.parts.is_empty() {
        return Err(Invalid::new("stinger.parts", "the stinger needs at least one part with mass"));
    }
    let mut parts = Vec::new();
    for (i, p) in file.stinger.parts.iter().enumerate() {
        let field = format!("stinger.parts[{i}]");
        let mass = b.value(&p.mass, &format!("{field}.mass"), ParameterKind::Positive, si::MASS)?;
        let given = [p.rod.is_some(), p.cog.is_some(), p.at.is_some()].iter().filter(|x| **x).count();
        if given != 1 {
            return Err(Invalid::new(&field, "give exactly one of `rod`, `cog` or `at`"));
        }
        let mut rod_ends = None;
        let (mut cog, inertia) = if let Some(rod) = &p.rod {
            let a = b.stinger_point(&rod.from, &format!("{field}.rod.from"), &hinge_name)?;
            let e = b.stinger_point(&rod.to, &format!("{field}.rod.to"), &hinge_name)?;
            let l2 = (e[0] - a[0]).powi(2) + (e[1] - a[1]).powi(2);
            if l2 == 0.0 {
                return Err(Invalid::new(format!("{field}.rod"), "a rod needs two different end points"));
            }
            rod_ends = Some((a, e));
            ([(a[0] + e[0]) / 2.0, (a[1] + e[1]) / 2.0], mass.scaled(l2 / 12.0))
        } else if let Some(c) = &p.cog {
            let cog = b.stinger_point(c, &format!("{field}.cog"), &hinge_name)?;
            let inertia = match &p.inertia {
                Some(v) => b.value(v, &format!("{field}.inertia"), ParameterKind::Positive, si::INERTIA)?,
                None => Poly::zero(),
            };
            (cog, inertia)
        } else {
            let at = p.at.as_ref().expect("one of three is given");
            (b.stinger_point(at, &format!("{field}.at"), &hinge_name)?, Poly::zero())
        };
        if p.inertia.is_some() && p.cog.is_none() {
            return Err(Invalid::new(format!("{field}.inertia"), "only a part given by `cog` takes an inertia"));
        }
        let geometric_point = cog;
        if let Some(off) = p.cog_offset {
            if p.at.is_some() {
                return Err(Invalid::new(format!("{field}.cog_offset"), "a point mass has no CoG to correct; move `at`"));
            }
            let off = finite_point(off, &format!("{field}.cog_offset"))?;
            cog = [cog[0] + off[0], cog[1] + off[1]];
        }
        if p.name.trim().is_empty() {
            return Err(Invalid::new(format!("{field}.name"), "must not be empty"));
        }
        if let Some(j) = file.stinger.parts[..i].iter().position(|q| q.name == p.name) {
            return Err(Invalid::new(format!("{field}.name"), format!("'{}' is also the name of stinger.parts[{j}]", p.name)));
        }
        // Static buoyancy: the displacing geometry is the rod's centre line, or the point
        // (`at`, or the CoG of a `cog` part); a `cog_offset` moves the mass, not the water.
        let volume = |v: f64, key: &str| {
            if v.is_finite() && v >= 0.0 {
                Ok(v)
            } else {
                Err(Invalid::new(format!("{field}.{key}"), format!("{v} must be a non-negative volume")))
            }
        };
        let buoyancy = match (p.displaced_volume_per_m, p.displaced_volume, rod_ends) {
            (Some(_), Some(_), _) => {
                return Err(Invalid::new(&field, "give `displaced_volume_per_m` (a rod) or `displaced_volume` (a point), not both"))
            }
            (Some(v), None, Some((from, to))) => {
                Some(BuoyantShape::Rod { from, to, volume_per_m: volume(v, "displaced_volume_per_m")? })
            }
            (Some(_), None, None) => {
                return Err(Invalid::new(
                    format!("{field}.displaced_volume_per_m"),
                    "only a `rod` part has a length; give a point part's `displaced_volume` [m^3]",
                ))
            }
            (None, Some(_), Some(_)) => {
                return Err(Invalid::new(
                    format!("{field}.displaced_volume"),
                    "a `rod` part displaces water along its length: give `displaced_volume_per_m` [m^3/m]",
                ))
            }
            (None, Some(v), None) => Some(BuoyantShape::Point { at: geometric_point, volume: volume(v, "displaced_volume")? }),
            (None, None, _) => None,
        };
        parts.push(Part { name: p.name.clone(), mass, cog, inertia, buoyancy });
    }

    // Sheaves.
    let mut sheaves: Vec<Sheave> = Vec::new();
    let mut block_of: BTreeMap<u32, &str> = BTreeMap::new();
    for (bi, blk) in file.sheave_blocks.iter().enumerate() {
        let field = format!("sheave_blocks[{bi}]");
        if !(blk.radius.is_finite() && blk.radius > 0.0) {
            return Err(Invalid::new(format!("{field}.radius"), format!("{} must be positive", blk.radius)));
        }
        let point = match blk.carrier {
            Carrier::Ship => b.ship_point(&blk.point, &format!("{field}.point"))?,
            Carrier::Stinger => b.stinger_point(&blk.point, &format!("{field}.point"), &hinge_name)?,
        };
        if let Some(j) = file.sheave_blocks[..bi].iter().position(|o| o.name == blk.name) {
            return Err(Invalid::new(format!("{field}.name"), format!("'{}' is also the name of sheave_blocks[{j}]", blk.name)));
        }
        let ids = expand_ids(&blk.sheaves, &format!("{field}.sheaves"))?;
        if block_of.len() + ids.len() > MAX_SHEAVES {
            return Err(Invalid::new(
                format!("{field}.sheaves"),
                format!("{} sheaves with the blocks before it: a model has at most {MAX_SHEAVES} (a typo in a range?)", block_of.len() + ids.len()),
            ));
        }
        let mass = match &blk.mass {
            Some(m) => Some(b.value(m, &format!("{field}.mass"), ParameterKind::Positive, si::MASS)?),
            None => None,
        };
        let inertia = match (&blk.inertia, &mass) {
            (Some(j), _) => b.value(j, &format!("{field}.inertia"), ParameterKind::Positive, si::INERTIA)?,
            (None, Some(m)) => m.scaled(0.5 * blk.radius * blk.radius),
            (None, None) => {
                return Err(Invalid::new(&field, "give the sheaves' `mass` (inertia 1/2 m R^2) or their `inertia`"))
            }
        };
        // Keys are sheave ids as written ("3"); "03" or "+3" would name no sheave, so they
        // are refused rather than read as 3 here and missed below.
        let mut positions = BTreeMap::new();
        for (key, p) in &blk.positions {
            let key_field = format!("{field}.positions.{key}");
            match key.parse::<u32>() {
                Ok(id) if id.to_string() == *key && ids.contains(&id) => {
                    positions.insert(id, finite_point(*p, &key_field)?);
                }
                Ok(id) if ids.contains(&id) => return Err(Invalid::new(key_field, format!("write the sheave id as {id}"))),
                _ => return Err(Invalid::new(key_field, "not a sheave of this block")),
            }
        }
        for id in ids {
            if let Some(&other) = block_of.get(&id) {
                let other: &str = other;
                return Err(Invalid::new(format!("{field}.sheaves"), format!("sheave {id} is already in block '{other}'")));
            }
            block_of.insert(id, blk.name.as_str());
            let position = positions.get(&id).copied().unwrap_or(point);
            sheaves.push(Sheave {
                id,
                block: blk.name.clone(),
                carrier: blk.carrier,
                position,
                radius: blk.radius,
                inertia: inertia.clone(),
                mass: mass.clone(),
            });
        }
    }
    sheaves.sort_by_key(|s| s.id);
    let sheave_index: BTreeMap<u32, usize> = sheaves.iter().enumerate().map(|(i, s)| (s.id, i)).collect();

    // Cables.
    let mut cables = Vec::new();
    let mut used_by: BTreeMap<u32, String> = BTreeMap::new();
    let mut rope_segments = Vec::new();
    let mut cable_names = BTreeSet::new();
    for (ci, c) in file.cables.iter().enumerate() {
        let field = format!("cables[{ci}]");
        if c.name.trim().is_empty() || !c.name.chars().all(|ch| ch.is_ascii_alphanumeric() || ch == '_') {
            return Err(Invalid::new(format!("{field}.name"), "a cable name must be letters, digits and '_' (it becomes `load_cell_<name>`)"));
        }
        if !cable_names.insert(c.name.clone()) {
            return Err(Invalid::new(format!("{field}.name"), format!("a second cable named '{}'", c.name)));
        }
        let terminal = |name: &str, end: &str| {
            terminals.iter().position(|t| t.name == name).ok_or_else(|| {
                Invalid::new(
                    format!("{field}.{end}"),
                    format!("'{name}' is not a terminal: a path must start and end at a winch or dead end in [terminals]"),
                )
            })
        };
        let from = terminal(&c.from, "from")?;
        let to = terminal(&c.to, "to")?;
        if from == to {
            return Err(Invalid::new(format!("{field}.to"), "a cable must end at a different terminal than it starts"));
        }
        for (other_ci, other) in cables.iter().enumerate() {
            let other: &Cable = other;
            for t in [from, to] {
                if other.from == t || other.to == t {
                    return Err(Invalid::new(
                        &field,
                        format!("terminal '{}' is already an end of cable '{}' (cables[{other_ci}])", terminals[t].name, other.name),
                    ));
                }
            }
        }
        let ids = expand_path(&c.sheaves, &format!("{field}.sheaves"))?;
        if ids.is_empty() {
            return Err(Invalid::new(format!("{field}.sheaves"), "a cable must run over at least one sheave"));
        }
        let mut path = Vec::new();
        for id in &ids {
            let idx = *sheave_index
                .get(id)
                .ok_or_else(|| Invalid::new(format!("{field}.sheaves"), format!("unknown sheave {id}")))?;
            if let Some(prev) = used_by.insert(*id, c.name.clone()) {
                let reason = if prev == c.name {
                    format!("sheave {id} appears twice in this cable's path")
                } else {
                    // Both by name and by place: with numbered cables ("1", "2"), cables[1] is
                    // cable '2', and "cable '1'" alone read as a contradiction.
                    let at = file.cables.iter().position(|o| o.name == prev).map_or(String::new(), |k| format!(" (cables[{k}])"));
                    format!("sheave {id} is already used by cable '{prev}'{at}; this is cable '{}'", c.name)
                };
                return Err(Invalid::new(format!("{field}.sheaves"), reason));
            }
            path.push(idx);
        }
        let elements: Vec<Element> = std::iter::once(Element::Terminal(from))
            .chain(path.iter().map(|&i| Element::Sheave(i)))
            .chain(std::iter::once(Element::Terminal(to)))
            .collect();
        let n_seg = elements.len() - 1;
        let stiffness_specs: Vec<SegmentStiffnessSpec> = match &c.stiffness {
            StiffnessSpec::PerSegment(v) => {
                if v.len() != n_seg {
                    return Err(Invalid::new(
                        format!("{field}.stiffness"),
                        format!("{} values for {n_seg} segments (one per segment, from `from` to `to`)", v.len()),
                    ));
                }
                v.clone()
            }
            StiffnessSpec::Grouped(g) => (0..n_seg)
                .map(|j| if j == 0 { g.first.clone() } else if j == n_seg - 1 { g.last.clone() } else { g.others.clone() })
                .collect(),
        };
        let position = |e: Element| match e {
            Element::Terminal(t) => terminals[t].position,
            Element::Sheave(s) => sheaves[s].position,
        };
        let carrier = |e: Element| match e {
            Element::Terminal(_) => Carrier::Ship,
            Element::Sheave(s) => sheaves[s].carrier,
        };
        let mut segments = Vec::new();
        for j in 0..n_seg {
            let (ea, eb) = (elements[j], elements[j + 1]);
            let (pa, pb) = (position(ea), position(eb));
            let d = [pb[0] - pa[0], pb[1] - pa[1]];
            let length = d[0].hypot(d[1]);
            let sfield = format!("{field}.segment[{j}]");
            if length < 1e-9 {
                return Err(Invalid::new(sfield, "the two ends of this segment coincide, so its direction is undefined"));
            }
            let stiffness = match &stiffness_specs[j] {
                SegmentStiffnessSpec::Value(v) => b.value(v, &format!("{field}.stiffness[{j}]"), ParameterKind::Positive, si::STIFFNESS)?,
                SegmentStiffnessSpec::Rope(r) => {
                    let rope = file.ropes.get(&r.rope).ok_or_else(|| {
                        Invalid::new(format!("{field}.stiffness[{j}]"), format!("unknown rope '{}' (declare it in [ropes])", r.rope))
                    })?;
                    let rf = format!("ropes.{}", r.rope);
                    let e = b.value(&rope.youngs_modulus, &format!("{rf}.youngs_modulus"), ParameterKind::Positive, si::MODULUS)?;
                    for (name, v) in [("metallic_area", rope.metallic_area), ("mass_per_metre", rope.mass_per_metre)] {
                        if !(v.is_finite() && v > 0.0) {
                            return Err(Invalid::new(format!("{rf}.{name}"), format!("{v} must be positive")));
                        }
                    }
                    if rope.static_strain_correction {
                        rope_segments.push(RopeSegment {
                            cable: ci,
                            segment: j,
                            youngs_modulus: e.clone(),
                            area: rope.metallic_area,
                            mass_per_metre: rope.mass_per_metre,
                        });
                    }
                    e.scaled(rope.metallic_area / length)
                }
            };
            segments.push(Segment {
                a: ea,
                b: eb,
                stiffness,
                length,
                direction: [d[0] / length, d[1] / length],
                block_to_block: carrier(ea) != carrier(eb),
            });
        }
        // A sheave the rope runs straight past carries no radial load and could not be
        // driven by the rope, which the model ties to it: a misplaced point, most likely.
        for j in 1..n_seg {
            if let Element::Sheave(s) = elements[j] {
                let (a, b) = (segments[j - 1].direction, segments[j].direction);
                let wrap = (a[0] * b[0] + a[1] * b[1]).clamp(-1.0, 1.0).acos();
                if wrap < MIN_WRAP_ANGLE {
                    return Err(Invalid::new(
                        format!("{field}.sheaves"),
                        format!(
                            "sheave {}: the rope runs straight past it (it turns by {:.3} degrees there, less than {} degree): a sheave the rope does not wrap carries no load; check its block's point, or leave it out of the cable",
                            sheaves[s].id,
                            wrap.to_degrees(),
                            MIN_WRAP_ANGLE.to_degrees()
                        ),
                    ));
                }
            }
        }
        if let Some(end) = c.load_cell {
            let t = match end {
                LoadCellEnd::From => from,
                LoadCellEnd::To => to,
            };
            if terminals[t].kind != TerminalKind::DeadEnd {
                return Err(Invalid::new(
                    format!("{field}.load_cell"),
                    format!("terminal '{}' is a winch; a load cell sits at a dead end", terminals[t].name),
                ));
            }
        }
        cables.push(Cable { name: c.name.clone(), from, to, sheaves: path, segments, load_cell: c.load_cell });
    }
    for s in &sheaves {
        if !used_by.contains_key(&s.id) {
            // Named by its block's index, so that the message gets the block's line.
            let field = match file.sheave_blocks.iter().position(|b| b.name == s.block) {
                Some(bi) => format!("sheave_blocks[{bi}].sheaves"),
                None => format!("sheave_blocks (block '{}')", s.block),
            };
            return Err(Invalid::new(field, format!("sheave {} of block '{}' is on no cable, so nothing restrains it", s.id, s.block)));
        }
    }
    for (ti, t) in terminals.iter().enumerate() {
        if !cables.iter().any(|c| c.from == ti || c.to == ti) {
            return Err(Invalid::new(format!("terminals.{}", t.name), "no cable ends at this terminal"));
        }
    }
    if !cables.iter().any(|c| c.load_cell.is_some()) {
        return Err(Invalid::new("cables", "no cable has a load cell, so there is no force to predict"));
    }
    for (ci, c) in cables.iter().enumerate() {
        if c.load_cell.is_none() {
            return Err(Invalid::new(
                format!("cables[{ci}].load_cell"),
                format!(
                    "cable '{}' has none: total_force sums the load cells (parts x tension, thesis eq. 7.68), so it would \
                     leave out this cable's share; give every cable a load cell (`load_cell = \"to\"` or \"from\")",
                    c.name
                ),
            ));
        }
        // A cable holds the stinger when the stinger's rotation stretches one of its
        // segments: one end on the stinger, off the line through the hinge.
        let arm = |e: Element, dir: [f64; 2]| match e {
            Element::Sheave(i) if sheaves[i].carrier == Carrier::Stinger => {
                let r = [sheaves[i].position[0] - hinge[0], sheaves[i].position[1] - hinge[1]];
                dir[0] * r[1] - dir[1] * r[0]
            }
            _ => 0.0,
        };
        let holds = c.segments.iter().any(|seg| (arm(seg.b, seg.direction) - arm(seg.a, seg.direction)).abs() > 1e-6);
        if !holds {
            return Err(Invalid::new(
                format!("cables[{ci}]"),
                format!(
                    "cable '{}' does not hold the stinger: no segment of it stretches when the stinger rotates (each runs \
                     between ship-fixed ends, or its line passes through the hinge); check the blocks' carriers and points",
                    c.name
                ),
            ));
        }
    }
    for name in file.ropes.keys() {
        let used = file.cables.iter().any(|c| match &c.stiffness {
            StiffnessSpec::PerSegment(v) => v.iter().any(|k| matches!(k, SegmentStiffnessSpec::Rope(r) if &r.rope == name)),
            StiffnessSpec::Grouped(g) => [&g.first, &g.others, &g.last].iter().any(|k| matches!(k, SegmentStiffnessSpec::Rope(r) if &r.rope == name)),
        });
        if !used {
            return Err(Invalid::new(format!("ropes.{name}"), "no cable segment uses this rope (a typo in a reference to it?)"));
        }
    }

    // Damping.
    let mut damping = Damping::default();
    let mut default_damping = DampingKind::None;
    if let Some(d) = &file.damping {
        if let Some(v) = &d.viscous {
            damping.viscous = Some((
                b.value(&v.phi, "damping.viscous.phi", ParameterKind::NonNegative, si::ROTATIONAL_DAMPING)?,
                b.value(&v.sheaves, "damping.viscous.sheaves", ParameterKind::NonNegative, si::ROTATIONAL_DAMPING)?,
            ));
        }
        if let Some(ranges) = &d.modal {
            let mut defs = Vec::new();
            for (i, r) in ranges.iter().enumerate() {
                let field = format!("damping.modal[{i}]");
                let (first, last) = parse_mode_range(&r.modes, &format!("{field}.modes"))?;
                if first > 1 + sheaves.len() || last.is_some_and(|l| l > 1 + sheaves.len()) {
                    return Err(Invalid::new(format!("{field}.modes"), format!("the model has only {} modes", 1 + sheaves.len())));
                }
                let zeta = b.value(&r.zeta, &format!("{field}.zeta"), ParameterKind::Fraction, si::FRACTION)?;
                defs.push(ModalRangeDef { first, last, zeta });
            }
            // Every mode exactly once: a gap would leave modes undamped without a word, an
            // overlap let the later entry win.
            let n_modes = 1 + sheaves.len();
            for mode in 1..=n_modes {
                let covering: Vec<usize> = defs.iter().enumerate().filter(|(_, d)| mode >= d.first && d.last.is_none_or(|l| mode <= l)).map(|(i, _)| i).collect();
                match covering.as_slice() {
                    [_] => {}
                    [] => return Err(Invalid::new("damping.modal", format!("mode {mode} of the model's {n_modes} has no damping: every mode must be in one entry (a last entry like '6-' covers the rest)"))),
                    [a, b, ..] => return Err(Invalid::new(format!("damping.modal[{b}].modes"), format!("mode {mode} is also in damping.modal[{a}]: every mode must be in one entry"))),
                }
            }
            damping.modal = Some(defs);
        }
        if let Some(r) = &d.rayleigh {
            damping.rayleigh = Some((
                b.value(&r.a, "damping.rayleigh.a", ParameterKind::NonNegative, si::PER_SECOND)?,
                b.value(&r.b, "damping.rayleigh.b", ParameterKind::NonNegative, si::SECOND)?,
            ));
        }
        if let Some(r) = &d.rope {
            damping.rope = Some(b.value(&r.beta, "damping.rope.beta", ParameterKind::NonNegative, si::SECOND)?);
        }
        default_damping = damping_kind(&d.model, &damping, true, "damping.model")?;
    }

    // Friction and buoyancy constants: always parameters (reserved names), from their
    // sections or the defaults.
    let friction = file.friction.as_ref();
    let water = file.buoyancy.as_ref();
    let lowest = b
        .stinger_points
        .values()
        .map(|p| p[1])
        .chain(parts.iter().flat_map(|p| {
            let mut z = vec![p.cog[1]];
            match &p.buoyancy {
                Some(BuoyantShape::Rod { from, to, .. }) => z.extend([from[1], to[1]]),
                Some(BuoyantShape::Point { at, .. }) => z.push(at[1]),
                None => {}
            }
            z
        }))
        .chain(sheaves.iter().filter(|s| s.carrier == Carrier::Stinger).map(|s| s.position[1]))
        .fold(hinge[1], f64::min);
    // The bearing sits inside the sheave: its bore is smaller than the smallest sheave.
    let sheave_diameter = sheaves.iter().map(|s| 2.0 * s.radius).fold(f64::INFINITY, f64::min);
    let reserved = [
        (
            FRICTION_COEFFICIENT,
            friction.and_then(|f| f.coefficient).unwrap_or(hangoff_linear::DEFAULT_FRICTION_COEFFICIENT),
            "friction.coefficient",
            ParameterKind::FrictionCoefficient,
            "1",
            "friction coefficient of the sheaves' double-row cylindrical roller bearings (thesis eq. 7.51)",
        ),
        (
            BORE_DIAMETER,
            friction.and_then(|f| f.bore_diameter).unwrap_or(hangoff_linear::DEFAULT_BORE_DIAMETER),
            "friction.bore_diameter",
            ParameterKind::BoreDiameter { sheave_diameter },
            "m",
            "bore diameter of the sheaves' bearings (thesis eq. 7.51)",
        ),
        (
            WATER_LEVEL,
            water.and_then(|w| w.water_level).unwrap_or((lowest - DRY_WATER_MARGIN).floor()),
            "buoyancy.water_level",
            ParameterKind::WaterLevel { hinge_z: hinge[1] },
            "m",
            "z of the still water surface in the ship frame (from the ship's CoG, z up); must lie below the hinge",
        ),
        (
            WATER_DENSITY,
            water.and_then(|w| w.water_density).unwrap_or(hangoff_linear::DEFAULT_WATER_DENSITY),
            "buoyancy.water_density",
            ParameterKind::NonNegative,
            "kg/m3",
            "water density (static buoyancy of the submerged stinger parts)",
        ),
    ];
    for (name, value, field, kind, unit, description) in reserved {
        if let Some(why) = kind.violation(value) {
            // A default the file never gave (Audacia's bore on a small vessel's sheaves)
            // is named as such, with where to give the right value.
            let given = match name {
                FRICTION_COEFFICIENT => friction.and_then(|f| f.coefficient).is_some(),
                BORE_DIAMETER => friction.and_then(|f| f.bore_diameter).is_some(),
                WATER_LEVEL => water.and_then(|w| w.water_level).is_some(),
                _ => water.and_then(|w| w.water_density).is_some(),
            };
            let (section, key) = field.split_once('.').unwrap_or(("", field));
            let default = if given { String::new() } else { format!(" (the default; give `{key}` in [{section}])") };
            return Err(Invalid::new(field, format!("{value}{default} {why}")));
        }
        b.parameters.push(model::Parameter { name: name.into(), value, unit: unit.into(), description: description.into(), kind });
        b.used.push(true);
    }

    // Parameter sets.
    let mut sets = Vec::new();
    for (name, s) in &file.sets {
        let field = format!("sets.{name}");
        // A set's name goes on the command line (`--set NAME`) and into the FMU's generated
        // code and modelDescription.xml.
        if name.is_empty() || name.starts_with('-') || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
            return Err(Invalid::new(field, "a set name must be letters, digits, '_' and '-', not starting with '-'"));
        }
        plain_text(&format!("{field}.description"), &s.description, true)?;
        let mut values = Vec::new();
        for (pname, v) in &s.values {
            let i = b.parameters.iter().position(|p| &p.name == pname).ok_or_else(|| {
                Invalid::new(format!("{field}.values.{pname}"), "overrides an unknown parameter (not in [parameters])")
            })?;
            if !v.is_finite() {
                return Err(Invalid::new(format!("{field}.values.{pname}"), "value must be a finite number"));
            }
            values.push((i, *v));
        }
        let damping_choice = match &s.damping {
            Some(d) => Some(damping_kind(d, &damping, file.damping.is_some(), &format!("{field}.damping"))?),
            None => None,
        };
        sets.push(ParameterSet { name: name.clone(), description: s.description.clone(), damping: damping_choice, values });
    }

    if let Some(i) = b.used.iter().position(|u| !u) {
        return Err(Invalid::new(
            format!("parameters.{}", b.parameters[i].name),
            "this parameter is never used (a typo in a reference to it?)",
        ));
    }
    // Every parameter value, in the file and in every set, must suit how it is used.
    for p in &b.parameters {
        if let Some(why) = p.kind.violation(p.value) {
            return Err(Invalid::new(format!("parameters.{}", p.name), format!("{} {why}", p.value)));
        }
    }
    for s in &sets {
        for &(i, v) in &s.values {
            if let Some(why) = b.parameters[i].kind.violation(v) {
                return Err(Invalid::new(format!("sets.{}.values.{}", s.name, b.parameters[i].name), format!("{v} {why}")));
            }
        }
    }

    let model = Model {
        file: path.to_path_buf(),
        sha256,
        name: file.vessel.name.clone(),
        description: file.vessel.description.clone(),
        parameters: b.parameters,
        hinge,
        parts,
        sheaves,
        terminals,
        cables,
        damping,
        default_damping,
        sets,
    };
    check_parameter_names(&model)?;
    Ok(Built { model, strain_corrected: rope_segments })
}

/// The longest vessel name: it makes the FMU's model identifier, which names its shared
/// library (a file name of at most 255 bytes) and its generated Rust module.
pub const MAX_VESSEL_NAME: usize = 64;

/// Text that goes into generated code and modelDescription.xml: no control characters
/// (XML 1.0 allows none but tab and line ends, and a line end would close a generated
/// comment), line ends and tabs only where `multiline`.
fn plain_text(field: &str, text: &str, multiline: bool) -> Result<(), Invalid> {
    match text.chars().find(|&c| c.is_control() && !(multiline && matches!(c, '\n' | '\t' | '\r'))) {
        Some(c) => Err(Invalid::new(field, format!("contains the control character {:?}: write plain text{}", c, if multiline { "" } else { " on one line" }))),
        None => Ok(()),
    }
}

/// A parameter is an FMU variable and a name in the equations: it may not share its name
/// with another FMU variable (an input, an output, a switch: modelDescription.xml would
/// declare the name twice, and importers refuse it), with a DOF (`phi`, `alpha_<id>`: the
/// printed equations would read as the DOF), or with `time` (the independent variable of
/// every input table). Nor may two parameters differ only in case: the generated code names
/// each by a constant of its upper-cased name.
fn check_parameter_names(model: &Model) -> Result<(), Invalid> {
    let values = model.parameter_values(None);
    let variables = crate::fmi::variables(model, &values, 0);
    let dofs = model.dof_names();
    let mut upper: BTreeMap<String, &str> = BTreeMap::new();
    // Every FMU variable but the named parameters themselves.
    let others: Vec<&crate::fmi::FmiVariable> = variables
        .iter()
        .filter(|v| !(v.causality == "parameter" && (crate::fmi::VR_PARAMETERS..crate::fmi::VR_DAMPING_MODEL).contains(&v.vr)))
        .collect();
    for p in &model.parameters {
        let field = format!("parameters.{}", p.name);
        if let Some(v) = others.iter().find(|v| v.name == p.name) {
            let what = match v.causality {
                "input" => "an input of the FMU",
                "output" => "an output of the FMU",
                _ => "one of the FMU's own parameters (the model switches)",
            };
            return Err(Invalid::new(field, format!("'{}' is also {what}: give the parameter another name", p.name)));
        }
        if dofs.contains(&p.name) {
            return Err(Invalid::new(field, format!("'{}' is also a degree of freedom of the model: give the parameter another name", p.name)));
        }
        if p.name == "time" {
            return Err(Invalid::new(field, "'time' is the independent variable of every input table: give the parameter another name"));
        }
        if let Some(other) = upper.insert(p.name.to_ascii_uppercase(), &p.name) {
            // Name the file's own parameter, not the built-in one it clashes with.
            let built_in = |n: &str| n == GRAVITY || RESERVED.contains(&n);
            let (mine, theirs) = if built_in(&p.name) { (other, p.name.as_str()) } else { (p.name.as_str(), other) };
            let note = if built_in(theirs) { " (a parameter every model has)" } else { "" };
            return Err(Invalid::new(
                format!("parameters.{mine}"),
                format!("'{mine}' and '{theirs}'{note} differ only in case: the generated code cannot tell them apart; give '{mine}' another name"),
            ));
        }
    }
    Ok(())
}

/// The damping model `name` (at `field`), which the file must define; `section`: whether
/// the file has a [damping] section at all.
fn damping_kind(name: &str, damping: &Damping, section: bool, field: &str) -> Result<DampingKind, Invalid> {
    let kind = DampingKind::from_name(name).ok_or_else(|| {
        Invalid::new(field, format!("unknown damping model '{name}' (none, viscous, modal, rayleigh, rope)"))
    })?;
    let available = damping.available();
    if !available.contains(&kind) {
        // Name what is missing first: a set asking for a model of a file without any
        // [damping] section is told so, not sent looking for an entry in a section it
        // does not have.
        let why = if !section {
            format!("damping model '{name}' is not defined: the file has no [damping] section, so only 'none' is available (add a [damping] section with `model` and a `{name}` entry)")
        } else {
            let defined: Vec<String> = available.iter().map(|k| format!("'{}'", k.name())).collect();
            format!("damping model '{name}' is not defined in [damping] (it defines {}; add a `{name}` entry)", defined.join(", "))
        };
        return Err(Invalid::new(field, why));
    }
    Ok(kind)
}

/// Thesis eq. 7.62-7.64: a rope segment's stiffness is E A / l_unstretched, where the
/// unstretched length follows from the stretched (reference) length and the static strain
/// eps = F_static / (E A) + mpm g l cos(beta) / (2 E A), beta the segment's angle from the
/// vertical. The static force comes from the model's own static equilibrium, so this is a
/// fixed-point iteration (it converges in a few steps: eps is of order 1e-3). The factor
/// (1 + eps) is evaluated with the file's values and kept as a constant, so E stays a
/// tunable parameter.
pub(crate) fn apply_strain_correction(model: &mut Model, ropes: &[RopeSegment]) -> Result<(), Invalid> {
    let p = model.parameter_values(None);
    let g = p[model.parameter_index(GRAVITY).expect("gravity is always a parameter")];
    let base: Vec<Poly> = ropes
        .iter()
        .map(|r| {
            let seg = &model.cables[r.cable].segments[r.segment];
            r.youngs_modulus.scaled(r.area / seg.length)
        })
        .collect();
    for _ in 0..4 {
        let eq = crate::energy::derive(model);
        let lm = crate::evaluate::evaluate(model, &eq, &p, DampingKind::None);
        let u0 = nalgebra::DVector::zeros(9);
        let q = hangoff_linear::static_equilibrium(&lm, &u0).map_err(|e| {
            Invalid::new("ropes", format!("cannot find the static tension for the strain correction: {e}"))
        })?;
        let qd = nalgebra::DVector::zeros(q.len());
        let offsets: Vec<usize> = model.cables.iter().scan(0, |acc, c| {
            let o = *acc;
            *acc += c.segments.len();
            Some(o)
        }).collect();
        for (r, k0) in ropes.iter().zip(&base) {
            let seg_index = offsets[r.cable] + r.segment;
            let tension = lm.segments[seg_index].eval(&q, &qd, &u0);
            let seg = &model.cables[r.cable].segments[r.segment];
            let ea = r.youngs_modulus.eval(&p) * r.area;
            let cos_beta = seg.direction[1].abs();
            let eps = tension / ea + r.mass_per_metre * g * seg.length * cos_beta / (2.0 * ea);
            model.cables[r.cable].segments[r.segment].stiffness = k0.scaled(1.0 + eps);
        }
    }
    Ok(())
}
