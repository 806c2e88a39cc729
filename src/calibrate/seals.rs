//! Seal kinds in the calibrator (issue 20 item 4, issue 23 item 5): a campaign whose pump has
//! `[pump.seal] kind = "rings"` is fitted as the lumped model (the total damping c and the
//! Coulomb friction F_c are what one lab geometry identifies), and the totals are then split
//! into the rings' coefficients per metre of seal circumference:
//! c = c'_p pi D + c'_r pi d,  F_c = f'_p pi D + f'_r pi d.
//! The split is an assumption the data cannot check ([`RingSplit`]); it is reported with the
//! coefficients, whose standard errors are the totals' scaled by the same factor.

use super::stats::with_se;
use crate::pump::seal::{RingSeal, RodSeal};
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
