//! The bounds that need no search of their own: the trivial ones, the model's per-state hook,
//! and the fully observable MDP's values.

use std::sync::Arc;

use crate::error::{Error, Result};
use crate::planner::bounds::context::{BoundCtx, BoundSetup, check_bound_discount};
use crate::planner::bounds::traits::{LowerBound, UpperBound};
use crate::pomdp::model::forever;
use crate::pomdp::{FinitePomdp, MdpSolution, Pomdp, ValuedAction};

/// `best_worst_action().value / (1 − γ)` per particle: the return of repeating the action
/// whose worst reward is best.
#[derive(Debug, Clone, Copy, Default)]
pub struct TrivialLowerBound;

impl<P: Pomdp> LowerBound<P> for TrivialLowerBound {
    fn value(
        &mut self,
        model: &P,
        states: &[P::State],
        _ids: &[u32],
        ctx: &BoundCtx<'_>,
    ) -> Result<ValuedAction> {
        let b = model.best_worst_action();
        Ok(ValuedAction {
            action: b.action,
            value: ctx.weight * states.len() as f64 * forever(b.value, ctx.discount),
        })
    }
}

/// `max_reward / (1 − γ)` per particle.
#[derive(Debug, Clone, Copy, Default)]
pub struct TrivialUpperBound;

impl<P: Pomdp> UpperBound<P> for TrivialUpperBound {
    fn value(
        &mut self,
        model: &P,
        states: &[P::State],
        _ids: &[u32],
        ctx: &BoundCtx<'_>,
    ) -> Result<f64> {
        Ok(ctx.weight * states.len() as f64 * forever(model.max_reward(), ctx.discount))
    }
}

/// The model's [`Pomdp::state_upper_bound`] per particle, or the trivial bound where the hook
/// returns `None`.
#[derive(Debug, Clone, Copy, Default)]
pub struct ModelUpperBound;

impl<P: Pomdp> UpperBound<P> for ModelUpperBound {
    fn value(
        &mut self,
        model: &P,
        states: &[P::State],
        _ids: &[u32],
        ctx: &BoundCtx<'_>,
    ) -> Result<f64> {
        let trivial = forever(model.max_reward(), ctx.discount);
        let sum: f64 = states
            .iter()
            .map(|s| model.state_upper_bound(s).unwrap_or(trivial))
            .sum();
        Ok(ctx.weight * sum)
    }
}

/// The optimal value of the fully observable MDP: a valid upper bound on the POMDP value.
#[derive(Debug, Clone)]
pub struct MdpUpperBound {
    solution: Arc<MdpSolution>,
}

impl MdpUpperBound {
    /// Solves the model's MDP at the model's discount (tolerance 1e-6 on a sweep).
    ///
    /// # Errors
    /// As [`solve_mdp`](crate::pomdp::solve_mdp).
    pub fn new<P: FinitePomdp>(model: &P) -> Result<Self> {
        Ok(Self {
            solution: Arc::new(crate::pomdp::solve_mdp(model, 1e-6, 100_000)?),
        })
    }

    /// Uses a solution already computed (shared, e.g. with a
    /// [`ModeMdpPolicy`](crate::planner::ModeMdpPolicy)).
    pub fn from_solution(solution: Arc<MdpSolution>) -> Self {
        Self { solution }
    }

    /// The solution.
    pub fn solution(&self) -> &Arc<MdpSolution> {
        &self.solution
    }
}

/// [`Error::InvalidConfig`] unless `solution` is an MDP solution of `model` (as many states)
/// at `discount`.
pub(crate) fn check_solution<P: FinitePomdp>(
    what: &'static str,
    solution: &MdpSolution,
    model: &P,
    discount: f64,
) -> Result<()> {
    if solution.values.len() != model.num_states() {
        return Err(Error::InvalidConfig {
            param: what,
            reason: format!(
                "the MDP solution has {} states but the model has {}: solve the MDP of the \
                 model the planner plans with",
                solution.values.len(),
                model.num_states()
            ),
        });
    }
    check_bound_discount(what, solution.discount, discount)
}

impl<P: FinitePomdp> UpperBound<P> for MdpUpperBound {
    fn prepare(&mut self, model: &P, setup: &BoundSetup) -> Result<()> {
        check_solution("MdpUpperBound", &self.solution, model, setup.discount)
    }

    fn value(
        &mut self,
        model: &P,
        states: &[P::State],
        _ids: &[u32],
        ctx: &BoundCtx<'_>,
    ) -> Result<f64> {
        // Kept in every call (two comparisons): a planner of the user's own may skip
        // `prepare`, and the table is indexed by state.
        check_solution("MdpUpperBound", &self.solution, model, ctx.discount)?;
        let v = &self.solution.values;
        let mut sum = 0.0;
        for s in states {
            sum += v[model.index_of(s)?];
        }
        Ok(ctx.weight * sum)
    }
}
