//! UTC time stamps as seconds since 1970-01-01 00:00 (proleptic Gregorian, no leap
//! seconds), parsed from and written as ISO 8601.

use crate::error::{Error, Result};

/// Days since 1970-01-01 of a civil date (H. Hinnant's `days_from_civil`).
pub(crate) fn days_from_civil(y: i64, m: u32, d: u32) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = if y >= 0 { y } else { y - 399 } / 400;
    let yoe = y - era * 400;
    let mp = (m as i64 + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d as i64 - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// The civil date (year, month, day) of a day number since 1970-01-01.
pub(crate) fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = if z >= 0 { z } else { z - 146_096 } / 146_097;
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (
        if m <= 2 {
            yoe + era * 400 + 1
        } else {
            yoe + era * 400
        },
        m,
        d,
    )
}

fn days_in_month(y: i64, m: u32) -> u32 {
    match m {
        1 | 3 | 5 | 7 | 8 | 10 | 12 => 31,
        4 | 6 | 9 | 11 => 30,
        _ if (y % 4 == 0 && y % 100 != 0) || y % 400 == 0 => 29,
        _ => 28,
    }
}

/// Seconds since 1970 of a checked civil date and time; `Err` names the bad field.
pub(crate) fn utc_seconds(y: i64, mo: u32, d: u32, h: u32, mi: u32, s: u32) -> Result<i64> {
    let bad = |k: &str, v: u32| Err(Error::value(k, format!("{v} is out of range")));
    if !(1..=12).contains(&mo) {
        return bad("month", mo);
    }
    if d < 1 || d > days_in_month(y, mo) {
        return bad("day", d);
    }
    if h > 23 {
        return bad("hour", h);
    }
    if mi > 59 {
        return bad("minute", mi);
    }
    if s > 59 {
        return bad("second", s);
    }
    Ok(days_from_civil(y, mo, d) * 86_400 + (h * 3600 + mi * 60 + s) as i64)
}

/// Parse `YYYY-MM-DD[(T| )hh:mm[:ss]][Z|+00:00]` (UTC only).
pub(crate) fn parse_iso8601(text: &str) -> Result<i64> {
    let t = text.trim();
    let err = |why: &str| {
        Error::value(
            "time",
            format!("`{text}` is not an ISO 8601 UTC time (YYYY-MM-DDThh:mm[:ss][Z]): {why}"),
        )
    };
    let t = t
        .strip_suffix('Z')
        .or_else(|| t.strip_suffix("+00:00"))
        .unwrap_or(t);
    let (date, time) = match t.find(['T', ' ']) {
        Some(i) => (&t[..i], &t[i + 1..]),
        None => (t, "00:00"),
    };
    let num = |s: &str| s.parse::<u32>().map_err(|_| err("not a number"));
    let dp: Vec<&str> = date.split('-').collect();
    if dp.len() != 3 || dp[0].len() != 4 {
        return Err(err("date must be YYYY-MM-DD"));
    }
    let tp: Vec<&str> = time.split(':').collect();
    if !(2..=3).contains(&tp.len()) {
        return Err(err(
            "time must be hh:mm or hh:mm:ss (offsets other than Z refused)",
        ));
    }
    let sec = if tp.len() == 3 { num(tp[2])? } else { 0 };
    utc_seconds(
        num(dp[0])? as i64,
        num(dp[1])?,
        num(dp[2])?,
        num(tp[0])?,
        num(tp[1])?,
        sec,
    )
    .map_err(|e| err(&e.to_string()))
}

/// `YYYY-MM-DDThh:mm:ssZ`.
pub(crate) fn format_iso8601(t: i64) -> String {
    let (y, m, d) = civil_from_days(t.div_euclid(86_400));
    let s = t.rem_euclid(86_400);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        s / 3600,
        s % 3600 / 60,
        s % 60
    )
}

/// Month 1-12 of a time.
pub(crate) fn month_of(t: i64) -> u32 {
    civil_from_days(t.div_euclid(86_400)).1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_known_values() {
        assert_eq!(parse_iso8601("1970-01-01T00:00:00Z").unwrap(), 0);
        // 2018-01-01 00:40 UTC = 1514764800 + 2400
        assert_eq!(parse_iso8601("2018-01-01 00:40").unwrap(), 1_514_767_200);
        assert_eq!(parse_iso8601("2000-02-29T12:00Z").unwrap(), 951_825_600);
        for t in [-86_400 * 365 * 80, 0, 951_825_600, 4_102_444_800] {
            assert_eq!(parse_iso8601(&format_iso8601(t)).unwrap(), t);
        }
        assert!(parse_iso8601("2019-02-29T00:00Z").is_err());
        assert!(parse_iso8601("2019-01-01T00:00+01:00").is_err());
        assert_eq!(month_of(951_825_600), 2);
    }
}
