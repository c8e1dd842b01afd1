//! `scale`: multiply every site's log-prob by a factor (mini-batch rescaling, tempering).

use crate::dist::Distribution;
use crate::effects::{Effect, Graph, Handler, ModelInfo, Msg, VisitLog, With};
use crate::error::{Error, Result};
use crate::real::Real;

/// The `scale` effect: every site's log-prob times `factor` (Pyro's `scale`); the factor is
/// checked (positive and finite) when a query starts.
#[derive(Clone, Copy, Debug)]
pub struct Scale {
    /// The factor.
    pub factor: f64,
}

/// A model whose sites' log-probs are multiplied by a factor.
pub type Scaled<M> = With<M, Scale>;

impl<M: ModelInfo> Scaled<M> {
    /// Wraps `model`; the factor is checked (positive and finite) when a query starts.
    pub fn new(model: M, factor: f64) -> Self {
        With::wrap(model, Scale { factor })
    }
}

/// The handler `Scaled` installs.
pub struct ScaleHandler<H> {
    factor: f64,
    next: H,
}

impl<H> ScaleHandler<H> {
    /// Multiplies every site's scale by `factor`.
    pub fn new(factor: f64, next: H) -> Self {
        ScaleHandler { factor, next }
    }
}

impl<R: Real, H: Handler<R>> Handler<R> for ScaleHandler<H> {
    #[inline(always)]
    fn sample<D: Distribution<R>>(&mut self, msg: &mut Msg<'_, D, R>) -> Result<()> {
        if !msg.blocked {
            msg.scale *= self.factor;
        }
        self.next.sample(msg)
    }
}

impl Effect for Scale {
    type Handler<'a, R: Real, H: Handler<R> + 'a> = ScaleHandler<H>;
    #[inline]
    fn handler<'a, R: Real, H: Handler<R> + 'a>(
        &'a self,
        next: H,
        _log: VisitLog<'a>,
    ) -> ScaleHandler<H> {
        ScaleHandler::new(self.factor, next)
    }
    #[inline]
    fn check(&self, _graph: &'static Graph) -> Result<()> {
        if !(self.factor.is_finite() && self.factor > 0.0) {
            return Err(Error::InvalidQuery(format!(
                "scale factor must be positive and finite, got {}",
                self.factor
            )));
        }
        Ok(())
    }
}
