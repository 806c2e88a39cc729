//! Virtual campaigns: the NRC prototype (C_orifice 0.4136, c_visc 1600 N s/m) driven through
//! the report's test matrix with chosen hidden effects and realistic sensor noise, written as a
//! campaign file plus one CSV per run (`wavepump synth-campaign`).
//!
//! Hidden effects are the library's (by the same names and keys as `calibrate` reports) plus
//! two outside it, for testing that the calibration notices what it cannot explain:
//! `binding` (a position-dependent binding force F_b exp(-((x - x_b)/w)^2) sign(x')) and
//! `cubic_friction` (k x'^3).

use super::campaign::{CampaignFile, RunSection};
use super::library::LibraryEffect;
use super::model::{first_order_lag, HoseLaw};
use crate::config::sections::{EffectsSection, FluidSection, PumpSection};
use crate::config::PumpEntry;
use crate::error::{Error, Result};
use crate::pump::prescribed::{evaluate, sinusoid};
use crate::pump::{
    Cavitation, CoulombFriction, Direction, Effects, FluidInertia, FluidParams, Heads, Pump,
    PumpParams, ValveCracking,
};
use crate::report::{ensure_dir, write_atomic, write_json_atomic};
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Sensor noise of a virtual campaign.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum NoiseLevel {
    /// Report-like sensors (see [`SensorNoise::realistic`]).
    Realistic,
    /// Exact samples.
    None,
}

/// Sensor noise: Gaussian standard deviations and quantisation steps (SI).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SensorNoise {
    pub position_sigma_m: f64,
    pub position_step_m: f64,
    /// Tachometer gain error bound (uniform +-, per run) and noise as a share of the peak.
    pub tachometer_gain_error: f64,
    pub tachometer_noise: f64,
    pub force_sigma_n: f64,
    pub force_step_n: f64,
    pub pressure_sigma_pa: f64,
    pub pressure_step_pa: f64,
    pub flow_sigma_m3_s: f64,
    pub flow_step_m3_s: f64,
}

impl SensorNoise {
    /// Potentiometer +-0.05 in read to 0.1 mm, tachometer +-3 %, load cell ~4 N noise read to
    /// 0.5 N, diaphragm pressure sensors ~0.25 kPa noise read to 0.1 kPa, paddle-wheel flow
    /// meter ~3 mL/s noise.
    pub fn realistic() -> Self {
        SensorNoise {
            position_sigma_m: 5e-5,
            position_step_m: 1e-4,
            tachometer_gain_error: 0.03,
            tachometer_noise: 0.005,
            force_sigma_n: 4.0,
            force_step_n: 0.5,
            pressure_sigma_pa: 250.0,
            pressure_step_pa: 100.0,
            flow_sigma_m3_s: 3e-6,
            flow_step_m3_s: 1e-6,
        }
    }

    pub fn none() -> Self {
        SensorNoise {
            position_sigma_m: 0.0,
            position_step_m: 0.0,
            tachometer_gain_error: 0.0,
            tachometer_noise: 0.0,
            force_sigma_n: 0.0,
            force_step_n: 0.0,
            pressure_sigma_pa: 0.0,
            pressure_step_pa: 0.0,
            flow_sigma_m3_s: 0.0,
            flow_step_m3_s: 0.0,
        }
    }
}

/// Position-dependent binding (outside the library).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Binding {
    pub force_n: f64,
    pub position_m: f64,
    pub width_m: f64,
}

/// The hidden truth of a virtual campaign.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct HiddenEffects {
    pub pump_effects: Effects,
    pub force_offset_n: f64,
    /// p1, p2, p_supply, p_main_out offsets [Pa].
    pub pressure_offsets_pa: [f64; 4],
    /// (gain, time constant [s]).
    pub flowmeter: Option<(f64, f64)>,
    pub binding: Option<Binding>,
    pub cubic_friction_n_s3_m3: Option<f64>,
    /// Outside the library: position spring k (x - x_mid) [N/m].
    pub spring_n_m: Option<f64>,
    /// Outside the library: velocity-squared seal friction k x'|x'| [N s^2/m^2].
    pub quadratic_friction_n_s2_m2: Option<f64>,
    /// Outside the library: stroke-end cushioning, damping c x' ramping in linearly over the
    /// last `width_m` of travel at each end ((damping [N s/m], width [m])).
    pub cushioning: Option<(f64, f64)>,
}

/// A hidden effect of `--effect NAME:key=value,...`: the library's effects by their
/// `synth-campaign` names ([`super::library::EffectSpec::synth_name`]) and keys, and those
/// outside the library.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum HiddenEffect {
    Library(LibraryEffect),
    Binding,
    CubicFriction,
    Spring,
    QuadraticFriction,
    Cushioning,
}

/// The effects outside the library, with their names.
const OUTSIDE: [(HiddenEffect, &str); 5] = [
    (HiddenEffect::Binding, "binding"),
    (HiddenEffect::CubicFriction, "cubic_friction"),
    (HiddenEffect::Spring, "spring"),
    (HiddenEffect::QuadraticFriction, "quadratic_friction"),
    (HiddenEffect::Cushioning, "cushioning"),
];

impl HiddenEffect {
    /// Every hidden effect: the library's that have a `synth-campaign` name of their own
    /// (the Stribeck form is hidden as `coulomb_friction`), then the outside ones.
    fn all() -> Vec<HiddenEffect> {
        let library = LibraryEffect::ALL
            .into_iter()
            .filter(|e| e.spec().synth_name == e.name())
            .map(HiddenEffect::Library);
        library.chain(OUTSIDE.map(|(e, _)| e)).collect()
    }

    fn name(self) -> &'static str {
        match self {
            HiddenEffect::Library(e) => e.spec().synth_name,
            other => OUTSIDE
                .iter()
                .find(|(e, _)| *e == other)
                .map_or("", |(_, n)| n),
        }
    }

    fn from_name(name: &str) -> Option<Self> {
        Self::all().into_iter().find(|e| e.name() == name)
    }

    /// The keys the effect takes, each with its default.
    fn keys(self) -> &'static [(&'static str, f64)] {
        match self {
            HiddenEffect::Library(LibraryEffect::FluidInertia) => {
                &[("inlet_hose_length_m", 0.0), ("outlet_hose_length_m", 0.0)]
            }
            HiddenEffect::Library(
                LibraryEffect::CoulombFriction | LibraryEffect::StribeckFriction,
            ) => &[
                ("force_n", 30.0),
                ("stribeck_force_n", 0.0),
                ("stribeck_velocity_m_s", 0.0),
                ("regularisation_velocity_m_s", 0.0),
            ],
            HiddenEffect::Library(LibraryEffect::ValveCracking) => {
                &[("cracking_pressure_pa", 7000.0)]
            }
            HiddenEffect::Library(LibraryEffect::Cavitation) => {
                &[("release_pressure_pa", 65000.0), ("void_persistence", 1.0)]
            }
            HiddenEffect::Library(LibraryEffect::ForceOffset) => &[("offset_n", 15.0)],
            HiddenEffect::Library(LibraryEffect::Flowmeter) => {
                &[("gain", 1.1), ("time_constant_s", 0.4)]
            }
            HiddenEffect::Library(LibraryEffect::PressureOffset) => &[
                ("p1_pa", 0.0),
                ("p2_pa", 0.0),
                ("p_supply_pa", 0.0),
                ("p_main_out_pa", 0.0),
            ],
            HiddenEffect::Binding => &[("force_n", 60.0), ("position_m", 0.05), ("width_m", 0.02)],
            HiddenEffect::CubicFriction => &[("coefficient_n_s3_m3", 20000.0)],
            HiddenEffect::Spring => &[("stiffness_n_m", 300.0)],
            HiddenEffect::QuadraticFriction => &[("coefficient_n_s2_m2", 300.0)],
            HiddenEffect::Cushioning => &[("damping_n_s_m", 3000.0), ("width_m", 0.02)],
        }
    }

    /// Set the effect in `h`; `g` gives a key's value (given or default); `none_given` when
    /// no key was given (fluid inertia and pressure offsets then take their own defaults).
    fn apply(self, h: &mut HiddenEffects, g: impl Fn(&str) -> f64, none_given: bool) {
        let e = &mut h.pump_effects;
        match self {
            HiddenEffect::Library(LibraryEffect::FluidInertia) => {
                let (li, lo) = if none_given {
                    (3.0, 5.0)
                } else {
                    (g("inlet_hose_length_m"), g("outlet_hose_length_m"))
                };
                e.fluid_inertia = Some(FluidInertia {
                    inlet_hose_length_m: li,
                    outlet_hose_length_m: lo,
                })
            }
            HiddenEffect::Library(
                LibraryEffect::CoulombFriction | LibraryEffect::StribeckFriction,
            ) => {
                e.coulomb_friction = Some(CoulombFriction {
                    force_n: g("force_n"),
                    stribeck_force_n: g("stribeck_force_n"),
                    stribeck_velocity_m_s: g("stribeck_velocity_m_s"),
                    regularisation_velocity_m_s: g("regularisation_velocity_m_s"),
                })
            }
            HiddenEffect::Library(LibraryEffect::ValveCracking) => {
                e.valve_cracking = Some(ValveCracking {
                    cracking_pressure_pa: g("cracking_pressure_pa"),
                })
            }
            HiddenEffect::Library(LibraryEffect::Cavitation) => {
                e.cavitation = Some(Cavitation {
                    release_pressure_pa: g("release_pressure_pa"),
                    void_persistence: g("void_persistence"),
                })
            }
            HiddenEffect::Library(LibraryEffect::ForceOffset) => h.force_offset_n = g("offset_n"),
            HiddenEffect::Library(LibraryEffect::Flowmeter) => {
                h.flowmeter = Some((g("gain"), g("time_constant_s")))
            }
            HiddenEffect::Library(LibraryEffect::PressureOffset) => {
                h.pressure_offsets_pa = if none_given {
                    [1500.0, -1200.0, 800.0, -600.0]
                } else {
                    [g("p1_pa"), g("p2_pa"), g("p_supply_pa"), g("p_main_out_pa")]
                }
            }
            HiddenEffect::Binding => {
                h.binding = Some(Binding {
                    force_n: g("force_n"),
                    position_m: g("position_m"),
                    width_m: g("width_m"),
                })
            }
            HiddenEffect::CubicFriction => {
                h.cubic_friction_n_s3_m3 = Some(g("coefficient_n_s3_m3"))
            }
            HiddenEffect::Spring => h.spring_n_m = Some(g("stiffness_n_m")),
            HiddenEffect::QuadraticFriction => {
                h.quadratic_friction_n_s2_m2 = Some(g("coefficient_n_s2_m2"))
            }
            HiddenEffect::Cushioning => h.cushioning = Some((g("damping_n_s_m"), g("width_m"))),
        }
    }
}

/// Names accepted by `--effect`, in the order of [`HiddenEffect::all`].
pub fn effect_names() -> Vec<&'static str> {
    HiddenEffect::all()
        .into_iter()
        .map(HiddenEffect::name)
        .collect()
}

/// The `key=value,...` list of an `--effect` spec: finite numbers, each key once.
fn parse_key_values(
    rest: &str,
    bad: impl Fn(String) -> Error,
) -> Result<std::collections::BTreeMap<String, f64>> {
    let mut kv = std::collections::BTreeMap::new();
    for part in rest.split(',').filter(|p| !p.trim().is_empty()) {
        let (k, v) = part
            .split_once('=')
            .ok_or_else(|| bad(format!("`{part}` is not key=value")))?;
        let v: f64 = v
            .trim()
            .parse()
            .map_err(|_| bad(format!("`{v}` is not a number")))?;
        if !v.is_finite() {
            return Err(bad(format!("`{k}` must be finite")));
        }
        if kv.insert(k.trim().to_string(), v).is_some() {
            return Err(bad(format!("`{}` is given twice", k.trim())));
        }
    }
    Ok(kv)
}

impl HiddenEffects {
    /// Add an effect from `NAME:key=value,...` (keys as in the calibration report).
    pub fn add(&mut self, spec: &str) -> Result<()> {
        let bad = |reason: String| Error::model(format!("--effect {spec}"), reason);
        let (name, rest) = spec.split_once(':').unwrap_or((spec, ""));
        let kv = parse_key_values(rest, bad)?;
        let effect = HiddenEffect::from_name(name).ok_or_else(|| {
            bad(format!(
                "unknown effect `{name}` (known: {})",
                effect_names().join(", ")
            ))
        })?;
        let allowed = effect.keys();
        for k in kv.keys() {
            if !allowed.iter().any(|(a, _)| a == k) {
                return Err(bad(format!(
                    "unknown key `{k}` for `{name}` (keys: {})",
                    allowed.iter().map(|a| a.0).collect::<Vec<_>>().join(", ")
                )));
            }
        }
        let g = |k: &str| {
            kv.get(k)
                .copied()
                .unwrap_or_else(|| allowed.iter().find(|a| a.0 == k).map_or(0.0, |a| a.1))
        };
        effect.apply(self, g, kv.is_empty());
        Ok(())
    }
}

/// One run of the plan.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RunPlan {
    pub outlet_head_m: f64,
    pub period_s: f64,
}

/// The report's flow-test matrix (Table 3): head 0.64 m at periods 3-20 s, 4.04 m at 4-14 s,
/// 9.13 m at 5 s; 240 mm stroke.
pub fn report_matrix() -> Vec<RunPlan> {
    let mut v = Vec::new();
    for t in [3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 14.0, 20.0] {
        v.push(RunPlan {
            outlet_head_m: 0.64,
            period_s: t,
        });
    }
    for t in [4.0, 6.0, 8.0, 10.0, 14.0] {
        v.push(RunPlan {
            outlet_head_m: 4.04,
            period_s: t,
        });
    }
    v.push(RunPlan {
        outlet_head_m: 9.13,
        period_s: 5.0,
    });
    v
}

/// The report's full-stroke (240 mm) flow tests (Table 3) as 20 runs: head 0.64 m at the
/// twelve periods 3, 4, 5, 6, 7, 8, 9, 10, 12, 14, 16, 20 s and 4.04 m at the eight periods
/// 4, 5, 6, 7, 8, 9, 12, 14 s (the single 9.13 m test and the reduced strokes at 0.64 m are
/// left out: a [`RunPlan`] has the campaign's one stroke).
pub fn report_matrix_20() -> Vec<RunPlan> {
    let low = [
        3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 12.0, 14.0, 16.0, 20.0,
    ];
    let mid = [4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 12.0, 14.0];
    let plan = |outlet_head_m: f64| {
        move |&period_s: &f64| RunPlan {
            outlet_head_m,
            period_s,
        }
    };
    low.iter()
        .map(plan(0.64))
        .chain(mid.iter().map(plan(4.04)))
        .collect()
}

/// A run matrix of `synth-campaign --matrix`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RunMatrix {
    /// [`report_matrix`]: 14 runs over the three heads (the default).
    Report14,
    /// [`report_matrix_20`]: the 20 full-stroke runs of Table 3 at the two lower heads.
    Report20,
}

impl RunMatrix {
    pub fn runs(self) -> Vec<RunPlan> {
        match self {
            RunMatrix::Report14 => report_matrix(),
            RunMatrix::Report20 => report_matrix_20(),
        }
    }
}

/// Options of a virtual campaign.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SynthOptions {
    pub name: String,
    pub seed: u64,
    pub noise: NoiseLevel,
    pub hidden: HiddenEffects,
    pub runs: Vec<RunPlan>,
    pub cycles: f64,
    pub sample_rate_hz: f64,
    pub stroke_m: f64,
    pub inlet_head_m: f64,
    /// Truth is computed this many times finer than the samples, then decimated.
    pub oversample: usize,
    /// Pump of the campaign (default: the NRC prototype).
    pub params: PumpParams,
    /// Write `orifice_coefficient` / `viscous_damping_n_s_m` into `[pump]` (held fixed).
    pub give_orifice_coefficient: bool,
    pub give_viscous_damping: bool,
    /// Phase of the motion at the first sample [rad] (0 = mid-stroke moving up).
    pub start_phase_rad: f64,
    /// Mid-stroke position in the position reading [m].
    pub mid_offset_m: f64,
    /// Time stamps jittered uniformly by +- this [s] (must stay below half a sample step).
    pub time_jitter_s: f64,
    /// Gaussian sensor noise multiplied by this (quantisation steps unchanged).
    pub noise_scale: f64,
    /// Optional CSV columns written (of `flow_m3_s, p_supply_pa, p_lower_out_pa,
    /// p_upper_out_pa, p_main_out_pa`).
    pub columns: Vec<String>,
    /// The actuator's departure from the commanded sinusoid (a lab rig's servo): none by
    /// default.
    pub actuator: Actuator,
}

/// How the actuator departs from the commanded sinusoid x0 + a0 sin(w t): a third harmonic
/// h3 a0 sin(3 w t + phi3) and a slow creep of the mid-stroke at a constant rate.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Actuator {
    /// Amplitude of the third harmonic as a share of the fundamental's (0.02 = 2 %).
    pub third_harmonic: f64,
    /// Its phase [rad].
    pub third_harmonic_phase_rad: f64,
    /// Drift of the mid-stroke [m/s] (1e-5: 2 mm over a 200 s run).
    pub creep_m_s: f64,
    /// The inlet hose's pressure sensor shows the acceleration head of the column moving with
    /// the piston even while the filling chamber is clamped (cavitating); otherwise (the pump
    /// model's law, `Pump::hose_pressures_pa`) only the static head then.
    pub hose_follows_column: bool,
}

impl Actuator {
    /// The actuator's motion at `time_s` for a commanded stroke and period (`time_s` from
    /// the run's start, `phase_time_s` the commanded sinusoid's time).
    fn motion(
        &self,
        stroke_m: f64,
        period_s: f64,
        time_s: f64,
        phase_time_s: f64,
    ) -> crate::pump::prescribed::Kinematics {
        let mut k = sinusoid(stroke_m, period_s, 0.0, phase_time_s);
        let a3 = self.third_harmonic * 0.5 * stroke_m;
        let w3 = 3.0 * 2.0 * std::f64::consts::PI / period_s;
        let (s, c) = (w3 * phase_time_s + self.third_harmonic_phase_rad).sin_cos();
        k.time_s = time_s;
        k.position_m += a3 * s + self.creep_m_s * time_s;
        k.velocity_m_s += a3 * w3 * c + self.creep_m_s;
        k.acceleration_m_s2 -= a3 * w3 * w3 * s;
        k
    }
}

/// The optional CSV columns, in file order.
pub const OPTIONAL_COLUMNS: [&str; 5] = [
    "flow_m3_s",
    "p_supply_pa",
    "p_lower_out_pa",
    "p_upper_out_pa",
    "p_main_out_pa",
];

impl Default for SynthOptions {
    fn default() -> Self {
        SynthOptions {
            name: "virtual-nrc".into(),
            seed: 1,
            noise: NoiseLevel::Realistic,
            hidden: HiddenEffects::default(),
            runs: report_matrix(),
            cycles: 5.0,
            sample_rate_hz: 100.0,
            stroke_m: 0.24,
            inlet_head_m: 0.3,
            oversample: 4,
            params: PumpParams::nrc_prototype(),
            give_orifice_coefficient: false,
            give_viscous_damping: false,
            start_phase_rad: 0.0,
            mid_offset_m: 0.0,
            time_jitter_s: 0.0,
            noise_scale: 1.0,
            columns: OPTIONAL_COLUMNS.iter().map(|c| c.to_string()).collect(),
            actuator: Actuator::default(),
        }
    }
}

fn quantise(v: f64, step: f64) -> f64 {
    if step > 0.0 {
        (v / step).round() * step
    } else {
        v
    }
}

fn run_name(p: &RunPlan, stroke: f64, k: usize) -> String {
    format!(
        "Flow_H{:.2}_T{}_S{:.0}_{:03}",
        p.outlet_head_m,
        p.period_s,
        stroke * 1000.0,
        k + 1
    )
}

impl SensorNoise {
    /// The noise of `opts`: its level, the Gaussian parts scaled by `noise_scale`.
    fn of(opts: &SynthOptions) -> Self {
        let mut noise = match opts.noise {
            NoiseLevel::Realistic => SensorNoise::realistic(),
            NoiseLevel::None => SensorNoise::none(),
        };
        noise.position_sigma_m *= opts.noise_scale;
        noise.tachometer_noise *= opts.noise_scale;
        noise.force_sigma_n *= opts.noise_scale;
        noise.pressure_sigma_pa *= opts.noise_scale;
        noise.flow_sigma_m3_s *= opts.noise_scale;
        noise
    }
}

impl HiddenEffects {
    /// The rod force of the effects outside the pump model (load-cell offset, binding, cubic
    /// and quadratic friction, spring, cushioning) at position `x`, velocity `v`.
    fn extra_force_n(&self, x: f64, v: f64, stroke_m: f64) -> f64 {
        let sgn = if v >= 0.0 { 1.0 } else { -1.0 };
        let mut force = self.force_offset_n;
        if let Some(b) = self.binding {
            force += b.force_n * (-((x - b.position_m) / b.width_m).powi(2)).exp() * sgn;
        }
        if let Some(c) = self.cubic_friction_n_s3_m3 {
            force += c * v * v * v;
        }
        if let Some(k) = self.spring_n_m {
            force += k * x;
        }
        if let Some(k) = self.quadratic_friction_n_s2_m2 {
            force += k * v * v.abs();
        }
        if let Some((c, w)) = self.cushioning {
            let edge = 0.5 * stroke_m - w;
            force += c * v * ((x.abs() - edge) / w.max(1e-9)).clamp(0.0, 1.0);
        }
        force
    }
}

/// The seeded random streams of a campaign: one ChaCha8 stream, drawn in run order.
struct Draws {
    rng: rand_chacha::ChaCha8Rng,
    std_normal: Normal<f64>,
}

impl Draws {
    /// Uniform on [-1, 1).
    fn symmetric(&mut self) -> f64 {
        2.0 * self.rng.random::<f64>() - 1.0
    }

    /// Gaussian of standard deviation `sigma`.
    fn normal(&mut self, sigma: f64) -> f64 {
        sigma * self.std_normal.sample(&mut self.rng)
    }
}

/// The fine time grid of one run: sample instants (jittered after the first), each step cut
/// into `oversample` equal parts; returns the motion at each fine instant.
fn fine_motion(
    plan: &RunPlan,
    opts: &SynthOptions,
    draws: &mut Draws,
) -> Vec<crate::pump::prescribed::Kinematics> {
    let dt = 1.0 / opts.sample_rate_hz;
    let n_coarse = (opts.cycles * plan.period_s / dt).round() as usize + 1;
    let jit = opts.time_jitter_s.clamp(0.0, 0.45 * dt);
    let t_coarse: Vec<f64> = (0..n_coarse)
        .map(|i| {
            let j = if jit > 0.0 && i > 0 {
                jit * draws.symmetric()
            } else {
                0.0
            };
            i as f64 * dt + j
        })
        .collect();
    let os = opts.oversample.max(1);
    let n_fine = (n_coarse - 1) * os + 1;
    let t0_phase = opts.start_phase_rad * plan.period_s / (2.0 * std::f64::consts::PI);
    (0..n_fine)
        .map(|i| {
            let (c, f) = (i / os, i % os);
            let t = if f == 0 {
                t_coarse[c]
            } else {
                t_coarse[c] + (t_coarse[c + 1] - t_coarse[c]) * f as f64 / os as f64
            };
            opts.actuator
                .motion(opts.stroke_m, plan.period_s, t, t + t0_phase)
        })
        .collect()
}

/// The CSV text of one run: the pump driven through the plan's motion, the hidden effects
/// added, read by noisy, quantised sensors, decimated to the sample rate.
fn run_csv(
    pump: &Pump,
    plan: &RunPlan,
    opts: &SynthOptions,
    noise: &SensorNoise,
    draws: &mut Draws,
) -> String {
    let h = &opts.hidden;
    let motion = fine_motion(plan, opts, draws);
    let samples = evaluate(pump, &motion);
    let t_fine: Vec<f64> = samples.iter().map(|s| s.time_s).collect();
    let q_fine: Vec<f64> = samples.iter().map(|s| s.flow_m3_s).collect();
    let q_meter = match h.flowmeter {
        Some((gain, tau)) => first_order_lag(&t_fine, &q_fine, tau)
            .into_iter()
            .map(|q| gain * q)
            .collect(),
        None => q_fine,
    };
    let tach_gain = 1.0 + noise.tachometer_gain_error * draws.symmetric();
    let v_peak = 0.5 * opts.stroke_m * 2.0 * std::f64::consts::PI / plan.period_s;
    let keep: Vec<bool> = OPTIONAL_COLUMNS
        .iter()
        .map(|c| opts.columns.iter().any(|k| k == c))
        .collect();
    let mut csv = csv_header(&keep);
    let off = h.pressure_offsets_pa;
    let pressure = |p: f64, draws: &mut Draws| {
        quantise(
            p + draws.normal(noise.pressure_sigma_pa),
            noise.pressure_step_pa,
        )
    };
    for i in (0..samples.len()).step_by(opts.oversample.max(1)) {
        let s = &samples[i];
        let (v, a, x) = (s.velocity_m_s, s.acceleration_m_s2, s.position_m);
        let force = s.force_n + h.extra_force_n(x, v, opts.stroke_m);
        let regime = pump.regime(Direction::of_velocity(v), s.clamped);
        let [_, p_main] = pump.hose_pressures_pa(&regime, a);
        let hose = if opts.actuator.hose_follows_column {
            HoseLaw::FollowsColumn
        } else {
            HoseLaw::StaticHead
        };
        let supply_regime = pump.regime(regime.direction, hose.supply_states(s.clamped));
        let p_supply = pump.hose_pressures_pa(&supply_regime, a)[0];
        let row = [
            s.time_s,
            quantise(
                x + opts.mid_offset_m + draws.normal(noise.position_sigma_m),
                noise.position_step_m,
            ),
            tach_gain * v + draws.normal(noise.tachometer_noise * v_peak),
            quantise(
                force + draws.normal(noise.force_sigma_n),
                noise.force_step_n,
            ),
            quantise(
                q_meter[i] + draws.normal(noise.flow_sigma_m3_s),
                noise.flow_step_m3_s,
            ),
            pressure(p_supply + off[2], draws),
            pressure(s.p2_pa + off[1], draws),
            pressure(s.p1_pa + off[0], draws),
            pressure(p_main + off[3], draws),
        ];
        push_row(&mut csv, &row, &keep);
    }
    csv
}

/// The header line of a run CSV: the required columns, then the optional ones kept.
fn csv_header(keep: &[bool]) -> String {
    let mut csv = String::from("time_s,position_m,velocity_m_s,force_n");
    for (c, k) in OPTIONAL_COLUMNS.iter().zip(keep) {
        if *k {
            csv.push(',');
            csv.push_str(c);
        }
    }
    csv.push('\n');
    csv
}

/// One sample's line of a run CSV: the four required readings, then the optional ones kept.
fn push_row(csv: &mut String, row: &[f64], keep: &[bool]) {
    for (j, v) in row.iter().enumerate() {
        if j >= 4 && !keep[j - 4] {
            continue;
        }
        if j > 0 {
            csv.push(',');
        }
        let _ = write!(csv, "{v:.9e}");
    }
    csv.push('\n');
}

/// The `campaign.toml` of a virtual campaign: the pump (orifice coefficient and damping only
/// where `opts` gives them), fresh water and the runs.
fn campaign_file(opts: &SynthOptions, fluid: &FluidParams, runs: Vec<RunSection>) -> CampaignFile {
    let mut pump = PumpSection::from_params(&opts.params);
    if !opts.give_orifice_coefficient {
        pump.orifice_coefficient = None;
    }
    if !opts.give_viscous_damping {
        pump.viscous_damping_n_s_m = None;
    }
    CampaignFile {
        name: opts.name.clone(),
        description: Some(format!(
            "virtual campaign from wavepump synth-campaign (seed {}, noise {:?}); hidden truth in truth.json",
            opts.seed, opts.noise
        )),
        pump: PumpEntry::Inline(Box::new(pump)),
        fluid: Some(fluid_section(fluid)),
        effects: EffectsSection::default(),
        runs,
    }
}

/// The `[fluid]` a virtual campaign writes: its density and temperature (the rest, the
/// viscosity included, from them).
fn fluid_section(fluid: &FluidParams) -> FluidSection {
    FluidSection {
        density_kg_m3: fluid.density_kg_m3,
        temperature_c: fluid.temperature_c,
        vapour_pressure_pa: None,
        atmospheric_pressure_pa: None,
        gravity_m_s2: None,
        dynamic_viscosity_pa_s: None,
        salinity_g_kg: None,
    }
}

/// The water of every virtual campaign: fresh at 17 C.
pub fn campaign_fluid() -> FluidParams {
    FluidParams::fresh_water(17.0)
}

/// The keys of `--seal KIND:key=value,...` ([`with_seal`]), as in `[pump.seal]`.
pub const SEAL_KEYS: [&str; 7] = [
    "piston_damping_n_s_m2",
    "piston_friction_n_m",
    "rod_damping_n_s_m2",
    "rod_friction_n_m",
    "clearance_m",
    "length_m",
    "eccentricity",
];

/// `params` with the seal of a `--seal KIND:key=value,...` spec (`[pump.seal]`'s kind and
/// keys, checked by the case file's own rules with the campaign's water,
/// [`campaign_fluid`]). A `rings` or `clearance` seal carries all the damping: the pump's
/// `viscous_damping_n_s_m` is set to 0.
pub fn with_seal(params: &PumpParams, spec: &str) -> Result<PumpParams> {
    let bad = |reason: String| Error::model(format!("--seal {spec}"), reason);
    let (kind, rest) = spec.split_once(':').unwrap_or((spec, ""));
    let kv = parse_key_values(rest, bad)?;
    let mut seal = crate::config::sections::SealSection {
        kind: Some(kind.trim().to_string()),
        ..Default::default()
    };
    for (k, v) in kv {
        let slot = match k.as_str() {
            "piston_damping_n_s_m2" => &mut seal.piston_damping_n_s_m2,
            "piston_friction_n_m" => &mut seal.piston_friction_n_m,
            "rod_damping_n_s_m2" => &mut seal.rod_damping_n_s_m2,
            "rod_friction_n_m" => &mut seal.rod_friction_n_m,
            "clearance_m" => &mut seal.clearance_m,
            "length_m" => &mut seal.length_m,
            "eccentricity" => &mut seal.eccentricity,
            _ => {
                return Err(bad(format!(
                    "unknown key `{k}` (keys: {})",
                    SEAL_KEYS.join(", ")
                )))
            }
        };
        *slot = Some(v);
    }
    let mut section = PumpSection::from_params(params);
    section.seal = Some(seal);
    if kind.trim() != "fixed" {
        section.viscous_damping_n_s_m = Some(0.0);
    }
    section.validate(Path::new("--seal"), &fluid_section(&campaign_fluid()))
}

/// The hidden truth of a virtual campaign (`truth.json`).
#[derive(Serialize)]
struct Truth<'a> {
    orifice_coefficient: f64,
    viscous_damping_n_s_m: f64,
    hidden: &'a HiddenEffects,
    noise: SensorNoise,
    options: &'a SynthOptions,
}

/// Write a virtual campaign into `dir`: `campaign.toml`, `runs/*.csv` and `truth.json`.
/// Returns the campaign file's path.
pub fn write_campaign(dir: &Path, opts: &SynthOptions) -> Result<PathBuf> {
    for c in &opts.columns {
        if !OPTIONAL_COLUMNS.contains(&c.as_str()) {
            return Err(Error::model("synth", format!("unknown column `{c}`")));
        }
    }
    let fluid = campaign_fluid();
    let noise = SensorNoise::of(opts);
    let mut draws = Draws {
        rng: rand_chacha::ChaCha8Rng::seed_from_u64(opts.seed),
        std_normal: Normal::new(0.0, 1.0)
            .map_err(|e| Error::failed("synth", "standard normal", e))?,
    };
    let mut runs = Vec::new();
    for (k, plan) in opts.runs.iter().enumerate() {
        let heads = Heads {
            inlet_head_m: opts.inlet_head_m,
            outlet_head_m: plan.outlet_head_m,
        };
        let pump = Pump::new(
            opts.params.clone(),
            fluid.clone(),
            heads,
            opts.hidden.pump_effects,
        );
        let csv = run_csv(&pump, plan, opts, &noise, &mut draws);
        let name = run_name(plan, opts.stroke_m, k);
        let rel = PathBuf::from("runs").join(format!("{name}.csv"));
        ensure_dir(&dir.join("runs"))?;
        write_atomic(&dir.join(&rel), csv.as_bytes())?;
        runs.push(RunSection {
            name,
            csv: rel,
            period_s: plan.period_s,
            stroke_m: opts.stroke_m,
            inlet_head_m: heads.inlet_head_m,
            outlet_head_m: heads.outlet_head_m,
        });
    }
    let file = campaign_file(opts, &fluid, runs);
    let text =
        toml::to_string(&file).map_err(|e| Error::failed("campaign.toml", "writing TOML", e))?;
    let path = dir.join("campaign.toml");
    write_atomic(&path, text.as_bytes())?;
    let truth = Truth {
        orifice_coefficient: opts.params.orifice_coefficient,
        viscous_damping_n_s_m: opts.params.viscous_damping_n_s_m,
        hidden: &opts.hidden,
        noise,
        options: opts,
    };
    write_json_atomic(&dir.join("truth.json"), &truth)?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::{effect_names, HiddenEffect, HiddenEffects};

    #[test]
    fn every_effect_name_reads_back_and_takes_its_default_keys() {
        let names = effect_names();
        assert_eq!(names.len(), 12, "{names:?}");
        for (e, name) in HiddenEffect::all().into_iter().zip(names) {
            assert_eq!(e.name(), name);
            assert_eq!(HiddenEffect::from_name(name), Some(e));
            let mut h = HiddenEffects::default();
            h.add(name).unwrap();
            assert_ne!(h, HiddenEffects::default(), "{name} changed nothing");
        }
    }
}
