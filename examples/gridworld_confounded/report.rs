//! Scoring GridWorldConfounded episodes: how they ended, which way the robot went, and the
//! stationary policy a planner executes. Included by the example and by `tests/causal/bridge.rs`.

use cardespot::Result;
use cardespot::models::gridworld::{Grid, Outcome, Pos};
use cardespot::planner::{Despot, LowerBound, UpperBound};
use cardespot::pomdp::{FinitePomdp, ParticleBelief};

/// Key of the per-state search seeds of [`greedy_policy`] (the value the library used when
/// this code lived there, so the example's figures reproduce).
const POLICY_STATES: u64 = 0x70;

/// How an episode ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) enum Ending {
    /// The robot reached the goal.
    Goal,
    /// It left the grid or hit an occupied cell.
    Collision,
    /// It ran out of steps.
    OutOfSteps,
}

/// Which way the robot went.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) enum Route {
    /// Up the left column, through the influence cell (0,2).
    LeftColumn,
    /// The right-hand detour: it entered the rightmost column and never the influence cell.
    RightDetour,
    /// Neither: the episode ended (a drift into a wall) before either.
    Undecided,
}

/// How an episode in `world` that visited the cells `states` (the start first) ended;
/// `terminated` says whether its last step ended it.
pub(crate) fn ending(world: &Grid, states: &[Pos], terminated: bool) -> Ending {
    match states.last().map(|s| world.outcome(*s)) {
        Some(Outcome::Goal) if terminated => Ending::Goal,
        Some(Outcome::Collision) if terminated => Ending::Collision,
        _ => Ending::OutOfSteps,
    }
}

/// Which way an episode that visited the cells `states` went.
pub(crate) fn route(world: &Grid, states: &[Pos]) -> Route {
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
pub(crate) fn greedy_policy<P, L, U>(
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
                    cardespot::rng::derive_seed(seed, POLICY_STATES, i as u64),
                )?
                .action)
        })
        .collect()
}
