//! Co-design (issue 20): the float's design variables, the cost objective and their refusals.
//!
//! Model problem (`FloatSinusoidModel`, src/optimise/analytic.rs): a float of radius r and
//! draft T_d heaves quasi-statically in a regular wave of amplitude a and period T and drives
//! the quasi-static pump against its head force F_h = dp A / 2 (A = A1 + A2). Its stroke is
//! S = 2 (a_e - F_h / K), K = rho g pi r^2, a_e = a exp(-k T_d) (deep water), so the flow is
//!   q = A S / T,   i.e.   Q = q T / 2 = A a_e - gamma A^2 / u,   u = r^2, gamma = dp / (2 rho g pi).
//! Cost = w_s A L + w_f pi r^2 T_d (L the free travel). With the flow floor active,
//! u = gamma A^2 / (A a_e - Q) and d(cost)/dA = 0 gives, with alpha = w_s L, beta = w_f pi T_d,
//!   A* = (Q / a_e) (1 + sqrt(beta gamma / (alpha a_e + beta gamma))),
//! and the cost grows with the draft at fixed r (a_e falls, the volume grows): T_d* = T_min.

mod common;

use std::f64::consts::PI;
use std::path::Path;
use wavepump::drive::Float;
use wavepump::optimise::analytic::FloatSinusoidModel;
use wavepump::optimise::global::{self, SwarmOptions};
use wavepump::optimise::sqp::{self, SqpOptions};
use wavepump::optimise::{
    optimise, DesignProblem, DesignVariable, OptimiseSection, PumpDesignProblem, SolverChoice,
};
use wavepump::pump::PumpParams;

const WAVE_A: f64 = 0.15;
const T: f64 = 8.0;
const H_OUT: f64 = 20.0;
const ROD: f64 = 0.03;
const Q_MIN: f64 = 0.2e-3;
const W_SWEPT: f64 = 2000.0;
const W_FLOAT: f64 = 200.0;
const DRAFT_MIN: f64 = 0.2;
const RHO_SEA: f64 = 1025.0;
const G: f64 = 9.81;

fn base() -> PumpParams {
    let mut p = PumpParams::nrc_prototype();
    p.piston_mass_kg = 0.0;
    p.viscous_damping_n_s_m = 0.0;
    p.rod_diameter_m = ROD;
    p
}

fn model() -> FloatSinusoidModel {
    let float = Float::new(
        0.5,
        0.3,
        None,
        None,
        None,
        T,
        f64::INFINITY,
        RHO_SEA,
        G,
        0.0,
    )
    .expect("inside the table");
    FloatSinusoidModel {
        pump: common::sinusoid_model(base(), H_OUT, 0.2, T),
        float,
        wave_amplitude_m: WAVE_A,
    }
}

const TABLE: &str = "[optimise]
objective = \"minimise_cost\"
[optimise.cost]
per_swept_volume_m3 = 2000.0
per_float_volume_m3 = 200.0
[optimise.variables.piston_diameter_m]
min = 0.04
max = 0.12
[optimise.variables.float_radius_m]
min = 0.2
max = 1.5
[optimise.variables.float_draft_m]
min = 0.2
max = 0.6
[optimise.constraints.flow]
q_min_m3_s = 0.0002
";

fn problem() -> PumpDesignProblem<FloatSinusoidModel> {
    let path = Path::new("codesign.toml");
    let spec = OptimiseSection::from_study_text(path, TABLE)
        .and_then(|s| s.validate(path, true))
        .expect("valid");
    PumpDesignProblem::new(spec, model())
}

/// The closed-form optimum (D, r, T_d, cost).
fn closed_form() -> (f64, f64, f64, f64) {
    let m = model();
    let fluid = &m.pump.fluid;
    let dp = fluid.density_kg_m3 * fluid.gravity_m_s2 * H_OUT;
    let k = (2.0 * PI / T).powi(2) / G;
    let a_e = WAVE_A * (-k * DRAFT_MIN).exp();
    let gamma = dp / (2.0 * RHO_SEA * G * PI);
    let travel = 2.0 * base().half_travel_m();
    let alpha = W_SWEPT * travel;
    let beta = W_FLOAT * PI * DRAFT_MIN;
    let q = Q_MIN * T / 2.0;
    let a = q / a_e * (1.0 + (beta * gamma / (alpha * a_e + beta * gamma)).sqrt());
    let u = gamma * a * a / (a * a_e - q);
    let d = ((4.0 * a / PI + ROD * ROD) / 2.0).sqrt();
    (d, u.sqrt(), DRAFT_MIN, alpha * a + beta * u)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn model_flow_follows_the_float_law() {
    // At a design, the model's flow is A S / T with S = 2 (a_e - F_h / K), computed here
    // from the formula, not from the model.
    let p = problem();
    let x = [0.07, 0.6, 0.3];
    let d = p.design_of(&x);
    let m = &p.model;
    let metrics = wavepump::optimise::DesignModel::design_metrics(m, &d);
    let fluid = &m.pump.fluid;
    let area = PI * (2.0 * 0.07 * 0.07 - ROD * ROD) / 4.0;
    let dp = fluid.density_kg_m3 * fluid.gravity_m_s2 * H_OUT;
    let k = (2.0 * PI / T).powi(2) / G;
    let stroke = 2.0 * (WAVE_A * (-k * 0.3).exp() - dp * area / 2.0 / (RHO_SEA * G * PI * 0.36));
    assert!(rel(metrics[0].mean_flow_m3_s[0], area * stroke / T) < 1e-9);
}

#[test]
fn sqp_and_swarm_find_the_closed_form_co_design() {
    let (d, r, t, cost) = closed_form();
    let p = problem();
    let sqp = sqp::solve(&p, None, &SqpOptions::default(), &|_, _| {}).expect("sqp");
    let opts = SwarmOptions {
        particles: 24,
        iterations: 60,
        seed: 7,
        polish_iterations: 400,
    };
    let swarm = global::solve(&p, &opts, &|_, _| {}).expect("swarm");
    for res in [&sqp, &swarm] {
        assert!(rel(res.x[0], d) < 0.01, "D {} vs {d}", res.x[0]);
        assert!(rel(res.x[1], r) < 0.01, "r {} vs {r}", res.x[1]);
        assert!(rel(res.x[2], t) < 0.01, "draft {} vs {t}", res.x[2]);
        assert!(
            rel(res.objective, cost) < 0.01,
            "cost {} vs {cost}",
            res.objective
        );
    }
    assert!(rel(sqp.objective, swarm.objective) < 0.01);
    // The closed form is sharper than the 1 % the issue asks: the SQP is within 1e-4.
    assert!(
        rel(sqp.objective, cost) < 1e-4,
        "{} vs {cost}",
        sqp.objective
    );
}

#[test]
fn the_report_gives_each_cost_term_with_its_multiplier() {
    let p = problem();
    let report = optimise(&p, SolverChoice::Sqp, &|_, _| {}).expect("optimise");
    let terms = &report.cost;
    assert_eq!(terms.len(), 2);
    let x = &report.optimum.x;
    let swept = (PI * (2.0 * x[0] * x[0] - ROD * ROD) / 4.0) * 2.0 * base().half_travel_m();
    let float = PI * x[1] * x[1] * x[2];
    assert_eq!(terms[0].name, "swept_volume");
    assert!(rel(terms[0].quantity_m3, swept) < 1e-12);
    assert_eq!(terms[0].multiplier_per_m3, W_SWEPT);
    assert_eq!(terms[1].name, "float_volume");
    assert!(rel(terms[1].quantity_m3, float) < 1e-12);
    assert!(rel(terms[1].cost, W_FLOAT * float) < 1e-12);
    let total: f64 = terms.iter().map(|t| t.cost).sum();
    assert!(rel(total, report.optimum.objective) < 1e-12);
    assert!((terms.iter().map(|t| t.share).sum::<f64>() - 1.0).abs() < 1e-12);
    let json = serde_json::to_value(&report).unwrap();
    assert!(json["cost"][1]["multiplier_per_m3"].as_f64() == Some(W_FLOAT));
    assert!(p.variables().contains(&DesignVariable::FloatDraftM));
}

/// The `[optimise]` table `extra` (after a piston variable) checked against `study`'s drive:
/// the error message, or `None` when accepted.
fn float_check(study: &wavepump::study::Study, objective: &str, extra: &str) -> Option<String> {
    let path = Path::new("codesign.toml");
    let text = format!(
        "[optimise]\nobjective = \"{objective}\"\n[optimise.variables.piston_diameter_m]\nmin = 0.04\nmax = 0.1\n{extra}"
    );
    let has_float = matches!(study.drive, wavepump::drive::Drive::Float(_));
    let spec =
        OptimiseSection::from_study_text(path, &text).and_then(|s| s.validate(path, has_float));
    let spec = match spec {
        Ok(s) => s,
        Err(e) => return Some(e.to_string()),
    };
    let records = study.sea_states.records.is_some();
    spec.check_records(path, records)
        .and_then(|_| {
            spec.check_float(&wavepump::optimise::StudyContext {
                path,
                ..study.optimise_context()
            })
        })
        .err()
        .map(|e| e.to_string())
}

fn lords_cove() -> wavepump::study::Study {
    wavepump::study::load_study(&common::repo("studies/optimise-lords-cove.toml")).unwrap()
}

fn has(m: Option<String>, needles: &[&str]) {
    let m = m.expect("refused");
    for n in needles {
        assert!(m.contains(n), "`{n}` in: {m}");
    }
}

#[test]
fn float_variables_are_refused_where_no_float_can_be_sized() {
    let bem = wavepump::study::load_study(&common::repo("studies/lords-cove-bem.toml")).unwrap();
    let radius = "[optimise.variables.float_radius_m]\nmin = 0.2\nmax = 0.4\n";
    has(
        float_check(&bem, "minimise_swept_volume", radius),
        &["optimise.variables.float_radius_m", "bem", "one geometry"],
    );
    let draft = "[optimise.variables.float_draft_m]\nmin = 0.3\nmax = 0.6\n";
    has(
        float_check(&bem, "minimise_swept_volume", draft),
        &["optimise.variables.float_draft_m", "no [float]"],
    );
    let lc = lords_cove();
    assert_eq!(float_check(&lc, "minimise_swept_volume", radius), None);
    assert_eq!(float_check(&lc, "minimise_swept_volume", draft), None);
    // A box corner outside the Capytaine table (T/r = 0.5 / 0.05 = 10 > 4) is refused.
    has(
        float_check(
            &lc,
            "minimise_swept_volume",
            "[optimise.variables.float_radius_m]\nmin = 0.05\nmax = 0.4\n",
        ),
        &[
            "optimise.variables.float_radius_m",
            "outside the built-in table",
            "T/r",
        ],
    );
    // Given coefficients hold for one geometry.
    let mut given = lc.clone();
    if let wavepump::drive::Drive::Float(f) = &mut given.drive {
        f.sizing = None;
    }
    has(
        float_check(&given, "minimise_swept_volume", radius),
        &[
            "optimise.variables.float_radius_m",
            "defaults",
            "one geometry",
        ],
    );
}

#[test]
fn draft_limit_and_cost_weights_are_checked_by_name() {
    let lc = lords_cove();
    let depth = lc.settings.water_depth_m;
    has(
        float_check(
            &lc,
            "minimise_swept_volume",
            &format!("[optimise.constraints]\nfloat_draft_max_m = {depth}\n"),
        ),
        &["optimise.constraints.float_draft_max_m", "sea bed"],
    );
    has(
        float_check(
            &lc,
            "minimise_swept_volume",
            "[optimise.constraints]\nfloat_draft_max_m = -1.0\n",
        ),
        &["optimise.constraints.float_draft_max_m"],
    );
    assert_eq!(
        float_check(
            &lc,
            "minimise_swept_volume",
            "[optimise.constraints]\nfloat_draft_max_m = 0.6\n"
        ),
        None
    );
    has(
        float_check(&lc, "minimise_cost", ""),
        &["optimise.cost", "needs the [optimise.cost] weights"],
    );
    has(
        float_check(
            &lc,
            "minimise_swept_volume",
            "[optimise.cost]\nper_swept_volume_m3 = 1.0\n",
        ),
        &["optimise.cost", "minimise_cost"],
    );
    has(
        float_check(
            &lc,
            "minimise_cost",
            "[optimise.cost]\nper_swept_volume_m3 = -1.0\n",
        ),
        &["optimise.cost.per_swept_volume_m3"],
    );
    has(
        float_check(
            &lc,
            "minimise_cost",
            "[optimise.cost]\nper_swept_volume_m3 = 0.0\n",
        ),
        &["optimise.cost", "every weight is 0"],
    );
    has(
        float_check(&lc, "minimise_cost", "[optimise.cost]\nper_swept = 1.0\n"),
        &["per_swept"],
    );
    // The tank weight needs a record study; the float weight a float.
    has(
        float_check(
            &lc,
            "minimise_cost",
            "[optimise.cost]\nper_tank_volume_m3 = 1.0\n",
        ),
        &["optimise.cost.per_tank_volume_m3", "record study"],
    );
    let bem = wavepump::study::load_study(&common::repo("studies/lords-cove-bem.toml")).unwrap();
    has(
        float_check(
            &bem,
            "minimise_cost",
            "[optimise.cost]\nper_float_volume_m3 = 1.0\n",
        ),
        &["optimise.cost.per_float_volume_m3", "has none"],
    );
}

#[test]
fn a_resized_float_follows_the_ballast_rule_and_the_table() {
    let lc = lords_cove();
    let wavepump::drive::Drive::Float(f) = &lc.drive else {
        panic!("a float study")
    };
    let g = f
        .resized(0.4, 0.6)
        .expect("default coefficients")
        .expect("in the table");
    let mp = lc.pump.params.piston_mass_kg;
    let displaced = f.density_kg_m3 * PI * 0.16 * 0.6;
    assert!(rel(g.mass_kg + mp, displaced) < 1e-12);
    assert!(rel(g.displaced_volume_m3(), PI * 0.16 * 0.6) < 1e-12);
    let (a, b) = Float::table_coefficients(0.4, 0.6, 8.0, f.gravity_m_s2).unwrap();
    assert!(rel(g.added_mass_kg, a * f.density_kg_m3 * 0.4f64.powi(3)) < 1e-12);
    assert!(
        rel(
            g.radiation_damping_n_s_m,
            b * g.haskind_damping_n_s_m(1.0 / 8.0)
        ) < 1e-12
    );
    // The study's own shape is the study's float.
    let same = f.resized(f.radius_m, f.draft_m).unwrap().unwrap();
    assert_eq!(&same, f);
}

/// `studies/optimise-lords-cove.toml` cut to 1 realisation x 100 s, with the float radius
/// `r`, written into `dir`.
fn short_lords_cove(dir: &Path, r: &str) -> wavepump::study::Study {
    let text = std::fs::read_to_string(common::repo("studies/optimise-lords-cove.toml"))
        .unwrap()
        .replace(
            "\"../sea-states/",
            &format!("\"{}/", common::repo("sea-states").display()),
        )
        .replace("realisations = 2", "realisations = 1")
        .replace("duration_s = 300.0", "duration_s = 100.0")
        .replace(
            "sample_time_series_s = 300.0",
            "sample_time_series_s = 50.0",
        )
        .replace("radius_m = 0.30", &format!("radius_m = {r}"));
    let path = dir.join(format!("lc-{r}.toml"));
    std::fs::write(&path, text).unwrap();
    wavepump::study::load_study(&path).unwrap()
}

#[test]
fn a_float_design_equals_the_study_of_that_float() {
    // The Monte Carlo model at a trial float radius gives, run by run, what a study of that
    // float gives: the float is resized, its excitation re-synthesised on the same streams.
    use wavepump::optimise::montecarlo::MonteCarloModel;
    use wavepump::optimise::{Design, DesignModel, FloatShape};
    let dir = tempfile::tempdir().unwrap();
    let base = MonteCarloModel::new(&short_lords_cove(dir.path(), "0.30"), 0, 1).unwrap();
    let other = MonteCarloModel::new(&short_lords_cove(dir.path(), "0.36"), 0, 1).unwrap();
    let pump = base.study.pump.params.clone();
    let design = Design {
        pump: pump.clone(),
        float: Some(FloatShape {
            radius_m: 0.36,
            draft_m: 0.5,
        }),
    };
    let resized = base.design_metrics(&design);
    assert_eq!(resized, other.metrics(&pump));
    assert_ne!(resized, base.metrics(&pump));
    assert!(resized.iter().all(|m| m.violation.is_none()));
}

#[test]
fn the_codesign_studies_pass_every_check() {
    for name in ["codesign-lords-cove", "codesign-lords-cove-rings"] {
        let path = common::repo(&format!("studies/{name}.toml"));
        let study = wavepump::study::load_study(&path).unwrap();
        // Every check of the [optimise] table ran when the study file was read.
        let spec = study
            .optimise
            .clone()
            .expect("an [optimise] table")
            .unwrap();
        assert!(
            spec.variables
                .iter()
                .filter(|v| v.variable.is_float())
                .count()
                == 2
        );
        assert!(spec.cost.per_tank_volume_m3 > 0.0 && spec.cost.per_float_volume_m3 > 0.0);
    }
}

#[test]
fn a_float_design_on_the_records_equals_the_record_study_of_that_float() {
    use wavepump::optimise::{Design, DesignModel, FloatShape, RecordModel};
    let dir = tempfile::tempdir().unwrap();
    let study = |r: &str| {
        let text = std::fs::read_to_string(common::repo("studies/optimise-records-ndbc.toml"))
            .unwrap()
            .replace(
                "\"../sea-states/",
                &format!("\"{}/", common::repo("sea-states").display()),
            )
            .replace("duration_s = 300.0", "duration_s = 60.0")
            .replace("ramp_s = 30.0", "ramp_s = 10.0")
            .replace("radius_m = 0.30", &format!("radius_m = {r}"));
        let path = dir.path().join(format!("rec-{r}.toml"));
        std::fs::write(&path, text).unwrap();
        wavepump::study::load_study(&path).unwrap()
    };
    let base = RecordModel::new(&study("0.30"), 0, 1).unwrap();
    let other = RecordModel::new(&study("0.34"), 0, 1).unwrap();
    let pump = base.base_params().clone();
    let design = Design {
        pump: pump.clone(),
        float: Some(FloatShape {
            radius_m: 0.34,
            draft_m: 0.5,
        }),
    };
    let resized = base.design_metrics(&design);
    assert_eq!(resized, other.metrics(&pump));
    assert_ne!(resized, base.metrics(&pump));
}
