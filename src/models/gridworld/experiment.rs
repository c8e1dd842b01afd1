//! Scoring GridWorldConfounded episodes: how they ended and which way the robot went.

use crate::error::Result;
use crate::planner::{Despot, LowerBound, UpperBound};
use crate::pomdp::{FinitePomdp, ParticleBelief};

use super::{Grid, Outcome, Pos};

/// How an episode ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Ending {
    /// The robot reached the goal.
    Goal,
    /// It left the grid or hit an occupied cell.
    Collision,
    /// It ran out of steps.
    OutOfSteps,
}

/// Which way the robot went.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Route {
    /// Up the left column, through the influence cell (0,2).
    LeftColumn,
    /// The right-hand detour: it entered the rightmost column and never the influence cell.
    RightDetour,
    /// Neither: the episode ended (a drift into a wall) before either.
    Undecided,
}

/// How an episode in `world` that visited the cells `states` (the start first) ended;
/// `terminated` says whether its last step ended it.
pub fn ending(world: &Grid, states: &[Pos], terminated: bool) -> Ending {
    match states.last().map(|s| world.outcome(*s)) {
        Some(Outcome::Goal) if terminated => Ending::Goal,
        Some(Outcome::Collision) if terminated => Ending::Collision,
        _ => Ending::OutOfSteps,
    }
}

/// Which way an episode that visited the cells `states` went.
pub fn route(world: &Grid, states: &[Pos]) -> Route {
    let right = world.width() - 1;
    if states.iter().any(|s| world.is_influenced(*s)) {
        Route::LeftColumn
    } else if states.iter().any(|s| s.x == right && world.on_grid(*s)) {
        Route::RightDetour
    } else {
        Route::Undecided
    }
}

/// The stationary policy a planner executes: its action at every state of `model`, each from
/// one search with a seed derived from `seed` and the state's index.
///
/// # Errors
/// The planner's errors.
pub fn greedy_policy<P, L, U>(
    planner: &mut Despot<P, L, U>,
    model: &P,
    seed: u64,
) -> Result<Vec<usize>>
where
    P: FinitePomdp,
    L: LowerBound<P>,
    U: UpperBound<P>,
{
    (0..model.num_states())
        .map(|i| {
            let s = model.state_from_index(i);
            let belief = ParticleBelief::from_weighted(vec![(s, 1.0)])?;
            Ok(planner
                .search(
                    model,
                    &belief,
                    crate::rng::derive_seed(seed, crate::rng::keys::GRIDWORLD_DATASETS, i as u64),
                )?
                .action)
        })
        .collect()
}
