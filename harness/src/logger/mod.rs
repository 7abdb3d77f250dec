//! Reader for the Audacia data logger's CSV export (thesis appendix A, section 5.1).
//!
//! Every line holds one sample of one channel:
//!
//! ```text
//! AU-413L6-SER-001.ROOT.PHOCT.Heave,"2015-01-05 00:00:02.290",-0.074,1
//! ```
//!
//! the channel tag, the quoted time stamp of the logger's master clock (milliseconds), the
//! value in the logger's unit, and an integer status flag. Appendix A shows the flag but
//! does not say what it means, so it is kept with each sample and only used to drop samples
//! when the channel map lists `accepted_status`. Channels of all tags are interleaved; the
//! logger writes a channel only when its value changes (thesis 5.2), so channels have
//! gaps, which [`crate::signal::resample`] fills.
//!
//! Files are streamed line by line. A [`ChannelMap`] picks the channels wanted and converts
//! their values to SI units. Lines of tags not in the map are checked for the four-field
//! structure but their fields are not interpreted, so a text-valued channel the map does not
//! use cannot fail the read.

pub mod channel_map;
pub mod timestamp;

use std::borrow::Cow;
use std::collections::HashMap;
use std::fmt;
use std::io::BufRead;
use std::path::{Path, PathBuf};

use serde::Serialize;

pub use channel_map::{ChannelMap, ChannelSpec, Role, Unit};
pub use timestamp::Timestamp;

use crate::signal::resample::{resample, Interpolation, ResampleError, UniformGrid};
use crate::signal::Trace;

/// How many skipped lines are kept as examples in [`ReadStats::skipped_examples`].
pub const SKIPPED_EXAMPLES: usize = 20;

/// Options of the reader.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct ReadOptions {
    /// Skip malformed lines (counting them) instead of failing on the first one.
    pub skip_malformed: bool,
    /// Lines at the top of each file that are not data (a header), skipped unread.
    pub header_lines: usize,
}

/// One sample of a channel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sample {
    /// Logger time stamp.
    pub time: Timestamp,
    /// Value in SI units (see [`ChannelSpec::to_si`]).
    pub value: f64,
    /// The logger's status flag as logged.
    pub status: i64,
    /// Where it was read: the index into [`ReadStats::files`] and the 1-based line.
    #[serde(skip)]
    pub at: (usize, usize),
}

/// A channel read from the logger.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Channel {
    /// The map's entry for this channel.
    pub spec: ChannelSpec,
    /// SI unit of [`Sample::value`].
    pub si_unit: &'static str,
    /// Accepted samples, sorted by time (stable, so equal stamps keep file order).
    pub samples: Vec<Sample>,
    /// Lines of this tag whose status was not accepted.
    pub rejected_status: usize,
    /// The line of the last sample read (for messages).
    #[serde(skip)]
    last_line: usize,
}

impl Channel {
    /// Sample times in seconds since `origin`.
    pub fn times_since(&self, origin: Timestamp) -> Vec<f64> {
        self.samples.iter().map(|s| s.time.seconds_since(origin)).collect()
    }

    /// Sample values \[SI\].
    pub fn values(&self) -> Vec<f64> {
        self.samples.iter().map(|s| s.value).collect()
    }
}

/// A skipped malformed line.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SkippedLine {
    pub path: PathBuf,
    /// 1-based line number.
    pub line: usize,
    pub reason: String,
}

/// Counts of what the reader saw.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct ReadStats {
    /// Files read, in order.
    pub files: Vec<PathBuf>,
    /// Lines read, header lines included.
    pub lines: usize,
    /// Empty or whitespace-only lines, ignored.
    pub blank_lines: usize,
    /// Well-formed lines of tags not in the map.
    pub unmapped_lines: usize,
    /// Samples accepted over all channels.
    pub samples: usize,
    /// Samples dropped because their status was not accepted.
    pub rejected_status: usize,
    /// Malformed lines skipped (only with [`ReadOptions::skip_malformed`]).
    pub skipped_malformed: usize,
    /// The first [`SKIPPED_EXAMPLES`] skipped lines with their reasons.
    pub skipped_examples: Vec<SkippedLine>,
    /// Samples that came earlier than the channel's previous sample and were put in order.
    pub out_of_order: usize,
    /// Where the first of them was (file, line).
    pub first_out_of_order: Option<SkippedLine>,
    /// Of those, the ones more than [`LONG_GAP_S`] before their channel's previous sample,
    /// and where the first was.
    pub far_out_of_order: usize,
    pub first_far_out_of_order: Option<SkippedLine>,
}

impl ReadStats {
    /// What a user should be told about the lines read (skipped malformed lines, samples
    /// put in time order), `None` when there is nothing to say.
    pub fn note(&self) -> Option<String> {
        let mut parts = Vec::new();
        if self.skipped_malformed > 0 {
            let first = self.skipped_examples.first().map(|l| format!(" (first {}:{}: {})", l.path.display(), l.line, l.reason)).unwrap_or_default();
            parts.push(format!("skipped {} malformed lines{first}", self.skipped_malformed));
        }
        if let Some(l) = &self.first_out_of_order {
            parts.push(format!("{} samples came before their channel's previous one and were put in time order (first {}:{})", self.out_of_order, l.path.display(), l.line));
        }
        if let Some(l) = &self.first_far_out_of_order {
            parts.push(format!(
                "{} of them more than {LONG_GAP_S} s before it (first {}:{}, {}): exports given out of order, or a misdated line before it, are right once sorted, but a logger clock that stepped back has two passes mixed now; check the record is one pass",
                self.far_out_of_order,
                l.path.display(),
                l.line,
                l.reason
            ));
        }
        (!parts.is_empty()).then(|| parts.join("; "))
    }
}

/// The longest time without a sample that a channel may have before it is pointed out
/// [s]. The logger writes nothing while a value does not change (thesis 5.2), so gaps are
/// normal; a minute of them in a channel logged every second is a logger that stopped, or a
/// misdated line, which the resampling would fill with the last value without a word.
pub const LONG_GAP_S: f64 = 60.0;

/// The largest pitch a pipelay vessel's record can plausibly hold [deg]; beyond it the
/// channel's unit or scale is wrong (a pitch logged in degrees and mapped as radians reads
/// 57 times too large).
pub const PLAUSIBLE_PITCH_DEG: f64 = 15.0;

/// The largest surge or heave of the ship's CoG a record can plausibly hold [m]: motion
/// amplitudes of some metres in a storm; beyond this the channel's unit or scale is wrong
/// (millimetres mapped as metres), or the logger wrote nonsense.
pub const PLAUSIBLE_MOTION_M: f64 = 30.0;

/// The largest multiple of its usual reading (the 90th percentile of its magnitudes, which
/// is the loaded tension even when the rope was slack for up to 90 % of the record) a load cell
/// can plausibly read. A snap load after slack reaches some times the static tension
/// (Audacia's `base` set in a violent sea: 7 times); far beyond, a sample is a logger's
/// error value (9999 t) or a misplaced decimal, and the band-pass filter spreads it over
/// the whole record.
pub const PLAUSIBLE_LOAD_CELL_PEAK: f64 = 20.0;

/// The largest magnitude a logged value may have in SI units (m, rad, N, ...): 1e15, far
/// beyond any motion or force (the plausibility notes above flag much smaller ones), and
/// far below where sums of squares in the filter overflow. A value beyond it is an error at
/// its line: a channel map's scale or offset gone wrong.
pub const MAX_SI_VALUE: f64 = 1e15;

/// The channels read from one or more logger files.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoggerData {
    /// The earliest accepted stamp over all channels: time zero of [`Channel::times_since`]
    /// and of [`LoggerData::resample`].
    pub origin: Timestamp,
    /// The mapped channels, in map order (optional channels that never appeared have no
    /// samples).
    pub channels: Vec<Channel>,
    pub stats: ReadStats,
}

/// The note on a displacement no ship's record holds, read at `place` ("pitch channel
/// `p`", "column pitch") with `largest` its largest magnitude [m, or rad for a pitch]: a
/// pitch beyond [`PLAUSIBLE_PITCH_DEG`], a surge or heave beyond [`PLAUSIBLE_MOTION_M`],
/// which point at a unit or scale slip. The logger reader and `run` on a motion record say
/// the same.
pub fn implausible_displacement(pitch: bool, place: &str, largest: f64) -> Option<String> {
    if pitch {
        (largest.to_degrees() > PLAUSIBLE_PITCH_DEG).then(|| {
            format!("{place} reaches {largest:.4} rad ({:.1} degrees), beyond any pipelay operation: check its unit (degrees or radians) and scale", largest.to_degrees())
        })
    } else {
        (largest > PLAUSIBLE_MOTION_M).then(|| format!("{place} reaches {largest:.4e} m, beyond any ship's motion: check its unit and scale"))
    }
}

impl LoggerData {
    /// What a user should be told about the record read: [`ReadStats::note`]; each
    /// channel's longest time without a sample when it is longer than [`LONG_GAP_S`], also
    /// at the record's start and end (a channel that starts late cuts every channel's start,
    /// one that stops early is held to the end); samples left out for their status; and
    /// values no hang-off can have (a load cell below zero or beyond
    /// [`PLAUSIBLE_LOAD_CELL_PEAK`] times its usual reading, a pitch beyond
    /// [`PLAUSIBLE_PITCH_DEG`], a surge or heave beyond [`PLAUSIBLE_MOTION_M`]), which point
    /// at a channel's unit, scale or offset. `None`
    /// when there is nothing to say.
    pub fn note(&self) -> Option<String> {
        let mut parts: Vec<String> = self.stats.note().into_iter().collect();
        for ch in self.channels.iter().filter(|c| c.samples.is_empty()) {
            if ch.rejected_status > 0 {
                parts.push(format!("optional channel `{}` (tag `{}`) appears in {} lines but none has an accepted status, and is left out", ch.spec.name, ch.spec.tag, ch.rejected_status));
            } else {
                parts.push(format!("optional channel `{}` (tag `{}`) never appears and is left out", ch.spec.name, ch.spec.tag));
            }
        }
        let with_samples = || self.channels.iter().filter(|c| !c.samples.is_empty());
        let start = with_samples().filter_map(|c| c.samples.first().map(|s| s.time)).max();
        let end = with_samples().filter_map(|c| c.samples.last().map(|s| s.time)).max();
        for ch in with_samples() {
            let (first, last) = (ch.samples[0], ch.samples[ch.samples.len() - 1]);
            let late = first.time.seconds_since(self.origin);
            if late > LONG_GAP_S && Some(first.time) == start {
                parts.push(format!("channel `{}` starts {late:.0} s after the first sample, at {}: the record starts there, and the other channels' first {late:.0} s are left out", ch.spec.name, first.time));
            }
            // The first of the longest gaps.
            let longest = ch.samples.windows(2).map(|w| (w[1].time.seconds_since(w[0].time), w[0].time, w[1].time)).reduce(|a, b| if b.0 > a.0 { b } else { a });
            if let Some((gap, from, to)) = longest.filter(|g| g.0 > LONG_GAP_S) {
                parts.push(format!("channel `{}` has no sample for {gap:.0} s, from {from} to {to}: the resampling holds its last value over that time, or with --resample linear or cubic interpolates across it (a stopped logger or a misdated line?)", ch.spec.name));
            }
            if let Some(end) = end {
                let early = end.seconds_since(last.time);
                if early > LONG_GAP_S {
                    parts.push(format!("channel `{}` has no sample in the record's last {early:.0} s, after {}: the resampling holds its last value to the end, or with --resample linear or cubic ends the record there (a stopped logger or a misdated line?)", ch.spec.name, last.time));
                }
            }
            if ch.rejected_status > 0 && !ch.samples.is_empty() {
                parts.push(format!("{} samples of channel `{}` were left out for their status flag", ch.rejected_status, ch.spec.name));
            }
            let implausible = match ch.spec.role {
                // Below a percent of the usual reading (beyond a tare offset's noise), or far
                // above it. Against the usual reading, not the largest: one error value of
                // 9999 t would lower the floor below any tare offset.
                Role::LoadCell => {
                    let mut sizes: Vec<f64> = ch.samples.iter().map(|s| s.value.abs()).collect();
                    sizes.sort_by(f64::total_cmp);
                    let usual = sizes[(sizes.len() - 1) * 9 / 10];
                    let floor = -0.01 * usual;
                    let below = || ch.samples.iter().filter(move |s| s.value < floor);
                    let pushes = below().map(|s| s.value).reduce(f64::min).map(|v| {
                        let n = below().count();
                        format!("load cell `{}` reads below zero in {n} of {} samples (down to {:.1} kN): a rope cannot push; check the channel's unit, scale and offset", ch.spec.name, ch.samples.len(), v / 1e3)
                    });
                    let ceiling = PLAUSIBLE_LOAD_CELL_PEAK * usual;
                    let spikes = || ch.samples.iter().filter(move |s| usual > 0.0 && s.value > ceiling);
                    let spiked = spikes().next().map(|first| {
                        let (n, top) = (spikes().count(), spikes().map(|s| s.value).fold(f64::NEG_INFINITY, f64::max));
                        format!(
                            "load cell `{}` reads more than {PLAUSIBLE_LOAD_CELL_PEAK} times its usual {:.1} kN (90 % of its samples read less) in {n} of {} samples (up to {:.4e} kN, first at {}): a logger error value or a misplaced decimal, which the band-pass filter spreads over the whole record; remove those lines",
                            ch.spec.name,
                            usual / 1e3,
                            ch.samples.len(),
                            top / 1e3,
                            first.time
                        )
                    });
                    Some([pushes, spiked].into_iter().flatten().collect::<Vec<_>>().join("; ")).filter(|s| !s.is_empty())
                }
                Role::Surge | Role::Heave | Role::Pitch => {
                    let largest = ch.samples.iter().map(|s| s.value.abs()).fold(0.0, f64::max);
                    implausible_displacement(ch.spec.role == Role::Pitch, &format!("{} channel `{}`", ch.spec.role.name(), ch.spec.name), largest)
                }
                _ => None,
            };
            parts.extend(implausible);
        }
        (!parts.is_empty()).then(|| parts.join("; "))
    }
}

/// Uniformly resampled channels on one common grid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResampledChannels {
    /// Time zero of the grid's times.
    pub origin: Timestamp,
    /// The common grid, in seconds since `origin`.
    pub grid: UniformGrid,
    /// One trace per channel with samples, in map order: `(name, SI unit, trace)`.
    pub traces: Vec<(String, &'static str, Trace)>,
}

impl ResampledChannels {
    /// The trace of channel `name`.
    pub fn trace(&self, name: &str) -> Option<&Trace> {
        self.traces.iter().find(|(n, _, _)| n == name).map(|(_, _, t)| t)
    }
}

impl LoggerData {
    /// The channel called `name`.
    pub fn channel(&self, name: &str) -> Option<&Channel> {
        self.channels.iter().find(|c| c.spec.name == name)
    }

    /// The (first) channel with `role`.
    pub fn by_role(&self, role: Role) -> Option<&Channel> {
        self.channels.iter().find(|c| c.spec.role == role)
    }

    /// Resamples every channel with samples onto one grid of step `dt` \[s\] (the thesis
    /// uses 1 s).
    ///
    /// The grid starts at the latest first sample over the channels, so every channel has a
    /// value at its first point. It ends at the latest last sample for the holding methods
    /// ([`Interpolation::Logger`], [`Interpolation::Previous`]: a channel whose value stopped
    /// changing simply was not written, thesis 5.2) and at the earliest last sample for
    /// the others, which cannot extrapolate.
    pub fn resample(&self, dt: f64, method: Interpolation) -> Result<ResampledChannels, LoggerError> {
        let with_samples: Vec<&Channel> = self.channels.iter().filter(|c| !c.samples.is_empty()).collect();
        let resample_error = |channel: &str, source| LoggerError::Resample { channel: channel.to_string(), source };
        let firsts = with_samples.iter().filter_map(|c| c.samples.first().map(|s| s.time));
        let lasts: Vec<Timestamp> = with_samples.iter().filter_map(|c| c.samples.last().map(|s| s.time)).collect();
        let (Some(start), Some(&latest_end), Some(&earliest_end)) = (firsts.max(), lasts.iter().max(), lasts.iter().min()) else {
            return Err(resample_error("(all)", ResampleError::Empty));
        };
        let end = match method {
            Interpolation::Logger | Interpolation::Previous => latest_end,
            _ => earliest_end,
        };
        let grid = UniformGrid::spanning(start.seconds_since(self.origin), end.seconds_since(self.origin), dt)
            .map_err(|e| resample_error("(all)", e))?;
        let mut traces = Vec::with_capacity(with_samples.len());
        for c in with_samples {
            let trace = resample(&c.times_since(self.origin), &c.values(), &grid, method).map_err(|e| resample_error(&c.spec.name, e))?;
            traces.push((c.spec.name.clone(), c.si_unit, trace));
        }
        Ok(ResampledChannels { origin: self.origin, grid, traces })
    }
}

/// A required channel that yielded no samples.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MissingChannel {
    pub name: String,
    pub tag: String,
    /// Lines of the tag that were dropped for their status.
    pub rejected_status: usize,
}

/// Errors of the logger reader and channel map.
#[derive(Debug, thiserror::Error)]
pub enum LoggerError {
    #[error("{}: cannot read: {source}", path.display())]
    Open { path: PathBuf, source: std::io::Error },
    #[error("{}:{line}: read error: {source}", path.display())]
    Read { path: PathBuf, line: usize, source: std::io::Error },
    #[error("{}:{line}: malformed line: {reason}", path.display())]
    Malformed { path: PathBuf, line: usize, reason: String },
    #[error("{}: the file holds no data lines", path.display())]
    Empty { path: PathBuf },
    #[error("no logger files were given")]
    NoFiles,
    #[error("{files}: {}", MissingList(missing))]
    MissingChannels { files: String, missing: Vec<MissingChannel> },
    #[error("channel map {}: {reason}", path.display())]
    Map { path: PathBuf, reason: String },
    #[error("{files}: channel `{channel}` has two samples at {time} with different values ({} and {} in SI units): two values for one instant", values.0, values.1)]
    Conflict { files: String, channel: String, time: String, values: (f64, f64) },
    #[error("resampling channel `{channel}`: {source}")]
    Resample { channel: String, source: ResampleError },
}

struct MissingList<'a>(&'a [MissingChannel]);

impl fmt::Display for MissingList<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, m) in self.0.iter().enumerate() {
            if i > 0 {
                f.write_str("; ")?;
            }
            if m.rejected_status > 0 {
                write!(f, "mapped channel `{}` (tag `{}`) appears in {} lines but none has an accepted status", m.name, m.tag, m.rejected_status)?;
            } else {
                write!(f, "mapped channel `{}` (tag `{}`) never appears", m.name, m.tag)?;
            }
        }
        Ok(())
    }
}

/// Reads one logger file. See [`read_logger_files`].
pub fn read_logger_file(path: &Path, map: &ChannelMap, options: &ReadOptions) -> Result<LoggerData, LoggerError> {
    read_logger_files(&[path], map, options)
}

/// Reads logger files in the order given (e.g. consecutive exports of one 3-hour range)
/// into one set of channels.
///
/// Errors: an unreadable or empty file, the first malformed line (unless
/// [`ReadOptions::skip_malformed`]), a required channel with no accepted sample, or an
/// invalid map. Every error names the file (and line).
pub fn read_logger_files<P: AsRef<Path>>(paths: &[P], map: &ChannelMap, options: &ReadOptions) -> Result<LoggerData, LoggerError> {
    if paths.is_empty() {
        return Err(LoggerError::NoFiles);
    }
    let mut reader = Reader::new(map, *options)?;
    for p in paths {
        let path = p.as_ref();
        let file = std::fs::File::open(path).map_err(|source| LoggerError::Open { path: path.to_path_buf(), source })?;
        reader.feed(std::io::BufReader::new(file), path)?;
    }
    let names: Vec<String> = paths.iter().map(|p| p.as_ref().display().to_string()).collect();
    reader.finish(&names.join(", "))
}

/// Reads logger lines from any buffered reader; `source` names it in errors.
pub fn read_logger<R: BufRead>(input: R, source: &Path, map: &ChannelMap, options: &ReadOptions) -> Result<LoggerData, LoggerError> {
    let mut reader = Reader::new(map, *options)?;
    reader.feed(input, source)?;
    reader.finish(&source.display().to_string())
}

/// Accumulates channels over one or more inputs.
struct Reader<'m> {
    map: &'m ChannelMap,
    options: ReadOptions,
    by_tag: HashMap<&'m str, usize>,
    channels: Vec<Channel>,
    stats: ReadStats,
}

impl<'m> Reader<'m> {
    fn new(map: &'m ChannelMap, options: ReadOptions) -> Result<Self, LoggerError> {
        map.validate().map_err(|reason| LoggerError::Map { path: PathBuf::from("(in memory)"), reason })?;
        let by_tag = map.channels.iter().enumerate().map(|(i, c)| (c.tag.as_str(), i)).collect();
        let channels = map
            .channels
            .iter()
            .map(|spec| Channel { spec: spec.clone(), si_unit: spec.unit.si_symbol(), samples: Vec::new(), rejected_status: 0, last_line: 0 })
            .collect();
        Ok(Reader { map, options, by_tag, channels, stats: ReadStats::default() })
    }

    fn feed<R: BufRead>(&mut self, mut input: R, path: &Path) -> Result<(), LoggerError> {
        self.stats.files.push(path.to_path_buf());
        let mut buf = Vec::new();
        let mut line_no = 0;
        let mut data_lines = 0;
        loop {
            buf.clear();
            let n = input.read_until(b'\n', &mut buf).map_err(|source| LoggerError::Read { path: path.to_path_buf(), line: line_no + 1, source })?;
            if n == 0 {
                break;
            }
            line_no += 1;
            self.stats.lines += 1;
            if line_no <= self.options.header_lines {
                continue;
            }
            let outcome = match std::str::from_utf8(&buf) {
                Ok(text) => {
                    // A byte-order mark may precede the first line of an export, and of each
                    // export concatenated after it.
                    let text = text.trim_start_matches('\u{feff}');
                    let text = text.trim_end_matches(['\n', '\r']);
                    if text.trim().is_empty() {
                        self.stats.blank_lines += 1;
                        continue;
                    }
                    data_lines += 1;
                    self.line(text, path, line_no)
                }
                Err(e) => {
                    data_lines += 1;
                    Err(format!("not valid UTF-8 (byte {})", e.valid_up_to()))
                }
            };
            if let Err(reason) = outcome {
                if !self.options.skip_malformed {
                    return Err(LoggerError::Malformed { path: path.to_path_buf(), line: line_no, reason });
                }
                self.stats.skipped_malformed += 1;
                if self.stats.skipped_examples.len() < SKIPPED_EXAMPLES {
                    self.stats.skipped_examples.push(SkippedLine { path: path.to_path_buf(), line: line_no, reason });
                }
            }
        }
        if data_lines == 0 {
            return Err(LoggerError::Empty { path: path.to_path_buf() });
        }
        Ok(())
    }

    /// Interprets one non-blank line (`line_no` of `path`); the error is the reason it is
    /// malformed.
    fn line(&mut self, text: &str, path: &Path, line_no: usize) -> Result<(), String> {
        if text.contains('\t') && !text.contains(',') {
            return Err("the fields are separated by tabs; a logger export separates them by commas (tag,\"time\",value,status)".into());
        }
        let fields = split_fields(text);
        // A spreadsheet in a European locale writes semicolons (and decimal commas).
        if fields.as_ref().map_or(true, |f| f.len() != 4) && text.matches(';').count() >= 3 {
            return Err("the fields are separated by semicolons; a logger export separates them by commas (tag,\"time\",value,status), with a decimal point".into());
        }
        let fields = fields?;
        if fields.len() != 4 {
            return Err(format!("expected 4 comma-separated fields (tag, \"time\", value, status), found {}", fields.len()));
        }
        let tag = fields[0].trim();
        if tag.is_empty() {
            return Err("the channel tag is empty".into());
        }
        let Some(&idx) = self.by_tag.get(tag) else {
            self.stats.unmapped_lines += 1;
            return Ok(());
        };
        let time = Timestamp::parse(fields[1].trim())?;
        let raw_value = fields[2].trim();
        let raw: f64 = raw_value.parse().map_err(|_| format!("value `{raw_value}` is not a number"))?;
        if !raw.is_finite() {
            return Err(format!("value `{raw_value}` is not finite"));
        }
        let raw_status = fields[3].trim();
        let status: i64 = raw_status.parse().map_err(|_| format!("status flag `{raw_status}` is not an integer"))?;
        let channel = &mut self.channels[idx];
        if let Some(accepted) = &self.map.accepted_status {
            if !accepted.contains(&status) {
                channel.rejected_status += 1;
                self.stats.rejected_status += 1;
                return Ok(());
            }
        }
        let value = channel.spec.to_si(raw);
        if !value.is_finite() {
            return Err(format!("value `{raw_value}` of channel `{}` is beyond any number in {} (its unit, scale and offset)", channel.spec.name, channel.si_unit));
        }
        // Finite but beyond anything a ship's motion or a rope's force comes near (a scale
        // of 1e300 passed here and overflowed in the filter, which named no line).
        if value.abs() > MAX_SI_VALUE {
            return Err(format!(
                "value `{raw_value}` of channel `{}` is {value:e} {} (its unit, scale and offset): beyond {MAX_SI_VALUE:e}, more than any motion or force this program reads",
                channel.spec.name, channel.si_unit
            ));
        }
        if let Some(last) = channel.samples.last() {
            // The same stamp logged twice with two values: which one holds is unknown.
            if last.time == time && last.value != value {
                return Err(format!("channel `{}` already has a sample at {time} with another value (line {}): two values for one instant", channel.spec.name, channel.last_line));
            }
            // Lines out of order are put in order. A stamp far before its channel's previous
            // one may be exports given out of order or a misdated line before it (both fine
            // once sorted), or a clock that stepped back (a time-zone change, a
            // resynchronisation), whose two passes sorting mixes: which one cannot be told
            // from the stamps, so it is pointed out.
            if last.time.seconds_since(time) > LONG_GAP_S {
                self.stats.far_out_of_order += 1;
                if self.stats.first_far_out_of_order.is_none() {
                    self.stats.first_far_out_of_order = Some(SkippedLine {
                        path: path.to_path_buf(),
                        line: line_no,
                        reason: format!("channel `{}` at {time}, {:.1} s before its sample at {}", channel.spec.name, last.time.seconds_since(time), last.time),
                    });
                }
            }
            if last.time > time {
                self.stats.out_of_order += 1;
                if self.stats.first_out_of_order.is_none() {
                    self.stats.first_out_of_order = Some(SkippedLine { path: path.to_path_buf(), line: line_no, reason: format!("channel `{}` at {time}, after {}", channel.spec.name, last.time) });
                }
            }
        }
        channel.last_line = line_no;
        let file = self.stats.files.len() - 1;
        channel.samples.push(Sample { time, value, status, at: (file, line_no) });
        self.stats.samples += 1;
        Ok(())
    }

    fn finish(mut self, files: &str) -> Result<LoggerData, LoggerError> {
        let missing: Vec<MissingChannel> = self
            .channels
            .iter()
            .filter(|c| c.spec.required && c.samples.is_empty())
            .map(|c| MissingChannel { name: c.spec.name.clone(), tag: c.spec.tag.clone(), rejected_status: c.rejected_status })
            .collect();
        if !missing.is_empty() {
            // When lines were skipped as malformed, that is likely why.
            let files = match self.stats.note() {
                Some(note) if self.stats.skipped_malformed > 0 => format!("{files} ({note})"),
                _ => files.to_string(),
            };
            return Err(LoggerError::MissingChannels { files, missing });
        }
        if self.stats.out_of_order > 0 {
            for c in &mut self.channels {
                c.samples.sort_by_key(|s| s.time);
                // Out of order, a stamp logged twice need not have come on adjacent lines.
                if let Some(w) = c.samples.windows(2).find(|w| w[0].time == w[1].time && w[0].value != w[1].value) {
                    let at = |s: &Sample| format!("{}:{}", self.stats.files[s.at.0].display(), s.at.1);
                    return Err(LoggerError::Conflict {
                        files: format!("{} and {}", at(&w[0]), at(&w[1])),
                        channel: c.spec.name.clone(),
                        time: w[0].time.to_string(),
                        values: (w[0].value, w[1].value),
                    });
                }
            }
        }
        let origin = self.channels.iter().filter_map(|c| c.samples.first().map(|s| s.time)).min();
        // Only reachable when every channel is optional and none appeared.
        let Some(origin) = origin else {
            let missing = self.channels.iter().map(|c| MissingChannel { name: c.spec.name.clone(), tag: c.spec.tag.clone(), rejected_status: c.rejected_status }).collect();
            return Err(LoggerError::MissingChannels { files: files.to_string(), missing });
        };
        Ok(LoggerData { origin, channels: self.channels, stats: self.stats })
    }
}

/// Splits a CSV line into fields. A field may be enclosed in double quotes (then it may hold
/// commas, and `""` stands for one quote); whitespace around a quoted field is allowed.
fn split_fields(line: &str) -> Result<Vec<Cow<'_, str>>, String> {
    let mut fields = Vec::with_capacity(4);
    let b = line.as_bytes();
    let mut i = 0;
    loop {
        // Skip leading blanks to find out whether the field is quoted.
        let mut j = i;
        while j < b.len() && (b[j] == b' ' || b[j] == b'\t') {
            j += 1;
        }
        if j < b.len() && b[j] == b'"' {
            let mut k = j + 1;
            let mut owned: Option<String> = None;
            let mut seg_start = k;
            loop {
                match b[k..].iter().position(|&c| c == b'"') {
                    None => return Err(format!("unterminated quote in field {}", fields.len() + 1)),
                    Some(p) => {
                        let q = k + p;
                        if q + 1 < b.len() && b[q + 1] == b'"' {
                            owned.get_or_insert_with(String::new).push_str(&line[seg_start..=q]);
                            k = q + 2;
                            seg_start = k;
                        } else {
                            let field = match owned {
                                Some(mut s) => {
                                    s.push_str(&line[seg_start..q]);
                                    Cow::Owned(s)
                                }
                                None => Cow::Borrowed(&line[seg_start..q]),
                            };
                            fields.push(field);
                            k = q + 1;
                            break;
                        }
                    }
                }
            }
            while k < b.len() && (b[k] == b' ' || b[k] == b'\t') {
                k += 1;
            }
            if k == b.len() {
                return Ok(fields);
            }
            if b[k] != b',' {
                return Err(format!("unexpected text after the closing quote of field {}", fields.len()));
            }
            i = k + 1;
        } else {
            let end = b[i..].iter().position(|&c| c == b',').map_or(b.len(), |p| i + p);
            let field = &line[i..end];
            if field.contains('"') {
                return Err(format!("stray quote in field {}", fields.len() + 1));
            }
            fields.push(Cow::Borrowed(field));
            if end == b.len() {
                return Ok(fields);
            }
            i = end + 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_quoted_and_plain_fields() {
        let f = split_fields(r#"AU-413L6-SER-001.ROOT.PHOCT.Heave,"2015-01-05 00:00:02.290",-0.074,1"#).unwrap();
        assert_eq!(f, vec!["AU-413L6-SER-001.ROOT.PHOCT.Heave", "2015-01-05 00:00:02.290", "-0.074", "1"]);
        let f = split_fields(r#""a,b" , "say ""hi""",,x"#).unwrap();
        assert_eq!(f, vec!["a,b", r#"say "hi""#, "", "x"]);
        assert!(split_fields(r#"a,"open"#).unwrap_err().contains("unterminated"));
        assert!(split_fields(r#"a,"x"y,1"#).unwrap_err().contains("after the closing quote"));
        assert!(split_fields(r#"a,x"y,1"#).unwrap_err().contains("stray quote"));
    }
}
