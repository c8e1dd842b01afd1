//! The crate's narrowing integer conversions, each with the reason it cannot lose a value.
//! Everything else converts with `From`/`TryFrom`.

/// An index into an in-memory table (planner trees, particle and transition tables, the
/// learner's tape) as `u32`. Such a table never holds 2³² entries: at 8 bytes or more an
/// entry that would be over 32 GiB, beyond the memory limits the planners and queries check
/// (and the tape checks its own, `learn::tape::MAX_NODES`). The check stays in release builds
/// (one compare, never taken): a table past it would otherwise alias entries silently.
#[inline(always)]
#[allow(clippy::cast_possible_truncation)]
pub(crate) fn id32(n: usize) -> u32 {
    // u32::MAX itself is the tables' "none" sentinel.
    if n >= u32::MAX as usize {
        past_u32(n);
    }
    n as u32
}

#[cold]
#[inline(never)]
fn past_u32(n: usize) -> ! {
    panic!(
        "internal limit: table index {n} past u32 (a table of over 4 billion entries); please \
         report this with the model and settings that reached it"
    )
}

/// A `powi` exponent: a depth or digit count, at most the planners' depth limit
/// (`planner::MAX_DEPTH`, 10⁷), far below `i32::MAX`.
#[inline(always)]
#[allow(clippy::cast_possible_truncation, clippy::cast_possible_wrap)]
pub(crate) fn exponent(n: usize) -> i32 {
    debug_assert!(i32::try_from(n).is_ok(), "exponent {n} past i32");
    n as i32
}

/// The length of a site index: at most three components (the macro refuses more).
#[inline(always)]
#[allow(clippy::cast_possible_truncation)]
pub(crate) fn small_u8(n: usize) -> u8 {
    debug_assert!(n <= 3, "a site index has at most three components");
    n as u8
}
