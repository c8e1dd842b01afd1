//! The Tiger problem (Kaelbling, Littman & Cassandra 1998), episodic variant.
//!
//! A tiger is behind the left or the right door with equal probability. Listening costs 1
//! and reports the tiger's side correctly with probability 0.85; opening the door without
//! the tiger earns +10, the tiger's door −100. Here opening a door **ends the episode**
//! (the classic version resets the problem instead), which makes the finite-horizon value
//! exactly computable by a small recursion over beliefs; tests use it as an oracle.

use rand::RngExt;

use crate::error::Result;
use crate::pomdp::{
    ExplicitPomdp, FinitePomdp, JointOutcome, Pomdp, Step, Transition, ValuedAction, check_action,
    score_by_obs_prob,
};
use crate::rng::Stream;

/// Where the tiger is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TigerState {
    /// Behind the left door.
    Left,
    /// Behind the right door.
    Right,
}

/// The episodic Tiger POMDP. Actions: [`LISTEN`](Tiger::LISTEN),
/// [`OPEN_LEFT`](Tiger::OPEN_LEFT), [`OPEN_RIGHT`](Tiger::OPEN_RIGHT); observations: `true`
/// = "heard the tiger on the left".
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tiger {
    /// P(correct hearing), 0.85 classically.
    pub accuracy: f64,
    /// The discount γ (0.95).
    pub discount: f64,
}

impl Default for Tiger {
    fn default() -> Self {
        Self {
            accuracy: 0.85,
            discount: 0.95,
        }
    }
}

impl Tiger {
    /// Listen.
    pub const LISTEN: usize = 0;
    /// Open the left door.
    pub const OPEN_LEFT: usize = 1;
    /// Open the right door.
    pub const OPEN_RIGHT: usize = 2;

    /// The immediate reward of `a` in `s`.
    pub fn reward(&self, s: TigerState, a: usize) -> f64 {
        match (a, s) {
            (Self::LISTEN, _) => -1.0,
            (Self::OPEN_LEFT, TigerState::Left) | (Self::OPEN_RIGHT, TigerState::Right) => -100.0,
            _ => 10.0,
        }
    }
}

impl Pomdp for Tiger {
    type State = TigerState;
    type Obs = bool;

    fn num_actions(&self) -> usize {
        3
    }

    fn discount(&self) -> f64 {
        self.discount
    }

    fn step(&self, s: &TigerState, a: usize, rng: &mut Stream) -> Result<Step<TigerState, bool>> {
        check_action(self, a)?;
        let reward = self.reward(*s, a);
        if a != Self::LISTEN {
            return Ok(Step {
                next: *s,
                reward,
                obs: false,
                terminal: true,
            });
        }
        let correct = rng.random::<f64>() < self.accuracy;
        let obs = (*s == TigerState::Left) == correct;
        Ok(Step {
            next: *s,
            reward,
            obs,
            terminal: false,
        })
    }

    fn scored_step(
        &self,
        s: &TigerState,
        a: usize,
        obs: bool,
        rng: &mut Stream,
    ) -> Result<(Step<TigerState, bool>, f64)> {
        score_by_obs_prob(self, s, a, obs, rng)
    }

    fn initial_belief(&self) -> Vec<(TigerState, f64)> {
        vec![(TigerState::Left, 0.5), (TigerState::Right, 0.5)]
    }

    fn max_reward(&self) -> f64 {
        10.0
    }

    fn best_worst_action(&self) -> ValuedAction {
        ValuedAction {
            action: Self::LISTEN,
            value: -1.0,
        }
    }
}

impl FinitePomdp for Tiger {
    fn num_states(&self) -> usize {
        2
    }

    fn state_index(&self, s: &TigerState) -> Option<usize> {
        Some(match s {
            TigerState::Left => 0,
            TigerState::Right => 1,
        })
    }

    fn state_from_index(&self, i: usize) -> TigerState {
        if i == 0 {
            TigerState::Left
        } else {
            TigerState::Right
        }
    }

    fn transitions(&self, s: &TigerState, a: usize, out: &mut Vec<Transition<TigerState>>) {
        out.push(Transition {
            next: *s,
            prob: 1.0,
            reward: self.reward(*s, a),
            terminal: a != 0,
        });
    }

    fn obs_prob(&self, obs: bool, _s: &TigerState, a: usize, next: &TigerState) -> f64 {
        if a != Self::LISTEN {
            return 1.0;
        }
        if obs == (*next == TigerState::Left) {
            self.accuracy
        } else {
            1.0 - self.accuracy
        }
    }
}

impl ExplicitPomdp for Tiger {
    fn outcomes(&self, s: &TigerState, a: usize, out: &mut Vec<JointOutcome<TigerState, bool>>) {
        let reward = self.reward(*s, a);
        if a != Self::LISTEN {
            out.push(JointOutcome {
                next: *s,
                obs: false,
                prob: 1.0,
                reward,
                terminal: true,
            });
            return;
        }
        let left = *s == TigerState::Left;
        for (obs, prob) in [(left, self.accuracy), (!left, 1.0 - self.accuracy)] {
            out.push(JointOutcome {
                next: *s,
                obs,
                prob,
                reward,
                terminal: false,
            });
        }
    }
}
