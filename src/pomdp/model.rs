//! The [`Pomdp`] trait: what a planner needs to know about a model.

use std::fmt::Debug;

use rand::RngExt;

use crate::error::{Error, Result};
use crate::rng::Stream;

/// The outcome of one simulated step.
#[derive(Debug, Clone, PartialEq)]
pub struct Step<S, O> {
    /// The successor state (meaningless when `terminal`).
    pub next: S,
    /// The immediate reward.
    pub reward: f64,
    /// The observation emitted in the successor state (meaningless when `terminal`).
    pub obs: O,
    /// Whether the episode ended with this step.
    pub terminal: bool,
}

/// What [`Pomdp::scored_step`] returns: a step and the likelihood of a given observation in
/// it (a plain pair: an implementation may write `(Step<S, O>, f64)`).
pub type Scored<S, O> = (Step<S, O>, f64);

/// An action together with a value (the C++ code's `ValuedAction`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValuedAction {
    /// The action index, `0..num_actions`.
    pub action: usize,
    /// Its value.
    pub value: f64,
}

/// A partially observable Markov decision process with a determinised simulator.
///
/// Actions are indices `0..num_actions()`. All the randomness of a step, transition and
/// observation alike, comes from the generator passed to [`step`](Pomdp::step). A planner
/// such as DESPOT passes the stream of one *scenario* at one *depth*
/// (`crate::rng::stream(search_seed, scenario, depth)`), the same stream for every action tried
/// at a node, so that a scenario is "a start state plus one random stream per depth"; the
/// simulator of the real world passes its own stream. A step may draw as many numbers as it
/// likes (it is not limited to one uniform as in the C++ code).
///
/// The discount γ belongs to the model ([`discount`](Pomdp::discount)): planners, bounds,
/// simulators and exact solvers all read it from there, so it is given once.
///
/// A step may fail ([`step`](Pomdp::step) returns a [`Result`]): a model whose dynamics are a
/// program (the causal bridge runs an SCM) reports its errors, and planners and simulators
/// pass them on instead of planning with a made-up outcome.
///
/// ```
/// use cardespot::models::tiger::Tiger;
/// use cardespot::pomdp::Pomdp;
/// use cardespot::rng::stream;
///
/// let tiger = Tiger::default();
/// let s = tiger.initial_belief()[0].0;
/// let a = tiger.step(&s, 0, &mut stream(1, 0, 0))?;
/// let b = tiger.step(&s, 0, &mut stream(1, 0, 0))?;
/// assert_eq!(a, b); // same stream, same outcome
/// assert_eq!(a.reward, -1.0); // listening costs 1
/// # Ok::<(), cardespot::Error>(())
/// ```
pub trait Pomdp: Sync {
    /// A world state.
    type State: Clone + Send + Sync + Debug;
    /// An observation. A discrete one (`Eq + Hash`: an enum, an integer, a cell) serves every
    /// planner; a continuous one ([`Continuous`](crate::pomdp::Continuous)) serves the
    /// particle filter, the episode simulator and planners for continuous observations, and
    /// the tree planners refuse it at compile time ([`DiscreteObs`](crate::pomdp::DiscreteObs)).
    type Obs: Copy + PartialEq + crate::pomdp::ObsKey + Send + Sync + Debug;

    /// The number of actions; actions are `0..num_actions()`.
    fn num_actions(&self) -> usize;

    /// The discount γ of returns, in (0, 1).
    fn discount(&self) -> f64;

    /// Simulates action `a` from `s`, drawing all randomness from `rng`.
    ///
    /// # Errors
    /// [`Error::InvalidAction`] for `a ≥ num_actions()`, and whatever the model's dynamics
    /// cannot compute at `s` (the causal bridge reports the SCM's errors).
    fn step(
        &self,
        s: &Self::State,
        a: usize,
        rng: &mut Stream,
    ) -> Result<Step<Self::State, Self::Obs>>;

    /// [`step`](Pomdp::step) together with the likelihood of observing `obs` in it: the same
    /// step (the same draws from `rng`, the same successor, reward and own observation) and
    /// P(obs | the step), a density for a continuous reading. What planners for continuous
    /// observations ([`Pomcpow`](crate::planner::Pomcpow)) weigh a successor by, and what the
    /// default [`weighted_step`](Pomdp::weighted_step) is made of. The likelihood of a step
    /// that ends the episode is not read.
    ///
    /// The default weighs by whether the step's own observation equals `obs` (exact for
    /// noise-free observations, an unbiased but wasteful estimate for noisy ones, useless for
    /// continuous ones): a model with a noisy or real-valued sensor overrides it with the
    /// sensor's probability or density (a [`FinitePomdp`](crate::pomdp::FinitePomdp) with
    /// [`score_by_obs_prob`](crate::pomdp::score_by_obs_prob)).
    ///
    /// # Errors
    /// As [`step`](Pomdp::step).
    fn scored_step(
        &self,
        s: &Self::State,
        a: usize,
        obs: Self::Obs,
        rng: &mut Stream,
    ) -> Result<Scored<Self::State, Self::Obs>> {
        let out = self.step(s, a, rng)?;
        let like = if out.obs == obs { 1.0 } else { 0.0 };
        Ok((out, like))
    }

    /// A particle filter's move: steps `s` with `a` and weighs the successor by the likelihood
    /// of having observed `obs` on the way, `Ok(None)` when the step ends the episode.
    ///
    /// The default is [`scored_step`](Pomdp::scored_step) without the reward and the step's
    /// own observation; a model overrides it only when it can weigh a successor more cheaply
    /// than it can make a whole step.
    ///
    /// # Errors
    /// As [`step`](Pomdp::step).
    fn weighted_step(
        &self,
        s: &Self::State,
        a: usize,
        obs: Self::Obs,
        rng: &mut Stream,
    ) -> Result<Option<(Self::State, f64)>> {
        let (out, like) = self.scored_step(s, a, obs, rng)?;
        if out.terminal {
            return Ok(None);
        }
        Ok(Some((out.next, like)))
    }

    /// The initial belief as weighted states (weights need not be normalised).
    fn initial_belief(&self) -> Vec<(Self::State, f64)>;

    /// What the agent observes of the start state before its first action, if anything: a
    /// deterministic function of the start state (the causal bridge's counterfactual planner
    /// feels its first reflex). The simulator keeps the particles of the initial belief whose
    /// initial observation matches the world's. Default: nothing.
    fn initial_obs(&self, s: &Self::State) -> Option<Self::Obs> {
        let _ = s;
        None
    }

    /// The true start state of an episode; by default a draw from the initial belief.
    ///
    /// # Errors
    /// [`Error::InvalidBelief`] when the initial belief is empty or its weights are not
    /// finite, non-negative and of positive sum.
    fn initial_state(&self, rng: &mut Stream) -> Result<Self::State> {
        draw_weighted(&self.initial_belief(), rng)
    }

    /// The largest immediate reward of any step (for the trivial upper bound
    /// `max_reward / (1 − γ)`).
    fn max_reward(&self) -> f64;

    /// The action whose smallest immediate reward is largest, with that reward (for the
    /// trivial lower bound `value / (1 − γ)`).
    fn best_worst_action(&self) -> ValuedAction;

    /// Hook: the model's own rollout (default) policy for a set of particles at one node, or
    /// `None` to let the caller choose (a uniformly random action). Used by
    /// [`ModelPolicy`](crate::planner::ModelPolicy).
    fn default_action(&self, states: &[Self::State], rng: &mut Stream) -> Option<usize> {
        let _ = (states, rng);
        None
    }

    /// Hook: whether action `a` is legal in state `s` (default: every action is).
    ///
    /// Legality narrows a planner's search; it does not change the dynamics, and
    /// [`step`](Pomdp::step) must still accept every action in `0..num_actions()`. It should
    /// depend only on what the agent knows (the same for every state its belief can hold,
    /// such as the robot's own position): planners take an action as legal at a belief when
    /// it is legal in **every** particle they hold there, and fall back to all actions when no
    /// action is. Rollout policies ([`RandomPolicy`](crate::planner::RandomPolicy)) draw
    /// among the actions legal in the state they roll out.
    fn legal(&self, s: &Self::State, a: usize) -> bool {
        let _ = (s, a);
        true
    }

    /// Hook: an upper bound on the optimal discounted value from state `s` (full observability
    /// is allowed), or `None` for the trivial bound. Used by
    /// [`ModelUpperBound`](crate::planner::ModelUpperBound).
    fn state_upper_bound(&self, s: &Self::State) -> Option<f64> {
        let _ = s;
        None
    }
}

/// One draw from weighted states, by a scan of the cumulative weights.
///
/// # Errors
/// [`Error::InvalidBelief`] when `weighted` is empty or its weights are not finite,
/// non-negative and of positive sum.
pub fn draw_weighted<S: Clone>(weighted: &[(S, f64)], rng: &mut Stream) -> Result<S> {
    let total: f64 = weighted.iter().map(|(_, w)| w).sum();
    if weighted.iter().any(|(_, w)| !(w.is_finite() && *w >= 0.0)) || total.is_nan() || total <= 0.0
    {
        return Err(Error::InvalidBelief(format!(
            "cannot draw from {} weighted states: the weights must be finite, non-negative and \
             sum to a positive number",
            weighted.len()
        )));
    }
    let mut u = rng.random::<f64>() * total;
    for (s, w) in weighted {
        if u < *w {
            return Ok(s.clone());
        }
        u -= w;
    }
    // Rounding left `u` past the last weight: the last state with positive weight.
    let last = weighted.iter().rev().find(|(_, w)| *w > 0.0);
    Ok(last.map_or_else(
        || weighted[weighted.len() - 1].0.clone(),
        |(s, _)| s.clone(),
    ))
}

/// Whether action `a` is [legal](Pomdp::legal) in every one of `states`.
#[inline]
pub fn legal_in_all<P: Pomdp + ?Sized>(model: &P, states: &[P::State], a: usize) -> bool {
    states.iter().all(|s| model.legal(s, a))
}

/// The actions a planner may choose at a belief holding `states`, in increasing order, into
/// `out` (cleared first): those [legal](Pomdp::legal) in every state, or every action when
/// no action is.
pub fn legal_actions_into<P: Pomdp + ?Sized>(model: &P, states: &[P::State], out: &mut Vec<usize>) {
    out.clear();
    out.extend((0..model.num_actions()).filter(|&a| legal_in_all(model, states, a)));
    if out.is_empty() {
        out.extend(0..model.num_actions());
    }
}

/// The discounted return of the reward `r` at every step forever, r / (1 − γ): the value of
/// one particle under the trivial bounds.
#[inline]
pub(crate) fn forever(r: f64, discount: f64) -> f64 {
    r / (1.0 - discount)
}

/// Checks an action index against `model.num_actions()`.
///
/// # Errors
/// [`Error::InvalidAction`] when `a` is out of range.
#[inline]
pub fn check_action<P: Pomdp + ?Sized>(model: &P, a: usize) -> Result<()> {
    let n = model.num_actions();
    if a < n {
        Ok(())
    } else {
        Err(Error::InvalidAction {
            action: a,
            actions: n,
        })
    }
}

/// [`Pomdp::weighted_step`] with its likelihood checked: what every particle updater calls.
///
/// # Errors
/// The step's errors, and [`Error::InvalidQuery`] naming a NaN, infinite or negative
/// likelihood (which no weight can be formed from).
#[inline]
pub(crate) fn checked_weighted_step<P: Pomdp + ?Sized>(
    model: &P,
    s: &P::State,
    a: usize,
    obs: P::Obs,
    rng: &mut Stream,
) -> Result<Option<(P::State, f64)>> {
    let out = model.weighted_step(s, a, obs, rng)?;
    if let Some((_, like)) = &out
        && !(like.is_finite() && *like >= 0.0)
    {
        return Err(Error::InvalidQuery(format!(
            "the model's weighted step from {s:?} with action {a} gave the observation {obs:?} \
             the likelihood {like}: a likelihood must be finite and ≥ 0; check the model's \
             weighted_step (or its observation probability)"
        )));
    }
    Ok(out)
}
