//! Episodes and their evaluation.
//!
//! An episode: the world draws a true start state, then at every step the planner searches
//! from the current belief, the world steps its true state with the chosen action (its own
//! random stream, independent of the planner's), and the belief is updated with the action
//! and the observation. [`evaluate`] runs many episodes in parallel with rayon.
//!
//! Every random number is a function of one seed: episode `i` of an evaluation with seed `s`
//! has seed `derive_seed(s, EPISODE, i)`, and within an episode the world, the planner and the
//! belief updater each get their own stream per step. So results are identical whatever the
//! number of threads (and the order in which episodes finish).

use std::fmt;
use std::time::Duration;

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::error::{Error, Result};
use crate::pomdp::belief::{BeliefUpdater, ParticleBelief};
use crate::pomdp::model::Pomdp;
use crate::pomdp::model::check_action;
use crate::pomdp::planning::Planner;
use crate::rng::{derive_seed, stable_hash, stream};

use crate::rng::keys::{EPISODE, HISTORY, PLANNER, UPDATER, WORLD_START, WORLD_STEP};

/// How the planner's seed of each step is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PlannerSeeds {
    /// A fresh seed per episode and step (the default): every episode samples its own
    /// scenarios.
    PerStep,
    /// A seed that is a function of `seed` and the action–observation history only: with a
    /// deterministic budget (trials) the planner is then one fixed policy over histories,
    /// whose value can be computed exactly on a finite model
    /// ([`exact::planner_value`](crate::pomdp::exact::planner_value)).
    PerHistory {
        /// The policy's seed.
        seed: u64,
    },
}

impl PlannerSeeds {
    /// The seed of the history that starts with the initial observation `obs0` (if any).
    pub fn start<O: std::hash::Hash>(&self, obs0: Option<&O>) -> u64 {
        match self {
            PlannerSeeds::PerStep => 0,
            PlannerSeeds::PerHistory { seed } => {
                derive_seed(*seed, HISTORY, obs0.map_or(0, |o| stable_hash(o) | 1))
            }
        }
    }

    /// The seed of the history `h` followed by action `a` and observation `obs`.
    pub fn extend<O: std::hash::Hash>(h: u64, a: usize, obs: &O) -> u64 {
        derive_seed(h ^ stable_hash(obs), HISTORY, a as u64)
    }
}

/// How an episode is simulated. The discount of the reported return is the world's
/// ([`Pomdp::discount`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// The most steps an episode may take (the C++ `--simlen`, default 90).
    pub max_steps: usize,
    /// How the planner is seeded (default [`PlannerSeeds::PerStep`]).
    pub planner_seeds: PlannerSeeds,
    /// Whether to record the world's states (`EpisodeResult::states`; off by default).
    pub record_states: bool,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            max_steps: 90,
            planner_seeds: PlannerSeeds::PerStep,
            record_states: false,
        }
    }
}

/// Why an episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Termination {
    /// The world reached a terminal state (Tag: tagged; RockSample: exited east).
    Terminal,
    /// The step limit was reached.
    MaxSteps,
    /// The planner's belief lost every particle ([`Error::BeliefDepleted`]): the planner's
    /// model cannot explain what the world showed it (or a particle filter had too few
    /// particles). The return so far is kept, so with negative rewards such episodes flatter
    /// the mean: read [`Evaluation::depleted`] beside it.
    BeliefDepleted,
}

/// The record of one episode; `S` is the world's state type.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeResult<S> {
    /// The episode's seed.
    pub seed: u64,
    /// Σ_t γ^t r_t.
    pub discounted_return: f64,
    /// Σ_t r_t.
    pub total_reward: f64,
    /// Steps taken.
    pub steps: usize,
    /// Why it ended.
    pub termination: Termination,
    /// Total planning time.
    pub planning_time: Duration,
    /// The longest single planning call.
    pub max_step_time: Duration,
    /// Total search trials.
    pub trials: u64,
    /// Total model steps of the planner's searches
    /// ([`PlanInfo::model_steps`](crate::pomdp::PlanInfo::model_steps)).
    pub model_steps: u64,
    /// The actions taken, in order.
    pub actions: Vec<usize>,
    /// The world's states, the start first and the last state reached last (only with
    /// [`SimConfig::record_states`]; empty otherwise).
    pub states: Vec<S>,
}

impl<S> EpisodeResult<S> {
    /// The same record with every recorded state mapped by `f`.
    pub fn map_states<T>(self, f: impl FnMut(S) -> T) -> EpisodeResult<T> {
        EpisodeResult {
            seed: self.seed,
            discounted_return: self.discounted_return,
            total_reward: self.total_reward,
            steps: self.steps,
            termination: self.termination,
            planning_time: self.planning_time,
            max_step_time: self.max_step_time,
            trials: self.trials,
            model_steps: self.model_steps,
            actions: self.actions,
            states: self.states.into_iter().map(f).collect(),
        }
    }
}

/// Runs one episode with seed `seed` in which `world` is the true system and the planner
/// plans with `model`.
///
/// The planner hears the episode's events as the [`Planner`] trait describes: `reset` first,
/// then `plan` and, after every step that does not end the episode, `observe`.
///
/// The world draws its start state and steps with its own streams; the planner sees only the
/// observations: its belief starts from `model.initial_belief()` (conditioned on the world's
/// initial observation, if any) and is updated by `updater` with the model's likelihoods
/// after every step. The world and the model may differ (a learned model, observational
/// semantics): only their actions and observations must be of the same kinds.
///
/// # Errors
/// Planner and model errors, an action out of range, a non-finite world reward, an invalid
/// initial belief, or a discount outside (0, 1]. A depleted belief is not an error: it ends
/// the episode with [`Termination::BeliefDepleted`].
pub fn run_episode<W, P, Pl, U>(
    world: &W,
    model: &P,
    planner: &mut Pl,
    updater: &mut U,
    seed: u64,
    config: &SimConfig,
) -> Result<EpisodeResult<W::State>>
where
    W: Pomdp,
    P: Pomdp<Obs = W::Obs>,
    Pl: Planner<P>,
    U: BeliefUpdater<P>,
{
    let discount = world.discount();
    if !(discount > 0.0 && discount <= 1.0) {
        return Err(Error::InvalidConfig {
            param: "discount",
            reason: format!("the world's discount must lie in (0, 1], got {discount}"),
        });
    }
    if world.num_actions() != model.num_actions() {
        return Err(Error::InvalidConfig {
            param: "model",
            reason: format!(
                "the world has {} actions but the planner's model has {}",
                world.num_actions(),
                model.num_actions()
            ),
        });
    }
    let mut belief = ParticleBelief::from_weighted(model.initial_belief())?;
    let mut state = world.initial_state(&mut stream(seed, WORLD_START, 0))?;
    let obs0 = world.initial_obs(&state);
    let mut history = config.planner_seeds.start(obs0.as_ref());
    let mut result = EpisodeResult {
        seed,
        discounted_return: 0.0,
        total_reward: 0.0,
        steps: 0,
        termination: Termination::MaxSteps,
        planning_time: Duration::ZERO,
        max_step_time: Duration::ZERO,
        trials: 0,
        model_steps: 0,
        actions: Vec::new(),
        states: Vec::new(),
    };
    if config.record_states {
        result.states.push(state.clone());
    }
    if let Some(o) = obs0
        && belief.retain(|s| model.initial_obs(s) == Some(o)).is_err()
    {
        // The planner's model cannot explain what the agent senses at the start.
        result.termination = Termination::BeliefDepleted;
        return Ok(result);
    }
    planner.reset();
    let mut disc = 1.0;
    for t in 0..config.max_steps {
        let plan_seed = match config.planner_seeds {
            PlannerSeeds::PerStep => derive_seed(seed, PLANNER, t as u64),
            PlannerSeeds::PerHistory { .. } => history,
        };
        let info = match planner.plan(model, &belief, plan_seed) {
            Ok(info) => info,
            // A planner that keeps its own belief lost it: as a depleted filter below.
            Err(Error::BeliefDepleted { .. }) => {
                result.termination = Termination::BeliefDepleted;
                break;
            }
            Err(e) => return Err(e),
        };
        check_action(world, info.action)?;
        result.planning_time += info.elapsed;
        result.max_step_time = result.max_step_time.max(info.elapsed);
        result.trials += info.trials;
        result.model_steps += info.model_steps;
        result.actions.push(info.action);
        let out = world.step(&state, info.action, &mut stream(seed, WORLD_STEP, t as u64))?;
        if !out.reward.is_finite() {
            return Err(Error::NonFiniteReward {
                action: info.action,
                depth: t,
                reward: out.reward,
            });
        }
        result.discounted_return += disc * out.reward;
        result.total_reward += out.reward;
        disc *= discount;
        result.steps = t + 1;
        if config.record_states {
            result.states.push(out.next.clone());
        }
        if out.terminal {
            result.termination = Termination::Terminal;
            break;
        }
        state = out.next;
        history = PlannerSeeds::extend(history, info.action, &out.obs);
        planner.observe(info.action, &out.obs);
        match updater.update(
            model,
            &mut belief,
            info.action,
            out.obs,
            t,
            &mut stream(seed, UPDATER, t as u64),
        ) {
            Ok(()) => {}
            Err(Error::BeliefDepleted { .. }) => {
                result.termination = Termination::BeliefDepleted;
                break;
            }
            Err(e) => return Err(e),
        }
    }
    Ok(result)
}

/// How an evaluation runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EvalConfig {
    /// The number of episodes.
    pub episodes: usize,
    /// The evaluation seed; episode `i` gets `derive_seed(seed, EPISODE, i)`.
    pub seed: u64,
    /// Episode settings.
    pub sim: SimConfig,
    /// Show a progress bar on stderr (only when stderr is a terminal).
    pub progress: bool,
    /// The number of histogram bins.
    pub histogram_bins: usize,
}

impl EvalConfig {
    /// The seed of episode `i`: `derive_seed(seed, EPISODE, i)`.
    pub fn episode_seed(&self, i: u64) -> u64 {
        derive_seed(self.seed, EPISODE, i)
    }
}

impl Default for EvalConfig {
    fn default() -> Self {
        Self {
            episodes: 100,
            seed: 0,
            sim: SimConfig::default(),
            progress: false,
            histogram_bins: 10,
        }
    }
}

/// A histogram of returns over equal-width bins.
#[derive(Debug, Clone, PartialEq)]
pub struct Histogram {
    /// The lower edge of the first bin.
    pub lo: f64,
    /// The upper edge of the last bin.
    pub hi: f64,
    /// Counts per bin.
    pub counts: Vec<usize>,
}

impl Histogram {
    /// Bins `values` into `bins` equal bins spanning their range.
    pub fn new(values: &[f64], bins: usize) -> Self {
        let bins = bins.max(1);
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mut counts = vec![0; bins];
        if values.is_empty() {
            return Self {
                lo: 0.0,
                hi: 0.0,
                counts,
            };
        }
        let width = (hi - lo) / bins as f64;
        // (v − lo) / width is finite and in [0, bins] (lo and hi are the finite extremes), so
        // the float-to-integer cast neither wraps nor loses a sign.
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        for &v in values {
            let k = if width > 0.0 {
                (((v - lo) / width) as usize).min(bins - 1)
            } else {
                0
            };
            counts[k] += 1;
        }
        Self { lo, hi, counts }
    }
}

impl fmt::Display for Histogram {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = self.counts.len();
        let width = (self.hi - self.lo) / n as f64;
        let max = self.counts.iter().copied().max().unwrap_or(0).max(1);
        for (k, &c) in self.counts.iter().enumerate() {
            let a = self.lo + width * k as f64;
            let bar = "#".repeat((c * 40).div_ceil(max));
            writeln!(f, "[{:>9.2}, {:>9.2}) {:>5} {}", a, a + width, c, bar)?;
        }
        Ok(())
    }
}

/// The summary of an evaluation; `S` is the world's state type.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation<S> {
    /// Every episode, in seed order.
    pub episodes: Vec<EpisodeResult<S>>,
    /// Mean discounted return.
    pub mean: f64,
    /// Its standard error, sample std / √n (the C++ logger uses the population std); infinite
    /// for a single episode, whose spread is unknown.
    pub std_error: f64,
    /// Episodes that reached a terminal state.
    pub terminated: usize,
    /// Episodes ended by a depleted belief: they stop early with the return so far, which
    /// the mean includes. A mean with depleted episodes is not the planner's value.
    pub depleted: usize,
    /// The histogram of discounted returns.
    pub histogram: Histogram,
    /// Mean steps per episode.
    pub mean_steps: f64,
    /// Mean planning time per step.
    pub time_per_step: Duration,
    /// The longest planning call of any step.
    pub max_step_time: Duration,
    /// Mean trials per step.
    pub trials_per_step: f64,
    /// Mean model steps of the planner per step
    /// ([`PlanInfo::model_steps`](crate::pomdp::PlanInfo::model_steps)).
    pub model_steps_per_step: f64,
}

/// The mean of paired differences of two evaluations over the same episode seeds (common
/// random numbers), with its standard error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairedDifference {
    /// Episodes paired.
    pub pairs: usize,
    /// Mean of (this − other).
    pub mean: f64,
    /// Its standard error (sample std of the differences / √n).
    pub std_error: f64,
}

impl PairedDifference {
    /// The 95% confidence interval of the mean difference (normal approximation).
    pub fn ci95(&self) -> (f64, f64) {
        (
            self.mean - 1.96 * self.std_error,
            self.mean + 1.96 * self.std_error,
        )
    }
}

impl<S> Evaluation<S> {
    /// Summarises episode records.
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] when there are no episodes.
    pub fn from_episodes(episodes: Vec<EpisodeResult<S>>, bins: usize) -> Result<Self> {
        if episodes.is_empty() {
            return Err(Error::InvalidConfig {
                param: "episodes",
                reason: "an evaluation needs at least one episode".into(),
            });
        }
        let n = episodes.len() as f64;
        let returns: Vec<f64> = episodes.iter().map(|e| e.discounted_return).collect();
        let (mean, std_error) = mean_and_se(&returns);
        let steps: usize = episodes.iter().map(|e| e.steps).sum();
        let time: Duration = episodes.iter().map(|e| e.planning_time).sum();
        let trials: u64 = episodes.iter().map(|e| e.trials).sum();
        let model_steps: u64 = episodes.iter().map(|e| e.model_steps).sum();
        let steps_f = steps.max(1) as f64;
        Ok(Self {
            mean,
            std_error,
            terminated: episodes
                .iter()
                .filter(|e| e.termination == Termination::Terminal)
                .count(),
            depleted: episodes
                .iter()
                .filter(|e| e.termination == Termination::BeliefDepleted)
                .count(),
            histogram: Histogram::new(&returns, bins),
            mean_steps: steps as f64 / n,
            time_per_step: time.div_f64(steps_f),
            max_step_time: episodes
                .iter()
                .map(|e| e.max_step_time)
                .max()
                .unwrap_or_default(),
            trials_per_step: trials as f64 / steps_f,
            model_steps_per_step: model_steps as f64 / steps_f,
            episodes,
        })
    }

    /// The same summary with every recorded world state mapped by `f` (a state's cell, its
    /// visible part).
    pub fn map_states<T>(self, mut f: impl FnMut(S) -> T) -> Evaluation<T> {
        Evaluation {
            episodes: self
                .episodes
                .into_iter()
                .map(|e| e.map_states(&mut f))
                .collect(),
            mean: self.mean,
            std_error: self.std_error,
            terminated: self.terminated,
            depleted: self.depleted,
            histogram: self.histogram,
            mean_steps: self.mean_steps,
            time_per_step: self.time_per_step,
            max_step_time: self.max_step_time,
            trials_per_step: self.trials_per_step,
            model_steps_per_step: self.model_steps_per_step,
        }
    }

    /// The same summary without the recorded world states (to put evaluations of different
    /// models side by side).
    pub fn without_states(self) -> Evaluation<()> {
        let mut e = self.map_states(|_| ());
        for ep in &mut e.episodes {
            ep.states.clear();
        }
        e
    }

    /// The 95% confidence interval of the mean (normal approximation).
    pub fn ci95(&self) -> (f64, f64) {
        (
            self.mean - 1.96 * self.std_error,
            self.mean + 1.96 * self.std_error,
        )
    }

    /// The discounted returns, in seed order.
    pub fn returns(&self) -> Vec<f64> {
        self.episodes.iter().map(|e| e.discounted_return).collect()
    }

    /// The paired difference `self − other` over episodes with the same seeds: with common
    /// random numbers (the same world streams for both planners) its standard error is much
    /// smaller than that of the difference of two independent means.
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] when the two evaluations did not run the same seeds in the
    /// same order.
    pub fn paired_difference<T>(&self, other: &Evaluation<T>) -> Result<PairedDifference> {
        let same = self.episodes.len() == other.episodes.len()
            && self
                .episodes
                .iter()
                .zip(&other.episodes)
                .all(|(a, b)| a.seed == b.seed);
        if !same {
            return Err(Error::InvalidConfig {
                param: "paired_difference",
                reason: "the two evaluations must run the same episode seeds in the same order \
                         (the same `EvalConfig` seed and episode count)"
                    .into(),
            });
        }
        let d: Vec<f64> = self
            .episodes
            .iter()
            .zip(&other.episodes)
            .map(|(a, b)| a.discounted_return - b.discounted_return)
            .collect();
        let (mean, std_error) = mean_and_se(&d);
        Ok(PairedDifference {
            pairs: d.len(),
            mean,
            std_error,
        })
    }
}

/// The mean and its standard error (infinite for fewer than two values).
fn mean_and_se(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n.max(1.0);
    if xs.len() < 2 {
        return (mean, f64::INFINITY);
    }
    let var = xs.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// Runs `config.episodes` episodes of `model` planning in itself (the world is the model) in
/// parallel and summarises them: [`evaluate_in`] with `world = model`.
///
/// # Errors
/// As [`evaluate_in`].
pub fn evaluate<P, Pl, U, FP, FU>(
    model: &P,
    make_planner: FP,
    make_updater: FU,
    config: &EvalConfig,
) -> Result<Evaluation<P::State>>
where
    P: Pomdp,
    Pl: Planner<P>,
    U: BeliefUpdater<P>,
    FP: Fn() -> Pl + Sync,
    FU: Fn() -> U + Sync,
{
    evaluate_in(model, model, make_planner, make_updater, config)
}

/// Runs `config.episodes` episodes in `world` with a planner of `model` (see
/// [`run_episode`]) in parallel on rayon's current pool, and summarises them. Episode `i` has
/// seed [`EvalConfig::episode_seed`]`(i)`, so two evaluations with the same configuration
/// meet the same world randomness episode by episode and can be compared pairwise
/// ([`Evaluation::paired_difference`]).
///
/// `make_planner` is called once per worker thread (see [`evaluate_seeds`]). A planner whose
/// constructor can fail is best built once, outside, with `?`, and copied: `|| planner.clone()`
/// ([`Despot`] is `Clone` when its bounds are).
///
/// [`Despot`]: crate::planner::Despot
///
/// # Errors
/// As [`evaluate_seeds`].
pub fn evaluate_in<W, P, Pl, U, FP, FU>(
    world: &W,
    model: &P,
    make_planner: FP,
    make_updater: FU,
    config: &EvalConfig,
) -> Result<Evaluation<W::State>>
where
    W: Pomdp,
    P: Pomdp<Obs = W::Obs>,
    Pl: Planner<P>,
    U: BeliefUpdater<P>,
    FP: Fn() -> Pl + Sync,
    FU: Fn() -> U + Sync,
{
    let seeds: Vec<u64> = (0..config.episodes as u64)
        .map(|i| config.episode_seed(i))
        .collect();
    let progress = crate::progress::terminal_or_quiet(config.progress, "");
    let episodes = evaluate_seeds(
        world,
        model,
        make_planner,
        make_updater,
        &seeds,
        &config.sim,
        &*progress,
    )?;
    Evaluation::from_episodes(episodes, config.histogram_bins)
}

/// Runs one episode per seed in `seeds` (see [`run_episode`]) in parallel on rayon's current
/// pool and returns them in seed order. Each worker thread builds one planner and one updater
/// with the factories; results do not depend on the thread count because each episode's
/// randomness comes from its own seed. `progress` hears of every finished episode (from the
/// worker threads, in any order): [`Quiet`](crate::progress::Quiet), a
/// [`TerminalBar`](crate::progress::TerminalBar), or the caller's own observer.
///
/// # Errors
/// [`Error::InvalidConfig`] for an empty seed list; the first episode error in seed order.
pub fn evaluate_seeds<W, P, Pl, U, FP, FU>(
    world: &W,
    model: &P,
    make_planner: FP,
    make_updater: FU,
    seeds: &[u64],
    sim: &SimConfig,
    progress: &dyn crate::progress::Progress,
) -> Result<Vec<EpisodeResult<W::State>>>
where
    W: Pomdp,
    P: Pomdp<Obs = W::Obs>,
    Pl: Planner<P>,
    U: BeliefUpdater<P>,
    FP: Fn() -> Pl + Sync,
    FU: Fn() -> U + Sync,
{
    if seeds.is_empty() {
        return Err(Error::InvalidConfig {
            param: "episodes",
            reason: "an evaluation needs at least one episode".into(),
        });
    }
    let n = seeds.len();
    progress.start(n as u64, "episodes");
    // One worker per thread, each with its own planner and updater, pulling episode indices
    // from a shared counter (so at most one planner per thread is alive: `map_init` may
    // build one per job split). Results go to their episode's slot, so the order and the
    // values do not depend on scheduling.
    let next = AtomicUsize::new(0);
    type Slot<S> = Mutex<Option<Result<EpisodeResult<S>>>>;
    let slots: Vec<Slot<W::State>> = (0..n).map(|_| Mutex::new(None)).collect();
    let workers = rayon::current_num_threads().clamp(1, n);
    rayon::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|_| {
                let mut planner = make_planner();
                let mut updater = make_updater();
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= n {
                        break;
                    }
                    let r = run_episode(world, model, &mut planner, &mut updater, seeds[i], sim);
                    *slots[i]
                        .lock()
                        .unwrap_or_else(std::sync::PoisonError::into_inner) = Some(r);
                    progress.advance(1, "");
                }
            });
        }
    });
    progress.finish();
    let mut out = Vec::with_capacity(n);
    for (i, m) in slots.into_iter().enumerate() {
        match m
            .into_inner()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
        {
            Some(r) => out.push(r?),
            None => {
                return Err(Error::InvalidQuery(format!(
                    "episode {i} was never run (a worker thread stopped early)"
                )));
            }
        }
    }
    Ok(out)
}
