//! Light Dark as POMCPOW's experiments ran it (Sunberg & Kochenderfer, ICAPS 2018, Table 1,
//! "Light Dark"; the `SimpleLightDark` of their experiments repository): a robot on the
//! integers −60..=60 must stop exactly at 0, knowing its position only through a reading whose
//! noise grows with the distance from a light at 10.
//!
//! - **Actions** `[-10, -1, 0, 1, 10]` (indices 0..5): a move, clamped to ±60, costs 1; the
//!   action 0 ([`LightDark::STOP`]) ends the episode with +100 at 0 and −100 elsewhere.
//! - **Observation** after every move: z ~ N(s′, σ(s′)²) with σ(s′) = |s′ − 10| + 10⁻⁴, a
//!   [`Continuous`] reading: precise near the light, vague far from it.
//! - **Start** uniform on −30..=30; discount 0.95.
//!
//! The optimal plan walks to the light, reads its position there, then walks to 0 and stops.
//! [`Pomdp::state_upper_bound`] is the value of a state were it observed (walk to 0 by the
//! fewest moves, then stop): what POMCPOW.jl's `FOValue` leaf estimate gives in those runs.

use crate::error::{Error, Result};
use crate::pomdp::{Continuous, Pomdp, Scored, Step, ValuedAction, check_action};
use crate::rng::Stream;
use rand_distr::{Distribution as _, StandardNormal};

/// The Light Dark POMDP of POMCPOW's experiments.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightDark {
    /// The light's position (10).
    pub light: i32,
    /// The walls: positions are clamped to −radius..=radius (60).
    pub radius: i32,
    /// The discount γ (0.95).
    pub discount: f64,
}

impl Default for LightDark {
    fn default() -> Self {
        LightDark {
            light: 10,
            radius: 60,
            discount: 0.95,
        }
    }
}

impl LightDark {
    /// The moves of the actions, by index.
    pub const MOVES: [i32; 5] = [-10, -1, 0, 1, 10];
    /// The action that stops (move 0).
    pub const STOP: usize = 2;
    /// The reward of stopping at 0.
    pub const CORRECT: f64 = 100.0;
    /// The reward of stopping elsewhere.
    pub const INCORRECT: f64 = -100.0;

    /// The reading's standard deviation at `s`.
    pub fn noise(&self, s: i32) -> f64 {
        f64::from((s - self.light).abs()) + 1e-4
    }

    /// The density of reading `z` at position `s`.
    pub fn density(&self, z: f64, s: i32) -> f64 {
        let sd = self.noise(s);
        let u = (z - f64::from(s)) / sd;
        (-0.5 * u * u).exp() / (sd * (2.0 * std::f64::consts::PI).sqrt())
    }

    /// The fewest moves from `s` to 0 (steps of 10 and of 1, clamped at the walls ±radius):
    /// straight there, or first against the nearer wall (a move of 10 that the wall clamps
    /// can round the distance to a multiple of 10: from 55, +10 to 60 then six −10s).
    pub fn moves_to_origin(&self, s: i32) -> u32 {
        let straight = |d: u32| {
            // Tens then ones, or one ten past and ones back, whichever is shorter.
            let (tens, ones) = (d / 10, d % 10);
            (tens + ones).min(tens + 1 + (10 - ones) % 10)
        };
        let d = s.unsigned_abs();
        let wall = self.radius.unsigned_abs();
        let via_wall = (wall.saturating_sub(d)).div_ceil(10) + straight(wall);
        straight(d).min(via_wall)
    }

    /// Checks the settings (they are public fields).
    fn check(&self) -> Result<()> {
        if self.radius < 1 || self.radius > 1_000_000 {
            return Err(Error::InvalidConfig {
                param: "radius",
                reason: format!(
                    "Light Dark's walls must lie at ±radius with radius in 1..=1000000, got {}",
                    self.radius
                ),
            });
        }
        if !(self.discount > 0.0 && self.discount < 1.0) {
            return Err(Error::InvalidConfig {
                param: "discount",
                reason: format!("the discount must lie in (0, 1), got {}", self.discount),
            });
        }
        Ok(())
    }
}

impl Pomdp for LightDark {
    type State = i32;
    type Obs = Continuous<f64>;

    fn num_actions(&self) -> usize {
        5
    }

    fn discount(&self) -> f64 {
        self.discount
    }

    fn step(&self, s: &i32, a: usize, rng: &mut Stream) -> Result<Step<i32, Continuous<f64>>> {
        check_action(self, a)?;
        self.check()?;
        if s.abs() > self.radius {
            return Err(Error::UnknownState {
                state: format!(
                    "{s} (the positions are −{0}..={0}; {1} is the end)",
                    self.radius,
                    self.radius + 1
                ),
                states: 2 * self.radius.unsigned_abs() as usize + 2,
            });
        }
        if a == Self::STOP {
            let reward = if *s == 0 {
                Self::CORRECT
            } else {
                Self::INCORRECT
            };
            return Ok(Step {
                next: self.radius + 1,
                reward,
                obs: Continuous(0.0),
                terminal: true,
            });
        }
        let next = (s + Self::MOVES[a]).clamp(-self.radius, self.radius);
        let e: f64 = StandardNormal.sample(rng);
        Ok(Step {
            next,
            reward: -1.0,
            obs: Continuous(f64::from(next) + self.noise(next) * e),
            terminal: false,
        })
    }

    fn scored_step(
        &self,
        s: &i32,
        a: usize,
        obs: Continuous<f64>,
        rng: &mut Stream,
    ) -> Result<Scored<i32, Continuous<f64>>> {
        let out = self.step(s, a, rng)?;
        let like = if out.terminal {
            0.0
        } else {
            self.density(obs.0, out.next)
        };
        Ok((out, like))
    }

    fn initial_belief(&self) -> Vec<(i32, f64)> {
        let half = self.radius / 2;
        (-half..=half).map(|s| (s, 1.0)).collect()
    }

    fn max_reward(&self) -> f64 {
        Self::CORRECT
    }

    fn best_worst_action(&self) -> ValuedAction {
        ValuedAction {
            action: 0,
            value: -1.0,
        }
    }

    /// The value of `s` were it observed: the fewest moves to 0, then stop.
    fn state_upper_bound(&self, s: &i32) -> Option<f64> {
        if s.abs() > self.radius {
            return Some(0.0); // the end after a stop
        }
        let n = i32::try_from(self.moves_to_origin(*s)).ok()?;
        let g = self.discount;
        Some(-(1.0 - g.powi(n)) / (1.0 - g) + g.powi(n) * Self::CORRECT)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fewest_moves_to_the_origin() {
        let ld = LightDark::default();
        assert_eq!(ld.moves_to_origin(0), 0);
        assert_eq!(ld.moves_to_origin(10), 1);
        assert_eq!(ld.moves_to_origin(-19), 3); // +10, +10, −1
        assert_eq!(ld.moves_to_origin(14), 5);
        assert_eq!(ld.moves_to_origin(16), 6);
        assert_eq!(ld.moves_to_origin(55), 7); // +10 against the wall, then six −10s
        assert_eq!(ld.moves_to_origin(-60), 6);
        // Against the shortest paths *to* 0 over the clamped moves, by relaxation (the walls
        // make moves one-way, so a search outward from 0 would not do).
        let mut dist = vec![u32::MAX; 121];
        dist[60] = 0;
        loop {
            let mut changed = false;
            for s in -60..=60i32 {
                for m in LightDark::MOVES {
                    if m == 0 {
                        continue;
                    }
                    let t = (s + m).clamp(-ld.radius, ld.radius);
                    let via = dist[(t + 60) as usize].saturating_add(1);
                    if via < dist[(s + 60) as usize] {
                        dist[(s + 60) as usize] = via;
                        changed = true;
                    }
                }
            }
            if !changed {
                break;
            }
        }
        for s in -60..=60 {
            assert_eq!(ld.moves_to_origin(s), dist[(s + 60) as usize], "{s}");
        }
    }

    #[test]
    fn bad_settings_and_states_are_errors() {
        let mut rng = crate::rng::stream(1, 0, 0);
        let walls = LightDark {
            radius: -1,
            ..LightDark::default()
        };
        assert!(matches!(
            walls.step(&0, 0, &mut rng),
            Err(Error::InvalidConfig {
                param: "radius",
                ..
            })
        ));
        let ld = LightDark::default();
        assert!(matches!(
            ld.step(&500, 0, &mut rng),
            Err(Error::UnknownState { .. })
        ));
    }
}
