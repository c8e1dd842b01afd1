//! `replay`: re-use the values of a recorded trace.

use std::cell::Cell;

use crate::dist::Distribution;
use crate::effects::{EntryKind, Handler, Model, Msg, Trace, ValueSource};
use crate::error::{Error, Result};
use crate::real::Real;
use crate::value::SiteValue;

/// A model whose latent sites take the values recorded in a trace (Pyro's `replay`).
///
/// Only latent entries are replayed (observed and intervened ones are not); sites the trace
/// lacks are drawn afresh; a recorded value of the wrong type is an error.
#[derive(Clone, Debug)]
pub struct Replayed<M> {
    model: M,
    trace: Trace,
}

impl<M> Replayed<M> {
    /// Wraps `model`.
    pub fn new(model: M, trace: Trace) -> Self {
        Replayed { model, trace }
    }
}

/// The handler `Replayed` installs.
pub struct ReplayHandler<'t, H> {
    trace: &'t Trace,
    cursor: Cell<usize>,
    next: H,
}

impl<'t, H> ReplayHandler<'t, H> {
    /// Replays `trace`, passing messages on to `next`.
    pub fn new(trace: &'t Trace, next: H) -> Self {
        ReplayHandler {
            trace,
            cursor: Cell::new(0),
            next,
        }
    }
}

impl<R: Real, H: Handler<R>> Handler<R> for ReplayHandler<'_, H> {
    #[inline(always)]
    fn sample<D: Distribution<R>>(&mut self, msg: &mut Msg<'_, D, R>) -> Result<()> {
        if !msg.blocked
            && msg.value.is_none()
            && let Some(i) = self.trace.position(&msg.addr, self.cursor.get())
        {
            self.cursor.set(i + 1);
            let e = &self.trace.entries()[i];
            // Only latent choices are replayed: an observed entry was evidence (Pyro refuses to
            // replay it onto a latent site) and an intervened one was forced.
            if e.kind == EntryKind::Latent {
                let v = D::Value::from_value(&e.value).ok_or_else(|| Error::WrongType {
                    handler: "replay",
                    site: msg.addr.to_string(),
                    expected: D::Value::TYPE_NAME,
                    got: e.value.type_name(),
                })?;
                msg.set_value(v, ValueSource::Imposed);
            }
        }
        self.next.sample(msg)
    }
}

crate::effects::model::forward_model_info!(Replayed);

impl<R: Real, M: Model<R>> Model<R> for Replayed<M> {
    type Output = M::Output;
    #[inline]
    fn run<H: Handler<R>>(&self, handler: &mut H) -> Result<M::Output> {
        let mut h = ReplayHandler::new(&self.trace, handler);
        self.model.run(&mut h)
    }
}
