//! The message a site sends through the handler stack.

use crate::dist::Distribution;
use crate::effects::Addr;
use crate::real::Real;

/// Where a site's factual value came from: it decides how the base runner weighs the value.
///
/// | source | set by | weight |
/// |---|---|---|
/// | `Unset` | nobody yet (the enumerator's support point keeps it) | the base runner draws (sampler) or enumerates a value |
/// | `PriorDraw` | `seed`, the sampler | none of its own: a draw from the proposal (only `scale` adds `(s − 1)·log p`) |
/// | `Imposed` | `replay` | `scale · log p(value)`, but the value is not evidence |
/// | `Evidence` | `condition`, `observe!` | `scale · log p(value)`; traced as `Observed` |
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum ValueSource {
    /// No value yet (also a value the enumerator chose from the support).
    #[default]
    Unset,
    /// Drawn from the site's own distribution.
    PriorDraw,
    /// Imposed by a handler that is not evidence (replay).
    Imposed,
    /// Evidence: conditioned on or observed.
    Evidence,
}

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
    /// Where `value` came from, which decides how the base runner weighs it.
    pub source: ValueSource,
    /// The value a `do` intervention forces on the model; it adds nothing to the weight.
    pub intervention: Option<D::Value>,
    /// The factor on this site's `log_prob` (set by `scale`).
    pub scale: f64,
    /// Set by `block`: handlers further out neither change nor record this site.
    pub blocked: bool,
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
            source: ValueSource::Unset,
            intervention: None,
            scale: 1.0,
            blocked: false,
            log_prob: R::zero(),
        }
    }

    /// Whether `value` is evidence (conditioned on or observed): its probability enters the
    /// weight.
    #[inline]
    pub fn is_observed(&self) -> bool {
        self.source == ValueSource::Evidence
    }

    /// Whether `value` was drawn from the site's own distribution (seed, the sampler).
    #[inline]
    pub fn is_prior_draw(&self) -> bool {
        self.source == ValueSource::PriorDraw
    }

    /// Sets the factual value and where it came from.
    #[inline]
    pub fn set_value(&mut self, value: D::Value, source: ValueSource) {
        self.value = Some(value);
        self.source = source;
    }

    /// The value the model receives: the intervention if set, else the factual value.
    #[inline]
    pub fn received(&self) -> Option<&D::Value> {
        self.intervention.as_ref().or(self.value.as_ref())
    }

    /// Whether this visit is intervened on and has no factual evidence: the base runner then
    /// neither draws nor scores a factual value.
    #[inline]
    pub fn is_cut(&self) -> bool {
        self.intervention.is_some() && !self.is_observed()
    }
}
