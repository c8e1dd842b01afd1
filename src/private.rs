//! Items the `#[model]` expansion uses. Not a public API.

pub use crate::effects::{Graph, Handler, Index, Model, ModelInfo, SiteInfo, SiteKind};
pub use crate::error::{Error, Result};
pub use crate::real::Real;

use crate::dist::Distribution;
use crate::effects::{Addr, AddrKey, Msg, ValueSource};

/// What a `#[model]` argument must be: `Copy`, because the model struct holds its arguments
/// and copies them into every run.
#[diagnostic::on_unimplemented(
    message = "a `#[model]` argument must be `Copy`, and `{Self}` is not",
    label = "this argument is copied into every run of the model",
    note = "pass it by reference instead (`&{Self}`, or a slice `&[T]` for a vector) and keep \
            the data alive outside the model"
)]
pub trait ModelArgument: Copy {}

impl<T: Copy> ModelArgument for T {}

/// A copy of a model argument (the check behind [`ModelArgument`]'s message).
#[inline(always)]
pub fn argument<T: ModelArgument>(x: &T) -> T {
    *x
}

/// Sends a `sample!` site through the handler and returns the value the model receives.
#[inline(always)]
pub fn sample<R: Real, H: Handler<R>, D: Distribution<R>>(
    handler: &mut H,
    site: &'static SiteInfo,
    index: Index,
    dist: D,
) -> Result<D::Value> {
    let mut msg = Msg::new(Addr { site, index }, &dist);
    handler.sample(&mut msg)?;
    finish(&mut msg)
}

/// Sends an `observe!` site through the handler and returns the value the model receives.
#[inline(always)]
pub fn observe<R: Real, H: Handler<R>, D: Distribution<R>>(
    handler: &mut H,
    site: &'static SiteInfo,
    index: Index,
    dist: D,
    value: D::Value,
) -> Result<D::Value> {
    let mut msg = Msg::new(Addr { site, index }, &dist);
    msg.set_value(value, ValueSource::Evidence);
    handler.sample(&mut msg)?;
    finish(&mut msg)
}

#[inline(always)]
fn finish<R: Real, D: Distribution<R>>(msg: &mut Msg<'_, D, R>) -> Result<D::Value> {
    match msg.take_received() {
        Some(v) => Ok(v),
        None => Err(no_value(msg.addr)),
    }
}

#[cold]
#[inline(never)]
fn no_value(addr: Addr) -> Error {
    Error::InvalidQuery(format!(
        "no handler gave site `{addr}` a value (a custom base handler must give it one with `msg.set_value`)"
    ))
}

/// A distribution constructor's error at a site, naming the site (the `?` in
/// `sample!(Bernoulli::new(p)?)`); other errors pass through unchanged.
#[cold]
#[inline(never)]
pub fn at_site<E: Into<Error>>(error: E, site: &'static SiteInfo, index: Index) -> Error {
    error.into().edit_parameter(|_, reason| {
        *reason = format!("{reason} (at site `{}`)", Addr { site, index });
    })
}

/// Converts an index expression to a component of a site index, without loss: the range
/// check happens in [`index`], which names the site.
pub trait IndexComponent {
    /// The component, widened to `i128` (every supported integer type fits).
    fn component(self) -> i128;
}

macro_rules! index_component {
    ($($t:ty),*) => {$(
        impl IndexComponent for $t {
            #[inline(always)]
            fn component(self) -> i128 {
                // Lossless: every listed type is at most 64 bits wide.
                self as i128
            }
        }
    )*};
}
index_component!(usize, isize, u64, i64, u32, i32, u16, i16, u8, i8);

/// Builds the index of a visit of `site`.
///
/// # Errors
/// [`Error::InvalidIndex`] when a component lies outside `0..=u32::MAX`: a negative or huge
/// index would otherwise alias another address (`x[-1]` and `x[4294967295]`).
#[inline(always)]
pub fn index(site: &'static SiteInfo, components: &[i128]) -> Result<Index> {
    let mut ix = [0u32; 3];
    for (position, (&c, slot)) in components.iter().zip(ix.iter_mut()).enumerate() {
        *slot = match u32::try_from(c) {
            Ok(v) => v,
            Err(_) => return Err(bad_index(site, position, c)),
        };
    }
    Ok(Index::new(&ix[..components.len().min(3)]).unwrap_or(Index::NONE))
}

#[cold]
#[inline(never)]
fn bad_index(site: &'static SiteInfo, position: usize, value: i128) -> Error {
    Error::InvalidIndex {
        site: site.name,
        position,
        value: value.to_string(),
    }
}

/// The key of an address written in `values!`, already checked at compile time by
/// [`checked_addr`]. A name that check lets through and the parser refuses (non-ASCII
/// characters that are not alphanumeric) becomes a key no site has, so the query reports it as
/// an unknown site: never a panic.
pub fn addr_key(text: &str) -> AddrKey {
    match AddrKey::parse(text) {
        Ok(k) => k,
        Err(_) => AddrKey {
            name: text.trim().to_string(),
            index: Index::NONE,
        },
    }
}

/// `text` if it is a well-formed address (`name`, `name[i]`, `name[i, j]`, `name[i][j]`, at
/// most three components of at most `u32::MAX`); otherwise a panic, which in the `const` block
/// `values!` puts it in is a compile error saying what is wrong.
pub const fn checked_addr(text: &'static str) -> &'static str {
    let b = text.as_bytes();
    let mut open = 0;
    while open < b.len() && b[open] != b'[' {
        open += 1;
    }
    let (name, _) = b.split_at(open);
    let name = name.trim_ascii();
    if name.is_empty() {
        panic!("malformed address in `values!`: a site name is a Rust identifier, like `x`");
    }
    let mut i = 0;
    while i < name.len() {
        let c = name[i];
        if !(c.is_ascii_alphanumeric() || c == b'_' || c >= 0x80) {
            panic!(
                "malformed address in `values!`: a site name is a Rust identifier, like `x` or \
                 `delta`"
            );
        }
        i += 1;
    }
    // Index components: `[i, j]`, or `[i][j]`.
    let mut at = open;
    let mut components = 0;
    while at < b.len() {
        if b[at] != b'[' {
            panic!("malformed address in `values!`: write the index as `name[i]` or `name[i, j]`");
        }
        at += 1;
        loop {
            // One component: spaces, an optional `+`, digits, spaces.
            while at < b.len() && b[at].is_ascii_whitespace() {
                at += 1;
            }
            if at < b.len() && b[at] == b'+' {
                at += 1;
            }
            let mut value: u64 = 0;
            let mut digits = 0;
            while at < b.len() && b[at].is_ascii_digit() {
                value = value * 10 + (b[at] - b'0') as u64;
                if value > u32::MAX as u64 {
                    panic!(
                        "malformed address in `values!`: an index component is at most 2^32 − 1"
                    );
                }
                digits += 1;
                at += 1;
            }
            while at < b.len() && b[at].is_ascii_whitespace() {
                at += 1;
            }
            if digits == 0 {
                panic!(
                    "malformed address in `values!`: index components are non-negative integers"
                );
            }
            components += 1;
            if at < b.len() && b[at] == b',' {
                at += 1;
                continue;
            }
            if at < b.len() && b[at] == b']' {
                at += 1;
                break;
            }
            panic!("malformed address in `values!`: write the index as `name[i]` or `name[i, j]`");
        }
    }
    if components > 3 {
        panic!("malformed address in `values!`: an index has at most three components");
    }
    text
}

#[cfg(test)]
mod address_tests {
    use super::{AddrKey, checked_addr};

    #[test]
    fn the_compile_time_check_accepts_what_the_parser_accepts() {
        let texts = [
            "x",
            "x[3]",
            " x [ 1 , 2 ]",
            "x[1][2]",
            "x[+4]",
            "x[4294967295]",
            "a_b9[0,1,2]",
            "x[0][1][2]",
            "",
            "  ",
            "[1]",
            "x[",
            "x[]",
            "x[1,]",
            "x[-1]",
            "x[4294967296]",
            "x[1]]",
            "x[1][",
            "x[1,2,3,4]",
            "x[1][2][3][4]",
            "x y",
            "x[1]z",
            "x[a]",
            "x-y",
            "x[1 2]",
            "x[1\u{a0}]",
            "\u{b}x",
            "\tx [2]\n",
        ];
        for t in texts {
            let parsed = AddrKey::parse(t).is_ok();
            let checked = std::panic::catch_unwind(|| checked_addr(t)).is_ok();
            assert_eq!(parsed, checked, "{t:?}: parser {parsed}, check {checked}");
        }
    }
}
