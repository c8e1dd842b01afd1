//! [`TablePomdp`]: a POMDP given by its tables, kept apart from any model (as POMDPTools'
//! `SparseTabularPOMDP`): a list of states, for every state and action a row of joint outcomes
//! (successor, observation, probability, reward, terminal), the initial belief and γ.
//!
//! It is a [`FinitePomdp`] and an [`ExplicitPomdp`], so every exact tool applies (exact Bayes
//! beliefs, the MDP bound, `pomdp::exact`), and a step draws one outcome of its row with one
//! uniform of the scenario's stream. Build one from rows with [`TablePomdp::builder`], or
//! tabulate any explicit model with [`TablePomdp::from_explicit`].

mod rows;

use std::fmt::Debug;
use std::hash::Hash;

use ahash::AHashMap;

use crate::error::{Error, Result};
use crate::pomdp::finite::{ExplicitPomdp, FinitePomdp, JointOutcome, Transition};
use crate::pomdp::model::{Pomdp, Step, ValuedAction, check_action};
use crate::pomdp::score_by_obs_prob;
use crate::rng::Stream;

pub(crate) use rows::{Rows, StateIndex};

/// The most a row's probabilities may sum away from 1.
const SUM_TOLERANCE: f64 = 1e-9;

/// A POMDP given by its tables: a list of states, for every state and action a row of joint
/// outcomes (successor, observation, probability, reward, terminal), the initial belief and γ.
/// States need `Eq + Hash`; a state's index is its place in the order states were first given.
/// A step draws one outcome of its row with one uniform of the scenario's stream.
///
/// ```
/// use cardespot::pomdp::{JointOutcome, Pomdp, TablePomdp, exact};
///
/// // A machine that is fine or worn; inspecting (action 0) shows its state with 0.9, replacing
/// // (action 1) costs 5 and makes it fine, running a worn machine costs 10 a step.
/// let out = |next, obs, prob, reward| JointOutcome { next, obs, prob, reward, terminal: false };
/// let mut b = TablePomdp::builder(2, 0.9);
/// for s in ["fine", "worn"] {
///     let cost = if s == "worn" { -10.0 } else { 0.0 };
///     let (right, wrong) = (s == "worn", s != "worn");
///     b.row(s, 0, [out(s, right, 0.9, cost - 1.0), out(s, wrong, 0.1, cost - 1.0)]);
///     b.row(s, 1, [out("fine", false, 1.0, -5.0)]);
/// }
/// let machine = b.initial_belief([("fine", 0.5), ("worn", 0.5)]).build()?;
/// // One step to go: replacing (−5) beats inspecting (−1 − 0.5·10 = −6).
/// let v1 = exact::solve_pomdp(&machine, 1, 1_000)?.value;
/// assert!((v1 - -5.0).abs() < 1e-12);
/// # Ok::<(), cardespot::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct TablePomdp<S, Z> {
    states: StateIndex<S>,
    /// Row `i · num_actions + a` holds the outcomes of action `a` from state `i`.
    rows: Rows<S, Z>,
    n_actions: usize,
    discount: f64,
    initial: Vec<(S, f64)>,
    max_reward: f64,
    best_worst: ValuedAction,
}

/// A row as given: the state, the action and its outcomes.
type GivenRow<S, Z> = (S, usize, Vec<JointOutcome<S, Z>>);

/// Builds a [`TablePomdp`] row by row ([`TablePomdp::builder`]); nothing is checked until
/// [`build`](Self::build).
#[derive(Debug, Clone)]
pub struct TableBuilder<S, Z> {
    n_actions: usize,
    discount: f64,
    rows: Vec<GivenRow<S, Z>>,
    initial: Vec<(S, f64)>,
}

impl<S, Z> TablePomdp<S, Z>
where
    S: Clone + Eq + Hash + Debug + Send + Sync,
    Z: Copy + Eq + Hash + Debug + Send + Sync,
{
    /// A builder for a table with `num_actions` actions and discount `discount`.
    pub fn builder(num_actions: usize, discount: f64) -> TableBuilder<S, Z> {
        TableBuilder {
            n_actions: num_actions,
            discount,
            rows: Vec::new(),
            initial: Vec::new(),
        }
    }

    /// The tables of `model`: its states in index order, the joint outcomes of every state and
    /// action, its initial belief and γ. The model's hooks are not tables and are not kept (a
    /// rollout policy, legal actions, a state's upper bound, `mdp_action_relevant`).
    ///
    /// # Errors
    /// As [`TableBuilder::build`]: a model whose outcomes do not sum to 1, lead to a state it
    /// does not enumerate, or have non-finite rewards; and [`Error::InvalidConfig`] for a model
    /// that observes its start state ([`Pomdp::initial_obs`], as a counterfactual planner feels
    /// its first reflex), which a table does not hold.
    pub fn from_explicit<P>(model: &P) -> Result<Self>
    where
        P: ExplicitPomdp<State = S, Obs = Z>,
    {
        if let Some((s, _)) = model
            .initial_belief()
            .iter()
            .find(|(s, _)| model.initial_obs(s).is_some())
        {
            return Err(Error::InvalidConfig {
                param: "model",
                reason: format!(
                    "the model observes its start state {s:?} before the first step (initial_obs); \
                     a table POMDP has no initial observation, so planning on it would not be \
                     planning on the model"
                ),
            });
        }
        let mut b = Self::builder(model.num_actions(), model.discount());
        let mut out = Vec::new();
        for i in 0..model.num_states() {
            let s = model.state_from_index(i);
            for a in 0..model.num_actions() {
                out.clear();
                model.outcomes(&s, a, &mut out);
                b.row(s.clone(), a, out.iter().cloned());
            }
        }
        b.initial_belief(model.initial_belief()).build()
    }

    /// The states, in index order.
    pub fn states(&self) -> &[S] {
        self.states.states()
    }

    /// The joint outcomes of action `a` from `s`.
    ///
    /// # Errors
    /// [`Error::UnknownState`] for a state the table does not have, [`Error::InvalidAction`]
    /// for an action out of range.
    pub fn outcomes_of(&self, s: &S, a: usize) -> Result<Vec<JointOutcome<S, Z>>> {
        check_action(self, a)?;
        let i = self.index_of(s)?;
        let mut out = Vec::new();
        self.rows.joint_into(i * self.n_actions + a, &mut out);
        Ok(out)
    }

    #[inline]
    fn row_of(&self, s: &S, a: usize) -> Option<usize> {
        let i = self.states.get(s)?;
        (a < self.n_actions).then_some(i * self.n_actions + a)
    }
}

impl<S, Z> TableBuilder<S, Z>
where
    S: Clone + Eq + Hash + Debug + Send + Sync,
    Z: Copy + Eq + Hash + Debug + Send + Sync,
{
    /// The outcomes of action `a` from state `s` (a state is added the first time it is
    /// named). Outcomes keep their order; a successor that ends the episode need not be a
    /// state of the table.
    pub fn row(
        &mut self,
        s: S,
        a: usize,
        outcomes: impl IntoIterator<Item = JointOutcome<S, Z>>,
    ) -> &mut Self {
        self.rows.push((s, a, outcomes.into_iter().collect()));
        self
    }

    /// The initial belief as weighted states (weights need not be normalised).
    pub fn initial_belief(&mut self, belief: impl IntoIterator<Item = (S, f64)>) -> &mut Self {
        self.initial = belief.into_iter().collect();
        self
    }

    /// Checks the tables and builds the POMDP.
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] naming the state and action at fault: a discount outside
    /// (0, 1); no action; a row given twice or missing; a probability that is negative or not
    /// finite, or a row whose probabilities do not sum to 1 (within 1e-9); a non-terminal
    /// successor that is not a state of the table; a reward that is not finite; an empty
    /// initial belief, one with a state the table does not have, or weights that are not
    /// finite, non-negative and of positive sum.
    pub fn build(&self) -> Result<TablePomdp<S, Z>> {
        let bad = |param: &'static str, reason: String| Error::InvalidConfig { param, reason };
        if !(self.discount > 0.0 && self.discount < 1.0) {
            return Err(bad(
                "discount",
                format!("γ must lie strictly between 0 and 1, got {}", self.discount),
            ));
        }
        let n = self.n_actions;
        if n == 0 || n > u32::MAX as usize {
            return Err(bad(
                "num_actions",
                format!("a table needs 1 to 2³² − 1 actions, got {n}"),
            ));
        }
        let states = StateIndex::new(self.rows.iter().map(|(s, _, _)| s.clone()));
        let mut slots: Vec<Option<&[JointOutcome<S, Z>]>> = vec![None; states.len() * n];
        for (s, a, outcomes) in &self.rows {
            if *a >= n {
                return Err(bad(
                    "row",
                    format!("the row of {s:?} names action {a}, but there are {n} actions"),
                ));
            }
            let slot = &mut slots[states.get(s).unwrap_or(0) * n + a];
            if slot.is_some() {
                return Err(bad(
                    "row",
                    format!("the row of {s:?} and action {a} is given twice"),
                ));
            }
            *slot = Some(outcomes);
        }
        let mut rows = Rows::default();
        let mut max_reward = f64::NEG_INFINITY;
        let mut worst = vec![f64::INFINITY; n];
        for (r, slot) in slots.iter().enumerate() {
            let (s, a) = (&states.states()[r / n], r % n);
            let Some(outcomes) = slot else {
                return Err(bad(
                    "row",
                    format!("no row for {s:?} and action {a}: give every state a row per action"),
                ));
            };
            let mut sum = 0.0;
            let mut terminal_of = AHashMap::new();
            for o in *outcomes {
                if !(o.prob.is_finite() && o.prob >= 0.0) {
                    return Err(bad(
                        "row",
                        format!(
                            "the row of {s:?} and action {a} has probability {} for {:?}",
                            o.prob, o.next
                        ),
                    ));
                }
                if !o.reward.is_finite() {
                    return Err(bad(
                        "row",
                        format!(
                            "the row of {s:?} and action {a} has reward {} for {:?}: rewards must be finite",
                            o.reward, o.next
                        ),
                    ));
                }
                if *terminal_of.entry(&o.next).or_insert(o.terminal) != o.terminal {
                    return Err(bad(
                        "row",
                        format!(
                            "the row of {s:?} and action {a} has {:?} both as a terminal successor and as one that goes on: a successor ends the episode or it does not",
                            o.next
                        ),
                    ));
                }
                if !o.terminal && !states.contains(&o.next) {
                    return Err(bad(
                        "row",
                        format!(
                            "the row of {s:?} and action {a} leads to {:?}, which has no row of its own: give it rows, or mark the outcome terminal",
                            o.next
                        ),
                    ));
                }
                sum += o.prob;
                max_reward = max_reward.max(o.reward);
                worst[a] = worst[a].min(o.reward);
                rows.push(o.next.clone(), o.obs, o.prob, o.reward, o.terminal);
            }
            if (sum - 1.0).abs() > SUM_TOLERANCE {
                return Err(bad(
                    "row",
                    format!(
                        "the probabilities of the row of {s:?} and action {a} sum to {sum}, not 1"
                    ),
                ));
            }
            rows.close_row();
        }
        if self.initial.is_empty() {
            return Err(bad(
                "initial_belief",
                "the initial belief is empty: give weighted start states".into(),
            ));
        }
        let total: f64 = self.initial.iter().map(|(_, w)| w).sum();
        for (s, w) in &self.initial {
            if !(w.is_finite() && *w >= 0.0) {
                return Err(bad(
                    "initial_belief",
                    format!("state {s:?} has weight {w}; weights must be finite and ≥ 0"),
                ));
            }
            if !states.contains(s) {
                return Err(bad(
                    "initial_belief",
                    format!("the start state {s:?} has no rows"),
                ));
            }
        }
        if !(total > 0.0 && total.is_finite()) {
            return Err(bad(
                "initial_belief",
                format!("the weights of the initial belief sum to {total}"),
            ));
        }
        let best_worst = worst.iter().enumerate().fold(
            ValuedAction {
                action: 0,
                value: f64::NEG_INFINITY,
            },
            |best, (a, &w)| {
                if w > best.value {
                    ValuedAction {
                        action: a,
                        value: w,
                    }
                } else {
                    best
                }
            },
        );
        Ok(TablePomdp {
            states,
            rows,
            n_actions: n,
            discount: self.discount,
            initial: self.initial.clone(),
            max_reward,
            best_worst,
        })
    }
}

impl<S, Z> Pomdp for TablePomdp<S, Z>
where
    S: Clone + Eq + Hash + Debug + Send + Sync,
    Z: Copy + Eq + Hash + Debug + Send + Sync,
{
    type State = S;
    type Obs = Z;

    fn num_actions(&self) -> usize {
        self.n_actions
    }

    fn discount(&self) -> f64 {
        self.discount
    }

    #[inline]
    fn step(&self, s: &S, a: usize, rng: &mut Stream) -> Result<Step<S, Z>> {
        check_action(self, a)?;
        let r = self.index_of(s)? * self.n_actions + a;
        // Every row has an outcome (checked when built).
        let o = self.rows.draw(r, rng).ok_or_else(|| {
            Error::InvalidQuery(format!("the row of {s:?} and action {a} is empty"))
        })?;
        Ok(Step {
            next: o.next.clone(),
            reward: o.reward,
            obs: o.obs,
            terminal: o.terminal,
        })
    }

    fn scored_step(&self, s: &S, a: usize, obs: Z, rng: &mut Stream) -> Result<(Step<S, Z>, f64)> {
        score_by_obs_prob(self, s, a, obs, rng)
    }

    fn initial_belief(&self) -> Vec<(S, f64)> {
        self.initial.clone()
    }

    fn max_reward(&self) -> f64 {
        self.max_reward
    }

    fn best_worst_action(&self) -> ValuedAction {
        self.best_worst
    }
}

impl<S, Z> FinitePomdp for TablePomdp<S, Z>
where
    S: Clone + Eq + Hash + Debug + Send + Sync,
    Z: Copy + Eq + Hash + Debug + Send + Sync,
{
    fn num_states(&self) -> usize {
        self.states.len()
    }

    fn state_index(&self, s: &S) -> Option<usize> {
        self.states.get(s)
    }

    fn state_from_index(&self, i: usize) -> S {
        self.states.states()[i].clone()
    }

    fn transitions(&self, s: &S, a: usize, out: &mut Vec<Transition<S>>) {
        if let Some(r) = self.row_of(s, a) {
            self.rows.transitions_map(r, Clone::clone, out);
        }
    }

    fn obs_prob(&self, obs: Z, s: &S, a: usize, next: &S) -> f64 {
        self.row_of(s, a)
            .map_or(0.0, |r| self.rows.obs_given_next(r, next, &obs))
    }
}

impl<S, Z> ExplicitPomdp for TablePomdp<S, Z>
where
    S: Clone + Eq + Hash + Debug + Send + Sync,
    Z: Copy + Eq + Hash + Debug + Send + Sync,
{
    fn outcomes(&self, s: &S, a: usize, out: &mut Vec<JointOutcome<S, Z>>) {
        if let Some(r) = self.row_of(s, a) {
            self.rows.joint_into(r, out);
        }
    }
}

#[cfg(test)]
mod tests;
