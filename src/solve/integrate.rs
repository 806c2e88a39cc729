//! The one integration loop of the force-driven and float-coupled ODE ([`drive`]): it steps a
//! [`Stepper`] through an applied force sampled every `dt` (linear between samples), runs the
//! radiation-memory states with the piston when the body has them, adds the piston's ballast
//! when asked, and hands every step to a [`StepObserver`]. What a run computes (the samples
//! of `simulate`, the streaming statistics of a study realisation) is an observer; the physics
//! of a step (seal leakage, cavitation, friction, the memory force) is the stepper's and the
//! memory states', so every mode takes the same arithmetic.
//!
//! The shape follows ripgrep's searcher feeding a `Sink` (the loop knows nothing of what is
//! kept) and diffsol's `step()`, which returns what happened in the step (here the
//! [`StepReport`]).

use super::memory::{MemoryStates, StateSpace};
use super::stepper::{DriveTerms, StepReport, Stepper};
use crate::pump::Pump;

/// How a force-driven run is set up: the body the rod drives, its start and what the stepper
/// tracks. One options value replaces the `run_*` / `run_*_memory` suffix family.
///
/// ```
/// use wavepump::solve::{DriveOptions, DriveTerms};
/// let opts = DriveOptions {
///     track_energy: true,
///     ..DriveOptions::default()
/// };
/// assert_eq!(opts.terms, DriveTerms::default());
/// assert!(opts.memory.is_none() && !opts.ballast);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DriveOptions<'a> {
    /// What the drive adds to the piston's equation (zero for a pure rod force).
    pub terms: DriveTerms,
    /// Radiation-memory states running with the piston ([`crate::solve::memory`]); the
    /// applied force the piston sees then excludes the memory force.
    pub memory: Option<&'a StateSpace>,
    /// Start position from mid-stroke [m].
    pub x0_m: f64,
    /// Start velocity [m/s].
    pub v0_m_s: f64,
    /// Integrate the energy ledger ([`crate::solve::EnergyLedger`]; about 3x per step).
    pub track_energy: bool,
    /// Add the piston's weight m_p g ([`Pump::ballast_n`]) to every force sample: the drive's
    /// ballast carries the piston at mid-stroke (a study's wave force is zero-mean).
    pub ballast: bool,
}

/// One step as the loop hands it to an observer.
#[derive(Debug, Clone, Copy)]
pub struct Step<'s, 'p> {
    /// Index j of the step, from force sample j to j + 1.
    pub index: usize,
    /// The stepper at the step's end (state, clamps, ledger).
    pub stepper: &'s Stepper<'p>,
    /// What happened during the step (delivered and leaked volume, time at rest, impacts).
    pub report: StepReport,
    /// The applied force at the step's end as the piston sees it [N]: the force sample (plus
    /// the ballast) less the memory force.
    pub force_n: f64,
}

/// What a run keeps of its steps. The loop calls [`StepObserver::start`] once with the state
/// before the first step, then [`StepObserver::step`] after every step, in order.
pub trait StepObserver {
    /// The state before the first step; `force_n` is the first force sample (plus the
    /// ballast).
    fn start(&mut self, _stepper: &Stepper, _force_n: f64) {}
    /// One step, just taken.
    fn step(&mut self, step: &Step);
}

/// Two observers of one run, called in order.
impl<A: StepObserver, B: StepObserver> StepObserver for (A, B) {
    fn start(&mut self, stepper: &Stepper, force_n: f64) {
        self.0.start(stepper, force_n);
        self.1.start(stepper, force_n);
    }
    fn step(&mut self, step: &Step) {
        self.0.step(step);
        self.1.step(step);
    }
}

/// Integrate the piston (and the memory states of `opts.memory`) through the applied force
/// `force_n`, sampled every `dt_s` and linear between samples, calling `observer` per step;
/// returns the stepper at the end (its impacts and energy ledger). `force_n.len() - 1` steps.
///
/// A new quantity is a new observer (docs/contributing.md); a pair of observers is one:
///
/// ```
/// use wavepump::pump::{Heads, Pump};
/// use wavepump::solve::{self, DriveOptions, Step, StepObserver};
///
/// /// The largest speed reached [m/s].
/// struct PeakSpeed(f64);
/// impl StepObserver for PeakSpeed {
///     fn step(&mut self, step: &Step) {
///         self.0 = self.0.max(step.stepper.velocity_m_s.abs());
///     }
/// }
/// /// The delivered volume [m^3].
/// struct Delivered(f64);
/// impl StepObserver for Delivered {
///     fn step(&mut self, step: &Step) {
///         self.0 += step.report.delivered_m3;
///     }
/// }
/// let pump = Pump::nrc(Heads { inlet_head_m: 0.0, outlet_head_m: 3.0 });
/// // A 3 kN cosine (period 4 s) for 20 s at 10 ms, its ballast added by the loop.
/// let force: Vec<f64> = (0..=2000)
///     .map(|i| 3000.0 * (std::f64::consts::PI * i as f64 * 0.01 / 2.0).cos())
///     .collect();
/// let opts = DriveOptions { ballast: true, ..DriveOptions::default() };
/// let mut both = (PeakSpeed(0.0), Delivered(0.0));
/// let st = solve::drive(&pump, &force, 0.01, &opts, &mut both);
/// let mut alone = Delivered(0.0);
/// solve::drive(&pump, &force, 0.01, &opts, &mut alone);
/// assert_eq!(both.1 .0, alone.0); // the same steps, bit for bit
/// assert!(both.0 .0 > 0.0 && alone.0 > 0.0 && st.time_s > 19.99);
/// ```
pub fn drive<'p>(
    pump: &'p Pump,
    force_n: &[f64],
    dt_s: f64,
    opts: &DriveOptions,
    observer: &mut impl StepObserver,
) -> Stepper<'p> {
    let mut memory = opts.memory.map(|m| MemoryStates::new(m, dt_s));
    let ballast = opts.ballast.then(|| pump.ballast_n());
    // Without ballast the samples pass unchanged (adding 0.0 would turn -0.0 into 0.0).
    let applied = |f: f64| match ballast {
        Some(b) => f + b,
        None => f,
    };
    let mut st = Stepper::new(pump, opts.terms, dt_s, opts.x0_m, opts.v0_m_s);
    if opts.track_energy {
        st.track_energy();
    }
    if let Some(&f) = force_n.first() {
        observer.start(&st, applied(f));
    }
    for (index, w) in force_n.windows(2).enumerate() {
        let (f0, f1) = (applied(w[0]), applied(w[1]));
        let (report, seen) = match memory.as_mut() {
            None => (st.step(f0, f1), f1),
            Some(m) => {
                let r = m.step(&mut st, f0, f1);
                (r, f1 - m.force_n())
            }
        };
        observer.step(&Step {
            index,
            stepper: &st,
            report,
            force_n: seen,
        });
    }
    st
}
