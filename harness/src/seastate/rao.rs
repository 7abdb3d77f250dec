//! Vessel response amplitude operators (RAOs) of surge, heave and pitch at the ship's CoG
//! per metre of wave amplitude, read from a CSV table (format: `docs/rao-format.md`).
//!
//! For a regular wave `zeta(t) = a cos(w t)` at the CoG, motion j is
//! `a |H_j(w)| cos(w t + eps_j(w))`: amplitude |H| in m/m (surge, heave) or rad/m (pitch),
//! phase eps in degrees in the file (a lead over the wave elevation at the CoG). Signs as
//! in model.md: surge forward, heave up, pitch bow down.
//!
//! Between table frequencies the amplitude and the (unwrapped) phase are interpolated
//! linearly; outside the table the RAO is undefined ([`RaoTable::at`] returns `None`).

use std::f64::consts::PI;
use std::io::Write;
use std::path::{Path, PathBuf};

use num_complex::Complex64;
use serde::Serialize;

use super::SeastateError;

/// One of the three motions an RAO table gives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Motion {
    /// Surge [m/m], positive forward.
    Surge,
    /// Heave [m/m], positive up.
    Heave,
    /// Pitch [rad/m], positive bow down.
    Pitch,
}

impl Motion {
    pub const ALL: [Motion; 3] = [Motion::Surge, Motion::Heave, Motion::Pitch];

    /// Column prefix in the file: `surge`, `heave`, `pitch`.
    pub fn name(self) -> &'static str {
        match self {
            Motion::Surge => "surge",
            Motion::Heave => "heave",
            Motion::Pitch => "pitch",
        }
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// Units used when writing a table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct RaoUnits {
    /// Frequency column in Hz (`f [Hz]`) instead of rad/s (`omega [rad/s]`).
    pub frequency_hz: bool,
    /// Pitch amplitude in deg/m instead of rad/m.
    pub pitch_deg: bool,
}

/// A validated RAO table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RaoTable {
    /// File it was read from (or a label).
    pub source: PathBuf,
    /// Angular frequencies [rad/s], strictly increasing, > 0.
    pub omega: Vec<f64>,
    /// Amplitudes per motion (surge, heave, pitch) [m/m, m/m, rad/m], >= 0.
    pub amplitude: [Vec<f64>; 3],
    /// Phases per motion [rad], unwrapped along frequency (no jump above pi between rows).
    pub phase: [Vec<f64>; 3],
}

impl RaoTable {
    /// Build from complex RAOs `H = |H| e^(i eps)` per frequency (surge and heave in m/m,
    /// pitch in rad/m). Frequencies must be finite, > 0 and strictly increasing.
    pub fn from_complex(source: impl Into<PathBuf>, omega: Vec<f64>, rao: [Vec<Complex64>; 3]) -> Result<Self, SeastateError> {
        let source = source.into();
        if omega.is_empty() || rao.iter().any(|r| r.len() != omega.len()) {
            return Err(SeastateError::File { path: source, message: "an RAO table needs one value per motion for every frequency".into() });
        }
        for i in 0..omega.len() {
            if !(omega[i].is_finite() && omega[i] > 0.0) || (i > 0 && omega[i] <= omega[i - 1]) {
                return Err(SeastateError::File {
                    path: source,
                    message: format!("frequency {} (row {}) is not positive and strictly increasing", omega[i], i + 1),
                });
            }
        }
        let amplitude = rao.clone().map(|r| r.iter().map(|h| h.norm()).collect());
        let phase = rao.map(|r| unwrap(r.iter().map(|h| h.arg()).collect()));
        Ok(RaoTable { source, omega, amplitude, phase })
    }

    /// Read an RAO table. Errors name the file, the line and the column: unreadable file,
    /// no header, a missing or unknown column, a field that is not a number, a negative
    /// amplitude, a frequency that is not positive or not strictly increasing.
    pub fn load(path: &Path) -> Result<Self, SeastateError> {
        let table = CsvTable::read(path)?;
        let (f_col, f_scale) = table.find_one(&[("omega [rad/s]", 1.0), ("f [Hz]", 2.0 * PI)], "frequency")?;
        let mut used = vec![f_col];
        let mut cols = Vec::new();
        for m in Motion::ALL {
            let amp_units: Vec<(String, f64)> = match m {
                Motion::Pitch => vec![("pitch_amp [rad/m]".into(), 1.0), ("pitch_amp [deg/m]".into(), PI / 180.0)],
                _ => vec![(format!("{}_amp [m/m]", m.name()), 1.0)],
            };
            let amp_refs: Vec<(&str, f64)> = amp_units.iter().map(|(n, s)| (n.as_str(), *s)).collect();
            let (a_col, a_scale) = table.find_one(&amp_refs, &format!("{} amplitude", m.name()))?;
            let phase_name = format!("{}_phase [deg]", m.name());
            let (p_col, _) = table.find_one(&[(phase_name.as_str(), 1.0)], &format!("{} phase", m.name()))?;
            used.extend([a_col, p_col]);
            cols.push((a_col, a_scale, p_col));
        }
        table.reject_unknown(&used)?;
        let n = table.rows.len();
        if n == 0 {
            return Err(SeastateError::File { path: path.to_path_buf(), message: "the table has a header but no data rows".into() });
        }
        let mut omega = Vec::with_capacity(n);
        let mut amplitude: [Vec<f64>; 3] = Default::default();
        let mut phase: [Vec<f64>; 3] = Default::default();
        for row in 0..n {
            let w = table.number(row, f_col)? * f_scale;
            if w <= 0.0 {
                return Err(table.error(row, f_col, "frequency must be positive"));
            }
            if let Some(&prev) = omega.last() {
                if w <= prev {
                    return Err(table.error(row, f_col, &format!("frequencies must be strictly increasing (previous row: {prev} rad/s)")));
                }
            }
            omega.push(w);
            for (k, &(a_col, a_scale, p_col)) in cols.iter().enumerate() {
                let a = table.number(row, a_col)?;
                if a < 0.0 {
                    return Err(table.error(row, a_col, "an RAO amplitude must not be negative (put the sign in the phase)"));
                }
                amplitude[k].push(a * a_scale);
                let p = table.number(row, p_col)?;
                if p.abs() > MAX_PHASE_DEG {
                    return Err(table.error(row, p_col, &format!("a phase beyond +-{MAX_PHASE_DEG:e} degrees ({:.0} turns) is no RAO phase (give it within a turn or unwrapped)", MAX_PHASE_DEG / 360.0)));
                }
                phase[k].push(p.to_radians());
            }
        }
        if n == 1 {
            return Err(SeastateError::File { path: path.to_path_buf(), message: "the table has one row: RAOs are interpolated between frequencies, so at least two are needed".into() });
        }
        let phase = phase.map(unwrap);
        Ok(RaoTable { source: path.to_path_buf(), omega, amplitude, phase })
    }

    /// Lowest and highest tabulated frequency [rad/s].
    pub fn omega_range(&self) -> (f64, f64) {
        (self.omega[0], self.omega[self.omega.len() - 1])
    }

    /// Complex RAO of `motion` at `omega` [rad/s]: amplitude and unwrapped phase
    /// interpolated linearly; `None` outside the table's frequency range.
    pub fn at(&self, motion: Motion, omega: f64) -> Option<Complex64> {
        let (lo, hi) = self.omega_range();
        if !(omega >= lo && omega <= hi) {
            return None;
        }
        let k = motion.index();
        let w = &self.omega;
        if w.len() == 1 {
            return Some(Complex64::from_polar(self.amplitude[k][0], self.phase[k][0]));
        }
        let i = w.partition_point(|&x| x <= omega).clamp(1, w.len() - 1);
        let t = (omega - w[i - 1]) / (w[i] - w[i - 1]);
        let a = self.amplitude[k][i - 1] + t * (self.amplitude[k][i] - self.amplitude[k][i - 1]);
        let p = self.phase[k][i - 1] + t * (self.phase[k][i] - self.phase[k][i - 1]);
        Some(Complex64::from_polar(a, p))
    }

    /// Write the table as CSV in the documented format, with `comments` as leading `#`
    /// lines. Phases are written wrapped to (-180, 180] degrees.
    pub fn write_csv<W: Write>(&self, mut out: W, units: RaoUnits, comments: &[String]) -> std::io::Result<()> {
        for c in comments {
            writeln!(out, "# {c}")?;
        }
        let f_name = if units.frequency_hz { "f [Hz]" } else { "omega [rad/s]" };
        let p_name = if units.pitch_deg { "pitch_amp [deg/m]" } else { "pitch_amp [rad/m]" };
        writeln!(out, "{f_name},surge_amp [m/m],surge_phase [deg],heave_amp [m/m],heave_phase [deg],{p_name},pitch_phase [deg]")?;
        for i in 0..self.omega.len() {
            let f = if units.frequency_hz { self.omega[i] / (2.0 * PI) } else { self.omega[i] };
            write!(out, "{}", fmt_sig(f))?;
            for k in 0..3 {
                let mut a = self.amplitude[k][i];
                if k == 2 && units.pitch_deg {
                    a = a.to_degrees();
                }
                let mut deg = self.phase[k][i].to_degrees() % 360.0;
                if deg > 180.0 {
                    deg -= 360.0;
                } else if deg <= -180.0 {
                    deg += 360.0;
                }
                write!(out, ",{},{:.3}", fmt_sig(a), deg)?;
            }
            writeln!(out)?;
        }
        Ok(())
    }
}

/// Six significant digits, plain notation where sensible.
fn fmt_sig(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    let mag = x.abs().log10().floor() as i32;
    if (-4..6).contains(&mag) {
        let decimals = (5 - mag).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.5e}")
    }
}

/// The largest phase an RAO file may give [deg]: an unwrapped phase spans a few turns over
/// a table's frequencies, so a phase of thousands of turns is a wrong column or a garbled
/// number, not a lead (and from some 1e15 degrees a float holds nothing of the angle).
const MAX_PHASE_DEG: f64 = 1e6;

/// Remove jumps of more than pi between consecutive phases [rad], by whole turns.
fn unwrap(mut p: Vec<f64>) -> Vec<f64> {
    for i in 1..p.len() {
        // The fewest whole turns that bring the jump d into [-pi, pi].
        let d = p[i] - p[i - 1];
        if d > PI {
            p[i] -= 2.0 * PI * ((d - PI) / (2.0 * PI)).ceil();
        } else if d < -PI {
            p[i] += 2.0 * PI * ((-PI - d) / (2.0 * PI)).ceil();
        }
    }
    p
}

/// A small CSV table with a header, read with line numbers for messages (shared by the RAO
/// and spectrum readers). `#` starts a comment line; blank lines are skipped; fields are
/// split at commas (no quoting: names and numbers hold none) and trimmed.
pub(crate) struct CsvTable {
    pub path: PathBuf,
    pub header_line: usize,
    pub header: Vec<String>,
    /// (1-based line, fields)
    pub rows: Vec<(usize, Vec<String>)>,
}

impl CsvTable {
    pub fn read(path: &Path) -> Result<Self, SeastateError> {
        let bytes = std::fs::read(path).map_err(|source| SeastateError::Io { path: path.to_path_buf(), source })?;
        let text = String::from_utf8(bytes).map_err(|e| SeastateError::File {
            path: path.to_path_buf(),
            message: format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
        })?;
        let mut header: Option<(usize, Vec<String>)> = None;
        let mut rows = Vec::new();
        for (i, raw) in text.lines().enumerate() {
            let line = i + 1;
            let content = if line == 1 { raw.trim_start_matches('\u{feff}') } else { raw };
            let content = content.trim();
            if content.is_empty() || content.starts_with('#') {
                continue;
            }
            // Fields are plain (no commas inside); surrounding quotes are dropped.
            let fields: Vec<String> = content.split(',').map(|f| f.trim().trim_matches('"').trim().to_string()).collect();
            match &header {
                None => header = Some((line, fields)),
                Some((_, h)) => {
                    if fields.len() != h.len() {
                        return Err(SeastateError::Table {
                            path: path.to_path_buf(),
                            line,
                            column: format!("{}", fields.len().min(h.len()) + 1),
                            message: format!("expected {} fields as in the header, found {}", h.len(), fields.len()),
                        });
                    }
                    rows.push((line, fields));
                }
            }
        }
        let Some((header_line, header)) = header else {
            return Err(SeastateError::File { path: path.to_path_buf(), message: "the file holds no header line (only comments or nothing)".into() });
        };
        Ok(CsvTable { path: path.to_path_buf(), header_line, header, rows })
    }

    /// The index and scale of exactly one of `options` (exact header names); an error
    /// naming the header line if none or several are present.
    pub fn find_one(&self, options: &[(&str, f64)], what: &str) -> Result<(usize, f64), SeastateError> {
        let found: Vec<(usize, f64)> = options
            .iter()
            .filter_map(|(name, scale)| self.header.iter().position(|h| h == name).map(|i| (i, *scale)))
            .collect();
        let names: Vec<String> = options.iter().map(|(n, _)| format!("`{n}`")).collect();
        match found.len() {
            1 => Ok(found[0]),
            0 => Err(SeastateError::Table {
                path: self.path.clone(),
                line: self.header_line,
                column: names.join(" or "),
                message: format!("missing {what} column (the header has: {})", self.header.join(", ")),
            }),
            _ => Err(SeastateError::Table {
                path: self.path.clone(),
                line: self.header_line,
                column: names.join(" and "),
                message: format!("give the {what} column only once, in one unit"),
            }),
        }
    }

    /// Error for any header column not in `used`.
    pub fn reject_unknown(&self, used: &[usize]) -> Result<(), SeastateError> {
        for (i, h) in self.header.iter().enumerate() {
            if !used.contains(&i) {
                return Err(SeastateError::Table {
                    path: self.path.clone(),
                    line: self.header_line,
                    column: format!("`{h}` ({})", i + 1),
                    message: "unknown column name (see docs/rao-format.md for the names and units accepted)".into(),
                });
            }
        }
        Ok(())
    }

    pub fn error(&self, row: usize, col: usize, message: &str) -> SeastateError {
        SeastateError::Table {
            path: self.path.clone(),
            line: self.rows[row].0,
            column: format!("`{}` ({})", self.header[col], col + 1),
            message: message.to_string(),
        }
    }

    /// The finite number in `row`, `col`.
    pub fn number(&self, row: usize, col: usize) -> Result<f64, SeastateError> {
        let text = &self.rows[row].1[col];
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(self.error(row, col, &format!("`{text}` is not a finite number"))),
        }
    }
}
