//! Throughput of the pump core: ns per step of the force-driven solver (A.13) at 20 ms, with
//! the velocity-dependent frictions and the cavitation limits, and the cost of a
//! prescribed-motion evaluation (A.17) per sample.

// No function over 80 lines (clippy.toml's threshold; clippy counts code lines, comments and
// blanks aside); CI runs clippy with -D warnings.
#![warn(clippy::too_many_lines)]

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use wavepump::drive::bem::BemData;
use wavepump::drive::{BemDrive, Radiation};
use wavepump::pump::prescribed::{evaluate, sinusoid, Kinematics};
use wavepump::pump::{
    Cavitation, ClearanceSeal, CoulombFriction, Effects, FluidParams, Heads, Pump, PumpParams,
    RingSeal, RodSeal, Seal,
};
use wavepump::solve::memory::MemoryStates;
use wavepump::solve::{DriveTerms, Stepper};

fn nrc(outlet_head_m: f64) -> Pump {
    Pump::new(
        PumpParams::nrc_prototype(),
        FluidParams::fresh_water(17.0),
        Heads {
            inlet_head_m: 0.0,
            outlet_head_m,
        },
        Effects::default(),
    )
}

/// A wave-like rod force sampled at `dt` (two components, through the head band each cycle).
fn force(dt: f64, n: usize) -> Vec<f64> {
    (0..=n)
        .map(|i| {
            let t = i as f64 * dt;
            18.0 + 520.0 * (std::f64::consts::TAU * t / 5.0).sin()
                + 90.0 * (std::f64::consts::TAU * t / 11.0).sin()
        })
        .collect()
}

fn bench_force_driven(c: &mut Criterion) {
    let pump = nrc(4.04);
    let mut group = c.benchmark_group("force_driven_step");
    for &dt in &[0.02, 0.001] {
        let n = 100_000;
        let f = force(dt, n);
        group.throughput(Throughput::Elements(n as u64));
        group.bench_with_input(BenchmarkId::new("nrc_dt", dt), &f, |b, f| {
            b.iter(|| {
                let mut st = Stepper::new(&pump, DriveTerms::default(), dt, 0.0, 0.0);
                let mut vol = 0.0;
                for w in f.windows(2) {
                    vol += st.step(w[0], w[1]).delivered_m3;
                }
                black_box(vol)
            })
        });
    }
    // Float-coupled (mass, stiffness, damping added), as in the sea-state studies.
    let drive = DriveTerms {
        extra_mass_kg: 300.0,
        extra_damping_n_s_m: 200.0,
        stiffness_n_m: 3000.0,
    };
    let n = 100_000;
    let f: Vec<f64> = (0..=n)
        .map(|i| 900.0 * (std::f64::consts::TAU * i as f64 * 0.02 / 7.0).sin())
        .collect();
    group.throughput(Throughput::Elements(n as u64));
    group.bench_function("float_dt_0.02", |b| {
        b.iter(|| {
            let mut st = Stepper::new(&pump, drive, 0.02, 0.0, 0.0);
            let mut vol = 0.0;
            for w in f.windows(2) {
                vol += st.step(w[0], w[1]).delivered_m3;
            }
            black_box(vol)
        })
    });
    // The same float with radiation-memory states (Cummins) from the committed BEM fixtures:
    // the cost of the memory states per step (order 5 for the Lord's Cove float, 7 for the
    // large one).
    for stem in ["lords-cove-float", "large-float"] {
        let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join(format!("studies/data/bem/{stem}.nc"));
        let data = BemData::read(&file, "Heave", 1025.0, 9.81).expect("fixture");
        let bem = BemDrive::new(data, 300.0, Radiation::Memory).expect("fit");
        let model = bem.fit.as_ref().expect("memory").state_space.clone();
        let name = format!("float_memory_order_{}_dt_0.02", model.order());
        group.bench_function(&name, |b| {
            b.iter(|| {
                let mut st = Stepper::new(&pump, drive, 0.02, 0.0, 0.0);
                let mut mem = MemoryStates::new(&model, 0.02);
                let mut vol = 0.0;
                for w in f.windows(2) {
                    vol += mem.step(&mut st, w[0], w[1]).delivered_m3;
                }
                black_box(vol)
            })
        });
    }
    group.finish();
}

/// The NRC pump at 4.04 m with one of the velocity-dependent frictions or cavitation limits.
fn nrc_with(effects: Effects) -> Pump {
    let pump = nrc(4.04);
    Pump::new(pump.params, pump.fluid, pump.heads, effects)
}

/// The cases of [`bench_effects`]: (name, step [s], effects).
fn effect_cases() -> [(&'static str, f64, Effects); 6] {
    let stribeck = CoulombFriction {
        force_n: 30.0,
        stribeck_force_n: 20.0,
        stribeck_velocity_m_s: 0.05,
        regularisation_velocity_m_s: 0.0,
    };
    let regularised = CoulombFriction {
        regularisation_velocity_m_s: 1e-4,
        ..stribeck
    };
    let cavitation = |p: f64| Cavitation {
        release_pressure_pa: 90_000.0,
        void_persistence: p,
    };
    [
        (
            "coulomb_dt_0.02",
            0.02,
            Effects {
                coulomb_friction: Some(CoulombFriction::coulomb(30.0)),
                ..Effects::default()
            },
        ),
        (
            "stribeck_dt_0.02",
            0.02,
            Effects {
                coulomb_friction: Some(stribeck),
                ..Effects::default()
            },
        ),
        (
            "regularised_1e-4_dt_0.05",
            0.05,
            Effects {
                coulomb_friction: Some(regularised),
                ..Effects::default()
            },
        ),
        (
            "vaporous_dt_0.02",
            0.02,
            Effects {
                cavitation: Some(cavitation(1.0)),
                ..Effects::default()
            },
        ),
        (
            "gaseous_dt_0.02",
            0.02,
            Effects {
                cavitation: Some(cavitation(0.0)),
                ..Effects::default()
            },
        ),
        (
            "half_persistent_dt_0.02",
            0.02,
            Effects {
                cavitation: Some(cavitation(0.5)),
                ..Effects::default()
            },
        ),
    ]
}

/// ns per step with the new effects: Stribeck friction (ideal sign, breakaway stick band),
/// regularised Stribeck friction at v_r = 0.1 mm/s at the study step of 50 ms, and gaseous and
/// half-persistent cavitation (release 90 kPa, so the upstrokes clamp).
fn bench_effects(c: &mut Criterion) {
    let mut group = c.benchmark_group("force_driven_effects");
    let n = 100_000;
    for (name, dt, effects) in effect_cases() {
        let pump = nrc_with(effects);
        let f = force(dt, n);
        group.throughput(Throughput::Elements(n as u64));
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut st = Stepper::new(&pump, DriveTerms::default(), dt, 0.0, 0.0);
                let mut vol = 0.0;
                for w in f.windows(2) {
                    vol += st.step(w[0], w[1]).delivered_m3;
                }
                black_box(vol)
            })
        });
    }
    group.finish();
}

fn bench_prescribed(c: &mut Criterion) {
    let pump = nrc(9.13);
    let n = 10_000;
    let motion: Vec<Kinematics> = (0..n)
        .map(|i| sinusoid(0.24, 5.0, 0.0, i as f64 * 25.0 / n as f64))
        .collect();
    let mut group = c.benchmark_group("prescribed_motion");
    group.throughput(Throughput::Elements(n as u64));
    group.bench_function("nrc_h3_t5_samples", |b| {
        b.iter(|| black_box(evaluate(&pump, black_box(&motion))))
    });
    group.finish();
}

/// The seal models (issue 20, docs/seals.md) per force-driven step at 20 ms and 1 ms: `fixed`
/// (c_visc 1600 N s/m), `rings` at the same damping per metre of circumference, and
/// `clearance` (h 0.1 mm, L 50 mm: Couette damping plus the leaking chamber law, the leak
/// integrated along each step) with the rod seal's share of the damping.
fn bench_seals(c: &mut Criterion) {
    let per_m = 1600.0 / (std::f64::consts::PI * (0.0635 + 0.030));
    let rod = RodSeal {
        rod_damping_n_s_m2: per_m,
        rod_friction_n_m: 0.0,
    };
    let seals = [
        ("fixed", Seal::Fixed, 1600.0),
        (
            "rings",
            Seal::Rings(RingSeal {
                piston_damping_n_s_m2: per_m,
                piston_friction_n_m: 0.0,
                rod,
            }),
            0.0,
        ),
        (
            "clearance",
            Seal::Clearance(ClearanceSeal {
                clearance_m: 1e-4,
                length_m: 0.05,
                eccentricity: 0.0,
                viscosity_pa_s: 1.08e-3,
                rod,
            }),
            0.0,
        ),
    ];
    let mut group = c.benchmark_group("seal");
    let n = 100_000;
    for (name, seal, c_visc) in seals {
        let params = PumpParams {
            seal,
            viscous_damping_n_s_m: c_visc,
            ..PumpParams::nrc_prototype()
        };
        let heads = Heads {
            inlet_head_m: 0.0,
            outlet_head_m: 4.04,
        };
        let pump = Pump::new(
            params,
            FluidParams::fresh_water(17.0),
            heads,
            Effects::default(),
        );
        for &dt in &[0.02, 0.001] {
            let f = force(dt, n);
            group.throughput(Throughput::Elements(n as u64));
            group.bench_with_input(BenchmarkId::new(name, dt), &f, |b, f| {
                b.iter(|| {
                    let mut st = Stepper::new(&pump, DriveTerms::default(), dt, 0.0, 0.0);
                    let mut vol = 0.0;
                    for w in f.windows(2) {
                        vol += st.step(w[0], w[1]).delivered_m3;
                    }
                    black_box(vol)
                })
            });
        }
    }
    group.finish();
}

criterion_group!(
    benches,
    bench_force_driven,
    bench_effects,
    bench_prescribed,
    bench_seals
);
criterion_main!(benches);
