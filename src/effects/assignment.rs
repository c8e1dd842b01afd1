//! Handler data: a list of (address, value) pairs, as `condition`, `intervene` and `replay` take.

use smallvec::SmallVec;

use crate::effects::{Addr, AddrKey, Graph};
use crate::error::{Error, Result};
use crate::value::{IntoValue, SiteValue, Value};

/// Values for named sites, e.g. the evidence of `condition` or the settings of `intervene`.
///
/// ```
/// use cardespot::effects::Assignment;
/// let data = Assignment::new().with("a", 2usize).unwrap().with("x[3]", 0.5).unwrap();
/// assert_eq!(data.len(), 2);
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Assignment {
    entries: SmallVec<[(AddrKey, Value); 4]>,
}

impl Assignment {
    /// An empty assignment.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a value for the address `addr` (`"a"`, `"x[3]"`). A later value for the same address
    /// replaces the earlier one.
    ///
    /// # Errors
    /// [`Error::BadAddress`] when `addr` does not parse.
    pub fn with(mut self, addr: &str, value: impl IntoValue) -> Result<Self> {
        self.insert(AddrKey::parse(addr)?, value.into_value());
        Ok(self)
    }

    /// Adds a value for an already parsed address.
    pub fn insert(&mut self, key: AddrKey, value: Value) {
        if let Some(e) = self.entries.iter_mut().find(|(k, _)| *k == key) {
            e.1 = value;
        } else {
            self.entries.push((key, value));
        }
    }

    /// The number of entries.
    #[inline]
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether there are no entries.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The entries.
    #[inline]
    pub fn iter(&self) -> impl Iterator<Item = &(AddrKey, Value)> {
        self.entries.iter()
    }

    /// The position of the entry for `addr`.
    #[inline]
    pub fn find(&self, addr: &Addr) -> Option<usize> {
        self.entries.iter().position(|(k, _)| k.matches(addr))
    }

    /// The typed value of entry `i` for a site of value type `T`.
    ///
    /// # Errors
    /// [`Error::WrongType`] when the stored value is of another type.
    #[inline]
    pub fn typed<T: SiteValue>(&self, i: usize, handler: &'static str, addr: &Addr) -> Result<T> {
        let v = &self.entries[i].1;
        match T::from_value(v) {
            Some(t) => Ok(t),
            None => Err(wrong_type(handler, *addr, T::TYPE_NAME, v)),
        }
    }

    /// Checks every name against the model's static sites.
    ///
    /// # Errors
    /// [`Error::UnknownSite`] for a name the model lacks, or an index that does not fit the site.
    pub fn check_names(&self, graph: &Graph, handler: &'static str) -> Result<()> {
        for (k, _) in &self.entries {
            let Some(site) = graph.site(&k.name) else {
                return Err(graph.unknown_site(handler, &k.name));
            };
            if site.indexed && k.index.is_empty() {
                return Err(Error::UnknownSite {
                    handler,
                    site: k.to_string(),
                    model: graph.model,
                    hint: format!("; site `{}` is indexed: write e.g. `{}[0]`", k.name, k.name),
                });
            }
            if site.indexed && k.index.as_slice().len() != site.arity as usize {
                return Err(Error::UnknownSite {
                    handler,
                    site: k.to_string(),
                    model: graph.model,
                    hint: format!(
                        "; site `{}` has {} index component(s), this address has {}",
                        k.name,
                        site.arity,
                        k.index.as_slice().len()
                    ),
                });
            }
            if !site.indexed && !k.index.is_empty() {
                return Err(Error::UnknownSite {
                    handler,
                    site: k.to_string(),
                    model: graph.model,
                    hint: format!("; site `{}` has no index: write `{}`", k.name, k.name),
                });
            }
        }
        Ok(())
    }
}

#[cold]
#[inline(never)]
fn wrong_type(handler: &'static str, addr: Addr, expected: &'static str, got: &Value) -> Error {
    if let Value::Int(i) = got
        && crate::value::INTEGER_TYPE_NAMES.contains(&expected)
    {
        return Error::OutOfRange {
            handler,
            site: addr.to_string(),
            expected,
            value: i.to_string(),
        };
    }
    Error::WrongType {
        handler,
        site: addr.to_string(),
        expected,
        got: got.type_name(),
    }
}

/// Builds an [`Assignment`] from `name => value` pairs; names are identifiers or strings.
///
/// ```
/// use cardespot::values;
/// let data = values! { a => 1usize, "x[3]" => 0.5 };
/// assert_eq!(data.len(), 2);
/// ```
///
/// A string address that does not parse is a compile error saying why (for an address built at
/// run time, use [`Assignment::with`], which returns the error):
///
/// ```compile_fail
/// let data = cardespot::values! { "x[1" => 0.5 };
/// ```
#[macro_export]
macro_rules! values {
    () => { $crate::effects::Assignment::new() };
    ($($k:tt => $v:expr),+ $(,)?) => {{
        let mut data = $crate::effects::Assignment::new();
        $( data.insert(
            {
                // A const item, so that even `cargo check` evaluates the check.
                const TEXT: &str = $crate::__private::checked_addr($crate::__addr_text!($k));
                $crate::__private::addr_key(TEXT)
            },
            $crate::value::IntoValue::into_value($v),
        ); )+
        data
    }};
}

#[doc(hidden)]
#[macro_export]
macro_rules! __addr_text {
    ($k:ident) => {
        stringify!($k)
    };
    ($k:literal) => {
        $k
    };
}
