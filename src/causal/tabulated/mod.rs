//! [`TabulatedPomdp`]: a causal problem over a finite list of states, every transition
//! P(S′, Z | S, ·) computed once under the chosen semantics (by exact enumeration or
//! importance sampling) into the rows of a table POMDP.
//!
//! | file | idea |
//! |---|---|
//! | `compile` | the SCM → table compiler: one row per (state, felt reflex, action) |
//! | `pomdp` | the one [`Pomdp`](crate::pomdp::Pomdp), [`FinitePomdp`](crate::pomdp::FinitePomdp) and [`ExplicitPomdp`](crate::pomdp::ExplicitPomdp) impl, over any semantics |

mod compile;
mod pomdp;

use std::fmt::Debug;
use std::hash::Hash;
use std::marker::PhantomData;
use std::time::{Duration, Instant};

use rand::RngExt;

use crate::causal::core::Bridge;
use crate::causal::semantics::{Counterfactual, Reading, Semantics};
use crate::causal::step::Spec;
use crate::error::{Error, Result};
use crate::pomdp::{
    BeliefUpdater, ExactUpdater, JointOutcome, ParticleBelief, Rows, StateIndex, ValuedAction,
};
use crate::rng::Stream;
use crate::value::Category;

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

/// A causal POMDP over a finite list of states whose transitions and observations are
/// tabulated under the semantics `Sem` ([`Interventional`](crate::causal::Interventional),
/// [`Observational`](crate::causal::Observational), [`Counterfactual`]); built by
/// [`PomdpBuilder::tabulate`](crate::causal::PomdpBuilder::tabulate).
///
/// A step draws one outcome of its row with one uniform of the scenario's stream (and, under
/// counterfactual semantics, the successor's reflex with a second), so it is cheap and exactly
/// reproducible; the model is a [`FinitePomdp`](crate::pomdp::FinitePomdp) (exact Bayes
/// beliefs, MDP bounds, exact solvers) and an [`ExplicitPomdp`](crate::pomdp::ExplicitPomdp)
/// (exact belief-space value iteration).
///
/// Under observational (and counterfactual) semantics an action the reflex never takes at a
/// state (zero evidence) has no outcome in the SCM's data. Building refuses such a row that a
/// planner can reach, unless [`allow_never_taken`](crate::causal::PomdpBuilder::allow_never_taken)
/// was called: the planner's model then ends the episode there with the lowest reward of the
/// table ("never tried, so avoided"); such rows are counted by
/// [`never_taken`](Self::never_taken).
pub struct TabulatedPomdp<P: Spec, Sem> {
    bridge: Bridge<P>,
    states: StateIndex<P::State>,
    /// Row `slot · n_actions + a`, where a state's slots are one per reflex it may feel
    /// (one in all without a felt reflex).
    rows: Rows<P::State, P::Obs>,
    /// Counterfactual semantics: per state, the cumulative distribution of the reflex.
    reflex_cum: Vec<f64>,
    n_actions: usize,
    max_reward: f64,
    min_reward: f64,
    best_worst: ValuedAction,
    /// The observation a step of a row without outcomes reports (the table's first).
    placeholder: P::Obs,
    never_taken: Vec<NeverTaken<P::State, P::Action>>,
    queries: usize,
    build_time: Duration,
    _sem: PhantomData<Sem>,
}

impl<P, Sem> TabulatedPomdp<P, Sem>
where
    P: Spec,
    P::State: Eq + Hash + Ord,
    P::Obs: Ord,
    Sem: Semantics,
{
    /// Builds the tables (see [`PomdpBuilder::tabulate`](crate::causal::PomdpBuilder::tabulate)).
    pub(crate) fn build(
        problem: &P,
        states: impl IntoIterator<Item = P::State>,
        inference: Inference,
        allow_never_taken: bool,
    ) -> Result<Self> {
        let t0 = Instant::now();
        let bridge = Bridge::new(problem)?;
        if let Inference::Importance { particles: 0, .. } = inference {
            return Err(Error::InvalidConfig {
                param: "inference",
                reason: "importance sampling needs at least one particle per query".into(),
            });
        }
        let states = compile::index_states(problem, states)?;
        let n_actions = bridge.num_actions();
        let c = compile::compile::<P, Sem>(&bridge, &states, inference)?;
        // The reward range, from the table (and checked against a given one).
        let mut max_reward = f64::NEG_INFINITY;
        let mut min_reward = f64::INFINITY;
        let mut worst_per_action = vec![f64::INFINITY; n_actions];
        for r in 0..c.rows.len() {
            let a = r % n_actions;
            for o in c.rows.row(r) {
                max_reward = max_reward.max(o.reward);
                min_reward = min_reward.min(o.reward);
                worst_per_action[a] = worst_per_action[a].min(o.reward);
            }
        }
        let Some(first) = c.rows.first().filter(|_| max_reward.is_finite()) else {
            return Err(Error::InvalidConfig {
                param: "states",
                reason: "no row of the table has an outcome: every action has probability zero \
                         at every state under these semantics"
                    .into(),
            });
        };
        let placeholder = first.obs;
        if !allow_never_taken {
            refuse_never_taken::<P>(&c.never_taken, &states, &c.reflex_cum, n_actions, inference)?;
        }
        let path = c.path_rewards;
        if let Some((lo, hi)) = problem.given_reward_range()
            && (path.0 < lo || path.1 > hi)
        {
            return Err(Error::InvalidConfig {
                param: "reward_range",
                reason: format!(
                    "the step's rewards span [{}, {}], outside the given range [{lo}, {hi}]: \
                     widen `.reward_range(min, max)`",
                    path.0, path.1
                ),
            });
        }
        // The action whose worst reward is largest (empty rows count as the table's minimum).
        let has_empty = !c.never_taken.is_empty();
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
            bridge,
            states,
            rows: c.rows,
            reflex_cum: c.reflex_cum,
            n_actions,
            max_reward,
            min_reward,
            best_worst,
            placeholder,
            never_taken: c.never_taken,
            queries: c.queries,
            build_time: t0.elapsed(),
            _sem: PhantomData,
        })
    }
}

impl<P: Spec, Sem> TabulatedPomdp<P, Sem>
where
    P::State: Eq + Hash,
    P::Obs: Eq,
{
    /// The problem.
    pub fn problem(&self) -> &P {
        &self.bridge.problem
    }

    /// The problem's states, in index order.
    pub fn states(&self) -> &[P::State] {
        self.states.states()
    }

    /// The index of a problem state.
    pub fn base_index(&self, s: &P::State) -> Option<usize> {
        self.states.get(s)
    }

    /// The sites on a back-door path from the action to the successor (from the SCM's static
    /// graph): when empty, interventional and observational transitions coincide.
    pub fn confounders(&self) -> &[&'static str] {
        self.bridge.confounders()
    }

    /// The number of inference queries memoised, and the time building the tables took.
    pub fn build_stats(&self) -> (usize, Duration) {
        (self.queries, self.build_time)
    }

    /// The rows with no outcome: (state, reflex, action) for which the action's evidence has
    /// probability zero (observational: the reflex never takes it there; counterfactual: it
    /// never takes the reflex). Non-empty only with
    /// [`allow_never_taken`](crate::causal::PomdpBuilder::allow_never_taken): the planner's
    /// model ends the episode there with the lowest reward of the table.
    pub fn never_taken(&self) -> &[NeverTaken<P::State, P::Action>] {
        &self.never_taken
    }

    /// The index of a problem state, or an error naming it.
    fn slot(&self, s: &P::State) -> Result<usize> {
        self.base_index(s).ok_or_else(|| Error::UnknownState {
            state: format!("{s:?}"),
            states: self.states.len(),
        })
    }

    /// Row `r` as outcomes.
    fn entries(&self, r: usize) -> Vec<JointOutcome<P::State, P::Obs>>
    where
        P::State: Clone,
    {
        let mut out = Vec::new();
        self.rows.joint_into(r, &mut out);
        out
    }

    /// The cumulative reflex distribution at the state of index `i`.
    fn reflex_cum_of(&self, i: usize) -> &[f64] {
        &self.reflex_cum[i * self.n_actions..(i + 1) * self.n_actions]
    }

    /// Draws the reflex felt at the state of index `i` with one uniform of `rng`.
    fn draw_reflex(&self, i: usize, rng: &mut Stream) -> Option<P::Action> {
        let cum = self.reflex_cum_of(i);
        let total = cum.last().copied().unwrap_or(1.0);
        let u = rng.random::<f64>() * total;
        let k = cum.iter().position(|c| u < *c).unwrap_or(cum.len() - 1);
        P::Action::from_index(k)
    }

    /// The reflexes felt at the state of index `i` with positive probability, with it.
    fn reflexes(&self, i: usize) -> impl Iterator<Item = (P::Action, f64)> + '_ {
        let mut prev = 0.0;
        self.reflex_cum_of(i)
            .iter()
            .enumerate()
            .filter_map(move |(k, c)| {
                let q = c - prev;
                prev = *c;
                (q > 0.0).then(|| P::Action::from_index(k).map(|a| (a, q)))?
            })
    }
}

/// [`Error::InvalidConfig`] for the first row with no outcome that a planner can reach: under
/// a felt reflex, only rows of a reflex felt with positive probability (the others' states
/// never occur).
fn refuse_never_taken<P: Spec>(
    never: &[NeverTaken<P::State, P::Action>],
    states: &StateIndex<P::State>,
    reflex_cum: &[f64],
    n: usize,
    inference: Inference,
) -> Result<()>
where
    P::State: Eq + Hash,
{
    let reachable = |t: &&NeverTaken<P::State, P::Action>| match t.reflex {
        None => true,
        Some(r) => states.get(&t.state).is_some_and(|i| {
            let k = r.index();
            let before = if k == 0 {
                0.0
            } else {
                reflex_cum[i * n + k - 1]
            };
            reflex_cum[i * n + k] - before > 0.0
        }),
    };
    let mut rows = never.iter().filter(reachable);
    let Some(first) = rows.next() else {
        return Ok(());
    };
    let more = rows.count();
    Err(Error::InvalidConfig {
        param: "never_taken",
        reason: format!(
            "the reflex never takes {:?} at {:?}{} ({} row(s) in all): under these semantics \
             the model has no outcome for it there; call `.allow_never_taken()` before \
             `.tabulate(..)` to end such steps at the worst reward, or check the reflex{}",
            first.action,
            first.state,
            first
                .reflex
                .map_or(String::new(), |r| format!(" after the reflex {r:?}")),
            more + 1,
            match inference {
                Inference::Exact => "",
                Inference::Importance { .. } =>
                    " (with importance sampling, a rare action may only have been missed: \
                     more particles, or exact inference, tell the two apart)",
            }
        ),
    })
}

/// The two semantics whose planner state is the problem's state.
pub trait Markov: Reading {}
impl Markov for crate::causal::Interventional {}
impl Markov for crate::causal::Observational {}

impl<P, Sem> TabulatedPomdp<P, Sem>
where
    P: Spec,
    P::State: Eq + Hash + Ord,
    P::Obs: Ord,
    Sem: Semantics
        + Markov
        + Reading<State<P::State, P::Action> = P::State, Obs<P::Obs, P::Action> = P::Obs>,
{
    /// The outcomes of action `a` from `s`: P(S′, Z | s, ·) under the model's semantics
    /// (interventional or observational; a counterfactual model's `transition` also takes the
    /// felt reflex).
    ///
    /// # Errors
    /// [`Error::UnknownState`] for a state that was not tabulated.
    pub fn transition(
        &self,
        s: &P::State,
        a: P::Action,
    ) -> Result<Vec<JointOutcome<P::State, P::Obs>>> {
        let r = self.slot(s)? * self.n_actions + a.index();
        Ok(self.entries(r))
    }

    /// The exact posterior of `belief` after doing `a` and observing `z`, under the model's
    /// semantics (interventional or observational): Bayes' rule over the tables ([`ExactUpdater`] with a typed action and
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

impl<P: Spec> TabulatedPomdp<P, Counterfactual>
where
    P::State: Eq + Hash,
    P::Obs: Eq,
{
    /// P(reflex | s): the distribution of the reflex the agent feels at `s`.
    ///
    /// # Errors
    /// [`Error::UnknownState`] for a state that was not tabulated.
    pub fn reflex_distribution(&self, s: &P::State) -> Result<Vec<(P::Action, f64)>> {
        let i = self.slot(s)?;
        Ok(self.reflexes(i).collect())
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
    ) -> Result<Vec<JointOutcome<P::State, P::Obs>>> {
        let r = (self.slot(s)? * self.n_actions + reflex.index()) * self.n_actions + a.index();
        Ok(self.entries(r))
    }
}

/// A tabulated model's row count, for reports.
impl<P: Spec, Sem: Semantics> Debug for TabulatedPomdp<P, Sem> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TabulatedPomdp")
            .field("model", &self.bridge.sites.graph.model)
            .field("semantics", &Sem::NAME)
            .field("states", &self.states.len())
            .field("actions", &self.n_actions)
            .field("outcomes", &self.rows.outcome_count())
            .field("never_taken", &self.never_taken.len())
            .finish()
    }
}
