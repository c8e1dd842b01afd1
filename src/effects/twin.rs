//! The twin-world run of a counterfactual: Pearl's abduction, action and prediction within one
//! execution of a model. Every counterfactual in the crate runs through [`run_twin`]: the
//! query `infer::CounterfactualQuery`, and the causal bridge's counterfactual step, tabulated and
//! sampled alike.
//!
//! 1. **Abduction**: the *factual* world runs with its own handlers (the evidence conditioned
//!    on), scored but hidden from the handlers outside (`block`); [`Abduct`] records the values
//!    of the exogenous sites it visits. Its weight is the likelihood of the evidence, so those
//!    values follow their posterior.
//! 2. **Action**: the *counterfactual* world runs with its own handlers (the intervention).
//! 3. **Prediction**: in it, [`Predict`] gives every exogenous site the factual world's value,
//!    as an intervention (already weighted in the factual world, it adds nothing); an
//!    `observe!` site's value is the factual world's evidence, so its counterpart is drawn.

use smallvec::SmallVec;

use crate::dist::Distribution;
use crate::effects::handlers::BlockHandler;
use crate::effects::{Addr, Handler, Hide, Msg, SiteInfo, VisitLog};
use crate::error::{Error, Result};
use crate::real::Real;
use crate::value::{SiteValue, Value};

/// One world of a twin-world run: the handlers it puts between the model and `next` (the
/// handlers outside), for one run of the model.
pub(crate) trait World<R: Real> {
    /// What a run of the world returns.
    type Output;

    /// Runs the model once, this world's handlers in front of `next`, `log` holding the
    /// query's visit flags for this world.
    ///
    /// # Errors
    /// The run's.
    fn run<H: Handler<R>>(&mut self, log: VisitLog<'_>, next: H) -> Result<Self::Output>;
}

/// The factual values of the exogenous sites one twin-world run shares between its worlds.
type Shared = SmallVec<[(Addr, Value); 8]>;

/// Runs `factual` then `counterfactual` in one execution, through `handler`: the
/// counterfactual world's exogenous sites (`exogenous`) take the factual world's values. The
/// output is the counterfactual world's; the factual world is scored but hidden from
/// `handler`'s records. The counterfactual world runs under a new execution number of `log`,
/// so that an effect using an entry once in each world is not taken for an address visited
/// twice.
///
/// # Errors
/// Either world's.
#[inline]
pub(crate) fn run_twin<R, H, F, C>(
    exogenous: &[&'static SiteInfo],
    log: VisitLog<'_>,
    handler: &mut H,
    factual: &mut F,
    counterfactual: &mut C,
) -> Result<C::Output>
where
    R: Real,
    H: Handler<R>,
    F: World<R>,
    C: World<R>,
{
    let mut values = Shared::new();
    {
        let hide = Hide::All;
        let block = BlockHandler::new(&hide, &mut *handler);
        let abduct = Abduct {
            exogenous,
            values: &mut values,
            next: block,
        };
        factual.run(log, abduct)?;
    }
    let predict = Predict {
        values: &values,
        next: &mut *handler,
    };
    counterfactual.run(log.next_world(), predict)
}

/// Records the factual world's exogenous values.
struct Abduct<'a, H> {
    exogenous: &'a [&'static SiteInfo],
    values: &'a mut Shared,
    next: H,
}

impl<R: Real, H: Handler<R>> Handler<R> for Abduct<'_, H> {
    #[inline]
    fn sample<D: Distribution<R>>(&mut self, msg: &mut Msg<'_, D, R>) -> Result<()> {
        self.next.sample(msg)?;
        if self
            .exogenous
            .iter()
            .any(|s| std::ptr::eq(*s, msg.addr.site))
        {
            let Some(v) = msg.received().map(SiteValue::to_value) else {
                return Ok(());
            };
            self.values.push((msg.addr, v));
        }
        Ok(())
    }
}

/// Gives the counterfactual world's exogenous sites the factual values.
struct Predict<'a, H> {
    values: &'a [(Addr, Value)],
    next: H,
}

impl<R: Real, H: Handler<R>> Handler<R> for Predict<'_, H> {
    #[inline]
    fn sample<D: Distribution<R>>(&mut self, msg: &mut Msg<'_, D, R>) -> Result<()> {
        if msg.is_observed() && !msg.is_intervened() {
            // Observations are the factual world's evidence, already scored there; their
            // counterparts in the counterfactual world are unobserved.
            msg.clear_value();
        }
        if !msg.is_intervened()
            && let Some((_, v)) = self.values.iter().find(|(a, _)| *a == msg.addr)
        {
            let typed = D::Value::from_value(v).ok_or_else(|| Error::WrongType {
                handler: "counterfactual",
                site: msg.addr.to_string(),
                expected: D::Value::TYPE_NAME,
                got: v.type_name(),
            })?;
            // Already weighted in the factual world: fixed here, adding nothing.
            msg.intervene(typed);
        }
        self.next.sample(msg)
    }
}
