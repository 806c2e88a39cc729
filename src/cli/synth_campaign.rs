//! `wavepump synth-campaign --out DIR [--seed N] [--effect NAME:key=value,...]... [--noise realistic|none]`.

use clap::{Args, ValueEnum};
use std::path::PathBuf;
use wavepump::calibrate::synth::{
    self, Actuator, HiddenEffects, NoiseLevel, RunMatrix, SynthOptions,
};
use wavepump::config::limits::{self, Range};
use wavepump::config::EffectsSection;
use wavepump::pump::{FluidParams, PumpParams, Seal};
use wavepump::report::OutputFolder;

/// Run matrix (see `docs/calibration.md`).
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum Matrix {
    /// 14 runs: 0.64 m at 3, 4, 5, 6, 8, 10, 14, 20 s; 4.04 m at 4, 6, 8, 10, 14 s; 9.13 m at 5 s.
    Report14,
    /// 20 runs (Table 3, full stroke): 0.64 m at 3-10, 12, 14, 16, 20 s; 4.04 m at 4-9, 12, 14 s.
    Report20,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum Noise {
    Realistic,
    None,
}

/// Write a virtual lab campaign of the NRC prototype with hidden effects.
#[derive(Debug, Args)]
#[command(after_help = "Examples:
  wavepump synth-campaign --out /tmp/camp
  wavepump synth-campaign --out /tmp/camp --seed 7 --effect coulomb_friction:force_n=30 --effect flowmeter:gain=1.1,time_constant_s=0.4
  wavepump synth-campaign --out /tmp/camp --effect binding:force_n=60,position_m=0.05,width_m=0.02
  wavepump synth-campaign --out /tmp/camp --effect coulomb_friction:force_n=30,stribeck_force_n=40,stribeck_velocity_m_s=0.04,regularisation_velocity_m_s=0.01
  wavepump synth-campaign --out /tmp/camp --effect cavitation:release_pressure_pa=60000,void_persistence=0
  wavepump synth-campaign --out /tmp/camp --matrix report20 --effect fluid_inertia
  wavepump synth-campaign --out /tmp/camp --matrix report20 --cycles 10 --third-harmonic 0.02 --creep-m-s 1e-5 --hose-follows-column --effect fluid_inertia:inlet_hose_length_m=8,outlet_hose_length_m=3 --effect cavitation:release_pressure_pa=70000,void_persistence=0
  wavepump synth-campaign --out /tmp/camp --seal clearance:clearance_m=1e-4,length_m=0.05,rod_damping_n_s_m2=2000 --effect coulomb_friction:force_n=10

Effects: fluid_inertia, coulomb_friction (with optional Stribeck peak and regularisation),
valve_cracking, cavitation (void_persistence 1 vaporous, 0 gaseous), force_offset, flowmeter,
pressure_offset (the calibration library), and binding, cubic_friction, spring,
quadratic_friction, cushioning (outside it).
The runs are the report's matrix (--matrix report14: heads 0.64, 4.04, 9.13 m, periods
3-20 s, 14 runs; report20: Table 3's 20 full-stroke runs at 0.64 and 4.04 m); 0.24 m stroke,
5 cycles at 100 Hz; the actuator follows the commanded sinusoid exactly unless --third-harmonic
or --creep-m-s say otherwise. DIR gets campaign.toml, runs/*.csv and truth.json.")]
pub struct SynthCampaignArgs {
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Random seed of the sensor noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// A hidden effect, NAME:key=value,... (repeatable).
    #[arg(long = "effect", value_name = "NAME:key=value,...")]
    pub effects: Vec<String>,
    /// Sensor noise.
    #[arg(long, value_enum, default_value_t = Noise::Realistic)]
    pub noise: Noise,
    /// Cycles per run.
    #[arg(long, default_value_t = 5.0)]
    pub cycles: f64,
    /// Sample rate [Hz].
    #[arg(long, default_value_t = 100.0)]
    pub sample_rate_hz: f64,
    /// Run matrix.
    #[arg(long, value_enum, default_value_t = Matrix::Report14)]
    pub matrix: Matrix,
    /// The actuator's third harmonic, a share of the stroke's amplitude (0.02 = 2 %), in [0, 0.2].
    #[arg(long, default_value_t = 0.0)]
    pub third_harmonic: f64,
    /// Slow creep of the actuator's mid-stroke [m/s], |rate| at most 1e-3.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub creep_m_s: f64,
    /// The inlet hose sensor follows the column's acceleration head even while the filling
    /// chamber cavitates (otherwise the pump model's law: only the static head then).
    #[arg(long)]
    pub hose_follows_column: bool,
    /// The campaign pump's seal, KIND:key=value,... with the keys of [pump.seal]
    /// (docs/seals.md): e.g. clearance:clearance_m=1e-4,length_m=0.05 (a ringless piston
    /// leaking through its gap) or rings:piston_damping_n_s_m2=5000,rod_damping_n_s_m2=9000.
    /// With rings or clearance the seal carries all the damping (viscous_damping_n_s_m 0).
    /// Default: the NRC prototype's fixed damping.
    #[arg(long, value_name = "KIND:key=value,...")]
    pub seal: Option<String>,
}

/// Largest actuator third harmonic (share of the fundamental) and creep rate [m/s].
const MAX_THIRD_HARMONIC: f64 = 0.2;
const MAX_CREEP_M_S: f64 = 1e-3;
/// Phase of the actuator's third harmonic [rad] (a fixed, arbitrary servo phase).
const THIRD_HARMONIC_PHASE_RAD: f64 = 0.7;

/// Samples per cycle a run needs (the run CSV reader's rule, docs/calibration.md).
const MIN_SAMPLES_PER_CYCLE: f64 = 20.0;

pub fn run(args: SynthCampaignArgs) -> anyhow::Result<()> {
    let hidden = hidden_of(&args.effects)?;
    check_run_args(&args)?;
    let params = params_of(&args, &hidden)?;
    let opts = SynthOptions {
        params,
        ..options_of(&args, hidden)
    };
    check_sample_budget(&args, &opts)?;
    let folder = OutputFolder::begin(&args.out)?;
    synth::write_campaign(folder.path(), &opts)?;
    folder.commit()?;
    let path = args.out.join("campaign.toml");
    println!(
        "wrote {} ({} runs, hidden effects: {})",
        path.display(),
        opts.runs.len(),
        if args.effects.is_empty() {
            "none".to_string()
        } else {
            args.effects.join(" ")
        }
    );
    Ok(())
}

/// The `--effect NAME:k=v,...` arguments as the hidden effects, each name given once and
/// every number inside its physical range ([`check_hidden`]).
fn hidden_of(effects: &[String]) -> anyhow::Result<HiddenEffects> {
    let mut hidden = HiddenEffects::default();
    let mut seen = std::collections::BTreeSet::new();
    for e in effects {
        let name = e.split_once(':').map_or(e.as_str(), |(n, _)| n).trim();
        if !seen.insert(name) {
            anyhow::bail!(
                "--effect {e}: `{name}` is given twice; give each effect once, with all its keys"
            );
        }
        hidden.add(e)?;
    }
    check_hidden(&hidden)?;
    Ok(hidden)
}

/// The campaign's pump: the NRC prototype with the `--seal` given. A clearance seal's leaking
/// chamber law has no fluid inertia and no cavitation: those hidden effects are refused with it.
fn params_of(args: &SynthCampaignArgs, hidden: &HiddenEffects) -> anyhow::Result<PumpParams> {
    let nrc = PumpParams::nrc_prototype();
    let Some(spec) = &args.seal else {
        return Ok(nrc);
    };
    let params = synth::with_seal(&nrc, spec)?;
    let e = &hidden.pump_effects;
    if matches!(params.seal, Seal::Clearance(_))
        && (e.fluid_inertia.is_some() || e.cavitation.is_some())
    {
        anyhow::bail!(
            "--seal {spec}: a clearance seal's leaking chamber law has no fluid inertia and no cavitation (docs/seals.md); leave --effect fluid_inertia and cavitation out"
        );
    }
    Ok(params)
}

/// The run and actuator arguments inside their ranges, refused naming the flag.
fn check_run_args(args: &SynthCampaignArgs) -> anyhow::Result<()> {
    if !(args.cycles >= 1.0 && args.cycles <= limits::MAX_CYCLES) {
        anyhow::bail!(
            "--cycles must lie in [1, {}], got {}",
            limits::MAX_CYCLES,
            args.cycles
        );
    }
    if !(args.sample_rate_hz > 0.0 && args.sample_rate_hz <= limits::MAX_SAMPLE_RATE_HZ) {
        anyhow::bail!(
            "--sample-rate-hz must be positive and at most {} Hz, got {}",
            limits::MAX_SAMPLE_RATE_HZ,
            args.sample_rate_hz
        );
    }
    if !(0.0..=MAX_THIRD_HARMONIC).contains(&args.third_harmonic) {
        anyhow::bail!(
            "--third-harmonic must lie in [0, {MAX_THIRD_HARMONIC}], got {}",
            args.third_harmonic
        );
    }
    if !(args.creep_m_s.abs() <= MAX_CREEP_M_S) {
        anyhow::bail!(
            "--creep-m-s must lie in [-{MAX_CREEP_M_S}, {MAX_CREEP_M_S}] m/s, got {}",
            args.creep_m_s
        );
    }
    Ok(())
}

/// The checked arguments as the synthesiser's options.
fn options_of(args: &SynthCampaignArgs, hidden: HiddenEffects) -> SynthOptions {
    SynthOptions {
        seed: args.seed,
        actuator: Actuator {
            third_harmonic: args.third_harmonic,
            third_harmonic_phase_rad: THIRD_HARMONIC_PHASE_RAD,
            creep_m_s: args.creep_m_s,
            hose_follows_column: args.hose_follows_column,
        },
        noise: match args.noise {
            Noise::Realistic => NoiseLevel::Realistic,
            Noise::None => NoiseLevel::None,
        },
        hidden,
        cycles: args.cycles,
        sample_rate_hz: args.sample_rate_hz,
        runs: match args.matrix {
            Matrix::Report14 => RunMatrix::Report14,
            Matrix::Report20 => RunMatrix::Report20,
        }
        .runs(),
        ..SynthOptions::default()
    }
}

/// Enough samples per cycle of the shortest run for calibrate, and no more samples in the
/// longest run than a series may hold (bounded before anything is allocated).
fn check_sample_budget(args: &SynthCampaignArgs, opts: &SynthOptions) -> anyhow::Result<()> {
    let longest_s = opts.runs.iter().map(|r| r.period_s).fold(0.0, f64::max);
    let shortest_s = opts
        .runs
        .iter()
        .map(|r| r.period_s)
        .fold(f64::MAX, f64::min);
    if args.sample_rate_hz * shortest_s < MIN_SAMPLES_PER_CYCLE {
        anyhow::bail!(
            "--sample-rate-hz {} gives {:.3} samples per cycle of the shortest run ({shortest_s} s): \
             calibrate needs at least {MIN_SAMPLES_PER_CYCLE}",
            args.sample_rate_hz,
            args.sample_rate_hz * shortest_s
        );
    }
    limits::sample_count(
        args.cycles * longest_s,
        1.0 / args.sample_rate_hz,
        limits::MAX_SERIES_SAMPLES,
    )
    .map_err(|e| {
        anyhow::anyhow!("--cycles x --sample-rate-hz: the longest run ({longest_s} s period): {e}")
    })?;
    Ok(())
}

/// The hidden effects' numbers inside their physical ranges: the pump effects by the case
/// file's own checks (`[effects]`, docs/limits.md), the sensor and outside-the-library
/// effects by the ranges of docs/calibration.md. Refused naming `--effect` and the key.
fn check_hidden(h: &HiddenEffects) -> anyhow::Result<()> {
    EffectsSection::from_effects(&h.pump_effects).validate(
        std::path::Path::new("--effect"),
        &FluidParams::fresh_water(17.0),
    )?;
    let force = Range::closed(-limits::MAX_FORCE_N, limits::MAX_FORCE_N);
    let width = Range::positive(1.0);
    let mut checks: Vec<(&str, f64, Range)> =
        vec![("force_offset:offset_n", h.force_offset_n, force)];
    for (k, p) in [
        "pressure_offset:p1_pa",
        "pressure_offset:p2_pa",
        "pressure_offset:p_supply_pa",
        "pressure_offset:p_main_out_pa",
    ]
    .iter()
    .zip(h.pressure_offsets_pa)
    {
        checks.push((k, p, Range::closed(-1e7, 1e7)));
    }
    if let Some((gain, tau)) = h.flowmeter {
        checks.push(("flowmeter:gain", gain, Range::positive(10.0)));
        checks.push(("flowmeter:time_constant_s", tau, Range::closed(0.0, 100.0)));
    }
    if let Some(b) = h.binding {
        checks.push(("binding:force_n", b.force_n, force));
        checks.push(("binding:position_m", b.position_m, Range::closed(-1.0, 1.0)));
        checks.push(("binding:width_m", b.width_m, width));
    }
    let coefficients = [
        (
            "cubic_friction:coefficient_n_s3_m3",
            h.cubic_friction_n_s3_m3,
            1e9,
        ),
        ("spring:stiffness_n_m", h.spring_n_m, 1e8),
        (
            "quadratic_friction:coefficient_n_s2_m2",
            h.quadratic_friction_n_s2_m2,
            1e8,
        ),
    ];
    for (k, v, hi) in coefficients {
        if let Some(v) = v {
            checks.push((k, v, Range::closed(0.0, hi)));
        }
    }
    if let Some((c, w)) = h.cushioning {
        checks.push(("cushioning:damping_n_s_m", c, Range::closed(0.0, 1e7)));
        checks.push(("cushioning:width_m", w, width));
    }
    for (k, v, range) in checks {
        if !range.contains(v) {
            anyhow::bail!("--effect {k}: {}", range.reason(v));
        }
    }
    Ok(())
}
