//! NetCDF wave-record readers of `[[records]]` (read with the pure-Rust `netcdf-reader`):
//!
//! * `kind = "ww3"`: WAVEWATCH III spectral output, `efth(time, station, frequency,
//!   direction)` (units `m2 s rad-1`, or per degree when the units say so); `station = N`
//!   (0-based) or the name in `station_name`; time CF (`days since 1990-01-01`).
//! * `kind = "era5"`: ERA5 / ECMWF 2-D spectra, `d2fd(time|valid_time, direction|
//!   directionNumber, frequency|frequencyNumber, latitude, longitude)` in any order, stored as
//!   log10 of m2 s radian-1 with NaN for zero; frequencies and directions given as indices
//!   1..N get ECMWF's grid f_i = 0.03453 x 1.1^(i-1) Hz, 360/N degrees per bin; `latitude`
//!   and `longitude` select the nearest grid point (longitudes compared modulo 360).
//! * `kind = "ndbc_nc"`: NDBC's NetCDF archive, `spectral_wave_density(time, frequency,
//!   latitude, longitude)` in m2/Hz, one position.
//! * `kind = "cdip"`: CDIP NetCDF, `waveEnergyDensity(waveTime, waveFrequency)` in m2/Hz with
//!   its `waveBandwidth` as bin widths; a record whose `waveFlagPrimary` is not 1 (good) is
//!   skipped and listed.
//!
//! The heaving float is omnidirectional: a 2-D spectrum E(f, theta) becomes
//! S(f) = sum_j E(f, theta_j) dtheta, dtheta = 360 / N degrees (in the file's angle unit), on
//! a direction grid that must be regular. Values equal to the variable's `_FillValue` or
//! `missing_value`, or NaN (but in ERA5, where NaN is 0), make the record missing: skipped
//! and listed, as NDBC's 999. Bin widths follow MHKiT (as for NDBC text) except CDIP's.
//! Declared sizes are checked against [`MAX_RECORD_TIMES`], [`MAX_SPECTRAL_BINS`],
//! [`MAX_STATIONS`] and [`MAX_RECORD_VALUES`] before anything is read.

use std::path::Path;

use netcdf_reader::{NcFile, NcSliceInfo, NcSliceInfoElem, NcVariable};

use crate::error::{Error, Result};
use crate::sea::record_rows::{FileRecord, FileSpectra};
use crate::sea::record_table::{station_index, RecordKind, RecordsToml};
use crate::sea::spectrum::{mhkit_bin_widths, Spectrum};
use crate::sea::utc::CfTime;

/// Largest number of times in one record file (a century of hourly records).
pub const MAX_RECORD_TIMES: u64 = 1_000_000;
/// Largest number of frequencies or directions of a record file's spectra.
pub const MAX_SPECTRAL_BINS: u64 = 1_000;
/// Largest number of stations (or grid points) of one record file.
pub const MAX_STATIONS: u64 = 1_000_000;
/// Largest number of values read from one record file: times x frequencies x directions of
/// the station used (8e8 bytes as f64).
pub const MAX_RECORD_VALUES: u64 = 100_000_000;

/// A NetCDF decoding error of `what` in `path`, its source kept.
fn decode(path: &Path, what: &str, source: netcdf_reader::Error) -> Error {
    Error::failed(
        path.display().to_string(),
        format!("reading `{what}`"),
        source,
    )
}

/// An open record file and its path (for messages).
struct Nc<'a> {
    nc: NcFile,
    path: &'a Path,
}

impl<'a> Nc<'a> {
    fn open(path: &'a Path) -> Result<Nc<'a>> {
        crate::input::check_regular(path)?;
        let nc = NcFile::open(path).map_err(|e| decode(path, "file", e))?;
        Ok(Nc { nc, path })
    }

    fn from_bytes(bytes: &[u8], path: &'a Path) -> Result<Nc<'a>> {
        let nc = NcFile::from_bytes(bytes).map_err(|e| decode(path, "file", e))?;
        Ok(Nc { nc, path })
    }

    fn var(&self, name: &str) -> Result<&NcVariable> {
        self.nc
            .variable(name)
            .map_err(|e| decode(self.path, name, e))
    }

    fn has(&self, name: &str) -> bool {
        self.nc.variable(name).is_ok()
    }

    fn attr_str(&self, var: &str, attr: &str) -> Option<String> {
        self.nc
            .variable(var)
            .ok()?
            .attribute(attr)?
            .value
            .as_string()
    }

    /// A 1-D variable of at most `max` values, read whole.
    fn vector(&self, name: &str, max: u64) -> Result<Vec<f64>> {
        let v = self.var(name)?;
        let n: u64 = v.shape().iter().product();
        if v.shape().len() != 1 || n > max {
            return Err(Error::invalid(
                self.path,
                name,
                format!(
                    "expected one dimension of at most {max} values, the file declares {:?}",
                    v.shape()
                ),
            ));
        }
        let a = self
            .nc
            .read_variable_as_f64(name)
            .map_err(|e| decode(self.path, name, e))?;
        Ok(a.iter().copied().collect())
    }

    /// The record times of the CF time variable `name` [s since 1970].
    fn times(&self, name: &str) -> Result<Vec<i64>> {
        let units = self.attr_str(name, "units").ok_or_else(|| {
            Error::invalid(
                self.path,
                name,
                "no `units` attribute (CF `<unit> since <epoch>`)",
            )
        })?;
        let cf = CfTime::parse(&units, self.attr_str(name, "calendar").as_deref())
            .map_err(|e| Error::invalid(self.path, name, e.to_string()).because(e))?;
        let v = self.vector(name, MAX_RECORD_TIMES)?;
        v.iter()
            .enumerate()
            .map(|(i, &x)| {
                cf.seconds(x).map_err(|e| {
                    Error::invalid(self.path, format!("{name}[{i}]"), e.to_string()).because(e)
                })
            })
            .collect()
    }

    /// The missing-value codes of variable `name` (`_FillValue`, `missing_value`).
    fn fill_values(&self, name: &str) -> Result<Vec<f64>> {
        let v = self.var(name)?;
        Ok(["_FillValue", "missing_value"]
            .iter()
            .filter_map(|a| v.attribute(a))
            .filter_map(|a| a.value.as_f64_vec())
            .flatten()
            .collect())
    }
}

/// The dimensions of a spectral variable by role, each as (position, size).
struct Dims {
    names: Vec<String>,
    shape: Vec<u64>,
}

impl Dims {
    fn of(nc: &Nc, var: &str) -> Result<Dims> {
        let v = nc.var(var)?;
        Ok(Dims {
            names: v.dimensions().iter().map(|d| d.name.clone()).collect(),
            shape: v.dimensions().iter().map(|d| d.size).collect(),
        })
    }

    /// Position and size of the first dimension called one of `names`.
    fn find(&self, nc: &Nc, var: &str, names: &[&str]) -> Result<(usize, u64)> {
        self.names
            .iter()
            .position(|n| names.contains(&n.as_str()))
            .map(|i| (i, self.shape[i]))
            .ok_or_else(|| {
                Error::invalid(
                    nc.path,
                    var,
                    format!(
                        "has dimensions {:?}, none of them {}",
                        self.names,
                        names.join(" or ")
                    ),
                )
            })
    }
}

/// What a spectral variable holds and how to read it.
struct Layout {
    var: &'static str,
    time: usize,
    freq: usize,
    /// Direction axis (2-D spectra only).
    dir: Option<usize>,
    /// Fixed indices of the other axes (station, latitude, longitude).
    fixed: Vec<(usize, u64)>,
}

/// Read the spectral variable's values for the fixed indices, after checking the sizes.
fn read_block(nc: &Nc, l: &Layout, d: &Dims) -> Result<Vec<f64>> {
    let nt = d.shape[l.time];
    let nf = d.shape[l.freq];
    let nd = l.dir.map_or(1, |i| d.shape[i]);
    let limit = |what: &str, n: u64, max: u64| {
        if n == 0 || n > max {
            return Err(Error::invalid(
                nc.path,
                l.var,
                format!("declares {n} {what}; 1 to {max} are read"),
            ));
        }
        Ok(())
    };
    limit("times", nt, MAX_RECORD_TIMES)?;
    limit("frequencies", nf, MAX_SPECTRAL_BINS)?;
    limit("directions", nd, MAX_SPECTRAL_BINS)?;
    let values = nt * nf * nd;
    if values > MAX_RECORD_VALUES {
        return Err(Error::invalid(
            nc.path,
            l.var,
            format!(
                "{nt} times x {nf} frequencies x {nd} directions = {values} values, above the \
                 limit of {MAX_RECORD_VALUES} per record file (split the file by time)"
            ),
        ));
    }
    let mut sel = NcSliceInfo::all(d.shape.len());
    for &(axis, i) in &l.fixed {
        sel.selections[axis] = NcSliceInfoElem::Slice {
            start: i,
            end: i + 1,
            step: 1,
        };
    }
    let a = nc
        .nc
        .read_variable_slice_as_f64(l.var, &sel)
        .map_err(|e| decode(nc.path, l.var, e))?;
    // Reorder to [time][freq][dir] whatever the file's order.
    let a = {
        let mut order = vec![l.time, l.freq];
        order.extend(l.dir);
        order.extend(l.fixed.iter().map(|f| f.0));
        a.permuted_axes(order)
    };
    let out: Vec<f64> = a.iter().copied().collect();
    if out.len() as u64 != values {
        return Err(Error::invalid(
            nc.path,
            l.var,
            format!("holds {} values, its dimensions need {values}", out.len()),
        ));
    }
    Ok(out)
}

/// Direction bin width of `dirs` (degrees): 360 / N, the grid regular around the circle.
fn direction_width_deg(nc: &Nc, var: &str, dirs: &[f64]) -> Result<f64> {
    let n = dirs.len();
    let dd = 360.0 / n as f64;
    let mut sorted: Vec<f64> = dirs.iter().map(|d| d.rem_euclid(360.0)).collect();
    sorted.sort_by(f64::total_cmp);
    let regular = sorted
        .windows(2)
        .all(|w| ((w[1] - w[0]) - dd).abs() < 1e-3 * dd);
    if !dirs.iter().all(|d| d.is_finite()) || !regular {
        return Err(Error::invalid(
            nc.path,
            var,
            format!("the {n} directions are not a regular grid of {dd} degrees around the circle"),
        ));
    }
    Ok(dd)
}

/// The density of one record: `block[t]` integrated over direction (`dtheta` in the
/// file's angle unit), or the number of missing values.
fn integrate(
    row: &[f64],
    nf: usize,
    nd: usize,
    dtheta: f64,
    missing: &dyn Fn(f64) -> Option<f64>,
) -> std::result::Result<Vec<f64>, usize> {
    let mut out = vec![0.0; nf];
    let mut bad = 0;
    for (i, v) in row.iter().enumerate() {
        match missing(*v) {
            Some(x) => out[i / nd] += x * dtheta,
            None => bad += 1,
        }
    }
    if bad > 0 {
        Err(bad)
    } else {
        Ok(out)
    }
}

/// Every record of a block `[time][freq][dir]`.
struct Block<'b> {
    times: &'b [i64],
    freq_hz: &'b [f64],
    widths: Vec<f64>,
    nd: usize,
    dtheta: f64,
}

impl Block<'_> {
    fn spectra(
        &self,
        nc: &Nc,
        data: &[f64],
        missing: &dyn Fn(f64) -> Option<f64>,
        out: &mut FileSpectra,
    ) -> Result<()> {
        let nf = self.freq_hz.len();
        for (t, row) in data.chunks(nf * self.nd).enumerate() {
            let index = t + 1;
            match integrate(row, nf, self.nd, self.dtheta, missing) {
                Err(n) => out.skip(
                    self.times[t],
                    index,
                    format!(
                        "missing value (fill value or NaN) in {n} of {} bins",
                        row.len()
                    ),
                ),
                Ok(dens) => {
                    if let Some(j) = dens.iter().position(|d| *d < 0.0) {
                        return Err(Error::parse(
                            nc.path,
                            index,
                            format!("frequency {}", j + 1),
                            format!("negative density {} in record {index}", dens[j]),
                        ));
                    }
                    let s =
                        Spectrum::measured(self.freq_hz.to_vec(), dens, Some(self.widths.clone()))
                            .map_err(|e| {
                                Error::parse(nc.path, index, "record", e.to_string()).because(e)
                            })?;
                    out.records.push(FileRecord {
                        time_s: self.times[t],
                        index,
                        spectrum: s,
                    });
                }
            }
        }
        Ok(())
    }
}

/// A value that is one of `fills` or NaN is missing (`None`).
fn masked(fills: Vec<f64>) -> impl Fn(f64) -> Option<f64> {
    move |v: f64| (!v.is_nan() && !fills.contains(&v)).then_some(v)
}

/// Read the records of a NetCDF record file of kind `t.kind`.
pub(crate) fn read(path: &Path, t: &RecordsToml) -> Result<FileSpectra> {
    records_of(&Nc::open(path)?, t)
}

/// The records of the NetCDF file `bytes` (named `path` in messages) of kind `t.kind`, as
/// [`read`] gives them for a file (the fuzz targets' entry point).
pub fn parse_netcdf_records(bytes: &[u8], path: &Path, t: &RecordsToml) -> Result<FileSpectra> {
    records_of(&Nc::from_bytes(bytes, path)?, t)
}

fn records_of(nc: &Nc, t: &RecordsToml) -> Result<FileSpectra> {
    match t.kind {
        RecordKind::Ww3 => ww3(nc, t),
        RecordKind::Era5 => era5(nc, t),
        RecordKind::NdbcNc => ndbc_nc(nc),
        RecordKind::Cdip => cdip(nc),
        other => Err(Error::invalid(
            nc.path,
            "kind",
            format!("`{}` is not a NetCDF record kind", other.name()),
        )),
    }
}

fn ww3(nc: &Nc, t: &RecordsToml) -> Result<FileSpectra> {
    let var = "efth";
    let d = Dims::of(nc, var)?;
    let (ti, _) = d.find(nc, var, &["time"])?;
    let (si, ns) = d.find(nc, var, &["station"])?;
    let (fi, _) = d.find(nc, var, &["frequency"])?;
    let (di, _) = d.find(nc, var, &["direction"])?;
    if ns == 0 || ns > MAX_STATIONS {
        return Err(Error::invalid(
            nc.path,
            var,
            format!("declares {ns} stations; 1 to {MAX_STATIONS} are read"),
        ));
    }
    let names: Vec<String> = if nc.has("station_name") {
        nc.nc
            .read_variable_as_strings("station_name")
            .map_err(|e| decode(nc.path, "station_name", e))?
            .into_iter()
            .map(|s| {
                s.trim_matches(|c: char| c == '\0' || c.is_whitespace())
                    .to_string()
            })
            .collect()
    } else {
        Vec::new()
    };
    let st = station_index(nc.path, &names, ns as usize, t.station.as_ref(), "stations")? as u64;
    let layout = Layout {
        var,
        time: ti,
        freq: fi,
        dir: Some(di),
        fixed: vec![(si, st)],
    };
    let times = nc.times("time")?;
    let freq = nc.vector("frequency", MAX_SPECTRAL_BINS)?;
    let dirs = nc.vector("direction", MAX_SPECTRAL_BINS)?;
    let data = read_block(nc, &layout, &d)?;
    let dd_deg = direction_width_deg(nc, "direction", &dirs)?;
    let per_degree = nc.attr_str(var, "units").is_some_and(|u| u.contains("deg"));
    let dtheta = if per_degree {
        dd_deg
    } else {
        dd_deg.to_radians()
    };
    let name = names.get(st as usize).cloned().unwrap_or_default();
    let mut out = FileSpectra::new(format!("station {st} `{name}`"));
    let block = Block {
        times: &times,
        freq_hz: &freq,
        widths: mhkit_bin_widths(&freq),
        nd: dirs.len(),
        dtheta,
    };
    block.spectra(nc, &data, &masked(nc.fill_values(var)?), &mut out)?;
    Ok(out)
}

/// ECMWF's documented 2-D spectrum grid: f_i = 0.03453 x 1.1^(i-1) Hz.
fn ecmwf_frequency_hz(i: f64) -> f64 {
    0.034_53 * 1.1f64.powf(i - 1.0)
}

/// Coordinates that are the indices 1..N (ERA5 sample files) rather than values.
fn are_indices(v: &[f64]) -> bool {
    v.iter().enumerate().all(|(i, &x)| x == (i + 1) as f64)
}

/// Index of the value of `grid` nearest `want` (`modulo` 360 for longitudes).
fn nearest(grid: &[f64], want: f64, modulo: Option<f64>) -> usize {
    let dist = |g: f64| match modulo {
        Some(m) => {
            let d = (g - want).rem_euclid(m);
            d.min(m - d)
        }
        None => (g - want).abs(),
    };
    let mut best = 0;
    for (i, &g) in grid.iter().enumerate() {
        if dist(g) < dist(grid[best]) {
            best = i;
        }
    }
    best
}

/// The ERA5 grid point used: nearest the table's latitude and longitude (longitudes
/// modulo 360), or the file's only point.
struct GridPoint {
    lat_axis: usize,
    lon_axis: usize,
    lat_index: usize,
    lon_index: usize,
    lat: f64,
    lon: f64,
    want: (f64, f64),
}

impl GridPoint {
    fn of(nc: &Nc, var: &str, d: &Dims, t: &RecordsToml) -> Result<GridPoint> {
        let (lai, nla) = d.find(nc, var, &["latitude"])?;
        let (loi, nlo) = d.find(nc, var, &["longitude"])?;
        if nla * nlo > MAX_STATIONS {
            return Err(Error::invalid(
                nc.path,
                var,
                format!("declares {nla} x {nlo} grid points; at most {MAX_STATIONS} are read"),
            ));
        }
        let lat = nc.vector(&d.names[lai], MAX_STATIONS)?;
        let lon = nc.vector(&d.names[loi], MAX_STATIONS)?;
        let want = match (t.latitude, t.longitude) {
            (Some(a), Some(b)) => (a, b),
            _ if lat.len() == 1 && lon.len() == 1 => (lat[0], lon[0]),
            _ => {
                return Err(Error::invalid(
                    nc.path,
                    "latitude",
                    format!(
                        "the file holds {} x {} grid points: give `latitude` and `longitude`",
                        lat.len(),
                        lon.len()
                    ),
                ))
            }
        };
        let (ia, io) = (
            nearest(&lat, want.0, None),
            nearest(&lon, want.1, Some(360.0)),
        );
        Ok(GridPoint {
            lat_axis: lai,
            lon_axis: loi,
            lat_index: ia,
            lon_index: io,
            lat: lat[ia],
            lon: lon[io],
            want,
        })
    }
}

fn era5(nc: &Nc, t: &RecordsToml) -> Result<FileSpectra> {
    let var = "d2fd";
    let d = Dims::of(nc, var)?;
    let (ti, _) = d.find(nc, var, &["time", "valid_time"])?;
    let (fi, _) = d.find(nc, var, &["frequency", "frequencyNumber"])?;
    let (di, _) = d.find(nc, var, &["direction", "directionNumber"])?;
    let p = GridPoint::of(nc, var, &d, t)?;
    let layout = Layout {
        var,
        time: ti,
        freq: fi,
        dir: Some(di),
        fixed: vec![
            (p.lat_axis, p.lat_index as u64),
            (p.lon_axis, p.lon_index as u64),
        ],
    };
    let times = nc.times(&d.names[ti])?;
    let mut freq = nc.vector(&d.names[fi], MAX_SPECTRAL_BINS)?;
    if are_indices(&freq) {
        freq = freq.iter().map(|&i| ecmwf_frequency_hz(i)).collect();
    }
    let dirs = nc.vector(&d.names[di], MAX_SPECTRAL_BINS)?;
    let dd_deg = if are_indices(&dirs) {
        360.0 / dirs.len() as f64
    } else {
        direction_width_deg(nc, &d.names[di], &dirs)?
    };
    let data = read_block(nc, &layout, &d)?;
    let fills = nc.fill_values(var)?;
    // log10 of the density per radian; NaN is a zero density, the fill value is missing.
    let decode = move |v: f64| {
        if v.is_nan() {
            Some(0.0)
        } else if fills.contains(&v) {
            None
        } else {
            Some(10f64.powf(v))
        }
    };
    let mut out = FileSpectra::new(format!(
        "grid point latitude {} longitude {} (nearest to {}, {})",
        p.lat, p.lon, p.want.0, p.want.1
    ));
    let block = Block {
        times: &times,
        freq_hz: &freq,
        widths: mhkit_bin_widths(&freq),
        nd: dirs.len(),
        dtheta: dd_deg.to_radians(),
    };
    block.spectra(nc, &data, &decode, &mut out)?;
    Ok(out)
}

fn ndbc_nc(nc: &Nc) -> Result<FileSpectra> {
    let var = "spectral_wave_density";
    let d = Dims::of(nc, var)?;
    let (ti, _) = d.find(nc, var, &["time"])?;
    let (fi, _) = d.find(nc, var, &["frequency"])?;
    let mut fixed = Vec::new();
    for (i, n) in d.shape.iter().enumerate() {
        if i != ti && i != fi {
            if *n != 1 {
                return Err(Error::invalid(
                    nc.path,
                    var,
                    format!(
                        "dimension `{}` has {n} entries; one position per file is read",
                        d.names[i]
                    ),
                ));
            }
            fixed.push((i, 0));
        }
    }
    let layout = Layout {
        var,
        time: ti,
        freq: fi,
        dir: None,
        fixed,
    };
    let times = nc.times("time")?;
    let freq = nc.vector("frequency", MAX_SPECTRAL_BINS)?;
    let data = read_block(nc, &layout, &d)?;
    let mut out = FileSpectra::new(String::new());
    let block = Block {
        times: &times,
        freq_hz: &freq,
        widths: mhkit_bin_widths(&freq),
        nd: 1,
        dtheta: 1.0,
    };
    block.spectra(nc, &data, &masked(nc.fill_values(var)?), &mut out)?;
    Ok(out)
}

fn cdip(nc: &Nc) -> Result<FileSpectra> {
    let var = "waveEnergyDensity";
    let d = Dims::of(nc, var)?;
    let (ti, _) = d.find(nc, var, &["waveTime"])?;
    let (fi, _) = d.find(nc, var, &["waveFrequency"])?;
    if d.shape.len() != 2 {
        return Err(Error::invalid(
            nc.path,
            var,
            format!("expected (waveTime, waveFrequency), found {:?}", d.names),
        ));
    }
    let layout = Layout {
        var,
        time: ti,
        freq: fi,
        dir: None,
        fixed: vec![],
    };
    let times = nc.times("waveTime")?;
    let freq = nc.vector("waveFrequency", MAX_SPECTRAL_BINS)?;
    let widths = if nc.has("waveBandwidth") {
        nc.vector("waveBandwidth", MAX_SPECTRAL_BINS)?
    } else {
        mhkit_bin_widths(&freq)
    };
    let data = read_block(nc, &layout, &d)?;
    let mut all = FileSpectra::new(String::new());
    let block = Block {
        times: &times,
        freq_hz: &freq,
        widths,
        nd: 1,
        dtheta: 1.0,
    };
    block.spectra(nc, &data, &masked(nc.fill_values(var)?), &mut all)?;
    if !nc.has("waveFlagPrimary") {
        return Ok(all);
    }
    let flags = nc.vector("waveFlagPrimary", MAX_RECORD_TIMES)?;
    let records = std::mem::take(&mut all.records);
    let mut out = all;
    for r in records {
        match flags.get(r.index - 1) {
            Some(&1.0) => out.records.push(r),
            f => out.skip(
                r.time_s,
                r.index,
                format!(
                    "waveFlagPrimary {} (1 = good)",
                    f.copied().unwrap_or(f64::NAN)
                ),
            ),
        }
    }
    Ok(out)
}
