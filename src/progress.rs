//! Progress of long runs (an evaluation's episodes, the learner's steps), reported to an
//! observer outside the algorithm: [`Quiet`] ignores it, [`TerminalBar`] draws a bar on stderr
//! (indicatif), and a caller's own [`Progress`] can log it or drive a GUI.
//!
//! ```
//! use std::sync::atomic::{AtomicU64, Ordering};
//! use cardespot::progress::Progress;
//!
//! /// Counts the units done.
//! #[derive(Default)]
//! struct Counter(AtomicU64);
//!
//! impl Progress for Counter {
//!     fn advance(&self, n: u64, _note: &str) {
//!         self.0.fetch_add(n, Ordering::Relaxed);
//!     }
//! }
//!
//! let c = Counter::default();
//! c.start(3, "episodes");
//! (0..3).for_each(|_| c.advance(1, ""));
//! c.finish();
//! assert_eq!(c.0.load(Ordering::Relaxed), 3);
//! ```

#[cfg(feature = "progress")]
use std::io::IsTerminal;

#[cfg(feature = "progress")]
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// An observer of a run's progress. Every method has an empty default; the observer is shared
/// by the worker threads of a parallel run, hence `Sync`. A run calls `start` once, then
/// `advance`, then `finish` once, on success and on error alike (a run refused before it
/// starts calls neither).
pub trait Progress: Sync {
    /// The run starts: `total` units of `unit` ("episodes", "steps").
    fn start(&self, total: u64, unit: &'static str) {
        let _ = (total, unit);
    }

    /// `n` more units are done (possibly 0, to update the note); `note` is a short status (the
    /// learner's loss), or empty.
    fn advance(&self, n: u64, note: &str) {
        let _ = (n, note);
    }

    /// The run has ended, successfully or not.
    fn finish(&self) {}
}

/// Reports nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct Quiet;

impl Progress for Quiet {}

/// A progress bar on stderr, drawn only when stderr is a terminal (so logs and CI output stay
/// clean). Feature `progress` (on by default).
#[cfg(feature = "progress")]
#[derive(Debug)]
pub struct TerminalBar {
    label: String,
    bar: ProgressBar,
}

#[cfg(feature = "progress")]
impl TerminalBar {
    /// A bar labelled `label`.
    pub fn new(label: impl Into<String>) -> Self {
        Self {
            label: label.into(),
            bar: ProgressBar::hidden(),
        }
    }
}

#[cfg(feature = "progress")]
impl Progress for TerminalBar {
    fn start(&self, total: u64, unit: &'static str) {
        // A bar may serve several runs: each starts afresh (position, clock, visibility).
        self.bar.reset();
        self.bar.set_length(total);
        let label = &self.label;
        if let Ok(style) = ProgressStyle::with_template(&format!(
            "{label:<28} {{bar:40}} {{pos}}/{{len}} {unit} {{msg}} [{{elapsed_precise}} < {{eta}}]"
        )) {
            self.bar.set_style(style);
        }
        if std::io::stderr().is_terminal() {
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
        }
    }

    fn advance(&self, n: u64, note: &str) {
        self.bar.inc(n);
        if !note.is_empty() {
            self.bar.set_message(note.to_string());
        }
    }

    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// A `TerminalBar` labelled `label` when `show` (and the feature `progress` is on), else
/// [`Quiet`]: what a `progress: bool` setting of a configuration turns into.
pub(crate) fn terminal_or_quiet(show: bool, label: &str) -> Box<dyn Progress> {
    #[cfg(feature = "progress")]
    if show {
        return Box::new(TerminalBar::new(label));
    }
    let _ = (show, label);
    Box::new(Quiet)
}
