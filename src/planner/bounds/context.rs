//! What a search tells its bounds: the settings before it begins ([`BoundSetup`]) and, at
//! every node, the node's depth, the discount, a scenario's weight, the action into the node
//! and the scenario streams ([`BoundCtx`]); the policy's lazily created stream ([`LazyRng`]).

use std::cell::Cell;
use std::time::Instant;

use crate::error::{Error, Result};
use crate::planner::scenarios::ScenarioStreams;
use crate::rng::{Stream, derive_seed, stream};

/// The seed of the policy streams of a search seeded `seed`.
#[inline]
pub(crate) fn policy_seed(seed: u64) -> u64 {
    derive_seed(seed, crate::rng::keys::DESPOT_POLICY, 0)
}

/// What a search tells its bounds before it begins: the planner's settings and the model's
/// discount. A bound checks in its [`prepare`](crate::planner::LowerBound::prepare) that it
/// fits them (a bound solved at another discount, or for another model, is refused there,
/// before any node is evaluated) and may size its buffers.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct BoundSetup {
    /// K, the number of scenarios (a node holds at most K particles).
    pub scenarios: usize,
    /// The search depth D.
    pub depth: usize,
    /// γ, the model's discount.
    pub discount: f64,
}

impl BoundSetup {
    /// The setup of a search of `scenarios` scenarios to `depth` at `discount`: what a planner
    /// of one's own passes to the crate's bounds' `prepare`.
    pub fn new(scenarios: usize, depth: usize, discount: f64) -> BoundSetup {
        BoundSetup {
            scenarios,
            depth,
            discount,
        }
    }
}

/// Checks that `built_for`, the discount a bound named `bound` was computed at, is the
/// search's `discount` (for a bound of one's own that depends on γ).
///
/// ```
/// use cardespot::planner::check_bound_discount;
/// assert!(check_bound_discount("my bound", 0.95, 0.95).is_ok());
/// let e = check_bound_discount("my bound", 0.9, 0.95).unwrap_err();
/// assert!(e.to_string().contains("γ = 0.9"));
/// ```
///
/// # Errors
/// [`Error::InvalidConfig`] (parameter `discount`) when they differ by more than 1e-12.
pub fn check_bound_discount(bound: &'static str, built_for: f64, discount: f64) -> Result<()> {
    if (built_for - discount).abs() > 1e-12 {
        return Err(Error::InvalidConfig {
            param: "discount",
            reason: format!(
                "the {bound} was computed for γ = {built_for} but the planner plans with the \
                 model's γ = {discount}; build it from the model the planner plans with"
            ),
        });
    }
    Ok(())
}

/// What a bound knows about the node it evaluates.
#[derive(Debug, Clone, Copy)]
pub struct BoundCtx<'a> {
    /// The node's depth Δ (the root is 0).
    pub depth: usize,
    /// The search depth D: simulations never go deeper than D − 1.
    pub search_depth: usize,
    /// γ.
    pub discount: f64,
    /// The weight of one scenario, 1/K.
    pub weight: f64,
    /// The action on the edge into the node (`None` at the root of a search, whose history the
    /// planner does not see): what a history-based rollout policy starts from.
    pub last_action: Option<usize>,
    /// What the search shares with every bound it calls: its seed, streams, deadline and step
    /// count.
    pub(crate) search: SearchLink<'a>,
}

/// The search's side of a [`BoundCtx`]: nothing a bound reads directly, only through the
/// context's methods.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SearchLink<'a> {
    pub(crate) seed: u64,
    /// [`policy_seed`] of `seed`, when the search computed it once for all its nodes.
    pub(crate) policy_seed: Option<u64>,
    pub(crate) deadline: Option<Instant>,
    /// The search's scenario streams (`None` outside a search: each stream is then derived in
    /// full).
    pub(crate) streams: Option<&'a ScenarioStreams>,
    /// The search's count of model steps ([`BoundCtx::count_steps`]).
    pub(crate) steps: Option<&'a Cell<u64>>,
}

impl SearchLink<'static> {
    /// Outside a search: streams derived in full, no deadline, no count.
    pub(crate) const fn detached(seed: u64) -> Self {
        Self {
            seed,
            policy_seed: None,
            deadline: None,
            streams: None,
            steps: None,
        }
    }
}

impl BoundCtx<'static> {
    /// A context for evaluating a bound outside a search (tests, diagnostics).
    pub fn new(depth: usize, search_depth: usize, discount: f64, weight: f64, seed: u64) -> Self {
        Self {
            depth,
            search_depth,
            discount,
            weight,
            last_action: None,
            search: SearchLink::detached(seed),
        }
    }

    /// The same context for a node reached by action `a`.
    #[must_use]
    pub fn after_action(mut self, a: usize) -> Self {
        self.last_action = Some(a);
        self
    }
}

impl BoundCtx<'_> {
    /// The context of a child of the node, reached by action `a`: one level deeper.
    ///
    /// ```
    /// use cardespot::planner::BoundCtx;
    /// let child = BoundCtx::new(3, 90, 0.95, 0.01, 7).child(2);
    /// assert_eq!((child.depth, child.last_action), (4, Some(2)));
    /// ```
    #[must_use]
    pub fn child(mut self, a: usize) -> Self {
        self.depth += 1;
        self.last_action = Some(a);
        self
    }
}

impl BoundCtx<'_> {
    /// The random stream of `scenario` at `depth`, `crate::rng::stream(seed, scenario,
    /// depth)`: the one every step of that scenario at that depth uses, in the tree and in
    /// rollouts alike.
    #[inline(always)]
    pub fn stream(&self, scenario: u32, depth: usize) -> Stream {
        match self.search.streams {
            Some(s) => s.get(scenario, depth),
            None => stream(self.search.seed, u64::from(scenario), depth as u64),
        }
    }

    /// A stream for a policy's own choices at a node (keyed by its first scenario).
    #[inline]
    pub fn policy_stream(&self, scenario: u32, depth: usize) -> Stream {
        let seed = match self.search.policy_seed {
            Some(s) => s,
            None => policy_seed(self.search.seed),
        };
        stream(seed, u64::from(scenario), depth as u64)
    }

    /// Whether the search's time budget has run out (never, for a trial budget).
    #[inline]
    pub fn expired(&self) -> bool {
        self.search.deadline.is_some_and(|d| Instant::now() >= d)
    }

    /// Adds `n` model steps to the search's count
    /// ([`SearchStats::model_steps`](crate::planner::SearchStats::model_steps)): a bound that
    /// steps the model calls it (the built-in rollouts do). Outside a search it does nothing.
    #[inline]
    pub fn count_steps(&self, n: usize) {
        if let Some(c) = self.search.steps {
            c.set(c.get() + n as u64);
        }
    }

    /// A lazily created [`policy_stream`](Self::policy_stream).
    #[inline]
    pub fn lazy_policy_stream(&self, scenario: u32, depth: usize) -> LazyRng<'_> {
        LazyRng {
            source: Source::Lazy {
                ctx: self,
                scenario,
                depth,
                rng: None,
            },
        }
    }
}

/// A policy's random stream, created on first use (most policies never draw).
#[derive(Debug)]
pub struct LazyRng<'a> {
    source: Source<'a>,
}

#[derive(Debug)]
enum Source<'a> {
    /// DESPOT: the policy stream of (scenario, depth), derived when first asked for.
    Lazy {
        ctx: &'a BoundCtx<'a>,
        scenario: u32,
        depth: usize,
        rng: Option<Stream>,
    },
    /// A stream the caller owns (POMCP passes its simulation's stream).
    Borrowed(&'a mut Stream),
}

impl<'a> LazyRng<'a> {
    /// A policy stream that is `rng` itself: what a planner with one stream per simulation
    /// passes to a [`RolloutPolicy`](crate::planner::RolloutPolicy).
    pub fn from_rng(rng: &'a mut Stream) -> Self {
        Self {
            source: Source::Borrowed(rng),
        }
    }

    /// The stream.
    #[inline]
    pub fn get(&mut self) -> &mut Stream {
        match &mut self.source {
            Source::Lazy {
                ctx,
                scenario,
                depth,
                rng,
            } => {
                let (ctx, scenario, depth) = (*ctx, *scenario, *depth);
                rng.get_or_insert_with(|| ctx.policy_stream(scenario, depth))
            }
            Source::Borrowed(rng) => rng,
        }
    }
}
