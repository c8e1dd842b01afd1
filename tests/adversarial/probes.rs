//! Hostile input, as a user might give it by mistake: every case is a typed error that names
//! what is wrong, or an answer that agrees with an exact one — never a panic, NaN, hang or a
//! silently wrong result. Each test here failed before the fix it guards.

use std::time::Duration;

use cardespot::dist::Distribution;
use cardespot::dist::{Categorical, Dirichlet, Simplex};
use cardespot::effects::Assignment;
use cardespot::infer::{
    EnumerateOptions, ImportanceOptions, Record, enumerate_with, importance_with,
};
use cardespot::learn::{
    AdamConfig, Dataset, FittedParam, Grouped, MapConfig, Params, SupportKind, WithParams, fit_map,
};
use cardespot::models::gridworld::LearnedDynamics;
use cardespot::models::tiger::Tiger;
use cardespot::planner::{
    Budget, Despot, DespotConfig, MAX_DEPTH, Pomcp, PomcpConfig, TrivialLowerBound,
    TrivialUpperBound,
};
use cardespot::prelude::*;
use cardespot::value::{SiteValue, Value};

// ---------------------------------------------------------------------------------------------
// Site indices

/// All of the coins `x[i]`, for the given indices, come up heads.
#[model]
fn indexed_coins(indices: &'static [i64]) -> bool {
    let mut all = true;
    for &i in indices {
        let x = sample!([i] => Bernoulli::new(0.5)?);
        all &= x;
    }
    all
}

#[test]
fn a_negative_index_is_an_error_naming_the_site() {
    // Before: `x[-1]` was silently `x[4294967295]`.
    let e = indexed_coins(&[0, -1]).enumerate().unwrap_err();
    assert!(
        matches!(
            e,
            Error::InvalidIndex {
                site: "x",
                position: 0,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("-1"), "{e}");
}

#[test]
fn an_index_past_u32_does_not_alias_index_zero() {
    // Before: `x[2^32]` was `x[0]`, so conditioning on `x[0]` also fixed it, and
    // P(x[0] ∧ x[2^32] | x[0]) came out 1 where the truth is 0.5.
    let e = indexed_coins(&[0, 1 << 32])
        .condition(values! { "x[0]" => true })
        .enumerate()
        .unwrap_err();
    assert!(matches!(e, Error::InvalidIndex { site: "x", .. }), "{e:?}");
    // The largest valid index is a distinct address: the answer is exact.
    let q = indexed_coins(&[0, u32::MAX as i64])
        .condition(values! { "x[0]" => true })
        .enumerate()
        .unwrap();
    assert!((q.probability(|v| *v) - 0.5).abs() < 1e-12);
}

#[test]
fn the_same_failure_without_recording() {
    // The bridge runs models with `Record::Nothing`, where duplicate addresses are not
    // checked: the index check must not depend on recording.
    let opts = EnumerateOptions::default().record(Record::Nothing);
    let e = enumerate_with(&indexed_coins(&[0, 1 << 32]), opts).unwrap_err();
    assert!(matches!(e, Error::InvalidIndex { .. }), "{e:?}");
}

// ---------------------------------------------------------------------------------------------
// Supports, densities and values

#[model]
fn huge_uniform(n: usize) -> usize {
    let k = sample!(UniformInt::new(n)?);
    k
}

#[test]
fn a_support_past_u32_is_not_cut_to_its_low_bits() {
    // Before: UniformInt::new(2^32 + 2) enumerated 2 outcomes with evidence 4.7e-10.
    let opts = EnumerateOptions::default()
        .record(Record::Nothing)
        .max_executions(1000);
    let e = enumerate_with(&huge_uniform((1usize << 32) + 2), opts).unwrap_err();
    assert!(
        matches!(e, Error::TooManyExecutions { limit: 1000 }),
        "{e:?}"
    );
}

#[model]
fn sparse_prior() -> f64 {
    let p = sample!(Dirichlet::symmetric(3, 0.5)?);
    p.as_slice()[0]
}

#[test]
fn conditioning_where_a_density_is_unbounded_is_an_error() {
    // Before: Dirichlet(0.5) at a point with a zero coordinate has log-density +∞, and the
    // query returned NaN evidence, NaN weights and NaN ESS with no error.
    let on_boundary = Simplex::from_slice(&[0.0, 0.5, 0.5]);
    let e = sparse_prior()
        .condition(values! { "p" => on_boundary })
        .importance(100, 7)
        .unwrap_err();
    assert!(
        matches!(e, Error::UnboundedDensity { ref site, dist: "Dirichlet" } if site == "p"),
        "{e:?}"
    );
    // Inside the simplex the density is finite and the query is fine.
    let inside = Simplex::from_slice(&[0.2, 0.3, 0.5]);
    let q = sparse_prior()
        .condition(values! { "p" => inside })
        .importance(10, 7)
        .unwrap();
    assert!(q.log_evidence().is_finite());
}

#[test]
fn categorical_probabilities_within_tolerance_are_renormalised() {
    // Before: 1 + 9e-7 was accepted as is, so the probabilities did not sum to 1.
    let d = Categorical::<usize>::new(&[0.5, 0.5 + 9e-7]).unwrap();
    let sum: f64 = d.probs().iter().sum();
    assert!((sum - 1.0).abs() < 1e-15, "{sum}");
    assert!(Categorical::<usize>::new(&[0.5, 0.5 + 2e-6]).is_err());
}

#[test]
fn a_usize_above_i64_max_keeps_its_value() {
    // Before: usize values ≥ 2^63 wrapped to negative integers.
    let v = usize::MAX.to_value();
    assert_eq!(usize::from_value(&v), Some(usize::MAX));
    assert_eq!(i64::from_value(&v), None);
    assert_eq!(v, Value::Int(i128::from(u64::MAX)));
    assert_ne!(v, (-1i64).to_value());
}

// ---------------------------------------------------------------------------------------------
// Runaway models and the memory a query takes

/// Flips coins until one comes up tails: fine with a fair coin, endless with `p = 1`.
#[model]
fn until_tails(p: f64) -> usize {
    let mut t = 0;
    loop {
        let heads = sample!("flip"[t] => Bernoulli::new(p)?);
        if !heads {
            return t;
        }
        t += 1;
    }
}

#[test]
fn an_endless_loop_of_sites_stops_with_an_error() {
    // Before: every query of such a model hung.
    let e = until_tails(1.0).importance(3, 1).unwrap_err();
    assert!(
        matches!(
            e,
            Error::TooManySites {
                limit: cardespot::effects::DEFAULT_MAX_SITES
            }
        ),
        "{e:?}"
    );
    let opts = ImportanceOptions::default().particles(3).max_sites(50);
    let e = importance_with(&until_tails(1.0), opts).unwrap_err();
    assert!(matches!(e, Error::TooManySites { limit: 50 }), "{e:?}");
    // A fair coin ends: P(t = 0) = 1/2, within 4 standard errors of 2,000 particles.
    let q = importance_with(
        &until_tails(0.5),
        ImportanceOptions::default().particles(2000).seed(3),
    )
    .unwrap();
    let p0 = q.probability(|t| *t == 0).mean;
    assert!((p0 - 0.5).abs() < 4.0 * (0.25f64 / 2000.0).sqrt(), "{p0}");
}

/// Three sites, no loop.
#[model]
fn three_flips() -> usize {
    let a = sample!(Bernoulli::new(0.5)?);
    let b = sample!(Bernoulli::new(0.5)?);
    let c = sample!(Bernoulli::new(0.5)?);
    usize::from(a) + usize::from(b) + usize::from(c)
}

/// Two draws, then evidence of probability zero: every run is pruned at its third site.
#[model]
fn two_flips_then_impossible() -> usize {
    let a = sample!(Bernoulli::new(0.5)?);
    let b = sample!(Bernoulli::new(0.5)?);
    observe!("never" => Bernoulli::new(0.0)?, true);
    usize::from(a) + usize::from(b)
}

#[test]
fn the_site_limit_holds_for_models_without_loops_too() {
    // Pruned runs count too: past the limit it is TooManySites, not the ZeroEvidence of a
    // query whose every run was pruned.
    let limited = |max_sites| {
        ImportanceOptions::default()
            .particles(5)
            .max_sites(max_sites)
    };
    let e = importance_with(&two_flips_then_impossible(), limited(2)).unwrap_err();
    assert!(matches!(e, Error::TooManySites { limit: 2 }), "{e:?}");
    let e = importance_with(&two_flips_then_impossible(), limited(3)).unwrap_err();
    assert!(matches!(e, Error::ZeroEvidence { .. }), "{e:?}");
    // Sites outside loops are counted during the run and checked once it ends (only indexed
    // sites, those of loops, are checked as they are visited): the same error either way.
    let too_many = |e: &Error| matches!(e, Error::TooManySites { limit: 2 });
    let opts = ImportanceOptions::default().particles(5).max_sites(2);
    let e = importance_with(&three_flips(), opts.clone()).unwrap_err();
    assert!(too_many(&e), "{e:?}");
    let e = enumerate_with(&three_flips(), EnumerateOptions::default().max_sites(2)).unwrap_err();
    assert!(too_many(&e), "{e:?}");
    // At the limit it runs: E[heads] = 3/2 exactly.
    let q = enumerate_with(&three_flips(), EnumerateOptions::default().max_sites(3)).unwrap();
    assert!((q.expectation(|h| *h as f64) - 1.5).abs() < 1e-12);
    let q = importance_with(&three_flips(), opts.max_sites(3)).unwrap();
    assert_eq!(q.len(), 5);
}

#[model]
fn coins(n: usize) -> usize {
    let mut heads = 0;
    for i in 0..n {
        let c = sample!([i] => Bernoulli::new(0.5)?);
        heads += usize::from(c);
    }
    heads
}

#[test]
fn an_enumeration_that_outgrows_memory_stops_with_the_figure() {
    // Before: 24 coin flips, recorded, aborted on memory before the execution limit.
    let opts = EnumerateOptions::default().memory_limit(1 << 20);
    let e = enumerate_with(&coins(24), opts).unwrap_err();
    assert!(
        matches!(e, Error::MemoryLimit { what: "exact enumeration", limit, .. } if limit == 1 << 20),
        "{e:?}"
    );
    // Not recording, 2^16 executions fit in 4 MiB (and the answer is exact: E[heads] = 8).
    let q = enumerate_with(
        &coins(16),
        EnumerateOptions::default()
            .record(Record::Nothing)
            .memory_limit(4 << 20),
    )
    .unwrap();
    let mean: f64 = q.iter().map(|(p, h)| p * *h as f64).sum();
    assert!((mean - 8.0).abs() < 1e-9, "{mean}");
}

#[test]
fn too_many_particles_are_refused_before_allocating() {
    // Before: particles = usize::MAX overflowed a capacity and panicked.
    let opts = ImportanceOptions::default().particles(usize::MAX);
    let e = importance_with(&coins(3), opts).unwrap_err();
    assert!(
        matches!(
            e,
            Error::MemoryLimit {
                what: "importance sampling",
                ..
            }
        ),
        "{e:?}"
    );
}

#[test]
fn long_runs_still_catch_a_repeated_address() {
    // The repeat check switches from a scan to a hash set on long runs: 100,000 distinct
    // indexed sites are fine, and a repeat after many sites is still caught.
    let opts = ImportanceOptions::default().particles(1).seed(5);
    let q = importance_with(&coins(100_000), opts).unwrap();
    assert_eq!(q.len(), 1);
    let e = repeated_late().enumerate().unwrap_err();
    assert!(
        matches!(e, Error::DuplicateAddress { ref site } if site == "x[3]"),
        "{e:?}"
    );
}

/// Forty indexed sites, then index 3 again.
#[model]
fn repeated_late() -> usize {
    let mut n = 0;
    for i in (0..40).chain([3]) {
        let x = sample!([i] => Bernoulli::new(0.5)?);
        n += usize::from(x);
    }
    n
}

// ---------------------------------------------------------------------------------------------
// Planner settings

fn despot_error(cfg: DespotConfig) -> Error {
    Despot::<Tiger, _, _>::new(cfg, TrivialLowerBound, TrivialUpperBound)
        .unwrap_err()
        .into()
}

#[test]
fn a_time_budget_that_would_overflow_the_clock_is_refused() {
    // Before: Budget::Time(Duration::MAX) passed validation and the search panicked.
    let e = despot_error(DespotConfig::default().budget(Budget::Time(Duration::MAX)));
    assert!(
        matches!(
            e,
            Error::InvalidConfig {
                param: "budget",
                ..
            }
        ),
        "{e:?}"
    );
    let e = Pomcp::<Tiger>::new(PomcpConfig::default().budget(Budget::Time(Duration::MAX)))
        .unwrap_err();
    assert_eq!(e.param, "budget", "{e:?}");
    // The longest accepted budget still searches (and stops when the tree is solved).
    assert!(
        DespotConfig::default()
            .budget(Budget::Time(Budget::MAX_TIME))
            .validate()
            .is_ok()
    );
}

#[test]
fn depths_and_scenario_counts_that_cannot_fit_are_refused_with_the_figure() {
    // Before: depth usize::MAX overflowed a capacity, 2^31 aborted allocating 17 GB, and
    // K = 10^6 took 2.8 GB whatever the trial count (a K × D table of streams).
    let e = despot_error(DespotConfig::default().depth(usize::MAX));
    assert!(
        matches!(e, Error::InvalidConfig { param: "depth", .. }),
        "{e:?}"
    );
    // Now a search sets aside a few bytes per scenario and a stream table of at most 16 MiB:
    // K = 10^6 passes, K = 10^8 (1.2 GB before the first trial) is refused with the figure.
    assert!(
        DespotConfig::default()
            .scenarios(1_000_000)
            .validate()
            .is_ok()
    );
    let e = despot_error(DespotConfig::default().scenarios(100_000_000));
    assert!(
        matches!(
            e,
            Error::InvalidConfig {
                param: "memory_limit",
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("bytes"), "{e}");
    // Raising the limit is the way out.
    assert!(
        DespotConfig::default()
            .scenarios(100_000_000)
            .memory_limit(4 << 30)
            .validate()
            .is_ok()
    );
    // A deep search no longer costs K × D up front: D = 10^6 (16 GB of streams before) runs.
    use cardespot::pomdp::{ParticleBelief, Pomdp};
    let tiger = Tiger::default();
    let belief = ParticleBelief::from_weighted(tiger.initial_belief()).unwrap();
    let deep = DespotConfig::default()
        .depth(1_000_000)
        .budget(Budget::Trials(5));
    let mut p = Despot::new(deep, TrivialLowerBound, TrivialUpperBound).unwrap();
    assert!(deep.up_front_bytes(1) < 30e6, "{}", deep.up_front_bytes(1));
    assert_eq!(p.search(&tiger, &belief, 3).unwrap().trials, 5);
    let e = Pomcp::<Tiger>::new(PomcpConfig::default().depth(MAX_DEPTH + 1)).unwrap_err();
    assert_eq!(e.param, "depth", "{e:?}");
}

// ---------------------------------------------------------------------------------------------
// Learner settings

#[model]
fn biased_coin<R: Real>() -> bool {
    let p = param!(prior = Beta::with_params(R::from_f64(2.0), R::from_f64(2.0))?);
    let x = sample!(Bernoulli::with_prob(p)?);
    x
}

fn coin_data() -> Grouped {
    let mut d = Dataset::new(&["x"]).unwrap();
    for i in 0..10 {
        d.push_values([i % 3 == 0]).unwrap();
    }
    d.group()
}

fn fit_error(cfg: MapConfig) -> Error {
    fit_map(&biased_coin(), &coin_data(), &cfg).unwrap_err()
}

#[test]
fn adam_settings_are_validated() {
    // Before: β₁ = 2 or ε = −1 returned Ok with a wrong fit.
    for (adam, param) in [
        (AdamConfig::default().beta1(2.0), "adam.beta1"),
        (AdamConfig::default().beta2(1.0), "adam.beta2"),
        (AdamConfig::default().eps(-1.0), "adam.eps"),
        (AdamConfig::default().lr(f64::INFINITY), "adam.lr"),
    ] {
        let e = fit_error(MapConfig::default().adam(adam).steps(10));
        assert!(
            matches!(e, Error::InvalidConfig { param: p, .. } if p == param),
            "{param}: {e:?}"
        );
    }
}

#[test]
fn learner_sizes_that_would_abort_or_hang_are_refused() {
    // Before: steps = usize::MAX panicked, 2^34 aborted allocating 137 GB, and a mini-batch
    // of 2^40 records hung.
    let e = fit_error(MapConfig::default().steps(usize::MAX));
    assert!(
        matches!(e, Error::InvalidConfig { param: "steps", .. }),
        "{e:?}"
    );
    let e = fit_error(MapConfig::default().steps(10).batch(Some(1 << 40)));
    assert!(
        matches!(e, Error::InvalidConfig { param: "batch", .. }),
        "{e:?}"
    );
    let e = fit_error(MapConfig::default().steps(10).rel_tol(Some(f64::NAN)));
    assert!(
        matches!(
            e,
            Error::InvalidConfig {
                param: "rel_tol",
                ..
            }
        ),
        "{e:?}"
    );
}

#[test]
fn record_counts_that_overflow_and_column_free_data_are_refused() {
    // Before: Grouped::total() wrapped, and a data set with no columns dropped its records.
    let e = Grouped::from_counts(vec![(Assignment::new(), u64::MAX), (Assignment::new(), 2)])
        .unwrap_err();
    assert!(e.to_string().contains("2^64"), "{e}");
    let e = Dataset::new(&[]).unwrap_err();
    assert!(e.to_string().contains("at least one column"), "{e}");
}

// ---------------------------------------------------------------------------------------------
// Parameter files

fn coin_params(value: f64) -> Params {
    Params {
        model: "biased_coin".into(),
        params: vec![FittedParam {
            site: "p".into(),
            support: SupportKind::Interval {
                low: 0.0,
                high: 1.0,
            },
            value: vec![value],
        }],
    }
}

#[test]
fn a_parameter_file_with_unknown_keys_or_non_finite_values_is_refused() {
    // Before: unknown keys were ignored, and NaN was written as `null`.
    let mut json = coin_params(0.3).to_json().unwrap();
    json = json.replacen("\"model\"", "\"modle\": 1, \"model\"", 1);
    let e = Params::from_json(&json).unwrap_err();
    assert!(e.to_string().contains("modle"), "{e}");
    let e = coin_params(f64::NAN).to_json().unwrap_err();
    assert!(e.to_string().contains("`p`"), "{e}");
}

#[test]
fn parameters_must_match_the_model_they_are_plugged_into() {
    // Before: the model name and support kind were ignored, a repeated site kept the first
    // value, and a site missing from the set was silently drawn from its prior.
    let good = WithParams::new(biased_coin::<f64>(), &coin_params(0.3)).unwrap();
    let q = good.enumerate().unwrap();
    assert!((q.probability(|x| *x) - 0.3).abs() < 1e-12);

    let other = Params {
        model: "another_model".into(),
        ..coin_params(0.3)
    };
    let e = WithParams::new(biased_coin::<f64>(), &other).unwrap_err();
    assert!(e.to_string().contains("another_model"), "{e}");

    let mut twice = coin_params(0.3);
    twice.params.push(twice.params[0].clone());
    let e = WithParams::new(biased_coin::<f64>(), &twice).unwrap_err();
    assert!(e.to_string().contains("twice"), "{e}");

    let mut wrong_support = coin_params(0.3);
    wrong_support.params[0].support = SupportKind::Positive;
    let e = WithParams::new(biased_coin::<f64>(), &wrong_support)
        .unwrap()
        .enumerate()
        .unwrap_err();
    assert!(e.to_string().contains("support"), "{e}");

    let none = Params {
        model: "biased_coin".into(),
        params: vec![],
    };
    let e = WithParams::new(biased_coin::<f64>(), &none)
        .unwrap()
        .importance(100, 1)
        .unwrap_err();
    assert!(
        matches!(e, Error::MissingParameter { ref site } if site == "p"),
        "{e:?}"
    );
    // Fixing the site some other way is fine: P(x | do(p = 0.8)) = 0.8.
    let q = WithParams::new(biased_coin::<f64>(), &none)
        .unwrap()
        .intervene(values! { "p" => 0.8 })
        .enumerate()
        .unwrap();
    assert!((q.probability(|x| *x) - 0.8).abs() < 1e-12);
}

#[test]
fn indexed_parameters_need_their_index() {
    // Before: an unindexed name for an indexed site was accepted and matched nothing.
    let mut truth = cardespot::models::gridworld::learning::true_params(
        &cardespot::models::gridworld::Grid::paper(),
    )
    .unwrap();
    let i = truth
        .params
        .iter()
        .position(|p| p.site == "p_uc[0,0]")
        .unwrap();
    truth.params[i].site = "p_uc".into();
    let world = cardespot::models::gridworld::Grid::paper();
    let learner = cardespot::models::gridworld::learning::grid_learner::<f64>(&world, 0.5);
    let e = WithParams::new(learner, &truth).unwrap_err();
    assert!(e.to_string().contains("p_uc[0,0]"), "{e}");
    // An index past the model's loops names nothing a query visits: an error, not ignored.
    truth.params[i].site = "p_uc[0,0]".into();
    let mut extra = truth.params[i].clone();
    extra.site = "p_uc[9,9]".into();
    truth.params.push(extra);
    let e = WithParams::new(learner, &truth)
        .unwrap()
        .enumerate()
        .unwrap_err();
    assert!(
        matches!(e, Error::SiteNotVisited { ref site, .. } if site == "p_uc[9,9]"),
        "{e:?}"
    );
}

#[test]
fn learned_dynamics_refuse_vectors_off_the_simplex() {
    // Before: a vector summing to 2 was silently renormalised.
    let mut truth = cardespot::models::gridworld::learning::true_params(
        &cardespot::models::gridworld::Grid::paper(),
    )
    .unwrap();
    let p = truth.params.iter_mut().find(|p| p.site == "p_u").unwrap();
    p.value.iter_mut().for_each(|x| *x *= 2.0);
    let e = LearnedDynamics::from_params(&truth).unwrap_err();
    assert!(e.to_string().contains("p_u"), "{e}");
}

#[test]
fn a_learning_rate_that_drives_a_parameter_to_its_edge_is_divergence() {
    // Before: the fit reported zero evidence in the data, which is possible at the start.
    let e = fit_error(
        MapConfig::default()
            .adam(AdamConfig::default().lr(1e6))
            .steps(50),
    );
    assert!(matches!(e, Error::Diverged { .. }), "{e:?}");
    assert!(e.to_string().contains("learning rate"), "{e}");
}

/// A coin per step, with probabilities from the caller.
#[model]
fn coins_with(probs: &'static [f64]) -> usize {
    let mut heads = 0;
    for (t, &p) in probs.iter().enumerate() {
        let c = sample!("flip"[t] => Bernoulli::new(p)?);
        heads += usize::from(c);
    }
    heads
}

#[test]
fn a_constructor_error_inside_a_model_names_its_site() {
    // Before: the error named the parameter and distribution, not the site in the model.
    let e = coins_with(&[0.5, 0.5, 1.5]).enumerate().unwrap_err();
    assert!(
        matches!(
            e,
            Error::InvalidParameter {
                dist: "Bernoulli",
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("at site `flip[2]`"), "{e}");
}

#[test]
fn shapes_too_large_to_score_in_f64_are_refused() {
    use cardespot::dist::{Beta, Gamma, MAX_SHAPE};
    // Before: Beta(1e300, 1e300) had a log-density of 2.4e296 at 0.5 (the truth is about 346).
    let e = Beta::new(1e300, 1e300).unwrap_err();
    assert_eq!(e.dist, "Beta", "{e:?}");
    assert!(Gamma::new(1e11, 1.0).is_err());
    assert!(Dirichlet::new(&[1.0, 1e12]).is_err());
    // At the largest accepted shape the log-density is still accurate: 60-digit values.
    let b = Beta::new(MAX_SHAPE, MAX_SHAPE).unwrap();
    assert!((b.log_prob(&0.5) - 11.633707702592974).abs() < 1e-4);
    let g = Gamma::new(MAX_SHAPE, 1.0).unwrap();
    assert!((g.log_prob(&MAX_SHAPE) - (-12.431863998183234)).abs() < 1e-4);
}

/// An "upper bound" far below every value of Tiger: a user's mistake.
struct TooLow;

impl cardespot::planner::UpperBound<Tiger> for TooLow {
    fn value(
        &mut self,
        _model: &Tiger,
        states: &[cardespot::models::tiger::TigerState],
        _ids: &[u32],
        ctx: &cardespot::planner::BoundCtx<'_>,
    ) -> Result<f64> {
        Ok(-1000.0 * ctx.weight * states.len() as f64)
    }
}

#[test]
fn an_upper_bound_below_the_lower_bound_is_reported() {
    use cardespot::planner::{DefaultPolicyLowerBound, RandomPolicy, TrivialUpperBound};
    use cardespot::pomdp::{ParticleBelief, Pomdp};
    // Before: the bound was silently raised to the lower bound and the search ran 0 trials.
    let tiger = Tiger::default();
    let belief = ParticleBelief::from_weighted(tiger.initial_belief()).unwrap();
    let cfg = DespotConfig::default().budget(Budget::Trials(50));
    let mut bad = Despot::new(cfg, DefaultPolicyLowerBound::new(RandomPolicy), TooLow).unwrap();
    let stats = bad.search(&tiger, &belief, 1).unwrap();
    assert!(stats.bounds_crossed >= 1, "{stats:?}");
    assert_eq!(stats.trials, 0);
    // A valid upper bound never crosses here.
    let mut good = Despot::new(
        cfg,
        DefaultPolicyLowerBound::new(RandomPolicy),
        TrivialUpperBound,
    )
    .unwrap();
    let stats = good.search(&tiger, &belief, 1).unwrap();
    assert_eq!(stats.bounds_crossed, 0, "{stats:?}");
    assert!(stats.trials > 0);
    // Asked to refuse crossed bounds, the search names the node's depth and both values.
    let strict = cfg.crossed_bounds(cardespot::planner::CrossedBounds::Refuse);
    let mut bad = Despot::new(strict, DefaultPolicyLowerBound::new(RandomPolicy), TooLow).unwrap();
    let e = bad.search(&tiger, &belief, 1).unwrap_err();
    assert!(
        matches!(e, Error::CrossedBounds { depth: 0, upper, lower } if upper == -1000.0 && lower > upper),
        "{e:?}"
    );
    assert!(e.to_string().contains("CrossedBounds::Raise"), "{e}");
    let mut good = Despot::new(
        strict,
        DefaultPolicyLowerBound::new(RandomPolicy),
        TrivialUpperBound,
    )
    .unwrap();
    assert!(good.search(&tiger, &belief, 1).unwrap().trials > 0);
}

#[test]
fn a_last_step_that_makes_the_data_impossible_is_divergence() {
    // Found by tests/adversarial_props.rs: with one huge step the fit returned p = 0 exactly,
    // under which the data's heads are impossible, as an Ok result.
    let e = fit_error(
        MapConfig::default()
            .adam(
                AdamConfig::default()
                    .lr(1e6)
                    .beta1(0.001)
                    .beta2(0.001)
                    .eps(0.001),
            )
            .steps(1),
    );
    assert!(matches!(e, Error::Diverged { .. }), "{e:?}");
}

// ---------------------------------------------------------------------------------------------
// Beliefs, evaluations and models the planners cannot use

#[test]
fn weights_whose_sum_overflows_still_normalise() {
    // Before: [f64::MAX, f64::MAX] summed to +∞ and normalised to [0, 0].
    use cardespot::models::tiger::TigerState;
    use cardespot::pomdp::ParticleBelief;
    let b = ParticleBelief::from_weighted(vec![
        (TigerState::Left, f64::MAX),
        (TigerState::Right, f64::MAX),
    ])
    .unwrap();
    assert_eq!(b.weights(), &[0.5, 0.5]);
}

#[test]
fn evaluations_of_zero_or_one_episode_say_what_they_cannot_tell() {
    use cardespot::pomdp::{EpisodeResult, Evaluation};
    // Before: zero episodes gave a mean of −0.0, and one episode a standard error of 0.
    let e = Evaluation::<u8>::from_episodes(vec![], 10).unwrap_err();
    assert!(
        matches!(
            e,
            Error::InvalidConfig {
                param: "episodes",
                ..
            }
        ),
        "{e:?}"
    );
    // Before: one episode reported SE ∞ and CI (−∞, ∞); now it is refused, saying why.
    let tiger = Tiger::default();
    let cfg = |n| {
        cardespot::pomdp::EvalConfig::default()
            .episodes(n)
            .sim(cardespot::pomdp::SimConfig::default().max_steps(4))
    };
    let planner = || {
        cardespot::planner::Pomcp::new(
            cardespot::planner::PomcpConfig::default()
                .budget(cardespot::planner::Budget::Trials(50)),
        )
        .unwrap()
    };
    let said_why = |e: &Error| {
        matches!(e, Error::InvalidConfig { param: "episodes", reason }
            if reason.contains("at least 2 episodes") && reason.contains("run_episode"))
    };
    let e = cardespot::pomdp::evaluate(
        &tiger,
        planner,
        cardespot::pomdp::ExactUpdater::new,
        &cfg(1),
    )
    .unwrap_err();
    assert!(said_why(&e), "{e:?}");
    let eval = cardespot::pomdp::evaluate(
        &tiger,
        planner,
        cardespot::pomdp::ExactUpdater::new,
        &cfg(2),
    )
    .unwrap();
    let one: Vec<EpisodeResult<_>> = eval.episodes[..1].to_vec();
    let e = Evaluation::from_episodes(one, 10).unwrap_err();
    assert!(said_why(&e), "{e:?}");
    // Two returns: mean (r₁ + r₂) / 2, sample std |r₁ − r₂| / √2, SE |r₁ − r₂| / 2.
    let (r1, r2) = (
        eval.episodes[0].discounted_return,
        eval.episodes[1].discounted_return,
    );
    assert!((eval.mean - (r1 + r2) / 2.0).abs() < 1e-12);
    assert!(
        (eval.std_error - (r1 - r2).abs() / 2.0).abs() < 1e-12,
        "{}",
        eval.std_error
    );
}

#[test]
fn a_particle_filter_without_particles_is_an_error() {
    use cardespot::pomdp::{BeliefUpdater, ParticleBelief, ParticleFilter, Pomdp};
    // Before: `ParticleFilter::new(0)` emptied the belief.
    let tiger = Tiger::default();
    let mut belief = ParticleBelief::from_weighted(tiger.initial_belief()).unwrap();
    let e = ParticleFilter::new(0)
        .update(
            &tiger,
            &mut belief,
            Tiger::LISTEN,
            true,
            0,
            &mut cardespot::rng::stream(0, 0, 0),
        )
        .unwrap_err();
    assert!(
        matches!(
            e,
            Error::InvalidConfig {
                param: "ParticleFilter::n",
                ..
            }
        ),
        "{e:?}"
    );
    assert_eq!(belief.len(), 2);
}

/// Tiger with no actions at all, and a step that never reads its random stream.
struct NoActions;

impl cardespot::pomdp::Pomdp for NoActions {
    type State = cardespot::models::tiger::TigerState;
    type Obs = bool;
    fn num_actions(&self) -> usize {
        0
    }
    fn discount(&self) -> f64 {
        0.95
    }
    fn step(
        &self,
        s: &Self::State,
        _a: usize,
        _rng: &mut cardespot::rng::Stream,
    ) -> Result<cardespot::pomdp::Step<Self::State, bool>> {
        Ok(cardespot::pomdp::Step {
            next: *s,
            obs: true,
            reward: 0.0,
            terminal: false,
        })
    }
    fn initial_belief(&self) -> Vec<(Self::State, f64)> {
        Tiger::default().initial_belief()
    }
    fn max_reward(&self) -> f64 {
        0.0
    }
    fn best_worst_action(&self) -> cardespot::pomdp::ValuedAction {
        cardespot::pomdp::ValuedAction {
            action: 0,
            value: 0.0,
        }
    }
}

#[test]
fn a_model_without_actions_is_refused_by_both_planners() {
    use cardespot::pomdp::{ParticleBelief, Planner, Pomdp};
    // Before: DESPOT and its bounds indexed action 0 of an empty action set and panicked.
    let belief = ParticleBelief::from_weighted(NoActions.initial_belief()).unwrap();
    let cfg = DespotConfig::default().budget(Budget::Trials(10));
    let mut despot = Despot::new(cfg, TrivialLowerBound, TrivialUpperBound).unwrap();
    let e = despot.plan(&NoActions, &belief, 1).unwrap_err();
    assert!(
        matches!(
            e,
            Error::InvalidConfig {
                param: "num_actions",
                ..
            }
        ),
        "{e:?}"
    );
    // `Pomcp::for_model` checks the model as `Despot::for_model` does; a planner built
    // without it refuses at its first plan.
    let cfg = PomcpConfig::default().budget(Budget::Trials(10));
    let e = Pomcp::for_model(&NoActions, cfg).err().unwrap();
    assert!(
        matches!(
            e,
            Error::InvalidConfig {
                param: "num_actions",
                ..
            }
        ),
        "{e:?}"
    );
    let mut pomcp = Pomcp::<NoActions>::new(cfg).unwrap();
    let e = pomcp.plan(&NoActions, &belief, 1).unwrap_err();
    assert!(
        matches!(
            e,
            Error::InvalidConfig {
                param: "num_actions",
                ..
            }
        ),
        "{e:?}"
    );
}

#[test]
fn a_parameter_file_that_cannot_be_read_is_an_io_error_naming_it() {
    // Before: I/O failures came back as `InvalidQuery` strings.
    let e = Params::load("/nonexistent/cardespot/params.json").unwrap_err();
    assert!(
        matches!(
            e,
            Error::Io {
                action: "read",
                kind: std::io::ErrorKind::NotFound,
                ref path,
                ..
            } if path.ends_with("params.json")
        ),
        "{e:?}"
    );
    assert!(
        e.to_string().contains("/nonexistent/cardespot/params.json"),
        "{e}"
    );
}

/// Rain with probability 0.3; a rain gauge reads N(rain ? 1 : 0, σ).
#[model]
fn rain_gauge(reading: f64, sigma: f64) -> bool {
    let rain = sample!(Bernoulli::new(0.3)?);
    let level = if rain { 1.0 } else { 0.0 };
    observe!("r" => Normal::new(level, sigma)?, reading);
    rain
}

#[test]
fn an_estimated_probability_never_leaves_the_unit_interval() {
    // Found by tests/adversarial_props.rs: the normalised weights of the matching particles
    // summed to 1.0000000000000002.
    let opts = ImportanceOptions::default()
        .particles(31)
        .seed(1_842_789_035_552_494_144)
        .max_sites(2);
    let q = importance_with(&rain_gauge(3.0335494813528916, 0.11265800378393918), opts).unwrap();
    let p = q.probability(|r| *r);
    assert!((0.0..=1.0).contains(&p.mean), "{p:?}");
    assert!(p.mean > 1.0 - 1e-12, "{p:?}");
}

/// A fitted parameter and an ordinary per-record continuous site.
#[model]
fn noisy_reading() -> f64 {
    let p = param!(prior = Beta::new(2.0, 2.0)?);
    let x = sample!(Normal::new(p, 1.0)?);
    x
}

#[test]
fn fitted_parameters_leave_ordinary_continuous_sites_to_run() {
    // Only declared parameters must be in the file: `x` is drawn as usual, E[x] = p = 0.3
    // (1,000 particles: standard error 1/√1000 ≈ 0.032).
    let params = Params {
        model: "noisy_reading".into(),
        params: vec![FittedParam {
            site: "p".into(),
            support: SupportKind::Interval {
                low: 0.0,
                high: 1.0,
            },
            value: vec![0.3],
        }],
    };
    let q = WithParams::new(noisy_reading(), &params)
        .unwrap()
        .importance(1000, 5)
        .unwrap();
    let m = q.expectation(|x| *x);
    assert!((m.mean - 0.3).abs() < 4.0 / 1000f64.sqrt(), "{m:?}");
    // Without the parameter, the declared site is the one refused.
    let none = Params {
        model: "noisy_reading".into(),
        params: vec![],
    };
    let e = WithParams::new(noisy_reading(), &none)
        .unwrap()
        .importance(10, 5)
        .unwrap_err();
    assert!(
        matches!(e, Error::MissingParameter { ref site } if site == "p"),
        "{e:?}"
    );
}
