//! The three ways a planner can read an SCM's transitions, as types: each brings the run of the
//! step it predicts an action with, and its own planner state and observation.
//!
//! A semantics is one small impl of the crate-private [`Reading`]: which run of the step SCM
//! predicts action `a` from a planner state, and whether the planner feels its reflex before it
//! acts (then its state and observation carry the reflex). Both back-ends (tabulated and
//! sampled) implement [`Pomdp`](crate::pomdp::Pomdp) once over any semantics from these.

use std::fmt::Debug;
use std::hash::Hash;

use crate::causal::run::Query;

/// How a planner reads the transitions of a causal problem: [`Interventional`] (CAR-DESPOT),
/// [`Observational`] (OAR-DESPOT) or [`Counterfactual`]. A type, so the choice is made once,
/// when the model is built, and costs nothing per step; the planner's state and observation
/// types follow from it (the problem's own, or with the felt reflex: [`ReflexState`],
/// [`ReflexObs`]).
pub trait Semantics: Copy + Default + Debug + Send + Sync + 'static + Reading {
    /// A short name for reports (`"interventional"`).
    const NAME: &'static str;
}

/// What a value of the problem's state type must be to sit in a planner's state.
pub trait StateBound: Clone + Debug + Send + Sync + 'static {}
impl<T: Clone + Debug + Send + Sync + 'static> StateBound for T {}

/// What an action or an observation must be to sit in a planner's state or observation.
pub trait ValueBound: Copy + Eq + Hash + Debug + Send + Sync + 'static {}
impl<T: Copy + Eq + Hash + Debug + Send + Sync + 'static> ValueBound for T {}

/// What an observation must be to sit in a planner's observation: a discrete value or a
/// [`Continuous`](crate::pomdp::Continuous) reading (hashed, not necessarily `Eq`).
pub trait ObsBound: Copy + PartialEq + Hash + Debug + Send + Sync + 'static {}
impl<T: Copy + PartialEq + Hash + Debug + Send + Sync + 'static> ObsBound for T {}

/// The part of a [`Semantics`] the back-ends read (crate-private: the three semantics are the
/// crate's).
pub trait Reading {
    /// Whether the planner feels its reflex before acting: its state and observation then
    /// carry the reflex for the coming step.
    const FEELS: bool;

    /// The planner's state over the problem's states `S` and actions `A`.
    type State<S: StateBound, A: ValueBound>: StateBound;
    /// The planner's observation over the problem's observations `Z` and actions `A`.
    type Obs<Z: ObsBound, A: ValueBound>: ObsBound;

    /// The run of the step that predicts action `a` from `x` (`None`: no step goes on from
    /// `x`, a counterfactual state without a reflex).
    fn query<S: StateBound, A: ValueBound>(x: &Self::State<S, A>, a: A) -> Option<Query<A>>;
    /// The problem's state in `x`.
    fn base<S: StateBound, A: ValueBound>(x: &Self::State<S, A>) -> &S;
    /// The reflex `x` carries.
    fn felt<S: StateBound, A: ValueBound>(x: &Self::State<S, A>) -> Option<A>;
    /// The planner state of the problem's state `s` with the reflex `felt`.
    fn state<S: StateBound, A: ValueBound>(s: S, felt: Option<A>) -> Self::State<S, A>;
    /// The observation of a step that showed `z` and left the reflex `felt`; `None` when the
    /// semantics needs an observation and `z` is none.
    fn obs<Z: ObsBound, A: ValueBound>(z: Option<Z>, felt: Option<A>) -> Option<Self::Obs<Z, A>>;
    /// An observation's reading and reflex.
    fn split<Z: ObsBound, A: ValueBound>(o: &Self::Obs<Z, A>) -> (Option<Z>, Option<A>);
    /// What the planner observes of the start state `x` before its first action.
    fn initial_obs<S: StateBound, Z: ObsBound, A: ValueBound>(
        x: &Self::State<S, A>,
    ) -> Option<Self::Obs<Z, A>>;
}

/// P(S′, Z | S, do(A = a)): the action site is set and cut from its parents (CAR-DESPOT). A
/// confounder's back-door path is closed, so the planner predicts what its own deliberate
/// choice does.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Interventional;

/// P(S′, Z | S, A = a): the action site is conditioned on, so a confounder's back-door path
/// stays open, as a model fitted to logged reflexive behaviour sees it (OAR-DESPOT): choosing
/// `a` is taken as evidence about the confounders that usually make the reflex choose `a`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Observational;

/// P(S′_a, Z_a | S, A′ = a′): the agent first feels its reflex a′ (the action the reflex
/// would take, drawn from the SCM), then chooses `a`; the step is the counterfactual "had I
/// done `a`, given that my reflex was `a′`" (Zhang & Bareinboim), by a twin-world SCM that
/// shares every site the action cannot affect (see
/// [`CausalProblem::exogenous`](crate::causal::CausalProblem::exogenous)). The reflex is part
/// of the planner's state and observation ([`ReflexState`], [`ReflexObs`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Counterfactual;

impl Semantics for Interventional {
    const NAME: &'static str = "interventional";
}
impl Semantics for Observational {
    const NAME: &'static str = "observational";
}
impl Semantics for Counterfactual {
    const NAME: &'static str = "counterfactual";
}

/// The two semantics whose planner state is the problem's state: they differ only in the run
/// that predicts an action.
macro_rules! markov_reading {
    ($sem:ty, $query:path) => {
        impl Reading for $sem {
            const FEELS: bool = false;
            type State<S: StateBound, A: ValueBound> = S;
            type Obs<Z: ObsBound, A: ValueBound> = Z;

            #[inline(always)]
            fn query<S: StateBound, A: ValueBound>(_x: &S, a: A) -> Option<Query<A>> {
                Some($query(a))
            }
            #[inline(always)]
            fn base<S: StateBound, A: ValueBound>(x: &S) -> &S {
                x
            }
            #[inline(always)]
            fn felt<S: StateBound, A: ValueBound>(_x: &S) -> Option<A> {
                None
            }
            #[inline(always)]
            fn state<S: StateBound, A: ValueBound>(s: S, _felt: Option<A>) -> S {
                s
            }
            #[inline(always)]
            fn obs<Z: ObsBound, A: ValueBound>(z: Option<Z>, _felt: Option<A>) -> Option<Z> {
                z
            }
            #[inline(always)]
            fn split<Z: ObsBound, A: ValueBound>(o: &Z) -> (Option<Z>, Option<A>) {
                (Some(*o), None)
            }
            #[inline(always)]
            fn initial_obs<S: StateBound, Z: ObsBound, A: ValueBound>(_x: &S) -> Option<Z> {
                None
            }
        }
    };
}

markov_reading!(Interventional, Query::Set);
markov_reading!(Observational, Query::Condition);

impl Reading for Counterfactual {
    const FEELS: bool = true;
    type State<S: StateBound, A: ValueBound> = ReflexState<S, A>;
    type Obs<Z: ObsBound, A: ValueBound> = ReflexObs<Z, A>;

    #[inline(always)]
    fn query<S: StateBound, A: ValueBound>(x: &ReflexState<S, A>, a: A) -> Option<Query<A>> {
        x.reflex.map(|felt| Query::Twin { felt, done: a })
    }
    #[inline(always)]
    fn base<S: StateBound, A: ValueBound>(x: &ReflexState<S, A>) -> &S {
        &x.state
    }
    #[inline(always)]
    fn felt<S: StateBound, A: ValueBound>(x: &ReflexState<S, A>) -> Option<A> {
        x.reflex
    }
    #[inline(always)]
    fn state<S: StateBound, A: ValueBound>(s: S, felt: Option<A>) -> ReflexState<S, A> {
        ReflexState {
            state: s,
            reflex: felt,
        }
    }
    #[inline(always)]
    fn obs<Z: ObsBound, A: ValueBound>(z: Option<Z>, felt: Option<A>) -> Option<ReflexObs<Z, A>> {
        Some(ReflexObs {
            obs: z,
            reflex: felt,
        })
    }
    #[inline(always)]
    fn split<Z: ObsBound, A: ValueBound>(o: &ReflexObs<Z, A>) -> (Option<Z>, Option<A>) {
        (o.obs, o.reflex)
    }
    #[inline(always)]
    fn initial_obs<S: StateBound, Z: ObsBound, A: ValueBound>(
        x: &ReflexState<S, A>,
    ) -> Option<ReflexObs<Z, A>> {
        Some(ReflexObs {
            obs: None,
            reflex: x.reflex,
        })
    }
}

/// A state of a counterfactual planner: the problem's state and the reflex the agent feels
/// there, the action its reflex would take in the coming step (`None` only in a terminal
/// state, where there is no coming step).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ReflexState<S, A> {
    /// The problem's state.
    pub state: S,
    /// The reflex felt for the coming step.
    pub reflex: Option<A>,
}

/// What a counterfactual planner observes: the sensor's reading after a step (`None` only in
/// the initial observation, before any step) and the reflex it then feels for the next step
/// (`None` when the step ended the episode).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ReflexObs<Z, A> {
    /// The observation of the step.
    pub obs: Option<Z>,
    /// The reflex felt for the next step.
    pub reflex: Option<A>,
}
