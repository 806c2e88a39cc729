//! Radiation memory (Cummins equation) as extra linear states integrated with the piston.
//!
//! A floating body's radiation force is `-A_inf x'' - integral K(t - s) x'(s) ds`. The
//! convolution is replaced by a state-space realisation of the impulse response K(t)
//! ([`crate::drive::bem::radiation`] fits it),
//!
//! ```text
//! z' = A z + B x',    F_mem = C z    (the force on the body is -F_mem)
//! ```
//!
//! # Method
//! Over a step h the velocity is taken linear between its values at the ends, so the state
//! update is exact for that input (exponential integrator, like the piston's own step):
//!
//! ```text
//! z(h) = e^{A h} z0 + h phi1(A h) B v0 + h phi2(A h) B (v1 - v0)
//! ```
//!
//! with the three matrices from one exponential of an augmented matrix (Van Loan) computed
//! once per step size. The memory force enters the piston's step as part of the applied
//! force, linear over the step: its start value is exact, its end value uses the velocity
//! predicted from the last acceleration, `v0 + a0 h` (the force error is then
//! `C h phi2 B (v1 - v_pred)`, third order in h); after the piston's step the states are
//! advanced with the velocity it reached. The [`Stepper`] itself is unchanged, so drives
//! without memory take exactly the arithmetic they always did.
//!
//! Source: W. E. Cummins, The impulse response function and ship motions, DTMB report 1661
//! (1962); T. Perez and T. I. Fossen, Time- vs. frequency-domain identification of
//! parametric radiation force models for marine structures at zero speed, Modeling,
//! Identification and Control 29 (2008) 1-19; C. F. Van Loan, Computing integrals involving
//! the matrix exponential, IEEE Trans. Automatic Control 23 (1978) 395-404.

use super::stepper::{StepReport, Stepper};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// A continuous single-input single-output state-space model (A, B, C) of K(t) = C e^{A t} B.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StateSpace {
    /// State matrix, row-major, `order x order`.
    pub a: Vec<Vec<f64>>,
    /// Input vector.
    pub b: Vec<f64>,
    /// Output vector.
    pub c: Vec<f64>,
}

impl StateSpace {
    /// Number of states.
    pub fn order(&self) -> usize {
        self.b.len()
    }

    /// A as a matrix.
    pub(crate) fn a_matrix(&self) -> DMatrix<f64> {
        let n = self.order();
        DMatrix::from_fn(n, n, |i, j| self.a[i][j])
    }

    /// K(t) = C e^{A t} B.
    pub fn impulse(&self, t_s: f64) -> f64 {
        let e = (self.a_matrix() * t_s).exp();
        let b = DVector::from_column_slice(&self.b);
        let c = DVector::from_column_slice(&self.c);
        c.dot(&(e * b))
    }

    /// The transfer function C (i w I - A)^{-1} B = integral K(t) e^{-i w t} dt, as
    /// (real, imaginary): the real part is the radiation damping B(w), the imaginary part
    /// w (A(w) - A_inf).
    pub(crate) fn frequency_response(&self, omega_rad_s: f64) -> (f64, f64) {
        let n = self.order();
        // Real form of (i w I - A) y = B: [-A, -w I; w I, -A] [yr; yi] = [B; 0].
        let a = self.a_matrix();
        let mut m = DMatrix::zeros(2 * n, 2 * n);
        for i in 0..n {
            for j in 0..n {
                m[(i, j)] = -a[(i, j)];
                m[(n + i, n + j)] = -a[(i, j)];
            }
            m[(i, n + i)] = -omega_rad_s;
            m[(n + i, i)] = omega_rad_s;
        }
        let rhs = DVector::from_iterator(
            2 * n,
            self.b.iter().copied().chain(std::iter::repeat_n(0.0, n)),
        );
        let Some(y) = m.lu().solve(&rhs) else {
            return (f64::NAN, f64::NAN);
        };
        let (mut re, mut im) = (0.0, 0.0);
        for (i, c) in self.c.iter().enumerate() {
            re += c * y[i];
            im += c * y[n + i];
        }
        (re, im)
    }
}

/// The memory states discretised for one step size, ready to run beside a [`Stepper`].
#[derive(Debug, Clone)]
pub struct MemoryStates {
    n: usize,
    /// e^{A h}, row-major.
    e: Vec<f64>,
    /// h phi1(A h) B.
    g1: Vec<f64>,
    /// h phi2(A h) B.
    g2: Vec<f64>,
    c: Vec<f64>,
    z: Vec<f64>,
    /// The states predicted for the step's end (scratch).
    next: Vec<f64>,
    h: f64,
}

impl MemoryStates {
    /// States at rest for steps of `dt_s`.
    pub fn new(model: &StateSpace, dt_s: f64) -> Self {
        let n = model.order();
        // Van Loan: exp([[A h, B h, 0], [0, 0, 1], [0, 0, 0]]) holds e^{A h}, h phi1 B and
        // h phi2 B in its first n rows.
        let a = model.a_matrix();
        let mut m = DMatrix::zeros(n + 2, n + 2);
        for (i, b) in model.b.iter().enumerate() {
            for j in 0..n {
                m[(i, j)] = a[(i, j)] * dt_s;
            }
            m[(i, n)] = b * dt_s;
        }
        m[(n, n + 1)] = 1.0;
        let x = m.exp();
        MemoryStates {
            n,
            e: (0..n * n).map(|k| x[(k / n, k % n)]).collect(),
            g1: (0..n).map(|i| x[(i, n)]).collect(),
            g2: (0..n).map(|i| x[(i, n + 1)]).collect(),
            c: model.c.clone(),
            z: vec![0.0; n],
            next: vec![0.0; n],
            h: dt_s,
        }
    }

    /// The memory force C z now [N] (it acts on the body as -C z).
    #[inline]
    pub fn force_n(&self) -> f64 {
        dot(&self.c, &self.z)
    }

    /// One step of the piston and the memory states together: the applied force goes
    /// linearly from `f_start_n` to `f_end_n` plus the memory force (see the module docs).
    pub fn step(&mut self, stepper: &mut Stepper, f_start_n: f64, f_end_n: f64) -> StepReport {
        debug_assert_eq!(stepper.dt_s(), self.h);
        let v0 = stepper.velocity_m_s;
        let v_pred = v0 + stepper.acceleration_m_s2 * self.h;
        let m0 = self.force_n();
        // Predicted end states: e z + g1 v0 + g2 (v_pred - v0).
        let dv = v_pred - v0;
        for (i, row) in self.e.chunks_exact(self.n).enumerate() {
            self.next[i] = dot(row, &self.z) + self.g1[i] * v0 + self.g2[i] * dv;
        }
        let m1 = dot(&self.c, &self.next);
        let report = stepper.step(f_start_n - m0, f_end_n - m1);
        // The states are linear in the end velocity: correct the prediction.
        let correction = stepper.velocity_m_s - v_pred;
        for ((z, next), g2) in self.z.iter_mut().zip(&self.next).zip(&self.g2) {
            *z = next + g2 * correction;
        }
        report
    }
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
