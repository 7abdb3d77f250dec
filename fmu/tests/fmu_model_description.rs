//! The modelDescription.xml compiled in with the model (`hangoff_fmu::MODEL_DESCRIPTION`,
//! the one packaged into the .fmu) promises what this runtime must keep: same GUID and
//! identifier, the same variables with the same value references, causalities and start
//! values, and capability flags this FMU honours.

use std::collections::HashMap;

use hangoff_fmu::descriptors::{Causality, VarType, Variability};
use hangoff_fmu::fmi2::LOG_CATEGORIES;
use hangoff_fmu::{generated, MODEL_DESCRIPTION};
use quick_xml::events::Event;
use quick_xml::reader::Reader;

struct Element {
    name: String,
    attrs: HashMap<String, String>,
}

/// Every start or empty element, in document order.
fn elements() -> Vec<Element> {
    let mut reader = Reader::from_str(MODEL_DESCRIPTION);
    let mut out = Vec::new();
    loop {
        match reader.read_event().expect("well-formed XML") {
            Event::Start(e) | Event::Empty(e) => {
                let attrs = e
                    .attributes()
                    .map(|a| {
                        let a = a.unwrap();
                        let v = a
                            .normalized_value(quick_xml::XmlVersion::Implicit1_0)
                            .unwrap()
                            .into_owned();
                        (a.key.as_ref().to_string(), v)
                    })
                    .collect();
                out.push(Element {
                    name: e.name().as_ref().to_string(),
                    attrs,
                });
            }
            Event::Eof => break,
            _ => {}
        }
    }
    out
}

#[test]
fn identity_and_capabilities_match_the_runtime() {
    let els = elements();
    let root = els
        .iter()
        .find(|e| e.name == "fmiModelDescription")
        .unwrap();
    assert_eq!(root.attrs["fmiVersion"], "2.0");
    assert_eq!(root.attrs["guid"], generated::GUID);
    let cs = els
        .iter()
        .find(|e| e.name == "CoSimulation")
        .expect("a co-simulation FMU");
    assert!(
        els.iter().all(|e| e.name != "ModelExchange"),
        "fmi2Instantiate refuses model exchange"
    );
    assert_eq!(cs.attrs["modelIdentifier"], generated::MODEL_IDENTIFIER);
    let flag = |k: &str| cs.attrs.get(k).map(String::as_str);
    // What the runtime does (fmu/src/fmi2, fmu/src/hangoff/):
    assert_eq!(flag("canHandleVariableCommunicationStepSize"), Some("true"));
    assert_eq!(
        flag("canInterpolateInputs"),
        Some("true"),
        "fmi2SetRealInputDerivatives order 1 is honoured"
    );
    assert_eq!(
        flag("maxOutputDerivativeOrder"),
        Some("0"),
        "fmi2GetRealOutputDerivatives is refused"
    );
    assert_eq!(flag("canGetAndSetFMUstate"), Some("true"));
    assert_eq!(flag("canSerializeFMUstate"), Some("true"));
    assert_ne!(
        flag("providesDirectionalDerivative"),
        Some("true"),
        "fmi2GetDirectionalDerivative is refused"
    );
    assert_ne!(flag("canRunAsynchronuously"), Some("true"));
    assert_ne!(
        flag("canBeInstantiatedOnlyOncePerProcess"),
        Some("true"),
        "instances are independent"
    );
    assert_ne!(flag("needsExecutionTool"), Some("true"));
    assert_eq!(
        flag("canNotUseMemoryManagementFunctions"),
        Some("true"),
        "the FMU allocates with Rust's allocator"
    );
    // Log categories, when declared, are the ones fmi2SetDebugLogging knows.
    let cats: Vec<&str> = els
        .iter()
        .filter(|e| e.name == "Category")
        .map(|e| e.attrs["name"].as_str())
        .collect();
    for c in &cats {
        assert!(LOG_CATEGORIES.contains(c), "modelDescription declares log category {c}, unknown to the runtime ({LOG_CATEGORIES:?})");
    }
}

#[test]
fn variables_match_the_compiled_table() {
    let els = elements();
    let mut xml_vars = Vec::new();
    for (k, e) in els.iter().enumerate() {
        if e.name == "ScalarVariable" {
            let ty = &els[k + 1];
            xml_vars.push((e, ty));
        }
    }
    assert_eq!(xml_vars.len(), generated::VARIABLES.len());
    for ((sv, ty), v) in xml_vars.iter().zip(generated::VARIABLES) {
        assert_eq!(sv.attrs["name"], v.name);
        assert_eq!(sv.attrs["valueReference"], v.vr.to_string(), "{}", v.name);
        let causality = match v.causality {
            Causality::Parameter => "parameter",
            Causality::Input => "input",
            Causality::Output => "output",
        };
        assert_eq!(sv.attrs["causality"], causality, "{}", v.name);
        let variability = match v.variability {
            Variability::Fixed => "fixed",
            Variability::Continuous => "continuous",
            Variability::Discrete => "discrete",
        };
        assert_eq!(sv.attrs["variability"], variability, "{}", v.name);
        let type_name = match v.var_type {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
        };
        assert_eq!(ty.name, type_name, "{}", v.name);
        match (v.start, ty.attrs.get("start")) {
            // xs:boolean in the XML, 0/1 in the table.
            (Some(s), Some(x)) if v.var_type == VarType::Boolean => {
                let b = match x.as_str() {
                    "true" => 1.0,
                    "false" => 0.0,
                    other => panic!("{} start {other} is not an XML boolean", v.name),
                };
                assert_eq!(b, s, "{} start", v.name);
            }
            (Some(s), Some(x)) => assert_eq!(x.parse::<f64>().unwrap(), s, "{} start", v.name),
            (None, None) => {}
            (a, b) => panic!("{}: start {a:?} in the table, {b:?} in the XML", v.name),
        }
        if !v.unit.is_empty() {
            assert_eq!(
                ty.attrs.get("unit").map(String::as_str),
                Some(v.unit),
                "{}",
                v.name
            );
        }
        // The declared range is the parameter kind's (the selectors': their choices) and
        // holds the start value, as FMI 2.0 requires.
        let bound = |k: &str| ty.attrs.get(k).map(|x| x.parse::<f64>().unwrap());
        let declared = (bound("min"), bound("max"));
        let expected = match generated::PARAMETERS.iter().find(|p| p.name == v.name) {
            Some(p) => p.kind.bounds(),
            None => match v.name {
                "damping_model" => (Some(0.0), Some((generated::DAMPING_MODELS.len() - 1) as f64)),
                "integrator" => (Some(0.0), Some(2.0)),
                "event_tolerance" => (Some(1e-9), Some(0.01)),
                "peak_tolerance" => (Some(0.0), None),
                _ => (None, None),
            },
        };
        assert_eq!(declared, expected, "{} min/max", v.name);
        if let Some(s) = v.start {
            assert!(declared.0.is_none_or(|lo| lo <= s) && declared.1.is_none_or(|hi| s <= hi), "{} start {s} outside {declared:?}", v.name);
        }
    }
    let declared: Vec<&str> = xml_vars.iter().filter(|(_, ty)| ty.attrs.contains_key("min") || ty.attrs.contains_key("max")).map(|(sv, _)| sv.attrs["name"].as_str()).collect();
    for name in ["K2", "m_sheave", "friction_coefficient", "bore_diameter", "water_level", "damping_model", "event_tolerance"] {
        assert!(declared.contains(&name), "{name} declares its range: {declared:?}");
    }
    // The outputs are listed in ModelStructure, by 1-based index.
    let outputs: Vec<usize> = generated::VARIABLES
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, _)| i + 1)
        .collect();
    let mut in_structure = Vec::new();
    let mut inside = false;
    for e in &els {
        match e.name.as_str() {
            "Outputs" => inside = true,
            "InitialUnknowns" | "Derivatives" => inside = false,
            "Unknown" if inside => in_structure.push(e.attrs["index"].parse::<usize>().unwrap()),
            _ => {}
        }
    }
    assert_eq!(in_structure, outputs);
}
