//! Bad FMUs: unreadable files, archives that are not FMUs or are unsafe to unpack, broken or
//! unsupported model descriptions, binaries for other platforms or lacking functions. Each
//! must give a message that names the file, entry or line and the reason.

mod importer_common;

use std::path::{Path, PathBuf};

use hangoff::fmi::{FmiError, Fmu, FmuArchive};
use importer_common::*;

fn open_error(path: &Path) -> String {
    Fmu::open(path).map(drop).unwrap_err().to_string()
}

/// An archive holding `xml` as its model description and nothing else.
fn fmu_with_xml(dir: &Path, name: &str, xml: &str) -> PathBuf {
    let path = dir.join(format!("{name}.fmu"));
    write_zip(&path, &[Entry::File("modelDescription.xml", xml.as_bytes())]);
    path
}

#[test]
fn unreadable_files_and_non_fmus() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing.fmu");
    let message = open_error(&missing);
    assert!(message.starts_with(&format!("cannot read FMU '{}'", missing.display())) && message.contains("No such file"), "{message}");

    let message = open_error(dir.path());
    assert!(message.contains("it is a directory"), "{message}");

    let text = dir.path().join("notes.fmu");
    std::fs::write(&text, "just some text").unwrap();
    let message = open_error(&text);
    assert!(message.starts_with(&format!("'{}' is not an FMU: it is not a zip archive", text.display())), "{message}");

    let plain_zip = dir.path().join("plain.fmu");
    write_zip(&plain_zip, &[Entry::File("readme.txt", b"hello"), Entry::File("docs/modelDescription.xml", b"<x/>")]);
    let message = open_error(&plain_zip);
    assert_eq!(message, format!("'{}' is not an FMU: the archive has no modelDescription.xml at its top level", plain_zip.display()));
}

#[test]
fn entries_that_escape_the_folder_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let xml = model_description(Variant::FULL);
    for (name, reason) in [
        ("../evil.txt", "has a path with '..'"),
        ("resources/../../evil.txt", "has a path with '..'"),
        ("/tmp/evil.txt", "has an absolute path"),
        ("..\\evil.dll", "has a path with '..'"),
    ] {
        let path = dir.path().join("escape.fmu");
        write_zip(&path, &[Entry::File("modelDescription.xml", xml.as_bytes()), Entry::File(name, b"gotcha")]);
        let message = open_error(&path);
        assert!(message.contains(&format!("entry '{name}' {reason}")), "{name}: {message}");
        assert!(message.starts_with(&format!("FMU '{}' refused", path.display())), "{message}");
    }
    assert!(!dir.path().join("evil.txt").exists());
}

#[test]
fn symbolic_links_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("link.fmu");
    let xml = model_description(Variant::FULL);
    write_zip(&path, &[Entry::File("modelDescription.xml", xml.as_bytes()), Entry::Symlink("binaries/linux64/msd.so", "/etc/passwd")]);
    let message = open_error(&path);
    assert!(message.contains("entry 'binaries/linux64/msd.so' is a symbolic link"), "{message}");
}

#[test]
fn absurd_sizes_and_counts_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let xml = model_description(Variant::FULL);
    let zeros = vec![0u8; 8 << 20];
    let bomb = dir.path().join("bomb.fmu");
    write_zip(&bomb, &[Entry::File("modelDescription.xml", xml.as_bytes()), Entry::File("resources/zeros.bin", &zeros)]);
    let message = open_error(&bomb);
    assert!(message.contains("entry 'resources/zeros.bin' expands from") && message.contains("compression ratio above the 250:1"), "{message}");

    let names: Vec<String> = (0..10_001).map(|i| format!("resources/f{i}")).collect();
    let mut entries = vec![Entry::File("modelDescription.xml", xml.as_bytes())];
    entries.extend(names.iter().map(|n| Entry::File(n.as_str(), b"")));
    let many = dir.path().join("many.fmu");
    write_zip(&many, &entries);
    let message = open_error(&many);
    assert!(message.contains("it has 10002 entries, more than the 10000 accepted"), "{message}");
}

#[test]
fn malformed_xml_is_reported_with_its_line() {
    let dir = tempfile::tempdir().unwrap();
    // Line 28 of the test description holds the first ScalarVariable; break its end tag.
    let xml = model_description(Variant::FULL);
    let line = xml.lines().position(|l| l.contains(r#"name="force""#)).unwrap() + 1;
    let broken = xml.replacen("</ScalarVariable>", "</ScalarVariabel>", 1);
    let path = fmu_with_xml(dir.path(), "broken", &broken);
    let message = open_error(&path);
    assert!(message.starts_with(&format!("{}/modelDescription.xml, line {line}: malformed XML", path.display())), "{message}");

    let unclosed = xml.replace("</fmiModelDescription>", "");
    let message = open_error(&fmu_with_xml(dir.path(), "unclosed", &unclosed));
    assert!(message.contains("malformed XML") || message.contains("never closed"), "{message}");

    let message = open_error(&fmu_with_xml(dir.path(), "empty", ""));
    assert!(message.contains("line 1") && message.contains("no root element"), "{message}");
}

#[test]
fn invalid_or_unsupported_descriptions_name_line_and_reason() {
    let dir = tempfile::tempdir().unwrap();
    let xml = model_description(Variant::FULL);
    let line_of = |needle: &str| xml.lines().position(|l| l.contains(needle)).unwrap() + 1;
    let cases = [
        (xml.replace(r#"fmiVersion="2.0""#, r#"fmiVersion="1.0""#), 2, "fmiVersion is \"1.0\"; only FMI 2.0 co-simulation FMUs are supported"),
        (xml.replace(r#"fmiVersion="2.0""#, r#"fmiVersion="3.0""#), 2, "fmiVersion is \"3.0\""),
        (xml.replace("<CoSimulation", "<ModelExchange"), 2, "the FMU is a Model Exchange FMU: it has no <CoSimulation> element"),
        (xml.replace(r#"name="k" valueReference="11""#, r#"name="m" valueReference="11""#), line_of(r#"name="k""#), "variable 'm' is declared twice (first at line"),
        (xml.replace(r#"name="k" valueReference="11""#, r#"name="" valueReference="11""#), line_of(r#"name="k""#), "a variable (valueReference 11) has an empty name"),
        (xml.replace(r#"declaredType="Force""#, r#"declaredType="Farce""#), line_of(r#"declaredType="Force""#), "declaredType \"Farce\", which TypeDefinitions does not define"),
        (xml.replace(r#"valueReference="11""#, r#"valueReference="-1""#), line_of(r#"name="k""#), "valueReference=\"-1\" of <ScalarVariable> is not an unsigned 32-bit integer"),
        (xml.replace(r#"causality="input""#, r#"causality="inbound""#), line_of(r#"name="force""#), "unknown causality \"inbound\""),
        (xml.replace(r#"<Unknown index="4""#, r#"<Unknown index="15""#), line_of(r#"<Unknown index="4""#), "index 15 is not a variable index (1 to 14"),
        (xml.replace(r#"<Unknown index="2" dependencies="""#, r#"<Unknown index="5" dependencies="""#), line_of(r#"<Unknown index="2" dependencies"#), "lists index 5 ('m'), which is not an output"),
        (xml.replace(r#"modelIdentifier="msd""#, r#"modelIdentifier="../msd""#), line_of("<CoSimulation"), "modelIdentifier \"../msd\" is not a valid C identifier"),
        (xml.replace(r#" guid="{7d1a3c52-msd-test}""#, ""), 2, "lacks the required attribute 'guid'"),
        (xml.replace(r#"canInterpolateInputs="true""#, r#"canInterpolateInputs="yes""#), line_of("<CoSimulation"), "canInterpolateInputs=\"yes\" of <CoSimulation> is not a boolean"),
    ];
    for (i, (text, line, expected)) in cases.iter().enumerate() {
        let path = fmu_with_xml(dir.path(), &format!("case{i}"), text);
        let message = FmuArchive::open(&path).map(drop).unwrap_err().to_string();
        let prefix = format!("{}/modelDescription.xml, line {line}: ", path.display());
        assert!(message.starts_with(&prefix) && message.contains(expected), "case {i}: expected '{prefix}...{expected}', got: {message}");
    }
}

#[test]
fn binaries_for_other_platforms_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let xml = model_description(Variant::FULL);
    let archive = |name: &str, entries: &[Entry]| {
        let path = dir.path().join(format!("{name}.fmu"));
        let mut all = vec![Entry::File("modelDescription.xml", xml.as_bytes())];
        all.extend(entries.iter().map(|e| match e {
            Entry::File(n, b) => Entry::File(n, b),
            Entry::Dir(n) => Entry::Dir(n),
            Entry::Symlink(n, t) => Entry::Symlink(n, t),
        }));
        write_zip(&path, &all);
        path
    };

    let windows = archive("windows", &[Entry::File("binaries/win64/msd.dll", b"MZ\x90\x00"), Entry::File("binaries/darwin64/msd.dylib", b"\xcf\xfa\xed\xfe")]);
    let message = open_error(&windows);
    assert_eq!(message, format!("FMU '{}': it has no linux64 binary, only binaries for darwin64, win64; this harness runs on linux64", windows.display()));

    let none = archive("none", &[]);
    assert!(open_error(&none).contains("it contains no binaries"), "{}", open_error(&none));

    let misnamed = archive("misnamed", &[Entry::File("binaries/linux64/other.so", b"\x7fELF")]);
    assert!(open_error(&misnamed).contains("has no binaries/linux64/msd.so"), "{}", open_error(&misnamed));

    let pe = archive("pe", &[Entry::File("binaries/linux64/msd.so", b"MZ\x90\x00\x03\x00\x00\x00\x04\x00\x00\x00\xff\xff\x00\x00\xb8\x00\x00\x00")]);
    let message = open_error(&pe);
    assert!(message.contains("binaries/linux64/msd.so is not a Linux shared library (ELF): it looks like a Windows (PE) binary"), "{message}");

    // A 64-bit little-endian ELF shared object for the other common 64-bit architecture.
    let (machine, name): (u16, &str) = if cfg!(target_arch = "x86_64") { (183, "AArch64") } else { (62, "x86-64") };
    let mut elf = vec![0u8; 64];
    elf[..4].copy_from_slice(b"\x7fELF");
    elf[4] = 2;
    elf[5] = 1;
    elf[6] = 1;
    elf[16..18].copy_from_slice(&3u16.to_le_bytes());
    elf[18..20].copy_from_slice(&machine.to_le_bytes());
    let foreign = archive("foreign", &[Entry::File("binaries/linux64/msd.so", &elf)]);
    let message = open_error(&foreign);
    assert!(message.contains(&format!("binaries/linux64/msd.so is built for {name} (ELF machine {machine})")), "{message}");

    // An ELF of the right kind that is not a loadable library.
    let mut truncated = elf.clone();
    let host: u16 = if cfg!(target_arch = "x86_64") { 62 } else { 183 };
    truncated[18..20].copy_from_slice(&host.to_le_bytes());
    let broken = archive("broken", &[Entry::File("binaries/linux64/msd.so", &truncated)]);
    let message = open_error(&broken);
    assert!(message.starts_with(&format!("FMU '{}': cannot load 'binaries/linux64/msd.so'", broken.display())), "{message}");

    // Inspection does not need the binary.
    let archive = FmuArchive::open(&windows).unwrap();
    assert_eq!(archive.platforms(), ["darwin64", "win64"]);
}

#[test]
fn every_missing_function_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let path = build_fmu(dir.path(), "partial", Variant { omit_functions: true, ..Variant::FULL });
    let error = Fmu::open(&path).map(drop).unwrap_err();
    let FmiError::MissingFunctions { missing, .. } = &error else { panic!("{error}") };
    assert_eq!(missing, &["fmi2CancelStep", "fmi2GetStringStatus"]);
    assert_eq!(
        error.to_string(),
        format!(
            "FMU '{}': 'binaries/linux64/msd.so' lacks 2 required FMI 2.0 function(s): fmi2CancelStep, fmi2GetStringStatus",
            path.display()
        )
    );
    assert_eq!(hangoff::fmi::REQUIRED_FUNCTIONS.len(), 34);
}

#[test]
fn the_parsed_description_is_complete() {
    let dir = tempfile::tempdir().unwrap();
    let archive = FmuArchive::open(&build_fmu(dir.path(), "msd", Variant::FULL)).unwrap();
    let md = archive.model_description();
    assert_eq!((md.model_name.as_str(), md.guid.as_str()), ("msd", "{7d1a3c52-msd-test}"));
    assert_eq!(md.generation_tool.as_deref(), Some("hangoff importer tests"));
    let cs = &md.co_simulation;
    assert!(cs.can_interpolate_inputs && cs.can_get_and_set_fmu_state && cs.can_handle_variable_communication_step_size);
    assert!(!cs.needs_execution_tool && !cs.can_be_instantiated_only_once_per_process);
    assert_eq!(md.unit_definitions.len(), 8);
    assert_eq!(md.unit_definitions[1].display_units[0].factor, 1000.0);
    assert_eq!(md.unit_definitions[0].base_unit.as_ref().unwrap().s, -2);
    assert_eq!(md.type_definitions.len(), 2);
    assert_eq!(md.log_categories.len(), 2);
    assert_eq!(md.default_experiment.as_ref().unwrap().step_size, Some(0.01));
    assert_eq!(md.model_variables.len(), 14);
    let force = md.variable("force").unwrap();
    assert_eq!(md.unit_of(force), Some("N"), "unit inherited from the declared type");
    assert_eq!(force.description.as_deref(), Some("Applied force"));
    assert_eq!(md.variable("fail_mode").unwrap().type_name(), "Enumeration");
    assert_eq!(md.variable("label").unwrap().start_text(), "msd");
    assert_eq!(md.variable_by_index(3).unwrap().name, "v");
    assert_eq!(md.outputs().map(|v| v.name.as_str()).collect::<Vec<_>>(), ["x", "v", "impulse"]);
    assert_eq!(md.model_structure.outputs.len(), 3);
    assert_eq!(md.model_structure.outputs[0].dependencies, Some(vec![]));
    assert_eq!(md.model_structure.derivatives[0].index, 3);
    assert_eq!(md.model_structure.initial_unknowns.len(), 3);
}
