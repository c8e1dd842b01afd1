//! The forward algorithm over a log, and its adjoint: the log-likelihood of each distinct
//! episode with the hidden state summed out step by step, and ∂ log L / ∂ w for every
//! transition weight w it used.
//!
//! A step's weights come from [`StepTables`](super::tables::StepTables): from a state s and a
//! logged step e, the successors s′ with w(s, e, s′) = P(s′, e | s), the step's evidence (the
//! action, the reading, the reward, the seen sites) and every other site summed out. With
//! α̂ₜ the normalised forward belief and cₜ its normaliser,
//!
//! α̂ₜ₊₁(s′) = Σₛ α̂ₜ(s) w(s, eₜ, s′) / cₜ,  log L = Σₜ log cₜ,
//!
//! and, backwards from β̂_T = 1, β̂ₜ(s) = Σ_{s′} w(s, eₜ, s′) β̂ₜ₊₁(s′) / cₜ and
//! ∂ log L / ∂ log w(s, eₜ, s′) = α̂ₜ(s) w β̂ₜ₊₁(s′) / cₜ (Baum–Welch's expected counts). Each
//! table's weights are held divided by e^(its largest log-weight), and each step's by the
//! largest of those, so a sharp sensor's densities neither underflow nor overflow. The cost is
//! linear in the steps; the score alone keeps one belief, the gradient one belief per step
//! (plain floats, not a tape).

use crate::error::Result;

/// What the forward pass needs of the step tables: the weights from a state under a logged
/// step, built on demand.
pub(crate) trait Weights {
    /// The table from state `s` under distinct step `step`: its index.
    fn table(&mut self, s: u32, step: u32) -> Result<u32>;
    /// Table `t`'s successors, their weights divided by e^shift, and the shift (the table's
    /// largest log-weight: a sharp sensor's densities neither underflow nor overflow).
    fn entries(&self, t: u32) -> (&[u32], &[f64], f64);
    /// Adds `g` to the adjoint of the log-weight of entry `j` of table `t`.
    fn add_adjoint(&mut self, t: u32, j: usize, g: f64);
    /// The number of states interned so far.
    fn states(&self) -> usize;
}

/// Why an episode has probability zero: the step at which its belief emptied.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Impossible {
    pub(crate) step: usize,
}

/// The forward pass's buffers, reused across episodes.
#[derive(Default)]
pub(crate) struct Forward {
    /// Per step of the episode: where its entries start in `trail`.
    starts: Vec<usize>,
    /// The belief's states at each step, their α̂ and the table used from them.
    trail: Vec<(u32, f64, u32)>,
    /// The normalisers: cₜ = c′ₜ e^Mₜ, as (c′ₜ, Mₜ), Mₜ the step's largest table shift.
    norms: Vec<(f64, f64)>,
    /// A dense accumulator by state, and the states touched.
    acc: Vec<f64>,
    touched: Vec<u32>,
    /// β̂ₜ₊₁ and β̂ₜ by state.
    beta_next: Vec<f64>,
    beta: Vec<f64>,
    /// The current belief (kept for its memory between episodes).
    belief: Vec<(u32, f64)>,
}

impl Forward {
    /// The log-likelihood of the episode whose distinct steps are `steps`, from the belief
    /// `start` (state ids and probabilities summing to one); `Ok(Err(..))` names the step
    /// at which it became impossible. With `count`, the adjoints of the weights it used are
    /// increased by `count` × ∂ log L / ∂ w.
    pub(crate) fn run<W: Weights>(
        &mut self,
        w: &mut W,
        start: &[(u32, f64)],
        steps: &[u32],
        count: Option<f64>,
    ) -> Result<std::result::Result<f64, Impossible>> {
        debug_assert!(!steps.is_empty(), "logged episodes have steps");
        self.starts.clear();
        self.trail.clear();
        self.norms.clear();
        let mut ll = 0.0;
        let mut belief = std::mem::take(&mut self.belief);
        belief.clear();
        belief.extend_from_slice(start);
        let out = self.steps(w, &mut belief, steps, count, &mut ll);
        self.belief = belief;
        out.map(|r| r.map(|()| ll))
    }

    /// The steps of [`run`](Self::run) from `belief`, adding to `ll`.
    fn steps<W: Weights>(
        &mut self,
        w: &mut W,
        belief: &mut Vec<(u32, f64)>,
        steps: &[u32],
        count: Option<f64>,
        ll: &mut f64,
    ) -> Result<std::result::Result<(), Impossible>> {
        for (t, &e) in steps.iter().enumerate() {
            let first = self.trail.len();
            self.starts.push(first);
            for &(s, a) in belief.iter() {
                let table = w.table(s, e)?;
                self.trail.push((s, a, table));
            }
            let n = w.states();
            if self.acc.len() < n {
                self.acc.resize(n, 0.0);
            }
            let m = self.trail[first..]
                .iter()
                .map(|e| w.entries(e.2).2)
                .fold(f64::NEG_INFINITY, f64::max);
            self.touched.clear();
            for &(_, a, table) in &self.trail[first..] {
                let (next, weight, shift) = w.entries(table);
                let scale = a * (shift - m).exp();
                for (s2, x) in next.iter().zip(weight) {
                    let add = scale * x;
                    // A contribution that underflows to 0 touches nothing: a successor is
                    // listed once, when its first positive mass arrives.
                    if add <= 0.0 {
                        continue;
                    }
                    let slot = &mut self.acc[*s2 as usize];
                    if *slot == 0.0 {
                        self.touched.push(*s2);
                    }
                    *slot += add;
                }
            }
            let c: f64 = self.touched.iter().map(|s| self.acc[*s as usize]).sum();
            if !(c > 0.0 && c.is_finite() && m.is_finite()) {
                for s in &self.touched {
                    self.acc[*s as usize] = 0.0;
                }
                return Ok(Err(Impossible { step: t }));
            }
            *ll += c.ln() + m;
            if count.is_none() {
                // Scoring alone keeps no history: one belief whatever the episode's length.
                self.trail.clear();
                self.starts.clear();
            } else {
                self.norms.push((c, m));
            }
            belief.clear();
            for s in &self.touched {
                let slot = &mut self.acc[*s as usize];
                if *slot > 0.0 {
                    belief.push((*s, *slot / c));
                }
                *slot = 0.0;
            }
        }
        if let Some(count) = count {
            self.backward(w, belief, count);
        }
        Ok(Ok(()))
    }

    /// The backward pass: from β̂ = 1 on the final belief, the adjoints of every weight used.
    fn backward<W: Weights>(&mut self, w: &mut W, last: &[(u32, f64)], count: f64) {
        // Both buffers are all zeros between calls: only their length may need to grow.
        let n = w.states();
        if self.beta.len() < n {
            self.beta.resize(n, 0.0);
            self.beta_next.resize(n, 0.0);
        }
        for (s, _) in last {
            self.beta_next[*s as usize] = 1.0;
        }
        let steps = self.starts.len();
        for t in (0..steps).rev() {
            let end = if t + 1 < steps {
                self.starts[t + 1]
            } else {
                self.trail.len()
            };
            let (c, m) = self.norms[t];
            for i in self.starts[t]..end {
                let (s, a, table) = self.trail[i];
                let (next, weight, shift) = w.entries(table);
                let scale = (shift - m).exp() / c;
                let mut b = 0.0;
                let mut grads: smallvec::SmallVec<[(usize, f64); 16]> = smallvec::SmallVec::new();
                for (j, (s2, x)) in next.iter().zip(weight).enumerate() {
                    // ∂ log L / ∂ log w = w ∂ log L / ∂ w = α̂ w β̂′ / c.
                    let bn = self.beta_next[*s2 as usize];
                    let term = x * scale * bn;
                    grads.push((j, a * term));
                    b += term;
                }
                for (j, g) in grads {
                    w.add_adjoint(table, j, count * g);
                }
                self.beta[s as usize] = b;
            }
            // β̂ₜ becomes the next step's β̂ₜ₊₁: clear the old one where it was set.
            if t + 1 < steps {
                let upper = if t + 2 < steps {
                    self.starts[t + 2]
                } else {
                    self.trail.len()
                };
                for i in self.starts[t + 1]..upper {
                    self.beta_next[self.trail[i].0 as usize] = 0.0;
                }
            } else {
                for (s, _) in last {
                    self.beta_next[*s as usize] = 0.0;
                }
            }
            std::mem::swap(&mut self.beta, &mut self.beta_next);
        }
        let first = self.starts.get(1).copied().unwrap_or(self.trail.len());
        for i in 0..first {
            self.beta_next[self.trail[i].0 as usize] = 0.0;
        }
    }
}
