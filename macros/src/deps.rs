//! The static dependency analysis behind a model's causal graph: which sites and arguments an
//! expression mentions, directly or through `let` bindings.

use std::collections::{BTreeSet, HashMap};

use syn::visit::Visit;
use syn::{Expr, Pat};

/// The sites and model arguments a value depends on.
#[derive(Clone, Default, Debug)]
pub(crate) struct Deps {
    pub sites: BTreeSet<String>,
    pub args: BTreeSet<String>,
}

impl Deps {
    pub(crate) fn union(&mut self, other: &Deps) {
        self.sites.extend(other.sites.iter().cloned());
        self.args.extend(other.args.iter().cloned());
    }
}

/// What each local name depends on, as the body is read top to bottom, with Rust's block
/// scoping (a `let` in an inner block, a match arm or a loop pattern shadows only there).
pub(crate) struct Env {
    scopes: Vec<HashMap<String, Deps>>,
    pub args: BTreeSet<String>,
}

impl Env {
    /// An environment whose outermost names are the model's arguments.
    pub(crate) fn new(args: BTreeSet<String>) -> Self {
        Env {
            scopes: vec![HashMap::new()],
            args,
        }
    }

    /// Enters a block.
    pub(crate) fn push(&mut self) {
        self.scopes.push(HashMap::new());
    }

    /// Leaves a block.
    pub(crate) fn pop(&mut self) {
        if self.scopes.len() > 1 {
            self.scopes.pop();
        }
    }

    fn lookup(&self, name: &str) -> Option<&Deps> {
        self.scopes.iter().rev().find_map(|s| s.get(name))
    }

    /// `name = …`: replaces what the visible binding depends on.
    pub(crate) fn assign(&mut self, name: &str, deps: Deps) {
        match self.scopes.iter_mut().rev().find(|s| s.contains_key(name)) {
            Some(s) => {
                s.insert(name.to_string(), deps);
            }
            None => {
                if let Some(top) = self.scopes.last_mut() {
                    top.insert(name.to_string(), deps);
                }
            }
        }
    }

    /// `name += …`, `name[i] = …`, `name.push(…)`: adds to what the binding depends on.
    pub(crate) fn union_into(&mut self, name: &str, deps: &Deps) {
        if let Some(s) = self.scopes.iter_mut().rev().find(|s| s.contains_key(name)) {
            if let Some(d) = s.get_mut(name) {
                d.union(deps);
            }
        } else if !self.args.contains(name)
            && let Some(top) = self.scopes.last_mut()
        {
            top.insert(name.to_string(), deps.clone());
        }
    }

    /// Whether `name` is a local binding (not an argument).
    pub(crate) fn is_local(&self, name: &str) -> bool {
        self.lookup(name).is_some()
    }
}

/// The variable at the root of a place expression (`v` in `v[0].x`).
pub(crate) fn root_ident(e: &Expr) -> Option<String> {
    match e {
        Expr::Path(p) => p.path.get_ident().map(std::string::ToString::to_string),
        Expr::Index(i) => root_ident(&i.expr),
        Expr::Field(f) => root_ident(&f.base),
        Expr::Paren(p) => root_ident(&p.expr),
        Expr::Unary(u) if matches!(u.op, syn::UnOp::Deref(_)) => root_ident(&u.expr),
        Expr::MethodCall(m) => root_ident(&m.receiver),
        _ => None,
    }
}

impl Env {
    /// The dependencies of `expr`: the union over the names it mentions.
    pub(crate) fn deps_of(&self, expr: &Expr) -> Deps {
        let mut c = Collector {
            env: self,
            deps: Deps::default(),
        };
        c.visit_expr(expr);
        c.deps
    }

    fn deps_of_ident(&self, name: &str, out: &mut Deps) {
        if let Some(d) = self.lookup(name) {
            out.union(d);
        } else if self.args.contains(name) {
            out.args.insert(name.to_string());
        }
    }

    /// Binds every name in `pat` to `deps`.
    pub(crate) fn bind_pat(&mut self, pat: &Pat, deps: &Deps) {
        let mut names = Vec::new();
        pat_idents(pat, &mut names);
        if let Some(top) = self.scopes.last_mut() {
            for n in names {
                top.insert(n, deps.clone());
            }
        }
    }
}

pub(crate) fn pat_idents(pat: &Pat, out: &mut Vec<String>) {
    struct P<'a>(&'a mut Vec<String>);
    impl<'ast> Visit<'ast> for P<'_> {
        fn visit_pat_ident(&mut self, i: &'ast syn::PatIdent) {
            self.0.push(i.ident.to_string());
            syn::visit::visit_pat_ident(self, i);
        }
    }
    P(out).visit_pat(pat);
}

struct Collector<'a> {
    env: &'a Env,
    deps: Deps,
}

impl<'ast> Visit<'ast> for Collector<'_> {
    fn visit_expr_path(&mut self, p: &'ast syn::ExprPath) {
        if p.qself.is_none() && p.path.leading_colon.is_none() && p.path.segments.len() == 1 {
            let name = p.path.segments[0].ident.to_string();
            self.env.deps_of_ident(&name, &mut self.deps);
        }
    }

    fn visit_expr_struct(&mut self, s: &'ast syn::ExprStruct) {
        // Shorthand fields (`Pos { x, y }`) mention `x` and `y`.
        for f in &s.fields {
            if f.colon_token.is_none()
                && let syn::Member::Named(id) = &f.member
            {
                self.env.deps_of_ident(&id.to_string(), &mut self.deps);
            }
        }
        syn::visit::visit_expr_struct(self, s);
    }

    fn visit_macro(&mut self, m: &'ast syn::Macro) {
        // Arguments of ordinary macros (`vec![a, b]`, `format!("{}", a)`): read the identifiers.
        for tt in m.tokens.clone() {
            collect_tokens(tt, self.env, &mut self.deps);
        }
    }
}

fn collect_tokens(tt: proc_macro2::TokenTree, env: &Env, out: &mut Deps) {
    match tt {
        proc_macro2::TokenTree::Ident(i) => env.deps_of_ident(&i.to_string(), out),
        proc_macro2::TokenTree::Group(g) => {
            for t in g.stream() {
                collect_tokens(t, env, out);
            }
        }
        _ => {}
    }
}
