//! What every BEM reader does with the rows it read, in one place: sort them by frequency,
//! drop non-finite rows at the ends of the range (a notice names them) and refuse one inside
//! it, apply the `min_frequency_rad_s` / `max_frequency_rad_s` caps, clip negative damping
//! past the peak when there is no upper cap (a notice gives the share of the band), and check
//! every value against the documented ranges (`docs/limits.md`). Also the body selection of a
//! multi-body file and the notice of the coupling terms a one-dof drive drops.

use super::BemData;
use crate::config::limits::{
    MAX_BEM_BODIES, MAX_BEM_DAMPING_N_S_M, MAX_BEM_MASS_KG, MAX_BEM_OMEGA_RAD_S,
    MAX_BEM_STIFFNESS_N_M, MAX_EXCITATION_N_M,
};
use crate::error::{Error, Result};
use std::path::Path;

/// Negative damping down to this fraction of its peak is BEM noise where B has decayed to
/// nothing: kept as read. Below it, negative damping past the peak is clipped to 0 (no upper
/// cap) or refused.
pub(crate) const NEGATIVE_DAMPING_NOISE: f64 = 1e-3;

/// The frequency caps of `[drive]` (rad/s).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FrequencyCaps {
    pub min_rad_s: Option<f64>,
    pub max_rad_s: Option<f64>,
}

impl BemData {
    /// The rows in the order of `order`.
    fn reorder(&mut self, order: &[usize]) {
        self.omega_rad_s = order.iter().map(|&i| self.omega_rad_s[i]).collect();
        self.added_mass_kg = order.iter().map(|&i| self.added_mass_kg[i]).collect();
        self.damping_n_s_m = order.iter().map(|&i| self.damping_n_s_m[i]).collect();
        self.excitation = order.iter().map(|&i| self.excitation[i]).collect();
    }

    /// Whether row `i` has a non-finite coefficient, and which.
    fn non_finite(&self, i: usize) -> Option<&'static str> {
        let x = self.excitation[i];
        if !self.added_mass_kg[i].is_finite() {
            Some("added_mass")
        } else if !self.damping_n_s_m[i].is_finite() {
            Some("radiation_damping")
        } else if !(x.re.is_finite() && x.im.is_finite()) {
            Some("excitation_force")
        } else {
            None
        }
    }

    /// Sort, trim, cap, clip and range-check the rows a reader collected (see the module docs),
    /// then the physical checks of [`BemData::check`].
    pub(crate) fn finish(&mut self, caps: FrequencyCaps) -> Result<()> {
        let f = self.file.clone();
        if let Some(i) = self.omega_rad_s.iter().position(|w| w.is_nan()) {
            return Err(Error::invalid(
                &f,
                "omega",
                format!("frequency {i} is not a number"),
            ));
        }
        let mut order: Vec<usize> = (0..self.omega_rad_s.len()).collect();
        order.sort_by(|&a, &b| self.omega_rad_s[a].total_cmp(&self.omega_rad_s[b]));
        self.reorder(&order);
        self.drop_non_finite_ends();
        self.apply_caps(&f, caps)?;
        if caps.max_rad_s.is_none() {
            self.clip_negative_damping();
        }
        self.check_ranges()?;
        self.check()
    }

    /// Non-finite rows at either end dropped with a notice; one inside is left for
    /// [`BemData::check`] to refuse by name.
    fn drop_non_finite_ends(&mut self) {
        let n = self.omega_rad_s.len();
        let first = (0..n).find(|&i| self.non_finite(i).is_none()).unwrap_or(n);
        let last = (0..n)
            .rev()
            .find(|&i| self.non_finite(i).is_none())
            .map_or(first, |i| i + 1);
        let dropped: Vec<String> = (0..first)
            .chain(last.max(first)..n)
            .map(|i| {
                format!(
                    "{:.4} ({})",
                    self.omega_rad_s[i],
                    self.non_finite(i).unwrap_or("?")
                )
            })
            .collect();
        if dropped.is_empty() {
            return;
        }
        let keep: Vec<usize> = (first..last.max(first)).collect();
        self.reorder(&keep);
        self.notices.push(format!(
            "{} rows with non-finite values at the ends of the frequency range dropped: omega {} rad/s",
            dropped.len(),
            dropped.join(", ")
        ));
    }

    /// `min_frequency_rad_s` / `max_frequency_rad_s`: the rows outside dropped, with a notice.
    fn apply_caps(&mut self, f: &Path, caps: FrequencyCaps) -> Result<()> {
        let lo = caps.min_rad_s.unwrap_or(0.0);
        let hi = caps.max_rad_s.unwrap_or(f64::INFINITY);
        if lo >= hi {
            return Err(Error::invalid(
                f,
                "drive.min_frequency_rad_s",
                format!("{lo} rad/s is not below drive.max_frequency_rad_s = {hi} rad/s"),
            ));
        }
        let keep: Vec<usize> = (0..self.omega_rad_s.len())
            .filter(|&i| (lo..=hi).contains(&self.omega_rad_s[i]))
            .collect();
        let dropped = self.omega_rad_s.len() - keep.len();
        if dropped > 0 {
            self.reorder(&keep);
            self.notices.push(format!(
                "{dropped} frequencies outside {lo} to {hi} rad/s (drive.min_frequency_rad_s, drive.max_frequency_rad_s) dropped"
            ));
        }
        Ok(())
    }

    /// Damping below `-NEGATIVE_DAMPING_NOISE` of its peak at frequencies past the peak set
    /// to 0, the frequencies kept in `clipped_damping_rad_s` (a study refuses them inside a
    /// sea state's band).
    fn clip_negative_damping(&mut self) {
        let b = &self.damping_n_s_m;
        let Some(peak_at) = (0..b.len()).max_by(|&i, &j| b[i].total_cmp(&b[j])) else {
            return;
        };
        let peak = b[peak_at].max(0.0);
        let mut deepest = 0.0f64;
        for i in peak_at + 1..self.damping_n_s_m.len() {
            let v = self.damping_n_s_m[i];
            if v < -NEGATIVE_DAMPING_NOISE * peak {
                deepest = deepest.min(v);
                self.damping_n_s_m[i] = 0.0;
                self.clipped_damping_rad_s.push(self.omega_rad_s[i]);
            }
        }
        let Some(&from) = self.clipped_damping_rad_s.first() else {
            return;
        };
        let (lo, hi) = self.range_rad_s();
        self.notices.push(format!(
            "radiation damping negative past its peak at {} of {} frequencies from {from:.4} rad/s ({:.1} % of the band {lo:.4} to {hi:.4} rad/s; down to {:.2} % of the peak): clipped to 0 (or cut the range with drive.max_frequency_rad_s)",
            self.clipped_damping_rad_s.len(),
            self.omega_rad_s.len(),
            100.0 * (hi - from) / (hi - lo),
            100.0 * deepest / peak
        ));
    }

    /// Every value inside the documented range (`docs/limits.md`, "Other checks on input
    /// files"), named by variable.
    fn check_ranges(&self) -> Result<()> {
        let f = &self.file;
        let bad = |name: &str, what: String| Err(Error::invalid(f, name, what));
        if let Some(&w) = self
            .omega_rad_s
            .iter()
            .find(|w| !(**w > 0.0 && **w <= MAX_BEM_OMEGA_RAD_S))
        {
            return bad(
                "omega",
                format!("frequency {w} rad/s is outside (0, {MAX_BEM_OMEGA_RAD_S}] rad/s"),
            );
        }
        self.check_series()?;
        let within = |v: f64, max: f64| !v.is_finite() || v.abs() <= max;
        if let Some(a) = self
            .added_mass_inf_kg
            .filter(|a| !within(*a, MAX_BEM_MASS_KG))
        {
            return bad(
                "added_mass",
                format!("{a} kg at omega = inf is above {MAX_BEM_MASS_KG:e} kg in magnitude"),
            );
        }
        if let Some(m) = self
            .mass_kg
            .filter(|m| !(m.is_finite() && *m > 0.0 && *m <= MAX_BEM_MASS_KG))
        {
            return bad(
                "inertia_matrix",
                format!(
                    "the `{}` inertia {m} kg is outside (0, {MAX_BEM_MASS_KG:e}] kg",
                    self.dof
                ),
            );
        }
        let k = self.stiffness_n_m;
        if k.is_finite() && k > MAX_BEM_STIFFNESS_N_M {
            return bad(
                "hydrostatic_stiffness",
                format!(
                    "the `{}` stiffness {k} N/m is above {MAX_BEM_STIFFNESS_N_M:e} N/m",
                    self.dof
                ),
            );
        }
        Ok(())
    }

    /// A, B and X at every frequency inside their ranges, named by variable.
    fn check_series(&self) -> Result<()> {
        let f = &self.file;
        let bad = |name: &str, what: String| Err(Error::invalid(f, name, what));
        let within = |v: f64, max: f64| !v.is_finite() || v.abs() <= max;
        let series = [
            ("added_mass", &self.added_mass_kg, MAX_BEM_MASS_KG, "kg"),
            (
                "radiation_damping",
                &self.damping_n_s_m,
                MAX_BEM_DAMPING_N_S_M,
                "N s/m",
            ),
        ];
        for (name, v, max, unit) in series {
            if let Some(i) = v.iter().position(|&x| !within(x, max)) {
                return bad(
                    name,
                    format!(
                        "{} {unit} at omega {} rad/s is above {max:e} {unit} in magnitude",
                        v[i], self.omega_rad_s[i]
                    ),
                );
            }
        }
        if let Some(i) = self
            .excitation
            .iter()
            .position(|x| !within(x.norm(), MAX_EXCITATION_N_M))
        {
            return bad(
                "excitation_force",
                format!(
                    "|X| = {} N/m at omega {} rad/s is above {MAX_EXCITATION_N_M:e} N/m",
                    self.excitation[i].norm(),
                    self.omega_rad_s[i]
                ),
            );
        }
        Ok(())
    }
}

/// The 0-based body of a file holding `names.len()` bodies, from `drive.body` (1-based):
/// required when there is more than one.
pub(crate) fn select_body(path: &Path, body: Option<u32>, names: &[String]) -> Result<usize> {
    let n = names.len();
    let listed = || {
        names
            .iter()
            .enumerate()
            .map(|(i, b)| format!("{} `{b}`", i + 1))
            .collect::<Vec<_>>()
            .join(", ")
    };
    if n > MAX_BEM_BODIES {
        return Err(Error::invalid(
            path,
            "body",
            format!("the file holds {n} bodies, at most {MAX_BEM_BODIES} are read"),
        ));
    }
    match body {
        None if n > 1 => Err(Error::invalid(
            path,
            "drive.body",
            format!(
                "required: the file holds {n} bodies ({}); give `body = 1` to `{n}`",
                listed()
            ),
        )),
        None => Ok(0),
        Some(b) if b == 0 || b as usize > n => Err(Error::invalid(
            path,
            "drive.body",
            format!(
                "body {b} is not in the file, which holds {n} (1-based: {})",
                listed()
            ),
        )),
        Some(b) => Ok(b as usize - 1),
    }
}

/// One off-diagonal radiation term between the drive's dof and another: its largest |A| and
/// |B| over the frequencies.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Coupling {
    pub other: String,
    pub max_added_mass_kg: f64,
    pub max_damping_n_s_m: f64,
}

/// The notice of a one-dof drive taken from a file with `names` bodies: which body, that the
/// others are held fixed, and the non-zero coupling terms dropped.
pub(crate) fn body_notice(names: &[String], body: usize, dof: &str, terms: &[Coupling]) -> String {
    let mut s = format!(
        "body {} of {} (`{}`), dof `{dof}`",
        body + 1,
        names.len(),
        names[body]
    );
    if names.len() > 1 {
        let others: Vec<String> = (0..names.len())
            .filter(|&i| i != body)
            .map(|i| format!("{} `{}`", i + 1, names[i]))
            .collect();
        s.push_str(&format!(
            "; the other bodies ({}) are held fixed",
            others.join(", ")
        ));
    }
    let dropped: Vec<String> = terms
        .iter()
        .filter(|t| t.max_added_mass_kg > 0.0 || t.max_damping_n_s_m > 0.0)
        .map(|t| {
            format!(
                "`{}` (|A| up to {:.4e} kg, |B| up to {:.4e} N s/m)",
                t.other, t.max_added_mass_kg, t.max_damping_n_s_m
            )
        })
        .collect();
    if dropped.is_empty() {
        s.push_str("; no coupling terms in the file");
    } else {
        s.push_str(&format!(
            "; coupling terms with the dof dropped: {}",
            dropped.join(", ")
        ));
    }
    s
}
