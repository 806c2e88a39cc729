//! Sequential quadratic programming with clarabel QP subproblems.
//!
//! Work is in normalised variables u = (x - lo) / (hi - lo) in [0, 1]^n and a scaled objective
//! f / f_s (f_s = |f(x0)|). Each iteration solves
//!
//!   min_p,t  1/2 p' B p + grad f' p + rho t
//!   s.t.     J p - t <= -g,  t >= 0,  -min(u, Delta) <= p <= min(1 - u, Delta)
//!
//! (linearised constraints made elastic by t so that the QP is always feasible; box step within
//! the bounds and a trust region Delta). B is a damped (Powell) BFGS approximation of the
//! Hessian of the Lagrangian; the step is accepted by a backtracking line search on the l1
//! merit function f/f_s + mu sum max(0, g_i), mu kept above the largest multiplier. Gradients
//! are finite differences (central or forward, step relative to the ranges), the perturbed
//! designs evaluated in parallel with rayon. Multipliers are clarabel's duals z of the
//! linearised constraint rows.

use super::problem::{DesignProblem, Evaluation};
use super::result::{
    active_bounds, check_feasible, constraint_reports, IterRecord, OptimResult, FEAS_TOL,
};
use super::Progress;
use crate::error::{Error, Result};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// SQP settings.
#[derive(Debug, Clone, Copy)]
pub struct SqpOptions {
    pub max_iterations: usize,
    pub central_differences: bool,
    /// Finite-difference step in u (relative to each range).
    pub fd_step: f64,
    /// Stop when the step (in u) is below this and the design is feasible.
    pub tolerance: f64,
    /// Initial trust-region radius in u.
    pub trust_radius: f64,
}

impl Default for SqpOptions {
    fn default() -> Self {
        SqpOptions {
            max_iterations: 40,
            central_differences: true,
            fd_step: 1e-3,
            tolerance: 1e-5,
            trust_radius: 0.3,
        }
    }
}

struct Scaled<'a> {
    p: &'a dyn DesignProblem,
    lo: Vec<f64>,
    hi: Vec<f64>,
    count: AtomicUsize,
}

impl Scaled<'_> {
    fn x_of(&self, u: &[f64]) -> Vec<f64> {
        u.iter()
            .enumerate()
            .map(|(i, ui)| self.lo[i] + ui.clamp(0.0, 1.0) * (self.hi[i] - self.lo[i]))
            .collect()
    }
    fn eval(&self, u: &[f64]) -> Evaluation {
        self.count.fetch_add(1, Ordering::Relaxed);
        self.p.evaluate(&self.x_of(u))
    }
    /// Gradient of the objective and Jacobian rows of the constraints (in u).
    fn gradients(&self, u: &[f64], at: &Evaluation, o: &SqpOptions) -> (Vec<f64>, Vec<Vec<f64>>) {
        let n = u.len();
        let h = o.fd_step;
        // Perturbed points: (index, u+, u-) with one-sided steps at the bounds.
        let pts: Vec<(usize, f64, f64)> = (0..n)
            .map(|i| {
                let (a, b) = if o.central_differences {
                    (u[i] + h, u[i] - h)
                } else {
                    (u[i] + h, u[i])
                };
                if a > 1.0 {
                    (i, u[i], u[i] - h)
                } else if b < 0.0 {
                    (i, u[i] + h, u[i])
                } else {
                    (i, a, b)
                }
            })
            .collect();
        let evals: Vec<(Evaluation, Evaluation, f64)> = pts
            .par_iter()
            .map(|&(i, a, b)| {
                let ev = |ui: f64| -> Evaluation {
                    if ui == u[i] {
                        at.clone()
                    } else {
                        let mut v = u.to_vec();
                        v[i] = ui;
                        self.eval(&v)
                    }
                };
                (ev(a), ev(b), a - b)
            })
            .collect();
        let m = at.constraints.len();
        let mut grad = vec![0.0; n];
        let mut jac = vec![vec![0.0; n]; m];
        for (i, (ea, eb, d)) in evals.iter().enumerate() {
            grad[i] = (ea.objective - eb.objective) / d;
            for (j, row) in jac.iter_mut().enumerate() {
                row[i] = (ea.constraints[j] - eb.constraints[j]) / d;
            }
        }
        (grad, jac)
    }
}

/// Solution of one QP subproblem.
struct QpStep {
    p: Vec<f64>,
    lambda: Vec<f64>,
    elastic: f64,
}

#[allow(clippy::too_many_arguments)]
fn solve_qp(
    b: &[Vec<f64>],
    grad: &[f64],
    jac: &[Vec<f64>],
    g: &[f64],
    u: &[f64],
    delta: f64,
    rho: f64,
) -> Result<QpStep> {
    let n = grad.len();
    let m = g.len();
    let nv = n + 1;
    // P: upper triangle of B (plus a tiny entry for t), column major.
    let mut colptr = vec![0usize];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for j in 0..n {
        for (i, row) in b.iter().enumerate().take(j + 1) {
            rowval.push(i);
            nzval.push(row[j]);
        }
        colptr.push(rowval.len());
    }
    rowval.push(n);
    nzval.push(1e-8);
    colptr.push(rowval.len());
    let pmat = CscMatrix::new(nv, nv, colptr, rowval, nzval);
    let mut q = grad.to_vec();
    q.push(rho);
    // Rows: m linearised, 1 for t >= 0, 2n for the step box.
    let rows = m + 1 + 2 * n;
    let mut dense = vec![vec![0.0; nv]; rows];
    let mut rhs = vec![0.0; rows];
    for j in 0..m {
        dense[j][..n].copy_from_slice(&jac[j]);
        dense[j][n] = -1.0;
        rhs[j] = -g[j];
    }
    dense[m][n] = -1.0;
    for i in 0..n {
        let r = m + 1 + 2 * i;
        dense[r][i] = 1.0;
        rhs[r] = (1.0 - u[i]).min(delta).max(0.0);
        dense[r + 1][i] = -1.0;
        rhs[r + 1] = u[i].min(delta).max(0.0);
    }
    let mut colptr = vec![0usize];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for j in 0..nv {
        for (i, row) in dense.iter().enumerate() {
            if row[j] != 0.0 {
                rowval.push(i);
                nzval.push(row[j]);
            }
        }
        colptr.push(rowval.len());
    }
    let amat = CscMatrix::new(rows, nv, colptr, rowval, nzval);
    let cones = [SupportedConeT::NonnegativeConeT(rows)];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .map_err(|e| Error::model("sqp", format!("clarabel settings: {e:?}")))?;
    let mut solver = DefaultSolver::new(&pmat, &q, &amat, &rhs, &cones, settings)
        .map_err(|e| Error::model("sqp", format!("clarabel setup: {e:?}")))?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {}
        s => {
            return Err(Error::model(
                "sqp",
                format!("QP subproblem not solved: {s:?}"),
            ))
        }
    }
    let x = &solver.solution.x;
    Ok(QpStep {
        p: x[..n].to_vec(),
        lambda: solver.solution.z[..m].iter().map(|z| z.max(0.0)).collect(),
        elastic: x[n].max(0.0),
    })
}

fn merit(f: f64, fs: f64, g: &[f64], mu: f64) -> f64 {
    f / fs + mu * g.iter().map(|v| v.max(0.0)).sum::<f64>()
}

/// Run the SQP from `x0` (default: the problem's start).
pub fn solve(
    problem: &dyn DesignProblem,
    x0: Option<&[f64]>,
    opts: &SqpOptions,
    progress: Progress<'_>,
) -> Result<OptimResult> {
    let t0 = Instant::now();
    let (lo, hi) = problem.bounds();
    let n = problem.n();
    let sc = Scaled {
        p: problem,
        lo: lo.clone(),
        hi: hi.clone(),
        count: AtomicUsize::new(0),
    };
    let start = x0.map_or_else(|| problem.start(), |x| x.to_vec());
    let mut u: Vec<f64> = (0..n)
        .map(|i| ((start[i] - lo[i]) / (hi[i] - lo[i])).clamp(0.0, 1.0))
        .collect();
    let mut ev = sc.eval(&u);
    if !ev.objective.is_finite() {
        return Err(Error::model("sqp", "objective is not finite at the start"));
    }
    let fs = ev.objective.abs().max(1e-300);
    let m = ev.constraints.len();
    let (mut grad, mut jac) = sc.gradients(&u, &ev, opts);
    let mut b: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| if i == j { 1.0 } else { 0.0 }).collect())
        .collect();
    let mut delta = opts.trust_radius;
    let mut mu = 10.0_f64;
    let mut lambda = vec![0.0; m];
    let mut history = Vec::new();
    let mut converged = false;
    let record = |it: usize, u: &[f64], ev: &Evaluation, sc: &Scaled| IterRecord {
        iteration: it,
        x: sc.x_of(u),
        objective: ev.objective,
        worst_constraint: if m == 0 { 0.0 } else { ev.worst() },
        evaluations: sc.count.load(Ordering::Relaxed),
    };
    let r0 = record(0, &u, &ev, &sc);
    progress("sqp", &r0);
    history.push(r0);
    let mut iterations = 0;
    for it in 1..=opts.max_iterations {
        iterations = it;
        let gs: Vec<f64> = grad.iter().map(|v| v / fs).collect();
        let rho = (100.0 * mu).clamp(1e3, 1e5);
        let qp = match solve_qp(&b, &gs, &jac, &ev.constraints, &u, delta, rho) {
            Ok(qp) => qp,
            Err(e) => {
                // Keep the best design so far; the feasibility check below reports it.
                eprintln!("sqp: iteration {it}: {e}; stopping");
                break;
            }
        };
        lambda.clone_from(&qp.lambda);
        let lmax = lambda.iter().cloned().fold(0.0, f64::max);
        mu = mu.max(1.5 * lmax + 1.0);
        let step_norm = qp.p.iter().map(|v| v.abs()).fold(0.0, f64::max);
        let worst = if m == 0 { 0.0 } else { ev.worst() };
        if step_norm < opts.tolerance && worst <= FEAS_TOL {
            converged = true;
            break;
        }
        // Backtracking on the l1 merit function.
        let phi0 = merit(ev.objective, fs, &ev.constraints, mu);
        let pbp: f64 = (0..n)
            .map(|i| (0..n).map(|j| qp.p[i] * b[i][j] * qp.p[j]).sum::<f64>())
            .sum();
        let lin_viol: f64 = ev.constraints.iter().map(|v| v.max(0.0)).sum::<f64>();
        let pred = -(gs.iter().zip(&qp.p).map(|(a, b)| a * b).sum::<f64>())
            + mu * (lin_viol - qp.elastic)
            - 0.0 * pbp;
        let mut alpha = 1.0;
        let mut accepted = None;
        for _ in 0..10 {
            let un: Vec<f64> = (0..n)
                .map(|i| (u[i] + alpha * qp.p[i]).clamp(0.0, 1.0))
                .collect();
            let en = sc.eval(&un);
            let phi = merit(en.objective, fs, &en.constraints, mu);
            if phi.is_finite() && phi <= phi0 - 1e-4 * alpha * pred.max(0.0) {
                accepted = Some((un, en));
                break;
            }
            alpha *= 0.5;
        }
        let Some((un, en)) = accepted else {
            // No decrease: shrink the trust region, restart the Hessian.
            delta *= 0.25;
            for (i, row) in b.iter_mut().enumerate() {
                for (j, v) in row.iter_mut().enumerate() {
                    *v = if i == j { 1.0 } else { 0.0 };
                }
            }
            if delta < opts.tolerance {
                converged = worst <= FEAS_TOL;
                break;
            }
            continue;
        };
        if alpha == 1.0 && step_norm >= 0.99 * delta {
            delta = (2.0 * delta).min(1.0);
        } else if alpha < 0.3 {
            delta = (0.5 * delta).max(opts.tolerance);
        }
        let (gn, jn) = sc.gradients(&un, &en, opts);
        // Damped BFGS on the gradient of the Lagrangian (scaled objective).
        let s: Vec<f64> = (0..n).map(|i| un[i] - u[i]).collect();
        let lag = |g: &[f64], j: &[Vec<f64>], i: usize| -> f64 {
            g[i] / fs + (0..m).map(|k| lambda[k] * j[k][i]).sum::<f64>()
        };
        let y: Vec<f64> = (0..n)
            .map(|i| lag(&gn, &jn, i) - lag(&grad, &jac, i))
            .collect();
        let bs: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| b[i][j] * s[j]).sum())
            .collect();
        let sbs: f64 = s.iter().zip(&bs).map(|(a, b)| a * b).sum();
        let sy: f64 = s.iter().zip(&y).map(|(a, b)| a * b).sum();
        if sbs > 1e-16 {
            let theta = if sy >= 0.2 * sbs {
                1.0
            } else {
                0.8 * sbs / (sbs - sy)
            };
            let r: Vec<f64> = (0..n)
                .map(|i| theta * y[i] + (1.0 - theta) * bs[i])
                .collect();
            let sr: f64 = s.iter().zip(&r).map(|(a, b)| a * b).sum();
            if sr > 1e-16 {
                for i in 0..n {
                    for j in 0..n {
                        b[i][j] += r[i] * r[j] / sr - bs[i] * bs[j] / sbs;
                    }
                }
            }
        }
        u = un;
        ev = en;
        grad = gn;
        jac = jn;
        let rec = record(it, &u, &ev, &sc);
        progress("sqp", &rec);
        history.push(rec);
        let moved = s.iter().map(|v| v.abs()).fold(0.0, f64::max);
        if moved < opts.tolerance && ev.worst().max(0.0) <= FEAS_TOL {
            converged = true;
            break;
        }
    }
    let info = problem.constraint_info();
    check_feasible("sqp", &info, &ev)?;
    let x = sc.x_of(&u);
    Ok(OptimResult {
        solver: "sqp".into(),
        variables: problem.variable_names(),
        active_bounds: active_bounds(problem, &x),
        x,
        objective_name: problem.objective_name(),
        objective: ev.objective,
        constraints: constraint_reports(&info, &ev, Some(&lambda), fs),
        iterations,
        evaluations: sc.count.load(Ordering::Relaxed),
        converged,
        wall_time_s: t0.elapsed().as_secs_f64(),
        history,
    })
}
