//! Struct site values without allocation: every field is a fixed-width,
//! order-preserving code ([`Packed`]), and a value is the fields' codes side by side in one
//! `u128` ([`Value::Record`](super::Value::Record)).
//!
//! `#[derive(SiteValue)]` on a struct of integers, booleans, reals, categories and other derived
//! structs implements [`Packed`] and [`SiteValue`](super::SiteValue) for it; the fields may
//! take at most 128 bits together (a compile-time check).
//!
//! ```
//! use cardespot::prelude::*;
//!
//! #[derive(SiteValue, Clone, Copy, Debug, PartialEq)]
//! struct Pose {
//!     x: i32,
//!     y: i32,
//!     heading: f32,
//! }
//!
//! let p = Pose { x: -3, y: 4, heading: 0.5 };
//! let v = p.to_value();
//! assert_eq!(Pose::from_value(&v), Some(p));
//! assert_eq!(v.to_string(), "Pose { x: -3, y: 4, heading: 0.5 }");
//! assert!(Pose { x: -4, ..p }.to_value() < v); // ordered field by field
//! ```

use std::any::TypeId;
use std::fmt;

/// A value held as a fixed-width code that orders as the values do: what the fields of a
/// [`Value::Record`](super::Value::Record) are made of.
///
/// Implemented for `bool`, the integers up to 64 bits, `f32`/`f64` (in `total_cmp` order),
/// `#[derive(Category)]` enums (as their index) and `#[derive(SiteValue)]` structs (as their
/// fields' codes).
#[diagnostic::on_unimplemented(
    message = "`{Self}` cannot be a field of a struct site value",
    note = "a field of a `#[derive(SiteValue)]` struct is a bool, an integer up to 64 bits, an \
            `f32`/`f64`, a `#[derive(Category)]` enum or another `#[derive(SiteValue)]` struct; \
            sample a variable-size field (a vector) as a site of its own"
)]
pub trait Packed: Sized {
    /// The type's name, which tells record types apart.
    const TYPE_NAME: &'static str;
    /// The code's width in bits (at most 128).
    const BITS: u32;
    /// The value's code, below `2^BITS`; codes compare as the values do.
    fn pack(&self) -> u128;
    /// The value of a code; `None` for a code no value has.
    fn unpack(code: u128) -> Option<Self>;
}

/// What a [`Value::Record`](super::Value::Record) knows of its type: its name, to print it, and its
/// `TypeId`, to tell it from every other type.
#[derive(Debug)]
pub struct RecordType {
    /// The Rust type's name.
    pub name: &'static str,
    /// The type's `TypeId` (a function, so that the description is a constant).
    pub id: fn() -> TypeId,
    /// Prints a code of this type (through the type's `Debug`).
    pub fmt: fn(u128, &mut fmt::Formatter<'_>) -> fmt::Result,
}

impl RecordType {
    /// Whether two descriptions are of the same type: the same static, or the same `TypeId`.
    #[inline]
    pub fn same_type(&self, other: &RecordType) -> bool {
        std::ptr::eq(self, other) || self.same_id(other)
    }

    // Out of line: the pointer test decides almost always, and comparing values stays small
    // enough to inline.
    #[cold]
    #[inline(never)]
    fn same_id(&self, other: &RecordType) -> bool {
        (self.id)() == (other.id)()
    }
}

/// `TypeId::of::<T>`, as a function pointer for [`RecordType::id`].
pub fn type_id_of<T: 'static>() -> TypeId {
    TypeId::of::<T>()
}

/// Prints a code of `T` through `T`'s `Debug` (the `fmt` of a derived [`RecordType`]).
pub fn fmt_code<T: Packed + fmt::Debug>(code: u128, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    match T::unpack(code) {
        Some(v) => fmt::Debug::fmt(&v, f),
        None => write!(f, "{}#{code:#x}", T::TYPE_NAME),
    }
}

/// `code` with a field of `bits` bits appended below it (the derive's packing step).
#[inline]
pub const fn push_field(code: u128, bits: u32, field: u128) -> u128 {
    debug_assert!(
        bits >= 128 || field >> bits == 0,
        "a Packed code is wider than its BITS"
    );
    if bits == 0 {
        code
    } else if bits >= 128 {
        field
    } else {
        (code << bits) | field
    }
}

/// Takes the lowest field of `bits` bits off `code` (the derive's unpacking step).
#[inline]
pub const fn pop_field(code: &mut u128, bits: u32) -> u128 {
    if bits == 0 {
        0
    } else if bits >= 128 {
        let field = *code;
        *code = 0;
        field
    } else {
        let field = *code & ((1u128 << bits) - 1);
        *code >>= bits;
        field
    }
}

impl Packed for bool {
    const TYPE_NAME: &'static str = "bool";
    const BITS: u32 = 1;
    #[inline]
    fn pack(&self) -> u128 {
        u128::from(*self)
    }
    #[inline]
    fn unpack(code: u128) -> Option<Self> {
        match code {
            0 => Some(false),
            1 => Some(true),
            _ => None,
        }
    }
}

macro_rules! packed_unsigned {
    ($($t:ty),*) => {$(
        impl Packed for $t {
            const TYPE_NAME: &'static str = stringify!($t);
            const BITS: u32 = <$t>::BITS;
            #[inline]
            fn pack(&self) -> u128 {
                u128::from(*self)
            }
            #[inline]
            fn unpack(code: u128) -> Option<Self> {
                <$t>::try_from(code).ok()
            }
        }
    )*};
}
packed_unsigned!(u8, u16, u32, u64);

impl Packed for usize {
    const TYPE_NAME: &'static str = "usize";
    // 64 bits on every platform, so a record's layout does not depend on it.
    const BITS: u32 = 64;
    #[inline]
    fn pack(&self) -> u128 {
        // Lossless: usize is at most 64 bits wide.
        *self as u128
    }
    #[inline]
    fn unpack(code: u128) -> Option<Self> {
        usize::try_from(code).ok()
    }
}

// A signed integer's code flips its sign bit, so that codes order as the integers do.
macro_rules! packed_signed {
    ($($t:ty => $u:ty),*) => {$(
        impl Packed for $t {
            const TYPE_NAME: &'static str = stringify!($t);
            const BITS: u32 = <$t>::BITS;
            #[inline]
            fn pack(&self) -> u128 {
                u128::from(self.cast_unsigned() ^ (1 << (<$t>::BITS - 1)))
            }
            #[inline]
            fn unpack(code: u128) -> Option<Self> {
                let u = <$u>::try_from(code).ok()?;
                Some((u ^ (1 << (<$t>::BITS - 1))).cast_signed())
            }
        }
    )*};
}
packed_signed!(i8 => u8, i16 => u16, i32 => u32, i64 => u64);

impl Packed for isize {
    const TYPE_NAME: &'static str = "isize";
    // Coded as an `i64` on every platform.
    const BITS: u32 = 64;
    #[inline]
    fn pack(&self) -> u128 {
        // Lossless: isize is at most 64 bits wide.
        (*self as i64).pack()
    }
    #[inline]
    fn unpack(code: u128) -> Option<Self> {
        isize::try_from(i64::unpack(code)?).ok()
    }
}

// A real's code is its bits with the sign bit flipped (positive) or all bits flipped
// (negative): codes order as `total_cmp` does, and every bit pattern (each NaN) round-trips.
macro_rules! packed_real {
    ($($t:ty => $u:ty),*) => {$(
        impl Packed for $t {
            const TYPE_NAME: &'static str = stringify!($t);
            const BITS: u32 = <$u>::BITS;
            #[inline]
            fn pack(&self) -> u128 {
                const SIGN: $u = 1 << (<$u>::BITS - 1);
                let b = self.to_bits();
                u128::from(if b & SIGN != 0 { !b } else { b | SIGN })
            }
            #[inline]
            fn unpack(code: u128) -> Option<Self> {
                const SIGN: $u = 1 << (<$u>::BITS - 1);
                let k = <$u>::try_from(code).ok()?;
                Some(<$t>::from_bits(if k & SIGN != 0 { k & !SIGN } else { !k }))
            }
        }
    )*};
}
packed_real!(f32 => u32, f64 => u64);

#[cfg(test)]
mod tests {
    use super::*;

    fn roundtrip<T: Packed + PartialEq + fmt::Debug>(v: T) {
        let c = v.pack();
        assert!(
            T::BITS == 128 || c < 1u128 << T::BITS,
            "{v:?}: code {c:#x} too wide"
        );
        assert_eq!(T::unpack(c), Some(v));
    }

    #[test]
    fn every_scalar_round_trips_and_codes_order_as_values() {
        for x in [i32::MIN, -7, -1, 0, 1, 9, i32::MAX] {
            roundtrip(x);
        }
        for x in [u8::MIN, 7, u8::MAX] {
            roundtrip(x);
        }
        for x in [i64::MIN, -1, 0, i64::MAX] {
            roundtrip(x);
        }
        roundtrip(true);
        roundtrip(false);
        let ints = [i16::MIN, -300, -1, 0, 2, i16::MAX];
        for w in ints.windows(2) {
            assert!(w[0].pack() < w[1].pack(), "{w:?}");
        }
        let reals = [
            f64::NEG_INFINITY,
            -1e300,
            -1.5,
            -0.0,
            0.0,
            f64::MIN_POSITIVE,
            2.5,
            f64::INFINITY,
        ];
        for w in reals.windows(2) {
            assert!(w[0].pack() < w[1].pack(), "{w:?}");
            assert_eq!(w[0].total_cmp(&w[1]), w[0].pack().cmp(&w[1].pack()));
        }
        for x in reals {
            assert_eq!(f64::unpack(x.pack()).map(f64::to_bits), Some(x.to_bits()));
        }
        let nan = f64::from_bits(0x7ff8_0000_0000_1234);
        assert_eq!(
            f64::unpack(nan.pack()).map(f64::to_bits),
            Some(nan.to_bits())
        );
        for x in [-2.5f32, -0.0, 0.0, 1.0] {
            assert_eq!(f32::unpack(x.pack()).map(f32::to_bits), Some(x.to_bits()));
        }
    }

    #[test]
    fn a_record_makes_a_value_no_larger() {
        // An `i128` already sets the size: a code and a type pointer fit in the same 32 bytes.
        assert_eq!(std::mem::size_of::<crate::value::Value>(), 32);
    }

    #[test]
    fn codes_out_of_range_are_refused() {
        assert_eq!(bool::unpack(2), None);
        assert_eq!(u8::unpack(256), None);
        assert_eq!(i8::unpack(256), None);
    }
}
