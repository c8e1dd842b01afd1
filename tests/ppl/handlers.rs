//! Handler semantics on a three-variable confounded model U → A, U → Y, A → Y, against
//! hand-computed values.
//!
//! P(U=1) = 0.3; P(A=1 | U=1) = 0.9, P(A=1 | U=0) = 0.2;
//! P(Y=1 | U, A): (1,1) 0.9, (1,0) 0.6, (0,1) 0.5, (0,0) 0.1.

use cardespot::effects::EntryKind;
use cardespot::prelude::*;
use cardespot::value::Value;

#[model]
fn confounded() -> bool {
    let u = sample!(Bernoulli::new(0.3)?);
    let a = sample!(Bernoulli::new(if u { 0.9 } else { 0.2 })?);
    let p_y = match (u, a) {
        (true, true) => 0.9,
        (true, false) => 0.6,
        (false, true) => 0.5,
        (false, false) => 0.1,
    };
    let y = sample!(Bernoulli::new(p_y)?);
    y
}

/// P(A = a | U = u).
fn p_a(u: bool, a: bool) -> f64 {
    match (u, a) {
        (true, true) => 0.9,
        (true, false) => 0.1,
        (false, true) => 0.2,
        (false, false) => 0.8,
    }
}

/// P(Y = 1 | U = u, A = a).
fn p_y(u: bool, a: bool) -> f64 {
    match (u, a) {
        (true, true) => 0.9,
        (true, false) => 0.6,
        (false, true) => 0.5,
        (false, false) => 0.1,
    }
}

fn close(a: f64, b: f64) {
    assert!((a - b).abs() < 1e-12, "{a} != {b}");
}

#[test]
fn intervene_cuts_the_back_door_and_condition_does_not() {
    // P(Y=1 | do(A=1)) = Σ_u P(u) P(Y=1 | u, 1) = 0.3·0.9 + 0.7·0.5 = 0.62.
    let doing = confounded()
        .intervene(values! { a => true })
        .enumerate()
        .unwrap();
    close(doing.probability(|y| *y), 0.62);
    close(doing.evidence(), 1.0);
    // P(Y=1 | A=1) = (0.27·0.9 + 0.14·0.5) / 0.41 = 0.313 / 0.41.
    let seeing = confounded()
        .condition(values! { a => true })
        .enumerate()
        .unwrap();
    close(seeing.probability(|y| *y), 0.313 / 0.41);
    close(seeing.evidence(), 0.41);
    // Conditioning on A shifts the posterior of U; intervening does not.
    close(seeing.site_probability("u", true).unwrap(), 0.27 / 0.41);
    close(doing.site_probability("u", true).unwrap(), 0.3);
}

#[test]
fn intervened_site_adds_nothing_to_the_weight() {
    let (_, t) = confounded()
        .intervene(values! { a => false })
        .trace(3)
        .unwrap();
    let a = t.get("a").unwrap();
    assert_eq!(a.kind, EntryKind::Intervened);
    assert_eq!(a.log_prob, 0.0);
    assert!(!t.value::<bool>("a").unwrap());
    let u = t.get("u").unwrap();
    assert_eq!(u.kind, EntryKind::Latent);
    close(t.log_joint(), u.log_prob + t.get("y").unwrap().log_prob);
}

#[test]
fn condition_outside_or_inside_intervene_scores_the_factual_value_as_pyro_does() {
    // do(A=1) with the factual A=0 observed: P(Y_{A=1} = 1 | A = 0)
    //   = (0.03·0.9 + 0.56·0.5) / 0.59, evidence P(A=0) = 0.59.
    let expected = (0.03 * 0.9 + 0.56 * 0.5) / 0.59;
    let outside = confounded()
        .intervene(values! { a => true })
        .condition(values! { a => false })
        .enumerate()
        .unwrap();
    let inside = confounded()
        .condition(values! { a => false })
        .intervene(values! { a => true })
        .enumerate()
        .unwrap();
    for q in [&outside, &inside] {
        close(q.probability(|y| *y), expected);
        close(q.evidence(), 0.59);
        // The model received the intervened value.
        close(q.site_probability("a", true).unwrap(), 1.0);
    }
    let (_, t) = confounded()
        .intervene(values! { a => true })
        .condition(values! { a => false })
        .trace(1)
        .unwrap();
    let a = t.get("a").unwrap();
    assert_eq!(a.kind, EntryKind::Intervened);
    assert_eq!(a.factual, Some(Value::Bool(false)));
}

#[test]
fn block_hides_sites_from_an_outer_trace_and_outer_handlers() {
    let (_, t) = confounded().block(&["u"]).trace(5).unwrap();
    assert!(t.get("u").is_none());
    assert!(t.get("a").is_some() && t.get("y").is_some());
    // An outer condition cannot see the blocked site: strictly an error, not silence.
    let err = confounded()
        .block(&["a"])
        .condition(values! { a => true })
        .enumerate()
        .unwrap_err();
    assert!(matches!(err, Error::SiteNotVisited { .. }), "{err}");
    assert!(err.to_string().contains("`a`"), "{err}");
    // The blocked site is still sampled and weighted: marginals are unchanged.
    let q = confounded().block(&["u"]).enumerate().unwrap();
    let p = confounded().enumerate().unwrap();
    close(q.probability(|y| *y), p.probability(|y| *y));
}

#[test]
fn replay_reproduces_a_trace() {
    for seed in 0..20 {
        let (y, t) = confounded().trace(seed).unwrap();
        let (y2, t2) = confounded().replay(t.clone()).trace(seed + 1000).unwrap();
        assert_eq!(y, y2);
        for (e, e2) in t.entries().iter().zip(t2.entries()) {
            assert_eq!(e.value, e2.value);
            close(e.log_prob, e2.log_prob);
        }
    }
}

#[test]
fn scale_multiplies_the_weight() {
    // Pyro's scale multiplies every site's log-prob: the weight of an execution is
    // (p(u) p(a | u) p(y | u, a))^s. Enumeration and likelihood weighting agree on it.
    let exact = confounded()
        .condition(values! { y => true })
        .scale(2.0)
        .enumerate()
        .unwrap();
    let by_hand = |u: bool| {
        let pu: f64 = if u { 0.3 } else { 0.7 };
        let mut total = 0.0;
        for a in [true, false] {
            total += (pu * p_a(u, a) * p_y(u, a)).powi(2);
        }
        total
    };
    let z = by_hand(true) + by_hand(false);
    close(exact.evidence(), z);
    close(
        exact.site_probability("u", true).unwrap(),
        by_hand(true) / z,
    );
    let is = confounded()
        .condition(values! { y => true })
        .scale(2.0)
        .importance(40_000, 9)
        .unwrap();
    let p = is.site_probability("u", true).unwrap();
    assert!(p.agrees_with(by_hand(true) / z, 4.0), "{p:?}");
    let le = is.log_evidence();
    assert!(
        (le - z.ln()).abs() < 4.0 * is.log_evidence_se(),
        "{le} vs {}",
        z.ln()
    );
    // A trace's log joint is scaled too.
    let (_, t) = confounded().trace(4).unwrap();
    let (_, ts) = confounded().scale(0.5).trace(4).unwrap();
    close(0.5 * t.log_joint(), ts.log_joint());
    let bad = confounded().scale(-1.0).enumerate().unwrap_err();
    assert!(bad.to_string().contains("scale factor"), "{bad}");
}

#[test]
fn replay_does_not_turn_evidence_into_latent_values() {
    let (_, t) = confounded()
        .condition(values! { a => true })
        .trace(2)
        .unwrap();
    // `a` was observed in the recorded run: replaying into the plain model leaves it latent,
    // while `u` and `y` are fixed at their recorded values, whose probability is weighted by
    // both runners alike.
    let u = t.value::<bool>("u").unwrap();
    let exact = confounded().replay(t.clone()).enumerate().unwrap();
    let is = confounded().replay(t).importance(20_000, 3).unwrap();
    close(exact.site_probability("u", u).unwrap(), 1.0);
    assert_eq!(exact.len(), 2, "only `a` is enumerated");
    let se = is.log_evidence_se();
    assert!((is.log_evidence() - exact.log_evidence()).abs() < 4.0 * se + 1e-12);
}

#[test]
fn seed_makes_every_run_the_same() {
    let m = confounded().seed(42);
    let (_, t1) = m.trace(1).unwrap();
    let (_, t2) = m.trace(2).unwrap();
    let v1: Vec<_> = t1.entries().iter().map(|e| e.value.clone()).collect();
    let v2: Vec<_> = t2.entries().iter().map(|e| e.value.clone()).collect();
    assert_eq!(v1, v2);
    // Seeded draws are latent values: enumeration then sees a single path.
    let q = m.enumerate().unwrap();
    assert_eq!(q.len(), 1);
}

#[test]
fn seeded_draws_under_scale_weigh_the_same_in_both_runners() {
    // Every site seeded, y observed, all scaled by s = 2: a seeded value is one draw from the
    // prior, so its weight is p^(s−1) in both runners, and the evidence is
    // p(u)·p(a | u)·p(y | u, a)^2 at the seeded u, a.
    let m = confounded()
        .seed(7)
        .condition(values! { y => true })
        .scale(2.0);
    let (_, t) = confounded().seed(7).trace(0).unwrap();
    let (u, a) = (t.value::<bool>("u").unwrap(), t.value::<bool>("a").unwrap());
    let pu: f64 = if u { 0.3 } else { 0.7 };
    let want = pu * p_a(u, a) * p_y(u, a).powi(2);
    let exact = m.enumerate().unwrap();
    assert_eq!(exact.len(), 1);
    close(exact.evidence(), want);
    let is = m.importance(10, 1).unwrap();
    close(is.log_evidence(), want.ln());
}

#[test]
fn a_wrongly_typed_outer_intervention_is_an_error_even_when_an_inner_one_wins() {
    let m = confounded()
        .intervene(values! { a => true })
        .intervene(values! { a => 3.0 });
    let err = m.enumerate().unwrap_err();
    assert!(
        matches!(
            err,
            Error::WrongType {
                handler: "intervene",
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn importance_agrees_with_enumeration_on_the_confounded_model() {
    let q = confounded().condition(values! { a => true });
    let exact = q.enumerate().unwrap();
    let is = q.importance(20_000, 11).unwrap();
    let p = is.probability(|y| *y);
    assert!(p.agrees_with(exact.probability(|y| *y), 4.0), "{p:?}");
    let u = is.site_probability("u", true).unwrap();
    assert!(
        u.agrees_with(exact.site_probability("u", true).unwrap(), 4.0),
        "{u:?}"
    );
    let le = is.log_evidence();
    assert!(
        (le - exact.log_evidence()).abs() < 4.0 * is.log_evidence_se(),
        "{le}"
    );
    // Likelihood weighting on evidence A=1: ESS is n·(E w)² / E w².
    let ess_expected = 20_000.0 * 0.41f64.powi(2) / (0.3 * 0.81 + 0.7 * 0.04);
    assert!(
        (is.ess() - ess_expected).abs() < 0.05 * ess_expected,
        "{}",
        is.ess()
    );
}

/// A user's own effect: the evidence tempered by `beta` (every observed site's log-prob times
/// `beta`), with its own setting check. Written with the public API only.
struct Temper(f64);

struct TemperHandler<H> {
    beta: f64,
    next: H,
}

impl<R: Real, H: cardespot::effects::Handler<R>> cardespot::effects::Handler<R>
    for TemperHandler<H>
{
    fn sample<D: cardespot::dist::Distribution<R>>(
        &mut self,
        msg: &mut cardespot::effects::Msg<'_, D, R>,
    ) -> Result<()> {
        if msg.is_observed() {
            msg.scale *= self.beta;
        }
        self.next.sample(msg)
    }
}

impl cardespot::effects::Effect for Temper {
    type Handler<'a, R: Real, H: cardespot::effects::Handler<R> + 'a> = TemperHandler<H>;
    fn handler<'a, R: Real, H: cardespot::effects::Handler<R> + 'a>(
        &'a self,
        next: H,
        _log: cardespot::effects::VisitLog<'a>,
    ) -> TemperHandler<H> {
        TemperHandler { beta: self.0, next }
    }
    fn check(&self, _graph: &'static cardespot::effects::Graph) -> Result<()> {
        if self.0 > 0.0 && self.0 <= 1.0 {
            Ok(())
        } else {
            Err(Error::InvalidQuery(format!(
                "a tempering exponent is in (0, 1], got {}",
                self.0
            )))
        }
    }
}

#[test]
fn a_user_effect_composes_with_the_built_in_ones() {
    // Conditioning inside, tempering outside: the evidence Y = 1 enters as P(Y=1 | u, a)^β.
    // Z_β = Σ_{u,a} P(u) P(a | u) P(Y=1 | u, a)^β.
    let beta = 0.5;
    let m = confounded()
        .condition(values! { y => true })
        .with(Temper(beta));
    let post = m.enumerate().unwrap();
    let mut z = 0.0;
    let mut z_u = 0.0;
    for u in [true, false] {
        for a in [true, false] {
            let w = (if u { 0.3 } else { 0.7 }) * p_a(u, a) * p_y(u, a).powf(beta);
            z += w;
            if u {
                z_u += w;
            }
        }
    }
    close(post.evidence(), z);
    // Intervening inside the tempered model: the latent A is cut, so only Y's factor is tempered.
    let done = confounded()
        .condition(values! { y => true })
        .intervene(values! { a => true })
        .with(Temper(beta))
        .enumerate()
        .unwrap();
    close(
        done.evidence(),
        0.3 * p_y(true, true).powf(beta) + 0.7 * p_y(false, true).powf(beta),
    );
    // Importance sampling agrees on P(U = 1 | tempered evidence), through a trace of `u`.
    let est = cardespot::infer::importance_with(
        &m,
        cardespot::infer::ImportanceOptions::default()
            .particles(20_000)
            .seed(5),
    )
    .unwrap();
    let p_u = est.marginal("u").unwrap().prob("true");
    let exact_u = z_u / z;
    let se = (exact_u * (1.0 - exact_u) / est.ess()).sqrt();
    assert!(
        (p_u - exact_u).abs() < 4.0 * se,
        "{p_u} vs {exact_u} (se {se})"
    );
    // Its own check runs before the query, like the built-in ones'.
    let err = confounded().with(Temper(0.0)).enumerate().unwrap_err();
    assert!(
        matches!(err, Error::InvalidQuery(ref s) if s.contains("tempering")),
        "{err}"
    );
}

/// A strict user effect: the query must visit site `.0` (unblocked) at least once. Its flag is
/// in the query's log, not in the effect value.
struct MustVisit(&'static str);

struct MustVisitHandler<'a, H> {
    name: &'static str,
    log: cardespot::effects::VisitLog<'a>,
    next: H,
}

impl<R: Real, H: cardespot::effects::Handler<R>> cardespot::effects::Handler<R>
    for MustVisitHandler<'_, H>
{
    fn sample<D: cardespot::dist::Distribution<R>>(
        &mut self,
        msg: &mut cardespot::effects::Msg<'_, D, R>,
    ) -> Result<()> {
        if !msg.blocked && msg.addr.site.name == self.name {
            // Visited twice in one execution is fine for this effect.
            let _ = self.log.mark(0);
        }
        self.next.sample(msg)
    }
}

impl cardespot::effects::Effect for MustVisit {
    type Handler<'a, R: Real, H: cardespot::effects::Handler<R> + 'a> = MustVisitHandler<'a, H>;
    fn handler<'a, R: Real, H: cardespot::effects::Handler<R> + 'a>(
        &'a self,
        next: H,
        log: cardespot::effects::VisitLog<'a>,
    ) -> MustVisitHandler<'a, H> {
        MustVisitHandler {
            name: self.0,
            log,
            next,
        }
    }
    fn visit_entries(&self) -> u32 {
        1
    }
    fn end(
        &self,
        _graph: &'static cardespot::effects::Graph,
        log: cardespot::effects::VisitLog<'_>,
    ) -> Result<()> {
        if log.visited(0) {
            Ok(())
        } else {
            Err(Error::InvalidQuery(format!(
                "site `{}` was never visited",
                self.0
            )))
        }
    }
}

#[test]
fn a_strict_user_effect_gets_its_own_visit_slots() {
    // condition (flag 0), the user's effect (flag 1), intervene (flag 2): each reads only its
    // own flags.
    let m = confounded()
        .condition(values! { y => true })
        .with(MustVisit("a"))
        .intervene(values! { a => true });
    let post = m.enumerate().unwrap();
    close(
        post.evidence(),
        0.3 * p_y(true, true) + 0.7 * p_y(false, true),
    );
    // `u` hidden inside: the user's effect never sees it, and says so after the query; the
    // condition and intervention around it still pass.
    let err = confounded()
        .block(&["u"])
        .condition(values! { y => true })
        .with(MustVisit("u"))
        .intervene(values! { a => true })
        .enumerate()
        .unwrap_err();
    assert!(
        err.to_string().contains("site `u` was never visited"),
        "{err}"
    );
    // And a strict `condition` outside the user's effect is told apart from it: `u` blocked
    // inside both, the condition on `u` is the one reported.
    let err = confounded()
        .block(&["u"])
        .with(MustVisit("a"))
        .condition(values! { u => true })
        .enumerate()
        .unwrap_err();
    assert!(
        matches!(&err, Error::SiteNotVisited { handler: "condition", site, .. } if site == "u"),
        "{err}"
    );
}

#[test]
fn one_wrapped_model_serves_queries_on_two_threads() {
    // One value, shared by reference: each query keeps its own visit log, so concurrent
    // queries give exactly the sequential answers, and a strict check still fails in each.
    let m = confounded()
        .condition(values! { y => true })
        .intervene(values! { a => true });
    let exact = m.enumerate().unwrap().evidence();
    let sampled = m.importance(2_000, 3).unwrap().log_evidence();
    let never = confounded().block(&["a"]).condition(values! { a => true });
    let answers: Vec<(f64, f64, bool)> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..2)
            .map(|_| {
                s.spawn(|| {
                    let mut last = (0.0, 0.0, true);
                    for _ in 0..200 {
                        let e = m.enumerate().unwrap().evidence();
                        let i = m.importance(2_000, 3).unwrap().log_evidence();
                        let failed = matches!(never.enumerate(), Err(Error::SiteNotVisited { .. }));
                        assert_eq!((e, i), (exact, sampled));
                        last = (e, i, last.2 && failed);
                    }
                    last
                })
            })
            .collect();
        workers.into_iter().map(|w| w.join().unwrap()).collect()
    });
    for a in answers {
        assert_eq!(a, (exact, sampled, true));
    }
    close(exact, 0.3 * p_y(true, true) + 0.7 * p_y(false, true));
}

#[test]
fn wrapped_models_are_send_and_sync() {
    // What one value shared across threads needs (checked at compile time).
    fn shareable<T: Send + Sync>(_: &T) {}
    let m = confounded();
    shareable(&m.condition(values! { y => true }));
    shareable(&m.intervene(values! { a => true }).lenient());
    shareable(&m.block(&["u"]).scale(0.5).seed(3));
    shareable(&m.replay(m.trace(1).unwrap().1));
    shareable(&m.with(Temper(0.5)).with(MustVisit("a")));
    shareable(&cardespot::infer::CounterfactualExt::counterfactual(
        m,
        values! { y => true },
        values! { a => false },
    ));
}
