//! [`CausalProblem`]: the user's one-step SCM and what turns it into a POMDP, built once.

use std::fmt::Debug;
use std::hash::Hash;
use std::marker::PhantomData;
use std::sync::Arc;

use crate::causal::{Counterfactual, Interventional, Observational, Semantic};
use crate::effects::{Graph, Model, ModelInfo, SiteInfo, SiteKind};
use crate::error::{Error, Result};
use crate::value::{Category, SiteValue};

/// A causal POMDP written as a one-step SCM: the builder a user starts from.
///
/// The step is a `#[model]` function of the current state that returns the successor; one of
/// its sites is the agent's **action** (values of a [`Category`] type), the **observation** is
/// another site (a noisy sensor, possibly depending on the successor, the action and even the
/// step's confounder) or a computation, and so is the **reward**. Everything is given once,
/// the discount included; the semantics (interventional, observational, counterfactual) and
/// how transitions are computed (tabulated or sampled) are chosen afterwards, so one problem
/// serves CAR-, OAR- and counterfactual planners and the world they are judged in:
///
/// ```
/// use cardespot::causal::{CausalProblem, CausalStep};
/// use cardespot::prelude::*;
///
/// #[derive(Category, Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
/// enum Act { Stay, Go }
///
/// /// A hidden coin u makes the robot want to go and makes going fail.
/// #[model]
/// fn step(s: bool) -> bool {
///     let u = sample!(Bernoulli::new(0.3)?);
///     let a = sample!(Categorical::<Act>::new(if u { &[0.1, 0.9] } else { &[0.8, 0.2] })?);
///     let moved = sample!(Bernoulli::new(match (a, u) {
///         (Act::Go, false) => 0.9,
///         (Act::Go, true) => 0.2,
///         (Act::Stay, _) => 0.0,
///     })?);
///     s || moved
/// }
///
/// let problem = CausalProblem::new(|s: &bool| step(*s))
///     .action::<Act>("a")
///     .observe(|_s, _a, next: &bool| *next)
///     .reward(|_s, a, next: &bool| if *next { 10.0 } else { -1.0 } - if a == Act::Go { 1.0 } else { 0.0 })
///     .terminal(|next: &bool| *next)
///     .initial_belief([(false, 1.0)])
///     .discount(0.9);
/// let car = problem.interventional().tabulate([false])?;
/// let oar = problem.observational().tabulate([false])?;
/// // Doing: P(moved | do(Go)) = 0.7·0.9 + 0.3·0.2; seeing: the reflex Go reveals u.
/// let p_do = car.transition(&false, Act::Go)?.iter().find(|t| t.next).unwrap().prob;
/// let p_see = oar.transition(&false, Act::Go)?.iter().find(|t| t.next).unwrap().prob;
/// assert!((p_do - 0.69).abs() < 1e-12);
/// assert!((p_see - (0.7 * 0.2 * 0.9 + 0.3 * 0.9 * 0.2) / (0.7 * 0.2 + 0.3 * 0.9)).abs() < 1e-12);
/// # Ok::<(), cardespot::Error>(())
/// ```
///
/// Nothing is checked until a semantics is chosen and the model built
/// ([`Semantic::tabulate`](crate::causal::Semantic::tabulate),
/// [`Semantic::sampled`](crate::causal::Semantic::sampled)): then every name, the discount,
/// the initial belief and the reward range are validated, and the errors name what is wrong.
#[derive(Clone)]
pub struct CausalProblem<
    S,
    A,
    F,
    O = NoObservation,
    R = NoReward,
    T = NeverTerminal,
    U = NoUpperBound,
    G = NoRollout,
> {
    step: F,
    action: String,
    observation: O,
    reward: R,
    terminal: T,
    upper: U,
    rollout: G,
    initial: Vec<(S, f64)>,
    discount: f64,
    reward_range: Option<(f64, f64)>,
    exogenous: Option<Vec<String>>,
    legal: Option<LegalFn<S, A>>,
    _action: PhantomData<fn() -> A>,
}

/// A legality rule `f(s, a)`.
type LegalFn<S, A> = Arc<dyn Fn(&S, A) -> bool + Send + Sync>;

/// No observation given yet (a problem needs [`CausalProblem::observe`] or
/// [`CausalProblem::observation`]).
#[derive(Clone, Copy, Debug, Default)]
pub struct NoObservation;

/// No reward given yet (a problem needs [`CausalProblem::reward`] or
/// [`CausalProblem::reward_site`]).
#[derive(Clone, Copy, Debug, Default)]
pub struct NoReward;

/// The default termination rule: no state ends the episode.
#[derive(Clone, Copy, Debug, Default)]
pub struct NeverTerminal;

/// An observation computed from the step: `f(s, a, s′)` (noise-free).
#[derive(Clone, Copy, Debug)]
pub struct ObserveWith<G>(G);

/// An observation that is a site of the step (a sensor), of value type `Z`.
#[derive(Clone, Debug)]
pub struct ObservationSite<Z> {
    name: String,
    _z: PhantomData<fn() -> Z>,
}

/// A reward computed from the step: `f(s, a, s′)`.
#[derive(Clone, Copy, Debug)]
pub struct RewardWith<G>(G);

/// A reward that is a site of the step (`f64` values).
#[derive(Clone, Debug)]
pub struct RewardSite {
    name: String,
}

/// A termination rule `f(s′)`.
#[derive(Clone, Copy, Debug)]
pub struct TerminalWith<G>(G);

/// What the value of an observation site must be: a site value that planners can group
/// particles by (equal readings share a branch of the tree). Implemented for every type that
/// qualifies; it exists so that [`CausalProblem::observation`] refuses any other type where
/// it is named.
#[diagnostic::on_unimplemented(
    message = "`{Self}` cannot be the value of an observation site",
    label = "planners group particles by equal observations",
    note = "an observation site's values must be `SiteValue + Copy + Eq + Hash + Debug`: a \
            `bool`, an integer (`u8`–`u32`, `usize`, `i8`–`i64`), a `#[derive(Category)]` enum or a \
            `#[derive(SiteValue)]` struct of those; not `f64`, whose readings planners could not \
            group: discretise a continuous reading in the model and observe that site"
)]
pub trait ObservationValue: SiteValue + Copy + Eq + Hash + Debug + Send + Sync + 'static {}

impl<Z: SiteValue + Copy + Eq + Hash + Debug + Send + Sync + 'static> ObservationValue for Z {}

/// How a problem's observation is made.
#[diagnostic::on_unimplemented(
    message = "`{Self}` is not an observation of this causal problem",
    note = "give one with `.observe(|s, a, next| ...)` (a computation) or \
            `.observation::<Z>(\"z\")` (a site of the step); an observation's type must be \
            `Copy + Eq + Hash + Debug` (a `#[derive(Category)]` enum, an integer, a bool, a pair \
            of integers: not `f64`, whose readings planners could not group)"
)]
pub trait Observation<S, A>: Clone + Sync {
    /// The observation's type.
    type Obs: Copy + Eq + Hash + Debug + Send + Sync + 'static;
    /// The site whose value is the observation, if it is a site.
    fn site(&self) -> Option<&str>;
    /// The observation of a step from `s` with `a` to `next`, given the site's captured value.
    fn value(&self, s: &S, a: A, next: &S, captured: Option<Self::Obs>) -> Option<Self::Obs>;
}

impl<S, A, Z, G> Observation<S, A> for ObserveWith<G>
where
    G: Fn(&S, A, &S) -> Z + Clone + Sync,
    Z: Copy + Eq + Hash + Debug + Send + Sync + 'static,
{
    type Obs = Z;
    fn site(&self) -> Option<&str> {
        None
    }
    #[inline]
    fn value(&self, s: &S, a: A, next: &S, _captured: Option<Z>) -> Option<Z> {
        Some((self.0)(s, a, next))
    }
}

impl<S, A, Z> Observation<S, A> for ObservationSite<Z>
where
    Z: SiteValue + Copy + Eq + Hash + Debug + Send + Sync + 'static,
{
    type Obs = Z;
    fn site(&self) -> Option<&str> {
        Some(&self.name)
    }
    #[inline]
    fn value(&self, _s: &S, _a: A, _next: &S, captured: Option<Z>) -> Option<Z> {
        captured
    }
}

/// How a problem's reward is given.
#[diagnostic::on_unimplemented(
    message = "`{Self}` is not a reward of this causal problem",
    note = "give one with `.reward(|s, a, next| ...)` (returning `f64`) or \
            `.reward_site(\"r\")` (a site with `f64` values)"
)]
pub trait Reward<S, A>: Clone + Sync {
    /// The site whose value is the reward, if it is a site.
    fn site(&self) -> Option<&str>;
    /// The reward of a step, given the site's captured value.
    fn value(&self, s: &S, a: A, next: &S, captured: Option<f64>) -> Option<f64>;
}

impl<S, A, G> Reward<S, A> for RewardWith<G>
where
    G: Fn(&S, A, &S) -> f64 + Clone + Sync,
{
    fn site(&self) -> Option<&str> {
        None
    }
    #[inline]
    fn value(&self, s: &S, a: A, next: &S, _captured: Option<f64>) -> Option<f64> {
        Some((self.0)(s, a, next))
    }
}

impl<S, A> Reward<S, A> for RewardSite {
    fn site(&self) -> Option<&str> {
        Some(&self.name)
    }
    #[inline]
    fn value(&self, _s: &S, _a: A, _next: &S, captured: Option<f64>) -> Option<f64> {
        captured
    }
}

/// Which successors end the episode.
pub trait Terminal<S>: Clone + Sync {
    /// Whether `next` ends the episode.
    fn is_terminal(&self, next: &S) -> bool;
}

impl<S> Terminal<S> for NeverTerminal {
    #[inline]
    fn is_terminal(&self, _next: &S) -> bool {
        false
    }
}

impl<S, G: Fn(&S) -> bool + Clone + Sync> Terminal<S> for TerminalWith<G> {
    #[inline]
    fn is_terminal(&self, next: &S) -> bool {
        (self.0)(next)
    }
}

/// No upper-bound hook (the planners' trivial or MDP bounds apply).
#[derive(Clone, Copy, Debug, Default)]
pub struct NoUpperBound;

/// No rollout hook (rollouts choose at random, or by the planner's own policy).
#[derive(Clone, Copy, Debug, Default)]
pub struct NoRollout;

/// An upper bound on the value of a state, `f(s)`.
#[derive(Clone, Copy, Debug)]
pub struct UpperBoundWith<H>(H);

/// A rollout policy, `f(s)`.
#[derive(Clone, Copy, Debug)]
pub struct RolloutWith<H>(H);

/// An optional upper bound on the value of a state.
pub trait UpperBoundHook<S>: Clone + Sync {
    /// The bound at `s`, if there is one.
    fn bound(&self, s: &S) -> Option<f64>;
}

impl<S> UpperBoundHook<S> for NoUpperBound {
    #[inline]
    fn bound(&self, _s: &S) -> Option<f64> {
        None
    }
}

impl<S, H: Fn(&S) -> f64 + Clone + Sync> UpperBoundHook<S> for UpperBoundWith<H> {
    #[inline]
    fn bound(&self, s: &S) -> Option<f64> {
        Some((self.0)(s))
    }
}

/// An optional rollout policy.
pub trait RolloutHook<S, A>: Clone + Sync {
    /// The action at `s`, if there is a policy.
    fn action(&self, s: &S) -> Option<A>;
}

impl<S, A> RolloutHook<S, A> for NoRollout {
    #[inline]
    fn action(&self, _s: &S) -> Option<A> {
        None
    }
}

impl<S, A, H: Fn(&S) -> A + Clone + Sync> RolloutHook<S, A> for RolloutWith<H> {
    #[inline]
    fn action(&self, s: &S) -> Option<A> {
        Some((self.0)(s))
    }
}

impl<S, F> CausalProblem<S, (), F> {
    /// A problem whose one-step SCM from state `s` is `step(s)`, a `#[model]` returning the
    /// successor state.
    ///
    /// The model a `#[model]` function returns borrows its arguments (`w: &Ward`), so the
    /// closure must lend data that outlives it: borrow outside, `let w = &ward;` then
    /// `move |s: &Patient| ward_step(w, *s)` (a closure that owns `ward` cannot return a
    /// model borrowing it).
    pub fn new<M>(step: F) -> Self
    where
        F: Fn(&S) -> M,
        M: Model<f64, Output = S>,
    {
        CausalProblem {
            step,
            action: String::new(),
            observation: NoObservation,
            reward: NoReward,
            terminal: NeverTerminal,
            upper: NoUpperBound,
            rollout: NoRollout,
            initial: Vec::new(),
            discount: f64::NAN,
            reward_range: None,
            exogenous: None,
            legal: None,
            _action: PhantomData,
        }
    }
}

impl<S, A, F, O, R, T, U, G> CausalProblem<S, A, F, O, R, T, U, G> {
    /// The action site: the site called `name`, whose values are the actions (of type `A`, a
    /// `#[derive(Category)]` enum; action index `i` is `A::from_index(i)`).
    pub fn action<B: Category>(self, name: &str) -> CausalProblem<S, B, F, O, R, T, U, G> {
        CausalProblem {
            step: self.step,
            action: name.to_string(),
            observation: self.observation,
            reward: self.reward,
            terminal: self.terminal,
            upper: self.upper,
            rollout: self.rollout,
            initial: self.initial,
            discount: self.discount,
            reward_range: self.reward_range,
            exogenous: self.exogenous,
            // A rule for the old action type cannot judge the new one.
            legal: None,
            _action: PhantomData,
        }
    }

    /// The observation is computed: `f(s, a, s′)` (noise-free; a sensor with noise is a site,
    /// see [`observation`](Self::observation)).
    pub fn observe<Z, H>(self, f: H) -> CausalProblem<S, A, F, ObserveWith<H>, R, T, U, G>
    where
        H: Fn(&S, A, &S) -> Z,
    {
        self.with_observation(ObserveWith(f))
    }

    /// The observation is the value of the site `name` of the step (of type `Z`): its
    /// likelihood, under the chosen semantics, is what beliefs are updated with. The site must
    /// be visited in every run of the step.
    pub fn observation<Z: ObservationValue>(
        self,
        name: &str,
    ) -> CausalProblem<S, A, F, ObservationSite<Z>, R, T, U, G> {
        self.with_observation(ObservationSite {
            name: name.to_string(),
            _z: PhantomData,
        })
    }

    fn with_observation<O2>(self, observation: O2) -> CausalProblem<S, A, F, O2, R, T, U, G> {
        CausalProblem {
            step: self.step,
            action: self.action,
            observation,
            reward: self.reward,
            terminal: self.terminal,
            upper: self.upper,
            rollout: self.rollout,
            initial: self.initial,
            discount: self.discount,
            reward_range: self.reward_range,
            exogenous: self.exogenous,
            legal: self.legal,
            _action: PhantomData,
        }
    }

    /// The reward of a step: `f(s, a, s′)`.
    pub fn reward<H>(self, f: H) -> CausalProblem<S, A, F, O, RewardWith<H>, T, U, G>
    where
        H: Fn(&S, A, &S) -> f64,
    {
        self.with_reward(RewardWith(f))
    }

    /// The reward of a step is the value of the site `name` (`f64`; it may depend on anything
    /// the step draws, the confounder included). The site must be visited in every run.
    pub fn reward_site(self, name: &str) -> CausalProblem<S, A, F, O, RewardSite, T, U, G> {
        self.with_reward(RewardSite {
            name: name.to_string(),
        })
    }

    fn with_reward<R2>(self, reward: R2) -> CausalProblem<S, A, F, O, R2, T, U, G> {
        CausalProblem {
            step: self.step,
            action: self.action,
            observation: self.observation,
            reward,
            terminal: self.terminal,
            upper: self.upper,
            rollout: self.rollout,
            initial: self.initial,
            discount: self.discount,
            reward_range: self.reward_range,
            exogenous: self.exogenous,
            legal: self.legal,
            _action: PhantomData,
        }
    }

    /// Which successors end the episode (default: none).
    pub fn terminal<H>(self, f: H) -> CausalProblem<S, A, F, O, R, TerminalWith<H>, U, G>
    where
        H: Fn(&S) -> bool,
    {
        CausalProblem {
            step: self.step,
            action: self.action,
            observation: self.observation,
            reward: self.reward,
            terminal: TerminalWith(f),
            upper: self.upper,
            rollout: self.rollout,
            initial: self.initial,
            discount: self.discount,
            reward_range: self.reward_range,
            exogenous: self.exogenous,
            legal: self.legal,
            _action: PhantomData,
        }
    }

    /// An upper bound on the optimal discounted value from a state (full observability
    /// allowed), for planners' upper bounds
    /// ([`ModelUpperBound`](crate::planner::ModelUpperBound) reads it through
    /// [`Pomdp::state_upper_bound`](crate::pomdp::Pomdp::state_upper_bound)); a sampled model
    /// has no MDP bound, so a good one here is what makes its search efficient.
    pub fn upper_bound<H>(self, f: H) -> CausalProblem<S, A, F, O, R, T, UpperBoundWith<H>, G>
    where
        H: Fn(&S) -> f64,
    {
        CausalProblem {
            step: self.step,
            action: self.action,
            observation: self.observation,
            reward: self.reward,
            terminal: self.terminal,
            upper: UpperBoundWith(f),
            rollout: self.rollout,
            initial: self.initial,
            discount: self.discount,
            reward_range: self.reward_range,
            exogenous: self.exogenous,
            legal: self.legal,
            _action: PhantomData,
        }
    }

    /// A rollout (default) policy: the action for a state, applied by the bridge to the first
    /// particle of a node ([`ModelPolicy`](crate::planner::ModelPolicy) reads it through
    /// [`Pomdp::default_action`](crate::pomdp::Pomdp::default_action)).
    pub fn rollout<H>(self, f: H) -> CausalProblem<S, A, F, O, R, T, U, RolloutWith<H>>
    where
        H: Fn(&S) -> A,
    {
        CausalProblem {
            step: self.step,
            action: self.action,
            observation: self.observation,
            reward: self.reward,
            terminal: self.terminal,
            upper: self.upper,
            rollout: RolloutWith(f),
            initial: self.initial,
            discount: self.discount,
            reward_range: self.reward_range,
            exogenous: self.exogenous,
            legal: self.legal,
            _action: PhantomData,
        }
    }

    /// Which actions are legal in a state: planners search only those
    /// ([`Pomdp::legal`](crate::pomdp::Pomdp::legal)); the SCM must still accept every action.
    /// The rule should depend only on what the agent knows (its own position, not a hidden
    /// cause). Give it after [`action`](Self::action), whose type it judges.
    pub fn legal(mut self, f: impl Fn(&S, A) -> bool + Send + Sync + 'static) -> Self
    where
        A: Category,
    {
        self.legal = Some(Arc::new(f));
        self
    }

    /// The initial belief as weighted states (weights need not be normalised; for a
    /// continuous state, give particles drawn from the prior).
    pub fn initial_belief(mut self, belief: impl IntoIterator<Item = (S, f64)>) -> Self {
        self.initial = belief.into_iter().collect();
        self
    }

    /// The discount γ, in (0, 1).
    pub fn discount(mut self, gamma: f64) -> Self {
        self.discount = gamma;
        self
    }

    /// The range of the rewards, `min ≤ r ≤ max` (required for sampled models, whose rewards
    /// cannot be listed; a tabulated model computes it and checks a given one). The planners'
    /// trivial bounds use it; a step whose reward leaves it is an error.
    pub fn reward_range(mut self, min: f64, max: f64) -> Self {
        self.reward_range = Some((min, max));
        self
    }

    /// The sites that the factual and counterfactual worlds share (counterfactual semantics);
    /// by default, every site the action cannot affect (those that are not the action and do
    /// not depend on it in the static graph), whose factual values the counterfactual world
    /// keeps. The sites that depend on the action are drawn afresh in the counterfactual world:
    /// write the step's noise as sites of their own for fully determined counterfactuals.
    pub fn exogenous(mut self, names: &[&str]) -> Self {
        self.exogenous = Some(names.iter().map(std::string::ToString::to_string).collect());
        self
    }
}

impl<S, A, F, O, R, T, U, G> CausalProblem<S, A, F, O, R, T, U, G> {
    /// Interventional semantics, P(S′, Z | S, do(A = a)): CAR-DESPOT's model. (The same as
    /// [`CausalStep::interventional`]; here so that a problem missing a part says which.)
    pub fn interventional(&self) -> Semantic<'_, Self, Interventional>
    where
        O: Observation<S, A>,
        R: Reward<S, A>,
        Self: CausalStep,
    {
        Semantic::new(self)
    }

    /// Observational semantics, P(S′, Z | S, A = a): OAR-DESPOT's model.
    pub fn observational(&self) -> Semantic<'_, Self, Observational>
    where
        O: Observation<S, A>,
        R: Reward<S, A>,
        Self: CausalStep,
    {
        Semantic::new(self)
    }

    /// Counterfactual semantics, P(S′_a, Z_a | S, A′ = a′), the reflex felt first.
    pub fn counterfactual(&self) -> Semantic<'_, Self, Counterfactual>
    where
        O: Observation<S, A>,
        R: Reward<S, A>,
        Self: CausalStep,
    {
        Semantic::new(self)
    }
}

/// The sites of the step that the bridge handles, resolved against its static graph.
#[derive(Debug, Clone)]
pub struct Sites {
    /// The action site.
    pub action: &'static SiteInfo,
    /// The observation site, if the observation is a site.
    pub observation: Option<&'static SiteInfo>,
    /// The reward site, if the reward is a site.
    pub reward: Option<&'static SiteInfo>,
    /// The sites the two worlds of a counterfactual share (by default, those the action cannot
    /// affect).
    pub exogenous: Vec<&'static SiteInfo>,
    /// The sites on a back-door path from the action to the successor, the observation or
    /// the reward.
    pub confounders: Vec<&'static str>,
    /// The step's graph.
    pub graph: &'static Graph,
}

/// The user's rollout action at `first` (a node's first particle), as the action index a
/// [`Pomdp`](crate::pomdp::Pomdp) default action is: every bridge POMDP's default action.
pub(super) fn rollout_index<P: CausalStep>(problem: &P, first: Option<&P::State>) -> Option<usize> {
    first
        .and_then(|s| problem.rollout_at(s))
        .map(Category::index)
}

/// Whether the user's legality rule allows the action of index `a` in `s`; an index that names
/// no action is left to the planner's range check.
pub(super) fn legal_index<P: CausalStep>(problem: &P, s: &P::State, a: usize) -> bool {
    P::Action::from_index(a).is_none_or(|act| problem.legal_at(s, act))
}

/// Everything the bridge needs from a causal problem: implemented by [`CausalProblem`] once
/// its action, observation and reward are given. Users do not implement it; they name it in
/// bounds (`impl CausalStep<State = Pos, Action = Action, Obs = Pos>`).
pub trait CausalStep: Clone + Sync {
    /// A world state (the SCM's return type). Tabulated models also need `Eq + Hash + Ord`;
    /// sampled ones need nothing more (a continuous pose is fine).
    type State: Clone + Debug + Send + Sync + 'static;
    /// The action type.
    type Action: Category + Eq + Hash + Debug + Send + Sync;
    /// The observation type.
    type Obs: Copy + Eq + Hash + Debug + Send + Sync + 'static;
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

    /// Interventional semantics, P(S′, Z | S, do(A = a)): CAR-DESPOT's model.
    fn interventional(&self) -> Semantic<'_, Self, Interventional> {
        Semantic::new(self)
    }

    /// Observational semantics, P(S′, Z | S, A = a): OAR-DESPOT's model.
    fn observational(&self) -> Semantic<'_, Self, Observational> {
        Semantic::new(self)
    }

    /// Counterfactual semantics, P(S′_a, Z_a | S, A′ = a′), the reflex felt first.
    fn counterfactual(&self) -> Semantic<'_, Self, Counterfactual> {
        Semantic::new(self)
    }

    /// Validates the problem and resolves its sites against the step's graph.
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] for a discount outside (0, 1), an action type without a fixed
    /// number of values, an empty or invalid initial belief, or a reward range that is not
    /// finite and ordered; [`Error::UnknownSite`] for a name the step does not have or that
    /// cannot be used (an indexed site, an `observe!` site as the action).
    fn resolve(&self) -> Result<Sites> {
        let gamma = self.gamma();
        if !(gamma > 0.0 && gamma < 1.0) {
            return Err(Error::InvalidConfig {
                param: "discount",
                reason: if gamma.is_nan() {
                    "no discount given: set it once with `.discount(γ)`, 0 < γ < 1".into()
                } else {
                    format!("γ must lie strictly between 0 and 1, got {gamma}")
                },
            });
        }
        let n = self.num_actions();
        if n == 0 || n > u32::MAX as usize {
            return Err(Error::InvalidConfig {
                param: "action",
                reason: format!(
                    "the action type `{}` must have a fixed, positive number of values (a \
                     `#[derive(Category)]` enum)",
                    Self::Action::TYPE_NAME
                ),
            });
        }
        let initial = self.initial();
        if initial.is_empty() {
            return Err(Error::InvalidConfig {
                param: "initial_belief",
                reason: "the initial belief is empty: give weighted start states with \
                         `.initial_belief([(s, 1.0)])`"
                    .into(),
            });
        }
        if let Some((s, w)) = initial.iter().find(|(_, w)| !(w.is_finite() && *w >= 0.0)) {
            return Err(Error::InvalidConfig {
                param: "initial_belief",
                reason: format!("state {s:?} has weight {w}; weights must be finite and ≥ 0"),
            });
        }
        let total: f64 = initial.iter().map(|(_, w)| w).sum();
        if total.is_nan() || total <= 0.0 {
            return Err(Error::InvalidConfig {
                param: "initial_belief",
                reason: "every weight of the initial belief is zero".into(),
            });
        }
        if let Some((s, _)) = initial
            .iter()
            .find(|(s, w)| *w > 0.0 && self.is_terminal(s))
        {
            return Err(Error::InvalidConfig {
                param: "initial_belief",
                reason: format!("the start state {s:?} is terminal: an episode could not start"),
            });
        }
        if let Some((lo, hi)) = self.given_reward_range()
            && !(lo.is_finite() && hi.is_finite() && lo <= hi)
        {
            return Err(Error::InvalidConfig {
                param: "reward_range",
                reason: format!("the reward range must be finite with min ≤ max, got [{lo}, {hi}]"),
            });
        }
        let graph = self.model(&initial[0].0).graph();
        let site = |role: &'static str, name: &str| -> Result<&'static SiteInfo> {
            let info = graph
                .site(name)
                .ok_or_else(|| graph.unknown_site(role, name))?;
            if info.indexed {
                return Err(Error::UnknownSite {
                    handler: role,
                    site: name.to_string(),
                    model: graph.model,
                    hint: "; it is an indexed site (in a loop): the bridge needs a site \
                           visited once per step"
                        .into(),
                });
            }
            Ok(info)
        };
        let action = site("causal problem (action)", self.action_site())?;
        if action.kind == SiteKind::Observe {
            return Err(Error::UnknownSite {
                handler: "causal problem (action)",
                site: action.name.to_string(),
                model: graph.model,
                hint: "; it is an `observe!` site: the action must be a `sample!` site (the \
                       agent's reflex)"
                    .into(),
            });
        }
        let observation = self
            .observation_site()
            .map(|n| site("causal problem (observation)", n))
            .transpose()?;
        let reward = self
            .reward_site()
            .map(|n| site("causal problem (reward)", n))
            .transpose()?;
        for (role, other) in [("observation", observation), ("reward", reward)] {
            if other.is_some_and(|o| std::ptr::eq(o, action)) {
                return Err(Error::InvalidConfig {
                    param: if role == "observation" {
                        "observation"
                    } else {
                        "reward_site"
                    },
                    reason: format!(
                        "site `{}` cannot be both the action and the {role}: give the {role} \
                         its own site (or compute it with a closure)",
                        action.name
                    ),
                });
            }
        }
        if let (Some(o), Some(r)) = (observation, reward)
            && std::ptr::eq(o, r)
        {
            return Err(Error::InvalidConfig {
                param: "reward_site",
                reason: format!(
                    "site `{}` cannot be both the observation and the reward",
                    o.name
                ),
            });
        }
        // What the two worlds of a counterfactual share: every site the action cannot affect
        // (the factual values of the action's non-descendants are the counterfactual world's
        // too), unless the user names them.
        let downstream =
            |s: &SiteInfo| s.name == action.name || graph.is_ancestor(action.name, s.name);
        let exogenous = match self.given_exogenous() {
            Some(names) => names
                .iter()
                .map(|n| {
                    let site = graph
                        .site(n)
                        .ok_or_else(|| graph.unknown_site("causal problem (exogenous)", n))?;
                    if downstream(site) {
                        return Err(Error::InvalidConfig {
                            param: "exogenous",
                            reason: format!(
                                "site `{n}` is the action or depends on it, so the two worlds \
                                 of a counterfactual cannot share it: list only sites the \
                                 action `{}` cannot affect",
                                action.name
                            ),
                        });
                    }
                    Ok(site)
                })
                .collect::<Result<Vec<_>>>()?,
            None => graph.sites.iter().filter(|s| !downstream(s)).collect(),
        };
        let targets: Vec<&str> = observation
            .iter()
            .chain(reward.iter())
            .map(|s| s.name)
            .collect();
        Ok(Sites {
            action,
            observation,
            reward,
            exogenous,
            confounders: graph.back_door(action.name, &targets),
            graph,
        })
    }
}

impl<S, A, F, M, O, R, T, U, G> CausalStep for CausalProblem<S, A, F, O, R, T, U, G>
where
    S: Clone + Debug + Send + Sync + 'static,
    A: Category + Eq + Hash + Debug + Send + Sync,
    F: Fn(&S) -> M + Clone + Sync,
    M: Model<f64, Output = S>,
    O: Observation<S, A>,
    R: Reward<S, A>,
    T: Terminal<S>,
    U: UpperBoundHook<S>,
    G: RolloutHook<S, A>,
{
    type State = S;
    type Action = A;
    type Obs = O::Obs;
    type Model = M;

    #[inline]
    fn model(&self, s: &S) -> M {
        (self.step)(s)
    }
    fn action_site(&self) -> &str {
        &self.action
    }
    fn observation_site(&self) -> Option<&str> {
        self.observation.site()
    }
    fn reward_site(&self) -> Option<&str> {
        self.reward.site()
    }
    #[inline]
    fn observation(&self, s: &S, a: A, next: &S, captured: Option<O::Obs>) -> Option<O::Obs> {
        self.observation.value(s, a, next, captured)
    }
    #[inline]
    fn reward(&self, s: &S, a: A, next: &S, captured: Option<f64>) -> Option<f64> {
        self.reward.value(s, a, next, captured)
    }
    #[inline]
    fn is_terminal(&self, next: &S) -> bool {
        self.terminal.is_terminal(next)
    }
    #[inline]
    fn upper_bound_at(&self, s: &S) -> Option<f64> {
        self.upper.bound(s)
    }
    #[inline]
    fn rollout_at(&self, s: &S) -> Option<A> {
        self.rollout.action(s)
    }
    #[inline]
    fn legal_at(&self, s: &S, a: A) -> bool {
        self.legal.as_ref().is_none_or(|f| f(s, a))
    }
    fn initial(&self) -> &[(S, f64)] {
        &self.initial
    }
    fn gamma(&self) -> f64 {
        self.discount
    }
    fn given_reward_range(&self) -> Option<(f64, f64)> {
        self.reward_range
    }
    fn given_exogenous(&self) -> Option<&[String]> {
        self.exogenous.as_deref()
    }
}
