//! The rewrite phase of `#[model]`: every `sample!` / `observe!` / `param!` site of the body
//! becomes a call into the handler, with its address checked and its dependencies (the sites
//! and arguments its distribution reads, `crate::deps`) recorded for the model's graph.

use std::collections::BTreeSet;

use proc_macro2::Span;
use syn::spanned::Spanned;
use syn::visit_mut::VisitMut;
use syn::{Expr, Ident, Stmt};

use crate::deps::{Deps, Env, root_ident};
use crate::model::site_call::{SiteMacro, simple_binding};

/// A site of the body, as the model's graph lists it.
pub(super) struct SiteSpec {
    pub(super) name: String,
    pub(super) kind: SiteMacro,
    pub(super) indexed: bool,
    pub(super) arity: u8,
    pub(super) deps: Deps,
    pub(super) span: Span,
}

/// Walks the body, rewriting its sites and tracking what each expression depends on.
pub(super) struct Rewriter {
    pub(super) env: Env,
    pub(super) sites: Vec<SiteSpec>,
    pub(super) errors: Vec<syn::Error>,
    pub(super) control: Vec<Deps>,
    pub(super) loop_depth: usize,
    pub(super) closure_depth: usize,
    pub(super) rewrite_returns: bool,
    pub(super) output_deps: Deps,
    pub(super) handler: Ident,
    pub(super) sites_static: Ident,
    pub(super) pending_name: Option<(String, Span)>,
    /// The path of the `cardespot` crate in the generated code (`::cardespot` unless
    /// `#[model(crate = "...")]` says otherwise).
    pub(super) krate: syn::Path,
}

impl Rewriter {
    /// A rewriter of a body whose arguments are `args`, calling the handler `handler` and
    /// naming sites in the static `sites_static`; `rewrite_returns`: the function is not
    /// fallible, so its `return`s are wrapped in `Ok`.
    pub(super) fn new(
        args: BTreeSet<String>,
        handler: Ident,
        sites_static: Ident,
        rewrite_returns: bool,
        krate: syn::Path,
    ) -> Self {
        Rewriter {
            env: Env::new(args),
            sites: Vec::new(),
            errors: Vec::new(),
            control: Vec::new(),
            loop_depth: 0,
            closure_depth: 0,
            rewrite_returns,
            output_deps: Deps::default(),
            handler,
            sites_static,
            pending_name: None,
            krate,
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
    pub(super) fn visit_stmts(&mut self, b: &mut syn::Block) {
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
