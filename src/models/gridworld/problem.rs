//! GridWorldConfounded as a causal POMDP (the ground-truth SCM or one whose dynamics were
//! learned), and the learned dynamics.

use crate::causal::{CausalProblem, CausalStep};
use crate::dist::Categorical;
use crate::effects::Model;
use crate::error::{Error, Result};
use crate::learn::Params;
use crate::model;

use super::{Action, Grid, OrientationError, Outcome, Pos, Shift};

/// GridWorldConfounded as a causal POMDP whose one-step SCM is `step` (the ground truth
/// [`grid_step`](super::grid_step), or [`learned_step`]): the action is the site `a`, the robot
/// observes the cell it reaches, +100 at the goal and −50 in a collision (both end the episode)
/// on top of −1 per move, γ = 0.95, every episode starting at the start cell.
///
/// ```
/// use cardespot::causal::CausalStep;
/// use cardespot::models::gridworld::{grid_problem, grid_step, Action, Grid, Pos};
///
/// let world = Grid::paper();
/// let car = grid_problem(&world, |s: &Pos| grid_step(&world, *s))
///     .interventional()
///     .tabulate(world.cells())?;
/// let up = car.transition(&Pos::new(0, 2), Action::Up)?;
/// assert!((up.iter().find(|t| t.next == world.goal()).unwrap().prob - 0.73).abs() < 1e-12);
/// # Ok::<(), cardespot::Error>(())
/// ```
pub fn grid_problem<'w, F, M>(
    world: &'w Grid,
    step: F,
) -> impl CausalStep<State = Pos, Action = Action, Obs = Pos> + 'w
where
    F: Fn(&Pos) -> M + Clone + Sync + 'w,
    M: Model<f64, Output = Pos>,
{
    CausalProblem::new(step)
        .action::<Action>("a")
        .observe(|_: &Pos, _: Action, next: &Pos| *next)
        .reward(move |_: &Pos, _: Action, next: &Pos| world.reward(*next))
        .terminal(move |next: &Pos| world.outcome(*next) != Outcome::Continue)
        .initial_belief([(world.start(), 1.0)])
        .discount(0.95)
}

/// Learned dynamics: P̂(U), P̂_UC(ΔS | A, U) and P̂_0(ΔS | A) as categoricals.
#[derive(Clone, Debug)]
pub struct LearnedDynamics {
    p_u: Categorical<OrientationError>,
    p_uc: Vec<Categorical<Shift>>,
    p_0: Vec<Categorical<Shift>>,
}

impl LearnedDynamics {
    /// From a parameter set of [`grid_learner`](super::learning::grid_learner) (fitted, or
    /// [`true_params`](super::learning::true_params)).
    ///
    /// # Errors
    /// [`Error::InvalidQuery`] naming a missing site; [`Error::InvalidParameter`] for a row that
    /// is not a probability vector.
    pub fn from_params(params: &Params) -> Result<Self> {
        let get = |site: &str| {
            params.get(site).ok_or_else(|| {
                Error::InvalidQuery(format!("the parameter set has no site `{site}`"))
            })
        };
        // A saved probability vector must be one (not merely non-negative weights): a file
        // whose vectors are off the simplex is an error naming the site, never renormalised.
        fn probs<T: crate::value::Category>(site: &str, v: &[f64]) -> Result<Categorical<T>> {
            Categorical::new(v).map_err(|e| {
                Error::InvalidQuery(format!(
                    "parameter `{site}` is not a probability vector of {} entries summing to 1: \
                     {e}",
                    T::COUNT.map_or_else(|| "any number of".to_string(), |n| n.to_string())
                ))
            })
        }
        let p_u = probs("p_u", get("p_u")?)?;
        let mut p_uc = Vec::with_capacity(12);
        for a in 0..4 {
            for u in 0..3 {
                let site = format!("p_uc[{a},{u}]");
                p_uc.push(probs(&site, get(&site)?)?);
            }
        }
        let mut p_0 = Vec::with_capacity(4);
        for a in 0..4 {
            let site = format!("p_0[{a}]");
            p_0.push(probs(&site, get(&site)?)?);
        }
        Ok(LearnedDynamics { p_u, p_uc, p_0 })
    }

    /// P̂(U).
    pub fn orientation_error(&self) -> &Categorical<OrientationError> {
        &self.p_u
    }

    /// P̂(ΔS | A, U) in (`influenced`) or out of the influence cell.
    pub fn shift(&self, influenced: bool, a: Action, u: OrientationError) -> &Categorical<Shift> {
        if influenced {
            &self.p_uc[a as usize * 3 + u as usize]
        } else {
            &self.p_0[a as usize]
        }
    }
}

/// One step of GridWorldConfounded with learned dynamics: the same causal structure as
/// [`grid_step`](super::grid_step), with ΔS drawn from the learned relative transition.
#[model]
pub fn learned_step(world: &Grid, dynamics: &LearnedDynamics, s: Pos) -> Pos {
    let u = sample!(dynamics.orientation_error());
    let a = sample!(world.reactive_policy(s, u));
    let delta = sample!(dynamics.shift(world.is_influenced(s), a, u));
    s.shifted(delta)
}
