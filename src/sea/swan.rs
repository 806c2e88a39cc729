//! Reader for SWAN 2-D spectral files (`.spec` ASCII, SWAN user manual, appendix D
//! "Spectrum files, input and output"), `[[records]] kind = "swan"`:
//!
//! ```text
//! SWAN   1                                Swan standard spectral file
//! $ comment lines
//! TIME                                    time-dependent data
//!      1                                  time coding option
//! LONLAT (or LOCATIONS)                   locations
//!      2                                  number of locations
//!   -53.20  47.10  [name]
//!   ...
//! AFREQ (or RFREQ)                        frequencies in Hz
//!     12                                  number of frequencies
//!     0.0500 ...                          one a line
//! NDIR (or CDIR)                          directions in degrees
//!     24                                  number of directions
//!     ...
//! QUANT
//!      1                                  number of quantities in table
//! VaDens                                  variance densities in m2/Hz/degr
//! m2/Hz/degr                              unit
//!   -0.9900E+02                           exception value
//! 20180101.000000                         date and time (YYYYMMDD.hhmmss), per time:
//! FACTOR | NODATA | ZERO                  per location
//!     0.12345E-04                         then one line of ndir integers per frequency
//! ```
//!
//! The density is FACTOR x integer (m2/Hz/degree), integrated over direction (360/N degrees
//! a bin, the grid regular) to m2/Hz: the heaving float is omnidirectional. `NODATA`, or an
//! integer equal to the exception value, makes the record missing (skipped and listed);
//! `ZERO` is a calm. `station = N` (0-based) or a location's name selects the location when
//! the file has several. Energy densities (`EnDens`), stationary files (no `TIME`) and 1-D
//! files are refused by name.

use std::path::Path;

use crate::error::{Error, Result};
use crate::input::read_text_maybe_gz;
use crate::sea::nc_records::{MAX_RECORD_TIMES, MAX_SPECTRAL_BINS, MAX_STATIONS};
use crate::sea::record_rows::{FileRecord, FileSpectra};
use crate::sea::record_table::{station_index, StationRef};
use crate::sea::spectrum::{mhkit_bin_widths, Spectrum};
use crate::sea::utc::utc_seconds;

/// The lines of the file with their 1-based numbers, comment lines (`$`) dropped.
struct Lines<'a> {
    it: std::iter::Peekable<Box<dyn Iterator<Item = (usize, &'a str)> + 'a>>,
    path: &'a Path,
    last: usize,
}

impl<'a> Lines<'a> {
    fn new(text: &'a str, path: &'a Path) -> Lines<'a> {
        let it: Box<dyn Iterator<Item = (usize, &'a str)>> = Box::new(
            text.lines()
                .enumerate()
                .map(|(i, l)| (i + 1, l.trim()))
                .filter(|(_, l)| !l.is_empty() && !l.starts_with('$')),
        );
        Lines {
            it: it.peekable(),
            path,
            last: 0,
        }
    }

    fn err(&self, line: usize, what: &str, why: String) -> Error {
        Error::parse(self.path, line, what, why)
    }

    /// The next line, or an error saying what was expected.
    fn next(&mut self, what: &str) -> Result<(usize, &'a str)> {
        match self.it.next() {
            Some((n, l)) => {
                self.last = n;
                Ok((n, l))
            }
            None => Err(self.err(self.last + 1, what, "the file ends here".into())),
        }
    }

    /// The first word of the next line, uppercased, without consuming it.
    fn peek_keyword(&mut self) -> Option<String> {
        self.it
            .peek()
            .and_then(|(_, l)| l.split_whitespace().next())
            .map(str::to_ascii_uppercase)
    }

    /// A count line (`    12   number of frequencies`) of at most `max`.
    fn count(&mut self, what: &str, max: u64) -> Result<usize> {
        let (n, l) = self.next(what)?;
        let v: u64 = first(l)
            .parse()
            .map_err(|_| self.err(n, what, format!("expected a count, found `{l}`")))?;
        if v == 0 || v > max {
            return Err(self.err(n, what, format!("{v}: 1 to {max} are read")));
        }
        Ok(v as usize)
    }

    /// `n` lines each starting with a number.
    fn numbers(&mut self, what: &str, n: usize) -> Result<Vec<f64>> {
        let mut out = Vec::with_capacity(n);
        for _ in 0..n {
            let (k, l) = self.next(what)?;
            let v: f64 = first(l)
                .parse()
                .map_err(|_| self.err(k, what, format!("expected a number, found `{l}`")))?;
            if !v.is_finite() {
                return Err(self.err(k, what, format!("not finite: `{l}`")));
            }
            out.push(v);
        }
        Ok(out)
    }
}

fn first(l: &str) -> &str {
    l.split_whitespace().next().unwrap_or("")
}

/// The header: locations (with their names), frequencies, direction count and bin width,
/// exception value.
struct Header {
    names: Vec<String>,
    freq_hz: Vec<f64>,
    ndir: usize,
    ddir_deg: f64,
    exception: f64,
}

/// The next line, whose first word must be one of `keywords`.
fn keyword<'a>(lines: &mut Lines<'a>, keywords: &[&str], why: &str) -> Result<&'a str> {
    let (n, l) = lines.next(keywords[0])?;
    if keywords.contains(&first(l)) {
        return Ok(l);
    }
    Err(lines.err(
        n,
        keywords[0],
        format!("`{}`: expected {} ({why})", first(l), keywords.join(" or ")),
    ))
}

fn header(lines: &mut Lines) -> Result<Header> {
    let (n, l) = lines.next("SWAN")?;
    if !l.starts_with("SWAN") {
        return Err(lines.err(n, "SWAN", format!("not a SWAN spectral file: `{l}`")));
    }
    keyword(
        lines,
        &["TIME"],
        "a stationary file, without TIME, has no record times",
    )?;
    lines.next("time coding option")?;
    keyword(lines, &["LONLAT", "LOCATIONS"], "the locations")?;
    let nloc = lines.count("number of locations", MAX_STATIONS)?;
    let mut names = Vec::with_capacity(nloc);
    for _ in 0..nloc {
        let (_, l) = lines.next("location")?;
        names.push(l.split_whitespace().skip(2).collect::<Vec<_>>().join(" "));
    }
    keyword(lines, &["AFREQ", "RFREQ"], "the frequencies")?;
    let nf = lines.count("number of frequencies", MAX_SPECTRAL_BINS)?;
    let freq_hz = lines.numbers("frequency", nf)?;
    keyword(lines, &["NDIR", "CDIR"], "only 2-D spectra are read")?;
    let n = lines.last;
    let nd = lines.count("number of directions", MAX_SPECTRAL_BINS)?;
    let dirs = lines.numbers("direction", nd)?;
    let ddir_deg = regular_width(&dirs).ok_or_else(|| {
        lines.err(
            n,
            "NDIR",
            format!("the {nd} directions are not a regular grid around the circle"),
        )
    })?;
    keyword(lines, &["QUANT"], "the quantity table")?;
    lines.count("number of quantities", 1)?;
    keyword(
        lines,
        &["VaDens"],
        "only variance densities, m2/Hz/degr, are read",
    )?;
    lines.next("unit")?;
    let exception = lines.numbers("exception value", 1)?[0];
    Ok(Header {
        names,
        freq_hz,
        ndir: nd,
        ddir_deg,
        exception,
    })
}

/// 360 / N when the directions are a regular grid around the circle.
fn regular_width(dirs: &[f64]) -> Option<f64> {
    let dd = 360.0 / dirs.len() as f64;
    let mut s: Vec<f64> = dirs.iter().map(|d| d.rem_euclid(360.0)).collect();
    s.sort_by(f64::total_cmp);
    s.windows(2)
        .all(|w| ((w[1] - w[0]) - dd).abs() < 1e-3 * dd)
        .then_some(dd)
}

/// `YYYYMMDD.hhmmss` [s since 1970].
fn time_of(lines: &Lines, n: usize, l: &str) -> Result<i64> {
    let t = first(l);
    let bad = |why: String| lines.err(n, "date and time", format!("`{t}`: {why}"));
    let (d, h) = t
        .split_once('.')
        .ok_or_else(|| bad("expected YYYYMMDD.hhmmss".into()))?;
    if d.len() != 8 || h.len() != 6 || !t.replace('.', "").bytes().all(|b| b.is_ascii_digit()) {
        return Err(bad("expected YYYYMMDD.hhmmss".into()));
    }
    let num = |s: &str| s.parse::<u32>().unwrap_or(u32::MAX);
    utc_seconds(
        i64::from(num(&d[..4])),
        num(&d[4..6]),
        num(&d[6..]),
        num(&h[..2]),
        num(&h[2..4]),
        num(&h[4..]),
    )
    .map_err(|e| bad(e.to_string()).because(e))
}

/// One location's block: `Some(density)` integrated over direction, `None` for NODATA or an
/// exception value (with the reason).
fn block(
    lines: &mut Lines,
    h: &Header,
    keep: bool,
) -> Result<std::result::Result<Vec<f64>, String>> {
    let (n, l) = lines.next("FACTOR")?;
    match first(l).to_ascii_uppercase().as_str() {
        "NODATA" => return Ok(Err("NODATA".into())),
        "ZERO" => return Ok(Ok(vec![0.0; h.freq_hz.len()])),
        "FACTOR" => {}
        other => {
            return Err(lines.err(
                n,
                "FACTOR",
                format!("expected FACTOR, NODATA or ZERO, found `{other}`"),
            ))
        }
    }
    let factor = lines.numbers("factor", 1)?[0];
    let mut dens = vec![0.0; h.freq_hz.len()];
    let mut exceptions = 0;
    for d in dens.iter_mut() {
        let (k, l) = lines.next("density row")?;
        if !keep {
            continue;
        }
        let row: Vec<&str> = l.split_whitespace().collect();
        if row.len() != h.ndir {
            return Err(lines.err(
                k,
                "density row",
                format!("{} values, {} directions expected", row.len(), h.ndir),
            ));
        }
        for v in row {
            let i: f64 = v
                .parse::<i64>()
                .map_err(|_| lines.err(k, "density row", format!("not an integer: `{v}`")))?
                as f64;
            if i == h.exception {
                exceptions += 1;
            } else if i < 0.0 {
                return Err(lines.err(k, "density row", format!("negative density {i} x FACTOR")));
            } else {
                *d += i * factor * h.ddir_deg;
            }
        }
    }
    if exceptions > 0 {
        return Ok(Err(format!("exception value in {exceptions} bins")));
    }
    Ok(Ok(dens))
}

/// Read the SWAN file `path`, the location `station` (required when it has several).
pub(crate) fn read(path: &Path, station: Option<&StationRef>) -> Result<FileSpectra> {
    parse_swan(&read_text_maybe_gz(path)?, path, station)
}

/// The records of the SWAN text `text` (named `path` in messages), as [`read`] gives them
/// for a file (the fuzz targets' entry point).
pub fn parse_swan(text: &str, path: &Path, station: Option<&StationRef>) -> Result<FileSpectra> {
    let mut lines = Lines::new(text, path);
    let h = header(&mut lines)?;
    let nloc = h.names.len();
    let loc = station_index(path, &h.names, nloc, station, "locations")?;
    let mut out = FileSpectra::new(if nloc > 1 {
        format!("location {loc} `{}`", h.names[loc])
    } else {
        String::new()
    });
    let widths = mhkit_bin_widths(&h.freq_hz);
    let mut index = 0;
    while lines.peek_keyword().is_some() {
        let (n, l) = lines.next("date and time")?;
        let t = time_of(&lines, n, l)?;
        index += 1;
        if index as u64 > MAX_RECORD_TIMES {
            return Err(lines.err(
                n,
                "date and time",
                format!("more than {MAX_RECORD_TIMES} times"),
            ));
        }
        for j in 0..nloc {
            let b = block(&mut lines, &h, j == loc)?;
            if j != loc {
                continue;
            }
            match b {
                Err(why) => out.skip(t, n, format!("missing value: {why}")),
                Ok(dens) => {
                    let spectrum =
                        Spectrum::measured(h.freq_hz.clone(), dens, Some(widths.clone())).map_err(
                            |e| Error::parse(path, n, "record", e.to_string()).because(e),
                        )?;
                    out.records.push(FileRecord {
                        time_s: t,
                        index: n,
                        spectrum,
                    });
                }
            }
        }
    }
    if index == 0 {
        return Err(Error::parse(
            path,
            lines.last + 1,
            "date and time",
            "no records",
        ));
    }
    Ok(out)
}
