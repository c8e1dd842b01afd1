//! `#[model]`: parse (here) → rewrite the body's sites ([`rewrite`], with the dependency
//! analysis of `crate::deps`) → emit the model type ([`emit`]).

mod emit;
mod rewrite;
mod site_call;

use proc_macro2::TokenStream;
use syn::{Expr, Ident, ItemFn};

pub(crate) fn expand(attr: TokenStream, item: TokenStream) -> TokenStream {
    let args = match parse_args(attr) {
        Ok(a) => a,
        Err(e) => return e.to_compile_error(),
    };
    let func: ItemFn = match syn::parse2(item) {
        Ok(f) => f,
        Err(e) => return e.to_compile_error(),
    };
    match emit::expand_fn(func, args.name, args.krate) {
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

/// The attribute's optional arguments.
struct ModelArgs {
    /// `name = TypeName`: the model type's name.
    name: Option<Ident>,
    /// `crate = "path"`: where the `cardespot` crate is (a renamed dependency, a crate that
    /// re-exports it).
    krate: syn::Path,
}

/// `#[model]`, `#[model(name = TypeName)]`, `#[model(crate = "path")]` or both, comma-separated.
fn parse_args(attr: TokenStream) -> syn::Result<ModelArgs> {
    let usage = "`#[model]` takes two optional arguments, `#[model(name = TypeName, crate = \"path\")]`: \
                 the name of the model's type (by default the function's name in CamelCase, \
                 which clashes with a type of that name in the same module), and the path of \
                 the `cardespot` crate (for a renamed dependency or a crate that re-exports it)";
    let mut args = ModelArgs {
        name: None,
        krate: crate::krate::default_path(),
    };
    if attr.is_empty() {
        return Ok(args);
    }
    let parser = syn::meta::parser(|meta| {
        if meta.path.is_ident("name") {
            let value: Expr = meta.value()?.parse()?;
            args.name = match &value {
                Expr::Path(p) if p.qself.is_none() => p.path.get_ident().cloned(),
                _ => None,
            };
            if args.name.is_none() {
                return Err(syn::Error::new_spanned(&value, usage));
            }
            Ok(())
        } else if meta.path.is_ident("crate") {
            args.krate = crate::krate::parse_value(&meta)?;
            Ok(())
        } else {
            Err(meta.error(usage))
        }
    });
    syn::parse::Parser::parse2(parser, attr)?;
    Ok(args)
}
