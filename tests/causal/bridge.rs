//! The causal bridge on GridWorldConfounded: transition semantics, memoisation by enumeration
//! or importance sampling, sampled steps under every semantics, the exact oracles, and the
//! planners' choices.

use cardespot::causal::{CausalStep, Inference, ReflexState};
use cardespot::models::gridworld::learning::true_params;
use cardespot::models::gridworld::{
    Action, Grid, LearnedDynamics, Pos, grid_problem, grid_step, learned_step,
};
use cardespot::planner::{
    Budget, DefaultPolicyLowerBound, Despot, DespotConfig, MdpUpperBound, RandomPolicy,
};
use cardespot::pomdp::JointOutcome;
use cardespot::pomdp::{FinitePomdp, Pomdp, exact};
use cardespot::rng::stream;

// The policy a planner executes, from the GridWorld example's report.
#[path = "../../examples/gridworld_confounded/report.rs"]
#[allow(dead_code)]
mod report;
use report::greedy_policy;

fn prob_of(entries: &[JointOutcome<Pos, Pos>], next: Pos) -> f64 {
    entries
        .iter()
        .filter(|t| t.next == next)
        .map(|t| t.prob)
        .sum()
}

#[test]
fn the_two_semantics_differ_only_under_the_influence() {
    let world = Grid::paper();
    let gt = grid_problem(&world, |s: &Pos| grid_step(&world, *s));
    let car = gt.interventional().tabulate(world.cells()).unwrap();
    let oar = gt.observational().tabulate(world.cells()).unwrap();
    assert_eq!(car.confounders(), &["u"]);
    let s = Pos::new(0, 2);
    let up_do = car.transition(&s, Action::Up).unwrap();
    let up_see = oar.transition(&s, Action::Up).unwrap();
    assert!((prob_of(&up_do, Pos::new(0, 3)) - 0.73).abs() < 1e-12);
    assert!((prob_of(&up_see, Pos::new(0, 3)) - 0.0445 / 0.21).abs() < 1e-12);
    // The observation is the successor, so every outcome's observation is its cell.
    assert!(up_do.iter().all(|t| t.obs == t.next));
    for c in world.cells().filter(|c| !world.is_influenced(*c)) {
        for a in Action::ALL {
            let x = car.transition(&c, a).unwrap();
            let y = oar.transition(&c, a).unwrap();
            assert_eq!(x.len(), y.len());
            for (t1, t2) in x.iter().zip(&y) {
                assert!(
                    t1.next == t2.next && (t1.prob - t2.prob).abs() < 1e-12,
                    "{c:?} {a:?}"
                );
            }
        }
    }
    // 10 cells × 4 actions, memoised; the reflex takes every action somewhere it is asked.
    assert_eq!(car.build_stats().0, 40);
    assert!(oar.never_taken().is_empty());
}

#[test]
fn importance_tabulation_agrees_with_enumeration() {
    let world = Grid::paper();
    let gt = grid_problem(&world, |s: &Pos| grid_step(&world, *s));
    let inference = Inference::Importance {
        particles: 5_000,
        seed: 4,
    };
    let exact_car = gt.interventional().tabulate(world.cells()).unwrap();
    let is_car = gt
        .interventional()
        .tabulate_with(world.cells(), inference)
        .unwrap();
    let exact_oar = gt.observational().tabulate(world.cells()).unwrap();
    let is_oar = gt
        .observational()
        .tabulate_with(world.cells(), inference)
        .unwrap();
    check_close(
        &world,
        |c, a| exact_car.transition(c, a).unwrap(),
        |c, a| is_car.transition(c, a).unwrap(),
    );
    check_close(
        &world,
        |c, a| exact_oar.transition(c, a).unwrap(),
        |c, a| is_oar.transition(c, a).unwrap(),
    );
}

fn check_close(
    world: &Grid,
    exact: impl Fn(&Pos, Action) -> Vec<JointOutcome<Pos, Pos>>,
    sampled: impl Fn(&Pos, Action) -> Vec<JointOutcome<Pos, Pos>>,
) {
    for c in world.cells() {
        for a in Action::ALL {
            let e = exact(&c, a);
            let i = sampled(&c, a);
            for t in &e {
                let q = prob_of(&i, t.next);
                // Binomial SE at the effective sample size (≥ 5000 · 0.05 under conditioning).
                let se = (t.prob * (1.0 - t.prob) / 250.0).sqrt().max(1e-9);
                assert!(
                    (t.prob - q).abs() < 4.0 * se,
                    "{c:?} {a:?} {:?}: {} vs {q}",
                    t.next,
                    t.prob
                );
            }
        }
    }
}

/// The frequency of reaching the goal from (0,2) with UP over `n` sampled steps.
fn goal_frequency<M: Pomdp>(
    m: &M,
    s: &M::State,
    n: u64,
    is_goal: impl Fn(&M::State) -> bool,
) -> f64 {
    let hits = (0..n)
        .filter(|i| {
            let out = m
                .step(s, Action::Up as usize, &mut stream(3, *i, 0))
                .unwrap();
            is_goal(&out.next)
        })
        .count();
    hits as f64 / n as f64
}

#[test]
fn sampled_steps_match_the_tables_under_every_semantics() {
    let world = Grid::paper();
    let gt = grid_problem(&world, |s: &Pos| grid_step(&world, *s));
    let goal = world.goal();
    let at = Pos::new(0, 2);
    let n = 20_000;
    let within = |freq: f64, p: f64| {
        let se = (p * (1.0 - p) / n as f64).sqrt();
        assert!(
            (freq - p).abs() < 4.0 * se,
            "{freq} vs {p} (4 SE = {})",
            4.0 * se
        );
    };
    // Interventional: one run under do(A = UP).
    let table = gt.interventional().tabulate(world.cells()).unwrap();
    let sim = gt
        .interventional()
        .sampled()
        .expect_err("a sampled model needs a reward range");
    assert!(sim.to_string().contains("reward_range"), "{sim}");
    let gt_r = grid_problem_with_range(&world);
    let sim = gt_r.interventional().sampled().unwrap();
    within(
        goal_frequency(&sim, &at, n, |s| *s == goal),
        prob_of(&table.transition(&at, Action::Up).unwrap(), goal),
    );
    // Observational: rejection sampling of runs in which the reflex chooses UP.
    let table = gt.observational().tabulate(world.cells()).unwrap();
    let sim = gt_r.observational().sampled().unwrap();
    within(
        goal_frequency(&sim, &at, n, |s| *s == goal),
        prob_of(&table.transition(&at, Action::Up).unwrap(), goal),
    );
    assert_eq!(sim.never_taken(), 0);
    // Counterfactual: after a reflex of LEFT, had it gone UP (the twin-world run).
    let table = gt.counterfactual().tabulate(world.cells()).unwrap();
    let sim = gt_r.counterfactual().sampled().unwrap();
    let s = ReflexState {
        state: at,
        reflex: Some(Action::Left),
    };
    let p = prob_of(
        &table.transition(&at, Action::Left, Action::Up).unwrap(),
        goal,
    );
    assert!((p - (0.36 * 0.9 + 0.01 * 0.05) / 0.37).abs() < 1e-12, "{p}");
    within(goal_frequency(&sim, &s, n, |x| x.state == goal), p);
}

/// The ground-truth problem with its reward range declared (what a sampled model needs).
fn grid_problem_with_range(
    world: &Grid,
) -> impl CausalStep<State = Pos, Action = Action, Obs = Pos> + '_ {
    cardespot::causal::CausalProblem::new(move |s: &Pos| grid_step(world, *s))
        .action::<Action>("a")
        .observe(|_: &Pos, _: Action, next: &Pos| *next)
        .reward(move |_: &Pos, _: Action, next: &Pos| world.reward(*next))
        .terminal(move |next: &Pos| {
            world.outcome(*next) != cardespot::models::gridworld::Outcome::Continue
        })
        .initial_belief([(world.start(), 1.0)])
        .discount(0.95)
        .reward_range(-51.0, 99.0)
}

#[test]
fn exact_values_order_counterfactual_above_interventional_above_observational() {
    let world = Grid::paper();
    let gt = grid_problem(&world, |s: &Pos| grid_step(&world, *s));
    let truth = gt.interventional().tabulate(world.cells()).unwrap();
    let oar = gt.observational().tabulate(world.cells()).unwrap();
    let cf = gt.counterfactual().tabulate(world.cells()).unwrap();
    let h = 15;
    let star = exact::solve(&truth, h).unwrap();
    let v_star = star.value(&truth, &truth.initial_belief()).unwrap();
    assert!((v_star - 40.39).abs() < 0.005, "{v_star}");
    // The optimal policy evaluates to V* exactly.
    let v_opt = exact::evaluate_policy(&truth, h, &truth.initial_belief(), |s, t| {
        Ok(star.policy[t][truth.index_of(s)?])
    })
    .unwrap();
    assert!((v_opt - v_star).abs() < 1e-9);
    // The position is observed without noise, so the POMDP optimum is the MDP's.
    let pomdp = exact::solve_pomdp(&truth, h, 100_000).unwrap();
    assert!(
        (pomdp.value - v_star).abs() < 1e-9,
        "{} vs {v_star}",
        pomdp.value
    );
    // OAR's optimal policy for its own (biased) model, executed in the true world.
    let oar_sol = exact::solve(&oar, h).unwrap();
    let v_oar = exact::evaluate_policy(&truth, h, &truth.initial_belief(), |s, t| {
        Ok(oar_sol.policy[t][oar.index_of(s)?])
    })
    .unwrap();
    let cf_sol = exact::solve(&cf, h).unwrap();
    let v_cf = cf_sol.value(&cf, &cf.initial_belief()).unwrap();
    assert!((v_cf - 50.55).abs() < 0.005, "{v_cf}");
    assert!(
        v_cf > v_star + 5.0 && v_star > v_oar + 5.0,
        "{v_cf} {v_star} {v_oar}"
    );
    // Feeling the reflex first is an observation: the belief-space optimum agrees.
    let cf_pomdp = exact::solve_pomdp(&cf, h, 1_000_000).unwrap();
    assert!(
        (cf_pomdp.value - v_cf).abs() < 1e-9,
        "{} vs {v_cf}",
        cf_pomdp.value
    );
    // A policy that ignores the reflex does no better in the counterfactual world than V*.
    let v_blind = exact::evaluate_policy(&cf, h, &cf.initial_belief(), |s, t| {
        Ok(star.policy[t][truth.index_of(&s.state)?])
    })
    .unwrap();
    assert!((v_blind - v_star).abs() < 1e-9, "{v_blind} vs {v_star}");
    // At (0,2) the counterfactual optimum goes UP unless the reflex was UP.
    for reflex in Action::ALL {
        let s = ReflexState {
            state: Pos::new(0, 2),
            reflex: Some(reflex),
        };
        let a = cf_sol.policy[0][cf.index_of(&s).unwrap()];
        if reflex == Action::Up {
            assert_ne!(a, Action::Up as usize);
        } else {
            assert_eq!(a, Action::Up as usize, "reflex {reflex:?}");
        }
    }
}

#[test]
fn car_despot_executes_a_near_optimal_policy_and_oar_does_not() {
    let world = Grid::paper();
    let gt = grid_problem(&world, |s: &Pos| grid_step(&world, *s));
    let dynamics = LearnedDynamics::from_params(&true_params(&world).unwrap()).unwrap();
    let learned = grid_problem(&world, |s: &Pos| learned_step(&world, &dynamics, *s));
    let truth = gt.interventional().tabulate(world.cells()).unwrap();
    let v_star = exact::solve(&truth, 15)
        .unwrap()
        .value(&truth, &truth.initial_belief())
        .unwrap();
    let config = DespotConfig::default()
        .depth(15)
        .budget(Budget::Trials(200));
    let (v_car, policy) = value_in(&truth, &truth, config);
    assert!(
        (v_star - v_car) / v_star < 0.01,
        "CAR {v_car} vs V* {v_star}"
    );
    assert_eq!(
        policy[truth.index_of(&Pos::new(0, 0)).unwrap()],
        Action::Up as usize
    );
    let oar = gt.observational().tabulate(world.cells()).unwrap();
    let (v_oar, policy) = value_in(&truth, &oar, config);
    assert!(v_oar < 0.8 * v_star, "OAR {v_oar}");
    // OAR avoids the influence cell: from (0,1) it does not go UP.
    assert_ne!(
        policy[oar.index_of(&Pos::new(0, 1)).unwrap()],
        Action::Up as usize
    );
    // The learned-model bridge with the true parameters tabulates the same transitions.
    let lm = learned.interventional().tabulate(world.cells()).unwrap();
    for c in world.cells() {
        for a in Action::ALL {
            let x = truth.transition(&c, a).unwrap();
            let y = lm.transition(&c, a).unwrap();
            assert_eq!(x.len(), y.len());
            for (t1, t2) in x.iter().zip(&y) {
                assert!(t1.next == t2.next && (t1.prob - t2.prob).abs() < 1e-12);
            }
        }
    }
}

/// The exact value in `truth` of the stationary policy a planner of `m` executes.
fn value_in<P, M>(truth: &P, m: &M, config: DespotConfig) -> (f64, Vec<usize>)
where
    P: FinitePomdp,
    M: FinitePomdp<State = P::State>,
{
    let mut p = Despot::new(
        config,
        DefaultPolicyLowerBound::new(RandomPolicy),
        MdpUpperBound::new(m).unwrap(),
    )
    .unwrap();
    let policy = greedy_policy(&mut p, m, 1).unwrap();
    let v = exact::evaluate_policy(truth, 15, &truth.initial_belief(), |s, _| {
        Ok(policy[m.index_of(s)?])
    })
    .unwrap();
    (v, policy)
}

/// A legality rule given to the problem reaches every semantics, and planners search only the
/// legal actions: here moving left from the left column (into the wall) is illegal.
#[test]
fn a_legality_rule_reaches_every_semantics_and_the_planners() {
    let world = Grid::paper();
    let problem = cardespot::causal::CausalProblem::new(|s: &Pos| grid_step(&world, *s))
        .action::<Action>("a")
        .legal(|s: &Pos, a: Action| !(s.x == 0 && a == Action::Left))
        .observe(|_: &Pos, _: Action, next: &Pos| *next)
        .reward(|_: &Pos, _: Action, next: &Pos| world.reward(*next))
        .terminal(|next: &Pos| {
            world.outcome(*next) != cardespot::models::gridworld::Outcome::Continue
        })
        .initial_belief([(world.start(), 1.0)])
        .discount(0.95)
        .reward_range(-51.0, 99.0);
    let start = world.start();
    assert_eq!(start.x, 0);
    let left = Action::Left as usize;
    let car = problem.interventional().tabulate(world.cells()).unwrap();
    let oar = problem.observational().sampled().unwrap();
    let cf = problem.counterfactual().tabulate(world.cells()).unwrap();
    assert!(!car.legal(&start, left) && car.legal(&start, Action::Up as usize));
    assert!(!oar.legal(&start, left));
    let cf_start = cf.initial_belief()[0].0;
    assert!(!cf.legal(&cf_start, left));
    let east = Pos::new(1, start.y);
    assert!(car.legal(&east, left), "legal away from the wall");

    let mut despot = Despot::new(
        DespotConfig::default()
            .budget(Budget::Trials(200))
            .depth(15),
        DefaultPolicyLowerBound::new(RandomPolicy),
        MdpUpperBound::new(&car).unwrap(),
    )
    .unwrap();
    let belief = cardespot::pomdp::ParticleBelief::from_weighted(car.initial_belief()).unwrap();
    despot.search(&car, &belief, 3).unwrap();
    // No action node for Left at a belief in the left column.
    assert!(
        despot
            .nodes()
            .all(|n| n.belief || n.depth > 0 || n.action != left)
    );
}
