//! The storage of a table POMDP: the states in index order with their index, and the outcome
//! rows, one per (state, action) or per whatever key the table's owner counts rows by.
//!
//! A row lists joint outcomes (successor, observation) sorted as its owner pushed them, each
//! with its probability and the cumulative probability up to it, so a step draws one outcome
//! with one uniform. The causal compiler (`causal::tabulated`) fills the same rows, one per
//! (state, felt reflex, action).

use std::hash::Hash;

use ahash::AHashMap;
use rand::RngExt;

use crate::pomdp::finite::{JointOutcome, Transition};
use crate::rng::Stream;

/// States in index order, and the index of each.
#[derive(Debug, Clone)]
pub(crate) struct StateIndex<S> {
    states: Vec<S>,
    index: AHashMap<S, u32>,
}

impl<S: Clone + Eq + Hash> StateIndex<S> {
    /// The distinct states of `states`, in order of first appearance.
    pub(crate) fn new(states: impl IntoIterator<Item = S>) -> Self {
        let mut list = Vec::new();
        let mut index = AHashMap::new();
        for s in states {
            if !index.contains_key(&s) {
                index.insert(s.clone(), crate::cast::id32(list.len()));
                list.push(s);
            }
        }
        StateIndex {
            states: list,
            index,
        }
    }

    /// The index of `s`, if it is one of the states.
    #[inline]
    pub(crate) fn get(&self, s: &S) -> Option<usize> {
        self.index.get(s).map(|i| *i as usize)
    }

    /// Whether `s` is one of the states.
    #[inline]
    pub(crate) fn contains(&self, s: &S) -> bool {
        self.index.contains_key(s)
    }
}

impl<S> StateIndex<S> {
    /// The states, in index order.
    #[inline]
    pub(crate) fn states(&self) -> &[S] {
        &self.states
    }

    /// How many states there are.
    #[inline]
    pub(crate) fn len(&self) -> usize {
        self.states.len()
    }
}

/// One stored outcome of a row: (successor, observation), its probability, the cumulative
/// probability up to and including it (∞ for a row's last, so that rounding never lets a draw
/// fall off the end), the reward, and whether it ends the episode.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct RowOutcome<S, Z> {
    pub(crate) next: S,
    pub(crate) obs: Z,
    pub(crate) prob: f64,
    pub(crate) cum: f64,
    pub(crate) reward: f64,
    pub(crate) terminal: bool,
}

/// Outcome rows: row `r` is `outcomes[offsets[r]..offsets[r + 1]]`.
#[derive(Debug, Clone)]
pub(crate) struct Rows<S, Z> {
    offsets: Vec<u32>,
    outcomes: Vec<RowOutcome<S, Z>>,
    /// The cumulative probability of the row being pushed.
    open_cum: f64,
}

impl<S, Z> Default for Rows<S, Z> {
    fn default() -> Self {
        Rows {
            offsets: vec![0],
            outcomes: Vec::new(),
            open_cum: 0.0,
        }
    }
}

impl<S, Z> Rows<S, Z> {
    /// Adds an outcome to the row being pushed.
    #[inline]
    pub(crate) fn push(&mut self, next: S, obs: Z, prob: f64, reward: f64, terminal: bool) {
        self.open_cum += prob;
        self.outcomes.push(RowOutcome {
            next,
            obs,
            prob,
            cum: self.open_cum,
            reward,
            terminal,
        });
    }

    /// Closes the row being pushed (it may be empty): its last outcome closes the
    /// distribution.
    pub(crate) fn close_row(&mut self) {
        let start = *self.offsets.last().unwrap_or(&0) as usize;
        if let Some(last) = self.outcomes[start..].last_mut() {
            last.cum = f64::INFINITY;
        }
        self.offsets.push(crate::cast::id32(self.outcomes.len()));
        self.open_cum = 0.0;
    }

    /// How many rows are closed.
    #[inline]
    pub(crate) fn len(&self) -> usize {
        self.offsets.len() - 1
    }

    /// The first outcome of the first row that has one.
    #[inline]
    pub(crate) fn first(&self) -> Option<&RowOutcome<S, Z>> {
        self.outcomes.first()
    }

    /// How many outcomes the rows hold in all.
    #[inline]
    pub(crate) fn outcome_count(&self) -> usize {
        self.outcomes.len()
    }

    /// Row `r`.
    #[inline]
    pub(crate) fn row(&self, r: usize) -> &[RowOutcome<S, Z>] {
        &self.outcomes[self.offsets[r] as usize..self.offsets[r + 1] as usize]
    }

    /// Draws an outcome of row `r` with one uniform of `rng`; `None` for an empty row, which
    /// draws nothing.
    #[inline]
    pub(crate) fn draw(&self, r: usize, rng: &mut Stream) -> Option<&RowOutcome<S, Z>> {
        let row = self.row(r);
        if row.is_empty() {
            return None;
        }
        let u = rng.random::<f64>();
        Some(
            row.iter()
                .find(|o| u < o.cum)
                .unwrap_or(&row[row.len() - 1]),
        )
    }
}

impl<S: Clone + Eq, Z: Copy + Eq> Rows<S, Z> {
    /// Row `r` summed over the observation, appended to `out`: one transition per run of
    /// adjacent outcomes with the same successor (rows sorted by successor have one per
    /// successor; a successor met again later gets another), with the mean reward, each
    /// successor as `state(next)`. A successor is terminal in every outcome or in none (the
    /// table's builder and the causal compiler ensure it).
    pub(crate) fn transitions_map<T>(
        &self,
        r: usize,
        state: impl Fn(&S) -> T,
        out: &mut Vec<Transition<T>>,
    ) {
        let row = self.row(r);
        let mut k = 0;
        while k < row.len() {
            let mut j = k + 1;
            while j < row.len() && row[j].next == row[k].next {
                j += 1;
            }
            let (prob, reward) = if j - k == 1 {
                (row[k].prob, row[k].reward)
            } else {
                let p: f64 = row[k..j].iter().map(|o| o.prob).sum();
                let pr: f64 = row[k..j].iter().map(|o| o.prob * o.reward).sum();
                (p, pr / p)
            };
            out.push(Transition {
                next: state(&row[k].next),
                prob,
                reward,
                terminal: row[k].terminal,
            });
            k = j;
        }
    }

    /// P(obs | next) within row `r`: P(next, obs) / P(next), 0 when `next` has no outcome.
    pub(crate) fn obs_given_next(&self, r: usize, next: &S, obs: &Z) -> f64 {
        let mut p_next = 0.0;
        let mut p_joint = 0.0;
        for o in self.row(r).iter().filter(|o| o.next == *next) {
            p_next += o.prob;
            if o.obs == *obs {
                p_joint += o.prob;
            }
        }
        if p_next > 0.0 { p_joint / p_next } else { 0.0 }
    }

    /// Row `r`'s joint outcomes, appended to `out`.
    pub(crate) fn joint_into(&self, r: usize, out: &mut Vec<JointOutcome<S, Z>>) {
        out.extend(self.row(r).iter().map(|o| JointOutcome {
            next: o.next.clone(),
            obs: o.obs,
            prob: o.prob,
            reward: o.reward,
            terminal: o.terminal,
        }));
    }
}

#[cfg(test)]
mod tests {
    use super::Rows;
    use crate::pomdp::Transition;
    use crate::rng::stream;

    #[test]
    fn rows_draw_sum_and_condition_as_their_outcomes_say() {
        let mut rows: Rows<u8, bool> = Rows::default();
        // Row 0: successor 1 twice (two observations), then 2; row 1 empty; row 2 one outcome.
        rows.push(1, true, 0.2, 1.0, false);
        rows.push(1, false, 0.3, 3.0, false);
        rows.push(2, true, 0.5, -1.0, true);
        rows.close_row();
        rows.close_row();
        rows.push(0, false, 1.0, 0.0, false);
        rows.close_row();
        assert_eq!(rows.len(), 3);
        assert!(rows.row(1).is_empty());
        assert!(rows.draw(1, &mut stream(1, 0, 0)).is_none());
        assert_eq!(rows.row(0)[2].cum, f64::INFINITY);
        let mut t = Vec::new();
        rows.transitions_map(0, Clone::clone, &mut t);
        let mean = (0.2 * 1.0 + 0.3 * 3.0) / 0.5;
        assert_eq!(
            t,
            vec![
                Transition {
                    next: 1,
                    prob: 0.5,
                    reward: mean,
                    terminal: false
                },
                Transition {
                    next: 2,
                    prob: 0.5,
                    reward: -1.0,
                    terminal: true
                },
            ]
        );
        assert!((rows.obs_given_next(0, &1, &true) - 0.4).abs() < 1e-15);
        assert_eq!(rows.obs_given_next(0, &0, &true), 0.0);
        // Draws follow the row's probabilities: within 4 standard errors over 20,000 draws.
        let n = 20_000;
        let ones = (0..n)
            .filter(|&i| rows.draw(0, &mut stream(2, i, 0)).unwrap().next == 1)
            .count();
        let se = (0.5f64 * 0.5 / n as f64).sqrt();
        assert!((ones as f64 / n as f64 - 0.5).abs() < 4.0 * se, "{ones}");
    }
}
