//! The radiation impulse response K(t) from the damping B(w), its state-space fit (Kung's
//! Hankel-SVD realisation) and the infinite-frequency added mass by the Ogilvie relation.
//!
//! * `K(t) = (2/pi) integral_0^inf B(w) cos(w t) dw`, with B linear between the BEM
//!   frequencies, linear from B(0) = 0 to the first one and zero beyond the last (the fixtures
//!   end where B has fallen below 1e-3 of its peak). Each linear piece is integrated in
//!   closed form, so K has no quadrature aliasing at long times.
//! * Kung: K sampled at spacing `dt` up to `t_end` forms Hankel matrices H0 = [K((i+j) dt)],
//!   H1 = [K((i+j+1) dt)]; the order-n truncation of the SVD H0 = U S V^T gives
//!   A_d = S^-1/2 U^T H1 V S^-1/2, B = S^1/2 V^T e_1, C = e_1^T U S^1/2 with
//!   K(k dt) = C A_d^k B; the continuous A = log(A_d) / dt. The order is the smallest (2 to
//!   [`MAX_ORDER`]) whose K(t) matches the transform to the stated relative L2 error
//!   ([`FIT_TOLERANCE`]) with every pole stable.
//! * Ogilvie: `A(w) = A_inf - (1/w) integral_0^inf K(t) sin(w t) dt`; the integral is
//!   `-Im K_fit(w)`; A_inf is the median over the BEM frequencies of `A(w) - Im K_fit(w)/w`
//!   (the file's omega = inf value is reported beside it: for the large fixture float it is
//!   3 % below, while the Ogilvie values agree to 0.3 % across the range).
//!
//! Sources: S. Y. Kung, A new identification and model reduction algorithm via singular value
//! decomposition, 12th Asilomar Conf. (1978); E. Kristiansen, A. Hjulstad, O. Egeland,
//! State-space representation of radiation forces in time-domain vessel models, Ocean
//! Engineering 32 (2005) 2195-2216; T. F. Ogilvie, Recent progress toward the understanding and
//! prediction of ship motions, 5th Symposium on Naval Hydrodynamics (1964).

use crate::error::{Error, Result};
use crate::solve::memory::StateSpace;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Relative L2 error of the fitted K(t) against the transform over [0, t_end] that selects
/// the order.
pub const FIT_TOLERANCE: f64 = 0.005;
/// Largest state-space order tried.
pub(crate) const MAX_ORDER: usize = 16;
/// K(t) is sampled until its envelope stays below this fraction of its peak (or 200 s).
const DECAY_FRACTION: f64 = 1e-3;
const T_MAX_S: f64 = 200.0;

/// The impulse response K(t) [N/(m/s)/s = kg/s^2] of damping `b` given at
/// increasing `omega` (see the module docs).
pub fn impulse_response(omega: &[f64], b: &[f64], t_s: f64) -> f64 {
    let mut sum = segment(0.0, omega[0], 0.0, b[0], t_s);
    for i in 1..omega.len() {
        sum += segment(omega[i - 1], omega[i], b[i - 1], b[i], t_s);
    }
    2.0 / PI * sum
}

/// integral_wa^wb (linear from ba to bb) cos(w t) dw, in closed form.
fn segment(wa: f64, wb: f64, ba: f64, bb: f64, t: f64) -> f64 {
    let h = wb - wa;
    if (t * h).abs() < 0.1 {
        // 4-point Gauss-Legendre: the integrand is smooth on the piece.
        const X: [f64; 4] = [
            -0.861_136_311_594_052_6,
            -0.339_981_043_584_856_3,
            0.339_981_043_584_856_3,
            0.861_136_311_594_052_6,
        ];
        const W: [f64; 4] = [
            0.347_854_845_137_453_9,
            0.652_145_154_862_546_1,
            0.652_145_154_862_546_1,
            0.347_854_845_137_453_9,
        ];
        return X
            .iter()
            .zip(W)
            .map(|(x, w)| {
                let u = 0.5 * (x + 1.0);
                let om = wa + u * h;
                w * (ba + u * (bb - ba)) * (om * t).cos()
            })
            .sum::<f64>()
            * 0.5
            * h;
    }
    let s = (bb - ba) / h;
    (bb * (wb * t).sin() - ba * (wa * t).sin()) / t
        + s * ((wb * t).cos() - (wa * t).cos()) / (t * t)
}

/// How well the state space reproduces the BEM data (reported with every memory run).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// Number of memory states.
    pub order: usize,
    /// The relative L2 error of K(t) the order was chosen to.
    pub tolerance: f64,
    /// Relative L2 error of the fitted K(t) against the transform of B(w) over [0, t_end].
    pub impulse_rel_l2_error: f64,
    /// Length of K(t) fitted [s].
    pub t_end_s: f64,
    /// Sample spacing of K(t) [s].
    pub sample_dt_s: f64,
    /// Largest |Re K_fit(w) - B(w)| over the BEM frequencies, relative to max B.
    pub damping_max_rel_error: f64,
    /// The infinite-frequency added mass used [kg]: the Ogilvie relation's median over the
    /// BEM frequencies, so that the model's A_inf - Im K_fit(w)/w follows the file's A(w).
    pub a_inf_kg: f64,
    /// The file's own omega = inf value, when it has one [kg] (a check: a BEM mesh resolves
    /// the infinite-frequency problem less well than the wave frequencies).
    pub a_inf_data_kg: Option<f64>,
    /// Largest |A_inf - Im K_fit(w)/w - A(w)| over the BEM frequencies [kg].
    pub added_mass_max_error_kg: f64,
}

/// A radiation model: the state space, A_inf and its report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RadiationFit {
    pub state_space: StateSpace,
    pub report: FitReport,
}

/// Iterations of the SVD's implicit-shift QR per row of the Hankel matrix before it is
/// refused (it converges in a few per row; the cap only stops a matrix of non-finite or
/// wildly scaled samples from running for ever).
const SVD_ITERATIONS_PER_ROW: usize = 100;

/// Fit the memory of damping `b` and added mass `a` at `omega` (rad/s, increasing);
/// `a_inf`: the file's infinite-frequency added mass, if any. `context` names the file in
/// errors.
pub fn fit(
    omega: &[f64],
    a: &[f64],
    b: &[f64],
    a_inf: Option<f64>,
    context: &str,
) -> Result<RadiationFit> {
    let w_max = omega[omega.len() - 1];
    let sample_dt_s = PI / (2.0 * w_max);
    let b_peak = b.iter().fold(0.0f64, |m, &x| m.max(x.abs()));
    if b_peak.is_nan() || b_peak <= 0.0 {
        return Err(Error::model(context, "radiation damping is zero at every frequency: no memory to fit (use radiation = \"constant\")"));
    }
    let (k, rows) = impulse_samples(omega, b, sample_dt_s);
    let (state_space, err) = best_realisation(&k, rows, sample_dt_s, context)?;
    let (damping_max_rel_error, a_inf_kg, added_mass_max_error_kg) =
        frequency_errors(&state_space, omega, a, b, b_peak);
    Ok(RadiationFit {
        report: FitReport {
            order: state_space.order(),
            tolerance: FIT_TOLERANCE,
            impulse_rel_l2_error: err,
            t_end_s: (2 * rows) as f64 * sample_dt_s,
            sample_dt_s,
            damping_max_rel_error,
            a_inf_kg,
            a_inf_data_kg: a_inf,
            added_mass_max_error_kg,
        },
        state_space,
    })
}

/// K(t) sampled at `sample_dt_s` from the damping `b` at `omega`, long enough to decay, and
/// the rows of its Hankel matrices (the samples number 2 rows + 1).
fn impulse_samples(omega: &[f64], b: &[f64], sample_dt_s: f64) -> (Vec<f64>, usize) {
    // Length: until the envelope of K stays below DECAY_FRACTION of its peak.
    let n_max = (T_MAX_S / sample_dt_s).ceil() as usize;
    let k_all: Vec<f64> = (0..=n_max)
        .map(|i| impulse_response(omega, b, i as f64 * sample_dt_s))
        .collect();
    let k_peak = k_all.iter().fold(0.0f64, |m, &x| m.max(x.abs()));
    let last_big = k_all
        .iter()
        .rposition(|&x| x.abs() > DECAY_FRACTION * k_peak)
        .unwrap_or(0);
    // An even number of samples past the decay, at least 16 rows.
    let rows = (last_big.div_ceil(2) + 1).clamp(16, n_max / 2);
    let mut k = k_all;
    k.truncate(2 * rows + 1);
    (k, rows)
}

/// The lowest-order stable state space whose K(t) meets [`FIT_TOLERANCE`] (Kung's
/// Hankel-SVD realisation of the samples `k`), with its relative L2 error.
fn best_realisation(
    k: &[f64],
    rows: usize,
    sample_dt_s: f64,
    context: &str,
) -> Result<(StateSpace, f64)> {
    let h0 = DMatrix::from_fn(rows, rows, |i, j| k[i + j]);
    let h1 = DMatrix::from_fn(rows, rows, |i, j| k[i + j + 1]);
    // nalgebra's own tolerance (5 eps) with an iteration cap: an SVD that does not converge is
    // an error, never a hang.
    let max_iterations = SVD_ITERATIONS_PER_ROW * rows;
    let svd = h0
        .try_svd(true, true, 5.0 * f64::EPSILON, max_iterations)
        .ok_or_else(|| {
            Error::model(
                context,
                format!("the SVD of the {rows} x {rows} Hankel matrix of K(t) did not converge in {max_iterations} iterations"),
            )
        })?;
    let (u, vt) = match (svd.u, svd.v_t) {
        (Some(u), Some(vt)) => (u, vt),
        _ => return Err(Error::model(context, "SVD of the Hankel matrix failed")),
    };
    // Sort singular values (nalgebra does not guarantee order).
    let mut idx: Vec<usize> = (0..rows).collect();
    idx.sort_by(|&i, &j| svd.singular_values[j].total_cmp(&svd.singular_values[i]));
    let norm_k = k.iter().map(|x| x * x).sum::<f64>().sqrt();
    let mut best: Option<(StateSpace, f64)> = None;
    for order in 2..=MAX_ORDER.min(rows - 1) {
        let Some(ss) = realise(
            &u,
            &vt,
            &svd.singular_values,
            &idx[..order],
            &h1,
            sample_dt_s,
        ) else {
            continue;
        };
        let err = impulse_error(&ss, k, sample_dt_s) / norm_k;
        if !err.is_finite() {
            continue;
        }
        let better = best.as_ref().is_none_or(|(_, e)| err < *e);
        if better {
            best = Some((ss, err));
        }
        if err <= FIT_TOLERANCE {
            break;
        }
    }
    let Some((state_space, err)) = best else {
        return Err(Error::model(
            context,
            "no stable state-space realisation of K(t) was found",
        ));
    };
    if err > FIT_TOLERANCE {
        return Err(Error::model(
            context,
            format!(
                "the best state-space fit of K(t) (order up to {MAX_ORDER}) has a relative error {err:.3}, above the required {FIT_TOLERANCE}"
            ),
        ));
    }
    Ok((state_space, err))
}

/// The fit against the file at its frequencies: the largest damping error relative to
/// `b_peak`, the Ogilvie A_inf (median over the frequencies, robust to an isolated spike at
/// an irregular frequency) and the largest added-mass error [kg].
fn frequency_errors(
    state_space: &StateSpace,
    omega: &[f64],
    a: &[f64],
    b: &[f64],
    b_peak: f64,
) -> (f64, f64, f64) {
    let mut resp = Vec::with_capacity(omega.len());
    for &w in omega {
        resp.push(state_space.frequency_response(w));
    }
    let damping_max_rel_error = resp
        .iter()
        .zip(b)
        .map(|((re, _), bi)| (re - bi).abs() / b_peak)
        .fold(0.0, f64::max);
    let ogilvie: Vec<f64> = resp
        .iter()
        .zip(omega.iter().zip(a))
        .map(|((_, im), (w, ai))| ai - im / w)
        .collect();
    let mut sorted = ogilvie.clone();
    sorted.sort_by(f64::total_cmp);
    let a_inf_kg = if sorted.len() % 2 == 1 {
        sorted[sorted.len() / 2]
    } else {
        0.5 * (sorted[sorted.len() / 2 - 1] + sorted[sorted.len() / 2])
    };
    let added_mass_max_error_kg = ogilvie
        .iter()
        .map(|o| (o - a_inf_kg).abs())
        .fold(0.0, f64::max);
    (damping_max_rel_error, a_inf_kg, added_mass_max_error_kg)
}

/// L2 norm of the fitted K at the samples minus the transform.
fn impulse_error(ss: &StateSpace, k: &[f64], dt: f64) -> f64 {
    let ad = (ss.a_matrix() * dt).exp();
    let mut x = nalgebra::DVector::from_column_slice(&ss.b);
    let c = nalgebra::DVector::from_column_slice(&ss.c);
    let mut sum = 0.0;
    for &kk in k {
        let d = c.dot(&x) - kk;
        sum += d * d;
        x = &ad * x;
    }
    sum.sqrt()
}

/// The order-`keep.len()` realisation from the SVD; `None` when unstable or not loggable.
fn realise(
    u: &DMatrix<f64>,
    vt: &DMatrix<f64>,
    s: &nalgebra::DVector<f64>,
    keep: &[usize],
    h1: &DMatrix<f64>,
    dt: f64,
) -> Option<StateSpace> {
    let n = keep.len();
    let rows = u.nrows();
    let un = DMatrix::from_fn(rows, n, |i, j| u[(i, keep[j])]);
    let vn = DMatrix::from_fn(rows, n, |i, j| vt[(keep[j], i)]);
    let sq: Vec<f64> = keep.iter().map(|&i| s[i].sqrt()).collect();
    if sq.iter().any(|&x| x.is_nan() || x <= 0.0) {
        return None;
    }
    let core = un.transpose() * h1 * &vn;
    let ad = DMatrix::from_fn(n, n, |i, j| core[(i, j)] / (sq[i] * sq[j]));
    let b: Vec<f64> = (0..n).map(|i| sq[i] * vn[(0, i)]).collect();
    let c: Vec<f64> = (0..n).map(|i| sq[i] * un[(0, i)]).collect();
    let ac = logm(&ad)? / dt;
    if !ac.iter().all(|x| x.is_finite()) {
        return None;
    }
    let stable = ac.complex_eigenvalues().iter().all(|l| l.re < 0.0);
    if !stable {
        return None;
    }
    Some(StateSpace {
        a: (0..n)
            .map(|i| (0..n).map(|j| ac[(i, j)]).collect())
            .collect(),
        b,
        c,
    })
}

/// Principal matrix logarithm by inverse scaling and squaring: Denman-Beavers square roots
/// until ||X - I|| < 0.25, then the Gregory series 2 atanh((X - I)(X + I)^-1).
/// `None` when a square root does not converge (an eigenvalue on the negative real axis).
fn logm(a: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    let id = DMatrix::<f64>::identity(n, n);
    let mut x = a.clone();
    let mut squarings = 0;
    while (&x - &id).norm() > 0.25 {
        if squarings > 50 {
            return None;
        }
        let (mut y, mut z) = (x.clone(), id.clone());
        let mut converged = false;
        for _ in 0..100 {
            let yi = y.clone().try_inverse()?;
            let zi = z.clone().try_inverse()?;
            let y_next = (&y + zi) * 0.5;
            let z_next = (&z + yi) * 0.5;
            let change = (&y_next - &y).norm() / y_next.norm().max(f64::MIN_POSITIVE);
            y = y_next;
            z = z_next;
            if change < 1e-14 {
                converged = true;
                break;
            }
        }
        if !converged || !y.iter().all(|v| v.is_finite()) {
            return None;
        }
        x = y;
        squarings += 1;
    }
    let w = (&x - &id) * (&x + &id).try_inverse()?;
    let w2 = &w * &w;
    let mut term = w.clone();
    let mut sum = w.clone();
    for k in 1..60 {
        term = &term * &w2;
        sum += &term / (2 * k + 1) as f64;
        if term.norm() < 1e-18 * sum.norm() {
            break;
        }
    }
    Some(sum * (2.0 * 2f64.powi(squarings)))
}
