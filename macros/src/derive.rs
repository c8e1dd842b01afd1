//! What the two derives share: parsing the item, refusing generics, and turning an error into
//! a compile error at its span.

use proc_macro2::TokenStream;
use syn::DeriveInput;

/// Parses a derive's input and runs `expand` on it, when it has no generic parameters
/// ("`Category` cannot be derived for a generic type"); any error becomes a compile error.
pub(crate) fn derive(
    input: TokenStream,
    trait_name: &str,
    expand: fn(&DeriveInput) -> syn::Result<TokenStream>,
) -> TokenStream {
    let run = || {
        let input: DeriveInput = syn::parse2(input)?;
        if !input.generics.params.is_empty() {
            return Err(syn::Error::new_spanned(
                &input.generics,
                format!("`{trait_name}` cannot be derived for a generic type"),
            ));
        }
        expand(&input)
    };
    run().unwrap_or_else(|e| e.to_compile_error())
}
