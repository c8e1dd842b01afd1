//! One run of the step SCM under the bridge: the action site set (`do`), conditioned on, or left
//! to the reflex; the observation and reward sites captured (or, for a particle filter's
//! weight, the likelihood of a given observation scored); and the twin-world run of
//! counterfactual semantics, built by the effect system's one twin-world builder.
//!
//! The bridge's part of a run is one handler, [`StepHandler`], in front of whatever runs the
//! model: an inference runner (tabulation by enumeration or importance sampling) or the
//! effect system's [`Sampler`](crate::effects::Sampler) (a sampled step). It sets the action
//! the way every handler sets a site, through [`Msg::set_value`] (conditioned) and
//! [`Msg::intervene`] (`do`).

use crate::causal::core::Outcome;
use crate::causal::parts::{ObservationValue, cast};
use crate::causal::sites::Sites;
use crate::causal::step::Spec;
use crate::dist::Distribution;
use crate::effects::twin::{World, run_twin};
use crate::effects::{
    Addr, Graph, Handler, Model, ModelInfo, Msg, SiteInfo, ValueSource, VisitLog,
};
use crate::error::{Error, Result};
use crate::value::SiteValue;

/// Which run of the step SCM a query is: how it treats the action site.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Query<A> {
    /// `do(A = a)`: the model receives `a`; the site adds nothing to the weight.
    Set(A),
    /// `A = a` observed: the site's probability of `a` enters the weight.
    Condition(A),
    /// The reflex: the site draws (or is enumerated) as the SCM says; its value is captured.
    Free,
    /// The twin worlds of a counterfactual: the factual world with the reflex observed to be
    /// `felt` (its evidence enters the weight), the counterfactual world with `do(A = done)`
    /// and the factual values of the sites the action cannot affect.
    Twin {
        /// The reflex the agent felt.
        felt: A,
        /// The action it took.
        done: A,
    },
}

/// What the bridge does at the action site in one world.
#[derive(Clone, Copy, Debug)]
enum ActionMode<A> {
    Set(A),
    Condition(A),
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

/// The outcome of one run of the step.
#[derive(Clone, Debug)]
pub(crate) struct RunOutcome<S, Z, A> {
    pub(crate) next: S,
    /// The observation the run showed (when one was given to be weighed, `ll_obs` scores
    /// it).
    pub(crate) obs: Z,
    pub(crate) reward: f64,
    pub(crate) terminal: bool,
    /// The action site's value when it was left to the reflex.
    pub(crate) reflex: Option<A>,
    /// log P(A = a | its parents) when the action was conditioned on (in a twin-world run,
    /// that of the felt reflex in the factual world).
    pub(crate) ll_action: f64,
    /// log P(Z = z | its parents) when the observation was given.
    pub(crate) ll_obs: f64,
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

/// The step's own handlers set the action site (`step.intervene(..)` on it): the bridge could
/// not set the planner's action, and the reward and observation would be of another action.
#[cold]
#[inline(never)]
fn own_intervention(addr: Addr) -> Error {
    Error::InvalidConfig {
        param: "action",
        reason: format!(
            "the step intervenes on its own action site `{addr}`: the causal bridge sets the \
             action (do(A = a)) itself; drop the step's own intervention on it"
        ),
    }
}

/// The observation site's distribution scored a reading NaN or +∞ (a density without a
/// finite value there): no weight can be formed from it.
#[cold]
#[inline(never)]
fn bad_likelihood(addr: Addr, z: &dyn std::fmt::Debug, ll: f64) -> Error {
    Error::InvalidQuery(format!(
        "the observation site `{addr}` gives the reading {z:?} the log-likelihood {ll}: a \
         reading's likelihood must be finite; give the site a distribution with a finite \
         density there (a positive scale, not a point mass for a real-valued reading)"
    ))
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
    /// A site the bridge passes on untouched.
    Passed,
}

/// What one world's run tells the bridge: how the action is handled, and the values the
/// action, observation and reward sites took.
struct StepCapture<'a, A, Z> {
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

impl<'a, A, Z> StepCapture<'a, A, Z>
where
    A: SiteValue + Copy,
    Z: ObservationValue,
{
    #[inline(always)]
    fn new(sites: &'a Sites, mode: ActionMode<A>, obs_given: Option<Z>) -> Self {
        StepCapture {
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
            Role::Passed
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
            Role::Passed => return Ok(()),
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
            } else if !msg.intervene(v) {
                return Err(own_intervention(msg.addr));
            }
        }
        Ok(())
    }

    /// After the site is drawn (or scored): capture its value, or score a given observation.
    #[inline(always)]
    fn after<D: Distribution<f64>>(&mut self, msg: &Msg<'_, D, f64>, role: Role) -> Result<()> {
        match role {
            Role::Passed => Ok(()),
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
                let wrong = || {
                    wrong_type(
                        "the causal bridge (observation)",
                        msg.addr,
                        D::Value::TYPE_NAME,
                        expected,
                    )
                };
                self.obs = msg.received().and_then(Z::from_site);
                if self.obs.is_none() {
                    return Err(wrong());
                }
                if let Some(z) = &self.obs_given {
                    // A weight: the likelihood of the given observation at this run's
                    // parents. The run itself went on with the site drawn as usual (nothing
                    // in the step depends on it), so it stays a draw of the step.
                    let given = z.to_site::<D::Value>().ok_or_else(wrong)?;
                    self.ll_obs = msg.dist.log_prob(&given);
                    if self.ll_obs.is_nan() || self.ll_obs == f64::INFINITY {
                        return Err(bad_likelihood(msg.addr, z, self.ll_obs));
                    }
                }
                Ok(())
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

/// The bridge's handler: its part of a run in front of `next` (an inference runner or the
/// sampler).
struct StepHandler<'c, 'a, A, Z, H> {
    cap: &'c mut StepCapture<'a, A, Z>,
    next: H,
}

impl<A, Z, H> Handler<f64> for StepHandler<'_, '_, A, Z, H>
where
    A: SiteValue + Copy,
    Z: ObservationValue,
    H: Handler<f64>,
{
    #[inline(always)]
    fn sample<D: Distribution<f64>>(&mut self, msg: &mut Msg<'_, D, f64>) -> Result<()> {
        let role = self.cap.role(msg.addr.site);
        if role == Role::Passed {
            return self.next.sample(msg);
        }
        self.cap.before(msg, role)?;
        self.next.sample(msg)?;
        self.cap.after(msg, role)
    }
}

/// One world of a twin-world run: the step's model with the bridge's handler in front.
struct StepWorld<'m, 'c, 'a, M, A, Z> {
    model: &'m M,
    cap: &'c mut StepCapture<'a, A, Z>,
}

impl<M, A, Z> World<f64> for StepWorld<'_, '_, '_, M, A, Z>
where
    M: Model<f64>,
    A: SiteValue + Copy,
    Z: ObservationValue,
{
    type Output = M::Output;

    #[inline(always)]
    fn run<H: Handler<f64>>(&mut self, log: VisitLog<'_>, next: H) -> Result<M::Output> {
        let mut h = StepHandler {
            cap: &mut *self.cap,
            next,
        };
        let out = self.model.run_in(log, &mut h)?;
        // Every site the bridge needs, in each world, before the next world runs.
        self.cap.check_visits()?;
        Ok(out)
    }
}

/// The outcome of a run to `next` whose bridge sites `cap` captured.
#[inline(always)]
fn finish<P: Spec>(
    problem: &P,
    s: &P::State,
    next: P::State,
    cap: &StepCapture<'_, P::Action, P::Obs>,
) -> Result<Outcome<P>> {
    cap.check_visits()?;
    let Some(a) = cap.mode.given().or(cap.reflex) else {
        return Err(Error::InvalidQuery(format!(
            "the action site `{}` produced no value",
            cap.sites.action.name
        )));
    };
    let reward = problem.reward(s, a, &next, cap.reward).ok_or_else(|| {
        Error::InvalidQuery("the reward site produced no value in this run".into())
    })?;
    let terminal = problem.is_terminal(&next);
    let obs = problem.observation(s, a, &next, cap.obs).ok_or_else(|| {
        Error::InvalidQuery("the observation site produced no value in this run".into())
    })?;
    Ok(RunOutcome {
        next,
        obs,
        reward,
        terminal,
        reflex: cap.reflex,
        ll_action: cap.ll_action,
        ll_obs: cap.ll_obs,
    })
}

/// Runs query `q` of the step from `s` once through `handler`, scoring `obs_given` (if any)
/// at the observation site instead of capturing the observation. A twin-world query runs
/// both worlds through `handler` (the factual one hidden from its records).
#[inline(always)]
pub(crate) fn run_query<P: Spec, H: Handler<f64>>(
    problem: &P,
    sites: &Sites,
    s: &P::State,
    q: Query<P::Action>,
    obs_given: Option<P::Obs>,
    handler: &mut H,
) -> Result<Outcome<P>> {
    let model = problem.model(s);
    let mode = match q {
        Query::Set(a) => ActionMode::Set(a),
        Query::Condition(a) => ActionMode::Condition(a),
        Query::Free => ActionMode::Free,
        Query::Twin { felt, done } => {
            let mut factual_cap =
                StepCapture::<P::Action, P::Obs>::new(sites, ActionMode::Condition(felt), None);
            let mut cap = StepCapture::new(sites, ActionMode::Set(done), obs_given);
            let next = run_twin(
                &sites.exogenous,
                VisitLog::none(),
                handler,
                &mut StepWorld {
                    model: &model,
                    cap: &mut factual_cap,
                },
                &mut StepWorld {
                    model: &model,
                    cap: &mut cap,
                },
            )?;
            let mut out = finish(problem, s, next, &cap)?;
            out.ll_action = factual_cap.ll_action;
            return Ok(out);
        }
    };
    let mut cap = StepCapture::new(sites, mode, obs_given);
    let next = model.run(&mut StepHandler {
        cap: &mut cap,
        next: handler,
    })?;
    finish(problem, s, next, &cap)
}

/// A step query as a model, for the inference runners (tabulation): its output is the
/// successor, the observation and the reward.
pub(crate) struct StepModel<'a, P: Spec> {
    pub(crate) problem: &'a P,
    pub(crate) sites: &'a Sites,
    pub(crate) s: &'a P::State,
    pub(crate) query: Query<P::Action>,
}

/// One tabulated outcome: successor, observation, reward.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct TableOutcome<S, Z> {
    pub(crate) next: S,
    pub(crate) obs: Z,
    pub(crate) reward: f64,
}

impl<P: Spec> ModelInfo for StepModel<'_, P> {
    fn graph(&self) -> &'static Graph {
        self.sites.graph
    }
}

impl<P: Spec> Model<f64> for StepModel<'_, P> {
    type Output = TableOutcome<P::State, P::Obs>;

    fn run<H: Handler<f64>>(&self, handler: &mut H) -> Result<Self::Output> {
        let ran = run_query(self.problem, self.sites, self.s, self.query, None, handler)?;
        Ok(TableOutcome {
            next: ran.next,
            obs: ran.obs,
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
