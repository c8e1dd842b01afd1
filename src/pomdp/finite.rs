//! Models with enumerable states: [`FinitePomdp`] (transition lists and observation
//! probabilities, for exact beliefs and MDP solutions) and [`ExplicitPomdp`] (joint outcomes,
//! for exact POMDP solvers).

use crate::error::{Error, Result};
use crate::pomdp::model::{Pomdp, Scored};
use crate::rng::Stream;

/// A [`Pomdp`] whose states can be enumerated: this allows exact Bayes belief updates
/// ([`ExactUpdater`](crate::pomdp::ExactUpdater)) and exact MDP value iteration
/// ([`solve_mdp`](crate::pomdp::solve_mdp)).
#[diagnostic::on_unimplemented(
    message = "`{Self}` has no enumerable states and transition tables",
    label = "this model is simulated, not tabulated",
    note = "exact tools (`ExactUpdater`, `MdpUpperBound`, `ModeMdpPolicy`, `solve_mdp`, \
            `pomdp::exact`) need a `FinitePomdp`: use `ParticleFilter` for beliefs and \
            `TrivialUpperBound`/`ModelUpperBound` for bounds, or tabulate a causal model over \
            its states with `.tabulate(states)`"
)]
pub trait FinitePomdp: Pomdp<Obs: crate::pomdp::DiscreteObs> {
    /// The number of states.
    fn num_states(&self) -> usize;
    /// The index of a state, in `0..num_states()`, or `None` for a state the model does not
    /// have.
    fn state_index(&self, s: &Self::State) -> Option<usize>;
    /// The state with index `i` (`i < num_states()`).
    fn state_from_index(&self, i: usize) -> Self::State;
    /// Appends the outcomes of action `a` from `s` to `out` (the caller clears it). The
    /// probabilities of the outcomes sum to 1; they must agree with [`Pomdp::step`].
    fn transitions(&self, s: &Self::State, a: usize, out: &mut Vec<Transition<Self::State>>);
    /// P(obs | s, a, s′ = `next`): the likelihood an exact belief update weighs a successor by.
    /// Most models' observations depend on the successor and the action only; the causal
    /// bridge's may also depend on the step's hidden confounder, hence on `s`.
    fn obs_prob(&self, obs: Self::Obs, s: &Self::State, a: usize, next: &Self::State) -> f64;
    /// Whether value iteration must consider action `a` (default: all actions). A model may
    /// skip actions that cannot matter under full observability, such as RockSample's sensing.
    fn mdp_action_relevant(&self, a: usize) -> bool {
        let _ = a;
        true
    }

    /// The index of a state, or an error naming it.
    ///
    /// # Errors
    /// [`Error::UnknownState`] for a state the model does not have.
    fn index_of(&self, s: &Self::State) -> Result<usize> {
        self.state_index(s).ok_or_else(|| Error::UnknownState {
            state: format!("{s:?}"),
            states: self.num_states(),
        })
    }
}

/// [`Pomdp::weighted_step`] for a [`FinitePomdp`]: [`Pomdp::step`], then the weight
/// [`FinitePomdp::obs_prob`]. Models with noisy observations implement `weighted_step` with
/// it so that particle filters weigh by the likelihood instead of by matching draws.
///
/// # Errors
/// As [`Pomdp::step`].
#[inline]
pub fn weigh_by_obs_prob<P: FinitePomdp>(
    model: &P,
    s: &P::State,
    a: usize,
    obs: P::Obs,
    rng: &mut Stream,
) -> Result<Option<(P::State, f64)>> {
    let out = model.step(s, a, rng)?;
    if out.terminal {
        return Ok(None);
    }
    let w = model.obs_prob(obs, s, a, &out.next);
    Ok(Some((out.next, w)))
}

/// [`Pomdp::scored_step`] for a [`FinitePomdp`]: [`Pomdp::step`], and the likelihood
/// [`FinitePomdp::obs_prob`] of `obs` at its successor (0 for a step that ends the episode).
///
/// # Errors
/// As [`Pomdp::step`].
#[inline]
pub fn score_by_obs_prob<P: FinitePomdp>(
    model: &P,
    s: &P::State,
    a: usize,
    obs: P::Obs,
    rng: &mut Stream,
) -> Result<Scored<P::State, P::Obs>> {
    let out = model.step(s, a, rng)?;
    let like = if out.terminal {
        0.0
    } else {
        model.obs_prob(obs, s, a, &out.next)
    };
    Ok((out, like))
}

/// One outcome of a transition of a [`FinitePomdp`].
#[derive(Debug, Clone, PartialEq)]
pub struct Transition<S> {
    /// The successor state (meaningless when `terminal`).
    pub next: S,
    /// Its probability.
    pub prob: f64,
    /// The reward of this outcome.
    pub reward: f64,
    /// Whether the episode ends.
    pub terminal: bool,
}

/// One joint outcome (successor and observation) of a step of an [`ExplicitPomdp`].
#[derive(Debug, Clone, PartialEq)]
pub struct JointOutcome<S, O> {
    /// The successor state (meaningless when `terminal`).
    pub next: S,
    /// The observation emitted (meaningless when `terminal`).
    pub obs: O,
    /// P(next, obs | s, a).
    pub prob: f64,
    /// The reward of this outcome.
    pub reward: f64,
    /// Whether the episode ends.
    pub terminal: bool,
}

/// A [`FinitePomdp`] that lists the joint outcomes (successor, observation) of every step:
/// what exact POMDP solvers need ([`exact::solve_pomdp`](crate::pomdp::exact::solve_pomdp),
/// [`exact::planner_value`](crate::pomdp::exact::planner_value)).
pub trait ExplicitPomdp: FinitePomdp {
    /// Appends the joint outcomes of action `a` from `s` to `out` (the caller clears it);
    /// their probabilities sum to 1 and agree with [`Pomdp::step`],
    /// [`FinitePomdp::transitions`] and [`FinitePomdp::obs_prob`].
    fn outcomes(
        &self,
        s: &Self::State,
        a: usize,
        out: &mut Vec<JointOutcome<Self::State, Self::Obs>>,
    );
}
