//! The emit phase of `#[model]`: the signature checked, the arguments turned into the model
//! type's fields, the rewritten body wrapped in its `Model` impl, and the site table and graph
//! emitted as statics (or, when the body has an error, the model type with no sites, so that
//! only the culprit is reported).

use std::collections::BTreeSet;

use proc_macro2::{Span, TokenStream};
use quote::{format_ident, quote, quote_spanned};
use syn::spanned::Spanned;
use syn::visit_mut::VisitMut;
use syn::{
    FnArg, GenericArgument, GenericParam, Ident, ItemFn, Lifetime, LifetimeParam, Pat,
    PathArguments, ReturnType, Stmt, Type, TypeParamBound,
};

use super::rewrite::Rewriter;
use super::site_call::SiteMacro;
use crate::deps::Deps;

/// Names elided lifetimes in argument types (`&T`, `'_`) so the model struct can hold them.
struct NameLifetimes {
    fresh: Vec<Lifetime>,
}

impl NameLifetimes {
    fn next(&mut self, span: Span) -> Lifetime {
        let lt = Lifetime::new(&format!("'__cardespot_{}", self.fresh.len()), span);
        self.fresh.push(lt.clone());
        lt
    }
}

impl VisitMut for NameLifetimes {
    fn visit_type_reference_mut(&mut self, r: &mut syn::TypeReference) {
        match &r.lifetime {
            None => r.lifetime = Some(self.next(r.and_token.span)),
            Some(l) if l.ident == "_" => r.lifetime = Some(self.next(l.span())),
            _ => {}
        }
        syn::visit_mut::visit_type_reference_mut(self, r);
    }
    fn visit_lifetime_mut(&mut self, l: &mut Lifetime) {
        if l.ident == "_" {
            *l = self.next(l.span());
        }
    }
}

fn camel_case(s: &str) -> String {
    s.split('_')
        .filter(|p| !p.is_empty())
        .map(|p| {
            let mut c = p.chars();
            match c.next() {
                Some(f) => f.to_uppercase().collect::<String>() + c.as_str(),
                None => String::new(),
            }
        })
        .collect()
}

/// `Result<T>` / `Result<T, E>` → `Some(T)`.
fn result_ok_type(ty: &Type) -> Option<Type> {
    let Type::Path(p) = ty else { return None };
    let last = p.path.segments.last()?;
    if last.ident != "Result" {
        return None;
    }
    let PathArguments::AngleBracketed(a) = &last.arguments else {
        return None;
    };
    match a.args.first()? {
        GenericArgument::Type(t) => Some(t.clone()),
        _ => None,
    }
}

/// The model type and its impls for `func`, or the errors that leave no type to emit.
pub(super) fn expand_fn(
    mut func: ItemFn,
    type_name: Option<Ident>,
    krate: syn::Path,
) -> Result<TokenStream, Vec<syn::Error>> {
    let mut errors = Vec::new();
    let sig = &func.sig;
    if let Some(a) = &sig.asyncness {
        errors.push(syn::Error::new(a.span, "a model cannot be `async`"));
    }
    if let Some(c) = &sig.constness {
        errors.push(syn::Error::new(c.span, "a model cannot be `const`"));
    }
    if let Some(v) = &sig.variadic {
        errors.push(syn::Error::new_spanned(v, "a model cannot be variadic"));
    }

    // Arguments become fields.
    let mut namer = NameLifetimes { fresh: Vec::new() };
    let mut fields: Vec<(Ident, Type, bool)> = Vec::new();
    for arg in &sig.inputs {
        match arg {
            FnArg::Receiver(r) => errors.push(syn::Error::new_spanned(
                r,
                "a model is a free function: `self` arguments are not supported (pass the value as an ordinary argument)",
            )),
            FnArg::Typed(pt) => match &*pt.pat {
                Pat::Ident(pi) if pi.subpat.is_none() && pi.by_ref.is_none() => {
                    let mut ty = (*pt.ty).clone();
                    if let Type::ImplTrait(_) = ty {
                        errors.push(syn::Error::new_spanned(
                            &pt.ty,
                            "`impl Trait` arguments are not supported in a model: use a named generic parameter",
                        ));
                        // Not a field: the model type is then not emitted (its field could not
                        // have this type).
                        continue;
                    }
                    namer.visit_type_mut(&mut ty);
                    fields.push((pi.ident.clone(), ty, pi.mutability.is_some()));
                }
                other => errors.push(syn::Error::new_spanned(
                    other,
                    "unsupported argument pattern in a model: use a plain name (`s: State`)",
                )),
            },
        }
    }

    // The scalar type: a generic parameter bounded by `Real`, else f64.
    let mut real: Option<Ident> = None;
    for p in &sig.generics.params {
        if let GenericParam::Type(tp) = p
            && tp.bounds.iter().any(|b| matches!(b, TypeParamBound::Trait(t) if t.path.segments.last().is_some_and(|s| s.ident == "Real")))
        {
            real = Some(tp.ident.clone());
        }
    }
    let real_ty = match &real {
        Some(r) => quote!(#r),
        None => quote!(f64),
    };

    // Return type.
    let (output, fallible) = match &sig.output {
        ReturnType::Default => (syn::parse_quote!(()), false),
        ReturnType::Type(_, ty) => match result_ok_type(ty) {
            Some(t) => (t, true),
            None => ((**ty).clone(), false),
        },
    };

    let fn_name = sig.ident.clone();
    let fn_name_str = fn_name.to_string();
    let struct_name = type_name
        .unwrap_or_else(|| format_ident!("{}", camel_case(&fn_name_str), span = fn_name.span()));
    let sites_static = format_ident!("__CARDESPOT_SITES_{}", fn_name_str.to_uppercase());
    let graph_static = format_ident!("__CARDESPOT_GRAPH_{}", fn_name_str.to_uppercase());
    let handler = Ident::new("__cardespot_handler", Span::mixed_site());

    let args = fields.iter().map(|(i, _, _)| i.to_string()).collect();
    let mut rw = Rewriter::new(
        args,
        handler.clone(),
        sites_static.clone(),
        !fallible,
        krate.clone(),
    );
    // The body's own scope stays open until its tail expression's dependencies are read.
    rw.env.push();
    rw.visit_stmts(&mut func.block);
    if let Some(Stmt::Expr(tail, None)) = func.block.stmts.last() {
        let d = rw.env.deps_of(tail);
        rw.output_deps.union(&d);
    }
    rw.env.pop();
    errors.append(&mut rw.errors);
    // On an error in the body the model type is still emitted, with no sites and a body that
    // never runs, so that only the culprit is reported and not every use of the model. An
    // argument that could not become a field changes the signature: then nothing is emitted.
    let failed = !errors.is_empty();
    if failed && fields.len() != sig.inputs.len() {
        return Err(errors);
    }
    if failed {
        rw.sites.clear();
        rw.output_deps = Deps::default();
    }

    // Generics of the struct: the function's, plus the named elided lifetimes.
    let mut generics = sig.generics.clone();
    for lt in &namer.fresh {
        generics
            .params
            .insert(0, GenericParam::Lifetime(LifetimeParam::new(lt.clone())));
    }
    let (impl_g, ty_g, where_c) = generics.split_for_impl();
    let type_params: Vec<&Ident> = generics.type_params().map(|t| &t.ident).collect();
    let phantom_field = if type_params.is_empty() {
        quote!()
    } else {
        quote!(#[doc(hidden)] pub __cardespot_phantom: ::core::marker::PhantomData<fn() -> (#(#type_params,)*)>,)
    };
    let phantom_init = if type_params.is_empty() {
        quote!()
    } else {
        quote!(__cardespot_phantom: ::core::marker::PhantomData,)
    };

    let vis = &func.vis;
    let attrs = &func.attrs;
    let field_decls = fields.iter().map(|(i, t, _)| {
        let doc = format!("The argument `{i}`.");
        quote_spanned!(t.span()=> #[doc = #doc] pub #i: #t,)
    });
    let params = fields.iter().map(|(i, t, _)| quote!(#i: #t));
    let field_names: Vec<&Ident> = fields.iter().map(|(i, _, _)| i).collect();
    let unpack = fields.iter().map(|(i, t, m)| {
        let mt = if *m { quote!(mut) } else { quote!() };
        let krate = crate::krate::at(&krate, t.span());
        quote_spanned!(t.span()=> let #mt #i: #t = #krate::__private::argument(&self.#i);)
    });

    let site_infos = rw.sites.iter().map(|s| {
        let name = &s.name;
        let kind = match s.kind {
            SiteMacro::Observe => quote!(#krate::__private::SiteKind::Observe),
            SiteMacro::Sample => quote!(#krate::__private::SiteKind::Sample),
            SiteMacro::Param => quote!(#krate::__private::SiteKind::Param),
        };
        let indexed = s.indexed;
        let arity = s.arity;
        let parents = s.deps.sites.iter();
        let args = s.deps.args.iter();
        quote! {
            #krate::__private::SiteInfo {
                name: #name,
                kind: #kind,
                indexed: #indexed,
                arity: #arity,
                parents: &[#(#parents),*],
                arguments: &[#(#args),*],
            }
        }
    });
    let n_sites = rw.sites.len();
    let arg_names: Vec<String> = fields.iter().map(|(i, _, _)| i.to_string()).collect();
    let out_parents: BTreeSet<&String> = rw.output_deps.sites.iter().collect();
    let out_parents = out_parents.into_iter();

    let block = &func.block;
    let body = if failed {
        quote!(::core::unreachable!(
            "`#[model]` reported a compile error in this function"
        ))
    } else if fallible {
        quote!(#block)
    } else {
        quote!(::core::result::Result::Ok(#block))
    };
    let doc_struct = format!(
        "The model built by [`{fn_name_str}`] (`#[model]`): its bound arguments. Run it with a handler stack or an inference runner."
    );

    let reported = errors.iter().map(syn::Error::to_compile_error);
    Ok(quote! {
        #(#reported)*

        #[doc = #doc_struct]
        #[derive(Clone, Copy)]
        #vis struct #struct_name #impl_g #where_c {
            #(#field_decls)*
            #phantom_field
        }

        #(#attrs)*
        #[must_use = "a model does nothing until a runner executes it"]
        #vis fn #fn_name #impl_g (#(#params),*) -> #struct_name #ty_g #where_c {
            #struct_name { #(#field_names,)* #phantom_init }
        }

        #[doc(hidden)]
        #[allow(non_upper_case_globals)]
        static #sites_static: [#krate::__private::SiteInfo; #n_sites] = [#(#site_infos),*];

        #[doc(hidden)]
        #[allow(non_upper_case_globals)]
        static #graph_static: #krate::__private::Graph = #krate::__private::Graph {
            model: #fn_name_str,
            arguments: &[#(#arg_names),*],
            sites: &#sites_static,
            output_parents: &[#(#out_parents),*],
        };

        impl #impl_g #krate::__private::ModelInfo for #struct_name #ty_g #where_c {
            fn graph(&self) -> &'static #krate::__private::Graph {
                &#graph_static
            }
        }

        impl #impl_g ::core::fmt::Debug for #struct_name #ty_g #where_c {
            /// The model's name and arguments' names (the arguments need not be `Debug`).
            fn fmt(&self, f: &mut ::core::fmt::Formatter<'_>) -> ::core::fmt::Result {
                f.debug_struct(#fn_name_str)
                    .field("arguments", &#graph_static.arguments)
                    .finish_non_exhaustive()
            }
        }

        impl #impl_g #krate::__private::Model<#real_ty> for #struct_name #ty_g #where_c {
            type Output = #output;

            #[allow(unused_mut, unused_variables, unreachable_code, clippy::needless_return, clippy::let_and_return)]
            #[inline(always)]
            fn run<__CardespotH: #krate::__private::Handler<#real_ty>>(
                &self,
                #handler: &mut __CardespotH,
            ) -> #krate::__private::Result<#output> {
                #(#unpack)*
                #body
            }
        }
    })
}
