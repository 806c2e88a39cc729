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

use super::problem::{DesignProblem, Evaluation, UnitBox};
use super::result::{finish, IterRecord, OptimResult, SolverKind, SolverRun, StopReason, FEAS_TOL};
use super::spec::SolverSection;
use super::Progress;
use crate::error::{Error, Result};
use crate::qp::Pattern;
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// SQP settings (the defaults are [`SolverSection`]'s).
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

/// Initial trust-region radius in u.
const TRUST_RADIUS: f64 = 0.3;

impl From<&SolverSection> for SqpOptions {
    fn from(s: &SolverSection) -> Self {
        SqpOptions {
            max_iterations: s.max_iterations,
            central_differences: s.central_differences,
            fd_step: s.fd_step,
            tolerance: s.tolerance,
            trust_radius: TRUST_RADIUS,
        }
    }
}

impl Default for SqpOptions {
    fn default() -> Self {
        SqpOptions::from(&SolverSection::default())
    }
}

/// The problem in the unit box, counting evaluations.
struct Scaled<'a> {
    p: &'a dyn DesignProblem,
    unit: UnitBox,
    count: AtomicUsize,
}

impl Scaled<'_> {
    fn x_of(&self, u: &[f64]) -> Vec<f64> {
        self.unit.x_of(u)
    }
    fn eval(&self, u: &[f64]) -> Evaluation {
        self.count.fetch_add(1, Ordering::Relaxed);
        self.p.evaluate(&self.x_of(u))
    }
    /// Gradient of the objective and Jacobian rows of the constraints (in u).
    fn gradients(
        &self,
        u: &[f64],
        at: &Evaluation,
        o: &SqpOptions,
    ) -> (DVector<f64>, DMatrix<f64>) {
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
        let mut grad = DVector::zeros(n);
        let mut jac = DMatrix::zeros(m, n);
        for (i, (ea, eb, d)) in evals.iter().enumerate() {
            grad[i] = (ea.objective - eb.objective) / d;
            for j in 0..m {
                jac[(j, i)] = (ea.constraints[j] - eb.constraints[j]) / d;
            }
        }
        (grad, jac)
    }

    /// Evaluate u and its derivatives.
    fn point(&self, u: Vec<f64>, ev: Evaluation, o: &SqpOptions) -> Point {
        let (grad, jac) = self.gradients(&u, &ev, o);
        Point { u, ev, grad, jac }
    }
}

/// A linearisation point: the design u, its evaluation, the objective gradient and the
/// constraint Jacobian (m x n), in u.
struct Point {
    u: Vec<f64>,
    ev: Evaluation,
    grad: DVector<f64>,
    jac: DMatrix<f64>,
}

impl Point {
    /// Largest g, 0 without constraints.
    fn worst(&self) -> f64 {
        if self.ev.constraints.is_empty() {
            0.0
        } else {
            self.ev.worst()
        }
    }
}

/// Solution of one QP subproblem.
struct QpStep {
    p: Vec<f64>,
    lambda: Vec<f64>,
    elastic: f64,
}

/// The QP subproblem at `pt` (scaled gradient `gs`, Hessian approximation `b`, trust radius
/// `delta`, elastic penalty `rho`); variables (p, t).
fn solve_qp(
    b: &DMatrix<f64>,
    gs: &DVector<f64>,
    pt: &Point,
    delta: f64,
    rho: f64,
) -> Result<QpStep> {
    let n = gs.len();
    let m = pt.ev.constraints.len();
    let nv = n + 1;
    // P: B, plus a tiny entry for t.
    let mut pmat = DMatrix::zeros(nv, nv);
    pmat.view_mut((0, 0), (n, n)).copy_from(b);
    pmat[(n, n)] = 1e-8;
    let mut q: Vec<f64> = gs.iter().copied().collect();
    q.push(rho);
    // Rows: m linearised, 1 for t >= 0, 2n for the step box.
    let rows = m + 1 + 2 * n;
    let mut amat = DMatrix::zeros(rows, nv);
    let mut rhs = vec![0.0; rows];
    for j in 0..m {
        amat.view_mut((j, 0), (1, n)).copy_from(&pt.jac.row(j));
        amat[(j, n)] = -1.0;
        rhs[j] = -pt.ev.constraints[j];
    }
    amat[(m, n)] = -1.0;
    for i in 0..n {
        let r = m + 1 + 2 * i;
        amat[(r, i)] = 1.0;
        rhs[r] = (1.0 - pt.u[i]).min(delta).max(0.0);
        amat[(r + 1, i)] = -1.0;
        rhs[r + 1] = pt.u[i].min(delta).max(0.0);
    }
    let sol = crate::qp::solve(
        "sqp QP subproblem",
        &pmat,
        Pattern::DenseBlock(n),
        &q,
        &amat,
        &rhs,
        None,
    )?;
    Ok(QpStep {
        p: sol.x[..n].to_vec(),
        lambda: sol.z[..m].iter().map(|z| z.max(0.0)).collect(),
        elastic: sol.x[n].max(0.0),
    })
}

fn merit(f: f64, fs: f64, g: &[f64], mu: f64) -> f64 {
    f / fs + mu * g.iter().map(|v| v.max(0.0)).sum::<f64>()
}

/// Damped (Powell) BFGS update of `b` with the step `s` and the change `y` of the gradient
/// of the Lagrangian (Nocedal and Wright, *Numerical Optimization*, 2nd ed., Procedure 18.2).
fn damped_bfgs(b: &mut DMatrix<f64>, s: &[f64], y: &[f64]) {
    let n = s.len();
    // B s, summed in index order.
    let bs: DVector<f64> =
        DVector::from_iterator(n, (0..n).map(|i| (0..n).map(|j| b[(i, j)] * s[j]).sum()));
    let sbs: f64 = s.iter().zip(bs.iter()).map(|(a, b)| a * b).sum();
    let sy: f64 = s.iter().zip(y).map(|(a, b)| a * b).sum();
    if sbs <= 1e-16 {
        return;
    }
    let theta = if sy >= 0.2 * sbs {
        1.0
    } else {
        0.8 * sbs / (sbs - sy)
    };
    let r: DVector<f64> =
        DVector::from_iterator(n, (0..n).map(|i| theta * y[i] + (1.0 - theta) * bs[i]));
    let sr: f64 = s.iter().zip(r.iter()).map(|(a, b)| a * b).sum();
    if sr > 1e-16 {
        *b += (&r * r.transpose()) / sr - (&bs * bs.transpose()) / sbs;
    }
}

/// The SQP's state between iterations.
struct Sqp<'a> {
    sc: &'a Scaled<'a>,
    opts: &'a SqpOptions,
    /// Objective scale f_s.
    fs: f64,
    pt: Point,
    /// Hessian approximation of the Lagrangian (scaled objective).
    b: DMatrix<f64>,
    /// Trust-region radius in u.
    delta: f64,
    /// Merit-function penalty.
    mu: f64,
    lambda: Vec<f64>,
    history: Vec<IterRecord>,
}

impl Sqp<'_> {
    fn record(&self, iteration: usize) -> IterRecord {
        IterRecord {
            iteration,
            x: self.sc.x_of(&self.pt.u),
            objective: self.pt.ev.objective,
            worst_constraint: self.pt.worst(),
            evaluations: self.sc.count.load(Ordering::Relaxed),
        }
    }

    /// Iterate until a stop; returns the reason and the iterations made.
    fn run(&mut self, progress: Progress<'_>) -> (StopReason, usize) {
        let r0 = self.record(0);
        progress("sqp", &r0);
        self.history.push(r0);
        for it in 1..=self.opts.max_iterations {
            if let Some(stop) = self.iteration(it, progress) {
                return (stop, it);
            }
        }
        (StopReason::MaxIterations, self.opts.max_iterations)
    }

    /// One iteration: QP step, line search, derivatives and BFGS at the new point.
    fn iteration(&mut self, it: usize, progress: Progress<'_>) -> Option<StopReason> {
        let (n, fs) = (self.pt.u.len(), self.fs);
        let gs = self.pt.grad.map(|v| v / fs);
        let rho = (100.0 * self.mu).clamp(1e3, 1e5);
        let qp = match solve_qp(&self.b, &gs, &self.pt, self.delta, rho) {
            Ok(qp) => qp,
            Err(e) => {
                // Keep the best design so far; the feasibility check reports it.
                eprintln!("sqp: iteration {it}: {e}; stopping");
                return Some(StopReason::SubproblemFailed);
            }
        };
        self.lambda.clone_from(&qp.lambda);
        let lmax = self.lambda.iter().cloned().fold(0.0, f64::max);
        self.mu = self.mu.max(1.5 * lmax + 1.0);
        let step_norm = qp.p.iter().map(|v| v.abs()).fold(0.0, f64::max);
        let worst = self.pt.worst();
        if step_norm < self.opts.tolerance && worst <= FEAS_TOL {
            return Some(StopReason::StepBelowTolerance);
        }
        let Some((un, en)) = self.line_search(&gs, &qp) else {
            // No decrease: shrink the trust region, restart the Hessian.
            self.delta *= 0.25;
            self.b = DMatrix::identity(n, n);
            return (self.delta < self.opts.tolerance).then_some(StopReason::TrustRegionCollapsed);
        };
        let (alpha, un) = un;
        if alpha == 1.0 && step_norm >= 0.99 * self.delta {
            self.delta = (2.0 * self.delta).min(1.0);
        } else if alpha < 0.3 {
            self.delta = (0.5 * self.delta).max(self.opts.tolerance);
        }
        let next = self.sc.point(un, en, self.opts);
        let s: Vec<f64> = (0..n).map(|i| next.u[i] - self.pt.u[i]).collect();
        let y: Vec<f64> = (0..n)
            .map(|i| self.lagrangian_gradient(&next, i) - self.lagrangian_gradient(&self.pt, i))
            .collect();
        damped_bfgs(&mut self.b, &s, &y);
        self.pt = next;
        let rec = self.record(it);
        progress("sqp", &rec);
        self.history.push(rec);
        let moved = s.iter().map(|v| v.abs()).fold(0.0, f64::max);
        (moved < self.opts.tolerance && self.pt.ev.worst().max(0.0) <= FEAS_TOL)
            .then_some(StopReason::StepBelowTolerance)
    }

    /// Component i of the gradient of the Lagrangian (scaled objective) at `pt`.
    fn lagrangian_gradient(&self, pt: &Point, i: usize) -> f64 {
        pt.grad[i] / self.fs
            + (0..self.lambda.len())
                .map(|k| self.lambda[k] * pt.jac[(k, i)])
                .sum::<f64>()
    }

    /// Backtracking on the l1 merit function along the QP step: the accepted step length
    /// and design, and its evaluation.
    fn line_search(&self, gs: &DVector<f64>, qp: &QpStep) -> Option<((f64, Vec<f64>), Evaluation)> {
        let (u, ev, mu) = (&self.pt.u, &self.pt.ev, self.mu);
        let phi0 = merit(ev.objective, self.fs, &ev.constraints, mu);
        let lin_viol: f64 = ev.constraints.iter().map(|v| v.max(0.0)).sum::<f64>();
        let pred =
            -(gs.iter().zip(&qp.p).map(|(a, b)| a * b).sum::<f64>()) + mu * (lin_viol - qp.elastic);
        let mut alpha = 1.0;
        for _ in 0..10 {
            let un: Vec<f64> = (0..u.len())
                .map(|i| (u[i] + alpha * qp.p[i]).clamp(0.0, 1.0))
                .collect();
            let en = self.sc.eval(&un);
            // A design whose run fails its physical checks is never accepted.
            let phi = match en.violation {
                None => merit(en.objective, self.fs, &en.constraints, mu),
                Some(_) => f64::INFINITY,
            };
            if phi.is_finite() && phi <= phi0 - 1e-4 * alpha * pred.max(0.0) {
                return Some(((alpha, un), en));
            }
            alpha *= 0.5;
        }
        None
    }
}

/// Run the SQP from `x0` (default: the problem's start).
pub fn solve(
    problem: &dyn DesignProblem,
    x0: Option<&[f64]>,
    opts: &SqpOptions,
    progress: Progress<'_>,
) -> Result<OptimResult> {
    let t0 = Instant::now();
    let n = problem.n();
    let sc = Scaled {
        p: problem,
        unit: UnitBox::of(problem),
        count: AtomicUsize::new(0),
    };
    let start = x0.map_or_else(|| problem.start(), |x| x.to_vec());
    let u = sc.unit.u_of(&start);
    let ev = sc.eval(&u);
    if !ev.objective.is_finite() {
        return Err(Error::model("sqp", "objective is not finite at the start"));
    }
    let fs = ev.objective.abs().max(1e-300);
    let m = ev.constraints.len();
    let mut state = Sqp {
        sc: &sc,
        opts,
        fs,
        pt: sc.point(u, ev, opts),
        b: DMatrix::identity(n, n),
        delta: opts.trust_radius,
        mu: 10.0,
        lambda: vec![0.0; m],
        history: Vec::new(),
    };
    let (stop, iterations) = state.run(progress);
    finish(
        problem,
        SolverRun {
            solver: SolverKind::Sqp,
            x: sc.x_of(&state.pt.u),
            eval: state.pt.ev,
            multipliers: Some(state.lambda),
            objective_scale: fs,
            iterations,
            evaluations: sc.count.load(Ordering::Relaxed),
            stop,
            started: t0,
            history: state.history,
        },
    )
}
