//! Queries over a model: exact enumeration, importance sampling, single traced runs, and the
//! tables they print.
//!
//! Every runner checks the names its handlers use before the query and that each was visited
//! after it; a random runner's result is a function of its seed alone.

mod counterfactual;
mod exact;
mod importance;
mod limits;
mod table;
mod weighted;

pub use counterfactual::{CounterfactualExt, CounterfactualQuery};
pub use exact::{EnumerateOptions, Exact, enumerate, enumerate_with};
pub use importance::{Estimate, Importance, ImportanceOptions, importance, importance_with};
pub use limits::DEFAULT_QUERY_MEMORY;
pub use table::{Row, Table};
pub use weighted::Record;

use rand::SeedableRng;

use crate::effects::handlers::TraceHandler;
use crate::effects::{Model, ModelInfo, Sampler, Trace, VisitLog, Visits};
use crate::error::{Error, Result};
use crate::rng::Stream;

/// Runs `model` once with a seeded generator, recording every site.
///
/// # Errors
/// The handlers' errors; [`Error::ZeroEvidence`] when the run hits evidence of probability zero.
pub fn trace<M: Model<f64>>(model: &M, seed: u64) -> Result<(M::Output, Trace)> {
    let query = Query::begin(model)?;
    let mut trace = Trace::new();
    let mut sampler = Sampler::<Stream, f64>::new(Stream::seed_from_u64(seed), true);
    let out = {
        let mut h = TraceHandler::new(&mut trace, &mut sampler);
        model.run_in(query.next_run(), &mut h)
    };
    let Some(out) = sampler.visited.finish(out)? else {
        return Err(match sampler.zero_site {
            Some(s) => Error::ZeroEvidence {
                site: s.name.to_string(),
            },
            None => Error::ZeroProbability { site: None },
        });
    };
    query.end()?;
    Ok((out, trace))
}

/// The sequence every query follows: [`begin`](Self::begin) checks the names the handlers give
/// against the model's graph and sets up the query's visit flags; the runner then executes the
/// model in them ([`Model::run_in`] with [`next_run`](Self::next_run)); [`end`](Self::end)
/// runs the strict effects' check, on those flags, that every named site was visited. A runner
/// whose executions fail (zero evidence included) returns before `end`: sites after
/// impossible evidence are never reached.
// A guard rather than a closure around the executions: with the sampler's loop inside a
// closure the 5,000-particle queries were markedly slower (docs/performance.md).
pub(crate) struct Query<'m, M: ModelInfo> {
    model: &'m M,
    visits: Visits,
}

impl<'m, M: ModelInfo> Query<'m, M> {
    /// Checks the names and starts the query.
    ///
    /// # Errors
    /// [`Error::UnknownSite`] (and a handler's own setting errors, such as the scale factor).
    #[inline]
    pub(crate) fn begin(model: &'m M) -> Result<Self> {
        model.check_names()?;
        Ok(Self {
            model,
            visits: Visits::new(model.visit_slots()),
        })
    }

    /// The model queried.
    #[inline]
    pub(crate) fn model(&self) -> &'m M {
        self.model
    }

    /// The query's visit flags for its next execution, to run the model in.
    #[inline]
    pub(crate) fn next_run(&self) -> VisitLog<'_> {
        self.visits.next_run()
    }

    /// Ends the query after successful executions.
    ///
    /// # Errors
    /// [`Error::SiteNotVisited`] for a named site no execution visited.
    #[inline]
    pub(crate) fn end(self) -> Result<()> {
        self.check_visited()
    }

    /// The strict effects' check of [`end`](Self::end), on the executions so far, for a
    /// runner that goes on after it (the learner checks after its first pass over every
    /// record).
    ///
    /// # Errors
    /// As [`end`](Self::end).
    #[inline]
    pub(crate) fn check_visited(&self) -> Result<()> {
        self.model.end_query(self.visits.log())
    }
}

/// The runners as methods on every `f64` model.
pub trait Infer: Model<f64> + Sized {
    /// Exact inference by enumeration; see [`enumerate`].
    ///
    /// # Errors
    /// See [`enumerate`].
    fn enumerate(&self) -> Result<Exact<Self::Output>> {
        enumerate(self)
    }

    /// Likelihood weighting with `particles` particles; see [`importance()`].
    ///
    /// # Errors
    /// See [`importance()`].
    fn importance(&self, particles: usize, seed: u64) -> Result<Importance<Self::Output>> {
        importance(self, particles, seed)
    }

    /// One seeded run with its trace; see [`trace`].
    ///
    /// # Errors
    /// See [`trace`].
    fn trace(&self, seed: u64) -> Result<(Self::Output, Trace)> {
        trace(self, seed)
    }
}

impl<M: Model<f64> + Sized> Infer for M {}
