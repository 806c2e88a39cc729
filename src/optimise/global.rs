//! Global search: argmin's `ParticleSwarm` (seeded ChaCha8) on an exact-penalty function in the
//! normalised box, then `NelderMead` on the same penalty (bounds by clamping) to polish. Used
//! as a starting point for the SQP and as an independent check; reports [`OptimResult`].
//!
//! Penalty: f / f_s + P sum max(0, g_i) + P sum max(0, g_i)^2 with P = 1e3 (exact for
//! multipliers below P).

use super::problem::{DesignProblem, Evaluation, UnitBox};
use super::result::{finish, IterRecord, OptimResult, SolverKind, SolverRun, StopReason};
use super::spec::SolverSection;
use super::Progress;
use crate::error::{Error, Result};
use argmin::core::{CostFunction, Executor};
use argmin::solver::neldermead::NelderMead;
use argmin::solver::particleswarm::ParticleSwarm;
use rand::SeedableRng;
use std::sync::Mutex;
use std::time::Instant;

/// Swarm settings (the defaults are [`SolverSection`]'s).
#[derive(Debug, Clone, Copy)]
pub struct SwarmOptions {
    pub particles: usize,
    pub iterations: u64,
    pub seed: u64,
    /// Nelder-Mead polish iterations (0: none).
    pub polish_iterations: u64,
}

impl From<&SolverSection> for SwarmOptions {
    fn from(s: &SolverSection) -> Self {
        SwarmOptions {
            particles: s.particles,
            iterations: s.swarm_iterations,
            seed: s.seed,
            polish_iterations: s.polish_iterations,
        }
    }
}

impl Default for SwarmOptions {
    fn default() -> Self {
        SwarmOptions::from(&SolverSection::default())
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
    unit: UnitBox,
    fs: f64,
    best: &'a Mutex<Best>,
    /// Record the best every this many evaluations (one swarm iteration).
    every: usize,
    progress: Progress<'a>,
    label: &'static str,
}

impl PenaltyCost<'_> {
    fn x_of(&self, u: &[f64]) -> Vec<f64> {
        self.unit.x_of(u)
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
        if !phi.is_finite() || e.violation.is_some() {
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
    let unit = UnitBox::of(problem);
    let n = problem.n();
    let start = problem.start();
    let e0 = problem.evaluate(&start);
    let fs = e0.objective.abs().max(1e-300);
    let u0 = unit.u_of(&start);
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
        unit: unit.clone(),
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
    Executor::new(make(particles, "swarm"), pso)
        .configure(|s| s.max_iters(opts.iterations))
        .run()
        .map_err(|e| Error::failed("swarm", "particle swarm failed", e))?;
    if opts.polish_iterations > 0 {
        let ub = cost.best.lock().expect("best lock").u.clone();
        polish(make(particles, "swarm+nm"), ub, opts.polish_iterations)?;
    }
    let final_rec = record(0, &cost);
    let mut b = cost.best.lock().expect("best lock");
    let mut history = std::mem::take(&mut b.history);
    history.push(IterRecord {
        iteration: history.len() + 1,
        ..final_rec
    });
    finish(
        problem,
        SolverRun {
            solver: SolverKind::Swarm,
            x: cost.x_of(&b.u),
            eval: b.eval.clone().unwrap_or(e0),
            multipliers: None,
            objective_scale: fs,
            iterations: history.last().map_or(0, |h| h.iteration),
            evaluations: b.count,
            stop: StopReason::BudgetUsed,
            started: t0,
            history,
        },
    )
}

/// Nelder-Mead on the penalty from a simplex around `ub` (steps of 0.05 inwards).
fn polish(cost: PenaltyCost<'_>, ub: Vec<f64>, iterations: u64) -> Result<()> {
    let mut simplex = vec![ub.clone()];
    for i in 0..ub.len() {
        let mut v = ub.clone();
        v[i] = if v[i] > 0.5 { v[i] - 0.05 } else { v[i] + 0.05 };
        simplex.push(v);
    }
    let nm = NelderMead::new(simplex)
        .with_sd_tolerance(1e-12)
        .map_err(|e| Error::failed("swarm", "Nelder-Mead set-up", e))?;
    Executor::new(cost, nm)
        .configure(|s| s.max_iters(iterations))
        .run()
        .map_err(|e| Error::failed("swarm", "Nelder-Mead polish failed", e))?;
    Ok(())
}
