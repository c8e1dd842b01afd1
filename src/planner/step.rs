//! Stepping: one checked model step (and one scored for a reading's likelihood), a
//! one-particle rollout, and a node's particles stepped with one action and split by
//! observation (what a DESPOT expansion and every level of a default-policy rollout do).

use std::hash::Hash;

use rand::RngExt;

use crate::error::{Error, Result};
use crate::planner::bounds::{LazyRng, RolloutPolicy};
use crate::planner::group::Grouper;
use crate::pomdp::{Pomdp, Scored, Step, check_action};
use crate::rng::Stream;

/// One step of the model, with a non-finite reward turned into [`Error::NonFiniteReward`]
/// naming the action and depth.
#[inline]
pub(crate) fn checked_step<P: Pomdp>(
    model: &P,
    s: &P::State,
    a: usize,
    rng: &mut Stream,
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

/// Replaces `out` by the running sums of `weights`.
#[inline]
pub(crate) fn cumulative_into(weights: &[f64], out: &mut Vec<f64>) {
    out.clear();
    let mut acc = 0.0;
    out.extend(weights.iter().map(|w| {
        acc += w;
        acc
    }));
}

/// An index drawn in proportion to the weights whose running sums are `cumulative` (not
/// empty, positive total): one uniform, a binary search.
#[inline]
pub(crate) fn draw_cumulative(cumulative: &[f64], rng: &mut Stream) -> usize {
    let total = cumulative.last().copied().unwrap_or(1.0);
    let u = rng.random::<f64>() * total;
    cumulative
        .partition_point(|&c| c <= u)
        .min(cumulative.len() - 1)
}

/// [`Pomdp::scored_step`] with its reward checked as [`checked_step`] does and, unless the
/// step ends the episode, its likelihood: NaN, ±∞ or a negative likelihood is an error
/// naming the observation.
#[inline]
pub(crate) fn checked_scored_step<P: Pomdp>(
    model: &P,
    s: &P::State,
    a: usize,
    obs: P::Obs,
    rng: &mut Stream,
    depth: usize,
) -> Result<Scored<P::State, P::Obs>> {
    let (out, like) = model.scored_step(s, a, obs, rng)?;
    if !out.reward.is_finite() {
        return Err(Error::NonFiniteReward {
            action: a,
            depth,
            reward: out.reward,
        });
    }
    let usable = like.is_finite() && like >= 0.0;
    if !out.terminal && !usable {
        return Err(Error::InvalidQuery(format!(
            "the model's scored step from {s:?} with action {a} gave the observation {obs:?} \
             the likelihood {like}: a likelihood must be finite and ≥ 0; check the model's \
             scored_step (its observation density)"
        )));
    }
    Ok((out, like))
}

/// The discounted return of a rollout of `policy` from `s` at depth `d` to depth `depth`
/// (one particle; what POMCP and POMCPOW value a new leaf with).
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) fn rollout_return<P: Pomdp, R: RolloutPolicy<P>>(
    policy: &mut R,
    model: &P,
    mut s: P::State,
    d: usize,
    depth: usize,
    mut last_action: Option<usize>,
    rng: &mut Stream,
    discount: f64,
) -> Result<f64> {
    let mut ret = 0.0;
    let mut disc = 1.0;
    for t in d..depth {
        let a = policy.action(
            model,
            std::slice::from_ref(&s),
            t,
            last_action,
            &mut LazyRng::from_rng(rng),
        )?;
        check_action(model, a)?;
        last_action = Some(a);
        let out = checked_step(model, &s, a, rng, t)?;
        ret += disc * out.reward;
        if out.terminal {
            break;
        }
        disc *= discount;
        s = out.next;
    }
    Ok(ret)
}

/// Reusable scratch for [`step`](Self::step) then [`split_into`](Self::split_into); it
/// allocates only when a node has more particles than every earlier one.
#[derive(Debug, Clone)]
pub(crate) struct ParticleStepper<S, O> {
    states: Vec<S>,
    ids: Vec<u32>,
    obs: Vec<O>,
    grouper: Grouper<O>,
    /// The second observation's particles in [`split_two`](Self::split_two).
    rest_states: Vec<S>,
    rest_ids: Vec<u32>,
}

impl<S, O> Default for ParticleStepper<S, O> {
    fn default() -> Self {
        Self {
            states: Vec::new(),
            ids: Vec::new(),
            obs: Vec::new(),
            grouper: Grouper::default(),
            rest_states: Vec::new(),
            rest_ids: Vec::new(),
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
        stream: impl Fn(u32) -> Stream,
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
        let Some(p) = first_not(&self.obs, |o| o == first) else {
            // One observation: the survivors stay one group, moved without regrouping.
            let len = crate::cast::id32(self.states.len());
            states.append(&mut self.states);
            ids.append(&mut self.ids);
            group(first, len);
            return;
        };
        if self.split_two(p, states, ids, &mut group) {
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

    /// [`split_into`](Self::split_into) in one pass when the survivors show exactly two
    /// observations, the first differing one at `p` (Tag's, where some opponents share the
    /// robot's cell): the first observation's particles go straight to `states`, the second's
    /// wait in scratch. `false`, with `states` and `ids` as they were, at a third observation.
    fn split_two(
        &mut self,
        p: usize,
        states: &mut Vec<S>,
        ids: &mut Vec<u32>,
        group: &mut impl FnMut(O, u32),
    ) -> bool {
        let (first, second) = (self.obs[0], self.obs[p]);
        if first_not(&self.obs[p..], |o| o == first || o == second).is_some() {
            return false;
        }
        let (start, mut n_first) = (states.len(), p);
        states.extend_from_slice(&self.states[..p]);
        ids.extend_from_slice(&self.ids[..p]);
        self.rest_states.clear();
        self.rest_ids.clear();
        for ((s, &id), o) in self.states[p..]
            .iter()
            .zip(&self.ids[p..])
            .zip(&self.obs[p..])
        {
            if *o == first {
                states.push(s.clone());
                ids.push(id);
                n_first += 1;
            } else {
                self.rest_states.push(s.clone());
                self.rest_ids.push(id);
            }
        }
        debug_assert_eq!(states.len() - start, n_first);
        group(first, crate::cast::id32(n_first));
        let n_second = self.rest_states.len();
        states.append(&mut self.rest_states);
        ids.append(&mut self.rest_ids);
        group(second, crate::cast::id32(n_second));
        true
    }
}

/// The index of the first observation that fails `keep`, if any; tested a chunk at a time
/// without a branch per observation, so that a small `O` (Tag's byte) is compared many at
/// once.
#[inline]
fn first_not<O: Copy>(obs: &[O], keep: impl Fn(O) -> bool) -> Option<usize> {
    const CHUNK: usize = 32;
    let mut offset = 0;
    for chunk in obs.chunks(CHUNK) {
        if !chunk.iter().fold(true, |all, &o| all & keep(o)) {
            return chunk.iter().position(|&o| !keep(o)).map(|i| offset + i);
        }
        offset += chunk.len();
    }
    None
}

#[cfg(test)]
mod tests {
    use super::ParticleStepper;

    /// Groups by first appearance, particles in order within a group: what `split_into` must
    /// give, written the plain way.
    fn reference(obs: &[u8]) -> Vec<(u8, Vec<u32>)> {
        let mut groups: Vec<(u8, Vec<u32>)> = Vec::new();
        for (i, &o) in obs.iter().enumerate() {
            match groups.iter_mut().find(|(k, _)| *k == o) {
                Some((_, m)) => m.push(i as u32),
                None => groups.push((o, vec![i as u32])),
            }
        }
        groups
    }

    #[test]
    fn splits_by_observation_in_order_of_first_appearance() {
        let cases: [&[u8]; 9] = [
            &[4],
            &[1, 1, 1],
            &[1, 2],
            &[2, 2, 1, 2, 1, 1, 2],
            &[1, 2, 2, 2, 3],
            &[1, 1, 2, 1, 3, 2],
            &[3, 1, 2, 3, 1, 2],
            &[0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 0, 5, 10],
            &[],
        ];
        // Past the 32-observation chunks of the scans: a second observation at 35, a third
        // at 70.
        let long: Vec<u8> = (0..80)
            .map(|i| u8::from(i == 35) + 2 * u8::from(i == 70))
            .collect();
        let mut stepper = ParticleStepper::<u16, u8>::default();
        for obs in cases.into_iter().chain([&long[..70], &long[..]]) {
            // States and ids that name the particle, after other particles already in the
            // output (a second group's appended after the first's).
            stepper.states = (0..obs.len() as u16).map(|i| 100 + i).collect();
            stepper.ids = (0..obs.len() as u32).map(|i| 1000 + i).collect();
            stepper.obs = obs.to_vec();
            let (mut states, mut ids, mut groups) = (vec![7u16], vec![7u32], Vec::new());
            stepper.split_into(&mut states, &mut ids, |o, len| groups.push((o, len)));
            let want = reference(obs);
            let lens: Vec<(u8, u32)> = want.iter().map(|(o, m)| (*o, m.len() as u32)).collect();
            assert_eq!(groups, lens, "{obs:?}");
            let order: Vec<u32> = want.iter().flat_map(|(_, m)| m.clone()).collect();
            let want_states: Vec<u16> = [7]
                .into_iter()
                .chain(order.iter().map(|&i| 100 + i as u16))
                .collect();
            let want_ids: Vec<u32> = [7]
                .into_iter()
                .chain(order.iter().map(|&i| 1000 + i))
                .collect();
            assert_eq!(states, want_states, "{obs:?}");
            assert_eq!(ids, want_ids, "{obs:?}");
        }
    }
}
