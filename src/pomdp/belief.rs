//! Particle beliefs and their updates.
//!
//! A [`ParticleBelief`] is a list of weighted states. Two updaters implement
//! [`BeliefUpdater`]:
//!
//! - [`ExactUpdater`] — exact Bayes over the enumerated states of a [`FinitePomdp`]:
//!   b′(s′) ∝ P(z | s′, a) · Σ_s b(s) P(s′ | s, a). Exact, deterministic and cheap whenever the
//!   belief's support is small (Tag, RockSample, Tiger); the C++ Tag example does the same.
//! - [`ParticleFilter`] — for models that cannot be enumerated: a belief with fewer than `n`
//!   particles is first drawn out to `n`; every particle is stepped with the updater's stream
//!   ([`Pomdp::weighted_step`]), reweighted by the likelihood of the observation, terminal and
//!   impossible particles are dropped, and when the effective sample size falls below
//!   `ess_fraction · n` the set is redrawn to `n` particles by systematic (low-variance)
//!   resampling.
//!
//! A belief that loses every particle is [`Error::BeliefDepleted`]: the caller decides what to
//! do (the episode simulator ends the episode and records it). There is **no automatic
//! reinvigoration**: silently resampling from the prior (as the C++ code's fallbacks do) hides
//! model errors; a caller that wants it can rebuild the belief with
//! [`ParticleBelief::from_weighted`] from [`Pomdp::initial_belief`].

use rand::RngExt;

use crate::error::{ConfigError, Error, Result};
use crate::pomdp::finite::{FinitePomdp, Transition};
use crate::pomdp::model::{Pomdp, check_action, checked_weighted_step};
use crate::rng::Stream;

/// A belief as weighted particles; the weights are normalised to sum to 1.
///
/// ```
/// use cardespot::pomdp::ParticleBelief;
/// use cardespot::rng::stream;
///
/// let b = ParticleBelief::from_weighted(vec![('a', 3.0), ('b', 1.0)])?;
/// assert_eq!(b.weights(), &[0.75, 0.25]);
/// assert!((b.ess() - 1.6).abs() < 1e-12); // 1 / (0.75² + 0.25²)
/// let mut rng = stream(0, 0, 0);
/// let draws = (0..4000).filter(|_| *b.draw(&mut rng) == 'a').count();
/// assert!((draws as f64 / 4000.0 - 0.75).abs() < 0.03);
/// // Weights that are not a distribution are refused, naming the particle.
/// let e = ParticleBelief::from_weighted(vec![('a', f64::NAN)]).unwrap_err();
/// assert!(e.to_string().contains("particle 0"));
/// # Ok::<(), cardespot::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct ParticleBelief<S> {
    states: Vec<S>,
    weights: Vec<f64>,
}

impl<S: Clone> ParticleBelief<S> {
    /// Builds a belief from weighted states (weights are normalised).
    ///
    /// # Errors
    /// [`Error::InvalidBelief`] when there are no particles or a weight is negative or not
    /// finite, or all weights are zero.
    pub fn from_weighted(particles: Vec<(S, f64)>) -> Result<Self> {
        let (states, weights): (Vec<S>, Vec<f64>) = particles.into_iter().unzip();
        Self::new(states, weights)
    }

    /// Builds a belief from parallel lists of states and weights (weights are normalised).
    ///
    /// # Errors
    /// As [`from_weighted`](Self::from_weighted), and when the lists differ in length.
    pub fn new(states: Vec<S>, mut weights: Vec<f64>) -> Result<Self> {
        if states.is_empty() {
            return Err(Error::InvalidBelief(
                "a belief needs at least one particle".into(),
            ));
        }
        if states.len() != weights.len() {
            return Err(Error::InvalidBelief(format!(
                "{} states but {} weights",
                states.len(),
                weights.len()
            )));
        }
        if let Some((i, w)) = weights
            .iter()
            .enumerate()
            .find(|(_, w)| !(w.is_finite() && **w >= 0.0))
        {
            return Err(Error::InvalidBelief(format!(
                "particle {i} has weight {w}; weights must be finite and non-negative"
            )));
        }
        let mut total: f64 = weights.iter().sum();
        if total <= 0.0 {
            return Err(Error::InvalidBelief("all particle weights are zero".into()));
        }
        if !total.is_finite() {
            // Finite weights whose sum overflows: scale by the largest first.
            let max = weights.iter().copied().fold(0.0, f64::max);
            for w in &mut weights {
                *w /= max;
            }
            total = weights.iter().sum();
        }
        for w in &mut weights {
            *w /= total;
        }
        Ok(Self { states, weights })
    }

    /// The particles' states.
    pub fn states(&self) -> &[S] {
        &self.states
    }

    /// The particles' normalised weights.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// The number of particles.
    pub fn len(&self) -> usize {
        self.states.len()
    }

    /// Whether there are no particles (never true for a constructed belief).
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }

    /// The effective sample size 1 / Σ w².
    pub fn ess(&self) -> f64 {
        1.0 / self.weights.iter().map(|w| w * w).sum::<f64>()
    }

    /// One state drawn with probability equal to its weight.
    pub fn draw(&self, rng: &mut Stream) -> &S {
        let mut u = rng.random::<f64>();
        for (s, w) in self.states.iter().zip(&self.weights) {
            if u < *w {
                return s;
            }
            u -= w;
        }
        // Rounding left `u` past the last weight: the last particle of positive weight.
        let i = self.weights.iter().rposition(|w| *w > 0.0).unwrap_or(0);
        &self.states[i]
    }

    /// Keeps the particles for which `keep` holds, renormalised.
    ///
    /// # Errors
    /// [`Error::InvalidBelief`] when no particle of positive weight is kept.
    pub fn retain(&mut self, mut keep: impl FnMut(&S) -> bool) -> Result<()> {
        let mut states = Vec::with_capacity(self.states.len());
        let mut weights = Vec::with_capacity(self.states.len());
        for (s, &w) in self.states.iter().zip(&self.weights) {
            if keep(s) {
                states.push(s.clone());
                weights.push(w);
            }
        }
        *self = Self::new(states, weights)?;
        Ok(())
    }

    /// Draws `n` states by systematic (low-variance) resampling into `out` (cleared first):
    /// one uniform offset in [0, 1/n), then steps of 1/n through the cumulative weights.
    pub fn systematic_sample_into(&self, n: usize, rng: &mut Stream, out: &mut Vec<S>) {
        out.clear();
        if n == 0 {
            return;
        }
        let step = 1.0 / n as f64;
        let mut u = rng.random::<f64>() * step;
        let mut cum = self.weights[0];
        let mut i = 0;
        let last = self.states.len() - 1;
        for _ in 0..n {
            while u >= cum && i < last {
                i += 1;
                cum += self.weights[i];
            }
            out.push(self.states[i].clone());
            u += step;
        }
    }
}

/// Updates a belief after an action and an observation.
pub trait BeliefUpdater<P: Pomdp> {
    /// Replaces `belief` by its posterior after action `a` and observation `obs`; `step` is
    /// the episode step (for error messages), `rng` the updater's stream for this step.
    ///
    /// # Errors
    /// [`Error::BeliefDepleted`] when no particle explains the observation; for the crate's
    /// updaters also [`Error::InvalidQuery`] naming a NaN, infinite or negative observation
    /// probability or likelihood, and [`Error::InvalidConfig`] for a [`ParticleFilter`] whose
    /// settings do not [`validate`](ParticleFilter::validate).
    fn update(
        &mut self,
        model: &P,
        belief: &mut ParticleBelief<P::State>,
        a: usize,
        obs: P::Obs,
        step: usize,
        rng: &mut Stream,
    ) -> Result<()>;
}

/// Exact Bayes update over the enumerated states of a [`FinitePomdp`]. A belief state the model
/// does not enumerate is [`Error::UnknownState`]; an observation of probability zero from every
/// state is [`Error::BeliefDepleted`]; a NaN or negative `obs_prob` is an error naming it.
///
/// ```
/// use cardespot::models::tiger::{Tiger, TigerState};
/// use cardespot::pomdp::{BeliefUpdater, ExactUpdater, ParticleBelief, Pomdp};
/// use cardespot::rng::stream;
///
/// let tiger = Tiger::default();
/// let mut b = ParticleBelief::from_weighted(tiger.initial_belief())?;
/// // Listen, hear the tiger on the left: P(left) = 0.5 · 0.85 / 0.5 = 0.85.
/// ExactUpdater::new().update(&tiger, &mut b, Tiger::LISTEN, true, 0, &mut stream(0, 0, 0))?;
/// let left = b.states().iter().position(|s| *s == TigerState::Left).unwrap();
/// assert!((b.weights()[left] - 0.85).abs() < 1e-12);
/// # Ok::<(), cardespot::Error>(())
/// ```
#[derive(Debug, Clone, Default)]
pub struct ExactUpdater {
    probs: Vec<f64>,
    touched: Vec<usize>,
}

impl ExactUpdater {
    /// A new updater (its scratch space grows to the model's state count on first use).
    pub fn new() -> Self {
        Self::default()
    }
}

impl<P: FinitePomdp> BeliefUpdater<P> for ExactUpdater {
    fn update(
        &mut self,
        model: &P,
        belief: &mut ParticleBelief<P::State>,
        a: usize,
        obs: P::Obs,
        step: usize,
        _rng: &mut Stream,
    ) -> Result<()> {
        check_action(model, a)?;
        let n = model.num_states();
        if self.probs.len() != n {
            self.probs = vec![0.0; n];
        }
        self.touched.clear();
        let mut buf: Vec<Transition<P::State>> = Vec::new();
        for (s, &w) in belief.states.iter().zip(&belief.weights) {
            if w == 0.0 {
                continue;
            }
            // A state the model lacks has no transitions to list: an error naming it, not a
            // belief that looks depleted.
            if let Err(e) = model.index_of(s) {
                self.clear();
                return Err(e);
            }
            buf.clear();
            model.transitions(s, a, &mut buf);
            for t in &buf {
                if t.terminal || t.prob == 0.0 {
                    continue;
                }
                let like = model.obs_prob(obs, s, a, &t.next);
                if !(like.is_finite() && like >= 0.0) {
                    self.clear();
                    return Err(Error::InvalidQuery(format!(
                        "the model's obs_prob({obs:?}, {s:?}, action {a}, {:?}) is {like}: an \
                         observation probability must be finite and ≥ 0; check the model's \
                         obs_prob",
                        t.next
                    )));
                }
                let p = w * t.prob * like;
                if p > 0.0 {
                    let j = match model.index_of(&t.next) {
                        Ok(j) => j,
                        Err(e) => {
                            self.clear();
                            return Err(e);
                        }
                    };
                    if self.probs[j] == 0.0 {
                        self.touched.push(j);
                    }
                    self.probs[j] += p;
                }
            }
        }
        if self.touched.is_empty() {
            return Err(Error::BeliefDepleted {
                step,
                action: a,
                obs: format!("{obs:?}"),
            });
        }
        self.touched.sort_unstable();
        let mut states = Vec::with_capacity(self.touched.len());
        let mut weights = Vec::with_capacity(self.touched.len());
        for &j in &self.touched {
            states.push(model.state_from_index(j));
            weights.push(self.probs[j]);
            self.probs[j] = 0.0;
        }
        self.touched.clear();
        *belief = ParticleBelief::new(states, weights)?;
        Ok(())
    }
}

impl ExactUpdater {
    /// Zeroes the scratch entries an aborted update touched.
    fn clear(&mut self) {
        for &j in &self.touched {
            self.probs[j] = 0.0;
        }
        self.touched.clear();
    }
}

/// The most particles a [`ParticleFilter`] keeps (10⁷): an update holds two sets of them.
pub const MAX_FILTER_PARTICLES: usize = 10_000_000;

/// A sequential-importance-resampling particle filter.
///
/// ```
/// use cardespot::models::tiger::{Tiger, TigerState};
/// use cardespot::pomdp::{BeliefUpdater, ParticleBelief, ParticleFilter, Pomdp};
/// use cardespot::rng::stream;
///
/// let tiger = Tiger::default();
/// let mut b = ParticleBelief::from_weighted(tiger.initial_belief())?;
/// let mut filter = ParticleFilter::new(2000);
/// let mut rng = stream(3, 0, 0);
/// // Hear the tiger on the left twice: exactly, P(left) = 0.85² / (0.85² + 0.15²) ≈ 0.970.
/// for step in 0..2 {
///     filter.update(&tiger, &mut b, Tiger::LISTEN, true, step, &mut rng)?;
/// }
/// let left: f64 = b.states().iter().zip(b.weights())
///     .filter(|(s, _)| **s == TigerState::Left)
///     .map(|(_, w)| w)
///     .sum();
/// assert!((left - 0.9698).abs() < 0.02, "{left}");
/// // Its settings are public fields, checked at every update.
/// filter.ess_fraction = f64::NAN;
/// assert!(filter.validate().is_err());
/// # Ok::<(), cardespot::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct ParticleFilter {
    /// The particle count kept after resampling, 1 to [`MAX_FILTER_PARTICLES`].
    pub n: usize,
    /// Resample when ESS < `ess_fraction · n` (the C++ code uses 0.5), in [0, 1].
    pub ess_fraction: f64,
    scratch: Vec<f64>,
}

impl ParticleFilter {
    /// Checks the settings (they are public fields): every update does, before it allocates.
    ///
    /// # Errors
    /// [`ConfigError`] for `n` outside 1 to [`MAX_FILTER_PARTICLES`] or an `ess_fraction`
    /// outside [0, 1] (NaN included).
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.n == 0 || self.n > MAX_FILTER_PARTICLES {
            return Err(ConfigError {
                param: "ParticleFilter::n",
                reason: format!(
                    "a particle filter keeps 1 to {MAX_FILTER_PARTICLES} particles, got {}",
                    self.n
                ),
            });
        }
        if !(0.0..=1.0).contains(&self.ess_fraction) {
            return Err(ConfigError {
                param: "ParticleFilter::ess_fraction",
                reason: format!(
                    "the resampling threshold is a fraction of the particles, in [0, 1] (0: never \
                     resample, 1: always), got {}",
                    self.ess_fraction
                ),
            });
        }
        Ok(())
    }

    /// A filter keeping `n` particles, resampling below half that effective size.
    pub fn new(n: usize) -> Self {
        Self {
            n,
            ess_fraction: 0.5,
            scratch: Vec::new(),
        }
    }
}

impl<P: Pomdp> BeliefUpdater<P> for ParticleFilter {
    fn update(
        &mut self,
        model: &P,
        belief: &mut ParticleBelief<P::State>,
        a: usize,
        obs: P::Obs,
        step: usize,
        rng: &mut Stream,
    ) -> Result<()> {
        check_action(model, a)?;
        self.validate()?;
        // A belief with fewer particles than the filter keeps (a point or a few weighted start
        // states) is first drawn out to `n` particles, so that each is stepped with its own
        // randomness and the filter does not collapse onto a few successors.
        let widened;
        let source = if belief.len() < self.n {
            let mut drawn = Vec::with_capacity(self.n);
            belief.systematic_sample_into(self.n, rng, &mut drawn);
            let w = vec![1.0; drawn.len()];
            widened = ParticleBelief::new(drawn, w)?;
            &widened
        } else {
            &*belief
        };
        let mut states = Vec::with_capacity(source.len());
        self.scratch.clear();
        for (s, &w) in source.states.iter().zip(&source.weights) {
            if w == 0.0 {
                continue;
            }
            let Some((next, like)) = checked_weighted_step(model, s, a, obs, rng)? else {
                continue;
            };
            let p = w * like;
            if p > 0.0 && p.is_finite() {
                states.push(next);
                self.scratch.push(p);
            }
        }
        if states.is_empty() {
            return Err(Error::BeliefDepleted {
                step,
                action: a,
                obs: format!("{obs:?}"),
            });
        }
        let mut next = ParticleBelief::new(states, std::mem::take(&mut self.scratch))?;
        if next.ess() < self.ess_fraction * self.n as f64 {
            let mut drawn = Vec::with_capacity(self.n);
            next.systematic_sample_into(self.n, rng, &mut drawn);
            let w = vec![1.0; drawn.len()];
            next = ParticleBelief::new(drawn, w)?;
        }
        *belief = next;
        Ok(())
    }
}
