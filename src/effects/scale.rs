//! `scale`: multiply every site's log-prob by a factor (mini-batch rescaling, tempering).

use crate::dist::Distribution;
use crate::effects::{Graph, Handler, Model, ModelInfo, Msg};
use crate::error::{Error, Result};
use crate::real::Real;

/// A model whose sites' log-probs are multiplied by `factor` (Pyro's `scale`).
#[derive(Clone, Debug)]
pub struct Scaled<M> {
    model: M,
    factor: f64,
}

impl<M> Scaled<M> {
    /// Wraps `model`; the factor is checked (positive and finite) when a query starts.
    pub fn new(model: M, factor: f64) -> Self {
        Scaled { model, factor }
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

impl<M: ModelInfo> ModelInfo for Scaled<M> {
    fn graph(&self) -> &'static Graph {
        self.model.graph()
    }
    fn check_names(&self) -> Result<()> {
        if !(self.factor.is_finite() && self.factor > 0.0) {
            return Err(Error::InvalidQuery(format!(
                "scale factor must be positive and finite, got {}",
                self.factor
            )));
        }
        self.model.check_names()
    }
    fn begin_query(&self) {
        self.model.begin_query();
    }
    fn end_query(&self) -> Result<()> {
        self.model.end_query()
    }
}

impl<R: Real, M: Model<R>> Model<R> for Scaled<M> {
    type Output = M::Output;
    #[inline]
    fn run<H: Handler<R>>(&self, handler: &mut H) -> Result<M::Output> {
        let mut h = ScaleHandler::new(self.factor, handler);
        self.model.run(&mut h)
    }
}
