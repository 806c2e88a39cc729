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
//! * `calibrate/lab20x10/...`: issue 23's lab-style campaigns (`--matrix report20 --cycles 10
//!   --third-harmonic 0.02 --creep-m-s 1e-5 --hose-follows-column`, about 1,800 s of data):
//!   `regularised` (fluid inertia 3 + 5 m, regularised friction 35 N at 2 mm/s, seed 2) and
//!   `long-hose-gaseous` (fluid inertia 8 + 3 m, gaseous cavitation at 70 kPa, seed 1);
//!   tests/calibrate.rs's interaction campaigns, the hose sensors on the pump's law (seed 1):
//!   `pair-vaporous-60k` and `refit-vaporous-85k` (fluid inertia 8 + 3 m, vaporous cavitation
//!   at 60 or 85 kPa).
//! * `calibrate/large-run-1e6-rows`: issue 8's large input: one run of 10^6 rows (50 cycles of
//!   20 s at 1 kHz, 130 MB of CSV), fluid inertia and Coulomb friction hidden, read from its
//!   CSV and calibrated (fitted on block means of 10 rows, docs/calibration.md).

// No function over 100 lines (clippy's count: code lines, comments and blanks aside); CI
// runs clippy with -D warnings.
#![warn(clippy::too_many_lines)]

use criterion::{criterion_group, criterion_main, Criterion};
use wavepump::calibrate::{calibrate, calibrate_file, load_campaign, CalibrateOptions};
use wavepump::calibrate::{write_campaign, Actuator, SynthOptions};
use wavepump::calibrate::{RunMatrix, RunPlan};

/// The campaign of `opts` with `effects` hidden, written to a temporary folder and loaded.
fn written(
    mut opts: SynthOptions,
    effects: &[&str],
) -> (tempfile::TempDir, wavepump::calibrate::Campaign) {
    let dir = tempfile::tempdir().expect("temporary directory");
    for e in effects {
        opts.hidden.add(e).expect("effect");
    }
    let path = write_campaign(dir.path(), &opts).expect("campaign");
    let c = load_campaign(&path, false).expect("load");
    (dir, c)
}

fn campaign(effects: &[&str]) -> (tempfile::TempDir, wavepump::calibrate::Campaign) {
    let opts = SynthOptions {
        runs: RunMatrix::Report20.runs(),
        ..SynthOptions::default()
    };
    written(opts, effects)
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
            b.iter(|| calibrate(camp.clone(), &CalibrateOptions::default()).expect("calibration"))
        });
    }
    g.finish();
}

/// Issue 23's lab-style campaign with `effects` hidden (see the module's documentation), the
/// hose sensors following the column.
fn lab_campaign(effects: &[&str], seed: u64) -> (tempfile::TempDir, wavepump::calibrate::Campaign) {
    lab_campaign_with(effects, seed, true)
}

/// [`lab_campaign`], the hose sensors following the column or on the pump's law.
fn lab_campaign_with(
    effects: &[&str],
    seed: u64,
    hose_follows_column: bool,
) -> (tempfile::TempDir, wavepump::calibrate::Campaign) {
    let opts = SynthOptions {
        runs: RunMatrix::Report20.runs(),
        cycles: 10.0,
        seed,
        actuator: Actuator {
            third_harmonic: 0.02,
            third_harmonic_phase_rad: 0.7,
            creep_m_s: 1e-5,
            hose_follows_column,
        },
        ..SynthOptions::default()
    };
    written(opts, effects)
}

fn bench_lab(c: &mut Criterion) {
    let mut g = c.benchmark_group("calibrate/lab20x10");
    g.sample_size(10);
    for (label, effects, seed) in [
        (
            "regularised",
            &[
                "fluid_inertia:inlet_hose_length_m=3,outlet_hose_length_m=5",
                "coulomb_friction:force_n=35,regularisation_velocity_m_s=0.002",
            ][..],
            2,
        ),
        (
            "long-hose-gaseous",
            &[
                "fluid_inertia:inlet_hose_length_m=8,outlet_hose_length_m=3",
                "cavitation:release_pressure_pa=70000,void_persistence=0",
            ][..],
            1,
        ),
    ] {
        let (_dir, camp) = lab_campaign(effects, seed);
        g.bench_function(label, |b| {
            b.iter(|| calibrate(camp.clone(), &CalibrateOptions::default()).expect("calibration"))
        });
    }
    // tests/calibrate.rs's interaction campaigns (hose sensors on the pump's law, seed 1):
    // inertia with vaporous cavitation at 60 kPa (named as a pair) and at 85 kPa (the inertia
    // named after cavitation, the release refitted).
    for (label, release) in [("pair-vaporous-60k", 60000), ("refit-vaporous-85k", 85000)] {
        let cavitation = format!("cavitation:release_pressure_pa={release},void_persistence=1");
        let effects = [
            "fluid_inertia:inlet_hose_length_m=8,outlet_hose_length_m=3",
            cavitation.as_str(),
        ];
        let (_dir, camp) = lab_campaign_with(&effects, 1, false);
        g.bench_function(label, |b| {
            b.iter(|| calibrate(camp.clone(), &CalibrateOptions::default()).expect("calibration"))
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

criterion_group!(benches, bench, bench_lab, bench_large_run);
criterion_main!(benches);
