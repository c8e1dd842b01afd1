//! Queries over a model: exact enumeration, importance sampling, single traced runs, and the
//! tables they print.
//!
//! Every runner checks the names its handlers use before the query and that each was visited
//! after it; a random runner's result is a function of its seed alone.

pub mod counterfactual;
mod exact;
mod importance;
mod limits;
mod table;
mod weighted;

pub use counterfactual::{Counterfactual, CounterfactualExt};
pub use exact::{EnumerateOptions, Exact, enumerate, enumerate_with};
pub use importance::{Estimate, ImportanceOptions, Particles, importance, importance_with};
pub use limits::DEFAULT_QUERY_MEMORY;
pub use table::{Row, Table};
pub use weighted::Record;

use rand::SeedableRng;

use crate::effects::{Model, ModelInfo, Sampler, Trace, TraceHandler};
use crate::error::{Error, Result};
use crate::rng::SiteRng;

/// Runs `model` once with a seeded generator, recording every site.
///
/// # Errors
/// The handlers' errors; [`Error::ZeroEvidence`] when the run hits evidence of probability zero.
pub fn trace<M: Model<f64>>(model: &M, seed: u64) -> Result<(M::Output, Trace)> {
    query(model, || {
        let mut trace = Trace::new();
        let mut sampler = Sampler::<SiteRng, f64>::new(SiteRng::seed_from_u64(seed), true);
        let out = {
            let mut h = TraceHandler::new(&mut trace, &mut sampler);
            model.run(&mut h)
        };
        match out {
            Ok(o) => Ok((o, trace)),
            Err(Error::Pruned) => Err(Error::ZeroEvidence {
                site: sampler.zero_site.map_or("(none)", |s| s.name).to_string(),
            }),
            Err(e) => Err(e),
        }
    })
}

/// The sequence every query follows: the names the handlers give checked against the model's
/// graph, their per-query bookkeeping reset, the executions (`executions`), then the strict
/// handlers' check that every named site was visited. An error of the executions (zero
/// evidence included) ends the query before that check: sites after impossible evidence are
/// never reached.
///
/// # Errors
/// [`Error::UnknownSite`], the executions' errors, [`Error::SiteNotVisited`].
pub(crate) fn query<M: ModelInfo, T>(
    model: &M,
    executions: impl FnOnce() -> Result<T>,
) -> Result<T> {
    model.check_names()?;
    model.begin_query();
    let out = executions()?;
    model.end_query()?;
    Ok(out)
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
    fn importance(&self, particles: usize, seed: u64) -> Result<Particles<Self::Output>> {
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
