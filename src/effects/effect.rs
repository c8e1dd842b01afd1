//! What an effect is: a handler installed around every run of a model, plus the checks it adds
//! to a query. [`With`] is the one model combinator every effect shares, so adding an effect
//! costs its handler and an [`Effect`] impl of a few lines.
//!
//! ```
//! use cardespot::dist::Distribution;
//! use cardespot::effects::{Effect, Handler, Msg, VisitLog};
//! use cardespot::prelude::*;
//!
//! /// Tempering of the evidence: every observed site's log-prob times `beta` (the latent
//! /// sites untouched), as in annealed importance sampling.
//! struct Temper(f64);
//!
//! struct TemperHandler<H> {
//!     beta: f64,
//!     next: H,
//! }
//!
//! impl<R: Real, H: Handler<R>> Handler<R> for TemperHandler<H> {
//!     fn sample<D: Distribution<R>>(&mut self, msg: &mut Msg<'_, D, R>) -> Result<()> {
//!         if msg.is_observed() {
//!             msg.scale *= self.beta;
//!         }
//!         self.next.sample(msg)
//!     }
//! }
//!
//! impl Effect for Temper {
//!     type Handler<'a, R: Real, H: Handler<R> + 'a> = TemperHandler<H>;
//!     fn handler<'a, R: Real, H: Handler<R> + 'a>(
//!         &'a self,
//!         next: H,
//!         _log: VisitLog<'a>,
//!     ) -> TemperHandler<H> {
//!         TemperHandler { beta: self.0, next }
//!     }
//! }
//!
//! #[model]
//! fn coin() -> bool {
//!     let u = sample!(Bernoulli::new(0.3)?);
//!     observe!("y" => Bernoulli::new(if u { 0.9 } else { 0.2 })?, true);
//!     u
//! }
//!
//! // Z_β = Σ_u P(u) P(y | u)^β.
//! let tempered = coin().with(Temper(0.5)).enumerate()?;
//! let z = 0.3 * 0.9f64.sqrt() + 0.7 * 0.2f64.sqrt();
//! assert!((tempered.evidence() - z).abs() < 1e-12);
//! # Ok::<(), cardespot::Error>(())
//! ```

use crate::effects::{Graph, Handler, Model, ModelInfo, VisitLog};
use crate::error::Result;
use crate::real::Real;

/// An effect: the handler it puts in front of a run's handlers, and the checks it adds to a
/// query (names against the model's graph before it, visits after it).
///
/// Install one with [`ModelExt::with`](crate::effects::ModelExt::with); the built-in effects
/// (`condition`, `intervene`, `replay`, `block`, `scale`, `seed`) are effects too.
pub trait Effect {
    /// The handler for one run, in front of `next` (the handlers further out).
    type Handler<'a, R: Real, H: Handler<R> + 'a>: Handler<R>
    where
        Self: 'a;

    /// The handler for one run. `log` holds the query's flags for the effect's
    /// [`visit_entries`](Self::visit_entries): an effect that checks visits calls `log.mark(i)`
    /// when a site visit uses its entry `i` (outside a query the log keeps nothing).
    fn handler<'a, R: Real, H: Handler<R> + 'a>(
        &'a self,
        next: H,
        log: VisitLog<'a>,
    ) -> Self::Handler<'a, R, H>;

    /// Called once when the effect is installed on a model: where an effect resolves the
    /// names it uses against the model's graph.
    fn bind(&mut self, graph: &'static Graph) {
        let _ = graph;
    }

    /// Checks the effect's settings and the names it uses against the model's graph; runners
    /// call it before a query.
    ///
    /// # Errors
    /// The effect's own (an unknown site, a bad setting).
    fn check(&self, graph: &'static Graph) -> Result<()> {
        let _ = graph;
        Ok(())
    }

    /// How many visit flags the effect keeps in a query (the entries whose visits it checks).
    fn visit_entries(&self) -> u32 {
        0
    }

    /// Checks the query's flags of the effect's entries after it (that every named site was
    /// visited).
    ///
    /// # Errors
    /// The effect's own ([`Error::SiteNotVisited`](crate::Error::SiteNotVisited)).
    fn end(&self, graph: &'static Graph, log: VisitLog<'_>) -> Result<()> {
        let _ = (graph, log);
        Ok(())
    }
}

/// A model run under an effect: every run installs the effect's handler in front of the
/// runner's handlers; every query adds the effect's checks (its own first before the query,
/// the model's first after it). The effect's visit flags follow those of the effects inside.
#[derive(Clone, Debug)]
pub struct With<M, E> {
    pub(crate) model: M,
    pub(crate) effect: E,
}

impl<M: ModelInfo, E: Effect> With<M, E> {
    /// `model` under `effect` (which [binds](Effect::bind) to the model's graph).
    pub fn wrap(model: M, mut effect: E) -> Self {
        effect.bind(model.graph());
        With { model, effect }
    }

    /// The effect's part of a query's `log`: its entries' flags, after those of the effects
    /// inside.
    #[inline]
    fn own_log<'a>(&self, log: VisitLog<'a>) -> VisitLog<'a> {
        log.part(self.model.visit_slots(), self.effect.visit_entries())
    }
}

impl<M, E> With<M, E> {
    /// The wrapped model.
    pub fn inner(&self) -> &M {
        &self.model
    }

    /// The effect.
    pub fn effect(&self) -> &E {
        &self.effect
    }
}

impl<M: ModelInfo, E: Effect> ModelInfo for With<M, E> {
    fn graph(&self) -> &'static Graph {
        self.model.graph()
    }
    fn check_names(&self) -> Result<()> {
        self.effect.check(self.graph())?;
        self.model.check_names()
    }
    #[inline]
    fn visit_slots(&self) -> u32 {
        self.model.visit_slots() + self.effect.visit_entries()
    }
    fn end_query(&self, log: VisitLog<'_>) -> Result<()> {
        self.model.end_query(log)?;
        self.effect.end(self.graph(), self.own_log(log))
    }
}

impl<R: Real, M: Model<R>, E: Effect> Model<R> for With<M, E> {
    type Output = M::Output;
    #[inline]
    fn run<H: Handler<R>>(&self, handler: &mut H) -> Result<M::Output> {
        self.run_in(VisitLog::none(), handler)
    }
    #[inline]
    fn run_in<H: Handler<R>>(&self, log: VisitLog<'_>, handler: &mut H) -> Result<M::Output> {
        let own = self.own_log(log);
        let mut h = self.effect.handler::<R, &mut H>(handler, own);
        self.model.run_in(log, &mut h)
    }
}
