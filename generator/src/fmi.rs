//! The FMU's variable table (docs/generated-code.md), built once here and rendered both
//! into the generated Rust (`VARIABLES`) and into modelDescription.xml, so the two cannot
//! disagree.

use hangoff_linear::{INPUT_NAMES, INPUT_UNITS};
use serde::Serialize;

use crate::model::Model;

/// First value reference of each group (a contract with the FMU runtime).
pub const VR_INPUTS: u32 = 0;
pub const VR_OUTPUTS: u32 = 100;
pub const VR_PARAMETERS: u32 = 1000;
pub const VR_DAMPING_MODEL: u32 = 2000;
pub const VR_INTEGRATOR: u32 = 2001;
/// The switching-model options of issue 7 (docs/hybrid.md), next to the other selectors.
pub const VR_SLACK: u32 = 2002;
pub const VR_FRICTION: u32 = 2003;
pub const VR_EVENT_TOLERANCE: u32 = 2004;
pub const VR_PEAK_TOLERANCE: u32 = 2005;
pub const VR_SHEAVE_INERTIA: u32 = 2006;
pub const VR_FRICTION_CHORD: u32 = 2007;
/// Default of `event_tolerance` [s] and `peak_tolerance` [N] (`HybridOptions::default`).
pub const DEFAULT_EVENT_TOLERANCE: f64 = 1e-6;
pub const DEFAULT_PEAK_TOLERANCE: f64 = 100.0;

const INPUT_DESCRIPTIONS: [&str; 9] = [
    "surge of the ship's centre of gravity (x forward)",
    "heave of the ship's centre of gravity (z up)",
    "pitch of the ship, right-handed about +y (positive bow down)",
    "surge velocity",
    "heave velocity",
    "pitch rate",
    "surge acceleration",
    "heave acceleration",
    "pitch acceleration",
];

#[derive(Debug, Clone, Serialize)]
pub struct FmiVariable {
    pub name: String,
    pub vr: u32,
    /// "input", "output" or "parameter".
    pub causality: &'static str,
    /// "continuous", "discrete" (Integer and Boolean outputs) or "fixed".
    pub variability: &'static str,
    /// "Real", "Integer" or "Boolean".
    pub var_type: &'static str,
    /// Start value as modelDescription.xml writes it, when the variable has one: an exact
    /// decimal literal, or `true`/`false` for a Boolean.
    pub start: Option<String>,
    pub unit: String,
    pub description: String,
    /// 1-based position in ModelVariables (for ModelStructure).
    pub index: usize,
    /// The declared range (`min`/`max`, inclusive, as exact decimal literals) of a
    /// parameter whose values are restricted ([`hangoff_linear::ParameterKind::bounds`]);
    /// strict ends are refused by the FMU at the bound itself.
    pub min: Option<String>,
    pub max: Option<String>,
}

/// The variable table of a model with the given parameter start values and default
/// damping model index.
pub fn variables(model: &Model, values: &[f64], damping_index: usize) -> Vec<FmiVariable> {
    let mut v = Vec::new();
    let mut push = |name: String, vr, causality, variability, var_type, start: Option<String>, unit: &str, description: String| {
        let index = v.len() + 1;
        v.push(FmiVariable { name, vr, causality, variability, var_type, start, unit: unit.into(), description, index, min: None, max: None });
    };
    for (i, name) in INPUT_NAMES.iter().enumerate() {
        push(name.to_string(), VR_INPUTS + i as u32, "input", "continuous", "Real", Some("0.0".into()), INPUT_UNITS[i], INPUT_DESCRIPTIONS[i].into());
    }
    let mut vr = VR_OUTPUTS;
    for c in model.cables.iter().filter(|c| c.load_cell.is_some()) {
        push(
            format!("load_cell_{}", c.name),
            vr,
            "output",
            "continuous",
            "Real",
            None,
            "N",
            format!("tension measured by the load cell of cable {} (positive in tension)", c.name),
        );
        vr += 1;
    }
    let parts: Vec<String> =
        model.cables.iter().filter(|c| c.load_cell.is_some()).map(|c| format!("{} x load_cell_{}", c.parts(), c.name)).collect();
    push("total_force".into(), vr, "output", "continuous", "Real", None, "N", format!("total hang-off force as the logger reports it: {}", parts.join(" + ")));
    push("phi".into(), vr + 1, "output", "continuous", "Real", None, "rad", "stinger rotation about +y (absolute)".into());
    push("min_tension".into(), vr + 2, "output", "continuous", "Real", None, "N", "smallest tension of all rope segments (0 for a slack one when slack is on)".into());
    push(
        "peak_tension".into(),
        vr + 3,
        "output",
        "continuous",
        "Real",
        None,
        "N",
        "largest rope segment tension since the previous communication point (slack or friction on); the largest at this communication point otherwise".into(),
    );
    push("slack_segments".into(), vr + 4, "output", "discrete", "Integer", None, "", "number of slack rope segments now (0 unless slack is on)".into());
    push("any_slack".into(), vr + 5, "output", "discrete", "Boolean", None, "", "true when any rope segment is slack now".into());
    let dry = model.buoyant_parts().is_empty();
    for (i, p) in model.parameters.iter().enumerate() {
        let mut description = if p.description.is_empty() { format!("parameter {}", p.name) } else { p.description.clone() };
        if dry && [crate::validate::WATER_LEVEL, crate::validate::WATER_DENSITY].contains(&p.name.as_str()) {
            // Said where an importer sees it: setting these changes nothing for this vessel.
            description.push_str(" (no effect here: no part of this stinger declares a displaced volume)");
        }
        push(p.name.clone(), VR_PARAMETERS + i as u32, "parameter", "fixed", "Real", Some(crate::poly::format_number(values[i])), &p.unit, description);
    }
    let names: Vec<String> =
        model.damping.available().iter().enumerate().map(|(i, k)| format!("{i} = {}", k.name())).collect();
    push(
        "damping_model".into(),
        VR_DAMPING_MODEL,
        "parameter",
        "fixed",
        "Integer",
        Some(damping_index.to_string()),
        "",
        format!("damping model: {}", names.join(", ")),
    );
    push(
        "integrator".into(),
        VR_INTEGRATOR,
        "parameter",
        "fixed",
        "Integer",
        Some("0".into()),
        "",
        "0 = automatic (modal when the damping is classical), 1 = direct (physical DOFs), 2 = modal".into(),
    );
    push(
        "slack".into(),
        VR_SLACK,
        "parameter",
        "fixed",
        "Boolean",
        Some("false".into()),
        "",
        "slack ropes: false = off (linear model, ropes may push), true = on (a segment carries max(0, k du); switching model of docs/hybrid.md; its sheaves are quasi-static unless sheave_inertia is on, and quasi-static sheaves change the outputs slightly even while every rope is taut)".into(),
    );
    push(
        "friction".into(),
        VR_FRICTION,
        "parameter",
        "fixed",
        "Boolean",
        Some("false".into()),
        "",
        "Coulomb bearing friction with sticking: false = off, true = on (friction_coefficient, bore_diameter; switching model of docs/hybrid.md)".into(),
    );
    push(
        "event_tolerance".into(),
        VR_EVENT_TOLERANCE,
        "parameter",
        "fixed",
        "Real",
        Some(crate::poly::format_number(DEFAULT_EVENT_TOLERANCE)),
        "s",
        "time to which each switch (slack, taut, stick, slip) is located when slack or friction is on (from 1e-9 to 0.01)".into(),
    );
    push(
        "peak_tolerance".into(),
        VR_PEAK_TOLERANCE,
        "parameter",
        "fixed",
        "Real",
        Some(crate::poly::format_number(DEFAULT_PEAK_TOLERANCE)),
        "N",
        "accuracy of peak_tension between communication points when slack or friction is on (positive)".into(),
    );
    push(
        "sheave_inertia".into(),
        VR_SHEAVE_INERTIA,
        "parameter",
        "fixed",
        "Boolean",
        Some("false".into()),
        "",
        "with slack or friction on: false = quasi-static sheaves (in moment balance, only the stinger dynamic; fast), true = every sheave with its own inertia (the full switching model; slow, for small reevings and checks; docs/hybrid.md)".into(),
    );
    push(
        "friction_chord".into(),
        VR_FRICTION_CHORD,
        "parameter",
        "fixed",
        "Boolean",
        Some("false".into()),
        "",
        "with friction on and quasi-static sheaves: false = every stick and slip of every bearing located exactly, true = the chord mode (a rope slipping all over that turns goes linearly in psi to slipping all over the other way, exact at both ends; many times faster at roller-bearing friction, approximate in between; docs/hybrid.md)".into(),
    );
    // The declared ranges, so that an importer can check a value before the run.
    let literal = |x: f64| Some(crate::poly::format_number(x));
    for var in &mut v {
        let (min, max) = if let Some(p) = model.parameters.iter().find(|p| p.name == var.name && var.causality == "parameter") {
            p.kind.bounds()
        } else {
            match var.vr {
                VR_DAMPING_MODEL => (Some(0.0), Some((names.len() - 1) as f64)),
                VR_INTEGRATOR => (Some(0.0), Some(2.0)),
                VR_EVENT_TOLERANCE => (Some(hangoff_linear::hybrid::MIN_TIME_TOLERANCE), Some(hangoff_linear::hybrid::MAX_TIME_TOLERANCE)),
                VR_PEAK_TOLERANCE => (Some(0.0), None),
                _ => (None, None),
            }
        };
        let integer = |x: f64| Some(format!("{}", x as i64));
        let text = |x: f64| if var.var_type == "Integer" { integer(x) } else { literal(x) };
        (var.min, var.max) = (min.and_then(text), max.and_then(text));
    }
    v
}
