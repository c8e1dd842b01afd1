//! DESPOT against the exact value of the (episodic) Tiger problem.
//!
//! The oracle (`tiger_oracle`): value iteration over beliefs, with the second moment of the
//! optimal policy's return, hence its standard deviation σ.
//!
//! The tolerance: DESPOT's root value is the value, on K sampled scenarios, of the best
//! policy it found; for the optimal policy that is a sample mean of K returns, whose standard
//! error is σ/√K. We accept the exact value within the root bounds widened by 4σ/√K (the
//! optimisation over policies on the same scenarios adds a small upward bias, well inside
//! that margin at K = 500 for a problem whose optimal policy is this simple).

use std::collections::HashMap;

use crate::tiger_oracle;
use tiger_oracle::{GAMMA, belief_after, exact, q_values};

use cardespot::models::tiger::{Tiger, TigerState};
use cardespot::planner::{
    Budget, DefaultPolicyLowerBound, Despot, DespotConfig, MdpUpperBound, RandomPolicy,
};
use cardespot::pomdp::ParticleBelief;

fn planner(
    trials: u64,
) -> Despot<Tiger, DefaultPolicyLowerBound<RandomPolicy, TigerState, bool>, MdpUpperBound> {
    let tiger = Tiger::default();
    assert_eq!(tiger.discount, GAMMA);
    let cfg = DespotConfig::default()
        .scenarios(500)
        .depth(90)
        .lambda(0.0)
        .budget(Budget::Trials(trials));
    Despot::new(
        cfg,
        DefaultPolicyLowerBound::new(RandomPolicy),
        MdpUpperBound::new(&tiger).unwrap(),
    )
    .unwrap()
}

#[test]
fn exact_oracle_is_converged_and_sane() {
    let mut memo = HashMap::new();
    let (v200, _, a) = exact(0, 200, &mut memo);
    let (v150, _, _) = exact(0, 150, &mut memo);
    assert!((v200 - v150).abs() < 1e-9);
    assert_eq!(a, Tiger::LISTEN);
    // Listening twice then opening is worth a few points; never more than +10.
    assert!(v200 > 0.0 && v200 < 10.0, "{v200}");
}

#[test]
fn despot_brackets_the_exact_value_and_picks_the_optimal_action() {
    let tiger = Tiger::default();
    let mut memo = HashMap::new();
    let mut despot = planner(3000);
    for n in [0, 1, 2, 3, -2] {
        let p = belief_after(n);
        let (v, m, _) = exact(n, 200, &mut memo);
        let q = q_values(n, &mut memo);
        let sigma = (m - v * v).max(0.0).sqrt();
        let tol = 4.0 * sigma / (500f64).sqrt() + 1e-6;
        let mut order = [0usize, 1, 2];
        order.sort_by(|a, b| q[*b].total_cmp(&q[*a]));
        let belief = ParticleBelief::from_weighted(vec![
            (TigerState::Left, p),
            (TigerState::Right, 1.0 - p),
        ])
        .unwrap();
        let stats = despot.search(&tiger, &belief, (20 + n) as u64).unwrap();
        eprintln!(
            "n = {n}: exact {v:.4} (q {q:?}), DESPOT [{:.4}, {:.4}] after {} trials, tol {tol:.4}, action {}",
            stats.root_lower, stats.root_upper, stats.trials, stats.action
        );
        assert!(
            stats.root_lower - tol <= v && v <= stats.root_upper + tol,
            "n = {n}: exact {v:.4} outside [{:.4}, {:.4}] ± {tol:.4} ({stats:?})",
            stats.root_lower,
            stats.root_upper
        );
        // Only demand the optimal action where the exact margin exceeds the tolerance.
        if q[order[0]] - q[order[1]] > 2.0 * tol {
            assert_eq!(stats.action, order[0], "n = {n}, q = {q:?}, {stats:?}");
        }
    }
}
