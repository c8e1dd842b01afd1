//! Base runners: the handlers at the end of a stack, which draw or enumerate values and
//! accumulate the weight.

use smallvec::SmallVec;

use crate::dist::Distribution;
use crate::effects::{Addr, Handler, Msg, SiteInfo, ValueSource};
use crate::error::{Error, Result};
use crate::real::Real;

/// Draws every value not yet set from its distribution and accumulates the log weights.
///
/// `log_likelihood` is the likelihood-weighting importance weight: the scaled log-probs of
/// evidence (conditioned or observed sites) and of values imposed by a handler (replay), plus,
/// for a site drawn from its prior under `scale(s)`, (s − 1)·log p. `log_joint` also includes
/// latent sites (when `joint` is on). An evidence value of probability zero stops the
/// execution, pruned ([`Error::is_pruned`]), and remembers the site.
pub struct Sampler<G, R: Real = f64> {
    /// The generator.
    pub(crate) rng: G,
    /// Σ scaled log-prob of evidence in this execution.
    pub(crate) log_likelihood: R,
    /// Σ scaled log-prob of all non-intervened sites in this execution (when `joint`).
    pub(crate) log_joint: R,
    /// Whether to score latent sites too (needed for `log_joint`, not for likelihood weighting).
    pub(crate) joint: bool,
    /// The evidence site that ruled the last execution out, if any.
    pub(crate) zero_site: Option<&'static SiteInfo>,
    /// The sites of this execution, against the limit ([`DEFAULT_MAX_SITES`] unless set).
    pub(crate) visited: SiteCount,
}

/// The most sites one execution of a model may visit unless a query says otherwise (10⁶):
/// a guard against a loop of sites that never ends.
pub const DEFAULT_MAX_SITES: usize = 1_000_000;

/// The sites one execution of a model has visited, against a limit: a guard against a loop of
/// sites that never ends. Every base runner counts each visit first ([`visit`](Self::visit))
/// and checks the count once an execution ends, pruned or not: [`finish`](Self::finish), or
/// [`check`](Self::check) after its own handling of pruning (importance sampling).
///
/// Only a site visited with an index can be visited without bound: a site in a loop must
/// carry an index (`#[model]` requires it; a hand-written [`Model`](crate::effects::Model)
/// must keep the same rule, see [`SiteInfo::indexed`]), and every other site is visited at
/// most once per run of the model's body (a counterfactual runs it twice in one execution:
/// still bounded). So the limit is checked at the visits that carry an index as they come,
/// and for the rest once the execution is over. The test is on the visit's index, not on
/// [`SiteInfo::indexed`]: `#[model]` gives a site without one the constant
/// [`Index::NONE`](crate::effects::Index::NONE).
// A check at every site would cost a return path per site, and reading the flag from a
// model's static in another crate costs instructions at every site, where the constant index
// folds the test away (docs/performance.md has the figures).
#[derive(Debug, Clone, Copy)]
pub(crate) struct SiteCount {
    visited: usize,
    /// The limit.
    pub(crate) max: usize,
}

impl SiteCount {
    /// None visited yet, at most `max`.
    pub(crate) const fn new(max: usize) -> Self {
        SiteCount { visited: 0, max }
    }

    /// Counts one visit of `addr`: [`Error::TooManySites`] past the limit when it carries an
    /// index.
    #[inline(always)]
    pub(crate) fn visit(&mut self, addr: &Addr) -> Result<()> {
        self.visited += 1;
        if !addr.index.is_empty() {
            return self.check();
        }
        Ok(())
    }

    /// [`Error::TooManySites`] when the execution visited more sites than the limit.
    #[inline(always)]
    pub(crate) fn check(&self) -> Result<()> {
        if self.visited > self.max {
            return Err(too_many_sites(self.max));
        }
        Ok(())
    }

    /// Starts a new execution.
    #[inline]
    pub(crate) fn reset(&mut self) {
        self.visited = 0;
    }

    /// An execution's result with pruning taken out ([`survived`]), then the limit checked,
    /// of a pruned execution too (the sites before the zero were visited).
    ///
    /// # Errors
    /// The execution's errors other than pruning, then [`Error::TooManySites`].
    #[inline(always)]
    pub(crate) fn finish<T>(&self, result: Result<T>) -> Result<Option<T>> {
        let out = survived(result)?;
        self.check()?;
        Ok(out)
    }
}

#[cold]
#[inline(never)]
fn too_many_sites(limit: usize) -> Error {
    Error::TooManySites { limit }
}

impl<G: rand::Rng, R: Real> Sampler<G, R> {
    /// A sampler drawing from `rng`.
    pub fn new(rng: G, joint: bool) -> Self {
        Sampler {
            rng,
            log_likelihood: R::zero(),
            log_joint: R::zero(),
            joint,
            zero_site: None,
            visited: SiteCount::new(DEFAULT_MAX_SITES),
        }
    }

    /// Σ scaled log-prob of the evidence (and imposed values) in the last execution, plus
    /// (s − 1)·log p for each prior draw under `scale(s)`: its log importance weight.
    #[inline]
    pub fn log_likelihood(&self) -> R {
        self.log_likelihood
    }

    /// Σ scaled log-prob of every non-intervened site in the last execution (when built with
    /// `joint`; otherwise only the evidence and scaled draws).
    #[inline]
    pub fn log_joint(&self) -> R {
        self.log_joint
    }

    /// At most `n` sites per execution ([`DEFAULT_MAX_SITES`] by default): past it the
    /// execution stops with [`Error::TooManySites`] at the next indexed site, and
    /// [`check_sites`](Self::check_sites) refuses it once it ends.
    #[must_use]
    pub fn with_max_sites(mut self, n: usize) -> Self {
        self.visited.max = n;
        self
    }

    /// Checks, after an execution, that it visited at most the limit of sites
    /// ([`with_max_sites`](Self::with_max_sites)): during the execution only indexed sites
    /// (those in loops) are checked, since no other site is visited twice. The queries call it
    /// after each execution; a loop of one's own over `model.run(&mut sampler)` should too.
    ///
    /// # Errors
    /// [`Error::TooManySites`].
    #[inline]
    pub fn check_sites(&self) -> Result<()> {
        self.visited.check()
    }

    /// Resets the weights for a new execution.
    #[inline]
    pub fn reset(&mut self) {
        self.log_likelihood = R::zero();
        self.log_joint = R::zero();
        self.zero_site = None;
        self.visited.reset();
    }
}

impl<G: rand::Rng, R: Real> Handler<R> for Sampler<G, R> {
    #[inline(always)]
    fn sample<D: Distribution<R>>(&mut self, msg: &mut Msg<'_, D, R>) -> Result<()> {
        self.visited.visit(&msg.addr)?;
        if msg.is_cut() {
            msg.log_prob = R::zero();
            return Ok(());
        }
        let drawn = msg.value().is_none();
        if drawn {
            msg.set_value(msg.dist.sample(&mut self.rng), ValueSource::PriorDraw);
        }
        let Some(v) = msg.value() else {
            return Ok(());
        };
        if msg.is_prior_draw() {
            // A draw from the prior (the proposal): weighted only through `scale`.
            if self.joint || msg.scale != 1.0 {
                let lp0 = msg.dist.log_prob(v);
                let lp = lp0 * msg.scale;
                msg.log_prob = lp;
                self.log_joint += lp;
                if msg.scale != 1.0 {
                    // Drawn unscaled but scored scaled (Pyro's `scale` applies to every site):
                    // the importance weight carries the difference.
                    self.log_likelihood += lp0 * (msg.scale - 1.0);
                }
            }
            return Ok(());
        }
        // Evidence, or a value a handler imposed (replay): its probability is in the weight.
        let lp = score_given(msg, &mut self.zero_site)?;
        self.log_joint += lp;
        self.log_likelihood += lp;
        Ok(())
    }
}

/// An execution's result with pruning taken out: `Ok(None)` when it stopped at probability
/// zero (pruned, [`Error::is_pruned`]: a weight of zero, not a failure), `Ok(Some(output))`
/// when it ran to the end, and its error otherwise. The one place runners tell the two apart.
///
/// # Errors
/// The execution's errors other than pruning.
#[inline(always)]
pub(crate) fn survived<T>(result: Result<T>) -> Result<Option<T>> {
    match result {
        Ok(out) => Ok(Some(out)),
        Err(Error::Pruned(_)) => Ok(None),
        Err(e) => Err(e),
    }
}

/// Scores a value given to a site (evidence, or imposed by a handler): its scaled log-prob, or
/// the pruning signal ([`Error::is_pruned`]) at probability zero, remembering the site when it
/// was evidence.
#[inline]
pub(crate) fn score_given<D: Distribution<R>, R: Real>(
    msg: &mut Msg<'_, D, R>,
    zero_site: &mut Option<&'static SiteInfo>,
) -> Result<R> {
    let raw = match msg.value() {
        Some(v) => msg.dist.log_prob(v),
        None => R::zero(),
    };
    let raw_f = raw.to_f64();
    // One test on the usual path, a finite log-probability; the rest tells the others apart.
    if !raw_f.is_finite() {
        if raw_f == f64::NEG_INFINITY {
            msg.log_prob = raw;
            if msg.is_observed() {
                *zero_site = Some(msg.addr.site);
            }
            return Err(Error::pruned());
        }
        // +∞ (a density unbounded at the value: Beta or Dirichlet with a concentration
        // below 1 on the boundary) or NaN: no weight can be formed from it.
        return Err(unbounded_density(msg.addr, msg.dist.name()));
    }
    let lp = raw * msg.scale;
    msg.log_prob = lp;
    Ok(lp)
}

#[cold]
#[inline(never)]
fn unbounded_density(addr: Addr, dist: &'static str) -> Error {
    Error::UnboundedDensity {
        site: addr.to_string(),
        dist,
    }
}

/// Enumerates the choice tree: each execution follows one path of support indices, and
/// [`Enumerator::advance`] moves to the next path (depth first).
///
/// A latent site without finite support is an [`Error::InfiniteSupport`] naming it. Support
/// points of probability zero, and evidence of probability zero, end the execution, pruned
/// ([`Error::is_pruned`]).
pub struct Enumerator<R: Real = f64> {
    path: SmallVec<[(usize, usize); 24]>,
    depth: usize,
    /// Σ scaled log-prob of every non-intervened site on this path.
    pub(crate) log_joint: R,
    /// The evidence site that ruled the last path out, if any.
    pub(crate) zero_site: Option<&'static SiteInfo>,
    /// The latent site whose enumerated support point had probability zero on the last path,
    /// if any (a `Delta` at NaN, whose one point equals no value).
    pub(crate) zero_point: Option<&'static SiteInfo>,
    /// The sites of this execution, against the limit (as the sampler's).
    pub(crate) visited: SiteCount,
    /// The executions [`next_path`](Self::next_path) has begun.
    executions: usize,
}

impl<R: Real> Default for Enumerator<R> {
    fn default() -> Self {
        Self::new()
    }
}

impl<R: Real> Enumerator<R> {
    /// Starts at the first path.
    pub fn new() -> Self {
        Enumerator {
            path: SmallVec::new(),
            depth: 0,
            log_joint: R::zero(),
            zero_site: None,
            zero_point: None,
            visited: SiteCount::new(DEFAULT_MAX_SITES),
            executions: 0,
        }
    }

    /// Begins the next execution of a runner's loop over the paths (`while e.next_path(max)?
    /// { run the model once }`): `true` with the enumerator reset for it, `false` once every
    /// path has been executed.
    ///
    /// # Errors
    /// [`Error::TooManyExecutions`] when path `max + 1` would begin.
    pub(crate) fn next_path(&mut self, max: usize) -> Result<bool> {
        if max == 0 {
            return Err(Error::InvalidConfig {
                param: "max_executions",
                reason: "an enumeration needs at least one execution (the default is 10⁷)".into(),
            });
        }
        if self.executions > 0 && !self.advance() {
            return Ok(false);
        }
        self.executions += 1;
        if self.executions > max {
            return Err(Error::TooManyExecutions { limit: max });
        }
        self.reset();
        Ok(true)
    }

    /// Σ scaled log-prob of every non-intervened site on the last path.
    #[inline]
    pub fn log_joint(&self) -> R {
        self.log_joint
    }

    /// At most `n` sites per execution ([`DEFAULT_MAX_SITES`] by default).
    #[must_use]
    pub fn with_max_sites(mut self, n: usize) -> Self {
        self.visited.max = n;
        self
    }

    /// As [`Sampler::check_sites`].
    ///
    /// # Errors
    /// [`Error::TooManySites`].
    #[inline]
    pub fn check_sites(&self) -> Result<()> {
        self.visited.check()
    }

    /// Prepares the next execution of the current path.
    #[inline]
    pub fn reset(&mut self) {
        self.depth = 0;
        self.log_joint = R::zero();
        self.zero_site = None;
        self.zero_point = None;
        self.visited.reset();
    }

    /// Moves to the next path; `false` when every path has been visited.
    pub fn advance(&mut self) -> bool {
        self.path.truncate(self.depth);
        while let Some(last) = self.path.last_mut() {
            last.0 += 1;
            if last.0 < last.1 {
                return true;
            }
            self.path.pop();
        }
        false
    }
}

impl<R: Real> Handler<R> for Enumerator<R> {
    #[inline(always)]
    fn sample<D: Distribution<R>>(&mut self, msg: &mut Msg<'_, D, R>) -> Result<()> {
        self.visited.visit(&msg.addr)?;
        if msg.is_cut() {
            msg.log_prob = R::zero();
            return Ok(());
        }
        let lp = match msg.value() {
            None => {
                let n = msg
                    .dist
                    .support_size()
                    .ok_or_else(|| Error::InfiniteSupport {
                        site: msg.addr.to_string(),
                        dist: msg.dist.name(),
                    })?;
                if self.depth == self.path.len() {
                    self.path.push((0, n));
                }
                let choice = self.path[self.depth].0;
                self.depth += 1;
                let v = msg
                    .dist
                    .support_point(choice)
                    .ok_or_else(|| Error::InfiniteSupport {
                        site: msg.addr.to_string(),
                        dist: msg.dist.name(),
                    })?;
                let lp = msg.dist.log_prob(&v) * msg.scale;
                msg.set_value(v, ValueSource::Unset);
                msg.log_prob = lp;
                if lp.to_f64() == f64::NEG_INFINITY {
                    self.zero_point = Some(msg.addr.site);
                    return Err(Error::pruned());
                }
                lp
            }
            Some(v) if msg.is_prior_draw() => {
                // A seeded draw: one point drawn from the prior, weighted only through `scale`
                // as the sampler weights its draws, so that both runners estimate the same
                // evidence under `scale`.
                if msg.scale == 1.0 {
                    R::zero()
                } else {
                    msg.dist.log_prob(v) * (msg.scale - 1.0)
                }
            }
            Some(_) => score_given(msg, &mut self.zero_site)?,
        };
        self.log_joint += lp;
        Ok(())
    }
}
