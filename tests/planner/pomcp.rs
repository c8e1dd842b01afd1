//! POMCP against exact answers on Tiger (the oracle of `tiger_oracle`), and the events of the
//! planner interface: reset, tree reuse, an own belief with reinvigoration, legal actions.
//!
//! The exploration constant follows Silver & Veness's rule, the range of returns (Tiger: from
//! −100 to +10, so c = 110); the C++ default (one step's reward spread, 11) leaves Tiger's
//! listening branch unexplored after one bad rollout.

use std::collections::HashMap;

use crate::tiger_oracle;
use tiger_oracle::{ACC, belief_after, exact, q_values};

use cardespot::models::tiger::{Tiger, TigerState};
use cardespot::planner::{
    Budget, DefaultPolicyLowerBound, Despot, DespotConfig, Exploration, Pomcp, PomcpConfig,
    RandomPolicy, RootBelief, TrivialUpperBound,
};
use cardespot::pomdp::exact::planner_value;
use cardespot::pomdp::{
    BeliefUpdater, EvalConfig, ExactUpdater, ParticleBelief, Planner, PlannerSeeds, Pomdp,
    SimConfig, Step, Termination, ValuedAction, evaluate, run_episode,
};
use cardespot::rng::Stream;
use cardespot::{Error, Result};

const C: f64 = 110.0;

fn config(sims: u64) -> PomcpConfig {
    PomcpConfig::default()
        .budget(Budget::Trials(sims))
        .exploration(Exploration::Fixed(C))
}

fn tiger_belief(n: i32) -> ParticleBelief<TigerState> {
    let p = belief_after(n);
    ParticleBelief::from_weighted(vec![(TigerState::Left, p), (TigerState::Right, 1.0 - p)])
        .unwrap()
}

/// Opening a door ends the episode, so Q(h, open) is the plain mean of the opening rewards
/// of the root states the simulations drew: unbiased, with σ = 110·√(p(1 − p)). Listening's
/// Q is a running mean of returns of policies no better than the optimal one, so its
/// expectation is at most the exact Q.
#[test]
fn root_values_agree_with_the_exact_ones() {
    let tiger = Tiger::default();
    let mut memo = HashMap::new();
    for n in [0, 1, 2, 3, -2] {
        let p = belief_after(n);
        let q = q_values(n, &mut memo);
        let mut planner = Pomcp::new(config(100_000)).unwrap();
        planner
            .search(&tiger, &tiger_belief(n), (11 + n) as u64)
            .unwrap();
        let sigma_open = 110.0 * (p * (1.0 - p)).sqrt();
        for (a, visits, value) in planner.root_actions() {
            let se = if a == Tiger::LISTEN {
                // Returns lie in [−100 − 20, 10]: σ ≤ 65.
                65.0 / (visits as f64).sqrt()
            } else {
                sigma_open / (visits as f64).sqrt()
            };
            eprintln!(
                "n = {n}, a = {a}: {visits} visits, Q {value:.4}, exact {:.4}, SE {se:.4}",
                q[a]
            );
            assert!(visits > 0, "n = {n}: action {a} was never tried");
            if a == Tiger::LISTEN {
                assert!(
                    value <= q[a] + 4.0 * se,
                    "n = {n}: Q(listen) {value} > {}",
                    q[a]
                );
            } else if visits >= 30 {
                assert!(
                    (value - q[a]).abs() <= 4.0 * se + 1e-9,
                    "n = {n}, a = {a}: Q {value} vs exact {} (SE {se})",
                    q[a]
                );
            }
        }
    }
}

#[test]
fn picks_the_optimal_action_where_the_margin_is_wide() {
    let tiger = Tiger::default();
    let mut memo = HashMap::new();
    // n = 0: listen (3.77) against opening (−45); n = 3: open right (9.40) against listening
    // (8.01); n = −4: open left against listening.
    for n in [0, 3, -4] {
        let (_, _, best) = exact(n, 200, &mut memo);
        let mut planner = Pomcp::new(config(100_000)).unwrap();
        let stats = planner.search(&tiger, &tiger_belief(n), 5).unwrap();
        assert_eq!(stats.action, best, "n = {n}: {stats:?}");
        assert_eq!(stats.simulations, 100_000);
    }
}

#[test]
fn same_seed_same_search_and_evaluations_do_not_depend_on_threads() {
    let tiger = Tiger::default();
    let b = tiger_belief(1);
    let mut p1 = Pomcp::new(config(3000)).unwrap();
    let mut p2 = Pomcp::new(config(3000)).unwrap();
    let s1 = p1.search(&tiger, &b, 9).unwrap();
    let s2 = p2.search(&tiger, &b, 9).unwrap();
    assert_eq!(
        (s1.action, s1.value, s1.history_nodes),
        (s2.action, s2.value, s2.history_nodes)
    );
    assert_eq!(p1.root_actions(), p2.root_actions());
    let other = p2.search(&tiger, &b, 10).unwrap();
    assert_ne!(p1.root_actions(), p2.root_actions(), "{other:?}");

    // With tree reuse a planner carries state between steps: `reset` must make episodes
    // independent of which worker ran what before.
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            evaluate(
                &tiger,
                || Pomcp::new(config(500)).unwrap(),
                ExactUpdater::new,
                &EvalConfig::default().episodes(24).seed(3),
            )
            .unwrap()
        })
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.returns(), b.returns());
    assert_eq!(
        a.episodes.iter().map(|e| &e.actions).collect::<Vec<_>>(),
        b.episodes.iter().map(|e| &e.actions).collect::<Vec<_>>()
    );
}

#[test]
fn the_subtree_under_the_step_taken_is_reused() {
    let tiger = Tiger::default();
    let mut planner = Pomcp::new(config(5000)).unwrap();
    planner.reset();
    let first = planner.search(&tiger, &tiger_belief(0), 1).unwrap();
    assert_eq!(first.reused_visits, 0);
    assert_eq!(first.action, Tiger::LISTEN);
    let kept = planner.child_visits(Tiger::LISTEN, &true).unwrap();
    assert!(kept > 100, "{kept}");
    planner.observe(Tiger::LISTEN, &true);
    let second = planner.search(&tiger, &tiger_belief(1), 2).unwrap();
    assert_eq!(second.reused_visits, kept);
    assert_eq!(second.root_visits, kept + 5000);

    // Without reuse, or when the driver skips `observe`, every search starts afresh.
    let mut fresh = Pomcp::new((config(5000)).reuse_tree(false)).unwrap();
    fresh.search(&tiger, &tiger_belief(0), 1).unwrap();
    fresh.observe(Tiger::LISTEN, &true);
    assert_eq!(
        fresh
            .search(&tiger, &tiger_belief(1), 2)
            .unwrap()
            .reused_visits,
        0
    );
    let again = planner.search(&tiger, &tiger_belief(1), 3).unwrap();
    assert_eq!(
        again.reused_visits, 0,
        "a second plan without `observe` must not reuse"
    );
}

#[test]
fn a_clone_searches_as_the_planner_it_was_cloned_from() {
    // Cloned mid-episode, with a subtree kept for reuse: the clone and the original make the
    // same search, and so does a clone of a planner that never searched.
    let tiger = Tiger::default();
    let untimed = |mut s: cardespot::planner::PomcpStats| {
        s.elapsed = std::time::Duration::ZERO;
        s
    };
    let fresh = Pomcp::new(config(2000)).unwrap();
    let mut planner = fresh.clone();
    planner.reset();
    planner.search(&tiger, &tiger_belief(0), 1).unwrap();
    planner.observe(Tiger::LISTEN, &true);
    let mut copy = planner.clone();
    let a = untimed(planner.search(&tiger, &tiger_belief(1), 2).unwrap());
    let b = untimed(copy.search(&tiger, &tiger_belief(1), 2).unwrap());
    assert!(a.reused_visits > 0, "{a:?}");
    assert_eq!(a, b);
    let mut other = fresh.clone();
    other.reset();
    let mut first = fresh;
    first.reset();
    assert_eq!(
        untimed(other.search(&tiger, &tiger_belief(0), 7).unwrap()),
        untimed(first.search(&tiger, &tiger_belief(0), 7).unwrap())
    );
}

/// The share of `Left` in a set of states, and whether it lies within 4 SE of `p`.
fn share_left(states: &[TigerState], p: f64) -> (f64, bool) {
    let n = states.len() as f64;
    let share = states.iter().filter(|s| **s == TigerState::Left).count() as f64 / n;
    let se = (p * (1.0 - p) / n).sqrt();
    (share, (share - p).abs() <= 4.0 * se)
}

#[test]
fn the_own_belief_is_the_posterior_after_reinvigoration() {
    let tiger = Tiger::default();
    let own = |sims| {
        (config(sims)).belief(RootBelief::Own {
            particles: 4000,
            tries_per_particle: 16,
        })
    };
    // After hearing "left" once, P(left) = 0.85.
    let posterior = ACC;
    for sims in [20_000, 50] {
        let mut planner = Pomcp::new(own(sims)).unwrap();
        planner.reset();
        planner.search(&tiger, &tiger_belief(0), 4).unwrap();
        assert_eq!(planner.own_belief().len(), 4000);
        planner.observe(Tiger::LISTEN, &true);
        // The states the simulations carried to the new root are exact posterior draws
        // (kept when their simulated observation matched).
        let carried = planner.own_belief().len();
        if carried > 0 {
            let (share, ok) = share_left(planner.own_belief(), posterior);
            assert!(
                ok,
                "{sims} simulations: carried share {share} from {carried}"
            );
        }
        // The next search tops them up to 4,000 by likelihood weighting.
        let stats = planner.search(&tiger, &tiger_belief(0), 5).unwrap();
        assert!(stats.root_particles >= 4000, "{stats:?}");
        let (share, ok) = share_left(planner.own_belief(), posterior);
        eprintln!(
            "{sims} simulations: {carried} carried, share left {share:.4} of {}",
            stats.root_particles
        );
        assert!(
            ok,
            "{sims} simulations: share {share} of {}",
            stats.root_particles
        );
    }
}

#[test]
fn an_own_belief_that_cannot_explain_the_observation_is_depleted() {
    // A tiger heard without error, behind the left door for sure: "heard right" is
    // impossible.
    let deaf = Tiger {
        accuracy: 1.0,
        ..Tiger::default()
    };
    let mut planner = Pomcp::new((config(200)).belief(RootBelief::Own {
        particles: 100,
        tries_per_particle: 4,
    }))
    .unwrap();
    let left = ParticleBelief::from_weighted(vec![(TigerState::Left, 1.0)]).unwrap();
    planner.search(&deaf, &left, 1).unwrap();
    planner.observe(Tiger::LISTEN, &false);
    match planner.search(&deaf, &left, 2) {
        Err(Error::BeliefDepleted { action, .. }) => assert_eq!(action, Tiger::LISTEN),
        other => panic!("expected a depleted belief, got {other:?}"),
    }

    // In an episode the planner's own belief depletes while the driver's filter (here one
    // that keeps the prior) does not: the episode ends as depleted instead of failing.
    let world = Tiger::default();
    let model = LeftForSure(deaf);
    let mut depleted = 0;
    for seed in 0..20 {
        let mut p = Pomcp::new((config(200)).belief(RootBelief::Own {
            particles: 100,
            tries_per_particle: 4,
        }))
        .unwrap();
        let r = run_episode(
            &world,
            &model,
            &mut p,
            &mut KeepPrior,
            seed,
            &SimConfig::default(),
        )
        .unwrap();
        depleted += usize::from(r.termination == Termination::BeliefDepleted);
    }
    // The model only lets the agent listen, and the world's tiger is heard behind the right
    // door at every listen with probability 0.5·0.85 + 0.5·0.15 = 0.5.
    assert!(depleted >= 18, "{depleted} of 20 episodes depleted");
}

/// A deaf tiger's model that is sure the tiger is behind the left door, and in which the
/// agent may only listen.
struct LeftForSure(Tiger);

impl Pomdp for LeftForSure {
    type State = TigerState;
    type Obs = bool;
    fn num_actions(&self) -> usize {
        3
    }
    fn discount(&self) -> f64 {
        self.0.discount
    }
    fn step(&self, s: &TigerState, a: usize, rng: &mut Stream) -> Result<Step<TigerState, bool>> {
        self.0.step(s, a, rng)
    }
    fn weighted_step(
        &self,
        s: &TigerState,
        a: usize,
        obs: bool,
        rng: &mut Stream,
    ) -> Result<Option<(TigerState, f64)>> {
        self.0.weighted_step(s, a, obs, rng)
    }
    fn initial_belief(&self) -> Vec<(TigerState, f64)> {
        vec![(TigerState::Left, 1.0)]
    }
    fn legal(&self, _s: &TigerState, a: usize) -> bool {
        a == Tiger::LISTEN
    }
    fn max_reward(&self) -> f64 {
        10.0
    }
    fn best_worst_action(&self) -> ValuedAction {
        self.0.best_worst_action()
    }
}

/// A filter that never updates: the belief stays the prior.
struct KeepPrior;

impl<P: Pomdp> BeliefUpdater<P> for KeepPrior {
    fn update(
        &mut self,
        _model: &P,
        _belief: &mut ParticleBelief<P::State>,
        _a: usize,
        _obs: P::Obs,
        _step: usize,
        _rng: &mut Stream,
    ) -> Result<()> {
        Ok(())
    }
}

/// With per-history seeds, a simulation budget and no reuse, POMCP is one fixed policy over
/// histories: the Monte Carlo mean of its episodes estimates the exact value `planner_value`
/// computes, and no policy beats V*.
#[test]
fn the_exact_value_of_pomcp_is_what_its_episodes_estimate() {
    let tiger = Tiger::default();
    let cfg = (config(2000)).reuse_tree(false);
    let horizon = 6;
    let mut planner = Pomcp::new(cfg).unwrap();
    let exact_value = planner_value(&tiger, &tiger, &mut planner, horizon, 17, 100_000).unwrap();
    let optimum = cardespot::pomdp::exact::solve_pomdp(&tiger, horizon, 100_000)
        .unwrap()
        .value;
    assert!(
        exact_value <= optimum + 1e-9,
        "{exact_value} > V* {optimum}"
    );
    let eval = evaluate(
        &tiger,
        || Pomcp::new(cfg).unwrap(),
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
}

/// Tiger where opening the right door is illegal, and simulating it is an error: any planner
/// that ever tries it, in its tree or its rollouts, fails the search.
struct NoOpenRight(Tiger);

impl Pomdp for NoOpenRight {
    type State = TigerState;
    type Obs = bool;
    fn num_actions(&self) -> usize {
        3
    }
    fn discount(&self) -> f64 {
        self.0.discount
    }
    fn step(&self, s: &TigerState, a: usize, rng: &mut Stream) -> Result<Step<TigerState, bool>> {
        if a == Tiger::OPEN_RIGHT {
            return Err(Error::InvalidQuery("simulated an illegal action".into()));
        }
        self.0.step(s, a, rng)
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
    fn legal(&self, _s: &TigerState, a: usize) -> bool {
        a != Tiger::OPEN_RIGHT
    }
}

#[test]
fn planners_never_search_an_illegal_action() {
    let model = NoOpenRight(Tiger::default());
    // At n = 3 opening the right door would be optimal.
    let belief = tiger_belief(3);
    let mut pomcp = Pomcp::new(config(20_000)).unwrap();
    let stats = pomcp.search(&model, &belief, 1).unwrap();
    assert_ne!(stats.action, Tiger::OPEN_RIGHT);
    assert!(
        pomcp
            .root_actions()
            .iter()
            .all(|&(a, n, _)| a != Tiger::OPEN_RIGHT || n == 0)
    );
    let mut despot = Despot::new(
        DespotConfig::default().budget(Budget::Trials(300)),
        DefaultPolicyLowerBound::new(RandomPolicy),
        TrivialUpperBound,
    )
    .unwrap();
    let d = despot.search(&model, &belief, 1).unwrap();
    assert_ne!(d.action, Tiger::OPEN_RIGHT);
    assert!(
        despot
            .nodes()
            .all(|n| n.belief || n.action != Tiger::OPEN_RIGHT)
    );
}

#[test]
fn bad_settings_are_named() {
    let e = Pomcp::<Tiger>::new(PomcpConfig::default().exploration(Exploration::Fixed(f64::NAN)))
        .unwrap_err();
    assert!(e.to_string().contains("exploration"), "{e}");
    let e = Pomcp::<Tiger>::new(PomcpConfig::default().budget(Budget::Trials(0))).unwrap_err();
    assert!(e.to_string().contains("budget"), "{e}");
    let e = Pomcp::<Tiger>::new(PomcpConfig::default().belief(RootBelief::Own {
        particles: 0,
        tries_per_particle: 1,
    }))
    .unwrap_err();
    assert!(e.to_string().contains("belief"), "{e}");
    // A model whose reward range makes c negative.
    struct Backwards(Tiger);
    impl Pomdp for Backwards {
        type State = TigerState;
        type Obs = bool;
        fn num_actions(&self) -> usize {
            3
        }
        fn discount(&self) -> f64 {
            0.95
        }
        fn step(&self, s: &TigerState, a: usize, r: &mut Stream) -> Result<Step<TigerState, bool>> {
            self.0.step(s, a, r)
        }
        fn initial_belief(&self) -> Vec<(TigerState, f64)> {
            self.0.initial_belief()
        }
        fn max_reward(&self) -> f64 {
            -50.0
        }
        fn best_worst_action(&self) -> ValuedAction {
            self.0.best_worst_action()
        }
    }
    let mut p = Pomcp::new(PomcpConfig::default().budget(Budget::Trials(10))).unwrap();
    let m = Backwards(Tiger::default());
    let b = ParticleBelief::from_weighted(m.initial_belief()).unwrap();
    let e = p.search(&m, &b, 0).unwrap_err();
    assert!(e.to_string().contains("Exploration::Fixed"), "{e}");
}
