//! Many episodes in parallel, and their summary: [`evaluate`], [`evaluate_in`] and
//! [`evaluate_seeds`] run episodes on rayon's pool; [`Evaluation`] holds their records and
//! statistics.
//!
//! Episode `i` of an evaluation with seed `s` has seed `derive_seed(s, EPISODE, i)`, and each
//! episode's randomness comes from its own seed, so results are identical whatever the number
//! of threads (and the order in which episodes finish).

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

use crate::error::{ConfigError, Error, Result};
use crate::pomdp::belief::BeliefUpdater;
use crate::pomdp::episode::{EpisodeResult, SimConfig, Termination, run_episode};
use crate::pomdp::model::Pomdp;
use crate::pomdp::planning::Planner;
use crate::pomdp::stats::{Histogram, PairedDifference, mean_and_se};
use crate::rng::derive_seed;
use crate::rng::keys::EPISODE;

/// The most episodes one evaluation runs (10⁶): it keeps every episode's record (its actions
/// and, when asked, its states) until it ends. Run more in batches of seeds
/// ([`evaluate_seeds`]) and summarise them together with [`Evaluation::from_episodes`].
pub const MAX_EPISODES: usize = 1_000_000;

/// The most histogram bins an evaluation draws ([`EvalConfig::histogram_bins`]).
pub const MAX_HISTOGRAM_BINS: usize = 10_000;

/// The most bytes of episode records one run of [`evaluate_seeds`] (or [`evaluate`]) may keep
/// (2 GiB): `episodes × max_steps` actions of 8 bytes, and as many states when
/// [`SimConfig::record_states`] is on; beyond it the run is refused up front.
pub const MAX_RECORD_BYTES: usize = 1 << 31;

/// [`ConfigError`] unless `bins` is 1 to [`MAX_HISTOGRAM_BINS`].
fn check_bins(bins: usize) -> Result<(), ConfigError> {
    if bins == 0 || bins > MAX_HISTOGRAM_BINS {
        return Err(ConfigError {
            param: "histogram_bins",
            reason: format!("a histogram has 1 to {MAX_HISTOGRAM_BINS} bins, got {bins}"),
        });
    }
    Ok(())
}

impl EvalConfig {
    /// Checks the settings (they are public fields): every evaluation does before it runs
    /// (and then counts the recorded states' bytes too).
    ///
    /// # Errors
    /// [`ConfigError`] for fewer than 2 or more than [`MAX_EPISODES`] episodes, a histogram
    /// of 0 or more than [`MAX_HISTOGRAM_BINS`] bins, simulation settings that do not
    /// [`validate`](SimConfig::validate), or more than [`MAX_RECORD_BYTES`] of actions.
    ///
    /// ```
    /// use cardespot::pomdp::EvalConfig;
    /// assert!(EvalConfig::default().validate().is_ok());
    /// let e = EvalConfig::default().episodes(1).validate().unwrap_err();
    /// assert!(e.to_string().contains("at least 2 episodes"));
    /// ```
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_bins(self.histogram_bins)?;
        check_run(self.episodes, &self.sim, 0)
    }
}

/// [`ConfigError`] unless `episodes` episodes of `sim`, whose states take `state_bytes` each,
/// fit the limits.
fn check_run(episodes: usize, sim: &SimConfig, state_bytes: usize) -> Result<(), ConfigError> {
    check_episodes(episodes)?;
    sim.validate()?;
    let per_step = std::mem::size_of::<usize>() + if sim.record_states { state_bytes } else { 0 };
    let bytes = episodes
        .saturating_mul(sim.max_steps)
        .saturating_mul(per_step);
    if bytes > MAX_RECORD_BYTES {
        return Err(ConfigError {
            param: "episodes",
            reason: format!(
                "{episodes} episodes of up to {} steps would keep up to {bytes} bytes of \
                 records, more than {MAX_RECORD_BYTES} (`pomdp::MAX_RECORD_BYTES`): run fewer \
                 or shorter episodes, record no states, or run them in batches of seeds with \
                 `evaluate_seeds`",
                sim.max_steps
            ),
        });
    }
    Ok(())
}

/// [`ConfigError`] unless `n` is 2 to [`MAX_EPISODES`].
fn check_episodes(n: usize) -> Result<(), ConfigError> {
    check_two(n)?;
    if n > MAX_EPISODES {
        return Err(ConfigError {
            param: "episodes",
            reason: format!(
                "an evaluation runs 2 to {MAX_EPISODES} episodes, got {n}: run more in batches \
                 of seeds with `evaluate_seeds` and summarise them with \
                 `Evaluation::from_episodes`"
            ),
        });
    }
    Ok(())
}

/// [`ConfigError`] unless there are two episodes or more: a standard error needs two.
fn check_two(n: usize) -> Result<(), ConfigError> {
    if n < 2 {
        return Err(ConfigError {
            param: "episodes",
            reason: format!(
                "an evaluation's mean ± standard error needs at least 2 episodes, got {n}: run \
                 more, or run one episode with `run_episode`"
            ),
        });
    }
    Ok(())
}

/// How an evaluation runs.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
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

setters!(EvalConfig {
    episodes: usize,
    seed: u64,
    sim: SimConfig,
    progress: bool,
    histogram_bins: usize
});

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

/// The summary of an evaluation; `S` is the world's state type.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Evaluation<S> {
    /// Every episode, in seed order.
    pub episodes: Vec<EpisodeResult<S>>,
    /// Mean discounted return.
    pub mean: f64,
    /// Its standard error, sample std / √n (the C++ logger uses the population std); an
    /// evaluation has at least two episodes, so it is always finite.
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

impl<S> Evaluation<S> {
    /// Summarises episode records.
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] for fewer than two episodes (no standard error), or `bins`
    /// outside 1 to [`MAX_HISTOGRAM_BINS`]. Any number of episodes past that may be summarised
    /// (batches of [`evaluate_seeds`] together).
    pub fn from_episodes(episodes: Vec<EpisodeResult<S>>, bins: usize) -> Result<Self> {
        check_two(episodes.len())?;
        check_bins(bins)?;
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
    /// same order, or hold fewer than two episodes (their public `episodes` was emptied).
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
        check_two(d.len())?;
        let (mean, std_error) = mean_and_se(&d);
        Ok(PairedDifference {
            pairs: d.len(),
            mean,
            std_error,
        })
    }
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
///
/// ```
/// use cardespot::models::tiger::Tiger;
/// use cardespot::planner::{Budget, Pomcp, PomcpConfig};
/// use cardespot::pomdp::{EvalConfig, ExactUpdater, SimConfig, evaluate, evaluate_in};
///
/// let tiger = Tiger::default();
/// let config = PomcpConfig::default().budget(Budget::Trials(300));
/// let planner = Pomcp::for_model(&tiger, config)?;
/// let cfg = EvalConfig::default().episodes(40).sim(SimConfig::default().max_steps(20));
/// let planned = evaluate(&tiger, || planner.clone(), ExactUpdater::new, &cfg)?;
/// // A model whose sensor is worse than the world's plans for it, and is judged in the world.
/// let poor_ears = Tiger { accuracy: 0.6, ..Tiger::default() };
/// let mismatched = evaluate_in(&tiger, &poor_ears, || planner.clone(), ExactUpdater::new, &cfg)?;
/// let (lo, hi) = planned.ci95();
/// assert!(lo < planned.mean && planned.mean < hi);
/// // Same seeds, so the two can be compared pairwise.
/// let d = planned.paired_difference(&mismatched)?;
/// assert_eq!(d.pairs, 40);
/// assert!(d.std_error.is_finite());
/// # Ok::<(), cardespot::Error>(())
/// ```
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
    config.validate()?;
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
/// [`Error::InvalidConfig`] for fewer than 2 or more than [`MAX_EPISODES`] seeds, simulation
/// settings that do not [`validate`](SimConfig::validate), or records past
/// [`MAX_RECORD_BYTES`]; the first episode error in seed order.
///
/// ```
/// use cardespot::models::tiger::Tiger;
/// use cardespot::planner::{Budget, Pomcp, PomcpConfig};
/// use cardespot::pomdp::{Evaluation, ExactUpdater, SimConfig, evaluate_seeds};
/// use cardespot::progress::Quiet;
///
/// let tiger = Tiger::default();
/// let planner = Pomcp::for_model(&tiger, PomcpConfig::default().budget(Budget::Trials(200)))?;
/// let sim = SimConfig::default().max_steps(20);
/// // Two batches of seeds, then one summary: as one evaluation of all six.
/// let mut episodes = Vec::new();
/// for batch in [[1, 2, 3], [4, 5, 6]] {
///     let run = evaluate_seeds(&tiger, &tiger, || planner.clone(), ExactUpdater::new, &batch, &sim, &Quiet)?;
///     episodes.extend(run);
/// }
/// assert_eq!(episodes.iter().map(|e| e.seed).collect::<Vec<_>>(), [1, 2, 3, 4, 5, 6]);
/// let summary = Evaluation::from_episodes(episodes, 5)?;
/// assert_eq!(summary.histogram.counts.iter().sum::<usize>(), 6);
/// # Ok::<(), cardespot::Error>(())
/// ```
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
    check_run(seeds.len(), sim, std::mem::size_of::<W::State>())?;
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
