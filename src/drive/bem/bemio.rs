//! WEC-Sim's BEMIO `.h5` (what `writeBEMIOH5` writes from WAMIT, NEMOH, AQWA or Capytaine
//! runs), read with the pure-Rust `hdf5-reader` that `netcdf-reader` brings:
//!
//! * `/simulation_parameters/{w, rho, g, water_depth, wave_dir}` (`water_depth` may be the
//!   string `infinite`);
//! * `/bodyN/properties/{name, dof_start}` and `/bodyN/hydro_coeffs/{added_mass/{all,
//!   inf_freq}, radiation_damping/all, excitation/{re, im}, linear_restoring_stiffness}`, as
//!   stored (h5py's order): `all` is (the body's dofs, every body's dofs, frequencies),
//!   `excitation/*` (the body's dofs, headings, frequencies), `inf_freq` (the body's dofs,
//!   every body's dofs), the stiffness (6, 6) of the body;
//! * normalised as BEMIO documents: A / rho, B / (rho omega), X / (rho g), C / (rho g), with
//!   the file's rho and g; the excitation in WAMIT's e^{+i w t} convention (BEMIO conjugates
//!   Capytaine's). No mass: the study gives it (`drive.mass_kg`).
//!
//! Declared dataset sizes are checked against [`MAX_BEM_FREQUENCIES`] and [`MAX_BEM_VALUES`]
//! before anything is read.

use super::clean::{body_notice, select_body, Coupling};
use super::{BemData, BemOptions};
use crate::config::limits::{MAX_BEM_BODIES, MAX_BEM_FREQUENCIES, MAX_BEM_VALUES};
use crate::error::{Error, Result};
use hdf5_reader::Hdf5File;
use realfft::num_complex::Complex;
use std::path::Path;

/// BEMIO's dofs of a rigid body, in order.
const DOFS: [&str; 6] = ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"];

/// An HDF5 decoding error of `what` in `path`, its source kept.
fn decode(path: &Path, what: &str, source: hdf5_reader::error::Error) -> Error {
    Error::failed(
        path.display().to_string(),
        format!("reading `{what}`"),
        source,
    )
}

/// A dataset read whole as f64 (row-major), with its shape; the declared size bounded first.
struct Array {
    name: String,
    shape: Vec<usize>,
    data: Vec<f64>,
}

impl Array {
    fn read(h5: &Hdf5File, path: &Path, name: &str) -> Result<Array> {
        let ds = h5.dataset(name).map_err(|e| decode(path, name, e))?;
        let shape: Vec<u64> = ds.shape().to_vec();
        if let Some(d) = shape.iter().find(|&&d| d > MAX_BEM_FREQUENCIES as u64) {
            return Err(Error::invalid(
                path,
                name,
                format!("a dimension declares {d} entries, at most {MAX_BEM_FREQUENCIES} are read"),
            ));
        }
        let total = shape.iter().fold(1u64, |t, &d| t.saturating_mul(d));
        if total > MAX_BEM_VALUES as u64 {
            return Err(Error::invalid(
                path,
                name,
                format!("declares {total} values, at most {MAX_BEM_VALUES} are read"),
            ));
        }
        let arr = ds.read_array::<f64>().map_err(|e| decode(path, name, e))?;
        Ok(Array {
            name: name.to_string(),
            shape: shape.iter().map(|&d| d as usize).collect(),
            data: arr.iter().copied().collect(),
        })
    }

    /// The value at `index` (one entry per dimension), refused by name when out of shape.
    fn at(&self, path: &Path, index: &[usize]) -> Result<f64> {
        if index.len() != self.shape.len() || index.iter().zip(&self.shape).any(|(i, n)| i >= n) {
            return Err(Error::invalid(
                path,
                &self.name,
                format!(
                    "shape {:?}, entry {index:?} needed (a BEMIO file of another layout?)",
                    self.shape
                ),
            ));
        }
        let flat = index.iter().zip(&self.shape).fold(0, |f, (i, n)| f * n + i);
        Ok(self.data[flat])
    }

    fn scalar(&self, path: &Path) -> Result<f64> {
        match self.data.as_slice() {
            [x] => Ok(*x),
            _ => Err(Error::invalid(
                path,
                &self.name,
                format!("expected one value, got {}", self.data.len()),
            )),
        }
    }
}

/// The names of the `bodyN` groups 1, 2, ... (as far as they are consecutive) and their
/// `properties/name`.
fn bodies(h5: &Hdf5File, path: &Path) -> Result<Vec<String>> {
    let mut names = Vec::new();
    for n in 1..=MAX_BEM_BODIES + 1 {
        if h5.group(&format!("body{n}")).is_err() {
            break;
        }
        let label = h5
            .dataset(&format!("body{n}/properties/name"))
            .and_then(|d| d.read_string())
            .unwrap_or_else(|_| format!("body{n}"));
        names.push(label);
    }
    if names.is_empty() {
        return Err(Error::invalid(
            path,
            "body1",
            "no `/body1` group: not a BEMIO file",
        ));
    }
    Ok(names)
}

/// `/simulation_parameters/water_depth`: a number or `infinite`.
fn water_depth(h5: &Hdf5File, path: &Path) -> Result<f64> {
    let name = "simulation_parameters/water_depth";
    match Array::read(h5, path, name) {
        Ok(a) => a.scalar(path),
        Err(e) => match h5.dataset(name).and_then(|d| d.read_string()) {
            Ok(s) if s.trim().eq_ignore_ascii_case("infinite") => Ok(f64::INFINITY),
            _ => Err(e),
        },
    }
}

/// Read dof `opts.dof` of body `opts.body` of a BEMIO `.h5`.
pub fn read(path: &Path, opts: &BemOptions) -> Result<BemData> {
    crate::input::check_regular(path)?;
    let h5 = Hdf5File::open(path).map_err(|e| decode(path, "file", e))?;
    let Some(k) = DOFS.iter().position(|d| *d == opts.dof) else {
        return Err(Error::invalid(
            path,
            "dof",
            format!(
                "`{}` is not a BEMIO rigid-body dof (Surge, Sway, Heave, Roll, Pitch, Yaw)",
                opts.dof
            ),
        ));
    };
    let names = bodies(&h5, path)?;
    let body = select_body(path, opts.body, &names)?;
    let group = format!("body{}", body + 1);
    let start = match Array::read(&h5, path, &format!("{group}/properties/dof_start")) {
        Ok(a) => a.scalar(path)? as usize,
        Err(_) => 6 * body + 1,
    };
    let column = start - 1 + k;
    let sp = |n: &str| Array::read(&h5, path, &format!("simulation_parameters/{n}"));
    let omega = sp("w")?.data;
    let rho = sp("rho")?.scalar(path)?;
    let g = sp("g")?.scalar(path)?;
    if let Ok(dirs) = sp("wave_dir") {
        if dirs.data.first().is_none_or(|d| d.abs() > 1e-9) {
            return Err(Error::invalid(
                path,
                "simulation_parameters/wave_dir",
                format!("the first wave direction must be 0 (got {:?})", dirs.data),
            ));
        }
    }
    let hc = |n: &str| Array::read(&h5, path, &format!("{group}/hydro_coeffs/{n}"));
    let (a, b) = (hc("added_mass/all")?, hc("radiation_damping/all")?);
    let (re, im) = (hc("excitation/re")?, hc("excitation/im")?);
    let mut data = BemData::empty(path, &opts.dof);
    for (w, &om) in omega.iter().enumerate() {
        data.omega_rad_s.push(om);
        data.added_mass_kg.push(rho * a.at(path, &[k, column, w])?);
        data.damping_n_s_m
            .push(rho * om * b.at(path, &[k, column, w])?);
        let x = Complex::new(re.at(path, &[k, 0, w])?, im.at(path, &[k, 0, w])?);
        data.excitation.push(x * (rho * g));
    }
    if let Ok(ainf) = hc("added_mass/inf_freq") {
        data.added_mass_inf_kg = Some(rho * ainf.at(path, &[k, column])?);
    }
    data.stiffness_n_m = rho * g * hc("linear_restoring_stiffness")?.at(path, &[k, k])?;
    data.density_kg_m3 = Some(rho);
    data.gravity_m_s2 = Some(g);
    data.water_depth_m = Some(water_depth(&h5, path)?);
    let couplings = coupling(path, [&a, &b], k, column, &omega, rho, &names)?;
    if names.len() > 1 || !couplings.is_empty() {
        data.notices
            .push(body_notice(&names, body, &opts.dof, &couplings));
    }
    data.finish(opts.caps)?;
    Ok(data)
}

/// The radiation terms of row `k` of the body with every other column (the coupling a
/// one-dof drive drops), dimensional.
fn coupling(
    path: &Path,
    [a, b]: [&Array; 2],
    k: usize,
    column: usize,
    omega: &[f64],
    rho: f64,
    names: &[String],
) -> Result<Vec<Coupling>> {
    let columns = a.shape.get(1).copied().unwrap_or(0);
    let mut out = Vec::new();
    for c in (0..columns).filter(|&c| c != column) {
        let mut t = Coupling {
            other: format!(
                "{} {}",
                names.get(c / 6).map_or("body ?", String::as_str),
                DOFS[c % 6]
            ),
            max_added_mass_kg: 0.0,
            max_damping_n_s_m: 0.0,
        };
        for (w, om) in omega.iter().enumerate() {
            let (va, vb) = (a.at(path, &[k, c, w])?, b.at(path, &[k, c, w])?);
            if va.is_finite() && vb.is_finite() {
                t.max_added_mass_kg = t.max_added_mass_kg.max(rho * va.abs());
                t.max_damping_n_s_m = t.max_damping_n_s_m.max(rho * om * vb.abs());
            }
        }
        if t.max_added_mass_kg > 0.0 || t.max_damping_n_s_m > 0.0 {
            out.push(t);
        }
    }
    Ok(out)
}
