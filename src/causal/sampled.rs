//! [`SampledPomdp`]: a causal problem with no list of states, each step sampled from the SCM
//! under the chosen semantics with the scenario's random stream.

use std::marker::PhantomData;
use std::sync::atomic::{AtomicU64, Ordering};

use rand::RngExt;

use crate::causal::core::{Bridge, Outcome};
use crate::causal::run::Query;
use crate::causal::semantics::{Reading, Semantics};
use crate::causal::step::Spec;
use crate::effects::base::survived;
use crate::error::{Error, Result};
use crate::pomdp::{Pomdp, Scored, Step, ValuedAction, check_action, draw_weighted};
use crate::rng::keys::{CAUSAL_PROBE, CAUSAL_REFLEXES};
use crate::rng::{Stream, stream};

/// The default number of runs a sampled observational or counterfactual step tries before it
/// treats the action as never taken (see [`SampledPomdp::with_max_tries`]).
pub const DEFAULT_MAX_TRIES: usize = 1_000;

/// The least number of particles of a sampled counterfactual model's initial belief.
const REFLEX_DRAWS: usize = 256;

/// A causal POMDP whose every step runs the SCM (built by
/// [`PomdpBuilder::sampled`](crate::causal::PomdpBuilder::sampled)): no list of states is
/// needed, so states may be large or continuous. Beliefs are particle filters
/// ([`ParticleFilter`](crate::pomdp::ParticleFilter)), weighted by the observation site's
/// likelihood under the semantics.
///
/// - **Interventional**: one run with `do(A = a)`, drawing from the scenario's stream.
/// - **Observational**: P(S′, Z | S = s, A = a) by exact rejection sampling: a run with the
///   action site conditioned on `a` is accepted with probability P(A = a | its parents in
///   that run) (a uniform from the same stream), so accepted runs are draws from the
///   observational conditional. The expected number of runs is 1 / P(A = a | s).
/// - **Counterfactual**: the twin-world run (factual world with the felt reflex observed,
///   counterfactual world with `do(A = a)` and the values of the sites the action cannot
///   affect), accepted with the probability of the reflex; then the successor's reflex is
///   drawn from a run of the unintervened step.
///
/// An action that no run among `max_tries` accepts is treated as never taken by the reflex
/// there: the model ends the episode with the lowest reward of the reward range, and counts it
/// ([`never_taken`](Self::never_taken)). Runs whose `observe!` evidence is not a probability
/// (a density above 1) cannot be accepted this way and are an error.
pub struct SampledPomdp<P: Spec, Sem> {
    bridge: Bridge<P>,
    min_reward: f64,
    max_reward: f64,
    max_tries: usize,
    never_taken: AtomicU64,
    /// An observation seen when the model was built: what a terminal step of a never-taken
    /// action reports (a terminal step's observation is meaningless).
    placeholder: Option<P::Obs>,
    _sem: PhantomData<Sem>,
}

/// A planner state for problem `P` under `Sem`.
type StateOf<P, Sem> = <Sem as Reading>::State<<P as Spec>::State, <P as Spec>::Action>;
/// A planner observation for problem `P` under `Sem`.
type ObsOf<P, Sem> = <Sem as Reading>::Obs<<P as Spec>::Obs, <P as Spec>::Action>;

impl<P: Spec, Sem: Semantics> SampledPomdp<P, Sem> {
    pub(crate) fn build(problem: &P) -> Result<Self> {
        let bridge = Bridge::new(problem)?;
        let Some((min_reward, max_reward)) = problem.given_reward_range() else {
            return Err(Error::InvalidConfig {
                param: "reward_range",
                reason: "a sampled model cannot list its rewards: give their range once with \
                         `.reward_range(min, max)` (the planners' trivial bounds use it)"
                    .into(),
            });
        };
        if let Some(o) = bridge.sites.observation {
            let g = bridge.sites.graph;
            let used = g.output_parents.contains(&o.name)
                || g.sites.iter().any(|s| s.parents.contains(&o.name));
            if used {
                return Err(Error::InvalidConfig {
                    param: "observation",
                    reason: format!(
                        "the observation site `{}` is used by the step (its value flows into \
                         another site or the successor): a sampled model weighs particles by \
                         its likelihood without changing the run, so nothing may depend on it",
                        o.name
                    ),
                });
            }
        }
        let mut model = SampledPomdp {
            bridge,
            min_reward,
            max_reward,
            max_tries: DEFAULT_MAX_TRIES,
            never_taken: AtomicU64::new(0),
            placeholder: None,
            _sem: PhantomData,
        };
        // Probe: every action from the first start state, so that a wrong type, a site never
        // visited or a model error shows now, not in the middle of a search.
        let s0 = &problem.initial()[0].0;
        for a in 0..model.bridge.num_actions() {
            let mut rng = stream(CAUSAL_PROBE, a as u64, 0);
            let q = Query::Set(model.bridge.action(a)?);
            if let Some((ran, _)) = survived(model.bridge.sample(s0, q, None, &mut rng))? {
                model.check_reward(s0, ran.reward, a)?;
                model.placeholder = model.placeholder.or(Some(ran.obs));
            }
        }
        Ok(model)
    }

    /// The number of runs a step tries before it treats the action as never taken (default
    /// [`DEFAULT_MAX_TRIES`]): an action whose reflex probability at a state is below about
    /// 1/`n` is then treated as never taken.
    ///
    /// # Errors
    /// [`Error::InvalidConfig`] for zero.
    pub fn with_max_tries(mut self, n: usize) -> Result<Self> {
        if n == 0 {
            return Err(Error::InvalidConfig {
                param: "max_tries",
                reason: "a sampled step needs at least one try".into(),
            });
        }
        self.max_tries = n;
        Ok(self)
    }

    /// The problem.
    pub fn problem(&self) -> &P {
        &self.bridge.problem
    }

    /// The sites on a back-door path from the action to the successor (from the SCM's static
    /// graph).
    pub fn confounders(&self) -> &[&'static str] {
        self.bridge.confounders()
    }

    /// How many steps so far found their action never taken (no accepted run among
    /// `max_tries`) and ended the episode with the lowest reward.
    pub fn never_taken(&self) -> u64 {
        self.never_taken.load(Ordering::Relaxed)
    }

    #[inline(always)]
    fn check_reward(&self, s: &P::State, r: f64, a: usize) -> Result<()> {
        if r >= self.min_reward && r <= self.max_reward {
            return Ok(());
        }
        self.bad_reward(s, r, a)
    }

    #[cold]
    fn bad_reward(&self, s: &P::State, r: f64, a: usize) -> Result<()> {
        let act = self
            .bridge
            .action(a)
            .map_or_else(|_| "?".to_string(), |x| format!("{x:?}"));
        if !r.is_finite() {
            return Err(Error::InvalidQuery(format!(
                "the step from {s:?} with action {a} ({act}) returned reward {r}: every reward \
                 must be a finite number; check the reward"
            )));
        }
        if r < self.min_reward || r > self.max_reward {
            return Err(Error::InvalidConfig {
                param: "reward_range",
                reason: format!(
                    "the step from {s:?} with action {a} ({act}) returned reward {r}, outside \
                     the declared range [{}, {}]: widen `.reward_range(min, max)`",
                    self.min_reward, self.max_reward
                ),
            });
        }
        Ok(())
    }

    /// A run of query `q` from `s` accepted with the probability of its evidence (the
    /// conditioned action, `observe!` sites): `None` when no run among `max_tries` is
    /// accepted.
    #[inline(always)]
    fn accepted(
        &self,
        s: &P::State,
        q: Query<P::Action>,
        obs_given: Option<P::Obs>,
        rng: &mut Stream,
    ) -> Result<Option<Outcome<P>>> {
        // `max_tries` ≥ 1 (`with_max_tries`); a run without evidence (an interventional step)
        // is accepted at the first.
        for _ in 0..self.max_tries {
            let Some((ran, ll)) = survived(self.bridge.sample(s, q, obs_given, rng))? else {
                continue;
            };
            if ll == 0.0 {
                return Ok(Some(ran));
            }
            if ll > 1e-12 {
                return Err(self.density_error(ll));
            }
            if rng.random::<f64>() < ll.exp() {
                return Ok(Some(ran));
            }
        }
        self.never_taken.fetch_add(1, Ordering::Relaxed);
        Ok(None)
    }

    #[cold]
    fn density_error(&self, ll: f64) -> Error {
        Error::InvalidQuery(format!(
            "a run of `{}` has evidence of likelihood {} > 1 (an `observe!` site with a \
             density): a sampled step accepts runs with the probability of their evidence, \
             which must be a probability; tabulate the model by importance sampling instead",
            self.bridge.sites.graph.model,
            ll.exp()
        ))
    }

    /// The weight of an observation on a run: its site's likelihood (scored in the run), or
    /// whether the computed observation equals it.
    #[inline]
    fn obs_weight(&self, ran: &Outcome<P>, obs: &P::Obs) -> f64 {
        if self.bridge.sites.observation.is_some() {
            ran.ll_obs.exp()
        } else if ran.obs == *obs {
            1.0
        } else {
            0.0
        }
    }

    /// The planner observation of a step that showed `z` and left the reflex `felt`.
    fn obs(&self, z: P::Obs, felt: Option<P::Action>) -> Result<ObsOf<P, Sem>> {
        Sem::obs(Some(z), felt)
            .ok_or_else(|| Error::InvalidQuery("the step produced no observation".into()))
    }

    /// A step from `x` with action `a`, and the likelihood of `scored` in it (1 when none is
    /// given).
    #[inline(always)]
    fn step_scoring(
        &self,
        x: &StateOf<P, Sem>,
        a: usize,
        scored: Option<&ObsOf<P, Sem>>,
        rng: &mut Stream,
    ) -> Result<Scored<StateOf<P, Sem>, ObsOf<P, Sem>>> {
        check_action(self, a)?;
        let s = Sem::base(x);
        let Some(q) = Sem::query(x, self.bridge.action(a)?) else {
            return Err(Error::InvalidQuery(format!(
                "the counterfactual state {s:?} has no reflex: only terminal states lack one"
            )));
        };
        let (z_given, felt_given) = scored.map_or((None, None), Sem::split);
        let given = self.bridge.sites.observation.and(z_given);
        let Some(ran) = self.accepted(s, q, given, rng)? else {
            // Never taken by the reflex here: no data, so the episode ends at the worst.
            let obs = Sem::obs(self.placeholder, None).ok_or_else(|| {
                Error::InvalidQuery(
                    "no run of the step from the first start state succeeded when the model \
                     was built, so there is no observation to report"
                        .into(),
                )
            })?;
            let step = Step {
                next: Sem::state(s.clone(), None),
                reward: self.min_reward,
                obs,
                terminal: true,
            };
            return Ok((step, 0.0));
        };
        self.check_reward(s, ran.reward, a)?;
        let felt = if Sem::FEELS && !ran.terminal {
            self.draw_reflex(&ran.next, rng)?
        } else {
            None
        };
        let mut like = match z_given {
            Some(z) => self.obs_weight(&ran, &z),
            // A reading was asked for and none was given: a step always shows one.
            None if scored.is_some() => 0.0,
            None => 1.0,
        };
        // The step's own reflex is part of its observation: a successor that felt another
        // reflex than the one given cannot have shown it (its state carries the reflex it
        // felt, so weighing it by the given one's probability would mix the two).
        if scored.is_some() && Sem::FEELS && !ran.terminal && felt != felt_given {
            like = 0.0;
        }
        let step = Step {
            obs: self.obs(ran.obs, felt)?,
            next: Sem::state(ran.next, felt),
            reward: ran.reward,
            terminal: ran.terminal,
        };
        Ok((step, like))
    }

    /// Draws the reflex felt at `s`: the action site's value in an accepted unintervened run.
    fn draw_reflex(&self, s: &P::State, rng: &mut Stream) -> Result<Option<P::Action>> {
        let ran = self.accepted(s, Query::Free, None, rng)?;
        Ok(ran.and_then(|r| r.reflex))
    }

    /// An unbiased estimate of P(A = r | s) (given the step's evidence, if it has
    /// `observe!` sites): P(A = r | its parents) of one run with the action conditioned on
    /// `r` when the run has no other evidence; otherwise whether the reflex of an accepted
    /// unintervened run is `r`.
    fn reflex_likelihood(&self, s: &P::State, r: P::Action, rng: &mut Stream) -> Result<f64> {
        match survived(self.bridge.sample(s, Query::Condition(r), None, &mut *rng))? {
            Some((ran, ll)) if ll == ran.ll_action => return Ok(ll.exp()),
            Some(_) | None => {}
        }
        Ok(if self.draw_reflex(s, rng)? == Some(r) {
            1.0
        } else {
            0.0
        })
    }
}

impl<P: Spec, Sem: Semantics> Pomdp for SampledPomdp<P, Sem> {
    type State = StateOf<P, Sem>;
    type Obs = ObsOf<P, Sem>;

    fn num_actions(&self) -> usize {
        self.bridge.num_actions()
    }

    fn discount(&self) -> f64 {
        self.bridge.problem.gamma()
    }

    #[inline]
    fn step(
        &self,
        x: &Self::State,
        a: usize,
        rng: &mut Stream,
    ) -> Result<Step<Self::State, Self::Obs>> {
        Ok(self.step_scoring(x, a, None, rng)?.0)
    }

    /// The step of [`step`](Pomdp::step) (the same draws), and the likelihood of `obs` in it:
    /// the observation site's density at the reading, and under counterfactual semantics
    /// whether the step's own felt reflex is the one `obs` reports (0 or 1: the successor
    /// carries the reflex it felt).
    fn scored_step(
        &self,
        x: &Self::State,
        a: usize,
        obs: Self::Obs,
        rng: &mut Stream,
    ) -> Result<(Step<Self::State, Self::Obs>, f64)> {
        self.step_scoring(x, a, Some(&obs), rng)
    }

    fn weighted_step(
        &self,
        x: &Self::State,
        a: usize,
        obs: Self::Obs,
        rng: &mut Stream,
    ) -> Result<Option<(Self::State, f64)>> {
        check_action(self, a)?;
        let act = self.bridge.action(a)?;
        let (z, felt) = Sem::split(&obs);
        let (Some(q), Some(z)) = (Sem::query(x, act), z) else {
            return Ok(None);
        };
        if Sem::FEELS && felt.is_none() {
            return Ok(None);
        }
        let given = self.bridge.sites.observation.map(|_| z);
        let Some(ran) = self.accepted(Sem::base(x), q, given, rng)? else {
            return Ok(None);
        };
        if ran.terminal {
            return Ok(None);
        }
        let mut w = self.obs_weight(&ran, &z);
        if let Some(r) = felt {
            w *= self.reflex_likelihood(&ran.next, r, rng)?;
        }
        Ok(Some((Sem::state(ran.next, felt), w)))
    }

    /// The start states; under counterfactual semantics each replicated to at least
    /// `REFLEX_DRAWS` (256) particles in all, every particle with a reflex drawn from an
    /// accepted run of the unintervened step (fixed streams): a sample of the start state and
    /// its reflex. A reflex rarer than about one in that many may be missing, and a world that
    /// starts with it leaves this belief depleted.
    fn initial_belief(&self) -> Vec<(Self::State, f64)> {
        let initial = self.bridge.problem.initial();
        if !Sem::FEELS {
            return initial
                .iter()
                .map(|(s, w)| (Sem::state(s.clone(), None), *w))
                .collect();
        }
        let initial: Vec<&(P::State, f64)> = initial.iter().filter(|(_, w)| *w > 0.0).collect();
        let copies = REFLEX_DRAWS.div_ceil(initial.len().max(1));
        let mut out = Vec::with_capacity(initial.len() * copies);
        for (i, (s, w)) in initial.into_iter().enumerate() {
            for k in 0..copies {
                let mut rng = stream(CAUSAL_REFLEXES, i as u64, k as u64);
                if let Ok(Some(r)) = self.draw_reflex(s, &mut rng) {
                    out.push((Sem::state(s.clone(), Some(r)), w / copies as f64));
                }
            }
        }
        out
    }

    /// A start state, then (under counterfactual semantics) its reflex from an accepted run of
    /// the unintervened step.
    fn initial_state(&self, rng: &mut Stream) -> Result<Self::State> {
        let state = draw_weighted(self.bridge.problem.initial(), rng)?;
        if !Sem::FEELS {
            return Ok(Sem::state(state, None));
        }
        let reflex = self.draw_reflex(&state, rng)?;
        if reflex.is_none() {
            return Err(Error::InvalidQuery(format!(
                "no run of the step from the start state {state:?} was accepted in {} tries, so \
                 it has no reflex to feel",
                self.max_tries
            )));
        }
        Ok(Sem::state(state, reflex))
    }

    fn initial_obs(&self, x: &Self::State) -> Option<Self::Obs> {
        Sem::initial_obs(x)
    }

    fn max_reward(&self) -> f64 {
        self.max_reward
    }

    /// The best worst action as far as a model whose rewards cannot be listed knows: any
    /// action, at the lowest reward of the given range.
    fn best_worst_action(&self) -> ValuedAction {
        ValuedAction {
            action: 0,
            value: self.min_reward,
        }
    }

    fn default_action(&self, states: &[Self::State], _rng: &mut Stream) -> Option<usize> {
        self.bridge.default_action(states.first().map(Sem::base))
    }

    fn legal(&self, x: &Self::State, a: usize) -> bool {
        self.bridge.legal(Sem::base(x), a)
    }

    fn state_upper_bound(&self, x: &Self::State) -> Option<f64> {
        self.bridge.upper_bound(Sem::base(x))
    }
}

impl<P: Spec, Sem: Semantics> std::fmt::Debug for SampledPomdp<P, Sem> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SampledPomdp")
            .field("model", &self.bridge.sites.graph.model)
            .field("semantics", &Sem::NAME)
            .field("actions", &self.bridge.num_actions())
            .field("reward_range", &(self.min_reward, self.max_reward))
            .field("max_tries", &self.max_tries)
            .finish()
    }
}
