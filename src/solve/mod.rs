//! Time stepping of the piston ODE (report A.13) and of the float-coupled ODE.
//!
//! The equation of motion in a fixed direction s = sign(x') and chamber state is
//!
//! ```text
//! M_s x'' = F(t) - k x + K_s - s gamma_s x'^2 - c x'
//! ```
//!
//! with M_s the piston (plus drive and hose-water) mass, K_s the head, cracking, friction and
//! weight forces of the regime ([`crate::pump::Regime`]), c the viscous (plus drive) damping and
//! k the drive's stiffness (zero for a pure force drive). For the prototype M/c is about 1.1 ms
//! while the forcing varies over seconds: the ODE is stiff and explicit RK4 diverges at the
//! 10-50 ms steps that hours of sea state need.
//!
//! # Method
//! [`stepper::Stepper`] uses the exponential Rosenbrock-Euler method (second order, exact for
//! the linear part at any step): the velocity equation is linearised about the step's start,
//! lambda = -(c + 2 gamma |x'_n|)/M, the applied force is linear between samples and the stiffness
//! force follows the predicted path, and the linear problem is solved exactly with the phi
//! functions ([`phi`]); the position is its exact integral. The head force jumps at x' = 0, so the
//! step finds the instant the velocity reaches zero and then decides, from the force band
//! [K_up, K_down], whether the piston moves on, reverses, or stops (valves shut, incompressible
//! water columns). A stopped piston stays exactly at rest until the linearly varying applied force
//! leaves the band, at an instant solved in closed form: no chatter and no smoothing. End stops
//! are perfectly inelastic: the piston stops at the end of its travel, the impact is counted,
//! and it stays there while the force pushes it into the stop.
//!
//! # Seal friction and cavitation
//! Plain Coulomb friction is a constant of the regime, and the band a resting piston holds is
//! widened by F_c. A Stribeck peak with the ideal sign function widens it by the breakaway
//! F_c + F_s; once moving, friction follows the Stribeck curve and its slope (negative: the
//! piston jumps ahead after breakaway) is in lambda. A regularisation velocity v_r makes
//! friction smooth and zero at rest, so it holds nothing (the piston creeps under a force
//! below the breakaway) and its slope, up to (F_c + F_s)/v_r at rest, is in lambda: the step is
//! exact for that stiff linear part, so it stays stable at any step for any v_r > 0. The
//! clamped chambers of cavitation are decided at each (sub-)step's start from the orifice law,
//! and voids follow the Pump's void law ([`crate::pump::Cavitation::void_after_filling`]):
//! all of the unfilled volume (vaporous), none (gaseous: the pressure floors while the liquid
//! pressure would lie below the release pressure and recovers at once) or a share. Below
//! persistence 1 the instant a void is gone (moving or at rest) is located inside the step (the
//! clamp, and the band it holds at rest, end there); vaporous cavitation keeps its step-start
//! decision.
//!
//! Source: M. Hochbruck, A. Ostermann, J. Schweitzer, Exponential Rosenbrock-type methods,
//! SIAM J. Numer. Anal. 47 (2009) 786-803; for the stick phase, the event-driven treatment of
//! set-valued friction laws (Pfeiffer and Glocker, Multibody Dynamics with Unilateral Contacts,
//! Wiley 1996).

pub mod check;
pub mod integrate;
pub mod memory;
pub(crate) mod moments;
pub mod phi;
pub mod stepper;

pub use integrate::{drive, DriveOptions, Step, StepObserver};
pub use stepper::{DriveTerms, EnergyLedger, Mode, StepReport, Stepper};
