//! The causal bridge: a one-step SCM as a POMDP whose transitions and observations are
//! interventional (CAR-DESPOT), observational (OAR-DESPOT) or counterfactual.
//!
//! A user writes the step as a `#[model]` (the paper's SCM-POMDP: state, action, successor,
//! observation and reward are variables of one SCM), describes it once with
//! [`CausalProblem`], then builds a planner's model by choosing the semantics and how
//! transitions are computed:
//!
//! | | [`tabulate`](Semantic::tabulate) (a finite list of states) | [`sampled`](Semantic::sampled) (any states) |
//! |---|---|---|
//! | [`Interventional`] | P(S′, Z \| S, do(A)) by enumeration or importance sampling | one run under `do(A = a)` per step |
//! | [`Observational`] | P(S′, Z \| S, A = a), conditioning on the action | rejection sampling of runs with A = a |
//! | [`Counterfactual`] | P(S′_a, Z_a \| S, A′ = a′) by the twin-world SCM | the twin-world run, accepted with P(a′) |
//!
//! A tabulated model is a [`FinitePomdp`](crate::pomdp::FinitePomdp) (exact Bayes beliefs,
//! the MDP bound, the exact solvers of [`pomdp::exact`](crate::pomdp::exact)); a sampled one
//! is a [`Pomdp`](crate::pomdp::Pomdp) only, with particle-filter beliefs (the compiler refuses
//! the exact tools for it, saying what to use instead).
//!
//! # What each planner believes
//!
//! The observation site's likelihood under the model's semantics drives the beliefs. The
//! world itself is always the true SCM with the executed action as `do(A = a)` (the agent
//! acts deliberately), evaluated by [`pomdp::evaluate_in`](crate::pomdp::evaluate_in): each
//! planner only receives observations and keeps its own belief.
//!
//! - **CAR** (interventional) predicts P(S′, Z | s, do(a)). Its own choice says nothing about
//!   the confounders: its belief about a hidden confounder moves only with what it observes.
//! - **OAR** (observational) predicts P(S′, Z | s, A = a): it reads its own choice as the
//!   reflex's, so choosing `a` is evidence for the confounder values under which the reflex
//!   picks `a` — a self-delusion that enters both its predictions and its belief updates.
//! - **Counterfactual** feels its reflex a′ before acting (an observation: the reflex is drawn
//!   from the SCM, by the world too) and predicts P(S′_a, Z_a | s, A′ = a′): the reflex is
//!   real evidence about the step's confounders, which it then overrides.
//!
//! **Persistent confounders.** A confounder that lasts over steps (a regime, wind, a worn
//! actuator) is part of the state: the step draws its current value from the previous one
//! (`let wind = sample!(w.wind_given(s.wind))`), the reflex and the outcome depend on it, and
//! the successor carries it on. Beliefs over it then update from every observation. Because
//! the step's draw of the confounder sits on the back-door path A ← wind → S′, OAR's
//! self-delusion persists: believing that choosing `a` means the regime is on, it also
//! believes the regime stays on. A confounder that is only read from the state (drawn after
//! the action, or not at all within the step) is blocked by conditioning on the state: then
//! [`confounders`](TabulatedPomdp::confounders) is empty and OAR and CAR coincide.
//!
//! ```
//! use cardespot::causal::{CausalProblem, CausalStep};
//! use cardespot::models::gridworld::{Action, Grid, Pos, grid_problem, grid_step};
//!
//! let world = Grid::paper();
//! let problem = grid_problem(&world, |s: &Pos| grid_step(&world, *s));
//! let car = problem.interventional().tabulate(world.cells())?;
//! let oar = problem.observational().tabulate(world.cells())?;
//! // The SCM's graph shows the back-door path through the orientation error.
//! assert_eq!(car.confounders(), &["u"]);
//! let goal = |m: &[cardespot::causal::TableEntry<Pos, Pos>]| {
//!     m.iter().find(|t| t.next == world.goal()).map_or(0.0, |t| t.prob)
//! };
//! let p_do = goal(&car.transition(&Pos::new(0, 2), Action::Up)?);
//! let p_see = goal(&oar.transition(&Pos::new(0, 2), Action::Up)?);
//! assert!((p_do - 0.73).abs() < 1e-12 && (p_see - 0.0445 / 0.21).abs() < 1e-12);
//! # Ok::<(), cardespot::Error>(())
//! ```

mod problem;
mod run;
mod sampled;
mod semantics;
mod tabulated;

pub use problem::{
    CausalProblem, CausalStep, NeverTerminal, NoObservation, NoReward, NoRollout, NoUpperBound,
    Observation, ObservationSite, ObservationValue, ObserveWith, Reward, RewardSite, RewardWith,
    RolloutHook, RolloutWith, Sites, Terminal, TerminalWith, UpperBoundHook, UpperBoundWith,
};
pub use sampled::{DEFAULT_MAX_TRIES, SampledPomdp};
pub use semantics::{
    Counterfactual, Interventional, Kind, Markov, Observational, ReflexObs, ReflexState, Semantics,
};
pub use tabulated::{Inference, NeverTaken, TableEntry, Tabular, TabulatedPomdp};

use crate::error::Result;

/// A causal problem with its semantics chosen ([`CausalStep::interventional`],
/// [`CausalStep::observational`], [`CausalStep::counterfactual`]): build the planner's model
/// from it.
#[derive(Debug)]
pub struct Semantic<'p, P, Sem> {
    problem: &'p P,
    _sem: std::marker::PhantomData<Sem>,
}

impl<'p, P, Sem> Semantic<'p, P, Sem> {
    pub(crate) fn new(problem: &'p P) -> Self {
        Semantic {
            problem,
            _sem: std::marker::PhantomData,
        }
    }
}

impl<P: CausalStep, Sem: Semantics> Semantic<'_, P, Sem> {
    /// Tabulates every transition from `states` (every non-terminal state a step can reach,
    /// and the start states) by exact enumeration.
    ///
    /// # Errors
    /// The problem's validation errors ([`CausalStep::resolve`]); [`Error::InvalidQuery`] when
    /// a step reaches a non-terminal state outside `states`; [`Error::InvalidConfig`] for an
    /// empty list, a start state outside it, or rewards outside a given range; inference errors
    /// (a site without finite support, a wrong value type, a site never visited).
    ///
    /// [`Error::InvalidQuery`]: crate::Error::InvalidQuery
    /// [`Error::InvalidConfig`]: crate::Error::InvalidConfig
    pub fn tabulate(
        &self,
        states: impl IntoIterator<Item = P::State>,
    ) -> Result<TabulatedPomdp<P, Sem>>
    where
        P: Tabular,
    {
        TabulatedPomdp::build(self.problem, states, Inference::Exact)
    }

    /// [`tabulate`](Self::tabulate) with a choice of inference (importance sampling for
    /// steps that cannot be enumerated).
    ///
    /// # Errors
    /// As [`tabulate`](Self::tabulate).
    pub fn tabulate_with(
        &self,
        states: impl IntoIterator<Item = P::State>,
        inference: Inference,
    ) -> Result<TabulatedPomdp<P, Sem>>
    where
        P: Tabular,
    {
        TabulatedPomdp::build(self.problem, states, inference)
    }

    /// A model that samples every step from the SCM (no list of states; see
    /// [`SampledPomdp`]). A reward range is required.
    ///
    /// # Errors
    /// The problem's validation errors; [`Error::InvalidConfig`](crate::Error::InvalidConfig)
    /// without a reward range or when the step uses its own observation; the errors of a
    /// probe run of every action from the first start state.
    pub fn sampled(&self) -> Result<SampledPomdp<P, Sem>> {
        SampledPomdp::build(self.problem)
    }
}
