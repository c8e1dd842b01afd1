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
/// the intervention if one is set, else the factual value. Both are set only through the
/// message's methods, so every handler sets a site the same way: [`set_value`](Self::set_value)
/// gives the factual value (a draw, replayed, conditioned on or observed) and where it came
/// from, [`intervene`](Self::intervene) forces the value the model receives (`do`), and the
/// innermost intervention wins.
pub struct Msg<'a, D: Distribution<R>, R: Real> {
    /// The site's address.
    pub addr: Addr,
    /// The site's distribution.
    pub dist: &'a D,
    /// The factual value: drawn, replayed, conditioned on or observed. `None` until a handler or
    /// the base runner provides it.
    value: Option<D::Value>,
    /// Where `value` came from, which decides how the base runner weighs it.
    source: ValueSource,
    /// The value a `do` intervention forces on the model; it adds nothing to the weight.
    intervention: Option<D::Value>,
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

    /// The factual value, if a handler or the base runner has set one.
    #[inline]
    pub fn value(&self) -> Option<&D::Value> {
        self.value.as_ref()
    }

    /// Where the factual value came from.
    #[inline]
    pub fn source(&self) -> ValueSource {
        self.source
    }

    /// The value an intervention forces on the model, if any.
    #[inline]
    pub fn intervention(&self) -> Option<&D::Value> {
        self.intervention.as_ref()
    }

    /// Whether an intervention is set.
    #[inline]
    pub fn is_intervened(&self) -> bool {
        self.intervention.is_some()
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

    /// Forgets the factual value (the site is then drawn or enumerated as if none was given).
    #[inline]
    pub fn clear_value(&mut self) {
        self.value = None;
        self.source = ValueSource::Unset;
    }

    /// Forces `value` on the model (`do`): the site is cut from its parents and adds nothing to
    /// the weight. An intervention already set by a handler closer to the model wins: `false`
    /// then, and nothing changes.
    #[inline]
    pub fn intervene(&mut self, value: D::Value) -> bool {
        if self.intervention.is_some() {
            return false;
        }
        self.intervention = Some(value);
        true
    }

    /// The value the model receives: the intervention if set, else the factual value.
    #[inline]
    pub fn received(&self) -> Option<&D::Value> {
        self.intervention.as_ref().or(self.value.as_ref())
    }

    /// Takes the value the model receives out of the message (the end of a site's visit).
    #[inline]
    pub fn take_received(&mut self) -> Option<D::Value> {
        self.intervention.take().or_else(|| self.value.take())
    }

    /// Whether this visit is intervened on and has no factual evidence: the base runner then
    /// neither draws nor scores a factual value.
    #[inline]
    pub fn is_cut(&self) -> bool {
        self.intervention.is_some() && !self.is_observed()
    }
}
