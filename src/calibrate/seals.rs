//! Seal kinds in the calibrator (issue 20 item 4, issue 23 item 5): a campaign whose pump has
//! `[pump.seal] kind = "rings"` is fitted as the lumped model (the total damping c and the
//! Coulomb friction F_c are what one lab geometry identifies), and the totals are then split
//! into the rings' coefficients per metre of seal circumference:
//! c = c'_p pi D + c'_r pi d,  F_c = f'_p pi D + f'_r pi d.
//! The split is an assumption the data cannot check ([`RingSplit`]); it is reported with the
//! coefficients, whose standard errors are the totals' scaled by the same factor.

use super::stats::with_se;
use crate::pump::seal::{ClearanceSeal, RingSeal, RodSeal, Seal};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// How a fitted total is shared between the piston ring and the rod seal: the per-metre
/// coefficients are proportional to (`piston`, `rod`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Weights {
    pub piston: f64,
    pub rod: f64,
}

impl Weights {
    /// The campaign file's pair, or one coefficient per metre on both seals (1, 1) when the
    /// file gives none (both zero). The second value says which.
    fn of(piston: f64, rod: f64) -> (Self, bool) {
        if piston + rod > 0.0 {
            (Weights { piston, rod }, true)
        } else {
            (
                Weights {
                    piston: 1.0,
                    rod: 1.0,
                },
                false,
            )
        }
    }

    /// Split a total `t` (with standard error `se`) on a piston of diameter `d_m` and a rod
    /// of `d_rod_m`: the per-metre (piston, rod) values and their standard errors.
    pub fn split(&self, t: f64, se: f64, d_m: f64, d_rod_m: f64) -> ([f64; 2], [f64; 2]) {
        let s = 1.0 / (self.piston * PI * d_m + self.rod * PI * d_rod_m);
        (
            [self.piston * s * t, self.rod * s * t],
            [self.piston * s * se, self.rod * s * se],
        )
    }
}

/// The split assumption of a ring-sealed campaign, from its `[pump.seal]` table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RingSplit {
    pub damping: Weights,
    pub friction: Weights,
    damping_from_file: bool,
    friction_from_file: bool,
}

impl RingSplit {
    pub fn new(r: &RingSeal) -> Self {
        let (damping, damping_from_file) =
            Weights::of(r.piston_damping_n_s_m2, r.rod.rod_damping_n_s_m2);
        let (friction, friction_from_file) =
            Weights::of(r.piston_friction_n_m, r.rod.rod_friction_n_m);
        RingSplit {
            damping,
            friction,
            damping_from_file,
            friction_from_file,
        }
    }

    /// The assumption in words (calibration.json, calibration.md, report.html).
    pub fn assumption(&self) -> String {
        let say = |what: &str, w: &Weights, file: bool| {
            if file {
                format!(
                    "{what} per metre kept in the campaign file's ratio piston:rod = {}:{}",
                    w.piston, w.rod
                )
            } else {
                format!("{what} per metre equal on the piston ring and the rod seal (the campaign file gives no ratio)")
            }
        };
        format!(
            "one lab geometry identifies only the totals c = c'_p pi D + c'_r pi d and F_c = f'_p pi D + f'_r pi d; {}; {}",
            say("damping", &self.damping, self.damping_from_file),
            say("friction", &self.friction, self.friction_from_file)
        )
    }

    /// The fitted rings from the totals (`friction` is `None` when no Coulomb friction was
    /// accepted: the rings then have none).
    pub fn fit(
        &self,
        damping: (f64, f64),
        friction: Option<(f64, f64)>,
        d_m: f64,
        d_rod_m: f64,
    ) -> RingsFit {
        let (c, c_se) = self.damping.split(damping.0, damping.1, d_m, d_rod_m);
        let (f, f_se) = match friction {
            Some((t, se)) => self.friction.split(t, se, d_m, d_rod_m),
            None => ([0.0; 2], [0.0; 2]),
        };
        RingsFit {
            kind: "rings".into(),
            assumption: self.assumption(),
            piston_circumference_m: PI * d_m,
            rod_circumference_m: PI * d_rod_m,
            total_damping_n_s_m: damping.0,
            total_damping_se: damping.1,
            total_friction_n: friction.map(|x| x.0),
            total_friction_se: friction.map(|x| x.1),
            piston_damping_n_s_m2: c[0],
            piston_damping_se: c_se[0],
            rod_damping_n_s_m2: c[1],
            rod_damping_se: c_se[1],
            piston_friction_n_m: f[0],
            piston_friction_se: f_se[0],
            rod_friction_n_m: f[1],
            rod_friction_se: f_se[1],
        }
    }
}

/// `seal` in calibration.json (ring-sealed campaigns only): the fitted totals, the split
/// assumption and the rings' coefficients per metre with their standard errors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RingsFit {
    /// `"rings"`.
    pub kind: String,
    pub assumption: String,
    /// pi D [m].
    pub piston_circumference_m: f64,
    /// pi d_rod [m].
    pub rod_circumference_m: f64,
    /// The fitted total damping c [N s/m] and its standard error.
    pub total_damping_n_s_m: f64,
    pub total_damping_se: f64,
    /// The fitted Coulomb friction F_c [N] and its standard error (`null` when none was
    /// accepted).
    pub total_friction_n: Option<f64>,
    pub total_friction_se: Option<f64>,
    pub piston_damping_n_s_m2: f64,
    pub piston_damping_se: f64,
    pub rod_damping_n_s_m2: f64,
    pub rod_damping_se: f64,
    pub piston_friction_n_m: f64,
    pub piston_friction_se: f64,
    pub rod_friction_n_m: f64,
    pub rod_friction_se: f64,
}

impl RingsFit {
    /// (key, value with standard error) lines of the fit, for calibration.md and report.html.
    pub fn lines(&self) -> Vec<(&'static str, String)> {
        let v = |x: f64, se: f64, unit: &str| format!("{} {unit}", with_se(x, se));
        let mut l = vec![(
            "total damping c",
            v(self.total_damping_n_s_m, self.total_damping_se, "N s/m"),
        )];
        if let (Some(f), Some(se)) = (self.total_friction_n, self.total_friction_se) {
            l.push(("total Coulomb friction F_c", v(f, se, "N")));
        }
        l.extend([
            (
                "pump.seal.piston_damping_n_s_m2",
                v(
                    self.piston_damping_n_s_m2,
                    self.piston_damping_se,
                    "N s/m^2",
                ),
            ),
            (
                "pump.seal.rod_damping_n_s_m2",
                v(self.rod_damping_n_s_m2, self.rod_damping_se, "N s/m^2"),
            ),
            (
                "pump.seal.piston_friction_n_m",
                v(self.piston_friction_n_m, self.piston_friction_se, "N/m"),
            ),
            (
                "pump.seal.rod_friction_n_m",
                v(self.rod_friction_n_m, self.rod_friction_se, "N/m"),
            ),
        ]);
        l
    }

    /// The `[pump.seal]` rings of this fit.
    pub fn seal(&self) -> RingSeal {
        RingSeal {
            piston_damping_n_s_m2: self.piston_damping_n_s_m2,
            piston_friction_n_m: self.piston_friction_n_m,
            rod: RodSeal {
                rod_damping_n_s_m2: self.rod_damping_n_s_m2,
                rod_friction_n_m: self.rod_friction_n_m,
            },
        }
    }
}

/// The force and leak estimates of a clearance seal's h disagree beyond this many standard
/// errors (compared in the damping, [`ClearanceFit::disagreement_z`]): the seal is not a clean
/// annulus (a finding).
pub const DISAGREEMENT_Z: f64 = 3.0;

/// One estimate of the clearance h and its standard error (`null` where chi^2 is not convex
/// there).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ClearanceEstimate {
    pub clearance_m: f64,
    pub clearance_se_m: Option<f64>,
}

/// `clearance` in calibration.json (clearance-sealed campaigns only,
/// [`super::clearance`]): the fitted clearance h (the damping tied to it), the estimates from
/// the leak alone and from the Couette damping alone and whether they agree, what was held at
/// the campaign file's values, and the laminar check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClearanceFit {
    /// `"clearance"`.
    pub kind: String,
    pub assumption: String,
    /// The fitted radial clearance h [m] (force and leak together) and its standard error.
    pub clearance_m: f64,
    pub clearance_se_m: Option<f64>,
    /// h from the leak alone (the damping free).
    pub leak_estimate: ClearanceEstimate,
    /// h from the Couette damping alone, mu pi D L / (c - c'_r pi d) (`null` when the fitted
    /// c is not above the rod seal's damping).
    pub force_estimate: Option<ClearanceEstimate>,
    /// The force and the leak compared on h, in the damping: |c - c_seal(h_leak)| / sqrt(
    /// se_c^2 + (dc_seal/dh se_h)^2), with c the leak-only fit's damping and c_seal(h) = mu pi
    /// D L / h + c'_r pi d (`null` without the leak estimate's error).
    pub disagreement_z: Option<f64>,
    /// Whether they agree within [`DISAGREEMENT_Z`] standard errors (`false`
    /// also when not compared). Only then is the final damping tied to h (`clearance_m` is
    /// the joint estimate); otherwise `clearance_m` is the leak's and the damping is fitted
    /// free, the part that is not the seal's written as `viscous_damping_n_s_m`.
    pub estimates_agree: bool,
    /// Whether the damping the force attributes to the gap, c - c'_r pi d of the leak-only
    /// fit, is above 2 of its standard errors: otherwise the force cannot see the gap (water
    /// in a 0.1 mm gap gives about 0.1 N s/m) and the force estimate is uninformative, its
    /// error larger than half of it.
    pub couette_resolved: bool,
    /// The fitted total damping c of the leak-only fit [N s/m] and its standard error.
    pub leak_fit_damping_n_s_m: f64,
    pub leak_fit_damping_se: f64,
    /// Held at the campaign file's values: gap length L [m], eccentricity e, the water's
    /// viscosity mu [Pa s] (from `[fluid]`) and the rod seal's damping per metre [N s/m^2].
    pub length_m: f64,
    pub eccentricity: f64,
    pub viscosity_pa_s: f64,
    pub rod_damping_n_s_m2: f64,
    /// pi d_rod [m].
    pub rod_circumference_m: f64,
    /// At the fitted h: the Couette damping mu pi D L / h and the seal's total (with the rod
    /// seal's) [N s/m], and the gap's leakage conductance G [m^3/(s Pa)].
    pub couette_damping_n_s_m: f64,
    pub seal_damping_n_s_m: f64,
    pub leak_conductance_m3_s_pa: f64,
    /// The largest gap Reynolds number over every sample at the fitted h, the limit and
    /// whether the gap flow stayed laminar (below it), where the laws hold.
    pub max_gap_reynolds: f64,
    pub laminar_gap_reynolds: f64,
    pub laminar: bool,
    /// The rod seal's Coulomb friction per metre (the accepted pure Coulomb friction over
    /// pi d; 0 when none or a shaped friction was accepted) and its standard error.
    pub rod_friction_n_m: f64,
    pub rod_friction_se: f64,
    /// Library effects not tried: the leaking chamber law has no fluid inertia and no
    /// cavitation.
    pub excluded_effects: Vec<String>,
    /// The range h was searched on [m] (`CLEARANCE_SEARCH_M`, the upper end at most
    /// `MAX_SEARCH_OVER_BORE` x the bore); a fitted h at either end is flagged.
    #[serde(default)]
    pub search_range_m: (f64, f64),
}

impl ClearanceFit {
    /// The fit from the joint `seal` (its clearance fitted) on a piston of `d_m` and rod of
    /// `d_rod_m`, the joint standard error, the leak and force estimates, the leak-only fit's
    /// damping and the largest gap Reynolds number with its laminar limit.
    pub(crate) fn new(
        (seal, d_m, d_rod_m): (ClearanceSeal, f64, f64),
        (se, leak, force, disagreement_z): (
            Option<f64>,
            ClearanceEstimate,
            Option<ClearanceEstimate>,
            Option<f64>,
        ),
        (c, c_se): (f64, f64),
        (reynolds, limit): (f64, f64),
        (excluded_effects, search_range_m): (Vec<String>, (f64, f64)),
    ) -> Self {
        let total = Seal::Clearance(seal).damping_n_s_m(d_m, d_rod_m);
        ClearanceFit {
            kind: "clearance".into(),
            assumption: format!(
                "the gap length L = {} m, eccentricity e = {}, viscosity {:.4e} Pa s and the rod seal's damping {} N s/m^2 are held at the campaign file's values (one geometry gives G ~ h^3 (1 + 1.5 e^2) / L and c ~ L / h); the clearance h is fitted from the Couette damping and the leak together",
                seal.length_m, seal.eccentricity, seal.viscosity_pa_s, seal.rod.rod_damping_n_s_m2
            ),
            clearance_m: seal.clearance_m,
            clearance_se_m: se,
            leak_estimate: leak,
            force_estimate: force,
            estimates_agree: disagreement_z.is_some_and(|z| z <= DISAGREEMENT_Z),
            disagreement_z,
            couette_resolved: c - seal.rod.damping_n_s_m(d_rod_m) > 2.0 * c_se,
            leak_fit_damping_n_s_m: c,
            leak_fit_damping_se: c_se,
            length_m: seal.length_m,
            eccentricity: seal.eccentricity,
            viscosity_pa_s: seal.viscosity_pa_s,
            rod_damping_n_s_m2: seal.rod.rod_damping_n_s_m2,
            rod_circumference_m: PI * d_rod_m,
            couette_damping_n_s_m: total - seal.rod.damping_n_s_m(d_rod_m),
            seal_damping_n_s_m: total,
            leak_conductance_m3_s_pa: seal.conductance_m3_s_pa(d_m),
            max_gap_reynolds: reynolds,
            laminar_gap_reynolds: limit,
            laminar: reynolds < limit,
            rod_friction_n_m: 0.0,
            rod_friction_se: 0.0,
            excluded_effects,
            search_range_m,
        }
    }

    /// The rod seal's friction from an accepted pure Coulomb friction (value, standard error)
    /// on a rod of `d_rod_m`.
    pub(crate) fn with_rod_friction(mut self, friction: Option<(f64, f64)>, d_rod_m: f64) -> Self {
        if let Some((f, se)) = friction {
            self.rod_friction_n_m = f / (PI * d_rod_m);
            self.rod_friction_se = se / (PI * d_rod_m);
        }
        self
    }

    /// (key, value) lines of the fit, for calibration.md and report.html.
    pub fn lines(&self) -> Vec<(&'static str, String)> {
        let um = |e: &ClearanceEstimate| match e.clearance_se_m {
            Some(se) => format!("{} um", with_se(1e6 * e.clearance_m, 1e6 * se)),
            None => format!("{:.3} um (standard error not defined)", 1e6 * e.clearance_m),
        };
        let joint = ClearanceEstimate {
            clearance_m: self.clearance_m,
            clearance_se_m: self.clearance_se_m,
        };
        vec![
            ("pump.seal.clearance_m (force and leak)", um(&joint)),
            ("clearance from the leak alone", um(&self.leak_estimate)),
            (
                "clearance from the Couette damping alone",
                self.force_estimate
                    .as_ref()
                    .map_or("none (fitted damping not above the rod seal's)".into(), um),
            ),
            (
                "force and leak estimates",
                match (self.estimates_agree, self.disagreement_z) {
                    (true, Some(z)) => format!("agree ({z:.1} standard errors apart)"),
                    (false, Some(z)) => {
                        format!("DISAGREE ({z:.1} standard errors apart): not a clean annulus")
                    }
                    _ => "not compared (an estimate or its error is missing)".into(),
                },
            ),
            (
                "Couette damping resolved by the force",
                if self.couette_resolved {
                    "yes".into()
                } else {
                    format!(
                        "no: the damping beyond the rod seal's, {:.3} N s/m, is below 2 standard errors ({:.3} N s/m; the gap's at h is {:.3} N s/m); h comes from the leak",
                        self.leak_fit_damping_n_s_m - self.rod_damping_n_s_m2 * self.rod_circumference_m,
                        self.leak_fit_damping_se,
                        self.couette_damping_n_s_m
                    )
                },
            ),
            (
                "seal damping at h (Couette + rod)",
                format!(
                    "{:.1} + {:.1} N s/m",
                    self.couette_damping_n_s_m,
                    self.seal_damping_n_s_m - self.couette_damping_n_s_m
                ),
            ),
            (
                "leak conductance G",
                format!("{:.4e} m^3/(s Pa)", self.leak_conductance_m3_s_pa),
            ),
            (
                "largest gap Reynolds number",
                format!(
                    "{:.1} ({} below {})",
                    self.max_gap_reynolds,
                    if self.laminar {
                        "laminar:"
                    } else {
                        "NOT laminar: not"
                    },
                    self.laminar_gap_reynolds
                ),
            ),
            (
                "pump.seal.rod_friction_n_m",
                format!(
                    "{} N/m",
                    with_se(self.rod_friction_n_m, self.rod_friction_se)
                ),
            ),
        ]
    }

    /// The `[pump.seal]` clearance table of this fit.
    pub fn seal(&self) -> ClearanceSeal {
        ClearanceSeal {
            clearance_m: self.clearance_m,
            length_m: self.length_m,
            eccentricity: self.eccentricity,
            viscosity_pa_s: self.viscosity_pa_s,
            rod: RodSeal {
                rod_damping_n_s_m2: self.rod_damping_n_s_m2,
                rod_friction_n_m: self.rod_friction_n_m,
            },
        }
    }
}
