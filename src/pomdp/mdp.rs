//! Exact value iteration on the fully observable MDP of a [`FinitePomdp`].

use crate::error::{Error, Result};
use crate::pomdp::finite::{FinitePomdp, Transition};

/// The optimal values and actions of the underlying MDP.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct MdpSolution {
    /// The discount the values are for.
    pub discount: f64,
    /// V*(s) by state index.
    pub values: Vec<f64>,
    /// An optimal action by state index.
    pub policy: Vec<u32>,
    /// The number of sweeps run.
    pub iterations: usize,
    /// The last sweep's largest change (an a-posteriori error bound is `residual·γ/(1−γ)`).
    pub residual: f64,
}

/// Solves the MDP at the model's discount by value iteration from above.
///
/// Iteration starts from the trivial upper bound `max_reward / (1 − γ)`, so every iterate is
/// an upper bound on V* (the Bellman operator is monotone and the start dominates its image):
/// the result is a valid upper bound even when stopped early. Stops when a sweep changes no
/// value by more than `tol`, or after `max_iter` sweeps. Transitions are tabulated once.
///
/// # Errors
/// [`Error::InvalidConfig`] for a discount outside (0, 1) or a model whose transition
/// probabilities do not sum to 1; [`Error::UnknownState`] for a successor the model cannot
/// index.
///
/// ```
/// use cardespot::models::tiger::Tiger;
/// use cardespot::pomdp::solve_mdp;
///
/// let mdp = solve_mdp(&Tiger::default(), 1e-9, 10_000)?;
/// // knowing where the tiger is, open the other door at once: +10
/// assert!((mdp.values[0] - 10.0).abs() < 1e-6);
/// # Ok::<(), cardespot::Error>(())
/// ```
pub fn solve_mdp<P: FinitePomdp>(model: &P, tol: f64, max_iter: usize) -> Result<MdpSolution> {
    let discount = model.discount();
    if !(discount > 0.0 && discount < 1.0) {
        return Err(Error::InvalidConfig {
            param: "discount",
            reason: format!("must lie strictly between 0 and 1, got {discount}"),
        });
    }
    let n = model.num_states();
    let actions: Vec<usize> = (0..model.num_actions())
        .filter(|&a| model.mdp_action_relevant(a))
        .collect();
    // Tabulate: per (s, a) the expected reward and the non-terminal successors.
    let mut reward = Vec::with_capacity(n * actions.len());
    let mut offsets = Vec::with_capacity(n * actions.len() + 1);
    let mut succ: Vec<(u32, f64)> = Vec::new();
    let mut buf: Vec<Transition<P::State>> = Vec::new();
    offsets.push(0u32);
    for i in 0..n {
        let s = model.state_from_index(i);
        for &a in &actions {
            buf.clear();
            model.transitions(&s, a, &mut buf);
            let total: f64 = buf.iter().map(|t| t.prob).sum();
            if (total - 1.0).abs() > 1e-9 {
                return Err(Error::InvalidConfig {
                    param: "model transitions",
                    reason: format!(
                        "the probabilities of action {a} from state {i} sum to {total}, not 1"
                    ),
                });
            }
            let mut r = 0.0;
            for t in &buf {
                r += t.prob * t.reward;
                if !t.terminal && t.prob > 0.0 {
                    succ.push((crate::cast::id32(model.index_of(&t.next)?), t.prob));
                }
            }
            reward.push(r);
            offsets.push(crate::cast::id32(succ.len()));
        }
    }
    let top = crate::pomdp::model::forever(model.max_reward(), discount);
    let mut values = vec![top.max(0.0); n];
    let mut policy = vec![0u32; n];
    let na = actions.len();
    let mut iterations = 0;
    let mut residual = f64::INFINITY;
    while iterations < max_iter {
        iterations += 1;
        residual = 0.0;
        // Gauss–Seidel sweep: still monotone from above, converges faster.
        for s in 0..n {
            let mut best = f64::NEG_INFINITY;
            let mut best_a = 0;
            for (k, &a) in actions.iter().enumerate() {
                let j = s * na + k;
                let mut v = reward[j];
                let (lo, hi) = (offsets[j] as usize, offsets[j + 1] as usize);
                let mut cont = 0.0;
                for &(t, p) in &succ[lo..hi] {
                    cont += p * values[t as usize];
                }
                v += discount * cont;
                if v > best {
                    best = v;
                    best_a = a;
                }
            }
            let d = (values[s] - best).abs();
            if d > residual {
                residual = d;
            }
            values[s] = best;
            policy[s] = crate::cast::id32(best_a);
        }
        if residual <= tol {
            break;
        }
    }
    Ok(MdpSolution {
        discount,
        values,
        policy,
        iterations,
        residual,
    })
}
