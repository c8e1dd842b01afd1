//! `block`: hide sites from the handlers further out.

use crate::dist::Distribution;
use crate::effects::{Effect, Graph, Handler, ModelInfo, Msg, VisitLog, With};
use crate::error::Result;
use crate::real::Real;

/// Which sites `block` hides.
#[derive(Clone, Debug)]
pub enum Hide {
    /// Every site.
    All,
    /// Only these site names.
    Only(Vec<String>),
    /// Every site but these.
    AllExcept(Vec<String>),
}

impl Hide {
    #[inline]
    fn hides(&self, name: &str) -> bool {
        match self {
            Hide::All => true,
            Hide::Only(names) => names.iter().any(|n| n == name),
            Hide::AllExcept(names) => !names.iter().any(|n| n == name),
        }
    }
}

/// A model whose chosen sites are invisible to the handlers outside it (Pyro's `block`): they
/// are still drawn and weighted, but an outer `trace` does not record them and an outer
/// `condition` or `intervene` does not touch them.
///
/// The effect is the [`Hide`] rule itself.
pub type Blocked<M> = With<M, Hide>;

impl<M: ModelInfo> Blocked<M> {
    /// Wraps `model`.
    pub fn new(model: M, hide: Hide) -> Self {
        With::wrap(model, hide)
    }
}

/// The handler `Blocked` installs.
pub struct BlockHandler<'a, H> {
    hide: &'a Hide,
    next: H,
}

impl<'a, H> BlockHandler<'a, H> {
    /// Hides the sites `hide` selects from `next`.
    pub fn new(hide: &'a Hide, next: H) -> Self {
        BlockHandler { hide, next }
    }
}

impl<R: Real, H: Handler<R>> Handler<R> for BlockHandler<'_, H> {
    #[inline(always)]
    fn sample<D: Distribution<R>>(&mut self, msg: &mut Msg<'_, D, R>) -> Result<()> {
        if self.hide.hides(msg.addr.name()) {
            msg.blocked = true;
        }
        self.next.sample(msg)
    }
}

impl Effect for Hide {
    type Handler<'a, R: Real, H: Handler<R> + 'a> = BlockHandler<'a, H>;
    #[inline]
    fn handler<'a, R: Real, H: Handler<R> + 'a>(
        &'a self,
        next: H,
        _log: VisitLog<'a>,
    ) -> BlockHandler<'a, H> {
        BlockHandler::new(self, next)
    }
    #[inline]
    fn check(&self, graph: &'static Graph) -> Result<()> {
        if let Hide::Only(names) | Hide::AllExcept(names) = self
            && let Some(n) = names.iter().find(|n| graph.site(n).is_none())
        {
            return Err(graph.unknown_site("block", n));
        }
        Ok(())
    }
}
