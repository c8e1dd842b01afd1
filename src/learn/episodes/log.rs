//! The episode log: what a robot records (the action it took, the reading that followed, the
//! reward, and any other site it happened to see), kept grouped so that a large log costs what
//! its distinct episodes cost.

use std::hash::Hash;

use ahash::AHashMap;

use crate::effects::Assignment;
use crate::error::{Error, Result};

/// How a logged episode ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EpisodeEnd {
    /// The last step reached a terminal state (the problem's `.terminal(..)` rule holds there,
    /// and at no earlier step).
    Terminal,
    /// The log stops before a terminal state (a step limit, a robot switched off): no step's
    /// successor is terminal.
    Truncated,
}

/// Where a logged episode's actions came from, which decides what they say.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Actions {
    /// The step's own action site drew them (the logging policy is the SCM's reflex): the log
    /// is observational, and an action is evidence about whatever drove it (a confounder).
    #[default]
    Observed,
    /// They were chosen from outside the SCM (a planner, an experimenter): each is
    /// do(A = a), cut from the reflex, evidence of nothing but itself.
    Intervened,
}

/// One logged step: the action taken, the reading that followed, the reward if it was logged,
/// and any other site of the step that was seen (a survey sensor, a state component).
///
/// `A` and `O` are the problem's action and observation types.
#[derive(Clone, Debug, PartialEq)]
pub struct LoggedStep<A, O> {
    /// The action taken.
    pub action: A,
    /// The observation that followed.
    pub obs: O,
    /// The reward, when the log has it (it is then evidence: a step whose reward differs is
    /// impossible).
    pub reward: Option<f64>,
    /// Other sites of the step seen at this step, by address (`"flare"`): evidence too.
    pub seen: Assignment,
}

impl<A, O> LoggedStep<A, O> {
    /// A step with its action and observation only.
    pub fn new(action: A, obs: O) -> Self {
        LoggedStep {
            action,
            obs,
            reward: None,
            seen: Assignment::new(),
        }
    }

    /// The same step with its reward logged.
    pub fn reward(mut self, r: f64) -> Self {
        self.reward = Some(r);
        self
    }

    /// The same step with site `addr` seen to take `value` (a survey sensor, a state
    /// component).
    ///
    /// # Errors
    /// [`Error::BadAddress`] when `addr` does not parse.
    pub fn seen(mut self, addr: &str, value: impl crate::value::IntoValue) -> Result<Self> {
        self.seen = self.seen.with(addr, value)?;
        Ok(self)
    }
}

/// One logged episode: its steps in order, how it ended, and where its actions came from.
#[derive(Clone, Debug, PartialEq)]
pub struct Episode<A, O> {
    /// The steps, the first from the initial belief.
    pub steps: Vec<LoggedStep<A, O>>,
    /// How it ended.
    pub end: EpisodeEnd,
    /// Where the actions came from.
    pub actions: Actions,
}

impl<A, O> Episode<A, O> {
    /// An episode whose actions the step's own action site drew ([`Actions::Observed`]).
    pub fn new(steps: Vec<LoggedStep<A, O>>, end: EpisodeEnd) -> Self {
        Episode {
            steps,
            end,
            actions: Actions::Observed,
        }
    }
}

/// A distinct logged step, with whether its successor must be terminal.
#[derive(Clone, Debug)]
pub(crate) struct DistinctStep<A, O> {
    pub(crate) step: LoggedStep<A, O>,
    /// Whether the successor must be terminal (the last step of a terminal episode) or must not.
    pub(crate) ends: bool,
    /// Whether the action was chosen from outside (do), not drawn by the action site.
    pub(crate) intervened: bool,
    /// The first episode (in the order pushed) and step where it was seen, for messages.
    pub(crate) first_seen: (u64, usize),
}

/// A distinct episode: its steps as indices into the distinct steps, and how many times it was
/// logged.
#[derive(Clone, Debug)]
pub(crate) struct DistinctEpisode {
    pub(crate) steps: Vec<u32>,
    pub(crate) count: u64,
    /// The first time it was logged (its number in the order pushed), for messages.
    pub(crate) first: u64,
}

/// The most episodes one log holds (2⁴⁸): counts and indices stay exact far past it.
pub const MAX_EPISODES: u64 = 1 << 48;

/// A log of episodes of one problem, kept grouped: each distinct step is stored once, and each
/// distinct episode once with the number of times it was logged (10⁴ ward episodes of six
/// hours are a few thousand distinct ones). Push episodes one at a time (a reader streams them
/// from a file line by line: [`read_jsonl`](super::read_jsonl)); the raw log is never held.
///
/// ```
/// use cardespot::learn::episodes::{Episode, EpisodeEnd, EpisodeLog, LoggedStep};
///
/// let mut log = EpisodeLog::<bool, bool>::new();
/// let ep = Episode::new(
///     vec![LoggedStep::new(true, false), LoggedStep::new(false, true).reward(1.0)],
///     EpisodeEnd::Terminal,
/// );
/// log.push(&ep)?;
/// log.push(&ep)?;
/// assert_eq!((log.len(), log.distinct()), (2, 1));
/// # Ok::<(), cardespot::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct EpisodeLog<A, O> {
    pub(crate) steps: Vec<DistinctStep<A, O>>,
    step_index: AHashMap<String, u32>,
    pub(crate) episodes: Vec<DistinctEpisode>,
    episode_index: AHashMap<Vec<u32>, u32>,
    total: u64,
}

impl<A, O> Default for EpisodeLog<A, O> {
    fn default() -> Self {
        EpisodeLog {
            steps: Vec::new(),
            step_index: AHashMap::new(),
            episodes: Vec::new(),
            episode_index: AHashMap::new(),
            total: 0,
        }
    }
}

impl<A: Clone + std::fmt::Debug, O: Clone + std::fmt::Debug> EpisodeLog<A, O> {
    /// An empty log.
    pub fn new() -> Self {
        Self::default()
    }

    /// The number of episodes logged.
    pub fn len(&self) -> u64 {
        self.total
    }

    /// Whether no episode was logged.
    pub fn is_empty(&self) -> bool {
        self.total == 0
    }

    /// The number of distinct episodes.
    pub fn distinct(&self) -> usize {
        self.episodes.len()
    }

    /// The number of distinct steps (a step and whether it ended its episode).
    pub fn distinct_steps(&self) -> usize {
        self.steps.len()
    }

    /// Logs an episode.
    ///
    /// # Errors
    /// [`Error::InvalidQuery`] for an episode without steps (it carries no evidence), a reward
    /// that is not finite (both naming the episode by its number in the log), or a log past
    /// [`MAX_EPISODES`].
    pub fn push(&mut self, episode: &Episode<A, O>) -> Result<()> {
        let number = self.total;
        if episode.steps.is_empty() {
            return Err(Error::InvalidQuery(format!(
                "episode #{number} of the log has no steps: an episode carries evidence only \
                 through its steps; drop it"
            )));
        }
        if self.total >= MAX_EPISODES {
            return Err(Error::InvalidQuery(format!(
                "the log holds {MAX_EPISODES} episodes (learn::episodes::MAX_EPISODES): split it"
            )));
        }
        let last = episode.steps.len() - 1;
        let mut ids = Vec::with_capacity(episode.steps.len());
        for (t, step) in episode.steps.iter().enumerate() {
            if let Some(r) = step.reward
                && !r.is_finite()
            {
                return Err(Error::InvalidQuery(format!(
                    "episode #{number}, step {t}: the logged reward {r} is not finite"
                )));
            }
            let ends = t == last && episode.end == EpisodeEnd::Terminal;
            let intervened = episode.actions == Actions::Intervened;
            let key = format!(
                "{:?}|{:?}|{:?}|{:?}|{ends}|{intervened}",
                step.action,
                step.obs,
                step.reward.map(f64::to_bits),
                step.seen
            );
            let next = crate::cast::id32(self.steps.len());
            let id = *self.step_index.entry(key).or_insert_with(|| {
                self.steps.push(DistinctStep {
                    step: step.clone(),
                    ends,
                    intervened,
                    first_seen: (number, t),
                });
                next
            });
            ids.push(id);
        }
        let next = crate::cast::id32(self.episodes.len());
        match self.episode_index.get(&ids) {
            Some(&i) => self.episodes[i as usize].count += 1,
            None => {
                self.episode_index.insert(ids.clone(), next);
                self.episodes.push(DistinctEpisode {
                    steps: ids,
                    count: 1,
                    first: number,
                });
            }
        }
        self.total += 1;
        Ok(())
    }

    /// Logs every episode of `episodes`.
    ///
    /// # Errors
    /// As [`push`](Self::push).
    pub fn extend<'e>(
        &mut self,
        episodes: impl IntoIterator<Item = &'e Episode<A, O>>,
    ) -> Result<()>
    where
        A: 'e,
        O: 'e,
    {
        for e in episodes {
            self.push(e)?;
        }
        Ok(())
    }

    /// The distinct episodes with their counts, each rebuilt as an [`Episode`].
    pub fn episodes(&self) -> impl Iterator<Item = (Episode<A, O>, u64)> + '_ {
        self.episodes.iter().map(|e| {
            let last = &self.steps[*e.steps.last().expect("episodes have steps") as usize];
            (
                Episode {
                    steps: e
                        .steps
                        .iter()
                        .map(|i| self.steps[*i as usize].step.clone())
                        .collect(),
                    end: if last.ends {
                        EpisodeEnd::Terminal
                    } else {
                        EpisodeEnd::Truncated
                    },
                    actions: if last.intervened {
                        Actions::Intervened
                    } else {
                        Actions::Observed
                    },
                },
                e.count,
            )
        })
    }

    /// The number of logged steps (over every episode, with repeats).
    pub fn total_steps(&self) -> u64 {
        self.episodes
            .iter()
            .map(|e| e.count * e.steps.len() as u64)
            .sum()
    }
}
