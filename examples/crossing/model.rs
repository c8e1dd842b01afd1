//! The windy crossing: a continuous-state confounded causal POMDP, written with the public API
//! only.
//!
//! A robot at (0, 0) must reach the far bank (x ≥ 4.5). The short way crosses a narrow bridge
//! (|y| ≤ 0.5 over the river at 1.5 ≤ x ≤ 3, which runs up to y = 3); the long way goes round
//! the river's head (north to y ≥ 3, then east). A **gust** regime — hidden, and lasting: it
//! stays with probability 0.85 from one step to the next and starts with probability 0.02 —
//! pushes the robot 0.6 m south per step over the windy flats (0.5 ≤ x ≤ 3.5, y < 3). It is a
//! confounder: the robot's reactive controller hurries east in a gust, so in logged behaviour
//! "east" goes with being blown into the river. The robot knows its pose only through a GPS: one
//! that reports its 0.5 m cell, often one cell off (for the discrete planners), or the raw one,
//! the pose plus Gaussian noise (`crossing_problem_raw`, a real-valued 2-D reading).

use cardespot::causal::{CausalProblem, CausalStep};
use cardespot::dist::{Distribution, MultivariateNormal};
use cardespot::nalgebra::{SMatrix, SVector};
use cardespot::pomdp::Continuous;
use cardespot::prelude::*;
use cardespot::rand::RngExt;

/// A move of one metre.
#[derive(Category, Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) enum Move {
    /// +x.
    East,
    /// +y.
    North,
    /// −y.
    South,
    /// −x.
    West,
}

/// The state: a continuous pose and whether a gust is on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Robot {
    /// East, in metres.
    pub x: f64,
    /// North, in metres.
    pub y: f64,
    /// Whether a gust is blowing (never observed).
    pub gust: bool,
}

/// A 0.5 m cell of the map: what the GPS reports. `#[derive(SiteValue)]` makes it a site
/// value (one packed code, no allocation).
#[derive(SiteValue, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct Cell {
    /// Column (east).
    pub x: i64,
    /// Row (north).
    pub y: i64,
}

/// The GPS: the robot's 0.5 m cell, off by one cell in each axis with probability 0.1 either
/// way (independently). A user-defined distribution over cells.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Gps {
    cell: Cell,
}

/// The cell of a coordinate.
pub(crate) fn cell_of(v: f64) -> i64 {
    (v / CELL).round() as i64
}

/// The GPS's cell size, in metres.
pub(crate) const CELL: f64 = 0.5;

impl Gps {
    fn offset<G: cardespot::rand::Rng + ?Sized>(rng: &mut G) -> i64 {
        let u: f64 = rng.random();
        if u < 0.1 {
            -1
        } else if u < 0.2 {
            1
        } else {
            0
        }
    }

    fn axis_prob(d: i64) -> f64 {
        match d {
            0 => 0.8,
            -1 | 1 => 0.1,
            _ => 0.0,
        }
    }
}

impl Distribution<f64> for Gps {
    type Value = Cell;

    fn name(&self) -> &'static str {
        "Gps"
    }

    fn sample<G: cardespot::rand::Rng + ?Sized>(&self, rng: &mut G) -> Cell {
        let dx = Self::offset(rng);
        let dy = Self::offset(rng);
        Cell {
            x: self.cell.x + dx,
            y: self.cell.y + dy,
        }
    }

    fn log_prob(&self, z: &Cell) -> f64 {
        (Self::axis_prob(z.x - self.cell.x) * Self::axis_prob(z.y - self.cell.y)).ln()
    }
}

/// The crossing's dynamics and layout.
#[derive(Clone, Debug)]
pub(crate) struct Crossing {
    gust: [Categorical<bool>; 2],
    reflex: [Categorical<Move>; 2],
    noise: Normal,
    /// How far a gust pushes the robot south per step on the flats.
    pub push: f64,
}

/// Where a pose is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Place {
    /// On land or the bridge.
    Land,
    /// In the river.
    River,
    /// Off the map.
    Away,
    /// On the far bank.
    Goal,
}

impl Crossing {
    /// The crossing of the example.
    pub(crate) fn new() -> Result<Crossing> {
        let b = |p: f64| Categorical::<bool>::new(&[1.0 - p, p]);
        Ok(Crossing {
            // P(gust now | gust in the last step): it lasts.
            gust: [b(0.02)?, b(0.85)?],
            // The reactive controller, by gust: calm, it mostly heads north; in a gust it
            // hurries east.
            reflex: [
                Categorical::new(&[0.10, 0.60, 0.15, 0.15])?,
                Categorical::new(&[0.85, 0.05, 0.05, 0.05])?,
            ],
            noise: Normal::new(0.0, 0.1)?,
            push: 0.6,
        })
    }

    /// The gust now, given the last step's.
    pub(crate) fn gust_given(&self, before: bool) -> &Categorical<bool> {
        &self.gust[usize::from(before)]
    }

    /// The reactive controller's choice.
    pub(crate) fn reflex(&self, gust: bool) -> &Categorical<Move> {
        &self.reflex[usize::from(gust)]
    }

    /// Motion noise, per axis.
    pub(crate) fn noise(&self) -> &Normal {
        &self.noise
    }

    /// Whether `(x, y)` is on the windy flats.
    pub(crate) fn windy(x: f64, y: f64) -> bool {
        (0.5..=3.5).contains(&x) && y < 3.0
    }

    /// Where `(x, y)` is.
    pub(crate) fn place(x: f64, y: f64) -> Place {
        if x >= 4.5 {
            Place::Goal
        } else if !(-1.0..=4.5).contains(&x) || !(-2.0..=5.0).contains(&y) {
            Place::Away
        } else if (1.5..=3.0).contains(&x) && y < 3.0 && y.abs() > 0.5 {
            Place::River
        } else {
            Place::Land
        }
    }

    /// The pose after a move with noise `(dx, dy)` and, on the flats in a gust, the push.
    pub(crate) fn moved(&self, s: Robot, a: Move, gust: bool, dx: f64, dy: f64) -> Robot {
        let (mx, my) = match a {
            Move::East => (1.0, 0.0),
            Move::North => (0.0, 1.0),
            Move::South => (0.0, -1.0),
            Move::West => (-1.0, 0.0),
        };
        let (x, mut y) = (s.x + mx + dx, s.y + my + dy);
        if gust && Self::windy(x, y) {
            y -= self.push;
        }
        Robot { x, y, gust }
    }

    /// The GPS reading at a pose.
    pub(crate) fn gps(&self, s: &Robot) -> Gps {
        Gps {
            cell: Cell {
                x: cell_of(s.x),
                y: cell_of(s.y),
            },
        }
    }

    /// The raw GPS at a pose: the pose plus N(0, 0.2²) noise on each axis, independently.
    pub(crate) fn raw_gps(&self, s: &Robot) -> Result<MultivariateNormal<2>> {
        Ok(MultivariateNormal::new(
            SVector::<f64, 2>::new(s.x, s.y),
            SMatrix::<f64, 2, 2>::identity() * (GPS_SD * GPS_SD),
        )?)
    }

    /// −1 per move; +100 on the far bank; −50 in the river or off the map.
    pub(crate) fn reward(next: &Robot) -> f64 {
        -1.0 + match Self::place(next.x, next.y) {
            Place::Goal => 100.0,
            Place::River | Place::Away => -50.0,
            Place::Land => 0.0,
        }
    }

    /// Whether the episode ends at `next`.
    pub(crate) fn ends(next: &Robot) -> bool {
        Self::place(next.x, next.y) != Place::Land
    }

    /// The safe way round (the rollout policy): north along the near bank until past the
    /// river's head, then east.
    pub(crate) fn safe_way(s: &Robot) -> Move {
        if s.x < 1.0 && s.y < 3.5 || (1.5..=3.0).contains(&s.x) && s.y < 3.5 && s.y > 0.5 {
            Move::North
        } else {
            Move::East
        }
    }

    /// An upper bound on the discounted return from `s` at discount `gamma`: reaching the far
    /// bank as fast as a metre and a half a step allows (no move covers more), ignoring the
    /// river and the wind.
    pub(crate) fn optimistic_value(s: &Robot, gamma: f64) -> f64 {
        let n = ((4.5 - s.x) / 1.5).ceil().max(1.0);
        -(1.0 - gamma.powf(n)) / (1.0 - gamma) + 100.0 * gamma.powf(n - 1.0)
    }
}

/// One step of the crossing, as an SCM.
#[model]
pub(crate) fn crossing_step(c: &Crossing, s: Robot) -> Robot {
    let gust = sample!(c.gust_given(s.gust)); // the confounder, persisting
    let a = sample!(c.reflex(gust)); // the reflex: A ← gust
    let dx = sample!(c.noise());
    let dy = sample!(c.noise());
    let next = c.moved(s, a, gust, dx, dy); // S′ ← S, A, gust, noise
    let z = sample!(c.gps(&next)); // Z ← S′
    next
}

/// One step of the crossing with the raw GPS: the same SCM, the reading a 2-D Gaussian.
#[model]
pub(crate) fn crossing_step_raw(c: &Crossing, s: Robot) -> Robot {
    let gust = sample!(c.gust_given(s.gust));
    let a = sample!(c.reflex(gust));
    let dx = sample!(c.noise());
    let dy = sample!(c.noise());
    let next = c.moved(s, a, gust, dx, dy);
    let z = sample!(c.raw_gps(&next)?); // Z ← S′, real-valued
    next
}

/// The raw GPS's noise, in metres per axis.
pub(crate) const GPS_SD: f64 = 0.2;

/// The discount of the crossing.
pub(crate) const GAMMA: f64 = 0.95;

/// The start: (0, 0) ± 0.1 m, in a gust with probability 0.1, as `particles` prior draws.
fn start(c: &Crossing, particles: usize) -> Vec<(Robot, f64)> {
    let mut rng = cardespot::rng::stream(0x5354_4152, 0, 0);
    (0..particles)
        .map(|_| {
            let x = c.noise.sample(&mut rng);
            let y = c.noise.sample(&mut rng);
            let gust = rng.random::<f64>() < 0.1;
            (Robot { x, y, gust }, 1.0)
        })
        .collect()
}

/// The crossing as a causal POMDP, sampled (the pose is continuous), with the GPS of cells.
pub(crate) fn crossing_problem(
    c: &Crossing,
    particles: usize,
) -> impl CausalStep<State = Robot, Action = Move, Obs = Cell> + '_ {
    CausalProblem::new(move |s: &Robot| crossing_step(c, *s))
        .action::<Move>("a")
        .observation::<Cell>("z")
        .reward(|_: &Robot, _: Move, next: &Robot| Crossing::reward(next))
        .terminal(Crossing::ends)
        .upper_bound(|s: &Robot| Crossing::optimistic_value(s, GAMMA))
        .rollout(Crossing::safe_way)
        .initial_belief(start(c, particles))
        .discount(GAMMA)
        .reward_range(-51.0, 99.0)
}

/// The crossing with the raw GPS: the reading is the `SVector<f64, 2>` site `z`, observed as a
/// `Continuous<[f64; 2]>` and weighed by its density.
pub(crate) fn crossing_problem_raw(
    c: &Crossing,
    particles: usize,
) -> impl CausalStep<State = Robot, Action = Move, Obs = Continuous<[f64; 2]>> + '_ {
    CausalProblem::new(move |s: &Robot| crossing_step_raw(c, *s))
        .action::<Move>("a")
        .observation::<Continuous<[f64; 2]>>("z")
        .reward(|_: &Robot, _: Move, next: &Robot| Crossing::reward(next))
        .terminal(Crossing::ends)
        .upper_bound(|s: &Robot| Crossing::optimistic_value(s, GAMMA))
        .rollout(Crossing::safe_way)
        .initial_belief(start(c, particles))
        .discount(GAMMA)
        .reward_range(-51.0, 99.0)
}
