//! The force-driven solver (A.13): stability at large steps, convergence order against a fine
//! reference, the stick phase, end stops, energy and volume balance, the report's Figure 8.

mod common;

use common::nrc_pump;
use wavepump::drive::Body;
use wavepump::pump::Effects;
use wavepump::simulate::run_force_driven;
use wavepump::solve::{DriveOptions, DriveTerms};

/// A wave-like force: weight-compensated sinusoid plus a slower component, sampled at `dt`.
fn wave_force(dt: f64, duration: f64) -> Vec<f64> {
    let n = (duration / dt).round() as usize;
    (0..=n)
        .map(|i| {
            let t = i as f64 * dt;
            18.0 + 520.0 * (2.0 * std::f64::consts::PI * t / 5.0).sin()
                + 90.0 * (2.0 * std::f64::consts::PI * t / 11.0 + 0.3).sin()
        })
        .collect()
}

/// Position of a run at time t (samples on its grid).
fn position_at(samples: &[wavepump::series::Sample], t: f64) -> f64 {
    let dt = samples[1].time_s - samples[0].time_s;
    samples[(t / dt).round() as usize].position_m
}

#[test]
fn stable_and_accurate_at_20_ms() {
    let pump = nrc_pump(0.0, 4.04, Effects::default());
    let fine = run_force_driven(
        &pump,
        &wave_force(1e-4, 40.0),
        1e-4,
        &DriveOptions {
            ..DriveOptions::default()
        },
    );
    let coarse = run_force_driven(
        &pump,
        &wave_force(0.02, 40.0),
        0.02,
        &DriveOptions {
            ..DriveOptions::default()
        },
    );
    let mut worst = 0.0_f64;
    for s in &coarse.samples {
        assert!(s.position_m.is_finite() && s.velocity_m_s.is_finite());
        worst = worst.max((s.position_m - position_at(&fine.samples, s.time_s)).abs());
    }
    // Stroke is about 0.3 m: 20 ms steps stay within 1 mm of the 0.1 ms reference.
    assert!(worst < 1e-3, "position error {worst} m at dt = 20 ms");
    let q_fine = fine.totals.delivered_volume_m3;
    let q_coarse = coarse.totals.delivered_volume_m3;
    assert!(
        (q_coarse - q_fine).abs() / q_fine < 2e-3,
        "delivered volume {q_coarse} vs {q_fine}"
    );
}

#[test]
fn stable_at_50_ms_where_explicit_rk4_diverges() {
    let pump = nrc_pump(0.0, 9.13, Effects::default());
    let run = run_force_driven(
        &pump,
        &wave_force(0.05, 200.0),
        0.05,
        &DriveOptions {
            ..DriveOptions::default()
        },
    );
    let vmax = run
        .samples
        .iter()
        .map(|s| s.velocity_m_s.abs())
        .fold(0.0, f64::max);
    assert!(vmax.is_finite() && vmax < 1.0, "velocity bounded: {vmax}");
    // Explicit RK4 on the linear part alone: the amplification of x' = -c/m x at h = 50 ms.
    let z: f64 = -1600.0 / 1.8303 * 0.05;
    let rk4 = 1.0 + z + z * z / 2.0 + z.powi(3) / 6.0 + z.powi(4) / 24.0;
    assert!(rk4.abs() > 1.0, "RK4 amplification {rk4} would diverge");
}

#[test]
fn second_order_convergence_against_a_fine_reference() {
    let pump = nrc_pump(0.0, 4.04, Effects::default());
    let duration = 30.0;
    let reference = run_force_driven(
        &pump,
        &wave_force(2e-5, duration),
        2e-5,
        &DriveOptions {
            ..DriveOptions::default()
        },
    );
    let steps = [0.04, 0.02, 0.01, 0.005];
    let mut errors = Vec::new();
    for &dt in &steps {
        let run = run_force_driven(
            &pump,
            &wave_force(dt, duration),
            dt,
            &DriveOptions {
                ..DriveOptions::default()
            },
        );
        let err = run
            .samples
            .iter()
            .map(|s| (s.position_m - position_at(&reference.samples, s.time_s)).abs())
            .fold(0.0, f64::max);
        errors.push(err);
    }
    let orders: Vec<f64> = errors.windows(2).map(|e| (e[0] / e[1]).log2()).collect();
    eprintln!("max position errors {errors:?}, observed orders {orders:?}");
    let mean_order = orders.iter().sum::<f64>() / orders.len() as f64;
    assert!(mean_order > 1.7, "observed order {mean_order} ({orders:?})");
}

#[test]
fn holds_still_inside_the_head_band_without_chatter() {
    // Band at 9.13 m: the piston moves up only when F > m g + p_out A1 (about 238 N) and down
    // only when F < m g - p_out A2 (about -266 N). A force that stays inside never moves it.
    let pump = nrc_pump(0.0, 9.13, Effects::default());
    let force: Vec<f64> = (0..=5000)
        .map(|i| 18.0 + 200.0 * (i as f64 * 0.01).sin())
        .collect();
    let run = run_force_driven(
        &pump,
        &force,
        0.01,
        &DriveOptions {
            x0_m: 0.05,
            ..DriveOptions::default()
        },
    );
    for s in &run.samples {
        assert_eq!(s.velocity_m_s, 0.0);
        assert_eq!(s.position_m, 0.05);
        assert_eq!(s.flow_m3_s, 0.0);
    }
    assert!((run.totals.time_at_rest_fraction - 1.0).abs() < 1e-12);
    // Breakaway happens exactly where the force leaves the band.
    let p_out = 1000.0 * 9.81 * 9.13;
    let a1 = pump.area_upper_m2;
    let threshold = 1.8303 * 9.81 + p_out * a1;
    let dt = 1e-3;
    let ramp: Vec<f64> = (0..=2000)
        .map(|i| threshold - 10.0 + 10.0 * i as f64 * dt)
        .collect();
    let run = run_force_driven(
        &pump,
        &ramp,
        dt,
        &DriveOptions {
            ..DriveOptions::default()
        },
    );
    let first_move = run.samples.iter().find(|s| s.position_m != 0.0).unwrap();
    assert!(
        (first_move.time_s - 1.0).abs() <= dt + 1e-12,
        "breakaway at {}",
        first_move.time_s
    );
}

#[test]
fn energy_and_volume_balance_at_the_default_step() {
    let dt = wavepump::config::case::DEFAULT_DT_S;
    for effects in [
        Effects::default(),
        Effects {
            coulomb_friction: Some(wavepump::pump::CoulombFriction::coulomb(30.0)),
            valve_cracking: Some(wavepump::pump::ValveCracking {
                cracking_pressure_pa: 7000.0,
            }),
            fluid_inertia: Some(wavepump::pump::FluidInertia {
                inlet_hose_length_m: 4.0,
                outlet_hose_length_m: 6.0,
            }),
            cavitation: None,
        },
    ] {
        let pump = nrc_pump(0.0, 4.04, effects);
        let run = run_force_driven(
            &pump,
            &wave_force(dt, 60.0),
            dt,
            &DriveOptions {
                track_energy: true,
                ..DriveOptions::default()
            },
        );
        let e = &run.totals.energy;
        eprintln!("{e:?}");
        assert!(e.applied_work_j > 100.0);
        assert!(
            e.relative_residual() < 1e-6,
            "energy residual {} J of {} J ({:e})",
            e.residual_j(),
            e.applied_work_j,
            e.relative_residual()
        );
        // Every stroke delivers what it sweeps (no cavitation).
        let t = &run.totals;
        assert!((t.swept_volume_m3 - t.delivered_volume_m3).abs() / t.delivered_volume_m3 < 1e-3);
    }
}

#[test]
fn pure_cosine_force_drifts_down_under_its_weight_to_the_end_stop() {
    // The report's Figure 8: a zero-mean cosine force; the piston's weight makes each downstroke
    // longer than the upstroke, so it walks down until it rides the lower end stop.
    let pump = nrc_pump(0.0, 0.64, Effects::default());
    let dt = 0.01;
    let force: Vec<f64> = (0..=12000)
        .map(|i| 120.0 * (2.0 * std::f64::consts::PI * i as f64 * dt / 5.0).cos())
        .collect();
    let run = run_force_driven(
        &pump,
        &force,
        dt,
        &DriveOptions {
            ..DriveOptions::default()
        },
    );
    let x_stop = pump.params.half_travel_m();
    // Mean position over successive cycles falls.
    let cycle = (5.0 / dt) as usize;
    let means: Vec<f64> = run
        .samples
        .chunks(cycle)
        .map(|c| c.iter().map(|s| s.position_m).sum::<f64>() / c.len() as f64)
        .collect();
    assert!(
        means[1] < means[0] && means[2] < means[1],
        "drifts down: {means:?}"
    );
    let lowest = run
        .samples
        .iter()
        .map(|s| s.position_m)
        .fold(f64::INFINITY, f64::min);
    assert!(
        (lowest + x_stop).abs() < 1e-12,
        "reaches the lower stop: {lowest}"
    );
    assert!(run.totals.end_stop_impacts >= 1);
    let highest = run
        .samples
        .iter()
        .map(|s| s.position_m)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(highest < x_stop, "never reaches the upper stop");
}

#[test]
fn float_drive_with_stiffness_converges() {
    // A rigidly coupled float: 300 kg moving mass, 3 kN/m hydrostatic stiffness, 200 N s/m.
    let pump = nrc_pump(0.0, 4.04, Effects::default());
    let drive = DriveTerms {
        extra_mass_kg: 300.0,
        extra_damping_n_s_m: 200.0,
        stiffness_n_m: 3000.0,
    };
    let force = |dt: f64| -> Vec<f64> {
        (0..=(60.0 / dt) as usize)
            .map(|i| 900.0 * (2.0 * std::f64::consts::PI * i as f64 * dt / 7.0).sin())
            .collect()
    };
    let fine = run_force_driven(
        &pump,
        &force(1e-4),
        1e-4,
        &DriveOptions {
            terms: drive,
            ..DriveOptions::default()
        },
    );
    let coarse = run_force_driven(
        &pump,
        &force(0.02),
        0.02,
        &DriveOptions {
            terms: drive,
            track_energy: true,
            ..DriveOptions::default()
        },
    );
    let err = coarse
        .samples
        .iter()
        .map(|s| (s.position_m - position_at(&fine.samples, s.time_s)).abs())
        .fold(0.0, f64::max);
    assert!(err < 2e-3, "float position error {err}");
    assert!(coarse.totals.energy.relative_residual() < 1e-3);
}

/// One loop, two observers: the loop's ballast equals a force carrying m_p g itself, bit for
/// bit, and the study's streaming statistics of a run (no ramp) agree with the sampled run of
/// simulate: the same delivered volume over the same time, the same peak rod force and the
/// same stroke (the extremes of the recorded samples after the start), the same impacts.
#[test]
fn the_study_statistics_and_the_samples_observe_one_loop() {
    let pump = nrc_pump(0.0, 3.0, Effects::default());
    let dt = 0.01;
    let wave: Vec<f64> = wave_force(dt, 60.0).iter().map(|f| f - 18.0).collect();
    let ballast = pump.params.piston_mass_kg * pump.fluid.gravity_m_s2;
    let carried: Vec<f64> = wave.iter().map(|f| f + ballast).collect();
    let energy = DriveOptions {
        track_energy: true,
        ..DriveOptions::default()
    };
    let by_loop = run_force_driven(
        &pump,
        &wave,
        dt,
        &DriveOptions {
            ballast: true,
            ..energy
        },
    );
    let by_caller = run_force_driven(&pump, &carried, dt, &energy);
    assert_eq!(by_loop.samples, by_caller.samples);
    assert_eq!(by_loop.totals, by_caller.totals);

    let stats =
        wavepump::study::run_realisation(&pump, &Body::rigid(DriveTerms::default()), &wave, dt, 0)
            .passed()
            .unwrap();
    let t = by_loop.totals.steps as f64 * dt;
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    assert!(rel(stats.duration_s, t) < 1e-12);
    assert!(rel(stats.mean_flow_m3_s, by_loop.totals.delivered_volume_m3 / t) < 1e-12);
    let after_start = &by_loop.samples[1..];
    let peak = after_start
        .iter()
        .map(|s| s.force_n.abs())
        .fold(0.0, f64::max);
    assert_eq!(stats.peak_rod_force_n, peak);
    let (lo, hi) = after_start
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| {
            (lo.min(s.position_m), hi.max(s.position_m))
        });
    assert_eq!(stats.stroke_used_m, hi - lo);
    let impacts = by_loop.totals.end_stop_impacts as f64;
    assert_eq!(stats.impacts_per_hour, impacts / t * 3600.0);
    assert!(stats.mean_flow_m3_s > 0.0);
}
