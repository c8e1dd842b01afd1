//! `condition`: fix sites to observed values; their `log_prob` enters the weight.

use crate::dist::Distribution;
use crate::effects::{Handler, Msg, ValueSource, With};
use crate::error::Result;
use crate::real::Real;

/// A model whose named sites are conditioned on the given values (Pyro's `condition`).
///
/// A conditioned site takes the value and adds its `log_prob` to the weight. Naming a site the
/// model lacks, or one it never visits during a query, is an error; a value of the wrong type is
/// an error at the site.
///
/// Which sites a query visited is kept by the query (see [`Visits`](crate::effects::Visits)),
/// not in the model value: one value can serve concurrent queries.
pub type Conditioned<M> = With<M, Condition>;

crate::effects::assignment_effect::assignment_effect!(
    Condition,
    Conditioned,
    ConditionHandler,
    "condition",
    "The evidence."
);

impl<R: Real, H: Handler<R>> Handler<R> for ConditionHandler<'_, H> {
    #[inline(always)]
    fn sample<D: Distribution<R>>(&mut self, msg: &mut Msg<'_, D, R>) -> Result<()> {
        if let Some(i) = self.entry(msg.blocked, &msg.addr) {
            msg.set_value(
                self.data.typed(i, "condition", &msg.addr)?,
                ValueSource::Evidence,
            );
            self.mark_used(i, &msg.addr)?;
        }
        self.next.sample(msg)
    }
}
