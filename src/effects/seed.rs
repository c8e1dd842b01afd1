//! `seed`: draw the model's random choices from a fixed seed, so every run is the same.

use rand::SeedableRng;

use crate::dist::Distribution;
use crate::effects::{Handler, Model, Msg, ValueSource};
use crate::error::Result;
use crate::real::Real;
use crate::rng::SiteRng;

/// A model whose latent sites are drawn from a generator re-seeded with `seed` at every run
/// (Pyro's `seed`): two runs give the same values.
#[derive(Clone, Debug)]
pub struct Seeded<M> {
    model: M,
    seed: u64,
}

impl<M> Seeded<M> {
    /// Wraps `model`.
    pub fn new(model: M, seed: u64) -> Self {
        Seeded { model, seed }
    }
}

/// The handler `Seeded` installs: it draws every latent value not yet set with its generator.
pub struct SeedHandler<H> {
    rng: SiteRng,
    next: H,
}

impl<H> SeedHandler<H> {
    /// Draws from a generator seeded with `seed`.
    pub fn new(seed: u64, next: H) -> Self {
        SeedHandler {
            rng: SiteRng::seed_from_u64(seed),
            next,
        }
    }
}

impl<R: Real, H: Handler<R>> Handler<R> for SeedHandler<H> {
    #[inline(always)]
    fn sample<D: Distribution<R>>(&mut self, msg: &mut Msg<'_, D, R>) -> Result<()> {
        if !msg.blocked && msg.value.is_none() && msg.intervention.is_none() {
            msg.set_value(msg.dist.sample(&mut self.rng), ValueSource::PriorDraw);
        }
        self.next.sample(msg)
    }
}

crate::effects::model::forward_model_info!(Seeded);

impl<R: Real, M: Model<R>> Model<R> for Seeded<M> {
    type Output = M::Output;
    #[inline]
    fn run<H: Handler<R>>(&self, handler: &mut H) -> Result<M::Output> {
        let mut h = SeedHandler::new(self.seed, handler);
        self.model.run(&mut h)
    }
}
