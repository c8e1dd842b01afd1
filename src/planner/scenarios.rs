//! The scenarios' random streams: scenario `i` at depth `d` steps with
//! [`stream`](crate::rng::stream)`(seed, i, d)`, in the tree and in rollouts alike (the
//! determinisation of DESPOT).
//!
//! The C++ code draws a K × D table of random numbers before each search. Here a search keeps
//! a table of the streams of its first depths, at most [`TABLE_BYTES`] (the paper's K = 500,
//! D = 90 takes 1.4 MB, and every depth is in the table), and derives deeper ones when they are
//! used from a per-scenario seed prefix. A table pays for itself: DESPOT's first rollout
//! already steps every scenario to depth D, and the trials then reuse each stream many times,
//! and copying one from the table is cheaper than deriving it (`docs/performance.md`).

use rand::SeedableRng;

use crate::rng::{Stream, derive_seed_from_prefix, seed_prefix};

/// The most memory the table of one search's streams takes (16 MiB); deeper streams are
/// derived when used.
pub(super) const TABLE_BYTES: usize = 16 << 20;

/// The streams of one search's scenarios.
#[derive(Debug, Clone, Default)]
pub(crate) struct ScenarioStreams {
    seed: u64,
    /// `seed_prefix(seed, i)` for each scenario `i`.
    prefixes: Vec<u64>,
    /// The depths in the table.
    table_depth: usize,
    /// `stream(seed, i, d)` at `d · K + i`: depth-major, because a search steps many
    /// scenarios at one depth (an expansion, a rollout step), and these are then close
    /// together (K = 500 streams take 16 kB, within the L1 cache).
    table: Vec<Aligned>,
}

/// A stream on its own half of a cache line (a 32-byte state 32-byte aligned never straddles
/// two lines).
#[derive(Debug, Clone)]
#[repr(align(32))]
struct Aligned(Stream);

impl ScenarioStreams {
    /// The depths of `k` scenarios searched to `depth` that the table holds.
    fn table_depth(k: usize, depth: usize) -> usize {
        let per_depth = k.max(1).saturating_mul(std::mem::size_of::<Stream>());
        depth.min(TABLE_BYTES / per_depth)
    }

    /// The bytes a search of `k` scenarios to depth `depth` sets aside for its streams.
    pub(crate) fn bytes(k: usize, depth: usize) -> f64 {
        let table = Self::table_depth(k, depth) * std::mem::size_of::<Stream>();
        k as f64 * (std::mem::size_of::<u64>() + table) as f64
    }

    /// Forgets the last search's streams and builds those of scenarios `0..k` of `seed`.
    pub(crate) fn prepare(&mut self, seed: u64, k: usize, depth: usize) {
        self.seed = seed;
        self.prefixes.clear();
        self.prefixes
            .extend((0..k as u64).map(|i| seed_prefix(seed, i)));
        self.table_depth = Self::table_depth(k, depth);
        self.table.clear();
        let prefixes = &self.prefixes;
        self.table
            .extend((0..self.table_depth as u64).flat_map(|d| {
                prefixes
                    .iter()
                    .map(move |&p| Aligned(Stream::seed_from_u64(derive_seed_from_prefix(p, d))))
            }));
    }

    /// The stream of `scenario` at `depth`: `stream(seed, scenario, depth)`. Inlined into the
    /// planner's loops (a copy from the table); streams past the table are derived out of line.
    #[inline(always)]
    pub(crate) fn get(&self, scenario: u32, depth: usize) -> Stream {
        let i = scenario as usize;
        let k = self.prefixes.len();
        if depth < self.table_depth && i < k {
            // depth · k + i < table_depth · k, the table's length.
            return self.table[depth * k + i].0.clone();
        }
        self.derive(scenario, depth)
    }

    /// A stream past the table, derived from the scenario's prefix.
    #[inline(never)]
    fn derive(&self, scenario: u32, depth: usize) -> Stream {
        let i = scenario as usize;
        let prefix = match self.prefixes.get(i) {
            Some(p) => *p,
            None => seed_prefix(self.seed, u64::from(scenario)),
        };
        Stream::seed_from_u64(derive_seed_from_prefix(prefix, depth as u64))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::stream;
    use rand::Rng;

    #[test]
    fn scenario_streams_are_the_global_ones() {
        // Scenarios 0..3 prepared to depth 70, then scenarios and depths past those.
        let mut s = ScenarioStreams::default();
        s.prepare(42, 3, 70);
        for i in 0..5u32 {
            for d in [0usize, 1, 31, 69, 70, 89, 1 << 40] {
                let want = stream(42, u64::from(i), d as u64).next_u64();
                assert_eq!(s.get(i, d).next_u64(), want, "scenario {i}, depth {d}");
            }
        }
        s.prepare(43, 3, 70);
        assert_eq!(s.get(1, 5).next_u64(), stream(43, 1, 5).next_u64());
    }

    #[test]
    fn the_table_stays_within_its_bytes() {
        // K = 500 000 scenarios: 1 depth in the table (16 MB), the rest derived.
        assert_eq!(ScenarioStreams::table_depth(500_000, 90), 1);
        assert_eq!(ScenarioStreams::table_depth(500, 90), 90);
        assert_eq!(ScenarioStreams::table_depth(500, 100_000), 1048);
        assert!(ScenarioStreams::bytes(500, 10_000_000) <= (TABLE_BYTES + 500 * 8) as f64);
        let mut s = ScenarioStreams::default();
        s.prepare(1, 3_000_000, 90);
        assert!(s.table.len() * std::mem::size_of::<Stream>() <= TABLE_BYTES);
        assert_eq!(
            s.get(2_999_999, 89).next_u64(),
            stream(1, 2_999_999, 89).next_u64()
        );
    }
}
