//! Sizes without a natural bound, silent acceptances, lost error chains: each test here failed
//! (panicked, aborted, answered wrongly or said too little) before the fix it guards.

use std::error::Error as _;

use cardespot::causal::CausalProblem;
use cardespot::dist::{Dirichlet, Distribution, Normal, Uniform};
use cardespot::effects::Index;
use cardespot::learn::tape::{self, TapeError, Var};
use cardespot::learn::{Dataset, MapConfig, Params, WithParams, fit_map};
use cardespot::models::tiger::Tiger;
use cardespot::planner::{Budget, Pomcp, PomcpConfig};
use cardespot::pomdp::{
    BeliefUpdater, EvalConfig, ExactUpdater, FinitePomdp, MAX_EPISODES, MAX_FILTER_PARTICLES,
    ParticleBelief, ParticleFilter, Pomdp, SimConfig, Step, Transition, ValuedAction, evaluate,
    run_episode,
};
use cardespot::prelude::*;
use cardespot::rng::{Stream, stream};

fn config_error(e: &Error, name: &str) -> bool {
    matches!(e, Error::InvalidConfig { param, .. } if *param == name)
}

#[test]
fn dirichlets_past_the_category_limit_are_refused_before_allocating() {
    // Before: `uniform(usize::MAX)` panicked with "capacity overflow", `uniform(1 << 40)`
    // aborted the process.
    for k in [usize::MAX, 1 << 40, cardespot::dist::MAX_CATEGORIES + 1] {
        let e = Dirichlet::<f64>::uniform(k).unwrap_err();
        assert_eq!(e.param, "k", "{e}");
        assert!(e.reason.contains("MAX_CATEGORIES"), "{e}");
        assert!(Dirichlet::<f64>::symmetric(k, 0.5).is_err());
    }
    let at_limit = Dirichlet::<f64>::uniform(1000).unwrap();
    assert_eq!(Distribution::<f64>::support_size(&at_limit), None);
}

#[test]
fn a_particle_filter_checks_its_public_settings_before_it_allocates() {
    let tiger = Tiger::default();
    let mut belief = ParticleBelief::from_weighted(tiger.initial_belief()).unwrap();
    let mut rng = stream(1, 0, 0);
    // Before: `new(10⁹)` aborted at its first update; an `ess_fraction` of NaN never resampled.
    let huge = ParticleFilter::new(MAX_FILTER_PARTICLES + 1);
    let e: Error = huge.validate().unwrap_err().into();
    assert!(config_error(&e, "ParticleFilter::n"), "{e:?}");
    let mut nan = ParticleFilter::new(100);
    nan.ess_fraction = f64::NAN;
    let e = nan
        .update(&tiger, &mut belief, Tiger::LISTEN, false, 0, &mut rng)
        .unwrap_err();
    assert!(config_error(&e, "ParticleFilter::ess_fraction"), "{e:?}");
    assert_eq!(
        belief.len(),
        2,
        "a refused update leaves the belief as it was"
    );
}

#[test]
fn an_evaluation_of_too_many_episodes_is_refused_before_allocating() {
    // Before: 10¹² episodes allocated every slot up front and aborted.
    let tiger = Tiger::default();
    let cfg = EvalConfig::default().episodes(1_000_000_000_000);
    let planner = || Pomcp::new(PomcpConfig::default().budget(Budget::Trials(10))).unwrap();
    let e = evaluate(&tiger, planner, ExactUpdater::new, &cfg).unwrap_err();
    assert!(config_error(&e, "episodes"), "{e:?}");
    assert!(e.to_string().contains(&MAX_EPISODES.to_string()), "{e}");
}

#[test]
fn scales_too_small_to_represent_a_density_are_refused() {
    // Before: a scale of 1e-320 (subnormal) gave `evidence() = inf` beside a finite log.
    for bad in [1e-320, f64::MIN_POSITIVE / 2.0] {
        assert_eq!(Normal::new(0.0, bad).unwrap_err().param, "scale");
        assert!(Uniform::new(0.0, bad).is_err());
    }
    assert!(Normal::new(0.0, f64::MIN_POSITIVE).is_ok());
}

#[test]
fn a_world_and_a_model_with_different_discounts_are_refused() {
    // Before: the episode's return used the world's γ and the planner planned with its own.
    let world = Tiger {
        discount: 0.9,
        ..Tiger::default()
    };
    let model = Tiger::default();
    let mut planner = Pomcp::new(PomcpConfig::default().budget(Budget::Trials(10))).unwrap();
    let e = run_episode(
        &world,
        &model,
        &mut planner,
        &mut ExactUpdater::new(),
        0,
        &SimConfig::default(),
    )
    .unwrap_err();
    assert!(config_error(&e, "model"), "{e:?}");
    assert!(e.to_string().contains("γ = 0.9 but"), "{e}");
    // A NaN discount is no smaller a gap.
    let nan = Tiger {
        discount: f64::NAN,
        ..Tiger::default()
    };
    let mut planner = Pomcp::new(PomcpConfig::default().budget(Budget::Trials(10))).unwrap();
    let e = run_episode(
        &model,
        &nan,
        &mut planner,
        &mut ExactUpdater::new(),
        0,
        &SimConfig::default(),
    )
    .unwrap_err();
    assert!(config_error(&e, "model"), "{e:?}");
}

#[derive(Category, Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
enum Act {
    Wait,
    Go,
}

/// The reflex reads the step's own sensor `z`: the action would be caused by the outcome.
#[model]
fn reflex_after_sensor(s: bool) -> bool {
    let z = sample!(Bernoulli::new(if s { 0.9 } else { 0.1 })?);
    let a = sample!(Categorical::<Act>::new(if z {
        &[0.2, 0.8]
    } else {
        &[0.8, 0.2]
    })?);
    s ^ (a == Act::Go)
}

/// A reflex that always waits: OAR has no data on going.
#[model]
fn always_waits(s: bool) -> bool {
    let a = sample!(Categorical::<Act>::new(&[1.0, 0.0])?);
    let flip = sample!(Bernoulli::new(if a == Act::Go { 0.9 } else { 0.1 })?);
    s ^ flip
}

#[test]
fn an_action_drawn_after_the_observation_it_should_cause_is_refused() {
    let problem = CausalProblem::new(|s: &bool| reflex_after_sensor(*s))
        .action::<Act>("a")
        .observation::<bool>("z")
        .reward(|_, _, next: &bool| f64::from(u8::from(*next)))
        .initial_belief([(false, 0.5), (true, 0.5)])
        .discount(0.9);
    let e = problem
        .interventional()
        .tabulate([false, true])
        .err()
        .unwrap();
    assert!(config_error(&e, "action"), "{e:?}");
    assert!(e.to_string().contains("`z`"), "{e}");
}

#[test]
fn a_reflex_that_never_takes_an_action_leaves_no_silent_empty_row() {
    let problem = CausalProblem::new(|s: &bool| always_waits(*s))
        .action::<Act>("a")
        .observe(|_, _, next: &bool| *next)
        .reward(|_, _, next: &bool| f64::from(u8::from(*next)))
        .initial_belief([(false, 1.0)])
        .discount(0.9);
    // Interventional rows never need the reflex: fine.
    assert!(problem.interventional().tabulate([false, true]).is_ok());
    // Observational: P(next | s, A = Go) is undefined; refused unless asked for.
    let e = problem
        .observational()
        .tabulate([false, true])
        .err()
        .unwrap();
    assert!(config_error(&e, "never_taken"), "{e:?}");
    assert!(e.to_string().contains("allow_never_taken"), "{e}");
    let oar = problem
        .observational()
        .allow_never_taken()
        .tabulate([false, true])
        .unwrap();
    assert!(!oar.never_taken().is_empty());
}

#[test]
fn a_gradient_of_a_var_from_another_tape_is_an_error() {
    // Before: a Var built on one thread and differentiated on another gave a gradient of 0.
    tape::reset();
    let x = Var::input(3.0);
    let y = std::thread::spawn(move || {
        tape::reset();
        x * x
    })
    .join()
    .unwrap();
    assert_eq!(tape::gradient(y).err(), Some(TapeError::OtherTape));
    // Recorded before the last reset: refused too.
    let f = x * x;
    tape::reset();
    assert_eq!(tape::gradient(f).err(), Some(TapeError::OtherTape));
    // Mixing two tapes poisons the result, whichever thread differentiates it.
    let here = Var::input(2.0);
    let there = std::thread::spawn(|| Var::input(5.0)).join().unwrap();
    assert_eq!(
        tape::gradient(here * there).err(),
        Some(TapeError::OtherTape)
    );
    // The same thread, after the last reset: the exact derivative.
    let g = tape::gradient(here * here + here).unwrap();
    assert_eq!(g.wrt(here), 5.0);
    assert_eq!(g.wrt(there), 0.0);
}

#[test]
fn an_index_of_four_components_is_none_not_a_panic() {
    assert!(Index::new(&[1, 2, 3]).is_some());
    assert!(Index::new(&[1, 2, 3, 4]).is_none());
}

#[model]
fn many_params(n: usize) -> f64 {
    let mut total = 0.0;
    for i in 0..n {
        total += param!("w"[i] => 0.0);
    }
    total
}

#[test]
fn a_large_parameter_set_applies_every_entry() {
    // Before: `WithParams::new` searched the entries for each site (100,000: 38 s).
    let n = 100_000;
    let entries: Vec<String> = (0..n)
        .map(|i| format!(r#"{{"site": "w[{i}]", "support": "real", "value": [{i}.0]}}"#))
        .collect();
    let text = format!(
        r#"{{"model": "many_params", "params": [{}]}}"#,
        entries.join(",")
    );
    let params = Params::from_json(&text).unwrap();
    let m = WithParams::new(many_params(n), &params).unwrap();
    let (total, _) = cardespot::infer::trace(&m, 0).unwrap();
    let expected = (n * (n - 1) / 2) as f64;
    assert_eq!(total, expected);
}

#[test]
fn a_parameter_file_of_another_or_no_model_and_keys_with_spaces_are_refused() {
    let file = |model: &str, site: &str| {
        format!(
            r#"{{"model": "{model}", "params": [{{"site": "{site}", "support": "real", "value": [1.0]}}]}}"#
        )
    };
    let ok = Params::from_json(&file("many_params", "w[0]")).unwrap();
    assert!(WithParams::new(many_params(1), &ok).is_ok());
    for (model, site) in [
        ("", "w[0]"),
        ("many_params", "w[0] "),
        ("many_params", " w[0]"),
    ] {
        let refused = Params::from_json(&file(model, site))
            .and_then(|p| WithParams::new(many_params(1), &p).map(|_| ()));
        assert!(
            refused.is_err(),
            "model {model:?}, site {site:?} was accepted"
        );
    }
}

#[model]
fn nan_point() -> f64 {
    let x = sample!(Delta::new(f64::NAN));
    x
}

#[test]
fn a_delta_at_nan_names_its_site_when_it_rules_everything_out() {
    // Before: the zero evidence named site "(none)".
    let e = nan_point().enumerate().unwrap_err();
    assert_eq!(
        e,
        Error::ZeroProbability {
            site: Some("x".into())
        }
    );
    let text = e.to_string();
    assert!(text.contains("`x`") && text.contains("NaN"), "{text}");
}

#[model]
fn coin_param<R: Real>() -> bool {
    let p = param!(prior = Beta::with_params(R::from_f64(2.0), R::from_f64(2.0))?);
    let x = sample!(Bernoulli::with_prob(p)?);
    x
}

#[test]
fn a_learner_with_no_paths_to_enumerate_is_refused() {
    // Before: `max_paths: 0` said "stopped after 0 executions".
    let mut d = Dataset::new(&["x"]).unwrap();
    d.push_values([true]).unwrap();
    let cfg = MapConfig::default().max_paths(0).steps(3);
    let e = fit_map(&coin_param::<Var>(), &d.group(), &cfg).unwrap_err();
    assert!(config_error(&e, "max_paths"), "{e:?}");
}

/// One state, one action, a sensor whose probability is NaN.
#[derive(Debug, Clone, Copy)]
struct BrokenSensor;

impl Pomdp for BrokenSensor {
    type State = u8;
    type Obs = bool;
    fn num_actions(&self) -> usize {
        1
    }
    fn discount(&self) -> f64 {
        0.9
    }
    fn step(&self, _: &u8, _: usize, _: &mut Stream) -> Result<Step<u8, bool>> {
        Ok(Step {
            next: 0,
            reward: 0.0,
            obs: true,
            terminal: false,
        })
    }
    fn weighted_step(
        &self,
        _: &u8,
        _: usize,
        _: bool,
        _: &mut Stream,
    ) -> Result<Option<(u8, f64)>> {
        Ok(Some((0, f64::NAN)))
    }
    fn initial_belief(&self) -> Vec<(u8, f64)> {
        vec![(0, 1.0)]
    }
    fn max_reward(&self) -> f64 {
        0.0
    }
    fn best_worst_action(&self) -> ValuedAction {
        ValuedAction {
            action: 0,
            value: 0.0,
        }
    }
}

impl FinitePomdp for BrokenSensor {
    fn num_states(&self) -> usize {
        1
    }
    fn state_index(&self, s: &u8) -> Option<usize> {
        (*s == 0).then_some(0)
    }
    fn state_from_index(&self, _: usize) -> u8 {
        0
    }
    fn transitions(&self, _: &u8, _: usize, out: &mut Vec<Transition<u8>>) {
        out.push(Transition {
            next: 0,
            prob: 1.0,
            reward: 0.0,
            terminal: false,
        });
    }
    fn obs_prob(&self, _: bool, _: &u8, _: usize, _: &u8) -> f64 {
        f64::NAN
    }
}

#[test]
fn a_nan_observation_probability_is_named_not_a_depleted_belief() {
    // Before: it ended as `BeliefDepleted` without naming the NaN.
    let mut rng = stream(0, 0, 0);
    for updater in 0..2 {
        let mut belief = ParticleBelief::from_weighted(vec![(0u8, 1.0)]).unwrap();
        let e = if updater == 0 {
            ExactUpdater::new().update(&BrokenSensor, &mut belief, 0, true, 0, &mut rng)
        } else {
            ParticleFilter::new(10).update(&BrokenSensor, &mut belief, 0, true, 0, &mut rng)
        }
        .unwrap_err();
        assert!(
            !matches!(e, Error::BeliefDepleted { .. }) && e.to_string().contains("NaN"),
            "{e:?}"
        );
    }
}

/// A model that fails with the user's own error.
#[model]
fn reads_a_map() -> Result<bool> {
    let x = sample!(Bernoulli::new(0.5)?);
    if x {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "map.csv is missing");
        return Err(Error::model(io));
    }
    Ok(x)
}

#[test]
fn a_users_error_keeps_its_source_through_a_query() {
    // Before: a user's error became `Error::Model(String)`, with no `source()`.
    let e = reads_a_map().enumerate().unwrap_err();
    let Error::Model(cause) = &e else {
        panic!("{e:?}")
    };
    let io = cause.downcast_ref::<std::io::Error>().unwrap();
    assert_eq!(io.kind(), std::io::ErrorKind::NotFound);
    // The chain's next link is the user's error itself, as a reporter walking it finds it.
    let next = e.source().unwrap();
    assert_eq!(next.to_string(), "map.csv is missing");
    assert!(next.downcast_ref::<std::io::Error>().is_some());
}

#[test]
fn the_distributions_work_with_rands_own_sample() {
    use cardespot::rand::RngExt;
    let mut rng = stream(7, 0, 0);
    let n = 20_000;
    let normal = Normal::new(2.0, 0.5).unwrap();
    let mean = (0..n).map(|_| rng.sample(normal)).sum::<f64>() / n as f64;
    // SE of the mean: 0.5 / √20000 ≈ 0.0035; 4 SE.
    assert!((mean - 2.0).abs() < 4.0 * 0.5 / (n as f64).sqrt(), "{mean}");
    let coin = Bernoulli::new(0.3).unwrap();
    let heads = (0..n).filter(|_| rng.sample(coin)).count() as f64 / n as f64;
    assert!(
        (heads - 0.3).abs() < 4.0 * (0.3f64 * 0.7 / n as f64).sqrt(),
        "{heads}"
    );
}
