//! The ward: a confounded, partially observable causal POMDP written with the public API only.
//!
//! A care robot watches a patient through a noisy monitor for a six-hour watch and decides,
//! every hour, to wait or to treat; at the end of the watch the patient is handed over. A hidden **flare** — an inflammatory episode that lasts (it stays with probability
//! 0.8 from one hour to the next, and starts with probability 0.1) — is a confounder: it makes
//! the robot's trained reflex reach for the treatment, and it makes the treatment fail. In the
//! logged data the treatment therefore looks bad (it is mostly given during flares); deliberately
//! given, it is the best thing to do outside a flare.

use cardespot::causal::{CausalProblem, CausalStep};
use cardespot::pomdp::ParticleBelief;
use cardespot::prelude::*;

/// What the robot does.
#[derive(Category, Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) enum Care {
    /// Watch and wait.
    Wait,
    /// Give the treatment.
    Treat,
}

/// The patient's condition; `Recovered` and `Crisis` end the episode.
#[derive(Category, Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) enum Condition {
    /// Stable.
    Stable,
    /// Unstable: closer to a crisis.
    Unstable,
    /// Recovered: discharged.
    Recovered,
    /// Crisis: moved to intensive care.
    Crisis,
}

/// The monitor's reading.
#[derive(Category, Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) enum Reading {
    /// No alarm.
    Calm,
    /// An alarm.
    Alarm,
}

/// The hours of a watch: the episode ends at the handover.
pub(crate) const WATCH: u8 = 6;

/// The state: the hour (known), the condition (seen only through the monitor) and whether a
/// flare is on (never seen).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) struct Patient {
    /// Hours into the watch.
    pub hour: u8,
    /// The condition.
    pub condition: Condition,
    /// Whether a flare is on.
    pub flare: bool,
}

/// The ward's dynamics.
#[derive(Clone, Debug)]
pub(crate) struct Ward {
    flare: [Categorical<bool>; 2],
    reflex: [Categorical<Care>; 2],
    /// `progress[condition][care][flare]` over [Stable, Unstable, Recovered, Crisis].
    progress: [[[Categorical<Condition>; 2]; 2]; 2],
    /// `monitor[condition][flare]` over [Calm, Alarm].
    monitor: [[Categorical<Reading>; 2]; 2],
}

impl Ward {
    /// The ward of the example.
    pub(crate) fn new() -> Result<Ward> {
        let b = |p: f64| Categorical::<bool>::new(&[1.0 - p, p]);
        let care = |wait: f64| Categorical::<Care>::new(&[wait, 1.0 - wait]);
        let c = |p: [f64; 4]| Categorical::<Condition>::new(&p);
        let r = |alarm: f64| Categorical::<Reading>::new(&[1.0 - alarm, alarm]);
        Ok(Ward {
            // P(flare now | flare in the last hour): it lasts.
            flare: [b(0.1)?, b(0.8)?],
            // The reflex: mostly waits outside a flare, reaches for the treatment in one.
            reflex: [care(0.8)?, care(0.1)?],
            progress: [
                // From Stable:         no flare                  flare
                [
                    [c([0.80, 0.10, 0.08, 0.02])?, c([0.55, 0.35, 0.02, 0.08])?], // wait
                    [c([0.35, 0.05, 0.58, 0.02])?, c([0.40, 0.30, 0.05, 0.25])?], // treat
                ],
                // From Unstable:
                [
                    [c([0.15, 0.65, 0.00, 0.20])?, c([0.05, 0.55, 0.00, 0.40])?], // wait
                    [c([0.55, 0.35, 0.05, 0.05])?, c([0.15, 0.35, 0.00, 0.50])?], // treat
                ],
            ],
            monitor: [[r(0.15)?, r(0.45)?], [r(0.80)?, r(0.90)?]],
        })
    }

    /// The flare now, given the last hour's.
    pub(crate) fn flare_given(&self, before: bool) -> &Categorical<bool> {
        &self.flare[usize::from(before)]
    }

    /// The robot's reflex.
    pub(crate) fn reflex(&self, flare: bool) -> &Categorical<Care> {
        &self.reflex[usize::from(flare)]
    }

    /// The next condition from a non-terminal one.
    pub(crate) fn progress(&self, c: Condition, a: Care, flare: bool) -> &Categorical<Condition> {
        let i = usize::from(c == Condition::Unstable);
        &self.progress[i][a as usize][usize::from(flare)]
    }

    /// The monitor's reading of a (non-terminal) condition; the flare sets it off too.
    pub(crate) fn monitor(&self, c: Condition, flare: bool) -> &Categorical<Reading> {
        let i = usize::from(c != Condition::Stable);
        &self.monitor[i][usize::from(flare)]
    }

    /// The reward of an hour: −1, −1 more for the treatment, +20 on recovery, −30 on crisis.
    pub(crate) fn reward(&self, a: Care, next: &Patient) -> f64 {
        let cost = if a == Care::Treat { -2.0 } else { -1.0 };
        cost + match next.condition {
            Condition::Recovered => 20.0,
            Condition::Crisis => -30.0,
            _ => 0.0,
        }
    }

    /// Every non-terminal state.
    pub(crate) fn states() -> Vec<Patient> {
        let mut out = Vec::new();
        for hour in 0..WATCH {
            for condition in [Condition::Stable, Condition::Unstable] {
                for flare in [false, true] {
                    out.push(Patient {
                        hour,
                        condition,
                        flare,
                    });
                }
            }
        }
        out
    }

    /// Whether the episode ends in `next`: recovery, crisis, or the end of the watch.
    pub(crate) fn ends(next: &Patient) -> bool {
        matches!(next.condition, Condition::Recovered | Condition::Crisis) || next.hour >= WATCH
    }
}

/// One hour on the ward, as an SCM.
#[model]
pub(crate) fn ward_step(w: &Ward, s: Patient) -> Patient {
    let flare = sample!(w.flare_given(s.flare)); // the confounder, persisting
    let a = sample!(w.reflex(flare)); // the reflex: A ← flare
    let condition = sample!(w.progress(s.condition, a, flare)); // S′ ← S, A, flare
    let z = sample!(w.monitor(condition, flare)); // Z ← S′, flare
    Patient {
        hour: s.hour + 1,
        condition,
        flare,
    }
}

/// The ward as a causal POMDP: the patient is admitted stable at the start of the watch, in a
/// flare with probability 1/3 (the flare's long-run frequency).
pub(crate) fn ward_problem(
    w: &Ward,
) -> impl CausalStep<State = Patient, Action = Care, Obs = Reading> + '_ {
    CausalProblem::new(move |s: &Patient| ward_step(w, *s))
        .action::<Care>("a")
        .observation::<Reading>("z")
        .reward(move |_: &Patient, a: Care, next: &Patient| w.reward(a, next))
        .terminal(Ward::ends)
        .initial_belief(admission())
        .discount(0.95)
        .reward_range(-32.0, 19.0)
}

/// The admission: stable at the start of the watch, in a flare with probability 1/3.
pub(crate) fn admission() -> [(Patient, f64); 2] {
    [(false, 2.0 / 3.0), (true, 1.0 / 3.0)].map(|(flare, p)| {
        let s = Patient {
            hour: 0,
            condition: Condition::Stable,
            flare,
        };
        (s, p)
    })
}

/// P(flare) under a belief over patients.
pub(crate) fn p_flare(b: &ParticleBelief<Patient>) -> f64 {
    b.states()
        .iter()
        .zip(b.weights())
        .filter(|(s, _)| s.flare)
        .map(|(_, w)| w)
        .sum()
}
