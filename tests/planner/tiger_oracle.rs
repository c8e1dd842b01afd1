//! The exact value of the (episodic) Tiger problem, shared by the planner tests.
//!
//! Value iteration over beliefs: after listening, a belief is determined by the difference n
//! of "heard left" and "heard right" counts, and opening ends the episode, so V_h(p) =
//! max(open-left, open-right, −1 + γ Σ_z P(z | p) V_{h−1}(p_z)) is computed exactly by
//! recursion for a horizon h long enough (200) that V_h has converged to 1e-12. The same
//! recursion gives the second moment of the optimal policy's return, hence its standard
//! deviation σ.

#![allow(dead_code)]

use std::collections::HashMap;

use cardespot::models::tiger::Tiger;

pub(crate) const GAMMA: f64 = 0.95;
pub(crate) const ACC: f64 = 0.85;

pub(crate) type Memo = HashMap<(i32, usize), (f64, f64, usize)>;

/// (value, second moment of the return, optimal action) of the belief after a count
/// difference `n` of "heard left" over "heard right", with `h` steps to go.
pub(crate) fn exact(n: i32, h: usize, memo: &mut Memo) -> (f64, f64, usize) {
    if h == 0 {
        return (0.0, 0.0, 0);
    }
    if let Some(v) = memo.get(&(n, h)) {
        return *v;
    }
    let p = belief_after(n);
    let open_left = (p * -100.0 + (1.0 - p) * 10.0, p * 1e4 + (1.0 - p) * 100.0);
    let open_right = (p * 10.0 + (1.0 - p) * -100.0, p * 100.0 + (1.0 - p) * 1e4);
    let pl = ACC * p + (1.0 - ACC) * (1.0 - p);
    let (mut lv, mut lm) = (-1.0, 0.0);
    for (pz, next) in [(pl, n + 1), (1.0 - pl, n - 1)] {
        let (v, m, _) = exact(next, h - 1, memo);
        lv += GAMMA * pz * v;
        lm += pz * (1.0 - 2.0 * GAMMA * v + GAMMA * GAMMA * m);
    }
    let mut best = (lv, lm, Tiger::LISTEN);
    for (a, (v, m)) in [
        (Tiger::OPEN_LEFT, open_left),
        (Tiger::OPEN_RIGHT, open_right),
    ] {
        if v > best.0 {
            best = (v, m, a);
        }
    }
    memo.insert((n, h), best);
    best
}

/// Action values (listen, open left, open right) after count difference `n`.
pub(crate) fn q_values(n: i32, memo: &mut Memo) -> [f64; 3] {
    let p = belief_after(n);
    let pl = ACC * p + (1.0 - ACC) * (1.0 - p);
    let mut listen = -1.0;
    for (pz, next) in [(pl, n + 1), (1.0 - pl, n - 1)] {
        listen += GAMMA * pz * exact(next, 199, memo).0;
    }
    [
        listen,
        p * -100.0 + (1.0 - p) * 10.0,
        p * 10.0 + (1.0 - p) * -100.0,
    ]
}

/// P(tiger left) after count difference `n`.
pub(crate) fn belief_after(n: i32) -> f64 {
    let r = ((1.0 - ACC) / ACC).powi(n);
    1.0 / (1.0 + r)
}
