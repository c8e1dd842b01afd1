//! The causal bridge: a one-step SCM as a POMDP whose transitions and observations are
//! interventional (CAR-DESPOT), observational (OAR-DESPOT) or counterfactual.
//!
//! A user writes the step as a `#[model]` (the paper's SCM-POMDP: state, action, successor,
//! observation and reward are variables of one SCM), describes it once with
//! [`CausalProblem`], then builds a planner's model by choosing the semantics and how
//! transitions are computed:
//!
//! | | [`tabulate`](PomdpBuilder::tabulate) (a finite list of states) | [`sampled`](PomdpBuilder::sampled) (any states) |
//! |---|---|---|
//! | [`Interventional`] | P(S′, Z \| S, do(A)) by enumeration or importance sampling | one run under `do(A = a)` per step |
//! | [`Observational`] | P(S′, Z \| S, A = a), conditioning on the action | rejection sampling of runs with A = a |
//! | [`Counterfactual`] | P(S′_a, Z_a \| S, A′ = a′) by the twin-world SCM | the twin-world run, accepted with P(a′) |
//!
//! A tabulated model is a [`FinitePomdp`](crate::pomdp::FinitePomdp) (exact Bayes beliefs,
//! the MDP bound, the exact solvers of [`pomdp::exact`](crate::pomdp::exact)); a sampled one
//! is a [`Pomdp`](crate::pomdp::Pomdp) only, with particle-filter beliefs (the compiler refuses
//! the exact tools for it, saying what to use instead).
//!
//! # What each planner believes
//!
//! The observation site's likelihood under the model's semantics drives the beliefs. The
//! world itself is always the true SCM with the executed action as `do(A = a)` (the agent
//! acts deliberately), evaluated by [`pomdp::evaluate_in`](crate::pomdp::evaluate_in): each
//! planner only receives observations and keeps its own belief.
//!
//! - **CAR** (interventional) predicts P(S′, Z | s, do(a)). Its own choice says nothing about
//!   the confounders: its belief about a hidden confounder moves only with what it observes.
//! - **OAR** (observational) predicts P(S′, Z | s, A = a): it reads its own choice as the
//!   reflex's, so choosing `a` is evidence for the confounder values under which the reflex
//!   picks `a` — a self-delusion that enters both its predictions and its belief updates.
//! - **Counterfactual** feels its reflex a′ before acting (an observation: the reflex is drawn
//!   from the SCM, by the world too) and predicts P(S′_a, Z_a | s, A′ = a′): the reflex is
//!   real evidence about the step's confounders, which it then overrides.
//!
//! **Persistent confounders.** A confounder that lasts over steps (a regime, wind, a worn
//! actuator) is part of the state: the step draws its current value from the previous one
//! (`let wind = sample!(w.wind_given(s.wind))`), the reflex and the outcome depend on it, and
//! the successor carries it on. Beliefs over it then update from every observation. Because
//! the step's draw of the confounder sits on the back-door path A ← wind → S′, OAR's
//! self-delusion persists: believing that choosing `a` means the regime is on, it also
//! believes the regime stays on. A confounder that is only read from the state (drawn after
//! the action, or not at all within the step) is blocked by conditioning on the state: then
//! [`confounders`](TabulatedPomdp::confounders) is empty and OAR and CAR coincide.
//!
//! # Rooms
//!
//! | file | idea |
//! |---|---|
//! | `problem`, `parts` | [`CausalProblem`], the builder: the step, its action, observation, reward, terminal rule, start, γ and hooks, given once |
//! | `step` | [`CausalStep`], the problem as the bridge reads it, and [`PomdpBuilder`], the problem with its semantics chosen |
//! | `sites` | the problem validated and its sites resolved against the step's static graph |
//! | `semantics` | [`Interventional`], [`Observational`], [`Counterfactual`]: the run each predicts an action with, and each one's planner state and observation |
//! | `run` | one run of the step under the bridge's handler, twin worlds included |
//! | `core` | the resolved problem both back-ends hold |
//! | `tabulated` | [`TabulatedPomdp`]: the SCM → table compiler and its one `Pomdp` impl |
//! | `sampled` | [`SampledPomdp`]: every step sampled from the SCM, one `Pomdp` impl |
//!
//! ```
//! use cardespot::causal::{CausalProblem, CausalStep};
//! use cardespot::models::gridworld::{Action, Grid, Pos, grid_problem, grid_step};
//!
//! let world = Grid::paper();
//! let problem = grid_problem(&world, |s: &Pos| grid_step(&world, *s));
//! let car = problem.interventional().tabulate(world.cells())?;
//! let oar = problem.observational().tabulate(world.cells())?;
//! // The SCM's graph shows the back-door path through the orientation error.
//! assert_eq!(car.confounders(), &["u"]);
//! let goal = |m: &[cardespot::pomdp::JointOutcome<Pos, Pos>]| {
//!     m.iter().find(|t| t.next == world.goal()).map_or(0.0, |t| t.prob)
//! };
//! let p_do = goal(&car.transition(&Pos::new(0, 2), Action::Up)?);
//! let p_see = goal(&oar.transition(&Pos::new(0, 2), Action::Up)?);
//! assert!((p_do - 0.73).abs() < 1e-12 && (p_see - 0.0445 / 0.21).abs() < 1e-12);
//! # Ok::<(), cardespot::Error>(())
//! ```

mod core;
mod parts;
mod problem;
mod run;
mod sampled;
mod semantics;
mod sites;
mod step;
mod tabulated;

pub use parts::ObservationValue;
pub use problem::CausalProblem;
pub use sampled::{DEFAULT_MAX_TRIES, SampledPomdp};
pub use semantics::{
    Counterfactual, Interventional, Observational, ReflexObs, ReflexState, Semantics,
};
pub use step::{CausalStep, PomdpBuilder};
pub use tabulated::{Inference, NeverTaken, TabulatedPomdp};
