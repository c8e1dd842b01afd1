//! One run of the step SCM under the bridge: the action site set, conditioned on or left to
//! the reflex; the observation and reward sites captured (or, for a particle filter's weight,
//! the likelihood of a given observation scored); the twin-world run of counterfactual
//! semantics.
//!
//! Two handlers share the bridge's part ([`Captured`]): [`StepHandler`] passes each site on
//! to an inference runner (tabulation by enumeration or importance sampling), [`StepSampler`]
//! is itself the base runner of a sampled step, so that a step runs the model through one
//! statically dispatched handler.

use std::any::Any;

use smallvec::SmallVec;

use crate::causal::problem::{CausalStep, Sites};
use crate::dist::Distribution;
use crate::effects::DEFAULT_MAX_SITES;
use crate::effects::base::{SiteCount, score_given};
use crate::effects::{
    Addr, BlockHandler, Graph, Handler, Hide, Model, ModelInfo, Msg, SiteInfo, ValueSource,
};
use crate::error::{Error, Result};
use crate::infer::counterfactual::{Abduct, Predict};
use crate::value::{SiteValue, Value};

/// What the bridge does at the action site.
#[derive(Clone, Copy, Debug)]
pub(crate) enum ActionMode<A> {
    /// `do(A = a)`: the model receives `a`; the site adds nothing to the weight.
    Set(A),
    /// `A = a` observed: the site's probability of `a` enters the weight.
    Condition(A),
    /// The reflex: the site draws (or is enumerated) as the SCM says; its value is captured.
    Free,
}

impl<A: Copy> ActionMode<A> {
    fn given(self) -> Option<A> {
        match self {
            ActionMode::Set(a) | ActionMode::Condition(a) => Some(a),
            ActionMode::Free => None,
        }
    }
}

/// A value of type `T` as a value of type `V`, when they are the same type (the check is a
/// constant after monomorphisation).
#[inline(always)]
fn cast<T: 'static, V: Clone + 'static>(t: &T) -> Option<V> {
    (t as &dyn Any).downcast_ref::<V>().cloned()
}

#[cold]
#[inline(never)]
fn wrong_type(role: &'static str, addr: Addr, expected: &'static str, got: &'static str) -> Error {
    Error::WrongType {
        handler: role,
        site: addr.to_string(),
        expected,
        got,
    }
}

#[cold]
#[inline(never)]
fn duplicate(addr: Addr) -> Error {
    Error::DuplicateAddress {
        site: addr.to_string(),
    }
}

/// A type's name without its module path when it has no generic parameters (`Act`, not
/// `my_crate::model::Act`), as the site types' own names are written in errors; the full name
/// otherwise.
fn short_type_name(full: &'static str) -> &'static str {
    if full.contains('<') {
        return full;
    }
    full.rsplit("::").next().unwrap_or(full)
}

/// Which of the bridge's sites a message is.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Role {
    Action,
    Observation,
    Reward,
    Other,
}

/// What a run of the step tells the bridge: how the action is handled, and the values the
/// action, observation and reward sites took.
pub(crate) struct Captured<'a, A, Z> {
    sites: &'a Sites,
    /// The sites' addresses, copied out of `sites` for the per-site comparisons.
    action_site: *const SiteInfo,
    obs_site: *const SiteInfo,
    reward_site: *const SiteInfo,
    mode: ActionMode<A>,
    obs_given: Option<Z>,
    action_seen: bool,
    obs_seen: bool,
    reward_seen: bool,
    reflex: Option<A>,
    obs: Option<Z>,
    reward: Option<f64>,
    ll_action: f64,
    ll_obs: f64,
}

impl<'a, A, Z> Captured<'a, A, Z>
where
    A: SiteValue + Copy,
    Z: Copy + 'static,
{
    #[inline(always)]
    fn new(sites: &'a Sites, mode: ActionMode<A>, obs_given: Option<Z>) -> Self {
        Captured {
            sites,
            action_site: sites.action,
            obs_site: sites
                .observation
                .map_or(std::ptr::null(), |o| o as *const SiteInfo),
            reward_site: sites
                .reward
                .map_or(std::ptr::null(), |r| r as *const SiteInfo),
            mode,
            obs_given,
            action_seen: false,
            obs_seen: false,
            reward_seen: false,
            reflex: None,
            obs: None,
            reward: None,
            ll_action: 0.0,
            ll_obs: 0.0,
        }
    }

    /// Which of the bridge's sites `site` is.
    #[inline(always)]
    fn role(&self, site: &'static SiteInfo) -> Role {
        let site: *const SiteInfo = site;
        if site == self.action_site {
            Role::Action
        } else if site == self.obs_site {
            Role::Observation
        } else if site == self.reward_site {
            Role::Reward
        } else {
            Role::Other
        }
    }

    /// Before one of the bridge's sites is drawn: the duplicate check, and for the action site
    /// the value set or conditioned on.
    #[inline(always)]
    fn before<D: Distribution<f64>>(
        &mut self,
        msg: &mut Msg<'_, D, f64>,
        role: Role,
    ) -> Result<()> {
        let seen = match role {
            Role::Action => &mut self.action_seen,
            Role::Observation => &mut self.obs_seen,
            Role::Reward => &mut self.reward_seen,
            Role::Other => return Ok(()),
        };
        if *seen {
            return Err(duplicate(msg.addr));
        }
        *seen = true;
        if role == Role::Action
            && let Some(a) = self.mode.given()
        {
            let Some(v) = cast::<A, D::Value>(&a) else {
                return Err(wrong_type(
                    "the causal bridge (action)",
                    msg.addr,
                    D::Value::TYPE_NAME,
                    A::TYPE_NAME,
                ));
            };
            if let ActionMode::Condition(_) = self.mode {
                msg.set_value(v, ValueSource::Evidence);
            } else {
                // `do`: set, whatever a handler outside (the counterfactual's prediction) set.
                msg.intervention = Some(v);
            }
        }
        Ok(())
    }

    /// After the site is drawn (or scored): capture its value, or score a given observation.
    #[inline(always)]
    fn after<D: Distribution<f64>>(&mut self, msg: &Msg<'_, D, f64>, role: Role) -> Result<()> {
        match role {
            Role::Other => Ok(()),
            Role::Action => match self.mode {
                ActionMode::Condition(_) => {
                    self.ll_action = msg.log_prob;
                    Ok(())
                }
                ActionMode::Set(_) => Ok(()),
                ActionMode::Free => {
                    self.reflex = msg.received().and_then(cast::<D::Value, A>);
                    match self.reflex {
                        Some(_) => Ok(()),
                        None => Err(wrong_type(
                            "the causal bridge (action)",
                            msg.addr,
                            D::Value::TYPE_NAME,
                            A::TYPE_NAME,
                        )),
                    }
                }
            },
            Role::Observation => {
                let expected = short_type_name(std::any::type_name::<Z>());
                if let Some(z) = &self.obs_given {
                    // A particle filter's weight: the likelihood of the given observation at
                    // this run's parents. The run itself went on with the site drawn as usual
                    // (nothing in the step depends on it), so it stays a draw of the step.
                    let Some(v) = cast::<Z, D::Value>(z) else {
                        return Err(wrong_type(
                            "the causal bridge (observation)",
                            msg.addr,
                            D::Value::TYPE_NAME,
                            expected,
                        ));
                    };
                    self.ll_obs = msg.dist.log_prob(&v);
                    return Ok(());
                }
                self.obs = msg.received().and_then(cast::<D::Value, Z>);
                match self.obs {
                    Some(_) => Ok(()),
                    None => Err(wrong_type(
                        "the causal bridge (observation)",
                        msg.addr,
                        D::Value::TYPE_NAME,
                        expected,
                    )),
                }
            }
            Role::Reward => {
                self.reward = msg.received().and_then(cast::<D::Value, f64>);
                match self.reward {
                    Some(_) => Ok(()),
                    None => Err(wrong_type(
                        "the causal bridge (reward)",
                        msg.addr,
                        D::Value::TYPE_NAME,
                        "f64",
                    )),
                }
            }
        }
    }

    /// Errors unless every site the bridge needs was visited.
    #[inline(always)]
    fn check_visits(&self) -> Result<()> {
        if self.action_seen
            && (self.obs_seen || self.sites.observation.is_none())
            && (self.reward_seen || self.sites.reward.is_none())
        {
            return Ok(());
        }
        self.missing_visit()
    }

    #[cold]
    fn missing_visit(&self) -> Result<()> {
        let missing = |site: &'static SiteInfo, what: &str| Error::SiteNotVisited {
            handler: "causal problem",
            site: format!("{} ({what})", site.name),
            model: self.sites.graph.model,
            visited: self.sites.graph.site_names().collect::<Vec<_>>().join(", "),
        };
        if !self.action_seen {
            return Err(missing(self.sites.action, "the action site"));
        }
        if let Some(o) = self.sites.observation
            && !self.obs_seen
        {
            return Err(missing(
                o,
                "the observation site: visit it in every run of the step",
            ));
        }
        if let Some(r) = self.sites.reward
            && !self.reward_seen
        {
            return Err(missing(
                r,
                "the reward site: visit it in every run of the step",
            ));
        }
        Ok(())
    }
}

/// The bridge's handler in front of an inference runner (tabulation).
pub(crate) struct StepHandler<'a, A, Z, H> {
    cap: Captured<'a, A, Z>,
    next: H,
}

impl<A, Z, H> Handler<f64> for StepHandler<'_, A, Z, H>
where
    A: SiteValue + Copy,
    Z: Copy + 'static,
    H: Handler<f64>,
{
    #[inline(always)]
    fn sample<D: Distribution<f64>>(&mut self, msg: &mut Msg<'_, D, f64>) -> Result<()> {
        let role = self.cap.role(msg.addr.site);
        if role == Role::Other {
            return self.next.sample(msg);
        }
        self.cap.before(msg, role)?;
        self.next.sample(msg)?;
        self.cap.after(msg, role)
    }
}

/// The sampled bridge's base runner: the bridge's part and a sampler in one handler.
///
/// Evidence — the conditioned action and the model's own `observe!` sites — is scored into
/// `ll`; an evidence value of probability zero ends the run, pruned
/// ([`Error::is_pruned`](crate::Error::is_pruned)). A site a handler outside intervened on (the
/// counterfactual's prediction, or `do` on the action) is not drawn.
pub(crate) struct StepSampler<'a, A, Z, G> {
    cap: Captured<'a, A, Z>,
    rng: G,
    /// Σ log-prob of the evidence of this run.
    ll: f64,
    /// Sites visited in this run (capped as in every base runner).
    visited: SiteCount,
}

impl<A, Z, G> Handler<f64> for StepSampler<'_, A, Z, G>
where
    A: SiteValue + Copy,
    Z: Copy + 'static,
    G: rand::Rng,
{
    #[inline(always)]
    fn sample<D: Distribution<f64>>(&mut self, msg: &mut Msg<'_, D, f64>) -> Result<()> {
        let role = self.cap.role(msg.addr.site);
        if role == Role::Other {
            return self.draw(msg);
        }
        self.cap.before(msg, role)?;
        self.draw(msg)?;
        self.cap.after(msg, role)
    }
}

impl<A, Z, G: rand::Rng> StepSampler<'_, A, Z, G> {
    /// Scores evidence, or draws a value unless one is set.
    #[inline(always)]
    fn draw<D: Distribution<f64>>(&mut self, msg: &mut Msg<'_, D, f64>) -> Result<()> {
        self.visited.visit(&msg.addr)?;
        if msg.is_observed() && msg.value.is_some() {
            // The base runners' scoring: zero probability prunes, +∞ or NaN is an error.
            let mut zero_site = None;
            self.ll += score_given(msg, &mut zero_site)?;
        } else if msg.value.is_none() && msg.intervention.is_none() {
            msg.set_value(msg.dist.sample(&mut self.rng), ValueSource::PriorDraw);
        }
        Ok(())
    }
}

/// The result of one run of the step.
#[derive(Clone, Debug)]
pub(crate) struct Ran<S, Z, A> {
    pub(crate) next: S,
    /// The observation (`None` when it was given, to be weighed).
    pub(crate) obs: Option<Z>,
    pub(crate) reward: f64,
    pub(crate) terminal: bool,
    /// The action site's value when it was left to the reflex.
    pub(crate) reflex: Option<A>,
    /// log P(A = a | its parents) when the action was conditioned on.
    pub(crate) ll_action: f64,
    /// log P(Z = z | its parents) when the observation was given.
    pub(crate) ll_obs: f64,
}

type RanOf<P> = Ran<<P as CausalStep>::State, <P as CausalStep>::Obs, <P as CausalStep>::Action>;

#[inline(always)]
fn finish<P: CausalStep>(
    problem: &P,
    s: &P::State,
    next: P::State,
    h: &Captured<'_, P::Action, P::Obs>,
) -> Result<RanOf<P>> {
    h.check_visits()?;
    let Some(a) = h.mode.given().or(h.reflex) else {
        return Err(Error::InvalidQuery(format!(
            "the action site `{}` produced no value",
            h.sites.action.name
        )));
    };
    let reward = problem.reward(s, a, &next, h.reward).ok_or_else(|| {
        Error::InvalidQuery("the reward site produced no value in this run".into())
    })?;
    let terminal = problem.is_terminal(&next);
    let obs = if h.obs_given.is_some() {
        None
    } else {
        Some(problem.observation(s, a, &next, h.obs).ok_or_else(|| {
            Error::InvalidQuery("the observation site produced no value in this run".into())
        })?)
    };
    Ok(Ran {
        next,
        obs,
        reward,
        terminal,
        reflex: h.reflex,
        ll_action: h.ll_action,
        ll_obs: h.ll_obs,
    })
}

/// Runs the step from `s` once through `handler` (an inference runner).
#[inline(always)]
pub(crate) fn run_step<P: CausalStep, H: Handler<f64>>(
    problem: &P,
    sites: &Sites,
    s: &P::State,
    mode: ActionMode<P::Action>,
    handler: &mut H,
) -> Result<RanOf<P>> {
    let model = problem.model(s);
    let mut h = StepHandler {
        cap: Captured::new(sites, mode, None),
        next: handler,
    };
    let next = model.run(&mut h)?;
    finish(problem, s, next, &h.cap)
}

/// The twin-world run of counterfactual semantics from `s`, through `handler` (an inference
/// runner): the factual world with the reflex observed to be `intent` (abduction; its
/// evidence enters the weight), then the counterfactual world with `do(A = action)` and the
/// factual exogenous values (action and prediction). The outcome is the counterfactual
/// world's.
pub(crate) fn run_twin<P: CausalStep, H: Handler<f64>>(
    problem: &P,
    sites: &Sites,
    s: &P::State,
    intent: P::Action,
    action: P::Action,
    handler: &mut H,
) -> Result<RanOf<P>> {
    let model = problem.model(s);
    let mut values: SmallVec<[(Addr, Value); 8]> = SmallVec::new();
    {
        // The factual world: scored, but hidden from the handlers outside.
        let hide = Hide::All;
        let block = BlockHandler::new(&hide, &mut *handler);
        let abduct = Abduct {
            exogenous: &sites.exogenous,
            values: &mut values,
            next: block,
        };
        let mut h = StepHandler {
            cap: Captured::<P::Action, P::Obs>::new(sites, ActionMode::Condition(intent), None),
            next: abduct,
        };
        model.run(&mut h)?;
        h.cap.check_visits()?;
    }
    let predict = Predict {
        values: &values,
        next: &mut *handler,
    };
    let mut h = StepHandler {
        cap: Captured::new(sites, ActionMode::Set(action), None),
        next: predict,
    };
    let next = model.run(&mut h)?;
    finish(problem, s, next, &h.cap)
}

/// Samples the step from `s` once with `rng`: the outcome and the log-probability of its
/// evidence (the conditioned action, `observe!` sites).
#[inline(always)]
pub(crate) fn sample_step<P: CausalStep, G: rand::Rng>(
    problem: &P,
    sites: &Sites,
    s: &P::State,
    mode: ActionMode<P::Action>,
    obs_given: Option<P::Obs>,
    rng: G,
) -> Result<(RanOf<P>, f64)> {
    let model = problem.model(s);
    let mut h = StepSampler {
        cap: Captured::new(sites, mode, obs_given),
        rng,
        ll: 0.0,
        visited: SiteCount::new(DEFAULT_MAX_SITES),
    };
    let next = model.run(&mut h)?;
    h.visited.check()?;
    Ok((finish(problem, s, next, &h.cap)?, h.ll))
}

/// The twin-world run of [`run_twin`], sampled with `rng`: the counterfactual world's outcome
/// (its `ll_action` the log-probability of the felt reflex in the factual world), and the
/// log-probability of the evidence of both worlds.
pub(crate) fn sample_twin<P: CausalStep, G: rand::Rng>(
    problem: &P,
    sites: &Sites,
    s: &P::State,
    intent: P::Action,
    action: P::Action,
    obs_given: Option<P::Obs>,
    mut rng: G,
) -> Result<(RanOf<P>, f64)> {
    let model = problem.model(s);
    let mut values: SmallVec<[(Addr, Value); 8]> = SmallVec::new();
    let (ll_intent, ll_factual) = {
        let mut base = StepSampler {
            cap: Captured::<P::Action, P::Obs>::new(sites, ActionMode::Condition(intent), None),
            rng: &mut rng,
            ll: 0.0,
            visited: SiteCount::new(DEFAULT_MAX_SITES),
        };
        let mut abduct = Abduct {
            exogenous: &sites.exogenous,
            values: &mut values,
            next: &mut base,
        };
        model.run(&mut abduct)?;
        base.visited.check()?;
        base.cap.check_visits()?;
        (base.cap.ll_action, base.ll)
    };
    let mut base = StepSampler {
        cap: Captured::new(sites, ActionMode::Set(action), obs_given),
        rng: &mut rng,
        ll: 0.0,
        visited: SiteCount::new(DEFAULT_MAX_SITES),
    };
    let mut predict = Predict {
        values: &values,
        next: &mut base,
    };
    let next = model.run(&mut predict)?;
    base.visited.check()?;
    let ll = ll_factual + base.ll;
    let mut ran = finish(problem, s, next, &base.cap)?;
    ran.ll_action = ll_intent;
    Ok((ran, ll))
}

/// A step query as a model, for the inference runners (tabulation): its output is the
/// successor, the observation and the reward.
pub(crate) struct StepModel<'a, P: CausalStep> {
    pub(crate) problem: &'a P,
    pub(crate) sites: &'a Sites,
    pub(crate) s: &'a P::State,
    pub(crate) query: StepQuery<P::Action>,
}

/// Which run a [`StepModel`] is.
#[derive(Clone, Copy, Debug)]
pub(crate) enum StepQuery<A> {
    /// One world, the action handled as given.
    Plain(ActionMode<A>),
    /// The twin worlds of a counterfactual: reflex felt, action done.
    Twin {
        /// The reflex the agent felt.
        intent: A,
        /// The action it took.
        action: A,
    },
}

/// One tabulated outcome: successor, observation, reward.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct StepOutcome<S, Z> {
    pub(crate) next: S,
    pub(crate) obs: Z,
    pub(crate) reward: f64,
}

impl<P: CausalStep> ModelInfo for StepModel<'_, P> {
    fn graph(&self) -> &'static Graph {
        self.sites.graph
    }
}

impl<P: CausalStep> Model<f64> for StepModel<'_, P> {
    type Output = StepOutcome<P::State, P::Obs>;

    fn run<H: Handler<f64>>(&self, handler: &mut H) -> Result<Self::Output> {
        let ran = match self.query {
            StepQuery::Plain(mode) => run_step(self.problem, self.sites, self.s, mode, handler)?,
            StepQuery::Twin { intent, action } => {
                run_twin(self.problem, self.sites, self.s, intent, action, handler)?
            }
        };
        let obs = ran
            .obs
            .ok_or_else(|| Error::InvalidQuery("the step produced no observation".into()))?;
        Ok(StepOutcome {
            next: ran.next,
            obs,
            reward: ran.reward,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::short_type_name;

    #[test]
    fn type_names_lose_their_module_path_unless_generic() {
        assert_eq!(short_type_name("my_crate::model::Act"), "Act");
        assert_eq!(short_type_name("u8"), "u8");
        let generic = "core::option::Option<my_crate::Act>";
        assert_eq!(short_type_name(generic), generic);
    }
}
