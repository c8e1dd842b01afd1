//! Bad input gives errors that name what is wrong.

use std::time::Duration;

use cardespot::Error;
use cardespot::models::tiger::{Tiger, TigerState};
use cardespot::planner::{
    Budget, DefaultPolicyLowerBound, Despot, DespotConfig, RandomPolicy, TrivialLowerBound,
    TrivialUpperBound,
};
use cardespot::pomdp::{
    BeliefUpdater, ExactUpdater, ParticleBelief, ParticleFilter, Pomdp, Step, ValuedAction,
};
use cardespot::rng::{Stream, stream};

fn config_error(cfg: DespotConfig) -> String {
    let e = Despot::<Tiger, _, _>::new(cfg, TrivialLowerBound, TrivialUpperBound).unwrap_err();
    // The planner's own error type, and the crate's error it converts into: the same text.
    let text = e.to_string();
    let general = Error::from(e);
    assert!(
        matches!(general, Error::InvalidConfig { .. }),
        "{general:?}"
    );
    assert_eq!(general.to_string(), text);
    text
}

#[test]
fn invalid_configs_name_the_parameter() {
    let d = DespotConfig::default();
    assert!(config_error(d.scenarios(0)).contains("`scenarios`"));
    assert!(config_error(d.depth(0)).contains("`depth`"));
    // γ belongs to the model: a search refuses a model whose discount is out of range.
    for g in [0.0, 1.0, -0.5, 1.5, f64::NAN] {
        let tiger = Tiger {
            discount: g,
            ..Tiger::default()
        };
        let belief = ParticleBelief::from_weighted(tiger.initial_belief()).unwrap();
        let mut p = Despot::new(
            d.budget(Budget::Trials(1)),
            TrivialLowerBound,
            TrivialUpperBound,
        )
        .unwrap();
        let e = p.search(&tiger, &belief, 0).unwrap_err();
        let m = e.to_string();
        assert!(
            matches!(e, Error::InvalidConfig { .. })
                && m.contains("`discount`")
                && m.contains("between 0 and 1"),
            "{m}"
        );
    }
    assert!(config_error(d.lambda(-1.0)).contains("`lambda`"));
    assert!(config_error(d.xi(1.5)).contains("`xi`"));
    assert!(config_error(d.budget(Budget::Trials(0))).contains("`budget`"));
    assert!(config_error(d.budget(Budget::Time(Duration::ZERO))).contains("`budget`"));
    assert!(config_error(d.max_trials(Some(0))).contains("`max_trials`"));
    assert!(config_error(d.epsilon0(f64::NAN)).contains("`epsilon0`"));
}

/// Tiger whose listening reward is NaN.
struct NanTiger;

impl Pomdp for NanTiger {
    type State = TigerState;
    type Obs = bool;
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
    ) -> cardespot::Result<Step<TigerState, bool>> {
        let mut out = Tiger::default().step(s, a, rng)?;
        if a == Tiger::LISTEN {
            out.reward = f64::NAN;
        }
        Ok(out)
    }
    fn initial_belief(&self) -> Vec<(TigerState, f64)> {
        Tiger::default().initial_belief()
    }
    fn max_reward(&self) -> f64 {
        10.0
    }
    fn best_worst_action(&self) -> ValuedAction {
        ValuedAction {
            action: 0,
            value: -1.0,
        }
    }
}

#[test]
fn nan_reward_is_an_error() {
    let cfg = DespotConfig::default()
        .scenarios(10)
        .budget(Budget::Trials(5));
    let belief = ParticleBelief::from_weighted(NanTiger.initial_belief()).unwrap();
    // From the expansion …
    let mut p = Despot::new(cfg, TrivialLowerBound, TrivialUpperBound).unwrap();
    let e = p.search(&NanTiger, &belief, 1).unwrap_err();
    assert!(
        matches!(e, Error::NonFiniteReward { action: 0, .. }),
        "{e:?}"
    );
    assert!(e.to_string().contains("non-finite reward"), "{e}");
    // … and from a rollout (a random policy will listen).
    let mut p = Despot::new(
        cfg,
        DefaultPolicyLowerBound::new(RandomPolicy),
        TrivialUpperBound,
    )
    .unwrap();
    let e = p.search(&NanTiger, &belief, 2).unwrap_err();
    assert!(matches!(e, Error::NonFiniteReward { .. }), "{e:?}");
}

#[test]
fn depleted_belief_is_a_typed_error() {
    let tiger = Tiger {
        accuracy: 1.0,
        ..Tiger::default()
    };
    let mut belief = ParticleBelief::from_weighted(vec![(TigerState::Left, 1.0)]).unwrap();
    // With a perfect sensor, hearing "right" contradicts the belief "left".
    let e = ExactUpdater::new()
        .update(
            &tiger,
            &mut belief,
            Tiger::LISTEN,
            false,
            3,
            &mut stream(0, 0, 0),
        )
        .unwrap_err();
    assert!(
        matches!(
            e,
            Error::BeliefDepleted {
                step: 3,
                action: 0,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("lost every particle"));
    let e = ParticleFilter::new(10)
        .update(
            &tiger,
            &mut belief,
            Tiger::LISTEN,
            false,
            4,
            &mut stream(0, 0, 0),
        )
        .unwrap_err();
    assert!(matches!(e, Error::BeliefDepleted { step: 4, .. }), "{e:?}");
}

#[test]
fn invalid_beliefs_are_errors() {
    let e = ParticleBelief::<TigerState>::from_weighted(vec![]).unwrap_err();
    assert!(e.to_string().contains("at least one particle"));
    let e = ParticleBelief::from_weighted(vec![(TigerState::Left, -1.0)]).unwrap_err();
    assert!(e.to_string().contains("weight -1"));
    let e = ParticleBelief::from_weighted(vec![(TigerState::Left, 0.0)]).unwrap_err();
    assert!(e.to_string().contains("zero"));
}

#[test]
fn exact_and_particle_updates_agree_on_tiger() {
    let tiger = Tiger::default();
    let start = ParticleBelief::from_weighted(tiger.initial_belief()).unwrap();
    let mut exact = start.clone();
    ExactUpdater::new()
        .update(&tiger, &mut exact, 0, true, 0, &mut stream(0, 0, 0))
        .unwrap();
    assert!((exact.weights()[0] - 0.85).abs() < 1e-12);
    assert_eq!(exact.states()[0], TigerState::Left);
    let big = ParticleBelief::new(
        (0..20_000)
            .map(|i| {
                if i % 2 == 0 {
                    TigerState::Left
                } else {
                    TigerState::Right
                }
            })
            .collect(),
        vec![1.0; 20_000],
    )
    .unwrap();
    let mut pf = big.clone();
    ParticleFilter::new(20_000)
        .update(&tiger, &mut pf, 0, true, 0, &mut stream(1, 0, 0))
        .unwrap();
    let left: f64 = pf
        .states()
        .iter()
        .zip(pf.weights())
        .filter(|(s, _)| **s == TigerState::Left)
        .map(|(_, w)| w)
        .sum();
    // Reweighting is exact here (Tiger's listen does not move the tiger); ESS stays high.
    assert!((left - 0.85).abs() < 1e-9, "{left}");
}
