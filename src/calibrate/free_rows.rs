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
use super::model::{Basis, FrictionShape, PreparedRun, NCH, PUMP_PARAMS};
use crate::pump::{FluidParams, PumpParams};
use rayon::prelude::*;
use std::sync::Arc;

/// The values of one sample and channel: the zero pump's, then the column of each of
/// [`PUMP_PARAMS`] (its unit pump's value minus the zero pump's).
pub(crate) type FreeRow = [f64; 1 + PUMP_PARAMS.len()];

/// Most samples (summed over runs) whose unclamped rows are kept: about 170 MB with five
/// channels. A campaign fitted row by row beyond it evaluates the rest as it goes.
pub const FREE_ROWS_MAX_SAMPLES: usize = 1 << 19;

/// The unclamped rows of one run, per channel with data (flow has none: its row is the lagged
/// delivered flow).
#[derive(Debug, Default)]
pub struct FreeRows {
    rows: [Vec<FreeRow>; NCH],
}

impl FreeRows {
    /// The rows of `run` with the fixed pump `base` in `fluid`, at the default friction shape.
    fn new(run: &PreparedRun, base: &PumpParams, fluid: &FluidParams) -> Self {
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

    /// The values of channel `ch` at sample `i`, when kept.
    #[inline]
    pub(crate) fn at(&self, ch: Channel, i: usize) -> Option<&FreeRow> {
        self.rows[ch.index()].get(i)
    }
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
        .for_each(|(r, _)| r.free_rows = Some(Arc::new(FreeRows::new(r, base, fluid))));
}
