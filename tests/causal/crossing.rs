//! The windy crossing (examples/crossing): a continuous-state causal POMDP with no tables.
//! Sampled steps against closed forms, particle-filter beliefs against an independent
//! rejection estimate, CAR against OAR, and the errors a user meets.

#[path = "../../examples/crossing/model.rs"]
#[allow(dead_code)]
mod model;

use cardespot::causal::{CausalProblem, CausalStep};
use cardespot::effects::Model;
use cardespot::planner::{
    Budget, DefaultPolicyLowerBound, Despot, DespotConfig, ModelPolicy, ModelUpperBound,
};
use cardespot::pomdp::{
    BeliefUpdater, EvalConfig, ParticleBelief, ParticleFilter, Pomdp, SimConfig, evaluate_in,
};
use cardespot::prelude::*;
use cardespot::rng::stream;
use model::{Cell, Crossing, Move, Robot, crossing_problem};

const N: u64 = 20_000;

fn within(freq: f64, p: f64, n: u64, what: &str) {
    let se = (p * (1.0 - p) / n as f64).sqrt();
    assert!(
        (freq - p).abs() < 4.0 * se,
        "{what}: {freq} vs {p} (4 SE = {})",
        4.0 * se
    );
}

/// On the flats with no gust in the last step: a gust now has probability 0.02 when the robot
/// moves east deliberately, and 0.02·0.85 / (0.02·0.85 + 0.98·0.10) when "east" is read as the
/// reflex's choice (observational), drawn by rejection sampling.
#[test]
fn sampled_steps_follow_the_semantics_in_closed_form() {
    let c = Crossing::new().unwrap();
    let p = crossing_problem(&c, 10);
    let car = p.interventional().sampled().unwrap();
    let oar = p.observational().sampled().unwrap();
    let s = Robot {
        x: 1.0,
        y: 0.0,
        gust: false,
    };
    let east = Move::East as usize;
    let gusts = |m: &dyn Fn(u64) -> Robot| (0..N).filter(|i| m(*i).gust).count() as f64 / N as f64;
    let do_gust = gusts(&|i| car.step(&s, east, &mut stream(1, i, 0)).unwrap().next);
    let see_gust = gusts(&|i| oar.step(&s, east, &mut stream(2, i, 0)).unwrap().next);
    within(do_gust, 0.02, N, "P(gust | do(east))");
    within(
        see_gust,
        0.017 / (0.017 + 0.098),
        N,
        "P(gust | east observed)",
    );
    // Under do(east) the robot moves 1 m east on average, with the motion noise's spread.
    let xs: Vec<f64> = (0..N)
        .map(|i| car.step(&s, east, &mut stream(3, i, 0)).unwrap().next.x)
        .collect();
    let mean = xs.iter().sum::<f64>() / N as f64;
    assert!((mean - 2.0).abs() < 4.0 * 0.1 / (N as f64).sqrt(), "{mean}");
    // A gust blowing at the start of the bridge pushes the robot into the river.
    let gusty = Robot { gust: true, ..s };
    let falls = (0..N)
        .filter(|i| {
            let out = car.step(&gusty, east, &mut stream(4, *i, 0)).unwrap();
            out.terminal && out.reward < -40.0
        })
        .count() as f64
        / N as f64;
    // Still gusting (0.85): pushed to y = −0.6 ± 0.1, in the river when y < −0.5, which has
    // probability Φ(1) = 0.8413447; calm (0.15): y = 0 ± 0.1, safe (but for 6e-7).
    within(falls, 0.85 * 0.841_344_746, N, "P(fall | gust, do(east))");
    assert_eq!(car.never_taken() + oar.never_taken(), 0);
}

/// A particle filter on the sampled model, weighted by the GPS site's likelihood, against an
/// independent estimate: simulate from the prior and keep the runs whose GPS shows the cell
/// observed.
#[test]
fn particle_filter_posterior_agrees_with_rejection() {
    let c = Crossing::new().unwrap();
    let p = crossing_problem(&c, 20_000);
    let car = p.interventional().sampled().unwrap();
    let east = Move::East as usize;
    let z = Cell { x: 2, y: -1 }; // one metre east, and 0.5 m south: a gust, or a GPS error
    let mut b = ParticleBelief::from_weighted(car.initial_belief()).unwrap();
    ParticleFilter::new(20_000)
        .update(&car, &mut b, east, z, 0, &mut stream(7, 0, 0))
        .unwrap();
    let pf: f64 = b
        .states()
        .iter()
        .zip(b.weights())
        .filter(|(s, _)| s.gust)
        .map(|(_, w)| w)
        .sum();
    let (mut kept, mut gust) = (0u64, 0u64);
    for (i, (s, _)) in car.initial_belief().iter().enumerate() {
        for k in 0..10 {
            let out = car.step(s, east, &mut stream(8, i as u64, k)).unwrap();
            if !out.terminal && out.obs == z {
                kept += 1;
                gust += u64::from(out.next.gust);
            }
        }
    }
    let abc = gust as f64 / kept as f64;
    let se = (abc * (1.0 - abc) / kept as f64).sqrt() + (pf * (1.0 - pf) / 2_000.0).sqrt();
    assert!(
        (pf - abc).abs() < 4.0 * se,
        "filter {pf} vs rejection {abc} ({kept} kept)"
    );
    assert!(pf > 0.2, "a shifted reading makes a gust likely: {pf}");
}

fn despot<M: Pomdp<Obs: cardespot::pomdp::DiscreteObs>>()
-> Despot<M, DefaultPolicyLowerBound<ModelPolicy, M::State, M::Obs>, ModelUpperBound> {
    let config = DespotConfig::default()
        .scenarios(100)
        .depth(12)
        .budget(Budget::Trials(40));
    Despot::new(
        config,
        DefaultPolicyLowerBound::new(ModelPolicy),
        ModelUpperBound,
    )
    .unwrap()
}

/// OAR reads its own "east" as the reflex's and believes a gust likely, so it goes round the
/// river; CAR crosses the bridge unless it sees a gust: over the same world randomness CAR
/// scores more.
#[test]
fn car_beats_oar_on_the_same_episodes() {
    let c = Crossing::new().unwrap();
    let p = crossing_problem(&c, 300);
    let world = p.interventional().sampled().unwrap();
    let car = p.interventional().sampled().unwrap();
    let oar = p.observational().sampled().unwrap();
    let cfg = EvalConfig::default()
        .episodes(200)
        .seed(5)
        .sim(SimConfig::default().max_steps(20).record_states(true));
    let e_car = evaluate_in(&world, &car, despot, || ParticleFilter::new(300), &cfg).unwrap();
    let e_oar = evaluate_in(&world, &oar, despot, || ParticleFilter::new(300), &cfg).unwrap();
    let d = e_car.paired_difference(&e_oar).unwrap();
    assert!(
        d.mean > 2.0 * d.std_error,
        "CAR − OAR = {} ± {}",
        d.mean,
        d.std_error
    );
    // OAR never sets foot on the bridge; CAR mostly does.
    let on_bridge = |e: &cardespot::pomdp::Evaluation<Robot>| {
        e.episodes
            .iter()
            .filter(|ep| {
                ep.states
                    .iter()
                    .any(|s| (1.5..=3.0).contains(&s.x) && s.y.abs() <= 0.5)
            })
            .count()
    };
    assert!(
        on_bridge(&e_car) > cfg.episodes / 2,
        "{}",
        on_bridge(&e_car)
    );
    assert!(
        on_bridge(&e_oar) < cfg.episodes / 10,
        "{}",
        on_bridge(&e_oar)
    );
}

/// A step that depends on its own observation cannot be weighed without changing the run.
#[model]
fn peeking(s: f64) -> f64 {
    let a = sample!(Categorical::<Move>::new(&[0.25; 4])?);
    let z = sample!(Bernoulli::new(0.5)?);
    if z { s + 1.0 } else { s }
}

/// A step whose dynamics fail past x = 3.
#[model]
fn brittle(s: f64) -> f64 {
    let a = sample!(Categorical::<Move>::new(&[0.25; 4])?);
    let noise = sample!(Normal::new(0.0, 0.1)?);
    let z = sample!(Bernoulli::new(if s > 3.0 { 1.5 } else { 0.5 })?);
    s + 1.0 + noise
}

/// A problem over a step of `f64` states, observed through its site `z`.
fn base<F, M>(f: F) -> impl CausalStep<State = f64, Action = Move, Obs = bool>
where
    F: Fn(&f64) -> M + Clone + Sync,
    M: Model<f64, Output = f64>,
{
    CausalProblem::new(f)
        .action::<Move>("a")
        .observation::<bool>("z")
        .reward(|_: &f64, _: Move, next: &f64| -next.abs())
        .initial_belief([(0.0, 1.0)])
        .discount(0.9)
        .reward_range(-100.0, 0.0)
}

#[test]
fn errors_name_what_is_wrong() {
    let e = base(|s: &f64| peeking(*s))
        .interventional()
        .sampled()
        .unwrap_err();
    assert!(
        e.to_string().contains("`z`") && e.to_string().contains("used by the step"),
        "{e}"
    );
    // A model error at a state shows up as the step's error, with its message.
    let m = base(|s: &f64| brittle(*s))
        .interventional()
        .sampled()
        .unwrap();
    assert!(m.step(&1.0, 0, &mut stream(0, 0, 0)).is_ok());
    let e = m.step(&5.0, 0, &mut stream(0, 0, 0)).unwrap_err();
    assert!(e.to_string().contains("Bernoulli"), "{e}");
    // An action index out of range, and a reward outside the declared range.
    let e = m.step(&1.0, 4, &mut stream(0, 0, 0)).unwrap_err();
    assert!(
        matches!(
            e,
            Error::InvalidAction {
                action: 4,
                actions: 4
            }
        ),
        "{e:?}"
    );
    let narrow = CausalProblem::new(|s: &f64| brittle(*s))
        .action::<Move>("a")
        .observation::<bool>("z")
        .reward(|_: &f64, _: Move, next: &f64| -next.abs())
        .initial_belief([(0.0, 1.0)])
        .discount(0.9)
        .reward_range(-1.5, 0.0)
        .interventional()
        .sampled()
        .unwrap();
    let e = narrow.step(&1.0, 0, &mut stream(0, 0, 0)).unwrap_err();
    let text = e.to_string();
    // It names the range, the state and the action (not an `Option`'s `Debug`).
    assert!(
        text.contains("reward_range") && text.contains("from 1.0"),
        "{e}"
    );
    assert!(!text.contains("Some("), "{e}");
    // Misspelt sites, a missing discount, a terminal start.
    let e = CausalProblem::new(|s: &f64| brittle(*s))
        .action::<Move>("act")
        .observation::<bool>("z")
        .reward(|_: &f64, _: Move, _: &f64| 0.0)
        .initial_belief([(0.0, 1.0)])
        .discount(0.9)
        .reward_range(-1.0, 1.0)
        .interventional()
        .sampled()
        .unwrap_err();
    assert!(e.to_string().contains("did you mean `a`"), "{e}");
    let e = CausalProblem::new(|s: &f64| brittle(*s))
        .action::<Move>("a")
        .observation::<bool>("z")
        .reward(|_: &f64, _: Move, _: &f64| 0.0)
        .initial_belief([(0.0, 1.0)])
        .reward_range(-1.0, 1.0)
        .interventional()
        .sampled()
        .unwrap_err();
    assert!(e.to_string().contains("`discount`"), "{e}");
    let e = CausalProblem::new(|s: &f64| brittle(*s))
        .action::<Move>("a")
        .observation::<bool>("z")
        .reward(|_: &f64, _: Move, _: &f64| 0.0)
        .terminal(|s: &f64| *s == 0.0)
        .initial_belief([(0.0, 1.0)])
        .discount(0.9)
        .reward_range(-1.0, 1.0)
        .interventional()
        .sampled()
        .unwrap_err();
    assert!(e.to_string().contains("terminal"), "{e}");
    // The observation site's type must be the problem's: found by the probe run.
    let e = CausalProblem::new(|s: &f64| brittle(*s))
        .action::<Move>("a")
        .observation::<i64>("z")
        .reward(|_: &f64, _: Move, _: &f64| 0.0)
        .initial_belief([(0.0, 1.0)])
        .discount(0.9)
        .reward_range(-1.0, 1.0)
        .interventional()
        .sampled()
        .unwrap_err();
    assert!(matches!(e, Error::WrongType { .. }), "{e:?}");
}
