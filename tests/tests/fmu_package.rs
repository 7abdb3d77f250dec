//! `hangoff build-fmu` without building: what derives from the reeving file, and that a
//! failed build leaves nothing behind.

use hangoff::package::{build_fmu, PackageOptions};
use hangoff_tests::{vessel, workspace_root};

#[test]
fn the_guid_follows_the_file_and_the_identifier_the_vessel() {
    let dir = tempfile::tempdir().unwrap();
    let original = vessel("audacia.toml");
    let copy = dir.path().join("audacia.toml");
    let text = std::fs::read_to_string(&original).unwrap();
    std::fs::write(&copy, &text).unwrap();
    let gen = |path: &std::path::Path, set: Option<&str>| {
        let out = tempfile::tempdir().unwrap();
        hangoff_generator::generate_fmu_sources(path, set, out.path()).unwrap()
    };
    let same = gen(&copy, None);
    assert_eq!(
        same.guid,
        gen(&original, None).guid,
        "the GUID depends on the bytes, not the path"
    );
    std::fs::write(&copy, format!("{text}\n# a comment changes the file\n")).unwrap();
    let changed = gen(&copy, None);
    assert_ne!(changed.guid, same.guid);
    assert_eq!(changed.model_identifier, same.model_identifier);
    assert_eq!(same.model_identifier, "hangoff_audacia");
    assert_ne!(
        gen(&original, Some("base_modal")).guid,
        same.guid,
        "a parameter set is another model"
    );
    let coastal = gen(&vessel("coastal_lay.toml"), None);
    assert_ne!(coastal.model_identifier, same.model_identifier);
}

#[test]
fn a_failed_build_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[vessel]\nname = \"bad\"\nnonsense = 1\n").unwrap();
    let output = dir.path().join("out").join("bad.fmu");
    for (reeving, set) in [
        (bad.clone(), None),
        (dir.path().join("missing.toml"), None),
        (vessel("audacia.toml"), Some("no_such_set".to_string())),
    ] {
        let opts = PackageOptions {
            reeving: reeving.clone(),
            set,
            output: output.clone(),
            workspace: Some(workspace_root()),
            verbose: false,
        };
        let err = build_fmu(&opts).expect_err("must fail");
        let text = format!("{err:#}");
        assert!(
            text.contains(reeving.file_name().unwrap().to_str().unwrap()),
            "the message names the file: {text}"
        );
        assert!(!output.exists());
        if let Ok(entries) = std::fs::read_dir(dir.path().join("out")) {
            assert_eq!(entries.count(), 0, "no temporary file is left");
        }
    }
}

/// Vessels share one target directory (harness/src/package.rs); packaging two at once from
/// two threads must still ship each its own library (build_fmu checks the GUID compiled
/// into the library it read; the archive must hold that library).
#[test]
fn concurrent_packagings_ship_their_own_library() {
    let dir = tempfile::tempdir().unwrap();
    let build = |file: &'static str| {
        let output = dir.path().join(file.replace(".toml", ".fmu"));
        let opts = PackageOptions { reeving: vessel(file), set: None, output: output.clone(), workspace: Some(workspace_root()), verbose: false };
        move || build_fmu(&opts).unwrap_or_else(|e| panic!("packaging {file}: {e:#}"))
    };
    let (a, b) = std::thread::scope(|s| {
        let a = s.spawn(build("audacia.toml"));
        let b = s.spawn(build("coastal_lay.toml"));
        (a.join().unwrap(), b.join().unwrap())
    });
    for packaged in [a, b] {
        let mut zip = zip::ZipArchive::new(std::fs::File::open(&packaged.path).unwrap()).unwrap();
        let name = format!("binaries/linux64/{}.so", packaged.model_identifier);
        let mut lib = Vec::new();
        std::io::Read::read_to_end(&mut zip.by_name(&name).unwrap(), &mut lib).unwrap();
        assert!(lib.windows(packaged.guid.len()).any(|w| w == packaged.guid.as_bytes()), "{name} carries GUID {}", packaged.guid);
        // A result file as every other: with the permissions of any new file (a temporary
        // file starts 0600).
        use std::os::unix::fs::PermissionsExt;
        let mode = |p: &std::path::Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        let plain = dir.path().join("plain");
        std::fs::write(&plain, "").unwrap();
        assert_eq!(mode(&packaged.path), mode(&plain), "{}", packaged.path.display());
        std::fs::remove_file(&plain).unwrap();
    }
    // Nothing beside them but the two FMUs: no staged file left over.
    let mut names: Vec<String> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    assert_eq!(names, ["audacia.fmu", "coastal_lay.fmu"]);
}
