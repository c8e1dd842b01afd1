//! The `Model` trait that `#[model]` implements, and the combinators that wrap models in
//! handlers.

use crate::effects::Graph;
use crate::effects::Handler;
use crate::error::Result;
use crate::real::Real;

/// What every model knows about itself independently of the scalar type: its static graph and
/// the strictness checks of the handlers wrapped around it.
pub trait ModelInfo {
    /// The model's static causal graph.
    fn graph(&self) -> &'static Graph;

    /// Checks every address named by wrapped handlers against the static graph (misspelt
    /// names, a missing or extra index). Runners call it before a query.
    ///
    /// # Errors
    /// [`Error::UnknownSite`](crate::Error::UnknownSite) naming the culprit.
    fn check_names(&self) -> Result<()> {
        Ok(())
    }

    /// Resets the per-query bookkeeping of wrapped handlers. Runners call it before a query.
    fn begin_query(&self) {}

    /// Checks that every site named by a wrapped handler was visited during the query.
    ///
    /// # Errors
    /// [`Error::SiteNotVisited`](crate::Error::SiteNotVisited) naming the site.
    fn end_query(&self) -> Result<()> {
        Ok(())
    }
}

/// A probabilistic program: a function of its bound arguments whose random choices go through
/// a handler.
///
/// Write one with `#[model]`; run it with an inference runner (`enumerate`, `importance`,
/// `trace`) or wrap it first with the [`ModelExt`](crate::effects::ModelExt) combinators.
pub trait Model<R: Real = f64>: ModelInfo {
    /// The return value.
    type Output;

    /// Run the program once, sending every site through `handler`.
    ///
    /// # Errors
    /// Any error a handler raises at a site, or an error of the model's own code.
    fn run<H: Handler<R>>(&self, handler: &mut H) -> Result<Self::Output>;
}

impl<M: ModelInfo + ?Sized> ModelInfo for &M {
    fn graph(&self) -> &'static Graph {
        (**self).graph()
    }
    fn check_names(&self) -> Result<()> {
        (**self).check_names()
    }
    fn begin_query(&self) {
        (**self).begin_query();
    }
    fn end_query(&self) -> Result<()> {
        (**self).end_query()
    }
}

impl<R: Real, M: Model<R> + ?Sized> Model<R> for &M {
    type Output = M::Output;
    #[inline]
    fn run<H: Handler<R>>(&self, handler: &mut H) -> Result<Self::Output> {
        (**self).run(handler)
    }
}
