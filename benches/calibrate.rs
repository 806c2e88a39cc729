//! Calibration of the report's 20-run flow-test matrix (`synth-campaign --matrix report20`:
//! Table 3's full-stroke runs at 0.64 and 4.04 m, 5 cycles at 100 Hz, about 900 s of data, all
//! channels, realistic sensor noise), generated inside the bench.
//!
//! `cargo bench --bench calibrate -- --warm-up-time 1 --measurement-time 5`
//!
//! * `calibrate/inertia+friction`: fluid inertia and Coulomb friction hidden.
//! * `calibrate/inertia+cavitation`: fluid inertia and vaporous cavitation at 65 kPa hidden
//!   (the cavitation candidate's inner search dominates).
//! * `calibrate/inertia+gaseous`: fluid inertia and gaseous cavitation at 65 kPa hidden.
//! * `calibrate/large-run-1e6-rows`: issue 8's large input: one run of 10^6 rows (50 cycles of
//!   20 s at 1 kHz, 130 MB of CSV), fluid inertia and Coulomb friction hidden, read from its
//!   CSV and calibrated (fitted on block means of 10 rows, docs/calibration.md).

// No function over 100 lines (clippy's count: code lines, comments and blanks aside); CI
// runs clippy with -D warnings.
#![warn(clippy::too_many_lines)]

use criterion::{criterion_group, criterion_main, Criterion};
use wavepump::calibrate::{calibrate, calibrate_file, load_campaign, RunMatrix, RunPlan};
use wavepump::calibrate::{write_campaign, SynthOptions};

fn campaign(effects: &[&str]) -> (tempfile::TempDir, wavepump::calibrate::Campaign) {
    let dir = tempfile::tempdir().expect("temporary directory");
    let mut opts = SynthOptions {
        runs: RunMatrix::Report20.runs(),
        ..SynthOptions::default()
    };
    for e in effects {
        opts.hidden.add(e).expect("effect");
    }
    let path = write_campaign(dir.path(), &opts).expect("campaign");
    let c = load_campaign(&path, false).expect("load");
    (dir, c)
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("calibrate");
    g.sample_size(10);
    for (label, effects) in [
        (
            "inertia+friction",
            &["fluid_inertia", "coulomb_friction:force_n=30"][..],
        ),
        (
            "inertia+cavitation",
            &["fluid_inertia", "cavitation:release_pressure_pa=65000"][..],
        ),
        (
            "inertia+gaseous",
            &[
                "fluid_inertia",
                "cavitation:release_pressure_pa=65000,void_persistence=0",
            ][..],
        ),
    ] {
        let (_dir, camp) = campaign(effects);
        g.bench_function(label, |b| {
            b.iter(|| calibrate(camp.clone()).expect("calibration"))
        });
    }
    g.finish();
}

fn bench_large_run(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("temporary directory");
    let mut opts = SynthOptions {
        runs: vec![RunPlan {
            outlet_head_m: 0.64,
            period_s: 20.0,
        }],
        cycles: 50.0,
        sample_rate_hz: 1000.0,
        ..SynthOptions::default()
    };
    for e in ["fluid_inertia", "coulomb_friction:force_n=30"] {
        opts.hidden.add(e).expect("effect");
    }
    let path = write_campaign(dir.path(), &opts).expect("campaign");
    let mut g = c.benchmark_group("calibrate");
    g.sample_size(10);
    g.bench_function("large-run-1e6-rows", |b| {
        b.iter(|| calibrate_file(&path, false).expect("calibration"))
    });
    g.finish();
}

criterion_group!(benches, bench, bench_large_run);
criterion_main!(benches);
