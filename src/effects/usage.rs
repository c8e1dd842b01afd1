//! Bookkeeping for strict handlers: which of their entries a query visited.
//!
//! The flags live in `Cell`s, so a handler value holding them is `Send` but not `Sync`: two
//! threads cannot run queries through one shared handler value (whose flags one query's start
//! would reset under the other's feet); each thread clones its own.
//!
//! ```compile_fail
//! // A shared `Conditioned` cannot cross threads by reference.
//! fn needs_sync<T: Sync>(_: &T) {}
//! let m = cardespot::effects::Conditioned::new((), cardespot::effects::Assignment::new());
//! needs_sync(&m);
//! ```

use std::cell::Cell;

use crate::effects::{Addr, Assignment, Graph, SiteInfo};
use crate::error::{Error, Result};

/// One flag per entry of an [`Assignment`]: set when a site visit used it.
#[derive(Debug)]
pub(crate) struct Usage {
    flags: Box<[Cell<bool>]>,
    /// Each entry's static site, resolved by name when a query starts, so that matching a site
    /// visit is a pointer comparison.
    sites: Box<[Cell<Option<&'static SiteInfo>>]>,
}

impl Usage {
    pub(crate) fn new(n: usize) -> Self {
        Usage {
            flags: (0..n).map(|_| Cell::new(false)).collect(),
            sites: (0..n).map(|_| Cell::new(None)).collect(),
        }
    }

    /// Resolves every entry's name against the graph.
    pub(crate) fn resolve(&self, data: &Assignment, graph: &'static Graph) {
        for (slot, (k, _)) in self.sites.iter().zip(data.iter()) {
            slot.set(graph.site(&k.name));
        }
    }

    /// The entry of `data` naming the visit `addr`.
    #[inline]
    pub(crate) fn find(&self, data: &Assignment, addr: &Addr) -> Option<usize> {
        for (i, ((k, _), slot)) in data.iter().zip(self.sites.iter()).enumerate() {
            let hit = match slot.get() {
                None => k.matches(addr),
                Some(site) => std::ptr::eq(site, addr.site) && k.index == addr.index,
            };
            if hit {
                return Some(i);
            }
        }
        None
    }

    #[inline]
    pub(crate) fn mark(&self, i: usize) {
        self.flags[i].set(true);
    }

    pub(crate) fn reset(&self) {
        for f in &self.flags {
            f.set(false);
        }
    }

    /// Errors on the first entry no visit used.
    pub(crate) fn check(
        &self,
        data: &Assignment,
        graph: &Graph,
        handler: &'static str,
    ) -> Result<()> {
        for (f, (k, _)) in self.flags.iter().zip(data.iter()) {
            if !f.get() {
                return Err(Error::SiteNotVisited {
                    handler,
                    site: k.to_string(),
                    model: graph.model,
                    visited: graph.site_names().collect::<Vec<_>>().join(", "),
                });
            }
        }
        Ok(())
    }
}

impl Clone for Usage {
    fn clone(&self) -> Self {
        Usage::new(self.flags.len())
    }
}

/// The parts every assignment-driven effect (`Condition`, `Intervene`) shares: its struct (the
/// data, their visit flags, strictness), the model type alias and its constructor, `lenient`,
/// `data`, and its [`Effect`](crate::effects::Effect) impl: the handler `$handler_ty` and the
/// strict checks (names checked before a query, visits checked after it).
macro_rules! assignment_effect {
    ($effect:ident, $model:ident, $handler_ty:ident, $handler:literal, $data_doc:literal) => {
        #[doc = concat!("The `", $handler, "` effect: its data and their visit bookkeeping.")]
        #[derive(Clone, Debug)]
        pub struct $effect {
            data: $crate::effects::Assignment,
            usage: $crate::effects::usage::Usage,
            strict: bool,
        }

        impl $effect {
            /// The effect of `data`.
            pub fn new(data: $crate::effects::Assignment) -> Self {
                let usage = $crate::effects::usage::Usage::new(data.len());
                $effect {
                    data,
                    usage,
                    strict: true,
                }
            }

            /// Turns off the check that every named site is visited during a query (names must
            /// still be sites of the model): for data that names sites only some executions
            /// reach.
            #[must_use]
            pub fn lenient(mut self) -> Self {
                self.strict = false;
                self
            }

            #[doc = $data_doc]
            pub fn data(&self) -> &$crate::effects::Assignment {
                &self.data
            }
        }

        impl $crate::effects::Effect for $effect {
            type Handler<'a, R: $crate::real::Real, H: $crate::effects::Handler<R> + 'a> =
                $handler_ty<'a, H>;
            #[inline]
            fn handler<'a, R: $crate::real::Real, H: $crate::effects::Handler<R> + 'a>(
                &'a self,
                next: H,
            ) -> $handler_ty<'a, H> {
                $handler_ty::new(&self.data, &self.usage, next)
            }
            #[inline]
            fn check(&self, graph: &'static $crate::effects::Graph) -> $crate::error::Result<()> {
                self.data.check_names(graph, $handler)
            }
            #[inline]
            fn begin(&self, graph: &'static $crate::effects::Graph) {
                self.usage.reset();
                self.usage.resolve(&self.data, graph);
            }
            #[inline]
            fn end(&self, graph: &'static $crate::effects::Graph) -> $crate::error::Result<()> {
                if !self.strict {
                    return Ok(());
                }
                self.usage.check(&self.data, graph, $handler)
            }
        }

        impl<M> $model<M> {
            /// Wraps `model`.
            pub fn new(model: M, data: $crate::effects::Assignment) -> Self {
                $crate::effects::With {
                    model,
                    effect: $effect::new(data),
                }
            }

            /// The effect's [`lenient`]($effect::lenient): every named site must still be a
            /// site of the model, but need not be visited.
            #[must_use]
            pub fn lenient(mut self) -> Self {
                self.effect = self.effect.lenient();
                self
            }

            #[doc = $data_doc]
            pub fn data(&self) -> &$crate::effects::Assignment {
                self.effect.data()
            }
        }
    };
}
pub(crate) use assignment_effect;
