//! A causal POMDP whose observation is a range sensor, written as a new user would: a robot
//! docks against a wall it can only sense by sonar (`RangeSensor`, readings in 0.5 m cells,
//! dropouts), on a floor whose slipperiness (a hidden confounder) makes both the operator's
//! habit and the wheels' grip. The interventional and observational tables against hand
//! computations, and a DESPOT planner's exact value against the optimum and an open-loop plan.

use cardespot::causal::CausalProblem;
use cardespot::dist::RangeSensor;
use cardespot::planner::{
    Budget, DefaultPolicyLowerBound, Despot, DespotConfig, MdpUpperBound, RandomPolicy,
};
use cardespot::pomdp::exact;
use cardespot::prelude::*;

#[derive(Category, Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
enum Move {
    Forward,
    Dock,
}

/// Cells 0..=4 of a corridor, the wall 1 m past cell 4; `DOCKED` is the end.
const DOCKED: u8 = 5;
const HORIZON: usize = 6;

/// One step: the floor `slip` makes the operator push forward less and the wheels grip less.
#[model]
fn dock_step(cell: u8) -> u8 {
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
    let distance = if next == DOCKED {
        0.0
    } else {
        4.5 - f64::from(next)
    };
    sample!("sonar" => RangeSensor::new(distance, 0.3, 4.0, 0.1, 0.5)?);
    next
}

/// The problem (a builder's type is never named: a macro writes it once).
macro_rules! problem {
    () => {
        CausalProblem::new(|c: &u8| dock_step(*c))
            .action::<Move>("a")
            .observation::<usize>("sonar")
            .reward(|s: &u8, a, _next: &u8| match a {
                Move::Forward => -1.0,
                Move::Dock if *s == 4 => 10.0,
                Move::Dock => -10.0,
            })
            .terminal(|next: &u8| *next == DOCKED)
            .initial_belief([(0, 0.5), (1, 0.5)])
            .discount(0.95)
    };
}

#[test]
fn the_interventional_table_averages_the_grip_over_the_floor() {
    let p = problem!();
    let car = p.interventional().tabulate(0..=5).unwrap();
    // do(Forward) from cell 2: grip 0.7 · 0.9 + 0.3 · 0.5 = 0.78.
    let rows = car.transition(&2, Move::Forward).unwrap();
    let moved: f64 = rows.iter().filter(|t| t.next == 3).map(|t| t.prob).sum();
    assert!((moved - 0.78).abs() < 1e-12, "{moved}");
    // Observationally the operator's Forward says the floor is likely dry:
    // P(dry | Forward) = 0.7 · 0.8 / (0.7 · 0.8 + 0.3 · 0.4) = 0.56 / 0.68.
    let oar = p.observational().tabulate(0..=5).unwrap();
    let rows = oar.transition(&2, Move::Forward).unwrap();
    let moved: f64 = rows.iter().filter(|t| t.next == 3).map(|t| t.prob).sum();
    let dry = 0.56 / 0.68;
    assert!((moved - (dry * 0.9 + (1.0 - dry) * 0.5)).abs() < 1e-12);
    // The sonar's readings are the observation: from cell 3 (1.5 m from the wall) cell 3 of
    // the sonar ([1.5, 2.0)) takes half the hits.
    let reading_3: f64 = rows
        .iter()
        .filter(|t| t.next == 3 && t.obs == 3)
        .map(|t| t.prob)
        .sum();
    let in_cell_3 = dry * 0.9 + (1.0 - dry) * 0.5;
    let half_hits = 0.9 * (0.5 - (1.0 - cardespot::real::normal_cdf(0.5 / 0.3)));
    assert!((reading_3 / in_cell_3 - half_hits).abs() < 1e-9);
}

#[test]
fn a_planner_docks_by_sonar_better_than_an_open_loop_plan() {
    let p = problem!();
    let car = p.interventional().tabulate(0..=5).unwrap();
    let optimum = exact::solve_pomdp(&car, HORIZON, 1_000_000).unwrap().value;
    // Open loop: three moves forward, then dock, whatever the sonar says.
    let open_loop = exact::policy_value(&car, &car, HORIZON, 0, 1_000_000, |_b, t, _| {
        Ok(if t < 3 {
            Move::Forward.index()
        } else {
            Move::Dock.index()
        })
    })
    .unwrap();
    let config = DespotConfig::default()
        .scenarios(100)
        .depth(HORIZON + 1)
        .budget(Budget::Trials(100));
    let mut despot = Despot::new(
        config,
        DefaultPolicyLowerBound::new(RandomPolicy),
        MdpUpperBound::new(&car).unwrap(),
    )
    .unwrap();
    let planned = exact::planner_value(&car, &car, &mut despot, HORIZON, 5, 1_000_000).unwrap();
    assert!(planned <= optimum + 1e-9, "{planned} > optimum {optimum}");
    assert!(
        optimum > open_loop + 0.5,
        "the sonar is worth something: optimum {optimum}, open loop {open_loop}"
    );
    // Measured: optimum 2.198, DESPOT 2.019 (100 scenarios, 100 trials), open loop −7.358.
    assert!(
        planned > optimum - 0.5,
        "DESPOT {planned} should dock by the sonar nearly as well as the optimum {optimum} \
         (open loop {open_loop})"
    );
}
