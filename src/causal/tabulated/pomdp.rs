//! The one [`Pomdp`], [`FinitePomdp`] and [`ExplicitPomdp`] impl of a tabulated causal model,
//! over any semantics: a planner state is a problem state and (when the semantics feels the
//! reflex) the reflex it carries; its slot among the state's rows is that reflex's index.

use std::hash::Hash;

use crate::causal::semantics::{Reading, Semantics};
use crate::causal::step::Spec;
use crate::causal::tabulated::TabulatedPomdp;
use crate::error::{Error, Result};
use crate::pomdp::{
    ExplicitPomdp, FinitePomdp, JointOutcome, Pomdp, Step, Transition, ValuedAction, check_action,
    score_by_obs_prob,
};
use crate::rng::Stream;
use crate::value::Category;

/// A planner state for problem `P` under `Sem`.
type StateOf<P, Sem> =
    <Sem as crate::causal::semantics::Reading>::State<<P as Spec>::State, <P as Spec>::Action>;
/// A planner observation for problem `P` under `Sem`.
type ObsOf<P, Sem> =
    <Sem as crate::causal::semantics::Reading>::Obs<<P as Spec>::Obs, <P as Spec>::Action>;

impl<P, Sem> TabulatedPomdp<P, Sem>
where
    P: Spec,
    P::State: Eq + Hash + Ord,
    P::Obs: Ord,
    Sem: Semantics,
    <Sem as Reading>::Obs<P::Obs, P::Action>: Eq,
{
    /// How many rows of actions each state has: one per reflex it may feel, or one.
    #[inline]
    fn slots(&self) -> usize {
        if Sem::FEELS { self.n_actions } else { 1 }
    }

    /// The slot of a planner state, `None` for a state not tabulated (or a felt reflex
    /// missing).
    #[inline]
    fn slot_of(&self, x: &StateOf<P, Sem>) -> Option<usize> {
        let i = self.base_index(Sem::base(x))?;
        if !Sem::FEELS {
            return Some(i);
        }
        Some(i * self.n_actions + Sem::felt(x)?.index())
    }

    /// The row of action `a` from `x`, or the error a step from it is.
    #[inline]
    fn row_for_step(&self, x: &StateOf<P, Sem>, a: usize) -> Result<usize> {
        let i = self.slot(Sem::base(x))?;
        if !Sem::FEELS {
            return Ok(i * self.n_actions + a);
        }
        let reflex = Sem::felt(x).ok_or_else(|| {
            Error::InvalidQuery(format!(
                "the counterfactual state {:?} has no reflex: only terminal states lack one, and \
                 an episode does not go on from them",
                Sem::base(x)
            ))
        })?;
        Ok((i * self.n_actions + reflex.index()) * self.n_actions + a)
    }

    /// The planner observation of a step that showed `z` and left the reflex `felt`.
    #[inline]
    fn obs(z: P::Obs, felt: Option<P::Action>) -> Result<ObsOf<P, Sem>> {
        Sem::obs(Some(z), felt)
            .ok_or_else(|| Error::InvalidQuery("the step produced no observation".into()))
    }
}

impl<P, Sem> Pomdp for TabulatedPomdp<P, Sem>
where
    P: Spec,
    P::State: Eq + Hash + Ord,
    P::Obs: Ord,
    Sem: Semantics,
    <Sem as Reading>::Obs<P::Obs, P::Action>: Eq,
{
    type State = StateOf<P, Sem>;
    type Obs = ObsOf<P, Sem>;

    fn num_actions(&self) -> usize {
        self.n_actions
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
        check_action(self, a)?;
        let r = self.row_for_step(x, a)?;
        let Some(o) = self.rows.draw(r, rng) else {
            // Never taken: no data, so the episode ends at the worst.
            return Ok(Step {
                next: Sem::state(Sem::base(x).clone(), None),
                reward: self.min_reward,
                obs: Self::obs(self.placeholder, None)?,
                terminal: true,
            });
        };
        let felt = if Sem::FEELS && !o.terminal {
            self.draw_reflex(self.slot(&o.next)?, rng)
        } else {
            None
        };
        Ok(Step {
            next: Sem::state(o.next.clone(), felt),
            reward: o.reward,
            obs: Self::obs(o.obs, felt)?,
            terminal: o.terminal,
        })
    }

    fn scored_step(
        &self,
        x: &Self::State,
        a: usize,
        obs: Self::Obs,
        rng: &mut Stream,
    ) -> Result<(Step<Self::State, Self::Obs>, f64)> {
        score_by_obs_prob(self, x, a, obs, rng)
    }

    fn initial_belief(&self) -> Vec<(Self::State, f64)> {
        let mut out = Vec::new();
        for (s, w) in self.bridge.problem.initial() {
            if *w <= 0.0 {
                continue;
            }
            if !Sem::FEELS {
                out.push((Sem::state(s.clone(), None), *w));
                continue;
            }
            let Some(i) = self.base_index(s) else {
                continue;
            };
            for (r, q) in self.reflexes(i) {
                out.push((Sem::state(s.clone(), Some(r)), w * q));
            }
        }
        out
    }

    fn initial_obs(&self, x: &Self::State) -> Option<Self::Obs> {
        Sem::initial_obs(x)
    }

    fn max_reward(&self) -> f64 {
        self.max_reward
    }

    fn best_worst_action(&self) -> ValuedAction {
        self.best_worst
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

impl<P, Sem> FinitePomdp for TabulatedPomdp<P, Sem>
where
    P: Spec,
    P::State: Eq + Hash + Ord,
    P::Obs: Ord,
    Sem: Semantics,
    <Sem as Reading>::Obs<P::Obs, P::Action>: Eq,
{
    fn num_states(&self) -> usize {
        self.states.len() * self.slots()
    }

    fn state_index(&self, x: &Self::State) -> Option<usize> {
        self.slot_of(x)
    }

    fn state_from_index(&self, i: usize) -> Self::State {
        let slots = self.slots();
        let felt = if Sem::FEELS {
            P::Action::from_index(i % slots)
        } else {
            None
        };
        Sem::state(self.states.states()[i / slots].clone(), felt)
    }

    fn transitions(&self, x: &Self::State, a: usize, out: &mut Vec<Transition<Self::State>>) {
        if Sem::FEELS {
            // Sum the joint outcomes over the observation, keeping the successor's reflex.
            let mut joint = Vec::new();
            self.outcomes(x, a, &mut joint);
            let same = |u: &Self::State, v: &Self::State| {
                Sem::base(u) == Sem::base(v) && Sem::felt(u) == Sem::felt(v)
            };
            let mut k = 0;
            while k < joint.len() {
                let mut j = k + 1;
                while j < joint.len() && same(&joint[j].next, &joint[k].next) {
                    j += 1;
                }
                let p: f64 = joint[k..j].iter().map(|o| o.prob).sum();
                let pr: f64 = joint[k..j].iter().map(|o| o.prob * o.reward).sum();
                let reward = if j - k == 1 { joint[k].reward } else { pr / p };
                out.push(Transition {
                    next: joint[k].next.clone(),
                    prob: p,
                    reward,
                    terminal: joint[k].terminal,
                });
                k = j;
            }
            return;
        }
        let Some(i) = self.slot_of(x) else {
            return;
        };
        if a >= self.n_actions {
            return;
        }
        let r = i * self.n_actions + a;
        if self.rows.row(r).is_empty() {
            out.push(Transition {
                next: x.clone(),
                prob: 1.0,
                reward: self.min_reward,
                terminal: true,
            });
            return;
        }
        self.rows
            .transitions_map(r, |next| Sem::state(next.clone(), None), out);
    }

    fn obs_prob(&self, obs: Self::Obs, x: &Self::State, a: usize, next: &Self::State) -> f64 {
        let (z, felt) = Sem::split(&obs);
        if felt != Sem::felt(next) {
            return 0.0;
        }
        let (Some(i), Some(z)) = (self.slot_of(x), z) else {
            return 0.0;
        };
        if a >= self.n_actions {
            return 0.0;
        }
        self.rows
            .obs_given_next(i * self.n_actions + a, Sem::base(next), &z)
    }
}

impl<P, Sem> ExplicitPomdp for TabulatedPomdp<P, Sem>
where
    P: Spec,
    P::State: Eq + Hash + Ord,
    P::Obs: Ord,
    Sem: Semantics,
    <Sem as Reading>::Obs<P::Obs, P::Action>: Eq,
{
    fn outcomes(
        &self,
        x: &Self::State,
        a: usize,
        out: &mut Vec<JointOutcome<Self::State, Self::Obs>>,
    ) {
        let Some(i) = self.slot_of(x) else {
            return;
        };
        if a >= self.n_actions {
            return;
        }
        let row = self.rows.row(i * self.n_actions + a);
        let joint = |next, z, felt, prob, reward, terminal| {
            Self::obs(z, felt).ok().map(|obs| JointOutcome {
                next,
                obs,
                prob,
                reward,
                terminal,
            })
        };
        if row.is_empty() {
            out.extend(joint(
                Sem::state(Sem::base(x).clone(), None),
                self.placeholder,
                None,
                1.0,
                self.min_reward,
                true,
            ));
            return;
        }
        for o in row {
            if o.terminal || !Sem::FEELS {
                out.extend(joint(
                    Sem::state(o.next.clone(), None),
                    o.obs,
                    None,
                    o.prob,
                    o.reward,
                    o.terminal,
                ));
                continue;
            }
            let Some(j) = self.base_index(&o.next) else {
                continue;
            };
            for (r, q) in self.reflexes(j) {
                out.extend(joint(
                    Sem::state(o.next.clone(), Some(r)),
                    o.obs,
                    Some(r),
                    o.prob * q,
                    o.reward,
                    false,
                ));
            }
        }
    }
}
