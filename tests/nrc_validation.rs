//! The NRC laboratory cases against an independent evaluation of the report's equations
//! (A.14, A.15, A.17), written out here from the report and not from the library.

mod common;

use common::{rel, repo};
use wavepump::config::load_case;
use wavepump::simulate::run_case;

struct Reference {
    force_n: f64,
    p1_pa: f64,
    p2_pa: f64,
    flow_m3_s: f64,
}

/// A.16-A.17 for x = a0 sin(w t), with the chamber pressures of A.14/A.15 (upstroke) and A.8
/// (downstroke), from Table 1 and the fitted coefficients.
fn report_equations(t: f64, period_s: f64, outlet_head_m: f64) -> Reference {
    let (m, d_piston, d_rod, d_orifice, c_orifice, c_visc) =
        (1.8303, 0.0635, 0.030, 0.0158, 0.4136, 1600.0);
    let (rho, g) = (1000.0_f64, 9.81);
    let pi = std::f64::consts::PI;
    let a2 = pi * d_piston * d_piston / 4.0;
    let a1 = pi * (d_piston * d_piston - d_rod * d_rod) / 4.0;
    let alpha = (rho / 2.0).sqrt() / (c_orifice * pi * d_orifice * d_orifice / 4.0);
    let gamma = alpha * alpha * (a1.powi(3) + a2.powi(3));
    let (p_in, p_out) = (0.0, rho * g * outlet_head_m);
    let a0 = 0.12;
    let w = 2.0 * pi / period_s;
    let (s, c) = (w * t).sin_cos();
    let v = a0 * w * c;
    let up = c >= 0.0;
    let beta = if up {
        p_in * a2 - p_out * a1
    } else {
        p_out * a2 - p_in * a1
    };
    let sign = if up { 1.0 } else { -1.0 };
    let force = m * (g - w * w * a0 * s) + c_visc * w * a0 * c - beta
        + gamma * w * w * a0 * a0 * c * c * sign;
    let (p1, p2, q) = if up {
        (
            p_out + (alpha * a1 * v).powi(2),
            p_in - (alpha * a2 * v).powi(2),
            a1 * v,
        )
    } else {
        (
            p_in - (alpha * a1 * v).powi(2),
            p_out + (alpha * a2 * v).powi(2),
            -a2 * v,
        )
    };
    Reference {
        force_n: force,
        p1_pa: p1,
        p2_pa: p2,
        flow_m3_s: q,
    }
}

fn check_case(file: &str, period_s: f64, outlet_head_m: f64) {
    let case = load_case(&repo(file)).expect("case loads");
    let sim = run_case(&case);
    assert!(sim.samples.len() > 1000);
    let (mut worst_f, mut worst_p, mut worst_q) = (0.0_f64, 0.0_f64, 0.0_f64);
    for s in &sim.samples {
        let r = report_equations(s.time_s, period_s, outlet_head_m);
        // Relative to the signal's scale (the force crosses zero).
        worst_f = worst_f.max(rel(s.force_n, r.force_n, 100.0));
        worst_p = worst_p
            .max(rel(s.p1_pa, r.p1_pa, 1e3))
            .max(rel(s.p2_pa, r.p2_pa, 1e3));
        worst_q = worst_q.max(rel(s.flow_m3_s, r.flow_m3_s, 1e-4));
        // The components of Figure 12 add up to the rod force.
        assert!(rel(s.components.total_n(), s.force_n, 100.0) < 1e-12);
    }
    assert!(worst_f < 1e-9, "{file}: force differs by {worst_f:e}");
    assert!(worst_p < 1e-9, "{file}: pressure differs by {worst_p:e}");
    assert!(worst_q < 1e-9, "{file}: flow differs by {worst_q:e}");
}

#[test]
fn flow_h3_t5_matches_appendix_a() {
    check_case("studies/nrc-flow-h3-t5.toml", 5.0, 9.13);
}

#[test]
fn flow_h1_t3_matches_appendix_a() {
    check_case("studies/nrc-flow-h1-t3.toml", 3.0, 0.64);
}

#[test]
fn force_components_are_reported_separately() {
    let case = load_case(&repo("studies/nrc-flow-h3-t5.toml")).unwrap();
    let sim = run_case(&case);
    // Peak of each component against its closed form: weight m g, inertia m w^2 a0,
    // viscous c w a0, Bernoulli gamma (w a0)^2, head -beta (two levels: p_out A1 and -p_out A2).
    let w = 2.0 * std::f64::consts::PI / 5.0;
    let peak = |f: &dyn Fn(&wavepump::series::Sample) -> f64| {
        sim.samples
            .iter()
            .map(f)
            .fold(0.0_f64, |a, b| a.max(b.abs()))
    };
    assert!(rel(peak(&|s| s.components.weight_n), 1.8303 * 9.81, 1.0) < 1e-12);
    assert!(
        rel(
            peak(&|s| s.components.inertia_n),
            1.8303 * w * w * 0.12,
            1e-3
        ) < 1e-6
    );
    assert!(rel(peak(&|s| s.components.viscous_n), 1600.0 * w * 0.12, 1.0) < 1e-6);
    let p_out = 1000.0 * 9.81 * 9.13;
    let a2 = std::f64::consts::PI * 0.0635_f64.powi(2) / 4.0;
    assert!(rel(peak(&|s| s.components.head_n), p_out * a2, 1.0) < 1e-12);
    for s in &sim.samples {
        assert_eq!(s.components.fluid_inertia_n, 0.0);
        assert_eq!(s.components.friction_n, 0.0);
        assert_eq!(s.components.cracking_n, 0.0);
    }
    // Mean delivered flow of a sinusoid: (A1 + A2) a0 w / pi per unit time over whole cycles.
    let a1 = a2 - std::f64::consts::PI * 0.03_f64.powi(2) / 4.0;
    let expected = (a1 + a2) * 2.0 * 0.24 / 5.0 / 2.0;
    assert!(
        rel(sim.summary.mean_flow_m3_s, expected, 1e-9) < 1e-5,
        "{}",
        sim.summary.mean_flow_m3_s
    );
}
