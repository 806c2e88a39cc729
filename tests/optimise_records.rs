//! Design on the record (`[optimise]` on a record study): the record model's figures equal
//! `wavepump study`'s for the same pump, the tank constraints equal closed forms, the SQP
//! meets an availability constraint at a closed-form optimum and on NDBC records (active, and
//! exact availability held), the swarm lowers the tank volume, the optimum is the same for 1
//! and 2 threads, and record constraints are refused on scatter studies.

mod common;

use common::{STUDY_FLOAT, STUDY_PUMP};
use std::path::{Path, PathBuf};
use wavepump::optimise::global::SwarmOptions;
use wavepump::optimise::{
    optimise, ConstraintKind, DesignModel, DesignProblem, OptimiseSection, PumpDesignProblem,
    RecordContinuity, RecordModel, SeaStateMetrics, SolverChoice,
};
use wavepump::pump::PumpParams;
use wavepump::study::config::TankSettings;
use wavepump::study::record_study::run_record_study;

/// The study around the shared NRC pump and float (tests/common), cavitation on.
const STUDY_REST: &str = r#"
[study]
sea_states = "sea.toml"
realisations = 1
duration_s = 120.0
dt_s = 0.05
seed = 20260101
ramp_s = 20.0
required_min_flow_m3_s = 0.0002
water_depth_m = 20.0
[tank]
volume_m3 = 1.0
[outputs]
plots = false
"#;

/// A record study on three days of the NDBC month (72 hourly records, about two thirds of
/// them meeting 0.2 L/s with the NRC pump) with the `[optimise]` table `optimise`.
fn ndbc_study(optimise: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let month = std::fs::canonicalize("sea-states/data/mhkit_ndbc_swden_2018-01.txt").unwrap();
    std::fs::write(
        dir.path().join("sea.toml"),
        format!(
            "name = \"m\"\n[[records]]\nkind = \"ndbc\"\nfiles = [{:?}]\nstart = \"2018-01-04T00:00Z\"\nend = \"2018-01-07T00:00Z\"\n",
            month.display().to_string()
        ),
    )
    .unwrap();
    let p = dir.path().join("study.toml");
    let study = format!(
        "name = \"rec-opt\"\n{STUDY_PUMP}[effects.cavitation]\nenabled = true\n{STUDY_FLOAT}{STUDY_REST}"
    );
    std::fs::write(&p, format!("{study}\n{optimise}")).unwrap();
    (dir, p)
}

fn record_problem(path: &Path) -> PumpDesignProblem<RecordModel> {
    let study = wavepump::study::load_study(path).unwrap();
    let text = std::fs::read_to_string(path).unwrap();
    let spec = OptimiseSection::from_study_text(path, &text)
        .unwrap()
        .validate(path, true)
        .unwrap();
    spec.check_records(path, true).unwrap();
    PumpDesignProblem::new(spec, RecordModel::new(&study, 0, 1).unwrap())
}

const AVAILABILITY_TABLE: &str = r#"
[optimise]
objective = "minimise_swept_volume"
[optimise.variables.piston_diameter_m]
min = 0.035
max = 0.10
start = 0.0635
[optimise.constraints.availability]
min = 0.6
[optimise.constraints.tank]
demand_met_share_min = 0.5
volume_needed_max_m3 = 100.0
[optimise.solver]
particles = 6
swarm_iterations = 4
polish_iterations = 20
"#;

#[test]
fn record_model_figures_equal_the_record_study() {
    let (_d, p) = ndbc_study(AVAILABILITY_TABLE);
    let problem = record_problem(&p);
    let study = wavepump::study::load_study(&p).unwrap();
    let r = run_record_study(&study, false).unwrap();
    assert_eq!(r.rows.len(), 72);
    // The study's pump is the design x = start (D = 0.0635).
    let a = problem.assess_on(&problem.model, &[0.0635]);
    let (ev, fig) = (a.evaluation, a.records);
    let fig = fig.expect("a record model gives record figures");
    let s = &r.summary;
    assert_eq!(fig.availability, s.availability);
    assert_eq!(fig.tank, s.tank);
    // The same flows record by record.
    let metrics = problem.model.metrics(&study.pump.params);
    for (m, row) in metrics.iter().zip(&r.rows) {
        assert_eq!(m.mean_flow_m3_s, vec![row.mean_flow_m3_s]);
        assert_eq!(m.weight, row.duration_weight_s);
    }
    // Constraint values: the soft availability never above the exact one; the tank's.
    let info = problem.constraint_info();
    let value = |k: ConstraintKind| ev.values[info.iter().position(|c| c.kind == k).unwrap()];
    let soft = value(ConstraintKind::Availability);
    assert!(
        soft <= s.availability && soft > s.availability - 0.2,
        "{soft}"
    );
    assert_eq!(
        value(ConstraintKind::TankDemandMetShare),
        s.tank.demand_met_share
    );
    assert_eq!(
        value(ConstraintKind::TankVolumeNeeded),
        s.tank.volume_needed_m3.p100
    );
    assert!(
        s.availability > 0.4 && s.availability < 0.9,
        "{}",
        s.availability
    );
}

#[test]
fn sqp_meets_availability_on_records_identically_for_1_and_2_threads() {
    let (_d, p) = ndbc_study(AVAILABILITY_TABLE);
    let problem = record_problem(&p);
    let start = problem.evaluate(&[0.0635]);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| optimise(&problem, SolverChoice::Sqp, &|_, _| {}))
            .unwrap()
    };
    let one = run(1);
    let two = run(2);
    assert_eq!(one.optimum.x, two.optimum.x);
    assert_eq!(one.optimum.objective, two.optimum.objective);
    assert_eq!(one.records, two.records);
    let o = &one.optimum;
    assert!(o.converged, "{:?}", o.stop_reason);
    assert!(o.objective < start.objective);
    let a = o
        .constraints
        .iter()
        .find(|c| c.kind == ConstraintKind::Availability)
        .unwrap();
    assert!(a.active, "availability not active: g = {}", a.g);
    // The exact availability at the optimum holds the limit (the soft bound is below it).
    let fig = one.records.unwrap();
    assert!(fig.availability >= 0.6, "{}", fig.availability);
    // The out-of-sample check (fresh seeds, 2 x realisations) reports record figures too.
    let oos = one.out_of_sample.unwrap();
    assert!(oos.records.is_some());
    assert_eq!(oos.realisation_factor, 2);
}

#[test]
fn swarm_lowers_the_tank_volume_needed_on_records() {
    let (_d, p) = ndbc_study(
        r#"
[optimise]
objective = "minimise_tank_volume"
objective_tank_share = 0.99
[optimise.variables.piston_diameter_m]
min = 0.04
max = 0.06
start = 0.045
[optimise.solver]
particles = 6
swarm_iterations = 4
polish_iterations = 20
"#,
    );
    let problem = record_problem(&p);
    let start = problem.evaluate(&[0.045]);
    let report = optimise(&problem, SolverChoice::Swarm, &|_, _| {}).unwrap();
    let o = &report.optimum;
    assert!(start.objective > 0.0);
    assert!(
        o.objective < 0.5 * start.objective,
        "{} vs {}",
        o.objective,
        start.objective
    );
    // The objective is the p99 volume of the record figures at the optimum.
    let fig = report.records.unwrap();
    assert_eq!(o.objective, fig.tank.volume_needed_m3.p99);
}

/// Records of one hour each whose flows scale with the bore area: q_i = c_i (D / D0)^2;
/// with `spread` a > 0, two realisations q_i (1 + a) and q_i (1 - a) (a pooled relative sd of
/// a sqrt 2 per realisation); `fresh_scale`: the out-of-sample model's flows are these times
/// the factor (a fresh check that must fail when the factor is below 1 at an active limit).
struct ScaledFlows {
    base: PumpParams,
    c: Vec<f64>,
    tank: TankSettings,
    spread: f64,
    fresh_scale: Option<f64>,
}

impl DesignModel for ScaledFlows {
    fn base_params(&self) -> &PumpParams {
        &self.base
    }
    fn vapour_pressure_pa(&self) -> f64 {
        1228.0
    }
    fn metrics(&self, p: &PumpParams) -> Vec<SeaStateMetrics> {
        let s = (p.piston_diameter_m / self.base.piston_diameter_m).powi(2);
        let a = self.spread;
        self.c
            .iter()
            .map(|c| SeaStateMetrics {
                weight: 3600.0,
                mean_flow_m3_s: if a > 0.0 {
                    vec![c * s * (1.0 + a), c * s * (1.0 - a)]
                } else {
                    vec![c * s]
                },
                peak_rod_force_n: vec![0.0],
                min_abs_chamber_pressure_pa: vec![1e5],
                impacts_per_hour: vec![0.0],
                leakage_share: Vec::new(),
                violation: None,
            })
            .collect()
    }
    fn fresh(&self, _: u64, _: usize) -> Option<Box<dyn DesignModel>> {
        self.fresh_scale.map(|f| {
            Box::new(ScaledFlows {
                base: self.base.clone(),
                c: self.c.iter().map(|c| c * f).collect(),
                tank: self.tank,
                spread: self.spread,
                fresh_scale: None,
            }) as Box<dyn DesignModel>
        })
    }
    fn records(&self) -> Option<RecordContinuity> {
        Some(RecordContinuity {
            required_min_flow_m3_s: 1.0,
            tank: self.tank,
        })
    }
}

fn scaled_problem(c: Vec<f64>, tank: TankSettings, table: &str) -> PumpDesignProblem<ScaledFlows> {
    noisy_problem(c, tank, table, (0.0, None))
}

/// [`scaled_problem`] with the realisations' `spread` and the fresh model's scale.
fn noisy_problem(
    c: Vec<f64>,
    tank: TankSettings,
    table: &str,
    (spread, fresh_scale): (f64, Option<f64>),
) -> PumpDesignProblem<ScaledFlows> {
    let path = Path::new("closed-form.toml");
    let spec = OptimiseSection::from_study_text(path, table)
        .unwrap()
        .validate(path, false)
        .unwrap();
    let study =
        wavepump::study::load_study(Path::new("studies/ndbc-jan-2018-records.toml")).unwrap();
    PumpDesignProblem::new(
        spec,
        ScaledFlows {
            base: study.pump.params,
            c,
            tank,
            spread,
            fresh_scale,
        },
    )
}

#[test]
fn tank_constraints_equal_closed_forms() {
    // Square-wave inflow: 6 h at 0.5, 6 h at 2 (x 4 cycles), demand 1: each low phase is a
    // deficit of 0.5 x 6 h = 10,800 m^3, refilled in the high phase (surplus 1 x 6 h).
    let c: Vec<f64> = (0..48)
        .map(|i| if (i / 6) % 2 == 0 { 0.5 } else { 2.0 })
        .collect();
    let tank = TankSettings {
        volume_m3: 3600.0,
        demand_m3_s: 1.0,
    };
    let table = r#"
[optimise]
objective = "minimise_swept_volume"
[optimise.variables.piston_diameter_m]
min = 0.03
max = 0.1
start = 0.0635
[optimise.constraints.tank]
demand_met_share_min = 0.1
volume_needed_max_m3 = 5400.0
"#;
    let problem = scaled_problem(c, tank, table);
    let ev = problem.evaluate(&[0.0635]);
    let info = problem.constraint_info();
    let value = |k: ConstraintKind| ev.values[info.iter().position(|c| c.kind == k).unwrap()];
    // p100 = the deficit of one low phase.
    assert!((value(ConstraintKind::TankVolumeNeeded) - 10_800.0).abs() < 1e-9);
    // A 3600 m^3 tank bridges 3600 / 0.5 = 7200 s of each 6 h low phase: met
    // (6 h + 2 h) / 12 h of the time.
    let met = value(ConstraintKind::TankDemandMetShare);
    assert!((met - 8.0 / 12.0).abs() < 1e-12, "{met}");
    // Smallest bore with p100 <= 5400 m^3: (1 - 0.5 s) 21,600 = 5400, s = (D / D0)^2 = 1.5.
    let report = optimise(&problem, SolverChoice::Sqp, &|_, _| {}).unwrap();
    let d_star = 0.0635 * 1.5f64.sqrt();
    let d = report.optimum.x[0];
    assert!((d - d_star).abs() < 1e-4 * d_star, "{d} vs {d_star}");
    let fig = report.records.unwrap();
    assert!((fig.tank.volume_needed_m3.p100 - 5400.0).abs() < 1.0);
}

#[test]
fn soft_availability_optimum_is_the_closed_form_for_both_solvers() {
    // Half the records at 2 (always met), half at 0.8 (D / D0)^2; q_min = 1 and smoothing
    // 0.1: availability 0.75 needs S(t) = 0.5 on the low half, t = 0.5, q = 1.05.
    let (c, tank, table) = half_met_table(
        "[optimise.solver]\nparticles = 8\nswarm_iterations = 10\npolish_iterations = 60\n",
    );
    let problem = scaled_problem(c, tank, &table);
    let d_star = 0.0635 * (1.05f64 / 0.8).sqrt();
    let sqp = optimise(&problem, SolverChoice::Sqp, &|_, _| {}).unwrap();
    assert!(
        (sqp.optimum.x[0] - d_star).abs() < 1e-4 * d_star,
        "{}",
        sqp.optimum.x[0]
    );
    assert_eq!(sqp.records.unwrap().availability, 1.0);
    let opts = SwarmOptions::from(&problem.spec.solver);
    let swarm = wavepump::optimise::global::solve(&problem, &opts, &|_, _| {}).unwrap();
    assert!(
        (swarm.x[0] - d_star).abs() < 5e-3 * d_star,
        "{}",
        swarm.x[0]
    );
}

fn refused(study_file: &str, table: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("s.toml");
    std::fs::write(&p, table).unwrap();
    let r = OptimiseSection::from_study_text(&p, table).and_then(|s| s.validate(&p, true));
    match r {
        Err(e) => e.to_string(),
        Ok(spec) => spec
            .check_records(Path::new(study_file), false)
            .unwrap_err()
            .to_string(),
    }
}

#[test]
fn record_keys_are_checked_and_refused_on_scatter_studies() {
    let head = "[optimise]\nobjective = \"minimise_swept_volume\"\n[optimise.variables.piston_diameter_m]\nmin = 0.03\nmax = 0.1\n";
    // (the [optimise] table, every text its refusal must contain)
    let cases: Vec<(String, &[&str])> = vec![
        (
            format!("{head}[optimise.constraints.availability]\nmin = 0.9\n"),
            &["optimise.constraints.availability", "[[records]]"],
        ),
        (
            format!("{head}[optimise.constraints.tank]\nshare = 0.9\n"),
            &["give demand_met_share_min"],
        ),
        (
            format!("{head}[optimise.constraints.tank]\nvolume_needed_max_m3 = 5.0\nshare = 1.5\n"),
            &["optimise.constraints.tank.share", "(0, 1]"],
        ),
        (
            head.replace(
                "objective = \"minimise_swept_volume\"\n",
                "objective = \"minimise_swept_volume\"\nobjective_tank_share = 0.9\n",
            ),
            &["objective_tank_share"],
        ),
        (
            head.replace("minimise_swept_volume", "minimise_tank_volume"),
            &["optimise.objective", "record study"],
        ),
        (
            format!("{head}[optimise.constraints.availability]\nmin = 0.9\nsmoothing = 2.0\n"),
            &["optimise.constraints.availability.smoothing"],
        ),
        (
            format!("{head}[optimise.constraints.availability]\nmin = 0.9\nconfidence = 0.3\n"),
            &["optimise.constraints.availability.confidence", "[0.5, 0.9999]"],
        ),
        (
            format!("{head}[optimise.constraints.tank]\ndemand_met_share_min = 0.9\nconfidence = 0.9\nmargin = 0.01\n"),
            &["optimise.constraints.tank.margin", "not both"],
        ),
    ];
    for (table, needles) in &cases {
        let e = refused("studies/lords-cove.toml", table);
        assert!(needles.iter().all(|n| e.contains(n)), "{table}\n-> {e}");
    }
}

/// Half the records at 2 (always met), half at 0.8 (D / D0)^2, q_min = 1, smoothing 0.1, as
/// in `soft_availability_optimum_is_the_closed_form_for_both_solvers`, the availability
/// table given `extra` keys.
fn half_met_table(extra: &str) -> (Vec<f64>, TankSettings, String) {
    let c: Vec<f64> = (0..20)
        .map(|i| if i % 2 == 0 { 2.0 } else { 0.8 })
        .collect();
    let tank = TankSettings {
        volume_m3: 0.0,
        demand_m3_s: 1.0,
    };
    let table = format!(
        "[optimise]\nobjective = \"minimise_swept_volume\"\n[optimise.variables.piston_diameter_m]\nmin = 0.03\nmax = 0.1\nstart = 0.09\n[optimise.constraints.availability]\nmin = 0.75\nsmoothing = 0.1\n{extra}"
    );
    (c, tank, table)
}

/// The cubic smoothstep of the soft availability, S(t) on [0, 1].
fn smoothstep(t: f64) -> f64 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

#[test]
fn confidence_bound_is_the_statistic_less_z_standard_errors_of_the_closed_form() {
    // Two realisations q (1 +- a) per record: the pooled relative sd is a sqrt 2 exactly,
    // and each record's mean flow has sd a q. The soft availability of 10 low records at q
    // (the high ones never move) has variance Var S((q (1 + a Z) - 1) / 0.1) / 40, computed
    // here by quadrature over Z (independent of the bootstrap that the model uses).
    let a = 0.05;
    let (c, tank, table) = half_met_table("confidence = 0.95\n");
    let problem = noisy_problem(c, tank, &table, (a, None));
    let report = optimise(&problem, SolverChoice::Sqp, &|_, _| {}).unwrap();
    let o = &report.optimum;
    let av = &o.constraints[0];
    assert_eq!(av.kind, ConstraintKind::Availability);
    let u = av
        .uncertainty
        .expect("a confidence constraint reports its uncertainty");
    let se = u.standard_error.unwrap();
    let z = 1.644_853_627;
    assert!((u.bound - (u.statistic - z * se)).abs() < 1e-8, "{u:?}");
    assert_eq!(av.value, u.bound);
    assert!(av.active && (u.bound - 0.75).abs() < 1e-4, "{u:?}");
    let noise = report.flow_noise.expect("the noise used is reported");
    assert!((noise.relative_sd - a * 2f64.sqrt()).abs() < 1e-12);
    // The quadrature SE at the optimum.
    let q = 0.8 * (o.x[0] / 0.0635).powi(2);
    let (n, lo, hi) = (4000, -8.0, 8.0);
    let h = (hi - lo) / n as f64;
    let (mut m1, mut m2) = (0.0, 0.0);
    for i in 0..n {
        let zi = lo + (i as f64 + 0.5) * h;
        let p = (-0.5 * zi * zi).exp() * h / (2.0 * std::f64::consts::PI).sqrt();
        let s = smoothstep((q * (1.0 + a * zi) - 1.0) / 0.1);
        m1 += p * s;
        m2 += p * s * s;
    }
    let se_ref = ((m2 - m1 * m1) / 40.0).sqrt();
    assert!(
        (se - se_ref).abs() < 0.15 * se_ref,
        "bootstrap SE {se} vs quadrature {se_ref}"
    );
    // The bound costs bore: the plain optimum is q = 1.05, D0 sqrt(1.05 / 0.8).
    let d_plain = 0.0635 * (1.05f64 / 0.8).sqrt();
    assert!(o.x[0] > d_plain * 1.001, "{} vs {d_plain}", o.x[0]);
}

#[test]
fn an_out_of_sample_shortfall_is_flagged_on_every_record() {
    // The plain optimum sits on its limit; fresh flows 3 % lower must fail the check (and
    // equal flows pass it), judged on the plain statistic of all 20 records.
    let (c, tank, table) = half_met_table("");
    for (scale, pass) in [(0.97, false), (1.0, true)] {
        let problem = noisy_problem(c.clone(), tank, &table, (0.0, Some(scale)));
        let report = optimise(&problem, SolverChoice::Sqp, &|_, _| {}).unwrap();
        let oos = report.out_of_sample.expect("a fresh model is checked");
        let rc = oos.records_check.as_ref().expect("a record model's check");
        assert_eq!(rc.records_checked, 20);
        assert_eq!(rc.passed, pass, "{rc:?}");
        assert_eq!(oos.passed(), pass);
        let av = &rc.constraints[0];
        assert_eq!(av.name, ConstraintKind::Availability);
        assert_eq!(av.passed, pass);
        assert_eq!(oos.violated.contains(&ConstraintKind::Availability), !pass);
        if !pass {
            assert!(av.statistic < 0.75 - 1e-3 && av.margin < 0.0, "{av:?}");
        }
    }
}

#[test]
fn confidence_optimum_on_ndbc_records_holds_out_of_sample() {
    // 72 NDBC records, one 120 s realisation each: the flow noise comes from a pilot of the
    // start design on 2 realisations; at 99 % confidence the optimum's availability on fresh
    // seeds (2 realisations per record) stays above its limit, where the plain optimum sits
    // on the limit in sample and is only reported.
    let table = AVAILABILITY_TABLE.replace(
        "[optimise.constraints.availability]\nmin = 0.6\n",
        "[optimise.constraints.availability]\nmin = 0.6\nconfidence = 0.99\n",
    );
    let (_d, p) = ndbc_study(&table);
    let problem = record_problem(&p).with_flow_noise().unwrap();
    let noise = problem.model.flow_noise().expect("the pilot's noise");
    assert!(noise.degrees_of_freedom >= 30, "{noise:?}");
    assert!(
        noise.relative_sd > 0.0 && noise.relative_sd < 0.5,
        "{noise:?}"
    );
    let conf = optimise(&problem, SolverChoice::Sqp, &|_, _| {}).unwrap();
    let (_d2, p2) = ndbc_study(AVAILABILITY_TABLE);
    let plain = optimise(&record_problem(&p2), SolverChoice::Sqp, &|_, _| {}).unwrap();
    let u = conf.optimum.constraints[0].uncertainty.unwrap();
    let se = u.standard_error.unwrap();
    assert!(se > 1e-4 && se < 0.1, "{u:?}");
    assert!(u.statistic >= 0.6 + 2.3 * se, "{u:?}");
    assert!(
        conf.optimum.x[0] > plain.optimum.x[0],
        "the bound costs bore"
    );
    let oos = conf.out_of_sample.unwrap();
    let rc = oos.records_check.unwrap();
    assert_eq!((rc.records_checked, rc.realisations_per_record), (72, 2));
    assert!(rc.passed, "{rc:?}");
    assert!(rc.constraints[0].standard_error.unwrap() > 0.0);
    assert!(plain.out_of_sample.unwrap().records_check.is_some());
}

#[test]
fn table_evaluation_is_refused_where_the_table_cannot_answer() {
    let head = "[optimise]\nobjective = \"minimise_swept_volume\"\nevaluation = \"table\"\n[optimise.variables.piston_diameter_m]\nmin = 0.03\nmax = 0.1\n";
    let e = refused("studies/lords-cove.toml", head);
    assert!(
        e.contains("optimise.evaluation") && e.contains("record study"),
        "{e}"
    );
    let p = Path::new("s.toml");
    let table = format!("{head}[optimise.constraints.cavitation]\nmargin_pa = 2000.0\n");
    let spec = OptimiseSection::from_study_text(p, &table)
        .unwrap()
        .validate(p, true)
        .unwrap();
    let e = spec.check_records(p, true).unwrap_err().to_string();
    assert!(
        e.contains("optimise.evaluation") && e.contains("cavitation"),
        "{e}"
    );
    let ok = OptimiseSection::from_study_text(p, head)
        .unwrap()
        .validate(p, true)
        .unwrap();
    assert!(ok.check_records(p, true).is_ok());
}

/// 150 hourly parametric records (JONSWAP, Hs 0.4 to 2.6 m, Tp 4.5 to 10 s along two slow
/// cycles) in `dir`, as `sea.toml`.
fn parametric_records(dir: &Path) {
    let mut s = String::from("time,hs_m,tp_s\n");
    for i in 0..150 {
        let (d, h) = (1 + i / 24, i % 24);
        let (a, b) = ((i as f64 / 19.0).sin(), (i as f64 / 11.0 + 1.0).cos());
        let (hs, tp) = (1.5 + 1.1 * a, 7.25 + 1.75 * b + 0.5 * a);
        s.push_str(&format!("2030-01-{d:02}T{h:02}:00:00Z,{hs:.3},{tp:.3}\n"));
    }
    std::fs::write(dir.join("h.csv"), s).unwrap();
    let sea = "name = \"h\"\n[[records]]\nkind = \"csv\"\nfiles = [\"h.csv\"]\n";
    std::fs::write(dir.join("sea.toml"), sea).unwrap();
}

/// A table model seen as if its records were independent: the nodes' common error left out
/// of the bound (the default [`DesignModel::design_metrics_with_noise`]), as before the fix.
struct RecordsIndependent<'a>(&'a wavepump::optimise::TableModel);

impl DesignModel for RecordsIndependent<'_> {
    fn base_params(&self) -> &PumpParams {
        self.0.base_params()
    }
    fn vapour_pressure_pa(&self) -> f64 {
        self.0.vapour_pressure_pa()
    }
    fn metrics(&self, params: &PumpParams) -> Vec<SeaStateMetrics> {
        self.0.metrics(params)
    }
    fn fresh(&self, offset: u64, factor: usize) -> Option<Box<dyn DesignModel>> {
        self.0.fresh(offset, factor)
    }
    fn records(&self) -> Option<RecordContinuity> {
        self.0.records()
    }
    fn flow_noise(&self) -> Option<wavepump::optimise::FlowNoise> {
        self.0.flow_noise()
    }
}

#[test]
fn table_optimum_on_a_small_record_verifies_exactly() {
    // The SQP on the table (grid and streams fixed across designs, flow noise from its
    // nodes), availability >= 0.6 at 95 % confidence; the optimum is then simulated exactly
    // on every record with a fresh seed and 2 realisations, and holds. It holds because the
    // bound carries the table's own error: the nodes' Monte Carlo error, common to the
    // records they serve (without it the optimum failed: 62.7 % exact against 73.3 % on the
    // table, docs/optimise.md), and the statistic is the one exact runs give.
    let dir = tempfile::tempdir().unwrap();
    parametric_records(dir.path());
    let rest = STUDY_REST.replace("duration_s = 120.0", "duration_s = 60.0");
    let opt = AVAILABILITY_TABLE
        .replace("[optimise.constraints.availability]\nmin = 0.6\n", "[optimise.constraints.availability]\nmin = 0.6\nconfidence = 0.95\n")
        .replace("[optimise.constraints.tank]\ndemand_met_share_min = 0.5\nvolume_needed_max_m3 = 100.0\n", "")
        .replace("[optimise]\n", "[optimise]\nevaluation = \"table\"\ncheck_realisation_factor = 2\n");
    let table = "[table]\nflow_standard_error = 0.01\navailability_standard_error = 0.01\nmax_realisations = 64\n";
    let p = dir.path().join("study.toml");
    let text = format!("name = \"tab-opt\"\n{STUDY_PUMP}[effects.cavitation]\nenabled = true\n{STUDY_FLOAT}{rest}\n{opt}{table}");
    std::fs::write(&p, text).unwrap();
    let study = wavepump::study::load_study(&p).unwrap();
    let spec = OptimiseSection::from_study_text(&p, &std::fs::read_to_string(&p).unwrap())
        .unwrap()
        .validate(&p, true)
        .unwrap();
    spec.check_records(&p, true).unwrap();
    assert!(spec.uses_table(150));
    let model = wavepump::optimise::TableModel::new(&study).unwrap();
    assert!(model.table_check().passed, "{:#?}", model.table_check());
    assert!(model.simulations_per_design() > 0);
    let problem = PumpDesignProblem::new(spec, model)
        .with_flow_noise()
        .unwrap();
    let noise = problem.model.flow_noise().expect("the nodes' noise");
    assert!(
        noise.relative_sd > 0.0 && noise.relative_sd < 0.5,
        "{noise:?}"
    );
    let r = optimise(&problem, SolverChoice::Sqp, &|_, _| {}).unwrap();
    let u = r.optimum.constraints[0].uncertainty.unwrap();
    assert!(u.bound >= 0.6 - 1e-3, "{u:?}");
    // The right reason: at the optimum the nodes' common error is a large part of the
    // standard error (the records' independent noise alone gives much less), and the
    // statistic is below the availability of the table's mean flows.
    let alone = problem.assess_on(&RecordsIndependent(&problem.model), &r.optimum.x);
    let a = alone.evaluation.uncertainty[0].unwrap();
    let (se, se_alone) = (u.standard_error.unwrap(), a.standard_error.unwrap());
    // (1.35 x with the pilot's allocation alone; 1.19 x since the nodes are topped up
    // while the year figures' error from all their streams is above its target.)
    assert!(se > 1.1 * se_alone, "{se} vs {se_alone} ({u:?} {a:?})");
    assert!(u.statistic < a.statistic, "{u:?} {a:?}");
    eprintln!(
        "table optimum x {:?}: {u:?}; records independent: {a:?}",
        r.optimum.x
    );
    let oos = r.out_of_sample.expect("verified");
    let rc = oos.records_check.expect("on every record");
    assert_eq!((rc.records_checked, rc.realisations_per_record), (150, 2));
    assert!(rc.passed, "{rc:?}");
    assert!(rc.constraints[0].statistic >= 0.6, "{rc:?}");
    eprintln!("exact verification: {rc:?}");
}
