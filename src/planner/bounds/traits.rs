//! The bound protocol: [`LowerBound`] and [`UpperBound`] (`prepare` once per search, `value`
//! at every new node) and the [`RolloutPolicy`] a default-policy rollout follows.
//!
//! A bound sees the particles of one node (their states and scenario indices) and returns a
//! **weighted** value, Σ_i w·V(i) with w = 1/K the weight of one scenario, *not* discounted to
//! the root: the planner multiplies by γ^depth. A lower bound also returns an action (the
//! node's default action l₀; the planner falls back to it at the root).

use crate::error::Result;
use crate::planner::bounds::children::ChildBounds;
use crate::planner::bounds::context::{BoundCtx, BoundSetup, LazyRng};
use crate::pomdp::{Pomdp, ValuedAction};

/// A lower bound on the value of a node, with its default action.
pub trait LowerBound<P: Pomdp> {
    /// Checks that the bound fits `model` and the search's `setup`, before the search's first
    /// node: a planner calls it at the start of every search (and
    /// [`Despot::for_model`](crate::planner::Despot::for_model) at construction). The default
    /// accepts everything.
    ///
    /// # Errors
    /// [`Error::InvalidConfig`](crate::Error::InvalidConfig) naming what does not fit.
    fn prepare(&mut self, model: &P, setup: &BoundSetup) -> Result<()> {
        let _ = (model, setup);
        Ok(())
    }

    /// The weighted lower bound Σ w·V over the particles, and the action achieving it.
    ///
    /// # Errors
    /// Model errors met while simulating (a non-finite reward).
    fn value(
        &mut self,
        model: &P,
        states: &[P::State],
        ids: &[u32],
        ctx: &BoundCtx<'_>,
    ) -> Result<ValuedAction>;

    /// Not part of the interface a bound implements: [`value`](Self::value), and the bounds of
    /// the node's descendants that the bound computes on the way, for the search to reuse.
    /// Only the built-in rollout overrides it (through the crate-private `ListsChildren`; the
    /// listing's type cannot be named outside the crate); every other bound lists nothing.
    #[doc(hidden)]
    #[inline]
    fn value_listing_children(
        &mut self,
        model: &P,
        states: &[P::State],
        ids: &[u32],
        ctx: &BoundCtx<'_>,
        children: &mut ChildBounds<P::Obs>,
    ) -> Result<ValuedAction> {
        children.clear();
        self.value(model, states, ids, ctx)
    }
}

/// An upper bound on the value of a node.
pub trait UpperBound<P: Pomdp> {
    /// As [`LowerBound::prepare`].
    ///
    /// # Errors
    /// [`Error::InvalidConfig`](crate::Error::InvalidConfig) naming what does not fit (an MDP
    /// solved at another discount).
    fn prepare(&mut self, model: &P, setup: &BoundSetup) -> Result<()> {
        let _ = (model, setup);
        Ok(())
    }

    /// The weighted upper bound Σ w·V over the particles.
    ///
    /// # Errors
    /// Bound-specific (e.g. a discount the bound was not built for).
    fn value(
        &mut self,
        model: &P,
        states: &[P::State],
        ids: &[u32],
        ctx: &BoundCtx<'_>,
    ) -> Result<f64>;
}

/// A policy for default-policy rollouts: one action for all the particles of a node.
///
/// The action should be a function of the arguments (and of what the policy draws from `rng`),
/// not of the policy's own earlier calls: DESPOT takes a rollout's later levels as its node's
/// children's rollouts, which gives the tree that rolling each child out on its own gives only
/// if the same particles always get the same action. (A policy that keeps state across calls
/// still gives valid lower bounds, only other ones.)
pub trait RolloutPolicy<P: Pomdp> {
    /// Checks that the policy fits `model` before a search (called through
    /// [`DefaultPolicyLowerBound`](crate::planner::DefaultPolicyLowerBound)'s
    /// [`LowerBound::prepare`], and by POMCP at the start of a search). The default accepts
    /// everything.
    ///
    /// # Errors
    /// [`Error::InvalidConfig`](crate::Error::InvalidConfig) naming what does not fit.
    fn prepare(&mut self, model: &P, setup: &BoundSetup) -> Result<()> {
        let _ = (model, setup);
        Ok(())
    }

    /// The action for the particles `states` at `depth`, reached by `last_action` (`None` at
    /// the root of a search); `rng` gives a stream reserved for the policy's own choices at
    /// this node.
    ///
    /// # Errors
    /// Whatever the policy cannot handle (a state its table does not know).
    fn action(
        &mut self,
        model: &P,
        states: &[P::State],
        depth: usize,
        last_action: Option<usize>,
        rng: &mut LazyRng<'_>,
    ) -> Result<usize>;
}
