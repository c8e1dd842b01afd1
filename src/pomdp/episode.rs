//! One episode: the world draws a true start state, then at every step the planner searches
//! from the current belief, the world steps its true state with the chosen action (its own
//! random stream, independent of the planner's), and the belief is updated with the action
//! and the observation.
//!
//! Every random number is a function of the episode's seed: the world, the planner and the
//! belief updater each get their own stream per step (`docs/streams.md`).

use std::time::Duration;

use crate::error::{ConfigError, Error, Result};
use crate::pomdp::belief::{BeliefUpdater, ParticleBelief};
use crate::pomdp::model::{Pomdp, check_action};
use crate::pomdp::planning::Planner;
use crate::rng::keys::{HISTORY, PLANNER, UPDATER, WORLD_START, WORLD_STEP};
use crate::rng::{derive_seed, stream};

/// The most steps one episode may take (10⁷): [`SimConfig::max_steps`] beyond it is refused,
/// so that every episode ends (its actions are recorded, 8 bytes a step).
pub const MAX_EPISODE_STEPS: usize = 10_000_000;

impl SimConfig {
    /// Checks the settings (they are public fields): [`run_episode`] does before it starts.
    ///
    /// # Errors
    /// [`ConfigError`] for `max_steps` outside 1 to [`MAX_EPISODE_STEPS`].
    ///
    /// ```
    /// use cardespot::pomdp::SimConfig;
    /// assert!(SimConfig::default().validate().is_ok());
    /// assert!(SimConfig::default().max_steps(0).validate().is_err());
    /// ```
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.max_steps == 0 || self.max_steps > MAX_EPISODE_STEPS {
            return Err(ConfigError {
                param: "max_steps",
                reason: format!(
                    "an episode takes 1 to {MAX_EPISODE_STEPS} steps \
                     (`pomdp::MAX_EPISODE_STEPS`), got {}",
                    self.max_steps
                ),
            });
        }
        Ok(())
    }
}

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
    pub fn start<O: crate::pomdp::ObsKey>(&self, obs0: Option<&O>) -> u64 {
        match self {
            PlannerSeeds::PerStep => 0,
            PlannerSeeds::PerHistory { seed } => {
                derive_seed(*seed, HISTORY, obs0.map_or(0, |o| o.obs_key() | 1))
            }
        }
    }

    /// The seed of the history `h` followed by action `a` and observation `obs`.
    pub fn extend<O: crate::pomdp::ObsKey>(h: u64, a: usize, obs: &O) -> u64 {
        derive_seed(h ^ obs.obs_key(), HISTORY, a as u64)
    }
}

/// How an episode is simulated. The discount of the reported return is the world's
/// ([`Pomdp::discount`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct SimConfig {
    /// The most steps an episode may take (the C++ `--simlen`, default 90).
    pub max_steps: usize,
    /// How the planner is seeded (default [`PlannerSeeds::PerStep`]).
    pub planner_seeds: PlannerSeeds,
    /// Whether to record the world's states (`EpisodeResult::states`; off by default).
    pub record_states: bool,
}

setters!(SimConfig {
    max_steps: usize,
    planner_seeds: PlannerSeeds,
    record_states: bool
});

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
    /// the mean: read [`Evaluation::depleted`](crate::pomdp::Evaluation::depleted) beside it.
    BeliefDepleted,
}

/// The record of one episode; `S` is the world's state type.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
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
/// initial belief, a discount outside (0, 1], a [`SimConfig`] that does not
/// [`validate`](SimConfig::validate), or a world and a model with different discounts or
/// numbers of actions. A depleted belief is not an error: it ends
/// the episode with [`Termination::BeliefDepleted`].
///
/// ```
/// use cardespot::models::tiger::Tiger;
/// use cardespot::planner::{Budget, Pomcp, PomcpConfig};
/// use cardespot::pomdp::{ExactUpdater, SimConfig, Termination, run_episode};
///
/// let tiger = Tiger::default();
/// let mut planner = Pomcp::for_model(&tiger, PomcpConfig::default().budget(Budget::Trials(500)))?;
/// let sim = SimConfig::default().max_steps(20).record_states(true);
/// let ep = run_episode(&tiger, &tiger, &mut planner, &mut ExactUpdater::new(), 7, &sim)?;
/// // It listens, then opens a door: the episode ends there, with the start state recorded.
/// assert_eq!(ep.termination, Termination::Terminal);
/// assert_eq!(ep.actions.len(), ep.steps);
/// assert_ne!(*ep.actions.last().unwrap(), Tiger::LISTEN);
/// assert_eq!(ep.states.len(), ep.steps + 1);
/// // The same seed, the same episode.
/// let again = run_episode(&tiger, &tiger, &mut planner, &mut ExactUpdater::new(), 7, &sim)?;
/// assert_eq!(again.actions, ep.actions);
/// # Ok::<(), cardespot::Error>(())
/// ```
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
    run_recorded(
        world,
        model,
        planner,
        updater,
        seed,
        config,
        &mut |_, _, _| {},
    )
}

/// What the agent saw of an episode, step by step: the action it took, the observation that
/// followed and the reward (the history a robot logs).
#[derive(Debug, Clone, PartialEq)]
pub struct History<O> {
    /// `(action, observation, reward)` per step, in order; the last step's observation is the
    /// world's even when the step ended the episode.
    pub steps: Vec<(usize, O, f64)>,
}

/// An episode's record and its [`History`].
pub type WithHistory<S, O> = (EpisodeResult<S>, History<O>);

/// [`run_episode`], also returning the episode's [`History`] (what a robot's log of it
/// holds): the same episode, step for step.
///
/// # Errors
/// As [`run_episode`].
pub fn run_episode_with_history<W, P, Pl, U>(
    world: &W,
    model: &P,
    planner: &mut Pl,
    updater: &mut U,
    seed: u64,
    config: &SimConfig,
) -> Result<WithHistory<W::State, W::Obs>>
where
    W: Pomdp,
    P: Pomdp<Obs = W::Obs>,
    Pl: Planner<P>,
    U: BeliefUpdater<P>,
{
    let mut steps = Vec::new();
    let result = run_recorded(
        world,
        model,
        planner,
        updater,
        seed,
        config,
        &mut |a, o, r| {
            steps.push((a, *o, r));
        },
    )?;
    Ok((result, History { steps }))
}

/// The episode of [`run_episode`], telling `on_step` each step's action, observation and
/// reward.
fn run_recorded<W, P, Pl, U>(
    world: &W,
    model: &P,
    planner: &mut Pl,
    updater: &mut U,
    seed: u64,
    config: &SimConfig,
    on_step: &mut dyn FnMut(usize, &W::Obs, f64),
) -> Result<EpisodeResult<W::State>>
where
    W: Pomdp,
    P: Pomdp<Obs = W::Obs>,
    Pl: Planner<P>,
    U: BeliefUpdater<P>,
{
    config.validate()?;
    let discount = world.discount();
    if !(discount > 0.0 && discount <= 1.0) {
        return Err(Error::InvalidConfig {
            param: "discount",
            reason: format!("the world's discount must lie in (0, 1], got {discount}"),
        });
    }
    let gap = (world.discount() - model.discount()).abs();
    if gap.is_nan() || gap > 1e-12 {
        return Err(Error::InvalidConfig {
            param: "model",
            reason: format!(
                "the world discounts by γ = {} but the planner's model by γ = {}: the planner \
                 would optimise another return than the one reported; give both the same \
                 discount",
                world.discount(),
                model.discount()
            ),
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
        on_step(info.action, &out.obs, out.reward);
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
