//! The [`Planner`] trait: the interface between an online planner and whatever drives it
//! (the episode simulator, or a host program's own control loop).

use std::time::Duration;

use crate::error::Result;
use crate::pomdp::belief::ParticleBelief;
use crate::pomdp::model::Pomdp;

/// What a planner reports with its action.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct PlanInfo {
    /// The chosen action.
    pub action: usize,
    /// Search iterations run (DESPOT trials, POMCP simulations).
    pub trials: u64,
    /// Wall time spent planning.
    pub elapsed: Duration,
    /// Model steps the planner took (DESPOT counts them, see
    /// [`SearchStats::model_steps`](crate::planner::SearchStats::model_steps); 0 from a
    /// planner that does not).
    pub model_steps: u64,
}

impl PlanInfo {
    /// The report of a plan that chose `action`, with no trials, time or model steps counted;
    /// set those with the setters: `PlanInfo::new(a).trials(n).elapsed(t)`. (The struct may
    /// gain fields, so a planner outside this crate builds it this way.)
    ///
    /// ```
    /// use cardespot::pomdp::PlanInfo;
    /// use std::time::Duration;
    /// let info = PlanInfo::new(2).trials(50).elapsed(Duration::from_millis(3));
    /// assert_eq!((info.action, info.trials, info.model_steps), (2, 50, 0));
    /// ```
    pub fn new(action: usize) -> PlanInfo {
        PlanInfo {
            action,
            trials: 0,
            elapsed: Duration::ZERO,
            model_steps: 0,
        }
    }
}

setters!(PlanInfo {
    trials: u64,
    elapsed: Duration,
    model_steps: u64
});

/// An online planner: chooses an action for a belief, and hears what happened.
///
/// # The events of an episode
///
/// A driver (the episode simulator [`run_episode`](crate::pomdp::run_episode), or your own
/// loop) calls, for each episode:
///
/// 1. [`reset`](Planner::reset) once, before the first plan;
/// 2. [`plan`](Planner::plan) with the current belief, then executes the action it returns;
/// 3. [`observe`](Planner::observe) with the action executed and the observation received,
///    unless the step ended the episode; then back to 2.
///
/// A planner may keep state between the calls of one episode (POMCP keeps the subtree under
/// the action and observation it is told of), never across a `reset`. Drivers that cannot
/// say what happened (an exact evaluation that visits histories out of order) call `reset`
/// before every `plan`: a planner must then still plan well from the belief alone.
///
/// # The contract
///
/// - **Determinism.** With a deterministic budget (a number of trials or simulations) the
///   action is a function of the model, the belief, the seed and the events since the last
///   `reset` — not of the thread, the time or earlier episodes. A wall-time budget makes the
///   amount of search, and so the action, depend on the machine.
/// - **Streams.** Every random number a plan draws comes from generators derived from its
///   `seed` ([`crate::rng::stream`]); a planner never touches the world's or the belief
///   updater's streams, so the driver can vary one without moving the others.
/// - **The model is the planner's.** `model` is what the planner believes, not the world:
///   the driver may hold a different, true simulator (a learned model, a causal semantics).
/// - **Legality.** A planner chooses among the actions [`Pomdp::legal`] allows in the
///   belief's states; every action in `0..num_actions()` must still be safe to execute.
///
/// ```
/// use cardespot::models::tiger::Tiger;
/// use cardespot::planner::{Budget, Pomcp, PomcpConfig};
/// use cardespot::pomdp::{ExactUpdater, BeliefUpdater, ParticleBelief, Planner, Pomdp};
/// use cardespot::rng::stream;
///
/// let tiger = Tiger::default();
/// let mut planner = Pomcp::new(PomcpConfig::default().budget(Budget::Trials(2000)))?;
/// let mut belief = ParticleBelief::from_weighted(tiger.initial_belief())?;
/// let mut world = tiger.initial_state(&mut stream(3, 0, 0))?;
/// let mut filter = ExactUpdater::new();
/// planner.reset();
/// for t in 0..3 {
///     let a = planner.plan(&tiger, &belief, t)?.action;
///     let out = tiger.step(&world, a, &mut stream(3, 1, t))?;
///     if out.terminal { break; }
///     planner.observe(a, &out.obs);
///     filter.update(&tiger, &mut belief, a, out.obs, t as usize, &mut stream(3, 2, t))?;
///     world = out.next;
/// }
/// # Ok::<(), cardespot::Error>(())
/// ```
pub trait Planner<P: Pomdp> {
    /// Plans from `belief`; `seed` fixes all of the planner's randomness for this call.
    ///
    /// # Errors
    /// Whatever the planner cannot handle (invalid model output, for instance);
    /// [`Error::BeliefDepleted`](crate::Error::BeliefDepleted) from a planner that keeps its
    /// own belief and has lost every particle of it.
    fn plan(&mut self, model: &P, belief: &ParticleBelief<P::State>, seed: u64)
    -> Result<PlanInfo>;

    /// A new episode begins: forget everything carried over from the last one. The default
    /// does nothing (a planner that keeps nothing between calls).
    fn reset(&mut self) {}

    /// The driver executed `action` and received `obs`, and the episode goes on. The default
    /// ignores it.
    fn observe(&mut self, action: usize, obs: &P::Obs) {
        let _ = (action, obs);
    }
}
