//! Property tests over beliefs and evaluation settings: random and extreme weights, particle
//! counts, resampling thresholds, episode counts, histogram bins and step limits give a typed
//! error exactly when they are outside their documented domains, and otherwise an answer
//! equal to an exact oracle (normalisation, Bayes' rule, the evaluation's own records).

use cardespot::Error;
use cardespot::models::tiger::{Tiger, TigerState};
use cardespot::planner::{Budget, Pomcp, PomcpConfig};
use cardespot::pomdp::{
    BeliefUpdater, EvalConfig, ExactUpdater, MAX_EPISODE_STEPS, MAX_EPISODES, MAX_FILTER_PARTICLES,
    MAX_HISTOGRAM_BINS, MAX_RECORD_BYTES, ParticleBelief, ParticleFilter, SimConfig, evaluate,
};
use cardespot::rng::stream;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// Weights as users get them: ordinary, zero, subnormal, huge, negative and not finite.
fn weight() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => 0.0f64..10.0,
        1 => Just(0.0),
        1 => Just(5e-324),
        1 => Just(f64::MAX),
        1 => Just(1e300),
        1 => Just(-1.0),
        1 => Just(-0.0),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
    ]
}

fn count(limit: usize) -> impl Strategy<Value = usize> {
    prop_oneof![
        Just(0usize),
        Just(1),
        Just(2),
        Just(3),
        Just(limit),
        Just(limit + 1),
        Just(usize::MAX),
    ]
}

fn fraction() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => 0.0f64..=1.0,
        1 => Just(-0.1),
        1 => Just(1.5),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, rng_seed: RngSeed::Fixed(0xBE11EF), ..ProptestConfig::default() })]

    #[test]
    fn any_weights_make_a_normalised_belief_or_an_invalid_belief(ws in proptest::collection::vec(weight(), 0..8)) {
        let states: Vec<usize> = (0..ws.len()).collect();
        let valid = !ws.is_empty()
            && ws.iter().all(|w| w.is_finite() && *w >= 0.0)
            && ws.iter().any(|w| *w > 0.0);
        match ParticleBelief::new(states, ws.clone()) {
            Err(e) => {
                prop_assert!(!valid, "refused valid weights {ws:?}: {e}");
                prop_assert!(matches!(e, Error::InvalidBelief(_)), "{e:?}");
            }
            Ok(b) => {
                prop_assert!(valid, "accepted {ws:?}");
                // Oracle: scale by the largest weight (no overflow), then normalise.
                let max = ws.iter().copied().fold(0.0, f64::max);
                let scaled: Vec<f64> = ws.iter().map(|w| w / max).collect();
                let total: f64 = scaled.iter().sum();
                for (got, s) in b.weights().iter().zip(&scaled) {
                    prop_assert!((got - s / total).abs() <= 1e-12, "{got} vs {}", s / total);
                }
                let sum: f64 = b.weights().iter().sum();
                prop_assert!((sum - 1.0).abs() <= 1e-12, "weights sum to {sum}");
                prop_assert!(b.ess() >= 1.0 - 1e-9 && b.ess() <= b.len() as f64 + 1e-9);
            }
        }
    }

    #[test]
    fn any_filter_setting_is_refused_or_agrees_with_bayes(n in count(20_000), ess in fraction(),
                                                          p_left in 0.0f64..=1.0, heard_left in any::<bool>(),
                                                          seed in any::<u64>()) {
        let tiger = Tiger::default();
        let prior = vec![(TigerState::Left, p_left), (TigerState::Right, 1.0 - p_left)];
        let Ok(mut belief) = ParticleBelief::from_weighted(prior.clone()) else {
            return Ok(());
        };
        let acc = tiger.accuracy;
        let (l, r) = if heard_left { (acc, 1.0 - acc) } else { (1.0 - acc, acc) };
        let evidence = p_left * l + (1.0 - p_left) * r;
        let q = p_left * l / evidence;
        let p_of_left = |b: &ParticleBelief<TigerState>| -> f64 {
            b.states().iter().zip(b.weights()).filter(|(s, _)| **s == TigerState::Left).map(|(_, w)| w).sum()
        };
        // The exact update is Bayes' rule.
        let mut exact = ParticleBelief::from_weighted(prior).unwrap();
        let mut rng = stream(seed, 0, 0);
        ExactUpdater::new().update(&tiger, &mut exact, Tiger::LISTEN, heard_left, 0, &mut rng).unwrap();
        prop_assert!((p_of_left(&exact) - q).abs() < 1e-12);
        let mut filter = ParticleFilter::new(n);
        filter.ess_fraction = ess;
        let valid = (1..=MAX_FILTER_PARTICLES).contains(&n) && (0.0..=1.0).contains(&ess);
        match filter.update(&tiger, &mut belief, Tiger::LISTEN, heard_left, 0, &mut rng) {
            Err(e) => {
                prop_assert!(!valid, "refused n = {n}, ess_fraction = {ess}: {e}");
                prop_assert!(matches!(e, Error::InvalidConfig { param, .. }
                    if param == "ParticleFilter::n" || param == "ParticleFilter::ess_fraction"), "{e:?}");
            }
            Ok(()) => {
                prop_assert!(valid, "accepted n = {n}, ess_fraction = {ess}");
                // The filter draws n particles from the two-particle prior and reweighs them:
                // within 4 standard errors of Bayes' answer (plus the 2/n of systematic draws).
                let nf = n as f64;
                let bound = 4.0 * (q * (1.0 - q) / nf).sqrt() + 2.0 / nf + 1e-9;
                let got = p_of_left(&belief);
                prop_assert!((got - q).abs() <= bound, "n = {n}: P(left) {got} vs {q} ± {bound}");
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 120, rng_seed: RngSeed::Fixed(0xE7A1), ..ProptestConfig::default() })]

    #[test]
    fn any_evaluation_setting_is_refused_or_summarises_its_own_episodes(
        episodes in count(MAX_EPISODES), bins in count(MAX_HISTOGRAM_BINS),
        max_steps in count(MAX_EPISODE_STEPS), seed in any::<u64>(),
    ) {
        let tiger = Tiger::default();
        let cfg = EvalConfig::default()
            .episodes(episodes)
            .seed(seed)
            .histogram_bins(bins)
            .sim(SimConfig::default().max_steps(max_steps));
        let valid = (2..=MAX_EPISODES).contains(&episodes)
            && (1..=MAX_HISTOGRAM_BINS).contains(&bins)
            && (1..=MAX_EPISODE_STEPS).contains(&max_steps)
            && episodes.saturating_mul(max_steps).saturating_mul(8) <= MAX_RECORD_BYTES;
        // Run only what is cheap: a valid setting with many episodes is checked by validation.
        if valid && episodes > 3 {
            prop_assert!(cfg.validate().is_ok());
            return Ok(());
        }
        let planner = || Pomcp::new(PomcpConfig::default().budget(Budget::Trials(20))).unwrap();
        match evaluate(&tiger, planner, ExactUpdater::new, &cfg) {
            Err(e) => {
                prop_assert!(!valid, "refused {cfg:?}: {e}");
                prop_assert!(matches!(e, Error::InvalidConfig { param, .. }
                    if ["episodes", "histogram_bins", "max_steps"].contains(&param)), "{e:?}");
                prop_assert!(cfg.validate().is_err());
            }
            Ok(eval) => {
                prop_assert!(valid, "accepted {cfg:?}");
                prop_assert_eq!(eval.episodes.len(), episodes);
                let returns = eval.returns();
                let mean = returns.iter().sum::<f64>() / returns.len() as f64;
                prop_assert!((eval.mean - mean).abs() < 1e-9);
                prop_assert!(eval.std_error.is_finite() && eval.std_error >= 0.0);
                prop_assert_eq!(eval.histogram.counts.len(), bins);
                prop_assert_eq!(eval.histogram.counts.iter().sum::<usize>(), episodes);
                for (i, ep) in eval.episodes.iter().enumerate() {
                    prop_assert!(ep.steps <= max_steps && ep.steps == ep.actions.len());
                    prop_assert_eq!(ep.seed, cfg.episode_seed(i as u64));
                }
            }
        }
    }
}
