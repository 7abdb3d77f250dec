//! Logger time stamps: `YYYY-MM-DD HH:MM:SS[.fraction]` on the logger's master clock
//! (thesis 5.1: one clock stamps every channel). No time zone is given or applied.

use std::fmt;

use serde::{Serialize, Serializer};

/// A logger time stamp, stored exactly as nanoseconds since 1970-01-01 00:00:00 of the
/// logger's clock (so differences of stamps are exact, whatever their fraction digits).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Timestamp {
    nanos: i64,
}

impl Timestamp {
    /// The stamp `nanos` nanoseconds after 1970-01-01 00:00:00.
    pub fn from_nanos(nanos: i64) -> Self {
        Timestamp { nanos }
    }

    /// Nanoseconds since 1970-01-01 00:00:00.
    pub fn nanos(&self) -> i64 {
        self.nanos
    }

    /// Seconds from `origin` to `self` (negative if `self` is earlier).
    pub fn seconds_since(&self, origin: Timestamp) -> f64 {
        (self.nanos - origin.nanos) as f64 * 1e-9
    }

    /// Parses `YYYY-MM-DD HH:MM:SS` with an optional fraction of 1 to 9 digits after a `.`
    /// (`T` is accepted instead of the space). The error says which part is wrong.
    pub fn parse(s: &str) -> Result<Self, String> {
        let b = s.as_bytes();
        let bad = || format!("time stamp `{s}` is not `YYYY-MM-DD HH:MM:SS[.fff]`");
        if b.len() < 19 || b[4] != b'-' || b[7] != b'-' || !(b[10] == b' ' || b[10] == b'T') || b[13] != b':' || b[16] != b':' {
            return Err(bad());
        }
        let num = |range: std::ops::Range<usize>| -> Result<i64, String> {
            let part = &s[range];
            if part.bytes().all(|c| c.is_ascii_digit()) {
                part.parse::<i64>().map_err(|_| bad())
            } else {
                Err(bad())
            }
        };
        let (year, month, day) = (num(0..4)?, num(5..7)?, num(8..10)?);
        // Nanoseconds in an i64 reach from 1677 to 2262; a logger's clock is well inside
        // this, and a year outside it is a typo (it would wrap around without it).
        if !(1900..=2200).contains(&year) {
            return Err(format!("time stamp `{s}`: the year {year} is outside 1900-2200 (a typo?)"));
        }
        let (hour, minute, second) = (num(11..13)?, num(14..16)?, num(17..19)?);
        if !(1..=12).contains(&month) || day < 1 || day > days_in_month(year, month) {
            return Err(format!("time stamp `{s}` has no such date"));
        }
        if hour > 23 || minute > 59 || second > 59 {
            return Err(format!("time stamp `{s}` has no such time of day"));
        }
        let mut frac_nanos = 0;
        if b.len() > 19 {
            let frac = &s[19..];
            let digits = frac.strip_prefix('.').ok_or_else(bad)?;
            if digits.is_empty() || digits.len() > 9 || !digits.bytes().all(|c| c.is_ascii_digit()) {
                return Err(format!("time stamp `{s}` needs 1 to 9 digits after the decimal point"));
            }
            frac_nanos = digits.parse::<i64>().map_err(|_| bad())? * 10_i64.pow(9 - digits.len() as u32);
        }
        let days = days_from_civil(year, month, day);
        let secs = days * 86_400 + hour * 3_600 + minute * 60 + second;
        Ok(Timestamp { nanos: secs * 1_000_000_000 + frac_nanos })
    }
}

impl fmt::Display for Timestamp {
    /// `YYYY-MM-DD HH:MM:SS.mmm`, the logger's own format (the fraction is truncated to
    /// milliseconds; nine digits are shown if it is not a whole number of milliseconds).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let secs = self.nanos.div_euclid(1_000_000_000);
        let frac = self.nanos.rem_euclid(1_000_000_000);
        let (days, sod) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
        let (y, m, d) = civil_from_days(days);
        write!(f, "{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02}", sod / 3600, (sod / 60) % 60, sod % 60)?;
        if frac % 1_000_000 == 0 {
            write!(f, ".{:03}", frac / 1_000_000)
        } else {
            write!(f, ".{frac:09}")
        }
    }
}

impl Serialize for Timestamp {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

fn is_leap(year: i64) -> bool {
    (year % 4 == 0 && year % 100 != 0) || year % 400 == 0
}

fn days_in_month(year: i64, month: i64) -> i64 {
    match month {
        1 | 3 | 5 | 7 | 8 | 10 | 12 => 31,
        4 | 6 | 9 | 11 => 30,
        _ if is_leap(year) => 29,
        _ => 28,
    }
}

/// Days since 1970-01-01 of a proleptic Gregorian date (H. Hinnant's `days_from_civil`).
fn days_from_civil(year: i64, month: i64, day: i64) -> i64 {
    let y = if month <= 2 { year - 1 } else { year };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (month + 9) % 12;
    let doy = (153 * mp + 2) / 5 + day - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// Inverse of [`days_from_civil`].
fn civil_from_days(days: i64) -> (i64, i64, i64) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + if month <= 2 { 1 } else { 0 };
    (year, month, day)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_appendix_a_example() {
        let t = Timestamp::parse("2015-01-05 00:00:02.290").unwrap();
        // 2015-01-05 is 16440 days after 1970-01-01 (45 years incl. 11 leap days + 4 days).
        assert_eq!(t.nanos(), (16_440 * 86_400 + 2) * 1_000_000_000 + 290_000_000);
        assert_eq!(t.to_string(), "2015-01-05 00:00:02.290");
        let u = Timestamp::parse("2015-01-05T00:00:03.3").unwrap();
        assert!((u.seconds_since(t) - 1.01).abs() < 1e-12);
        assert_eq!(Timestamp::parse("2016-02-29 23:59:59").unwrap().to_string(), "2016-02-29 23:59:59.000");
    }

    #[test]
    fn rejects_impossible_stamps() {
        for s in ["2015-02-29 00:00:00", "2015-13-01 00:00:00", "2015-01-05 24:00:00", "2015-01-05 00:00:02.", "2015-01-05 00:00:02,290", "05-01-2015 00:00:02", "2015-01-05 00:0a:02"] {
            assert!(Timestamp::parse(s).is_err(), "{s}");
        }
    }
}
