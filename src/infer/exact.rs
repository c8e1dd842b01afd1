//! Exact inference by enumeration of the choice tree.

use std::fmt::Debug;

use crate::effects::DEFAULT_MAX_SITES;
use crate::effects::addr::RepeatCheck;
use crate::effects::{Enumerator, Model};
#[cfg(doc)]
use crate::error::Error;
use crate::error::Result;
use crate::infer::Table;
use crate::infer::limits::{DEFAULT_QUERY_MEMORY, RECORD_BYTES, check_memory, record_range};
use crate::infer::weighted::{Record, Weighted, ZeroSites, run_recorded};
use crate::value::{IntoValue, SiteValue};

/// Options of [`enumerate_with`].
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct EnumerateOptions {
    /// Which sites to record on every path (site marginals need them).
    pub record: Record,
    /// Stop with [`Error::TooManyExecutions`] past this many executions.
    pub max_executions: usize,
    /// The most sites one execution may visit (default [`DEFAULT_MAX_SITES`]).
    pub max_sites: usize,
    /// The most memory, in bytes, the kept executions and their records may take (default
    /// [`DEFAULT_QUERY_MEMORY`], 2 GiB), checked as they accumulate.
    pub memory_limit: usize,
}

setters!(EnumerateOptions {
    record: Record,
    max_executions: usize,
    max_sites: usize,
    memory_limit: usize
});

impl Default for EnumerateOptions {
    fn default() -> Self {
        EnumerateOptions {
            record: Record::All,
            max_executions: 10_000_000,
            max_sites: DEFAULT_MAX_SITES,
            memory_limit: DEFAULT_QUERY_MEMORY,
        }
    }
}

/// The exact posterior of a model: every path of its choice tree with its probability.
#[derive(Clone, Debug)]
pub struct Exact<O> {
    inner: Weighted<O>,
    log_evidence: f64,
}

/// Enumerates every execution of `model` (all sites must have finite support, unless
/// conditioned or intervened on).
///
/// # Errors
/// [`Error::InfiniteSupport`] naming a site without finite support; [`Error::ZeroEvidence`]
/// when every path has probability zero; the handlers' errors (unknown sites, wrong types).
pub fn enumerate<M: Model<f64>>(model: &M) -> Result<Exact<M::Output>> {
    enumerate_with(model, EnumerateOptions::default())
}

/// [`enumerate`] with options.
///
/// # Errors
/// As [`enumerate`], and [`Error::TooManyExecutions`].
pub fn enumerate_with<M: Model<f64>>(
    model: &M,
    opts: EnumerateOptions,
) -> Result<Exact<M::Output>> {
    let query = super::Query::begin(model)?;
    let mut e = Enumerator::<f64>::new();
    e.visited.max = opts.max_sites;
    let per_execution = std::mem::size_of::<M::Output>()
        + std::mem::size_of::<f64>()
        + std::mem::size_of::<(u32, u32)>();
    let mut outputs = Vec::new();
    let mut log_w = Vec::new();
    let mut records = Vec::new();
    let mut ranges = Vec::new();
    let recording = opts.record != Record::Nothing;
    let mut repeats = RepeatCheck::default();
    let only = opts.record.resolve(model.graph())?;
    let mut zero_sites = ZeroSites::default();
    while e.next_path(opts.max_executions)? {
        let start = records.len();
        let result = run_recorded(
            model,
            query.next_run(),
            &mut e,
            recording,
            &mut records,
            only.as_deref(),
            &mut repeats,
        );
        match e.visited.finish(result)? {
            Some(out) => {
                if e.log_joint > f64::NEG_INFINITY {
                    check_memory(
                        "exact enumeration",
                        ((outputs.len() + 1) * per_execution + records.len() * RECORD_BYTES) as f64,
                        opts.memory_limit,
                        "record fewer sites (Record::Only or Record::Nothing), condition or \
                         intervene on some, use importance sampling, or raise memory_limit",
                    )?;
                    outputs.push(out);
                    log_w.push(e.log_joint);
                    if recording {
                        ranges.push(record_range(start, records.len())?);
                    } else {
                        records.truncate(start);
                    }
                } else {
                    records.truncate(start);
                }
            }
            None => {
                records.truncate(start);
                zero_sites.count(e.zero_site, e.zero_point);
            }
        }
    }
    if outputs.is_empty() {
        // Zero evidence first: when nothing survives, sites after the evidence are never
        // visited.
        return Err(zero_sites.error());
    }
    query.end()?;
    let inner = Weighted::new(model.graph(), outputs, &log_w, records, ranges);
    Ok(Exact {
        log_evidence: inner.log_total,
        inner,
    })
}

impl<O> Exact<O> {
    /// The probability of the evidence (1 without evidence). With densities among the
    /// evidence it is a density, which may exceed any `f64`: past e^709.78 it is +∞ while
    /// [`log_evidence`](Self::log_evidence) stays finite; use that one to compare models.
    pub fn evidence(&self) -> f64 {
        self.log_evidence.exp()
    }

    /// Its logarithm.
    pub fn log_evidence(&self) -> f64 {
        self.log_evidence
    }

    /// The number of paths with non-zero probability.
    pub fn len(&self) -> usize {
        self.inner.outputs.len()
    }

    /// Whether there are no paths (never true of a successful query).
    pub fn is_empty(&self) -> bool {
        self.inner.outputs.is_empty()
    }

    /// Each path's posterior probability and output.
    pub fn iter(&self) -> impl Iterator<Item = (f64, &O)> {
        self.inner
            .weights
            .iter()
            .copied()
            .zip(self.inner.outputs.iter())
    }

    /// The posterior probability that the output satisfies `pred`.
    pub fn probability(&self, pred: impl Fn(&O) -> bool) -> f64 {
        self.inner.probability(pred).0
    }

    /// The posterior expectation of `f(output)`.
    pub fn expectation(&self, f: impl Fn(&O) -> f64) -> f64 {
        self.inner.expectation(f).0
    }

    /// The posterior marginal of a site (`"delta"`, `"x[2]"`) as a table.
    ///
    /// # Errors
    /// [`Error::UnknownSite`] for a name the model lacks, [`Error::SiteNotVisited`] for a site no
    /// path visits.
    pub fn marginal(&self, addr: &str) -> Result<Table> {
        self.inner.marginal(addr, false)
    }

    /// The posterior marginal of a site as typed values.
    ///
    /// # Errors
    /// As [`Exact::marginal`], and [`Error::WrongType`] when `T` is not the site's type.
    pub fn marginal_of<T: SiteValue>(&self, addr: &str) -> Result<Vec<(T, f64)>> {
        self.inner.marginal_typed(addr)
    }

    /// P(site = value | evidence).
    ///
    /// # Errors
    /// As [`Exact::marginal`], and [`Error::WrongType`] for a value of another type.
    pub fn site_probability(&self, addr: &str, value: impl IntoValue) -> Result<f64> {
        self.inner.site_probability(addr, value).map(|p| p.0)
    }
}

impl<O: Ord + Clone> Exact<O> {
    /// The exact distribution of the output, sorted.
    pub fn distribution(&self) -> Vec<(O, f64)> {
        self.inner
            .distribution()
            .into_iter()
            .map(|(o, p, _)| (o, p))
            .collect()
    }
}

impl<O: Ord + Clone + Debug> Exact<O> {
    /// The distribution of the output as a table (labels are the outputs' `Debug` form).
    pub fn output_table(&self) -> Table {
        self.inner.output_table(false)
    }
}
