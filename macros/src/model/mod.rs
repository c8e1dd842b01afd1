//! `#[model]`: parse (here) → rewrite the body's sites ([`rewrite`], with the dependency
//! analysis of `crate::deps`) → emit the model type ([`emit`]).

mod emit;
mod rewrite;
mod site_call;

use proc_macro2::TokenStream;
use syn::{Expr, Ident, ItemFn};

pub(crate) fn expand(attr: TokenStream, item: TokenStream) -> TokenStream {
    let type_name = match parse_type_name(attr) {
        Ok(n) => n,
        Err(e) => return e.to_compile_error(),
    };
    let func: ItemFn = match syn::parse2(item) {
        Ok(f) => f,
        Err(e) => return e.to_compile_error(),
    };
    match emit::expand_fn(func, type_name) {
        Ok(t) => t,
        Err(errors) => {
            let mut out = TokenStream::new();
            for e in errors {
                out.extend(e.to_compile_error());
            }
            out
        }
    }
}

/// The optional `name = TypeName` argument: the model type's name.
fn parse_type_name(attr: TokenStream) -> syn::Result<Option<Ident>> {
    if attr.is_empty() {
        return Ok(None);
    }
    let usage = "`#[model]` takes one optional argument, `#[model(name = TypeName)]`: the name \
                 of the model's type (by default the function's name in CamelCase, which clashes \
                 with a type of that name in the same module)";
    let meta: syn::MetaNameValue =
        syn::parse2(attr.clone()).map_err(|_| syn::Error::new_spanned(&attr, usage))?;
    if !meta.path.is_ident("name") {
        return Err(syn::Error::new_spanned(&meta.path, usage));
    }
    match &meta.value {
        Expr::Path(p) if p.qself.is_none() => p
            .path
            .get_ident()
            .cloned()
            .map(Some)
            .ok_or_else(|| syn::Error::new_spanned(&meta.value, usage)),
        other => Err(syn::Error::new_spanned(other, usage)),
    }
}
