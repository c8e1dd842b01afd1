//! GridWorldConfounded (Cannizzaro & Kunze, section V-A): a robot on a grid whose orientation
//! sensor an unseen electromagnet disturbs, so the same hidden orientation error U both makes
//! the robot flinch (its reactive action A) and bends where it goes (S′): a confounder.
//!
//! The layout is a value ([`Grid::from_ascii`]); [`Grid::paper`] is the paper's:
//!
//! ```text
//! G . .     y = 3   goal (0,3)
//! I M .     y = 2   the magnet at (1,2) is occupied; its influence is the cell (0,2)
//! . . .     y = 1
//! S . .     y = 0   start (0,0)
//! ```
//!
//! One step is the SCM [`grid_step`]:
//!
//! ```text
//! U      ~ P(U)                     orientation error ∈ {−90°, 0°, +90°}, P = [0.1, 0.8, 0.1]
//! A      ~ P(A | U)  at (0,2)       the reactive action; uniform elsewhere
//! drift  ~ [0.90, 0.05, 0.05]       straight, or veer left / right of the heading
//! ΔS     := f(heading(A) + U·[s ∈ influence], drift)
//! S′     := S + ΔS
//! ```
//!
//! ```
//! use cardespot::prelude::*;
//! use cardespot::models::gridworld::{grid_step, Action, Grid, Pos, Shift};
//!
//! let world = Grid::paper();
//! let step = grid_step(&world, Pos::new(0, 2));
//! let doing = step.intervene(values! { a => Action::Up }).enumerate()?;
//! let seeing = step.condition(values! { a => Action::Up }).enumerate()?;
//! let up_do = doing.site_probability("delta", Shift::North)?;
//! let up_see = seeing.site_probability("delta", Shift::North)?;
//! assert!((up_do - 0.73).abs() < 1e-12);
//! assert!((up_see - 0.0445 / 0.21).abs() < 1e-12);
//! # Ok::<(), cardespot::Error>(())
//! ```

mod grid;
pub mod learning;
mod problem;
mod types;

pub use grid::{Dynamics, Grid, Outcome, PAPER_MAP};
pub use problem::{LearnedDynamics, LearnedStep, grid_problem, learned_step};
pub use types::{Action, Drift, OrientationError, Pos, Shift};

use crate::dist::Delta;
use crate::model;

/// One time step of GridWorldConfounded as a structural causal model: from cell `s`, returns
/// the successor position (possibly off the grid or occupied: the episode then ends).
///
/// Sites: `u` (orientation error, exogenous), `a` (the reactive action, caused by `u` in the
/// influence cell), `drift` (actuator noise, exogenous), `delta` (the relative transition ΔS,
/// a deterministic function of the others, kept as a site so it can be learned).
#[model]
pub fn grid_step(world: &Grid, s: Pos) -> Pos {
    let u = sample!(world.orientation_error());
    let a = sample!(world.reactive_policy(s, u));
    let drift = sample!(world.drift());
    let delta = sample!(Delta::new(world.shift(s, a, u, drift)));
    s.shifted(delta)
}
