//! The memory a query may take: an estimate checked before it is allocated.

use crate::effects::Addr;
use crate::error::{Error, Result};
use crate::value::Value;

/// The default memory limit of a query (2 GiB), far above what a realistic query records.
pub const DEFAULT_QUERY_MEMORY: usize = 2 << 30;

/// The bytes one recorded site visit takes.
pub(crate) const RECORD_BYTES: usize = std::mem::size_of::<(Addr, Value)>();

/// [`Error::MemoryLimit`] when `bytes` exceeds `limit`.
#[inline]
pub(crate) fn check_memory(
    what: &'static str,
    bytes: f64,
    limit: usize,
    hint: &'static str,
) -> Result<()> {
    if bytes > limit as f64 {
        return Err(Error::MemoryLimit {
            what,
            bytes,
            limit,
            hint,
        });
    }
    Ok(())
}
