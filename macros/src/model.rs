//! `#[model]`: parse → validate → rewrite the body → emit the model type.

use std::collections::BTreeSet;

use proc_macro2::{Span, TokenStream};
use quote::{format_ident, quote, quote_spanned};
use syn::spanned::Spanned;
use syn::visit_mut::VisitMut;
use syn::{
    Expr, FnArg, GenericArgument, GenericParam, Ident, ItemFn, Lifetime, LifetimeParam, Pat,
    PathArguments, ReturnType, Stmt, Type, TypeParamBound,
};

use crate::deps::{Deps, Env, root_ident};
use crate::site::{ObserveArgs, SampleArgs, SiteArgs};

pub(crate) fn expand(attr: TokenStream, item: TokenStream) -> TokenStream {
    let type_name = match parse_type_name(attr) {
        Ok(n) => n,
        Err(e) => return e.to_compile_error(),
    };
    let func: ItemFn = match syn::parse2(item) {
        Ok(f) => f,
        Err(e) => return e.to_compile_error(),
    };
    match expand_fn(func, type_name) {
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

struct SiteSpec {
    name: String,
    kind: SiteMacro,
    indexed: bool,
    arity: u8,
    deps: Deps,
    span: Span,
}

struct Rewriter {
    env: Env,
    sites: Vec<SiteSpec>,
    errors: Vec<syn::Error>,
    control: Vec<Deps>,
    loop_depth: usize,
    closure_depth: usize,
    rewrite_returns: bool,
    output_deps: Deps,
    handler: Ident,
    sites_static: Ident,
    pending_name: Option<(String, Span)>,
}

/// The three site macros.
#[derive(Clone, Copy, PartialEq, Eq)]
enum SiteMacro {
    /// `sample!`: a random choice.
    Sample,
    /// `observe!`: a scored, given value.
    Observe,
    /// `param!`: a learnable parameter, one value for every record (with or without a prior).
    Param,
}

impl SiteMacro {
    fn of(mac: &syn::Macro) -> Option<SiteMacro> {
        let last = mac.path.segments.last()?;
        match last.ident.to_string().as_str() {
            "sample" => Some(SiteMacro::Sample),
            "observe" => Some(SiteMacro::Observe),
            "param" => Some(SiteMacro::Param),
            _ => None,
        }
    }

    fn label(self) -> &'static str {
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
fn param_args(mac: &syn::Macro) -> syn::Result<SiteArgs> {
    match mac.parse_body::<SampleArgs>() {
        Ok(SampleArgs(mut a)) => {
            a.dist = match a.dist {
                Expr::Assign(assign) if is_prior(&assign.left) => *assign.right,
                init => syn::parse_quote_spanned! {init.span()=>
                    ::cardespot::dist::Param::real(#init)?
                },
            };
            Ok(a)
        }
        Err(single) => mac
            .parse_body::<ObserveArgs>()
            .map(|ObserveArgs(mut a)| {
                let init = a.dist;
                let support = a.value.take();
                a.dist = syn::parse_quote_spanned! {init.span()=>
                    ::cardespot::dist::Param::new(#init, #support)?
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

fn simple_binding(pat: &Pat) -> Option<&syn::PatIdent> {
    match pat {
        Pat::Ident(p) if p.subpat.is_none() => Some(p),
        Pat::Type(t) => simple_binding(&t.pat),
        _ => None,
    }
}

impl Rewriter {
    fn control_deps(&self) -> Deps {
        let mut d = Deps::default();
        for c in &self.control {
            d.union(c);
        }
        d
    }

    fn deps_with_control(&self, e: &Expr) -> Deps {
        let mut d = self.env.deps_of(e);
        d.union(&self.control_deps());
        d
    }

    /// Replaces a `sample!`/`observe!`/`param!` invocation with the call into the handler.
    fn site_expr(&mut self, mac: &syn::Macro, kind: SiteMacro) -> Option<Expr> {
        let pending = self.pending_name.take();
        let observe = kind == SiteMacro::Observe;
        let parsed: syn::Result<SiteArgs> = if observe {
            mac.parse_body::<ObserveArgs>().map(|a| a.0)
        } else if kind == SiteMacro::Param {
            param_args(mac)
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
            quote!(::cardespot::__private::Index::NONE)
        } else {
            let comps = index_exprs.iter().map(|e| {
                quote_spanned!(e.span()=> ::cardespot::__private::IndexComponent::component(#e))
            });
            quote!(::cardespot::__private::index(&#sites[#i], &[#(#comps),*])?)
        };
        let dist = &args.dist;
        // `Dist::new(..)?`, the usual form: a constructor error is returned naming the site.
        let dist_value = match dist {
            Expr::Try(t) => {
                let inner = &t.expr;
                quote_spanned! {dist.span()=>
                    match #inner {
                        ::core::result::Result::Ok(d) => d,
                        ::core::result::Result::Err(e) => {
                            return ::core::result::Result::Err(::cardespot::__private::at_site(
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
                    ::cardespot::__private::observe(&mut *#h, &#sites[#i], __cardespot_ix, __cardespot_d, #value)?
                }
            }
        } else {
            quote_spanned! {dist.span()=>
                {
                    let __cardespot_ix = #index;
                    let __cardespot_d = #dist_value;
                    ::cardespot::__private::sample(&mut *#h, &#sites[#i], __cardespot_ix, __cardespot_d)?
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

impl VisitMut for Rewriter {
    fn visit_item_mut(&mut self, _i: &mut syn::Item) {
        // Nested items are ordinary Rust; a site macro there hits the fallback `sample!`,
        // which explains itself.
    }

    fn visit_block_mut(&mut self, b: &mut syn::Block) {
        self.env.push();
        self.visit_stmts(b);
        self.env.pop();
    }

    fn visit_local_mut(&mut self, local: &mut syn::Local) {
        self.visit_local(local);
    }

    fn visit_expr_mut(&mut self, e: &mut Expr) {
        self.visit_expr(e);
    }
}

impl Rewriter {
    fn visit_stmts(&mut self, b: &mut syn::Block) {
        for stmt in &mut b.stmts {
            if let Stmt::Macro(m) = stmt
                && SiteMacro::of(&m.mac).is_some()
            {
                let expr = Expr::Macro(syn::ExprMacro {
                    attrs: m.attrs.clone(),
                    mac: m.mac.clone(),
                });
                *stmt = Stmt::Expr(expr, m.semi_token);
            }
            self.visit_stmt_mut(stmt);
        }
    }
}

impl Rewriter {
    fn visit_local(&mut self, local: &mut syn::Local) {
        let Some(init) = local.init.as_mut() else {
            return;
        };
        let direct_site = match &*init.expr {
            Expr::Macro(m) => SiteMacro::of(&m.mac).is_some(),
            _ => false,
        };
        let deps = self.deps_with_control(&init.expr);
        if direct_site {
            match simple_binding(&local.pat) {
                Some(p) => self.pending_name = Some((p.ident.to_string(), p.ident.span())),
                None => {
                    // Only an error when the site has no explicit name; `site_expr` reports it.
                    let has_name = matches!(&*init.expr, Expr::Macro(m) if m.mac.tokens.clone().into_iter().next().is_some_and(|t| matches!(t, proc_macro2::TokenTree::Literal(_))));
                    if !has_name {
                        self.errors.push(syn::Error::new(
                            local.pat.span(),
                            "unsupported pattern for a site: bind the value to a plain name (`let x = sample!(..)`) and destructure it afterwards, or name the site: `sample!(\"name\" => ..)`",
                        ));
                        return;
                    }
                }
            }
        }
        let before = self.sites.len();
        self.visit_expr_mut(&mut init.expr);
        if let Some((_, diverge)) = init.diverge.as_mut() {
            self.visit_expr_mut(diverge);
        }
        let bound = if direct_site {
            // The variable holds the site's value: it depends on that site (named explicitly or
            // after the variable), nothing else.
            let mut d = Deps::default();
            if let Some(site) = self.sites.get(before) {
                d.sites.insert(site.name.clone());
            }
            d
        } else {
            deps
        };
        self.env.bind_pat(&local.pat, &bound);
    }

    fn visit_expr(&mut self, e: &mut Expr) {
        match e {
            Expr::Macro(m) => {
                if let Some(kind) = SiteMacro::of(&m.mac)
                    && let Some(new) = self.site_expr(&m.mac, kind)
                {
                    *e = new;
                }
            }
            Expr::Closure(c) => {
                self.closure_depth += 1;
                let saved = self.rewrite_returns;
                self.rewrite_returns = false;
                syn::visit_mut::visit_expr_closure_mut(self, c);
                self.rewrite_returns = saved;
                self.closure_depth -= 1;
            }
            Expr::Async(_) => {}
            Expr::ForLoop(f) => {
                let d = self.deps_with_control(&f.expr);
                self.visit_expr_mut(&mut f.expr);
                self.env.push();
                self.env.bind_pat(&f.pat, &d);
                self.control.push(d);
                self.loop_depth += 1;
                self.visit_block_mut(&mut f.body);
                self.loop_depth -= 1;
                self.control.pop();
                self.env.pop();
            }
            Expr::While(w) => {
                // The condition runs on every iteration too: a site there needs an index.
                self.loop_depth += 1;
                self.env.push();
                let d = match &*w.cond {
                    Expr::Let(l) => {
                        let d = self.deps_with_control(&l.expr);
                        self.env.bind_pat(&l.pat, &d);
                        d
                    }
                    c => self.deps_with_control(c),
                };
                self.visit_expr_mut(&mut w.cond);
                self.control.push(d);
                self.visit_block_mut(&mut w.body);
                self.control.pop();
                self.env.pop();
                self.loop_depth -= 1;
            }
            Expr::Loop(l) => {
                self.loop_depth += 1;
                self.visit_block_mut(&mut l.body);
                self.loop_depth -= 1;
            }
            Expr::If(i) => {
                self.env.push();
                let d = match &*i.cond {
                    Expr::Let(l) => {
                        let d = self.deps_with_control(&l.expr);
                        self.env.bind_pat(&l.pat, &d);
                        d
                    }
                    c => self.deps_with_control(c),
                };
                self.visit_expr_mut(&mut i.cond);
                self.control.push(d);
                self.visit_block_mut(&mut i.then_branch);
                self.env.pop();
                if let Some((_, els)) = i.else_branch.as_mut() {
                    self.visit_expr_mut(els);
                }
                self.control.pop();
            }
            Expr::Match(m) => {
                let d = self.deps_with_control(&m.expr);
                self.visit_expr_mut(&mut m.expr);
                self.control.push(d.clone());
                for arm in &mut m.arms {
                    self.env.push();
                    self.env.bind_pat(&arm.pat, &d);
                    self.visit_expr_mut(&mut arm.body);
                    self.env.pop();
                }
                self.control.pop();
            }
            Expr::Assign(a) => {
                let lhs = match &*a.left {
                    Expr::Path(p) => p.path.get_ident().cloned(),
                    _ => None,
                };
                let direct_site =
                    matches!(&*a.right, Expr::Macro(m) if SiteMacro::of(&m.mac).is_some());
                let mut d = self.deps_with_control(&a.right);
                if direct_site {
                    // `x = sample!(..)`: the site is named after `x`, and `x` now holds it.
                    if let Some(id) = &lhs {
                        self.pending_name = Some((id.to_string(), id.span()));
                    }
                    let before = self.sites.len();
                    self.visit_expr_mut(&mut a.right);
                    d = Deps::default();
                    if self.sites.len() > before {
                        d.sites.insert(self.sites[before].name.clone());
                    }
                } else {
                    self.visit_expr_mut(&mut a.right);
                }
                match (lhs, root_ident(&a.left)) {
                    (Some(id), _) => self.env.assign(&id.to_string(), d),
                    // `v[i] = …`, `s.x = …`: the rest of `v` keeps its dependencies.
                    (None, Some(root)) => self.env.union_into(&root, &d),
                    (None, None) => {}
                }
            }
            Expr::Binary(b) if is_compound_assign(&b.op) => {
                let d = self.deps_with_control(&b.right);
                self.visit_expr_mut(&mut b.right);
                if let Some(root) = root_ident(&b.left) {
                    self.env.union_into(&root, &d);
                }
            }
            Expr::MethodCall(m) => {
                // `v.push(x)` may store `x` in `v`: count what the arguments depend on.
                let mut d = Deps::default();
                for arg in &m.args {
                    d.union(&self.deps_with_control(arg));
                }
                syn::visit_mut::visit_expr_method_call_mut(self, m);
                if let Some(root) = root_ident(&m.receiver)
                    && self.env.is_local(&root)
                    && !(d.sites.is_empty() && d.args.is_empty())
                {
                    self.env.union_into(&root, &d);
                }
            }
            Expr::Return(r) if self.closure_depth == 0 => {
                if let Some(v) = r.expr.as_mut() {
                    let d = self.deps_with_control(v);
                    self.output_deps.union(&d);
                    self.visit_expr_mut(v);
                }
                if self.rewrite_returns {
                    let inner = r.expr.take();
                    let wrapped: Expr = match inner {
                        Some(v) => {
                            syn::parse_quote_spanned!(v.span()=> ::core::result::Result::Ok(#v))
                        }
                        None => syn::parse_quote!(::core::result::Result::Ok(())),
                    };
                    r.expr = Some(Box::new(wrapped));
                }
            }
            _ => syn::visit_mut::visit_expr_mut(self, e),
        }
    }
}

fn is_compound_assign(op: &syn::BinOp) -> bool {
    use syn::BinOp::*;
    matches!(
        op,
        AddAssign(_)
            | SubAssign(_)
            | MulAssign(_)
            | DivAssign(_)
            | RemAssign(_)
            | BitXorAssign(_)
            | BitAndAssign(_)
            | BitOrAssign(_)
            | ShlAssign(_)
            | ShrAssign(_)
    )
}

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

fn expand_fn(mut func: ItemFn, type_name: Option<Ident>) -> Result<TokenStream, Vec<syn::Error>> {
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

    let mut rw = Rewriter {
        env: Env::new(fields.iter().map(|(i, _, _)| i.to_string()).collect()),
        sites: Vec::new(),
        errors: Vec::new(),
        control: Vec::new(),
        loop_depth: 0,
        closure_depth: 0,
        rewrite_returns: !fallible,
        output_deps: Deps::default(),
        handler: handler.clone(),
        sites_static: sites_static.clone(),
        pending_name: None,
    };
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
        quote_spanned!(t.span()=> let #mt #i: #t = ::cardespot::__private::argument(&self.#i);)
    });

    let site_infos = rw.sites.iter().map(|s| {
        let name = &s.name;
        let kind = match s.kind {
            SiteMacro::Observe => quote!(::cardespot::__private::SiteKind::Observe),
            SiteMacro::Sample => quote!(::cardespot::__private::SiteKind::Sample),
            SiteMacro::Param => quote!(::cardespot::__private::SiteKind::Param),
        };
        let indexed = s.indexed;
        let arity = s.arity;
        let parents = s.deps.sites.iter();
        let args = s.deps.args.iter();
        quote! {
            ::cardespot::__private::SiteInfo {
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
        static #sites_static: [::cardespot::__private::SiteInfo; #n_sites] = [#(#site_infos),*];

        #[doc(hidden)]
        #[allow(non_upper_case_globals)]
        static #graph_static: ::cardespot::__private::Graph = ::cardespot::__private::Graph {
            model: #fn_name_str,
            arguments: &[#(#arg_names),*],
            sites: &#sites_static,
            output_parents: &[#(#out_parents),*],
        };

        impl #impl_g ::cardespot::__private::ModelInfo for #struct_name #ty_g #where_c {
            fn graph(&self) -> &'static ::cardespot::__private::Graph {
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

        impl #impl_g ::cardespot::__private::Model<#real_ty> for #struct_name #ty_g #where_c {
            type Output = #output;

            #[allow(unused_mut, unused_variables, unreachable_code, clippy::needless_return, clippy::let_and_return)]
            #[inline(always)]
            fn run<__CardespotH: ::cardespot::__private::Handler<#real_ty>>(
                &self,
                #handler: &mut __CardespotH,
            ) -> ::cardespot::__private::Result<#output> {
                #(#unpack)*
                #body
            }
        }
    })
}
