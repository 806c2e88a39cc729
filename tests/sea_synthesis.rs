//! FFT synthesis: energy reproduction, agreement with the direct sum, determinism.

use realfft::num_complex::Complex;
use realfft::RealFftPlanner;
use wavepump::sea::spectrum::{uniform_grid, Spectrum};
use wavepump::sea::synthesis::{
    fft_length, ramp, realisations, stream_index, Amplitudes, Realisation, Synthesiser,
};

const SEED: u64 = 20_240_611;

fn jonswap() -> Spectrum {
    let grid = uniform_grid(0.02, 1.0, 981).unwrap();
    Spectrum::jonswap(2.0, 8.0, Some(3.3), true, &grid, None)
        .unwrap()
        .spectrum
}

/// One-sided periodogram bin variances 2 |X_k|^2 / n^2 of a periodic record, k = 0..=n/2.
fn periodogram_bin_variance(x: &[f64]) -> Vec<f64> {
    let n = x.len();
    let fft = RealFftPlanner::<f64>::new().plan_fft_forward(n);
    let mut input = x.to_vec();
    let mut out = fft.make_output_vec();
    fft.process(&mut input, &mut out).unwrap();
    out.iter()
        .map(|c| 2.0 * c.norm_sqr() / (n as f64 * n as f64))
        .collect()
}

#[test]
fn random_phase_reproduces_bin_energies_exactly() {
    let s = jonswap();
    let m0 = s.variance_m2();
    for r in 0..5 {
        let real = Realisation::new(
            &s,
            3600.0,
            0.25,
            SEED,
            stream_index(0, r),
            Amplitudes::Deterministic,
        )
        .unwrap();
        let eta = real.elevation_m();
        assert_eq!(eta.len(), 14_400);
        let p = periodogram_bin_variance(&eta);
        let target = real.target_bin_variance_m2();
        let tmax = target.iter().cloned().fold(0.0, f64::max);
        for k in 0..p.len() {
            assert!(
                (p[k] - target[k]).abs() <= 1e-9 * tmax,
                "bin {k}: {} vs {}",
                p[k],
                target[k]
            );
        }
        // record variance equals the target and the spectrum's m0 within 1 %
        let var_t: f64 = eta.iter().map(|x| x * x).sum::<f64>() / eta.len() as f64;
        assert!(((var_t - real.variance_m2()) / var_t).abs() < 1e-9);
        assert!(((var_t - m0) / m0).abs() < 0.01, "{var_t} vs {m0}");
        let hm0 = 4.0 * p.iter().sum::<f64>().sqrt();
        assert!((hm0 / 2.0 - 1.0).abs() < 0.01, "Hm0 {hm0}");
    }
}

#[test]
fn rayleigh_amplitudes_reproduce_m0_on_average() {
    let s = jonswap();
    let m0 = s.variance_m2();
    let n_real = 50;
    let reals = realisations(&s, 10_800.0, 0.5, SEED, 3, n_real, Amplitudes::Rayleigh).unwrap();
    let mut syn = Synthesiser::for_realisation(&reals[0]);
    let mut eta = vec![0.0; reals[0].n_samples()];
    let mut mean_m0 = 0.0;
    let mut spread = Vec::new();
    for r in &reals {
        syn.synthesise_into(r, |_| Complex::new(1.0, 0.0), &mut eta)
            .unwrap();
        let m0_r: f64 = periodogram_bin_variance(&eta).iter().sum();
        spread.push(m0_r);
        mean_m0 += m0_r / n_real as f64;
    }
    assert!(((mean_m0 - m0) / m0).abs() < 0.01, "{mean_m0} vs {m0}");
    let hm0 = 4.0 * mean_m0.sqrt();
    assert!((hm0 / 2.0 - 1.0).abs() < 0.01);
    // single records do scatter (they are random-amplitude)
    let max = spread.iter().cloned().fold(0.0, f64::max);
    let min = spread.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(max - min > 1e-3 * m0);
}

#[test]
fn fft_equals_direct_sum() {
    let s = jonswap();
    // a complex linear transfer function (first-order lag) and plain elevation
    let h = |f: f64| Complex::new(1.0, 0.0) / Complex::new(1.0, f / 0.15) * 3.0e4;
    // 600 s at 0.1 s: 6000 samples, one FFT period; 610 s: 6100 = 2^2 5^2 61 samples, the
    // first 6100 of a 6144-sample FFT (padded to a fast length)
    for (amps, duration_s) in [
        (Amplitudes::Deterministic, 600.0),
        (Amplitudes::Rayleigh, 600.0),
        (Amplitudes::Deterministic, 610.0),
    ] {
        let r = Realisation::new(&s, duration_s, 0.1, SEED, stream_index(1, 2), amps).unwrap();
        assert_eq!(r.fft_len() == r.n_samples(), duration_s == 600.0);
        for (scale, fft, direct) in [
            (
                1.0,
                r.elevation_m(),
                r.synthesise_direct(|_| Complex::new(1.0, 0.0)),
            ),
            (3.0e4, r.synthesise(h), r.synthesise_direct(h)),
        ] {
            assert_eq!(fft.len(), direct.len());
            let peak = direct.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            assert!(peak > 0.1 * scale);
            let err = fft
                .iter()
                .zip(&direct)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            assert!(
                err <= 1e-9 * peak,
                "max |fft - direct| = {err}, peak {peak}"
            );
        }
    }
}

#[test]
fn same_seed_same_record_different_stream_different_record() {
    let s = jonswap();
    let mk = |seed, stream| {
        Realisation::new(&s, 1200.0, 0.2, seed, stream, Amplitudes::Rayleigh)
            .unwrap()
            .elevation_m()
    };
    let a = mk(SEED, stream_index(2, 0));
    let b = mk(SEED, stream_index(2, 0));
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
    let c = mk(SEED, stream_index(2, 1));
    let d = mk(SEED, stream_index(3, 0));
    let e = mk(SEED + 1, stream_index(2, 0));
    for other in [&c, &d, &e] {
        let diff = a.iter().zip(other).filter(|(x, y)| x != y).count();
        assert!(diff > a.len() / 2);
    }
}

#[test]
fn identical_in_rayon_pools_of_one_and_two_threads() {
    use rayon::prelude::*;
    let s = jonswap();
    let run = |threads: usize| -> Vec<Vec<f64>> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let reals = realisations(&s, 1200.0, 0.2, SEED, 7, 8, Amplitudes::Rayleigh).unwrap();
            reals
                .par_iter()
                .map(|r| r.synthesise(|f| Complex::new(0.0, 2.0 * std::f64::consts::PI * f)))
                .collect()
        })
    };
    let one = run(1);
    let two = run(2);
    assert_eq!(one.len(), 8);
    for (a, b) in one.iter().zip(&two) {
        assert!(a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()));
    }
    // and identical to a sequential build
    let seq = Realisation::new(
        &s,
        1200.0,
        0.2,
        SEED,
        stream_index(7, 5),
        Amplitudes::Rayleigh,
    )
    .unwrap()
    .synthesise(|f| Complex::new(0.0, 2.0 * std::f64::consts::PI * f));
    assert!(seq
        .iter()
        .zip(&one[5])
        .all(|(x, y)| x.to_bits() == y.to_bits()));
}

#[test]
fn unresolved_time_step_is_an_error() {
    let grid = uniform_grid(0.02, 5.0, 2000).unwrap();
    let s = Spectrum::jonswap(2.0, 8.0, None, false, &grid, None)
        .unwrap()
        .spectrum;
    let e = Realisation::new(&s, 600.0, 1.0, SEED, 0, Amplitudes::Deterministic)
        .unwrap_err()
        .to_string();
    assert!(e.contains("dt_s") && e.contains("Nyquist"), "{e}");
    assert!(Realisation::new(&s, 600.0, 0.05, SEED, 0, Amplitudes::Deterministic).is_ok());
    assert!(Realisation::new(&s, -1.0, 0.05, SEED, 0, Amplitudes::Deterministic).is_err());
    assert!(Realisation::new(&s, 600.0, 0.0, SEED, 0, Amplitudes::Deterministic).is_err());
}

#[test]
fn record_is_periodic_and_grid_is_one_over_duration() {
    let s = jonswap();
    let r = Realisation::new(&s, 1000.0, 0.25, SEED, 0, Amplitudes::Deterministic).unwrap();
    assert_eq!(r.n_samples(), 4000);
    assert!((r.df_hz() - 1e-3).abs() < 1e-15);
    assert!((r.duration_s() - 1000.0).abs() < 1e-9);
    // the direct sum evaluated one period later repeats sample 0
    let a = r.amplitudes_m();
    let t = r.duration_s();
    let x_t: f64 = a
        .iter()
        .enumerate()
        .map(|(k, a)| {
            (a * Complex::from_polar(1.0, 2.0 * std::f64::consts::PI * r.freq_hz(k) * t)).re
        })
        .sum();
    let eta = r.elevation_m();
    assert!((x_t - eta[0]).abs() < 1e-9);
    // odd sample count rounds up to even
    let r = Realisation::new(&s, 100.1, 0.1, SEED, 0, Amplitudes::Deterministic).unwrap();
    assert_eq!(r.n_samples(), 1002);
}

#[test]
fn ramp_tapers_start_only() {
    let s = jonswap();
    let r = Realisation::new(&s, 600.0, 0.1, SEED, 0, Amplitudes::Deterministic).unwrap();
    let eta = r.elevation_m();
    let mut x = eta.clone();
    ramp(&mut x, 20.0, 0.1);
    assert_eq!(x[0], 0.0);
    assert!((x[100] - 0.5 * eta[100]).abs() < 1e-12);
    assert_eq!(&x[200..], &eta[200..]);
}

/// The prime factors of `n` are 2, 3 and 5 only.
fn five_smooth(mut n: usize) -> bool {
    for p in [2, 3, 5] {
        while n.is_multiple_of(p) {
            n /= p;
        }
    }
    n == 1
}

#[test]
fn fft_length_is_the_least_even_five_smooth_length_not_below_n() {
    // exhaustive against the definition over a range, plus the hour at 0.05 s
    for n in (4..5000).step_by(2) {
        let m = fft_length(n);
        assert!(
            m >= n && m.is_multiple_of(2) && five_smooth(m / 2),
            "{n} -> {m}"
        );
        assert!(
            (n..m).step_by(2).all(|l| !five_smooth(l / 2)),
            "{n} -> {m} is not the least"
        );
    }
    assert_eq!(fft_length(73_200), 73_728); // 2^4 3 5^2 61 -> 2^13 3^2
    assert_eq!(fft_length(6_000), 6_000);
}

#[test]
fn a_padded_record_keeps_its_length_and_the_spectrum_variance() {
    // 3660 s at 0.25 s: 14,640 = 2^4 3 5 61 samples, synthesised on a longer fast FFT; the
    // record keeps its n samples and the process the spectrum's variance (random phase:
    // sum of the bin variances on the finer grid df = 1/(N dt)).
    let s = jonswap();
    let m0 = s.variance_m2();
    let r = Realisation::new(&s, 3660.0, 0.25, SEED, 0, Amplitudes::Deterministic).unwrap();
    assert_eq!(r.n_samples(), 14_640);
    assert_eq!(r.fft_len(), fft_length(14_640));
    assert!(r.fft_len() > r.n_samples());
    assert!((r.df_hz() * r.period_s() - 1.0).abs() < 1e-12);
    assert!((r.duration_s() - 3660.0).abs() < 1e-9);
    assert!(((r.variance_m2() - m0) / m0).abs() < 0.01);
    let eta = r.elevation_m();
    assert_eq!(eta.len(), 14_640);
    // a record of about 1,400 peak periods: its sample variance within a few per cent of m0
    let var_t: f64 = eta.iter().map(|x| x * x).sum::<f64>() / eta.len() as f64;
    assert!(((var_t - m0) / m0).abs() < 0.05, "{var_t} vs {m0}");
    // its first samples are those of the same process' whole period
    let mut syn = Synthesiser::new(r.n_samples()).unwrap();
    assert_eq!(syn.synthesise(&r, |_| Complex::new(1.0, 0.0)).unwrap(), eta);
}
