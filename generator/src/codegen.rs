//! Code generation through tera: the model's Rust source for the FMU
//! (`templates/hangoff_model.rs.tera`, contract in docs/generated-code.md) and its
//! modelDescription.xml (`modelDescription/modelDescription.xml.tera`).

use std::path::{Path, PathBuf};

use serde::Serialize;
use sha2::{Digest, Sha256};

use crate::energy::SymbolicRow;
use crate::fmi::{self, FmiVariable};
use crate::model::{ParameterKind, ParameterSet};
use crate::poly::Poly;
use crate::{GeneratorError, Reeving};

const MODEL_TEMPLATE: &str = include_str!("../templates/hangoff_model.rs.tera");
const MODEL_DESCRIPTION_TEMPLATE: &str = include_str!("../../modelDescription/modelDescription.xml.tera");

/// A fingerprint of the code an FMU is made of (the FMU runtime, the propagators, the
/// generator and the templates; `build.rs`), 16 hex digits.
pub const CODE_FINGERPRINT: &str = env!("HANGOFF_FMU_CODE_FINGERPRINT");

/// The GUID of a model: derived from the reeving file's hash, the parameter set and the
/// code the FMU is built from ([`CODE_FINGERPRINT`]), so it changes whenever the file, the
/// chosen set or that code does.
pub fn guid(sha256: &str, set: Option<&str>) -> String {
    let h = Sha256::digest(format!("hangoff-fmu:{sha256}:{}:{CODE_FINGERPRINT}", set.unwrap_or("")).as_bytes());
    let hex: String = h.iter().take(16).map(|b| format!("{b:02x}")).collect();
    format!("{{{}-{}-{}-{}-{}}}", &hex[0..8], &hex[8..12], &hex[12..16], &hex[16..20], &hex[20..32])
}

/// The Rust literal of a start value of the variable table (`Variable::start` is an f64;
/// a Boolean's is 0 or 1).
fn start_literal(xml: &str) -> String {
    match xml {
        "false" => "Some(0_f64)".into(),
        "true" => "Some(1_f64)".into(),
        number => format!("Some({number}_f64)"),
    }
}

#[derive(Serialize)]
struct Entry {
    i: usize,
    j: usize,
    expr: String,
    comment: String,
}

#[derive(Serialize)]
struct RowContext {
    name: String,
    q: Vec<Entry>,
    u: Vec<Entry>,
    rope_qd: Vec<Entry>,
    rope_u: Vec<Entry>,
}

#[derive(Serialize)]
struct RowGroup {
    fn_name: &'static str,
    doc: &'static str,
    rows: Vec<RowContext>,
}

#[derive(Serialize)]
struct ParamContext {
    const_name: String,
    name_lit: String,
    unit_lit: String,
    description_lit: String,
    start: String,
    kind: String,
}

#[derive(Serialize)]
struct VarContext {
    name_lit: String,
    vr: u32,
    causality: &'static str,
    variability: &'static str,
    var_type: &'static str,
    start: String,
    unit_lit: String,
    description_lit: String,
}

/// Rust identifier of a parameter's index constant: `K3_1` -> `P_K3_1`.
pub fn const_name(name: &str) -> String {
    format!("P_{}", name.to_ascii_uppercase())
}

struct Names {
    dofs: Vec<String>,
    params: Vec<String>,
}

const INPUT_LABELS: [&str; 9] = [
    "surge", "heave", "pitch", "surge_vel", "heave_vel", "pitch_vel", "surge_acc", "heave_acc", "pitch_acc",
];

impl Names {
    fn expr(&self, p: &Poly) -> String {
        p.render(&|i| format!("p[{}]", const_name(&self.params[i])), " * ")
    }

    fn sym(&self, m: &[Vec<Poly>]) -> Vec<Entry> {
        let mut v = Vec::new();
        for (i, row) in m.iter().enumerate() {
            for (j, e) in row.iter().enumerate().skip(i) {
                if !e.is_zero() {
                    v.push(Entry { i, j, expr: self.expr(e), comment: format!("{}, {}", self.dofs[i], self.dofs[j]) });
                }
            }
        }
        v
    }

    fn rect(&self, m: &[Vec<Poly>]) -> Vec<Entry> {
        let mut v = Vec::new();
        for (i, row) in m.iter().enumerate() {
            for (j, e) in row.iter().enumerate() {
                if !e.is_zero() {
                    v.push(Entry { i, j, expr: self.expr(e), comment: format!("{} <- {}", self.dofs[i], INPUT_LABELS[j]) });
                }
            }
        }
        v
    }

    fn vector(&self, xs: &[Poly], label: &dyn Fn(usize) -> String) -> Vec<Entry> {
        xs.iter()
            .enumerate()
            .filter(|(_, e)| !e.is_zero())
            .map(|(i, e)| Entry { i, j: 0, expr: self.expr(e), comment: label(i) })
            .collect()
    }

    fn rows(&self, base: &[SymbolicRow], rope: Option<&Vec<SymbolicRow>>) -> Vec<RowContext> {
        base.iter()
            .enumerate()
            .map(|(k, r)| {
                let dof = |i: usize| self.dofs[i].clone();
                let inp = |i: usize| INPUT_LABELS[i].to_string();
                let extra = rope.map(|e| &e[k]);
                RowContext {
                    name: r.name.clone(),
                    q: self.vector(&r.q, &dof),
                    u: self.vector(&r.u, &inp),
                    rope_qd: extra.map(|e| self.vector(&e.qd, &dof)).unwrap_or_default(),
                    rope_u: extra.map(|e| self.vector(&e.u, &inp)).unwrap_or_default(),
                }
            })
            .collect()
    }
}

fn kind_name(k: ParameterKind) -> String {
    match k {
        ParameterKind::Positive => "Positive".into(),
        ParameterKind::NonNegative => "NonNegative".into(),
        ParameterKind::Fraction => "Fraction".into(),
        ParameterKind::WaterLevel { hinge_z } => format!("WaterLevel {{ hinge_z: {} }}", float_lit(hinge_z)),
        ParameterKind::FrictionCoefficient => "FrictionCoefficient".into(),
        ParameterKind::BoreDiameter { sheave_diameter } => format!("BoreDiameter {{ sheave_diameter: {} }}", float_lit(sheave_diameter)),
    }
}

/// A finite f64 as a Rust literal that reads back to the same bits (`{:?}` is the shortest
/// round-tripping form and always has a `.` or an exponent).
fn float_lit(x: f64) -> String {
    format!("{x:?}")
}

fn point_lit(p: [f64; 2]) -> String {
    format!("[{}, {}]", float_lit(p[0]), float_lit(p[1]))
}

/// `s` with every control character shown as `?`: for the reeving file's path (the one
/// text in generated comments that validation does not see) in a comment.
fn without_controls(s: &str) -> String {
    s.chars().map(|c| if c.is_control() { '?' } else { c }).collect()
}

/// Text for inside an XML comment, which may not hold `--` (nor end in `-`): a reeving
/// path or set name like `my--vessel` would make the whole modelDescription invalid XML.
/// Dashes are spaced apart there; the comment only informs.
fn xml_comment(s: &str) -> String {
    let mut out = xml_escape(&without_controls(s));
    while out.contains("--") {
        out = out.replace("--", "- -");
    }
    if out.ends_with('-') {
        out.push(' ');
    }
    out
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Base SI exponents of the units this project uses, for UnitDefinitions.
fn base_unit(name: &str) -> Option<&'static str> {
    Some(match name {
        "m" => r#"m="1""#,
        "rad" => r#"rad="1""#,
        "m/s" => r#"m="1" s="-1""#,
        "rad/s" => r#"rad="1" s="-1""#,
        "m/s2" => r#"m="1" s="-2""#,
        "rad/s2" => r#"rad="1" s="-2""#,
        "N" => r#"kg="1" m="1" s="-2""#,
        "kg" => r#"kg="1""#,
        "kg/m3" => r#"kg="1" m="-3""#,
        "N/m" => r#"kg="1" s="-2""#,
        "N.m" => r#"kg="1" m="2" s="-2""#,
        "kg.m2" => r#"kg="1" m="2""#,
        "N.m.s/rad" => r#"kg="1" m="2" s="-1" rad="-1""#,
        "N.s/m" => r#"kg="1" s="-1""#,
        "N/m2" | "Pa" => r#"kg="1" m="-1" s="-2""#,
        "m2" => r#"m="2""#,
        "s" => r#"s="1""#,
        "1/s" => r#"s="-1""#,
        "1" => r#"factor="1""#,
        _ => return None,
    })
}

/// Generated sources for one reeving file and parameter set.
#[derive(Debug, Clone)]
pub struct GeneratedFmuSources {
    pub model_identifier: String,
    pub guid: String,
    /// `hangoff_model.rs`
    pub rust: String,
    /// `modelDescription.xml`
    pub model_description: String,
    /// The readable equations of motion (for the FMU's documentation folder).
    pub equations: String,
}

impl Reeving {
    /// The FMI variable table for a parameter set.
    pub fn fmi_variables(&self, set: Option<&ParameterSet>) -> Vec<FmiVariable> {
        let values = self.model.parameter_values(set);
        let kinds = self.model.damping.available();
        let damping = kinds.iter().position(|k| *k == self.model.damping_for(set)).unwrap_or(0);
        fmi::variables(&self.model, &values, damping)
    }

    /// Render the model's Rust source and modelDescription.xml.
    pub fn generate(&self, set: Option<&ParameterSet>) -> Result<GeneratedFmuSources, GeneratorError> {
        let m = &self.model;
        let eq = &self.equations;
        let names = Names { dofs: m.dof_names(), params: m.parameters.iter().map(|p| p.name.clone()).collect() };
        let set_name = set.map(|s| s.name.clone());
        let guid = guid(&m.sha256, set_name.as_deref());
        let values = m.parameter_values(set);
        let variables = self.fmi_variables(set);
        let kinds = m.damping.available();
        let default_damping = kinds.iter().position(|k| *k == m.damping_for(set)).unwrap_or(0);
        let lit = |s: &str| format!("{s:?}");
        let file = m.file.display().to_string();

        let mut ctx = tera::Context::new();
        ctx.insert("version", env!("CARGO_PKG_VERSION"));
        // The path goes into a `//` comment too: a line end in it would end the comment.
        ctx.insert("file", &without_controls(&file));
        ctx.insert("file_lit", &lit(&file));
        ctx.insert("sha256", &m.sha256);
        ctx.insert("set", &set_name);
        ctx.insert("set_lit", &lit(set_name.as_deref().unwrap_or("")));
        ctx.insert("name_lit", &lit(&m.name));
        ctx.insert("identifier", &m.model_identifier());
        ctx.insert("guid", &guid);
        ctx.insert("n", &m.n_dof());
        ctx.insert("dofs", &names.dofs);
        ctx.insert("dof_list", &names.dofs.join(", "));
        let params: Vec<ParamContext> = m
            .parameters
            .iter()
            .zip(&values)
            .map(|(p, v)| ParamContext {
                const_name: const_name(&p.name),
                name_lit: lit(&p.name),
                unit_lit: lit(&p.unit),
                description_lit: lit(&p.description),
                start: crate::poly::format_number(*v),
                kind: kind_name(p.kind),
            })
            .collect();
        ctx.insert("params", &params);
        ctx.insert("damping_models", &kinds.iter().map(|k| k.name()).collect::<Vec<_>>());
        ctx.insert("default_damping", &default_damping);
        ctx.insert("outputs", &eq.outputs.iter().map(|o| serde_json::json!({"name": o.name})).collect::<Vec<_>>());
        let vars: Vec<VarContext> = variables
            .iter()
            .map(|v| VarContext {
                name_lit: lit(&v.name),
                vr: v.vr,
                causality: match v.causality {
                    "input" => "Input",
                    "output" => "Output",
                    _ => "Parameter",
                },
                variability: match v.variability {
                    "fixed" => "Fixed",
                    "discrete" => "Discrete",
                    _ => "Continuous",
                },
                var_type: match v.var_type {
                    "Integer" => "Integer",
                    "Boolean" => "Boolean",
                    _ => "Real",
                },
                start: v.start.as_deref().map_or("None".into(), start_literal),
                unit_lit: lit(&v.unit),
                description_lit: lit(&v.description),
            })
            .collect();
        ctx.insert("variables", &vars);
        ctx.insert("mass", &names.sym(&eq.mass));
        ctx.insert("stiffness", &names.sym(&eq.stiffness));
        let dof = |i: usize| names.dofs[i].clone();
        ctx.insert("gravity", &names.vector(&eq.gravity, &dof));
        ctx.insert("input", &names.rect(&eq.input));
        ctx.insert("rope_input", &eq.rope_input.as_ref().map(|r| names.rect(r)));
        let groups = vec![
            RowGroup {
                fn_name: "outputs",
                doc: "Contract outputs [N]: each load-cell tension, then the total hang-off force.",
                rows: names.rows(&eq.outputs, eq.rope_outputs.as_ref()),
            },
            RowGroup {
                fn_name: "segments",
                doc: "Tension of every rope segment [N], cable by cable from its first terminal.",
                rows: names.rows(&eq.segments, eq.rope_segments.as_ref()),
            },
        ];
        ctx.insert("row_groups", &groups);
        // Data of the options outside the linear equations: rope segments and sheave
        // contacts (slack, bearing friction), displacing parts (static buoyancy).
        let segment_names: Vec<String> = eq.segments.iter().map(|r| r.name.clone()).collect();
        let stiffness_exprs: Vec<serde_json::Value> = m
            .cables
            .iter()
            .flat_map(|c| c.segments.iter())
            .zip(&segment_names)
            .map(|(seg, name)| serde_json::json!({"expr": names.expr(&seg.stiffness), "name": name}))
            .collect();
        ctx.insert("segment_stiffness", &stiffness_exprs);
        let contacts: Vec<serde_json::Value> = m
            .sheave_contacts()
            .iter()
            .map(|c| {
                serde_json::json!({
                    "dof": c.dof,
                    "a": c.segments[0],
                    "b": c.segments[1],
                    "wrap": float_lit(c.wrap_angle),
                    "radius": float_lit(c.radius),
                    "comment": format!("{}: {} -> {}", names.dofs[c.dof], segment_names[c.segments[0]], segment_names[c.segments[1]]),
                })
            })
            .collect();
        ctx.insert("sheave_contacts", &contacts);
        ctx.insert("hinge", &point_lit(m.hinge));
        let buoyant: Vec<serde_json::Value> = m
            .buoyant_parts()
            .iter()
            .map(|b| {
                let shape = match b.shape {
                    hangoff_linear::BuoyantShape::Rod { from, to, volume_per_m } => format!(
                        "BuoyantShape::Rod {{ from: {}, to: {}, volume_per_m: {} }}",
                        point_lit(from),
                        point_lit(to),
                        float_lit(volume_per_m)
                    ),
                    hangoff_linear::BuoyantShape::Point { at, volume } => {
                        format!("BuoyantShape::Point {{ at: {}, volume: {} }}", point_lit(at), float_lit(volume))
                    }
                };
                serde_json::json!({"name_lit": lit(&b.name), "shape": shape})
            })
            .collect();
        ctx.insert("buoyant_parts", &buoyant);
        ctx.insert("p_g", &const_name(crate::validate::GRAVITY));
        ctx.insert("p_friction_coefficient", &const_name(crate::validate::FRICTION_COEFFICIENT));
        ctx.insert("p_bore_diameter", &const_name(crate::validate::BORE_DIAMETER));
        ctx.insert("p_water_level", &const_name(crate::validate::WATER_LEVEL));
        ctx.insert("p_water_density", &const_name(crate::validate::WATER_DENSITY));
        ctx.insert("viscous", &eq.viscous.as_ref().map(|d| names.sym(d)));
        ctx.insert("rope_damping", &eq.rope_damping.as_ref().map(|d| names.sym(d)));
        let modal = m.damping.modal.as_ref().map(|ranges| {
            ranges
                .iter()
                .map(|r| {
                    serde_json::json!({
                        "first": r.first,
                        "last": r.last.map_or("None".to_string(), |l| format!("Some({l})")),
                        "expr": names.expr(&r.zeta),
                    })
                })
                .collect::<Vec<_>>()
        });
        ctx.insert("modal", &modal);
        ctx.insert(
            "rayleigh",
            &m.damping.rayleigh.as_ref().map(|(a, b)| serde_json::json!({"a": names.expr(a), "b": names.expr(b)})),
        );
        let rust = tera::Tera::one_off(MODEL_TEMPLATE, &ctx, false).map_err(|e| GeneratorError::Template(format!("{e:?}")))?;

        // modelDescription.xml
        let mut units: Vec<String> = variables.iter().map(|v| v.unit.clone()).filter(|u| !u.is_empty()).collect();
        units.sort();
        units.dedup();
        let mut x = tera::Context::new();
        x.insert("version", env!("CARGO_PKG_VERSION"));
        x.insert("file", &xml_comment(&file));
        x.insert("sha256", &m.sha256);
        x.insert("set", &set_name.as_deref().map(xml_comment));
        x.insert("model_name", &xml_escape(&m.name));
        x.insert("guid", &guid);
        x.insert("identifier", &m.model_identifier());
        x.insert("description", &xml_escape(&m.description));
        x.insert(
            "units",
            &units
                .iter()
                .map(|u| serde_json::json!({"name": xml_escape(u), "base": base_unit(u)}))
                .collect::<Vec<_>>(),
        );
        let xml_vars: Vec<FmiVariable> = variables
            .iter()
            .map(|v| FmiVariable {
                name: xml_escape(&v.name),
                description: xml_escape(&v.description),
                unit: xml_escape(&v.unit),
                ..v.clone()
            })
            .collect();
        x.insert("variables", &xml_vars);
        x.insert("outputs", &xml_vars.iter().filter(|v| v.causality == "output").collect::<Vec<_>>());
        let model_description = tera::Tera::one_off(MODEL_DESCRIPTION_TEMPLATE, &x, false)
            .map_err(|e| GeneratorError::Template(format!("{e:?}")))?;

        Ok(GeneratedFmuSources {
            model_identifier: m.model_identifier(),
            guid,
            rust,
            model_description,
            equations: crate::equations::render(self, set),
        })
    }
}

/// Generate the FMU sources for `reeving_path` (and parameter set `set`) into `out_dir`:
/// `hangoff_model.rs`, `modelDescription.xml` and `equations.txt`. This is what the FMU's
/// build.rs calls.
pub fn generate_fmu_sources(
    reeving_path: &Path,
    set: Option<&str>,
    out_dir: &Path,
) -> Result<GeneratedFmuSources, GeneratorError> {
    let reeving = Reeving::load(reeving_path)?;
    let set = reeving.set(set)?;
    let sources = reeving.generate(set)?;
    let write = |name: &str, text: &str| {
        let path: PathBuf = out_dir.join(name);
        std::fs::write(&path, text).map_err(|source| GeneratorError::Write { path, source })
    };
    write("hangoff_model.rs", &sources.rust)?;
    write("modelDescription.xml", &sources.model_description)?;
    write("equations.txt", &sources.equations)?;
    Ok(sources)
}

#[cfg(test)]
mod tests {
    #[test]
    fn comment_text_never_holds_a_double_dash() {
        for (raw, want) in [("a--b", "a- -b"), ("a---b", "a- - -b"), ("set-", "set- "), ("x<&>", "x&lt;&amp;&gt;"), ("plain", "plain")] {
            let got = super::xml_comment(raw);
            assert_eq!(got, want);
            assert!(!got.contains("--") && !got.ends_with('-'));
        }
    }
}
