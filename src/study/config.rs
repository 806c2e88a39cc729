//! The study file (TOML, unknown keys refused). See `docs/study.md`.

use crate::config::case::heads_of;
use crate::config::limits::Range;
use crate::config::limits::{MAX_BEM_BODIES, MAX_BEM_OMEGA_RAD_S};
use crate::config::pump_file::{checked_pump, explain_duplicate_pump, PumpEntry};
use crate::config::sections::{EffectsSection, FluidSection, HeadsSection};
use crate::config::{limits, parse_toml, read_text, Checker};
use crate::drive::bem::wamit::MAX_LENGTH_SCALE_M;
use crate::drive::bem::{BemData, BemOptions, FrequencyCaps, RANGE_TOLERANCE};
use crate::drive::{BemDrive, DirectDrive, Drive, Float, Radiation, RaoDrive};
use crate::error::Result;
use crate::optimise::{CheckedOptimise, ProblemSpec, StudyContext};
use crate::pump::Pump;
use crate::sea::SeaStateSet;
use crate::solve::stepper::DriveTerms;
use crate::study::iec::IecBins;
use crate::study::table::{Evaluation, TableSection, TableSettings};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The raw study file.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    pub name: String,
    pub description: Option<String>,
    pub inlet_head_m: Option<f64>,
    pub outlet_head_m: Option<f64>,
    pub heads: Option<HeadsSection>,
    /// An inline `[pump]` table or `pump = "FILE"` (see [`crate::config::pump_file`]).
    pub pump: PumpEntry,
    pub fluid: Option<FluidSection>,
    #[serde(default)]
    pub effects: EffectsSection,
    pub float: Option<FloatSection>,
    pub drive: Option<WaveDriveSection>,
    pub study: StudySection,
    #[serde(default)]
    pub regular: Option<RegularSection>,
    #[serde(default)]
    pub outputs: OutputsFile,
    /// `[tank]`: the shore tank of a record study.
    pub tank: Option<TankSection>,
    /// `[iec]`: IEC TS 62600-100 bin sizes.
    pub iec: Option<IecBins>,
    /// `[table]`: table mode's targets and limits (`[study] evaluation = "table"`).
    pub table: Option<TableSection>,
    /// `[optimise]`: read by `wavepump optimise` (docs/optimise.md), ignored by the study.
    /// Its keys are checked when the study file is read (a refusal stops only `wavepump
    /// optimise`), not by this schema.
    #[serde(default)]
    #[schemars(with = "Option<serde_json::Map<String, serde_json::Value>>")]
    pub optimise: Option<toml::Table>,
}

/// `[float]`: a heaving cylinder (see [`crate::drive::float`]).
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FloatSection {
    pub radius_m: f64,
    pub draft_m: f64,
    pub mass_kg: Option<f64>,
    pub added_mass_kg: Option<f64>,
    pub radiation_damping_n_s_m: Option<f64>,
    pub reference_period_s: Option<f64>,
    /// Sea-water density (default 1025 kg/m^3).
    pub water_density_kg_m3: Option<f64>,
}

/// `[drive]` of a study, by `kind`: how the waves drive the rod: `direct` (a force per metre
/// of surface elevation), `rao` (a body's response table) or `bem` (a body's BEM file). Not the
/// case file's prescribed [`crate::config::case::DriveSection`].
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum WaveDriveSection {
    Direct {
        force_per_m_n_m: f64,
    },
    Rao {
        file: PathBuf,
        #[serde(default)]
        mass_kg: f64,
        #[serde(default)]
        added_mass_kg: f64,
        #[serde(default)]
        radiation_damping_n_s_m: f64,
        #[serde(default)]
        stiffness_n_m: f64,
    },
    /// A BEM body (see [`crate::drive::bem`]).
    Bem {
        /// Capytaine `.nc`, or a WAMIT `.1` with its `.3` and `.hst` beside it.
        file: PathBuf,
        /// The dof that carries the rod (e.g. `Heave`).
        dof: String,
        /// `memory` (Cummins, state space) or `constant` (A, B at each state's Tp).
        radiation: Radiation,
        /// Default: the file's inertia less the piston's mass; required for WAMIT.
        mass_kg: Option<f64>,
        /// Sea-water density (default 1025 kg/m^3); the file's must match.
        water_density_kg_m3: Option<f64>,
        /// The body of a multi-body file (1-based; required when it holds more than one).
        body: Option<i64>,
        /// WAMIT's ULEN [m] (default: the `.out` file's, else 1).
        length_scale_m: Option<f64>,
        /// WAMIT's IPEROUT: periods (true) or frequencies (false) in the first column
        /// (default: the `.out` file's, else periods).
        wamit_period_output: Option<bool>,
        /// Frequencies of the file below this are dropped [rad/s].
        min_frequency_rad_s: Option<f64>,
        /// Frequencies of the file above this are dropped [rad/s]; without it negative
        /// damping past the peak is clipped to 0.
        max_frequency_rad_s: Option<f64>,
    },
}

/// `[study]`.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StudySection {
    pub sea_states: PathBuf,
    pub realisations: u32,
    pub duration_s: f64,
    pub dt_s: f64,
    pub seed: u64,
    #[serde(default)]
    pub ramp_s: f64,
    pub required_min_flow_m3_s: f64,
    /// Absent: deep water.
    pub water_depth_m: Option<f64>,
    #[serde(default)]
    pub random_amplitude: bool,
    /// `exact` (default) or `table` (a record study only; `[table]`).
    #[serde(default)]
    pub evaluation: Evaluation,
}

/// `[tank]`.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TankSection {
    pub volume_m3: f64,
    /// Default: `[study] required_min_flow_m3_s`.
    pub demand_m3_s: Option<f64>,
}

/// Checked `[tank]` (volume 0 without the table).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct TankSettings {
    pub volume_m3: f64,
    pub demand_m3_s: f64,
}

/// `[regular]`: regular-wave transfer curves.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RegularSection {
    pub heights_m: Vec<f64>,
    pub periods_s: Vec<f64>,
    /// Number of wave periods simulated per point after the ramp (default 20).
    pub cycles: Option<f64>,
}

/// `[outputs]` as written (a missing `sample_time_series_s` is 300 s or the whole record
/// when that is shorter).
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct OutputsFile {
    #[serde(default = "plots_by_default")]
    pub plots: bool,
    pub sample_time_series_s: Option<f64>,
}

/// Checked `[outputs]`.
#[derive(Debug, Clone, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct OutputsSection {
    #[serde(default = "plots_by_default")]
    pub plots: bool,
    /// Length of the sample time series (CSV and plot) [s].
    #[serde(default = "default_sample_time_series_s")]
    pub sample_time_series_s: f64,
}

/// `[outputs] plots` when left out: plots are drawn.
fn plots_by_default() -> bool {
    true
}
/// `[outputs] sample_time_series_s` when left out [s] (a study shortens it to a shorter
/// record).
fn default_sample_time_series_s() -> f64 {
    300.0
}

impl Default for OutputsFile {
    fn default() -> Self {
        OutputsFile {
            plots: true,
            sample_time_series_s: None,
        }
    }
}

impl Default for OutputsSection {
    fn default() -> Self {
        OutputsSection {
            plots: true,
            sample_time_series_s: default_sample_time_series_s(),
        }
    }
}

/// Checked `[study]` settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudySettings {
    pub sea_states_file: PathBuf,
    pub realisations: u32,
    pub duration_s: f64,
    pub dt_s: f64,
    pub seed: u64,
    pub ramp_s: f64,
    pub required_min_flow_m3_s: f64,
    /// `f64::INFINITY` for deep water (written as null in JSON).
    #[serde(with = "crate::report::serde_inf")]
    pub water_depth_m: f64,
    pub random_amplitude: bool,
}

/// Checked `[regular]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RegularSettings {
    pub heights_m: Vec<f64>,
    pub periods_s: Vec<f64>,
    pub cycles: f64,
}

/// A checked study.
#[derive(Debug, Clone)]
pub struct Study {
    pub name: String,
    pub description: Option<String>,
    pub path: PathBuf,
    pub pump: Pump,
    /// The pump file of `pump = "FILE"`.
    pub pump_file: Option<PathBuf>,
    pub drive: Drive,
    pub sea_states: SeaStateSet,
    pub settings: StudySettings,
    pub regular: Option<RegularSettings>,
    pub outputs: OutputsSection,
    pub tank: TankSettings,
    pub iec: IecBins,
    /// `[study] evaluation`.
    pub evaluation: Evaluation,
    /// The checked `[table]` (its defaults without one; read by table mode and by the
    /// optimiser's table).
    pub table: TableSettings,
    /// The `[optimise]` table, checked against this study (`None` without one). `wavepump
    /// study` ignores it; `wavepump optimise` reports a refusal kept here.
    pub optimise: Option<CheckedOptimise>,
}

impl Study {
    /// What the checks of `[optimise]` read from this study.
    pub fn optimise_context(&self) -> StudyContext<'_> {
        StudyContext {
            path: &self.path,
            drive: &self.drive,
            pump: &self.pump,
            dt_s: self.settings.dt_s,
            duration_s: self.settings.duration_s,
            realisations: self.settings.realisations,
            scatter_states: self.sea_states.sea_states.len(),
            records: self.sea_states.records.as_ref().map(|r| r.records.len()),
        }
    }

    /// Every file the study reads, each once, in a fixed order: the study file, its pump file,
    /// the sea-state
    /// set's files (its sea-state file, the spectrum files of its sea states, its record files)
    /// and the drive's (RAO table; BEM file, with a WAMIT `.1`'s `.3` and `.hst`). Shards hash
    /// these (`docs/shards.md`); an output folder must not hold any of them.
    pub fn input_files(&self) -> Vec<PathBuf> {
        let mut files = vec![self.path.clone()];
        files.extend(self.pump_file.clone());
        files.extend(self.sea_states.input_files());
        files.extend(self.drive.input_files());
        let mut seen = std::collections::HashSet::new();
        files.retain(|f| seen.insert(f.clone()));
        files
    }
}

/// Largest `[study] realisations`.
const MAX_REALISATIONS: u32 = 1_000_000;
/// Record lengths [s].
const DURATION_S: Range = Range::positive(1e6);
/// Flows: the required minimum and the tank's demand [m^3/s].
const FLOW_M3_S: Range = Range::closed(0.0, 10.0);
/// Masses and added masses of a body [kg].
const MASS_KG: Range = Range::closed(0.0, 1e7);
/// Radiation damping [N s/m].
const DAMPING_N_S_M: Range = Range::closed(0.0, 1e7);
/// Largest share of the displaced mass by which a given `float.mass_kg` (with the piston) may
/// differ from it.
const FLOAT_BALLAST_SHARE: f64 = 0.1;
/// Sea-water density [kg/m^3].
const SEA_WATER_KG_M3: Range = Range::closed(500.0, 2000.0);
/// Wave periods simulated per regular-wave point.
const REGULAR_CYCLES: Range = Range::positive(1e4);
/// Wave periods [s].
const WAVE_PERIOD_S: Range = Range::positive(100.0);

/// Read and check a study file.
pub fn load_study(path: &Path) -> Result<Study> {
    parse_study(&read_text(path)?, path)
}

/// Check the TOML `text` of the study file `path` (errors name `path`; the sea-state and drive
/// files are read relative to its folder). [`load_study`] is this on the file's text.
pub fn parse_study(text: &str, path: &Path) -> Result<Study> {
    let raw: StudyFile = parse_toml(path, text).map_err(|e| explain_duplicate_pump(path, e))?;
    let c = Checker { path };
    if raw.name.trim().is_empty() {
        return c.fail("name", "must not be empty");
    }
    let (pump, pump_file) = pump_of(&c, &raw)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let settings = settings_of(&c, dir, &raw.study)?;
    // Sizes are checked on the counted entries, before any sea state is validated or any
    // spectrum file read.
    let ss_file = &settings.sea_states_file;
    let ss_raw = SeaStateSet::read_raw(ss_file)?;
    let (duration_s, dt_s) = (settings.duration_s, settings.dt_s);
    let per_record = check_sizes(path, &raw, ss_raw.sea_state.len(), duration_s, dt_s)?;
    let sea_states = SeaStateSet::from_raw(ss_raw, ss_file)?;
    if let Some(set) = &sea_states.records {
        check_record_steps(path, &raw, set.records.len(), per_record)?;
    }
    check_resolution(&c, &settings, &sea_states)?;
    let drive = drive_of(&c, dir, &raw, &pump, &sea_states, settings.water_depth_m)?;
    check_body_step(&c, &drive, &pump, dt_s)?;
    let regular = raw
        .regular
        .as_ref()
        .map(|r| regular_of(&c, r, &drive, dt_s))
        .transpose()?;
    let tank = tank_of(&c, raw.tank.as_ref(), settings.required_min_flow_m3_s)?;
    let iec = raw.iec.unwrap_or_default();
    // At least 0.1: with Hm0 <= 30 m and Te <= 100 s the matrices have at most 300 x 1000 bins.
    c.range("iec.hm0_bin_m", iec.hm0_bin_m, Range::closed(0.1, 10.0))?;
    c.range("iec.te_bin_s", iec.te_bin_s, Range::closed(0.1, 10.0))?;
    let outputs = outputs_of(&c, &raw.outputs, duration_s)?;
    let table = TableSettings::of(&c, raw.table.as_ref(), settings.required_min_flow_m3_s)?;
    let evaluation = raw.study.evaluation;
    c.refuse_if(
        evaluation == Evaluation::Table && sea_states.records.is_none(),
        "study.evaluation",
        || {
            format!(
                "\"table\" is for record studies, and {} has no [[records]]",
                settings.sea_states_file.display()
            )
        },
    )?;
    if let Drive::Rao(rao) = &drive {
        check_rao_covers(path, rao, &sea_states)?;
    }
    let mut study = Study {
        name: raw.name,
        description: raw.description,
        path: path.to_path_buf(),
        pump,
        pump_file,
        drive,
        sea_states,
        settings,
        regular,
        outputs,
        tank,
        iec,
        evaluation,
        table,
        optimise: None,
    };
    if raw.optimise.is_some() {
        let checked = ProblemSpec::check_study(text, &study.optimise_context());
        study.optimise = Some(checked.map_err(std::sync::Arc::new));
    }
    Ok(study)
}

/// The pump of the study: `[pump]` (or its pump file), `[fluid]`, the heads and `[effects]`;
/// with the pump file.
fn pump_of(c: &Checker, raw: &StudyFile) -> Result<(Pump, Option<PathBuf>)> {
    let path = c.path;
    let heads = || heads_of(path, raw.inlet_head_m, raw.outlet_head_m, raw.heads);
    checked_pump(path, &raw.pump, raw.fluid.as_ref(), &raw.effects, heads)
}

/// The checked `[study]` table; the sea-state file (relative to `dir`) must exist.
fn settings_of(c: &Checker, dir: &Path, s: &StudySection) -> Result<StudySettings> {
    c.refuse_if(
        !(1..=MAX_REALISATIONS).contains(&s.realisations),
        "study.realisations",
        || {
            format!(
                "must be 1 to {MAX_REALISATIONS} (the limit per sea state or record), got {}",
                s.realisations
            )
        },
    )?;
    let dt_s = c.range("study.dt_s", s.dt_s, Range::positive(1.0))?;
    let duration_s = c.range("study.duration_s", s.duration_s, DURATION_S)?;
    let ramp_s = c.range("study.ramp_s", s.ramp_s, Range::closed(0.0, 1e6))?;
    c.refuse_if(ramp_s >= duration_s, "study.ramp_s", || {
        format!("ramp {ramp_s} s leaves nothing of the {duration_s} s record")
    })?;
    let q_req = c.range(
        "study.required_min_flow_m3_s",
        s.required_min_flow_m3_s,
        FLOW_M3_S,
    )?;
    let depth = match s.water_depth_m {
        None => f64::INFINITY,
        Some(h) => c.range("study.water_depth_m", h, Range::positive(1e4))?,
    };
    let ss_file = dir.join(&s.sea_states);
    if let Some(why) = crate::input::why_not_regular(&ss_file, "does not exist") {
        return c.fail(
            "study.sea_states",
            format!("sea-state file {} {why}", ss_file.display()),
        );
    }
    Ok(StudySettings {
        sea_states_file: ss_file,
        realisations: s.realisations,
        duration_s,
        dt_s,
        seed: s.seed,
        ramp_s,
        required_min_flow_m3_s: q_req,
        water_depth_m: depth,
        random_amplitude: s.random_amplitude,
    })
}

/// Resolution of the spectra at the study step (the synthesis refuses a coarser step;
/// checked here so the error names this file and key).
fn check_resolution(c: &Checker, s: &StudySettings, sea_states: &SeaStateSet) -> Result<()> {
    let grid = crate::sea::sea_state::default_grid_hz();
    for st in &sea_states.sea_states {
        let spec = st.spectrum(&grid)?;
        if let Err(e) = crate::sea::Realisation::new(
            &spec.spectrum,
            s.duration_s,
            s.dt_s,
            0,
            0,
            crate::sea::Amplitudes::Deterministic,
        ) {
            return c.fail(
                "study.dt_s",
                format!(
                    "sea state `{}` of {}: {e}",
                    st.name,
                    s.sea_states_file.display()
                ),
            );
        }
    }
    Ok(())
}

/// The study step must resolve the drive's body on its stiffness
/// ([`crate::solve::check::largest_resolving_dt_s`]), else it is refused naming `study.dt_s`,
/// the stiffness's key or file and the largest usable step.
fn check_body_step(c: &Checker, drive: &Drive, pump: &Pump, dt_s: f64) -> Result<()> {
    use crate::solve::check::{largest_resolving_dt_s, natural_period_s, MAX_OMEGA_DT};
    let k = drive.terms().stiffness_n_m;
    let m = pump.mass_kg() + drive.min_inertia_kg();
    match largest_resolving_dt_s(m, k) {
        Some(dt_max) if !(dt_s <= dt_max) => c.fail(
            "study.dt_s",
            format!(
                "{dt_s} s does not resolve the body: its natural period 2 pi sqrt((m + A)/k) is {:.4e} s (m + A = {m:.6e} kg with the piston, k = {k:.6e} N/m from {}), the step must be at most {MAX_OMEGA_DT} sqrt((m + A)/k): use dt_s <= {dt_max:.4e} s (or a softer body)",
                natural_period_s(m, k),
                drive.stiffness_source()
            ),
        ),
        _ => Ok(()),
    }
}

/// The drive: `[float]` or one `[drive]` kind (relative files resolved against `dir`).
fn drive_of(
    c: &Checker,
    dir: &Path,
    raw: &StudyFile,
    pump: &Pump,
    sea_states: &SeaStateSet,
    depth: f64,
) -> Result<Drive> {
    Ok(match (&raw.float, &raw.drive) {
        (Some(_), Some(_)) => return c.fail("drive", "give either [float] or [drive], not both"),
        (None, None) => return c.fail("float", "missing: give [float] or [drive]"),
        (Some(f), None) => Drive::Float(float_of(c, f, pump, depth)?),
        (None, Some(WaveDriveSection::Direct { force_per_m_n_m })) => Drive::Direct(DirectDrive {
            force_per_m_n_m: c.within(
                "drive.force_per_m_n_m",
                *force_per_m_n_m,
                -limits::MAX_FORCE_N,
                limits::MAX_FORCE_N,
            )?,
        }),
        (
            None,
            Some(WaveDriveSection::Rao {
                file,
                mass_kg,
                added_mass_kg,
                radiation_damping_n_s_m,
                stiffness_n_m,
            }),
        ) => {
            let terms = DriveTerms {
                extra_mass_kg: c.range("drive.mass_kg", *mass_kg, MASS_KG)?
                    + c.range("drive.added_mass_kg", *added_mass_kg, MASS_KG)?,
                extra_damping_n_s_m: c.range(
                    "drive.radiation_damping_n_s_m",
                    *radiation_damping_n_s_m,
                    DAMPING_N_S_M,
                )?,
                stiffness_n_m: c.range(
                    "drive.stiffness_n_m",
                    *stiffness_n_m,
                    Range::closed(0.0, 1e8),
                )?,
            };
            let f = dir.join(file);
            if let Some(why) = crate::input::why_not_regular(&f, "does not exist") {
                return c.fail("drive.file", format!("RAO file {} {why}", f.display()));
            }
            Drive::Rao(RaoDrive::read(&f, terms)?)
        }
        (None, Some(section @ WaveDriveSection::Bem { .. })) => {
            let bem = bem_settings(dir, section, depth);
            Drive::Bem(Box::new(bem_drive(c, &bem, pump, sea_states)?))
        }
    })
}

/// The checked `[float]` in water `depth` m deep.
fn float_of(c: &Checker, f: &FloatSection, pump: &Pump, depth: f64) -> Result<Float> {
    let rho = c.range(
        "float.water_density_kg_m3",
        f.water_density_kg_m3.unwrap_or(1025.0),
        SEA_WATER_KG_M3,
    )?;
    let r = c.positive("float.radius_m", f.radius_m)?;
    let r = c.within("float.radius_m", r, 0.01, limits::MAX_FLOAT_RADIUS_M)?;
    let t = c.positive("float.draft_m", f.draft_m)?;
    let t = c.within("float.draft_m", t, 0.01, limits::MAX_FLOAT_DRAFT_M)?;
    c.refuse_if(t >= depth, "float.draft_m", || {
        format!("draft {t} m reaches the sea bed ({depth} m)")
    })?;
    let m = f
        .mass_kg
        .map(|m| c.range("float.mass_kg", m, Range::positive(1e7)))
        .transpose()?;
    let ma = f
        .added_mass_kg
        .map(|m| c.range("float.added_mass_kg", m, MASS_KG))
        .transpose()?;
    let b = f
        .radiation_damping_n_s_m
        .map(|m| c.range("float.radiation_damping_n_s_m", m, DAMPING_N_S_M))
        .transpose()?;
    let tref = c.range(
        "float.reference_period_s",
        f.reference_period_s.unwrap_or(8.0),
        WAVE_PERIOD_S,
    )?;
    let fl = Float::new(
        r,
        t,
        m,
        ma,
        b,
        tref,
        depth,
        rho,
        pump.fluid.gravity_m_s2,
        pump.params.piston_mass_kg,
    )
    .map_err(|e| match e {
        crate::error::Error::Value {
            key,
            reason,
            source,
        } => crate::error::Error::Invalid {
            path: c.path.to_path_buf(),
            key,
            reason,
            source,
        },
        e => e,
    })?;
    c.refuse_if(!(fl.mass_kg > 0.0), "float.draft_m", || {
            format!(
                "the displaced mass rho pi r^2 T does not carry the piston ({} kg): ballasted mass {} kg",
                pump.params.piston_mass_kg, fl.mass_kg
            )
    })?;
    if f.mass_kg.is_some() {
        check_ballast(c, &fl, pump, rho * fl.waterplane_area_m2() * t)?;
    }
    Ok(fl)
}

/// A given `float.mass_kg` with the piston's is what the float displaces at its draft
/// (`displaced_kg`, to [`FLOAT_BALLAST_SHARE`]). The drive carries the piston's weight at
/// mid-stroke only then; any other mass leaves a static force on the rod the model does not
/// carry (a 200 kg float of 5 m radius at 2 m draft: 1.6 MN).
fn check_ballast(c: &Checker, fl: &Float, pump: &Pump, displaced_kg: f64) -> Result<()> {
    let carried_kg = fl.mass_kg + pump.params.piston_mass_kg;
    c.refuse_if((carried_kg - displaced_kg).abs() > FLOAT_BALLAST_SHARE * displaced_kg, "float.mass_kg", || {
            format!(
                "{} kg with the piston's {} kg is not the {displaced_kg:.6e} kg the float displaces at its draft (rho pi r^2 T; at most {} % apart): the float would not float at mid-stroke, and the rod would carry a static {:.4e} N the model leaves out; give the ballasted mass {:.6e} kg (or leave mass_kg out)",
                fl.mass_kg,
                pump.params.piston_mass_kg,
                100.0 * FLOAT_BALLAST_SHARE,
                (displaced_kg - carried_kg).abs() * pump.fluid.gravity_m_s2,
                displaced_kg - pump.params.piston_mass_kg
            )
    })?;
    Ok(())
}

/// The checked `[regular]`: every period inside a BEM drive's range and resolved by `dt_s`.
fn regular_of(
    c: &Checker,
    r: &RegularSection,
    drive: &Drive,
    dt_s: f64,
) -> Result<RegularSettings> {
    if let Drive::Bem(b) = drive {
        let (lo, hi) = b.data.range_rad_s();
        for (i, t) in r.periods_s.iter().enumerate() {
            let w = 2.0 * std::f64::consts::PI / t;
            if !b.in_range(w) {
                return c.fail(
                    &format!("regular.periods_s[{i}]"),
                    format!("period {t} s (omega {w:.4} rad/s) is outside the BEM range {lo:.4} to {hi:.4} rad/s of {}", b.data.file.display()),
                );
            }
            if b.data
                .clipped_damping_rad_s
                .first()
                .is_some_and(|&from| w >= from)
            {
                return c.fail(
                    &format!("regular.periods_s[{i}]"),
                    format!("period {t} s (omega {w:.4} rad/s) lies where the radiation damping of {} is negative (clipped to 0)", b.data.file.display()),
                );
            }
        }
    }
    if r.heights_m.is_empty() {
        return c.fail("regular.heights_m", "empty list");
    }
    if r.periods_s.is_empty() {
        return c.fail("regular.periods_s", "empty list");
    }
    for (i, h) in r.heights_m.iter().enumerate() {
        c.range(
            &format!("regular.heights_m[{i}]"),
            *h,
            Range::positive(30.0),
        )?;
    }
    for (i, t) in r.periods_s.iter().enumerate() {
        let t = c.range(&format!("regular.periods_s[{i}]"), *t, WAVE_PERIOD_S)?;
        if t < 10.0 * dt_s {
            return c.fail(
                &format!("regular.periods_s[{i}]"),
                format!("period {t} s is not resolved by dt_s = {dt_s} s (at least 10 steps)"),
            );
        }
    }
    Ok(RegularSettings {
        heights_m: r.heights_m.clone(),
        periods_s: r.periods_s.clone(),
        cycles: c.range("regular.cycles", r.cycles.unwrap_or(20.0), REGULAR_CYCLES)?,
    })
}

/// The checked `[tank]` (volume 0 without the table; the demand defaults to `q_req`).
fn tank_of(c: &Checker, tank: Option<&TankSection>, q_req: f64) -> Result<TankSettings> {
    Ok(TankSettings {
        volume_m3: match tank {
            Some(t) => c.range("tank.volume_m3", t.volume_m3, Range::closed(0.0, 1e9))?,
            None => 0.0,
        },
        demand_m3_s: match tank.and_then(|t| t.demand_m3_s) {
            Some(d) => c.range("tank.demand_m3_s", d, FLOW_M3_S)?,
            None => q_req,
        },
    })
}

/// The checked `[outputs]`: the sample series inside the record.
fn outputs_of(c: &Checker, o: &OutputsFile, duration_s: f64) -> Result<OutputsSection> {
    let sample_s = o
        .sample_time_series_s
        .unwrap_or_else(|| default_sample_time_series_s().min(duration_s));
    if !(sample_s > 0.0 && sample_s <= duration_s) {
        return c.fail(
            "outputs.sample_time_series_s",
            format!(
                "must be positive and at most study.duration_s ({duration_s} s), got {sample_s}"
            ),
        );
    }
    Ok(OutputsSection {
        plots: o.plots,
        sample_time_series_s: sample_s,
    })
}

/// Sizes of the run, checked before any excitation is built: samples per record, the
/// excitation held at once (sea states x realisations x samples), the regular-wave runs and
/// the total solver steps (limits in [`crate::config::limits`]). Returns the samples per
/// record.
fn check_sizes(
    path: &Path,
    raw: &StudyFile,
    n_states: usize,
    duration_s: f64,
    dt_s: f64,
) -> Result<u64> {
    let per_record = limits::checked_samples(
        path,
        "study.duration_s",
        duration_s,
        dt_s,
        limits::MAX_SERIES_SAMPLES,
    )?;
    let what = format!(
        "sea states (of {}) x realisations x samples per record",
        path.parent()
            .unwrap_or(Path::new("."))
            .join(&raw.study.sea_states)
            .display()
    );
    let held = limits::checked_product(
        path,
        "study.realisations",
        &what,
        &[
            n_states as u64,
            u64::from(raw.study.realisations),
            per_record,
        ],
        limits::MAX_STUDY_SAMPLES,
    )?;
    let mut steps = held;
    if let Some(r) = &raw.regular {
        check_regular_counts(path, r)?;
        let cycles =
            Checker { path }.range("regular.cycles", r.cycles.unwrap_or(20.0), REGULAR_CYCLES)?;
        for (i, t) in r.periods_s.iter().enumerate() {
            let key = format!("regular.periods_s[{i}]");
            let extent = raw.study.ramp_s.max(2.0 * t) + cycles * t;
            let n = limits::checked_samples(path, &key, extent, dt_s, limits::MAX_SERIES_SAMPLES)?;
            let runs = r.heights_m.len() as u64;
            steps = steps.saturating_add(n.saturating_mul(runs));
        }
    }
    if steps > limits::MAX_STUDY_STEPS {
        return Err(crate::error::Error::invalid(
            path,
            "study.realisations",
            format!(
                "the study takes {steps} solver steps (Monte Carlo and regular waves), above the limit of {}",
                limits::MAX_STUDY_STEPS
            ),
        ));
    }
    Ok(per_record)
}

/// Most entries of `regular.periods_s`: a transfer function is resolved by far fewer.
pub const MAX_REGULAR_PERIODS: usize = 1000;
/// Most entries of `regular.heights_m`.
pub const MAX_REGULAR_HEIGHTS: usize = 100;

/// The lists of `[regular]` are at most [`MAX_REGULAR_PERIODS`] periods and
/// [`MAX_REGULAR_HEIGHTS`] heights long, checked before any entry is.
fn check_regular_counts(path: &Path, r: &RegularSection) -> Result<()> {
    let c = Checker { path };
    for (key, n, max) in [
        ("regular.periods_s", r.periods_s.len(), MAX_REGULAR_PERIODS),
        ("regular.heights_m", r.heights_m.len(), MAX_REGULAR_HEIGHTS),
    ] {
        if n > max {
            return c.fail(
                key,
                format!(
                    "{n} entries, above the limit of {max} (a transfer function needs far fewer)"
                ),
            );
        }
    }
    Ok(())
}

/// The solver steps of a record study: records x realisations x `per_record` samples (from
/// [`check_sizes`]), at most [`limits::MAX_STUDY_STEPS`] (records are streamed, so only the
/// steps are bounded).
fn check_record_steps(path: &Path, raw: &StudyFile, records: usize, per_record: u64) -> Result<()> {
    limits::checked_product(
        path,
        "study.realisations",
        "solver steps: records x realisations x samples per record",
        &[
            records as u64,
            u64::from(raw.study.realisations),
            per_record,
        ],
        limits::MAX_STUDY_STEPS,
    )?;
    Ok(())
}

/// The part of a spectrum that must lie inside a drive table: all but this share of the
/// variance at each end.
const RAO_TAIL_SHARE: f64 = 0.001;

/// An RAO table must cover the frequencies that carry each sea state's variance (all but
/// [`RAO_TAIL_SHARE`] at each end); outside the table the force would be extrapolated.
fn check_rao_covers(path: &Path, rao: &RaoDrive, sets: &SeaStateSet) -> Result<()> {
    let grid = crate::sea::sea_state::default_grid_hz();
    let (lo, hi) = (rao.freq_hz[0], rao.freq_hz[rao.freq_hz.len() - 1]);
    for st in &sets.sea_states {
        let spec = st.spectrum(&grid)?.spectrum;
        let parts: Vec<f64> = spec
            .density_m2_hz()
            .iter()
            .zip(spec.bin_width_hz())
            .map(|(s, w)| s * w)
            .collect();
        let total: f64 = parts.iter().sum();
        let mut acc = 0.0;
        let (mut f_lo, mut f_hi) = (None, None);
        for (f, p) in spec.freq_hz().iter().zip(&parts) {
            acc += p;
            if f_lo.is_none() && acc > RAO_TAIL_SHARE * total {
                f_lo = Some(*f);
            }
            if f_hi.is_none() && acc >= (1.0 - RAO_TAIL_SHARE) * total {
                f_hi = Some(*f);
            }
        }
        let (Some(f_lo), Some(f_hi)) = (f_lo, f_hi) else {
            continue;
        };
        if f_lo < lo || f_hi > hi {
            return Err(crate::error::Error::invalid(
                path,
                "drive.file",
                format!(
                    "the RAO table {} covers {lo} to {hi} Hz but sea state `{}` of {} has its energy from {f_lo} to {f_hi} Hz: extend the table",
                    rao.file.display(),
                    st.name,
                    sets.file.display()
                ),
            ));
        }
    }
    Ok(())
}

/// The `[drive] kind = "bem"` settings, resolved.
struct BemSettings<'a> {
    file: PathBuf,
    dof: &'a str,
    radiation: Radiation,
    mass_kg: Option<f64>,
    density_kg_m3: f64,
    depth_m: f64,
    body: Option<i64>,
    length_scale_m: Option<f64>,
    period_output: Option<bool>,
    /// `min_frequency_rad_s`, `max_frequency_rad_s`.
    caps: (Option<f64>, Option<f64>),
}

/// The `[drive] kind = "bem"` section resolved against the study's folder and depth.
fn bem_settings<'a>(dir: &Path, section: &'a WaveDriveSection, depth: f64) -> BemSettings<'a> {
    let WaveDriveSection::Bem {
        file,
        dof,
        radiation,
        mass_kg,
        water_density_kg_m3,
        body,
        length_scale_m,
        wamit_period_output,
        min_frequency_rad_s,
        max_frequency_rad_s,
    } = section
    else {
        unreachable!("bem_settings takes a `kind = \"bem\"` section")
    };
    BemSettings {
        file: dir.join(file),
        dof,
        radiation: *radiation,
        mass_kg: *mass_kg,
        density_kg_m3: water_density_kg_m3.unwrap_or(1025.0),
        depth_m: depth,
        body: *body,
        length_scale_m: *length_scale_m,
        period_output: *wamit_period_output,
        caps: (*min_frequency_rad_s, *max_frequency_rad_s),
    }
}

/// The reading options of `[drive] kind = "bem"`, each key inside its documented range.
fn bem_options(c: &Checker, s: &BemSettings, rho: f64, g: f64) -> Result<BemOptions> {
    let body = match s.body {
        Some(b) if !(1..=MAX_BEM_BODIES as i64).contains(&b) => {
            return c.fail(
                "drive.body",
                format!("must be a body number 1 to {MAX_BEM_BODIES}, got {b}"),
            )
        }
        b => b.map(|b| b as u32),
    };
    let omega =
        |key: &str, v: Option<f64>, range: Range| v.map(|v| c.range(key, v, range)).transpose();
    Ok(BemOptions {
        dof: s.dof.to_string(),
        body,
        density_kg_m3: rho,
        gravity_m_s2: g,
        length_scale_m: omega(
            "drive.length_scale_m",
            s.length_scale_m,
            Range::positive(MAX_LENGTH_SCALE_M),
        )?,
        period_output: s.period_output,
        caps: FrequencyCaps {
            min_rad_s: omega(
                "drive.min_frequency_rad_s",
                s.caps.0,
                Range::closed(0.0, MAX_BEM_OMEGA_RAD_S),
            )?,
            max_rad_s: omega(
                "drive.max_frequency_rad_s",
                s.caps.1,
                Range::positive(MAX_BEM_OMEGA_RAD_S),
            )?,
        },
    })
}

/// Read the BEM file and check it against the study: density, gravity, depth, mass, and
/// every sea state's energy inside the file's frequency range.
fn bem_drive(
    c: &Checker,
    s: &BemSettings,
    pump: &Pump,
    sea_states: &SeaStateSet,
) -> Result<BemDrive> {
    let rho = c.range(
        "drive.water_density_kg_m3",
        s.density_kg_m3,
        SEA_WATER_KG_M3,
    )?;
    if let Some(why) = crate::input::why_not_regular(&s.file, "does not exist") {
        return c.fail("drive.file", format!("BEM file {} {why}", s.file.display()));
    }
    let g = pump.fluid.gravity_m_s2;
    let opts = bem_options(c, s, rho, g)?;
    let data = BemData::read_with(&s.file, &opts)?;
    let name = s.file.display();
    let same =
        |a: f64, b: f64| (a.is_infinite() && b.is_infinite()) || (a - b).abs() <= 1e-6 * b.abs();
    if let Some(r) = data.density_kg_m3.filter(|&r| !same(r, rho)) {
        return c.fail(
            "drive.water_density_kg_m3",
            format!(
                "{name} was computed for rho = {r} kg/m^3, the study's sea water is {rho} kg/m^3"
            ),
        );
    }
    if let Some(fg) = data.gravity_m_s2.filter(|&fg| !same(fg, g)) {
        return c.fail(
            "fluid.gravity_m_s2",
            format!("{name} was computed for g = {fg} m/s^2, the study has {g} m/s^2"),
        );
    }
    if let Some(h) = data.water_depth_m.filter(|&h| !same(h, s.depth_m)) {
        return c.fail(
            "study.water_depth_m",
            format!(
                "{name} was computed for a water depth of {h} m, the study has {} m",
                s.depth_m
            ),
        );
    }
    let mass = match (s.mass_kg, data.mass_kg) {
        (Some(m), _) => c.range("drive.mass_kg", m, Range::positive(1e7))?,
        (None, Some(m)) => m - pump.params.piston_mass_kg,
        (None, None) => {
            return c.fail(
                "drive.mass_kg",
                format!("required: {name} has no inertia matrix"),
            )
        }
    };
    if mass.is_nan() || mass <= 0.0 {
        return c.fail(
            "drive.mass_kg",
            format!("the body mass less the piston's is {mass} kg"),
        );
    }
    let drive = BemDrive::new(data, mass, s.radiation)?;
    check_bem_band(c, &drive, sea_states)?;
    Ok(drive)
}

/// Every sea state's energy inside the BEM file's frequency range and clear of its clipped
/// negative damping.
fn check_bem_band(c: &Checker, drive: &BemDrive, sea_states: &SeaStateSet) -> Result<()> {
    let name = drive.data.file.display();
    let grid = crate::sea::sea_state::default_grid_hz();
    for st in &sea_states.sea_states {
        let spec = st.spectrum(&grid)?;
        if let Some((from, share)) = drive.clipped_in_band(&spec.spectrum) {
            return c.fail(
                "drive.file",
                format!(
                    "sea state `{}`: {:.2} % of its variance lies at or above {from:.4} rad/s, where the radiation damping of {name} is negative (clipped to 0): negative damping inside the wave band is refused",
                    st.name,
                    100.0 * share
                ),
            );
        }
        let out = drive.energy_outside(&spec.spectrum);
        if out > RANGE_TOLERANCE {
            let (lo, hi) = drive.data.range_rad_s();
            return c.fail(
                "drive.file",
                format!(
                    "sea state `{}`: {:.2} % of its variance lies outside the frequency range {lo:.4} to {hi:.4} rad/s of {name} (at most {} % allowed; extend the BEM run)",
                    st.name,
                    100.0 * out,
                    100.0 * RANGE_TOLERANCE
                ),
            );
        }
    }
    Ok(())
}
