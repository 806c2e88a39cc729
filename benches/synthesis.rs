//! FFT synthesis versus the direct sum of sines.
//!
//! `cargo bench --bench synthesis -- --warm-up-time 1 --measurement-time 3`
//!
//! * `fft/3h`: 3-hour record at dt = 0.02 s (540 000 samples, ~5 200 non-zero bins).
//! * `fft/20min` and `direct/20min`: 20-minute record at dt = 0.02 s (60 000 samples,
//!   ~580 bins); the direct sum of a 3-hour record would take minutes per iteration.
//! * `hour/draw_and_synthesise`: the record study's hour, 3660 s at dt 0.05 s (73,200
//!   samples), drawn ([`Realisation::new`]) and synthesised, as a record study does it; beside
//!   it `hour/inverse_real_fft_N` for one bare realfft inverse of N samples: 73,728 (the fast
//!   length the hour is synthesised on) and 73,200 (its own length, prime factor 61).

// No function over 100 lines (clippy's count: code lines, comments and blanks aside); CI
// runs clippy with -D warnings.
#![warn(clippy::too_many_lines)]

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use realfft::num_complex::Complex;
use wavepump::sea::spectrum::{uniform_grid, Spectrum};
use wavepump::sea::synthesis::{Amplitudes, Realisation, Synthesiser};

/// One hour of record (3660 s at 0.05 s): a draw and its synthesis against one inverse FFT.
fn bench_hour(c: &mut Criterion) {
    let grid = wavepump::sea::sea_state::default_grid_hz();
    let s = Spectrum::jonswap(1.5, 7.0, Some(3.3), true, &grid, None)
        .unwrap()
        .spectrum;
    let mut g = c.benchmark_group("hour");
    g.sample_size(20);
    let h = |f: f64| Complex::new(1.0, 0.0) / Complex::new(1.0, f / 0.15);
    g.bench_function("draw_and_synthesise", |b| {
        b.iter(|| {
            Realisation::new(&s, 3660.0, 0.05, 1, 7, Amplitudes::Deterministic)
                .unwrap()
                .synthesise(h)
        })
    });
    for n in [73_728, 73_200] {
        let plan = realfft::RealFftPlanner::<f64>::new().plan_fft_inverse(n);
        let mut input = plan.make_input_vec();
        for (k, x) in input.iter_mut().enumerate().take(n / 2).skip(1) {
            *x = Complex::from_polar(1.0, k as f64);
        }
        let mut scratch = plan.make_scratch_vec();
        let mut out = plan.make_output_vec();
        g.bench_function(format!("inverse_real_fft_{n}"), |b| {
            b.iter(|| {
                let mut x = input.clone();
                plan.process_with_scratch(&mut x, &mut out, &mut scratch)
                    .unwrap()
            })
        });
    }
    g.finish();
}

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

criterion_group!(benches, bench, bench_hour);
criterion_main!(benches);
