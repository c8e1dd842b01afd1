//! Bijections from an unconstrained space ℝᵈ onto a distribution's support, so a learner can
//! take unconstrained gradient steps.
//!
//! | support | unconstrained | map |
//! |---|---|---|
//! | ℝ | ℝ | identity |
//! | (0, ∞) | ℝ | exp |
//! | (a, b) | ℝ | a + (b − a)·σ(u) |
//! | simplex of k | ℝᵏ⁻¹ | softmax of (u₁, …, uₖ₋₁, 0) |
//! | ℝᵏ | ℝᵏ | identity |
//!
//! The simplex map fixes the last logit at 0, which makes it a bijection onto the open simplex.

use smallvec::SmallVec;

use crate::dist::Support;
use crate::real::Real;

/// The dimension of the unconstrained space for `support`.
pub fn unconstrained_dim(support: Support) -> usize {
    match support {
        Support::Real | Support::Positive | Support::Interval { .. } => 1,
        Support::Simplex(k) => k.saturating_sub(1),
        Support::Vector(k) => k,
    }
}

/// Maps unconstrained coordinates onto the support.
pub fn constrain<R: Real>(support: Support, u: &[R]) -> SmallVec<[R; 8]> {
    let mut out = SmallVec::new();
    match support {
        Support::Real => out.push(u[0]),
        Support::Vector(_) => out.extend_from_slice(u),
        Support::Positive => out.push(u[0].exp()),
        Support::Interval { low, high } => {
            let s = R::one() / ((-u[0]).exp() + 1.0);
            out.push(s * (high - low) + low);
        }
        Support::Simplex(_) => {
            // Shift by the largest logit (a constant: the softmax is invariant to it).
            let m = u.iter().map(|x| x.to_f64()).fold(0.0, f64::max);
            let last = R::from_f64((-m).exp());
            let mut total = last;
            for x in u {
                let e = (*x - m).exp();
                total += e;
                out.push(e);
            }
            out.push(last);
            for x in &mut out {
                *x = *x / total;
            }
        }
    }
    out
}

/// Maps a point of the support back to unconstrained coordinates (boundary points are pulled
/// inside by 1e-12 so the result is finite).
pub fn unconstrain(support: Support, x: &[f64]) -> SmallVec<[f64; 8]> {
    const EPS: f64 = 1e-12;
    let mut out = SmallVec::new();
    match support {
        Support::Real => out.push(x[0]),
        Support::Vector(_) => out.extend_from_slice(x),
        Support::Positive => out.push(x[0].max(EPS).ln()),
        Support::Interval { low, high } => {
            let t = ((x[0] - low) / (high - low)).clamp(EPS, 1.0 - EPS);
            out.push((t / (1.0 - t)).ln());
        }
        Support::Simplex(k) => {
            let last = x[k - 1].max(EPS);
            for xi in &x[..k - 1] {
                out.push((xi.max(EPS) / last).ln());
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips() {
        let cases: [(Support, &[f64]); 4] = [
            (Support::Real, &[-3.5]),
            (Support::Positive, &[0.25]),
            (
                Support::Interval {
                    low: -1.0,
                    high: 3.0,
                },
                &[2.0],
            ),
            (Support::Simplex(4), &[0.1, 0.2, 0.3, 0.4]),
        ];
        for (s, x) in cases {
            let u = unconstrain(s, x);
            assert_eq!(u.len(), unconstrained_dim(s));
            let back = constrain::<f64>(s, &u);
            for (a, b) in back.iter().zip(x) {
                assert!((a - b).abs() < 1e-12, "{s:?}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn the_simplex_map_is_stable_for_large_logits() {
        let p = constrain::<f64>(Support::Simplex(3), &[800.0, 0.0]);
        assert!((p[0] - 1.0).abs() < 1e-12 && p.iter().all(|x| x.is_finite()));
        assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }
}
