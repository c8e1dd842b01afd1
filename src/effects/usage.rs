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

/// The parts every assignment-driven combinator (`Conditioned`, `Intervened`) shares: its
/// constructor, `lenient`, accessors, and the strict [`ModelInfo`](crate::effects::ModelInfo)
/// checks (names checked before a query, visits checked after it).
macro_rules! assignment_combinator {
    ($ty:ident, $handler:literal, $data_doc:literal) => {
        impl<M> $ty<M> {
            /// Wraps `model`.
            pub fn new(model: M, data: $crate::effects::Assignment) -> Self {
                let usage = $crate::effects::usage::Usage::new(data.len());
                $ty {
                    model,
                    data,
                    usage,
                    strict: true,
                }
            }

            /// Turns off the check that every named site is visited during a query (names must
            /// still be sites of the model): for data that names sites only some executions
            /// reach.
            pub fn lenient(mut self) -> Self {
                self.strict = false;
                self
            }

            #[doc = $data_doc]
            pub fn data(&self) -> &$crate::effects::Assignment {
                &self.data
            }

            /// The wrapped model.
            pub fn inner(&self) -> &M {
                &self.model
            }
        }

        impl<M: $crate::effects::ModelInfo> $crate::effects::ModelInfo for $ty<M> {
            fn graph(&self) -> &'static $crate::effects::Graph {
                self.model.graph()
            }
            fn check_names(&self) -> $crate::error::Result<()> {
                self.data.check_names(self.graph(), $handler)?;
                self.model.check_names()
            }
            fn begin_query(&self) {
                self.usage.reset();
                self.usage.resolve(&self.data, self.graph());
                self.model.begin_query();
            }
            fn end_query(&self) -> $crate::error::Result<()> {
                self.model.end_query()?;
                if !self.strict {
                    return Ok(());
                }
                self.usage.check(&self.data, self.graph(), $handler)
            }
        }
    };
}
pub(crate) use assignment_combinator;
