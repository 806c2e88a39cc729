//! The seal models of `[pump.seal]` (issue 20) against closed forms written here from the
//! physics: ring seals per metre of circumference, the Couette damping and Poiseuille leakage of
//! a clearance seal, volume and energy conservation with leakage, the water viscosity against
//! the IAPWS 2008 table and sea water against CoolProp's MIT sea-water fit
//! (tests/data/seals/, made by its script), and bad seal keys refused by name.

mod common;

use common::{repo, temp_file};
use std::path::Path;
use wavepump::config::load_case;
use wavepump::pump::prescribed::{evaluate, sinusoid, Kinematics};
use wavepump::pump::seal::{seawater_viscosity_pa_s, water_viscosity_pa_s};
use wavepump::pump::{
    ClearanceSeal, CoulombFriction, Direction, Effects, FluidParams, Heads, Pump, PumpParams,
    RingSeal, RodSeal, Seal,
};
use wavepump::simulate::{run_case, run_force_driven};
use wavepump::solve::DriveOptions;

const PI: f64 = std::f64::consts::PI;
const D: f64 = 0.0635;
const D_ROD: f64 = 0.030;
/// The report's c_visc split over the piston and rod circumferences at one rate.
const C_PER_M: f64 = 1600.0 / (PI * (D + D_ROD));

fn pump_with(seal: Seal, viscous: f64, effects: Effects, outlet_head_m: f64) -> Pump {
    let params = PumpParams {
        viscous_damping_n_s_m: viscous,
        seal,
        ..PumpParams::nrc_prototype()
    };
    let heads = Heads {
        inlet_head_m: 0.0,
        outlet_head_m,
    };
    Pump::new(params, FluidParams::fresh_water(17.0), heads, effects)
}

fn rings(damping_per_m: f64, friction_per_m: f64) -> Seal {
    Seal::Rings(RingSeal {
        piston_damping_n_s_m2: damping_per_m,
        piston_friction_n_m: friction_per_m,
        rod: RodSeal {
            rod_damping_n_s_m2: damping_per_m,
            rod_friction_n_m: friction_per_m,
        },
    })
}

/// mu = 1.08e-3 Pa s, h = 0.1 mm, L = 50 mm, eccentricity `e`, no rod seal.
const MU: f64 = 1.08e-3;
const H: f64 = 1e-4;
const L: f64 = 0.05;

fn clearance(e: f64) -> Seal {
    Seal::Clearance(ClearanceSeal {
        clearance_m: H,
        length_m: L,
        eccentricity: e,
        viscosity_pa_s: MU,
        rod: RodSeal::default(),
    })
}

/// The annulus law written here: G = pi D h^3 (1 + 1.5 e^2) / (12 mu L).
fn annulus_conductance(e: f64) -> f64 {
    PI * D * H.powi(3) * (1.0 + 1.5 * e * e) / (12.0 * MU * L)
}

fn motion(stroke: f64, period: f64, cycles: f64, per_period: usize) -> Vec<Kinematics> {
    let n = (cycles * per_period as f64) as usize;
    (0..=n)
        .map(|i| sinusoid(stroke, period, 0.0, i as f64 * period / per_period as f64))
        .collect()
}

fn areas() -> [f64; 2] {
    let a2 = PI * D * D / 4.0;
    [a2 - PI * D_ROD * D_ROD / 4.0, a2]
}

#[test]
fn rings_at_the_nrc_diameters_give_the_fixed_seals_forces() {
    // Damping alone: c' (pi D + pi d) = 1600 N s/m.
    let fixed = pump_with(Seal::Fixed, 1600.0, Effects::default(), 9.13);
    let ring = pump_with(rings(C_PER_M, 0.0), 0.0, Effects::default(), 9.13);
    let m = motion(0.24, 5.0, 2.0, 500);
    let (a, b) = (evaluate(&fixed, &m), evaluate(&ring, &m));
    for (x, y) in a.iter().zip(&b) {
        assert!((x.force_n - y.force_n).abs() <= 1e-9 * x.force_n.abs().max(1.0));
    }
    // With friction: f' (pi D + pi d) = 30 N equals the [effects] Coulomb friction of 30 N,
    // prescribed and force-driven.
    let f_per_m = 30.0 / (PI * (D + D_ROD));
    let effects = Effects {
        coulomb_friction: Some(CoulombFriction::coulomb(30.0)),
        ..Effects::default()
    };
    let fixed = pump_with(Seal::Fixed, 1600.0, effects, 0.64);
    let ring = pump_with(rings(C_PER_M, f_per_m), 0.0, Effects::default(), 0.64);
    for (x, y) in evaluate(&fixed, &m).iter().zip(&evaluate(&ring, &m)) {
        assert!((x.force_n - y.force_n).abs() <= 1e-9 * x.force_n.abs().max(1.0));
    }
    let force: Vec<f64> = (0..=20_000)
        .map(|i| 18.0 + 120.0 * (2.0 * PI * i as f64 * 1e-3 / 5.0).cos())
        .collect();
    let run = |p: &Pump| {
        run_force_driven(
            p,
            &force,
            1e-3,
            &DriveOptions {
                track_energy: true,
                ..DriveOptions::default()
            },
        )
    };
    let (ra, rb) = (run(&fixed), run(&ring));
    for (x, y) in ra.samples.iter().zip(&rb.samples) {
        assert!((x.position_m - y.position_m).abs() <= 1e-9 * 0.2);
        assert!((x.force_n - y.force_n).abs() <= 1e-9 * x.force_n.abs().max(1.0));
    }
    let (va, vb) = (ra.totals.delivered_volume_m3, rb.totals.delivered_volume_m3);
    assert!((va - vb).abs() <= 1e-9 * va);
}

#[test]
fn the_couette_force_is_mu_pi_d_l_v_over_h() {
    let pump = pump_with(clearance(0.0), 0.0, Effects::default(), 9.13);
    assert!((pump.damping_n_s_m() - MU * PI * D * L / H).abs() < 1e-12);
    for v in [-0.2, -0.01, 0.003, 0.15] {
        let regime = pump.regime(Direction::of_velocity(v), [false, false]);
        let c = pump.force_components(&regime, v, 0.0);
        let couette = MU * PI * D * L * v / H;
        assert!(
            (c.viscous_n - couette).abs() <= 1e-12 * couette.abs(),
            "{v}"
        );
    }
}

#[test]
fn the_leak_at_a_held_pressure_difference_is_the_annulus_law() {
    for e in [0.0, 0.5, 1.0] {
        let pump = pump_with(clearance(e), 0.0, Effects::default(), 9.13);
        let g = annulus_conductance(e);
        for v in [-0.3, -0.1, 0.1, 0.3] {
            let flow = pump.leak_flow(Direction::of_velocity(v), v).unwrap();
            let [p1, p2] = flow.pressures_pa;
            // The pressures the chamber law holds drive exactly the annulus flow.
            assert!((flow.leak_m3_s - g * (p1 - p2).abs()).abs() <= 1e-12 * flow.leak_m3_s);
            // The valves pass what the chambers sweep less the leak (conservation).
            let [a1, a2] = areas();
            let (ah, al) = if v > 0.0 { (a1, a2) } else { (a2, a1) };
            assert!((flow.outlet_m3_s + flow.leak_m3_s - ah * v.abs()).abs() < 1e-15);
            assert!((flow.inlet_m3_s + flow.leak_m3_s - al * v.abs()).abs() < 1e-15);
            // The discharging chamber sits above the outlet head, the filling one below the
            // inlet head, by the orifice law of their valve flows.
            let alpha2 = pump.alpha * pump.alpha;
            let (ph, pl) = if v > 0.0 { (p1, p2) } else { (p2, p1) };
            let p_out = 1000.0 * 9.81 * 9.13;
            assert!((ph - p_out - alpha2 * flow.outlet_m3_s.powi(2)).abs() < 1e-6);
            assert!((pl + alpha2 * flow.inlet_m3_s.powi(2)).abs() < 1e-6);
        }
    }
}

#[test]
fn below_the_leak_speed_the_annulus_chamber_passes_everything_through_the_gap() {
    // h = 0.1 mm at 9.13 m head: the leak speed G dp / A1 is 11 mm/s. Below it chamber 1's
    // valves close.
    let pump = pump_with(clearance(0.0), 0.0, Effects::default(), 9.13);
    let g = annulus_conductance(0.0);
    let [a1, a2] = areas();
    let dp = 1000.0 * 9.81 * 9.13;
    for v in [1e-4, 1e-3, -1e-4, -1e-3] {
        let flow = pump.leak_flow(Direction::of_velocity(v), v).unwrap();
        let u = f64::abs(v);
        assert!((flow.leak_m3_s - a1 * u).abs() < 1e-18);
        // Chamber 2 passes the rod volume (inlet up, outlet down) ...
        let rod = (a2 - a1) * u;
        let (q_out, q_in) = if v > 0.0 { (0.0, rod) } else { (rod, 0.0) };
        assert!((flow.outlet_m3_s - q_out).abs() < 1e-18 && (flow.inlet_m3_s - q_in).abs() < 1e-18);
        // ... and the pressure difference is what drives A1 u through the gap, within the heads.
        let [p1, p2] = flow.pressures_pa;
        assert!((p1 - p2 - a1 * v / g).abs() < 1e-9 * dp);
        // Both chambers stay between the heads (to the rod volume's orifice loss, < 1 Pa).
        assert!(p1.max(p2) <= dp + 1.0 && p1.min(p2) >= -1.0, "{p1} {p2}");
    }
    // Above the leak speed the outlet opens; the flows are continuous through the change.
    let v_star = g * dp / a1;
    assert!(
        pump.leak_flow(Direction::Up, 2.0 * v_star)
            .unwrap()
            .outlet_m3_s
            > 0.0
    );
    let below = pump
        .leak_flow(Direction::Up, v_star * (1.0 - 1e-9))
        .unwrap();
    let above = pump
        .leak_flow(Direction::Up, v_star * (1.0 + 1e-4))
        .unwrap();
    assert!(above.outlet_m3_s > 0.0 && below.outlet_m3_s == 0.0);
    assert!((below.leak_m3_s - above.leak_m3_s).abs() < 1e-3 * below.leak_m3_s);
}

#[test]
fn prescribed_delivered_plus_leaked_is_the_swept_volume() {
    let case = load_case(&repo("studies/nrc-flow-h3-t5-clearance.toml")).unwrap();
    let sim = run_case(&case);
    sim.check(&case.path).unwrap();
    let (q, leak, swept) = (
        sim.summary.delivered_volume_m3,
        sim.leakage_volume_m3,
        sim.swept_volume_m3,
    );
    assert!(leak > 0.05 * swept, "the example leaks: {leak} of {swept}");
    assert!(
        (q + leak - swept).abs() <= 1e-9 * swept,
        "{q} + {leak} vs {swept}"
    );
    // The swept volume is the closed form 2 stroke (A1 + A2) per cycle, to the trapezoid
    // rule's accuracy on 1000 samples per cycle.
    let [a1, a2] = areas();
    let closed = 5.0 * 0.24 * (a1 + a2);
    assert!(
        (swept - closed).abs() < 1e-5 * closed,
        "{swept} vs {closed}"
    );
    let seal = sim.seal.as_ref().unwrap();
    assert_eq!(seal.laminar, Some(true));
}

fn force_driven_clearance(e: f64) -> wavepump::simulate::ForceDrivenRun {
    let pump = pump_with(clearance(e), 400.0, Effects::default(), 0.64);
    let force: Vec<f64> = (0..=60_000)
        .map(|i| 18.0 + 120.0 * (2.0 * PI * i as f64 * 1e-3 / 5.0).cos())
        .collect();
    run_force_driven(
        &pump,
        &force,
        1e-3,
        &DriveOptions {
            track_energy: true,
            ..DriveOptions::default()
        },
    )
}

#[test]
fn the_force_driven_energy_balance_closes_with_leakage() {
    let run = force_driven_clearance(0.5);
    let t = &run.totals;
    let e = &t.energy;
    assert!(e.leakage_j > 0.01 * e.applied_work_j, "{e:?}");
    assert!(
        t.energy_balance_relative_error < 1e-4,
        "{}",
        t.energy_balance_relative_error
    );
    // Delivered plus leaked is what the chambers swept (the solver's own sub-step path) and
    // the sampled path's sweep to the step's reversal error.
    let both = t.delivered_volume_m3 + t.leakage_volume_m3;
    assert!((both - t.swept_volume_m3).abs() < 2e-3 * t.swept_volume_m3);
    // The leak dissipation is the leaked volume times the mean pressure difference: it lies
    // between 0 and the leak at the largest pressure difference the heads and orifices allow.
    assert!(e.leakage_j < t.leakage_volume_m3 * 2e5);
}

#[test]
fn the_force_driven_leak_converges_at_smaller_steps() {
    // The leaked volume at 1 ms and 0.25 ms agree (the leak is integrated along the step).
    let pump = pump_with(clearance(0.0), 400.0, Effects::default(), 0.64);
    let run = |dt: f64| {
        let n = (30.0 / dt).round() as usize;
        let force: Vec<f64> = (0..=n)
            .map(|i| 18.0 + 120.0 * (2.0 * PI * i as f64 * dt / 5.0).cos())
            .collect();
        run_force_driven(
            &pump,
            &force,
            dt,
            &DriveOptions {
                ..DriveOptions::default()
            },
        )
        .totals
    };
    let (a, b) = (run(1e-3), run(2.5e-4));
    let rel = (a.leakage_volume_m3 - b.leakage_volume_m3).abs() / b.leakage_volume_m3;
    assert!(rel < 1e-3, "{rel}");
}

#[test]
fn fresh_water_viscosity_matches_the_iapws_2008_table() {
    // IAPWS 2008 (Huber et al., J. Phys. Chem. Ref. Data 38 (2009) 101) at 0.1 MPa, as
    // tabulated in the CRC Handbook of Chemistry and Physics [mPa s].
    for (t, mu) in [
        (10.0, 1.3059),
        (20.0, 1.0016),
        (25.0, 0.8900),
        (40.0, 0.6527),
        (60.0, 0.4665),
        (80.0, 0.3544),
    ] {
        let got = water_viscosity_pa_s(t) * 1e3;
        assert!((got - mu).abs() < 1e-3 * mu, "{t} C: {got} vs {mu}");
    }
    assert_eq!(
        seawater_viscosity_pa_s(17.0, 0.0),
        water_viscosity_pa_s(17.0)
    );
}

#[test]
fn sea_water_viscosity_matches_the_mit_sea_water_fit() {
    let text = std::fs::read_to_string(repo("tests/data/seals/mitsw_viscosity.csv")).unwrap();
    let mut n = 0;
    for line in text.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let (t, s, sea, fresh) = (v[0], v[1], v[2], v[3]);
        let ratio = seawater_viscosity_pa_s(t, s) / water_viscosity_pa_s(t);
        assert!((ratio - sea / fresh).abs() < 3e-3 * ratio, "{t} C {s} g/kg");
        n += 1;
    }
    assert_eq!(n, 32);
}

fn case_error(text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = temp_file(&dir, "case.toml", text);
    let msg = load_case(&path).expect_err("refused").to_string();
    assert!(msg.contains("case.toml"), "{msg}");
    msg
}

#[test]
fn bad_seal_keys_are_refused_by_name() {
    let good = std::fs::read_to_string(repo("studies/nrc-flow-h3-t5-clearance.toml")).unwrap();
    assert!(load_case(&repo("studies/nrc-flow-h3-t5-clearance.toml")).is_ok());
    let rings = std::fs::read_to_string(repo("studies/nrc-flow-h3-t5-rings.toml")).unwrap();
    for (text, key) in [
        (
            good.replace("\"clearance\"", "\"labyrinth\""),
            "pump.seal.kind",
        ),
        (
            good.replace("clearance_m = 1.0e-4", "clearance_m = -1.0e-4"),
            "pump.seal.clearance_m",
        ),
        (
            good.replace("clearance_m = 1.0e-4", "clearance_m = 5.0e-3"),
            "pump.seal.clearance_m",
        ),
        (
            good.replace("clearance_m = 1.0e-4\n", ""),
            "pump.seal.clearance_m",
        ),
        (
            good.replace("length_m = 0.05", "length_m = 0.0"),
            "pump.seal.length_m",
        ),
        (
            good.replace("eccentricity = 0.0", "eccentricity = 1.5"),
            "pump.seal.eccentricity",
        ),
        (
            good.replace("rod_friction_n_m = 0.0", "rod_friction_n_m = -1.0"),
            "pump.seal.rod_friction_n_m",
        ),
        (
            good.replace("eccentricity = 0.0", "piston_damping_n_s_m2 = 10.0"),
            "pump.seal.piston_damping_n_s_m2",
        ),
        (
            good.replace("temperature_c = 17.0", "temperature_c = -1.0"),
            "fluid.temperature_c",
        ),
        (
            good.replace(
                "gravity_m_s2 = 9.81",
                "gravity_m_s2 = 9.81\nsalinity_g_kg = 200.0",
            ),
            "fluid.salinity_g_kg",
        ),
        (
            format!("{good}\n[effects.cavitation]\n"),
            "effects.cavitation",
        ),
        (
            rings.replace(
                "rod_friction_n_m = 0.0",
                "rod_friction_n_m = 0.0\nclearance_m = 1e-4",
            ),
            "pump.seal.clearance_m",
        ),
        (
            rings.replace(
                "piston_damping_n_s_m2 = 5447",
                "piston_damping_n_s_m2 = -5447",
            ),
            "pump.seal.piston_damping_n_s_m2",
        ),
        (
            rings.replace("kind = \"rings\"", "kind = \"fixed\""),
            "pump.seal.piston_damping_n_s_m2",
        ),
        (good.replace("eccentricity", "eccentrcity"), "eccentrcity"),
    ] {
        let msg = case_error(&text);
        assert!(msg.contains(key), "{key}: {msg}");
    }
}

#[test]
fn rings_and_clearance_examples_scale_with_the_bore() {
    // The same rings at twice the bore: the piston ring's share doubles, the rod's stays.
    let ring = PumpParams {
        seal: rings(C_PER_M, 0.0),
        viscous_damping_n_s_m: 0.0,
        ..PumpParams::nrc_prototype()
    };
    let big = PumpParams {
        piston_diameter_m: 2.0 * D,
        ..ring.clone()
    };
    let c = |p: PumpParams| {
        Pump::new(
            p,
            FluidParams::fresh_water(17.0),
            Heads {
                inlet_head_m: 0.0,
                outlet_head_m: 1.0,
            },
            Effects::default(),
        )
        .damping_n_s_m()
    };
    let expected = C_PER_M * PI * (2.0 * D + D_ROD);
    assert!((c(big) - expected).abs() < 1e-9 * expected);
    assert!((c(ring) - 1600.0).abs() < 1e-9);
}

/// A model problem for the seal's design variables: the seal's loss at a piston speed v and a
/// held pressure difference dp, as a drag force P / v = c_gap v + G dp^2 / v (Couette shear
/// plus leakage dissipation), reported as the design's "peak rod force" so that
/// `minimise_peak_force` minimises P(h, L) = mu pi D L v^2 / h + pi D h^3 dp^2 / (12 mu L).
/// dP/dh = 0 gives h* = sqrt(2 mu L v / dp); at h* both terms grow as sqrt(L), so the optimum
/// length is the shortest allowed.
struct SealLoss {
    base: PumpParams,
    v_m_s: f64,
    dp_pa: f64,
}

impl wavepump::optimise::DesignModel for SealLoss {
    fn base_params(&self) -> &PumpParams {
        &self.base
    }
    fn vapour_pressure_pa(&self) -> f64 {
        2000.0
    }
    fn metrics(&self, p: &PumpParams) -> Vec<wavepump::optimise::SeaStateMetrics> {
        let pump = Pump::new(
            p.clone(),
            FluidParams::fresh_water(17.0),
            Heads {
                inlet_head_m: 0.0,
                outlet_head_m: 1.0,
            },
            Effects::default(),
        );
        let g = pump.leak().expect("a clearance seal").conductance_m3_s_pa;
        let drag = pump.damping_n_s_m() * self.v_m_s + g * self.dp_pa.powi(2) / self.v_m_s;
        vec![wavepump::optimise::SeaStateMetrics {
            weight: 1.0,
            mean_flow_m3_s: vec![1.0],
            peak_rod_force_n: vec![drag],
            min_abs_chamber_pressure_pa: vec![1e5],
            impacts_per_hour: vec![0.0],
            // The leak G dp over the swept flow A2 v of the model's stroke.
            leakage_share: vec![g * self.dp_pa / (p.area_lower_m2() * self.v_m_s)],
            violation: None,
        }]
    }
    fn fresh(&self, _: u64, _: usize) -> Option<Box<dyn wavepump::optimise::DesignModel>> {
        None
    }
}

#[test]
fn the_optimisers_find_the_clearance_that_balances_shear_and_leakage() {
    use wavepump::optimise::global::{self, SwarmOptions};
    use wavepump::optimise::sqp::{self, SqpOptions};
    use wavepump::optimise::{OptimiseSection, PumpDesignProblem};
    let toml = r#"
[optimise]
objective = "minimise_peak_force"
objective_percentile = 100
[optimise.variables.clearance_m]
min = 1.0e-5
max = 2.0e-4
start = 1.5e-4
[optimise.variables.seal_length_m]
min = 0.02
max = 0.1
start = 0.06
"#;
    let path = std::path::Path::new("t.toml");
    let spec = OptimiseSection::from_study_text(path, toml)
        .unwrap()
        .validate(path, false)
        .unwrap();
    let base = PumpParams {
        seal: clearance(0.0),
        viscous_damping_n_s_m: 0.0,
        ..PumpParams::nrc_prototype()
    };
    spec.check_seal(path, &base).unwrap();
    let (v, dp) = (0.1, 1e4);
    let p = PumpDesignProblem::new(
        spec.clone(),
        SealLoss {
            base: base.clone(),
            v_m_s: v,
            dp_pa: dp,
        },
    );
    let h_star = (2.0 * MU * 0.02 * v / dp).sqrt();
    let sqp = sqp::solve(&p, None, &SqpOptions::default(), &|_, _| {}).unwrap();
    let swarm = global::solve(
        &p,
        &SwarmOptions {
            particles: 24,
            iterations: 60,
            seed: 7,
            polish_iterations: 400,
        },
        &|_, _| {},
    )
    .unwrap();
    for r in [&sqp, &swarm] {
        assert!(
            (r.x[0] - h_star).abs() < 0.01 * h_star,
            "{:?} vs {h_star}",
            r.x
        );
        assert!((r.x[1] - 0.02).abs() < 1e-3 * 0.02, "{:?}", r.x);
    }
    // The same variables are refused on a ring-sealed pump, and a clearance box beyond the
    // thin-film limit is refused, by name.
    let ringed = PumpParams {
        seal: rings(C_PER_M, 0.0),
        ..base.clone()
    };
    let msg = spec.check_seal(path, &ringed).unwrap_err().to_string();
    assert!(msg.contains("optimise.variables.clearance_m"), "{msg}");
    let wide = toml.replace("max = 2.0e-4", "max = 4.0e-3");
    let spec = OptimiseSection::from_study_text(path, &wide)
        .unwrap()
        .validate(path, false)
        .unwrap();
    let msg = spec.check_seal(path, &base).unwrap_err().to_string();
    assert!(msg.contains("optimise.variables.clearance_m.max"), "{msg}");
}

#[test]
fn the_volumetric_efficiency_constraint_caps_the_clearance_at_its_closed_form() {
    use wavepump::optimise::global::{self, SwarmOptions};
    use wavepump::optimise::sqp::{self, SqpOptions};
    use wavepump::optimise::{DesignProblem, OptimiseSection, PumpDesignProblem};
    // The model of the test above at L = 50 mm: the loss alone wants h* = 32.9 um, where
    // 3.4e-4 of the swept flow A2 v leaks. Requiring 0.9999 delivered caps the leak
    // G dp <= 1e-4 A2 v: h_max = (12 mu L 1e-4 A2 v / (pi D dp))^(1/3) = 21.7 um, the optimum.
    let toml = r#"
[optimise]
objective = "minimise_peak_force"
objective_percentile = 100
[optimise.variables.clearance_m]
min = 1.0e-5
max = 2.0e-4
start = 1.5e-4
[optimise.constraints]
volumetric_efficiency_min = 0.9999
"#;
    let path = std::path::Path::new("t.toml");
    let spec = OptimiseSection::from_study_text(path, toml)
        .unwrap()
        .validate(path, false)
        .unwrap();
    let base = PumpParams {
        seal: clearance(0.0),
        viscous_damping_n_s_m: 0.0,
        ..PumpParams::nrc_prototype()
    };
    let (v, dp) = (0.1, 1e4);
    let p = PumpDesignProblem::new(
        spec,
        SealLoss {
            base: base.clone(),
            v_m_s: v,
            dp_pa: dp,
        },
    );
    let a2 = PI * D * D / 4.0;
    let h_max = (12.0 * MU * L * 1e-4 * a2 * v / (PI * D * dp)).cbrt();
    assert!(h_max < (2.0 * MU * L * v / dp).sqrt());
    let sqp = sqp::solve(&p, None, &SqpOptions::default(), &|_, _| {}).unwrap();
    let swarm = global::solve(
        &p,
        &SwarmOptions {
            particles: 24,
            iterations: 60,
            seed: 7,
            polish_iterations: 400,
        },
        &|_, _| {},
    )
    .unwrap();
    for r in [&sqp, &swarm] {
        assert!(
            (r.x[0] - h_max).abs() < 0.01 * h_max,
            "{:?} vs {h_max}",
            r.x
        );
    }
    let info = p.constraint_info();
    assert_eq!(info[0].kind.name(), "volumetric_efficiency");
    // Out of range is refused by name.
    let bad = toml.replace("0.9999", "1.5");
    let msg = OptimiseSection::from_study_text(path, &bad)
        .unwrap()
        .validate(path, false)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("optimise.constraints.volumetric_efficiency_min"),
        "{msg}"
    );
}

/// The fast Lord's Cove study (cavitation off) with the pump's seal `seal` (TOML lines).
fn lords_cove_with(seal: &str) -> (tempfile::TempDir, wavepump::study::Study) {
    let sea = repo("sea-states/lords-cove.toml");
    let text = common::fast_lords_cove(&format!("{:?}", sea.display().to_string()))
        .replace(
            "[effects.cavitation]\nenabled = true",
            "[effects.cavitation]\nenabled = false",
        )
        .replace(
            "hose_inner_diameter_m = 0.0159\n",
            &format!("hose_inner_diameter_m = 0.0159\n{seal}\n"),
        );
    let dir = tempfile::tempdir().unwrap();
    let path = temp_file(&dir, "study.toml", &text);
    let study = wavepump::study::load_study(&path).unwrap();
    (dir, study)
}

#[test]
fn a_clearance_sealed_study_reports_its_leakage_share_per_sea_state() {
    use wavepump::study::output::sea_states_csv;
    use wavepump::study::run::run_study;
    let header_of = |csv: String| -> Vec<String> {
        let first = csv.lines().next().unwrap_or_default().to_string();
        first.split(',').map(str::to_string).collect()
    };
    let fixed = run_study(&lords_cove_with("").1, false).unwrap();
    let header = header_of(sea_states_csv(&fixed.sea_states).unwrap());
    assert_eq!(header.last().unwrap(), "stroke_used_m");
    assert!(fixed.sea_states.iter().all(|s| s.leakage_share.is_none()));
    let seal = "[pump.seal]\nkind = \"clearance\"\nclearance_m = 2.0e-4\nlength_m = 0.03\n\
                rod_damping_n_s_m2 = 5447.0\n";
    let leaky = run_study(&lords_cove_with(seal).1, false).unwrap();
    let csv = sea_states_csv(&leaky.sea_states).unwrap();
    let leaky_header = header_of(csv.clone());
    assert_eq!(leaky_header.last().unwrap(), "leakage_share");
    assert_eq!(leaky_header[..header.len()], header[..]);
    // Every row has the header's width, its last field the state's share as `{}` prints it.
    for (line, s) in csv.lines().skip(1).zip(&leaky.sea_states) {
        let last = line.rsplit(',').next().unwrap();
        assert_eq!(last, format!("{}", s.leakage_share.unwrap()), "{line}");
    }
    for (s, f) in leaky.sea_states.iter().zip(&fixed.sea_states) {
        let share = s.leakage_share.unwrap();
        assert!((0.0..1.0).contains(&share), "{}: {share}", s.name);
        // Wherever the piston moves, some of its sweep leaks.
        if f.mean_flow_m3_s > 1e-6 {
            assert!(share > 0.0, "{}", s.name);
        }
    }
}

/// Run the wavepump binary in `dir`; it must succeed.
fn wavepump_ok(dir: &Path, args: &[&str]) {
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_wavepump"))
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "wavepump {args:?}: {}",
        String::from_utf8_lossy(&run.stderr)
    );
}

#[test]
fn shards_of_a_clearance_sealed_study_merge_to_the_whole_runs_leakage_share() {
    let seal = "[pump.seal]\nkind = \"clearance\"\nclearance_m = 2.0e-4\nlength_m = 0.03\n";
    let (dir, study) = lords_cove_with(seal);
    let d = dir.path();
    let path = study.path.display().to_string();
    wavepump_ok(d, &["study", &path, "--out", "whole"]);
    for spec in ["0/2", "1/2"] {
        wavepump_ok(d, &["study", &path, "--shard", spec, "--out", "sh"]);
    }
    wavepump_ok(d, &["merge", "merged", "sh"]);
    let whole = std::fs::read_to_string(d.join("whole/sea_states.csv")).unwrap();
    let merged = std::fs::read_to_string(d.join("merged/sea_states.csv")).unwrap();
    assert!(
        whole.lines().next().unwrap().ends_with(",leakage_share"),
        "{whole}"
    );
    assert_eq!(
        merged, whole,
        "the merged shards give the whole run's table"
    );
}
