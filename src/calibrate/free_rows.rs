//! The rows of every sample with no chamber clamped, computed once per run.
//!
//! A row ([`super::model::row_of`]) is the basis pumps' values at the sample: the pump with
//! every coefficient zero (the known part) and one pump per coefficient set to 1 (its column is
//! the difference). With no chamber clamped those values depend on the run's heads, the
//! sample's velocity and acceleration and the fixed pump alone: not on the cavitation (its
//! release pressure enters only a clamped chamber's law, [`crate::pump::Pump::regime`]), nor
//! on the linear coefficients the chamber states are computed with, nor on the inlet hose
//! sensor's law (it differs only during a clamp). Only the two friction columns of the force
//! channel depend on the friction shape. So every fit's unclamped rows (most samples of every
//! channel, at every trial of every inner search) are read from here instead of evaluating the
//! eight basis pumps again; the friction columns at a shape other than the default are still
//! evaluated. The values are the same numbers the pumps give (stored, not re-derived), so a
//! fit is bitwise the same with or without the cache.
//!
//! Memory: 8 values per sample and channel with data (64 bytes), for at most
//! [`FREE_ROWS_MAX_SAMPLES`] samples over the runs of a campaign (in run order; the runs past
//! that evaluate their rows as before).

use super::campaign::Channel;
use super::model::{Basis, FreeRow, FreeRows, FrictionShape, PreparedRun, NCH};
use crate::pump::{FluidParams, PumpParams};
use rayon::prelude::*;
use std::sync::Arc;

/// Most samples (summed over runs) whose unclamped rows are kept: about 170 MB with five
/// channels. A campaign fitted row by row beyond it evaluates the rest as it goes.
pub(crate) const FREE_ROWS_MAX_SAMPLES: usize = 1 << 19;

/// The unclamped rows of `run` with the fixed pump `base` in `fluid`, at the default friction
/// shape, per channel with data (flow has none: its row is the lagged delivered flow).
fn free_rows_of(run: &PreparedRun, base: &PumpParams, fluid: &FluidParams) -> FreeRows {
    let basis = Basis::new(
        base,
        fluid,
        run.data.heads,
        (None, FrictionShape::default()),
    );
    let mut rows: [Vec<FreeRow>; NCH] = Default::default();
    for ch in Channel::ALL {
        if ch == Channel::Flow || run.data.channels[ch.index()].is_none() {
            continue;
        }
        rows[ch.index()] = (0..run.data.time_s.len())
            .map(|i| {
                let (v, a) = (run.velocity_m_s[i], run.acceleration_m_s2[i]);
                basis.free_values(ch, v, a)
            })
            .collect();
    }
    FreeRows { rows }
}

/// Give the runs (in order, while [`FREE_ROWS_MAX_SAMPLES`] allows) their unclamped rows.
pub(crate) fn attach_free_rows(runs: &mut [PreparedRun], base: &PumpParams, fluid: &FluidParams) {
    let mut total = 0usize;
    let keep: Vec<bool> = runs
        .iter()
        .map(|r| {
            total = total.saturating_add(r.data.time_s.len());
            total <= FREE_ROWS_MAX_SAMPLES
        })
        .collect();
    runs.par_iter_mut()
        .zip(keep)
        .filter(|(_, k)| *k)
        .for_each(|(r, _)| r.free_rows = Some(Arc::new(free_rows_of(r, base, fluid))));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibrate::campaign::RunData;
    use crate::calibrate::model::{
        predictions, prepare, row_at, row_of_block, run_state, HoseLaw, Param, NP,
    };
    use crate::pump::prescribed::sinusoid;
    use crate::pump::{Cavitation, Heads};

    /// A run at the lab's heads whose filling chamber cavitates (as it is and with its stored
    /// rows), its pump and fluid, and coefficients with fluid inertia.
    fn lab_run() -> (PreparedRun, PreparedRun, PumpParams, FluidParams, [f64; NP]) {
        let (base, fluid) = (PumpParams::nrc_prototype(), FluidParams::fresh_water(17.0));
        let heads = Heads {
            inlet_head_m: 0.3,
            outlet_head_m: 4.04,
        };
        let t: Vec<f64> = (0..1200).map(|i| i as f64 * 0.01).collect();
        let k: Vec<_> = t.iter().map(|&t| sinusoid(0.24, 3.0, 0.0, t)).collect();
        let mut channels: [Option<Vec<f64>>; NCH] = Default::default();
        for ch in Channel::ALL {
            channels[ch.index()] = Some(vec![0.0; t.len()]);
        }
        let data = RunData {
            name: "t".into(),
            csv: "t.csv".into(),
            period_s: 3.0,
            stroke_m: 0.24,
            heads,
            time_s: t.clone(),
            position_m: k.iter().map(|k| k.position_m).collect(),
            velocity_m_s: k.iter().map(|k| k.velocity_m_s).collect(),
            channels,
            rows: t.len(),
            rows_per_sample: 1,
        };
        let plain = prepare(data, &fluid);
        let mut stored = vec![plain.clone()];
        attach_free_rows(&mut stored, &base, &fluid);
        let mut theta = [0.0; NP];
        theta[Param::Damping.index()] = 1600.0;
        theta[Param::InvC2.index()] = 1.0 / 0.4136f64.powi(2);
        theta[Param::InletLength.index()] = 8.0;
        let stored = stored.pop().expect("one run");
        assert!(stored.free_rows.is_some());
        (plain, stored, base, fluid, theta)
    }

    /// The stored rows are the evaluated ones, bit for bit, whatever the cavitation (none,
    /// vaporous, gaseous, at two release pressures), the friction shape, the inlet hose
    /// sensor's law and the linear coefficients the chamber states come from; clamped samples
    /// (not stored) are evaluated as before. Checked on a run at the lab's heads whose
    /// filling chamber cavitates.
    #[test]
    fn stored_rows_are_the_evaluated_rows_bit_for_bit() {
        let (plain, stored, base, fluid, theta) = lab_run();
        let (stored, t) = (&stored, &plain.data.time_s);
        let shapes = [
            FrictionShape::default(),
            FrictionShape {
                stribeck_velocity_m_s: 0.04,
                regularisation_velocity_m_s: 0.002,
            },
        ];
        let cavitations = [
            None,
            Some(Cavitation::vaporous(70_000.0)),
            Some(Cavitation::gaseous(70_000.0)),
            Some(Cavitation::gaseous(40_000.0)),
        ];
        let mut clamped = 0;
        for (cav, shape) in cavitations.iter().flat_map(|c| shapes.map(|s| (*c, s))) {
            for hose in HoseLaw::ALL {
                let mut st = run_state(&plain, &base, &fluid, &theta, (cav, shape), None);
                st.hose = hose;
                for i in 0..t.len() {
                    clamped += usize::from(st.clamped[i] != [false, false]);
                    for ch in Channel::ALL {
                        for c in [st.clamped[i], [false, false]] {
                            let want = row_at(&plain, &st, ch, i, c);
                            let got = row_at(stored, &st, ch, i, c);
                            let bits =
                                |(k, r): (f64, [f64; NP])| (k.to_bits(), r.map(f64::to_bits));
                            assert_eq!(bits(got), bits(want), "{ch:?} at {i}, {cav:?}, {shape:?}");
                        }
                    }
                }
            }
        }
        assert!(clamped > 100, "only {clamped} clamped samples");
    }

    /// The predictions through the stored rows' column map are the row-by-row ones
    /// (`known + row . theta` from `row_of_block` on the run without stored rows), bit for bit,
    /// with and without cavitation, at the default and another friction shape, under both hose
    /// laws, with every channel's offset, both friction coefficients and the flow-meter gain
    /// in the coefficients.
    #[test]
    fn predictions_are_the_row_by_row_ones_bit_for_bit() {
        let (plain, stored, base, fluid, mut theta) = lab_run();
        for (p, v) in [
            (Param::Friction, 30.0),
            (Param::Stribeck, 12.0),
            (Param::ForceOffset, -3.5),
            (Param::P1Offset, 250.0),
            (Param::PSupplyOffset, -80.0),
            (Param::FlowGain, 1.02),
        ] {
            theta[p.index()] = v;
        }
        let shapes = [
            FrictionShape::default(),
            FrictionShape {
                stribeck_velocity_m_s: 0.04,
                regularisation_velocity_m_s: 0.002,
            },
        ];
        for cav in [None, Some(Cavitation::gaseous(70_000.0))] {
            for (shape, hose) in shapes.iter().flat_map(|s| HoseLaw::ALL.map(|h| (*s, h))) {
                let mut st = run_state(&plain, &base, &fluid, &theta, (cav, shape), None);
                st.hose = hose;
                let used: [bool; NP] = std::array::from_fn(|j| theta[j] != 0.0);
                for ch in Channel::ALL {
                    let want: Vec<u64> = (0..plain.data.time_s.len())
                        .map(|i| {
                            let (known, r) = row_of_block(&plain, &st, (ch, i), &used);
                            let dot = r.iter().zip(&theta).map(|(a, b)| a * b).sum::<f64>();
                            (known + dot).to_bits()
                        })
                        .collect();
                    let got: Vec<u64> = predictions(&stored, &st, ch, &theta)
                        .into_iter()
                        .map(f64::to_bits)
                        .collect();
                    assert_eq!(got, want, "{ch:?}, {cav:?}, {shape:?}, {hose:?}");
                }
            }
        }
    }
}
