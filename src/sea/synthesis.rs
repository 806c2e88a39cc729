//! Time-domain synthesis of surface elevation and of any linear response by inverse real
//! FFT.
//!
//! # Method
//!
//! A record of `n` samples at step `dt` has duration `n dt`. It is synthesised on an FFT of
//! `N` samples, `N` the smallest even length `>= n` whose prime factors are 2, 3 and 5
//! ([`fft_length`]: `N = n` when `n` already is such a length; 73,200 samples, 2^4 3 5^2 61,
//! become 73,728 = 2^13 3^2), and the first `n` samples are used. The synthesis grid is
//! `f_k = k df` with `df = 1/(N dt)`: the process is periodic with period `N dt`, stationary,
//! and any `n` consecutive samples of it are a realisation of the spectrum at that frequency
//! resolution. When `N = n` the record is exactly one repeat period (periodic, no leakage in
//! its periodogram). For `k = 1 .. N/2 - 1` (DC and Nyquist are left empty) the complex
//! amplitude is
//!
//! ```text
//! a_k = A_k e^{i phi_k},  phi_k ~ U[0, 2 pi)
//! A_k = sqrt(2 S(f_k) df)                         (random-phase, deterministic amplitude)
//! A_k = sqrt(2 S(f_k) df) sqrt(-ln U_k),  U_k ~ U(0, 1]   (Rayleigh amplitude, E[A_k^2] equal)
//! ```
//!
//! (IEC TS 62600-2 Annex on irregular-wave generation; DNV-RP-C205 sec. 3.3.2 — the
//! random-phase model reproduces each bin's variance S df exactly in every record, the
//! random-amplitude model only on average but is Gaussian for any number of bins; Tucker,
//! Challenor & Carter 1984.) `S(f_k)` is the input spectrum interpolated linearly onto the
//! FFT grid and zero outside its frequency range ([`Spectrum::density_at`]).
//!
//! A linear response with transfer function `H(f)` (H = 1: elevation; a force RAO: the
//! excitation force) is
//!
//! ```text
//! x(t_j) = Re sum_k H(f_k) a_k e^{i 2 pi f_k t_j},  t_j = j dt,  j = 0 .. n-1
//! ```
//!
//! computed with one inverse real FFT of length `N`: realfft's unnormalised inverse gives
//! `x_j = sum_{k=0}^{N-1} X_k e^{+i 2 pi j k / N}` for a Hermitian `X`, so `X_k = H_k a_k / 2`
//! for `0 < k < N/2` and `X_0 = X_{N/2} = 0` (realfft rejects non-zero imaginary parts
//! there).
//!
//! # Random streams
//!
//! Every realisation draws from `ChaCha8Rng::seed_from_u64(study_seed)` with
//! `set_stream(stream)`, where [`stream_index`] combines the sea-state index and the
//! realisation index; realisations are thus independent of evaluation order and thread
//! count. The draws are: all phases `phi_k` (k ascending), then, for Rayleigh amplitudes,
//! all `U_k`; each uniform variate is `(next_u64() >> 11) * 2^-53`.

use std::f64::consts::PI;
use std::sync::{Arc, Mutex};

use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use realfft::num_complex::Complex;
use realfft::{ComplexToReal, RealFftPlanner};

use crate::error::{Error, Result};
use crate::sea::spectrum::Spectrum;

/// Fraction of m0 that may lie above the Nyquist frequency 1/(2 dt) before [`Realisation::new`]
/// rejects the time step.
pub const NYQUIST_TAIL_FRACTION: f64 = 1e-6;

/// Amplitude model of a realisation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Amplitudes {
    /// A_k = sqrt(2 S df): every record carries exactly the bin variances (random phase).
    #[default]
    Deterministic,
    /// A_k Rayleigh-distributed with E[A_k^2] = 2 S df (random amplitude and phase).
    Rayleigh,
}

impl Amplitudes {
    /// The amplitudes of a study's `random_amplitude` key: [`Amplitudes::Rayleigh`] when it
    /// is set, else [`Amplitudes::Deterministic`].
    pub fn random(random_amplitude: bool) -> Amplitudes {
        if random_amplitude {
            Amplitudes::Rayleigh
        } else {
            Amplitudes::Deterministic
        }
    }
}

/// The random-stream index of realisation `realisation` of sea state `sea_state`:
/// `(sea_state << 32) | realisation`, unique for every pair.
pub fn stream_index(sea_state: u32, realisation: u32) -> u64 {
    ((sea_state as u64) << 32) | realisation as u64
}

fn uniform01(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

type Plan = Arc<dyn ComplexToReal<f64>>;

/// Record lengths whose inverse plans the process keeps (a study uses one: its records'; a
/// many-study driver, a server or a fuzzer asks for ever new ones).
pub(crate) const PLAN_CACHE_LENGTHS: usize = 8;

/// Samples the kept plans may cover together (a plan of n samples holds about 16 n bytes of
/// twiddles: 320 MB for one record of the largest size, [`MAX_SERIES_SAMPLES`]). The plan
/// just made is kept whatever its size.
///
/// [`MAX_SERIES_SAMPLES`]: crate::config::limits::MAX_SERIES_SAMPLES
pub(crate) const PLAN_CACHE_SAMPLES: usize = crate::config::limits::MAX_SERIES_SAMPLES as usize;

/// The smallest even length `>= n` with no prime factor above 5 (a 5-smooth number; rustfft
/// has fast butterflies for these and falls back to Rader or Bluestein for a large prime
/// factor such as the 61 of 73,200). `n` itself when it is one. Such lengths are dense
/// (consecutive ones differ by under 2 % above 10^4), so the padding is small.
pub fn fft_length(n: usize) -> usize {
    let smooth = |mut m: usize| {
        for p in [2, 3, 5] {
            while m.is_multiple_of(p) {
                m /= p;
            }
        }
        m == 1
    };
    let mut m = n.max(2).div_ceil(2);
    while !smooth(m) {
        m += 1;
    }
    2 * m
}

/// The process-wide plans, most recently used last. Bounded in count and total size: an
/// unbounded cache grows for ever in a long-running process. Each miss plans with a fresh
/// planner (a kept `RealFftPlanner` would keep every length's sub-plans itself); the plan for
/// a length is the same whichever planner made it.
static PLANS: Mutex<Vec<(usize, Plan)>> = Mutex::new(Vec::new());

/// The inverse plan for records of `n` samples (cached, see [`PLAN_CACHE_LENGTHS`]).
fn plan_for(n: usize) -> Plan {
    let mut cache = PLANS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(i) = cache.iter().position(|(len, _)| *len == n) {
        let hit = cache.remove(i);
        let plan = hit.1.clone();
        cache.push(hit);
        return plan;
    }
    let plan = RealFftPlanner::<f64>::new().plan_fft_inverse(n);
    cache.push((n, plan.clone()));
    while cache.len() > 1
        && (cache.len() > PLAN_CACHE_LENGTHS
            || cache.iter().map(|(len, _)| len).sum::<usize>() > PLAN_CACHE_SAMPLES)
    {
        cache.remove(0);
    }
    plan
}

#[cfg(test)]
/// Number of record lengths whose plans are cached now (at most [`PLAN_CACHE_LENGTHS`]).
pub(crate) fn cached_plan_lengths() -> usize {
    PLANS.lock().unwrap_or_else(|e| e.into_inner()).len()
}

/// One realisation of a sea state on an FFT grid: the complex amplitudes a_k.
#[derive(Clone)]
pub struct Realisation {
    n_samples: usize,
    /// FFT length N >= n_samples ([`fft_length`]).
    fft_len: usize,
    dt_s: f64,
    df_hz: f64,
    /// The bins that may be non-zero, `first_bin .. first_bin + band_m.len()` (within
    /// `1 .. N/2`): those inside the spectrum's frequency range; a_k is zero elsewhere.
    first_bin: usize,
    /// a_k on the band (m).
    band_m: Vec<Complex<f64>>,
    /// S(f_k) df on the band (m^2).
    band_target_m2: Vec<f64>,
    study_seed: u64,
    stream: u64,
    amplitudes: Amplitudes,
    plan: Plan,
}

impl std::fmt::Debug for Realisation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Realisation")
            .field("n_samples", &self.n_samples)
            .field("fft_len", &self.fft_len)
            .field("dt_s", &self.dt_s)
            .field("df_hz", &self.df_hz)
            .field("study_seed", &self.study_seed)
            .field("stream", &self.stream)
            .field("amplitudes", &self.amplitudes)
            .finish_non_exhaustive()
    }
}

/// Samples of a record of `duration_s` at `dt_s`: `round(duration_s / dt_s)` rounded up to
/// even, at least 4 and at most [`crate::config::limits::MAX_SERIES_SAMPLES`].
fn sample_count(duration_s: f64, dt_s: f64) -> Result<usize> {
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(Error::value(
            "dt_s",
            format!("must be finite and positive, got {dt_s}"),
        ));
    }
    if !(duration_s.is_finite() && duration_s > 0.0) {
        return Err(Error::value(
            "duration_s",
            format!("must be finite and positive, got {duration_s}"),
        ));
    }
    let samples = (duration_s / dt_s).round();
    if samples > crate::config::limits::MAX_SERIES_SAMPLES as f64 {
        return Err(Error::value(
            "duration_s",
            format!(
                "record of {duration_s} s at dt {dt_s} s has {samples:e} samples, above the limit of {}",
                crate::config::limits::MAX_SERIES_SAMPLES
            ),
        ));
    }
    let mut n = samples as usize;
    if n % 2 == 1 {
        n += 1;
    }
    if n < 4 {
        return Err(Error::value(
            "duration_s",
            format!("record of {duration_s} s at dt {dt_s} s has fewer than 4 samples"),
        ));
    }
    Ok(n)
}

/// The Nyquist frequency of `dt_s` lies above the highest frequency carrying more than
/// [`NYQUIST_TAIL_FRACTION`] of the spectrum's variance.
fn check_nyquist(spectrum: &Spectrum, dt_s: f64) -> Result<()> {
    // Resolution of the upper frequencies.
    let m0 = spectrum.variance_m2();
    let f_nyq = 0.5 / dt_s;
    if m0 > 0.0 {
        let mut tail = 0.0;
        let mut f_needed = 0.0;
        let f = spectrum.freq_hz();
        let s = spectrum.density_m2_hz();
        let w = spectrum.bin_width_hz();
        for i in (0..f.len()).rev() {
            tail += s[i] * w[i];
            if tail > NYQUIST_TAIL_FRACTION * m0 {
                f_needed = f[i];
                break;
            }
        }
        if f_needed > f_nyq {
            return Err(Error::value(
                "dt_s",
                format!(
                    "Nyquist frequency 1/(2 dt) = {f_nyq} Hz is below {f_needed} Hz, the highest \
                     frequency carrying more than {NYQUIST_TAIL_FRACTION:e} of m0; use dt_s <= {}",
                    0.5 / f_needed
                ),
            ));
        }
    }
    Ok(())
}

/// The bins `k` of `1 .. half` (below Nyquist, DC aside) whose frequency `k df_hz` may lie in
/// the spectrum's range (a bin either side to spare: [`Spectrum::density_on_bins`] is zero
/// outside it); empty, at bin 1, when none does.
fn spectrum_band(spectrum: &Spectrum, df_hz: f64, half: usize) -> std::ops::Range<usize> {
    let f = spectrum.freq_hz();
    let (lo, hi) = (f[0] / df_hz, f[f.len() - 1] / df_hz);
    let first = (lo.floor().max(1.0) as usize).min(half);
    let end = ((hi.ceil() + 2.0).min(half as f64) as usize).max(first);
    first..end
}

/// The draws of one realisation's band of bins from its random stream, whose layout covers
/// every bin of `1 .. half`: phase k is draw k - 1, Rayleigh variate k is draw
/// `half - 1 + k - 1` (each draw one u64, two 32-bit words); the draws of bins outside the
/// band are skipped, not made.
struct BandDraws {
    rng: ChaCha8Rng,
    half: usize,
    first_bin: usize,
}

impl BandDraws {
    fn new(study_seed: u64, stream: u64, half: usize, first_bin: usize) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(study_seed);
        rng.set_stream(stream);
        BandDraws {
            rng,
            half,
            first_bin,
        }
    }

    /// `count` uniform variates from draw `draw` on.
    fn uniforms(&mut self, draw: usize, count: usize) -> Vec<f64> {
        self.rng.set_word_pos(2 * draw as u128);
        (0..count).map(|_| uniform01(&mut self.rng)).collect()
    }

    /// a_k on the band of bin variances `target`: A_k e^{i phi_k}, zero where A_k is.
    fn amplitudes(mut self, target: &[f64], amplitudes: Amplitudes) -> Vec<Complex<f64>> {
        let count = target.len();
        let phases = self.uniforms(self.first_bin - 1, count);
        let rayleigh = match amplitudes {
            Amplitudes::Rayleigh => self.uniforms(self.half - 1 + self.first_bin - 1, count),
            Amplitudes::Deterministic => Vec::new(),
        };
        (0..count)
            .map(|j| {
                let mut a = (2.0 * target[j]).sqrt();
                if let Some(&u) = rayleigh.get(j) {
                    a *= (-(1.0 - u).ln()).sqrt(); // 1 - u in (0, 1]
                }
                if a > 0.0 {
                    Complex::from_polar(a, 2.0 * PI * phases[j])
                } else {
                    Complex::new(0.0, 0.0)
                }
            })
            .collect()
    }
}

impl Realisation {
    /// Draw a realisation of `spectrum` for a record of `duration_s` at step `dt_s`.
    ///
    /// The number of samples is `n = round(duration_s/dt_s)` rounded up to even; the
    /// effective duration is `n dt_s` ([`Realisation::duration_s`]); the FFT length is
    /// `N = `[`fft_length`]`(n)` and the bins are `k / (N dt_s)`. Errors: non-positive or
    /// non-finite `duration_s`/`dt_s`; fewer than 4 samples; a time step whose Nyquist
    /// frequency 1/(2 dt) lies below the highest frequency carrying more than
    /// [`NYQUIST_TAIL_FRACTION`] of m0 (i.e. more than that fraction of the variance would
    /// be lost); a spectrum with variance that falls entirely between FFT bins.
    pub fn new(
        spectrum: &Spectrum,
        duration_s: f64,
        dt_s: f64,
        study_seed: u64,
        stream: u64,
        amplitudes: Amplitudes,
    ) -> Result<Self> {
        let n = sample_count(duration_s, dt_s)?;
        check_nyquist(spectrum, dt_s)?;
        let fft_len = fft_length(n);
        let df_hz = 1.0 / (fft_len as f64 * dt_s);
        let bins = spectrum_band(spectrum, df_hz, fft_len / 2);
        let target: Vec<f64> = spectrum
            .density_on_bins(df_hz, bins.clone())
            .into_iter()
            .map(|d| d * df_hz)
            .collect();
        if spectrum.variance_m2() > 0.0 && target.iter().all(|&t| t == 0.0) {
            return Err(Error::value(
                "duration_s",
                format!(
                    "no FFT frequency k/T (df = {df_hz} Hz, up to {} Hz) falls inside the \
                     spectrum's range {}..{} Hz",
                    0.5 / dt_s,
                    spectrum.freq_hz()[0],
                    spectrum.freq_hz()[spectrum.len() - 1]
                ),
            ));
        }
        let draws = BandDraws::new(study_seed, stream, fft_len / 2, bins.start);
        let band_m = draws.amplitudes(&target, amplitudes);
        Ok(Realisation {
            n_samples: n,
            fft_len,
            dt_s,
            df_hz,
            first_bin: bins.start,
            band_m,
            band_target_m2: target,
            study_seed,
            stream,
            amplitudes,
            plan: plan_for(fft_len),
        })
    }

    /// Number of samples n (even).
    pub fn n_samples(&self) -> usize {
        self.n_samples
    }
    /// FFT length N >= n ([`fft_length`]); the bins are k = 0 ..= N/2.
    pub fn fft_len(&self) -> usize {
        self.fft_len
    }
    /// Time step (s).
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }
    /// Frequency spacing df = 1/(N dt) (Hz).
    pub fn df_hz(&self) -> f64 {
        self.df_hz
    }
    /// Effective record duration n dt (s).
    pub fn duration_s(&self) -> f64 {
        self.n_samples as f64 * self.dt_s
    }
    /// Repeat period of the synthesised process, N dt (s): the record duration when N = n.
    pub fn period_s(&self) -> f64 {
        self.fft_len as f64 * self.dt_s
    }
    /// The study seed.
    pub fn study_seed(&self) -> u64 {
        self.study_seed
    }
    /// The random stream index.
    pub fn stream(&self) -> u64 {
        self.stream
    }
    /// The amplitude model.
    pub fn amplitude_model(&self) -> Amplitudes {
        self.amplitudes
    }
    /// Frequency of FFT bin k, k df (Hz).
    pub fn freq_hz(&self, k: usize) -> f64 {
        k as f64 * self.df_hz
    }
    /// Complex amplitudes a_k (m) for k = 0 ..= N/2 (entries 0 and N/2 are zero).
    pub fn amplitudes_m(&self) -> Vec<Complex<f64>> {
        self.on_all_bins(&self.band_m, Complex::new(0.0, 0.0))
    }
    /// Target bin variances S(f_k) df (m^2), k = 0 ..= N/2.
    pub fn target_bin_variance_m2(&self) -> Vec<f64> {
        self.on_all_bins(&self.band_target_m2, 0.0)
    }
    /// The bins that may carry energy (inside the spectrum's range) and their a_k (m).
    pub fn band_m(&self) -> (std::ops::Range<usize>, &[Complex<f64>]) {
        let first = self.first_bin;
        (first..first + self.band_m.len(), &self.band_m)
    }
    /// `band` on the bins 0 ..= N/2, `zero` outside it.
    fn on_all_bins<T: Copy>(&self, band: &[T], zero: T) -> Vec<T> {
        let mut all = vec![zero; self.fft_len / 2 + 1];
        all[self.first_bin..self.first_bin + band.len()].copy_from_slice(band);
        all
    }
    /// Variance of this record, sum |a_k|^2 / 2 (m^2).
    pub fn variance_m2(&self) -> f64 {
        self.band_m.iter().map(|a| 0.5 * a.norm_sqr()).sum()
    }

    /// Time series `Re sum_k H(f_k) a_k e^{i 2 pi f_k t_j}` on `t_j = j dt`,
    /// `j = 0 .. n-1`, by inverse real FFT (plan cached per `N`; the FFT buffers are the
    /// calling thread's, kept for the next record of the same length). `transfer` is
    /// evaluated only at the frequencies with non-zero amplitude.
    pub fn synthesise(&self, transfer: impl Fn(f64) -> Complex<f64>) -> Vec<f64> {
        let mut out = vec![0.0; self.n_samples];
        THREAD_SYNTHESISER.with_borrow_mut(|kept| {
            let fits =
                |s: &Synthesiser| s.n_samples == self.n_samples && s.plan.len() == self.fft_len;
            let s = match kept {
                Some(s) if fits(s) => s,
                _ => kept.insert(Synthesiser::for_realisation(self)),
            };
            s.synthesise_into(self, transfer, &mut out)
                .expect("buffers sized from the realisation");
        });
        out
    }

    /// Surface elevation (m), `synthesise(|_| 1)`.
    pub fn elevation_m(&self) -> Vec<f64> {
        self.synthesise(|_| Complex::new(1.0, 0.0))
    }

    /// Reference implementation: the same series by direct summation of
    /// `Re(H(f_k) a_k e^{i 2 pi (k j mod N) / N})` over the non-zero bins (O(n x bins)).
    pub fn synthesise_direct(&self, transfer: impl Fn(f64) -> Complex<f64>) -> Vec<f64> {
        let n = self.fft_len as u64;
        let bins: Vec<(u64, Complex<f64>)> = self
            .band_m
            .iter()
            .zip(self.first_bin..)
            .filter(|(a, _)| a.norm_sqr() > 0.0)
            .map(|(a, k)| (k as u64, transfer(self.freq_hz(k)) * a))
            .collect();
        let w = 2.0 * PI / n as f64;
        (0..self.n_samples as u64)
            .map(|j| {
                bins.iter()
                    .map(|&(k, c)| {
                        let (s, co) = (w * ((k * j) % n) as f64).sin_cos();
                        c.re * co - c.im * s
                    })
                    .sum()
            })
            .collect()
    }
}

thread_local! {
    /// The last synthesiser [`Realisation::synthesise`] used on this thread (one record
    /// length: a study's records share it).
    static THREAD_SYNTHESISER: std::cell::RefCell<Option<Synthesiser>> =
        const { std::cell::RefCell::new(None) };
}

/// A reusable inverse-FFT synthesiser for records of one length: holds the realfft plan,
/// the half-spectrum buffer and the scratch space, so repeated syntheses (many transfer
/// functions, many realisations) allocate nothing.
pub struct Synthesiser {
    n_samples: usize,
    plan: Plan,
    input: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
    /// The whole inverse transform (N samples) when N > n, else empty.
    padded: Vec<f64>,
}

impl Synthesiser {
    /// A synthesiser for records of `n_samples` (even, >= 4), on an FFT of
    /// [`fft_length`]`(n_samples)`.
    pub fn new(n_samples: usize) -> Result<Self> {
        if n_samples < 4 || n_samples % 2 == 1 {
            return Err(Error::value(
                "n_samples",
                format!("must be even and at least 4, got {n_samples}"),
            ));
        }
        Ok(Self::with_plan(n_samples, plan_for(fft_length(n_samples))))
    }

    /// A synthesiser sharing the plan of `r`.
    pub fn for_realisation(r: &Realisation) -> Self {
        Self::with_plan(r.n_samples, r.plan.clone())
    }

    fn with_plan(n_samples: usize, plan: Plan) -> Self {
        let input = plan.make_input_vec();
        let scratch = plan.make_scratch_vec();
        let padded = if plan.len() > n_samples {
            plan.make_output_vec()
        } else {
            Vec::new()
        };
        Synthesiser {
            n_samples,
            plan,
            input,
            scratch,
            padded,
        }
    }

    /// Record length this synthesiser handles.
    pub fn n_samples(&self) -> usize {
        self.n_samples
    }

    /// Write `Re sum_k H(f_k) a_k e^{i 2 pi f_k t_j}` into `out` (length n). Errors when the
    /// realisation or `out` has a different length.
    pub fn synthesise_into(
        &mut self,
        r: &Realisation,
        transfer: impl Fn(f64) -> Complex<f64>,
        out: &mut [f64],
    ) -> Result<()> {
        if r.n_samples != self.n_samples || out.len() != self.n_samples {
            return Err(Error::value(
                "n_samples",
                format!(
                    "synthesiser for {} samples, realisation {}, output {}",
                    self.n_samples,
                    r.n_samples,
                    out.len()
                ),
            ));
        }
        let zero = Complex::new(0.0, 0.0);
        self.input.fill(zero);
        let band = &mut self.input[r.first_bin..r.first_bin + r.band_m.len()];
        for (x, (a, k)) in band.iter_mut().zip(r.band_m.iter().zip(r.first_bin..)) {
            if a.norm_sqr() > 0.0 {
                *x = transfer(r.freq_hz(k)) * a * 0.5;
            }
        }
        let whole = if self.padded.is_empty() {
            &mut *out
        } else {
            &mut self.padded[..]
        };
        self.plan
            .process_with_scratch(&mut self.input, whole, &mut self.scratch)
            .map_err(|e| Error::value("fft", e.to_string()).because(e))?;
        if !self.padded.is_empty() {
            out.copy_from_slice(&self.padded[..self.n_samples]);
        }
        Ok(())
    }

    /// As [`Synthesiser::synthesise_into`], allocating the output.
    pub fn synthesise(
        &mut self,
        r: &Realisation,
        transfer: impl Fn(f64) -> Complex<f64>,
    ) -> Result<Vec<f64>> {
        let mut out = vec![0.0; self.n_samples];
        self.synthesise_into(r, transfer, &mut out)?;
        Ok(out)
    }
}

/// Realisations `0 .. count` of sea state `sea_state`, drawn in parallel with rayon; each
/// uses stream [`stream_index`]`(sea_state, i)`, so the result does not depend on the
/// number of threads.
pub fn realisations(
    spectrum: &Spectrum,
    duration_s: f64,
    dt_s: f64,
    study_seed: u64,
    sea_state: u32,
    count: u32,
    amplitudes: Amplitudes,
) -> Result<Vec<Realisation>> {
    (0..count)
        .into_par_iter()
        .map(|i| {
            Realisation::new(
                spectrum,
                duration_s,
                dt_s,
                study_seed,
                stream_index(sea_state, i),
                amplitudes,
            )
        })
        .collect()
}

/// Half-cosine start-up ramp: multiplies the samples with `t = j dt_s < ramp_s` by
/// `0.5 (1 - cos(pi t / ramp_s))` (a common start-up taper for time-domain wave
/// simulations, e.g. WEC-Sim's ramp function). `ramp_s <= 0` leaves the series unchanged.
pub fn ramp(series: &mut [f64], ramp_s: f64, dt_s: f64) {
    if !(ramp_s > 0.0 && dt_s > 0.0) {
        return;
    }
    for (j, x) in series.iter_mut().enumerate() {
        let t = j as f64 * dt_s;
        if t >= ramp_s {
            break;
        }
        *x *= 0.5 * (1.0 - (PI * t / ramp_s).cos());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_shape() {
        let mut x = vec![1.0; 11];
        ramp(&mut x, 1.0, 0.1);
        assert_eq!(x[0], 0.0);
        assert!((x[5] - 0.5).abs() < 1e-12);
        assert_eq!(x[10], 1.0);
    }

    #[test]
    fn the_plan_cache_is_bounded_and_a_replanned_length_gives_the_same_record() {
        // A record of 64 samples, transformed before and after 40 other lengths have pushed
        // its plan out of the cache: bit-identical (the plan depends on the length only).
        let inverse = |plan: Plan| {
            let mut input = plan.make_input_vec();
            for (k, x) in input.iter_mut().enumerate().take(32).skip(1) {
                *x = Complex::new((k as f64).sin(), (0.3 * k as f64).cos());
            }
            let mut out = plan.make_output_vec();
            plan.process(&mut input, &mut out).unwrap();
            out
        };
        let before = inverse(plan_for(64));
        for n in (0..40).map(|i| 100 + 2 * i) {
            plan_for(n);
            assert!(cached_plan_lengths() <= PLAN_CACHE_LENGTHS);
        }
        assert_eq!(before, inverse(plan_for(64)));
    }

    #[test]
    fn stream_indices_unique() {
        assert_ne!(stream_index(1, 0), stream_index(0, 1));
        assert_eq!(stream_index(0, 7), 7);
    }
}
