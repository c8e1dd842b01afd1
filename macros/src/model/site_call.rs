//! One site macro of the body (`sample!`, `observe!`, `param!`) becoming a call into the
//! handler: its address checked, its distribution's dependencies recorded for the graph.

use quote::{quote, quote_spanned};
use syn::spanned::Spanned;
use syn::visit_mut::VisitMut;
use syn::{Expr, Pat};

use crate::deps::Deps;
use crate::model::rewrite::{Rewriter, SiteSpec};
use crate::site::{ObserveArgs, SampleArgs, SiteArgs};

/// The three site macros.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum SiteMacro {
    /// `sample!`: a random choice.
    Sample,
    /// `observe!`: a scored, given value.
    Observe,
    /// `param!`: a learnable parameter, one value for every record (with or without a prior).
    Param,
}

impl SiteMacro {
    pub(super) fn of(mac: &syn::Macro) -> Option<SiteMacro> {
        let last = mac.path.segments.last()?;
        match last.ident.to_string().as_str() {
            "sample" => Some(SiteMacro::Sample),
            "observe" => Some(SiteMacro::Observe),
            "param" => Some(SiteMacro::Param),
            _ => None,
        }
    }

    pub(super) fn label(self) -> &'static str {
        match self {
            SiteMacro::Sample => "sample!",
            SiteMacro::Observe => "observe!",
            SiteMacro::Param => "param!",
        }
    }
}

/// The arguments of `param!`: `param!(prior = DIST)`, a parameter with a prior (drawn from it
/// outside learning); `param!(init)` or `param!(init, support)`, a site whose distribution is
/// `Param`. Addresses as in `sample!`.
fn param_args(mac: &syn::Macro, krate: &syn::Path) -> syn::Result<SiteArgs> {
    match mac.parse_body::<SampleArgs>() {
        Ok(SampleArgs(mut a)) => {
            a.dist = match a.dist {
                Expr::Assign(assign) if is_prior(&assign.left) => *assign.right,
                init => {
                    let krate = crate::krate::at(krate, init.span());
                    syn::parse_quote_spanned! {init.span()=>
                        #krate::dist::Param::real(#init)?
                    }
                }
            };
            Ok(a)
        }
        Err(single) => mac
            .parse_body::<ObserveArgs>()
            .map(|ObserveArgs(mut a)| {
                let init = a.dist;
                let support = a.value.take();
                let krate = crate::krate::at(krate, init.span());
                a.dist = syn::parse_quote_spanned! {init.span()=>
                    #krate::dist::Param::new(#init, #support)?
                };
                a
            })
            .map_err(|_| single),
    }
}

/// Whether `e` is the word `prior` (the left of `param!(prior = DIST)`).
fn is_prior(e: &Expr) -> bool {
    matches!(e, Expr::Path(p) if p.qself.is_none() && p.path.is_ident("prior"))
}

pub(super) fn simple_binding(pat: &Pat) -> Option<&syn::PatIdent> {
    match pat {
        Pat::Ident(p) if p.subpat.is_none() => Some(p),
        Pat::Type(t) => simple_binding(&t.pat),
        _ => None,
    }
}

impl Rewriter {
    pub(super) fn control_deps(&self) -> Deps {
        let mut d = Deps::default();
        for c in &self.control {
            d.union(c);
        }
        d
    }

    pub(super) fn deps_with_control(&self, e: &Expr) -> Deps {
        let mut d = self.env.deps_of(e);
        d.union(&self.control_deps());
        d
    }

    /// Replaces a `sample!`/`observe!`/`param!` invocation with the call into the handler.
    pub(super) fn site_expr(&mut self, mac: &syn::Macro, kind: SiteMacro) -> Option<Expr> {
        let krate = self.krate.clone();
        let pending = self.pending_name.take();
        let observe = kind == SiteMacro::Observe;
        let parsed: syn::Result<SiteArgs> = if observe {
            mac.parse_body::<ObserveArgs>().map(|a| a.0)
        } else if kind == SiteMacro::Param {
            param_args(mac, &self.krate)
        } else {
            mac.parse_body::<SampleArgs>().map(|a| a.0)
        };
        let mut args = match parsed {
            Ok(a) => a,
            Err(e) => {
                self.errors.push(e);
                return None;
            }
        };
        let what = kind.label();
        let span = mac.path.span();
        if self.closure_depth > 0 {
            self.errors.push(syn::Error::new(
                span,
                format!("`{what}` inside a closure is not supported: sites must be in the model body itself (write a loop instead)"),
            ));
            return None;
        }
        let name = match (&args.name, pending) {
            (Some(lit), _) => {
                let v = lit.value();
                if v.is_empty() || !v.chars().all(|c| c.is_alphanumeric() || c == '_') {
                    self.errors.push(syn::Error::new(
                        lit.span(),
                        "a site name is an identifier, like \"x\" or \"delta\" (put indices in brackets: \"x\"[t] => dist)",
                    ));
                    return None;
                }
                v
            }
            (None, Some((n, _))) => n,
            (None, None) => {
                self.errors.push(syn::Error::new(
                    span,
                    format!("cannot name this site: bind it with `let name = {what}(..)` or give a name: `{what}(\"name\" => ..)`"),
                ));
                return None;
            }
        };
        if let Some(prev) = self.sites.iter().find(|s| s.name == name) {
            let mut e = syn::Error::new(
                args.name.as_ref().map(syn::LitStr::span).unwrap_or(span),
                format!(
                    "duplicate site address `{name}`: another site of this model already has this name; give each site its own name"
                ),
            );
            e.combine(syn::Error::new(
                prev.span,
                format!("the first site named `{name}` is here"),
            ));
            self.errors.push(e);
            return None;
        }
        let index_exprs: Vec<Expr> = args
            .index
            .take()
            .map(|p| p.into_iter().collect())
            .unwrap_or_default();
        if index_exprs.len() > 3 {
            self.errors.push(syn::Error::new(
                index_exprs[3].span(),
                "a site index has at most three components",
            ));
            return None;
        }
        if self.loop_depth > 0 && index_exprs.is_empty() {
            self.errors.push(syn::Error::new(
                span,
                format!("site `{name}` is inside a loop, so each iteration needs its own address: give it an index, e.g. `{what}([t] => ..)`"),
            ));
            return None;
        }
        let mut deps = self.deps_with_control(&args.dist);
        deps.sites.remove(&name);
        // Rewrite nested returns in the user's expressions.
        self.visit_expr_mut(&mut args.dist);
        if let Some(v) = args.value.as_mut() {
            self.visit_expr_mut(v);
        }
        let i = self.sites.len();
        self.sites.push(SiteSpec {
            name,
            kind,
            indexed: !index_exprs.is_empty(),
            // At most three components: checked above.
            arity: u8::try_from(index_exprs.len()).unwrap_or(3),
            deps,
            span,
        });
        let h = &self.handler;
        let sites = &self.sites_static;
        let index = if index_exprs.is_empty() {
            quote!(#krate::__private::Index::NONE)
        } else {
            let comps = index_exprs.iter().map(|e| {
                let krate = crate::krate::at(&krate, e.span());
                quote_spanned!(e.span()=> #krate::__private::IndexComponent::component(#e))
            });
            quote!(#krate::__private::index(&#sites[#i], &[#(#comps),*])?)
        };
        let dist = &args.dist;
        let krate_at_dist = crate::krate::at(&krate, dist.span());
        // `Dist::new(..)?`, the usual form: a constructor error is returned naming the site.
        let dist_value = match dist {
            Expr::Try(t) => {
                let inner = &t.expr;
                quote_spanned! {dist.span()=>
                    match #inner {
                        ::core::result::Result::Ok(d) => d,
                        ::core::result::Result::Err(e) => {
                            return ::core::result::Result::Err(#krate_at_dist::__private::at_site(
                                e,
                                &#sites[#i],
                                __cardespot_ix,
                            ));
                        }
                    }
                }
            }
            _ => quote!(#dist),
        };
        let tokens = if let Some(value) = &args.value {
            quote_spanned! {dist.span()=>
                {
                    let __cardespot_ix = #index;
                    let __cardespot_d = #dist_value;
                    #krate_at_dist::__private::observe(&mut *#h, &#sites[#i], __cardespot_ix, __cardespot_d, #value)?
                }
            }
        } else {
            quote_spanned! {dist.span()=>
                {
                    let __cardespot_ix = #index;
                    let __cardespot_d = #dist_value;
                    #krate_at_dist::__private::sample(&mut *#h, &#sites[#i], __cardespot_ix, __cardespot_d)?
                }
            }
        };
        match syn::parse2(tokens) {
            Ok(e) => Some(e),
            Err(e) => {
                self.errors.push(e);
                None
            }
        }
    }
}
