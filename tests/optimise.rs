//! Verification of the optimisers on problems whose optimum is known in closed form, and the
//! errors of bad `[optimise]` tables.
//!
//! Model: the quasi-static pump (no effects, m_p = 0, c_visc = 0, p_in = 0, p_out = rho g h)
//! under the prescribed sinusoid x = (S/2) sin(wt), v_max = pi S / T. Then (A.17)
//!   mean flow  q = (A1 + A2) S / T
//!   peak |F|   = p_out A2 + gamma v_max^2, gamma = alpha^2 (A1^3 + A2^3),
//!                alpha = sqrt(rho/2) / (C A_o)   (downstroke, cos wt = -1; A2 > A1)
//! both explicit in the diameters.

mod common;

use std::f64::consts::PI;
use std::path::Path;
use wavepump::optimise::analytic::SinusoidModel;
use wavepump::optimise::global::{self, SwarmOptions};
use wavepump::optimise::sqp::{self, SqpOptions};
use wavepump::optimise::{DesignProblem, OptimResult, OptimiseSection, PumpDesignProblem};
use wavepump::pump::{FluidParams, PumpParams};

const S: f64 = 0.24;
const T: f64 = 5.0;
const H_OUT: f64 = 4.04;
const ROD: f64 = 0.03;

fn base() -> PumpParams {
    let mut p = PumpParams::nrc_prototype();
    p.piston_mass_kg = 0.0;
    p.viscous_damping_n_s_m = 0.0;
    p.rod_diameter_m = ROD;
    p
}

fn model() -> SinusoidModel {
    common::sinusoid_model(base(), H_OUT, S, T)
}

fn areas(d: f64) -> (f64, f64) {
    (PI * (d * d - ROD * ROD) / 4.0, PI * d * d / 4.0)
}

/// alpha = sqrt(rho/2) / (C A_o) of an orifice of diameter `orifice` (A.2).
fn alpha(orifice: f64) -> f64 {
    let ao = PI * orifice * orifice / 4.0;
    (1000.0_f64 / 2.0).sqrt() / (0.4136 * ao)
}

fn peak_force(d: f64, orifice: f64) -> f64 {
    let (a1, a2) = areas(d);
    let alpha = alpha(orifice);
    let v = PI * S / T;
    1000.0 * 9.81 * H_OUT * a2 + alpha * alpha * (a1.powi(3) + a2.powi(3)) * v * v
}

/// Bore giving mean flow q: (A1 + A2) = q T / S.
fn bore_for_flow(q: f64) -> f64 {
    ((4.0 * q * T / (PI * S) + ROD * ROD) / 2.0).sqrt()
}

fn problem(toml: &str) -> PumpDesignProblem<SinusoidModel> {
    let path = Path::new("test.toml");
    let sec = OptimiseSection::from_study_text(path, toml).expect("parse");
    let spec = sec.validate(path, false).expect("valid");
    PumpDesignProblem::new(spec, model())
}

fn swarm_opts() -> SwarmOptions {
    SwarmOptions {
        particles: 24,
        iterations: 60,
        seed: 7,
        polish_iterations: 400,
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// SQP from the start with the default options, no progress.
fn sqp_solve(p: &PumpDesignProblem<SinusoidModel>) -> wavepump::Result<OptimResult> {
    sqp::solve(p, None, &SqpOptions::default(), &|_, _| {})
}

/// The particle swarm of [`swarm_opts`], no progress.
fn swarm_solve(p: &PumpDesignProblem<SinusoidModel>) -> wavepump::Result<OptimResult> {
    global::solve(p, &swarm_opts(), &|_, _| {})
}

fn q_min() -> f64 {
    let (a1, a2) = areas(0.08);
    (a1 + a2) * S / T
}

#[test]
fn model_matches_closed_form() {
    let m = model();
    let mut p = base();
    p.piston_diameter_m = 0.09;
    p.orifice_diameter_m = 0.02;
    use wavepump::optimise::DesignModel;
    let s = &m.metrics(&p)[0];
    let (a1, a2) = areas(0.09);
    assert!(rel(s.mean_flow_m3_s[0], (a1 + a2) * S / T) < 1e-12);
    assert!(rel(s.peak_rod_force_n[0], peak_force(0.09, 0.02)) < 1e-9);
}

#[test]
fn min_swept_volume_flow_active() {
    let q = q_min();
    let toml = format!(
        r#"
[optimise]
objective = "minimise_swept_volume"
[optimise.variables.piston_diameter_m]
min = 0.04
max = 0.15
start = 0.12
[optimise.variables.orifice_diameter_m]
min = 0.01
max = 0.03
start = 0.025
[optimise.constraints.flow]
q_min_m3_s = {q}
[optimise.constraints.force]
max_n = 2500.0
percentile = 100
"#
    );
    let p = problem(&toml);
    let d_star = bore_for_flow(q);
    assert!(peak_force(d_star, 0.03) < 2500.0);
    let (a1, a2) = areas(d_star);
    let v_star = (a1 + a2) * 0.43;
    let r = sqp_solve(&p).expect("sqp");
    assert!(
        rel(r.x[0], d_star) < 0.01,
        "sqp bore {} vs {d_star}",
        r.x[0]
    );
    assert!(
        rel(r.objective, v_star) < 0.01,
        "sqp {} vs {v_star}",
        r.objective
    );
    let flow = r
        .constraints
        .iter()
        .find(|c| c.kind == wavepump::optimise::ConstraintKind::Flow)
        .unwrap();
    assert!(flow.active);
    // d V / d q_min = 0.43 T / S (exact: V = 0.43 (A1 + A2) = 0.43 q T / S).
    let sens = flow.objective_per_unit_limit.unwrap();
    assert!(rel(sens, 0.43 * T / S) < 0.02, "sensitivity {sens}");
    let g = swarm_solve(&p).expect("swarm");
    assert!(
        rel(g.x[0], d_star) < 0.01,
        "swarm bore {} vs {d_star}",
        g.x[0]
    );
    assert!(rel(g.objective, v_star) < 0.01);
    eprintln!(
        "min swept volume: sqp {} iterations {} evaluations {:.4} s (rel err {:.2e}); \
         swarm {} evaluations {:.4} s (rel err {:.2e})",
        r.iterations,
        r.evaluations,
        r.wall_time_s,
        rel(r.objective, v_star),
        g.evaluations,
        g.wall_time_s,
        rel(g.objective, v_star)
    );
}

#[test]
fn min_peak_force_orifice_at_bound() {
    let q = q_min();
    let toml = format!(
        r#"
[optimise]
objective = "minimise_peak_force"
objective_percentile = 100
[optimise.variables.piston_diameter_m]
min = 0.04
max = 0.15
start = 0.12
[optimise.variables.orifice_diameter_m]
min = 0.01
max = 0.03
start = 0.015
[optimise.constraints.flow]
q_min_m3_s = {q}
"#
    );
    let p = problem(&toml);
    let d_star = bore_for_flow(q);
    let f_star = peak_force(d_star, 0.03);
    let r = sqp_solve(&p).expect("sqp");
    assert!(
        rel(r.objective, f_star) < 0.01,
        "sqp {} vs {f_star}",
        r.objective
    );
    assert!(rel(r.x[0], d_star) < 0.01);
    assert!(rel(r.x[1], 0.03) < 0.01);
    assert!(r
        .active_bounds
        .iter()
        .any(|b| b == "orifice_diameter_m=max"));
    let g = swarm_solve(&p).expect("swarm");
    assert!(
        rel(g.objective, f_star) < 0.01,
        "swarm {} vs {f_star}",
        g.objective
    );
}

#[test]
fn max_flow_force_active_root_solve() {
    let f_max = 1500.0;
    let orifice = 0.0158;
    let toml = format!(
        r#"
[optimise]
objective = "maximise_annual_flow"
[optimise.variables.piston_diameter_m]
min = 0.04
max = 0.15
start = 0.05
[optimise.constraints.force]
max_n = {f_max}
percentile = 100
"#
    );
    let p = problem(&toml);
    // Independent 1-D root solve (bisection) of peak_force(D) = F_max.
    let (mut a, mut b) = (0.04, 0.15);
    for _ in 0..100 {
        let m = 0.5 * (a + b);
        if peak_force(m, orifice) > f_max {
            b = m
        } else {
            a = m
        }
    }
    let d_star = 0.5 * (a + b);
    let (a1, a2) = areas(d_star);
    let q_star = (a1 + a2) * S / T;
    let r = sqp_solve(&p).expect("sqp");
    assert!(rel(r.x[0], d_star) < 0.01, "sqp {} vs {d_star}", r.x[0]);
    assert!(rel(-r.objective, q_star) < 0.01);
    let force = &r.constraints[0];
    assert!(force.active && force.multiplier.unwrap() > 0.0);
    // More force buys more flow: d(-q)/dF_max < 0.
    assert!(force.objective_per_unit_limit.unwrap() < 0.0);
    let g = swarm_solve(&p).expect("swarm");
    assert!(rel(g.x[0], d_star) < 0.01, "swarm {} vs {d_star}", g.x[0]);
}

#[test]
fn infeasible_is_an_error() {
    let toml = r#"
[optimise]
objective = "minimise_swept_volume"
[optimise.variables.piston_diameter_m]
min = 0.04
max = 0.06
[optimise.constraints.flow]
q_min_m3_s = 0.01
"#;
    let p = problem(toml);
    let e = sqp_solve(&p).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("infeasible: constraint `flow` cannot be met, best violation"),
        "{msg}"
    );
    let e = swarm_solve(&p).unwrap_err();
    assert!(e.to_string().contains("infeasible: constraint `flow`"));
    assert_eq!(p.n(), 1);
}

fn bad(body: &str) -> String {
    let path = Path::new("bad.toml");
    let text = format!("[pump]\nx = 1\n[optimise]\n{body}");
    match OptimiseSection::from_study_text(path, &text).and_then(|s| s.validate(path, false)) {
        Ok(_) => panic!("accepted: {body}"),
        Err(e) => e.to_string(),
    }
}

const VAR: &str = "[optimise.variables.piston_diameter_m]\nmin = 0.04\nmax = 0.1\n";

#[test]
fn bad_input_names_the_key() {
    let m = bad(
        "objective = \"minimise_swept_volume\"\n[optimise.variables.piston_diameter_m]\nmin = 0.1\nmax = 0.04\n",
    );
    assert!(
        m.contains("optimise.variables.piston_diameter_m") && m.contains("reversed"),
        "{m}"
    );
    let m = bad(
        "objective = \"minimise_swept_volume\"\n[optimise.variables.piston_diameter_m]\nmin = 0.1\nmax = 0.1\n",
    );
    assert!(m.contains("empty"), "{m}");
    // A TOML error keeps toml's error as its source.
    let path = Path::new("bad.toml");
    let e = OptimiseSection::from_study_text(path, "[optimise]\nobjective = 3\n").unwrap_err();
    assert!(matches!(e, wavepump::Error::Toml { .. }), "{e}");
    assert!(std::error::Error::source(&e).is_some(), "{e}");
    let m = bad(&format!("objective = \"minimise_weight\"\n{VAR}"));
    assert!(
        m.contains("minimise_weight") && m.contains("unknown variant"),
        "{m}"
    );
    // minimise_cost is an objective, and needs its weights.
    let m = bad(&format!("objective = \"minimise_cost\"\n{VAR}"));
    assert!(m.contains("optimise.cost") && m.contains("weights"), "{m}");
    let m = bad(&format!(
        "objective = \"minimise_swept_volume\"\n{VAR}[optimise.constraints.noise]\nmax_db = 3\n"
    ));
    assert!(m.contains("noise") && m.contains("unknown field"), "{m}");
    let m = bad(&format!(
        "objective = \"minimise_swept_volume\"\n{VAR}[optimise.constraints.force]\nmax_n = 1000\npercentile = 150\n"
    ));
    assert!(
        m.contains("optimise.constraints.force.percentile") && m.contains("150"),
        "{m}"
    );
    let m = bad(&format!(
        "objective = \"minimise_swept_volume\"\n{VAR}[optimise.constraints.cavitation]\npercentile = -1\n"
    ));
    assert!(
        m.contains("optimise.constraints.cavitation.percentile"),
        "{m}"
    );
    let m = bad(&format!(
        "objective = \"minimise_swept_volume\"\n{VAR}[optimise.variables.stroke_length_m]\nmin = 0.1\nmax = 0.2\n"
    ));
    assert!(
        m.contains("[optimise.variables.stroke_length_m]")
            && m.contains("unknown variant `stroke_length_m`")
            && m.contains("piston_diameter_m"),
        "{m}"
    );
    let m = bad(&format!(
        "objective = \"minimise_swept_volume\"\n{VAR}[optimise.variables.float_radius_m]\nmin = 0.1\nmax = 0.2\n"
    ));
    assert!(
        m.contains("optimise.variables.float_radius_m") && m.contains("no [float]"),
        "{m}"
    );
    // With a float it is a design variable (the float's own checks: tests/codesign.rs).
    let text = format!(
        "[optimise]\nobjective = \"minimise_swept_volume\"\n{VAR}[optimise.variables.float_radius_m]\nmin = 0.1\nmax = 0.2\n"
    );
    let spec = OptimiseSection::from_study_text(path, &text)
        .unwrap()
        .validate(path, true)
        .unwrap();
    assert!(spec.variables.iter().any(|v| v.variable.is_float()));
    let m = bad(
        "objective = \"minimise_swept_volume\"\n[optimise.variables.piston_diameter_m]\nmin = 0.04\nmax = 0.1\nstart = 0.2\n",
    );
    assert!(
        m.contains("optimise.variables.piston_diameter_m.start"),
        "{m}"
    );
}

/// The Monte Carlo model of the worked example: common random numbers (the same design gives
/// bit-identical statistics), and the out-of-sample model differs.
#[test]
fn monte_carlo_model_common_random_numbers() {
    use wavepump::optimise::montecarlo::MonteCarloModel;
    use wavepump::optimise::DesignModel;
    let (study, spec) = common::lords_cove_design();
    let model = MonteCarloModel::new(&study, 0, 1).unwrap();
    let p = PumpDesignProblem::new(spec, model);
    let x = p.start();
    let a = p.evaluate(&x);
    let b = p.evaluate(&x);
    assert_eq!(a, b);
    let fresh = p.model.fresh(1000, 2).expect("stochastic model");
    let c = p.assess_on(fresh.as_ref(), &x).evaluation;
    assert_ne!(a.values, c.values);
    // Swept volume of the prototype: (A1 + A2) x 0.43 m.
    let (a1, a2) = (
        PI * (0.0635f64.powi(2) - 0.03f64.powi(2)) / 4.0,
        PI * 0.0635f64.powi(2) / 4.0,
    );
    assert!(rel(a.objective, (a1 + a2) * 0.43) < 1e-12);
}

/// A deterministic model whose "fresh" copy delivers 10 % less flow: the out-of-sample check
/// must flag the flow constraint that is active in sample.
struct Shifted {
    inner: SinusoidModel,
    flow_factor: f64,
}

impl wavepump::optimise::DesignModel for Shifted {
    fn base_params(&self) -> &PumpParams {
        self.inner.base_params()
    }
    fn vapour_pressure_pa(&self) -> f64 {
        self.inner.vapour_pressure_pa()
    }
    fn metrics(&self, p: &PumpParams) -> Vec<wavepump::optimise::SeaStateMetrics> {
        let mut m = self.inner.metrics(p);
        for s in &mut m {
            for q in &mut s.mean_flow_m3_s {
                *q *= self.flow_factor;
            }
        }
        m
    }
    fn fresh(&self, _: u64, _: usize) -> Option<Box<dyn wavepump::optimise::DesignModel>> {
        Some(Box::new(Shifted {
            inner: self.inner.clone(),
            flow_factor: 0.9 * self.flow_factor,
        }))
    }
}

#[test]
fn out_of_sample_flags_violation_and_outputs_written() {
    use wavepump::optimise::{
        optimise, region_slice, write_outputs, ConstraintKind, DesignModel, Optimum, Sense,
        SolverChoice, SolverKind, StopReason,
    };
    let q = q_min();
    let toml = format!(
        r#"
[optimise]
objective = "minimise_swept_volume"
[optimise.variables.piston_diameter_m]
min = 0.04
max = 0.15
start = 0.12
[optimise.variables.orifice_diameter_m]
min = 0.01
max = 0.03
[optimise.constraints.flow]
q_min_m3_s = {q}
[optimise.constraints.force]
max_n = 2500.0
percentile = 100
[optimise.solver]
particles = 12
swarm_iterations = 20
polish_iterations = 100
"#
    );
    let path = Path::new("t.toml");
    let spec = OptimiseSection::from_study_text(path, &toml)
        .unwrap()
        .validate(path, false)
        .unwrap();
    let p = PumpDesignProblem::new(
        spec,
        Shifted {
            inner: model(),
            flow_factor: 1.0,
        },
    );
    let rep = optimise(&p, SolverChoice::Both, &|_, _| {}).expect("optimise");
    let oos = rep.out_of_sample.as_ref().expect("stochastic model");
    assert_eq!(oos.violated, vec![ConstraintKind::Flow]);
    let c = rep.comparison.as_ref().unwrap();
    assert!(c.objective_relative_difference < 0.01, "{c:?}");
    assert!(rep.swarm.as_ref().unwrap().history.len() >= 20);
    let dir = tempfile::tempdir().unwrap();
    let region = region_slice(&p, &rep.optimum, 6).expect("both diameters are variables");
    assert_eq!((region.x.len(), region.y.len()), (6, 6));
    assert_eq!(region.boundaries.len(), 2, "flow and force boundaries");
    write_outputs(&rep, Some(&region), dir.path(), true).unwrap();
    for f in [
        "optimum.json",
        "history.csv",
        "history_objective.png",
        "history_constraint.svg",
        "region.png",
        "region.svg",
    ] {
        assert!(dir.path().join(f).is_file(), "{f} missing");
    }
    // optimum.json reads back as the report it was written from.
    let back: Optimum =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("optimum.json")).unwrap())
            .unwrap();
    // (serde_json parses a float to within an ulp: numbers compare to 1e-15.)
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-15 * a.abs().max(b.abs());
    assert_eq!(back.optimum.variables, rep.optimum.variables);
    assert!(back
        .optimum
        .x
        .iter()
        .zip(&rep.optimum.x)
        .all(|(a, b)| close(*a, *b)));
    assert!(close(back.optimum.objective, rep.optimum.objective));
    assert_eq!(back.optimum.history.len(), rep.optimum.history.len());
    assert_eq!(
        back.out_of_sample.as_ref().unwrap().violated,
        vec![ConstraintKind::Flow]
    );
    let flow = &back.optimum.constraints[0];
    assert_eq!(
        (flow.kind, flow.sense),
        (ConstraintKind::Flow, Sense::AtLeast)
    );
    assert_eq!(flow.unit, "m^3/s");
    assert!(flow.active);
    assert!(flow.objective_per_unit_limit.is_some());
    assert_eq!(back.optimum.solver, SolverKind::Sqp);
    assert!(back.optimum.converged);
    assert_eq!(
        back.swarm.as_ref().unwrap().stop_reason,
        StopReason::BudgetUsed
    );
    // history.csv: one row per recorded iteration of each solver, variables by name.
    let csv = std::fs::read_to_string(dir.path().join("history.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "solver,iteration,piston_diameter_m,orifice_diameter_m,objective,worst_constraint,evaluations"
    );
    let rows =
        back.sqp.as_ref().unwrap().history.len() + back.swarm.as_ref().unwrap().history.len();
    assert_eq!(lines.count(), rows);
    let _ = p.model.vapour_pressure_pa();
}

/// Cavitation constraint, closed form: the filling chamber 2 reaches
/// p_atm - (alpha A2 v_max)^2 (absolute, p_in = 0), so maximising the flow subject to
/// p_min >= p_v + margin gives A2 = sqrt(p_atm - p_v - margin) / (alpha v_max).
#[test]
fn max_flow_cavitation_active_closed_form() {
    let orifice = 0.0158;
    let margin = 20_000.0;
    let toml = format!(
        r#"
[optimise]
objective = "maximise_annual_flow"
[optimise.variables.piston_diameter_m]
min = 0.04
max = 0.25
start = 0.06
[optimise.constraints.cavitation]
margin_pa = {margin}
percentile = 0
"#
    );
    let p = problem(&toml);
    let fluid = FluidParams::fresh_water(17.0);
    let alpha = alpha(orifice);
    let v = PI * S / T;
    let a2 =
        (fluid.atmospheric_pressure_pa - fluid.vapour_pressure_pa - margin).sqrt() / (alpha * v);
    let d_star = (4.0 * a2 / PI).sqrt();
    let r = sqp_solve(&p).expect("sqp");
    assert!(rel(r.x[0], d_star) < 0.01, "sqp {} vs {d_star}", r.x[0]);
    assert!(r.constraints[0].active);
    let g = swarm_solve(&p).expect("swarm");
    assert!(rel(g.x[0], d_star) < 0.01, "swarm {} vs {d_star}", g.x[0]);
}

/// Geometry constraint orifice <= 0.3 x bore coupled with the flow constraint: the optimum of
/// min peak force lies on orifice = 0.3 D, D >= D_flow; found independently by a golden-section
/// search of peak_force(D, 0.3 D) over D in [D_flow, 0.15].
#[test]
fn min_peak_force_geometry_coupled() {
    let q = q_min();
    let toml = format!(
        r#"
[optimise]
objective = "minimise_peak_force"
objective_percentile = 100
[optimise.variables.piston_diameter_m]
min = 0.04
max = 0.15
start = 0.12
[optimise.variables.orifice_diameter_m]
min = 0.005
max = 0.05
start = 0.02
[optimise.constraints.flow]
q_min_m3_s = {q}
[optimise.constraints.geometry]
wall_margin_m = 0.005
max_orifice_to_bore = 0.3
"#
    );
    let p = problem(&toml);
    let f = |d: f64| peak_force(d, 0.3 * d);
    let (mut a, mut b) = (bore_for_flow(q), 0.15);
    let phi = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..200 {
        let c = b - phi * (b - a);
        let d = a + phi * (b - a);
        if f(c) < f(d) {
            b = d
        } else {
            a = c
        }
    }
    let d_star = 0.5 * (a + b);
    let f_star = f(d_star);
    let r = sqp_solve(&p).expect("sqp");
    assert!(
        rel(r.objective, f_star) < 0.01,
        "sqp {} vs {f_star}",
        r.objective
    );
    assert!(rel(r.x[1] / r.x[0], 0.3) < 0.01);
    let g = swarm_solve(&p).expect("swarm");
    assert!(
        rel(g.objective, f_star) < 0.01,
        "swarm {} vs {f_star}",
        g.objective
    );
    eprintln!(
        "geometry-coupled: D* = {d_star:.5}, sqp D = {:.5}, F* = {f_star:.1}",
        r.x[0]
    );
}

#[test]
fn sea_state_indices_past_the_study_are_refused() {
    let path = Path::new("bad.toml");
    let text = format!(
        "[optimise]\nobjective = \"minimise_swept_volume\"\n{VAR}[optimise.constraints.flow]\nq_min_m3_s = 1e-4\nsea_states = [0, 5]\n[optimise.constraints.cavitation]\nsea_states = [2]\n"
    );
    let spec = OptimiseSection::from_study_text(path, &text)
        .and_then(|s| s.validate(path, false))
        .expect("valid table");
    assert!(spec.check_sea_states(path, 6).is_ok());
    let m = spec.check_sea_states(path, 5).unwrap_err().to_string();
    assert!(
        m.contains("optimise.constraints.flow.sea_states")
            && m.contains("sea state 5 does not exist"),
        "{m}"
    );
    let m = spec.check_sea_states(path, 2).unwrap_err().to_string();
    assert!(m.contains("flow.sea_states"), "{m}");
}

/// `[optimise]` is checked once, when the study file is read: a good table is kept checked in
/// `Study::optimise`, a refused one is kept as its error (the study itself still loads, as
/// `wavepump study` ignores the table), and a file without one has `None`.
#[test]
fn the_optimise_table_is_checked_with_the_study_file() {
    use wavepump::study::config::parse_study;
    let path = common::repo("studies/optimise-lords-cove.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let good = parse_study(&text, &path).unwrap();
    let spec = good.optimise.expect("a table").expect("a good table");
    assert_eq!(
        spec.constraints.len(),
        6,
        "flow, cavitation, force, buckling, 2 x geometry"
    );
    let bad_text = text.replace("[optimise]\n", "[optimise]\nobjective_percentile = 150\n");
    assert_ne!(bad_text, text);
    let bad = parse_study(&bad_text, &path).expect("the study itself is good");
    let err = bad.optimise.expect("a table").unwrap_err().to_string();
    assert!(
        err.contains("key `optimise.objective_percentile`") && err.contains("150"),
        "{err}"
    );
    let cut = &text[..text.find("[optimise]").unwrap()];
    assert!(parse_study(cut, &path).unwrap().optimise.is_none());
}
