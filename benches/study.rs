//! Study benchmarks: one 3-hour sea state (synthesis + coupled float-pump integration at the
//! study dt) on one core; realisations per second; speed-up from 1 to 2 threads. The
//! integration-only bench reports its throughput in steps: 1 / throughput is the time of one
//! float-coupled step as a study takes it.
//!
//! cargo bench --bench study -- --warm-up-time 1 --measurement-time 3

// No function over 100 lines (clippy's count: code lines, comments and blanks aside); CI
// runs clippy with -D warnings.
#![warn(clippy::too_many_lines)]

#[path = "../tests/common/mod.rs"]
mod common;

use criterion::measurement::WallTime;
use criterion::{criterion_group, criterion_main, BenchmarkGroup, Criterion, Throughput};
use wavepump::drive::Body;
use wavepump::sea::{ramp, stream_index, Amplitudes, Realisation, Spectrum};
use wavepump::solve::DriveTerms;
use wavepump::study::{
    self, build_excitation, evaluate_design, run_realisation, ExcitationSettings, RealisationStats,
};

fn lords_cove() -> study::Study {
    study::load_study(&common::repo("studies/lords-cove.toml"))
        .expect("studies/lords-cove.toml loads")
}

/// The deterministic-amplitude realisation of `spec` over `duration_s` (stream `item`).
fn realisation(s: &study::Study, spec: &Spectrum, duration_s: f64, item: u32) -> Realisation {
    Realisation::new(
        spec,
        duration_s,
        s.settings.dt_s,
        1,
        stream_index(0, item),
        Amplitudes::Deterministic,
    )
    .unwrap()
}

/// The ramped excitation force of a realisation.
fn forcing(s: &study::Study, r: &Realisation) -> Vec<f64> {
    let mut f = r.synthesise(|fr| s.drive.transfer(fr));
    ramp(&mut f, s.settings.ramp_s, s.settings.dt_s);
    f
}

/// The float-pump integration of a forcing, as the study runs it.
fn integrate(s: &study::Study, terms: &DriveTerms, f: &[f64]) -> RealisationStats {
    let dt = s.settings.dt_s;
    run_realisation(
        &s.pump,
        &Body::rigid(*terms),
        f,
        dt,
        (s.settings.ramp_s / dt) as usize,
    )
    .passed()
    .expect("the bench study's runs pass their physical checks")
}

/// One 3-hour sea state, whole and in its two stages, and one study realisation.
fn sea_state(g: &mut BenchmarkGroup<WallTime>, s: &study::Study) {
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
    let one = common::pool(1);
    let terms = s.drive.terms();
    let name = format!(
        "three_hour_sea_state_one_core ({}, dt {} s)",
        st.name, s.settings.dt_s
    );
    g.bench_function(name, |b| {
        b.iter(|| {
            one.install(|| integrate(s, &terms, &forcing(s, &realisation(s, &spec, 10800.0, 0))))
        })
    });
    g.bench_function("three_hour_synthesis_only_one_core", |b| {
        b.iter(|| realisation(s, &spec, 10800.0, 0).synthesise(|fr| s.drive.transfer(fr)))
    });
    let f3 = forcing(s, &realisation(s, &spec, 10800.0, 0));
    // Steps per iteration: the throughput is float-coupled steps per second as the study
    // takes them (energy ledger and the realisation's tally included).
    g.throughput(Throughput::Elements((f3.len() - 1) as u64));
    g.bench_function("three_hour_integration_only_one_core", |b| {
        b.iter(|| integrate(s, &terms, &f3))
    });
    g.throughput(Throughput::Elements(1));
    g.bench_function(
        format!("realisation_{}s_one_core", s.settings.duration_s),
        |b| {
            b.iter(|| {
                integrate(
                    s,
                    &terms,
                    &forcing(s, &realisation(s, &spec, s.settings.duration_s, 1)),
                )
            })
        },
    );
}

/// Speed-up: evaluate the design over 8 states x 2 realisations (excitation prebuilt).
fn speed_up(g: &mut BenchmarkGroup<WallTime>, s: &study::Study) {
    let mut sub = s.sea_states.clone();
    sub.sea_states.truncate(8);
    let set = build_excitation(
        &sub,
        &|fr| s.drive.transfer(fr),
        &ExcitationSettings {
            realisations: 2,
            duration_s: s.settings.duration_s,
            dt_s: s.settings.dt_s,
            seed: 1,
            ramp_s: s.settings.ramp_s,
            random_amplitude: false,
        },
    )
    .unwrap();
    let bodies = vec![Body::rigid(s.drive.terms()); set.states.len()];
    g.throughput(Throughput::Elements(set.n_items() as u64));
    for n in [1, 2] {
        let p = common::pool(n);
        g.bench_function(
            format!("evaluate_design_16_realisations_{n}_threads"),
            |b| b.iter(|| p.install(|| evaluate_design(&s.pump, &bodies, &set, None))),
        );
    }
}

fn benches(c: &mut Criterion) {
    let s = lords_cove();
    let mut g = c.benchmark_group("study");
    g.sample_size(10);
    sea_state(&mut g, &s);
    speed_up(&mut g, &s);
    g.finish();
}

criterion_group!(study_benches, benches);
criterion_main!(study_benches);
