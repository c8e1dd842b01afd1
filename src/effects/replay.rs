//! `replay`: re-use the values of a recorded trace.

use std::cell::Cell;

use crate::dist::Distribution;
use crate::effects::{
    Effect, EntryKind, Handler, ModelInfo, Msg, Trace, ValueSource, VisitLog, With,
};
use crate::error::{Error, Result};
use crate::real::Real;
use crate::value::SiteValue;

/// The `replay` effect: latent sites take the values recorded in a trace (Pyro's `replay`).
///
/// Only latent entries are replayed (observed and intervened ones are not); sites the trace
/// lacks are drawn afresh; a recorded value of the wrong type is an error.
#[derive(Clone, Debug)]
pub struct Replay {
    /// The recorded trace.
    pub trace: Trace,
}

/// A model whose latent sites take the values recorded in a trace.
pub type Replayed<M> = With<M, Replay>;

impl<M: ModelInfo> Replayed<M> {
    /// Wraps `model`.
    pub fn new(model: M, trace: Trace) -> Self {
        With::wrap(model, Replay { trace })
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
            && msg.value().is_none()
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

impl Effect for Replay {
    type Handler<'a, R: Real, H: Handler<R> + 'a> = ReplayHandler<'a, H>;
    #[inline]
    fn handler<'a, R: Real, H: Handler<R> + 'a>(
        &'a self,
        next: H,
        _log: VisitLog<'a>,
    ) -> ReplayHandler<'a, H> {
        ReplayHandler::new(&self.trace, next)
    }
}
