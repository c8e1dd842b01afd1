//! The sites of the step the bridge handles, resolved against its static graph once, when a
//! model is built, with every check of the problem's description (discount, actions, initial
//! belief, reward range, site names and roles).

use crate::causal::step::Spec;
use crate::effects::{Graph, ModelInfo, SiteInfo, SiteKind};
use crate::error::{Error, Result};
use crate::value::SiteValue;

/// The sites of the step that the bridge handles, resolved against its static graph.
#[derive(Debug, Clone)]
pub(crate) struct Sites {
    /// The action site.
    pub(crate) action: &'static SiteInfo,
    /// The observation site, if the observation is a site.
    pub(crate) observation: Option<&'static SiteInfo>,
    /// The reward site, if the reward is a site.
    pub(crate) reward: Option<&'static SiteInfo>,
    /// The sites the two worlds of a counterfactual share (by default, those the action cannot
    /// affect).
    pub(crate) exogenous: Vec<&'static SiteInfo>,
    /// The sites on a back-door path from the action to the successor, the observation or
    /// the reward.
    pub(crate) confounders: Vec<&'static str>,
    /// The step's graph.
    pub(crate) graph: &'static Graph,
}

/// Validates the problem and resolves its sites against the step's graph.
///
/// # Errors
/// [`Error::InvalidConfig`] for a discount outside (0, 1), an action type without a fixed
/// number of values, an empty or invalid initial belief, or a reward range that is not
/// finite and ordered; [`Error::UnknownSite`] for a name the step does not have or that
/// cannot be used (an indexed site, an `observe!` site as the action).
pub(crate) fn resolve<P: Spec>(problem: &P) -> Result<Sites> {
    let gamma = problem.gamma();
    if !(gamma > 0.0 && gamma < 1.0) {
        return Err(Error::InvalidConfig {
            param: "discount",
            reason: if gamma.is_nan() {
                "no discount given: set it once with `.discount(γ)`, 0 < γ < 1".into()
            } else {
                format!("γ must lie strictly between 0 and 1, got {gamma}")
            },
        });
    }
    let n = problem.num_actions();
    if n == 0 || n > u32::MAX as usize {
        return Err(Error::InvalidConfig {
            param: "action",
            reason: format!(
                "the action type `{}` must have a fixed, positive number of values (a \
                 `#[derive(Category)]` enum)",
                P::Action::TYPE_NAME
            ),
        });
    }
    let initial = problem.initial();
    if initial.is_empty() {
        return Err(Error::InvalidConfig {
            param: "initial_belief",
            reason: "the initial belief is empty: give weighted start states with \
                     `.initial_belief([(s, 1.0)])`"
                .into(),
        });
    }
    if let Some((s, w)) = initial.iter().find(|(_, w)| !(w.is_finite() && *w >= 0.0)) {
        return Err(Error::InvalidConfig {
            param: "initial_belief",
            reason: format!("state {s:?} has weight {w}; weights must be finite and ≥ 0"),
        });
    }
    let total: f64 = initial.iter().map(|(_, w)| w).sum();
    if total.is_nan() || total <= 0.0 {
        return Err(Error::InvalidConfig {
            param: "initial_belief",
            reason: "every weight of the initial belief is zero".into(),
        });
    }
    if let Some((s, _)) = initial
        .iter()
        .find(|(s, w)| *w > 0.0 && problem.is_terminal(s))
    {
        return Err(Error::InvalidConfig {
            param: "initial_belief",
            reason: format!("the start state {s:?} is terminal: an episode could not start"),
        });
    }
    if let Some((lo, hi)) = problem.given_reward_range()
        && !(lo.is_finite() && hi.is_finite() && lo <= hi)
    {
        return Err(Error::InvalidConfig {
            param: "reward_range",
            reason: format!("the reward range must be finite with min ≤ max, got [{lo}, {hi}]"),
        });
    }
    let graph = problem.model(&initial[0].0).graph();
    let site = |role: &'static str, name: &str| -> Result<&'static SiteInfo> {
        let info = graph
            .site(name)
            .ok_or_else(|| graph.unknown_site(role, name))?;
        if info.indexed {
            return Err(Error::UnknownSite {
                handler: role,
                site: name.to_string(),
                model: graph.model,
                hint: "; it is an indexed site (in a loop): the bridge needs a site \
                       visited once per step"
                    .into(),
            });
        }
        Ok(info)
    };
    let action = site("causal problem (action)", problem.action_site())?;
    if action.kind == SiteKind::Observe {
        return Err(Error::UnknownSite {
            handler: "causal problem (action)",
            site: action.name.to_string(),
            model: graph.model,
            hint: "; it is an `observe!` site: the action must be a `sample!` site (the \
                   agent's reflex)"
                .into(),
        });
    }
    let observation = problem
        .observation_site()
        .map(|n| site("causal problem (observation)", n))
        .transpose()?;
    let reward = problem
        .reward_site()
        .map(|n| site("causal problem (reward)", n))
        .transpose()?;
    for (role, other) in [("observation", observation), ("reward", reward)] {
        if other.is_some_and(|o| std::ptr::eq(o, action)) {
            return Err(Error::InvalidConfig {
                param: if role == "observation" {
                    "observation"
                } else {
                    "reward_site"
                },
                reason: format!(
                    "site `{}` cannot be both the action and the {role}: give the {role} \
                     its own site (or compute it with a closure)",
                    action.name
                ),
            });
        }
    }
    if let (Some(o), Some(r)) = (observation, reward)
        && std::ptr::eq(o, r)
    {
        return Err(Error::InvalidConfig {
            param: "reward_site",
            reason: format!(
                "site `{}` cannot be both the observation and the reward",
                o.name
            ),
        });
    }
    // The action causes the step's outcome: a reflex that reads the step's own sensor or
    // reward (drawn after them, from them) would be caused by the outcome instead.
    for (role, other) in [("observation", observation), ("reward", reward)] {
        if let Some(o) = other
            && graph.is_ancestor(o.name, action.name)
        {
            return Err(Error::InvalidConfig {
                param: "action",
                reason: format!(
                    "the action site `{}` depends on the {role} site `{}` of the same step (its \
                     distribution reads it): the action must come before the outcome it causes; \
                     read last step's {role} from the state instead",
                    action.name, o.name
                ),
            });
        }
    }
    // What the two worlds of a counterfactual share: every site the action cannot affect
    // (the factual values of the action's non-descendants are the counterfactual world's
    // too), unless the user names them.
    let downstream = |s: &SiteInfo| s.name == action.name || graph.is_ancestor(action.name, s.name);
    let exogenous = match problem.given_exogenous() {
        Some(names) => names
            .iter()
            .map(|n| {
                let site = graph
                    .site(n)
                    .ok_or_else(|| graph.unknown_site("causal problem (exogenous)", n))?;
                if downstream(site) {
                    return Err(Error::InvalidConfig {
                        param: "exogenous",
                        reason: format!(
                            "site `{n}` is the action or depends on it, so the two worlds \
                             of a counterfactual cannot share it: list only sites the \
                             action `{}` cannot affect",
                            action.name
                        ),
                    });
                }
                Ok(site)
            })
            .collect::<Result<Vec<_>>>()?,
        None => graph.sites.iter().filter(|s| !downstream(s)).collect(),
    };
    let targets: Vec<&str> = observation
        .iter()
        .chain(reward.iter())
        .map(|s| s.name)
        .collect();
    Ok(Sites {
        action,
        observation,
        reward,
        exogenous,
        confounders: graph.back_door(action.name, &targets),
        graph,
    })
}
