//! The "greedy casino" of Bareinboim, Forney & Pearl (2015): a two-armed bandit whose payouts
//! and gamblers' choices share unobserved causes, so that acting on one's own intent carries
//! information that no interventional policy has.
//!
//! Two binary confounders, the gambler being drunk (D) and the machine blinking (B), fair coins,
//! make the gambler's natural intent I = D xor B (M1 when D = B) and set the payout rate of
//! each machine:
//!
//! | P(win \| X, D, B) | D=0, B=0 | D=0, B=1 | D=1, B=0 | D=1, B=1 |
//! |---|---|---|---|---|
//! | X = M1 | 0.10 | 0.50 | 0.40 | 0.20 |
//! | X = M2 | 0.50 | 0.10 | 0.20 | 0.40 |
//!
//! Playing one's intent wins 15% of the time; either machine under randomisation (`do(X)`)
//! wins 30%; choosing by the counterfactual E[Y_x | I = i], which here means playing the
//! machine one did *not* intend, wins 45% (a margin of 0.15 over the best interventional
//! policy).

use crate::dist::{Bernoulli, Delta};
use crate::error::Result;
use crate::infer::{CounterfactualExt, Infer};
use crate::value::SiteValue;
use crate::{Category, model};

use crate::effects::{AddrKey, Assignment, ModelExt};

/// A slot machine.
#[derive(Category, Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Machine {
    /// The first machine.
    M1,
    /// The second machine.
    M2,
}

/// The casino's payout rates: `rates[x][2·d + b]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Casino {
    /// P(win | X = x, D = d, B = b).
    pub rates: [[f64; 4]; 2],
}

impl Default for Casino {
    fn default() -> Self {
        Casino {
            rates: [[0.10, 0.50, 0.40, 0.20], [0.50, 0.10, 0.20, 0.40]],
        }
    }
}

impl Casino {
    /// P(win | X = x, D, B).
    pub fn rate(&self, x: Machine, drunk: bool, blinking: bool) -> f64 {
        self.rates[x as usize][2 * usize::from(drunk) + usize::from(blinking)]
    }
}

/// One play: the confounders, the gambler's intent, the machine played (the intent, unless
/// intervened on) and whether it paid out.
#[model]
pub fn greedy_casino(casino: &Casino) -> bool {
    let drunk = sample!(Bernoulli::new(0.5)?);
    let blinking = sample!(Bernoulli::new(0.5)?);
    let intent = sample!(Delta::new(if drunk ^ blinking {
        Machine::M2
    } else {
        Machine::M1
    }));
    let x = sample!(Delta::new(intent));
    let win = sample!(Bernoulli::new(casino.rate(x, drunk, blinking))?);
    win
}

fn one(site: &str, v: impl SiteValue) -> Result<Assignment> {
    let mut a = Assignment::new();
    a.insert(AddrKey::parse(site)?, v.to_value());
    Ok(a)
}

/// The exact expected payouts of three policies: playing one's intent (observational), the
/// best fixed machine under `do(X)` (interventional), and the best machine for each intent by
/// the counterfactual E[Y_x | I = i] (counterfactual).
///
/// # Errors
/// Only if enumeration fails (it does not for valid rates).
pub fn policy_values(casino: &Casino) -> Result<(f64, f64, f64)> {
    let natural = greedy_casino(casino).enumerate()?.probability(|w| *w);
    let mut best_do: f64 = 0.0;
    for x in [Machine::M1, Machine::M2] {
        let v = greedy_casino(casino)
            .intervene(one("x", x)?)
            .enumerate()?
            .probability(|w| *w);
        best_do = best_do.max(v);
    }
    let mut cf = 0.0;
    for i in [Machine::M1, Machine::M2] {
        let p_i = greedy_casino(casino)
            .enumerate()?
            .site_probability("intent", i)?;
        let mut best: f64 = 0.0;
        for x in [Machine::M1, Machine::M2] {
            let v = greedy_casino(casino)
                .counterfactual(one("intent", i)?, one("x", x)?)
                .enumerate()?
                .probability(|w| *w);
            best = best.max(v);
        }
        cf += p_i * best;
    }
    Ok((natural, best_do, cf))
}
