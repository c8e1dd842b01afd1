//! Which named sites a query visited, kept by the query rather than in the model value.
//!
//! A strict effect (`condition`, `intervene`, a counterfactual's evidence, the learner's
//! parameters) names sites that every query must visit. The query owns a [`Visits`] log with
//! one flag per entry of every strict effect around the model, and runs the model with
//! [`Model::run_in`](crate::effects::Model::run_in); each effect's handler gets its own part
//! of the log (a [`VisitLog`]) and sets the flag of an entry a site visit used; after the query
//! each effect reads its part. Effects own consecutive parts, numbered from the innermost
//! effect out ([`ModelInfo::visit_slots`](crate::effects::ModelInfo::visit_slots) counts those
//! inside), so the model value holds no per-query state: one value can serve queries on many
//! threads at once.
//!
//! ```
//! use cardespot::prelude::*;
//!
//! #[model]
//! fn coin() -> bool {
//!     sample!("x" => Bernoulli::new(0.5)?)
//! }
//!
//! // A conditioned model is shared by reference across threads, each query with its own log.
//! let m = coin().condition(values! { x => true });
//! let z = std::thread::scope(|s| {
//!     let a = s.spawn(|| m.enumerate().map(|q| q.evidence()));
//!     let b = s.spawn(|| m.enumerate().map(|q| q.evidence()));
//!     (a.join().unwrap(), b.join().unwrap())
//! });
//! assert_eq!(z, (Ok(0.5), Ok(0.5)));
//! ```

use std::cell::Cell;

use smallvec::SmallVec;

use crate::effects::{Addr, Assignment, Graph, SiteInfo};
use crate::error::{Error, Result};

/// A query's visit flags: one per entry of every strict effect around the model (inline up to
/// 32, so most queries allocate nothing for them).
#[derive(Debug, Default)]
pub struct Visits {
    flags: SmallVec<[Cell<bool>; 32]>,
}

impl Visits {
    /// `n` flags, none set.
    pub fn new(n: u32) -> Self {
        Visits {
            flags: (0..n).map(|_| Cell::new(false)).collect(),
        }
    }

    /// The whole log, to run a model in.
    #[inline]
    pub fn log(&self) -> VisitLog<'_> {
        VisitLog { flags: &self.flags }
    }
}

/// A part of a query's [`Visits`]: the flags of one effect's entries (or of every effect
/// around a model). Copy it freely; setting a flag is one store.
#[derive(Debug, Clone, Copy, Default)]
pub struct VisitLog<'a> {
    flags: &'a [Cell<bool>],
}

impl<'a> VisitLog<'a> {
    /// A log that keeps nothing: what [`Model::run`](crate::effects::Model::run) outside a
    /// query passes.
    #[inline]
    pub fn none() -> Self {
        VisitLog { flags: &[] }
    }

    /// The part from flag `first` on: the log of the effect whose entries start there.
    #[inline]
    pub fn from(self, first: u32) -> Self {
        VisitLog {
            flags: self.flags.get(first as usize..).unwrap_or(&[]),
        }
    }

    /// Records a visit of entry `i` (nothing past the log's end: a run outside a query).
    #[inline(always)]
    pub fn mark(&self, i: usize) {
        if let Some(f) = self.flags.get(i) {
            f.set(true);
        }
    }

    /// Whether entry `i` was visited.
    #[inline]
    pub fn visited(&self, i: usize) -> bool {
        self.flags.get(i).is_some_and(Cell::get)
    }
}

/// An [`Assignment`]'s entries resolved to the model's sites, so that matching a site visit
/// is a pointer comparison.
#[derive(Debug, Clone, Default)]
pub(crate) struct Resolved {
    sites: Box<[Option<&'static SiteInfo>]>,
}

impl Resolved {
    /// Resolves every entry's name against `graph` (an unknown name stays unresolved: the
    /// names check refuses it before any query).
    pub(crate) fn new(data: &Assignment, graph: &'static Graph) -> Self {
        Resolved {
            sites: data.iter().map(|(k, _)| graph.site(&k.name)).collect(),
        }
    }

    /// The entry of `data` naming the visit `addr`.
    #[inline]
    pub(crate) fn find(&self, data: &Assignment, addr: &Addr) -> Option<usize> {
        for (i, ((k, _), site)) in data.iter().zip(self.sites.iter()).enumerate() {
            let hit = match site {
                None => k.matches(addr),
                Some(site) => std::ptr::eq(*site, addr.site) && k.index == addr.index,
            };
            if hit {
                return Some(i);
            }
        }
        None
    }
}

/// [`Error::SiteNotVisited`] for the first entry of `data` that `log` did not see visited.
pub(crate) fn check_visited(
    data: &Assignment,
    log: VisitLog<'_>,
    graph: &Graph,
    handler: &'static str,
) -> Result<()> {
    match data.iter().enumerate().find(|(i, _)| !log.visited(*i)) {
        None => Ok(()),
        Some((_, (k, _))) => Err(not_visited(handler, k.to_string(), graph)),
    }
}

/// [`Error::SiteNotVisited`] for `site`, listing the model's sites.
pub(crate) fn not_visited(handler: &'static str, site: String, graph: &Graph) -> Error {
    Error::SiteNotVisited {
        handler,
        site,
        model: graph.model,
        visited: graph.site_names().collect::<Vec<_>>().join(", "),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_part_sees_its_own_flags() {
        let v = Visits::new(70);
        let (inner, outer) = (v.log(), v.log().from(40));
        inner.mark(3);
        outer.mark(2);
        outer.mark(1_000); // past the end: nothing
        assert!(inner.visited(3) && inner.visited(42) && outer.visited(2));
        assert!(!inner.visited(2) && !outer.visited(3) && !inner.visited(70));
        assert_eq!(v.log().from(100).flags.len(), 0);
        VisitLog::none().mark(0);
        assert!(!VisitLog::none().visited(0));
    }
}
