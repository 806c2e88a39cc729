//! Bound-constrained weighted least squares as a QP on clarabel.
//!
//! minimise 1/2 phi' P phi + q' phi subject to phi_j >= 0 for the nonnegative parameters, with
//! the columns scaled to unit curvature (theta = D phi, D = diag(1/sqrt(P_jj))) so that
//! parameters of very different size (N s/m, m, Pa) are equally well conditioned.

use crate::error::Result;
use nalgebra::DMatrix;

/// Solve min 1/2 x'Px + q'x, x_j >= 0 where `nonneg[j]`. `p` is dense symmetric (m x m).
pub fn solve_bounded_ls(p: &[Vec<f64>], q: &[f64], nonneg: &[bool]) -> Result<Vec<f64>> {
    let m = q.len();
    if m == 0 {
        return Ok(Vec::new());
    }
    let d: Vec<f64> = (0..m)
        .map(|j| {
            if p[j][j] > 0.0 {
                1.0 / p[j][j].sqrt()
            } else {
                1.0
            }
        })
        .collect();
    // Scaled upper triangle, with a tiny ridge for (near-)collinear columns.
    let pm = DMatrix::from_fn(m, m, |r, c| {
        d[r] * p[r][c] * d[c] + if r == c { 1e-10 } else { 0.0 }
    });
    // The objective is also scaled so that the solution is O(1): with phi = k psi the problem
    // in psi has linear term q / k (bounds unchanged). Without it, nearly noise-free data
    // (weights 1/sigma^2 with a tiny sigma) gave |phi| ~ 1e9 and clarabel reported the
    // problem dual infeasible.
    let qs0: Vec<f64> = (0..m).map(|j| d[j] * q[j]).collect();
    let k = qs0.iter().fold(0.0f64, |a, v| a.max(v.abs())).max(1e-300);
    let qs: Vec<f64> = qs0.iter().map(|v| v / k).collect();
    let bounded: Vec<usize> = (0..m).filter(|&j| nonneg[j]).collect();
    // -phi_j + s = 0, s >= 0.
    let rows = bounded.len().max(1);
    let a = DMatrix::from_fn(rows, m, |r, j| {
        if bounded.get(r) == Some(&j) {
            -1.0
        } else {
            0.0
        }
    });
    // With no bounded parameter a single vacuous row 0 <= 1 keeps the cone non-empty.
    let b = if bounded.is_empty() {
        vec![1.0]
    } else {
        vec![0.0; rows]
    };
    let solution = crate::qp::solve(
        "calibration QP",
        &pm,
        crate::qp::Pattern::Nonzeros,
        &qs,
        &a,
        &b,
        Some(200),
    )?;
    let mut x: Vec<f64> = (0..m).map(|j| d[j] * k * solution.x[j]).collect();
    for j in 0..m {
        if nonneg[j] && x[j] < 0.0 {
            x[j] = 0.0;
        }
    }
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bound_is_active_when_unconstrained_optimum_is_negative() {
        // min (x-2)^2 + (y+1)^2, y >= 0  ->  (2, 0)
        let p = vec![vec![2.0, 0.0], vec![0.0, 2.0]];
        let q = vec![-4.0, 2.0];
        let x = solve_bounded_ls(&p, &q, &[false, true]).unwrap();
        assert!((x[0] - 2.0).abs() < 1e-6 && x[1].abs() < 1e-6, "{x:?}");
        let x = solve_bounded_ls(&p, &q, &[false, false]).unwrap();
        assert!((x[1] + 1.0).abs() < 1e-6, "{x:?}");
    }

    #[test]
    fn huge_weights_still_solve() {
        // Noise-free data: weights ~ 1e20, solution of ordinary size.
        let w = 1e20;
        let p = vec![vec![2.0 * w, 0.3 * w], vec![0.3 * w, 1.0 * w]];
        let q = vec![
            -2.0 * w * 1600.0 - 0.3 * w * 5.8,
            -0.3 * w * 1600.0 - 1.0 * w * 5.8,
        ];
        let x = solve_bounded_ls(&p, &q, &[true, true]).unwrap();
        assert!((x[0] / 1600.0 - 1.0).abs() < 1e-4, "{x:?}");
        assert!((x[1] / 5.8 - 1.0).abs() < 1e-3, "{x:?}");
    }
}
