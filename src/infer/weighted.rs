//! What exact enumeration and importance sampling share: weighted executions with their
//! outputs and recorded site values.

use std::collections::{BTreeMap, HashMap};

use crate::dist::Distribution;
use crate::effects::addr::RepeatCheck;
use crate::effects::{Addr, AddrKey, Graph, Handler, Model, Msg, SiteInfo, VisitLog};
use crate::error::{Error, Result};
use crate::infer::{Row, Table};
use crate::real::Real;
use crate::value::{IntoValue, SiteValue, Value};

/// Which sites a runner records on every execution.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Record {
    /// None: only outputs and weights (fastest; site marginals are unavailable).
    Nothing,
    /// Every unblocked site.
    #[default]
    All,
    /// Only the sites with these names.
    Only(Vec<String>),
}

impl Record {
    /// Resolves the names against the graph: `None` records everything, `Some(sites)` only those.
    pub(crate) fn resolve(&self, graph: &'static Graph) -> Result<Option<Vec<&'static SiteInfo>>> {
        match self {
            Record::Nothing | Record::All => Ok(None),
            Record::Only(names) => names
                .iter()
                .map(|n| graph.site(n).ok_or_else(|| graph.unknown_site("record", n)))
                .collect::<Result<Vec<_>>>()
                .map(Some),
        }
    }
}

/// Runs `model` once in the query's visit flags `log` with the base runner `base`, appending
/// what it records to `records` when `recording` (only the sites in `only`, if given).
///
/// # Errors
/// The run's errors, and [`Error::DuplicateAddress`] for an address recorded twice in it.
#[inline(always)]
pub(crate) fn run_recorded<M: Model<f64>, H: Handler<f64>>(
    model: &M,
    log: VisitLog<'_>,
    base: &mut H,
    recording: bool,
    records: &mut Vec<(Addr, Value)>,
    only: Option<&[&'static SiteInfo]>,
    repeats: &mut RepeatCheck,
) -> Result<M::Output> {
    if recording {
        // Only the recorder checks repeats.
        repeats.clear();
        let start = records.len();
        let mut rec = Recorder {
            buf: records,
            start,
            only,
            repeats,
            next: base,
        };
        model.run_in(log, &mut rec)
    } else {
        model.run_in(log, base)
    }
}

/// Records the value every unblocked site gives the model, appending to a flat buffer.
pub(crate) struct Recorder<'b, H> {
    pub buf: &'b mut Vec<(Addr, Value)>,
    pub start: usize,
    pub only: Option<&'b [&'static SiteInfo]>,
    /// Cleared by the query before each run.
    pub repeats: &'b mut RepeatCheck,
    pub next: H,
}

impl<R: Real, H: Handler<R>> Handler<R> for Recorder<'_, H> {
    #[inline(always)]
    fn sample<D: Distribution<R>>(&mut self, msg: &mut Msg<'_, D, R>) -> Result<()> {
        let blocked = msg.blocked;
        self.next.sample(msg)?;
        if blocked {
            return Ok(());
        }
        if let Some(only) = self.only
            && !only.iter().any(|s| std::ptr::eq(*s, msg.addr.site))
        {
            return Ok(());
        }
        // `Msg::received` spelt out: through it, the unrecorded `importance_5000_see_up`
        // measured 139.5–140.7 µs against 130.4–134.4 (the same loop, laid out otherwise).
        let v = match (msg.intervention(), msg.value()) {
            (Some(v), _) | (None, Some(v)) => v.to_value(),
            _ => return Ok(()),
        };
        if msg.addr.site.indexed
            && self
                .repeats
                .repeats(&self.buf[self.start..], |(a, _)| *a, &msg.addr)
        {
            return Err(Error::DuplicateAddress {
                site: msg.addr.to_string(),
            });
        }
        self.buf.push((msg.addr, v));
        Ok(())
    }
}

/// Accumulates (Σw, Σw²) per key: a linear list while there are few distinct keys (the common
/// case of discrete outputs), a sorted map past that.
pub(crate) struct Tally<K> {
    few: Vec<(K, f64, f64)>,
    many: Option<BTreeMap<K, (f64, f64)>>,
}

impl<K: Ord + Clone> Tally<K> {
    const FEW: usize = 32;

    /// The tally of every (key, w), in turn.
    ///
    /// The additions are those of adding one item at a time, in the same order, so every sum
    /// is bit for bit theirs.
    // A run of equal keys is summed in registers and stored once: added to its entry item by
    // item, each addition would wait on the store of the one before. Where the key changes, the
    // next key's entry is found by comparing it with every entry, without an exit at the
    // match: the keys of a sample alternate at random, and an exit that depends on them
    // mispredicts. (A branch-free tally into four register sums was slower;
    // docs/performance.md has the figures.)
    pub(super) fn of(items: impl IntoIterator<Item = (K, f64)>) -> Self {
        let mut tally = Tally {
            few: Vec::new(),
            many: None,
        };
        let mut items = items.into_iter();
        let Some((first, w)) = items.next() else {
            return tally;
        };
        tally.few.push((first, 0.0, 0.0));
        // The current run's entry, and its sums so far.
        let mut cur = 0;
        // Added to zero, as every key's first weight is (which makes a weight of −0.0 count
        // as +0.0 for every key alike).
        let (mut s, mut s2) = (0.0 + w, 0.0 + w * w);
        for (k, w) in items.by_ref() {
            if tally.few[cur].0 == k {
                s += w;
                s2 += w * w;
                continue;
            }
            tally.few[cur].1 = s;
            tally.few[cur].2 = s2;
            let mut found = usize::MAX;
            for (i, e) in tally.few.iter().enumerate() {
                if e.0 == k {
                    found = i;
                }
            }
            if found == usize::MAX {
                if tally.few.len() == Self::FEW {
                    tally.add_to_map(k, w, items);
                    return tally;
                }
                found = tally.few.len();
                tally.few.push((k, 0.0, 0.0));
            }
            cur = found;
            s = tally.few[cur].1 + w;
            s2 = tally.few[cur].2 + w * w;
        }
        tally.few[cur].1 = s;
        tally.few[cur].2 = s2;
        tally
    }

    /// Past [`Self::FEW`] keys: the list becomes a map, to which `(k, w)` and the rest of the
    /// items are added one by one.
    #[cold]
    fn add_to_map(&mut self, k: K, w: f64, rest: impl Iterator<Item = (K, f64)>) {
        let mut m: BTreeMap<K, (f64, f64)> =
            self.few.drain(..).map(|(k, a, b)| (k, (a, b))).collect();
        for (k, w) in std::iter::once((k, w)).chain(rest) {
            let e = m.entry(k).or_insert((0.0, 0.0));
            e.0 += w;
            e.1 += w * w;
        }
        self.many = Some(m);
    }

    /// (key, Σw, Σw²), sorted by key.
    pub(super) fn into_sorted(self) -> Vec<(K, f64, f64)> {
        match self.many {
            Some(m) => m.into_iter().map(|(k, (a, b))| (k, a, b)).collect(),
            None => {
                let mut v = self.few;
                v.sort_by(|a, b| a.0.cmp(&b.0));
                v
            }
        }
    }
}

/// Normalised weighted executions.
#[derive(Clone, Debug)]
pub(crate) struct Weighted<O> {
    pub graph: &'static Graph,
    pub outputs: Vec<O>,
    /// Normalised weights (sum 1).
    pub weights: Vec<f64>,
    /// Site records, `ranges[i]` for execution `i` (empty when not recorded).
    pub records: Vec<(Addr, Value)>,
    pub ranges: Vec<(u32, u32)>,
    /// Σ wᵢ² of the normalised weights (for standard errors).
    pub sum_sq: f64,
    /// ln Σ exp(log weight): the log of the unnormalised total weight.
    pub log_total: f64,
}

/// eˣ for many x of which few are distinct (the log weights of a discrete model take a handful
/// of values): a direct-mapped cache of eight exponentials, keyed by the bits of x.
struct ExpCache {
    keys: [u64; 8],
    values: [f64; 8],
}

impl ExpCache {
    /// Empty: every slot holds NaN ↦ NaN, which is also e^NaN.
    fn new() -> Self {
        ExpCache {
            keys: [f64::NAN.to_bits(); 8],
            values: [f64::NAN; 8],
        }
    }

    /// eˣ, bit for bit.
    #[inline]
    fn exp(&mut self, x: f64) -> f64 {
        let bits = x.to_bits();
        // The top three bits of a multiplicative hash pick the slot.
        #[allow(clippy::cast_possible_truncation)]
        let slot = (bits.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 61) as usize;
        if self.keys[slot] != bits {
            self.keys[slot] = bits;
            self.values[slot] = x.exp();
        }
        self.values[slot]
    }
}

/// (Σ xᵢ, Σ xᵢ²), each summed in four interleaved partial sums.
fn sum_and_sum_of_squares(xs: &[f64]) -> (f64, f64) {
    let mut s = [0.0; 4];
    let mut s2 = [0.0; 4];
    let chunks = xs.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for k in 0..4 {
            s[k] += c[k];
            s2[k] += c[k] * c[k];
        }
    }
    for (k, x) in rest.iter().enumerate() {
        s[k] += x;
        s2[k] += x * x;
    }
    (
        (s[0] + s[1]) + (s[2] + s[3]),
        (s2[0] + s2[1]) + (s2[2] + s2[3]),
    )
}

/// Counts, per evidence site, the executions it ruled out: when none survives, the query's
/// [`Error::ZeroEvidence`] names the site that ruled out most.
#[derive(Default)]
pub(crate) struct ZeroSites {
    observed: HashMap<*const SiteInfo, (usize, &'static SiteInfo)>,
    /// The first latent site whose enumerated point had probability zero.
    point: Option<&'static SiteInfo>,
}

impl ZeroSites {
    /// Counts one execution ruled out at evidence `site` (`None`: not by evidence), or else at
    /// latent `point`'s support point of probability zero.
    pub(crate) fn count(
        &mut self,
        site: Option<&'static SiteInfo>,
        point: Option<&'static SiteInfo>,
    ) {
        if let Some(s) = site {
            self.observed
                .entry(std::ptr::from_ref(s))
                .or_insert((0, s))
                .0 += 1;
        } else if self.point.is_none() {
            self.point = point;
        }
    }

    /// [`Error::ZeroEvidence`] naming the site that ruled out most executions (ties: the
    /// alphabetically first name); with no evidence site, [`Error::ZeroProbability`] naming the
    /// latent site whose support had no mass, if any.
    pub(crate) fn error(&self) -> Error {
        match self
            .observed
            .values()
            .max_by_key(|(c, s)| (*c, std::cmp::Reverse(s.name)))
        {
            Some((_, s)) => Error::ZeroEvidence {
                site: s.name.to_string(),
            },
            None => Error::ZeroProbability {
                site: self.point.map(|s| s.name.to_string()),
            },
        }
    }
}

impl<O> Weighted<O> {
    pub(super) fn new(
        graph: &'static Graph,
        outputs: Vec<O>,
        log_weights: &[f64],
        records: Vec<(Addr, Value)>,
        ranges: Vec<(u32, u32)>,
    ) -> Self {
        let m = log_weights
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        let mut exp = ExpCache::new();
        let mut weights: Vec<f64> = log_weights.iter().map(|&l| exp.exp(l - m)).collect();
        // Σw and Σw² in four interleaved partial sums: one long chain of additions would wait
        // on each addition in turn.
        let (s, s2) = sum_and_sum_of_squares(&weights);
        let inv = 1.0 / s;
        for w in &mut weights {
            *w *= inv;
        }
        let sum_sq = s2 * inv * inv;
        Weighted {
            graph,
            outputs,
            weights,
            records,
            ranges,
            sum_sq,
            log_total: m + s.ln(),
        }
    }

    /// The weight of the outputs satisfying `pred`, kept in [0, 1] (a sum of normalised weights
    /// can round to 1 + 2⁻⁵²), and its standard error.
    pub(super) fn probability(&self, pred: impl Fn(&O) -> bool) -> (f64, f64) {
        let (mean, se) = self.expectation(|o| if pred(o) { 1.0 } else { 0.0 });
        (mean.clamp(0.0, 1.0), se)
    }

    /// The weighted mean of `f` and the self-normalised importance-sampling standard error.
    pub(super) fn expectation(&self, f: impl Fn(&O) -> f64) -> (f64, f64) {
        let vals: Vec<f64> = self.outputs.iter().map(&f).collect();
        let mean: f64 = vals.iter().zip(&self.weights).map(|(v, w)| v * w).sum();
        let var: f64 = vals
            .iter()
            .zip(&self.weights)
            .map(|(v, w)| w * w * (v - mean) * (v - mean))
            .sum();
        (mean, var.sqrt())
    }

    fn key(&self, addr: &str, what: &'static str) -> Result<AddrKey> {
        let key = AddrKey::parse(addr)?;
        if self.graph.site(&key.name).is_none() {
            return Err(self.graph.unknown_site(what, &key.name));
        }
        if self.ranges.is_empty() {
            return Err(Error::InvalidQuery(format!(
                "site values were not recorded, so the marginal of `{addr}` is unavailable; run \
                 the query with site recording on"
            )));
        }
        Ok(key)
    }

    /// The value of `key` in each execution (None when not visited).
    fn site_values<'a>(&'a self, key: &'a AddrKey) -> impl Iterator<Item = Option<&'a Value>> + 'a {
        // Resolve the static site once; then each execution compares pointers and indices,
        // first at the position where the previous execution had it (executions usually visit
        // their sites in the same order).
        let site = self.graph.site(&key.name);
        let hit = move |ad: &Addr| match site {
            Some(s) => std::ptr::eq(ad.site, s) && ad.index == key.index,
            None => key.matches(ad),
        };
        let mut hint = 0usize;
        self.ranges.iter().map(move |&(a, b)| {
            let recs = &self.records[a as usize..b as usize];
            if let Some((ad, v)) = recs.get(hint)
                && hit(ad)
            {
                return Some(v);
            }
            let i = recs.iter().position(|(ad, _)| hit(ad))?;
            hint = i;
            Some(&recs[i].1)
        })
    }

    /// The marginal distribution of a site: (value → (Σw, Σw²)), plus the mass where absent.
    pub(super) fn marginal(&self, addr: &str, with_se: bool) -> Result<Table> {
        let key = self.key(addr, "marginal")?;
        let mut seen = false;
        let acc = Tally::of(
            self.site_values(&key)
                .zip(&self.weights)
                .filter_map(|(v, w)| v.map(|v| (v, *w)))
                .inspect(|_| seen = true),
        );
        if !seen {
            return Err(Error::SiteNotVisited {
                handler: "marginal",
                site: addr.to_string(),
                model: self.graph.model,
                visited: self.graph.site_names().collect::<Vec<_>>().join(", "),
            });
        }
        let rows = acc
            .into_sorted()
            .into_iter()
            .map(|(v, p, s2)| Row {
                value: v.clone(),
                label: v.to_string(),
                prob: p,
                std_error: with_se
                    .then(|| ((1.0 - 2.0 * p) * s2 + p * p * self.sum_sq).max(0.0).sqrt()),
            })
            .collect();
        Ok(Table::new(format!("P({addr})"), rows))
    }

    /// The marginal of a site as typed values.
    pub(super) fn marginal_typed<T: SiteValue>(&self, addr: &str) -> Result<Vec<(T, f64)>> {
        let t = self.marginal(addr, false)?;
        t.rows
            .into_iter()
            .map(|r| {
                T::from_value(&r.value)
                    .map(|v| (v, r.prob))
                    .ok_or_else(|| Error::WrongType {
                        handler: "marginal",
                        site: addr.to_string(),
                        expected: r.value.type_name(),
                        got: T::TYPE_NAME,
                    })
            })
            .collect()
    }

    /// P(site = value) with its standard error.
    pub(super) fn site_probability(&self, addr: &str, value: impl IntoValue) -> Result<(f64, f64)> {
        let key = self.key(addr, "probability")?;
        let target = value.into_value();
        let mut p = 0.0;
        let mut s2 = 0.0;
        let mut type_ok = None;
        for (v, w) in self.site_values(&key).zip(&self.weights) {
            if let Some(v) = v {
                type_ok.get_or_insert(v.type_name() == target.type_name());
                if *v == target {
                    p += w;
                    s2 += w * w;
                }
            }
        }
        if type_ok == Some(false) {
            let got = self
                .site_values(&key)
                .flatten()
                .next()
                .map_or("?", |v| v.type_name());
            return Err(Error::WrongType {
                handler: "probability",
                site: addr.to_string(),
                expected: got,
                got: target.type_name(),
            });
        }
        let se = ((1.0 - 2.0 * p) * s2 + p * p * self.sum_sq).max(0.0).sqrt();
        Ok((p, se))
    }
}

impl<O: Ord + Clone> Weighted<O> {
    pub(super) fn distribution(&self) -> Vec<(O, f64, f64)> {
        let acc = Tally::of(self.outputs.iter().zip(self.weights.iter().copied()));
        acc.into_sorted()
            .into_iter()
            .map(|(o, p, s2)| {
                let se = ((1.0 - 2.0 * p) * s2 + p * p * self.sum_sq).max(0.0).sqrt();
                (o.clone(), p, se)
            })
            .collect()
    }
}

impl<O: Ord + Clone + std::fmt::Debug> Weighted<O> {
    /// The distribution of the output as a table, labelled by the outputs' `Debug` form, with
    /// standard errors when `with_se` (sampled answers; an exact one has none).
    pub(super) fn output_table(&self, with_se: bool) -> Table {
        let rows = self
            .distribution()
            .into_iter()
            .enumerate()
            .map(|(i, (o, p, se))| Row {
                value: Value::Int(i as i128),
                label: format!("{o:?}"),
                prob: p,
                std_error: with_se.then_some(se),
            })
            .collect();
        Table::new("P(output)", rows)
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::{ExpCache, Tally};

    /// `Tally::of`'s sums are bit for bit those of adding each weight to its key's sums in turn,
    /// with few keys (the list) and with many (past 32: the map), and runs of equal keys.
    #[test]
    fn tallied_runs_are_the_sums_in_order() {
        for keys in [3u64, 5, 40, 200] {
            let mut state = 0x2545_f491_4f6c_dd1d_u64 ^ keys;
            let mut items = Vec::new();
            for _ in 0..3000 {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                // Long runs of one key, then a jump: what a skewed discrete output gives.
                let k = if state.is_multiple_of(4) {
                    (state >> 8) % keys
                } else {
                    items.last().map_or(0, |(k, _)| *k)
                };
                // Zero weights too, of both signs (an underflowed weight is +0.0; −0.0 must
                // count as it would added to a zero sum).
                let w = match state % 16 {
                    0 => 0.0,
                    1 => -0.0,
                    _ => f64::from(u32::try_from(state >> 40).unwrap()) * 1e-7 + 0.1,
                };
                items.push((k, w));
            }
            let mut want: BTreeMap<u64, (f64, f64)> = BTreeMap::new();
            for &(k, w) in &items {
                let e = want.entry(k).or_insert((0.0, 0.0));
                e.0 += w;
                e.1 += w * w;
            }
            let got = Tally::of(items.iter().copied()).into_sorted();
            let want: Vec<(u64, f64, f64)> =
                want.into_iter().map(|(k, (a, b))| (k, a, b)).collect();
            assert_eq!(got.len(), want.len(), "{keys} keys");
            for (g, w) in got.iter().zip(&want) {
                assert_eq!(g.0, w.0);
                assert_eq!(g.1.to_bits(), w.1.to_bits(), "Σw of key {}", g.0);
                assert_eq!(g.2.to_bits(), w.2.to_bits(), "Σw² of key {}", g.0);
            }
        }
    }

    #[test]
    fn cached_exponentials_are_the_exponentials() {
        let mut cache = ExpCache::new();
        let xs = [0.0, -0.0, -1.5, f64::NEG_INFINITY, -1.5, -700.0, 0.0, -3.25];
        for round in 0..3 {
            for (i, &x) in xs.iter().enumerate() {
                let y = x - f64::from(i as u8) * 0.125 * f64::from(round);
                assert_eq!(cache.exp(y).to_bits(), y.exp().to_bits(), "e^{y}");
                assert_eq!(cache.exp(x).to_bits(), x.exp().to_bits(), "e^{x}");
            }
        }
        assert!(cache.exp(f64::NAN).is_nan());
    }
}
