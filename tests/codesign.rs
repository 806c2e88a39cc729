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
