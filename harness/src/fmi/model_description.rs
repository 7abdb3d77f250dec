//! Typed view of an FMI 2.0 `modelDescription.xml`, parsed with quick-xml.
//!
//! The parser builds a small element tree first (FMI 2.0 keeps all its data in attributes),
//! then reads it into the structs below, checking what the harness relies on: the FMI
//! version, the co-simulation element, unique variable names, value references, type
//! references and 1-based ModelStructure indices. Every error carries the line it is about.

use std::collections::HashMap;
use std::path::Path;
use std::str::FromStr;

use quick_xml::events::{BytesStart, Event};
use quick_xml::reader::Reader;
use serde::Serialize;

use super::error::{FmiError, Result};

/// The parsed model description. Field names follow the FMI attributes in snake case.
#[derive(Debug, Clone, Serialize)]
pub struct ModelDescription {
    /// Always "2.0": other versions are refused while parsing.
    pub fmi_version: String,
    pub model_name: String,
    pub guid: String,
    pub description: Option<String>,
    pub author: Option<String>,
    pub version: Option<String>,
    pub copyright: Option<String>,
    pub license: Option<String>,
    pub generation_tool: Option<String>,
    pub generation_date_and_time: Option<String>,
    /// "flat" (default) or "structured".
    pub variable_naming_convention: String,
    pub number_of_event_indicators: Option<u32>,
    pub co_simulation: CoSimulation,
    /// Whether the FMU also declares Model Exchange (the harness does not use it).
    pub model_exchange: bool,
    pub unit_definitions: Vec<Unit>,
    pub type_definitions: Vec<SimpleType>,
    pub log_categories: Vec<LogCategory>,
    pub default_experiment: Option<DefaultExperiment>,
    /// In document order: `ModelStructure` index `i` (1-based) is `model_variables[i - 1]`.
    pub model_variables: Vec<ScalarVariable>,
    pub model_structure: ModelStructure,
    #[serde(skip)]
    by_name: HashMap<String, usize>,
}

/// The `<CoSimulation>` element: the binary's name and its capability flags (FMI defaults
/// apply to absent attributes: false, and 0 for the derivative order).
#[derive(Debug, Clone, Serialize)]
pub struct CoSimulation {
    /// File name (without extension) of the binary and prefix of nothing in FMI 2.0 binaries.
    pub model_identifier: String,
    pub needs_execution_tool: bool,
    pub can_handle_variable_communication_step_size: bool,
    pub can_interpolate_inputs: bool,
    pub max_output_derivative_order: u32,
    pub can_run_asynchronuously: bool,
    pub can_be_instantiated_only_once_per_process: bool,
    pub can_not_use_memory_management_functions: bool,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivative: bool,
    pub source_files: Vec<String>,
}

/// A unit of `UnitDefinitions`: value in `base_unit` = factor * value + offset.
#[derive(Debug, Clone, Serialize)]
pub struct Unit {
    pub name: String,
    pub base_unit: Option<BaseUnit>,
    pub display_units: Vec<DisplayUnit>,
}

/// Exponents of the SI base units plus factor and offset to them.
#[derive(Debug, Clone, Serialize)]
pub struct BaseUnit {
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    #[serde(rename = "A")]
    pub a: i32,
    #[serde(rename = "K")]
    pub k: i32,
    pub mol: i32,
    pub cd: i32,
    pub rad: i32,
    pub factor: f64,
    pub offset: f64,
}

/// Display unit: display value = factor * value + offset.
#[derive(Debug, Clone, Serialize)]
pub struct DisplayUnit {
    pub name: String,
    pub factor: f64,
    pub offset: f64,
}

/// A `<SimpleType>` of `TypeDefinitions`, referred to by variables' `declaredType`.
#[derive(Debug, Clone, Serialize)]
pub struct SimpleType {
    pub name: String,
    pub description: Option<String>,
    pub kind: SimpleTypeKind,
}

#[derive(Debug, Clone, Serialize)]
#[serde(tag = "type")]
pub enum SimpleTypeKind {
    Real {
        quantity: Option<String>,
        unit: Option<String>,
        display_unit: Option<String>,
        relative_quantity: bool,
        min: Option<f64>,
        max: Option<f64>,
        nominal: Option<f64>,
        unbounded: bool,
    },
    Integer {
        quantity: Option<String>,
        min: Option<i32>,
        max: Option<i32>,
    },
    Boolean,
    String,
    Enumeration {
        quantity: Option<String>,
        items: Vec<EnumerationItem>,
    },
}

#[derive(Debug, Clone, Serialize)]
pub struct EnumerationItem {
    pub name: String,
    pub value: i32,
    pub description: Option<String>,
}

#[derive(Debug, Clone, Serialize)]
pub struct LogCategory {
    pub name: String,
    pub description: Option<String>,
}

/// `<DefaultExperiment>`: times in seconds of model time.
#[derive(Debug, Clone, Default, Serialize)]
pub struct DefaultExperiment {
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
    pub step_size: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "camelCase")]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "camelCase")]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "camelCase")]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

/// The fmi2 function family a variable is read and written with (Enumeration uses Integer).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum BaseType {
    Real,
    Integer,
    Boolean,
    String,
}

/// One `<ScalarVariable>`.
#[derive(Debug, Clone, Serialize)]
pub struct ScalarVariable {
    pub name: String,
    pub value_reference: u32,
    pub description: Option<String>,
    pub causality: Causality,
    pub variability: Variability,
    /// As written; see [`ScalarVariable::effective_initial`] for the FMI default.
    pub initial: Option<Initial>,
    pub can_handle_multiple_set_per_time_instant: Option<bool>,
    #[serde(rename = "type")]
    pub kind: VariableKind,
    /// Line of modelDescription.xml where the variable is declared.
    pub line: usize,
}

/// The type element of a variable with its attributes.
#[derive(Debug, Clone, Serialize)]
#[serde(tag = "type")]
pub enum VariableKind {
    Real {
        declared_type: Option<String>,
        quantity: Option<String>,
        unit: Option<String>,
        display_unit: Option<String>,
        relative_quantity: bool,
        min: Option<f64>,
        max: Option<f64>,
        nominal: Option<f64>,
        unbounded: bool,
        start: Option<f64>,
        /// 1-based index of the variable this one is the derivative of.
        derivative: Option<usize>,
        reinit: bool,
    },
    Integer {
        declared_type: Option<String>,
        quantity: Option<String>,
        min: Option<i32>,
        max: Option<i32>,
        start: Option<i32>,
    },
    Boolean {
        declared_type: Option<String>,
        start: Option<bool>,
    },
    String {
        declared_type: Option<String>,
        start: Option<String>,
    },
    Enumeration {
        declared_type: String,
        quantity: Option<String>,
        min: Option<i32>,
        max: Option<i32>,
        start: Option<i32>,
    },
}

/// `<ModelStructure>`: each list refers to variables by 1-based index.
#[derive(Debug, Clone, Default, Serialize)]
pub struct ModelStructure {
    pub outputs: Vec<Unknown>,
    pub derivatives: Vec<Unknown>,
    pub initial_unknowns: Vec<Unknown>,
}

/// One `<Unknown>`: variable `index` (1-based) and what it depends on.
#[derive(Debug, Clone, Serialize)]
pub struct Unknown {
    pub index: usize,
    /// 1-based indices; `None` when the attribute is absent (depends on everything).
    pub dependencies: Option<Vec<usize>>,
    pub dependencies_kind: Option<Vec<DependencyKind>>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "camelCase")]
pub enum DependencyKind {
    Dependent,
    Constant,
    Fixed,
    Tunable,
    Discrete,
}

impl Causality {
    /// The FMI spelling ("parameter", "calculatedParameter", ...).
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
        }
    }
}

impl Variability {
    /// The FMI spelling ("constant", "fixed", ...).
    pub fn as_str(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

impl Initial {
    /// The FMI spelling ("exact", "approx", "calculated").
    pub fn as_str(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Approx => "approx",
            Initial::Calculated => "calculated",
        }
    }
}

impl ScalarVariable {
    /// The base type used with fmi2Get/Set (Enumeration is read as Integer).
    pub fn base_type(&self) -> BaseType {
        match self.kind {
            VariableKind::Real { .. } => BaseType::Real,
            VariableKind::Integer { .. } | VariableKind::Enumeration { .. } => BaseType::Integer,
            VariableKind::Boolean { .. } => BaseType::Boolean,
            VariableKind::String { .. } => BaseType::String,
        }
    }

    /// The type element's name: "Real", "Integer", "Boolean", "String" or "Enumeration".
    pub fn type_name(&self) -> &'static str {
        match self.kind {
            VariableKind::Real { .. } => "Real",
            VariableKind::Integer { .. } => "Integer",
            VariableKind::Boolean { .. } => "Boolean",
            VariableKind::String { .. } => "String",
            VariableKind::Enumeration { .. } => "Enumeration",
        }
    }

    pub fn declared_type(&self) -> Option<&str> {
        match &self.kind {
            VariableKind::Real { declared_type, .. }
            | VariableKind::Integer { declared_type, .. }
            | VariableKind::Boolean { declared_type, .. }
            | VariableKind::String { declared_type, .. } => declared_type.as_deref(),
            VariableKind::Enumeration { declared_type, .. } => Some(declared_type),
        }
    }

    /// `initial` as written, or the default FMI 2.0 gives for the causality and variability
    /// (`None` for inputs and the independent variable, which have no `initial`).
    pub fn effective_initial(&self) -> Option<Initial> {
        if self.initial.is_some() {
            return self.initial;
        }
        match (self.causality, self.variability) {
            (Causality::Parameter, _) => Some(Initial::Exact),
            (Causality::CalculatedParameter, _) => Some(Initial::Calculated),
            (Causality::Input, _) | (Causality::Independent, _) => None,
            (_, Variability::Constant) => Some(Initial::Exact),
            _ => Some(Initial::Calculated),
        }
    }

    /// The start value as text (empty when there is none), for tables.
    pub fn start_text(&self) -> String {
        match &self.kind {
            VariableKind::Real { start, .. } => start.map(|v| v.to_string()),
            VariableKind::Integer { start, .. } | VariableKind::Enumeration { start, .. } => start.map(|v| v.to_string()),
            VariableKind::Boolean { start, .. } => start.map(|v| v.to_string()),
            VariableKind::String { start, .. } => start.clone(),
        }
        .unwrap_or_default()
    }
}

impl ModelDescription {
    /// Reads and parses `modelDescription.xml` at `path`. `label` names the document in errors
    /// (e.g. "model.fmu/modelDescription.xml").
    pub fn from_file(path: &Path, label: &str) -> Result<ModelDescription> {
        let bytes = std::fs::read(path).map_err(|e| FmiError::ModelDescription {
            file: label.to_string(),
            line: 0,
            message: format!("cannot read the file: {e}"),
        })?;
        let text = match std::str::from_utf8(&bytes) {
            Ok(text) => text,
            Err(e) => {
                let line = 1 + bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count();
                return Err(FmiError::ModelDescription {
                    file: label.to_string(),
                    line,
                    message: "the document is not valid UTF-8".to_string(),
                });
            }
        };
        Self::parse(text, label)
    }

    /// Parses the text of a model description. `label` names the document in errors.
    pub fn parse(text: &str, label: &str) -> Result<ModelDescription> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let ctx = Ctx { file: label };
        let root = parse_tree(text, &ctx)?;
        read_model_description(&root, &ctx)
    }

    /// The variable called `name`.
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.by_name.get(name).map(|&i| &self.model_variables[i])
    }

    /// The variable at 1-based ModelStructure `index`.
    pub fn variable_by_index(&self, index: usize) -> Option<&ScalarVariable> {
        index.checked_sub(1).and_then(|i| self.model_variables.get(i))
    }

    /// Variables of one causality, in document order.
    pub fn variables_with(&self, causality: Causality) -> impl Iterator<Item = &ScalarVariable> {
        self.model_variables.iter().filter(move |v| v.causality == causality)
    }

    /// The variables declared as outputs, in document order.
    pub fn outputs(&self) -> impl Iterator<Item = &ScalarVariable> {
        self.variables_with(Causality::Output)
    }

    /// The variables declared as inputs, in document order.
    pub fn inputs(&self) -> impl Iterator<Item = &ScalarVariable> {
        self.variables_with(Causality::Input)
    }

    /// The unit of a Real variable: its own `unit`, else that of its declared type.
    pub fn unit_of<'a>(&'a self, variable: &'a ScalarVariable) -> Option<&'a str> {
        let VariableKind::Real { unit, declared_type, .. } = &variable.kind else {
            return None;
        };
        if let Some(unit) = unit {
            return Some(unit);
        }
        let declared = declared_type.as_deref()?;
        match &self.type_definitions.iter().find(|t| t.name == declared)?.kind {
            SimpleTypeKind::Real { unit, .. } => unit.as_deref(),
            _ => None,
        }
    }

    /// A comma-separated list of variable names with one causality, for error messages.
    pub fn names_with(&self, causality: Causality) -> String {
        let names: Vec<&str> = self.variables_with(causality).map(|v| v.name.as_str()).collect();
        if names.is_empty() {
            "none".to_string()
        } else {
            names.join(", ")
        }
    }
}

// ---------------------------------------------------------------------------------------
// XML to element tree

/// Deeper nesting than this is refused: FMI 2.0 needs five levels, and dropping a tree of
/// absurd depth would overflow the stack.
const MAX_DEPTH: usize = 32;

struct Ctx<'a> {
    file: &'a str,
}

impl Ctx<'_> {
    fn err(&self, line: usize, message: impl Into<String>) -> FmiError {
        FmiError::ModelDescription { file: self.file.to_string(), line, message: message.into() }
    }
}

#[derive(Debug)]
struct Element {
    name: String,
    attrs: Vec<(String, String)>,
    line: usize,
    children: Vec<Element>,
}

/// Byte offsets of line starts, to turn parser positions into 1-based line numbers.
struct Lines(Vec<usize>);

impl Lines {
    fn new(text: &str) -> Lines {
        Lines(std::iter::once(0).chain(text.match_indices('\n').map(|(i, _)| i + 1)).collect())
    }

    fn line(&self, offset: u64) -> usize {
        let offset = usize::try_from(offset).unwrap_or(usize::MAX);
        self.0.partition_point(|&start| start <= offset).max(1)
    }
}

fn parse_tree(text: &str, ctx: &Ctx) -> Result<Element> {
    let lines = Lines::new(text);
    let mut reader = Reader::from_str(text);
    let mut stack: Vec<Element> = Vec::new();
    let mut root: Option<Element> = None;
    loop {
        // Text events are not trimmed, so the position before a tag is exactly its '<'.
        let position = reader.buffer_position();
        let event = reader
            .read_event()
            .map_err(|e| ctx.err(lines.line(reader.error_position()), format!("malformed XML: {e}")))?;
        match event {
            Event::Start(start) => {
                if stack.len() >= MAX_DEPTH {
                    return Err(ctx.err(lines.line(position), format!("elements nested deeper than {MAX_DEPTH} levels")));
                }
                stack.push(element(&start, lines.line(position), ctx)?);
            }
            Event::Empty(start) => {
                let element = element(&start, lines.line(position), ctx)?;
                attach(element, &mut stack, &mut root, ctx)?;
            }
            Event::End(_) => {
                // quick-xml has already checked that the end tag matches the open one.
                let Some(element) = stack.pop() else {
                    return Err(ctx.err(lines.line(position), "closing tag without an opening tag"));
                };
                attach(element, &mut stack, &mut root, ctx)?;
            }
            Event::Text(text) if stack.is_empty() && !text.xml10_content().trim().is_empty() => {
                return Err(ctx.err(lines.line(position), "text outside the root element"));
            }
            Event::Eof => break,
            _ => {}
        }
    }
    if let Some(open) = stack.last() {
        return Err(ctx.err(lines.line(text.len() as u64), format!("element <{}> opened at line {} is never closed", open.name, open.line)));
    }
    root.ok_or_else(|| ctx.err(1, "the document has no root element"))
}

fn element(start: &BytesStart, line: usize, ctx: &Ctx) -> Result<Element> {
    let name = start.name().as_ref().to_string();
    let mut attrs = Vec::new();
    for attr in start.attributes() {
        let attr = attr.map_err(|e| ctx.err(line, format!("malformed attribute in <{name}>: {e}")))?;
        let value = attr
            .normalized_value(quick_xml::XmlVersion::Implicit1_0)
            .map_err(|e| ctx.err(line, format!("attribute '{}' of <{name}>: {e}", attr.key.as_ref())))?;
        attrs.push((attr.key.as_ref().to_string(), value.into_owned()));
    }
    Ok(Element { name, attrs, line, children: Vec::new() })
}

fn attach(element: Element, stack: &mut [Element], root: &mut Option<Element>, ctx: &Ctx) -> Result<()> {
    if let Some(parent) = stack.last_mut() {
        parent.children.push(element);
    } else if root.is_some() {
        return Err(ctx.err(element.line, format!("a second root element <{}>", element.name)));
    } else {
        *root = Some(element);
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Element tree to typed model description

impl Element {
    fn get(&self, key: &str) -> Option<&str> {
        self.attrs.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
    }

    fn string(&self, key: &str) -> Option<String> {
        self.get(key).map(str::to_string)
    }

    fn required<'a>(&'a self, key: &str, ctx: &Ctx) -> Result<&'a str> {
        self.get(key)
            .ok_or_else(|| ctx.err(self.line, format!("<{}> lacks the required attribute '{key}'", self.name)))
    }

    fn parsed<T: FromStr>(&self, key: &str, what: &str, ctx: &Ctx) -> Result<Option<T>> {
        match self.get(key) {
            None => Ok(None),
            Some(text) => text.trim().parse::<T>().map(Some).map_err(|_| {
                ctx.err(self.line, format!("attribute {key}=\"{text}\" of <{}> is not {what}", self.name))
            }),
        }
    }

    fn real(&self, key: &str, ctx: &Ctx) -> Result<Option<f64>> {
        // xs:double spells infinity "INF"; Rust's parser wants "inf".
        match self.get(key).map(str::trim) {
            Some("INF") => Ok(Some(f64::INFINITY)),
            Some("-INF") => Ok(Some(f64::NEG_INFINITY)),
            _ => self.parsed(key, "a real number", ctx),
        }
    }

    fn integer(&self, key: &str, ctx: &Ctx) -> Result<Option<i32>> {
        self.parsed(key, "a 32-bit integer", ctx)
    }

    fn boolean(&self, key: &str, ctx: &Ctx) -> Result<Option<bool>> {
        match self.get(key).map(str::trim) {
            None => Ok(None),
            Some("true") | Some("1") => Ok(Some(true)),
            Some("false") | Some("0") => Ok(Some(false)),
            Some(other) => Err(ctx.err(self.line, format!("attribute {key}=\"{other}\" of <{}> is not a boolean (true or false)", self.name))),
        }
    }

    fn flag(&self, key: &str, ctx: &Ctx) -> Result<bool> {
        Ok(self.boolean(key, ctx)?.unwrap_or(false))
    }

    fn child(&self, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.name == name)
    }

    fn children_named<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Element> {
        self.children.iter().filter(move |c| c.name == name)
    }
}

fn read_model_description(root: &Element, ctx: &Ctx) -> Result<ModelDescription> {
    if root.name != "fmiModelDescription" {
        return Err(ctx.err(root.line, format!("the root element is <{}>, not <fmiModelDescription>", root.name)));
    }
    let fmi_version = root.required("fmiVersion", ctx)?;
    if fmi_version.trim() != "2.0" {
        return Err(ctx.err(root.line, format!("fmiVersion is \"{fmi_version}\"; only FMI 2.0 co-simulation FMUs are supported")));
    }
    let Some(cs) = root.child("CoSimulation") else {
        let what = if root.child("ModelExchange").is_some() { "a Model Exchange FMU" } else { "neither co-simulation nor model exchange" };
        return Err(ctx.err(root.line, format!("the FMU is {what}: it has no <CoSimulation> element, and only FMI 2.0 co-simulation FMUs are supported")));
    };
    let co_simulation = read_co_simulation(cs, ctx)?;

    let unit_definitions = match root.child("UnitDefinitions") {
        Some(units) => units.children_named("Unit").map(|u| read_unit(u, ctx)).collect::<Result<_>>()?,
        None => Vec::new(),
    };
    let type_definitions: Vec<SimpleType> = match root.child("TypeDefinitions") {
        Some(types) => types.children_named("SimpleType").map(|t| read_simple_type(t, ctx)).collect::<Result<_>>()?,
        None => Vec::new(),
    };
    let log_categories = match root.child("LogCategories") {
        Some(cats) => cats
            .children_named("Category")
            .map(|c| Ok(LogCategory { name: c.required("name", ctx)?.to_string(), description: c.string("description") }))
            .collect::<Result<_>>()?,
        None => Vec::new(),
    };
    let default_experiment = match root.child("DefaultExperiment") {
        Some(de) => {
            let step_size = de.real("stepSize", ctx)?;
            if let Some(step) = step_size.filter(|s| !(*s > 0.0 && s.is_finite())) {
                return Err(ctx.err(de.line, format!("DefaultExperiment stepSize {step} is not a positive number")));
            }
            Some(DefaultExperiment {
                start_time: de.real("startTime", ctx)?,
                stop_time: de.real("stopTime", ctx)?,
                tolerance: de.real("tolerance", ctx)?,
                step_size,
            })
        }
        None => None,
    };

    let variables_element = root
        .child("ModelVariables")
        .ok_or_else(|| ctx.err(root.line, "the model description has no <ModelVariables> element"))?;
    let mut model_variables = Vec::new();
    let mut by_name = HashMap::new();
    for element in variables_element.children_named("ScalarVariable") {
        let variable = read_variable(element, &type_definitions, ctx)?;
        // FMI 2.0 (2.2.7): the name is required and unique; an empty one heads a result
        // column with nothing.
        if variable.name.trim().is_empty() {
            return Err(ctx.err(element.line, format!("a variable (valueReference {}) has an empty name", variable.value_reference)));
        }
        if let Some(&earlier) = by_name.get(&variable.name) {
            let earlier: &ScalarVariable = &model_variables[earlier];
            return Err(ctx.err(element.line, format!("variable '{}' is declared twice (first at line {})", variable.name, earlier.line)));
        }
        by_name.insert(variable.name.clone(), model_variables.len());
        model_variables.push(variable);
    }
    for variable in &model_variables {
        if let VariableKind::Real { derivative: Some(index), .. } = variable.kind {
            if index == 0 || index > model_variables.len() {
                return Err(ctx.err(variable.line, format!(
                    "variable '{}' has derivative=\"{index}\", but there are only {} variables (indices start at 1)",
                    variable.name,
                    model_variables.len()
                )));
            }
        }
    }

    let structure = root
        .child("ModelStructure")
        .ok_or_else(|| ctx.err(root.line, "the model description has no <ModelStructure> element"))?;
    let list = |name: &str| -> Result<Vec<Unknown>> {
        match structure.child(name) {
            Some(list) => list.children_named("Unknown").map(|u| read_unknown(u, &model_variables, ctx)).collect(),
            None => Ok(Vec::new()),
        }
    };
    let model_structure = ModelStructure { outputs: list("Outputs")?, derivatives: list("Derivatives")?, initial_unknowns: list("InitialUnknowns")? };
    if let Some(outputs) = structure.child("Outputs") {
        for (unknown, element) in model_structure.outputs.iter().zip(outputs.children_named("Unknown")) {
            let variable = &model_variables[unknown.index - 1];
            if variable.causality != Causality::Output {
                return Err(ctx.err(element.line, format!(
                    "ModelStructure/Outputs lists index {} ('{}'), which is not an output",
                    unknown.index, variable.name
                )));
            }
        }
    }

    Ok(ModelDescription {
        fmi_version: "2.0".to_string(),
        model_name: root.required("modelName", ctx)?.to_string(),
        guid: root.required("guid", ctx)?.to_string(),
        description: root.string("description"),
        author: root.string("author"),
        version: root.string("version"),
        copyright: root.string("copyright"),
        license: root.string("license"),
        generation_tool: root.string("generationTool"),
        generation_date_and_time: root.string("generationDateAndTime"),
        variable_naming_convention: root.get("variableNamingConvention").unwrap_or("flat").to_string(),
        number_of_event_indicators: root.parsed("numberOfEventIndicators", "a non-negative integer", ctx)?,
        co_simulation,
        model_exchange: root.child("ModelExchange").is_some(),
        unit_definitions,
        type_definitions,
        log_categories,
        default_experiment,
        model_variables,
        model_structure,
        by_name,
    })
}

fn read_co_simulation(cs: &Element, ctx: &Ctx) -> Result<CoSimulation> {
    let model_identifier = cs.required("modelIdentifier", ctx)?.to_string();
    // The identifier becomes a file name: only a C identifier can neither escape the
    // binaries folder nor be ambiguous.
    let valid = model_identifier.chars().next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && model_identifier.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !valid {
        return Err(ctx.err(cs.line, format!("modelIdentifier \"{model_identifier}\" is not a valid C identifier")));
    }
    let source_files = match cs.child("SourceFiles") {
        Some(files) => files.children_named("File").map(|f| Ok(f.required("name", ctx)?.to_string())).collect::<Result<_>>()?,
        None => Vec::new(),
    };
    Ok(CoSimulation {
        model_identifier,
        needs_execution_tool: cs.flag("needsExecutionTool", ctx)?,
        can_handle_variable_communication_step_size: cs.flag("canHandleVariableCommunicationStepSize", ctx)?,
        can_interpolate_inputs: cs.flag("canInterpolateInputs", ctx)?,
        max_output_derivative_order: cs.parsed("maxOutputDerivativeOrder", "a non-negative integer", ctx)?.unwrap_or(0),
        can_run_asynchronuously: cs.flag("canRunAsynchronuously", ctx)?,
        can_be_instantiated_only_once_per_process: cs.flag("canBeInstantiatedOnlyOncePerProcess", ctx)?,
        can_not_use_memory_management_functions: cs.flag("canNotUseMemoryManagementFunctions", ctx)?,
        can_get_and_set_fmu_state: cs.flag("canGetAndSetFMUstate", ctx)?,
        can_serialize_fmu_state: cs.flag("canSerializeFMUstate", ctx)?,
        provides_directional_derivative: cs.flag("providesDirectionalDerivative", ctx)?,
        source_files,
    })
}

fn read_unit(unit: &Element, ctx: &Ctx) -> Result<Unit> {
    let base_unit = match unit.child("BaseUnit") {
        Some(b) => {
            let exponent = |key: &str| -> Result<i32> { Ok(b.integer(key, ctx)?.unwrap_or(0)) };
            Some(BaseUnit {
                kg: exponent("kg")?,
                m: exponent("m")?,
                s: exponent("s")?,
                a: exponent("A")?,
                k: exponent("K")?,
                mol: exponent("mol")?,
                cd: exponent("cd")?,
                rad: exponent("rad")?,
                factor: b.real("factor", ctx)?.unwrap_or(1.0),
                offset: b.real("offset", ctx)?.unwrap_or(0.0),
            })
        }
        None => None,
    };
    let display_units = unit
        .children_named("DisplayUnit")
        .map(|d| {
            Ok(DisplayUnit {
                name: d.required("name", ctx)?.to_string(),
                factor: d.real("factor", ctx)?.unwrap_or(1.0),
                offset: d.real("offset", ctx)?.unwrap_or(0.0),
            })
        })
        .collect::<Result<_>>()?;
    Ok(Unit { name: unit.required("name", ctx)?.to_string(), base_unit, display_units })
}

const TYPE_ELEMENTS: [&str; 5] = ["Real", "Integer", "Boolean", "String", "Enumeration"];

/// The single type element (Real, Integer, ...) of a SimpleType or ScalarVariable.
fn type_element<'a>(parent: &'a Element, ctx: &Ctx) -> Result<&'a Element> {
    let mut found = parent.children.iter().filter(|c| TYPE_ELEMENTS.contains(&c.name.as_str()));
    match (found.next(), found.next()) {
        (Some(only), None) => Ok(only),
        (None, _) => Err(ctx.err(parent.line, format!(
            "<{}>{} has no type element (Real, Integer, Boolean, String or Enumeration)",
            parent.name,
            parent.get("name").map(|n| format!(" '{n}'")).unwrap_or_default()
        ))),
        (Some(_), Some(second)) => Err(ctx.err(second.line, format!("<{}> has more than one type element", parent.name))),
    }
}

fn read_simple_type(simple: &Element, ctx: &Ctx) -> Result<SimpleType> {
    let t = type_element(simple, ctx)?;
    let kind = match t.name.as_str() {
        "Real" => SimpleTypeKind::Real {
            quantity: t.string("quantity"),
            unit: t.string("unit"),
            display_unit: t.string("displayUnit"),
            relative_quantity: t.flag("relativeQuantity", ctx)?,
            min: t.real("min", ctx)?,
            max: t.real("max", ctx)?,
            nominal: t.real("nominal", ctx)?,
            unbounded: t.flag("unbounded", ctx)?,
        },
        "Integer" => SimpleTypeKind::Integer { quantity: t.string("quantity"), min: t.integer("min", ctx)?, max: t.integer("max", ctx)? },
        "Boolean" => SimpleTypeKind::Boolean,
        "String" => SimpleTypeKind::String,
        _ => SimpleTypeKind::Enumeration {
            quantity: t.string("quantity"),
            items: t
                .children_named("Item")
                .map(|item| {
                    Ok(EnumerationItem {
                        name: item.required("name", ctx)?.to_string(),
                        value: item
                            .integer("value", ctx)?
                            .ok_or_else(|| ctx.err(item.line, "<Item> lacks the required attribute 'value'"))?,
                        description: item.string("description"),
                    })
                })
                .collect::<Result<_>>()?,
        },
    };
    Ok(SimpleType { name: simple.required("name", ctx)?.to_string(), description: simple.string("description"), kind })
}

fn read_variable(sv: &Element, types: &[SimpleType], ctx: &Ctx) -> Result<ScalarVariable> {
    let name = sv.required("name", ctx)?.to_string();
    let value_reference = sv
        .parsed::<u32>("valueReference", "an unsigned 32-bit integer", ctx)?
        .ok_or_else(|| ctx.err(sv.line, format!("variable '{name}' lacks the required attribute 'valueReference'")))?;
    let causality = match sv.get("causality").unwrap_or("local") {
        "parameter" => Causality::Parameter,
        "calculatedParameter" => Causality::CalculatedParameter,
        "input" => Causality::Input,
        "output" => Causality::Output,
        "local" => Causality::Local,
        "independent" => Causality::Independent,
        other => return Err(ctx.err(sv.line, format!("variable '{name}' has an unknown causality \"{other}\""))),
    };
    let variability = match sv.get("variability").unwrap_or("continuous") {
        "constant" => Variability::Constant,
        "fixed" => Variability::Fixed,
        "tunable" => Variability::Tunable,
        "discrete" => Variability::Discrete,
        "continuous" => Variability::Continuous,
        other => return Err(ctx.err(sv.line, format!("variable '{name}' has an unknown variability \"{other}\""))),
    };
    let initial = match sv.get("initial") {
        None => None,
        Some("exact") => Some(Initial::Exact),
        Some("approx") => Some(Initial::Approx),
        Some("calculated") => Some(Initial::Calculated),
        Some(other) => return Err(ctx.err(sv.line, format!("variable '{name}' has an unknown initial \"{other}\""))),
    };

    let t = type_element(sv, ctx)?;
    let declared_type = t.string("declaredType");
    if let Some(declared) = &declared_type {
        let Some(simple) = types.iter().find(|s| &s.name == declared) else {
            return Err(ctx.err(t.line, format!("variable '{name}' has declaredType \"{declared}\", which TypeDefinitions does not define")));
        };
        let matches = matches!(
            (t.name.as_str(), &simple.kind),
            ("Real", SimpleTypeKind::Real { .. })
                | ("Integer", SimpleTypeKind::Integer { .. })
                | ("Boolean", SimpleTypeKind::Boolean)
                | ("String", SimpleTypeKind::String)
                | ("Enumeration", SimpleTypeKind::Enumeration { .. })
        );
        if !matches {
            return Err(ctx.err(t.line, format!("variable '{name}' is {} but its declaredType \"{declared}\" is not", t.name)));
        }
    }
    let kind = match t.name.as_str() {
        "Real" => VariableKind::Real {
            declared_type,
            quantity: t.string("quantity"),
            unit: t.string("unit"),
            display_unit: t.string("displayUnit"),
            relative_quantity: t.flag("relativeQuantity", ctx)?,
            min: t.real("min", ctx)?,
            max: t.real("max", ctx)?,
            nominal: t.real("nominal", ctx)?,
            unbounded: t.flag("unbounded", ctx)?,
            start: t.real("start", ctx)?,
            derivative: t.parsed("derivative", "a variable index (1, 2, ...)", ctx)?,
            reinit: t.flag("reinit", ctx)?,
        },
        "Integer" => VariableKind::Integer {
            declared_type,
            quantity: t.string("quantity"),
            min: t.integer("min", ctx)?,
            max: t.integer("max", ctx)?,
            start: t.integer("start", ctx)?,
        },
        "Boolean" => VariableKind::Boolean { declared_type, start: t.boolean("start", ctx)? },
        "String" => VariableKind::String { declared_type, start: t.string("start") },
        _ => VariableKind::Enumeration {
            declared_type: declared_type
                .ok_or_else(|| ctx.err(t.line, format!("Enumeration variable '{name}' lacks the required attribute 'declaredType'")))?,
            quantity: t.string("quantity"),
            min: t.integer("min", ctx)?,
            max: t.integer("max", ctx)?,
            start: t.integer("start", ctx)?,
        },
    };
    Ok(ScalarVariable {
        name,
        value_reference,
        description: sv.string("description"),
        causality,
        variability,
        initial,
        can_handle_multiple_set_per_time_instant: sv.boolean("canHandleMultipleSetPerTimeInstant", ctx)?,
        kind,
        line: sv.line,
    })
}

fn read_unknown(unknown: &Element, variables: &[ScalarVariable], ctx: &Ctx) -> Result<Unknown> {
    let count = variables.len();
    let in_range = |index: usize, what: &str| -> Result<usize> {
        if index == 0 || index > count {
            Err(ctx.err(unknown.line, format!("{what} {index} is not a variable index (1 to {count}; ModelStructure indices start at 1)")))
        } else {
            Ok(index)
        }
    };
    let index = unknown
        .parsed::<usize>("index", "a variable index (1, 2, ...)", ctx)?
        .ok_or_else(|| ctx.err(unknown.line, "<Unknown> lacks the required attribute 'index'"))?;
    let index = in_range(index, "index")?;
    let dependencies = match unknown.get("dependencies") {
        None => None,
        Some(list) => Some(
            list.split_whitespace()
                .map(|item| {
                    let dependency = item
                        .parse::<usize>()
                        .map_err(|_| ctx.err(unknown.line, format!("dependencies entry \"{item}\" is not a variable index")))?;
                    in_range(dependency, "dependency")
                })
                .collect::<Result<Vec<_>>>()?,
        ),
    };
    let dependencies_kind = match unknown.get("dependenciesKind") {
        None => None,
        Some(list) => Some(
            list.split_whitespace()
                .map(|item| match item {
                    "dependent" => Ok(DependencyKind::Dependent),
                    "constant" => Ok(DependencyKind::Constant),
                    "fixed" => Ok(DependencyKind::Fixed),
                    "tunable" => Ok(DependencyKind::Tunable),
                    "discrete" => Ok(DependencyKind::Discrete),
                    other => Err(ctx.err(unknown.line, format!("dependenciesKind entry \"{other}\" is not a dependency kind"))),
                })
                .collect::<Result<Vec<_>>>()?,
        ),
    };
    match (&dependencies, &dependencies_kind) {
        (Some(d), Some(k)) if d.len() != k.len() => {
            return Err(ctx.err(unknown.line, format!("{} dependencies but {} dependenciesKind entries", d.len(), k.len())));
        }
        (None, Some(_)) => return Err(ctx.err(unknown.line, "dependenciesKind without dependencies")),
        _ => {}
    }
    Ok(Unknown { index, dependencies, dependencies_kind })
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{1}">
  <CoSimulation modelIdentifier="m" canInterpolateInputs="true"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="2" dependencies="1" dependenciesKind="dependent"/></Outputs></ModelStructure>
</fmiModelDescription>
"#;

    #[test]
    fn minimal_document_parses() {
        let md = ModelDescription::parse(MINIMAL, "t.xml").unwrap();
        assert_eq!(md.co_simulation.model_identifier, "m");
        assert!(md.co_simulation.can_interpolate_inputs);
        assert_eq!(md.variable("y").unwrap().value_reference, 1);
        assert_eq!(md.model_structure.outputs[0].dependencies, Some(vec![1]));
        assert_eq!(md.variable("u").unwrap().effective_initial(), None);
    }

    #[test]
    fn errors_name_the_line() {
        let broken = MINIMAL.replace(r#"<Real/></ScalarVariable>"#, r#"<Real/></ScalarVariabl>"#);
        let message = ModelDescription::parse(&broken, "t.xml").unwrap_err().to_string();
        assert!(message.starts_with("t.xml, line 6: malformed XML"), "{message}");

        let bad_index = MINIMAL.replace(r#"index="2""#, r#"index="0""#);
        let message = ModelDescription::parse(&bad_index, "t.xml").unwrap_err().to_string();
        assert!(message.contains("line 8") && message.contains("indices start at 1"), "{message}");
    }

    #[test]
    fn other_versions_and_model_exchange_are_refused() {
        let v3 = MINIMAL.replace(r#"fmiVersion="2.0""#, r#"fmiVersion="3.0""#);
        let message = ModelDescription::parse(&v3, "t.xml").unwrap_err().to_string();
        assert!(message.contains("line 2") && message.contains("\"3.0\""), "{message}");
        let me = MINIMAL.replace("<CoSimulation", "<ModelExchange");
        let message = ModelDescription::parse(&me, "t.xml").unwrap_err().to_string();
        assert!(message.contains("Model Exchange") && message.contains("<CoSimulation>"), "{message}");
    }

    #[test]
    fn line_numbers_count_from_one() {
        let lines = Lines::new("a\nb\nc");
        assert_eq!(lines.line(0), 1);
        assert_eq!(lines.line(2), 2);
        assert_eq!(lines.line(4), 3);
        assert_eq!(lines.line(100), 3);
    }
}
