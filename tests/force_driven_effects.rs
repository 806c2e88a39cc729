//! The force-driven solver with the velocity-dependent seal friction (Stribeck peak,
//! regularisation velocity) and with gaseous and partly persistent cavitation: closed forms
//! (breakaway, steady sliding, creep), convergence against an independent RK4 reference on the
//! smooth regularised law, stability at the study step for stiff regularisation, the energy
//! balance, and the gaseous limit against the Pump's prescribed-motion chamber law.

mod common;

use common::nrc_pump;
use wavepump::pump::prescribed::{evaluate, Kinematics};
use wavepump::pump::{Cavitation, CoulombFriction, Effects, Pump};
use wavepump::series::Sample;
use wavepump::simulate::run_force_driven;
use wavepump::solve::DriveOptions;

const G: f64 = 9.81;
const TAU: f64 = std::f64::consts::TAU;

/// A wave-like force sampled at `dt`: `mean` plus a 5 s and an 11 s component.
fn wave_force(dt: f64, duration: f64, mean: f64) -> Vec<f64> {
    scaled_wave_force(dt, duration, mean, 1.0)
}

/// [`wave_force`] with its amplitudes (520 N and 90 N) times `scale`.
fn scaled_wave_force(dt: f64, duration: f64, mean: f64, scale: f64) -> Vec<f64> {
    let n = (duration / dt).round() as usize;
    (0..=n)
        .map(|i| {
            let t = i as f64 * dt;
            mean + scale * (520.0 * (TAU * t / 5.0).sin() + 90.0 * (TAU * t / 11.0 + 0.3).sin())
        })
        .collect()
}

fn stribeck(force_n: f64, stribeck_force_n: f64, v_s: f64, v_r: f64) -> CoulombFriction {
    CoulombFriction {
        force_n,
        stribeck_force_n,
        stribeck_velocity_m_s: v_s,
        regularisation_velocity_m_s: v_r,
    }
}

fn with_friction(f: CoulombFriction) -> Effects {
    Effects {
        coulomb_friction: Some(f),
        ..Effects::default()
    }
}

/// Root of a decreasing function on [lo, hi] by bisection (independent of the solver).
fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    assert!(f(lo) > 0.0 && f(hi) < 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

fn run(pump: &Pump, force: &[f64], dt: f64, energy: bool) -> wavepump::simulate::ForceDrivenRun {
    run_force_driven(
        pump,
        force,
        dt,
        &DriveOptions {
            track_energy: energy,
            ..DriveOptions::default()
        },
    )
}

/// Without heads the only forces at rest are the weight and friction. A constant force between
/// the running level F_c and the breakaway F_c + F_s never moves the piston (the ideal law holds
/// it); above the breakaway it slides at the velocity where the Stribeck curve, the orifice
/// losses and the viscous damping balance the force, solved here by bisection.
#[test]
fn stribeck_breakaway_and_steady_sliding_closed_forms() {
    let (fc, fs, vs) = (30.0, 20.0, 0.05);
    let pump = nrc_pump(0.0, 0.0, with_friction(stribeck(fc, fs, vs, 0.0)));
    let weight = pump.mass_kg() * G;
    let dt = 0.02;
    // Above running friction, below breakaway: no motion at all.
    let held = run(&pump, &vec![weight + 45.0; 501], dt, false);
    assert!(held
        .samples
        .iter()
        .all(|s| s.position_m == 0.0 && s.velocity_m_s == 0.0));
    let held_down = run(&pump, &vec![weight - 45.0; 501], dt, false);
    assert!(held_down.samples.iter().all(|s| s.position_m == 0.0));
    // Above breakaway: the steady velocity of F = m g + F_f(v) + gamma v^2 + c v.
    let gamma = pump.gamma_n_s2_m2;
    let c = pump.damping_n_s_m();
    let push = 200.0;
    let v_ss = bisect(
        |v| push - (fc + fs * (-(v / vs) * (v / vs)).exp()) - gamma * v * v - c * v,
        0.0,
        1.0,
    );
    // Start at mid-stroke far enough down that the run stays inside the travel.
    let x0 = -0.2;
    let steps = 2000;
    let f = vec![weight + push; steps + 1];
    let slide = run_force_driven(
        &pump,
        &f,
        1e-4,
        &DriveOptions {
            x0_m: x0,
            ..DriveOptions::default()
        },
    );
    let v_end = slide.samples.last().unwrap().velocity_m_s;
    assert!(
        (v_end - v_ss).abs() < 1e-9 * v_ss,
        "steady velocity {v_end} vs closed form {v_ss}"
    );
    // A ramp breaks away exactly when it reaches F_c + F_s above the weight.
    let rate = 100.0; // N/s
    let t_break = (fc + fs) / rate;
    let ramp: Vec<f64> = (0..=100).map(|i| weight + rate * i as f64 * dt).collect();
    let r = run(&pump, &ramp, dt, false);
    for s in &r.samples {
        if s.time_s <= t_break - 1e-9 {
            assert_eq!(s.position_m, 0.0, "moved before breakaway at {}", s.time_s);
        } else if s.time_s >= t_break + dt {
            assert!(s.position_m > 0.0, "still at rest at {}", s.time_s);
        }
    }
}

/// With a regularisation velocity friction vanishes at rest: a force below the breakaway that
/// the ideal law holds makes the piston creep at v_r atanh-like speed, the root of
/// F = F_f(v) + gamma v^2 + c v.
#[test]
fn regularised_friction_creeps_below_breakaway() {
    let (fc, vr) = (30.0, 1e-3);
    let pump = nrc_pump(0.0, 0.0, with_friction(stribeck(fc, 0.0, 0.0, vr)));
    let weight = pump.mass_kg() * G;
    let (gamma, c) = (pump.gamma_n_s2_m2, pump.damping_n_s_m());
    let push = 20.0;
    let v_ss = bisect(
        |v| push - fc * (v / vr).tanh() - gamma * v * v - c * v,
        0.0,
        1.0,
    );
    let f = vec![weight + push; 201];
    let r = run(&pump, &f, 0.05, false);
    let v_end = r.samples.last().unwrap().velocity_m_s;
    assert!(v_ss > 0.0 && v_ss < vr, "creep {v_ss} below v_r");
    assert!(
        (v_end - v_ss).abs() < 1e-9 * v_ss,
        "creep velocity {v_end} vs closed form {v_ss}"
    );
}

/// An independent RK4 integration of M x'' = F(t) - m g - F_f(x') - gamma x'|x'| - c x' (no
/// heads, so the right side is smooth apart from x'|x'|), F linear between the samples of
/// `force` at `dt`, with `sub` RK4 steps per sample; returns the positions at the samples.
fn rk4_reference(
    pump: &Pump,
    friction: CoulombFriction,
    force: &[f64],
    dt: f64,
    sub: usize,
) -> Vec<f64> {
    let m = pump.mass_kg();
    let (gamma, c) = (pump.gamma_n_s2_m2, pump.damping_n_s_m());
    let (fc, fs, vs, vr) = (
        friction.force_n,
        friction.stribeck_force_n,
        friction.stribeck_velocity_m_s,
        friction.regularisation_velocity_m_s,
    );
    let accel = |f: f64, v: f64| {
        let ff = (fc + fs * (-(v / vs) * (v / vs)).exp()) * (v / vr).tanh();
        (f - m * G - ff - gamma * v * v.abs() - c * v) / m
    };
    let h = dt / sub as f64;
    let (mut x, mut v) = (0.0_f64, 0.0_f64);
    let mut out = vec![x];
    for w in force.windows(2) {
        for j in 0..sub {
            let f_at = |tau: f64| w[0] + (w[1] - w[0]) * tau / dt;
            let t0 = j as f64 * h;
            let (f0, fm, f1) = (f_at(t0), f_at(t0 + 0.5 * h), f_at(t0 + h));
            let k1 = (v, accel(f0, v));
            let k2 = (v + 0.5 * h * k1.1, accel(fm, v + 0.5 * h * k1.1));
            let k3 = (v + 0.5 * h * k2.1, accel(fm, v + 0.5 * h * k2.1));
            let k4 = (v + h * k3.1, accel(f1, v + h * k3.1));
            x += h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
            v += h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
        }
        out.push(x);
    }
    out
}

fn max_position_error(samples: &[Sample], reference: &[f64], ref_dt: f64) -> f64 {
    samples
        .iter()
        .map(|s| (s.position_m - reference[(s.time_s / ref_dt).round() as usize]).abs())
        .fold(0.0, f64::max)
}

/// On the smooth regularised Stribeck law the stepper converges to an independent RK4
/// reference at second order (the exponential Rosenbrock-Euler order).
#[test]
fn regularised_stribeck_converges_at_second_order_to_rk4() {
    let friction = stribeck(30.0, 20.0, 0.05, 0.01);
    let pump = nrc_pump(0.0, 0.0, with_friction(friction));
    let weight = pump.mass_kg() * G;
    let duration = 20.0;
    let ref_dt = 1e-3;
    let reference = rk4_reference(
        &pump,
        friction,
        &scaled_wave_force(ref_dt, duration, weight, 0.3),
        ref_dt,
        20,
    );
    let steps = [0.04, 0.02, 0.01, 0.005];
    let errors: Vec<f64> = steps
        .iter()
        .map(|&dt| {
            let r = run(
                &pump,
                &scaled_wave_force(dt, duration, weight, 0.3),
                dt,
                false,
            );
            max_position_error(&r.samples, &reference, ref_dt)
        })
        .collect();
    let orders: Vec<f64> = errors.windows(2).map(|e| (e[0] / e[1]).log2()).collect();
    eprintln!("max position errors {errors:?}, observed orders {orders:?}");
    let mean_order = orders.iter().sum::<f64>() / orders.len() as f64;
    assert!(mean_order > 1.7, "observed order {mean_order} ({orders:?})");
    assert!(errors[3] < 1e-4, "error at 5 ms {} m", errors[3]);
}

/// A stiff regularisation (v_r = 0.1 mm/s: friction slope F_c/v_r = 3e5 N s/m, M/slope about
/// 6 us) at the study step of 50 ms: stable and within 1 mm of a 5 us RK4 reference (explicit RK4 at 50 ms would need 10,000 times smaller steps).
#[test]
fn stiff_regularisation_is_stable_at_the_study_step() {
    let friction = stribeck(30.0, 20.0, 0.05, 1e-4);
    let pump = nrc_pump(0.0, 0.0, with_friction(friction));
    let weight = pump.mass_kg() * G;
    let duration = 20.0;
    let ref_dt = 1e-3;
    let reference = rk4_reference(
        &pump,
        friction,
        &scaled_wave_force(ref_dt, duration, weight, 0.3),
        ref_dt,
        200,
    );
    let r = run(
        &pump,
        &scaled_wave_force(0.05, duration, weight, 0.3),
        0.05,
        false,
    );
    let err = max_position_error(&r.samples, &reference, ref_dt);
    let stroke = reference.iter().fold(0.0_f64, |a, &x| a.max(x.abs()));
    eprintln!("v_r 1e-4 at 50 ms: max position error {err} m (stroke amplitude {stroke} m)");
    assert!(
        stroke > 0.03 && stroke < 0.2,
        "stroke amplitude {stroke} m inside the travel"
    );
    assert!(err < 1e-3, "position error {err} m");
    // With heads (the valves' stick band) and the study step, still bounded and plausible.
    let pump = nrc_pump(0.0, 4.04, with_friction(friction));
    let r = run(&pump, &wave_force(0.05, 200.0, 18.0), 0.05, true);
    let vmax = r
        .samples
        .iter()
        .map(|s| s.velocity_m_s.abs())
        .fold(0.0, f64::max);
    assert!(vmax.is_finite() && vmax < 1.0, "velocity bounded: {vmax}");
    assert!(r.totals.energy.relative_residual() < 1e-3);
}

/// Work in = dissipation + hydraulic work + stored energy, to 1e-3, with each new law (and the
/// heads, cracking, and cavitation's clamped chambers).
#[test]
fn energy_balance_with_the_new_laws() {
    let dt = 0.02;
    let cases = [
        ("stribeck", stribeck(30.0, 20.0, 0.05, 0.0), None),
        ("regularised", stribeck(30.0, 0.0, 0.0, 1e-3), None),
        (
            "regularised stribeck",
            stribeck(30.0, 20.0, 0.05, 1e-3),
            None,
        ),
        ("gaseous", CoulombFriction::coulomb(30.0), Some(0.0)),
        (
            "half persistent",
            stribeck(30.0, 20.0, 0.05, 0.0),
            Some(0.5),
        ),
    ];
    for (name, friction, persistence) in cases {
        let effects = Effects {
            coulomb_friction: Some(friction),
            cavitation: persistence.map(|p| Cavitation {
                release_pressure_pa: 90_000.0,
                void_persistence: p,
            }),
            valve_cracking: Some(wavepump::pump::ValveCracking {
                cracking_pressure_pa: 5000.0,
            }),
            ..Effects::default()
        };
        let pump = nrc_pump(0.0, 4.04, effects);
        let r = run(&pump, &wave_force(dt, 60.0, 18.0), dt, true);
        let e = &r.totals.energy;
        eprintln!(
            "{name}: residual {:e} of {} J, friction {} J",
            e.relative_residual(),
            e.applied_work_j,
            e.friction_j
        );
        assert!(
            e.applied_work_j > 100.0 && e.friction_j > 1.0,
            "{name}: {e:?}"
        );
        assert!(
            e.relative_residual() < 1e-3,
            "{name}: residual {:e}",
            e.relative_residual()
        );
    }
}

fn cavitating_pump(persistence: f64) -> Pump {
    nrc_pump(
        0.0,
        4.04,
        Effects {
            cavitation: Some(Cavitation {
                release_pressure_pa: 90_000.0,
                void_persistence: persistence,
            }),
            ..Effects::default()
        },
    )
}

/// Gaseous cavitation on the force-driven solution is the Pump's prescribed-motion chamber law
/// on the resulting motion: at every sample whose step did not change the clamp state the
/// clamped chambers, the chamber pressures and the rod force the law needs for that motion
/// agree with the solver's. No void forms, so every stroke delivers what it sweeps; a void that
/// persists loses delivery, more with more persistence.
#[test]
fn gaseous_limit_is_the_prescribed_chamber_law_on_the_motion() {
    let dt = 0.01;
    let force = wave_force(dt, 60.0, 18.0);
    let pump = cavitating_pump(0.0);
    let r = run(&pump, &force, dt, false);
    let motion: Vec<Kinematics> = r
        .samples
        .iter()
        .map(|s| Kinematics {
            time_s: s.time_s,
            position_m: s.position_m,
            velocity_m_s: s.velocity_m_s,
            acceleration_m_s2: s.acceleration_m_s2,
        })
        .collect();
    let law = evaluate(&pump, &motion);
    let (mut compared, mut clamped) = (0, 0);
    let mut worst_force = 0.0_f64;
    for i in 1..r.samples.len() {
        let (s, p) = (&r.samples[i], &law[i]);
        let next = r.samples.get(i + 1).map_or(s.clamped, |n| n.clamped);
        let steady =
            r.samples[i - 1].clamped == s.clamped && next == s.clamped && s.velocity_m_s != 0.0;
        if !steady {
            continue;
        }
        compared += 1;
        clamped += usize::from(s.clamped.iter().any(|&c| c));
        assert_eq!(s.clamped, p.clamped, "clamp state at {} s", s.time_s);
        for (a, b) in [(s.p1_pa, p.p1_pa), (s.p2_pa, p.p2_pa)] {
            assert!(
                (a - b).abs() < 1e-6 * b.abs().max(1e3),
                "pressure {a} vs {b} at {} s",
                s.time_s
            );
        }
        worst_force = worst_force.max((s.force_n - p.force_n).abs());
    }
    eprintln!("compared {compared} samples, {clamped} clamped, worst rod force {worst_force} N");
    assert!(
        clamped > 100,
        "the case cavitates ({clamped} clamped samples)"
    );
    assert!(compared > r.samples.len() / 2);
    assert!(
        worst_force < 1.0,
        "rod force of the law {worst_force} N off the applied force"
    );
    // No void: delivered = swept. Persistence loses delivery, monotonically.
    let t = &r.totals;
    assert!((t.swept_volume_m3 - t.delivered_volume_m3).abs() <= 1e-12 * t.swept_volume_m3);
    let lost: Vec<f64> = [0.0, 0.5, 1.0]
        .iter()
        .map(|&p| {
            let t = run(&cavitating_pump(p), &force, dt, false).totals;
            (t.swept_volume_m3 - t.delivered_volume_m3) / t.swept_volume_m3
        })
        .collect();
    eprintln!("lost delivery share at persistence 0, 0.5, 1: {lost:?}");
    assert!(lost[0].abs() < 1e-12 && lost[1] > 1e-3 && lost[2] > lost[1]);
}

/// Max position errors of the stepper at 40, 20, 10 and 5 ms against its own 20 us solution
/// over 30 s of the wave force at 4.04 m, and the observed orders.
fn self_convergence(pump: &Pump) -> (Vec<f64>, Vec<f64>) {
    let duration = 30.0;
    let ref_dt = 2e-5;
    let reference: Vec<f64> = run(pump, &wave_force(ref_dt, duration, 18.0), ref_dt, false)
        .samples
        .iter()
        .map(|s| s.position_m)
        .collect();
    let errors: Vec<f64> = [0.04, 0.02, 0.01, 0.005]
        .iter()
        .map(|&dt| {
            let r = run(pump, &wave_force(dt, duration, 18.0), dt, false);
            max_position_error(&r.samples, &reference, ref_dt)
        })
        .collect();
    let orders = errors.windows(2).map(|e| (e[0] / e[1]).log2()).collect();
    (errors, orders)
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// Ideal Stribeck friction with the heads' stick band (breakaway and stop events every
/// stroke): the stepper converges at second order to its own 20 us solution (the events are
/// located exactly, so they cost no order).
#[test]
fn stribeck_with_heads_converges_at_second_order() {
    let pump = nrc_pump(0.0, 4.04, with_friction(stribeck(30.0, 20.0, 0.05, 0.0)));
    let (errors, orders) = self_convergence(&pump);
    eprintln!("Stribeck with heads: max position errors {errors:?}, orders {orders:?}");
    assert!(mean(&orders) > 1.7, "observed orders {orders:?}");
}

/// Gaseous cavitation converges at second order: the clamp starts and ends where the liquid
/// pressure crosses the release pressure, so the force is continuous there. With a partly
/// persistent void the instant the void is gone is located within the step; the release of the
/// clamp then makes a force jump and the order is lower, but 5 ms steps stay within 0.1 mm.
#[test]
fn gaseous_and_partly_persistent_cavitation_converge() {
    let (errors, orders) = self_convergence(&cavitating_pump(0.0));
    eprintln!("gaseous: max position errors {errors:?}, orders {orders:?}");
    assert!(mean(&orders) > 1.7, "observed orders {orders:?}");
    let (errors, orders) = self_convergence(&cavitating_pump(0.5));
    eprintln!("persistence 0.5: max position errors {errors:?}, orders {orders:?}");
    assert!(errors[0] < 1e-3 && errors[3] < 1e-4, "errors {errors:?}");
    assert!(errors.windows(2).all(|e| e[1] < e[0]), "errors {errors:?}");
}

/// The Lord's Cove study (shortened) with the new keys: it loads and runs with gaseous
/// cavitation and with Stribeck or regularised friction, and the year's mean flow is
/// plausible: friction lowers it, gaseous cavitation (no lost delivery) does not lower it
/// below the vaporous study.
#[test]
fn design_study_takes_the_new_effects() {
    let text = std::fs::read_to_string(common::repo("studies/lords-cove.toml"))
        .unwrap()
        .replace(
            "\"../sea-states/lords-cove.toml\"",
            &format!("{:?}", common::repo("sea-states/lords-cove.toml")),
        )
        .replace("realisations = 8", "realisations = 2")
        .replace("duration_s = 1200.0", "duration_s = 300.0");
    let dir = tempfile::tempdir().unwrap();
    let flow = |effects: &str| {
        let t = text.replace("[effects.cavitation]\nenabled = true\n", effects);
        let path = common::temp_file(&dir, "study.toml", &t);
        let study = wavepump::study::load_study(&path).expect("the study loads");
        let r = wavepump::study::run::run_study(&study, false).expect("the study runs");
        r.year.mean_flow_m3_s
    };
    let vaporous = flow("[effects.cavitation]\nenabled = true\n");
    let gaseous = flow("[effects.cavitation]\nvoid_persistence = 0.0\n");
    let friction = "[effects.coulomb_friction]\nforce_n = 30.0\nstribeck_force_n = 20.0\nstribeck_velocity_m_s = 0.05\n";
    let stribeck = flow(&format!("[effects.cavitation]\n{friction}"));
    let regularised = flow(&format!(
        "[effects.cavitation]\n{friction}regularisation_velocity_m_s = 1e-4\n"
    ));
    eprintln!("mean flow: vaporous {vaporous}, gaseous {gaseous}, Stribeck {stribeck}, regularised {regularised}");
    assert!(vaporous > 1e-4 && vaporous < 1e-3, "{vaporous}");
    assert!(
        gaseous >= vaporous,
        "gaseous {gaseous} vs vaporous {vaporous}"
    );
    assert!(stribeck < vaporous && regularised < vaporous);
    assert!(stribeck > 0.5 * vaporous && regularised > 0.5 * vaporous);
}
