//! Global search: argmin's `ParticleSwarm` (seeded ChaCha8) on an exact-penalty function in the
//! normalised box, then `NelderMead` on the same penalty (bounds by clamping) to polish. Used
//! as a starting point for the SQP and as an independent check; reports [`OptimResult`].
//!
//! Penalty: f / f_s + P sum max(0, g_i) + P sum max(0, g_i)^2 with P = 1e3 (exact for
//! multipliers below P).

use super::problem::{DesignProblem, Evaluation};
use super::result::{active_bounds, check_feasible, constraint_reports, IterRecord, OptimResult};
use super::Progress;
use crate::error::{Error, Result};
use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use argmin::solver::particleswarm::ParticleSwarm;
use rand::SeedableRng;
use std::sync::Mutex;
use std::time::Instant;

/// Swarm settings.
#[derive(Debug, Clone, Copy)]
pub struct SwarmOptions {
    pub particles: usize,
    pub iterations: u64,
    pub seed: u64,
    /// Nelder-Mead polish iterations (0: none).
    pub polish_iterations: u64,
}

impl Default for SwarmOptions {
    fn default() -> Self {
        SwarmOptions {
            particles: 16,
            iterations: 30,
            seed: 0,
            polish_iterations: 200,
        }
    }
}

const PENALTY: f64 = 1e3;

struct Best {
    u: Vec<f64>,
    phi: f64,
    eval: Option<Evaluation>,
    count: usize,
    history: Vec<IterRecord>,
}

struct PenaltyCost<'a> {
    p: &'a dyn DesignProblem,
    lo: Vec<f64>,
    hi: Vec<f64>,
    fs: f64,
    best: &'a Mutex<Best>,
    /// Record the best every this many evaluations (one swarm iteration).
    every: usize,
    progress: Progress<'a>,
    label: &'static str,
}

impl PenaltyCost<'_> {
    fn x_of(&self, u: &[f64]) -> Vec<f64> {
        u.iter()
            .enumerate()
            .map(|(i, ui)| self.lo[i] + ui.clamp(0.0, 1.0) * (self.hi[i] - self.lo[i]))
            .collect()
    }
}

impl CostFunction for PenaltyCost<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, u: &Vec<f64>) -> std::result::Result<f64, argmin::core::Error> {
        let uc: Vec<f64> = u.iter().map(|v| v.clamp(0.0, 1.0)).collect();
        let e = self.p.evaluate(&self.x_of(&uc));
        let viol: f64 = e.constraints.iter().map(|g| g.max(0.0)).sum();
        let viol2: f64 = e.constraints.iter().map(|g| g.max(0.0).powi(2)).sum();
        // Points outside the box (Nelder-Mead) pay for the distance.
        let out: f64 = u.iter().zip(&uc).map(|(a, b)| (a - b).abs()).sum();
        let mut phi = e.objective / self.fs + PENALTY * (viol + viol2 + out);
        if !phi.is_finite() {
            phi = f64::MAX;
        }
        let mut b = self.best.lock().expect("best lock");
        b.count += 1;
        if phi < b.phi {
            b.phi = phi;
            b.u = uc;
            b.eval = Some(e);
        }
        if b.count.is_multiple_of(self.every) {
            let ev = b.eval.as_ref().expect("an evaluation exists");
            let rec = IterRecord {
                iteration: b.history.len() + 1,
                x: self.x_of(&b.u),
                objective: ev.objective,
                worst_constraint: if ev.constraints.is_empty() {
                    0.0
                } else {
                    ev.worst()
                },
                evaluations: b.count,
            };
            (self.progress)(self.label, &rec);
            b.history.push(rec);
        }
        Ok(phi)
    }
}

/// Run the swarm (and the polish).
pub fn solve(
    problem: &dyn DesignProblem,
    opts: &SwarmOptions,
    progress: Progress<'_>,
) -> Result<OptimResult> {
    let t0 = Instant::now();
    let (lo, hi) = problem.bounds();
    let n = problem.n();
    let start = problem.start();
    let e0 = problem.evaluate(&start);
    let fs = e0.objective.abs().max(1e-300);
    let u0: Vec<f64> = (0..n)
        .map(|i| ((start[i] - lo[i]) / (hi[i] - lo[i])).clamp(0.0, 1.0))
        .collect();
    let best = Mutex::new(Best {
        u: u0.clone(),
        phi: f64::INFINITY,
        eval: None,
        count: 1,
        history: Vec::new(),
    });
    let particles = opts.particles.max(2);
    let make = |every: usize, label: &'static str| PenaltyCost {
        p: problem,
        lo: lo.clone(),
        hi: hi.clone(),
        fs,
        best: &best,
        every,
        progress,
        label,
    };
    let cost = make(usize::MAX, "swarm");
    let record = |it: usize, cost: &PenaltyCost| -> IterRecord {
        let b = cost.best.lock().expect("best lock");
        let e = b.eval.as_ref();
        IterRecord {
            iteration: it,
            x: cost.x_of(&b.u),
            objective: e.map_or(f64::NAN, |e| e.objective),
            worst_constraint: e.map_or(f64::NAN, |e| {
                if e.constraints.is_empty() {
                    0.0
                } else {
                    e.worst()
                }
            }),
            evaluations: b.count,
        }
    };
    let rng = rand_chacha::ChaCha8Rng::seed_from_u64(opts.seed);
    let pso = ParticleSwarm::new((vec![0.0; n], vec![1.0; n]), particles).with_rng_generator(rng);
    let res = Executor::new(make(particles, "swarm"), pso)
        .configure(|s| s.max_iters(opts.iterations))
        .run()
        .map_err(|e| Error::model("swarm", format!("particle swarm failed: {e}")))?;
    let _swarm_iters = res.state().get_iter() as usize;
    if opts.polish_iterations > 0 {
        let ub = cost.best.lock().expect("best lock").u.clone();
        let mut simplex = vec![ub.clone()];
        for i in 0..n {
            let mut v = ub.clone();
            v[i] = if v[i] > 0.5 { v[i] - 0.05 } else { v[i] + 0.05 };
            simplex.push(v);
        }
        let nm = NelderMead::new(simplex)
            .with_sd_tolerance(1e-12)
            .map_err(|e| Error::model("swarm", format!("Nelder-Mead: {e}")))?;
        Executor::new(make(particles, "swarm+nm"), nm)
            .configure(|s| s.max_iters(opts.polish_iterations))
            .run()
            .map_err(|e| Error::model("swarm", format!("Nelder-Mead polish failed: {e}")))?;
    }
    let final_rec = record(0, &cost);
    let mut b = cost.best.lock().expect("best lock");
    let mut history = std::mem::take(&mut b.history);
    history.push(IterRecord {
        iteration: history.len() + 1,
        ..final_rec
    });
    let ev = b.eval.clone().unwrap_or(e0);
    let info = problem.constraint_info();
    check_feasible("swarm", &info, &ev)?;
    let x = cost.x_of(&b.u);
    Ok(OptimResult {
        solver: "swarm".into(),
        variables: problem.variable_names(),
        active_bounds: active_bounds(problem, &x),
        x,
        objective_name: problem.objective_name(),
        objective: ev.objective,
        constraints: constraint_reports(&info, &ev, None, fs),
        iterations: history.last().map_or(0, |h| h.iteration),
        evaluations: b.count,
        converged: true,
        wall_time_s: t0.elapsed().as_secs_f64(),
        history,
    })
}
