//! Logging episodes: as a causal problem's own SCM plays them (the action is whatever the
//! step's action site draws, the reflex: observational data, confounded where the SCM is), or
//! as a planner plays them in a world (the actions chosen from outside: interventional data).

use rand::RngExt;

use crate::causal::CausalStep;
use crate::error::{Error, Result};
use crate::learn::episodes::format::LogValue;
use crate::learn::episodes::log::{Actions, Episode, EpisodeEnd, LoggedStep};
use crate::pomdp::{
    BeliefUpdater, ParticleBelief, Planner, Pomdp, SimConfig, Termination, run_episode_with_history,
};
use crate::rng::{derive_seed, keys, stream};
use crate::value::Category;

/// What [`log_episodes`] records.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct LogConfig {
    /// The most steps of an episode (an episode still going then is logged as truncated).
    pub max_steps: usize,
    /// Whether each step's reward is logged (on by default).
    pub rewards: bool,
    /// Sites recorded as seen, on the episodes a survey covers (none by default).
    pub seen: Vec<String>,
    /// The share of episodes the survey covers (1 by default): each episode is covered with
    /// this probability.
    pub seen_share: f64,
    /// The seed: episode *i* is a function of it and *i* alone.
    pub seed: u64,
}

setters!(LogConfig {
    max_steps: usize,
    rewards: bool,
    seen: Vec<String>,
    seen_share: f64,
    seed: u64
});

impl Default for LogConfig {
    fn default() -> Self {
        LogConfig {
            max_steps: 100,
            rewards: true,
            seen: Vec::new(),
            seen_share: 1.0,
            seed: 0,
        }
    }
}

/// Episode `i` of the log `problem`'s step SCM writes as it plays itself from its initial
/// belief: at each step the SCM runs unintervened (its action site draws the logged action),
/// the observation and the reward are read from the run, and the episode stops at a terminal
/// state or after `cfg.max_steps`.
///
/// # Errors
/// The model's errors; [`Error::InvalidConfig`] for no steps or a share outside [0, 1];
/// [`Error::InvalidQuery`] for a problem without an initial belief, or a step with no
/// observation or reward.
pub fn log_episode<P>(problem: &P, i: u64, cfg: &LogConfig) -> Result<Episode<P::Action, P::Obs>>
where
    P: CausalStep,
    P::Obs: LogValue,
{
    if cfg.max_steps == 0 {
        return Err(Error::InvalidConfig {
            param: "max_steps",
            reason: "an episode needs at least one step".into(),
        });
    }
    if !(0.0..=1.0).contains(&cfg.seen_share) {
        return Err(Error::InvalidConfig {
            param: "seen_share",
            reason: format!("a share lies in [0, 1], got {}", cfg.seen_share),
        });
    }
    let seed = derive_seed(cfg.seed, keys::LOG_EPISODE, i);
    let initial = ParticleBelief::from_weighted(problem.initial().to_vec()).map_err(|e| {
        Error::InvalidQuery(format!(
            "the problem's initial belief cannot start logged episodes ({e}): give one with \
             `.initial_belief(..)`"
        ))
    })?;
    let mut rng = stream(seed, u64::MAX, 0);
    let surveyed = rng.random::<f64>() < cfg.seen_share;
    let mut state = initial.draw(&mut rng).clone();
    let mut steps = Vec::new();
    let mut end = EpisodeEnd::Truncated;
    for t in 0..cfg.max_steps {
        let model = problem.model(&state);
        let (next, trace) = crate::infer::trace(&model, derive_seed(seed, t as u64, 0))?;
        let action: P::Action = trace.value(problem.action_site())?;
        let captured = match problem.observation_site() {
            Some(z) => {
                let e = trace.get(z).ok_or_else(|| {
                    Error::InvalidQuery(format!(
                        "the step never visited the observation site `{z}`"
                    ))
                })?;
                Some(P::Obs::from_site_value(&e.value).ok_or_else(|| {
                    Error::InvalidQuery(format!(
                        "the observation site `{z}` took {}, which the problem's observation \
                         type cannot log",
                        e.value
                    ))
                })?)
            }
            None => None,
        };
        let obs = problem
            .observation(&state, action, &next, captured)
            .ok_or_else(|| Error::InvalidQuery("the step gave no observation".into()))?;
        let reward = if cfg.rewards {
            let r = match problem.reward_site() {
                Some(site) => Some(trace.value::<f64>(site)?),
                None => None,
            };
            Some(
                problem
                    .reward(&state, action, &next, r)
                    .ok_or_else(|| Error::InvalidQuery("the step gave no reward".into()))?,
            )
        } else {
            None
        };
        let mut step = LoggedStep::new(action, obs);
        step.reward = reward;
        if surveyed {
            for site in &cfg.seen {
                let e = trace.get(site).ok_or_else(|| {
                    Error::InvalidQuery(format!(
                        "the survey records site `{site}`, which step {t} never visited"
                    ))
                })?;
                step.seen
                    .insert(crate::effects::AddrKey::parse(site)?, e.value.clone());
            }
        }
        steps.push(step);
        if problem.is_terminal(&next) {
            end = EpisodeEnd::Terminal;
            break;
        }
        state = next;
    }
    Ok(Episode::new(steps, end))
}

/// Episodes `0..n` of [`log_episode`], in order (each a function of the seed and its number
/// alone, so a log of n episodes is the first n of a longer one).
///
/// # Errors
/// As [`log_episode`].
pub fn log_episodes<P>(
    problem: &P,
    n: u64,
    cfg: &LogConfig,
) -> impl Iterator<Item = Result<Episode<P::Action, P::Obs>>>
where
    P: CausalStep,
    P::Obs: LogValue,
{
    (0..n).map(move |i| log_episode(problem, i, cfg))
}

/// Logs the episode a planner plays in `world` (the true system: a causal problem's
/// interventional model, a robot's simulator) with seed `seed`, as
/// [`run_episode`](crate::pomdp::run_episode) plays it: its actions (as values of `A`, the
/// problem's action type, by index), observations and rewards. The planner chose the actions
/// from outside the SCM, so the episode is [`Actions::Intervened`]: the learner reads each as
/// do(A = a). It ends [`EpisodeEnd::Terminal`] when the world reached a terminal state, and
/// is truncated otherwise (the step limit, a depleted belief).
///
/// # Errors
/// As [`run_episode`](crate::pomdp::run_episode); [`Error::InvalidQuery`] for an action
/// index `A` has no value for.
pub fn log_planned_episode<A, W, P, Pl, U>(
    world: &W,
    model: &P,
    planner: &mut Pl,
    updater: &mut U,
    seed: u64,
    sim: &SimConfig,
) -> Result<Episode<A, W::Obs>>
where
    A: Category,
    W: Pomdp,
    P: Pomdp<Obs = W::Obs>,
    Pl: Planner<P>,
    U: BeliefUpdater<P>,
{
    let (result, history) = run_episode_with_history(world, model, planner, updater, seed, sim)?;
    let steps = history
        .steps
        .into_iter()
        .map(|(a, obs, r)| {
            let action = A::from_index(a).ok_or_else(|| {
                Error::InvalidQuery(format!(
                    "the planner took action {a}, which the action type {} has no value for",
                    A::TYPE_NAME
                ))
            })?;
            Ok(LoggedStep::new(action, obs).reward(r))
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(Episode {
        steps,
        end: if result.termination == Termination::Terminal {
            EpisodeEnd::Terminal
        } else {
            EpisodeEnd::Truncated
        },
        actions: Actions::Intervened,
    })
}
