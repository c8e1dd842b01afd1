//! Counterfactual queries: Pearl's abduction, action and prediction, by a twin-world model
//! ([`CounterfactualQuery`]).

use crate::effects::handlers::{ConditionHandler, InterveneHandler};
use crate::effects::twin::{World, run_twin};
use crate::effects::visits::{Resolved, check_visited};
use crate::effects::{Assignment, Graph, Handler, Model, ModelInfo, SiteInfo, VisitLog};
use crate::error::Result;
use crate::real::Real;

/// A counterfactual query as a model.
///
/// "What would Y have been had we done X = x, given that we saw E = e?" is answered by running
/// the model twice per execution, the two worlds sharing their exogenous values:
///
/// 1. **Abduction**: the *factual* world runs with the evidence conditioned on; its weight is the
///    likelihood of the evidence, so the exogenous values it draws (or enumerates) follow their
///    posterior P(U | e).
/// 2. **Action**: the *counterfactual* world runs with the intervention.
/// 3. **Prediction**: in it, every exogenous site takes the factual world's value; the mechanisms
///    are re-run on them.
///
/// The result is a model like any other, whose output is the counterfactual world's output and
/// whose recorded sites are the counterfactual world's: run it with `enumerate` (exact, for
/// finite models) or `importance`.
///
/// # Which sites are exogenous
///
/// By default, the sites of the static causal graph that have no parent among the other sites
/// (those whose distribution mentions no other site, directly or through `let` bindings or
/// enclosing branch conditions) — in GridWorldConfounded, `u` and `drift`. Declare another set
/// with [`CounterfactualQuery::with_exogenous`]. A non-exogenous site whose distribution is not a
/// point mass carries noise of its own that the two worlds do not share: the counterfactual
/// world draws it afresh. Make every source of noise an exogenous site (as an SCM does) for
/// fully determined counterfactuals. An `observe!` site is evidence of the factual world; its
/// counterpart in the counterfactual world is unobserved (drawn like any other site).
///
/// ```
/// use cardespot::prelude::*;
/// use cardespot::infer::CounterfactualExt;
///
/// /// X := U₁, Y := X xor U₂.
/// #[model]
/// fn xor() -> bool {
///     let u1 = sample!(Bernoulli::new(0.6)?);
///     let u2 = sample!(Bernoulli::new(0.3)?);
///     let x = sample!(Delta::new(u1));
///     let y = sample!(Delta::new(x ^ u2));
///     y
/// }
///
/// // Given Y = 1, had X been 0: Y would equal U₂, whose posterior given Y = 1 is
/// // P(U₂=1 | Y=1) = 0.4·0.3 / (0.6·0.7 + 0.4·0.3).
/// let q = xor().counterfactual(values! { y => true }, values! { x => false }).enumerate()?;
/// assert!((q.probability(|y| *y) - 0.12 / 0.54).abs() < 1e-12);
/// # Ok::<(), cardespot::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct CounterfactualQuery<M> {
    model: M,
    evidence: Assignment,
    intervention: Assignment,
    exogenous: Vec<&'static SiteInfo>,
    evidence_sites: Resolved,
    intervention_sites: Resolved,
}

impl<M: ModelInfo> CounterfactualQuery<M> {
    /// P(output of `model` under `intervention` | `evidence`), with the default exogenous sites.
    pub fn new(model: M, evidence: Assignment, intervention: Assignment) -> Self {
        let exogenous = model
            .graph()
            .sites
            .iter()
            .filter(|s| s.parents.is_empty())
            .collect();
        let evidence_sites = Resolved::new(&evidence, model.graph());
        let intervention_sites = Resolved::new(&intervention, model.graph());
        CounterfactualQuery {
            model,
            evidence,
            intervention,
            exogenous,
            evidence_sites,
            intervention_sites,
        }
    }

    /// Declares the exogenous sites by name.
    ///
    /// # Errors
    /// [`Error::UnknownSite`](crate::Error::UnknownSite) for a name the model lacks.
    pub fn with_exogenous(mut self, names: &[&str]) -> Result<Self> {
        let g = self.model.graph();
        self.exogenous = names
            .iter()
            .map(|n| g.site(n).ok_or_else(|| g.unknown_site("counterfactual", n)))
            .collect::<Result<_>>()?;
        Ok(self)
    }

    /// The exogenous sites' names.
    pub fn exogenous(&self) -> Vec<&'static str> {
        self.exogenous.iter().map(|s| s.name).collect()
    }

    /// The visit flags of the evidence and of the intervention in a query's `log`: after
    /// those of the model's own effects.
    #[inline]
    fn logs<'a>(&self, log: VisitLog<'a>) -> (VisitLog<'a>, VisitLog<'a>) {
        let first = self.model.visit_slots();
        let (ne, ni) = (
            crate::cast::id32(self.evidence.len()),
            crate::cast::id32(self.intervention.len()),
        );
        (log.part(first, ne), log.part(first + ne, ni))
    }
}

impl<M: ModelInfo> ModelInfo for CounterfactualQuery<M> {
    fn graph(&self) -> &'static Graph {
        self.model.graph()
    }
    fn check_names(&self) -> Result<()> {
        self.evidence
            .check_names(self.graph(), "counterfactual evidence")?;
        self.intervention
            .check_names(self.graph(), "counterfactual intervention")?;
        self.model.check_names()
    }
    /// The model's, then one per evidence entry, then one per intervention entry.
    #[inline]
    fn visit_slots(&self) -> u32 {
        self.model.visit_slots() + crate::cast::id32(self.evidence.len() + self.intervention.len())
    }
    fn end_query(&self, log: VisitLog<'_>) -> Result<()> {
        self.model.end_query(log)?;
        let (evidence, intervention) = self.logs(log);
        let graph = self.graph();
        check_visited(&self.evidence, evidence, graph, "counterfactual evidence")?;
        check_visited(
            &self.intervention,
            intervention,
            graph,
            "counterfactual intervention",
        )
    }
}

impl<R: Real, M: Model<R>> Model<R> for CounterfactualQuery<M> {
    type Output = M::Output;

    fn run<H: Handler<R>>(&self, handler: &mut H) -> Result<M::Output> {
        self.run_in(VisitLog::none(), handler)
    }

    fn run_in<H: Handler<R>>(&self, log: VisitLog<'_>, handler: &mut H) -> Result<M::Output> {
        run_twin(
            &self.exogenous,
            log,
            handler,
            &mut Factual(self),
            &mut Acted(self),
        )
    }
}

/// The factual world of a counterfactual query: the model with its evidence conditioned on.
struct Factual<'c, M>(&'c CounterfactualQuery<M>);

impl<R: Real, M: Model<R>> World<R> for Factual<'_, M> {
    type Output = M::Output;

    #[inline]
    fn run<H: Handler<R>>(&mut self, log: VisitLog<'_>, next: H) -> Result<M::Output> {
        let q = self.0;
        let (evidence, _) = q.logs(log);
        let mut cond = ConditionHandler::new(&q.evidence, &q.evidence_sites, evidence, next);
        q.model.run_in(log, &mut cond)
    }
}

/// The counterfactual world of a counterfactual query: the model with its intervention.
struct Acted<'c, M>(&'c CounterfactualQuery<M>);

impl<R: Real, M: Model<R>> World<R> for Acted<'_, M> {
    type Output = M::Output;

    #[inline]
    fn run<H: Handler<R>>(&mut self, log: VisitLog<'_>, next: H) -> Result<M::Output> {
        let q = self.0;
        let (_, intervention) = q.logs(log);
        let mut act =
            InterveneHandler::new(&q.intervention, &q.intervention_sites, intervention, next);
        q.model.run_in(log, &mut act)
    }
}

/// The counterfactual query as a method on every model.
pub trait CounterfactualExt: ModelInfo + Sized {
    /// "The output had `intervention` been done, given `evidence`": a model to run with
    /// `enumerate` or `importance` (see [`CounterfactualQuery`]).
    fn counterfactual(
        self,
        evidence: Assignment,
        intervention: Assignment,
    ) -> CounterfactualQuery<Self> {
        CounterfactualQuery::new(self, evidence, intervention)
    }
}

impl<M: ModelInfo + Sized> CounterfactualExt for M {}
