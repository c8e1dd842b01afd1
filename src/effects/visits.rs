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

    /// Whether entry `i` was visited by this log's own execution.
    #[inline]
    pub(crate) fn visited_in_this_run(&self, i: usize) -> bool {
        self.flags.get(i).is_some_and(|f| f.get() == self.run)
    }

    /// Whether entry `i` was visited by some execution.
    #[inline]
    pub fn visited(&self, i: usize) -> bool {
        self.flags.get(i).is_some_and(|f| f.get() != 0)
    }
}

/// An [`Assignment`]'s entries resolved to the model's sites, so that matching a site visit
/// is a pointer comparison, and, for a site without an index, one table look-up.
#[derive(Debug, Clone, Default)]
pub(crate) struct Resolved {
    sites: Box<[Option<&'static SiteInfo>]>,
    /// The address of the graph's first site: the graph's sites are one static array, so a
    /// visit's site is the array's element `(address − first) / size` when it lies inside.
    first: usize,
    /// Per site of the graph, in its order: the first entry naming it ([`NO_ENTRY`] for none),
    /// or [`SEARCH`] for an indexed site (its entries differ by index: compared one by one)
    /// and for a site some entry gives an index it does not have.
    /// Empty while unbound, and for an assignment too large to index with a `u32` (every visit
    /// is then compared with every entry).
    by_site: Box<[u32]>,
    /// Bit `k` set: no entry names the graph's site `k` (`by_site[k]` is [`NO_ENTRY`]), for
    /// the first 64 sites: the usual visit, of a site the assignment does not name, is
    /// dismissed by one bit test.
    unnamed: u64,
}

/// In [`Resolved::by_site`]: no entry names the site.
const NO_ENTRY: u32 = u32::MAX;
/// In [`Resolved::by_site`]: an indexed site, whose entries are compared one by one.
const SEARCH: u32 = u32::MAX - 1;

impl Resolved {
    /// Resolves every entry's name against `graph` (an unknown name stays unresolved: the
    /// names check refuses it before any query).
    pub(crate) fn new(data: &Assignment, graph: &'static Graph) -> Self {
        let sites: Box<[Option<&'static SiteInfo>]> =
            data.iter().map(|(k, _)| graph.site(&k.name)).collect();
        // An assignment of four billion entries is not a table this can index: it is searched.
        let small = u32::try_from(sites.len()).is_ok_and(|n| n < SEARCH);
        let by_site = if small {
            graph
                .sites
                .iter()
                .map(|site| {
                    let naming = || {
                        sites
                            .iter()
                            .zip(data.iter())
                            .enumerate()
                            .filter(|(_, (s, _))| s.is_some_and(|s| std::ptr::eq(s, site)))
                            .map(|(i, (_, (k, _)))| (i, k))
                    };
                    // An index on an entry for a site without one is refused before a query,
                    // but a run outside one (or a hand-written model) may meet it: searched,
                    // as are indexed sites.
                    if site.indexed || naming().any(|(_, k)| !k.index.is_empty()) {
                        return SEARCH;
                    }
                    naming()
                        .next()
                        .map_or(NO_ENTRY, |(i, _)| crate::cast::id32(i))
                })
                .collect()
        } else {
            Box::default()
        };
        let unnamed = by_site
            .iter()
            .take(64)
            .enumerate()
            .filter(|(_, e)| **e == NO_ENTRY)
            .fold(0u64, |m, (k, _)| m | 1 << k);
        Resolved {
            sites,
            first: graph.sites.as_ptr().addr(),
            by_site,
            unnamed,
        }
    }

    /// The entry of `data` naming the visit `addr`.
    #[inline(always)]
    pub(crate) fn find(&self, data: &Assignment, addr: &Addr) -> Option<usize> {
        // A site outside the graph's array (another model's) is past the table's end: one
        // stored before the array wraps the subtraction to a huge offset, one after it lies
        // past the last site. Inside it, the offset is an element's: no other `SiteInfo` can
        // overlap the array.
        let offset = std::ptr::from_ref(addr.site)
            .addr()
            .wrapping_sub(self.first);
        let k = offset / std::mem::size_of::<SiteInfo>();
        if addr.index.is_empty() {
            // A site without an index, visited without one: its entry, if any.
            if k < 64 && self.unnamed & (1 << k) != 0 {
                return None;
            }
            if let Some(&i) = self.by_site.get(k)
                && i != SEARCH
            {
                return (i != NO_ENTRY).then_some(i as usize);
            }
        }
        self.search(data, addr)
    }

    /// The entry of `data` naming the visit `addr`, compared entry by entry.
    #[inline]
    fn search(&self, data: &Assignment, addr: &Addr) -> Option<usize> {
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
    use crate::effects::{Index, SiteKind};

    const fn site(name: &'static str, arity: u8) -> SiteInfo {
        SiteInfo {
            name,
            kind: SiteKind::Sample,
            indexed: arity > 0,
            arity,
            parents: &[],
            arguments: &[],
        }
    }

    const fn graph(model: &'static str, sites: &'static [SiteInfo]) -> Graph {
        Graph {
            model,
            arguments: &[],
            sites,
            output_parents: &[],
        }
    }

    static SITES: [SiteInfo; 4] = [site("a", 0), site("x", 1), site("b", 0), site("c", 0)];
    static GRAPH: Graph = graph("m", &SITES);
    /// A site of another model, with a name the graph has too.
    static OTHER: [SiteInfo; 1] = [site("a", 0)];

    /// Seventy sites: past the mask's 64, the table alone answers.
    const BIG_NAMES: [&str; 70] = [
        "s0", "s1", "s2", "s3", "s4", "s5", "s6", "s7", "s8", "s9", "s10", "s11", "s12", "s13",
        "s14", "s15", "s16", "s17", "s18", "s19", "s20", "s21", "s22", "s23", "s24", "s25", "s26",
        "s27", "s28", "s29", "s30", "s31", "s32", "s33", "s34", "s35", "s36", "s37", "s38", "s39",
        "s40", "s41", "s42", "s43", "s44", "s45", "s46", "s47", "s48", "s49", "s50", "s51", "s52",
        "s53", "s54", "s55", "s56", "s57", "s58", "s59", "s60", "s61", "s62", "s63", "s64", "s65",
        "s66", "s67", "s68", "s69",
    ];
    static BIG: [SiteInfo; 70] = {
        let mut sites = [const { site("", 0) }; 70];
        let mut i = 0;
        while i < 70 {
            sites[i] = site(BIG_NAMES[i], 0);
            i += 1;
        }
        sites
    };
    static BIG_GRAPH: Graph = graph("big", &BIG);

    #[test]
    fn sites_past_the_mask_are_found_by_the_table() {
        let data = Assignment::new()
            .with("s3", 1.0)
            .and_then(|d| d.with("s66", 2.0))
            .and_then(|d| d.with("s69", 3.0))
            .unwrap();
        let bound = Resolved::new(&data, &BIG_GRAPH);
        for (k, site) in BIG.iter().enumerate() {
            let addr = Addr {
                site,
                index: Index::NONE,
            };
            let want = match k {
                3 => Some(0),
                66 => Some(1),
                69 => Some(2),
                _ => None,
            };
            assert_eq!(bound.find(&data, &addr), want, "{addr}");
            assert_eq!(bound.search(&data, &addr), want, "{addr}");
        }
    }

    /// The table look-up finds what comparing entry by entry finds, for every visit: sites
    /// named or not, indexed ones, an index where the site has none (refused before a query,
    /// not here), a site of another model, and an effect never bound (no table).
    #[test]
    fn looked_up_entries_are_the_searched_ones() {
        let data = Assignment::new()
            .with("x[2]", 1.0)
            .and_then(|d| d.with("b", 2.0))
            .and_then(|d| d.with("x[5]", 3.0))
            .and_then(|d| d.with("c[1]", 4.0))
            .and_then(|d| d.with("a", 5.0))
            .unwrap();
        let bound = Resolved::new(&data, &GRAPH);
        let unbound = Resolved::default();
        let mut visits = Vec::new();
        for s in SITES.iter().chain(&OTHER) {
            for ix in [
                Index::NONE,
                Index::new(&[1]).unwrap(),
                Index::new(&[2]).unwrap(),
                Index::new(&[5]).unwrap(),
            ] {
                visits.push(Addr { site: s, index: ix });
            }
        }
        let mut hits = 0;
        for addr in &visits {
            let want = bound.search(&data, addr);
            assert_eq!(bound.find(&data, addr), want, "{addr}");
            hits += usize::from(want.is_some());
            // Unbound: every entry matches by name.
            assert_eq!(unbound.find(&data, addr), data.find(addr), "{addr} unbound");
        }
        // x[2], x[5], b, c[1] and a: each found once (OTHER's `a` is another site).
        assert_eq!(hits, 5);
        let a = Addr {
            site: &SITES[0],
            index: Index::NONE,
        };
        assert_eq!(bound.find(&data, &a), Some(4));
        let other_a = Addr {
            site: &OTHER[0],
            index: Index::NONE,
        };
        assert_eq!(bound.find(&data, &other_a), None);
    }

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
