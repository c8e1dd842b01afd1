//! POMCPOW against exact answers: on Tiger (the oracle of `tiger_oracle`) its exact value over
//! histories is what its episodes estimate and never above V*; on a Tiger whose hearing is a
//! real-valued reading (a new user's `Continuous` model with a density), its episodes reach
//! the optimum that value iteration over the one-dimensional belief gives, above what the
//! best policy on the reading's sign alone can earn. Then its settings' errors and
//! determinism.

use std::collections::HashMap;

use crate::tiger_oracle;
use tiger_oracle::{belief_after, exact};

use cardespot::models::light_dark::LightDark;
use cardespot::models::tiger::{Tiger, TigerState};
use cardespot::planner::{
    Budget, Exploration, LeafValue, Pomcpow, PomcpowConfig, RootAction, Widening,
};
use cardespot::pomdp::exact::{planner_value, solve_pomdp};
use cardespot::pomdp::{
    Continuous, EvalConfig, ExactUpdater, ParticleBelief, ParticleFilter, PlannerSeeds, Pomdp,
    SimConfig, Step, ValuedAction, evaluate,
};
use cardespot::rng::Stream;
use cardespot::{Error, Result};
use rand_distr::{Distribution as _, StandardNormal};

/// Silver & Veness's rule for c: the range of returns (Tiger: −100 to +10).
const C: f64 = 110.0;

fn config(sims: u64) -> PomcpowConfig {
    PomcpowConfig::default()
        .budget(Budget::Trials(sims))
        .exploration(Exploration::Fixed(C))
}

fn tiger_belief(n: i32) -> ParticleBelief<TigerState> {
    let p = belief_after(n);
    ParticleBelief::from_weighted(vec![(TigerState::Left, p), (TigerState::Right, 1.0 - p)])
        .unwrap()
}

#[test]
fn on_tiger_it_picks_the_optimal_action_where_the_margin_is_wide() {
    let tiger = Tiger::default();
    let mut memo = HashMap::new();
    for n in [0, 3, -4] {
        let (_, _, best) = exact(n, 200, &mut memo);
        let mut planner = Pomcpow::new(config(50_000)).unwrap();
        let stats = planner.search(&tiger, &tiger_belief(n), 5).unwrap();
        assert_eq!(stats.action, best, "n = {n}: {stats:?}");
        assert_eq!(stats.simulations, 50_000);
        // Two observations: merged, the listen node has exactly two branches.
        assert!(planner.root_branches(Tiger::LISTEN).len() <= 2);
    }
}

/// With per-history seeds and a simulation budget POMCPOW is one fixed policy over
/// histories: `planner_value` computes its exact value, no higher than V*, and the mean of
/// its episodes estimates it.
#[test]
fn on_tiger_its_exact_value_is_what_its_episodes_estimate() {
    let tiger = Tiger::default();
    let cfg = config(2000);
    let horizon = 6;
    let mut planner = Pomcpow::new(cfg).unwrap();
    let exact_value = planner_value(&tiger, &tiger, &mut planner, horizon, 17, 100_000).unwrap();
    let optimum = solve_pomdp(&tiger, horizon, 100_000).unwrap().value;
    assert!(
        exact_value <= optimum + 1e-9,
        "{exact_value} > V* {optimum}"
    );
    let eval = evaluate(
        &tiger,
        || Pomcpow::new(cfg).unwrap(),
        ExactUpdater::new,
        &EvalConfig::default().episodes(1500).seed(8).sim(
            SimConfig::default()
                .max_steps(horizon)
                .planner_seeds(PlannerSeeds::PerHistory { seed: 17 }),
        ),
    )
    .unwrap();
    eprintln!(
        "exact {exact_value:.4} (V* {optimum:.4}), episodes {:.4} ± {:.4}",
        eval.mean, eval.std_error
    );
    assert!((eval.mean - exact_value).abs() <= 4.0 * eval.std_error);
    // Within a few points of the optimum at 2,000 simulations.
    assert!(exact_value >= optimum - 3.0, "{exact_value} vs {optimum}");
}

/// Tiger with a real-valued hearing: z ~ N(+1, σ²) with the tiger on the left, N(−1, σ²) on
/// the right, σ chosen so that the reading's sign is right with probability 0.85 (Tiger's
/// accuracy). Written as a new user would, with the density in `scored_step`.
#[derive(Clone, Copy)]
struct GaussianTiger {
    sigma: f64,
}

const SIGN_ACCURACY: f64 = 0.85;
/// Φ⁻¹(0.85): σ = 1 / 1.036 433 4.
const PROBIT_085: f64 = 1.036_433_389_493_789_6;

impl GaussianTiger {
    fn new() -> Self {
        GaussianTiger {
            sigma: 1.0 / PROBIT_085,
        }
    }
    fn mean(s: TigerState) -> f64 {
        match s {
            TigerState::Left => 1.0,
            TigerState::Right => -1.0,
        }
    }
    fn density(&self, z: f64, s: TigerState) -> f64 {
        let u = (z - Self::mean(s)) / self.sigma;
        (-0.5 * u * u).exp() / (self.sigma * (2.0 * std::f64::consts::PI).sqrt())
    }
}

impl Pomdp for GaussianTiger {
    type State = TigerState;
    type Obs = Continuous<f64>;
    fn num_actions(&self) -> usize {
        3
    }
    fn discount(&self) -> f64 {
        0.95
    }
    fn step(
        &self,
        s: &TigerState,
        a: usize,
        rng: &mut Stream,
    ) -> Result<Step<TigerState, Continuous<f64>>> {
        let reward = Tiger::default().reward(*s, a);
        if a != Tiger::LISTEN {
            return Ok(Step {
                next: *s,
                reward,
                obs: Continuous(0.0),
                terminal: true,
            });
        }
        let e: f64 = StandardNormal.sample(rng);
        Ok(Step {
            next: *s,
            reward,
            obs: Continuous(Self::mean(*s) + self.sigma * e),
            terminal: false,
        })
    }
    fn scored_step(
        &self,
        s: &TigerState,
        a: usize,
        obs: Continuous<f64>,
        rng: &mut Stream,
    ) -> Result<(Step<TigerState, Continuous<f64>>, f64)> {
        let out = self.step(s, a, rng)?;
        let like = self.density(obs.0, out.next);
        Ok((out, like))
    }
    fn initial_belief(&self) -> Vec<(TigerState, f64)> {
        vec![(TigerState::Left, 0.5), (TigerState::Right, 0.5)]
    }
    fn max_reward(&self) -> f64 {
        10.0
    }
    fn best_worst_action(&self) -> ValuedAction {
        ValuedAction {
            action: Tiger::LISTEN,
            value: -1.0,
        }
    }
}

/// V*(½) of the Gaussian Tiger by value iteration over the belief p = P(left) on a grid of
/// 801 points (linear interpolation), the reading integrated by the trapezoid rule on
/// [−7, 7] in 0.02 steps; 300 sweeps (γ³⁰⁰·110 < 10⁻⁴).
fn gaussian_tiger_value(model: &GaussianTiger) -> f64 {
    let n = 800usize;
    let grid: Vec<f64> = (0..=n).map(|i| i as f64 / n as f64).collect();
    let zs: Vec<f64> = (0..=700).map(|i| -7.0 + 0.02 * i as f64).collect();
    let dz = 0.02;
    let fl: Vec<f64> = zs
        .iter()
        .map(|&z| model.density(z, TigerState::Left))
        .collect();
    let fr: Vec<f64> = zs
        .iter()
        .map(|&z| model.density(z, TigerState::Right))
        .collect();
    // For each grid belief and reading: P(z | p) dz and the index/fraction of p′ on the grid.
    let mut table = Vec::with_capacity(grid.len() * zs.len());
    for &p in &grid {
        for k in 0..zs.len() {
            let pz = p * fl[k] + (1.0 - p) * fr[k];
            let post = if pz > 0.0 { p * fl[k] / pz } else { p };
            let x = post * n as f64;
            let i = (x.floor() as usize).min(n - 1);
            let trap = if k == 0 || k + 1 == zs.len() {
                0.5
            } else {
                1.0
            };
            table.push((pz * dz * trap, i, x - i as f64));
        }
    }
    let open = |p: f64| f64::max(-100.0 * p + 10.0 * (1.0 - p), 10.0 * p - 100.0 * (1.0 - p));
    let mut v: Vec<f64> = grid.iter().map(|&p| open(p)).collect();
    for _ in 0..300 {
        let next: Vec<f64> = (0..grid.len())
            .map(|g| {
                let mut listen = 0.0;
                for &(w, i, f) in &table[g * zs.len()..(g + 1) * zs.len()] {
                    listen += w * (v[i] * (1.0 - f) + v[i + 1] * f);
                }
                f64::max(open(grid[g]), -1.0 + 0.95 * listen)
            })
            .collect();
        v = next;
    }
    v[n / 2]
}

/// With the sign of the reading only, the problem is Tiger: V* at an even belief.
fn sign_only_value() -> f64 {
    assert!((tiger_oracle::ACC - SIGN_ACCURACY).abs() < 1e-12);
    exact(0, 200, &mut HashMap::new()).0
}

#[test]
fn on_a_real_valued_reading_it_reaches_the_optimum_of_value_iteration() {
    let model = GaussianTiger::new();
    let optimum = gaussian_tiger_value(&model);
    let sign_only = sign_only_value();
    // POMCPOW's Light Dark widening (Sunberg & Kochenderfer's experiments: k_o = 5,
    // α_o = 1/15): a few branches per listen, each with a belief of many particles.
    let cfg = config(10_000).observation_widening(Widening::new(5.0, 1.0 / 15.0));
    let eval = evaluate(
        &model,
        || Pomcpow::new(cfg).unwrap(),
        || ParticleFilter::new(2000),
        &EvalConfig::default()
            .episodes(600)
            .seed(3)
            .sim(SimConfig::default().max_steps(60)),
    )
    .unwrap();
    eprintln!(
        "V* {optimum:.4} (sign only {sign_only:.4}); POMCPOW {:.4} ± {:.4}",
        eval.mean, eval.std_error
    );
    // The reading tells more than its sign: the optimum is above Tiger's.
    assert!(optimum > sign_only + 0.5, "{optimum} vs {sign_only}");
    // No policy beats the optimum (the oracle's grid error is below 0.05), and POMCPOW's
    // episodes are within 4 SE of it.
    assert!(
        (eval.mean - optimum).abs() <= 4.0 * eval.std_error + 0.05,
        "{} ± {} vs V* {optimum}",
        eval.mean,
        eval.std_error
    );
}

/// A branch's weighted particles are the posterior after its reading: with the tiger's side
/// unchanged by listening, P(left | z) = f(z | left) / (f(z | left) + f(z | right)) at an even
/// prior, within 4 SE of the weighted estimate (SE from its effective sample size).
#[test]
fn a_branch_belief_is_the_bayes_posterior_of_its_reading() {
    let model = GaussianTiger::new();
    let belief = ParticleBelief::from_weighted(model.initial_belief()).unwrap();
    let cfg = config(20_000).observation_widening(Widening::new(5.0, 1.0 / 15.0));
    let mut planner = Pomcpow::new(cfg).unwrap();
    planner.search(&model, &belief, 4).unwrap();
    let branches = planner.root_branches(Tiger::LISTEN);
    let mut checked = 0;
    for (z, _, held) in branches {
        if held < 200 {
            continue;
        }
        let particles = planner.branch_belief(Tiger::LISTEN, &z).unwrap();
        let left: f64 = particles
            .iter()
            .filter(|(s, _)| *s == TigerState::Left)
            .map(|(_, w)| w)
            .sum();
        let ess = 1.0 / particles.iter().map(|(_, w)| w * w).sum::<f64>();
        let (fl, fr) = (
            model.density(z.0, TigerState::Left),
            model.density(z.0, TigerState::Right),
        );
        let exact = fl / (fl + fr);
        let se = (exact * (1.0 - exact) / ess).sqrt();
        eprintln!(
            "z {:.3}: {held} particles, P(left) {left:.4} vs {exact:.4} (SE {se:.4})",
            z.0
        );
        assert!(
            (left - exact).abs() <= 4.0 * se + 1e-9,
            "z = {}: {left} vs {exact}",
            z.0
        );
        checked += 1;
    }
    assert!(checked >= 3, "only {checked} branches held 200 particles");
}

#[test]
fn its_settings_are_validated() {
    let cases = [
        (config(0), "budget"),
        (config(10).depth(0), "depth"),
        (config(10).max_simulations(Some(0)), "max_simulations"),
        (
            config(10).exploration(Exploration::Fixed(f64::NAN)),
            "exploration",
        ),
        (
            config(10).observation_widening(Widening::new(0.0, 0.5)),
            "observation_widening",
        ),
        (
            config(10).observation_widening(Widening::new(f64::INFINITY, 0.5)),
            "observation_widening",
        ),
        (
            config(10).action_widening(Some(Widening::new(2.0, -0.1))),
            "action_widening",
        ),
        (config(10).max_particles(0), "max_particles"),
    ];
    for (cfg, param) in cases {
        let err = Pomcpow::<Tiger>::new(cfg).unwrap_err();
        assert_eq!(err.param, param, "{err}");
    }
    let bad_discount = Tiger {
        discount: 1.5,
        ..Tiger::default()
    };
    match Pomcpow::for_model(&bad_discount, config(10)) {
        Err(Error::InvalidConfig { param, .. }) => assert_eq!(param, "discount"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn same_seed_same_search_and_a_particle_limit_stops_it() {
    let model = GaussianTiger::new();
    let belief = ParticleBelief::from_weighted(model.initial_belief()).unwrap();
    let mut a = Pomcpow::new(config(3000)).unwrap();
    let mut b = Pomcpow::new(config(3000)).unwrap();
    let sa = a.search(&model, &belief, 9).unwrap();
    let sb = b.search(&model, &belief, 9).unwrap();
    assert_eq!(a.root_actions(), b.root_actions());
    assert_eq!((sa.action, sa.value), (sb.action, sb.value));
    let other = b.search(&model, &belief, 10).unwrap();
    assert_ne!(sa.value, other.value);
    // Widening keeps the listen node's branches near k·√N.
    let (_, n, _) = a.root_actions()[Tiger::LISTEN];
    let branches = a.root_branches(Tiger::LISTEN).len() as f64;
    assert!(
        branches <= 10.0 * (n as f64).sqrt() + 1.0,
        "{branches} for N = {n}"
    );
    assert!(branches > 1.0);
    let mut capped = Pomcpow::new(config(3000).max_particles(500)).unwrap();
    let s = capped.search(&model, &belief, 9).unwrap();
    assert!(s.stopped_at_particle_limit && s.simulations < 3000, "{s:?}");
    assert!(s.particles >= 500 && s.particles < 600, "{s:?}");
}

/// Light Dark at the POMCPOW paper's settings (fully observed leaf values), briefly: no policy
/// beats the value of knowing the position, and every episode stops, far above stopping
/// blind at once (−96.7). The reproduction of the published figure is the example
/// `light_dark` (docs/benchmarks.md).
#[test]
fn on_light_dark_it_stops_and_stays_below_the_fully_observed_value() {
    let model = LightDark::default();
    let b0 = model.initial_belief();
    let fully_observed: f64 = b0
        .iter()
        .map(|(s, _)| model.state_upper_bound(s).unwrap())
        .sum::<f64>()
        / b0.len() as f64;
    let blind = (100.0 - 60.0 * 100.0) / 61.0;
    let cfg = PomcpowConfig::default()
        .budget(Budget::Trials(1000))
        .depth(20)
        .exploration(Exploration::Fixed(90.0))
        .observation_widening(Widening::new(5.0, 1.0 / 15.0))
        .merge_equal_observations(false)
        .leaf_value(LeafValue::FullyObserved);
    let eval = evaluate(
        &model,
        || Pomcpow::new(cfg).unwrap(),
        || ParticleFilter::new(2000),
        &EvalConfig::default()
            .episodes(60)
            .seed(5)
            .sim(SimConfig::default().max_steps(100)),
    )
    .unwrap();
    eprintln!(
        "Light Dark: {:.2} ± {:.2}; fully observed {fully_observed:.2}; blind stop {blind:.2}",
        eval.mean, eval.std_error
    );
    assert!(eval.mean <= fully_observed + 4.0 * eval.std_error);
    assert!(eval.mean > blind + 100.0, "{}", eval.mean);
    assert_eq!(eval.terminated, 60);
}

/// The two root rules: the largest Q, or the most visits (the larger Q on ties).
#[test]
fn the_root_action_is_the_best_valued_or_the_most_visited() {
    let tiger = Tiger::default();
    for n in [0, 2, -3] {
        for rule in [RootAction::BestValue, RootAction::MostVisited] {
            let mut planner = Pomcpow::new(config(3000).root_action(rule)).unwrap();
            let stats = planner.search(&tiger, &tiger_belief(n), 3).unwrap();
            let root = planner.root_actions();
            let best = root
                .iter()
                .filter(|(_, visits, _)| *visits > 0)
                .max_by(|x, y| match rule {
                    RootAction::BestValue => x.2.total_cmp(&y.2).then(y.0.cmp(&x.0)),
                    RootAction::MostVisited => {
                        x.1.cmp(&y.1).then(x.2.total_cmp(&y.2)).then(y.0.cmp(&x.0))
                    }
                })
                .unwrap();
            assert_eq!(stats.action, best.0, "n = {n}, {rule:?}: {root:?}");
            assert_eq!(stats.value, best.2);
        }
    }
}

#[test]
fn a_fully_observed_leaf_needs_the_models_state_value() {
    let model = GaussianTiger::new();
    let belief = ParticleBelief::from_weighted(model.initial_belief()).unwrap();
    let err = Pomcpow::new(config(100).leaf_value(LeafValue::FullyObserved))
        .unwrap()
        .search(&model, &belief, 1)
        .unwrap_err();
    match err {
        Error::InvalidConfig { param, reason } => {
            assert_eq!(param, "leaf_value");
            assert!(reason.contains("state_upper_bound"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
}

/// A density that is NaN is an error naming the observation, not a silent weight.
#[test]
fn a_nan_likelihood_is_an_error() {
    #[derive(Clone, Copy)]
    struct Broken(GaussianTiger);
    impl Pomdp for Broken {
        type State = TigerState;
        type Obs = Continuous<f64>;
        fn num_actions(&self) -> usize {
            3
        }
        fn discount(&self) -> f64 {
            0.95
        }
        fn step(
            &self,
            s: &TigerState,
            a: usize,
            rng: &mut Stream,
        ) -> Result<Step<TigerState, Continuous<f64>>> {
            self.0.step(s, a, rng)
        }
        fn scored_step(
            &self,
            s: &TigerState,
            a: usize,
            _obs: Continuous<f64>,
            rng: &mut Stream,
        ) -> Result<(Step<TigerState, Continuous<f64>>, f64)> {
            Ok((self.0.step(s, a, rng)?, f64::NAN))
        }
        fn initial_belief(&self) -> Vec<(TigerState, f64)> {
            self.0.initial_belief()
        }
        fn max_reward(&self) -> f64 {
            10.0
        }
        fn best_worst_action(&self) -> ValuedAction {
            self.0.best_worst_action()
        }
    }
    let model = Broken(GaussianTiger::new());
    let belief = ParticleBelief::from_weighted(model.initial_belief()).unwrap();
    let err = Pomcpow::new(config(500))
        .unwrap()
        .search(&model, &belief, 1)
        .unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("likelihood NaN") && msg.contains("Continuous"),
        "{msg}"
    );
}
