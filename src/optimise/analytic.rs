//! A deterministic [`DesignModel`]: the quasi-static pump (no effects) under the report's
//! prescribed sinusoid of stroke S and period T (A.16-A.17). Used for verification, where the
//! optimum is known in closed form: mean flow (A1 + A2) S / T, and the peak rod force of A.17
//! sampled over one cycle (exact at the velocity extremes, which are samples).

use super::design::{Design, FloatShape, SeaStateMetrics};
use super::problem::DesignModel;
use crate::drive::Float;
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

/// A deterministic [`DesignModel`] with a float to size: a heaving cylinder in a regular wave
/// of amplitude `a` and period `T` drives the quasi-static pump of [`SinusoidModel`].
///
/// Quasi-static heave (the wave long against the float's natural period, the float's
/// inertia neglected): the float feels `K (a_e cos wt - z)`, `K = rho g pi r^2` its
/// hydrostatic stiffness ([`Float::stiffness_n_m`]) and `a_e = a cosh(k (h - T_d)) / cosh(k h)`
/// the wave amplitude at its bottom ([`Float::attenuation`]). The pump holds still until that
/// force reaches its head force `F_h = dp (A1 + A2) / 2` (`dp = rho_f g (h_out - h_in)`, each
/// stroke direction taken at the mean chamber area), then follows at `F_h / K` behind the
/// wave. The stroke is `S = 2 (a_e - F_h / K)` (0 when the float cannot lift the head), and
/// the mean flow `(A1 + A2) S / T` exactly (every cycle sweeps both chambers once). The force
/// and pressure statistics are those of [`SinusoidModel`] at this stroke. It is the model
/// problem of `tests/codesign.rs`: with a cost linear in swept and float volume and a flow
/// floor, the optimum is known in closed form (docs/optimise.md).
#[derive(Debug, Clone)]
pub struct FloatSinusoidModel {
    pub pump: SinusoidModel,
    /// The float at its base shape (its density, depth and gravity are used).
    pub float: Float,
    /// Wave amplitude a [m].
    pub wave_amplitude_m: f64,
}

impl FloatSinusoidModel {
    /// The head force F_h = dp (A1 + A2) / 2 [N] of pump `p`.
    pub(crate) fn head_force_n(&self, p: &PumpParams) -> f64 {
        let f = &self.pump.fluid;
        let dp = f.density_kg_m3
            * f.gravity_m_s2
            * (self.pump.heads.outlet_head_m - self.pump.heads.inlet_head_m);
        0.5 * dp * (p.area_upper_m2() + p.area_lower_m2())
    }

    /// The stroke S = 2 (a_e - F_h / K) of pump `p` on a float of `shape` (at least 0) [m].
    pub fn stroke_m(&self, p: &PumpParams, shape: FloatShape) -> f64 {
        let mut fl = self.float.clone();
        fl.radius_m = shape.radius_m;
        fl.draft_m = shape.draft_m;
        let a_e = self.wave_amplitude_m * fl.attenuation(1.0 / self.pump.period_s);
        (2.0 * (a_e - self.head_force_n(p) / fl.stiffness_n_m())).max(0.0)
    }
}

impl DesignModel for FloatSinusoidModel {
    fn base_params(&self) -> &PumpParams {
        &self.pump.base
    }
    fn vapour_pressure_pa(&self) -> f64 {
        self.pump.fluid.vapour_pressure_pa
    }
    fn metrics(&self, params: &PumpParams) -> Vec<SeaStateMetrics> {
        self.design_metrics(&Design {
            pump: params.clone(),
            float: self.base_float(),
        })
    }
    fn base_float(&self) -> Option<FloatShape> {
        Some(FloatShape {
            radius_m: self.float.radius_m,
            draft_m: self.float.draft_m,
        })
    }
    fn design_metrics(&self, design: &Design) -> Vec<SeaStateMetrics> {
        let shape = design
            .float
            .expect("the float model's designs have a float");
        let stroke_m = self.stroke_m(&design.pump, shape);
        let at_stroke = SinusoidModel {
            stroke_m,
            ..self.pump.clone()
        };
        at_stroke.metrics(&design.pump)
    }
    fn fresh(&self, _seed_offset: u64, _factor: usize) -> Option<Box<dyn DesignModel>> {
        None
    }
}
