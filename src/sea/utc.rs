//! UTC time stamps as seconds since 1970-01-01 00:00 (proleptic Gregorian, no leap
//! seconds), 64-bit, parsed from and written as ISO 8601 with the `jiff` crate, and the CF
//! `units since epoch` convention of NetCDF time variables.
//!
//! Record times must lie in [`RECORD_TIMES`] (1900-01-01 to 9998-12-31): a record's random
//! streams are keyed by its minute since 1900 (`study::records::record_stream`), which is
//! unique for every minute of that span.

use crate::error::{Error, Result};
use jiff::civil::DateTime;
use jiff::tz::Offset;
use jiff::Timestamp;

/// First and last second a record may carry (1900-01-01T00:00:00Z to 9998-12-31T23:59:59Z):
/// the minutes since 1900 of this span fit 32 bits, so every record minute has its own
/// random stream. Times outside are refused, naming the file and line.
pub const RECORD_TIMES: std::ops::RangeInclusive<i64> = -2_208_988_800..=253_370_764_799;

/// `Err` naming the time when `t` (seconds since 1970) lies outside [`RECORD_TIMES`].
pub(crate) fn check_record_time(t: i64) -> Result<i64> {
    if RECORD_TIMES.contains(&t) {
        return Ok(t);
    }
    Err(Error::value(
        "time",
        format!(
            "{} is outside the record times 1900-01-01T00:00:00Z to 9998-12-31T23:59:59Z",
            format_iso8601(t)
        ),
    ))
}

/// Seconds since 1970 of a checked civil date and time; `Err` names the bad field.
pub(crate) fn utc_seconds(y: i64, mo: u32, d: u32, h: u32, mi: u32, s: u32) -> Result<i64> {
    let small = |v: i64| i8::try_from(v).unwrap_or(i8::MAX);
    let year =
        i16::try_from(y).map_err(|_| Error::value("year", format!("{y} is out of range")))?;
    let dt = DateTime::new(
        year,
        small(mo.into()),
        small(d.into()),
        small(h.into()),
        small(mi.into()),
        small(s.into()),
        0,
    )
    .map_err(|e| Error::value("date", e.to_string()).because(e))?;
    Offset::UTC
        .to_timestamp(dt)
        .map(Timestamp::as_second)
        .map_err(|e| Error::value("date", e.to_string()).because(e))
}

/// Parse an ISO 8601 / RFC 3339 time: `YYYY-MM-DD[(T| )hh:mm[:ss]]` read as UTC, or with an
/// offset (`Z`, `+01:00`, `-0330`) read as that instant. Fractions of a second are refused.
pub(crate) fn parse_iso8601(text: &str) -> Result<i64> {
    let t = text.trim();
    let err = |why: String| {
        Error::value(
            "time",
            format!("`{text}` is not an ISO 8601 time (YYYY-MM-DD[Thh:mm[:ss]][Z|+hh:mm]): {why}"),
        )
    };
    let ts = match t.parse::<Timestamp>() {
        Ok(ts) => ts,
        Err(with_offset) => {
            let dt = t.parse::<DateTime>().map_err(|e| {
                err(if t.contains(['Z', 'z', '+']) {
                    with_offset.to_string()
                } else {
                    e.to_string()
                })
            })?;
            Offset::UTC
                .to_timestamp(dt)
                .map_err(|e| err(e.to_string()).because(e))?
        }
    };
    if ts.subsec_nanosecond() != 0 {
        return Err(err("fractions of a second are not used".into()));
    }
    Ok(ts.as_second())
}

/// `YYYY-MM-DDThh:mm:ssZ` (years 0000 to 9999; a time outside jiff's span as `N s since 1970`).
pub(crate) fn format_iso8601(t: i64) -> String {
    match Timestamp::from_second(t) {
        Ok(ts) => {
            let d = Offset::UTC.to_datetime(ts);
            format!(
                "{:04}-{:02}-{:02}T{:02}:{:02}:{:02}Z",
                d.year(),
                d.month(),
                d.day(),
                d.hour(),
                d.minute(),
                d.second()
            )
        }
        Err(_) => format!("{t} s since 1970"),
    }
}

/// Month 1-12 of a time (UTC).
pub(crate) fn month_of(t: i64) -> u32 {
    Timestamp::from_second(t).map_or(1, |ts| Offset::UTC.to_datetime(ts).month() as u32)
}

/// Seconds per unit of a CF time `units` string.
fn cf_unit_seconds(unit: &str) -> Option<f64> {
    Some(match unit.to_ascii_lowercase().as_str() {
        "seconds" | "second" | "secs" | "sec" | "s" => 1.0,
        "minutes" | "minute" | "mins" | "min" => 60.0,
        "hours" | "hour" | "hrs" | "hr" | "h" => 3600.0,
        "days" | "day" | "d" => 86_400.0,
        _ => return None,
    })
}

/// A CF time axis (`units = "<unit> since <epoch>"`, calendar standard, gregorian or
/// proleptic_gregorian): its epoch [s since 1970] and seconds per unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CfTime {
    epoch_s: i64,
    unit_s: f64,
}

impl CfTime {
    /// Read `units` (e.g. `days since 1990-01-01 00:00:00`, `seconds since
    /// 1970-01-01T00:00:00Z`, `hours since 1900-01-01`) and the optional `calendar`.
    pub(crate) fn parse(units: &str, calendar: Option<&str>) -> Result<CfTime> {
        let bad = |why: String| Error::value("units", format!("`{units}`: {why}"));
        if let Some(c) = calendar {
            let c = c.trim().to_ascii_lowercase();
            if !matches!(c.as_str(), "standard" | "gregorian" | "proleptic_gregorian") {
                return Err(Error::value(
                    "calendar",
                    format!("`{c}` is not read (standard, gregorian or proleptic_gregorian)"),
                ));
            }
        }
        let (unit, epoch) = units
            .trim()
            .split_once(" since ")
            .ok_or_else(|| bad("expected `<unit> since <epoch>`".into()))?;
        let unit_s = cf_unit_seconds(unit.trim()).ok_or_else(|| {
            bad(format!(
                "unknown unit `{unit}` (seconds, minutes, hours, days)"
            ))
        })?;
        let epoch_s = parse_cf_epoch(epoch.trim()).map_err(|e| bad(e.to_string()).because(e))?;
        // The standard calendar is Julian before 1582-10-15: refuse an epoch there.
        let gregorian_start = -12_219_292_800;
        if epoch_s < gregorian_start {
            return Err(bad("an epoch before 1582-10-15 is not read".into()));
        }
        Ok(CfTime { epoch_s, unit_s })
    }

    /// Seconds since 1970 of the value `v` of the axis, rounded to the second; `Err` when
    /// `v` is not finite or the time lies outside [`RECORD_TIMES`].
    pub(crate) fn seconds(&self, v: f64) -> Result<i64> {
        let s = (v * self.unit_s).round();
        let span = (RECORD_TIMES.end() - RECORD_TIMES.start()) as f64;
        if !(s.is_finite() && s.abs() <= span) {
            return Err(Error::value(
                "time",
                format!("{v} is not a time of the records"),
            ));
        }
        check_record_time(self.epoch_s + s as i64)
    }
}

/// A CF epoch: an ISO 8601 time, also with a one-digit month, day or hour, a fraction of a
/// second (`00:00:00.0`) or a trailing `UTC`/` 0:00` offset as netCDF tools write them.
fn parse_cf_epoch(text: &str) -> Result<i64> {
    let t = text.trim().trim_end_matches("UTC").trim();
    let t = t
        .strip_suffix(" 0:00")
        .or(t.strip_suffix(" 00:00"))
        .unwrap_or(t);
    let (date, time) = t.split_once(['T', ' ']).unwrap_or((t, "0:0:0"));
    let time = time.trim_end_matches('Z');
    let num = |s: &str| s.trim().parse::<i64>().ok();
    let d: Vec<Option<i64>> = date.splitn(3, '-').map(num).collect();
    let hms: Vec<&str> = time.split(':').collect();
    let sec = hms.get(2).map_or(Some(0.0), |s| s.parse::<f64>().ok());
    match (d.as_slice(), sec) {
        ([Some(y), Some(m), Some(dd)], Some(sec)) if sec.fract() == 0.0 && hms.len() <= 3 => {
            let h = num(hms[0]).unwrap_or(-1);
            let mi = hms.get(1).map_or(Some(0), |s| num(s)).unwrap_or(-1);
            let u = |v: i64| u32::try_from(v).unwrap_or(u32::MAX);
            utc_seconds(*y, u(*m), u(*dd), u(h), u(mi), sec as u32)
        }
        _ => parse_iso8601(text),
    }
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
        assert!(parse_iso8601("2018-01-01T00:00:00.5Z").is_err());
        assert_eq!(month_of(951_825_600), 2);
    }

    #[test]
    fn offsets_are_instants() {
        // 2019-01-01T00:00+01:00 is 2018-12-31T23:00Z.
        assert_eq!(
            parse_iso8601("2019-01-01T00:00+01:00").unwrap(),
            parse_iso8601("2018-12-31T23:00Z").unwrap()
        );
        assert_eq!(
            parse_iso8601("2019-01-01T00:00-03:30").unwrap(),
            parse_iso8601("2019-01-01T03:30:00Z").unwrap()
        );
    }

    #[test]
    fn cf_units_since_an_epoch() {
        let ww3 = CfTime::parse("days since 1990-01-01 00:00:00", Some("standard")).unwrap();
        assert_eq!(
            ww3.seconds(10_227.5).unwrap(),
            parse_iso8601("2018-01-01T12:00Z").unwrap()
        );
        let era5 = CfTime::parse("hours since 1900-01-01 00:00:00.0", None).unwrap();
        assert_eq!(
            era5.seconds(1_034_376.0).unwrap(),
            parse_iso8601("2018-01-01T00:00Z").unwrap()
        );
        let cdip = CfTime::parse("seconds since 1970-01-01T00:00:00Z", None).unwrap();
        assert_eq!(cdip.seconds(1_514_764_800.0).unwrap(), 1_514_764_800);
        let short = CfTime::parse("hours since 1900-1-1 0:0:0", None).unwrap();
        assert_eq!(short, era5);
        assert!(CfTime::parse("days since 1990-01-01", Some("noleap")).is_err());
        assert!(CfTime::parse("fortnights since 1990-01-01", None).is_err());
        assert!(CfTime::parse("days after 1990-01-01", None).is_err());
        assert!(ww3.seconds(f64::NAN).is_err());
        assert!(ww3.seconds(-40_000.0).is_err(), "before 1900");
    }

    #[test]
    fn record_times_are_bounded_and_64_bit() {
        assert_eq!(
            *RECORD_TIMES.start(),
            parse_iso8601("1900-01-01T00:00Z").unwrap()
        );
        assert_eq!(
            *RECORD_TIMES.end(),
            parse_iso8601("9998-12-31T23:59:59Z").unwrap()
        );
        // The minutes since 1900 of the whole span fit 32 bits.
        let minutes = (RECORD_TIMES.end() - RECORD_TIMES.start()) / 60;
        assert!(u32::try_from(minutes).is_ok());
        assert!(check_record_time(parse_iso8601("1899-12-31T23:59Z").unwrap()).is_err());
        assert!(check_record_time(parse_iso8601("1000-01-01T00:00Z").unwrap()).is_err());
    }
}
