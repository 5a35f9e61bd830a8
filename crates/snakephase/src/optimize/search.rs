//! The search: a scan of single-harmonic ellipses, then particle swarm
//! optimisation (argmin's `ParticleSwarm`) started from the best ellipse,
//! then a local refinement by a (1 + λ) evolution strategy with step-size
//! adaptation from the best few distinct feasible candidates.
//!
//! Every batch of candidates (the scan, the first population, each swarm
//! iteration) is simulated in parallel with rayon; the results are gathered
//! in candidate order and the swarm's random numbers come from a generator
//! seeded with [`SearchSettings::seed`], so a run is deterministic. The best
//! candidate over every batch is kept, so the result is never worse than the
//! best ellipse of the scan.

use std::f64::consts::TAU;
use std::sync::Mutex;

use argmin::core::{
    CostFunction, Error as ArgminError, Executor, PopulationState, SendAlias, SyncAlias,
};
use argmin::solver::particleswarm::{Particle, ParticleSwarm};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;

use super::objective::{DynamicProblem, Evaluation, KinematicProblem};
use super::{FourierGait, OptimizeError};

/// Phases φ of the starting scan α₁ = A cos t, α₂ = A cos(t + φ).
pub const SCAN_PHASES: usize = 24;

/// Search settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SearchSettings {
    /// Most simulations in all (scan, first population, swarm iterations).
    pub budget: usize,
    /// Seed of the swarm's random numbers.
    pub seed: u64,
    /// Particles of the swarm (≥ 2).
    pub particles: usize,
    /// Amplitudes of the scan: A = B·k/`scan_amplitudes`, k = 1 … (the
    /// largest is B). The kinematic scan crosses them with [`SCAN_PHASES`]
    /// phases and adds 2 × [`SCAN_PHASES`] offset ellipses; the dynamic
    /// scan uses `scan_amplitudes` × [`SCAN_PHASES`] amplitudes.
    pub scan_amplitudes: usize,
    /// Half-width of the scattered part of the first population around the
    /// best scan candidates, as a fraction of B; also the first step size
    /// σ of the local refinement.
    pub spread: f64,
    /// Share of the budget after the scan spent on the swarm (0 … 1); the
    /// rest goes to the local refinement.
    pub swarm_share: f64,
    /// Distinct feasible candidates the local refinement starts from.
    pub refine_seeds: usize,
    /// Offspring λ per generation of the (1 + λ) evolution strategy.
    pub offspring: usize,
}

impl Default for SearchSettings {
    /// Budget 1500, seed 0, 24 particles, 4 scan amplitudes, spread 0.05,
    /// swarm share 0.3, 3 refinement seeds, 8 offspring.
    fn default() -> Self {
        Self {
            budget: 1500,
            seed: 0,
            particles: 24,
            scan_amplitudes: 4,
            spread: 0.05,
            swarm_share: 0.3,
            refine_seeds: 3,
            offspring: 8,
        }
    }
}

/// Progress after a batch of simulations, for a progress bar.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// Batch number: 0 the scan, 1 the first population, then one per swarm
    /// iteration or refinement generation.
    pub iteration: usize,
    /// Simulations so far.
    pub evaluations: usize,
    /// The budget.
    pub budget: usize,
    /// Best value so far (penalised if nothing feasible yet).
    pub best: f64,
}

/// The part of the search a batch of simulations belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// The scan of single-harmonic ellipses.
    Scan,
    /// Particle swarm optimisation (its first population included).
    Swarm,
    /// The (1 + λ) evolution strategy's local refinement.
    Refine,
}

impl Stage {
    /// Lower-case name, as the log's `stage` column writes it.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Scan => "scan",
            Self::Swarm => "swarm",
            Self::Refine => "refine",
        }
    }
}

/// One line of the per-iteration log.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IterationLog {
    /// Batch number (see [`Progress::iteration`]).
    pub iteration: usize,
    /// The part of the search the batch belongs to.
    pub stage: Stage,
    /// Simulations so far.
    pub evaluations: usize,
    /// Best value so far.
    pub best: f64,
    /// Mean value of the batch's feasible candidates (the mean penalty if none).
    pub mean: f64,
    /// Feasible candidates in the batch.
    pub feasible: usize,
}

/// The outcome of an optimisation.
#[derive(Clone, Debug, PartialEq)]
pub struct OptimizeResult {
    /// The best gaits, one per commanded joint (within the bound).
    pub gaits: Vec<FourierGait>,
    /// Their evaluation.
    pub evaluation: Evaluation,
    /// The best single-harmonic gaits of the scan.
    pub start_gaits: Vec<FourierGait>,
    /// Their evaluation.
    pub start: Evaluation,
    /// `evaluation.value / start.value` where the start is feasible with a
    /// positive value.
    pub ratio: Option<f64>,
    /// One line per batch.
    pub log: Vec<IterationLog>,
    /// Simulations run (≤ the budget).
    pub evaluations: usize,
}

/// A problem as the search sees it: a parameter vector scored by simulation.
trait Scorer: Sync {
    /// The gaits of a parameter vector, within the bound.
    fn gaits(&self, params: &[f64]) -> Vec<FourierGait>;
    /// Simulates and scores the gaits.
    fn score(&self, gaits: &[FourierGait]) -> Evaluation;
    /// The scan's candidates.
    fn scan(&self, amplitudes: usize) -> Vec<Vec<f64>>;
    /// Length of a parameter vector.
    fn dim(&self) -> usize;
    /// B (rad).
    fn bound(&self) -> f64;
}

impl Scorer for KinematicProblem {
    fn gaits(&self, params: &[f64]) -> Vec<FourierGait> {
        KinematicProblem::gaits(self, params).to_vec()
    }
    fn score(&self, gaits: &[FourierGait]) -> Evaluation {
        match gaits {
            [a, b] => self.evaluate(&[a.clone(), b.clone()]),
            _ => Evaluation::infeasible(0.0),
        }
    }
    /// Centred ellipses α₁ = A cos t, α₂ = A cos(t + φ), then offset ones
    /// α₁ = ±B/2 + 0.45 B cos t, α₂ = ∓B/2 + 0.45 B cos(t + φ), which keep
    /// α₁ − α₂ of one sign (away from the singular set α₁ = α₂ of §4.1).
    fn scan(&self, amplitudes: usize) -> Vec<Vec<f64>> {
        let k = self.params_per_joint();
        let n = self.harmonics;
        let b = self.bound_rad;
        let mut out = Vec::new();
        let mut push = |a: f64, o: f64, phi: f64| {
            let mut p = vec![0.0; 2 * k];
            p[0] = o;
            p[1] = a;
            // A cos(t + φ) = A cos φ cos t − A sin φ sin t.
            p[k] = -o;
            p[k + 1] = a * phi.cos();
            p[k + 1 + n] = -a * phi.sin();
            out.push(p);
        };
        let phase = |ip: usize| TAU * ip as f64 / SCAN_PHASES as f64;
        for ia in 1..=amplitudes {
            for ip in 0..SCAN_PHASES {
                push(b * ia as f64 / amplitudes as f64, 0.0, phase(ip));
            }
        }
        for o in [0.5 * b, -0.5 * b] {
            for ip in 0..SCAN_PHASES {
                push(0.45 * b, o, phase(ip));
            }
        }
        out
    }
    fn dim(&self) -> usize {
        2 * self.params_per_joint()
    }
    fn bound(&self) -> f64 {
        self.bound_rad
    }
}

impl Scorer for DynamicProblem {
    fn gaits(&self, params: &[f64]) -> Vec<FourierGait> {
        vec![self.gait(params)]
    }
    fn score(&self, gaits: &[FourierGait]) -> Evaluation {
        match gaits {
            [g] => self.evaluate(g),
            _ => Evaluation::infeasible(0.0),
        }
    }
    /// One joint: the phase is a time shift, so only amplitudes are scanned
    /// (`amplitudes` × [`SCAN_PHASES`] of them, to match the kinematic count).
    fn scan(&self, amplitudes: usize) -> Vec<Vec<f64>> {
        let total = amplitudes * SCAN_PHASES;
        (1..=total)
            .map(|i| {
                let mut p = vec![0.0; self.dim()];
                p[1] = self.bound_rad * i as f64 / total as f64;
                p
            })
            .collect()
    }
    fn dim(&self) -> usize {
        2 * self.harmonics + 1
    }
    fn bound(&self) -> f64 {
        self.bound_rad
    }
}

/// The best candidate so far, every feasible candidate and the log.
#[derive(Default)]
struct Track {
    evaluations: usize,
    iteration: usize,
    best: Option<(Vec<FourierGait>, Evaluation)>,
    feasible: Vec<(Vec<f64>, f64)>,
    log: Vec<IterationLog>,
}

/// Whether `e` beats `b`: feasible first, then by value.
fn better(e: &Evaluation, b: &Evaluation) -> bool {
    (e.feasible, e.value) > (b.feasible, b.value)
}

/// Evaluates batches in parallel, keeps the best, reports progress; the
/// swarm's cost function (value negated: argmin minimises).
struct Engine<'a, S: Scorer> {
    scorer: &'a S,
    budget: usize,
    progress: &'a (dyn Fn(&Progress) + Sync),
    track: Mutex<Track>,
}

impl<S: Scorer> Engine<'_, S> {
    fn batch(&self, xs: &[&Vec<f64>], stage: Stage) -> Vec<Evaluation> {
        let runs: Vec<(Vec<FourierGait>, Evaluation)> = xs
            .par_iter()
            .map(|p| {
                let g = self.scorer.gaits(p);
                let e = self.scorer.score(&g);
                (g, e)
            })
            .collect();
        let mut t = match self.track.lock() {
            Ok(t) => t,
            Err(poisoned) => poisoned.into_inner(),
        };
        t.evaluations += runs.len();
        for ((g, e), p) in runs.iter().zip(xs) {
            if t.best.as_ref().is_none_or(|(_, b)| better(e, b)) {
                t.best = Some((g.clone(), *e));
            }
            if e.feasible {
                t.feasible.push(((*p).clone(), e.value));
            }
        }
        let feasible: Vec<f64> = runs
            .iter()
            .filter(|r| r.1.feasible)
            .map(|r| r.1.value)
            .collect();
        let mean = if feasible.is_empty() {
            runs.iter().map(|r| r.1.value).sum::<f64>() / runs.len().max(1) as f64
        } else {
            feasible.iter().sum::<f64>() / feasible.len() as f64
        };
        let best = t.best.as_ref().map_or(f64::NEG_INFINITY, |b| b.1.value);
        let line = IterationLog {
            iteration: t.iteration,
            stage,
            evaluations: t.evaluations,
            best,
            mean,
            feasible: feasible.len(),
        };
        t.log.push(line);
        t.iteration += 1;
        (self.progress)(&Progress {
            iteration: line.iteration,
            evaluations: line.evaluations,
            budget: self.budget,
            best,
        });
        runs.into_iter().map(|r| r.1).collect()
    }
}

/// The swarm's view of an [`Engine`].
struct Cost<'e, 'a, S: Scorer>(&'e Engine<'a, S>);

impl<S: Scorer> CostFunction for Cost<'_, '_, S> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, param: &Vec<f64>) -> Result<f64, ArgminError> {
        Ok(-self.0.batch(&[param], Stage::Swarm)[0].value)
    }

    fn bulk_cost<P>(&self, params: &[P]) -> Result<Vec<f64>, ArgminError>
    where
        P: std::borrow::Borrow<Vec<f64>> + SyncAlias,
        f64: SendAlias,
        Self: SyncAlias,
    {
        let xs: Vec<&Vec<f64>> = params.iter().map(std::borrow::Borrow::borrow).collect();
        Ok(self
            .0
            .batch(&xs, Stage::Swarm)
            .into_iter()
            .map(|e| -e.value)
            .collect())
    }
}

/// Optimises the two commanded joints' gaits of a kinematic problem.
///
/// # Errors
/// Validation errors of the problem or the settings,
/// [`OptimizeError::AllInfeasible`] when no simulated gait was feasible,
/// [`OptimizeError::Solver`] when the swarm fails.
pub fn optimize_kinematic(
    problem: &KinematicProblem,
    settings: &SearchSettings,
    progress: &(dyn Fn(&Progress) + Sync),
) -> Result<OptimizeResult, OptimizeError> {
    problem.validate()?;
    run_search(problem, settings, progress)
}

/// Optimises the commanded joint's gait of a dynamic problem.
///
/// # Errors
/// As [`optimize_kinematic`].
pub fn optimize_dynamic(
    problem: &DynamicProblem,
    settings: &SearchSettings,
    progress: &(dyn Fn(&Progress) + Sync),
) -> Result<OptimizeResult, OptimizeError> {
    problem.validate()?;
    run_search(problem, settings, progress)
}

/// Checks the settings other than the budget.
fn check_settings(settings: &SearchSettings) -> Result<(), OptimizeError> {
    let s = settings;
    if s.particles < 2 {
        return Err(OptimizeError::Parameter(format!(
            "the swarm needs at least 2 particles, got {}",
            s.particles
        )));
    }
    if s.scan_amplitudes == 0 || s.scan_amplitudes > 64 {
        return Err(OptimizeError::Parameter(format!(
            "scan amplitudes must be 1..=64, got {}",
            s.scan_amplitudes
        )));
    }
    if !(s.swarm_share.is_finite() && (0.0..=1.0).contains(&s.swarm_share)) {
        return Err(OptimizeError::Parameter(format!(
            "swarm share must be in [0, 1], got {}",
            s.swarm_share
        )));
    }
    if s.refine_seeds == 0 || s.offspring == 0 {
        return Err(OptimizeError::Parameter(
            "refinement needs at least one seed and one offspring".into(),
        ));
    }
    if !(s.spread.is_finite() && s.spread > 0.0 && s.spread <= 2.0) {
        return Err(OptimizeError::Parameter(format!(
            "spread must be in (0, 2], got {}",
            s.spread
        )));
    }
    Ok(())
}

/// Checks that the budget covers the scan and one population or generation.
fn check_budget(settings: &SearchSettings, scan: usize) -> Result<(), OptimizeError> {
    let min = scan + settings.particles.min(settings.offspring);
    if settings.budget < min {
        return Err(OptimizeError::Budget {
            got: settings.budget,
            min,
        });
    }
    Ok(())
}

fn run_search<S: Scorer>(
    scorer: &S,
    settings: &SearchSettings,
    progress: &(dyn Fn(&Progress) + Sync),
) -> Result<OptimizeResult, OptimizeError> {
    check_settings(settings)?;
    let engine = Engine {
        scorer,
        budget: settings.budget,
        progress,
        track: Mutex::new(Track::default()),
    };
    let scan = scorer.scan(settings.scan_amplitudes);
    check_budget(settings, scan.len())?;
    let scan_refs: Vec<&Vec<f64>> = scan.iter().collect();
    let scan_eval = engine.batch(&scan_refs, Stage::Scan);
    let (k0, start) = scan_eval
        .iter()
        .enumerate()
        .fold((0, scan_eval[0]), |acc, (k, e)| {
            if better(e, &acc.1) {
                (k, *e)
            } else {
                acc
            }
        });
    let start_gaits = scorer.gaits(&scan[k0]);
    let rest = settings.budget - scan.len();
    let swarm_budget = scan.len() + (rest as f64 * settings.swarm_share).round() as usize;
    swarm(&engine, settings, swarm_budget, &scan, &scan_eval)?;
    refine(&engine, settings);
    let t = engine
        .track
        .into_inner()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    let Some((gaits, evaluation)) = t.best.filter(|b| b.1.feasible) else {
        return Err(OptimizeError::AllInfeasible {
            evaluations: t.evaluations,
        });
    };
    let ratio = (start.feasible && start.value > 0.0).then(|| evaluation.value / start.value);
    Ok(OptimizeResult {
        gaits,
        evaluation,
        start_gaits,
        start,
        ratio,
        log: t.log,
        evaluations: t.evaluations,
    })
}

/// Runs the swarm until `budget` simulations in all. Its first population:
/// the best feasible scan candidates (`scan`, with evaluations `scan_eval`),
/// then points scattered uniformly within ±spread·B about them, in turn.
fn swarm<S: Scorer>(
    engine: &Engine<'_, S>,
    settings: &SearchSettings,
    budget: usize,
    scan: &[Vec<f64>],
    scan_eval: &[Evaluation],
) -> Result<(), OptimizeError> {
    let b = engine.scorer.bound();
    let dim = engine.scorer.dim();
    let used = engine.track.lock().map_or(0, |t| t.evaluations);
    if budget < used + 2 * settings.particles {
        return Ok(());
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(settings.seed);
    let half = settings.spread * b;
    let mut order: Vec<usize> = (0..scan.len()).collect();
    order.sort_by(|&x, &y| scan_eval[y].value.total_cmp(&scan_eval[x].value));
    let mut chosen: Vec<usize> = order
        .iter()
        .copied()
        .filter(|&k| scan_eval[k].feasible)
        .take(settings.particles)
        .collect();
    if chosen.is_empty() {
        chosen.push(order[0]);
    }
    let velocity = |rng: &mut Xoshiro256PlusPlus| -> Vec<f64> {
        (0..dim)
            .map(|_| 0.5 * rng.random_range(-half..half))
            .collect()
    };
    let mut particles: Vec<Particle<Vec<f64>, f64>> = Vec::with_capacity(settings.particles);
    for &k in &chosen {
        let v = velocity(&mut rng);
        particles.push(Particle::new(scan[k].clone(), -scan_eval[k].value, v));
    }
    let positions: Vec<Vec<f64>> = (chosen.len()..settings.particles)
        .map(|i| {
            let c = &scan[chosen[i % chosen.len()]];
            c.iter()
                .map(|v| (v + rng.random_range(-half..half)).clamp(-b, b))
                .collect()
        })
        .collect();
    if !positions.is_empty() {
        let refs: Vec<&Vec<f64>> = positions.iter().collect();
        let evals = engine.batch(&refs, Stage::Swarm);
        for (p, e) in positions.into_iter().zip(&evals) {
            let v = velocity(&mut rng);
            particles.push(Particle::new(p, -e.value, v));
        }
    }
    let used = engine.track.lock().map_or(0, |t| t.evaluations);
    let iters = (budget.saturating_sub(used) / settings.particles) as u64;
    if iters == 0 {
        return Ok(());
    }
    let solver = ParticleSwarm::new((vec![-b; dim], vec![b; dim]), settings.particles)
        .with_rng_generator(Xoshiro256PlusPlus::seed_from_u64(
            settings.seed ^ 0x9e37_79b9_7f4a_7c15,
        ));
    Executor::new(Cost(engine), solver)
        .configure(|s: PopulationState<Particle<Vec<f64>, f64>, f64>| {
            s.population(particles).max_iters(iters)
        })
        .run()
        .map_err(|e| OptimizeError::Solver(e.to_string()))?;
    Ok(())
}

/// Local refinement: a (1 + λ) evolution strategy from each of the best
/// [`SearchSettings::refine_seeds`] feasible candidates found so far (at
/// least spread·B apart in the max norm), sharing the remaining budget.
/// Offspring x + σ·z, z standard normal (Box–Muller on the seeded
/// generator), clamped to ±B; σ starts at spread·B, grows ×1.5 after a
/// generation that improves on the parent and shrinks ×0.7 after one that
/// does not, and the seed stops once σ < 10⁻⁴·B.
fn refine<S: Scorer>(engine: &Engine<'_, S>, settings: &SearchSettings) {
    let b = engine.scorer.bound();
    let seeds = {
        let t = match engine.track.lock() {
            Ok(t) => t,
            Err(p) => p.into_inner(),
        };
        let mut pool = t.feasible.clone();
        pool.sort_by(|x, y| y.1.total_cmp(&x.1));
        let mut seeds: Vec<(Vec<f64>, f64)> = Vec::new();
        for c in pool {
            let far = seeds.iter().all(|s| {
                s.0.iter()
                    .zip(&c.0)
                    .map(|(u, v)| (u - v).abs())
                    .fold(0.0, f64::max)
                    > settings.spread * b
            });
            if far {
                seeds.push(c);
            }
            if seeds.len() == settings.refine_seeds {
                break;
            }
        }
        seeds
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(settings.seed ^ 0x5851_f42d_4c95_7f2d);
    for (i, seed) in seeds.iter().enumerate() {
        let used = engine
            .track
            .lock()
            .map_or(settings.budget, |t| t.evaluations);
        let share = settings.budget.saturating_sub(used) / (seeds.len() - i);
        evolve(engine, settings, seed.clone(), used + share, &mut rng);
    }
}

/// One (1 + λ) evolution strategy run from `start` until `until`
/// simulations in all (see [`refine`]).
fn evolve<S: Scorer>(
    engine: &Engine<'_, S>,
    settings: &SearchSettings,
    start: (Vec<f64>, f64),
    until: usize,
    rng: &mut Xoshiro256PlusPlus,
) {
    let b = engine.scorer.bound();
    let (mut x, mut f) = start;
    let mut sigma = settings.spread * b;
    loop {
        let used = engine.track.lock().map_or(until, |t| t.evaluations);
        let lambda = settings.offspring.min(until.saturating_sub(used));
        if lambda == 0 || sigma < 1e-4 * b {
            return;
        }
        let kids: Vec<Vec<f64>> = (0..lambda)
            .map(|_| {
                x.iter()
                    .map(|v| (v + sigma * normal(rng)).clamp(-b, b))
                    .collect()
            })
            .collect();
        let refs: Vec<&Vec<f64>> = kids.iter().collect();
        let evals = engine.batch(&refs, Stage::Refine);
        let best = evals
            .iter()
            .enumerate()
            .filter(|(_, e)| e.feasible)
            .max_by(|p, q| p.1.value.total_cmp(&q.1.value));
        match best {
            Some((k, e)) if e.value > f => {
                x.clone_from(&kids[k]);
                f = e.value;
                sigma *= 1.5;
            }
            _ => sigma *= 0.7,
        }
    }
}

/// A standard normal deviate (Box–Muller).
fn normal(rng: &mut Xoshiro256PlusPlus) -> f64 {
    let u: f64 = rng.random_range(f64::EPSILON..1.0);
    let v: f64 = rng.random_range(0.0..1.0);
    (-2.0 * u.ln()).sqrt() * (TAU * v).cos()
}
