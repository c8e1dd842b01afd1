//! [`CausalStep`]: a causal problem described once, read under any semantics; and
//! [`PomdpBuilder`], the problem with its semantics chosen, from which a planner's model is
//! built (tabulated or sampled).

use std::fmt::Debug;
use std::hash::Hash;

use crate::causal::sampled::SampledPomdp;
use crate::causal::semantics::{Counterfactual, Interventional, Observational, Semantics};
use crate::causal::tabulated::{Inference, TabulatedPomdp};
use crate::effects::Model;
use crate::error::Result;
use crate::value::Category;

/// A causal problem, described once ([`CausalProblem`](crate::causal::CausalProblem) is the
/// builder that implements it): read it with interventional, observational or counterfactual
/// semantics and build a planner's model from it.
///
/// Name it in a function that returns a problem, by its three associated types:
/// `fn ward(w: &Ward) -> impl CausalStep<State = Patient, Action = Care, Obs = Reading> + '_`.
///
/// - `State`: the SCM's return type, `Clone + Debug + Send + Sync` (a tabulated model also
///   needs it `Eq + Hash + Ord`; a sampled one nothing more: a continuous pose is fine);
/// - `Action`: the action site's type, a `#[derive(Category)]` enum;
/// - `Obs`: the observation's type, `Copy + Eq + Hash + Debug`.
///
/// They are declared by the crate-private description the trait extends, which is why this
/// page lists only the three readings; users do not implement it (every `CausalProblem`
/// whose action, observation and reward are given does).
pub trait CausalStep: Spec {
    /// Interventional semantics, P(S′, Z | S, do(A = a)): CAR-DESPOT's model.
    fn interventional(&self) -> PomdpBuilder<'_, Self, Interventional> {
        PomdpBuilder::new(self)
    }

    /// Observational semantics, P(S′, Z | S, A = a): OAR-DESPOT's model.
    fn observational(&self) -> PomdpBuilder<'_, Self, Observational> {
        PomdpBuilder::new(self)
    }

    /// Counterfactual semantics, P(S′_a, Z_a | S, A′ = a′), the reflex felt first.
    fn counterfactual(&self) -> PomdpBuilder<'_, Self, Counterfactual> {
        PomdpBuilder::new(self)
    }
}

impl<P: Spec> CausalStep for P {}

/// Everything the bridge reads from a causal problem (crate-private: implemented by
/// [`CausalProblem`](crate::causal::CausalProblem) once its action, observation and reward
/// are given).
pub trait Spec: Clone + Sync {
    /// A world state (the SCM's return type).
    type State: Clone + Debug + Send + Sync + 'static;
    /// The action type.
    type Action: Category + Eq + Hash + Debug + Send + Sync;
    /// The observation type.
    type Obs: crate::causal::parts::ObservationValue;
    /// The one-step SCM.
    type Model: Model<f64, Output = Self::State>;

    /// The one-step SCM from `s`.
    fn model(&self, s: &Self::State) -> Self::Model;
    /// The action site's name.
    fn action_site(&self) -> &str;
    /// The observation site's name, if the observation is a site.
    fn observation_site(&self) -> Option<&str>;
    /// The reward site's name, if the reward is a site.
    fn reward_site(&self) -> Option<&str>;
    /// The observation of a step, from the observation site's captured value if it is one.
    fn observation(
        &self,
        s: &Self::State,
        a: Self::Action,
        next: &Self::State,
        captured: Option<Self::Obs>,
    ) -> Option<Self::Obs>;
    /// The reward of a step, from the reward site's captured value if it is one.
    fn reward(
        &self,
        s: &Self::State,
        a: Self::Action,
        next: &Self::State,
        captured: Option<f64>,
    ) -> Option<f64>;
    /// Whether `next` ends the episode.
    fn is_terminal(&self, next: &Self::State) -> bool;
    /// The user's upper bound on the value of `s`, if given.
    fn upper_bound_at(&self, s: &Self::State) -> Option<f64>;
    /// The user's rollout action at `s`, if given.
    fn rollout_at(&self, s: &Self::State) -> Option<Self::Action>;
    /// Whether the user's legality rule allows `a` in `s` (true without a rule).
    fn legal_at(&self, s: &Self::State, a: Self::Action) -> bool;
    /// The initial belief as given.
    fn initial(&self) -> &[(Self::State, f64)];
    /// The discount as given (checked when a model is built).
    fn gamma(&self) -> f64;
    /// The reward range, if given.
    fn given_reward_range(&self) -> Option<(f64, f64)>;
    /// The exogenous site names, if given.
    fn given_exogenous(&self) -> Option<&[String]>;

    /// The number of actions.
    fn num_actions(&self) -> usize {
        Self::Action::COUNT.unwrap_or(0)
    }
}

/// A causal problem with its semantics chosen ([`CausalStep::interventional`],
/// [`CausalStep::observational`], [`CausalStep::counterfactual`]): build the planner's model
/// from it, tabulated over a list of states or sampled from the SCM at every step.
#[derive(Debug)]
pub struct PomdpBuilder<'p, P, Sem> {
    problem: &'p P,
    allow_never_taken: bool,
    _sem: std::marker::PhantomData<Sem>,
}

impl<'p, P, Sem> PomdpBuilder<'p, P, Sem> {
    pub(crate) fn new(problem: &'p P) -> Self {
        PomdpBuilder {
            problem,
            allow_never_taken: false,
            _sem: std::marker::PhantomData,
        }
    }

    /// Accepts actions the reflex never takes (observational semantics: P(A = a | s) = 0):
    /// the tabulated model then ends the episode there with the table's lowest reward ("never
    /// tried, so avoided", what a model fitted to the reflex's data can say of them), and
    /// lists them ([`TabulatedPomdp::never_taken`]). Without it such a row is an error, since
    /// the model knows nothing of that action there.
    #[must_use]
    pub fn allow_never_taken(mut self) -> Self {
        self.allow_never_taken = true;
        self
    }
}

impl<P: CausalStep, Sem: Semantics> PomdpBuilder<'_, P, Sem> {
    /// Tabulates every transition from `states` (every non-terminal state a step can reach,
    /// and the start states) by exact enumeration.
    ///
    /// # Errors
    /// The problem's validation errors (a discount outside (0, 1), a site the step does not
    /// have, an invalid initial belief, …); [`Error::InvalidQuery`] when a step reaches a
    /// non-terminal state outside `states`; [`Error::InvalidConfig`] for an empty list, a
    /// start state outside it, rewards outside a given range, or an action the reflex never
    /// takes at a state (see [`allow_never_taken`](Self::allow_never_taken)); inference
    /// errors (a site without finite support, a wrong value type, a site never visited).
    ///
    /// [`Error::InvalidQuery`]: crate::Error::InvalidQuery
    /// [`Error::InvalidConfig`]: crate::Error::InvalidConfig
    pub fn tabulate(
        &self,
        states: impl IntoIterator<Item = P::State>,
    ) -> Result<TabulatedPomdp<P, Sem>>
    where
        P::State: Eq + Hash + Ord,
        P::Obs: Ord,
    {
        TabulatedPomdp::build(
            self.problem,
            states,
            Inference::Exact,
            self.allow_never_taken,
        )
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
        P::State: Eq + Hash + Ord,
        P::Obs: Ord,
    {
        TabulatedPomdp::build(self.problem, states, inference, self.allow_never_taken)
    }

    /// A model that samples every step from the SCM (no list of states; see
    /// [`SampledPomdp`]). A reward range is required. It cannot know in advance which actions
    /// the reflex never takes: a step whose action has no outcome ends at the worst reward,
    /// whether or not [`allow_never_taken`](Self::allow_never_taken) was called (tabulate to
    /// have such rows refused).
    ///
    /// # Errors
    /// The problem's validation errors; [`Error::InvalidConfig`](crate::Error::InvalidConfig)
    /// without a reward range or when the step uses its own observation; the errors of a
    /// probe run of every action from the first start state.
    pub fn sampled(&self) -> Result<SampledPomdp<P, Sem>> {
        SampledPomdp::build(self.problem)
    }
}
