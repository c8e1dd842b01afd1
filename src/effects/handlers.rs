//! The built-in effects and the handlers they install, for authors of effects: each effect
//! (the data a combinator of [`ModelExt`](crate::effects::ModelExt) takes, as an
//! [`Effect`](crate::effects::Effect)) and the handler it puts in front of a run's handlers.
//! A model under an effect is an [`effects::With`](crate::effects::With) of the two, named by
//! the aliases in [`effects`](crate::effects) (`Conditioned`, `Intervened`, …).

pub use crate::effects::block::BlockHandler;
pub use crate::effects::condition::{Condition, ConditionHandler};
pub use crate::effects::intervene::{Intervene, InterveneHandler};
pub use crate::effects::replay::{Replay, ReplayHandler};
pub use crate::effects::scale::{Scale, ScaleHandler};
pub use crate::effects::seed::{Seed, SeedHandler};
pub use crate::effects::trace::TraceHandler;
