//! Identifiability, said out loud: restarts of the episode learner from scattered starting
//! points, and, for each quantity a planner needs, whether the fits the log cannot tell apart
//! agree on it.
//!
//! At the best fit, the curvature of the learner's objective gives each quantity a standard
//! error (the delta method through the observed information): a quantity that moves along a
//! direction in which the log-likelihood is flat has an infinite one, and is not identified
//! even when every restart lands on the same point.
//!
//! Two fits whose log-likelihoods differ by less than `tie` nats (by default χ²₁(0.95) / 2 =
//! 1.92, the likelihood-ratio test's threshold for one parameter at 95%) explain the log
//! equally well. A quantity whose values at such fits span more than `spread`, or whose 95%
//! interval by the curvature reaches farther than `spread` from its value, is not identified
//! by the log: the learner reports it rather than returning one of its values
//! silently. A confounder whose states can be relabelled makes every quantity written in its
//! labels unidentified (its two labellings explain the log equally), while a quantity that
//! sums the confounder out (an interventional prediction of what the robot will see) may
//! still be identified.

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::learn::episodes::bounds::{LearnerStep, LoggedProblem};
use crate::learn::episodes::curvature::standard_errors;
use crate::learn::episodes::fit::{EpisodeFit, fit_from};
use crate::learn::episodes::log::EpisodeLog;
use crate::learn::map::MapConfig;
use crate::learn::params::Params;
use crate::rng::{derive_seed, keys};

/// A restart's fit and its quantities.
type FitAndQuantities = (EpisodeFit, Vec<(String, f64)>);

/// How [`identify()`] restarts and judges.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct IdentifyConfig {
    /// The number of fits (8 by default): the first from the parameters' initial values, the
    /// others from points drawn uniformly over a bounded support (an interval, a simplex) or
    /// moved by standard normal draws in an unbounded one.
    pub restarts: usize,
    /// Fits within this many nats of the best log-likelihood are tied (1.92 by default).
    pub tie: f64,
    /// The precision a quantity must be known to (0.05 by default): it is identified when the
    /// tied fits' values of it span at most this and its 95% interval by the curvature,
    /// ±1.96 SE, reaches at most this far from the best fit's value.
    pub spread: f64,
}

setters!(IdentifyConfig {
    restarts: usize,
    tie: f64,
    spread: f64
});

impl Default for IdentifyConfig {
    fn default() -> Self {
        IdentifyConfig {
            restarts: 8,
            tie: 1.92,
            spread: 0.05,
        }
    }
}

/// One quantity across the tied fits.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct Quantity {
    /// Its name, as the quantities function gave it.
    pub name: String,
    /// Its value at the best fit.
    pub best: f64,
    /// The smallest and largest value among the tied fits.
    pub low: f64,
    /// See `low`.
    pub high: f64,
    /// Its standard error at the best fit by the curvature of the learner's objective (the
    /// delta method): infinite when it moves along a direction the log leaves flat.
    pub se: f64,
    /// Whether the tied fits' values span at most `spread`, and 1.96 `se` is at most `spread`.
    pub identified: bool,
}

/// What [`identify()`] found.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct Identification {
    /// Every fit that converged, in restart order.
    pub fits: Vec<EpisodeFit>,
    /// The restarts that diverged (their number and error), left out of everything else.
    pub failed: Vec<(usize, Error)>,
    /// The fit with the highest log-likelihood.
    pub best: usize,
    /// The fits tied with it.
    pub tied: Vec<usize>,
    /// Each quantity across the tied fits.
    pub quantities: Vec<Quantity>,
    /// The directions of the parameters' unconstrained space along which the log-likelihood
    /// is flat at the best fit (its observed information is below 10⁻⁶ per episode).
    pub flat_directions: usize,
}

impl Identification {
    /// The quantities the log does not determine.
    pub fn unidentified(&self) -> impl Iterator<Item = &Quantity> {
        self.quantities.iter().filter(|q| !q.identified)
    }

    /// The best fit's parameters.
    pub fn best_params(&self) -> &Params {
        &self.fits[self.best].params
    }
}

/// Fits the log `cfg.restarts` times ([`fit_episodes`](super::fit_episodes) from scattered
/// starting points, in parallel; each fit is a function of `cfg.seed` and its restart number
/// alone, so the result is the same on any number of threads) and evaluates `quantities` (a
/// named list of numbers computed from a fit's parameters: an interventional table, a
/// predicted reading, a parameter) at every fit tied with the best.
///
/// # Errors
/// As [`fit_episodes`](super::fit_episodes), but a restart that diverges is set aside
/// ([`Identification::failed`]) unless every restart does; `quantities`' errors; [`Error::InvalidConfig`]
/// for no restarts, a negative or non-finite `tie` or `spread`, or quantities whose names
/// differ between fits; [`Error::InvalidQuery`] for a quantity that is not finite.
pub fn identify<P, F, Q>(
    problem: &P,
    step: F,
    log: &EpisodeLog<P::Action, P::Obs>,
    cfg: &MapConfig,
    id: &IdentifyConfig,
    quantities: Q,
) -> Result<Identification>
where
    P: LoggedProblem,
    F: LearnerStep<P> + Sync,
    Q: Fn(&Params) -> Result<Vec<(String, f64)>> + Sync,
{
    if id.restarts == 0 {
        return Err(Error::InvalidConfig {
            param: "restarts",
            reason: "identification needs at least one fit (two, to compare)".into(),
        });
    }
    for (param, x) in [("tie", id.tie), ("spread", id.spread)] {
        if !(x.is_finite() && x >= 0.0) {
            return Err(Error::InvalidConfig {
                param,
                reason: format!("must be finite and ≥ 0, got {x}"),
            });
        }
    }
    let results: Vec<Result<std::result::Result<FitAndQuantities, Error>>> = (0..id.restarts)
        .into_par_iter()
        .map(|r| {
            let jitter = (r > 0).then(|| derive_seed(cfg.seed, keys::LEARN_RESTART, r as u64));
            match fit_from(problem, &step, log, cfg, jitter, &crate::progress::Quiet) {
                Ok(fit) => {
                    let q = quantities(&fit.params)?;
                    Ok(Ok((fit, q)))
                }
                // A restart from a bad starting point may diverge: it is set aside, and only
                // a log every restart fails on is an error.
                Err(e @ Error::Diverged { .. }) => Ok(Err(e)),
                Err(e) => Err(e),
            }
        })
        .collect();
    let mut fits = Vec::with_capacity(results.len());
    let mut values = Vec::with_capacity(results.len());
    let mut failed = Vec::new();
    for (r, result) in results.into_iter().enumerate() {
        match result? {
            Ok((f, q)) => {
                fits.push(f);
                values.push(q);
            }
            Err(e) => failed.push((r, e)),
        }
    }
    if fits.is_empty() {
        return Err(failed.swap_remove(0).1);
    }
    let best = (0..fits.len())
        .max_by(|a, b| fits[*a].log_likelihood.total_cmp(&fits[*b].log_likelihood))
        .expect("at least one fit");
    let top = fits[best].log_likelihood;
    let tied: Vec<usize> = (0..fits.len())
        .filter(|i| top - fits[*i].log_likelihood <= id.tie)
        .collect();
    let (se, flat_directions) =
        standard_errors(problem, &step, log, cfg.max_paths, &fits[best], &quantities)?;
    let names: Vec<&String> = values[best].iter().map(|(n, _)| n).collect();
    let mut out = Vec::with_capacity(names.len());
    for (k, name) in names.iter().enumerate() {
        let mut low = f64::INFINITY;
        let mut high = f64::NEG_INFINITY;
        for i in &tied {
            let Some((n, x)) = values[*i].get(k) else {
                return Err(Error::InvalidConfig {
                    param: "quantities",
                    reason: format!("fit {i} gave fewer quantities than fit {best}"),
                });
            };
            if n != *name {
                return Err(Error::InvalidConfig {
                    param: "quantities",
                    reason: format!("quantity {k} is `{n}` at fit {i} but `{name}` at fit {best}"),
                });
            }
            if !x.is_finite() {
                return Err(Error::InvalidQuery(format!(
                    "quantity `{name}` is {x} at fit {i}: quantities must be finite"
                )));
            }
            low = low.min(*x);
            high = high.max(*x);
        }
        out.push(Quantity {
            name: (*name).clone(),
            best: values[best][k].1,
            low,
            high,
            se: se.get(k).copied().unwrap_or(f64::INFINITY),
            identified: high - low <= id.spread && se.get(k).is_some_and(|s| 1.96 * s <= id.spread),
        });
    }
    Ok(Identification {
        fits,
        failed,
        best,
        tied,
        quantities: out,
        flat_directions,
    })
}
