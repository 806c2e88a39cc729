//! The release pressure's trials without re-integrating what clamps nothing.
//!
//! Within one sweep of the cavitation release pressure ([`super::fit`]'s `search_release`)
//! the coefficients and the friction shape are held, so each run's free filling-chamber
//! pressure along its motion is the same at every trial: only the release pressure it is
//! compared with moves. A chamber clamps where that pressure falls below the release
//! pressure, or while it holds a void (vaporous limit). So the sweep keeps
//! ([`super::linear::ClampSweep`]), per run and
//! block of [`CLAMP_BLOCK`] instants, the lowest free filling pressure
//! ([`lowest_filling_pressure_pa`], the pump's own), and the states with nothing clamped; a
//! trial integrates the pump's law of the voids ([`chamber_states_at`]) only on the stretches
//! that start in a block whose lowest pressure is below the trial's release pressure, until a
//! chamber is no longer clamped (its void collapsed). Everywhere else the states are the
//! unclamped ones. Bit for bit [`chamber_states_at`] on the whole motion: a stretch starts at
//! an unclamped instant with no void (where the step length does not enter the law), and ends
//! at an unclamped instant, after which no void is left
//! (`skipped_release_trials_give_the_full_states_bit_for_bit`). The states are kept and given
//! as the two columns the fit reads (clamped chambers, delivered flow), not as whole states.

use crate::pump::prescribed::{
    chamber_states_at, lowest_filling_pressure_pa, ChamberState, Kinematics,
};
use crate::pump::Pump;

/// The chamber states at the samples as the fit reads them: per sample, the chambers clamped
/// and the delivered flow [m^3/s].
pub(crate) type StateColumns = (Vec<[bool; 2]>, Vec<f64>);

/// [`StateColumns`] of `states`.
pub(crate) fn columns(states: Vec<ChamberState>) -> StateColumns {
    states
        .into_iter()
        .map(|s| (s.clamped, s.delivered_m3_s))
        .unzip()
}

/// Instants per block of [`ClampBlocks`].
pub(crate) const CLAMP_BLOCK: usize = 64;

/// One run's blocks of one sweep (see the module's documentation).
#[derive(Debug, Clone)]
pub(crate) struct ClampBlocks {
    /// The lowest free filling-chamber pressure of each block of [`CLAMP_BLOCK`] instants of
    /// the motion the states are integrated on [Pa, absolute].
    lows: Vec<f64>,
    /// The chambers clamped and the delivered flow at the samples with nothing clamped.
    free: StateColumns,
    /// Without `at` (every instant a sample: the gaseous limit), the instants 0, 1, ...
    every: Vec<usize>,
}

impl ClampBlocks {
    /// The blocks of `motion`, the samples at the instants `at` (every instant when `None`):
    /// `plain` is the pump without cavitation, `with_release(p)` the same pump cavitating at
    /// release pressure `p` [Pa, absolute].
    pub(crate) fn new(
        plain: &Pump,
        with_release: impl Fn(f64) -> Pump,
        (motion, at): (&[Kinematics], Option<&[usize]>),
    ) -> Self {
        let lows: Vec<f64> = motion
            .chunks(CLAMP_BLOCK)
            .map(|c| lowest_filling_pressure_pa(plain, c))
            .collect();
        let every = match at {
            Some(_) => Vec::new(),
            None => (0..motion.len()).collect(),
        };
        // The unclamped states by the pump's own law, at a release pressure that clamps
        // nothing (the lowest filling pressure: a chamber clamps strictly below it).
        let floor = lowest_of(&lows);
        let free = columns(chamber_states_at(
            &with_release(floor),
            motion,
            at.unwrap_or(&every),
        ));
        ClampBlocks { lows, free, every }
    }

    /// The lowest free filling-chamber pressure over the motion [Pa, absolute]: a release
    /// pressure at or below it clamps nothing.
    pub(crate) fn lowest(&self) -> f64 {
        lowest_of(&self.lows)
    }

    /// The states at the samples (`at` as given to [`ClampBlocks::new`]) under `pump`, the
    /// trial's, cavitating at release pressure `p_rel`: [`chamber_states_at`] on the whole
    /// motion, bit for bit, integrated only on the stretches that can clamp; as its
    /// [`StateColumns`].
    pub(crate) fn states(
        &self,
        pump: &Pump,
        (motion, at): (&[Kinematics], Option<&[usize]>),
        p_rel: f64,
    ) -> StateColumns {
        let at = at.unwrap_or(&self.every);
        let mut out = self.free.clone();
        let (n, mut b) = (motion.len(), 0);
        while b < self.lows.len() {
            // A block whose lowest pressure is at or above the release clamps nothing.
            if self.lows[b] >= p_rel || self.lows[b].is_nan() {
                b += 1;
                continue;
            }
            let end = stretch(pump, (motion, at), (b, n), &self.lows, p_rel, &mut out);
            b = end.div_ceil(CLAMP_BLOCK);
        }
        out
    }
}

/// The lowest of the blocks' lowest pressures (NaN blocks aside).
fn lowest_of(lows: &[f64]) -> f64 {
    lows.iter().copied().fold(f64::INFINITY, f64::min)
}

/// Integrate the stretch that starts at block `b` (from the instant before it, unclamped with
/// no void) over the blocks below `p_rel` that follow it, widened until its last instant is
/// unclamped (or the motion ends); its samples' states written into `out`. Returns its end.
fn stretch(
    pump: &Pump,
    (motion, at): (&[Kinematics], &[usize]),
    (b, n): (usize, usize),
    lows: &[f64],
    p_rel: f64,
    out: &mut StateColumns,
) -> usize {
    let s = (b * CLAMP_BLOCK).saturating_sub(1);
    let mut e = ((b + 1) * CLAMP_BLOCK).min(n);
    while e < n && lows[e / CLAMP_BLOCK] < p_rel {
        e = (e + CLAMP_BLOCK).min(n);
    }
    loop {
        let (lo, hi) = (
            at.partition_point(|&i| i < s),
            at.partition_point(|&i| i < e),
        );
        let mut local: Vec<usize> = at[lo..hi].iter().map(|&i| i - s).collect();
        if local.last() != Some(&(e - 1 - s)) {
            local.push(e - 1 - s);
        }
        let states = chamber_states_at(pump, &motion[s..e], &local);
        let open = states.last().is_some_and(|st| st.clamped != [false, false]);
        if !open || e == n {
            for (k, st) in states[..hi - lo].iter().enumerate() {
                out.0[lo + k] = st.clamped;
                out.1[lo + k] = st.delivered_m3_s;
            }
            return e;
        }
        // Still clamped (a void not yet collapsed): twice as long, to a block's end.
        e = (s + 2 * (e - s)).div_ceil(CLAMP_BLOCK) * CLAMP_BLOCK;
        e = e.min(n);
    }
}
