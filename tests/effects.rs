//! Each effect the NRC model lacks shows its physical signature, against closed forms written
//! here from the physics (not from the library).

mod common;

use common::nrc_pump;
use wavepump::pump::prescribed::{evaluate, sinusoid, Kinematics};
use wavepump::pump::{Cavitation, CoulombFriction, Effects, FluidInertia, ValveCracking};
use wavepump::series::Sample;
use wavepump::simulate::run_force_driven;
use wavepump::solve::DriveTerms;

const PI: f64 = std::f64::consts::PI;

fn motion(period_s: f64, cycles: f64) -> Vec<Kinematics> {
    let n = (cycles * 400.0) as usize;
    (0..=n)
        .map(|i| sinusoid(0.24, period_s, 0.0, i as f64 * period_s / 400.0))
        .collect()
}

fn areas() -> (f64, f64) {
    let a2 = PI * 0.0635_f64.powi(2) / 4.0;
    (a2 - PI * 0.03_f64.powi(2) / 4.0, a2)
}

fn run(effects: Effects, head: f64, period: f64) -> Vec<Sample> {
    evaluate(&nrc_pump(0.0, head, effects), &motion(period, 3.0))
}

#[test]
fn fluid_inertia_is_an_added_mass_in_phase_with_acceleration() {
    let (l_in, l_out) = (4.0, 6.5);
    let fi = Effects {
        fluid_inertia: Some(FluidInertia {
            inlet_hose_length_m: l_in,
            outlet_hose_length_m: l_out,
        }),
        ..Effects::default()
    };
    let base = run(Effects::default(), 4.04, 5.0);
    let with = run(fi, 4.04, 5.0);
    let (a1, a2) = areas();
    let hose = PI * 0.0159_f64.powi(2) / 4.0;
    // Upstroke: chamber 1 pushes water up the outlet hose, chamber 2 draws from the inlet hose.
    let m_up = 1000.0 / hose * (l_out * a1 * a1 + l_in * a2 * a2);
    let m_down = 1000.0 / hose * (l_out * a2 * a2 + l_in * a1 * a1);
    for (b, w) in base.iter().zip(&with) {
        let m = if b.velocity_m_s >= 0.0 { m_up } else { m_down };
        let df = w.force_n - b.force_n;
        assert!(
            (df - m * b.acceleration_m_s2).abs() < 1e-9 * (1.0 + df.abs()),
            "force term m a"
        );
        assert!((w.components.fluid_inertia_n - df).abs() < 1e-9 * (1.0 + df.abs()));
        // Acceleration head on the filling chamber: rho L_in / A_h dq/dt.
        if b.velocity_m_s >= 0.0 {
            let dp2 = -1000.0 * l_in / hose * a2 * b.acceleration_m_s2;
            assert!((w.p2_pa - b.p2_pa - dp2).abs() < 1e-6 * (1.0 + dp2.abs()));
        }
    }
    // In phase with the acceleration: correlation of the force change with x'' is 1 per stroke.
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (b, w) in base.iter().zip(&with).filter(|(b, _)| b.velocity_m_s > 0.0) {
        let (x, y) = (b.acceleration_m_s2, w.force_n - b.force_n);
        sxy += x * y;
        sxx += x * x;
        syy += y * y;
    }
    assert!(sxy / (sxx * syy).sqrt() > 0.999_999);
}

#[test]
fn coulomb_friction_opposes_motion_and_leaves_pressures_alone() {
    let fc = 35.0;
    let e = Effects {
        coulomb_friction: Some(CoulombFriction::coulomb(fc)),
        ..Effects::default()
    };
    let base = run(Effects::default(), 0.64, 5.0);
    let with = run(e, 0.64, 5.0);
    for (b, w) in base.iter().zip(&with) {
        let s = if b.velocity_m_s >= 0.0 { 1.0 } else { -1.0 };
        assert!((w.force_n - b.force_n - s * fc).abs() < 1e-9);
        assert_eq!(w.p1_pa, b.p1_pa);
        assert_eq!(w.p2_pa, b.p2_pa);
    }
}

#[test]
fn valve_cracking_looks_like_friction_in_force_but_shifts_both_chamber_pressures() {
    let pc = 7500.0;
    let e = Effects {
        valve_cracking: Some(ValveCracking {
            cracking_pressure_pa: pc,
        }),
        ..Effects::default()
    };
    let base = run(Effects::default(), 0.64, 5.0);
    let with = run(e, 0.64, 5.0);
    let (a1, a2) = areas();
    for (b, w) in base.iter().zip(&with) {
        let s = if b.velocity_m_s >= 0.0 { 1.0 } else { -1.0 };
        assert!((w.force_n - b.force_n - s * pc * (a1 + a2)).abs() < 1e-9);
        // Upstroke: chamber 1 discharges (p1 up by pc), chamber 2 fills (p2 down by pc).
        assert!((w.p1_pa - b.p1_pa - s * pc).abs() < 1e-9);
        assert!((w.p2_pa - b.p2_pa + s * pc).abs() < 1e-9);
    }
}

#[test]
fn cavitation_clamps_the_filling_chamber_and_loses_volume() {
    // A 1.2 s period drives the filling chamber far below vacuum in the NRC model.
    let period = 1.2;
    let base = run(Effects::default(), 0.64, period);
    let p_atm = 101_325.0;
    let lowest_nrc = base
        .iter()
        .map(|s| s.p2_pa.min(s.p1_pa) + p_atm)
        .fold(f64::INFINITY, f64::min);
    assert!(
        lowest_nrc < 0.0,
        "the NRC model predicts a negative absolute pressure: {lowest_nrc}"
    );
    let p_release = 3000.0;
    let e = Effects {
        cavitation: Some(Cavitation::vaporous(p_release)),
        ..Effects::default()
    };
    let pump = nrc_pump(0.0, 0.64, e);
    let with = evaluate(&pump, &motion(period, 3.0));
    let lowest = with
        .iter()
        .map(|s| s.p2_pa.min(s.p1_pa) + p_atm)
        .fold(f64::INFINITY, f64::min);
    assert!(
        (lowest - p_release).abs() < 1e-6,
        "clamped at the release pressure: {lowest}"
    );
    let summary = wavepump::series::summarise(&pump, &with, None);
    assert!(
        summary.cavitation_time_fraction > 0.05,
        "{}",
        summary.cavitation_time_fraction
    );
    assert!(summary.min_cavitation_margin_pa.abs() < 1e-6);
    let ideal = wavepump::series::summarise(&pump, &base, None);
    assert!(
        summary.delivered_volume_m3 < 0.98 * ideal.delivered_volume_m3,
        "voids cost delivered volume"
    );
    // Closed form of the lost volume: the inlet passes at most
    // q_max = C A_o sqrt(2 (p_atm + p_in - p_release)/rho) into a clamped chamber. With
    // v = V cos(theta), a void grows while A V cos(theta) > q_max (|theta| < theta0) and refills
    // at q_max - A v until the stroke ends; what is left collapses on the next stroke unpumped.
    let q_max =
        0.4136 * PI * 0.0158_f64.powi(2) / 4.0 * (2.0 * (p_atm - p_release) / 1000.0).sqrt();
    let (a1, a2) = areas();
    let w = 2.0 * PI / period;
    let v_peak = 0.12 * w;
    // Void left at the end of a suction stroke that starts at theta = -pi/2 (or at 0: `half`).
    let lost = |a: f64, half: bool| -> f64 {
        let theta0 = (q_max / (a * v_peak)).acos();
        let grow =
            (if half { 1.0 } else { 2.0 }) * (a * v_peak * theta0.sin() - q_max * theta0) / w;
        let refill = (q_max * (PI / 2.0 - theta0) - a * v_peak * (1.0 - theta0.sin())) / w;
        (grow - refill).max(0.0)
    };
    // x = a0 sin(w t) from t = 0 over three periods: chamber 2 fills on a half upstroke and two
    // full ones whose voids collapse on the three downstrokes; chamber 1 fills on the three
    // downstrokes and its voids collapse on the following upstrokes (the last one a quarter
    // cycle, still longer than the void).
    let expected_loss = lost(a2, true) + 2.0 * lost(a2, false) + 3.0 * lost(a1, false);
    let loss = ideal.delivered_volume_m3 - summary.delivered_volume_m3;
    assert!(expected_loss > 0.0);
    assert!(
        (loss - expected_loss).abs() / expected_loss < 0.02,
        "lost volume {loss} m3 vs closed form {expected_loss} m3"
    );
}

#[test]
fn friction_widens_the_band_a_force_driven_piston_rests_in() {
    let pump = nrc_pump(0.0, 0.64, Effects::default());
    let (a1, a2) = areas();
    let p_out = 1000.0 * 9.81 * 0.64;
    let weight = 1.8303 * 9.81;
    // Band without friction: F in [weight - p_out A2, weight + p_out A1].
    let up = weight + p_out * a1;
    let fc = 40.0;
    let force: Vec<f64> = (0..=2000)
        .map(|i| weight + (up - weight + 0.6 * fc) * (i as f64 * 0.01).sin().signum())
        .collect();
    let moving = run_force_driven(&pump, DriveTerms::default(), &force, 0.01, 0.0, 0.0, false);
    assert!(moving.totals.delivered_volume_m3 > 0.0);
    let pump_f = nrc_pump(
        0.0,
        0.64,
        Effects {
            coulomb_friction: Some(CoulombFriction::coulomb(fc)),
            ..Effects::default()
        },
    );
    let held = run_force_driven(
        &pump_f,
        DriveTerms::default(),
        &force,
        0.01,
        0.0,
        0.0,
        false,
    );
    assert_eq!(held.totals.delivered_volume_m3, 0.0);
    let _ = a2;
}
