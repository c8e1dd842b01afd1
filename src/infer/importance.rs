//! Likelihood weighting: importance sampling with the prior as proposal.

use std::fmt::Debug;

use rand::SeedableRng;

use crate::effects::DEFAULT_MAX_SITES;
use crate::effects::addr::RepeatCheck;
use crate::effects::base::survived;
use crate::effects::{Model, Sampler};
use crate::error::{Error, Result};
use crate::infer::Table;
use crate::infer::limits::{DEFAULT_QUERY_MEMORY, RECORD_BYTES, check_memory, record_range};
use crate::infer::weighted::{Record, Weighted, ZeroSites, run_recorded};
use crate::rng::{Stream, derive_seed};
use crate::value::{IntoValue, SiteValue};

/// A probability or expectation estimated by sampling, with its standard error.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct Estimate {
    /// The estimate.
    pub mean: f64,
    /// Its standard error.
    pub std_error: f64,
}

impl Estimate {
    /// Whether `truth` is within `k` standard errors (a statistical check).
    pub fn agrees_with(&self, truth: f64, k: f64) -> bool {
        (self.mean - truth).abs() <= k * self.std_error
    }
}

/// Options of [`importance_with`].
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct ImportanceOptions {
    /// The number of particles.
    pub particles: usize,
    /// The seed: the particles are a function of it alone.
    pub seed: u64,
    /// Which sites to record on every particle (site marginals need them).
    pub record: Record,
    /// The most sites one particle's run may visit (default [`DEFAULT_MAX_SITES`]).
    pub max_sites: usize,
    /// The most memory, in bytes, the particles and their records may take (default
    /// [`DEFAULT_QUERY_MEMORY`], 2 GiB): checked before anything is allocated, and as records
    /// accumulate.
    pub memory_limit: usize,
}

setters!(ImportanceOptions {
    particles: usize,
    seed: u64,
    record: Record,
    max_sites: usize,
    memory_limit: usize
});

impl Default for ImportanceOptions {
    /// 1,000 particles, seed 0, every site recorded, the default limits.
    fn default() -> Self {
        ImportanceOptions {
            particles: 1000,
            seed: 0,
            record: Record::All,
            max_sites: DEFAULT_MAX_SITES,
            memory_limit: DEFAULT_QUERY_MEMORY,
        }
    }
}

/// Weighted particles from likelihood weighting.
#[derive(Clone, Debug)]
pub struct Importance<O> {
    inner: Weighted<O>,
    log_weights: Vec<f64>,
    log_evidence: f64,
    n: usize,
}

/// Likelihood weighting with `particles` particles drawn from the prior, seeded by `seed`.
///
/// # Errors
/// [`Error::ZeroEvidence`] when every particle has weight zero (naming the site that ruled
/// most out); [`Error::InvalidQuery`] for zero particles; the handlers' errors.
pub fn importance<M: Model<f64>>(
    model: &M,
    particles: usize,
    seed: u64,
) -> Result<Importance<M::Output>> {
    importance_with(
        model,
        ImportanceOptions {
            particles,
            seed,
            ..ImportanceOptions::default()
        },
    )
}

/// [`importance`] with options.
///
/// # Errors
/// As [`importance`].
pub fn importance_with<M: Model<f64>>(
    model: &M,
    opts: ImportanceOptions,
) -> Result<Importance<M::Output>> {
    if opts.particles == 0 {
        return Err(Error::InvalidQuery(
            "importance sampling needs at least one particle".into(),
        ));
    }
    let n = opts.particles;
    let query = super::Query::begin(model)?;
    let recording = opts.record != Record::Nothing;
    let only = opts.record.resolve(model.graph())?;
    let sites_per_run = only
        .as_ref()
        .map_or(model.graph().sites.len(), Vec::len)
        .max(1);
    // What the particles take at least: output, weight, index and record range each, and
    // one record per recorded site.
    let per_particle = std::mem::size_of::<M::Output>()
        + 2 * std::mem::size_of::<f64>()
        + std::mem::size_of::<usize>()
        + if recording {
            std::mem::size_of::<(u32, u32)>() + sites_per_run * RECORD_BYTES
        } else {
            0
        };
    check_memory(
        "importance sampling",
        n as f64 * per_particle as f64,
        opts.memory_limit,
        "use fewer particles, record fewer sites (Record::Only or Record::Nothing), or raise \
         memory_limit",
    )?;
    let mut sampler = Sampler::<Stream, f64>::new(
        Stream::seed_from_u64(derive_seed(opts.seed, crate::rng::keys::IMPORTANCE, 0)),
        false,
    );
    sampler.visited.max = opts.max_sites;
    let mut outputs = Vec::with_capacity(n);
    let mut log_w = Vec::with_capacity(n);
    let mut records = Vec::new();
    let mut ranges = Vec::new();
    let mut repeats = RepeatCheck::default();
    if recording {
        records.reserve(n * sites_per_run);
        ranges.reserve(n);
    }
    let mut zero_sites = ZeroSites::default();
    for _ in 0..n {
        sampler.reset();
        let start = records.len();
        let result = run_recorded(
            model,
            query.next_run(),
            &mut sampler,
            recording,
            &mut records,
            only.as_deref(),
            &mut repeats,
        );
        // `SiteCount::finish` spelt out: through it, `importance_5000_four_draws` measured
        // 40.5–44.4 µs against 37.8–38.7 (the same steps, arranged by the compiler otherwise).
        let result = survived(result)?;
        sampler.visited.check()?;
        match result {
            Some(out) => {
                outputs.push(out);
                log_w.push(sampler.log_likelihood);
                if recording {
                    check_memory(
                        "importance sampling",
                        (outputs.len() * per_particle + records.len() * RECORD_BYTES) as f64,
                        opts.memory_limit,
                        "record fewer sites (Record::Only or Record::Nothing), use fewer \
                         particles, or raise memory_limit",
                    )?;
                    ranges.push(record_range(start, records.len())?);
                }
            }
            None => {
                records.truncate(start);
                zero_sites.count(sampler.zero_site, None);
            }
        }
    }
    let finite = log_w.iter().any(|w| *w > f64::NEG_INFINITY);
    if !finite {
        return Err(zero_sites.error());
    }
    query.end()?;
    let inner = Weighted::new(model.graph(), outputs, &log_w, records, ranges);
    // Pruned particles have weight zero: they count in n but carry no output.
    let log_evidence = inner.log_total - (n as f64).ln();
    Ok(Importance {
        inner,
        log_weights: log_w,
        log_evidence,
        n,
    })
}

impl<O> Importance<O> {
    /// The number of particles drawn (including those of weight zero).
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether no particle was drawn (never true of a successful query).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The particles of non-zero weight: normalised weight and output.
    pub fn iter(&self) -> impl Iterator<Item = (f64, &O)> {
        self.inner
            .weights
            .iter()
            .copied()
            .zip(self.inner.outputs.iter())
    }

    /// The unnormalised log weights of the particles of non-zero weight.
    pub fn log_weights(&self) -> &[f64] {
        &self.log_weights
    }

    /// The estimated log probability of the evidence, log (1/n Σ wᵢ).
    pub fn log_evidence(&self) -> f64 {
        self.log_evidence
    }

    /// The standard error of [`Importance::log_evidence`] (delta method: the relative standard
    /// error of the mean weight).
    pub fn log_evidence_se(&self) -> f64 {
        let n = self.n as f64;
        let m = self
            .log_weights
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        let w: Vec<f64> = self.log_weights.iter().map(|l| (l - m).exp()).collect();
        let mean = w.iter().sum::<f64>() / n;
        let var = (w.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>()
            + (n - w.len() as f64) * mean * mean)
            / (n - 1.0).max(1.0);
        (var / n).sqrt() / mean
    }

    /// The effective sample size (Σw)² / Σw².
    pub fn ess(&self) -> f64 {
        1.0 / self.inner.sum_sq
    }

    /// The estimated probability that the output satisfies `pred`.
    pub fn probability(&self, pred: impl Fn(&O) -> bool) -> Estimate {
        let (mean, se) = self.inner.probability(pred);
        Estimate {
            mean,
            std_error: se,
        }
    }

    /// The estimated expectation of `f(output)`.
    pub fn expectation(&self, f: impl Fn(&O) -> f64) -> Estimate {
        let (mean, se) = self.inner.expectation(f);
        Estimate {
            mean,
            std_error: se,
        }
    }

    /// The estimated marginal of a site, with standard errors.
    ///
    /// # Errors
    /// [`Error::UnknownSite`], [`Error::SiteNotVisited`], or [`Error::InvalidQuery`] when sites
    /// were not recorded.
    pub fn marginal(&self, addr: &str) -> Result<Table> {
        self.inner.marginal(addr, true)
    }

    /// The estimated marginal of a site as typed values.
    ///
    /// # Errors
    /// As [`Importance::marginal`], and [`Error::WrongType`].
    pub fn marginal_of<T: SiteValue>(&self, addr: &str) -> Result<Vec<(T, f64)>> {
        self.inner.marginal_typed(addr)
    }

    /// The estimated P(site = value | evidence).
    ///
    /// # Errors
    /// As [`Importance::marginal`], and [`Error::WrongType`].
    pub fn site_probability(&self, addr: &str, value: impl IntoValue) -> Result<Estimate> {
        self.inner
            .site_probability(addr, value)
            .map(|(mean, se)| Estimate {
                mean,
                std_error: se,
            })
    }
}

impl<O: Ord + Clone> Importance<O> {
    /// The estimated distribution of the output: (output, probability, standard error).
    pub fn distribution(&self) -> Vec<(O, f64, f64)> {
        self.inner.distribution()
    }
}

impl<O: Ord + Clone + Debug> Importance<O> {
    /// The estimated distribution of the output as a table with standard errors.
    pub fn output_table(&self) -> Table {
        self.inner.output_table(true)
    }
}
