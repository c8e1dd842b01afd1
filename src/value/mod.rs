//! Typed site values and their type-erased form.
//!
//! A model sees typed values (`usize`, `f64`, `bool`, a user enum, a user struct, a vector);
//! traces, handlers' data and tables hold the type-erased [`Value`]. [`SiteValue`] converts
//! between the two and is how a value of the wrong type is caught: conditioning an `Action`
//! site with an `f64` is an [`Error::WrongType`](crate::Error::WrongType), not silence.
//! `#[derive(Category)]` makes an enum a site value, `#[derive(SiteValue)]` a struct (see
//! [`Packed`]).

mod packed;

use std::cmp::Ordering;
use std::fmt;
use std::sync::Arc;

pub use packed::{Packed, RecordType, fmt_code, pop_field, push_field, type_id_of};

/// The names of a finite type's values, for printing (`Action::Up` prints as `Up`).
#[derive(Debug, PartialEq, Eq)]
pub struct FiniteType {
    /// The Rust type's name.
    pub name: &'static str,
    /// One label per value, in index order.
    pub labels: &'static [&'static str],
}

/// A type-erased site value.
#[derive(Clone, Debug)]
pub enum Value {
    /// A value of a finite user type (an enum), by index.
    Finite {
        /// Its index in the type's order.
        index: u32,
        /// The type.
        ty: &'static FiniteType,
    },
    /// An integer (`usize`, `i64`, …), wide enough for every `usize` and `i64` value.
    Int(i128),
    /// A real number.
    Real(f64),
    /// A boolean.
    Bool(bool),
    /// A real vector.
    Vector(Arc<[f64]>),
    /// A value of a struct type made of [`Packed`] fields (`#[derive(SiteValue)]`),
    /// held as one order-preserving code: no allocation.
    Record {
        /// The fields' codes, the first field in the most significant bits.
        code: u128,
        /// The type.
        ty: &'static RecordType,
    },
}

impl Value {
    /// The name of the value's type, for error messages.
    pub fn type_name(&self) -> &'static str {
        match self {
            Value::Finite { ty, .. } => ty.name,
            Value::Int(_) => "integer",
            Value::Real(_) => "f64",
            Value::Bool(_) => "bool",
            Value::Vector(_) => "vector",
            Value::Record { ty, .. } => ty.name,
        }
    }

    fn rank(&self) -> u8 {
        match self {
            Value::Finite { .. } => 0,
            Value::Int(_) => 1,
            Value::Real(_) => 2,
            Value::Bool(_) => 3,
            Value::Vector(_) => 4,
            Value::Record { .. } => 5,
        }
    }
}

impl PartialEq for Value {
    #[inline]
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (Value::Finite { index: a, ty: ta }, Value::Finite { index: b, ty: tb }) => {
                a == b && (std::ptr::eq(*ta, *tb) || ta.name == tb.name)
            }
            (Value::Int(a), Value::Int(b)) => a == b,
            (Value::Bool(a), Value::Bool(b)) => a == b,
            (Value::Record { code: a, ty: ta }, Value::Record { code: b, ty: tb }) => {
                a == b && ta.same_type(tb)
            }
            _ => self.cmp(other) == Ordering::Equal,
        }
    }
}
impl Eq for Value {}
impl PartialOrd for Value {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Value {
    /// A total order (reals by `total_cmp`) so values can key sorted tables.
    fn cmp(&self, other: &Self) -> Ordering {
        match (self, other) {
            (Value::Finite { index: a, ty: ta }, Value::Finite { index: b, ty: tb }) => {
                ta.name.cmp(tb.name).then(a.cmp(b))
            }
            (Value::Int(a), Value::Int(b)) => a.cmp(b),
            (Value::Real(a), Value::Real(b)) => a.total_cmp(b),
            (Value::Bool(a), Value::Bool(b)) => a.cmp(b),
            (Value::Vector(a), Value::Vector(b)) => {
                for (x, y) in a.iter().zip(b.iter()) {
                    match x.total_cmp(y) {
                        Ordering::Equal => continue,
                        o => return o,
                    }
                }
                a.len().cmp(&b.len())
            }
            // Codes preserve each field's order and the first field is the most significant,
            // so comparing codes compares the values field by field.
            (Value::Record { code: a, ty: ta }, Value::Record { code: b, ty: tb }) => {
                if ta.same_type(tb) {
                    a.cmp(b)
                } else {
                    ta.name.cmp(tb.name).then_with(|| (ta.id)().cmp(&(tb.id)()))
                }
            }
            _ => self.rank().cmp(&other.rank()),
        }
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Finite { index, ty } => match ty.labels.get(*index as usize) {
                Some(l) => f.write_str(l),
                None => write!(f, "{}#{}", ty.name, index),
            },
            Value::Int(i) => write!(f, "{i}"),
            Value::Real(x) => write!(f, "{x}"),
            Value::Bool(b) => write!(f, "{b}"),
            Value::Vector(v) => {
                f.write_str("[")?;
                for (i, x) in v.iter().enumerate() {
                    if i > 0 {
                        f.write_str(", ")?;
                    }
                    write!(f, "{x}")?;
                }
                f.write_str("]")
            }
            Value::Record { code, ty } => (ty.fmt)(*code, f),
        }
    }
}

/// A type a site can hold: convertible to and from [`Value`].
#[diagnostic::on_unimplemented(
    message = "`{Self}` cannot be the value of a site",
    label = "a site's value must implement `SiteValue`",
    note = "for a fieldless enum, `#[derive(Category)]` (which implements `SiteValue` too); for \
            a struct of integers, booleans, reals and categories, `#[derive(SiteValue)]`; or \
            implement `SiteValue` by converting to and from `Value`; or sample its fields as \
            separate sites"
)]
pub trait SiteValue: Clone + fmt::Debug + Send + Sync + 'static {
    /// The type's name in error messages.
    const TYPE_NAME: &'static str;
    /// The type-erased form.
    fn to_value(&self) -> Value;
    /// Back from the type-erased form; `None` when the value is of another type.
    fn from_value(value: &Value) -> Option<Self>;
}

/// A type with finitely many values, indexed `0..COUNT`: what categorical sites hold.
///
/// Derive it for a fieldless enum with `#[derive(Category)]`; `usize`, `u8`, `u16` and `u32`
/// implement it with no fixed count (the distribution's length decides, within the type's
/// range).
#[diagnostic::on_unimplemented(
    message = "`{Self}` is not a category (a type with finitely many indexed values)",
    note = "derive it for a fieldless enum with `#[derive(Category)]`, use `usize` indices, or \
            implement `Category` (index/from_index) for your type"
)]
pub trait Category: SiteValue + Copy + PartialEq {
    /// The number of values, when the type fixes it.
    const COUNT: Option<usize>;
    /// This value's index.
    fn index(self) -> usize;
    /// The value with index `i`; `None` past the end.
    fn from_index(i: usize) -> Option<Self>;
}

impl SiteValue for usize {
    const TYPE_NAME: &'static str = "usize";
    fn to_value(&self) -> Value {
        // Lossless: usize is at most 64 bits wide.
        Value::Int(*self as i128)
    }
    fn from_value(value: &Value) -> Option<Self> {
        match value {
            Value::Int(i) => usize::try_from(*i).ok(),
            _ => None,
        }
    }
}

impl Category for usize {
    const COUNT: Option<usize> = None;
    fn index(self) -> usize {
        self
    }
    fn from_index(i: usize) -> Option<Self> {
        Some(i)
    }
}

impl SiteValue for i64 {
    const TYPE_NAME: &'static str = "i64";
    fn to_value(&self) -> Value {
        Value::Int(i128::from(*self))
    }
    fn from_value(value: &Value) -> Option<Self> {
        match value {
            Value::Int(i) => i64::try_from(*i).ok(),
            _ => None,
        }
    }
}

/// `SiteValue` (and, for the unsigned ones, `Category` with no fixed count, as `usize`) for
/// the narrower integers: a sensor reading or a level is naturally a `u8`. A value out of the
/// type's range is an [`Error::OutOfRange`](crate::Error::OutOfRange) at the site, never a
/// wrapped number.
macro_rules! small_int_site_value {
    ($($t:ty),*) => {$(
        impl SiteValue for $t {
            const TYPE_NAME: &'static str = stringify!($t);
            fn to_value(&self) -> Value {
                Value::Int(i128::from(*self))
            }
            fn from_value(value: &Value) -> Option<Self> {
                match value {
                    Value::Int(i) => <$t>::try_from(*i).ok(),
                    _ => None,
                }
            }
        }
    )*};
}
small_int_site_value!(u8, u16, u32, i8, i16, i32);

/// The [`SiteValue::TYPE_NAME`]s of the integer site types: an integer value that one of them
/// refuses is out of its range ([`Error::OutOfRange`](crate::Error::OutOfRange)), not of the
/// wrong type.
pub(crate) const INTEGER_TYPE_NAMES: [&str; 8] = [
    <u8 as SiteValue>::TYPE_NAME,
    <u16 as SiteValue>::TYPE_NAME,
    <u32 as SiteValue>::TYPE_NAME,
    <usize as SiteValue>::TYPE_NAME,
    <i8 as SiteValue>::TYPE_NAME,
    <i16 as SiteValue>::TYPE_NAME,
    <i32 as SiteValue>::TYPE_NAME,
    <i64 as SiteValue>::TYPE_NAME,
];

macro_rules! small_uint_category {
    ($($t:ty),*) => {$(
        impl Category for $t {
            const COUNT: Option<usize> = None;
            fn index(self) -> usize {
                // Lossless: the type is at most 32 bits wide, usize at least 32.
                self as usize
            }
            fn from_index(i: usize) -> Option<Self> {
                <$t>::try_from(i).ok()
            }
        }
    )*};
}
small_uint_category!(u8, u16, u32);

impl SiteValue for bool {
    const TYPE_NAME: &'static str = "bool";
    fn to_value(&self) -> Value {
        Value::Bool(*self)
    }
    fn from_value(value: &Value) -> Option<Self> {
        match value {
            Value::Bool(b) => Some(*b),
            _ => None,
        }
    }
}

impl Category for bool {
    const COUNT: Option<usize> = Some(2);
    fn index(self) -> usize {
        self as usize
    }
    fn from_index(i: usize) -> Option<Self> {
        match i {
            0 => Some(false),
            1 => Some(true),
            _ => None,
        }
    }
}

impl SiteValue for f64 {
    const TYPE_NAME: &'static str = "f64";
    fn to_value(&self) -> Value {
        Value::Real(*self)
    }
    fn from_value(value: &Value) -> Option<Self> {
        match value {
            Value::Real(x) => Some(*x),
            _ => None,
        }
    }
}

/// A fixed-length vector of any [`Real`](crate::real::Real) scalar (data are stored as `f64`).
#[cfg(feature = "nalgebra")]
impl<R: crate::real::Real, const N: usize> SiteValue for nalgebra::SVector<R, N> {
    const TYPE_NAME: &'static str = "SVector<_, N>";
    fn to_value(&self) -> Value {
        Value::Vector(self.iter().map(|x| x.to_f64()).collect())
    }
    fn from_value(value: &Value) -> Option<Self> {
        match value {
            Value::Vector(v) if v.len() == N => Some(Self::from_fn(|i, _| R::from_f64(v[i]))),
            _ => None,
        }
    }
}

#[cfg(feature = "nalgebra")]
impl SiteValue for nalgebra::DVector<f64> {
    const TYPE_NAME: &'static str = "DVector<f64>";
    fn to_value(&self) -> Value {
        Value::Vector(self.as_slice().into())
    }
    fn from_value(value: &Value) -> Option<Self> {
        match value {
            Value::Vector(v) => Some(Self::from_column_slice(v)),
            _ => None,
        }
    }
}

/// Conversion of plain Rust values into [`Value`]s for handler data (`condition`, `intervene`).
pub trait IntoValue {
    /// The type-erased value.
    fn into_value(self) -> Value;
}

impl<T: SiteValue> IntoValue for T {
    fn into_value(self) -> Value {
        self.to_value()
    }
}

impl IntoValue for Value {
    fn into_value(self) -> Value {
        self
    }
}
