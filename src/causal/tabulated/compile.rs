//! The SCM → table compiler: every (state, felt reflex, action) query of the step, by exact
//! enumeration or importance sampling, aggregated by (successor, observation) into one row of
//! the table.

use std::fmt::Debug;
use std::hash::Hash;

use ahash::AHashMap;

use crate::causal::core::Bridge;
use crate::causal::run::{Query, StepModel, TableOutcome};
use crate::causal::semantics::Semantics;
use crate::causal::step::Spec;
use crate::causal::tabulated::{Inference, NeverTaken};
use crate::error::{Error, Result};
use crate::infer::{EnumerateOptions, ImportanceOptions, Record, enumerate_with, importance_with};
use crate::pomdp::{Rows, StateIndex};

/// A query's outcomes: (outcome, probability).
type Dist<S, Z> = Vec<(TableOutcome<S, Z>, f64)>;

/// What the compiler produces: the rows, one per (state, felt slot, action), and what it found
/// on the way.
pub(crate) struct Compiled<S, Z, A> {
    pub(crate) rows: Rows<S, Z>,
    /// Counterfactual semantics: per state, the cumulative distribution of the reflex.
    pub(crate) reflex_cum: Vec<f64>,
    pub(crate) never_taken: Vec<NeverTaken<S, A>>,
    pub(crate) queries: usize,
    /// The smallest and largest reward of any path of any query (before averaging).
    pub(crate) path_rewards: (f64, f64),
}

/// Checks the states to tabulate, indexes them, and validates the initial belief against them.
///
/// # Errors
/// [`Error::InvalidConfig`] for no states, too many, or a start state outside them.
pub(crate) fn index_states<P: Spec>(
    problem: &P,
    states: impl IntoIterator<Item = P::State>,
) -> Result<StateIndex<P::State>>
where
    P::State: Eq + Hash,
{
    let index = StateIndex::new(states);
    if index.len() == 0 {
        return Err(Error::InvalidConfig {
            param: "states",
            reason: "`tabulate` was given no states to plan over".into(),
        });
    }
    if index.len() > (u32::MAX / 2) as usize {
        return Err(Error::InvalidConfig {
            param: "states",
            reason: format!(
                "{} states are too many to tabulate: use a sampled model",
                index.len()
            ),
        });
    }
    for (s, w) in problem.initial() {
        if *w > 0.0 && !index.contains(s) {
            return Err(Error::InvalidConfig {
                param: "initial_belief",
                reason: format!(
                    "the start state {s:?} is not one of the {} states given to `tabulate`",
                    index.len()
                ),
            });
        }
    }
    Ok(index)
}

/// Compiles every row of `bridge`'s step over `states` under `Sem`.
///
/// # Errors
/// Inference errors of a query, a successor outside `states` that is not terminal, a reward
/// that is not finite.
pub(crate) fn compile<P, Sem>(
    bridge: &Bridge<P>,
    states: &StateIndex<P::State>,
    inference: Inference,
) -> Result<Compiled<P::State, P::Obs, P::Action>>
where
    P: Spec,
    P::State: Eq + Hash + Ord,
    P::Obs: Ord,
    Sem: Semantics,
{
    let n = bridge.num_actions();
    let mut b = Compiler {
        bridge,
        inference,
        states,
        rows: Rows::default(),
        queries: 0,
        path_rewards: (f64::INFINITY, f64::NEG_INFINITY),
    };
    let mut reflex_cum = Vec::new();
    let mut never_taken = Vec::new();
    for s in states.states() {
        // The reflexes the planner may feel at `s` (none: one slot).
        let felt: Vec<Option<P::Action>> = if Sem::FEELS {
            let mut acc = 0.0;
            for p in b.reflex_probs(s, n)? {
                acc += p;
                reflex_cum.push(acc);
            }
            (0..n)
                .map(|k| bridge.action(k).map(Some))
                .collect::<Result<_>>()?
        } else {
            vec![None]
        };
        for reflex in felt {
            let x = Sem::state(s.clone(), reflex);
            for a in 0..n {
                let a = bridge.action(a)?;
                let Some(query) = Sem::query(&x, a) else {
                    return Err(Error::InvalidQuery(format!(
                        "no step goes on from {s:?} with the reflex {reflex:?}"
                    )));
                };
                let m = StepModel {
                    problem: &bridge.problem,
                    sites: &bridge.sites,
                    s,
                    query,
                };
                let d = b.query(&m)?;
                if d.is_none() {
                    never_taken.push(NeverTaken {
                        state: s.clone(),
                        reflex,
                        action: a,
                    });
                }
                match reflex {
                    Some(r) => b.push_row(s, &(r, a), d)?,
                    None => b.push_row(s, &a, d)?,
                }
            }
        }
    }
    Ok(Compiled {
        rows: b.rows,
        reflex_cum,
        never_taken,
        queries: b.queries,
        path_rewards: b.path_rewards,
    })
}

/// Aggregates weighted outputs by (successor, observation), in arrival order, then sorts.
/// Also widens `range` to every path's reward (before averaging).
fn aggregate<S: Clone + Eq + Hash + Ord, Z: Copy + Eq + Hash + Ord>(
    weighted: impl Iterator<Item = (f64, TableOutcome<S, Z>)>,
    range: &mut (f64, f64),
) -> Dist<S, Z> {
    // (outcome with the first reward, Σp, Σp·r, whether every reward was the same)
    let mut acc: Vec<(TableOutcome<S, Z>, f64, f64, bool)> = Vec::new();
    let mut at: AHashMap<(S, Z), usize> = AHashMap::new();
    for (p, o) in weighted {
        if p <= 0.0 {
            continue;
        }
        range.0 = range.0.min(o.reward);
        range.1 = range.1.max(o.reward);
        let key = (o.next.clone(), o.obs);
        match at.get(&key) {
            Some(&i) => {
                let e = &mut acc[i];
                e.1 += p;
                e.2 += p * o.reward;
                e.3 &= e.0.reward.to_bits() == o.reward.to_bits();
            }
            None => {
                at.insert(key, acc.len());
                let pr = p * o.reward;
                acc.push((o, p, pr, true));
            }
        }
    }
    acc.sort_by(|a, b| (&a.0.next, &a.0.obs).cmp(&(&b.0.next, &b.0.obs)));
    acc.into_iter()
        .map(|(mut o, p, pr, same)| {
            if !same {
                o.reward = pr / p;
            }
            (o, p)
        })
        .collect()
}

/// Fills the rows, one query at a time.
struct Compiler<'a, P: Spec> {
    bridge: &'a Bridge<P>,
    inference: Inference,
    states: &'a StateIndex<P::State>,
    rows: Rows<P::State, P::Obs>,
    queries: usize,
    /// The smallest and largest reward of any path of any query (before averaging).
    path_rewards: (f64, f64),
}

impl<P> Compiler<'_, P>
where
    P: Spec,
    P::State: Eq + Hash + Ord,
    P::Obs: Ord,
{
    /// The distribution of a query's outcomes; `None` for zero evidence.
    fn query(&mut self, m: &StepModel<'_, P>) -> Result<Option<Dist<P::State, P::Obs>>> {
        self.queries += 1;
        let r = match self.inference {
            Inference::Exact => enumerate_with(
                m,
                EnumerateOptions {
                    record: Record::Nothing,
                    ..EnumerateOptions::default()
                },
            )
            .map(|e| {
                aggregate(
                    e.iter().map(|(p, o)| (p, o.clone())),
                    &mut self.path_rewards,
                )
            }),
            Inference::Importance { particles, seed } => importance_with(
                m,
                ImportanceOptions {
                    particles,
                    seed,
                    record: Record::Nothing,
                    ..ImportanceOptions::default()
                },
            )
            .map(|q| {
                aggregate(
                    q.iter().map(|(p, o)| (p, o.clone())),
                    &mut self.path_rewards,
                )
            }),
        };
        match r {
            Ok(d) => Ok(Some(d)),
            Err(Error::ZeroEvidence { .. }) => Ok(None),
            Err(e) => Err(e),
        }
    }

    /// Appends one row from a distribution (`None`: an empty row).
    fn push_row(
        &mut self,
        s: &P::State,
        action: &dyn Debug,
        dist: Option<Dist<P::State, P::Obs>>,
    ) -> Result<()> {
        let problem = &self.bridge.problem;
        for (o, p) in dist.unwrap_or_default() {
            let terminal = problem.is_terminal(&o.next);
            if !terminal && !self.states.contains(&o.next) {
                return Err(Error::InvalidQuery(format!(
                    "the step from {s:?} can reach {:?}, which is neither terminal nor one of the \
                     {} states given to `tabulate`: add it to them, mark it terminal, or use a \
                     sampled model",
                    o.next,
                    self.states.len()
                )));
            }
            if !o.reward.is_finite() {
                return Err(Error::InvalidQuery(format!(
                    "the step from {s:?} with {action:?} to {:?} has reward {}: every reward \
                     must be a finite number; check the reward",
                    o.next, o.reward
                )));
            }
            self.rows.push(o.next, o.obs, p, o.reward, terminal);
        }
        self.rows.close_row();
        Ok(())
    }

    /// P(reflex | s): the action site's marginal in the unintervened step.
    fn reflex_probs(&mut self, s: &P::State, n_actions: usize) -> Result<Vec<f64>> {
        let m = StepModel {
            problem: &self.bridge.problem,
            sites: &self.bridge.sites,
            s,
            query: Query::Free,
        };
        self.queries += 1;
        let site = self.bridge.sites.action.name;
        let bridge = self.bridge;
        match self.inference {
            Inference::Exact => {
                let q = enumerate_with(
                    &m,
                    EnumerateOptions {
                        record: Record::Only(vec![site.to_string()]),
                        ..EnumerateOptions::default()
                    },
                )?;
                (0..n_actions)
                    .map(|i| bridge.action(i).and_then(|a| q.site_probability(site, a)))
                    .collect()
            }
            Inference::Importance { particles, seed } => {
                let q = importance_with(
                    &m,
                    ImportanceOptions {
                        particles,
                        seed,
                        record: Record::Only(vec![site.to_string()]),
                        ..ImportanceOptions::default()
                    },
                )?;
                (0..n_actions)
                    .map(|i| {
                        bridge
                            .action(i)
                            .and_then(|a| q.site_probability(site, a).map(|e| e.mean))
                    })
                    .collect()
            }
        }
    }
}
