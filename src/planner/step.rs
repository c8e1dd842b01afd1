//! Stepping a node's particles with one action and splitting the survivors by observation:
//! what a DESPOT expansion and every level of a default-policy rollout do.

use std::hash::Hash;

use crate::error::{Error, Result};
use crate::planner::group::Grouper;
use crate::pomdp::{Pomdp, Step};
use crate::rng::SiteRng;

/// One step of the model, with a non-finite reward turned into [`Error::NonFiniteReward`]
/// naming the action and depth.
#[inline]
pub(crate) fn checked_step<P: Pomdp>(
    model: &P,
    s: &P::State,
    a: usize,
    rng: &mut SiteRng,
    depth: usize,
) -> Result<Step<P::State, P::Obs>> {
    let out = model.step(s, a, rng)?;
    if !out.reward.is_finite() {
        return Err(Error::NonFiniteReward {
            action: a,
            depth,
            reward: out.reward,
        });
    }
    Ok(out)
}

/// Reusable scratch for [`step`](Self::step) then [`split_into`](Self::split_into); it
/// allocates only when a node has more particles than every earlier one.
#[derive(Debug, Clone)]
pub(crate) struct ParticleStepper<S, O> {
    states: Vec<S>,
    ids: Vec<u32>,
    obs: Vec<O>,
    grouper: Grouper<O>,
}

impl<S, O> Default for ParticleStepper<S, O> {
    fn default() -> Self {
        Self {
            states: Vec::new(),
            ids: Vec::new(),
            obs: Vec::new(),
            grouper: Grouper::default(),
        }
    }
}

impl<S: Clone, O: Copy + Eq + Hash> ParticleStepper<S, O> {
    /// Steps particle `k` (state `states[k]`, scenario `ids[k]`) with action `a` and the
    /// stream `stream(ids[k])`, keeps the survivors (non-terminal steps) and returns the sum
    /// of the rewards.
    ///
    /// # Errors
    /// The model's step errors, and [`Error::NonFiniteReward`].
    #[inline]
    pub(crate) fn step<P>(
        &mut self,
        model: &P,
        states: &[S],
        ids: &[u32],
        a: usize,
        depth: usize,
        stream: impl Fn(u32) -> SiteRng,
    ) -> Result<f64>
    where
        P: Pomdp<State = S, Obs = O>,
    {
        self.states.clear();
        self.ids.clear();
        self.obs.clear();
        let mut rsum = 0.0;
        for (s, &id) in states.iter().zip(ids) {
            let out = checked_step(model, s, a, &mut stream(id), depth)?;
            rsum += out.reward;
            if !out.terminal {
                self.states.push(out.next);
                self.ids.push(id);
                self.obs.push(out.obs);
            }
        }
        Ok(rsum)
    }

    /// Appends the survivors of the last [`step`](Self::step) to `states` and `ids`, one
    /// observation group after the other in order of first appearance (particles in their
    /// order within a group), calling `group(obs, len)` after each group's particles.
    pub(crate) fn split_into(
        &mut self,
        states: &mut Vec<S>,
        ids: &mut Vec<u32>,
        mut group: impl FnMut(O, u32),
    ) {
        let Some(&first) = self.obs.first() else {
            return;
        };
        // A pass of its own over the observations: fused into the stepping loop, the compare
        // waits on each step's result (5% slower searches on RockSample(7, 8)).
        if self.obs.iter().all(|o| *o == first) {
            // One observation: the survivors stay one group, moved without regrouping.
            let len = crate::cast::id32(self.states.len());
            states.append(&mut self.states);
            ids.append(&mut self.ids);
            group(first, len);
            return;
        }
        self.grouper.group(&self.obs);
        for g in 0..self.grouper.len() {
            let members = self.grouper.members(g);
            for &i in members {
                states.push(self.states[i as usize].clone());
                ids.push(self.ids[i as usize]);
            }
            group(self.grouper.key(g), crate::cast::id32(members.len()));
        }
    }
}
