//! Time stamps in a CSV time column, as recorders and data portals write them.
//!
//! A PMU or WAMS export, a TSO's open frequency data and a plant historian write the time of
//! each sample, not seconds from the start. Accepted forms (one per file):
//!
//! - a date and a time, ISO 8601 or close to it: `2025-04-28T12:32:57.120Z`,
//!   `2025-04-28 12:32:57,120`, `2025/04/28 12:32:57`, `28.04.2025 12:32:57.120`; an offset
//!   `Z`, `UTC`, `GMT`, `+02:00`, `+0200` or `+02` is applied (the time is taken to UTC), a stamp
//!   without one is read as written (local time: a daylight-saving change then shows as a gap or
//!   as time going back, which the data checks report);
//! - a time of day alone, `12:32:57.120`: a recording that passes midnight continues into the
//!   next day (a step back of more than 12 h is read as the next day).
//!
//! Fractions of a second up to nanoseconds are kept exactly: stamps are integers of nanoseconds,
//! and the trace's time is the difference from the first row, in seconds. Day-first dates with
//! slashes (`28/04/2025`) are refused: `04/05/2025` cannot be told from the US month-first form.

/// What a time stamp holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A date and a time: nanoseconds since 1970-01-01 (UTC where the stamp gave an offset).
    DateTime,
    /// A time of day: nanoseconds since midnight.
    TimeOfDay,
}

/// A parsed time stamp.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Stamp {
    pub ns: i128,
    pub kind: Kind,
    /// Whether the stamp named its offset from UTC.
    pub zoned: bool,
}

/// The forms [`parse`] accepts, for messages.
pub const FORMS: &str =
    "2025-04-28T12:32:57.120Z, 2025-04-28 12:32:57.120+02:00, 28.04.2025 12:32:57,120 or 12:32:57.120";

const NS_PER_S: i128 = 1_000_000_000;
/// Nanoseconds in a day.
pub const DAY_NS: i128 = 86_400 * NS_PER_S;

/// A cursor over the bytes of a cell.
struct Cursor<'a> {
    b: &'a [u8],
    i: usize,
}

impl Cursor<'_> {
    fn peek(&self) -> Option<u8> {
        self.b.get(self.i).copied()
    }

    fn eat(&mut self, c: u8) -> bool {
        let hit = self.peek() == Some(c);
        self.i += usize::from(hit);
        hit
    }

    /// Between `min` and `max` decimal digits, as a number, and how many there were.
    fn digits(&mut self, min: usize, max: usize) -> Option<(i128, usize)> {
        let start = self.i;
        let mut v: i128 = 0;
        while self.i - start < max {
            match self.peek() {
                Some(c @ b'0'..=b'9') => {
                    v = v * 10 + i128::from(c - b'0');
                    self.i += 1;
                }
                _ => break,
            }
        }
        let n = self.i - start;
        (n >= min).then_some((v, n))
    }

    fn spaces(&mut self) -> usize {
        let start = self.i;
        while self.peek() == Some(b' ') {
            self.i += 1;
        }
        self.i - start
    }

    fn done(&self) -> bool {
        self.i == self.b.len()
    }
}

/// Days from 1970-01-01 to a proleptic Gregorian date (Howard Hinnant's `days_from_civil`).
fn days_from_civil(y: i128, m: i128, d: i128) -> i128 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

fn days_in_month(y: i128, m: i128) -> i128 {
    match m {
        1 | 3 | 5 | 7 | 8 | 10 | 12 => 31,
        4 | 6 | 9 | 11 => 30,
        _ if (y % 4 == 0 && y % 100 != 0) || y % 400 == 0 => 29,
        _ => 28,
    }
}

/// `YYYY-MM-DD`, `YYYY/MM/DD` or `DD.MM.YYYY`: the days since 1970-01-01 (the cursor is
/// left anywhere when there is none).
fn date(c: &mut Cursor<'_>) -> Option<i128> {
    let (a, na) = c.digits(1, 4)?;
    let (y, m, d) = if na == 4 {
        let sep = c.peek().filter(|s| matches!(s, b'-' | b'/'))?;
        c.i += 1;
        let (m, _) = c.digits(1, 2)?;
        if !c.eat(sep) {
            return None;
        }
        let (d, _) = c.digits(1, 2)?;
        (a, m, d)
    } else if na <= 2 && c.eat(b'.') {
        let (m, _) = c.digits(1, 2)?;
        if !c.eat(b'.') {
            return None;
        }
        (c.digits(4, 4)?.0, m, a)
    } else {
        return None;
    };
    ((1..=12).contains(&m) && (1..=days_in_month(y, m)).contains(&d)).then(|| days_from_civil(y, m, d))
}

/// `H:MM`, `HH:MM:SS` and a fraction after `.` or `,`: nanoseconds since midnight.
fn time_of_day(c: &mut Cursor<'_>) -> Option<i128> {
    let (h, _) = c.digits(1, 2)?;
    if !c.eat(b':') {
        return None;
    }
    let (mi, _) = c.digits(2, 2)?;
    let mut s = 0;
    let mut frac = 0;
    if c.eat(b':') {
        s = c.digits(2, 2)?.0;
        if c.eat(b'.') || c.eat(b',') {
            let (f, n) = c.digits(1, 9)?;
            frac = f * 10_i128.pow(9 - n as u32);
            // Digits beyond nanoseconds are below what any recorder resolves.
            while matches!(c.peek(), Some(b'0'..=b'9')) {
                c.i += 1;
            }
        }
    }
    // A leap second (…:59:60) is accepted as the next minute's first second.
    (h < 24 && mi < 60 && s <= 60).then_some(((h * 60 + mi) * 60 + s) * NS_PER_S + frac)
}

/// The end of a stamp: nothing, or an offset from UTC (`Z`, `UTC`, `GMT`, `±HH`, `±HHMM`,
/// `±HH:MM`): (nanoseconds to subtract, whether an offset was given).
fn offset(c: &mut Cursor<'_>) -> Option<(i128, bool)> {
    c.spaces();
    if c.done() {
        return Some((0, false));
    }
    let rest = &c.b[c.i..];
    for name in [&b"Z"[..], b"z", b"UTC", b"GMT"] {
        if rest == name {
            c.i = c.b.len();
            return Some((0, true));
        }
    }
    let sign = match c.peek()? {
        b'+' => 1,
        b'-' => -1,
        _ => return None,
    };
    c.i += 1;
    let (h, _) = c.digits(2, 2)?;
    let mut m = 0;
    if c.eat(b':') {
        m = c.digits(2, 2)?.0;
    } else if let Some((v, _)) = c.digits(2, 2) {
        m = v;
    }
    (c.done() && h <= 14 && m < 60).then_some((sign * (h * 60 + m) * 60 * NS_PER_S, true))
}

/// A time stamp, or `None` if the cell is not one of the accepted forms ([`FORMS`]).
pub fn parse(cell: &str) -> Option<Stamp> {
    let b = cell.trim().as_bytes();
    // A date, if the cell starts with one; otherwise a time of day from the start.
    let mut probe = Cursor { b, i: 0 };
    let day = date(&mut probe);
    let mut c = if day.is_some() { probe } else { Cursor { b, i: 0 } };
    if day.is_some() && !(c.eat(b'T') || c.eat(b't') || c.spaces() > 0) {
        return None;
    }
    let tod = time_of_day(&mut c)?;
    let (zone, zoned) = offset(&mut c)?;
    let kind = if day.is_some() { Kind::DateTime } else { Kind::TimeOfDay };
    Some(Stamp { ns: day.unwrap_or(0) * DAY_NS + tod - zone, kind, zoned })
}

/// A stamp as `2025-04-28T12:32:57.120000000` (UTC where the file gave offsets), for messages.
pub fn describe(s: &Stamp) -> String {
    let (days, rem) = (s.ns.div_euclid(DAY_NS), s.ns.rem_euclid(DAY_NS));
    let secs = rem / NS_PER_S;
    let time = format!("{:02}:{:02}:{:02}.{:09}", secs / 3600, secs / 60 % 60, secs % 60, rem % NS_PER_S);
    match s.kind {
        Kind::TimeOfDay => time,
        Kind::DateTime => {
            // civil_from_days (Hinnant).
            let z = days + 719_468;
            let era = z.div_euclid(146_097);
            let doe = z - era * 146_097;
            let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
            let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
            let mp = (5 * doy + 2) / 153;
            let d = doy - (153 * mp + 2) / 5 + 1;
            let m = if mp < 10 { mp + 3 } else { mp - 9 };
            let y = yoe + era * 400 + i128::from(m <= 2);
            format!("{y:04}-{m:02}-{d:02}T{time}{}", if s.zoned { "Z" } else { "" })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ns(cell: &str) -> i128 {
        parse(cell).unwrap_or_else(|| panic!("{cell}")).ns
    }

    #[test]
    fn iso_forms_agree_on_one_instant() {
        // 2025-04-28T10:32:57.12Z, written five ways.
        let want = ns("2025-04-28T10:32:57.120Z");
        for cell in [
            "2025-04-28 10:32:57.12",
            "2025-04-28T12:32:57.120+02:00",
            "2025-04-28T12:32:57,120+0200",
            "2025/04/28 08:32:57.120-02",
            "28.04.2025 10:32:57.120000 UTC",
            " 2025-04-28T10:32:57.120000000z ",
        ] {
            assert_eq!(ns(cell), want, "{cell}");
        }
        // 55 years, 117 days (13 of them leap days in between) after the epoch.
        assert_eq!(want, ((days_from_civil(2025, 4, 28) * 86_400 + 10 * 3600 + 32 * 60 + 57) * NS_PER_S) + 120_000_000);
        assert_eq!(days_from_civil(1970, 1, 1), 0);
        assert_eq!(days_from_civil(2000, 3, 1), 11_017);
        assert_eq!(describe(&parse("2024-02-29T23:59:59.5Z").unwrap()), "2024-02-29T23:59:59.500000000Z");
    }

    #[test]
    fn steps_are_exact_to_the_nanosecond_across_days_and_years() {
        assert_eq!(ns("2024-12-31T23:59:59.999999999Z") + 1, ns("2025-01-01T00:00:00Z"));
        assert_eq!(ns("2025-03-01 00:00:00") - ns("2025-02-28 23:59:59.98"), 20_000_000);
        assert_eq!(ns("2024-03-01 00:00:00") - ns("2024-02-28 00:00:00"), 2 * DAY_NS);
        assert_eq!(parse("12:00:00.02").unwrap().kind, Kind::TimeOfDay);
        assert_eq!(ns("00:00:01") - ns("23:59:59") + DAY_NS, 2 * NS_PER_S);
    }

    #[test]
    fn numbers_dates_alone_and_ambiguous_or_impossible_stamps_are_not_stamps() {
        for cell in [
            "12.5",
            "1735689600",
            "2025-04-28",
            "28/04/2025 12:00:00",
            "2025-02-29 00:00:00",
            "2025-13-01 00:00:00",
            "24:00:00",
            "12:61:00",
            "12:00:00 CET",
            "2025-04-28T12:00:00+2",
            "",
            "2025-04-28X12:00:00",
        ] {
            assert_eq!(parse(cell), None, "{cell}");
        }
    }
}
