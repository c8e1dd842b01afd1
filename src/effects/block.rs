//! `block`: hide sites from the handlers further out.

use crate::dist::Distribution;
use crate::effects::{Graph, Handler, Model, ModelInfo, Msg};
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
#[derive(Clone, Debug)]
pub struct Blocked<M> {
    model: M,
    hide: Hide,
}

impl<M> Blocked<M> {
    /// Wraps `model`.
    pub fn new(model: M, hide: Hide) -> Self {
        Blocked { model, hide }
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

impl<M: ModelInfo> ModelInfo for Blocked<M> {
    fn graph(&self) -> &'static Graph {
        self.model.graph()
    }
    fn check_names(&self) -> Result<()> {
        if let Hide::Only(names) | Hide::AllExcept(names) = &self.hide {
            let g = self.graph();
            if let Some(n) = names.iter().find(|n| g.site(n).is_none()) {
                return Err(g.unknown_site("block", n));
            }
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

impl<R: Real, M: Model<R>> Model<R> for Blocked<M> {
    type Output = M::Output;
    #[inline]
    fn run<H: Handler<R>>(&self, handler: &mut H) -> Result<M::Output> {
        let mut h = BlockHandler::new(&self.hide, handler);
        self.model.run(&mut h)
    }
}
