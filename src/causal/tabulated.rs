//! [`TabulatedPomdp`]: a causal problem over a finite list of states, every transition
//! P(S′, Z | S, ·) computed once under the chosen semantics, by exact enumeration or
//! importance sampling, and memoised.

use std::fmt::Debug;
use std::hash::Hash;
use std::marker::PhantomData;
use std::time::{Duration, Instant};

use ahash::AHashMap;
use rand::RngExt;

use crate::causal::problem::{CausalStep, Sites, legal_index, rollout_index};
use crate::causal::run::{ActionMode, StepModel, StepOutcome, StepQuery};
use crate::causal::semantics::{Counterfactual, Kind, Markov, ReflexObs, ReflexState, Semantics};
use crate::error::{Error, Result};
use crate::infer::{EnumerateOptions, ImportanceOptions, Record, enumerate_with, importance_with};
use crate::pomdp::{
    BeliefUpdater, ExactUpdater, ExplicitPomdp, FinitePomdp, JointOutcome, ParticleBelief, Pomdp,
    Step, Transition, ValuedAction, check_action, weigh_by_obs_prob,
};
use crate::rng::SiteRng;
use crate::value::Category;

/// A causal problem whose states and observations can be tabulated: hashable and ordered
/// (outcomes are listed in order, so tables do not depend on hashing). Implemented for every
/// such [`CausalStep`].
pub trait Tabular:
    CausalStep<State = <Self as Tabular>::TableState, Obs = <Self as Tabular>::TableObs>
{
    /// The state type, indexable.
    type TableState: Clone + Eq + Hash + Ord + Debug + Send + Sync + 'static;
    /// The observation type, ordered.
    type TableObs: Copy + Eq + Hash + Ord + Debug + Send + Sync + 'static;
}

impl<P> Tabular for P
where
    P: CausalStep,
    P::State: Eq + Hash + Ord,
    P::Obs: Ord,
{
    type TableState = P::State;
    type TableObs = P::Obs;
}

/// How the tables of a [`TabulatedPomdp`] are computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Inference {
    /// Exact enumeration of every (state, action) query.
    Exact,
    /// Importance sampling with this many particles per query (the paper used 5,000).
    Importance {
        /// Particles per query.
        particles: usize,
        /// The seed of every query.
        seed: u64,
    },
}

/// One memoised outcome of a row: (successor, observation), its probability, the cumulative
/// probability up to it, and the mean reward.
#[derive(Clone, Debug)]
struct Outcome<S, Z> {
    next: S,
    obs: Z,
    prob: f64,
    /// Cumulative probability up to and including this outcome (∞ for the last one).
    cum: f64,
    reward: f64,
    terminal: bool,
}

/// A row of a [`TabulatedPomdp`] with no outcome: the action's evidence has probability zero
/// at this state (and reflex), so the model knows nothing of it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NeverTaken<S, A> {
    /// The state.
    pub state: S,
    /// The reflex felt (counterfactual semantics).
    pub reflex: Option<A>,
    /// The action.
    pub action: A,
}

/// A query's outcomes: (outcome, probability, whether every path had the same reward).
type Dist<S, Z> = Vec<(StepOutcome<S, Z>, f64, bool)>;

/// One outcome of [`TabulatedPomdp::transition`].
#[derive(Clone, Debug, PartialEq)]
pub struct TableEntry<S, Z> {
    /// The successor.
    pub next: S,
    /// The observation.
    pub obs: Z,
    /// P(next, obs | s, a) under the model's semantics.
    pub prob: f64,
    /// The mean reward of this outcome.
    pub reward: f64,
    /// Whether it ends the episode.
    pub terminal: bool,
}

/// A causal POMDP over a finite list of states whose transitions and observations are
/// tabulated under the semantics `Sem` ([`Interventional`](crate::causal::Interventional),
/// [`Observational`](crate::causal::Observational),
/// [`Counterfactual`]); built by
/// [`Semantic::tabulate`](crate::causal::Semantic::tabulate).
///
/// A step draws one outcome of its row with one uniform of the scenario's stream, so it is
/// cheap and exactly reproducible; the model is a [`FinitePomdp`] (exact Bayes beliefs, MDP
/// bounds, exact solvers) and an [`ExplicitPomdp`] (exact belief-space value iteration).
///
/// Under observational (and counterfactual) semantics an action the reflex never takes at a
/// state (zero evidence) has no outcome in the SCM's data: the planner's model then ends the
/// episode with the lowest reward of the table ("never tried, so avoided"); such rows are
/// counted by [`never_taken`](Self::never_taken).
pub struct TabulatedPomdp<P: Tabular, Sem> {
    problem: P,
    sites: Sites,
    states: Vec<P::State>,
    index: AHashMap<P::State, u32>,
    /// Row `r` is `outcomes[offsets[r]..offsets[r + 1]]`.
    offsets: Vec<u32>,
    outcomes: Vec<Outcome<P::State, P::Obs>>,
    /// Counterfactual semantics: per state, the cumulative distribution of the reflex.
    reflex_cum: Vec<f64>,
    n_actions: usize,
    max_reward: f64,
    min_reward: f64,
    best_worst: ValuedAction,
    never_taken: Vec<NeverTaken<P::State, P::Action>>,
    queries: usize,
    build_time: Duration,
    _sem: PhantomData<Sem>,
}

impl<P: Tabular, Sem: Semantics> TabulatedPomdp<P, Sem> {
    /// The problem.
    pub fn problem(&self) -> &P {
        &self.problem
    }

    /// The problem's states, in index order.
    pub fn states(&self) -> &[P::State] {
        &self.states
    }

    /// The index of a problem state.
    pub fn base_index(&self, s: &P::State) -> Option<usize> {
        self.index.get(s).map(|i| *i as usize)
    }

    /// The sites on a back-door path from the action to the successor (from the SCM's static
    /// graph): when empty, interventional and observational transitions coincide.
    pub fn confounders(&self) -> &[&'static str] {
        &self.sites.confounders
    }

    /// The number of inference queries memoised, and the time building the tables took.
    pub fn build_stats(&self) -> (usize, Duration) {
        (self.queries, self.build_time)
    }

    /// The rows with no outcome: (state, reflex, action) for which the action's evidence has
    /// probability zero (observational: the reflex never takes it there; counterfactual: it
    /// never takes the reflex). The planner's model ends the episode there with the lowest
    /// reward of the table.
    pub fn never_taken(&self) -> &[NeverTaken<P::State, P::Action>] {
        &self.never_taken
    }

    fn row(&self, r: usize) -> &[Outcome<P::State, P::Obs>] {
        &self.outcomes[self.offsets[r] as usize..self.offsets[r + 1] as usize]
    }

    /// Row `r` as public entries.
    fn entries(&self, r: usize) -> Vec<TableEntry<P::State, P::Obs>> {
        self.row(r)
            .iter()
            .map(|o| TableEntry {
                next: o.next.clone(),
                obs: o.obs,
                prob: o.prob,
                reward: o.reward,
                terminal: o.terminal,
            })
            .collect()
    }

    fn slot(&self, s: &P::State) -> Result<usize> {
        self.base_index(s).ok_or_else(|| Error::UnknownState {
            state: format!("{s:?}"),
            states: self.states.len(),
        })
    }

    /// Draws an outcome of row `r`; `None` for an empty row (never taken).
    #[inline]
    fn draw(&self, r: usize, rng: &mut SiteRng) -> Option<&Outcome<P::State, P::Obs>> {
        let row = self.row(r);
        if row.is_empty() {
            return None;
        }
        let u = rng.random::<f64>();
        Some(
            row.iter()
                .find(|o| u < o.cum)
                .unwrap_or(&row[row.len() - 1]),
        )
    }
}

/// Aggregates weighted outputs by (successor, observation), in arrival order, then sorts.
/// Also widens `range` to every path's reward (before averaging).
fn aggregate<S: Clone + Eq + Hash + Ord, Z: Copy + Eq + Hash + Ord>(
    weighted: impl Iterator<Item = (f64, StepOutcome<S, Z>)>,
    range: &mut (f64, f64),
) -> Vec<(StepOutcome<S, Z>, f64, bool)> {
    // (outcome with the first reward, Σp, Σp·r, whether every reward was the same)
    let mut acc: Vec<(StepOutcome<S, Z>, f64, f64, bool)> = Vec::new();
    let mut at: AHashMap<(S, Z), usize> = AHashMap::new();
    for (p, o) in weighted {
        if p <= 0.0 {
            continue;
        }
        range.0 = range.0.min(o.reward);
        range.1 = range.1.max(o.reward);
        let key = (o.next.clone(), o.obs);
        match at.get(&key) {
            Some(&i) => {
                let e = &mut acc[i];
                e.1 += p;
                e.2 += p * o.reward;
                e.3 &= e.0.reward.to_bits() == o.reward.to_bits();
            }
            None => {
                at.insert(key, acc.len());
                let pr = p * o.reward;
                acc.push((o, p, pr, true));
            }
        }
    }
    acc.sort_by(|a, b| (&a.0.next, &a.0.obs).cmp(&(&b.0.next, &b.0.obs)));
    acc.into_iter()
        .map(|(mut o, p, pr, same)| {
            if !same {
                o.reward = pr / p;
            }
            (o, p, same)
        })
        .collect()
}

/// Builds the tables: one row per (state, reflex slot, action).
struct Builder<'a, P: Tabular> {
    problem: &'a P,
    sites: &'a Sites,
    inference: Inference,
    index: &'a AHashMap<P::State, u32>,
    n_states: usize,
    offsets: Vec<u32>,
    outcomes: Vec<Outcome<P::State, P::Obs>>,
    queries: usize,
    /// The smallest and largest reward of any path of any query (before averaging).
    path_rewards: (f64, f64),
}

impl<P: Tabular> Builder<'_, P> {
    /// The distribution of a query's outcomes; `None` for zero evidence.
    fn query(&mut self, m: &StepModel<'_, P>) -> Result<Option<Dist<P::State, P::Obs>>> {
        self.queries += 1;
        let r = match self.inference {
            Inference::Exact => enumerate_with(
                m,
                EnumerateOptions {
                    record: Record::Nothing,
                    ..EnumerateOptions::default()
                },
            )
            .map(|e| {
                aggregate(
                    e.iter().map(|(p, o)| (p, o.clone())),
                    &mut self.path_rewards,
                )
            }),
            Inference::Importance { particles, seed } => importance_with(
                m,
                ImportanceOptions {
                    particles,
                    seed,
                    record: Record::Nothing,
                    ..ImportanceOptions::default()
                },
            )
            .map(|q| {
                aggregate(
                    q.iter().map(|(p, o)| (p, o.clone())),
                    &mut self.path_rewards,
                )
            }),
        };
        match r {
            Ok(d) => Ok(Some(d)),
            Err(Error::ZeroEvidence { .. }) => Ok(None),
            Err(e) => Err(e),
        }
    }

    /// Appends one row from a distribution (`None`: an empty row).
    fn push_row(
        &mut self,
        s: &P::State,
        action: &dyn Debug,
        dist: Option<Dist<P::State, P::Obs>>,
    ) -> Result<()> {
        let start = self.outcomes.len();
        let mut cum = 0.0;
        for (o, p, _) in dist.unwrap_or_default() {
            cum += p;
            let terminal = self.problem.is_terminal(&o.next);
            if !terminal && !self.index.contains_key(&o.next) {
                return Err(Error::InvalidQuery(format!(
                    "the step from {s:?} can reach {:?}, which is neither terminal nor one of the \
                     {} states given to `tabulate`: add it to them, mark it terminal, or use a \
                     sampled model",
                    o.next, self.n_states
                )));
            }
            if !o.reward.is_finite() {
                return Err(Error::InvalidQuery(format!(
                    "the step from {s:?} with {action:?} to {:?} has reward {}: every reward \
                     must be a finite number; check the reward",
                    o.next, o.reward
                )));
            }
            self.outcomes.push(Outcome {
                next: o.next,
                obs: o.obs,
                prob: p,
                cum,
                reward: o.reward,
                terminal,
            });
        }
        // Guard against rounding: the last outcome closes the distribution.
        if let Some(last) = self.outcomes[start..].last_mut() {
            last.cum = f64::INFINITY;
        }
        self.offsets.push(crate::cast::id32(self.outcomes.len()));
        Ok(())
    }

    /// P(reflex | s): the action site's marginal in the unintervened step.
    fn reflex_probs(&mut self, s: &P::State, n_actions: usize) -> Result<Vec<f64>> {
        let m = StepModel {
            problem: self.problem,
            sites: self.sites,
            s,
            query: StepQuery::Plain(ActionMode::Free),
        };
        self.queries += 1;
        let site = self.sites.action.name;
        let probs = match self.inference {
            Inference::Exact => {
                let q = enumerate_with(
                    &m,
                    EnumerateOptions {
                        record: Record::Only(vec![site.to_string()]),
                        ..EnumerateOptions::default()
                    },
                )?;
                (0..n_actions)
                    .map(|i| action_value::<P>(i).and_then(|a| q.site_probability(site, a)))
                    .collect::<Result<Vec<f64>>>()?
            }
            Inference::Importance { particles, seed } => {
                let q = importance_with(
                    &m,
                    ImportanceOptions {
                        particles,
                        seed,
                        record: Record::Only(vec![site.to_string()]),
                        ..ImportanceOptions::default()
                    },
                )?;
                (0..n_actions)
                    .map(|i| {
                        action_value::<P>(i)
                            .and_then(|a| q.site_probability(site, a).map(|e| e.mean))
                    })
                    .collect::<Result<Vec<f64>>>()?
            }
        };
        Ok(probs)
    }
}

fn action_value<P: CausalStep>(i: usize) -> Result<P::Action> {
    P::Action::from_index(i).ok_or_else(|| Error::InvalidAction {
        action: i,
        actions: P::Action::COUNT.unwrap_or(0),
    })
}

/// States in index order, and the index of each.
type Indexed<S> = (Vec<S>, AHashMap<S, u32>);

/// Checks the states to tabulate, indexes them, and validates the initial belief against them.
fn index_states<P: Tabular>(
    problem: &P,
    states: impl IntoIterator<Item = P::State>,
) -> Result<Indexed<P::State>> {
    let mut list = Vec::new();
    let mut index = AHashMap::new();
    for s in states {
        if !index.contains_key(&s) {
            index.insert(s.clone(), crate::cast::id32(list.len()));
            list.push(s);
        }
    }
    if list.is_empty() {
        return Err(Error::InvalidConfig {
            param: "states",
            reason: "`tabulate` was given no states to plan over".into(),
        });
    }
    if list.len() > (u32::MAX / 2) as usize {
        return Err(Error::InvalidConfig {
            param: "states",
            reason: format!(
                "{} states are too many to tabulate: use a sampled model",
                list.len()
            ),
        });
    }
    for (s, w) in problem.initial() {
        if *w > 0.0 && !index.contains_key(s) {
            return Err(Error::InvalidConfig {
                param: "initial_belief",
                reason: format!(
                    "the start state {s:?} is not one of the {} states given to `tabulate`",
                    list.len()
                ),
            });
        }
    }
    Ok((list, index))
}

impl<P: Tabular, Sem: Semantics> TabulatedPomdp<P, Sem> {
    /// Builds the tables (see [`Semantic::tabulate`](crate::causal::Semantic::tabulate)).
    pub(crate) fn build(
        problem: &P,
        states: impl IntoIterator<Item = P::State>,
        inference: Inference,
    ) -> Result<Self> {
        let t0 = Instant::now();
        let sites = problem.resolve()?;
        let counterfactual = Sem::KIND == Kind::Counterfactual;
        if let Inference::Importance { particles: 0, .. } = inference {
            return Err(Error::InvalidConfig {
                param: "inference",
                reason: "importance sampling needs at least one particle per query".into(),
            });
        }
        let (states, index) = index_states(problem, states)?;
        let n_actions = problem.num_actions();
        let condition = Sem::KIND == Kind::Observational;
        let mut b = Builder {
            problem,
            sites: &sites,
            inference,
            index: &index,
            n_states: states.len(),
            offsets: vec![0],
            outcomes: Vec::new(),
            queries: 0,
            path_rewards: (f64::INFINITY, f64::NEG_INFINITY),
        };
        let mut reflex_cum = Vec::new();
        let mut never_taken = Vec::new();
        for s in &states {
            if counterfactual {
                let probs = b.reflex_probs(s, n_actions)?;
                let mut acc = 0.0;
                for p in probs {
                    acc += p;
                    reflex_cum.push(acc);
                }
                for intent in 0..n_actions {
                    let intent = action_value::<P>(intent)?;
                    for a in 0..n_actions {
                        let a = action_value::<P>(a)?;
                        let m = StepModel {
                            problem,
                            sites: &sites,
                            s,
                            query: StepQuery::Twin { intent, action: a },
                        };
                        let d = b.query(&m)?;
                        if d.is_none() {
                            never_taken.push(NeverTaken {
                                state: s.clone(),
                                reflex: Some(intent),
                                action: a,
                            });
                        }
                        b.push_row(s, &(intent, a), d)?;
                    }
                }
            } else {
                for a in 0..n_actions {
                    let a = action_value::<P>(a)?;
                    let mode = if condition {
                        ActionMode::Condition(a)
                    } else {
                        ActionMode::Set(a)
                    };
                    let m = StepModel {
                        problem,
                        sites: &sites,
                        s,
                        query: StepQuery::Plain(mode),
                    };
                    let d = b.query(&m)?;
                    if d.is_none() {
                        never_taken.push(NeverTaken {
                            state: s.clone(),
                            reflex: None,
                            action: a,
                        });
                    }
                    b.push_row(s, &a, d)?;
                }
            }
        }
        let queries = b.queries;
        let path_rewards = b.path_rewards;
        let (offsets, outcomes) = (b.offsets, b.outcomes);
        // The reward range, from the table (and checked against a given one).
        let mut max_reward = f64::NEG_INFINITY;
        let mut min_reward = f64::INFINITY;
        let mut worst_per_action = vec![f64::INFINITY; n_actions];
        for r in 0..offsets.len() - 1 {
            let a = r % n_actions;
            for o in &outcomes[offsets[r] as usize..offsets[r + 1] as usize] {
                max_reward = max_reward.max(o.reward);
                min_reward = min_reward.min(o.reward);
                worst_per_action[a] = worst_per_action[a].min(o.reward);
            }
        }
        if !max_reward.is_finite() {
            return Err(Error::InvalidConfig {
                param: "states",
                reason: "no row of the table has an outcome: every action has probability zero \
                         at every state under these semantics"
                    .into(),
            });
        }
        if let Some((lo, hi)) = problem.given_reward_range()
            && (path_rewards.0 < lo || path_rewards.1 > hi)
        {
            return Err(Error::InvalidConfig {
                param: "reward_range",
                reason: format!(
                    "the step's rewards span [{}, {}], outside the given range [{lo}, {hi}]: \
                     widen `.reward_range(min, max)`",
                    path_rewards.0, path_rewards.1
                ),
            });
        }
        // The action whose worst reward is largest (empty rows count as the table's minimum).
        let has_empty = !never_taken.is_empty();
        let mut best_worst = ValuedAction {
            action: 0,
            value: f64::NEG_INFINITY,
        };
        for (a, w) in worst_per_action.iter().enumerate() {
            let w = if has_empty { w.min(min_reward) } else { *w };
            let w = if w.is_finite() { w } else { min_reward };
            if w > best_worst.value {
                best_worst = ValuedAction {
                    action: a,
                    value: w,
                };
            }
        }
        Ok(TabulatedPomdp {
            problem: problem.clone(),
            sites,
            states,
            index,
            offsets,
            outcomes,
            reflex_cum,
            n_actions,
            max_reward,
            min_reward,
            best_worst,
            never_taken,
            queries,
            build_time: t0.elapsed(),
            _sem: PhantomData,
        })
    }
}

impl<P: Tabular, Sem: Markov> TabulatedPomdp<P, Sem> {
    /// The outcomes of action `a` from `s`: P(S′, Z | s, ·) under the model's semantics.
    ///
    /// # Errors
    /// [`Error::UnknownState`] for a state that was not tabulated.
    pub fn transition(
        &self,
        s: &P::State,
        a: P::Action,
    ) -> Result<Vec<TableEntry<P::State, P::Obs>>> {
        let r = self.slot(s)? * self.n_actions + a.index();
        Ok(self.entries(r))
    }

    /// The exact posterior of `belief` after doing `a` and observing `z`, under the model's
    /// semantics: Bayes' rule over the tables ([`ExactUpdater`] with a typed action and
    /// nothing else to pass). What a CAR and an OAR planner believe after the same step.
    ///
    /// # Errors
    /// [`Error::UnknownState`] for a state that was not tabulated, and
    /// [`Error::InvalidQuery`] when no non-terminal successor of the belief under `a` can
    /// show `z` (its probability is zero, or every successor ends the episode).
    pub fn posterior(
        &self,
        belief: &ParticleBelief<P::State>,
        a: P::Action,
        z: P::Obs,
    ) -> Result<ParticleBelief<P::State>> {
        let mut b = belief.clone();
        // The exact update draws nothing: any stream will do.
        let mut unused = crate::rng::stream(0, 0, 0);
        match ExactUpdater::new().update(self, &mut b, a.index(), z, 0, &mut unused) {
            Ok(()) => Ok(b),
            // Not a particle filter's depletion: the observation is impossible here.
            Err(Error::BeliefDepleted { .. }) => Err(Error::InvalidQuery(format!(
                "the observation {z:?} has probability zero after {a:?} from this belief (or \
                 every successor ends the episode): no posterior exists; check the observation \
                 and the action"
            ))),
            Err(e) => Err(e),
        }
    }
}

impl<P: Tabular> TabulatedPomdp<P, Counterfactual> {
    /// P(reflex | s): the distribution of the reflex the agent feels at `s`.
    ///
    /// # Errors
    /// [`Error::UnknownState`] for a state that was not tabulated.
    pub fn reflex_distribution(&self, s: &P::State) -> Result<Vec<(P::Action, f64)>> {
        let i = self.slot(s)?;
        let cum = &self.reflex_cum[i * self.n_actions..(i + 1) * self.n_actions];
        let mut prev = 0.0;
        let mut out = Vec::new();
        for (k, c) in cum.iter().enumerate() {
            if c - prev > 0.0 {
                out.push((action_value::<P>(k)?, c - prev));
            }
            prev = *c;
        }
        Ok(out)
    }

    /// The outcomes of action `a` from `s` after the reflex `reflex`: P(S′_a, Z_a | s, A′ =
    /// reflex) (the successor's reflex is not included).
    ///
    /// # Errors
    /// [`Error::UnknownState`] for a state that was not tabulated.
    pub fn transition(
        &self,
        s: &P::State,
        reflex: P::Action,
        a: P::Action,
    ) -> Result<Vec<TableEntry<P::State, P::Obs>>> {
        let r = (self.slot(s)? * self.n_actions + reflex.index()) * self.n_actions + a.index();
        Ok(self.entries(r))
    }

    fn draw_reflex(&self, i: usize, rng: &mut SiteRng) -> Option<P::Action> {
        let cum = &self.reflex_cum[i * self.n_actions..(i + 1) * self.n_actions];
        let total = cum.last().copied().unwrap_or(1.0);
        let u = rng.random::<f64>() * total;
        let k = cum.iter().position(|c| u < *c).unwrap_or(cum.len() - 1);
        P::Action::from_index(k)
    }
}

impl<P: Tabular, Sem: Markov> Pomdp for TabulatedPomdp<P, Sem> {
    type State = P::State;
    type Obs = P::Obs;

    fn num_actions(&self) -> usize {
        self.n_actions
    }

    fn discount(&self) -> f64 {
        self.problem.gamma()
    }

    #[inline]
    fn step(&self, s: &P::State, a: usize, rng: &mut SiteRng) -> Result<Step<P::State, P::Obs>> {
        check_action(self, a)?;
        let r = self.slot(s)? * self.n_actions + a;
        Ok(match self.draw(r, rng) {
            Some(o) => Step {
                next: o.next.clone(),
                reward: o.reward,
                obs: o.obs,
                terminal: o.terminal,
            },
            None => never_taken_step(s, self.min_reward, &self.outcomes[0].obs),
        })
    }

    fn weighted_step(
        &self,
        s: &P::State,
        a: usize,
        obs: P::Obs,
        rng: &mut SiteRng,
    ) -> Result<Option<(P::State, f64)>> {
        weigh_by_obs_prob(self, s, a, obs, rng)
    }

    fn initial_belief(&self) -> Vec<(P::State, f64)> {
        self.problem
            .initial()
            .iter()
            .filter(|(_, w)| *w > 0.0)
            .cloned()
            .collect()
    }

    fn max_reward(&self) -> f64 {
        self.max_reward
    }

    fn best_worst_action(&self) -> ValuedAction {
        self.best_worst
    }

    fn default_action(&self, states: &[Self::State], _rng: &mut SiteRng) -> Option<usize> {
        rollout_index(&self.problem, states.first())
    }

    fn legal(&self, s: &Self::State, a: usize) -> bool {
        legal_index(&self.problem, s, a)
    }

    fn state_upper_bound(&self, s: &Self::State) -> Option<f64> {
        self.problem.upper_bound_at(s)
    }
}

/// The step of a row without outcomes: the episode ends with the lowest reward.
fn never_taken_step<S: Clone, Z: Copy>(s: &S, min_reward: f64, any_obs: &Z) -> Step<S, Z> {
    Step {
        next: s.clone(),
        reward: min_reward,
        obs: *any_obs,
        terminal: true,
    }
}

impl<P: Tabular, Sem: Markov> FinitePomdp for TabulatedPomdp<P, Sem> {
    fn num_states(&self) -> usize {
        self.states.len()
    }

    fn state_index(&self, s: &P::State) -> Option<usize> {
        self.base_index(s)
    }

    fn state_from_index(&self, i: usize) -> P::State {
        self.states[i].clone()
    }

    fn transitions(&self, s: &P::State, a: usize, out: &mut Vec<Transition<P::State>>) {
        let Some(i) = self.base_index(s) else {
            return;
        };
        if a >= self.n_actions {
            return;
        }
        let row = self.row(i * self.n_actions + a);
        if row.is_empty() {
            out.push(Transition {
                next: s.clone(),
                prob: 1.0,
                reward: self.min_reward,
                terminal: true,
            });
            return;
        }
        push_by_successor(row, out);
    }

    fn obs_prob(&self, obs: P::Obs, s: &P::State, a: usize, next: &P::State) -> f64 {
        let Some(i) = self.base_index(s) else {
            return 0.0;
        };
        if a >= self.n_actions {
            return 0.0;
        }
        obs_given_next(self.row(i * self.n_actions + a), next, &obs)
    }
}

/// A row's outcomes summed over the observation: one transition per successor (they are
/// sorted by successor), with the mean reward.
fn push_by_successor<S: Clone + Eq, Z>(row: &[Outcome<S, Z>], out: &mut Vec<Transition<S>>) {
    let mut k = 0;
    while k < row.len() {
        let mut j = k + 1;
        while j < row.len() && row[j].next == row[k].next {
            j += 1;
        }
        let (prob, reward) = if j - k == 1 {
            (row[k].prob, row[k].reward)
        } else {
            let p: f64 = row[k..j].iter().map(|o| o.prob).sum();
            let pr: f64 = row[k..j].iter().map(|o| o.prob * o.reward).sum();
            (p, pr / p)
        };
        out.push(Transition {
            next: row[k].next.clone(),
            prob,
            reward,
            terminal: row[k].terminal,
        });
        k = j;
    }
}

/// P(obs | next) within a row: P(next, obs) / P(next).
fn obs_given_next<S: Eq, Z: Eq>(row: &[Outcome<S, Z>], next: &S, obs: &Z) -> f64 {
    let mut p_next = 0.0;
    let mut p_joint = 0.0;
    for o in row.iter().filter(|o| o.next == *next) {
        p_next += o.prob;
        if o.obs == *obs {
            p_joint += o.prob;
        }
    }
    if p_next > 0.0 { p_joint / p_next } else { 0.0 }
}

impl<P: Tabular, Sem: Markov> ExplicitPomdp for TabulatedPomdp<P, Sem> {
    fn outcomes(&self, s: &P::State, a: usize, out: &mut Vec<JointOutcome<P::State, P::Obs>>) {
        let Some(i) = self.base_index(s) else {
            return;
        };
        if a >= self.n_actions {
            return;
        }
        let row = self.row(i * self.n_actions + a);
        if row.is_empty() {
            out.push(JointOutcome {
                next: s.clone(),
                obs: self.outcomes[0].obs,
                prob: 1.0,
                reward: self.min_reward,
                terminal: true,
            });
        }
        out.extend(row.iter().map(|o| JointOutcome {
            next: o.next.clone(),
            obs: o.obs,
            prob: o.prob,
            reward: o.reward,
            terminal: o.terminal,
        }));
    }
}

// Counterfactual semantics: the planner's state carries the reflex it feels.

impl<P: Tabular> Pomdp for TabulatedPomdp<P, Counterfactual> {
    type State = ReflexState<P::State, P::Action>;
    type Obs = ReflexObs<P::Obs, P::Action>;

    fn num_actions(&self) -> usize {
        self.n_actions
    }

    fn discount(&self) -> f64 {
        self.problem.gamma()
    }

    #[inline]
    fn step(
        &self,
        s: &Self::State,
        a: usize,
        rng: &mut SiteRng,
    ) -> Result<Step<Self::State, Self::Obs>> {
        check_action(self, a)?;
        let i = self.slot(&s.state)?;
        let reflex = reflex_of::<P>(s)?;
        let r = (i * self.n_actions + reflex.index()) * self.n_actions + a;
        let Some(o) = self.draw(r, rng) else {
            let st = never_taken_step(&s.state, self.min_reward, &self.outcomes[0].obs);
            return Ok(Step {
                next: ReflexState {
                    state: st.next,
                    reflex: None,
                },
                reward: st.reward,
                obs: ReflexObs {
                    obs: Some(st.obs),
                    reflex: None,
                },
                terminal: true,
            });
        };
        let next_reflex = if o.terminal {
            None
        } else {
            self.draw_reflex(self.slot(&o.next)?, rng)
        };
        Ok(Step {
            next: ReflexState {
                state: o.next.clone(),
                reflex: next_reflex,
            },
            reward: o.reward,
            obs: ReflexObs {
                obs: Some(o.obs),
                reflex: next_reflex,
            },
            terminal: o.terminal,
        })
    }

    fn weighted_step(
        &self,
        s: &Self::State,
        a: usize,
        obs: Self::Obs,
        rng: &mut SiteRng,
    ) -> Result<Option<(Self::State, f64)>> {
        weigh_by_obs_prob(self, s, a, obs, rng)
    }

    fn initial_belief(&self) -> Vec<(Self::State, f64)> {
        let mut out = Vec::new();
        for (s, w) in self.problem.initial() {
            let Some(i) = self.base_index(s).filter(|_| *w > 0.0) else {
                continue;
            };
            let cum = &self.reflex_cum[i * self.n_actions..(i + 1) * self.n_actions];
            let mut prev = 0.0;
            for (k, c) in cum.iter().enumerate() {
                if c - prev > 0.0 {
                    out.push((
                        ReflexState {
                            state: s.clone(),
                            reflex: P::Action::from_index(k),
                        },
                        w * (c - prev),
                    ));
                }
                prev = *c;
            }
        }
        out
    }

    fn initial_obs(&self, s: &Self::State) -> Option<Self::Obs> {
        Some(ReflexObs {
            obs: None,
            reflex: s.reflex,
        })
    }

    fn max_reward(&self) -> f64 {
        self.max_reward
    }

    fn best_worst_action(&self) -> ValuedAction {
        self.best_worst
    }

    fn default_action(&self, states: &[Self::State], _rng: &mut SiteRng) -> Option<usize> {
        rollout_index(&self.problem, states.first().map(|s| &s.state))
    }

    fn legal(&self, s: &Self::State, a: usize) -> bool {
        legal_index(&self.problem, &s.state, a)
    }

    fn state_upper_bound(&self, s: &Self::State) -> Option<f64> {
        self.problem.upper_bound_at(&s.state)
    }
}

fn reflex_of<P: Tabular>(s: &ReflexState<P::State, P::Action>) -> Result<P::Action> {
    s.reflex.ok_or_else(|| {
        Error::InvalidQuery(format!(
            "the counterfactual state {:?} has no reflex: only terminal states lack one, and an \
             episode does not go on from them",
            s.state
        ))
    })
}

impl<P: Tabular> FinitePomdp for TabulatedPomdp<P, Counterfactual> {
    fn num_states(&self) -> usize {
        self.states.len() * self.n_actions
    }

    fn state_index(&self, s: &Self::State) -> Option<usize> {
        let i = self.base_index(&s.state)?;
        Some(i * self.n_actions + s.reflex?.index())
    }

    fn state_from_index(&self, i: usize) -> Self::State {
        ReflexState {
            state: self.states[i / self.n_actions].clone(),
            reflex: P::Action::from_index(i % self.n_actions),
        }
    }

    fn transitions(&self, s: &Self::State, a: usize, out: &mut Vec<Transition<Self::State>>) {
        let mut joint = Vec::new();
        self.outcomes(s, a, &mut joint);
        // Sum over the observation, keeping the successor's reflex.
        let mut k = 0;
        while k < joint.len() {
            let mut j = k + 1;
            while j < joint.len() && joint[j].next == joint[k].next {
                j += 1;
            }
            let p: f64 = joint[k..j].iter().map(|o| o.prob).sum();
            let pr: f64 = joint[k..j].iter().map(|o| o.prob * o.reward).sum();
            let reward = if j - k == 1 { joint[k].reward } else { pr / p };
            out.push(Transition {
                next: joint[k].next.clone(),
                prob: p,
                reward,
                terminal: joint[k].terminal,
            });
            k = j;
        }
    }

    fn obs_prob(&self, obs: Self::Obs, s: &Self::State, a: usize, next: &Self::State) -> f64 {
        if obs.reflex != next.reflex {
            return 0.0;
        }
        let (Some(i), Some(reflex), Some(z)) = (self.base_index(&s.state), s.reflex, obs.obs)
        else {
            return 0.0;
        };
        if a >= self.n_actions {
            return 0.0;
        }
        let r = (i * self.n_actions + reflex.index()) * self.n_actions + a;
        obs_given_next(self.row(r), &next.state, &z)
    }
}

impl<P: Tabular> ExplicitPomdp for TabulatedPomdp<P, Counterfactual> {
    fn outcomes(
        &self,
        s: &Self::State,
        a: usize,
        out: &mut Vec<JointOutcome<Self::State, Self::Obs>>,
    ) {
        let (Some(i), Some(reflex)) = (self.base_index(&s.state), s.reflex) else {
            return;
        };
        if a >= self.n_actions {
            return;
        }
        let row = self.row((i * self.n_actions + reflex.index()) * self.n_actions + a);
        if row.is_empty() {
            out.push(JointOutcome {
                next: ReflexState {
                    state: s.state.clone(),
                    reflex: None,
                },
                obs: ReflexObs {
                    obs: Some(self.outcomes[0].obs),
                    reflex: None,
                },
                prob: 1.0,
                reward: self.min_reward,
                terminal: true,
            });
            return;
        }
        for o in row {
            if o.terminal {
                out.push(JointOutcome {
                    next: ReflexState {
                        state: o.next.clone(),
                        reflex: None,
                    },
                    obs: ReflexObs {
                        obs: Some(o.obs),
                        reflex: None,
                    },
                    prob: o.prob,
                    reward: o.reward,
                    terminal: true,
                });
                continue;
            }
            let Some(j) = self.base_index(&o.next) else {
                continue;
            };
            let cum = &self.reflex_cum[j * self.n_actions..(j + 1) * self.n_actions];
            let mut prev = 0.0;
            for (k, c) in cum.iter().enumerate() {
                let q = c - prev;
                prev = *c;
                if q > 0.0 {
                    let r = P::Action::from_index(k);
                    out.push(JointOutcome {
                        next: ReflexState {
                            state: o.next.clone(),
                            reflex: r,
                        },
                        obs: ReflexObs {
                            obs: Some(o.obs),
                            reflex: r,
                        },
                        prob: o.prob * q,
                        reward: o.reward,
                        terminal: false,
                    });
                }
            }
        }
    }
}

/// A tabulated model's row count, for reports.
impl<P: Tabular, Sem> Debug for TabulatedPomdp<P, Sem> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TabulatedPomdp")
            .field("model", &self.sites.graph.model)
            .field("states", &self.states.len())
            .field("actions", &self.n_actions)
            .field("outcomes", &self.outcomes.len())
            .field("never_taken", &self.never_taken.len())
            .finish()
    }
}
