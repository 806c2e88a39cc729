//! Physical consistency of a solution (issue 18): the laws every answer of the force-driven
//! ODE must satisfy, in one place for `simulate`, `study` and `optimise`.
//!
//! * **Resolution of the body** ([`largest_resolving_dt_s`]): a drive's stiffness k on the
//!   moving inertia M = m_p + m + A has the natural period T_n = 2 pi sqrt(M / k). The stepper
//!   solves the damping exactly but takes the stiffness force along the step's predicted path
//!   ([`crate::solve`]), so it needs omega_n dt small: at omega_n dt above about 1.5 the body
//!   chatters between the end stops and reports a flow it cannot deliver (a 145 kg body on
//!   1e6 N/m at dt 0.05 s, omega_n dt 4.2: 18 times its converged flow and 3e4 impacts an
//!   hour); its flow is 1 % off at omega_n dt 1.7 and converged to 4 digits at 0.83, and the
//!   energy balance's residual is 1.7e-3 at 0.53 and below 1e-3 from 0.26 (measured on 1e5
//!   and 1e6 N/m, docs/physics-checks.md). The step must satisfy omega_n dt <=
//!   [`MAX_OMEGA_DT`] = 0.5, dt <= 0.5 sqrt(M / k) = T_n / (4 pi), about 12.6 steps per
//!   natural period: a body it cannot resolve is refused before any
//!   run, with the largest usable step.
//! * **Energy balance** ([`RunCheck::energy_balance_relative_error`]): the work of the applied
//!   force equals the dissipation plus the stored energy ([`EnergyLedger`]) within
//!   [`ENERGY_BALANCE_TOLERANCE`].
//! * **Kinematic bounds**: the stroke used stays within the free travel, and the delivered
//!   volume within the volume the piston's path sweeps, A1 (upward travel) + A2 (downward
//!   travel), with the path sampled at every step (independent of the solver's own sub-step
//!   accounting): a step that hides reversals delivers more than its sampled path sweeps.

use super::EnergyLedger;
use serde::{Deserialize, Serialize};
use std::fmt;

/// Largest relative energy-balance residual a run may have before its answer is refused.
/// The residual measures the step's linearisation error (the orifice law about the step's
/// start, the stiffness along the predicted path): about 1e-6 for the lab cases at their
/// step, up to about 1e-3 in the storm records of the NDBC month at 0.05 s (where the flows
/// are converged), 1e-2 and more where the step does not resolve the forces (a chattering
/// body: 6.6e2; `simulate` with a 1e5 N cosine: 0.19).
pub const ENERGY_BALANCE_TOLERANCE: f64 = 1e-2;

/// Largest relative excess of the delivered volume over the volume swept by the path sampled
/// at every step. A reversal inside a step shortens the sampled path by about a dt^2 / 2 (a
/// the piston's acceleration there): well under 1 % at the default step in waves of 1 s and
/// more, while a chattering body delivers many times its sampled sweep.
pub(crate) const SWEPT_VOLUME_TOLERANCE: f64 = 0.05;

/// Largest omega_n dt the stepper resolves (see the module docs).
pub(crate) const MAX_OMEGA_DT: f64 = 0.5;

/// Relative allowance on the free travel for the stroke used (rounding at the stops).
const TRAVEL_TOLERANCE: f64 = 1e-9;

/// The natural period 2 pi sqrt(M / k) of an inertia `mass_kg` on a stiffness
/// `stiffness_n_m` [s].
pub(crate) fn natural_period_s(mass_kg: f64, stiffness_n_m: f64) -> f64 {
    2.0 * std::f64::consts::PI * (mass_kg / stiffness_n_m).sqrt()
}

/// The largest step that resolves a body of inertia `mass_kg` on a stiffness `stiffness_n_m`:
/// [`MAX_OMEGA_DT`] / omega_n = 0.5 sqrt(M / k) [s]; `None` without stiffness (nothing to
/// resolve).
pub(crate) fn largest_resolving_dt_s(mass_kg: f64, stiffness_n_m: f64) -> Option<f64> {
    (stiffness_n_m > 0.0).then(|| MAX_OMEGA_DT * (mass_kg / stiffness_n_m).sqrt())
}

/// The figures of one run the checks judge.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct RunCheck {
    /// |applied work - sinks| / applied work ([`EnergyLedger::relative_residual`]).
    pub energy_balance_relative_error: f64,
    /// Highest minus lowest piston position [m].
    pub stroke_used_m: f64,
    /// The pump's free travel, cylinder less piston length [m].
    pub free_travel_m: f64,
    /// Volume delivered by the solver [m^3].
    pub delivered_volume_m3: f64,
    /// Volume swept by the path sampled at every step [m^3].
    pub swept_volume_m3: f64,
}

/// What a run violates (the first of energy, stroke, flow).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Violation {
    /// The energy balance is off by this share of the applied work.
    EnergyBalance { relative_error: f64 },
    /// The stroke used exceeds the free travel.
    Stroke { used_m: f64, travel_m: f64 },
    /// The delivered volume exceeds the swept volume.
    Flow { delivered_m3: f64, swept_m3: f64 },
}

impl fmt::Display for Violation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Violation::EnergyBalance { relative_error } => write!(
                f,
                "the energy balance is off by {relative_error:.3e} of the work done (tolerance \
                 {ENERGY_BALANCE_TOLERANCE:e}): the step does not resolve the forces; use a \
                 smaller step or smaller forces"
            ),
            Violation::Stroke { used_m, travel_m } => write!(
                f,
                "the stroke used, {used_m} m, exceeds the free travel {travel_m} m"
            ),
            Violation::Flow {
                delivered_m3,
                swept_m3,
            } => write!(
                f,
                "the delivered volume {delivered_m3:.6e} m^3 exceeds the {swept_m3:.6e} m^3 the \
                 piston's path sweeps (A1 up + A2 down, sampled every step; tolerance {} %): the \
                 step does not resolve the motion; use a smaller step",
                100.0 * SWEPT_VOLUME_TOLERANCE
            ),
        }
    }
}

impl RunCheck {
    /// The check of a run with the energy `ledger` and the other figures.
    pub fn new(
        ledger: &EnergyLedger,
        stroke_used_m: f64,
        free_travel_m: f64,
        delivered_volume_m3: f64,
        swept_volume_m3: f64,
    ) -> Self {
        RunCheck {
            energy_balance_relative_error: ledger.relative_residual(),
            stroke_used_m,
            free_travel_m,
            delivered_volume_m3,
            swept_volume_m3,
        }
    }

    /// The check of a run whose motion is prescribed (no kinematics to judge): its energy
    /// balance only.
    pub(crate) fn energy_only(energy_balance_relative_error: f64) -> Self {
        RunCheck {
            energy_balance_relative_error,
            ..Default::default()
        }
    }

    /// The first law the run violates, `None` when it passes. A non-finite figure fails.
    pub fn violation(&self) -> Option<Violation> {
        let e = self.energy_balance_relative_error;
        if !(e <= ENERGY_BALANCE_TOLERANCE) {
            return Some(Violation::EnergyBalance { relative_error: e });
        }
        if !(self.stroke_used_m <= self.free_travel_m * (1.0 + TRAVEL_TOLERANCE)) {
            return Some(Violation::Stroke {
                used_m: self.stroke_used_m,
                travel_m: self.free_travel_m,
            });
        }
        let bound = self.swept_volume_m3 * (1.0 + SWEPT_VOLUME_TOLERANCE);
        if !(self.delivered_volume_m3 <= bound) {
            return Some(Violation::Flow {
                delivered_m3: self.delivered_volume_m3,
                swept_m3: self.swept_volume_m3,
            });
        }
        None
    }
}

/// Swept volume of the step from `x0_m` to `x1_m` with the areas [A1, A2]: upward travel
/// sweeps A1, downward A2 [m^3].
#[inline]
pub(crate) fn swept_m3(areas_m2: [f64; 2], x0_m: f64, x1_m: f64) -> f64 {
    let dx = x1_m - x0_m;
    if dx > 0.0 {
        areas_m2[0] * dx
    } else {
        -areas_m2[1] * dx
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_largest_step_is_a_share_of_the_natural_period() {
        // M = 145 kg on k = 1e6 N/m: T_n = 2 pi sqrt(M/k) = 0.07566 s, omega_n = 83.05 rad/s.
        let period = natural_period_s(145.0, 1e6);
        assert!((period - 0.075_659).abs() < 1e-6);
        let dt = largest_resolving_dt_s(145.0, 1e6).unwrap();
        assert!((dt * 2.0 * std::f64::consts::PI / period - MAX_OMEGA_DT).abs() < 1e-12);
        assert_eq!(largest_resolving_dt_s(145.0, 0.0), None);
    }

    #[test]
    fn each_law_fails_alone_and_non_finite_figures_fail() {
        let ok = RunCheck {
            energy_balance_relative_error: 1e-6,
            stroke_used_m: 0.4,
            free_travel_m: 0.43,
            delivered_volume_m3: 1.0,
            swept_volume_m3: 1.0,
        };
        assert_eq!(ok.violation(), None);
        let energy = RunCheck {
            energy_balance_relative_error: 2e-2,
            ..ok
        };
        assert!(matches!(
            energy.violation(),
            Some(Violation::EnergyBalance { .. })
        ));
        let stroke = RunCheck {
            stroke_used_m: 0.44,
            ..ok
        };
        assert!(matches!(stroke.violation(), Some(Violation::Stroke { .. })));
        let flow = RunCheck {
            delivered_volume_m3: 1.06,
            ..ok
        };
        assert!(matches!(flow.violation(), Some(Violation::Flow { .. })));
        let nan = RunCheck {
            delivered_volume_m3: f64::NAN,
            ..ok
        };
        assert!(nan.violation().is_some());
    }
}
