//! `#[derive(SiteValue)]` for structs whose fields are `Packed`: the struct becomes a
//! `Value::Record`, its fields' codes side by side in one `u128`.

use proc_macro2::TokenStream;
use quote::{format_ident, quote, quote_spanned};
use syn::spanned::Spanned;
use syn::{Data, DeriveInput, Fields};

pub(crate) fn expand(input: TokenStream) -> TokenStream {
    crate::derive::derive(input, "SiteValue", expand_struct)
}

fn expand_struct(input: &DeriveInput) -> syn::Result<TokenStream> {
    let Data::Struct(data) = &input.data else {
        return Err(syn::Error::new_spanned(
            &input.ident,
            "`SiteValue` can be derived for a struct; for a fieldless enum, derive `Category`",
        ));
    };
    let krate = crate::krate::from_attrs(&input.attrs, "site_value")?;
    let name = &input.ident;
    let name_str = name.to_string();
    let field_types: Vec<&syn::Type> = data.fields.iter().map(|f| &f.ty).collect();
    // Each field's `Packed` impl, spanned at the field's type: a type that is not `Packed` is
    // reported once, there.
    let types: Vec<TokenStream> = field_types
        .iter()
        .map(|t| {
            let krate = crate::krate::at(&krate, t.span());
            quote_spanned!(t.span()=> <#t as #krate::value::Packed>)
        })
        .collect();
    let temps: Vec<_> = (0..types.len())
        .map(|i| format_ident!("__f{}", i))
        .collect();
    // How the fields are read out of `self` and how `Self` is rebuilt from the temporaries.
    let (accesses, build): (Vec<TokenStream>, TokenStream) = match &data.fields {
        Fields::Named(f) => {
            let idents: Vec<_> = f.named.iter().filter_map(|f| f.ident.clone()).collect();
            let build = quote!(#name { #(#idents: #temps),* });
            (idents.iter().map(|i| quote!(self.#i)).collect(), build)
        }
        Fields::Unnamed(f) => {
            let idx: Vec<syn::Index> = (0..f.unnamed.len()).map(syn::Index::from).collect();
            let build = quote!(#name(#(#temps),*));
            (idx.iter().map(|i| quote!(self.#i)).collect(), build)
        }
        Fields::Unit => (Vec::new(), quote!(#name)),
    };
    let too_wide = format!(
        "the fields of `{name_str}` take more than 128 bits: a struct site value packs its \
         fields into 128 bits; sample the fields as separate sites, or hold them in a vector"
    );
    let rev_types: Vec<_> = types.iter().rev().collect();
    let rev_temps: Vec<_> = temps.iter().rev().collect();
    Ok(quote! {
        impl #name {
            #[doc(hidden)]
            const __CARDESPOT_RECORD: &'static #krate::value::RecordType = {
                static TYPE: #krate::value::RecordType = #krate::value::RecordType {
                    name: #name_str,
                    id: #krate::value::type_id_of::<#name>,
                    fmt: #krate::value::fmt_code::<#name>,
                };
                &TYPE
            };
        }
        impl #krate::value::Packed for #name {
            const TYPE_NAME: &'static str = #name_str;
            const BITS: u32 = 0 #(+ #types::BITS)*;
            #[inline]
            fn pack(&self) -> u128 {
                let __code: u128 = 0;
                #(
                    let __code = #krate::value::push_field(
                        __code,
                        #types::BITS,
                        #types::pack(&#accesses),
                    );
                )*
                __code
            }
            #[inline]
            fn unpack(code: u128) -> ::core::option::Option<Self> {
                #[allow(unused_mut)]
                let mut __code = code;
                #(
                    let #rev_temps = #rev_types::unpack(
                        #krate::value::pop_field(
                            &mut __code,
                            #rev_types::BITS,
                        ),
                    )?;
                )*
                if __code != 0 {
                    return ::core::option::Option::None;
                }
                ::core::option::Option::Some(#build)
            }
        }
        const _: () = ::core::assert!(
            <#name as #krate::value::Packed>::BITS <= 128,
            #too_wide
        );
        impl #krate::value::SiteValue for #name {
            const TYPE_NAME: &'static str = #name_str;
            #[inline]
            fn to_value(&self) -> #krate::value::Value {
                #krate::value::Value::Record {
                    code: #krate::value::Packed::pack(self),
                    ty: Self::__CARDESPOT_RECORD,
                }
            }
            #[inline]
            fn from_value(value: &#krate::value::Value) -> ::core::option::Option<Self> {
                match value {
                    #krate::value::Value::Record { code, ty }
                        if ty.same_type(Self::__CARDESPOT_RECORD) =>
                    {
                        <Self as #krate::value::Packed>::unpack(*code)
                    }
                    _ => ::core::option::Option::None,
                }
            }
        }
    })
}
