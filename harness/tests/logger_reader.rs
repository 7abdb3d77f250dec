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
        // A name becomes a CSV column: `lc1 [kN]` made one in "kN" holding newtons.
        (
            "[[channel]]\nname = \"lc1 [kN]\"\nrole = \"load_cell\"\ntag = \"T\"\nunit = \"kN\"\n",
            "channel name `lc1 [kN]` holds ' ': a name is letters, digits, `_`, `-` and `.` (it becomes a column of the motion record; units go in `unit`)",
        ),
        (
            "[[channel]]\nname = \"total_force\"\nrole = \"load_cell\"\ntag = \"T\"\nunit = \"t\"\n",
            "channel `total_force`: a load cell cannot be named total_force, the name of the logged total hang-off force",
        ),
        // Said as what to write, not as the Rust type serde wanted.
        ("accepted_status = [\"ok\"]\n", "invalid type: string \"ok\", expected a whole number"),
    ];
    // A channel that is read and left out of the record (role other) may be named freely.
    assert!(ChannelMap::from_toml_str("[[channel]]\nname = \"wind speed [m/s]\"\nrole = \"other\"\ntag = \"W\"\nunit = \"m\"\n", p).is_ok());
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
    assert!(e.starts_with("x.csv:1 and x.csv:7: channel `heave` has two samples at") && e.contains("0.1 and 0.15"), "{e}");
    // A clean read has nothing to report.
    let clean: String = base.iter().map(|(a, b, c)| line(a, b, c)).collect();
    assert_eq!(read_logger(Cursor::new(clean), Path::new("x.csv"), &map(), &ReadOptions::default()).unwrap().stats.note(), None);
}

/// A line of the fixture map's channels: `tag` after the common prefix, seconds after
/// 2015-01-05 00:00:00 (whole seconds and milliseconds), value.
fn logged(tag: &str, seconds: f64, value: f64) -> String {
    let (s, ms) = (seconds.floor() as i64, ((seconds - seconds.floor()) * 1000.0).round() as i64);
    format!("AU-413L6-SER-001.ROOT.{tag},\"2015-01-05 {:02}:{:02}:{:02}.{ms:03}\",{value},1\n", s / 3600, (s / 60) % 60, s % 60)
}

/// Every second from `from` to `to` [s] for heave, pitch, load cell 1 and surge.
fn steady(from: usize, to: usize) -> String {
    (from..to)
        .map(|i| {
            let t = i as f64;
            logged("PHOCT.Heave", t, 0.01 * (i % 7) as f64) + &logged("PHOCT.Pitch", t + 0.001, 0.5) + &logged("SHS.LoadCell1", t + 0.002, 45.0) + &logged("PHOCT.Surge", t + 0.003, 0.02)
        })
        .collect()
}

fn read(text: &str) -> Result<hangoff::logger::LoggerData, LoggerError> {
    read_logger(Cursor::new(text.to_string()), Path::new("x.csv"), &map(), &ReadOptions::default())
}

#[test]
fn samples_far_out_of_order_are_pointed_out_and_a_year_out_of_range_and_an_overflowing_value_refused_at_their_line() {
    // A sample half an hour before its channel's previous one: exports given out of order
    // (right once sorted) or a clock that stepped back (two passes mixed): it is sorted
    // and said, with where.
    let text = steady(0, 1800) + &logged("PHOCT.Heave", 0.5, 0.02);
    let note = read(&text).unwrap().note().unwrap();
    assert!(note.contains("1 of them more than 60 s before it (first x.csv:7201, channel `heave` at 2015-01-05 00:00:00.500, 1798.5 s before its sample at 2015-01-05 00:29:59.000)"), "{note}");
    assert!(note.contains("a logger clock that stepped back has two passes mixed now"), "{note}");
    // The second half of an export before its first: every sample is kept, in order.
    let (first, second) = (steady(0, 900), steady(900, 1800));
    let d = read(&(second + &first)).unwrap();
    assert_eq!(d.channel("heave").unwrap().samples.len(), 1800);
    assert!(d.note().unwrap().contains("more than 60 s before it"));
    // Years the stamp cannot hold (they used to wrap around to 1816).
    let e = read(&(steady(0, 2) + "AU-413L6-SER-001.ROOT.PHOCT.Heave,\"9999-12-31 23:59:59.999\",0.031,1\n")).unwrap_err().to_string();
    assert!(e.starts_with("x.csv:9: malformed line: time stamp `9999-12-31 23:59:59.999`: the year 9999 is outside 1900-2200"), "{e}");
    // A value that the unit conversion takes beyond any number (1e306 t in N).
    let e = read(&(steady(0, 2) + &logged("SHS.LoadCell1", 3.0, 1e306))).unwrap_err().to_string();
    assert!(e.starts_with("x.csv:9: malformed line: value `") && e.ends_with("` of channel `load_cell_1` is beyond any number in N (its unit, scale and offset)"), "{e}");
    // One that stays a number but is beyond any force (1e12 t: 9.8e15 N), also at its line
    // (it overflowed later, in the filter, which named no line).
    let e = read(&(steady(0, 2) + &logged("SHS.LoadCell1", 3.0, 1e12))).unwrap_err().to_string();
    assert!(e.starts_with("x.csv:9: malformed line: value `1000000000000` of channel `load_cell_1` is 9.80665e15 N") && e.contains("beyond 1e15"), "{e}");
    assert!(read(&(steady(0, 2) + &logged("SHS.LoadCell1", 3.0, 1e10))).is_ok(), "1e10 t (1e14 N) is absurd but left to the plausibility notes");
    // A byte-order mark at the start of a later line (exports concatenated) is not part of
    // the tag: the sample is read, not dropped as an unmapped channel.
    let d = read(&(steady(0, 2) + "\u{feff}" + &logged("PHOCT.Heave", 3.0, 0.5))).unwrap();
    assert_eq!(d.channel("heave").unwrap().samples.len(), 3);
    // A tab-separated export is named as such (it read as "a stray quote").
    let e = read(&steady(0, 2).replace(',', "\t")).unwrap_err().to_string();
    assert!(e.starts_with("x.csv:1: malformed line: the fields are separated by tabs; a logger export separates them by commas"), "{e}");
}

#[test]
fn channels_that_start_late_stop_early_or_read_what_no_hang_off_can_are_pointed_out() {
    // Heave stops at 600 s of an hour: held for the last 50 minutes.
    let text: String = steady(0, 3600).lines().filter(|l| {
        let minute: usize = l.split('"').nth(1).map(|t| t[14..16].parse().unwrap()).unwrap();
        !(l.contains("Heave") && minute >= 10)
    }).map(|l| format!("{l}\n")).collect();
    let note = read(&text).unwrap().note().unwrap();
    assert!(note.contains("channel `heave` has no sample in the record's last 3000 s, after 2015-01-05 00:09:59.000: the resampling holds its last value to the end"), "{note}");
    // Pitch starts at 300 s: the others' first 300 s are left out.
    let text: String = steady(0, 900).lines().filter(|l| {
        let t = l.split('"').nth(1).unwrap();
        !(l.contains("Pitch") && &t[11..19] < "00:05:00")
    }).map(|l| format!("{l}\n")).collect();
    let note = read(&text).unwrap().note().unwrap();
    assert!(note.contains("channel `pitch` starts 300 s after the first sample, at 2015-01-05 00:05:00.001: the record starts there"), "{note}");
    // A load cell that pushes, a pitch mapped in degrees but logged in another unit, and
    // samples left out for their status.
    let text = steady(0, 30).replace(",45,1\n", ",-46.1,1\n").replace(",0.5,1\n", ",25,1\n") + &logged("PHOCT.Heave", 31.0, 0.1).replace(",1\n", ",0\n");
    let note = read(&text).unwrap().note().unwrap();
    assert!(note.contains("load cell `load_cell_1` reads below zero in 30 of 30 samples (down to -452.1 kN): a rope cannot push"), "{note}");
    assert!(note.contains("pitch channel `pitch` reaches 0.4363 rad (25.0 degrees), beyond any pipelay operation"), "{note}");
    assert!(note.contains("1 samples of channel `heave` were left out for their status flag"), "{note}");
    let note = read(&(steady(0, 30) + &logged("PHOCT.Surge", 30.5, 1e6))).unwrap().note().unwrap();
    assert!(note.contains("surge channel `surge` reaches 1.0000e6 m, beyond any ship's motion"), "{note}");
    // Beyond 1e15 (m, here) a value is refused at its line: the filter overflowed on it.
    let e = read(&(steady(0, 30) + &logged("PHOCT.Surge", 30.5, 1e300))).unwrap_err().to_string();
    assert!(e.contains("of channel `surge` is 1e300 m (its unit, scale and offset): beyond 1e15"), "{e}");
    // A logger's error value in a load cell (9999 t against 45 t): the filter would spread it.
    let note = read(&(steady(0, 30) + &logged("SHS.LoadCell1", 30.5, 9999.0))).unwrap().note().unwrap();
    assert!(note.contains("load cell `load_cell_1` reads more than 20 times its usual 441.3 kN (90 % of its samples read less) in 1 of 31 samples (up to 9.8057e4 kN, first at 2015-01-05 00:00:30.500)"), "{note}");
    // ... and does not hide a tare offset that makes the cell read below zero.
    let offset = steady(0, 30).replace(",45,1\n", ",-0.5,1\n").replacen(",-0.5,1\n", ",45,1\n", 5) + &logged("SHS.LoadCell1", 30.5, 9999.0);
    let note = read(&offset).unwrap().note().unwrap();
    assert!(note.contains("load cell `load_cell_1` reads below zero in 25 of 31 samples"), "{note}");
    // A snap load of 7 times the static tension is a load cell's reading, not an error.
    assert_eq!(read(&(steady(0, 30) + &logged("SHS.LoadCell1", 30.5, 7.0 * 45.0))).unwrap().note(), None);
    // Nor is the tension of a rope that was slack (tare noise) for most of the record.
    let slack_mostly: String = (0..30).map(|i| logged("PHOCT.Heave", i as f64, 0.0) + &logged("PHOCT.Pitch", i as f64 + 0.001, 0.5) + &logged("SHS.LoadCell1", i as f64 + 0.002, if i < 22 { 0.01 } else { 45.0 }) + &logged("PHOCT.Surge", i as f64 + 0.003, 0.0)).collect();
    assert_eq!(read(&slack_mostly).unwrap().note(), None);
    assert_eq!(read(&steady(0, 30)).unwrap().note(), None, "a clean record has nothing to say");
}

#[test]
fn when_every_line_was_skipped_the_missing_channels_say_so() {
    let text = steady(0, 3).replace("\"2015", "\"2O15");
    let e = read_logger(Cursor::new(text), Path::new("x.csv"), &map(), &ReadOptions { skip_malformed: true, ..ReadOptions::default() }).unwrap_err().to_string();
    assert!(e.starts_with("x.csv (skipped 12 malformed lines (first x.csv:1: time stamp `2O15-01-05 00:00:00.000`"), "{e}");
    assert!(e.contains("mapped channel `heave` (tag `AU-413L6-SER-001.ROOT.PHOCT.Heave`) never appears"), "{e}");
}
