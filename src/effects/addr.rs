//! Site addresses and the static description of a model's sites (its causal graph).

use std::fmt;

use crate::error::{Error, Result};

/// Whether a site draws a value (`sample!`), scores a given one (`observe!`) or is a learnable
/// parameter (`param!`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SiteKind {
    /// A random choice: `sample!`.
    Sample,
    /// A scored, fixed value: `observe!`.
    Observe,
    /// A learnable parameter, one value for every record: `param!`. Outside learning it is a
    /// random choice from its prior (or its current value, for a [`Param`](crate::dist::Param)).
    Param,
}

/// The static description of one site, emitted by `#[model]`.
#[derive(Debug)]
pub struct SiteInfo {
    /// The site's name (the bound variable, or the name given).
    pub name: &'static str,
    /// `sample!` or `observe!`.
    pub kind: SiteKind,
    /// Whether the site carries a run-time index (`x[t]`). A site that one run of the model's
    /// body may visit more than once must be indexed (`#[model]` requires it of every site in
    /// a loop; a hand-written [`Model`](crate::effects::Model) must keep the rule, and give
    /// every visit of an indexed site a non-empty [`Index`]): the base runners check the site
    /// limit at the visits that carry an index as they come, and at the others only once the
    /// execution ends.
    pub indexed: bool,
    /// The number of index components (0 when not indexed).
    pub arity: u8,
    /// The sites its arguments mention, directly or through `let` bindings and branch conditions.
    pub parents: &'static [&'static str],
    /// The model arguments its arguments mention.
    pub arguments: &'static [&'static str],
}

/// A model's static causal graph: its arguments, sites and what each site depends on.
///
/// `#[model]` builds it from the program text: a site's parents are the sites that its
/// distribution's expression mentions, directly or through `let` bindings, plus those in the
/// conditions of the branches and loops around it.
#[derive(Debug)]
pub struct Graph {
    /// The model's name (the function's name).
    pub model: &'static str,
    /// The model's arguments.
    pub arguments: &'static [&'static str],
    /// Every site, in program order.
    pub sites: &'static [SiteInfo],
    /// The sites the return value depends on.
    pub output_parents: &'static [&'static str],
}

impl Graph {
    /// The site called `name`.
    pub fn site(&self, name: &str) -> Option<&'static SiteInfo> {
        self.sites.iter().find(|s| s.name == name)
    }

    /// The names of all sites.
    pub fn site_names(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.sites.iter().map(|s| s.name)
    }

    /// Whether `ancestor` is an ancestor of `site` (following parent edges).
    pub fn is_ancestor(&self, ancestor: &str, site: &str) -> bool {
        let mut stack: Vec<&str> = vec![site];
        let mut seen: Vec<&str> = Vec::new();
        while let Some(s) = stack.pop() {
            let Some(info) = self.site(s) else { continue };
            for p in info.parents {
                if *p == ancestor {
                    return true;
                }
                if !seen.contains(p) {
                    seen.push(p);
                    stack.push(p);
                }
            }
        }
        false
    }

    /// The confounders of `action` and the return value: sites that are ancestors of `action`
    /// and reach the return value by a path that does not pass through `action` — the
    /// back-door paths along which seeing `action` and doing it differ. Empty when the two
    /// semantics coincide (as far as the program text shows).
    ///
    /// ```
    /// use cardespot::models::gridworld::{grid_step, Grid, Pos};
    /// use cardespot::effects::ModelInfo;
    /// let world = Grid::paper();
    /// let g = grid_step(&world, Pos::new(0, 0)).graph();
    /// assert_eq!(g.confounders("a"), vec!["u"]);
    /// ```
    pub fn confounders(&self, action: &str) -> Vec<&'static str> {
        self.back_door(action, &[])
    }

    /// The sites on a back-door path from `action` to the return value or to any of the
    /// sites `targets` (an observation, a reward): ancestors of `action` that reach one of
    /// them without passing through `action`.
    pub fn back_door(&self, action: &str, targets: &[&str]) -> Vec<&'static str> {
        let mut out = Vec::new();
        for s in self.sites {
            if s.name != action
                && self.is_ancestor(s.name, action)
                && self.reaches_avoiding(s.name, action, targets)
            {
                out.push(s.name);
            }
        }
        out
    }

    /// Whether `from` reaches the return value or a site of `targets` along parent edges
    /// reversed, avoiding `avoid`.
    fn reaches_avoiding(&self, from: &str, avoid: &str, targets: &[&str]) -> bool {
        let mut stack: Vec<&str> = vec![from];
        let mut seen: Vec<&str> = vec![from];
        while let Some(x) = stack.pop() {
            if self.output_parents.contains(&x) || targets.contains(&x) {
                return true;
            }
            for child in self.sites.iter().filter(|c| c.parents.contains(&x)) {
                if child.name != avoid && !seen.contains(&child.name) {
                    seen.push(child.name);
                    stack.push(child.name);
                }
            }
        }
        false
    }

    /// The graph in Graphviz DOT: sites as ellipses (observed ones shaded), arguments as
    /// boxes, the return value as a double circle.
    pub fn to_dot(&self) -> String {
        let mut out = format!("digraph {} {{\n  rankdir=LR;\n", self.model);
        for a in self.arguments {
            out.push_str(&format!("  \"{a}\" [shape=box];\n"));
        }
        for s in self.sites {
            let style = match s.kind {
                SiteKind::Sample => "",
                SiteKind::Observe => ", style=filled, fillcolor=gray85",
                SiteKind::Param => ", shape=diamond",
            };
            let label = if s.indexed {
                format!("{}[·]", s.name)
            } else {
                s.name.to_string()
            };
            out.push_str(&format!(
                "  \"{}\" [label=\"{}\"{}];\n",
                s.name, label, style
            ));
        }
        out.push_str("  \"return\" [shape=doublecircle];\n");
        for s in self.sites {
            for a in s.arguments {
                out.push_str(&format!("  \"{a}\" -> \"{}\";\n", s.name));
            }
            for p in s.parents {
                out.push_str(&format!("  \"{p}\" -> \"{}\";\n", s.name));
            }
        }
        for p in self.output_parents {
            out.push_str(&format!("  \"{p}\" -> \"return\";\n"));
        }
        out.push_str("}\n");
        out
    }

    /// An error for a name that is not a site of this model, with a suggestion.
    pub(crate) fn unknown_site(&self, handler: &'static str, name: &str) -> Error {
        let names: Vec<&str> = self.site_names().collect();
        let closest = names
            .iter()
            .map(|n| (edit_distance(n, name), *n))
            .filter(|(d, _)| *d <= 2)
            .min();
        let mut hint = String::new();
        if let Some((_, n)) = closest {
            hint.push_str(&format!("; did you mean `{n}`?"));
        }
        hint.push_str(&format!("; its sites are: {}", names.join(", ")));
        Error::UnknownSite {
            handler,
            site: name.to_string(),
            model: self.model,
            hint,
        }
    }
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1];
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur.push(sub.min(prev[j + 1] + 1).min(cur[j] + 1));
        }
        prev = cur;
    }
    prev[b.len()]
}

/// The run-time index of a site in a loop: up to three integers (`x[t]`, `x[i,j]`).
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct Index {
    len: u8,
    ix: [u32; 3],
}

impl Index {
    /// No index.
    pub const NONE: Index = Index { len: 0, ix: [0; 3] };

    /// An index from up to three integers; `None` for more (a site index has at most three
    /// components: the macro rejects more at compile time).
    ///
    /// ```
    /// use cardespot::effects::Index;
    /// assert_eq!(Index::new(&[3, 4]).unwrap().as_slice(), &[3, 4]);
    /// assert!(Index::new(&[1, 2, 3, 4]).is_none());
    /// ```
    pub fn new(ix: &[u32]) -> Option<Index> {
        if ix.len() > 3 {
            return None;
        }
        let mut out = Index {
            len: crate::cast::small_u8(ix.len()),
            ix: [0; 3],
        };
        out.ix[..ix.len()].copy_from_slice(ix);
        Some(out)
    }

    /// The components.
    pub fn as_slice(&self) -> &[u32] {
        &self.ix[..self.len as usize]
    }

    /// Whether there is no index.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

impl fmt::Display for Index {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.len == 0 {
            return Ok(());
        }
        f.write_str("[")?;
        for (i, x) in self.as_slice().iter().enumerate() {
            if i > 0 {
                f.write_str(",")?;
            }
            write!(f, "{x}")?;
        }
        f.write_str("]")
    }
}

impl fmt::Debug for Index {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Index({self})")
    }
}

/// The address of one site visit: the static site and its run-time index.
#[derive(Clone, Copy)]
pub struct Addr {
    /// The static site.
    pub site: &'static SiteInfo,
    /// The run-time index.
    pub index: Index,
}

impl Addr {
    /// The site's name.
    pub fn name(&self) -> &'static str {
        self.site.name
    }
}

impl PartialEq for Addr {
    fn eq(&self, other: &Self) -> bool {
        (std::ptr::eq(self.site, other.site) || self.site.name == other.site.name)
            && self.index == other.index
    }
}

impl fmt::Display for Addr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}{}", self.site.name, self.index)
    }
}

impl fmt::Debug for Addr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{self}")
    }
}

/// Finds a repeated address among the visits of one run: a linear scan while the run is short,
/// a hash set once it is long, so that a run of n sites costs O(n) checks, not O(n²).
#[derive(Clone, Debug, Default)]
pub(crate) struct RepeatCheck {
    /// Created at the first long run (most queries never have one).
    seen: Option<ahash::AHashSet<(&'static str, Index)>>,
}

impl RepeatCheck {
    /// Below this many earlier visits a scan is cheaper than hashing.
    const LINEAR: usize = 32;

    /// Forgets the previous run.
    #[inline]
    pub(crate) fn clear(&mut self) {
        if let Some(seen) = self.seen.as_mut()
            && !seen.is_empty()
        {
            seen.clear();
        }
    }

    /// Whether `addr` repeats one of `earlier`, this run's visits before it (read through
    /// `addr_of`); remembers `addr` once the run is long. Every visit of the run that could
    /// repeat must pass through here, in order.
    #[inline]
    pub(crate) fn repeats<T>(
        &mut self,
        earlier: &[T],
        addr_of: impl Fn(&T) -> Addr,
        addr: &Addr,
    ) -> bool {
        if earlier.len() < Self::LINEAR {
            return earlier.iter().any(|e| addr_of(e) == *addr);
        }
        let seen = self.seen.get_or_insert_with(Default::default);
        if seen.is_empty() {
            for e in earlier {
                let a = addr_of(e);
                seen.insert((a.site.name, a.index));
            }
        }
        !seen.insert((addr.site.name, addr.index))
    }
}

/// An address written by a user: `"a"`, `"x[3]"`, `"x[1,2]"` (or `"x[1][2]"`).
#[derive(Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct AddrKey {
    /// The site name.
    pub name: String,
    /// The index.
    pub index: Index,
}

impl AddrKey {
    /// Parse an address.
    ///
    /// ```
    /// use cardespot::effects::AddrKey;
    /// let k = AddrKey::parse("x[3,4]").unwrap();
    /// assert_eq!(k.name, "x");
    /// assert_eq!(k.index.as_slice(), &[3, 4]);
    /// assert_eq!(k.to_string(), "x[3,4]");
    /// ```
    ///
    /// # Errors
    /// [`AddrError`] for an empty name, a malformed index or more than three components.
    pub fn parse(text: &str) -> Result<AddrKey, AddrError> {
        let bad = |reason: &str| AddrError {
            text: text.to_string(),
            reason: reason.to_string(),
        };
        let (name, rest) = match text.find('[') {
            Some(i) => (&text[..i], &text[i..]),
            None => (text, ""),
        };
        // ASCII whitespace only, as `values!`'s compile-time check (`__private::checked_addr`).
        let name = name.trim_ascii();
        if name.is_empty() || !name.chars().all(|c| c.is_alphanumeric() || c == '_') {
            return Err(bad("a site name is a Rust identifier, like `x` or `delta`"));
        }
        let mut ix = Vec::new();
        let cleaned = rest.replace("][", ",");
        if !cleaned.is_empty() {
            let inner = cleaned
                .strip_prefix('[')
                .and_then(|r| r.strip_suffix(']'))
                .ok_or_else(|| bad("write the index as `name[i]` or `name[i,j]`"))?;
            for part in inner.split(',') {
                let v: u32 = part
                    .trim_ascii()
                    .parse()
                    .map_err(|_| bad("index components are non-negative integers"))?;
                ix.push(v);
            }
        }
        let index = Index::new(&ix).ok_or_else(|| bad("an index has at most three components"))?;
        Ok(AddrKey {
            name: name.to_string(),
            index,
        })
    }

    /// Whether this key names the site visit `addr`.
    #[inline]
    pub fn matches(&self, addr: &Addr) -> bool {
        self.index == addr.index && self.name == addr.site.name
    }
}

/// An address string that does not parse: what [`AddrKey::parse`] returns. It converts into
/// the crate's [`Error::BadAddress`] (`?` in a function returning [`crate::Result`]).
///
/// ```
/// use cardespot::effects::AddrKey;
/// let e = AddrKey::parse("x[-1]").unwrap_err();
/// assert_eq!(e.text, "x[-1]");
/// let general: cardespot::Error = e.into();
/// assert!(matches!(general, cardespot::Error::BadAddress { .. }));
/// ```
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("cannot parse address `{text}`: {reason}")]
pub struct AddrError {
    /// The text given.
    pub text: String,
    /// Why it does not parse, and how an address is written.
    pub reason: String,
}

impl From<AddrError> for Error {
    fn from(e: AddrError) -> Self {
        Error::BadAddress {
            text: e.text,
            reason: e.reason,
        }
    }
}

impl fmt::Display for AddrKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}{}", self.name, self.index)
    }
}

impl fmt::Debug for AddrKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{self}")
    }
}
