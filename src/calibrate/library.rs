//! The effect library: named physical terms with SI parameters that the calibration can add
//! to the NRC model, each with the channels it shows in (its signature).
//!
//! Every effect is one [`EffectSpec`] in [`EFFECTS`]: its name, linear parameters, inner
//! nonlinear search, the channels it needs, its description, its mapping onto
//! [`crate::pump::Effects`] and its name in `synth-campaign`. The fit and the selection ask the
//! descriptor about capabilities and never name an effect (`docs/contributing.md`, "How to add
//! a calibration effect").

use super::campaign::Channel;
use super::model::{FrictionShape, HoseLaw, Param, NP};
use crate::pump::{Cavitation, CoulombFriction, Effects, FluidInertia, PumpParams, ValveCracking};
use serde::{Deserialize, Serialize};

/// A candidate effect of the library (its facets: [`EffectSpec`], by [`LibraryEffect::spec`]).
///
/// Seal kinds: ring seals are fitted as the lumped damping and `CoulombFriction` and split into
/// per-metre coefficients afterwards ([`super::seals`]); a clearance seal (not fitted yet)
/// would become a variant here, its Couette term linear in 1/h and its leak, nonlinear in h,
/// searched like the friction shape, with its Wald null in [`EffectSpec::own`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum LibraryEffect {
    /// Hose water columns: added mass rho/A_h (L_out A_dis^2 + L_in A_suc^2), acceleration heads
    /// in the chamber and hose pressures.
    FluidInertia,
    /// Seal friction F_c sign(x') in the force only.
    CoulombFriction,
    /// Seal friction with a Stribeck peak and a smooth transition through zero velocity:
    /// (F_c + F_s exp(-(x'/v_s)^2)) tanh(x'/v_reg), in the force only.
    StribeckFriction,
    /// Check-valve cracking pressure: +-p_crack in both chamber pressures, (A1 + A2) p_crack
    /// sign(x') in the force.
    ValveCracking,
    /// Filling chamber clamped at an absolute release pressure, void and lost delivery.
    Cavitation,
    /// Load-cell zero offset.
    ForceOffset,
    /// Flow meter: gain x first-order lag of the delivered flow.
    Flowmeter,
    /// A zero offset on each pressure channel present.
    PressureOffset,
}

/// The linear parameters an effect frees.
#[derive(Debug, Clone, Copy)]
pub(crate) enum ParamSet {
    /// Always these.
    Fixed(&'static [Param]),
    /// A zero offset per pressure channel present.
    PressureOffsets,
}

impl ParamSet {
    fn of(self, present: &[Channel]) -> Vec<Param> {
        match self {
            ParamSet::Fixed(p) => p.to_vec(),
            ParamSet::PressureOffsets => present
                .iter()
                .filter(|c| c.is_pressure())
                .filter_map(|&c| Param::offset_of(c))
                .collect(),
        }
    }
}

/// The channels an effect needs to be seen at all.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Needs {
    /// Any data.
    Nothing,
    /// This channel.
    Channel(Channel),
    /// Some pressure channel.
    AnyPressure,
}

/// The inner nonlinear search of an effect: parameters that change the chamber states or the
/// regressors, not a column's coefficient, searched in 1-D around the linear solve
/// (`super::fit`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InnerSearch {
    /// The cavitation release pressure, in each cavitation limit (void persistence and inlet
    /// hose sensor law), between the vapour pressure and 0.95 atmospheres.
    ReleasePressure,
    /// The flow meter's first-order time constant.
    FlowLag,
    /// The friction shape: Stribeck and regularisation velocities.
    FrictionShape,
}

/// Where an inner parameter is searched.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InnerRange {
    /// A fixed interval [lo, hi] in the parameter's unit.
    Between(f64, f64),
    /// From the fluid's vapour pressure to 0.95 x its atmospheric pressure [Pa, absolute].
    VapourToAtmosphere,
}

/// One inner nonlinear parameter: its key within the effect (as `calibration.json` writes
/// it), unit and search range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InnerParam {
    pub key: &'static str,
    pub unit: &'static str,
    pub range: InnerRange,
}

/// Search range of the flow meter's time constant [s].
pub(crate) const FLOW_LAG_RANGE_S: (f64, f64) = (0.0, 3.0);
/// Search ranges of the friction shape [m/s].
pub(crate) const STRIBECK_VELOCITY_RANGE: (f64, f64) = (0.005, 0.2);
pub(crate) const REGULARISATION_VELOCITY_RANGE: (f64, f64) = (0.0, 0.05);

impl InnerSearch {
    /// The parameters searched.
    pub fn params(self) -> &'static [InnerParam] {
        const RELEASE: [InnerParam; 1] = [InnerParam {
            key: "release_pressure_pa",
            unit: "Pa",
            range: InnerRange::VapourToAtmosphere,
        }];
        const LAG: [InnerParam; 1] = [InnerParam {
            key: "time_constant_s",
            unit: "s",
            range: InnerRange::Between(FLOW_LAG_RANGE_S.0, FLOW_LAG_RANGE_S.1),
        }];
        const SHAPE: [InnerParam; 2] = [
            InnerParam {
                key: "stribeck_velocity_m_s",
                unit: "m/s",
                range: InnerRange::Between(STRIBECK_VELOCITY_RANGE.0, STRIBECK_VELOCITY_RANGE.1),
            },
            InnerParam {
                key: "regularisation_velocity_m_s",
                unit: "m/s",
                range: InnerRange::Between(
                    REGULARISATION_VELOCITY_RANGE.0,
                    REGULARISATION_VELOCITY_RANGE.1,
                ),
            },
        ];
        match self {
            InnerSearch::ReleasePressure => &RELEASE,
            InnerSearch::FlowLag => &LAG,
            InnerSearch::FrictionShape => &SHAPE,
        }
    }

    /// Degrees of freedom the search adds to a fit.
    pub fn dof(self) -> usize {
        self.params().len()
    }
}

/// The fitted values an effect's description and pump mapping read (a view of a fit,
/// `super::fit::Fit::fitted`).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Fitted<'a> {
    pub(crate) theta: &'a [f64; NP],
    pub(crate) std_err: &'a [f64; NP],
    pub(crate) shape: FrictionShape,
    pub(crate) release_pa: Option<f64>,
    pub(crate) void_persistence: f64,
    pub(crate) hose: HoseLaw,
    pub(crate) tau_s: Option<f64>,
}

impl Fitted<'_> {
    /// The coefficient `p`.
    fn at(&self, p: Param) -> f64 {
        self.theta[p.index()]
    }

    /// The fitted seal friction (Coulomb, with the Stribeck form when it was fitted).
    pub(crate) fn friction(&self) -> CoulombFriction {
        CoulombFriction {
            force_n: self.at(Param::Friction),
            stribeck_force_n: self.at(Param::Stribeck),
            stribeck_velocity_m_s: self.shape.stribeck_velocity_m_s,
            regularisation_velocity_m_s: self.shape.regularisation_velocity_m_s,
        }
    }

    /// The fitted (or known) cavitation.
    pub(crate) fn cavitation(&self) -> Option<Cavitation> {
        self.release_pa.map(|p| Cavitation {
            release_pressure_pa: p,
            void_persistence: self.void_persistence,
        })
    }
}

/// A coefficient a campaign's `[effects]` gives, and its value.
pub(crate) type Given = (Param, f64);

/// Everything the calibration knows about one library effect.
#[derive(Clone, Copy)]
pub struct EffectSpec {
    pub effect: LibraryEffect,
    /// The name in `calibration.json`, the report and the campaign's `[effects]`.
    pub name: &'static str,
    /// Channels where the effect leaves its signature.
    pub signature: &'static str,
    pub(crate) params: ParamSet,
    /// The effect's own parameters (Wald test, run-to-run consistency) when not all of
    /// `params`.
    pub(crate) own: Option<&'static [Param]>,
    pub inner: Option<InnerSearch>,
    pub(crate) needs: Needs,
    /// Whether it describes an instrument, not the pump (a comment in `--write-pump`).
    pub sensor: bool,
    /// Whether the run-to-run refits keep it (cavitation is held there as known, the flow
    /// meter's channel is left out).
    pub(crate) refit_per_run: bool,
    /// The `synth-campaign --effect` name that hides it.
    pub synth_name: &'static str,
    /// The coefficients a campaign's `[effects]` fixes, when it gives the effect.
    pub(crate) known: fn(&Effects) -> Option<Vec<Given>>,
    /// Put the fitted effect into the calibrated pump's effects.
    pub(crate) apply: fn(&Fitted, &mut Effects),
    /// Its physical meaning as fitted, in words.
    pub(crate) describe: fn(&Fitted, &PumpParams) -> String,
}

impl std::fmt::Debug for EffectSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EffectSpec")
            .field("name", &self.name)
            .finish()
    }
}

/// No coefficient fixed, nothing in the pump (the sensor effects).
fn not_in_pump(_: &Effects) -> Option<Vec<Given>> {
    None
}

fn no_pump_effect(_: &Fitted, _: &mut Effects) {}

/// The library, in [`LibraryEffect`]'s order (the order candidates are tried and reported).
pub const EFFECTS: &[EffectSpec] = &[
    EffectSpec {
        effect: LibraryEffect::FluidInertia,
        name: "fluid_inertia",
        signature: "force in phase with acceleration (added mass); chamber and hose pressures in phase with acceleration",
        params: ParamSet::Fixed(&[Param::InletLength, Param::OutletLength]),
        own: None,
        inner: None,
        needs: Needs::Nothing,
        sensor: false,
        refit_per_run: true,
        synth_name: "fluid_inertia",
        known: |e| {
            e.fluid_inertia.map(|f| {
                vec![
                    (Param::InletLength, f.inlet_hose_length_m),
                    (Param::OutletLength, f.outlet_hose_length_m),
                ]
            })
        },
        apply: |f, e| {
            e.fluid_inertia = Some(FluidInertia {
                inlet_hose_length_m: f.at(Param::InletLength),
                outlet_hose_length_m: f.at(Param::OutletLength),
            })
        },
        describe: |f, p| format!(
            "fluid inertia equal to {:.2} m of {:.1} mm hose on the inlet side and {:.2} m on the outlet side",
            f.at(Param::InletLength),
            p.hose_inner_diameter_m * 1000.0,
            f.at(Param::OutletLength)
        ),
    },
    EffectSpec {
        effect: LibraryEffect::CoulombFriction,
        name: "coulomb_friction",
        signature: "force step sign(x') of constant size; no pressure change",
        params: ParamSet::Fixed(&[Param::Friction]),
        own: None,
        inner: None,
        needs: Needs::Nothing,
        sensor: false,
        refit_per_run: true,
        synth_name: "coulomb_friction",
        known: |e| e.coulomb_friction.map(|f| vec![(Param::Friction, f.force_n)]),
        apply: |f, e| e.coulomb_friction = Some(CoulombFriction::coulomb(f.at(Param::Friction))),
        describe: |f, _| format!("seal friction of {:.1} N against the motion", f.at(Param::Friction)),
    },
    EffectSpec {
        effect: LibraryEffect::StribeckFriction,
        name: "stribeck_friction",
        signature: "force against the motion rising smoothly through zero velocity, with a breakaway peak at low speed; no pressure change",
        // The running friction F_c is freed with it (it may not have been accepted alone).
        params: ParamSet::Fixed(&[Param::Friction, Param::Stribeck]),
        own: Some(&[Param::Stribeck]),
        inner: Some(InnerSearch::FrictionShape),
        needs: Needs::Nothing,
        sensor: false,
        refit_per_run: true,
        synth_name: "coulomb_friction",
        known: not_in_pump,
        // After the Coulomb entry: the shaped friction replaces the step when both are in.
        apply: |f, e| e.coulomb_friction = Some(f.friction()),
        describe: describe_stribeck,
    },
    EffectSpec {
        effect: LibraryEffect::ValveCracking,
        name: "valve_cracking",
        signature: "force step (A1 + A2) p_crack sign(x'); +p_crack on the discharging, -p_crack on the filling chamber",
        params: ParamSet::Fixed(&[Param::Cracking]),
        own: None,
        inner: None,
        needs: Needs::Nothing,
        sensor: false,
        refit_per_run: true,
        synth_name: "valve_cracking",
        known: |e| e.valve_cracking.map(|v| vec![(Param::Cracking, v.cracking_pressure_pa)]),
        apply: |f, e| {
            e.valve_cracking = Some(ValveCracking {
                cracking_pressure_pa: f.at(Param::Cracking),
            })
        },
        describe: |f, p| format!(
            "check valves crack at {:.2} kPa (a force step of {:.1} N)",
            f.at(Param::Cracking) / 1000.0,
            f.at(Param::Cracking) * (p.area_lower_m2() + p.area_upper_m2())
        ),
    },
    EffectSpec {
        effect: LibraryEffect::Cavitation,
        name: "cavitation",
        signature: "filling chamber flat at the release pressure at high speed; force and delivered flow lost until the void collapses",
        params: ParamSet::Fixed(&[]),
        own: None,
        inner: Some(InnerSearch::ReleasePressure),
        needs: Needs::Nothing,
        sensor: false,
        refit_per_run: false,
        synth_name: "cavitation",
        known: |e| e.cavitation.map(|_| Vec::new()),
        apply: |f, e| {
            if let Some(c) = f.cavitation() {
                e.cavitation = Some(c);
            }
        },
        describe: describe_cavitation,
    },
    EffectSpec {
        effect: LibraryEffect::ForceOffset,
        name: "force_offset",
        signature: "constant force",
        params: ParamSet::Fixed(&[Param::ForceOffset]),
        own: None,
        inner: None,
        needs: Needs::Nothing,
        sensor: true,
        refit_per_run: true,
        synth_name: "force_offset",
        known: not_in_pump,
        apply: no_pump_effect,
        describe: |f, _| format!("load-cell zero offset {:.2} N", f.at(Param::ForceOffset)),
    },
    EffectSpec {
        effect: LibraryEffect::Flowmeter,
        name: "flowmeter",
        signature: "flow reading scaled and delayed (first-order lag)",
        params: ParamSet::Fixed(&[Param::FlowGain]),
        own: None,
        inner: Some(InnerSearch::FlowLag),
        needs: Needs::Channel(Channel::Flow),
        sensor: true,
        refit_per_run: false,
        synth_name: "flowmeter",
        known: not_in_pump,
        apply: no_pump_effect,
        describe: |f, _| format!(
            "flow meter reads {:.1} % of the flow with a {:.3} s lag",
            100.0 * f.at(Param::FlowGain),
            f.tau_s.unwrap_or(0.0)
        ),
    },
    EffectSpec {
        effect: LibraryEffect::PressureOffset,
        name: "pressure_offset",
        signature: "constant on one pressure channel",
        params: ParamSet::PressureOffsets,
        own: None,
        inner: None,
        needs: Needs::AnyPressure,
        sensor: true,
        refit_per_run: true,
        synth_name: "pressure_offset",
        known: not_in_pump,
        apply: no_pump_effect,
        describe: |f, _| format!(
            "pressure zero offsets p1 {:.0} Pa, p2 {:.0} Pa, supply {:.0} Pa, main outlet {:.0} Pa",
            f.at(Param::P1Offset),
            f.at(Param::P2Offset),
            f.at(Param::PSupplyOffset),
            f.at(Param::PMainOutOffset)
        ),
    },
];

fn describe_stribeck(f: &Fitted, _: &PumpParams) -> String {
    let (fc, fs) = (f.at(Param::Friction), f.at(Param::Stribeck));
    if fs <= 2.0 * f.std_err[Param::Stribeck.index()] {
        format!(
            "regularised seal friction {fc:.1} N, smooth through zero velocity (regularisation {:.2} mm/s); no breakaway peak resolved ({fs:.1} N, below 2 standard errors)",
            1000.0 * f.shape.regularisation_velocity_m_s,
        )
    } else {
        format!(
            "seal friction {fc:.1} N running, {fs:.1} N more at breakaway (Stribeck velocity {:.1} mm/s), smooth through zero velocity (regularisation {:.1} mm/s)",
            1000.0 * f.shape.stribeck_velocity_m_s,
            1000.0 * f.shape.regularisation_velocity_m_s
        )
    }
}

fn describe_cavitation(f: &Fitted, _: &PumpParams) -> String {
    format!(
        "filling chamber clamped at {:.1} kPa absolute ({}{})",
        f.release_pa.unwrap_or(f64::NAN) / 1000.0,
        if f.void_persistence == 1.0 {
            "vaporous cavitation: the void is refilled before the pressure recovers"
        } else {
            "gaseous cavitation: the pressure floors and recovers with the liquid pressure, no void"
        },
        match f.hose {
            HoseLaw::StaticHead => "",
            HoseLaw::FollowsColumn => {
                "; the inlet hose sensor shows the column's acceleration head during the clamp"
            }
        }
    )
}

impl LibraryEffect {
    /// Every effect, in the library's order.
    pub const ALL: [LibraryEffect; EFFECTS.len()] = {
        let mut all = [LibraryEffect::FluidInertia; EFFECTS.len()];
        let mut i = 0;
        while i < EFFECTS.len() {
            all[i] = EFFECTS[i].effect;
            i += 1;
        }
        all
    };

    /// The effect's descriptor.
    pub fn spec(self) -> &'static EffectSpec {
        &EFFECTS[self as usize]
    }

    pub fn name(self) -> &'static str {
        self.spec().name
    }

    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|e| e.name() == name)
    }

    /// Linear parameters the effect frees, given the channels present.
    pub fn params(self, present: &[Channel]) -> Vec<Param> {
        self.spec().params.of(present)
    }

    /// The parameters that are the effect's own (its Wald test and run-to-run consistency):
    /// [`Self::params`] without the running friction that the Stribeck form shares.
    pub fn own_params(self, present: &[Channel]) -> Vec<Param> {
        match self.spec().own {
            Some(own) => own.to_vec(),
            None => self.params(present),
        }
    }

    /// The inner nonlinear search, if the effect has one.
    pub fn inner(self) -> Option<InnerSearch> {
        self.spec().inner
    }

    /// Whether the data can show the effect at all.
    pub fn applicable(self, present: &[Channel]) -> bool {
        match self.spec().needs {
            Needs::Nothing => true,
            Needs::Channel(c) => present.contains(&c),
            Needs::AnyPressure => present.iter().any(|c| c.is_pressure()),
        }
    }

    /// Channels where the effect leaves its signature.
    pub fn signature(self) -> &'static str {
        self.spec().signature
    }

    /// Degrees of freedom of the inner search (0 without one).
    pub fn inner_dof(self) -> usize {
        self.inner().map_or(0, InnerSearch::dof)
    }

    /// Physical meaning of the fitted effect, in words.
    pub(crate) fn describe(self, f: &Fitted, p: &PumpParams) -> String {
        (self.spec().describe)(f, p)
    }
}

/// Whether any of `effects` has the inner search `s`.
pub(crate) fn searches(effects: &[LibraryEffect], s: InnerSearch) -> bool {
    effects.iter().any(|e| e.inner() == Some(s))
}

/// Pairs of effects whose signatures overlap, so that one alone can be biased by the other
/// missing and rejected (run-to-run, passenger) where the two together are not: the pairs the
/// selection tries together when no single candidate is accepted and a structured residual
/// remains ([`super::interactions`]), in this order.
/// - fluid inertia with cavitation: the clamp clips the acceleration head of the filling
///   chamber; without the inertia the chamber may never reach the floor, without the clamp the
///   inertia fitted per run changes with how much of the stroke is clamped;
/// - friction with cracking: both are force steps sign(x'); cracking also shifts the pressures;
/// - cavitation with cracking: both move the filling chamber's pressure.
pub(crate) const INTERACTIONS: [(LibraryEffect, LibraryEffect); 4] = [
    (LibraryEffect::FluidInertia, LibraryEffect::Cavitation),
    (LibraryEffect::CoulombFriction, LibraryEffect::ValveCracking),
    (
        LibraryEffect::StribeckFriction,
        LibraryEffect::ValveCracking,
    ),
    (LibraryEffect::Cavitation, LibraryEffect::ValveCracking),
];

#[cfg(test)]
mod tests {
    use super::{LibraryEffect, EFFECTS};

    #[test]
    fn the_table_is_in_the_enum_order_and_names_read_back() {
        for (i, s) in EFFECTS.iter().enumerate() {
            assert_eq!(s.effect as usize, i, "{}", s.name);
            assert_eq!(LibraryEffect::from_name(s.name), Some(s.effect));
            let json = serde_json::to_string(&s.effect).unwrap();
            assert_eq!(json, format!("\"{}\"", s.name));
        }
    }
}
