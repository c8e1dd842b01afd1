//! The `Model` trait that `#[model]` implements, and the combinators that wrap models in
//! handlers.

use crate::effects::Graph;
use crate::effects::Handler;
use crate::effects::VisitLog;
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

    /// How many visit flags the effects wrapped around the model keep in a query (see
    /// [`Visits`](crate::effects::Visits)); an effect's flags follow those of the effects
    /// inside it. A combinator that forwards this must also forward
    /// [`end_query`](Self::end_query) and [`Model::run_in`]: the three go together.
    fn visit_slots(&self) -> u32 {
        0
    }

    /// Checks that every site named by a wrapped strict effect was visited during the query,
    /// whose runs kept `log` (the query's whole [`Visits`](crate::effects::Visits)).
    ///
    /// # Errors
    /// [`Error::SiteNotVisited`](crate::Error::SiteNotVisited) naming the site.
    fn end_query(&self, log: VisitLog<'_>) -> Result<()> {
        let _ = log;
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

    /// Run the program once within a query whose visit flags are `log` (see
    /// [`Visits`](crate::effects::Visits)): what runners call. A combinator that wraps a model
    /// passes `log` on to it; the default ignores it, as a model without effects may.
    ///
    /// # Errors
    /// As [`run`](Self::run).
    #[inline(always)]
    fn run_in<H: Handler<R>>(&self, log: VisitLog<'_>, handler: &mut H) -> Result<Self::Output> {
        let _ = log;
        self.run(handler)
    }
}

impl<M: ModelInfo + ?Sized> ModelInfo for &M {
    fn graph(&self) -> &'static Graph {
        (**self).graph()
    }
    fn check_names(&self) -> Result<()> {
        (**self).check_names()
    }
    #[inline]
    fn visit_slots(&self) -> u32 {
        (**self).visit_slots()
    }
    fn end_query(&self, log: VisitLog<'_>) -> Result<()> {
        (**self).end_query(log)
    }
}

impl<R: Real, M: Model<R> + ?Sized> Model<R> for &M {
    type Output = M::Output;
    #[inline]
    fn run<H: Handler<R>>(&self, handler: &mut H) -> Result<Self::Output> {
        (**self).run(handler)
    }
    #[inline]
    fn run_in<H: Handler<R>>(&self, log: VisitLog<'_>, handler: &mut H) -> Result<Self::Output> {
        (**self).run_in(log, handler)
    }
}
