//! Study benchmarks: one 3-hour sea state (synthesis + coupled float-pump integration at the
//! study dt) on one core; realisations per second; speed-up from 1 to 2 threads.
//!
//! cargo bench --bench study -- --warm-up-time 1 --measurement-time 3

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::path::Path;
use wavepump::sea::{ramp, stream_index, Amplitudes, Realisation};
use wavepump::study::{
    self, build_excitation, evaluate_design, run_realisation, ExcitationSettings,
};

fn lords_cove() -> study::Study {
    study::load_study(&Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/lords-cove.toml"))
        .expect("studies/lords-cove.toml loads")
}

fn pool(n: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .unwrap()
}

fn benches(c: &mut Criterion) {
    let s = lords_cove();
    let dt = s.settings.dt_s;
    let terms = s.drive.terms();
    // The most frequent sea state of the scatter.
    let st = s
        .sea_states
        .sea_states
        .iter()
        .max_by(|a, b| a.hours_per_year.total_cmp(&b.hours_per_year))
        .unwrap();
    let spec = st
        .spectrum(&wavepump::sea::sea_state::default_grid_hz())
        .unwrap()
        .spectrum;
    let one = pool(1);

    let mut g = c.benchmark_group("study");
    g.sample_size(10);
    g.bench_function(
        format!("three_hour_sea_state_one_core ({}, dt {dt} s)", st.name),
        |b| {
            b.iter(|| {
                one.install(|| {
                    let r = Realisation::new(
                        &spec,
                        10800.0,
                        dt,
                        1,
                        stream_index(0, 0),
                        Amplitudes::Deterministic,
                    )
                    .unwrap();
                    let mut f = r.synthesise(|fr| s.drive.transfer(fr));
                    ramp(&mut f, s.settings.ramp_s, dt);
                    run_realisation(&s.pump, &terms, &f, dt, (s.settings.ramp_s / dt) as usize)
                })
            })
        },
    );
    g.bench_function("three_hour_synthesis_only_one_core", |b| {
        b.iter(|| {
            let r = Realisation::new(
                &spec,
                10800.0,
                dt,
                1,
                stream_index(0, 0),
                Amplitudes::Deterministic,
            )
            .unwrap();
            r.synthesise(|fr| s.drive.transfer(fr))
        })
    });
    let r3 = Realisation::new(
        &spec,
        10800.0,
        dt,
        1,
        stream_index(0, 0),
        Amplitudes::Deterministic,
    )
    .unwrap();
    let mut f3 = r3.synthesise(|fr| s.drive.transfer(fr));
    ramp(&mut f3, s.settings.ramp_s, dt);
    g.bench_function("three_hour_integration_only_one_core", |b| {
        b.iter(|| run_realisation(&s.pump, &terms, &f3, dt, (s.settings.ramp_s / dt) as usize))
    });
    g.throughput(Throughput::Elements(1));
    g.bench_function(
        format!("realisation_{}s_one_core", s.settings.duration_s),
        |b| {
            b.iter(|| {
                let r = Realisation::new(
                    &spec,
                    s.settings.duration_s,
                    dt,
                    1,
                    stream_index(0, 1),
                    Amplitudes::Deterministic,
                )
                .unwrap();
                let mut f = r.synthesise(|fr| s.drive.transfer(fr));
                ramp(&mut f, s.settings.ramp_s, dt);
                run_realisation(&s.pump, &terms, &f, dt, (s.settings.ramp_s / dt) as usize)
            })
        },
    );
    // Speed-up: evaluate the design over 8 states x 2 realisations (excitation prebuilt).
    let mut sub = s.sea_states.clone();
    sub.sea_states.truncate(8);
    let set = build_excitation(
        &sub,
        &|fr| s.drive.transfer(fr),
        &ExcitationSettings {
            realisations: 2,
            duration_s: s.settings.duration_s,
            dt_s: dt,
            seed: 1,
            ramp_s: s.settings.ramp_s,
            random_amplitude: false,
        },
    )
    .unwrap();
    g.throughput(Throughput::Elements(set.n_items() as u64));
    for n in [1, 2] {
        let p = pool(n);
        g.bench_function(
            format!("evaluate_design_16_realisations_{n}_threads"),
            |b| b.iter(|| p.install(|| evaluate_design(&s.pump, &terms, &set))),
        );
    }
    g.finish();
}

criterion_group!(study_benches, benches);
criterion_main!(study_benches);
