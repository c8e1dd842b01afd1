//! The parts `condition` and `intervene` share: an [`Assignment`](crate::effects::Assignment)
//! resolved to the model's sites, and the strict check that a query visited every entry (its
//! visits kept per query, in the query's [`Visits`](crate::effects::Visits)).

/// The parts every assignment-driven effect (`Condition`, `Intervene`) shares: its struct (the
/// data, their resolved sites, strictness), the model type alias and its constructor, `lenient`,
/// `data`, its [`Effect`](crate::effects::Effect) impl (names checked before a query, visits
/// checked after it), and its handler's struct `$handler_ty` (each file writes the handler's
/// `Handler` impl).
macro_rules! assignment_effect {
    ($effect:ident, $model:ident, $handler_ty:ident, $handler:literal, $data_doc:literal) => {
        #[doc = concat!(
            "The `", $handler, "` effect: its data, resolved to the model's sites when installed."
        )]
        #[derive(Clone, Debug)]
        pub struct $effect {
            data: $crate::effects::Assignment,
            sites: $crate::effects::visits::Resolved,
            strict: bool,
        }

        impl $effect {
            /// The effect of `data`.
            pub fn new(data: $crate::effects::Assignment) -> Self {
                $effect {
                    data,
                    sites: $crate::effects::visits::Resolved::default(),
                    strict: true,
                }
            }

            /// Turns off the check that every named site is visited during a query (names must
            /// still be sites of the model): for data that names sites only some executions
            /// reach.
            #[must_use]
            pub fn lenient(mut self) -> Self {
                self.strict = false;
                self
            }

            #[doc = $data_doc]
            pub fn data(&self) -> &$crate::effects::Assignment {
                &self.data
            }
        }

        impl $crate::effects::Effect for $effect {
            type Handler<'a, R: $crate::real::Real, H: $crate::effects::Handler<R> + 'a> =
                $handler_ty<'a, H>;
            #[inline]
            fn handler<'a, R: $crate::real::Real, H: $crate::effects::Handler<R> + 'a>(
                &'a self,
                next: H,
                log: $crate::effects::VisitLog<'a>,
            ) -> $handler_ty<'a, H> {
                $handler_ty::new(&self.data, &self.sites, log, next)
            }
            fn bind(&mut self, graph: &'static $crate::effects::Graph) {
                self.sites = $crate::effects::visits::Resolved::new(&self.data, graph);
            }
            #[inline]
            fn check(&self, graph: &'static $crate::effects::Graph) -> $crate::error::Result<()> {
                self.data.check_names(graph, $handler)
            }
            /// One flag per entry (a lenient effect's too: they also catch an address visited
            /// twice in one execution).
            #[inline]
            fn visit_entries(&self) -> u32 {
                $crate::cast::id32(self.data.len())
            }
            fn end(
                &self,
                graph: &'static $crate::effects::Graph,
                log: $crate::effects::VisitLog<'_>,
            ) -> $crate::error::Result<()> {
                if !self.strict {
                    return Ok(());
                }
                $crate::effects::visits::check_visited(&self.data, log, graph, $handler)
            }
        }

        #[doc = concat!("The handler `", stringify!($model), "` installs.")]
        pub struct $handler_ty<'a, H> {
            data: &'a $crate::effects::Assignment,
            sites: &'a $crate::effects::visits::Resolved,
            /// The query's flags of the entries: entry `i`'s is `log`'s `i`.
            log: $crate::effects::VisitLog<'a>,
            next: H,
        }

        impl<'a, H> $handler_ty<'a, H> {
            /// The handler for `data` (resolved to `sites`), marking its visits in `log`, in
            /// front of `next`.
            pub(crate) fn new(
                data: &'a $crate::effects::Assignment,
                sites: &'a $crate::effects::visits::Resolved,
                log: $crate::effects::VisitLog<'a>,
                next: H,
            ) -> Self {
                $handler_ty {
                    data,
                    sites,
                    log,
                    next,
                }
            }

            /// The entry naming the unblocked visit `addr`, if any.
            #[inline(always)]
            fn entry(&self, blocked: bool, addr: &$crate::effects::Addr) -> Option<usize> {
                if blocked {
                    return None;
                }
                self.sites.find(self.data, addr)
            }

            /// Marks entry `i` used by the visit `addr`: [`DuplicateAddress`] when this
            /// execution used it already.
            ///
            /// [`DuplicateAddress`]: $crate::error::Error::DuplicateAddress
            #[inline(always)]
            fn mark_used(
                &self,
                i: usize,
                addr: &$crate::effects::Addr,
            ) -> $crate::error::Result<()> {
                if self.log.mark(i) {
                    Ok(())
                } else {
                    Err($crate::effects::visits::visited_twice(*addr))
                }
            }
        }

        impl<M: $crate::effects::ModelInfo> $model<M> {
            /// Wraps `model`.
            pub fn new(model: M, data: $crate::effects::Assignment) -> Self {
                $crate::effects::With::wrap(model, $effect::new(data))
            }

            /// The effect's [`lenient`]($effect::lenient): every named site must still be a
            /// site of the model, but need not be visited.
            #[must_use]
            pub fn lenient(mut self) -> Self {
                self.effect = self.effect.lenient();
                self
            }

            #[doc = $data_doc]
            pub fn data(&self) -> &$crate::effects::Assignment {
                self.effect.data()
            }
        }
    };
}
pub(crate) use assignment_effect;
