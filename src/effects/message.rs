//! The message a site sends through the handler stack.

use crate::dist::Distribution;
use crate::effects::Addr;
use crate::real::Real;

/// One site visit, as it travels from the model through every handler to the base runner.
///
/// Handlers closest to the model see it first (as in Pyro). The value the model receives is
/// `intervention` if set, else `value`.
pub struct Msg<'a, D: Distribution<R>, R: Real> {
    /// The site's address.
    pub addr: Addr,
    /// The site's distribution.
    pub dist: &'a D,
    /// The factual value: drawn, replayed, conditioned on or observed. `None` until a handler or
    /// the base runner provides it.
    pub value: Option<D::Value>,
    /// Whether `value` is evidence (conditioned on or observed): its `log_prob` enters the weight.
    pub observed: bool,
    /// The value a `do` intervention forces on the model; it adds nothing to the weight.
    pub intervention: Option<D::Value>,
    /// The factor on this site's `log_prob` (set by `scale`).
    pub scale: f64,
    /// Set by `block`: handlers further out neither change nor record this site.
    pub blocked: bool,
    /// Set by `seed` and by the sampler: `value` was drawn from the site's own distribution, so
    /// runners treat it as a prior draw (not weighted), unlike a value a handler imposed
    /// (replay), whose probability enters the weight.
    pub prior_draw: bool,
    /// The site's contribution to the log weight, filled in by the base runner.
    pub log_prob: R,
}

impl<'a, D: Distribution<R>, R: Real> Msg<'a, D, R> {
    /// A fresh message for a `sample!` site.
    #[inline]
    pub fn new(addr: Addr, dist: &'a D) -> Self {
        Msg {
            addr,
            dist,
            value: None,
            observed: false,
            intervention: None,
            scale: 1.0,
            blocked: false,
            prior_draw: false,
            log_prob: R::zero(),
        }
    }

    /// Whether this visit is intervened on and has no factual evidence: the base runner then
    /// neither draws nor scores a factual value.
    #[inline]
    pub fn is_cut(&self) -> bool {
        self.intervention.is_some() && !self.observed
    }
}
