//! [`CausalProblem`]: the user's one-step SCM and what turns it into a POMDP, built once.

use std::fmt::Debug;
use std::hash::Hash;
use std::marker::PhantomData;
use std::sync::Arc;

use crate::causal::parts::{
    Begun, NeverTerminal, NoObservation, NoReward, NoRollout, NoUpperBound, Observation,
    ObservationSite, ObservationValue, ObserveWith, Parts, Reward, RewardSite, RewardWith,
    RolloutHook, RolloutWith, Terminal, TerminalWith, UpperBoundHook, UpperBoundWith,
};
use crate::causal::semantics::{Counterfactual, Interventional, Observational};
use crate::causal::step::{CausalStep, PomdpBuilder, Spec};
use crate::effects::Model;
use crate::value::Category;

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
/// The builder's third type parameter holds the step and the parts given so far (closures,
/// sites, rules); it is never named, only produced by these methods.
///
/// Nothing is checked until a semantics is chosen and the model built
/// ([`PomdpBuilder::tabulate`](crate::causal::PomdpBuilder::tabulate),
/// [`PomdpBuilder::sampled`](crate::causal::PomdpBuilder::sampled)): then every name, the discount,
/// the initial belief and the reward range are validated, and the errors name what is wrong.
#[derive(Clone)]
pub struct CausalProblem<S, A, P> {
    parts: P,
    action: String,
    initial: Vec<(S, f64)>,
    discount: f64,
    reward_range: Option<(f64, f64)>,
    exogenous: Option<Vec<String>>,
    legal: Option<LegalFn<S, A>>,
    _action: PhantomData<fn() -> A>,
}

/// A legality rule `f(s, a)`.
type LegalFn<S, A> = Arc<dyn Fn(&S, A) -> bool + Send + Sync>;

impl<S, F> CausalProblem<S, (), Begun<F>> {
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
            parts: Parts {
                step,
                observation: NoObservation,
                reward: NoReward,
                terminal: NeverTerminal,
                upper: NoUpperBound,
                rollout: NoRollout,
            },
            action: String::new(),
            initial: Vec::new(),
            discount: f64::NAN,
            reward_range: None,
            exogenous: None,
            legal: None,
            _action: PhantomData,
        }
    }
}

impl<S, A, P> CausalProblem<S, A, P> {
    /// The same problem with its parts mapped by `f` (the other settings carried over).
    fn map_parts<P2>(self, f: impl FnOnce(P) -> P2) -> CausalProblem<S, A, P2> {
        CausalProblem {
            parts: f(self.parts),
            action: self.action,
            initial: self.initial,
            discount: self.discount,
            reward_range: self.reward_range,
            exogenous: self.exogenous,
            legal: self.legal,
            _action: PhantomData,
        }
    }

    /// The action site: the site called `name`, whose values are the actions (of type `A`, a
    /// `#[derive(Category)]` enum; action index `i` is `A::from_index(i)`).
    pub fn action<B: Category>(self, name: &str) -> CausalProblem<S, B, P> {
        CausalProblem {
            parts: self.parts,
            action: name.to_string(),
            initial: self.initial,
            discount: self.discount,
            reward_range: self.reward_range,
            exogenous: self.exogenous,
            // A rule for the old action type cannot judge the new one.
            legal: None,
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

// The builder's typestate: each method below changes the type of one part, which the return
// types spell out.
#[allow(clippy::type_complexity)]
impl<S, A, F, O, R, T, U, G> CausalProblem<S, A, Parts<F, O, R, T, U, G>> {
    /// The observation is computed: `f(s, a, s′)` (noise-free; a sensor with noise is a site,
    /// see [`observation`](Self::observation)).
    pub fn observe<Z, H>(self, f: H) -> CausalProblem<S, A, Parts<F, ObserveWith<H>, R, T, U, G>>
    where
        H: Fn(&S, A, &S) -> Z,
    {
        self.map_parts(|p| p.with_observation(ObserveWith(f)))
    }

    /// The observation is the value of the site `name` of the step (of type `Z`): its
    /// likelihood, under the chosen semantics, is what beliefs are updated with. The site must
    /// be visited in every run of the step.
    pub fn observation<Z: ObservationValue>(
        self,
        name: &str,
    ) -> CausalProblem<S, A, Parts<F, ObservationSite<Z>, R, T, U, G>> {
        self.map_parts(|p| {
            p.with_observation(ObservationSite {
                name: name.to_string(),
                _z: PhantomData,
            })
        })
    }

    /// The reward of a step: `f(s, a, s′)`.
    pub fn reward<H>(self, f: H) -> CausalProblem<S, A, Parts<F, O, RewardWith<H>, T, U, G>>
    where
        H: Fn(&S, A, &S) -> f64,
    {
        self.map_parts(|p| p.with_reward(RewardWith(f)))
    }

    /// The reward of a step is the value of the site `name` (`f64`; it may depend on anything
    /// the step draws, the confounder included). The site must be visited in every run.
    pub fn reward_site(self, name: &str) -> CausalProblem<S, A, Parts<F, O, RewardSite, T, U, G>> {
        self.map_parts(|p| {
            p.with_reward(RewardSite {
                name: name.to_string(),
            })
        })
    }

    /// Which successors end the episode (default: none).
    pub fn terminal<H>(self, f: H) -> CausalProblem<S, A, Parts<F, O, R, TerminalWith<H>, U, G>>
    where
        H: Fn(&S) -> bool,
    {
        self.map_parts(|p| p.with_terminal(TerminalWith(f)))
    }

    /// An upper bound on the optimal discounted value from a state (full observability
    /// allowed), for planners' upper bounds
    /// ([`ModelUpperBound`](crate::planner::ModelUpperBound) reads it through
    /// [`Pomdp::state_upper_bound`](crate::pomdp::Pomdp::state_upper_bound)); a sampled model
    /// has no MDP bound, so a good one here is what makes its search efficient.
    pub fn upper_bound<H>(
        self,
        f: H,
    ) -> CausalProblem<S, A, Parts<F, O, R, T, UpperBoundWith<H>, G>>
    where
        H: Fn(&S) -> f64,
    {
        self.map_parts(|p| p.with_upper(UpperBoundWith(f)))
    }

    /// A rollout (default) policy: the action for a state, applied by the bridge to the first
    /// particle of a node ([`ModelPolicy`](crate::planner::ModelPolicy) reads it through
    /// [`Pomdp::default_action`](crate::pomdp::Pomdp::default_action)).
    pub fn rollout<H>(self, f: H) -> CausalProblem<S, A, Parts<F, O, R, T, U, RolloutWith<H>>>
    where
        H: Fn(&S) -> A,
    {
        self.map_parts(|p| p.with_rollout(RolloutWith(f)))
    }

    /// Interventional semantics, P(S′, Z | S, do(A = a)): CAR-DESPOT's model. (The same as
    /// [`CausalStep::interventional`]; here so that a problem missing a part says which.)
    pub fn interventional(&self) -> PomdpBuilder<'_, Self, Interventional>
    where
        O: Observation<S, A>,
        R: Reward<S, A>,
        Self: CausalStep,
    {
        PomdpBuilder::new(self)
    }

    /// Observational semantics, P(S′, Z | S, A = a): OAR-DESPOT's model.
    pub fn observational(&self) -> PomdpBuilder<'_, Self, Observational>
    where
        O: Observation<S, A>,
        R: Reward<S, A>,
        Self: CausalStep,
    {
        PomdpBuilder::new(self)
    }

    /// Counterfactual semantics, P(S′_a, Z_a | S, A′ = a′), the reflex felt first.
    pub fn counterfactual(&self) -> PomdpBuilder<'_, Self, Counterfactual>
    where
        O: Observation<S, A>,
        R: Reward<S, A>,
        Self: CausalStep,
    {
        PomdpBuilder::new(self)
    }
}

impl<S, A, F, M, O, R, T, U, G> Spec for CausalProblem<S, A, Parts<F, O, R, T, U, G>>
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
        (self.parts.step)(s)
    }
    fn action_site(&self) -> &str {
        &self.action
    }
    fn observation_site(&self) -> Option<&str> {
        self.parts.observation.site()
    }
    fn reward_site(&self) -> Option<&str> {
        self.parts.reward.site()
    }
    #[inline]
    fn observation(&self, s: &S, a: A, next: &S, captured: Option<O::Obs>) -> Option<O::Obs> {
        self.parts.observation.value(s, a, next, captured)
    }
    #[inline]
    fn reward(&self, s: &S, a: A, next: &S, captured: Option<f64>) -> Option<f64> {
        self.parts.reward.value(s, a, next, captured)
    }
    #[inline]
    fn is_terminal(&self, next: &S) -> bool {
        self.parts.terminal.is_terminal(next)
    }
    #[inline]
    fn upper_bound_at(&self, s: &S) -> Option<f64> {
        self.parts.upper.bound(s)
    }
    #[inline]
    fn rollout_at(&self, s: &S) -> Option<A> {
        self.parts.rollout.action(s)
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
