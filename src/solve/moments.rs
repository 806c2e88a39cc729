//! The energy ledger's integrals over a linearised moving sub-step, in closed form.
//!
//! On a sub-step of duration h the stepper's closed form has the velocity
//! v(t) = v0 + g0 d1(t) + g1 d2(t) (d1 = t phi1(lambda t), d2 = t^2 phi2(lambda t)). With
//! tau = t / h in [0, 1], z = lambda h, p = g0 h and r = p z + g1 h^2 it is
//!
//! ```text
//! v(tau) = v0 + p tau + r E(tau),   E(tau) = (e^{z tau} - 1 - z tau) / z^2 = tau^2 phi2(z tau),
//! ```
//!
//! a combination of 1, tau and E. The ledger needs the integrals of v, t v, v^2 and |v|^3 over
//! the sub-step (work of the applied force, viscous and orifice dissipation, head, cracking and
//! Coulomb work); expanded in 1, tau and E they take six integrals
//! J_ij(z) = int_0^1 tau^i E(tau)^j dtau, (i, j) in {(0,1), (1,1), (2,1), (0,2), (1,2), (0,3)},
//! and E(1) = phi2(z). These are entire functions of z alone (not of the step or the state).
//!
//! - |z| < 0.5: their Taylor series, with coefficients built at compile time from
//!   E = sum_m z^m tau^{m+2} / (m+2)! (so E^j's coefficients are convolutions of 1/(m+2)!):
//!   16 terms for |z| < 0.25, 18 for |z| < 0.5, each truncated below 1e-17 of the function's
//!   value, evaluated in z^2 (even and odd terms in two chains: half the latency).
//! - |z| >= 0.5: the recurrence from integrating d/dtau (tau^i E^j) by parts with
//!   E' = z E + tau: E(1)^j = i J_(i-1)j + j z J_ij + j J_(i+1)(j-1), one exponential and one
//!   division. It loses digits like 1/|z|^6 toward zero: against 50-digit quadrature its
//!   relative error is at most 9e-14 (J03), 2e-14 (J12) and 3e-15 (the others) at |z| = 0.5,
//!   below 2e-14 from |z| = 1 on and 5e-15 from |z| = 2 on (the bound [`super::phi`] accepts
//!   for its own recurrence is 1e-13); 3e-13 (J03) at z = +0.5, a growing solution, which
//!   needs a negative damping (only a velocity-dependent friction's, integrated by the
//!   stepper's quadrature instead). J03 and J12 weigh the curvature r cubed and squared,
//!   so on a wave step the moments are exact to round-off of their size.
//!
//! |v|^3 = s v^3 only while v keeps the sign s of the motion. v'' = (lambda g0 + g1) e^{lambda t}
//! keeps one sign, so v has at most one interior extremum, and it is a minimum (in the sense of
//! s) only when s g0 < 0 < s (lambda g0 + g1): outside that case s v >= 0 on the sub-step as soon
//! as it is at both ends, and [`sub_step`] answers; otherwise it returns `None` and the caller
//! keeps its quadrature.

use super::phi::Phi;

/// Number of Taylor levels stored (z^0 .. z^17), enough for |z| < [`SWITCH`].
const LEVELS: usize = 18;
/// Levels used for |z| < 0.25 (truncation below 1e-17 for every column).
const LEVELS_NEAR: usize = 16;
/// |z| from which the recurrence replaces the series.
const SWITCH: f64 = 0.5;
/// Columns of [`SERIES`]: J01, J11, J21, J02, J12, J03, E(1) = phi2, and a zero (eight lanes).
const COLUMNS: usize = 8;

/// Taylor coefficients of the columns, row m the coefficient of z^m.
const SERIES: [[f64; COLUMNS]; LEVELS] = series();

/// Columns that carry a function (the last of [`SERIES`] is a zero).
const USED: usize = COLUMNS - 1;

/// [`SERIES`] as the two chains evaluate it: row i holds, per used column, the coefficients
/// of z^(2i) and z^(2i+1) side by side (one 16-byte load per column and level).
const PAIRS: [[[f64; 2]; USED]; LEVELS / 2] = pairs();

/// [`PAIRS`] from [`SERIES`].
const fn pairs() -> [[[f64; 2]; USED]; LEVELS / 2] {
    let mut out = [[[0.0; 2]; USED]; LEVELS / 2];
    let mut i = 0;
    while i < LEVELS / 2 {
        let mut k = 0;
        while k < USED {
            out[i][k] = [SERIES[2 * i][k], SERIES[2 * i + 1][k]];
            k += 1;
        }
        i += 1;
    }
    out
}

/// The coefficient table: e_j[m] = coefficient of z^m tau^{m+2j} in E^j, and
/// J_ij's coefficient of z^m is e_j[m] / (m + 2j + i + 1).
const fn series() -> [[f64; COLUMNS]; LEVELS] {
    let mut e1 = [0.0; LEVELS];
    let mut inv_fact = 0.5; // 1/2!
    let mut m = 0;
    while m < LEVELS {
        e1[m] = inv_fact;
        inv_fact /= (m + 3) as f64;
        m += 1;
    }
    let e2 = convolve(&e1, &e1);
    let e3 = convolve(&e2, &e1);
    let mut out = [[0.0; COLUMNS]; LEVELS];
    let mut m = 0;
    while m < LEVELS {
        let k = m as f64;
        out[m] = [
            e1[m] / (k + 3.0),
            e1[m] / (k + 4.0),
            e1[m] / (k + 5.0),
            e2[m] / (k + 5.0),
            e2[m] / (k + 6.0),
            e3[m] / (k + 7.0),
            e1[m],
            0.0,
        ];
        m += 1;
    }
    out
}

/// Cauchy product of two power series (first [`LEVELS`] coefficients).
const fn convolve(a: &[f64; LEVELS], b: &[f64; LEVELS]) -> [f64; LEVELS] {
    let mut out = [0.0; LEVELS];
    let mut m = 0;
    while m < LEVELS {
        let mut k = 0;
        while k <= m {
            out[m] += a[k] * b[m - k];
            k += 1;
        }
        m += 1;
    }
    out
}

/// The six integrals and E(1) at z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Basis {
    j01: f64,
    j11: f64,
    j21: f64,
    j02: f64,
    j12: f64,
    j03: f64,
    /// E(1) = phi2(z).
    e1: f64,
}

impl Basis {
    /// The basis at z (series or recurrence, see the module docs); `None` if not finite (a
    /// large positive z: growing solutions).
    #[cfg(test)]
    fn at(z: f64) -> Option<Basis> {
        Self::at_knowing(z, None)
    }

    /// [`Basis::at`], continuing the stepper's own [`Phi`] when it was evaluated at the same
    /// z by its recurrence: phi2(z) = E(1) and 1/z are then taken from it (the recurrence below
    /// computes them by the same arithmetic, so the values are the same bit for bit), saving
    /// the exponential and the division.
    #[inline]
    pub(crate) fn at_knowing(z: f64, known: Option<&Phi>) -> Option<Basis> {
        let basis = if z.abs() < SWITCH {
            let levels = if z.abs() < 0.25 { LEVELS_NEAR } else { LEVELS };
            let z2 = z * z;
            // Per column the even and the odd chain, [even, odd], side by side.
            let mut chains = [[0.0; 2]; USED];
            for row in PAIRS[..levels / 2].iter().rev() {
                for (c, coef) in chains.iter_mut().zip(row) {
                    *c = [c[0] * z2 + coef[0], c[1] * z2 + coef[1]];
                }
            }
            let mut acc = [0.0; COLUMNS];
            for (a, c) in acc.iter_mut().zip(&chains) {
                *a = c[0] + z * c[1];
            }
            Basis::from_columns(acc)
        } else {
            match known {
                Some(&Phi {
                    z: known_z,
                    p2,
                    inv_z: Some(iz),
                    ..
                }) if known_z == z => Self::recurrence_from(iz, p2),
                _ => Self::recurrence(z),
            }
        };
        [basis.j03, basis.e1]
            .iter()
            .all(|v| v.is_finite())
            .then_some(basis)
    }

    /// The recurrence by parts (|z| >= [`SWITCH`]).
    #[inline]
    fn recurrence(z: f64) -> Basis {
        let iz = 1.0 / z;
        let p1 = (z.exp() - 1.0) * iz;
        let e1 = (p1 - 1.0) * iz;
        Self::recurrence_from(iz, e1)
    }

    /// The recurrence by parts from 1/z and E(1) = phi2(z).
    #[inline]
    fn recurrence_from(iz: f64, e1: f64) -> Basis {
        let j01 = (e1 - 0.5) * iz;
        let j11 = (e1 - j01 - 1.0 / 3.0) * iz;
        let j21 = (e1 - 2.0 * j11 - 0.25) * iz;
        let e1_2 = e1 * e1;
        let j02 = (e1_2 - 2.0 * j11) * 0.5 * iz;
        let j12 = (e1_2 - j02 - 2.0 * j21) * 0.5 * iz;
        let j03 = (e1_2 * e1 - 3.0 * j12) * iz / 3.0;
        Basis::from_columns([j01, j11, j21, j02, j12, j03, e1, 0.0])
    }

    /// The basis from the columns of [`SERIES`] (the last one unused).
    #[inline]
    fn from_columns([j01, j11, j21, j02, j12, j03, e1, _]: [f64; COLUMNS]) -> Basis {
        Basis {
            j01,
            j11,
            j21,
            j02,
            j12,
            j03,
            e1,
        }
    }
}

/// The ledger's integrals over a moving sub-step: int v dt, int t v dt, int v^2 dt and
/// int |v|^3 dt.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Moments {
    /// int v dt [m].
    pub(crate) v: f64,
    /// int t v dt [m s].
    pub(crate) tv: f64,
    /// int v^2 dt [m^2/s].
    pub(crate) vv: f64,
    /// int v^2 |v| dt [m^3/s^2].
    pub(crate) v3: f64,
}

/// The moments of the closed form v0 + g0 d1 + g1 d2 (growth rate `lambda`) over `duration`,
/// moving in the direction of sign `sign` (`end`: the stepper's [`Phi`] at the sub-step's end,
/// if it has it, reused by [`Basis::at_knowing`]); `None` when the velocity may change sign inside
/// the sub-step (the caller integrates |v|^3 otherwise) or the basis is not finite.
#[inline]
pub(crate) fn sub_step(
    (v0, g0, g1, lambda): (f64, f64, f64, f64),
    duration: f64,
    sign: f64,
    end: Option<&Phi>,
) -> Option<Moments> {
    let h = duration;
    let z = lambda * h;
    if sign * g0 < 0.0 && sign * (lambda * g0 + g1) > 0.0 {
        return None;
    }
    let b = Basis::at_knowing(z, end)?;
    let (a, p) = (v0, g0 * h);
    let r = p * z + g1 * h * h;
    if sign * a < 0.0 || sign * (a + p + r * b.e1) < 0.0 {
        return None;
    }
    let mean = a + 0.5 * p + r * b.j01;
    let first = 0.5 * a + p / 3.0 + r * b.j11;
    let square = a * (a + p + 2.0 * r * b.j01) + p * (p / 3.0 + 2.0 * r * b.j11) + r * r * b.j02;
    let cube = a * a * (a + 1.5 * p + 3.0 * r * b.j01)
        + a * (p * p + 6.0 * p * r * b.j11 + 3.0 * r * r * b.j02)
        + p * (0.25 * p * p + 3.0 * p * r * b.j21 + 3.0 * r * r * b.j12)
        + r * r * r * b.j03;
    Some(Moments {
        v: h * mean,
        tv: h * h * first,
        vv: h * square,
        v3: sign * h * cube,
    })
}

#[cfg(test)]
mod tests {
    use super::{sub_step, Basis, Phi};

    /// The closed form's velocity at t (phi functions by their definitions, an independent
    /// route from [`Basis`]).
    fn velocity((v0, g0, g1, lambda): (f64, f64, f64, f64), t: f64) -> f64 {
        let d1 = if lambda == 0.0 {
            t
        } else {
            (lambda * t).exp_m1() / lambda
        };
        let d2 = if lambda == 0.0 {
            0.5 * t * t
        } else {
            (d1 - t) / lambda
        };
        v0 + g0 * d1 + g1 * d2
    }

    /// Composite 5-point Gauss-Legendre on 400 panels (error far below 1e-15 relative for
    /// these smooth integrands) of t^k v^n.
    fn reference(lin: (f64, f64, f64, f64), h: f64, k: i32, n: i32) -> f64 {
        let nodes = [
            (0.5 - 0.453_089_922_969_332_1, 0.118_463_442_528_094_5),
            (0.5 - 0.269_234_655_052_841_2, 0.239_314_335_249_683_2),
            (0.5, 0.284_444_444_444_444_4),
            (0.5 + 0.269_234_655_052_841_2, 0.239_314_335_249_683_2),
            (0.5 + 0.453_089_922_969_332_1, 0.118_463_442_528_094_5),
        ];
        let panels = 400;
        let w = h / panels as f64;
        let mut sum = 0.0;
        for p in 0..panels {
            for (x, wt) in nodes {
                let t = (p as f64 + x) * w;
                sum += wt * w * t.powi(k) * velocity(lin, t).abs().powi(n);
            }
        }
        sum
    }

    /// Every moment matches an independent fine quadrature of the closed form to 2e-13 of
    /// its scale, on both sides of both series tiers and the recurrence, stiff and growing.
    #[test]
    fn moments_match_a_fine_quadrature() {
        let h = 0.05;
        let mut checked = 0;
        for &z in &[
            -43.5, -5.0, -2.0001, -1.9999, -1.2, -0.9999, -0.3, -1e-3, 0.0, 0.4, 1.5, 3.0,
        ] {
            for &(v0, g0, g1) in &[(0.3, 2.0, -10.0), (0.0, 1.5, 40.0), (-0.2, -0.5, 3.0)] {
                let sign = if v0 < 0.0 || (v0 == 0.0 && g0 < 0.0) {
                    -1.0
                } else {
                    1.0
                };
                let lin = (v0, g0, g1, z / h);
                let Some(m) = sub_step(lin, h, sign, None) else {
                    continue;
                };
                checked += 1;
                let scale = h * (v0.abs() + g0.abs() * h + g1.abs() * h * h).max(1e-3);
                let vs = scale / h;
                let cases = [
                    (m.v, reference(lin, h, 0, 1) * sign, scale),
                    (m.tv, reference(lin, h, 1, 1) * sign, scale * h),
                    (m.vv, reference(lin, h, 0, 2), scale * vs),
                    (m.v3, reference(lin, h, 0, 3), scale * vs * vs),
                ];
                for (k, (got, want, s)) in cases.into_iter().enumerate() {
                    assert!(
                        (got - want).abs() <= 2e-13 * s,
                        "z {z}, v0 {v0}: moment {k}: {got} vs {want}"
                    );
                }
            }
        }
        assert_eq!(checked, 36, "every case keeps its sign");
    }

    /// The series and the recurrence agree where they meet (|z| = 0.5, to the recurrence's
    /// error there) and beyond; E(1) is phi2.
    #[test]
    fn series_and_recurrence_agree_at_the_switch() {
        for z in [-0.5, 0.5, -0.7, -1.0, -2.0, 3.0] {
            let r = Basis::recurrence(z);
            let s = Basis::at(z * (1.0 - 1e-15)).unwrap();
            for (a, b) in [
                (r.j01, s.j01),
                (r.j11, s.j11),
                (r.j21, s.j21),
                (r.j02, s.j02),
                (r.j12, s.j12),
                (r.j03, s.j03),
                (r.e1, s.e1),
            ] {
                let tol = 5e-13;
                assert!((a - b).abs() <= tol * b.abs(), "z {z}: {a} vs {b}");
            }
            let phi2 = (z.exp() - 1.0 - z) / (z * z);
            assert!((s.e1 - phi2).abs() <= 1e-14 * phi2);
        }
        // Known values at 0: J_ij(0) = int tau^i (tau^2/2)^j.
        let b = Basis::at(0.0).unwrap();
        let want = [
            1.0 / 6.0,
            1.0 / 8.0,
            1.0 / 10.0,
            1.0 / 20.0,
            1.0 / 24.0,
            1.0 / 56.0,
            0.5,
        ];
        let got = [b.j01, b.j11, b.j21, b.j02, b.j12, b.j03, b.e1];
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() <= 1e-16);
        }
    }

    /// The basis continuing the stepper's phi functions is the basis computed afresh, bit
    /// for bit, on both sides of both switches; a `Phi` of another z is not used.
    #[test]
    fn a_known_phi_gives_the_same_basis() {
        for &z in &[
            -43.5, -2.0, -0.7, -0.5, -0.4999, -0.3, -0.1, -0.05, 0.0, 0.3, 0.5, 1.5,
        ] {
            let fresh = Basis::at(z);
            assert_eq!(Basis::at_knowing(z, Some(&Phi::at(z))), fresh, "z {z}");
            assert_eq!(
                Basis::at_knowing(z, Some(&Phi::at(0.9 * z))),
                fresh,
                "z {z}"
            );
        }
    }

    /// A velocity that may pass through zero inside the sub-step (decelerating, then
    /// accelerating back) is left to the quadrature.
    #[test]
    fn a_possible_sign_change_is_declined() {
        // s = +1, g0 < 0 and lambda g0 + g1 > 0: an interior minimum.
        assert!(sub_step((0.01, -2.0, 200.0, -1.0), 0.05, 1.0, None).is_none());
        // Ending on the other side.
        assert!(sub_step((0.01, -2.0, 0.0, -1.0), 0.05, 1.0, None).is_none());
        assert!(sub_step((0.01, 2.0, 0.0, -1.0), 0.05, 1.0, None).is_some());
    }
}
