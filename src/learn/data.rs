//! Data sets: records of observed site values, stored by column, grouped before fitting.

use std::collections::BTreeMap;

use crate::effects::{AddrKey, Assignment};
use crate::error::{Error, Result};
use crate::value::{IntoValue, Value};

/// Records of site values (`None` where a site was not observed), stored row by row under a
/// fixed list of columns.
///
/// ```
/// use cardespot::learn::Dataset;
/// let mut d = Dataset::new(&["a", "b"]).unwrap();
/// d.push(&[Some(true.into()), None]).unwrap();
/// d.push(&[Some(true.into()), None]).unwrap();
/// let g = d.group();
/// assert_eq!(g.distinct(), 1);
/// assert_eq!(g.total(), 2);
/// ```
#[derive(Clone, Debug)]
pub struct Dataset {
    columns: Vec<AddrKey>,
    cells: Vec<Option<Value>>,
}

impl From<bool> for Value {
    fn from(b: bool) -> Value {
        Value::Bool(b)
    }
}

impl Dataset {
    /// An empty data set with these columns (site addresses).
    ///
    /// # Errors
    /// [`Error::BadAddress`] for a malformed address, [`Error::InvalidQuery`] for a duplicate
    /// or for no columns at all (records without values carry no evidence to learn from).
    pub fn new(columns: &[&str]) -> Result<Dataset> {
        if columns.is_empty() {
            return Err(Error::InvalidQuery(
                "a data set needs at least one column (a site address): records without \
                 values carry no evidence"
                    .into(),
            ));
        }
        let mut keys = Vec::with_capacity(columns.len());
        for c in columns {
            let k = AddrKey::parse(c)?;
            if keys.contains(&k) {
                return Err(Error::InvalidQuery(format!("column `{c}` appears twice")));
            }
            keys.push(k);
        }
        Ok(Dataset {
            columns: keys,
            cells: Vec::new(),
        })
    }

    /// The columns.
    pub fn columns(&self) -> &[AddrKey] {
        &self.columns
    }

    /// The number of records.
    pub fn len(&self) -> usize {
        self.cells.len() / self.columns.len().max(1)
    }

    /// Whether there are no records.
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    /// Reserves room for `n` more records.
    pub fn reserve(&mut self, n: usize) {
        self.cells.reserve(n * self.columns.len());
    }

    /// Appends a record: one optional value per column.
    ///
    /// # Errors
    /// [`Error::InvalidQuery`] when the record's length differs from the column count.
    pub fn push(&mut self, record: &[Option<Value>]) -> Result<()> {
        if record.len() != self.columns.len() {
            return Err(Error::InvalidQuery(format!(
                "a record has {} values but the data set has {} columns",
                record.len(),
                self.columns.len()
            )));
        }
        self.cells.extend_from_slice(record);
        Ok(())
    }

    /// Appends a fully observed record.
    ///
    /// # Errors
    /// As [`Dataset::push`].
    pub fn push_values<V: IntoValue>(&mut self, record: impl IntoIterator<Item = V>) -> Result<()> {
        let row: Vec<Option<Value>> = record.into_iter().map(|v| Some(v.into_value())).collect();
        self.push(&row)
    }

    /// Record `i`.
    pub fn record(&self, i: usize) -> &[Option<Value>] {
        let k = self.columns.len();
        &self.cells[i * k..(i + 1) * k]
    }

    /// A copy with column `name` hidden (set to `None` in every record).
    pub fn hide(&self, name: &str) -> Dataset {
        let mut out = self.clone();
        let k = self.columns.len();
        if let Some(c) = self.columns.iter().position(|c| c.to_string() == name) {
            for r in 0..self.len() {
                out.cells[r * k + c] = None;
            }
        }
        out
    }

    /// Identical records grouped with their counts (sorted, so the grouping is deterministic).
    pub fn group(&self) -> Grouped {
        let k = self.columns.len().max(1);
        let mut map: BTreeMap<&[Option<Value>], u64> = BTreeMap::new();
        for row in self.cells.chunks(k) {
            *map.entry(row).or_insert(0) += 1;
        }
        let groups = map
            .into_iter()
            .map(|(row, n)| {
                let mut a = Assignment::new();
                for (key, v) in self.columns.iter().zip(row) {
                    if let Some(v) = v {
                        a.insert(key.clone(), v.clone());
                    }
                }
                (a, n)
            })
            .collect();
        Grouped { groups }
    }
}

/// Distinct records with their counts: what the learner iterates over.
#[derive(Clone, Debug)]
pub struct Grouped {
    groups: Vec<(Assignment, u64)>,
}

impl Grouped {
    /// Groups from explicit (record, count) pairs.
    ///
    /// # Errors
    /// [`Error::InvalidQuery`] when the counts sum past
    /// `u64::MAX` records.
    pub fn from_counts(groups: Vec<(Assignment, u64)>) -> crate::Result<Self> {
        let mut total = 0u64;
        for (_, n) in &groups {
            total = total.checked_add(*n).ok_or_else(|| {
                crate::Error::InvalidQuery(
                    "the record counts sum past 2^64 − 1 records; scale the counts down".into(),
                )
            })?;
        }
        Ok(Grouped { groups })
    }

    /// The distinct records and their counts.
    pub fn groups(&self) -> &[(Assignment, u64)] {
        &self.groups
    }

    /// The number of distinct records.
    pub fn distinct(&self) -> usize {
        self.groups.len()
    }

    /// The total number of records.
    pub fn total(&self) -> u64 {
        self.groups.iter().map(|g| g.1).sum()
    }

    /// Every record as its own group of one (no grouping): for comparing costs.
    pub fn ungrouped(data: &Dataset) -> Grouped {
        let groups = (0..data.len())
            .map(|i| {
                let mut a = Assignment::new();
                for (key, v) in data.columns.iter().zip(data.record(i)) {
                    if let Some(v) = v {
                        a.insert(key.clone(), v.clone());
                    }
                }
                (a, 1)
            })
            .collect();
        Grouped { groups }
    }
}
