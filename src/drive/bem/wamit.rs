//! WAMIT output text files (the format BEMIO, OpenFAST and Capytaine's exporter share):
//!
//! * `.1`: `PER I J A [B]` — added mass and damping; `.3`: `PER BETA I |X| phase Re(X) Im(X)` —
//!   excitation per unit wave amplitude; `.hst`: `I J C` — hydrostatic stiffness;
//! * any leading lines that do not start with a number (WAMIT's own `WAMIT Numeric Output --
//!   ...` line, NUMHDR = 1, or column titles) are skipped and named in the notices;
//! * the first column holds periods (IPEROUT = 1, the default) or radian frequencies
//!   (IPEROUT = 2, `wamit_period_output = false`); its limit codes are 0 (zero period: omega =
//!   inf, A only; or zero frequency) and -1 (infinite period: omega = 0; or infinite
//!   frequency); rows at omega = 0 carry no wave and are skipped;
//! * nondimensionalised as WAMIT documents with the length ULEN (`length_scale_m`): A = rho
//!   L^k A', B = rho omega L^k B' with k = 3, 4 or 5 as 0, 1 or 2 of the two dofs are
//!   rotations; X = rho g L^m X' with m = 2 (force) or 3 (moment); C = rho g L^m C' with m = 2,
//!   3 or 4 likewise;
//! * ULEN and IPEROUT are read from `<stem>.out` beside the `.1` when it is there (`Length
//!   scale:`, the `Input/output periods` or `frequencies` line), with `Gravity:` and `Water
//!   depth:` (a study checks them against its own); a study key that contradicts the `.out`
//!   file is refused;
//! * multi-body files number the dofs 1..6N (body 2 = 7..12): `body = N` picks one, the
//!   notices name the coupling terms dropped.
//!
//! WAMIT's time convention is e^{+i w t}, the one wavepump uses. WAMIT files carry no density
//! or mass: the study gives them.

use super::clean::{body_notice, select_body, Coupling};
use super::{BemData, BemOptions};
use crate::config::limits::{MAX_BEM_DOFS, MAX_BEM_FREQUENCIES, MAX_BEM_TEXT_BYTES};
use crate::error::{Error, Result};
use realfft::num_complex::Complex;
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

/// Largest ULEN [m] (`length_scale_m` and the `.out` file's `Length scale:`).
pub(crate) const MAX_LENGTH_SCALE_M: f64 = 1000.0;

/// WAMIT's rigid-body dofs in index order (1 = Surge).
const DOFS: [&str; 6] = ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"];

/// WAMIT's index of a rigid-body dof name within a body (1..6).
fn wamit_index(dof: &str) -> Option<u32> {
    DOFS.iter().position(|d| *d == dof).map(|i| i as u32 + 1)
}

/// The name of the global dof index `i` (1-based): `body 2 Heave`.
fn dof_name(i: u32) -> String {
    format!("body {} {}", (i - 1) / 6 + 1, DOFS[((i - 1) % 6) as usize])
}

/// 1 when the global dof `i` is a rotation (Roll, Pitch, Yaw), else 0.
fn rot(i: u32) -> i32 {
    i32::from((i - 1) % 6 >= 3)
}

/// A text file read whole, its size bounded first (a regular file only).
fn read_bounded(path: &Path) -> Result<String> {
    crate::input::read_text(path, MAX_BEM_TEXT_BYTES)
}

/// The data lines of a file: the leading header lines skipped, and each row's numbers with
/// its 1-based line number.
struct Rows {
    header: Vec<String>,
    rows: Vec<(usize, Vec<f64>)>,
}

/// Parse `path`: blank and `#` lines skipped, leading lines not starting with a number taken
/// as its header; the `index` columns (0-based) must be dof indices 1..MAX_BEM_DOFS, the
/// first column finite; other values may be non-finite (left for the range checks).
fn rows(path: &Path, min_cols: usize, index: &[usize]) -> Result<Rows> {
    let text = read_bounded(path)?;
    let mut out = Rows {
        header: Vec::new(),
        rows: Vec::new(),
    };
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let numeric = t
            .split_whitespace()
            .next()
            .is_some_and(|tok| tok.parse::<f64>().is_ok());
        if out.rows.is_empty() && !numeric {
            out.header.push(t.chars().take(80).collect());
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
            let dof = index.contains(&c);
            if dof && !(x.fract() == 0.0 && x >= 1.0 && x <= MAX_BEM_DOFS as f64) {
                return Err(Error::parse(
                    path,
                    i + 1,
                    (c + 1).to_string(),
                    format!("`{tok}` is not a dof index 1 to {MAX_BEM_DOFS}"),
                ));
            }
            if c == 0 && !x.is_finite() {
                return Err(Error::parse(path, i + 1, "1", "not finite"));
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
        out.rows.push((i + 1, v));
    }
    Ok(out)
}

/// What a `.out` file says about the run.
#[derive(Debug, Clone, Default, PartialEq)]
struct OutFile {
    path: PathBuf,
    length_scale_m: Option<f64>,
    period_output: Option<bool>,
    gravity_m_s2: Option<f64>,
    water_depth_m: Option<f64>,
}

/// The files [`read`] reads for the `.1` file `one`: it, its `.3` and its `.hst`, and its
/// `.out` when there is one.
pub(crate) fn files(one: &Path) -> Vec<PathBuf> {
    let mut files = vec![
        one.to_path_buf(),
        one.with_extension("3"),
        one.with_extension("hst"),
    ];
    let out = one.with_extension("out");
    if out.is_file() {
        files.push(out);
    }
    files
}

/// The first token after `label` on `line`.
fn after<'a>(line: &'a str, label: &str) -> Option<&'a str> {
    let at = line.find(label)?;
    line[at + label.len()..].split_whitespace().next()
}

/// `<stem>.out` beside the `.1`, when there is one.
fn read_out(one: &Path) -> Result<Option<OutFile>> {
    let path = one.with_extension("out");
    if !path.is_file() {
        return Ok(None);
    }
    let text = read_bounded(&path)?;
    let mut out = OutFile {
        path: path.clone(),
        ..OutFile::default()
    };
    for (i, line) in text.lines().enumerate() {
        let number = |label: &str, tok: &str| -> Result<f64> {
            if label == "Water depth:" && tok.eq_ignore_ascii_case("infinite") {
                return Ok(f64::INFINITY);
            }
            match tok.parse::<f64>() {
                Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
                _ => Err(Error::parse(
                    &path,
                    i + 1,
                    label.trim_end_matches(':'),
                    format!("not a positive number: `{tok}`"),
                )),
            }
        };
        if let Some(tok) = after(line, "Length scale:") {
            out.length_scale_m = Some(number("Length scale:", tok)?);
        }
        if let Some(tok) = after(line, "Gravity:") {
            out.gravity_m_s2 = Some(number("Gravity:", tok)?);
        }
        if let Some(tok) = after(line, "Water depth:") {
            out.water_depth_m = Some(number("Water depth:", tok)?);
        }
        let lower = line.to_ascii_lowercase();
        if let Some(at) = lower.find("input/output") {
            let rest = &lower[at..];
            if rest.contains("period") {
                out.period_output = Some(true);
            } else if rest.contains("frequenc") {
                out.period_output = Some(false);
            }
        }
    }
    Ok(Some(out))
}

/// ULEN and IPEROUT as used, and the notice saying where each came from.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Conventions {
    length_scale_m: f64,
    period_output: bool,
}

/// One convention from the study key, the `.out` file or the default; a key that
/// contradicts the `.out` file is refused.
fn pick<T: PartialEq + Copy + std::fmt::Debug>(
    one: &Path,
    key: &str,
    given: Option<T>,
    out: Option<(&Path, Option<T>)>,
    default: T,
) -> Result<(T, String)> {
    let from_out = out.and_then(|(p, v)| v.map(|v| (p, v)));
    match (given, from_out) {
        (Some(g), Some((p, o))) if g != o => Err(Error::invalid(
            one,
            key,
            format!("{g:?} contradicts {} ({o:?})", p.display()),
        )),
        (Some(g), _) => Ok((g, key.to_string())),
        (None, Some((p, o))) => Ok((o, format!("from {}", p.display()))),
        (None, None) => Ok((default, "default: not in a .out file".to_string())),
    }
}

fn conventions(
    one: &Path,
    opts: &BemOptions,
    out: Option<&OutFile>,
) -> Result<(Conventions, String)> {
    let (l, l_from) = pick(
        one,
        "drive.length_scale_m",
        opts.length_scale_m,
        out.map(|o| (o.path.as_path(), o.length_scale_m)),
        1.0,
    )?;
    if !(l > 0.0 && l <= MAX_LENGTH_SCALE_M) {
        return Err(Error::invalid(
            one,
            "drive.length_scale_m",
            format!("ULEN {l} m is outside (0, {MAX_LENGTH_SCALE_M}] m"),
        ));
    }
    let (p, p_from) = pick(
        one,
        "drive.wamit_period_output",
        opts.period_output,
        out.map(|o| (o.path.as_path(), o.period_output)),
        true,
    )?;
    let first = if p { "periods" } else { "frequencies" };
    Ok((
        Conventions {
            length_scale_m: l,
            period_output: p,
        },
        format!("WAMIT ULEN {l} m ({l_from}); {first} in the first column ({p_from})"),
    ))
}

/// The angular frequency of a first-column value: `None` for omega = 0 (no wave), `inf` for
/// the infinite-frequency limit.
fn omega_of(path: &Path, line: usize, first: f64, period_output: bool) -> Result<Option<f64>> {
    let limit = |zero: Option<f64>, minus_one: Option<f64>| {
        if first == 0.0 {
            return Ok(zero);
        }
        if first == -1.0 {
            return Ok(minus_one);
        }
        Err(Error::parse(
            path,
            line,
            "1",
            format!("{first}: negative, and not the limit code -1"),
        ))
    };
    match (first > 0.0, period_output) {
        (true, true) => Ok(Some(2.0 * PI / first)),
        (true, false) => Ok(Some(first)),
        (false, true) => limit(Some(f64::INFINITY), None),
        (false, false) => limit(None, Some(f64::INFINITY)),
    }
}

/// The header lines skipped, as one notice (`None` without any).
fn header_notice(files: &[(&Path, &Rows)]) -> Option<String> {
    let parts: Vec<String> = files
        .iter()
        .filter(|(_, r)| !r.header.is_empty())
        .map(|(p, r)| {
            format!(
                "{} {} (`{}`)",
                p.file_name().map_or_else(
                    || p.display().to_string(),
                    |n| n.to_string_lossy().into_owned()
                ),
                r.header.len(),
                r.header[0]
            )
        })
        .collect();
    (!parts.is_empty()).then(|| format!("header lines skipped: {}", parts.join(", ")))
}

/// Read dof `opts.dof` of body `opts.body` from `<stem>.1`, `<stem>.3` and `<stem>.hst`
/// (`one` is the `.1`), with `<stem>.out` when present.
pub fn read(one: &Path, opts: &BemOptions) -> Result<BemData> {
    let dof = opts.dof.as_str();
    let Some(k) = wamit_index(dof) else {
        return Err(Error::invalid(
            one,
            "dof",
            format!("`{dof}` is not a WAMIT rigid-body dof (Surge, Sway, Heave, Roll, Pitch, Yaw)"),
        ));
    };
    let out = read_out(one)?;
    let (conv, conv_notice) = conventions(one, opts, out.as_ref())?;
    let radiation = rows(one, 4, &[1, 2])?;
    let top = radiation
        .rows
        .iter()
        .map(|(_, v)| v[1].max(v[2]) as u32)
        .max()
        .unwrap_or(k);
    let names: Vec<String> = (1..=top.max(k).div_ceil(6))
        .map(|b| format!("dofs {} to {}", 6 * b - 5, 6 * b))
        .collect();
    let body = select_body(one, opts.body, &names)?;
    let sel = 6 * body as u32 + k;
    let mut data = BemData::empty(one, dof);
    data.gravity_m_s2 = out.as_ref().and_then(|o| o.gravity_m_s2);
    data.water_depth_m = out.as_ref().and_then(|o| o.water_depth_m);
    let (rad, couplings) = radiation_rows(one, &radiation, sel, conv, opts.density_kg_m3)?;
    let three = one.with_extension("3");
    let excitation = rows(&three, 7, &[2])?;
    let exc = excitation_rows(&three, &excitation, sel, conv, opts)?;
    join(&three, dof, &rad, &exc, &mut data)?;
    data.added_mass_inf_kg = inf_added_mass(&radiation, sel, conv, opts.density_kg_m3);
    let hst = one.with_extension("hst");
    let hydrostatics = rows(&hst, 3, &[0, 1])?;
    data.stiffness_n_m = stiffness(&hst, &hydrostatics, sel, conv, opts)?;
    let headers = [
        (one, &radiation),
        (three.as_path(), &excitation),
        (hst.as_path(), &hydrostatics),
    ];
    data.notices.extend(header_notice(&headers));
    data.notices.push(conv_notice);
    if names.len() > 1 || !couplings.is_empty() {
        data.notices
            .push(body_notice(&names, body, dof, &couplings));
    }
    data.finish(opts.caps).map_err(|e| match e {
        // The excitation and stiffness come from the .3 and the .hst: name those.
        Error::Invalid { key, reason, .. } if key == "excitation_force" => {
            Error::invalid(three, key, reason)
        }
        Error::Invalid { key, reason, .. } if key == "hydrostatic_stiffness" => {
            Error::invalid(hst, key, reason)
        }
        e => e,
    })?;
    Ok(data)
}

/// The `.1` rows of the dof `sel`, dimensional (omega, A, B), sorted by frequency, and the
/// coupling terms with the other dofs.
#[allow(clippy::type_complexity)]
fn radiation_rows(
    one: &Path,
    r: &Rows,
    sel: u32,
    conv: Conventions,
    rho: f64,
) -> Result<(Vec<(f64, f64, f64)>, Vec<Coupling>)> {
    let l = conv.length_scale_m;
    let mut rad: Vec<(f64, f64, f64)> = Vec::new();
    let mut coupled: BTreeMap<u32, (f64, f64)> = BTreeMap::new();
    for (line, v) in &r.rows {
        let (i, j) = (v[1] as u32, v[2] as u32);
        let Some(w) = omega_of(one, *line, v[0], conv.period_output)? else {
            continue;
        };
        if w.is_infinite() {
            continue;
        }
        let scale = rho * l.powi(3 + rot(i) + rot(j));
        if v.len() < 5 {
            return Err(Error::parse(one, *line, "5", "missing the damping column"));
        }
        let (a, b) = (scale * v[3], scale * w * v[4]);
        if i == sel && j == sel {
            rad.push((w, a, b));
            if rad.len() > MAX_BEM_FREQUENCIES {
                return Err(Error::invalid(
                    one,
                    "PER",
                    format!("more than {MAX_BEM_FREQUENCIES} frequencies"),
                ));
            }
        } else if (i == sel) != (j == sel) {
            let other = if i == sel { j } else { i };
            let e = coupled.entry(other).or_insert((0.0, 0.0));
            if a.is_finite() && b.is_finite() {
                *e = (e.0.max(a.abs()), e.1.max(b.abs()));
            }
        }
    }
    if rad.is_empty() {
        return Err(Error::invalid(
            one,
            "dof",
            format!(
                "no radiation rows for the dof `{}` (WAMIT index {sel} {sel})",
                dof_name(sel)
            ),
        ));
    }
    rad.sort_by(|a, b| a.0.total_cmp(&b.0));
    let couplings = coupled
        .into_iter()
        .map(|(o, (a, b))| Coupling {
            other: dof_name(o),
            max_added_mass_kg: a,
            max_damping_n_s_m: b,
        })
        .collect();
    Ok((rad, couplings))
}

/// The infinite-frequency added mass of `sel`, when the `.1` has it.
fn inf_added_mass(r: &Rows, sel: u32, conv: Conventions, rho: f64) -> Option<f64> {
    let code = if conv.period_output { 0.0 } else { -1.0 };
    r.rows
        .iter()
        .find(|(_, v)| v[0] == code && v[1] as u32 == sel && v[2] as u32 == sel)
        .map(|(_, v)| rho * conv.length_scale_m.powi(3 + 2 * rot(sel)) * v[3])
}

/// The `.3` rows of the dof `sel` at heading 0, dimensional, sorted by frequency.
fn excitation_rows(
    three: &Path,
    r: &Rows,
    sel: u32,
    conv: Conventions,
    opts: &BemOptions,
) -> Result<Vec<(f64, Complex<f64>)>> {
    let scale = opts.density_kg_m3 * opts.gravity_m_s2 * conv.length_scale_m.powi(2 + rot(sel));
    let mut exc = Vec::new();
    for (line, v) in &r.rows {
        if v[2] as u32 != sel || v[1].abs() > 1e-9 {
            continue;
        }
        let Some(w) = omega_of(three, *line, v[0], conv.period_output)? else {
            continue;
        };
        if w.is_finite() {
            exc.push((w, Complex::new(scale * v[5], scale * v[6])));
        }
    }
    exc.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(exc)
}

/// The `.hst` stiffness of `sel`, dimensional.
fn stiffness(hst: &Path, r: &Rows, sel: u32, conv: Conventions, opts: &BemOptions) -> Result<f64> {
    let scale = opts.density_kg_m3 * opts.gravity_m_s2 * conv.length_scale_m.powi(2 + 2 * rot(sel));
    r.rows
        .iter()
        .find(|(_, v)| v[0] as u32 == sel && v[1] as u32 == sel)
        .map(|(_, v)| scale * v[2])
        .ok_or_else(|| {
            Error::invalid(
                hst,
                "C",
                format!(
                    "no stiffness row `{sel} {sel}` for the dof `{}`",
                    dof_name(sel)
                ),
            )
        })
}

/// The `.1` rows `rad` and the `.3` rows `exc` of one dof, matched by frequency, into `data`.
fn join(
    three: &Path,
    dof: &str,
    rad: &[(f64, f64, f64)],
    exc: &[(f64, Complex<f64>)],
    data: &mut BemData,
) -> Result<()> {
    if exc.len() != rad.len() {
        return Err(Error::invalid(
            three,
            "PER",
            format!(
                "{} excitation periods for the dof `{dof}` at heading 0, the .1 file has {} (truncated file?)",
                exc.len(),
                rad.len()
            ),
        ));
    }
    for ((w, a, b), (we, x)) in rad.iter().zip(exc) {
        if (w - we).abs() > 1e-5 * w {
            return Err(Error::invalid(
                three,
                "PER",
                format!("frequency {we} rad/s has no match in the .1 file"),
            ));
        }
        data.omega_rad_s.push(*w);
        data.added_mass_kg.push(*a);
        data.damping_n_s_m.push(*b);
        data.excitation.push(*x);
    }
    Ok(())
}
