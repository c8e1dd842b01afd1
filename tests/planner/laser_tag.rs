//! LaserTag: its model, its C++-default bounds, and planning on it, through the public API.

use cardespot::models::tag::{LASER_TAG_MAP, LaserTag, ShrPolicy, Tag, TagState};
use cardespot::planner::{
    BoundCtx, Budget, Despot, DespotConfig, LazyRng, LowerBound, RolloutPolicy, TrivialLowerBound,
    TrivialUpperBound, UpperBound,
};
use cardespot::pomdp::{
    EvalConfig, ExactUpdater, FinitePomdp, Pomdp, SimConfig, Transition, evaluate_in, solve_mdp,
};
use cardespot::rng::stream;

fn cell(m: &LaserTag, x: i32, y: i32) -> u8 {
    m.floor().cell_at(x, y).unwrap()
}

#[test]
fn the_floor_and_the_dynamics_are_tags() {
    let m = LaserTag::new();
    let walls: usize = LASER_TAG_MAP.iter().map(|r| r.matches('#').count()).sum();
    assert_eq!(walls, 8);
    assert_eq!(m.floor().num_cells(), 7 * 11 - 8);
    assert_eq!(m.num_states(), 69 * 69);
    let mut out = Vec::new();
    for i in (0..m.num_states()).step_by(7) {
        let s = m.state_from_index(i);
        for a in 0..5 {
            out.clear();
            m.transitions(&s, a, &mut out);
            let total: f64 = out.iter().map(|t: &Transition<TagState>| t.prob).sum();
            assert!((total - 1.0).abs() < 1e-12);
        }
    }
    // A tag on the opponent's cell ends the episode with +10 and the observation SAME.
    let s = TagState { rob: 3, opp: 3 };
    let out = m.step(&s, Tag::TAG, &mut stream(1, 0, 0)).unwrap();
    assert!(out.terminal && out.reward == 10.0 && out.obs == LaserTag::SAME);
}

#[test]
fn a_simulated_step_draws_the_transition_its_table_gives() {
    // The frequency of each next state over many seeded steps, against the table.
    let m = LaserTag::new();
    let s = TagState {
        rob: cell(&m, 2, 1),
        opp: cell(&m, 4, 1),
    };
    let mut table = Vec::new();
    m.transitions(&s, Tag::EAST, &mut table);
    let n = 20_000;
    let mut counts = vec![0usize; table.len()];
    let mut rng = stream(3, 0, 0);
    for _ in 0..n {
        let out = m.step(&s, Tag::EAST, &mut rng).unwrap();
        let j = table.iter().position(|t| t.next == out.next).unwrap();
        counts[j] += 1;
        assert!(m.obs_prob(out.obs, &s, Tag::EAST, &out.next) > 0.0);
    }
    for (t, &c) in table.iter().zip(&counts) {
        let se = (t.prob * (1.0 - t.prob) / n as f64).sqrt();
        assert!(
            (c as f64 / n as f64 - t.prob).abs() <= 4.0 * se,
            "{t:?}: {c}"
        );
    }
}

#[test]
fn the_shortest_path_bound_is_the_tag_formula() {
    let m = LaserTag::new();
    let mut ub = m.bounds().unwrap().upper;
    let ctx = BoundCtx::new(0, 90, 0.95, 1.0, 0);
    let s = TagState {
        rob: cell(&m, 0, 0),
        opp: cell(&m, 10, 2),
    };
    let d = m.floor().distance(s.rob, s.opp);
    assert_eq!(d, 12);
    let g = 0.95f64.powi(12);
    let want = -(1.0 - g) / 0.05 + 10.0 * g;
    assert!((ub.value(&m, &[s], &[0], &ctx).unwrap() - want).abs() < 1e-12);
    // Mostly above the fully observable optimum (not everywhere: the opponent may run into a
    // corner; the C++ example uses the bound all the same).
    let mdp = solve_mdp(&m, 1e-10, 100_000).unwrap();
    let below = (0..m.num_states())
        .filter(|&i| {
            let s = m.state_from_index(i);
            ub.value(&m, &[s], &[0], &ctx).unwrap() + 1e-9 < mdp.values[i]
        })
        .count();
    assert!(below < m.num_states() / 20, "{below} states");
    // A bound built for another floor is refused.
    let mut tag_bound = Tag::new().bounds().unwrap().upper;
    assert!(tag_bound.value(&m, &[s], &[0], &ctx).is_err());
}

#[test]
fn the_shr_policy_follows_the_cpp_rules() {
    let m = LaserTag::new();
    let mut p = ShrPolicy::default();
    let mut rng = stream(0, 0, 0);
    let mut lazy = LazyRng::from_rng(&mut rng);
    // On the opponent's cell: tag.
    let same = [TagState { rob: 5, opp: 5 }];
    assert_eq!(
        p.action(&m, &same, 1, Some(Tag::EAST), &mut lazy).unwrap(),
        Tag::TAG
    );
    // In the corner (0, 6) — free cells east (1, 6) and south (0, 5) — after moving north:
    // never south (doubling back), never north or west (off the map): always east.
    let corner = cell(&m, 0, 6);
    let states = [
        TagState {
            rob: corner,
            opp: 20,
        },
        TagState {
            rob: corner,
            opp: 30,
        },
        TagState { rob: 1, opp: 30 },
    ];
    for _ in 0..50 {
        assert_eq!(
            p.action(&m, &states, 3, Some(Tag::NORTH), &mut lazy)
                .unwrap(),
            Tag::EAST
        );
    }
    // After moving west into it, east is doubling back: always south.
    for _ in 0..50 {
        assert_eq!(
            p.action(&m, &states, 3, Some(Tag::WEST), &mut lazy)
                .unwrap(),
            Tag::SOUTH
        );
    }
    // At a search's root (no last action) a uniformly random move.
    let mut seen = [0usize; 5];
    for _ in 0..4000 {
        seen[p.action(&m, &states, 0, None, &mut lazy).unwrap()] += 1;
    }
    assert_eq!(seen[Tag::TAG], 0);
    for &c in &seen[..4] {
        assert!((c as f64 - 1000.0).abs() < 4.0 * (4000.0f64 * 0.25 * 0.75).sqrt());
    }
}

#[test]
fn the_default_policy_bound_is_a_rollout_return_below_the_upper_bound() {
    let m = LaserTag::new();
    let b = m.bounds().unwrap();
    let (mut lb, mut ub) = (b.lower, b.upper);
    let belief = m.initial_belief();
    let states: Vec<TagState> = belief.iter().step_by(10).map(|(s, _)| *s).collect();
    let ids: Vec<u32> = (0..states.len() as u32).collect();
    let ctx = BoundCtx::new(0, 90, 0.95, 1.0 / states.len() as f64, 7);
    let low = lb.value(&m, &states, &ids, &ctx).unwrap();
    let up = ub.value(&m, &states, &ids, &ctx).unwrap();
    // Every step costs at least 1 and a tag earns at most 10.
    assert!(
        low.value >= -10.0 / 0.05 && low.value <= up,
        "{low:?} vs {up}"
    );
    // Deterministic in the seed.
    assert_eq!(lb.value(&m, &states, &ids, &ctx).unwrap(), low);
}

#[test]
fn despot_with_the_cpp_defaults_beats_an_uninformed_search() {
    // 12 episodes at 100 trials per step with the C++ example's bounds, against one trial per
    // step with the trivial bounds, which never tags (it repeats the action whose worst reward
    // is best, a move: −(1 − 0.95⁹⁰)/0.05 = −19.80 in every episode). Seen: −9.55 ± 1.51, a
    // gap of 6.8 standard errors.
    let m = LaserTag::new();
    let b = m.bounds().unwrap();
    let cfg = |trials: u64| {
        DespotConfig::default()
            .lambda(0.01)
            .budget(Budget::Trials(trials))
    };
    let eval = EvalConfig::default()
        .episodes(12)
        .seed(5)
        .sim(SimConfig::default().max_steps(90));
    let planned = evaluate_in(
        &m,
        &m,
        || Despot::new(cfg(100), b.lower.clone(), b.upper.clone()).unwrap(),
        ExactUpdater::new,
        &eval,
    )
    .unwrap();
    let uninformed = evaluate_in(
        &m,
        &m,
        || Despot::new(cfg(1), TrivialLowerBound, TrivialUpperBound).unwrap(),
        ExactUpdater::new,
        &eval,
    )
    .unwrap();
    // And in line with the C++ planner on the same floor (scripts/compare_cpp.sh, 3 × 4
    // episodes at 200 trials per step: −11.89 ± 2.00, −8.54 ± 3.99, −12.13 ± 1.29, pooled
    // −10.85 ± 1.55): within 4 combined standard errors.
    let (cpp, cpp_se) = (-10.85, 1.55);
    let z = (planned.mean - cpp) / (planned.std_error.powi(2) + cpp_se * cpp_se).sqrt();
    assert!(
        z.abs() < 4.0,
        "planned {:.2} ± {:.2}: z = {z:.2}",
        planned.mean,
        planned.std_error
    );
    let gap = planned.mean - uninformed.mean;
    let se = (planned.std_error.powi(2) + uninformed.std_error.powi(2)).sqrt();
    assert!(
        gap > 3.0 * se,
        "planned {:.2} ± {:.2}, uninformed {:.2} ± {:.2}",
        planned.mean,
        planned.std_error,
        uninformed.mean,
        uninformed.std_error
    );
}
