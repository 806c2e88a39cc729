//! The parameter hindcast CSV of `[[records]] kind = "csv"`: one JONSWAP per row.
//!
//! Without `[records.columns]` the header is `time`, `hs_m`, `tp_s` and optionally `te_s`,
//! `gamma`, and any other column is refused (a misspelt name is not silently ignored). With
//! `[records.columns]` the keys `time`, `hm0`, `tp`, `te`, `gamma` name the file's own
//! headers (`time` and `hm0` required, at least one of `tp` and `te`), and the other columns
//! (latitude, direction, ...) are ignored. `time_units = "hours since 1900-01-01"` reads a
//! numeric time column by the CF convention; otherwise times are ISO 8601 text, with an
//! offset or read as UTC.
//!
//! A row with Tp builds its JONSWAP from Hm0 and Tp (its Te, when given, is reported as the
//! record's Te). A row with Te and no Tp gets the JONSWAP whose Te on the default grid is
//! the given Te ([`jonswap_tp_for_te`]). A row with an empty Hm0, or neither Tp nor Te, is
//! skipped and listed.

use std::path::Path;

use crate::error::{Error, Result};
use crate::input::read_text_maybe_gz;
use crate::sea::record_rows::{RecordSea, SeaRecord, SkippedInfo};
use crate::sea::record_table::{CsvColumns, Filter};
use crate::sea::spectrum::{check_gamma, jonswap_tp_for_te, MAX_HS_M, MAX_TP_S};
use crate::sea::spectrum_spec::{default_grid_hz, OnGridVarianceMemo};
use crate::sea::utc::{check_record_time, format_iso8601, parse_iso8601, CfTime};

/// The quantities of a row, in the order of [`Layout::cols`].
const QUANTITIES: [&str; 5] = ["time", "hm0", "tp", "te", "gamma"];
/// The default header names (no `[records.columns]`).
const DEFAULT_NAMES: [&str; 5] = ["time", "hs_m", "tp_s", "te_s", "gamma"];

/// Where each quantity is in the file.
struct Layout {
    /// Column index of each of [`QUANTITIES`].
    cols: [Option<usize>; 5],
    /// The header name of each (for messages).
    names: [String; 5],
    time: Option<CfTime>,
}

impl Layout {
    fn new(headers: &csv::StringRecord, map: Option<&CsvColumns>, path: &Path) -> Result<Layout> {
        let names: [Option<String>; 5] = match map {
            None => DEFAULT_NAMES.map(|n| Some(n.to_string())),
            Some(c) => [
                Some(c.time.clone()),
                Some(c.hm0.clone()),
                c.tp.clone(),
                c.te.clone(),
                c.gamma.clone(),
            ],
        };
        let mut cols = [None; 5];
        for (i, h) in headers.iter().enumerate() {
            match names.iter().position(|n| n.as_deref() == Some(h)) {
                Some(k) if cols[k].is_some() => {
                    return Err(Error::parse(path, 1, h, "column appears twice"))
                }
                Some(k) => cols[k] = Some(i),
                None if map.is_none() => {
                    return Err(Error::parse(
                        path,
                        1,
                        h,
                        "unknown column (expected time, hs_m, tp_s, optional te_s, gamma; \
                         [records.columns] maps other names and ignores other columns)",
                    ))
                }
                None => {}
            }
        }
        for k in 0..5 {
            let required = k < 2 || (map.is_none() && k == 2);
            if let Some(n) = &names[k] {
                if cols[k].is_none() && (required || map.is_some()) {
                    return Err(Error::parse(path, 1, n, "missing column"));
                }
            }
        }
        if cols[2].is_none() && cols[3].is_none() {
            return Err(Error::parse(
                path,
                1,
                "header",
                "[records.columns] needs `tp` or `te` (or both)",
            ));
        }
        let time = map
            .and_then(|c| c.time_units.as_deref())
            .map(|u| CfTime::parse(u, None))
            .transpose()
            .map_err(|e| Error::parse(path, 1, "columns.time_units", e.to_string()).because(e))?;
        Ok(Layout {
            cols,
            names: std::array::from_fn(|k| {
                names[k].clone().unwrap_or_else(|| QUANTITIES[k].into())
            }),
            time,
        })
    }

    fn time(&self, cell: &str) -> Result<i64> {
        let t = match &self.time {
            None => parse_iso8601(cell)?,
            Some(cf) => {
                let v: f64 = cell.parse().map_err(|_| {
                    Error::value(
                        "time",
                        format!("`{cell}` is not a number of the time units"),
                    )
                })?;
                cf.seconds(v)?
            }
        };
        check_record_time(t)
    }
}

impl Layout {
    /// Why a row is skipped: the empty cells, the Hm0 column when `no_hm0`, and the period
    /// columns the file has when `no_period` (neither Tp nor Te given).
    fn missing_reason(&self, no_hm0: bool, no_period: bool) -> String {
        let mut empty = vec![];
        if no_hm0 {
            empty.push(self.names[1].as_str());
        }
        if no_period {
            let present = [2, 3].into_iter().filter(|&k| self.cols[k].is_some());
            empty.extend(present.map(|k| self.names[k].as_str()));
        }
        format!("missing value: empty {}", empty.join(", "))
    }
}

/// Read the hindcast CSV `path` (file `fi` of the set): its records in `out`, the rows
/// skipped for missing values in `sk`.
pub(crate) fn csv_records(
    path: &Path,
    fi: usize,
    map: Option<&CsvColumns>,
    flt: &Filter,
    out: &mut Vec<SeaRecord>,
    sk: &mut Vec<SkippedInfo>,
) -> Result<()> {
    let text = read_text_maybe_gz(path)?;
    let mut rdr = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let headers = rdr
        .headers()
        .map_err(|e| Error::parse(path, 1, "header", e.to_string()).because(e))?
        .clone();
    let layout = Layout::new(&headers, map, path)?;
    let grid = default_grid_hz();
    let mut on_grid = OnGridVarianceMemo::default();
    for row in rdr.records() {
        let row = row.map_err(|e| Error::parse(path, 0, "row", e.to_string()).because(e))?;
        let line = row.position().map(|p| p.line() as usize).unwrap_or(0);
        let cell = |k: usize| layout.cols[k].and_then(|i| row.get(i)).unwrap_or("");
        let t = layout
            .time(cell(0))
            .map_err(|e| Error::parse(path, line, &layout.names[0], e.to_string()).because(e))?;
        if !flt.keeps(t) {
            continue;
        }
        let num = |k: usize| hindcast_number(path, line, &layout.names[k], k, cell(k));
        let (hm0, tp, te, gamma) = (num(1)?, num(2)?, num(3)?, num(4)?);
        let (Some(hs_m), true) = (hm0, tp.is_some() || te.is_some()) else {
            sk.push(SkippedInfo {
                time_utc: format_iso8601(t),
                file: path.to_path_buf(),
                line,
                reason: layout.missing_reason(hm0.is_none(), tp.is_none() && te.is_none()),
            });
            continue;
        };
        if let Some(g) = gamma {
            check_gamma(g).map_err(|e| {
                Error::parse(path, line, &layout.names[4], e.to_string()).because(e)
            })?;
        }
        let tp_s = match (tp, te) {
            (Some(tp), _) => tp,
            (None, Some(te)) => {
                jonswap_tp_for_te(hs_m, te, gamma, &grid)
                    .map_err(|e| {
                        Error::parse(path, line, &layout.names[3], e.to_string()).because(e)
                    })?
                    .0
            }
            (None, None) => unreachable!("skipped above"),
        };
        on_grid
            .check_jonswap(hs_m, tp_s, gamma)
            .map_err(|e| Error::parse(path, line, &layout.names[2], e))?;
        out.push(SeaRecord {
            time_s: t,
            file: fi,
            line,
            sea: RecordSea::Jonswap { hs_m, tp_s, gamma },
            te_given_s: te,
            weight_s: flt.max_weight_s,
        });
    }
    Ok(())
}

/// A number of a hindcast CSV cell of quantity `k` (`None` when empty): finite, positive
/// and at most the range of its quantity (Hm0 that of a sea state's Hs, Tp and Te that of a
/// period; gamma is checked by [`check_gamma`]).
fn hindcast_number(path: &Path, line: usize, name: &str, k: usize, c: &str) -> Result<Option<f64>> {
    if c.is_empty() {
        return Ok(None);
    }
    let hi = match QUANTITIES[k] {
        "hm0" => MAX_HS_M,
        "tp" | "te" => MAX_TP_S,
        _ => f64::MAX,
    };
    match c.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= hi => Ok(Some(v)),
        _ => Err(Error::parse(
            path,
            line,
            name,
            format!("must be a finite positive number of at most {hi}, got `{c}`"),
        )),
    }
}
