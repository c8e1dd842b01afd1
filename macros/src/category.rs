//! `#[derive(Category)]` for fieldless enums.

use proc_macro2::TokenStream;
use quote::quote;
use syn::{Data, DeriveInput, Fields, LitStr};

pub(crate) fn expand(input: TokenStream) -> TokenStream {
    crate::derive::derive(input, "Category", expand_enum)
}

fn expand_enum(input: &DeriveInput) -> syn::Result<TokenStream> {
    let Data::Enum(data) = &input.data else {
        return Err(syn::Error::new_spanned(
            &input.ident,
            "`Category` can only be derived for a fieldless enum; for a struct, derive `SiteValue`",
        ));
    };
    if data.variants.is_empty() {
        return Err(syn::Error::new_spanned(
            &input.ident,
            "`Category` needs at least one variant",
        ));
    }
    let mut idents = Vec::new();
    let mut labels = Vec::new();
    for v in &data.variants {
        if !matches!(v.fields, Fields::Unit) {
            return Err(syn::Error::new_spanned(
                &v.fields,
                "`Category` variants cannot have fields",
            ));
        }
        let mut label = v.ident.to_string();
        for attr in &v.attrs {
            if attr.path().is_ident("category") {
                attr.parse_nested_meta(|meta| {
                    if meta.path.is_ident("label") {
                        let s: LitStr = meta.value()?.parse()?;
                        label = s.value();
                        Ok(())
                    } else {
                        Err(meta.error("expected `label = \"...\"`"))
                    }
                })?;
            }
        }
        idents.push(v.ident.clone());
        labels.push(label);
    }
    let krate = crate::krate::from_attrs(&input.attrs, "category")?;
    let name = &input.ident;
    let vis = &input.vis;
    let name_str = name.to_string();
    let all_doc = format!("Every `{name_str}`, in index order.");
    let count = idents.len();
    let indices: Vec<usize> = (0..count).collect();
    // The fewest bits that hold every index.
    let bits = usize::BITS - count.saturating_sub(1).leading_zeros();
    Ok(quote! {
        impl #name {
            // One static, so that a value of this type is recognised by its address first.
            #[doc(hidden)]
            const __CARDESPOT_TYPE: &'static #krate::value::FiniteType = {
                static TYPE: #krate::value::FiniteType = #krate::value::FiniteType {
                    name: #name_str,
                    labels: &[#(#labels),*],
                };
                &TYPE
            };
            #[doc = #all_doc]
            #vis const ALL: [#name; #count] = [#(#name::#idents),*];

            /// The value's label: its variant's name, or its `#[category(label = "...")]`.
            #[inline]
            #vis fn label(self) -> &'static str {
                Self::__CARDESPOT_TYPE.labels[#krate::value::Category::index(self)]
            }
        }
        impl #krate::value::SiteValue for #name {
            const TYPE_NAME: &'static str = #name_str;
            #[inline]
            fn to_value(&self) -> #krate::value::Value {
                #krate::value::Value::Finite {
                    index: #krate::value::Category::index(*self) as u32,
                    ty: Self::__CARDESPOT_TYPE,
                }
            }
            #[inline]
            fn from_value(value: &#krate::value::Value) -> ::core::option::Option<Self> {
                match value {
                    #krate::value::Value::Finite { index, ty }
                        if ::core::ptr::eq(*ty, Self::__CARDESPOT_TYPE)
                            || (ty.name == #name_str && ty.labels.len() == #count) =>
                    {
                        <Self as #krate::value::Category>::from_index(*index as usize)
                    }
                    _ => ::core::option::Option::None,
                }
            }
        }
        impl #krate::value::Packed for #name {
            const TYPE_NAME: &'static str = #name_str;
            const BITS: u32 = #bits;
            #[inline]
            fn pack(&self) -> u128 {
                #krate::value::Category::index(*self) as u128
            }
            #[inline]
            fn unpack(code: u128) -> ::core::option::Option<Self> {
                <Self as #krate::value::Category>::from_index(
                    usize::try_from(code).ok()?,
                )
            }
        }
        impl #krate::value::Category for #name {
            const COUNT: ::core::option::Option<usize> = ::core::option::Option::Some(#count);
            #[inline]
            fn index(self) -> usize {
                match self {
                    #(#name::#idents => #indices,)*
                }
            }
            #[inline]
            fn from_index(i: usize) -> ::core::option::Option<Self> {
                Self::ALL.get(i).copied()
            }
        }
    })
}
