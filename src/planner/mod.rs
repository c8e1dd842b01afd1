//! Online POMDP planners: anytime regularised DESPOT (AR-DESPOT) and POMCP, both behind the
//! planner-neutral [`Planner`](crate::pomdp::Planner) trait.
//!
//! ## DESPOT
//!
//! [`Despot`] implements the anytime algorithm of Somani, Ye, Hsu & Lee (NIPS 2013) and Ye,
//! Somani, Hsu & Lee (JAIR 2017), following the authors' C++ code (AdaCompNUS/despot) for
//! behaviour:
//!
//! - **Scenarios.** At each search K states are drawn from the belief by systematic
//!   resampling and shuffled; scenario *i* at depth *d* steps with the generator
//!   `crate::rng::stream(seed, i, d)`, the same for every action tried at a node.
//! - **Bounds**, all stored weighted (|Φ_b|/K) and discounted to the root (γ^Δ), the paper's
//!   RWDU: at a new belief node l = l₀ = γ^Δ·L(Φ_b) with L a [`LowerBound`], U = γ^Δ·U(Φ_b)
//!   with U an [`UpperBound`], μ = U − λ; μ := l when μ < l or at depth D − 1. An action node
//!   pays ρ = γ^Δ Σ w r − λ and sums its children.
//! - **Trials** descend to the action with the largest μ (first on ties) and then to the
//!   child with the largest weighted excess uncertainty WEU(b) = (μ − l)(b) − ξ·|Φ_b|/K·(μ −
//!   l)(b₀) (the later child on ties), expanding every action of a leaf that is
//!   [legal](crate::pomdp::Pomdp::legal) in all its particles, while depth < D and WEU > 0;
//!   then back up: belief nodes take max(l₀, max_a ·), action nodes ρ + Σ children; lower
//!   bounds only rise, upper bounds only fall.
//! - **Budget**: trials (deterministic) or wall time, a trial cap, and the root gap ε₀.
//! - **Root action**: the largest action lower bound, lowest index on ties, unless the
//!   default policy's value l₀(b₀) is larger or the root was never expanded, in which case
//!   the default policy's action (the C++ fallback) when it is legal at the root.
//!
//! ## Decisions where the C++ code, the paper and ARDESPOT.jl differ (`docs/planner.md`)
//!
//! 1. **Time budget.** We measure *wall time of the search call*, from its start: scenario
//!    sampling and the root's bounds count against the budget (the C++ code excludes them and
//!    uses process CPU time; ARDESPOT.jl uses wall time). Rust's standard library has no
//!    per-thread CPU clock, and process CPU time is meaningless when rayon runs episodes in
//!    parallel. We keep the C++ stopping rule (stop when `used·(n+1)/n ≥ budget`, the first
//!    trial always runs) and in addition check the deadline inside rollouts: past it, the
//!    remaining particles of a rollout get the trivial bound at once, so a step overruns its
//!    budget by at most one level of one rollout plus one node expansion.
//! 2. **Randomness.** Each (scenario, depth) has its own seedable generator (as in
//!    ARDESPOT.jl's memorising source) instead of one uniform double: a step may draw any
//!    number of values. The semantics — one stream per scenario and depth, shared by every
//!    action — are the C++ ones. Streams are derived by hashing (seed, scenario, depth); a
//!    search keeps those of its first depths in a depth-major table of at most 16 MiB (all
//!    of them at the usual K and D) and derives deeper ones when used.
//! 3. **Stored values.** As in the C++ code: every value is weighted and discounted to the
//!    root, and each belief node keeps l₀ (its default value and action) and the unregularised
//!    utility upper bound U needed by the blocker test.
//! 4. **Blockers.** `FindBlocker` walks up from the node itself with count = 1, 2, … (C++,
//!    not ARDESPOT.jl's start at the parent), and the C++ sibling rule is kept: when the
//!    blocker is an ancestor, all observation siblings under the node's parent action are
//!    pruned. Pruning differs from both: a pruned node **keeps its lower bound and closes its
//!    gap at it** (μ := l, U := min(U, l)) instead of resetting l, μ and U to l₀. Lower bounds
//!    therefore stay monotone and l ≤ μ holds at every node (a property test checks it),
//!    while exploration below pruned nodes stops as in the C++ code; when the blocker is the
//!    node itself and U is valid, l = l₀ already, so the two rules coincide. Backups also
//!    clamp μ ≥ l, which can otherwise fail above pruned nodes.
//! 5. **Root action.** The C++ rule (argmax of the action lower bounds, lowest index first;
//!    the default policy's action if l₀(b₀) is better or the root is unexpanded). Ties are not
//!    broken at random (ARDESPOT.jl) so searches are reproducible, and there is no `NoGap`
//!    error: the default action is what ARDESPOT.jl users ask for (issue #22).
//! 6. **ε₀** is a parameter ([`DespotConfig::epsilon0`]), default 1e-6 as hard-coded in C++;
//!    [`DespotConfig::max_trials`] is ARDESPOT.jl's trial cap.
//! 7. **Branching.** All actions are expanded at once (both implementations); no progressive
//!    widening.
//!
//! Other details: the tree is rebuilt at every search (no reuse, as in both implementations)
//! but its arena is kept; only expanded belief nodes store their particles (a new child's
//! particles live in a scratch buffer while its bounds are computed and are re-derived from
//! its parent's, exactly, if it is expanded), so memory grows with trials rather than with the
//! nodes created; the streams of deep levels are derived when used, not tabulated (at most 16
//! MiB of them per search, whatever K and D); bounds that return NaN or ±∞ are errors
//! ([`Error::NonFiniteBound`]), as is a model step with a non-finite reward
//! ([`Error::NonFiniteReward`]).
//!
//! [`Error::NonFiniteBound`]: crate::Error::NonFiniteBound
//! [`Error::NonFiniteReward`]: crate::Error::NonFiniteReward

// One public path per item: the modules are private and their items re-exported here.
mod bounds;
mod config;
mod despot;
mod group;
mod pomcp;
mod scenarios;
mod step;

pub use bounds::{
    BoundCtx, BoundSetup, DefaultPolicyLowerBound, LazyRng, LowerBound, MdpUpperBound,
    ModeMdpPolicy, ModelPolicy, ModelUpperBound, RandomPolicy, RolloutPolicy, TrivialLowerBound,
    TrivialUpperBound, UpperBound, check_bound_discount,
};
pub use config::{Budget, CrossedBounds, DEFAULT_MEMORY_LIMIT, DespotConfig, MAX_DEPTH};
pub use despot::{DefaultBoundsDespot, Despot, NodeView, SearchStats};
pub use pomcp::{
    Exploration, MAX_OWN_PARTICLES, MAX_REINVIGORATION_STEPS, Pomcp, PomcpConfig, PomcpStats,
    RootBelief,
};
