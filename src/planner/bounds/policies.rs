//! Rollout policies: uniformly random legal actions, the model's own hook, and the MDP action
//! of the most frequent state (the C++ code's MODE-MDP).

use std::sync::Arc;

use rand::RngExt;

use crate::error::{Error, Result};
use crate::planner::bounds::context::{BoundSetup, LazyRng};
use crate::planner::bounds::traits::RolloutPolicy;
use crate::pomdp::{FinitePomdp, MdpSolution, Pomdp};
use crate::rng::Stream;

/// A uniformly random action among those [legal](Pomdp::legal) in `s`: `a`, drawn uniformly
/// from all actions by the caller, if it is legal, otherwise a second uniform draw among the
/// legal ones (all actions when none is). Uniform over the legal actions, and it draws
/// nothing more for models without illegal actions.
#[inline]
fn legal_or_redraw<P: Pomdp>(model: &P, s: &P::State, a: usize, rng: &mut Stream) -> usize {
    if model.legal(s, a) {
        return a;
    }
    let n = model.num_actions();
    let k = (0..n).filter(|&b| model.legal(s, b)).count();
    if k == 0 {
        return a;
    }
    let pick = rng.random_range(0..k);
    (0..n).filter(|&b| model.legal(s, b)).nth(pick).unwrap_or(a)
}

/// Uniformly random actions, among those [legal](Pomdp::legal) in the first particle.
#[derive(Debug, Clone, Copy, Default)]
pub struct RandomPolicy;

impl<P: Pomdp> RolloutPolicy<P> for RandomPolicy {
    fn action(
        &mut self,
        model: &P,
        states: &[P::State],
        _depth: usize,
        _last_action: Option<usize>,
        rng: &mut LazyRng<'_>,
    ) -> Result<usize> {
        Ok(random_legal(model, states, rng.get()))
    }
}

/// A uniformly random action among those legal in the first of `states` (any action when
/// there is none).
#[inline]
fn random_legal<P: Pomdp>(model: &P, states: &[P::State], rng: &mut Stream) -> usize {
    let a = rng.random_range(0..model.num_actions());
    match states.first() {
        Some(s) => legal_or_redraw(model, s, a, rng),
        None => a,
    }
}

/// The model's [`Pomdp::default_action`] hook, random (among legal actions, as
/// [`RandomPolicy`]) where it returns `None`.
#[derive(Debug, Clone, Copy, Default)]
pub struct ModelPolicy;

impl<P: Pomdp> RolloutPolicy<P> for ModelPolicy {
    fn action(
        &mut self,
        model: &P,
        states: &[P::State],
        _depth: usize,
        _last_action: Option<usize>,
        rng: &mut LazyRng<'_>,
    ) -> Result<usize> {
        let rng = rng.get();
        match model.default_action(states, rng) {
            Some(a) => {
                crate::pomdp::check_action(model, a)?;
                Ok(a)
            }
            None => Ok(random_legal(model, states, rng)),
        }
    }
}

/// The MDP-optimal action of the mode (most frequent) state of the particles (the C++
/// `ModeStatePolicy` with MDP actions, "MODE-MDP"). Ties go as in the C++ code: the mode is the
/// first state, in particle order, whose count exceeds every count before it, so among
/// equally frequent states the one that reached that count first. (Breaking ties by state
/// index instead makes the mode of a belief whose particles are all distinct the lowest-indexed
/// state, whatever the belief: at Tag's start that is one corner in most searches.)
#[derive(Debug, Clone)]
pub struct ModeMdpPolicy {
    solution: Arc<MdpSolution>,
    /// Per state: the call that last counted it (high 32 bits) and its count in that call (low
    /// 32 bits). A count from an earlier call reads as 0, so no call resets the table.
    counts: Vec<u64>,
    /// This call's stamp (never 0, which the table starts with).
    call: u32,
}

impl ModeMdpPolicy {
    /// Uses an MDP solution of the model.
    pub fn new(solution: Arc<MdpSolution>) -> Self {
        let n = solution.values.len();
        Self {
            solution,
            counts: vec![0; n],
            call: 0,
        }
    }
}

impl ModeMdpPolicy {
    /// [`Error::InvalidConfig`] unless the solution has a state for each of `model`'s (its
    /// discount does not matter: any policy's return is a lower bound).
    fn check_states<P: FinitePomdp>(&self, model: &P) -> Result<()> {
        if self.counts.len() != model.num_states() {
            return Err(Error::InvalidConfig {
                param: "ModeMdpPolicy",
                reason: format!(
                    "the MDP solution has {} states but the model has {}: solve the MDP of the \
                     model the planner plans with",
                    self.counts.len(),
                    model.num_states()
                ),
            });
        }
        Ok(())
    }
}

impl<P: FinitePomdp> RolloutPolicy<P> for ModeMdpPolicy {
    fn prepare(&mut self, model: &P, _setup: &BoundSetup) -> Result<()> {
        self.check_states(model)
    }

    fn action(
        &mut self,
        model: &P,
        states: &[P::State],
        _depth: usize,
        _last_action: Option<usize>,
        _rng: &mut LazyRng<'_>,
    ) -> Result<usize> {
        // Kept in every call (one comparison): the tables below are indexed by state.
        self.check_states(model)?;
        if states.len() == 1 {
            return Ok(self.solution.policy[model.index_of(&states[0])?] as usize);
        }
        self.call = self.call.wrapping_add(1);
        if self.call == 0 {
            // Once in 2³² calls: forget every stamp, so that none can match again.
            self.counts.fill(0);
            self.call = 1;
        }
        let stamp = u64::from(self.call) << 32;
        let (mut best_count, mut mode) = (0u64, 0usize);
        for s in states {
            let i = model.index_of(s)?;
            let e = self.counts[i];
            // A count of this call, or 0 (no branch: the stamp decides which).
            let c = if e & !0xffff_ffff == stamp {
                e & 0xffff_ffff
            } else {
                0
            } + 1;
            self.counts[i] = stamp | c;
            if c > best_count {
                best_count = c;
                mode = i;
            }
        }
        Ok(self.solution.policy[mode] as usize)
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use rand::{RngExt, SeedableRng};

    use super::ModeMdpPolicy;
    use crate::models::tag::{Tag, TagState};
    use crate::planner::bounds::context::LazyRng;
    use crate::planner::bounds::traits::RolloutPolicy;
    use crate::pomdp::{FinitePomdp, MdpSolution};
    use crate::rng::Stream;

    /// The C++ rule written plainly: the first state, in particle order, whose count exceeds
    /// every count before it.
    fn reference_mode(tag: &Tag, states: &[TagState]) -> usize {
        let mut counts = vec![0u32; tag.num_states()];
        let (mut best, mut mode) = (0, 0);
        for s in states {
            let i = tag.index_of(s).unwrap();
            counts[i] += 1;
            if counts[i] > best {
                (best, mode) = (counts[i], i);
            }
        }
        mode
    }

    #[test]
    fn the_mode_of_each_call_is_its_own_across_the_stamp_wrap() {
        // A "solution" whose action is the state's index, so the action names the mode.
        let tag = Tag::new();
        let n = tag.num_states();
        let solution = MdpSolution {
            discount: 0.95,
            values: vec![0.0; n],
            policy: (0..n as u32).collect(),
            iterations: 0,
            residual: 0.0,
        };
        let mut policy = ModeMdpPolicy::new(Arc::new(solution));
        let mut rng = Stream::seed_from_u64(5);
        let mut own = Stream::seed_from_u64(6);
        let cells = tag.floor().num_cells() as u8;
        for call in 0..400 {
            if call == 200 {
                // Two calls before the stamp wraps: counts left by the earlier calls must
                // not leak into the later ones.
                policy.call = u32::MAX - 1;
            }
            // Few distinct states, so counts repeat and ties are common.
            let len = rng.random_range(1..40);
            let states: Vec<TagState> = (0..len)
                .map(|_| TagState {
                    rob: rng.random_range(0..3.min(cells)),
                    opp: rng.random_range(0..4.min(cells)),
                })
                .collect();
            let got = policy
                .action(&tag, &states, 0, None, &mut LazyRng::from_rng(&mut own))
                .unwrap();
            assert_eq!(
                got,
                reference_mode(&tag, &states),
                "call {call}: {states:?}"
            );
        }
    }
}
