//! Which named sites a query visited, kept by the query rather than in the model value.
//!
//! A strict effect (`condition`, `intervene`, a counterfactual's evidence and intervention, the
//! learner's parameters) names sites that every query must visit. The query owns a [`Visits`]
//! log with one flag per entry of every such effect around the model (lenient ones too: they
//! use theirs to catch an address visited twice), and runs the model with
//! [`Model::run_in`](crate::effects::Model::run_in); each effect's handler gets its own part
//! of the log (a [`VisitLog`]) and marks the entry a site visit used; after the query each
//! effect reads its part. Effects own consecutive parts, numbered from the innermost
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

/// A query's visit flags: one per entry of every assignment-driven effect around the model
/// (inline up to 32, so most queries allocate nothing for them). Each flag holds the number of
/// the last execution that used its entry (0: none yet), so a second use within one execution
/// (an address visited twice) is caught too.
#[derive(Debug, Default)]
pub struct Visits {
    flags: SmallVec<[Cell<u64>; 32]>,
    /// The number of the execution under way (0 before the first).
    run: Cell<u64>,
}

impl Visits {
    /// `n` flags, none set.
    pub fn new(n: u32) -> Self {
        Visits {
            flags: (0..n).map(|_| Cell::new(0)).collect(),
            run: Cell::new(0),
        }
    }

    /// The whole log for the next execution, to run a model in.
    #[inline]
    pub fn next_run(&self) -> VisitLog<'_> {
        VisitLog {
            flags: &self.flags,
            run: self.run.get(),
            counter: Some(&self.run),
        }
        .next_world()
    }

    /// The whole log, to read after the executions.
    #[inline]
    pub fn log(&self) -> VisitLog<'_> {
        VisitLog {
            flags: &self.flags,
            run: self.run.get(),
            counter: None,
        }
    }
}

/// A part of a query's [`Visits`] during one execution: the flags of one effect's entries (or
/// of every effect around a model). Copy it freely; marking an entry is one compare and one
/// store.
#[derive(Debug, Clone, Copy, Default)]
pub struct VisitLog<'a> {
    flags: &'a [Cell<u64>],
    run: u64,
    /// The query's execution counter (`None` outside a query, or once the executions are over).
    counter: Option<&'a Cell<u64>>,
}

impl<'a> VisitLog<'a> {
    /// A log that keeps nothing: what [`Model::run`](crate::effects::Model::run) outside a
    /// query passes.
    #[inline]
    pub fn none() -> Self {
        VisitLog {
            flags: &[],
            run: 0,
            counter: None,
        }
    }

    /// The `len` flags from flag `first` on: the log of the effect whose entries start there
    /// (shorter, or empty, where the log ends).
    #[inline]
    pub fn part(self, first: u32, len: u32) -> Self {
        let n = self.flags.len();
        let start = (first as usize).min(n);
        let end = start.saturating_add(len as usize).min(n);
        VisitLog {
            flags: &self.flags[start..end],
            ..self
        }
    }

    /// The same flags under a new execution number: a combinator that runs the model it wraps
    /// twice in one execution (a counterfactual's factual and counterfactual worlds) takes one
    /// for the second run, so that an entry used once in each world is not a repeat.
    #[inline]
    #[must_use]
    pub fn next_world(self) -> Self {
        match self.counter {
            Some(c) => {
                let run = c.get() + 1;
                c.set(run);
                VisitLog { run, ..self }
            }
            None => self,
        }
    }

    /// Records a visit of entry `i`; `false` when this execution had visited it already (an
    /// address visited twice). Past the log's end (a run outside a query) it keeps nothing and
    /// says `true`.
    #[inline(always)]
    #[must_use = "`false` means the execution visited the entry's address twice"]
    pub fn mark(&self, i: usize) -> bool {
        match self.flags.get(i) {
            Some(f) => f.replace(self.run) != self.run,
            None => true,
        }
    }

    /// Whether entry `i` was visited by some execution.
    #[inline]
    pub fn visited(&self, i: usize) -> bool {
        self.flags.get(i).is_some_and(|f| f.get() != 0)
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
        for (i, (k, _)) in data.iter().enumerate() {
            // An entry not resolved (an effect never bound to a model) matches by name.
            let hit = match self.sites.get(i).copied().flatten() {
                None => k.matches(addr),
                Some(site) => std::ptr::eq(site, addr.site) && k.index == addr.index,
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

/// [`Error::DuplicateAddress`]: an execution visited the address of an entry twice.
#[cold]
#[inline(never)]
pub(crate) fn visited_twice(addr: Addr) -> Error {
    Error::DuplicateAddress {
        site: addr.to_string(),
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
        let run = v.next_run();
        let (inner, outer) = (run.part(0, 40), run.part(40, 30));
        assert!(inner.mark(3) && outer.mark(2));
        assert!(outer.mark(30) && inner.mark(40)); // past a part's end: nothing
        assert!(inner.visited(3) && outer.visited(2) && run.visited(42));
        assert!(!inner.visited(2) && !outer.visited(3) && !run.visited(70));
        assert!(!run.visited(40) && !run.visited(40 + 30));
        assert_eq!(v.log().part(100, 5).flags.len(), 0);
        assert_eq!(v.log().part(68, 5).flags.len(), 2);
        // A second use in one execution is reported; in a second world of it, or in the next
        // execution, it is not.
        assert!(!inner.mark(3));
        let world = run.next_world();
        assert!(world.mark(3) && !world.mark(3));
        assert!(VisitLog::none().mark(0) && VisitLog::none().mark(0));
        assert!(!VisitLog::none().visited(0));
        let next = v.next_run();
        assert!(next.mark(3) && !next.mark(3) && next.visited(42));
        assert!(v.log().next_world().mark(50) && !v.log().mark(50));
    }
}
