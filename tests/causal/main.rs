//! The causal bridge: an SCM read as a POMDP under interventional, observational and
//! counterfactual semantics, tabulated or sampled, on GridWorldConfounded, small hand-checked
//! models, the ward and the windy crossing.

mod bridge;
mod crossing;
mod semantics;
mod ward;
