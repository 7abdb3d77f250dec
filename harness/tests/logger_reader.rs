//! Logger reader: channel map, SI conversion, malformed-line and skip behaviour, and the
//! bad-input errors, on the fixtures in tests/data/logger/.

use std::io::Cursor;
use std::path::{Path, PathBuf};

use hangoff::logger::{read_logger, read_logger_file, read_logger_files, ChannelMap, LoggerError, ReadOptions, Role, Timestamp};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/logger").join(name)
}

fn map() -> ChannelMap {
    ChannelMap::load(&data("map.toml")).expect("fixture map loads")
}

const TON: f64 = 9_806.65; // N per tonne-force

#[test]
fn reads_mapped_channels_in_si_units() {
    let d = read_logger_file(&data("gaps_jitter.csv"), &map(), &ReadOptions::default()).unwrap();
    assert_eq!(d.origin, Timestamp::parse("2015-01-05 00:00:02.290").unwrap());
    let names: Vec<&str> = d.channels.iter().map(|c| c.spec.name.as_str()).collect();
    assert_eq!(names, ["heave", "pitch", "load_cell_1", "surge"]);

    let heave = d.by_role(Role::Heave).unwrap();
    assert_eq!(heave.si_unit, "m");
    assert_eq!(heave.values(), vec![-0.074, -0.050, -0.020, 0.030, 0.041]);
    let t = heave.times_since(d.origin);
    for (a, b) in t.iter().zip([0.0, 1.003, 1.998, 5.001, 5.999]) {
        assert!((a - b).abs() < 1e-9, "{t:?}");
    }

    // Pitch is logged in degrees: 0.50 deg = 0.50·π/180 rad. The status-0 line is dropped.
    let pitch = d.channel("pitch").unwrap();
    assert_eq!(pitch.si_unit, "rad");
    assert_eq!(pitch.samples.len(), 5);
    assert!((pitch.samples[0].value - 0.50_f64.to_radians()).abs() < 1e-15);
    assert_eq!(pitch.rejected_status, 1);

    // Cable loads are logged in tons: 1930.5 t = 1930.5·9806.65 N.
    let load = d.channel("load_cell_1").unwrap();
    assert_eq!(load.si_unit, "N");
    assert!((load.samples[0].value - 1930.5 * TON).abs() < 1e-6);
    assert_eq!(load.samples[0].status, 1);

    // The optional surge channel never appears: no error, no samples.
    assert!(d.channel("surge").unwrap().samples.is_empty());

    let s = &d.stats;
    assert_eq!(s.lines, 18);
    assert_eq!(s.unmapped_lines, 1, "the text-valued GPS status line is counted, not parsed");
    assert_eq!(s.samples, 16);
    assert_eq!(s.rejected_status, 1);
    assert_eq!(s.skipped_malformed, 0);
    assert_eq!(s.out_of_order, 0);
}

#[test]
fn malformed_line_fails_with_file_and_line() {
    let err = read_logger_file(&data("malformed.csv"), &map(), &ReadOptions::default()).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, LoggerError::Malformed { line: 4, .. }), "{err:?}");
    assert!(msg.contains("malformed.csv:4: malformed line"), "{msg}");
    assert!(msg.contains("expected 4 comma-separated fields"), "{msg}");
}

#[test]
fn skipping_malformed_lines_counts_them() {
    let options = ReadOptions { skip_malformed: true, ..ReadOptions::default() };
    let d = read_logger_file(&data("malformed.csv"), &map(), &options).unwrap();
    let s = &d.stats;
    // Lines 4 (3 fields), 5 (hour 25), 7 (value n/a), 8 (status ok), 9 (open quote); line 6 is blank.
    assert_eq!(s.skipped_malformed, 5);
    assert_eq!(s.blank_lines, 1);
    let lines: Vec<usize> = s.skipped_examples.iter().map(|e| e.line).collect();
    assert_eq!(lines, [4, 5, 7, 8, 9]);
    let reasons: Vec<&str> = s.skipped_examples.iter().map(|e| e.reason.as_str()).collect();
    assert!(reasons[1].contains("no such time of day"), "{reasons:?}");
    assert!(reasons[2].contains("value `n/a` is not a number"), "{reasons:?}");
    assert!(reasons[3].contains("status flag `ok` is not an integer"), "{reasons:?}");
    assert!(reasons[4].contains("unterminated quote"), "{reasons:?}");
    assert_eq!(d.channel("heave").unwrap().samples.len(), 2);
    assert_eq!(d.channel("pitch").unwrap().samples.len(), 2);
    assert_eq!(d.channel("load_cell_1").unwrap().samples.len(), 2);
}

#[test]
fn empty_and_blank_files_are_errors() {
    for name in ["empty.csv", "blank.csv"] {
        let err = read_logger_file(&data(name), &map(), &ReadOptions::default()).unwrap_err();
        assert!(matches!(err, LoggerError::Empty { .. }), "{err:?}");
        assert!(err.to_string().ends_with(&format!("{name}: the file holds no data lines")), "{err}");
    }
    let err = read_logger_files::<&Path>(&[], &map(), &ReadOptions::default()).unwrap_err();
    assert_eq!(err.to_string(), "no logger files were given");
}

#[test]
fn missing_file_names_the_path() {
    let err = read_logger_file(&data("no_such.csv"), &map(), &ReadOptions::default()).unwrap_err();
    assert!(matches!(err, LoggerError::Open { .. }));
    assert!(err.to_string().contains("no_such.csv: cannot read"), "{err}");
}

#[test]
fn required_channel_that_never_appears_is_named() {
    let mut m = map();
    m.channels.push(hangoff::logger::ChannelSpec {
        name: "roll".into(),
        role: Role::Roll,
        tag: "AU-413L6-SER-001.ROOT.PHOCT.Roll".into(),
        unit: hangoff::logger::Unit::Degree,
        scale: 1.0,
        offset: 0.0,
        required: true,
    });
    let err = read_logger_file(&data("gaps_jitter.csv"), &m, &ReadOptions::default()).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, LoggerError::MissingChannels { .. }));
    assert!(msg.contains("gaps_jitter.csv"), "{msg}");
    assert!(msg.contains("mapped channel `roll` (tag `AU-413L6-SER-001.ROOT.PHOCT.Roll`) never appears"), "{msg}");

    // A channel whose every line has a rejected status is reported as such.
    let mut m = map();
    m.accepted_status = Some(vec![7]);
    let msg = read_logger_file(&data("gaps_jitter.csv"), &m, &ReadOptions::default()).unwrap_err().to_string();
    assert!(msg.contains("mapped channel `heave` (tag `AU-413L6-SER-001.ROOT.PHOCT.Heave`) appears in 5 lines but none has an accepted status"), "{msg}");
}

#[test]
fn header_lines_and_several_files() {
    let text = "tag,time,value,status\n\
                AU-413L6-SER-001.ROOT.PHOCT.Heave,\"2015-01-05 00:00:09.290\",0.02,1\n\
                AU-413L6-SER-001.ROOT.PHOCT.Heave,\"2015-01-05 00:00:01.290\",0.01,1\n\
                AU-413L6-SER-001.ROOT.PHOCT.Pitch,\"2015-01-05 00:00:09.291\",0.4,1\n\
                AU-413L6-SER-001.ROOT.SHS.LoadCell1,\"2015-01-05 00:00:09.292\",1900,1\n";
    // Without header_lines the header would pass as a line of an unmapped tag `tag`; with
    // header_lines = 1 it is not read at all.
    let opts = ReadOptions { header_lines: 1, ..ReadOptions::default() };
    let d = read_logger(Cursor::new(text), Path::new("mem.csv"), &map(), &opts).unwrap();
    assert_eq!(d.stats.unmapped_lines, 0);
    // The out-of-order heave sample is put in order and counted.
    assert_eq!(d.stats.out_of_order, 1);
    assert_eq!(d.channel("heave").unwrap().values(), vec![0.01, 0.02]);
    assert_eq!(d.origin.to_string(), "2015-01-05 00:00:01.290");

    // Two files are read as one record.
    let both = read_logger_files(&[data("gaps_jitter.csv"), data("malformed.csv")], &map(), &ReadOptions { skip_malformed: true, ..ReadOptions::default() }).unwrap();
    assert_eq!(both.stats.files.len(), 2);
    assert_eq!(both.channel("heave").unwrap().samples.len(), 7);
}

#[test]
fn channel_map_errors_are_clear() {
    let p = Path::new("bad.toml");
    let cases = [
        ("[[channel]]\nname = \"pitch\"\nrole = \"pitch\"\ntag = \"T\"\nunit = \"m\"\n", "channel `pitch` has role pitch, which needs a unit of angle, but its unit \"m\" is a unit of length"),
        (
            "[[channel]]\nname = \"a\"\nrole = \"heave\"\ntag = \"T\"\nunit = \"m\"\n[[channel]]\nname = \"b\"\nrole = \"load_cell\"\ntag = \"T\"\nunit = \"t\"\n",
            "logger tag `T` is mapped twice",
        ),
        (
            "[[channel]]\nname = \"a\"\nrole = \"heave\"\ntag = \"T\"\nunit = \"m\"\n[[channel]]\nname = \"b\"\nrole = \"heave\"\ntag = \"U\"\nunit = \"m\"\n",
            "more than one channel has the role heave (channel `b`)",
        ),
        ("[[channel]]\nname = \"a\"\nrole = \"heave\"\ntag = \"T\"\nunit = \"furlong\"\n", "unknown variant `furlong`"),
        ("[[channel]]\nname = \"a\"\nrole = \"heave\"\ntag = \"T\"\nunit = \"m\"\nscael = 2.0\n", "unknown field `scael`"),
        ("accepted_status = [1]\n", "no channels are mapped"),
    ];
    for (text, expected) in cases {
        let msg = ChannelMap::from_toml_str(text, p).unwrap_err().to_string();
        assert!(msg.starts_with("channel map bad.toml: "), "{msg}");
        assert!(msg.contains(expected), "expected `{expected}` in: {msg}");
    }
}

#[test]
fn scale_and_offset_apply_before_the_unit() {
    let text = "[[channel]]\nname = \"f\"\nrole = \"load_cell\"\ntag = \"T\"\nunit = \"kN\"\nscale = -2.0\noffset = 1.0\n";
    let m = ChannelMap::from_toml_str(text, Path::new("m.toml")).unwrap();
    let d = read_logger(Cursor::new("T,\"2015-01-05 00:00:00.000\",3.0,1\n"), Path::new("x"), &m, &ReadOptions::default()).unwrap();
    // (3·(-2) + 1) kN = -5000 N.
    assert_eq!(d.channel("f").unwrap().samples[0].value, -5000.0);
}

#[test]
fn samples_out_of_order_are_sorted_and_reported_and_two_values_for_one_stamp_refused() {
    let line = |tag: &str, t: &str, v: &str| format!("AU-413L6-SER-001.ROOT.{tag},\"2015-01-05 00:00:{t}\",{v},1\n");
    let base = [("PHOCT.Heave", "02.000", "0.1"), ("PHOCT.Pitch", "02.000", "0.5"), ("SHS.LoadCell1", "02.000", "1930")];
    let mut text: String = base.iter().map(|(a, b, c)| line(a, b, c)).collect();
    text += &line("PHOCT.Heave", "04.000", "0.3");
    // Line 5: a heave sample a second before the previous one.
    text += &line("PHOCT.Heave", "03.000", "0.2");
    let d = read_logger(Cursor::new(text.clone()), Path::new("x.csv"), &map(), &ReadOptions::default()).unwrap();
    assert_eq!(d.channel("heave").unwrap().values(), vec![0.1, 0.2, 0.3], "put in time order");
    assert_eq!(d.stats.out_of_order, 1);
    let note = d.stats.note().unwrap();
    assert!(note.contains("1 samples came before their channel's previous one and were put in time order (first x.csv:5)"), "{note}");
    // The same stamp twice with the same value is a repeated line, harmless ...
    let repeated = text.clone() + &line("PHOCT.Heave", "03.000", "0.2");
    assert!(read_logger(Cursor::new(repeated), Path::new("x.csv"), &map(), &ReadOptions::default()).is_ok());
    // ... with another value it is refused, on adjacent lines with both line numbers ...
    let conflict = text.clone() + &line("PHOCT.Heave", "03.000", "9999");
    let e = read_logger(Cursor::new(conflict.clone()), Path::new("x.csv"), &map(), &ReadOptions::default()).unwrap_err().to_string();
    assert!(e.starts_with("x.csv:6: malformed line: channel `heave` already has a sample at") && e.contains("(line 5)"), "{e}");
    // (skipped and counted with --skip-malformed, the first value kept) ...
    let d = read_logger(Cursor::new(conflict), Path::new("x.csv"), &map(), &ReadOptions { skip_malformed: true, ..ReadOptions::default() }).unwrap();
    assert_eq!((d.stats.skipped_malformed, d.channel("heave").unwrap().values()), (1, vec![0.1, 0.2, 0.3]));
    assert!(d.stats.note().unwrap().starts_with("skipped 1 malformed lines (first x.csv:6: channel `heave`"), "{:?}", d.stats.note());
    // ... and where they are apart, once sorted.
    let apart = text + &line("PHOCT.Pitch", "05.000", "0.6") + &line("PHOCT.Heave", "02.000", "0.15");
    let e = read_logger(Cursor::new(apart), Path::new("x.csv"), &map(), &ReadOptions::default()).unwrap_err().to_string();
    assert!(e.contains("channel `heave` has two samples at") && e.contains("0.1 and 0.15"), "{e}");
    // A clean read has nothing to report.
    let clean: String = base.iter().map(|(a, b, c)| line(a, b, c)).collect();
    assert_eq!(read_logger(Cursor::new(clean), Path::new("x.csv"), &map(), &ReadOptions::default()).unwrap().stats.note(), None);
}
