//! Capytaine's NetCDF export (`cpt.export_dataset(path, ds, format="netcdf")`, NetCDF-4 /
//! HDF5), read with the pure-Rust `netcdf-reader` (no C library).
//!
//! Variables used: `omega` (may hold `inf`: the infinite-frequency added mass), `added_mass`
//! and `radiation_damping` (omega, influenced_dof, radiating_dof), `excitation_force` or
//! `Froude_Krylov_force` + `diffraction_force` (complex, omega, wave_direction,
//! influenced_dof; the complex axis `re`/`im`), `hydrostatic_stiffness`, `inertia_matrix`,
//! the dof names `radiating_dof` / `influenced_dof`, and the scalars `rho`, `g`,
//! `water_depth`. Capytaine's time convention is e^{-i w t}: its excitation is the conjugate
//! of the e^{+i w t} transfer wavepump (and WAMIT) use.
//!
//! * The main coordinate may be `omega`, `freq` [Hz] or `period` [s] (Capytaine names it
//!   after the one the run was set up with); omega is the `omega` variable over that
//!   dimension when the file has one, else 2 pi f or 2 pi / T (period 0: omega = inf).
//! * A multi-body file names its dofs `<body>__<dof>` (Capytaine's joined bodies): `body = N`
//!   picks the N-th body in the order of `radiating_dof`.
//! * Every declared dimension is checked against [`MAX_BEM_FREQUENCIES`] and every variable's
//!   size against [`MAX_BEM_VALUES`] before anything is read.

use super::clean::{body_notice, select_body, Coupling};
use super::{BemData, BemOptions};
use crate::config::limits::{MAX_BEM_FREQUENCIES, MAX_BEM_VALUES};
use crate::error::{Error, Result};
use netcdf_reader::{NcDimension, NcFile};
use realfft::num_complex::Complex;
use std::f64::consts::PI;
use std::path::Path;

/// A NetCDF/HDF5 decoding error of `what` (a variable, or `file`) in `path`, its source kept.
fn decode(path: &Path, what: &str, source: netcdf_reader::Error) -> Error {
    Error::failed(
        path.display().to_string(),
        format!("reading `{what}`"),
        source,
    )
}

/// A variable read whole, with its dimension names.
struct Var {
    name: String,
    dims: Vec<String>,
    shape: Vec<usize>,
    data: Vec<f64>,
}

/// The declared shape of `name`, each dimension at most [`MAX_BEM_FREQUENCIES`] long and the
/// whole at most [`MAX_BEM_VALUES`], checked before anything is allocated.
fn bounded_shape(path: &Path, name: &str, dims: &[NcDimension]) -> Result<Vec<usize>> {
    let mut total = 1u64;
    for d in dims {
        if d.size > MAX_BEM_FREQUENCIES as u64 {
            return Err(Error::invalid(
                path,
                name,
                format!(
                    "its dimension `{}` declares {} entries, at most {MAX_BEM_FREQUENCIES} are read (frequencies, dofs or directions of a BEM run)",
                    d.name, d.size
                ),
            ));
        }
        total = total.saturating_mul(d.size);
    }
    if total > MAX_BEM_VALUES as u64 {
        return Err(Error::invalid(
            path,
            name,
            format!("declares {total} values, at most {MAX_BEM_VALUES} are read"),
        ));
    }
    Ok(dims.iter().map(|d| d.size as usize).collect())
}

impl Var {
    fn read(nc: &NcFile, path: &Path, name: &str) -> Result<Var> {
        let v = nc.variable(name).map_err(|e| decode(path, name, e))?;
        let dims: Vec<String> = v.dimensions().iter().map(|d| d.name.clone()).collect();
        let shape = bounded_shape(path, name, v.dimensions())?;
        let arr = nc
            .read_variable_as_f64(name)
            .map_err(|e| decode(path, name, e))?;
        let data: Vec<f64> = arr.iter().copied().collect();
        if data.len() != shape.iter().product::<usize>() {
            return Err(Error::invalid(
                path,
                name,
                format!(
                    "holds {} values, its dimensions {dims:?} {shape:?} need {}",
                    data.len(),
                    shape.iter().product::<usize>()
                ),
            ));
        }
        Ok(Var {
            name: name.to_string(),
            dims,
            shape,
            data,
        })
    }

    /// The value at the named indices; every other dimension must have size 1.
    fn at(&self, path: &Path, index: &[(&str, usize)]) -> Result<f64> {
        let mut flat = 0;
        for (dim, &size) in self.dims.iter().zip(&self.shape) {
            let i = match index.iter().find(|(n, _)| n == dim) {
                Some(&(_, i)) => i,
                None if size == 1 => 0,
                None => {
                    return Err(Error::invalid(
                        path,
                        &self.name,
                        format!("unexpected dimension `{dim}` of size {size}"),
                    ))
                }
            };
            if i >= size {
                return Err(Error::invalid(
                    path,
                    &self.name,
                    format!(
                        "dimension `{dim}` has {size} entries, index {i} needed (truncated array)"
                    ),
                ));
            }
            flat = flat * size + i;
        }
        Ok(self.data[flat])
    }

    fn scalar(&self, path: &Path) -> Result<f64> {
        if self.data.len() != 1 {
            return Err(Error::invalid(
                path,
                &self.name,
                format!("expected one value, got {}", self.data.len()),
            ));
        }
        Ok(self.data[0])
    }
}

fn strings(nc: &NcFile, path: &Path, name: &str) -> Result<Vec<String>> {
    let v = nc.variable(name).map_err(|e| decode(path, name, e))?;
    bounded_shape(path, name, v.dimensions())?;
    nc.read_variable_as_strings(name)
        .map_err(|e| decode(path, name, e))
}

/// The frequency dimension of `added_mass` (`omega`, `freq` or `period`) and omega over it.
fn frequencies(nc: &NcFile, path: &Path, a: &Var) -> Result<(String, Vec<f64>)> {
    let freq: Vec<&String> = a
        .dims
        .iter()
        .filter(|d| *d != "radiating_dof" && *d != "influenced_dof")
        .collect();
    let dim = match freq.as_slice() {
        [d] if ["omega", "freq", "period"].contains(&d.as_str()) => d.to_string(),
        _ => {
            return Err(Error::invalid(
                path,
                "added_mass",
                format!(
                    "its dimensions {:?} should be one of omega, freq or period and the two dofs",
                    a.dims
                ),
            ))
        }
    };
    let has_omega = nc
        .variable("omega")
        .is_ok_and(|v| v.dimensions().len() == 1 && v.dimensions()[0].name == dim);
    let omega = if has_omega {
        Var::read(nc, path, "omega")?.data
    } else {
        let v = Var::read(nc, path, &dim)?.data;
        match dim.as_str() {
            "freq" => v.iter().map(|f| 2.0 * PI * f).collect(),
            _ => v
                .iter()
                .map(|&t| {
                    if t == 0.0 {
                        f64::INFINITY
                    } else {
                        2.0 * PI / t
                    }
                })
                .collect(),
        }
    };
    Ok((dim, omega))
}

/// The bodies of a file whose dofs are `<body>__<dof>` (one unnamed body otherwise), and the
/// name of `dof` in the chosen one.
fn body_dof(
    path: &Path,
    rad: &[String],
    opts: &BemOptions,
) -> Result<(Vec<String>, usize, String)> {
    let mut names: Vec<String> = Vec::new();
    for r in rad {
        if let Some((b, _)) = r.split_once("__") {
            if !names.iter().any(|n| n == b) {
                names.push(b.to_string());
            }
        }
    }
    if names.is_empty() {
        let body = select_body(path, opts.body, &["the file's body".to_string()])?;
        return Ok((vec!["the file's body".to_string()], body, opts.dof.clone()));
    }
    let body = select_body(path, opts.body, &names)?;
    let dof = format!("{}__{}", names[body], opts.dof);
    Ok((names, body, dof))
}

fn dof_index(names: &[String], dof: &str, path: &Path, var: &str) -> Result<usize> {
    names.iter().position(|n| n == dof).ok_or_else(|| {
        Error::invalid(
            path,
            var,
            format!("the dof `{dof}` is not in the file (it has {names:?})"),
        )
    })
}

/// Read the `opts.dof` diagonal (of body `opts.body`) of a Capytaine NetCDF file.
pub fn read(path: &Path, opts: &BemOptions) -> Result<BemData> {
    crate::input::check_regular(path)?;
    let nc = NcFile::open(path).map_err(|e| decode(path, "file", e))?;
    let rad = strings(&nc, path, "radiating_dof")?;
    let inf = strings(&nc, path, "influenced_dof")?;
    let (bodies, body, dof) = body_dof(path, &rad, opts)?;
    let (ir, ii) = (
        dof_index(&rad, &dof, path, "radiating_dof")?,
        dof_index(&inf, &dof, path, "influenced_dof")?,
    );
    let a = Var::read(&nc, path, "added_mass")?;
    let b = Var::read(&nc, path, "radiation_damping")?;
    let (fdim, omega) = frequencies(&nc, path, &a)?;
    let fdim = fdim.as_str();
    let exc = excitation_vars(&nc, path)?;
    let (re, im) = match strings(&nc, path, "complex") {
        Ok(c) => (
            dof_index(&c, "re", path, "complex")?,
            dof_index(&c, "im", path, "complex")?,
        ),
        Err(_) => (0, 1),
    };
    let beta = 0usize;
    if let Ok(dirs) = Var::read(&nc, path, "wave_direction") {
        if dirs.data.first().is_none_or(|d| d.abs() > 1e-9) {
            return Err(Error::invalid(
                path,
                "wave_direction",
                format!("the first wave direction must be 0 (got {:?})", dirs.data),
            ));
        }
    }
    let sel = |w: usize| [(fdim, w), ("radiating_dof", ir), ("influenced_dof", ii)];
    let mut data = BemData::empty(path, &opts.dof);
    for (w, &om) in omega.iter().enumerate() {
        let idx = sel(w);
        if om.is_infinite() {
            data.added_mass_inf_kg = Some(a.at(path, &idx)?);
            continue;
        }
        if om == 0.0 {
            continue; // omega = 0: no wave, no damping.
        }
        data.omega_rad_s.push(om);
        data.added_mass_kg.push(a.at(path, &idx)?);
        data.damping_n_s_m.push(b.at(path, &idx)?);
        let mut x = Complex::new(0.0, 0.0);
        for v in &exc {
            let ei = [
                (fdim, w),
                ("influenced_dof", ii),
                ("wave_direction", beta),
                ("complex", re),
            ];
            let r = v.at(path, &ei)?;
            let mut ej = ei;
            ej[3] = ("complex", im);
            // e^{-i w t} -> e^{+i w t}: the conjugate.
            x += Complex::new(r, -v.at(path, &ej)?);
        }
        data.excitation.push(x);
    }
    let two = [("radiating_dof", ir), ("influenced_dof", ii)];
    data.stiffness_n_m = Var::read(&nc, path, "hydrostatic_stiffness")?.at(path, &two)?;
    data.mass_kg = match nc.variable("inertia_matrix") {
        Ok(_) => Some(Var::read(&nc, path, "inertia_matrix")?.at(path, &two)?),
        Err(_) => None,
    };
    data.density_kg_m3 = Some(Var::read(&nc, path, "rho")?.scalar(path)?);
    data.gravity_m_s2 = Some(Var::read(&nc, path, "g")?.scalar(path)?);
    data.water_depth_m = Some(Var::read(&nc, path, "water_depth")?.scalar(path)?);
    let couplings = coupling(path, [&a, &b], &rad, &inf, (ir, ii), fdim, &omega)?;
    if bodies.len() > 1 || !couplings.is_empty() {
        data.notices
            .push(body_notice(&bodies, body, &dof, &couplings));
    }
    data.finish(opts.caps)?;
    Ok(data)
}

/// `excitation_force`, or its two parts.
fn excitation_vars(nc: &NcFile, path: &Path) -> Result<Vec<Var>> {
    Ok(if nc.variable("excitation_force").is_ok() {
        vec![Var::read(nc, path, "excitation_force")?]
    } else {
        vec![
            Var::read(nc, path, "Froude_Krylov_force")?,
            Var::read(nc, path, "diffraction_force")?,
        ]
    })
}

/// The radiation terms between the drive's dof (`ir`, `ii`) and every other dof of the file,
/// over the finite frequencies: the coupling a one-dof drive drops.
fn coupling(
    path: &Path,
    [a, b]: [&Var; 2],
    rad: &[String],
    inf: &[String],
    (ir, ii): (usize, usize),
    fdim: &str,
    omega: &[f64],
) -> Result<Vec<Coupling>> {
    let mut out = Vec::new();
    for (o, name) in rad.iter().enumerate() {
        if o == ir {
            continue;
        }
        let Some(oi) = inf.iter().position(|n| n == name) else {
            continue;
        };
        let mut t = Coupling {
            other: name.clone(),
            max_added_mass_kg: 0.0,
            max_damping_n_s_m: 0.0,
        };
        for (w, om) in omega.iter().enumerate() {
            if !(om.is_finite() && *om > 0.0) {
                continue;
            }
            for (r, i) in [(o, ii), (ir, oi)] {
                let idx = [(fdim, w), ("radiating_dof", r), ("influenced_dof", i)];
                let (va, vb) = (a.at(path, &idx)?, b.at(path, &idx)?);
                if va.is_finite() && vb.is_finite() {
                    t.max_added_mass_kg = t.max_added_mass_kg.max(va.abs());
                    t.max_damping_n_s_m = t.max_damping_n_s_m.max(vb.abs());
                }
            }
        }
        out.push(t);
    }
    Ok(out)
}
