//! The three ways a planner can read an SCM's transitions, as types.

use std::fmt::Debug;
use std::hash::Hash;

/// How a planner reads the transitions of a causal problem: [`Interventional`] (CAR-DESPOT),
/// [`Observational`] (OAR-DESPOT) or [`Counterfactual`]. A type, so the choice is made once,
/// when the model is built, and costs nothing per step.
pub trait Semantics: Copy + Default + Debug + Send + Sync + 'static + sealed::Sealed {
    /// A short name for reports (`"interventional"`).
    const NAME: &'static str;
    /// Which of the three it is.
    const KIND: Kind;
}

/// The three semantics as a value (for code that handles them alike).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kind {
    /// [`Interventional`].
    Interventional,
    /// [`Observational`].
    Observational,
    /// [`Counterfactual`].
    Counterfactual,
}

/// A semantics whose planner state is the problem's state (interventional or observational).
pub trait Markov: Semantics {
    /// Whether the action site is conditioned on (observational) rather than set (`do`).
    const CONDITION: bool;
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
    const KIND: Kind = Kind::Interventional;
}
impl Semantics for Observational {
    const NAME: &'static str = "observational";
    const KIND: Kind = Kind::Observational;
}
impl Semantics for Counterfactual {
    const NAME: &'static str = "counterfactual";
    const KIND: Kind = Kind::Counterfactual;
}
impl Markov for Interventional {
    const CONDITION: bool = false;
}
impl Markov for Observational {
    const CONDITION: bool = true;
}

mod sealed {
    pub trait Sealed {}
    impl Sealed for super::Interventional {}
    impl Sealed for super::Observational {}
    impl Sealed for super::Counterfactual {}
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
