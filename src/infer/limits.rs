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

/// One run's records, `start..end` of the query's record list, as the `u32` range the results
/// store; [`Error::MemoryLimit`] past 2³² − 1 records (a limit raised that far).
#[inline]
pub(crate) fn record_range(start: usize, end: usize) -> Result<(u32, u32)> {
    match (u32::try_from(start), u32::try_from(end)) {
        (Ok(a), Ok(b)) => Ok((a, b)),
        _ => Err(Error::MemoryLimit {
            what: "the records of a query",
            bytes: (end * RECORD_BYTES) as f64,
            limit: u32::MAX as usize * RECORD_BYTES,
            hint: "a query keeps at most 2^32 − 1 site records: record fewer sites \
                   (Record::Only or Record::Nothing)",
        }),
    }
}
