//! `intervene` (do): force sites to values, cut from their parents, adding nothing to the weight.

use crate::dist::Distribution;
use crate::effects::{Handler, Msg, With};
use crate::error::Result;
use crate::real::Real;

/// A model whose named sites are intervened on (Pyro's `do`).
///
/// The model receives the given value; the site is cut from its parents and adds nothing to the
/// weight. Its *factual* value stays what the rest of the stack makes it: if a `condition`
/// (inside or outside) also names the site, that factual evidence still enters the weight,
/// exactly as `pyro.condition` composed with `pyro.do` does, which is how single-world
/// counterfactual queries are written. Naming a site the model lacks, or never visits, is an
/// error.
pub type Intervened<M> = With<M, Intervene>;

crate::effects::assignment_effect::assignment_effect!(
    Intervene,
    Intervened,
    InterveneHandler,
    "intervene",
    "The interventions."
);

impl<R: Real, H: Handler<R>> Handler<R> for InterveneHandler<'_, H> {
    #[inline(always)]
    fn sample<D: Distribution<R>>(&mut self, msg: &mut Msg<'_, D, R>) -> Result<()> {
        if let Some(i) = self.entry(msg.blocked, &msg.addr) {
            // Checked even when an inner intervention wins: a wrongly typed value is an error
            // wherever it sits in the stack.
            let v = self.data.typed(i, "intervene", &msg.addr)?;
            msg.intervene(v);
            self.mark_used(i, &msg.addr)?;
        }
        self.next.sample(msg)
    }
}
