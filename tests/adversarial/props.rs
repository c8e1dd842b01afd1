//! Property tests over random and extreme inputs. Distribution constructors: an
//! `InvalidParameter` error naming the distribution, or draws and log-densities that are never
//! NaN and never +∞. Planner, learner and query settings, stacks of handler combinators and
//! parameter files: a typed error, or an answer equal to an exact oracle.

use cardespot::dist::{
    Bernoulli, Beta, Categorical, Dirichlet, Distribution, Gamma, MultivariateNormal, Normal,
    ParamError, Uniform, UniformInt,
};
use cardespot::nalgebra::{Matrix2, Vector2};
use cardespot::rng::stream;
use cardespot::{Error, Result};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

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
    made: Result<D, ParamError>,
    dist: &str,
    probe: &[D::Value],
) -> std::result::Result<(), TestCaseError> {
    match made {
        Err(e) => {
            prop_assert_eq!(e.dist, dist);
            // It converts into the crate's error, naming the same distribution.
            let general = Error::from(e);
            prop_assert!(
                matches!(general, Error::InvalidParameter { dist: d, .. } if d == dist),
                "{general:?}"
            );
        }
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
    #![proptest_config(ProptestConfig { cases: 400, rng_seed: RngSeed::Fixed(0xCA5E), ..ProptestConfig::default() })]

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

    use cardespot::ConfigError;
    use cardespot::models::tiger::Tiger;
    use cardespot::planner::{
        Budget, DefaultPolicyLowerBound, Despot, DespotConfig, Exploration, MAX_DEPTH, Pomcp,
        PomcpConfig, RandomPolicy, RootBelief, TrivialUpperBound,
    };
    use cardespot::pomdp::{ParticleBelief, Planner, Pomdp};
    use proptest::prelude::*;
    use proptest::test_runner::RngSeed;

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

    fn outcome(
        made: Result<impl Planner<Tiger>, ConfigError>,
    ) -> std::result::Result<(), TestCaseError> {
        match made {
            // A refused setting names itself.
            Err(e) => {
                prop_assert!(!e.param.is_empty() && !e.reason.is_empty(), "{e:?}");
                Ok(())
            }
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
        #![proptest_config(ProptestConfig { cases: 200, rng_seed: RngSeed::Fixed(0xCA5E), ..ProptestConfig::default() })]

        #[test]
        fn despot_settings(k in size(), d in size(), lambda in real(), xi in real(),
                           eps in real(), b in budget(), cap in prop::option::of(0u64..5)) {
            let cfg = DespotConfig::default().scenarios(k).depth(d).lambda(lambda).xi(xi).epsilon0(eps).budget(b).max_trials(cap);
            let made = cfg.validate().and_then(|()| {
                Despot::new(
                    cfg.budget(runnable(b)),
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
            let cfg = PomcpConfig::default().budget(b).max_simulations(cap).depth(d).exploration(if c.is_nan() { Exploration::FromRewardRange } else { Exploration::Fixed(c) }).reuse_tree(reuse).belief(if own {
                    RootBelief::Own { particles: n, tries_per_particle: tries }
                } else {
                    RootBelief::Given
                });
            let made = cfg.validate().and_then(|()| {
                Pomcp::<Tiger>::new(cfg.budget(runnable(b)))
            });
            outcome(made)?;
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Learner settings: refused, or a fit whose parameters are finite and in their support.

mod learner {
    use cardespot::learn::tape::Var;
    use cardespot::learn::{AdamConfig, Dataset, MapConfig, fit_map};
    use cardespot::prelude::*;
    use proptest::prelude::*;
    use proptest::test_runner::RngSeed;

    #[model]
    fn coin<R: Real>() -> bool {
        let p = param!(prior = Beta::with_params(R::from_f64(2.0), R::from_f64(2.0))?);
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
        #![proptest_config(ProptestConfig { cases: 200, rng_seed: RngSeed::Fixed(0xCA5E), ..ProptestConfig::default() })]

        fn map_settings(steps in size(), batch in prop::option::of(size()), tol in prop::option::of(real()),
                        lr in real(), b1 in real(), b2 in real(), eps in real(), paths in size()) {
            let mut d = Dataset::new(&["x"]).unwrap();
            for i in 0..10 {
                d.push_values([i % 3 == 0]).unwrap();
            }
            // Long fits that pass validation run 20 steps here.
            let cfg = MapConfig::default()
                .adam(AdamConfig::default().lr(lr).beta1(b1).beta2(b2).eps(eps))
                .steps(if steps > 20 && steps <= cardespot::learn::MAX_STEPS { 20 } else { steps })
                .batch(batch)
                .rel_tol(tol)
                .max_paths(paths);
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
    use proptest::test_runner::RngSeed;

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
        #![proptest_config(ProptestConfig { cases: 300, rng_seed: RngSeed::Fixed(0xCA5E), ..ProptestConfig::default() })]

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
            let opts = ImportanceOptions::default().particles(particles).seed(seed).max_sites(max_sites);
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

// ---------------------------------------------------------------------------------------------
// Handler combinators: any stack of `intervene`, `condition`, `scale` and `block` over a small
// chain gives a typed error, or the exact answer of a reference interpreter of the handler
// semantics (messages pass from the innermost handler outward; a blocked site is invisible
// to the handlers outside the block; `do` without evidence neither draws nor weights); a
// replayed trace or a seeded run is one world, with or without evidence on top.

mod combinators {
    use cardespot::effects::Assignment;
    use cardespot::effects::Hide;
    use cardespot::prelude::*;
    use proptest::prelude::*;
    use proptest::test_runner::RngSeed;

    const SITES: [&str; 3] = ["a", "b", "c"];

    /// a → b → c, with a deterministic link (c is certain when b holds).
    #[model]
    fn chain() -> (bool, bool, bool) {
        let a = sample!(Bernoulli::new(0.3)?);
        let b = sample!(Bernoulli::new(if a { 0.8 } else { 0.1 })?);
        let c = sample!(Bernoulli::new(if b { 1.0 } else { 0.25 })?);
        (a, b, c)
    }

    fn p_true(site: usize, received: &[bool]) -> f64 {
        match site {
            0 => 0.3,
            1 => {
                if received[0] {
                    0.8
                } else {
                    0.1
                }
            }
            _ => {
                if received[1] {
                    1.0
                } else {
                    0.25
                }
            }
        }
    }

    #[derive(Clone, Debug)]
    enum Layer {
        Condition(Vec<(usize, bool)>),
        Intervene(Vec<(usize, bool)>),
        Scale(f64),
        Block(Vec<usize>),
    }

    fn assignment(pairs: &[(usize, bool)]) -> Assignment {
        let mut a = Assignment::new();
        for (s, v) in pairs {
            a = a.with(SITES[*s], *v).unwrap();
        }
        a
    }

    /// What each site receives from the stack (innermost layer first).
    #[derive(Clone, Copy, Default)]
    struct SiteState {
        evidence: Option<bool>,
        intervention: Option<bool>,
        blocked: bool,
        scale: f64,
    }

    enum Oracle {
        Answer {
            dist: Vec<((bool, bool, bool), f64)>,
            evidence: f64,
        },
        NotVisited,
        /// Both: either error is right (the query stops at the first it meets).
        NotVisitedOrZero,
        BadScale,
        ZeroEvidence,
    }

    /// The reference semantics, by brute force over the eight worlds.
    fn oracle(layers: &[Layer]) -> Oracle {
        let mut st = [SiteState {
            scale: 1.0,
            ..SiteState::default()
        }; 3];
        let mut unvisited = false;
        for layer in layers {
            match layer {
                Layer::Scale(f) if !(f.is_finite() && *f > 0.0) => return Oracle::BadScale,
                Layer::Scale(f) => st
                    .iter_mut()
                    .filter(|s| !s.blocked)
                    .for_each(|s| s.scale *= f),
                Layer::Block(sites) => sites.iter().for_each(|s| st[*s].blocked = true),
                Layer::Condition(pairs) => {
                    for (s, v) in pairs {
                        if st[*s].blocked {
                            unvisited = true;
                        } else {
                            st[*s].evidence = Some(*v);
                        }
                    }
                }
                Layer::Intervene(pairs) => {
                    for (s, v) in pairs {
                        if st[*s].blocked {
                            unvisited = true;
                        } else if st[*s].intervention.is_none() {
                            st[*s].intervention = Some(*v);
                        }
                    }
                }
            }
        }
        let mut dist: Vec<((bool, bool, bool), f64)> = Vec::new();
        let mut evidence = 0.0;
        for world in 0..8u32 {
            let drawn = [world & 1 != 0, world & 2 != 0, world & 4 != 0];
            let mut received = [false; 3];
            let mut w = 1.0;
            let mut duplicate = false;
            for i in 0..3 {
                let s = st[i];
                let p = p_true(i, &received);
                let prob = |v: bool| if v { p } else { 1.0 - p };
                let factual = match (s.evidence, s.intervention) {
                    (None, Some(_)) => {
                        // Cut: not drawn; count the world once (drawn[i] = false).
                        duplicate |= drawn[i];
                        None
                    }
                    (Some(v), _) => {
                        duplicate |= drawn[i];
                        Some(v)
                    }
                    (None, None) => Some(drawn[i]),
                };
                if let Some(v) = factual {
                    w *= prob(v).powf(s.scale);
                }
                received[i] = s.intervention.or(factual).unwrap_or(false);
            }
            if duplicate || w == 0.0 {
                continue;
            }
            evidence += w;
            let out = (received[0], received[1], received[2]);
            match dist.iter_mut().find(|(o, _)| *o == out) {
                Some((_, p)) => *p += w,
                None => dist.push((out, w)),
            }
        }
        match (unvisited, evidence == 0.0) {
            (true, true) => return Oracle::NotVisitedOrZero,
            (true, false) => return Oracle::NotVisited,
            (false, true) => return Oracle::ZeroEvidence,
            (false, false) => {}
        }
        dist.iter_mut().for_each(|(_, p)| *p /= evidence);
        Oracle::Answer { dist, evidence }
    }

    fn check(
        got: cardespot::Result<cardespot::infer::Exact<(bool, bool, bool)>>,
        layers: &[Layer],
    ) -> std::result::Result<(), TestCaseError> {
        match (oracle(layers), got) {
            (Oracle::Answer { dist, evidence }, Ok(exact)) => {
                prop_assert!(
                    (exact.evidence() - evidence).abs() <= 1e-12 * evidence.max(1.0),
                    "evidence {} vs {evidence} for {layers:?}",
                    exact.evidence()
                );
                for (out, p) in &dist {
                    let q = exact.probability(|o| o == out);
                    prop_assert!(
                        (p - q).abs() < 1e-12,
                        "P{out:?} = {q} vs {p} for {layers:?}"
                    );
                }
                let total: f64 = dist.iter().map(|(_, p)| p).sum();
                prop_assert!((total - 1.0).abs() < 1e-12);
            }
            (Oracle::NotVisited | Oracle::NotVisitedOrZero, Err(Error::SiteNotVisited { .. }))
            | (Oracle::NotVisitedOrZero, Err(Error::ZeroEvidence { .. }))
            | (Oracle::BadScale, Err(Error::InvalidQuery(_)))
            | (Oracle::ZeroEvidence, Err(Error::ZeroEvidence { .. })) => {}
            (_, got) => prop_assert!(false, "{layers:?} gave {:?}", got.map(|e| e.distribution())),
        }
        Ok(())
    }

    fn pairs() -> impl Strategy<Value = Vec<(usize, bool)>> {
        proptest::collection::vec((0usize..3, any::<bool>()), 0..3).prop_map(|mut v| {
            // One value per site in one assignment.
            v.sort_by_key(|p| p.0);
            v.dedup_by_key(|p| p.0);
            v
        })
    }

    fn factor() -> impl Strategy<Value = f64> {
        prop_oneof![
            4 => Just(1.0),
            2 => 0.1f64..3.0,
            1 => Just(0.0),
            1 => Just(-1.0),
            1 => Just(f64::NAN),
            1 => Just(f64::INFINITY),
        ]
    }

    fn hidden() -> impl Strategy<Value = Vec<usize>> {
        proptest::collection::btree_set(0usize..3, 0..3).prop_map(|s| s.into_iter().collect())
    }

    fn names(sites: &[usize]) -> Vec<&'static str> {
        sites.iter().map(|s| SITES[*s]).collect()
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 400, rng_seed: RngSeed::Fixed(0xCA5E), ..ProptestConfig::default() })]

        #[test]
        fn do_condition_scale_block(i1 in pairs(), c1 in pairs(), f in factor(), hide in hidden(),
                                    c2 in pairs(), i2 in pairs()) {
            let layers = [
                Layer::Intervene(i1.clone()),
                Layer::Condition(c1.clone()),
                Layer::Scale(f),
                Layer::Block(hide.clone()),
                Layer::Condition(c2.clone()),
                Layer::Intervene(i2.clone()),
            ];
            let model = chain()
                .intervene(assignment(&i1))
                .condition(assignment(&c1))
                .scale(f)
                .block(&names(&hide))
                .condition(assignment(&c2))
                .intervene(assignment(&i2));
            check(model.enumerate(), &layers)?;
        }

        #[test]
        fn replay_and_seed_fix_every_latent_site(seed in any::<u64>(), c in pairs()) {
            // A replayed trace is one world, weighted by its probability (replayed values are
            // scored, as in Pyro); conditioning on top replaces some of its values. A seeded
            // run is one world too, a prior draw (unweighted).
            let (out, trace) = chain().trace(seed).unwrap();
            let drawn = [out.0, out.1, out.2];
            let world = |given: &[(usize, bool)]| {
                let mut received = [false; 3];
                let mut w = 1.0;
                for i in 0..3 {
                    let v = given.iter().find(|(s, _)| *s == i).map_or(drawn[i], |p| p.1);
                    let p = p_true(i, &received);
                    w *= if v { p } else { 1.0 - p };
                    received[i] = v;
                }
                ((received[0], received[1], received[2]), w)
            };
            let exact = chain().replay(trace.clone()).enumerate().unwrap();
            let (o, w) = world(&[]);
            prop_assert_eq!(exact.distribution(), vec![(o, 1.0)]);
            prop_assert!((exact.evidence() - w).abs() < 1e-15, "{} vs {w}", exact.evidence());
            let seeded = chain().seed(seed).enumerate().unwrap();
            prop_assert_eq!(seeded.distribution().len(), 1);
            prop_assert!((seeded.evidence() - 1.0).abs() < 1e-15);
            let got = chain().replay(trace).condition(assignment(&c)).enumerate();
            let (o, w) = world(&c);
            if w == 0.0 {
                // The run stops at the first site of probability zero: evidence names it; a
                // replayed (imposed) value there is a zero probability without evidence.
                let mut received = [false; 3];
                let first = (0..3).find(|&i| {
                    let v = c.iter().find(|(s, _)| *s == i).map_or(drawn[i], |p| p.1);
                    let p = p_true(i, &received);
                    received[i] = v;
                    (if v { p } else { 1.0 - p }) == 0.0
                });
                let conditioned = first.is_some_and(|i| c.iter().any(|(s, _)| *s == i));
                if conditioned {
                    prop_assert!(matches!(got, Err(Error::ZeroEvidence { .. })), "{got:?}");
                } else {
                    prop_assert!(matches!(got, Err(Error::ZeroProbability { site: None })), "{got:?}");
                }
            } else {
                let got = got.unwrap();
                prop_assert!((got.evidence() - w).abs() < 1e-12, "{} vs {w}", got.evidence());
                prop_assert_eq!(got.distribution(), vec![(o, 1.0)]);
            }
        }

        #[test]
        fn block_condition_do_scale(hide in hidden(), c in pairs(), i in pairs(), f in factor(),
                                    keep in hidden()) {
            let layers = [
                Layer::Block((0..3).filter(|s| !keep.contains(s)).collect()),
                Layer::Block(hide.clone()),
                Layer::Condition(c.clone()),
                Layer::Intervene(i.clone()),
                Layer::Scale(f),
            ];
            let model = chain()
                .block_with(Hide::AllExcept(names(&keep).iter().map(std::string::ToString::to_string).collect()))
                .block(&names(&hide))
                .condition(assignment(&c))
                .intervene(assignment(&i))
                .scale(f);
            check(model.enumerate(), &layers)?;
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Parameter files: any set of fitted parameters gives a typed error, or a model whose answer
// is the one the file's value implies.

mod parameter_files {
    use cardespot::learn::{FittedParam, Params, SupportKind, WithParams};
    use cardespot::prelude::*;
    use proptest::prelude::*;
    use proptest::test_runner::RngSeed;

    #[model]
    fn weighted_coin() -> bool {
        let p = param!(prior = Beta::new(2.0, 2.0)?);
        let x = sample!(Bernoulli::new(p)?);
        x
    }

    fn site() -> impl Strategy<Value = String> {
        prop_oneof![
            6 => Just("p".to_string()),
            1 => Just("q".to_string()),
            1 => Just("p[0]".to_string()),
            1 => Just("x".to_string()),
            1 => Just("p[".to_string()),
            1 => Just(String::new()),
            // A key with a space no longer matches the site `p`.
            1 => Just("p ".to_string()),
            1 => Just(" p".to_string()),
        ]
    }

    fn support() -> impl Strategy<Value = SupportKind> {
        prop_oneof![
            6 => Just(SupportKind::Interval { low: 0.0, high: 1.0 }),
            1 => Just(SupportKind::Real),
            1 => Just(SupportKind::Positive),
            1 => Just(SupportKind::Simplex),
            1 => Just(SupportKind::Interval { low: 0.0, high: 2.0 }),
        ]
    }

    fn values() -> impl Strategy<Value = Vec<f64>> {
        prop_oneof![
            8 => (0.001f64..0.999).prop_map(|v| vec![v]),
            1 => Just(vec![]),
            1 => Just(vec![0.5, 0.5]),
            1 => Just(vec![0.0]),
            1 => Just(vec![1.0]),
            1 => Just(vec![1.5]),
            1 => Just(vec![-0.5]),
            1 => Just(vec![f64::NAN]),
            1 => Just(vec![f64::INFINITY]),
        ]
    }

    fn entry() -> impl Strategy<Value = FittedParam> {
        (site(), support(), values()).prop_map(|(site, support, value)| FittedParam {
            site,
            support,
            value,
        })
    }

    fn model_name() -> impl Strategy<Value = String> {
        prop_oneof![
            6 => Just("weighted_coin".to_string()),
            1 => Just(String::new()),
            1 => Just("another_model".to_string()),
        ]
    }

    /// The value the file implies for P(x), or `None` when it must be refused.
    fn implied(params: &Params) -> Option<f64> {
        // The model's name must match exactly: an empty name no longer skips the check.
        if params.model != "weighted_coin" {
            return None;
        }
        let [only] = params.params.as_slice() else {
            return None;
        };
        let ok = only.site == "p"
            && only.support
                == (SupportKind::Interval {
                    low: 0.0,
                    high: 1.0,
                })
            && only.value.len() == 1
            && (0.0..=1.0).contains(&only.value[0]);
        ok.then(|| only.value[0])
    }

    fn typed(e: &Error) -> bool {
        matches!(
            e,
            Error::BadAddress { .. }
                | Error::UnknownSite { .. }
                | Error::InvalidQuery(_)
                | Error::SiteNotVisited { .. }
                | Error::WrongType { .. }
                | Error::InvalidParameter { .. }
                | Error::MissingParameter { .. }
        )
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 400, rng_seed: RngSeed::Fixed(0xCA5E), ..ProptestConfig::default() })]

        #[test]
        fn any_parameter_file(model in model_name(), entries in prop_oneof![
            3 => proptest::collection::vec(entry(), 1..2),
            1 => proptest::collection::vec(entry(), 0..4),
        ]) {
            let params = Params { model, params: entries };
            // The file round-trips, or refuses to write a non-finite value.
            match params.to_json() {
                Ok(text) => prop_assert_eq!(&Params::from_json(&text).unwrap(), &params),
                Err(e) => {
                    prop_assert!(params.params.iter().flat_map(|p| &p.value).any(|v| !v.is_finite()));
                    prop_assert!(matches!(e, Error::InvalidQuery(_)), "{e:?}");
                }
            }
            let answer = WithParams::new(weighted_coin(), &params)
                .and_then(|m| m.enumerate())
                .map(|exact| exact.probability(|x| *x));
            match (implied(&params), answer) {
                (Some(p), Ok(q)) => prop_assert!((p - q).abs() < 1e-12, "P(x) = {q}, file says {p}"),
                (None, Err(e)) => prop_assert!(typed(&e), "untyped error {e:?}"),
                (want, got) => prop_assert!(false, "{params:?}: want {want:?}, got {got:?}"),
            }
        }
    }
}
