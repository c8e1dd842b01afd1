//! `seed`: draw the model's random choices from a fixed seed, so every run is the same.

use rand::SeedableRng;

use crate::dist::Distribution;
use crate::effects::{Effect, Handler, ModelInfo, Msg, ValueSource, VisitLog, With};
use crate::error::Result;
use crate::real::Real;
use crate::rng::Stream;

/// The `seed` effect: latent sites drawn from a generator re-seeded with `seed` at every run
/// (Pyro's `seed`), so two runs give the same values.
#[derive(Clone, Copy, Debug)]
pub struct Seed {
    /// The seed.
    pub seed: u64,
}

/// A model whose latent sites are drawn from a generator re-seeded at every run.
pub type Seeded<M> = With<M, Seed>;

impl<M: ModelInfo> Seeded<M> {
    /// Wraps `model`.
    pub fn new(model: M, seed: u64) -> Self {
        With::wrap(model, Seed { seed })
    }
}

/// The handler `Seeded` installs: it draws every latent value not yet set with its generator.
pub struct SeedHandler<H> {
    rng: Stream,
    next: H,
}

impl<H> SeedHandler<H> {
    /// Draws from a generator seeded with `seed`.
    pub fn new(seed: u64, next: H) -> Self {
        SeedHandler {
            rng: Stream::seed_from_u64(seed),
            next,
        }
    }
}

impl<R: Real, H: Handler<R>> Handler<R> for SeedHandler<H> {
    #[inline(always)]
    fn sample<D: Distribution<R>>(&mut self, msg: &mut Msg<'_, D, R>) -> Result<()> {
        if !msg.blocked && msg.value().is_none() && !msg.is_intervened() {
            msg.set_value(msg.dist.sample(&mut self.rng), ValueSource::PriorDraw);
        }
        self.next.sample(msg)
    }
}

impl Effect for Seed {
    type Handler<'a, R: Real, H: Handler<R> + 'a> = SeedHandler<H>;
    #[inline]
    fn handler<'a, R: Real, H: Handler<R> + 'a>(
        &'a self,
        next: H,
        _log: VisitLog<'a>,
    ) -> SeedHandler<H> {
        SeedHandler::new(self.seed, next)
    }
}
