//! Embedding a planner in a host program: the host owns the world simulator and the belief
//! filter, and drives a planner step by step through the public [`Planner`] interface only.
//!
//! The host is a robot in a corridor of 12 cells that does not know where it is. It can move
//! left or right (a move fails with probability 0.1) and stop; a door sensor reads the doors
//! at cells 1, 4 and 8 correctly with probability 0.85. Stopping at cell 10 earns +20,
//! stopping elsewhere −20, and every move costs 1. The host's world and its histogram filter
//! are its own code; the planner only sees the model (a [`Pomdp`]) and the belief the filter
//! hands it. Which planner runs is one line (`make_planner`); both roll out the model's
//! [`default_action`](Pomdp::default_action) hook (head for the goal).
//!
//! ```sh
//! cargo run --release --example embed                      # both planners, 100 episodes each
//! cargo run --release --example embed -- --planner pomcp --episodes 20 --verbose
//! ```

use std::time::{Duration, Instant};

use cardespot::planner::{
    Budget, DefaultPolicyLowerBound, Despot, DespotConfig, ModelPolicy, ModelUpperBound, Pomcp,
    PomcpConfig,
};
use cardespot::pomdp::{ParticleBelief, Planner, Pomdp, Step, ValuedAction, check_action};
use cardespot::rand::{RngExt, SeedableRng};
use cardespot::rng::Stream;
use cardespot::{Error, Result};
use clap::Parser;

const CELLS: usize = 12;
const DOORS: [usize; 3] = [1, 4, 8];
const GOAL: usize = 10;
const MOVE_OK: f64 = 0.9;
const SENSOR_OK: f64 = 0.85;

const LEFT: usize = 0;
const RIGHT: usize = 1;
const STOP: usize = 2;

/// The planner's model of the corridor: the library's [`Pomdp`] trait, nothing more.
struct Corridor;

impl Corridor {
    fn door(cell: usize) -> bool {
        DOORS.contains(&cell)
    }

    fn moved(cell: usize, a: usize) -> usize {
        match a {
            LEFT => cell.saturating_sub(1),
            RIGHT => (cell + 1).min(CELLS - 1),
            _ => cell,
        }
    }
}

impl Pomdp for Corridor {
    type State = usize;
    /// The door sensor's reading.
    type Obs = bool;

    fn num_actions(&self) -> usize {
        3
    }

    fn discount(&self) -> f64 {
        0.95
    }

    fn step(&self, s: &usize, a: usize, rng: &mut Stream) -> Result<Step<usize, bool>> {
        check_action(self, a)?;
        if a == STOP {
            let reward = if *s == GOAL { 20.0 } else { -20.0 };
            return Ok(Step {
                next: *s,
                reward,
                obs: false,
                terminal: true,
            });
        }
        let next = if rng.random::<f64>() < MOVE_OK {
            Self::moved(*s, a)
        } else {
            *s
        };
        let obs = Self::door(next) == (rng.random::<f64>() < SENSOR_OK);
        Ok(Step {
            next,
            reward: -1.0,
            obs,
            terminal: false,
        })
    }

    fn initial_belief(&self) -> Vec<(usize, f64)> {
        (0..CELLS).map(|c| (c, 1.0)).collect()
    }

    fn max_reward(&self) -> f64 {
        20.0
    }

    fn best_worst_action(&self) -> ValuedAction {
        ValuedAction {
            action: LEFT,
            value: -1.0,
        }
    }

    /// Rollouts (both planners') head for the goal from the first state and stop there: a
    /// policy for a robot that knew where it was.
    fn default_action(&self, states: &[usize], _rng: &mut Stream) -> Option<usize> {
        let s = *states.first()?;
        Some(match s.cmp(&GOAL) {
            std::cmp::Ordering::Less => RIGHT,
            std::cmp::Ordering::Greater => LEFT,
            std::cmp::Ordering::Equal => STOP,
        })
    }

    /// Walking straight to the goal and stopping, as if the robot knew where it was.
    fn state_upper_bound(&self, s: &usize) -> Option<f64> {
        let d = s.abs_diff(GOAL) as i32;
        let g = self.discount();
        Some(-(1.0 - g.powi(d)) / (1.0 - g) + 20.0 * g.powi(d))
    }
}

/// The host's world: its own state and its own random numbers.
struct World {
    cell: usize,
    rng: Stream,
}

impl World {
    fn new(seed: u64) -> Self {
        let mut rng = Stream::seed_from_u64(seed);
        let cell = rng.random_range(0..CELLS);
        Self { cell, rng }
    }

    /// Executes `a`: (reward, sensor reading, whether the episode ended).
    fn execute(&mut self, a: usize) -> (f64, bool, bool) {
        if a == STOP {
            return (if self.cell == GOAL { 20.0 } else { -20.0 }, false, true);
        }
        if self.rng.random::<f64>() < MOVE_OK {
            self.cell = Corridor::moved(self.cell, a);
        }
        let reading = Corridor::door(self.cell) == (self.rng.random::<f64>() < SENSOR_OK);
        (-1.0, reading, false)
    }
}

/// The host's belief filter: an exact histogram over cells.
struct Histogram {
    p: [f64; CELLS],
}

impl Histogram {
    fn uniform() -> Self {
        Self {
            p: [1.0 / CELLS as f64; CELLS],
        }
    }

    fn update(&mut self, a: usize, reading: bool) -> Result<()> {
        let mut next = [0.0; CELLS];
        for (c, &p) in self.p.iter().enumerate() {
            next[Corridor::moved(c, a)] += p * MOVE_OK;
            next[c] += p * (1.0 - MOVE_OK);
        }
        for (c, q) in next.iter_mut().enumerate() {
            let right = Corridor::door(c) == reading;
            *q *= if right { SENSOR_OK } else { 1.0 - SENSOR_OK };
        }
        let total: f64 = next.iter().sum();
        if total <= 0.0 {
            return Err(Error::InvalidBelief("no cell explains the reading".into()));
        }
        self.p = next.map(|q| q / total);
        Ok(())
    }

    /// The belief in the planner's terms.
    fn to_belief(&self) -> Result<ParticleBelief<usize>> {
        ParticleBelief::from_weighted(
            (0..CELLS)
                .filter(|&c| self.p[c] > 0.0)
                .map(|c| (c, self.p[c]))
                .collect(),
        )
    }
}

#[derive(Parser, Debug)]
#[command(about = "A host program driving DESPOT or POMCP step by step")]
struct Args {
    /// `despot`, `pomcp` or `both`.
    #[arg(long, default_value = "both")]
    planner: String,
    /// Episodes per planner.
    #[arg(long, default_value_t = 100)]
    episodes: u64,
    /// Planning time per step, in milliseconds.
    #[arg(long, default_value_t = 20)]
    ms: u64,
    /// Print every step of the first episode.
    #[arg(long)]
    verbose: bool,
}

/// The one line that chooses the planner: both implement `Planner<Corridor>`.
fn make_planner(name: &str, budget: Budget) -> Result<Box<dyn Planner<Corridor>>> {
    Ok(match name {
        "despot" => Box::new(Despot::for_model(
            &Corridor,
            DespotConfig::default().budget(budget).depth(40),
            DefaultPolicyLowerBound::new(ModelPolicy),
            ModelUpperBound,
        )?),
        "pomcp" => Box::new(Pomcp::for_model(
            &Corridor,
            PomcpConfig::default().budget(budget).depth(40),
        )?),
        other => {
            return Err(Error::InvalidConfig {
                param: "planner",
                reason: format!("unknown planner `{other}`: use despot or pomcp"),
            });
        }
    })
}

/// One episode: the host's loop. Returns (discounted return, steps, reached the goal, time).
fn episode(
    planner: &mut dyn Planner<Corridor>,
    seed: u64,
    verbose: bool,
) -> Result<(f64, usize, bool, Duration)> {
    let model = Corridor;
    let mut world = World::new(seed);
    let mut filter = Histogram::uniform();
    let (mut ret, mut disc, mut time) = (0.0, 1.0, Duration::ZERO);
    planner.reset();
    for t in 0..60 {
        let belief = filter.to_belief()?;
        let t0 = Instant::now();
        let info = planner.plan(&model, &belief, seed.wrapping_mul(1000) + t)?;
        time += t0.elapsed();
        let at = world.cell;
        let (reward, reading, done) = world.execute(info.action);
        ret += disc * reward;
        disc *= model.discount();
        if verbose {
            let best = (0..CELLS)
                .max_by(|a, b| filter.p[*a].total_cmp(&filter.p[*b]))
                .unwrap_or(0);
            println!(
                "  t={t:>2} at {at:>2} (believed {best:>2}, p {:.2}): {} → reward {reward:>5.1}, door reads {reading}",
                filter.p[best],
                ["left", "right", "stop"][info.action]
            );
        }
        if done {
            return Ok((ret, t as usize + 1, reward > 0.0, time));
        }
        planner.observe(info.action, &reading);
        filter.update(info.action, reading)?;
    }
    Ok((ret, 60, false, time))
}

fn main() -> Result<()> {
    let args = Args::parse();
    let budget = Budget::Time(Duration::from_millis(args.ms));
    let names: Vec<&str> = match args.planner.as_str() {
        "both" => vec!["despot", "pomcp"],
        one => vec![one],
    };
    println!(
        "A corridor of {CELLS} cells, doors at {DOORS:?}, goal {GOAL}; {} ms per step, {} \
         episodes per planner (the same world seeds for each).",
        args.ms, args.episodes
    );
    for name in names {
        let mut planner = make_planner(name, budget)?;
        let mut returns = Vec::new();
        let (mut steps, mut goals, mut time) = (0, 0, Duration::ZERO);
        for e in 0..args.episodes {
            let verbose = args.verbose && e == 0;
            if verbose {
                println!("{name}, episode 0:");
            }
            let (r, n, goal, t) = episode(planner.as_mut(), e, verbose)?;
            returns.push(r);
            steps += n;
            goals += usize::from(goal);
            time += t;
        }
        let n = returns.len() as f64;
        let mean = returns.iter().sum::<f64>() / n;
        let var = returns.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
        println!(
            "{name:>6}: mean discounted return {mean:.2} ± {:.2}, stopped at the goal in \
             {goals}/{}, {:.1} steps per episode, {:.1} ms planning per step",
            (var / n).sqrt(),
            returns.len(),
            steps as f64 / n,
            time.as_secs_f64() * 1e3 / steps.max(1) as f64
        );
    }
    Ok(())
}
