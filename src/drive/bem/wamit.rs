//! WAMIT output text files (the format BEMIO, OpenFAST and Capytaine's exporter share):
//!
//! * `.1`: `PER I J A [B]` — added mass and damping; PER = 0 is omega = inf (A only),
//!   PER = -1 is omega = 0 (A only);
//! * `.3`: `PER BETA I |X| phase Re(X) Im(X)` — excitation per unit wave amplitude;
//! * `.hst`: `I J C` — hydrostatic stiffness.
//!
//! Nondimensionalised as WAMIT documents with the length ULEN = 1 m: A = rho A', B =
//! rho omega B', X = rho g X', C = rho g C' (the powers of ULEN are then 1 for every dof).
//! WAMIT's time convention is e^{+i w t}, the one wavepump uses. WAMIT files carry no
//! density, gravity, depth or mass: the study gives them. Dof indices: Surge 1 ... Yaw 6.

use super::BemData;
use crate::error::{Error, Result};
use realfft::num_complex::Complex;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

/// WAMIT's index of a rigid-body dof name.
fn wamit_index(dof: &str) -> Option<u32> {
    ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"]
        .iter()
        .position(|d| *d == dof)
        .map(|i| i as u32 + 1)
}

/// The numbers of each data line (blank and `#` lines skipped), with 1-based line numbers.
fn rows(path: &Path, min_cols: usize) -> Result<Vec<(usize, Vec<f64>)>> {
    let text = crate::input::read_text(path, crate::input::MAX_TABLE_BYTES)?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let mut v = Vec::new();
        for (c, tok) in t.split_whitespace().enumerate() {
            let x: f64 = tok.parse().map_err(|_| {
                Error::parse(
                    path,
                    i + 1,
                    (c + 1).to_string(),
                    format!("not a number: `{tok}`"),
                )
            })?;
            if !x.is_finite() {
                return Err(Error::parse(path, i + 1, (c + 1).to_string(), "not finite"));
            }
            v.push(x);
        }
        if v.len() < min_cols {
            return Err(Error::parse(
                path,
                i + 1,
                "*",
                format!(
                    "expected at least {min_cols} columns, got {} (truncated line?)",
                    v.len()
                ),
            ));
        }
        out.push((i + 1, v));
    }
    Ok(out)
}

fn sibling(one: &Path, ext: &str) -> PathBuf {
    one.with_extension(ext)
}

/// The files [`read`] reads for the `.1` file `one`: it, its `.3` and its `.hst`.
pub(crate) fn files(one: &Path) -> Vec<PathBuf> {
    vec![one.to_path_buf(), sibling(one, "3"), sibling(one, "hst")]
}

/// Read the `dof` diagonal of `<stem>.1`, `<stem>.3` and `<stem>.hst` (`one` is the `.1`).
pub fn read(one: &Path, dof: &str, density_kg_m3: f64, gravity_m_s2: f64) -> Result<BemData> {
    let Some(k) = wamit_index(dof) else {
        return Err(Error::invalid(
            one,
            "dof",
            format!("`{dof}` is not a WAMIT rigid-body dof (Surge, Sway, Heave, Roll, Pitch, Yaw)"),
        ));
    };
    let kf = f64::from(k);
    let (rho, g) = (density_kg_m3, gravity_m_s2);
    let mut data = BemData::empty(one, dof);
    let mut rad: Vec<(f64, f64, f64)> = Vec::new();
    for (line, v) in rows(one, 4)? {
        if v[1] != kf || v[2] != kf {
            continue;
        }
        let per = v[0];
        if per == 0.0 {
            data.added_mass_inf_kg = Some(rho * v[3]);
        } else if per > 0.0 {
            if v.len() < 5 {
                return Err(Error::parse(one, line, "5", "missing the damping column"));
            }
            let w = 2.0 * PI / per;
            rad.push((w, rho * v[3], rho * w * v[4]));
        }
    }
    if rad.is_empty() {
        return Err(Error::invalid(
            one,
            "dof",
            format!("no radiation rows for the dof `{dof}` (WAMIT index {k} {k})"),
        ));
    }
    rad.sort_by(|a, b| a.0.total_cmp(&b.0));
    let three = sibling(one, "3");
    let mut exc: Vec<(f64, Complex<f64>)> = Vec::new();
    for (_, v) in rows(&three, 7)? {
        if v[2] != kf || v[1].abs() > 1e-9 {
            continue;
        }
        exc.push((
            2.0 * PI / v[0],
            Complex::new(rho * g * v[5], rho * g * v[6]),
        ));
    }
    exc.sort_by(|a, b| a.0.total_cmp(&b.0));
    if exc.len() != rad.len() {
        return Err(Error::invalid(
            &three,
            "PER",
            format!(
                "{} excitation periods for the dof `{dof}` at heading 0, the .1 file has {} (truncated file?)",
                exc.len(),
                rad.len()
            ),
        ));
    }
    for ((w, a, b), (we, x)) in rad.iter().zip(&exc) {
        if (w - we).abs() > 1e-5 * w {
            return Err(Error::invalid(
                &three,
                "PER",
                format!("period {} s has no match in the .1 file", 2.0 * PI / we),
            ));
        }
        data.omega_rad_s.push(*w);
        data.added_mass_kg.push(*a);
        data.damping_n_s_m.push(*b);
        data.excitation.push(*x);
    }
    let hst = sibling(one, "hst");
    let c = rows(&hst, 3)?
        .into_iter()
        .find(|(_, v)| v[0] == kf && v[1] == kf)
        .map(|(_, v)| rho * g * v[2]);
    data.stiffness_n_m = c.ok_or_else(|| {
        Error::invalid(
            &hst,
            "C",
            format!("no stiffness row `{k} {k}` for the dof `{dof}`"),
        )
    })?;
    data.check()?;
    Ok(data)
}
