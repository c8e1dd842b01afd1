//! Probability tables: sorted, rounded, printable, snapshot-friendly.

use std::fmt;

use serde::ser::{Serialize, SerializeMap, Serializer};

use crate::value::Value;

/// One row of a [`Table`].
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The value, for ordering.
    pub value: Value,
    /// The value as printed.
    pub label: String,
    /// Its probability.
    pub prob: f64,
    /// The standard error of an estimated probability (importance sampling); `None` if exact.
    pub std_error: Option<f64>,
}

/// A distribution over values as a table sorted by value.
///
/// `Display` prints aligned columns; `Serialize` writes the title and an ordered map from each
/// row's label to its probability (or, for an estimate, its probability and standard error),
/// which makes [`Table::rounded`] tables good `insta` snapshots:
///
/// ```text
/// title: P(delta | do(a = Up))
/// rows:
///   "(+1,0)": 0.13
///   "(0,+1)": 0.73
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// What the table is of (e.g. `P(delta | do(a = Up))`).
    pub title: String,
    /// The rows, sorted by value.
    pub rows: Vec<Row>,
}

fn round_to(x: f64, digits: u32) -> f64 {
    // Past 308 digits 10^digits is infinite anyway; the clamp keeps the exponent in range.
    let f = 10f64.powi(i32::try_from(digits.min(400)).unwrap_or(400));
    let r = (x * f).round() / f;
    if r == 0.0 { 0.0 } else { r }
}

impl Table {
    /// A table from rows, sorted by value.
    pub fn new(title: impl Into<String>, mut rows: Vec<Row>) -> Self {
        rows.sort_by(|a, b| a.value.cmp(&b.value));
        Table {
            title: title.into(),
            rows,
        }
    }

    /// The same table with another title (the query it answers, for a report or a snapshot).
    ///
    /// ```
    /// use cardespot::prelude::*;
    /// #[model]
    /// fn coin() -> bool {
    ///     let c = sample!(Bernoulli::new(0.25)?);
    ///     c
    /// }
    /// let t = coin().enumerate()?.marginal("c")?.titled("P(c)");
    /// assert_eq!(t.title, "P(c)");
    /// assert_eq!(t.prob("true"), 0.25);
    /// # Ok::<(), cardespot::Error>(())
    /// ```
    pub fn titled(mut self, title: impl Into<String>) -> Table {
        self.title = title.into();
        self
    }

    /// The same table with every probability (and standard error) rounded to `digits`.
    pub fn rounded(&self, digits: u32) -> Table {
        Table {
            title: self.title.clone(),
            rows: self
                .rows
                .iter()
                .map(|r| Row {
                    value: r.value.clone(),
                    label: r.label.clone(),
                    prob: round_to(r.prob, digits),
                    std_error: r.std_error.map(|s| round_to(s, digits)),
                })
                .collect(),
        }
    }

    /// The probability of the row printed as `label` (0 if absent).
    pub fn prob(&self, label: &str) -> f64 {
        self.rows
            .iter()
            .find(|r| r.label == label)
            .map_or(0.0, |r| r.prob)
    }

    /// The row for `value`.
    pub fn row(&self, value: &Value) -> Option<&Row> {
        self.rows.iter().find(|r| r.value == *value)
    }

    /// The total probability (1 unless the site is not visited on every execution).
    pub fn total(&self) -> f64 {
        self.rows.iter().map(|r| r.prob).sum()
    }
}

impl fmt::Display for Table {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let w = self
            .rows
            .iter()
            .map(|r| r.label.chars().count())
            .max()
            .unwrap_or(5)
            .max(5);
        let digits = f.precision().unwrap_or(4);
        writeln!(f, "{}", self.title)?;
        for r in &self.rows {
            write!(f, "  {:<w$}  {:.digits$}", r.label, r.prob)?;
            if let Some(se) = r.std_error {
                write!(f, "  ± {se:.digits$}")?;
            }
            writeln!(f)?;
        }
        Ok(())
    }
}

/// A row's probability, with its standard error when it is an estimate.
struct Entry<'a>(&'a Row);

impl Serialize for Entry<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self.0.std_error {
            None => s.serialize_f64(self.0.prob),
            Some(se) => {
                let mut m = s.serialize_map(Some(2))?;
                m.serialize_entry("prob", &self.0.prob)?;
                m.serialize_entry("std_error", &se)?;
                m.end()
            }
        }
    }
}

/// The rows as an ordered `label: entry` map.
struct Rows<'a>(&'a [Row]);

impl Serialize for Rows<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for r in self.0 {
            m.serialize_entry(&r.label, &Entry(r))?;
        }
        m.end()
    }
}

impl Serialize for Table {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(2))?;
        m.serialize_entry("title", &self.title)?;
        m.serialize_entry("rows", &Rows(&self.rows))?;
        m.end()
    }
}
