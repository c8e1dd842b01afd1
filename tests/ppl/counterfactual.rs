//! Counterfactual queries: exact answers on hand-checkable SCMs, importance sampling within
//! 4 standard errors of them, the greedy casino, and GridWorld's "had it gone UP".

use cardespot::infer::CounterfactualExt;
use cardespot::models::casino::{Casino, policy_values};
use cardespot::models::gridworld::{Action, Grid, Pos, grid_step};
use cardespot::prelude::*;

/// X := U₁, Y := X xor U₂, with P(U₁) = 0.6, P(U₂) = 0.3.
#[model]
fn xor() -> bool {
    let u1 = sample!(Bernoulli::new(0.6)?);
    let u2 = sample!(Bernoulli::new(0.3)?);
    let x = sample!(Delta::new(u1));
    let y = sample!(Delta::new(x ^ u2));
    y
}

fn close(a: f64, b: f64) {
    assert!((a - b).abs() < 1e-12, "{a} vs {b}");
}

#[test]
fn exogenous_sites_are_those_without_parents() {
    let q = xor().counterfactual(values! {}, values! {});
    assert_eq!(q.exogenous(), vec!["u1", "u2"]);
    let world = Grid::paper();
    let q = grid_step(&world, Pos::new(0, 2)).counterfactual(values! {}, values! {});
    assert_eq!(q.exogenous(), vec!["u", "drift"]);
}

#[test]
fn a_counterfactual_of_a_model_with_effects_of_its_own() {
    // The model's own condition or intervention is used once in each world of an execution:
    // not an address visited twice. With U₂ forced to 1, Y = not U₁; seeing Y = 1 means
    // U₁ = 0, and had X been 0, Y = 0 xor 1 = 1.
    let q = xor()
        .intervene(values! { u2 => true })
        .counterfactual(values! { y => true }, values! { x => false })
        .enumerate()
        .unwrap();
    close(q.probability(|y| *y), 1.0);
    close(q.evidence(), 0.4);
    // Conditioned on U₂ = 1 instead: the same answer, with the evidence P(U₂ = 1, Y = 1).
    let q = xor()
        .condition(values! { u2 => true })
        .counterfactual(values! { y => true }, values! { x => false })
        .enumerate()
        .unwrap();
    close(q.probability(|y| *y), 1.0);
    close(q.evidence(), 0.3 * 0.4);
    // A counterfactual of a counterfactual: the inner one's evidence is used in each world.
    let inner = xor().counterfactual(values! { y => true }, values! {});
    let q = inner
        .counterfactual(values! {}, values! { x => false })
        .enumerate()
        .unwrap();
    close(q.evidence(), 0.54);
    // And its strictness still holds: a site the model never visits is reported.
    let e = xor()
        .block(&["u2"])
        .condition(values! { u2 => true })
        .counterfactual(values! { y => true }, values! { x => false })
        .enumerate()
        .unwrap_err();
    assert!(matches!(e, Error::SiteNotVisited { .. }), "{e}");
}

#[test]
fn hand_checkable_counterfactuals_on_xor() {
    // Saw X = 1, Y = 1, so U₂ = 0; had X been 0, Y = 0 xor 0 = 0.
    let q = xor()
        .counterfactual(values! { x => true, y => true }, values! { x => false })
        .enumerate()
        .unwrap();
    close(q.probability(|y| *y), 0.0);
    close(q.evidence(), 0.6 * 0.7);
    // Saw Y = 1: (U₁, U₂) = (1, 0) with weight 0.42 or (0, 1) with 0.12.
    // Had X been 0, Y = U₂: 0.12 / 0.54. Had X been 1, Y = not U₂: 0.42 / 0.54.
    let q = xor()
        .counterfactual(values! { y => true }, values! { x => false })
        .enumerate()
        .unwrap();
    close(q.probability(|y| *y), 0.12 / 0.54);
    let q = xor()
        .counterfactual(values! { y => true }, values! { x => true })
        .enumerate()
        .unwrap();
    close(q.probability(|y| *y), 0.42 / 0.54);
    // Without evidence a counterfactual is an intervention: P(Y_{X=0} = 1) = P(U₂ = 1).
    let q = xor()
        .counterfactual(values! {}, values! { x => false })
        .enumerate()
        .unwrap();
    close(q.probability(|y| *y), 0.3);
    // The recorded sites are the counterfactual world's.
    close(q.site_probability("x", false).unwrap(), 1.0);
}

#[test]
fn importance_sampling_agrees_with_exact_counterfactuals() {
    for (evidence, intervention, seed) in [
        (values! { y => true }, values! { x => false }, 1),
        (values! { y => true }, values! { x => true }, 2),
        (values! { y => false }, values! { x => true }, 3),
    ] {
        let q = xor().counterfactual(evidence, intervention);
        let exact = q.enumerate().unwrap();
        let is = q.importance(20_000, seed).unwrap();
        let p = is.probability(|y| *y);
        assert!(p.agrees_with(exact.probability(|y| *y), 4.0), "{p:?}");
        let se = is.log_evidence_se();
        assert!((is.log_evidence() - exact.log_evidence()).abs() <= 4.0 * se + 1e-12);
    }
}

#[test]
fn counterfactual_errors_name_the_site() {
    let e = xor()
        .counterfactual(values! { yy => true }, values! { x => false })
        .enumerate()
        .unwrap_err();
    assert!(e.to_string().contains("`yy`"), "{e}");
    let Err(e) = xor()
        .counterfactual(values! {}, values! { x => false })
        .with_exogenous(&["nope"])
    else {
        panic!("an unknown exogenous site was accepted")
    };
    assert!(e.to_string().contains("`nope`"), "{e}");
    // Evidence of probability zero.
    let e = xor()
        .counterfactual(values! { x => true, u1 => false }, values! { x => false })
        .enumerate()
        .unwrap_err();
    assert!(matches!(e, Error::ZeroEvidence { .. }), "{e}");
}

#[test]
fn the_greedy_casino_rewards_the_counterfactual_policy() {
    let (natural, best_do, cf) = policy_values(&Casino::default()).unwrap();
    // Playing one's intent: (0.10 + 0.10 + 0.20 + 0.20) / 4.
    close(natural, 0.15);
    // Either machine at random: (0.10 + 0.50 + 0.40 + 0.20) / 4.
    close(best_do, 0.30);
    // Play the machine one did not intend: intent M1 ⇒ (D, B) ∈ {(0,0), (1,1)}, M2 pays
    // (0.50 + 0.40) / 2; intent M2 ⇒ {(0,1), (1,0)}, M1 pays (0.50 + 0.40) / 2.
    close(cf, 0.45);
    assert!(cf - best_do > 0.15 - 1e-12);
}

#[test]
fn gridworld_had_it_gone_up_given_it_chose_left() {
    let world = Grid::paper();
    let step = grid_step(&world, Pos::new(0, 2));
    let goal = world.goal();
    // One line: P(reach the goal had it gone UP | it reflexively chose LEFT).
    let cf = step
        .counterfactual(values! { a => Action::Left }, values! { a => Action::Up })
        .enumerate()
        .unwrap()
        .probability(|s| *s == goal);
    // P(U | A = LEFT) ∝ (0.1·0.05, 0.8·0.45, 0.1·0.05); UP reaches the goal with 0.9 when
    // U = 0° and 0.05 (a drift back up) when U = ±90°.
    let expected = (0.36 * 0.9 + 2.0 * 0.005 * 0.05) / 0.37;
    close(cf, expected);
    // The interventional answer ignores what the reflex revealed.
    let doing = step
        .intervene(values! { a => Action::Up })
        .enumerate()
        .unwrap()
        .probability(|s| *s == goal);
    close(doing, 0.73);
    // Evidence only on the intervened site: Pyro's single-world composition agrees.
    let single = step
        .intervene(values! { a => Action::Up })
        .condition(values! { a => Action::Left })
        .enumerate()
        .unwrap()
        .probability(|s| *s == goal);
    close(single, expected);
}

/// u ~ Bern(0.5), x := u, and an observation that is likelier when x = u.
#[model]
fn observed_twin() -> bool {
    let u = sample!(Bernoulli::new(0.5)?);
    let x = sample!(Delta::new(u));
    observe!("seen" => Bernoulli::new(if x == u { 0.9 } else { 0.1 })?, true);
    u
}

#[test]
fn observations_are_evidence_of_the_factual_world_only() {
    // In the factual world x = u always, so the observation says nothing about u: P(u) = 0.5.
    let q = observed_twin()
        .counterfactual(values! {}, values! { x => false })
        .enumerate()
        .unwrap();
    close(q.probability(|u| *u), 0.5);
    close(q.evidence(), 0.9);
}
