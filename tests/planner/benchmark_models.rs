//! Sanity of the Tag and RockSample models and their bounds.

use std::collections::HashMap;

use cardespot::models::rocksample::{RockSample, RockSampleEastBound, RsObs, RsState};
use cardespot::models::tag::{Tag, TagState};
use cardespot::planner::{BoundCtx, LowerBound, MdpUpperBound, UpperBound};
use cardespot::pomdp::{FinitePomdp, Pomdp, Transition, solve_mdp};
use cardespot::rng::stream;

#[test]
fn tag_layout_and_probabilities() {
    let tag = Tag::new();
    assert_eq!(tag.num_cells(), 29);
    assert_eq!(tag.num_states(), 841);
    let mut buf: Vec<Transition<TagState>> = Vec::new();
    for i in 0..tag.num_states() {
        let s = tag.state_from_index(i);
        assert_eq!(tag.state_index(&s), Some(i));
        for a in 0..5 {
            buf.clear();
            tag.transitions(&s, a, &mut buf);
            let total: f64 = buf.iter().map(|t| t.prob).sum();
            assert!(
                (total - 1.0).abs() < 1e-12,
                "state {s:?} action {a}: {total}"
            );
            for t in &buf {
                if !t.terminal {
                    // Observations are deterministic: the probabilities over all 30 sum to 1.
                    let z: f64 = (0..=Tag::SAME)
                        .map(|o| tag.obs_prob(o, &s, a, &t.next))
                        .sum();
                    assert_eq!(z, 1.0);
                }
            }
        }
    }
    // The opponent in the same column splits its x move (0.2 each way).
    let s = TagState { rob: 20, opp: 10 };
    let (rx, _) = tag.cell(s.rob);
    let (ox, _) = tag.cell(s.opp);
    assert_eq!(rx, ox);
    assert!((tag.opponent_moves(&s).iter().map(|m| m.1).sum::<f64>() - 1.0).abs() < 1e-12);
}

#[test]
fn tag_step_matches_transitions() {
    let tag = Tag::new();
    let s = TagState { rob: 12, opp: 15 };
    let mut buf = Vec::new();
    tag.transitions(&s, Tag::WEST, &mut buf);
    let mut counts: HashMap<TagState, usize> = HashMap::new();
    let n = 40_000;
    for i in 0..n {
        let out = tag.step(&s, Tag::WEST, &mut stream(9, i, 0)).unwrap();
        assert_eq!(out.reward, -1.0);
        *counts.entry(out.next).or_default() += 1;
    }
    for t in &buf {
        let f = counts.get(&t.next).copied().unwrap_or(0) as f64 / n as f64;
        // 5 binomial standard errors
        let se = (t.prob * (1.0 - t.prob) / n as f64).sqrt();
        assert!(
            (f - t.prob).abs() < 5.0 * se + 1e-12,
            "{:?}: {f} vs {}",
            t.next,
            t.prob
        );
    }
    // Tagging on the opponent's cell ends the episode with +10.
    let out = tag
        .step(&TagState { rob: 3, opp: 3 }, Tag::TAG, &mut stream(0, 0, 0))
        .unwrap();
    assert!(out.terminal && out.reward == 10.0);
    let out = tag
        .step(&TagState { rob: 3, opp: 4 }, Tag::TAG, &mut stream(0, 0, 0))
        .unwrap();
    assert!(!out.terminal && out.reward == -10.0);
}

#[test]
fn tag_bounds_bracket_the_mdp_value_mostly() {
    // The shortest-path bound dominates the MDP value wherever the opponent cannot get closer
    // (it may not be a strict bound in corners; the C++ example uses it all the same).
    let tag = Tag::new();
    let g = 0.95;
    let mdp = solve_mdp(&tag, 1e-10, 100_000).unwrap();
    let b = tag.bounds().unwrap();
    let mut sp = b.upper.clone();
    let ctx = BoundCtx::new(0, 90, g, 1.0, 0);
    let mut violations = 0;
    for i in 0..tag.num_states() {
        let s = tag.state_from_index(i);
        let u = sp.value(&tag, &[s], &[0], &ctx).unwrap();
        if u + 1e-9 < mdp.values[i] {
            violations += 1;
        }
    }
    assert!(violations < tag.num_states() / 20, "{violations} states");
    // The MDP value of "on the opponent" is the tag reward.
    assert!((mdp.values[tag.index_of(&TagState { rob: 5, opp: 5 }).unwrap()] - 10.0).abs() < 1e-9);
}

#[test]
fn rocksample_layouts_and_probabilities() {
    let rs = RockSample::new(7, 8).unwrap();
    assert_eq!(rs.num_actions(), 13);
    assert_eq!(rs.num_states(), 49 * 256);
    assert!(
        RockSample::new(6, 6)
            .unwrap_err()
            .to_string()
            .contains("with_rocks")
    );
    let rs11 = RockSample::new(11, 11).unwrap();
    assert_eq!(rs11.num_rocks(), 11);
    let b = rs.initial_belief();
    assert_eq!(b.len(), 256);
    assert!((b.iter().map(|x| x.1).sum::<f64>() - 1.0).abs() < 1e-12);
    for a in 0..rs.num_actions() {
        for i in (0..rs.num_states()).step_by(37) {
            let s = rs.state_from_index(i);
            assert_eq!(rs.state_index(&s), Some(i));
            let z: f64 = [RsObs::None, RsObs::Good, RsObs::Bad]
                .iter()
                .map(|o| rs.obs_prob(*o, &s, a, &s))
                .sum();
            assert!((z - 1.0).abs() < 1e-12);
        }
    }
    // Sensing accuracy: 1 at the rock, (1 + 2^(−d/20))/2 away from it.
    let (rx, ry) = rs.rocks()[3];
    assert_eq!(rs.check_accuracy(rx, ry, 3), 1.0);
    assert!(
        (rs.check_accuracy(rx, ry - 3, 3) - 0.5 * (1.0 + 2f64.powf(-3.0 / 20.0))).abs() < 1e-12
    );
    // Sampling a good rock: +10, and it turns bad.
    let s = RsState {
        x: rx,
        y: ry,
        rocks: 1 << 3,
    };
    let out = rs
        .step(&s, RockSample::SAMPLE, &mut stream(0, 0, 0))
        .unwrap();
    assert_eq!((out.reward, out.next.rocks), (10.0, 0));
    let out = rs
        .step(&out.next, RockSample::SAMPLE, &mut stream(0, 0, 0))
        .unwrap();
    assert_eq!(out.reward, -10.0);
    // Exiting east.
    let out = rs
        .step(
            &RsState {
                x: 6,
                y: 2,
                rocks: 0,
            },
            RockSample::EAST,
            &mut stream(0, 0, 0),
        )
        .unwrap();
    assert!(out.terminal && out.reward == 10.0);
}

#[test]
fn east_bound_equals_an_east_rollout() {
    let rs = RockSample::new(7, 8).unwrap();
    let g = 0.95;
    let ctx = BoundCtx::new(0, 90, g, 1.0, 0);
    for x in 0..7u8 {
        let s = RsState {
            x,
            y: 3,
            rocks: 0b1010_0110,
        };
        let closed = RockSampleEastBound.value(&rs, &[s], &[0], &ctx).unwrap();
        assert_eq!(closed.action, RockSample::EAST);
        let (mut cur, mut disc, mut ret) = (s, 1.0, 0.0);
        loop {
            let out = rs
                .step(&cur, RockSample::EAST, &mut stream(0, 0, 0))
                .unwrap();
            ret += disc * out.reward;
            disc *= g;
            if out.terminal {
                break;
            }
            cur = out.next;
        }
        assert!(
            (closed.value - ret).abs() < 1e-12,
            "x = {x}: {} vs {ret}",
            closed.value
        );
    }
}

#[test]
fn rocksample_mdp_bound_dominates_the_east_bound() {
    let rs = RockSample::new(4, 4).unwrap();
    let g = 0.95;
    let mut ub = MdpUpperBound::new(&rs).unwrap();
    let ctx = BoundCtx::new(0, 90, g, 1.0, 0);
    for i in 0..rs.num_states() {
        let s = rs.state_from_index(i);
        let u = ub.value(&rs, &[s], &[0], &ctx).unwrap();
        let l = RockSampleEastBound
            .value(&rs, &[s], &[0], &ctx)
            .unwrap()
            .value;
        assert!(l <= u + 1e-9, "{s:?}: {l} > {u}");
        // With every rock good the MDP collects them: strictly better than leaving.
        if s.rocks == 0b1111 {
            assert!(u > l + 1.0);
        }
    }
    // A bound built for another discount is refused, naming the parameter.
    let bad = BoundCtx::new(0, 90, 0.9, 1.0, 0);
    let e = ub
        .value(&rs, &[rs.state_from_index(0)], &[0], &bad)
        .unwrap_err();
    assert!(e.to_string().contains("`discount`"));
}

/// An upper bound that counts the nodes it is asked about.
struct Counting<U> {
    inner: U,
    calls: std::sync::Arc<std::sync::atomic::AtomicUsize>,
}

impl<P: Pomdp, U: UpperBound<P>> UpperBound<P> for Counting<U> {
    fn prepare(
        &mut self,
        model: &P,
        setup: &cardespot::planner::BoundSetup,
    ) -> cardespot::Result<()> {
        self.inner.prepare(model, setup)
    }

    fn value(
        &mut self,
        model: &P,
        states: &[P::State],
        ids: &[u32],
        ctx: &BoundCtx<'_>,
    ) -> cardespot::Result<f64> {
        self.calls
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.inner.value(model, states, ids, ctx)
    }
}

#[test]
fn bounds_that_do_not_fit_the_model_are_refused_before_the_search() {
    use cardespot::Error;
    use cardespot::planner::{
        Budget, DefaultPolicyLowerBound, Despot, DespotConfig, ModeMdpPolicy, Pomcp, PomcpConfig,
        TrivialLowerBound,
    };
    use cardespot::pomdp::ParticleBelief;
    let small = RockSample::new(4, 4).unwrap();
    let large = RockSample::new(5, 5).unwrap();
    let cfg = DespotConfig::default().budget(Budget::Trials(5));
    let is_config =
        |e: &Error, param: &str| matches!(e, Error::InvalidConfig { param: p, .. } if *p == param);
    // An MDP bound solved at another discount: refused when the planner is built for the
    // model, naming the bound and both discounts.
    let mut other_discount = small.clone();
    other_discount.discount = 0.9;
    let ub = MdpUpperBound::new(&other_discount).unwrap();
    let e = Despot::for_model(&small, cfg, TrivialLowerBound, ub.clone()).unwrap_err();
    assert!(is_config(&e, "discount"), "{e}");
    let text = e.to_string();
    assert!(text.contains("MdpUpperBound") && text.contains("γ = 0.9") && text.contains("0.95"));
    // Built without the model, the same bound is refused by the first search, before any
    // node is evaluated (the bound counts its calls).
    let belief = ParticleBelief::from_weighted(small.initial_belief()).unwrap();
    let calls = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let counting = Counting {
        inner: ub,
        calls: calls.clone(),
    };
    let mut despot = Despot::new(cfg, TrivialLowerBound, counting).unwrap();
    let e = despot.search(&small, &belief, 0).unwrap_err();
    assert!(is_config(&e, "discount"), "{e}");
    assert_eq!(calls.load(std::sync::atomic::Ordering::Relaxed), 0);
    // An MDP solved for another model (another number of states), as a bound and as a
    // rollout policy, in DESPOT and in POMCP.
    let solution = std::sync::Arc::new(solve_mdp(&large, 1e-6, 100_000).unwrap());
    let ub = MdpUpperBound::from_solution(solution.clone());
    let e = Despot::for_model(&small, cfg, TrivialLowerBound, ub).unwrap_err();
    assert!(is_config(&e, "MdpUpperBound"), "{e}");
    let lb = DefaultPolicyLowerBound::new(ModeMdpPolicy::new(solution.clone()));
    let e = Despot::for_model(&small, cfg, lb, MdpUpperBound::new(&small).unwrap()).unwrap_err();
    assert!(is_config(&e, "ModeMdpPolicy"), "{e}");
    let mut pomcp = Pomcp::with_rollout(
        PomcpConfig::default().budget(Budget::Trials(5)),
        ModeMdpPolicy::new(solution),
    )
    .unwrap();
    let e = pomcp.search(&small, &belief, 0).unwrap_err();
    assert!(is_config(&e, "ModeMdpPolicy"), "{e}");
    // Bounds that fit are accepted, and the planner so built plans.
    let lb = DefaultPolicyLowerBound::new(ModeMdpPolicy::new(std::sync::Arc::new(
        solve_mdp(&small, 1e-6, 100_000).unwrap(),
    )));
    let mut despot =
        Despot::for_model(&small, cfg, lb, MdpUpperBound::new(&small).unwrap()).unwrap();
    assert_eq!(despot.search(&small, &belief, 0).unwrap().trials, 5);
}

#[test]
fn tag_mode_mdp_default_value_at_the_start_follows_the_cpp_tie_rule() {
    // At Tag's initial belief the 500 sampled states are nearly all distinct. Breaking the
    // mode's ties toward the lowest state index made the "mode" one corner (robot 0, opponent
    // 0) in most searches, and the root's default value about −17.2 in 12 of 20 seeds; the C++
    // rule (the first state whose count exceeds the running maximum) gives −9.6 on average
    // over 20 seeds there, with one seed near −17.4.
    use cardespot::planner::{Budget, Despot, DespotConfig};
    use cardespot::pomdp::ParticleBelief;
    let tag = Tag::new();
    let bounds = tag.bounds().unwrap();
    let cfg = DespotConfig::default()
        .lambda(0.01)
        .budget(Budget::Trials(1));
    let mut despot = Despot::new(cfg, bounds.lower.clone(), bounds.upper.clone()).unwrap();
    let belief = ParticleBelief::from_weighted(tag.initial_belief()).unwrap();
    let values: Vec<f64> = (0..20)
        .map(|seed| despot.search(&tag, &belief, seed).unwrap().root_default)
        .collect();
    let mean = values.iter().sum::<f64>() / 20.0;
    let corners = values.iter().filter(|v| **v < -15.0).count();
    assert!(
        mean > -11.5 && corners <= 3,
        "mean {mean}, {corners} of 20 below −15: {values:?}"
    );
}
