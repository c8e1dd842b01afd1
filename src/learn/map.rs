//! The MAP learner: point estimates of a model's declared parameters (Pyro's `AutoDelta`),
//! fitted by Adam on log p(θ) + Σᵢ log p(xᵢ | θ), with the discrete sites a record leaves
//! unobserved summed out by enumeration (Pyro's `TraceEnum_ELBO`).
//!
//! # Which sites are parameters
//!
//! The model declares its parameters: `param!(prior = DIST)` (MAP) or `param!(init)` (maximum
//! likelihood). The learner gives each one value for all records, adds its prior's log density
//! once per step, and optimises it in an unconstrained space ([`transform`](super::transform)).
//! Every other site is per-record: observed when the record has it; a discrete one the record
//! leaves unobserved is summed out. A continuous `sample!` site that no record observes cannot be
//! summed out, and fitting it as a parameter would silently share one value across records (a
//! confounder that varies per record would bias every causal estimate), so it is an
//! [`Error::UndeclaredParameter`]. A parameter's prior must not depend on a record's values.

use rand::RngExt;

use crate::dist::Support;
use crate::effects::Model;
use crate::effects::visits::Resolved;
use crate::error::{Error, Result};
use crate::infer::Query;
use crate::learn::adam::{Adam, AdamConfig};
use crate::learn::data::Grouped;
use crate::learn::objective::{Entry, State, record_log_lik};
use crate::learn::params::{FittedParam, Params};
use crate::learn::tape::{self, Var};
use crate::learn::transform::constrain;
use crate::rng::stream;

/// The most steps one fit accepts (10⁸).
pub const MAX_STEPS: usize = 100_000_000;

/// The largest mini-batch (10⁷ records drawn per step).
pub const MAX_BATCH: usize = 10_000_000;

/// The learner's settings.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct MapConfig {
    /// Adam's settings (learning rate 0.01 by default).
    pub adam: AdamConfig,
    /// The number of steps (5,001 by default, as in the paper).
    pub steps: usize,
    /// Records per mini-batch (drawn with replacement, weights scaled by N / batch); `None`
    /// for full-batch steps.
    pub batch: Option<usize>,
    /// Stop once the loss changes by less than this fraction between steps.
    pub rel_tol: Option<f64>,
    /// The seed of the mini-batch draws.
    pub seed: u64,
    /// Show a progress bar (on a terminal only).
    pub progress: bool,
    /// The most paths a record's enumeration may visit.
    pub max_paths: usize,
}

setters!(MapConfig { adam: AdamConfig, steps: usize, batch: Option<usize>, rel_tol: Option<f64>, seed: u64, progress: bool, max_paths: usize });

impl Default for MapConfig {
    fn default() -> Self {
        MapConfig {
            adam: AdamConfig::default(),
            steps: 5_001,
            batch: None,
            rel_tol: None,
            seed: 0,
            progress: false,
            max_paths: 100_000,
        }
    }
}

/// The result of a fit.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct Fit {
    /// The point estimates.
    pub params: Params,
    /// The loss, −(log p(θ) + Σᵢ log p(xᵢ | θ)) / N, at each step (before its update).
    pub losses: Vec<f64>,
    /// Whether the relative-change rule stopped the fit early.
    pub converged: bool,
    /// The number of records N.
    pub records: u64,
    /// The number of distinct records.
    pub distinct: usize,
}

impl Fit {
    /// The last recorded loss per record.
    pub fn final_loss(&self) -> f64 {
        self.losses.last().copied().unwrap_or(f64::NAN)
    }
}

/// Fits the MAP point estimates of `model`'s parameters to `data`.
///
/// The model runs with the gradient scalar [`Var`] (write it generic over `R: Real` and pass
/// `R = Var`). It may carry effects of its own (`model.intervene(..)` to learn under an
/// intervention, `condition`, `block`, …): they are checked as a query checks them.
///
/// # Errors
/// - a record naming a site the model lacks or never visits ([`Error::UnknownSite`],
///   [`Error::SiteNotVisited`]), or with a value of the wrong type ([`Error::WrongType`]);
///   the same for the names of the model's own effects (a strict one's sites must be visited
///   by some record's run: checked once every record has been scored);
/// - a record of probability zero ([`Error::ZeroEvidence`] naming the record);
/// - a continuous `sample!` site that no record observes ([`Error::UndeclaredParameter`]:
///   declare parameters with `param!`);
/// - divergence: a non-finite loss or gradient ([`Error::Diverged`] naming the parameter);
/// - no data ([`Error::InvalidQuery`]); bad settings ([`Error::InvalidConfig`] naming the
///   setting: zero or too many steps, a batch of 0 or larger than the data, Adam's settings,
///   a negative or non-finite `rel_tol`).
pub fn fit_map<M: Model<Var>>(model: &M, data: &Grouped, cfg: &MapConfig) -> Result<Fit> {
    let progress = crate::progress::terminal_or_quiet(cfg.progress, "learning");
    fit_map_with_progress(model, data, cfg, &*progress)
}

/// [`fit_map`] reporting its steps (and the loss every 50 steps) to `progress` instead of the
/// bar `cfg.progress` asks for.
///
/// # Errors
/// As [`fit_map`].
pub fn fit_map_with_progress<M: Model<Var>>(
    model: &M,
    data: &Grouped,
    cfg: &MapConfig,
    progress: &dyn crate::progress::Progress,
) -> Result<Fit> {
    progress.start(cfg.steps as u64, "steps");
    let fit = fit(model, data, cfg, progress);
    progress.finish();
    fit
}

fn fit<M: Model<Var>>(
    model: &M,
    data: &Grouped,
    cfg: &MapConfig,
    progress: &dyn crate::progress::Progress,
) -> Result<Fit> {
    if data.distinct() == 0 || data.total() == 0 {
        return Err(Error::InvalidQuery(
            "the data set is empty (no records, or only groups of count 0)".into(),
        ));
    }
    validate_common(cfg)?;
    if cfg.batch == Some(0) {
        return Err(Error::InvalidConfig {
            param: "batch",
            reason: "a mini-batch needs at least one record (or batch: None for full-batch \
                     steps)"
                .into(),
        });
    }
    if let Some(b) = cfg.batch
        && b > MAX_BATCH
    {
        return Err(Error::InvalidConfig {
            param: "batch",
            reason: format!(
                "a mini-batch of {b} records exceeds the limit of {MAX_BATCH} \
                 (`learn::MAX_BATCH`): use a smaller batch, or full-batch steps (batch: None), \
                 which weigh each distinct record once by its count"
            ),
        });
    }
    if let Some(b) = cfg.batch
        && b as u64 > data.total()
    {
        return Err(Error::InvalidConfig {
            param: "batch",
            reason: format!(
                "a mini-batch of {b} records is larger than the data set ({} records): use \
                 batch: None for full-batch steps",
                data.total()
            ),
        });
    }
    // The model's own effects: their names now, their visits once every record has been
    // scored (the strict ones must be visited by some record's run).
    let query = Query::begin(model)?;
    let mut own_checked = false;
    let graph = model.graph();
    let resolved: Vec<Resolved> = data
        .groups()
        .iter()
        .map(|(rec, _)| {
            rec.check_names(graph, "data record")?;
            Ok(Resolved::new(rec, graph))
        })
        .collect::<Result<_>>()?;
    let n_total = data.total();
    let cumulative: Vec<u64> = data
        .groups()
        .iter()
        .scan(0, |acc, g| {
            *acc += g.1;
            Some(*acc)
        })
        .collect();

    let mut state = State {
        entries: Vec::new(),
        cursor: 0,
        step: 0,
        prior: Var::constant(0.0),
        observed_names: data
            .groups()
            .iter()
            .flat_map(|(rec, _)| rec.iter().map(|(k, _)| k.name.clone()))
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect(),
        jitter: None,
        preset: None,
    };
    let mut adam = Adam::new();
    let mut losses = Vec::with_capacity(cfg.steps.min(1 << 16));
    let mut scratch = Scratch::default();
    let mut counts: Vec<u64> = vec![0; data.distinct()];
    // A group of count 0 is never scored: nothing to check for it.
    let mut checked: Vec<bool> = data.groups().iter().map(|g| g.1 == 0).collect();
    let mut converged = false;
    let mut reported = 0;

    // Steps 0..steps update the parameters; one more pass (`last`) only scores every record
    // at the final parameters, so that a last step that made the data impossible is caught.
    let mut step = 0;
    loop {
        let last = step == cfg.steps || converged;
        tape::reset();
        state.step = step as u64;
        state.prior = Var::constant(0.0);
        // The records of this step and the factor on each.
        let scale = match cfg.batch.filter(|_| !last) {
            None => {
                for (c, g) in counts.iter_mut().zip(data.groups()) {
                    *c = g.1;
                }
                1.0
            }
            Some(b) => {
                counts.iter_mut().for_each(|c| *c = 0);
                let mut rng = stream(cfg.seed, crate::rng::keys::MAP_MINIBATCH, step as u64);
                for _ in 0..b {
                    let r = rng.random_range(0..n_total);
                    let g = cumulative.partition_point(|c| *c <= r);
                    counts[g] += 1;
                }
                n_total as f64 / b as f64
            }
        };
        let mut total = Var::constant(0.0);
        let mut unvisited = None;
        for (i, ((rec, _), sites)) in data.groups().iter().zip(&resolved).enumerate() {
            if counts[i] == 0 {
                continue;
            }
            let check = (!checked[i]).then_some(&mut unvisited);
            let ll = match record_log_lik(&query, &mut state, (rec, sites), cfg.max_paths, i, check)
            {
                // Possible at the start but not now: the steps drove a parameter onto the edge
                // of its support (a learning rate too large), which is divergence.
                Err(Error::ZeroEvidence { site }) if step > 0 => {
                    return Err(edge_of_support(&state, step, &site));
                }
                other => other?,
            };
            total += ll * (counts[i] as f64 * scale);
        }
        // Strictness: every site a record names must be visited (checked once per record, the
        // first time it is used).
        if let Some(e) = unvisited {
            return Err(e);
        }
        for (c, n) in checked.iter_mut().zip(&counts) {
            *c |= *n > 0;
        }
        if !own_checked && checked.iter().all(|c| *c) {
            query.check_visited()?;
            own_checked = true;
        }
        let loss = -(total + state.prior) / n_total as f64;
        if !last {
            losses.push(loss.value());
        }
        if !loss.value().is_finite() {
            return Err(diverged(&state, "the loss", loss.value()));
        }
        if last {
            // `step` updates were made: the observer hears of the rest.
            progress.advance(
                (step - reported) as u64,
                &format!("loss {:.6}", loss.value()),
            );
            break;
        }
        update(&mut state, loss, &mut scratch, &mut adam, &cfg.adam, step)?;
        if step % 50 == 0 {
            progress.advance(
                (step - reported) as u64,
                &format!("loss {:.6}", loss.value()),
            );
            reported = step;
        }
        if let Some(tol) = cfg.rel_tol
            && losses.len() >= 2
        {
            let prev = losses[losses.len() - 2];
            if ((loss.value() - prev) / prev.abs().max(1e-300)).abs() < tol {
                converged = true;
            }
        }
        step += 1;
    }
    let params = fitted_params(&state, graph.model);
    Ok(Fit {
        params,
        losses,
        converged,
        records: n_total,
        distinct: data.distinct(),
    })
}

/// The settings [`fit_map`] and the episode learner share: steps, Adam, paths, tolerance.
pub(super) fn validate_common(cfg: &MapConfig) -> Result<()> {
    if cfg.steps == 0 {
        return Err(Error::InvalidConfig {
            param: "steps",
            reason: "the learner needs at least one step".into(),
        });
    }
    if cfg.steps > MAX_STEPS {
        return Err(Error::InvalidConfig {
            param: "steps",
            reason: format!(
                "{} steps exceed the limit of {MAX_STEPS} (learn::MAX_STEPS); use rel_tol to \
                 stop a long fit once it has converged",
                cfg.steps
            ),
        });
    }
    cfg.adam.validate()?;
    if cfg.max_paths == 0 {
        return Err(Error::InvalidConfig {
            param: "max_paths",
            reason: "each record's enumeration needs at least one path (the default is 100,000)"
                .into(),
        });
    }
    if let Some(tol) = cfg.rel_tol
        && !(tol.is_finite() && tol >= 0.0)
    {
        return Err(Error::InvalidConfig {
            param: "rel_tol",
            reason: format!("the relative tolerance must be finite and ≥ 0, got {tol}"),
        });
    }
    Ok(())
}

/// The buffers of [`update`], kept between steps.
#[derive(Default)]
pub(super) struct Scratch {
    adjoint: Vec<f64>,
    theta: Vec<f64>,
    grad: Vec<f64>,
    mask: Vec<bool>,
}

/// One Adam step on the parameters of `state` down the gradient of `loss` (on this step's
/// tape); a parameter this step's tape never reached is left as it is.
pub(super) fn update(
    state: &mut State,
    loss: Var,
    scratch: &mut Scratch,
    adam: &mut Adam,
    adam_cfg: &AdamConfig,
    step: usize,
) -> Result<()> {
    let Scratch {
        adjoint,
        theta,
        grad,
        mask,
    } = scratch;
    tape::gradient_into(loss, adjoint)?;
    theta.clear();
    grad.clear();
    mask.clear();
    for e in &state.entries {
        theta.extend_from_slice(&e.theta);
        // A parameter no record of this step visited (a mini-batch without it) has no node
        // on this step's tape: it is left as it is.
        let visited = e.step == state.step;
        for v in &e.inputs {
            mask.push(visited);
            if !visited {
                grad.push(0.0);
                continue;
            }
            let g = tape::adjoint_of(adjoint, *v);
            if !g.is_finite() {
                return Err(diverged(
                    state,
                    &format!("the gradient of `{}{}`", e.site.name, e.index),
                    g,
                ));
            }
            grad.push(g);
        }
    }
    adam.step_masked(adam_cfg, theta, grad, mask);
    let mut k = 0;
    for e in &mut state.entries {
        for t in &mut e.theta {
            *t = theta[k];
            k += 1;
        }
        let value = constrain::<f64>(e.support, &e.theta);
        if let Some(bad) = e.theta.iter().chain(value.iter()).find(|t| !t.is_finite()) {
            return Err(Error::Diverged {
                what: format!("parameter `{}{}` after step {step}", e.site.name, e.index),
                value: *bad,
                hint: "lower the learning rate".into(),
            });
        }
    }
    Ok(())
}

/// The fitted values of `state`'s parameters, for model `model`.
pub(super) fn fitted_params(state: &State, model: &str) -> Params {
    Params {
        model: model.to_string(),
        params: state
            .entries
            .iter()
            .map(|e| {
                let v = constrain::<f64>(e.support, &e.theta);
                FittedParam {
                    site: format!("{}{}", e.site.name, e.index),
                    support: e.support.into(),
                    value: v.to_vec(),
                }
            })
            .collect(),
    }
}

/// A coordinate of a constrained value on the (excluded) edge of its support, if any.
fn edge_value(support: Support, value: &[f64]) -> Option<f64> {
    value.iter().copied().find(|&x| match support {
        Support::Interval { low, high } => x <= low || x >= high,
        Support::Positive | Support::Simplex(_) => x <= 0.0,
        Support::Real | Support::Vector(_) => false,
    })
}

/// The fit made a record impossible at `step`: names the parameter on the edge of its support.
pub(super) fn edge_of_support(state: &State, step: usize, record: &str) -> Error {
    let on_edge = |e: &Entry| {
        let v = constrain::<f64>(e.support, &e.theta);
        edge_value(e.support, &v).map(|x| (format!("{}{}", e.site.name, e.index), x))
    };
    let (what, value) = state.entries.iter().find_map(on_edge).map_or_else(
        || {
            (
                format!("the log-likelihood of record {record} at step {step}"),
                f64::NEG_INFINITY,
            )
        },
        |(name, x)| {
            (
                format!(
                    "parameter `{name}` (at step {step}, on the edge of its support, where \
                     record {record} is impossible)"
                ),
                x,
            )
        },
    );
    Error::Diverged {
        what,
        value,
        hint: "lower the learning rate".into(),
    }
}

pub(super) fn diverged(state: &State, what: &str, value: f64) -> Error {
    let culprit = state
        .entries
        .iter()
        .find(|e| e.constrained.iter().any(|v| !v.value().is_finite()))
        .map(|e| format!(" (parameter `{}{}` is not finite)", e.site.name, e.index))
        .unwrap_or_default();
    Error::Diverged {
        what: format!("{what}{culprit}"),
        value,
        hint: "lower the learning rate, or check the data and priors".into(),
    }
}
