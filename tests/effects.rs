//! Each effect the NRC model lacks shows its physical signature, against closed forms written
//! here from the physics (not from the library).

mod common;

use common::nrc_pump;
use wavepump::pump::prescribed::{evaluate, sinusoid, Kinematics};
use wavepump::pump::{Cavitation, CoulombFriction, Effects, FluidInertia, ValveCracking};
use wavepump::series::Sample;
use wavepump::simulate::run_force_driven;
use wavepump::solve::DriveOptions;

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
    let moving = run_force_driven(
        &pump,
        &force,
        0.01,
        &DriveOptions {
            ..DriveOptions::default()
        },
    );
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
        &force,
        0.01,
        &DriveOptions {
            ..DriveOptions::default()
        },
    );
    assert_eq!(held.totals.delivered_volume_m3, 0.0);
    let _ = a2;
}

/// Seal friction with a Stribeck peak and a regularisation velocity is, at every sample, the
/// closed form (F_c + F_s exp(-(v/v_s)^2)) tanh(v/v_reg) against the motion, in the force only;
/// without the optional keys it is plain Coulomb friction F_c sign(x').
#[test]
fn stribeck_friction_is_the_closed_form_and_plain_coulomb_is_unchanged() {
    let (fc, fs, vs, vr) = (30.0, 40.0, 0.04, 0.01);
    let with = |f: CoulombFriction| {
        run(
            Effects {
                coulomb_friction: Some(f),
                ..Effects::default()
            },
            4.04,
            5.0,
        )
    };
    let base = run(Effects::default(), 4.04, 5.0);
    let stribeck = with(CoulombFriction {
        force_n: fc,
        stribeck_force_n: fs,
        stribeck_velocity_m_s: vs,
        regularisation_velocity_m_s: vr,
    });
    for (b, s) in base.iter().zip(&stribeck) {
        let v = b.velocity_m_s;
        let want = (fc + fs * (-(v / vs).powi(2)).exp()) * (v / vr).tanh();
        let df = s.force_n - b.force_n;
        assert!(
            (df - want).abs() < 1e-9 * (1.0 + want.abs()),
            "{df} vs {want}"
        );
        assert!((s.components.friction_n - want).abs() < 1e-9 * (1.0 + want.abs()));
        assert_eq!((s.p1_pa, s.p2_pa), (b.p1_pa, b.p2_pa), "no pressure change");
    }
    let plain = with(CoulombFriction::coulomb(fc));
    let parsed: CoulombFriction = serde_json::from_str(r#"{"force_n": 30.0}"#).unwrap();
    assert_eq!(parsed, CoulombFriction::coulomb(fc));
    for (p, b) in plain.iter().zip(&base) {
        let want = if b.velocity_m_s >= 0.0 { fc } else { -fc };
        assert!(
            (p.force_n - b.force_n - want).abs() < 1e-9,
            "plain Coulomb step"
        );
    }
}

/// Gaseous cavitation (void persistence 0): the filling chamber floors at the release pressure
/// exactly while the liquid pressure would lie below it, recovers as soon as it rises, and no
/// volume is lost; vaporous cavitation at the same pressure holds the clamp longer and loses
/// volume.
#[test]
fn gaseous_cavitation_floors_the_pressure_without_a_void() {
    let period = 1.6;
    let p_atm = 101_325.0;
    let p_release = 60_000.0;
    let base = run(Effects::default(), 0.64, period);
    let with = |c: Cavitation| {
        let pump = nrc_pump(
            0.0,
            0.64,
            Effects {
                cavitation: Some(c),
                ..Effects::default()
            },
        );
        let s = evaluate(&pump, &motion(period, 3.0));
        let sum = wavepump::series::summarise(&pump, &s, None);
        (s, sum)
    };
    let (gas, gas_sum) = with(Cavitation::gaseous(p_release));
    let (vap, vap_sum) = with(Cavitation::vaporous(p_release));
    let mut clamped = 0;
    for (b, g) in base.iter().zip(&gas) {
        for (k, (pb, pg)) in [(b.p1_pa, g.p1_pa), (b.p2_pa, g.p2_pa)]
            .into_iter()
            .enumerate()
        {
            let below = pb + p_atm < p_release;
            assert_eq!(
                g.clamped[k], below,
                "clamped exactly while below the release pressure"
            );
            let want = if below { p_release - p_atm } else { pb };
            assert!((pg - want).abs() < 1e-6, "p{} = {pg} vs {want}", k + 1);
            clamped += below as usize;
        }
        assert_eq!(g.flow_m3_s, b.flow_m3_s, "no lost delivery");
    }
    assert!(clamped > 10, "the case cavitates ({clamped} samples)");
    let vap_clamped: usize = vap
        .iter()
        .map(|s| s.clamped.iter().filter(|c| **c).count())
        .sum();
    assert!(vap_clamped > clamped, "voids hold the clamp longer");
    assert!(vap_sum.delivered_volume_m3 < gas_sum.delivered_volume_m3);
}
