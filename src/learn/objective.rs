//! The MAP objective on the tape: the declared parameters as one value for all records (the
//! handler that fixes each to its current value and adds its prior once per step), and one
//! record's log-likelihood with its unobserved discrete sites summed out by enumeration.

use smallvec::SmallVec;

use crate::dist::{Distribution, Support};
use crate::effects::handlers::ConditionHandler;
use crate::effects::visits::{Resolved, check_visited};
use crate::effects::{Addr, Enumerator, Handler, Index, Model, Msg, SiteInfo, SiteKind, Visits};
use crate::error::{Error, Result};
use crate::infer::Query;
use crate::learn::tape::Var;
use crate::learn::transform::{constrain, unconstrain};
use crate::real::Real;

pub(super) struct Entry {
    pub(super) site: &'static SiteInfo,
    pub(super) index: Index,
    pub(super) support: Support,
    pub(super) theta: SmallVec<[f64; 8]>,
    pub(super) inputs: SmallVec<[Var; 8]>,
    pub(super) constrained: SmallVec<[Var; 8]>,
    pub(super) step: u64,
}

/// The parameters, shared by every run of a step.
pub(super) struct State {
    pub(super) entries: Vec<Entry>,
    pub(super) cursor: usize,
    pub(super) step: u64,
    pub(super) prior: Var,
    /// The sites some record observes: never parameters.
    pub(super) observed_names: Vec<String>,
    /// A restart's seed: new parameters start at a point drawn uniformly over a bounded
    /// support (an interval, a simplex), or at their initial value moved by a standard normal
    /// draw in each coordinate of an unbounded one (`None`: at their initial value).
    pub(super) jitter: Option<u64>,
    /// Given values for the parameters, by address (`None`: the model's initial values):
    /// each parameter starts there instead, and one the set lacks is an error.
    pub(super) preset: Option<crate::learn::params::Params>,
}

impl State {
    fn find(&self, addr: &Addr) -> Option<usize> {
        let hit = |e: &Entry| std::ptr::eq(e.site, addr.site) && e.index == addr.index;
        if self.cursor < self.entries.len() && hit(&self.entries[self.cursor]) {
            return Some(self.cursor);
        }
        self.entries.iter().position(hit)
    }
}

/// Fixes each declared parameter to its current value (on the tape), adding its prior once per
/// learner step.
pub(super) struct ParamHandler<'s, H> {
    pub(super) state: &'s mut State,
    pub(super) next: H,
}

impl<H: Handler<Var>> Handler<Var> for ParamHandler<'_, H> {
    fn sample<D: Distribution<Var>>(&mut self, msg: &mut Msg<'_, D, Var>) -> Result<()> {
        if msg.blocked || msg.is_intervened() || msg.value().is_some() {
            return self.next.sample(msg);
        }
        let Some(support) = msg.dist.support() else {
            return self.next.sample(msg);
        };
        let state = &mut *self.state;
        let i = match state.find(&msg.addr) {
            Some(i) => i,
            None => {
                if state.observed_names.iter().any(|n| n == msg.addr.name()) {
                    return Err(Error::InvalidQuery(format!(
                        "site `{}` is continuous and observed in some records but missing in \
                         others: a continuous site cannot be summed out, so drop or impute the \
                         records that lack it",
                        msg.addr
                    )));
                }
                if msg.addr.site.kind != SiteKind::Param {
                    return Err(Error::UndeclaredParameter {
                        site: msg.addr.to_string(),
                    });
                }
                let init = msg.dist.init_flat().ok_or_else(|| {
                    Error::InvalidQuery(format!("site `{}` has no initial value", msg.addr))
                })?;
                let init = match &state.preset {
                    None => init,
                    Some(p) => {
                        let addr = format!("{}{}", msg.addr.site.name, msg.addr.index);
                        let value = p
                            .get(&addr)
                            .ok_or_else(|| Error::MissingParameter { site: addr.clone() })?;
                        if let Some(why) =
                            crate::learn::params::SupportKind::from(support).reject(value)
                        {
                            return Err(Error::InvalidQuery(format!(
                                "parameter `{addr}` = {value:?} is not in its support: {why}"
                            )));
                        }
                        SmallVec::from_slice(value)
                    }
                };
                let mut theta = unconstrain(support, &init);
                if let Some(seed) = state.jitter {
                    let key = crate::rng::keys::LEARN_RESTART;
                    let mut rng = crate::rng::stream(seed, key, state.entries.len() as u64);
                    theta = scattered(support, &theta, &mut rng);
                }
                state.entries.push(Entry {
                    site: msg.addr.site,
                    index: msg.addr.index,
                    support,
                    theta,
                    inputs: SmallVec::new(),
                    constrained: SmallVec::new(),
                    step: u64::MAX,
                });
                state.entries.len() - 1
            }
        };
        state.cursor = i + 1;
        let e = &mut state.entries[i];
        let fresh = e.step != state.step;
        if fresh {
            e.step = state.step;
            e.inputs = e.theta.iter().map(|t| Var::input(*t)).collect();
            e.constrained = constrain(e.support, &e.inputs);
        }
        let value = msg
            .dist
            .value_from_flat(&e.constrained)
            .ok_or_else(|| Error::InvalidQuery(format!("site `{}` changed dimension", msg.addr)))?;
        if fresh {
            let lp = msg.dist.log_prob(&value) * msg.scale;
            state.prior += lp;
        }
        msg.intervene(value);
        msg.log_prob = Var::constant(0.0);
        self.next.sample(msg)
    }
}

/// A restart's starting point for a parameter of `support` whose initial unconstrained
/// coordinates are `theta`: uniform over an interval or a simplex, `theta` moved by standard
/// normal draws otherwise.
fn scattered(support: Support, theta: &[f64], rng: &mut crate::rng::Stream) -> SmallVec<[f64; 8]> {
    use rand::RngExt;
    match support {
        Support::Interval { low, high } => {
            let u: f64 = rng.random_range(0.001..0.999);
            unconstrain(support, &[low + u * (high - low)])
        }
        Support::Simplex(k) => {
            // Dirichlet(1, …, 1): normalised exponential draws.
            let e: SmallVec<[f64; 8]> = (0..k)
                .map(|_| -rng.random_range(1e-6..1.0f64).ln())
                .collect();
            let total: f64 = e.iter().sum();
            let x: SmallVec<[f64; 8]> = e.iter().map(|v| v / total).collect();
            unconstrain(support, &x)
        }
        Support::Real | Support::Positive | Support::Vector(_) => theta
            .iter()
            .map(|t| t + rand_distr::Distribution::<f64>::sample(&rand_distr::StandardNormal, rng))
            .collect(),
    }
}

/// log Σ exp(xᵢ) over tape variables.
pub(super) fn log_sum_exp_var(xs: &[Var]) -> Var {
    let m = xs
        .iter()
        .map(|x| x.value())
        .fold(f64::NEG_INFINITY, f64::max);
    if xs.len() == 1 {
        return xs[0];
    }
    let mut s = Var::constant(0.0);
    for x in xs {
        s += (*x - m).exp();
    }
    s.ln() + m
}

/// The log-likelihood of one record, summing out its unobserved discrete sites, each path
/// run in the query's flags (those of the model's own effects). With `unvisited`, the first
/// site of the record no path visited is put there (when it is empty).
pub(super) fn record_log_lik<M: Model<Var>>(
    query: &Query<'_, M>,
    state: &mut State,
    (record, sites): (&crate::effects::Assignment, &Resolved),
    max_paths: usize,
    which: usize,
    unvisited: Option<&mut Option<Error>>,
) -> Result<Var> {
    // The record's own flags (inline up to 32 entries): an address the record names visited
    // twice on a path is an error at every step; that every entry is visited is checked on the
    // record's first pass (`unvisited`).
    let model = query.model();
    let visits = Visits::new(crate::cast::id32(record.len()));
    let mut e = Enumerator::<Var>::new();
    let mut paths: SmallVec<[Var; 16]> = SmallVec::new();
    let mut zero_site = None;
    let mut zero_point = None;
    while e.next_path(max_paths)? {
        state.cursor = 0;
        let result = {
            // Records first (innermost), so an observed continuous site is data, not a parameter.
            let ph = ParamHandler {
                state: &mut *state,
                next: &mut e,
            };
            let mut h = ConditionHandler::new(record, sites, visits.next_run(), ph);
            model.run_in(query.next_run(), &mut h)
        };
        match e.visited.finish(result)? {
            Some(_) => paths.push(e.log_joint),
            None => {
                zero_site = zero_site.or(e.zero_site);
                zero_point = zero_point.or(e.zero_point);
            }
        }
    }
    if paths.is_empty() {
        let within = |name: &str| format!("{name} (in distinct record #{which}: {record:?})");
        return Err(match zero_site {
            Some(s) => Error::ZeroEvidence {
                site: within(s.name),
            },
            None => Error::ZeroProbability {
                site: zero_point.map(|s| within(s.name)),
            },
        });
    }
    if let Some(slot) = unvisited
        && slot.is_none()
    {
        *slot = check_visited(record, visits.log(), model.graph(), "data record").err();
    }
    Ok(log_sum_exp_var(&paths))
}
