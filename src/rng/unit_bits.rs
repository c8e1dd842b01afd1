//! A uniform draw compared as an integer. `rng.random::<f64>()` is `m · 2⁻⁵³` for the 53 top
//! bits `m = x >> 11` of one 64-bit draw `x`; a comparison of it with a fixed probability `c`
//! is the same comparison of `m` with an integer threshold, tabulated once. Samplers that
//! compare a draw with cumulative probabilities (a categorical, Tag's opponent) use these, so
//! that a draw is never made a float and the result is the float rule's for every `x`.

/// 2⁵³, the scale of a 53-bit uniform.
const TWO_53: f64 = (1u64 << 53) as f64;

/// The 53 top bits of a 64-bit draw: the integer `m` of the uniform `m · 2⁻⁵³` that
/// `random::<f64>()` makes of it.
#[inline(always)]
pub(crate) fn top_bits(x: u64) -> u64 {
    x >> 11
}

/// The `t` with `u < c` exactly when `m < t`, for `u = m · 2⁻⁵³`: `⌈c · 2⁵³⌉` (exact: the
/// scaling by a power of two and the ceiling lose nothing), 0 for a `c` no uniform is below
/// (zero, negative or NaN), saturated for a `c` past 2¹¹ (every uniform is below).
#[inline]
pub(crate) fn below_threshold(c: f64) -> u64 {
    // `as` saturates, and maps NaN to 0.
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let t = (c * TWO_53).ceil().max(0.0) as u64;
    t
}

/// The `t` with `c < u` exactly when `t < m`, for `u = m · 2⁻⁵³`: `⌊c · 2⁵³⌋`; `u64::MAX` for
/// a `c` no uniform exceeds (one or more, or NaN, which the float compare never counts), 0 for
/// a negative one (which differs from the float rule only at a draw of exactly 0).
#[inline]
pub(crate) fn above_threshold(c: f64) -> u64 {
    if c >= 1.0 || c.is_nan() {
        return u64::MAX;
    }
    // 0 ≤ c · 2⁵³ < 2⁵³ after the clamp, so it fits.
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let t = (c * TWO_53).floor().max(0.0) as u64;
    t
}

#[cfg(test)]
mod tests {
    use super::{above_threshold, below_threshold, top_bits};

    #[test]
    fn thresholds_decide_as_the_float_uniform_does() {
        let cs = [
            0.0,
            1e-17,
            0.2,
            0.3,
            0.1 + 0.2,
            0.5,
            0.8,
            1.0 - 1e-16,
            1.0,
            1.2,
            -0.1,
        ];
        let mut xs = vec![0, u64::MAX, 1 << 11, (1 << 11) - 1];
        for &c in &cs {
            for t in [below_threshold(c), above_threshold(c)] {
                for m in [t.saturating_sub(1), t, t.saturating_add(1)] {
                    if m < 1 << 53 {
                        xs.extend([m << 11, (m << 11) | 0x7ff]);
                    }
                }
            }
        }
        for &c in &cs {
            for &x in &xs {
                let u = top_bits(x) as f64 / (1u64 << 53) as f64;
                let m = top_bits(x);
                assert_eq!(m < below_threshold(c), u < c, "{c} at {x:#x}");
                if c >= 0.0 {
                    assert_eq!(above_threshold(c) < m, c < u, "{c} at {x:#x}");
                }
            }
        }
    }
}
