//! The plumbing of [`CausalProblem`](crate::causal::CausalProblem)'s builder: what stands for
//! a part not given yet, how each part is given (a site of the step or a closure), and the
//! traits the bridge reads the parts through. Users never name these; the builder's methods
//! produce them, and the compiler's notes name what is missing.

use std::any::Any;
use std::fmt::Debug;
use std::hash::Hash;
use std::marker::PhantomData;

use crate::pomdp::Continuous;

/// Every part of a causal problem that is a type of its own: the step, the observation, the
/// reward, the terminal rule and the two planner hooks.
#[derive(Clone, Copy, Debug)]
pub struct Parts<
    F,
    O = NoObservation,
    R = NoReward,
    T = NeverTerminal,
    U = NoUpperBound,
    G = NoRollout,
> {
    pub(crate) step: F,
    pub(crate) observation: O,
    pub(crate) reward: R,
    pub(crate) terminal: T,
    pub(crate) upper: U,
    pub(crate) rollout: G,
}

impl<F, O, R, T, U, G> Parts<F, O, R, T, U, G> {
    /// With another observation.
    pub(crate) fn with_observation<O2>(self, observation: O2) -> Parts<F, O2, R, T, U, G> {
        Parts {
            step: self.step,
            observation,
            reward: self.reward,
            terminal: self.terminal,
            upper: self.upper,
            rollout: self.rollout,
        }
    }
    /// With another reward.
    pub(crate) fn with_reward<R2>(self, reward: R2) -> Parts<F, O, R2, T, U, G> {
        Parts {
            step: self.step,
            observation: self.observation,
            reward,
            terminal: self.terminal,
            upper: self.upper,
            rollout: self.rollout,
        }
    }
    /// With another terminal rule.
    pub(crate) fn with_terminal<T2>(self, terminal: T2) -> Parts<F, O, R, T2, U, G> {
        Parts {
            step: self.step,
            observation: self.observation,
            reward: self.reward,
            terminal,
            upper: self.upper,
            rollout: self.rollout,
        }
    }
    /// With another upper-bound hook.
    pub(crate) fn with_upper<U2>(self, upper: U2) -> Parts<F, O, R, T, U2, G> {
        Parts {
            step: self.step,
            observation: self.observation,
            reward: self.reward,
            terminal: self.terminal,
            upper,
            rollout: self.rollout,
        }
    }
    /// With another rollout hook.
    pub(crate) fn with_rollout<G2>(self, rollout: G2) -> Parts<F, O, R, T, U, G2> {
        Parts {
            step: self.step,
            observation: self.observation,
            reward: self.reward,
            terminal: self.terminal,
            upper: self.upper,
            rollout,
        }
    }
}

/// The parts of a problem just begun: the step only.
pub(crate) type Begun<F> = Parts<F>;

/// No observation given yet (a problem needs
/// [`CausalProblem::observe`](crate::causal::CausalProblem::observe) or
/// [`CausalProblem::observation`](crate::causal::CausalProblem::observation)).
#[derive(Clone, Copy, Debug, Default)]
pub struct NoObservation;

/// No reward given yet (a problem needs
/// [`CausalProblem::reward`](crate::causal::CausalProblem::reward) or
/// [`CausalProblem::reward_site`](crate::causal::CausalProblem::reward_site)).
#[derive(Clone, Copy, Debug, Default)]
pub struct NoReward;

/// The default termination rule: no state ends the episode.
#[derive(Clone, Copy, Debug, Default)]
pub struct NeverTerminal;

/// An observation computed from the step: `f(s, a, s′)` (noise-free).
#[derive(Clone, Copy, Debug)]
pub struct ObserveWith<G>(pub(crate) G);

/// An observation that is a site of the step (a sensor), of value type `Z`.
#[derive(Clone, Debug)]
pub struct ObservationSite<Z> {
    pub(crate) name: String,
    pub(crate) _z: PhantomData<fn() -> Z>,
}

/// A reward computed from the step: `f(s, a, s′)`.
#[derive(Clone, Copy, Debug)]
pub struct RewardWith<G>(pub(crate) G);

/// A reward that is a site of the step (`f64` values).
#[derive(Clone, Debug)]
pub struct RewardSite {
    pub(crate) name: String,
}

/// A termination rule `f(s′)`.
#[derive(Clone, Copy, Debug)]
pub struct TerminalWith<G>(pub(crate) G);

/// What a causal problem's observation can be, and how it is read from its site: a discrete
/// value that planners group particles by (every `Copy + Eq + Hash + Debug` type: a `bool`, an
/// integer, a `#[derive(Category)]` enum, a `#[derive(SiteValue)]` struct of those), or a
/// real-valued reading weighed by its site's density ([`Continuous`] of an `f64` site, and
/// with the `nalgebra` feature `Continuous<[f64; N]>` of an `SVector<f64, N>` site).
///
/// A discrete observation serves every back-end and planner; a continuous one serves the
/// sampled back-end ([`PomdpBuilder::sampled`](crate::causal::PomdpBuilder::sampled)), the
/// particle filter and [`Pomcpow`](crate::planner::Pomcpow), and the tree planners and the
/// tabulated back-end refuse it at compile time. Implemented for every type that qualifies.
#[diagnostic::on_unimplemented(
    message = "`{Self}` cannot be the value of an observation site",
    label = "not a discrete value nor a `Continuous` reading",
    note = "an observation must be `Copy + Eq + Hash + Debug` (a `bool`, an integer, a \
            `#[derive(Category)]` enum, a `#[derive(SiteValue)]` struct of those), or a \
            real-valued reading: name an `f64` site as `.observation::<Continuous>(\"z\")`"
)]
pub trait ObservationValue: Copy + PartialEq + Hash + Debug + Send + Sync + 'static {
    /// The observation a site's value `v` shows; `None` when `v` is of another type.
    fn from_site<V: 'static>(v: &V) -> Option<Self>;
    /// The site value of type `V` that shows this observation; `None` when the site's values
    /// are of another type.
    fn to_site<V: Clone + 'static>(&self) -> Option<V>;
}

/// A value of type `T` as a value of type `V`, when they are the same type (the check is a
/// constant after monomorphisation).
#[inline(always)]
pub(crate) fn cast<T: 'static, V: Clone + 'static>(t: &T) -> Option<V> {
    (t as &dyn Any).downcast_ref::<V>().cloned()
}

impl<Z: Copy + Eq + Hash + Debug + Send + Sync + 'static> ObservationValue for Z {
    #[inline(always)]
    fn from_site<V: 'static>(v: &V) -> Option<Z> {
        cast(v)
    }
    #[inline(always)]
    fn to_site<V: Clone + 'static>(&self) -> Option<V> {
        cast(self)
    }
}

impl ObservationValue for Continuous<f64> {
    #[inline(always)]
    fn from_site<V: 'static>(v: &V) -> Option<Self> {
        cast::<V, f64>(v).map(Continuous)
    }
    #[inline(always)]
    fn to_site<V: Clone + 'static>(&self) -> Option<V> {
        cast(&self.0)
    }
}

#[cfg(feature = "nalgebra")]
impl<const N: usize> ObservationValue for Continuous<[f64; N]> {
    #[inline(always)]
    fn from_site<V: 'static>(v: &V) -> Option<Self> {
        cast::<V, nalgebra::SVector<f64, N>>(v).map(|x| Continuous(x.into()))
    }
    #[inline(always)]
    fn to_site<V: Clone + 'static>(&self) -> Option<V> {
        cast(&nalgebra::SVector::<f64, N>::from(self.0))
    }
}

/// How a problem's observation is made.
#[diagnostic::on_unimplemented(
    message = "`{Self}` is not an observation of this causal problem",
    note = "give one with `.observe(|s, a, next| ...)` (a computation, `Copy + Eq + Hash + \
            Debug`) or `.observation::<Z>(\"z\")` (a site of the step: a discrete value, or \
            `Continuous` for an `f64` site)"
)]
pub trait Observation<S, A>: Clone + Sync {
    /// The observation's type.
    type Obs: ObservationValue;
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

impl<S, A, Z: ObservationValue> Observation<S, A> for ObservationSite<Z> {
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
pub struct UpperBoundWith<H>(pub(crate) H);

/// A rollout policy, `f(s)`.
#[derive(Clone, Copy, Debug)]
pub struct RolloutWith<H>(pub(crate) H);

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
