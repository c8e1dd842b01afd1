//! Grouping particles by observation without allocating per call.

use std::hash::Hash;

use ahash::AHashMap;

/// Above this many distinct observations, lookups switch from a linear scan to a hash map.
const LINEAR_LIMIT: usize = 8;

/// Reusable scratch for grouping indices by a key, groups in order of first appearance.
#[derive(Debug, Clone)]
pub(crate) struct Grouper<O> {
    distinct: Vec<O>,
    /// Key → group, for many distinct keys (groups keep first-appearance order whatever the
    /// map's hashing, so its per-process seed never shows in a result).
    map: AHashMap<O, u32>,
    group_of: Vec<u32>,
    starts: Vec<u32>,
    /// Indices into the grouped slice, group by group.
    pub order: Vec<u32>,
}

impl<O> Default for Grouper<O> {
    fn default() -> Self {
        Self {
            distinct: Vec::new(),
            map: AHashMap::new(),
            group_of: Vec::new(),
            starts: Vec::new(),
            order: Vec::new(),
        }
    }
}

impl<O: Copy + Eq + Hash> Grouper<O> {
    /// Groups `keys`; afterwards group `g` is `order[start(g)..start(g + 1)]` with key `key(g)`.
    #[inline]
    pub(super) fn group(&mut self, keys: &[O]) {
        self.distinct.clear();
        if !self.map.is_empty() {
            self.map.clear();
        }
        self.group_of.clear();
        // (One key throughout, the common case, never comes here: `ParticleStepper` moves
        // such particles as one group without grouping.)
        for &k in keys {
            let g = if self.distinct.len() <= LINEAR_LIMIT {
                match self.distinct.iter().position(|d| *d == k) {
                    Some(g) => crate::cast::id32(g),
                    None => {
                        self.distinct.push(k);
                        if self.distinct.len() > LINEAR_LIMIT {
                            for (i, d) in self.distinct.iter().enumerate() {
                                self.map.insert(*d, crate::cast::id32(i));
                            }
                        }
                        crate::cast::id32(self.distinct.len() - 1)
                    }
                }
            } else {
                let next = crate::cast::id32(self.distinct.len());
                let g = *self.map.entry(k).or_insert(next);
                if g == next {
                    self.distinct.push(k);
                }
                g
            };
            self.group_of.push(g);
        }
        let n = self.distinct.len();
        self.starts.clear();
        self.starts.resize(n + 1, 0);
        for &g in &self.group_of {
            self.starts[g as usize + 1] += 1;
        }
        for g in 0..n {
            self.starts[g + 1] += self.starts[g];
        }
        self.order.clear();
        self.order.resize(keys.len(), 0);
        // Fill using `starts[g]` as a cursor, then restore.
        for (i, &g) in self.group_of.iter().enumerate() {
            let c = &mut self.starts[g as usize];
            self.order[*c as usize] = crate::cast::id32(i);
            *c += 1;
        }
        for g in (1..=n).rev() {
            self.starts[g] = self.starts[g - 1];
        }
        self.starts[0] = 0;
    }

    /// The number of groups.
    pub(super) fn len(&self) -> usize {
        self.distinct.len()
    }

    /// Group `g`'s key.
    pub(super) fn key(&self, g: usize) -> O {
        self.distinct[g]
    }

    /// Group `g`'s indices.
    pub(super) fn members(&self, g: usize) -> &[u32] {
        &self.order[self.starts[g] as usize..self.starts[g + 1] as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_in_first_appearance_order() {
        let mut g = Grouper::default();
        g.group(&[3, 1, 3, 2, 1]);
        assert_eq!(g.len(), 3);
        assert_eq!((g.key(0), g.members(0)), (3, &[0, 2][..]));
        assert_eq!((g.key(1), g.members(1)), (1, &[1, 4][..]));
        assert_eq!((g.key(2), g.members(2)), (2, &[3][..]));
        let many: Vec<u32> = (0..40).map(|i| i % 20).collect();
        g.group(&many);
        assert_eq!(g.len(), 20);
        for k in 0..20 {
            assert_eq!(g.members(k), &[k as u32, k as u32 + 20][..]);
        }
    }
}
