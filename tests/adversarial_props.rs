//! Random and extreme inputs to every distribution constructor: the result is an
//! `InvalidParameter` error naming the distribution, or a distribution whose draws and
//! log-densities are never NaN and never +∞ — whatever the parameters.

use cardespot::dist::{
    Bernoulli, Beta, Categorical, Dirichlet, Distribution, Gamma, MultivariateNormal, Normal,
    Uniform, UniformInt,
};
use cardespot::nalgebra::{Matrix2, Vector2};
use cardespot::rng::stream;
use cardespot::{Error, Result};
use proptest::prelude::*;

/// Ordinary values, boundaries and the values users get wrong.
fn extreme() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -10.0f64..10.0,
        1 => Just(0.0),
        1 => Just(-0.0),
        1 => Just(1.0),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(f64::MAX),
        1 => Just(f64::MIN_POSITIVE),
        1 => Just(5e-324),
        1 => Just(1e300),
        1 => Just(1e-300),
        1 => Just(1.0 + 1e-7),
    ]
}

/// Either an error naming `dist`, or draws and densities that are never NaN or +∞.
fn check<D: Distribution<f64>>(
    made: Result<D>,
    dist: &str,
    probe: &[D::Value],
) -> std::result::Result<(), TestCaseError> {
    match made {
        Err(Error::InvalidParameter { dist: d, .. }) => {
            prop_assert_eq!(d, dist);
        }
        Err(other) => prop_assert!(false, "{dist}: unexpected error {other:?}"),
        Ok(d) => {
            let mut rng = stream(11, 0, 0);
            for _ in 0..20 {
                let x = d.sample(&mut rng);
                let lp = d.log_prob(&x);
                prop_assert!(!lp.is_nan() && lp != f64::INFINITY, "{dist}: log_prob {lp}");
            }
            for x in probe {
                let lp = d.log_prob(x);
                prop_assert!(!lp.is_nan() && lp != f64::INFINITY, "{dist}: log_prob {lp}");
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn scalar_distributions(a in extreme(), b in extreme(), x in extreme()) {
        check(Bernoulli::new(a), "Bernoulli", &[true, false])?;
        check(Normal::new(a, b), "Normal", &[x, a])?;
        check(Uniform::new(a, b), "Uniform", &[x, a, b])?;
        check(Gamma::new(a, b), "Gamma", &[x, 0.0])?;
        // Beta's density is unbounded at 0 and 1 for shapes below 1: probes stay inside.
        let inside = if x > 0.0 && x < 1.0 { x } else { 0.5 };
        check(Beta::new(a, b), "Beta", &[inside])?;
    }

    #[test]
    fn vector_distributions(ws in proptest::collection::vec(extreme(), 1..6), x in extreme()) {
        check(Categorical::<usize>::new(&ws), "Categorical", &[0, ws.len() + 3])?;
        check(Categorical::<usize>::from_weights(&ws), "Categorical", &[0])?;
        let probe = cardespot::dist::Simplex::from_slice(&vec![1.0 / ws.len() as f64; ws.len()]);
        check(Dirichlet::new(&ws), "Dirichlet", &[probe])?;
        let n = (x.abs().min(1e6)) as usize;
        check(UniformInt::new(n), "UniformInt", &[0, n.saturating_sub(1)])?;
    }

    #[test]
    fn multivariate_normal(m in extreme(), s in extreme(), r in extreme(), x in extreme()) {
        let cov = Matrix2::new(s, r, r, s);
        check(
            MultivariateNormal::new(Vector2::new(m, 0.0), cov),
            "MultivariateNormal",
            &[Vector2::new(x, x)],
        )?;
    }
}

// ---------------------------------------------------------------------------------------------
// Planner settings: refused by validation, or a search that returns a legal action.

mod planners {
    use std::time::Duration;

    use cardespot::models::tiger::Tiger;
    use cardespot::planner::{
        Budget, DefaultPolicyLowerBound, Despot, DespotConfig, Exploration, MAX_DEPTH, Pomcp,
        PomcpConfig, RandomPolicy, RootBelief, TrivialUpperBound,
    };
    use cardespot::pomdp::{ParticleBelief, Planner, Pomdp};
    use cardespot::{Error, Result};
    use proptest::prelude::*;

    fn size() -> impl Strategy<Value = usize> {
        prop_oneof![
            Just(0usize),
            Just(1),
            Just(2),
            Just(7),
            Just(500),
            Just(1_000_000),
            Just(MAX_DEPTH + 1),
            Just(u32::MAX as usize + 1),
            Just(usize::MAX),
        ]
    }

    fn real() -> impl Strategy<Value = f64> {
        prop_oneof![
            -2.0f64..2.0,
            Just(0.0),
            Just(1.0),
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(-1.0),
            Just(1e300),
        ]
    }

    fn budget() -> impl Strategy<Value = Budget> {
        prop_oneof![
            (0u64..40).prop_map(Budget::Trials),
            Just(Budget::Trials(u64::MAX)),
            Just(Budget::Time(Duration::ZERO)),
            Just(Budget::Time(Duration::from_millis(2))),
            Just(Budget::Time(Duration::from_secs(3600))),
            Just(Budget::Time(Duration::MAX)),
        ]
    }

    /// Long budgets that pass validation are replaced by a short one for the run itself.
    fn runnable(b: Budget) -> Budget {
        match b {
            Budget::Trials(n) => Budget::Trials(n.min(40)),
            Budget::Time(_) => Budget::Time(Duration::from_millis(2)),
        }
    }

    fn outcome(made: Result<impl Planner<Tiger>>) -> std::result::Result<(), TestCaseError> {
        match made {
            Err(Error::InvalidConfig { .. }) => Ok(()),
            Err(e) => Err(TestCaseError::fail(format!("unexpected error {e:?}"))),
            Ok(mut planner) => {
                let tiger = Tiger::default();
                let belief = ParticleBelief::from_weighted(tiger.initial_belief()).unwrap();
                planner.reset();
                match planner.plan(&tiger, &belief, 3) {
                    Ok(info) => {
                        prop_assert!(info.action < tiger.num_actions());
                        Ok(())
                    }
                    // A setting that passed validation may still meet the model's own limits,
                    // but only as a typed error.
                    Err(e) => {
                        prop_assert!(!e.to_string().is_empty());
                        Ok(())
                    }
                }
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

        #[test]
        fn despot_settings(k in size(), d in size(), lambda in real(), xi in real(),
                           eps in real(), b in budget(), cap in prop::option::of(0u64..5)) {
            let cfg = DespotConfig {
                scenarios: k,
                depth: d,
                lambda,
                xi,
                epsilon0: eps,
                budget: b,
                max_trials: cap,
                ..DespotConfig::default()
            };
            let made = cfg.validate().and_then(|()| {
                Despot::new(
                    DespotConfig { budget: runnable(b), ..cfg },
                    DefaultPolicyLowerBound::new(RandomPolicy),
                    TrivialUpperBound,
                )
            });
            outcome(made)?;
        }

        #[test]
        fn pomcp_settings(d in size(), c in real(), b in budget(), n in size(), tries in size(),
                          own in any::<bool>(), reuse in any::<bool>(),
                          cap in prop::option::of(0u64..5)) {
            let cfg = PomcpConfig {
                budget: b,
                max_simulations: cap,
                depth: d,
                exploration: if c.is_nan() { Exploration::FromRewardRange } else { Exploration::Fixed(c) },
                reuse_tree: reuse,
                belief: if own {
                    RootBelief::Own { particles: n, tries_per_particle: tries }
                } else {
                    RootBelief::Given
                },
            };
            let made = cfg.validate().and_then(|()| {
                Pomcp::<Tiger>::new(PomcpConfig { budget: runnable(b), ..cfg })
            });
            outcome(made)?;
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Learner settings: refused, or a fit whose parameters are finite and in their support.

mod learner {
    use cardespot::learn::{AdamConfig, Dataset, MapConfig, Var, fit_map};
    use cardespot::prelude::*;
    use proptest::prelude::*;

    #[model]
    fn coin<R: Real>() -> bool {
        let p = sample!(Beta::with_params(R::from_f64(2.0), R::from_f64(2.0))?);
        let x = sample!(Bernoulli::with_prob(p)?);
        x
    }

    fn size() -> impl Strategy<Value = usize> {
        // Mostly valid values, so that fits run, with the bad ones mixed in.
        prop_oneof![
            1 => Just(0usize),
            3 => Just(1),
            3 => Just(3),
            3 => Just(10),
            1 => Just(11),
            1 => Just(100_000_001),
            1 => Just(usize::MAX),
        ]
    }

    fn real() -> impl Strategy<Value = f64> {
        prop_oneof![
            12 => 0.001f64..0.999,
            1 => Just(0.0),
            1 => Just(1.0),
            1 => Just(2.0),
            1 => Just(-1.0),
            1 => Just(1e6),
            1 => Just(f64::NAN),
            1 => Just(f64::INFINITY),
        ]
    }

    static FITS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

    #[test]
    fn some_generated_settings_fit() {
        map_settings();
        assert!(
            FITS.load(std::sync::atomic::Ordering::Relaxed) >= 10,
            "too few valid settings"
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

        fn map_settings(steps in size(), batch in prop::option::of(size()), tol in prop::option::of(real()),
                        lr in real(), b1 in real(), b2 in real(), eps in real(), paths in size()) {
            let mut d = Dataset::new(&["x"]).unwrap();
            for i in 0..10 {
                d.push_values([i % 3 == 0]).unwrap();
            }
            let cfg = MapConfig {
                adam: AdamConfig { lr, beta1: b1, beta2: b2, eps },
                // Long fits that pass validation run 20 steps here.
                steps: if steps > 20 && steps <= cardespot::learn::MAX_STEPS { 20 } else { steps },
                batch,
                rel_tol: tol,
                max_paths: paths,
                ..MapConfig::default()
            };
            match fit_map(&coin::<Var>(), &d.group(), &cfg) {
                Ok(fit) => {
                    FITS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let p = fit.params.get("p").unwrap()[0];
                    prop_assert!(p > 0.0 && p < 1.0, "p = {p}");
                    prop_assert!(fit.losses.iter().all(|l| l.is_finite()));
                }
                Err(Error::InvalidConfig { .. } | Error::InvalidQuery(_)
                    | Error::Diverged { .. } | Error::TooManyExecutions { .. }) => {}
                Err(e) => prop_assert!(false, "unexpected error {e:?}"),
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Queries: evidence of any value gives a typed error, or answers that agree with the closed
// form (exact) and are finite and normalised (importance sampling).

mod queries {
    use cardespot::infer::{ImportanceOptions, importance_with};
    use cardespot::prelude::*;
    use proptest::prelude::*;

    /// Rain with probability 0.3; a rain gauge reads N(rain ? 1 : 0, σ).
    #[model]
    fn gauge(reading: f64, sigma: f64) -> bool {
        let rain = sample!(Bernoulli::new(0.3)?);
        let level = if rain { 1.0 } else { 0.0 };
        observe!("r" => Normal::new(level, sigma)?, reading);
        rain
    }

    fn real() -> impl Strategy<Value = f64> {
        prop_oneof![
            6 => -3.0f64..4.0,
            1 => Just(0.0),
            1 => Just(f64::NAN),
            1 => Just(f64::INFINITY),
            1 => Just(f64::NEG_INFINITY),
            1 => Just(1e300),
            1 => Just(1e-300),
            1 => Just(-1.0),
        ]
    }

    fn typed(e: &Error) -> bool {
        matches!(
            e,
            Error::InvalidParameter { .. }
                | Error::ZeroEvidence { .. }
                | Error::UnboundedDensity { .. }
                | Error::InvalidQuery(_)
                | Error::MemoryLimit { .. }
                | Error::TooManySites { .. }
        )
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

        #[test]
        fn evidence_of_any_value(reading in real(), sigma in real(), particles in 0usize..300,
                                 max_sites in 0usize..4, seed in any::<u64>()) {
            let model = gauge(reading, sigma);
            match model.enumerate() {
                Ok(q) => {
                    // Closed form: P(rain | r) = 0.3 N(r; 1, σ) / (0.3 N(r; 1, σ) + 0.7 N(r; 0, σ)).
                    let l1 = -((reading - 1.0) / sigma).powi(2) / 2.0;
                    let l0 = -(reading / sigma).powi(2) / 2.0;
                    let m = l1.max(l0);
                    let (a, b) = (0.3 * (l1 - m).exp(), 0.7 * (l0 - m).exp());
                    let want = a / (a + b);
                    let got = q.probability(|r| *r);
                    prop_assert!((got - want).abs() < 1e-9, "exact {got} vs closed form {want}");
                }
                Err(e) => prop_assert!(typed(&e), "enumerate: {e:?}"),
            }
            let opts = ImportanceOptions { particles, seed, max_sites, ..ImportanceOptions::default() };
            match importance_with(&model, opts) {
                Ok(q) => {
                    let p = q.probability(|r| *r);
                    prop_assert!((0.0..=1.0).contains(&p.mean), "{p:?}");
                    prop_assert!(p.std_error.is_finite() && p.std_error >= 0.0, "{p:?}");
                    prop_assert!(q.log_evidence().is_finite() && q.ess() >= 1.0 - 1e-9);
                }
                Err(e) => prop_assert!(typed(&e), "importance: {e:?}"),
            }
        }
    }
}
