//! A deterministic [`DesignModel`]: the quasi-static pump (no effects) under the report's
//! prescribed sinusoid of stroke S and period T (A.16-A.17). Used for verification, where the
//! optimum is known in closed form: mean flow (A1 + A2) S / T, and the peak rod force of A.17
//! sampled over one cycle (exact at the velocity extremes, which are samples).

use super::problem::{DesignModel, SeaStateMetrics};
use crate::pump::{prescribed, Effects, FluidParams, Heads, Pump, PumpParams};

/// Prescribed sinusoidal motion of one stroke and period: one "sea state", one "realisation".
#[derive(Debug, Clone)]
pub struct SinusoidModel {
    pub base: PumpParams,
    pub fluid: FluidParams,
    pub heads: Heads,
    pub stroke_m: f64,
    pub period_s: f64,
    /// Samples per cycle (even, so that cos(wt) = +-1 are samples).
    pub samples: usize,
}

impl SinusoidModel {
    pub fn new(
        base: PumpParams,
        fluid: FluidParams,
        heads: Heads,
        stroke_m: f64,
        period_s: f64,
    ) -> Self {
        SinusoidModel {
            base,
            fluid,
            heads,
            stroke_m,
            period_s,
            samples: 720,
        }
    }
}

impl DesignModel for SinusoidModel {
    fn base_params(&self) -> &PumpParams {
        &self.base
    }
    fn vapour_pressure_pa(&self) -> f64 {
        self.fluid.vapour_pressure_pa
    }
    fn metrics(&self, params: &PumpParams) -> Vec<SeaStateMetrics> {
        let pump = Pump::new(
            params.clone(),
            self.fluid.clone(),
            self.heads,
            Effects::default(),
        );
        let n = self.samples.max(2);
        let motion: Vec<_> = (0..n)
            .map(|i| {
                let t = self.period_s * i as f64 / n as f64;
                prescribed::sinusoid(self.stroke_m, self.period_s, 0.0, t)
            })
            .collect();
        let samples = prescribed::evaluate(&pump, &motion);
        let peak = samples.iter().map(|s| s.force_n.abs()).fold(0.0, f64::max);
        let p_atm = self.fluid.atmospheric_pressure_pa;
        let pmin = samples
            .iter()
            .map(|s| s.p1_pa.min(s.p2_pa) + p_atm)
            .fold(f64::INFINITY, f64::min);
        let mut flow = (pump.area_upper_m2 + pump.area_lower_m2) * self.stroke_m / self.period_s;
        let mut leakage_share = Vec::new();
        if pump.leak().is_some() {
            // A leaking piston delivers the swept flow less the leak: the means over the
            // cycle's uniform samples (exact trapezoid rule of a periodic series).
            let q = samples.iter().map(|s| s.flow_m3_s).sum::<f64>() / n as f64;
            let leak = samples.iter().map(|s| s.leak_m3_s).sum::<f64>() / n as f64;
            leakage_share.push(leak / (q + leak));
            flow = q;
        }
        let travel = 2.0 * params.half_travel_m();
        vec![SeaStateMetrics {
            weight: 1.0,
            mean_flow_m3_s: vec![flow],
            peak_rod_force_n: vec![peak],
            min_abs_chamber_pressure_pa: vec![pmin],
            impacts_per_hour: vec![if self.stroke_m > travel {
                3600.0 / self.period_s * 2.0
            } else {
                0.0
            }],
            leakage_share,
            violation: None,
        }]
    }
    fn fresh(&self, _seed_offset: u64, _factor: usize) -> Option<Box<dyn DesignModel>> {
        None
    }
}
