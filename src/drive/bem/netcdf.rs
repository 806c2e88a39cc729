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

use super::BemData;
use crate::error::{Error, Result};
use netcdf_reader::NcFile;
use realfft::num_complex::Complex;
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

impl Var {
    fn read(nc: &NcFile, path: &Path, name: &str) -> Result<Var> {
        let v = nc.variable(name).map_err(|e| decode(path, name, e))?;
        let dims: Vec<String> = v.dimensions().iter().map(|d| d.name.clone()).collect();
        let shape: Vec<usize> = v.dimensions().iter().map(|d| d.size as usize).collect();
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
    nc.read_variable_as_strings(name)
        .map_err(|e| decode(path, name, e))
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

/// Read the `dof` diagonal of a Capytaine NetCDF file.
pub fn read(path: &Path, dof: &str) -> Result<BemData> {
    crate::input::check_regular(path)?;
    let nc = NcFile::open(path).map_err(|e| decode(path, "file", e))?;
    let omega = Var::read(&nc, path, "omega")?;
    let rad = strings(&nc, path, "radiating_dof")?;
    let inf = strings(&nc, path, "influenced_dof")?;
    let (ir, ii) = (
        dof_index(&rad, dof, path, "radiating_dof")?,
        dof_index(&inf, dof, path, "influenced_dof")?,
    );
    let a = Var::read(&nc, path, "added_mass")?;
    let b = Var::read(&nc, path, "radiation_damping")?;
    let exc: Vec<Var> = if nc.variable("excitation_force").is_ok() {
        vec![Var::read(&nc, path, "excitation_force")?]
    } else {
        vec![
            Var::read(&nc, path, "Froude_Krylov_force")?,
            Var::read(&nc, path, "diffraction_force")?,
        ]
    };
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
    let sel = |w: usize| [("omega", w), ("radiating_dof", ir), ("influenced_dof", ii)];
    let mut data = BemData::empty(path, dof);
    for (w, &om) in omega.data.iter().enumerate() {
        let idx = sel(w);
        if om.is_infinite() {
            data.added_mass_inf_kg = Some(a.at(path, &idx)?);
            continue;
        }
        if om.is_nan() || om <= 0.0 {
            continue; // omega = 0: no wave, no damping.
        }
        data.omega_rad_s.push(om);
        data.added_mass_kg.push(a.at(path, &idx)?);
        data.damping_n_s_m.push(b.at(path, &idx)?);
        let mut x = Complex::new(0.0, 0.0);
        for v in &exc {
            let ei = [
                ("omega", w),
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
    data.check()?;
    Ok(data)
}
