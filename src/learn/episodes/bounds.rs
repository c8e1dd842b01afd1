//! The two bounds every part of the episode learner shares, named once.

use std::hash::Hash;

use crate::causal::CausalStep;
use crate::effects::Model;
use crate::learn::episodes::format::LogValue;
use crate::learn::tape::Var;

/// A causal problem whose episodes can be logged and learned from: its states can be told
/// apart (the forward algorithm keys its belief by them) and its observations logged.
/// Every [`CausalStep`] with `Eq + Hash` states and [`LogValue`] observations is one.
pub trait LoggedProblem: CausalStep<State: Eq + Hash, Obs: LogValue> {}

impl<P: CausalStep<State: Eq + Hash, Obs: LogValue>> LoggedProblem for P {}

/// The step SCM the learner fits for problem `P`: a closure from a state to the `#[model]`
/// run with the tape's [`Var`] (`|s: &Patient| ward_learner::<Var>(*s)`), returning the
/// successor.
pub trait LearnerStep<P: CausalStep>: Fn(&P::State) -> Self::Step {
    /// The model the closure returns.
    type Step: Model<Var, Output = P::State>;
}

impl<P, F, M> LearnerStep<P> for F
where
    P: CausalStep,
    F: Fn(&P::State) -> M,
    M: Model<Var, Output = P::State>,
{
    type Step = M;
}
