//! Φ, the standard normal distribution function, for any [`Real`]: the arithmetic of
//! [`normal_cdf`](super::normal_cdf) written over `R`, so that a gradient flows through it
//! (the default of [`Real::normal_cdf`]; `f64` and the learner's `Var` override it with a
//! direct evaluation).

use super::Real;

/// Φ(x) = ½ erfc(−x / √2).
pub(super) fn normal_cdf_of<R: Real>(x: R) -> R {
    erfc_of(x / -std::f64::consts::SQRT_2) * 0.5
}

/// erfc over `R`, with the branches of [`erfc`](super::erfc) taken on the plain value.
fn erfc_of<R: Real>(x: R) -> R {
    let xf = x.to_f64();
    if xf.is_nan() {
        return R::from_f64(f64::NAN);
    }
    if xf < 0.0 {
        return -erfc_of(-x) + 2.0;
    }
    if xf < 2.0 {
        return -erf_series_of(x) + 1.0;
    }
    if xf > 27.3 {
        return R::zero();
    }
    // The continued fraction of `erfc`, by Lentz; a guard against division by zero replaces a
    // term by a constant (it never triggers for x ≥ 2).
    let tiny = 1e-300;
    let guard = |v: R| {
        if v.to_f64().abs() < tiny {
            R::from_f64(tiny)
        } else {
            v
        }
    };
    let mut f = x;
    let mut c = x;
    let mut d = R::zero();
    for n in 1..200 {
        let a = f64::from(n) / 2.0;
        d = guard(x + d * a);
        c = guard(x + (R::one() / c) * a);
        d = R::one() / d;
        let delta = c * d;
        f *= delta;
        if (delta.to_f64() - 1.0).abs() < 1e-16 {
            break;
        }
    }
    (-(x * x)).exp() / (f * std::f64::consts::PI.sqrt())
}

/// The series of [`erf`](super::erf) for |x| < 2, over `R`.
fn erf_series_of<R: Real>(x: R) -> R {
    let x2 = x * x;
    let mut term = x;
    let mut sum = x;
    for n in 1..100 {
        term = term * x2 * (2.0 / f64::from(2 * n + 1));
        sum += term;
        if term.to_f64().abs() < 1e-17 * sum.to_f64().abs() {
            break;
        }
    }
    (-x2).exp() * sum * (2.0 / std::f64::consts::PI.sqrt())
}

#[cfg(test)]
mod tests {
    use super::normal_cdf_of;
    use crate::real::normal_cdf;

    #[test]
    fn the_generic_cdf_is_the_plain_one() {
        for i in -400..=400 {
            let x = f64::from(i) / 10.0;
            let (g, p) = (normal_cdf_of(x), normal_cdf(x));
            // The same arithmetic up to rounding (a few ulps; subnormal values keep fewer bits).
            assert!(
                (g - p).abs() <= 1e-13 * p + 1e-315,
                "Φ({x}): {g:e} vs {p:e}"
            );
        }
        assert!(normal_cdf_of(f64::NAN).is_nan());
    }
}
