//! The bridge's semantics on small models with hand-computed answers: counterfactual worlds
//! that share every site the action cannot affect, sampled counterfactual beliefs, back-door
//! paths into the observation, reward ranges, start states, and the errors for sites used
//! twice. Each of these failed before its fix.

use cardespot::causal::{CausalProblem, ReflexState};
use cardespot::pomdp::{Pomdp, exact};
use cardespot::prelude::*;

#[derive(Category, Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
enum Act {
    Stay,
    Go,
}

/// A confounder `c` that has a parent (`v`) of its own: not an exogenous (parentless) site.
#[model]
fn chain_step(s: bool) -> bool {
    let v = sample!(Bernoulli::new(0.5)?);
    let c = sample!(Bernoulli::new(if v { 0.9 } else { 0.1 })?);
    let a = sample!(Categorical::<Act>::new(if c {
        &[0.1, 0.9]
    } else {
        &[0.9, 0.1]
    })?);
    let moved = sample!(Bernoulli::new(match (a, c) {
        (Act::Go, false) => 0.9,
        (Act::Go, true) => 0.1,
        (Act::Stay, _) => 0.0,
    })?);
    s || moved
}

/// Feel the reflex, then act: P(c | A′ = Go) = 0.45 / 0.5 = 0.9, so P(moved | A′ = Go, do(Go))
/// = 0.9·0.1 + 0.1·0.9 = 0.18. A twin world that shared only the parentless `v` and drew `c`
/// afresh would give 0.2952.
#[test]
fn a_counterfactual_shares_confounders_that_have_parents() {
    let p = CausalProblem::new(|s: &bool| chain_step(*s))
        .action::<Act>("a")
        .observe(|_s, _a, n: &bool| *n)
        .reward(|_s, _a, n: &bool| if *n { 1.0 } else { 0.0 })
        .terminal(|n: &bool| *n)
        .initial_belief([(false, 1.0)])
        .discount(0.9);
    let cf = p.counterfactual().tabulate([false]).unwrap();
    let row = cf.transition(&false, Act::Go, Act::Go).unwrap();
    let p_moved: f64 = row.iter().filter(|t| t.next).map(|t| t.prob).sum();
    assert!(
        (p_moved - 0.18).abs() < 1e-9,
        "got {p_moved}, physical value 0.18"
    );
}

/// A start state of weight zero outside the table is no start state at all.
#[test]
fn a_zero_weight_start_state_is_ignored_by_the_exact_solvers() {
    #[model]
    fn s2(s: u8) -> u8 {
        let a = sample!(Categorical::<Act>::new(&[0.5, 0.5])?);
        let up = sample!(Bernoulli::new(if a == Act::Go { 0.7 } else { 0.1 })?);
        if up { s.saturating_add(1).min(2) } else { s }
    }
    let p = CausalProblem::new(|s: &u8| s2(*s))
        .action::<Act>("a")
        .observe(|_s, _a, n: &u8| *n)
        .reward(|_s, _a, n: &u8| f64::from(*n))
        .terminal(|n: &u8| *n == 2)
        .initial_belief([(0u8, 1.0), (7u8, 0.0)])
        .discount(0.9);
    let car = p.interventional().tabulate([0u8, 1]).unwrap();
    let r = exact::solve_pomdp(&car, 3, 10_000).unwrap().value;
    let r2 = exact::solve(&car, 3)
        .and_then(|v| v.value(&car, &car.initial_belief()))
        .unwrap();
    // Fully observed: the POMDP optimum is the MDP's.
    assert!((r - r2).abs() < 1e-12, "{r} vs {r2}");
    assert_eq!(car.initial_belief().len(), 1);
}

/// A non-finite reward found while tabulating names the state and the action.
#[test]
fn a_non_finite_reward_names_the_state_and_action() {
    let p = CausalProblem::new(|s: &bool| chain_step(*s))
        .action::<Act>("a")
        .observe(|_s, _a, n: &bool| *n)
        .reward(|_s, a: Act, _n: &bool| if a == Act::Go { f64::NAN } else { 0.0 })
        .terminal(|n: &bool| *n)
        .initial_belief([(false, 1.0)])
        .discount(0.9);
    let e = p
        .interventional()
        .tabulate([false])
        .unwrap_err()
        .to_string();
    assert!(e.contains("from false with Go") && e.contains("NaN"), "{e}");
}

/// A coin with a rare value drives a deterministic reflex.
#[model]
fn rare_step(s: bool) -> bool {
    let u = sample!(Bernoulli::new(0.01)?);
    let a = sample!(Categorical::<Act>::new(if u {
        &[0.0, 1.0]
    } else {
        &[1.0, 0.0]
    })?);
    let moved = sample!(Bernoulli::new(if a == Act::Go { 0.5 } else { 0.0 })?);
    s || moved
}

/// The sampled counterfactual model's start: the world draws the reflex exactly, and the
/// planner's belief is a sample of it (Go has probability 0.01).
#[test]
fn a_sampled_counterfactual_start_draws_rare_reflexes() {
    let p = CausalProblem::new(|s: &bool| rare_step(*s))
        .action::<Act>("a")
        .observe(|_s, _a, n: &bool| *n)
        .reward(|_s, _a, n: &bool| if *n { 1.0 } else { 0.0 })
        .terminal(|n: &bool| *n)
        .initial_belief([(false, 1.0)])
        .discount(0.9)
        .reward_range(0.0, 1.0);
    let tab = p.counterfactual().tabulate([false]).unwrap();
    let smp = p.counterfactual().sampled().unwrap();
    let go = |b: &[(ReflexState<bool, Act>, f64)]| {
        let tot: f64 = b.iter().map(|x| x.1).sum();
        b.iter()
            .filter(|x| x.0.reflex == Some(Act::Go))
            .map(|x| x.1)
            .sum::<f64>()
            / tot
    };
    assert!((go(&tab.initial_belief()) - 0.01).abs() < 1e-12);
    // The world's start: exact draws.
    let n = 20_000;
    let starts = (0..n)
        .filter(|i| {
            smp.initial_state(&mut cardespot::rng::stream(9, *i, 0))
                .unwrap()
                .reflex
                == Some(Act::Go)
        })
        .count() as f64
        / n as f64;
    assert!(
        (starts - 0.01).abs() < 4.0 * (0.01f64 * 0.99 / n as f64).sqrt(),
        "{starts}"
    );
    // The planner's belief: 256 draws (a reflex of probability 0.01 is in it by chance).
    let b = smp.initial_belief();
    assert_eq!(b.len(), 256);
    assert!(go(&b) < 0.05, "{}", go(&b));
}

/// A hidden coin that drives the reflex and the sensor but not the successor.
#[model]
fn sensor_step(s: bool) -> bool {
    let u = sample!(Bernoulli::new(0.5)?);
    let a = sample!(Categorical::<Act>::new(if u {
        &[0.1, 0.9]
    } else {
        &[0.9, 0.1]
    })?);
    let z = sample!(Bernoulli::new(if u { 0.9 } else { 0.1 })?);
    let moved = sample!(Bernoulli::new(if a == Act::Go { 0.5 } else { 0.0 })?);
    s || moved
}

/// A back-door path into the observation is a confounder: CAR and OAR predict different
/// observations (P(z | do(Go)) = 0.5, P(z | A = Go) = (0.5·0.9·0.9 + 0.5·0.1·0.1)/0.5 = 0.82).
#[test]
fn a_back_door_into_the_observation_is_reported() {
    let p = CausalProblem::new(|s: &bool| sensor_step(*s))
        .action::<Act>("a")
        .observation::<bool>("z")
        .reward(|_s, _a, n: &bool| if *n { 1.0 } else { 0.0 })
        .terminal(|n: &bool| *n)
        .initial_belief([(false, 1.0)])
        .discount(0.9);
    let car = p.interventional().tabulate([false]).unwrap();
    let oar = p.observational().tabulate([false]).unwrap();
    let pz = |rows: Vec<cardespot::pomdp::JointOutcome<bool, bool>>| {
        rows.iter().filter(|t| t.obs).map(|t| t.prob).sum::<f64>()
    };
    let zc = pz(car.transition(&false, Act::Go).unwrap());
    let zo = pz(oar.transition(&false, Act::Go).unwrap());
    assert!(
        (zc - 0.5).abs() < 1e-12 && (zo - 0.82).abs() < 1e-12,
        "{zc} {zo}"
    );
    assert_eq!(car.confounders(), &["u"]);
}

/// A reward of ±100 (mean 0) leaves a declared range of [−1, 1], tabulated or sampled.
#[model]
fn reward_step(s: bool) -> bool {
    let a = sample!(Categorical::<Act>::new(&[0.5, 0.5])?);
    let big = sample!(Bernoulli::new(0.5)?);
    let r = sample!(Delta::new(if big { 100.0 } else { -100.0 }));
    let _ = a;
    s
}

#[test]
fn rewards_are_checked_against_the_range_before_averaging() {
    let p = CausalProblem::new(|s: &bool| reward_step(*s))
        .action::<Act>("a")
        .observe(|_s, _a, n: &bool| *n)
        .reward_site("r")
        .initial_belief([(false, 1.0)])
        .discount(0.9)
        .reward_range(-1.0, 1.0);
    let tab = p
        .interventional()
        .tabulate([false])
        .unwrap_err()
        .to_string();
    assert!(
        tab.contains("reward_range") && tab.contains("-100"),
        "{tab}"
    );
    let smp = p.interventional().sampled().unwrap_err().to_string();
    assert!(smp.contains("reward_range"), "{smp}");
}

struct Always0;
impl<P: Pomdp> cardespot::pomdp::Planner<P> for Always0 {
    fn plan(
        &mut self,
        _m: &P,
        _b: &cardespot::pomdp::ParticleBelief<P::State>,
        _seed: u64,
    ) -> cardespot::Result<cardespot::pomdp::PlanInfo> {
        Ok(cardespot::pomdp::PlanInfo::new(0))
    }
}

/// A sampled counterfactual planner in the tabulated counterfactual world: its 256-particle
/// start belief lacks a reflex of probability 0.01 only by chance, and then only the episodes
/// that start with it (about 1%) end at once with a depleted belief.
#[test]
fn a_sampled_counterfactual_planner_starts_from_a_sample_of_reflexes() {
    use cardespot::pomdp::{EvalConfig, ParticleFilter, SimConfig, Termination, evaluate_in};
    let p = CausalProblem::new(|s: &bool| rare_step(*s))
        .action::<Act>("a")
        .observe(|_s, _a, n: &bool| *n)
        .reward(|_s, _a, n: &bool| if *n { 1.0 } else { 0.0 })
        .terminal(|n: &bool| *n)
        .initial_belief([(false, 1.0)])
        .discount(0.9)
        .reward_range(0.0, 1.0);
    let world = p.counterfactual().tabulate([false]).unwrap();
    let smp = p.counterfactual().sampled().unwrap();
    let cfg = EvalConfig::default()
        .episodes(2_000)
        .sim(SimConfig::default().max_steps(3));
    let e = evaluate_in(&world, &smp, || Always0, || ParticleFilter::new(100), &cfg).unwrap();
    let at_start = e
        .episodes
        .iter()
        .filter(|x| x.termination == Termination::BeliefDepleted && x.steps == 0)
        .count();
    let has_go = smp
        .initial_belief()
        .iter()
        .any(|(s, _)| s.reflex == Some(Act::Go));
    if has_go {
        assert_eq!(at_start, 0);
    } else {
        // Binomial(2000, 0.01): mean 20, SD 4.45.
        assert!((at_start as f64 - 20.0).abs() < 4.0 * 4.45, "{at_start}");
    }
}

/// Evidence (`observe!`) whose likelihood depends on the state; the reflex is a fair coin.
#[model]
fn evidence_step(s: bool) -> bool {
    let a = sample!(Categorical::<Act>::new(&[0.5, 0.5])?);
    observe!("e" => Bernoulli::new(if s { 0.9 } else { 0.1 })?, true);
    let moved = sample!(Bernoulli::new(if a == Act::Go { 0.5 } else { 0.1 })?);
    moved
}

/// With `observe!` evidence inside the step, each state's reflex is weighed by P(reflex | s,
/// evidence), as the tables do: the start states keep their weights (0.5 each).
#[test]
fn evidence_in_the_step_does_not_reweigh_start_states() {
    let p = CausalProblem::new(|s: &bool| evidence_step(*s))
        .action::<Act>("a")
        .observe(|_s, _a, n: &bool| *n)
        .reward(|_s, _a, n: &bool| if *n { 1.0 } else { 0.0 })
        .initial_belief([(false, 1.0), (true, 1.0)])
        .discount(0.9)
        .reward_range(0.0, 1.0);
    let tab = p.counterfactual().tabulate([false, true]).unwrap();
    let smp = p.counterfactual().sampled().unwrap();
    let p_true = |b: Vec<(ReflexState<bool, Act>, f64)>| {
        let tot: f64 = b.iter().map(|x| x.1).sum();
        b.iter().filter(|x| x.0.state).map(|x| x.1).sum::<f64>() / tot
    };
    let (t, s) = (p_true(tab.initial_belief()), p_true(smp.initial_belief()));
    assert!(
        (t - 0.5).abs() < 1e-12 && (s - 0.5).abs() < 1e-12,
        "{t} vs {s}"
    );
}

/// The action site cannot also be the observation.
#[test]
fn a_site_cannot_be_both_action_and_observation() {
    let p = CausalProblem::new(|s: &bool| chain_step(*s))
        .action::<Act>("a")
        .observation::<Act>("a")
        .reward(|_s, _a, n: &bool| if *n { 1.0 } else { 0.0 })
        .terminal(|n: &bool| *n)
        .initial_belief([(false, 1.0)])
        .discount(0.9);
    let e = p
        .interventional()
        .tabulate([false])
        .unwrap_err()
        .to_string();
    assert!(e.contains("both the action and the observation"), "{e}");
}

/// A switch the action sets and a light that shows it, noise-free: after doing Go the light is
/// on, surely.
#[model]
fn switch_step(s: bool) -> bool {
    let a = sample!(Categorical::<Act>::new(&[0.5, 0.5])?);
    let on = s || a == Act::Go;
    let z = sample!(Delta::new(on));
    let _ = z;
    on
}

#[test]
fn a_posterior_after_an_impossible_observation_is_an_error() {
    let p = CausalProblem::new(|s: &bool| switch_step(*s))
        .action::<Act>("a")
        .observation::<bool>("z")
        .reward(|_s, _a, n: &bool| if *n { 1.0 } else { 0.0 })
        .initial_belief([(false, 1.0)])
        .discount(0.9);
    let car = p.interventional().tabulate([false, true]).unwrap();
    let b = cardespot::pomdp::ParticleBelief::from_weighted(car.initial_belief()).unwrap();
    let after = car.posterior(&b, Act::Go, true).unwrap();
    assert_eq!(after.states(), &[true]);
    let e = car.posterior(&b, Act::Go, false).unwrap_err();
    assert!(
        matches!(&e, Error::InvalidQuery(m) if m.contains("probability zero")),
        "{e:?}"
    );
}

#[test]
fn a_step_that_intervenes_on_its_own_action_is_an_error() {
    // The bridge sets the action itself: a step that forces it too would plan with one action
    // and score the reward of another.
    let p = CausalProblem::new(|s: &bool| chain_step(*s).intervene(values! { a => Act::Stay }))
        .action::<Act>("a")
        .observe(|_s, _a, n: &bool| *n)
        .reward(|_s, _a, n: &bool| if *n { 1.0 } else { 0.0 })
        .terminal(|n: &bool| *n)
        .initial_belief([(false, 1.0)])
        .discount(0.9);
    let e = p
        .interventional()
        .tabulate([false])
        .unwrap_err()
        .to_string();
    assert!(e.contains("intervenes on its own action site `a`"), "{e}");
    // A sampled model meets it when it probes every action at build time.
    let e = p
        .reward_range(0.0, 1.0)
        .interventional()
        .sampled()
        .unwrap_err()
        .to_string();
    assert!(e.contains("intervenes on its own action site `a`"), "{e}");
}
