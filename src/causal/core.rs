//! [`Bridge`]: a causal problem validated and resolved against its step's graph, shared by both
//! back-ends. It samples the step SCM with a stream (the sampled back-end; the tabulated one
//! runs it under the inference runners through `run::StepModel`) and answers the planner's
//! hooks (rollout action, legality, a state's upper bound) from the problem.

use crate::causal::run::{Query, RunOutcome, run_query};
use crate::causal::sites::{Sites, resolve};
use crate::causal::step::Spec;
use crate::effects::{Handler, Sampler};
use crate::error::{Error, Result};
use crate::rng::Stream;
use crate::value::Category;

/// A run's outcome for problem `P`.
pub(crate) type Outcome<P> = RunOutcome<<P as Spec>::State, <P as Spec>::Obs, <P as Spec>::Action>;

/// A causal problem with its sites resolved: what every back-end holds.
#[derive(Clone)]
pub(crate) struct Bridge<P> {
    pub(crate) problem: P,
    pub(crate) sites: Sites,
}

impl<P: Spec> Bridge<P> {
    /// Validates `problem` and resolves its sites (see [`resolve`]).
    ///
    /// # Errors
    /// The problem's validation errors.
    pub(crate) fn new(problem: &P) -> Result<Self> {
        Ok(Bridge {
            sites: resolve(problem)?,
            problem: problem.clone(),
        })
    }

    /// Runs query `q` of the step from `s` once through `handler` (an inference runner),
    /// `obs_given` the observation whose likelihood to score (a particle filter's weight).
    ///
    /// # Errors
    /// The run's (a model error, a site never visited, a wrong type, pruning).
    #[inline(always)]
    pub(crate) fn run<H: Handler<f64>>(
        &self,
        s: &P::State,
        q: Query<P::Action>,
        obs_given: Option<P::Obs>,
        handler: &mut H,
    ) -> Result<Outcome<P>> {
        run_query(&self.problem, &self.sites, s, q, obs_given, handler)
    }

    /// Samples query `q` of the step from `s` once with `rng`: the outcome and the
    /// log-probability of its evidence (the conditioned action, `observe!` sites).
    ///
    /// # Errors
    /// As [`run`](Self::run), and [`Error::TooManySites`].
    #[inline(always)]
    pub(crate) fn sample(
        &self,
        s: &P::State,
        q: Query<P::Action>,
        obs_given: Option<P::Obs>,
        rng: &mut Stream,
    ) -> Result<(Outcome<P>, f64)> {
        let mut sampler = Sampler::new(rng, false);
        let out = self.run(s, q, obs_given, &mut sampler)?;
        sampler.check_sites()?;
        Ok((out, sampler.log_likelihood()))
    }

    /// The number of actions.
    #[inline]
    pub(crate) fn num_actions(&self) -> usize {
        self.problem.num_actions()
    }

    /// The action of index `a`.
    ///
    /// # Errors
    /// [`Error::InvalidAction`] for an index past the action type's values.
    #[inline]
    pub(crate) fn action(&self, a: usize) -> Result<P::Action> {
        P::Action::from_index(a).ok_or_else(|| Error::InvalidAction {
            action: a,
            actions: P::Action::COUNT.unwrap_or(0),
        })
    }

    /// The user's rollout action at `first` (a node's first particle), as the action index a
    /// [`Pomdp`](crate::pomdp::Pomdp) default action is.
    #[inline]
    pub(crate) fn default_action(&self, first: Option<&P::State>) -> Option<usize> {
        first
            .and_then(|s| self.problem.rollout_at(s))
            .map(Category::index)
    }

    /// Whether the user's legality rule allows the action of index `a` in `s`; an index that
    /// names no action is left to the planner's range check.
    #[inline]
    pub(crate) fn legal(&self, s: &P::State, a: usize) -> bool {
        P::Action::from_index(a).is_none_or(|act| self.problem.legal_at(s, act))
    }

    /// The user's upper bound on the value of `s`, if given.
    #[inline]
    pub(crate) fn upper_bound(&self, s: &P::State) -> Option<f64> {
        self.problem.upper_bound_at(s)
    }

    /// The sites on a back-door path from the action to the successor, the observation or the
    /// reward.
    pub(crate) fn confounders(&self) -> &[&'static str] {
        &self.sites.confounders
    }
}
