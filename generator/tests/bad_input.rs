//! A wrong reeving file gets an error naming the file, the field and the reason, and
//! nothing is generated.

use std::path::Path;

use hangoff_generator::{GeneratorError, Reeving};

mod common;
use common::SMALL;

/// Load SMALL with `from` replaced by `to` (the replacement must apply).
fn load_with(from: &str, to: &str) -> Result<Reeving, GeneratorError> {
    assert!(SMALL.contains(from), "test bug: '{from}' not in the small reeving");
    let text = SMALL.replacen(from, to, 1);
    Reeving::from_str(&text, Path::new("bad.toml"), text.as_bytes())
}

fn message(from: &str, to: &str) -> String {
    match load_with(from, to) {
        Ok(_) => panic!("replacing '{from}' by '{to}' should have been rejected"),
        Err(e) => e.to_string(),
    }
}

fn assert_mentions(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "message {msg:?} should mention {p:?}");
    }
    // `bad.toml:<line>: ` where the field is written, `bad.toml: ` for the model as a whole.
    let rest = msg.strip_prefix("bad.toml:").unwrap_or_else(|| panic!("message {msg:?} should start with the file name"));
    let line_given = rest.starts_with(|c: char| c.is_ascii_digit());
    assert!(rest.starts_with(' ') || line_given && rest.trim_start_matches(|c: char| c.is_ascii_digit()).starts_with(": "), "message {msg:?}: file, line, then the field");
}

#[test]
fn the_unmodified_small_file_is_valid() {
    assert!(load_with("name = \"paper\"", "name = \"paper\"").is_ok());
}

#[test]
fn unknown_sheave() {
    let m = message("alternate = [[1, 3], [2]]", "alternate = [[1, 3], [99]]");
    assert_mentions(&m, &["cables[0].sheaves", "unknown sheave 99"]);
    // The line is where the field is written (an editor's count).
    let line = 1 + SMALL[..SMALL.find("alternate = [[1, 3], [2]]").unwrap()].matches('\n').count();
    assert!(m.starts_with(&format!("bad.toml:{line}: cables[0].sheaves: ")), "{m}");
}

#[test]
fn unknown_point() {
    let m = message("hinge = \"A\"", "hinge = \"Q\"");
    assert_mentions(&m, &["stinger.hinge", "unknown ship point 'Q'"]);
    let m = message("at = \"P2\"", "at = \"P9\"");
    assert_mentions(&m, &["stinger.parts[1].at", "unknown stinger point 'P9'"]);
}

#[test]
fn sheave_used_twice_in_one_cable() {
    let m = message("alternate = [[1, 3], [2]]", "alternate = [[1, 1], [2]]");
    assert_mentions(&m, &["cables[0].sheaves", "sheave 1 appears twice"]);
}

/// SMALL with a second cable from a new winch W2 over `sheave` to a new dead end D2, with
/// `extra` lines in its table.
fn with_second_cable(sheave: u32, extra: &str) -> String {
    let text = SMALL.to_string()
        + &format!("\n[[cables]]\nname = \"second\"\nfrom = \"W2\"\nto = \"D2\"\nsheaves = [{sheave}]\nstiffness = [\"k2\", \"k2\"]\n{extra}");
    text.replace(
        "D = { kind = \"dead_end\", point = [-55.0, 15.0] }",
        "D = { kind = \"dead_end\", point = [-55.0, 15.0] }\nW2 = { kind = \"winch\", point = [-40.0, 15.0] }\nD2 = { kind = \"dead_end\", point = [-45.0, 15.0] }",
    )
}

#[test]
fn sheave_used_by_two_cables() {
    let text = with_second_cable(2, "");
    let m = Reeving::from_str(&text, Path::new("bad.toml"), text.as_bytes()).unwrap_err().to_string();
    assert_mentions(&m, &["cables[1].sheaves", "sheave 2 is already used by cable 'main' (cables[0]); this is cable '"]);
}

#[test]
fn path_must_start_and_end_at_a_terminal() {
    let m = message("from = \"W\"", "from = \"C\"");
    assert_mentions(&m, &["cables[0].from", "'C' is not a terminal", "must start and end at a winch or dead end"]);
}

#[test]
fn zero_or_negative_stiffness_mass_or_radius() {
    let m = message("k2 = { value = 1.0e6", "k2 = { value = -1.0e6");
    assert_mentions(&m, &["parameters.k2", "must be positive"]);
    let m = message("stiffness = [\"k3\", \"k2\", \"k2\", \"k1\"]", "stiffness = [\"k3\", 0.0, \"k2\", \"k1\"]");
    assert_mentions(&m, &["cables[0].stiffness[1]", "0 must be positive"]);
    let m = message("m1 = { value = 2000.0", "m1 = { value = 0.0");
    assert_mentions(&m, &["parameters.m1", "must be positive"]);
    let m = message("radius = 0.5", "radius = -0.5");
    assert_mentions(&m, &["sheave_blocks[0].radius", "must be positive"]);
}

#[test]
fn load_cell_on_a_winch() {
    let m = message("load_cell = \"to\"", "load_cell = \"from\"");
    assert_mentions(&m, &["cables[0].load_cell", "terminal 'W' is a winch", "dead end"]);
}

#[test]
fn set_overriding_an_unknown_name() {
    let text = SMALL.to_string() + "\n[sets.stiff]\nvalues = { K9 = 1.0 }\n";
    let m = Reeving::from_str(&text, Path::new("bad.toml"), text.as_bytes()).unwrap_err().to_string();
    assert_mentions(&m, &["sets.stiff.values.K9", "unknown parameter"]);
}

#[test]
fn set_with_an_invalid_value() {
    let text = SMALL.to_string() + "\n[sets.broken]\nvalues = { k2 = -5.0 }\n";
    let m = Reeving::from_str(&text, Path::new("bad.toml"), text.as_bytes()).unwrap_err().to_string();
    assert_mentions(&m, &["sets.broken.values.k2", "must be positive"]);
}

#[test]
fn a_cable_that_does_not_hold_the_stinger_is_refused() {
    // The bottom sheave moved to the ship: no segment has an end on the stinger.
    let text = SMALL.replace("carrier = \"stinger\"\npoint = \"B\"", "carrier = \"ship\"\npoint = [-60.0, 10.0]");
    let m = Reeving::from_str(&text, Path::new("bad.toml"), text.as_bytes()).unwrap_err().to_string();
    assert_mentions(&m, &["cables[0]", "cable 'main' does not hold the stinger: no segment of it stretches when the stinger rotates"]);
    // The bottom sheave at the hinge: its segments turn with the stinger about their own end
    // and stretch by nothing.
    let m = message("point = \"B\"", "point = \"A\"");
    assert_mentions(&m, &["cables[0]", "does not hold the stinger"]);
}

#[test]
fn unrestrained_stinger_gives_a_singular_stiffness_matrix() {
    // A rope that holds the stinger whose stiffness vanishes to rounding leaves phi
    // restrained by nothing but a CoG level with the hinge for the rod (the tip mass below
    // gives a pendulum term, so lift it to hinge height too).
    let text = SMALL
        .replace("k1 = { value = 3.0e6", "k1 = { value = 1e-300")
        .replace("k2 = { value = 1.0e6", "k2 = { value = 1e-300")
        .replace("P2 = [-70.0, 3.0]", "P2 = [-70.0, 5.0]");
    let m = Reeving::from_str(&text, Path::new("bad.toml"), text.as_bytes()).unwrap_err().to_string();
    assert_mentions(&m, &["[parameters]", "stiffness matrix is singular or not positive definite", "not restrained"]);
}

#[test]
fn sheave_ids_are_positive_few_enough_and_written_plainly() {
    // A typo in a range is refused at once (it used to build a model of 440 000 sheaves).
    let m = message("sheaves = [1, 3]", "sheaves = \"1-440000\"");
    assert_mentions(&m, &["sheave_blocks[0].sheaves", "440000 sheave ids: a model has at most 1000"]);
    // The limit is the model's: two blocks of 600 sheaves are too many together.
    let text = SMALL.replace("sheaves = [1, 3]", "sheaves = \"1, 3, 10-607\"").replace("sheaves = [2]", "sheaves = \"2, 700-1298\"");
    let m = Reeving::from_str(&text, Path::new("bad.toml"), text.as_bytes()).unwrap_err().to_string();
    assert_mentions(&m, &["sheave_blocks[1].sheaves", "1200 sheaves with the blocks before it: a model has at most 1000"]);
    // One sheave in an alternating run: the second list may be empty. The cable then runs
    // from the winch over the bottom sheave to the dead end, without the top block.
    let top = "[[sheave_blocks]]\nname = \"top\"\ncarrier = \"ship\"\npoint = \"C\"\nsheaves = [1, 3]\nradius = 0.5\nmass = \"ms\"\n\n";
    assert!(SMALL.contains(top));
    let one = SMALL.replace(top, "").replace("alternate = [[1, 3], [2]]", "alternate = [[2], []]").replace("[\"k3\", \"k2\", \"k2\", \"k1\"]", "[\"k3\", \"k1\"]").replace("k2 = { value = 1.0e6, unit = \"N/m\" }\n", "");
    if let Err(e) = Reeving::from_str(&one, Path::new("one.toml"), one.as_bytes()) {
        panic!("an alternating run of one sheave is valid: {e}");
    }
    let m = message("sheaves = [2]", "sheaves = [0]");
    assert_mentions(&m, &["sheave_blocks[1].sheaves", "sheave ids start at 1"]);
    let m = message("sheaves = [2]", "sheaves = []");
    assert_mentions(&m, &["sheave_blocks[1].sheaves", "no sheave ids given"]);
    // A position keyed "02" was checked as sheave 2 and then never applied.
    let m = message("sheaves = [2]", "sheaves = [2]\npositions = { \"02\" = [-60.0, 4.0] }");
    assert_mentions(&m, &["sheave_blocks[1].positions.02", "write the sheave id as 2"]);
    assert!(load_with("sheaves = [2]", "sheaves = [2]\npositions = { \"2\" = [-60.0, 4.0] }").is_ok());
}

#[test]
fn names_of_blocks_and_parts_are_unique() {
    let m = message("name = \"bottom\"", "name = \"top\"");
    assert_mentions(&m, &["sheave_blocks[1].name", "'top' is also the name of sheave_blocks[0]"]);
    let m = message("name = \"tip\"", "name = \"rod\"");
    assert_mentions(&m, &["stinger.parts[1].name", "'rod' is also the name of stinger.parts[0]"]);
}

#[test]
fn coordinates_are_metres_near_the_ship() {
    let m = message("C = [-60.0, 15.0]", "C = [-1e300, 15.0]");
    assert_mentions(&m, &["points.C", "lies more than 10000 m from the ship's CoG"]);
}

#[test]
fn a_parameter_is_in_the_si_unit_of_its_use_and_is_one_quantity() {
    // The model converts nothing: a mass in tonnes was taken as kilograms.
    let m = message("m1 = { value = 2000.0, unit = \"kg\" }", "m1 = { value = 2.0, unit = \"t\" }");
    assert_mentions(&m, &["parameters.m1", "its unit is 't', but stinger.parts[0].mass takes kg"]);
    let m = message("g = 9.81", "g = { value = 9.81, unit = \"kg\" }");
    assert_mentions(&m, &["parameters.g", "its unit is 'kg', but gravity takes m/s2"]);
    // Spellings of one unit are one unit.
    assert!(load_with("g = 9.81", "g = { value = 9.81, unit = \"m/s^2\" }").is_ok());
    assert!(load_with("g = 9.81", "g = { value = 9.81, unit = \"m s^-2\" }").is_ok());
    use hangoff_generator::validate::same_unit;
    for (a, b) in [("[-]", "1"), ("-", "1"), ("", "1"), ("N.m.s", "N.m.s/rad"), ("kg.m2/s", "N.m.s/rad"), ("N\u{22c5}m\u{22c5}s/rad", "N.m.s/rad"), ("kg m\u{b2}", "kg.m2"), ("s^-1", "1/s"), ("s\u{207b}\u{b9}", "1/s"), ("Pa", "N/m2"), ("[N/m]", "N/m")] {
        assert!(same_unit(a, b), "'{a}' is '{b}'");
    }
    for (a, b) in [("kN", "N"), ("t", "kg"), ("deg", "rad"), ("mm", "m"), ("N/m2", "N/m"), ("%", "1")] {
        assert!(!same_unit(a, b), "'{a}' is not '{b}'");
    }
    assert!(load_with("k1 = { value = 3.0e6, unit = \"N/m\" }", "k1 = { value = 3.0e6, unit = \" N / m \" }").is_ok());
    // A parameter without a unit serving as a mass and as a stiffness (its value passed
    // both checks: positive) is refused.
    let text = SMALL.replace("m2 = { value = 500.0, unit = \"kg\" }", "m2 = 500.0").replace("\"k2\", \"k1\"]", "\"k2\", \"m2\"]");
    let m = Reeving::from_str(&text, Path::new("bad.toml"), text.as_bytes()).unwrap_err().to_string();
    assert_mentions(&m, &["cables[0].stiffness[3]", "'m2' is in N/m here but in kg as stinger.parts[1].mass"]);
}

#[test]
fn every_cable_has_a_load_cell_and_every_rope_is_used() {
    // A second cable, over a new sheave 4 of the bottom block, without a load cell would
    // be left out of total_force.
    let text = with_second_cable(4, "").replace("sheaves = [2]", "sheaves = [2, 4]");
    let m = Reeving::from_str(&text, Path::new("bad.toml"), text.as_bytes()).unwrap_err().to_string();
    assert_mentions(&m, &["cables[1].load_cell", "cable 'second' has none: total_force sums the load cells"]);
    let with_cell = with_second_cable(4, "load_cell = \"to\"\n").replace("sheaves = [2]", "sheaves = [2, 4]");
    if let Err(e) = Reeving::from_str(&with_cell, Path::new("bad.toml"), with_cell.as_bytes()) {
        panic!("two cables with load cells are valid: {e}");
    }
    let text = SMALL.to_string() + "\n[ropes.spare]\nyoungs_modulus = 1.0e11\nmetallic_area = 0.002\nmass_per_metre = 20.0\n";
    let m = Reeving::from_str(&text, Path::new("bad.toml"), text.as_bytes()).unwrap_err().to_string();
    assert_mentions(&m, &["ropes.spare", "no cable segment uses this rope"]);
}

#[test]
fn unknown_keys_are_rejected_not_ignored() {
    let m = message("radius = 0.5", "radius = 0.5\nraduis = 0.6");
    assert_mentions(&m, &["unknown field `raduis`"]);
    let m = message("load_cell = \"to\"", "load_cel = \"to\"");
    assert_mentions(&m, &["load_cel"]);
}

/// Fields that take one of several kinds of value (a number or a table, a list or a table,
/// ...) report what is wrong inside the kind given, not only that no kind matched.
#[test]
fn fields_of_several_kinds_say_what_is_wrong_inside_the_one_given() {
    let m = message("m1 = { value = 2000.0, unit = \"kg\" }", "m1 = { value = 2000.0, units = \"kg\" }");
    assert_mentions(&m, &["line 12", "unknown field `units`, expected one of `value`, `unit`, `description`"]);
    let m = message("m1 = { value = 2000.0, unit = \"kg\" }", "m1 = \"heavy\"");
    assert_mentions(&m, &["expected a number or a table { value = ..., unit = \"...\", description = \"...\" }, found a string"]);
    let m = message("k1 = { value = 3.0e6", "k1 = { value = \"3e6\"");
    assert_mentions(&m, &["invalid type: string \"3e6\", expected a number"]);
    let m = message("sheaves = { alternate = [[1, 3], [2]] }", "sheaves = { alternat = [[1, 3], [2]] }");
    assert_mentions(&m, &["unknown field `alternat`, expected `alternate`"]);
    let m = message("sheaves = { alternate = [[1, 3], [2]] }", "sheaves = { alternate = [[1, 3], 2] }");
    assert_mentions(&m, &["expected a list of sheave ids or a range string like \"1-6, 13-18\", found an integer"]);
    let m = message("stiffness = [\"k3\", \"k2\", \"k2\", \"k1\"]", "stiffness = { first = \"k3\", other = \"k2\", last = \"k1\" }");
    assert_mentions(&m, &["unknown field `other`, expected one of `first`, `last`, `others`"]);
    let m = message("stiffness = [\"k3\", \"k2\", \"k2\", \"k1\"]", "stiffness = [\"k3\", true, \"k2\", \"k1\"]");
    assert_mentions(&m, &["expected a number or the name of a parameter, found a boolean"]);
    let m = message("stiffness = [\"k3\", \"k2\", \"k2\", \"k1\"]", "stiffness = [\"k3\", { rop = \"r\" }, \"k2\", \"k1\"]");
    assert_mentions(&m, &["unknown field `rop`, expected `rope`"]);
    let m = message("point = \"C\"", "point = 3");
    assert_mentions(&m, &["expected coordinates [x, z] or the name of a point, found an integer"]);
    // An integer is a number wherever a number is asked for.
    assert!(load_with("m1 = { value = 2000.0, unit = \"kg\" }", "m1 = 2000").is_ok());
}

/// TOML's reader lets serde take the first two numbers of a longer list: `[x, y, z]` from a
/// 3-D drawing must not silently become the point (x, y).
#[test]
fn coordinates_are_exactly_two_numbers() {
    // A map of points is read as a whole, so the line is its table's ([points], line 19)
    // and the message names the point.
    let m = message("A = [-50.0, 5.0]", "A = [-50.0, 0.0, 5.0]");
    assert_mentions(&m, &["line 19", "the coordinates of 'A' must be [x, z] in metres (2 numbers), found 3 numbers"]);
    let m = message("P2 = [-70.0, 3.0]", "P2 = [-70.0]");
    assert_mentions(&m, &["the coordinates of 'P2' must be [x, z] in metres (2 numbers), found 1 number"]);
    let m = message("point = [-50.0, 15.0]", "point = [-50.0, 15.0, 0.0]");
    assert_mentions(&m, &["the coordinates must be [x, z] in metres (2 numbers), found 3 numbers"]);
    let m = message("point = \"C\"", "point = [-60.0, 15.0, 1.0]");
    assert_mentions(&m, &["found 3 numbers"]);
}

/// Modal damping names every mode exactly once: a gap left modes undamped without a word
/// (their damping ratio came out as 1e-19), and of two entries for a mode the later won.
#[test]
fn modal_damping_covers_every_mode_once() {
    // The paper reeving has 4 DOFs: the stinger and three sheaves.
    let with = |modal: &str| SMALL.replacen("[parameters]\n", "[parameters]\nzeta = 0.05\n", 1) + &format!("\n[damping]\nmodel = \"modal\"\nmodal = [{modal}]\n");
    let load = |text: String| Reeving::from_str(&text, Path::new("bad.toml"), text.as_bytes());
    if let Err(e) = load(with("{ modes = \"1\", zeta = \"zeta\" }, { modes = \"2-\", zeta = \"zeta\" }")) {
        panic!("every mode once is valid: {e}");
    }
    let m = load(with("{ modes = \"1\", zeta = \"zeta\" }, { modes = \"3-\", zeta = \"zeta\" }")).unwrap_err().to_string();
    assert_mentions(&m, &["damping.modal", "mode 2 of the model's 4 has no damping"]);
    let m = load(with("{ modes = \"1-3\", zeta = \"zeta\" }, { modes = \"3-\", zeta = \"zeta\" }")).unwrap_err().to_string();
    assert_mentions(&m, &["damping.modal[1].modes", "mode 3 is also in damping.modal[0]"]);
    let m = load(with("{ modes = \"1\", zeta = \"zeta\" }, { modes = \"2-4500\", zeta = \"zeta\" }")).unwrap_err().to_string();
    assert_mentions(&m, &["damping.modal[1].modes", "the model has only 4 modes"]);
}

/// A set asking for a damping model the file does not define says what is missing: the
/// whole [damping] section when there is none, else the entry, with the models it has.
#[test]
fn a_sets_undefined_damping_model_names_what_is_missing() {
    let load = |text: String| Reeving::from_str(&text, Path::new("bad.toml"), text.as_bytes());
    let set = "\n[sets.soft]\ndamping = \"viscous\"\n";
    let m = load(SMALL.to_string() + set).unwrap_err().to_string();
    assert_mentions(&m, &["sets.soft.damping", "damping model 'viscous' is not defined: the file has no [damping] section, so only 'none' is available"]);
    let rayleigh = "\n[damping]\nmodel = \"rayleigh\"\nrayleigh = { a = 0.1, b = 0.001 }\n";
    let m = load(SMALL.to_string() + rayleigh + set).unwrap_err().to_string();
    assert_mentions(&m, &["sets.soft.damping", "damping model 'viscous' is not defined in [damping] (it defines 'none', 'rayleigh'; add a `viscous` entry)"]);
    let m = load(SMALL.to_string() + "\n[damping]\nmodel = \"modal\"\n").unwrap_err().to_string();
    assert_mentions(&m, &["damping.model", "damping model 'modal' is not defined in [damping] (it defines 'none'; add a `modal` entry)"]);
}

/// A damping value that passes its check (not negative) but overflows the damping matrix
/// is refused when the file is loaded, naming the value, not at the matrix's first use
/// with a bare "damping[0] = inf".
#[test]
fn a_damping_value_that_overflows_is_refused_at_load_naming_it() {
    let text = SMALL.replacen("[parameters]\n", "[parameters]\nbeta = 1e300\n", 1) + "\n[damping]\nmodel = \"rope\"\nrope = { beta = \"beta\" }\n";
    let m = Reeving::from_str(&text, Path::new("bad.toml"), text.as_bytes()).unwrap_err().to_string();
    assert_mentions(&m, &["bad.toml", "[parameters]", "the damping matrix is not finite", "parameter beta = 1e300 is far beyond any physical value"]);
}

/// A cable that runs straight past a sheave (the winch moved directly above the top block,
/// so the rope comes down onto sheave 1 and goes on down to the bottom block) is refused,
/// naming the sheave and its turn; every shipped reeving turns its ropes by several times
/// the limit at least (Audacia by 7.7 degrees at the least).
#[test]
fn a_cable_that_runs_straight_past_a_sheave_is_refused() {
    let m = message("W = { kind = \"winch\", point = [-50.0, 15.0] }", "W = { kind = \"winch\", point = [-60.0, 25.0] }");
    assert_mentions(&m, &["cables[0].sheaves", "sheave 1: the rope runs straight past it (it turns by 0.000 degrees there, less than 1 degree)"]);
    for file in ["vessels/audacia.toml", "vessels/coastal_lay.toml", "vessels/examples/paper.toml"] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(file);
        let r = Reeving::load(&path).unwrap();
        let least = r.model.sheave_contacts().iter().map(|c| c.wrap_angle).fold(f64::INFINITY, f64::min);
        assert!(least > 5f64.to_radians(), "{file}: the least wrap is {} degrees", least.to_degrees());
    }
}

#[test]
fn unused_parameter_is_reported() {
    let m = message("g = 9.81", "g = 9.81\nk4 = 1.0");
    assert_mentions(&m, &["parameters.k4", "never used"]);
}

#[test]
fn unknown_parameter_reference() {
    let m = message("mass = \"m2\"", "mass = \"m_tip\"");
    assert_mentions(&m, &["stinger.parts[1].mass", "unknown parameter 'm_tip'"]);
}

#[test]
fn unknown_set_is_an_error() {
    let r = load_with("name = \"paper\"", "name = \"paper\"").unwrap();
    let m = r.set(Some("nope")).unwrap_err().to_string();
    assert!(m.contains("no parameter set named 'nope'"), "{m}");
    // The small reeving has no sets: that is said, not an empty list.
    assert!(r.model.sets.is_empty());
    assert!(m.ends_with("(the file defines no [sets]; leave --set out to use its own values)"), "{m}");
    let audacia = Reeving::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../vessels/audacia.toml")).unwrap();
    let m = audacia.set(Some("nope")).unwrap_err().to_string();
    assert!(m.ends_with("no parameter set named 'nope' (the file has: adjusted, adjusted_modal, base, base_modal)"), "{m}");
}

#[test]
fn missing_file_names_the_file() {
    let m = Reeving::load(Path::new("/nonexistent/vessel.toml")).unwrap_err().to_string();
    assert!(m.starts_with("/nonexistent/vessel.toml: cannot read"), "{m}");
}

#[test]
fn nothing_is_generated_for_a_bad_file() {
    let dir = std::env::temp_dir().join(format!("hangoff-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, SMALL.replace("radius = 0.5", "radius = 0.0")).unwrap();
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    assert!(hangoff_generator::generate_fmu_sources(&bad, None, &out).is_err());
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 0, "no file may be written");
    std::fs::remove_dir_all(&dir).unwrap();
}

fn appended(extra: &str) -> String {
    let text = SMALL.to_string() + extra;
    match Reeving::from_str(&text, Path::new("bad.toml"), text.as_bytes()) {
        Ok(_) => panic!("appending {extra:?} should have been rejected"),
        Err(e) => e.to_string(),
    }
}

fn appended_ok(extra: &str) -> bool {
    let text = SMALL.to_string() + extra;
    Reeving::from_str(&text, Path::new("ok.toml"), text.as_bytes()).map_err(|e| eprintln!("{e}")).is_ok()
}

#[test]
fn negative_friction_constants() {
    let m = appended("\n[friction]\ncoefficient = -0.001\n");
    assert_mentions(&m, &["friction.coefficient", "-0.001 must not be negative"]);
    let m = appended("\n[friction]\nbore_diameter = -0.2\n");
    assert_mentions(&m, &["friction.bore_diameter", "-0.2 must not be negative"]);
    let m = appended("\n[friction]\nbore = 0.2\n");
    assert_mentions(&m, &["unknown field `bore`"]);
    let m = appended("\n[sets.x]\nvalues = { friction_coefficient = -1.0 }\n");
    assert_mentions(&m, &["sets.x.values.friction_coefficient", "must not be negative"]);
    // Values no bearing has: a coefficient of 50, and a bore wider than the paper's 1 m
    // sheaves it sits in (in the file and in a set).
    let m = appended("\n[friction]\ncoefficient = 50.0\n");
    assert_mentions(&m, &["friction.coefficient", "50 must be below 1"]);
    let m = appended("\n[friction]\nbore_diameter = 100.0\n");
    assert_mentions(&m, &["friction.bore_diameter", "100 must be smaller than the sheaves"]);
    let m = appended("\n[sets.x]\nvalues = { bore_diameter = 1.0 }\n");
    assert_mentions(&m, &["sets.x.values.bore_diameter", "must be smaller than the sheaves"]);
    assert!(appended_ok("\n[sets.x]\nvalues = { bore_diameter = 0.99, friction_coefficient = 0.5 }\n"));
    // Sheaves of 0.2 m, smaller than the default bore (Audacia's): the message says where
    // to give the right one.
    let m = message("radius = 0.5\nmass = \"ms\"\n\n[[sheave_blocks]]", "radius = 0.1\nmass = \"ms\"\n\n[[sheave_blocks]]");
    assert_mentions(&m, &["friction.bore_diameter", "0.25 (the default; give `bore_diameter` in [friction]) must be smaller than the sheaves"]);
}

#[test]
fn water_level_at_or_above_the_hinge_and_negative_density() {
    // The hinge A is at z = 5.
    for level in ["5.0", "12.0"] {
        let m = appended(&format!("\n[buoyancy]\nwater_level = {level}\n"));
        assert_mentions(&m, &["buoyancy.water_level", "must lie below the stinger's hinge A"]);
    }
    let m = appended("\n[buoyancy]\nwater_level = 4.99\nwater_density = -1025.0\n");
    assert_mentions(&m, &["buoyancy.water_density", "must not be negative"]);
    let m = appended("\n[sets.flood]\nvalues = { water_level = 6.0 }\n");
    assert_mentions(&m, &["sets.flood.values.water_level", "must lie below"]);
    let text = SMALL.to_string() + "\n[buoyancy]\nwater_level = 4.99\n";
    assert!(Reeving::from_str(&text, Path::new("ok.toml"), text.as_bytes()).is_ok());
}

#[test]
fn reserved_parameter_names() {
    let m = message("g = 9.81", "g = 9.81\nwater_level = -3.0");
    assert_mentions(&m, &["parameters.water_level", "reserved", "`water_level` in [buoyancy]"]);
    let m = message("g = 9.81", "g = 9.81\nfriction_coefficient = 0.1");
    assert_mentions(&m, &["parameters.friction_coefficient", "`coefficient` in [friction]"]);
    // Nor can another field refer to one.
    let m = message("mass = \"m2\"", "mass = \"water_density\"");
    assert_mentions(&m, &["stinger.parts[1].mass", "unknown parameter 'water_density'"]);
}

#[test]
fn displaced_volumes_fit_the_part() {
    let m = message("at = \"P2\"", "at = \"P2\"\ndisplaced_volume_per_m = 0.1");
    assert_mentions(&m, &["stinger.parts[1].displaced_volume_per_m", "only a `rod` part has a length"]);
    let m = message("rod = { from = \"A\", to = \"P1\" }", "rod = { from = \"A\", to = \"P1\" }\ndisplaced_volume = 0.1");
    assert_mentions(&m, &["stinger.parts[0].displaced_volume", "displaced_volume_per_m"]);
    let m = message("at = \"P2\"", "at = \"P2\"\ndisplaced_volume = -0.1");
    assert_mentions(&m, &["stinger.parts[1].displaced_volume", "-0.1 must be a non-negative volume"]);
    let m = message("at = \"P2\"", "at = \"P2\"\ndisplaced_volume = 0.1\ndisplaced_volume_per_m = 0.1");
    assert_mentions(&m, &["stinger.parts[1]", "not both"]);
}

/// A parameter is an FMU variable and a name in the printed equations: a name another FMU
/// variable, a DOF or the input tables' `time` has would be declared twice in
/// modelDescription.xml (importers refuse the FMU) or read as that DOF.
#[test]
fn a_parameter_cannot_take_the_name_of_another_fmu_variable_or_a_dof() {
    for (name, what) in [
        ("heave", "'heave' is also an input of the FMU"),
        ("pitch_acc", "'pitch_acc' is also an input of the FMU"),
        ("phi", "'phi' is also an output of the FMU"),
        ("total_force", "'total_force' is also an output of the FMU"),
        ("load_cell_main", "'load_cell_main' is also an output of the FMU"),
        ("any_slack", "'any_slack' is also an output of the FMU"),
        ("friction", "'friction' is also one of the FMU's own parameters (the model switches)"),
        ("damping_model", "'damping_model' is also one of the FMU's own parameters"),
        ("alpha_2", "'alpha_2' is also a degree of freedom of the model"),
        ("time", "'time' is the independent variable of every input table"),
    ] {
        let text = SMALL.replacen("k3 = {", &format!("{name} = {{"), 1).replacen("\"k3\"", &format!("\"{name}\""), 1);
        let m = match Reeving::from_str(&text, Path::new("bad.toml"), text.as_bytes()) {
            Ok(_) => panic!("a parameter named '{name}' was accepted"),
            Err(e) => e.to_string(),
        };
        assert_mentions(&m, &[&format!("parameters.{name}"), what, "give the parameter another name"]);
    }
}

/// The generated code names each parameter by a constant of its upper-cased name.
#[test]
fn parameter_names_differing_only_in_case_are_refused() {
    let text = SMALL.replacen("k3 = {", "K2 = {", 1).replacen("\"k3\"", "\"K2\"", 1);
    let m = Reeving::from_str(&text, Path::new("bad.toml"), text.as_bytes()).unwrap_err().to_string();
    assert_mentions(&m, &["parameters.k2", "'k2' and 'K2' differ only in case", "give 'k2' another name"]);
    // Against a parameter every model has, the file's own is named.
    let text = SMALL.replacen("k3 = {", "G = {", 1).replacen("\"k3\"", "\"G\"", 1).replacen("g = 9.81\n", "", 1);
    let m = Reeving::from_str(&text, Path::new("bad.toml"), text.as_bytes()).unwrap_err().to_string();
    assert_mentions(&m, &["parameters.G", "'G' and 'g' (a parameter every model has) differ only in case"]);
}

/// Names and descriptions go into generated Rust comments and modelDescription.xml: a line
/// end in a set name ended the comment, and what followed was compiled into the FMU; a
/// control character made the XML ill-formed; a vessel name of thousands of characters
/// named a library file no file system takes.
#[test]
fn names_and_texts_that_generated_code_cannot_carry_are_refused() {
    let set = |name: &str| format!("{SMALL}\n[sets.\"{name}\"]\ndescription = \"d\"\n");
    for bad in ["x\\ncompile_error!(\\\"injected\\\");\\n//", "two words", "-flag", ""] {
        let text = set(bad);
        let m = Reeving::from_str(&text, Path::new("bad.toml"), text.as_bytes()).unwrap_err().to_string();
        assert_mentions(&m, &["sets.", "a set name must be letters, digits, '_' and '-', not starting with '-'"]);
    }
    let text = set("heavy-block_2");
    assert!(Reeving::from_str(&text, Path::new("ok.toml"), text.as_bytes()).is_ok(), "letters, digits, '_' and '-' make a set name");
    let m = message("name = \"paper\"", "name = \"pa\\u0000per\"");
    assert_mentions(&m, &["vessel.name", "contains the control character '\\0': write plain text on one line"]);
    let m = message("m1 = { value = 2000.0, unit = \"kg\" }", "m1 = { value = 2000.0, unit = \"kg\", description = \"rod\\u0001mass\" }");
    assert_mentions(&m, &["parameters.m1.description", "control character '\\u{1}'"]);
    // A description may run over lines.
    assert!(load_with("m1 = { value = 2000.0, unit = \"kg\" }", "m1 = { value = 2000.0, unit = \"kg\", description = \"rod\\nmass\" }").is_ok());
    let long = "v".repeat(65);
    let m = message("name = \"paper\"", &format!("name = \"{long}\""));
    assert_mentions(&m, &["vessel.name", "65 characters: at most 64"]);
    assert!(load_with("name = \"paper\"", &format!("name = \"{}\"", "v".repeat(64))).is_ok());
}

/// A point of the other body is a carrier mix-up, and said so: "unknown point (declare it)"
/// would have the user declare a second point of the same name.
#[test]
fn a_point_of_the_other_body_is_named_as_such() {
    let m = message("carrier = \"stinger\"", "carrier = \"ship\"");
    assert_mentions(&m, &["sheave_blocks[1].point", "'B' is a stinger point (it moves with the stinger): this needs a ship point from [points] (or the block has carrier = \"stinger\")"]);
    let m = message("at = \"P2\"", "at = \"C\"");
    assert_mentions(&m, &["stinger.parts[1].at", "'C' is a ship point: this needs a stinger point from [stinger.points]"]);
    assert!(!m.contains("carrier"), "{m}");
}

/// A value far beyond any vessel's overflows the matrices, which then look unrestrained:
/// the message names the value as the likelier cause instead of an unrestrained cable.
#[test]
fn a_value_that_overflows_the_matrices_is_named() {
    let m = message("k2 = { value = 1.0e6", "k2 = { value = 1.0e300");
    assert_mentions(&m, &["the stiffness matrix is singular or not positive definite: ", "; parameter k2 = 1e300 is far beyond any physical value, and likelier the cause"]);
}

/// A sheave no cable runs over is named with its block and the line the block's sheaves
/// are listed on (paper.toml's bottom block at line 53).
#[test]
fn a_sheave_on_no_cable_is_named_with_its_blocks_line() {
    let msg = message("sheaves = [2]", "sheaves = [2, 4]");
    assert_mentions(&msg, &["bad.toml:53: sheave_blocks[1].sheaves", "sheave 4 of block 'bottom' is on no cable"]);
}
