//! The crate's error type, [`enum@Error`], and [`ConfigError`], the one of the settings (the
//! distributions' [`ParamError`](crate::dist::ParamError) and the addresses'
//! [`AddrError`](crate::effects::AddrError) live with them); each narrow type converts into
//! `Error`.
//!
//! Every variant names the site, distribution or parameter at fault and says how to fix it.

use thiserror::Error;

/// Everything that can go wrong in `cardespot`.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum Error {
    /// A distribution was given a parameter outside its domain.
    #[error("invalid parameter `{param}` of {dist}: {reason}")]
    InvalidParameter {
        /// The distribution, e.g. `Categorical`.
        dist: &'static str,
        /// The parameter, e.g. `probs[2]`.
        param: String,
        /// What is wrong and what is expected.
        reason: String,
    },
    /// A handler (condition, intervene, replay, …) names a site the model does not have.
    #[error("{handler} names site `{site}`, which model `{model}` does not have{hint}")]
    UnknownSite {
        /// The handler that named it.
        handler: &'static str,
        /// The address as the user wrote it.
        site: String,
        /// The model's name.
        model: &'static str,
        /// A suggestion (", did you mean `x`? sites are: …").
        hint: String,
    },
    /// A handler names a site that exists but was never visited during the query.
    #[error(
        "{handler} names site `{site}`, which the model never visited in this query \
         (the sites of `{model}`: {visited}); check the index or the branch that reaches it"
    )]
    SiteNotVisited {
        /// The handler that named it.
        handler: &'static str,
        /// The address.
        site: String,
        /// The model's name.
        model: &'static str,
        /// The static sites of the model.
        visited: String,
    },
    /// A value of the wrong type was given for a site.
    #[error(
        "site `{site}` holds values of type `{expected}`, but {handler} gave a value of type `{got}`"
    )]
    WrongType {
        /// The handler that gave the value.
        handler: &'static str,
        /// The site.
        site: String,
        /// The type the site's distribution produces.
        expected: &'static str,
        /// The type of the given value.
        got: &'static str,
    },
    /// An integer was given for a site of a narrower integer type, outside that type's range
    /// (300 for a `u8` site).
    #[error(
        "site `{site}` holds values of type `{expected}`, but {handler} gave {value}, outside \
         that type's range"
    )]
    OutOfRange {
        /// The handler that gave the value.
        handler: &'static str,
        /// The site.
        site: String,
        /// The site's integer type.
        expected: &'static str,
        /// The given integer.
        value: String,
    },
    /// The evidence has probability zero under the model.
    #[error(
        "the evidence has probability zero: every execution was ruled out at site `{site}` \
         (its observed value has zero probability there); check the observed value or the model"
    )]
    ZeroEvidence {
        /// The observed site that most often ruled an execution out.
        site: String,
    },
    /// Every execution has probability zero and no observed value ruled one out: a latent
    /// site's distribution gives the values it can take no mass (a `Delta` at NaN, which
    /// equals no value), or a value a handler imposed has probability zero.
    #[error(
        "every execution has probability zero, and no observed value ruled one out: {}",
        describe_zero(site.as_deref())
    )]
    ZeroProbability {
        /// The latent site whose own distribution gave its values no mass, if one did.
        site: Option<String>,
    },
    /// Exact enumeration met a site whose distribution has no finite support.
    #[error(
        "site `{site}` has a {dist} distribution, whose support is not finite, so it cannot be \
         enumerated; condition or intervene on it, or use importance sampling"
    )]
    InfiniteSupport {
        /// The site.
        site: String,
        /// The distribution's name.
        dist: &'static str,
    },
    /// A given (observed, conditioned or replayed) value has a log-density of +∞ or NaN.
    #[error(
        "the value given at site `{site}` lies where its {dist} density is unbounded or \
         undefined, so it cannot weigh an execution: move the value off the support's boundary, \
         or use parameters whose density is finite there (concentrations ≥ 1)"
    )]
    UnboundedDensity {
        /// The site.
        site: String,
        /// The distribution's name.
        dist: &'static str,
    },
    /// The same address was visited twice in one execution.
    #[error(
        "site `{site}` was visited twice in one execution; give sites in loops an index, e.g. \
         `sample!([t] => dist)`"
    )]
    DuplicateAddress {
        /// The address.
        site: String,
    },
    /// A site was visited with an index component outside `0..=u32::MAX`.
    #[error(
        "site `{site}` was given the index {value} (component {position}); site indices must \
         lie in 0..=4294967295, since a negative or larger index would alias another address: \
         check the index expression"
    )]
    InvalidIndex {
        /// The site.
        site: &'static str,
        /// Which component (0 for the first).
        position: usize,
        /// The value given.
        value: String,
    },
    /// An address string could not be parsed.
    #[error("cannot parse address `{text}`: {reason}")]
    BadAddress {
        /// The text given.
        text: String,
        /// Why.
        reason: String,
    },
    /// Enumeration would visit more executions than allowed.
    #[error(
        "enumeration stopped after {limit} executions; the model's choice tree is too large to \
         enumerate: use importance sampling or raise the limit"
    )]
    TooManyExecutions {
        /// The limit that was hit.
        limit: usize,
    },
    /// One execution of a model visited more sites than allowed.
    #[error(
        "one execution of the model visited more than {limit} sites: a loop of sites that never \
         ends? If the model really is that large, raise the query's max_sites"
    )]
    TooManySites {
        /// The limit that was hit.
        limit: usize,
    },
    /// A query or search would need more memory than its limit allows.
    #[error(
        "{what} would need about {bytes:.3e} bytes, above its memory limit of {limit} bytes; \
         {hint}"
    )]
    MemoryLimit {
        /// What needed the memory.
        what: &'static str,
        /// The estimate.
        bytes: f64,
        /// The limit.
        limit: usize,
        /// How to get within it.
        hint: &'static str,
    },
    /// A model with fitted parameters reached a declared parameter the parameter set has no
    /// value for.
    #[error(
        "site `{site}` is a parameter of the model, but the parameter set has no value for it, \
         so it would be drawn from its prior: fit it, add it to the parameter file, or condition \
         or intervene on it"
    )]
    MissingParameter {
        /// The site.
        site: String,
    },
    /// The learner met a continuous site with a prior that no record observes and that the
    /// model does not declare a parameter: fitting it would give every record one shared value.
    #[error(
        "site `{site}` is continuous, no record observes it, and the model does not declare it a \
         parameter, so the learner would fit one value of it shared by every record. If it is one \
         value for all records, declare it `param!(prior = ..)` (or `param!(init)` without a \
         prior); if it varies from record to record, MAP learning cannot sum it out: observe it \
         in every record, or make it discrete so that it is enumerated"
    )]
    UndeclaredParameter {
        /// The site.
        site: String,
    },
    /// A file could not be read or written (build it with [`Error::io`]).
    #[error("cannot {action} `{path}`: {source}")]
    Io {
        /// `read` or `write`.
        action: &'static str,
        /// The file.
        path: String,
        /// The kind of failure (not found, permission denied, …).
        kind: std::io::ErrorKind,
        /// The operating system's error (a [`std::io::Error`]).
        #[source]
        source: Cause,
    },
    /// A query was given an argument it cannot use (zero particles, a missing site, …).
    #[error("invalid query: {0}")]
    InvalidQuery(String),
    /// A logged episode the model cannot explain, at one of its steps: the error there
    /// (an unknown site, a value of the wrong type, a step of probability zero, …).
    #[error(
        "episode #{episode} of the log (counted from 0, in the order logged), step {step}: \
         {source}"
    )]
    InEpisode {
        /// The episode's number in the log (the first time it was logged).
        episode: u64,
        /// The step, counted from 0.
        step: usize,
        /// What is wrong there.
        #[source]
        source: Box<Error>,
    },
    /// Learning diverged: a non-finite loss, gradient or parameter.
    #[error("learning diverged: {what} became {value}; {hint}")]
    Diverged {
        /// What became non-finite, naming the parameter where one is at fault.
        what: String,
        /// The value it took.
        value: f64,
        /// How to fix it.
        hint: String,
    },
    /// An error raised by the user's model code (build it with [`Error::model`]); its cause
    /// stays reachable through [`std::error::Error::source`].
    #[error("model error: {0}")]
    Model(#[source] Cause),
    /// A planner or simulator was configured with a value outside its domain.
    #[error("invalid configuration `{param}`: {reason}")]
    InvalidConfig {
        /// The parameter, e.g. `discount`.
        param: &'static str,
        /// What is wrong and what is expected.
        reason: String,
    },
    /// A belief update ruled out every particle.
    #[error(
        "the belief lost every particle at step {step} (action {action}, observation {obs}): \
         no particle explains the observation; use more particles, an exact update \
         (`ExactUpdater`) or reinitialise the belief from the prior"
    )]
    BeliefDepleted {
        /// The episode step (0-based) whose update failed.
        step: usize,
        /// The action taken.
        action: usize,
        /// The observation received, as `Debug` text.
        obs: String,
    },
    /// A model's step returned a NaN or infinite reward.
    #[error(
        "the model's step returned a non-finite reward ({reward}) for action {action} at depth \
         {depth}; every reward must be a finite number, check the model's reward function"
    )]
    NonFiniteReward {
        /// The action that was simulated.
        action: usize,
        /// The tree depth (or episode step) of the simulation.
        depth: usize,
        /// The offending value.
        reward: f64,
    },
    /// A bound returned a NaN or infinite value.
    #[error(
        "the {bound} returned a non-finite value ({value}) at depth {depth}; bounds must be \
         finite numbers (check the model's reward range and the bound's implementation)"
    )]
    NonFiniteBound {
        /// Which bound, e.g. `lower bound`.
        bound: &'static str,
        /// The tree depth of the node.
        depth: usize,
        /// The offending value.
        value: f64,
    },
    /// A node's upper bound came out below its default policy's value, and the planner was set
    /// to refuse crossed bounds ([`CrossedBounds::Refuse`](crate::planner::CrossedBounds)).
    #[error(
        "at depth {depth} the upper bound ({upper}) is below the default policy's value \
         ({lower}), so it is not an upper bound: fix the bound (it must be at least the return \
         of any policy from every state), or set `crossed_bounds: CrossedBounds::Raise` to \
         raise it to the lower bound as the C++ DESPOT does"
    )]
    CrossedBounds {
        /// The tree depth of the node.
        depth: usize,
        /// The default policy's value there (discounted from the root).
        lower: f64,
        /// The upper bound there (discounted from the root, before the regularisation λ).
        upper: f64,
    },
    /// An action index outside `0..num_actions()`.
    #[error(
        "action {action} does not exist: the model has {actions} actions, numbered 0 to {}; \
         check the planner or the caller that chose it",
        actions.saturating_sub(1)
    )]
    InvalidAction {
        /// The action given.
        action: usize,
        /// The number of actions of the model.
        actions: usize,
    },
    /// A state that a finite model does not have (not in its table of states).
    #[error(
        "state {state} is not one of the model's {states} states; a tabulated model only \
         knows the states it was built over: add it to the list given to `tabulate`, or use a \
         sampled model"
    )]
    UnknownState {
        /// The state, as `Debug` text.
        state: String,
        /// The number of states the model has.
        states: usize,
    },
    /// A belief was built from particles that cannot form a distribution.
    #[error("invalid belief: {0}")]
    InvalidBelief(String),
    /// Internal signal: an execution reached probability zero and was abandoned (see
    /// [`Error::is_pruned`]). Only the crate's base runners make it: `Pruning` has no public
    /// constructor.
    #[doc(hidden)]
    #[error("internal: execution pruned at zero probability")]
    Pruned(Pruning),
}

/// The explanation of [`Error::ZeroProbability`].
fn describe_zero(site: Option<&str>) -> String {
    match site {
        Some(s) => format!(
            "the distribution of latent site `{s}` gives every value it can take probability \
             zero (a Delta at NaN equals no value, so it has none); check its parameters"
        ),
        None => "a value a handler imposed (by replay, or an intervention on a scored site) has \
                 probability zero; check the value given"
            .to_string(),
    }
}

/// The payload of the internal pruning signal: it cannot be constructed outside the crate
/// (only passed on, as any error a handler receives).
#[doc(hidden)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Pruning(());

impl Error {
    /// An [`Error::InvalidParameter`] with `edit` applied to its parameter and reason (to say
    /// where the distribution was built); any other error as it is.
    pub(crate) fn edit_parameter(self, edit: impl FnOnce(&mut String, &mut String)) -> Self {
        match self {
            Error::InvalidParameter {
                dist,
                mut param,
                mut reason,
            } => {
                edit(&mut param, &mut reason);
                Error::InvalidParameter {
                    dist,
                    param,
                    reason,
                }
            }
            other => other,
        }
    }

    /// The signal of an execution that the base runner stopped at probability zero (evidence,
    /// or an enumerated support point, of probability zero): a weight of zero, not a failure.
    /// The queries turn it into a zero weight; a loop of one's own over
    /// `model.run(&mut sampler)` should too (and pass every other error on).
    ///
    /// ```
    /// use cardespot::effects::{Model, Sampler};
    /// use cardespot::prelude::*;
    /// use cardespot::rng::Stream;
    /// use rand::SeedableRng;
    ///
    /// #[model]
    /// fn never() -> bool {
    ///     let x = sample!(Bernoulli::new(0.0)?);
    ///     x
    /// }
    ///
    /// let m = never().condition(values! { x => true });
    /// let mut sampler = Sampler::<Stream, f64>::new(Stream::seed_from_u64(1), false);
    /// assert!(m.run(&mut sampler).unwrap_err().is_pruned());
    /// // A query weighs it zero: with no other execution, the evidence is impossible.
    /// assert!(matches!(m.importance(10, 0), Err(Error::ZeroEvidence { .. })));
    /// ```
    pub fn is_pruned(&self) -> bool {
        matches!(self, Error::Pruned(_))
    }

    /// An [`Error::Model`] from the user's own error or message: the cause is kept, so
    /// `source()` walks on into it and [`Cause::downcast_ref`] recovers it.
    ///
    /// ```
    /// use cardespot::Error;
    /// use std::error::Error as _;
    ///
    /// let io = std::io::Error::new(std::io::ErrorKind::NotFound, "map.csv is missing");
    /// let e = Error::model(io);
    /// assert_eq!(e.to_string(), "model error: map.csv is missing");
    /// // The chain leads to the user's own error.
    /// let cause = e.source().unwrap();
    /// assert_eq!(cause.downcast_ref::<std::io::Error>().unwrap().kind(), std::io::ErrorKind::NotFound);
    /// let Error::Model(m) = &e else { unreachable!() };
    /// assert!(m.downcast_ref::<std::io::Error>().is_some());
    /// // A plain message works too.
    /// assert_eq!(Error::model("k is too large").to_string(), "model error: k is too large");
    /// ```
    pub fn model(cause: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> Error {
        Error::Model(Cause::new(cause))
    }

    /// An [`Error::Io`]: `action` (`read`, `write`) on `path` failed with `e`, kept as the
    /// source.
    pub fn io(action: &'static str, path: impl AsRef<std::path::Path>, e: std::io::Error) -> Error {
        Error::Io {
            action,
            path: path.as_ref().display().to_string(),
            kind: e.kind(),
            source: Cause::new(e),
        }
    }

    /// The pruning signal (base runners only).
    pub(crate) fn pruned() -> Error {
        Error::Pruned(Pruning(()))
    }
}

/// The cause of an [`Error::Model`] (the user's own error) or an [`Error::Io`] (the operating
/// system's), shared so that [`enum@Error`] stays `Clone`. It is not itself in the chain:
/// `Error::source()` returns the cause (it derefs to it), whose own `source()` goes on.
#[derive(Clone)]
pub struct Cause(std::sync::Arc<dyn std::error::Error + Send + Sync>);

impl Cause {
    /// Wraps a cause: any error, a `String` or a `&str`.
    pub fn new(cause: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> Cause {
        Cause(std::sync::Arc::from(cause.into()))
    }

    /// The cause as `T`, when it is one.
    pub fn downcast_ref<T: std::error::Error + 'static>(&self) -> Option<&T> {
        self.0.downcast_ref::<T>()
    }
}

impl std::fmt::Debug for Cause {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Debug::fmt(&*self.0, f)
    }
}

impl std::fmt::Display for Cause {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Display::fmt(&*self.0, f)
    }
}

/// The cause itself: what [`enum@Error`]'s `source()` returns (so a walk of the chain meets
/// the user's own error, and `downcast_ref` on it works).
impl std::ops::Deref for Cause {
    type Target = dyn std::error::Error + Send + Sync;
    fn deref(&self) -> &Self::Target {
        &*self.0
    }
}

/// Two model errors are equal when they share a cause or print the same message.
impl PartialEq for Cause {
    fn eq(&self, other: &Self) -> bool {
        std::sync::Arc::ptr_eq(&self.0, &other.0) || self.0.to_string() == other.0.to_string()
    }
}

/// A setting outside its domain: what the configurations' `validate` (the planners', Adam's)
/// and the planners' constructors return. It converts into [`Error::InvalidConfig`] (`?` in a
/// function returning [`Result`]).
///
/// ```
/// use cardespot::ConfigError;
/// use cardespot::planner::DespotConfig;
/// let e: ConfigError = DespotConfig::default().scenarios(0)
///     .validate()
///     .unwrap_err();
/// assert_eq!(e.param, "scenarios");
/// let general: cardespot::Error = e.into();
/// assert!(matches!(general, cardespot::Error::InvalidConfig { param: "scenarios", .. }));
/// ```
#[derive(Debug, Clone, PartialEq, Error)]
#[error("invalid configuration `{param}`: {reason}")]
pub struct ConfigError {
    /// The setting, e.g. `depth`.
    pub param: &'static str,
    /// What is wrong and what is expected.
    pub reason: String,
}

impl From<ConfigError> for Error {
    fn from(e: ConfigError) -> Self {
        Error::InvalidConfig {
            param: e.param,
            reason: e.reason,
        }
    }
}

/// `Result` with [`enum@Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
