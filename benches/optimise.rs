//! Designs evaluated per second: the closed-form sinusoid model and the Monte Carlo model of
//! `studies/optimise-lords-cove.toml` (excitation built once, outside the timing).
//! Run: cargo bench --bench optimise

// No function over 100 lines (clippy's count: code lines, comments and blanks aside); CI
// runs clippy with -D warnings.
#![warn(clippy::too_many_lines)]

#[path = "../tests/common/mod.rs"]
mod common;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::time::Duration;
use wavepump::optimise::montecarlo::MonteCarloModel;
use wavepump::optimise::{DesignProblem, PumpDesignProblem};
use wavepump::pump::PumpParams;

fn bench(c: &mut Criterion) {
    let (study, spec) = common::lords_cove_design();
    let mc = PumpDesignProblem::new(spec.clone(), MonteCarloModel::new(&study, 0, 1).unwrap());
    let an = PumpDesignProblem::new(
        spec,
        common::sinusoid_model(PumpParams::nrc_prototype(), 9.13, 0.24, 5.0),
    );
    let x = mc.start();
    let mut g = c.benchmark_group("optimise_designs");
    g.throughput(Throughput::Elements(1));
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    g.bench_function("monte_carlo_design", |b| b.iter(|| mc.evaluate(&x)));
    g.bench_function("sinusoid_design", |b| b.iter(|| an.evaluate(&x)));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
