//! Parsing the arguments of `sample!` and `observe!`.
//!
//! ```text
//! sample!(DIST)                    // name from the `let` binding
//! sample!("name" => DIST)          // explicit name
//! sample!([i, j] => DIST)          // indexed, name from the binding
//! sample!("name"[i] => DIST)       // both
//! observe!(DIST, VALUE)            // same address forms, then the observed value
//! ```

use syn::parse::{Parse, ParseStream};
use syn::punctuated::Punctuated;
use syn::{Expr, LitStr, Token, bracketed};

type Address = (Option<LitStr>, Option<Punctuated<Expr, Token![,]>>);

pub(crate) struct SiteArgs {
    pub name: Option<LitStr>,
    pub index: Option<Punctuated<Expr, Token![,]>>,
    pub dist: Expr,
    pub value: Option<Expr>,
}

fn parse_address(input: ParseStream) -> syn::Result<Address> {
    let name = if input.peek(LitStr) {
        Some(input.parse::<LitStr>()?)
    } else {
        None
    };
    let index = if input.peek(syn::token::Bracket) {
        let content;
        bracketed!(content in input);
        Some(Punctuated::parse_terminated(&content)?)
    } else {
        None
    };
    if name.is_none() && index.is_none() {
        return Err(input.error("no address"));
    }
    input.parse::<Token![=>]>()?;
    Ok((name, index))
}

pub(crate) fn parse_site(input: ParseStream, observe: bool) -> syn::Result<SiteArgs> {
    let fork = input.fork();
    let (name, index) = match parse_address(&fork) {
        Ok(addr) => {
            use syn::parse::discouraged::Speculative;
            input.advance_to(&fork);
            addr
        }
        Err(_) => (None, None),
    };
    if input.is_empty() {
        return Err(input.error(if observe {
            "expected a distribution and a value: `observe!(dist, value)`"
        } else {
            "expected a distribution: `sample!(dist)`"
        }));
    }
    let dist: Expr = input.parse()?;
    let value = if observe {
        input.parse::<Token![,]>().map_err(|_| {
            syn::Error::new(
                input.span(),
                "expected `, value` after the distribution: `observe!(dist, value)`",
            )
        })?;
        Some(input.parse::<Expr>()?)
    } else {
        None
    };
    let _ = input.parse::<Option<Token![,]>>()?;
    if !input.is_empty() {
        return Err(input.error("unexpected tokens after the site's arguments"));
    }
    Ok(SiteArgs {
        name,
        index,
        dist,
        value,
    })
}

pub(crate) struct SampleArgs(pub SiteArgs);
pub(crate) struct ObserveArgs(pub SiteArgs);

impl Parse for SampleArgs {
    fn parse(input: ParseStream) -> syn::Result<Self> {
        parse_site(input, false).map(SampleArgs)
    }
}

impl Parse for ObserveArgs {
    fn parse(input: ParseStream) -> syn::Result<Self> {
        parse_site(input, true).map(ObserveArgs)
    }
}
