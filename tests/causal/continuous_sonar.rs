//! A causal POMDP whose observation is a raw, real-valued sonar reading (no cells), written as
//! a new user would: the robot of `docking` with `.observation::<Continuous>("sonar")` on a
//! Normal site. Each semantics' particle filter weighs by the reading's density and matches
//! the exact Bayes posterior of its own transition; CAR and OAR plan on it with POMCPOW in the
//! true world, between the open-loop plan and the fully observed optimum.

use cardespot::causal::CausalProblem;
use cardespot::planner::{Budget, Exploration, Pomcpow, PomcpowConfig, Widening};
use cardespot::pomdp::{
    BeliefUpdater, Continuous, EvalConfig, ParticleBelief, ParticleFilter, Pomdp, SimConfig,
    evaluate_in,
};
use cardespot::prelude::*;
use cardespot::rng::stream;

#[derive(Category, Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
enum Move {
    Forward,
    Dock,
}

const DOCKED: u8 = 5;
const HORIZON: usize = 6;
const SONAR_SD: f64 = 0.3;

/// The docking step with a raw sonar: N(distance, 0.3²), the wall 1 m past cell 4.
#[model]
fn sonar_step(cell: u8) -> u8 {
    let slip = sample!(Bernoulli::new(0.3)?);
    let a = sample!(Categorical::<Move>::new(if slip {
        &[0.4, 0.6]
    } else {
        &[0.8, 0.2]
    })?);
    let next = match a {
        Move::Dock => DOCKED,
        Move::Forward => {
            let grip = sample!(Bernoulli::new(if slip { 0.5 } else { 0.9 })?);
            if grip { (cell + 1).min(4) } else { cell }
        }
    };
    sample!("sonar" => Normal::new(distance(next), SONAR_SD)?);
    next
}

fn distance(cell: u8) -> f64 {
    if cell == DOCKED {
        0.0
    } else {
        4.5 - f64::from(cell)
    }
}

macro_rules! problem {
    () => {
        CausalProblem::new(|c: &u8| sonar_step(*c))
            .action::<Move>("a")
            .observation::<Continuous>("sonar")
            .reward(|s: &u8, a, _next: &u8| match a {
                Move::Forward => -1.0,
                Move::Dock if *s == 4 => 10.0,
                Move::Dock => -10.0,
            })
            .terminal(|next: &u8| *next == DOCKED)
            .initial_belief([(0, 0.5), (1, 0.5)])
            .reward_range(-10.0, 10.0)
            .discount(0.95)
    };
}

/// P(grip | do(Forward)) = 0.7 · 0.9 + 0.3 · 0.5; observationally the operator's Forward
/// says the floor is likely dry: P(dry | Forward) = 0.56 / 0.68.
const GRIP_DO: f64 = 0.78;
const GRIP_SEE: f64 = (0.56 * 0.9 + 0.12 * 0.5) / 0.68;

fn normal_pdf(z: f64, mean: f64) -> f64 {
    let u = (z - mean) / SONAR_SD;
    (-0.5 * u * u).exp()
}

/// The posterior over cells 0, 1, 2 after Forward from {0: ½, 1: ½} and the reading `z`.
fn posterior(grip: f64, z: f64) -> [f64; 3] {
    let prior = [0.5 * (1.0 - grip), 0.5, 0.5 * grip];
    let w: Vec<f64> = (0..3)
        .map(|c| prior[c] * normal_pdf(z, distance(c as u8)))
        .collect();
    let t: f64 = w.iter().sum();
    [w[0] / t, w[1] / t, w[2] / t]
}

fn shares(b: &ParticleBelief<u8>) -> ([f64; 3], f64) {
    let mut out = [0.0; 3];
    for (s, w) in b.states().iter().zip(b.weights()) {
        out[usize::from(*s)] += w;
    }
    let ess = 1.0 / b.weights().iter().map(|w| w * w).sum::<f64>();
    (out, ess)
}

#[test]
fn each_semantics_weighs_the_reading_by_its_density() {
    let p = problem!();
    let car = p.interventional().sampled().unwrap();
    let oar = p.observational().sampled().unwrap();
    for z in [3.9, 3.2, 3.0, 2.8] {
        for (name, grip, shares_of) in [
            ("CAR", GRIP_DO, filter_once(&car, z)),
            ("OAR", GRIP_SEE, filter_once(&oar, z)),
        ] {
            let exact = posterior(grip, z);
            let (got, ess) = shares_of;
            for c in 0..3 {
                // The self-normalised estimate's SE from the effective sample size; the
                // step's own sampling of the successor adds at most as much again.
                let se = (exact[c] * (1.0 - exact[c]) / ess).sqrt() * std::f64::consts::SQRT_2;
                assert!(
                    (got[c] - exact[c]).abs() <= 4.0 * se + 1e-9,
                    "{name}, z = {z}, cell {c}: {} vs exact {} (SE {se})",
                    got[c],
                    exact[c]
                );
            }
        }
    }
}

fn filter_once<P>(model: &P, z: f64) -> ([f64; 3], f64)
where
    P: Pomdp<State = u8, Obs = Continuous>,
{
    let mut belief =
        ParticleBelief::from_weighted((0..20_000).map(|i| ((i % 2) as u8, 1.0)).collect()).unwrap();
    // ESS fraction 0: no resampling, so the weights are the likelihoods.
    let mut filter = ParticleFilter::new(20_000);
    filter.ess_fraction = 0.0;
    filter
        .update(
            model,
            &mut belief,
            Move::Forward.index(),
            Continuous(z),
            0,
            &mut stream(21, 0, 0),
        )
        .unwrap();
    shares(&belief)
}

/// Forward three times, then dock, whatever the sonar says: from cell 1 with three grips
/// (probability ½ · 0.78³) the dock pays +10, otherwise −10.
fn open_loop_value() -> f64 {
    let g = 0.95_f64;
    let p4 = 0.5 * GRIP_DO.powi(3);
    -1.0 - g - g * g + g.powi(3) * (10.0 * p4 - 10.0 * (1.0 - p4))
}

/// The value of the start belief with the cell observed (an upper bound on any policy that
/// only hears the sonar), by backward induction over HORIZON steps.
fn fully_observed_value() -> f64 {
    let g = 0.95;
    let mut v = [0.0_f64; 5];
    for _ in 0..HORIZON {
        let mut next = [0.0; 5];
        for c in 0..5 {
            let up = (c + 1).min(4);
            let forward = -1.0 + g * (GRIP_DO * v[up] + (1.0 - GRIP_DO) * v[c]);
            let dock = if c == 4 { 10.0 } else { -10.0 };
            next[c] = f64::max(forward, dock);
        }
        v = next;
    }
    0.5 * (v[0] + v[1])
}

#[test]
fn car_and_oar_plan_on_the_raw_sonar_between_open_loop_and_full_observation() {
    let p = problem!();
    let world = p.interventional().sampled().unwrap();
    let car = p.interventional().sampled().unwrap();
    let oar = p.observational().sampled().unwrap();
    let config = PomcpowConfig::default()
        .budget(Budget::Trials(1500))
        .depth(HORIZON + 1)
        .exploration(Exploration::Fixed(20.0))
        .observation_widening(Widening::new(4.0, 1.0 / 10.0));
    let eval_config = EvalConfig::default()
        .episodes(300)
        .seed(12)
        .sim(SimConfig::default().max_steps(HORIZON));
    let planned_car = evaluate_in(
        &world,
        &car,
        || Pomcpow::new(config).unwrap(),
        || ParticleFilter::new(2000),
        &eval_config,
    )
    .unwrap();
    let planned_oar = evaluate_in(
        &world,
        &oar,
        || Pomcpow::new(config).unwrap(),
        || ParticleFilter::new(2000),
        &eval_config,
    )
    .unwrap();
    let (open, full) = (open_loop_value(), fully_observed_value());
    let diff = planned_car.paired_difference(&planned_oar).unwrap();
    eprintln!(
        "open loop {open:.3}, fully observed {full:.3}; CAR {:.3} ± {:.3}, OAR {:.3} ± {:.3}, \
         CAR − OAR {:.3} ± {:.3}",
        planned_car.mean,
        planned_car.std_error,
        planned_oar.mean,
        planned_oar.std_error,
        diff.mean,
        diff.std_error
    );
    assert!((open - (-7.358)).abs() < 1e-3, "{open}");
    for (name, e) in [("CAR", &planned_car), ("OAR", &planned_oar)] {
        assert_eq!(e.depleted, 0, "{name}");
        assert!(
            e.mean > open + 4.0 * e.std_error,
            "{name} {} ± {} should beat the open loop {open} by the sonar",
            e.mean,
            e.std_error
        );
        assert!(
            e.mean <= full + 4.0 * e.std_error,
            "{name} {} ± {} above the fully observed value {full}",
            e.mean,
            e.std_error
        );
    }
}

/// Under counterfactual semantics a reading comes with the reflex felt for the next step: a
/// POMCPOW branch's weighted particles all carry the reflex its observation reports.
#[test]
fn a_counterfactual_branch_holds_only_particles_with_its_reflex() {
    let p = problem!();
    let cf = p.counterfactual().sampled().unwrap();
    let belief = ParticleBelief::from_weighted(cf.initial_belief()).unwrap();
    let config = PomcpowConfig::default()
        .budget(Budget::Trials(3000))
        .depth(HORIZON + 1)
        .exploration(Exploration::Fixed(20.0))
        .observation_widening(Widening::new(4.0, 1.0 / 10.0));
    let mut planner = Pomcpow::new(config).unwrap();
    planner.search(&cf, &belief, 8).unwrap();
    let mut checked = 0;
    for (obs, _, held) in planner.root_branches(Move::Forward.index()) {
        let particles = planner.branch_belief(Move::Forward.index(), &obs).unwrap();
        assert_eq!(particles.len(), held);
        for (x, w) in &particles {
            if *w > 0.0 {
                assert_eq!(x.reflex, obs.reflex, "{obs:?}: {x:?} has weight {w}");
                checked += 1;
            }
        }
    }
    assert!(checked > 100, "only {checked} weighted particles");
}
