//! A body from a boundary-element model: Capytaine NetCDF, WAMIT text or a WEC-Sim BEMIO
//! `.h5`, one dof of one body (the one that carries the rod), frequency-dependent added mass
//! A(w), damping B(w) and excitation X(w), hydrostatic stiffness and (Capytaine) mass. What
//! the readers share (sorting, non-finite end rows, frequency caps, negative damping, value
//! ranges, body selection) is in [`clean`]; what they did is in [`BemData::notices`].
//!
//! * The excitation is interpolated linearly in frequency in magnitude and unwrapped phase;
//!   A and B linearly. Outside the file's frequency range nothing is extrapolated: the
//!   transfer is zero there, and a study refuses a sea state with more than
//!   [`RANGE_TOLERANCE`] of its variance outside the range ([`BemDrive::energy_outside`]).
//! * `radiation = "memory"`: the Cummins equation, `(m + A_inf) x'' + integral K x' + k x = F`,
//!   K(t) from B(w) fitted by a state space ([`radiation`]) that runs with the piston
//!   ([`crate::solve::memory`]).
//! * `radiation = "constant"`: A and B at each sea state's peak period (each regular wave's
//!   period), held constant (no memory states; faster).

pub mod bemio;
pub mod clean;
pub mod netcdf;
pub mod radiation;
pub mod wamit;

use crate::error::{Error, Result};
use crate::sea::Spectrum;
use crate::simulate::interpolate;
use crate::solve::memory::StateSpace;
use crate::solve::stepper::DriveTerms;
pub use clean::FrequencyCaps;
use radiation::RadiationFit;
use realfft::num_complex::Complex;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

/// The largest fraction of a sea state's variance allowed outside the BEM frequency range.
pub(crate) const RANGE_TOLERANCE: f64 = 0.01;

/// One dof's hydrodynamic coefficients as read from a file (dimensional, e^{+i w t}).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BemData {
    pub file: PathBuf,
    pub dof: String,
    /// Wave frequencies, finite and increasing [rad/s].
    pub omega_rad_s: Vec<f64>,
    pub added_mass_kg: Vec<f64>,
    pub damping_n_s_m: Vec<f64>,
    /// Excitation per metre of wave amplitude, e^{+i w t} (phase relative to the elevation at
    /// the origin) [N/m]; serialised as `[re, im]` pairs.
    #[serde(with = "complex_pairs")]
    pub excitation: Vec<Complex<f64>>,
    /// Infinite-frequency added mass, when the file has it [kg].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub added_mass_inf_kg: Option<f64>,
    pub stiffness_n_m: f64,
    /// The file's mass (Capytaine's inertia matrix) [kg].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_kg: Option<f64>,
    /// The file's density, gravity and depth (Capytaine; `inf` depth: deep water).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density_kg_m3: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity_m_s2: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub water_depth_m: Option<f64>,
    /// What the reader did beyond reading: header lines skipped, the length scale and period
    /// convention used, rows dropped, damping clipped, the body chosen and the coupling
    /// dropped (shown in the summary).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub notices: Vec<String>,
    /// Frequencies whose negative damping past the peak was clipped to 0 [rad/s] (a study
    /// refuses them inside a sea state's band).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub clipped_damping_rad_s: Vec<f64>,
}

/// How to read a BEM file: the dof and body, the study's density and gravity, the WAMIT
/// conventions when given in the study, and the frequency caps.
#[derive(Debug, Clone, PartialEq)]
pub struct BemOptions {
    pub dof: String,
    /// 1-based; required when the file holds more than one body.
    pub body: Option<u32>,
    pub density_kg_m3: f64,
    pub gravity_m_s2: f64,
    /// WAMIT's ULEN (`length_scale_m`); default: the `.out` file's, else 1 m.
    pub length_scale_m: Option<f64>,
    /// WAMIT's IPEROUT (`wamit_period_output`): periods (true) or frequencies (false) in the
    /// first column; default: the `.out` file's, else periods.
    pub period_output: Option<bool>,
    pub caps: FrequencyCaps,
}

impl BemOptions {
    /// The defaults: one body, the file's conventions, no caps.
    pub fn new(dof: &str, density_kg_m3: f64, gravity_m_s2: f64) -> Self {
        BemOptions {
            dof: dof.to_string(),
            body: None,
            density_kg_m3,
            gravity_m_s2,
            length_scale_m: None,
            period_output: None,
            caps: FrequencyCaps::default(),
        }
    }
}

impl BemData {
    fn empty(file: &Path, dof: &str) -> Self {
        BemData {
            file: file.to_path_buf(),
            dof: dof.to_string(),
            omega_rad_s: Vec::new(),
            added_mass_kg: Vec::new(),
            damping_n_s_m: Vec::new(),
            excitation: Vec::new(),
            added_mass_inf_kg: None,
            stiffness_n_m: 0.0,
            mass_kg: None,
            density_kg_m3: None,
            gravity_m_s2: None,
            water_depth_m: None,
            notices: Vec::new(),
            clipped_damping_rad_s: Vec::new(),
        }
    }

    /// Read a Capytaine `.nc` or a WAMIT `.1` (with its `.3` and `.hst`) with the default
    /// options ([`BemOptions::new`]).
    pub fn read(file: &Path, dof: &str, density_kg_m3: f64, gravity_m_s2: f64) -> Result<Self> {
        Self::read_with(file, &BemOptions::new(dof, density_kg_m3, gravity_m_s2))
    }

    /// Read a Capytaine `.nc`, a WAMIT `.1` (with its `.3`, `.hst` and, when present, `.out`)
    /// or a BEMIO `.h5`; WAMIT needs the density and gravity to dimensionalise.
    pub fn read_with(file: &Path, opts: &BemOptions) -> Result<Self> {
        let ext = file.extension().and_then(|e| e.to_str());
        let wamit_only = [
            ("drive.length_scale_m", opts.length_scale_m.is_some()),
            ("drive.wamit_period_output", opts.period_output.is_some()),
        ];
        if let Some((key, _)) = wamit_only.iter().find(|(_, set)| *set) {
            if ext != Some("1") {
                return Err(Error::invalid(
                    file,
                    *key,
                    "applies to WAMIT files only (this file carries its own units)",
                ));
            }
        }
        match ext {
            Some("nc") => netcdf::read(file, opts),
            Some("1") => wamit::read(file, opts),
            Some("h5") => bemio::read(file, opts),
            _ => Err(Error::invalid(
                file,
                "file",
                "expected a Capytaine NetCDF `.nc`, a WAMIT `.1` or a WEC-Sim BEMIO `.h5` file",
            )),
        }
    }

    /// The files [`BemData::read`] read for this data (WAMIT: the `.1`, `.3` and `.hst`).
    pub fn files(&self) -> Vec<PathBuf> {
        match self.file.extension().and_then(|e| e.to_str()) {
            Some("1") => wamit::files(&self.file),
            _ => vec![self.file.clone()],
        }
    }

    /// Sorted, finite, enough points, physical signs.
    fn check(&self) -> Result<()> {
        let f = &self.file;
        if self.omega_rad_s.len() < 4 {
            return Err(Error::invalid(
                f,
                "omega",
                format!(
                    "{} finite frequencies, at least 4 needed",
                    self.omega_rad_s.len()
                ),
            ));
        }
        for (i, w) in self.omega_rad_s.windows(2).enumerate() {
            if w[1].is_nan() || w[1] <= w[0] {
                return Err(Error::invalid(
                    f,
                    "omega",
                    format!(
                        "frequencies must increase ({} after {} at index {})",
                        w[1],
                        w[0],
                        i + 1
                    ),
                ));
            }
        }
        let named = [
            ("added_mass", &self.added_mass_kg),
            ("radiation_damping", &self.damping_n_s_m),
        ];
        for (name, v) in named {
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(Error::invalid(
                    f,
                    name,
                    format!("not finite at omega {} rad/s", self.omega_rad_s[i]),
                ));
            }
        }
        if let Some(i) = self
            .excitation
            .iter()
            .position(|x| !x.re.is_finite() || !x.im.is_finite())
        {
            return Err(Error::invalid(
                f,
                "excitation_force",
                format!("not finite at omega {} rad/s", self.omega_rad_s[i]),
            ));
        }
        // BEM noise leaves B slightly negative where it has decayed to nothing: allowed down
        // to -1e-3 of its peak; below, clipped past the peak by `finish` when there is no
        // upper cap, refused here otherwise.
        let b_peak = self.damping_n_s_m.iter().fold(0.0f64, |m, &b| m.max(b));
        let noise = clean::NEGATIVE_DAMPING_NOISE;
        if let Some(i) = self.damping_n_s_m.iter().position(|&b| b < -noise * b_peak) {
            return Err(Error::invalid(
                f,
                "radiation_damping",
                format!(
                    "negative at omega {} rad/s ({} N s/m, peak {b_peak} N s/m): below the peak, or inside drive.max_frequency_rad_s",
                    self.omega_rad_s[i], self.damping_n_s_m[i]
                ),
            ));
        }
        if self.stiffness_n_m.is_nan() || self.stiffness_n_m <= 0.0 {
            return Err(Error::invalid(
                f,
                "hydrostatic_stiffness",
                format!(
                    "the `{}` stiffness must be positive, got {}",
                    self.dof, self.stiffness_n_m
                ),
            ));
        }
        Ok(())
    }

    /// Excitation magnitude and unwrapped phase at each frequency.
    fn polar(&self) -> (Vec<f64>, Vec<f64>) {
        let mag: Vec<f64> = self.excitation.iter().map(|x| x.norm()).collect();
        let mut phase: Vec<f64> = Vec::with_capacity(mag.len());
        for x in &self.excitation {
            let mut p = x.arg();
            if let Some(&last) = phase.last() {
                p += 2.0 * PI * ((last - p) / (2.0 * PI)).round();
            }
            phase.push(p);
        }
        (mag, phase)
    }

    /// A(w) [kg], linear in w (held at the ends: callers check the range).
    pub fn added_mass_at(&self, omega: f64) -> f64 {
        interpolate(&self.omega_rad_s, &self.added_mass_kg, omega)
    }

    /// B(w) [N s/m], linear in w (held at the ends).
    pub fn damping_at(&self, omega: f64) -> f64 {
        interpolate(&self.omega_rad_s, &self.damping_n_s_m, omega)
    }

    /// The frequency range [rad/s].
    pub(crate) fn range_rad_s(&self) -> (f64, f64) {
        (
            self.omega_rad_s[0],
            self.omega_rad_s[self.omega_rad_s.len() - 1],
        )
    }
}

/// The body's inertia m + A must be positive at every frequency of the file and, with
/// radiation memory, at infinite frequency (`a_inf_kg`): a non-positive inertia has no motion
/// (the equation's time constant changes sign). Refused naming the file.
fn check_inertia(data: &BemData, mass_kg: f64, a_inf_kg: Option<f64>) -> Result<()> {
    let bad = |what: String, a: f64| {
        Err(Error::invalid(
            &data.file,
            "added_mass",
            format!(
                "the `{}` inertia m + A is not positive {what}: m {mass_kg} kg + A {a} kg = {} kg",
                data.dof,
                mass_kg + a
            ),
        ))
    };
    if let Some(a) = a_inf_kg {
        if !(mass_kg + a > 0.0) {
            return bad("at infinite frequency (the memory fit's A_inf)".into(), a);
        }
    }
    let worst = data
        .added_mass_kg
        .iter()
        .zip(&data.omega_rad_s)
        .find(|(a, _)| !(mass_kg + **a > 0.0));
    match worst {
        Some((&a, w)) => bad(format!("at omega {w} rad/s"), a),
        None => Ok(()),
    }
}

/// Complex numbers as `[re, im]` pairs in serde.
mod complex_pairs {
    use realfft::num_complex::Complex;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(v: &[Complex<f64>], s: S) -> Result<S::Ok, S::Error> {
        v.iter()
            .map(|c| [c.re, c.im])
            .collect::<Vec<_>>()
            .serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Complex<f64>>, D::Error> {
        let pairs = Vec::<[f64; 2]>::deserialize(d)?;
        Ok(pairs
            .into_iter()
            .map(|[re, im]| Complex::new(re, im))
            .collect())
    }
}

/// How radiation enters the time domain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Radiation {
    /// Cummins: A_inf plus the state-space memory.
    Memory,
    /// A and B at each sea state's peak period.
    Constant,
}

/// What a drive puts on the piston for one sea state: the rigid terms and, with radiation
/// memory, its state space.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    pub terms: DriveTerms,
    pub memory: Option<StateSpace>,
}

impl Body {
    /// A body without memory.
    pub fn rigid(terms: DriveTerms) -> Self {
        Body {
            terms,
            memory: None,
        }
    }
}

/// The BEM drive.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BemDrive {
    pub data: BemData,
    /// Body mass (the file's inertia less the piston's, or the study's) [kg].
    pub mass_kg: f64,
    pub radiation: Radiation,
    /// The memory fit (`radiation = "memory"`).
    pub fit: Option<RadiationFit>,
    /// |X| at the file's frequencies [N/m].
    magnitude: Vec<f64>,
    /// arg X, unwrapped [rad].
    phase: Vec<f64>,
}

impl BemDrive {
    /// A drive from read data; fits the memory when asked.
    pub fn new(data: BemData, mass_kg: f64, radiation: Radiation) -> Result<Self> {
        check_inertia(&data, mass_kg, None)?;
        let fit = match radiation {
            Radiation::Memory => Some(radiation::fit(
                &data.omega_rad_s,
                &data.added_mass_kg,
                &data.damping_n_s_m,
                data.added_mass_inf_kg,
                &data.file.display().to_string(),
            )?),
            Radiation::Constant => None,
        };
        if let Some(f) = &fit {
            check_inertia(&data, mass_kg, Some(f.report.a_inf_kg))?;
        }
        let (magnitude, phase) = data.polar();
        Ok(BemDrive {
            data,
            mass_kg,
            radiation,
            fit,
            magnitude,
            phase,
        })
    }

    /// Excitation per metre of amplitude at `f_hz`; zero outside the file's range.
    pub fn transfer(&self, f_hz: f64) -> Complex<f64> {
        let w = 2.0 * PI * f_hz;
        if !self.in_range(w) {
            return Complex::new(0.0, 0.0);
        }
        let m = interpolate(&self.data.omega_rad_s, &self.magnitude, w);
        let p = interpolate(&self.data.omega_rad_s, &self.phase, w);
        Complex::from_polar(m, p)
    }

    /// One line for the terminal: the file, the range and, with memory, the fit's report.
    pub fn summary_line(&self) -> String {
        let (lo, hi) = self.data.range_rad_s();
        let head = format!(
            "BEM body {} (dof {}, {} frequencies {lo:.3} to {hi:.3} rad/s, mass {:.1} kg, k {:.0} N/m)",
            self.data.file.display(),
            self.data.dof,
            self.data.omega_rad_s.len(),
            self.mass_kg,
            self.data.stiffness_n_m
        );
        let head = self
            .data
            .notices
            .iter()
            .fold(head, |h, n| format!("{h}; {n}"));
        match &self.fit {
            None => format!("{head}; radiation: A and B at each sea state's Tp"),
            Some(f) => {
                let r = &f.report;
                let file_a = r.a_inf_data_kg.map_or_else(
                    || "none in the file".to_string(),
                    |a| format!("file {a:.1} kg"),
                );
                format!(
                    "{head}; radiation memory: {} states, K(t) error {:.2} % (required {:.1} %), B within {:.2} % of its peak, A_inf {:.1} kg by Ogilvie ({file_a}), A(w) within {:.2} kg",
                    r.order,
                    100.0 * r.impulse_rel_l2_error,
                    100.0 * r.tolerance,
                    100.0 * r.damping_max_rel_error,
                    r.a_inf_kg,
                    r.added_mass_max_error_kg
                )
            }
        }
    }

    /// Whether `omega` lies in the file's range (to rounding: 1e-12 relative).
    pub(crate) fn in_range(&self, omega: f64) -> bool {
        let (lo, hi) = self.data.range_rad_s();
        omega >= lo * (1.0 - 1e-12) && omega <= hi * (1.0 + 1e-12)
    }

    /// The body for a sea state of peak period `tp_s` (or a regular wave of that period).
    pub fn body(&self, tp_s: f64) -> Body {
        let k = self.data.stiffness_n_m;
        match &self.fit {
            Some(fit) => Body {
                terms: DriveTerms {
                    extra_mass_kg: self.mass_kg + fit.report.a_inf_kg,
                    extra_damping_n_s_m: 0.0,
                    stiffness_n_m: k,
                },
                memory: Some(fit.state_space.clone()),
            },
            None => {
                let w = 2.0 * PI / tp_s;
                Body::rigid(DriveTerms {
                    extra_mass_kg: self.mass_kg + self.data.added_mass_at(w),
                    extra_damping_n_s_m: self.data.damping_at(w),
                    stiffness_n_m: k,
                })
            }
        }
    }

    /// The smallest inertia the body puts on the piston in any sea state: its mass plus
    /// A_inf with memory, else plus the smallest A(w) of the file [kg].
    pub(crate) fn min_inertia_kg(&self) -> f64 {
        match &self.fit {
            Some(fit) => self.mass_kg + fit.report.a_inf_kg,
            None => {
                let a_min = self
                    .data
                    .added_mass_kg
                    .iter()
                    .fold(f64::INFINITY, |m, &a| m.min(a));
                self.mass_kg + a_min
            }
        }
    }

    /// The rigid part shown in summaries: with memory, m + A_inf and no damping; constant,
    /// the coefficients at the middle of the range.
    pub fn terms(&self) -> DriveTerms {
        let (lo, hi) = self.data.range_rad_s();
        self.body(4.0 * PI / (lo + hi)).terms
    }

    /// Fraction of the variance of `spectrum` outside the file's frequency range.
    pub(crate) fn energy_outside(&self, spectrum: &Spectrum) -> f64 {
        variance_share(spectrum, |w| !self.in_range(w))
    }

    /// Negative damping clipped inside the wave band of `spectrum`: the first clipped
    /// frequency [rad/s] and the share of the variance from it up, when that share is above
    /// [`RANGE_TOLERANCE`] (the caller refuses it).
    pub(crate) fn clipped_in_band(&self, spectrum: &Spectrum) -> Option<(f64, f64)> {
        let &from = self.data.clipped_damping_rad_s.first()?;
        let share = variance_share(spectrum, |w| w >= from);
        (share > RANGE_TOLERANCE).then_some((from, share))
    }
}

/// Fraction of the variance of `spectrum` in the bins whose angular frequency passes `inside`.
fn variance_share(spectrum: &Spectrum, inside: impl Fn(f64) -> bool) -> f64 {
    let (mut out, mut all) = (0.0, 0.0);
    let bins = spectrum
        .freq_hz()
        .iter()
        .zip(spectrum.density_m2_hz())
        .zip(spectrum.bin_width_hz());
    for ((f, s), df) in bins {
        let w = 2.0 * PI * f;
        all += s * df;
        if inside(w) {
            out += s * df;
        }
    }
    if all > 0.0 {
        out / all
    } else {
        0.0
    }
}
