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
    if let Some(v) = msg.intervention.take() {
        return Ok(v);
    }
    match msg.value.take() {
        Some(v) => Ok(v),
        None => Err(no_value(&msg.addr)),
    }
}

#[cold]
#[inline(never)]
fn no_value(addr: &Addr) -> Error {
    Error::InvalidQuery(format!(
        "no handler gave site `{addr}` a value (a custom base handler must set `msg.value`)"
    ))
}

/// A distribution constructor's error at a site, naming the site (the `?` in
/// `sample!(Bernoulli::new(p)?)`); other errors pass through unchanged.
#[cold]
#[inline(never)]
pub fn at_site<E: Into<Error>>(error: E, site: &'static SiteInfo, index: Index) -> Error {
    match error.into() {
        Error::InvalidParameter {
            dist,
            param,
            reason,
        } => Error::InvalidParameter {
            dist,
            param,
            reason: format!("{reason} (at site `{}`)", Addr { site, index }),
        },
        other => other,
    }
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
    Ok(Index::new(&ix[..components.len().min(3)]))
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

/// Parses an address written in `values!`.
///
/// # Panics
/// When the address does not parse.
pub fn addr_key(text: &str) -> AddrKey {
    match AddrKey::parse(text) {
        Ok(k) => k,
        Err(e) => panic!("{e}"),
    }
}
