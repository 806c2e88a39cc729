//! What a calibration finds wrong with its own answer: implausible coefficients, parameters
//! that change from run to run and residual structure no library effect explains. Each is a
//! variant with its figures; `Display` gives the text `calibration.json` and the report write.

use super::campaign::Channel;
use std::fmt;

/// The model a finding is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelLabel {
    Baseline,
    Final,
}

impl fmt::Display for ModelLabel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ModelLabel::Baseline => "baseline",
            ModelLabel::Final => "final",
        })
    }
}

/// A parameter's run-to-run spread: the per-run fits' range, their chi^2 against the value of
/// the whole campaign and its z score ([`super::select::run_consistency`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSpread {
    pub value: f64,
    pub lowest: f64,
    pub highest: f64,
    pub chi2: f64,
    pub dof: f64,
    pub z: f64,
}

/// A residual channel's structure beyond noise ([`super::residual::ChannelStructure`]).
#[derive(Debug, Clone, PartialEq)]
pub struct StructureEvidence {
    pub channel: Channel,
    pub share_of_noise: f64,
    pub noise_floor: f64,
    pub phase_chi2_z: f64,
    pub z_limit: f64,
    pub lag1_autocorrelation: f64,
    pub lag1_limit: f64,
    /// Where the structure lies (phase and velocity bins).
    pub localisation: String,
}

/// One finding.
#[derive(Debug, Clone, PartialEq)]
pub enum Finding {
    /// The baseline fitted without bounds has a negative viscous damping [N s/m].
    NegativeDamping(f64),
    /// The baseline fitted without bounds has C_orifice > 1 or 1/C^2 <= 0 (NaN).
    UnboundedOrifice(f64),
    /// A coefficient that must be positive sits at its bound 0.
    AtBound {
        model: ModelLabel,
        key: &'static str,
    },
    /// C_orifice above 1.
    OrificeAboveOne { model: ModelLabel, value: f64 },
    /// A parameter that must be a constant of the rig changes from run to run.
    Inconsistent {
        key: &'static str,
        spread: RunSpread,
    },
    /// Residual structure above the noise floor.
    Structure(StructureEvidence),
    /// A clearance seal whose Couette damping and leak give clearances (m, with standard
    /// errors) that differ by `z` standard errors: not a clean annulus.
    ClearanceDisagrees {
        force: (f64, f64),
        leak: (f64, f64),
        z: f64,
    },
    /// A clearance seal's gap flow above the laminar Reynolds number.
    GapNotLaminar { reynolds: f64, limit: f64 },
    /// A clearance seal's fitted gap h (m) at an end of its search range (m): the data want a
    /// gap the search does not reach, so h is a bound, not an estimate.
    ClearanceAtSearchLimit {
        clearance_m: f64,
        range_m: (f64, f64),
    },
}

impl fmt::Display for Finding {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Finding::NegativeDamping(d) => write!(
                f,
                "baseline without bounds: negative viscous damping {d:.1} N s/m"
            ),
            Finding::UnboundedOrifice(c) => write!(
                f,
                "baseline without bounds: C_orifice {c:.3} (> 1 or 1/C^2 <= 0) is not physical"
            ),
            Finding::AtBound { model, key } => write!(f, "{model}: `{key}` pushed to its bound 0"),
            Finding::OrificeAboveOne { model, value } => {
                write!(f, "{model}: C_orifice {value:.3} > 1")
            }
            Finding::Inconsistent { key, spread: s } => write!(
                f,
                "`{key}` = {:.4e} is not consistent between runs: per-run fits {:.4e} .. {:.4e}, chi2 = {:.1} on {} dof (z = {:.1}); the effect is standing in for something outside the library",
                s.value, s.lowest, s.highest, s.chi2, s.dof, s.z
            ),
            Finding::Structure(s) => write!(
                f,
                "{}: residual structure {:.2} x noise floor ({:.4e}); phase-bin chi2 z = {:.1} (limit {}); lag-1 autocorrelation of decorrelated residual {:.3} (limit {:.3}); {}",
                s.channel.short(),
                s.share_of_noise,
                s.noise_floor,
                s.phase_chi2_z,
                s.z_limit,
                s.lag1_autocorrelation,
                s.lag1_limit,
                s.localisation
            ),
            Finding::ClearanceDisagrees { force, leak, z } => write!(
                f,
                "clearance seal: the Couette damping gives h = {:.3} +- {:.3} um and the leak h = {:.3} +- {:.3} um, {z:.1} standard errors apart: the seal is not the clean annulus of the law (another damping, a tapered or worn gap, or a different length or eccentricity)",
                1e6 * force.0, 1e6 * force.1, 1e6 * leak.0, 1e6 * leak.1
            ),
            Finding::GapNotLaminar { reynolds, limit } => write!(
                f,
                "clearance seal: the gap Reynolds number reaches {reynolds:.0}, above the laminar limit {limit}: the Couette and Poiseuille laws do not hold there"
            ),
            Finding::ClearanceAtSearchLimit {
                clearance_m,
                range_m,
            } => write!(
                f,
                "clearance seal: the fitted gap h = {:.3} um is at an end of the search range {:.3} .. {:.3} um: it is a bound, not an estimate (a leak or damping the annulus law cannot give)",
                1e6 * clearance_m,
                1e6 * range_m.0,
                1e6 * range_m.1
            ),
        }
    }
}

/// The texts of `findings` (as `calibration.json` lists them).
pub(crate) fn texts(findings: &[Finding]) -> Vec<String> {
    findings.iter().map(ToString::to_string).collect()
}
