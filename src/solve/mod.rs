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
//! Source: M. Hochbruck, A. Ostermann, J. Schweitzer, Exponential Rosenbrock-type methods,
//! SIAM J. Numer. Anal. 47 (2009) 786-803; for the stick phase, the event-driven treatment of
//! set-valued friction laws (Pfeiffer and Glocker, Multibody Dynamics with Unilateral Contacts,
//! Wiley 1996).

pub mod memory;
pub mod phi;
pub mod stepper;

pub use stepper::{DriveTerms, EnergyLedger, Mode, StepReport, Stepper};
