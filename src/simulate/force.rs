//! The force-driven run of `simulate`: the one integration loop ([`crate::solve::drive`])
//! with a [`SampleRecorder`] observing every step.

use super::ForceDrivenTotals;
use crate::pump::Pump;
use crate::series::Sample;
use crate::solve::check::swept_m3;
use crate::solve::{self, DriveOptions, DriveTerms, Mode, Step, StepObserver, Stepper};

/// Result of [`run_force_driven`].
pub struct ForceDrivenRun {
    pub samples: Vec<Sample>,
    pub totals: ForceDrivenTotals,
}

/// Solve the force-driven ODE (A.13, with the pump's effects and the drive terms of `opts`)
/// for an applied force sampled every `dt_s` (linear between samples), recording every step.
///
/// Samples: position, velocity and acceleration at the step's end, the applied rod force
/// F - k x - c_drive x' - m_drive x'' as seen by the piston (with radiation memory, less the
/// memory force, and so is the ledger's applied work), chamber pressures of the current
/// regime (at rest: those of the last direction at zero velocity, valves shut), and the mean
/// delivered flow over the step.
pub fn run_force_driven(
    pump: &Pump,
    force_n: &[f64],
    dt_s: f64,
    opts: &DriveOptions,
) -> ForceDrivenRun {
    let mut recorder = SampleRecorder::new(pump, opts.terms, dt_s, force_n.len());
    let st = solve::drive(pump, force_n, dt_s, opts, &mut recorder);
    recorder.finish(&st)
}

/// The observer that records a [`Sample`] at the start and after every step, and sums the
/// run's delivered and leaked volumes and its time at rest.
pub(crate) struct SampleRecorder<'a> {
    pump: &'a Pump,
    terms: DriveTerms,
    dt_s: f64,
    samples: Vec<Sample>,
    delivered: f64,
    leaked: f64,
    stuck: f64,
}

impl<'a> SampleRecorder<'a> {
    /// A recorder for a run of `n_forces` force samples (as many samples).
    pub(crate) fn new(pump: &'a Pump, terms: DriveTerms, dt_s: f64, n_forces: usize) -> Self {
        SampleRecorder {
            pump,
            terms,
            dt_s,
            samples: Vec::with_capacity(n_forces),
            delivered: 0.0,
            leaked: 0.0,
            stuck: 0.0,
        }
    }

    /// The samples and totals, `st` the stepper at the run's end.
    pub(crate) fn finish(self, st: &Stepper) -> ForceDrivenRun {
        // Swept volume from the travel of the recorded path (independent of the solver's
        // accounting): upward travel sweeps A1, downward A2. Exact when reversals fall on
        // steps.
        let areas = self.pump.areas_m2();
        let swept = self.samples.windows(2).fold(0.0, |acc, w| {
            acc + swept_m3(areas, w[0].position_m, w[1].position_m)
        });
        let steps = self.samples.len().saturating_sub(1);
        let energy = st.energy.unwrap_or_default();
        ForceDrivenRun {
            totals: ForceDrivenTotals {
                dt_s: self.dt_s,
                steps,
                end_stop_impacts: st.impacts,
                swept_volume_m3: swept,
                delivered_volume_m3: self.delivered,
                time_at_rest_fraction: self.stuck / (steps as f64 * self.dt_s),
                energy_balance_relative_error: energy.relative_residual(),
                energy,
                leakage_volume_m3: self.leaked,
            },
            samples: self.samples,
        }
    }
}

impl StepObserver for SampleRecorder<'_> {
    fn start(&mut self, st: &Stepper, force_n: f64) {
        let s = sample_of(self.pump, &self.terms, st, force_n, [0.0, 0.0]);
        self.samples.push(s);
    }

    fn step(&mut self, step: &Step) {
        let r = &step.report;
        self.delivered += r.delivered_m3;
        self.leaked += r.leaked_m3;
        self.stuck += r.stuck_s;
        let flows = [r.delivered_m3 / self.dt_s, r.leaked_m3 / self.dt_s];
        let s = sample_of(self.pump, &self.terms, step.stepper, step.force_n, flows);
        self.samples.push(s);
    }
}

/// The sample at the stepper's state; `[flow, leak]` are the step's mean delivered and leaked
/// flows [m^3/s].
fn sample_of(
    pump: &Pump,
    drive: &DriveTerms,
    st: &Stepper,
    f_n: f64,
    [flow, leak]: [f64; 2],
) -> Sample {
    let (v, a, x) = (st.velocity_m_s, st.acceleration_m_s2, st.position_m);
    let regime = pump.regime(st.current_direction(), st.clamped);
    let [p1, p2] = pump.chamber_pressures_pa(&regime, v, a);
    let rod = drive.rod_force_n(f_n, x, v, a);
    let mut components = pump.force_components(&regime, v, a);
    if st.mode == Mode::Stuck {
        // At rest the head and friction forces are reactions: report the balance as "head".
        components = Default::default();
        components.weight_n = pump.ballast_n();
        components.head_n = rod - components.weight_n;
    }
    Sample {
        time_s: st.time_s,
        position_m: x,
        velocity_m_s: v,
        acceleration_m_s2: a,
        force_n: rod,
        p1_pa: p1,
        p2_pa: p2,
        flow_m3_s: flow,
        leak_m3_s: leak,
        components,
        clamped: st.clamped,
    }
}
