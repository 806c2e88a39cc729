//! Convex quadratic programs on clarabel, shared by the optimiser's SQP subproblems
//! ([`crate::optimise::sqp`]) and the calibration's bounded least squares
//! ([`crate::calibrate::qp`]):
//!
//!   minimise 1/2 x' P x + q' x   subject to   A x + s = b,  s >= 0   (that is, A x <= b)
//!
//! P (symmetric positive semidefinite) and A are dense nalgebra matrices; clarabel's dense
//! constructor builds their sparse (CSC) forms, of P its upper triangle (or a fixed pattern,
//! [`Pattern`]).
//!
//! Reference: Goulart and Chen, *Clarabel: An interior-point solver for conic programs with
//! quadratic objectives*, arXiv:2405.12762 (2024).

use crate::error::{Error, Result};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus};
use nalgebra::DMatrix;

/// The solution of a [`solve`]: the primal x and the duals z of the rows of A x <= b.
pub(crate) struct QpSolution {
    pub x: Vec<f64>,
    pub z: Vec<f64>,
}

/// Solve the QP; `context` names the caller in errors; `pattern` says which entries of P are
/// passed; `max_iter` overrides clarabel's iteration limit.
pub(crate) fn solve(
    context: &str,
    p: &DMatrix<f64>,
    pattern: Pattern,
    q: &[f64],
    a: &DMatrix<f64>,
    b: &[f64],
    max_iter: Option<u32>,
) -> Result<QpSolution> {
    let pm = upper_triangle(p, pattern);
    let am = csc(a);
    let cones = [NonnegativeConeT(b.len())];
    let mut settings = DefaultSettings {
        verbose: false,
        ..DefaultSettings::default()
    };
    if let Some(m) = max_iter {
        settings.max_iter = m;
    }
    let mut solver = DefaultSolver::new(&pm, q, &am, b, &cones, settings)
        .map_err(|e| Error::failed(context, "clarabel setup failed", e))?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(QpSolution {
            x: solver.solution.x.clone(),
            z: solver.solution.z.clone(),
        }),
        other => Err(Error::model(
            context,
            format!("clarabel did not solve: {other:?}"),
        )),
    }
}

/// Which entries of P clarabel gets (its sparsity pattern: the factorisation's ordering, and
/// so the last digits of the solution, depend on it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Pattern {
    /// The nonzeros of the upper triangle (clarabel's dense constructor).
    Nonzeros,
    /// The whole upper triangle of the leading k x k block (a quasi-Newton matrix, dense in
    /// structure even where it starts as the identity), the nonzeros elsewhere.
    DenseBlock(usize),
}

/// The upper triangle of `p` as CSC with the [`Pattern`].
fn upper_triangle(p: &DMatrix<f64>, pattern: Pattern) -> CscMatrix<f64> {
    let k = match pattern {
        Pattern::Nonzeros => return csc(&p.upper_triangle()),
        Pattern::DenseBlock(k) => k,
    };
    let n = p.ncols();
    let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
    for c in 0..n {
        for r in 0..=c {
            if (r < k && c < k) || p[(r, c)] != 0.0 {
                rowval.push(r);
                nzval.push(p[(r, c)]);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(n, n, colptr, rowval, nzval)
}

/// The CSC form of a dense matrix (zeros left out).
fn csc(m: &DMatrix<f64>) -> CscMatrix<f64> {
    let rows: Vec<Vec<f64>> = m.row_iter().map(|r| r.iter().copied().collect()).collect();
    CscMatrix::from(&rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_constrained_quadratic() {
        // min (x-2)^2 + (y+1)^2 s.t. x <= 1, -y <= 0  ->  (1, 0), duals 2 and 2.
        let p = DMatrix::from_row_slice(2, 2, &[2.0, 0.0, 0.0, 2.0]);
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        for pattern in [Pattern::Nonzeros, Pattern::DenseBlock(2)] {
            let s = solve("test", &p, pattern, &[-4.0, 2.0], &a, &[1.0, 0.0], None).unwrap();
            assert!(
                (s.x[0] - 1.0).abs() < 1e-7 && s.x[1].abs() < 1e-7,
                "{:?}",
                s.x
            );
            assert!(
                (s.z[0] - 2.0).abs() < 1e-6 && (s.z[1] - 2.0).abs() < 1e-6,
                "{:?}",
                s.z
            );
        }
    }
}
