//! Where the `cardespot` crate is, for the generated code: `::cardespot` by default, or the
//! path a `crate = "..."` argument gives (a renamed dependency, or a crate that re-exports
//! `cardespot` to its own users), as serde's `#[serde(crate = "...")]` does.

use syn::meta::ParseNestedMeta;
use syn::{Attribute, LitStr, Path};

/// `::cardespot`.
pub(crate) fn default_path() -> Path {
    syn::parse_quote!(::cardespot)
}

/// The path in `crate = "path"`.
pub(crate) fn parse_value(meta: &ParseNestedMeta<'_>) -> syn::Result<Path> {
    let s: LitStr = meta.value()?.parse()?;
    s.parse::<Path>().map_err(|_| {
        syn::Error::new_spanned(
            &s,
            "`crate = \"...\"` takes a path, like `\"::my_crate::cardespot\"`",
        )
    })
}

/// The path an item's `#[helper(crate = "path")]` gives, or the default; other arguments of
/// the helper attribute on the item itself are errors.
pub(crate) fn from_attrs(attrs: &[Attribute], helper: &str) -> syn::Result<Path> {
    let mut path = default_path();
    for attr in attrs.iter().filter(|a| a.path().is_ident(helper)) {
        attr.parse_nested_meta(|meta| {
            if meta.path.is_ident("crate") {
                path = parse_value(&meta)?;
                Ok(())
            } else {
                Err(meta.error(format!(
                    "expected `#[{helper}(crate = \"path\")]` on the type"
                )))
            }
        })?;
    }
    Ok(path)
}

/// The crate path with every token at `span`: for code generated `quote_spanned!` at a user's
/// expression, so that an error in it points there as it would with a path written inline.
pub(crate) fn at(path: &Path, span: proc_macro2::Span) -> proc_macro2::TokenStream {
    quote::ToTokens::to_token_stream(path)
        .into_iter()
        .map(|mut t| {
            t.set_span(span);
            t
        })
        .collect()
}
