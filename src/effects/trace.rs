//! `trace`: record every site visit (address, value, log-prob, kind).

use crate::dist::Distribution;
use crate::effects::{Addr, Handler, Msg};
use crate::error::{Error, Result};
use crate::real::Real;
use crate::value::{SiteValue, Value};

/// How a recorded site got its value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EntryKind {
    /// Drawn (or enumerated, or replayed): a latent choice.
    Latent,
    /// Conditioned on or observed: evidence.
    Observed,
    /// Forced by an intervention.
    Intervened,
}

/// One recorded site visit.
#[derive(Clone, Debug)]
pub struct TraceEntry {
    /// Where.
    pub addr: Addr,
    /// The value the model received.
    pub value: Value,
    /// The site's contribution to the log weight (scaled; 0 for an intervened site).
    pub log_prob: f64,
    /// How the value came about.
    pub kind: EntryKind,
    /// For an intervened site whose factual value was conditioned on: that factual value.
    pub factual: Option<Value>,
}

/// The record of one execution.
#[derive(Clone, Debug, Default)]
pub struct Trace {
    entries: Vec<TraceEntry>,
    repeats: crate::effects::addr::RepeatCheck,
}

impl Trace {
    /// An empty trace.
    pub fn new() -> Self {
        Self::default()
    }

    /// An empty trace with room for `n` entries (so recording does not allocate).
    pub fn with_capacity(n: usize) -> Self {
        Trace {
            entries: Vec::with_capacity(n),
            repeats: Default::default(),
        }
    }

    /// Forgets the entries, keeping the memory.
    pub fn clear(&mut self) {
        self.entries.clear();
        self.repeats.clear();
    }

    /// The entries in visit order.
    pub fn entries(&self) -> &[TraceEntry] {
        &self.entries
    }

    /// The number of entries.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether the trace is empty.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The entry at the address written as text (`"a"`, `"x[2]"`).
    pub fn get(&self, addr: &str) -> Option<&TraceEntry> {
        let key = crate::effects::AddrKey::parse(addr).ok()?;
        self.entries.iter().find(|e| key.matches(&e.addr))
    }

    /// The typed value at `addr`.
    ///
    /// # Errors
    /// [`Error::InvalidQuery`] when the trace has no such site, [`Error::WrongType`] when `T`
    /// is not the site's type.
    pub fn value<T: SiteValue>(&self, addr: &str) -> Result<T> {
        let e = self
            .get(addr)
            .ok_or_else(|| Error::InvalidQuery(format!("the trace has no site `{addr}`")))?;
        T::from_value(&e.value).ok_or_else(|| Error::WrongType {
            handler: "Trace::value",
            site: addr.to_string(),
            expected: T::TYPE_NAME,
            got: e.value.type_name(),
        })
    }

    /// Σ log-prob over all entries: the log joint density of the execution.
    pub fn log_joint(&self) -> f64 {
        self.entries.iter().map(|e| e.log_prob).sum()
    }

    /// Σ log-prob over observed entries: the log likelihood of the evidence.
    pub fn log_likelihood(&self) -> f64 {
        self.entries
            .iter()
            .filter(|e| e.kind == EntryKind::Observed || e.factual.is_some())
            .map(|e| e.log_prob)
            .sum()
    }

    pub(crate) fn position(&self, addr: &Addr, hint: usize) -> Option<usize> {
        if let Some(e) = self.entries.get(hint)
            && e.addr == *addr
        {
            return Some(hint);
        }
        self.entries.iter().position(|e| e.addr == *addr)
    }

    pub(crate) fn push(&mut self, entry: TraceEntry) -> Result<()> {
        // Only an indexed site, or one in a branch reached twice, can repeat an address.
        let dup = self.repeats.repeats(&self.entries, |e| e.addr, &entry.addr);
        if dup {
            return Err(Error::DuplicateAddress {
                site: entry.addr.to_string(),
            });
        }
        self.entries.push(entry);
        Ok(())
    }
}

/// The handler that records into a [`Trace`]; blocked sites are not recorded.
pub struct TraceHandler<'t, H> {
    trace: &'t mut Trace,
    next: H,
}

impl<'t, H> TraceHandler<'t, H> {
    /// Records into `trace` (appending), passing messages on to `next`.
    pub fn new(trace: &'t mut Trace, next: H) -> Self {
        TraceHandler { trace, next }
    }
}

impl<R: Real, H: Handler<R>> Handler<R> for TraceHandler<'_, H> {
    #[inline(always)]
    fn sample<D: Distribution<R>>(&mut self, msg: &mut Msg<'_, D, R>) -> Result<()> {
        let blocked = msg.blocked;
        self.next.sample(msg)?;
        if blocked {
            return Ok(());
        }
        let (value, kind, factual) = match (msg.intervention(), msg.value()) {
            (Some(iv), v) => (
                iv.to_value(),
                EntryKind::Intervened,
                if msg.is_observed() {
                    v.map(SiteValue::to_value)
                } else {
                    None
                },
            ),
            (None, Some(v)) => (
                v.to_value(),
                if msg.is_observed() {
                    EntryKind::Observed
                } else {
                    EntryKind::Latent
                },
                None,
            ),
            (None, None) => return Ok(()),
        };
        self.trace.push(TraceEntry {
            addr: msg.addr,
            value,
            log_prob: msg.log_prob.to_f64(),
            kind,
            factual,
        })
    }
}
