//! Sub Hunt as POMCPOW's experiments ran it (Sunberg & Kochenderfer, ICAPS 2018, Table 1,
//! "Sub Hunt"; the `SubHuntPOMDP` of the `SubHunt.jl` package): a submarine on a 20 × 20 grid
//! hunts a target that crosses the grid toward one of four edges, hearing it through eight
//! noisy sonar beams.
//!
//! - **State**: the own ship's cell, the target's cell, the target's goal edge (N, E, S, W) and
//!   whether the target is aware (it becomes aware at the first ping); a kill ends the episode,
//!   as does the target reaching its goal edge.
//! - **Actions** (indices 0..6): move 3 cells N, E, S or W (clamped to the grid), ping, engage.
//!   The target moves 2 cells toward its goal with probability ½, or 1 toward it and 1 to
//!   either side with ¼ each. Engaging within 2 cells kills an unaware target surely, an aware
//!   one with probability 0.6 (otherwise it moves on).
//! - **Reward** 100 for the kill, nothing else; discount 0.99.
//! - **Observation**: 8 beam readings, a [`Continuous<[f64; 8]>`](Continuous). A ping reads
//!   the target's distance N(d, 0.5²) on the beam toward it and N(20, 0.5²) on the others;
//!   without a ping a target within 3 cells reads N(d, 0.5²) on its beam, and every other beam
//!   reads N(3, 5²).
//! - **Start**: own ship at (10, 10), the goal uniform, the target uniform on the edge opposite
//!   its goal, unaware.
//!
//! [`Pomdp::state_upper_bound`] is the value of a state were it observed, by exact value
//! iteration over the 1,280,001 states when the model is built (the target advances every
//! step, so the iteration ends in at most 21 sweeps): what POMCPOW.jl's `FOValue` gave.

use rand::RngExt;
use rand_distr::{Distribution as _, StandardNormal};

use crate::error::{Error, Result};
use crate::pomdp::{Continuous, Pomdp, Scored, Step, ValuedAction, check_action};
use crate::rng::Stream;

/// The grid's side.
const SIZE: i32 = 20;
/// The grid's side, as a count.
const GRID: usize = 20;
/// The own ship's speed, cells per move.
const OWN_SPEED: i32 = 3;
const KILL_RADIUS: f64 = 2.0;
const P_AWARE_KILL: f64 = 0.6;
const PASSIVE_DETECT_RADIUS: f64 = 3.0;
const PASSIVE_STD: f64 = 5.0;
const PASSIVE_DETECTED_STD: f64 = 0.5;
const ACTIVE_STD: f64 = 0.5;
/// North, east, south, west.
const DIR: [(i32, i32); 4] = [(0, 1), (1, 0), (0, -1), (-1, 0)];

/// A Sub Hunt state; [`SubState::KILLED`] is the end after a kill.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SubState {
    /// The own ship's cell, 1..=20 on each axis.
    pub own: (i32, i32),
    /// The target's cell.
    pub target: (i32, i32),
    /// The target's goal edge, 0..4 (N, E, S, W).
    pub goal: u8,
    /// Whether the target is aware of the hunt.
    pub aware: bool,
}

impl SubState {
    /// The state after a kill.
    pub const KILLED: SubState = SubState {
        own: (-1, -1),
        target: (-1, -1),
        goal: u8::MAX,
        aware: false,
    };
}

/// The Sub Hunt POMDP, with its fully observed values.
#[derive(Debug, Clone)]
pub struct SubHunt {
    /// The discount γ (0.99).
    discount: f64,
    /// V*(s) of the fully observed problem, by state index.
    values: Vec<f64>,
}

impl SubHunt {
    /// Move north, east, south, west (0..4).
    pub const MOVES: usize = 4;
    /// Ping (active sonar).
    pub const PING: usize = 4;
    /// Engage.
    pub const ENGAGE: usize = 5;

    /// The problem at γ = 0.99, its fully observed values computed (a second or two).
    pub fn new() -> SubHunt {
        let mut p = SubHunt {
            discount: 0.99,
            values: Vec::new(),
        };
        p.values = p.value_iteration();
        p
    }

    fn clamp(c: (i32, i32)) -> (i32, i32) {
        (c.0.clamp(1, SIZE), c.1.clamp(1, SIZE))
    }

    fn add(a: (i32, i32), b: (i32, i32)) -> (i32, i32) {
        (a.0 + b.0, a.1 + b.1)
    }

    /// Whether the target has reached its goal edge.
    pub fn escaped(s: &SubState) -> bool {
        if *s == SubState::KILLED {
            return false;
        }
        let (dx, dy) = DIR[usize::from(s.goal)];
        let progress = dx * s.target.0 + dy * s.target.1;
        if dx + dy == 1 {
            progress == SIZE
        } else {
            progress == -1
        }
    }

    /// Whether `s` is a state of the problem: cells on the grid, a goal edge 0..4 (or the
    /// end after a kill).
    fn valid(s: &SubState) -> bool {
        let on = |c: (i32, i32)| (1..=SIZE).contains(&c.0) && (1..=SIZE).contains(&c.1);
        *s == SubState::KILLED || (on(s.own) && on(s.target) && s.goal < 4)
    }

    fn is_terminal(s: &SubState) -> bool {
        *s == SubState::KILLED || Self::escaped(s)
    }

    /// The three moves of the target with their probabilities.
    fn target_moves(s: &SubState) -> [((i32, i32), f64); 3] {
        let g = usize::from(s.goal);
        let (left, right) = ((g + 3) % 4, (g + 1) % 4);
        [
            (
                Self::clamp(Self::add(s.target, (2 * DIR[g].0, 2 * DIR[g].1))),
                0.5,
            ),
            (
                Self::clamp(Self::add(Self::add(s.target, DIR[g]), DIR[left])),
                0.25,
            ),
            (
                Self::clamp(Self::add(Self::add(s.target, DIR[g]), DIR[right])),
                0.25,
            ),
        ]
    }

    /// The own ship and awareness after action `a`.
    fn own_after(s: &SubState, a: usize) -> ((i32, i32), bool) {
        match a {
            Self::PING => (s.own, true),
            Self::ENGAGE => (s.own, s.aware),
            m => (
                Self::clamp(Self::add(
                    s.own,
                    (OWN_SPEED * DIR[m].0, OWN_SPEED * DIR[m].1),
                )),
                s.aware,
            ),
        }
    }

    /// The kill probability of engaging in `s`.
    fn p_kill(s: &SubState) -> f64 {
        let (dx, dy) = (s.target.0 - s.own.0, s.target.1 - s.own.1);
        if f64::from(dx * dx + dy * dy).sqrt() > KILL_RADIUS {
            0.0
        } else if s.aware {
            P_AWARE_KILL
        } else {
            1.0
        }
    }

    /// The outcomes of action `a` in `s`: (successor, probability).
    fn outcomes(s: &SubState, a: usize) -> ([(SubState, f64); 4], usize) {
        let (own, aware) = Self::own_after(s, a);
        let kill = if a == Self::ENGAGE {
            Self::p_kill(s)
        } else {
            0.0
        };
        let mut out = [(SubState::KILLED, kill); 4];
        for (i, (t, p)) in Self::target_moves(s).into_iter().enumerate() {
            out[i + 1] = (
                SubState {
                    own,
                    target: t,
                    goal: s.goal,
                    aware,
                },
                p * (1.0 - kill),
            );
        }
        (out, 4)
    }

    fn index(s: &SubState) -> usize {
        if *s == SubState::KILLED {
            return Self::n_states() - 1;
        }
        let n = GRID;
        // Cells are 1..=20 in every non-killed state.
        let c = |v: i32| usize::try_from(v - 1).unwrap_or(0);
        ((((c(s.own.0) * n + c(s.own.1)) * n + c(s.target.0)) * n + c(s.target.1)) * 4
            + usize::from(s.goal))
            * 2
            + usize::from(s.aware)
    }

    fn n_states() -> usize {
        GRID.pow(4) * 8 + 1
    }

    fn state_of(i: usize) -> SubState {
        let n = GRID;
        // Every part is below 20: the conversions cannot fail.
        let cell = |k: usize| i32::try_from(k % n).unwrap_or(0) + 1;
        let aware = i % 2 == 1;
        let i = i / 2;
        let goal = u8::try_from(i % 4).unwrap_or(0);
        let i = i / 4;
        let ty = cell(i);
        let i = i / n;
        let tx = cell(i);
        let i = i / n;
        let oy = cell(i);
        let ox = cell(i / n);
        SubState {
            own: (ox, oy),
            target: (tx, ty),
            goal,
            aware,
        }
    }

    /// Exact value iteration of the fully observed problem (Gauss–Seidel sweeps until no value
    /// moves by 10⁻¹⁰; the target's progress bounds the sweeps).
    fn value_iteration(&self) -> Vec<f64> {
        let n = Self::n_states();
        let mut v = vec![0.0; n];
        let states: Vec<SubState> = (0..n - 1).map(Self::state_of).collect();
        for _ in 0..200 {
            let mut moved = 0.0f64;
            for (i, s) in states.iter().enumerate() {
                if Self::is_terminal(s) {
                    continue;
                }
                let mut best = 0.0f64;
                for a in 0..6 {
                    let (outs, k) = Self::outcomes(s, a);
                    let mut q = 0.0;
                    for &(t, p) in &outs[..k] {
                        if p == 0.0 {
                            continue;
                        }
                        if t == SubState::KILLED {
                            q += p * 100.0;
                        } else {
                            q += p * self.discount * v[Self::index(&t)];
                        }
                    }
                    best = best.max(q);
                }
                moved = moved.max((best - v[i]).abs());
                v[i] = best;
            }
            if moved < 1e-10 {
                break;
            }
        }
        v
    }

    /// The beam (0..8) toward a relative position, by angle counter-clockwise from east.
    fn beam(rel: (i32, i32)) -> usize {
        let mut angle = f64::from(rel.1).atan2(f64::from(rel.0));
        while angle <= 0.0 {
            angle += 2.0 * std::f64::consts::PI;
        }
        let b = (8.0 * angle / (2.0 * std::f64::consts::PI)).ceil();
        // b lies in (0, 8]; the clamp keeps the conversion exact.
        let b = b.clamp(1.0, 8.0);
        (1..=8u8)
            .find(|&k| b <= f64::from(k))
            .map_or(7, |k| usize::from(k) - 1)
    }

    /// The reading's distributions after action `a` into `next`: the beam toward the target
    /// (if any) with its mean and deviation, and the other beams' mean and deviation.
    fn reading(a: usize, next: &SubState) -> (Option<usize>, (f64, f64), (f64, f64)) {
        let rel = (next.target.0 - next.own.0, next.target.1 - next.own.1);
        let dist = f64::from(rel.0 * rel.0 + rel.1 * rel.1).sqrt();
        if a == Self::PING {
            (
                Some(Self::beam(rel)),
                (dist, ACTIVE_STD),
                (f64::from(SIZE), ACTIVE_STD),
            )
        } else if dist <= PASSIVE_DETECT_RADIUS {
            (
                Some(Self::beam(rel)),
                (dist, PASSIVE_DETECTED_STD),
                (PASSIVE_DETECT_RADIUS, PASSIVE_STD),
            )
        } else {
            (
                None,
                (PASSIVE_DETECT_RADIUS, PASSIVE_STD),
                (PASSIVE_DETECT_RADIUS, PASSIVE_STD),
            )
        }
    }

    /// The density of reading `z` after action `a` into `next`.
    pub fn density(&self, z: &[f64; 8], a: usize, next: &SubState) -> f64 {
        let (beam, on, off) = Self::reading(a, next);
        let pdf = |x: f64, (m, sd): (f64, f64)| {
            let u = (x - m) / sd;
            (-0.5 * u * u).exp() / (sd * (2.0 * std::f64::consts::PI).sqrt())
        };
        z.iter()
            .enumerate()
            .map(|(i, &x)| pdf(x, if Some(i) == beam { on } else { off }))
            .product()
    }
}

impl Default for SubHunt {
    fn default() -> Self {
        Self::new()
    }
}

impl Pomdp for SubHunt {
    type State = SubState;
    type Obs = Continuous<[f64; 8]>;

    fn num_actions(&self) -> usize {
        6
    }

    fn discount(&self) -> f64 {
        self.discount
    }

    fn step(
        &self,
        s: &SubState,
        a: usize,
        rng: &mut Stream,
    ) -> Result<Step<SubState, Continuous<[f64; 8]>>> {
        check_action(self, a)?;
        if !Self::valid(s) || Self::is_terminal(s) {
            return Err(Error::UnknownState {
                state: format!(
                    "{s:?} (a state steps when its cells lie in 1..=20, its goal in 0..4 and \
                     the episode has not ended)"
                ),
                states: Self::n_states(),
            });
        }
        let (outs, k) = Self::outcomes(s, a);
        let mut u = rng.random::<f64>();
        let mut next = outs[k - 1].0;
        for &(t, p) in &outs[..k] {
            if u < p {
                next = t;
                break;
            }
            u -= p;
        }
        let (reward, terminal) = if next == SubState::KILLED {
            (100.0, true)
        } else {
            (0.0, Self::escaped(&next))
        };
        let mut z = [0.0; 8];
        if !terminal {
            let (beam, on, off) = Self::reading(a, &next);
            for (i, zi) in z.iter_mut().enumerate() {
                let (m, sd) = if Some(i) == beam { on } else { off };
                let e: f64 = StandardNormal.sample(rng);
                *zi = m + sd * e;
            }
        }
        Ok(Step {
            next,
            reward,
            obs: Continuous(z),
            terminal,
        })
    }

    fn scored_step(
        &self,
        s: &SubState,
        a: usize,
        obs: Continuous<[f64; 8]>,
        rng: &mut Stream,
    ) -> Result<Scored<SubState, Continuous<[f64; 8]>>> {
        let out = self.step(s, a, rng)?;
        let like = if out.terminal {
            0.0
        } else {
            self.density(&obs.0, a, &out.next)
        };
        Ok((out, like))
    }

    fn initial_belief(&self) -> Vec<(SubState, f64)> {
        let mut out = Vec::with_capacity(80);
        for goal in 0..4u8 {
            let (dx, dy) = DIR[usize::from(goal)];
            for start in 1..=SIZE {
                let target = if dx == 0 {
                    (start, if dy > 0 { 1 } else { SIZE })
                } else {
                    (if dx > 0 { 1 } else { SIZE }, start)
                };
                out.push((
                    SubState {
                        own: (10, 10),
                        target,
                        goal,
                        aware: false,
                    },
                    1.0,
                ));
            }
        }
        out
    }

    fn max_reward(&self) -> f64 {
        100.0
    }

    fn best_worst_action(&self) -> ValuedAction {
        ValuedAction {
            action: Self::PING,
            value: 0.0,
        }
    }

    /// V* of the fully observed problem at `s`.
    fn state_upper_bound(&self, s: &SubState) -> Option<f64> {
        if !Self::valid(s) {
            return None;
        }
        if Self::is_terminal(s) {
            return Some(0.0);
        }
        Some(self.values[Self::index(s)])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    #[test]
    fn states_round_trip_through_their_index() {
        for i in [0, 1, 7, 12_345, 1_279_999] {
            assert_eq!(SubHunt::index(&SubHunt::state_of(i)), i);
        }
        assert_eq!(SubHunt::index(&SubState::KILLED), 1_280_000);
    }

    /// The value iteration's V* of the start is what acting greedily on it earns with the
    /// state in view: 4,000 episodes within 4 standard errors.
    #[test]
    fn the_fully_observed_values_are_what_their_greedy_policy_earns() {
        let p = SubHunt::new();
        let b0 = p.initial_belief();
        let v0 = b0
            .iter()
            .map(|(s, _)| p.state_upper_bound(s).unwrap())
            .sum::<f64>()
            / b0.len() as f64;
        let q = |s: &SubState, a: usize| -> f64 {
            let (outs, k) = SubHunt::outcomes(s, a);
            outs[..k]
                .iter()
                .map(|&(t, pr)| {
                    if t == SubState::KILLED {
                        pr * 100.0
                    } else {
                        pr * p.discount * p.state_upper_bound(&t).unwrap()
                    }
                })
                .sum()
        };
        let n = 4000;
        let mut returns = Vec::with_capacity(n);
        for i in 0..n {
            let mut rng = crate::rng::stream(77, i as u64, 0);
            let mut s = b0[rng.random_range(0..b0.len())].0;
            let (mut ret, mut disc) = (0.0, 1.0);
            for _ in 0..100 {
                let a = (0..6)
                    .max_by(|&a, &b| q(&s, a).total_cmp(&q(&s, b)))
                    .unwrap();
                let out = p.step(&s, a, &mut rng).unwrap();
                ret += disc * out.reward;
                if out.terminal {
                    break;
                }
                disc *= p.discount;
                s = out.next;
            }
            returns.push(ret);
        }
        let mean = returns.iter().sum::<f64>() / n as f64;
        let var = returns.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let se = (var / n as f64).sqrt();
        assert!((mean - v0).abs() <= 4.0 * se, "{mean} ± {se} vs V* {v0}");
        assert!(v0 > 50.0 && v0 < 100.0, "{v0}");
    }

    #[test]
    fn states_off_the_grid_and_ended_episodes_do_not_step() {
        let p = SubHunt {
            discount: 0.99,
            values: vec![0.0; SubHunt::n_states()],
        };
        let mut rng = crate::rng::stream(2, 0, 0);
        let mut s = p.initial_belief()[0].0;
        assert!(p.step(&s, 0, &mut rng).is_ok());
        for bad in [
            SubState::KILLED,
            SubState { goal: 7, ..s },
            SubState {
                target: (0, 21),
                ..s
            },
        ] {
            assert!(matches!(
                p.step(&bad, 0, &mut rng),
                Err(Error::UnknownState { .. })
            ));
        }
        s.own = (99, 1);
        assert_eq!(p.state_upper_bound(&s), None);
    }

    #[test]
    fn beams_follow_the_angle_counter_clockwise_from_east() {
        assert_eq!(SubHunt::beam((2, 1)), 0); // 27°: (0, 45]
        assert_eq!(SubHunt::beam((0, 1)), 1); // 90°
        assert_eq!(SubHunt::beam((-1, 0)), 3); // 180°
        assert_eq!(SubHunt::beam((1, 0)), 7); // 0° counts as 360°
        assert_eq!(SubHunt::beam((1, -1)), 6); // 315°: (270, 315]
    }
}
