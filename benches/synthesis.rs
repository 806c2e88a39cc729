//! FFT synthesis versus the direct sum of sines.
//!
//! `cargo bench --bench synthesis -- --warm-up-time 1 --measurement-time 3`
//!
//! * `fft/3h`: 3-hour record at dt = 0.02 s (540 000 samples, ~5 200 non-zero bins).
//! * `fft/20min` and `direct/20min`: 20-minute record at dt = 0.02 s (60 000 samples,
//!   ~580 bins); the direct sum of a 3-hour record would take minutes per iteration.

// No function over 100 lines (clippy's count: code lines, comments and blanks aside); CI
// runs clippy with -D warnings.
#![warn(clippy::too_many_lines)]

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use realfft::num_complex::Complex;
use wavepump::sea::spectrum::{uniform_grid, Spectrum};
use wavepump::sea::synthesis::{Amplitudes, Realisation, Synthesiser};

fn bench(c: &mut Criterion) {
    let grid = uniform_grid(0.02, 0.5, 481).unwrap();
    let s = Spectrum::jonswap(2.0, 8.0, Some(3.3), true, &grid, None)
        .unwrap()
        .spectrum;
    let one = |_: f64| Complex::new(1.0, 0.0);
    let mut g = c.benchmark_group("synthesis");
    g.sample_size(10);
    for (label, duration_s) in [("3h", 10_800.0), ("20min", 1_200.0)] {
        let r = Realisation::new(&s, duration_s, 0.02, 1, 0, Amplitudes::Deterministic).unwrap();
        let bins = r
            .amplitudes_m()
            .iter()
            .filter(|a| a.norm_sqr() > 0.0)
            .count();
        eprintln!("{label}: {} samples, {bins} non-zero bins", r.n_samples());
        g.throughput(Throughput::Elements(r.n_samples() as u64));
        let mut syn = Synthesiser::for_realisation(&r);
        let mut out = vec![0.0; r.n_samples()];
        g.bench_function(format!("fft/{label}"), |b| {
            b.iter(|| syn.synthesise_into(&r, one, &mut out).unwrap())
        });
        if label == "20min" {
            g.bench_function(format!("direct/{label}"), |b| {
                b.iter(|| r.synthesise_direct(one))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
